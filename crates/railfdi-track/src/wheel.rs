//! Wheel-rail inputs for the vehicle crate: displacement and velocity under
//! each of the 8 wheels, from a profile in distance and a speed profile.
//!
//! The leading wheelset is at distance `s(t)` (m travelled since t = 0); the
//! others follow at fixed distances behind it (`2 L_bx` within a bogie,
//! `2 (L_bdx − L_bx)` between bogies), so at constant speed they see the
//! same track delayed by `2 L_bx / V` and `2 (L_bdx − L_bx) / V`, and under
//! any speed profile by whatever time it takes to cover that distance.
//! Delays need not be whole samples: the profile is interpolated (cubic
//! Hermite) at each wheel's position.
//!
//! ```
//! use railfdi_track::{InputVariant, TrackInput};
//! use railfdi_vehicle::CheckedParams;
//! // the thesis's track at 50 m/s, 1 kHz, consistent input, 2 s
//! let track = TrackInput::thesis(50.0, InputVariant::Consistent)?;
//! let run = track.generate(&CheckedParams::default(), 2000)?;
//! assert_eq!(run.inputs.len(), 2000);
//! assert!((run.distance_m[1999] - 99.95).abs() < 1e-9);
//! # Ok::<(), railfdi_track::TrackError>(())
//! ```

pub use railfdi_vehicle::excitation::InputVariant;
use railfdi_vehicle::{CheckedParams, DamperId, VehicleParams, WheelInput};

use crate::error::{positive, TrackError};
use crate::profile::{linear, CellWeights, Profile, ProfileConfig, Rail};
use crate::speed::{Kinematics, SpeedProfile};

/// Distance of each wheelset behind the leading one, m: leading bogie front
/// and rear, trailing bogie front and rear, `[0, 2 L_bx, 2 L_bdx,
/// 2 (L_bdx + L_bx)]`.
pub fn wheelset_offsets_m(p: &VehicleParams) -> [f64; 4] {
    p.wheelset_offsets_m()
}

/// Wheelset (0..4, as [`wheelset_offsets_m`]) and rail of each contact in
/// [`DamperId::ALL`] order.
pub fn contact_layout() -> [(usize, Rail); 8] {
    DamperId::ALL.map(|id| {
        let wheelset = id.wheelset();
        let rail = if id.corner.y_sign() > 0.0 {
            Rail::Left
        } else {
            Rail::Right
        };
        (wheelset, rail)
    })
}

/// A track run: profile, speed profile, sampling and input variant.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackInput {
    /// The random profile.
    pub profile: ProfileConfig,
    /// Speed over time.
    pub speed: SpeedProfile,
    /// Sample rate of the wheel inputs, Hz.
    pub sample_rate_hz: f64,
    /// Which velocity the dampers see.
    pub variant: InputVariant,
}

/// Wheel inputs with the vehicle's position and speed at each sample.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackRun {
    /// The generated profile (both rails).
    pub profile: Profile,
    /// Inputs for the vehicle simulator, one per sample from t = 0.
    pub inputs: Vec<WheelInput>,
    /// Distance of the leading wheelset at each sample, m.
    pub distance_m: Vec<f64>,
    /// Speed at each sample, m/s.
    pub speed_mps: Vec<f64>,
}

impl TrackInput {
    /// The thesis's track (see [`ProfileConfig::thesis`]) at constant speed,
    /// 1 kHz.
    pub fn thesis(speed_mps: f64, variant: InputVariant) -> Result<Self, TrackError> {
        let fs = 1000.0;
        Ok(Self {
            profile: ProfileConfig::thesis(speed_mps, fs)?,
            speed: SpeedProfile::Constant { speed_mps },
            sample_rate_hz: fs,
            variant,
        })
    }

    /// Generates the profile needed for `samples` samples and the wheel
    /// inputs of a vehicle with (checked) parameters `params`.
    pub fn generate(&self, params: &CheckedParams, samples: usize) -> Result<TrackRun, TrackError> {
        let fs = positive("sample_rate_hz", self.sample_rate_hz)?;
        let profile = self.profile.check()?;
        if self.variant == InputVariant::Thesis
            && self.profile.generator != crate::profile::Generator::Thesis
        {
            return Err(TrackError::VariantNeedsThesisGenerator);
        }
        let kin = self.speed.kinematics()?;
        let offsets = wheelset_offsets_m(params);
        let dx = self.profile.spacing_m;
        let end_s = samples.saturating_sub(1) as f64 / fs;
        let start_m = -(offsets[3] + 2.0 * dx);
        let length_m = kin.distance_m(end_s) - start_m + 2.0 * dx;
        let profile = profile.generate(start_m, length_m)?;
        let (inputs, distance_m, speed_mps) =
            sample_wheels(&profile, &kin, &offsets, fs, samples, self.variant)?;
        Ok(TrackRun {
            profile,
            inputs,
            distance_m,
            speed_mps,
        })
    }
}

type Sampled = (Vec<WheelInput>, Vec<f64>, Vec<f64>);

fn sample_wheels(
    profile: &Profile,
    kin: &Kinematics,
    offsets: &[f64; 4],
    fs: f64,
    samples: usize,
    variant: InputVariant,
) -> Result<Sampled, TrackError> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked just above).
        return unsafe { sample_wheels_avx2(profile, kin, offsets, fs, samples, variant) };
    }
    sample_wheels_body(profile, kin, offsets, fs, samples, variant)
}

