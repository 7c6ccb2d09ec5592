//! Which modes does the thesis vehicle have, and does our model match
//! thesis Table 2.2?
//!
//! `cargo run --example modes` prints the modal table beside Table 2.2 with
//! the differences, and fails if a mode is further from the table than its
//! two decimals allow (half a per cent, 0.01 damping ratio); `cargo run
//! --example modes -- --csv` prints
//! `mode,frequency_hz,damping_ratio` and one line per mode.

use std::process::ExitCode;

use railfdi::vehicle::modal::THESIS_TABLE_2_2;
use railfdi::vehicle::{VehicleModel, VehicleParams};

fn main() -> ExitCode {
    let csv = match std::env::args().nth(1).as_deref() {
        None => false,
        Some("--csv") => true,
        Some(other) => {
            eprintln!("unknown argument `{other}`; usage: modes [--csv]");
            return ExitCode::from(2);
        }
    };
    match run(csv) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(csv: bool) -> Result<(), Box<dyn std::error::Error>> {
    let model = VehicleModel::new(VehicleParams::default())?;
    let analysis = model.modes()?;
    if csv {
        println!("mode,frequency_hz,damping_ratio");
        for m in &analysis.modes {
            let name = m.label.map_or("unlabelled", |l| l.name());
            println!("{name},{:.6},{:.6}", m.frequency_hz, m.damping_ratio);
        }
        return Ok(());
    }
    println!(
        "{:24} {:>9} {:>9} {:>8} | {:>7} {:>7} {:>7}",
        "mode", "f (Hz)", "thesis", "diff %", "zeta", "thesis", "diff"
    );
    // Table 2.2 prints two decimals: a mode further from it than half a
    // per cent in frequency or 0.01 in damping ratio is a failure
    let mut off = Vec::new();
    for (label, f_thesis, z_thesis) in THESIS_TABLE_2_2 {
        match analysis.mode(label) {
            Some(m) => {
                if (m.frequency_hz - f_thesis).abs() > 0.005 * f_thesis
                    || (m.damping_ratio - z_thesis).abs() > 0.01
                {
                    off.push(label.name());
                }
                println!(
                    "{:24} {:9.3} {:9.2} {:+8.2} | {:7.3} {:7.2} {:+7.3}",
                    label.name(),
                    m.frequency_hz,
                    f_thesis,
                    100.0 * (m.frequency_hz - f_thesis) / f_thesis,
                    m.damping_ratio,
                    z_thesis,
                    m.damping_ratio - z_thesis
                )
            }
            None => {
                off.push(label.name());
                println!("{:24} not found", label.name())
            }
        }
    }
    let fastest = analysis.real_poles.first().copied().unwrap_or(f64::NAN);
    println!(
        "\n{} real poles; fastest {:.0} 1/s (air-spring mid-point masses)",
        analysis.real_poles.len(),
        fastest
    );
    if !off.is_empty() {
        return Err(format!("modes away from Table 2.2: {}", off.join(", ")).into());
    }
    Ok(())
}
