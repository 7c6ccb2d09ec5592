//! Scenarios and signature runs: a scenario (vehicle, dampers, faults,
//! track, speed, noise, seed) becomes the sensor-box frames of both
//! bogies; fault signatures are calibrated from such runs.

use railfdi_detect::{DetectError, Detector, DetectorSet, Frame, RunMoments, Signatures};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::collections::HashMap;
use std::sync::Arc;

use railfdi_track::{
    run_on_profile, wheelset_offsets_m, InputVariant, Profile, ProfileConfig, SpeedProfile,
    TrackInput,
};
use railfdi_vehicle::{
    Bogie, BogieResponse, CheckedParams, Corner, DamperId, DamperLaw, Fault, FaultSchedule,
    SensorNoise, SimConfig, Simulator, VehicleModel, VehicleParams, WheelInput,
};

use crate::error::{positive, SimError};

/// Least frequency, Hz, up to which a measured profile must carry the track
/// at the run's speed (`V / (2 spacing)`): twice the top of the band the
/// bogie modes (8-16 Hz, thesis Table 2.2) and the thesis notch (5-20 Hz)
/// occupy, so the input the detectors see is complete. At 20 m/s it asks
/// for a spacing of 0.25 m or finer.
pub const MIN_PROFILE_NYQUIST_HZ: f64 = 40.0;

/// Everything that defines one simulated run.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Vehicle parameters.
    pub params: VehicleParams,
    /// Damper law of all eight dampers.
    pub damper_law: DamperLaw,
    /// Faults.
    pub faults: FaultSchedule,
    /// Track profile (its seed is replaced by the scenario's); unused when
    /// `measured` is given.
    pub profile: ProfileConfig,
    /// A measured profile to run on instead of a random one
    /// ([`railfdi_track::Profile::from_measured`]; the rearmost wheelset
    /// starts on its first point), shared between the scenario's copies.
    pub measured: Option<Arc<Profile>>,
    /// Which velocity the dampers see.
    pub variant: InputVariant,
    /// Speed over time.
    pub speed: SpeedProfile,
    /// Sensor noise, if any (its seed is derived from the scenario's).
    pub noise: Option<SensorNoise>,
    /// Length, s.
    pub duration_s: f64,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Seed of the track and noise.
    pub seed: u64,
}

/// Longest run a scenario simulates at once, samples: 2²⁷ (37 h at 1 kHz;
/// both bogies' frames, 64 bytes a sample, take 8.6 GB).
pub const MAX_RUN_SAMPLES: usize = 1 << 27;

impl Scenario {
    /// The thesis's set-up at constant speed: Table 2.1 vehicle, bilinear
    /// dampers, the thesis track (80 Hz white velocity, right rail + 10 %),
    /// 1 kHz, no noise, healthy, 20 s.
    pub fn thesis(speed_mps: f64, variant: InputVariant) -> Result<Self, SimError> {
        Ok(Self {
            params: VehicleParams::default(),
            damper_law: DamperLaw::bilinear_thesis(),
            faults: FaultSchedule::healthy(),
            profile: ProfileConfig::thesis(speed_mps, 1000.0)?,
            measured: None,
            variant,
            speed: SpeedProfile::Constant { speed_mps },
            noise: None,
            duration_s: 20.0,
            sample_rate_hz: 1000.0,
            seed: 1,
        })
    }

    /// The same scenario with one fault: `corner` of `bogie` down to
    /// `remaining` at `onset_s`.
    pub fn with_fault(
        &self,
        bogie: Bogie,
        corner: Corner,
        remaining: f64,
        onset_s: f64,
    ) -> Result<Self, SimError> {
        Ok(Self {
            faults: FaultSchedule::new(vec![Fault::new(
                DamperId::new(bogie, corner),
                remaining,
                onset_s,
            )])?,
            ..self.clone()
        })
    }

    /// Checks what can be checked without simulating: the sample rate and
    /// duration (at most [`MAX_RUN_SAMPLES`]) and the vehicle's
    /// parameters. [`Scenario::simulate`] checks the same first.
    pub fn validate(&self) -> Result<(), SimError> {
        self.samples()?;
        self.params.validate()?;
        Ok(())
    }

    /// Samples of the run, checked.
    fn samples(&self) -> Result<usize, SimError> {
        let fs = positive("sample_rate_hz", self.sample_rate_hz)?;
        let duration_s = positive("duration_s", self.duration_s)?;
        if duration_s * fs > MAX_RUN_SAMPLES as f64 {
            return Err(SimError::TooLong {
                duration_s,
                sample_rate_hz: fs,
                max: MAX_RUN_SAMPLES,
                max_s: MAX_RUN_SAMPLES as f64 / fs,
            });
        }
        Ok((duration_s * fs).round() as usize)
    }

    /// Simulates the run: frames of the leading (`[0]`) and trailing (`[1]`)
    /// bogie.
    pub fn simulate(&self) -> Result<[Vec<Frame>; 2], SimError> {
        let run = self.track_run()?;
        let mut sim = Simulator::new(&run.model, self.sim_config())?;
        let mut response = sim.run_bogies(&run.inputs)?;
        self.frames(&mut response, &run.speed_mps)
    }

    /// Whether `other` simulates on the same discretisations: the same
    /// vehicle, damper law, faults, sample rate and length, so the two can
    /// share one simulator ([`simulate_batch`]).
    fn shares_simulator(&self, other: &Scenario) -> bool {
        self.params == other.params
            && self.damper_law == other.damper_law
            && self.faults == other.faults
            && self.sample_rate_hz == other.sample_rate_hz
            && self.duration_s == other.duration_s
    }

    fn sim_config(&self) -> SimConfig {
        SimConfig {
            sample_rate_hz: self.sample_rate_hz,
            damper_law: self.damper_law,
            faults: self.faults.clone(),
            ..SimConfig::default()
        }
    }

