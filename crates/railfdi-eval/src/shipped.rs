//! What a user gets: the library's [`Calibrator`] and [`Monitor`], as
//! `railfdi calibrate` and `railfdi detect` run them, scored on simulated
//! vehicles with nothing known to them that a user would not know.
//!
//! Each vehicle has its own operating condition (speed, track, damper
//! law), manufacturing spread of every primary spring and damper (uniform
//! within ± [`ShippedConfig::spread`]), sensors and tracks. Its sensors
//! have a noise floor of their own ([`SensorFloor`]): each channel's
//! standard deviation is the vehicle's noise level times that channel's
//! peak on the vehicle's healthy recording (the thesis's definition, read
//! once), the same in every recording of the vehicle, as a physical
//! sensor's is. (A level relative to each recording's own peak, as
//! [`railfdi_vehicle::NoiseScale::Peak`] gives, moves the noise from one
//! recording to the next with its largest sample: on FRA 4 at 30 m/s with
//! 1.8 % it moves the CCF coefficients' healthy means between recordings
//! by several times their scatter, which no sensor does.) It
//! is calibrated on its own healthy recording of both bogies, with
//! signatures simulated by [`SimulatedSignatures`] on the nominal vehicle
//! over the track identified from that recording (bilinear dampers
//! assumed, the ±5 % tolerance the command line assumes, the speeds the
//! recording covers). Then every test recording is a file of its own,
//! monitored from a cold start by a fresh [`Monitor`] on both bogies:
//!
//! * faulty recordings: one of the eight dampers, its remaining damping
//!   drawn uniformly in [`ShippedConfig::remaining`], its onset uniformly
//!   in [`ShippedConfig::onset_s`], on new track;
//! * fresh healthy recordings of [`ShippedConfig::fresh_s`] on new track;
//! * one long healthy recording of [`ShippedConfig::long_s`] on new track.
//!
//! A faulty recording is detected when the faulty bogie alarms at or after
//! the onset; end to end when, in addition, the monitor's finding names
//! the faulty damper among the eight and its remaining damping within
//! [`END_TO_END_TOLERANCE`]. Alarms on the other bogie and alarms before
//! the onset are counted apart. False alarms per hour count every alarm
//! of both bogies of the healthy recordings (fresh and long reported
//! apart) over the bogie-hours monitored.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use railfdi_detect::pipeline::Event;
use railfdi_detect::sequential::{Resampling, SequentialConfig, Statistic};
use railfdi_detect::{
    Bogie, Calibrator, CalibratorConfig, DamperId, DecisionRule, DetectorKind, Finding, Monitor,
    Rule,
};
use railfdi_sim::{Scenario, SimulatedSignatures};
use railfdi_vehicle::{CheckedParams, DamperLaw, VehicleParams};
use rand_distr::StandardNormal;

use crate::condition::{Condition, SAMPLE_RATE_HZ};
use crate::tracks::SuiteTrack;
use crate::EvalError;

/// Largest error of the remaining damping for an end-to-end success.
pub const END_TO_END_TOLERANCE: f64 = 0.15;

