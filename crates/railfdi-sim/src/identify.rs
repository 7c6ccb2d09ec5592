//! What drives the bogie, identified from a healthy recording of it: the
//! vertical-profile and cross-level spectra of the track in the distance
//! domain, through the vehicle model's own transfer functions.
//!
//! The estimator is a parametric fit on top of a banded nonparametric
//! estimate. Per Welch bin `f` in the band, the bogie's bounce and pitch
//! accelerations both see the mean vertical profile, through `H_b(f)` and
//! `H_p(f)` ([`VehicleModel::track_response`]); the wheelbase delay puts
//! zeros in each (bounce where the two wheelsets are in antiphase, pitch
//! where they are in phase), so the two are combined in a least-squares
//! sense, each weighted by its own gain:
//!
//! `S_t = Σ (P_b/v_b + P_p/v_p) / Σ (|H_b|²/v_b + |H_p|²/v_p)`,
//!
//! summed over the Welch bins of a sixth-octave band, with `v` each
//! channel's variance over the fit band (so the units cancel). Roll sees
//! the cross-level, `S_c = Σ P_r / Σ |H_r|²` (roll has the bounce's zeros:
//! dividing sums, not averaging ratios, keeps a bin at a zero from
//! blowing up its band). In distance, `S(Ω) = S_t(f) V / 2π` at
//! `Ω = 2π f / V`. The mean profile's spectrum is fitted, in dB,
//! by the FRA shape `S = 2π A Ω_c² / (Ω² (Ω² + Ω_c²))` (thesis eq 2.37;
//! `Ω_c` large gives the thesis's `A / Ω²`, and ERRI's low corner lies
//! below any band a bogie sees). A parametric fit because signatures need
//! a spectrum to simulate on beyond the noisy bins, and because the FRA
//! and ERRI families, the shapes a real line's irregularity is measured
//! in, are two-parameter curves in the band; the banded estimate is kept
//! beside it, so a track the shape does not fit shows in
//! [`IdentifiedExcitation::fit_rms_db`].
//!
//! The model is linear with the nominal dampers (the mean of a bilinear
//! law); the recording must be at a steady speed (within 5 %).

use railfdi_detect::Frame;
use railfdi_signal::welch::{welch, WelchConfig};
use railfdi_track::{Generator, ProfileConfig, RailPair, TrackSpectrum};
use railfdi_vehicle::{Bogie, CheckedParams, Dof, Output, RailPattern, VehicleModel};

use crate::error::SimError;

/// Settings of an identification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyConfig {
    /// Lowest frequency used, Hz (default 2).
    pub low_hz: f64,
    /// Highest frequency used, Hz (default 40).
    pub high_hz: f64,
    /// Welch segment, s (default 4).
    pub segment_s: f64,
}

impl Default for IdentifyConfig {
    fn default() -> Self {
        Self {
            low_hz: 2.0,
            high_hz: 40.0,
            segment_s: 4.0,
        }
    }
}

/// One band of the nonparametric estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandEstimate {
    /// Centre wavenumber, rad/m.
    pub omega_rad_per_m: f64,
    /// Mean vertical profile density, m²/(rad/m).
    pub vertical: f64,
    /// Cross-level density, m²/(rad/m).
    pub cross_level: f64,
}

/// One Welch bin of the recording beside the model's prediction from the
/// identified excitation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelerationBin {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Measured densities of bounce, pitch and roll, per Hz (the
    /// recording's units squared).
    pub measured: [f64; 3],
    /// The same predicted through the model's transfer functions from the
    /// fitted vertical spectrum and the identified cross-level ratio.
    pub predicted: [f64; 3],
}

/// The identified excitation.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifiedExcitation {
    /// Speed of the recording, m/s.
    pub speed_mps: f64,
    /// Band of the estimate, rad/m.
    pub band_rad_per_m: (f64, f64),
    /// The banded nonparametric estimate.
    pub bands: Vec<BandEstimate>,
    /// FRA-shaped fit of the mean vertical profile.
    pub spectrum: TrackSpectrum,
    /// RMS deviation of the banded estimate from the fit, dB.
    pub fit_rms_db: f64,
    /// Median ratio of the cross-level to the vertical density over the
    /// band (the thesis's rails, right = left + 10 % of an independent
    /// track, give 0.01).
    pub cross_level_ratio: f64,
    /// The recording's acceleration spectra against the model's, per
    /// Welch bin of the band: what `railfdi calibrate --svg` draws.
    pub acceleration: Vec<AccelerationBin>,
}

impl IdentifiedExcitation {
    /// A random track with the identified spectra, to simulate signatures
    /// on: the fitted spectrum by the spectral generator, the right rail
    /// the left plus the independent part that gives the identified
    /// cross-level.
    pub fn profile_config(&self) -> ProfileConfig {
        ProfileConfig {
            rails: RailPair::IndependentDifference {
                fraction: self.cross_level_ratio.sqrt(),
            },
            ..ProfileConfig::new(self.spectrum, Generator::Spectral)
        }
    }

