//! Sensor noise: independent Gaussian noise per channel, seeded.

use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::error::VehicleError;

/// What a noise level is relative to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseScale {
    /// Standard deviation = level × the channel's peak absolute value (the
    /// thesis uses 2.5 % of the ideal signal's maximum).
    Peak,
    /// Standard deviation = level × the channel's RMS.
    Rms,
    /// Standard deviation = level, in the channel's units.
    Absolute,
}

/// Gaussian measurement noise.
///
/// The generator is ChaCha8 seeded from `seed`, one stream per channel, so
/// a seed gives the same noise on every platform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Noise level (see [`NoiseScale`]), e.g. `0.025` for 2.5 %.
    pub level: f64,
    /// What the level is relative to.
    pub scale: NoiseScale,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl SensorNoise {
    /// The thesis's sensor noise: 2.5 % of each channel's peak.
    pub const fn thesis(seed: u64) -> Self {
        Self {
            level: 0.025,
            scale: NoiseScale::Peak,
            seed,
        }
    }

    /// Standard deviation this noise has on `signal` (its ideal values).
    pub fn sigma(&self, signal: &[f64]) -> Result<f64, VehicleError> {
        if !(self.level.is_finite() && self.level >= 0.0) {
            return Err(VehicleError::NoiseLevel(self.level));
        }
        let reference = match self.scale {
            NoiseScale::Peak => signal.iter().fold(0.0_f64, |m, v| m.max(v.abs())),
            NoiseScale::Rms if signal.is_empty() => 0.0,
            NoiseScale::Rms => {
                (signal.iter().map(|v| v * v).sum::<f64>() / signal.len() as f64).sqrt()
            }
            NoiseScale::Absolute => 1.0,
        };
        Ok(self.level * reference)
    }

    /// Adds noise to `signal` in place, drawing from stream `stream`.
    ///
    /// ```
    /// use railfdi_vehicle::noise::SensorNoise;
    /// let mut s: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.01).sin()).collect();
    /// let clean = s.clone();
    /// SensorNoise::thesis(7).apply(&mut s, 0)?;
    /// let rms = (s.iter().zip(&clean).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / 1000.0).sqrt();
    /// assert!((rms - 0.025).abs() < 0.003);
    /// # Ok::<(), railfdi_vehicle::VehicleError>(())
    /// ```
    pub fn apply(&self, signal: &mut [f64], stream: u64) -> Result<(), VehicleError> {
        let sigma = self.sigma(signal)?;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(stream);
        for v in signal.iter_mut() {
            let z: f64 = rng.sample(StandardNormal);
            *v += sigma * z;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_scale_as_documented() {
        let signal: Vec<f64> = (0..20_000).map(|i| 3.0 * (i as f64 * 0.37).sin()).collect();
        for (scale, expect) in [
            (NoiseScale::Peak, 0.1 * 3.0),
            (NoiseScale::Rms, 0.1 * 3.0 / 2f64.sqrt()),
            (NoiseScale::Absolute, 0.1),
        ] {
            let n = SensorNoise {
                level: 0.1,
                scale,
                seed: 1,
            };
            let sigma = n.sigma(&signal).expect("valid level");
            assert!((sigma - expect).abs() < 1e-3 * expect, "{scale:?}: {sigma}");
            let mut noisy = signal.clone();
            n.apply(&mut noisy, 3).expect("valid level");
            let var = noisy
                .iter()
                .zip(&signal)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                / signal.len() as f64;
            assert!((var.sqrt() / sigma - 1.0).abs() < 0.03);
        }
    }

    #[test]
    fn same_seed_same_noise_other_stream_other_noise() {
        let n = SensorNoise::thesis(42);
        let mut a = vec![1.0; 100];
        let mut b = vec![1.0; 100];
        let mut c = vec![1.0; 100];
        n.apply(&mut a, 0).expect("valid");
        n.apply(&mut b, 0).expect("valid");
        n.apply(&mut c, 1).expect("valid");
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn bad_level_is_rejected() {
        let n = SensorNoise {
            level: -0.1,
            scale: NoiseScale::Peak,
            seed: 0,
        };
        assert_eq!(n.apply(&mut [1.0], 0), Err(VehicleError::NoiseLevel(-0.1)));
    }
}
