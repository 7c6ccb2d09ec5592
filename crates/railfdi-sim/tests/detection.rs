//! What the detectors must show on the thesis vehicle (bilinear dampers,
//! 50 m/s, the thesis track): detection within 0.5 s (CCF coefficient) or
//! 1.2 s (relative variance), isolation of every damper of both bogies,
//! remaining damping within 0.07 (CCF) or 0.12 (RV), no false alarm in 10
//! minutes of healthy running, and what each detector does where it
//! cannot. Each bound sits a little above the figure measured, written
//! beside it.
//!
//! `cargo test --release -p railfdi-sim --test detection -- --nocapture`
//! prints every case.

use railfdi_detect::{
    lowest_rv_rule, thesis_ccf_rule, Calibration, Detector, DetectorConfig, DetectorKind,
    IndicatorSeries, Rule, Signatures, WindowMonitor,
};
use railfdi_sim::{calibrate_signatures, Scenario};
use railfdi_track::InputVariant;
use railfdi_vehicle::{Bogie, Corner};

const ONSET_S: f64 = 5.0;
const LEVELS: [f64; 4] = [0.75, 0.5, 0.25, 0.0];
const FALSE_ALARMS_PER_HOUR: f64 = 0.01;

/// The thesis's detector: its prefilter (the notch alone for the CCF
/// coefficient), as these checks are the thesis's.
fn make(kind: DetectorKind) -> impl Fn() -> Result<Box<dyn Detector>, railfdi_detect::DetectError> {
    move || kind.build_thesis(DetectorConfig::default())
}

fn healthy_series(
    kind: DetectorKind,
    variant: InputVariant,
    speed: f64,
    seed: u64,
) -> IndicatorSeries {
    let s = Scenario {
        duration_s: 600.0,
        seed,
        ..Scenario::thesis(speed, variant).expect("valid")
    };
    let frames = s.simulate().expect("simulates");
    make(kind)().expect("valid").run(&frames[0])
}

fn calibration(kind: DetectorKind, variant: InputVariant) -> Calibration {
    let series = healthy_series(kind, variant, 50.0, 1000);
    Calibration::fit(&series, Rule::Immediate, FALSE_ALARMS_PER_HOUR).expect("calibrates")
}

fn signatures(kind: DetectorKind, variant: InputVariant, bogie: Bogie) -> Signatures {
    let base = Scenario {
        seed: 5000 + 100 * bogie.index() as u64,
        ..Scenario::thesis(50.0, variant).expect("valid")
    };
    calibrate_signatures(&make(kind), &base, bogie, &LEVELS).expect("calibrates")
}

struct Outcome {
    delay_s: Option<f64>,
    early_alarms: usize,
    observed: Vec<f64>,
    change: Vec<f64>,
}

fn run_fault(
    kind: DetectorKind,
    variant: InputVariant,
    cal: &Calibration,
    bogie: Bogie,
    corner: Corner,
    level: f64,
) -> Outcome {
    let s = Scenario {
        seed: 77 + corner as u64,
        ..Scenario::thesis(50.0, variant)
            .expect("valid")
            .with_fault(bogie, corner, level, ONSET_S)
            .expect("valid")
    };
    let frames = s.simulate().expect("simulates");
    let series = make(kind)().expect("valid").run(&frames[bogie.index()]);
    let alarms = WindowMonitor::new(cal.clone())
        .expect("valid")
        .scan(&series)
        .expect("the calibrated detector");
    // once the window (2 s) and the wheelbase delay hold only fault data
    let (observed, _) = series.mean_between(ONSET_S + series.timing.settle_s(), f64::INFINITY);
    let change = observed
        .iter()
        .zip(&cal.baseline.mean)
        .map(|(o, m)| o - m)
        .collect();
    Outcome {
        delay_s: alarms
            .iter()
            .find(|a| a.time_s >= ONSET_S)
            .map(|a| a.time_s - ONSET_S),
        early_alarms: alarms.iter().filter(|a| a.time_s < ONSET_S).count(),
        observed,
        change,
    }
}

