//! The `Detector` interface: configuration checks, the gap policy for bad
//! frames (a detector after a gap is a fresh one), RMS and variance against
//! a direct recomputation, names, speed changes, calibration errors.

use railfdi_detect::BogieGeometry;
use railfdi_detect::{
    Baseline, Calibration, DetectError, DetectorConfig, DetectorKind, Frame, IndicatorSeries,
    Prefilter, Rule, Timing, WindowMonitor,
};
use railfdi_sim::Scenario;
use railfdi_track::{InputVariant, SpeedProfile};
use railfdi_vehicle::VehicleParams;

fn frames(seconds: f64, seed: u64) -> Vec<Frame> {
    let s = Scenario {
        duration_s: seconds,
        seed,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    let [lead, _] = s.simulate().expect("simulates");
    lead
}

#[test]
fn names_and_kinds() {
    let cfg = DetectorConfig::default();
    let want = [
        ("rms", "rms_fl", 4),
        ("variance", "var_rr", 4),
        ("ccf_value", "ccfv_br_lagp", 9),
        ("ccf_coefficient", "ccf_bp_lag0", 9),
        ("relative_variance", "rv_fr", 4),
    ];
    for (kind, (name, some, n)) in DetectorKind::ALL.into_iter().zip(want) {
        let d = kind.build_default(cfg).expect("valid");
        assert_eq!(d.name(), name);
        assert_eq!(DetectorKind::from_name(name), Some(kind));
        assert_eq!(kind.to_string().parse::<DetectorKind>(), Ok(kind));
        // a built-in reports what rebuilds it, and its clock
        assert_eq!(
            d.spec(),
            Some(railfdi_detect::DetectorSpec::with_default_prefilter(
                kind, cfg
            ))
        );
        assert_eq!(d.timing(), cfg.timing());
        assert_eq!(d.indicator_names().len(), n);
        assert!(
            d.indicator_names().iter().any(|s| s == some),
            "{name}: {:?}",
            d.indicator_names()
        );
    }
}

#[test]
fn after_a_gap_every_detector_is_a_fresh_one() {
    // no state crosses a gap: the rows after a bad frame are, bit for bit,
    // those of a new detector started on the frames after it (prefilter,
    // windows and lags all restart)
    let f = frames(6.0, 4);
    let gap = 2700;
    let mut bad = f.clone();
    bad[gap].bounce_mps2 = f64::INFINITY;
    for kind in DetectorKind::ALL {
        let build = || {
            kind.build_default(DetectorConfig::default())
                .expect("valid")
        };
        let whole = build().run(&bad);
        let fresh = build().run(&f[gap + 1..]);
        let after: Vec<usize> = (0..whole.len()).filter(|&r| whole.index[r] > gap).collect();
        assert_eq!(after.len(), fresh.len(), "{}", kind.name());
        assert!(!fresh.is_empty(), "{}", kind.name());
        for (k, &r) in after.iter().enumerate() {
            assert_eq!(whole.index[r], fresh.index[k] + gap + 1, "{}", kind.name());
            assert_eq!(whole.row(r), fresh.row(k), "{} row {r}", kind.name());
        }
        // and before the gap the rows are those of the clean record
        let clean = build().run(&f);
        for r in (0..whole.len()).filter(|&r| whole.index[r] < gap) {
            assert_eq!(whole.row(r), clean.row(r), "{}", kind.name());
        }
        // first output once the window (and the longest lag) is full
        assert!(
            clean.index[0] >= 1999,
            "{}: {}",
            kind.name(),
            clean.index[0]
        );
        assert_eq!(whole.gaps.len(), 1);
        assert_eq!(whole.frames, f.len());
    }
}

#[test]
fn rms_and_variance_equal_a_direct_recomputation_from_the_frames() {
    // without a prefilter each row is the RMS or population variance of the
    // last 2000 corner accelerations, the corners from eq 5.1-5.4
    let f = frames(4.0, 6);
    let cfg = DetectorConfig {
        prefilter: Prefilter::None,
        ..DetectorConfig::default()
    };
    let n = cfg.window_samples();
    let corners: Vec<[f64; 4]> = f
        .iter()
        .map(|fr| cfg.geometry.to_corners(fr.bpr()))
        .collect();
    for kind in [DetectorKind::Rms, DetectorKind::Variance] {
        let series = kind.build(cfg).expect("valid").run(&f);
        assert_eq!(series.index[0], n - 1);
        let mut worst = 0.0f64;
        for r in (0..series.len()).step_by(97) {
            let i = series.index[r];
            for c in 0..4 {
                let w: Vec<f64> = corners[i + 1 - n..=i].iter().map(|x| x[c]).collect();
                let mean = w.iter().sum::<f64>() / n as f64;
                let want = match kind {
                    DetectorKind::Rms => (w.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt(),
                    _ => w.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64,
                };
                worst = worst.max(((series.row(r)[c] - want) / want).abs());
            }
        }
        println!("{}: worst relative deviation {worst:.1e}", kind.name());
        // measured 6e-15
        assert!(worst < 1e-13, "{}: {worst}", kind.name());
    }
}

#[test]
fn ccf_and_relative_variance_detectors_equal_a_direct_recomputation_from_the_frames() {
    // without a prefilter, at 50 m/s the wheelbase delay is 2.5 m / 50 m/s
    // = 50 samples: each row is the window sum over the last 2000 frames of
    // the products of a channel 50 samples back with one now (eq 3.13,
    // 3.42-3.44), and the relative variances of eq 5.20-5.23 with the
    // front 50 samples back
    let f = frames(4.0, 7);
    let cfg = DetectorConfig {
        prefilter: Prefilter::None,
        ..DetectorConfig::default()
    };
    let (n, lag) = (cfg.window_samples(), 50usize);
    assert_eq!(cfg.lag_samples(50.0), 50.0);
    let x: Vec<[f64; 3]> = f.iter().map(Frame::bpr).collect();
    let pairs = [(0, 1), (0, 2), (1, 2)];
    let ccf_at = |i: usize, coefficient: bool| {
        let (mut r, mut e0, mut el) = ([0.0f64; 9], [0.0f64; 3], [0.0f64; 3]);
        for s in i + 1 - n..=i {
            let (d, h) = (x[s - lag], x[s]);
            for (p, (a, b)) in pairs.into_iter().enumerate() {
                r[3 * p] += d[a] * h[b];
                r[3 * p + 1] += h[a] * h[b];
                r[3 * p + 2] += h[a] * d[b];
            }
            for c in 0..3 {
                e0[c] += h[c] * h[c];
                el[c] += d[c] * d[c];
            }
        }
        if coefficient {
            for (p, (a, b)) in pairs.into_iter().enumerate() {
                r[3 * p] /= (el[a] * e0[b]).sqrt();
                r[3 * p + 1] /= (e0[a] * e0[b]).sqrt();
                r[3 * p + 2] /= (e0[a] * el[b]).sqrt();
            }
        }
        r
    };
    let corners: Vec<[f64; 4]> = f
        .iter()
        .map(|fr| cfg.geometry.to_corners(fr.bpr()))
        .collect();
    let var = |c: usize, end: usize| {
        let w: Vec<f64> = corners[end + 1 - n..=end].iter().map(|x| x[c]).collect();
        let m = w.iter().sum::<f64>() / n as f64;
        w.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n as f64
    };
    for kind in [
        DetectorKind::CcfValue,
        DetectorKind::CcfCoefficient,
        DetectorKind::RelativeVariance,
    ] {
        let series = kind.build(cfg).expect("valid").run(&f);
        assert!(!series.is_empty(), "{}", kind.name());
        let mut worst = 0.0f64;
        for r in (0..series.len()).step_by(53) {
            let i = series.index[r];
            let want: Vec<f64> = match kind {
                DetectorKind::CcfValue => ccf_at(i, false).to_vec(),
                DetectorKind::CcfCoefficient => ccf_at(i, true).to_vec(),
                _ => {
                    let v = [var(0, i - lag), var(1, i - lag), var(2, i), var(3, i)];
                    let d: f64 = v.iter().sum();
                    v.iter().map(|x| 4.0 * x / d).collect()
                }
            };
            for (g, w) in series.row(r).iter().zip(&want) {
                worst = worst.max((g - w).abs() / w.abs().max(1e-3));
            }
        }
        println!("{}: worst relative deviation {worst:.1e}", kind.name());
        // measured 9.4e-14 (CCF) and 8.1e-15 (RV)
        assert!(worst < 1e-12, "{}: {worst}", kind.name());
    }
}

#[test]
fn a_bad_frame_is_a_gap() {
    let f = frames(6.0, 5);
    for kind in DetectorKind::ALL {
        let mut d = kind
            .build_default(DetectorConfig::default())
            .expect("valid");
        let mut bad = f.clone();
        bad[2500].pitch_radps2 = f64::NAN;
        bad[2600].speed_mps = 0.0;
        bad[2601].speed_mps = f64::NAN;
        bad[2602].speed_mps = -3.0;
        let series = d.run(&bad);
        assert_eq!(series.gaps.len(), 4, "{}", kind.name());
        assert!(matches!(
            series.gaps[0],
            (
                2500,
                DetectError::NonFinite {
                    index: 2500,
                    channel: "pitch",
                    ..
                }
            )
        ));
        assert!(matches!(
            series.gaps[1],
            (2600, DetectError::Speed { index: 2600, .. })
        ));
        assert!(
            matches!(series.gaps[3].1, DetectError::Speed { speed_mps, .. } if speed_mps == -3.0)
        );
        // no row mixes data across the gap: output stops at the gap and
        // resumes one full window (plus the longest lag) after the last bad frame
        let after: Vec<usize> = series.index.iter().copied().filter(|i| *i > 2500).collect();
        assert!(after[0] >= 2602 + 2000, "{}: {}", kind.name(), after[0]);
        assert_eq!(series.frames, bad.len());
    }
}

#[test]
fn bad_configurations_are_named() {
    let cfg = DetectorConfig::default();
    // 0.1 s window, lag 250 samples at 10 m/s
    let short = DetectorConfig {
        window_s: 0.1,
        ..cfg
    };
    assert!(matches!(
        DetectorKind::CcfCoefficient.build(short),
        Err(DetectError::WindowShorterThanLag { window: 100, .. })
    ));
    assert!(matches!(
        DetectorKind::Rms.build(DetectorConfig {
            sample_rate_hz: 0.0,
            ..cfg
        }),
        Err(DetectError::NotPositive {
            field: "sample_rate_hz",
            ..
        })
    ));
    assert!(matches!(
        DetectorKind::Rms.build(DetectorConfig {
            min_speed_mps: f64::NAN,
            ..cfg
        }),
        Err(DetectError::NotPositive {
            field: "min_speed_mps",
            ..
        })
    ));
    // notch above Nyquist at 15 Hz sampling
    assert!(matches!(
        DetectorKind::CcfCoefficient.build(DetectorConfig {
            sample_rate_hz: 15.0,
            window_s: 100.0,
            ..cfg
        }),
        Err(DetectError::Signal(_))
    ));
    assert!(matches!(
        DetectorKind::CcfValue.build(DetectorConfig {
            prefilter: Prefilter::BandPass {
                low_hz: 60.0,
                high_hz: 20.0
            },
            ..cfg
        }),
        Err(DetectError::Signal(_))
    ));
    // geometry: a bogie with no wheelbase does not exist
    assert!(BogieGeometry::new(0.0, 0.75).is_err());
    // a vehicle's geometry comes from checked parameters only
    let params = VehicleParams {
        semi_gauge_m: -0.75,
        ..VehicleParams::default()
    };
    assert!(params.check().is_err());
    let cfg = DetectorConfig::for_geometry(
        VehicleParams::default()
            .check()
            .expect("valid")
            .bogie_geometry(),
    );
    assert_eq!(cfg.geometry.semi_gauge_m(), 0.75);
}

#[test]
fn lags_follow_the_speed() {
    // healthy, 30 -> 60 m/s over 10 s: with the lag following the speed
    // the CCF coefficient at +T keeps its healthy level (about +0.5)
    let s = Scenario {
        speed: SpeedProfile::Ramp {
            initial_mps: 30.0,
            final_mps: 60.0,
            start_s: 2.0,
            duration_s: 10.0,
        },
        profile: railfdi_track::ProfileConfig {
            spacing_m: 0.025,
            ..railfdi_track::ProfileConfig::thesis(50.0, 1000.0).expect("valid")
        },
        duration_s: 14.0,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    let [lead, _] = s.simulate().expect("simulates");
    assert!((lead[13_000].speed_mps - 60.0).abs() < 1e-9);
    let mut d = DetectorKind::CcfCoefficient
        .build_thesis(DetectorConfig::default())
        .expect("valid");
    let series = d.run(&lead);
    let bp_p = series.column("ccf_bp_lagp").expect("named");
    let bp_m = series.column("ccf_bp_lagm").expect("named");
    let (lo, hi) = bp_p
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    println!("C_BP(+T) over the ramp, lag following the speed: {lo:.3} .. {hi:.3}");
    assert!(lo > 0.3 && hi < 0.65, "{lo} {hi}");
    assert!(bp_m.iter().all(|v| *v < -0.3));
    // the same with the lag frozen at its 50 m/s value (50 samples): at
    // 30 m/s the products pair samples of different track points
    let mut notch = [railfdi_signal::iir::Biquad::thesis_notch(1000.0).expect("valid"); 3];
    let mut fixed = railfdi_signal::ccf::BogieCcf::new(2000, 50).expect("valid");
    let mut at_30 = None;
    for (k, f) in lead.iter().enumerate() {
        let b = f.bpr();
        fixed
            .push([
                notch[0].process(b[0]),
                notch[1].process(b[1]),
                notch[2].process(b[2]),
            ])
            .expect("finite");
        if k == 2000 + 50 {
            at_30 = fixed.coefficients().map(|c| c[2]);
        }
    }
    let frozen = at_30.expect("ready");
    let following = bp_p[0];
    println!(
        "at 30 m/s: C_BP(+T) = {following:.3} following the speed, {frozen:.3} with the lag frozen"
    );
    assert!(frozen < 0.5 * following, "{frozen} vs {following}");
}

#[test]
fn calibration_errors_and_rules() {
    let f = frames(30.0, 6);
    let detector = |window_s: f64| {
        DetectorKind::CcfCoefficient
            .build_default(DetectorConfig {
                window_s,
                ..DetectorConfig::default()
            })
            .expect("valid")
    };
    // 2 s windows: 28 s of indicators in 4 s blocks, 7 blocks, too few
    let series = detector(2.0).run(&f);
    assert!(matches!(
        Calibration::fit(&series, Rule::Immediate, 0.01),
        Err(DetectError::Calibration { .. })
    ));
    // 0.5 s windows: 1 s blocks, 29 of them, enough
    let series = detector(0.5).run(&f);
    assert!(matches!(
        Calibration::fit(&series, Rule::Immediate, 0.0),
        Err(DetectError::NotPositive {
            field: "false_alarms_per_hour",
            ..
        })
    ));
    for rule in [
        Rule::Immediate,
        Rule::Persistence { samples: 50 },
        Rule::Cusum { drift: 3.0 },
    ] {
        let strict = Calibration::fit(&series, rule, 0.01).expect("calibrates");
        let loose = Calibration::fit(&series, rule, 100.0).expect("calibrates");
        // the block length and the monitor's timing come from the detector
        assert_eq!(strict.timing.block_s, 1.0);
        assert_eq!(strict.timing.rearm_rows, 500);
        assert_eq!(strict.timing.settle_s, 0.7);
        // a rarer false alarm needs a higher threshold
        assert!(strict.threshold > loose.threshold, "{rule:?}");
    }
    assert!(Calibration::fit(&series, Rule::Persistence { samples: 0 }, 0.01).is_err());
    assert!(Calibration::fit(&series, Rule::Cusum { drift: -1.0 }, 0.01).is_err());
    // a baseline of other indicators
    let other = IndicatorSeries::new(vec!["x".into()], series.timing);
    let base = Baseline::from_series(&series).expect("rows");
    assert!(Calibration::fit_with_baseline(&other, base, Rule::Immediate, 0.01).is_err());
}

/// A one-indicator series of 400 rows of bounded pseudo-noise at 10 Hz,
/// as from a detector with a 0.5 s window.
fn noise_series() -> IndicatorSeries {
    let timing = Timing {
        sample_rate_hz: 10.0,
        window_s: 0.5,
    };
    let mut s = IndicatorSeries::new(vec!["a".into()], timing);
    for i in 0..400 {
        s.push_row(i, 50.0, &[((i * 7919) % 13) as f64 / 13.0 - 0.5]);
    }
    s.frames = 400;
    s
}

/// Alarm events of a monitor fed 0, except 50 on the rows where `high` holds.
fn events(
    mut m: WindowMonitor,
    rows: usize,
    high: impl Fn(usize) -> bool,
) -> Vec<railfdi_detect::AlarmEvent> {
    (0..rows)
        .filter_map(|i| {
            m.update(i, &[if high(i) { 50.0 } else { 0.0 }])
                .expect("one value")
        })
        .collect()
}

#[test]
fn monitor_raises_one_alarm_per_excursion() {
    let s = noise_series();
    let excursions = |i: usize| (20..30).contains(&i) || (60..65).contains(&i);
    let cal = Calibration::fit(&s, Rule::Immediate, 1.0).expect("calibrates");
    let e = events(WindowMonitor::new(cal).expect("valid"), 100, excursions);
    assert_eq!(e.len(), 2);
    assert_eq!(e[0].frame, 20);
    assert!((e[1].time_s - 6.0).abs() < 1e-12);
    assert_eq!(e[0].indicator, "a");
    // persistence of 8: the 5-sample excursion does not alarm
    let cal = Calibration::fit(&s, Rule::Persistence { samples: 8 }, 1.0).expect("calibrates");
    let e = events(WindowMonitor::new(cal).expect("valid"), 100, excursions);
    assert_eq!(e.len(), 1);
    assert_eq!(e[0].frame, 27);
}

#[test]
fn rearm_merges_a_flickering_excursion() {
    let mut cal = Calibration::fit(&noise_series(), Rule::Immediate, 1.0).expect("calibrates");
    // above, below for 3 rows, above again, then quiet for 20 rows, above:
    // with the default re-arm of one window (5 rows) the flicker is one
    // excursion; without re-arm it is two
    let pattern = |i: usize| matches!(i, 10..=12 | 16..=18 | 40..=41);
    assert_eq!(cal.timing.rearm_rows, 5);
    assert_eq!(
        events(WindowMonitor::new(cal.clone()).expect("valid"), 60, pattern).len(),
        2
    );
    cal.timing.rearm_rows = 0;
    assert_eq!(
        events(WindowMonitor::new(cal).expect("valid"), 60, pattern).len(),
        3
    );
}

#[test]
fn the_monitor_rejects_series_of_another_detector() {
    let cal = Calibration::fit(&noise_series(), Rule::Immediate, 1.0).expect("calibrates");
    let mut m = WindowMonitor::new(cal.clone()).expect("valid");
    assert!(matches!(
        m.update(0, &[0.0, 1.0]),
        Err(DetectError::Indicators { .. })
    ));
    let renamed = IndicatorSeries {
        names: vec!["b".into()],
        ..noise_series()
    };
    assert!(m.scan(&renamed).is_err());
    let slower = IndicatorSeries {
        timing: Timing {
            window_s: 1.0,
            ..noise_series().timing
        },
        ..noise_series()
    };
    assert!(m.scan(&slower).is_err());
    // an empty baseline or a negative threshold is refused up front
    let mut empty = cal.clone();
    empty.baseline.names.clear();
    empty.baseline.mean.clear();
    empty.baseline.std.clear();
    assert!(matches!(
        WindowMonitor::new(empty),
        Err(DetectError::Field { .. })
    ));
    let negative = Calibration {
        threshold: -1.0,
        ..cal
    };
    assert!(matches!(
        WindowMonitor::new(negative),
        Err(DetectError::Field { .. })
    ));
}
