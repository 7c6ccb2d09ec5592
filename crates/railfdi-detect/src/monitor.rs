//! A vehicle's monitoring: [`Monitor`], every calibrated bogie's
//! [`Pipeline`] behind one object, and the vehicle's [`Finding`] drawn
//! from them.
//!
//! Each bogie's samples are pushed with [`Monitor::push`] (in time order
//! within a bogie; the bogies need not be interleaved). Events are those
//! of the bogie's pipeline. The finding isolates among all eight dampers:
//! a bogie whose decision never alarmed is taken as healthy, so the
//! dampers of the bogie that alarmed compete, from a settle time after its
//! first alarm; when both bogies alarm, no single damper explains the
//! change, and the finding says so.
//!
//! ```
//! use railfdi_detect::monitor::{Finding, Monitor};
//! use railfdi_detect::calibrator::{Calibrator, CalibratorConfig, DecisionRule};
//! use railfdi_detect::{Bogie, DetectorKind, Frame, Rule};
//! let config = CalibratorConfig { detector: DetectorKind::Rms, sample_rate_hz: 200.0, window_s: 1.0,
//!                                 decision: DecisionRule::Window(Rule::Immediate),
//!                                 ..CalibratorConfig::default() };
//! let frame = |k: u64| Frame { bounce_mps2: ((k * 7919) % 1000) as f64 / 1000.0 - 0.5,
//!                              pitch_radps2: ((k * 104_729) % 997) as f64 / 997.0 - 0.5,
//!                              roll_radps2: 0.1, speed_mps: 50.0 };
//! let healthy: Vec<Frame> = (0..40_000).map(frame).collect();
//! let mut calibrator = Calibrator::new(config, None)?;
//! for bogie in Bogie::ALL {
//!     calibrator.push(bogie, &healthy)?;
//! }
//! let mut monitor = Monitor::new(&calibrator.finish()?.calibration)?;
//! let mut events = Vec::new();
//! for k in 0..4000u64 {
//!     let mut f = frame(k + 77);
//!     if k > 1000 { f.bounce_mps2 *= 4.0; } // the trailing bogie's bounce grows
//!     monitor.push(Bogie::Leading, k as f64 / 200.0, &frame(k + 77), &mut events)?;
//!     monitor.push(Bogie::Trailing, k as f64 / 200.0, &f, &mut events)?;
//! }
//! assert!(matches!(monitor.finding(), Finding::Alarm { bogie: Bogie::Trailing, .. }));
//! # Ok::<(), railfdi_detect::DetectError>(())
//! ```

use railfdi_core::{Bogie, DamperId};

use crate::config::Frame;
use crate::error::{field, DetectError};
use crate::pipeline::{Event, Pipeline, PipelineIsolation, Summary};
use crate::stored::VehicleCalibration;

/// What the vehicle's monitoring says so far.
#[derive(Debug, Clone, PartialEq)]
pub enum Finding {
    /// No decision alarmed.
    Healthy,
    /// One bogie's decision alarmed.
    Alarm {
        /// The bogie.
        bogie: Bogie,
        /// Time of its first alarm, s.
        time_s: f64,
        /// The damper and how much damping is left, when there are
        /// signatures and rows after the alarm to isolate on.
        isolation: Option<(DamperId, PipelineIsolation)>,
    },
    /// Both bogies' decisions alarmed: no single damper fits.
    NoSingleDamper {
        /// First alarm of each bogie, s, leading first.
        times_s: [f64; 2],
    },
}

impl Finding {
    /// The isolated damper, if one bogie alarmed and it was isolated.
    pub fn damper(&self) -> Option<DamperId> {
        match self {
            Finding::Alarm {
                isolation: Some((d, _)),
                ..
            } => Some(*d),
            _ => None,
        }
    }

    /// The isolated damper's remaining damping fraction, if isolated.
    pub fn remaining(&self) -> Option<f64> {
        match self {
            Finding::Alarm {
                isolation: Some((_, i)),
                ..
            } => Some(i.isolation.remaining),
            _ => None,
        }
    }
}

