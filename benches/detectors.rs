//! Per-frame throughput of the five detectors side by side.
//!
//! `cargo bench --bench detectors`: 2^18 frames of the thesis vehicle at
//! 50 m/s (simulated once), each detector with its default prefilter and a
//! 2 s window at 1 kHz. The baseline in the same group only checks and
//! notch-filters the three channels, the thesis's input stage (the CCF
//! detectors' default adds a two-section low-pass, measured in
//! `ccf_coefficient_prefilter`), so the difference is about each
//! detector's own kernel. Each detector runs
//! frame by frame (`push`) and through `push_many`, in the same run.
//!
//! Group `ccf_coefficient_prefilter`: the CCF coefficient through
//! `push_many` behind its shipped prefilter (the notch and a 40 Hz
//! low-pass, three sections) against the notch alone (the baseline).
//!
//! Group `detector_set`: the six detectors the scenario suite scores (the
//! five with their default prefilters and the CCF coefficient behind a
//! 20-60 Hz band-pass), one after the other through `push_many` (the
//! baseline) and as one `DetectorSet`, which makes one pass for RMS and
//! variance and one for the CCF values and coefficients; and the set's
//! rows gathered into each detector's moments (`RunMoments::of_runs`, the
//! signature runs' path).
//!
//! Group `monitor_rows`: the per-window rule's statistic over the CCF
//! coefficient's 2^18 rows of the same frames (nine indicators): the
//! largest |z| alone four lanes at a time (`Baseline::largest_z`, what the
//! monitor forms now) against `Baseline::deviation` with its indicator
//! (the baseline, the monitor's path before), and a whole `WindowMonitor::scan`
//! against the same rows fed one at a time through `WindowMonitor::update`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use railfdi::detect::{
    Calibration, Detector, DetectorConfig, DetectorKind, DetectorSet, DetectorSpec, Frame,
    Prefilter, Rule, RunMoments, WindowMonitor,
};
use railfdi::signal::iir::Biquad;
use railfdi::sim::Scenario;
use railfdi::track::InputVariant;

const FRAMES: usize = 1 << 18;

fn frames() -> Vec<Frame> {
    let s = Scenario {
        duration_s: FRAMES as f64 / 1000.0,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    let [lead, _] = s.simulate().expect("simulates");
    lead
}

fn detectors(c: &mut Criterion) {
    let f = frames();
    let mut group = c.benchmark_group("detector_frames");
    group.throughput(Throughput::Elements(FRAMES as u64));
    group.sample_size(20);
    for kind in DetectorKind::ALL {
        group.bench_with_input(
            BenchmarkId::from_parameter(kind.name()),
            &kind,
            |b, kind| {
                b.iter(|| {
                    let mut d = kind
                        .build_default(DetectorConfig::default())
                        .expect("valid");
                    let mut acc = 0.0;
                    for fr in &f {
                        if let Some(v) = d.push(fr).expect("good frame") {
                            acc += v[0];
                        }
                    }
                    black_box(acc)
                })
            },
        );
    }
    // the same through `push_many`, the path `run` and the signature
    // moments take; the per-frame `push` above is its baseline
    for kind in DetectorKind::ALL {
        group.bench_with_input(
            BenchmarkId::new("push_many", kind.name()),
            &kind,
            |b, kind| {
                b.iter(|| {
                    let d = kind
                        .build_default(DetectorConfig::default())
                        .expect("valid");
                    black_box(first_indicator_sum(d, &f))
                })
            },
        );
    }
    group.bench_function("baseline_input_stage_only", |b| {
        b.iter(|| {
            let mut notch = [Biquad::thesis_notch(1000.0).expect("valid"); 3];
            let mut acc = 0.0;
            for fr in &f {
                let bpr = fr.bpr();
                if bpr.iter().all(|v| v.is_finite()) && fr.speed_mps >= 10.0 {
                    for (x, n) in bpr.iter().zip(notch.iter_mut()) {
                        acc += n.process(*x);
                    }
                }
            }
            black_box(acc)
        })
    });
    group.finish();
    // the CCF coefficient's prefilter: the shipped notch and 40 Hz
    // low-pass (three sections) against the thesis notch alone (the
    // baseline), both through `push_many`
    let mut group = c.benchmark_group("ccf_coefficient_prefilter");
    group.throughput(Throughput::Elements(FRAMES as u64));
    group.sample_size(20);
    let kind = DetectorKind::CcfCoefficient;
    for (name, prefilter) in [
        ("baseline_notch", kind.thesis_prefilter()),
        ("notch_lowpass", kind.default_prefilter()),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let d = kind
                    .build(DetectorConfig {
                        prefilter,
                        ..DetectorConfig::default()
                    })
                    .expect("valid");
                black_box(first_indicator_sum(d, &f))
            })
        });
    }
    group.finish();
}

