//! The fleet job on a small simulated fleet: the engine's events are the
//! events of the same pipeline run on each vehicle's file alone, and each
//! vehicle's finding is its monitor's; bad files and missing calibrations
//! are named.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use datafusion::arrow::array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use datafusion::arrow::datatypes::{Field, Schema};
use railfdi_detect::pipeline::{Event, Pipeline};
use railfdi_detect::sequential::{SequentialCalibration, SequentialConfig, Statistic};
use railfdi_detect::{
    Calibration, DetectorCalibration, DetectorConfig, DetectorKind, DetectorSpec, Rule,
    VehicleCalibration,
};
use railfdi_fleet::{explain, find_recordings, run, Calibrations, Engine, FleetError, FleetJob};
use railfdi_recording::parquet::{long_batch, write_table, BogieRecord, ParquetSamples};
use railfdi_sim::Scenario;
use railfdi_track::InputVariant;
use railfdi_vehicle::{Bogie, Corner, DamperId, Fault, FaultSchedule};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railfdi-fleet-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A vehicle's Hotelling calibration of both bogies on 300 s of healthy
/// running.
fn calibration() -> Arc<VehicleCalibration> {
    let healthy = Scenario {
        duration_s: 300.0,
        seed: 42,
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("scenario")
    }
    .simulate()
    .expect("simulated");
    let spec = DetectorSpec::with_default_prefilter(
        DetectorKind::CcfCoefficient,
        DetectorConfig::default(),
    );
    let bogies = Bogie::ALL.map(|bogie| {
        let series = spec.build().expect("detector").run(&healthy[bogie.index()]);
        let cal = Calibration::fit(&series, Rule::Immediate, 0.01).expect("fits");
        let seq = SequentialCalibration::fit(
            &series,
            None,
            &SequentialConfig {
                statistic: Statistic::Hotelling,
                ..SequentialConfig::default()
            },
        )
        .expect("fits");
        DetectorCalibration::new(spec, bogie, cal, None)
            .and_then(|c| c.with_sequential(seq))
            .expect("consistent")
    });
    Arc::new(VehicleCalibration::new(bogies.to_vec()).expect("one detector"))
}

/// A fault: bogie, corner, remaining damping, onset (s).
type Damage = (Bogie, Corner, f64, f64);

/// One vehicle's 60 s run written as a long-form Parquet file; `drop`
/// removes the trailing bogie's samples in [30, 31) s.
fn vehicle(d: &Path, id: &str, seed: u64, faults: &[Damage], drop: bool) -> PathBuf {
    let s = Scenario {
        duration_s: 60.0,
        seed,
        faults: FaultSchedule::new(
            faults
                .iter()
                .map(|&(b, c, r, t)| Fault::new(DamperId::new(b, c), r, t))
                .collect(),
        )
        .expect("faults"),
        ..Scenario::thesis(50.0, InputVariant::Consistent).expect("scenario")
    };
    let frames = s.simulate().expect("simulated");
    let times: Vec<f64> = (0..frames[0].len()).map(|k| k as f64 / 1000.0).collect();
    let keep: Vec<usize> = (0..times.len())
        .filter(|&k| !(drop && (30.0..31.0).contains(&times[k])))
        .collect();
    let t2: Vec<f64> = keep.iter().map(|&k| times[k]).collect();
    let f2: Vec<_> = keep.iter().map(|&k| frames[1][k]).collect();
    let batch = long_batch(
        id,
        &[
            BogieRecord {
                bogie: Bogie::Leading,
                time_s: &times,
                frames: &frames[0],
            },
            BogieRecord {
                bogie: Bogie::Trailing,
                time_s: &t2,
                frames: &f2,
            },
        ],
    )
    .expect("a batch");
    let path = d.join(format!("{id}.parquet"));
    write_table(&path, &batch).expect("written");
    path
}

/// `(kind, time, statistic)` of each event but rejected samples.
type Key = (String, f64, Option<f64>);

