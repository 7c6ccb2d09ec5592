//! Properties: streaming equals batch or direct recomputation on every
//! sample, FFT and direct correlation agree, |C| <= 1, relative variances
//! sum to 4, corner maps invert, drift stays below 1e-9 over 10^7 samples.

use proptest::prelude::*;
use railfdi_signal::ccf::{coefficient_direct, SlidingCcf, SpeedAlignedCcf};
use railfdi_signal::correlate::{cross_correlation, cross_correlation_direct};
use railfdi_signal::resample::resample_to_distance;
use railfdi_signal::rv::relative_variance;
use railfdi_signal::sliding::{two_pass_variance, SlidingMoments, SlidingMoments4};
use railfdi_signal::SignalError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn signal(seed: u64, n: usize, scale: f64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| scale * <StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut rng))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn sliding_ccf_equals_direct_on_every_sample(
        seed in 0u64..1000, window in 8usize..120, lag in 0i64..7, scale in 1e-3f64..1e3,
    ) {
        let lag = lag.min(window as i64 - 1);
        let n = 3 * window + 40;
        let x = signal(seed, n, scale);
        let y = signal(seed + 7, n, 1.0);
        let z: Vec<f64> = x.iter().zip(&y).map(|(a, b)| 0.5 * a + b).collect();
        let lags = [-lag, 0, lag];
        let mut ccf = SlidingCcf::new(window, 3, &[(0, 1), (0, 2), (1, 2)], &lags).expect("valid");
        let chans = [&x, &y, &z];
        let mut out = vec![0.0; 9];
        for k in 0..n {
            ccf.push(&[x[k], y[k], z[k]]).expect("finite");
            if ccf.coefficients_into(&mut out) {
                for (p, (a, b)) in [(0, 1), (0, 2), (1, 2)].iter().enumerate() {
                    for (l, m) in lags.iter().enumerate() {
                        let want = coefficient_direct(chans[*a], chans[*b], window, *m, k).expect("defined");
                        let got = out[p * 3 + l];
                        prop_assert!((got - want).abs() < 1e-10, "k {} pair {} lag {}: {} vs {}", k, p, m, got, want);
                        prop_assert!(got.abs() <= 1.0 + 1e-12);
                    }
                }
            } else {
                prop_assert!(k + 1 < window + lag as usize);
            }
        }
    }

    #[test]
    fn fft_and_direct_correlation_agree(seed in 0u64..1000, nx in 1usize..300, ny in 1usize..300) {
        let x = signal(seed, nx, 1.0);
        let y = signal(seed + 1, ny, 1.0);
        let r = cross_correlation(&x, &y).expect("valid");
        prop_assert_eq!(r.values.len(), nx + ny - 1);
        let scale = (x.iter().map(|v| v * v).sum::<f64>() * y.iter().map(|v| v * v).sum::<f64>()).sqrt();
        for (i, v) in r.values.iter().enumerate() {
            let lag = r.first_lag + i as i64;
            let d = cross_correlation_direct(&x, &y, lag);
            prop_assert!((v - d).abs() <= 1e-12 * scale.max(1.0), "lag {}: {} vs {}", lag, v, d);
        }
    }

    #[test]
    fn sliding_moments_equal_two_pass(seed in 0u64..1000, window in 2usize..200, offset in -1e4f64..1e4) {
        let n = 4 * window + 13;
        let x: Vec<f64> = signal(seed, n, 1.0).iter().map(|v| v + offset).collect();
        let mut m = SlidingMoments::new(window).expect("valid");
        for k in 0..n {
            m.push(x[k]).expect("finite");
            if k + 1 >= window {
                let (mean, var) = two_pass_variance(&x[k + 1 - window..=k]);
                prop_assert!((m.mean().expect("full") - mean).abs() < 1e-9 * (1.0 + offset.abs()));
                prop_assert!((m.variance().expect("full") - var).abs() < 1e-7 * var.max(1e-3) * (1.0 + offset.abs() / 100.0));
                let rms = (x[k + 1 - window..=k].iter().map(|v| v * v).sum::<f64>() / window as f64).sqrt();
                prop_assert!((m.rms().expect("full") / rms - 1.0).abs() < 1e-9);
            } else {
                prop_assert!(m.variance().is_none());
            }
        }
    }

    #[test]
    fn relative_variances_sum_to_four(seed in 0u64..1000, window in 2usize..100, m in 0usize..30, gain in 0.1f64..10.0) {
        let n = window + m + 50;
        let s: Vec<[f64; 4]> = (0..n).map(|k| {
            let a = signal(seed + k as u64, 4, 1.0);
            [gain * a[0], a[1], a[2], a[3]]
        }).collect();
        let out = relative_variance(&s, window, m).expect("valid");
        for (k, r) in out.iter().enumerate() {
            match r {
                Some(r) => {
                    prop_assert!((r.iter().sum::<f64>() - 4.0).abs() < 1e-12);
                    prop_assert!(r.iter().all(|v| *v >= 0.0));
                }
                None => prop_assert!(k + 1 < window + m),
            }
        }
    }
}

