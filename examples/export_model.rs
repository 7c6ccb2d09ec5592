//! How do I check the simulator against another tool?
//!
//! Writes the healthy linear 26-state model and a seeded track input as
//! CSV, for `benches/lsim_baseline.py` (scipy.signal.lsim) to run on:
//!
//! ```text
//! cargo run --release --example export_model -- --out target/lsim --seconds 20
//! ```
//!
//! Files: `A.csv` (26×26), `B.csv` (26×16), `C.csv` (6×26), `D.csv` (6×16)
//! with outputs leading bounce, pitch, roll, trailing bounce, pitch, roll;
//! `input.csv` with `time_s` and the 16 inputs (displacement then velocity
//! at the 8 contacts); `output.csv`, this crate's own simulation of the same
//! input, for comparison. Input: white-velocity track, 50 m/s, 1 kHz, seed 7.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use railfdi::vehicle::excitation::WhiteVelocityTrack;
use railfdi::vehicle::{Output, SimConfig, Simulator, VehicleModel, VehicleParams};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn matrix_csv(rows: usize, cols: usize, at: impl Fn(usize, usize) -> f64) -> String {
    let mut s = String::new();
    for i in 0..rows {
        let row: Vec<String> = (0..cols).map(|j| format!("{:e}", at(i, j))).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut out = PathBuf::from("target/lsim");
    let mut seconds = 20.0_f64;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = PathBuf::from(args.next().ok_or("--out needs a directory")?),
            "--seconds" => seconds = args.next().ok_or("--seconds needs a value")?.parse()?,
            other => return Err(format!("unknown argument `{other}`").into()),
        }
    }
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(format!("--seconds must be > 0, got {seconds}").into());
    }
    std::fs::create_dir_all(&out)?;
    let model = VehicleModel::new(VehicleParams::default())?;
    let ss = model.state_space(&model.healthy_damping());
    let (c, d, _) = model.output_matrices(&ss, &Output::SENSOR_BOXES);
    for (name, m) in [("A", &ss.a), ("B", &ss.b), ("C", &c), ("D", &d)] {
        let csv = matrix_csv(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
        std::fs::write(out.join(format!("{name}.csv")), csv)?;
    }
    let n = (seconds * 1000.0).round() as usize;
    let track = WhiteVelocityTrack {
        seed: 7,
        ..WhiteVelocityTrack::default()
    };
    let inputs = track.generate(model.params(), n)?;
    let mut s = String::from("time_s");
    for q in ["z", "v"] {
        for j in 0..8 {
            write!(s, ",{q}{j}")?;
        }
    }
    s.push('\n');
    for (k, w) in inputs.iter().enumerate() {
        write!(s, "{:e}", k as f64 / 1000.0)?;
        for v in w.displacement_m.iter().chain(&w.velocity_mps) {
            write!(s, ",{v:e}")?;
        }
        s.push('\n');
    }
    std::fs::write(out.join("input.csv"), s)?;

    let response = Simulator::new(&model, SimConfig::default())?.run(&inputs)?;
    let mut s = String::from("bounce1,pitch1,roll1,bounce2,pitch2,roll2\n");
    for k in 0..response.len() {
        let [b1, b2] = &response.bogies;
        writeln!(
            s,
            "{:e},{:e},{:e},{:e},{:e},{:e}",
            b1.bounce[k], b1.pitch[k], b1.roll[k], b2.bounce[k], b2.pitch[k], b2.roll[k]
        )?;
    }
    std::fs::write(out.join("output.csv"), s)?;
    println!(
        "wrote model, {n} input samples and our output to {}",
        out.display()
    );
    Ok(())
}
