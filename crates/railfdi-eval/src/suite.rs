//! The Monte Carlo scenario suite of SPEC §7: every detector scored on the
//! same simulated runs.
//!
//! Operating conditions are a grid of constant speeds, tracks
//! ([`SuiteTrack`]: the catalogue's spectra and tracks outside it) and
//! damper laws. For each condition the detectors are calibrated for a
//! fleet: thresholds for a target false-alarm rate on healthy running of
//! many vehicles (runs of the suite's length, each with its own
//! manufacturing spread, noise level and track), and fault signatures
//! simulated on the nominal vehicle for both bogies at 75/50/25/0 %. By
//! default ([`CalibrationMode::Vehicle`]) each vehicle then learns its own
//! healthy mean from a minute of its own running, as after installation,
//! and keeps the nominal vehicle's noise scale and threshold; its blind
//! signatures (on the track identified from a healthy recording) get the
//! sensor noise read off that running's floor, as `railfdi calibrate`
//! gives them the recording's. With
//! [`CalibrationMode::Fleet`] one fleet calibration serves every vehicle. Each run then
//! draws a condition, a fault (any damper of either bogie at one of the
//! levels, onset at 5 s) or none, a sensor-noise level in [0, max], a
//! manufacturing spread of every primary spring and damper (uniform within
//! ±spread), and a track seed. Every detector watches the faulty bogie
//! (both bogies on healthy runs). Runs are independent and seeded by their
//! number, so results do not depend on the number of threads.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use railfdi_detect::sequential::{SequentialCalibration, SequentialConfig, Statistic};
use railfdi_detect::{
    Calibration, DetectError, Detector, DetectorConfig, DetectorKind, DetectorSet, DetectorSpec,
    Frame, IndicatorSeries, Prefilter, Rule, SignatureFamily, Signatures, SpreadMap, WindowMonitor,
    DEFAULT_SPREAD_RIDGE,
};
use railfdi_sim::{
    identify_excitation, IdentifyConfig, MakeDetector, NoiseEstimateBase, NoiseResponse, Scenario,
    SignatureRuns, SpreadRuns,
};
use railfdi_track::{
    Generator, InputVariant, ProfileConfig, RailJoints, SpeedProfile, TrackFeatures, TrackSpectrum,
};
use railfdi_vehicle::{
    Bogie, Corner, DamperLaw, FaultSchedule, NoiseScale, SensorNoise, VehicleParams,
};

use crate::error::EvalError;
pub use crate::tracks::SuiteTrack;

/// A detector as the suite runs it.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// Name in the tables.
    pub name: String,
    /// Which built-in with which configuration.
    pub spec: DetectorSpec,
}

impl Variant {
    /// Builds a fresh detector.
    pub fn build(&self) -> Result<Box<dyn Detector>, DetectError> {
        self.spec.build()
    }
}

/// The five built-ins with their thesis prefilters, and the CCF coefficient
/// with a 20-60 Hz band-pass instead of the notch (SPEC §5).
pub fn default_variants() -> Vec<Variant> {
    let mut v: Vec<Variant> = DetectorKind::ALL
        .into_iter()
        .map(|kind| Variant {
            name: kind.name().to_string(),
            spec: DetectorSpec::with_default_prefilter(kind, DetectorConfig::default()),
        })
        .collect();
    v.push(Variant {
        name: "ccf_coefficient_bandpass".into(),
        spec: DetectorSpec {
            kind: DetectorKind::CcfCoefficient,
            config: DetectorConfig {
                prefilter: Prefilter::BandPass {
                    low_hz: 20.0,
                    high_hz: 60.0,
                },
                ..DetectorConfig::default()
            },
        },
    });
    v
}

/// Size and ranges of a suite.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteConfig {
    /// Constant speeds of the grid, m/s.
    pub speeds_mps: Vec<f64>,
    /// A varying-speed condition per spectrum and damper law, its speed
    /// wandering within this range, m/s (`None`: constant speeds only).
    pub varying_speed_mps: Option<(f64, f64)>,
    /// Tracks of the grid.
    pub tracks: Vec<SuiteTrack>,
    /// Damper laws of the grid.
    pub dampers: Vec<DamperLaw>,
    /// Runs in all (faulty and healthy).
    pub runs: usize,
    /// Share of healthy runs.
    pub healthy_fraction: f64,
    /// Fault levels (remaining damping).
    pub levels: Vec<f64>,
    /// Largest sensor noise, fraction of each channel's peak.
    pub max_noise: f64,
    /// Manufacturing spread of primary springs and dampers, ± fraction.
    pub spread: f64,
    /// Healthy running per condition for the thresholds, s.
    pub calibration_s: f64,
    /// Length of each faulty run, s.
    pub run_s: f64,
    /// Length of each healthy run, s (>= `run_s`): healthy running is
    /// where the false-alarm rate is measured, and longer runs give it more
    /// hours for little simulation.
    pub healthy_run_s: f64,
    /// Fault onset, s.
    pub onset_s: f64,
    /// Target false alarms per hour.
    pub false_alarms_per_hour: f64,
    /// Speed whose calibration the robustness table reuses at the others.
    pub reference_speed_mps: f64,
    /// Seed of the run draws.
    pub seed: u64,
    /// How each run's detector is calibrated.
    pub calibration: CalibrationMode,
    /// Alarm rule of every detector.
    pub rule: Rule,
    /// A sequential statistic ([`railfdi_detect::sequential`]) that decides
    /// instead of the rule (the GLR with the blind signatures): fitted on
    /// each vehicle's own healthy running in [`CalibrationMode::Vehicle`]
    /// (which must then be at least [`MIN_SEQUENTIAL_HEALTHY_S`]), on the
    /// fleet's in [`CalibrationMode::Fleet`].
    pub sequential: Option<Statistic>,
    /// Length of the resampled healthy stream of each sequential
    /// threshold, blocks.
    pub resampled_blocks: usize,
    /// Consecutive blocks per run of the moving block bootstrap of each
    /// sequential threshold (1: blocks resampled independently;
    /// [`SequentialConfig::bootstrap_run_blocks`]).
    pub bootstrap_run_blocks: usize,
    /// Hold each run of that resampling at one speed
    /// ([`SequentialConfig::speed_held`]).
    pub bootstrap_speed_held: bool,
    /// Also score the CCF coefficient's decisions (the immediate,
    /// persistence and CUSUM rules and the three sequential statistics,
    /// each fitted on the vehicle's own healthy running) at each of
    /// [`TRADEOFF_TARGETS`], for the
    /// delay/false-alarm trade-off ([`CalibrationMode::Vehicle`] with at
    /// least [`MIN_SEQUENTIAL_HEALTHY_S`] of own running).
    pub tradeoff: bool,
    /// Simulated vehicles, their primary springs and dampers spread within
    /// `±spread`, on which each condition fits the [`SpreadMap`] that
    /// carries a vehicle's own healthy offset into its blind signatures
    /// ([`CalibrationMode::Vehicle`]; 0: no map, the nominal signatures).
    pub spread_vehicles: usize,
    /// Length of each spread vehicle's runs, s (at least
    /// [`railfdi_sim::MIN_SPREAD_RUN_S`]; default [`SUITE_SPREAD_RUN_S`],
    /// half of `railfdi calibrate`'s [`railfdi_sim::SPREAD_RUN_S`]). The
    /// spread vehicles are most of a condition's calibration, and their
    /// cost is proportional to this.
    pub spread_run_s: f64,
    /// Seconds at the start of each blind signature run over which a
    /// vehicle's own sensor noise is read, the clean whole runs serving
    /// as control variate ([`SignatureRuns::estimated_signatures_of`]);
    /// `None`: the whole runs with the noise, as `railfdi calibrate`
    /// makes them. With [`BlindNoise::Fitted`], the part the noise's effect
    /// is fitted over (`None`: the whole runs).
    pub noise_estimate_s: Option<f64>,
    /// How each vehicle's blind signatures get its own sensor noise
    /// ([`CalibrationMode::Vehicle`]).
    pub blind_noise: BlindNoise,
    /// First seed of the sensor noise added to the blind signature runs
    /// (with [`BlindNoise::Drawn`], run `r`, family speed `k`:
    /// `this + 16 r + k`; with [`BlindNoise::Fitted`], condition `c`'s
    /// speed `k`: `this - 1 - 16 c - k`; default [`SIGNATURE_NOISE_SEED`]). Another value
    /// draws that noise again and leaves every run, and every column but
    /// the blind ones, as it is: the scale of the blind readings' scatter
    /// from the noise alone.
    pub signature_noise_seed: u64,
}

/// How the suite gives each vehicle's blind signatures the sensor noise
/// read off its own healthy running.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BlindNoise {
    /// Each vehicle's noise drawn and added to the signature runs (over
    /// [`SuiteConfig::noise_estimate_s`] of each, the clean whole runs as
    /// control variate, or over the whole runs as `railfdi calibrate`
    /// does): one draw's scatter in every vehicle's signatures, and a pass
    /// over the runs per vehicle, most of a run's work.
    #[default]
    Drawn,
    /// The noise's effect on every signature fitted once per condition,
    /// speed and bogie from antithetic pairs of draws per channel at the
    /// suite's highest noise level ([`SignatureRuns::noise_response`]),
    /// then read at each vehicle's noise: no pass over the runs per
    /// vehicle, and no one draw's scatter. Not the default: where the
    /// noise moves the CCF coefficient's signatures by several times their
    /// scatter (20 m/s on the FRA/ERRI tracks) the fit's own error, shared
    /// by every vehicle of the condition, costs a few blind readings
    /// (BENCHMARKS.md, "Noisy signatures fitted once per condition").
    Fitted,
}

/// Default [`SuiteConfig::spread_run_s`], s: half of `railfdi
/// calibrate`'s. On the default suite the 12 spread vehicles' runs of
/// 10 s leave every share of `summary.csv` within a run or two of those
/// with 20 s (none differs at p < 0.05) for two thirds of the CPU time
/// (BENCHMARKS.md, "Noisy signatures from a part of each run").
pub const SUITE_SPREAD_RUN_S: f64 = 10.0;

/// Default [`SuiteConfig::noise_estimate_s`], s: with the 2 s window,
/// 5.8 s of rows of each 20 s signature run (settle 2.2 s). Over the default suite's
/// conditions it moves a blind reading about as much as another noise
/// seed for the whole runs does (BENCHMARKS.md, "Noisy signatures from a
/// part of each run").
pub const NOISE_ESTIMATE_S: f64 = 8.0;