/// Every damper of both bogies at 50 % and 25 %: detected within
/// `max_delay_s`, isolated, severity within `max_error`. Returns the
/// thesis rule's verdicts.
fn detect_and_isolate_all(
    kind: DetectorKind,
    variant: InputVariant,
    max_delay_s: f64,
    max_error: f64,
) -> Vec<(Corner, Option<Corner>)> {
    let cal = calibration(kind, variant);
    println!(
        "{} {variant:?}: threshold {:.2}",
        kind.name(),
        cal.threshold
    );
    let mut rule = Vec::new();
    for bogie in Bogie::ALL {
        let sig = signatures(kind, variant, bogie);
        for corner in Corner::ALL {
            for level in [0.5, 0.25] {
                let o = run_fault(kind, variant, &cal, bogie, corner, level);
                let iso = sig.isolate(&o.observed).expect("isolates");
                println!(
                    "  {bogie:?} {corner} {:>3.0} %: alarm after {:?} s, isolated {} ({:.1} vs {:.1}), remaining {:.2}",
                    100.0 * level,
                    o.delay_s,
                    iso.corner,
                    iso.distance,
                    iso.runner_up_distance,
                    iso.remaining
                );
                assert_eq!(
                    o.early_alarms, 0,
                    "{bogie:?} {corner} {level}: alarm before onset"
                );
                let delay = o
                    .delay_s
                    .unwrap_or_else(|| panic!("{bogie:?} {corner} {level}: not detected"));
                assert!(
                    delay <= max_delay_s,
                    "{bogie:?} {corner} {level}: {delay} s"
                );
                assert_eq!(iso.corner, corner, "{bogie:?} {corner} {level}");
                assert!(
                    (iso.remaining - level).abs() <= max_error,
                    "{bogie:?} {corner} {level}: {}",
                    iso.remaining
                );
                rule.push((
                    corner,
                    match kind {
                        DetectorKind::CcfCoefficient => {
                            thesis_ccf_rule(&o.change.clone().try_into().expect("9 values"))
                        }
                        _ => Some(lowest_rv_rule(
                            &o.observed.clone().try_into().expect("4 values"),
                        )),
                    },
                ));
            }
        }
    }
    rule
}

#[test]
fn ccf_coefficient_detects_and_isolates_every_damper_with_the_consistent_input() {
    // measured: delays up to 0.37 s, severity within 0.05
    let rule = detect_and_isolate_all(
        DetectorKind::CcfCoefficient,
        InputVariant::Consistent,
        0.5,
        0.07,
    );
    // the thesis's sign logic holds here too
    assert!(rule.iter().all(|(c, r)| Some(*c) == *r), "{rule:?}");
}

#[test]
fn ccf_coefficient_detects_and_isolates_every_damper_with_the_thesis_input() {
    // measured: delays up to 0.37 s, severity within 0.05
    let rule = detect_and_isolate_all(
        DetectorKind::CcfCoefficient,
        InputVariant::Thesis,
        0.5,
        0.07,
    );
    assert!(rule.iter().all(|(c, r)| Some(*c) == *r), "{rule:?}");
}

#[test]
fn relative_variance_detects_and_isolates_every_damper_with_the_thesis_input() {
    // measured: delays up to 0.96 s, severity within 0.09
    let rule = detect_and_isolate_all(
        DetectorKind::RelativeVariance,
        InputVariant::Thesis,
        1.2,
        0.12,
    );
    // with the thesis input the faulty corner also has the lowest RV
    assert!(rule.iter().all(|(c, r)| Some(*c) == *r), "{rule:?}");
}

