//! `railfdi reproduce --out DIR`.

use std::path::PathBuf;

use railfdi_eval::report::reproduce_all;
use railfdi_eval::reproduce::ReproduceConfig;

/// Options of `reproduce`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Output directory (created if missing).
    #[arg(long, default_value = "reproduction")]
    out: PathBuf,
    /// Seconds of record per case (after 2.2 s of settling).
    #[arg(long, default_value_t = 60.0)]
    seconds: f64,
    /// Track seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

pub(crate) fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    if !(args.seconds.is_finite() && args.seconds >= 4.0) {
        return Err(format!("--seconds must be at least 4, got {}", args.seconds).into());
    }
    let config = ReproduceConfig {
        seconds: args.seconds,
        seed: args.seed,
        ..ReproduceConfig::default()
    };
    let summary = reproduce_all(&args.out, &config)?;
    println!(
        "modes: worst frequency difference {:.2} % of thesis Table 2.2",
        100.0 * summary.worst_mode_error
    );
    for c in &summary.ccf_signs {
        println!(
            "CCF, {} dampers, {} input: {} of {} thesis values (|v| >= 0.1) with our sign",
            c.damper, c.input, c.same, c.compared
        );
    }
    for r in &summary.rv_lowest {
        let (input, lows) = (&r.input, &r.cases);
        let ok = lows.iter().filter(|l| l.lowest).count();
        println!(
            "RV, {input} input: faulty corner lowest in {ok} of {} 50 % faults",
            lows.len()
        );
    }
    println!(
        "largest standard error of a CCF value: {:.3}",
        summary.ccf_max_stderr
    );
    println!("{} files in {}", summary.files.len(), args.out.display());
    Ok(())
}