#[test]
fn perfectly_correlated_signals_give_one_and_minus_one() {
    let x = signal(3, 500, 1.0);
    let mut ccf = SlidingCcf::new(100, 3, &[(0, 1), (0, 2)], &[0]).expect("valid");
    for v in &x {
        ccf.push(&[*v, 2.0 * v, -0.5 * v]).expect("finite");
    }
    assert!((ccf.coefficient(0, 0).expect("ready") - 1.0).abs() < 1e-14);
    assert!((ccf.coefficient(1, 0).expect("ready") + 1.0).abs() < 1e-14);
}

#[test]
fn resampling_at_one_sample_per_spacing_is_the_identity() {
    let x = signal(9, 200, 1.0);
    let frames: Vec<[f64; 1]> = x.iter().map(|v| [*v]).collect();
    // 25 m/s at 100 Hz is 0.25 m per sample
    let out = resample_to_distance(&frames, &[25.0; 200], 100.0, 0.25).expect("valid");
    assert_eq!(out.len(), 200);
    for (a, b) in out.iter().zip(&x) {
        assert!((a[0] - b).abs() < 1e-12);
    }
    // a speed ramp: points equally spaced in distance, none lost, in order
    let speeds: Vec<f64> = (0..200).map(|k| 10.0 + 0.2 * k as f64).collect();
    let ramp: Vec<[f64; 1]> = (0..200).map(|k| [k as f64]).collect();
    let out = resample_to_distance(&ramp, &speeds, 100.0, 0.1).expect("valid");
    let distance: f64 = speeds.windows(2).map(|w| 0.5 * (w[0] + w[1]) / 100.0).sum();
    assert_eq!(out.len(), (distance / 0.1).floor() as usize + 1);
    assert!(out.windows(2).all(|w| w[1][0] > w[0][0]));
    // bad speed
    assert!(resample_to_distance(&ramp, &[-1.0; 200], 100.0, 0.1).is_err());
    assert!(matches!(
        resample_to_distance(&ramp, &speeds[..10], 100.0, 0.1),
        Err(SignalError::Mismatch { .. })
    ));
}

#[test]
fn non_finite_samples_are_rejected_without_poisoning_the_window() {
    let mut ccf = SlidingCcf::new(10, 2, &[(0, 1)], &[0, 2]).expect("valid");
    let mut clean = ccf.clone();
    let x = signal(1, 40, 1.0);
    for (k, v) in x.iter().enumerate() {
        if k == 17 {
            let e = ccf.push(&[f64::NAN, 1.0]).expect_err("rejected");
            assert!(matches!(e, SignalError::NonFinite { index: 17, .. }));
            let e = ccf.push(&[1.0, f64::INFINITY]).expect_err("rejected");
            assert!(matches!(e, SignalError::NonFinite { index: 18, .. }));
        }
        ccf.push(&[*v, v * 0.3 + 1.0]).expect("finite");
        clean.push(&[*v, v * 0.3 + 1.0]).expect("finite");
    }
    assert_eq!(ccf.coefficient(0, 1), clean.coefficient(0, 1));
    assert_eq!((ccf.offered(), ccf.rejected(), ccf.frames()), (42, 2, 40));
    // bad construction
    assert!(matches!(
        SlidingCcf::new(10, 2, &[(0, 1)], &[10]),
        Err(SignalError::LagTooLong {
            lag: 10,
            window: 10,
            ..
        })
    ));
    assert!(matches!(
        SlidingCcf::new(10, 2, &[(0, 2)], &[0]),
        Err(SignalError::Channel {
            channel: 2,
            channels: 2
        })
    ));
    assert!(matches!(
        ccf.push(&[1.0]),
        Err(SignalError::Mismatch { .. })
    ));
}

