//! Stored calibrations: a valid file round-trips, and no file, however
//! mutated, panics the path from text to alarms and isolation: each one is
//! either accepted (and then runs) or refused with a typed error.
#![cfg(feature = "serde")]

use proptest::prelude::*;
use railfdi_core::Bogie;
use railfdi_detect::sequential::{
    blocks_of, OverSpeed, PredictedRunning, SequentialCalibration, SequentialConfig,
};
use railfdi_detect::{
    CalibratedSignatures, Calibration, DetectError, DetectorCalibration, DetectorConfig,
    DetectorKind, DetectorSpec, Frame, Rule, Signatures, StoredCalibration,
};
use toml::Value;

/// Bounded pseudo-noise frames at 200 Hz, 50 m/s.
fn frames(n: u64) -> Vec<Frame> {
    let u = |k: u64, p: u64, m: u64| ((k * p) % m) as f64 / m as f64 - 0.5;
    (0..n)
        .map(|k| Frame {
            bounce_mps2: u(k, 7919, 1009),
            pitch_radps2: u(k, 104_729, 997) + 0.3 * u(k, 7919, 1009),
            roll_radps2: u(k, 15_485_863, 991),
            speed_mps: 50.0,
        })
        .collect()
}

fn spec() -> DetectorSpec {
    DetectorSpec::with_default_prefilter(
        DetectorKind::CcfCoefficient,
        DetectorConfig {
            sample_rate_hz: 200.0,
            window_s: 1.5,
            ..DetectorConfig::default()
        },
    )
}

/// The same signatures with every mean moved by `by`.
fn shifted(s: &Signatures, by: f64) -> Signatures {
    let moved = |v: &[f64]| v.iter().map(|x| x + by).collect::<Vec<f64>>();
    Signatures::new(
        s.names().to_vec(),
        moved(s.healthy()),
        s.scale().to_vec(),
        s.levels().to_vec(),
        std::array::from_fn(|c| s.points()[c].iter().map(|p| moved(p)).collect()),
    )
    .expect("valid signatures")
}

/// A valid calibration with signatures (synthetic severity curves) over
/// two speeds.
fn valid() -> DetectorCalibration {
    let series = spec().build().expect("valid").run(&frames(30_000));
    let cal = Calibration::fit(&series, Rule::Persistence { samples: 3 }, 0.01).expect("fits");
    let n = cal.baseline.names.len();
    let levels = vec![0.75, 0.5, 0.25, 0.0];
    let points = std::array::from_fn(|c| {
        levels
            .iter()
            .map(|l| {
                (0..n)
                    .map(|i| cal.baseline.mean[i] + (1.0 - l) * 0.1 * ((i + c) % 3) as f64)
                    .collect()
            })
            .collect()
    });
    let signatures = Signatures::new(
        cal.baseline.names.clone(),
        cal.baseline.mean.clone(),
        cal.baseline.std.clone(),
        levels,
        points,
    )
    .expect("valid signatures");
    let family = railfdi_detect::SignatureFamily::new(
        vec![40.0, 60.0],
        vec![signatures.clone(), shifted(&signatures, 0.05)],
    )
    .expect("a valid family");
    // healthy running "simulated" at 40, 50 and 60 m/s: the schedule is
    // predicted beyond the recorded 50 m/s
    let mut simulated = railfdi_detect::sequential::Blocks::default();
    for v in [40.0, 50.0, 60.0] {
        let at: Vec<Frame> = frames(12_000)
            .into_iter()
            .map(|f| Frame { speed_mps: v, ..f })
            .collect();
        let b = blocks_of(&spec().build().expect("valid").run(&at));
        simulated.speed_mps.extend(b.speed_mps);
        simulated.values.extend(b.values);
    }
    let sequential = SequentialCalibration::fit_over_speed(
        &series.names,
        series.timing,
        &blocks_of(&series),
        Some(&signatures),
        OverSpeed {
            family: Some(&family),
            predicted: Some(PredictedRunning {
                simulated: &railfdi_detect::sequential::SimulatedRunning {
                    blocks: simulated.clone(),
                    model_error: Vec::new(),
                },
                lowest_mps: 40.0,
                highest_mps: 60.0,
            }),
        },
        &SequentialConfig {
            resampled_blocks: 20_000,
            ..SequentialConfig::default()
        },
    )
    .expect("fits");
    assert!(sequential.schedule.predicted_mps().is_some());
    assert_eq!(sequential.hypothesis_speeds_mps, [40.0, 60.0]);
    DetectorCalibration::new(
        spec(),
        Bogie::Trailing,
        cal,
        Some(CalibratedSignatures {
            family: Some(family),
            signatures,
            source: "synthetic".into(),
            excitation: Some(railfdi_detect::StoredExcitation {
                speed_mps: 50.0,
                lowest_mps: 48.0,
                highest_mps: 52.0,
                band_low_rad_per_m: 0.25,
                band_high_rad_per_m: 5.0,
                roughness_m2_rad_per_m: 2e-7,
                critical_rad_per_m: 0.8,
                fit_rms_db: 0.2,
                cross_level_ratio: 0.01,
                sensor_noise: Some([0.2, 0.1, 0.02]),
                cross_level: Some(railfdi_detect::StoredCrossLevel {
                    roughness_m2_rad_per_m: 3e-9,
                    critical_rad_per_m: 1.2,
                    fit_rms_db: 0.4,
                    coherence: -0.3,
                }),
                estimators: Some("vertical fit, cross-level banded".into()),
                bands: vec![[0.3, 1e-6, 2e-8, -0.2], [0.34, 8e-7, 1.5e-8, -0.35]],
            }),
        }),
    )
    .expect("consistent")
    .with_sequential(sequential)
    .expect("consistent")
}

