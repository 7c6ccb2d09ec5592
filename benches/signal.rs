//! Signal kernels, each beside a baseline in the same run.
//!
//! `cargo bench --bench signal`. Throughput in samples (or 3-channel
//! frames) per second on one core:
//! * `notch`: the thesis band-stop (direct form I, the feedback path cut to
//!   one multiply and one subtract), against the transposed direct form II
//!   of `scipy.signal.lfilter`;
//! * `running_ccf_3x3`: coefficients for bounce/pitch, bounce/roll,
//!   pitch/roll at lags −50, 0, +50 over a 2000-sample window, every frame:
//!   the fixed-size `BogieCcf` kernel frame by frame (`push`) and in
//!   blocks (`push_many`, AVX2 where the processor has it), the
//!   speed-aligned kernel of the CCF detectors both ways, and the general
//!   `SlidingCcf`, against the naive O(window) recomputation at every
//!   frame;
//! * `running_variance`: window 2000, one channel, and four in lockstep
//!   (`SlidingMoments4`, the corners) beside four separate windows, against
//!   a two-pass recomputation of the window at every sample.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use railfdi::signal::ccf::{coefficient_direct, BogieCcf, SlidingCcf, SpeedAlignedCcf};
use railfdi::signal::iir::{Biquad, BiquadCoefficients};
use railfdi::signal::sliding::{two_pass_variance, SlidingMoments, SlidingMoments4};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const N: usize = 1 << 20;
const NAIVE: usize = 4000;
const WINDOW: usize = 2000;
const LAGS: [i64; 3] = [-50, 0, 50];
const PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| StandardNormal.sample(&mut rng)).collect()
}

/// Transposed direct form II, as `scipy.signal.lfilter`.
fn transposed_direct_form_2(c: &BiquadCoefficients, x: &mut [f64]) {
    let (mut s1, mut s2) = (0.0, 0.0);
    for v in x.iter_mut() {
        let y = c.b[0] * *v + s1;
        s1 = c.b[1] * *v - c.a[1] * y + s2;
        s2 = c.b[2] * *v - c.a[2] * y;
        *v = y;
    }
}

fn notch(c: &mut Criterion) {
    let x = noise(N, 1);
    let mut buf = x.clone();
    let mut group = c.benchmark_group("notch");
    group.throughput(Throughput::Elements(N as u64));
    let proto = Biquad::thesis_notch(1000.0).expect("valid");
    group.bench_function("railfdi_direct_form_1", |b| {
        b.iter(|| {
            buf.copy_from_slice(&x);
            let mut f = proto;
            f.process_in_place(black_box(&mut buf));
            black_box(buf[N - 1])
        })
    });
    let coef = *proto.coefficients();
    group.bench_function("baseline_transposed_direct_form_2", |b| {
        b.iter(|| {
            buf.copy_from_slice(&x);
            transposed_direct_form_2(black_box(&coef), black_box(&mut buf));
            black_box(buf[N - 1])
        })
    });
    group.finish();
}

