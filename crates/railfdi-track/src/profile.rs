//! Random rail profiles in distance: three generators, two rails.
//!
//! A [`ProfileConfig`] makes a [`Profile`]: the elevation `z(x)` (m) and
//! slope `dz/dx` of the left and right rail on a uniform grid in distance
//! `x` (m). A vehicle at position `x(t)` with speed `V(t)` then sees the
//! displacement `z(x(t))` and the velocity `V(t) dz/dx` at each wheel, at
//! any speed profile (see [`crate::wheel`]).
//!
//! Generators (`Ω` is the wavenumber in rad/m, `[Ω_lo, Ω_hi]` the band
//! `2π/longest .. 2π/shortest`, `dx` the grid spacing):
//!
//! * [`Generator::Thesis`]: thesis 2.6, Fig 2.8, moved from time to
//!   distance: white slope with one-sided density `S₀` (so white vertical
//!   velocity `V dz/dx` at any speed), a first-order low-pass at `Ω_lp`,
//!   trapezoidal integration. It realises
//!   `S₀ / (Ω² (1 + (Ω/Ω_lp)²))`, which is eq 2.37 with `S₀ = 2π A_v` and
//!   `Ω_lp = Ω_c`, or eq 2.38 (`S₀ = A_v`) rolled off at `Ω_lp = Ω_hi`.
//!   With `dx = V / f_s` and `Ω_hi = 2π · 80 Hz / V` it is the thesis's
//!   time-domain scheme at speed `V` sample for sample. No low-wavenumber
//!   limit (the profile is a random walk, as in the thesis). It also keeps
//!   the white slope, which the `thesis` input variant feeds to the dampers.
//! * [`Generator::ShapingFilter`]: white noise through the two-pole filter
//!   whose power response is the spectrum's rational form
//!   `a / ((Ω² + r²)(Ω² + c²))`, discretised exactly (Van Loan), started in
//!   its stationary state. Poles at zero are moved to `Ω_lo / 2` and a
//!   missing second pole is put at `2 Ω_hi`, so the realised density is
//!   within 1 dB of the nominal over the band.
//! * [`Generator::Spectral`]: a sum of cosines at the bins of an inverse
//!   real FFT, one random phase each, amplitude from the exact integral of
//!   the spectrum over the bin clipped to the band. The band variance is
//!   exact; nothing outside the band. Any [`TrackSpectrum`] works.
//!
//! Features: dipped rail joints and isolated defects can be laid on the
//! random profile ([`crate::features`], [`ProfileConfig::features`]).
//!
//! Rails: by default the thesis's right rail, the left plus 10 % of an
//! independent track of the same spectrum; or a cross-level spectrum
//! ([`RailPair::CrossLevel`]).
//!
//! Random numbers come from ChaCha8 (portable, one stream per component),
//! and generation is sequential, so a seed gives the same profile on every
//! run and from any thread.
//!
//! ```
//! use railfdi_track::{Generator, ProfileConfig, TrackSpectrum, FraClass};
//! let cfg = ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class4), Generator::Spectral);
//! let profile = cfg.generate(0.0, 500.0)?;
//! let s = profile.sample(railfdi_track::Rail::Left, 123.4)?;
//! assert!(s.elevation_m.abs() < 0.05);
//! # Ok::<(), railfdi_track::TrackError>(())
//! ```

use std::f64::consts::PI;
use std::sync::Arc;

use nalgebra::{Matrix2, Matrix4, Vector4};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use crate::error::{non_negative, positive, TrackError};
use crate::features::TrackFeatures;
use crate::psd::TrackSpectrum;

/// Most grid points a profile may have (2^27, 1 GiB per array).
pub const MAX_POINTS: usize = 1 << 27;

/// A band of wavelengths, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WavelengthBand {
    /// Shortest wavelength, m.
    pub shortest_m: f64,
    /// Longest wavelength, m.
    pub longest_m: f64,
}

impl Default for WavelengthBand {
    /// 0.25 m to 100 m: up to 80 Hz at 20 m/s and 320 Hz at 80 m/s, down to
    /// 0.2 Hz at 20 m/s, below every mode of the vehicle.
    fn default() -> Self {
        Self {
            shortest_m: 0.25,
            longest_m: 100.0,
        }
    }
}

impl WavelengthBand {
    /// Checks `0 < shortest < longest`, both finite.
    pub fn validate(&self) -> Result<(), TrackError> {
        let (s, l) = (self.shortest_m, self.longest_m);
        if s.is_finite() && l.is_finite() && s > 0.0 && s < l {
            Ok(())
        } else {
            Err(TrackError::WavelengthBand {
                shortest_m: s,
                longest_m: l,
            })
        }
    }

    /// `(Ω_lo, Ω_hi) = (2π / longest, 2π / shortest)`, rad/m.
    pub fn wavenumbers_rad_per_m(&self) -> (f64, f64) {
        (2.0 * PI / self.longest_m, 2.0 * PI / self.shortest_m)
    }
}

