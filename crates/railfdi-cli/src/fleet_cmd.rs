//! `railfdi fleet --recordings DIR --calibrations calibrations.csv`: every
//! vehicle's bogies through their calibrated detectors on an embedded
//! Apache DataFusion engine, or on Apache Ballista (`--engine`, with the
//! `ballista` feature).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use railfdi_detect::{DetectorCalibration, VehicleCalibration};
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
    /// The fleet's calibrations: CSV with columns vehicle_id and
    /// calibration (a file from `railfdi calibrate`, relative to the
    /// table's directory), and optionally bogie (1 or 2: that bogie of the
    /// file; a vehicle may have a line per bogie).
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

/// Reads the calibrations table: `vehicle_id,calibration`, each line a
/// file from `railfdi calibrate` (relative to the table's directory); an
/// optional `bogie` column (1 or 2, or empty for every bogie of the file)
/// takes one bogie of its file, so a vehicle may have a line per bogie.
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
    let position = |w: &str| headers.iter().position(|h| h == w);
    let col = |w: &str| {
        position(w).ok_or_else(|| {
            format!("{name}: line 1: no column `{w}` (a calibrations table has vehicle_id,calibration and optionally bogie)")
        })
    };
    let (v, c, b) = (col("vehicle_id")?, col("calibration")?, position("bogie"));
    // each vehicle's bogies, with the line that gave each, in table order
    let mut lines: Vec<(String, Vec<(u64, DetectorCalibration)>)> = Vec::new();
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
        let bogie: Option<Bogie> = b
            .and_then(|b| record.get(b))
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.parse()
                    .map_err(|e| format!("{name}: line {line}, column `bogie`: {e}"))
            })
            .transpose()?;
        let path = dir.join(field(c, "calibration")?);
        let mut cal = crate::detect_cmd::load_calibration(&path)
            .map_err(|e| format!("{name}: line {line}: {e}"))?;
        if let Some(bogie) = bogie {
            cal = cal.restricted(bogie).map_err(|e| {
                format!(
                    "{name}: line {line}: {}: {}",
                    path.display(),
                    match e {
                        railfdi_detect::DetectError::Field { reason, .. } => reason,
                        e => e.to_string(),
                    }
                )
            })?;
        }
        let bogies = cal.bogies().iter().cloned().map(|b| (line, b));
        match lines.iter_mut().find(|(id, _)| *id == vehicle) {
            Some((_, have)) => have.extend(bogies),
            None => lines.push((vehicle, bogies.collect())),
        }
    }
    if lines.is_empty() {
        return Err(format!("{name}: no calibrations"));
    }
    let mut out: Calibrations = HashMap::new();
    for (vehicle, bogies) in lines {
        for (i, (line, b)) in bogies.iter().enumerate() {
            if bogies[..i].iter().any(|(_, a)| a.bogie() == b.bogie()) {
                return Err(format!(
                    "{name}: line {line}: vehicle `{vehicle}` bogie {} appears twice",
                    b.bogie().number()
                ));
            }
        }
        let line = bogies.last().map_or(0, |(l, _)| *l);
        let cal = VehicleCalibration::new(bogies.into_iter().map(|(_, b)| b).collect())
            .map_err(|e| format!("{name}: line {line}: vehicle `{vehicle}`: {e}"))?;
        out.insert(vehicle, Arc::new(cal));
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
        "{} recordings, {} calibrated vehicles ({} bogies); {engine}, {partitions} partitions",
        recordings.len(),
        calibrations.len(),
        calibrations
            .values()
            .map(|c| c.bogies().len())
            .sum::<usize>()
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
    for f in report.findings().filter(|f| f.onset_s.is_some()) {
        println!(
            "vehicle {}: {}",
            f.vehicle_id,
            f.detail.as_deref().unwrap_or("")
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
