//! Timestamps to frame indices: what a recording's clock may do.
//!
//! Real acquisition systems do not sample perfectly: timestamps jitter by a
//! fraction of a step, and the record drops out now and then. A
//! [`Timeline`] takes each sample's timestamp and places the sample on the
//! detector's grid of frames (`frame = k` at nominally `t0 + k / fs`):
//!
//! * **Jitter**: a step within `1 ± tolerance` nominal steps (half a step
//!   by default, the most that is unambiguous) is the next frame. Samples
//!   are used as they are, not re-gridded: a timestamp error of 0.2 ms is a
//!   phase error of 2.2° at 30 Hz, above the band the detectors use, while
//!   interpolating onto a grid would smooth every sample.
//! * **Gap**: a longer step is a gap. The frame index moves on by the
//!   steps it spans (rounded), so frames after the gap keep their time; the
//!   caller restarts its windows (a detector's `reset`) and reports
//!   the [`Gap`]. Nothing after a gap is lost.
//! * **Refused**: a timestamp that does not increase, or a step shorter
//!   than `1 − tolerance` steps (a duplicated row, another sample rate), or
//!   a clock whose rate departs from the nominal one by more than
//!   [`MAX_RATE_ERROR`] over a stretch without gaps.
//!
//! ```
//! use railfdi_core::timeline::{Placed, Timeline};
//! let mut clock = Timeline::new(1000.0)?;
//! assert_eq!(clock.place(10.0000)?, Placed::Next { frame: 0 });
//! assert_eq!(clock.place(10.0012)?, Placed::Next { frame: 1 }); // 0.2 ms late
//! let Placed::AfterGap { frame, gap } = clock.place(11.0012)? else { panic!() };
//! assert_eq!((frame, gap.missing), (1001, 999));
//! assert!(clock.place(11.0012).is_err()); // time must increase
//! # Ok::<(), railfdi_core::timeline::TimelineError>(())
//! ```

/// Largest departure of a record's clock rate from the nominal rate over a
/// stretch without gaps, as a fraction (1 %, as a calibration's rate check).
pub const MAX_RATE_ERROR: f64 = 0.01;

/// Default jitter tolerance, in nominal steps.
pub const DEFAULT_JITTER_TOLERANCE: f64 = 0.5;

/// Why a timestamp was refused. Each names the time it was given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TimelineError {
    /// The nominal rate or the tolerance is not usable.
    #[error("timeline: sample rate {sample_rate_hz} Hz and jitter tolerance {tolerance} steps (need a finite rate > 0 and a tolerance in (0, 0.5])")]
    Config {
        /// The rate, Hz.
        sample_rate_hz: f64,
        /// The tolerance, steps.
        tolerance: f64,
    },
    /// A timestamp that is not a finite number.
    #[error("time {time_s} s is not finite")]
    NotFinite {
        /// The timestamp.
        time_s: f64,
    },
    /// A timestamp at or before the previous one.
    #[error("time {} s does not increase (previous {} s)", sig(*time_s), sig(*previous_s))]
    NotIncreasing {
        /// The timestamp.
        time_s: f64,
        /// The previous one.
        previous_s: f64,
    },
    /// A step shorter than the jitter tolerance allows.
    #[error("time step {} s is shorter than {} s (the nominal {} s step less {tolerance} of it): a repeated row, or a record at another sample rate?", sig(*step_s), sig(*min_step_s), sig(*nominal_s))]
    StepTooShort {
        /// The step, s.
        step_s: f64,
        /// Shortest step accepted, s.
        min_step_s: f64,
        /// The nominal step, s.
        nominal_s: f64,
        /// The tolerance, steps.
        tolerance: f64,
    },
    /// The record's clock runs at another rate than the nominal one.
    #[error("the time column runs at {measured_hz:.3} Hz over {span_s:.1} s since {since_s} s, not at the nominal {nominal_hz} Hz (more than {:.0} % off)", 100.0 * MAX_RATE_ERROR)]
    RateMismatch {
        /// Rate the timestamps imply since the stretch began, Hz.
        measured_hz: f64,
        /// The nominal rate, Hz.
        nominal_hz: f64,
        /// Start of the stretch (the record's start or the last gap's end), s.
        since_s: f64,
        /// Its length, s.
        span_s: f64,
    },
}

/// `x` to 9 significant digits, for messages (a difference of printed
/// times is 0.0002, not 2.000000000000001e-4).
fn sig(x: f64) -> f64 {
    format!("{x:.8e}").parse().unwrap_or(x)
}

/// A dropout between two samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// Time of the sample before the gap, s.
    pub from_s: f64,
    /// Time of the sample after it, s.
    pub to_s: f64,
    /// Frames missing (steps spanned less one).
    pub missing: usize,
}