/// How a profile is generated (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Generator {
    /// Thesis Fig 2.8: white slope, first-order low-pass, integration.
    /// Realises [`TrackSpectrum::Thesis`] and [`TrackSpectrum::ThesisCritical`].
    Thesis,
    /// Exact discretisation of a two-pole shaping filter. Realises every
    /// built-in spectrum.
    ShapingFilter,
    /// Sum of cosines by inverse FFT over the band. Realises every spectrum.
    Spectral,
}

impl Generator {
    /// All generators.
    pub const ALL: [Generator; 3] = [
        Generator::Thesis,
        Generator::ShapingFilter,
        Generator::Spectral,
    ];

    /// Lower-case name: `thesis`, `shaping`, `spectral`.
    pub const fn name(self) -> &'static str {
        match self {
            Generator::Thesis => "thesis",
            Generator::ShapingFilter => "shaping",
            Generator::Spectral => "spectral",
        }
    }
}

/// How the right rail relates to the left.
#[derive(Debug, Clone, PartialEq)]
pub enum RailPair {
    /// Thesis 2.6: right = left + `fraction` × an independent track of the
    /// same spectrum (the thesis uses about 10 %).
    IndependentDifference {
        /// Weight of the independent track (>= 0).
        fraction: f64,
    },
    /// Mean vertical profile from the main spectrum and a cross-level
    /// `c = z_left − z_right` (m) from its own spectrum: left = mean +
    /// c/2, right = mean − c/2. The cross-level is
    /// `ρ u + √(1 − ρ²) w`, `u` drawn from the mean's own random numbers
    /// (so fully coherent with it) and `w` from independent ones, both of
    /// the cross-level's spectrum: its coherence with the mean is `ρ²` at
    /// every wavenumber, the sign saying which rail is the rougher (ρ > 0:
    /// the left). A line with one rail much rougher than the other has
    /// `|ρ|` near 1; 0 is independent rails' difference.
    CrossLevel {
        /// One-sided density of the cross-level, m²/(rad/m).
        spectrum: TrackSpectrum,
        /// Correlation `ρ` of the cross-level with the mean, in [−1, 1].
        coherence: f64,
    },
}

impl Default for RailPair {
    fn default() -> Self {
        RailPair::IndependentDifference { fraction: 0.1 }
    }
}

/// Which rail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rail {
    /// Left rail (y > 0, looking forward).
    Left,
    /// Right rail.
    Right,
}

/// Everything that defines a random profile.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileConfig {
    /// Target spectrum of the vertical profile.
    pub spectrum: TrackSpectrum,
    /// Generation method.
    pub generator: Generator,
    /// Wavelength band.
    pub band: WavelengthBand,
    /// Grid spacing in distance, m (at most a quarter of the shortest
    /// wavelength).
    pub spacing_m: f64,
    /// Relation of the right rail to the left.
    pub rails: RailPair,
    /// Seed of the random generator.
    pub seed: u64,
    /// Joints and defects laid on the random profile ([`crate::features`]).
    pub features: TrackFeatures,
}

impl ProfileConfig {
    /// Default band (0.25-100 m), 0.025 m grid (10 points per shortest
    /// wavelength), thesis rail pair, seed 1, no features.
    pub fn new(spectrum: TrackSpectrum, generator: Generator) -> Self {
        Self {
            spectrum,
            generator,
            band: WavelengthBand::default(),
            spacing_m: 0.025,
            rails: RailPair::default(),
            seed: 1,
            features: TrackFeatures::none(),
        }
    }

