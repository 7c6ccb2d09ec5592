//! Isolation: which damper of the bogie failed, and how much damping it
//! has left, from the change of the indicator vector against the healthy
//! baseline.
//!
//! [`Signatures`] hold, for each corner, the mean indicator vector at a few
//! remaining-damping levels (by default 75, 50, 25 and 0 %), built from
//! indicator runs with each fault in place ([`Signatures::from_runs`]; the
//! `railfdi-sim` crate simulates such runs). With the healthy
//! mean as the 100 % point, each corner's points form a severity curve.
//! An observed mean vector is compared with every curve in units of the
//! indicators' noise (the pooled within-run standard deviation): the
//! corner whose curve passes closest is the faulty one, and the position of
//! the closest point along the curve, interpolated linearly between the
//! calibrated levels, is the remaining-damping estimate.
//!
//! The thesis's own rules are special cases that need no calibration,
//! valid for its input spectrum: [`thesis_ccf_rule`] (Tables 4.3/4.4) and
//! [`lowest_rv_rule`] (the faulty corner has the lowest relative variance).

use railfdi_core::Corner;

use crate::detector::{IndicatorSeries, RunMoments};
use crate::error::{field, DetectError};

/// Calibrated fault signatures of one detector at one operating condition,
/// checked when built ([`Signatures::new`]) and not again.
#[derive(Debug, Clone, PartialEq)]
pub struct Signatures {
    names: Vec<String>,
    healthy: Vec<f64>,
    scale: Vec<f64>,
    levels: Vec<f64>,
    points: [Vec<Vec<f64>>; 4],
}

/// Result of isolation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Isolation {
    /// The faulty corner.
    pub corner: Corner,
    /// Estimated remaining damping fraction (1 = healthy, 0 = no damping).
    pub remaining: f64,
    /// Distance of the observation from that corner's curve, in noise units.
    pub distance: f64,
    /// Distance from the next-closest corner's curve; the ratio of the two
    /// says how clear the isolation is.
    pub runner_up_distance: f64,
    /// Distance of each corner's curve, in `Corner::ALL` order.
    pub distances: [f64; 4],
}

