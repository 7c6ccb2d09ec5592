//! The streaming sequential monitor and its events.

use railfdi_core::Corner;

use super::statistic::{Edge, Excursions, Kernel, Recursion};
use super::{block_rows, BlockGrid, SequentialCalibration};
use crate::detector::IndicatorSeries;
use crate::error::DetectError;

/// An alarm of a [`SequentialMonitor`].
#[derive(Debug, Clone, PartialEq)]
pub struct SequentialAlarm {
    /// Frame index of the block that raised it.
    pub frame: usize,
    /// Its time, s.
    pub time_s: f64,
    /// The statistic.
    pub statistic: f64,
    /// Speed of the block, m/s.
    pub speed_mps: f64,
    /// Estimated start of the change: the time of the block from which
    /// the statistic has been rising, s.
    pub onset_s: f64,
    /// For the GLR: the most likely damper and its remaining damping.
    pub fault: Option<(Corner, f64)>,
    /// Whether the block's speed was predicted, not recorded, in the
    /// healthy running ([`super::SpeedSchedule::is_predicted`]).
    pub predicted: bool,
}

/// What a [`SequentialMonitor`] reports.
#[derive(Debug, Clone, PartialEq)]
pub enum SequentialEvent {
    /// The statistic rose above the threshold.
    Alarm(SequentialAlarm),
    /// After an alarm, the statistic stayed at or below the threshold for
    /// the re-arm blocks.
    Cleared {
        /// Frame index.
        frame: usize,
        /// Time, s.
        time_s: f64,
        /// The statistic.
        statistic: f64,
    },
    /// The speed left the calibrated range (recorded, or predicted where
    /// the schedule was extended): blocks are not used until it returns.
    /// Reported once per excursion.
    SpeedOutOfRange {
        /// Frame index.
        frame: usize,
        /// Time, s.
        time_s: f64,
        /// The speed, m/s.
        speed_mps: f64,
    },
    /// The speed is back in the calibrated range.
    SpeedInRange {
        /// Frame index.
        frame: usize,
        /// Time, s.
        time_s: f64,
        /// The speed, m/s.
        speed_mps: f64,
    },
    /// A transient left out of the statistic
    /// ([`super::TransientGate`]): a short run of blocks that neither
    /// healthy running nor any fault hypothesis explains, followed by one
    /// that is explained (an isolated rail defect, say). Reported when the
    /// explained block arrives.
    Transient {
        /// Frame index of the first block of the run.
        frame: usize,
        /// Its time, s.
        time_s: f64,
        /// Blocks in the run.
        blocks: usize,
        /// The largest squared whitened distance of the run from what
        /// explains it best (against the gate's level).
        unexplained: f64,
    },
}

impl SequentialEvent {
    /// The alarm, if this is one.
    pub fn as_alarm(&self) -> Option<&SequentialAlarm> {
        match self {
            SequentialEvent::Alarm(a) => Some(a),
            _ => None,
        }
    }

    /// The event's time, s.
    pub fn time_s(&self) -> f64 {
        match self {
            SequentialEvent::Alarm(a) => a.time_s,
            SequentialEvent::Cleared { time_s, .. }
            | SequentialEvent::SpeedOutOfRange { time_s, .. }
            | SequentialEvent::SpeedInRange { time_s, .. }
            | SequentialEvent::Transient { time_s, .. } => *time_s,
        }
    }
}

/// Streaming sequential decision: takes every indicator row, uses one per
/// window (a block), and reports events.
#[derive(Debug, Clone, PartialEq)]
pub struct SequentialMonitor {
    calibration: SequentialCalibration,
    kernel: Kernel,
    recursion: Recursion,
    excursions: Excursions,
    increments: Vec<f64>,
    hop: usize,
    grid: BlockGrid,
    out_of_range: bool,
    blocks_used: usize,
    blocks_predicted: usize,
    blocks_out_of_range: usize,
    blocks_transient: usize,
    /// Unexplained blocks held back: frame, speed, unexplained distance,
    /// and their increments (`increments.len()` each) in `held_increments`.
    held: Vec<(usize, f64, f64)>,
    held_increments: Vec<f64>,
    statistic: f64,
}

