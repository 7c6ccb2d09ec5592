//! `railfdi detect --input run.csv [--calibration FILE] [--detector NAME] [--bogie 2] [--svg FILE]`.

use std::path::{Path, PathBuf};

use railfdi_detect::pipeline::{Event, Pipeline};
use railfdi_detect::{
    DetectError, DetectorCalibration, DetectorConfig, DetectorKind, DetectorSpec, Finding, Monitor,
    StoredCalibration, StoredVehicleCalibration, VehicleCalibration,
};
use railfdi_eval::plot::{Chart, Line};
use railfdi_recording::table::NumberTableWriter;
use railfdi_recording::{EventRecorder, FleetEvent, FleetReport};
use railfdi_vehicle::Bogie;

use crate::input::Source;

/// Options of `detect`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Recording (CSV: time_s,speed_mps,bounce,pitch,roll[,bounce2,pitch2,roll2]),
    /// or `-` for standard input. Read one row at a time: events are
    /// printed as they happen, memory does not grow with the length.
    /// Timestamp jitter within half a step is accepted; a longer step is a
    /// dropout (windows restart, it is reported).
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
    /// Bogie whose columns to read: 1 or 2 (default: every bogie of the
    /// calibration, else 1).
    #[arg(long)]
    bogie: Option<Bogie>,
    /// Write the indicators over time as an SVG chart.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Write the events (alarms, clearances, dropouts, rejected stretches,
    /// speed-range changes) as a table: Parquet for a `.parquet` name,
    /// else CSV; the columns of `railfdi fleet --events`.
    #[arg(long)]
    events: Option<PathBuf>,
    /// Write the record's summary row (the columns of `railfdi fleet
    /// --summary`).
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write every indicator row (time_s, speed_mps, then the indicators),
    /// streamed: Parquet for a `.parquet` name, else CSV.
    #[arg(long)]
    indicators: Option<PathBuf>,
    /// The vehicle_id in the tables (default: the long-form file's, else
    /// the file's name without extension).
    #[arg(long)]
    vehicle_id: Option<String>,
}

/// What a calibration file must hold, for messages.
const CALIBRATION_FORM: &str = "expected a calibration written by `railfdi calibrate` of this version: a [[bogies]] table per bogie, each with [bogies.detector], [bogies.decision] and [bogies.baseline]";

/// Reads and checks a calibration file against the detector it names.
pub(crate) fn load_calibration(path: &Path) -> Result<VehicleCalibration, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_calibration(path, &text)
}

/// Checks the calibration file `path` whose contents are `text`: a
/// vehicle's (`[[bogies]]`), or one bogie's (`bogie`, `[detector]`, ...
/// at the top).
pub(crate) fn parse_calibration(path: &Path, text: &str) -> Result<VehicleCalibration, String> {
    let one_bogie = text
        .parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("bogie") && !t.contains_key("bogies"));
    let checked = if one_bogie {
        let stored: StoredCalibration =
            crate::toml_text::parse(path, text).map_err(|e| format!("{e} ({CALIBRATION_FORM})"))?;
        DetectorCalibration::try_from(stored).map(VehicleCalibration::from)
    } else {
        let stored: StoredVehicleCalibration =
            crate::toml_text::parse(path, text).map_err(|e| format!("{e} ({CALIBRATION_FORM})"))?;
        VehicleCalibration::try_from(stored)
    };
    checked.map_err(|e| format!("{}: {e}", path.display()))
}

/// The runs of a record: a calibrated vehicle's monitor, or one bogie's
/// indicator levels.
enum Runs {
    Calibrated(Monitor),
    Levels(Box<Pipeline>),
}

impl Runs {
    fn pipeline(&self, bogie: Bogie) -> &Pipeline {
        match self {
            Runs::Calibrated(m) => m.pipeline(bogie).expect("a monitored bogie"),
            Runs::Levels(p) => p,
        }
    }

    fn push(
        &mut self,
        bogie: Bogie,
        time_s: f64,
        frame: &railfdi_detect::Frame,
        events: &mut Vec<Event>,
    ) -> Result<bool, DetectError> {
        match self {
            Runs::Calibrated(m) => m.push(bogie, time_s, frame, events),
            Runs::Levels(p) => p.push(time_s, frame, events),
        }
    }
}

