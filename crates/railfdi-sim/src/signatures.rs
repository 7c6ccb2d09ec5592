//! Fault signatures simulated for a [`railfdi_detect::Calibrator`]:
//! [`SimulatedSignatures`], the [`SignatureSource`] that `railfdi
//! calibrate` uses.
//!
//! While the calibrator reads a bogie's healthy frames, the excitation is
//! identified on the longest stretch without a dropout ([`ExcitationEstimator`]:
//! at most two stretches' periodograms are held, the longest so far and
//! the current one). At the end the vehicle is simulated on the
//! identified track (or on the thesis track model) healthy and with each
//! damper at 75, 50, 25 and 0 %, at the recording's mean speed and, when
//! its speeds spread, at every [`SIGNATURE_SPEED_STEP_MPS`](crate::SIGNATURE_SPEED_STEP_MPS)
//! over them; the recording's sensor noise, read off its floor, is added
//! to every run; and the signatures are adapted to this vehicle's healthy
//! point by a map fitted on vehicles spread within a tolerance.

use railfdi_detect::calibrator::{Healthy, SignatureObserver, SignatureOutcome, SignatureSource};
use railfdi_detect::{
    Bogie, CalibratedSignatures, DetectError, Frame, SignatureFamily, Signatures, SpreadMap,
    DEFAULT_SPREAD_RIDGE,
};
use railfdi_vehicle::excitation::InputVariant;
use railfdi_vehicle::CheckedParams;

use crate::identify::{signature_speeds_mps, ExcitationEstimator, IdentifyConfig, SIGNATURE_SEED};
use crate::scenario::{Scenario, SignatureRuns, SpreadRuns, SPREAD_RUN_S, SPREAD_VEHICLES};
use crate::{IdentifiedExcitation, SimError, MIN_SPREAD_RUN_S};

/// Length of each healthy run simulated to predict the healthy baseline
/// at speeds the recording did not cover, s.
pub const PREDICTION_RUN_S: f64 = 300.0;

/// Seed of the prediction runs, after [`SIGNATURE_SEED`].
const PREDICTION_SEED_OFFSET: u64 = 700;

