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
    /// A measured profile too coarse for the run: at the run's lowest speed
    /// (taken as at least 10 m/s, the detectors' default minimum) its
    /// shortest wavelength passes the wheels below
    /// [`crate::scenario::MIN_PROFILE_NYQUIST_HZ`].
    #[error("measured profile spacing {spacing_m} m is too coarse: at {speed_mps} m/s it carries the track only up to {nyquist_hz:.1} Hz; need {min_hz} Hz (spacing at most {max_spacing_m:.4} m)")]
    CoarseProfile {
        /// The profile's spacing, m.
        spacing_m: f64,
        /// The speed it was judged at, m/s.
        speed_mps: f64,
        /// `V / (2 spacing)`, Hz.
        nyquist_hz: f64,
        /// The least accepted, Hz.
        min_hz: f64,
        /// The largest spacing that would do, m.
        max_spacing_m: f64,
    },
    /// A run of more samples than a scenario simulates at once.
    #[error("a run of {duration_s:e} s at {sample_rate_hz} Hz is more than the {max} samples a scenario simulates at once ({max_s:.0} s); split it into shorter runs")]
    TooLong {
        /// The duration asked for, s.
        duration_s: f64,
        /// The sample rate, Hz.
        sample_rate_hz: f64,
        /// The largest run, samples.
        max: usize,
        /// The largest run at that rate, s.
        max_s: f64,
    },
    /// Sensor noise to add with a standard deviation that is negative or
    /// not finite.
    #[error("sensor noise on {channel}: standard deviation {value} must be finite and >= 0")]
    NoiseSigma {
        /// `bounce`, `pitch` or `roll`.
        channel: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A part of each signature run too short to estimate noisy
    /// signatures from ([`crate::SignatureRuns::noise_estimate_base`]).
    #[error("noise estimate over the first {prefix_s} s of each run: a detector settles for {settle_s} s and needs {rows} rows after that")]
    NoisePrefix {
        /// The part asked for, s.
        prefix_s: f64,
        /// The detector's settle time, s.
        settle_s: f64,
        /// Rows it needs after that.
        rows: usize,
    },
    /// A manufacturing tolerance outside [0, 0.5), or too few vehicles to
    /// spread over it ([`crate::SpreadRuns::simulate`]).
    #[error("spread vehicles: {reason}")]
    Spread {
        /// Why.
        reason: String,
    },
    /// A recording the excitation cannot be identified from.
    #[error("identification: {reason}")]
    Identify {
        /// Why.
        reason: String,
    },
    /// A scenario of a batch ([`crate::simulate_batch`]) could not be
    /// simulated.
    #[error("scenario {index} of the batch: {error}")]
    InBatch {
        /// Index of the scenario in the batch (0-based).
        index: usize,
        /// Why.
        error: Box<SimError>,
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
