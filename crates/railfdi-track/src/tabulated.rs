//! A spectrum given by its values at a few wavenumbers: [`TabulatedSpectrum`].
//!
//! A measured line's irregularity is rarely one of the two-parameter
//! shapes of the catalogue over the band a bogie sees, and its cross-level
//! has a shape of its own. A banded estimate (one value per sixth-octave
//! band, as [`railfdi-sim`'s identification] makes) is then the spectrum
//! to simulate on: between its points the density is the straight line in
//! log-log (a power law per segment, so the variance over any band is in
//! closed form), beyond them a power law of a stated exponent from the end
//! point.
//!
//! ```
//! use railfdi_track::TabulatedSpectrum;
//! // Ω⁻⁴ between 0.5 and 4 rad/m, Ω⁻² below, Ω⁻⁴ above
//! let s = TabulatedSpectrum::new(vec![(0.5, 16e-6), (1.0, 1e-6), (4.0, 1e-6 / 256.0)], -2.0, -4.0)?;
//! assert!((s.density(2.0) / (1e-6 / 16.0) - 1.0).abs() < 1e-12);
//! assert!((s.density(0.25) / 64e-6 - 1.0).abs() < 1e-12);
//! // ∫ 1e-6 Ω⁻⁴ dΩ over 1..2 = 1e-6 (1 - 1/8) / 3
//! assert!((s.variance(1.0, 2.0) / (1e-6 * 7.0 / 24.0) - 1.0).abs() < 1e-12);
//! # Ok::<(), railfdi_track::TrackError>(())
//! ```
//!
//! [`railfdi-sim`'s identification]: https://docs.rs/railfdi-sim

use crate::error::TrackError;

/// Fewest points of a [`TabulatedSpectrum`].
pub const MIN_TABULATED_POINTS: usize = 2;

/// A one-sided density `S(Ω)` in m²/(rad/m) interpolated in log-log
/// between tabulated points; see the [module](self).
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedSpectrum {
    omega: Vec<f64>,
    density: Vec<f64>,
    low_exponent: f64,
    high_exponent: f64,
}

impl TabulatedSpectrum {
    /// A spectrum through `points` (`(Ω rad/m, S m²/(rad/m))`, Ω strictly
    /// increasing, every value finite and > 0, at least
    /// [`MIN_TABULATED_POINTS`]), continued below the first point as
    /// `Ω^low_exponent` and above the last as `Ω^high_exponent` (finite).
    pub fn new(
        points: Vec<(f64, f64)>,
        low_exponent: f64,
        high_exponent: f64,
    ) -> Result<Self, TrackError> {
        let bad = |reason: String| Err(TrackError::Tabulated { reason });
        if points.len() < MIN_TABULATED_POINTS {
            return bad(format!(
                "{} points; need at least {MIN_TABULATED_POINTS}",
                points.len()
            ));
        }
        for (i, &(w, s)) in points.iter().enumerate() {
            if !(w.is_finite() && w > 0.0 && s.is_finite() && s > 0.0) {
                return bad(format!(
                    "point {i} (Ω = {w} rad/m, S = {s} m²/(rad/m)): both must be finite and > 0"
                ));
            }
            if i > 0 && w <= points[i - 1].0 {
                return bad(format!(
                    "point {i} at Ω = {w} rad/m does not follow point {} at {} rad/m",
                    i - 1,
                    points[i - 1].0
                ));
            }
        }
        for (name, e) in [("low", low_exponent), ("high", high_exponent)] {
            if !e.is_finite() {
                return bad(format!("the {name} exponent {e} is not finite"));
            }
        }
        let (omega, density) = points.into_iter().unzip();
        Ok(Self {
            omega,
            density,
            low_exponent,
            high_exponent,
        })
    }

