//! Scenario files (TOML) for `railfdi simulate`.

use serde::Deserialize;

use railfdi_sim::Scenario;
use railfdi_track::{
    Generator, InputVariant, IsolatedDefects, ProfileConfig, RailJoints, SpeedPoint, SpeedProfile,
    TrackFeatures, TrackSpectrum,
};
use railfdi_vehicle::{
    Bogie, Corner, DamperId, DamperLaw, Fault, FaultSchedule, NoiseScale, SensorNoise,
    VehicleParams,
};

/// A scenario file. Every field has a default: the thesis set-up at
/// 50 m/s, bilinear dampers, healthy, 20 s.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ScenarioFile {
    #[serde(default = "default_duration")]
    duration_s: f64,
    #[serde(default = "default_rate")]
    sample_rate_hz: f64,
    #[serde(default = "default_seed")]
    seed: u64,
    /// `consistent` or `thesis`.
    #[serde(default = "default_input")]
    input: String,
    /// `linear` or `bilinear`.
    #[serde(default = "default_damper")]
    damper: String,
    #[serde(default)]
    speed: SpeedSection,
    #[serde(default)]
    track: TrackSection,
    noise: Option<NoiseSection>,
    #[serde(default)]
    faults: Vec<FaultSection>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SpeedSection {
    constant_mps: Option<f64>,
    /// `[[time_s, speed_mps], ...]`, piecewise linear.
    table: Option<Vec<[f64; 2]>>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TrackSection {
    spectrum: Option<String>,
    generator: Option<String>,
    /// A measured profile (CSV `distance_m,left_m,right_m`), relative to
    /// the scenario file's folder; replaces the random track.
    measured: Option<String>,
    /// The FRA/ERRI shape with constants of its own, instead of `spectrum`.
    shape: Option<ShapeSection>,
    /// Dipped rail joints on the random profile.
    joints: Option<JointsSection>,
    /// Isolated defects on the random profile.
    defects: Option<DefectsSection>,
}

/// `S = A Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ShapeSection {
    roughness_m2_rad_per_m: f64,
    #[serde(default)]
    low_corner_rad_per_m: f64,
    critical_rad_per_m: f64,
}

/// Every key defaults to [`RailJoints::typical`].
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointsSection {
    pitch_m: Option<f64>,
    depth_m: Option<f64>,
    length_m: Option<f64>,
    phase_m: Option<f64>,
    stagger_m: Option<f64>,
}

/// Every key defaults to [`IsolatedDefects::typical`].
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct DefectsSection {
    per_km: Option<f64>,
    min_depth_m: Option<f64>,
    max_depth_m: Option<f64>,
    min_length_m: Option<f64>,
    max_length_m: Option<f64>,
}

impl TrackSection {
    /// The spectrum: a catalogue name or a `[track.shape]`, not both.
    fn spectrum(&self) -> Result<(TrackSpectrum, &str), String> {
        match (&self.spectrum, &self.shape) {
            (Some(_), Some(_)) => Err("[track]: give spectrum or [track.shape], not both".into()),
            (_, Some(sh)) => {
                let s = TrackSpectrum::Rational {
                    roughness_m2_rad_per_m: sh.roughness_m2_rad_per_m,
                    low_corner_rad_per_m: sh.low_corner_rad_per_m,
                    critical_rad_per_m: sh.critical_rad_per_m,
                };
                s.validate().map_err(|e| format!("[track.shape]: {e}"))?;
                Ok((s, "shape"))
            }
            (name, None) => {
                let name = name.as_deref().unwrap_or("thesis");
                let s = name.parse().map_err(|e| format!("[track]: {e}"))?;
                Ok((s, name))
            }
        }
    }

