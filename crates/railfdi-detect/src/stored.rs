//! A calibration as `railfdi calibrate` stores it and `railfdi detect`
//! reads it: which detector (kind and configuration), which bogie, the
//! decision (baseline, rule, threshold, timing) and, optionally, fault
//! signatures.
//!
//! Two types, after the checked-parameter pattern: [`StoredCalibration`] is
//! plain data, as written in a file (serde behind the `serde` feature), and
//! [`DetectorCalibration`] is the checked form. The conversion checks every
//! field once and against the detector the file names: its indicator names
//! and timing must be the detector's, so a file cannot pair one detector's
//! thresholds with another's indicators, or a 4 s calibration with a 2 s
//! window.
//!
//! ```
//! use railfdi_detect::{Calibration, DetectorCalibration, DetectorConfig, DetectorKind,
//!                      DetectorSpec, Frame, Rule};
//! use railfdi_core::Bogie;
//! let spec = DetectorSpec::with_default_prefilter(DetectorKind::Rms,
//!     DetectorConfig { sample_rate_hz: 200.0, window_s: 1.0, ..DetectorConfig::default() });
//! let frames: Vec<Frame> = (0..40_000u64)
//!     .map(|k| Frame { bounce_mps2: ((k * 7919) % 1000) as f64 / 1000.0 - 0.5,
//!                      pitch_radps2: ((k * 104_729) % 997) as f64 / 997.0 - 0.5,
//!                      roll_radps2: 0.0, speed_mps: 50.0 })
//!     .collect();
//! let series = spec.build()?.run(&frames);
//! let calibration = Calibration::fit(&series, Rule::Immediate, 0.01)?;
//! let checked = DetectorCalibration::new(spec, Bogie::Leading, calibration, None)?;
//! let stored = checked.to_stored();
//! assert_eq!(stored.detector.window_s, 1.0);
//! assert_eq!(DetectorCalibration::try_from(stored)?, checked);
//! # Ok::<(), railfdi_detect::DetectError>(())
//! ```

use railfdi_core::BogieGeometry;
use railfdi_core::{Bogie, Corner};

use crate::builtin::{DetectorKind, DetectorSpec};
use crate::config::{DetectorConfig, Prefilter};
use crate::decision::{Baseline, Calibration, MonitorTiming, Rule, WindowMonitor};
use crate::detector::Detector;
use crate::error::{field, DetectError};
use crate::family::SignatureFamily;
use crate::isolate::Signatures;
use crate::sequential::{
    FaultHypothesis, SequentialCalibration, SequentialMonitor, SpeedBin, SpeedSchedule,
    TransientGate,
};

/// A checked calibration of one built-in detector on one bogie.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectorCalibration {
    spec: DetectorSpec,
    bogie: Bogie,
    calibration: Calibration,
    signatures: Option<CalibratedSignatures>,
    sequential: Option<SequentialCalibration>,
}

/// A checked calibration of a vehicle: one [`DetectorCalibration`] per
/// monitored bogie, each bogie at most once, all of the same detector.
/// [`StoredVehicleCalibration`] is its plain form, as a file holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleCalibration {
    bogies: Vec<DetectorCalibration>,
}

impl VehicleCalibration {
    /// Checks that there is at least one bogie, none twice, and that
    /// every bogie runs the same detector.
    pub fn new(bogies: Vec<DetectorCalibration>) -> Result<Self, DetectError> {
        let Some(first) = bogies.first() else {
            return Err(field("bogies", "no bogie is calibrated"));
        };
        for (i, b) in bogies.iter().enumerate() {
            if bogies[..i].iter().any(|a| a.bogie == b.bogie) {
                return Err(field(
                    format!("bogies[{i}].bogie"),
                    format!("the {} bogie is calibrated twice", b.bogie),
                ));
            }
            if b.spec != first.spec {
                return Err(field(
                    format!("bogies[{i}].detector"),
                    format!(
                        "the {} bogie runs another detector than the {} bogie",
                        b.bogie, first.bogie
                    ),
                ));
            }
        }
        Ok(Self { bogies })
    }

    /// The calibrated bogies, in the order they were given.
    pub fn bogies(&self) -> &[DetectorCalibration] {
        &self.bogies
    }

