//! The crate's error type.

use crate::geometry::DamperId;

/// Everything that can go wrong when building or running a vehicle model.
///
/// Each variant names the offending field or value so that a message read by
/// a person says what to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum VehicleError {
    /// A parameter that must be finite and strictly positive is not.
    #[error("vehicle parameter `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Name of the parameter field.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A parameter that must be finite and non-negative is not.
    #[error("vehicle parameter `{field}` must be finite and >= 0, got {value}")]
    Negative {
        /// Name of the parameter field.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The vehicle's discretisation at the sample rate is not finite: its
    /// parameters put modes so far beyond the step (or so large a gain)
    /// that the matrix exponential or the output map overflows.
    #[error("the vehicle cannot be simulated at {sample_rate_hz} Hz: {what} are not finite (are its masses, stiffnesses and dampings physical?)")]
    NotDiscretisable {
        /// The sample rate, Hz.
        sample_rate_hz: f64,
        /// What overflowed.
        what: &'static str,
    },
    /// A simulator kernel was asked for that this processor does not run.
    #[error("the {0} simulator kernel needs an instruction set this processor does not have (the widest it runs is {best})", best = crate::kernel::Kernel::best())]
    KernelUnavailable(crate::kernel::Kernel),
    /// The sample rate is not finite and positive.
    #[error("sample rate must be finite and > 0 Hz, got {0} Hz")]
    SampleRate(f64),
    /// A bilinear damper ratio is not finite and non-negative.
    #[error("bilinear damper {which} ratio must be finite and >= 0, got {value}")]
    DamperRatio {
        /// `"extension"` or `"compression"`.
        which: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A fault's remaining damping fraction is outside `[0, 1]`.
    #[error("fault on {damper}: remaining damping fraction must be in [0, 1], got {value}")]
    FaultLevel {
        /// The damper the fault was scheduled on.
        damper: DamperId,
        /// The rejected fraction.
        value: f64,
    },
    /// A fault's onset time is negative or not finite.
    #[error("fault on {damper}: onset time must be finite and >= 0 s, got {value} s")]
    FaultOnset {
        /// The damper the fault was scheduled on.
        damper: DamperId,
        /// The rejected onset time in seconds.
        value: f64,
    },
    /// A wheel input sample holds a NaN or infinite value.
    #[error("wheel input sample {sample}: {quantity} at contact {contact} is {value}")]
    NonFiniteInput {
        /// Index of the sample in the stream (0-based).
        sample: u64,
        /// `"displacement"` or `"velocity"`.
        quantity: &'static str,
        /// Contact index 0..8 (see [`crate::geometry::Contact`]).
        contact: usize,
        /// The rejected value.
        value: f64,
    },
    /// A sensor-noise level is negative or not finite.
    #[error("sensor noise level must be finite and >= 0, got {0}")]
    NoiseLevel(f64),
    /// The number of corrector iterations or substeps is zero.
    #[error("simulator option `{field}` must be >= 1, got {value}")]
    ZeroCount {
        /// Name of the option.
        field: &'static str,
        /// The rejected value.
        value: usize,
    },
    /// The eigenvalue solver failed to converge.
    #[error("eigendecomposition of the state matrix did not converge")]
    Eigen,
    /// A matrix that must be invertible is singular.
    #[error("{0} is singular")]
    Singular(&'static str),
    /// A side-view bogie parameter is invalid.
    #[error("side-view bogie parameter `{field}` must be finite and {rule}, got {value}")]
    SideView {
        /// Name of the parameter field.
        field: &'static str,
        /// The rule it broke (`"> 0"` or `">= 0"`).
        rule: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The model has a mode at this frequency with no damping, so its
    /// response is unbounded.
    #[error("the model's response at {frequency_hz} Hz is unbounded (an undamped mode)")]
    SingularResponse {
        /// The frequency, Hz.
        frequency_hz: f64,
    },
    /// A bogie, corner or damper name, or a bogie geometry, refused.
    #[error(transparent)]
    Core(#[from] railfdi_core::CoreError),
    /// A name that is not one of a closed set (a damper law, a kernel).
    #[error("unknown {what} `{value}`; expected {expected}")]
    UnknownName {
        /// What was being named, e.g. `corner`.
        what: &'static str,
        /// The text given.
        value: String,
        /// The accepted names.
        expected: &'static str,
    },
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), VehicleError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(VehicleError::NotPositive { field, value })
    }
}

pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<(), VehicleError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(VehicleError::Negative { field, value })
    }
}
