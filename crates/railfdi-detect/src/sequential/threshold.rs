//! Thresholds from the in-control run length, by resampling healthy
//! blocks.
//!
//! The blocks are one detector window apart, so they do not overlap and
//! their noise is close to independent. The statistic is run over a long
//! stream of healthy blocks resampled with replacement (their increments,
//! each computed against a schedule fitted without its fold, see [`super::SequentialCalibration::fit`], so the
//! baseline's own estimation error is in them; optionally in runs of
//! consecutive blocks, the moving block bootstrap, to keep what persists
//! over neighbouring blocks), and the number of excursions
//! (alarms, counted as the monitor counts them) is counted for a grid of
//! thresholds. The target count is the target rate times the stream's
//! duration. Where the stream holds at least [`MIN_COUNT`] excursions at
//! the target it is interpolated (log-linearly between grid points);
//! otherwise the tail is extrapolated: for a CUSUM-type statistic the
//! in-control run length grows exponentially with the threshold (Lorden;
//! Siegmund's approximation), so `ln N(h)` is fitted by a straight line
//! over the thresholds with [`MIN_COUNT`] to [`TAIL_MAX_COUNT`] excursions
//! and solved for the target. Hotelling's `T²` has no memory, so
//! resampling adds nothing to its tail: its excursions are counted the
//! same way on the cross-fitted healthy values in time order (over up to a
//! fifth of them for the tail), or, where too few are left for the fit,
//! its threshold is the quantile of those values at the target
//! probability per block, extrapolated along an exponential tail fitted to
//! their upper 30 % (the tail of a χ²-like variable is exponential)
//! ([`exceedance_threshold`]).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::statistic::{Excursions, Recursion, Statistic};
use crate::error::DetectError;

/// Fewest excursions a count is trusted with.
pub const MIN_COUNT: usize = 10;
/// Most excursions of a grid point used in the tail fit.
pub const TAIL_MAX_COUNT: usize = 300;
const GRID: usize = 160;

/// How a threshold was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThresholdMethod {
    /// The resampled stream holds the target count: interpolated.
    Interpolated,
    /// Extrapolated along the fitted exponential tail
    /// `N(h) ∝ exp(−h / decay)`.
    ExponentialTail {
        /// Threshold increase per factor e fewer excursions.
        decay: f64,
    },
    /// The GLR's likelihood bound, the GLR's threshold wherever the
    /// resampled stream does not ask for a higher one (its statistic rose
    /// too seldom for a fit, or the fit lies below the bound): each
    /// hypothesis' CUSUM of a
    /// log-likelihood ratio, started at 0, reaches `h` before returning to
    /// 0 with probability at most `e^{−h}` when the healthy whitened vector
    /// is standard normal (Wald's inequality: `e^S` is a non-negative
    /// martingale), and a new start happens at most once per block, so
    /// `h = ln(hypotheses · blocks per hour / target)`.
    LikelihoodBound {
        /// Hypotheses of the GLR.
        hypotheses: usize,
    },
}

/// The GLR's likelihood bound: the threshold at which `hypotheses` LLR
/// CUSUMs over blocks of `block_s` raise at most `per_hour` false alarms
/// per hour under the healthy model.
pub(crate) fn likelihood_bound(hypotheses: usize, block_s: f64, per_hour: f64) -> f64 {
    (hypotheses.max(1) as f64 * 3600.0 / block_s / per_hour)
        .ln()
        .max(0.0)
}

impl std::fmt::Display for ThresholdMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ThresholdMethod::Interpolated => f.write_str("interpolated"),
            ThresholdMethod::ExponentialTail { decay } => write!(f, "exponential-tail:{decay}"),
            ThresholdMethod::LikelihoodBound { hypotheses } => {
                write!(f, "likelihood-bound:{hypotheses}")
            }
        }
    }
}