    /// The calibration of `bogie`, if it is calibrated.
    pub fn bogie(&self, bogie: Bogie) -> Option<&DetectorCalibration> {
        self.bogies.iter().find(|b| b.bogie == bogie)
    }

    /// Only `bogie`'s calibration. Errors: `bogie` is not calibrated.
    pub fn restricted(&self, bogie: Bogie) -> Result<Self, DetectError> {
        let one = self.bogie(bogie).cloned().ok_or_else(|| {
            field(
                "bogie",
                format!(
                    "the {bogie} bogie is not calibrated (the calibration has {})",
                    self.bogies
                        .iter()
                        .map(|b| b.bogie.to_string())
                        .collect::<Vec<_>>()
                        .join(" and ")
                ),
            )
        })?;
        Ok(Self { bogies: vec![one] })
    }

    /// The detector every bogie runs.
    pub fn spec(&self) -> &DetectorSpec {
        &self.bogies[0].spec
    }

    /// The plain form, for writing.
    pub fn to_stored(&self) -> StoredVehicleCalibration {
        StoredVehicleCalibration {
            bogies: self
                .bogies
                .iter()
                .map(DetectorCalibration::to_stored)
                .collect(),
        }
    }
}

impl From<DetectorCalibration> for VehicleCalibration {
    fn from(one: DetectorCalibration) -> Self {
        Self { bogies: vec![one] }
    }
}

/// [`VehicleCalibration`] as stored: in TOML, one `[[bogies]]` table per
/// bogie.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredVehicleCalibration {
    /// Each bogie's calibration.
    pub bogies: Vec<StoredCalibration>,
}

impl TryFrom<StoredVehicleCalibration> for VehicleCalibration {
    type Error = DetectError;

