//! Fault signatures over speed: one set of [`Signatures`] per speed,
//! interpolated at the speeds the vehicle ran at.
//!
//! On steep track spectra the indicators' healthy and faulty levels move
//! with speed (the same track seen through the bogie's fixed modes is a
//! different input in time), so signatures simulated at one speed misplace
//! an observation made at another. A family holds signatures at a few
//! speeds; between two of them every value (healthy mean, noise scale,
//! each fault point) is interpolated linearly in speed, and outside the
//! range the nearest end is used.
//!
//! An observation is a mean over indicator rows at different speeds, so
//! its expected value is the mean of the signatures at each row's speed.
//! Interpolation is linear in the members, so that mean is the mix of the
//! members with each member's interpolation weight averaged over the rows
//! ([`SignatureFamily::isolate_after`]); for a steady speed it is the
//! signatures at that speed.
//!
//! ```
//! use railfdi_detect::{SignatureFamily, Signatures};
//! let at = |x: f64| {
//!     let p = |d: f64| vec![vec![x + d], vec![x + 2.0 * d]];
//!     Signatures::new(vec!["c".into()], vec![x], vec![1.0], vec![0.5, 0.0],
//!                     [p(1.0), p(-1.0), p(3.0), p(-3.0)])
//! };
//! let family = SignatureFamily::new(vec![30.0, 70.0], vec![at(0.0)?, at(4.0)?])?;
//! // halfway in speed, halfway in every value
//! assert_eq!(family.at(50.0).healthy(), &[2.0]);
//! assert_eq!(family.at(90.0).healthy(), &[4.0]);
//! # Ok::<(), railfdi_detect::DetectError>(())
//! ```

use crate::detector::IndicatorSeries;
use crate::error::{field, DetectError};
use crate::isolate::{Isolation, IsolationAfter, Signatures};
use crate::spread::SpreadShift;

/// Signatures at several speeds, checked to agree in indicators and levels.
#[derive(Debug, Clone, PartialEq)]
pub struct SignatureFamily {
    speeds_mps: Vec<f64>,
    members: Vec<Signatures>,
}

