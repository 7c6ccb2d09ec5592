//! A synthetic line with what a surveyed one has and a catalogue spectrum
//! lacks: [`LineConfig`].
//!
//! A real line is not one stationary Gaussian process. Its quality changes
//! along it by a few dB over kilometres; its amplitudes have heavier tails
//! than a Gaussian's (a bad stretch is worse than its spectrum says); its
//! cross-level has a spectrum of its own and may be coherent with the
//! mean profile (one rail rougher than the other); it carries rail joints,
//! isolated defects and short-wavelength corrugation. A line here is the
//! stationary profile of a [`ProfileConfig`] (mean, cross-level with its
//! coherence, [`crate::RailPair::CrossLevel`]) times an envelope that is a
//! function of the position on the line, plus corrugation and the
//! features laid at their positions on the line.
//!
//! Stretches of one line ([`LineConfig::stretch`]) share the envelope,
//! the joints and the defects at their positions; the random profile of
//! each is drawn from its own seed, which is what a stretch elsewhere on
//! the same line is, statistically, once it is further away than the
//! longest wavelength. A vehicle calibrated on one stretch and monitored
//! on another sees the same line, not the same rails.
//!
//! ```
//! use railfdi_track::{FraClass, Generator, LineConfig, ProfileConfig, RailPair, TrackSpectrum};
//! let line = LineConfig {
//!     profile: ProfileConfig {
//!         rails: RailPair::CrossLevel { spectrum: TrackSpectrum::Fra(FraClass::Class5), coherence: 0.5 },
//!         ..ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class4), Generator::Spectral)
//!     },
//!     quality_db: 3.0,
//!     ..LineConfig::default()
//! };
//! let a = line.stretch(0.0, 2000.0, 1)?;
//! let b = line.stretch(10_000.0, 2000.0, 2)?;
//! assert_eq!(a.len(), b.len());
//! assert!(b.start_m == 10_000.0 && a.left.elevation_m != b.left.elevation_m);
//! # Ok::<(), railfdi_track::TrackError>(())
//! ```

use std::f64::consts::{LN_10, PI};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::TrackError;
use crate::features::TrackFeatures;
use crate::profile::{Generator, Profile, ProfileConfig, RailPair, WavelengthBand};
use crate::psd::TrackSpectrum;

/// Wavelengths of the corrugation, m (short-pitch to long-pitch: at 50
/// m/s, 170-500 Hz).
pub const CORRUGATION_WAVELENGTHS_M: (f64, f64) = (0.1, 0.3);

/// Cosines summed in the random envelope.
const ENVELOPE_TERMS: usize = 8;

/// A synthetic line; see the [module](self).
#[derive(Debug, Clone, PartialEq)]
pub struct LineConfig {
    /// The stationary profile: mean spectrum, how the rails relate, band,
    /// spacing, the joints and defects; its seed is the line's (its
    /// envelope and features).
    pub profile: ProfileConfig,
    /// Peak change of the quality along the line, dB (the envelope's
    /// `q(x) = quality_db · sin(2π x / quality_wavelength_m + φ)`, on the
    /// density), 0 for none.
    pub quality_db: f64,
    /// Wavelength of the quality change, m.
    pub quality_wavelength_m: f64,
    /// Standard deviation of the log of a random slowly varying amplitude
    /// (a Gaussian scale mixture: heavier tails than a Gaussian's, kurtosis
    /// `3 e^{4σ²}`), 0 for none.
    pub envelope_log_sd: f64,
    /// Correlation length of that amplitude, m.
    pub envelope_length_m: f64,
    /// RMS corrugation on each rail (independent), m, over
    /// [`CORRUGATION_WAVELENGTHS_M`]; 0 for none.
    pub corrugation_rms_m: f64,
}

impl Default for LineConfig {
    /// FRA class 4 with the thesis's rails, no change along the line, no
    /// tails, no corrugation; 5 km quality wavelength and 200 m envelope
    /// length for when they are set.
    fn default() -> Self {
        Self {
            profile: ProfileConfig::new(
                TrackSpectrum::Fra(crate::psd::FraClass::Class4),
                Generator::Spectral,
            ),
            quality_db: 0.0,
            quality_wavelength_m: 5000.0,
            envelope_log_sd: 0.0,
            envelope_length_m: 200.0,
            corrugation_rms_m: 0.0,
        }
    }
}

