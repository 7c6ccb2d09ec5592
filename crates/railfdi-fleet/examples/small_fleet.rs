//! A small fleet end to end: 40 vehicles of two bogies, four with a
//! damper fault, each vehicle calibrated on its own healthy running by
//! the library's `Calibrator` with its defaults (as `railfdi calibrate`
//! does: the track identified from the recording, fault signatures
//! simulated on it, the GLR decision), the fleet's runs written as
//! long-form Parquet, then the fleet job on DataFusion runs each vehicle's
//! `Monitor` and names the vehicles and dampers to change.
//!
//! ```text
//! cargo run --release -p railfdi-fleet --example small_fleet
//! cargo run --release -p railfdi-fleet --example small_fleet -- --vehicles 8
//! ```
//!
//! `--vehicles` (default 40, at least 8) sets the fleet's size; the four
//! faulty vehicles are among the first eight. It fails unless every fault
//! is named with its bogie and damper and no healthy vehicle alarms.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use railfdi_detect::{Calibrator, CalibratorConfig, VehicleCalibration};
use railfdi_fleet::{find_recordings, run, Calibrations, Engine, FleetJob};
use railfdi_recording::parquet::{long_batch, write_table, BogieRecord};
use railfdi_sim::{Scenario, SimulatedSignatures};
use railfdi_track::InputVariant;
use railfdi_vehicle::{Bogie, CheckedParams, Corner};

type Error = Box<dyn std::error::Error + Send + Sync>;

const VEHICLES: usize = 40;
const HEALTHY_S: f64 = 300.0;
const RUN_S: f64 = 60.0;
const ONSET_S: f64 = 20.0;

/// The faulty vehicles: index, bogie, damper, remaining damping.
const FAULTS: [(usize, Bogie, Corner, f64); 4] = [
    (1, Bogie::Leading, Corner::FrontLeft, 0.5),
    (3, Bogie::Trailing, Corner::RearRight, 0.25),
    (5, Bogie::Leading, Corner::RearLeft, 0.0),
    (7, Bogie::Trailing, Corner::FrontRight, 0.5),
];

/// The fleet's size: `--vehicles N` (at least 8, so every fault is in it).
fn vehicles() -> Result<usize, Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [] => Ok(VEHICLES),
        [flag, n] if flag == "--vehicles" => match n.parse::<usize>() {
            Ok(n) if n >= 8 => Ok(n),
            _ => Err(format!("--vehicles must be a whole number of at least 8, got `{n}`").into()),
        },
        _ => Err("usage: small_fleet [--vehicles N]".into()),
    }
}

fn id(v: usize) -> String {
    format!("V{:02}", v + 1)
}

fn scenario(duration_s: f64, seed: u64) -> Result<Scenario, Error> {
    Ok(Scenario {
        duration_s,
        seed,
        ..Scenario::thesis(50.0, InputVariant::Consistent)?
    })
}

/// Vehicle `v`: calibrated on its own healthy running, its run written to
/// `dir`.
fn vehicle(v: usize, dir: &std::path::Path) -> Result<VehicleCalibration, Error> {
    let signatures = SimulatedSignatures::new(CheckedParams::default(), "the thesis vehicle");
    let mut calibrator = Calibrator::new(CalibratorConfig::default(), Some(&signatures))?;
    let healthy = scenario(HEALTHY_S, 1000 + v as u64)?.simulate()?;
    for (bogie, frames) in Bogie::ALL.into_iter().zip(&healthy) {
        calibrator.push(bogie, frames)?;
    }
    let calibration = calibrator.finish()?.calibration;
    let mut run = scenario(RUN_S, 2000 + v as u64)?;
    if let Some((_, bogie, corner, remaining)) = FAULTS.iter().find(|f| f.0 == v) {
        run = run.with_fault(*bogie, *corner, *remaining, ONSET_S)?;
    }
    let frames = run.simulate()?;
    let times: Vec<f64> = (0..frames[0].len()).map(|k| k as f64 / 1000.0).collect();
    let records = Bogie::ALL.map(|bogie| BogieRecord {
        bogie,
        time_s: &times,
        frames: &frames[bogie.index()],
    });
    write_table(
        &dir.join(format!("{}.parquet", id(v))),
        &long_batch(&id(v), &records)?,
    )?;
    Ok(calibration)
}

fn main() -> Result<(), Error> {
    let vehicles = vehicles()?;
    let dir = std::env::temp_dir().join(format!("railfdi-small-fleet-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let started = Instant::now();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let work: Vec<usize> = (0..vehicles).collect();
    let done = std::thread::scope(|s| {
        let handles: Vec<_> = work
            .chunks(vehicles.div_ceil(threads))
            .map(|chunk| {
                let dir = &dir;
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|&v| Ok((id(v), Arc::new(vehicle(v, dir)?))))
                        .collect::<Result<Vec<_>, Error>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().map_err(|_| "a worker panicked")?)
            .collect::<Result<Vec<_>, Error>>()
    })?;
    let calibrations: Calibrations = done.into_iter().flatten().collect::<HashMap<_, _>>();
    println!(
        "{vehicles} vehicles calibrated on {HEALTHY_S} s of their own healthy running and their {RUN_S} s runs written as Parquet in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    let started = Instant::now();
    let report = run(&FleetJob {
        recordings: find_recordings(dir.to_str().ok_or("a non-UTF-8 temporary directory")?)?,
        calibrations: Arc::new(calibrations),
        partitions: threads,
        engine: Engine::Embedded,
    })?;
    let hours: f64 = report.summaries.iter().map(|s| s.hours).sum();
    println!(
        "fleet job: {} bogies, {hours:.2} bogie-hours in {:.2} s",
        report.summaries.len(),
        started.elapsed().as_secs_f64()
    );
    let mut right = 0;
    for f in report.findings().filter(|f| f.onset_s.is_some()) {
        let truth = FAULTS.iter().find(|t| id(t.0) == f.vehicle_id);
        let truth_text = truth.map_or("healthy".to_string(), |t| {
            format!("{} bogie {} at {:.0} %", t.1, t.2, 100.0 * t.3)
        });
        if truth.is_some_and(|t| {
            i64::from(t.1.number()) == f.bogie && f.damper.as_deref() == Some(&t.2.to_string())
        }) {
            right += 1;
        }
        println!(
            "  {}: {} (truth: {truth_text})",
            f.vehicle_id,
            f.detail.as_deref().unwrap_or("")
        );
    }
    let alarmed = report.findings().filter(|f| f.onset_s.is_some()).count();
    println!(
        "{right} of {} faulty vehicles named with the right bogie and damper; {alarmed} vehicles with alarms",
        FAULTS.len(),
    );
    std::fs::remove_dir_all(&dir)?;
    // what it shows: every faulty vehicle named with its bogie and damper,
    // and no healthy vehicle alarmed
    if right != FAULTS.len() || alarmed != FAULTS.len() {
        return Err(format!(
            "{right} of {} faults named, {alarmed} vehicles alarmed",
            FAULTS.len()
        )
        .into());
    }
    Ok(())
}
