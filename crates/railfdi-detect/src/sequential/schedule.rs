//! The healthy indicator vector's mean and covariance as functions of
//! speed: binned, linearly interpolated between bin centres, refused
//! outside the calibrated range.

use crate::error::{field, DetectError};

/// How a [`SpeedSchedule`] is binned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduleConfig {
    /// Width of the speed bins, m/s (> 0).
    pub bin_width_mps: f64,
    /// Fewest blocks a bin holds; a thinner bin is merged with its
    /// neighbour (>= 2).
    pub min_blocks_per_bin: usize,
    /// How far beyond the slowest and fastest calibration block a speed
    /// still counts as calibrated, m/s (>= 0).
    pub margin_mps: f64,
}

impl Default for ScheduleConfig {
    /// 5 m/s bins of at least 30 blocks (a minute of 2 s blocks), 2 m/s
    /// margin.
    fn default() -> Self {
        Self {
            bin_width_mps: 5.0,
            min_blocks_per_bin: 30,
            margin_mps: 2.0,
        }
    }
}

impl ScheduleConfig {
    pub(crate) fn validate(&self) -> Result<(), DetectError> {
        if !(self.bin_width_mps.is_finite() && self.bin_width_mps > 0.0) {
            return Err(field(
                "schedule.bin_width_mps",
                format!("must be finite and > 0, got {}", self.bin_width_mps),
            ));
        }
        if self.min_blocks_per_bin < 2 {
            return Err(field(
                "schedule.min_blocks_per_bin",
                format!("must be >= 2, got {}", self.min_blocks_per_bin),
            ));
        }
        if !(self.margin_mps.is_finite() && self.margin_mps >= 0.0) {
            return Err(field(
                "schedule.margin_mps",
                format!("must be finite and >= 0, got {}", self.margin_mps),
            ));
        }
        Ok(())
    }
}

/// Healthy mean and covariance of the blocks of one speed bin.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedBin {
    /// Where the bin's mean is estimated, m/s: the mean speed of its
    /// blocks; a schedule's first and last bin may instead be an end knot
    /// at its slowest or fastest block, sharing the covariance (and
    /// blocks) of the bin next to it.
    pub centre_mps: f64,
    /// Blocks it was estimated from.
    pub blocks: usize,
    /// Healthy mean of each indicator.
    pub mean: Vec<f64>,
    /// Covariance, row-major `p × p` (after shrinkage).
    pub cov: Vec<f64>,
    /// Whether the bin is predicted ([`SpeedSchedule::predict`]) rather
    /// than estimated from recorded blocks; `blocks` is then the number
    /// whose mean has the prediction's sampling error.
    pub predicted: bool,
}

/// Healthy mean and covariance of an indicator vector over speed.
///
/// Estimated from non-overlapping blocks (one indicator row per detector
/// window) of healthy running: blocks are binned by speed
/// ([`ScheduleConfig::bin_width_mps`]); a bin with fewer than
/// [`ScheduleConfig::min_blocks_per_bin`] blocks is merged with its
/// neighbour. Each bin's mean is a local linear regression on speed at
/// its centre (a triangular kernel two bin widths each side), so a mean
/// that moves with speed is followed rather than averaged over the bin.
/// Its covariance is the bin's
/// sample covariance shrunk towards the pooled within-bin covariance with
/// the weight of `p + 2` blocks, and the pooled covariance itself is
/// shrunk towards its diagonal with the Schäfer–Strimmer intensity (the
/// estimated sampling variance of the correlations over their squares;
/// the nine CCF coefficients are strongly correlated, so a sample
/// covariance of a few dozen blocks would be near singular). Between bin
/// centres mean and covariance are interpolated linearly (a mix of
/// positive definite matrices stays positive definite). Beyond the end
/// centres the mean has a knot at the slowest and at the fastest
/// calibration block (local linear regression there too, which is
/// unbiased for a linear trend at a boundary; the covariance of the end
/// bin), so over the calibrated range the mean is interpolated, never
/// extrapolated; within the margin beyond it the mean follows the end
/// knots' slope and the covariance holds. A speed more than
/// [`ScheduleConfig::margin_mps`] outside the calibrated range is refused
/// ([`SpeedSchedule::covers`]): a monitor reports it and does not use the
/// block.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedSchedule {
    names: Vec<String>,
    bins: Vec<SpeedBin>,
    lowest_mps: f64,
    highest_mps: f64,
    margin_mps: f64,
    predicted_mps: Option<(f64, f64)>,
}

/// Blocks of healthy running: speed and indicator vector of each.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Blocks {
    /// Speed of each block, m/s.
    pub speed_mps: Vec<f64>,
    /// Indicator vectors, row-major.
    pub values: Vec<f64>,
}

impl Blocks {
    /// Number of blocks of vectors of `p` indicators.
    pub fn len(&self, p: usize) -> usize {
        self.values.len().checked_div(p).unwrap_or(0)
    }

    /// Block `k` of vectors of `p` indicators.
    pub fn row(&self, k: usize, p: usize) -> &[f64] {
        &self.values[k * p..(k + 1) * p]
    }

    fn subset(&self, keep: impl Fn(usize) -> bool, p: usize) -> Blocks {
        let mut out = Blocks::default();
        for k in 0..self.speed_mps.len() {
            if keep(k) {
                out.speed_mps.push(self.speed_mps[k]);
                out.values.extend_from_slice(self.row(k, p));
            }
        }
        out
    }

    /// Deals the blocks into `folds` folds in turn (block `k` to fold
    /// `k mod folds`, so every fold spans the whole record and its speeds);
    /// returns all but fold `fold`, and that fold.
    pub(crate) fn split_fold(&self, fold: usize, folds: usize, p: usize) -> (Blocks, Blocks) {
        (
            self.subset(|k| k % folds != fold, p),
            self.subset(|k| k % folds == fold, p),
        )
    }
}