/// Speeds as a note lists them: `30.0, 40.0, 50.0`.
fn speed_list(speeds_mps: &[f64]) -> String {
    speeds_mps
        .iter()
        .map(|v| format!("{v:.1}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The nominal vehicle's signatures and each spread vehicle's, at one
/// speed.
type SpreadAtSpeed = (Signatures, Vec<Signatures>);

/// Healthy offsets from `nominal`, one row per vehicle of `vehicles`, in
/// units of `nominal`'s noise.
fn healthy_offsets(nominal: &Signatures, vehicles: &[Signatures]) -> nalgebra::DMatrix<f64> {
    let scale = nominal.scale();
    nalgebra::DMatrix::from_fn(vehicles.len(), nominal.names().len(), |k, i| {
        (vehicles[k].healthy()[i] - nominal.healthy()[i]) / scale[i]
    })
}

/// The ridge of [`DEFAULT_SPREAD_RIDGE`] on the spread vehicles' offsets
/// `x` (one row each): that share of their mean second moment per
/// indicator, noise units squared.
fn base_ridge(x: &nalgebra::DMatrix<f64>) -> f64 {
    let rows = x.nrows().max(1) as f64;
    DEFAULT_SPREAD_RIDGE * (x.transpose() * x).trace() / (rows * x.ncols().max(1) as f64)
}

/// Candidate variances of [`unexplained_variance`], noise units squared:
/// 0 and 10⁻⁴..10² on a logarithmic grid.
const UNEXPLAINED_GRID: usize = 121;

/// The variance `ρ` per indicator (noise units squared) of the part of a
/// vehicle's healthy offset `own` that its primary springs and dampers do
/// not explain (an excitation or a model not quite the vehicle's): the
/// `ρ` under which `own` is likeliest as a draw from `N(0, C + ρI)`, `C`
/// the second moment of the spread vehicles' offsets `x` (one row each).
///
/// An offset that lies along the directions the tolerance moves the
/// healthy point gives `ρ` near 0; one the spread vehicles rarely show
/// gives a `ρ` of its size. Mapping such an offset through the spread as
/// if it were the vehicle's own springs and dampers is what makes a
/// prediction at another speed wrong, so [`estimated_params`] and
/// [`predicted_offset_error`] take it as the map's ridge.
fn unexplained_variance(x: &nalgebra::DMatrix<f64>, own: &nalgebra::DVector<f64>) -> f64 {
    let rows = x.nrows().max(1) as f64;
    let moment = (x.transpose() * x) / rows;
    let eigen = nalgebra::SymmetricEigen::new(moment);
    let z = eigen.eigenvectors.transpose() * own;
    let neg_log_likelihood = |rho: f64| -> f64 {
        eigen
            .eigenvalues
            .iter()
            .zip(z.iter())
            .map(|(l, zi)| {
                let v = l.max(0.0) + rho;
                if v <= 0.0 {
                    if *zi == 0.0 {
                        0.0
                    } else {
                        f64::INFINITY
                    }
                } else {
                    v.ln() + zi * zi / v
                }
            })
            .sum()
    };
    let floor = base_ridge(x);
    (0..UNEXPLAINED_GRID)
        .map(|k| 10f64.powf(-4.0 + 6.0 * k as f64 / (UNEXPLAINED_GRID - 1) as f64))
        .chain([0.0])
        .map(|rho| rho.max(floor))
        .min_by(|a, b| neg_log_likelihood(*a).total_cmp(&neg_log_likelihood(*b)))
        .unwrap_or(floor)
}

/// The error's second moment, per pair of indicators in units of the
/// noise at the other speed, of predicting how a vehicle's healthy offset
/// changes from the recorded speed (`nominal_from`, `vehicles_from`) to
/// another (`nominal_at`, `vehicles_at`) from its offset where recorded,
/// when that offset carries an unexplained part of variance `rho`
/// ([`unexplained_variance`]) and the part the map describes is carried
/// along: the conditional moment `C_dd - C_dx (C_xx + ρI)⁻¹ C_xd` over the
/// spread vehicles (`x` their offsets where recorded, `d` the change of
/// their offsets with speed), less the same at the map's own ridge
/// ([`base_ridge`]), which [`left_out_error`] already measures.
fn predicted_offset_error(
    nominal_from: &Signatures,
    vehicles_from: &[Signatures],
    nominal_at: &Signatures,
    vehicles_at: &[Signatures],
    rho: f64,
) -> nalgebra::DMatrix<f64> {
    let x = healthy_offsets(nominal_from, vehicles_from);
    let scale = nominal_at.scale();
    let scale_from = nominal_from.scale();
    let n = x.ncols();
    let rows = x.nrows().min(vehicles_at.len());
    if rows == 0 || n == 0 {
        return nalgebra::DMatrix::zeros(n, n);
    }
    let d = nalgebra::DMatrix::from_fn(rows, n, |k, i| {
        (vehicles_at[k].healthy()[i] - nominal_at.healthy()[i]) / scale[i]
            - x[(k, i)] * scale_from[i] / scale[i]
    });
    conditional_excess(&x.rows(0, rows).into_owned(), &d, rho)
}

/// The conditional second moment of the rows of `d` given those of `x`
/// (both one row per vehicle, second moments over the rows) when `x` is
/// observed with added variance `rho` per column, less the same at
/// [`base_ridge`].
fn conditional_excess(
    x: &nalgebra::DMatrix<f64>,
    d: &nalgebra::DMatrix<f64>,
    rho: f64,
) -> nalgebra::DMatrix<f64> {
    let n = x.ncols();
    let r = x.nrows().max(1) as f64;
    if n == 0 || d.ncols() == 0 {
        return nalgebra::DMatrix::zeros(d.ncols(), d.ncols());
    }
    let cxx = x.transpose() * x / r;
    let cdx = d.transpose() * x / r;
    let cdd = d.transpose() * d / r;
    let conditional = |ridge: f64| -> nalgebra::DMatrix<f64> {
        let mut a = cxx.clone();
        for i in 0..n {
            a[(i, i)] += ridge;
        }
        match a.cholesky() {
            Some(chol) => &cdd - &cdx * chol.solve(&cdx.transpose()),
            None => cdd.clone(),
        }
    };
    conditional(rho) - conditional(base_ridge(x))
}

/// A vehicle's own healthy point as the estimate of its factors sees it.
struct OwnOffset<'a> {
    /// The simulated nominal vehicle it is offset from.
    nominal: &'a Signatures,
    /// Its healthy mean, as recorded.
    healthy: &'a [f64],
    /// The sampling variance of the offset per indicator, noise units
    /// squared.
    sampling: f64,
}

/// The primary spring and damper factors of the vehicle `own`: the ridge
/// regression of the spread vehicles' factors (`params`, `vehicles` of
/// `nominal`) on their healthy offsets, in units of `nominal`'s noise,
/// with the ridge the offset's unexplained variance
/// ([`unexplained_variance`], at least [`DEFAULT_SPREAD_RIDGE`]'s and at
/// least the offset's sampling variance), each factor kept within twice
/// the tolerance; the rest of `base` as it is. Also that variance.
fn estimated_params(
    nominal: &Signatures,
    vehicles: &[Signatures],
    params: &[railfdi_vehicle::VehicleParams],
    own: &OwnOffset<'_>,
    base: &railfdi_vehicle::VehicleParams,
    tolerance: f64,
) -> (railfdi_vehicle::VehicleParams, f64) {
    let n = nominal.names().len();
    let scale = nominal.scale();
    let rows = vehicles.len().min(params.len());
    let x = healthy_offsets(nominal, &vehicles[..rows]);
    let factor = |p: &railfdi_vehicle::VehicleParams, j: usize| {
        if j < 8 {
            p.primary_stiffness_factors[j]
        } else {
            p.primary_damping_factors[j - 8]
        }
    };
    let theta = nalgebra::DMatrix::from_fn(rows, 16, |k, j| {
        factor(&params[k], j) / factor(base, j) - 1.0
    });
    let own_x = nalgebra::DVector::from_fn(n, |i, _| {
        (own.healthy[i] - own.nominal.healthy()[i]) / scale[i]
    });
    let rho = unexplained_variance(&x, &own_x).max(own.sampling);
    let mut gram = x.transpose() * &x;
    for i in 0..n {
        gram[(i, i)] += rows as f64 * rho;
    }
    let mut out = base.clone();
    let Some(chol) = gram.cholesky() else {
        return (out, rho);
    };
    let b = chol.solve(&(x.transpose() * theta));
    let estimate = b.transpose() * own_x;
    let bound = 2.0 * tolerance;
    for j in 0..16 {
        let f = factor(base, j) * (1.0 + estimate[j].clamp(-bound, bound));
        if j < 8 {
            out.primary_stiffness_factors[j] = f;
        } else {
            out.primary_damping_factors[j - 8] = f;
        }
    }
    (out, rho)
}

/// The error of predicting a vehicle's healthy point at another speed
/// from its healthy point where it was recorded: each of `vehicles`
/// (against `nominal`) left out of the map ([`SpreadMap::fit_across`] to
/// `vehicles_at` against `nominal_at`) in turn and predicted by the map of
/// the others; the second moment of the error over vehicles, per pair of
/// indicators, in units of `scale` (the noise there), squared.
fn left_out_error(
    nominal: &Signatures,
    vehicles: &[Signatures],
    nominal_at: &Signatures,
    vehicles_at: &[Signatures],
    scale: &[f64],
) -> Result<nalgebra::DMatrix<f64>, DetectError> {
    let n = scale.len();
    let mut sum = nalgebra::DMatrix::zeros(n, n);
    for j in 0..vehicles.len() {
        let others = |all: &[Signatures]| -> Vec<Signatures> {
            all.iter()
                .enumerate()
                .filter(|(k, _)| *k != j)
                .map(|(_, s)| s.clone())
                .collect()
        };
        let map = SpreadMap::fit_across(
            nominal,
            &others(vehicles),
            nominal_at,
            &others(vehicles_at),
            DEFAULT_SPREAD_RIDGE,
        )?;
        let shift = map.shift(nominal, vehicles[j].healthy())?;
        let e = nalgebra::DVector::from_fn(n, |i, _| {
            (nominal_at.healthy()[i] + shift.healthy[i] - vehicles_at[j].healthy()[i]) / scale[i]
        });
        sum += &e * e.transpose();
    }
    Ok(sum / vehicles.len().max(1) as f64)
}

/// The largest eigenvalue of a symmetric error second moment, at least 0:
/// the variance along the direction it is largest in. A prediction's
/// error often lies mostly along one direction (a factor the recorded
/// speed does not show), and a fault hypothesis along it sees all of it,
/// not its share per indicator.
fn largest_variance(error: &nalgebra::DMatrix<f64>) -> f64 {
    if error.nrows() == 0 {
        return 0.0;
    }
    let symmetric = (error + error.transpose()) * 0.5;
    nalgebra::SymmetricEigen::new(symmetric)
        .eigenvalues
        .iter()
        .fold(0.0_f64, |m, v| m.max(*v))
}

/// The remaining-damping levels of the simulated fault points.
pub const SIGNATURE_LEVELS: [f64; 4] = [0.75, 0.5, 0.25, 0.0];

/// The track the signature runs are simulated on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SignatureTrack {
    /// The track identified from the healthy recording: its spectrum and
    /// cross-level through the vehicle's own response, with the
    /// recording's sensor noise.
    Identified,
    /// The thesis track model with this input variant.
    Thesis(InputVariant),
}

/// A [`SignatureSource`] that simulates the vehicle; see the
/// [module](self).
#[derive(Debug)]
pub struct SimulatedSignatures {
    /// The vehicle simulated.
    pub vehicle: CheckedParams,
    /// How the vehicle is named in the signatures' note.
    pub vehicle_name: String,
    /// The track.
    pub track: SignatureTrack,
    /// Manufacturing tolerance of the primary springs and dampers, ±
    /// fraction in [0, 0.5): the spread map's vehicles vary within it (0:
    /// the nominal vehicle's signatures).
    pub tolerance: f64,
    /// Length of each spread vehicle's run, s (at least
    /// [`MIN_SPREAD_RUN_S`]).
    pub spread_seconds: f64,
    /// The identification's band and segments.
    pub identify: IdentifyConfig,
    /// Whether to identify the excitation also when the signatures are
    /// simulated on the thesis track model, to look at it
    /// ([`SimulatedSignatures::identified`]).
    pub keep_identified: bool,
    /// Whether to simulate signatures at all (`false`: only identify the
    /// excitation, with `keep_identified`).
    pub simulate: bool,
    identified: std::sync::Mutex<Vec<(Bogie, IdentifiedExcitation)>>,
}

impl SimulatedSignatures {
    /// Signatures of `vehicle` on the identified track, ±5 % tolerance,
    /// [`SPREAD_RUN_S`] spread runs.
    pub fn new(vehicle: CheckedParams, vehicle_name: impl Into<String>) -> Self {
        Self {
            vehicle,
            vehicle_name: vehicle_name.into(),
            track: SignatureTrack::Identified,
            tolerance: 0.05,
            spread_seconds: SPREAD_RUN_S,
            identify: IdentifyConfig::default(),
            keep_identified: false,
            simulate: true,
            identified: Default::default(),
        }
    }

    /// The excitations identified so far, by bogie, in the order the
    /// calibrator finished them.
    pub fn identified(&self) -> Vec<(Bogie, IdentifiedExcitation)> {
        self.identified
            .lock()
            .map(|v| v.clone())
            .unwrap_or_else(|e| e.into_inner().clone())
    }

    /// Checks the tolerance and the spread runs' length.
    pub fn check(&self) -> Result<(), SimError> {
        if !(self.tolerance.is_finite() && (0.0..0.5).contains(&self.tolerance)) {
            return Err(SimError::Spread {
                reason: format!(
                    "tolerance {}: must be a fraction in [0, 0.5) (0.05 for ±5 %)",
                    self.tolerance
                ),
            });
        }
        if !(self.spread_seconds.is_finite() && self.spread_seconds >= MIN_SPREAD_RUN_S) {
            return Err(SimError::Spread {
                reason: format!(
                    "a spread vehicle's run of {} s; need at least {MIN_SPREAD_RUN_S} s",
                    self.spread_seconds
                ),
            });
        }
        Ok(())
    }
}

impl SignatureSource for SimulatedSignatures {
    fn observer(&self, bogie: Bogie, sample_rate_hz: f64) -> Box<dyn SignatureObserver + '_> {
        let identifies = self.track == SignatureTrack::Identified || self.keep_identified;
        Box::new(Observer {
            source: self,
            bogie,
            sample_rate_hz,
            current: identifies.then(|| self.stretch(bogie, sample_rate_hz)),
            longest: None,
        })
    }
}