impl Signatures {
    /// Signatures from their parts, checked: at least one indicator, the
    /// healthy mean and every point as long as the names and finite,
    /// levels descending within [0, 1), finite positive scales.
    ///
    /// * `healthy`: mean indicator vector of the healthy vehicle (100 %);
    /// * `scale`: noise scale of each indicator (the pooled within-run
    ///   standard deviation), the unit of the distances;
    /// * `levels`: remaining-damping fractions of the points;
    /// * `points[corner][level]`: mean indicator vector with that corner's
    ///   damper at that level, corners in `Corner::ALL` order.
    pub fn new(
        names: Vec<String>,
        healthy: Vec<f64>,
        scale: Vec<f64>,
        levels: Vec<f64>,
        points: [Vec<Vec<f64>>; 4],
    ) -> Result<Self, DetectError> {
        let n = names.len();
        let bad = |path: String, reason: String| Err(field(path, reason));
        if n == 0 {
            return bad("signatures.names".into(), "no indicators".into());
        }
        for (what, v) in [("healthy", &healthy), ("scale", &scale)] {
            if v.len() != n {
                return bad(
                    format!("signatures.{what}"),
                    format!("{} values for {n} names", v.len()),
                );
            }
        }
        if levels.is_empty()
            || levels
                .windows(2)
                .any(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Greater))
            || levels.iter().any(|l| !(0.0..1.0).contains(l))
        {
            return bad(
                "signatures.levels".into(),
                format!("{levels:?} must be non-empty and descend within [0, 1)"),
            );
        }
        if let Some(i) = scale.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
            return bad(
                format!("signatures.scale[{i}]"),
                format!("must be finite and > 0, got {}", scale[i]),
            );
        }
        if let Some(i) = healthy.iter().position(|h| !h.is_finite()) {
            return bad(format!("signatures.healthy[{i}]"), "not finite".into());
        }
        for (c, pts) in points.iter().enumerate() {
            let corner = Corner::ALL[c];
            if pts.len() != levels.len() {
                return bad(
                    format!("signatures.points[{corner}]"),
                    format!("{} points for {} levels", pts.len(), levels.len()),
                );
            }
            for (l, p) in pts.iter().enumerate() {
                if p.len() != n || p.iter().any(|x| !x.is_finite()) {
                    return bad(
                        format!("signatures.points[{corner}][{l}]"),
                        format!("need {n} finite values, got {p:?}"),
                    );
                }
            }
        }
        Ok(Self {
            names,
            healthy,
            scale,
            levels,
            points,
        })
    }

    /// Signatures from indicator runs of one detector: `healthy` with the
    /// vehicle healthy, `faulty[corner][level]` with that corner's damper
    /// at `levels[level]` throughout. Each run is averaged from its
    /// detector's settle time on ([`crate::Timing::settle_s`]); the scale
    /// is the within-run standard deviation pooled over all runs.
    pub fn from_runs(
        healthy: &IndicatorSeries,
        faulty: &[Vec<IndicatorSeries>; 4],
        levels: &[f64],
    ) -> Result<Self, DetectError> {
        let settle_s = healthy.timing.settle_s();
        let summary = |s: &IndicatorSeries| RunMoments::of_series(s, settle_s);
        let faulty = faulty
            .each_ref()
            .map(|per_level| per_level.iter().map(summary).collect::<Vec<_>>());
        Self::from_moments(&summary(healthy), &faulty, levels)
    }

    /// [`Signatures::from_runs`] from each run's moments from its
    /// detector's settle time on ([`RunMoments::of_run`] gathers them
    /// without holding the run's rows). Errors: runs of different
    /// detectors, a run with fewer than two rows after the settle time, or
    /// what [`Signatures::new`] refuses.
    pub fn from_moments(
        healthy: &RunMoments,
        faulty: &[Vec<RunMoments>; 4],
        levels: &[f64],
    ) -> Result<Self, DetectError> {
        let settle_s = healthy.timing.settle_s();
        let check = |m: &RunMoments| -> Result<(), DetectError> {
            if m.names != healthy.names || m.timing != healthy.timing {
                return Err(DetectError::Indicators {
                    what: "signature runs of different detectors".into(),
                });
            }
            if m.rows < 2 {
                return Err(DetectError::Calibration {
                    reason: format!(
                        "{} indicator rows after {settle_s} s; the signature runs are too short",
                        m.rows
                    ),
                });
            }
            Ok(())
        };
        check(healthy)?;
        let mut pooled = healthy.variance.clone();
        let mut runs = 1.0;
        let mut points: [Vec<Vec<f64>>; 4] = Default::default();
        for (c, per_level) in faulty.iter().enumerate() {
            for m in per_level {
                check(m)?;
                for (p, v) in pooled.iter_mut().zip(&m.variance) {
                    *p += v;
                }
                runs += 1.0;
                points[c].push(m.mean.clone());
            }
        }
        let scale = pooled
            .iter()
            .map(|v| (v / runs).sqrt().max(1e-300))
            .collect();
        Self::new(
            healthy.names.clone(),
            healthy.mean.clone(),
            scale,
            levels.to_vec(),
            points,
        )
    }

    /// Signatures from parts known to satisfy [`Signatures::new`]'s
    /// checks (a convex mix of checked signatures does).
    pub(crate) fn from_checked_parts(
        names: Vec<String>,
        healthy: Vec<f64>,
        scale: Vec<f64>,
        levels: Vec<f64>,
        points: [Vec<Vec<f64>>; 4],
    ) -> Self {
        Self {
            names,
            healthy,
            scale,
            levels,
            points,
        }
    }

    /// Indicator names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Healthy mean vector (100 % remaining).
    pub fn healthy(&self) -> &[f64] {
        &self.healthy
    }

    /// Noise scale of each indicator.
    pub fn scale(&self) -> &[f64] {
        &self.scale
    }

    /// Remaining-damping levels of the points, descending.
    pub fn levels(&self) -> &[f64] {
        &self.levels
    }

    /// `points()[corner][level]`, corners in `Corner::ALL` order.
    pub fn points(&self) -> &[Vec<Vec<f64>>; 4] {
        &self.points
    }

    /// Isolates from a series after an event (an alarm, a known onset):
    /// the mean of the rows from `event_s` plus the detector's settle time
    /// on, so every window averaged lies after the event. `None` when the
    /// series ends before that.
    pub fn isolate_after(
        &self,
        series: &IndicatorSeries,
        event_s: f64,
    ) -> Result<Option<IsolationAfter>, DetectError> {
        let from_s = event_s + series.timing.settle_s();
        let (observed, rows) = series.mean_between(from_s, f64::INFINITY);
        if rows == 0 {
            return Ok(None);
        }
        Ok(Some(IsolationAfter {
            isolation: self.isolate(&observed)?,
            from_s,
            rows,
        }))
    }

    /// Isolates the corner and estimates its remaining damping from an
    /// observed mean indicator vector.
    pub fn isolate(&self, observed: &[f64]) -> Result<Isolation, DetectError> {
        let obs = self.scaled_observation(observed)?;
        let mut distances = [f64::INFINITY; 4];
        let mut remaining = [1.0; 4];
        for c in 0..Corner::ALL.len() {
            (distances[c], remaining[c]) = closest_on_curve(&obs, &self.scaled_curve(c));
        }
        let mut order = [0usize, 1, 2, 3];
        order.sort_by(|&i, &j| distances[i].total_cmp(&distances[j]));
        Ok(Isolation {
            corner: Corner::ALL[order[0]],
            remaining: remaining[order[0]],
            distance: distances[order[0]],
            runner_up_distance: distances[order[1]],
            distances,
        })
    }

    /// `observed` in the scaled units the curves are in. Errors: another
    /// size than the signatures.
    fn scaled_observation(&self, observed: &[f64]) -> Result<Vec<f64>, DetectError> {
        if observed.len() != self.names.len() {
            return Err(DetectError::Indicators {
                what: format!(
                    "observed vector has {} values, signatures {}",
                    observed.len(),
                    self.names.len()
                ),
            });
        }
        Ok(self.scaled(observed))
    }

    fn scaled(&self, v: &[f64]) -> Vec<f64> {
        v.iter().zip(&self.scale).map(|(x, s)| x / s).collect()
    }

    /// Corner `c`'s curve in scaled units: (remaining damping, point),
    /// healthy first, then each level.
    fn scaled_curve(&self, c: usize) -> Vec<(f64, Vec<f64>)> {
        let mut curve = vec![(1.0, self.scaled(&self.healthy))];
        curve.extend(
            self.levels
                .iter()
                .zip(&self.points[c])
                .map(|(l, p)| (*l, self.scaled(p))),
        );
        curve
    }
}