impl std::str::FromStr for ThresholdMethod {
    type Err = DetectError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || DetectError::UnknownName {
            what: "threshold method",
            value: s.to_string(),
            expected:
                "interpolated, exponential-tail:DECAY (DECAY > 0) or likelihood-bound:N (N >= 1)",
        };
        match s.trim().split_once(':') {
            None if s.trim() == "interpolated" => Ok(ThresholdMethod::Interpolated),
            Some(("likelihood-bound", n)) => match n.trim().parse::<usize>() {
                Ok(hypotheses) if hypotheses >= 1 => {
                    Ok(ThresholdMethod::LikelihoodBound { hypotheses })
                }
                _ => Err(bad()),
            },
            Some(("exponential-tail", d)) => {
                let decay: f64 = d.trim().parse().map_err(|_| bad())?;
                if decay.is_finite() && decay > 0.0 {
                    Ok(ThresholdMethod::ExponentialTail { decay })
                } else {
                    Err(bad())
                }
            }
            _ => Err(bad()),
        }
    }
}

/// The threshold exceeded by a share `p` of `values` (independent blocks):
/// the empirical quantile where at least [`MIN_COUNT`] values lie above it;
/// otherwise extrapolated along `ln P(x > h) = a − h / decay`, fitted by
/// least squares to the upper 30 % of the values (at least [`MIN_COUNT`]).
pub(crate) fn exceedance_threshold(values: &[f64], p: f64) -> Result<ThresholdFit, DetectError> {
    let n = values.len();
    if n < 2 * MIN_COUNT {
        return Err(DetectError::Calibration {
            reason: format!("{n} healthy blocks; need at least {}", 2 * MIN_COUNT),
        });
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let above = p * n as f64;
    if above >= MIN_COUNT as f64 {
        let k = (above.floor() as usize).min(n - 1);
        return Ok(ThresholdFit {
            threshold: sorted[k],
            method: ThresholdMethod::Interpolated,
        });
    }
    let m = ((0.3 * n as f64) as usize).max(MIN_COUNT).min(n - 1);
    // rank i (1-based) of the i-th largest: P(x > sorted[i-1]) ≈ (i - 0.5)/n
    let pts: Vec<(f64, f64)> = (1..=m)
        .map(|i| (sorted[i - 1], ((i as f64 - 0.5) / n as f64).ln()))
        .collect();
    let k = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / k, b + y / k));
    let sxx: f64 = pts.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let slope = sxy / sxx;
    if !(slope < 0.0 && slope.is_finite()) {
        return Err(DetectError::Calibration {
            reason: "the healthy statistic's upper tail does not fall; cannot place a threshold"
                .into(),
        });
    }
    Ok(ThresholdFit {
        threshold: mx + (p.ln() - my) / slope,
        method: ThresholdMethod::ExponentialTail {
            decay: -1.0 / slope,
        },
    })
}

/// `P(X <= k)` for `X ~ Poisson(lambda)`.
fn poisson_cdf(k: usize, lambda: f64) -> f64 {
    if lambda <= 0.0 {
        return 1.0;
    }
    // terms e^{-λ} λ^i / i!, summed in log space
    let mut log_term = -lambda;
    let mut sum = log_term.exp();
    for i in 1..=k {
        log_term += lambda.ln() - (i as f64).ln();
        sum += log_term.exp();
    }
    sum.min(1.0)
}