impl SpeedSchedule {
    /// Fits the schedule to healthy blocks of the indicators `names`.
    pub fn fit(
        names: &[String],
        blocks: &Blocks,
        config: &ScheduleConfig,
    ) -> Result<Self, DetectError> {
        config.validate()?;
        let p = names.len();
        if p == 0 {
            return Err(field("schedule.names", "no indicators"));
        }
        let n = blocks.speed_mps.len();
        if blocks.values.len() != n * p {
            return Err(DetectError::Indicators {
                what: format!(
                    "{} values for {n} blocks of {p} indicators",
                    blocks.values.len()
                ),
            });
        }
        let need = config.min_blocks_per_bin.max(p + 2);
        if n < need {
            return Err(DetectError::Calibration {
                reason: format!(
                    "{n} blocks of healthy running; a speed schedule of {p} indicators needs at least {need}"
                ),
            });
        }
        if let Some(k) = (0..n).find(|&k| {
            !blocks.speed_mps[k].is_finite() || blocks.row(k, p).iter().any(|v| !v.is_finite())
        }) {
            return Err(DetectError::Calibration {
                reason: format!("block {k} has a non-finite speed or indicator"),
            });
        }
        let groups = bin_groups(&blocks.speed_mps, config, need);
        // the mean at each bin's centre by local linear regression (a
        // triangular kernel two bins wide each side), so a mean that moves
        // with speed is followed within and between bins; residuals
        // against the interpolated mean at each block's own speed
        let lowest = blocks
            .speed_mps
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let highest = blocks
            .speed_mps
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let half_width = 2.0 * config.bin_width_mps;
        // knots of the mean: each bin's centre (its blocks' mean speed),
        // and the slowest and fastest block beyond the end centres
        // (local linear regression is unbiased for a linear trend at a
        // boundary too), so over the calibrated range the mean is
        // interpolated, not extrapolated along the end pair's slope: a
        // vehicle that holds its top or bottom speed, where a recording
        // has few blocks, would otherwise meet a mean off by the
        // curvature over half a bin or more.
        // An end knot lies at least half a bin beyond the end centre (a
        // knot closer gives the end pair a slope of noise, which the
        // margin beyond the range would extrapolate) and needs as many
        // blocks within the kernel as the estimate does anywhere.
        let end_gap = 0.5 * config.bin_width_mps;
        let mut knots: Vec<(f64, Vec<f64>)> = Vec::with_capacity(groups.len() + 2);
        let mut knot_bin: Vec<usize> = Vec::with_capacity(groups.len() + 2);
        for (i, g) in groups.iter().enumerate() {
            let centre = g.iter().map(|&k| blocks.speed_mps[k]).sum::<f64>() / g.len() as f64;
            let end = |c: f64| local_linear_mean(blocks, p, c, half_width, need).map(|m| (c, m));
            if i == 0 && lowest < centre - end_gap {
                if let Some(knot) = end(lowest) {
                    knots.push(knot);
                    knot_bin.push(0);
                }
            }
            let mean = local_linear_mean(blocks, p, centre, half_width, need)
                .unwrap_or_else(|| group_mean(blocks, p, g));
            knots.push((centre, mean));
            knot_bin.push(i);
            if i + 1 == groups.len() && highest > centre + end_gap {
                if let Some(knot) = end(highest) {
                    knots.push(knot);
                    knot_bin.push(i);
                }
            }
        }
        let (centres, means): (Vec<f64>, Vec<Vec<f64>>) = knots.into_iter().unzip();
        let mut residuals = vec![0.0; n * p];
        let mut mean_here = vec![0.0; p];
        for k in 0..n {
            interpolate_mean(&centres, &means, blocks.speed_mps[k], &mut mean_here);
            for i in 0..p {
                residuals[k * p + i] = blocks.row(k, p)[i] - mean_here[i];
            }
        }
        let pooled = shrunk_pooled_covariance(&residuals, n, p, n - groups.len());
        let prior = (p + 2) as f64;
        let covs: Vec<Vec<f64>> = groups
            .iter()
            .map(|g| {
                let mut cov = vec![0.0; p * p];
                for &k in g {
                    let r = &residuals[k * p..(k + 1) * p];
                    for i in 0..p {
                        for j in 0..p {
                            cov[i * p + j] += r[i] * r[j];
                        }
                    }
                }
                let dof = (g.len() - 1) as f64;
                for (c, q) in cov.iter_mut().zip(&pooled) {
                    *c = (*c + prior * q) / (dof + prior);
                }
                cov
            })
            .collect();
        let bins = centres
            .into_iter()
            .zip(means)
            .zip(knot_bin)
            .map(|((centre_mps, mean), g)| SpeedBin {
                centre_mps,
                blocks: groups[g].len(),
                mean,
                cov: covs[g].clone(),
                predicted: false,
            })
            .collect();
        Self::new(names.to_vec(), bins, lowest, highest, config.margin_mps)
    }

