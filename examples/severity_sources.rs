//! Where the shipped severity error comes from: `railfdi evaluate`'s
//! vehicles with the manufacturing spread and the sensor noise each
//! switched on or off, the default calibrator and monitor otherwise.
//!
//! `cargo run --release --example severity_sources -- --faulty 8` (about
//! 4 min per row on 2 cores): every vehicle of the default evaluation
//! (four tracks, two damper laws, 30/50/70 m/s and a varying speed),
//! faulty recordings only. Each row: of the faults the monitor detected
//! and named the right damper of, the share with the remaining damping
//! within 0.15, and the mean and standard deviation of the error.

use std::process::ExitCode;

use clap::Parser;
use railfdi::eval::shipped::{run_shipped, ShippedConfig, END_TO_END_TOLERANCE};
use railfdi::eval::EvalError;

#[derive(Debug, Parser)]
#[command(about = "Sources of the shipped severity error")]
struct Args {
    /// Faulty recordings per vehicle.
    #[arg(long, default_value_t = 8)]
    faulty: usize,
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), EvalError> {
    let base = ShippedConfig {
        faulty_per_vehicle: args.faulty,
        fresh_per_vehicle: 0,
        long_s: 0.0,
        ..ShippedConfig::default()
    };
    println!(
        "| spread | noise | right damper | within {END_TO_END_TOLERANCE} | error mean | error sd |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    for (spread, noise) in [(0.0, 0.0), (0.0, 0.025), (0.05, 0.0), (0.05, 0.025)] {
        let result = run_shipped(&ShippedConfig {
            spread,
            max_noise: noise,
            ..base.clone()
        })?;
        let detected = result.faulty.iter().filter(|f| f.delay_s.is_some()).count();
        let errors: Vec<f64> = result
            .faulty
            .iter()
            .filter(|f| f.delay_s.is_some())
            .filter_map(|f| match f.found {
                Some((d, r)) if d == f.damper => Some(r - f.remaining),
                _ => None,
            })
            .collect();
        let n = errors.len().max(1) as f64;
        let mean = errors.iter().sum::<f64>() / n;
        let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
        let within = errors
            .iter()
            .filter(|e| e.abs() <= END_TO_END_TOLERANCE)
            .count();
        println!(
            "| ±{:.0} % | 0-{:.1} % of peak | {} of {detected} | {:.0} % | {mean:+.3} | {sd:.3} |",
            100.0 * spread,
            100.0 * noise,
            errors.len(),
            100.0 * within as f64 / n
        );
    }
    Ok(())
}