/// How the shipped path is scored.
#[derive(Debug, Clone)]
pub struct ShippedConfig {
    /// What the calibrator fits (its `sample_rate_hz` is the suite's).
    pub calibrator: CalibratorConfig,
    /// Speeds, m/s.
    pub speeds_mps: Vec<f64>,
    /// Track families ([`SuiteTrack`]: catalogue spectra and tracks
    /// outside the catalogue).
    pub tracks: Vec<SuiteTrack>,
    /// Damper laws.
    pub dampers: Vec<DamperLaw>,
    /// A varying-speed condition per spectrum and damper law, the speed
    /// wandering within this range, m/s ([`Condition::scenario`]).
    pub varying_speed_mps: Option<(f64, f64)>,
    /// Whether a varying-speed condition's vehicles are calibrated on a
    /// steady recording at the middle of its speeds
    /// ([`Condition::steady_scenario`]) rather than at its varying ones;
    /// the calibrator's [`CalibratorConfig::monitored_speeds_mps`] then
    /// says what it monitors beyond that speed.
    pub calibrate_steady: bool,
    /// Vehicles per condition.
    pub vehicles_per_condition: usize,
    /// Each vehicle's healthy recording it is calibrated on, s.
    pub healthy_s: f64,
    /// Faulty recordings per vehicle.
    pub faulty_per_vehicle: usize,
    /// Length of a faulty recording, s.
    pub faulty_s: f64,
    /// Range of the fault onset, s.
    pub onset_s: (f64, f64),
    /// Range of the remaining damping of a fault.
    pub remaining: (f64, f64),
    /// Fresh healthy recordings per vehicle.
    pub fresh_per_vehicle: usize,
    /// Length of a fresh healthy recording, s.
    pub fresh_s: f64,
    /// Length of each vehicle's long healthy recording, s (0: none).
    pub long_s: f64,
    /// Largest sensor-noise level (fraction of each channel's peak on the
    /// vehicle's healthy recording, [`SensorFloor`]).
    pub max_noise: f64,
    /// Manufacturing spread of the primary springs and dampers, ± fraction.
    pub spread: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for ShippedConfig {
    /// 30, 50 and 70 m/s and a speed varying over 30-70 m/s; the thesis
    /// track, FRA 4, FRA 6 and ERRI high; linear and bilinear dampers; one
    /// vehicle per condition (32), each
    /// calibrated on 300 s, with 8 faulty recordings of 90 s (onset in
    /// 10-30 s, remaining damping in 0-0.9), 15 fresh healthy recordings
    /// of 2 min and 30 min of long healthy running (half the healthy hours
    /// fresh); noise up to 2.5 %, ±5 % spread.
    fn default() -> Self {
        Self {
            calibrator: CalibratorConfig::default(),
            speeds_mps: vec![30.0, 50.0, 70.0],
            tracks: ["thesis", "fra4", "fra6", "erri-high"]
                .iter()
                .map(|n| n.parse().expect("a catalogue name"))
                .collect(),
            dampers: vec![DamperLaw::Linear, DamperLaw::bilinear_thesis()],
            varying_speed_mps: Some((30.0, 70.0)),
            calibrate_steady: false,
            vehicles_per_condition: 1,
            healthy_s: 300.0,
            faulty_per_vehicle: 8,
            faulty_s: 90.0,
            onset_s: (10.0, 30.0),
            remaining: (0.0, 0.9),
            fresh_per_vehicle: 15,
            fresh_s: 120.0,
            long_s: 1800.0,
            max_noise: 0.025,
            spread: 0.05,
            seed: 46,
        }
    }
}

/// One faulty recording's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultyOutcome {
    /// The vehicle.
    pub vehicle: usize,
    /// The faulty damper.
    pub damper: DamperId,
    /// Its remaining damping.
    pub remaining: f64,
    /// The onset, s.
    pub onset_s: f64,
    /// Delay of the faulty bogie's first alarm at or after the onset, s.
    pub delay_s: Option<f64>,
    /// Alarms of the faulty bogie before the onset.
    pub early_alarms: usize,
    /// Alarms of the other bogie.
    pub other_bogie_alarms: usize,
    /// The damper the finding names, and its remaining damping.
    pub found: Option<(DamperId, f64)>,
    /// The finding's 95 % interval of the remaining damping.
    pub interval: Option<(f64, f64)>,
    /// Whether the finding was "no single damper".
    pub no_single_damper: bool,
}

impl FaultyOutcome {
    /// The right damper named, and the true remaining damping inside the
    /// finding's 95 % interval.
    pub fn interval_covers(&self) -> bool {
        self.found.is_some_and(|(d, _)| d == self.damper)
            && self
                .interval
                .is_some_and(|(lo, hi)| lo <= self.remaining && self.remaining <= hi)
    }

    /// A severe fault: remaining damping at most 0.5 (the end-to-end
    /// figure's faults).
    pub fn severe(&self) -> bool {
        self.remaining <= 0.5
    }

    /// Detected, the right damper of eight, and the remaining damping
    /// within [`END_TO_END_TOLERANCE`].
    pub fn end_to_end(&self) -> bool {
        self.delay_s.is_some()
            && self.found.is_some_and(|(d, r)| {
                d == self.damper && (r - self.remaining).abs() <= END_TO_END_TOLERANCE
            })
    }
}

/// What the healthy recordings of one vehicle gave.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HealthyOutcome {
    /// Alarms over the fresh recordings (both bogies).
    pub fresh_alarms: usize,
    /// Fresh recordings with at least one alarm.
    pub fresh_recordings_alarmed: usize,
    /// Bogie-hours of fresh recordings.
    pub fresh_bogie_hours: f64,
    /// Alarms over the long recording (both bogies).
    pub long_alarms: usize,
    /// Bogie-hours of the long recording.
    pub long_bogie_hours: f64,
    /// Blocks of the healthy recordings (both bogies) a sequential
    /// decision used: at recorded speeds, and at predicted ones.
    pub blocks_monitored: [usize; 2],
    /// Blocks it skipped, their speed outside the calibrated range.
    pub blocks_unmonitored: usize,
    /// Blocks it left out as transients (no damper fault explains them).
    pub blocks_transient: usize,
    /// False alarms at predicted speeds.
    pub predicted_alarms: usize,
}

/// One vehicle of the evaluation: what it is and what its healthy
/// recordings gave.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleOutcome {
    /// The vehicle.
    pub vehicle: usize,
    /// Its operating condition, as `spectrum speed damper-law`.
    pub condition: String,
    /// Its sensor-noise level (fraction of each channel's peak).
    pub noise: f64,
    /// Its healthy recordings.
    pub healthy: HealthyOutcome,
    /// Times of the false alarms, s from each recording's start, with the
    /// bogie and whether the recording was a fresh one.
    pub false_alarms: Vec<(Bogie, bool, f64)>,
}

/// Everything a shipped evaluation gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ShippedResult {
    /// Every faulty recording.
    pub faulty: Vec<FaultyOutcome>,
    /// Every vehicle.
    pub vehicles: Vec<VehicleOutcome>,
    /// Fresh recordings in all.
    pub fresh_recordings: usize,
}