impl SimulatedSignatures {
    fn stretch(&self, bogie: Bogie, sample_rate_hz: f64) -> Stretch {
        Stretch {
            frames: 0,
            estimator: ExcitationEstimator::new(
                sample_rate_hz,
                &self.vehicle,
                bogie,
                &self.identify,
            ),
        }
    }
}

/// The identification of one stretch without a dropout.
struct Stretch {
    frames: usize,
    estimator: Result<ExcitationEstimator, SimError>,
}

struct Observer<'s> {
    source: &'s SimulatedSignatures,
    bogie: Bogie,
    sample_rate_hz: f64,
    current: Option<Stretch>,
    longest: Option<Stretch>,
}

impl Observer<'_> {
    /// Keeps the current stretch if it is the longest so far (the last of
    /// equals).
    fn close_stretch(&mut self) {
        if let Some(c) = self.current.take() {
            if self.longest.as_ref().is_none_or(|l| c.frames >= l.frames) {
                self.longest = Some(c);
            }
        }
    }
}

/// An identification error with the way out named.
fn identification_error(e: SimError) -> DetectError {
    DetectError::Signatures {
        reason: format!(
            "{e}; signatures simulated on the thesis track model (`--signatures consistent`) need no identification, and none (`--signatures none`) skip them"
        ),
    }
}

