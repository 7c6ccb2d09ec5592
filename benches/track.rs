//! Track generator throughput: grid points per second for each generator,
//! and wheel-input samples per second.
//!
//! `cargo bench --bench track`. The baseline in the generator group is the
//! vehicle crate's minimal time-domain excitation (white velocity, 80 Hz
//! low-pass, integer delays), which makes 8 wheel inputs per sample
//! directly with no profile in distance.
//!
//! Group `wheel_sampling_20s`: the wheel inputs alone (`wheel_inputs` on a
//! profile generated once), 20 s at 1 kHz and 50 m/s on FRA class 4, at
//! constant speed and at a speed rising from 30 to 70 m/s.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use railfdi::track::{
    wheel_inputs as sample_wheel_inputs, FraClass, Generator, InputVariant, ProfileConfig,
    SpeedPoint, SpeedProfile, TrackInput, TrackSpectrum,
};
use railfdi::vehicle::excitation::WhiteVelocityTrack;
use railfdi::vehicle::CheckedParams;

const POINTS: usize = 1 << 18;

fn config(g: Generator) -> ProfileConfig {
    let spectrum = if g == Generator::Thesis {
        TrackSpectrum::thesis_default()
    } else {
        TrackSpectrum::Fra(FraClass::Class4)
    };
    ProfileConfig::new(spectrum, g)
}

fn generators(c: &mut Criterion) {
    let mut group = c.benchmark_group("profile_points");
    group.throughput(Throughput::Elements(POINTS as u64));
    group.sample_size(20);
    for g in Generator::ALL {
        let cfg = config(g);
        let length = (POINTS - 1) as f64 * cfg.spacing_m;
        group.bench_with_input(BenchmarkId::from_parameter(g.name()), &cfg, |b, cfg| {
            b.iter(|| black_box(cfg.generate(0.0, length).expect("valid")));
        });
    }
    let p = CheckedParams::default();
    group.bench_function("baseline_white_velocity_time_domain", |b| {
        let t = WhiteVelocityTrack::default();
        b.iter(|| black_box(t.generate(&p, POINTS).expect("valid")));
    });
    group.finish();
}

fn wheel_inputs(c: &mut Criterion) {
    // 20 s at 1 kHz and 50 m/s, profile generation included
    let samples = 20_000;
    let p = CheckedParams::default();
    let mut group = c.benchmark_group("wheel_inputs_20s");
    group.throughput(Throughput::Elements(samples as u64));
    group.sample_size(20);
    for g in Generator::ALL {
        let track = TrackInput {
            profile: config(g),
            speed: SpeedProfile::Constant { speed_mps: 50.0 },
            sample_rate_hz: 1000.0,
            variant: InputVariant::Consistent,
        };
        group.bench_with_input(BenchmarkId::from_parameter(g.name()), &track, |b, t| {
            b.iter(|| black_box(t.generate(&p, samples).expect("valid")));
        });
    }
    group.finish();
}

fn wheel_sampling(c: &mut Criterion) {
    let samples = 20_000;
    let p = CheckedParams::default();
    let mut group = c.benchmark_group("wheel_sampling_20s");
    group.throughput(Throughput::Elements(samples as u64));
    group.sample_size(20);
    let speeds = [
        ("constant", SpeedProfile::Constant { speed_mps: 50.0 }),
        (
            "varying",
            SpeedProfile::Table(vec![
                SpeedPoint {
                    time_s: 0.0,
                    speed_mps: 30.0,
                },
                SpeedPoint {
                    time_s: 20.0,
                    speed_mps: 70.0,
                },
            ]),
        ),
    ];
    for (name, speed) in speeds {
        let track = TrackInput {
            profile: config(Generator::Spectral),
            speed: speed.clone(),
            sample_rate_hz: 1000.0,
            variant: InputVariant::Consistent,
        };
        let profile = track.generate(&p, samples).expect("valid").profile;
        group.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    sample_wheel_inputs(
                        &profile,
                        &speed,
                        &p,
                        1000.0,
                        samples,
                        InputVariant::Consistent,
                    )
                    .expect("inside"),
                )
            });
        });
    }
    group.finish();
}

criterion_group!(benches, generators, wheel_inputs, wheel_sampling);
criterion_main!(benches);
