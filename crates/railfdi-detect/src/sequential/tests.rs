use railfdi_core::Corner;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::config::Timing;
use crate::detector::IndicatorSeries;

const P: usize = 3;
/// A block is one window of 1 s at 10 Hz.
const TIMING: Timing = Timing {
    sample_rate_hz: 10.0,
    window_s: 1.0,
};

fn names() -> Vec<String> {
    ["a", "b", "c"].map(String::from).to_vec()
}

fn healthy_mean(v: f64) -> [f64; P] {
    [0.01 * v, -0.02 * v, 0.3]
}

/// Standard normal draws (Box-Muller) from a seeded stream.
pub(super) fn gaussian(seed: u64) -> impl FnMut() -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    move || {
        let u: f64 = rng.random::<f64>().max(1e-300);
        let w: f64 = rng.random();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * w).cos()
    }
}

/// `blocks` independent correlated Gaussian blocks, one row per window,
/// at speeds uniform in 30-70 m/s, the mean a function of speed; `shift`
/// is added from block `from` on.
fn series(blocks: usize, seed: u64, shift: [f64; P], from: usize) -> IndicatorSeries {
    series_at(blocks, seed, shift, from, |k| {
        30.0 + 40.0 * (0.5 + 0.5 * (k as f64 / 977.0).sin())
    })
}

/// [`series`] at the speed `speed(k)` of block `k`.
fn series_at(
    blocks: usize,
    seed: u64,
    shift: [f64; P],
    from: usize,
    speed: impl Fn(usize) -> f64,
) -> IndicatorSeries {
    let mut gauss = gaussian(seed);
    let mut s = IndicatorSeries::new(names(), TIMING);
    for k in 0..blocks {
        let v = speed(k);
        let e = [gauss(), gauss(), gauss()];
        let m = healthy_mean(v);
        let on = if k >= from { 1.0 } else { 0.0 };
        let x = [
            m[0] + 0.05 * e[0] + on * shift[0],
            m[1] + 0.04 * e[0] + 0.03 * e[1] + on * shift[1],
            m[2] + 0.02 * e[1] + 0.05 * e[2] + on * shift[2],
        ];
        s.push_row(10 * (k + 1), v, &x);
    }
    s.frames = 10 * (blocks + 1);
    s
}

/// Signatures whose front-left change is along `a`, the others along other
/// directions.
fn signatures() -> Signatures {
    let healthy = vec![0.0; P];
    let dir = |c: usize| match c {
        0 => [0.1, 0.0, 0.0],
        1 => [0.0, 0.1, 0.0],
        2 => [0.0, 0.0, 0.1],
        _ => [0.07, -0.07, 0.0],
    };
    let levels = vec![0.75, 0.5, 0.25, 0.0];
    let points: [Vec<Vec<f64>>; 4] = std::array::from_fn(|c| {
        levels
            .iter()
            .map(|l| dir(c).iter().map(|d| d * (1.0 - l) * 2.0).collect())
            .collect()
    });
    Signatures::new(names(), healthy, vec![0.05; P], levels, points).expect("valid")
}

/// `statistic` with the default configuration, fitted on `healthy`
/// (without signatures).
fn fit(
    healthy: &IndicatorSeries,
    statistic: Statistic,
) -> Result<SequentialCalibration, DetectError> {
    SequentialCalibration::fit(
        healthy,
        None,
        &SequentialConfig {
            statistic,
            ..SequentialConfig::default()
        },
    )
}

const CHI2: Statistic = Statistic::ChiSquareCusum { allowance: 1.0 };

fn alarms(events: &[SequentialEvent]) -> Vec<&SequentialAlarm> {
    events
        .iter()
        .filter_map(SequentialEvent::as_alarm)
        .collect()
}