    /// The thesis's time-domain track at speed `V` and sample rate `f_s`,
    /// in distance: thesis spectrum ([`TrackSpectrum::thesis_default`]),
    /// thesis generator, low-pass at 80 Hz (`Ω_hi = 2π 80 / V`), grid
    /// `dx = V / f_s`, right rail + 10 %.
    pub fn thesis(speed_mps: f64, sample_rate_hz: f64) -> Result<Self, TrackError> {
        let v = positive("speed_mps", speed_mps)?;
        let fs = positive("sample_rate_hz", sample_rate_hz)?;
        let cfg = Self {
            band: WavelengthBand {
                shortest_m: v / THESIS_LOWPASS_HZ,
                longest_m: (1000.0 * v / THESIS_LOWPASS_HZ).max(100.0),
            },
            spacing_m: v / fs,
            ..Self::new(TrackSpectrum::thesis_default(), Generator::Thesis)
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks every field and that the generator can realise the spectra,
    /// once: the checked profile generates and reports its densities
    /// without checking again.
    pub fn check(&self) -> Result<CheckedProfile, TrackError> {
        self.spectrum.validate()?;
        self.band.validate()?;
        let dx = positive("spacing_m", self.spacing_m)?;
        if dx > self.band.shortest_m / 4.0 {
            return Err(TrackError::Spacing {
                spacing_m: dx,
                shortest_m: self.band.shortest_m,
            });
        }
        self.features.check(dx)?;
        let main = self.component(&self.spectrum)?;
        let rails = match &self.rails {
            RailPair::IndependentDifference { fraction } => CheckedRails::Difference {
                fraction: non_negative("fraction", *fraction)?,
            },
            RailPair::CrossLevel {
                spectrum,
                coherence,
            } => {
                spectrum.validate()?;
                if !(coherence.is_finite() && coherence.abs() <= 1.0) {
                    return Err(TrackError::Coherence { value: *coherence });
                }
                CheckedRails::CrossLevel(self.component(spectrum)?, *coherence)
            }
        };
        Ok(CheckedProfile {
            config: self.clone(),
            main,
            rails,
        })
    }

    /// Checks every field ([`ProfileConfig::check`]) and drops the result.
    pub fn validate(&self) -> Result<(), TrackError> {
        self.check().map(|_| ())
    }

    /// One-sided density the generator realises at `Ω` (rad/m); see
    /// [`CheckedProfile::target_density`].
    pub fn target_density(&self, omega_rad_per_m: f64) -> Result<f64, TrackError> {
        self.check()?.target_density(omega_rad_per_m)
    }

    /// Target density of the cross-level; see
    /// [`CheckedProfile::cross_level_density`].
    pub fn cross_level_density(&self, omega_rad_per_m: f64) -> Result<f64, TrackError> {
        self.check()?.cross_level_density(omega_rad_per_m)
    }

    fn component(&self, spectrum: &TrackSpectrum) -> Result<Component, TrackError> {
        let dx = self.spacing_m;
        let (lo, hi) = self.band.wavenumbers_rad_per_m();
        let Some((a, r, c)) = spectrum.rational_form() else {
            return match self.generator {
                Generator::Spectral => Ok(Component::Spectral {
                    spectrum: spectrum.clone(),
                    lo,
                    hi,
                    dx,
                }),
                g => Err(TrackError::Unsupported {
                    generator: g.name(),
                    spectrum: "a tabulated spectrum (the spectral generator makes it)".into(),
                }),
            };
        };
        match self.generator {
            Generator::Thesis => match spectrum {
                TrackSpectrum::Thesis { .. } | TrackSpectrum::ThesisCritical { .. } => {
                    // a / (Ω² (Ω² + c²)) = (a / c²) / (Ω² (1 + Ω²/c²))
                    let (slope_density, lowpass) = if c.is_infinite() {
                        (a, hi)
                    } else {
                        (a / (c * c), c)
                    };
                    Ok(Component::Thesis {
                        slope_density,
                        pole: (-lowpass * dx).exp(),
                        dx,
                    })
                }
                _ => Err(TrackError::Unsupported {
                    generator: Generator::Thesis.name(),
                    spectrum: format!(
                        "{} (it makes the thesis spectrum only; the shaping and spectral generators make any)",
                        spectrum.catalogue_name().map_or_else(|| format!("{spectrum:?}"), str::to_string)
                    ),
                }),
            },
            Generator::ShapingFilter => {
                let (a, c) = if c.is_infinite() {
                    let c = 2.0 * hi;
                    (a * c * c, c)
                } else {
                    (a, c)
                };
                Ok(Component::Shaping {
                    gain: a,
                    r: r.max(lo / 2.0),
                    c,
                    dx,
                })
            }
            Generator::Spectral => Ok(Component::Spectral {
                spectrum: spectrum.clone(),
                lo,
                hi,
                dx,
            }),
        }
    }

    /// Generates both rails; see [`CheckedProfile::generate`].
    pub fn generate(&self, start_m: f64, length_m: f64) -> Result<Profile, TrackError> {
        self.check()?.generate(start_m, length_m)
    }
}

/// A [`ProfileConfig`] that passed [`ProfileConfig::check`], with its
/// generator components designed.
#[derive(Debug, Clone)]
pub struct CheckedProfile {
    config: ProfileConfig,
    main: Component,
    rails: CheckedRails,
}

/// The right rail's relation to the left, with its component designed.
#[derive(Debug, Clone)]
enum CheckedRails {
    Difference { fraction: f64 },
    CrossLevel(Component, f64),
}

impl CheckedProfile {
    /// The configuration.
    pub fn config(&self) -> &ProfileConfig {
        &self.config
    }

    /// One-sided density (m²/(rad/m)) that the generator realises for a
    /// single component of the given spectrum at wavenumber `Ω` (rad/m):
    /// the target the generated profile is tested against. It equals the
    /// nominal spectrum inside the band within 1 dB (the thesis generator
    /// with [`TrackSpectrum::Thesis`], its
    /// low-pass being at `Ω_hi`: within 1 dB up to about `Ω_hi / 2`).
    pub fn target_density(&self, omega_rad_per_m: f64) -> Result<f64, TrackError> {
        let w = positive("omega_rad_per_m", omega_rad_per_m)?;
        Ok(self.main.density(w))
    }

    /// Target density of the cross-level `z_left − z_right`, m²/(rad/m).
    pub fn cross_level_density(&self, omega_rad_per_m: f64) -> Result<f64, TrackError> {
        let w = positive("omega_rad_per_m", omega_rad_per_m)?;
        Ok(match &self.rails {
            CheckedRails::Difference { fraction } => fraction * fraction * self.main.density(w),
            CheckedRails::CrossLevel(cross, _) => cross.density(w),
        })
    }

    /// Generates both rails from `start_m` over `length_m` (m), on the grid
    /// `start_m + i · spacing_m`, `i = 0 ..= ceil(length / spacing)`.
    pub fn generate(&self, start_m: f64, length_m: f64) -> Result<Profile, TrackError> {
        let spacing_m = self.config.spacing_m;
        if !start_m.is_finite() {
            return Err(TrackError::NotPositive {
                field: "start_m",
                value: start_m,
            });
        }
        let length = positive("length_m", length_m)?;
        let points_f = (length / spacing_m).ceil() + 1.0;
        if points_f > MAX_POINTS as f64 {
            return Err(TrackError::TooLong {
                length_m: length,
                spacing_m,
                points: points_f,
                max: MAX_POINTS,
            });
        }
        let n = points_f as usize;
        let mut rng = ChaCha8Rng::seed_from_u64(self.config.seed);
        rng.set_stream(0);
        let main = self.main.generate(n, &mut rng)?;
        rng.set_stream(1);
        let (mut left, mut right) = match &self.rails {
            CheckedRails::CrossLevel(component, rho) => {
                let mut cross = component.generate(n, &mut rng)?;
                if *rho != 0.0 {
                    // the mean's own draws again (a generator of one kind
                    // draws the same numbers for any spectrum over one band):
                    // the same phases through the cross-level's spectrum
                    let mut again = ChaCha8Rng::seed_from_u64(self.config.seed);
                    again.set_stream(0);
                    let coherent = component.generate(n, &mut again)?;
                    cross = coherent.combine(&cross, *rho, (1.0 - rho * rho).sqrt());
                }
                (
                    main.combine(&cross, 1.0, 0.5),
                    main.combine(&cross, 1.0, -0.5),
                )
            }
            CheckedRails::Difference { fraction } => {
                let other = self.main.generate(n, &mut rng)?;
                let right = main.combine(&other, 1.0, *fraction);
                (main, right)
            }
        };
        self.config
            .features
            .apply(self.config.seed, start_m, spacing_m, &mut left, &mut right);
        Ok(Profile {
            start_m,
            spacing_m,
            left,
            right,
        })
    }
}

/// Low-pass corner of the thesis's track generator, Hz (thesis 2.6).
pub const THESIS_LOWPASS_HZ: f64 = 80.0;

/// One generated component on the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct RailProfile {
    /// Elevation, m (up positive).
    pub elevation_m: Vec<f64>,
    /// Slope `dz/dx`, m/m.
    pub slope: Vec<f64>,
    /// The white slope before the low-pass (thesis generator only).
    pub white_slope: Option<Vec<f64>>,
}

impl RailProfile {
    fn combine(&self, other: &RailProfile, ka: f64, kb: f64) -> RailProfile {
        let mix = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| ka * x + kb * y).collect()
        };
        RailProfile {
            elevation_m: mix(&self.elevation_m, &other.elevation_m),
            slope: mix(&self.slope, &other.slope),
            white_slope: match (&self.white_slope, &other.white_slope) {
                (Some(a), Some(b)) => Some(mix(a, b)),
                _ => None,
            },
        }
    }
}

