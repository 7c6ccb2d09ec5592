//! Fleet throughput: the fleet job on DataFusion against the per-file path
//! `railfdi detect` takes (read a file's bogie, run its pipeline), on one
//! core, in the same run.
//!
//! `cargo bench -p railfdi-fleet --bench fleet`: 4 vehicles of 2 bogies,
//! 120 s each at 1 kHz (0.27 bogie-hours, 960 000 samples) as long-form
//! Parquet; each bogie with a CCF-coefficient detector and a Hotelling
//! decision calibrated on 300 s of healthy running. Throughput is in
//! samples per second; bogie-hours per second is that over 3.6 million.

use std::collections::HashMap;
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use railfdi_detect::pipeline::Pipeline;
use railfdi_detect::sequential::{SequentialCalibration, SequentialConfig, Statistic};
use railfdi_detect::{
    Calibration, DetectorCalibration, DetectorConfig, DetectorKind, DetectorSpec, Rule,
    VehicleCalibration,
};
use railfdi_fleet::{run, Calibrations, Engine, FleetJob};
use railfdi_recording::parquet::{long_batch, write_table, BogieRecord, ParquetSamples};
use railfdi_sim::Scenario;
use railfdi_track::InputVariant;
use railfdi_vehicle::Bogie;

const VEHICLES: usize = 4;
const RUN_S: f64 = 120.0;

fn scenario(duration_s: f64, seed: u64) -> Scenario {
    Scenario {
        duration_s,
        seed,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("scenario")
    }
}

fn setup() -> (Vec<PathBuf>, Arc<Calibrations>) {
    let healthy = scenario(300.0, 42).simulate().expect("simulated");
    let spec = DetectorSpec::with_default_prefilter(
        DetectorKind::CcfCoefficient,
        DetectorConfig::default(),
    );
    let bogies = Bogie::ALL.map(|bogie| {
        let series = spec.build().expect("detector").run(&healthy[bogie.index()]);
        let window = Calibration::fit(&series, Rule::Immediate, 0.01).expect("fits");
        let seq = SequentialCalibration::fit(
            &series,
            None,
            &SequentialConfig {
                statistic: Statistic::Hotelling,
                ..SequentialConfig::default()
            },
        )
        .expect("fits");
        DetectorCalibration::new(spec, bogie, window, None)
            .and_then(|c| c.with_sequential(seq))
            .expect("consistent")
    });
    let vehicle = Arc::new(VehicleCalibration::new(bogies.to_vec()).expect("one detector"));
    let dir = std::env::temp_dir().join(format!("railfdi-fleet-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let mut files = Vec::new();
    let mut calibrations: Calibrations = HashMap::new();
    for v in 0..VEHICLES {
        let id = format!("V{v}");
        let frames = scenario(RUN_S, 100 + v as u64)
            .simulate()
            .expect("simulated");
        let times: Vec<f64> = (0..frames[0].len()).map(|k| k as f64 / 1000.0).collect();
        let records = Bogie::ALL.map(|bogie| BogieRecord {
            bogie,
            time_s: &times,
            frames: &frames[bogie.index()],
        });
        let path = dir.join(format!("{id}.parquet"));
        write_table(&path, &long_batch(&id, &records).expect("batch")).expect("written");
        files.push(path);
        calibrations.insert(id, vehicle.clone());
    }
    (files, Arc::new(calibrations))
}

fn fleet(c: &mut Criterion) {
    let (files, calibrations) = setup();
    let samples = (VEHICLES as f64 * 2.0 * RUN_S * 1000.0) as u64;
    let mut group = c.benchmark_group("fleet_samples");
    group.throughput(Throughput::Elements(samples));
    group.sample_size(10);
    group.bench_function("datafusion_job_1_partition", |b| {
        b.iter(|| {
            let report = run(&FleetJob {
                recordings: files.clone(),
                calibrations: calibrations.clone(),
                partitions: 1,
                engine: Engine::Embedded,
            })
            .expect("runs");
            black_box(report.summaries.len())
        })
    });
    group.bench_function("baseline_per_file_pipeline", |b| {
        b.iter(|| {
            let mut alarms = 0;
            for (v, path) in files.iter().enumerate() {
                for bogie in Bogie::ALL {
                    let cal = calibrations[&format!("V{v}")]
                        .bogie(bogie)
                        .expect("calibrated");
                    let mut samples = ParquetSamples::open(path, bogie).expect("opens");
                    let mut run = Pipeline::new(cal).expect("pipeline");
                    let mut events = Vec::new();
                    while let Some(s) = samples.next_sample().expect("a sample") {
                        events.clear();
                        run.push(s.time_s, &s.frame, &mut events).expect("pushed");
                    }
                    alarms += run.summary().alarms;
                }
            }
            black_box(alarms)
        })
    });
    group.finish();
    if let Some(dir) = files.first().and_then(|f| f.parent()) {
        let _ = std::fs::remove_dir_all(dir);
    }
}

criterion_group!(benches, fleet);
criterion_main!(benches);