    /// A schedule from its parts, checked: names distinct and non-empty,
    /// bins ordered by centre, each mean and covariance of the right size
    /// and finite, each covariance symmetric positive definite, the range
    /// ordered.
    pub fn new(
        names: Vec<String>,
        bins: Vec<SpeedBin>,
        lowest_mps: f64,
        highest_mps: f64,
        margin_mps: f64,
    ) -> Result<Self, DetectError> {
        let p = names.len();
        if p == 0 {
            return Err(field("schedule.names", "no indicators"));
        }
        for (i, name) in names.iter().enumerate() {
            if name.is_empty() || names[..i].contains(name) {
                return Err(field(
                    format!("schedule.names[{i}]"),
                    format!("`{name}` is empty or repeated"),
                ));
            }
        }
        if bins.is_empty() {
            return Err(field("schedule.bins", "no speed bin"));
        }
        for (b, bin) in bins.iter().enumerate() {
            let at = |what: &str| format!("schedule.bins[{b}].{what}");
            if !bin.centre_mps.is_finite() || (b > 0 && bin.centre_mps <= bins[b - 1].centre_mps) {
                return Err(field(
                    at("centre_mps"),
                    format!(
                        "{} must be finite and above the previous bin's",
                        bin.centre_mps
                    ),
                ));
            }
            if bin.mean.len() != p || bin.mean.iter().any(|v| !v.is_finite()) {
                return Err(field(at("mean"), format!("need {p} finite values")));
            }
            if bin.cov.len() != p * p || bin.cov.iter().any(|v| !v.is_finite()) {
                return Err(field(at("cov"), format!("need {} finite values", p * p)));
            }
            let symmetric = (0..p).all(|i| {
                (0..i).all(|j| {
                    let (a, c) = (bin.cov[i * p + j], bin.cov[j * p + i]);
                    (a - c).abs() <= 1e-9 * (a.abs() + c.abs()) + f64::MIN_POSITIVE
                })
            });
            let mut l = vec![0.0; p * p];
            if !symmetric || !cholesky(&bin.cov, p, &mut l) {
                return Err(field(at("cov"), "not symmetric positive definite"));
            }
        }
        if !(lowest_mps.is_finite() && highest_mps.is_finite() && lowest_mps <= highest_mps) {
            return Err(field(
                "schedule.lowest_mps/highest_mps",
                format!("{lowest_mps}..{highest_mps} is not a speed range"),
            ));
        }
        if !(margin_mps.is_finite() && margin_mps >= 0.0) {
            return Err(field(
                "schedule.margin_mps",
                format!("must be finite and >= 0, got {margin_mps}"),
            ));
        }
        Ok(Self {
            names,
            bins,
            lowest_mps,
            highest_mps,
            margin_mps,
            predicted_mps: None,
        })
    }

    /// The schedule with predicted speeds `lowest_mps..=highest_mps`
    /// beyond its recorded range ([`SpeedSchedule::predicted_mps`]).
    /// Errors: a range that is not finite and ordered or does not hold the
    /// recorded one.
    pub fn with_predicted_range(
        mut self,
        lowest_mps: f64,
        highest_mps: f64,
    ) -> Result<Self, DetectError> {
        if !(lowest_mps.is_finite()
            && highest_mps.is_finite()
            && lowest_mps <= self.lowest_mps
            && highest_mps >= self.highest_mps)
        {
            return Err(field(
                "schedule.predicted_mps",
                format!(
                    "{lowest_mps}..{highest_mps} m/s must be finite and hold the recorded {}..{} m/s",
                    self.lowest_mps, self.highest_mps
                ),
            ));
        }
        self.predicted_mps = Some((lowest_mps, highest_mps));
        Ok(self)
    }

    /// The schedule extended over `lowest_mps..=highest_mps` by prediction
    /// from `simulated`, a schedule fitted on healthy running simulated at
    /// speeds that include the recorded ones. Each of `simulated`'s bins
    /// whose centre lies beyond this schedule's range and margin (and
    /// within the asked range) becomes a predicted bin, corrected by what
    /// the recording shows at the recorded end `e` nearer to it:
    ///
    /// * mean `μ_sim(v) + μ(e) − μ_sim(e)` (the model's error at the
    ///   recorded speed carried along);
    /// * covariance `A Σ_sim(v) Aᵀ` with `A = L(e) L_sim(e)⁻¹` (Cholesky
    ///   factors), which is this schedule's covariance at `e` where
    ///   `v = e` and changes with speed as the simulation's does;
    /// * blocks `1 / (1/n_sim(v) + 1/n_sim(e) + 1/n(e) + m(v))`, the
    ///   sampling error of that mean as if the three were independent,
    ///   and `m(v)`, the model's own error at `v` in units of the
    ///   covariance (`model_error`: `(speed, variance)` pairs, the nearest
    ///   speed's; none given: 0).
    ///
    /// The predicted range is the asked one within `simulated`'s range
    /// and margin. Errors: other indicators, an asked range that does not
    /// hold the recorded one, a covariance that cannot be factored.
    pub fn predict(
        &self,
        simulated: &SpeedSchedule,
        lowest_mps: f64,
        highest_mps: f64,
        model_error: &[(f64, f64)],
    ) -> Result<Self, DetectError> {
        if let Some((v, e)) = model_error
            .iter()
            .find(|(v, e)| !(v.is_finite() && e.is_finite() && *e >= 0.0))
        {
            return Err(field(
                "model_error",
                format!("{e} at {v} m/s: need finite speeds and variances >= 0"),
            ));
        }
        if simulated.names != self.names {
            return Err(DetectError::Indicators {
                what: format!(
                    "a simulated schedule of {:?}, the recorded one has {:?}",
                    simulated.names, self.names
                ),
            });
        }
        let p = self.names.len();
        let (sim_lo, sim_hi) = simulated.range_mps();
        let lo = lowest_mps.max(sim_lo - simulated.margin_mps);
        let hi = highest_mps.min(sim_hi + simulated.margin_mps);
        let (rec_lo, rec_hi) = (
            self.lowest_mps - self.margin_mps,
            self.highest_mps + self.margin_mps,
        );
        let mut below = Vec::new();
        let mut above = Vec::new();
        let (mut m_rec, mut c_rec) = (vec![0.0; p], vec![0.0; p * p]);
        let (mut m_sim, mut c_sim) = (vec![0.0; p], vec![0.0; p * p]);
        let (mut l_rec, mut l_sim) = (vec![0.0; p * p], vec![0.0; p * p]);
        for bin in simulated.bins() {
            let v = bin.centre_mps;
            let (out, end) = if v < rec_lo && v >= lo {
                (&mut below, self.lowest_mps)
            } else if v > rec_hi && v <= hi {
                (&mut above, self.highest_mps)
            } else {
                continue;
            };
            self.at(end, &mut m_rec, &mut c_rec);
            simulated.at(end, &mut m_sim, &mut c_sim);
            if !(cholesky(&c_rec, p, &mut l_rec) && cholesky(&c_sim, p, &mut l_sim)) {
                return Err(DetectError::Calibration {
                    reason: format!(
                        "the covariance at {end:.1} m/s cannot be factored to predict {v:.1} m/s"
                    ),
                });
            }
            let mean: Vec<f64> = (0..p).map(|i| bin.mean[i] + m_rec[i] - m_sim[i]).collect();
            let cov = transfer_covariance(&bin.cov, &l_sim, &l_rec, p);
            let inv = |n: usize| 1.0 / n.max(1) as f64;
            let model = model_error
                .iter()
                .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
                .map_or(0.0, |(_, e)| *e);
            let effective = 1.0
                / (inv(bin.blocks)
                    + inv(simulated.nearest_bin(end).blocks)
                    + inv(self.nearest_bin(end).blocks)
                    + model);
            out.push(SpeedBin {
                centre_mps: v,
                blocks: (effective.floor() as usize).max(1),
                mean,
                cov,
                predicted: true,
            });
        }
        let mut bins = below;
        bins.extend(self.bins.iter().cloned());
        bins.extend(above);
        Self::new(
            self.names.clone(),
            bins,
            self.lowest_mps,
            self.highest_mps,
            self.margin_mps,
        )?
        .with_predicted_range(lo.min(self.lowest_mps), hi.max(self.highest_mps))
    }

