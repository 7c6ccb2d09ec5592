//! `railfdi compare`: the scenario suite of SPEC §7, every detector scored.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use railfdi_detect::sequential::Statistic;
use railfdi_detect::Rule;
use railfdi_eval::compare::write_report;
use railfdi_eval::suite::{
    conditions, default_variants, run_suite, BlindNoise, CalibrationMode, Progress, SuiteConfig,
    SuiteTrack,
};
use railfdi_vehicle::DamperLaw;

/// Options of `compare`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Runs in all (faulty and healthy).
    #[arg(long, default_value_t = 900)]
    runs: usize,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Output directory for compare.md, CSV and SVG.
    #[arg(long, default_value = "compare")]
    out: PathBuf,
    /// Speeds of the grid, m/s.
    #[arg(long, value_delimiter = ',', default_value = "20,35,50,65,80")]
    speeds: Vec<f64>,
    /// Tracks of the grid: catalogue spectra (thesis, fra1-fra6,
    /// erri-low, erri-high), `random` (the FRA/ERRI shape with constants
    /// drawn per condition) and any spectrum with `+joints` (dipped rail
    /// joints every 25 m) or `+defects` (isolated dips).
    #[arg(
        long,
        alias = "spectra",
        value_delimiter = ',',
        default_value = "thesis,fra1,fra2,fra3,fra4,fra5,fra6,erri-low,erri-high,random,fra4+joints,fra4+defects"
    )]
    tracks: Vec<SuiteTrack>,
    /// Damper laws of the grid.
    #[arg(long, value_delimiter = ',', default_value = "linear,bilinear")]
    dampers: Vec<DamperLaw>,
    /// Healthy running per condition for the thresholds, s.
    #[arg(long, default_value_t = 300.0)]
    calibration_seconds: f64,
    /// Seed of the run draws.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Calibration of each run's detector: `vehicle` (each vehicle learns
    /// its own healthy mean from --vehicle-seconds of its running) or
    /// `fleet` (one baseline and threshold from many healthy vehicles).
    #[arg(long, default_value = "vehicle")]
    calibration: String,
    /// Healthy running of each vehicle for `--calibration vehicle`, s
    /// (default 60, or 600 with --sequential, whose speed schedule and
    /// threshold each vehicle fits on its own running).
    #[arg(long)]
    vehicle_seconds: Option<f64>,
    /// Alarm rule of every detector: immediate, persistence:N or cusum:D.
    #[arg(long, default_value = "immediate")]
    rule: Rule,
    /// A sequential statistic that decides instead of --rule: `hotelling`,
    /// `chi2-cusum[:K]`, `mewma[:R]` or `glr` (with the blind signatures), its speed
    /// schedule and threshold fitted on the same healthy running.
    #[arg(long)]
    sequential: Option<Statistic>,
    /// A varying-speed condition per spectrum and damper law, speed
    /// wandering within LOW:HIGH m/s, or `none`.
    #[arg(long, default_value = "30:70")]
    varying_speed: String,
    /// Length of each faulty run, s (the fault starts at 5 s).
    #[arg(long, default_value_t = 20.0)]
    run_seconds: f64,
    /// Length of each healthy run, s (where false alarms are counted).
    #[arg(long, default_value_t = 120.0)]
    healthy_run_seconds: f64,
    /// Also score the CCF coefficient's decisions (immediate, persistence,
    /// cusum, hotelling, chi2-cusum, mewma, glr, each fitted on each
    /// vehicle's own healthy running)
    /// at several target rates: the delay/false-alarm trade-off, as a
    /// table and `tradeoff.svg`.
    #[arg(long)]
    tradeoff: bool,
    /// Consecutive blocks per run of the moving block bootstrap behind
    /// each sequential threshold (1 resamples blocks independently; longer
    /// runs keep what persists over neighbouring blocks, such as the speed
    /// schedule's error at a speed the vehicle holds).
    #[arg(long, default_value_t = 1)]
    bootstrap_run_blocks: usize,
    /// Hold each run of that resampling at one speed, drawn uniformly over
    /// the calibrated range, instead of consecutive in time: the speed
    /// schedule's error at a speed persists as it does while a vehicle
    /// holds it.
    #[arg(long)]
    bootstrap_speed_held: bool,
    /// Spread vehicles each condition fits its spread map on (their primary
    /// springs and dampers within the suite's ±5 %): a vehicle's blind
    /// signatures get its own healthy offset carried into every fault
    /// point, as `calibrate --tolerance` gives them. 0: the nominal
    /// vehicle's signatures.
    #[arg(long, default_value_t = railfdi_sim::SPREAD_VEHICLES)]
    spread_vehicles: usize,
    /// Length of each spread vehicle's runs, s (at least 5; `calibrate`'s
    /// default is 20). The spread vehicles are most of each condition's
    /// calibration.
    #[arg(long, default_value_t = railfdi_eval::suite::SUITE_SPREAD_RUN_S)]
    spread_seconds: f64,
    /// Seconds at the start of each blind signature run over which the
    /// sensor noise's effect is read, the clean whole runs serving as
    /// control variate; `full`: the whole runs.
    #[arg(long, default_value_t = SecondsOrFull(Some(railfdi_eval::suite::NOISE_ESTIMATE_S)), value_parser = seconds_or_full)]
    noise_estimate_seconds: SecondsOrFull,
    /// How each vehicle's blind signatures get the sensor noise read off
    /// its own healthy running: `drawn`, the vehicle's noise drawn onto
    /// the signature runs, as `calibrate` does (one draw's scatter, and a
    /// pass over the runs per vehicle); `fitted`, the noise's effect fitted
    /// once per condition (antithetic pairs of draws per channel at the
    /// highest noise level) and read at the vehicle's level: faster, but
    /// the CCF coefficient loses a few blind readings at 20 m/s on the
    /// FRA/ERRI tracks, where the noise moves it by several times its
    /// scatter.
    #[arg(long, default_value = "drawn", value_parser = ["drawn", "fitted"])]
    blind_noise: String,
    /// First seed of the sensor noise added to the blind signature runs.
    /// Another value draws only that noise again (every run, and every
    /// column but the blind ones, stays as it is): how far the blind
    /// readings move with the noise alone.
    #[arg(long, default_value_t = railfdi_eval::suite::SIGNATURE_NOISE_SEED)]
    signature_noise_seed: u64,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Print the whole report, not only the summary.
    #[arg(long)]
    verbose: bool,
}