/// The shares a report prints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShippedScores {
    /// Faulty recordings with remaining damping at most 0.5.
    pub severe: usize,
    /// Of those, end to end.
    pub severe_end_to_end: usize,
    /// Faulty recordings with remaining damping in (0.5, 0.8].
    pub moderate: usize,
    /// Of those, detected within 60 s of the onset.
    pub moderate_within_60_s: usize,
    /// Faulty recordings with an alarm on the healthy bogie.
    pub other_bogie_alarmed: usize,
    /// Detected faults with the right damper named.
    pub right_damper: usize,
    /// Of those, the true remaining damping inside the 95 % interval.
    pub interval_covers: usize,
    /// Of the detected faults with the right damper named, the mean and
    /// standard deviation of the severity error (estimated less true
    /// remaining damping); NaN for none.
    pub severity_error: (f64, f64),
    /// Faulty recordings.
    pub faulty: usize,
    /// False alarms per bogie-hour, fresh recordings.
    pub fresh_per_hour: f64,
    /// False alarms per bogie-hour, long recordings.
    pub long_per_hour: f64,
    /// False alarms per bogie-hour, all healthy recordings.
    pub per_hour: f64,
    /// Bogie-hours of healthy recordings.
    pub healthy_bogie_hours: f64,
}

impl HealthyOutcome {
    fn add(&mut self, other: &HealthyOutcome) {
        self.fresh_alarms += other.fresh_alarms;
        self.fresh_recordings_alarmed += other.fresh_recordings_alarmed;
        self.fresh_bogie_hours += other.fresh_bogie_hours;
        self.long_alarms += other.long_alarms;
        self.long_bogie_hours += other.long_bogie_hours;
        self.blocks_monitored[0] += other.blocks_monitored[0];
        self.blocks_monitored[1] += other.blocks_monitored[1];
        self.blocks_unmonitored += other.blocks_unmonitored;
        self.blocks_transient += other.blocks_transient;
        self.predicted_alarms += other.predicted_alarms;
    }
}

impl ShippedResult {
    /// The healthy recordings, summed over the vehicles.
    pub fn healthy(&self) -> HealthyOutcome {
        let mut sum = HealthyOutcome::default();
        for v in &self.vehicles {
            sum.add(&v.healthy);
        }
        sum
    }

    /// The shares of the must-show figures.
    pub fn scores(&self) -> ShippedScores {
        let severe: Vec<_> = self.faulty.iter().filter(|f| f.severe()).collect();
        let moderate: Vec<_> = self
            .faulty
            .iter()
            .filter(|f| f.remaining > 0.5 && f.remaining <= 0.8)
            .collect();
        let h = &self.healthy();
        let hours = h.fresh_bogie_hours + h.long_bogie_hours;
        let rate = |n: usize, hours: f64| if hours > 0.0 { n as f64 / hours } else { 0.0 };
        ShippedScores {
            severe: severe.len(),
            severe_end_to_end: severe.iter().filter(|f| f.end_to_end()).count(),
            moderate: moderate.len(),
            moderate_within_60_s: moderate
                .iter()
                .filter(|f| f.delay_s.is_some_and(|d| d <= 60.0))
                .count(),
            other_bogie_alarmed: self
                .faulty
                .iter()
                .filter(|f| f.other_bogie_alarms > 0)
                .count(),
            right_damper: self
                .faulty
                .iter()
                .filter(|f| f.delay_s.is_some() && f.found.is_some_and(|(d, _)| d == f.damper))
                .count(),
            interval_covers: self
                .faulty
                .iter()
                .filter(|f| f.delay_s.is_some() && f.interval_covers())
                .count(),
            severity_error: mean_sd(self.faulty.iter().filter_map(|f| match f.found {
                Some((d, remaining)) if f.delay_s.is_some() && d == f.damper => {
                    Some(remaining - f.remaining)
                }
                _ => None,
            })),
            faulty: self.faulty.len(),
            fresh_per_hour: rate(h.fresh_alarms, h.fresh_bogie_hours),
            long_per_hour: rate(h.long_alarms, h.long_bogie_hours),
            per_hour: rate(h.fresh_alarms + h.long_alarms, hours),
            healthy_bogie_hours: hours,
        }
    }
}

/// One vehicle: its condition, spread, noise and seeds.
#[derive(Debug, Clone)]
struct VehicleDraw {
    index: usize,
    condition: Condition,
    params: VehicleParams,
    noise: f64,
    seed: u64,
}

fn conditions(config: &ShippedConfig) -> Vec<Condition> {
    let mut out = Vec::new();
    for track in &config.tracks {
        for damper in &config.dampers {
            let steady = config.speeds_mps.iter().map(|v| (*v, None));
            let varying = config
                .varying_speed_mps
                .map(|(lo, hi)| (0.5 * (lo + hi), Some((lo, hi))));
            for (speed_mps, varying_mps) in steady.chain(varying) {
                let (spectrum, features) = track.resolve(config.seed, out.len());
                let line = track.line(config.seed, out.len());
                out.push(Condition {
                    line,
                    speed_mps,
                    track: track.clone(),
                    spectrum,
                    features,
                    damper: *damper,
                    varying_mps,
                });
            }
        }
    }
    out
}

