//! Per-frame throughput of the five detectors side by side.
//!
//! `cargo bench --bench detectors`: 2^18 frames of the thesis vehicle at
//! 50 m/s (simulated once), each detector with its default prefilter and a
//! 2 s window at 1 kHz. The baseline in the same group only checks and
//! notch-filters the three channels, the input stage every detector shares,
//! so the difference is each detector's own kernel. Each detector runs
//! frame by frame (`push`) and through `push_many`, in the same run.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use railfdi::detect::{DetectorConfig, DetectorKind, Frame};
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
                    let mut d = kind
                        .build_default(DetectorConfig::default())
                        .expect("valid");
                    let mut acc = 0.0;
                    d.push_many(&f, &mut |_, pushed| {
                        if let Some(v) = pushed.expect("good frame") {
                            acc += v[0];
                        }
                    });
                    black_box(acc)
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
}

criterion_group!(benches, detectors);
criterion_main!(benches);