impl SignatureFamily {
    /// A family from signatures at strictly increasing, finite, positive
    /// speeds (m/s), one member per speed, every member with the same
    /// indicator names and levels.
    pub fn new(speeds_mps: Vec<f64>, members: Vec<Signatures>) -> Result<Self, DetectError> {
        if members.is_empty() || members.len() != speeds_mps.len() {
            return Err(field(
                "signature family",
                format!(
                    "{} speeds and {} sets of signatures; need one set per speed, at least one",
                    speeds_mps.len(),
                    members.len()
                ),
            ));
        }
        if let Some(v) = speeds_mps.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(field(
                "signature family speeds",
                format!("{v} m/s; each must be finite and > 0"),
            ));
        }
        if let Some(w) = speeds_mps.windows(2).find(|w| w[1] <= w[0]) {
            return Err(field(
                "signature family speeds",
                format!("{} m/s after {} m/s; they must increase", w[1], w[0]),
            ));
        }
        let first = &members[0];
        for (v, m) in speeds_mps.iter().zip(&members).skip(1) {
            if m.names() != first.names() || m.levels() != first.levels() {
                return Err(field(
                    "signature family",
                    format!(
                        "the signatures at {v} m/s have other indicators or levels than those at {} m/s",
                        speeds_mps[0]
                    ),
                ));
            }
        }
        Ok(Self {
            speeds_mps,
            members,
        })
    }

    /// A family of one, at no particular speed.
    pub(crate) fn of_one(signatures: Signatures) -> Self {
        Self {
            speeds_mps: vec![1.0],
            members: vec![signatures],
        }
    }

    /// A family of one: the same signatures at every speed.
    pub fn single(signatures: Signatures, speed_mps: f64) -> Result<Self, DetectError> {
        Self::new(vec![speed_mps], vec![signatures])
    }

    /// Speeds of the members, m/s, increasing.
    pub fn speeds_mps(&self) -> &[f64] {
        &self.speeds_mps
    }

    /// The members, in speed order.
    pub fn members(&self) -> &[Signatures] {
        &self.members
    }

    /// Adds `gain` times the interpolation weights at `speed_mps` to
    /// `weights` (one per member): the two neighbours share it linearly,
    /// the nearest end takes all of it outside the range (and a non-finite
    /// speed, which no built-in detector produces, goes to the first).
    pub fn add_weights(&self, speed_mps: f64, gain: f64, weights: &mut [f64]) {
        let v = &self.speeds_mps;
        let last = v.len() - 1;
        // at or below the first speed, or NaN
        if speed_mps.partial_cmp(&v[0]) != Some(std::cmp::Ordering::Greater) {
            weights[0] += gain;
            return;
        }
        if speed_mps >= v[last] {
            weights[last] += gain;
            return;
        }
        // v[0] < speed < v[last]: the segment that holds it
        let k = v.partition_point(|x| *x <= speed_mps) - 1;
        let t = (speed_mps - v[k]) / (v[k + 1] - v[k]);
        weights[k] += gain * (1.0 - t);
        weights[k + 1] += gain * t;
    }

    /// The members mixed with `weights` (one per member, >= 0, summing to
    /// 1): every value the weighted sum of the members'.
    fn mixed(&self, weights: &[f64]) -> Signatures {
        let mix = |get: &dyn Fn(&Signatures) -> &[f64]| -> Vec<f64> {
            let mut out = vec![0.0; get(&self.members[0]).len()];
            for (m, w) in self.members.iter().zip(weights) {
                if *w != 0.0 {
                    for (o, x) in out.iter_mut().zip(get(m)) {
                        *o += w * x;
                    }
                }
            }
            out
        };
        let first = &self.members[0];
        let points = std::array::from_fn(|c| {
            (0..first.levels().len())
                .map(|l| mix(&|m: &Signatures| &m.points()[c][l]))
                .collect()
        });
        Signatures::from_checked_parts(
            first.names().to_vec(),
            mix(&|m: &Signatures| m.healthy()),
            mix(&|m: &Signatures| m.scale()),
            first.levels().to_vec(),
            points,
        )
    }

    /// The signatures at one speed.
    pub fn at(&self, speed_mps: f64) -> Signatures {
        let mut w = vec![0.0; self.members.len()];
        self.add_weights(speed_mps, 1.0, &mut w);
        self.mixed(&w)
    }

    /// The signatures the rows of `series` from `from_s` to `to_s` call
    /// for: the members mixed with their interpolation weights averaged
    /// over those rows (what a mean of those rows is to be compared
    /// with). `None` when no row lies there.
    pub fn over_rows(
        &self,
        series: &IndicatorSeries,
        from_s: f64,
        to_s: f64,
    ) -> Option<Signatures> {
        let mut weights = self.row_weights();
        for r in 0..series.len() {
            let t = series.time_s(r);
            if t >= from_s && t < to_s {
                weights.add(series.speed_mps[r]);
            }
        }
        weights.signatures()
    }

    /// An empty gathering of rows' interpolation weights, to which rows
    /// are added one at a time: [`SignatureFamily::over_rows`] for rows
    /// that are never held.
    pub fn row_weights(&self) -> RowWeights<'_> {
        RowWeights {
            family: self,
            weights: vec![0.0; self.members.len()],
            rows: 0,
        }
    }

    /// The members mixed with `weights` (one per member, each >= 0, with
    /// a positive sum; normalised here), as rows whose interpolation
    /// weights summed to them call for ([`SignatureFamily::add_weights`]).
    pub fn weighted(&self, weights: &[f64]) -> Result<Signatures, DetectError> {
        let total: f64 = weights.iter().sum();
        if weights.len() != self.members.len()
            || weights.iter().any(|w| !(*w >= 0.0 && w.is_finite()))
            || total <= 0.0
        {
            return Err(field(
                "signature family weights",
                format!(
                    "{weights:?}; need {} finite weights >= 0 with a positive sum",
                    self.members.len()
                ),
            ));
        }
        let w: Vec<f64> = weights.iter().map(|x| x / total).collect();
        Ok(self.mixed(&w))
    }

    /// Every member shifted by `shift` ([`SpreadShift::apply`]): a
    /// vehicle's own family. Errors: a shift of another size.
    pub fn shifted(&self, shift: &SpreadShift) -> Result<Self, DetectError> {
        Ok(Self {
            speeds_mps: self.speeds_mps.clone(),
            members: self
                .members
                .iter()
                .map(|m| shift.apply(m))
                .collect::<Result<_, _>>()?,
        })
    }

    /// [`Signatures::isolate_after`] against the signatures the rows'
    /// speeds call for: the members mixed with their interpolation weights
    /// averaged over the rows averaged.
    pub fn isolate_after(
        &self,
        series: &IndicatorSeries,
        event_s: f64,
    ) -> Result<Option<IsolationAfter>, DetectError> {
        let from_s = event_s + series.timing.settle_s();
        match self.over_rows(series, from_s, f64::INFINITY) {
            Some(signatures) => signatures.isolate_after(series, event_s),
            None => Ok(None),
        }
    }

    /// Isolates a mean indicator vector whose rows' interpolation weights
    /// summed to `weights` ([`SignatureFamily::add_weights`] once per row;
    /// normalised here): the streaming form of
    /// [`SignatureFamily::isolate_after`].
    pub fn isolate_weighted(
        &self,
        observed: &[f64],
        weights: &[f64],
    ) -> Result<Isolation, DetectError> {
        self.weighted(weights)?.isolate(observed)
    }
}

