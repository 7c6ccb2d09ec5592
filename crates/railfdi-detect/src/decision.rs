//! Decisions: a healthy baseline, a threshold calibrated for a target
//! false-alarm rate, an optional persistence or CUSUM rule, alarm events.
//!
//! The detection statistic of an indicator vector `x` is the largest
//! standardised deviation from the healthy baseline,
//! `d = max_i |x_i − μ_i| / σ_i`, with `μ`, `σ` the healthy mean and
//! standard deviation of each indicator (the front/rear asymmetry of a
//! healthy vehicle lives in `μ`). A rule turns `d` into the series it
//! thresholds:
//!
//! * [`Rule::Immediate`]: `d` itself;
//! * [`Rule::Persistence`]: the smallest `d` of the last `n` samples (an
//!   alarm needs `n` consecutive exceedances);
//! * [`Rule::Cusum`]: `S_k = max(0, S_{k−1} + d_k − drift)`.
//!
//! A NaN indicator (a silent channel makes a coefficient undefined) gives a
//! NaN statistic, which never exceeds the threshold: a dead sensor is not a
//! suspension fault and is not reported as one; watch the detector's gaps
//! and the raw channel levels for it.
//!
//! Calibration on healthy data: the rule's series is cut into blocks of two
//! windows (the detector's [`Timing::block_s`]), a Gumbel distribution is fitted to the block maxima by moments,
//! and the threshold is its quantile at `1 − p` with `p` the target
//! false-alarm rate times the block length (per hour). The fit extrapolates
//! beyond the calibration record, so use at least 10 minutes of healthy
//! running, and check the rate on independent healthy data.
//!
//! A record too long to hold is calibrated in two passes over its rows:
//! [`BaselineBuilder`] on the first, [`WindowFit`] on the second (what
//! `railfdi calibrate` does); [`Calibration::fit`] is the two over a series
//! in memory.

use std::fmt;
use std::str::FromStr;

use crate::config::Timing;
use crate::detector::IndicatorSeries;
use crate::error::{field, positive, DetectError};

/// Healthy mean and standard deviation of each indicator.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    /// Indicator names.
    pub names: Vec<String>,
    /// Healthy mean.
    pub mean: Vec<f64>,
    /// Healthy standard deviation (floored at 1e-12 of the mean's scale).
    pub std: Vec<f64>,
    /// Rows it was estimated from.
    pub rows: usize,
}

impl Baseline {
    /// Mean and standard deviation of every indicator over all rows
    /// ([`BaselineBuilder`] over the series).
    pub fn from_series(series: &IndicatorSeries) -> Result<Self, DetectError> {
        let mut builder = BaselineBuilder::new(series.names.clone());
        for r in 0..series.len() {
            builder.push(series.row(r));
        }
        builder.finish()
    }

    /// Checks the shape and values: at least one indicator, distinct
    /// names, one finite mean and one finite positive deviation per name.
    pub fn validate(&self) -> Result<(), DetectError> {
        let n = self.names.len();
        if n == 0 {
            return Err(field("baseline.names", "no indicators"));
        }
        for (i, name) in self.names.iter().enumerate() {
            if name.is_empty() {
                return Err(field(format!("baseline.names[{i}]"), "empty name"));
            }
            if self.names[..i].contains(name) {
                return Err(field(
                    format!("baseline.names[{i}]"),
                    format!("`{name}` twice"),
                ));
            }
        }
        for (what, v) in [("mean", &self.mean), ("std", &self.std)] {
            if v.len() != n {
                return Err(field(
                    format!("baseline.{what}"),
                    format!("{} values for {n} names", v.len()),
                ));
            }
        }
        for (i, m) in self.mean.iter().enumerate() {
            if !m.is_finite() {
                return Err(field(
                    format!("baseline.mean[{i}]"),
                    format!("not finite ({m})"),
                ));
            }
        }
        for (i, s) in self.std.iter().enumerate() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(field(
                    format!("baseline.std[{i}]"),
                    format!("must be finite and > 0, got {s}"),
                ));
            }
        }
        Ok(())
    }

    /// Standardised deviation `(x − μ) / σ` of each indicator.
    pub fn z_scores(&self, values: &[f64]) -> Vec<f64> {
        values
            .iter()
            .zip(&self.mean)
            .zip(&self.std)
            .map(|((v, m), s)| (v - m) / s)
            .collect()
    }

    /// The statistic `max |z|` and the indicator that gives it.
    #[inline]
    pub fn deviation(&self, values: &[f64]) -> (f64, usize) {
        // the |z| of up to eight indicators first, with no branch between
        // them so their divisions go side by side, then the choice
        const LANES: usize = 8;
        let mut best = (0.0f64, 0usize);
        let mut z = [0.0f64; LANES];
        let chunks = values
            .chunks(LANES)
            .zip(self.mean.chunks(LANES))
            .zip(self.std.chunks(LANES));
        for (c, ((v, m), s)) in chunks.enumerate() {
            let n = v.len().min(m.len()).min(s.len());
            if n == LANES {
                for i in 0..LANES {
                    z[i] = ((v[i] - m[i]) / s[i]).abs();
                }
            } else {
                for i in 0..n {
                    z[i] = ((v[i] - m[i]) / s[i]).abs();
                }
            }
            for (i, &z) in z[..n].iter().enumerate() {
                if z > best.0 || z.is_nan() {
                    best = (z, c * LANES + i);
                }
            }
        }
        best
    }

    /// The statistic of [`Baseline::deviation`] alone, `max |z|`, bit for
    /// bit, without finding the indicator: the `|z|` four at a time and
    /// their largest taken lane by lane (a maximum is exact, so the order
    /// does not change it). A row with a NaN `|z|` goes through
    /// [`Baseline::deviation`], so its NaN is that one's too.
    ///
    /// ```
    /// use railfdi_detect::Baseline;
    /// let b = Baseline {
    ///     names: vec!["a".into(), "b".into(), "c".into()],
    ///     mean: vec![0.0, 1.0, -1.0],
    ///     std: vec![1.0, 0.5, 2.0],
    ///     rows: 100,
    /// };
    /// assert_eq!(b.largest_z(&[0.5, 2.0, -2.0]), 2.0);
    /// assert_eq!(b.largest_z(&[0.5, 2.0, -2.0]), b.deviation(&[0.5, 2.0, -2.0]).0);
    /// assert!(b.largest_z(&[0.5, f64::NAN, -2.0]).is_nan());
    /// ```
    #[inline]
    pub fn largest_z(&self, values: &[f64]) -> f64 {
        const LANES: usize = 4;
        let n = values.len().min(self.mean.len()).min(self.std.len());
        let (v, m, s) = (&values[..n], &self.mean[..n], &self.std[..n]);
        // every |z| is >= +0, so +0 is the maximum of none
        let mut best = [0.0f64; LANES];
        let mut nan = [false; LANES];
        let mut take = |z: [f64; LANES]| {
            for i in 0..LANES {
                nan[i] |= z[i].is_nan();
                best[i] = if z[i] > best[i] { z[i] } else { best[i] };
            }
        };
        let whole = n / LANES * LANES;
        for k in (0..whole).step_by(LANES) {
            take(std::array::from_fn(|i| {
                ((v[k + i] - m[k + i]) / s[k + i]).abs()
            }));
        }
        if whole < n {
            take(std::array::from_fn(|i| {
                let j = whole + i;
                if j < n {
                    ((v[j] - m[j]) / s[j]).abs()
                } else {
                    0.0
                }
            }));
        }
        if nan.iter().any(|x| *x) {
            return self.deviation(values).0;
        }
        best[0].max(best[1]).max(best[2].max(best[3]))
    }

    /// Relative change of each indicator against the healthy mean, %.
    pub fn change_percent(&self, values: &[f64]) -> Vec<f64> {
        values
            .iter()
            .zip(&self.mean)
            .map(|(v, m)| 100.0 * (v - m) / m.abs())
            .collect()
    }
}