    fn features(&self) -> TrackFeatures {
        let joints = self.joints.as_ref().map(|j| {
            let t = RailJoints::typical();
            RailJoints {
                pitch_m: j.pitch_m.unwrap_or(t.pitch_m),
                depth_m: j.depth_m.unwrap_or(t.depth_m),
                length_m: j.length_m.unwrap_or(t.length_m),
                phase_m: j.phase_m.unwrap_or(t.phase_m),
                stagger_m: j.stagger_m.unwrap_or(t.stagger_m),
            }
        });
        let defects = self.defects.as_ref().map(|d| {
            let t = IsolatedDefects::typical();
            IsolatedDefects {
                per_km: d.per_km.unwrap_or(t.per_km),
                min_depth_m: d.min_depth_m.unwrap_or(t.min_depth_m),
                max_depth_m: d.max_depth_m.unwrap_or(t.max_depth_m),
                min_length_m: d.min_length_m.unwrap_or(t.min_length_m),
                max_length_m: d.max_length_m.unwrap_or(t.max_length_m),
            }
        });
        TrackFeatures { joints, defects }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct NoiseSection {
    /// Standard deviation as a fraction of each channel's peak.
    level: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct FaultSection {
    /// `leading` or `trailing`.
    bogie: String,
    /// `FL`, `FR`, `RL` or `RR`.
    corner: String,
    remaining: f64,
    onset_s: f64,
}

fn default_duration() -> f64 {
    20.0
}
fn default_rate() -> f64 {
    1000.0
}
fn default_seed() -> u64 {
    1
}
fn default_input() -> String {
    "consistent".into()
}
fn default_damper() -> String {
    "bilinear".into()
}

pub(crate) fn parse_input(s: &str) -> Result<InputVariant, String> {
    match s {
        "consistent" => Ok(InputVariant::Consistent),
        "thesis" => Ok(InputVariant::Thesis),
        other => Err(format!("input `{other}`: consistent or thesis")),
    }
}

impl ScenarioFile {
    /// Reads the scenario file `path` whose contents are `text`.
    pub(crate) fn from_toml(path: &std::path::Path, text: &str) -> Result<Self, String> {
        crate::toml_text::parse(path, text)
    }

    /// The scenario; `dir` is the scenario file's folder, against which a
    /// measured profile's path is resolved.
    pub(crate) fn to_scenario(&self, dir: &std::path::Path) -> Result<Scenario, String> {
        let variant = parse_input(&self.input)?;
        let damper_law: DamperLaw = self.damper.parse().map_err(|e| format!("damper: {e}"))?;
        let speed = match (&self.speed.constant_mps, &self.speed.table) {
            (Some(v), None) => SpeedProfile::Constant { speed_mps: *v },
            (None, Some(t)) => SpeedProfile::Table(
                t.iter()
                    .map(|p| SpeedPoint {
                        time_s: p[0],
                        speed_mps: p[1],
                    })
                    .collect(),
            ),
            (None, None) => SpeedProfile::Constant { speed_mps: 50.0 },
            (Some(_), Some(_)) => {
                return Err("[speed]: give constant_mps or table, not both".into())
            }
        };
        speed.validate().map_err(|e| format!("[speed]: {e}"))?;
        let reference_speed = match &speed {
            SpeedProfile::Constant { speed_mps } => *speed_mps,
            SpeedProfile::Table(t) => t.iter().map(|p| p.speed_mps).fold(0.0, f64::max),
            SpeedProfile::Ramp {
                initial_mps,
                final_mps,
                ..
            } => initial_mps.max(*final_mps),
        };
        let (spectrum, name) = self.track.spectrum()?;
        let generator = match self.track.generator.as_deref() {
            None if name == "thesis" => Generator::Thesis,
            None => Generator::Spectral,
            Some(g) => Generator::ALL
                .into_iter()
                .find(|x| x.name() == g)
                .ok_or_else(|| format!("[track] generator `{g}`: thesis, shaping or spectral"))?,
        };
        let profile = if name == "thesis" && generator == Generator::Thesis {
            // the thesis's 80 Hz scheme, at the highest speed of the profile
            ProfileConfig::thesis(reference_speed, self.sample_rate_hz)
                .map_err(|e| e.to_string())?
        } else {
            ProfileConfig::new(spectrum, generator)
        };
        let features = self.track.features();
        if self.track.measured.is_some() && !features.is_empty() {
            return Err(
                "[track]: joints and defects go on a random track, not on a measured one".into(),
            );
        }
        let profile = ProfileConfig {
            features,
            ..profile
        };
        profile.validate().map_err(|e| format!("[track]: {e}"))?;
        let faults = self
            .faults
            .iter()
            .map(|f| {
                Ok(Fault::new(
                    DamperId::new(
                        f.bogie
                            .parse::<Bogie>()
                            .map_err(|e| format!("[[faults]]: {e}"))?,
                        f.corner
                            .parse::<Corner>()
                            .map_err(|e| format!("[[faults]]: {e}"))?,
                    ),
                    f.remaining,
                    f.onset_s,
                ))
            })
            .collect::<Result<Vec<_>, String>>()?;
        let measured = match &self.track.measured {
            None => None,
            Some(_) if variant != InputVariant::Consistent => {
                return Err("[track] measured: a measured profile has no white slope; use input = \"consistent\"".into())
            }
            Some(file) => Some(std::sync::Arc::new(crate::profile_file::read(&dir.join(file))?)),
        };
        let scenario = Scenario {
            params: VehicleParams::default(),
            measured,
            damper_law,
            faults: FaultSchedule::new(faults).map_err(|e| format!("[[faults]]: {e}"))?,
            profile,
            variant,
            speed,
            noise: self.noise.as_ref().map(|n| SensorNoise {
                level: n.level,
                scale: NoiseScale::Peak,
                seed: 0,
            }),
            duration_s: self.duration_s,
            sample_rate_hz: self.sample_rate_hz,
            seed: self.seed,
        };
        scenario.validate().map_err(|e| e.to_string())?;
        Ok(scenario)
    }
}