pub(crate) fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let calibration = args
        .calibration
        .as_deref()
        .map(load_calibration)
        .transpose()?;
    let calibration = match (args.bogie, calibration) {
        (Some(b), Some(c)) => Some(c.restricted(b).map_err(|e| {
            format!(
                "--bogie {b}: {}",
                match e {
                    DetectError::Field { reason, .. } => reason,
                    e => e.to_string(),
                }
            )
        })?),
        (_, c) => c,
    };
    if let (Some(d), Some(c)) = (args.detector, &calibration) {
        if d != c.spec().kind {
            return Err(format!(
                "--detector {d} but the calibration is for {}",
                c.spec().kind
            )
            .into());
        }
    }
    let source = Source::new(&args.input)?;
    let bogies: Vec<Bogie> = match &calibration {
        Some(c) => c.bogies().iter().map(DetectorCalibration::bogie).collect(),
        None => vec![args.bogie.unwrap_or(Bogie::Leading)],
    };
    if bogies.len() > 1 && (args.svg.is_some() || args.indicators.is_some()) {
        return Err("--svg and --indicators draw one bogie's indicators: the calibration has both bogies, so name one with --bogie 1 or --bogie 2".into());
    }
    let mut runs = match &calibration {
        Some(c) => Runs::Calibrated(Monitor::new(c)?),
        None => {
            let samples = source.open(bogies[0])?;
            let spec = DetectorSpec::with_default_prefilter(
                args.detector.unwrap_or(DetectorKind::CcfCoefficient),
                DetectorConfig {
                    sample_rate_hz: samples.sample_rate_hz(),
                    ..DetectorConfig::default()
                },
            );
            Runs::Levels(Box::new(Pipeline::uncalibrated(spec)?))
        }
    };
    let mut tables = FleetReport {
        events: Vec::new(),
        summaries: Vec::new(),
    };
    let mut read = Vec::new();
    for &bogie in &bogies {
        read.push(detect_bogie(args, &source, bogie, &mut runs, &mut tables)?);
    }
    if let Runs::Calibrated(m) = &runs {
        // the vehicle's finding, in the tables as the fleet job has it
        let finding = m.finding();
        let vehicle_id = read.first().map_or("-", |(v, _)| v.as_str());
        let end_s = read.iter().map(|(_, t)| *t).fold(f64::MIN, f64::max);
        tables.summaries = std::mem::take(&mut tables.summaries)
            .into_iter()
            .map(|s| s.with_finding(&finding))
            .collect();
        tables
            .events
            .push(FleetEvent::finding(vehicle_id, &finding, end_s));
    }
    if let Some(path) = &args.events {
        tables.events_table().write(path)?;
        println!("events written to {}", path.display());
    }
    if let Some(path) = &args.summary {
        tables.summary_table().write(path)?;
        println!("summary written to {}", path.display());
    }
    if let (Runs::Calibrated(m), true) = (&runs, bogies.len() > 1) {
        print_finding(&m.finding());
    }
    Ok(())
}

/// Prints what the vehicle's monitoring found.
fn print_finding(finding: &Finding) {
    match finding {
        Finding::Healthy => println!("vehicle: no alarm on either bogie"),
        Finding::Alarm {
            bogie,
            time_s,
            isolation: Some((damper, found)),
        } => println!(
            "vehicle: alarm on the {bogie} bogie at {time_s:.1} s; the {} damper of the {bogie} bogie, remaining damping about {:.0} % (95 %: {:.0}-{:.0} %)",
            damper.corner,
            100.0 * found.isolation.remaining,
            100.0 * found.remaining_interval.0,
            100.0 * found.remaining_interval.1
        ),
        Finding::Alarm { bogie, time_s, .. } => {
            println!("vehicle: alarm on the {bogie} bogie at {time_s:.1} s; not isolated")
        }
        Finding::NoSingleDamper { times_s } => println!(
            "vehicle: both bogies alarmed (leading at {:.1} s, trailing at {:.1} s): no single damper explains the change",
            times_s[0], times_s[1]
        ),
    }
}