/// A [`Baseline`] estimated one row at a time (Welford's update of the
/// mean and the sum of squared deviations), so that a calibration need
/// not hold its rows.
///
/// ```
/// use railfdi_detect::decision::BaselineBuilder;
///
/// let mut b = BaselineBuilder::new(vec!["x".into()]);
/// for x in [1.0, 2.0, 3.0, 4.0] {
///     b.push(&[x]);
/// }
/// let baseline = b.finish()?;
/// assert_eq!(baseline.mean, [2.5]);
/// assert!((baseline.std[0] - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
/// # Ok::<(), railfdi_detect::DetectError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineBuilder {
    names: Vec<String>,
    rows: usize,
    mean: Vec<f64>,
    squares: Vec<f64>,
}

impl BaselineBuilder {
    /// An empty estimate of the indicators `names`.
    pub fn new(names: Vec<String>) -> Self {
        let n = names.len();
        Self {
            names,
            rows: 0,
            mean: vec![0.0; n],
            squares: vec![0.0; n],
        }
    }

    /// One indicator row, in the order of the names (values beyond them
    /// are ignored).
    pub fn push(&mut self, values: &[f64]) {
        self.rows += 1;
        let n = self.rows as f64;
        for ((m, q), x) in self.mean.iter_mut().zip(&mut self.squares).zip(values) {
            let before = x - *m;
            *m += before / n;
            *q += before * (x - *m);
        }
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The baseline of the rows pushed: at least 2 are needed.
    pub fn finish(&self) -> Result<Baseline, DetectError> {
        let rows = self.rows;
        if rows < 2 {
            return Err(DetectError::Calibration {
                reason: format!("{rows} indicator rows; need at least 2"),
            });
        }
        let std = self
            .squares
            .iter()
            .zip(&self.mean)
            .map(|(q, m)| {
                (q / (rows - 1) as f64)
                    .sqrt()
                    .max(1e-12 * m.abs().max(1e-300))
            })
            .collect();
        Ok(Baseline {
            names: self.names.clone(),
            mean: self.mean.clone(),
            std,
            rows,
        })
    }
}

/// How the statistic becomes an alarm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Alarm when `d` exceeds the threshold.
    Immediate,
    /// Alarm when `d` exceeds it on `samples` consecutive samples.
    Persistence {
        /// Consecutive samples, >= 1.
        samples: usize,
    },
    /// Alarm when the CUSUM `S_k = max(0, S_{k−1} + d_k − drift)` exceeds it.
    Cusum {
        /// Allowance subtracted at each sample, in units of σ (> 0; about
        /// the healthy level of `d`, e.g. 3).
        drift: f64,
    },
}

impl Rule {
    /// Checks the rule's own parameter (persistence >= 1, drift > 0).
    pub fn validate(&self) -> Result<(), DetectError> {
        RuleState::new(*self).map(|_| ())
    }
}