fn sim_error(e: SimError) -> DetectError {
    match e {
        SimError::Detect(e) => e,
        e => DetectError::Signatures {
            reason: e.to_string(),
        },
    }
}

impl SignatureObserver for Observer<'_> {
    fn push(&mut self, frame: &Frame) {
        if let Some(s) = &mut self.current {
            s.frames += 1;
            if let Ok(e) = &mut s.estimator {
                if let Err(err) = e.push(frame) {
                    s.estimator = Err(err);
                }
            }
        }
    }

    fn gap(&mut self) {
        if self.current.is_some() {
            self.close_stretch();
            self.current = Some(self.source.stretch(self.bogie, self.sample_rate_hz));
        }
    }

    fn finish(mut self: Box<Self>, found: &Healthy<'_>) -> Result<SignatureOutcome, DetectError> {
        self.close_stretch();
        let identified = self
            .longest
            .take()
            .map(|s| s.estimator.and_then(ExcitationEstimator::finish))
            .transpose()
            .map_err(identification_error)?;
        if let Some(id) = &identified {
            let mut kept = self
                .source
                .identified
                .lock()
                .unwrap_or_else(|e| e.into_inner());
            kept.push((self.bogie, id.clone()));
        }
        if !self.source.simulate {
            return Ok(SignatureOutcome {
                signatures: None,
                notes: identified
                    .iter()
                    .map(|id| format!("identified excitation: {}", id.summary()))
                    .collect(),
                simulated_healthy: None,
            });
        }
        self.source.simulate(found, identified).map_err(sim_error)
    }
}

