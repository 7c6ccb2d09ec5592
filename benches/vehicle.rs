//! Simulator throughput: 20 s of running at 1 kHz on the thesis vehicle.
//!
//! `cargo bench --bench vehicle`. Throughput is in samples per second; the
//! real-time factor is that divided by 1000. The baseline in the same group
//! steps the same exact discretisation with nalgebra's general `gemv`
//! instead of the fixed-size kernels, and each case also runs in physical
//! coordinates (the dense step the modal form replaced) and on the portable
//! kernel (what the default x86-64 target compiles to).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use nalgebra::{DMatrix, DVector};
use railfdi::sim::{simulate_batch, Scenario};
use railfdi::track::{
    FraClass, Generator, InputVariant, ProfileConfig, SpeedProfile, TrackSpectrum,
};
use railfdi::vehicle::discretise::FirstOrderHold;
use railfdi::vehicle::excitation::WhiteVelocityTrack;
use railfdi::vehicle::{
    Accelerations, Bogie, BogieResponse, Corner, DamperId, DamperLaw, Fault, FaultSchedule, Kernel,
    SimConfig, Simulator, VehicleModel, VehicleParams, WheelInput,
};

const SAMPLES: usize = 20_000;

fn case_4_12() -> FaultSchedule {
    let lead = |c| DamperId::new(Bogie::Leading, c);
    FaultSchedule::new(vec![
        Fault::new(lead(Corner::FrontLeft), 0.5, 5.0),
        Fault::new(lead(Corner::FrontRight), 0.5, 10.0),
        Fault::new(lead(Corner::RearLeft), 0.5, 15.0),
    ])
    .expect("valid faults")
}