#[test]
fn the_false_alarm_count_on_independent_data_is_poisson_at_the_target() {
    // 60 alarms per hour: 600 expected in 10 h; the count must lie within
    // 4 Poisson standard deviations (and the threshold's own estimation
    // error from 10 h of calibration)
    let sig = signatures();
    for statistic in [
        Statistic::Hotelling,
        Statistic::ChiSquareCusum { allowance: 1.0 },
        Statistic::Mewma { smoothing: 0.2 },
        Statistic::Glr,
    ] {
        // a re-arm of 2 blocks: a minute's (the default) would merge
        // alarms a minute apart, the target's own spacing
        let config = SequentialConfig {
            statistic,
            false_alarms_per_hour: 60.0,
            rearm_blocks: 2,
            ..SequentialConfig::default()
        };
        let cal = SequentialCalibration::fit(&series(36_000, 1, [0.0; P], 0), Some(&sig), &config)
            .expect("fits");
        assert_eq!(cal.method, ThresholdMethod::Interpolated, "{statistic}");
        let events = cal
            .monitor()
            .expect("valid")
            .scan(&series(36_000, 2, [0.0; P], 0))
            .expect("scans");
        let n = alarms(&events).len() as f64;
        assert!(
            (n - 600.0).abs() < 4.0 * 600f64.sqrt() + 0.05 * 600.0,
            "{statistic}: {n} alarms in 10 h for a target of 600"
        );
    }
}

#[test]
fn an_extrapolated_threshold_is_quiet_on_independent_data() {
    // 0.5 per hour: the 200 000-block stream holds about 28, the tail fit
    // places the threshold; 10 h of independent data then see about 5
    let config = SequentialConfig {
        statistic: Statistic::ChiSquareCusum { allowance: 1.0 },
        false_alarms_per_hour: 0.1,
        ..SequentialConfig::default()
    };
    let cal =
        SequentialCalibration::fit(&series(36_000, 3, [0.0; P], 0), None, &config).expect("fits");
    assert!(
        matches!(cal.method, ThresholdMethod::ExponentialTail { .. }),
        "{:?}",
        cal.method
    );
    let events = cal
        .monitor()
        .expect("valid")
        .scan(&series(36_000, 4, [0.0; P], 0))
        .expect("scans");
    // expected 1; Poisson(1) exceeds 6 with probability 1e-4
    assert!(alarms(&events).len() <= 6, "{}", alarms(&events).len());
}

#[test]
fn the_glr_detects_and_isolates_a_persistent_shift_with_one_alarm() {
    let sig = signatures();
    let cal = SequentialCalibration::fit(
        &series(7200, 5, [0.0; P], 0),
        Some(&sig),
        &SequentialConfig::default(),
    )
    .expect("fits");
    // a 50 % rear-left fault: change 0.1 on `c`, from block 600 (601 s)
    let events = cal
        .monitor()
        .expect("valid")
        .scan(&series(1200, 6, [0.0, 0.0, 0.1], 600))
        .expect("scans");
    let found = alarms(&events);
    assert_eq!(found.len(), 1, "{events:?}");
    let a = found[0];
    // the matching hypothesis gains |w|²/2 ≈ 1.7 a block against a
    // threshold near 13 for 0.01 per hour: about 8 blocks
    assert!(a.time_s > 601.0 && a.time_s <= 611.0, "{a:?}");
    let (corner, remaining) = a.fault.expect("the GLR names a damper");
    assert_eq!(corner, Corner::RearLeft);
    assert!((remaining - 0.5).abs() <= 0.125, "{remaining}");
    assert!((a.onset_s - 600.0).abs() <= 3.0, "{a:?}");
}