/// The shortest own healthy running a vehicle's sequential decision is
/// fitted on, s (100 blocks of 2 s).
pub const MIN_SEQUENTIAL_HEALTHY_S: f64 = 200.0;

/// How the suite calibrates the detector of each run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CalibrationMode {
    /// Baseline and threshold from the healthy running of a fleet (vehicles
    /// with their own spread): one calibration for every vehicle, so the
    /// vehicle-to-vehicle spread widens the thresholds.
    Fleet,
    /// Each vehicle learns its own healthy mean from `healthy_s` seconds of
    /// its own running (as after installation or maintenance); the noise
    /// scale and threshold come from the nominal vehicle's calibration.
    Vehicle {
        /// Healthy running of the vehicle itself, s.
        healthy_s: f64,
    },
}

impl Default for SuiteConfig {
    fn default() -> Self {
        Self {
            speeds_mps: vec![20.0, 35.0, 50.0, 65.0, 80.0],
            varying_speed_mps: Some((30.0, 70.0)),
            tracks: crate::tracks::default_tracks(),
            dampers: vec![DamperLaw::Linear, DamperLaw::bilinear_thesis()],
            runs: 900,
            healthy_fraction: 0.2,
            levels: vec![0.75, 0.5, 0.25, 0.0],
            max_noise: 0.025,
            spread: 0.05,
            calibration_s: 300.0,
            run_s: 20.0,
            healthy_run_s: 120.0,
            onset_s: 5.0,
            false_alarms_per_hour: 0.01,
            reference_speed_mps: 50.0,
            seed: 1,
            calibration: CalibrationMode::Vehicle { healthy_s: 60.0 },
            rule: Rule::Immediate,
            sequential: None,
            resampled_blocks: 50_000,
            bootstrap_run_blocks: 1,
            bootstrap_speed_held: false,
            tradeoff: false,
            spread_vehicles: railfdi_sim::SPREAD_VEHICLES,
            spread_run_s: SUITE_SPREAD_RUN_S,
            noise_estimate_s: Some(NOISE_ESTIMATE_S),
            blind_noise: BlindNoise::Drawn,
            signature_noise_seed: SIGNATURE_NOISE_SEED,
        }
    }
}

impl SuiteConfig {
    /// The suite's sequential fit of `statistic` at `per_hour` target
    /// false alarms: its resampling settings on the library's defaults.
    fn sequential_config(&self, statistic: Statistic, per_hour: f64) -> SequentialConfig {
        SequentialConfig {
            statistic,
            false_alarms_per_hour: per_hour,
            resampled_blocks: self.resampled_blocks,
            bootstrap_run_blocks: self.bootstrap_run_blocks,
            speed_held: self.bootstrap_speed_held,
            ..SequentialConfig::default()
        }
    }

    /// Checks the suite's rules: at least one speed (each >= 10 m/s, the
    /// detectors' lowest), spectrum, damper law, level and run; levels in
    /// [0, 1); shares, noise and spread in range; at least 100 s of healthy
    /// running per condition for the thresholds (the extreme-value fit
    /// needs 20 blocks); a vehicle's own healthy running longer than one
    /// detector window plus its settle time; the fault onset inside a run;
    /// the reference speed on the grid.
    pub fn check(&self) -> Result<(), EvalError> {
        let bad = |field: &'static str, reason: String| Err(EvalError::Setting { field, reason });
        if self.speeds_mps.is_empty()
            || self
                .speeds_mps
                .iter()
                .any(|v| !(v.is_finite() && *v >= 10.0))
        {
            return bad(
                "speeds_mps",
                format!("need speeds of at least 10 m/s, got {:?}", self.speeds_mps),
            );
        }
        if let Some((lo, hi)) = self.varying_speed_mps {
            if !(lo.is_finite() && hi.is_finite() && lo >= 10.0 && hi > lo) {
                return bad(
                    "varying_speed_mps",
                    format!("need 10 <= low < high, got {lo}-{hi} m/s"),
                );
            }
        }
        if self.tracks.is_empty() {
            return bad("tracks", "no track".into());
        }
        for t in &self.tracks {
            if let Some(s) = t.base_spectrum() {
                s.validate()?;
            }
        }
        if self.dampers.is_empty() {
            return bad("dampers", "no damper law".into());
        }
        for d in &self.dampers {
            d.validate()?;
        }
        if self.runs == 0 {
            return bad("runs", "no runs".into());
        }
        if self.levels.is_empty() || self.levels.iter().any(|l| !(0.0..1.0).contains(l)) {
            return bad(
                "levels",
                format!(
                    "need remaining-damping levels in [0, 1), got {:?}",
                    self.levels
                ),
            );
        }
        for (field, v, hi) in [
            ("healthy_fraction", self.healthy_fraction, 1.0),
            ("max_noise", self.max_noise, 1.0),
            ("spread", self.spread, 0.5),
        ] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return bad(field, format!("must be in [0, {hi}], got {v}"));
            }
        }
        if !(self.calibration_s.is_finite() && self.calibration_s >= 100.0) {
            return bad(
                "calibration_s",
                format!("must be at least 100 s, got {}", self.calibration_s),
            );
        }
        let settle = DetectorConfig::default().timing().settle_s();
        if !(self.run_s.is_finite()
            && self.onset_s.is_finite()
            && self.onset_s >= 0.0
            && self.run_s > self.onset_s + settle)
        {
            return bad(
                "onset_s",
                format!(
                    "the onset {} s must leave more than {settle} s of the {} s run",
                    self.onset_s, self.run_s
                ),
            );
        }
        if !(self.healthy_run_s.is_finite() && self.healthy_run_s >= self.run_s) {
            return bad(
                "healthy_run_s",
                format!(
                    "healthy runs of {} s must be at least as long as the {} s runs",
                    self.healthy_run_s, self.run_s
                ),
            );
        }
        if let (Some(_), CalibrationMode::Vehicle { healthy_s }) =
            (self.sequential, self.calibration)
        {
            if healthy_s.is_nan() || healthy_s < MIN_SEQUENTIAL_HEALTHY_S {
                return bad("calibration", format!("a sequential decision fitted on a vehicle's own healthy running needs at least {MIN_SEQUENTIAL_HEALTHY_S} s of it, got {healthy_s} s"));
            }
        }
        if self.tradeoff
            && !matches!(self.calibration, CalibrationMode::Vehicle { healthy_s } if healthy_s >= MIN_SEQUENTIAL_HEALTHY_S)
        {
            return bad("tradeoff", format!("the trade-off fits each vehicle's decisions on its own healthy running: needs the vehicle calibration mode with at least {MIN_SEQUENTIAL_HEALTHY_S} s"));
        }
        if self.spread_vehicles == 1 {
            return bad(
                "spread_vehicles",
                "one vehicle fits no map: need 0 (none) or at least 2".into(),
            );
        }
        let shortest = railfdi_sim::MIN_SPREAD_RUN_S;
        if !(self.spread_run_s.is_finite() && self.spread_run_s >= shortest) {
            return bad(
                "spread_run_s",
                format!(
                    "{} s; a spread vehicle's run needs at least {shortest} s",
                    self.spread_run_s
                ),
            );
        }
        if let Some(t) = self.noise_estimate_s {
            if !(t.is_finite() && t > 0.0 && t <= self.run_s) {
                return bad(
                    "noise_estimate_s",
                    format!(
                        "{t} s; must be > 0 and at most a signature run's {} s",
                        self.run_s
                    ),
                );
            }
        }
        if self.bootstrap_run_blocks == 0 {
            return bad("bootstrap_run_blocks", "must be >= 1".into());
        }
        if self.resampled_blocks < railfdi_detect::sequential::MIN_RESAMPLED_BLOCKS {
            return bad(
                "resampled_blocks",
                format!(
                    "need at least {}, got {}",
                    railfdi_detect::sequential::MIN_RESAMPLED_BLOCKS,
                    self.resampled_blocks
                ),
            );
        }
        if let CalibrationMode::Vehicle { healthy_s } = self.calibration {
            if !(healthy_s.is_finite() && healthy_s > settle) {
                return bad("calibration", format!("a vehicle's own healthy running must exceed one window and its settle time ({settle} s), got {healthy_s} s"));
            }
        }
        if !(self.false_alarms_per_hour.is_finite() && self.false_alarms_per_hour > 0.0) {
            return bad(
                "false_alarms_per_hour",
                format!("must be finite and > 0, got {}", self.false_alarms_per_hour),
            );
        }
        if !self.speeds_mps.contains(&self.reference_speed_mps) {
            return bad(
                "reference_speed_mps",
                format!(
                    "{} m/s is not on the grid {:?}",
                    self.reference_speed_mps, self.speeds_mps
                ),
            );
        }
        self.rule.validate()?;
        Ok(())
    }
}

/// One operating condition of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// Speed, m/s: the constant speed, or for a varying speed the middle
    /// of its range (where its signatures are simulated and its track is
    /// identified).
    pub speed_mps: f64,
    /// The track family.
    pub track: SuiteTrack,
    /// Its spectrum at this condition ([`SuiteTrack::resolve`]).
    pub spectrum: TrackSpectrum,
    /// Its joints and defects.
    pub features: TrackFeatures,
    /// Damper law of all eight dampers.
    pub damper: DamperLaw,
    /// For a varying speed, its range, m/s: each run's speed wanders
    /// within it ([`Condition::scenario`]).
    pub varying_mps: Option<(f64, f64)>,
}

/// Sample rate of every simulated record of the suite, Hz.
pub const SAMPLE_RATE_HZ: f64 = 1000.0;

/// Seconds between the points of a varying speed profile.
pub const VARYING_STEP_S: f64 = 20.0;
/// Largest speed change between two points of a varying speed profile,
/// m/s (1 m/s² at most).
pub const VARYING_MAX_CHANGE_MPS: f64 = 20.0;

