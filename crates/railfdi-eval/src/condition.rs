//! An operating condition of an evaluation: speed (constant, or varying
//! within a range), track family and damper law, and the scenario a
//! vehicle runs in it.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use railfdi_sim::Scenario;
use railfdi_track::{
    Generator, InputVariant, LineConfig, ProfileConfig, RailJoints, SpeedProfile, TrackFeatures,
    TrackSpectrum,
};
use railfdi_vehicle::{DamperLaw, FaultSchedule, VehicleParams};

use crate::tracks::SuiteTrack;
use crate::EvalError;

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
    /// The line, for [`SuiteTrack::Line`]: every recording runs on its own
    /// stretch of it ([`Condition::stretch_start_m`]).
    pub line: Option<LineConfig>,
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

/// Spacing of the stretches recordings take on a line, m: recording
/// `seed` starts at `(seed mod 1000)` of these, so recordings of one
/// vehicle lie kilometres apart on its line, where its quality differs.
pub const STRETCH_SPACING_M: f64 = 25_000.0;

impl Condition {
    /// Where recording `seed` starts on the condition's line, m.
    pub fn stretch_start_m(seed: u64) -> f64 {
        (seed % 1000) as f64 * STRETCH_SPACING_M
    }

    /// The stretch of the line recording `seed` runs on for `duration_s`
    /// at up to `fastest_mps` (and the vehicle's length), for
    /// [`SuiteTrack::Line`]; `None` for the other families.
    fn stretch(
        &self,
        duration_s: f64,
        fastest_mps: f64,
        seed: u64,
    ) -> Result<Option<std::sync::Arc<railfdi_track::Profile>>, EvalError> {
        let Some(line) = &self.line else {
            return Ok(None);
        };
        let length_m = fastest_mps * duration_s + 100.0;
        let profile = line.stretch(Self::stretch_start_m(seed), length_m, seed)?;
        Ok(Some(std::sync::Arc::new(profile)))
    }

    /// The speed as a table shows it: `50 m/s` or `30-70 m/s`.
    pub fn speed_label(&self) -> String {
        match self.varying_mps {
            Some((lo, hi)) => format!("{lo}-{hi} m/s"),
            None => format!("{} m/s", self.speed_mps),
        }
    }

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
                ..ProfileConfig::new(self.spectrum.clone(), Generator::Spectral)
            },
            measured: self.stretch(duration_s, hi, seed)?,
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
            ProfileConfig::new(self.spectrum.clone(), Generator::Spectral)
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
            measured: self.stretch(duration_s, self.speed_mps, seed)?,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_recording_of_a_line_runs_on_its_own_stretch_of_it() {
        let track = SuiteTrack::Line { corrugation: true };
        let line = track.line(3, 0).expect("a line");
        let condition = Condition {
            speed_mps: 50.0,
            track,
            spectrum: line.profile.spectrum.clone(),
            features: TrackFeatures::none(),
            line: Some(line),
            damper: DamperLaw::Linear,
            varying_mps: None,
        };
        let (a, b) = (
            condition.scenario(10.0, 7).expect("valid"),
            condition.scenario(10.0, 8).expect("valid"),
        );
        let (pa, pb) = (
            a.measured.clone().expect("a stretch"),
            b.measured.clone().expect("a stretch"),
        );
        assert_eq!(pa.start_m, 7.0 * STRETCH_SPACING_M);
        assert_eq!(pb.start_m, 8.0 * STRETCH_SPACING_M);
        // long enough for the run and the vehicle
        assert!(pa.end_m() - pa.start_m >= 50.0 * 10.0 + 100.0 - 0.1);
        let [lead, _] = a.simulate().expect("simulates");
        assert_eq!(lead.len(), 10_000);
        // a varying speed covers its fastest
        let varying = Condition {
            varying_mps: Some((30.0, 70.0)),
            ..condition
        };
        let v = varying.scenario(10.0, 9).expect("valid");
        let p = v.measured.clone().expect("a stretch");
        assert!(p.end_m() - p.start_m >= 70.0 * 10.0);
        v.simulate().expect("simulates");
    }
}