/// Value of a rail at one position.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RailSample {
    /// Elevation, m.
    pub elevation_m: f64,
    /// Slope `dz/dx`.
    pub slope: f64,
    /// White slope before the low-pass (thesis generator), linearly
    /// interpolated; `None` for the other generators.
    pub white_slope: Option<f64>,
}

/// Two rails on a uniform grid in distance.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Position of the first grid point, m.
    pub start_m: f64,
    /// Grid spacing, m.
    pub spacing_m: f64,
    /// Left rail.
    pub left: RailProfile,
    /// Right rail.
    pub right: RailProfile,
}

/// Fewest points of a measured profile.
pub const MIN_MEASURED_POINTS: usize = 4;

impl Profile {
    /// A profile from measured rail elevations (m, up positive) on a
    /// uniform grid of `spacing_m` starting at `start_m`. Slopes come from
    /// central differences (one-sided at the ends), so the cubic Hermite
    /// interpolation of [`Profile::sample`] passes through every measured
    /// point; there is no white slope, so only the consistent input variant
    /// can use it. Every value must be finite (the error names the first
    /// that is not), both rails as long, at least [`MIN_MEASURED_POINTS`].
    ///
    /// ```
    /// use railfdi_track::{Profile, Rail};
    /// let z: Vec<f64> = (0..100).map(|i| 1e-3 * (0.3 * i as f64).sin()).collect();
    /// let p = Profile::from_measured(0.0, 0.25, z.clone(), z.clone())?;
    /// assert_eq!(p.end_m(), 24.75);
    /// assert!((p.sample(Rail::Left, 2.5)?.elevation_m - z[10]).abs() < 1e-15);
    /// assert!(Profile::from_measured(0.0, 0.25, vec![0.0; 3], vec![0.0; 3]).is_err());
    /// # Ok::<(), railfdi_track::TrackError>(())
    /// ```
    pub fn from_measured(
        start_m: f64,
        spacing_m: f64,
        left: Vec<f64>,
        right: Vec<f64>,
    ) -> Result<Self, TrackError> {
        let bad = |what: String| Err(TrackError::Measured { what });
        if !start_m.is_finite() {
            return bad(format!("start {start_m} m is not finite"));
        }
        let h = positive("spacing_m", spacing_m)?;
        if left.len() != right.len() {
            return bad(format!(
                "{} left and {} right elevations",
                left.len(),
                right.len()
            ));
        }
        if left.len() < MIN_MEASURED_POINTS {
            return bad(format!(
                "{} points; need at least {MIN_MEASURED_POINTS}",
                left.len()
            ));
        }
        for (name, rail) in [("left", &left), ("right", &right)] {
            if let Some(i) = rail.iter().position(|z| !z.is_finite()) {
                return bad(format!(
                    "{name} elevation at point {i} ({} m) is not finite ({})",
                    start_m + i as f64 * h,
                    rail[i]
                ));
            }
        }
        let rail = |z: Vec<f64>| {
            let n = z.len();
            let slope = (0..n)
                .map(|i| match i {
                    0 => (z[1] - z[0]) / h,
                    i if i == n - 1 => (z[n - 1] - z[n - 2]) / h,
                    i => (z[i + 1] - z[i - 1]) / (2.0 * h),
                })
                .collect();
            RailProfile {
                elevation_m: z,
                slope,
                white_slope: None,
            }
        };
        Ok(Self {
            start_m,
            spacing_m: h,
            left: rail(left),
            right: rail(right),
        })
    }

    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.left.elevation_m.len()
    }

    /// `true` if the profile has no points (never, for a generated one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Position of the last grid point, m.
    pub fn end_m(&self) -> f64 {
        self.start_m + (self.len().max(1) - 1) as f64 * self.spacing_m
    }

    /// The rail.
    pub fn rail(&self, rail: Rail) -> &RailProfile {
        match rail {
            Rail::Left => &self.left,
            Rail::Right => &self.right,
        }
    }

    /// Elevation and slope at `position_m` by cubic Hermite interpolation of
    /// the grid values and slopes (so the slope is the exact derivative of
    /// the interpolated elevation), white slope linearly.
    pub fn sample(&self, rail: Rail, position_m: f64) -> Result<RailSample, TrackError> {
        let (i, t) = self.locate(position_m)?;
        Ok(self.hermite(self.rail(rail), i, t))
    }

    /// Both rails at `position_m`, `[left, right]`: [`Profile::sample`] of
    /// each, with the grid cell found once.
    pub fn sample_both(&self, position_m: f64) -> Result<[RailSample; 2], TrackError> {
        let (i, t) = self.locate(position_m)?;
        Ok([
            self.hermite(&self.left, i, t),
            self.hermite(&self.right, i, t),
        ])
    }

    /// Grid cell and position within it, or the error for a position
    /// outside the profile.
    #[inline(always)]
    pub(crate) fn locate(&self, position_m: f64) -> Result<(usize, f64), TrackError> {
        let u = self.grid_place(position_m);
        let last = self.len().saturating_sub(1);
        if !(u >= 0.0 && u <= last as f64) || last == 0 {
            return Err(TrackError::OutsideProfile {
                position_m,
                start_m: self.start_m,
                end_m: self.end_m(),
            });
        }
        Ok(cell_of(u, last))
    }

    /// A position in grid spacings from the first point.
    #[inline(always)]
    fn grid_place(&self, position_m: f64) -> f64 {
        (position_m - self.start_m) / self.spacing_m
    }

    /// [`locate`](Self::locate) of four positions side by side: each
    /// one's cell and place within it, the same bits; the error of the
    /// first one outside, as `locate` in turn would give it.
    #[inline(always)]
    pub(crate) fn locate4(
        &self,
        positions_m: &[f64; 4],
    ) -> Result<([usize; 4], [f64; 4]), TrackError> {
        // every lane's place and check first, so the divisions go side by
        // side; `locate` in turn for the error
        let last = self.len().saturating_sub(1);
        let mut u = [0.0; 4];
        let mut inside = last > 0;
        for k in 0..4 {
            u[k] = self.grid_place(positions_m[k]);
            inside &= u[k] >= 0.0 && u[k] <= last as f64;
        }
        if !inside {
            for p in positions_m {
                self.locate(*p)?;
            }
        }
        let mut cell = [0usize; 4];
        let mut t = [0.0; 4];
        for k in 0..4 {
            (cell[k], t[k]) = cell_of(u[k], last);
        }
        Ok((cell, t))
    }

    /// Elevation and slope of every contact `k` (rail `rails[k]` of the
    /// profile's two, at place `t[k]` in cell `cell[k]`), side by side:
    /// [`elevation_slope`](Self::elevation_slope) of each, the same
    /// operations ([`CellWeights::elevation_slope`]), so the same bits.
    #[inline(always)]
    pub(crate) fn elevation_slope8(
        &self,
        rails: &[usize; 8],
        cell: &[usize; 8],
        t: &[f64; 8],
    ) -> ([f64; 8], [f64; 8]) {
        let h = self.spacing_m;
        let profiles = [&self.left, &self.right];
        let (mut z0, mut z1, mut s0, mut s1) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
        for k in 0..8 {
            let r = profiles[rails[k] & 1];
            let i = cell[k];
            z0[k] = r.elevation_m[i];
            z1[k] = r.elevation_m[i + 1];
            s0[k] = r.slope[i];
            s1[k] = r.slope[i + 1];
        }
        // the cells' values gathered first, then the arithmetic lane by
        // lane (calling `elevation_slope` per contact interleaves the two
        // and leaves the arithmetic scalar)
        let mut elevation_m = [0.0; 8];
        let mut slope = [0.0; 8];
        for k in 0..8 {
            (elevation_m[k], slope[k]) =
                CellWeights::at(t[k]).elevation_slope([z0[k], s0[k], z1[k], s1[k]], h);
        }
        (elevation_m, slope)
    }

    #[inline]
    fn hermite(&self, r: &RailProfile, i: usize, t: f64) -> RailSample {
        let (elevation_m, slope) = self.elevation_slope(r, i, &CellWeights::at(t));
        RailSample {
            elevation_m,
            slope,
            white_slope: r.white_slope.as_ref().map(|w| linear(w, i, t)),
        }
    }

    /// Elevation and slope of rail `r` in cell `i` with the cell's
    /// weights `w`: the cubic Hermite interpolation of [`Profile::sample`].
    #[inline(always)]
    pub(crate) fn elevation_slope(&self, r: &RailProfile, i: usize, w: &CellWeights) -> (f64, f64) {
        let ends = [
            r.elevation_m[i],
            r.slope[i],
            r.elevation_m[i + 1],
            r.slope[i + 1],
        ];
        w.elevation_slope(ends, self.spacing_m)
    }
}