impl Condition {
    /// The scenario of this condition (nominal vehicle, healthy): the
    /// thesis's own time-domain scheme for the thesis spectrum at a
    /// constant speed, the spectral generator otherwise. A varying speed
    /// is piecewise linear through points [`VARYING_STEP_S`] apart, the
    /// first uniform in the range and each next within
    /// [`VARYING_MAX_CHANGE_MPS`] of the last (clamped to the range), drawn
    /// from `seed`.
    pub fn scenario(&self, duration_s: f64, seed: u64) -> Result<Scenario, EvalError> {
        let Some((lo, hi)) = self.varying_mps else {
            return self.steady_scenario(duration_s, seed);
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(7);
        let mut v = lo + (hi - lo) * rng.random::<f64>();
        let mut points = Vec::new();
        let mut t = 0.0;
        loop {
            points.push(railfdi_track::SpeedPoint {
                time_s: t,
                speed_mps: v,
            });
            if t >= duration_s {
                break;
            }
            t += VARYING_STEP_S;
            v = (v + VARYING_MAX_CHANGE_MPS * (2.0 * rng.random::<f64>() - 1.0)).clamp(lo, hi);
        }
        let steady = self.steady_scenario(duration_s, seed)?;
        Ok(Scenario {
            profile: ProfileConfig {
                features: steady.profile.features,
                ..ProfileConfig::new(self.spectrum, Generator::Spectral)
            },
            speed: SpeedProfile::Table(points),
            ..steady
        })
    }

    /// The scenario at the constant [`Condition::speed_mps`]: where a
    /// varying condition's signatures are simulated and its track
    /// identified (a steady stretch of the vehicle's running). Joints get
    /// a phase drawn from `seed`, so runs meet them at different places.
    pub fn steady_scenario(&self, duration_s: f64, seed: u64) -> Result<Scenario, EvalError> {
        let profile = if self.spectrum == TrackSpectrum::thesis_default() {
            ProfileConfig::thesis(self.speed_mps, SAMPLE_RATE_HZ)?
        } else {
            ProfileConfig::new(self.spectrum, Generator::Spectral)
        };
        let mut features = self.features;
        if let Some(j) = features.joints.as_mut() {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(8);
            *j = RailJoints {
                phase_m: j.pitch_m * rng.random::<f64>(),
                ..*j
            };
        }
        let profile = ProfileConfig {
            features,
            ..profile
        };
        Ok(Scenario {
            params: VehicleParams::default(),
            damper_law: self.damper,
            measured: None,
            faults: FaultSchedule::healthy(),
            profile,
            variant: InputVariant::Consistent,
            speed: SpeedProfile::Constant {
                speed_mps: self.speed_mps,
            },
            noise: None,
            duration_s,
            sample_rate_hz: SAMPLE_RATE_HZ,
            seed,
        })
    }
}

/// A detector calibrated for one condition, per bogie.
#[derive(Debug, Clone)]
struct Calibrated {
    /// From the fleet's healthy running: where a run has no own healthy
    /// running ([`CalibrationMode::Fleet`]), or the condition is the
    /// reference of another (`None` otherwise, its healthy running not
    /// simulated).
    fleet: Option<[Calibration; 2]>,
    /// From the nominal vehicle's healthy running.
    nominal: [Calibration; 2],
    /// Simulated on the condition's true track (the upper bound), over
    /// the condition's speeds ([`signature_speeds`]).
    signatures: [SignatureFamily; 2],
    /// Simulated on the track identified from the nominal vehicle's
    /// healthy running (what a user has), over the same speeds, without
    /// sensor noise: the fleet's (a vehicle with its own healthy running
    /// gets them with its own noise, [`BlindRuns::families`]).
    blind: [SignatureFamily; 2],
    /// The sequential decision of [`CalibrationMode::Fleet`], from the
    /// fleet's healthy running.
    sequential: Option<[SequentialCalibration; 2]>,
    /// Per bogie, how a vehicle's healthy offset carries into its blind
    /// signatures, fitted at the condition's speed on vehicles spread
    /// within the suite's tolerance on the identified track.
    spread: Option<[SpreadMap; 2]>,
}

/// A damper fault of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunFault {
    /// The faulty damper's bogie.
    pub bogie: Bogie,
    /// Its corner.
    pub corner: Corner,
    /// Remaining damping fraction.
    pub remaining: f64,
}

/// A corner and a remaining damping fraction: a fault on the monitored
/// bogie, or what isolation found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerLevel {
    /// The corner.
    pub corner: Corner,
    /// Remaining damping fraction.
    pub remaining: f64,
}

/// What a detector did with the calibration of the reference speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceOutcome {
    /// Alarms over the run.
    pub alarms: usize,
    /// Alarms before the onset.
    pub early_alarms: usize,
    /// First alarm after the onset, s after it.
    pub delay_s: Option<f64>,
    /// Isolated corner.
    pub isolated: Option<Corner>,
}

/// One drawn run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Run number.
    pub id: usize,
    /// Index into the conditions.
    pub condition: usize,
    /// The fault, if any.
    pub fault: Option<RunFault>,
    /// Sensor noise level (fraction of peak).
    pub noise: f64,
    /// Track seed.
    pub seed: u64,
    /// Manufacturing factors of stiffness and damping per corner.
    pub stiffness: [f64; 8],
    /// Damping factors per corner.
    pub damping: [f64; 8],
}

/// What one detector did on one bogie of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Run number.
    pub run: usize,
    /// Variant index.
    pub variant: usize,
    /// Condition index.
    pub condition: usize,
    /// Monitored bogie.
    pub bogie: Bogie,
    /// True fault on this bogie.
    pub fault: Option<CornerLevel>,
    /// Alarms (rising edges) over the whole run.
    pub alarms: usize,
    /// Alarms before the onset (false alarms on a faulty run, all alarms on
    /// a healthy one).
    pub early_alarms: usize,
    /// First alarm after the onset, s after it.
    pub delay_s: Option<f64>,
    /// Largest statistic from one window after the onset to the end (the
    /// ROC score).
    pub score: f64,
    /// Isolated corner and remaining fraction (from the mean indicators
    /// from the detector's settle time after the onset on).
    pub isolated: Option<CornerLevel>,
    /// The same with blind signatures: simulated on the track identified
    /// from a healthy recording, not on the condition's true spectrum.
    pub isolated_blind: Option<CornerLevel>,
    /// With the calibration and signatures of the reference speed.
    pub reference: Option<ReferenceOutcome>,
    /// The trade-off points of this run ([`SuiteConfig::tradeoff`]).
    pub tradeoff: Vec<TradeOffPoint>,
}

/// What one decision did on one run at one target false-alarm rate, for
/// the delay/false-alarm trade-off.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeOffPoint {
    /// The decision: `immediate` or a sequential statistic.
    pub decision: String,
    /// Target false alarms per hour it was calibrated for.
    pub target_per_hour: f64,
    /// Alarms over the run.
    pub alarms: usize,
    /// Alarms before the onset.
    pub early_alarms: usize,
    /// First alarm after the onset, s after it.
    pub delay_s: Option<f64>,
}

/// Target rates of the trade-off, per hour.
pub const TRADEOFF_TARGETS: [f64; 4] = [0.01, 0.1, 1.0, 10.0];

/// How long the trade-off's persistence rule wants the statistic above its
/// threshold, s (a quarter of the default window).
pub const TRADEOFF_PERSISTENCE_S: f64 = 0.5;

/// The drift of the trade-off's per-window CUSUM rule, σ: at the top of the
/// healthy largest |z| of nine correlated indicators (mostly 1.5-2.5), so
/// the CUSUM leaves 0 now and then on healthy running and its block maxima
/// can be fitted, and well below a 50 % fault's (a drift inside the healthy
/// range makes the CUSUM grow without bound on healthy running, a drift
/// above every healthy value leaves nothing to fit).
pub const TRADEOFF_CUSUM_DRIFT: f64 = 2.5;

/// Everything a suite produced.
#[derive(Debug, Clone)]
pub struct SuiteResult {
    /// The configuration.
    pub config: SuiteConfig,
    /// Detector variants.
    pub variants: Vec<Variant>,
    /// Conditions of the grid.
    pub conditions: Vec<Condition>,
    /// The runs drawn.
    pub runs: Vec<RunSpec>,
    /// Outcomes, sorted by run, bogie and variant.
    pub outcomes: Vec<Outcome>,
    /// `thresholds[condition][variant]`: the threshold each bogie's
    /// detector ran with (the fleet's, or the nominal vehicle's when each
    /// vehicle learns its own mean), on the rule's statistic; with a
    /// sequential decision the fleet's, NaN where each vehicle fitted its
    /// own.
    pub thresholds: Vec<Vec<[f64; 2]>>,
}

/// Progress of a suite, for a progress bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// A condition has been calibrated (`done` of `total`).
    Calibrated {
        /// Done so far.
        done: usize,
        /// In all.
        total: usize,
    },
    /// A run has been scored.
    Ran {
        /// Done so far.
        done: usize,
        /// In all.
        total: usize,
    },
}

