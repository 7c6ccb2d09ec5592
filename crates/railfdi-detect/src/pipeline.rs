//! A recording's samples in, events out: the [timeline](crate::timeline),
//! the calibrated detector, its decision (per-window rule or sequential
//! statistic) and the isolation after the first alarm, in one streaming
//! object. `railfdi detect` and `railfdi fleet` both run this, so a
//! vehicle's events are the same whichever ran them.
//!
//! Memory does not grow with the record: one detector, one decision, the
//! running mean of the indicator rows (and of those after the first
//! alarm, for isolation).
//!
//! ```
//! use railfdi_detect::pipeline::{Event, Pipeline};
//! use railfdi_detect::{DetectorConfig, DetectorKind, DetectorSpec, Frame};
//! let spec = DetectorSpec::with_default_prefilter(DetectorKind::CcfCoefficient, DetectorConfig::default());
//! let mut run = Pipeline::uncalibrated(spec)?;
//! let mut events = Vec::new();
//! for k in 0..3000 {
//!     let t = k as f64 / 1000.0;
//!     let frame = Frame { speed_mps: 50.0, bounce_mps2: (7.0 * t).sin(), pitch_radps2: (3.0 * t).cos(), roll_radps2: (5.0 * t).sin() };
//!     let t = if k >= 1500 { t + 0.5 } else { t }; // half a second missing
//!     run.push(t, &frame, &mut events)?;
//! }
//! assert!(matches!(events[0], Event::Dropout { .. }));
//! let summary = run.summary();
//! assert_eq!((summary.samples, summary.dropouts, summary.missing_frames), (3000, 1, 500));
//! # Ok::<(), railfdi_detect::DetectError>(())
//! ```

use railfdi_core::Corner;

use crate::builtin::DetectorSpec;
use crate::decision::WindowMonitor;
use crate::detector::Detector;
use crate::error::DetectError;
use crate::family::SignatureFamily;
use crate::isolate::Isolation;
use crate::sequential::{SequentialEvent, SequentialMonitor};
use crate::stored::DetectorCalibration;
use crate::timeline::{Gap, Placed, Timeline};
use crate::Frame;

/// An alarm, from either kind of decision.
#[derive(Debug, Clone, PartialEq)]
pub struct Alarm {
    /// Time, s (the record's clock).
    pub time_s: f64,
    /// The decision's statistic.
    pub statistic: f64,
    /// Its threshold.
    pub threshold: f64,
    /// Speed at the alarm, m/s.
    pub speed_mps: f64,
    /// Per-window rules: the indicator with the largest deviation.
    pub indicator: Option<String>,
    /// Sequential statistics: the estimated start of the change, s.
    pub onset_s: Option<f64>,
    /// The GLR: the most likely damper and its remaining damping.
    pub fault: Option<(Corner, f64)>,
    /// Sequential statistics: whether the healthy baseline at the alarm's
    /// speed was predicted from the vehicle model, not recorded (per-window
    /// rules: always `false`, they are calibrated on what was recorded).
    pub speed_predicted: bool,
}

/// What a [`Pipeline`] reports; every event belongs to the sample just
/// pushed.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The sample comes after a dropout: the windows restart.
    Dropout {
        /// The dropout.
        gap: Gap,
    },
    /// The detector could not use the sample (speed, non-finite or
    /// out-of-range value): a gap of one frame.
    Rejected {
        /// Why.
        error: DetectError,
    },
    /// The decision's statistic rose above the threshold.
    Alarm(Alarm),
    /// A standing alarm cleared (sequential statistics).
    Cleared {
        /// Time, s.
        time_s: f64,
        /// The statistic.
        statistic: f64,
    },
    /// The speed left the calibrated range: not monitored until it returns.
    SpeedOutOfRange {
        /// Time, s.
        time_s: f64,
        /// Speed, m/s.
        speed_mps: f64,
    },
    /// The speed is back in the calibrated range.
    SpeedInRange {
        /// Time, s.
        time_s: f64,
        /// Speed, m/s.
        speed_mps: f64,
    },
    /// A transient the GLR left out ([`crate::sequential::TransientGate`]):
    /// blocks from `time_s` that neither healthy running nor any fault
    /// explains, followed by one that is explained (an isolated rail
    /// defect, say).
    Transient {
        /// Time of its first block, s.
        time_s: f64,
        /// Blocks left out.
        blocks: usize,
        /// The largest squared whitened distance from what explains it best.
        unexplained: f64,
    },
    /// The damper and its remaining damping, estimated again from the
    /// rows after the first alarm: after one window of them, then each
    /// time they have doubled, as the estimate's standard error falls by
    /// √2 (needs signatures).
    Estimate {
        /// Time, s.
        time_s: f64,
        /// The estimate.
        isolation: PipelineIsolation,
    },
}

