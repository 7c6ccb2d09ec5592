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
//! [`ComponentEstimate::fit_rms_db`].
//!
//! The speed may vary: each half-overlapping Welch segment (4 s by
//! default) is taken at its own mean speed, its bins are placed at their
//! own wavenumbers and weighted by their own responses, and the bands sum
//! over every segment, so a recording at 30-70 m/s sees the track over a
//! wider band of wavenumbers than one at a steady speed. A segment whose
//! speed changes by more than [`MAX_SEGMENT_SPEED_CHANGE`] within it, or
//! runs below [`MIN_SPEED_MPS`], is left out. At a steady speed this is
//! Welch's average exactly. The model is linear with the nominal dampers
//! (the mean of a bilinear law).

use num_complex::Complex64;
use railfdi_detect::Frame;
use railfdi_signal::welch::{csd, welch, WelchConfig};
use railfdi_track::{Generator, ProfileConfig, RailPair, TrackSpectrum};
use railfdi_vehicle::{Bogie, CheckedParams, Dof, Output, RailPattern, VehicleModel};

use crate::error::SimError;

/// Slowest segment speed the identification uses, m/s (the detectors'
/// minimum).
pub const MIN_SPEED_MPS: f64 = 10.0;

/// Largest speed change within one analysis segment, as a fraction of its
/// mean speed: within it the response is taken at the mean speed (at 10 %
/// the wavenumber of a bin moves by ±5 %, under a third of a sixth-octave
/// band).
pub const MAX_SEGMENT_SPEED_CHANGE: f64 = 0.1;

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
    /// Correlation of the cross-level with the mean profile over the
    /// band: the real part of their cross density over the geometric mean
    /// of their densities (in [−1, 1] but for estimation noise; > 0 when
    /// the left rail is the rougher).
    pub coherence: f64,
    /// Whether roll observes the cross-level in this band: `false` where
    /// the bogie's wheelsets cancel more than [`ROLL_CANCELLED`] of roll's
    /// response (they are near antiphase), and there the roll the
    /// recording holds is mostly what a linear model does not explain (a
    /// bilinear damper's modulation, leakage, noise); such bands are left
    /// out of the cross-level's fit, its banded estimate and the coherence.
    pub cross_level_observed: bool,
}

/// Share of roll's response to the cross-level, its wheelsets' shares
/// added in power, below which the wheelsets' cancelling hides the
/// cross-level from a band ([`BandEstimate::cross_level_observed`]): at
/// 50 m/s the thesis bogie's first such stretch is 8-12 Hz around the
/// antiphase at 9.6 Hz. Measured on drawn lines (`tests/lines.rs`): the
/// bands inside read the cross-level 2-7 dB high with bilinear dampers.
pub const ROLL_CANCELLED: f64 = 0.5;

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
    /// Mean speed of the recording, m/s.
    pub speed_mps: f64,
    /// Slowest and fastest mean speed of the segments used, m/s.
    pub speed_range_mps: (f64, f64),
    /// Band of the estimate, rad/m.
    pub band_rad_per_m: (f64, f64),
    /// The banded nonparametric estimate.
    pub bands: Vec<BandEstimate>,
    /// The mean vertical profile: its fit, and the spectrum simulated on.
    pub vertical: ComponentEstimate,
    /// The cross-level, with a spectrum of its own (not a ratio of the
    /// vertical's: on a surveyed line the two rails differ in shape).
    pub cross_level: ComponentEstimate,
    /// Median ratio of the cross-level to the vertical density over the
    /// band (the thesis's rails, right = left + 10 % of an independent
    /// track, give 0.01): a summary; signatures use
    /// [`IdentifiedExcitation::cross_level`].
    pub cross_level_ratio: f64,
    /// Correlation of the cross-level with the mean profile, one for the
    /// line: the median of the bands' ([`BandEstimate::coherence`]),
    /// clamped to [−1, 1]. Independent rails give 0; one rail rougher than
    /// the other gives up to ±1 (the sign: + for the left).
    pub coherence: f64,
    /// The recording's acceleration spectra against the model's, per
    /// Welch bin of the band: what `railfdi calibrate --svg` draws.
    pub acceleration: Vec<AccelerationBin>,
    /// Band of the floor estimate, Hz ([`FLOOR_BAND`] of Nyquist).
    pub floor_band_hz: (f64, f64),
    /// Mean density of bounce, pitch and roll over the floor band, per Hz
    /// (the recording's units squared): where the track's response has
    /// died away, the sensors' own noise
    /// ([`IdentifiedExcitation::sensor_noise`]).
    pub floor_density: [f64; 3],
}

/// Which estimate of a component's spectrum signatures are simulated on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Estimator {
    /// The FRA-shaped fit: its bands lie within [`MAX_FIT_RMS_DB`] of it.
    Fit,
    /// The banded nonparametric estimate, log-log between the band
    /// centres ([`railfdi_track::TabulatedSpectrum`]), continued beyond the
    /// band with the fit's local slope: the bands lie further from the fit.
    Banded,
}

impl Estimator {
    /// `fit` or `banded`.
    pub const fn name(self) -> &'static str {
        match self {
            Estimator::Fit => "fit",
            Estimator::Banded => "banded",
        }
    }
}

/// RMS deviation of the bands from the FRA-shaped fit, dB, above which the
/// banded estimate is simulated on instead of the fit (a sixth-octave band
/// from a few minutes of running scatters by a few tenths of a dB about a
/// catalogue track's fit; a surveyed line's bands lay 1.5 dB from theirs).
pub const MAX_FIT_RMS_DB: f64 = 1.0;

