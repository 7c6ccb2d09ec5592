//! Reproduction of the thesis's results and evaluation of the detectors.
//!
//! * [`thesis`]: the thesis's printed values (Tables 4.1, 4.2, 5.1-5.4).
//! * [`reproduce`]: the same tables recomputed on our vehicle, with
//!   standard errors.
//! * [`report`]: CSV, Markdown and SVG output of a reproduction.
//! * [`shipped`]: what a user gets: the library's calibrator and monitor
//!   on simulated vehicles, fresh recordings monitored from a cold start.
//!   [`shipped::run_variants`] scores several detectors and decisions on
//!   the same vehicles and recordings.
//! * [`condition`]: an operating condition and the scenario run in it.
//! * [`tracks`]: the evaluation's track families, in the catalogue and
//!   outside.
//! * [`compare`]: the report of several variants side by side, what
//!   `railfdi compare` writes.
//! * [`plot`]: SVG line charts.

pub mod compare;
pub mod condition;
mod error;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod shipped;
pub mod thesis;
pub mod tracks;

pub use error::EvalError;