    /// One line: speed, band, the fit and its deviation, the cross-level.
    pub fn summary(&self) -> String {
        let (a, c) = match self.spectrum {
            TrackSpectrum::ThesisCritical {
                roughness_m2_rad_per_m,
                critical_rad_per_m,
            } => (roughness_m2_rad_per_m, critical_rad_per_m),
            _ => (f64::NAN, f64::NAN),
        };
        format!(
            "at {:.1} m/s over {:.2}-{:.2} rad/m: S = 2π A Ω_c² / (Ω² (Ω² + Ω_c²)) with A = {a:.3e} m²·rad/m, Ω_c = {c:.3} rad/m (bands within {:.2} dB rms of it); cross-level {:.4} of the vertical density",
            self.speed_mps, self.band_rad_per_m.0, self.band_rad_per_m.1, self.fit_rms_db, self.cross_level_ratio
        )
    }
}

fn bad(reason: String) -> SimError {
    SimError::Identify { reason }
}

/// Identifies the excitation from healthy frames of `bogie` of the vehicle
/// `params`, sampled at `sample_rate_hz`.
pub fn identify_excitation(
    frames: &[Frame],
    sample_rate_hz: f64,
    params: &CheckedParams,
    bogie: Bogie,
    config: &IdentifyConfig,
) -> Result<IdentifiedExcitation, SimError> {
    let fs = crate::error::positive("sample_rate_hz", sample_rate_hz)?;
    if !(config.low_hz > 0.0 && config.low_hz < config.high_hz && config.high_hz < fs / 2.0) {
        return Err(bad(format!(
            "band {}-{} Hz must lie within (0, {} Hz)",
            config.low_hz,
            config.high_hz,
            fs / 2.0
        )));
    }
    let segment = (config.segment_s * fs).round() as usize;
    if frames.len() < 8 * segment.max(1) {
        return Err(bad(format!(
            "{} frames; need at least 8 segments of {} s",
            frames.len(),
            config.segment_s
        )));
    }
    if let Some(f) = frames
        .iter()
        .find(|f| !(f.speed_mps.is_finite() && f.bpr().iter().all(|x| x.is_finite())))
    {
        return Err(bad(format!("a frame is not finite: {f:?}")));
    }
    if let Some((i, f)) = frames.iter().enumerate().find(|(_, f)| {
        f.bpr()
            .iter()
            .any(|x| x.abs() > railfdi_detect::MAX_ACCELERATION)
    }) {
        return Err(bad(format!(
            "frame {i} carries an acceleration beyond the physical range ±{}: {f:?}",
            railfdi_detect::MAX_ACCELERATION
        )));
    }
    let speeds = frames.iter().map(|f| f.speed_mps);
    let v = speeds.clone().sum::<f64>() / frames.len() as f64;
    let (lo, hi) = speeds.fold((f64::INFINITY, 0.0f64), |(a, b), s| (a.min(s), b.max(s)));
    if v.is_nan() || v <= 0.0 || hi - lo > 0.05 * v {
        return Err(bad(format!(
            "speed from {lo} to {hi} m/s; the identification needs a steady speed (within 5 %)"
        )));
    }
    let channel = |k: usize| -> Vec<f64> { frames.iter().map(|f| f.bpr()[k]).collect() };
    let wc = WelchConfig::new(fs, segment);
    let psd: Vec<_> = (0..3)
        .map(|k| welch(&channel(k), &wc))
        .collect::<Result<_, _>>()
        .map_err(|e| bad(e.to_string()))?;
    let model = VehicleModel::from_checked(params.clone());
    let ss = model.state_space(&model.healthy_damping());
    let outputs = [
        Output::Dof(Dof::BogieBounce(bogie)),
        Output::Dof(Dof::BogiePitch(bogie)),
        Output::Dof(Dof::BogieRoll(bogie)),
    ];
    let bins: Vec<usize> = (0..psd[0].frequency_hz.len())
        .filter(|&i| (config.low_hz..=config.high_hz).contains(&psd[0].frequency_hz[i]))
        .collect();
    let var = |k: usize| {
        bins.iter()
            .map(|&i| psd[k].density[i])
            .sum::<f64>()
            .max(1e-300)
    };
    let (vb, vp) = (var(0), var(1));
    let to_distance = v / (2.0 * std::f64::consts::PI);
    // per bin: Ω, then the numerators and denominators of the vertical and
    // cross-level estimates; a band divides the sums, so the bins near a
    // response zero (where the delay cancels the wheelsets) weigh little
    let mut per_bin = Vec::with_capacity(bins.len());
    let mut gains = Vec::with_capacity(bins.len());
    for &i in &bins {
        let f = psd[0].frequency_hz[i];
        let mean = model.track_response(&ss, &outputs, RailPattern::Mean, v, f)?;
        let cross = model.track_response(&ss, &outputs, RailPattern::CrossLevel, v, f)?;
        let (hb, hp, hr) = (mean[0].norm_sqr(), mean[1].norm_sqr(), cross[2].norm_sqr());
        gains.push((i, [hb, hp, hr]));
        per_bin.push((
            2.0 * std::f64::consts::PI * f / v,
            psd[0].density[i] / vb + psd[1].density[i] / vp,
            hb / vb + hp / vp,
            psd[2].density[i],
            hr,
        ));
    }
    // sixth-octave bands
    let mut bands = Vec::new();
    let mut edge = config.low_hz;
    while edge < config.high_hz {
        let next = (edge * 2f64.powf(1.0 / 6.0)).min(config.high_hz);
        let (w_lo, w_hi) = (
            2.0 * std::f64::consts::PI * edge / v,
            2.0 * std::f64::consts::PI * next / v,
        );
        let inside: Vec<_> = per_bin
            .iter()
            .filter(|b| b.0 >= w_lo && b.0 < w_hi)
            .collect();
        let sum =
            |k: fn(&(f64, f64, f64, f64, f64)) -> f64| -> f64 { inside.iter().map(|b| k(b)).sum() };
        let (vn, vd) = (sum(|b| b.1), sum(|b| b.2));
        let (cn, cd) = (sum(|b| b.3), sum(|b| b.4));
        if !inside.is_empty() && vd > 0.0 && cd > 0.0 {
            bands.push(BandEstimate {
                omega_rad_per_m: (w_lo * w_hi).sqrt(),
                vertical: vn / vd * to_distance,
                cross_level: cn / cd * to_distance,
            });
        }
        edge = next;
    }
    if bands.len() < 3 {
        return Err(bad(format!(
            "{} bands in {}-{} Hz; lengthen the segments",
            bands.len(),
            config.low_hz,
            config.high_hz
        )));
    }
    let (spectrum, fit_rms_db) = fit_fra_shape(&bands);
    let mut ratios: Vec<f64> = bands.iter().map(|b| b.cross_level / b.vertical).collect();
    ratios.sort_by(f64::total_cmp);
    let band = (
        2.0 * std::f64::consts::PI * config.low_hz / v,
        2.0 * std::f64::consts::PI * config.high_hz / v,
    );
    let cross_level_ratio = ratios[ratios.len() / 2];
    let mut acceleration = Vec::with_capacity(gains.len());
    for (i, h) in gains {
        let f = psd[0].frequency_hz[i];
        // S_t(f) = S(Ω) 2π / V at Ω = 2π f / V, as the bands' inverse
        let vertical = spectrum
            .density_distance(2.0 * std::f64::consts::PI * f / v)
            .map_err(|e| bad(e.to_string()))?
            / to_distance;
        acceleration.push(AccelerationBin {
            frequency_hz: f,
            measured: [psd[0].density[i], psd[1].density[i], psd[2].density[i]],
            predicted: [
                h[0] * vertical,
                h[1] * vertical,
                h[2] * vertical * cross_level_ratio,
            ],
        });
    }
    Ok(IdentifiedExcitation {
        speed_mps: v,
        band_rad_per_m: band,
        bands,
        spectrum,
        fit_rms_db,
        cross_level_ratio,
        acceleration,
    })
}