/// Sliding variance and coefficient after `n` samples against an exact
/// two-pass recompute over the final window: worst relative differences,
/// and that of a plain add/subtract running sum of squares.
fn drift(n: usize) -> (f64, f64, f64) {
    let window = 2000;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut moments = SlidingMoments::new(window).expect("valid");
    let mut ccf = SlidingCcf::new(window, 2, &[(0, 1)], &[-50, 0, 50]).expect("valid");
    let mut tail_x = vec![0.0; window + 50];
    let mut tail_y = vec![0.0; window + 50];
    let mut y_prev = 0.0;
    // what the protection is for: a plain add/subtract running sum of x²
    let mut naive = 0.0f64;
    for k in 0..n {
        // the level switches between 1000 and 1 every 10^6 samples, ending
        // on 1, so the sums swing over six orders of magnitude
        let level = if (k / 1_000_000) % 2 == 0 {
            1000.0
        } else {
            1.0
        };
        let g: f64 = StandardNormal.sample(&mut rng);
        let x = level * g;
        let y = 0.8 * y_prev + x;
        y_prev = y;
        moments.push(x).expect("finite");
        ccf.push(&[x, y]).expect("finite");
        let slot = k % tail_x.len();
        if k >= tail_x.len() {
            let old = tail_x[(k + tail_x.len() - window) % tail_x.len()];
            naive -= old * old;
        } else if k >= window {
            naive -= tail_x[k - window] * tail_x[k - window];
        }
        naive += x * x;
        tail_x[slot] = x;
        tail_y[slot] = y;
    }
    // unroll the tail in time order
    let len = tail_x.len();
    let start = n % len;
    let xs: Vec<f64> = (0..len).map(|i| tail_x[(start + i) % len]).collect();
    let ys: Vec<f64> = (0..len).map(|i| tail_y[(start + i) % len]).collect();
    let (mean, var) = two_pass_variance(&xs[len - window..]);
    let naive_err = ((naive / window as f64 - mean * mean) / var - 1.0).abs();
    println!("{n} samples: a plain running sum of squares is off by {naive_err:.2e} relative");
    let dv = (moments.variance().expect("full") / var - 1.0).abs();
    let mut dc = 0.0f64;
    for (l, m) in [-50i64, 0, 50].iter().enumerate() {
        let exact = coefficient_direct(&xs, &ys, window, *m, len - 1).expect("defined");
        dc = dc.max((ccf.coefficient(0, l).expect("ready") - exact).abs() / exact.abs());
    }
    (dv, dc, naive_err)
}

#[test]
fn no_drift_over_ten_million_samples() {
    let (dv, dc, naive) = drift(10_000_000);
    println!("10^7 samples: variance {dv:.2e}, coefficient {dc:.2e} relative");
    // measured 4.4e-16 and 1.4e-15; the plain running sum, 2.2e-8, fails
    // the same bound by five orders, so the signal tells the two apart
    assert!(dv < 1e-13 && dc < 1e-13, "{dv} {dc}");
    assert!(naive > 1e-10, "{naive}");
}