    /// The wheel inputs of the run, its speed at each sample and the
    /// checked vehicle model.
    fn track_run(&self) -> Result<TrackRun, SimError> {
        // checked once: the track's wheel positions and the model use them
        let params = self.params.clone().check()?;
        let (inputs, speed_mps) = self.wheel_inputs(&params)?;
        Ok(TrackRun {
            inputs: Arc::new(inputs),
            speed_mps: Arc::new(speed_mps),
            model: VehicleModel::from_checked(params),
        })
    }

    /// The wheel inputs and speeds of the run for a vehicle with (checked)
    /// parameters `params`.
    fn wheel_inputs(
        &self,
        params: &CheckedParams,
    ) -> Result<(Vec<WheelInput>, Vec<f64>), SimError> {
        let samples = self.samples()?;
        let fs = self.sample_rate_hz;
        let (inputs, speed_mps) = match &self.measured {
            Some(measured) => {
                // the file's first point under the rearmost wheelset
                let shifted = Profile {
                    start_m: -wheelset_offsets_m(params)[3],
                    ..(**measured).clone()
                };
                let run = run_on_profile(&shifted, &self.speed, params, fs, samples, self.variant)?;
                let slowest = run
                    .speed_mps
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min)
                    .max(10.0);
                let nyquist_hz = slowest / (2.0 * measured.spacing_m);
                if nyquist_hz < MIN_PROFILE_NYQUIST_HZ {
                    return Err(SimError::CoarseProfile {
                        spacing_m: measured.spacing_m,
                        speed_mps: slowest,
                        nyquist_hz,
                        min_hz: MIN_PROFILE_NYQUIST_HZ,
                        max_spacing_m: slowest / (2.0 * MIN_PROFILE_NYQUIST_HZ),
                    });
                }
                (run.inputs, run.speed_mps)
            }
            None => {
                let track = TrackInput {
                    profile: ProfileConfig {
                        seed: self.seed,
                        ..self.profile.clone()
                    },
                    speed: self.speed.clone(),
                    sample_rate_hz: fs,
                    variant: self.variant,
                };
                let run = track.generate(params, samples)?;
                (run.inputs, run.speed_mps)
            }
        };
        Ok((inputs, speed_mps))
    }

    /// Whether `other`'s wheels see exactly the inputs of this scenario's:
    /// the same track (random profile and seed, or the very same measured
    /// one), speed, input variant, sample rate and length, and wheelsets
    /// at the same places. Vehicles that differ only in their suspension
    /// (a spread about the nominal, a fault) then share one track run
    /// ([`simulate_batch`]).
    fn shares_track(&self, other: &Scenario) -> bool {
        let measured = match (&self.measured, &other.measured) {
            (None, None) => self.profile == other.profile && self.seed == other.seed,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        };
        measured
            && self.variant == other.variant
            && self.speed == other.speed
            && self.sample_rate_hz == other.sample_rate_hz
            && self.duration_s == other.duration_s
            && self.params.wheelset_offsets_m() == other.params.wheelset_offsets_m()
    }

    /// The sensor noise on a simulated response, then both bogies' frames.
    fn frames(
        &self,
        response: &mut BogieResponse,
        speed_mps: &[f64],
    ) -> Result<[Vec<Frame>; 2], SimError> {
        if let Some(noise) = self.noise {
            response.add_noise(&SensorNoise {
                seed: self
                    .seed
                    .wrapping_mul(0x9e37_79b9_7f4a_7c15)
                    .wrapping_add(1),
                ..noise
            })?;
        }
        Ok(Bogie::ALL.map(|b| {
            let s = response.bogie(b);
            (0..response.len())
                .map(|k| Frame {
                    bounce_mps2: s.bounce[k],
                    pitch_radps2: s.pitch[k],
                    roll_radps2: s.roll[k],
                    speed_mps: speed_mps[k],
                })
                .collect()
        }))
    }
}

/// What a scenario's vehicle runs over (the inputs shared with the
/// scenarios of a batch that run over the same track).
struct TrackRun {
    inputs: Arc<Vec<WheelInput>>,
    speed_mps: Arc<Vec<f64>>,
    model: VehicleModel,
}

/// A track run held for the scenarios of a batch that share it.
type SharedTrack = (Arc<Vec<WheelInput>>, Arc<Vec<f64>>);

/// Simulates several scenarios: for each, exactly the frames
/// [`Scenario::simulate`] gives, in the same order. Scenarios with the same
/// vehicle, damper law, faults, sample rate and length (one fault at
/// several speeds or on several tracks, say) share one [`Simulator`]: its
/// discretisations (modal bases, the matrix exponentials of every fault
/// onset, the kink tables) are computed once for all of them. Scenarios
/// whose wheels see the same inputs (one track under vehicles that differ
/// only in their suspension, as [`SpreadRuns`] runs them) share one track
/// run, held until the last of them is simulated; any other scenario's
/// track input is held only while it is simulated.
///
/// A scenario that cannot be simulated is reported as
/// [`SimError::InBatch`] with its index.
///
/// ```
/// use railfdi_sim::{simulate_batch, Scenario};
/// use railfdi_track::InputVariant;
/// let base = Scenario { duration_s: 1.0, ..Scenario::thesis(50.0, InputVariant::Consistent)? };
/// let runs: Vec<Scenario> = (0..3).map(|seed| Scenario { seed, ..base.clone() }).collect();
/// let frames = simulate_batch(&runs)?;
/// assert_eq!(frames[2], runs[2].simulate()?);
/// # Ok::<(), railfdi_sim::SimError>(())
/// ```
pub fn simulate_batch(scenarios: &[Scenario]) -> Result<Vec<[Vec<Frame>; 2]>, SimError> {
    let mut frames: Vec<Option<[Vec<Frame>; 2]>> = vec![None; scenarios.len()];
    each_simulated(scenarios, |i, f| frames[i] = Some(f))?;
    Ok(frames.into_iter().flatten().collect())
}