impl SequentialMonitor {
    /// A monitor with this calibration, which is checked
    /// ([`SequentialCalibration::validate`]).
    pub fn new(calibration: SequentialCalibration) -> Result<Self, DetectError> {
        calibration.validate()?;
        let p = calibration.schedule.names().len();
        let width = Kernel::width(calibration.statistic, calibration.hypotheses.len(), p);
        Ok(Self {
            kernel: Kernel::new(calibration.statistic, p, calibration.baseline_margin),
            recursion: Recursion::new(calibration.statistic, width),
            excursions: Excursions::new(calibration.rearm_blocks),
            increments: vec![0.0; width],
            hop: block_rows(&calibration.timing),
            grid: BlockGrid::new(block_rows(&calibration.timing)),
            out_of_range: false,
            blocks_used: 0,
            blocks_predicted: 0,
            blocks_out_of_range: 0,
            blocks_transient: 0,
            held: Vec::with_capacity(calibration.transient.blocks),
            held_increments: Vec::with_capacity(calibration.transient.blocks * width),
            statistic: 0.0,
            calibration,
        })
    }

    /// The calibration.
    pub fn calibration(&self) -> &SequentialCalibration {
        &self.calibration
    }

    /// Blocks that entered the statistic.
    pub fn blocks_used(&self) -> usize {
        self.blocks_used
    }

    /// Of the blocks used, those at a predicted speed
    /// ([`super::SpeedSchedule::is_predicted`]).
    pub fn blocks_predicted(&self) -> usize {
        self.blocks_predicted
    }

    /// Blocks skipped because the speed was outside the calibrated range.
    pub fn blocks_out_of_range(&self) -> usize {
        self.blocks_out_of_range
    }

    /// Blocks left out as transients ([`SequentialEvent::Transient`]).
    pub fn blocks_transient(&self) -> usize {
        self.blocks_transient
    }

    /// The statistic after the last block.
    pub fn statistic(&self) -> f64 {
        self.statistic
    }

    /// Whether an alarm is standing (raised and not cleared).
    pub fn in_alarm(&self) -> bool {
        self.excursions.active()
    }

    /// Feeds one indicator row of frame `frame` at `speed_mps`; the
    /// events it causes are appended to `events` (a return into the speed
    /// range, a transient, an alarm; blocks held as a possible transient
    /// that turn out persistent enter together, each with its events). Rows off the grid of blocks
    /// ([`BlockGrid`]: a whole number of windows after the first) are
    /// skipped. A row of another length than the
    /// calibration's is an error.
    pub fn update(
        &mut self,
        frame: usize,
        speed_mps: f64,
        values: &[f64],
        events: &mut Vec<SequentialEvent>,
    ) -> Result<(), DetectError> {
        let p = self.calibration.schedule.names().len();
        if values.len() != p {
            return Err(DetectError::Indicators {
                what: format!("{} indicator values, the calibration has {p}", values.len()),
            });
        }
        if !self.grid.take(frame) {
            return Ok(());
        }
        let time_s = frame as f64 / self.calibration.timing.sample_rate_hz;
        if !(speed_mps.is_finite() && self.calibration.schedule.covers(speed_mps)) {
            self.blocks_out_of_range += 1;
            if !self.out_of_range {
                self.out_of_range = true;
                events.push(SequentialEvent::SpeedOutOfRange {
                    frame,
                    time_s,
                    speed_mps,
                });
            }
            return Ok(());
        }
        if self.out_of_range {
            self.out_of_range = false;
            events.push(SequentialEvent::SpeedInRange {
                frame,
                time_s,
                speed_mps,
            });
        }
        if values.iter().any(|v| !v.is_finite())
            || !self.kernel.increments(
                &self.calibration.schedule,
                &self.calibration.hypotheses,
                &self.calibration.hypothesis_speeds_mps,
                speed_mps,
                values,
                &mut self.increments,
            )
        {
            // a NaN indicator (a silent channel): not evidence either way
            return Ok(());
        }
        let unexplained = self.kernel.unexplained();
        let gate = self.calibration.transient;
        if gate.is_on() && unexplained > gate.level {
            // held until the next block says transient or persistent
            self.held.push((frame, speed_mps, unexplained));
            self.held_increments.extend_from_slice(&self.increments);
            if self.held.len() > gate.blocks {
                self.release_held(frame, events);
            }
            return Ok(());
        }
        if !self.held.is_empty() {
            let (first, _, _) = self.held[0];
            events.push(SequentialEvent::Transient {
                frame: first,
                time_s: first as f64 / self.calibration.timing.sample_rate_hz,
                blocks: self.held.len(),
                unexplained: self.held.iter().map(|h| h.2).fold(0.0, f64::max),
            });
            self.blocks_transient += self.held.len();
            self.held.clear();
            self.held_increments.clear();
        }
        let increments = std::mem::take(&mut self.increments);
        self.step(frame, frame, speed_mps, &increments, events);
        self.increments = increments;
        Ok(())
    }