/// Range of the critical wavenumber the FRA-shaped fit searches, rad/m; a
/// best fit at either end is at a bound ([`ComponentEstimate::fit_at_bound`]).
pub const FIT_CRITICAL_RANGE_RAD_PER_M: (f64, f64) = (0.01, 1000.0);

/// One track component (the mean vertical profile or the cross-level)
/// as identified.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentEstimate {
    /// FRA-shaped fit `S = 2π A Ω_c² / (Ω² (Ω² + Ω_c²))` of the bands
    /// ([`TrackSpectrum::ThesisCritical`]).
    pub fit: TrackSpectrum,
    /// RMS deviation of the bands from the fit, dB.
    pub fit_rms_db: f64,
    /// Each band the fit was made on, its centre (rad/m) and its
    /// deviation from the fit (dB, band over fit): every band for the
    /// vertical, those roll observes for the cross-level
    /// ([`BandEstimate::cross_level_observed`]).
    pub band_deviation_db: Vec<(f64, f64)>,
    /// Whether the fit's critical wavenumber is at an end of
    /// [`FIT_CRITICAL_RANGE_RAD_PER_M`]: the fitted shape does not bend
    /// within the band, a power law (`Ω⁻²` at the upper end, as the
    /// thesis's spectrum, `Ω⁻⁴` at the lower). Used if its bands lie
    /// within [`MAX_FIT_RMS_DB`] of it (the thesis track's do), and always
    /// reported ([`ComponentEstimate::summary`]).
    pub fit_at_bound: bool,
    /// Which estimate [`ComponentEstimate::spectrum`] is.
    pub estimator: Estimator,
    /// The spectrum signatures are simulated on.
    pub spectrum: TrackSpectrum,
}

impl ComponentEstimate {
    /// The fit of `bands` (their `(Ω, density)`), and the estimator chosen:
    /// the fit unless its bands lie further than [`MAX_FIT_RMS_DB`] from
    /// it.
    fn of(bands: &[(f64, f64)]) -> Result<Self, SimError> {
        let fit = fit_fra_shape(bands);
        let (a, c) = (fit.roughness, fit.critical);
        let spectrum_fit = TrackSpectrum::ThesisCritical {
            roughness_m2_rad_per_m: a,
            critical_rad_per_m: c,
        };
        let db = |x: f64| 10.0 * x.max(1e-300).log10();
        let band_deviation_db = bands
            .iter()
            .map(|&(w, d)| (w, db(d) - db(fit.density(w))))
            .collect();
        let estimator = if fit.rms_db > MAX_FIT_RMS_DB {
            Estimator::Banded
        } else {
            Estimator::Fit
        };
        let spectrum = match estimator {
            Estimator::Fit => spectrum_fit.clone(),
            Estimator::Banded => {
                // beyond the band, the fit's local slope
                // d ln S / d ln Ω = -2 - 2 Ω² / (Ω² + Ω_c²)
                let slope = |w: f64| -2.0 - 2.0 * w * w / (w * w + c * c);
                let (first, last) = (bands[0].0, bands[bands.len() - 1].0);
                TrackSpectrum::Tabulated(std::sync::Arc::new(
                    railfdi_track::TabulatedSpectrum::new(
                        bands.to_vec(),
                        slope(first),
                        slope(last),
                    )
                    .map_err(|e| bad(format!("banded estimate: {e}")))?,
                ))
            }
        };
        Ok(Self {
            fit: spectrum_fit,
            fit_rms_db: fit.rms_db,
            band_deviation_db,
            fit_at_bound: fit.at_bound,
            estimator,
            spectrum,
        })
    }

    /// Roughness `A` and critical wavenumber `Ω_c` of the fit.
    pub fn fit_constants(&self) -> (f64, f64) {
        match self.fit {
            TrackSpectrum::ThesisCritical {
                roughness_m2_rad_per_m,
                critical_rad_per_m,
            } => (roughness_m2_rad_per_m, critical_rad_per_m),
            _ => (f64::NAN, f64::NAN),
        }
    }

    /// One clause: the fit, its deviation, whether it is at a bound, and
    /// which estimate is simulated on and why.
    pub fn summary(&self) -> String {
        let (a, c) = self.fit_constants();
        let bound = if self.fit_at_bound {
            format!(
                ", Ω_c at the bound of the {}-{} rad/m searched (no corner in the band)",
                FIT_CRITICAL_RANGE_RAD_PER_M.0, FIT_CRITICAL_RANGE_RAD_PER_M.1
            )
        } else {
            String::new()
        };
        let why = match self.estimator {
            Estimator::Fit => format!("simulated on the fit (within {MAX_FIT_RMS_DB} dB rms)"),
            Estimator::Banded => format!(
                "the bands lie more than {MAX_FIT_RMS_DB} dB rms from it: simulated on the banded estimate"
            ),
        };
        format!(
            "FRA shape with A = {a:.3e} m²·rad/m, Ω_c = {c:.3} rad/m{bound} (bands within {:.2} dB rms of it); {why}",
            self.fit_rms_db
        )
    }
}

/// The band, as fractions of the Nyquist frequency, over which
/// [`IdentifiedExcitation::floor_density`] is averaged: above the bogie's
/// modes and the wavelengths a track generator or a measured profile
/// resolves at the suite's speeds (at 1 kHz, 400-480 Hz), below the
/// anti-alias roll-off of a real acquisition.
pub const FLOOR_BAND: (f64, f64) = (0.8, 0.96);

