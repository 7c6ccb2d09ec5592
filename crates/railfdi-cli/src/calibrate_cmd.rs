//! `railfdi calibrate --input healthy.csv --out calibration.toml`.

use std::path::{Path, PathBuf};

use railfdi_detect::sequential::{SequentialCalibration, SequentialConfig, Statistic};
use railfdi_detect::{
    CalibratedSignatures, Calibration, DetectError, DetectorCalibration, DetectorConfig,
    DetectorKind, DetectorSpec, IndicatorSeries, Rule, SignatureFamily,
};
use railfdi_eval::plot::{Chart, Line};
use railfdi_sim::{
    calibrate_signatures, identify_excitation, signature_speeds_mps, IdentifiedExcitation,
    IdentifyConfig, Scenario, SIGNATURE_SEED,
};
use railfdi_vehicle::{Bogie, CheckedParams};

use crate::recording;
use crate::scenario::parse_input;

/// Options of `calibrate`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Healthy recording (CSV: time_s,speed_mps,bounce,pitch,roll[,bounce2,pitch2,roll2]),
    /// or `-` for standard input. Dropouts restart the windows.
    #[arg(long)]
    input: PathBuf,
    /// Calibration file to write (TOML).
    #[arg(long)]
    out: PathBuf,
    /// Detector: rms, variance, ccf_value, ccf_coefficient, relative_variance.
    #[arg(long, default_value = "ccf_coefficient")]
    detector: DetectorKind,
    /// Bogie whose columns to read: 1 or leading (bounce,pitch,roll), 2 or
    /// trailing (bounce2,...).
    #[arg(long, default_value = "1")]
    bogie: Bogie,
    /// Running window of the detector, s (the thesis's 2 s by default).
    #[arg(long, default_value_t = 2.0)]
    window_s: f64,
    /// Target false alarms per hour of running.
    #[arg(long, default_value_t = 0.01)]
    false_alarms_per_hour: f64,
    /// Alarm rule. Sequential, on one block per window, the healthy mean
    /// and covariance scheduled on speed: `glr` (likelihood ratio over the
    /// fault signatures: detects and names the damper), `chi2-cusum[:K]`
    /// (CUSUM of Hotelling's T², any change), `mewma[:R]` (T² of the
    /// exponentially weighted mean, smoothing R: small persistent
    /// changes), `hotelling` (T² of each block). Per window on the largest
    /// |z|: `immediate` (the default),
    /// `persistence:N` or `cusum:D`.
    #[arg(long, default_value = "immediate")]
    rule: Decision,
    /// Fault signatures for isolation, simulated at the recording's mean
    /// speed: `identified` (on the track identified from this recording:
    /// its spectrum and cross-level, through the vehicle's own response),
    /// `consistent` or `thesis` (on the thesis track model with that input
    /// variant), or `none`.
    #[arg(long, default_value = "identified")]
    signatures: String,
    /// Vehicle parameter file (TOML, see `examples/vehicle.toml`): the
    /// detector's bogie geometry and the vehicle the signatures are
    /// simulated on; the thesis vehicle without it.
    #[arg(long)]
    vehicle: Option<PathBuf>,
    /// Also write an SVG of the identified excitation: the recording's
    /// bounce, pitch and roll spectra against the model's prediction from
    /// the identified track (each 4 s segment at its own speed).
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// A per-window rule or a sequential statistic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Decision {
    /// A rule of `railfdi_detect::decision`.
    Window(Rule),
    /// A statistic of `railfdi_detect::sequential`.
    Sequential(Statistic),
}

impl std::str::FromStr for Decision {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match (s.parse::<Statistic>(), s.parse::<Rule>()) {
            (Ok(st), _) => Ok(Decision::Sequential(st)),
            (_, Ok(r)) => Ok(Decision::Window(r)),
            (Err(a), Err(b)) => Err(format!("{a}; or {b}")),
        }
    }
}