impl SimulatedSignatures {
    /// The signatures for `found`, on `identified` (with
    /// [`SignatureTrack::Identified`]).
    fn simulate(
        &self,
        found: &Healthy<'_>,
        identified: Option<IdentifiedExcitation>,
    ) -> Result<SignatureOutcome, SimError> {
        self.check()?;
        let sample_rate_hz = found.spec.config.sample_rate_hz;
        let speed = found.mean_speed_mps;
        let bogie = found.bogie;
        let params = self.vehicle.clone().into_inner();
        let mut notes = Vec::new();
        let make = || found.spec.build();
        let identified = identified.filter(|_| self.track == SignatureTrack::Identified);
        // the speeds the recording covers, and those asked for beyond them
        let recorded = match &identified {
            Some(id) => id.speed_range_mps,
            None => found.row_speeds.range_mps().unwrap_or((speed, speed)),
        };
        let covered = match found.monitored_speeds_mps {
            Some((lo, hi)) => (recorded.0.min(lo), recorded.1.max(hi)),
            None => recorded,
        };
        let scenario_at = |v: f64| -> Result<Scenario, SimError> {
            match (&identified, self.track) {
                (Some(id), _) => id.signature_scenario(v, sample_rate_hz, params.clone()),
                (None, SignatureTrack::Thesis(variant)) => Ok(Scenario {
                    seed: SIGNATURE_SEED,
                    sample_rate_hz,
                    params: params.clone(),
                    ..Scenario::thesis(v, variant)?
                }),
                (None, SignatureTrack::Identified) => Err(SimError::Identify {
                    reason: "no frames to identify the excitation on".into(),
                }),
            }
        };
        let base = scenario_at(speed)?;
        let (track, mut excitation) = match (&identified, self.track) {
            (Some(id), _) => {
                notes.push(format!("identified excitation: {}", id.summary()));
                (
                    format!("the identified track ({})", id.summary()),
                    Some(id.stored()),
                )
            }
            (None, SignatureTrack::Thesis(variant)) => (
                format!(
                    "the thesis track model, {} input",
                    match variant {
                        InputVariant::Consistent => "consistent",
                        InputVariant::Thesis => "thesis",
                    }
                ),
                None,
            ),
            (None, SignatureTrack::Identified) => {
                return Err(SimError::Identify {
                    reason: "no frames to identify the excitation on".into(),
                })
            }
        };
        // over the speeds covered, if they spread: the identified track's
        // recorded ones, and those asked for beyond them on either track
        let speeds = signature_speeds_mps(covered.0, covered.1);
        let spread = identified.is_some() || found.monitored_speeds_mps.is_some();
        let family_bases = if spread && speeds.len() > 1 {
            speeds
                .iter()
                .map(|v| Ok((*v, scenario_at(*v)?)))
                .collect::<Result<Vec<_>, SimError>>()?
        } else {
            Vec::new()
        };
        let mut runs = SignatureRuns::simulate(&base, bogie, &SIGNATURE_LEVELS)?;
        // the recording's sensor noise, read off its floor against the
        // healthy signature run on the identified track, goes into every
        // signature run (a clean run's CCF coefficients lie further from
        // zero than a noisy vehicle's)
        let noise = match &identified {
            Some(id) => {
                let sigma = id.sensor_noise(&runs.healthy, sample_rate_hz)?;
                notes.push(format!(
                    "sensor noise identified: bounce {:.3e} m/s², pitch {:.3e} rad/s², roll {:.3e} rad/s² (white, from the recording's density over {:.0}-{:.0} Hz above the simulation's; 0 where it does not stand clear of it); added to the signature runs",
                    sigma[0], sigma[1], sigma[2], id.floor_band_hz.0, id.floor_band_hz.1
                ));
                if let Some(e) = excitation.as_mut() {
                    e.sensor_noise = Some(sigma);
                }
                Some(sigma)
            }
            None => None,
        };
        let with_noise = |runs: &mut SignatureRuns, seed: u64| match noise {
            Some(sigma) => runs.add_sensor_noise(sigma, seed),
            None => Ok(()),
        };
        with_noise(&mut runs, SIGNATURE_SEED)?;
        let signatures = runs.signatures(&make)?;
        let family = if family_bases.is_empty() {
            None
        } else {
            let (speeds, members): (Vec<f64>, Vec<_>) = family_bases
                .iter()
                .enumerate()
                .map(|(k, (v, b))| {
                    let mut runs = SignatureRuns::simulate(b, bogie, &SIGNATURE_LEVELS)?;
                    with_noise(&mut runs, SIGNATURE_SEED + 1 + k as u64)?;
                    Ok((*v, runs.signatures(&make)?))
                })
                .collect::<Result<Vec<_>, SimError>>()?
                .into_iter()
                .unzip();
            Some(SignatureFamily::new(speeds, members)?)
        };
        // this vehicle's own signatures: its healthy offset carried into
        // every point over vehicles spread within the tolerance
        let spread_runs = |at: &Scenario| {
            SpreadRuns::simulate(
                &Scenario {
                    duration_s: self.spread_seconds,
                    ..at.clone()
                },
                bogie,
                &SIGNATURE_LEVELS,
                self.tolerance,
                SPREAD_VEHICLES,
                SIGNATURE_SEED + 100,
            )
        };
        // how well a vehicle's healthy point at the recorded speeds
        // predicts its healthy point at each member's speed: the spread
        // of the map's prediction over vehicles, each left out of the map
        // in turn, in units of the member's noise
        let mut member_errors: Vec<f64> = Vec::new();
        // this vehicle's own primary factors, estimated from its healthy
        // offset over the spread vehicles, and the variance of that offset
        // the spread does not explain
        let mut estimated: Option<(railfdi_vehicle::VehicleParams, f64)> = None;
        // the simulated healthy point is the mean of one signature run's
        // blocks: its sampling variance per indicator is about one
        // block's noise over their number (the recording's, hundreds of
        // blocks, is left out)
        let nominal_sampling = {
            let timing = found.spec.config.timing();
            let blocks = (base.duration_s - timing.settle_s()) * timing.sample_rate_hz
                / timing.window_samples().max(1) as f64;
            1.0 / blocks.floor().max(1.0)
        };
        let (signatures, family) = if self.tolerance > 0.0 {
            let base_runs = spread_runs(&base)?;
            let map = base_runs.map(&make, DEFAULT_SPREAD_RIDGE)?;
            let nominal = match &family {
                Some(f) => f.weighted(&found.row_speeds.weights(f))?,
                None => signatures.clone(),
            };
            let shift = map.shift(&nominal, &found.baseline.mean)?;
            let own = OwnOffset {
                nominal: &nominal,
                healthy: &found.baseline.mean,
                sampling: nominal_sampling,
            };
            let offset = shift
                .healthy
                .iter()
                .zip(nominal.scale())
                .map(|(d, s)| (d / s).powi(2))
                .sum::<f64>()
                .sqrt();
            notes.push(format!(
                "signatures adapted to this vehicle: its healthy point lies {offset:.2} noise units from the simulated one, carried into every fault point by a map fitted on {SPREAD_VEHICLES} vehicles whose primary springs and dampers spread within ±{:.1} %",
                100.0 * self.tolerance
            ));
            let family = match family {
                // each member through a map from the healthy offset where
                // the vehicle was recorded (the members mixed as its rows'
                // speeds mix them) to that member's speed: the offset a
                // vehicle's spread makes changes with speed
                Some(f) => {
                    let per_member = family_bases
                        .iter()
                        .map(|(_, b)| {
                            let runs = spread_runs(b)?;
                            let vehicles = runs
                                .vehicles
                                .iter()
                                .map(|v| v.signatures(&make))
                                .collect::<Result<Vec<_>, _>>()?;
                            Ok((runs.nominal.signatures(&make)?, vehicles))
                        })
                        .collect::<Result<Vec<_>, SimError>>()?;
                    let weights = found.row_speeds.weights(&f);
                    let mixed = |get: &dyn Fn(&SpreadAtSpeed) -> Signatures| {
                        SignatureFamily::new(
                            f.speeds_mps().to_vec(),
                            per_member.iter().map(get).collect(),
                        )?
                        .weighted(&weights)
                    };
                    let nominal_from = mixed(&|m| m.0.clone())?;
                    let vehicles_from = (0..SPREAD_VEHICLES)
                        .map(|i| mixed(&|m| m.1[i].clone()))
                        .collect::<Result<Vec<_>, _>>()?;
                    let (params, rho) = estimated_params(
                        &nominal_from,
                        &vehicles_from,
                        &base_runs.params,
                        &own,
                        &base.params,
                        self.tolerance,
                    );
                    estimated = Some((params, rho));
                    let members = f
                        .members()
                        .iter()
                        .zip(&per_member)
                        .map(|(member, (nominal_at, vehicles_at))| {
                            let shift = SpreadMap::fit_across(
                                &nominal_from,
                                &vehicles_from,
                                nominal_at,
                                vehicles_at,
                                DEFAULT_SPREAD_RIDGE,
                            )?
                            .shift(&nominal, &found.baseline.mean)?;
                            member_errors.push(largest_variance(
                                &(left_out_error(
                                    &nominal_from,
                                    &vehicles_from,
                                    nominal_at,
                                    vehicles_at,
                                    member.scale(),
                                )? + predicted_offset_error(
                                    &nominal_from,
                                    &vehicles_from,
                                    nominal_at,
                                    vehicles_at,
                                    rho,
                                )),
                            ));
                            shift.apply(member)
                        })
                        .collect::<Result<Vec<_>, DetectError>>()?;
                    notes.push(format!(
                        "each speed's signatures carried from the recorded speeds by a map of its own, fitted on the same {SPREAD_VEHICLES} vehicles simulated at {} m/s",
                        speed_list(f.speeds_mps())
                    ));
                    Some(SignatureFamily::new(f.speeds_mps().to_vec(), members)?)
                }
                None => {
                    let base_nominal = base_runs.nominal.signatures(&make)?;
                    let base_vehicles = base_runs
                        .vehicles
                        .iter()
                        .map(|v| v.signatures(&make))
                        .collect::<Result<Vec<_>, _>>()?;
                    estimated = Some(estimated_params(
                        &base_nominal,
                        &base_vehicles,
                        &base_runs.params,
                        &own,
                        &base.params,
                        self.tolerance,
                    ));
                    None
                }
            };
            (shift.apply(&signatures)?, family)
        } else {
            (signatures, family)
        };
        // healthy running over the covered speeds, for the schedule's
        // prediction beyond the recorded ones
        let simulated_healthy = match found.monitored_speeds_mps {
            Some(_) => {
                let runs = speeds
                    .iter()
                    .map(|v| {
                        let at = scenario_at(*v)?;
                        Ok(Scenario {
                            seed: SIGNATURE_SEED + PREDICTION_SEED_OFFSET,
                            duration_s: PREDICTION_RUN_S,
                            // this vehicle as its healthy point says it is
                            params: estimated
                                .as_ref()
                                .map_or_else(|| at.params.clone(), |(p, _)| p.clone()),
                            ..at
                        })
                    })
                    .collect::<Result<Vec<_>, SimError>>()?;
                let blocks = crate::scenario::healthy_blocks(
                    &runs,
                    bogie,
                    noise,
                    SIGNATURE_SEED + PREDICTION_SEED_OFFSET,
                    &make,
                )?;
                let model_error: Vec<(f64, f64)> = if member_errors.len() == speeds.len() {
                    speeds
                        .iter()
                        .copied()
                        .zip(member_errors.iter().copied())
                        .collect()
                } else {
                    Vec::new()
                };
                let range = |f: &[f64]| {
                    let (lo, hi) = f
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                            (a.min(*x), b.max(*x))
                        });
                    format!("{lo:.3}-{hi:.3}")
                };
                notes.push(match &estimated {
                    Some((p, _)) => format!(
                        "this vehicle's primary factors, estimated from its healthy point over the spread vehicles: stiffness {}, damping {}",
                        range(&p.primary_stiffness_factors),
                        range(&p.primary_damping_factors)
                    ),
                    None => "the nominal vehicle simulated for the prediction (no tolerance)".into(),
                });
                notes.push(format!(
                    "healthy running of this vehicle simulated for {PREDICTION_RUN_S:.0} s at each of {} m/s ({} blocks), to predict the healthy baseline beyond the recorded {:.1}-{:.1} m/s",
                    speed_list(&speeds),
                    blocks.speed_mps.len(),
                    recorded.0,
                    recorded.1
                ));
                if !model_error.is_empty() {
                    notes.push(format!(
                        "the prediction's error: {} noise variances at {} m/s, along the direction it is largest in (over vehicles within the tolerance, each left out of the map in turn, and from the part of this vehicle's healthy offset they do not explain, {:.3} noise variances per indicator)",
                        model_error
                            .iter()
                            .map(|(_, e)| format!("{e:.3}"))
                            .collect::<Vec<_>>()
                            .join(", "),
                        speed_list(&speeds),
                        estimated.as_ref().map_or(0.0, |(_, rho)| *rho)
                    ));
                }
                Some(railfdi_detect::sequential::SimulatedRunning {
                    blocks,
                    model_error,
                })
            }
            None => None,
        };
        let at = match &family {
            Some(f) => format!(
                "at {} m/s (isolation and the GLR interpolate at each row's and block's speed)",
                speed_list(f.speeds_mps())
            ),
            None => format!("at {speed:.1} m/s"),
        };
        let adapted = if self.tolerance > 0.0 {
            format!(
                ", adapted to this vehicle's healthy running within ±{:.1} %",
                100.0 * self.tolerance
            )
        } else {
            String::new()
        };
        let source = format!(
            "simulated on {} {at} on {track}, 75/50/25/0 %{adapted}",
            self.vehicle_name
        );
        notes.push(format!("fault signatures {source}"));
        Ok(SignatureOutcome {
            signatures: Some(CalibratedSignatures {
                signatures,
                source,
                excitation,
                family,
            }),
            notes,
            simulated_healthy,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// Twelve vehicles whose offsets move only the first two of four
    /// indicators.
    fn spread() -> DMatrix<f64> {
        DMatrix::from_fn(12, 4, |k, i| match i {
            0 => 2.0 * ((k as f64) * 0.7).sin(),
            1 => 1.5 * ((k as f64) * 1.3).cos(),
            _ => 0.0,
        })
    }

    #[test]
    fn an_offset_the_spread_shows_is_explained() {
        let x = spread();
        let own = DVector::from_vec(vec![1.5, -1.0, 0.0, 0.0]);
        let rho = unexplained_variance(&x, &own);
        assert!((rho - base_ridge(&x)).abs() < 1e-12, "{rho}");
    }

    #[test]
    fn an_offset_the_spread_never_shows_is_unexplained() {
        // 2 noise units on each indicator the spread does not move: the
        // likeliest added variance lies between their mean square over
        // those two (4) and over all four indicators (2)
        let x = spread();
        let own = DVector::from_vec(vec![0.0, 0.0, 2.0, -2.0]);
        let rho = unexplained_variance(&x, &own);
        assert!((2.0..=4.0).contains(&rho), "{rho}");
    }

    #[test]
    fn the_prediction_error_grows_with_the_unexplained_variance() {
        // the change with speed is exactly twice the first offset: known
        // at the base ridge, less so the more the offsets are blurred
        let x = spread();
        let d = DMatrix::from_fn(12, 4, |k, i| if i == 0 { 2.0 * x[(k, 0)] } else { 0.0 });
        let mean = |m: DMatrix<f64>| m.trace() / 4.0;
        let at_base = mean(conditional_excess(&x, &d, base_ridge(&x)));
        let small = mean(conditional_excess(&x, &d, 0.1));
        let large = mean(conditional_excess(&x, &d, 10.0));
        assert_eq!(at_base, 0.0);
        assert!(0.0 < small && small < large, "{small} {large}");
        // blurred beyond any use, the whole change is unknown: its mean
        // square per indicator (less the little the base ridge leaves)
        let whole = d.iter().map(|v| v * v).sum::<f64>() / (12.0 * 4.0);
        let limit = mean(conditional_excess(&x, &d, 1e9));
        // all of it along the first indicator, where it lies
        let along = largest_variance(&conditional_excess(&x, &d, 1e9));
        assert!(
            (along - 4.0 * limit).abs() < 1e-9 * along,
            "{along} {limit}"
        );
        assert!(limit <= whole && limit > 0.99 * whole, "{limit} {whole}");
    }
}