    fn try_from(s: StoredVehicleCalibration) -> Result<Self, DetectError> {
        let bogies = s
            .bogies
            .into_iter()
            .enumerate()
            .map(|(i, b)| {
                DetectorCalibration::try_from(b).map_err(|e| match e {
                    DetectError::Field { field, reason } => DetectError::Field {
                        field: format!("bogies[{i}].{field}"),
                        reason,
                    },
                    e => e,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(bogies)
    }
}

/// Fault signatures with a note of how they were made (e.g. simulated on
/// which vehicle, track and speed).
#[derive(Debug, Clone, PartialEq)]
pub struct CalibratedSignatures {
    /// The signatures.
    pub signatures: Signatures,
    /// How they were made.
    pub source: String,
    /// The track excitation identified from the healthy recording that
    /// the signatures were simulated on, if they were.
    pub excitation: Option<StoredExcitation>,
    /// Signatures over the speeds the recording covered, if simulated at
    /// several ([`SignatureFamily`]); isolation then uses them, and
    /// `signatures` (one of them, at the recording's mean speed) serves
    /// the GLR's hypotheses.
    pub family: Option<SignatureFamily>,
}

impl CalibratedSignatures {
    /// The family isolation uses: [`CalibratedSignatures::family`], or
    /// `signatures` at every speed.
    pub fn family(&self) -> SignatureFamily {
        self.family
            .clone()
            .unwrap_or_else(|| SignatureFamily::of_one(self.signatures.clone()))
    }
}

impl DetectorCalibration {
    /// Checks the parts against each other: the detector builds, its
    /// indicator names are the baseline's (and the signatures'), the
    /// calibration is valid ([`Calibration::validate`]) and its timing is
    /// the detector's.
    pub fn new(
        spec: DetectorSpec,
        bogie: Bogie,
        calibration: Calibration,
        signatures: Option<CalibratedSignatures>,
    ) -> Result<Self, DetectError> {
        let detector = spec.build().map_err(|e| field("detector", e.to_string()))?;
        calibration.validate()?;
        let names = detector.indicator_names();
        if calibration.baseline.names != names {
            return Err(field(
                "baseline.names",
                format!(
                    "{:?} are not the indicators of the {} detector ({names:?})",
                    calibration.baseline.names, spec.kind
                ),
            ));
        }
        if !calibration.timing.matches(&detector.timing()) {
            return Err(field(
                "decision",
                format!(
                    "calibrated at {} Hz with a {} s window, but the detector runs at {} Hz with {} s",
                    calibration.timing.sample_rate_hz,
                    calibration.timing.window_s,
                    detector.timing().sample_rate_hz,
                    detector.timing().window_s
                ),
            ));
        }
        if let Some(s) = &signatures {
            if s.signatures.names() != names {
                return Err(field(
                    "signatures",
                    format!(
                        "signatures of {:?}, the detector has {names:?}",
                        s.signatures.names()
                    ),
                ));
            }
            if let Some(f) = &s.family {
                let first = &f.members()[0];
                if first.names() != names || first.levels() != s.signatures.levels() {
                    return Err(field(
                        "signatures.family",
                        "members with other indicators or levels than the signatures",
                    ));
                }
            }
        }
        Ok(Self {
            spec,
            bogie,
            calibration,
            signatures,
            sequential: None,
        })
    }

    /// Adds a sequential decision ([`crate::sequential`]), checked against
    /// the detector: the same indicator names and timing.
    pub fn with_sequential(
        mut self,
        sequential: SequentialCalibration,
    ) -> Result<Self, DetectError> {
        sequential.validate()?;
        let names = &self.calibration.baseline.names;
        if sequential.schedule.names() != names.as_slice() {
            return Err(field(
                "sequential.names",
                format!(
                    "{:?} are not the detector's indicators ({names:?})",
                    sequential.schedule.names()
                ),
            ));
        }
        if sequential.timing != self.calibration.timing {
            return Err(field(
                "sequential",
                "fitted with another timing than the detector's decision",
            ));
        }
        self.sequential = Some(sequential);
        Ok(self)
    }

    /// The sequential decision, if calibrated; when present it is the one
    /// `railfdi detect` alarms on.
    pub fn sequential(&self) -> Option<&SequentialCalibration> {
        self.sequential.as_ref()
    }

    /// A fresh sequential monitor, if a sequential decision is calibrated.
    pub fn sequential_monitor(&self) -> Option<Result<SequentialMonitor, DetectError>> {
        self.sequential.as_ref().map(SequentialCalibration::monitor)
    }

    /// The detector's kind and configuration.
    pub fn spec(&self) -> &DetectorSpec {
        &self.spec
    }

    /// The monitored bogie.
    pub fn bogie(&self) -> Bogie {
        self.bogie
    }

    /// The decision.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// The fault signatures, if any.
    pub fn signatures(&self) -> Option<&CalibratedSignatures> {
        self.signatures.as_ref()
    }

    /// A fresh detector as calibrated.
    pub fn build_detector(&self) -> Result<Box<dyn Detector>, DetectError> {
        self.spec.build()
    }

    /// A fresh alarm monitor with this calibration.
    pub fn monitor(&self) -> Result<WindowMonitor, DetectError> {
        WindowMonitor::new(self.calibration.clone())
    }

    /// The plain form, for writing.
    pub fn to_stored(&self) -> StoredCalibration {
        let c = &self.spec.config;
        let cal = &self.calibration;
        StoredCalibration {
            bogie: self.bogie.to_string(),
            detector: StoredDetector {
                kind: self.spec.kind.to_string(),
                sample_rate_hz: c.sample_rate_hz,
                window_s: c.window_s,
                prefilter: c.prefilter.to_string(),
                min_speed_mps: c.min_speed_mps,
                semi_wheelbase_m: c.geometry.semi_wheelbase_m(),
                semi_gauge_m: c.geometry.semi_gauge_m(),
            },
            decision: StoredDecision {
                rule: cal.rule.to_string(),
                threshold: cal.threshold,
                false_alarms_per_hour: cal.false_alarms_per_hour,
                calibration_max: cal.calibration_max,
                hours: cal.hours,
                settle_s: cal.timing.settle_s,
                block_s: cal.timing.block_s,
                rearm_rows: cal.timing.rearm_rows,
            },
            baseline: StoredBaseline {
                names: cal.baseline.names.clone(),
                mean: cal.baseline.mean.clone(),
                std: cal.baseline.std.clone(),
                rows: cal.baseline.rows,
            },
            signatures: self.signatures.as_ref().map(|s| StoredSignatures {
                source: s.source.clone(),
                excitation: s.excitation.clone(),
                levels: s.signatures.levels().to_vec(),
                scale: s.signatures.scale().to_vec(),
                healthy: s.signatures.healthy().to_vec(),
                points: s.signatures.points().to_vec(),
                family: s.family.as_ref().map_or_else(Vec::new, |f| {
                    f.speeds_mps()
                        .iter()
                        .zip(f.members())
                        .map(|(v, m)| StoredMember {
                            speed_mps: *v,
                            scale: m.scale().to_vec(),
                            healthy: m.healthy().to_vec(),
                            points: m.points().to_vec(),
                        })
                        .collect()
                }),
            }),
            sequential: self.sequential.as_ref().map(|q| {
                let (lowest_mps, highest_mps) = q.schedule.range_mps();
                StoredSequential {
                    statistic: q.statistic.to_string(),
                    threshold: q.threshold,
                    false_alarms_per_hour: q.false_alarms_per_hour,
                    method: q.method.to_string(),
                    blocks: q.blocks,
                    rearm_blocks: q.rearm_blocks,
                    baseline_margin: q.baseline_margin,
                    transient: q.transient.is_on().then_some(StoredTransient {
                        blocks: q.transient.blocks,
                        level: q.transient.level,
                    }),
                    lowest_mps,
                    highest_mps,
                    margin_mps: q.schedule.margin_mps(),
                    predicted_mps: q.schedule.predicted_mps().map(|(a, b)| [a, b]),
                    hypothesis_speeds_mps: q.hypothesis_speeds_mps.clone(),
                    bins: q
                        .schedule
                        .bins()
                        .iter()
                        .map(|b| StoredBin {
                            centre_mps: b.centre_mps,
                            blocks: b.blocks,
                            mean: b.mean.clone(),
                            cov: b.cov.clone(),
                            predicted: b.predicted,
                        })
                        .collect(),
                    hypotheses: q
                        .hypotheses
                        .iter()
                        .map(|h| StoredHypothesis {
                            corner: h.corner.to_string(),
                            remaining: h.remaining,
                            change: h.change.clone(),
                            over_speed: h.over_speed.clone(),
                        })
                        .collect(),
                }
            }),
        }
    }
}

impl StoredSequential {
    fn check(
        self,
        timing: MonitorTiming,
        names: &[String],
    ) -> Result<SequentialCalibration, DetectError> {
        let bins = self
            .bins
            .into_iter()
            .map(|b| SpeedBin {
                centre_mps: b.centre_mps,
                blocks: b.blocks,
                mean: b.mean,
                cov: b.cov,
                predicted: b.predicted,
            })
            .collect();
        let schedule = SpeedSchedule::new(
            names.to_vec(),
            bins,
            self.lowest_mps,
            self.highest_mps,
            self.margin_mps,
        )?;
        let schedule = match self.predicted_mps {
            Some([lo, hi]) => schedule.with_predicted_range(lo, hi)?,
            None => schedule,
        };
        let hypotheses = self
            .hypotheses
            .into_iter()
            .enumerate()
            .map(|(i, h)| {
                Ok(FaultHypothesis {
                    corner: h.corner.parse().map_err(|e: railfdi_core::CoreError| {
                        field(format!("sequential.hypotheses[{i}].corner"), e.to_string())
                    })?,
                    remaining: h.remaining,
                    change: h.change,
                    over_speed: h.over_speed,
                })
            })
            .collect::<Result<_, DetectError>>()?;
        let calibration = SequentialCalibration {
            statistic: self
                .statistic
                .parse()
                .map_err(|e: DetectError| field("sequential.statistic", e.to_string()))?,
            schedule,
            hypotheses,
            hypothesis_speeds_mps: self.hypothesis_speeds_mps,
            threshold: self.threshold,
            false_alarms_per_hour: self.false_alarms_per_hour,
            method: self
                .method
                .parse()
                .map_err(|e: DetectError| field("sequential.method", e.to_string()))?,
            blocks: self.blocks,
            rearm_blocks: self.rearm_blocks,
            baseline_margin: self.baseline_margin,
            transient: self
                .transient
                .map_or(TransientGate::OFF, |t| TransientGate {
                    blocks: t.blocks,
                    level: t.level,
                }),
            timing,
        };
        calibration.validate()?;
        Ok(calibration)
    }
}

impl TryFrom<StoredCalibration> for DetectorCalibration {
    type Error = DetectError;

    fn try_from(s: StoredCalibration) -> Result<Self, DetectError> {
        let bogie: Bogie = s
            .bogie
            .parse()
            .map_err(|e: railfdi_core::CoreError| field("bogie", e.to_string()))?;
        let d = &s.detector;
        let kind: DetectorKind = d
            .kind
            .parse()
            .map_err(|e: DetectError| field("detector.kind", e.to_string()))?;
        let prefilter: Prefilter = d
            .prefilter
            .parse()
            .map_err(|e: DetectError| field("detector.prefilter", e.to_string()))?;
        let geometry = BogieGeometry::new(d.semi_wheelbase_m, d.semi_gauge_m)
            .map_err(|e| field("detector.semi_wheelbase_m/semi_gauge_m", e.to_string()))?;
        let spec = DetectorSpec {
            kind,
            config: DetectorConfig {
                sample_rate_hz: d.sample_rate_hz,
                window_s: d.window_s,
                geometry,
                prefilter,
                min_speed_mps: d.min_speed_mps,
            },
        };
        let rule: Rule = s
            .decision
            .rule
            .parse()
            .map_err(|e: DetectError| field("decision.rule", e.to_string()))?;
        let calibration = Calibration {
            baseline: Baseline {
                names: s.baseline.names.clone(),
                mean: s.baseline.mean,
                std: s.baseline.std,
                rows: s.baseline.rows,
            },
            rule,
            threshold: s.decision.threshold,
            false_alarms_per_hour: s.decision.false_alarms_per_hour,
            calibration_max: s.decision.calibration_max,
            hours: s.decision.hours,
            timing: MonitorTiming {
                sample_rate_hz: d.sample_rate_hz,
                window_s: d.window_s,
                settle_s: s.decision.settle_s,
                block_s: s.decision.block_s,
                rearm_rows: s.decision.rearm_rows,
            },
        };
        let signatures = match s.signatures {
            None => None,
            Some(sig) => {
                let corners = |points: Vec<Vec<Vec<f64>>>, at: &str| {
                    let n = points.len();
                    <[Vec<Vec<f64>>; 4]>::try_from(points).map_err(|_| {
                        field(
                            at,
                            format!(
                                "{n} corners; need 4 ({})",
                                Corner::ALL.map(|c| c.code()).join(", ")
                            ),
                        )
                    })
                };
                let points = corners(sig.points, "signatures.points")?;
                let family = if sig.family.is_empty() {
                    None
                } else {
                    if sig.family.len() > MAX_FAMILY_MEMBERS {
                        return Err(field(
                            "signatures.family",
                            format!("{} members; at most {MAX_FAMILY_MEMBERS}", sig.family.len()),
                        ));
                    }
                    let mut speeds = Vec::with_capacity(sig.family.len());
                    let mut members = Vec::with_capacity(sig.family.len());
                    for (k, m) in sig.family.into_iter().enumerate() {
                        speeds.push(m.speed_mps);
                        members.push(
                            Signatures::new(
                                s.baseline.names.clone(),
                                m.healthy,
                                m.scale,
                                sig.levels.clone(),
                                corners(m.points, "signatures.family.points")?,
                            )
                            .map_err(|e| field(format!("signatures.family[{k}]"), e.to_string()))?,
                        );
                    }
                    Some(SignatureFamily::new(speeds, members)?)
                };
                Some(CalibratedSignatures {
                    family,
                    signatures: Signatures::new(
                        s.baseline.names,
                        sig.healthy,
                        sig.scale,
                        sig.levels,
                        points,
                    )?,
                    source: sig.source,
                    excitation: match sig.excitation {
                        None => None,
                        Some(e) => Some(e.check()?),
                    },
                })
            }
        };
        let timing = calibration.timing;
        let names = calibration.baseline.names.clone();
        let checked = Self::new(spec, bogie, calibration, signatures)?;
        match s.sequential {
            None => Ok(checked),
            Some(q) => checked.with_sequential(q.check(timing, &names)?),
        }
    }
}

/// A calibration as stored: plain data, checked by converting it into a
/// [`DetectorCalibration`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredCalibration {
    /// `leading` or `trailing`.
    pub bogie: String,
    /// The detector.
    pub detector: StoredDetector,
    /// The decision.
    pub decision: StoredDecision,
    /// The healthy baseline.
    pub baseline: StoredBaseline,
    /// Fault signatures, if calibrated.
    #[cfg_attr(feature = "serde", serde(default))]
    pub signatures: Option<StoredSignatures>,
    /// The sequential decision, if calibrated.
    #[cfg_attr(feature = "serde", serde(default))]
    pub sequential: Option<StoredSequential>,
}

/// [`DetectorSpec`] as stored.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredDetector {
    /// One of [`DetectorKind::NAMES`].
    pub kind: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Window, s.
    pub window_s: f64,
    /// `none`, `notch` or `bandpass:LOW:HIGH`.
    pub prefilter: String,
    /// Lowest speed accepted, m/s.
    pub min_speed_mps: f64,
    /// Half the wheelbase, m.
    pub semi_wheelbase_m: f64,
    /// Half the lateral spacing of the sensor corners, m.
    pub semi_gauge_m: f64,
}

/// The decision of a [`Calibration`] as stored (its rate and window are
/// the detector's).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredDecision {
    /// `immediate`, `persistence:N` or `cusum:D`.
    pub rule: String,
    /// Threshold on the rule's statistic.
    pub threshold: f64,
    /// Target false alarms per hour.
    pub false_alarms_per_hour: f64,
    /// Largest statistic on the calibration data.
    pub calibration_max: f64,
    /// Hours of healthy data.
    pub hours: f64,
    /// Settle time after an alarm before isolation, s.
    pub settle_s: f64,
    /// Block length of the extreme-value fit, s.
    pub block_s: f64,
    /// Rows below the threshold before the monitor re-arms.
    pub rearm_rows: usize,
}

/// A [`Baseline`] as stored.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredBaseline {
    /// Indicator names.
    pub names: Vec<String>,
    /// Healthy means.
    pub mean: Vec<f64>,
    /// Healthy standard deviations.
    pub std: Vec<f64>,
    /// Rows they were estimated from.
    pub rows: usize,
}