/// The cell (of `last` cells) holding grid place `u`, which is in
/// `0 ..= last`, and the place within it.
#[inline(always)]
fn cell_of(u: f64, last: usize) -> (usize, f64) {
    // u >= 0, so truncation is the floor
    let i = (u as usize).min(last - 1);
    (i, u - i as f64)
}

/// The linear interpolation of `w` at `t` in cell `i`.
#[inline(always)]
pub(crate) fn linear(w: &[f64], i: usize, t: f64) -> f64 {
    w[i] + t * (w[i + 1] - w[i])
}

/// Weights of the cubic Hermite interpolation at `t` within a cell, on
/// the cell's end values and end slopes (in units of the cell): the same
/// for both rails and every quantity of a wheel's position, so formed
/// once per position.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CellWeights {
    /// Of `z₀, h m₀, z₁, h m₁` for the elevation.
    elevation: [f64; 4],
    /// Of the same for the slope times `h`.
    slope: [f64; 4],
}

impl CellWeights {
    #[inline(always)]
    pub(crate) fn at(t: f64) -> Self {
        let t2 = t * t;
        let t3 = t2 * t;
        Self {
            elevation: [
                2.0 * t3 - 3.0 * t2 + 1.0,
                t3 - 2.0 * t2 + t,
                -2.0 * t3 + 3.0 * t2,
                t3 - t2,
            ],
            slope: [
                6.0 * t2 - 6.0 * t,
                3.0 * t2 - 4.0 * t + 1.0,
                -6.0 * t2 + 6.0 * t,
                3.0 * t2 - 2.0 * t,
            ],
        }
    }