impl IdentifiedExcitation {
    /// A random track with the identified spectra, to simulate signatures
    /// on, by the spectral generator: the mean vertical profile of
    /// [`IdentifiedExcitation::vertical`]'s spectrum and the cross-level of
    /// [`IdentifiedExcitation::cross_level`]'s, correlated with it by
    /// [`IdentifiedExcitation::coherence`].
    pub fn profile_config(&self) -> ProfileConfig {
        ProfileConfig {
            rails: RailPair::CrossLevel {
                spectrum: self.cross_level.spectrum.clone(),
                coherence: self.coherence,
            },
            ..ProfileConfig::new(self.vertical.spectrum.clone(), Generator::Spectral)
        }
    }

    /// The scenario fault signatures are simulated on for a vehicle that
    /// ran this track at `speed_mps`: the thesis set-up (bilinear dampers,
    /// consistent input, 20 s) on [`IdentifiedExcitation::profile_config`],
    /// with `params` at `sample_rate_hz`, seed [`SIGNATURE_SEED`].
    pub fn signature_scenario(
        &self,
        speed_mps: f64,
        sample_rate_hz: f64,
        params: railfdi_vehicle::VehicleParams,
    ) -> Result<crate::Scenario, SimError> {
        Ok(crate::Scenario {
            profile: self.profile_config(),
            seed: SIGNATURE_SEED,
            sample_rate_hz,
            params,
            ..crate::Scenario::thesis(speed_mps, railfdi_track::InputVariant::Consistent)?
        })
    }

    /// Standard deviation of white sensor noise on bounce, pitch and roll
    /// (the recording's units): the recording's floor density above that
    /// of `simulated`, healthy frames simulated on the identified track
    /// (clean, at `sample_rate_hz`), as white noise of variance
    /// `σ² = density · fs / 2`.
    ///
    /// Noise that is independent between the channels leaves the cross
    /// products of the CCF in expectation but adds to every channel's
    /// energy, so it pulls the CCF coefficients towards zero: clean
    /// signatures then misjudge a noisy vehicle's severity (2.5 % of each
    /// channel's peak read a 50 % fault as 42 %, FRA class 4, 50 m/s).
    /// Signatures simulated with this noise added
    /// ([`crate::SignatureRuns::add_sensor_noise`]) see what the vehicle's
    /// sensors see.
    ///
    /// Errors: `simulated` shorter than a second or not finite.
    pub fn sensor_noise(
        &self,
        simulated: &[Frame],
        sample_rate_hz: f64,
    ) -> Result<[f64; 3], SimError> {
        let model = floor_density(simulated, sample_rate_hz)?;
        Ok(noise_above_floor(self.floor_density, model, sample_rate_hz))
    }

    /// The identification as a calibration file stores it with the
    /// signatures simulated on it.
    pub fn stored(&self) -> railfdi_detect::StoredExcitation {
        let (a, c) = self.vertical.fit_constants();
        let (ca, cc) = self.cross_level.fit_constants();
        railfdi_detect::StoredExcitation {
            speed_mps: self.speed_mps,
            lowest_mps: self.speed_range_mps.0,
            highest_mps: self.speed_range_mps.1,
            band_low_rad_per_m: self.band_rad_per_m.0,
            band_high_rad_per_m: self.band_rad_per_m.1,
            roughness_m2_rad_per_m: a,
            critical_rad_per_m: c,
            fit_rms_db: self.vertical.fit_rms_db,
            cross_level_ratio: self.cross_level_ratio,
            sensor_noise: None,
            cross_level: Some(railfdi_detect::StoredCrossLevel {
                roughness_m2_rad_per_m: ca,
                critical_rad_per_m: cc,
                fit_rms_db: self.cross_level.fit_rms_db,
                coherence: self.coherence,
            }),
            estimators: Some(format!(
                "vertical {}, cross-level {}",
                self.vertical.estimator.name(),
                self.cross_level.estimator.name()
            )),
            bands: self
                .bands
                .iter()
                .map(|b| [b.omega_rad_per_m, b.vertical, b.cross_level, b.coherence])
                .collect(),
        }
    }

    /// One line: speed (its range if it varied), band, and per component
    /// the fit, its deviation, and which estimate is simulated on.
    pub fn summary(&self) -> String {
        let (lo, hi) = self.speed_range_mps;
        let speed = if hi - lo > 0.05 * self.speed_mps {
            format!("at {lo:.1}-{hi:.1} m/s (mean {:.1})", self.speed_mps)
        } else {
            format!("at {:.1} m/s", self.speed_mps)
        };
        format!(
            "{speed} over {:.2}-{:.2} rad/m: vertical {}; cross-level {} (median {:.4} of the vertical density, correlation {:+.2} with it)",
            self.band_rad_per_m.0,
            self.band_rad_per_m.1,
            self.vertical.summary(),
            self.cross_level.summary(),
            self.cross_level_ratio,
            self.coherence
        )
    }
}

