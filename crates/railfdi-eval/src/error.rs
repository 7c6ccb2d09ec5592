//! Errors of the evaluation crate.

use railfdi_detect::DetectError;
use railfdi_sim::SimError;
use railfdi_track::TrackError;
use railfdi_vehicle::VehicleError;

use crate::plot::PlotError;

/// Errors of a reproduction, a suite or a report. Each names what was
/// wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A suite or reproduction setting that cannot be used.
    #[error("setting `{field}`: {reason}")]
    Setting {
        /// The setting.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A detector, calibration or isolation failed.
    #[error(transparent)]
    Detect(#[from] DetectError),
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The vehicle model failed.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// A track setting failed.
    #[error(transparent)]
    Track(#[from] TrackError),
    /// Writing a file failed.
    #[error("writing `{path}`: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Writing a chart failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

pub(crate) fn write_file(path: &std::path::Path, text: &str) -> Result<(), EvalError> {
    std::fs::write(path, text).map_err(|source| EvalError::Io {
        path: path.display().to_string(),
        source,
    })
}

pub(crate) fn create_dir(path: &std::path::Path) -> Result<(), EvalError> {
    std::fs::create_dir_all(path).map_err(|source| EvalError::Io {
        path: path.display().to_string(),
        source,
    })
}
