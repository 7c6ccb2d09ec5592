//! The fleet job: a directory or glob of long-form Parquet recordings and
//! the fleet's calibrations in; every bogie's events and a summary per
//! bogie out, computed by DataFusion.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use datafusion::arrow::array::{
    Array, AsArray, Float64Array, Int64Array, RecordBatch, StringArray, StructArray,
};
use datafusion::arrow::compute::cast;
use datafusion::arrow::datatypes::DataType;
use datafusion::logical_expr::WindowUDF;
use datafusion::prelude::{ParquetReadOptions, SessionConfig, SessionContext};

use railfdi_recording::parquet::{check_long_schema, file_schema};
use railfdi_recording::{BogieSummary, FleetEvent, FleetReport};

use crate::error::FleetError;
use crate::udwf::{Calibrations, EventsFunction};

/// The query the job runs over the `recordings` table: the events of each
/// vehicle, its bogies in order and each in time order, rows without
/// events dropped (each event names its bogie).
pub const EVENTS_SQL: &str = "SELECT CAST(vehicle_id AS VARCHAR) AS vehicle_id, events \
FROM (SELECT vehicle_id, \
railfdi_events(vehicle_id, bogie, time_s, speed_mps, bounce, pitch, roll) \
OVER (PARTITION BY vehicle_id ORDER BY bogie, time_s) AS events FROM recordings) \
WHERE events IS NOT NULL";

/// The recordings `pattern` names: a Parquet file, a directory (its
/// `*.parquet` files), or a glob whose last component has `*` (e.g.
/// `archive/2026-*.parquet`). Sorted by path.
pub fn find_recordings(pattern: &str) -> Result<Vec<PathBuf>, FleetError> {
    let path = Path::new(pattern);
    let io = |source| FleetError::Io {
        path: path.to_path_buf(),
        source,
    };
    // the directory to list and the file-name pattern
    let (dir, name) = if path.is_dir() {
        (path.to_path_buf(), "*.parquet".to_string())
    } else if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    } else {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string();
        if !name.contains('*') {
            return Err(FleetError::NoRecordings {
                pattern: pattern.to_string(),
            });
        }
        let parent = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        (parent.to_path_buf(), name)
    };
    let wanted = |n: &str| wildcard(&name, n);
    let mut files = Vec::new();
    let entries = std::fs::read_dir(&dir).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => FleetError::NoRecordings {
            pattern: format!("{pattern} (no directory {})", dir.display()),
        },
        _ => io(e),
    })?;
    for entry in entries {
        let entry = entry.map_err(io)?;
        let p = entry.path();
        if p.is_file() && p.file_name().and_then(|n| n.to_str()).is_some_and(&wanted) {
            files.push(p);
        }
    }
    files.sort();
    if files.is_empty() {
        return Err(FleetError::NoRecordings {
            pattern: pattern.to_string(),
        });
    }
    Ok(files)
}

/// Whether `name` matches `pattern`, whose `*` match any run of characters.
fn wildcard(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || name.len() < first.len() + last.len() || !name.ends_with(last) {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for part in &parts[1..parts.len() - 1] {
        match rest.find(part) {
            Some(i) => rest = &rest[i + part.len()..],
            None => return false,
        }
    }
    true
}

/// What the job is given.
#[derive(Debug, Clone)]
pub struct FleetJob {
    /// Long-form Parquet recordings ([`find_recordings`]).
    pub recordings: Vec<PathBuf>,
    /// Each vehicle's calibration.
    pub calibrations: Arc<Calibrations>,
    /// Partitions the engine runs in parallel (its threads); at least 1.
    /// A vehicle is one partition's work.
    pub partitions: usize,
    /// Where the query runs.
    pub engine: Engine,
}

/// Where the fleet job's query runs. The plan is the same on each: the
/// scan of the recordings, the partitioning by vehicle, the sort by bogie
/// and time and `railfdi_events` over each partition.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum Engine {
    /// DataFusion inside this process (the default).
    #[default]
    Embedded,
    /// Apache Ballista's standalone mode: a scheduler and an executor
    /// started inside this process, the query planned into stages and run
    /// as a distributed job would be. Needs the `ballista` feature.
    BallistaStandalone,
    /// A running Ballista cluster, given by its scheduler's address
    /// (`df://host:port`, port 50050 by default). Its executors must
    /// register `railfdi_events` with the same calibrations and read the
    /// recordings at the same paths (see the crate docs). Needs the
    /// `ballista` feature.
    BallistaRemote {
        /// The scheduler's address.
        scheduler_url: String,
    },
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Engine::Embedded => f.write_str("embedded"),
            Engine::BallistaStandalone => f.write_str("ballista-standalone"),
            Engine::BallistaRemote { scheduler_url } => f.write_str(scheduler_url),
        }
    }
}

