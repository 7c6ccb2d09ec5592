//! `railfdi calibrate --input healthy.csv --out calibration.toml`: a thin
//! reader and writer around the library's
//! [`Calibrator`](railfdi_detect::Calibrator), with signatures from
//! [`SimulatedSignatures`].
//!
//! The recording is read one row at a time, once per calibrated bogie (a
//! second time for the per-window rules with memory), so what is kept
//! grows with its windows, not its samples: about 7 MB per hour and bogie
//! (mostly the identification's band periodograms), where the frames
//! alone take 115 MB per hour at 1 kHz. Standard input or a named pipe is
//! copied to a temporary file first.

use std::path::{Path, PathBuf};

use railfdi_detect::calibrator::{BogieReport, Calibrator, CalibratorConfig, DecisionRule};
use railfdi_detect::timeline::Gap;
use railfdi_detect::{DetectError, SignatureSource};
use railfdi_eval::plot::{Chart, Line};
use railfdi_recording::samples as recording;
use railfdi_sim::{IdentifiedExcitation, SignatureTrack, SimulatedSignatures, SPREAD_RUN_S};
use railfdi_vehicle::{Bogie, CheckedParams};

use crate::decision_args::DecisionArgs;
use crate::input::Source;
use crate::scenario::parse_input;

type CliError = Box<dyn std::error::Error>;

/// Frames handed to the calibrator at a time.
const BATCH: usize = 4096;

/// Options of `calibrate`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Healthy recording (CSV: time_s,speed_mps,bounce,pitch,roll[,bounce2,pitch2,roll2];
    /// or Parquet), or `-` for standard input. Read one row at a time, so
    /// memory does not grow with its samples (standard input or a named
    /// pipe is copied to a temporary file). Dropouts restart the windows.
    #[arg(long)]
    input: PathBuf,
    /// Calibration file to write (TOML): one calibration per bogie.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    decision: DecisionArgs,
    /// Calibrate only this bogie: 1 or leading (bounce,pitch,roll), 2 or
    /// trailing (bounce2,...). By default both, when the recording has the
    /// trailing bogie's columns, else the leading one.
    #[arg(long)]
    bogie: Option<Bogie>,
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
    /// Also write an SVG of the identified excitation, of the first
    /// calibrated bogie: the recording's bounce, pitch and roll spectra
    /// against the model's prediction from the identified track (each 4 s
    /// segment at its own speed), and below them each rail's spectrum and
    /// the cross-level's, the banded estimate against what signatures are
    /// simulated on.
    #[arg(long)]
    svg: Option<PathBuf>,
}

pub(crate) fn run(args: &Args) -> Result<(), CliError> {
    if !(args.tolerance.is_finite() && (0.0..0.5).contains(&args.tolerance)) {
        return Err(format!(
            "--tolerance {}: must be a fraction in [0, 0.5) (0.05 for ±5 %)",
            args.tolerance
        )
        .into());
    }
    if !(args.spread_seconds.is_finite() && args.spread_seconds >= railfdi_sim::MIN_SPREAD_RUN_S) {
        return Err(format!(
            "--spread-seconds {}: a spread vehicle's run needs at least {} s",
            args.spread_seconds,
            railfdi_sim::MIN_SPREAD_RUN_S
        )
        .into());
    }
    let vehicle = match &args.vehicle {
        Some(path) => crate::vehicle_file::load(path)?,
        None => CheckedParams::default(),
    };
    let source = Source::new(&args.input)?;
    let bogies = match args.bogie {
        Some(b) => vec![b],
        None if source.has_trailing_bogie() => Bogie::ALL.to_vec(),
        None => vec![Bogie::Leading],
    };
    let sample_rate_hz = source.open(bogies[0])?.sample_rate_hz();
    let signatures = signature_source(args, &vehicle)?;
    let config = CalibratorConfig {
        sample_rate_hz,
        geometry: vehicle.bogie_geometry(),
        bogies: bogies.clone(),
        ..args.decision.calibrator(args.signatures != "none")
    };
    let rule = config.decision;
    let mut calibrator = Calibrator::new(
        config,
        signatures.as_ref().map(|s| s as &dyn SignatureSource),
    )
    .map_err(|e| rule_hint(rule, e))?;
    let mut frames = Vec::new();
    for &bogie in &bogies {
        let read = feed(
            &mut calibrator,
            source.open(bogie)?.at_rate(sample_rate_hz)?,
            bogie,
        )?;
        read.print(bogie, &args.input.display().to_string(), sample_rate_hz);
        frames.push(read.frames);
    }
    if calibrator.needs_replay() {
        calibrator.replay()?;
        for (&bogie, &first) in bogies.iter().zip(&frames) {
            let again = feed(
                &mut calibrator,
                source.open(bogie)?.at_rate(sample_rate_hz)?,
                bogie,
            )?;
            if again.frames != first {
                return Err(format!(
                    "{} changed while it was read: {first} rows, then {}",
                    source.name(),
                    again.frames
                )
                .into());
            }
        }
    }
    let calibrated = calibrator
        .finish()
        .map_err(|e| rule_hint(rule, e))
        .map_err(|e| match e {
            DetectError::Signatures { reason } if reason.contains("spread vehicles") => {
                format!("--tolerance {}: {reason}", args.tolerance).into()
            }
            e => CliError::from(e.to_string()),
        })?;
    for report in &calibrated.reports {
        print_report(report);
    }
    if let (Some(path), Some(s)) = (&args.svg, &signatures) {
        match s.identified().first() {
            Some((_, id)) => write_excitation_svg(path, id)?,
            None => return Err("--svg: the excitation was not identified".into()),
        }
    }
    let text = toml::to_string(&calibrated.calibration.to_stored())?;
    std::fs::write(&args.out, text).map_err(|e| format!("{}: {e}", args.out.display()))?;
    println!(
        "calibration of the {} written to {}",
        match bogies.as_slice() {
            [b] => format!("{b} bogie"),
            _ => "leading and trailing bogies".into(),
        },
        args.out.display()
    );
    Ok(())
}