/// `immediate`, `persistence:N` or `cusum:D`, as [`FromStr`] reads it.
impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rule::Immediate => f.write_str("immediate"),
            Rule::Persistence { samples } => write!(f, "persistence:{samples}"),
            Rule::Cusum { drift } => write!(f, "cusum:{drift}"),
        }
    }
}

impl FromStr for Rule {
    type Err = DetectError;

    /// `immediate`, `persistence:N` (N consecutive rows above the
    /// threshold, N >= 1) or `cusum:D` (CUSUM with drift D σ, D > 0).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || DetectError::UnknownName {
            what: "rule",
            value: s.to_string(),
            expected: "immediate, persistence:N (N >= 1) or cusum:D (D > 0)",
        };
        let rule = match s.trim().split_once(':') {
            None if s.trim() == "immediate" => Rule::Immediate,
            Some(("persistence", n)) => Rule::Persistence {
                samples: n.trim().parse().map_err(|_| bad())?,
            },
            Some(("cusum", d)) => Rule::Cusum {
                drift: d.trim().parse().map_err(|_| bad())?,
            },
            _ => return Err(bad()),
        };
        rule.validate().map_err(|_| bad())?;
        Ok(rule)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum RuleState {
    Immediate,
    Persistence { need: usize, run: usize },
    Cusum { drift: f64, s: f64 },
}

impl RuleState {
    fn new(rule: Rule) -> Result<Self, DetectError> {
        Ok(match rule {
            Rule::Immediate => RuleState::Immediate,
            Rule::Persistence { samples } => {
                if samples == 0 {
                    return Err(DetectError::Calibration {
                        reason: "persistence needs at least 1 sample".into(),
                    });
                }
                RuleState::Persistence {
                    need: samples,
                    run: 0,
                }
            }
            Rule::Cusum { drift } => RuleState::Cusum {
                drift: positive("drift", drift)?,
                s: 0.0,
            },
        })
    }

    /// Feeds `d`; returns the rule's statistic for a threshold `h`.
    fn step(&mut self, d: f64, h: f64) -> f64 {
        match self {
            RuleState::Immediate => d,
            RuleState::Persistence { need, run } => {
                *run = if d > h { *run + 1 } else { 0 };
                if *run >= *need {
                    d
                } else {
                    d.min(h)
                }
            }
            RuleState::Cusum { drift, s } => {
                *s = (*s + d - *drift).max(0.0);
                *s
            }
        }
    }

    fn reset(&mut self) {
        match self {
            RuleState::Immediate => {}
            RuleState::Persistence { run, .. } => *run = 0,
            RuleState::Cusum { s, .. } => *s = 0.0,
        }
    }
}

/// What the alarm monitor and the isolation after an alarm need to know of
/// the detector's clock; a [`Calibration`] carries it, taken from the
/// detector's [`Timing`] when it is fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorTiming {
    /// Sample rate of the frames, Hz.
    pub sample_rate_hz: f64,
    /// The detector's window, s.
    pub window_s: f64,
    /// Time after an alarm (or onset) from which indicator rows show only
    /// the new state, s ([`Timing::settle_s`]).
    pub settle_s: f64,
    /// Block length of the extreme-value fit, s ([`Timing::block_s`]).
    pub block_s: f64,
    /// After an alarm, rows the statistic must stay below the threshold
    /// before the next alarm can be raised (one window: a statistic
    /// hovering at the threshold raises one alarm, not many).
    pub rearm_rows: usize,
}

impl From<Timing> for MonitorTiming {
    fn from(t: Timing) -> Self {
        Self {
            sample_rate_hz: t.sample_rate_hz,
            window_s: t.window_s,
            settle_s: t.settle_s(),
            block_s: t.block_s(),
            rearm_rows: t.window_samples(),
        }
    }
}