/// [`Signatures`] as stored (names are the baseline's).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredSignatures {
    /// How they were made.
    pub source: String,
    /// The identified excitation they were simulated on, if any.
    #[cfg_attr(feature = "serde", serde(default))]
    pub excitation: Option<StoredExcitation>,
    /// Remaining-damping levels, descending.
    pub levels: Vec<f64>,
    /// Noise scale of each indicator.
    pub scale: Vec<f64>,
    /// Healthy mean.
    pub healthy: Vec<f64>,
    /// `points[corner][level][indicator]`, corners FL, FR, RL, RR.
    pub points: Vec<Vec<Vec<f64>>>,
    /// Signatures at several speeds ([`SignatureFamily`]), increasing
    /// speed; empty for signatures at one speed.
    #[cfg_attr(feature = "serde", serde(default))]
    pub family: Vec<StoredMember>,
}

/// Most members a stored signature family may have.
pub const MAX_FAMILY_MEMBERS: usize = 64;

/// One speed of a stored [`SignatureFamily`] (names and levels are the
/// signatures').
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredMember {
    /// Speed, m/s.
    pub speed_mps: f64,
    /// Noise scale of each indicator.
    pub scale: Vec<f64>,
    /// Healthy mean.
    pub healthy: Vec<f64>,
    /// `points[corner][level][indicator]`.
    pub points: Vec<Vec<Vec<f64>>>,
}

