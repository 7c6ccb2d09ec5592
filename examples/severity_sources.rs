//! Where the shipped severity error comes from: `railfdi evaluate`'s
//! vehicles with the manufacturing spread and the sensor noise each
//! switched on or off, the default calibrator and monitor otherwise.
//!
//! `cargo run --release --example severity_sources -- --faulty 8` (about
//! 4 min per row on 2 cores): every vehicle of the default evaluation
//! (four tracks, two damper laws, 30/50/70 m/s and a varying speed),
//! faulty recordings only. Each row: of the faults the monitor detected
//! and named the right damper of, the share with the remaining damping
//! within 0.15, and the mean and standard deviation of the error. It
//! fails unless, with neither spread nor noise, nine in ten detected
//! faults are named right and nine in ten of those are read within 0.15.
//! `--speeds`, `--tracks`,
//! `--dampers` and `--steady-only` take a part of the evaluation's
//! vehicles: `-- --faulty 2 --speeds 50 --tracks thesis --dampers linear
//! --steady-only` in seconds.

use std::process::ExitCode;

use clap::Parser;
use railfdi::eval::shipped::{run_shipped, ShippedConfig, END_TO_END_TOLERANCE};
use railfdi::eval::EvalError;
use railfdi::vehicle::DamperLaw;

#[derive(Debug, Parser)]
#[command(about = "Sources of the shipped severity error")]
struct Args {
    /// Faulty recordings per vehicle.
    #[arg(long, default_value_t = 8)]
    faulty: usize,
    /// Steady speeds, m/s (comma-separated; default the evaluation's).
    #[arg(long, value_delimiter = ',')]
    speeds: Option<Vec<f64>>,
    /// Track families (comma-separated catalogue names; default the
    /// evaluation's).
    #[arg(long, value_delimiter = ',')]
    tracks: Option<Vec<String>>,
    /// Damper laws (comma-separated `linear`, `bilinear`; default both).
    #[arg(long, value_delimiter = ',')]
    dampers: Option<Vec<String>>,
    /// No varying-speed condition.
    #[arg(long)]
    steady_only: bool,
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

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let mut base = ShippedConfig {
        faulty_per_vehicle: args.faulty,
        fresh_per_vehicle: 0,
        long_s: 0.0,
        ..ShippedConfig::default()
    };
    if let Some(speeds) = &args.speeds {
        base.speeds_mps = speeds.clone();
    }
    if let Some(tracks) = &args.tracks {
        base.tracks = tracks
            .iter()
            .map(|t| t.parse())
            .collect::<Result<_, _>>()
            .map_err(|e| EvalError::Setting {
                field: "tracks",
                reason: format!("{e}"),
            })?;
    }
    if let Some(dampers) = &args.dampers {
        base.dampers = dampers
            .iter()
            .map(|d| match d.as_str() {
                "linear" => Ok(DamperLaw::Linear),
                "bilinear" => Ok(DamperLaw::bilinear_thesis()),
                other => Err(EvalError::Setting {
                    field: "dampers",
                    reason: format!("`{other}`: linear or bilinear"),
                }),
            })
            .collect::<Result<_, _>>()?;
    }
    if args.steady_only {
        base.varying_speed_mps = None;
    }
    let mut first = None;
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
        first.get_or_insert((errors.len(), detected, within));
    }
    // the first row is the method's own error: with the vehicle exactly
    // nominal and no noise, nine in ten detected faults are named and read
    // within the tolerance
    let (named, detected, within) = first.ok_or("no row")?;
    if 10 * named < 9 * detected || 10 * within < 9 * named {
        return Err(format!(
            "with neither spread nor noise {named} of {detected} detected faults named, {within} within {END_TO_END_TOLERANCE}"
        )
        .into());
    }
    Ok(())
}