/// The signature source `--signatures`, `--vehicle`, `--tolerance`,
/// `--spread-seconds` and `--svg` ask for.
fn signature_source(
    args: &Args,
    vehicle: &CheckedParams,
) -> Result<Option<SimulatedSignatures>, CliError> {
    let track = match args.signatures.as_str() {
        "none" if args.svg.is_none() => return Ok(None),
        // only the excitation, for the plot
        "none" => None,
        "identified" => Some(SignatureTrack::Identified),
        kind => Some(SignatureTrack::Thesis(parse_input(kind)?)),
    };
    let name = args
        .vehicle
        .as_ref()
        .map_or("the thesis vehicle".to_string(), |p| {
            format!("the vehicle of {}", p.display())
        });
    let mut s = SimulatedSignatures::new(vehicle.clone(), name);
    s.tolerance = args.tolerance;
    s.spread_seconds = args.spread_seconds;
    s.keep_identified = args.svg.is_some();
    match track {
        Some(t) => s.track = t,
        None => s.simulate = false,
    }
    Ok(Some(s))
}

/// A sequential statistic's error with what it needs named.
fn rule_hint(rule: DecisionRule, e: DetectError) -> DetectError {
    match (rule, e) {
        (DecisionRule::Sequential(s), DetectError::Field { field, reason })
            if s.needs_signatures() =>
        {
            DetectError::Field {
                field,
                reason: format!("{reason}; `--rule chi2-cusum` needs no signatures"),
            }
        }
        (_, e) => e,
    }
}

/// What [`feed`] read of one bogie.
struct Read {
    frames: usize,
    dropouts: usize,
    first_dropout: Option<Gap>,
    longest_stretch: usize,
}

impl Read {
    fn print(&self, bogie: Bogie, name: &str, sample_rate_hz: f64) {
        println!(
            "read {} rows of the {bogie} bogie from {name} ({sample_rate_hz:.0} Hz)",
            self.frames
        );
        if let Some(first) = self.first_dropout {
            println!(
                "{} dropouts (the first from {} s to {} s): windows restart after each; the excitation is identified on the longest stretch without one ({:.1} s)",
                self.dropouts,
                first.from_s,
                first.to_s,
                self.longest_stretch as f64 / sample_rate_hz
            );
        }
    }
}