impl MonitorTiming {
    /// Checks that rate, window, settle time and block are finite and
    /// positive, the settle time at least the window.
    pub fn validate(&self) -> Result<(), DetectError> {
        for (name, v) in [
            ("sample_rate_hz", self.sample_rate_hz),
            ("window_s", self.window_s),
            ("settle_s", self.settle_s),
            ("block_s", self.block_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(field(
                    format!("timing.{name}"),
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        if self.settle_s < self.window_s {
            return Err(field(
                "timing.settle_s",
                format!(
                    "{} s is shorter than the window {} s",
                    self.settle_s, self.window_s
                ),
            ));
        }
        Ok(())
    }

    /// Whether this is the timing of a detector with `timing` (rate and
    /// window equal to 1e-9 relative).
    pub fn matches(&self, timing: &Timing) -> bool {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
        close(self.sample_rate_hz, timing.sample_rate_hz) && close(self.window_s, timing.window_s)
    }
}

/// A calibrated decision: baseline, rule, threshold, and the timing of the
/// detector it was fitted on.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Healthy baseline.
    pub baseline: Baseline,
    /// The rule.
    pub rule: Rule,
    /// Threshold on the rule's statistic.
    pub threshold: f64,
    /// Target false alarms per hour of running.
    pub false_alarms_per_hour: f64,
    /// Largest value of the rule's statistic on the calibration data.
    pub calibration_max: f64,
    /// Hours of healthy data used.
    pub hours: f64,
    /// The detector's timing.
    pub timing: MonitorTiming,
}

/// The smallest of the last `n` values pushed, in amortised constant time
/// per value (a deque of the candidates, increasing from front to back:
/// a value hides every earlier one that is not smaller).
#[derive(Debug, Default)]
struct SlidingMin {
    candidates: std::collections::VecDeque<(usize, f64)>,
}

impl SlidingMin {
    /// Pushes value `x` at position `i` (increasing by one per call) and
    /// returns the smallest of the values at `i + 1 − n ..= i`.
    fn push(&mut self, i: usize, x: f64, n: usize) -> f64 {
        while self.candidates.back().is_some_and(|&(_, y)| y >= x) {
            self.candidates.pop_back();
        }
        self.candidates.push_back((i, x));
        while self.candidates.front().is_some_and(|&(j, _)| j + n <= i) {
            self.candidates.pop_front();
        }
        self.candidates.front().map_or(x, |&(_, y)| y)
    }
}

impl Calibration {
    /// Calibrates on a healthy series; the block length of the
    /// extreme-value fit and the monitor's timing come from the series'
    /// detector ([`IndicatorSeries::timing`]).
    pub fn fit(
        healthy: &IndicatorSeries,
        rule: Rule,
        false_alarms_per_hour: f64,
    ) -> Result<Self, DetectError> {
        let rate = positive("false_alarms_per_hour", false_alarms_per_hour)?;
        let baseline = Baseline::from_series(healthy)?;
        Self::fit_with_baseline(healthy, baseline, rule, rate)
    }

    /// As [`Calibration::fit`] with a baseline estimated elsewhere
    /// ([`WindowFit`] over the series).
    pub fn fit_with_baseline(
        healthy: &IndicatorSeries,
        baseline: Baseline,
        rule: Rule,
        false_alarms_per_hour: f64,
    ) -> Result<Self, DetectError> {
        positive("false_alarms_per_hour", false_alarms_per_hour)?;
        let mut fit = WindowFit::new(&healthy.names, baseline, rule, healthy.timing)?;
        for r in 0..healthy.len() {
            fit.push(healthy.row(r));
        }
        fit.finish(false_alarms_per_hour)
    }

    /// Checks every field: the baseline ([`Baseline::validate`]), the rule,
    /// a finite positive threshold and target rate, a finite calibration
    /// maximum, non-negative hours, and the timing. A calibration read from
    /// a file passes through here before it is used.
    pub fn validate(&self) -> Result<(), DetectError> {
        self.baseline.validate()?;
        self.rule
            .validate()
            .map_err(|e| field("rule", e.to_string()))?;
        for (name, v) in [
            ("threshold", self.threshold),
            ("false_alarms_per_hour", self.false_alarms_per_hour),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(field(name, format!("must be finite and > 0, got {v}")));
            }
        }
        if !self.calibration_max.is_finite() {
            return Err(field(
                "calibration_max",
                format!("not finite ({})", self.calibration_max),
            ));
        }
        if !(self.hours.is_finite() && self.hours >= 0.0) {
            return Err(field(
                "hours",
                format!("must be finite and >= 0, got {}", self.hours),
            ));
        }
        self.timing.validate()
    }
}

/// The per-window decision's fit fed one healthy indicator row at a time,
/// against a baseline already estimated (e.g. by a [`BaselineBuilder`] on
/// an earlier pass over the same rows): it keeps the rule's state, the
/// running block maximum and one maximum per block, not the rows.
/// [`Calibration::fit_with_baseline`] is this over a series.
#[derive(Debug)]
pub struct WindowFit {
    baseline: Baseline,
    rule: Rule,
    timing: MonitorTiming,
    block: usize,
    state: RuleState,
    recent: SlidingMin,
    rows: usize,
    block_max: f64,
    maxima: Vec<f64>,
    calibration_max: f64,
}

impl WindowFit {
    /// A fit of `rule` for a detector with indicators `names` and `timing`.
    pub fn new(
        names: &[String],
        baseline: Baseline,
        rule: Rule,
        timing: Timing,
    ) -> Result<Self, DetectError> {
        if names != baseline.names {
            return Err(DetectError::Indicators {
                what: "calibration series and baseline name different indicators".into(),
            });
        }
        timing.validate()?;
        let timing = MonitorTiming::from(timing);
        let block = (timing.block_s * timing.sample_rate_hz).round().max(1.0) as usize;
        Ok(Self {
            state: RuleState::new(rule)?,
            baseline,
            rule,
            timing,
            block,
            recent: SlidingMin::default(),
            rows: 0,
            block_max: f64::NEG_INFINITY,
            maxima: Vec::new(),
            calibration_max: f64::NEG_INFINITY,
        })
    }

    /// One healthy indicator row. The rule's statistic runs on across
    /// the rows pushed (a dropout between two rows does not reset it), and
    /// every `block` rows close a block.
    pub fn push(&mut self, values: &[f64]) {
        let d = self.baseline.largest_z(values);
        // the rule's statistic without a threshold (persistence: min of
        // the last n values of d, which exceeds h exactly when n in a row
        // do)
        let s = match (&mut self.state, self.rule) {
            (_, Rule::Persistence { samples }) => self.recent.push(self.rows, d, samples),
            (st, _) => st.step(d, f64::INFINITY),
        };
        self.rows += 1;
        self.block_max = self.block_max.max(s);
        self.calibration_max = self.calibration_max.max(s);
        if self.rows.is_multiple_of(self.block) {
            self.maxima.push(self.block_max);
            self.block_max = f64::NEG_INFINITY;
        }
    }

    /// The calibration for `false_alarms_per_hour`: a Gumbel fit to the
    /// block maxima (at least 20 whole blocks; a last partial block counts
    /// only towards the calibration maximum).
    pub fn finish(self, false_alarms_per_hour: f64) -> Result<Calibration, DetectError> {
        fit_block_maxima(
            BlockMaxima {
                baseline: self.baseline,
                rule: self.rule,
                timing: self.timing,
                maxima: &self.maxima,
                calibration_max: self.calibration_max,
                rows: self.rows,
            },
            false_alarms_per_hour,
        )
    }
}

/// What a per-window fit has seen: one maximum of the rule's statistic per
/// whole block, the largest over every row, and the rows.
struct BlockMaxima<'a> {
    baseline: Baseline,
    rule: Rule,
    timing: MonitorTiming,
    maxima: &'a [f64],
    calibration_max: f64,
    rows: usize,
}

/// The calibration for `false_alarms_per_hour` from block maxima: a Gumbel
/// fit (at least 20 whole blocks; a last partial block counts only towards
/// the calibration maximum).
fn fit_block_maxima(
    seen: BlockMaxima<'_>,
    false_alarms_per_hour: f64,
) -> Result<Calibration, DetectError> {
    let rate = positive("false_alarms_per_hour", false_alarms_per_hour)?;
    let (rule, block_s) = (seen.rule, seen.timing.block_s);
    let maxima = seen.maxima;
    if maxima.len() < 20 {
        return Err(DetectError::Calibration {
            reason: format!(
                "{} blocks of {block_s} s in {} rows; need at least 20 (about {:.0} s of healthy data)",
                maxima.len(),
                seen.rows,
                20.0 * block_s
            ),
        });
    }
    let n = maxima.len() as f64;
    let mean = maxima.iter().sum::<f64>() / n;
    let sd = (maxima.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    if sd.is_nan() || sd <= 0.0 {
        // every block's maximum the same: a CUSUM whose drift is above
        // every healthy value stays at 0, and no extreme-value fit can
        // say how rarely it leaves it
        return Err(DetectError::Calibration {
            reason: format!(
                "the {rule} statistic is {mean} in every block of the healthy data, so its tail cannot be fitted{}",
                match rule {
                    Rule::Cusum { .. } => "; the drift is above every healthy value: choose a smaller one",
                    _ => "",
                }
            ),
        });
    }
    // Gumbel by moments: β = sd √6 / π, u = mean − γ β
    let beta = sd * 6f64.sqrt() / std::f64::consts::PI;
    let u = mean - 0.577_215_664_901_532_9 * beta;
    let p = (rate * block_s / 3600.0).min(0.5);
    let threshold = u - beta * (-(-p).ln_1p()).ln();
    Ok(Calibration {
        baseline: seen.baseline,
        rule,
        threshold: threshold.max(seen.calibration_max),
        false_alarms_per_hour: rate,
        calibration_max: seen.calibration_max,
        hours: seen.rows as f64 / seen.timing.sample_rate_hz / 3600.0,
        timing: seen.timing,
    })
}

/// The immediate rule's fit in one pass over the healthy rows, before
/// their baseline is known: it keeps each block's smallest and largest
/// value of every indicator, and at the end takes each block's largest
/// `|z|` from them. `|x − μ| / σ` grows with `|x − μ|` in floating point
/// too, so the result is [`WindowFit`]'s (run on a second pass against
/// the same baseline) to the bit.
///
/// ```
/// use railfdi_detect::decision::{BaselineBuilder, ImmediateFit, WindowFit};
/// use railfdi_detect::{Rule, Timing};
/// let timing = Timing { sample_rate_hz: 10.0, window_s: 1.0 };
/// let names = vec!["a".to_string(), "b".to_string()];
/// let rows: Vec<[f64; 2]> = (0..2000u64)
///     .map(|k| [((k * 7919) % 101) as f64, ((k * 104_729) % 97) as f64 * 0.1])
///     .collect();
/// let (mut base, mut one_pass) = (BaselineBuilder::new(names.clone()), ImmediateFit::new(&names, timing)?);
/// for r in &rows {
///     base.push(r);
///     one_pass.push(r);
/// }
/// let baseline = base.finish()?;
/// let mut two_pass = WindowFit::new(&names, baseline.clone(), Rule::Immediate, timing)?;
/// rows.iter().for_each(|r| two_pass.push(r));
/// assert_eq!(one_pass.finish(baseline, 0.01)?, two_pass.finish(0.01)?);
/// # Ok::<(), railfdi_detect::DetectError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ImmediateFit {
    names: Vec<String>,
    timing: MonitorTiming,
    block: usize,
    rows: usize,
    /// Smallest and largest value of each indicator in the open block.
    low: Vec<f64>,
    high: Vec<f64>,
    /// The same of every closed block, indicator after indicator.
    closed: Vec<(f64, f64)>,
    /// Of every row.
    all_low: Vec<f64>,
    all_high: Vec<f64>,
}

impl ImmediateFit {
    /// A fit for a detector with indicators `names` and `timing`.
    pub fn new(names: &[String], timing: Timing) -> Result<Self, DetectError> {
        timing.validate()?;
        let timing = MonitorTiming::from(timing);
        let block = (timing.block_s * timing.sample_rate_hz).round().max(1.0) as usize;
        let n = names.len();
        Ok(Self {
            names: names.to_vec(),
            timing,
            block,
            rows: 0,
            low: vec![f64::INFINITY; n],
            high: vec![f64::NEG_INFINITY; n],
            closed: Vec::new(),
            all_low: vec![f64::INFINITY; n],
            all_high: vec![f64::NEG_INFINITY; n],
        })
    }

