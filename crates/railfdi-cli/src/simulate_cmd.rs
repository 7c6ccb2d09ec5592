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
    /// Output: CSV (time_s,speed_mps,bounce,pitch,roll,bounce2,pitch2,roll2),
    /// or for a `.parquet` name the long form a fleet archive keeps
    /// (vehicle_id,bogie,time_s,speed_mps,bounce,pitch,roll; both bogies).
    #[arg(long)]
    out: PathBuf,
    /// The vehicle_id of a Parquet output.
    #[arg(long, default_value = "sim")]
    vehicle_id: String,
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
    if railfdi_recording::forms::is_parquet(&args.out) {
        return write_parquet(args, &scenario, &lead, &trail);
    }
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

/// The run as a long-form Parquet recording of vehicle `--vehicle-id`.
#[cfg(feature = "parquet")]
fn write_parquet(
    args: &Args,
    scenario: &railfdi_sim::Scenario,
    lead: &[railfdi_detect::Frame],
    trail: &[railfdi_detect::Frame],
) -> Result<(), Box<dyn std::error::Error>> {
    use railfdi_recording::parquet::{long_batch, write_table, BogieRecord};
    use railfdi_vehicle::Bogie;
    let times: Vec<f64> = (0..lead.len())
        .map(|k| k as f64 / scenario.sample_rate_hz)
        .collect();
    let batch = long_batch(
        &args.vehicle_id,
        &[
            BogieRecord {
                bogie: Bogie::Leading,
                time_s: &times,
                frames: lead,
            },
            BogieRecord {
                bogie: Bogie::Trailing,
                time_s: &times,
                frames: trail,
            },
        ],
    )?;
    write_table(&args.out, &batch)?;
    println!(
        "{} rows of each bogie of vehicle `{}` written to {}",
        lead.len(),
        args.vehicle_id,
        args.out.display()
    );
    Ok(())
}

#[cfg(not(feature = "parquet"))]
fn write_parquet(
    args: &Args,
    _: &railfdi_sim::Scenario,
    _: &[railfdi_detect::Frame],
    _: &[railfdi_detect::Frame],
) -> Result<(), Box<dyn std::error::Error>> {
    Err(railfdi_recording::RecordingError::ParquetNotBuilt {
        path: args.out.clone(),
    }
    .into())
}
