//! `railfdi detect --input run.csv [--calibration FILE] [--detector NAME] [--bogie 2] [--svg FILE]`.

use std::path::{Path, PathBuf};

use railfdi_detect::sequential::{SequentialCalibration, SequentialEvent, SequentialMonitor};
use railfdi_detect::{
    CalibratedSignatures, DetectError, DetectorCalibration, DetectorConfig, DetectorKind,
    DetectorSpec, Monitor, StoredCalibration,
};
use railfdi_eval::plot::{Chart, Line};
use railfdi_vehicle::Bogie;

use crate::recording;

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
    let mut samples = recording::open(&args.input, bogie)?;
    let spec = match &calibration {
        Some(c) => {
            samples = samples.at_rate(c.spec().config.sample_rate_hz)?;
            *c.spec()
        }
        None => DetectorSpec::with_default_prefilter(
            args.detector.unwrap_or(DetectorKind::CcfCoefficient),
            DetectorConfig {
                sample_rate_hz: samples.sample_rate_hz(),
                ..DetectorConfig::default()
            },
        ),
    };
    let mut detector = spec.build()?;
    let mut decide = match &calibration {
        None => Decide::Levels,
        Some(c) => match c.sequential_monitor() {
            Some(monitor) => Decide::Sequential(Box::new(monitor?), Vec::new()),
            None => Decide::Window(c.monitor()?),
        },
    };
    println!(
        "reading {} ({bogie} bogie, {:.0} Hz); {} detector, {} s window",
        samples.name(),
        samples.sample_rate_hz(),
        spec.kind,
        spec.config.window_s
    );
    let names = detector.indicator_names().to_vec();
    let timing = detector.timing();
    let mut all_rows = RunningMean::new(names.len());
    // the rows after the first alarm and a settle time, for isolation
    let mut after_alarm: Option<(f64, RunningMean)> = None;
    let mut chart = args.svg.as_ref().map(|_| Decimated::new(CHART_POINTS));
    let mut alarm_times = Vec::new();
    let (mut rows, mut gap_frames, mut dropouts) = (0usize, 0usize, 0usize);
    let mut t0 = None;
    while let Some(s) = samples.next_sample()? {
        let t0 = *t0.get_or_insert(s.time_s);
        if let Some(gap) = s.gap {
            detector.reset();
            dropouts += 1;
            println!(
                "dropout at line {}: no samples from {} s to {} s ({} frames missing); windows restart",
                s.line, gap.from_s, gap.to_s, gap.missing
            );
        }
        match detector.push(&s.frame) {
            Ok(Some(v)) => {
                rows += 1;
                all_rows.add(v);
                let time_s = s.index as f64 / timing.sample_rate_hz;
                if let Some((from_s, m)) = &mut after_alarm {
                    if time_s >= *from_s {
                        m.add(v);
                    }
                }
                if let Some(c) = &mut chart {
                    c.push(t0 + time_s, v);
                }
                if let Some(alarm_s) = decide.update(s.index, s.frame.speed_mps, v, t0)? {
                    alarm_times.push(t0 + alarm_s);
                    after_alarm.get_or_insert((
                        alarm_s + timing.settle_s(),
                        RunningMean::new(names.len()),
                    ));
                }
            }
            Ok(None) => {}
            Err(e) => {
                gap_frames += 1;
                if gap_frames <= 5 {
                    println!("gap at line {}: {e}", s.line);
                }
            }
        }
    }
    let frames = samples.rows_read();
    let (start, end) = (
        samples.timeline().start_s().unwrap_or(0.0),
        samples.timeline().end_s().unwrap_or(0.0),
    );
    println!(
        "read {frames} rows from {} ({:.1} s at {:.0} Hz, {bogie} bogie); {} indicator rows; {gap_frames} gap frames; {dropouts} dropouts ({} frames missing)",
        samples.name(),
        end - start,
        samples.sample_rate_hz(),
        rows,
        samples.timeline().missing_frames()
    );
    if rows == 0 {
        return Err(format!(
            "no indicator row from {frames} frames ({gap_frames} of them gaps, {dropouts} dropouts): the {} detector needs {:.1} s of consecutive usable frames (speed >= {} m/s, accelerations finite and within ±{:e}) before its first indicator",
            spec.kind,
            timing.settle_s(),
            spec.config.min_speed_mps,
            railfdi_detect::MAX_ACCELERATION
        )
        .into());
    }
    match (&calibration, &decide) {
        (None, _) => {
            println!(
                "{} (no calibration: indicator means over the record)",
                spec.kind
            );
            for (n, m) in names.iter().zip(all_rows.mean()) {
                println!("  {n} = {m:.4}");
            }
        }
        (Some(c), Decide::Window(_)) if alarm_times.is_empty() => {
            println!("no alarm (threshold {:.2})", c.calibration().threshold);
        }
        (Some(_), Decide::Sequential(monitor, _)) => {
            let q = monitor.calibration();
            println!(
                "{} alarms; {} blocks of {} s monitored, {} outside the calibrated speeds; {}",
                alarm_times.len(),
                monitor.blocks_used(),
                q.timing.window_s,
                monitor.blocks_out_of_range(),
                q.summary()
            );
        }
        _ => {}
    }
    if let (Some(c), Some((from_s, m))) = (&calibration, &after_alarm) {
        if let Some(sig) = c.signatures() {
            print_isolation(sig, m, *from_s + t0.unwrap_or(0.0))?;
        }
    }
    if let (Some(path), Some(c)) = (&args.svg, chart) {
        write_chart(path, samples.name(), spec.kind, &names, c, alarm_times)?;
        println!("chart written to {}", path.display());
    }
    Ok(())
}