impl std::str::FromStr for Engine {
    type Err = FleetError;

    /// `embedded`, `ballista-standalone` or a scheduler's `df://host:port`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "embedded" => Ok(Engine::Embedded),
            "ballista-standalone" => Ok(Engine::BallistaStandalone),
            url if url.starts_with("df://") && url.len() > "df://".len() => {
                Ok(Engine::BallistaRemote {
                    scheduler_url: url.to_string(),
                })
            }
            other => Err(FleetError::Engine(format!(
                "unknown engine `{other}`; expected embedded, ballista-standalone or a Ballista scheduler's df://host:port"
            ))),
        }
    }
}

impl Engine {
    /// Whether this build can run on it (Ballista needs the `ballista`
    /// feature of this crate).
    pub fn is_available(&self) -> bool {
        matches!(self, Engine::Embedded) || cfg!(feature = "ballista")
    }
}

/// Runs the job on an embedded DataFusion engine.
pub fn run(job: &FleetJob) -> Result<FleetReport, FleetError> {
    for path in &job.recordings {
        check_long_schema(path, &*file_schema(path)?)?;
    }
    runtime(job)?.block_on(run_async(job))
}

/// As [`run`], inside the caller's async runtime.
pub async fn run_async(job: &FleetJob) -> Result<FleetReport, FleetError> {
    let ctx = session(job).await?;
    let batches = events_query(&ctx, job).await?.collect().await?;
    let mut report = FleetReport::default();
    for batch in &batches {
        collect(batch, &mut report)?;
    }
    report.events.sort_by(|a, b| {
        (&a.vehicle_id, a.bogie)
            .cmp(&(&b.vehicle_id, b.bogie))
            .then(a.time_s.total_cmp(&b.time_s))
    });
    report
        .summaries
        .sort_by(|a, b| (&a.vehicle_id, a.bogie).cmp(&(&b.vehicle_id, b.bogie)));
    Ok(report)
}

/// The physical plan the job's engine runs, as text (e.g. Ballista's
/// `DistributedQueryExec`, or DataFusion's scan, repartition, sort and
/// window operators).
pub fn explain(job: &FleetJob) -> Result<String, FleetError> {
    runtime(job)?.block_on(async {
        let ctx = session(job).await?;
        let plan = events_query(&ctx, job)
            .await?
            .create_physical_plan()
            .await?;
        let text = datafusion::physical_plan::displayable(plan.as_ref())
            .indent(false)
            .to_string();
        Ok(text)
    })
}

/// The job's async runtime: a thread per partition.
fn runtime(job: &FleetJob) -> Result<tokio::runtime::Runtime, FleetError> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(job.partitions.max(1))
        // Ballista's scheduler and executor need the clock and sockets
        .enable_all()
        .build()
        .map_err(|source| FleetError::Io {
            path: PathBuf::from("(engine runtime)"),
            source,
        })
}

/// [`EVENTS_SQL`] over the job's recordings, registered as `recordings`.
async fn events_query(
    ctx: &SessionContext,
    job: &FleetJob,
) -> Result<datafusion::dataframe::DataFrame, FleetError> {
    let paths: Vec<String> = job
        .recordings
        .iter()
        .map(|p| {
            std::path::absolute(p)
                .unwrap_or_else(|_| p.clone())
                .display()
                .to_string()
        })
        .collect();
    let frame = ctx
        .read_parquet(paths, ParquetReadOptions::default())
        .await?;
    ctx.register_table("recordings", frame.into_view())?;
    Ok(ctx.sql(EVENTS_SQL).await?)
}

/// The job's session on its engine, `railfdi_events` registered with the
/// job's calibrations.
async fn session(job: &FleetJob) -> Result<SessionContext, FleetError> {
    let config = SessionConfig::new().with_target_partitions(job.partitions.max(1));
    let events = WindowUDF::from(EventsFunction::new(job.calibrations.clone()));
    match &job.engine {
        Engine::Embedded => {
            let ctx = SessionContext::new_with_config(config);
            ctx.register_udwf(events);
            Ok(ctx)
        }
        #[cfg(feature = "ballista")]
        remote => {
            use ballista::prelude::SessionContextExt;
            // the scheduler and the standalone executor take their
            // function registry from this state
            let local = SessionContext::new_with_config(config);
            local.register_udwf(events.clone());
            let state = local.state();
            let ctx = match remote {
                Engine::BallistaRemote { scheduler_url } => {
                    SessionContext::remote_with_state(scheduler_url, state).await
                }
                _ => SessionContext::standalone_with_state(state).await,
            }
            .map_err(|e| engine(format!("Ballista ({}): {e}", job.engine)))?;
            // the client's state gets Ballista's own function lists; the
            // plan is made here, so it needs the function too
            ctx.register_udwf(events);
            Ok(ctx)
        }
        #[cfg(not(feature = "ballista"))]
        other => Err(engine(format!(
            "`{other}` needs railfdi built with the `ballista` feature"
        ))),
    }
}

