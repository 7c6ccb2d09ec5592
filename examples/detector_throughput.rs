//! Frames per second of every built-in detector, frame by frame (`push`)
//! and in one call (`push_many`), on a machine whose timings drift.
//!
//! `cargo run --release --example detector_throughput -- --rounds 15`
//! simulates the thesis vehicle at 50 m/s (2^18 frames, default
//! configuration, the leading bogie), then times both paths of each
//! detector in alternation, `--rounds` times each, and prints the best
//! round of each: on a shared machine the best of alternating rounds is
//! steadier than a mean over a stretch in which the clock changed.
//! `cargo bench --bench detectors` measures the same with criterion.

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use railfdi::detect::{DetectorConfig, DetectorKind, Frame};
use railfdi::sim::Scenario;
use railfdi::track::InputVariant;

#[derive(Debug, Parser)]
#[command(about = "Frames per second of each detector, push against push_many")]
struct Args {
    /// Alternating rounds of each path; the best is reported.
    #[arg(long, default_value_t = 15)]
    rounds: usize,
}

const FRAMES: usize = 1 << 18;

/// Seconds for one pass of a fresh detector over `frames`.
fn pass(kind: DetectorKind, frames: &[Frame], many: bool) -> Result<f64, String> {
    let mut d = kind
        .build_default(DetectorConfig::default())
        .map_err(|e| e.to_string())?;
    let mut acc = 0.0;
    let mut refused = 0usize;
    let t = Instant::now();
    if many {
        d.push_many(frames, &mut |_, pushed| match pushed {
            Ok(Some(v)) => acc += v[0],
            Ok(None) => {}
            Err(_) => refused += 1,
        });
    } else {
        for f in frames {
            match d.push(f) {
                Ok(Some(v)) => acc += v[0],
                Ok(None) => {}
                Err(_) => refused += 1,
            }
        }
    }
    let secs = t.elapsed().as_secs_f64();
    black_box(acc);
    if refused > 0 {
        return Err(format!("{}: {refused} frames refused", kind.name()));
    }
    Ok(secs)
}

fn run(args: &Args) -> Result<(), String> {
    if args.rounds == 0 {
        return Err("--rounds must be at least 1".into());
    }
    let s = Scenario {
        duration_s: FRAMES as f64 / 1000.0,
        ..Scenario::thesis(50.0, InputVariant::Consistent).map_err(|e| e.to_string())?
    };
    let [lead, _] = s.simulate().map_err(|e| e.to_string())?;
    println!("detector            push M frames/s   push_many M frames/s   ratio");
    for kind in DetectorKind::ALL {
        let mut best = [f64::INFINITY; 2];
        for _ in 0..args.rounds {
            for (many, b) in best.iter_mut().enumerate() {
                *b = b.min(pass(kind, &lead, many == 1)?);
            }
        }
        let n = lead.len() as f64;
        println!(
            "{:18} {:17.1} {:22.1} {:7.2}",
            kind.name(),
            n / best[0] / 1e6,
            n / best[1] / 1e6,
            best[0] / best[1]
        );
    }
    Ok(())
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