/// Least squares in dB of `2π A Ω_c² / (Ω² (Ω² + Ω_c²))`: for each `Ω_c`
/// of a log grid the best `A` is closed-form; the best pair wins.
fn fit_fra_shape(bands: &[BandEstimate]) -> (TrackSpectrum, f64) {
    let db = |x: f64| 10.0 * x.max(1e-300).log10();
    let mut best = (f64::INFINITY, 1.0, 1.0);
    for k in 0..=400 {
        let c = 10f64.powf(-2.0 + 5.0 * k as f64 / 400.0);
        let shape = |w: f64| 2.0 * std::f64::consts::PI * c * c / (w * w * (w * w + c * c));
        let offset = bands
            .iter()
            .map(|b| db(b.vertical) - db(shape(b.omega_rad_per_m)))
            .sum::<f64>()
            / bands.len() as f64;
        let sse: f64 = bands
            .iter()
            .map(|b| (db(b.vertical) - db(shape(b.omega_rad_per_m)) - offset).powi(2))
            .sum();
        if sse < best.0 {
            best = (sse, 10f64.powf(offset / 10.0), c);
        }
    }
    let (sse, a, c) = best;
    (
        TrackSpectrum::ThesisCritical {
            roughness_m2_rad_per_m: a,
            critical_rad_per_m: c,
        },
        (sse / bands.len() as f64).sqrt(),
    )
}