/// The track excitation identified from a healthy recording (the
/// identification of `railfdi_sim`), as stored with the signatures
/// simulated on it: the mean vertical profile's density
/// `S(Ω) = 2π A Ω_c² / (Ω² (Ω² + Ω_c²))` fitted over the band, the
/// cross-level's own fit, which estimate each was simulated on, and the
/// banded estimate itself.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredExcitation {
    /// Mean speed of the recording, m/s.
    pub speed_mps: f64,
    /// Slowest segment's mean speed, m/s.
    pub lowest_mps: f64,
    /// Fastest segment's mean speed, m/s.
    pub highest_mps: f64,
    /// Lower edge of the band, rad/m.
    pub band_low_rad_per_m: f64,
    /// Upper edge of the band, rad/m.
    pub band_high_rad_per_m: f64,
    /// Fitted roughness `A`, m²·rad/m.
    pub roughness_m2_rad_per_m: f64,
    /// Fitted critical wavenumber `Ω_c`, rad/m.
    pub critical_rad_per_m: f64,
    /// RMS deviation of the banded estimate from the fit, dB.
    pub fit_rms_db: f64,
    /// Cross-level density as a fraction of the vertical one.
    pub cross_level_ratio: f64,
    /// Standard deviation of the white sensor noise identified on bounce
    /// (m/s²), pitch and roll (rad/s²) and added to the signature runs;
    /// absent in calibrations made before it was identified.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub sensor_noise: Option<[f64; 3]>,
    /// The cross-level's own fit; absent in calibrations made before the
    /// cross-level had a spectrum of its own.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub cross_level: Option<StoredCrossLevel>,
    /// Which estimate of each component the signatures were simulated on,
    /// e.g. `vertical fit, cross-level banded`.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub estimators: Option<String>,
    /// The banded estimate: per sixth-octave band its centre (rad/m),
    /// the vertical and cross-level densities (m²/(rad/m)) and their
    /// correlation.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Vec::is_empty")
    )]
    pub bands: Vec<[f64; 4]>,
}

