//! `railfdi evaluate`: what a user gets from `calibrate` and `detect`, the
//! library's calibrator and monitor scored on simulated vehicles, each
//! calibrated on its own healthy recording and monitoring fresh ones from
//! a cold start ([`railfdi_eval::shipped`]).

use std::path::PathBuf;

use crate::decision_args::DecisionArgs;
use railfdi_eval::shipped::{markdown, run_shipped, ShippedConfig};
use railfdi_eval::tracks::SuiteTrack;
use railfdi_vehicle::DamperLaw;

/// Options of `evaluate`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    vehicles: VehicleArgs,
    /// Write the table to this Markdown file too.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The simulated vehicles and recordings of `evaluate` and `compare`, and
/// the default variant's calibration.
#[derive(Debug, clap::Args)]
pub(crate) struct VehicleArgs {
    #[command(flatten)]
    decision: DecisionArgs,
    /// Steady speeds, m/s, or `none` (only the varying-speed conditions).
    #[arg(long, value_delimiter = ',', default_value = "30,50,70")]
    speeds: Vec<SteadySpeed>,
    /// Tracks: catalogue spectra (thesis, fra1-fra6, erri-low,
    /// erri-high), `random` (the FRA/ERRI shape with constants drawn per
    /// condition), `line` (a line as a surveyed one is, drawn per
    /// condition: a cross-level of its own, quality changing along it,
    /// heavy tails, corrugation, joints and defects; each recording its own
    /// stretch), `line-no-corrugation` (the same lines without their
    /// corrugation) and any spectrum with `+joints` (dipped rail joints every
    /// 25 m) or `+defects` (isolated dips).
    #[arg(
        long,
        alias = "spectra",
        value_delimiter = ',',
        default_value = "thesis,fra4,fra6,erri-high"
    )]
    tracks: Vec<SuiteTrack>,
    /// Damper laws.
    #[arg(long, value_delimiter = ',', default_value = "linear,bilinear")]
    dampers: Vec<DamperLaw>,
    /// A varying-speed condition per spectrum and damper law, speed
    /// wandering within LOW:HIGH m/s, or `none`.
    #[arg(long, default_value = "30:70")]
    varying_speed: String,
    /// Calibrate each varying-speed vehicle on a steady recording at the
    /// middle of its speeds (with `--monitor-speeds` over them, say),
    /// rather than on a recording at its varying speeds.
    #[arg(long)]
    calibrate_steady: bool,
    /// Vehicles per condition.
    #[arg(long, default_value_t = ShippedConfig::default().vehicles_per_condition)]
    vehicles: usize,
    /// Each vehicle's healthy recording for `calibrate`, s.
    #[arg(long, default_value_t = ShippedConfig::default().healthy_s)]
    healthy_seconds: f64,
    /// Faulty recordings per vehicle (90 s, onset in 10-30 s, remaining
    /// damping in 0-0.9).
    #[arg(long, default_value_t = ShippedConfig::default().faulty_per_vehicle)]
    faulty: usize,
    /// Fresh healthy recordings per vehicle.
    #[arg(long, default_value_t = ShippedConfig::default().fresh_per_vehicle)]
    fresh: usize,
    /// Length of each fresh healthy recording, s.
    #[arg(long, default_value_t = ShippedConfig::default().fresh_s)]
    fresh_seconds: f64,
    /// Each vehicle's long healthy recording, s (0: none).
    #[arg(long, default_value_t = ShippedConfig::default().long_s)]
    long_seconds: f64,
    /// Seed.
    #[arg(long, default_value_t = ShippedConfig::default().seed)]
    seed: u64,
    /// Worker threads (default: all cores). The result does not depend
    /// on it.
    #[arg(long)]
    jobs: Option<usize>,
}

impl VehicleArgs {
    /// Runs `job` on `--jobs` worker threads.
    pub(crate) fn install<T: Send>(
        &self,
        job: impl FnOnce() -> T + Send,
    ) -> Result<T, Box<dyn std::error::Error>> {
        match self.jobs {
            None => Ok(job()),
            Some(0) => Err("--jobs must be at least 1".into()),
            Some(n) => Ok(rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()?
                .install(job)),
        }
    }

    /// The evaluation these options ask for.
    pub(crate) fn config(&self) -> Result<ShippedConfig, String> {
        let args = self;
        let varying_speed_mps = match args.varying_speed.as_str() {
            "none" => None,
            s => {
                let parsed = s
                    .split_once(':')
                    .and_then(|(lo, hi)| {
                        Some((
                            lo.trim().parse::<f64>().ok()?,
                            hi.trim().parse::<f64>().ok()?,
                        ))
                    })
                    .filter(|(lo, hi)| lo.is_finite() && *lo > 0.0 && hi > lo);
                Some(parsed.ok_or_else(|| {
                    format!("--varying-speed {s}: LOW:HIGH in m/s with 0 < LOW < HIGH, or none")
                })?)
            }
        };
        Ok(ShippedConfig {
            varying_speed_mps,
            calibrator: args.decision.calibrator(true),
            speeds_mps: args.speeds.iter().filter_map(|s| s.0).collect(),
            tracks: args.tracks.clone(),
            dampers: args.dampers.clone(),
            vehicles_per_condition: args.vehicles,
            healthy_s: args.healthy_seconds,
            faulty_per_vehicle: args.faulty,
            fresh_per_vehicle: args.fresh,
            fresh_s: args.fresh_seconds,
            long_s: args.long_seconds,
            seed: args.seed,
            calibrate_steady: args.calibrate_steady,
            ..ShippedConfig::default()
        })
    }
}

/// A steady speed, m/s (finite, > 0), or `none`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SteadySpeed(Option<f64>);

impl std::str::FromStr for SteadySpeed {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.trim() == "none" {
            return Ok(Self(None));
        }
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .map(|v| Self(Some(v)))
            .ok_or_else(|| format!("{s}: a speed in m/s (> 0) or none"))
    }
}

pub(crate) fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let config = args.vehicles.config()?;
    let result = args.vehicles.install(|| run_shipped(&config))??;
    let table = markdown(&config, &result);
    print!("{table}");
    if let Some(path) = &args.out {
        std::fs::write(path, &table).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}