/// Text to alarms and isolation, as `railfdi detect` runs it. Returns
/// whether the file was accepted.
fn run_file(text: &str, frames: &[Frame]) -> bool {
    let Ok(stored) = toml::from_str::<StoredCalibration>(text) else {
        return false;
    };
    let checked = match DetectorCalibration::try_from(stored) {
        Ok(c) => c,
        Err(e) => {
            // a typed error that says what was wrong
            assert!(!e.to_string().is_empty());
            return false;
        }
    };
    let series = checked.build_detector().expect("checked").run(frames);
    let alarms = checked
        .monitor()
        .expect("checked")
        .scan(&series)
        .expect("the detector the file names");
    if let (Some(sig), Some(first)) = (checked.signatures(), alarms.first()) {
        sig.signatures
            .isolate_after(&series, first.time_s)
            .expect("same indicators");
    }
    if let Some(monitor) = checked.sequential_monitor() {
        monitor
            .expect("checked")
            .scan(&series)
            .expect("the detector the file names");
    }
    true
}

/// Every leaf and every array or table of a TOML value, as paths.
fn paths(v: &Value, here: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    out.push(here.clone());
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                here.push(k.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                here.push(i.to_string());
                paths(x, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[String]) -> &'a mut Value {
    path.iter().fold(v, |v, k| match v {
        Value::Table(t) => t.get_mut(k).expect("path exists"),
        Value::Array(a) => &mut a[k.parse::<usize>().expect("index")],
        _ => unreachable!("paths end at leaves"),
    })
}

const MUTATIONS: usize = 12;

/// Mutation `m` of the value at `path`; `false` if it does not apply.
fn mutate(root: &mut Value, path: &[String], m: usize) -> bool {
    if m == 11 {
        // drop the key or element
        let Some((last, parent)) = path.split_last() else {
            return false;
        };
        match at(root, parent) {
            Value::Table(t) => {
                t.remove(last);
            }
            Value::Array(a) => {
                a.remove(last.parse::<usize>().expect("index"));
            }
            _ => return false,
        }
        return true;
    }
    let v = at(root, path);
    let new = match (m, &*v) {
        (0, _) => Value::Float(f64::NAN),
        (1, _) => Value::Float(-1.0),
        (2, _) => Value::Float(0.0),
        (3, _) => Value::Float(1e300),
        (4, _) => Value::Float(f64::NEG_INFINITY),
        (5, _) => Value::Integer(0),
        (6, _) => Value::String(String::new()),
        (7, _) => Value::String("bogus:1".into()),
        (8, _) => Value::Array(Vec::new()),
        (9, Value::Array(a)) if !a.is_empty() => {
            let mut a = a.clone();
            a.push(a[a.len() - 1].clone());
            Value::Array(a)
        }
        (10, Value::Table(t)) => {
            let mut t = t.clone();
            t.insert("unknown_key".into(), Value::Integer(1));
            Value::Table(t)
        }
        _ => return false,
    };
    *v = new;
    true
}

fn stored_value() -> Value {
    Value::try_from(valid().to_stored()).expect("serialises")
}

#[test]
fn a_valid_file_round_trips_with_its_window() {
    let c = valid();
    let text = toml::to_string(&c.to_stored()).expect("serialises");
    assert!(text.contains("window_s = 1.5"), "{text}");
    assert!(text.contains("[sequential]") && text.contains("statistic = \"glr\""));
    assert!(text.contains("predicted_mps = [40.0, 60.0]"), "{text}");
    assert!(
        text.contains("hypothesis_speeds_mps = [40.0, 60.0]"),
        "{text}"
    );
    assert!(text.contains("predicted = true"), "{text}");
    assert!(
        text.contains("[sequential.transient]\nblocks = 2"),
        "{text}"
    );
    let back: StoredCalibration = toml::from_str(&text).expect("parses");
    assert_eq!(DetectorCalibration::try_from(back).expect("valid"), c);
    assert!(run_file(&text, &frames(2_000)));
}

#[test]
fn every_single_mutation_is_accepted_or_a_typed_error() {
    let base = stored_value();
    let mut all = Vec::new();
    paths(&base, &mut Vec::new(), &mut all);
    let f = frames(1_500);
    let (mut accepted, mut refused) = (0, 0);
    for path in &all {
        for m in 0..MUTATIONS {
            let mut v = base.clone();
            if !mutate(&mut v, path, m) {
                continue;
            }
            let Ok(text) = toml::to_string(&v) else {
                refused += 1;
                continue;
            };
            if run_file(&text, &f) {
                accepted += 1;
            } else {
                refused += 1;
            }
        }
    }
    println!(
        "{} paths: {accepted} mutations accepted, {refused} refused",
        all.len()
    );
    // many mutations leave a usable file (another finite mean, a larger
    // threshold, another source note), and those ran to the end
    assert!(
        accepted > 0 && refused > 0,
        "{accepted} accepted, {refused} refused"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn any_two_mutations_are_accepted_or_a_typed_error(
        a in any::<prop::sample::Index>(),
        ma in 0..MUTATIONS,
        b in any::<prop::sample::Index>(),
        mb in 0..MUTATIONS,
    ) {
        let mut v = stored_value();
        let mut all = Vec::new();
        paths(&v, &mut Vec::new(), &mut all);
        mutate(&mut v, &all[a.index(all.len())], ma);
        let mut again = Vec::new();
        paths(&v, &mut Vec::new(), &mut again);
        mutate(&mut v, &again[b.index(again.len())], mb);
        if let Ok(text) = toml::to_string(&v) {
            run_file(&text, &frames(1_000));
        }
    }
}

#[test]
fn a_file_for_another_detector_or_window_is_refused() {
    let good = valid().to_stored();
    let mut other_kind = good.clone();
    other_kind.detector.kind = "relative_variance".into();
    assert!(matches!(
        DetectorCalibration::try_from(other_kind),
        Err(DetectError::Field { field, .. }) if field == "baseline.names"
    ));
    // a window edited in the file leaves a settle time shorter than it
    let mut other_window = good.clone();
    other_window.detector.window_s = 2.0;
    assert!(matches!(
        DetectorCalibration::try_from(other_window),
        Err(DetectError::Field { field, .. }) if field == "timing.settle_s"
    ));
    let mut short_settle = good.clone();
    short_settle.decision.settle_s = 0.5;
    assert!(matches!(
        DetectorCalibration::try_from(short_settle),
        Err(DetectError::Field { field, .. }) if field == "timing.settle_s"
    ));
    let mut renamed = good;
    renamed.baseline.names[0] = "ccf_xx".into();
    assert!(DetectorCalibration::try_from(renamed).is_err());
}