/// Reads `bogie`'s columns of the recording through `runs`, printing its
/// events and summary and adding its rows to `tables`. Returns the
/// vehicle's id and the last sample's time.
fn detect_bogie(
    args: &Args,
    source: &Source,
    bogie: Bogie,
    runs: &mut Runs,
    tables: &mut FleetReport,
) -> Result<(String, f64), Box<dyn std::error::Error>> {
    let spec = *runs.pipeline(bogie).spec();
    let mut samples = source.open(bogie)?;
    if let Runs::Calibrated(_) = runs {
        samples = samples.at_rate(spec.config.sample_rate_hz)?;
    }
    println!(
        "reading {} ({bogie} bogie, {:.0} Hz); {} detector, {} s window",
        samples.name(),
        samples.sample_rate_hz(),
        spec.kind,
        spec.config.window_s
    );
    let mut chart = args.svg.as_ref().map(|_| Decimated::new(CHART_POINTS));
    let mut indicators = args
        .indicators
        .as_deref()
        .map(|path| {
            let mut names = vec!["time_s".to_string(), "speed_mps".to_string()];
            names.extend_from_slice(runs.pipeline(bogie).indicator_names());
            NumberTableWriter::create(path, &names)
        })
        .transpose()?;
    let mut line = Vec::new();
    let vehicle_id = args.vehicle_id.clone().unwrap_or_else(|| {
        samples.vehicle_id().unwrap_or_else(|| {
            args.input
                .file_stem()
                .map_or("-".into(), |s| s.to_string_lossy().into_owned())
        })
    });
    let mut recorder = EventRecorder::new(&vehicle_id, i64::from(bogie.number()));
    let mut alarm_times = Vec::new();
    let mut events = Vec::new();
    while let Some(s) = samples.next_sample()? {
        events.clear();
        let row = runs
            .push(bogie, s.time_s, &s.frame, &mut events)
            .map_err(|e| match e {
                DetectError::Timeline(e) => samples.time_error(s.line, e).to_string(),
                e => e.to_string(),
            })?;
        let run = runs.pipeline(bogie);
        for e in &events {
            if let Event::Alarm(a) = e {
                alarm_times.push(a.time_s);
            }
            print_event(run, e, s.line);
        }
        if args.events.is_some() {
            recorder.record(&events, s.time_s, |e| tables.events.push(e));
        }
        if row {
            let (t, v) = run.last_row();
            if let Some(c) = &mut chart {
                c.push(t, v);
            }
            if let Some(w) = &mut indicators {
                line.clear();
                line.extend_from_slice(&[t, s.frame.speed_mps]);
                line.extend_from_slice(v);
                w.push(&line)?;
            }
        }
    }
    if let Some(w) = indicators {
        w.finish()?;
    }
    let run = runs.pipeline(bogie);
    let summary = run.summary();
    tables.summaries.push(recorder.summary(&summary));
    let (start, end) = summary.span_s.unwrap_or((0.0, 0.0));
    println!(
        "read {} rows from {} ({:.1} s at {:.0} Hz, {bogie} bogie); {} indicator rows; {} gap frames; {} dropouts ({} frames missing)",
        summary.samples,
        samples.name(),
        end - start,
        samples.sample_rate_hz(),
        summary.rows,
        summary.rejected,
        summary.dropouts,
        summary.missing_frames
    );
    if summary.rows == 0 {
        return Err(format!(
            "no indicator row from {} frames ({} of them gaps, {} dropouts): the {} detector needs {:.1} s of consecutive usable frames (speed >= {} m/s, accelerations finite and within ±{:e}) before its first indicator",
            summary.samples,
            summary.rejected,
            summary.dropouts,
            spec.kind,
            run.settle_s(),
            spec.config.min_speed_mps,
            railfdi_detect::MAX_ACCELERATION
        )
        .into());
    }
    if let Some(monitor) = run.sequential() {
        let q = monitor.calibration();
        println!(
            "{} alarms; {} blocks of {} s monitored, {} outside the calibrated speeds, {} left out as transients; {}",
            summary.alarms,
            monitor.blocks_used(),
            q.timing.window_s,
            monitor.blocks_out_of_range(),
            monitor.blocks_transient(),
            q.summary()
        );
    } else if let Some(monitor) = run.window_monitor() {
        if summary.alarms == 0 {
            println!(
                "no alarm (threshold {:.2})",
                monitor.calibration().threshold
            );
        }
    } else {
        println!(
            "{} (no calibration: indicator means over the record)",
            spec.kind
        );
        for (n, m) in run.indicator_names().iter().zip(&summary.means) {
            println!("  {n} = {m:.4}");
        }
    }
    if summary.first_alarm_s.is_some() && run.has_signatures() {
        match summary.isolation {
            None => println!("isolation: the record ends less than a window after the alarm"),
            Some(found) => {
                let iso = found.isolation;
                println!(
                    "isolated: {} damper, remaining damping about {:.0} % (95 %: {:.0}-{:.0} %; from {} rows after {:.1} s; distance {:.1} vs next {:.1})",
                    iso.corner,
                    100.0 * iso.remaining,
                    100.0 * found.remaining_interval.0,
                    100.0 * found.remaining_interval.1,
                    found.rows,
                    found.from_s,
                    iso.distance,
                    iso.runner_up_distance
                );
            }
        }
    }
    if let (Some(path), Some(c)) = (&args.svg, chart) {
        write_chart(
            path,
            samples.name(),
            spec.kind,
            run.indicator_names(),
            c,
            alarm_times,
        )?;
        println!("chart written to {}", path.display());
    }
    Ok((vehicle_id, end))
}

