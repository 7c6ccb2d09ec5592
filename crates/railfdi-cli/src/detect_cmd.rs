//! `railfdi detect --input run.csv [--calibration FILE] [--detector NAME] [--bogie 2] [--svg FILE]`.

use std::path::{Path, PathBuf};

use railfdi_detect::sequential::{SequentialEvent, SequentialMonitor};
use railfdi_detect::{
    CalibratedSignatures, DetectorCalibration, DetectorConfig, DetectorKind, DetectorSpec,
    IndicatorSeries, StoredCalibration,
};
use railfdi_eval::plot::{Chart, Line};
use railfdi_vehicle::Bogie;

use crate::recording;

/// Options of `detect`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Recording (CSV: time_s,speed_mps,bounce,pitch,roll[,bounce2,pitch2,roll2]).
    #[arg(long)]
    input: PathBuf,
    /// Calibration from `railfdi calibrate`; the detector it describes
    /// (kind, window, prefilter) reads the recording. Without it only
    /// indicator levels are printed.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Detector (default: the calibration's, else ccf_coefficient).
    #[arg(long)]
    detector: Option<DetectorKind>,
    /// Bogie whose columns to read: 1 or 2 (default: the calibration's, else 1).
    #[arg(long)]
    bogie: Option<Bogie>,
    /// Write the indicators over time as an SVG chart.
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// Reads and checks a calibration file against the detector it names.
pub(crate) fn load_calibration(path: &Path) -> Result<DetectorCalibration, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_calibration(path, &text)
}

/// Checks the calibration file `path` whose contents are `text`.
pub(crate) fn parse_calibration(path: &Path, text: &str) -> Result<DetectorCalibration, String> {
    let stored: StoredCalibration = crate::toml_text::parse(path, text).map_err(|e| {
        format!(
            "{e} (expected a calibration written by `railfdi calibrate` of this version, with [detector], [decision] and [baseline] sections)"
        )
    })?;
    DetectorCalibration::try_from(stored).map_err(|e| format!("{}: {e}", path.display()))
}

pub(crate) fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let calibration = args
        .calibration
        .as_deref()
        .map(load_calibration)
        .transpose()?;
    if let (Some(d), Some(c)) = (args.detector, &calibration) {
        if d != c.spec().kind {
            return Err(format!(
                "--detector {d} but the calibration is for {}",
                c.spec().kind
            )
            .into());
        }
    }
    let bogie = args
        .bogie
        .or(calibration.as_ref().map(DetectorCalibration::bogie))
        .unwrap_or(Bogie::Leading);
    let rec = recording::read(&args.input, bogie)?;
    let spec = match &calibration {
        Some(c) => {
            let fs = c.spec().config.sample_rate_hz;
            if (fs / rec.sample_rate_hz - 1.0).abs() > 0.01 {
                return Err(format!(
                    "the recording is sampled at {:.1} Hz, the calibration at {fs:.1} Hz",
                    rec.sample_rate_hz
                )
                .into());
            }
            *c.spec()
        }
        None => DetectorSpec::with_default_prefilter(
            args.detector.unwrap_or(DetectorKind::CcfCoefficient),
            DetectorConfig {
                sample_rate_hz: rec.sample_rate_hz,
                ..DetectorConfig::default()
            },
        ),
    };
    let series = spec.build()?.run(&rec.frames);
    println!(
        "read {} rows from {} ({:.1} s at {:.0} Hz, {bogie} bogie); {} detector, {} s window; {} indicator rows; {} gap frames",
        rec.frames.len(),
        args.input.display(),
        rec.frames.len() as f64 / rec.sample_rate_hz,
        rec.sample_rate_hz,
        spec.kind,
        spec.config.window_s,
        series.len(),
        series.gaps.len()
    );
    for (i, e) in series.gaps.iter().take(5) {
        println!("  gap at row {}: {e}", i + 2);
    }
    if series.is_empty() {
        return Err(format!(
            "no indicator row from {} frames ({} of them gaps): the {} detector needs {:.1} s of consecutive usable frames (speed >= {} m/s, accelerations finite and within ±{:e}) before its first indicator",
            rec.frames.len(),
            series.gaps.len(),
            spec.kind,
            series.timing.settle_s(),
            spec.config.min_speed_mps,
            railfdi_detect::MAX_ACCELERATION
        )
        .into());
    }
    let alarm_times = match &calibration {
        None => {
            let (mean, _) = series.mean_between(0.0, f64::INFINITY);
            println!(
                "{} (no calibration: indicator means over the record)",
                spec.kind
            );
            for (n, m) in series.names.iter().zip(mean) {
                println!("  {n} = {m:.4}");
            }
            Vec::new()
        }
        Some(c) => match c.sequential_monitor() {
            Some(monitor) => report_events(c, monitor?, &series)?,
            None => report_alarms(c, &series)?,
        },
    };
    if let Some(path) = &args.svg {
        write_chart(path, &args.input, spec.kind, &series, alarm_times)?;
        println!("chart written to {}", path.display());
    }
    Ok(())
}