impl LineConfig {
    /// Checks every field: the profile, the quality change (0-20 dB over a
    /// positive wavelength), the envelope (log sd in [0, 1], positive
    /// length), the corrugation (finite, >= 0; the grid at most a quarter
    /// of its shortest wavelength).
    pub fn validate(&self) -> Result<(), TrackError> {
        self.profile.validate()?;
        let bad = |field: &'static str, reason: String| Err(TrackError::Line { field, reason });
        if !(self.quality_db.is_finite() && (0.0..=20.0).contains(&self.quality_db)) {
            return bad(
                "quality_db",
                format!("{} dB: must be in 0-20", self.quality_db),
            );
        }
        if !(self.quality_wavelength_m.is_finite() && self.quality_wavelength_m > 0.0) {
            return bad(
                "quality_wavelength_m",
                format!("{} m: must be finite and > 0", self.quality_wavelength_m),
            );
        }
        if !(self.envelope_log_sd.is_finite() && (0.0..=1.0).contains(&self.envelope_log_sd)) {
            return bad(
                "envelope_log_sd",
                format!("{}: must be in 0-1", self.envelope_log_sd),
            );
        }
        if !(self.envelope_length_m.is_finite() && self.envelope_length_m > 0.0) {
            return bad(
                "envelope_length_m",
                format!("{} m: must be finite and > 0", self.envelope_length_m),
            );
        }
        if !(self.corrugation_rms_m.is_finite() && self.corrugation_rms_m >= 0.0) {
            return bad(
                "corrugation_rms_m",
                format!("{} m: must be finite and >= 0", self.corrugation_rms_m),
            );
        }
        if self.corrugation_rms_m > 0.0
            && self.profile.spacing_m > CORRUGATION_WAVELENGTHS_M.0 / 4.0
        {
            return bad(
                "corrugation_rms_m",
                format!(
                    "corrugation down to {} m needs a grid of at most {} m, the profile's is {} m",
                    CORRUGATION_WAVELENGTHS_M.0,
                    CORRUGATION_WAVELENGTHS_M.0 / 4.0,
                    self.profile.spacing_m
                ),
            );
        }
        Ok(())
    }

    /// The envelope's factor on the elevation at `x_m` and its derivative
    /// along the line (1/m).
    fn envelope(&self, terms: &Envelope, x_m: f64) -> (f64, f64) {
        // quality in dB on the density: amplitude factor 10^(q/20)
        let k = 2.0 * PI / self.quality_wavelength_m;
        let q = self.quality_db * (k * x_m + terms.quality_phase).sin();
        let dq = self.quality_db * k * (k * x_m + terms.quality_phase).cos();
        // unit-variance Gaussian-like n(x): E[exp(σ n)²] = exp(2σ²)
        let s = self.envelope_log_sd;
        let (mut n, mut dn) = (0.0, 0.0);
        let a = (2.0 / ENVELOPE_TERMS as f64).sqrt();
        for &(kappa, phase) in &terms.cosines {
            n += a * (kappa * x_m + phase).cos();
            dn -= a * kappa * (kappa * x_m + phase).sin();
        }
        let g = (LN_10 / 20.0 * q + s * n - s * s).exp();
        (g, g * (LN_10 / 20.0 * dq + s * dn))
    }

    /// The envelope's constants, drawn from the line's seed.
    fn envelope_terms(&self) -> Envelope {
        let mut rng = ChaCha8Rng::seed_from_u64(self.profile.seed);
        rng.set_stream(9);
        let quality_phase = 2.0 * PI * rng.random::<f64>();
        let k0 = 2.0 * PI / self.envelope_length_m;
        let cosines = (0..ENVELOPE_TERMS)
            .map(|_| {
                let kappa = k0 * 2f64.powf(2.0 * rng.random::<f64>() - 1.0);
                (kappa, 2.0 * PI * rng.random::<f64>())
            })
            .collect();
        Envelope {
            quality_phase,
            cosines,
        }
    }

    /// The quality factor on the density at `x_m` (`10^(q/10)`, the
    /// slow change alone, without the random envelope).
    pub fn quality_factor(&self, x_m: f64) -> f64 {
        let terms = self.envelope_terms();
        let q = self.quality_db
            * (2.0 * PI * x_m / self.quality_wavelength_m + terms.quality_phase).sin();
        10f64.powf(q / 10.0)
    }