fn draw_vehicles(config: &ShippedConfig) -> Vec<VehicleDraw> {
    let conditions = conditions(config);
    (0..conditions.len() * config.vehicles_per_condition)
        .map(|index| {
            let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
            rng.set_stream(index as u64 + 1);
            let mut factor = || 1.0 + config.spread * (2.0 * rng.random::<f64>() - 1.0);
            let stiffness = std::array::from_fn(|_| factor());
            let damping = std::array::from_fn(|_| factor());
            VehicleDraw {
                index,
                condition: conditions[index % conditions.len()].clone(),
                params: VehicleParams {
                    primary_stiffness_factors: stiffness,
                    primary_damping_factors: damping,
                    ..VehicleParams::default()
                },
                noise: config.max_noise * rng.random::<f64>(),
                seed: 1_000_000 * (config.seed + 1) + 1000 * index as u64,
            }
        })
        .collect()
}

impl VehicleDraw {
    /// The vehicle's clean recording on track `seed` for `duration_s`.
    fn scenario(&self, duration_s: f64, seed: u64) -> Result<Scenario, EvalError> {
        Ok(self.own(self.condition.scenario(duration_s, seed)?))
    }

    /// [`VehicleDraw::scenario`] at the condition's constant speed.
    fn steady_scenario(&self, duration_s: f64, seed: u64) -> Result<Scenario, EvalError> {
        Ok(self.own(self.condition.steady_scenario(duration_s, seed)?))
    }

    /// `base` with this vehicle, clean.
    fn own(&self, base: Scenario) -> Scenario {
        Scenario {
            params: self.params.clone(),
            noise: None,
            ..base
        }
    }
}

/// A vehicle's sensor noise: the standard deviation of each channel of
/// each bogie's sensor box (bounce m/s², pitch and roll rad/s²), fixed for
/// every recording of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFloor {
    /// Standard deviations, by bogie (leading first) and channel.
    pub sigma: [[f64; 3]; 2],
}

impl SensorFloor {
    /// `level` times each channel's peak absolute value on `reference`.
    pub fn from_peaks(level: f64, reference: &[Vec<railfdi_detect::Frame>; 2]) -> Self {
        let peak = |frames: &[railfdi_detect::Frame], c: usize| {
            frames.iter().fold(0.0_f64, |m, f| {
                m.max([f.bounce_mps2, f.pitch_radps2, f.roll_radps2][c].abs())
            })
        };
        Self {
            sigma: std::array::from_fn(|b| std::array::from_fn(|c| level * peak(&reference[b], c))),
        }
    }

    /// Adds this noise to both bogies' `frames`, drawn from `seed`.
    pub fn apply(&self, frames: &mut [Vec<railfdi_detect::Frame>; 2], seed: u64) {
        for (b, bogie) in frames.iter_mut().enumerate() {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(b as u64);
            let [sb, sp, sr] = self.sigma[b];
            for f in bogie.iter_mut() {
                f.bounce_mps2 += sb * rng.sample::<f64, _>(StandardNormal);
                f.pitch_radps2 += sp * rng.sample::<f64, _>(StandardNormal);
                f.roll_radps2 += sr * rng.sample::<f64, _>(StandardNormal);
            }
        }
    }
}

/// Monitors both bogies of `frames` from a cold start.
fn monitor(
    calibration: &railfdi_detect::VehicleCalibration,
    frames: &[Vec<railfdi_detect::Frame>; 2],
) -> Result<(Monitor, [Vec<f64>; 2], Coverage), EvalError> {
    let mut m = Monitor::new(calibration)?;
    let mut events = Vec::new();
    let mut alarms: [Vec<f64>; 2] = Default::default();
    let mut coverage = Coverage::default();
    for (b, bogie) in Bogie::ALL.into_iter().enumerate() {
        if m.pipeline(bogie).is_none() {
            continue;
        }
        events.clear();
        m.push_frames(bogie, 0.0, &frames[b], &mut events)?;
        alarms[b] = events
            .iter()
            .filter_map(|e| match e {
                Event::Alarm(a) => {
                    coverage.predicted_alarms += usize::from(a.speed_predicted);
                    Some(a.time_s)
                }
                _ => None,
            })
            .collect();
        if let Some(q) = m.pipeline(bogie).and_then(|p| p.sequential()) {
            coverage.unmonitored += q.blocks_out_of_range();
            coverage.monitored[0] += q.blocks_used() - q.blocks_predicted();
            coverage.monitored[1] += q.blocks_predicted();
            coverage.transient += q.blocks_transient();
        }
    }
    Ok((m, alarms, coverage))
}

/// Mean and sample standard deviation of `values` (NaN for none; the sd
/// NaN for one).
fn mean_sd(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = values.collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let ss: f64 = v.iter().map(|x| (x - mean).powi(2)).sum();
    (mean, (ss / (n - 1.0)).sqrt())
}