impl Gap {
    /// Length of the dropout, s.
    pub fn duration_s(&self) -> f64 {
        self.to_s - self.from_s
    }
}

/// Where a sample goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Placed {
    /// The frame after the previous sample's (or frame 0 for the first).
    Next {
        /// Frame index.
        frame: usize,
    },
    /// The first frame after a gap: restart the windows.
    AfterGap {
        /// Frame index.
        frame: usize,
        /// The gap before it.
        gap: Gap,
    },
}

impl Placed {
    /// The frame index.
    pub fn frame(&self) -> usize {
        match *self {
            Placed::Next { frame } | Placed::AfterGap { frame, .. } => frame,
        }
    }
}

/// Places timestamps on the grid of frames; see the [module](self) for the
/// policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    step_s: f64,
    tolerance: f64,
    /// Time and frame of the first sample.
    origin: Option<(f64, usize)>,
    /// Time and frame of the last sample.
    last: Option<(f64, usize)>,
    /// Time and frame where the current stretch without gaps began.
    stretch: (f64, usize),
    gaps: usize,
    missing: usize,
}

impl Timeline {
    /// A timeline at `sample_rate_hz` with the default jitter tolerance.
    pub fn new(sample_rate_hz: f64) -> Result<Self, TimelineError> {
        Self::with_tolerance(sample_rate_hz, DEFAULT_JITTER_TOLERANCE)
    }

    /// A timeline at `sample_rate_hz` accepting steps within
    /// `1 ± tolerance` nominal steps, `tolerance` in `(0, 0.5]`.
    pub fn with_tolerance(sample_rate_hz: f64, tolerance: f64) -> Result<Self, TimelineError> {
        let usable = sample_rate_hz.is_finite()
            && sample_rate_hz > 0.0
            && tolerance > 0.0
            && tolerance <= 0.5;
        if !usable {
            return Err(TimelineError::Config {
                sample_rate_hz,
                tolerance,
            });
        }
        Ok(Self {
            step_s: 1.0 / sample_rate_hz,
            tolerance,
            origin: None,
            last: None,
            stretch: (0.0, 0),
            gaps: 0,
            missing: 0,
        })
    }