    /// Both rails of the stretch `[start_m, start_m + length_m]` of the
    /// line, the random profile drawn from `stretch_seed`.
    pub fn stretch(
        &self,
        start_m: f64,
        length_m: f64,
        stretch_seed: u64,
    ) -> Result<Profile, TrackError> {
        self.validate()?;
        let line_seed = self.profile.seed;
        let stationary = ProfileConfig {
            seed: line_seed ^ stretch_seed.wrapping_mul(0x9e37_79b9_7f4a_7c15),
            features: TrackFeatures::none(),
            ..self.profile.clone()
        };
        let mut p = stationary.generate(start_m, length_m)?;
        let terms = self.envelope_terms();
        let dx = p.spacing_m;
        for i in 0..p.len() {
            let (g, dg) = self.envelope(&terms, start_m + i as f64 * dx);
            for rail in [&mut p.left, &mut p.right] {
                let z = rail.elevation_m[i];
                rail.elevation_m[i] = g * z;
                rail.slope[i] = g * rail.slope[i] + dg * z;
            }
        }
        if self.corrugation_rms_m > 0.0 {
            let (short, long) = CORRUGATION_WAVELENGTHS_M;
            let band = WavelengthBand {
                shortest_m: short,
                longest_m: long,
            };
            let (lo, hi) = band.wavenumbers_rad_per_m();
            // A / Ω² over the band: variance A (1/lo - 1/hi)
            let roughness = self.corrugation_rms_m.powi(2) / (1.0 / lo - 1.0 / hi);
            let n = p.len();
            for (k, rail) in [&mut p.left, &mut p.right].into_iter().enumerate() {
                let c = ProfileConfig {
                    band,
                    spacing_m: dx,
                    rails: RailPair::IndependentDifference { fraction: 0.0 },
                    seed: stationary.seed.wrapping_add(1 + k as u64),
                    ..ProfileConfig::new(
                        TrackSpectrum::Thesis {
                            roughness_m2_rad_per_m: roughness,
                        },
                        Generator::Spectral,
                    )
                }
                .generate(start_m, length_m)?;
                for i in 0..n.min(c.len()) {
                    rail.elevation_m[i] += c.left.elevation_m[i];
                    rail.slope[i] += c.left.slope[i];
                }
            }
        }
        self.profile
            .features
            .apply(line_seed, start_m, dx, &mut p.left, &mut p.right);
        Ok(p)
    }
}

/// Range of a drawn line's mean-profile roughness `A`, m²·rad/m
/// (log-uniform; as the suite's drawn shapes, ERRI low to FRA class 1).
pub const DRAWN_ROUGHNESS_M2_RAD_PER_M: (f64, f64) = (3e-7, 3e-5);
/// Range of a drawn line's mean-profile critical wavenumber, rad/m.
pub const DRAWN_CRITICAL_RAD_PER_M: (f64, f64) = (0.4, 1.6);
/// Range of a drawn line's cross-level critical wavenumber, rad/m: a
/// corner of its own, from a cross-level steeper than the mean to one
/// flatter.
pub const DRAWN_CROSS_CRITICAL_RAD_PER_M: (f64, f64) = (0.2, 3.0);
/// Range of a drawn line's cross-level density over the mean's at 1
/// rad/m (log-uniform): the thesis's 0.01 to half again the vertical's.
pub const DRAWN_CROSS_LEVEL_RATIO: (f64, f64) = (0.01, 1.5);
/// Largest `|ρ|` of a drawn line's cross-level with the mean (uniform).
pub const DRAWN_MAX_COHERENCE: f64 = 0.6;
/// Largest quality change of a drawn line, dB (uniform from 0), over a
/// wavelength drawn in 2-8 km.
pub const DRAWN_MAX_QUALITY_DB: f64 = 3.0;
/// Largest log-amplitude sd of a drawn line's envelope (uniform from 0).
pub const DRAWN_MAX_ENVELOPE_LOG_SD: f64 = 0.35;
/// Largest RMS corrugation of a drawn line, m (uniform from 0).
pub const DRAWN_MAX_CORRUGATION_M: f64 = 20e-6;

