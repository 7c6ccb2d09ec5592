//! The 13-DoF vertical railway vehicle of the thesis: parameters, model
//! assembly, modal analysis, side-view bogie transfer functions, damper laws,
//! fault schedules and a fast, stable simulator.
//!
//! Sign conventions are in [`geometry`].
//!
//! ```
//! use railfdi_vehicle::{VehicleModel, VehicleParams};
//! let model = VehicleModel::new(VehicleParams::default())?;
//! for mode in &model.modes()?.modes {
//!     println!("{:24} {:6.2} Hz  ζ = {:.2}",
//!         mode.label.map_or("?", |l| l.name()), mode.frequency_hz, mode.damping_ratio);
//! }
//! # Ok::<(), railfdi_vehicle::VehicleError>(())
//! ```

pub mod damper;
pub mod discretise;
pub mod error;
pub mod excitation;
pub mod geometry;
pub mod kernel;
pub mod modal;
pub mod model;
pub mod noise;
pub mod params;
pub mod reference;
pub mod side_view;
pub mod simulate;
mod step;

pub use damper::{DamperLaw, Fault, FaultSchedule};
pub use error::VehicleError;
pub use geometry::{Bogie, BogieGeometry, Contact, Corner, DamperId, Dof};
pub use kernel::Kernel;
pub use modal::{Body, ModalAnalysis, Mode, ModeLabel, Motion};
pub use model::{Output, RailPattern, StateSpace, TrackTransfer, VehicleModel};
pub use noise::{NoiseScale, SensorNoise};
pub use params::{CheckedParams, VehicleParams};
pub use simulate::{
    Accelerations, BodyAcceleration, BodySeries, BogieResponse, Response, SimConfig, Simulator,
    WheelInput,
};
