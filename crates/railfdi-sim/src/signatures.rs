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
    Bogie, CalibratedSignatures, DetectError, Frame, SignatureFamily, DEFAULT_SPREAD_RIDGE,
};
use railfdi_vehicle::excitation::InputVariant;
use railfdi_vehicle::CheckedParams;

use crate::identify::{signature_speeds_mps, ExcitationEstimator, IdentifyConfig, SIGNATURE_SEED};
use crate::scenario::{Scenario, SignatureRuns, SpreadRuns, SPREAD_RUN_S, SPREAD_VEHICLES};
use crate::{IdentifiedExcitation, SimError, MIN_SPREAD_RUN_S};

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
        let (base, track, mut excitation, family_bases) = match (&identified, self.track) {
            (Some(id), _) => {
                notes.push(format!("identified excitation: {}", id.summary()));
                // over the speeds the recording covers, if they spread
                let (lo, hi) = id.speed_range_mps;
                let speeds = signature_speeds_mps(lo, hi);
                let family_bases = if speeds.len() > 1 {
                    speeds
                        .iter()
                        .map(|v| {
                            Ok((
                                *v,
                                id.signature_scenario(*v, sample_rate_hz, params.clone())?,
                            ))
                        })
                        .collect::<Result<Vec<_>, SimError>>()?
                } else {
                    Vec::new()
                };
                (
                    id.signature_scenario(speed, sample_rate_hz, params)?,
                    format!("the identified track ({})", id.summary()),
                    Some(id.stored()),
                    family_bases,
                )
            }
            (None, SignatureTrack::Thesis(variant)) => (
                Scenario {
                    seed: SIGNATURE_SEED,
                    sample_rate_hz,
                    params,
                    ..Scenario::thesis(speed, variant)?
                },
                format!(
                    "the thesis track model, {} input",
                    match variant {
                        InputVariant::Consistent => "consistent",
                        InputVariant::Thesis => "thesis",
                    }
                ),
                None,
                Vec::new(),
            ),
            (None, SignatureTrack::Identified) => {
                return Err(SimError::Identify {
                    reason: "no frames to identify the excitation on".into(),
                })
            }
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
        let (signatures, family) = if self.tolerance > 0.0 {
            let map = SpreadRuns::simulate(
                &Scenario {
                    duration_s: self.spread_seconds,
                    ..base.clone()
                },
                bogie,
                &SIGNATURE_LEVELS,
                self.tolerance,
                SPREAD_VEHICLES,
                SIGNATURE_SEED + 100,
            )?
            .map(&make, DEFAULT_SPREAD_RIDGE)?;
            let nominal = match &family {
                Some(f) => f.weighted(&found.row_speeds.weights(f))?,
                None => signatures.clone(),
            };
            let shift = map.shift(&nominal, &found.baseline.mean)?;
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
            let family = family.map(|f| f.shifted(&shift)).transpose()?;
            (shift.apply(&signatures)?, family)
        } else {
            (signatures, family)
        };
        let at = match &family {
            Some(f) => format!(
                "at {} m/s (isolation interpolates at each row's speed; the GLR uses {speed:.1} m/s)",
                f.speeds_mps()
                    .iter()
                    .map(|v| format!("{v:.1}"))
                    .collect::<Vec<_>>()
                    .join(", ")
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
        })
    }
}