/// Points of the chart at most: beyond, every other one is dropped.
const CHART_POINTS: usize = 4096;

/// Gap frames named one by one; the rest are counted in the summary.
const GAPS_NAMED: usize = 5;

/// Prints one event of the sample on `line`.
fn print_event(run: &Pipeline, e: &Event, line: u64) {
    match e {
        Event::Dropout { gap } => println!(
            "dropout at line {line}: no samples from {} s to {} s ({} frames missing); windows restart",
            gap.from_s, gap.to_s, gap.missing
        ),
        Event::Rejected { error } => {
            if run.rejected() <= GAPS_NAMED {
                println!("gap at line {line}: {error}");
            }
        }
        Event::Alarm(a) => match (&a.indicator, run.window_monitor(), run.sequential()) {
            (Some(indicator), Some(m), _) => println!(
                "alarm at {:.3} s: largest deviation on {indicator}, statistic {:.1} (threshold {:.2}, rule {})",
                a.time_s,
                a.statistic,
                a.threshold,
                m.calibration().rule
            ),
            (_, _, Some(m)) => {
                let fault = a.fault.map_or(String::new(), |(corner, remaining)| {
                    format!(
                        "; most likely the {corner} damper with about {:.0} % damping left",
                        100.0 * remaining
                    )
                });
                let speed = if a.speed_predicted {
                    "a speed not recorded in calibration, its healthy baseline predicted from the vehicle model"
                } else {
                    "a recorded speed"
                };
                println!(
                    "alarm at {:.3} s: {} {:.1} (threshold {:.2}) at {:.1} m/s ({speed}), rising since {:.1} s{fault}",
                    a.time_s,
                    m.calibration().statistic,
                    a.statistic,
                    a.threshold,
                    a.speed_mps,
                    a.onset_s.unwrap_or(a.time_s)
                );
            }
            _ => println!("alarm at {:.3} s: statistic {:.1}", a.time_s, a.statistic),
        },
        Event::Cleared { time_s, statistic } => {
            let name = run
                .sequential()
                .map_or(String::new(), |m| m.calibration().statistic.to_string());
            println!("cleared at {time_s:.3} s: {name} back to {statistic:.1}");
        }
        Event::SpeedOutOfRange { time_s, speed_mps } => {
            let schedule = run.sequential().map(|m| &m.calibration().schedule);
            let (lo, hi) = schedule.map_or((0.0, 0.0), |s| s.range_mps());
            let predicted = match schedule.and_then(|s| s.predicted_mps()) {
                Some((a, b)) => format!(", predicted {a:.1}-{b:.1} m/s"),
                None => String::new(),
            };
            println!(
                "speed {speed_mps:.1} m/s at {time_s:.3} s is outside the calibrated speeds (recorded {lo:.1}-{hi:.1} m/s{predicted}): not monitored until it returns"
            );
        }
        Event::SpeedInRange { time_s, speed_mps } => {
            println!("speed back in range at {time_s:.3} s ({speed_mps:.1} m/s)")
        }
        Event::Transient {
            time_s,
            blocks,
            unexplained,
        } => {
            let level = run
                .sequential()
                .map_or(f64::NAN, |m| m.calibration().transient.level);
            println!(
                "transient at {time_s:.3} s: {blocks} block(s) that no damper fault explains (distance {unexplained:.1}, gate {level:.1}; a rail defect, say), left out of the statistic"
            )
        }
        Event::Estimate { time_s, isolation } => {
            let (lo, hi) = isolation.remaining_interval;
            println!(
                "estimate at {time_s:.3} s: {} damper, remaining damping about {:.0} % (95 %: {:.0}-{:.0} %) from {} rows",
                isolation.isolation.corner,
                100.0 * isolation.isolation.remaining,
                100.0 * lo,
                100.0 * hi,
                isolation.rows
            )
        }
    }
}