/// Which blocks of a recording a sequential decision used.
#[derive(Debug, Clone, Copy, Default)]
struct Coverage {
    /// Used at recorded speeds, and at predicted ones.
    monitored: [usize; 2],
    /// Skipped: outside the calibrated range.
    unmonitored: usize,
    /// Left out as transients.
    transient: usize,
    /// Alarms at predicted speeds.
    predicted_alarms: usize,
}

/// A detector and decision the evaluation scores: what `railfdi calibrate
/// --detector D --rule R` fits.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Name in the tables, `detector/decision`.
    pub name: String,
    /// What the calibrator fits (its `sample_rate_hz` and bogies are the
    /// evaluation's).
    pub calibrator: CalibratorConfig,
}

impl Variant {
    /// `config` named by its detector and decision, and its resampling
    /// when that is not the default: `ccf_coefficient/glr`,
    /// `ccf_coefficient/mewma:0.2/speed-held:30`.
    pub fn of(config: CalibratorConfig) -> Self {
        let mut name = format!("{}/{}", config.detector, config.decision);
        let resampling = config.sequential.resampling;
        if matches!(config.decision, DecisionRule::Sequential(_))
            && resampling != Resampling::default()
        {
            name = format!("{name}/{resampling}");
        }
        Self {
            name,
            calibrator: config,
        }
    }
}

/// Blocks per run of the speed-held resampling `railfdi compare` scores
/// the MEWMA with (a minute of 2 s blocks).
pub const SPEED_HELD_RUN_BLOCKS: usize = 30;

/// The variants `railfdi compare` scores by default: `default` (what
/// `calibrate` does with no flags) first; on the same detector the
/// per-window immediate rule, the MEWMA, and the MEWMA with speed-held
/// resampling ([`SPEED_HELD_RUN_BLOCKS`]); then every other built-in
/// detector with the default decision.
pub fn default_variants(default: &CalibratorConfig) -> Vec<Variant> {
    let mut out = vec![Variant::of(default.clone())];
    let mewma = DecisionRule::Sequential(Statistic::Mewma {
        smoothing: Statistic::DEFAULT_SMOOTHING,
    });
    let speed_held = SequentialConfig {
        resampling: Resampling::SpeedHeld {
            run_blocks: SPEED_HELD_RUN_BLOCKS,
        },
        ..default.sequential
    };
    for (decision, sequential) in [
        (DecisionRule::Window(Rule::Immediate), default.sequential),
        (mewma, default.sequential),
        (mewma, speed_held),
    ] {
        let v = Variant::of(CalibratorConfig {
            decision,
            sequential,
            ..default.clone()
        });
        if out.iter().all(|x| x.name != v.name) {
            out.push(v);
        }
    }
    for detector in DetectorKind::ALL {
        if detector != default.detector {
            out.push(Variant::of(CalibratorConfig {
                detector,
                ..default.clone()
            }));
        }
    }
    out
}

/// Runs the evaluation of `config.calibrator`: every vehicle in parallel.
pub fn run_shipped(config: &ShippedConfig) -> Result<ShippedResult, EvalError> {
    let mut results = run_variants(config, &[Variant::of(config.calibrator.clone())])?;
    Ok(results.remove(0))
}

/// Runs the evaluation of every variant on the same vehicles and the same
/// recordings (each simulated once, calibrated on and monitored by every
/// variant), every vehicle in parallel: one result per variant, in order.
/// A variant's result is the one [`run_shipped`] gives it alone.
pub fn run_variants(
    config: &ShippedConfig,
    variants: &[Variant],
) -> Result<Vec<ShippedResult>, EvalError> {
    if variants.is_empty() {
        return Err(EvalError::Setting {
            field: "variants",
            reason: "no detector to evaluate".into(),
        });
    }
    let vehicles = draw_vehicles(config);
    let per_vehicle = vehicles
        .par_iter()
        .map(|v| vehicle(config, variants, v))
        .collect::<Result<Vec<_>, EvalError>>()?;
    let mut results: Vec<ShippedResult> = variants
        .iter()
        .map(|_| ShippedResult {
            faulty: Vec::new(),
            vehicles: Vec::new(),
            fresh_recordings: vehicles.len() * config.fresh_per_vehicle,
        })
        .collect();
    for per_variant in per_vehicle {
        for (result, (f, o)) in results.iter_mut().zip(per_variant) {
            result.faulty.extend(f);
            result.vehicles.push(o);
        }
    }
    Ok(results)
}

