//! The sequential decisions on simulated running, the whole chain from
//! frames to alarms: the false-alarm count on independent healthy running
//! against the target, and detection of a fault.
//!
//! `cargo test --release -p railfdi-sim --test sequential -- --nocapture`
//! prints the counts.

use railfdi_detect::sequential::{
    poisson_interval, SequentialCalibration, SequentialConfig, Statistic,
};
use railfdi_detect::{DetectorConfig, DetectorKind, IndicatorSeries};
use railfdi_sim::Scenario;
use railfdi_track::{Generator, InputVariant, ProfileConfig, SpeedProfile, TrackSpectrum};
use railfdi_vehicle::{Bogie, Corner, NoiseScale, SensorNoise};

fn fra4(duration_s: f64, seed: u64, speed: SpeedProfile) -> Scenario {
    Scenario {
        profile: ProfileConfig::new(
            TrackSpectrum::from_name("fra4").expect("catalogue"),
            Generator::Spectral,
        ),
        speed,
        // sensor noise of a tenth of each channel's RMS (about 2.5 % of its
        // peak), scaled on the RMS: a peak-scaled level depends on the
        // record's length and realisation, which moves the healthy
        // coefficients between records
        noise: Some(SensorNoise {
            level: 0.1,
            scale: NoiseScale::Rms,
            seed: 0,
        }),
        duration_s,
        seed,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    }
}

fn ccf_series(s: &Scenario) -> IndicatorSeries {
    ccf_series_behind(s, DetectorKind::CcfCoefficient.default_prefilter())
}

/// The CCF coefficient of the leading bogie behind `prefilter`.
fn ccf_series_behind(s: &Scenario, prefilter: railfdi_detect::Prefilter) -> IndicatorSeries {
    let frames = s.simulate().expect("simulates");
    DetectorKind::CcfCoefficient
        .build(DetectorConfig {
            prefilter,
            ..DetectorConfig::default()
        })
        .expect("valid")
        .run(&frames[Bogie::Leading.index()])
}

fn alarm_times(cal: &SequentialCalibration, series: &IndicatorSeries) -> Vec<f64> {
    cal.monitor()
        .expect("valid")
        .scan(series)
        .expect("scans")
        .iter()
        .filter_map(|e| e.as_alarm().map(|a| a.time_s))
        .collect()
}

#[test]
fn the_false_alarm_count_on_independent_simulated_running_matches_a_high_target() {
    // at 60 alarms per hour the count is informative: 120 expected in 2 h
    // of independent healthy running on FRA class 4 at 50 m/s, after a
    // calibration on 2 h (its own estimate then errs by some 10 %); the
    // target must lie within the 95 % interval of the measured rate. A
    // re-arm of 2 blocks: the default minute would merge alarms that come
    // a minute apart, the target's own spacing
    let constant = SpeedProfile::Constant { speed_mps: 50.0 };
    // the two records simulated side by side: each is minutes of one core
    let (healthy, other) = std::thread::scope(|scope| {
        let healthy = scope.spawn(|| ccf_series(&fra4(7200.0, 11, constant.clone())));
        let other = ccf_series(&fra4(7200.0, 12, constant.clone()));
        (healthy.join().expect("simulates"), other)
    });
    let hours = 2.0;
    let target = 60.0;
    for statistic in [
        Statistic::Hotelling,
        Statistic::ChiSquareCusum { allowance: 1.0 },
    ] {
        let cal = SequentialCalibration::fit(
            &healthy,
            None,
            &SequentialConfig {
                statistic,
                false_alarms_per_hour: target,
                rearm_blocks: 2,
                ..SequentialConfig::default()
            },
        )
        .expect("fits");
        let n = alarm_times(&cal, &other).len();
        let (lo, hi) = poisson_interval(n, 0.95);
        println!(
            "{statistic}: {n} alarms in {hours} h, rate {:.1} ({:.1}-{:.1}) per hour for a target of {target}",
            n as f64 / hours,
            lo / hours,
            hi / hours
        );
        assert!(
            lo / hours <= target && target <= hi / hours,
            "{statistic}: {n} alarms in {hours} h"
        );
    }
}

#[test]
fn a_fault_on_a_ramp_raises_one_alarm_within_seconds() {
    // calibrated over 30-70 m/s; a 50 % rear-left fault from 40 s while
    // the speed ramps from 30 to 70 m/s
    let triangle = SpeedProfile::Ramp {
        initial_mps: 30.0,
        final_mps: 70.0,
        start_s: 0.0,
        duration_s: 900.0,
    };
    // behind the notch alone: Hotelling's T² knows no fault direction, and
    // behind the shipped low-pass this fault shows less (the alarm came at
    // 80 s); the GLR, which ships, knows the direction
    let notch = DetectorKind::CcfCoefficient.thesis_prefilter();
    let healthy = ccf_series_behind(&fra4(900.0, 21, triangle), notch);
    let cal = SequentialCalibration::fit(
        &healthy,
        None,
        &SequentialConfig {
            statistic: Statistic::Hotelling,
            ..SequentialConfig::default()
        },
    )
    .expect("fits");
    let ramp = SpeedProfile::Ramp {
        initial_mps: 30.0,
        final_mps: 70.0,
        start_s: 0.0,
        duration_s: 100.0,
    };
    let run = fra4(100.0, 22, ramp)
        .with_fault(Bogie::Leading, Corner::RearLeft, 0.5, 40.0)
        .expect("valid");
    let alarms = alarm_times(&cal, &ccf_series_behind(&run, notch));
    println!("alarms {alarms:?} for an onset at 40 s");
    assert_eq!(alarms.len(), 1, "{alarms:?}");
    assert!(alarms[0] > 40.0 && alarms[0] < 50.0, "{alarms:?}");
}
