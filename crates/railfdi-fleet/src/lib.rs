//! railfdi on a fleet's archive: Parquet recordings and tables, and the
//! detector with its decision inside Apache DataFusion.
//!
//! * Recordings (long form: `vehicle_id, bogie, time_s, speed_mps,
//!   bounce, pitch, roll`) and the event and summary tables are
//!   `railfdi-recording`'s, which `railfdi detect` reads and writes too;
//!   [`FleetEvent`], [`BogieSummary`] and [`FleetReport`] are re-exported.
//! * [`udwf`]: `railfdi_events(...) OVER (PARTITION BY vehicle_id ORDER
//!   BY bogie, time_s)`, a user-defined window function that runs each
//!   vehicle's calibrated [`Monitor`](railfdi_detect::Monitor), the very
//!   code `railfdi detect` runs on one file: every bogie's pipeline and the
//!   vehicle's finding among all its dampers.
//! * [`job`]: the fleet job on an embedded engine: recordings and one
//!   calibration per vehicle in, every bogie's events and summary and each
//!   vehicle's finding out.
//!
//! The engine plans the scan, the partitioning by vehicle, the sort by
//! bogie and time and the parallel evaluation; the job adds no loop of its
//! own over vehicles.
//!
//! # Scale-out on Apache Ballista
//!
//! With the `ballista` feature the same query runs on Apache Ballista
//! 55.0.0 (built against the DataFusion 55 family this workspace locks,
//! 55.2.0): [`Engine::BallistaStandalone`] starts a scheduler and an
//! executor inside the process and runs the job as stages of a distributed
//! plan (tested against the embedded engine: `cargo test -p railfdi-fleet
//! --features ballista --test fleet -- --ignored`).
//! [`Engine::BallistaRemote`] sends it to a running cluster's scheduler
//! (`df://host:50050`). The plan names `railfdi_events`, so the cluster's
//! processes must know it with the same calibrations, and each executor
//! must read the recordings at the paths the job gives (a shared file
//! system, or the same directory on every machine):
//!
//! * the scheduler: a binary of your own around
//!   `ballista_scheduler`, whose `SchedulerConfig` gets
//!   `with_override_session_builder` returning a session state with
//!   `WindowUDF::from(EventsFunction::new(calibrations))` registered;
//! * each executor: `ballista_executor::executor_process::start_executor_process`
//!   with `ExecutorProcessConfig::override_function_registry` set to a
//!   `BallistaFunctionRegistry` holding the same function;
//! * the job: `railfdi fleet --engine df://scheduler:50050 ...` (a CLI built
//!   with `--features ballista`), or [`FleetJob::engine`].

pub mod error;
pub mod job;
pub mod udwf;

pub use error::FleetError;
pub use job::{explain, find_recordings, run, Engine, FleetJob, EVENTS_SQL};
pub use railfdi_recording::{BogieSummary, EventRecorder, FleetEvent, FleetReport};
pub use udwf::{Calibrations, EventsFunction};
