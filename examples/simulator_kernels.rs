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
//! `cargo bench --bench vehicle` measures the same with criterion.

use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use railfdi::vehicle::excitation::WhiteVelocityTrack;
use railfdi::vehicle::{
    Accelerations, DamperLaw, Kernel, SimConfig, Simulator, VehicleModel, VehicleParams,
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
    }
    Ok(())
}
