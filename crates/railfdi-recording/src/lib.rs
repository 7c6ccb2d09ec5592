//! Sensor-box recordings and the tables a run writes, in CSV and (feature
//! `parquet`) Parquet, with no query engine: what `railfdi detect`, `calibrate` and `simulate`
//! read and write, and what the fleet job shares with them.
//!
//! * [`samples`]: a recording of one bogie (CSV, or Parquet in wide or
//!   long form, or CSV on standard input), read one sample at a time so
//!   memory does not grow with its length; its sample rate inferred from
//!   its first rows; each sample placed on the frame grid by a
//!   [`Timeline`](railfdi_core::timeline::Timeline) (jitter accepted,
//!   dropouts reported as gaps, nothing after them lost).
//! * [`csv`]: numeric columns of a CSV file by header name.
//! * `parquet` (feature `parquet`, on by default): the wide form
//!   (`time_s, speed_mps, bounce, pitch, roll` and `bounce2, pitch2,
//!   roll2`) and the long form (`vehicle_id, bogie, time_s, …`) read a
//!   batch at a time, and Arrow batches written as Parquet. Without the
//!   feature a `.parquet` file is refused by name
//!   ([`RecordingError::ParquetNotBuilt`]) and nothing of Arrow is built.
//! * [`table`]: tables of text, integer and number columns written as CSV
//!   (or Parquet), and rows of numbers streamed to a table.
//! * [`tables`]: the events and per-bogie summaries of a run.
//!
//! Every problem is a [`RecordingError`] that names the input and, where
//! there is one, the line or row and the column.
//!
//! ```
//! use railfdi_core::Bogie;
//! use railfdi_recording::samples::{each_frame, Samples};
//! let mut text = String::from("time_s,speed_mps,bounce,pitch,roll\n");
//! for t_ms in [0, 1, 2, 3, 5] {
//!     text.push_str(&format!("{},50,0.1,0.0,0.0\n", t_ms as f64 / 1000.0));
//! }
//! let samples = Samples::new(text.as_bytes(), "run.csv", Bogie::Leading)?;
//! assert_eq!(samples.sample_rate_hz(), 1000.0);
//! let mut gaps = Vec::new();
//! let frames = each_frame(samples, |i, _frame, gap| {
//!     if let Some(g) = gap {
//!         gaps.push((i, g.missing));
//!     }
//!     Ok::<(), railfdi_recording::RecordingError>(())
//! })?;
//! assert_eq!((frames, gaps), (5, vec![(4, 1)])); // 4 ms is missing
//! # Ok::<(), railfdi_recording::RecordingError>(())
//! ```

pub mod csv;
mod error;
pub mod forms;
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod samples;
pub mod table;
pub mod tables;

pub use error::RecordingError;
pub use tables::{BogieSummary, EventRecorder, FleetEvent, FleetReport};
