//! A simple seeded track excitation for checks, examples and benchmarks.
//!
//! This is the thesis's track model reduced to its core (thesis 2.6): per
//! rail, Gaussian white vertical velocity through a first-order low-pass
//! (80 Hz by default), integrated to displacement; the right rail is the
//! left plus a fraction (10 %) of an independent track; each wheelset sees
//! the same profile delayed by its distance behind the leading wheelset over
//! the speed, rounded to whole samples. Realistic spectra, speed profiles
//! and fractional delays are in the `railfdi-track` crate (`TrackInput`),
//! which builds on this crate; this module exists so the vehicle crate can
//! be exercised on its own.

use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::error::{non_negative, positive, VehicleError};
use crate::geometry::DamperId;
use crate::params::VehicleParams;
use crate::simulate::WheelInput;

/// Which velocity the dampers see.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputVariant {
    /// Dampers and springs see the same low-passed track (velocity is the
    /// derivative of displacement).
    #[default]
    Consistent,
    /// Dampers see the white velocity before the low-pass while springs see
    /// the low-passed displacement: the quirk that matches the thesis's
    /// chapter 5 numbers.
    Thesis,
}

/// Band-limited white-velocity track at constant speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WhiteVelocityTrack {
    /// Vehicle speed, m/s.
    pub speed_mps: f64,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// RMS of the low-passed track velocity, m/s. Everything downstream is
    /// proportional to it (also with bilinear dampers, whose force is
    /// positively homogeneous in velocity).
    pub velocity_rms_mps: f64,
    /// Corner frequency of the first-order low-pass, Hz.
    pub lowpass_hz: f64,
    /// Right rail = left rail + this fraction of an independent track.
    pub right_rail_fraction: f64,
    /// Which velocity the dampers see.
    pub variant: InputVariant,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
}

impl Default for WhiteVelocityTrack {
    fn default() -> Self {
        Self {
            speed_mps: 50.0,
            sample_rate_hz: 1000.0,
            velocity_rms_mps: 0.01,
            lowpass_hz: 80.0,
            right_rail_fraction: 0.1,
            variant: InputVariant::Consistent,
            seed: 1,
        }
    }
}

impl WhiteVelocityTrack {
    /// Delay of each wheelset behind the leading one, in whole samples:
    /// leading front, leading rear, trailing front, trailing rear.
    pub fn wheelset_delays(&self, p: &VehicleParams) -> [usize; 4] {
        let x = [
            p.bogie_semi_spacing_m + p.semi_wheelbase_m,
            p.bogie_semi_spacing_m - p.semi_wheelbase_m,
            -p.bogie_semi_spacing_m + p.semi_wheelbase_m,
            -p.bogie_semi_spacing_m - p.semi_wheelbase_m,
        ];
        x.map(|xi| ((x[0] - xi) / self.speed_mps * self.sample_rate_hz).round() as usize)
    }

    /// `n` samples of wheel inputs for a vehicle with parameters `p`.
    pub fn generate(&self, p: &VehicleParams, n: usize) -> Result<Vec<WheelInput>, VehicleError> {
        positive("speed_mps", self.speed_mps)?;
        positive("sample_rate_hz", self.sample_rate_hz)?;
        positive("lowpass_hz", self.lowpass_hz)?;
        non_negative("velocity_rms_mps", self.velocity_rms_mps)?;
        non_negative("right_rail_fraction", self.right_rail_fraction)?;
        let delays = self.wheelset_delays(p);
        let len = n + delays[3];
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let left = self.rail(&mut rng, len);
        let extra = self.rail(&mut rng, len);
        let right = Rail {
            white: zip_add(&left.white, &extra.white, self.right_rail_fraction),
            velocity: zip_add(&left.velocity, &extra.velocity, self.right_rail_fraction),
            displacement: zip_add(
                &left.displacement,
                &extra.displacement,
                self.right_rail_fraction,
            ),
        };
        let mut out = vec![WheelInput::default(); n];
        for (i, w) in out.iter_mut().enumerate() {
            for id in DamperId::ALL {
                let wheelset = id.wheelset();
                let rail = if id.corner.y_sign() > 0.0 {
                    &left
                } else {
                    &right
                };
                let k = i + delays[3] - delays[wheelset];
                w.displacement_m[id.index()] = rail.displacement[k];
                w.velocity_mps[id.index()] = match self.variant {
                    InputVariant::Consistent => rail.velocity[k],
                    InputVariant::Thesis => rail.white[k],
                };
            }
        }
        Ok(out)
    }