#[test]
fn the_mewma_accumulates_a_shift_too_small_for_one_block() {
    // a shift of about two standard deviations on `c` (0.054 here): a
    // block alone seldom crosses Hotelling's threshold for 0.01 per hour
    // (its first alarm here after 492 s), the MEWMA's average over about
    // 9 blocks does within seconds (13 s here)
    let shift = [0.0, 0.0, 0.1];
    let healthy = series(7200, 11, [0.0; P], 0);
    let faulty = series(1200, 12, shift, 600);
    let delay = |statistic| {
        let events = fit(&healthy, statistic)
            .expect("fits")
            .monitor()
            .expect("valid")
            .scan(&faulty)
            .expect("scans");
        let found = alarms(&events);
        assert!(
            found.iter().all(|a| a.time_s > 601.0),
            "{statistic}: an alarm before the shift: {found:?}"
        );
        found.first().map(|a| a.time_s - 601.0)
    };
    let mewma = delay(Statistic::Mewma { smoothing: 0.2 }).expect("the MEWMA detects it");
    assert!(mewma <= 60.0, "MEWMA after {mewma} s");
    let hotelling = delay(Statistic::Hotelling);
    println!("first alarm after the shift: MEWMA {mewma} s, Hotelling {hotelling:?} s");
    match hotelling {
        None => {}
        Some(d) => assert!(
            d > 2.0 * mewma,
            "Hotelling after {d} s, MEWMA after {mewma} s"
        ),
    }
}

#[test]
fn a_standing_alarm_clears_after_the_fault_goes() {
    let cal = fit(&series(7200, 7, [0.0; P], 0), Statistic::Hotelling).expect("fits");
    let mut s = series(400, 8, [0.0; P], 0);
    // a large shift for blocks 100..150 only
    for r in 100..150 {
        s.values[r * P] += 1.0;
    }
    let events = cal.monitor().expect("valid").scan(&s).expect("scans");
    let kinds: Vec<&str> = events
        .iter()
        .map(|e| match e {
            SequentialEvent::Alarm(_) => "alarm",
            SequentialEvent::Cleared { .. } => "cleared",
            _ => "speed",
        })
        .collect();
    assert_eq!(kinds, vec!["alarm", "cleared"]);
    assert!((events[0].time_s() - 101.0).abs() < 1e-9);
    // cleared after the 30 re-arm blocks below the threshold
    assert!((events[1].time_s() - 180.0).abs() < 1e-9, "{events:?}");
}

#[test]
fn speeds_outside_the_calibrated_range_are_reported_and_not_used() {
    let cal = fit(&series(3600, 9, [0.0; P], 0), CHI2).expect("fits");
    let mut s = series(200, 10, [0.0; P], 0);
    for r in 50..80 {
        s.speed_mps[r] = 90.0;
        s.values[r * P] += 5.0; // would alarm if used
    }
    let mut m = cal.monitor().expect("valid");
    let events = m.scan(&s).expect("scans");
    assert!(alarms(&events).is_empty(), "{events:?}");
    assert!(matches!(
        events[0],
        SequentialEvent::SpeedOutOfRange { speed_mps, .. } if speed_mps == 90.0
    ));
    assert!(matches!(events[1], SequentialEvent::SpeedInRange { .. }));
    assert_eq!(events.len(), 2);
    assert_eq!(m.blocks_out_of_range(), 30);
    assert_eq!(m.blocks_used(), 170);
}

#[test]
fn rebasing_moves_the_mean_to_the_vehicles_own() {
    let cal = fit(&series(3600, 11, [0.0; P], 0), CHI2).expect("fits");
    // a vehicle whose healthy level of `a` is 0.1 higher
    let own = series(300, 12, [0.1, 0.0, 0.0], 0);
    let moved = cal.rebased(&own).expect("rebases");
    let before = cal.schedule.bins()[0].mean[0];
    let after = moved.schedule.bins()[0].mean[0];
    assert!((after - before - 0.1).abs() < 0.02, "{before} {after}");
    // its running raises alarms against the fleet schedule, none against
    // its own
    let run = series(600, 13, [0.1, 0.0, 0.0], 0);
    assert!(!alarms(&cal.monitor().expect("valid").scan(&run).expect("scans")).is_empty());
    assert!(alarms(&moved.monitor().expect("valid").scan(&run).expect("scans")).is_empty());
}