/// The interpolation weights the speeds of rows put on a family's members,
/// gathered row by row ([`SignatureFamily::row_weights`]): the same bits
/// as [`SignatureFamily::over_rows`] over the same rows in the same order.
///
/// ```
/// use railfdi_detect::{SignatureFamily, Signatures};
/// let at = |x: f64| {
///     let p = |d: f64| vec![vec![x + d], vec![x + 2.0 * d]];
///     Signatures::new(vec!["c".into()], vec![x], vec![1.0], vec![0.5, 0.0],
///                     [p(1.0), p(-1.0), p(3.0), p(-3.0)])
/// };
/// let family = SignatureFamily::new(vec![30.0, 70.0], vec![at(0.0)?, at(4.0)?])?;
/// let mut weights = family.row_weights();
/// assert!(weights.clone().signatures().is_none());
/// // one row at 30 m/s and one at 70: the members' mean
/// weights.add(30.0);
/// weights.add(70.0);
/// assert_eq!(weights.rows(), 2);
/// assert_eq!(weights.signatures().map(|s| s.healthy().to_vec()), Some(vec![2.0]));
/// # Ok::<(), railfdi_detect::DetectError>(())
/// ```
#[derive(Debug, Clone)]
pub struct RowWeights<'a> {
    family: &'a SignatureFamily,
    weights: Vec<f64>,
    rows: usize,
}

impl RowWeights<'_> {
    /// Adds a row at `speed_mps`.
    #[inline]
    pub fn add(&mut self, speed_mps: f64) {
        self.family.add_weights(speed_mps, 1.0, &mut self.weights);
        self.rows += 1;
    }

    /// Rows added.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The members mixed with the weights averaged over the rows; `None`
    /// without a row.
    pub fn signatures(mut self) -> Option<Signatures> {
        if self.rows == 0 {
            return None;
        }
        let rows = self.rows as f64;
        self.weights.iter_mut().for_each(|w| *w /= rows);
        Some(self.family.mixed(&self.weights))
    }
}

/// How many indicator rows ran at each speed, in bins of
/// [`SpeedHistogram::BIN_MPS`]: what a calibration keeps of its rows'
/// speeds to weigh a family's members as those rows call for, without
/// holding the rows.
///
/// ```
/// use railfdi_detect::SpeedHistogram;
/// let mut h = SpeedHistogram::default();
/// [30.0, 30.04, 49.96].iter().for_each(|v| h.push(*v));
/// assert_eq!(h.rows(), 3);
/// assert_eq!(h.range_mps(), Some((30.0, 50.0)));
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpeedHistogram {
    counts: Vec<u64>,
}

impl SpeedHistogram {
    /// Width of a bin, m/s.
    pub const BIN_MPS: f64 = 0.1;

    /// A row at `speed_mps` (finite and >= 0: detectors give rows only at
    /// speeds above their minimum; others are not counted).
    pub fn push(&mut self, speed_mps: f64) {
        if !(speed_mps.is_finite() && speed_mps >= 0.0) {
            return;
        }
        let bin = (speed_mps / Self::BIN_MPS).round() as usize;
        if bin >= self.counts.len() {
            self.counts.resize(bin + 1, 0);
        }
        self.counts[bin] += 1;
    }