/// Reads every sample of `samples` into `calibrator` as `bogie`'s frames.
fn feed<R: std::io::Read>(
    calibrator: &mut Calibrator<'_>,
    samples: recording::Samples<R>,
    bogie: Bogie,
) -> Result<Read, CliError> {
    let mut batch = Vec::with_capacity(BATCH);
    let (mut dropouts, mut first_dropout) = (0, None);
    let (mut stretch, mut longest) = (0, 0);
    let frames = recording::each_frame(samples, |_, f, gap| -> Result<(), CliError> {
        if let Some(g) = gap {
            calibrator.push(bogie, &batch)?;
            batch.clear();
            calibrator.gap(bogie)?;
            dropouts += 1;
            first_dropout.get_or_insert(*g);
            longest = longest.max(stretch);
            stretch = 0;
        }
        stretch += 1;
        batch.push(*f);
        if batch.len() == BATCH {
            calibrator.push(bogie, &batch)?;
            batch.clear();
        }
        Ok(())
    })?;
    calibrator.push(bogie, &batch)?;
    Ok(Read {
        frames,
        dropouts,
        first_dropout,
        longest_stretch: longest.max(stretch),
    })
}

fn print_report(report: &BogieReport) {
    if let Some(e) = &report.first_rejected {
        println!(
            "{} bogie: {} frames were gaps (first: {e})",
            report.bogie, report.rejected
        );
    }
    for note in &report.notes {
        println!("{} bogie: {note}", report.bogie);
    }
}

/// The track as identified: per rail and for the cross-level, the banded
/// estimate (what the recording shows through the model: each rail
/// `S_m + S_c/4 ± ρ √(S_m S_c)` of its band's mean, cross-level and
/// correlation) against the spectra signatures are simulated on.
fn track_chart(id: &IdentifiedExcitation) -> Result<Chart, String> {
    let simulated = |w: f64| -> Result<[f64; 3], String> {
        let sm = id
            .vertical
            .spectrum
            .density_distance(w)
            .map_err(|e| e.to_string())?;
        let sc = id
            .cross_level
            .spectrum
            .density_distance(w)
            .map_err(|e| e.to_string())?;
        let joint = id.coherence * (sm * sc).sqrt();
        Ok([sm + sc / 4.0 + joint, sm + sc / 4.0 - joint, sc])
    };
    let banded = |b: &railfdi_sim::BandEstimate| {
        let joint = b.coherence.clamp(-1.0, 1.0) * (b.vertical * b.cross_level).sqrt();
        let half = b.vertical + b.cross_level / 4.0;
        [half + joint, half - joint, b.cross_level]
    };
    let mut lines = Vec::new();
    for (k, what) in ["left rail", "right rail", "cross-level"]
        .iter()
        .enumerate()
    {
        let observed = |b: &&railfdi_sim::BandEstimate| k == 0 || k == 1 || b.cross_level_observed;
        lines.push(Line {
            label: format!("{what}, banded estimate"),
            points: id
                .bands
                .iter()
                .filter(observed)
                .map(|b| (b.omega_rad_per_m, banded(b)[k].max(1e-300).log10()))
                .collect(),
        });
        lines.push(Line {
            label: format!(
                "{what}, simulated on ({})",
                if k == 2 {
                    id.cross_level.estimator.name()
                } else {
                    id.vertical.estimator.name()
                }
            ),
            points: id
                .bands
                .iter()
                .map(|b| {
                    Ok((
                        b.omega_rad_per_m,
                        simulated(b.omega_rad_per_m)?[k].max(1e-300).log10(),
                    ))
                })
                .collect::<Result<_, String>>()?,
        });
    }
    Ok(Chart {
        title: format!(
            "Identified track: each rail and the cross-level (correlation {:+.2} with the mean)",
            id.coherence
        ),
        x_label: "wavenumber, rad/m".into(),
        y_label: "log10 density, m²/(rad/m)".into(),
        lines,
        markers: Vec::new(),
    })
}

/// Writes the recording's acceleration spectra against the model's
/// prediction from the identified excitation, log10 of each density, and
/// below them the track as identified ([`track_chart`]).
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
    let accelerations = Chart {
        title: format!(
            "Identified excitation at {:.1} m/s: recording against the model on the identified track",
            id.speed_mps
        ),
        x_label: "frequency, Hz".into(),
        y_label: "log10 density per Hz (each channel in its units)".into(),
        lines,
        markers: Vec::new(),
    };
    railfdi_eval::plot::write_stacked_svg(&[accelerations, track_chart(id)?], path)
        .map_err(|e| e.to_string())?;
    println!("excitation plot written to {}", path.display());
    Ok(())
}