    /// One healthy indicator row, in the order of the names.
    pub fn push(&mut self, values: &[f64]) {
        for ((lo, hi), x) in self.low.iter_mut().zip(&mut self.high).zip(values) {
            *lo = lo.min(*x);
            *hi = hi.max(*x);
        }
        self.rows += 1;
        if self.rows.is_multiple_of(self.block) {
            self.close_block();
        }
    }

    fn close_block(&mut self) {
        for i in 0..self.low.len() {
            self.closed.push((self.low[i], self.high[i]));
            self.all_low[i] = self.all_low[i].min(self.low[i]);
            self.all_high[i] = self.all_high[i].max(self.high[i]);
        }
        self.low.fill(f64::INFINITY);
        self.high.fill(f64::NEG_INFINITY);
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The calibration for `false_alarms_per_hour` against `baseline`
    /// (of these rows, e.g. from a [`BaselineBuilder`] fed beside it).
    pub fn finish(
        mut self,
        baseline: Baseline,
        false_alarms_per_hour: f64,
    ) -> Result<Calibration, DetectError> {
        if self.names != baseline.names {
            return Err(DetectError::Indicators {
                what: "calibration rows and baseline name different indicators".into(),
            });
        }
        let n = self.names.len();
        // the last partial block counts towards the calibration maximum
        let whole = self.closed.len() / n.max(1);
        if !self.rows.is_multiple_of(self.block) {
            self.close_block();
        }
        let largest = |lo: &[f64], hi: &[f64]| {
            let mut best = 0.0f64;
            for i in 0..n {
                let (m, s) = (baseline.mean[i], baseline.std[i]);
                let z = ((lo[i] - m) / s).abs().max(((hi[i] - m) / s).abs());
                best = best.max(z);
            }
            best
        };
        let (low, high): (Vec<f64>, Vec<f64>) = self.closed.iter().copied().unzip();
        let maxima: Vec<f64> = (0..whole)
            .map(|b| largest(&low[b * n..(b + 1) * n], &high[b * n..(b + 1) * n]))
            .collect();
        let calibration_max = if self.rows == 0 {
            f64::NEG_INFINITY
        } else {
            largest(&self.all_low, &self.all_high)
        };
        fit_block_maxima(
            BlockMaxima {
                baseline,
                rule: Rule::Immediate,
                timing: self.timing,
                maxima: &maxima,
                calibration_max,
                rows: self.rows,
            },
            false_alarms_per_hour,
        )
    }
}

/// Checks that `series` is of the detector a calibration with indicators
/// `names` and `timing` was fitted on.
pub(crate) fn check_series(
    names: &[String],
    timing: &MonitorTiming,
    series: &IndicatorSeries,
) -> Result<(), DetectError> {
    if series.names != names {
        return Err(DetectError::Indicators {
            what: format!(
                "the series has indicators {:?}, the calibration {names:?}",
                series.names
            ),
        });
    }
    if !timing.matches(&series.timing) {
        return Err(DetectError::Indicators {
            what: format!(
                "the series is of a detector at {} Hz with a {} s window, the calibration of one at {} Hz with {} s",
                series.timing.sample_rate_hz,
                series.timing.window_s,
                timing.sample_rate_hz,
                timing.window_s
            ),
        });
    }
    Ok(())
}

/// An alarm raised by a [`WindowMonitor`].
#[derive(Debug, Clone, PartialEq)]
pub struct AlarmEvent {
    /// Frame index of the alarm.
    pub frame: usize,
    /// Time of the alarm, s.
    pub time_s: f64,
    /// The rule's statistic.
    pub statistic: f64,
    /// The indicator with the largest deviation.
    pub indicator: String,
    /// All indicator values at the alarm.
    pub values: Vec<f64>,
}

/// Streaming decision on an indicator stream.
///
/// After an alarm, the next one needs the statistic to stay below the
/// threshold for [`MonitorTiming::rearm_rows`] consecutive rows (one
/// window by default), so one excursion raises one alarm.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowMonitor {
    calibration: Calibration,
    state: RuleState,
    active: bool,
    below: usize,
}

impl WindowMonitor {
    /// A monitor with this calibration, which is checked
    /// ([`Calibration::validate`]).
    pub fn new(calibration: Calibration) -> Result<Self, DetectError> {
        calibration.validate()?;
        Ok(Self {
            state: RuleState::new(calibration.rule)?,
            calibration,
            active: false,
            below: 0,
        })
    }