    /// The tabulated points, `(Ω rad/m, S m²/(rad/m))`.
    pub fn points(&self) -> impl ExactSizeIterator<Item = (f64, f64)> + '_ {
        self.omega.iter().copied().zip(self.density.iter().copied())
    }

    /// Exponents of the power laws below the first and above the last
    /// point.
    pub fn exponents(&self) -> (f64, f64) {
        (self.low_exponent, self.high_exponent)
    }

    /// The power law `S_a (Ω / Ω_a)^p` that holds at `w` (> 0): its
    /// anchor `(Ω_a, S_a)`, exponent `p` and the range it holds over.
    fn piece(&self, w: f64) -> Piece {
        let n = self.omega.len();
        let last = n - 1;
        if w < self.omega[0] {
            return Piece {
                anchor: (self.omega[0], self.density[0]),
                exponent: self.low_exponent,
                range: (0.0, self.omega[0]),
            };
        }
        if w >= self.omega[last] {
            return Piece {
                anchor: (self.omega[last], self.density[last]),
                exponent: self.high_exponent,
                range: (self.omega[last], f64::INFINITY),
            };
        }
        // the segment [Ω_i, Ω_i+1) that holds w
        let i = self.omega.partition_point(|&x| x <= w) - 1;
        let (wa, wb) = (self.omega[i], self.omega[i + 1]);
        let (sa, sb) = (self.density[i], self.density[i + 1]);
        Piece {
            anchor: (wa, sa),
            exponent: (sb / sa).ln() / (wb / wa).ln(),
            range: (wa, wb),
        }
    }

    /// `S(Ω)` at `w` rad/m (> 0; 0 elsewhere).
    pub fn density(&self, w: f64) -> f64 {
        if w.is_nan() || w <= 0.0 {
            return 0.0;
        }
        let p = self.piece(w);
        p.anchor.1 * (w / p.anchor.0).powf(p.exponent)
    }

    /// `∫ S(Ω) dΩ` over `[lo, hi]` rad/m (0 < lo < hi), in closed form
    /// piece by piece.
    pub fn variance(&self, lo: f64, hi: f64) -> f64 {
        let mut total = 0.0;
        let mut a = lo;
        while a < hi {
            let p = self.piece(a);
            let b = p.range.1.min(hi);
            total += p.integral(a, b);
            a = b;
        }
        total
    }
}

/// One power-law piece of a [`TabulatedSpectrum`].
struct Piece {
    anchor: (f64, f64),
    exponent: f64,
    range: (f64, f64),
}

impl Piece {
    /// `∫ S_a (Ω/Ω_a)^p dΩ` over `[a, b]`.
    fn integral(&self, a: f64, b: f64) -> f64 {
        let (wa, sa) = self.anchor;
        let q = self.exponent + 1.0;
        if q.abs() < 1e-12 {
            sa * wa * (b / a).ln()
        } else {
            sa * wa / q * ((b / wa).powf(q) - (a / wa).powf(q))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::psd::tests::integrate as simpson;

    fn wiggly() -> TabulatedSpectrum {
        TabulatedSpectrum::new(
            vec![
                (0.3, 2e-5),
                (0.6, 1e-5),
                (1.0, 1e-5),
                (2.0, 4e-7),
                (5.0, 2e-8),
            ],
            -1.0,
            -3.5,
        )
        .expect("valid")
    }

    #[test]
    fn passes_through_its_points_and_is_a_power_law_between_them() {
        let s = wiggly();
        for (w, d) in s.points() {
            assert!((s.density(w) / d - 1.0).abs() < 1e-12, "at {w}");
        }
        // geometric middle of a segment: geometric mean of its ends
        let m = (1.0f64 * 2.0).sqrt();
        assert!((s.density(m) / (1e-5f64 * 4e-7).sqrt() - 1.0).abs() < 1e-12);
        assert_eq!(s.density(0.0), 0.0);
        assert_eq!(s.density(-1.0), 0.0);
    }

    #[test]
    fn variance_is_the_integral_of_the_density_across_pieces_and_tails() {
        let s = wiggly();
        for (lo, hi) in [(0.05, 20.0), (0.4, 0.5), (0.7, 3.0), (6.0, 9.0), (0.1, 0.2)] {
            let exact = s.variance(lo, hi);
            let num = simpson(|w| s.density(w), lo, hi);
            // Simpson's rule loses order at the kinks between pieces
            assert!(
                (exact / num - 1.0).abs() < 1e-7,
                "{lo}-{hi}: {exact} vs {num}"
            );
        }
    }

    #[test]
    fn bad_tables_name_what_is_wrong() {
        let e = |p: Vec<(f64, f64)>, lo: f64| {
            TabulatedSpectrum::new(p, lo, -4.0)
                .expect_err("invalid")
                .to_string()
        };
        assert!(e(vec![(1.0, 1e-6)], -2.0).contains("1 points"));
        assert!(e(vec![(1.0, 1e-6), (1.0, 1e-7)], -2.0).contains("point 1"));
        assert!(e(vec![(1.0, 1e-6), (2.0, 0.0)], -2.0).contains("point 1"));
        assert!(e(vec![(1.0, f64::NAN), (2.0, 1e-7)], -2.0).contains("point 0"));
        assert!(e(vec![(1.0, 1e-6), (2.0, 1e-7)], f64::INFINITY).contains("low exponent"));
    }
}