pub(crate) fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let rec = recording::read(&args.input, args.bogie)?;
    println!(
        "read {} rows from {} ({:.0} Hz)",
        rec.frames.len(),
        args.input.display(),
        rec.sample_rate_hz
    );
    if let Some((_, first)) = rec.gaps.first() {
        println!(
            "{} dropouts (the first from {} s to {} s): windows restart after each; the excitation is identified on the longest stretch without one ({:.1} s)",
            rec.gaps.len(),
            first.from_s,
            first.to_s,
            rec.longest_stretch().len() as f64 / rec.sample_rate_hz
        );
    }
    let vehicle = match &args.vehicle {
        Some(path) => crate::vehicle_file::load(path)?,
        None => CheckedParams::default(),
    };
    let spec = DetectorSpec::with_default_prefilter(
        args.detector,
        DetectorConfig {
            sample_rate_hz: rec.sample_rate_hz,
            window_s: args.window_s,
            ..DetectorConfig::for_vehicle(&vehicle)?
        },
    );
    let make = || spec.build();
    let series = run_stretches(&make, &rec)?;
    if !series.gaps.is_empty() {
        println!(
            "{} frames were gaps (first: {})",
            series.gaps.len(),
            series.gaps[0].1
        );
    }
    // the per-window decision: the rule asked for, or the immediate rule
    // beside a sequential statistic (its baseline serves isolation)
    let rule = match args.rule {
        Decision::Window(r) => r,
        Decision::Sequential(_) => Rule::Immediate,
    };
    let cal = Calibration::fit(&series, rule, args.false_alarms_per_hour)?;
    if let Decision::Window(_) = args.rule {
        println!(
            "{}: {} s window, threshold {:.2} for {} false alarms/h (largest statistic in the healthy data {:.2}, {:.2} h)",
            args.detector,
            args.window_s,
            cal.threshold,
            args.false_alarms_per_hour,
            cal.calibration_max,
            cal.hours
        );
    }
    if let (Some(path), false) = (&args.svg, args.signatures == "identified") {
        let id = identify(&rec, &vehicle, args.bogie)?;
        println!("identified excitation: {}", id.summary());
        write_excitation_svg(path, &id)?;
    }
    let signatures = match args.signatures.as_str() {
        "none" => None,
        kind => {
            let speed =
                rec.frames.iter().map(|f| f.speed_mps).sum::<f64>() / rec.frames.len() as f64;
            let on = args
                .vehicle
                .as_ref()
                .map_or("the thesis vehicle".to_string(), |p| {
                    format!("the vehicle of {}", p.display())
                });
            let params = vehicle.clone().into_inner();
            let (base, track, excitation, family_bases) = if kind == "identified" {
                let id = identify(&rec, &vehicle, args.bogie)?;
                println!("identified excitation: {}", id.summary());
                if let Some(path) = &args.svg {
                    write_excitation_svg(path, &id)?;
                }
                // over the speeds the recording covers, if they spread
                let (lo, hi) = id.speed_range_mps;
                let speeds = signature_speeds_mps(lo, hi);
                let family_bases = if speeds.len() > 1 {
                    speeds
                        .iter()
                        .map(|v| {
                            Ok((
                                *v,
                                id.signature_scenario(*v, rec.sample_rate_hz, params.clone())?,
                            ))
                        })
                        .collect::<Result<Vec<_>, railfdi_sim::SimError>>()?
                } else {
                    Vec::new()
                };
                (
                    id.signature_scenario(speed, rec.sample_rate_hz, params)?,
                    format!("the identified track ({})", id.summary()),
                    Some(id.stored()),
                    family_bases,
                )
            } else {
                let variant = parse_input(kind)?;
                (
                    Scenario {
                        seed: SIGNATURE_SEED,
                        sample_rate_hz: rec.sample_rate_hz,
                        params,
                        ..Scenario::thesis(speed, variant)?
                    },
                    format!("the thesis track model, {kind} input"),
                    None,
                    Vec::new(),
                )
            };
            let levels = [0.75, 0.5, 0.25, 0.0];
            let signatures = calibrate_signatures(&make, &base, args.bogie, &levels)?;
            let family = if family_bases.is_empty() {
                None
            } else {
                let (speeds, members): (Vec<f64>, Vec<_>) = family_bases
                    .iter()
                    .map(|(v, b)| Ok((*v, calibrate_signatures(&make, b, args.bogie, &levels)?)))
                    .collect::<Result<Vec<_>, railfdi_sim::SimError>>()?
                    .into_iter()
                    .unzip();
                Some(SignatureFamily::new(speeds, members)?)
            };
            let at = match &family {
                Some(f) => format!(
                    "at {} m/s (isolation interpolates at each row's speed; the GLR uses {speed:.1} m/s)",
                    f.speeds_mps()
                        .iter()
                        .map(|v| format!("{v:.1}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                None => format!("at {speed:.1} m/s"),
            };
            let source = format!("simulated on {on} {at} on {track}, 75/50/25/0 %");
            println!("fault signatures {source}");
            Some(CalibratedSignatures {
                signatures,
                source,
                excitation,
                family,
            })
        }
    };
    let sequential = match args.rule {
        Decision::Window(_) => None,
        Decision::Sequential(statistic) => {
            let fitted = SequentialCalibration::fit(
                &series,
                signatures.as_ref().map(|s| &s.signatures),
                &SequentialConfig {
                    statistic,
                    false_alarms_per_hour: args.false_alarms_per_hour,
                    ..SequentialConfig::default()
                },
            )
            .map_err(|e| match e {
                DetectError::Field { .. } if statistic.needs_signatures() => {
                    format!("{e}; `--rule chi2-cusum` needs no signatures")
                }
                e => e.to_string(),
            })?;
            println!(
                "{}: {} s window, {}",
                args.detector,
                args.window_s,
                fitted.summary()
            );
            Some(fitted)
        }
    };
    let mut file = DetectorCalibration::new(spec, args.bogie, cal, signatures)?;
    if let Some(q) = sequential {
        file = file.with_sequential(q)?;
    }
    let text = toml::to_string(&file.to_stored())?;
    std::fs::write(&args.out, text).map_err(|e| format!("{}: {e}", args.out.display()))?;
    println!("calibration written to {}", args.out.display());
    Ok(())
}

/// The indicators over every stretch of the recording, the detector
/// restarted after each dropout.
fn run_stretches(
    make: &dyn Fn() -> Result<Box<dyn railfdi_detect::Detector>, DetectError>,
    rec: &recording::Recording,
) -> Result<IndicatorSeries, DetectError> {
    let mut detector = make()?;
    let mut series = IndicatorSeries::new(detector.indicator_names().to_vec(), detector.timing());
    for stretch in rec.stretches() {
        detector.reset();
        series.append(&detector.run(&rec.frames[stretch]))?;
    }
    Ok(series)
}

/// The excitation identified from a healthy recording, with the way out
/// named when it cannot be.
fn identify(
    rec: &recording::Recording,
    vehicle: &CheckedParams,
    bogie: Bogie,
) -> Result<IdentifiedExcitation, String> {
    identify_excitation(
        rec.longest_stretch(),
        rec.sample_rate_hz,
        vehicle,
        bogie,
        &IdentifyConfig::default(),
    )
    .map_err(|e| {
        format!(
            "{e}; `--signatures consistent` simulates them on the thesis track model instead, `--signatures none` skips them"
        )
    })
}

/// Writes the recording's acceleration spectra against the model's
/// prediction from the identified excitation, log10 of each density.
fn write_excitation_svg(path: &Path, id: &IdentifiedExcitation) -> Result<(), String> {
    let mut lines = Vec::new();
    for (k, channel) in ["bounce", "pitch", "roll"].iter().enumerate() {
        for (what, predicted) in [("recording", false), ("model", true)] {
            lines.push(Line {
                label: format!("{channel}, {what}"),
                points: id
                    .acceleration
                    .iter()
                    .map(|b| {
                        let d = if predicted {
                            b.predicted[k]
                        } else {
                            b.measured[k]
                        };
                        (b.frequency_hz, d.max(1e-300).log10())
                    })
                    .collect(),
            });
        }
    }
    Chart {
        title: format!(
            "Identified excitation at {:.1} m/s: recording against the model on the identified track",
            id.speed_mps
        ),
        x_label: "frequency, Hz".into(),
        y_label: "log10 density per Hz (each channel in its units)".into(),
        lines,
        markers: Vec::new(),
    }
    .write_svg(path)
    .map_err(|e| e.to_string())?;
    println!("excitation plot written to {}", path.display());
    Ok(())
}