    /// Rows counted.
    pub fn rows(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The centres of the lowest and highest bins with a row, m/s.
    pub fn range_mps(&self) -> Option<(f64, f64)> {
        let lo = self.counts.iter().position(|n| *n > 0)?;
        let hi = self.counts.iter().rposition(|n| *n > 0)?;
        Some((lo as f64 * Self::BIN_MPS, hi as f64 * Self::BIN_MPS))
    }

    /// The interpolation weights of `family`'s members summed over the
    /// rows (at their bins' speeds).
    pub fn weights(&self, family: &SignatureFamily) -> Vec<f64> {
        let mut w = vec![0.0; family.members().len()];
        for (bin, n) in self.counts.iter().enumerate() {
            if *n > 0 {
                family.add_weights(bin as f64 * Self::BIN_MPS, *n as f64, &mut w);
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn member(x: f64) -> Signatures {
        let p = |d: f64| vec![vec![x + d, -x], vec![x + 2.0 * d, -x]];
        Signatures::new(
            vec!["a".into(), "b".into()],
            vec![x, -x],
            vec![1.0 + x, 1.0],
            vec![0.5, 0.0],
            [p(1.0), p(-1.0), p(3.0), p(-3.0)],
        )
        .expect("valid")
    }

    /// Members at 20, 40 and 80 m/s.
    fn three_members() -> SignatureFamily {
        SignatureFamily::new(
            vec![20.0, 40.0, 80.0],
            vec![member(0.0), member(2.0), member(10.0)],
        )
        .expect("valid")
    }

    #[test]
    fn interpolation_is_linear_between_members_and_clamped_outside() {
        let f = three_members();
        assert_eq!(f.at(20.0), member(0.0));
        assert_eq!(f.at(40.0), member(2.0));
        assert_eq!(f.at(10.0), member(0.0));
        assert_eq!(f.at(200.0), member(10.0));
        // 30 m/s: halfway between 0 and 2; 70 m/s: three quarters of 2 -> 10
        assert_eq!(f.at(30.0), member(1.0));
        assert_eq!(f.at(70.0), member(8.0));
        let mut w = vec![0.0; 3];
        f.add_weights(70.0, 2.0, &mut w);
        assert_eq!(w, vec![0.0, 0.5, 1.5]);
    }

    #[test]
    fn weights_gathered_row_by_row_are_over_rows_bit_for_bit() {
        let f = three_members();
        let mut series = IndicatorSeries::new(
            vec!["a".into(), "b".into()],
            crate::Timing {
                sample_rate_hz: 100.0,
                window_s: 0.1,
            },
        );
        // speeds inside, between, outside and on the members'
        let speeds = [33.3, 17.0, 40.0, 61.7, 95.0, 79.99, 20.0, 52.1];
        for (r, v) in speeds.iter().enumerate() {
            series.push_row(3 * r, *v, &[r as f64, -(r as f64)]);
        }
        let (from_s, to_s) = (0.05, 0.17);
        let mut weights = f.row_weights();
        for r in 0..series.len() {
            let t = series.time_s(r);
            if t >= from_s && t < to_s {
                weights.add(series.speed_mps[r]);
            }
        }
        assert_eq!(weights.rows(), 4);
        let by_rows = weights.signatures().expect("rows");
        assert_eq!(Some(&by_rows), f.over_rows(&series, from_s, to_s).as_ref());
        assert_ne!(by_rows, f.at(speeds[2]), "the mix of several speeds");
    }

    #[test]
    fn rows_at_two_speeds_are_isolated_against_the_mix_of_their_signatures() {
        use crate::config::Timing;
        let f =
            SignatureFamily::new(vec![20.0, 60.0], vec![member(0.0), member(4.0)]).expect("valid");
        let timing = Timing {
            sample_rate_hz: 10.0,
            window_s: 1.0,
        };
        let mut series = IndicatorSeries::new(vec!["a".into(), "b".into()], timing);
        // before the event: ignored; after it, 30 rows at 20 m/s and 10 at
        // 60 m/s, each the FR point at 50 % of its own speed's signatures
        for k in 0..10 {
            series.push_row(k, 40.0, &[100.0, 100.0]);
        }
        for k in 0..40 {
            let (v, x) = if k < 30 { (20.0, 0.0) } else { (60.0, 4.0) };
            series.push_row(30 + k, v, &[x - 1.0, -x]);
        }
        let after = f
            .isolate_after(&series, 1.8)
            .expect("isolates")
            .expect("rows after the event");
        assert_eq!(after.rows, 40);
        assert_eq!(after.isolation.corner, railfdi_core::Corner::FrontRight);
        assert!((after.isolation.remaining - 0.5).abs() < 1e-12);
        assert!(after.isolation.distance < 1e-12);
        // the same rows against the middle speed's signatures alone miss
        let middle = f
            .at(40.0)
            .isolate_after(&series, 1.8)
            .expect("isolates")
            .expect("rows");
        assert!(middle.isolation.distance > 0.1);
    }

    #[test]
    fn a_family_of_one_is_its_member_everywhere() {
        let f = SignatureFamily::single(member(3.0), 50.0).expect("valid");
        for v in [1.0, 50.0, 99.0] {
            assert_eq!(f.at(v), member(3.0));
        }
    }

    #[test]
    fn mismatched_members_and_bad_speeds_are_refused() {
        let named = |e: DetectError, what: &str| {
            let t = e.to_string();
            assert!(t.contains(what), "{t}");
        };
        named(
            SignatureFamily::new(vec![], vec![]).expect_err("empty"),
            "at least one",
        );
        named(
            SignatureFamily::new(vec![30.0, 30.0], vec![member(0.0), member(1.0)])
                .expect_err("not increasing"),
            "must increase",
        );
        named(
            SignatureFamily::new(vec![f64::NAN], vec![member(0.0)]).expect_err("NaN"),
            "finite",
        );
        let other = Signatures::new(
            vec!["a".into(), "b".into()],
            vec![0.0, 0.0],
            vec![1.0, 1.0],
            vec![0.25],
            std::array::from_fn(|_| vec![vec![1.0, 1.0]]),
        )
        .expect("valid");
        named(
            SignatureFamily::new(vec![30.0, 50.0], vec![member(0.0), other]).expect_err("levels"),
            "other indicators or levels",
        );
    }
}