    /// The bin whose centre is nearest `speed_mps`.
    fn nearest_bin(&self, speed_mps: f64) -> &SpeedBin {
        self.bins
            .iter()
            .min_by(|a, b| {
                (a.centre_mps - speed_mps)
                    .abs()
                    .total_cmp(&(b.centre_mps - speed_mps).abs())
            })
            .unwrap_or(&self.bins[0])
    }

    /// The predicted speeds, m/s, if the schedule was extended beyond its
    /// recorded range ([`SpeedSchedule::predict`]).
    pub fn predicted_mps(&self) -> Option<(f64, f64)> {
        self.predicted_mps
    }

    /// Whether `speed_mps` is covered only by prediction: within
    /// [`SpeedSchedule::predicted_mps`] but beyond the recorded range and
    /// its margin.
    pub fn is_predicted(&self, speed_mps: f64) -> bool {
        self.covers(speed_mps) && !self.recorded(speed_mps)
    }

    /// Whether `speed_mps` is within the recorded range and its margin.
    pub fn recorded(&self, speed_mps: f64) -> bool {
        speed_mps >= self.lowest_mps - self.margin_mps
            && speed_mps <= self.highest_mps + self.margin_mps
    }

    /// Indicator names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The bins, by speed.
    pub fn bins(&self) -> &[SpeedBin] {
        &self.bins
    }

    /// Slowest and fastest calibration block, m/s.
    pub fn range_mps(&self) -> (f64, f64) {
        (self.lowest_mps, self.highest_mps)
    }

    /// How far outside [`SpeedSchedule::range_mps`] a speed still counts
    /// as calibrated, m/s.
    pub fn margin_mps(&self) -> f64 {
        self.margin_mps
    }

    /// Whether `speed_mps` is calibrated: within the recorded range and
    /// its margin, or within the predicted range.
    pub fn covers(&self, speed_mps: f64) -> bool {
        self.recorded(speed_mps)
            || self
                .predicted_mps
                .is_some_and(|(lo, hi)| speed_mps >= lo && speed_mps <= hi)
    }

    /// Shifts every bin's mean by `offset` (e.g. a vehicle's own healthy
    /// offset from a fleet's schedule).
    pub fn shift_mean(&mut self, offset: &[f64]) {
        for bin in &mut self.bins {
            for (m, o) in bin.mean.iter_mut().zip(offset) {
                *m += o;
            }
        }
    }

    /// The variance of the schedule's mean at `speed_mps` from its
    /// estimation, in units of the covariance there: `Σ_k c_k² / n_k` over
    /// the bins the mean interpolates (weights `c_k`, `n_k` blocks each), as
    /// if the blocks were independent. Between two predicted bins
    /// ([`SpeedSchedule::predict`]) the errors are those of one model and
    /// one recording, alike at both, so they add as fully correlated:
    /// `(Σ_k |c_k| / √n_k)²`.
    pub fn mean_error_factor(&self, speed_mps: f64) -> f64 {
        let bins = &self.bins;
        let (a, b, t) = bracket(bins.len(), |k| bins[k].centre_mps, speed_mps);
        let inv = |k: usize| 1.0 / bins[k].blocks.max(1) as f64;
        if a == b {
            inv(a)
        } else if bins[a].predicted && bins[b].predicted {
            ((1.0 - t).abs() * inv(a).sqrt() + t.abs() * inv(b).sqrt()).powi(2)
        } else {
            (1.0 - t).powi(2) * inv(a) + t * t * inv(b)
        }
    }