    /// The calibration.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// Feeds one indicator vector (of frame `frame`); returns an alarm when
    /// the statistic rises above the threshold (once per excursion). A
    /// vector of another length than the baseline's is an error.
    pub fn update(
        &mut self,
        frame: usize,
        values: &[f64],
    ) -> Result<Option<AlarmEvent>, DetectError> {
        Ok(self.update_deviation(frame, values)?.0)
    }

    /// [`WindowMonitor::update`], and the row's deviation.
    fn update_deviation(
        &mut self,
        frame: usize,
        values: &[f64],
    ) -> Result<(Option<AlarmEvent>, f64), DetectError> {
        let n = self.calibration.baseline.names.len();
        if values.len() != n {
            return Err(DetectError::Indicators {
                what: format!("{} indicator values, the calibration has {n}", values.len()),
            });
        }
        let d = self.calibration.baseline.largest_z(values);
        let event = self.advance(d).map(|s| self.alarm(frame, s, values));
        Ok((event, d))
    }

    /// Feeds a row's deviation `d` to the rule; the rule's statistic if
    /// it rises above the threshold here (an alarm).
    #[inline(always)]
    fn advance(&mut self, d: f64) -> Option<f64> {
        let h = self.calibration.threshold;
        let s = self.state.step(d, h);
        let above = s > h;
        let rising = above && !self.active;
        if above {
            self.active = true;
            self.below = 0;
        } else if self.active {
            self.below += 1;
            if self.below > self.calibration.timing.rearm_rows {
                self.active = false;
            }
        }
        rising.then_some(s)
    }