/// [`sample_wheels`] compiled with AVX2's 256-bit lanes: the same
/// operations lane by lane (no fused multiply-add), so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sample_wheels_avx2(
    profile: &Profile,
    kin: &Kinematics,
    offsets: &[f64; 4],
    fs: f64,
    samples: usize,
    variant: InputVariant,
) -> Result<Sampled, TrackError> {
    sample_wheels_body(profile, kin, offsets, fs, samples, variant)
}

#[inline(always)]
fn sample_wheels_body(
    profile: &Profile,
    kin: &Kinematics,
    offsets: &[f64; 4],
    fs: f64,
    samples: usize,
    variant: InputVariant,
) -> Result<Sampled, TrackError> {
    // each contact's wheelset and rail (0 left, 1 right)
    let contacts =
        contact_layout().map(|(wheelset, rail)| (wheelset, usize::from(rail == Rail::Right)));
    let rails = [&profile.left, &profile.right];
    // the thesis variant's white slopes, `None` where a rail has none
    let white = match (&profile.left.white_slope, &profile.right.white_slope) {
        (Some(left), Some(right)) => Some([left.as_slice(), right.as_slice()]),
        _ => None,
    };
    let mut inputs = Vec::with_capacity(samples);
    let mut distance_m = Vec::with_capacity(samples);
    let mut speed_mps = Vec::with_capacity(samples);
    let contact_rail = contacts.map(|(_, rail)| rail);
    for n in 0..samples {
        let t = n as f64 / fs;
        let (s, v) = kin.at(t);
        let mut w = WheelInput::default();
        match variant {
            InputVariant::Consistent => {
                // the four wheelsets' cells, then the eight contacts'
                // elevations and slopes, each side by side
                let mut positions = [0.0; 4];
                for (p, offset) in positions.iter_mut().zip(offsets) {
                    *p = s - offset;
                }
                let (cell, place) = profile.locate4(&positions)?;
                let (elevation_m, slope) = profile.elevation_slope8(
                    &contact_rail,
                    &contacts.map(|(wheelset, _)| cell[wheelset & 3]),
                    &contacts.map(|(wheelset, _)| place[wheelset & 3]),
                );
                w.displacement_m = elevation_m;
                w.velocity_mps = slope.map(|slope| v * slope);
            }
            InputVariant::Thesis => {
                // each wheelset's cell and weights, both rails and both
                // quantities read from them
                let mut cells = [(0usize, 0.0f64); 4];
                for (cell, offset) in cells.iter_mut().zip(offsets) {
                    *cell = profile.locate(s - offset)?;
                }
                let weights = cells.map(|(_, u)| CellWeights::at(u));
                let white = white.ok_or(TrackError::VariantNeedsThesisGenerator)?;
                for (k, &(wheelset, rail)) in contacts.iter().enumerate() {
                    let (i, u) = cells[wheelset];
                    w.displacement_m[k] = profile
                        .elevation_slope(rails[rail], i, &weights[wheelset])
                        .0;
                    w.velocity_mps[k] = v * linear(white[rail], i, u);
                }
            }
        }
        inputs.push(w);
        distance_m.push(s);
        speed_mps.push(v);
    }
    Ok((inputs, distance_m, speed_mps))
}

/// Wheel inputs on an existing profile (e.g. a measured one,
/// [`Profile::from_measured`]), with the vehicle's position and speed at
/// each sample.
/// The leading wheelset starts at distance 0, so the profile must start at
/// or before `−wheelset_offsets_m(params)[3]` (the rearmost wheelset) and
/// reach the distance run at the last sample; otherwise the error says how
/// much is missing.
pub fn run_on_profile(
    profile: &Profile,
    speed: &SpeedProfile,
    params: &CheckedParams,
    sample_rate_hz: f64,
    samples: usize,
    variant: InputVariant,
) -> Result<WheelRun, TrackError> {
    let fs = positive("sample_rate_hz", sample_rate_hz)?;
    let kin = speed.kinematics()?;
    let offsets = wheelset_offsets_m(params);
    let first = -offsets[3];
    let last = kin.distance_m(samples.saturating_sub(1) as f64 / fs);
    if profile.start_m > first || profile.end_m() < last {
        return Err(TrackError::Measured {
            what: format!(
                "the run needs track from {first:.2} m (the rearmost wheelset at the start) to {last:.2} m (the leading one at the end); the profile covers [{:.2}, {:.2}] m",
                profile.start_m,
                profile.end_m()
            ),
        });
    }
    let (inputs, distance_m, speed_mps) =
        sample_wheels(profile, &kin, &offsets, fs, samples, variant)?;
    Ok(WheelRun {
        inputs,
        distance_m,
        speed_mps,
    })
}

/// Wheel inputs on a given profile, with the vehicle's position and speed
/// at each sample ([`run_on_profile`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelRun {
    /// Inputs at each sample.
    pub inputs: Vec<WheelInput>,
    /// Distance of the leading wheelset at each sample, m.
    pub distance_m: Vec<f64>,
    /// Speed at each sample, m/s.
    pub speed_mps: Vec<f64>,
}

/// Wheel inputs at `sample_rate_hz` for `samples` samples from an existing
/// profile, which must cover every wheel's position (else
/// [`TrackError::OutsideProfile`]).
pub fn wheel_inputs(
    profile: &Profile,
    speed: &SpeedProfile,
    params: &CheckedParams,
    sample_rate_hz: f64,
    samples: usize,
    variant: InputVariant,
) -> Result<Vec<WheelInput>, TrackError> {
    let fs = positive("sample_rate_hz", sample_rate_hz)?;
    let kin = speed.kinematics()?;
    let offsets = wheelset_offsets_m(params);
    Ok(sample_wheels(profile, &kin, &offsets, fs, samples, variant)?.0)
}