/// [`simulate_batch`], handing each scenario's frames to `take` (with the
/// scenario's index) as soon as they are simulated.
fn each_simulated(
    scenarios: &[Scenario],
    mut take: impl FnMut(usize, [Vec<Frame>; 2]),
) -> Result<(), SimError> {
    let in_batch = |index: usize| {
        move |e: SimError| SimError::InBatch {
            index,
            error: Box::new(e),
        }
    };
    // scenarios grouped by the simulator they share, in order of first use
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, s) in scenarios.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|g| scenarios[g[0]].shares_simulator(s))
        {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    // scenarios over the same track share its run: each is named by the
    // first that has it, and held until its last user is simulated
    let first: Vec<usize> = (0..scenarios.len())
        .map(|i| {
            (0..i)
                .find(|&j| scenarios[j].shares_track(&scenarios[i]))
                .unwrap_or(i)
        })
        .collect();
    let mut users = vec![0usize; scenarios.len()];
    for &f in &first {
        users[f] += 1;
    }
    let mut held: HashMap<usize, SharedTrack> = HashMap::new();
    // one response for every run: its memory is reused from run to run
    let mut response = BogieResponse::default();
    for group in groups {
        let mut sim: Option<Simulator> = None;
        for &i in &group {
            let scenario = &scenarios[i];
            let f = first[i];
            let run = match held.get(&f) {
                Some((inputs, speed_mps)) => TrackRun {
                    inputs: Arc::clone(inputs),
                    speed_mps: Arc::clone(speed_mps),
                    model: VehicleModel::from_checked(
                        scenario
                            .params
                            .clone()
                            .check()
                            .map_err(|e| in_batch(i)(e.into()))?,
                    ),
                },
                None => {
                    let run = scenario.track_run().map_err(in_batch(i))?;
                    if users[f] > 1 {
                        held.insert(f, (Arc::clone(&run.inputs), Arc::clone(&run.speed_mps)));
                    }
                    run
                }
            };
            users[f] -= 1;
            if users[f] == 0 {
                held.remove(&f);
            }
            let sim = match &mut sim {
                Some(sim) => sim,
                None => sim.insert(
                    Simulator::new(&run.model, scenario.sim_config())
                        .map_err(|e| in_batch(i)(e.into()))?,
                ),
            };
            sim.run_bogies_into(&run.inputs, &mut response)
                .map_err(|e| in_batch(i)(e.into()))?;
            take(
                i,
                scenario
                    .frames(&mut response, &run.speed_mps)
                    .map_err(in_batch(i))?,
            );
        }
    }
    Ok(())
}

/// The simulated runs behind a set of fault signatures: a healthy run and
/// one run per corner and level, faults from t = 0. Simulate once, then
/// derive signatures for any number of detectors.
#[derive(Debug, Clone)]
pub struct SignatureRuns {
    /// The monitored bogie.
    pub bogie: Bogie,
    /// Remaining-damping levels, descending.
    pub levels: Vec<f64>,
    /// Frames of the monitored bogie, healthy.
    pub healthy: Vec<Frame>,
    /// `faulty[corner][level]`: frames with that damper at that level.
    pub faulty: [Vec<Vec<Frame>>; 4],
}

impl SignatureRuns {
    /// Simulates the runs (seeds `scenario.seed + 1`, `+ 2`, ...).
    pub fn simulate(scenario: &Scenario, bogie: Bogie, levels: &[f64]) -> Result<Self, SimError> {
        match Self::simulate_many(&[(scenario.clone(), bogie)], levels) {
            Ok(mut all) => Ok(all.remove(0)),
            // one request: its error as it is
            Err(SimError::InBatch { error, .. }) => Err(*error),
            Err(e) => Err(e),
        }
    }

    /// [`SignatureRuns::simulate`] for each scenario and bogie, the runs
    /// of all of them simulated together: the runs of one fault (or the
    /// healthy runs) on scenarios that share a vehicle and length, a
    /// family of speeds say, share one simulator ([`simulate_batch`]).
    /// Each entry gets exactly what [`SignatureRuns::simulate`] gives it; a
    /// request whose runs cannot be simulated is [`SimError::InBatch`] with
    /// the request's index.
    pub fn simulate_many(
        requests: &[(Scenario, Bogie)],
        levels: &[f64],
    ) -> Result<Vec<Self>, SimError> {
        // per request: the healthy run, then corner by corner, level by level
        let per_request = 1 + 4 * levels.len();
        let mut scenarios = Vec::with_capacity(requests.len() * per_request);
        for (scenario, bogie) in requests {
            let mut seed = scenario.seed;
            let mut next = |s: Scenario| {
                seed += 1;
                Scenario { seed, ..s }
            };
            scenarios.push(next(Scenario {
                faults: FaultSchedule::healthy(),
                ..scenario.clone()
            }));
            for corner in Corner::ALL {
                for level in levels {
                    scenarios.push(next(scenario.with_fault(*bogie, corner, *level, 0.0)?));
                }
            }
        }
        let mut frames: Vec<Option<Vec<Frame>>> = vec![None; scenarios.len()];
        each_simulated(&scenarios, |i, [lead, trail]| {
            frames[i] = Some(match requests[i / per_request].1 {
                Bogie::Leading => lead,
                Bogie::Trailing => trail,
            });
        })
        // named by the request, not by the run derived from it
        .map_err(|e| match e {
            SimError::InBatch { index, error } => SimError::InBatch {
                index: index / per_request,
                error,
            },
            e => e,
        })?;
        let mut frames = frames.into_iter().flatten();
        requests
            .iter()
            .map(|&(_, bogie)| {
                let healthy = frames.next().unwrap_or_default();
                let mut faulty: [Vec<Vec<Frame>>; 4] = Default::default();
                for per_level in &mut faulty {
                    per_level.extend(frames.by_ref().take(levels.len()));
                }
                Ok(Self {
                    bogie,
                    levels: levels.to_vec(),
                    healthy,
                    faulty,
                })
            })
            .collect()
    }

