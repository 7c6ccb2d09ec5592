//! Track irregularity spectra with their constants, units and sources.

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use std::sync::Arc;

use crate::error::{non_negative, positive, TrackError};
use crate::tabulated::TabulatedSpectrum;

/// US Federal Railroad Administration track classes 1 (worst) to 6 (best).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FraClass {
    /// Class 1.
    Class1,
    /// Class 2.
    Class2,
    /// Class 3.
    Class3,
    /// Class 4.
    Class4,
    /// Class 5.
    Class5,
    /// Class 6.
    Class6,
}

impl FraClass {
    /// All six classes, 1 to 6.
    pub const ALL: [FraClass; 6] = [
        FraClass::Class1,
        FraClass::Class2,
        FraClass::Class3,
        FraClass::Class4,
        FraClass::Class5,
        FraClass::Class6,
    ];

    /// Vertical roughness `A_v` in cm²·rad/m (SPEC §3).
    pub const fn roughness_cm2_rad_per_m(self) -> f64 {
        match self {
            FraClass::Class1 => 1.2107,
            FraClass::Class2 => 1.0181,
            FraClass::Class3 => 0.6816,
            FraClass::Class4 => 0.5376,
            FraClass::Class5 => 0.2095,
            FraClass::Class6 => 0.0339,
        }
    }
}

/// ERRI B176 vertical levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErriLevel {
    /// Low irregularity, `A_v = 4.032e-7` m²·rad/m.
    Low,
    /// High irregularity, `A_v = 1.080e-6` m²·rad/m.
    High,
}

impl ErriLevel {
    /// Vertical roughness `A_v`, m²·rad/m.
    pub const fn roughness_m2_rad_per_m(self) -> f64 {
        match self {
            ErriLevel::Low => 4.032e-7,
            ErriLevel::High => 1.080e-6,
        }
    }
}

/// FRA shape constant `k`.
pub const FRA_K: f64 = 0.25;
/// FRA critical wavenumber `Ω_c`, rad/m.
pub const FRA_CRITICAL_RAD_PER_M: f64 = 0.8245;
/// ERRI B176 critical wavenumber `Ω_c`, rad/m.
pub const ERRI_CRITICAL_RAD_PER_M: f64 = 0.8246;
/// ERRI B176 low-wavenumber corner `Ω_r`, rad/m.
pub const ERRI_CORNER_RAD_PER_M: f64 = 0.0206;

/// A one-sided vertical irregularity density `S(Ω)` in m²/(rad/m).
///
/// Cheap to clone: a tabulated spectrum is shared.
#[derive(Debug, Clone, PartialEq)]
pub enum TrackSpectrum {
    /// Thesis eq 2.38: `S = A_v / Ω²`, `A_v` in m²·rad/m. The track
    /// velocity at speed `V` is then white with one-sided density `A_v V`
    /// in (m/s)²/(rad/s).
    Thesis {
        /// Roughness `A_v`, m²·rad/m.
        roughness_m2_rad_per_m: f64,
    },
    /// Thesis eq 2.37: `S = 2π A_v Ω_c² / (Ω² (Ω² + Ω_c²))`.
    ThesisCritical {
        /// Roughness `A_v`, m²·rad/m.
        roughness_m2_rad_per_m: f64,
        /// Critical wavenumber `Ω_c`, rad/m.
        critical_rad_per_m: f64,
    },
    /// FRA class: `S = k A_v Ω_c² / (Ω² (Ω² + Ω_c²))` with `k = 0.25`,
    /// `Ω_c = 0.8245` rad/m and `A_v` of the class converted from cm² to m²
    /// (constants as in SPEC §3, after the FRA track-class spectra used
    /// throughout the vehicle-dynamics literature).
    Fra(FraClass),
    /// ERRI B176: `S = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))`, `Ω_c = 0.8246`,
    /// `Ω_r = 0.0206` rad/m (ERRI B176 report, constants as in SPEC §3).
    Erri(ErriLevel),
    /// The FRA/ERRI shape with constants of its own:
    /// `S = A Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))`. FRA class `n` is
    /// `A = k A_v`, `Ω_r = 0`, `Ω_c = 0.8245`; an ERRI level is `A = A_v`,
    /// `Ω_r = 0.0206`, `Ω_c = 0.8246`. For tracks outside the catalogue.
    ///
    /// ```
    /// use railfdi_track::{FraClass, TrackSpectrum};
    /// let fra4 = TrackSpectrum::Rational {
    ///     roughness_m2_rad_per_m: 0.25 * 0.5376e-4,
    ///     low_corner_rad_per_m: 0.0,
    ///     critical_rad_per_m: 0.8245,
    /// };
    /// let w = 1.3;
    /// let (a, b) = (fra4.density_distance(w)?, TrackSpectrum::Fra(FraClass::Class4).density_distance(w)?);
    /// assert!((a / b - 1.0).abs() < 1e-12);
    /// # Ok::<(), railfdi_track::TrackError>(())
    /// ```
    Rational {
        /// Roughness `A`, m²·rad/m.
        roughness_m2_rad_per_m: f64,
        /// Low-wavenumber corner `Ω_r`, rad/m (>= 0, below `Ω_c`).
        low_corner_rad_per_m: f64,
        /// Critical wavenumber `Ω_c`, rad/m.
        critical_rad_per_m: f64,
    },
    /// Through tabulated points, log-log between them
    /// ([`TabulatedSpectrum`]): a banded estimate of a measured line, a
    /// shape no formula of the catalogue has. The spectral generator
    /// realises it.
    Tabulated(Arc<TabulatedSpectrum>),
}

