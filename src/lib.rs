//! railfdi: model-less fault detection and isolation for railway vehicle
//! primary suspensions from bogie-frame accelerations.
//!
//! This facade re-exports the member crates by module, so one dependency
//! gives the whole toolkit:
//!
//! * [`core`]: the types every layer shares: bogie, corner, damper, bogie
//!   geometry (the corner projection, eq 5.1-5.7), sensor-box frame, a
//!   recording's timeline.
//! * [`vehicle`]: the 13-DoF vertical vehicle of the thesis, dampers,
//!   faults, modal analysis, side-view bogie and simulator.
//! * [`track`]: vertical track irregularity spectra (thesis, FRA, ERRI),
//!   random profiles in distance, speed profiles, wheel inputs.
//! * [`sim`]: scenarios (vehicle, faults, track, speed, noise) simulated to
//!   sensor-box frames, and the runs behind fault signatures.
//! * [`detect`]: the `Detector` trait, five detectors, calibrated
//!   decisions, isolation and stored calibrations.
//! * [`eval`] (default feature `eval`): reproduction of the thesis's tables
//!   and figures, the Monte Carlo scenario suite, charts.
//! * [`signal`]: the thesis notch and other biquads, drift-free sliding
//!   variance and cross-correlation, FFT correlation, relative variance, time-to-distance resampling, Welch PSD.
//!
//! ```
//! use railfdi::vehicle::{VehicleModel, VehicleParams};
//! let model = VehicleModel::new(VehicleParams::default())?;
//! let modes = model.modes()?;
//! assert_eq!(modes.modes.len(), 9);
//! # Ok::<(), railfdi::vehicle::VehicleError>(())
//! ```

pub use railfdi_core as core;
pub use railfdi_detect as detect;
#[cfg(feature = "eval")]
pub use railfdi_eval as eval;
pub use railfdi_signal as signal;
pub use railfdi_sim as sim;
pub use railfdi_track as track;
pub use railfdi_vehicle as vehicle;

/// The README's code, compiled and run as a doctest so it stays true.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

/// The method guide's code, compiled and run as a doctest too.
#[doc = include_str!("../docs/method.md")]
#[cfg(doctest)]
pub struct MethodDoctests;