/// The point of a piecewise-linear `curve` closest to `obs`: its distance
/// and its remaining damping.
fn closest_on_curve(obs: &[f64], curve: &[(f64, Vec<f64>)]) -> (f64, f64) {
    let mut best = (f64::INFINITY, 1.0);
    for seg in curve.windows(2) {
        let ((la, a), (lb, b)) = (&seg[0], &seg[1]);
        let (t, d) = closest_on_segment(obs, a, b);
        if d < best.0 {
            best = (d, la + t * (lb - la));
        }
    }
    best
}

/// χ² quantile of one degree of freedom at 0.95: the half-width, in
/// squared standard errors, of [`Signatures::remaining_interval`].
const CHI2_1_95: f64 = 3.841_458_820_694_124;

/// Steps of the remaining-damping grid [`Signatures::remaining_interval`]
/// scans.
const INTERVAL_STEPS: usize = 200;

impl Signatures {
    /// The remaining damping of `corner` consistent with `observed`, the
    /// mean of `blocks` independent windows: the levels on the corner's
    /// curve whose squared distance from the observation is within
    /// χ²₁(0.95) squared standard errors of the closest point's (a profile
    /// interval). The standard error of the mean is `1/√blocks` noise
    /// units, or, when the observation is farther from the curve than that
    /// noise explains, the misfit per indicator (`d²/(p − 1)` for `p`
    /// indicators): a signature that fits badly widens the interval
    /// instead of narrowing it. Within the signatures' levels (the curve
    /// ends at the lowest).
    ///
    /// ```
    /// use railfdi_detect::{Corner, Signatures};
    /// let sig = Signatures::new(
    ///     vec!["a".into(), "b".into()], vec![0.0, 0.0], vec![1.0, 1.0], vec![0.5, 0.0],
    ///     [0, 1, 2, 3].map(|c| vec![vec![2.0 * c as f64, 2.0], vec![4.0 * c as f64, 4.0]]),
    /// )?;
    /// // halfway to the 50 % point of the front-left curve (b rises 4 per unit of damping lost)
    /// let (lo, hi) = sig.remaining_interval(&[0.0, 1.0], Corner::FrontLeft, 100.0)?;
    /// assert!(lo < 0.75 && 0.75 < hi && hi - lo < 0.2);
    /// // more windows, a narrower interval
    /// let (lo2, hi2) = sig.remaining_interval(&[0.0, 1.0], Corner::FrontLeft, 10_000.0)?;
    /// assert!(hi2 - lo2 < 0.2 * (hi - lo));
    /// # Ok::<(), railfdi_detect::DetectError>(())
    /// ```
    pub fn remaining_interval(
        &self,
        observed: &[f64],
        corner: Corner,
        blocks: f64,
    ) -> Result<(f64, f64), DetectError> {
        let obs = self.scaled_observation(observed)?;
        if !(blocks.is_finite() && blocks > 0.0) {
            return Err(crate::error::field(
                "blocks",
                format!("the windows averaged must be finite and > 0, got {blocks}"),
            ));
        }
        let c = Corner::ALL
            .iter()
            .position(|x| *x == corner)
            .expect("ALL holds every corner");
        let curve = self.scaled_curve(c);
        let lowest = curve.last().map_or(1.0, |(l, _)| *l);
        // squared distance of the observation from the curve's point at r
        let d2_at = |r: f64| -> f64 {
            let seg = curve
                .windows(2)
                .find(|w| r <= w[0].0 && r >= w[1].0)
                .unwrap_or(&curve[curve.len() - 2..]);
            let ((la, a), (lb, b)) = (&seg[0], &seg[1]);
            let t = if la > lb { (la - r) / (la - lb) } else { 0.0 };
            obs.iter()
                .zip(a.iter().zip(b))
                .map(|(o, (x, y))| {
                    let q = x + t * (y - x);
                    (o - q) * (o - q)
                })
                .sum()
        };
        let (d_min, r_best) = closest_on_curve(&obs, &curve);
        let d2_min = d_min * d_min;
        let p = obs.len();
        let variance = if p > 1 {
            (1.0 / blocks).max(d2_min / (p - 1) as f64)
        } else {
            1.0 / blocks
        };
        let limit = d2_min + CHI2_1_95 * variance;
        let (mut lo, mut hi) = (r_best, r_best);
        for k in 0..=INTERVAL_STEPS {
            let r = lowest + (1.0 - lowest) * k as f64 / INTERVAL_STEPS as f64;
            if d2_at(r) <= limit {
                lo = lo.min(r);
                hi = hi.max(r);
            }
        }
        Ok((lo, hi))
    }
}

