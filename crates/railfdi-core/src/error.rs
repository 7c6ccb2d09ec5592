//! The crate's error type.

/// A value or name the shared types refuse. Each variant names what was
/// wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// A length that must be finite and strictly positive is not.
    #[error("`{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Name of the value.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A name that is not one of a closed set (a bogie, a corner).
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

pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, CoreError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CoreError::NotPositive { field, value })
    }
}