/// Prints the events of the sequential decision, the isolation by
/// signature distance after the first alarm, and a summary; returns the
/// alarm times.
fn report_events(
    c: &DetectorCalibration,
    mut monitor: SequentialMonitor,
    series: &IndicatorSeries,
) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    let events = monitor.scan(series)?;
    let q = monitor.calibration();
    let (lo, hi) = q.schedule.range_mps();
    let mut alarms = Vec::new();
    for e in &events {
        match e {
            SequentialEvent::Alarm(a) => {
                let fault = a.fault.map_or(String::new(), |(corner, remaining)| {
                    format!(
                        "; most likely the {corner} damper with about {:.0} % damping left",
                        100.0 * remaining
                    )
                });
                println!(
                    "alarm at {:.3} s: {} {:.1} (threshold {:.2}) at {:.1} m/s, rising since {:.1} s{fault}",
                    a.time_s, q.statistic, a.statistic, q.threshold, a.speed_mps, a.onset_s
                );
                alarms.push(a.time_s);
            }
            SequentialEvent::Cleared {
                time_s, statistic, ..
            } => println!(
                "cleared at {time_s:.3} s: {} back to {statistic:.1}",
                q.statistic
            ),
            SequentialEvent::SpeedOutOfRange {
                time_s, speed_mps, ..
            } => println!(
                "speed {speed_mps:.1} m/s at {time_s:.3} s is outside the calibrated {lo:.1}-{hi:.1} m/s: not monitored until it returns"
            ),
            SequentialEvent::SpeedInRange {
                time_s, speed_mps, ..
            } => println!("speed back in range at {time_s:.3} s ({speed_mps:.1} m/s)"),
        }
    }
    if let (Some(first), Some(sig)) = (alarms.first(), c.signatures()) {
        print_isolation(sig, series, *first)?;
    }
    println!(
        "{} alarms; {} blocks of {} s monitored, {} outside the calibrated speeds; {}",
        alarms.len(),
        monitor.blocks_used(),
        q.timing.window_s,
        monitor.blocks_out_of_range(),
        q.summary()
    );
    Ok(alarms)
}

/// Prints the isolation by distance to the signature curves from the rows
/// after `from_s`.
fn print_isolation(
    sig: &CalibratedSignatures,
    series: &IndicatorSeries,
    from_s: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    match sig.signatures.isolate_after(series, from_s)? {
        None => println!("isolation: the record ends less than a window after the alarm"),
        Some(found) => {
            let iso = found.isolation;
            println!(
                "isolated: {} damper, remaining damping about {:.0} % (from {} rows after {:.1} s; distance {:.1} vs next {:.1})",
                iso.corner,
                100.0 * iso.remaining,
                found.rows,
                found.from_s,
                iso.distance,
                iso.runner_up_distance
            );
        }
    }
    Ok(())
}

/// Prints the alarms and the isolation after the first; returns the alarm
/// times.
fn report_alarms(
    c: &DetectorCalibration,
    series: &IndicatorSeries,
) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    let cal = c.calibration();
    let alarms = c.monitor()?.scan(series)?;
    if alarms.is_empty() {
        println!("no alarm (threshold {:.2})", cal.threshold);
    }
    for a in &alarms {
        println!(
            "alarm at {:.3} s: largest deviation on {}, statistic {:.1} (threshold {:.2}, rule {})",
            a.time_s, a.indicator, a.statistic, cal.threshold, cal.rule
        );
    }
    if let (Some(first), Some(sig)) = (alarms.first(), c.signatures()) {
        print_isolation(sig, series, first.time_s)?;
    }
    Ok(alarms.iter().map(|a| a.time_s).collect())
}

fn write_chart(
    path: &Path,
    input: &Path,
    kind: DetectorKind,
    series: &IndicatorSeries,
    markers: Vec<f64>,
) -> Result<(), Box<dyn std::error::Error>> {
    let lines = series
        .names
        .iter()
        .map(|n| {
            let col = series.column(n).unwrap_or_default();
            Line {
                label: n.clone(),
                points: (0..series.len())
                    .map(|r| (series.time_s(r), col[r]))
                    .collect(),
            }
        })
        .collect();
    Chart {
        title: format!("{}: {kind} (dashed: alarms)", input.display()),
        x_label: "time, s".into(),
        y_label: "indicator".into(),
        lines,
        markers,
    }
    .write_svg(path)?;
    Ok(())
}
