//! Real-time factor of each simulator kernel on this processor, and the one
//! a new simulator takes.
//!
//! `cargo run --release --example simulator_kernels -- --rounds 15`
//! simulates the thesis vehicle over 20 s of white track at 1 kHz with
//! linear and with bilinear dampers on every kernel this processor runs,
//! the kernels taking turns `--rounds` times, and prints the best round of
//! each (on a shared machine the best of alternating rounds is steadier
//! than a mean over a stretch in which the clock changed). Every kernel
//! gives the same accelerations to the last bit, which the example checks.
//! Then, on the kernel a new simulator takes, the sensor boxes of a whole
//! run (`Simulator::run_bogies`) against the same gathered sample by
//! sample through `Simulator::push`, also taking turns and checked bit
//! for bit.
//! `cargo bench --bench vehicle` measures the same with criterion.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use railfdi::vehicle::excitation::WhiteVelocityTrack;
use railfdi::vehicle::{
    Accelerations, DamperLaw, Kernel, SimConfig, Simulator, VehicleModel, VehicleParams, WheelInput,
};

#[derive(Debug, Parser)]
#[command(about = "Real-time factor of each simulator kernel")]
struct Args {
    /// Alternating rounds of each kernel; the best is reported.
    #[arg(long, default_value_t = 15)]
    rounds: usize,
}

const SAMPLES: usize = 20_000;

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let model = VehicleModel::new(VehicleParams::default())?;
    let inputs = WhiteVelocityTrack::default().generate(model.params(), SAMPLES)?;
    let kernels: Vec<Kernel> = Kernel::ALL
        .into_iter()
        .filter(|k| k.is_available())
        .collect();
    println!(
        "a new simulator takes: {} (widest available: {})",
        Kernel::fastest(),
        Kernel::best()
    );
    for (name, law) in [
        ("linear", DamperLaw::Linear),
        ("bilinear", DamperLaw::bilinear_thesis()),
    ] {
        let config = SimConfig {
            damper_law: law,
            ..SimConfig::default()
        };
        let mut sim = Simulator::new(&model, config)?;
        let mut best = vec![f64::INFINITY; kernels.len()];
        let mut reference: Option<Vec<f64>> = None;
        let mut out = Accelerations::default();
        let mut trace = vec![0.0; SAMPLES];
        for _ in 0..args.rounds.max(1) {
            for (k, b) in kernels.iter().zip(best.iter_mut()) {
                sim.set_kernel(*k)?;
                sim.reset();
                let t = Instant::now();
                for (w, y) in inputs.iter().zip(trace.iter_mut()) {
                    sim.push(w, &mut out)?;
                    *y = out.bogies[0].bounce_mps2;
                }
                *b = b.min(t.elapsed().as_secs_f64());
                let first = reference.get_or_insert_with(|| trace.clone());
                if first
                    .iter()
                    .zip(&trace)
                    .any(|(a, b)| a.to_bits() != b.to_bits())
                {
                    return Err(format!("the {k} kernel's accelerations differ").into());
                }
            }
        }
        for (k, b) in kernels.iter().zip(&best) {
            let seconds = SAMPLES as f64 / 1000.0;
            println!(
                "{name:>8} {:>8}: {:6.2} ms for {seconds} s, {:6.0}x real time",
                k.name(),
                b * 1e3,
                seconds / b
            );
        }
        sensor_boxes(&mut sim, &inputs, name, args.rounds)?;
    }
    Ok(())
}

/// The two sensor boxes of a whole run ([`Simulator::run_bogies`], its
/// loop inside the kernel's copy) against the same gathered sample by
/// sample through [`Simulator::push`], on the kernel a new simulator
/// takes, taking turns; both must give the same bits.
fn sensor_boxes(
    sim: &mut Simulator,
    inputs: &[WheelInput],
    name: &str,
    rounds: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    sim.set_kernel(Kernel::fastest())?;
    let mut best = [f64::INFINITY; 2];
    let mut out = Accelerations::default();
    for _ in 0..rounds.max(1) {
        let t = Instant::now();
        let whole = sim.run_bogies(inputs)?;
        best[0] = best[0].min(t.elapsed().as_secs_f64());
        sim.reset();
        let t = Instant::now();
        let mut boxes: [[Vec<f64>; 3]; 2] = Default::default();
        for series in boxes.iter_mut().flatten() {
            series.reserve(inputs.len());
        }
        for w in inputs {
            sim.push(w, &mut out)?;
            for (series, body) in boxes.iter_mut().zip(&out.bogies) {
                series[0].push(body.bounce_mps2);
                series[1].push(body.pitch_radps2);
                series[2].push(body.roll_radps2);
            }
        }
        best[1] = best[1].min(t.elapsed().as_secs_f64());
        for (series, body) in boxes.iter().zip(&whole.bogies) {
            if series[0] != body.bounce || series[1] != body.pitch || series[2] != body.roll {
                return Err("run_bogies and push differ".into());
            }
        }
    }
    println!(
        "{name:>8} sensor boxes on {}: run_bogies {:6.2} ms, push per sample {:6.2} ms, {:.2}x",
        Kernel::fastest(),
        best[0] * 1e3,
        best[1] * 1e3,
        best[1] / best[0]
    );
    Ok(())
}