    /// Adds white Gaussian sensor noise of standard deviation `sigma`
    /// (bounce, pitch, roll, in the frames' units) to every run, each run
    /// with its own stream of `seed` (ChaCha8), so signatures derived
    /// afterwards see a vehicle with those sensors
    /// ([`crate::IdentifiedExcitation::sensor_noise`] estimates it from a
    /// recording). Errors: a `sigma` that is negative or not finite.
    pub fn add_sensor_noise(&mut self, sigma: [f64; 3], seed: u64) -> Result<(), SimError> {
        check_sigma(sigma)?;
        let runs = std::iter::once(&mut self.healthy).chain(
            self.faulty
                .iter_mut()
                .flat_map(|per_level| per_level.iter_mut()),
        );
        for (stream, frames) in runs.enumerate() {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(stream as u64);
            for f in frames.iter_mut() {
                add_noise(f, sigma, &mut rng);
            }
        }
        Ok(())
    }

    /// Signatures of the detector `make` builds (a fresh one per run),
    /// each run averaged from the detector's settle time on
    /// ([`railfdi_detect::Timing::settle_s`]).
    pub fn signatures(&self, make: &MakeDetector<'_>) -> Result<Signatures, SimError> {
        let mut all = self.signatures_of(&[make], None)?;
        Ok(all.remove(0))
    }