/// The error of a bogie the calibration does not have.
fn not_calibrated(bogie: Bogie) -> DetectError {
    field("bogie", format!("the {bogie} bogie is not calibrated"))
}

/// Monitors a vehicle; see the [module](self).
#[derive(Debug)]
pub struct Monitor {
    bogies: Vec<(Bogie, Pipeline)>,
}

impl Monitor {
    /// Monitors every bogie of `calibration`.
    pub fn new(calibration: &VehicleCalibration) -> Result<Self, DetectError> {
        let bogies = calibration
            .bogies()
            .iter()
            .map(|c| Ok((c.bogie(), Pipeline::new(c)?)))
            .collect::<Result<_, DetectError>>()?;
        Ok(Self { bogies })
    }

    /// The monitored bogies.
    pub fn bogies(&self) -> Vec<Bogie> {
        self.bogies.iter().map(|(b, _)| *b).collect()
    }

    /// The pipeline of `bogie`, if it is monitored.
    pub fn pipeline(&self, bogie: Bogie) -> Option<&Pipeline> {
        self.bogies
            .iter()
            .find(|(b, _)| *b == bogie)
            .map(|(_, p)| p)
    }

    /// Pushes `bogie`'s sample at `time_s` ([`Pipeline::push`]); its events
    /// are appended to `events`. Returns whether it gave an indicator row.
    /// Errors: a bogie that is not monitored, a timestamp the bogie's
    /// timeline refuses.
    pub fn push(
        &mut self,
        bogie: Bogie,
        time_s: f64,
        frame: &Frame,
        events: &mut Vec<Event>,
    ) -> Result<bool, DetectError> {
        let Some((_, p)) = self.bogies.iter_mut().find(|(b, _)| *b == bogie) else {
            return Err(not_calibrated(bogie));
        };
        p.push(time_s, frame, events)
    }

    /// Pushes `bogie`'s `frames`, sampled at the calibration's rate with
    /// the first at `start_s` ([`Monitor::push`] for each). Returns how
    /// many gave an indicator row.
    pub fn push_frames(
        &mut self,
        bogie: Bogie,
        start_s: f64,
        frames: &[Frame],
        events: &mut Vec<Event>,
    ) -> Result<usize, DetectError> {
        let rate = match self.pipeline(bogie) {
            Some(p) => p.spec().config.sample_rate_hz,
            None => return Err(not_calibrated(bogie)),
        };
        let mut rows = 0;
        for (k, f) in frames.iter().enumerate() {
            rows += usize::from(self.push(bogie, start_s + k as f64 / rate, f, events)?);
        }
        Ok(rows)
    }

    /// Each monitored bogie's summary so far.
    pub fn summaries(&self) -> Vec<(Bogie, Summary)> {
        self.bogies.iter().map(|(b, p)| (*b, p.summary())).collect()
    }

    /// The vehicle's finding so far; see the [module](self).
    pub fn finding(&self) -> Finding {
        let alarmed: Vec<(Bogie, f64, Summary)> = self
            .summaries()
            .into_iter()
            .filter_map(|(b, s)| Some((b, s.first_alarm_s?, s)))
            .collect();
        match alarmed.as_slice() {
            [] => Finding::Healthy,
            [(bogie, time_s, s)] => Finding::Alarm {
                bogie: *bogie,
                time_s: *time_s,
                isolation: s
                    .isolation
                    .map(|i| (DamperId::new(*bogie, i.isolation.corner), i)),
            },
            _ => {
                let time = |b: Bogie| {
                    alarmed
                        .iter()
                        .find(|(x, ..)| *x == b)
                        .map_or(f64::NAN, |(_, t, _)| *t)
                };
                Finding::NoSingleDamper {
                    times_s: [time(Bogie::Leading), time(Bogie::Trailing)],
                }
            }
        }
    }
}