    /// The nominal sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        1.0 / self.step_s
    }

    /// Places the next sample, taken at `time_s`.
    pub fn place(&mut self, time_s: f64) -> Result<Placed, TimelineError> {
        if !time_s.is_finite() {
            return Err(TimelineError::NotFinite { time_s });
        }
        let Some((previous_s, frame)) = self.last else {
            self.origin = Some((time_s, 0));
            self.last = Some((time_s, 0));
            self.stretch = (time_s, 0);
            return Ok(Placed::Next { frame: 0 });
        };
        let step_s = time_s - previous_s;
        if step_s <= 0.0 {
            return Err(TimelineError::NotIncreasing { time_s, previous_s });
        }
        let steps = step_s / self.step_s;
        if steps < 1.0 - self.tolerance {
            return Err(TimelineError::StepTooShort {
                step_s,
                min_step_s: (1.0 - self.tolerance) * self.step_s,
                nominal_s: self.step_s,
                tolerance: self.tolerance,
            });
        }
        if steps <= 1.0 + self.tolerance {
            let frame = frame + 1;
            self.check_rate(time_s, frame)?;
            self.last = Some((time_s, frame));
            return Ok(Placed::Next { frame });
        }
        // a gap: frames move on by the steps it spans
        let spanned = steps.round().max(2.0);
        let frame = frame.saturating_add(spanned as usize);
        let gap = Gap {
            from_s: previous_s,
            to_s: time_s,
            missing: spanned as usize - 1,
        };
        self.gaps += 1;
        self.missing = self.missing.saturating_add(gap.missing);
        self.last = Some((time_s, frame));
        self.stretch = (time_s, frame);
        Ok(Placed::AfterGap { frame, gap })
    }

    /// The clock since the stretch began keeps the nominal rate within
    /// [`MAX_RATE_ERROR`] (plus the jitter tolerance).
    fn check_rate(&self, time_s: f64, frame: usize) -> Result<(), TimelineError> {
        let (since_s, since_frame) = self.stretch;
        let span_s = time_s - since_s;
        let steps = (frame - since_frame) as f64;
        let expected_s = steps * self.step_s;
        if (span_s - expected_s).abs() > MAX_RATE_ERROR * expected_s + self.tolerance * self.step_s
        {
            return Err(TimelineError::RateMismatch {
                measured_hz: steps / span_s,
                nominal_hz: self.sample_rate_hz(),
                since_s,
                span_s,
            });
        }
        Ok(())
    }

    /// Nominal time of `frame`: the first sample's time plus `frame` steps.
    pub fn time_of(&self, frame: usize) -> f64 {
        let (t0, _) = self.origin.unwrap_or((0.0, 0));
        t0 + frame as f64 * self.step_s
    }

    /// Time of the first sample, s (`None` before it).
    pub fn start_s(&self) -> Option<f64> {
        self.origin.map(|(t, _)| t)
    }

    /// Time of the last sample, s.
    pub fn end_s(&self) -> Option<f64> {
        self.last.map(|(t, _)| t)
    }

    /// Gaps so far.
    pub fn gaps(&self) -> usize {
        self.gaps
    }

    /// Frames missing in all gaps so far.
    pub fn missing_frames(&self) -> usize {
        self.missing
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn uniform_samples_are_consecutive_frames() {
        let mut t = Timeline::new(1000.0).expect("timeline");
        for k in 0..5000 {
            let placed = t.place(3.0 + k as f64 * 1e-3).expect("placed");
            assert_eq!(placed, Placed::Next { frame: k });
        }
        assert_eq!((t.gaps(), t.missing_frames()), (0, 0));
        assert!((t.time_of(4999) - (3.0 + 4.999)).abs() < 1e-9);
    }

    #[test]
    fn a_dropout_is_a_gap_and_frames_keep_their_time() {
        let mut t = Timeline::new(100.0).expect("timeline");
        for k in 0..10 {
            t.place(k as f64 * 0.01).expect("placed");
        }
        // 1 s missing after 0.09 s: the next sample is at 1.10 s, frame 110
        match t.place(1.10).expect("placed") {
            Placed::AfterGap { frame, gap } => {
                assert_eq!(frame, 110);
                assert_eq!(gap.missing, 100);
                assert!((gap.duration_s() - 1.01).abs() < 1e-12);
            }
            other => panic!("expected a gap, got {other:?}"),
        }
        assert_eq!(t.place(1.11).expect("placed"), Placed::Next { frame: 111 });
        assert_eq!((t.gaps(), t.missing_frames()), (1, 100));
    }

    #[test]
    fn bad_timestamps_are_refused_by_name() {
        let mut t = Timeline::new(1000.0).expect("timeline");
        t.place(0.0).expect("first");
        assert!(matches!(
            t.place(f64::NAN),
            Err(TimelineError::NotFinite { .. })
        ));
        assert!(matches!(
            t.place(0.0),
            Err(TimelineError::NotIncreasing { .. })
        ));
        assert!(matches!(
            t.place(0.0004),
            Err(TimelineError::StepTooShort { .. })
        ));
        assert!(Timeline::new(0.0).is_err());
        assert!(Timeline::with_tolerance(1000.0, 0.6).is_err());
        assert!(Timeline::with_tolerance(1000.0, f64::NAN).is_err());
    }

    #[test]
    fn a_clock_at_another_rate_is_refused() {
        // 1020 Hz read as 1000 Hz: each step is within the jitter tolerance,
        // the drift is not
        let mut t = Timeline::new(1000.0).expect("timeline");
        let err = (0..100_000)
            .map(|k| t.place(k as f64 / 1020.0))
            .find_map(Result::err)
            .expect("refused");
        assert!(matches!(err, TimelineError::RateMismatch { .. }), "{err}");
        // 1005 Hz is within 1 %
        let mut t = Timeline::new(1000.0).expect("timeline");
        for k in 0..100_000 {
            t.place(k as f64 / 1005.0)
                .expect("within the rate tolerance");
        }
    }

    proptest! {
        /// Jitter within ±0.4 of a step never makes a gap, never refuses,
        /// and every sample is the next frame.
        #[test]
        fn jitter_within_tolerance_keeps_every_frame(
            jitter in proptest::collection::vec(-0.2f64..0.2, 2..400)
        ) {
            let mut t = Timeline::new(1000.0).expect("timeline");
            for (k, j) in jitter.iter().enumerate() {
                let placed = t.place(5.0 + (k as f64 + j) * 1e-3).expect("placed");
                prop_assert_eq!(placed, Placed::Next { frame: k });
            }
        }

        /// A dropout of `n` samples in a jittered record is one gap of `n`
        /// missing frames, and the frame after it has the index it would
        /// have had without the gap.
        #[test]
        fn a_dropout_keeps_the_frame_count(
            n in 1usize..5000,
            at in 1usize..200,
            j in -0.2f64..0.2,
        ) {
            let mut t = Timeline::new(1000.0).expect("timeline");
            for k in 0..at {
                t.place(k as f64 * 1e-3).expect("placed");
            }
            let k = at + n;
            match t.place((k as f64 + j) * 1e-3).expect("placed") {
                Placed::AfterGap { frame, gap } => {
                    prop_assert_eq!(frame, k);
                    prop_assert_eq!(gap.missing, n);
                }
                other => prop_assert!(false, "expected a gap, got {:?}", other),
            }
        }
    }
}
