//! A vehicle's manufacturing spread carried into its fault signatures.
//!
//! Signatures are simulated on the nominal vehicle, but a real vehicle's
//! springs and dampers lie anywhere within their tolerances. That moves
//! its healthy point, and it moves each fault's point too, by a different
//! amount: a fault's point is not the nominal one plus the vehicle's
//! healthy offset (the CCF coefficients are normalised, and a damper at
//! half its damping dominates the asymmetry a few per cent of spread
//! makes). Over the tolerances the move is close to linear in the healthy
//! offset, so a [`SpreadMap`] is fitted on the signatures of simulated
//! vehicles whose parameters spread within them: for each corner and
//! level, a linear map from a vehicle's healthy offset (its healthy mean
//! less the nominal healthy point, in units of the indicators' noise) to
//! the offset of that fault point, by ridge regression.
//! [`SpreadMap::shift`] reads a vehicle's offset off its own healthy mean
//! and gives the shift of every point, [`SpreadShift::apply`] the vehicle's
//! own signatures.
//!
//! ```
//! use railfdi_detect::{Signatures, SpreadMap};
//! // one indicator; the fault point moves half as far as the healthy one
//! let sig = |h: f64, p: f64| {
//!     let points = std::array::from_fn(|_| vec![vec![p]]);
//!     Signatures::new(vec!["x".into()], vec![h], vec![1.0], vec![0.5], points)
//! };
//! let nominal = sig(0.0, 2.0)?;
//! let vehicles = [sig(0.2, 2.1)?, sig(-0.4, 1.8)?, sig(0.6, 2.3)?];
//! let map = SpreadMap::fit(&nominal, &vehicles, 0.0)?;
//! let own = map.shift(&nominal, &[1.0])?.apply(&nominal)?;
//! assert_eq!(own.healthy(), &[1.0]);
//! assert!((own.points()[0][0][0] - 2.5).abs() < 1e-12);
//! # Ok::<(), railfdi_detect::DetectError>(())
//! ```

use crate::error::{field, DetectError};
use crate::isolate::Signatures;
use crate::sequential::schedule::{cholesky, forward_solve};

/// Ridge of [`SpreadMap::fit`] by default, relative to the mean variance
/// of the vehicles' healthy offsets: enough to keep directions the
/// vehicles barely explore (the noise of their runs) from being fitted.
pub const DEFAULT_SPREAD_RIDGE: f64 = 0.01;

/// For each corner and level, the linear map from a vehicle's healthy
/// offset to the offset of that fault point, both in units of the nominal
/// signatures' noise scale.
#[derive(Debug, Clone, PartialEq)]
pub struct SpreadMap {
    names: Vec<String>,
    levels: Vec<f64>,
    /// `maps[corner][level]`: `n × n` row-major, the point's offset
    /// `y_j = Σ_i x_i m[i n + j]` from the healthy offset `x`.
    maps: [Vec<Vec<f64>>; 4],
    /// The healthy point's map, for a map across speeds
    /// ([`SpreadMap::fit_across`]); `None`: the healthy offset is the
    /// vehicle's own, as read.
    healthy_map: Option<Vec<f64>>,
    vehicles: usize,
}

/// The shift of a vehicle's signatures: of the healthy point and of every
/// fault point, in the indicators' units.
#[derive(Debug, Clone, PartialEq)]
pub struct SpreadShift {
    /// Shift of the healthy point.
    pub healthy: Vec<f64>,
    /// `points[corner][level]`: shift of that fault point.
    pub points: [Vec<Vec<f64>>; 4],
}

impl SpreadMap {
    /// Fits the map on `vehicles`, the signatures of simulated vehicles
    /// whose parameters spread within their tolerances, against `nominal`,
    /// the nominal vehicle's, all with the same indicators and levels.
    /// `ridge` (>= 0) is relative to the mean variance of the vehicles'
    /// healthy offsets ([`DEFAULT_SPREAD_RIDGE`]). Errors: fewer than two
    /// vehicles, indicators or levels that differ, a bad ridge, or offsets
    /// the regression cannot resolve (all vehicles nominal, or fewer
    /// vehicles than indicators with no ridge).
    pub fn fit(
        nominal: &Signatures,
        vehicles: &[Signatures],
        ridge: f64,
    ) -> Result<Self, DetectError> {
        Self::fit_maps(nominal, vehicles, None, ridge)
    }