/// An isolation from a series, with the rows it averaged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsolationAfter {
    /// The isolation.
    pub isolation: Isolation,
    /// Start of the averaged rows, s.
    pub from_s: f64,
    /// Rows averaged.
    pub rows: usize,
}

/// Parameter `t ∈ [0, 1]` of the point of segment `ab` closest to `p`, and
/// the distance.
fn closest_on_segment(p: &[f64], a: &[f64], b: &[f64]) -> (f64, f64) {
    let (mut ab2, mut apab) = (0.0, 0.0);
    for i in 0..p.len() {
        let ab = b[i] - a[i];
        ab2 += ab * ab;
        apab += (p[i] - a[i]) * ab;
    }
    let t = if ab2 > 0.0 {
        (apab / ab2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d2: f64 = (0..p.len())
        .map(|i| {
            let q = a[i] + t * (b[i] - a[i]);
            (p[i] - q) * (p[i] - q)
        })
        .sum();
    (t, d2.sqrt())
}

/// Thesis Tables 4.3/4.4, on the change of the nine CCF coefficients (order
/// of [`crate::builtin::CcfCoefficientDetector`]) against the healthy
/// baseline: a front-side fault drives `C_BP(0)` negative, a rear-side
/// fault positive; then `C_BR(+T)` (front) or `C_BR(−T)` (rear) negative
/// means left, positive right (with `C_PR` of the opposite sign at the same
/// lag). `None` if the signs disagree.
pub fn thesis_ccf_rule(change: &[f64; 9]) -> Option<Corner> {
    let bp0 = change[1];
    let (br, pr) = if bp0 < 0.0 {
        (change[5], change[8])
    } else {
        (change[3], change[6])
    };
    let front = bp0 < 0.0;
    match (front, br < 0.0, pr > 0.0) {
        (true, true, true) => Some(Corner::FrontLeft),
        (true, false, false) => Some(Corner::FrontRight),
        // rear: BR(−T) and PR(−T) share their sign (Table 4.4)
        (false, true, false) => Some(Corner::RearLeft),
        (false, false, true) => Some(Corner::RearRight),
        _ => None,
    }
}

/// The thesis's relative-variance rule: the faulty corner is the one with
/// the lowest relative variance (`rv` in `Corner::ALL` order).
pub fn lowest_rv_rule(rv: &[f64; 4]) -> Corner {
    let mut best = 0;
    for i in 1..4 {
        if rv[i] < rv[best] {
            best = i;
        }
    }
    Corner::ALL[best]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two indicators; each corner's curve a straight line from the healthy
    /// origin along its own direction, the change proportional to the lost
    /// damping (2 units at 0 % remaining), scales 1 and 0.5.
    fn signatures() -> Signatures {
        let dir = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
        let levels = vec![0.75, 0.5, 0.25, 0.0];
        let points = std::array::from_fn(|c| {
            levels
                .iter()
                .map(|l| dir[c].iter().map(|d| 2.0 * d * (1.0 - l)).collect())
                .collect()
        });
        Signatures::new(
            vec!["a".into(), "b".into()],
            vec![0.0, 0.0],
            vec![1.0, 0.5],
            levels,
            points,
        )
        .expect("valid")
    }

    #[test]
    fn halfway_between_two_levels_is_their_midpoint() {
        let s = signatures();
        // FR's 50 % point is (0, 1), its 25 % point (0, 1.5)
        let iso = s.isolate(&[0.0, 1.25]).expect("isolates");
        assert_eq!(iso.corner, Corner::FrontRight);
        assert!((iso.remaining - 0.375).abs() < 1e-12, "{}", iso.remaining);
        assert!(iso.distance.abs() < 1e-12);
        // RL's curve at its 75 % point, 0.2 off the curve in scaled units
        // (0.1 in the second indicator, whose scale is 0.5)
        let iso = s.isolate(&[-0.5, 0.1]).expect("isolates");
        assert_eq!(iso.corner, Corner::RearLeft);
        assert!((iso.remaining - 0.75).abs() < 1e-12, "{}", iso.remaining);
        assert!((iso.distance - 0.2).abs() < 1e-12, "{}", iso.distance);
        // the other curves: FL's and RR's nearest point is the healthy
        // origin, FR's (0, 0.2) on its line
        let off = (0.5f64.powi(2) + 0.2f64.powi(2)).sqrt();
        for (got, want) in iso.distances.iter().zip([off, 0.5, 0.2, off]) {
            assert!((got - want).abs() < 1e-12, "{:?}", iso.distances);
        }
        assert!((iso.runner_up_distance - 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_healthy_point_and_beyond_the_last_level_clamp() {
        let s = signatures();
        let iso = s.isolate(&[0.0, 0.0]).expect("isolates");
        assert_eq!(iso.remaining, 1.0);
        assert_eq!(iso.distance, 0.0);
        // twice as far as the 0 % point: clamped at 0 %, distance from it
        let iso = s.isolate(&[0.0, -4.0]).expect("isolates");
        assert_eq!(iso.corner, Corner::RearRight);
        assert_eq!(iso.remaining, 0.0);
        assert!((iso.distance - 4.0).abs() < 1e-12, "{}", iso.distance);
        assert!(iso.runner_up_distance > iso.distance);
    }

    #[test]
    fn mismatched_or_unchecked_parts_are_refused_by_name() {
        let s = signatures();
        assert!(matches!(
            s.isolate(&[0.0]),
            Err(DetectError::Indicators { .. })
        ));
        let pts = || std::array::from_fn(|_| vec![vec![0.0, 0.0]]);
        let named = |r: Result<Signatures, DetectError>| match r {
            Err(DetectError::Field { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let names = || vec!["a".to_string(), "b".to_string()];
        assert_eq!(
            named(Signatures::new(
                names(),
                vec![0.0],
                vec![1.0, 1.0],
                vec![0.5],
                pts()
            )),
            "signatures.healthy"
        );
        assert_eq!(
            named(Signatures::new(
                names(),
                vec![0.0; 2],
                vec![1.0, 0.0],
                vec![0.5],
                pts()
            )),
            "signatures.scale[1]"
        );
        assert_eq!(
            named(Signatures::new(
                names(),
                vec![0.0; 2],
                vec![1.0; 2],
                vec![0.5, 0.5],
                pts()
            )),
            "signatures.levels"
        );
        assert_eq!(
            named(Signatures::new(
                names(),
                vec![f64::NAN, 0.0],
                vec![1.0; 2],
                vec![0.5],
                pts()
            )),
            "signatures.healthy[0]"
        );
        let mut bad = pts();
        bad[2][0] = vec![0.0, f64::INFINITY];
        assert_eq!(
            named(Signatures::new(
                names(),
                vec![0.0; 2],
                vec![1.0; 2],
                vec![0.5],
                bad
            )),
            "signatures.points[RL][0]"
        );
    }
}