/// The catalogue name ([`TrackSpectrum::catalogue_name`]), or the formula
/// with its constants ([`TrackSpectrum::describe`]) for any other spectrum.
impl fmt::Display for TrackSpectrum {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.catalogue_name() {
            Some(name) => f.write_str(name),
            None => f.write_str(&self.describe()),
        }
    }
}

/// A catalogue name, as [`TrackSpectrum::from_name`].
impl FromStr for TrackSpectrum {
    type Err = TrackError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s.trim()).ok_or_else(|| TrackError::UnknownSpectrum(s.to_string()))
    }
}

/// Roughness of [`TrackSpectrum::thesis_default`], m²·rad/m.
///
/// The thesis gives no value for `A_v`. This one makes the 80 Hz low-passed
/// track velocity 0.01 m/s RMS at 50 m/s (`V A_v ω_lp π / 2 = 1e-4`), the
/// level the vehicle crate's own excitation uses. The thesis's indicators
/// are normalised, so only the shape matters to them.
pub const THESIS_DEFAULT_ROUGHNESS: f64 = 2.533e-9;

/// Names accepted by [`TrackSpectrum::from_name`], in listing order.
pub const SPECTRUM_NAMES: [&str; 9] = [
    "thesis",
    "fra1",
    "fra2",
    "fra3",
    "fra4",
    "fra5",
    "fra6",
    "erri-low",
    "erri-high",
];

impl TrackSpectrum {
    /// Thesis eq 2.38 with [`THESIS_DEFAULT_ROUGHNESS`].
    pub const fn thesis_default() -> Self {
        TrackSpectrum::Thesis {
            roughness_m2_rad_per_m: THESIS_DEFAULT_ROUGHNESS,
        }
    }