fn cases() -> [(&'static str, DamperLaw, FaultSchedule); 3] {
    [
        ("linear", DamperLaw::Linear, FaultSchedule::healthy()),
        (
            "bilinear",
            DamperLaw::bilinear_thesis(),
            FaultSchedule::healthy(),
        ),
        (
            "bilinear_case_4_12",
            DamperLaw::bilinear_thesis(),
            case_4_12(),
        ),
    ]
}

/// The thesis vehicle and 20 s of white track under it.
fn thesis_on_white_track() -> (VehicleModel, Vec<WheelInput>) {
    let model = VehicleModel::new(VehicleParams::default()).expect("valid");
    let inputs = WhiteVelocityTrack::default()
        .generate(model.params(), SAMPLES)
        .expect("valid");
    (model, inputs)
}

/// A simulator of `model` with the damper law and faults of a case.
fn simulator(model: &VehicleModel, damper_law: DamperLaw, faults: FaultSchedule) -> Simulator {
    Simulator::new(
        model,
        SimConfig {
            damper_law,
            faults,
            ..SimConfig::default()
        },
    )
    .expect("valid")
}

fn simulate(c: &mut Criterion) {
    eprintln!(
        "simulator kernels: fastest here {}, widest {}",
        Kernel::fastest(),
        Kernel::best()
    );
    let (model, inputs) = thesis_on_white_track();
    let mut group = c.benchmark_group("simulate_20s_1khz");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    group.sample_size(30);

    for (name, law, faults) in cases() {
        let mut sim = simulator(&model, law, faults);
        // the modal form on the kernel a new simulator takes (the fastest
        // here); as baselines of the same run, the physical form (the
        // dense step in the physical coordinates), the portable kernel
        // (baseline x86-64: SSE2) and the widest kernel this processor
        // runs
        for (group_name, kernel, modal) in [
            ("railfdi", Kernel::fastest(), true),
            ("physical_form_baseline", Kernel::fastest(), false),
            ("portable_kernel_baseline", Kernel::Portable, true),
            ("widest_kernel_baseline", Kernel::best(), true),
        ] {
            sim.set_kernel(kernel).expect("available");
            sim.set_modal_form(modal);
            group.bench_function(BenchmarkId::new(group_name, name), |b| {
                let mut out = Accelerations::default();
                b.iter(|| {
                    sim.reset();
                    let mut acc = 0.0;
                    for w in &inputs {
                        sim.push(black_box(w), &mut out).expect("finite");
                        acc += out.bogies[0].bounce_mps2;
                    }
                    black_box(acc)
                })
            });
        }
    }

    // Baseline: the same linear FOH step through nalgebra's gemv.
    let ss = model.state_space(&model.healthy_damping());
    let d = FirstOrderHold::new(&ss.a, &ss.b, 1e-3);
    let rows = [16usize, 17, 18, 19, 20, 21];
    let c_out = DMatrix::from_fn(6, 26, |i, j| ss.a[(rows[i], j)]);
    let d_out = DMatrix::from_fn(6, 16, |i, j| ss.b[(rows[i], j)]);
    let us: Vec<DVector<f64>> = inputs.iter().map(to_vector).collect();
    group.bench_function(BenchmarkId::new("nalgebra_gemv_baseline", "linear"), |b| {
        let mut x = DVector::zeros(26);
        let mut x1 = DVector::zeros(26);
        let mut y = DVector::zeros(6);
        b.iter(|| {
            x.fill(0.0);
            let mut acc = 0.0;
            for k in 1..us.len() {
                x1.gemv(1.0, &d.phi, &x, 0.0);
                x1.gemv(1.0, &d.gamma0, &us[k - 1], 1.0);
                x1.gemv(1.0, &d.gamma1, &us[k], 1.0);
                std::mem::swap(&mut x, &mut x1);
                y.gemv(1.0, &c_out, &x, 0.0);
                y.gemv(1.0, &d_out, &us[k], 1.0);
                acc += y[0];
            }
            black_box(acc)
        })
    });
    group.finish();
}

/// The two sensor boxes alone ([`Simulator::run_bogies`], what a single
/// scenario simulates; [`Simulator::run_bogies_into`], what each run of a
/// batch costs, its response's memory kept from run to run) against the
/// whole response ([`Simulator::run`], a baseline), all on the kernel a
/// new simulator takes; and against
/// the sensor boxes gathered sample by sample through
/// [`Simulator::push`] (the other baseline: a call and a check per
/// sample, as `run_bogies` stepped before it ran its loop inside the
/// kernel's copy).
fn sensor_boxes(c: &mut Criterion) {
    let (model, inputs) = thesis_on_white_track();
    let mut group = c.benchmark_group("sensor_boxes_20s_1khz");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    group.sample_size(30);
    for (name, law, faults) in cases() {
        let mut sim = simulator(&model, law, faults);
        group.bench_function(BenchmarkId::new("run_bogies", name), |b| {
            b.iter(|| black_box(sim.run_bogies(black_box(&inputs)).expect("finite")))
        });
        let mut boxes = BogieResponse::default();
        group.bench_function(BenchmarkId::new("run_bogies_into_in_a_batch", name), |b| {
            b.iter(|| {
                sim.run_bogies_into(black_box(&inputs), &mut boxes)
                    .expect("finite");
                black_box(&boxes);
            })
        });
        group.bench_function(BenchmarkId::new("whole_run_baseline", name), |b| {
            b.iter(|| black_box(sim.run(black_box(&inputs)).expect("finite")))
        });
        group.bench_function(BenchmarkId::new("push_per_sample_baseline", name), |b| {
            b.iter(|| {
                sim.reset();
                let mut out = Accelerations::default();
                let mut boxes: [[Vec<f64>; 3]; 2] = Default::default();
                for series in boxes.iter_mut().flatten() {
                    series.reserve(inputs.len());
                }
                for w in black_box(&inputs) {
                    sim.push(w, &mut out).expect("finite");
                    for (series, body) in boxes.iter_mut().zip(&out.bogies) {
                        series[0].push(body.bounce_mps2);
                        series[1].push(body.pitch_radps2);
                        series[2].push(body.roll_radps2);
                    }
                }
                black_box(boxes)
            })
        });
    }
    group.finish();
}

/// Scenarios of one vehicle and fault schedule on different tracks (the
/// shape of a signature family): [`simulate_batch`], which builds their
/// simulator once, against [`Scenario::simulate`] on each (one simulator
/// each, the baseline). Track generation is part of both.
fn scenario_batch(c: &mut Criterion) {
    let base = Scenario::thesis(50.0, InputVariant::Consistent).expect("valid");
    let mut group = c.benchmark_group("scenarios_4x20s");
    group.throughput(Throughput::Elements(4 * SAMPLES as u64));
    group.sample_size(10);
    for (name, law, faults) in cases() {
        let runs: Vec<Scenario> = [30.0, 40.0, 60.0, 70.0]
            .into_iter()
            .map(|v| Scenario {
                damper_law: law,
                faults: faults.clone(),
                speed: SpeedProfile::Constant { speed_mps: v },
                ..base.clone()
            })
            .collect();
        group.bench_function(BenchmarkId::new("simulate_batch", name), |b| {
            b.iter(|| simulate_batch(black_box(&runs)).expect("simulates"))
        });
        group.bench_function(BenchmarkId::new("one_simulator_each_baseline", name), |b| {
            b.iter(|| {
                runs.iter()
                    .map(|s| s.simulate().expect("simulates"))
                    .collect::<Vec<_>>()
            })
        });
    }
    group.finish();
}

/// Four vehicles over one 20 s stretch of FRA class 4 track at 50 m/s
/// (spectral generator, bilinear dampers): the nominal one and three with
/// their primary springs and dampers spread by a few per cent, as
/// `SpreadRuns` simulates them. [`simulate_batch`] generates the track
/// once for all four; the baseline, [`Scenario::simulate`] on each,
/// generates it for each.
fn spread_batch(c: &mut Criterion) {
    let base = Scenario {
        profile: ProfileConfig::new(TrackSpectrum::Fra(FraClass::Class4), Generator::Spectral),
        speed: SpeedProfile::Constant { speed_mps: 50.0 },
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("valid")
    };
    let runs: Vec<Scenario> = [1.0, 1.03, 0.97, 1.05]
        .into_iter()
        .map(|f| Scenario {
            params: VehicleParams {
                primary_stiffness_factors: [f, 1.0, 2.0 - f, 1.0, 1.0, f, 1.0, 1.0],
                primary_damping_factors: [1.0, f, 1.0, 2.0 - f, f, 1.0, 1.0, 1.0],
                ..VehicleParams::default()
            },
            ..base.clone()
        })
        .collect();
    let mut group = c.benchmark_group("spread_4x20s");
    group.throughput(Throughput::Elements(4 * SAMPLES as u64));
    group.sample_size(10);
    group.bench_function("simulate_batch", |b| {
        b.iter(|| simulate_batch(black_box(&runs)).expect("simulates"))
    });
    group.bench_function("one_track_each_baseline", |b| {
        b.iter(|| {
            runs.iter()
                .map(|s| s.simulate().expect("simulates"))
                .collect::<Vec<_>>()
        })
    });
    group.finish();
}

fn to_vector(w: &WheelInput) -> DVector<f64> {
    DVector::from_iterator(16, w.displacement_m.iter().chain(&w.velocity_mps).copied())
}

fn construct(c: &mut Criterion) {
    let model = VehicleModel::new(VehicleParams::default()).expect("valid");
    let mut group = c.benchmark_group("simulator_new");
    group.sample_size(20);
    for (name, law, faults) in cases() {
        let config = SimConfig {
            damper_law: law,
            faults,
            ..SimConfig::default()
        };
        group.bench_function(name, |b| {
            b.iter(|| Simulator::new(&model, black_box(config.clone())).expect("valid"))
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    simulate,
    sensor_boxes,
    scenario_batch,
    spread_batch,
    construct
);
criterion_main!(benches);
