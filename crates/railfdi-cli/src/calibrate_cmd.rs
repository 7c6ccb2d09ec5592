//! `railfdi calibrate --input healthy.csv --out calibration.toml`.
//!
//! The recording is read twice, one row at a time: the first pass
//! estimates the baseline and keeps one indicator row per window for a
//! sequential fit; the second fits the per-window threshold against that
//! baseline and identifies the excitation on the longest stretch without a
//! dropout. What is kept grows with the recording's windows, not its
//! samples: about 7 MB per hour (mostly the identification's band
//! periodograms), where the frames alone take 115 MB per hour at 1 kHz.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use railfdi_detect::decision::{BaselineBuilder, WindowFit};
use railfdi_detect::sequential::{
    BlockCollector, SequentialCalibration, SequentialConfig, Statistic,
};
use railfdi_detect::timeline::Gap;
use railfdi_detect::{
    CalibratedSignatures, DetectError, DetectorCalibration, DetectorConfig, DetectorKind,
    DetectorSpec, Rule, SignatureFamily, DEFAULT_SPREAD_RIDGE,
};
use railfdi_eval::plot::{Chart, Line};
use railfdi_sim::{
    signature_speeds_mps, ExcitationEstimator, IdentifiedExcitation, IdentifyConfig, Scenario,
    SignatureRuns, SpreadRuns, MIN_SPREAD_RUN_S, SIGNATURE_SEED, SPREAD_RUN_S, SPREAD_VEHICLES,
};
use railfdi_vehicle::{Bogie, CheckedParams};

use railfdi_recording::samples as recording;

type CliError = Box<dyn std::error::Error>;
use crate::scenario::parse_input;