/// The MEWMA's threshold from blocks resampled one at a time and from
/// runs held at one speed: one draw is another, and the speed-held runs
/// keep the speed's share of the schedule's error, so they differ.
#[test]
fn the_resampling_asked_for_is_the_one_used() {
    let healthy = series(3600, 16, [0.0; P], 0);
    let threshold = |resampling| {
        SequentialCalibration::fit(
            &healthy,
            None,
            &SequentialConfig {
                statistic: Statistic::Mewma { smoothing: 0.2 },
                resampling,
                ..SequentialConfig::default()
            },
        )
        .expect("fits")
        .threshold
    };
    let independent = threshold(Resampling::default());
    assert_eq!(independent, threshold(Resampling::InTime { run_blocks: 1 }));
    assert_ne!(
        independent,
        threshold(Resampling::InTime { run_blocks: 30 })
    );
    assert_ne!(
        independent,
        threshold(Resampling::SpeedHeld { run_blocks: 30 })
    );
}

#[test]
fn bad_settings_are_refused_naming_them() {
    let healthy = series(3600, 14, [0.0; P], 0);
    let glr_without = SequentialCalibration::fit(&healthy, None, &SequentialConfig::default());
    assert!(glr_without
        .expect_err("no signatures")
        .to_string()
        .contains("signatures"));
    let few = series(20, 15, [0.0; P], 0);
    let e = fit(&few, Statistic::Hotelling).expect_err("too few blocks");
    assert!(e.to_string().contains("blocks"), "{e}");
    let no_runs = SequentialCalibration::fit(
        &healthy,
        None,
        &SequentialConfig {
            statistic: Statistic::Hotelling,
            resampling: Resampling::SpeedHeld { run_blocks: 0 },
            ..SequentialConfig::default()
        },
    );
    let e = no_runs.expect_err("runs of no block");
    assert!(e.to_string().contains("resampling"), "{e}");
    let mut cal = fit(&healthy, Statistic::Hotelling).expect("fits");
    cal.threshold = -1.0;
    assert!(cal
        .monitor()
        .expect_err("negative threshold")
        .to_string()
        .contains("sequential.threshold"));
    let sig = signatures();
    for (config, name) in [
        (
            SequentialConfig {
                transient_blocks: MAX_TRANSIENT_BLOCKS + 1,
                ..SequentialConfig::default()
            },
            "transient_blocks",
        ),
        (
            SequentialConfig {
                transient_z: f64::NAN,
                ..SequentialConfig::default()
            },
            "transient_z",
        ),
    ] {
        let e = SequentialCalibration::fit(&healthy, Some(&sig), &config).expect_err(name);
        assert!(e.to_string().contains(name), "{e}");
    }
    let mut glr = SequentialCalibration::fit(&healthy, Some(&sig), &SequentialConfig::default())
        .expect("fits");
    glr.transient.level = 0.0;
    let e = glr.monitor().expect_err("a gate at 0");
    assert!(e.to_string().contains("sequential.transient.level"), "{e}");
}

#[test]
fn blocks_after_a_gap_stay_on_the_clean_records_grid() {
    // rows at every frame (as a detector gives them), the value the frame
    // index; a dropout of frames 503..=731 and the window refilling after it
    let row_frames = |with_gap: bool| -> IndicatorSeries {
        let mut s = IndicatorSeries::new(names(), TIMING);
        for f in 7..2000usize {
            if with_gap && (503..742).contains(&f) {
                continue;
            }
            s.push_row(f, 50.0, &[f as f64, 0.0, 0.0]);
        }
        s
    };
    let frames = |s: &IndicatorSeries| -> Vec<usize> {
        blocks_of(s)
            .values
            .chunks(P)
            .map(|r| r[0] as usize)
            .collect()
    };
    let clean = frames(&row_frames(false));
    let gapped = frames(&row_frames(true));
    assert!(clean.windows(2).all(|w| w[1] - w[0] == 10), "{clean:?}");
    let expected: Vec<usize> = clean
        .iter()
        .copied()
        .filter(|f| !(503..742).contains(f))
        .collect();
    assert_eq!(gapped, expected);
    // the monitor takes the same rows
    let mut grid = BlockGrid::new(10);
    let taken: Vec<usize> = (7..2000)
        .filter(|f| !(503..742).contains(f))
        .filter(|&f| grid.take(f))
        .collect();
    assert_eq!(taken, expected);
}

