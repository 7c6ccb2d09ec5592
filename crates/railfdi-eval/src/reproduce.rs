//! The thesis's tables recomputed on our vehicle, with standard errors.
//!
//! Every case runs the thesis set-up (Table 2.1 vehicle, 50 m/s, thesis
//! track, the detectors' sample rate, 1 kHz by default) with the fault
//! present from the start, for `seconds` of record after the detector's
//! settle time (window + [`railfdi_detect::SETTLE_MARGIN_S`]). A value is
//! the mean of the running indicator (2 s window by default, as the thesis)
//! over non-overlapping windows, and its standard error the spread of those
//! windows over the square root of their number.

use railfdi_detect::{DetectorConfig, DetectorKind, Frame};
use railfdi_sim::Scenario;
use railfdi_track::{InputVariant, ProfileConfig};
use railfdi_vehicle::{Bogie, Corner, DamperLaw, FaultSchedule};

use crate::error::EvalError;
use crate::thesis::CASES;

/// Settings of a reproduction run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReproduceConfig {
    /// Record per case after settling, s (default 60: 30 windows of 2 s).
    pub seconds: f64,
    /// Seed of the track.
    pub seed: u64,
    /// Speed, m/s (the thesis's tables are at 50).
    pub speed_mps: f64,
    /// Sample rate and window of the detectors (each detector takes its
    /// thesis prefilter); the simulation runs at the same rate.
    pub detector: DetectorConfig,
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        Self {
            seconds: 60.0,
            seed: 1,
            speed_mps: 50.0,
            detector: DetectorConfig::default(),
        }
    }
}

impl ReproduceConfig {
    /// Settling time before the first window, s: the detector's settle
    /// time.
    pub fn settle_s(&self) -> f64 {
        self.detector.timing().settle_s()
    }

    /// Whole windows averaged per case.
    pub fn windows(&self) -> usize {
        (self.seconds / self.detector.window_s).floor() as usize
    }

    /// The thesis scenario of this reproduction at `speed_mps`.
    pub fn scenario(&self, speed_mps: f64, variant: InputVariant) -> Result<Scenario, EvalError> {
        let fs = self.detector.sample_rate_hz;
        Ok(Scenario {
            sample_rate_hz: fs,
            profile: ProfileConfig::thesis(speed_mps, fs)?,
            seed: self.seed,
            ..Scenario::thesis(speed_mps, variant)?
        })
    }
}

/// A value with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Mean over the windows.
    pub value: f64,
    /// Standard error of the mean.
    pub stderr: f64,
}

/// One row of a recomputed table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// `consistent` or `thesis`.
    pub input: &'static str,
    /// `linear` or `bilinear`.
    pub damper: &'static str,
    /// `normal`, `FL75`, ...
    pub case: String,
    /// The values, in the table's column order.
    pub values: Vec<Estimate>,
}

/// The two track inputs with their names.
pub const INPUTS: [(InputVariant, &str); 2] = [
    (InputVariant::Consistent, "consistent"),
    (InputVariant::Thesis, "thesis"),
];