/// The grid of conditions of a configuration.
pub fn conditions(config: &SuiteConfig) -> Vec<Condition> {
    let mut out = Vec::new();
    for track in &config.tracks {
        for damper in &config.dampers {
            let speeds = config.speeds_mps.iter().map(|v| (*v, None));
            let varying = config
                .varying_speed_mps
                .map(|(lo, hi)| (0.5 * (lo + hi), Some((lo, hi))));
            for (speed_mps, varying_mps) in speeds.chain(varying) {
                let (spectrum, features) = track.resolve(config.seed, out.len());
                out.push(Condition {
                    speed_mps,
                    track: *track,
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

/// Draws the runs: conditions in turn, a fault or none, noise, spread,
/// seed, each from the run's own seeded stream.
pub fn draw_runs(config: &SuiteConfig, conditions: usize) -> Vec<RunSpec> {
    (0..config.runs)
        .map(|id| {
            let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
            rng.set_stream(id as u64 + 1);
            let healthy = rng.random::<f64>() < config.healthy_fraction;
            let bogie = if rng.random::<bool>() {
                Bogie::Leading
            } else {
                Bogie::Trailing
            };
            let corner = Corner::ALL[rng.random_range(0..4)];
            let level = config.levels[rng.random_range(0..config.levels.len())];
            let (stiffness, damping) = spread_factors(&mut rng, config.spread);
            RunSpec {
                id,
                condition: id % conditions,
                fault: (!healthy).then_some(RunFault {
                    bogie,
                    corner,
                    remaining: level,
                }),
                noise: config.max_noise * rng.random::<f64>(),
                seed: 10_000 + id as u64,
                stiffness,
                damping,
            }
        })
        .collect()
}

/// Manufacturing factors of the eight primary springs and dampers, each
/// uniform within `1 ± spread`.
fn spread_factors(rng: &mut ChaCha8Rng, spread: f64) -> ([f64; 8], [f64; 8]) {
    let mut factor = || 1.0 + spread * (2.0 * rng.random::<f64>() - 1.0);
    let stiffness = std::array::from_fn(|_| factor());
    let damping = std::array::from_fn(|_| factor());
    (stiffness, damping)
}

fn calibrate(
    config: &SuiteConfig,
    variants: &[Variant],
    condition: &Condition,
    index: usize,
    with_fleet: bool,
) -> Result<(Vec<Calibrated>, BlindRuns), EvalError> {
    let seed = 1_000_000 + 1000 * index as u64;
    // healthy running of the fleet: runs of the same length as the suite's,
    // each a vehicle with its own spread and noise level
    let pieces = if with_fleet {
        (config.calibration_s / config.run_s).ceil().max(1.0) as usize
    } else {
        0
    };
    let healthy: Vec<[Vec<Frame>; 2]> = (0..pieces)
        .map(|k| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(k as u64 + 1);
            let (stiffness, damping) = spread_factors(&mut rng, config.spread);
            let spec = RunSpec {
                id: k,
                condition: index,
                fault: None,
                noise: config.max_noise * rng.random::<f64>(),
                seed: seed + 100 + k as u64,
                stiffness,
                damping,
            };
            simulate_for(config, condition, &spec, config.run_s, spec.seed, 0.0)
        })
        .collect::<Result<_, _>>()?;
    let nominal_run = Scenario {
        noise: Some(SensorNoise {
            level: config.max_noise / 2.0,
            scale: NoiseScale::Peak,
            seed: 0,
        }),
        ..condition.scenario(config.calibration_s, seed + 5)?
    }
    .simulate()?;
    // blind: the track as identified from the nominal vehicle's healthy
    // recording at the condition's own speeds (at a varying speed, each
    // 4 s segment at its own speed)
    let identified = identify_excitation(
        &nominal_run[0],
        SAMPLE_RATE_HZ,
        &VehicleParams::default().check()?,
        Bogie::Leading,
        &IdentifyConfig::default(),
    )?;
    // signature runs at each speed of the family, on the true and on the
    // identified track; the condition's own speed with the seeds it has
    // always had, the others with seeds of their own
    let speeds = signature_speeds(condition);
    // per speed: the blind leading and trailing runs, then the true ones,
    // all simulated together (one fault's runs at every speed and on both
    // tracks share a simulator)
    let mut requests = Vec::with_capacity(4 * speeds.len());
    for (k, v) in speeds.iter().enumerate() {
        let seeds = if *v == condition.speed_mps {
            [seed + 10, seed + 50, seed + 70, seed + 90]
        } else {
            let s = FAMILY_SEED + 100_000 * index as u64 + 100 * k as u64;
            [s, s + 20, s + 40, s + 60]
        };
        let at_speed = Condition {
            speed_mps: *v,
            varying_mps: None,
            ..condition.clone()
        };
        let sig_base = at_speed.steady_scenario(config.run_s, seeds[0])?;
        let blind_base = Scenario {
            profile: identified.profile_config(),
            measured: None,
            seed: seeds[2],
            ..sig_base.clone()
        };
        requests.extend(both_bogies(blind_base, seeds[3]));
        requests.extend(both_bogies(sig_base, seeds[1]));
    }
    let mut sig_runs = Vec::with_capacity(speeds.len());
    let mut blind_runs = Vec::with_capacity(speeds.len());
    let mut all = SignatureRuns::simulate_many(&requests, &config.levels)?.into_iter();
    while let (Some(bl), Some(bt), Some(sl), Some(st)) =
        (all.next(), all.next(), all.next(), all.next())
    {
        blind_runs.push([bl, bt]);
        sig_runs.push([sl, st]);
    }
    // vehicles spread within the tolerance, on the identified track at
    // the condition's own speed
    let spread_runs = if config.spread_vehicles > 0 && config.spread > 0.0 {
        let base = spread_base(config, condition, identified.profile_config(), seed + 200)?;
        let bogie = |bogie: Bogie, s: u64| {
            SpreadRuns::simulate(
                &Scenario {
                    seed: s,
                    ..base.clone()
                },
                bogie,
                &config.levels,
                config.spread,
                config.spread_vehicles,
                s,
            )
        };
        Some([
            bogie(Bogie::Leading, seed + 200)?,
            bogie(Bogie::Trailing, seed + 300)?,
        ])
    } else {
        None
    };
    let own_speed = speeds
        .iter()
        .position(|v| *v == condition.speed_mps)
        .unwrap_or(0);
    let family = |runs: &[[SignatureRuns; 2]],
                  b: usize,
                  make: &dyn Fn() -> Result<Box<dyn Detector>, DetectError>|
     -> Result<SignatureFamily, EvalError> {
        let members = runs
            .iter()
            .map(|r| r[b].signatures(make))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(SignatureFamily::new(speeds.clone(), members)?)
    };
    // with noise estimated against the clean runs, their moments serve
    // for the clean blind families too (one pass over the runs)
    let fitted = config.blind_noise == BlindNoise::Fitted
        && matches!(config.calibration, CalibrationMode::Vehicle { .. });
    let makes: Vec<_> = variants.iter().map(|v| move || v.build()).collect();
    let makes: Vec<&MakeDetector<'_>> = makes.iter().map(|m| m as &MakeDetector<'_>).collect();
    let bases = match (config.noise_estimate_s, fitted) {
        (Some(prefix_s), _) => Some(prefix_s),
        // fitted over the whole runs
        (None, true) => Some(config.run_s),
        (None, false) => None,
    }
    .map(|prefix_s| {
        let base = |r: &SignatureRuns| r.noise_estimate_base(&makes, prefix_s);
        blind_runs
            .iter()
            .map(|[l, t]| Ok([base(l)?, base(t)?]))
            .collect::<Result<Vec<_>, EvalError>>()
    })
    .transpose()?;
    // the noise's effect, fitted at the highest level a vehicle has
    let responses = match (&bases, fitted) {
        (Some(bases), true) => {
            let level = if config.max_noise > 0.0 {
                config.max_noise
            } else {
                SuiteConfig::default().max_noise
            };
            let respond = |r: &SignatureRuns, base: &NoiseEstimateBase, k: usize| {
                let seed = config
                    .signature_noise_seed
                    .wrapping_sub(1 + 16 * index as u64 + k as u64);
                r.noise_response(base, &makes, peaks(&r.healthy).map(|p| level * p), seed)
            };
            Some(
                blind_runs
                    .iter()
                    .zip(bases)
                    .enumerate()
                    .map(|(k, ([l, t], [bl, bt]))| Ok([respond(l, bl, k)?, respond(t, bt, k)?]))
                    .collect::<Result<Vec<_>, EvalError>>()?,
            )
        }
        _ => None,
    };
    // clean blind signatures per speed and bogie, by variant
    let clean_blind: Option<Vec<[Vec<Signatures>; 2]>> = match &bases {
        Some(bases) => Some(
            bases
                .iter()
                .map(|[l, t]| Ok([l.clean_signatures()?, t.clean_signatures()?]))
                .collect::<Result<Vec<_>, EvalError>>()?,
        ),
        None => None,
    };
    let calibrated = variants
        .iter()
        .enumerate()
        .map(|(vi, v)| {
            let make = || v.build();
            let cal = |b: usize| -> Result<Calibration, DetectError> {
                let mut series = make()?.run(&healthy[0][b]);
                for piece in &healthy[1..] {
                    series.append(&make()?.run(&piece[b]))?;
                }
                Calibration::fit(&series, config.rule, config.false_alarms_per_hour)
            };
            let nominal = |b: usize| -> Result<Calibration, DetectError> {
                let series = make()?.run(&nominal_run[b]);
                Calibration::fit(&series, config.rule, config.false_alarms_per_hour)
            };
            let blind = match &clean_blind {
                Some(clean) => {
                    let of = |b: usize| {
                        let members = clean.iter().map(|c| c[b][vi].clone()).collect();
                        SignatureFamily::new(speeds.clone(), members)
                    };
                    [of(0)?, of(1)?]
                }
                None => [
                    family(&blind_runs, 0, &make)?,
                    family(&blind_runs, 1, &make)?,
                ],
            };
            // per condition only for the fleet; each vehicle fits its own
            let sequential = match (config.sequential, config.calibration) {
                (None, _) | (_, CalibrationMode::Vehicle { .. }) => None,
                (Some(statistic), CalibrationMode::Fleet) => {
                    let fit = |b: usize| -> Result<SequentialCalibration, DetectError> {
                        let mut series = make()?.run(&healthy[0][b]);
                        for piece in &healthy[1..] {
                            series.append(&make()?.run(&piece[b]))?;
                        }
                        SequentialCalibration::fit(
                            &series,
                            Some(&blind[b].at(condition.speed_mps)),
                            // fitted once per condition: the library's
                            // stream length, not the suite's
                            &SequentialConfig {
                                resampled_blocks: SequentialConfig::default().resampled_blocks,
                                ..config.sequential_config(statistic, config.false_alarms_per_hour)
                            },
                        )
                    };
                    Some([fit(0)?, fit(1)?])
                }
            };
            let spread = match &spread_runs {
                Some(runs) => {
                    let fit = |b: usize| -> Result<SpreadMap, EvalError> {
                        Ok(runs[b].map(&make, DEFAULT_SPREAD_RIDGE)?)
                    };
                    Some([fit(0)?, fit(1)?])
                }
                None => None,
            };
            Ok(Calibrated {
                fleet: if with_fleet {
                    Some([cal(0)?, cal(1)?])
                } else {
                    None
                },
                nominal: [nominal(0)?, nominal(1)?],
                signatures: [family(&sig_runs, 0, &make)?, family(&sig_runs, 1, &make)?],
                blind,
                sequential,
                spread,
            })
        })
        .collect::<Result<Vec<_>, EvalError>>()?;
    // the clean healthy run at the condition's own speed sets the floor
    let floor = [
        railfdi_sim::floor_density(&blind_runs[own_speed][0].healthy, SAMPLE_RATE_HZ)?,
        railfdi_sim::floor_density(&blind_runs[own_speed][1].healthy, SAMPLE_RATE_HZ)?,
    ];
    Ok((
        calibrated,
        BlindRuns {
            speeds,
            noisy: match (responses, bases) {
                (Some(responses), _) => NoisyBlind::Fitted(responses),
                (None, bases) => NoisyBlind::Drawn {
                    runs: blind_runs,
                    bases,
                },
            },
            floor,
            noise_seed: config.signature_noise_seed,
        },
    ))
}

/// Seeds of the family members away from a condition's own speed start
/// here (clear of the run and calibration seeds).
const FAMILY_SEED: u64 = 1_000_000_000;

/// The speeds a condition's fault signatures are simulated at: its
/// constant speed, or for a varying speed those a user would simulate over
/// the speeds the recording covers ([`railfdi_sim::signature_speeds_mps`]:
/// 30-70 m/s gives 30, 40, 50, 60, 70).
pub fn signature_speeds(condition: &Condition) -> Vec<f64> {
    match condition.varying_mps {
        None => vec![condition.speed_mps],
        Some((lo, hi)) => railfdi_sim::signature_speeds_mps(lo, hi)
            .into_iter()
            // the middle exactly, so it keeps the condition's seeds
            .map(|v| {
                if (v - condition.speed_mps).abs() < 1e-9 {
                    condition.speed_mps
                } else {
                    v
                }
            })
            .collect(),
    }
}

/// The signature runs of both bogies: the leading one's on `base`, the
/// trailing one's on `base` with seed `trailing_seed`.
fn both_bogies(base: Scenario, trailing_seed: u64) -> [(Scenario, Bogie); 2] {
    let trailing = Scenario {
        seed: trailing_seed,
        ..base.clone()
    };
    [(base, Bogie::Leading), (trailing, Bogie::Trailing)]
}

/// Frames of both bogies.
type BogieFrames = [Vec<Frame>; 2];

/// The frames of a run, and in [`CalibrationMode::Vehicle`] the
/// vehicle's own healthy running before it: one record, so the track goes
/// on and the sensor noise (scaled on the record's peak) is the same in
/// both parts.
fn simulate_run(
    config: &SuiteConfig,
    condition: &Condition,
    run: &RunSpec,
) -> Result<(BogieFrames, Option<BogieFrames>), EvalError> {
    let duration_s = match run.fault {
        Some(_) => config.run_s,
        None => config.healthy_run_s,
    };
    let lead_s = match config.calibration {
        CalibrationMode::Vehicle { healthy_s } => healthy_s,
        CalibrationMode::Fleet => 0.0,
    };
    let mut all = simulate_for(
        config,
        condition,
        run,
        lead_s + duration_s,
        run.seed,
        lead_s,
    )?;
    if lead_s == 0.0 {
        return Ok((all, None));
    }
    let cut = (lead_s * SAMPLE_RATE_HZ).round() as usize;
    let run_frames = [all[0].split_off(cut), all[1].split_off(cut)];
    Ok((run_frames, Some(all)))
}

/// Simulates `run` for `duration_s` with its fault (if any) at the
/// suite's onset plus `lead_s`.
fn simulate_for(
    config: &SuiteConfig,
    condition: &Condition,
    run: &RunSpec,
    duration_s: f64,
    seed: u64,
    lead_s: f64,
) -> Result<[Vec<Frame>; 2], EvalError> {
    let base = condition.scenario(duration_s, seed)?;
    let params = VehicleParams {
        primary_stiffness_factors: run.stiffness,
        primary_damping_factors: run.damping,
        ..VehicleParams::default()
    };
    let s = match run.fault {
        Some(f) => base.with_fault(f.bogie, f.corner, f.remaining, lead_s + config.onset_s)?,
        None => base,
    };
    Ok(Scenario {
        params,
        noise: (run.noise > 0.0).then_some(SensorNoise {
            level: run.noise,
            scale: NoiseScale::Peak,
            seed: 0,
        }),
        ..s
    }
    .simulate()?)
}

/// What one detector did on one series.
#[derive(Debug, Clone, PartialEq)]
struct Scored {
    alarms: usize,
    early_alarms: usize,
    delay_s: Option<f64>,
    score: f64,
    isolated: Option<CornerLevel>,
}

/// Alarm times of a series: from the sequential decision if there is one,
/// else from the per-window rule's monitor (one alarm per excursion either
/// way).
fn alarm_times(
    series: &IndicatorSeries,
    calibration: &Calibration,
    sequential: Option<&SequentialCalibration>,
) -> Result<Vec<f64>, EvalError> {
    Ok(match sequential {
        Some(q) => sequential_alarm_times(q, series)?,
        None => window_alarm_times(series, calibration, &mut |_, _| {})?,
    })
}

/// Alarm times of the per-window rule's monitor over a series, each row's
/// deviation handed to `each(row, deviation)` on the way
/// ([`WindowMonitor::scan_each`]).
fn window_alarm_times(
    series: &IndicatorSeries,
    calibration: &Calibration,
    each: &mut impl FnMut(usize, f64),
) -> Result<Vec<f64>, EvalError> {
    Ok(WindowMonitor::new(calibration.clone())?
        .scan_each(series, each)?
        .into_iter()
        .map(|a| a.time_s)
        .collect())
}

/// Alarm times of a sequential decision over a series.
fn sequential_alarm_times(
    q: &SequentialCalibration,
    series: &IndicatorSeries,
) -> Result<Vec<f64>, EvalError> {
    Ok(q.monitor()?
        .scan(series)?
        .iter()
        .filter_map(|e| e.as_alarm().map(|a| a.time_s))
        .collect())
}

fn score_one(
    config: &SuiteConfig,
    series: &IndicatorSeries,
    after: &AfterOnset,
    calibration: &Calibration,
    sequential: Option<&SequentialCalibration>,
    signatures: &SignatureFamily,
) -> Result<Scored, EvalError> {
    let onset = config.onset_s;
    // the largest deviation after the onset, from the monitor's own where
    // the per-window rule decides
    let from = onset + series.timing.settle_s();
    // the rows come in frame order, so those at `from` or later are the
    // rows from the first of them on
    let fs = series.timing.sample_rate_hz;
    let first = series.index.partition_point(|&i| i as f64 / fs < from);
    let mut score = 0.0f64;
    let mut scored = |r: usize, d: f64| {
        if r >= first {
            score = score.max(d);
        }
    };
    let alarms = match sequential {
        Some(q) => {
            for r in 0..series.len() {
                scored(r, calibration.baseline.largest_z(series.row(r)));
            }
            sequential_alarm_times(q, series)?
        }
        None => window_alarm_times(series, calibration, &mut scored)?,
    };
    let early_alarms = alarms.iter().filter(|t| **t < onset).count();
    let delay_s = alarms.iter().find(|t| **t >= onset).map(|t| t - onset);
    Ok(Scored {
        alarms: alarms.len(),
        early_alarms,
        delay_s,
        score,
        isolated: after.isolate(signatures, series)?,
    })
}

/// The mean of a run's rows from the fault's onset plus the detector's
/// settle time on: formed once for every family that isolates the run.
struct AfterOnset {
    from_s: f64,
    mean: Vec<f64>,
    rows: usize,
}

impl AfterOnset {
    fn of(series: &IndicatorSeries, onset_s: f64) -> Self {
        let from_s = onset_s + series.timing.settle_s();
        let (mean, rows) = series.mean_between(from_s, f64::INFINITY);
        Self { from_s, mean, rows }
    }

    /// What `family.isolate_after(series, onset_s)` finds, bit for bit
    /// (the same rows' mean against the signatures their speeds call
    /// for); `None` without a row after the onset.
    fn isolate(
        &self,
        family: &SignatureFamily,
        series: &IndicatorSeries,
    ) -> Result<Option<CornerLevel>, EvalError> {
        if self.rows == 0 {
            return Ok(None);
        }
        Ok(match family.over_rows(series, self.from_s, f64::INFINITY) {
            Some(signatures) => {
                let found = signatures.isolate(&self.mean)?;
                Some(CornerLevel {
                    corner: found.corner,
                    remaining: found.remaining,
                })
            }
            None => None,
        })
    }
}

/// The decisions of the trade-off: the per-window rules, with the
/// persistence of [`TRADEOFF_PERSISTENCE_S`] and the CUSUM drift of
/// [`TRADEOFF_CUSUM_DRIFT`], and each sequential statistic.
fn tradeoff_decisions(sample_rate_hz: f64) -> [Decision; 7] {
    [
        Decision::Window(Rule::Immediate),
        Decision::Window(Rule::Persistence {
            samples: (TRADEOFF_PERSISTENCE_S * sample_rate_hz).round().max(1.0) as usize,
        }),
        Decision::Window(Rule::Cusum {
            drift: TRADEOFF_CUSUM_DRIFT,
        }),
        Decision::Sequential(Statistic::Hotelling),
        Decision::Sequential(Statistic::ChiSquareCusum {
            allowance: Statistic::DEFAULT_ALLOWANCE,
        }),
        Decision::Sequential(Statistic::Mewma {
            smoothing: Statistic::DEFAULT_SMOOTHING,
        }),
        Decision::Sequential(Statistic::Glr),
    ]
}

/// A decision of the trade-off.
#[derive(Debug, Clone, Copy)]
enum Decision {
    /// A rule on each window's largest |z|.
    Window(Rule),
    /// A sequential statistic on one block per window.
    Sequential(Statistic),
}

/// The trade-off points of one run: the per-window rules and each
/// sequential statistic ([`tradeoff_decisions`]), fitted on the vehicle's
/// own healthy running `own` at each of [`TRADEOFF_TARGETS`].
fn tradeoff_points(
    config: &SuiteConfig,
    series: &IndicatorSeries,
    own: &IndicatorSeries,
    signatures: &Signatures,
) -> Result<Vec<TradeOffPoint>, EvalError> {
    let onset = config.onset_s;
    let mut out = Vec::new();
    for target in TRADEOFF_TARGETS {
        for decision in tradeoff_decisions(own.timing.sample_rate_hz) {
            let (name, alarms) = match decision {
                Decision::Window(rule) => match Calibration::fit(own, rule, target) {
                    Ok(c) => (rule.to_string(), alarm_times(series, &c, None)?),
                    // a CUSUM that never left 0 on this vehicle's running
                    // has no fitted threshold: the run is left out of the
                    // rule's row, whose hours say so
                    Err(DetectError::Calibration { .. }) => continue,
                    Err(e) => return Err(e.into()),
                },
                Decision::Sequential(st) => {
                    let fitted = SequentialCalibration::fit(
                        own,
                        Some(signatures),
                        &config.sequential_config(st, target),
                    );
                    match fitted {
                        Ok(q) => (st.to_string(), sequential_alarm_times(&q, series)?),
                        // a target the resampled healthy statistic cannot
                        // reach (runs held at one speed merge excursions):
                        // left out of the row as above
                        Err(DetectError::Calibration { .. }) => continue,
                        Err(e) => return Err(e.into()),
                    }
                }
            };
            out.push(TradeOffPoint {
                decision: name,
                target_per_hour: target,
                alarms: alarms.len(),
                early_alarms: alarms.iter().filter(|t| **t < onset).count(),
                delay_s: alarms.iter().find(|t| **t >= onset).map(|t| t - onset),
            });
        }
    }
    Ok(out)
}

/// The clean signature runs on the identified track of one condition,
/// shared by its variants: each vehicle's blind signatures are made from
/// them with the vehicle's own sensor noise, as `railfdi calibrate` makes
/// them from its healthy signature run.
struct BlindRuns {
    /// The family's speeds, m/s.
    speeds: Vec<f64>,
    /// What a vehicle's noisy signatures are made from.
    noisy: NoisyBlind,
    /// Floor density of each bogie's clean healthy run at the condition's
    /// speed ([`railfdi_sim::floor_density`]), against which a vehicle's
    /// recorded floor reads its sensor noise.
    floor: [[f64; 3]; 2],
    /// [`SuiteConfig::signature_noise_seed`].
    noise_seed: u64,
}

/// What a vehicle's noisy blind signatures are made from
/// ([`SuiteConfig::blind_noise`]).
enum NoisyBlind {
    /// Per speed and bogie, the noise's fitted effect.
    Fitted(Vec<[NoiseResponse; 2]>),
    /// Per speed and bogie, the runs the noise is drawn onto, and the
    /// clean moments a part's noise is estimated against
    /// ([`SuiteConfig::noise_estimate_s`]).
    Drawn {
        runs: Vec<[SignatureRuns; 2]>,
        bases: Option<Vec<[NoiseEstimateBase; 2]>>,
    },
}

/// The largest magnitude of each channel (bounce, pitch, roll) of
/// `frames`, as [`NoiseScale::Peak`] reads a record's.
fn peaks(frames: &[Frame]) -> [f64; 3] {
    frames.iter().fold([0.0_f64; 3], |[b, p, r], f| {
        [
            b.max(f.bounce_mps2.abs()),
            p.max(f.pitch_radps2.abs()),
            r.max(f.roll_radps2.abs()),
        ]
    })
}

/// Default [`SuiteConfig::signature_noise_seed`]: the seeds of the noise
/// added to a vehicle's blind signature runs start here (`+ 16 · run +
/// family member`), far from the runs' own seeds.
pub const SIGNATURE_NOISE_SEED: u64 = 2_000_000_000;

impl BlindRuns {
    /// The vehicle's blind signatures of every variant on bogie `b`: with
    /// the sensor noise of its own healthy recording `own` read off its
    /// floor ([`railfdi_sim::noise_above_floor`]) added to every run; the
    /// clean ones where none stands clear of the simulation's floor.
    fn families(
        &self,
        variants: &[Variant],
        clean: &[Calibrated],
        b: usize,
        own: &[Frame],
        run: usize,
    ) -> Result<Vec<SignatureFamily>, EvalError> {
        let recorded = railfdi_sim::floor_density(own, SAMPLE_RATE_HZ)?;
        let sigma = railfdi_sim::noise_above_floor(recorded, self.floor[b], SAMPLE_RATE_HZ);
        if sigma.iter().all(|s| *s == 0.0) {
            return Ok(clean.iter().map(|c| c.blind[b].clone()).collect());
        }
        self.with_sigma(variants, b, sigma, run)
    }

    fn with_sigma(
        &self,
        variants: &[Variant],
        b: usize,
        sigma: [f64; 3],
        run: usize,
    ) -> Result<Vec<SignatureFamily>, EvalError> {
        // every variant's signatures of a noisy copy of each speed's runs,
        // made as the run is read (the copy is never held)
        let makes: Vec<_> = variants.iter().map(|v| move || v.build()).collect();
        let makes: Vec<&MakeDetector<'_>> = makes.iter().map(|m| m as &MakeDetector<'_>).collect();
        let mut members: Vec<Vec<Signatures>> = variants
            .iter()
            .map(|_| Vec::with_capacity(self.speeds.len()))
            .collect();
        for k in 0..self.speeds.len() {
            let seed = self
                .noise_seed
                .wrapping_add(16 * run as u64)
                .wrapping_add(k as u64);
            let made = match &self.noisy {
                NoisyBlind::Fitted(responses) => responses[k][b].signatures_at(sigma)?,
                NoisyBlind::Drawn {
                    runs,
                    bases: Some(bases),
                } => runs[k][b].estimated_signatures_of(&bases[k][b], &makes, sigma, seed)?,
                NoisyBlind::Drawn { runs, bases: None } => {
                    runs[k][b].signatures_of(&makes, Some((sigma, seed)))?
                }
            };
            for (member, s) in members.iter_mut().zip(made) {
                member.push(s);
            }
        }
        members
            .into_iter()
            .map(|signatures| Ok(SignatureFamily::new(self.speeds.clone(), signatures)?))
            .collect()
    }
}

/// A condition's fleet calibration, which [`run_suite`] makes wherever a
/// run reads it.
fn fleet(c: &Calibrated) -> Result<&[Calibration; 2], EvalError> {
    c.fleet.as_ref().ok_or_else(|| EvalError::Setting {
        field: "calibration",
        reason: "a condition's fleet calibration was read but not made".into(),
    })
}

/// Every variant's detector in one set, the built-ins that share their
/// sums joined.
fn detector_set(variants: &[Variant]) -> Result<DetectorSet, EvalError> {
    let detectors = variants
        .iter()
        .map(|v| v.build())
        .collect::<Result<Vec<_>, _>>()?;
    Ok(DetectorSet::new(detectors))
}

/// What one variant's rows of a vehicle's own healthy running give a run.
struct OwnRows {
    /// The mean row: the vehicle's own healthy baseline.
    mean: Vec<f64>,
    /// The blind signatures those rows' speeds call for
    /// ([`SignatureFamily::over_rows`]).
    nominal: Option<Signatures>,
    /// The rows themselves, kept only where a decision is fitted on them
    /// (a sequential one, the trade-off).
    series: Option<IndicatorSeries>,
}

impl OwnRows {
    fn series(&self) -> Result<&IndicatorSeries, EvalError> {
        self.series.as_ref().ok_or_else(|| EvalError::Setting {
            field: "calibration",
            reason: "a vehicle's own healthy rows were read but not kept".into(),
        })
    }
}

/// Every variant's [`OwnRows`] of the own running `frames`, with the
/// blind families `blind` (one per variant). The rows are gathered as the
/// detectors give them and kept only if the suite fits a decision on
/// them; either way the mean and the signatures are the same bits as
/// [`IndicatorSeries::mean_between`] and [`SignatureFamily::over_rows`]
/// of the whole series.
fn own_rows(
    config: &SuiteConfig,
    variants: &[Variant],
    blind: &[SignatureFamily],
    frames: &[Frame],
) -> Result<Vec<OwnRows>, EvalError> {
    if blind.len() != variants.len() {
        return Err(EvalError::Setting {
            field: "calibration",
            reason: format!(
                "{} blind families for {} variants",
                blind.len(),
                variants.len()
            ),
        });
    }
    let mut set = detector_set(variants)?;
    let keep = config.sequential.is_some() || config.tradeoff;
    let mut series: Vec<Option<IndicatorSeries>> = Vec::with_capacity(variants.len());
    let mut means = Vec::with_capacity(variants.len());
    let mut weights = Vec::with_capacity(variants.len());
    for (k, family) in blind.iter().enumerate() {
        series.push(keep.then(|| {
            let mut s = IndicatorSeries::new(set.indicator_names(k).to_vec(), set.timing(k));
            s.reserve_rows(frames.len());
            s
        }));
        means.push(railfdi_detect::RowMean::new(set.indicator_names(k).len()));
        weights.push(family.row_weights());
    }
    set.push_many(frames, &mut |k, i, pushed| match pushed {
        Ok(Some(row)) => {
            means[k].add(row);
            weights[k].add(frames[i].speed_mps);
            if let Some(s) = &mut series[k] {
                s.push_row(i, frames[i].speed_mps, row);
            }
        }
        Ok(None) => {}
        Err(e) => {
            if let Some(s) = &mut series[k] {
                s.gaps.push((i, e));
            }
        }
    });
    series
        .into_iter()
        .zip(means)
        .zip(weights)
        .map(|((mut series, mean), weights)| {
            if let Some(s) = &mut series {
                s.frames = frames.len();
            }
            let (mean, rows) = mean.finish();
            if rows == 0 {
                return Err(EvalError::Setting {
                    field: "calibration",
                    reason: "the vehicle's healthy run is shorter than a window".into(),
                });
            }
            Ok(OwnRows {
                mean,
                nominal: weights.signatures(),
                series,
            })
        })
        .collect()
}

/// Scores every variant on one run: on the faulty bogie, or on both of a
/// healthy run. `cal` is the run's condition's calibration, `reference`
/// that of the reference condition if it is another.
fn score_run(
    config: &SuiteConfig,
    variants: &[Variant],
    condition: &Condition,
    run: &RunSpec,
    cal: &[Calibrated],
    blind_runs: &BlindRuns,
    reference: Option<&[Calibrated]>,
) -> Result<Vec<Outcome>, EvalError> {
    // the run, and the vehicle's own healthy running before it
    let (frames, own) = simulate_run(config, condition, run)?;
    let bogies: Vec<Bogie> = match run.fault {
        Some(f) => vec![f.bogie],
        None => Bogie::ALL.to_vec(),
    };
    let mut out = Vec::new();
    for bogie in bogies {
        let b = bogie.index();
        // blind signatures: with the vehicle's own noise where it has its
        // own healthy running; the fleet's clean ones otherwise
        let blind: Vec<SignatureFamily> = match &own {
            Some(own) => blind_runs.families(variants, cal, b, &own[b], run.id)?,
            None => cal.iter().map(|c| c.blind[b].clone()).collect(),
        };
        // every variant's series of the run, the built-ins that share
        // their sums in one pass
        let run_series = detector_set(variants)?.run(&frames[b]);
        // what each variant's rows of the own running give
        let own_rows = match &own {
            Some(own) => Some(own_rows(config, variants, &blind, &own[b])?),
            None => None,
        };
        for (vi, v) in variants.iter().enumerate() {
            let series = &run_series[vi];
            let c = &cal[vi];
            let own_here = own_rows.as_ref().map(|all| &all[vi]);
            let own_series = own_here.and_then(|o| o.series.as_ref());
            let own_mean = own_here.map(|o| &o.mean);
            // the vehicle's own blind signatures: its healthy offset from
            // the signatures its healthy rows call for, carried into every
            // point
            let blind_own = match (&c.spread, own_here) {
                (Some(maps), Some(own)) => match &own.nominal {
                    Some(nominal) => blind[vi].shifted(&maps[b].shift(nominal, &own.mean)?)?,
                    None => blind[vi].clone(),
                },
                _ => blind[vi].clone(),
            };
            let blind_here = blind_own.at(condition.speed_mps);
            // the sequential decision: fitted on the vehicle's own healthy
            // running, or the fleet's
            let sequential = match (config.sequential, own_here, &c.sequential) {
                (Some(statistic), Some(own), _) => Some(SequentialCalibration::fit(
                    own.series()?,
                    Some(&blind_here),
                    &config.sequential_config(statistic, config.false_alarms_per_hour),
                )?),
                (_, None, Some(q)) => Some(q[b].clone()),
                _ => None,
            };
            let calibration = match own_mean {
                Some(mean) => {
                    let mut c = c.nominal[b].clone();
                    c.baseline.mean = mean.clone();
                    c
                }
                None => fleet(c)?[b].clone(),
            };
            let tradeoff = match own_series {
                Some(own)
                    if config.tradeoff
                        && v.spec.kind == DetectorKind::CcfCoefficient
                        && v.spec.config.prefilter == Prefilter::ThesisNotch =>
                {
                    tradeoff_points(config, series, own, &blind_here)?
                }
                _ => Vec::new(),
            };
            let after = AfterOnset::of(series, config.onset_s);
            let scored = score_one(
                config,
                series,
                &after,
                &calibration,
                sequential.as_ref(),
                &c.signatures[b],
            )?;
            let isolated_blind = after.isolate(&blind_own, series)?;
            let reference = match reference {
                Some(rc) => {
                    let rc = &rc[vi];
                    let s = score_one(
                        config,
                        series,
                        &after,
                        &fleet(rc)?[b],
                        None,
                        &rc.signatures[b],
                    )?;
                    Some(ReferenceOutcome {
                        alarms: s.alarms,
                        early_alarms: s.early_alarms,
                        delay_s: s.delay_s,
                        isolated: s.isolated.map(|i| i.corner),
                    })
                }
                None => None,
            };
            out.push(Outcome {
                run: run.id,
                variant: vi,
                condition: run.condition,
                bogie,
                fault: run.fault.filter(|f| f.bogie == bogie).map(|f| CornerLevel {
                    corner: f.corner,
                    remaining: f.remaining,
                }),
                alarms: scored.alarms,
                early_alarms: scored.early_alarms,
                delay_s: scored.delay_s,
                score: scored.score,
                isolated: scored.isolated,
                isolated_blind,
                reference,
                tradeoff,
            });
        }
    }
    Ok(out)
}

/// What a group of conditions leaves: each condition's calibrations (by
/// condition index) and the outcomes of its runs, run by run.
type GroupDone = (Vec<(usize, Vec<Calibrated>)>, Vec<Vec<Outcome>>);

/// Runs the suite. `progress` is called from worker threads.
pub fn run_suite(
    config: &SuiteConfig,
    variants: &[Variant],
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<SuiteResult, EvalError> {
    config.check()?;
    if variants.is_empty() {
        return Err(EvalError::Setting {
            field: "variants",
            reason: "no detector to score".into(),
        });
    }
    let conds = conditions(config);
    // the condition at the reference speed with the same track and law (a
    // drawn spectrum is its own condition's only)
    let reference: Vec<Option<usize>> = conds
        .iter()
        .map(|c| {
            conds.iter().position(|r| {
                r.speed_mps == config.reference_speed_mps
                    && r.varying_mps.is_none()
                    && r.track == c.track
                    && r.spectrum == c.spectrum
                    && r.damper == c.damper
            })
        })
        .collect();
    // the fleet's calibration serves the runs without their own healthy
    // running, and the runs of the conditions a condition is reference of
    let own_running = match config.calibration {
        CalibrationMode::Vehicle { healthy_s } => healthy_s > 0.0,
        CalibrationMode::Fleet => false,
    };
    let with_fleet: Vec<bool> = (0..conds.len())
        .map(|i| {
            !own_running
                || reference
                    .iter()
                    .enumerate()
                    .any(|(j, r)| j != i && *r == Some(i))
        })
        .collect();
    let runs = draw_runs(config, conds.len());
    // conditions of one track and damper law at a time, each group's runs
    // right after its calibrations: the clean signature runs behind each
    // vehicle's own blind signatures are held for one group only (a
    // condition's reference condition is in its group)
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, c) in conds.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|g| conds[g[0]].track == c.track && conds[g[0]].damper == c.damper)
        {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    let calibrations_done = std::sync::atomic::AtomicUsize::new(0);
    let runs_done = std::sync::atomic::AtomicUsize::new(0);
    let per_group = groups
        .par_iter()
        .map(|group| -> Result<GroupDone, EvalError> {
            let calibrated: Vec<(Vec<Calibrated>, BlindRuns)> = group
                .par_iter()
                .map(|&i| {
                    let r = calibrate(config, variants, &conds[i], i, with_fleet[i]);
                    let n =
                        calibrations_done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    progress(Progress::Calibrated {
                        done: n,
                        total: conds.len(),
                    });
                    r
                })
                .collect::<Result<_, _>>()?;
            let local = |i: usize| group.iter().position(|g| *g == i);
            let outcomes = runs
                .par_iter()
                .filter(|run| group.contains(&run.condition))
                .map(|run| -> Result<Vec<Outcome>, EvalError> {
                    let here = local(run.condition).ok_or_else(|| EvalError::Setting {
                        field: "conditions",
                        reason: "a run outside its group".into(),
                    })?;
                    let reference = reference[run.condition]
                        .filter(|r| *r != run.condition)
                        .and_then(local)
                        .map(|r| calibrated[r].0.as_slice());
                    let (cal, blind) = &calibrated[here];
                    let out = score_run(
                        config,
                        variants,
                        &conds[run.condition],
                        run,
                        cal,
                        blind,
                        reference,
                    )?;
                    let n = runs_done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    progress(Progress::Ran {
                        done: n,
                        total: runs.len(),
                    });
                    Ok(out)
                })
                .collect::<Result<Vec<_>, _>>()?;
            let kept = group
                .iter()
                .copied()
                .zip(calibrated.into_iter().map(|(c, _)| c))
                .collect();
            Ok((kept, outcomes))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut calibrated: Vec<Option<Vec<Calibrated>>> = (0..conds.len()).map(|_| None).collect();
    let mut per_run: Vec<Vec<Outcome>> = Vec::with_capacity(runs.len());
    for (kept, outcomes) in per_group {
        for (i, c) in kept {
            calibrated[i] = Some(c);
        }
        per_run.extend(outcomes);
    }
    // outcomes sorted by run, as they would be run by run
    per_run.sort_by_key(|o| o.first().map_or(usize::MAX, |o| o.run));
    let calibrated: Vec<Vec<Calibrated>> = calibrated.into_iter().flatten().collect();
    if calibrated.len() != conds.len() {
        return Err(EvalError::Setting {
            field: "conditions",
            reason: "a condition was not calibrated".into(),
        });
    }
    let thresholds = calibrated
        .iter()
        .map(|per_variant| {
            per_variant
                .iter()
                .map(|c| {
                    if let Some(q) = &c.sequential {
                        return [q[0].threshold, q[1].threshold];
                    }
                    if config.sequential.is_some() {
                        return [f64::NAN; 2];
                    }
                    match (config.calibration, &c.fleet) {
                        (CalibrationMode::Fleet, Some(used)) => {
                            [used[0].threshold, used[1].threshold]
                        }
                        (CalibrationMode::Fleet, None) => [f64::NAN; 2],
                        (CalibrationMode::Vehicle { .. }, _) => {
                            [c.nominal[0].threshold, c.nominal[1].threshold]
                        }
                    }
                })
                .collect()
        })
        .collect();
    Ok(SuiteResult {
        config: config.clone(),
        variants: variants.to_vec(),
        conditions: conds,
        runs,
        outcomes: per_run.into_iter().flatten().collect(),
        thresholds,
    })
}

/// The scenario a condition's spread vehicles run: on the track `profile`
/// (the identified one) at the condition's own speed, held constant for a
/// varying one, for [`SuiteConfig::spread_run_s`].
fn spread_base(
    config: &SuiteConfig,
    condition: &Condition,
    profile: ProfileConfig,
    seed: u64,
) -> Result<Scenario, EvalError> {
    let at_speed = Condition {
        varying_mps: None,
        ..condition.clone()
    };
    Ok(Scenario {
        profile,
        measured: None,
        ..at_speed.steady_scenario(config.spread_run_s, seed)?
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 12 s of a synthetic record whose speed sweeps across 30-70 m/s,
    /// the default variants, and for each a family of signatures at 30,
    /// 50 and 70 m/s of its indicators.
    fn sweeping_record() -> (Vec<Variant>, Vec<Frame>, Vec<SignatureFamily>) {
        let variants = default_variants();
        let frames: Vec<Frame> = (0..12_000)
            .map(|n| {
                let t = n as f64 * 1e-3;
                Frame {
                    bounce_mps2: (83.0 * t).sin() + 0.3 * (211.0 * t).cos(),
                    pitch_radps2: (61.0 * t).cos() + 0.2 * (157.0 * t).sin(),
                    roll_radps2: (97.0 * t).sin() * (1.0 + 0.1 * (3.0 * t).sin()),
                    speed_mps: 20.0 + 5.0 * t,
                }
            })
            .collect();
        let set = detector_set(&variants).expect("built-ins");
        let blind = (0..variants.len())
            .map(|k| {
                let n = set.indicator_names(k);
                let at = |x: f64| {
                    let v = |d: f64| vec![x + d; n.len()];
                    let p = |d: f64| vec![v(d), v(2.0 * d)];
                    Signatures::new(
                        n.to_vec(),
                        v(0.0),
                        vec![1.0; n.len()],
                        vec![0.5, 0.0],
                        [p(1.0), p(-1.0), p(3.0), p(-3.0)],
                    )
                    .expect("signatures")
                };
                SignatureFamily::new(vec![30.0, 50.0, 70.0], vec![at(0.0), at(2.0), at(7.0)])
                    .expect("family")
            })
            .collect();
        (variants, frames, blind)
    }

    /// A vehicle's own healthy rows give the same mean and blind
    /// signatures, bit for bit, whether they are gathered as the
    /// detectors give them or kept and read afterwards.
    #[test]
    fn own_rows_gathered_as_they_come_are_those_of_the_kept_series() {
        let (variants, frames, blind) = sweeping_record();
        let gathered = own_rows(&SuiteConfig::default(), &variants, &blind, &frames).expect("rows");
        let kept = own_rows(
            &SuiteConfig {
                tradeoff: true,
                ..SuiteConfig::default()
            },
            &variants,
            &blind,
            &frames,
        )
        .expect("rows");
        for (k, (g, kept)) in gathered.iter().zip(&kept).enumerate() {
            assert!(g.series.is_none(), "nothing kept without a fitted decision");
            let series = kept.series().expect("kept for the trade-off");
            assert!(series.len() > 1000);
            let (mean, _) = series.mean_between(0.0, f64::INFINITY);
            assert_eq!(g.mean, mean);
            assert_eq!(kept.mean, mean);
            let nominal = blind[k].over_rows(series, 0.0, f64::INFINITY);
            assert!(nominal.is_some());
            assert_eq!(g.nominal, nominal);
            assert_eq!(kept.nominal, nominal);
            // the rows' speeds mix the members, so no one speed's signatures
            assert_ne!(nominal, Some(blind[k].at(50.0)));
        }
        // too short a running for a window is an error, not an empty mean
        let short = own_rows(&SuiteConfig::default(), &variants, &blind, &frames[..100]);
        assert!(matches!(short, Err(EvalError::Setting { .. })));
        // one family short of the variants
        let one_short = own_rows(&SuiteConfig::default(), &variants, &blind[1..], &frames);
        assert!(matches!(one_short, Err(EvalError::Setting { .. })));
    }

    /// The mean after the onset, formed once, isolates as each family's
    /// own `isolate_after` does, bit for bit; and finds nothing when the
    /// record ends before the detector settles after the onset.
    #[test]
    fn a_mean_after_the_onset_isolates_as_the_family_does() {
        let (variants, frames, blind) = sweeping_record();
        let all = detector_set(&variants).expect("built-ins").run(&frames);
        for (series, family) in all.iter().zip(&blind) {
            for onset_s in [0.0, 3.0, 5.0] {
                let after = AfterOnset::of(series, onset_s);
                assert!(after.rows > 0);
                let expected = family
                    .isolate_after(series, onset_s)
                    .expect("isolates")
                    .map(|found| CornerLevel {
                        corner: found.isolation.corner,
                        remaining: found.isolation.remaining,
                    });
                assert!(expected.is_some());
                assert_eq!(after.isolate(family, series).expect("isolates"), expected);
            }
            let late = AfterOnset::of(series, 12.0);
            assert_eq!(late.rows, 0);
            assert_eq!(late.isolate(family, series).expect("nothing"), None);
        }
    }

    /// A vehicle's blind signatures carry the noise of its own healthy
    /// running: a noisy vehicle's 50 % fault reads nearer 50 % with them
    /// than with the clean ones, and a clean vehicle gets the clean ones.
    #[test]
    fn spread_vehicles_run_for_the_configured_seconds_at_the_condition_s_speed() {
        let config = SuiteConfig {
            spread_run_s: 7.5,
            ..SuiteConfig::default()
        };
        let condition = Condition {
            speed_mps: 50.0,
            track: SuiteTrack::Spectrum(TrackSpectrum::Fra(railfdi_track::FraClass::Class4)),
            spectrum: TrackSpectrum::Fra(railfdi_track::FraClass::Class4),
            features: TrackFeatures::default(),
            damper: DamperLaw::bilinear_thesis(),
            varying_mps: Some((30.0, 70.0)),
        };
        let profile = ProfileConfig::new(condition.spectrum, Generator::Spectral);
        let base = spread_base(&config, &condition, profile, 9).expect("valid");
        assert_eq!(base.duration_s, 7.5);
        assert_eq!(base.seed, 9);
        assert_eq!(base.profile, profile);
        assert_eq!(
            base.speed,
            railfdi_track::SpeedProfile::Constant { speed_mps: 50.0 }
        );
        assert_eq!(base.damper_law, DamperLaw::bilinear_thesis());
    }

    #[test]
    fn blind_signatures_get_the_vehicle_s_own_noise() {
        for blind_noise in [BlindNoise::Fitted, BlindNoise::Drawn] {
            blind_signatures_get_the_vehicle_s_own_noise_when(blind_noise);
        }
    }

    fn blind_signatures_get_the_vehicle_s_own_noise_when(blind_noise: BlindNoise) {
        let config = SuiteConfig {
            blind_noise,
            speeds_mps: vec![50.0],
            varying_speed_mps: None,
            tracks: vec!["fra4".parse().expect("a catalogue name")],
            dampers: vec![DamperLaw::Linear],
            calibration_s: 100.0,
            run_s: 65.0,
            ..SuiteConfig::default()
        };
        let variants: Vec<Variant> = default_variants()
            .into_iter()
            .filter(|v| v.name == "ccf_coefficient")
            .collect();
        let condition = conditions(&config).remove(0);
        let (cal, blind_runs) =
            calibrate(&config, &variants, &condition, 0, false).expect("calibrates");
        let run = |noise: f64, id: usize| RunSpec {
            id,
            condition: 0,
            fault: Some(RunFault {
                bogie: Bogie::Leading,
                corner: Corner::FrontLeft,
                remaining: 0.5,
            }),
            noise,
            seed: 77 + id as u64,
            stiffness: [1.0; 8],
            damping: [1.0; 8],
        };
        let read = |family: &SignatureFamily, frames: &[Frame]| {
            let series = variants[0].build().expect("builds").run(frames);
            let found = family
                .isolate_after(&series, config.onset_s)
                .expect("isolates")
                .expect("rows after the onset")
                .isolation;
            assert_eq!(found.corner, Corner::FrontLeft);
            found.remaining
        };
        // the same runs with and without noise: the noise's pull is the
        // difference of the readings with the clean signatures
        let (mut pull_clean, mut pull_own) = (0.0, 0.0);
        for id in 0..3 {
            let (quiet, _) = simulate_run(&config, &condition, &run(0.0, id)).expect("simulates");
            let (frames, own) =
                simulate_run(&config, &condition, &run(0.025, id)).expect("simulates");
            let own = own.expect("the vehicle's own healthy running");
            let families = blind_runs
                .families(&variants, &cal, 0, &own[0], id)
                .expect("noisy signatures");
            let without = read(&cal[0].blind[0], &quiet[0]);
            let clean = read(&cal[0].blind[0], &frames[0]);
            let with_own = read(&families[0], &frames[0]);
            println!("{blind_noise:?}, vehicle {id}: no noise {without:.3}; noisy with clean signatures {clean:.3}, with its own noise {with_own:.3}");
            pull_clean += clean - without;
            pull_own += with_own - without;
        }
        assert!(pull_clean / 3.0 < -0.02, "{pull_clean}");
        assert!(
            pull_own.abs() < 0.3 * pull_clean.abs(),
            "{pull_own} vs {pull_clean}"
        );
        // without noise nothing stands clear of the clean floor
        let (_, own) = simulate_run(&config, &condition, &run(0.0, 9)).expect("simulates");
        let families = blind_runs
            .families(&variants, &cal, 0, &own.expect("own running")[0], 9)
            .expect("clean signatures");
        assert_eq!(families[0], cal[0].blind[0]);
    }

    #[test]
    fn runs_are_drawn_reproducibly_and_cover_the_grid() {
        let c = SuiteConfig {
            runs: 200,
            ..SuiteConfig::default()
        };
        let a = draw_runs(&c, 10);
        assert_eq!(a, draw_runs(&c, 10));
        assert!(a.iter().all(|r| r.noise >= 0.0 && r.noise <= c.max_noise));
        assert!(a.iter().all(|r| r
            .damping
            .iter()
            .chain(&r.stiffness)
            .all(|f| (f - 1.0).abs() <= c.spread)));
        let healthy = a.iter().filter(|r| r.fault.is_none()).count();
        assert!((20..60).contains(&healthy), "{healthy}");
        assert!((0..10).all(|k| a.iter().any(|r| r.condition == k)));
        for level in &c.levels {
            assert!(a
                .iter()
                .any(|r| r.fault.is_some_and(|f| f.remaining == *level)));
        }
        // five constant speeds and one varying, twelve tracks, two damper laws
        let conds = conditions(&c);
        assert_eq!(conds.len(), 6 * 12 * 2);
        let drawn: Vec<&Condition> = conds
            .iter()
            .filter(|c| c.track == SuiteTrack::RandomShape)
            .collect();
        assert_eq!(drawn.len(), 12);
        assert!(drawn.windows(2).all(|p| p[0].spectrum != p[1].spectrum));
        let jointed = conds
            .iter()
            .find(|c| c.features.joints.is_some())
            .expect("a jointed track");
        let phase = |seed| {
            jointed
                .steady_scenario(20.0, seed)
                .expect("a valid scenario")
                .profile
                .features
                .joints
                .expect("joints")
                .phase_m
        };
        assert_ne!(phase(1), phase(2));
        assert!((0.0..25.0).contains(&phase(1)));
    }
}
