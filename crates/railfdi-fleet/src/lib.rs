//! railfdi on a fleet's archive: Parquet recordings and tables, and the
//! detector with its decision inside Apache DataFusion.
//!
//! * [`parquet_io`]: recordings in wide form (as `railfdi simulate` writes
//!   CSV) or long form (`vehicle_id, bogie, time_s, speed_mps, bounce,
//!   pitch, roll`), read a batch at a time; tables written as Parquet or
//!   CSV.
//! * [`udwf`]: `railfdi_events(...) OVER (PARTITION BY vehicle_id, bogie
//!   ORDER BY time_s)`, a user-defined window function that runs each
//!   bogie's calibrated [`Pipeline`](railfdi_detect::pipeline::Pipeline),
//!   the very code `railfdi detect` runs on one file.
//! * [`job`]: the fleet job on an embedded engine: recordings and
//!   calibrations in, every bogie's events and a summary out.
//!
//! The engine plans the scan, the partitioning by vehicle and bogie, the
//! sort by time and the parallel evaluation; the job adds no loop of its
//! own over vehicles.

pub mod error;
pub mod job;
pub mod parquet_io;
pub mod udwf;

pub use error::FleetError;
pub use job::{
    find_recordings, run, BogieSummary, EventRecorder, FleetEvent, FleetJob, FleetReport,
    EVENTS_SQL,
};
pub use udwf::{Calibrations, EventsFunction};