impl Event {
    /// The event's name in tables: `dropout`, `rejected`, `alarm`,
    /// `cleared`, `speed_out_of_range`, `speed_in_range`, `transient`,
    /// `estimate`.
    pub fn kind(&self) -> &'static str {
        match self {
            Event::Dropout { .. } => "dropout",
            Event::Rejected { .. } => "rejected",
            Event::Alarm(_) => "alarm",
            Event::Cleared { .. } => "cleared",
            Event::SpeedOutOfRange { .. } => "speed_out_of_range",
            Event::SpeedInRange { .. } => "speed_in_range",
            Event::Transient { .. } => "transient",
            Event::Estimate { .. } => "estimate",
        }
    }
}

/// The decision rows go to.
#[derive(Debug)]
enum Decision {
    /// No calibration: indicator levels only.
    Levels,
    Window(WindowMonitor),
    Sequential(Box<SequentialMonitor>, Vec<SequentialEvent>),
}

/// The running mean of indicator rows.
#[derive(Debug, Clone)]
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

/// What a record gave, at any point of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Samples pushed.
    pub samples: u64,
    /// Indicator rows the detector gave.
    pub rows: usize,
    /// Samples the detector rejected.
    pub rejected: usize,
    /// Dropouts in the timestamps.
    pub dropouts: usize,
    /// Frames missing in them.
    pub missing_frames: usize,
    /// First and last timestamps, s.
    pub span_s: Option<(f64, f64)>,
    /// Alarms raised.
    pub alarms: usize,
    /// Time of the first alarm, s.
    pub first_alarm_s: Option<f64>,
    /// Mean indicator vector over the record (zeros without rows).
    pub means: Vec<f64>,
    /// The isolation from the rows from a settle time after the first
    /// alarm to now, when there are signatures and such rows.
    pub isolation: Option<PipelineIsolation>,
}

/// An isolation from the rows after the first alarm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipelineIsolation {
    /// The isolation.
    pub isolation: Isolation,
    /// Start of the averaged rows, s.
    pub from_s: f64,
    /// Rows averaged.
    pub rows: usize,
    /// The remaining damping of the isolated damper consistent with those
    /// rows, 95 % ([`crate::Signatures::remaining_interval`], the rows
    /// counted as independent windows).
    pub remaining_interval: (f64, f64),
}

/// The rows after the first alarm: from which frame they count, their
/// mean, their summed interpolation weights over the signature family's
/// speeds, and the row count at which the next estimate is reported.
#[derive(Debug, Clone)]
struct AfterAlarm {
    from: usize,
    mean: RunningMean,
    weights: Vec<f64>,
    next_estimate_rows: usize,
}

/// The streaming run of one bogie's record; see the [module](self).
pub struct Pipeline {
    spec: DetectorSpec,
    timeline: Timeline,
    detector: Box<dyn Detector>,
    decision: Decision,
    signatures: Option<SignatureFamily>,
    names: Vec<String>,
    row: Vec<f64>,
    row_time_s: f64,
    all_rows: RunningMean,
    /// The rows that count for isolation.
    after_alarm: Option<AfterAlarm>,
    samples: u64,
    rows: usize,
    rejected: usize,
    dropouts: usize,
    alarms: usize,
    first_alarm_s: Option<f64>,
}

impl std::fmt::Debug for Pipeline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pipeline")
            .field("detector", &self.detector.name())
            .field("timeline", &self.timeline)
            .field("decision", &self.decision)
            .field("samples", &self.samples)
            .field("alarms", &self.alarms)
            .finish_non_exhaustive()
    }
}