impl LineConfig {
    /// A line drawn from `seed`, for tests and the suite: a mean profile of
    /// the FRA/ERRI shape with drawn constants (a low corner in half the
    /// draws), a cross-level of the same form with a corner of its own at
    /// a drawn level and correlation with the mean, a quality change along
    /// it, heavy-tailed amplitudes, corrugation, and in half the draws
    /// rail joints ([`crate::RailJoints::typical`]), in half isolated
    /// defects ([`crate::IsolatedDefects::typical`]). The ranges are the
    /// `DRAWN_*` constants of this module.
    pub fn drawn(seed: u64) -> LineConfig {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(0x6c69_6e65);
        let mut log_uniform = |(lo, hi): (f64, f64)| -> f64 {
            (lo.ln() + (hi.ln() - lo.ln()) * rng.random::<f64>()).exp()
        };
        let roughness = log_uniform(DRAWN_ROUGHNESS_M2_RAD_PER_M);
        let critical = log_uniform(DRAWN_CRITICAL_RAD_PER_M);
        let corner = log_uniform((0.01, 0.05));
        let cross_critical = log_uniform(DRAWN_CROSS_CRITICAL_RAD_PER_M);
        let ratio = log_uniform(DRAWN_CROSS_LEVEL_RATIO);
        let quality_wavelength_m = log_uniform((2000.0, 8000.0));
        let envelope_length_m = log_uniform((100.0, 400.0));
        let mut uniform = |hi: f64| hi * rng.random::<f64>();
        let has_corner = uniform(1.0) < 0.5;
        let coherence = DRAWN_MAX_COHERENCE * (2.0 * uniform(1.0) - 1.0);
        let quality_db = uniform(DRAWN_MAX_QUALITY_DB);
        let envelope_log_sd = uniform(DRAWN_MAX_ENVELOPE_LOG_SD);
        let corrugation_rms_m = uniform(DRAWN_MAX_CORRUGATION_M);
        let joints = uniform(1.0) < 0.5;
        let defects = uniform(1.0) < 0.5;
        let mean = TrackSpectrum::Rational {
            roughness_m2_rad_per_m: roughness,
            low_corner_rad_per_m: if has_corner { corner } else { 0.0 },
            critical_rad_per_m: critical,
        };
        // the cross-level's roughness that gives `ratio` of the mean's density at 1 rad/m
        let shape = |a: f64, r: f64, c: f64| a * c * c / ((1.0 + r * r) * (1.0 + c * c));
        let at_one = shape(roughness, if has_corner { corner } else { 0.0 }, critical);
        let cross = TrackSpectrum::Rational {
            roughness_m2_rad_per_m: ratio * at_one / shape(1.0, 0.0, cross_critical),
            low_corner_rad_per_m: 0.0,
            critical_rad_per_m: cross_critical,
        };
        LineConfig {
            profile: ProfileConfig {
                rails: RailPair::CrossLevel {
                    spectrum: cross,
                    coherence,
                },
                seed,
                features: TrackFeatures {
                    joints: joints.then(crate::RailJoints::typical),
                    defects: defects.then(crate::IsolatedDefects::typical),
                },
                ..ProfileConfig::new(mean, Generator::Spectral)
            },
            quality_db,
            quality_wavelength_m,
            envelope_log_sd,
            envelope_length_m,
            corrugation_rms_m,
        }
    }
}

/// The random constants of a line's envelope.
struct Envelope {
    quality_phase: f64,
    /// Wavenumber (rad/m) and phase of each cosine.
    cosines: Vec<(f64, f64)>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::psd::FraClass;