fn running_ccf(c: &mut Criterion) {
    let ch: Vec<Vec<f64>> = (0..3).map(|s| noise(N, 10 + s)).collect();
    let frames: Vec<[f64; 3]> = (0..N).map(|k| [ch[0][k], ch[1][k], ch[2][k]]).collect();
    let mut group = c.benchmark_group("running_ccf_3x3");
    group.sample_size(20);
    group.throughput(Throughput::Elements(N as u64));
    group.bench_function("railfdi_bogie_kernel", |b| {
        b.iter(|| {
            let mut ccf = BogieCcf::new(WINDOW, 50).expect("valid");
            let mut acc = 0.0;
            for f in &frames {
                ccf.push(*f).expect("finite");
                if let Some(c) = ccf.coefficients() {
                    acc += c[4];
                }
            }
            black_box(acc)
        })
    });
    group.bench_function("railfdi_bogie_kernel_push_many", |b| {
        b.iter(|| {
            let mut ccf = BogieCcf::new(WINDOW, 50).expect("valid");
            let mut acc = 0.0;
            ccf.push_many(&frames, |_, c| acc += c[4]).expect("finite");
            black_box(acc)
        })
    });
    // the lag that follows the speed (the CCF detectors' kernel), here
    // drifting across whole samples, frame by frame and in blocks
    let lags: Vec<f64> = (0..N)
        .map(|k| 50.0 + 3.0 * (k as f64 * 1e-4).sin())
        .collect();
    group.bench_function("railfdi_speed_aligned_push", |b| {
        b.iter(|| {
            let mut ccf = SpeedAlignedCcf::new(WINDOW, 60).expect("valid");
            let mut acc = 0.0;
            for (f, l) in frames.iter().zip(&lags) {
                ccf.push(*f, *l).expect("finite");
                if let Some(c) = ccf.coefficients() {
                    acc += c[4];
                }
            }
            black_box(acc)
        })
    });
    group.bench_function("railfdi_speed_aligned_push_many", |b| {
        b.iter(|| {
            let mut ccf = SpeedAlignedCcf::new(WINDOW, 60).expect("valid");
            let mut acc = 0.0;
            ccf.push_many(&frames, &lags, |_, c| acc += c[4])
                .expect("finite");
            black_box(acc)
        })
    });
    group.bench_function("railfdi_general_pairs_lags", |b| {
        let mut out = [0.0; 9];
        b.iter(|| {
            let mut ccf = SlidingCcf::new(WINDOW, 3, &PAIRS, &LAGS).expect("valid");
            let mut acc = 0.0;
            for f in &frames {
                ccf.push(f).expect("finite");
                if ccf.coefficients_into(&mut out) {
                    acc += out[4];
                }
            }
            black_box(acc)
        })
    });
    group.throughput(Throughput::Elements(NAIVE as u64));
    group.sample_size(10);
    group.bench_function("baseline_naive_recompute", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for k in WINDOW + 50..WINDOW + 50 + NAIVE {
                for (x, y) in PAIRS {
                    for m in LAGS {
                        acc += coefficient_direct(&ch[x], &ch[y], WINDOW, m, k).unwrap_or(0.0);
                    }
                }
            }
            black_box(acc)
        })
    });
    group.finish();
}

fn running_variance(c: &mut Criterion) {
    let x = noise(N, 20);
    let mut group = c.benchmark_group("running_variance");
    group.throughput(Throughput::Elements(N as u64));
    group.bench_function("railfdi_sliding", |b| {
        b.iter(|| {
            let mut m = SlidingMoments::new(WINDOW).expect("valid");
            let mut acc = 0.0;
            for v in &x {
                m.push(*v).expect("finite");
                acc += m.variance().unwrap_or(0.0);
            }
            black_box(acc)
        })
    });
    // four corners: four windows side by side against four separate ones
    // (throughput in samples, four a frame)
    let frames: Vec<[f64; 4]> = x
        .chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    group.bench_function("railfdi_sliding_four_lanes", |b| {
        b.iter(|| {
            let mut m = SlidingMoments4::new(WINDOW).expect("valid");
            let mut acc = 0.0;
            for f in &frames {
                m.push(*f).expect("finite");
                acc += m.variance().map_or(0.0, |v| v[2]);
            }
            black_box(acc)
        })
    });
    group.bench_function("railfdi_sliding_four_separate", |b| {
        b.iter(|| {
            let mut m: [SlidingMoments; 4] =
                std::array::from_fn(|_| SlidingMoments::new(WINDOW).expect("valid"));
            let mut acc = 0.0;
            for f in &frames {
                for (m, v) in m.iter_mut().zip(f) {
                    m.push(*v).expect("finite");
                }
                acc += m[2].variance().unwrap_or(0.0);
            }
            black_box(acc)
        })
    });
    group.throughput(Throughput::Elements(NAIVE as u64));
    group.sample_size(10);
    group.bench_function("baseline_two_pass_recompute", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for k in WINDOW..WINDOW + NAIVE {
                acc += two_pass_variance(&x[k - WINDOW..k]).1;
            }
            black_box(acc)
        })
    });
    group.finish();
}

criterion_group!(benches, notch, running_ccf, running_variance);
criterion_main!(benches);