    /// The spectrum called `name` (see [`SPECTRUM_NAMES`]): `thesis` is
    /// [`TrackSpectrum::thesis_default`], `fra1`..`fra6` the FRA classes,
    /// `erri-low`/`erri-high` the ERRI B176 levels.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "thesis" => Self::thesis_default(),
            "fra1" => TrackSpectrum::Fra(FraClass::Class1),
            "fra2" => TrackSpectrum::Fra(FraClass::Class2),
            "fra3" => TrackSpectrum::Fra(FraClass::Class3),
            "fra4" => TrackSpectrum::Fra(FraClass::Class4),
            "fra5" => TrackSpectrum::Fra(FraClass::Class5),
            "fra6" => TrackSpectrum::Fra(FraClass::Class6),
            "erri-low" => TrackSpectrum::Erri(ErriLevel::Low),
            "erri-high" => TrackSpectrum::Erri(ErriLevel::High),
            _ => return None,
        })
    }

    /// The catalogue name of this spectrum (one of [`SPECTRUM_NAMES`]), or
    /// `None` for a spectrum with other constants.
    pub fn catalogue_name(&self) -> Option<&'static str> {
        SPECTRUM_NAMES
            .into_iter()
            .find(|n| Self::from_name(n).as_ref() == Some(self))
    }

    /// One line: formula, constants and units.
    pub fn describe(&self) -> String {
        match self {
            TrackSpectrum::Thesis {
                roughness_m2_rad_per_m: a,
            } => format!(
                "S(Ω) = A_v / Ω² (thesis eq 2.38), A_v = {a:.4e} m²·rad/m; Ω in rad/m, S in m²/(rad/m), one-sided"
            ),
            TrackSpectrum::Tabulated(t) => {
                let (first, last) = (t.points().next(), t.points().last());
                let (lo, hi) = t.exponents();
                match (first, last) {
                    (Some((w0, _)), Some((w1, _))) => format!(
                        "S(Ω) tabulated at {} points over {w0:.3}-{w1:.3} rad/m, log-log between them, Ω^{lo:.2} below and Ω^{hi:.2} above; one-sided",
                        t.points().len()
                    ),
                    _ => "S(Ω) tabulated".to_string(),
                }
            }
            TrackSpectrum::ThesisCritical {
                roughness_m2_rad_per_m: a,
                critical_rad_per_m: c,
            } => format!(
                "S(Ω) = 2π A_v Ω_c² / (Ω² (Ω² + Ω_c²)) (thesis eq 2.37), A_v = {a:.4e} m²·rad/m, Ω_c = {c} rad/m; one-sided"
            ),
            TrackSpectrum::Fra(class) => format!(
                "S(Ω) = k A_v Ω_c² / (Ω² (Ω² + Ω_c²)) (FRA), k = {FRA_K}, Ω_c = {FRA_CRITICAL_RAD_PER_M} rad/m, A_v = {} cm²·rad/m; Ω in rad/m, S in m²/(rad/m), one-sided",
                class.roughness_cm2_rad_per_m()
            ),
            TrackSpectrum::Erri(level) => format!(
                "S(Ω) = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)) (ERRI B176), Ω_c = {ERRI_CRITICAL_RAD_PER_M} rad/m, Ω_r = {ERRI_CORNER_RAD_PER_M} rad/m, A_v = {:e} m²·rad/m; one-sided",
                level.roughness_m2_rad_per_m()
            ),
            TrackSpectrum::Rational {
                roughness_m2_rad_per_m: a,
                low_corner_rad_per_m: r,
                critical_rad_per_m: c,
            } => format!(
                "S(Ω) = A Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)), A = {a:.4e} m²·rad/m, Ω_r = {r:.4} rad/m, Ω_c = {c:.4} rad/m; one-sided"
            ),
        }
    }

    /// Checks the spectrum's own parameters.
    pub fn validate(&self) -> Result<(), TrackError> {
        match *self {
            TrackSpectrum::Thesis {
                roughness_m2_rad_per_m,
            } => positive("roughness_m2_rad_per_m", roughness_m2_rad_per_m).map(|_| ()),
            TrackSpectrum::ThesisCritical {
                roughness_m2_rad_per_m,
                critical_rad_per_m,
            } => {
                positive("roughness_m2_rad_per_m", roughness_m2_rad_per_m)?;
                positive("critical_rad_per_m", critical_rad_per_m).map(|_| ())
            }
            TrackSpectrum::Rational {
                roughness_m2_rad_per_m,
                low_corner_rad_per_m,
                critical_rad_per_m,
            } => {
                positive("roughness_m2_rad_per_m", roughness_m2_rad_per_m)?;
                let c = positive("critical_rad_per_m", critical_rad_per_m)?;
                let r = non_negative("low_corner_rad_per_m", low_corner_rad_per_m)?;
                if r >= c {
                    return Err(TrackError::Corners {
                        low_corner_rad_per_m: r,
                        critical_rad_per_m: c,
                    });
                }
                Ok(())
            }
            // checked when it was made
            TrackSpectrum::Fra(_) | TrackSpectrum::Erri(_) | TrackSpectrum::Tabulated(_) => Ok(()),
        }
    }

    /// Shape of the density as `a / ((Ω² + r²)(Ω² + c²))` (with `c = ∞`
    /// meaning the second factor is absent): `(a, r, c)`; `None` for a
    /// tabulated spectrum.
    pub(crate) fn rational_form(&self) -> Option<(f64, f64, f64)> {
        match self.form() {
            Form::Rational(a, r, c) => Some((a, r, c)),
            Form::Tabulated(_) => None,
        }
    }

    fn form(&self) -> Form<'_> {
        let (a, r, c) = match *self {
            TrackSpectrum::Thesis {
                roughness_m2_rad_per_m,
            } => (roughness_m2_rad_per_m, 0.0, f64::INFINITY),
            TrackSpectrum::ThesisCritical {
                roughness_m2_rad_per_m,
                critical_rad_per_m: c,
            } => (2.0 * PI * roughness_m2_rad_per_m * c * c, 0.0, c),
            TrackSpectrum::Fra(class) => {
                let c = FRA_CRITICAL_RAD_PER_M;
                (
                    FRA_K * class.roughness_cm2_rad_per_m() * 1e-4 * c * c,
                    0.0,
                    c,
                )
            }
            TrackSpectrum::Erri(level) => {
                let a = level.roughness_m2_rad_per_m();
                let c = ERRI_CRITICAL_RAD_PER_M;
                (a * c * c, ERRI_CORNER_RAD_PER_M, c)
            }
            TrackSpectrum::Rational {
                roughness_m2_rad_per_m: a,
                low_corner_rad_per_m: r,
                critical_rad_per_m: c,
            } => (a * c * c, r, c),
            TrackSpectrum::Tabulated(ref t) => return Form::Tabulated(t),
        };
        Form::Rational(a, r, c)
    }

    /// `S(Ω)` in m²/(rad/m) at wavenumber `Ω` (rad/m, > 0).
    pub fn density_distance(&self, omega_rad_per_m: f64) -> Result<f64, TrackError> {
        self.validate()?;
        let w = positive("omega_rad_per_m", omega_rad_per_m)?;
        let (a, r, c) = match self.form() {
            Form::Rational(a, r, c) => (a, r, c),
            Form::Tabulated(t) => return Ok(t.density(w)),
        };
        let second = if c.is_infinite() { 1.0 } else { w * w + c * c };
        Ok(a / ((w * w + r * r) * second))
    }

    /// `S(ω) = S(ω / V) / V` in m²/(rad/s) at angular frequency `ω` (rad/s)
    /// and speed `V` (m/s), thesis eq 2.35-2.36.
    pub fn density_time(&self, omega_rad_per_s: f64, speed_mps: f64) -> Result<f64, TrackError> {
        let v = positive("speed_mps", speed_mps)?;
        let w = positive("omega_rad_per_s", omega_rad_per_s)?;
        Ok(self.density_distance(w / v)? / v)
    }

    /// Profile variance over the wavenumber band `[low, high]` rad/m,
    /// `∫ S(Ω) dΩ`, in closed form.
    pub fn variance_m2(&self, low_rad_per_m: f64, high_rad_per_m: f64) -> Result<f64, TrackError> {
        self.validate()?;
        let (lo, hi) = (low_rad_per_m, high_rad_per_m);
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
            return Err(TrackError::Band { low: lo, high: hi });
        }
        let (a, r, c) = match self.form() {
            Form::Rational(a, r, c) => (a, r, c),
            Form::Tabulated(t) => return Ok(t.variance(lo, hi)),
        };
        // ∫ dΩ/(Ω² + q²) = atan(Ω/q)/q, or -1/Ω for q = 0.
        let prim = |q: f64| -> f64 {
            if q == 0.0 {
                1.0 / lo - 1.0 / hi
            } else {
                ((hi / q).atan() - (lo / q).atan()) / q
            }
        };
        Ok(if c.is_infinite() {
            a * prim(r)
        } else {
            // partial fractions: 1/((Ω²+r²)(Ω²+c²)) = (1/(c²-r²)) (1/(Ω²+r²) - 1/(Ω²+c²))
            a / (c * c - r * r) * (prim(r) - prim(c))
        })
    }
}

