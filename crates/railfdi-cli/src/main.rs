//! The `railfdi` command line.
//!
//! * `railfdi evaluate`: what `calibrate` and `detect` give, on simulated vehicles.
//! * `railfdi compare --out DIR`: detectors and decisions side by side, as they ship.
//! * `railfdi reproduce --out DIR`: the thesis's tables and figures beside ours.
//! * `railfdi simulate --config scenario.toml --out run.csv`: a scenario to a recording.
//! * `railfdi calibrate --input healthy.csv --out calibration.toml`: thresholds and fault signatures.
//! * `railfdi detect --input run.csv --calibration calibration.toml`: alarms and isolation.
//! * `railfdi fleet --recordings DIR --calibrations table.csv`: a fleet's Parquet archive on
//!   DataFusion (with the `fleet` feature).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod calibrate_cmd;
mod compare_cmd;
mod decision_args;
mod detect_cmd;
mod evaluate_cmd;
#[cfg(feature = "fleet")]
mod fleet_cmd;
#[cfg(test)]
mod fuzz;
mod input;
mod profile_file;
mod reproduce_cmd;
mod scenario;
mod simulate_cmd;
mod toml_text;
mod vehicle_file;

#[derive(Debug, Parser)]
#[command(
    name = "railfdi",
    version,
    about = "Railway suspension fault detection and isolation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Score detectors and decisions side by side as they ship, each
    /// calibrated on every simulated vehicle's own healthy recording (the
    /// default first).
    Compare(compare_cmd::Args),
    /// Recompute the thesis's tables and figures beside the thesis's values.
    Reproduce(reproduce_cmd::Args),
    /// Simulate a scenario file to a recording (CSV).
    Simulate(simulate_cmd::Args),
    /// Calibrate a detector on a healthy recording.
    Calibrate(calibrate_cmd::Args),
    /// Run a detector on a recording: alarms and isolation.
    Detect(detect_cmd::Args),
    /// Score what `calibrate` and `detect` give on simulated vehicles,
    /// each calibrated on its own healthy recording (the main job).
    Evaluate(evaluate_cmd::Args),
    /// Run every vehicle of a fleet's Parquet archive on DataFusion.
    #[cfg(feature = "fleet")]
    Fleet(fleet_cmd::Args),
}

/// Restores the default action of SIGPIPE, so that `railfdi detect … |
/// head -1` ends quietly when the reader closes, as command-line tools
/// do, instead of panicking in `println!` (the Rust runtime ignores
/// SIGPIPE, turning a closed pipe into a write error).
#[cfg(unix)]
fn quiet_on_closed_pipe() {
    // SAFETY: called once at the start of `main`, before any thread is
    // spawned; setting a signal's disposition to its default has no other
    // precondition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn quiet_on_closed_pipe() {}

fn main() -> ExitCode {
    quiet_on_closed_pipe();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Compare(a) => compare_cmd::run(a),
        Command::Reproduce(a) => reproduce_cmd::run(a),
        Command::Simulate(a) => simulate_cmd::run(a),
        Command::Calibrate(a) => calibrate_cmd::run(a),
        Command::Detect(a) => detect_cmd::run(a),
        Command::Evaluate(a) => evaluate_cmd::run(a),
        #[cfg(feature = "fleet")]
        Command::Fleet(a) => fleet_cmd::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