/// The cross-level's FRA-shaped fit, as stored.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredCrossLevel {
    /// Fitted roughness `A`, m²·rad/m.
    pub roughness_m2_rad_per_m: f64,
    /// Fitted critical wavenumber `Ω_c`, rad/m.
    pub critical_rad_per_m: f64,
    /// RMS deviation of the cross-level bands from the fit, dB.
    pub fit_rms_db: f64,
    /// Correlation of the cross-level with the mean profile, in [−1, 1].
    pub coherence: f64,
}

impl StoredExcitation {
    /// Checks every value: speeds, band, roughness and critical wavenumber
    /// finite and positive, lowest <= mean <= highest speed (to rounding),
    /// band edges in order, the deviation, ratio and sensor noise finite
    /// and >= 0, the cross-level's fit as the vertical's, the bands'
    /// values finite and positive with their centres increasing.
    pub fn check(self) -> Result<Self, DetectError> {
        // finite and above (`strict`) or at least 0
        let at_least_zero = |name: &str, v: f64, strict: bool| {
            if v.is_finite() && (v > 0.0 || (!strict && v == 0.0)) {
                Ok(v)
            } else {
                Err(field(
                    format!("signatures.excitation.{name}"),
                    format!(
                        "{v}; must be finite and {}",
                        if strict { "> 0" } else { ">= 0" }
                    ),
                ))
            }
        };
        let positive = |name: &str, v: f64| at_least_zero(name, v, true);
        let non_negative = |name: &str, v: f64| at_least_zero(name, v, false);
        let speed = positive("speed_mps", self.speed_mps)?;
        let lo = positive("lowest_mps", self.lowest_mps)?;
        let hi = positive("highest_mps", self.highest_mps)?;
        let slack = 1e-9 * hi;
        if lo > speed + slack || speed > hi + slack {
            return Err(field(
                "signatures.excitation.speed_mps",
                format!("{speed} m/s is outside lowest..highest = {lo}..{hi} m/s"),
            ));
        }
        let band_lo = positive("band_low_rad_per_m", self.band_low_rad_per_m)?;
        let band_hi = positive("band_high_rad_per_m", self.band_high_rad_per_m)?;
        if band_lo >= band_hi {
            return Err(field(
                "signatures.excitation.band_high_rad_per_m",
                format!("{band_hi} rad/m is not above band_low_rad_per_m = {band_lo}"),
            ));
        }
        positive("roughness_m2_rad_per_m", self.roughness_m2_rad_per_m)?;
        positive("critical_rad_per_m", self.critical_rad_per_m)?;
        non_negative("fit_rms_db", self.fit_rms_db)?;
        non_negative("cross_level_ratio", self.cross_level_ratio)?;
        if let Some(sigma) = self.sensor_noise {
            for (k, v) in sigma.into_iter().enumerate() {
                non_negative(&format!("sensor_noise[{k}]"), v)?;
            }
        }
        if let Some(c) = &self.cross_level {
            positive(
                "cross_level.roughness_m2_rad_per_m",
                c.roughness_m2_rad_per_m,
            )?;
            positive("cross_level.critical_rad_per_m", c.critical_rad_per_m)?;
            non_negative("cross_level.fit_rms_db", c.fit_rms_db)?;
            if !(c.coherence.is_finite() && c.coherence.abs() <= 1.0) {
                return Err(field(
                    "signatures.excitation.cross_level.coherence",
                    format!("{}; must be a correlation in [-1, 1]", c.coherence),
                ));
            }
        }
        for (i, band) in self.bands.iter().enumerate() {
            for (k, v) in band.iter().take(3).enumerate() {
                positive(&format!("bands[{i}][{k}]"), *v)?;
            }
            if !band[3].is_finite() {
                return Err(field(
                    format!("signatures.excitation.bands[{i}][3]"),
                    format!("{}; the band's correlation must be finite", band[3]),
                ));
            }
            if i > 0 && band[0] <= self.bands[i - 1][0] {
                return Err(field(
                    format!("signatures.excitation.bands[{i}][0]"),
                    format!(
                        "{} rad/m does not follow the band before it ({} rad/m)",
                        band[0],
                        self.bands[i - 1][0]
                    ),
                ));
            }
        }
        Ok(self)
    }
}