pub(crate) fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let calibration = match args.calibration.as_str() {
        "fleet" => CalibrationMode::Fleet,
        "vehicle" => CalibrationMode::Vehicle {
            healthy_s: args.vehicle_seconds.unwrap_or(
                if args.sequential.is_some() || args.tradeoff {
                    600.0
                } else {
                    60.0
                },
            ),
        },
        other => return Err(format!("unknown calibration `{other}`: vehicle or fleet").into()),
    };
    let reference = if args.speeds.contains(&50.0) {
        50.0
    } else {
        args.speeds.first().copied().unwrap_or(50.0)
    };
    let varying_speed_mps = match args.varying_speed.trim() {
        "none" => None,
        text => {
            let parsed = text
                .split_once(':')
                .and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?)));
            Some(parsed.ok_or_else(|| {
                format!("--varying-speed `{text}`: expected LOW:HIGH in m/s or `none`")
            })?)
        }
    };
    let config = SuiteConfig {
        varying_speed_mps,
        speeds_mps: args.speeds.clone(),
        tracks: args.tracks.clone(),
        dampers: args.dampers.clone(),
        runs: args.runs,
        calibration_s: args.calibration_seconds,
        reference_speed_mps: reference,
        seed: args.seed,
        calibration,
        rule: args.rule,
        sequential: args.sequential,
        tradeoff: args.tradeoff,
        bootstrap_run_blocks: args.bootstrap_run_blocks,
        bootstrap_speed_held: args.bootstrap_speed_held,
        spread_vehicles: args.spread_vehicles,
        spread_run_s: args.spread_seconds,
        noise_estimate_s: args.noise_estimate_seconds.0,
        blind_noise: match args.blind_noise.as_str() {
            "fitted" => BlindNoise::Fitted,
            _ => BlindNoise::Drawn,
        },
        signature_noise_seed: args.signature_noise_seed,
        run_s: args.run_seconds,
        healthy_run_s: args.healthy_run_seconds,
        ..SuiteConfig::default()
    };
    config.check()?;
    let variants = default_variants();
    let n_conditions = conditions(&config).len();
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new((n_conditions + config.runs) as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})")
            .map_err(|e| e.to_string())?
            .progress_chars("=> "),
    );
    bar.set_message("calibrating");
    let progress = |p: Progress| match p {
        Progress::Calibrated { .. } => bar.inc(1),
        Progress::Ran { .. } => {
            bar.set_message("running");
            bar.inc(1)
        }
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()?;
    let started = std::time::Instant::now();
    let result = pool.install(|| run_suite(&config, &variants, &progress))?;
    bar.finish_and_clear();
    let report = write_report(&result, &args.out)?;
    if args.verbose {
        println!("{}", report.markdown);
    } else {
        println!("{}", report.summary);
    }
    println!(
        "{} conditions, {} runs in {:.0} s; the whole report ({}) and {} files are in {}",
        n_conditions,
        config.runs,
        started.elapsed().as_secs_f64(),
        args.out.join("compare.md").display(),
        report.files.len(),
        args.out.display()
    );
    Ok(())
}

/// A number of seconds, or `full` (`None`).
#[derive(Debug, Clone, Copy)]
struct SecondsOrFull(Option<f64>);

impl std::fmt::Display for SecondsOrFull {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(s) => write!(f, "{s}"),
            None => f.write_str("full"),
        }
    }
}

fn seconds_or_full(text: &str) -> Result<SecondsOrFull, String> {
    if text == "full" {
        return Ok(SecondsOrFull(None));
    }
    text.parse::<f64>()
        .map(|s| SecondsOrFull(Some(s)))
        .map_err(|_| format!("expected seconds or `full`, got `{text}`"))
}