/// Mean density of bounce, pitch and roll over [`FLOOR_BAND`] of the
/// Nyquist frequency (Welch, one-second half-overlapping segments), per Hz
/// in the frames' units squared. Errors: fewer frames than a second, or a
/// frame that is not finite.
pub fn floor_density(frames: &[Frame], sample_rate_hz: f64) -> Result<[f64; 3], SimError> {
    let fs = crate::error::positive("sample_rate_hz", sample_rate_hz)?;
    let segment = fs.round() as usize;
    if frames.len() < segment || segment < 4 {
        return Err(bad(format!(
            "{} frames; the floor density needs at least a second ({segment})",
            frames.len()
        )));
    }
    let config = WelchConfig::new(fs, segment);
    let (lo, hi) = floor_band_hz(fs);
    let mut density = [0.0; 3];
    let mut x = Vec::with_capacity(frames.len());
    for (k, d) in density.iter_mut().enumerate() {
        x.clear();
        x.extend(frames.iter().map(|f| f.bpr()[k]));
        let psd = welch(&x, &config).map_err(|e| bad(format!("floor density: {e}")))?;
        *d = psd
            .band_mean(lo, hi)
            .ok_or_else(|| bad(format!("no Welch bin of {segment} samples in {lo}-{hi} Hz")))?
            .0;
    }
    Ok(density)
}

/// [`FLOOR_BAND`] in Hz at `sample_rate_hz`.
fn floor_band_hz(sample_rate_hz: f64) -> (f64, f64) {
    let nyquist = sample_rate_hz / 2.0;
    (FLOOR_BAND.0 * nyquist, FLOOR_BAND.1 * nyquist)
}

/// Standard deviation of white noise on each channel from a recording's
/// floor density above a clean simulation's (both per Hz, as
/// [`floor_density`] gives them): `σ² = (recorded − simulated) · fs / 2`
/// where the recording's floor is at least [`FLOOR_RESOLVED`] times the
/// simulation's; 0 (not resolved) where it is not, because there the
/// vehicle's own response fills the band (a low sample rate, bilinear
/// dampers' kinks) and a few per cent of identification error in it would
/// pass for noise.
pub fn noise_above_floor(recorded: [f64; 3], simulated: [f64; 3], sample_rate_hz: f64) -> [f64; 3] {
    std::array::from_fn(|k| {
        if recorded[k] >= FLOOR_RESOLVED * simulated[k] {
            ((recorded[k] - simulated[k]) * sample_rate_hz / 2.0).sqrt()
        } else {
            0.0
        }
    })
}

/// How far a recording's floor density must exceed a clean simulation's
/// for [`noise_above_floor`] to read noise off the difference.
pub const FLOOR_RESOLVED: f64 = 2.0;

fn bad(reason: String) -> SimError {
    SimError::Identify { reason }
}

/// Widest spacing of the speeds fault signatures are simulated at over a
/// recording's speed range, m/s ([`signature_speeds_mps`]).
pub const SIGNATURE_SPEED_STEP_MPS: f64 = 10.0;

/// Least spread of a recording's speeds, as a fraction of its mean, from
/// which signatures are simulated at several speeds (below it one set at
/// the mean speed serves).
pub const SIGNATURE_FAMILY_MIN_SPREAD: f64 = 0.1;

/// The speeds to simulate fault signatures at over `lowest..=highest`
/// m/s: the range split evenly into steps of at most
/// [`SIGNATURE_SPEED_STEP_MPS`], both ends included (30-70 m/s: 30, 40,
/// 50, 60, 70); one speed, the middle, when the range is narrower than
/// [`SIGNATURE_FAMILY_MIN_SPREAD`] of it.
///
/// ```
/// use railfdi_sim::signature_speeds_mps;
/// assert_eq!(signature_speeds_mps(30.0, 70.0), vec![30.0, 40.0, 50.0, 60.0, 70.0]);
/// assert_eq!(signature_speeds_mps(48.0, 52.0), vec![50.0]);
/// assert_eq!(signature_speeds_mps(20.0, 35.0), vec![20.0, 27.5, 35.0]);
/// ```
pub fn signature_speeds_mps(lowest: f64, highest: f64) -> Vec<f64> {
    let middle = 0.5 * (lowest + highest);
    let spread = highest - lowest;
    if spread.is_nan() || spread < SIGNATURE_FAMILY_MIN_SPREAD * middle {
        return vec![middle];
    }
    let steps = ((highest - lowest) / SIGNATURE_SPEED_STEP_MPS)
        .ceil()
        .max(1.0) as usize;
    (0..=steps)
        .map(|i| lowest + (highest - lowest) * i as f64 / steps as f64)
        .collect()
}

/// Seed of the signature runs [`IdentifiedExcitation::signature_scenario`]
/// sets (their tracks are new realisations of the identified spectrum).
pub const SIGNATURE_SEED: u64 = 5000;

/// Identifies the excitation from healthy frames of `bogie` of the vehicle
/// `params`, sampled at `sample_rate_hz` ([`ExcitationEstimator`] over
/// the frames).
pub fn identify_excitation(
    frames: &[Frame],
    sample_rate_hz: f64,
    params: &CheckedParams,
    bogie: Bogie,
    config: &IdentifyConfig,
) -> Result<IdentifiedExcitation, SimError> {
    let mut estimator = ExcitationEstimator::new(sample_rate_hz, params, bogie, config)?;
    for f in frames {
        estimator.push(f)?;
    }
    estimator.finish()
}

