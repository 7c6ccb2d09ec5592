//! Where the CCF coefficient's blind severity error comes from: the suite's
//! 50 % faults with the manufacturing spread and the sensor noise each
//! switched on or off, with and without each vehicle's own spread map.
//!
//! `cargo run --release --example severity_sources -- --runs 240` (about
//! 8 min per row on 2 cores): the default grid of the scenario suite
//! (every track, both damper laws, 20-80 m/s and a varying speed), faulty
//! runs of 65 s only, the CCF coefficient alone. Each row: the share of
//! 50 % faults isolated to the right damper with the remaining damping
//! within 0.15 from blind signatures (on the track identified from a
//! healthy recording), and the mean and standard deviation of the
//! remaining-damping error. Every vehicle's blind signatures get the
//! sensor noise read off its own healthy minute; the last row also
//! carries its healthy offset into them through the condition's spread map.

use std::process::ExitCode;

use clap::Parser;
use railfdi::eval::suite::{default_variants, run_suite, SuiteConfig};
use railfdi::eval::EvalError;

#[derive(Debug, Parser)]
#[command(about = "Sources of the CCF coefficient's blind severity error on the suite")]
struct Args {
    /// Runs per row.
    #[arg(long, default_value_t = 240)]
    runs: usize,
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

/// Share within 0.15 (right damper), mean and sd of the error, count.
fn row(config: &SuiteConfig) -> Result<(f64, f64, f64, usize), EvalError> {
    let variants: Vec<_> = default_variants()
        .into_iter()
        .filter(|v| v.name == "ccf_coefficient")
        .collect();
    let result = run_suite(config, &variants, &|_| {})?;
    let mut errors = Vec::new();
    let mut good = 0usize;
    for o in &result.outcomes {
        let Some(fault) = o.fault.filter(|f| f.remaining == 0.5) else {
            continue;
        };
        match o.isolated_blind {
            Some(found) => {
                let e = found.remaining - fault.remaining;
                errors.push(e);
                if found.corner == fault.corner && e.abs() <= 0.15 {
                    good += 1;
                }
            }
            None => errors.push(f64::NAN),
        }
    }
    let n = errors.len();
    let finite: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
    let mean = finite.iter().sum::<f64>() / finite.len() as f64;
    let sd = (finite.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / finite.len() as f64).sqrt();
    Ok((good as f64 / n as f64, mean, sd, n))
}

fn run(args: &Args) -> Result<(), EvalError> {
    let base = SuiteConfig {
        runs: args.runs,
        healthy_fraction: 0.0,
        run_s: 65.0,
        ..SuiteConfig::default()
    };
    println!(
        "| spread | noise | spread map | 50 % faults within 0.15 | error mean | error sd | runs |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for (spread, noise, vehicles) in [
        (0.0, 0.0, 0),
        (0.0, 0.025, 0),
        (0.05, 0.0, 0),
        (0.05, 0.025, 0),
        (0.05, 0.025, railfdi::sim::SPREAD_VEHICLES),
    ] {
        let config = SuiteConfig {
            spread,
            max_noise: noise,
            spread_vehicles: vehicles,
            ..base.clone()
        };
        let (share, mean, sd, n) = row(&config)?;
        println!(
            "| ±{:.0} % | 0-{:.1} % of peak | {} | {:.0} % | {mean:+.3} | {sd:.3} | {n} |",
            100.0 * spread,
            100.0 * noise,
            if vehicles > 0 {
                format!("{vehicles} vehicles")
            } else {
                "none".into()
            },
            100.0 * share
        );
    }
    Ok(())
}
