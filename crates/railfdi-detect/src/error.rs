//! Errors of the detectors crate.

use railfdi_core::CoreError;
use railfdi_signal::SignalError;

/// Errors of this crate. Each names what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DetectError {
    /// A value that must be finite and positive is not.
    #[error("`{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Name of the value.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The window cannot hold the wheelbase delay at the lowest speed.
    #[error(
        "window of {window} samples is not longer than the lag of {lag} samples (2 L_bx / V at the minimum speed {min_speed_mps} m/s)"
    )]
    WindowShorterThanLag {
        /// Window, samples.
        window: usize,
        /// Largest lag, samples.
        lag: usize,
        /// The speed that gives it, m/s.
        min_speed_mps: f64,
    },
    /// A window of more samples than a detector holds.
    #[error("a window of {window_s} s at {sample_rate_hz} Hz is longer than the {max} samples a detector holds")]
    WindowTooLong {
        /// The window, s.
        window_s: f64,
        /// The sample rate, Hz.
        sample_rate_hz: f64,
        /// The largest window, samples.
        max: usize,
    },
    /// A frame whose speed is not usable (non-finite, <= 0, or below the
    /// configured minimum). The detector treats the frame as a gap.
    #[error("frame {index}: speed {speed_mps} m/s is not usable (need a finite speed >= {min_speed_mps} m/s)")]
    Speed {
        /// Index of the frame among all offered.
        index: u64,
        /// The speed, m/s.
        speed_mps: f64,
        /// The configured minimum, m/s.
        min_speed_mps: f64,
    },
    /// A frame with a non-finite acceleration. The detector treats the
    /// frame as a gap.
    #[error("frame {index}: {channel} is not finite ({value})")]
    NonFinite {
        /// Index of the frame among all offered.
        index: u64,
        /// `bounce`, `pitch` or `roll`.
        channel: &'static str,
        /// The value.
        value: f64,
    },
    /// A frame with an acceleration beyond [`crate::MAX_ACCELERATION`]: no
    /// sensor measures it, and its square over a window would swamp or
    /// overflow the sums. The detector treats the frame as a gap.
    #[error("frame {index}: {channel} = {value:e} is outside the physical range ±{limit:e}")]
    OutOfRange {
        /// Index of the frame among all offered.
        index: u64,
        /// `bounce`, `pitch` or `roll`.
        channel: &'static str,
        /// The value.
        value: f64,
        /// The largest magnitude accepted.
        limit: f64,
    },
    /// Calibration data that cannot support a calibration.
    #[error("calibration: {reason}")]
    Calibration {
        /// What is missing or wrong.
        reason: String,
    },
    /// Indicator vectors of different lengths or names.
    #[error("indicator mismatch: {what}")]
    Indicators {
        /// What differs.
        what: String,
    },
    /// From the signal crate.
    #[error(transparent)]
    Signal(#[from] SignalError),
    /// A bogie or corner name, or a bogie geometry, refused.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A timestamp the record's timeline refuses.
    #[error(transparent)]
    Timeline(#[from] crate::timeline::TimelineError),
    /// A name that is not one of a closed set (a detector, a rule, a
    /// prefilter).
    #[error("unknown {what} `{value}`; expected {expected}")]
    UnknownName {
        /// What was being named, e.g. `detector`.
        what: &'static str,
        /// The text given.
        value: String,
        /// The accepted names.
        expected: &'static str,
    },
    /// A signature source ([`crate::calibrator::SignatureSource`]) could
    /// not make the fault signatures.
    #[error("fault signatures: {reason}")]
    Signatures {
        /// Why.
        reason: String,
    },
    /// A field of a calibration (as stored or as built) that cannot be
    /// used; `field` is its path, e.g. `baseline.std[3]`.
    #[error("calibration field `{field}`: {reason}")]
    Field {
        /// Path of the field.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, DetectError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(DetectError::NotPositive { field, value })
    }
}

/// `value` if it is finite and at least 0, else a [`DetectError::Field`]
/// naming `field`.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, DetectError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(self::field(
            field,
            format!("must be finite and >= 0, got {value}"),
        ))
    }
}

/// A [`DetectError::Field`]: the field's path and what is wrong with it.
pub(crate) fn field(field: impl Into<String>, reason: impl Into<String>) -> DetectError {
    DetectError::Field {
        field: field.into(),
        reason: reason.into(),
    }
}