/// Points of the chart at most: beyond, every other one is dropped.
const CHART_POINTS: usize = 4096;

/// What the indicator rows go to.
enum Decide {
    /// No calibration: only the means.
    Levels,
    /// A per-window rule.
    Window(Monitor),
    /// A sequential statistic, with its event buffer.
    Sequential(Box<SequentialMonitor>, Vec<SequentialEvent>),
}

impl Decide {
    /// Feeds one row, prints what it raises (times shifted by the record's
    /// start `t0`); returns an alarm's time (unshifted).
    fn update(
        &mut self,
        frame: usize,
        speed_mps: f64,
        values: &[f64],
        t0: f64,
    ) -> Result<Option<f64>, DetectError> {
        match self {
            Decide::Levels => Ok(None),
            Decide::Window(monitor) => {
                let Some(a) = monitor.update(frame, values)? else {
                    return Ok(None);
                };
                let cal = monitor.calibration();
                println!(
                    "alarm at {:.3} s: largest deviation on {}, statistic {:.1} (threshold {:.2}, rule {})",
                    t0 + a.time_s,
                    a.indicator,
                    a.statistic,
                    cal.threshold,
                    cal.rule
                );
                Ok(Some(a.time_s))
            }
            Decide::Sequential(monitor, events) => {
                events.clear();
                monitor.update(frame, speed_mps, values, events)?;
                let q = monitor.calibration();
                let mut alarm = None;
                for e in events.iter() {
                    print_event(q, e, t0);
                    if let SequentialEvent::Alarm(a) = e {
                        alarm = Some(a.time_s);
                    }
                }
                Ok(alarm)
            }
        }
    }
}

/// Prints one event of the sequential decision.
fn print_event(q: &SequentialCalibration, e: &SequentialEvent, t0: f64) {
    let (lo, hi) = q.schedule.range_mps();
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
                t0 + a.time_s,
                q.statistic,
                a.statistic,
                q.threshold,
                a.speed_mps,
                t0 + a.onset_s
            );
        }
        SequentialEvent::Cleared {
            time_s, statistic, ..
        } => println!(
            "cleared at {:.3} s: {} back to {statistic:.1}",
            t0 + time_s,
            q.statistic
        ),
        SequentialEvent::SpeedOutOfRange {
            time_s, speed_mps, ..
        } => println!(
            "speed {speed_mps:.1} m/s at {:.3} s is outside the calibrated {lo:.1}-{hi:.1} m/s: not monitored until it returns",
            t0 + time_s
        ),
        SequentialEvent::SpeedInRange {
            time_s, speed_mps, ..
        } => println!(
            "speed back in range at {:.3} s ({speed_mps:.1} m/s)",
            t0 + time_s
        ),
    }
}

/// The running mean of indicator rows.
struct RunningMean {
    sum: Vec<f64>,
    rows: usize,
}

impl RunningMean {
    fn new(n: usize) -> Self {
        Self {
            sum: vec![0.0; n],
            rows: 0,
        }
    }

    fn add(&mut self, v: &[f64]) {
        self.sum.iter_mut().zip(v).for_each(|(s, x)| *s += x);
        self.rows += 1;
    }

    fn mean(&self) -> Vec<f64> {
        let n = self.rows.max(1) as f64;
        self.sum.iter().map(|s| s / n).collect()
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

/// Prints the isolation by distance to the signature curves from the mean
/// of the rows after `from_s`.
fn print_isolation(
    sig: &CalibratedSignatures,
    after: &RunningMean,
    from_s: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    if after.rows == 0 {
        println!("isolation: the record ends less than a window after the alarm");
        return Ok(());
    }
    let iso = sig.signatures.isolate(&after.mean())?;
    println!(
        "isolated: {} damper, remaining damping about {:.0} % (from {} rows after {from_s:.1} s; distance {:.1} vs next {:.1})",
        iso.corner,
        100.0 * iso.remaining,
        after.rows,
        iso.distance,
        iso.runner_up_distance
    );
    Ok(())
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
