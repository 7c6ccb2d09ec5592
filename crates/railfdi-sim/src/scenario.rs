//! Scenarios and signature runs: a scenario (vehicle, dampers, faults,
//! track, speed, noise, seed) becomes the sensor-box frames of both
//! bogies; fault signatures are calibrated from such runs.

use railfdi_detect::{DetectError, Detector, Frame, IndicatorSeries, Signatures};
use std::sync::Arc;

use railfdi_track::{
    run_on_profile, wheelset_offsets_m, InputVariant, Profile, ProfileConfig, SpeedProfile,
    TrackInput,
};
use railfdi_vehicle::{
    Bogie, Corner, DamperId, DamperLaw, Fault, FaultSchedule, SensorNoise, SimConfig, Simulator,
    VehicleModel, VehicleParams,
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
        let samples = self.samples()?;
        let fs = self.sample_rate_hz;
        // checked once: the track's wheel positions and the model use them
        let params = self.params.clone().check()?;
        let (inputs, speed_mps) = match &self.measured {
            Some(measured) => {
                // the file's first point under the rearmost wheelset
                let shifted = Profile {
                    start_m: -wheelset_offsets_m(&params)[3],
                    ..(**measured).clone()
                };
                let run =
                    run_on_profile(&shifted, &self.speed, &params, fs, samples, self.variant)?;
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
                        ..self.profile
                    },
                    speed: self.speed.clone(),
                    sample_rate_hz: fs,
                    variant: self.variant,
                };
                let run = track.generate(&params, samples)?;
                (run.inputs, run.speed_mps)
            }
        };
        let model = VehicleModel::from_checked(params);
        let mut sim = Simulator::new(
            &model,
            SimConfig {
                sample_rate_hz: fs,
                damper_law: self.damper_law,
                faults: self.faults.clone(),
                ..SimConfig::default()
            },
        )?;
        let mut response = sim.run(&inputs)?;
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
            (0..samples)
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
        let mut seed = scenario.seed;
        let mut next = |s: Scenario| {
            seed += 1;
            Scenario { seed, ..s }
        };
        let [a, b] = next(Scenario {
            faults: FaultSchedule::healthy(),
            ..scenario.clone()
        })
        .simulate()?;
        let healthy = if bogie == Bogie::Leading { a } else { b };
        let mut faulty: [Vec<Vec<Frame>>; 4] = Default::default();
        for (c, corner) in Corner::ALL.into_iter().enumerate() {
            for level in levels {
                let [a, b] = next(scenario.with_fault(bogie, corner, *level, 0.0)?).simulate()?;
                faulty[c].push(if bogie == Bogie::Leading { a } else { b });
            }
        }
        Ok(Self {
            bogie,
            levels: levels.to_vec(),
            healthy,
            faulty,
        })
    }

    /// Signatures of the detector `make` builds (a fresh one per run),
    /// each run averaged from the detector's settle time on
    /// ([`railfdi_detect::Timing::settle_s`]).
    pub fn signatures(
        &self,
        make: &dyn Fn() -> Result<Box<dyn Detector>, DetectError>,
    ) -> Result<Signatures, SimError> {
        let run =
            |frames: &[Frame]| -> Result<IndicatorSeries, DetectError> { Ok(make()?.run(frames)) };
        let healthy = run(&self.healthy)?;
        let mut faulty: [Vec<IndicatorSeries>; 4] = Default::default();
        for (c, per_level) in self.faulty.iter().enumerate() {
            for frames in per_level {
                faulty[c].push(run(frames)?);
            }
        }
        Ok(Signatures::from_runs(&healthy, &faulty, &self.levels)?)
    }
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
