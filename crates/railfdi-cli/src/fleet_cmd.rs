//! `railfdi fleet --recordings DIR --calibrations calibrations.csv`: every
//! vehicle's bogies through their calibrated detectors on an embedded
//! Apache DataFusion engine, or on Apache Ballista (`--engine`, with the
//! `ballista` feature).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use railfdi_fleet::{find_recordings, Calibrations, Engine, FleetJob};
use railfdi_vehicle::Bogie;

/// Options of `fleet`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Long-form Parquet recordings (vehicle_id, bogie, time_s, speed_mps,
    /// bounce, pitch, roll): a file, a directory of `*.parquet` files, or a
    /// pattern such as `archive/2026-*.parquet`.
    #[arg(long)]
    recordings: String,
    /// The fleet's calibrations: CSV with columns vehicle_id, bogie (1 or
    /// 2) and calibration (a file from `railfdi calibrate`, relative to the
    /// table's directory).
    #[arg(long)]
    calibrations: PathBuf,
    /// Write every event here (Parquet for a `.parquet` name, else CSV).
    #[arg(long)]
    events: Option<PathBuf>,
    /// Write one summary row per bogie here (Parquet or CSV), with its
    /// verdict.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Partitions the engine runs in parallel (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Where the query runs: `embedded` (DataFusion in this process),
    /// `ballista-standalone` (Ballista's scheduler and executor in this
    /// process) or a Ballista scheduler's `df://host:port`. Ballista needs
    /// railfdi built with `--features ballista`.
    #[arg(long, default_value = "embedded")]
    engine: Engine,
}

/// Reads the calibrations table.
pub(crate) fn load_calibrations(table: &Path) -> Result<Calibrations, String> {
    let name = table.display().to_string();
    let file = std::fs::File::open(table).map_err(|e| format!("{name}: {e}"))?;
    let dir = table.parent().unwrap_or(Path::new("."));
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(file);
    let headers = reader
        .headers()
        .map_err(|e| format!("{name}: header: {e}"))?
        .clone();
    let col = |w: &str| {
        headers.iter().position(|h| h == w).ok_or_else(|| {
            format!("{name}: line 1: no column `{w}` (a calibrations table has vehicle_id,bogie,calibration)")
        })
    };
    let (v, b, c) = (col("vehicle_id")?, col("bogie")?, col("calibration")?);
    let mut out: Calibrations = HashMap::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            format!("{name}: line {line}: {e}")
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |i: usize, w: &str| {
            record
                .get(i)
                .filter(|s| !s.is_empty())
                .ok_or_else(|| format!("{name}: line {line}: no `{w}`"))
        };
        let vehicle = field(v, "vehicle_id")?.to_string();
        let bogie: Bogie = field(b, "bogie")?
            .parse()
            .map_err(|e| format!("{name}: line {line}, column `bogie`: {e}"))?;
        let path = dir.join(field(c, "calibration")?);
        let cal = crate::detect_cmd::load_calibration(&path)
            .map_err(|e| format!("{name}: line {line}: {e}"))?;
        let Some(cal) = cal.bogie(bogie).cloned() else {
            return Err(format!(
                "{name}: line {line}: {} has no calibration of the {bogie} bogie (it has the {})",
                path.display(),
                cal.bogies()
                    .iter()
                    .map(|c| c.bogie().to_string())
                    .collect::<Vec<_>>()
                    .join(" and ")
            ));
        };
        let key = (vehicle, i64::from(bogie.number()));
        if out.insert(key.clone(), Arc::new(cal)).is_some() {
            return Err(format!(
                "{name}: line {line}: vehicle `{}` bogie {} appears twice",
                key.0, key.1
            ));
        }
    }
    if out.is_empty() {
        return Err(format!("{name}: no calibrations"));
    }
    Ok(out)
}

pub(crate) fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let recordings = find_recordings(&args.recordings)?;
    let calibrations = load_calibrations(&args.calibrations)?;
    let partitions = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let engine = match &args.engine {
        Engine::Embedded => "DataFusion engine".to_string(),
        other => format!("Ballista engine ({other})"),
    };
    println!(
        "{} recordings, {} calibrated bogies; {engine}, {partitions} partitions",
        recordings.len(),
        calibrations.len()
    );
    let started = Instant::now();
    let report = railfdi_fleet::run(&FleetJob {
        recordings,
        calibrations: Arc::new(calibrations),
        partitions,
        engine: args.engine.clone(),
    })?;
    let seconds = started.elapsed().as_secs_f64();
    let hours: f64 = report.summaries.iter().map(|s| s.hours).sum();
    for s in report.summaries.iter().filter(|s| s.alarms > 0) {
        println!(
            "vehicle {} bogie {}: {} alarms, the first at {:.1} s: {}",
            s.vehicle_id,
            s.bogie,
            s.alarms,
            s.first_alarm_s.unwrap_or(f64::NAN),
            s.verdict()
        );
    }
    let flagged = report.summaries.iter().filter(|s| s.alarms > 0).count();
    println!(
        "{} bogies, {hours:.2} bogie-hours in {seconds:.1} s ({:.1} bogie-hours/s); {flagged} with alarms, {} events",
        report.summaries.len(),
        hours / seconds.max(1e-9),
        report.events.len()
    );
    if let Some(path) = &args.events {
        report.events_table().write(path)?;
        println!("events written to {}", path.display());
    }
    if let Some(path) = &args.summary {
        report.summary_table().write(path)?;
        println!("summary written to {}", path.display());
    }
    Ok(())
}