    fn rail(&self, rng: &mut ChaCha8Rng, len: usize) -> Rail {
        let a = (-2.0 * std::f64::consts::PI * self.lowpass_hz / self.sample_rate_hz).exp();
        // Var of y[n] = a y[n-1] + (1-a) w[n] is σ_w² (1-a)/(1+a).
        let sigma_w = self.velocity_rms_mps * ((1.0 + a) / (1.0 - a)).sqrt();
        let dt = 1.0 / self.sample_rate_hz;
        let mut rail = Rail {
            white: Vec::with_capacity(len),
            velocity: Vec::with_capacity(len),
            displacement: Vec::with_capacity(len),
        };
        let (mut y, mut z) = (0.0, 0.0);
        for _ in 0..len {
            let g: f64 = rng.sample(StandardNormal);
            let w = sigma_w * g;
            let y_new = a * y + (1.0 - a) * w;
            // Trapezoid: the exact integral of a linearly interpolated velocity.
            z += 0.5 * dt * (y + y_new);
            y = y_new;
            rail.white.push(w);
            rail.velocity.push(y);
            rail.displacement.push(z);
        }
        rail
    }
}

struct Rail {
    white: Vec<f64>,
    velocity: Vec<f64>,
    displacement: Vec<f64>,
}

fn zip_add(a: &[f64], b: &[f64], k: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + k * y).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Bogie, Corner};

    #[test]
    fn rear_wheelset_repeats_front_after_the_delay() {
        let p = VehicleParams::default();
        let t = WhiteVelocityTrack::default();
        let d = t.wheelset_delays(&p);
        assert_eq!(d, [0, 50, 380, 430]);
        let w = t.generate(&p, 1000).expect("valid");
        let fl = DamperId::new(Bogie::Leading, Corner::FrontLeft).index();
        let rl = DamperId::new(Bogie::Leading, Corner::RearLeft).index();
        let tfl = DamperId::new(Bogie::Trailing, Corner::FrontLeft).index();
        for i in 0..500 {
            assert_eq!(w[i + 50].displacement_m[rl], w[i].displacement_m[fl]);
            assert_eq!(w[i + 380].velocity_mps[tfl], w[i].velocity_mps[fl]);
        }
    }

    #[test]
    fn velocity_rms_is_as_asked() {
        let p = VehicleParams::default();
        let t = WhiteVelocityTrack {
            right_rail_fraction: 0.0,
            ..WhiteVelocityTrack::default()
        };
        let w = t.generate(&p, 200_000).expect("valid");
        let rms =
            (w.iter().map(|x| x.velocity_mps[0].powi(2)).sum::<f64>() / w.len() as f64).sqrt();
        assert!((rms / 0.01 - 1.0).abs() < 0.02, "rms {rms}");
        // no right-rail difference: both rails identical
        assert!(w.iter().all(|x| x.displacement_m[0] == x.displacement_m[1]));
    }

    #[test]
    fn bad_speed_is_named() {
        let t = WhiteVelocityTrack {
            speed_mps: 0.0,
            ..WhiteVelocityTrack::default()
        };
        assert!(matches!(
            t.generate(&VehicleParams::default(), 10),
            Err(VehicleError::NotPositive {
                field: "speed_mps",
                ..
            })
        ));
    }
}