    /// Elevation and slope in a cell of spacing `h` whose ends have
    /// elevations and slopes `[z₀, s₀, z₁, s₁]`.
    #[inline(always)]
    fn elevation_slope(&self, [z0, s0, z1, s1]: [f64; 4], h: f64) -> (f64, f64) {
        let (m0, m1) = (s0 * h, s1 * h);
        let [e0, e1, e2, e3] = self.elevation;
        let [d0, d1, d2, d3] = self.slope;
        let elevation_m = e0 * z0 + e1 * m0 + e2 * z1 + e3 * m1;
        let d = d0 * z0 + d1 * m0 + d2 * z1 + d3 * m1;
        (elevation_m, d / h)
    }
}

/// A generator bound to one spectrum.
#[derive(Debug, Clone)]
enum Component {
    Thesis {
        slope_density: f64,
        pole: f64,
        dx: f64,
    },
    Shaping {
        gain: f64,
        r: f64,
        c: f64,
        dx: f64,
    },
    Spectral {
        spectrum: TrackSpectrum,
        lo: f64,
        hi: f64,
        dx: f64,
    },
}

impl Component {
    /// The realised one-sided density at `w` rad/m.
    fn density(&self, w: f64) -> f64 {
        match self {
            Component::Thesis {
                slope_density,
                pole: a,
                dx,
            } => {
                // white slope (density S₀ up to π/dx), y[n] = a y[n-1] + (1-a) w[n],
                // z[n] = z[n-1] + dx (y[n] + y[n-1]) / 2
                let (a, dx) = (*a, *dx);
                let th = w * dx;
                let lowpass = (1.0 - a).powi(2) / (1.0 - 2.0 * a * th.cos() + a * a);
                let trapezoid = (0.5 * dx / (0.5 * th).tan()).powi(2);
                slope_density * lowpass * trapezoid
            }
            Component::Shaping { gain, r, c, dx } => {
                let (gain, r, c) = (*gain, *r, *c);
                // sampled continuous process: aliased images of the analog density
                let ws = 2.0 * PI / dx;
                let f = |w: f64| gain / ((w * w + r * r) * (w * w + c * c));
                (1..=8)
                    .map(|k| f(w + k as f64 * ws) + f(w - k as f64 * ws))
                    .sum::<f64>()
                    + f(w)
            }
            Component::Spectral {
                spectrum, lo, hi, ..
            } => {
                if (*lo..=*hi).contains(&w) {
                    spectrum.density_distance(w).unwrap_or(0.0)
                } else {
                    0.0
                }
            }
        }
    }