impl Pipeline {
    /// The run of a calibrated detector: its decision (the sequential one
    /// when calibrated) and its signatures; samples placed at the
    /// calibration's rate.
    pub fn new(calibration: &DetectorCalibration) -> Result<Self, DetectError> {
        let decision = match calibration.sequential_monitor() {
            Some(monitor) => Decision::Sequential(Box::new(monitor?), Vec::new()),
            None => Decision::Window(calibration.monitor()?),
        };
        Self::with(
            calibration.spec(),
            decision,
            calibration.signatures().map(|s| s.family()),
        )
    }

    /// The run of a detector without a calibration: indicator levels only.
    pub fn uncalibrated(spec: DetectorSpec) -> Result<Self, DetectError> {
        Self::with(&spec, Decision::Levels, None)
    }

    fn with(
        spec: &DetectorSpec,
        decision: Decision,
        signatures: Option<SignatureFamily>,
    ) -> Result<Self, DetectError> {
        let detector = spec.build()?;
        let names = detector.indicator_names().to_vec();
        Ok(Self {
            spec: *spec,
            timeline: Timeline::new(detector.timing().sample_rate_hz)?,
            row: vec![0.0; names.len()],
            row_time_s: 0.0,
            all_rows: RunningMean::new(names.len()),
            names,
            detector,
            decision,
            signatures,
            after_alarm: None,
            samples: 0,
            rows: 0,
            rejected: 0,
            dropouts: 0,
            alarms: 0,
            first_alarm_s: None,
        })
    }

    /// The detector's kind and configuration.
    pub fn spec(&self) -> &DetectorSpec {
        &self.spec
    }

    /// The indicator names.
    pub fn indicator_names(&self) -> &[String] {
        &self.names
    }

    /// The timeline (rate, start, gaps).
    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    /// The sequential monitor, when the decision is one.
    pub fn sequential(&self) -> Option<&SequentialMonitor> {
        match &self.decision {
            Decision::Sequential(m, _) => Some(m),
            _ => None,
        }
    }

    /// The per-window monitor, when the decision is one.
    pub fn window_monitor(&self) -> Option<&WindowMonitor> {
        match &self.decision {
            Decision::Window(m) => Some(m),
            _ => None,
        }
    }

    /// Pushes the sample taken at `time_s`; the events it causes are
    /// appended to `events`. Returns whether it gave an indicator row
    /// ([`Pipeline::last_row`]). A timestamp the timeline refuses is an
    /// error ([`DetectError::Timeline`]): the record cannot go on.
    pub fn push(
        &mut self,
        time_s: f64,
        frame: &Frame,
        events: &mut Vec<Event>,
    ) -> Result<bool, DetectError> {
        let placed = self.timeline.place(time_s)?;
        self.samples += 1;
        if let Placed::AfterGap { gap, .. } = placed {
            self.detector.reset();
            self.dropouts += 1;
            events.push(Event::Dropout { gap });
        }
        let index = placed.frame();
        let values = match self.detector.push(frame) {
            Ok(Some(v)) => v,
            Ok(None) => return Ok(false),
            Err(error) => {
                self.rejected += 1;
                events.push(Event::Rejected { error });
                return Ok(false);
            }
        };
        self.row.copy_from_slice(values);
        self.rows += 1;
        self.row_time_s = self.timeline.time_of(index);
        self.all_rows.add(&self.row);
        if let Some(after) = &mut self.after_alarm {
            if index >= after.from {
                after.mean.add(&self.row);
                if let Some(family) = &self.signatures {
                    family.add_weights(frame.speed_mps, 1.0, &mut after.weights);
                }
                if after.mean.rows == after.next_estimate_rows {
                    after.next_estimate_rows *= 2;
                    if let Some(isolation) = self.isolation() {
                        events.push(Event::Estimate {
                            time_s: self.row_time_s,
                            isolation,
                        });
                    }
                }
            }
        }
        let t0 = self.timeline.start_s().unwrap_or(0.0);
        let before = events.len();
        match &mut self.decision {
            Decision::Levels => {}
            Decision::Window(monitor) => {
                if let Some(a) = monitor.update(index, &self.row)? {
                    let cal = monitor.calibration();
                    events.push(Event::Alarm(Alarm {
                        time_s: t0 + a.time_s,
                        statistic: a.statistic,
                        threshold: cal.threshold,
                        speed_mps: frame.speed_mps,
                        indicator: Some(a.indicator),
                        onset_s: None,
                        fault: None,
                        speed_predicted: false,
                    }));
                }
            }
            Decision::Sequential(monitor, buffer) => {
                buffer.clear();
                monitor.update(index, frame.speed_mps, &self.row, buffer)?;
                let threshold = monitor.calibration().threshold;
                events.extend(buffer.drain(..).map(|e| match e {
                    SequentialEvent::Alarm(a) => Event::Alarm(Alarm {
                        time_s: t0 + a.time_s,
                        statistic: a.statistic,
                        threshold,
                        speed_mps: a.speed_mps,
                        indicator: None,
                        onset_s: Some(t0 + a.onset_s),
                        fault: a.fault,
                        speed_predicted: a.predicted,
                    }),
                    SequentialEvent::Cleared {
                        time_s, statistic, ..
                    } => Event::Cleared {
                        time_s: t0 + time_s,
                        statistic,
                    },
                    SequentialEvent::SpeedOutOfRange {
                        time_s, speed_mps, ..
                    } => Event::SpeedOutOfRange {
                        time_s: t0 + time_s,
                        speed_mps,
                    },
                    SequentialEvent::SpeedInRange {
                        time_s, speed_mps, ..
                    } => Event::SpeedInRange {
                        time_s: t0 + time_s,
                        speed_mps,
                    },
                    SequentialEvent::Transient {
                        time_s,
                        blocks,
                        unexplained,
                        ..
                    } => Event::Transient {
                        time_s: t0 + time_s,
                        blocks,
                        unexplained,
                    },
                }));
            }
        }
        for e in &events[before..] {
            if let Event::Alarm(a) = e {
                self.alarms += 1;
                if self.first_alarm_s.is_none() {
                    self.first_alarm_s = Some(a.time_s);
                    // rows whose whole window lies after the alarm
                    let timing = self.detector.timing();
                    let settle = (timing.settle_s() * timing.sample_rate_hz).round() as usize;
                    let members = self.signatures.as_ref().map_or(0, |f| f.members().len());
                    self.after_alarm = Some(AfterAlarm {
                        from: index + settle,
                        mean: RunningMean::new(self.names.len()),
                        weights: vec![0.0; members],
                        next_estimate_rows: self.window_rows(),
                    });
                }
            }
        }
        Ok(true)
    }