/// With the consistent input the primary resonance dominates the corner
/// variances: a 50 % front fault barely moves the front RVs (SPEC §3), so
/// the statistic stays under the threshold and the lowest RV is a rear
/// corner. Rear faults still show.
#[test]
fn relative_variance_with_the_consistent_input_misses_half_front_faults() {
    let kind = DetectorKind::RelativeVariance;
    let variant = InputVariant::Consistent;
    let cal = calibration(kind, variant);
    let sig = signatures(kind, variant, Bogie::Leading);
    let fl = run_fault(kind, variant, &cal, Bogie::Leading, Corner::FrontLeft, 0.5);
    println!("FL 50 %: delay {:?}, RV {:?}", fl.delay_s, fl.observed);
    assert!(
        fl.delay_s.is_none_or(|d| d > 2.5),
        "unexpectedly detected: {:?}",
        fl.delay_s
    );
    let obs: [f64; 4] = fl.observed.clone().try_into().expect("4 values");
    assert_ne!(lowest_rv_rule(&obs), Corner::FrontLeft);
    // the calibrated signature still points at the right corner, weakly
    let iso = sig.isolate(&fl.observed).expect("isolates");
    println!(
        "  signatures: {} ({:.1} vs {:.1})",
        iso.corner, iso.distance, iso.runner_up_distance
    );
    assert_eq!(iso.corner, Corner::FrontLeft);
    let rl = run_fault(kind, variant, &cal, Bogie::Leading, Corner::RearLeft, 0.5);
    assert!(rl.delay_s.is_some_and(|d| d <= 2.5), "{:?}", rl.delay_s);
}

/// A damper at zero: both detectors still detect, isolate and grade it.
/// The relative variance of a faulty front corner is not monotonic in the
/// damping (lower at 25 % than at 0 %: below half damping the corner's
/// own resonance grows), so that one indicator cannot grade severity; the
/// whole RV vector, matched against the calibrated curve, still does.
#[test]
fn complete_failure() {
    for (kind, variant) in [
        (DetectorKind::CcfCoefficient, InputVariant::Consistent),
        (DetectorKind::RelativeVariance, InputVariant::Thesis),
    ] {
        let cal = calibration(kind, variant);
        let sig = signatures(kind, variant, Bogie::Leading);
        for corner in Corner::ALL {
            let o = run_fault(kind, variant, &cal, Bogie::Leading, corner, 0.0);
            let iso = sig.isolate(&o.observed).expect("isolates");
            println!(
                "{} {corner} 0 %: delay {:?}, isolated {}, remaining {:.2}",
                kind.name(),
                o.delay_s,
                iso.corner,
                iso.remaining
            );
            // measured: remaining at most 0.04, delays up to 0.69 s
            assert_eq!(iso.corner, corner);
            assert!(iso.remaining <= 0.06, "{}", iso.remaining);
            assert!(o.delay_s.is_some_and(|d| d <= 1.0), "{:?}", o.delay_s);
        }
    }
    // the non-monotonic front RV, from the signatures
    let sig = signatures(
        DetectorKind::RelativeVariance,
        InputVariant::Thesis,
        Bogie::Leading,
    );
    let rv_fl = |level: usize| sig.points()[0][level][0];
    println!(
        "RV_FL at 75/50/25/0 %: {:.3} {:.3} {:.3} {:.3}",
        rv_fl(0),
        rv_fl(1),
        rv_fl(2),
        rv_fl(3)
    );
    assert!(rv_fl(3) > rv_fl(2));
}

fn alarms(cal: &Calibration, series: &IndicatorSeries) -> usize {
    WindowMonitor::new(cal.clone())
        .expect("valid")
        .scan(series)
        .expect("the calibrated detector")
        .len()
}

#[test]
fn no_false_alarm_in_ten_minutes_of_healthy_running() {
    for variant in [InputVariant::Consistent, InputVariant::Thesis] {
        for kind in DetectorKind::ALL {
            let cal = calibration(kind, variant);
            let at50 = alarms(&cal, &healthy_series(kind, variant, 50.0, 2000));
            println!(
                "{variant:?} {}: threshold {:.2}, 50 m/s: {at50} alarms",
                kind.name(),
                cal.threshold
            );
            assert_eq!(at50, 0, "{variant:?} {}", kind.name());
        }
        // thresholds set at 50 m/s, run at 25 m/s: the CCF coefficient holds
        let kind = DetectorKind::CcfCoefficient;
        let at25 = alarms(
            &calibration(kind, variant),
            &healthy_series(kind, variant, 25.0, 3000),
        );
        println!("{variant:?} ccf_coefficient, calibrated at 50, 25 m/s: {at25} alarms");
        assert_eq!(at25, 0);
    }
}