/// A vehicle's calibration on its healthy `frames` (each calibrated
/// bogie's, without dropouts) at `sample_rate_hz`, exactly as `railfdi
/// calibrate` makes it with no flags but the detector, rule and rate of
/// `config`: the thesis vehicle's signatures on the identified track,
/// ±5 % tolerance.
pub fn calibrate_vehicle(
    config: &CalibratorConfig,
    sample_rate_hz: f64,
    frames: &[(Bogie, &[railfdi_detect::Frame])],
) -> Result<railfdi_detect::VehicleCalibration, EvalError> {
    let signatures = SimulatedSignatures::new(CheckedParams::default(), "the thesis vehicle");
    let mut calibrator = Calibrator::new(
        CalibratorConfig {
            sample_rate_hz,
            bogies: frames.iter().map(|(b, _)| *b).collect(),
            ..config.clone()
        },
        Some(&signatures),
    )?;
    for (bogie, f) in frames {
        calibrator.push(*bogie, f)?;
    }
    if calibrator.needs_replay() {
        calibrator.replay()?;
        for (bogie, f) in frames {
            calibrator.push(*bogie, f)?;
        }
    }
    Ok(calibrator.finish()?.calibration)
}

/// One vehicle, every variant: what its recordings gave each.
fn vehicle(
    config: &ShippedConfig,
    variants: &[Variant],
    v: &VehicleDraw,
) -> Result<Vec<(Vec<FaultyOutcome>, VehicleOutcome)>, EvalError> {
    // calibration on the vehicle's own healthy recording, as `calibrate`
    let mut own = if config.calibrate_steady {
        v.steady_scenario(config.healthy_s, v.seed)?
    } else {
        v.scenario(config.healthy_s, v.seed)?
    }
    .simulate()?;
    let floor = SensorFloor::from_peaks(v.noise, &own);
    floor.apply(&mut own, v.seed);
    let calibrations = variants
        .iter()
        .map(|x| {
            calibrate_vehicle(
                &x.calibrator,
                SAMPLE_RATE_HZ,
                &[(Bogie::Leading, &own[0]), (Bogie::Trailing, &own[1])],
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    drop(own);
    let n = variants.len();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed);
    rng.set_stream(v.index as u64 + 1);
    let mut faulty: Vec<Vec<FaultyOutcome>> = vec![Vec::new(); n];
    for k in 0..config.faulty_per_vehicle {
        let damper = DamperId::ALL[rng.random_range(0..8)];
        let remaining =
            config.remaining.0 + (config.remaining.1 - config.remaining.0) * rng.random::<f64>();
        let onset_s =
            config.onset_s.0 + (config.onset_s.1 - config.onset_s.0) * rng.random::<f64>();
        let seed = v.seed + 1 + k as u64;
        let mut frames = v
            .scenario(config.faulty_s, seed)?
            .with_fault(damper.bogie, damper.corner, remaining, onset_s)?
            .simulate()?;
        floor.apply(&mut frames, seed);
        for (calibration, out) in calibrations.iter().zip(faulty.iter_mut()) {
            let (m, alarms, _) = monitor(calibration, &frames)?;
            let (own, other) = match damper.bogie {
                Bogie::Leading => (&alarms[0], &alarms[1]),
                Bogie::Trailing => (&alarms[1], &alarms[0]),
            };
            let finding = m.finding();
            out.push(FaultyOutcome {
                vehicle: v.index,
                damper,
                remaining,
                onset_s,
                delay_s: own.iter().find(|t| **t >= onset_s).map(|t| t - onset_s),
                early_alarms: own.iter().filter(|t| **t < onset_s).count(),
                other_bogie_alarms: other.len(),
                found: finding.damper().zip(finding.remaining()),
                interval: match &finding {
                    Finding::Alarm {
                        isolation: Some((_, i)),
                        ..
                    } => Some(i.remaining_interval),
                    _ => None,
                },
                no_single_damper: matches!(finding, Finding::NoSingleDamper { .. }),
            });
        }
    }
    let mut healthy = vec![HealthyOutcome::default(); n];
    let mut false_alarms: Vec<Vec<(Bogie, bool, f64)>> = vec![Vec::new(); n];
    let mut healthy_recording = |duration_s: f64, seed: u64, fresh: bool| {
        let mut frames = v.scenario(duration_s, seed)?.simulate()?;
        floor.apply(&mut frames, seed);
        for (i, calibration) in calibrations.iter().enumerate() {
            let (_, alarms, coverage) = monitor(calibration, &frames)?;
            for (bogie, times) in Bogie::ALL.into_iter().zip(&alarms) {
                false_alarms[i].extend(times.iter().map(|t| (bogie, fresh, *t)));
            }
            let count = alarms[0].len() + alarms[1].len();
            let hours = calibration.bogies().len() as f64 * duration_s / 3600.0;
            let h = &mut healthy[i];
            h.blocks_monitored[0] += coverage.monitored[0];
            h.blocks_monitored[1] += coverage.monitored[1];
            h.blocks_unmonitored += coverage.unmonitored;
            h.blocks_transient += coverage.transient;
            h.predicted_alarms += coverage.predicted_alarms;
            if fresh {
                h.fresh_alarms += count;
                h.fresh_recordings_alarmed += usize::from(count > 0);
                h.fresh_bogie_hours += hours;
            } else {
                h.long_alarms += count;
                h.long_bogie_hours += hours;
            }
        }
        Ok::<(), EvalError>(())
    };
    for k in 0..config.fresh_per_vehicle {
        healthy_recording(config.fresh_s, v.seed + 500 + k as u64, true)?;
    }
    if config.long_s > 0.0 {
        healthy_recording(config.long_s, v.seed + 999, false)?;
    }
    let c = &v.condition;
    let condition = format!("{} {} {}", c.track, c.speed_label(), c.damper);
    Ok(faulty
        .into_iter()
        .zip(healthy)
        .zip(false_alarms)
        .map(|((faulty, healthy), false_alarms)| {
            (
                faulty,
                VehicleOutcome {
                    vehicle: v.index,
                    condition: condition.clone(),
                    noise: v.noise,
                    healthy,
                    false_alarms,
                },
            )
        })
        .collect())
}

/// The scores as a Markdown table, with the set-up.
pub fn markdown(config: &ShippedConfig, result: &ShippedResult) -> String {
    let s = result.scores();
    let healthy = result.healthy();
    let pct = |n: usize, d: usize| {
        if d == 0 {
            "-".to_string()
        } else {
            format!("{:.1} % ({n} of {d})", 100.0 * n as f64 / d as f64)
        }
    };
    let c = &config.calibrator;
    let mut out = String::new();
    out.push_str(&format!(
        "Detector `{}` ({} s window), decision `{}` at {} false alarms/h per bogie; each vehicle calibrated on {:.0} s of its own healthy running (both bogies{}), signatures simulated on the track identified from it{}; every test recording monitored from a cold start on both bogies.\n\n",
        c.detector,
        c.window_s,
        c.decision,
        c.false_alarms_per_hour,
        config.healthy_s,
        if config.calibrate_steady {
            ", at a steady speed: the middle of a varying condition's"
        } else {
            ""
        },
        match c.monitored_speeds_mps {
            Some((lo, hi)) => format!(", the healthy baseline predicted over {lo}-{hi} m/s where not recorded"),
            None => String::new(),
        }
    ));
    out.push_str("| figure | value |\n| --- | --- |\n");
    out.push_str(&format!(
        "| end to end, remaining ≤ 0.5 (detected, right damper of eight, remaining within {END_TO_END_TOLERANCE}) | {} |\n",
        pct(s.severe_end_to_end, s.severe)
    ));
    out.push_str(&format!(
        "| detected within 60 s, remaining in 0.5-0.8 | {} |\n",
        pct(s.moderate_within_60_s, s.moderate)
    ));
    out.push_str(&format!(
        "| faulty recordings with an alarm on the healthy bogie | {} |\n",
        pct(s.other_bogie_alarmed, s.faulty)
    ));
    out.push_str(&format!(
        "| detected, right damper: true remaining damping inside the 95 % interval | {} |\n",
        pct(s.interval_covers, s.right_damper)
    ));
    out.push_str(&format!(
        "| detected, right damper: severity error (estimated less true remaining), mean and sd | {:+.3}, {:.3} |\n",
        s.severity_error.0, s.severity_error.1
    ));
    out.push_str(&format!(
        "| false alarms per bogie-hour, all healthy recordings | {:.3} ({} in {:.1} h) |\n",
        s.per_hour,
        healthy.fresh_alarms + healthy.long_alarms,
        s.healthy_bogie_hours
    ));
    out.push_str(&format!(
        "| of them fresh recordings of {:.0} s | {:.3} ({} alarms in {} of {} recordings, {:.1} h) |\n",
        config.fresh_s,
        s.fresh_per_hour,
        healthy.fresh_alarms,
        healthy.fresh_recordings_alarmed,
        result.fresh_recordings,
        healthy.fresh_bogie_hours
    ));
    if config.long_s > 0.0 {
        out.push_str(&format!(
            "| of them long recordings of {:.0} s | {:.3} ({} alarms in {:.1} h) |\n",
            config.long_s, s.long_per_hour, healthy.long_alarms, healthy.long_bogie_hours
        ));
    }
    let [recorded, predicted] = healthy.blocks_monitored;
    let blocks = recorded + predicted + healthy.blocks_unmonitored + healthy.blocks_transient;
    if blocks > 0 {
        out.push_str(&format!(
            "| healthy running monitored (sequential blocks at recorded or predicted speeds) | {} (predicted {}) |\n",
            pct(recorded + predicted, blocks),
            pct(predicted, blocks)
        ));
        out.push_str(&format!(
            "| of the healthy running, left out as transients (blocks no damper fault explains) | {} |\n",
            pct(healthy.blocks_transient, blocks)
        ));
        if predicted > 0 {
            out.push_str(&format!(
                "| of the false alarms, at predicted speeds | {} |\n",
                healthy.predicted_alarms
            ));
        }
    }
    let missed: Vec<_> = result
        .faulty
        .iter()
        .filter(|f| f.severe() && !f.end_to_end())
        .collect();
    if !missed.is_empty() {
        out.push_str("\nThe faults with remaining damping ≤ 0.5 not found end to end:\n\n| vehicle | condition | damper | remaining | onset | delay | finding |\n| --- | --- | --- | --- | --- | --- | --- |\n");
        for f in missed {
            let condition = result
                .vehicles
                .iter()
                .find(|v| v.vehicle == f.vehicle)
                .map_or("", |v| v.condition.as_str());
            let delay = f
                .delay_s
                .map_or_else(|| "not detected".to_string(), |d| format!("{d:.1} s"));
            let finding = match (f.found, f.no_single_damper) {
                (Some((d, r)), _) => format!("{d}, {r:.2} left"),
                (None, true) => "no single damper".to_string(),
                (None, false) => "none".to_string(),
            };
            out.push_str(&format!(
                "| {} | {condition} | {} | {:.2} | {:.1} s | {delay} | {finding} |\n",
                f.vehicle, f.damper, f.remaining, f.onset_s
            ));
        }
    }
    let alarmed: Vec<_> = result
        .vehicles
        .iter()
        .filter(|v| !v.false_alarms.is_empty())
        .collect();
    if !alarmed.is_empty() {
        out.push_str("\nThe vehicles with false alarms (bogie, fresh or long recording, time from the recording's start):\n\n| vehicle | condition | noise | false alarms |\n| --- | --- | --- | --- |\n");
        for v in alarmed {
            let alarms: Vec<String> = v
                .false_alarms
                .iter()
                .map(|(b, fresh, t)| {
                    format!("{b} {} {t:.0} s", if *fresh { "fresh" } else { "long" })
                })
                .collect();
            out.push_str(&format!(
                "| {} | {} | {:.1} % | {} |\n",
                v.vehicle,
                v.condition,
                100.0 * v.noise,
                alarms.join(", ")
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_severity_error_is_a_mean_and_a_sample_sd() {
        let (m, sd) = mean_sd([0.1, -0.1, 0.3].into_iter());
        assert!((m - 0.1).abs() < 1e-15);
        assert!((sd - 0.2).abs() < 1e-15, "{sd}");
        assert!(mean_sd(std::iter::empty()).0.is_nan());
        assert!(mean_sd([1.0].into_iter()).1.is_nan());
    }

    fn frames(n: usize, scale: f64) -> Vec<railfdi_detect::Frame> {
        (0..n)
            .map(|k| railfdi_detect::Frame {
                bounce_mps2: scale * (k as f64 * 0.37).sin(),
                pitch_radps2: -2.0 * scale * (k as f64 * 0.11).cos(),
                roll_radps2: 0.5 * scale * (k as f64 * 0.05).sin(),
                speed_mps: 50.0,
            })
            .collect()
    }

    #[test]
    fn a_sensor_floor_is_read_once_and_the_same_in_every_recording() {
        let reference = [frames(10_000, 1.0), frames(10_000, 3.0)];
        let floor = SensorFloor::from_peaks(0.1, &reference);
        for (b, scale) in [(0, 1.0), (1, 3.0)] {
            for (c, amp) in [1.0, 2.0, 0.5].into_iter().enumerate() {
                let want = 0.1 * scale * amp;
                assert!((floor.sigma[b][c] - want).abs() < 1e-3 * want);
            }
        }
        // a recording of ten times the level gets the same noise: the
        // difference from its clean frames has the floor's deviations
        let clean = [frames(40_000, 10.0), frames(40_000, 10.0)];
        let mut noisy = clean.clone();
        floor.apply(&mut noisy, 7);
        for b in 0..2 {
            let sd = |get: fn(&railfdi_detect::Frame) -> f64| {
                let n = clean[b].len() as f64;
                (noisy[b]
                    .iter()
                    .zip(&clean[b])
                    .map(|(x, y)| (get(x) - get(y)).powi(2))
                    .sum::<f64>()
                    / n)
                    .sqrt()
            };
            let got = [
                sd(|f| f.bounce_mps2),
                sd(|f| f.pitch_radps2),
                sd(|f| f.roll_radps2),
            ];
            for (c, (got, want)) in got.iter().zip(floor.sigma[b]).enumerate() {
                assert!((got - want).abs() < 0.02 * want, "{b} {c}: {got} {want}");
            }
            assert!(noisy[b]
                .iter()
                .zip(&clean[b])
                .all(|(x, y)| x.speed_mps == y.speed_mps));
        }
        // the seed decides the draw
        let mut again = clean.clone();
        floor.apply(&mut again, 7);
        assert_eq!(again, noisy);
        let mut other = clean.clone();
        floor.apply(&mut other, 8);
        assert_ne!(other[0][0], noisy[0][0]);
    }

    #[test]
    fn vehicles_are_drawn_from_their_own_streams() {
        let config = ShippedConfig::default();
        let a = draw_vehicles(&config);
        assert_eq!(a.len(), 32);
        assert_eq!(
            a.iter()
                .filter(|v| v.condition.varying_mps.is_some())
                .count(),
            8
        );
        let b = draw_vehicles(&ShippedConfig {
            vehicles_per_condition: 2,
            ..config.clone()
        });
        // more vehicles leave the first ones as they were
        assert_eq!(a[3].params, b[3].params);
        assert_eq!(a[3].noise, b[3].noise);
        assert!(a.iter().all(|v| v.noise <= config.max_noise));
        assert_ne!(a[0].params, a[1].params);
    }
}
