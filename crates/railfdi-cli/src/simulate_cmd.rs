//! `railfdi simulate --config scenario.toml --out run.csv`.

use std::io::Write;
use std::path::PathBuf;

use crate::scenario::ScenarioFile;

/// Options of `simulate`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Scenario file (TOML); see `examples/scenario.toml`.
    #[arg(long)]
    config: PathBuf,
    /// Output CSV: time_s,speed_mps,bounce,pitch,roll,bounce2,pitch2,roll2.
    #[arg(long)]
    out: PathBuf,
    /// Vehicle parameter file (TOML, see `examples/vehicle.toml`); the
    /// thesis vehicle without it.
    #[arg(long)]
    vehicle: Option<PathBuf>,
}

pub(crate) fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(&args.config)
        .map_err(|e| format!("{}: {e}", args.config.display()))?;
    let file = ScenarioFile::from_toml(&args.config, &text)?;
    let dir = args.config.parent().map_or_else(
        || std::path::PathBuf::from("."),
        std::path::Path::to_path_buf,
    );
    let mut scenario = file
        .to_scenario(&dir)
        .map_err(|e| format!("{}: {e}", args.config.display()))?;
    if let Some(path) = &args.vehicle {
        scenario.params = crate::vehicle_file::load(path)?.into_inner();
    }
    let [lead, trail] = scenario.simulate()?;
    let out =
        std::fs::File::create(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let mut w = std::io::BufWriter::new(out);
    writeln!(w, "time_s,speed_mps,bounce,pitch,roll,bounce2,pitch2,roll2")?;
    for (k, (a, b)) in lead.iter().zip(&trail).enumerate() {
        writeln!(
            w,
            // times and speeds in their shortest exact form: at 1024 Hz or
            // 3 kHz a rounded time would make the step look uneven
            "{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
            k as f64 / scenario.sample_rate_hz,
            a.speed_mps,
            a.bounce_mps2,
            a.pitch_radps2,
            a.roll_radps2,
            b.bounce_mps2,
            b.pitch_radps2,
            b.roll_radps2
        )?;
    }
    w.flush()?;
    println!("{} rows written to {}", lead.len(), args.out.display());
    Ok(())
}
