//! Errors of the track crate.

use railfdi_vehicle::VehicleError;

/// Errors of this crate. Each names the value that was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrackError {
    /// A value that must be finite and positive is not.
    #[error("`{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Name of the value.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A value that must be finite and non-negative is not.
    #[error("`{field}` must be finite and >= 0, got {value}")]
    Negative {
        /// Name of the value.
        field: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A wavenumber band whose lower edge is not below its upper edge.
    #[error("band must have 0 < low < high, got low = {low}, high = {high} rad/m")]
    Band {
        /// Lower edge, rad/m.
        low: f64,
        /// Upper edge, rad/m.
        high: f64,
    },
    /// A rational spectrum whose low corner is not below its critical
    /// wavenumber.
    #[error("spectrum corners must have 0 <= Ω_r < Ω_c, got Ω_r = {low_corner_rad_per_m}, Ω_c = {critical_rad_per_m} rad/m")]
    Corners {
        /// Low corner `Ω_r`, rad/m.
        low_corner_rad_per_m: f64,
        /// Critical wavenumber `Ω_c`, rad/m.
        critical_rad_per_m: f64,
    },
    /// A track feature (joints, defects) that cannot be laid.
    #[error("track feature `{field}`: {reason}")]
    Feature {
        /// The field, `joints.…` or `defects.…`.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A wavelength band whose shortest wavelength is not below its longest.
    #[error(
        "wavelength band must have 0 < shortest < longest, got shortest = {shortest_m} m, longest = {longest_m} m"
    )]
    WavelengthBand {
        /// Shortest wavelength, m.
        shortest_m: f64,
        /// Longest wavelength, m.
        longest_m: f64,
    },
    /// A grid too coarse for the band: the shortest wavelength needs at
    /// least 4 grid points.
    #[error("spacing {spacing_m} m is too coarse for a shortest wavelength of {shortest_m} m (need spacing <= shortest / 4)")]
    Spacing {
        /// Grid spacing, m.
        spacing_m: f64,
        /// Shortest wavelength of the band, m.
        shortest_m: f64,
    },
    /// A generator that cannot realise the requested spectrum.
    #[error("the {generator} generator cannot realise {spectrum}")]
    Unsupported {
        /// Generator name.
        generator: &'static str,
        /// The spectrum, as `Debug` text.
        spectrum: String,
    },
    /// The `thesis` input variant needs the white slope that only the thesis
    /// generator makes.
    #[error("the `thesis` input variant needs the thesis generator (it feeds the dampers the white velocity before the low-pass)")]
    VariantNeedsThesisGenerator,
    /// A speed table that is not usable.
    #[error("speed table point {index}: {reason}")]
    SpeedTable {
        /// Index of the offending point.
        index: usize,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A profile too long to hold.
    #[error("a profile of {length_m} m at {spacing_m} m spacing needs {points} points, more than {max} allowed")]
    TooLong {
        /// Requested length, m.
        length_m: f64,
        /// Grid spacing, m.
        spacing_m: f64,
        /// Points it would need.
        points: f64,
        /// Limit.
        max: usize,
    },
    /// A position outside the generated profile.
    #[error("position {position_m} m is outside the profile [{start_m}, {end_m}] m")]
    OutsideProfile {
        /// Requested position, m.
        position_m: f64,
        /// First point of the profile, m.
        start_m: f64,
        /// Last point of the profile, m.
        end_m: f64,
    },
    /// A measured profile that cannot be used: `what` says why, naming the
    /// point where it applies.
    #[error("measured profile: {what}")]
    Measured {
        /// What is wrong.
        what: String,
    },
    /// A synthetic line's setting that cannot be used.
    #[error("line `{field}`: {reason}")]
    Line {
        /// The field of the line.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A mean/cross-level correlation outside [−1, 1].
    #[error("cross-level coherence must be a correlation in [-1, 1], got {value}")]
    Coherence {
        /// The value given.
        value: f64,
    },
    /// A tabulated spectrum that cannot be used: `reason` names the point
    /// or the exponent.
    #[error("tabulated spectrum: {reason}")]
    Tabulated {
        /// What is wrong.
        reason: String,
    },
    /// A spectrum name that is not in the catalogue.
    #[error("unknown track spectrum `{0}`; one of {names}", names = crate::psd::SPECTRUM_NAMES.join(", "))]
    UnknownSpectrum(String),
    /// Invalid vehicle parameters.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, TrackError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(TrackError::NotPositive { field, value })
    }
}

pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, TrackError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(TrackError::Negative { field, value })
    }
}