/// Relative variance across speed: the healthy front/rear asymmetry of the
/// vehicle depends on speed (with the thesis input RV_FL is 1.04 at 50 m/s
/// and 0.98 at 25 m/s, four times its 2 s standard deviation), so a
/// threshold set on 50 m/s data alone raises alarms at 25 m/s. Calibrating
/// on healthy running at both speeds removes them and still detects a
/// 50 % fault within 2 s.
#[test]
fn relative_variance_across_speeds_needs_a_calibration_that_covers_them() {
    let kind = DetectorKind::RelativeVariance;
    let variant = InputVariant::Thesis;
    let only50 = calibration(kind, variant);
    let healthy25 = healthy_series(kind, variant, 25.0, 3000);
    let false_alarms = alarms(&only50, &healthy25);
    println!("calibrated at 50 m/s only: {false_alarms} alarms in 10 min at 25 m/s");
    assert!(false_alarms > 0);
    let mut pooled = healthy_series(kind, variant, 50.0, 1000);
    pooled
        .append(&healthy_series(kind, variant, 25.0, 1001))
        .expect("same indicators");
    let both =
        Calibration::fit(&pooled, Rule::Immediate, FALSE_ALARMS_PER_HOUR).expect("calibrates");
    let at25 = alarms(&both, &healthy25);
    let at50 = alarms(&both, &healthy_series(kind, variant, 50.0, 2000));
    println!(
        "calibrated at 50 and 25 m/s: threshold {:.2}, {at50} alarms at 50, {at25} at 25",
        both.threshold
    );
    assert_eq!((at50, at25), (0, 0));
    for corner in Corner::ALL {
        let o = run_fault(kind, variant, &both, Bogie::Leading, corner, 0.5);
        println!(
            "{corner} 50 % with the pooled calibration: delay {:?} s",
            o.delay_s
        );
        // measured: up to 1.45 s (the pooled threshold is higher)
        assert!(
            o.delay_s.is_some_and(|d| d <= 2.0),
            "{corner}: {:?}",
            o.delay_s
        );
    }
}

/// The thesis's speed-robustness contrast: RMS and variance thresholds set
/// at 50 m/s fail at 25 m/s, where the vibration level is lower (false
/// alarms on healthy running, or the 50 % fault missed or misplaced),
/// while the CCF coefficient keeps working (tested above).
#[test]
fn rms_and_variance_thresholds_do_not_carry_over_to_another_speed() {
    for variant in [InputVariant::Consistent, InputVariant::Thesis] {
        for kind in [DetectorKind::Rms, DetectorKind::Variance] {
            let cal = calibration(kind, variant);
            let sig = signatures(kind, variant, Bogie::Leading);
            let false_alarms = alarms(&cal, &healthy_series(kind, variant, 25.0, 3000));
            let s = Scenario {
                seed: 77,
                ..Scenario::thesis(25.0, variant)
                    .expect("valid")
                    .with_fault(Bogie::Leading, Corner::FrontLeft, 0.5, ONSET_S)
                    .expect("valid")
            };
            let frames = s.simulate().expect("simulates");
            let series = make(kind)().expect("valid").run(&frames[0]);
            let found = WindowMonitor::new(cal.clone())
                .expect("valid")
                .scan(&series)
                .expect("the calibrated detector")
                .iter()
                .any(|a| (ONSET_S..=ONSET_S + 2.5).contains(&a.time_s));
            let (observed, _) =
                series.mean_between(ONSET_S + series.timing.settle_s(), f64::INFINITY);
            let isolated = sig.isolate(&observed).expect("isolates").corner;
            println!(
                "{variant:?} {}: 25 m/s healthy alarms {false_alarms}, FL 50 % detected {found}, isolated {isolated}",
                kind.name()
            );
            assert!(false_alarms > 0 || !found || isolated != Corner::FrontLeft);
        }
    }
}