/// The sum of a detector's first indicator over `frames` through
/// `push_many`.
fn first_indicator_sum(mut d: Box<dyn Detector>, frames: &[Frame]) -> f64 {
    let mut acc = 0.0;
    d.push_many(frames, &mut |_, pushed| {
        if let Some(v) = pushed.expect("good frame") {
            acc += v[0];
        }
    });
    acc
}

/// The suite's six detectors, fresh.
fn suite_six() -> Vec<Box<dyn Detector>> {
    let config = DetectorConfig::default();
    DetectorKind::ALL
        .into_iter()
        .map(|kind| DetectorSpec::with_default_prefilter(kind, config))
        .chain([DetectorSpec {
            kind: DetectorKind::CcfCoefficient,
            config: DetectorConfig {
                prefilter: Prefilter::BandPass {
                    low_hz: 20.0,
                    high_hz: 60.0,
                },
                ..config
            },
        }])
        .map(|spec| spec.build().expect("valid"))
        .collect()
}

fn detector_set(c: &mut Criterion) {
    let f = frames();
    let mut group = c.benchmark_group("detector_set");
    group.throughput(Throughput::Elements(FRAMES as u64));
    group.sample_size(10);
    group.bench_function("six_one_after_the_other", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for mut d in suite_six() {
                d.push_many(&f, &mut |_, pushed| {
                    if let Some(v) = pushed.expect("good frame") {
                        acc += v[0];
                    }
                });
            }
            black_box(acc)
        })
    });
    group.bench_function("six_as_one_set", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            DetectorSet::new(suite_six()).push_many(&f, &mut |_, _, pushed| {
                if let Some(v) = pushed.expect("good frame") {
                    acc += v[0];
                }
            });
            black_box(acc)
        })
    });
    // the signature moments' path: every row gathered into each
    // detector's mean and variance
    group.bench_function("six_moments_of_runs", |b| {
        b.iter(|| {
            let mut set = DetectorSet::new(suite_six());
            black_box(RunMoments::of_runs(&mut set, &f, &[2.2; 6], |_| {}))
        })
    });
    group.finish();
}

fn monitor_rows(c: &mut Criterion) {
    let f = frames();
    let series = DetectorKind::CcfCoefficient
        .build_default(DetectorConfig::default())
        .expect("valid")
        .run(&f);
    let calibration = Calibration::fit(&series, Rule::Immediate, 0.01).expect("fits");
    let baseline = &calibration.baseline;
    let mut group = c.benchmark_group("monitor_rows");
    group.throughput(Throughput::Elements(series.len() as u64));
    group.sample_size(20);
    group.bench_function("largest_z", |b| {
        b.iter(|| {
            let mut top = 0.0f64;
            for r in 0..series.len() {
                top = top.max(baseline.largest_z(series.row(r)));
            }
            black_box(top)
        })
    });
    group.bench_function("deviation_baseline", |b| {
        b.iter(|| {
            let mut top = 0.0f64;
            for r in 0..series.len() {
                top = top.max(baseline.deviation(series.row(r)).0);
            }
            black_box(top)
        })
    });
    group.bench_function("update_per_row_baseline", |b| {
        b.iter(|| {
            let mut m = WindowMonitor::new(calibration.clone()).expect("valid");
            let mut alarms = 0;
            for r in 0..series.len() {
                alarms += usize::from(
                    m.update(series.index[r], series.row(r))
                        .expect("row")
                        .is_some(),
                );
            }
            black_box(alarms)
        })
    });
    group.bench_function("monitor_scan", |b| {
        b.iter(|| {
            let mut m = WindowMonitor::new(calibration.clone()).expect("valid");
            black_box(m.scan(&series).expect("scans").len())
        })
    });
    group.finish();
}

criterion_group!(benches, detectors, detector_set, monitor_rows);
criterion_main!(benches);