    fn generate(&self, n: usize, rng: &mut ChaCha8Rng) -> Result<RailProfile, TrackError> {
        match *self {
            Component::Spectral {
                ref spectrum,
                lo,
                hi,
                dx,
            } => spectral(spectrum, lo, hi, dx, n, rng),
            Component::Thesis {
                slope_density,
                pole: a,
                dx,
            } => {
                let sigma = (slope_density * PI / dx).sqrt();
                let mut elevation_m = Vec::with_capacity(n);
                let mut slope = Vec::with_capacity(n);
                let mut white = Vec::with_capacity(n);
                // start the low-pass in its stationary state
                let g: f64 = rng.sample(StandardNormal);
                let mut y = sigma * ((1.0 - a) / (1.0 + a)).sqrt() * g;
                let mut z = 0.0;
                for i in 0..n {
                    let w = sigma * rng.sample::<f64, _>(StandardNormal);
                    let y_new = a * y + (1.0 - a) * w;
                    if i > 0 {
                        z += 0.5 * dx * (y + y_new);
                    }
                    y = y_new;
                    elevation_m.push(z);
                    slope.push(y);
                    white.push(w);
                }
                Ok(RailProfile {
                    elevation_m,
                    slope,
                    white_slope: Some(white),
                })
            }
            Component::Shaping { gain, r, c, dx } => shaping(gain, r, c, dx, n, rng),
        }
    }
}