#[test]
fn a_glr_fitted_on_a_short_record_holds_its_target_on_new_data() {
    // a vehicle holding 50 m/s, calibrated on 150 blocks (300 s of 2 s
    // windows); hypotheses of a fifth to four fifths of a noise unit along
    // one indicator, whose CUSUMs rise often: the baseline's own error
    // (0.08 noise units on average) is comparable with their drift, and
    // the resampled stream's tail cannot reach beyond its 150 blocks
    let sig = mild_signatures();
    let config = SequentialConfig {
        statistic: Statistic::Glr,
        false_alarms_per_hour: 0.1,
        ..SequentialConfig::default()
    };
    let hypotheses = FaultHypothesis::from_signatures(&sig).len();
    let bound = threshold::likelihood_bound(hypotheses, TIMING.window_s, 0.1);
    let mut total = 0;
    for seed in 0..12 {
        let cal = SequentialCalibration::fit(
            &series_at(150, 100 + seed, [0.0; P], 0, |_| 50.0),
            Some(&sig),
            &config,
        )
        .expect("fits");
        assert!(
            cal.threshold >= bound - 1e-12,
            "{} below {bound}",
            cal.threshold
        );
        let events = cal
            .monitor()
            .expect("valid")
            .scan(&series_at(7200, 200 + seed, [0.0; P], 0, |_| 50.0))
            .expect("scans");
        total += alarms(&events).len();
    }
    // 24 h at 0.1 per hour: 2.4 expected; Poisson(2.4) exceeds 9 with
    // probability 3e-4 (the bound is conservative on Gaussian blocks)
    assert!(total <= 9, "{total} alarms in 24 h");
}

/// Signatures of a fifth to four fifths of a noise unit along one
/// indicator per corner (the fourth corner against the first).
fn mild_signatures() -> Signatures {
    let levels = vec![0.75, 0.5, 0.25, 0.0];
    let points: [Vec<Vec<f64>>; 4] = std::array::from_fn(|c| {
        levels
            .iter()
            .map(|l| {
                let mut d = [0.0; P];
                d[c % P] = if c < P { 0.04 } else { -0.04 } * (1.0 - l);
                d.to_vec()
            })
            .collect()
    });
    Signatures::new(names(), vec![0.0; P], vec![0.05; P], levels, points).expect("valid")
}