    /// As [`SpreadMap::fit`], from the healthy offsets of `vehicles` (of
    /// `nominal`) to every point, the healthy one too, of the same
    /// vehicles at another speed (`vehicles_at`, against `nominal_at`, in
    /// the same order): a vehicle's healthy mean at the recorded speed
    /// then says where its points lie at a speed it was not recorded at.
    /// Offsets are in units of `nominal`'s noise scale on both sides.
    /// Errors: as [`SpreadMap::fit`], and other vehicles, indicators or
    /// levels at the other speed.
    pub fn fit_across(
        nominal: &Signatures,
        vehicles: &[Signatures],
        nominal_at: &Signatures,
        vehicles_at: &[Signatures],
        ridge: f64,
    ) -> Result<Self, DetectError> {
        if vehicles_at.len() != vehicles.len() {
            return Err(field(
                "spread vehicles",
                format!(
                    "{} vehicles at the recorded speed, {} at the other",
                    vehicles.len(),
                    vehicles_at.len()
                ),
            ));
        }
        Self::fit_maps(nominal, vehicles, Some((nominal_at, vehicles_at)), ridge)
    }

    fn fit_maps(
        nominal: &Signatures,
        vehicles: &[Signatures],
        at: Option<(&Signatures, &[Signatures])>,
        ridge: f64,
    ) -> Result<Self, DetectError> {
        if vehicles.len() < 2 {
            return Err(field(
                "spread vehicles",
                format!("{} simulated vehicles; need at least 2", vehicles.len()),
            ));
        }
        if !(ridge.is_finite() && ridge >= 0.0) {
            return Err(field(
                "spread ridge",
                format!("{ridge}; must be finite and >= 0"),
            ));
        }
        let (nominal_to, vehicles_to) = at.unwrap_or((nominal, vehicles));
        for (k, v) in vehicles
            .iter()
            .chain(vehicles_to)
            .chain([nominal_to])
            .enumerate()
        {
            if v.names() != nominal.names() || v.levels() != nominal.levels() {
                return Err(field(
                    format!("spread vehicles[{k}]"),
                    "indicators or levels differ from the nominal signatures'".to_string(),
                ));
            }
        }
        let n = nominal.names().len();
        let scale = nominal.scale();
        let scaled = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter()
                .zip(b)
                .zip(scale)
                .map(|((x, y), s)| (x - y) / s)
                .collect()
        };
        let x: Vec<Vec<f64>> = vehicles
            .iter()
            .map(|v| scaled(v.healthy(), nominal.healthy()))
            .collect();
        // normal equations (XᵀX + λ I) M = XᵀY, one factorisation for all
        let mut gram = vec![0.0; n * n];
        for row in &x {
            for i in 0..n {
                for j in 0..n {
                    gram[i * n + j] += row[i] * row[j];
                }
            }
        }
        let mean_variance = (0..n).map(|i| gram[i * n + i]).sum::<f64>() / n as f64;
        let lambda = ridge * mean_variance;
        for i in 0..n {
            gram[i * n + i] += lambda;
        }
        let mut chol = vec![0.0; n * n];
        if !(mean_variance > 0.0 && cholesky(&gram, n, &mut chol)) {
            return Err(DetectError::Calibration {
                reason: format!(
                    "the healthy offsets of {} simulated vehicles do not resolve {n} indicators; simulate more vehicles or give a ridge",
                    vehicles.len()
                ),
            });
        }
        let levels = nominal.levels().len();
        // the ridge regression of one point's offsets (`get` of each
        // signature) on the healthy offsets
        let solve = |get: &dyn Fn(&Signatures) -> &[f64]| {
            let mut m = vec![0.0; n * n];
            let mut rhs = vec![0.0; n];
            for j in 0..n {
                rhs.iter_mut().for_each(|r| *r = 0.0);
                for (xk, v) in x.iter().zip(vehicles_to) {
                    let y = (get(v)[j] - get(nominal_to)[j]) / scale[j];
                    for i in 0..n {
                        rhs[i] += xk[i] * y;
                    }
                }
                forward_solve(&chol, n, &mut rhs);
                backward_solve(&chol, n, &mut rhs);
                for i in 0..n {
                    m[i * n + j] = rhs[i];
                }
            }
            m
        };
        let maps = std::array::from_fn(|c| {
            (0..levels)
                .map(|l| solve(&|s: &Signatures| &s.points()[c][l]))
                .collect()
        });
        let healthy_map = at.map(|_| solve(&|s: &Signatures| s.healthy()));
        Ok(Self {
            names: nominal.names().to_vec(),
            levels: nominal.levels().to_vec(),
            maps,
            healthy_map,
            vehicles: vehicles.len(),
        })
    }

    /// Simulated vehicles the map was fitted on.
    pub fn vehicles(&self) -> usize {
        self.vehicles
    }

    /// The shift of a vehicle's signatures from its own healthy mean
    /// `own_healthy` (the mean indicator vector of its healthy running):
    /// its offset from `nominal`'s healthy point, carried into each point.
    /// Errors: `nominal` with other indicators or levels than the map's,
    /// or an `own_healthy` of another length or not finite.
    pub fn shift(
        &self,
        nominal: &Signatures,
        own_healthy: &[f64],
    ) -> Result<SpreadShift, DetectError> {
        if nominal.names() != self.names || nominal.levels() != self.levels {
            return Err(field(
                "spread map",
                "fitted for other indicators or levels than these signatures".to_string(),
            ));
        }
        let n = self.names.len();
        if own_healthy.len() != n || own_healthy.iter().any(|x| !x.is_finite()) {
            return Err(DetectError::Indicators {
                what: format!(
                    "the vehicle's healthy mean needs {n} finite values, got {own_healthy:?}"
                ),
            });
        }
        let scale = nominal.scale();
        let x: Vec<f64> = own_healthy
            .iter()
            .zip(nominal.healthy())
            .zip(scale)
            .map(|((o, h), s)| (o - h) / s)
            .collect();
        let mapped = |m: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|j| scale[j] * (0..n).map(|i| x[i] * m[i * n + j]).sum::<f64>())
                .collect()
        };
        let points = std::array::from_fn(|c| self.maps[c].iter().map(|m| mapped(m)).collect());
        Ok(SpreadShift {
            healthy: match &self.healthy_map {
                Some(m) => mapped(m),
                None => own_healthy
                    .iter()
                    .zip(nominal.healthy())
                    .map(|(o, h)| o - h)
                    .collect(),
            },
            points,
        })
    }
}

