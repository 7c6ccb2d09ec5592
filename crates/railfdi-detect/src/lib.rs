//! Suspension fault detection and isolation from one bogie's sensor box
//! (thesis ch. 3-5, SPEC §5).
//!
//! * [`Detector`]: the plug-in trait. Frames (bounce, pitch, roll, speed)
//!   in, named indicators out, no allocation per frame, reset, batch run.
//! * [`builtin`]: running RMS, running variance, CCF value, CCF coefficient
//!   and relative variance, each with a [`DetectorConfig`] (sample rate,
//!   window, bogie geometry, prefilter, minimum speed).
//! * [`DetectorSet`]: several detectors over the same frames, the
//!   built-ins that share their sums (RMS and variance, CCF values and
//!   coefficients) in one pass, each detector's rows its own to the bit.
//! * [`decision`]: healthy baseline, threshold calibrated for a target
//!   false-alarm rate per hour, persistence or CUSUM rules, alarm events.
//! * [`sequential`]: decisions that accumulate evidence over independent
//!   blocks: a speed-scheduled multivariate baseline, Hotelling, χ² CUSUM
//!   and GLR statistics, thresholds from the in-control run length, alarm
//!   and cleared events.
//! * [`isolate`]: which damper, and how much damping is left, from fault
//!   signatures built from indicator runs; the thesis's sign and lowest-RV
//!   rules as special cases.
//! * [`calibrator`]: a vehicle's calibration on its own healthy running,
//!   frames pushed a batch at a time, signatures from a
//!   [`SignatureSource`] (`railfdi-sim` simulates them).
//! * [`stored`]: a calibration as a file holds it, checked on load against
//!   the detector it names (serde with the `serde` feature).
//! * [`monitor`]: a vehicle's monitoring, every calibrated bogie's
//!   pipeline behind one [`Monitor`], and the damper it finds among eight.
//! * [`plugin`]: detectors defined outside the crate, registered by name,
//!   calibrated, stored and monitored like the built-ins.
//! * [`pipeline`]: samples in, events out: timeline, detector, decision
//!   and isolation in one streaming object, as the CLI and the fleet job
//!   run them.
//! * [`timeline`]: a recording's timestamps placed on the frame grid:
//!   jitter accepted within a tolerance, dropouts as gaps.
//!
//! This crate does not simulate: `railfdi-sim` turns scenarios into frames
//! and signature runs.
//!
//! Bad frames (a non-finite value, one beyond [`MAX_ACCELERATION`], speed
//! not finite or below the minimum) return an error naming the frame and
//! are gaps: the detector restarts
//! its windows, so indicators reappear one window later.
//!
//! ```
//! use railfdi_detect::{Detector, DetectorConfig, DetectorKind, Frame};
//! let mut det = DetectorKind::CcfCoefficient.build_default(DetectorConfig::default())?;
//! assert_eq!(det.indicator_names()[1], "ccf_bp_lag0");
//! let frame = Frame { bounce_mps2: 0.1, pitch_radps2: 0.02, roll_radps2: -0.01, speed_mps: 50.0 };
//! assert!(det.push(&frame)?.is_none()); // the window is not full yet
//! let bad = Frame { speed_mps: 0.0, ..frame };
//! assert!(det.push(&bad).is_err());
//! # Ok::<(), railfdi_detect::DetectError>(())
//! ```

pub mod builtin;
pub mod calibrator;
pub mod config;
pub mod decision;
pub mod detector;
mod error;
pub mod family;
pub mod isolate;
pub mod monitor;
pub mod pipeline;
pub mod plugin;
pub mod sequential;
mod set;
pub mod spread;
pub mod stored;
pub use railfdi_core::timeline;
pub use railfdi_core::{Bogie, BogieGeometry, Corner, DamperId};

pub use builtin::{
    CcfCoefficientDetector, CcfValueDetector, DetectorKind, DetectorSpec, RelativeVarianceDetector,
    RmsDetector, VarianceDetector, CCF_LOWPASS_HZ,
};
pub use calibrator::{Calibrated, Calibrator, CalibratorConfig, DecisionRule, SignatureSource};
pub use config::{
    DetectorConfig, Frame, InputStage, Prefilter, Prepared, Timing, MAX_ACCELERATION,
    SETTLE_MARGIN_S,
};
pub use decision::{AlarmEvent, Baseline, Calibration, MonitorTiming, Rule, WindowMonitor};
pub use detector::{Detector, IndicatorSeries, PushResult, RowMean, RunMoments};
pub use error::DetectError;
pub use family::{RowWeights, SignatureFamily, SpeedHistogram};
pub use isolate::{lowest_rv_rule, thesis_ccf_rule, Isolation, IsolationAfter, Signatures};
pub use monitor::{Finding, Monitor};
pub use set::DetectorSet;
pub use spread::{SpreadMap, SpreadShift, DEFAULT_SPREAD_RIDGE};
pub use stored::{
    CalibratedSignatures, DetectorCalibration, StoredCalibration, StoredCrossLevel,
    StoredExcitation, StoredMember, StoredVehicleCalibration, VehicleCalibration,
};