fn alone(path: &Path, bogie: Bogie, cal: &DetectorCalibration) -> Vec<Key> {
    let mut samples = ParquetSamples::open(path, bogie).expect("opens");
    let mut run = Pipeline::new(cal).expect("pipeline");
    let mut out = Vec::new();
    let mut events = Vec::new();
    while let Some(s) = samples.next_sample().expect("a sample") {
        events.clear();
        run.push(s.time_s, &s.frame, &mut events).expect("pushed");
        for e in &events {
            let key = match e {
                Event::Alarm(a) => (e.kind().to_string(), a.time_s, Some(a.statistic)),
                Event::Cleared { time_s, statistic } => {
                    (e.kind().to_string(), *time_s, Some(*statistic))
                }
                Event::Dropout { gap } => (e.kind().to_string(), gap.to_s, None),
                Event::SpeedOutOfRange { time_s, .. }
                | Event::SpeedInRange { time_s, .. }
                | Event::Transient { time_s, .. }
                | Event::Estimate { time_s, .. } => (e.kind().to_string(), *time_s, None),
                Event::Rejected { .. } => continue,
            };
            out.push(key);
        }
    }
    out
}

#[test]
fn the_fleet_job_gives_each_bogie_the_events_of_its_file_alone() {
    small_fleet_on(Engine::Embedded, "small");
}

/// The same plan on Ballista's standalone scheduler and executor. Its
/// build takes long (the `ballista` feature), so it runs on request:
/// `cargo test -p railfdi-fleet --features ballista --test fleet -- --ignored`.
#[cfg(feature = "ballista")]
#[test]
#[ignore = "needs the ballista feature's long build; run with --features ballista -- --ignored"]
fn ballista_standalone_gives_each_bogie_the_events_of_its_file_alone() {
    small_fleet_on(Engine::BallistaStandalone, "ballista");
}