/// Options of `calibrate`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Healthy recording (CSV: time_s,speed_mps,bounce,pitch,roll[,bounce2,pitch2,roll2];
    /// or Parquet), or `-` for standard input. Read twice, one row at a
    /// time, so memory does not grow with its samples (standard input or a
    /// named pipe is copied to a temporary file). Dropouts restart the windows.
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
    /// Manufacturing tolerance of the vehicle's primary springs and
    /// dampers, ± fraction: the signatures are adapted to this vehicle,
    /// its healthy offset from the simulated healthy point carried into
    /// every fault point by a map fitted on vehicles spread within it (0:
    /// the nominal vehicle's signatures).
    #[arg(long, default_value_t = 0.05)]
    tolerance: f64,
    /// Length of each run of the vehicles the spread map is fitted on, s
    /// (at least 5): shorter is quicker, a little less exact.
    #[arg(long, default_value_t = SPREAD_RUN_S)]
    spread_seconds: f64,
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
    if !(args.tolerance.is_finite() && (0.0..0.5).contains(&args.tolerance)) {
        return Err(format!(
            "--tolerance {}: must be a fraction in [0, 0.5) (0.05 for ±5 %)",
            args.tolerance
        )
        .into());
    }
    if !(args.spread_seconds.is_finite() && args.spread_seconds >= MIN_SPREAD_RUN_S) {
        return Err(format!(
            "--spread-seconds {}: a spread vehicle's run needs at least {MIN_SPREAD_RUN_S} s",
            args.spread_seconds
        )
        .into());
    }
    let vehicle = match &args.vehicle {
        Some(path) => crate::vehicle_file::load(path)?,
        None => CheckedParams::default(),
    };
    // two passes over the recording (the per-window fit thresholds
    // deviations from a baseline of the whole record), so nothing of it is
    // held but per-window summaries; standard input is copied to a
    // temporary file on the first
    let mut source = Source::new(&args.input)?;
    let samples = source.first_pass(args.bogie)?;
    let sample_rate_hz = samples.sample_rate_hz();
    let spec = DetectorSpec::with_default_prefilter(
        args.detector,
        DetectorConfig {
            sample_rate_hz,
            window_s: args.window_s,
            ..DetectorConfig::for_geometry(vehicle.bogie_geometry())
        },
    );
    let make = || spec.build();
    let mut detector = make()?;
    let names = detector.indicator_names().to_vec();
    let timing = detector.timing();
    let sequential_rule = matches!(args.rule, Decision::Sequential(_));
    // first pass: the baseline, the blocks of a sequential fit, the
    // dropouts and the speed
    let mut baseline = BaselineBuilder::new(names.clone());
    let mut blocks = BlockCollector::new(&timing);
    let mut after_gaps = Vec::new();
    let mut first_gap: Option<Gap> = None;
    let mut rejected = 0usize;
    let mut first_rejected: Option<DetectError> = None;
    let mut speed_sum = 0.0;
    // speeds of the indicator rows, for the signatures they call for
    let mut row_speeds = SpeedCounts::default();
    let frames = recording::each_frame(samples, |i, f, gap| -> Result<(), CliError> {
        if let Some(g) = gap {
            after_gaps.push(i);
            first_gap.get_or_insert(*g);
            detector.reset();
        }
        speed_sum += f.speed_mps;
        match detector.push(f) {
            Ok(Some(v)) => {
                baseline.push(v);
                row_speeds.push(f.speed_mps);
                if sequential_rule {
                    blocks.push(i, f.speed_mps, v);
                }
            }
            Ok(None) => {}
            Err(e) => {
                rejected += 1;
                first_rejected.get_or_insert(e);
            }
        }
        Ok(())
    })?;
    println!(
        "read {frames} rows from {} ({sample_rate_hz:.0} Hz)",
        args.input.display(),
    );
    let longest = recording::longest_stretch(&after_gaps, frames);
    if let Some(first) = first_gap {
        println!(
            "{} dropouts (the first from {} s to {} s): windows restart after each; the excitation is identified on the longest stretch without one ({:.1} s)",
            after_gaps.len(),
            first.from_s,
            first.to_s,
            longest.len() as f64 / sample_rate_hz
        );
    }
    if let Some(e) = &first_rejected {
        println!("{rejected} frames were gaps (first: {e})");
    }
    // the per-window decision: the rule asked for, or the immediate rule
    // beside a sequential statistic (its baseline serves isolation)
    let rule = match args.rule {
        Decision::Window(r) => r,
        Decision::Sequential(_) => Rule::Immediate,
    };
    let baseline = baseline.finish()?;
    // second pass: the per-window fit, and the excitation on the longest
    // stretch
    let mut detector = make()?;
    let mut fit = WindowFit::new(&names, baseline, rule, timing)?;
    let wants_excitation = args.signatures == "identified" || args.svg.is_some();
    let mut estimator = wants_excitation.then(|| {
        ExcitationEstimator::new(
            sample_rate_hz,
            &vehicle,
            args.bogie,
            &IdentifyConfig::default(),
        )
    });
    let again = recording::each_frame(
        source.second_pass(args.bogie)?,
        |i, f, gap| -> Result<(), CliError> {
            if gap.is_some() {
                detector.reset();
            }
            if let Ok(Some(v)) = detector.push(f) {
                fit.push(v);
            }
            if let Some(Ok(e)) = estimator.as_mut().filter(|_| longest.contains(&i)) {
                e.push(f).map_err(identification_error)?;
            }
            Ok(())
        },
    )?;
    if again != frames {
        return Err(format!(
            "{} changed while it was read: {frames} rows, then {again}",
            args.input.display()
        )
        .into());
    }
    let cal = fit.finish(args.false_alarms_per_hour)?;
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
    let mut identified = estimator.map(|e| {
        e.and_then(ExcitationEstimator::finish)
            .map_err(identification_error)
    });
    let mut identify = move || -> Result<IdentifiedExcitation, String> {
        identified
            .take()
            .unwrap_or_else(|| Err("the excitation was not estimated".into()))
    };
    if let (Some(path), false) = (&args.svg, args.signatures == "identified") {
        let id = identify()?;
        println!("identified excitation: {}", id.summary());
        write_excitation_svg(path, &id)?;
    }
    let signatures = match args.signatures.as_str() {
        "none" => None,
        kind => {
            let speed = speed_sum / frames as f64;
            let on = args
                .vehicle
                .as_ref()
                .map_or("the thesis vehicle".to_string(), |p| {
                    format!("the vehicle of {}", p.display())
                });
            let params = vehicle.clone().into_inner();
            let (base, track, mut excitation, family_bases, id) = if kind == "identified" {
                let id = identify()?;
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
                                id.signature_scenario(*v, sample_rate_hz, params.clone())?,
                            ))
                        })
                        .collect::<Result<Vec<_>, railfdi_sim::SimError>>()?
                } else {
                    Vec::new()
                };
                (
                    id.signature_scenario(speed, sample_rate_hz, params)?,
                    format!("the identified track ({})", id.summary()),
                    Some(id.stored()),
                    family_bases,
                    Some(id),
                )
            } else {
                let variant = parse_input(kind)?;
                (
                    Scenario {
                        seed: SIGNATURE_SEED,
                        sample_rate_hz,
                        params,
                        ..Scenario::thesis(speed, variant)?
                    },
                    format!("the thesis track model, {kind} input"),
                    None,
                    Vec::new(),
                    None,
                )
            };
            let levels = [0.75, 0.5, 0.25, 0.0];
            let mut runs = SignatureRuns::simulate(&base, args.bogie, &levels)?;
            // the recording's sensor noise, read off its floor against the
            // healthy signature run on the identified track, goes into
            // every signature run (a clean run's CCF coefficients lie
            // further from zero than a noisy vehicle's)
            let noise = match &id {
                Some(id) => {
                    let sigma = id.sensor_noise(&runs.healthy, sample_rate_hz)?;
                    println!(
                        "sensor noise identified: bounce {:.3e} m/s², pitch {:.3e} rad/s², roll {:.3e} rad/s² (white, from the recording's density over {:.0}-{:.0} Hz above the simulation's; 0 where it does not stand clear of it); added to the signature runs",
                        sigma[0], sigma[1], sigma[2], id.floor_band_hz.0, id.floor_band_hz.1
                    );
                    if let Some(e) = excitation.as_mut() {
                        e.sensor_noise = Some(sigma);
                    }
                    Some(sigma)
                }
                None => None,
            };
            let with_noise = |runs: &mut SignatureRuns, seed: u64| match noise {
                Some(sigma) => runs.add_sensor_noise(sigma, seed),
                None => Ok(()),
            };
            with_noise(&mut runs, SIGNATURE_SEED)?;
            let signatures = runs.signatures(&make)?;
            let family = if family_bases.is_empty() {
                None
            } else {
                let (speeds, members): (Vec<f64>, Vec<_>) = family_bases
                    .iter()
                    .enumerate()
                    .map(|(k, (v, b))| {
                        let mut runs = SignatureRuns::simulate(b, args.bogie, &levels)?;
                        with_noise(&mut runs, SIGNATURE_SEED + 1 + k as u64)?;
                        Ok((*v, runs.signatures(&make)?))
                    })
                    .collect::<Result<Vec<_>, railfdi_sim::SimError>>()?
                    .into_iter()
                    .unzip();
                Some(SignatureFamily::new(speeds, members)?)
            };
            // this vehicle's own signatures: its healthy offset carried
            // into every point over vehicles spread within the tolerance
            let (signatures, family) = if args.tolerance > 0.0 {
                let map = SpreadRuns::simulate(
                    &Scenario {
                        duration_s: args.spread_seconds,
                        ..base.clone()
                    },
                    args.bogie,
                    &levels,
                    args.tolerance,
                    SPREAD_VEHICLES,
                    SIGNATURE_SEED + 100,
                )
                .map_err(|e| format!("--tolerance {}: {e}", args.tolerance))?
                .map(&make, DEFAULT_SPREAD_RIDGE)?;
                let nominal = match &family {
                    Some(f) => f.weighted(&row_speeds.weights(f))?,
                    None => signatures.clone(),
                };
                let shift = map.shift(&nominal, &cal.baseline.mean)?;
                let offset = shift
                    .healthy
                    .iter()
                    .zip(nominal.scale())
                    .map(|(d, s)| (d / s).powi(2))
                    .sum::<f64>()
                    .sqrt();
                println!(
                    "signatures adapted to this vehicle: its healthy point lies {offset:.2} noise units from the simulated one, carried into every fault point by a map fitted on {SPREAD_VEHICLES} vehicles whose primary springs and dampers spread within ±{:.1} %",
                    100.0 * args.tolerance
                );
                let family = family.map(|f| f.shifted(&shift)).transpose()?;
                (shift.apply(&signatures)?, family)
            } else {
                (signatures, family)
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
            let adapted = if args.tolerance > 0.0 {
                format!(
                    ", adapted to this vehicle's healthy running within ±{:.1} %",
                    100.0 * args.tolerance
                )
            } else {
                String::new()
            };
            let source = format!("simulated on {on} {at} on {track}, 75/50/25/0 %{adapted}");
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
            let fitted = SequentialCalibration::fit_blocks(
                &names,
                timing,
                blocks.blocks(),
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

/// How many indicator rows ran at each speed, in bins of
/// [`SpeedCounts::BIN_MPS`].
#[derive(Debug, Default)]
struct SpeedCounts {
    counts: Vec<u64>,
}

impl SpeedCounts {
    const BIN_MPS: f64 = 0.1;

    fn push(&mut self, speed_mps: f64) {
        // the detectors emit rows only at finite speeds above their minimum
        let bin = (speed_mps / Self::BIN_MPS).round().max(0.0) as usize;
        if bin >= self.counts.len() {
            self.counts.resize(bin + 1, 0);
        }
        self.counts[bin] += 1;
    }

    /// The interpolation weights of `family`'s members summed over the
    /// rows (at their bins' speeds).
    fn weights(&self, family: &SignatureFamily) -> Vec<f64> {
        let mut w = vec![0.0; family.members().len()];
        for (bin, n) in self.counts.iter().enumerate() {
            if *n > 0 {
                family.add_weights(bin as f64 * Self::BIN_MPS, *n as f64, &mut w);
            }
        }
        w
    }
}

/// An identification error with the way out named.
fn identification_error(e: railfdi_sim::SimError) -> String {
    format!(
        "{e}; `--signatures consistent` simulates them on the thesis track model instead, `--signatures none` skips them"
    )
}

/// Where the two passes over a recording read it from: its file, or, for
/// what can be read only once (standard input, a named pipe, a process
/// substitution), a copy of it written to a temporary file on the first
/// pass.
struct Source {
    path: PathBuf,
    name: String,
    spool: Option<tempfile::NamedTempFile>,
}

impl Source {
    fn new(path: &Path) -> Result<Self, String> {
        let stdin = path.as_os_str() == "-";
        let once = stdin
            || (path.extension().is_none_or(|e| e != "parquet")
                && std::fs::metadata(path).is_ok_and(|m| !m.is_file()));
        let name = if stdin {
            "standard input".to_string()
        } else {
            path.display().to_string()
        };
        let spool = once
            .then(tempfile::NamedTempFile::new)
            .transpose()
            .map_err(|e| format!("a temporary copy of {name}: {e}"))?;
        Ok(Self {
            path: path.to_path_buf(),
            name,
            spool,
        })
    }

    fn first_pass(
        &mut self,
        bogie: Bogie,
    ) -> Result<recording::Samples<Box<dyn Read>>, Box<dyn std::error::Error>> {
        let name = &self.name;
        let Some(spool) = &self.spool else {
            return Ok(recording::open(&self.path, bogie)?);
        };
        let copy = spool
            .reopen()
            .map_err(|e| format!("a temporary copy of {name}: {e}"))?;
        let input: Box<dyn Read> = if self.path.as_os_str() == "-" {
            Box::new(std::io::stdin().lock())
        } else {
            Box::new(std::fs::File::open(&self.path).map_err(|e| format!("{name}: {e}"))?)
        };
        Ok(recording::Samples::new(
            Box::new(Tee { input, copy }) as Box<dyn Read>,
            name,
            bogie,
        )?)
    }

    fn second_pass(
        &self,
        bogie: Bogie,
    ) -> Result<recording::Samples<Box<dyn Read>>, Box<dyn std::error::Error>> {
        let name = &self.name;
        let Some(spool) = &self.spool else {
            return Ok(recording::open(&self.path, bogie)?);
        };
        let copy = std::fs::File::open(spool.path())
            .map_err(|e| format!("a temporary copy of {name}: {e}"))?;
        Ok(recording::Samples::new(
            Box::new(std::io::BufReader::new(copy)) as Box<dyn Read>,
            name,
            bogie,
        )?)
    }
}

/// A reader that writes a copy of what it reads.
struct Tee<R, W> {
    input: R,
    copy: W,
}

impl<R: Read, W: Write> Read for Tee<R, W> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.input.read(buf)?;
        self.copy.write_all(&buf[..n])?;
        Ok(n)
    }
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