impl SpreadShift {
    /// `signatures` with every point shifted (the nominal signatures the
    /// shift was read against, or those of the same vehicle at another
    /// speed). Errors: signatures of another size than the shift.
    pub fn apply(&self, signatures: &Signatures) -> Result<Signatures, DetectError> {
        let n = signatures.names().len();
        let levels = signatures.levels().len();
        if self.healthy.len() != n || self.points.iter().any(|p| p.len() != levels) {
            return Err(field(
                "spread shift",
                format!("not for signatures of {n} indicators at {levels} levels"),
            ));
        }
        let add =
            |a: &[f64], b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(x, d)| x + d).collect() };
        let points = std::array::from_fn(|c| {
            signatures.points()[c]
                .iter()
                .zip(&self.points[c])
                .map(|(p, d)| add(p, d))
                .collect()
        });
        Signatures::new(
            signatures.names().to_vec(),
            add(signatures.healthy(), &self.healthy),
            signatures.scale().to_vec(),
            signatures.levels().to_vec(),
            points,
        )
    }
}

/// Solves `Lᵀ x = y` in place (`L` lower triangular `p × p`).
fn backward_solve(l: &[f64], p: usize, y: &mut [f64]) {
    for i in (0..p).rev() {
        let mut s = y[i];
        for k in i + 1..p {
            s -= l[k * p + i] * y[k];
        }
        y[i] = s / l[i * p + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signatures of two indicators, one level, every corner alike.
    fn sig(healthy: [f64; 2], point: [f64; 2]) -> Signatures {
        Signatures::new(
            vec!["a".into(), "b".into()],
            healthy.to_vec(),
            vec![0.5, 2.0],
            vec![0.5],
            std::array::from_fn(|_| vec![point.to_vec()]),
        )
        .expect("valid")
    }

    /// Vehicles whose fault point moves by a known linear map of their
    /// healthy offset: the fit recovers it, and the shift predicts a new
    /// vehicle's point.
    /// Across speeds: the points and the healthy point at the other speed
    /// move by known linear maps of the healthy offset at the recorded one.
    #[test]
    fn a_spread_across_speeds_is_recovered() {
        let nominal = sig([0.1, -0.2], [1.0, 3.0]);
        let nominal_at = sig([0.4, 0.3], [2.0, 1.0]);
        // scaled units of `nominal` (0.5 and 2): healthy there y = x H,
        // points y = x M
        let h = [[1.5, 0.2], [-0.4, 0.8]];
        let m = [[0.3, -1.0], [0.5, 2.0]];
        let times = |x: [f64; 2], a: [[f64; 2]; 2]| {
            [
                x[0] * a[0][0] + x[1] * a[1][0],
                x[0] * a[0][1] + x[1] * a[1][1],
            ]
        };
        let at = |x: [f64; 2]| {
            let (yh, yp) = (times(x, h), times(x, m));
            sig(
                [0.4 + 0.5 * yh[0], 0.3 + 2.0 * yh[1]],
                [2.0 + 0.5 * yp[0], 1.0 + 2.0 * yp[1]],
            )
        };
        let here = |x: [f64; 2]| sig([0.1 + 0.5 * x[0], -0.2 + 2.0 * x[1]], [1.0, 3.0]);
        let xs = [[1.0, 0.0], [0.0, 1.0], [-0.7, 0.4], [0.2, -1.5]];
        let map = SpreadMap::fit_across(&nominal, &xs.map(here), &nominal_at, &xs.map(at), 0.0)
            .expect("fits");
        let new = [0.6, 0.9];
        let own = map
            .shift(&nominal, here(new).healthy())
            .expect("shift")
            .apply(&nominal_at)
            .expect("applies");
        let want = at(new);
        for (got, want) in own.healthy().iter().zip(want.healthy()) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        for (got, want) in own.points()[2][0].iter().zip(&want.points()[2][0]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        let three: Vec<Signatures> = xs[..3].iter().map(|x| at(*x)).collect();
        let e = SpreadMap::fit_across(&nominal, &xs.map(here), &nominal_at, &three, 0.0);
        assert!(e.is_err());
    }

    #[test]
    fn a_linear_spread_is_recovered() {
        let nominal = sig([0.1, -0.2], [1.0, 3.0]);
        // in scaled units (scales 0.5 and 2): y = x M with M = [[0.3, -1], [0.5, 2]]
        let m = [[0.3, -1.0], [0.5, 2.0]];
        let vehicle = |x: [f64; 2]| {
            let y = [
                x[0] * m[0][0] + x[1] * m[1][0],
                x[0] * m[0][1] + x[1] * m[1][1],
            ];
            sig(
                [0.1 + 0.5 * x[0], -0.2 + 2.0 * x[1]],
                [1.0 + 0.5 * y[0], 3.0 + 2.0 * y[1]],
            )
        };
        let vehicles: Vec<Signatures> = [[1.0, 0.0], [0.0, 1.0], [-0.7, 0.4], [0.2, -1.5]]
            .into_iter()
            .map(vehicle)
            .collect();
        let map = SpreadMap::fit(&nominal, &vehicles, 0.0).expect("fits");
        assert_eq!(map.vehicles(), 4);
        let new = vehicle([0.6, 0.9]);
        let own = map
            .shift(&nominal, new.healthy())
            .expect("shift")
            .apply(&nominal)
            .expect("applies");
        for c in 0..4 {
            for (got, want) in own.points()[c][0].iter().zip(&new.points()[c][0]) {
                assert!((got - want).abs() < 1e-12, "{got} vs {want}");
            }
        }
        assert_eq!(own.healthy(), new.healthy());
        // the nominal vehicle keeps the nominal signatures
        let same = map
            .shift(&nominal, nominal.healthy())
            .expect("shift")
            .apply(&nominal)
            .expect("applies");
        assert_eq!(same, nominal);
    }

    #[test]
    fn a_ridge_shrinks_the_map_and_bad_fits_are_refused() {
        let nominal = sig([0.0, 0.0], [1.0, 1.0]);
        let vehicles = [sig([0.5, 0.0], [1.5, 1.0]), sig([0.0, 2.0], [1.0, 2.0])];
        let own = |ridge: f64| {
            SpreadMap::fit(&nominal, &vehicles, ridge)
                .expect("fits")
                .shift(&nominal, &[0.5, 0.0])
                .expect("shift")
                .points[0][0][0]
        };
        assert!((own(0.0) - 0.5).abs() < 1e-12);
        assert!(own(1.0) > 0.0 && own(1.0) < 0.5, "{}", own(1.0));
        // one vehicle, nominal vehicles only, a negative ridge, fewer
        // vehicles than indicators without a ridge
        assert!(SpreadMap::fit(&nominal, &vehicles[..1], 0.0).is_err());
        assert!(SpreadMap::fit(&nominal, &[nominal.clone(), nominal.clone()], 0.1).is_err());
        assert!(SpreadMap::fit(&nominal, &vehicles, -1.0).is_err());
        let collinear = [sig([0.5, 0.0], [1.5, 1.0]), sig([1.0, 0.0], [2.0, 1.0])];
        assert!(SpreadMap::fit(&nominal, &collinear, 0.0).is_err());
        assert!(SpreadMap::fit(&nominal, &collinear, 0.01).is_ok());
        // a healthy mean of the wrong size or not finite
        let map = SpreadMap::fit(&nominal, &vehicles, 0.0).expect("fits");
        assert!(map.shift(&nominal, &[0.0]).is_err());
        assert!(map.shift(&nominal, &[0.0, f64::NAN]).is_err());
    }
}