    /// Mean and covariance at `speed_mps` into `mean` (`p`) and `cov`
    /// (`p × p`).
    pub(crate) fn at(&self, speed_mps: f64, mean: &mut [f64], cov: &mut [f64]) {
        let bins = &self.bins;
        let (a, b, t) = bracket(bins.len(), |k| bins[k].centre_mps, speed_mps);
        for (i, m) in mean.iter_mut().enumerate() {
            *m = (1.0 - t) * bins[a].mean[i] + t * bins[b].mean[i];
        }
        let tc = t.clamp(0.0, 1.0);
        for (i, c) in cov.iter_mut().enumerate() {
            *c = (1.0 - tc) * bins[a].cov[i] + tc * bins[b].cov[i];
        }
    }
}

/// The pair of centres around `speed_mps` and its position between them:
/// `(a, b, t)` with the value `(1 − t)·y_a + t·y_b`; beyond the end
/// centres `t` leaves [0, 1] (the end pair's slope), with one centre
/// `(0, 0, 0)`.
fn bracket(len: usize, centre: impl Fn(usize) -> f64, speed_mps: f64) -> (usize, usize, f64) {
    let last = len - 1;
    let above = (0..len).find(|&k| centre(k) > speed_mps).unwrap_or(len);
    let k = above.clamp(1, last.max(1));
    let (a, b) = (k - 1, k.min(last));
    if a == b {
        (a, b, 0.0)
    } else {
        (a, b, (speed_mps - centre(a)) / (centre(b) - centre(a)))
    }
}

/// The mean at `speed_mps` interpolated between `means` at `centres` (as
/// [`SpeedSchedule`] does), into `out`.
fn interpolate_mean(centres: &[f64], means: &[Vec<f64>], speed_mps: f64, out: &mut [f64]) {
    let (a, b, t) = bracket(centres.len(), |k| centres[k], speed_mps);
    for (i, m) in out.iter_mut().enumerate() {
        *m = (1.0 - t) * means[a][i] + t * means[b][i];
    }
}

/// Local linear estimate of the mean indicator vector at speed `c`: blocks
/// weighted by `1 − |v − c| / half_width` (zero beyond), the weighted
/// regression line on speed evaluated at `c`; `None` where fewer than
/// `need / 2` blocks carry weight, and the weighted mean where the speeds
/// do not spread (one speed).
fn local_linear_mean(
    blocks: &Blocks,
    p: usize,
    c: f64,
    half_width: f64,
    need: usize,
) -> Option<Vec<f64>> {
    let weights: Vec<f64> = blocks
        .speed_mps
        .iter()
        .map(|v| (1.0 - (v - c).abs() / half_width).max(0.0))
        .collect();
    let carrying = weights.iter().filter(|w| **w > 0.0).count();
    if 2 * carrying < need {
        return None;
    }
    let mut mean = vec![0.0; p];
    let sw: f64 = weights.iter().sum();
    let vbar = weights
        .iter()
        .zip(&blocks.speed_mps)
        .map(|(w, v)| w * v)
        .sum::<f64>()
        / sw;
    let svv: f64 = weights
        .iter()
        .zip(&blocks.speed_mps)
        .map(|(w, v)| w * (v - vbar).powi(2))
        .sum();
    for (i, m) in mean.iter_mut().enumerate() {
        let xbar = (0..weights.len())
            .map(|k| weights[k] * blocks.row(k, p)[i])
            .sum::<f64>()
            / sw;
        let slope = if svv > 1e-12 * sw * (1.0 + vbar * vbar) {
            (0..weights.len())
                .map(|k| weights[k] * (blocks.speed_mps[k] - vbar) * (blocks.row(k, p)[i] - xbar))
                .sum::<f64>()
                / svv
        } else {
            0.0
        };
        *m = xbar + slope * (c - vbar);
    }
    Some(mean)
}

/// The plain mean of the blocks of `group`.
fn group_mean(blocks: &Blocks, p: usize, group: &[usize]) -> Vec<f64> {
    let mut mean = vec![0.0; p];
    for &k in group {
        for (m, x) in mean.iter_mut().zip(blocks.row(k, p)) {
            *m += x / group.len() as f64;
        }
    }
    mean
}

/// Groups of block indices, by speed bin, each of at least `need` blocks.
fn bin_groups(speed: &[f64], config: &ScheduleConfig, need: usize) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..speed.len()).collect();
    order.sort_by(|&a, &b| speed[a].total_cmp(&speed[b]));
    let lowest = speed[order[0]];
    let bin_of = |k: usize| ((speed[k] - lowest) / config.bin_width_mps).floor() as i64;
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut current: Vec<usize> = Vec::new();
    let mut current_bin = bin_of(order[0]);
    for &k in &order {
        let b = bin_of(k);
        if b != current_bin && current.len() >= need {
            groups.push(std::mem::take(&mut current));
        }
        current_bin = b;
        current.push(k);
    }
    match groups.last_mut() {
        Some(last) if current.len() < need => last.extend(current),
        _ => groups.push(current),
    }
    groups
}