#[test]
fn the_baseline_margin_keeps_the_baselines_own_error_from_raising_alarms() {
    // calibrated on 150 blocks at 50 m/s; the vehicle's true healthy mean
    // lies two standard errors of that baseline along the first indicator
    // (the direction of the front-left hypotheses), as one calibration in
    // 40 does: without the margin the mildest hypothesis drifts up and
    // alarms (one standing alarm); with the default margin it stays quiet
    let sig = mild_signatures();
    let (mut without, mut with) = (0, 0);
    for seed in 0..5 {
        let record = series_at(150, 300 + seed, [0.0; P], 0, |_| 50.0);
        let fitted = |baseline_margin| {
            SequentialCalibration::fit(
                &record,
                Some(&sig),
                &SequentialConfig {
                    statistic: Statistic::Glr,
                    false_alarms_per_hour: 0.1,
                    baseline_margin,
                    ..SequentialConfig::default()
                },
            )
            .expect("fits")
        };
        let (plain, margined) = (fitted(0.0), fitted(BASELINE_MARGIN));
        // the fitted schedule's own mean along `a`, moved by two standard
        // errors of it
        let bin = &plain.schedule.bins()[0];
        let offset = bin.mean[0] - healthy_mean(50.0)[0] + 2.0 * (bin.cov[0] / 150.0).sqrt();
        let run = series_at(3600, 400 + seed, [offset, 0.0, 0.0], 0, |_| 50.0);
        let alarmed = |cal: &SequentialCalibration| {
            !alarms(&cal.monitor().expect("valid").scan(&run).expect("scans")).is_empty()
        };
        without += usize::from(alarmed(&plain));
        with += usize::from(alarmed(&margined));
    }
    assert!(
        without >= 4,
        "without the margin {without} of 5 hours alarmed"
    );
    assert_eq!(with, 0, "with the margin {with} of 5 hours alarmed");
}

/// [`signatures`] with the front-left and rear-left changes swapped: a
/// vehicle at another speed, where each damper moves other indicators.
fn swapped_signatures() -> Signatures {
    let s = signatures();
    let mut points = s.points().clone();
    points.swap(0, 2);
    Signatures::new(
        names(),
        s.healthy().to_vec(),
        s.scale().to_vec(),
        s.levels().to_vec(),
        points,
    )
    .expect("valid")
}

#[test]
fn the_glr_judges_each_block_against_the_changes_at_its_speed() {
    // at 30 m/s the front-left damper moves `a` and the rear-left `c`; at
    // 70 m/s the other way round. Healthy running over 30-70 m/s; a
    // rear-left fault at 70 m/s moves `a`
    let family =
        crate::SignatureFamily::new(vec![30.0, 70.0], vec![signatures(), swapped_signatures()])
            .expect("valid");
    let healthy = series(7200, 21, [0.0; P], 0);
    let fit = |family: Option<&crate::SignatureFamily>| {
        SequentialCalibration::fit_over_speed(
            &healthy.names,
            healthy.timing,
            &blocks_of(&healthy),
            Some(&signatures()),
            OverSpeed {
                family,
                predicted: None,
            },
            &SequentialConfig::default(),
        )
        .expect("fits")
    };
    let faulty = series_at(600, 22, [0.1, 0.0, 0.0], 300, |_| 70.0);
    let named = |cal: &SequentialCalibration| {
        let events = cal.monitor().expect("valid").scan(&faulty).expect("scans");
        let found = alarms(&events);
        assert_eq!(found.len(), 1, "{events:?}");
        assert!(found[0].time_s > 301.0, "{:?}", found[0]);
        found[0].fault.expect("a damper").0
    };
    let over = fit(Some(&family));
    assert_eq!(over.hypothesis_speeds_mps, vec![30.0, 70.0]);
    assert!(over.hypotheses.iter().all(|h| h.over_speed.len() == 2));
    assert_eq!(named(&over), Corner::RearLeft);
    // one set of changes at every speed names the damper that moves `a`
    // at 30 m/s
    let fixed = fit(None);
    assert!(fixed.hypothesis_speeds_mps.is_empty());
    assert_eq!(named(&fixed), Corner::FrontLeft);
    // halfway in speed, halfway between the changes
    let h = &over.hypotheses[0];
    let mut d = vec![0.0; P];
    h.change_at(&over.hypothesis_speeds_mps, 50.0, &mut d);
    for (i, x) in d.iter().enumerate() {
        assert!((x - 0.5 * (h.over_speed[0][i] + h.over_speed[1][i])).abs() < 1e-15);
    }
    h.change_at(&over.hypothesis_speeds_mps, 90.0, &mut d);
    assert_eq!(d, h.over_speed[1]);
}