/// Exact (Garwood) interval of a Poisson mean at `confidence` from a count
/// `k`: the means at which `P(X >= k)` and `P(X <= k)` are each
/// `(1 − confidence)/2` (the lower limit 0 for `k = 0`).
pub fn poisson_interval(k: usize, confidence: f64) -> (f64, f64) {
    let tail = 0.5 * (1.0 - confidence);
    // the λ at which `rises(λ)` (increasing in λ) reaches `target`
    let bisect = |rises: &dyn Fn(f64) -> f64, target: f64| {
        let (mut lo, mut hi) = (0.0f64, 10.0 + 10.0 * k as f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if rises(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    // upper: P(X <= k) = tail; lower: P(X >= k) = tail
    let upper = bisect(&|l| 1.0 - poisson_cdf(k, l), 1.0 - tail);
    let lower = if k == 0 {
        0.0
    } else {
        bisect(&|l| 1.0 - poisson_cdf(k - 1, l), tail)
    };
    (lower, upper)
}

/// A fitted threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ThresholdFit {
    pub(crate) threshold: f64,
    pub(crate) method: ThresholdMethod,
}

/// Fewest blocks, nearest in speed, a speed-held run draws from.
pub const SPEED_HELD_NEIGHBOURS: usize = 10;
/// A speed-held run draws from every block within this of its speed, m/s
/// (at least [`SPEED_HELD_NEIGHBOURS`] of them).
pub const SPEED_HELD_HALF_WIDTH_MPS: f64 = 1.0;

/// How the resampled stream follows the healthy blocks.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Runs<'a> {
    /// Runs of consecutive blocks in time (the moving block bootstrap).
    InTime,
    /// Each run at one speed, drawn uniformly over the blocks' range, its
    /// blocks drawn with replacement from those within
    /// [`SPEED_HELD_HALF_WIDTH_MPS`] of it (at least the
    /// [`SPEED_HELD_NEIGHBOURS`] nearest): a vehicle holding a speed,
    /// whatever share of the healthy record was run there. `speeds` holds
    /// each block's.
    SpeedHeld { speeds: &'a [f64] },
}

/// The statistic over a stream of `length` blocks resampled from
/// `increments` (`width` values per block, in time order) in runs of
/// `run` blocks: consecutive in time starting at random (the moving block
/// bootstrap), so what persists over neighbouring blocks persists in the
/// stream too, or held at one speed ([`Runs::SpeedHeld`]), so a baseline
/// error at a speed persists as it does while a vehicle holds that speed.
pub(crate) fn resampled_stream(
    statistic: Statistic,
    increments: &[f64],
    width: usize,
    length: usize,
    run: usize,
    runs: Runs<'_>,
    seed: u64,
) -> Vec<f64> {
    let mut recursion = Recursion::new(statistic, width);
    resampled_indices(increments.len() / width, length, run, runs, seed)
        .enumerate()
        .map(|(k, j)| recursion.step(&increments[j * width..(j + 1) * width], k).0)
        .collect()
}

/// The block indices of [`resampled_stream`]: `length` draws from
/// `blocks` blocks in runs of `run`.
pub(crate) fn resampled_indices<'a>(
    blocks: usize,
    length: usize,
    run: usize,
    runs: Runs<'a>,
    seed: u64,
) -> impl Iterator<Item = usize> + 'a {
    let run = run.clamp(1, blocks.max(1));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // speed-held: block indices by speed
    let (speeds, by_speed): (&[f64], Vec<usize>) = match runs {
        Runs::InTime => (&[], Vec::new()),
        Runs::SpeedHeld { speeds } => {
            let mut order: Vec<usize> = (0..blocks.min(speeds.len())).collect();
            order.sort_by(|&a, &b| speeds[a].total_cmp(&speeds[b]));
            (speeds, order)
        }
    };
    let near = SPEED_HELD_NEIGHBOURS.clamp(1, by_speed.len().max(1));
    let (mut start, mut end) = (0, 0);
    (0..length).map(move |k| {
        if by_speed.is_empty() {
            if k % run == 0 {
                start = rng.random_range(0..=blocks - run);
            }
            return start + k % run;
        }
        if k % run == 0 {
            let (lo, hi) = (speeds[by_speed[0]], speeds[by_speed[by_speed.len() - 1]]);
            let v = lo + (hi - lo) * rng.random::<f64>();
            // blocks slower than `x`, and at most as fast as `x`
            let below = |x: f64| by_speed.partition_point(|&i| speeds[i] < x);
            let upto = |x: f64| by_speed.partition_point(|&i| speeds[i] <= x);
            (start, end) = (
                below(v - SPEED_HELD_HALF_WIDTH_MPS),
                upto(v + SPEED_HELD_HALF_WIDTH_MPS),
            );
            if end - start < near {
                start = below(v).saturating_sub(near / 2).min(by_speed.len() - near);
                end = start + near;
            }
        }
        by_speed[rng.random_range(start..end)]
    })
}

