//! Errors of the simulation crate.

use railfdi_detect::DetectError;
use railfdi_track::TrackError;
use railfdi_vehicle::VehicleError;

/// Errors of this crate: a scenario that cannot be simulated, or a
/// detector that cannot be run on the result. Each names what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A value that must be finite and positive is not.
    #[error("scenario `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Name of the value.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// From the vehicle crate.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// From the track crate.
    #[error(transparent)]
    Track(#[from] TrackError),
    /// From the detectors crate.
    #[error(transparent)]
    Detect(#[from] DetectError),
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, SimError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SimError::NotPositive { field, value })
    }
}
