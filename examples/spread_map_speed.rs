//! Does a spread map carry over to other speeds, and how many spread
//! vehicles and seconds does it need?
//!
//! `cargo run --release --example spread_map_speed -- --vehicles 12 --seconds 20`
//! fits the CCF coefficient's spread map (`SpreadRuns::map`) for the
//! leading bogie on FRA class 4 track at each speed of `--speeds`, from
//! `--vehicles` vehicles (primary springs and dampers within ±5 %) of
//! `--seconds` each, and at 50 m/s. At each speed, 12 other vehicles
//! spread the same way each have a 60 s healthy run (their own healthy
//! mean) and a 60 s run with one leading damper (each corner in turn) at
//! 50 % from the start. Each line: the rms error of the remaining damping
//! read with the nominal vehicle's signatures (65 s runs), with them
//! shifted by the map fitted at that speed, and by the 50 m/s map; the
//! count isolated to the right damper; and how far the two maps' shifts
//! lie apart, rms in noise units. `--bilinear` for the thesis's bilinear
//! dampers. About 10 s per speed on one core. It fails unless the map
//! fitted at each speed names all 12 dampers there and reads the
//! remaining damping better than the nominal signatures.

use std::process::ExitCode;

use clap::Parser;
use railfdi::detect::{
    DetectError, DetectorConfig, DetectorKind, DetectorSpec, Signatures, SpreadMap,
    DEFAULT_SPREAD_RIDGE,
};
use railfdi::sim::{Scenario, SignatureRuns, SimError, SpreadRuns};
use railfdi::track::{Generator, InputVariant, ProfileConfig};
use railfdi::vehicle::{Bogie, Corner, DamperLaw, VehicleParams};

#[derive(Debug, Parser)]
#[command(about = "A spread map at other speeds, and with fewer or shorter spread runs")]
struct Args {
    /// Spread vehicles the maps are fitted on.
    #[arg(long, default_value_t = 12)]
    vehicles: usize,
    /// Length of each spread vehicle's runs, s.
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Speeds to test at, m/s (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "20,35,50,65,80")]
    speeds: Vec<f64>,
    /// Bilinear dampers (the thesis's law) instead of linear ones.
    #[arg(long)]
    bilinear: bool,
}

const LEVELS: [f64; 4] = [0.75, 0.5, 0.25, 0.0];
const REFERENCE_MPS: f64 = 50.0;
const TESTS: u64 = 12;

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn base(v: f64, law: DamperLaw, duration_s: f64, seed: u64) -> Result<Scenario, SimError> {
    Ok(Scenario {
        damper_law: law,
        profile: ProfileConfig::new(
            "fra4".parse().map_err(SimError::Track)?,
            Generator::Spectral,
        ),
        duration_s,
        seed,
        ..Scenario::thesis(v, InputVariant::Consistent)?
    })
}

/// A test vehicle's spring and damper factors, uniform within ±5 %.
fn spread_params(uniform: &mut impl FnMut() -> f64) -> VehicleParams {
    let mut factor = || 1.0 + 0.05 * (2.0 * uniform() - 1.0);
    VehicleParams {
        primary_stiffness_factors: std::array::from_fn(|_| factor()),
        primary_damping_factors: std::array::from_fn(|_| factor()),
        ..VehicleParams::default()
    }
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let law = if args.bilinear {
        DamperLaw::bilinear_thesis()
    } else {
        DamperLaw::Linear
    };
    let spec = DetectorSpec::with_default_prefilter(
        DetectorKind::CcfCoefficient,
        DetectorConfig::default(),
    );
    let make = || spec.build();
    let fit = |v: f64| -> Result<SpreadMap, SimError> {
        SpreadRuns::simulate(
            &base(v, law, args.seconds, 50)?,
            Bogie::Leading,
            &LEVELS,
            0.05,
            args.vehicles,
            11,
        )?
        .map(&make, DEFAULT_SPREAD_RIDGE)
    };
    let reference = fit(REFERENCE_MPS)?;
    for &v in &args.speeds {
        let nominal = SignatureRuns::simulate(&base(v, law, 65.0, 5)?, Bogie::Leading, &LEVELS)?
            .signatures(&make)?;
        let own_map = if v == REFERENCE_MPS {
            reference.clone()
        } else {
            fit(v)?
        };
        // xorshift: the same test vehicles at every speed
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut err, mut right, mut gap) = ([0.0f64; 3], [0usize; 3], 0.0f64);
        for k in 0..TESTS {
            let params = spread_params(&mut uniform);
            let run = |duration_s: f64, seed: u64| -> Result<Scenario, SimError> {
                Ok(Scenario {
                    params: params.clone(),
                    ..base(v, law, duration_s, seed)?
                })
            };
            let [healthy, _] = run(60.0, 900 + k)?.simulate()?;
            let (own_mean, _) = make()?.run(&healthy).mean_between(0.0, f64::INFINITY);
            let corner = Corner::ALL[k as usize % 4];
            let [faulty, _] = run(60.0, 950 + k)?
                .with_fault(Bogie::Leading, corner, 0.5, 0.0)?
                .simulate()?;
            let series = make()?.run(&faulty);
            let by_own = own_map.shift(&nominal, &own_mean)?;
            let by_reference = reference.shift(&nominal, &own_mean)?;
            let scale = nominal.scale();
            let (mut d2, mut count) = (0.0, 0.0);
            for (own, refd) in by_own.points.iter().zip(&by_reference.points) {
                for (po, pr) in own.iter().zip(refd) {
                    for ((a, b), s) in po.iter().zip(pr).zip(scale) {
                        d2 += ((a - b) / s).powi(2);
                        count += 1.0;
                    }
                }
            }
            gap += (d2 / count).sqrt();
            let signatures: [Signatures; 3] = [
                nominal.clone(),
                by_own.apply(&nominal)?,
                by_reference.apply(&nominal)?,
            ];
            for (i, s) in signatures.iter().enumerate() {
                let found = s
                    .isolate_after(&series, 0.0)?
                    .ok_or(DetectError::Indicators {
                        what: "the faulty run gave no indicator rows".into(),
                    })?
                    .isolation;
                err[i] += (found.remaining - 0.5).powi(2);
                right[i] += usize::from(found.corner == corner);
            }
        }
        let n = TESTS as f64;
        println!(
            "{} vehicles x {} s, {} dampers, {v} m/s: rms error of the remaining damping: nominal {:.3} ({}/{TESTS} right damper), map at {v} m/s {:.3} ({}/{TESTS}), map at {REFERENCE_MPS} m/s {:.3} ({}/{TESTS}); the two maps' shifts {:.3} noise units apart",
            args.vehicles,
            args.seconds,
            if args.bilinear { "bilinear" } else { "linear" },
            (err[0] / n).sqrt(),
            right[0],
            (err[1] / n).sqrt(),
            right[1],
            (err[2] / n).sqrt(),
            right[2],
            gap / n
        );
        // what the map is for: at its own speed it names every damper and
        // reads the remaining damping better than the nominal vehicle's
        // signatures do
        if right[1] < TESTS as usize || err[1] >= err[0] {
            return Err(format!(
                "{v} m/s: the map at that speed names {}/{TESTS} right with rms error {:.3}, the nominal signatures {:.3}",
                right[1],
                (err[1] / n).sqrt(),
                (err[0] / n).sqrt()
            )
            .into());
        }
    }
    Ok(())
}
