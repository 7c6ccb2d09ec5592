//! A small fleet end to end: 40 vehicles of two bogies, four with a
//! damper fault, each vehicle calibrated on its own healthy running (the
//! track identified from it, fault signatures simulated on that track, a
//! GLR decision), the fleet's runs written as long-form Parquet, then the
//! fleet job on DataFusion names the vehicles and dampers to change.
//!
//! ```text
//! cargo run --release -p railfdi-fleet --example small_fleet
//! ```

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use railfdi_detect::sequential::{SequentialCalibration, SequentialConfig, Statistic};
use railfdi_detect::{
    CalibratedSignatures, Calibration, DetectorCalibration, DetectorConfig, DetectorKind,
    DetectorSpec, Rule,
};
use railfdi_fleet::{find_recordings, run, Calibrations, Engine, FleetJob};
use railfdi_recording::parquet::{long_batch, write_table, BogieRecord};
use railfdi_sim::{calibrate_signatures, identify_excitation, IdentifyConfig, Scenario};
use railfdi_track::InputVariant;
use railfdi_vehicle::{Bogie, CheckedParams, Corner};

const VEHICLES: usize = 40;
const HEALTHY_S: f64 = 180.0;
const RUN_S: f64 = 60.0;
const ONSET_S: f64 = 20.0;

/// The faulty vehicles: index, bogie, damper, remaining damping.
const FAULTS: [(usize, Bogie, Corner, f64); 4] = [
    (6, Bogie::Leading, Corner::FrontLeft, 0.5),
    (14, Bogie::Trailing, Corner::RearRight, 0.25),
    (22, Bogie::Leading, Corner::RearLeft, 0.0),
    (30, Bogie::Trailing, Corner::FrontRight, 0.5),
];

fn id(v: usize) -> String {
    format!("V{:02}", v + 1)
}

/// One bogie's calibration on the vehicle's own healthy running, as
/// `railfdi calibrate --rule glr` makes it.
fn calibrate(
    healthy: &[railfdi_detect::Frame],
    bogie: Bogie,
) -> Result<DetectorCalibration, Box<dyn std::error::Error + Send + Sync>> {
    let spec = DetectorSpec::with_default_prefilter(
        DetectorKind::CcfCoefficient,
        DetectorConfig::default(),
    );
    let make = || spec.build();
    let series = make()?.run(healthy);
    let window = Calibration::fit(&series, Rule::Immediate, 0.01)?;
    let vehicle = CheckedParams::default();
    let excitation =
        identify_excitation(healthy, 1000.0, &vehicle, bogie, &IdentifyConfig::default())?;
    let base = excitation.signature_scenario(50.0, 1000.0, vehicle.into_inner())?;
    let signatures = calibrate_signatures(&make, &base, bogie, &[0.75, 0.5, 0.25, 0.0])?;
    let glr = SequentialCalibration::fit(
        &series,
        Some(&signatures),
        &SequentialConfig {
            statistic: Statistic::Glr,
            ..SequentialConfig::default()
        },
    )?;
    let signatures = CalibratedSignatures {
        signatures,
        source: format!("identified track ({})", excitation.summary()),
        excitation: Some(excitation.stored()),
        family: None,
    };
    Ok(DetectorCalibration::new(spec, bogie, window, Some(signatures))?.with_sequential(glr)?)
}

fn scenario(
    duration_s: f64,
    seed: u64,
) -> Result<Scenario, Box<dyn std::error::Error + Send + Sync>> {
    Ok(Scenario {
        duration_s,
        seed,
        ..Scenario::thesis(50.0, InputVariant::Consistent)?
    })
}

fn main() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let dir = std::env::temp_dir().join("railfdi-small-fleet");
    std::fs::create_dir_all(&dir)?;
    let started = Instant::now();
    // each vehicle: its healthy running, calibrated; then its run
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut calibrations: Calibrations = HashMap::new();
    let work: Vec<usize> = (0..VEHICLES).collect();
    let done = std::thread::scope(|s| {
        let handles: Vec<_> = work
            .chunks(VEHICLES.div_ceil(threads))
            .map(|chunk| {
                let dir = &dir;
                s.spawn(move || {
                    let mut out = Vec::new();
                    for &v in chunk {
                        let healthy = scenario(HEALTHY_S, 1000 + v as u64)?.simulate()?;
                        let cals = [
                            calibrate(&healthy[0], Bogie::Leading)?,
                            calibrate(&healthy[1], Bogie::Trailing)?,
                        ];
                        let mut run = scenario(RUN_S, 2000 + v as u64)?;
                        if let Some((_, bogie, corner, remaining)) =
                            FAULTS.iter().find(|f| f.0 == v)
                        {
                            run = run.with_fault(*bogie, *corner, *remaining, ONSET_S)?;
                        }
                        let frames = run.simulate()?;
                        let times: Vec<f64> =
                            (0..frames[0].len()).map(|k| k as f64 / 1000.0).collect();
                        let records = Bogie::ALL.map(|bogie| BogieRecord {
                            bogie,
                            time_s: &times,
                            frames: &frames[bogie.index()],
                        });
                        let batch = long_batch(&id(v), &records)?;
                        write_table(&dir.join(format!("{}.parquet", id(v))), &batch)?;
                        out.push((v, cals));
                    }
                    Ok::<_, Box<dyn std::error::Error + Send + Sync>>(out)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().map_err(|_| "a worker panicked")?)
            .collect::<Result<Vec<_>, _>>()
    })?;
    for (v, [c1, c2]) in done.into_iter().flatten() {
        calibrations.insert((id(v), 1), Arc::new(c1));
        calibrations.insert((id(v), 2), Arc::new(c2));
    }
    println!(
        "{VEHICLES} vehicles calibrated on {HEALTHY_S} s of their own healthy running and their {RUN_S} s runs written as Parquet in {:.1} s",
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
    for s in report.summaries.iter().filter(|s| s.alarms > 0) {
        let truth = FAULTS
            .iter()
            .find(|f| id(f.0) == s.vehicle_id && i64::from(f.1.number()) == s.bogie);
        let truth_text = truth.map_or("healthy".to_string(), |f| {
            format!("{} at {:.0} %", f.2, 100.0 * f.3)
        });
        if truth.is_some_and(|f| s.damper.as_deref() == Some(&f.2.to_string())) {
            right += 1;
        }
        println!(
            "  {} bogie {}: {} (truth: {truth_text})",
            s.vehicle_id,
            s.bogie,
            s.verdict()
        );
    }
    println!(
        "{right} of {} faulty bogies named with the right damper; {} bogies with alarms",
        FAULTS.len(),
        report.summaries.iter().filter(|s| s.alarms > 0).count()
    );
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