    /// [`SignatureRuns::signatures`] of several detectors (each of `makes`
    /// builds a fresh one per run), every run read once for all of them
    /// and its indicator rows not held. With `noise` = `(sigma, seed)`,
    /// the signatures of the runs as [`SignatureRuns::add_sensor_noise`]
    /// with those would leave them, bit for bit, without copying the
    /// runs. Errors: a `sigma` that is negative or not finite, a detector
    /// that cannot be built, or what [`Signatures::from_moments`] refuses.
    pub fn signatures_of(
        &self,
        makes: &[&MakeDetector<'_>],
        noise: Option<([f64; 3], u64)>,
    ) -> Result<Vec<Signatures>, SimError> {
        if let Some((sigma, _)) = noise {
            check_sigma(sigma)?;
        }
        self.moments_of(makes, noise, usize::MAX)?
            .iter()
            .map(|m| m.signatures(&self.levels))
            .collect()
    }

    /// Every detector's moments of each run's first `frames` frames (all
    /// of a shorter run), with `noise` as [`SignatureRuns::signatures_of`]
    /// adds it.
    fn moments_of(
        &self,
        makes: &[&MakeDetector<'_>],
        noise: Option<([f64; 3], u64)>,
        frames: usize,
    ) -> Result<Vec<SetMoments>, SimError> {
        // each run's moments for every detector; the runs (healthy, then
        // corner by corner, level by level) in `add_sensor_noise`'s
        // stream order
        let moments_of = |stream: usize, run: &[Frame]| -> Result<Vec<RunMoments>, SimError> {
            let run = &run[..frames.min(run.len())];
            let detectors = makes.iter().map(|m| m()).collect::<Result<Vec<_>, _>>()?;
            let settle: Vec<f64> = detectors.iter().map(|d| d.timing().settle_s()).collect();
            // built-ins that share their sums (RMS and variance, CCF
            // values and coefficients) make one pass for both
            let mut set = DetectorSet::new(detectors);
            Ok(match noise {
                None => RunMoments::of_runs(&mut set, run, &settle, |_| {}),
                Some((sigma, seed)) => {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(stream as u64);
                    RunMoments::of_runs(&mut set, run, &settle, |f| add_noise(f, sigma, &mut rng))
                }
            })
        };
        let healthy = moments_of(0, &self.healthy)?;
        // faulty[detector][corner][level]
        let mut faulty: Vec<[Vec<RunMoments>; 4]> =
            makes.iter().map(|_| Default::default()).collect();
        let mut stream = 0;
        for (c, per_level) in self.faulty.iter().enumerate() {
            for run in per_level {
                stream += 1;
                for (per_detector, m) in faulty.iter_mut().zip(moments_of(stream, run)?) {
                    per_detector[c].push(m);
                }
            }
        }
        Ok(healthy
            .into_iter()
            .zip(faulty)
            .map(|(healthy, faulty)| SetMoments { healthy, faulty })
            .collect())
    }

    /// What [`SignatureRuns::estimated_signatures_of`] needs of the clean
    /// runs: every detector of `makes` over each whole run and over its
    /// first `prefix_s` seconds (which must leave every detector at least
    /// [`MIN_NOISE_PREFIX_ROWS`] rows after its settle time). Errors: a
    /// `prefix_s` that is not finite and positive or too short, a
    /// detector that cannot be built.
    pub fn noise_estimate_base(
        &self,
        makes: &[&MakeDetector<'_>],
        prefix_s: f64,
    ) -> Result<NoiseEstimateBase, SimError> {
        positive("noise estimate prefix_s", prefix_s)?;
        let mut prefix_frames = 0;
        for make in makes {
            let timing = make()?.timing();
            let frames = (prefix_s * timing.sample_rate_hz).ceil();
            let needed =
                (timing.settle_s() * timing.sample_rate_hz).ceil() + MIN_NOISE_PREFIX_ROWS as f64;
            if frames < needed {
                return Err(SimError::NoisePrefix {
                    prefix_s,
                    settle_s: timing.settle_s(),
                    rows: MIN_NOISE_PREFIX_ROWS,
                });
            }
            prefix_frames = prefix_frames.max(frames as usize);
        }
        Ok(NoiseEstimateBase {
            prefix_frames,
            levels: self.levels.clone(),
            full: self.moments_of(makes, None, usize::MAX)?,
            prefix: self.moments_of(makes, None, prefix_frames)?,
        })
    }

    /// The signatures [`SignatureRuns::signatures_of`] gives with noise
    /// `(sigma, seed)`, estimated from a part of each run with the clean
    /// runs as a control variate. Every detector of `makes` (those `base`
    /// was made with, in the same order) reads only the first
    /// [`NoiseEstimateBase::prefix_frames`] of each run with the noise
    /// added (the same noise the whole run would get), and each mean and
    /// variance of its rows is the clean whole run's plus what the noise
    /// moved it by over that part:
    ///
    /// `m = m_clean,whole + (m_noisy,part - m_clean,part)`
    ///
    /// (a variance not below 0). The clean run's own scatter, the largest
    /// part of a signature point's, is the whole run's; only the noise's
    /// share is read off the shorter part, so the estimate is close to the
    /// whole noisy run's at a fraction of its work. With a part as long
    /// as the runs it is the whole noisy runs' result up to rounding.
    ///
    /// Errors: a `sigma` that is negative or not finite, `makes` not the
    /// detectors of `base`, or what [`Signatures::from_moments`] refuses.
    pub fn estimated_signatures_of(
        &self,
        base: &NoiseEstimateBase,
        makes: &[&MakeDetector<'_>],
        sigma: [f64; 3],
        seed: u64,
    ) -> Result<Vec<Signatures>, SimError> {
        check_sigma(sigma)?;
        let noisy = self.moments_of(makes, Some((sigma, seed)), base.prefix_frames)?;
        base.check_made_by(&noisy)?;
        noisy
            .iter()
            .zip(base.full.iter().zip(&base.prefix))
            .map(|(noisy, (full, clean))| {
                let healthy = noise_shifted(&full.healthy, &clean.healthy, &noisy.healthy);
                let mut faulty: [Vec<RunMoments>; 4] = Default::default();
                for (c, out) in faulty.iter_mut().enumerate() {
                    *out = (0..full.faulty[c].len())
                        .map(|l| {
                            noise_shifted(
                                &full.faulty[c][l],
                                &clean.faulty[c][l],
                                &noisy.faulty[c][l],
                            )
                        })
                        .collect();
                }
                SetMoments { healthy, faulty }.signatures(&self.levels)
            })
            .collect()
    }
}

impl SignatureRuns {
    /// How the sensor noise moves every detector's signatures, fitted on
    /// these runs so that a vehicle's noisy signatures come at any noise
    /// level without another pass over the runs
    /// ([`NoiseResponse::signatures_at`]).
    ///
    /// Each channel `i` in turn gets white noise of standard deviation
    /// `design_sigma[i]` over the first [`NoiseEstimateBase::prefix_frames`]
    /// of each run, once as drawn from `seed` and once with every draw's
    /// sign turned (an antithetic pair), and the same at half that
    /// level from the same draws. Half the sum of a pair's moments, less
    /// the clean part's, keeps the terms of even order in the noise: the
    /// terms of odd order (the noise times the signal, most of one draw's
    /// scatter) cancel draw by draw. Through the two levels' effects goes
    /// `A_i x_i + B_i x_i²`, `x_i = σ_i² / design_sigma[i]²`, and at a
    /// vehicle's noise `σ` each mean and variance is the clean whole run's
    /// plus `Σ_i A_i x_i + B_i x_i²`: the noise's expected effect to fourth
    /// order, the channels' noises being independent. The `x²` term
    /// matters where the noise moves a detector by several times a
    /// signature point's scatter (the CCF coefficient at 20 m/s, whose
    /// healthy values it shrinks by a quarter at 2.5 % of peak). Twelve
    /// passes over the part of each run in all, for any number of
    /// vehicles.
    ///
    /// Take `design_sigma` at the top of the noise levels to be met (the
    /// fit interpolates below it). The fit is one draw for every vehicle:
    /// its scatter, small against one vehicle's draw, is shared by them
    /// all. Errors: a `design_sigma` not finite and
    /// positive, `makes` not the detectors of `base`.
    ///
    /// ```
    /// use railfdi_detect::{DetectorConfig, DetectorKind};
    /// use railfdi_sim::{MakeDetector, Scenario, SignatureRuns};
    /// use railfdi_track::InputVariant;
    /// use railfdi_vehicle::Bogie;
    /// let scenario = Scenario { duration_s: 4.0, ..Scenario::thesis(50.0, InputVariant::Consistent)? };
    /// let runs = SignatureRuns::simulate(&scenario, Bogie::Leading, &[0.5])?;
    /// let rms = || DetectorKind::Rms.build_default(DetectorConfig::default());
    /// let makes: [&MakeDetector<'_>; 1] = [&rms];
    /// let base = runs.noise_estimate_base(&makes, 4.0)?;
    /// let response = runs.noise_response(&base, &makes, [0.05, 0.02, 0.02], 7)?;
    /// // without noise, the clean signatures; with it, the RMS grows
    /// assert!(response.signatures_at([0.0; 3])? == base.clean_signatures()?);
    /// let noisy = response.signatures_at([0.05, 0.0, 0.0])?;
    /// assert!(noisy[0].healthy()[0] > base.clean_signatures()?[0].healthy()[0]);
    /// # Ok::<(), railfdi_sim::SimError>(())
    /// ```
    pub fn noise_response(
        &self,
        base: &NoiseEstimateBase,
        makes: &[&MakeDetector<'_>],
        design_sigma: [f64; 3],
        seed: u64,
    ) -> Result<NoiseResponse, SimError> {
        for (field, d) in [
            "noise response design sigma (bounce)",
            "noise response design sigma (pitch)",
            "noise response design sigma (roll)",
        ]
        .into_iter()
        .zip(design_sigma)
        {
            positive(field, d)?;
        }
        // per channel, the noise's even effect at the design level and at
        // half of it, from the same draws (so their scatter is shared)
        let mut at_design: [Vec<SetMoments>; 3] = Default::default();
        let mut at_half: [Vec<SetMoments>; 3] = Default::default();
        for i in 0..3 {
            for (share, out) in [(1.0, &mut at_design[i]), (0.5, &mut at_half[i])] {
                let mut sigma = [0.0; 3];
                sigma[i] = share * design_sigma[i];
                let plus = self.moments_of(makes, Some((sigma, seed)), base.prefix_frames)?;
                base.check_made_by(&plus)?;
                sigma[i] = -sigma[i];
                let minus = self.moments_of(makes, Some((sigma, seed)), base.prefix_frames)?;
                *out = plus
                    .iter()
                    .zip(&minus)
                    .zip(&base.prefix)
                    .map(|((p, m), c)| p.even_effect(m, c))
                    .collect();
            }
        }
        // `A x + B x²` through both, x the noise variance over the design's
        let terms = (0..base.full.len())
            .map(|k| {
                let linear = |i: usize| {
                    at_half[i][k].combined(&[&at_design[i][k]], &[-1.0 / 3.0], false, 16.0 / 3.0)
                };
                let square = |i: usize| {
                    at_design[i][k].combined(&[&at_half[i][k]], &[-16.0 / 3.0], false, 4.0 / 3.0)
                };
                [
                    linear(0),
                    linear(1),
                    linear(2),
                    square(0),
                    square(1),
                    square(2),
                ]
            })
            .collect();
        Ok(NoiseResponse {
            levels: self.levels.clone(),
            design_sigma,
            full: base.full.clone(),
            terms,
        })
    }
}

/// How sensor noise moves every detector's signatures of a set of
/// [`SignatureRuns`], to second order in the noise
/// ([`SignatureRuns::noise_response`] fits it).
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseResponse {
    levels: Vec<f64>,
    design_sigma: [f64; 3],
    /// Per detector, the clean whole runs' moments.
    full: Vec<SetMoments>,
    /// Per detector, each mean's and variance's change `A_i` and `B_i` of
    /// `Σ A_i x_i + B_i x_i²` with `x_i` channel `i`'s noise variance over
    /// its design level's (bounce, pitch, roll; then the same for `B`);
    /// the gaps, those the noise added.
    terms: Vec<[SetMoments; 6]>,
}

impl NoiseResponse {
    /// The noise levels the response was fitted at (bounce m/s², pitch
    /// and roll rad/s²).
    pub fn design_sigma(&self) -> [f64; 3] {
        self.design_sigma
    }

    /// Every detector's signatures with white noise of standard deviation
    /// `sigma` on bounce, pitch and roll: each mean and variance of the
    /// clean whole runs moved by `Σ_i A_i x_i + B_i x_i²` (a variance not
    /// below 0). At `[0.0; 3]` they are the clean signatures bit for bit.
    /// Errors: a `sigma` that is negative or not finite, or what
    /// [`Signatures::from_moments`] refuses.
    pub fn signatures_at(&self, sigma: [f64; 3]) -> Result<Vec<Signatures>, SimError> {
        check_sigma(sigma)?;
        let x: [f64; 3] = std::array::from_fn(|i| (sigma[i] / self.design_sigma[i]).powi(2));
        let weights = [x[0], x[1], x[2], x[0] * x[0], x[1] * x[1], x[2] * x[2]];
        self.full
            .iter()
            .zip(&self.terms)
            .map(|(full, terms)| {
                let terms: Vec<&SetMoments> = terms.iter().collect();
                full.combined(&terms, &weights, true, 1.0)
                    .signatures(&self.levels)
            })
            .collect()
    }
}

/// Rows after the settle time a noise estimate's part of each run must
/// leave every detector ([`SignatureRuns::noise_estimate_base`]).
pub const MIN_NOISE_PREFIX_ROWS: usize = 100;

/// One detector's moments of every run of a [`SignatureRuns`].
#[derive(Debug, Clone, PartialEq)]
struct SetMoments {
    healthy: RunMoments,
    /// `faulty[corner][level]`.
    faulty: [Vec<RunMoments>; 4],
}

impl SetMoments {
    /// Every run's even effect (`even_effect`) against `minus` and
    /// `clean`.
    fn even_effect(&self, minus: &SetMoments, clean: &SetMoments) -> SetMoments {
        let faulty = std::array::from_fn(|c| {
            self.faulty[c]
                .iter()
                .zip(&minus.faulty[c])
                .zip(&clean.faulty[c])
                .map(|((p, m), k)| even_effect(p, m, k))
                .collect()
        });
        SetMoments {
            healthy: even_effect(&self.healthy, &minus.healthy, &clean.healthy),
            faulty,
        }
    }

    /// Every run's `combined` with the same runs of `terms`.
    fn combined(
        &self,
        terms: &[&SetMoments],
        weights: &[f64],
        floor: bool,
        own_weight: f64,
    ) -> SetMoments {
        let faulty = std::array::from_fn(|c| {
            self.faulty[c]
                .iter()
                .enumerate()
                .map(|(l, base)| {
                    let runs: Vec<&RunMoments> = terms.iter().map(|t| &t.faulty[c][l]).collect();
                    combined(base, own_weight, &runs, weights, floor)
                })
                .collect()
        });
        let healthy: Vec<&RunMoments> = terms.iter().map(|t| &t.healthy).collect();
        SetMoments {
            healthy: combined(&self.healthy, own_weight, &healthy, weights, floor),
            faulty,
        }
    }

    /// The signatures at `levels` these moments make.
    fn signatures(&self, levels: &[f64]) -> Result<Signatures, SimError> {
        Ok(Signatures::from_moments(
            &self.healthy,
            &self.faulty,
            levels,
        )?)
    }
}

/// The clean runs' moments behind
/// [`SignatureRuns::estimated_signatures_of`]
/// ([`SignatureRuns::noise_estimate_base`] makes it).
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseEstimateBase {
    prefix_frames: usize,
    levels: Vec<f64>,
    /// Per detector, over the whole runs.
    full: Vec<SetMoments>,
    /// Per detector, over the part the noisy runs are read over.
    prefix: Vec<SetMoments>,
}

impl NoiseEstimateBase {
    /// Frames at the start of each run read with noise.
    pub fn prefix_frames(&self) -> usize {
        self.prefix_frames
    }

    /// Refuses moments made by detectors other than this base's.
    fn check_made_by(&self, noisy: &[SetMoments]) -> Result<(), SimError> {
        if noisy.len() != self.full.len()
            || noisy.iter().zip(&self.full).any(|(n, f)| {
                n.healthy.names != f.healthy.names || n.healthy.timing != f.healthy.timing
            })
        {
            return Err(SimError::Detect(DetectError::Indicators {
                what: "detectors other than those the noise estimate's base was made with".into(),
            }));
        }
        Ok(())
    }

    /// The clean runs' signatures of every detector, bit for bit
    /// [`SignatureRuns::signatures_of`] without noise (made from the
    /// moments this holds, with no second pass over the runs).
    pub fn clean_signatures(&self) -> Result<Vec<Signatures>, SimError> {
        self.full
            .iter()
            .map(|m| m.signatures(&self.levels))
            .collect()
    }
}

/// The whole clean run's moments `full` moved by what noise moved those
/// of a part of it (`clean` to `noisy`).
fn noise_shifted(full: &RunMoments, clean: &RunMoments, noisy: &RunMoments) -> RunMoments {
    let moved = |f: &[f64], c: &[f64], n: &[f64]| -> Vec<f64> {
        f.iter()
            .zip(c)
            .zip(n)
            .map(|((f, c), n)| f + (n - c))
            .collect()
    };
    RunMoments {
        names: full.names.clone(),
        timing: full.timing,
        mean: moved(&full.mean, &clean.mean, &noisy.mean),
        variance: moved(&full.variance, &clean.variance, &noisy.variance)
            .into_iter()
            .map(|v| v.max(0.0))
            .collect(),
        rows: full.rows,
        gaps: full.gaps + noisy.gaps.saturating_sub(clean.gaps),
    }
}

/// What an antithetic pair (`plus`, `minus`) moved the `clean` moments by,
/// its terms of even order in the noise: half the pair's sum less the
/// clean; the gaps, those either added.
fn even_effect(plus: &RunMoments, minus: &RunMoments, clean: &RunMoments) -> RunMoments {
    let even = |p: &[f64], m: &[f64], c: &[f64]| -> Vec<f64> {
        p.iter()
            .zip(m)
            .zip(c)
            .map(|((p, m), c)| 0.5 * (p + m) - c)
            .collect()
    };
    RunMoments {
        names: clean.names.clone(),
        timing: clean.timing,
        mean: even(&plus.mean, &minus.mean, &clean.mean),
        variance: even(&plus.variance, &minus.variance, &clean.variance),
        rows: clean.rows,
        gaps: plus.gaps.max(minus.gaps).saturating_sub(clean.gaps),
    }
}

/// `base · own_weight + Σ terms[i] · weights[i]` over the non-zero
/// weights (with `own_weight` 1, `base` itself where every weight is 0,
/// bit for bit), a variance not below 0 where `floor`; the gaps, `base`'s
/// plus the most any of those terms has.
fn combined(
    base: &RunMoments,
    own_weight: f64,
    terms: &[&RunMoments],
    weights: &[f64],
    floor: bool,
) -> RunMoments {
    let at = |k: usize, of: fn(&RunMoments) -> &[f64]| -> f64 {
        // a weight of 1 is exact, so `base` with no other term is itself
        let own = of(base)[k] * own_weight;
        terms
            .iter()
            .zip(weights)
            .filter(|(_, w)| **w != 0.0)
            .fold(own, |m, (t, w)| m + of(t)[k] * w)
    };
    RunMoments {
        names: base.names.clone(),
        timing: base.timing,
        mean: (0..base.mean.len()).map(|k| at(k, |m| &m.mean)).collect(),
        variance: (0..base.variance.len())
            .map(|k| {
                let v = at(k, |m| &m.variance);
                if floor {
                    v.max(0.0)
                } else {
                    v
                }
            })
            .collect(),
        rows: base.rows,
        gaps: base.gaps
            + terms
                .iter()
                .zip(weights)
                .filter(|(_, w)| **w != 0.0)
                .map(|(t, _)| t.gaps)
                .max()
                .unwrap_or(0),
    }
}

/// Blocks of healthy running (one indicator row per detector window,
/// [`railfdi_detect::sequential::blocks_of`]) of `bogie` on each of
/// `scenarios`, simulated together ([`simulate_batch`]), with white sensor
/// noise `noise` (standard deviations, each run its own stream of `seed`)
/// and a fresh detector from `make` per run; the rows of the detector's
/// settle time are left out. What a calibration predicts its schedule at
/// unrecorded speeds from ([`railfdi_detect::calibrator::SignatureOutcome::simulated_healthy`]).
pub fn healthy_blocks(
    scenarios: &[Scenario],
    bogie: Bogie,
    noise: Option<[f64; 3]>,
    seed: u64,
    make: &MakeDetector<'_>,
) -> Result<railfdi_detect::sequential::Blocks, SimError> {
    if let Some(sigma) = noise {
        check_sigma(sigma)?;
    }
    let mut out = railfdi_detect::sequential::Blocks::default();
    let mut failed: Option<SimError> = None;
    each_simulated(scenarios, |i, [lead, trail]| {
        if failed.is_some() {
            return;
        }
        let mut frames = match bogie {
            Bogie::Leading => lead,
            Bogie::Trailing => trail,
        };
        if let Some(sigma) = noise {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(i as u64);
            frames
                .iter_mut()
                .for_each(|f| add_noise(f, sigma, &mut rng));
        }
        let mut detector = match make() {
            Ok(d) => d,
            Err(e) => {
                failed = Some(e.into());
                return;
            }
        };
        let timing = detector.timing();
        let first = (timing.settle_s() * timing.sample_rate_hz).ceil() as usize;
        let series = detector.run(&frames);
        let p = series.names.len();
        let mut blocks = railfdi_detect::sequential::BlockCollector::new(&timing);
        for r in (0..series.len()).filter(|&r| series.index[r] >= first) {
            blocks.push(series.index[r], series.speed_mps[r], series.row(r));
        }
        let blocks = blocks.into_blocks();
        out.speed_mps.extend_from_slice(&blocks.speed_mps);
        out.values
            .extend_from_slice(&blocks.values[..blocks.len(p) * p]);
    })?;
    match failed {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// What builds a fresh detector for each run.
pub type MakeDetector<'a> = dyn Fn() -> Result<Box<dyn Detector>, DetectError> + 'a;

/// Refuses a noise level that is negative or not finite, naming its
/// channel.
fn check_sigma(sigma: [f64; 3]) -> Result<(), SimError> {
    for (channel, value) in ["bounce", "pitch", "roll"].into_iter().zip(sigma) {
        if !(value.is_finite() && value >= 0.0) {
            return Err(SimError::NoiseSigma { channel, value });
        }
    }
    Ok(())
}

/// White Gaussian noise of standard deviation `sigma` on a frame's
/// bounce, pitch and roll, drawn in that order.
#[inline]
fn add_noise(f: &mut Frame, sigma: [f64; 3], rng: &mut ChaCha8Rng) {
    let mut g = || -> f64 { StandardNormal.sample(&mut *rng) };
    f.bounce_mps2 += sigma[0] * g();
    f.pitch_radps2 += sigma[1] * g();
    f.roll_radps2 += sigma[2] * g();
}

/// Calibrates fault signatures by simulation: a healthy run and one run
/// per corner of `bogie` and level (faults from t = 0), each of the
/// scenario's length, seeds `seed + 1`, `seed + 2`, ...; each run's
/// indicators are averaged from the detector's settle time on. `make`
/// builds a fresh detector for each run. To calibrate several detectors on
/// the same runs, use [`SignatureRuns`].
pub fn calibrate_signatures(
    make: &dyn Fn() -> Result<Box<dyn Detector>, DetectError>,
    scenario: &Scenario,
    bogie: Bogie,
    levels: &[f64],
) -> Result<Signatures, SimError> {
    SignatureRuns::simulate(scenario, bogie, levels)?.signatures(make)
}

/// Spread vehicles a [`railfdi_detect::SpreadMap`] is fitted on by
/// default (`railfdi calibrate`, the suite).
pub const SPREAD_VEHICLES: usize = 12;

/// Length of each run of the spread vehicles by default, s: on common
/// track a 20 s run resolves a vehicle's offset (12 vehicles of 20 s fit a
/// map as good as those of 60 s on tracks of their own).
pub const SPREAD_RUN_S: f64 = 20.0;

/// The shortest spread vehicle run `railfdi calibrate` and the suite take,
/// s: the detectors' 2 s window, their settling and a few seconds of rows
/// to average.
pub const MIN_SPREAD_RUN_S: f64 = 5.0;

/// The runs a [`railfdi_detect::SpreadMap`] is fitted on: the signature
/// runs of the nominal vehicle and of vehicles whose eight primary springs
/// and eight primary dampers each lie anywhere within `1 ± tolerance` of
/// the nominal's, all on the same stretches of track (common random
/// numbers: what differs between the vehicles' points is their
/// parameters' doing alone, so short runs resolve it).
#[derive(Debug, Clone)]
pub struct SpreadRuns {
    /// The tolerance, fraction.
    pub tolerance: f64,
    /// The nominal vehicle's runs.
    pub nominal: SignatureRuns,
    /// Each spread vehicle's runs.
    pub vehicles: Vec<SignatureRuns>,
    /// Each spread vehicle's parameters, in the order of `vehicles`.
    pub params: Vec<railfdi_vehicle::VehicleParams>,
}

impl SpreadRuns {
    /// Simulates the nominal vehicle of `base` and `vehicles` vehicles
    /// spread about it (uniform factors drawn from `seed`, one ChaCha8
    /// stream per vehicle) on `base`'s track, in one batch. Errors: a
    /// tolerance outside [0, 0.5), fewer than two vehicles, or what
    /// [`SignatureRuns::simulate_many`] refuses.
    pub fn simulate(
        base: &Scenario,
        bogie: Bogie,
        levels: &[f64],
        tolerance: f64,
        vehicles: usize,
        seed: u64,
    ) -> Result<Self, SimError> {
        if !(tolerance.is_finite() && (0.0..0.5).contains(&tolerance)) {
            return Err(SimError::Spread {
                reason: format!("tolerance {tolerance}; must be in [0, 0.5)"),
            });
        }
        if vehicles < 2 {
            return Err(SimError::Spread {
                reason: format!("{vehicles} vehicles; need at least 2"),
            });
        }
        let mut requests = vec![(base.clone(), bogie)];
        requests.extend((0..vehicles).map(|k| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(k as u64);
            let mut params = base.params.clone();
            for f in params
                .primary_stiffness_factors
                .iter_mut()
                .chain(params.primary_damping_factors.iter_mut())
            {
                *f *= 1.0 + tolerance * (2.0 * rng.random::<f64>() - 1.0);
            }
            (
                Scenario {
                    params,
                    ..base.clone()
                },
                bogie,
            )
        }));
        let params = requests[1..]
            .iter()
            .map(|(s, _)| s.params.clone())
            .collect();
        let mut all = SignatureRuns::simulate_many(&requests, levels)?.into_iter();
        let nominal = all.next().ok_or_else(|| SimError::Spread {
            reason: "no nominal runs came back".into(),
        })?;
        Ok(Self {
            tolerance,
            nominal,
            vehicles: all.collect(),
            params,
        })
    }

    /// The spread map of the detector `make` builds
    /// ([`railfdi_detect::SpreadMap::fit`] with `ridge`), to be applied to
    /// signatures of the same detector however long their runs.
    pub fn map(
        &self,
        make: &dyn Fn() -> Result<Box<dyn Detector>, DetectError>,
        ridge: f64,
    ) -> Result<railfdi_detect::SpreadMap, SimError> {
        let nominal = self.nominal.signatures(make)?;
        let vehicles = self
            .vehicles
            .iter()
            .map(|v| v.signatures(make))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(railfdi_detect::SpreadMap::fit(&nominal, &vehicles, ridge)?)
    }
}