/// [`identify_excitation`] fed one frame at a time, so a recording need
/// not be held: it keeps the last analysis segment of frames and, per
/// usable segment, its speed and its periodograms over the band. With the
/// default settings that is 153 bins of 0.25 Hz in 2-40 Hz, three
/// channels, a segment every 2 s: 3.7 kB per 2 s, 6.6 MB per hour of
/// recording at any sample rate (the frames themselves take 115 MB per
/// hour at 1 kHz).
///
/// ```
/// use railfdi_detect::Frame;
/// use railfdi_sim::{ExcitationEstimator, IdentifyConfig};
/// use railfdi_vehicle::{Bogie, CheckedParams};
///
/// let vehicle = CheckedParams::default();
/// let mut e = ExcitationEstimator::new(200.0, &vehicle, Bogie::Leading, &IdentifyConfig::default())?;
/// e.push(&Frame { speed_mps: 50.0, bounce_mps2: 0.1, pitch_radps2: 0.0, roll_radps2: 0.0 })?;
/// // one frame is not 8 segments of 4 s
/// assert!(e.finish().is_err());
/// # Ok::<(), railfdi_sim::SimError>(())
/// ```
#[derive(Debug)]
pub struct ExcitationEstimator {
    config: IdentifyConfig,
    model: VehicleModel,
    bogie: Bogie,
    segment: usize,
    step: usize,
    welch: WelchConfig,
    /// The last `segment` frames.
    recent: std::collections::VecDeque<Frame>,
    /// Frames pushed.
    frames: usize,
    speed_sum: f64,
    /// Welch bins of the band, and their frequencies (from the first
    /// usable segment).
    bins: Vec<usize>,
    frequency_hz: Vec<f64>,
    /// Per usable segment: its speed and its periodograms over the band.
    periodograms: Vec<(f64, [Vec<f64>; 3])>,
    /// Per usable segment: its cross periodograms of bounce and of pitch
    /// with roll over the band, `conj(B) R` and `conj(P) R`.
    cross: Vec<[Vec<Complex64>; 2]>,
    /// Welch bins of the floor band, and the sum over usable segments of
    /// each channel's mean density over them.
    floor_bins: Vec<usize>,
    floor_sum: [f64; 3],
    /// The first frame that is not finite, and the first beyond the
    /// physical range (with its position).
    not_finite: Option<Frame>,
    out_of_range: Option<(usize, Frame)>,
    /// Scratch: bounce, pitch and roll of a segment.
    scratch: [Vec<f64>; 3],
}

impl ExcitationEstimator {
    /// An estimator of the excitation of `bogie` of the vehicle `params`
    /// from frames at `sample_rate_hz`; the band must lie below Nyquist.
    pub fn new(
        sample_rate_hz: f64,
        params: &CheckedParams,
        bogie: Bogie,
        config: &IdentifyConfig,
    ) -> Result<Self, SimError> {
        let fs = crate::error::positive("sample_rate_hz", sample_rate_hz)?;
        if !(config.low_hz > 0.0 && config.low_hz < config.high_hz && config.high_hz < fs / 2.0) {
            return Err(bad(format!(
                "band {}-{} Hz must lie within (0, {} Hz)",
                config.low_hz,
                config.high_hz,
                fs / 2.0
            )));
        }
        let segment = ((config.segment_s * fs).round() as usize).max(1);
        Ok(Self {
            config: *config,
            model: VehicleModel::from_checked(params.clone()),
            bogie,
            segment,
            // half-overlapping analysis segments (Welch's)
            step: (segment - segment / 2).max(1),
            welch: WelchConfig::new(fs, segment),
            recent: std::collections::VecDeque::with_capacity(segment),
            frames: 0,
            speed_sum: 0.0,
            bins: Vec::new(),
            frequency_hz: Vec::new(),
            periodograms: Vec::new(),
            cross: Vec::new(),
            floor_bins: Vec::new(),
            floor_sum: [0.0; 3],
            not_finite: None,
            out_of_range: None,
            scratch: std::array::from_fn(|_| Vec::with_capacity(segment)),
        })
    }

    /// One frame, the next in time (no dropout since the last: an
    /// estimate spans one stretch). A frame that is not finite or beyond
    /// the physical range is kept for [`ExcitationEstimator::finish`] to
    /// report.
    pub fn push(&mut self, frame: &Frame) -> Result<(), SimError> {
        let i = self.frames;
        self.frames += 1;
        self.speed_sum += frame.speed_mps;
        if self.not_finite.is_none()
            && !(frame.speed_mps.is_finite() && frame.bpr().iter().all(|x| x.is_finite()))
        {
            self.not_finite = Some(*frame);
        }
        if self.out_of_range.is_none()
            && frame
                .bpr()
                .iter()
                .any(|x| x.abs() > railfdi_detect::MAX_ACCELERATION)
        {
            self.out_of_range = Some((i, *frame));
        }
        if self.recent.len() == self.segment {
            self.recent.pop_front();
        }
        self.recent.push_back(*frame);
        let due = self.frames >= self.segment
            && (self.frames - self.segment).is_multiple_of(self.step)
            && self.not_finite.is_none()
            && self.out_of_range.is_none();
        if due {
            self.segment_done()?;
        }
        Ok(())
    }