/// Excursions of `stream` above `h`, counted as the monitor counts alarms.
pub(crate) fn excursions(stream: &[f64], h: f64, rearm: usize) -> usize {
    let mut e = Excursions::new(rearm);
    stream
        .iter()
        .filter(|s| e.step(**s > h) == Some(super::statistic::Edge::Rise))
        .count()
}

/// The threshold at which `stream` (blocks of `block_s`) raises
/// `per_hour` excursions per hour.
///
/// `tail_max`: the most excursions of a grid point used in the tail fit.
pub(crate) fn fit_threshold(
    stream: &[f64],
    block_s: f64,
    per_hour: f64,
    rearm: usize,
    tail_max: usize,
) -> Result<ThresholdFit, DetectError> {
    let hours = stream.len() as f64 * block_s / 3600.0;
    let target = per_hour * hours;
    let mut copy = stream.to_vec();
    let middle = copy.len() / 2;
    let lo = *copy.select_nth_unstable_by(middle, f64::total_cmp).1;
    let hi = stream.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return Err(DetectError::Calibration {
            reason: "the healthy statistic does not vary; cannot place a threshold".into(),
        });
    }
    let grid: Vec<(f64, usize)> = (0..GRID)
        .map(|i| {
            let h = lo + (hi - lo) * i as f64 / (GRID - 1) as f64;
            (h, excursions(stream, h, rearm))
        })
        .collect();
    // below the threshold with the most excursions they merge (the count
    // rises with the threshold); the target is found beyond it
    let peak = grid
        .iter()
        .enumerate()
        .max_by_key(|(_, (_, n))| *n)
        .map_or(0, |(i, _)| i);
    if target > grid[peak].1 as f64 {
        return Err(DetectError::Calibration {
            reason: format!(
                "a target of {per_hour} false alarms per hour is more than the healthy statistic raises at any threshold ({:.1} per hour at most)",
                grid[peak].1 as f64 / hours
            ),
        });
    }
    if target >= MIN_COUNT as f64 {
        for w in grid[peak..].windows(2) {
            let ((h0, n0), (h1, n1)) = (w[0], w[1]);
            if n0 as f64 >= target && (n1 as f64) < target {
                let (l0, l1) = ((n0 as f64).ln(), (n1.max(1) as f64).ln());
                let t = if l0 > l1 {
                    (l0 - target.ln()) / (l0 - l1)
                } else {
                    0.0
                };
                return Ok(ThresholdFit {
                    threshold: h0 + t * (h1 - h0),
                    method: ThresholdMethod::Interpolated,
                });
            }
        }
    }
    let tail: Vec<(f64, f64)> = grid[peak..]
        .iter()
        .filter(|(_, n)| (MIN_COUNT..=tail_max.max(MIN_COUNT)).contains(n))
        .map(|(h, n)| (*h, (*n as f64).ln()))
        .collect();
    if tail.len() < 3 {
        return Err(DetectError::Calibration {
            reason: format!(
                "the healthy statistic has {} thresholds with {MIN_COUNT} to {tail_max} alarms; need 3 for the tail fit (more healthy running)",
                tail.len()
            ),
        });
    }
    let m = tail.len() as f64;
    let (sx, sy) = tail
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / m, sy / m);
    let sxx: f64 = tail.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = tail.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let slope = sxy / sxx;
    // a plateau of equal counts (every excursion of the stream reaching
    // past the tail's thresholds) leaves a slope of rounding error, whose
    // extrapolation is no threshold at all: the count must halve at least
    // over the tail
    let fall = tail
        .iter()
        .map(|(_, y)| *y)
        .fold(f64::NEG_INFINITY, f64::max)
        - tail.iter().map(|(_, y)| *y).fold(f64::INFINITY, f64::min);
    if !(slope < 0.0 && slope.is_finite()) || fall < std::f64::consts::LN_2 {
        return Err(DetectError::Calibration {
            reason:
                "the alarm count of the resampled healthy stream does not fall with the threshold"
                    .into(),
        });
    }
    Ok(ThresholdFit {
        threshold: mx + (target.ln() - my) / slope,
        method: ThresholdMethod::ExponentialTail {
            decay: -1.0 / slope,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sequential::test_unit;

    #[test]
    fn speed_held_runs_stay_at_one_speed_and_weigh_speeds_evenly() {
        // 900 blocks at 50 m/s and 100 spread over 30-70 m/s
        let speeds: Vec<f64> = (0..1000)
            .map(|k| {
                if k % 10 == 0 {
                    30.0 + 40.0 * (k / 10) as f64 / 99.0
                } else {
                    50.0
                }
            })
            .collect();
        let run = 30;
        let draws: Vec<usize> =
            resampled_indices(1000, 300_000, run, Runs::SpeedHeld { speeds: &speeds }, 3).collect();
        for chunk in draws.chunks(run) {
            // one run: blocks within 1 m/s of one speed, or the 10 nearest
            let (lo, hi) = chunk.iter().fold((f64::MAX, f64::MIN), |(a, b), &j| {
                (a.min(speeds[j]), b.max(speeds[j]))
            });
            assert!(hi - lo <= 10.0 * 40.0 / 99.0 + 1e-9, "{lo}..{hi}");
        }
        // at one speed throughout: every block, as independent resampling
        let same = vec![50.0; 1000];
        let held: Vec<usize> =
            resampled_indices(1000, 100_000, run, Runs::SpeedHeld { speeds: &same }, 3).collect();
        let mut seen = vec![false; 1000];
        for &j in &held {
            seen[j] = true;
        }
        assert!(seen.iter().all(|&s| s));
        // the share of draws away from 50 m/s follows the speed range
        // (about 38 of 40 m/s), not the record (10 %)
        let away = draws.iter().filter(|&&j| speeds[j] != 50.0).count() as f64;
        let share = away / draws.len() as f64;
        assert!((0.85..0.97).contains(&share), "{share}");
        // in time: consecutive runs, every block's share as in the record
        let draws: Vec<usize> = resampled_indices(1000, 300_000, run, Runs::InTime, 3).collect();
        for chunk in draws.chunks(run) {
            assert!(chunk.windows(2).all(|w| w[1] == w[0] + 1), "{chunk:?}");
        }
        let away = draws.iter().filter(|&&j| speeds[j] != 50.0).count() as f64;
        assert!((away / draws.len() as f64 - 0.1).abs() < 0.01);
    }

    #[test]
    fn an_exponential_stream_gets_the_analytic_threshold() {
        // independent Exp(1) values, no memory: P(x > h) = e^{-h}; with a
        // re-arm of one block an excursion starts at a block above h after
        // one below, rate e^{-h}(1 - e^{-h}) per block
        let mut state = 99u64;
        let stream: Vec<f64> = (0..400_000).map(|_| -test_unit(&mut state).ln()).collect();
        // blocks of 1 s: 111 h; 36 per hour is e^{-h} ≈ 0.01 per block
        let fit = fit_threshold(&stream, 1.0, 36.0, 1, TAIL_MAX_COUNT).expect("fits");
        assert_eq!(fit.method, ThresholdMethod::Interpolated);
        let exact = -(0.01f64).ln();
        assert!((fit.threshold - exact).abs() < 0.08, "{}", fit.threshold);
        // 0.036 per hour, 1e-5 per block: beyond the stream, extrapolated
        let fit = fit_threshold(&stream, 1.0, 0.036, 1, TAIL_MAX_COUNT).expect("fits");
        let ThresholdMethod::ExponentialTail { decay } = fit.method else {
            panic!("{:?}", fit.method)
        };
        assert!((decay - 1.0).abs() < 0.2, "{decay}");
        let exact = -(1e-5f64).ln();
        assert!((fit.threshold - exact).abs() < 0.5, "{}", fit.threshold);
    }

    #[test]
    fn the_likelihood_bound_holds_for_gaussian_llr_cusums() {
        // one hypothesis with whitened change 2: increments N(-2, 4); the
        // bound for 3600 alarms per hour of 1 s blocks (1 per block) is 0,
        // for 0.36 per hour ln(1e4); the measured rate must not exceed it
        let mut state = 5u64;
        let mut gauss = || {
            let (a, b) = (test_unit(&mut state), test_unit(&mut state));
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        };
        let increments: Vec<f64> = (0..2_000_000).map(|_| -2.0 + 2.0 * gauss()).collect();
        let mut r = Recursion::new(Statistic::Glr, 1);
        let stream: Vec<f64> = increments
            .iter()
            .enumerate()
            .map(|(k, x)| r.step(&[*x], k).0)
            .collect();
        let h = likelihood_bound(1, 1.0, 36.0);
        assert!((h - 100f64.ln()).abs() < 1e-12);
        let n = excursions(&stream, h, 1) as f64;
        // bound: 2e6 / 100 = 20 000; the true rate is lower (overshoot)
        assert!(n <= 20_000.0 && n > 2_000.0, "{n}");
    }

    #[test]
    fn the_exceedance_tail_of_exponential_values_is_found() {
        let mut state = 3u64;
        let values: Vec<f64> = (0..2000).map(|_| -test_unit(&mut state).ln()).collect();
        // 1 % of 2000 is 20 values: empirical
        let fit = exceedance_threshold(&values, 0.01).expect("fits");
        assert_eq!(fit.method, ThresholdMethod::Interpolated);
        assert!(
            (fit.threshold - 100f64.ln()).abs() < 0.3,
            "{}",
            fit.threshold
        );
        // 1e-6: extrapolated, exact ln(1e6) = 13.8
        let fit = exceedance_threshold(&values, 1e-6).expect("fits");
        assert!((fit.threshold - 1e6f64.ln()).abs() < 1.5, "{:?}", fit);
    }

    #[test]
    fn poisson_intervals_match_the_chi_square_values() {
        // Garwood limits chi2(0.025; 2k)/2 and chi2(0.975; 2k+2)/2: for
        // k = 0 the upper is -ln(0.025); for k = 10, 4.795389 and 18.390356
        let (lo, hi) = poisson_interval(0, 0.95);
        assert_eq!(lo, 0.0);
        assert!((hi + 0.025f64.ln()).abs() < 1e-9, "{hi}");
        let (lo, hi) = poisson_interval(10, 0.95);
        assert!((lo - 4.795_389).abs() < 1e-5, "{lo}");
        assert!((hi - 18.390_356).abs() < 1e-5, "{hi}");
    }

    #[test]
    fn a_plateau_of_equal_counts_is_no_tail_to_extrapolate() {
        // 400 small excursions, then 12 straight to 1000 and back: every
        // threshold between the small ones and the top counts the same 12
        let mut stream = vec![0.0; 100_000];
        for k in 0..400 {
            stream[10 + 200 * k] = 1.0;
        }
        for k in 0..12 {
            stream[105 + 6000 * k] = 1000.0;
        }
        let e = fit_threshold(&stream, 2.0, 0.01, 1, TAIL_MAX_COUNT).expect_err("a plateau");
        assert!(e.to_string().contains("does not fall"), "{e}");
    }

    #[test]
    fn methods_parse_and_print() {
        for m in [
            ThresholdMethod::Interpolated,
            ThresholdMethod::ExponentialTail { decay: 1.25 },
            ThresholdMethod::LikelihoodBound { hypotheses: 24 },
        ] {
            assert_eq!(m.to_string().parse::<ThresholdMethod>().expect("parses"), m);
        }
        assert!("exponential-tail:-1".parse::<ThresholdMethod>().is_err());
    }
}