    fn line() -> LineConfig {
        LineConfig {
            profile: ProfileConfig {
                rails: RailPair::CrossLevel {
                    spectrum: TrackSpectrum::Fra(FraClass::Class5),
                    coherence: 0.3,
                },
                seed: 3,
                ..ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class4), Generator::Spectral)
            },
            quality_db: 3.0,
            quality_wavelength_m: 4000.0,
            envelope_log_sd: 0.3,
            envelope_length_m: 150.0,
            corrugation_rms_m: 20e-6,
        }
    }

    fn rms(x: &[f64]) -> f64 {
        (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
    }

    #[test]
    fn the_quality_changes_along_the_line_as_asked() {
        let l = line();
        let plain = LineConfig {
            quality_db: 0.0,
            envelope_log_sd: 0.0,
            corrugation_rms_m: 0.0,
            ..l.clone()
        };
        // where the quality factor is highest and lowest, 2 km apart
        let xs: Vec<f64> = (0..400).map(|i| 10.0 * i as f64).collect();
        let best = xs
            .iter()
            .copied()
            .max_by(|a, b| l.quality_factor(*a).total_cmp(&l.quality_factor(*b)))
            .expect("points");
        let worst = best + 2000.0;
        let q = |x| 10.0 * l.quality_factor(x).log10();
        assert!((q(best) - 3.0).abs() < 0.01 && (q(worst) + 3.0).abs() < 0.01);
        let with = LineConfig {
            envelope_log_sd: 0.0,
            corrugation_rms_m: 0.0,
            ..l.clone()
        };
        // the same random profile, the envelope on it: ±3 dB ≈ ×1.41 / ×0.71 near the peaks
        let (a, b) = (
            with.stretch(best - 50.0, 100.0, 7).expect("valid"),
            plain.stretch(best - 50.0, 100.0, 7).expect("valid"),
        );
        let ratio = rms(&a.left.elevation_m) / rms(&b.left.elevation_m);
        assert!((ratio - 10f64.powf(3.0 / 20.0)).abs() < 0.01, "{ratio}");
    }

    #[test]
    fn the_envelope_gives_heavy_tails_and_keeps_the_slope_consistent() {
        let l = LineConfig {
            quality_db: 0.0,
            corrugation_rms_m: 0.0,
            envelope_log_sd: 0.5,
            ..line()
        };
        let p = l.stretch(0.0, 20_000.0, 1).expect("valid");
        let x = &p.left.slope;
        let m2 = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        let m4 = x.iter().map(|v| v.powi(4)).sum::<f64>() / x.len() as f64;
        let kurtosis = m4 / (m2 * m2);
        // 3 e^{4σ²} = 8.2 for σ = 0.5; a Gaussian's is 3
        assert!(kurtosis > 5.0, "{kurtosis}");
        // the slope is the derivative of the elevation (central differences)
        let z = &p.left.elevation_m;
        let dx = p.spacing_m;
        let (mut err, mut size) = (0.0f64, 0.0f64);
        for i in 1..z.len() - 1 {
            let d = (z[i + 1] - z[i - 1]) / (2.0 * dx);
            err = err.max((d - p.left.slope[i]).abs());
            size = size.max(d.abs());
        }
        assert!(err < 0.05 * size, "{err} of {size}");
    }

    #[test]
    fn corrugation_adds_its_rms_on_each_rail() {
        let l = line();
        let without = LineConfig {
            corrugation_rms_m: 0.0,
            ..l.clone()
        };
        let (a, b) = (
            l.stretch(0.0, 500.0, 2).expect("valid"),
            without.stretch(0.0, 500.0, 2).expect("valid"),
        );
        for (ra, rb) in [(&a.left, &b.left), (&a.right, &b.right)] {
            let d: Vec<f64> = ra
                .elevation_m
                .iter()
                .zip(&rb.elevation_m)
                .map(|(x, y)| x - y)
                .collect();
            assert!((rms(&d) / 20e-6 - 1.0).abs() < 0.1, "{}", rms(&d));
        }
    }

    #[test]
    fn drawn_lines_are_valid_and_spread_over_their_ranges() {
        let lines: Vec<_> = (0..64).map(LineConfig::drawn).collect();
        let mut ratios = Vec::new();
        for l in &lines {
            l.validate().expect("a valid line");
            let RailPair::CrossLevel {
                spectrum,
                coherence,
            } = &l.profile.rails
            else {
                panic!("{:?}", l.profile.rails)
            };
            assert!(coherence.abs() <= DRAWN_MAX_COHERENCE);
            let r = spectrum.density_distance(1.0).expect("valid")
                / l.profile.spectrum.density_distance(1.0).expect("valid");
            assert!((0.0099..=1.51).contains(&r), "{r}");
            ratios.push(r);
        }
        ratios.sort_by(f64::total_cmp);
        assert!(ratios[0] < 0.03 && ratios[63] > 0.7, "{ratios:?}");
        assert_eq!(LineConfig::drawn(5), LineConfig::drawn(5));
        assert_ne!(LineConfig::drawn(5), LineConfig::drawn(6));
        assert!(lines.iter().any(|l| l.profile.features.joints.is_some()));
        assert!(lines.iter().any(|l| l.profile.features.defects.is_none()));
    }

    #[test]
    fn bad_lines_name_the_field() {
        for (l, field) in [
            (
                LineConfig {
                    quality_db: -1.0,
                    ..line()
                },
                "quality_db",
            ),
            (
                LineConfig {
                    envelope_log_sd: 2.0,
                    ..line()
                },
                "envelope_log_sd",
            ),
            (
                LineConfig {
                    profile: ProfileConfig {
                        spacing_m: 0.05,
                        ..line().profile
                    },
                    ..line()
                },
                "corrugation_rms_m",
            ),
        ] {
            let e = l.stretch(0.0, 100.0, 1).expect_err("invalid").to_string();
            assert!(e.contains(field), "{e}");
        }
    }
}