#[test]
fn a_schedule_predicted_beyond_the_recorded_speed_monitors_there_and_says_so() {
    // recorded at 50 m/s only; healthy running simulated at 30-70 m/s
    // whose mean is off by a constant (a model error the recording shows)
    let recorded = series_at(3600, 31, [0.0; P], 0, |_| 50.0);
    let mut simulated = blocks_of(&series_at(4000, 32, [0.0; P], 0, |k| {
        30.0 + 10.0 * (k % 5) as f64
    }));
    for v in simulated.values.chunks_exact_mut(P) {
        v[0] += 0.2;
        v[2] -= 0.1;
    }
    let fit = |predicted: Option<PredictedRunning<'_>>| {
        SequentialCalibration::fit_over_speed(
            &recorded.names,
            recorded.timing,
            &blocks_of(&recorded),
            None,
            OverSpeed {
                family: None,
                predicted,
            },
            &SequentialConfig {
                statistic: CHI2,
                ..SequentialConfig::default()
            },
        )
        .expect("fits")
    };
    let cal = fit(Some(PredictedRunning {
        simulated: &SimulatedRunning {
            blocks: simulated.clone(),
            model_error: Vec::new(),
        },
        lowest_mps: 30.0,
        highest_mps: 70.0,
    }));
    assert_eq!(cal.schedule.predicted_mps(), Some((30.0, 70.0)));
    assert!(
        cal.summary()
            .contains("predicted over 30.0-70.0 m/s (4 bins)"),
        "{}",
        cal.summary()
    );
    // healthy at 30 m/s: monitored, quiet
    let mut m = cal.monitor().expect("valid");
    let events = m
        .scan(&series_at(1800, 33, [0.0; P], 0, |_| 30.0))
        .expect("scans");
    assert!(events.is_empty(), "{events:?}");
    assert_eq!((m.blocks_used(), m.blocks_predicted()), (1800, 1800));
    // a change at 30 m/s: an alarm that says its speed was predicted
    let events = cal
        .monitor()
        .expect("valid")
        .scan(&series_at(600, 34, [0.15, 0.0, 0.0], 300, |_| 30.0))
        .expect("scans");
    let found = alarms(&events);
    assert_eq!(found.len(), 1, "{events:?}");
    assert!(
        found[0].predicted && found[0].time_s >= 301.0,
        "{:?}",
        found[0]
    );
    // without the prediction the same running is not monitored, and says so
    let mut m = fit(None).monitor().expect("valid");
    let events = m
        .scan(&series_at(100, 33, [0.0; P], 0, |_| 30.0))
        .expect("scans");
    assert!(
        matches!(events[..], [SequentialEvent::SpeedOutOfRange { .. }]),
        "{events:?}"
    );
    assert_eq!(m.blocks_used(), 0);
}

#[test]
fn predicted_bins_share_their_error_and_recorded_ones_do_not() {
    let bin = |centre_mps: f64, blocks: usize, predicted: bool| SpeedBin {
        centre_mps,
        blocks,
        mean: vec![0.0; P],
        cov: (0..P * P)
            .map(|k| if k % (P + 1) == 0 { 1.0 } else { 0.0 })
            .collect(),
        predicted,
    };
    let schedule = SpeedSchedule::new(
        names(),
        vec![
            bin(50.0, 100, false),
            bin(60.0, 4, true),
            bin(70.0, 16, true),
        ],
        50.0,
        50.0,
        1.0,
    )
    .expect("valid");
    // halfway between two predicted bins: one model's error, (½·½ + ½·¼)²
    assert!((schedule.mean_error_factor(65.0) - 0.375_f64.powi(2)).abs() < 1e-15);
    // halfway between the recorded bin and a predicted one: independent,
    // ¼·(1/100) + ¼·(1/4)
    assert!((schedule.mean_error_factor(55.0) - (0.0025 + 0.0625)).abs() < 1e-15);
    assert_eq!(schedule.mean_error_factor(70.0), 1.0 / 16.0);
}