#[cfg(not(feature = "ballista"))]
#[test]
fn ballista_without_its_feature_is_refused_by_name() {
    let mut c: Calibrations = HashMap::new();
    c.insert("V01".into(), calibration());
    let d = dir("no-ballista");
    let file = vehicle(&d, "V01", 7, &[], false);
    for engine in ["ballista-standalone", "df://localhost:50050"] {
        let engine: Engine = engine.parse().expect("an engine");
        assert!(!engine.is_available());
        let err = run(&FleetJob {
            recordings: vec![file.clone()],
            calibrations: Arc::new(c.clone()),
            partitions: 1,
            engine: engine.clone(),
        })
        .expect_err("refused");
        assert_eq!(
            err.to_string(),
            format!("query engine: `{engine}` needs railfdi built with the `ballista` feature")
        );
    }
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn engines_are_named_as_the_command_line_gives_them() {
    assert_eq!(
        "embedded".parse::<Engine>().expect("parses"),
        Engine::Embedded
    );
    assert_eq!(
        " ballista-standalone ".parse::<Engine>().expect("parses"),
        Engine::BallistaStandalone
    );
    let remote: Engine = "df://scheduler:50050".parse().expect("parses");
    assert_eq!(
        remote,
        Engine::BallistaRemote {
            scheduler_url: "df://scheduler:50050".into()
        }
    );
    assert_eq!(remote.to_string(), "df://scheduler:50050");
    for bad in ["", "ballista", "df://", "http://scheduler:50050"] {
        let err = bad.parse::<Engine>().expect_err("refused");
        assert!(
            err.to_string()
                .contains("expected embedded, ballista-standalone"),
            "{err}"
        );
    }
    assert!(Engine::Embedded.is_available());
}

fn small_fleet_on(engine: Engine, name: &str) {
    let d = dir(name);
    let cal = calibration();
    let front = (Bogie::Leading, Corner::FrontLeft, 0.5, 20.0);
    let rear = (Bogie::Trailing, Corner::RearRight, 0.25, 10.0);
    let fleet: Vec<(&str, u64, Vec<Damage>, bool)> = vec![
        ("V01", 101, vec![], false),
        ("V02", 102, vec![front], false),
        ("V03", 103, vec![rear], false),
        ("V04", 104, vec![], true),
        ("V05", 105, vec![front, rear], false),
    ];
    let mut calibrations: Calibrations = HashMap::new();
    let mut files = Vec::new();
    for (id, seed, faults, drop) in &fleet {
        files.push(vehicle(&d, id, *seed, faults, *drop));
        calibrations.insert(id.to_string(), cal.clone());
    }
    let calibrations = Arc::new(calibrations);
    let job = FleetJob {
        recordings: find_recordings(d.to_str().expect("utf-8")).expect("found"),
        calibrations: calibrations.clone(),
        partitions: 2,
        engine,
    };
    assert_eq!(job.recordings, files);
    // the engine's own plan: Ballista's stages, or DataFusion's operators
    let plan = explain(&job).expect("a plan");
    let operator = match job.engine {
        Engine::Embedded => "WindowAggExec",
        _ => "DistributedQueryExec",
    };
    assert!(plan.contains(operator), "{plan}");
    let report = run(&job).expect("the job runs");
    assert_eq!(report.summaries.len(), 10);
    for ((id, ..), path) in fleet.iter().zip(&files) {
        for bogie in Bogie::ALL {
            let expected = alone(path, bogie, cal.bogie(bogie).expect("calibrated"));
            let got: Vec<Key> = report
                .events
                .iter()
                .filter(|e| e.vehicle_id == *id && e.bogie == bogie.number() as i64)
                .filter(|e| e.kind != "rejected" && e.kind != "finding")
                .map(|e| (e.kind.clone(), e.time_s, e.statistic))
                .collect();
            assert_eq!(got, expected, "{id} bogie {bogie}");
            let summary = report
                .summaries
                .iter()
                .find(|s| s.vehicle_id == *id && s.bogie == bogie.number() as i64)
                .expect("a summary");
            let alarms = expected.iter().filter(|k| k.0 == "alarm").count();
            assert_eq!(summary.alarms as usize, alarms, "{id} bogie {bogie}");
        }
    }
    let alarmed: Vec<(String, i64)> = report
        .summaries
        .iter()
        .filter(|s| s.alarms > 0)
        .map(|s| (s.vehicle_id.clone(), s.bogie))
        .collect();
    assert_eq!(
        alarmed,
        vec![
            ("V02".to_string(), 1),
            ("V03".to_string(), 2),
            ("V05".to_string(), 1),
            ("V05".to_string(), 2)
        ],
        "{:?}",
        report.summaries
    );
    // one finding per vehicle, the monitor's: the bogie that alarmed, or
    // (0) none or both
    let findings: Vec<(String, i64, bool)> = report
        .findings()
        .map(|f| (f.vehicle_id.clone(), f.bogie, f.onset_s.is_some()))
        .collect();
    assert_eq!(
        findings,
        [
            ("V01", 0, false),
            ("V02", 1, true),
            ("V03", 2, true),
            ("V04", 0, false),
            ("V05", 0, true)
        ]
        .map(|(v, b, a)| (v.to_string(), b, a))
        .to_vec()
    );
    let both = report
        .findings()
        .find(|f| f.vehicle_id == "V05")
        .expect("V05");
    assert!(
        both.detail
            .as_deref()
            .is_some_and(|d| d.contains("no single damper fits")),
        "{both:?}"
    );
    for s in report.summaries.iter().filter(|s| s.vehicle_id == "V05") {
        assert_eq!(
            s.verdict(),
            "inspect (both bogies alarmed: no single damper fits)"
        );
    }
    let v04 = report
        .events
        .iter()
        .find(|e| e.vehicle_id == "V04" && e.kind == "dropout")
        .expect("the dropout is reported");
    assert_eq!(v04.bogie, 2);
    assert!((v04.time_s - 31.0).abs() < 1e-9, "{v04:?}");
    // the tables as written
    let events = d.join("out-events.csv");
    report.events_table().write(&events).expect("written");
    let text = std::fs::read_to_string(&events).expect("read");
    assert!(
        text.starts_with("vehicle_id,bogie,event,time_s,statistic,threshold"),
        "{text}"
    );
    let summary = d.join("out-summary.parquet");
    report.summary_table().write(&summary).expect("written");
    // read back as the Parquet reader sees it: one row per bogie
    let schema = railfdi_recording::parquet::file_schema(&summary).expect("a Parquet file");
    assert_eq!(schema.field(0).name(), "vehicle_id");
    assert_eq!(schema.fields().len(), 12);
    std::fs::remove_dir_all(&d).expect("cleaned");
}

fn write_batch(path: &Path, columns: Vec<(&str, ArrayRef)>) {
    let fields: Vec<Field> = columns
        .iter()
        .map(|(n, a)| Field::new(*n, a.data_type().clone(), false))
        .collect();
    let batch = RecordBatch::try_new(
        Arc::new(Schema::new(fields)),
        columns.into_iter().map(|(_, a)| a).collect(),
    )
    .expect("a batch");
    write_table(path, &batch).expect("written");
}

#[test]
fn bad_files_and_missing_calibrations_are_named() {
    let d = dir("bad");
    let leading = Arc::new(calibration().restricted(Bogie::Leading).expect("leading"));
    let n = 3000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / 1000.0).collect();
    let x: ArrayRef = Arc::new(Float64Array::from(vec![0.1; n]));
    let v: ArrayRef = Arc::new(StringArray::from(vec!["V9"; n]));
    let b: ArrayRef = Arc::new(datafusion::arrow::array::Int32Array::from(vec![1; n]));
    // no `roll`
    let missing = d.join("missing.parquet");
    write_batch(
        &missing,
        vec![
            ("vehicle_id", v.clone()),
            ("bogie", b.clone()),
            ("time_s", Arc::new(Float64Array::from(t.clone()))),
            ("speed_mps", x.clone()),
            ("bounce", x.clone()),
            ("pitch", x.clone()),
        ],
    );
    // `time_s` as text
    let text_time = d.join("text.parquet");
    let ts: Vec<String> = t.iter().map(|x| x.to_string()).collect();
    write_batch(
        &text_time,
        vec![
            ("vehicle_id", v.clone()),
            ("bogie", b.clone()),
            ("time_s", Arc::new(StringArray::from(ts))),
            ("speed_mps", x.clone()),
            ("bounce", x.clone()),
            ("pitch", x.clone()),
            ("roll", x.clone()),
        ],
    );
    let good = d.join("good.parquet");
    write_batch(
        &good,
        vec![
            ("vehicle_id", v.clone()),
            ("bogie", b.clone()),
            ("time_s", Arc::new(Float64Array::from(t.clone()))),
            ("speed_mps", Arc::new(Float64Array::from(vec![50.0; n]))),
            ("bounce", x.clone()),
            ("pitch", x.clone()),
            ("roll", x.clone()),
        ],
    );
    let not_parquet = d.join("notes.parquet");
    std::fs::write(&not_parquet, "not a parquet file").expect("written");
    let job = |files: Vec<PathBuf>, cal: Calibrations| FleetJob {
        recordings: files,
        calibrations: Arc::new(cal),
        partitions: 1,
        engine: Engine::Embedded,
    };
    let with_v9 = || {
        let mut c: Calibrations = HashMap::new();
        c.insert("V9".into(), leading.clone());
        c
    };
    let err = run(&job(vec![missing.clone()], with_v9())).expect_err("refused");
    assert!(
        matches!(
            err,
            FleetError::Recording(railfdi_recording::RecordingError::MissingColumn { .. })
        ),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("missing.parquet") && msg.contains("no column `roll`"),
        "{msg}"
    );
    let err = run(&job(vec![text_time], with_v9())).expect_err("refused");
    let msg = err.to_string();
    assert!(
        msg.contains("text.parquet: column `time_s` is Utf8; expected Float64 or Float32"),
        "{msg}"
    );
    let err = run(&job(vec![not_parquet], with_v9())).expect_err("refused");
    assert!(err.to_string().contains("notes.parquet"), "{err}");
    let err = run(&job(vec![good.clone()], HashMap::new())).expect_err("refused");
    let msg = err.to_string();
    assert!(
        msg.contains("vehicle `V9`: no calibration in the calibrations table (it has none)"),
        "{msg}"
    );
    // rows of a bogie the vehicle's calibration does not have
    let trailing = d.join("trailing.parquet");
    let b2: ArrayRef = Arc::new(datafusion::arrow::array::Int32Array::from(vec![2; n]));
    write_batch(
        &trailing,
        vec![
            ("vehicle_id", v.clone()),
            ("bogie", b2),
            ("time_s", Arc::new(Float64Array::from(t.clone()))),
            ("speed_mps", Arc::new(Float64Array::from(vec![50.0; n]))),
            ("bounce", x.clone()),
            ("pitch", x.clone()),
            ("roll", x.clone()),
        ],
    );
    let err = run(&job(vec![trailing], with_v9())).expect_err("refused");
    let msg = err.to_string();
    assert!(
        msg.contains("vehicle `V9` bogie 2: the vehicle's calibration has no trailing bogie (it has the leading)"),
        "{msg}"
    );
    assert!(find_recordings(d.join("nothing-*.parquet").to_str().expect("utf-8")).is_err());
    // a flat signal is refused by no one: the job runs and reports no alarm
    let report = run(&job(vec![good], with_v9())).expect("runs");
    assert_eq!(report.summaries.len(), 1);
    assert_eq!(report.findings().count(), 1);
    std::fs::remove_dir_all(&d).expect("cleaned");
}