    /// The alarm of the row `values` of frame `frame`, statistic `s`.
    fn alarm(&self, frame: usize, s: f64, values: &[f64]) -> AlarmEvent {
        let baseline = &self.calibration.baseline;
        AlarmEvent {
            frame,
            time_s: frame as f64 / self.calibration.timing.sample_rate_hz,
            statistic: s,
            indicator: baseline.names[baseline.deviation(values).1].clone(),
            values: values.to_vec(),
        }
    }

    /// Every alarm over a series, which must be of the calibrated
    /// detector: the same indicator names and timing.
    pub fn scan(&mut self, series: &IndicatorSeries) -> Result<Vec<AlarmEvent>, DetectError> {
        self.scan_each(series, &mut |_, _| {})
    }

    /// [`WindowMonitor::scan`], handing each row's deviation (the largest |z| of
    /// [`Baseline::deviation`], before the rule) to `each(row, deviation)`
    /// as the monitor forms it: for a caller that reads the deviations too
    /// without forming them again.
    ///
    /// ```
    /// use railfdi_detect::{
    ///     Baseline, Calibration, IndicatorSeries, WindowMonitor, MonitorTiming, Rule, Timing,
    /// };
    /// let timing = Timing { sample_rate_hz: 10.0, window_s: 1.0 };
    /// let baseline = Baseline { names: vec!["a".into()], mean: vec![0.0], std: vec![1.0], rows: 100 };
    /// let calibration = Calibration {
    ///     baseline,
    ///     rule: Rule::Immediate,
    ///     threshold: 3.0,
    ///     false_alarms_per_hour: 0.01,
    ///     calibration_max: 2.5,
    ///     hours: 1.0,
    ///     timing: MonitorTiming::from(timing),
    /// };
    /// let mut series = IndicatorSeries::new(vec!["a".into()], timing);
    /// for (k, x) in [0.5, -1.0, 4.0, 2.0].into_iter().enumerate() {
    ///     series.push_row(10 + k, 50.0, &[x]);
    /// }
    /// let mut deviations = Vec::new();
    /// let alarms = WindowMonitor::new(calibration)?.scan_each(&series, &mut |r, d| deviations.push((r, d)))?;
    /// assert_eq!(deviations, [(0, 0.5), (1, 1.0), (2, 4.0), (3, 2.0)]);
    /// assert_eq!(alarms.len(), 1);
    /// assert_eq!(alarms[0].frame, 12);
    /// # Ok::<(), railfdi_detect::DetectError>(())
    /// ```
    pub fn scan_each(
        &mut self,
        series: &IndicatorSeries,
        each: &mut impl FnMut(usize, f64),
    ) -> Result<Vec<AlarmEvent>, DetectError> {
        check_series(
            &self.calibration.baseline.names,
            &self.calibration.timing,
            series,
        )?;
        // the series has the calibration's indicators, so every row is as
        // long as the baseline
        let mut alarms = Vec::new();
        for (r, (values, frame)) in series
            .values
            .chunks_exact(series.names.len())
            .zip(&series.index)
            .enumerate()
        {
            let d = self.calibration.baseline.largest_z(values);
            if let Some(s) = self.advance(d) {
                alarms.push(self.alarm(*frame, s, values));
            }
            each(r, d);
        }
        Ok(alarms)
    }