/// `cargo test --release -p railfdi-signal --test properties -- --ignored --nocapture`
#[test]
#[ignore = "10^8 samples, about 5 s in release; run by hand, result in BENCHMARKS.md"]
fn no_drift_over_a_hundred_million_samples() {
    let (dv, dc, naive) = drift(100_000_000);
    println!("10^8 samples: variance {dv:.2e}, coefficient {dc:.2e} relative");
    assert!(dv < 1e-13 && dc < 1e-13, "{dv} {dc}");
    assert!(naive > 1e-10, "{naive}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn bogie_kernel_equals_the_general_sliding_ccf(seed in 0u64..1000, window in 4usize..300, lag in 0usize..40) {
        let lag = lag.min(window - 1);
        let n = 2 * window + lag + 30;
        let ch: Vec<Vec<f64>> = (0..3).map(|s| signal(seed * 3 + s, n, 1.0 + s as f64)).collect();
        let l = lag as i64;
        let mut general = SlidingCcf::new(window, 3, &railfdi_signal::ccf::BOGIE_PAIRS, &[-l, 0, l]).expect("valid");
        let mut bogie = railfdi_signal::ccf::BogieCcf::new(window, lag).expect("valid");
        let mut out = [0.0; 9];
        let frames: Vec<[f64; 3]> = (0..n).map(|k| [ch[0][k], ch[1][k], ch[2][k]]).collect();
        for (k, f) in frames.into_iter().enumerate() {
            general.push(&f).expect("finite");
            bogie.push(f).expect("finite");
            prop_assert_eq!(general.coefficients_into(&mut out), bogie.is_ready());
            if let Some(c) = bogie.coefficients() {
                for i in 0..9 {
                    prop_assert!((c[i] - out[i]).abs() < 1e-13, "k {} i {}: {} vs {}", k, i, c[i], out[i]);
                }
                let v = bogie.values().expect("ready");
                prop_assert!((v[4] - general.value(1, 1).expect("ready")).abs() <= 1e-12 * v[4].abs().max(1.0));
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn biquad_streaming_equals_batch_at_any_split(
        seed in 0u64..1000, split in 0usize..500, fs in 50.0f64..5000.0, lo in 1.0f64..10.0,
    ) {
        let x = signal(seed, 500, 1.0);
        for section in [
            railfdi_signal::iir::AnalogSection::THESIS_NOTCH,
            railfdi_signal::iir::AnalogSection::bandpass(lo, 2.0 * lo).expect("valid"),
        ] {
            let Ok(f) = railfdi_signal::iir::Biquad::from_analog(&section, fs) else {
                // notch above Nyquist at low rates: rejected, never filtered
                prop_assert!(fs <= 2.0 * 4352f64.sqrt() / (2.0 * std::f64::consts::PI) + 1e-9 || fs <= 4.0 * lo);
                continue;
            };
            let (mut a, mut b) = (f, f);
            let streamed: Vec<f64> = x.iter().map(|v| a.process(*v)).collect();
            let mut batch = x.clone();
            let (head, tail) = batch.split_at_mut(split);
            b.process_in_place(head);
            b.process_in_place(tail);
            prop_assert_eq!(streamed, batch);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn speed_aligned_kernel_equals_the_fixed_one_at_a_constant_lag(
        seed in 0u64..1000, window in 4usize..300, lag in 0usize..40, extra in 0usize..20,
    ) {
        let lag = lag.min(window - 1);
        let max_lag = (lag + extra).min(window - 1);
        let n = 2 * window + max_lag + 30;
        let ch: Vec<Vec<f64>> = (0..3).map(|s| signal(seed * 5 + s, n, 1.0 + s as f64)).collect();
        let mut fixed = railfdi_signal::ccf::BogieCcf::new(window, lag).expect("valid");
        let mut aligned = railfdi_signal::ccf::SpeedAlignedCcf::new(window, max_lag).expect("valid");
        let frames: Vec<[f64; 3]> = (0..n).map(|k| [ch[0][k], ch[1][k], ch[2][k]]).collect();
        for (k, f) in frames.into_iter().enumerate() {
            fixed.push(f).expect("finite");
            aligned.push(f, lag as f64).expect("finite");
            if let Some(c) = aligned.coefficients() {
                let want = fixed.coefficients().expect("ready before");
                for i in 0..9 {
                    prop_assert!((c[i] - want[i]).abs() < 1e-12, "k {} i {}: {} vs {}", k, i, c[i], want[i]);
                }
            }
        }
    }

    #[test]
    fn speed_aligned_coefficients_stay_bounded_under_changing_lags(seed in 0u64..1000, window in 20usize..200) {
        let max_lag = window / 2;
        let n = 3 * window;
        let ch: Vec<Vec<f64>> = (0..3).map(|s| signal(seed * 7 + s, n, 1.0)).collect();
        let mut ccf = railfdi_signal::ccf::SpeedAlignedCcf::new(window, max_lag).expect("valid");
        let frames: Vec<[f64; 3]> = (0..n).map(|k| [ch[0][k], ch[1][k], ch[2][k]]).collect();
        for (k, f) in frames.into_iter().enumerate() {
            let lag = max_lag as f64 * (0.5 + 0.5 * (k as f64 * 0.01).sin());
            ccf.push(f, lag).expect("valid");
            if let Some(c) = ccf.coefficients() {
                prop_assert!(c.iter().all(|v| v.abs() <= 1.0 + 1e-12));
            }
        }
        prop_assert!(ccf.push([0.0; 3], max_lag as f64 + 0.5).is_err());
    }
}

/// The nine speed-aligned coefficients of frame `t` computed from their
/// definition: over the last `window` frames `s`, the delayed sample is
/// `x(s − ⌊L(s)⌋)` moved the fraction of `L(s)` towards the one before, and
/// each coefficient is its window sum over the root energies of the
/// samples it pairs.
fn speed_aligned_direct(x: &[[f64; 3]], lags: &[f64], window: usize, t: usize) -> [f64; 9] {
    let (mut r, mut e0, mut el) = ([0.0f64; 9], [0.0f64; 3], [0.0f64; 3]);
    for s in t + 1 - window..=t {
        let whole = lags[s].floor() as usize;
        let frac = lags[s] - lags[s].floor();
        let at = |k: usize| if k <= s { x[s - k] } else { [0.0; 3] };
        let (a, b) = (at(whole), at(whole + 1));
        let d: Vec<f64> = (0..3).map(|c| a[c] + frac * (b[c] - a[c])).collect();
        let h = x[s];
        for (p, (i, j)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
            r[3 * p] += d[i] * h[j];
            r[3 * p + 1] += h[i] * h[j];
            r[3 * p + 2] += h[i] * d[j];
        }
        for c in 0..3 {
            e0[c] += h[c] * h[c];
            el[c] += d[c] * d[c];
        }
    }
    let mut c = [0.0; 9];
    for (p, (i, j)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
        c[3 * p] = r[3 * p] / (el[i] * e0[j]).sqrt();
        c[3 * p + 1] = r[3 * p + 1] / (e0[i] * e0[j]).sqrt();
        c[3 * p + 2] = r[3 * p + 2] / (e0[i] * el[j]).sqrt();
    }
    c
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Fractional lags that change at every frame, against the definition.
    #[test]
    fn speed_aligned_coefficients_equal_their_definition(
        seed in 0u64..1000,
        start in 0.0f64..12.0,
        steps in proptest::collection::vec(-0.3f64..0.3, 400),
    ) {
        use railfdi_signal::ccf::SpeedAlignedCcf;
        let (window, max_lag) = (60usize, 12usize);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let x: Vec<[f64; 3]> = (0..400)
            .map(|_| [0; 3].map(|_| StandardNormal.sample(&mut rng)))
            .collect();
        let mut lag = start;
        let lags: Vec<f64> = steps
            .iter()
            .map(|s| {
                lag = (lag + s).clamp(0.0, max_lag as f64);
                lag
            })
            .collect();
        let mut ccf = SpeedAlignedCcf::new(window, max_lag).expect("valid");
        let mut worst = 0.0f64;
        for t in 0..x.len() {
            ccf.push(x[t], lags[t]).expect("finite");
            if let Some(got) = ccf.coefficients() {
                let want = speed_aligned_direct(&x, &lags, window, t);
                for (g, w) in got.iter().zip(&want) {
                    worst = worst.max((g - w).abs());
                }
            }
        }
        prop_assert!(worst < 1e-12, "worst {}", worst);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The front/rear alignment against the module's formula: at sample
    /// `k` the front variances are those of the window ending `m` samples
    /// earlier, the rear ones of the window ending at `k`, over one shared
    /// denominator (population variances).
    #[test]
    fn relative_variance_aligns_front_and_rear_as_its_formula_says(
        seed in 0u64..1000,
        window in 4usize..40,
        m in 0usize..15,
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let x: Vec<[f64; 4]> = (0..200)
            .map(|k| {
                let level = 1.0 + (k as f64 * 0.05).sin().abs();
                [0; 4].map(|_| {
                    let g: f64 = StandardNormal.sample(&mut rng);
                    level * g
                })
            })
            .collect();
        let var = |c: usize, end: usize| {
            let w: Vec<f64> = x[end + 1 - window..=end].iter().map(|f| f[c]).collect();
            two_pass_variance(&w).1
        };
        let out = relative_variance(&x, window, m).expect("valid");
        let mut checked = 0;
        for (k, r) in out.iter().enumerate() {
            let Some(r) = r else {
                prop_assert!(k + 1 < window + m, "no output at {}", k);
                continue;
            };
            let v = [var(0, k - m), var(1, k - m), var(2, k), var(3, k)];
            let d: f64 = v.iter().sum();
            for c in 0..4 {
                prop_assert!((r[c] - 4.0 * v[c] / d).abs() < 1e-12, "k {} corner {}: {} vs {}", k, c, r[c], 4.0 * v[c] / d);
            }
            checked += 1;
        }
        prop_assert_eq!(checked, 200 - (window + m - 1));
    }
}

/// A window of 2 far from zero, the first windows included: proptest
/// found seed 186, offset 6097.19, where the first windows' sums were of
/// raw values and lost eps·x² (9.3e-9 against a variance of 3.1e-4).
#[test]
fn the_first_windows_far_from_zero_are_exact() {
    let (seed, window, offset) = (186u64, 2usize, 6097.194015866568);
    let n = 4 * window + 13;
    let x: Vec<f64> = signal(seed, n, 1.0).iter().map(|v| v + offset).collect();
    let mut m = SlidingMoments::new(window).expect("valid");
    for k in 0..n {
        m.push(x[k]).expect("finite");
        if k + 1 >= window {
            let (_, var) = two_pass_variance(&x[k + 1 - window..=k]);
            let got = m.variance().expect("full");
            assert!((got - var).abs() < 1e-11, "k {k}: {got} vs {var}");
        }
    }
}

/// What a speed-aligned kernel hands on for one frame: its nine outputs'
/// bits, nothing yet, or the refusal's text.
#[derive(Debug, Clone, PartialEq)]
enum Handed {
    Out(Vec<u64>),
    Nothing,
    Refused(String),
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    /// `push_many` and `push_many_values` (the AVX2 kernel where the
    /// processor has it) hand on what `push` then `coefficients` or
    /// `values` give, to the bit: over frames and lags it refuses, any
    /// split of the record into calls, and calls of `push` in between.
    #[test]
    fn speed_aligned_push_many_is_push_frame_by_frame(
        seed in 0u64..1000,
        window in 4usize..120,
        bad in proptest::collection::vec(0usize..600, 0..5),
        splits in proptest::collection::vec(1usize..90, 1..8),
        values in any::<bool>(),
    ) {
        let max_lag = (window - 1).min(40);
        let n = 600;
        let ch: Vec<Vec<f64>> = (0..3).map(|s| signal(seed * 7 + s, n, 1.0 + s as f64)).collect();
        let mut frames: Vec<[f64; 3]> = (0..n).map(|k| [ch[0][k], ch[1][k], ch[2][k]]).collect();
        // a lag that changes at every frame, across whole samples
        let mut lags: Vec<f64> = (0..n)
            .map(|k| max_lag as f64 * (0.5 + 0.5 * (k as f64 * 0.05).sin()))
            .collect();
        for (j, &b) in bad.iter().enumerate() {
            match j % 3 {
                0 => frames[b][j % 3] = f64::NAN,
                1 => lags[b] = max_lag as f64 + 0.5,
                _ => frames[b][2] = f64::INFINITY,
            }
        }
        let output = |k: &SpeedAlignedCcf| if values { k.values() } else { k.coefficients() };
        let mut one = SpeedAlignedCcf::new(window, max_lag).expect("valid");
        let expected: Vec<Handed> = frames
            .iter()
            .zip(&lags)
            .map(|(f, l)| match one.push(*f, *l) {
                Ok(()) => output(&one).map_or(Handed::Nothing, |c| Handed::Out(c.iter().map(|x| x.to_bits()).collect())),
                Err(e) => Handed::Refused(e.to_string()),
            })
            .collect();
        let mut many = SpeedAlignedCcf::new(window, max_lag).expect("valid");
        let mut got: Vec<Handed> = Vec::with_capacity(n);
        let mut at = 0;
        let mut s = 0;
        while at < n {
            let len = splits[s % splits.len()].min(n - at);
            s += 1;
            if s % 4 == 0 {
                // a frame by `push` between the calls
                got.push(match many.push(frames[at], lags[at]) {
                    Ok(()) => output(&many).map_or(Handed::Nothing, |c| Handed::Out(c.iter().map(|x| x.to_bits()).collect())),
                    Err(e) => Handed::Refused(e.to_string()),
                });
                at += 1;
                continue;
            }
            let mut handed = vec![Handed::Nothing; len];
            let mut keep = |k: usize, c: &[f64; 9]| handed[k] = Handed::Out(c.iter().map(|x| x.to_bits()).collect());
            let (f, l) = (&frames[at..at + len], &lags[at..at + len]);
            let pushed = if values { many.push_many_values(f, l, &mut keep) } else { many.push_many(f, l, &mut keep) };
            match pushed {
                Ok(()) => {
                    got.extend(handed);
                    at += len;
                }
                Err(e) => {
                    // stopped at the refused frame, the ones before it in
                    let taken = (0..len).find(|&k| {
                        !(f[k].iter().all(|v| v.is_finite()) && l[k] >= 0.0 && l[k] <= max_lag as f64)
                    }).expect("a refusal has a frame");
                    got.extend(handed.into_iter().take(taken));
                    got.push(Handed::Refused(e.to_string()));
                    at += taken + 1;
                }
            }
        }
        prop_assert_eq!(got, expected);
        prop_assert_eq!((many.offered(), many.rejected(), many.frames()), (one.offered(), one.rejected(), one.frames()));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, failure_persistence: None, ..ProptestConfig::default() })]

    /// Four lanes in lockstep give four `SlidingMoments`' bits (mean,
    /// variance, RMS) on every frame, across rebases, offsets far from
    /// zero, refused frames and a reset.
    #[test]
    fn four_lanes_are_four_sliding_moments(
        seed in 0u64..1000,
        window in 2usize..120,
        offset in -1e4f64..1e4,
        bad in proptest::collection::vec(0usize..900, 0..4),
        reset_at in 0usize..900,
    ) {
        let n = 900;
        let ch: Vec<Vec<f64>> = (0..4).map(|s| signal(seed * 11 + s, n, 1.0 + s as f64)).collect();
        let mut four = SlidingMoments4::new(window).expect("valid");
        let mut each: Vec<SlidingMoments> = (0..4).map(|_| SlidingMoments::new(window).expect("valid")).collect();
        for k in 0..n {
            if k == reset_at {
                four.reset();
                each.iter_mut().for_each(SlidingMoments::reset);
            }
            let mut x = [ch[0][k] + offset, ch[1][k], ch[2][k] * 1e-3, ch[3][k] - offset];
            if bad.contains(&k) {
                x[k % 4] = f64::NAN;
                prop_assert!(four.push(x).is_err());
                continue;
            }
            four.push(x).expect("finite");
            for (m, v) in each.iter_mut().zip(x) {
                m.push(v).expect("finite");
            }
            let bits = |v: Option<[f64; 4]>| v.map(|v| v.map(f64::to_bits));
            let of = |f: &dyn Fn(&SlidingMoments) -> Option<f64>| {
                let v: Vec<Option<f64>> = each.iter().map(f).collect();
                v.iter().all(Option::is_some).then(|| [0, 1, 2, 3].map(|c| v[c].expect("some").to_bits()))
            };
            prop_assert_eq!(bits(four.mean()), of(&SlidingMoments::mean));
            prop_assert_eq!(bits(four.variance()), of(&SlidingMoments::variance));
            prop_assert_eq!(bits(four.rms()), of(&SlidingMoments::rms));
        }
        prop_assert_eq!(four.rejected() as usize, bad.iter().collect::<std::collections::BTreeSet<_>>().len());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    /// `BogieCcf::push_many` (the AVX2 kernel where the processor has it)
    /// hands on what `push` then `coefficients` give, to the bit: over
    /// non-finite frames, any split of the record into calls, and calls of
    /// `push` in between.
    #[test]
    fn bogie_push_many_is_push_frame_by_frame(
        seed in 0u64..1000,
        window in 2usize..120,
        lag in 0usize..40,
        bad in proptest::collection::vec(0usize..600, 0..5),
        splits in proptest::collection::vec(1usize..90, 1..8),
    ) {
        let lag = lag.min(window - 1);
        let n = 600;
        let ch: Vec<Vec<f64>> = (0..3).map(|s| signal(seed * 13 + s, n, 1.0 + s as f64)).collect();
        let mut frames: Vec<[f64; 3]> = (0..n).map(|k| [ch[0][k], ch[1][k], ch[2][k]]).collect();
        for (j, &b) in bad.iter().enumerate() {
            frames[b][j % 3] = if j % 2 == 0 { f64::NAN } else { f64::NEG_INFINITY };
        }
        let bits = |c: [f64; 9]| Handed::Out(c.iter().map(|x| x.to_bits()).collect());
        let mut one = railfdi_signal::ccf::BogieCcf::new(window, lag).expect("valid");
        let expected: Vec<Handed> = frames
            .iter()
            .map(|f| match one.push(*f) {
                Ok(()) => one.coefficients().map_or(Handed::Nothing, bits),
                Err(e) => Handed::Refused(e.to_string()),
            })
            .collect();
        let mut many = railfdi_signal::ccf::BogieCcf::new(window, lag).expect("valid");
        let mut got: Vec<Handed> = Vec::with_capacity(n);
        let (mut at, mut s) = (0, 0);
        while at < n {
            let len = splits[s % splits.len()].min(n - at);
            s += 1;
            if s % 4 == 0 {
                got.push(match many.push(frames[at]) {
                    Ok(()) => many.coefficients().map_or(Handed::Nothing, bits),
                    Err(e) => Handed::Refused(e.to_string()),
                });
                at += 1;
                continue;
            }
            let mut handed = vec![Handed::Nothing; len];
            let f = &frames[at..at + len];
            match many.push_many(f, |k, c| handed[k] = bits(*c)) {
                Ok(()) => {
                    got.extend(handed);
                    at += len;
                }
                Err(e) => {
                    let taken = (0..len).find(|&k| !f[k].iter().all(|v| v.is_finite())).expect("a refusal has a frame");
                    got.extend(handed.into_iter().take(taken));
                    got.push(Handed::Refused(e.to_string()));
                    at += taken + 1;
                }
            }
        }
        prop_assert_eq!(got, expected);
        prop_assert_eq!((many.offered(), many.rejected(), many.frames()), (one.offered(), one.rejected(), one.frames()));
    }
}