/// Rows kept for a chart in bounded memory: every `stride`-th row, the
/// stride doubling (and every other kept row dropped) when full.
struct Decimated {
    cap: usize,
    stride: usize,
    seen: usize,
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
}

impl Decimated {
    fn new(cap: usize) -> Self {
        Self {
            cap,
            stride: 1,
            seen: 0,
            times: Vec::new(),
            values: Vec::new(),
        }
    }

    fn push(&mut self, time_s: f64, v: &[f64]) {
        if self.seen.is_multiple_of(self.stride) {
            if self.times.len() == self.cap {
                let keep = |i: &usize| i.is_multiple_of(2);
                self.times = (0..self.times.len())
                    .filter(keep)
                    .map(|i| self.times[i])
                    .collect();
                self.values = std::mem::take(&mut self.values)
                    .into_iter()
                    .enumerate()
                    .filter(|(i, _)| keep(i))
                    .map(|(_, r)| r)
                    .collect();
                self.stride *= 2;
            }
            if self.seen.is_multiple_of(self.stride) {
                self.times.push(time_s);
                self.values.push(v.to_vec());
            }
        }
        self.seen += 1;
    }
}

fn write_chart(
    path: &Path,
    input: &str,
    kind: DetectorKind,
    names: &[String],
    rows: Decimated,
    markers: Vec<f64>,
) -> Result<(), Box<dyn std::error::Error>> {
    let lines = names
        .iter()
        .enumerate()
        .map(|(i, n)| Line {
            label: n.clone(),
            points: rows
                .times
                .iter()
                .zip(&rows.values)
                .map(|(t, v)| (*t, v[i]))
                .collect(),
        })
        .collect();
    Chart {
        title: format!("{input}: {kind} (dashed: alarms)"),
        x_label: "time, s".into(),
        y_label: "indicator".into(),
        lines,
        markers,
    }
    .write_svg(path)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::Decimated;

    #[test]
    fn a_chart_keeps_bounded_evenly_spaced_points_over_the_whole_record() {
        for n in [10usize, 100, 1000, 123_457] {
            let mut d = Decimated::new(64);
            for k in 0..n {
                d.push(k as f64, &[k as f64]);
            }
            assert!(d.times.len() <= 64, "{n}: {}", d.times.len());
            assert!(d.times.len() > 32 || d.times.len() == n, "{n}");
            assert_eq!(d.times[0], 0.0);
            let step = d.times[1] - d.times[0];
            assert!(d.times.windows(2).all(|w| w[1] - w[0] == step), "{n}");
            // the last point is within one stride of the end
            let last = d.times[d.times.len() - 1];
            assert!(last > (n - 1) as f64 - step - 1e-9, "{n}: {last}");
            assert!(d.values.iter().zip(&d.times).all(|(v, t)| v[0] == *t));
        }
    }
}
