//! Errors of the fleet crate.

use std::path::PathBuf;

/// Errors of this crate. Each names the file, column, vehicle or row.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FleetError {
    /// A file that cannot be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A recording the reader refuses, or a table that cannot be
    /// written (it names the file, row and column).
    #[error(transparent)]
    Recording(#[from] railfdi_recording::RecordingError),
    /// No files match the recordings' path.
    #[error("{pattern}: no Parquet recordings there")]
    NoRecordings {
        /// The directory, file or pattern.
        pattern: String,
    },
    /// A vehicle without a calibration.
    #[error("vehicle `{vehicle_id}`: no calibration in the calibrations table (it has {known})")]
    MissingCalibration {
        /// The vehicle.
        vehicle_id: String,
        /// The vehicles it has, for the message.
        known: String,
    },
    /// A recording's bogie that its vehicle's calibration does not fit.
    #[error("vehicle `{vehicle_id}` bogie {bogie}: {reason}")]
    Calibration {
        /// The vehicle.
        vehicle_id: String,
        /// The bogie.
        bogie: i64,
        /// What is wrong.
        reason: String,
    },
    /// From the detectors crate, with the vehicle it concerns.
    #[error("vehicle `{vehicle_id}` bogie {bogie}, time {time_s} s: {source}")]
    Detect {
        /// The vehicle.
        vehicle_id: String,
        /// The bogie.
        bogie: i64,
        /// The sample's time, s.
        time_s: f64,
        /// The error.
        source: railfdi_detect::DetectError,
    },
    /// From the query engine.
    #[error("query engine: {0}")]
    Engine(String),
    /// An error the window function raised inside the engine (it names
    /// the vehicle and bogie).
    #[error("{0}")]
    InEngine(String),
}

impl From<datafusion::error::DataFusionError> for FleetError {
    fn from(e: datafusion::error::DataFusionError) -> Self {
        // an error raised inside the window function comes back wrapped;
        // its own text is what names the vehicle
        match e.find_root() {
            datafusion::error::DataFusionError::Execution(message) => {
                FleetError::InEngine(message.clone())
            }
            root => FleetError::Engine(root.strip_backtrace()),
        }
    }
}