/// How a spectrum's density is computed.
enum Form<'a> {
    /// `a / ((Ω² + r²)(Ω² + c²))`.
    Rational(f64, f64, f64),
    Tabulated(&'a TabulatedSpectrum),
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn all() -> Vec<TrackSpectrum> {
        let mut v = vec![
            TrackSpectrum::Thesis {
                roughness_m2_rad_per_m: 1e-7,
            },
            TrackSpectrum::ThesisCritical {
                roughness_m2_rad_per_m: 1e-7,
                critical_rad_per_m: 0.8,
            },
            TrackSpectrum::Erri(ErriLevel::Low),
            TrackSpectrum::Erri(ErriLevel::High),
            TrackSpectrum::Rational {
                roughness_m2_rad_per_m: 3e-6,
                low_corner_rad_per_m: 0.05,
                critical_rad_per_m: 1.4,
            },
            TrackSpectrum::Rational {
                roughness_m2_rad_per_m: 3e-6,
                low_corner_rad_per_m: 0.0,
                critical_rad_per_m: 0.5,
            },
        ];
        v.extend(FraClass::ALL.map(TrackSpectrum::Fra));
        v
    }

    /// Composite Simpson on a logarithmic grid: ∫ f(Ω) dΩ = ∫ f(e^u) e^u du.
    pub(crate) fn integrate(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
        let n = 20_000;
        let (a, b) = (lo.ln(), hi.ln());
        let h = (b - a) / n as f64;
        let g = |u: f64| f(u.exp()) * u.exp();
        let mut s = g(a) + g(b);
        for i in 1..n {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * g(a + i as f64 * h);
        }
        s * h / 3.0
    }

    #[test]
    fn closed_form_variance_matches_numeric_integral() {
        let (lo, hi) = (2.0 * PI / 100.0, 2.0 * PI / 0.5);
        for s in all() {
            let exact = s.variance_m2(lo, hi).expect("valid");
            let num = integrate(|w| s.density_distance(w).expect("valid"), lo, hi);
            assert!((exact / num - 1.0).abs() < 1e-9, "{s:?}: {exact} vs {num}");
        }
    }

    #[test]
    fn time_density_carries_the_same_variance() {
        let (lo, hi) = (2.0 * PI / 100.0, 2.0 * PI / 0.5);
        for s in all() {
            for v in [20.0, 50.0, 80.0] {
                let num = integrate(|w| s.density_time(w, v).expect("valid"), v * lo, v * hi);
                let exact = s.variance_m2(lo, hi).expect("valid");
                assert!((num / exact - 1.0).abs() < 1e-9, "{s:?} at {v} m/s");
            }
        }
    }

    #[test]
    fn fra_classes_get_smoother_with_class_number() {
        let w = 1.0;
        let d: Vec<f64> = FraClass::ALL
            .iter()
            .map(|c| TrackSpectrum::Fra(*c).density_distance(w).expect("valid"))
            .collect();
        assert!(d.windows(2).all(|p| p[0] > p[1]));
        // FRA class 4 at 1 rad/m by hand: 0.25 * 0.5376e-4 * 0.8245² / (1 * (1 + 0.8245²))
        let by_hand = 0.25 * 0.5376e-4 * 0.8245f64.powi(2) / (1.0 + 0.8245f64.powi(2));
        assert!((d[3] - by_hand).abs() < 1e-18);
    }

    #[test]
    fn the_rational_form_with_catalogue_constants_is_the_catalogue_spectrum() {
        let erri = TrackSpectrum::Rational {
            roughness_m2_rad_per_m: ErriLevel::High.roughness_m2_rad_per_m(),
            low_corner_rad_per_m: ERRI_CORNER_RAD_PER_M,
            critical_rad_per_m: ERRI_CRITICAL_RAD_PER_M,
        };
        let fra = TrackSpectrum::Rational {
            roughness_m2_rad_per_m: FRA_K * FraClass::Class2.roughness_cm2_rad_per_m() * 1e-4,
            low_corner_rad_per_m: 0.0,
            critical_rad_per_m: FRA_CRITICAL_RAD_PER_M,
        };
        for w in [0.01, 0.3, 1.0, 7.0, 40.0] {
            let pairs = [
                (&erri, TrackSpectrum::Erri(ErriLevel::High)),
                (&fra, TrackSpectrum::Fra(FraClass::Class2)),
            ];
            for (ours, theirs) in pairs {
                let (a, b) = (
                    ours.density_distance(w).expect("valid"),
                    theirs.density_distance(w).expect("valid"),
                );
                assert!((a / b - 1.0).abs() < 1e-12, "{ours:?} at {w}: {a} vs {b}");
            }
        }
        assert_eq!(erri.catalogue_name(), None);
        assert!(erri.to_string().contains("Ω_r = 0.0206"));
    }

    #[test]
    fn corners_in_the_wrong_order_are_refused() {
        let s = TrackSpectrum::Rational {
            roughness_m2_rad_per_m: 1e-6,
            low_corner_rad_per_m: 1.0,
            critical_rad_per_m: 0.8,
        };
        assert_eq!(
            s.validate(),
            Err(TrackError::Corners {
                low_corner_rad_per_m: 1.0,
                critical_rad_per_m: 0.8
            })
        );
        let negative = TrackSpectrum::Rational {
            roughness_m2_rad_per_m: 1e-6,
            low_corner_rad_per_m: -0.1,
            critical_rad_per_m: 0.8,
        };
        assert!(matches!(
            negative.density_distance(1.0),
            Err(TrackError::Negative {
                field: "low_corner_rad_per_m",
                ..
            })
        ));
    }

    #[test]
    fn thesis_velocity_is_white() {
        // S_z(ω) = A_v V / ω², so S_ż(ω) = ω² S_z(ω) = A_v V at every ω.
        let s = TrackSpectrum::Thesis {
            roughness_m2_rad_per_m: 2e-7,
        };
        for w in [1.0, 10.0, 300.0] {
            let sv = w * w * s.density_time(w, 50.0).expect("valid");
            assert!((sv - 2e-7 * 50.0).abs() < 1e-18);
        }
    }

    #[test]
    fn bad_input_is_named() {
        let s = TrackSpectrum::Fra(FraClass::Class1);
        assert_eq!(
            s.density_time(1.0, 0.0),
            Err(TrackError::NotPositive {
                field: "speed_mps",
                value: 0.0
            })
        );
        assert_eq!(
            s.variance_m2(2.0, 1.0),
            Err(TrackError::Band {
                low: 2.0,
                high: 1.0
            })
        );
        let bad = TrackSpectrum::Thesis {
            roughness_m2_rad_per_m: f64::NAN,
        };
        assert!(matches!(
            bad.density_distance(1.0),
            Err(TrackError::NotPositive {
                field: "roughness_m2_rad_per_m",
                ..
            })
        ));
    }

    #[test]
    fn catalogue_spectra_print_and_parse_themselves() {
        for name in SPECTRUM_NAMES {
            let s: TrackSpectrum = name.parse().expect("a catalogue name");
            assert_eq!(s.to_string(), name);
        }
        assert!(matches!(
            "fra7".parse::<TrackSpectrum>(),
            Err(TrackError::UnknownSpectrum(_))
        ));
        let other = TrackSpectrum::Thesis {
            roughness_m2_rad_per_m: 1e-8,
        };
        assert_eq!(other.catalogue_name(), None);
        assert!(other.to_string().contains("eq 2.38"));
    }
}