/// `series` with `add` on the rows of blocks `blocks`.
fn with_blocks(
    series: &IndicatorSeries,
    blocks: std::ops::Range<usize>,
    add: [f64; P],
) -> IndicatorSeries {
    let mut out = IndicatorSeries::new(names(), TIMING);
    for r in 0..series.len() {
        let mut x: Vec<f64> = series.row(r).to_vec();
        if blocks.contains(&r) {
            x.iter_mut().zip(add).for_each(|(v, a)| *v += a);
        }
        out.push_row(series.index[r], series.speed_mps[r], &x);
    }
    out.frames = series.frames;
    out
}

#[test]
fn the_gate_is_the_chi_square_quantile() {
    // χ² upper 0.1 % points (scipy.stats.chi2.isf(1e-3, p)) for p = 3, 8, 20
    for (p, exact) in [(3, 16.266), (8, 26.125), (20, 45.315)] {
        let gate = TransientGate::at_quantile(2, p, TRANSIENT_Z);
        let tolerance = if p == 3 { 0.02 } else { 0.008 };
        assert!(
            (gate.level / exact - 1.0).abs() < tolerance,
            "{p}: {}",
            gate.level
        );
        assert!(gate.is_on());
    }
    assert!(!TransientGate::OFF.is_on());
    assert!(!TransientGate::at_quantile(0, 3, TRANSIENT_Z).is_on());
}

#[test]
fn a_block_no_hypothesis_explains_is_a_transient_and_a_run_of_them_a_change() {
    let sig = signatures();
    let healthy = series(7200, 5, [0.0; P], 0);
    let fit = |transient_blocks| {
        SequentialCalibration::fit(
            &healthy,
            Some(&sig),
            &SequentialConfig {
                transient_blocks,
                ..SequentialConfig::default()
            },
        )
        .expect("fits")
    };
    let (gated, ungated) = (fit(TRANSIENT_BLOCKS), fit(0));
    assert!(gated.transient.is_on() && !ungated.transient.is_on());
    // three times the worst rear-left change on `c`, and 20 noise units
    // on `a` that no damper moves that way with: a rail defect, say
    let spike = [1.0, 0.0, 0.6];
    let fresh = series(1200, 6, [0.0; P], 0);
    let once = with_blocks(&fresh, 600..601, spike);
    let events = ungated
        .monitor()
        .expect("valid")
        .scan(&once)
        .expect("scans");
    assert_eq!(
        alarms(&events).len(),
        1,
        "without the gate it alarms: {events:?}"
    );
    let mut monitor = gated.monitor().expect("valid");
    let events = monitor.scan(&once).expect("scans");
    assert!(alarms(&events).is_empty(), "{events:?}");
    let transients: Vec<_> = events
        .iter()
        .filter(|e| matches!(e, SequentialEvent::Transient { .. }))
        .collect();
    assert_eq!(transients.len(), 1, "{events:?}");
    let SequentialEvent::Transient {
        frame,
        blocks,
        unexplained,
        ..
    } = *transients[0]
    else {
        unreachable!()
    };
    assert_eq!((frame, blocks), (once.index[600], 1));
    assert!(unexplained > gated.transient.level);
    assert_eq!(monitor.blocks_transient(), 1);
    // the same for longer than a transient: a change, alarmed late by the
    // blocks held
    let long = with_blocks(&fresh, 600..606, spike);
    let late = alarms(&gated.monitor().expect("valid").scan(&long).expect("scans"))
        .first()
        .map(|a| a.frame)
        .expect("a persistent change alarms");
    let early = alarms(
        &ungated
            .monitor()
            .expect("valid")
            .scan(&long)
            .expect("scans"),
    )[0]
    .frame;
    assert_eq!(late, long.index[600 + TRANSIENT_BLOCKS], "early {early}");
    assert_eq!(early, long.index[600]);
}
