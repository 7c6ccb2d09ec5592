//! Vertical track irregularity: power spectral densities in distance and in
//! time (thesis 2.6, SPEC §3).
//!
//! Conventions: wavenumber `Ω` in rad/m, angular frequency `ω = V Ω` in
//! rad/s. Every density here is one-sided, so the variance of the profile
//! over a band is `∫ S(Ω) dΩ` over that band (Ω > 0), and in time
//! `S(ω) = S(Ω) / V` (thesis eq 2.36) gives the same variance.
//!
//! ```
//! use railfdi_track::{FraClass, TrackSpectrum};
//! let s = TrackSpectrum::Fra(FraClass::Class4);
//! let band = (2.0 * std::f64::consts::PI / 70.0, 2.0 * std::f64::consts::PI / 1.0);
//! let var = s.variance_m2(band.0, band.1)?;
//! assert!(var > 0.0);
//! // the same variance in time at 50 m/s
//! let t = s.density_time(2.0 * std::f64::consts::PI, 50.0)?;
//! assert!((t - s.density_distance(2.0 * std::f64::consts::PI / 50.0)? / 50.0).abs() < 1e-18);
//! # Ok::<(), railfdi_track::TrackError>(())
//! ```

pub mod psd;

pub use psd::{ErriLevel, FraClass, TrackError, TrackSpectrum};