/// States `x1' = -r x1 + √q w`, `x2' = x1 - c x2`, `z = x2`, with unit white
/// `w`: `z` has one-sided density `q / (π (Ω² + r²)(Ω² + c²))`, so
/// `q = π · gain`.
fn shaping(
    gain: f64,
    r: f64,
    c: f64,
    dx: f64,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Result<RailProfile, TrackError> {
    let q = PI * gain;
    let a = Matrix2::new(-r, 0.0, 1.0, -c);
    // Van Loan: exp([[-A, G Gᵀ], [0, Aᵀ]] dx) = [[., Φ⁻¹ Q], [0, Φᵀ]]
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<2, 2>(0, 0).copy_from(&(-a * dx));
    m[(0, 2)] = q * dx;
    m.fixed_view_mut::<2, 2>(2, 2)
        .copy_from(&(a.transpose() * dx));
    let e = m.exp();
    let phi: Matrix2<f64> = e.fixed_view::<2, 2>(2, 2).transpose();
    let qd: Matrix2<f64> = phi * e.fixed_view::<2, 2>(0, 2);
    let qd = 0.5 * (qd + qd.transpose());
    // stationary covariance: P = Φ P Φᵀ + Q, as (I - Φ⊗Φ) vec P = vec Q
    let mut kron = Matrix4::zeros();
    for i in 0..2 {
        for j in 0..2 {
            for k in 0..2 {
                for l in 0..2 {
                    kron[(2 * i + k, 2 * j + l)] = phi[(i, j)] * phi[(k, l)];
                }
            }
        }
    }
    let lhs = Matrix4::identity() - kron;
    let rhs = Vector4::new(qd[(0, 0)], qd[(0, 1)], qd[(1, 0)], qd[(1, 1)]);
    let unsupported = || TrackError::Unsupported {
        generator: Generator::ShapingFilter.name(),
        spectrum: format!("poles r = {r}, c = {c} rad/m at spacing {dx} m"),
    };
    let p = lhs.lu().solve(&rhs).ok_or_else(unsupported)?;
    let p = Matrix2::new(p[0], 0.5 * (p[1] + p[2]), 0.5 * (p[1] + p[2]), p[3]);
    let lq = qd.cholesky().ok_or_else(unsupported)?.l();
    let lp = p.cholesky().ok_or_else(unsupported)?.l();
    let normal2 = |rng: &mut ChaCha8Rng| {
        let g0: f64 = rng.sample(StandardNormal);
        let g1: f64 = rng.sample(StandardNormal);
        (g0, g1)
    };
    let (g0, g1) = normal2(rng);
    let mut x0 = lp[(0, 0)] * g0;
    let mut x1 = lp[(1, 0)] * g0 + lp[(1, 1)] * g1;
    let mut elevation_m = Vec::with_capacity(n);
    let mut slope = Vec::with_capacity(n);
    for i in 0..n {
        if i > 0 {
            let (g0, g1) = normal2(rng);
            let y0 = phi[(0, 0)] * x0 + phi[(0, 1)] * x1 + lq[(0, 0)] * g0;
            let y1 = phi[(1, 0)] * x0 + phi[(1, 1)] * x1 + lq[(1, 0)] * g0 + lq[(1, 1)] * g1;
            x0 = y0;
            x1 = y1;
        }
        elevation_m.push(x1);
        slope.push(x0 - c * x1);
    }
    Ok(RailProfile {
        elevation_m,
        slope,
        white_slope: None,
    })
}

thread_local! {
    /// Inverse FFT plans (and their twiddle factors) of this thread, kept
    /// from one profile to the next.
    static PLANNER: std::cell::RefCell<RealFftPlanner<f64>> =
        std::cell::RefCell::new(RealFftPlanner::new());
    /// The bin amplitudes of the last few spectra this thread generated.
    static AMPLITUDES: std::cell::RefCell<Vec<(AmplitudeKey, Amplitudes)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// How many spectra's amplitude tables a thread keeps.
const AMPLITUDE_CACHE: usize = 16;

/// A spectrum's bin amplitudes depend on these: the spectrum (by its
/// `Debug` text: every parameter, exactly), the band and spacing (bits),
/// the transform size.
type AmplitudeKey = (String, u64, u64, u64, usize);

/// `A_k / 2` per bin, `None` outside the band ([`bin_amplitudes`]).
type Amplitudes = Arc<[Option<f64>]>;

/// `A_k / 2` of each bin `0 .. size/2` (`None` outside the band, and for
/// DC): `z = Σ A cos(Ω x + φ)` with `A²/2` the spectrum's variance over the
/// bin; the inverse real FFT gives `x_n = Σ_k X_k e^{i 2π k n / N}` over
/// all `N` bins, so `X_k = A/2 e^{iφ}`. The same for every profile of one
/// spectrum, so kept per thread.
fn bin_amplitudes(
    spectrum: &TrackSpectrum,
    lo: f64,
    hi: f64,
    dx: f64,
    size: usize,
) -> Result<Amplitudes, TrackError> {
    let key = (
        format!("{spectrum:?}"),
        lo.to_bits(),
        hi.to_bits(),
        dx.to_bits(),
        size,
    );
    if let Some(found) = AMPLITUDES.with(|c| {
        c.borrow()
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, a)| Arc::clone(a))
    }) {
        return Ok(found);
    }
    let dw = 2.0 * PI / (size as f64 * dx);
    let mut amplitudes = vec![None; size / 2];
    for (k, slot) in amplitudes.iter_mut().enumerate().skip(1) {
        let wk = k as f64 * dw;
        let (a, b) = ((wk - 0.5 * dw).max(lo), (wk + 0.5 * dw).min(hi));
        if a < b {
            *slot = Some((2.0 * spectrum.variance_m2(a, b)?).sqrt() / 2.0);
        }
    }
    let amplitudes: Amplitudes = amplitudes.into();
    AMPLITUDES.with(|c| {
        let mut c = c.borrow_mut();
        if c.len() == AMPLITUDE_CACHE {
            c.remove(0);
        }
        c.push((key, Arc::clone(&amplitudes)));
    });
    Ok(amplitudes)
}

fn spectral(
    spectrum: &TrackSpectrum,
    lo: f64,
    hi: f64,
    dx: f64,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> Result<RailProfile, TrackError> {
    // period at least the profile and 8 times the longest wavelength
    let min_len = n.max((8.0 * 2.0 * PI / lo / dx).ceil() as usize);
    let size = min_len.next_power_of_two();
    if size > MAX_POINTS {
        return Err(TrackError::TooLong {
            length_m: n as f64 * dx,
            spacing_m: dx,
            points: size as f64,
            max: MAX_POINTS,
        });
    }
    let dw = 2.0 * PI / (size as f64 * dx);
    let plan = PLANNER.with(|p| p.borrow_mut().plan_fft_inverse(size));
    let amplitudes = bin_amplitudes(spectrum, lo, hi, dx, size)?;
    let mut elev = plan.make_output_vec();
    let mut coef = plan.make_input_vec();
    let mut slope_coef = plan.make_input_vec();
    // bins 1 .. size/2 - 1; DC and Nyquist stay zero
    for (k, &amp) in amplitudes.iter().enumerate().skip(1) {
        // draw a phase for every bin so the stream does not depend on the band
        let phase = 2.0 * PI * rng.random::<f64>();
        let Some(amp) = amp else { continue };
        let x = Complex::from_polar(amp, phase);
        coef[k] = x;
        slope_coef[k] = Complex::new(0.0, k as f64 * dw) * x;
    }
    let fft_err = |_| TrackError::Unsupported {
        generator: Generator::Spectral.name(),
        spectrum: format!("{spectrum:?} (inverse FFT of size {size})"),
    };
    plan.process(&mut coef, &mut elev).map_err(fft_err)?;
    let mut slope = plan.make_output_vec();
    plan.process(&mut slope_coef, &mut slope).map_err(fft_err)?;
    elev.truncate(n);
    slope.truncate(n);
    Ok(RailProfile {
        elevation_m: elev,
        slope,
        white_slope: None,
    })
}