    /// Forgets the rule's memory.
    pub fn reset(&mut self) {
        self.state.reset();
        self.active = false;
        self.below = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::{BaselineBuilder, Calibration, Rule, SlidingMin};
    use crate::config::Timing;
    use crate::detector::IndicatorSeries;
    use crate::DetectError;
    use proptest::prelude::*;

    /// 600 s at 10 Hz of two indicators, a deterministic wobble of ±1.
    fn wobble() -> IndicatorSeries {
        let timing = Timing {
            sample_rate_hz: 10.0,
            window_s: 1.0,
        };
        let mut s = IndicatorSeries::new(vec!["a".into(), "b".into()], timing);
        for k in 0..6000 {
            let t = k as f64;
            s.push_row(k, 50.0, &[(0.37 * t).sin(), (0.23 * t).cos()]);
        }
        s.frames = 6000;
        s
    }

    #[test]
    fn scan_each_hands_on_every_row_s_deviation_and_the_alarms_of_scan() {
        let series = wobble();
        let baseline = super::Baseline {
            names: series.names.clone(),
            mean: vec![0.1, -0.1],
            std: vec![0.4, 0.5],
            rows: 6000,
        };
        for rule in [
            Rule::Immediate,
            Rule::Persistence { samples: 3 },
            Rule::Cusum { drift: 0.5 },
        ] {
            let calibration = Calibration {
                baseline: baseline.clone(),
                rule,
                threshold: 2.0,
                false_alarms_per_hour: 0.01,
                calibration_max: 1.5,
                hours: 1.0,
                timing: series.timing.into(),
            };
            let alarms = super::WindowMonitor::new(calibration.clone())
                .expect("valid")
                .scan(&series)
                .expect("scan");
            let mut rows = Vec::new();
            let each = super::WindowMonitor::new(calibration)
                .expect("valid")
                .scan_each(&series, &mut |r, d| rows.push((r, d)))
                .expect("scan");
            assert!(!alarms.is_empty(), "{rule:?} raises alarms on this wobble");
            assert_eq!(each, alarms);
            // each alarm names the first indicator of the largest |z|
            for a in &alarms {
                let worst = baseline.deviation(&a.values).1;
                assert_eq!(a.indicator, baseline.names[worst], "{rule:?}");
                assert_eq!(a.values, series.row(a.frame));
            }
            assert!(alarms.iter().any(|a| a.indicator == "b"), "{rule:?}");
            assert_eq!(rows.len(), series.len());
            for (k, (r, d)) in rows.into_iter().enumerate() {
                assert_eq!(r, k);
                assert_eq!(d.to_bits(), baseline.deviation(series.row(r)).0.to_bits());
            }
        }
    }

    proptest! {
        /// The statistic and its indicator, taken eight at a time, are
        /// what one pass over the indicators gives: the first largest |z|,
        /// the last NaN if there is one, over as many indicators as the
        /// shortest of values, means and deviations.
        #[test]
        fn the_deviation_is_the_first_largest_z(
            values in proptest::collection::vec(
                prop_oneof![8 => -5.0f64..5.0, 1 => Just(f64::NAN), 1 => Just(1.0)],
                0..21,
            ),
            mean in proptest::collection::vec(prop_oneof![4 => -1.0f64..1.0, 1 => Just(0.0)], 0..21),
            std in proptest::collection::vec(0.1f64..3.0, 0..21),
        ) {
            let baseline = super::Baseline {
                names: Vec::new(),
                mean: mean.clone(),
                std: std.clone(),
                rows: 2,
            };
            let mut want = (0.0f64, 0usize);
            for (i, ((v, m), s)) in values.iter().zip(&mean).zip(&std).enumerate() {
                let z = ((v - m) / s).abs();
                if z > want.0 || z.is_nan() {
                    want = (z, i);
                }
            }
            let got = baseline.deviation(&values);
            prop_assert_eq!((got.0.to_bits(), got.1), (want.0.to_bits(), want.1));
            // the statistic alone, four lanes at a time, NaN included
            prop_assert_eq!(baseline.largest_z(&values).to_bits(), want.0.to_bits());
        }

        /// Welford's one-pass update against the textbook two passes (the
        /// mean, then the squared deviations from it), on indicators with a
        /// large offset where a naive sum of squares would lose every digit.
        #[test]
        fn the_one_pass_baseline_is_the_two_pass_one(
            offset in -1e6f64..1e6,
            xs in proptest::collection::vec(-1.0f64..1.0, 2..400),
        ) {
            let mut b = BaselineBuilder::new(vec!["x".into()]);
            for x in &xs {
                b.push(&[offset + x]);
            }
            let got = b.finish().expect("two rows or more");
            let n = xs.len() as f64;
            let mean = xs.iter().map(|x| offset + x).sum::<f64>() / n;
            let var = xs.iter().map(|x| (offset + x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            prop_assert_eq!(got.rows, xs.len());
            prop_assert!((got.mean[0] - mean).abs() <= 1e-12 * offset.abs().max(1.0));
            // the deviations are O(1) around an offset of up to 1e6: the
            // spread is known to ~1e-10 relative either way
            prop_assert!(
                (got.std[0] - var.sqrt()).abs() <= 1e-8 * var.sqrt().max(1e-3),
                "{} against {}", got.std[0], var.sqrt()
            );
        }
    }

    #[test]
    fn one_row_is_not_a_baseline() {
        let mut b = BaselineBuilder::new(vec!["x".into()]);
        b.push(&[1.0]);
        assert!(matches!(b.finish(), Err(DetectError::Calibration { .. })));
    }

    #[test]
    fn a_cusum_that_never_leaves_zero_is_refused_not_given_a_zero_threshold() {
        // |z| of a ±1 wobble stays below 2 σ: a drift of 5 keeps the CUSUM
        // at 0 in every block
        match Calibration::fit(&wobble(), Rule::Cusum { drift: 5.0 }, 0.01) {
            Err(DetectError::Calibration { reason }) => {
                assert!(reason.contains("choose a smaller one"), "{reason}")
            }
            other => panic!("{other:?}"),
        }
        // with a drift inside the healthy range it fits
        let c = Calibration::fit(&wobble(), Rule::Cusum { drift: 1.0 }, 0.01).expect("fits");
        assert!(c.threshold > 0.0 && c.threshold.is_finite());
    }

    proptest! {
        /// The deque agrees with the minimum taken over the window itself.
        #[test]
        fn sliding_min_is_the_minimum_of_the_last_n(
            xs in proptest::collection::vec(-1e3f64..1e3, 1..200),
            n in 1usize..40,
        ) {
            let mut m = SlidingMin::default();
            for (i, &x) in xs.iter().enumerate() {
                let want = xs[(i + 1).saturating_sub(n)..=i]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                prop_assert_eq!(m.push(i, x, n), want);
            }
        }
    }
}