/// Pooled covariance of residuals (`n × p`, `dof` degrees of freedom),
/// its correlations shrunk towards zero with the Schäfer–Strimmer
/// intensity.
fn shrunk_pooled_covariance(residuals: &[f64], n: usize, p: usize, dof: usize) -> Vec<f64> {
    let dof = dof.max(1) as f64;
    let mut cov = vec![0.0; p * p];
    for r in residuals.chunks_exact(p) {
        for i in 0..p {
            for j in 0..p {
                cov[i * p + j] += r[i] * r[j];
            }
        }
    }
    cov.iter_mut().for_each(|c| *c /= dof);
    let sd: Vec<f64> = (0..p)
        .map(|i| cov[i * p + i].sqrt().max(f64::MIN_POSITIVE))
        .collect();
    // correlations and the sampling variance of each, from the products of
    // standardised residuals
    let mut sum_var = 0.0;
    let mut sum_sq = 0.0;
    for i in 0..p {
        for j in 0..p {
            if i == j {
                continue;
            }
            let w: Vec<f64> = residuals
                .chunks_exact(p)
                .map(|r| r[i] / sd[i] * r[j] / sd[j])
                .collect();
            let mean = w.iter().sum::<f64>() / n as f64;
            let var = w.iter().map(|x| (x - mean).powi(2)).sum::<f64>() * n as f64
                / ((n as f64 - 1.0).max(1.0)).powi(3);
            let r = cov[i * p + j] / (sd[i] * sd[j]);
            sum_var += var;
            sum_sq += r * r;
        }
    }
    let lambda = if sum_sq > 0.0 {
        (sum_var / sum_sq).clamp(0.0, 1.0)
    } else {
        1.0
    };
    for i in 0..p {
        for j in 0..p {
            if i != j {
                cov[i * p + j] *= 1.0 - lambda;
            }
        }
    }
    cov
}

/// Lower Cholesky factor of the `p × p` matrix `a` into `l`; `false` when
/// `a` is not positive definite.
pub(crate) fn cholesky(a: &[f64], p: usize, l: &mut [f64]) -> bool {
    l.iter_mut().for_each(|x| *x = 0.0);
    for i in 0..p {
        for j in 0..=i {
            let mut s = a[i * p + j];
            for k in 0..j {
                s -= l[i * p + k] * l[j * p + k];
            }
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return false;
                }
                l[i * p + i] = s.sqrt();
            } else {
                l[i * p + j] = s / l[j * p + j];
            }
        }
    }
    true
}

/// `A Σ Aᵀ` with `A = L_to L_from⁻¹` (`p × p`, lower triangular factors):
/// `Σ` carried from the covariance `L_from L_fromᵀ` to `L_to L_toᵀ`.
fn transfer_covariance(sigma: &[f64], l_from: &[f64], l_to: &[f64], p: usize) -> Vec<f64> {
    // M = L_from⁻¹ Σ L_from⁻ᵀ: solve column by column, then the rows
    let mut m = sigma.to_vec();
    let mut col = vec![0.0; p];
    for j in 0..p {
        (0..p).for_each(|i| col[i] = m[i * p + j]);
        forward_solve(l_from, p, &mut col);
        (0..p).for_each(|i| m[i * p + j] = col[i]);
    }
    for i in 0..p {
        forward_solve(l_from, p, &mut m[i * p..(i + 1) * p]);
    }
    // L_to M L_toᵀ
    let mut lm = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..p {
            lm[i * p + j] = (0..=i).map(|k| l_to[i * p + k] * m[k * p + j]).sum();
        }
    }
    let mut out = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..=i {
            let v: f64 = (0..=j).map(|k| lm[i * p + k] * l_to[j * p + k]).sum();
            out[i * p + j] = v;
            out[j * p + i] = v;
        }
    }
    out
}

/// Solves `L y = b` in place (`L` lower triangular `p × p`).
pub(crate) fn forward_solve(l: &[f64], p: usize, b: &mut [f64]) {
    for i in 0..p {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * p + k] * b[k];
        }
        b[i] = s / l[i * p + i];
    }
}

/// Whitens indicator vectors against a schedule, with its own buffers (no
/// allocation per block).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Whitener {
    p: usize,
    mean: Vec<f64>,
    cov: Vec<f64>,
    chol: Vec<f64>,
    mean_error: f64,
}

impl Whitener {
    pub(crate) fn new(p: usize) -> Self {
        Self {
            p,
            mean: vec![0.0; p],
            cov: vec![0.0; p * p],
            chol: vec![0.0; p * p],
            mean_error: 0.0,
        }
    }

    /// Sets the speed; `false` if the interpolated covariance cannot be
    /// factored (it always can for a checked schedule).
    pub(crate) fn set_speed(&mut self, schedule: &SpeedSchedule, speed_mps: f64) -> bool {
        schedule.at(speed_mps, &mut self.mean, &mut self.cov);
        self.mean_error = schedule.mean_error_factor(speed_mps);
        cholesky(&self.cov, self.p, &mut self.chol)
    }

    /// [`SpeedSchedule::mean_error_factor`] at the speed set last.
    pub(crate) fn mean_error(&self) -> f64 {
        self.mean_error
    }

    /// `z = L⁻¹ (x − μ)` at the speed set last.
    pub(crate) fn whiten(&self, x: &[f64], z: &mut [f64]) {
        for ((zi, xi), m) in z.iter_mut().zip(x).zip(&self.mean) {
            *zi = xi - m;
        }
        forward_solve(&self.chol, self.p, z);
    }