    /// The segment of the last `segment` frames: its speed and, if it is
    /// usable (a speed of at least [`MIN_SPEED_MPS`] that changes by at
    /// most [`MAX_SEGMENT_SPEED_CHANGE`] within it), its periodograms.
    fn segment_done(&mut self) -> Result<(), SimError> {
        let n = self.segment as f64;
        let v = self.recent.iter().map(|f| f.speed_mps).sum::<f64>() / n;
        let (lo, hi) = self
            .recent
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), f| {
                (a.min(f.speed_mps), b.max(f.speed_mps))
            });
        if !(v >= MIN_SPEED_MPS && hi - lo <= MAX_SEGMENT_SPEED_CHANGE * v) {
            return Ok(());
        }
        for (k, x) in self.scratch.iter_mut().enumerate() {
            x.clear();
            x.extend(self.recent.iter().map(|f| f.bpr()[k]));
        }
        let mut p: [Vec<f64>; 3] = Default::default();
        for (k, pk) in p.iter_mut().enumerate() {
            let psd = welch(&self.scratch[k], &self.welch).map_err(|e| bad(e.to_string()))?;
            if self.frequency_hz.is_empty() {
                let band = self.config.low_hz..=self.config.high_hz;
                self.bins = (0..psd.frequency_hz.len())
                    .filter(|&i| band.contains(&psd.frequency_hz[i]))
                    .collect();
                let (lo, hi) = floor_band_hz(self.welch.sample_rate_hz);
                self.floor_bins = (0..psd.frequency_hz.len())
                    .filter(|&i| psd.frequency_hz[i] >= lo && psd.frequency_hz[i] < hi)
                    .collect();
                self.frequency_hz = psd.frequency_hz.clone();
            }
            *pk = self.bins.iter().map(|&i| psd.density[i]).collect();
            if !self.floor_bins.is_empty() {
                self.floor_sum[k] += self.floor_bins.iter().map(|&i| psd.density[i]).sum::<f64>()
                    / self.floor_bins.len() as f64;
            }
        }
        let mut c: [Vec<Complex64>; 2] = Default::default();
        for (k, ck) in c.iter_mut().enumerate() {
            let pxy = csd(&self.scratch[k], &self.scratch[2], &self.welch)
                .map_err(|e| bad(e.to_string()))?;
            *ck = self.bins.iter().map(|&i| pxy.density[i]).collect();
        }
        self.periodograms.push((v, p));
        self.cross.push(c);
        Ok(())
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The identified excitation: at least 8 segments of frames, every
    /// one finite and within the physical range, and at least 8 usable
    /// segments.
    pub fn finish(self) -> Result<IdentifiedExcitation, SimError> {
        let config = &self.config;
        let floor_band_hz = floor_band_hz(self.welch.sample_rate_hz);
        if self.frames < 8 * self.segment {
            return Err(bad(format!(
                "{} frames; need at least 8 segments of {} s",
                self.frames, config.segment_s
            )));
        }
        if let Some(f) = self.not_finite {
            return Err(bad(format!("a frame is not finite: {f:?}")));
        }
        if let Some((i, f)) = self.out_of_range {
            return Err(bad(format!(
                "frame {i} carries an acceleration beyond the physical range ±{}: {f:?}",
                railfdi_detect::MAX_ACCELERATION
            )));
        }
        let periodograms = self.periodograms;
        if periodograms.len() < 8 {
            return Err(bad(format!(
                "{} of the record's {} s segments have a speed of at least {MIN_SPEED_MPS} m/s that changes by at most {:.0} % within them; need at least 8",
                periodograms.len(),
                config.segment_s,
                100.0 * MAX_SEGMENT_SPEED_CHANGE
            )));
        }
        let (model, bins, frequency_hz) = (&self.model, &self.bins, &self.frequency_hz);
        let ss = model.state_space(&model.healthy_damping());
        let outputs = [
            Output::Dof(Dof::BogieBounce(self.bogie)),
            Output::Dof(Dof::BogiePitch(self.bogie)),
            Output::Dof(Dof::BogieRoll(self.bogie)),
        ];
        let n_seg = periodograms.len() as f64;
        // each channel's variance over the band (mean periodogram), so the
        // units cancel when bounce and pitch are combined
        let var = |k: usize| {
            (periodograms
                .iter()
                .map(|(_, p)| p[k].iter().sum::<f64>())
                .sum::<f64>()
                / n_seg)
                .max(1e-300)
        };
        let (vb, vp) = (var(0), var(1));
        // per segment and bin: Ω, then the numerators and denominators of the
        // vertical and cross-level estimates (each numerator carries its
        // segment's V / 2π into the distance domain); a band divides the sums,
        // so the bins near a response zero (where the delay cancels the
        // wheelsets) weigh little
        let mut per_bin = Vec::with_capacity(bins.len() * periodograms.len());
        let mut gains: Vec<Vec<[f64; 3]>> = Vec::with_capacity(periodograms.len());
        // a periodogram bin sees the response through the Hann window's
        // kernel, not at its centre alone: near a zero of the response (roll's
        // where the wheelsets are in antiphase) the bin holds its neighbours'
        // leakage, so each bin's gain is the response smoothed by the kernel
        // (one factorisation per sub-bin, shared by every segment's speed)
        let resolution_hz = frequency_hz.get(1).copied().unwrap_or(1.0);
        let kernel = hann_kernel();
        let transfers = bins
            .iter()
            .map(|&i| {
                kernel
                    .iter()
                    .filter_map(|&(offset, weight)| {
                        let f = frequency_hz[i] + offset * resolution_hz;
                        (f > 0.0)
                            .then(|| model.track_transfer(&ss, &outputs, f).map(|t| (weight, t)))
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<Vec<_>, _>>()?;
        // the mean/cross-level cross density: P_br = conj(H_b) H_r S_mc
        // (the same with pitch), least squares over the bins of a band
        let mut coherent = Vec::with_capacity(bins.len() * periodograms.len());
        for ((v, p), c) in periodograms.iter().zip(&self.cross) {
            let to_distance = v / (2.0 * std::f64::consts::PI);
            let mut g = Vec::with_capacity(bins.len());
            for (j, (&i, transfer)) in bins.iter().zip(&transfers).enumerate() {
                let f = frequency_hz[i];
                // the kernel-weighted |H|² of each channel and conj(H) H_roll of
                // bounce and pitch
                let (mut hb, mut hp, mut hr, mut hr_apart) = (0.0, 0.0, 0.0, 0.0);
                let (mut gb, mut gp) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
                let mut total = 0.0;
                for (weight, t) in transfer {
                    let mean = t.response(RailPattern::Mean, *v);
                    let cross = t.response(RailPattern::CrossLevel, *v);
                    hb += weight * mean[0].norm_sqr();
                    hp += weight * mean[1].norm_sqr();
                    hr += weight * cross[2].norm_sqr();
                    hr_apart += weight
                        * (0..4)
                            .map(|k| {
                                t.response_under(RailPattern::CrossLevel, *v, |w| w == k)[2]
                                    .norm_sqr()
                            })
                            .sum::<f64>();
                    gb += *weight * mean[0].conj() * cross[2];
                    gp += *weight * mean[1].conj() * cross[2];
                    total += weight;
                }
                let (hb, hp, hr, hr_apart) = (hb / total, hp / total, hr / total, hr_apart / total);
                let (gb, gp) = (gb / total, gp / total);
                g.push([hb, hp, hr]);
                let w = 2.0 * std::f64::consts::PI * f / v;
                per_bin.push(Bin {
                    omega: w,
                    vertical: (p[0][j] / vb + p[1][j] / vp) * to_distance,
                    vertical_gain: hb / vb + hp / vp,
                    cross: p[2][j] * to_distance,
                    cross_gain: hr,
                    cross_gain_apart: hr_apart,
                });
                coherent.push((
                    w,
                    (gb.conj() * c[0][j] / vb + gp.conj() * c[1][j] / vp) * to_distance,
                    gb.norm_sqr() / vb + gp.norm_sqr() / vp,
                ));
            }
            gains.push(g);
        }
        let (v_lo, v_hi) = periodograms
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), (v, _)| {
                (a.min(*v), b.max(*v))
            });
        let band = (
            2.0 * std::f64::consts::PI * config.low_hz / v_hi,
            2.0 * std::f64::consts::PI * config.high_hz / v_lo,
        );
        // sixth-octave bands in wavenumber
        let mut bands = Vec::new();
        let mut w_lo = band.0;
        while w_lo < band.1 * (1.0 - 1e-12) {
            let w_hi = (w_lo * 2f64.powf(1.0 / 6.0)).min(band.1);
            let inside: Vec<_> = per_bin
                .iter()
                .filter(|b| b.omega >= w_lo && b.omega < w_hi)
                .collect();
            let sum = |k: fn(&Bin) -> f64| -> f64 { inside.iter().map(|b| k(b)).sum() };
            // the floor is not taken off: white sensor noise adds to every
            // bin, but on drawn lines with 2.5 % noise taking the recording's
            // floor off moved the worst component's rms deviation by 0.04 dB
            // (0.97 to 0.93), and corrugation's response fills the floor band
            let (vn, cn) = (sum(|b| b.vertical), sum(|b| b.cross));
            let (vd, cd) = (sum(|b| b.vertical_gain), sum(|b| b.cross_gain));
            let cross_observed = cd >= ROLL_CANCELLED * sum(|b| b.cross_gain_apart);
            let (mut xn, mut xd) = (Complex64::new(0.0, 0.0), 0.0);
            for b in coherent.iter().filter(|b| b.0 >= w_lo && b.0 < w_hi) {
                xn += b.1;
                xd += b.2;
            }
            if !inside.is_empty() && vd > 0.0 && cd > 0.0 {
                let (vertical, cross_level) = (vn / vd, cn / cd);
                let joint = if xd > 0.0 {
                    xn / xd
                } else {
                    Complex64::new(0.0, 0.0)
                };
                bands.push(BandEstimate {
                    omega_rad_per_m: (w_lo * w_hi).sqrt(),
                    vertical,
                    cross_level,
                    coherence: joint.re / (vertical * cross_level).sqrt(),
                    cross_level_observed: cross_observed,
                });
            }
            w_lo = w_hi;
        }
        if bands.len() < 3 {
            return Err(bad(format!(
                "{} bands in {}-{} Hz; lengthen the segments",
                bands.len(),
                config.low_hz,
                config.high_hz
            )));
        }
        let vertical = ComponentEstimate::of(
            &bands
                .iter()
                .map(|b| (b.omega_rad_per_m, b.vertical))
                .collect::<Vec<_>>(),
        )?;
        let observed: Vec<&BandEstimate> =
            bands.iter().filter(|b| b.cross_level_observed).collect();
        if observed.len() < 3 {
            return Err(bad(format!(
                "roll observes the cross-level in {} of {} bands (its wheelsets cancel in the others); widen the band",
                observed.len(),
                bands.len()
            )));
        }
        let cross_level = ComponentEstimate::of(
            &observed
                .iter()
                .map(|b| (b.omega_rad_per_m, b.cross_level))
                .collect::<Vec<_>>(),
        )?;
        let mut ratios: Vec<f64> = observed
            .iter()
            .map(|b| b.cross_level / b.vertical)
            .collect();
        ratios.sort_by(f64::total_cmp);
        let cross_level_ratio = ratios[ratios.len() / 2];
        let mut rhos: Vec<f64> = observed.iter().map(|b| b.coherence).collect();
        rhos.sort_by(f64::total_cmp);
        let coherence = rhos[rhos.len() / 2].clamp(-1.0, 1.0);
        // the recording's mean periodogram against the model's, each segment
        // predicted at its own speed
        let mut acceleration = Vec::with_capacity(bins.len());
        for (j, &i) in bins.iter().enumerate() {
            let f = frequency_hz[i];
            let (mut measured, mut predicted) = ([0.0; 3], [0.0; 3]);
            for ((v, p), g) in periodograms.iter().zip(&gains) {
                // S_t(f) = S(Ω) 2π / V at Ω = 2π f / V, as the bands' inverse
                let w = 2.0 * std::f64::consts::PI * f / v;
                let in_time = |s: &TrackSpectrum| -> Result<f64, SimError> {
                    Ok(s.density_distance(w).map_err(|e| bad(e.to_string()))?
                        * (2.0 * std::f64::consts::PI / v))
                };
                let mean = in_time(&vertical.spectrum)?;
                let cross = in_time(&cross_level.spectrum)?;
                for k in 0..3 {
                    measured[k] += p[k][j] / n_seg;
                }
                predicted[0] += g[j][0] * mean / n_seg;
                predicted[1] += g[j][1] * mean / n_seg;
                predicted[2] += g[j][2] * cross / n_seg;
            }
            acceleration.push(AccelerationBin {
                frequency_hz: f,
                measured,
                predicted,
            });
        }
        let floor_density = self.floor_sum.map(|x| x / n_seg);
        Ok(IdentifiedExcitation {
            floor_band_hz,
            floor_density,
            speed_mps: self.speed_sum / self.frames as f64,
            speed_range_mps: (v_lo, v_hi),
            band_rad_per_m: band,
            bands,
            vertical,
            cross_level,
            cross_level_ratio,
            coherence,
            acceleration,
        })
    }
}

/// One Welch bin of one segment in the distance domain: its wavenumber,
/// the numerator (periodogram) and denominator (squared gain) of the
/// vertical and cross-level estimates.
struct Bin {
    omega: f64,
    vertical: f64,
    vertical_gain: f64,
    cross: f64,
    cross_gain: f64,
    /// The cross-level gain were the wheelsets' shares added in power, not
    /// in phase.
    cross_gain_apart: f64,
}

/// The periodic Hann window's power kernel over ±2 bins (its main lobe,
/// all but 0.1 % of its power) at quarter-bin offsets: `(offset in bins,
/// weight)`, the weights summing to 1. Its DTFT is, for a long window,
/// `0.5 sinc ν + 0.25 (sinc(ν − 1) + sinc(ν + 1))`.
fn hann_kernel() -> Vec<(f64, f64)> {
    let sinc = |x: f64| {
        if x.abs() < 1e-12 {
            1.0
        } else {
            (std::f64::consts::PI * x).sin() / (std::f64::consts::PI * x)
        }
    };
    let taps: Vec<(f64, f64)> = (-8..=8)
        .map(|m| {
            let nu = m as f64 / 4.0;
            let w = 0.5 * sinc(nu) + 0.25 * (sinc(nu - 1.0) + sinc(nu + 1.0));
            (nu, w * w)
        })
        .collect();
    let sum: f64 = taps.iter().map(|t| t.1).sum();
    taps.into_iter().map(|(nu, w)| (nu, w / sum)).collect()
}

/// The FRA-shaped fit of a component's bands.
struct FraFit {
    roughness: f64,
    critical: f64,
    rms_db: f64,
    at_bound: bool,
}

impl FraFit {
    fn density(&self, w: f64) -> f64 {
        let c = self.critical;
        2.0 * std::f64::consts::PI * self.roughness * c * c / (w * w * (w * w + c * c))
    }
}

/// Least squares in dB of `2π A Ω_c² / (Ω² (Ω² + Ω_c²))` to `(Ω, S)`
/// bands: for each `Ω_c` of a log grid over
/// [`FIT_CRITICAL_RANGE_RAD_PER_M`] the best `A` is closed-form; the best
/// pair wins (at a bound if it is at either end of the grid).
fn fit_fra_shape(bands: &[(f64, f64)]) -> FraFit {
    const STEPS: usize = 400;
    let db = |x: f64| 10.0 * x.max(1e-300).log10();
    let (lo, hi) = FIT_CRITICAL_RANGE_RAD_PER_M;
    let mut best = (f64::INFINITY, 1.0, 1.0, 0);
    for k in 0..=STEPS {
        let c = lo * (hi / lo).powf(k as f64 / STEPS as f64);
        let shape = |w: f64| 2.0 * std::f64::consts::PI * c * c / (w * w * (w * w + c * c));
        let offset = bands
            .iter()
            .map(|&(w, d)| db(d) - db(shape(w)))
            .sum::<f64>()
            / bands.len() as f64;
        let sse: f64 = bands
            .iter()
            .map(|&(w, d)| (db(d) - db(shape(w)) - offset).powi(2))
            .sum();
        if sse < best.0 {
            best = (sse, 10f64.powf(offset / 10.0), c, k);
        }
    }
    let (sse, roughness, critical, k) = best;
    FraFit {
        roughness,
        critical,
        rms_db: (sse / bands.len() as f64).sqrt(),
        at_bound: k == 0 || k == STEPS,
    }
}