    /// The last indicator row and its time, s.
    pub fn last_row(&self) -> (f64, &[f64]) {
        (self.row_time_s, &self.row)
    }

    /// Rows of one detector window (at least 1).
    fn window_rows(&self) -> usize {
        let timing = self.detector.timing();
        (timing.window_s * timing.sample_rate_hz).round().max(1.0) as usize
    }

    /// The isolation from the rows after the first alarm, if there are
    /// signatures and such rows.
    fn isolation(&self) -> Option<PipelineIsolation> {
        let (Some(family), Some(after)) = (&self.signatures, &self.after_alarm) else {
            return None;
        };
        if after.mean.rows == 0 {
            return None;
        }
        let signatures = family.weighted(&after.weights).ok()?;
        let observed = after.mean.mean();
        let isolation = signatures.isolate(&observed).ok()?;
        let windows = after.mean.rows as f64 / self.window_rows() as f64;
        let remaining_interval = signatures
            .remaining_interval(&observed, isolation.corner, windows)
            .ok()?;
        Some(PipelineIsolation {
            isolation,
            from_s: self.timeline.time_of(after.from),
            rows: after.mean.rows,
            remaining_interval,
        })
    }

    /// What the record gave so far.
    pub fn summary(&self) -> Summary {
        let isolation = self.isolation();
        Summary {
            samples: self.samples,
            rows: self.rows,
            rejected: self.rejected,
            dropouts: self.dropouts,
            missing_frames: self.timeline.missing_frames(),
            span_s: self.timeline.start_s().zip(self.timeline.end_s()),
            alarms: self.alarms,
            first_alarm_s: self.first_alarm_s,
            means: self.all_rows.mean(),
            isolation,
        }
    }

    /// Samples the detector rejected so far.
    pub fn rejected(&self) -> usize {
        self.rejected
    }

    /// Whether there are signatures to isolate with.
    pub fn has_signatures(&self) -> bool {
        self.signatures.is_some()
    }

    /// The detector's settle time, s.
    pub fn settle_s(&self) -> f64 {
        self.detector.timing().settle_s()
    }
}