    /// `w = L⁻¹ d` for a change `d` at the speed set last.
    pub(crate) fn whiten_change(&self, d: &[f64], w: &mut [f64]) {
        w.copy_from_slice(d);
        forward_solve(&self.chol, self.p, w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(p: usize) -> Vec<String> {
        (0..p).map(|i| format!("x{i}")).collect()
    }

    #[test]
    fn cholesky_reproduces_the_matrix_and_refuses_an_indefinite_one() {
        let a = [4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let mut l = [0.0; 9];
        assert!(cholesky(&a, 3, &mut l));
        for i in 0..3 {
            for j in 0..3 {
                let llt: f64 = (0..3).map(|k| l[i * 3 + k] * l[j * 3 + k]).sum();
                assert!((llt - a[i * 3 + j]).abs() < 1e-14, "{i}{j}");
            }
        }
        let mut y = [1.0, -2.0, 0.5];
        forward_solve(&l, 3, &mut y);
        let back: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|k| l[i * 3 + k] * y[k]).sum())
            .collect();
        assert!((back[0] - 1.0).abs() < 1e-14 && (back[1] + 2.0).abs() < 1e-14);
        assert!(!cholesky(&[1.0, 2.0, 2.0, 1.0], 2, &mut [0.0; 4]));
    }

    /// A schedule of one bin per speed, mean `mean(v)` and covariance
    /// `cov(v)` (2 × 2), `n` blocks each.
    fn of_bins(
        speeds: &[f64],
        mean: impl Fn(f64) -> [f64; 2],
        cov: impl Fn(f64) -> [f64; 4],
        n: usize,
    ) -> SpeedSchedule {
        let bins = speeds
            .iter()
            .map(|&v| SpeedBin {
                centre_mps: v,
                blocks: n,
                mean: mean(v).to_vec(),
                cov: cov(v).to_vec(),
                predicted: false,
            })
            .collect();
        SpeedSchedule::new(names(2), bins, speeds[0], speeds[speeds.len() - 1], 2.0).expect("valid")
    }

    #[test]
    fn a_prediction_carries_the_recorded_error_and_the_simulated_change() {
        // recorded at 50 m/s only; the simulation's mean is off by
        // (1, −2) there and moves with speed, its covariance grows with
        // speed and is twice the recorded one at 50 m/s
        let recorded = of_bins(&[50.0], |_| [3.0, 4.0], |_| [1.0, 0.3, 0.3, 2.0], 120);
        let sim_cov = |v: f64| {
            let k = 2.0 * v / 50.0;
            [k, 0.3 * k, 0.3 * k, 2.0 * k]
        };
        let simulated = of_bins(
            &[30.0, 40.0, 50.0, 60.0, 70.0],
            |v| [4.0 + 0.1 * (v - 50.0), 2.0 - 0.05 * (v - 50.0)],
            sim_cov,
            150,
        );
        let s = recorded
            .predict(&simulated, 30.0, 70.0, &[])
            .expect("predicts");
        assert_eq!(s.predicted_mps(), Some((30.0, 70.0)));
        assert_eq!(s.range_mps(), (50.0, 50.0));
        let centres: Vec<f64> = s.bins().iter().map(|b| b.centre_mps).collect();
        assert_eq!(centres, [30.0, 40.0, 50.0, 60.0, 70.0]);
        let (mut m, mut c) = ([0.0; 2], [0.0; 4]);
        for v in [30.0, 40.0, 60.0, 70.0] {
            let bin = &s.bins()[centres.iter().position(|x| *x == v).expect("a bin")];
            assert!(bin.predicted);
            // the recorded mean plus the simulated change from 50 m/s
            let want = [3.0 + 0.1 * (v - 50.0), 4.0 - 0.05 * (v - 50.0)];
            assert!((bin.mean[0] - want[0]).abs() < 1e-12, "{v}: {:?}", bin.mean);
            assert!((bin.mean[1] - want[1]).abs() < 1e-12, "{v}: {:?}", bin.mean);
            // the covariance: the recorded one scaled as the simulation's
            let k = v / 50.0;
            for (got, want) in bin.cov.iter().zip([k, 0.3 * k, 0.3 * k, 2.0 * k]) {
                assert!((got - want).abs() < 1e-12, "{v}: {:?}", bin.cov);
            }
            // three means of 150, 150 and 120 blocks
            assert_eq!(bin.blocks, 46);
            s.at(v, &mut m, &mut c);
            assert!((m[0] - want[0]).abs() < 1e-12);
        }
        // recorded where it was, predicted beyond the margin, refused
        // beyond the predicted range
        assert!(s.recorded(51.9) && !s.is_predicted(51.9));
        assert!(s.is_predicted(52.1) && s.is_predicted(30.0) && s.is_predicted(70.0));
        assert!(!s.covers(29.9) && !s.covers(70.1) && !s.is_predicted(70.1));
        // an asked range beyond what was simulated is cut to it (and its margin)
        let s = recorded
            .predict(&simulated, 20.0, 90.0, &[])
            .expect("predicts");
        assert_eq!(s.predicted_mps(), Some((28.0, 72.0)));
        // a model error of a tenth of the covariance at 30 m/s (and only
        // there) counts as ten blocks more of error
        let s = recorded
            .predict(&simulated, 30.0, 70.0, &[(30.0, 0.1), (70.0, 0.0)])
            .expect("predicts");
        assert_eq!(s.bins()[0].blocks, 8);
        assert_eq!(s.bins()[4].blocks, 46);
        assert!(recorded
            .predict(&simulated, 30.0, 70.0, &[(30.0, -0.1)])
            .is_err());
        // a simulation of other indicators is refused
        let other = SpeedSchedule::new(
            vec!["a".into(), "b".into()],
            simulated.bins().to_vec(),
            30.0,
            70.0,
            2.0,
        )
        .expect("valid");
        assert!(recorded.predict(&other, 30.0, 70.0, &[]).is_err());
        assert!(recorded.clone().with_predicted_range(51.0, 70.0).is_err());
    }

    #[test]
    fn bins_follow_speed_and_thin_bins_merge() {
        // mean 10·v for x0, constant x1; 40 blocks at 30, 40 at 50, 5 at 70
        let mut blocks = Blocks::default();
        let mut add = |v: f64, k: usize| {
            let e = ((k * 7919) % 101) as f64 / 101.0 - 0.5;
            let f = ((k * 104_729) % 97) as f64 / 97.0 - 0.5;
            blocks.speed_mps.push(v);
            blocks.values.extend_from_slice(&[10.0 * v + e, 1.0 + f]);
        };
        for k in 0..40 {
            add(30.0, k);
            add(50.0, k + 40);
        }
        for k in 0..5 {
            add(70.0, k + 80);
        }
        let s = SpeedSchedule::fit(&names(2), &blocks, &ScheduleConfig::default()).expect("fits");
        // the 5 blocks at 70 m/s join the 50 m/s bin, and are too few for
        // an end knot of the mean of their own
        assert_eq!(s.bins().len(), 2);
        assert_eq!(s.bins()[0].blocks, 40);
        assert_eq!(s.bins()[1].blocks, 45);
        assert!((s.bins()[0].centre_mps - 30.0).abs() < 1e-12);
        assert!((s.bins()[0].mean[0] - 300.0).abs() < 0.1);
        // halfway between the centres the mean is halfway
        let mut w = Whitener::new(2);
        let mid = 0.5 * (s.bins()[0].centre_mps + s.bins()[1].centre_mps);
        assert!(w.set_speed(&s, mid));
        let expect = 0.5 * (s.bins()[0].mean[0] + s.bins()[1].mean[0]);
        assert!((w.mean[0] - expect).abs() < 1e-9);
        assert!(s.covers(72.0) && !s.covers(72.1) && !s.covers(27.9));
    }

    #[test]
    fn the_mean_is_interpolated_up_to_the_slowest_and_fastest_block() {
        // a mean that curves with speed, (v − 30)²/10, sampled densely at
        // 35-60 m/s and thinly (3 blocks per m/s) at 30-35 and 60-70 m/s,
        // as when a recording reaches its lowest and top speeds seldom:
        // the thin blocks merge into the bins next to them
        let mut blocks = Blocks::default();
        let truth = |v: f64| (v - 30.0) * (v - 30.0) / 10.0;
        let mut state = 99u64;
        let mut add = |v: f64| {
            let e = 0.1 * (crate::sequential::test_unit(&mut state) - 0.5);
            blocks.speed_mps.push(v);
            blocks.values.extend_from_slice(&[truth(v) + e, e]);
        };
        for k in 0..15 {
            add(30.0 + k as f64 / 3.0);
        }
        for k in 0..500 {
            add(35.0 + 25.0 * k as f64 / 500.0);
        }
        for k in 0..=30 {
            add(60.0 + k as f64 / 3.0);
        }
        let s = SpeedSchedule::fit(&names(2), &blocks, &ScheduleConfig::default()).expect("fits");
        // knots at both ends beyond the bin centres, each with the
        // covariance of the bin next to it
        let bins = s.bins();
        let last = bins.len() - 1;
        assert_eq!((bins[0].centre_mps, bins[last].centre_mps), (30.0, 70.0));
        assert_eq!(bins[0].cov, bins[1].cov);
        assert_eq!(bins[last].cov, bins[last - 1].cov);
        assert!(bins[1].centre_mps > 30.5 && bins[last - 1].centre_mps < 69.5);
        // at the slowest and fastest block the mean is within 1.5 of the
        // truth (16 over the range, 2 per m/s near the top; 1.36 and 0.91
        // off): extrapolated from the end bin centres along their slope it
        // was 9.2 and 5.0 off; inside, the local linear estimate's own
        // curvature bias (about 2.3) stays as it was
        let mut w = Whitener::new(2);
        for (v, within) in [
            (30.0, 1.5),
            (45.0, 2.5),
            (62.0, 2.5),
            (66.0, 2.5),
            (70.0, 1.5),
        ] {
            assert!(w.set_speed(&s, v));
            assert!(
                (w.mean[0] - truth(v)).abs() < within,
                "at {v} m/s: {} against {}",
                w.mean[0],
                truth(v)
            );
        }
    }

    #[test]
    fn whitened_healthy_blocks_have_unit_covariance() {
        // correlated pair: x1 = 0.9 x0 + small noise, many blocks, one bin
        let mut blocks = Blocks::default();
        let mut state = 12345u64;
        let mut uniform = || crate::sequential::test_unit(&mut state) - 0.5;
        for _ in 0..4000 {
            let a = uniform() + uniform() + uniform();
            let b = 0.9 * a + 0.3 * (uniform() + uniform() + uniform());
            blocks.speed_mps.push(50.0);
            blocks.values.extend_from_slice(&[a, b]);
        }
        let s = SpeedSchedule::fit(&names(2), &blocks, &ScheduleConfig::default()).expect("fits");
        let mut w = Whitener::new(2);
        assert!(w.set_speed(&s, 50.0));
        let mut m = [0.0; 3];
        let mut z = [0.0; 2];
        for k in 0..4000 {
            w.whiten(blocks.row(k, 2), &mut z);
            m[0] += z[0] * z[0];
            m[1] += z[1] * z[1];
            m[2] += z[0] * z[1];
        }
        m.iter_mut().for_each(|x| *x /= 4000.0);
        // shrinkage of a strong correlation from 4000 blocks is tiny
        assert!((m[0] - 1.0).abs() < 0.01, "{m:?}");
        assert!((m[1] - 1.0).abs() < 0.02, "{m:?}");
        assert!(m[2].abs() < 0.02, "{m:?}");
    }

    #[test]
    fn a_bad_schedule_is_refused_naming_the_field() {
        let bin = SpeedBin {
            predicted: false,
            centre_mps: 50.0,
            blocks: 10,
            mean: vec![0.0, 0.0],
            cov: vec![1.0, 2.0, 2.0, 1.0],
        };
        let e = SpeedSchedule::new(names(2), vec![bin], 40.0, 60.0, 2.0).expect_err("indefinite");
        assert!(e.to_string().contains("schedule.bins[0].cov"), "{e}");
        let too_few = Blocks {
            speed_mps: vec![50.0; 5],
            values: vec![0.0; 10],
        };
        assert!(SpeedSchedule::fit(&names(2), &too_few, &ScheduleConfig::default()).is_err());
    }
}