/// A [`TransientGate`] as stored.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredTransient {
    /// Longest run of unexplained blocks left out.
    pub blocks: usize,
    /// Squared whitened distance above which a block is unexplained.
    pub level: f64,
}

/// A [`SequentialCalibration`] as stored (names and timing are the
/// baseline's and the decision's).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredSequential {
    /// `hotelling`, `chi2-cusum:K`, `mewma:R` or `glr`.
    pub statistic: String,
    /// Threshold on the statistic.
    pub threshold: f64,
    /// Target false alarms per hour.
    pub false_alarms_per_hour: f64,
    /// `interpolated`, `exponential-tail:DECAY` or `likelihood-bound:N`.
    pub method: String,
    /// Healthy blocks fitted on.
    pub blocks: usize,
    /// Blocks below the threshold that clear an alarm.
    pub rearm_blocks: usize,
    /// The GLR's baseline margin, standard errors of the healthy mean (0,
    /// as calibrations written before it behave, when absent).
    #[cfg_attr(feature = "serde", serde(default))]
    pub baseline_margin: f64,
    /// The GLR's transient gate; absent: none (as calibrations written
    /// before it behave).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub transient: Option<StoredTransient>,
    /// Slowest calibration block, m/s.
    pub lowest_mps: f64,
    /// Fastest calibration block, m/s.
    pub highest_mps: f64,
    /// Margin beyond the range still calibrated, m/s.
    pub margin_mps: f64,
    /// Slowest and fastest predicted speed, m/s, where the schedule was
    /// extended beyond the recorded range.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub predicted_mps: Option<[f64; 2]>,
    /// Speeds of the hypotheses' changes over speed, m/s (empty: one
    /// change at every speed).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Vec::is_empty")
    )]
    pub hypothesis_speeds_mps: Vec<f64>,
    /// Speed bins.
    pub bins: Vec<StoredBin>,
    /// The GLR's hypotheses.
    #[cfg_attr(feature = "serde", serde(default))]
    pub hypotheses: Vec<StoredHypothesis>,
}

/// A [`SpeedBin`] as stored.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredBin {
    /// Mean speed of its blocks, m/s.
    pub centre_mps: f64,
    /// Blocks.
    pub blocks: usize,
    /// Healthy mean.
    pub mean: Vec<f64>,
    /// Covariance, row-major.
    pub cov: Vec<f64>,
    /// Predicted from the vehicle model rather than recorded.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_false"))]
    pub predicted: bool,
}

#[cfg(feature = "serde")]
fn is_false(b: &bool) -> bool {
    !*b
}

/// A [`FaultHypothesis`] as stored.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct StoredHypothesis {
    /// `FL`, `FR`, `RL` or `RR`.
    pub corner: String,
    /// Remaining damping fraction.
    pub remaining: f64,
    /// Change of the mean indicator vector.
    pub change: Vec<f64>,
    /// The change at each hypothesis speed.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Vec::is_empty")
    )]
    pub over_speed: Vec<Vec<f64>>,
}