    /// The held blocks enter the statistic in order: their run is longer
    /// than a transient's. Their events are raised now, at `now`.
    fn release_held(&mut self, now: usize, events: &mut Vec<SequentialEvent>) {
        let held = std::mem::take(&mut self.held);
        let increments = std::mem::take(&mut self.held_increments);
        let width = self.increments.len();
        for (k, &(frame, speed_mps, _)) in held.iter().enumerate() {
            self.step(
                frame,
                now,
                speed_mps,
                &increments[k * width..(k + 1) * width],
                events,
            );
        }
        (self.held, self.held_increments) = (held, increments);
        self.held.clear();
        self.held_increments.clear();
    }

    /// One block's increments into the statistic (the block at `frame`),
    /// and its events, raised at frame `now` (later than `frame` for a
    /// block that was held).
    fn step(
        &mut self,
        frame: usize,
        now: usize,
        speed_mps: f64,
        increments: &[f64],
        events: &mut Vec<SequentialEvent>,
    ) {
        let (s, track, since) = self.recursion.step(increments, frame);
        self.blocks_used += 1;
        let predicted = self.calibration.schedule.is_predicted(speed_mps);
        self.blocks_predicted += usize::from(predicted);
        self.statistic = s;
        let (frame, time_s) = (now, now as f64 / self.calibration.timing.sample_rate_hz);
        match self.excursions.step(s > self.calibration.threshold) {
            Some(Edge::Rise) => {
                let fs = self.calibration.timing.sample_rate_hz;
                // the block's row covers the window before it
                let onset_frame = since.saturating_sub(self.hop);
                events.push(SequentialEvent::Alarm(SequentialAlarm {
                    frame,
                    time_s,
                    statistic: s,
                    speed_mps,
                    onset_s: onset_frame as f64 / fs,
                    fault: self
                        .calibration
                        .hypotheses
                        .get(track)
                        .map(|h| (h.corner, h.remaining)),
                    predicted,
                }));
            }
            Some(Edge::Clear) => events.push(SequentialEvent::Cleared {
                frame,
                time_s,
                statistic: s,
            }),
            None => {}
        }
    }

    /// Every event over a series, which must be of the calibrated
    /// detector (names and timing).
    pub fn scan(&mut self, series: &IndicatorSeries) -> Result<Vec<SequentialEvent>, DetectError> {
        crate::decision::check_series(
            self.calibration.schedule.names(),
            &self.calibration.timing,
            series,
        )?;
        let mut events = Vec::new();
        for r in 0..series.len() {
            let speed = series.speed_mps.get(r).copied().unwrap_or(f64::NAN);
            self.update(series.index[r], speed, series.row(r), &mut events)?;
        }
        Ok(events)
    }

    /// Forgets the evidence (e.g. after maintenance).
    pub fn reset(&mut self) {
        self.held.clear();
        self.held_increments.clear();
        self.recursion.reset();
        self.excursions.reset();
        self.grid.reset();
        self.out_of_range = false;
        self.statistic = 0.0;
    }
}