/// The two damper models with their names.
pub fn dampers() -> [(DamperLaw, &'static str); 2] {
    [
        (DamperLaw::Linear, "linear"),
        (DamperLaw::bilinear_thesis(), "bilinear"),
    ]
}

/// Corner and remaining fraction of a case name (`None` for `normal`).
pub fn parse_case(case: &str) -> Option<(Corner, f64)> {
    if case.len() < 3 {
        return None;
    }
    let corner = match &case[..2] {
        "FL" => Corner::FrontLeft,
        "FR" => Corner::FrontRight,
        "RL" => Corner::RearLeft,
        "RR" => Corner::RearRight,
        _ => return None,
    };
    let pct: f64 = case[2..].parse().ok()?;
    Some((corner, pct / 100.0))
}

/// Frames of the leading bogie for one case.
pub fn simulate_case(
    config: &ReproduceConfig,
    variant: InputVariant,
    damper: DamperLaw,
    case: &str,
    noise: Option<railfdi_vehicle::SensorNoise>,
) -> Result<Vec<Frame>, EvalError> {
    let base = Scenario {
        damper_law: damper,
        duration_s: config.seconds + config.settle_s(),
        noise,
        ..config.scenario(config.speed_mps, variant)?
    };
    let s = match parse_case(case) {
        Some((corner, level)) => base.with_fault(Bogie::Leading, corner, level, 0.0)?,
        None => Scenario {
            faults: FaultSchedule::healthy(),
            ..base
        },
    };
    let [lead, _] = s.simulate()?;
    Ok(lead)
}

/// Window means and standard errors of a detector's indicators, from
/// non-overlapping windows after the detector's settle time.
pub fn window_estimates(
    kind: DetectorKind,
    config: DetectorConfig,
    frames: &[Frame],
) -> Result<Vec<Estimate>, EvalError> {
    let mut det = kind.build_thesis(config)?;
    let series = det.run(frames);
    let timing = det.timing();
    let window = timing.window_samples();
    let first = (timing.settle_s() * timing.sample_rate_hz) as usize;
    let n = series.names.len();
    let mut picks: Vec<&[f64]> = Vec::new();
    for r in 0..series.len() {
        let i = series.index[r];
        if i + 1 >= first + window && (i + 1 - first).is_multiple_of(window) {
            picks.push(series.row(r));
        }
    }
    if picks.len() < 2 {
        return Err(EvalError::Setting {
            field: "seconds",
            reason: format!("{} windows; lengthen the record", picks.len()),
        });
    }
    let m = picks.len() as f64;
    Ok((0..n)
        .map(|j| {
            let mean = picks.iter().map(|p| p[j]).sum::<f64>() / m;
            let var = picks.iter().map(|p| (p[j] - mean).powi(2)).sum::<f64>() / (m - 1.0);
            Estimate {
                value: mean,
                stderr: (var / m).sqrt(),
            }
        })
        .collect())
}

/// Thesis Tables 4.1/4.2 recomputed: 17 cases for each input and damper
/// model, the nine CCF coefficients with the notch on.
pub fn ccf_table(config: &ReproduceConfig) -> Result<Vec<Row>, EvalError> {
    let mut rows = Vec::new();
    for (variant, input) in INPUTS {
        for (law, damper) in dampers() {
            for case in CASES {
                let frames = simulate_case(config, variant, law, case, None)?;
                rows.push(Row {
                    input,
                    damper,
                    case: case.to_string(),
                    values: window_estimates(
                        DetectorKind::CcfCoefficient,
                        config.detector,
                        &frames,
                    )?,
                });
            }
        }
    }
    Ok(rows)
}

/// Thesis Tables 5.2-5.4 recomputed (bilinear): relative variances.
pub fn rv_table(config: &ReproduceConfig) -> Result<Vec<Row>, EvalError> {
    let mut rows = Vec::new();
    for (variant, input) in INPUTS {
        for case in crate::thesis::RV_CASES {
            let frames = simulate_case(config, variant, DamperLaw::bilinear_thesis(), case, None)?;
            rows.push(Row {
                input,
                damper: "bilinear",
                case: case.to_string(),
                values: window_estimates(DetectorKind::RelativeVariance, config.detector, &frames)?,
            });
        }
    }
    Ok(rows)
}

/// Thesis Table 5.1 recomputed (bilinear): RMS and variance of each corner
/// relative to the healthy case; values are `[rms FL..RR, variance FL..RR]`
/// ratios (standard errors by first-order propagation).
pub fn rms_var_table(config: &ReproduceConfig) -> Result<Vec<Row>, EvalError> {
    let mut rows = Vec::new();
    for (variant, input) in INPUTS {
        let law = DamperLaw::bilinear_thesis();
        let healthy = simulate_case(config, variant, law, "normal", None)?;
        let rms0 = window_estimates(DetectorKind::Rms, config.detector, &healthy)?;
        let var0 = window_estimates(DetectorKind::Variance, config.detector, &healthy)?;
        for case in ["normal", "FL50", "FR50", "RL50", "RR50"] {
            let frames = simulate_case(config, variant, law, case, None)?;
            let rms = window_estimates(DetectorKind::Rms, config.detector, &frames)?;
            let var = window_estimates(DetectorKind::Variance, config.detector, &frames)?;
            let ratio = |a: &Estimate, b: &Estimate| {
                let r = a.value / b.value;
                Estimate {
                    value: r,
                    stderr: r
                        * ((a.stderr / a.value).powi(2) + (b.stderr / b.value).powi(2)).sqrt(),
                }
            };
            let mut values: Vec<Estimate> =
                rms.iter().zip(&rms0).map(|(a, b)| ratio(a, b)).collect();
            values.extend(var.iter().zip(&var0).map(|(a, b)| ratio(a, b)));
            rows.push(Row {
                input,
                damper: "bilinear",
                case: case.to_string(),
                values,
            });
        }
    }
    Ok(rows)
}
