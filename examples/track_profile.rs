//! A random rail profile as the vehicle's leading wheelset sees it.
//!
//! `cargo run --example track_profile -- --spectrum fra4 --speed 50 --seconds 2 --seed 1`
//! prints CSV at 1 kHz with header `time_s,distance_m,left_m,right_m`:
//! time, distance travelled by the leading wheelset, and the left and right
//! rail elevation under it. `--list` prints each spectrum name with its
//! formula, constants and units. `--generator thesis|shaping|spectral`
//! picks the generator (default: `thesis` for the thesis spectrum, which
//! then is the thesis's 80 Hz scheme at the given speed; `spectral`
//! otherwise).

use std::io::{BufWriter, Write};
use std::process::ExitCode;

use clap::Parser;
use railfdi::track::psd::SPECTRUM_NAMES;
use railfdi::track::{
    Generator, InputVariant, ProfileConfig, SpeedProfile, TrackInput, TrackSpectrum,
};
use railfdi::vehicle::{Bogie, CheckedParams, Corner, DamperId};

#[derive(Debug, Parser)]
#[command(about = "Print a random rail profile under the leading wheelset as CSV")]
struct Args {
    /// Spectrum name (see --list).
    #[arg(long, default_value = "thesis")]
    spectrum: String,
    /// Constant speed, m/s.
    #[arg(long, default_value_t = 50.0)]
    speed: f64,
    /// Duration, s.
    #[arg(long, default_value_t = 2.0)]
    seconds: f64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Generator: thesis, shaping or spectral.
    #[arg(long)]
    generator: Option<String>,
    /// List the spectra and exit.
    #[arg(long)]
    list: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let mut out = BufWriter::new(std::io::stdout().lock());
    if args.list {
        for name in SPECTRUM_NAMES {
            let s = TrackSpectrum::from_name(name).ok_or("built-in name")?;
            writeln!(out, "{name}: {}", s.describe())?;
        }
        return Ok(());
    }
    let spectrum = TrackSpectrum::from_name(&args.spectrum).ok_or_else(|| {
        format!(
            "unknown spectrum `{}`; one of {}",
            args.spectrum,
            SPECTRUM_NAMES.join(", ")
        )
    })?;
    let generator = match args.generator.as_deref() {
        None if args.spectrum == "thesis" => Generator::Thesis,
        None => Generator::Spectral,
        Some(name) => Generator::ALL
            .into_iter()
            .find(|g| g.name() == name)
            .ok_or_else(|| {
                format!("unknown generator `{name}`; one of thesis, shaping, spectral")
            })?,
    };
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        return Err(format!("--seconds must be > 0, got {}", args.seconds).into());
    }
    let fs = 1000.0;
    let profile = if generator == Generator::Thesis && args.spectrum == "thesis" {
        ProfileConfig::thesis(args.speed, fs)?
    } else {
        ProfileConfig::new(spectrum, generator)
    };
    let track = TrackInput {
        profile: ProfileConfig {
            seed: args.seed,
            ..profile
        },
        speed: SpeedProfile::Constant {
            speed_mps: args.speed,
        },
        sample_rate_hz: fs,
        variant: InputVariant::Consistent,
    };
    let samples = (args.seconds * fs).round() as usize;
    let run = track.generate(&CheckedParams::default(), samples)?;
    let fl = DamperId::new(Bogie::Leading, Corner::FrontLeft).index();
    let fr = DamperId::new(Bogie::Leading, Corner::FrontRight).index();
    writeln!(out, "time_s,distance_m,left_m,right_m")?;
    for (n, w) in run.inputs.iter().enumerate() {
        writeln!(
            out,
            "{:.3},{:.4},{:.6e},{:.6e}",
            n as f64 / fs,
            run.distance_m[n],
            w.displacement_m[fl],
            w.displacement_m[fr]
        )?;
    }
    Ok(())
}