fn engine(e: impl std::fmt::Display) -> FleetError {
    FleetError::Engine(e.to_string())
}

/// Unpacks one result batch into events and summaries.
fn collect(batch: &RecordBatch, report: &mut FleetReport) -> Result<(), FleetError> {
    let column = |name: &str| {
        batch
            .column_by_name(name)
            .ok_or_else(|| engine(format!("the result has no column `{name}`")))
    };
    let vehicles = cast(column("vehicle_id")?, &DataType::Utf8).map_err(engine)?;
    let vehicles: &StringArray = vehicles.as_string();
    let lists = column("events")?.as_list::<i32>();
    for r in 0..batch.num_rows() {
        if lists.is_null(r) {
            continue;
        }
        let items = lists.value(r);
        let items: &StructArray = items.as_struct();
        let f = |name: &str| -> Result<&Float64Array, FleetError> {
            items
                .column_by_name(name)
                .map(|c| c.as_primitive())
                .ok_or_else(|| engine(format!("an event without `{name}`")))
        };
        let s = |name: &str| -> Result<&StringArray, FleetError> {
            items
                .column_by_name(name)
                .map(|c| c.as_string())
                .ok_or_else(|| engine(format!("an event without `{name}`")))
        };
        let i = |name: &str| -> Result<&Int64Array, FleetError> {
            items
                .column_by_name(name)
                .map(|c| c.as_primitive())
                .ok_or_else(|| engine(format!("an event without `{name}`")))
        };
        let opt_f = |a: &Float64Array, k: usize| (!a.is_null(k)).then(|| a.value(k));
        let opt_s = |a: &StringArray, k: usize| (!a.is_null(k)).then(|| a.value(k).to_string());
        let opt_i = |a: &Int64Array, k: usize| (!a.is_null(k)).then(|| a.value(k));
        let (kind, time_s, damper, remaining, detail) = (
            s("kind")?,
            f("time_s")?,
            s("damper")?,
            f("remaining")?,
            s("detail")?,
        );
        let bogies = i("bogie")?;
        for k in 0..items.len() {
            let vehicle_id = vehicles.value(r).to_string();
            let bogie = bogies.value(k);
            if kind.value(k) == "summary" {
                report.summaries.push(BogieSummary {
                    vehicle_id,
                    bogie,
                    samples: opt_i(i("samples")?, k).unwrap_or(0),
                    rows: opt_i(i("rows")?, k).unwrap_or(0),
                    hours: opt_f(f("hours")?, k).unwrap_or(0.0),
                    alarms: opt_i(i("alarms")?, k).unwrap_or(0),
                    first_alarm_s: opt_f(f("first_alarm_s")?, k),
                    dropouts: opt_i(i("dropouts")?, k).unwrap_or(0),
                    rejected: opt_i(i("rejected")?, k).unwrap_or(0),
                    damper: opt_s(damper, k),
                    remaining: opt_f(remaining, k),
                    detail: opt_s(detail, k),
                });
            } else {
                report.events.push(FleetEvent {
                    vehicle_id,
                    bogie,
                    kind: kind.value(k).to_string(),
                    time_s: time_s.value(k),
                    statistic: opt_f(f("statistic")?, k),
                    threshold: opt_f(f("threshold")?, k),
                    speed_mps: opt_f(f("speed_mps")?, k),
                    indicator: opt_s(s("indicator")?, k),
                    onset_s: opt_f(f("onset_s")?, k),
                    damper: opt_s(damper, k),
                    remaining: opt_f(remaining, k),
                    detail: opt_s(detail, k),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::wildcard;

    #[test]
    fn wildcards_match_runs_of_characters() {
        assert!(wildcard("*.parquet", "a.parquet"));
        assert!(wildcard("2026-*-v*.parquet", "2026-12-v17.parquet"));
        assert!(!wildcard("2026-*-v*.parquet", "2025-12-v17.parquet"));
        assert!(!wildcard("a*a", "a"));
        assert!(wildcard("a*a", "aa"));
        assert!(!wildcard("*.parquet", "a.csv"));
    }
}
