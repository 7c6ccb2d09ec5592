//! The per-window threshold against its target rate on an exact
//! extreme-value case: an indicator whose block maxima are Gumbel by
//! construction, so the fit's quantile, its block length and its rate
//! conversion can be checked exactly, and enough healthy hours monitored
//! to tell 0.01 false alarms per hour from 0.1.
//!
//! The indicator, sampled at 10 Hz with a 1 s window (blocks of 2 s, 20
//! rows), is `±r` with a random sign and `r = u - β ln(-20 ln U)`, `U`
//! uniform: the largest `r` of 20 rows is then Gumbel(`u`, `β`) exactly
//! (`P(max ≤ x) = P(r ≤ x)^20 = exp(-e^{-(x-u)/β})`), and with `u = 10 β`
//! `r` is positive but for a chance below `e^{-e^{10}}`. A row's `|z|`
//! is `r` over the healthy standard deviation, so the block maxima the
//! fit sees are Gumbel too.

use railfdi_detect::{Calibration, IndicatorSeries, Rule, Timing, WindowMonitor};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const U: f64 = 10.0;
const BETA: f64 = 1.0;
const ROWS_PER_BLOCK: f64 = 20.0;
const TIMING: Timing = Timing {
    sample_rate_hz: 10.0,
    window_s: 1.0,
};

fn row(rng: &mut ChaCha8Rng) -> f64 {
    let uniform: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let r = U - BETA * (-ROWS_PER_BLOCK * uniform.ln()).ln();
    if rng.random::<bool>() {
        r
    } else {
        -r
    }
}

/// `P(r > x)` for one row: `1 - G(x)^(1/20)`.
fn row_exceeds(x: f64) -> f64 {
    -(-(-(x - U) / BETA).exp() / ROWS_PER_BLOCK).exp_m1()
}

fn healthy(hours: f64, rng: &mut ChaCha8Rng) -> IndicatorSeries {
    let mut s = IndicatorSeries::new(vec!["x".into()], TIMING);
    let rows = (hours * 3600.0 * TIMING.sample_rate_hz) as usize;
    for k in 0..rows {
        s.push_row(k, 50.0, &[row(rng)]);
    }
    s
}

#[test]
fn the_per_window_threshold_keeps_its_target_rate_on_gumbel_block_maxima() {
    let mut rng = ChaCha8Rng::seed_from_u64(2009);
    for target in [0.01, 0.1] {
        // two hours of calibration: 3600 block maxima
        let cal = Calibration::fit(&healthy(2.0, &mut rng), Rule::Immediate, target)
            .expect("a calibration");
        // the rate its threshold gives, exactly: a row alarms when
        // |x - mean| > h sd, on either side of the healthy mean
        let (mean, sd, h) = (cal.baseline.mean[0], cal.baseline.std[0], cal.threshold);
        let per_row = 0.5 * (row_exceeds(h * sd - mean) + row_exceeds(h * sd + mean));
        let exact_per_hour = per_row * 3600.0 * TIMING.sample_rate_hz;
        assert!(
            (0.6..=1.6).contains(&(exact_per_hour / target)),
            "target {target}/h, the threshold {h:.4} gives {exact_per_hour:.5}/h"
        );
        // and the monitor, on 400 fresh hours: 4 alarms expected at
        // 0.01/h, 40 at 0.1/h (a threshold ten times too loose at 0.01/h
        // would give about 40, and more than 12 with odds 1 in 10^8)
        let mut monitor = WindowMonitor::new(cal).expect("valid");
        let rows = (400.0 * 3600.0 * TIMING.sample_rate_hz) as usize;
        let mut alarms = 0usize;
        for k in 0..rows {
            if monitor
                .update(k, &[row(&mut rng)])
                .expect("one value")
                .is_some()
            {
                alarms += 1;
            }
        }
        let expected = 400.0 * exact_per_hour;
        eprintln!(
            "target {target}/h: threshold {h:.4} gives {exact_per_hour:.5}/h exactly; {alarms} alarms in 400 h ({expected:.1} expected)"
        );
        let (lo, hi) = if target < 0.05 { (0, 12) } else { (22, 62) };
        assert!(
            (lo..=hi).contains(&alarms),
            "target {target}/h: {alarms} alarms in 400 h, {expected:.1} expected"
        );
    }
}
