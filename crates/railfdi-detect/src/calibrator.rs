//! Calibration of a vehicle on its own healthy running: [`Calibrator`].
//!
//! Frames of each monitored bogie are pushed a batch at a time, in time
//! order, with a [`Calibrator::gap`] where the recording has a dropout.
//! One pass is enough for the immediate per-window rule and every
//! sequential statistic: what is kept grows with the recording's windows,
//! not its samples (the baseline's running sums, one indicator row per
//! window, each block's smallest and largest indicators, the rows'
//! speeds, and what the signature source keeps). The per-window rules
//! with memory (`persistence`, `cusum`) run on the rows' deviations from
//! the finished baseline, so they need the frames pushed a second time
//! after [`Calibrator::replay`].
//!
//! Fault signatures for isolation (and the GLR's hypotheses) come from a
//! [`SignatureSource`]: this crate does not simulate, `railfdi-sim`
//! implements one on the track identified from the recording.
//!
//! ```
//! use railfdi_detect::calibrator::{Calibrator, CalibratorConfig, DecisionRule};
//! use railfdi_detect::{Bogie, Frame, Rule};
//! let config = CalibratorConfig {
//!     sample_rate_hz: 200.0,
//!     bogies: vec![Bogie::Leading],
//!     decision: DecisionRule::Window(Rule::Immediate),
//!     ..CalibratorConfig::default()
//! };
//! let mut calibrator = Calibrator::new(config, None)?;
//! let frames: Vec<Frame> = (0..40_000u64)
//!     .map(|k| Frame { bounce_mps2: ((k * 7919) % 1000) as f64 / 1000.0 - 0.5,
//!                      pitch_radps2: ((k * 104_729) % 997) as f64 / 997.0 - 0.5,
//!                      roll_radps2: ((k * 1_299_709) % 991) as f64 / 991.0 - 0.5,
//!                      speed_mps: 50.0 })
//!     .collect();
//! for batch in frames.chunks(4096) {
//!     calibrator.push(Bogie::Leading, batch)?;
//! }
//! let calibrated = calibrator.finish()?;
//! let leading = calibrated.calibration.bogie(Bogie::Leading).expect("calibrated");
//! assert!(leading.calibration().threshold > leading.calibration().calibration_max * 0.99);
//! # Ok::<(), railfdi_detect::DetectError>(())
//! ```

use std::fmt;
use std::str::FromStr;

use railfdi_core::{Bogie, BogieGeometry};

use crate::builtin::{DetectorKind, DetectorSpec};
use crate::config::{DetectorConfig, Frame};
use crate::decision::{Baseline, BaselineBuilder, ImmediateFit, Rule, WindowFit};
use crate::detector::Detector;
use crate::error::{field, DetectError};
use crate::family::SpeedHistogram;
use crate::sequential::{
    BlockCollector, Blocks, OverSpeed, PredictedRunning, SequentialCalibration, SequentialConfig,
    Statistic,
};
use crate::stored::{CalibratedSignatures, DetectorCalibration, VehicleCalibration};

/// How indicator rows become alarms: a per-window rule on the largest
/// `|z|` ([`crate::decision`]) or a sequential statistic over one block
/// per window ([`crate::sequential`]). Written as the rule's or the
/// statistic's name: `immediate`, `persistence:N`, `cusum:D`, `glr`,
/// `mewma[:R]`, `chi2-cusum[:K]`, `hotelling`.
///
/// ```
/// use railfdi_detect::calibrator::DecisionRule;
/// use railfdi_detect::{sequential::Statistic, Rule};
/// assert_eq!("glr".parse::<DecisionRule>()?, DecisionRule::Sequential(Statistic::Glr));
/// assert_eq!("immediate".parse::<DecisionRule>()?, DecisionRule::Window(Rule::Immediate));
/// assert!("often".parse::<DecisionRule>().is_err());
/// # Ok::<(), railfdi_detect::DetectError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DecisionRule {
    /// A per-window rule.
    Window(Rule),
    /// A sequential statistic; the immediate per-window rule is fitted
    /// beside it (its baseline serves isolation).
    Sequential(Statistic),
}

impl DecisionRule {
    /// The per-window rule that is calibrated: the rule itself, or the
    /// immediate rule beside a sequential statistic.
    pub fn window_rule(&self) -> Rule {
        match self {
            DecisionRule::Window(r) => *r,
            DecisionRule::Sequential(_) => Rule::Immediate,
        }
    }

    /// Whether the fit needs the frames a second time: a per-window rule
    /// with memory ([`Rule::Persistence`], [`Rule::Cusum`]).
    pub fn needs_replay(&self) -> bool {
        !matches!(
            self,
            DecisionRule::Window(Rule::Immediate) | DecisionRule::Sequential(_)
        )
    }
}

impl fmt::Display for DecisionRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DecisionRule::Window(r) => r.fmt(f),
            DecisionRule::Sequential(s) => s.fmt(f),
        }
    }
}

impl FromStr for DecisionRule {
    type Err = DetectError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match (s.parse::<Statistic>(), s.parse::<Rule>()) {
            (Ok(st), _) => Ok(DecisionRule::Sequential(st)),
            (_, Ok(r)) => Ok(DecisionRule::Window(r)),
            (Err(_), Err(_)) => Err(DetectError::UnknownName {
                what: "decision rule",
                value: s.to_string(),
                expected:
                    "glr, mewma[:R], chi2-cusum[:K], hotelling, immediate, persistence:N or cusum:D",
            }),
        }
    }
}

/// What a [`Calibrator`] fits.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibratorConfig {
    /// The detector.
    pub detector: DetectorKind,
    /// Sample rate of the frames, Hz.
    pub sample_rate_hz: f64,
    /// Running window of the detector, s.
    pub window_s: f64,
    /// The vehicle's bogie geometry (sensor-box to corner projection).
    pub geometry: BogieGeometry,
    /// The decision.
    pub decision: DecisionRule,
    /// Target false alarms per hour of running, per bogie.
    pub false_alarms_per_hour: f64,
    /// The bogies calibrated (each its own detector and decision).
    pub bogies: Vec<Bogie>,
    /// How the sequential threshold is fitted (its statistic and rate are
    /// this configuration's `decision` and `false_alarms_per_hour`).
    pub sequential: SequentialConfig,
    /// Speeds to monitor beyond those recorded, m/s (slowest, fastest):
    /// the signature source simulates healthy running there, and the
    /// sequential schedule is predicted over them
    /// ([`crate::sequential::SpeedSchedule::predict`]). `None`: only the
    /// recorded speeds (and the schedule's margin) are monitored.
    pub monitored_speeds_mps: Option<(f64, f64)>,
}

impl Default for CalibratorConfig {
    /// The CCF coefficient detector with the thesis's 2 s window at 1 kHz
    /// on the thesis bogie, the GLR at 0.01 false alarms per hour (it needs
    /// a [`SignatureSource`]), both bogies: the measured best of `railfdi
    /// compare` (`docs/compare/compare.md`: of the variants within twice
    /// the false-alarm target, the most severe faults found end to end).
    fn default() -> Self {
        Self {
            detector: DetectorKind::CcfCoefficient,
            sample_rate_hz: 1000.0,
            window_s: 2.0,
            geometry: BogieGeometry::THESIS,
            decision: DecisionRule::Sequential(Statistic::Glr),
            false_alarms_per_hour: 0.01,
            bogies: Bogie::ALL.to_vec(),
            sequential: SequentialConfig::default(),
            monitored_speeds_mps: None,
        }
    }
}

impl CalibratorConfig {
    /// The detector every bogie runs.
    pub fn spec(&self) -> DetectorSpec {
        DetectorSpec::with_default_prefilter(
            self.detector,
            DetectorConfig {
                sample_rate_hz: self.sample_rate_hz,
                window_s: self.window_s,
                ..DetectorConfig::for_geometry(self.geometry)
            },
        )
    }

    /// Checks the configuration: the detector builds, the rate is finite
    /// and positive, the rule valid, at least one bogie and none twice.
    pub fn check(&self) -> Result<(), DetectError> {
        self.spec().build()?;
        if !(self.false_alarms_per_hour.is_finite() && self.false_alarms_per_hour > 0.0) {
            return Err(DetectError::NotPositive {
                field: "false_alarms_per_hour",
                value: self.false_alarms_per_hour,
            });
        }
        match self.decision {
            DecisionRule::Window(r) => r.validate()?,
            DecisionRule::Sequential(s) => s.validate()?,
        }
        if self.bogies.is_empty() {
            return Err(field("bogies", "no bogie to calibrate"));
        }
        if let Some((lo, hi)) = self.monitored_speeds_mps {
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
                return Err(field(
                    "monitored_speeds_mps",
                    format!("{lo}..{hi} m/s is not a range of positive speeds"),
                ));
            }
        }
        if self.bogies.len() == 2 && self.bogies[0] == self.bogies[1] || self.bogies.len() > 2 {
            return Err(field(
                "bogies",
                format!("{:?}: each bogie at most once", self.bogies),
            ));
        }
        Ok(())
    }
}

/// Where fault signatures come from: simulation of the vehicle on the
/// track identified from the recording (`railfdi-sim`), a library of
/// measured faults, or none. It watches each bogie's healthy frames as the
/// calibrator reads them, and is asked for the signatures at the end.
pub trait SignatureSource {
    /// A watcher of `bogie`'s frames at `sample_rate_hz`.
    fn observer(&self, bogie: Bogie, sample_rate_hz: f64) -> Box<dyn SignatureObserver + '_>;
}

/// A [`SignatureSource`]'s watcher of one bogie's healthy frames.
pub trait SignatureObserver {
    /// The next frame (the detector may still reject it).
    fn push(&mut self, frame: &Frame);

    /// A dropout before the next frame.
    fn gap(&mut self);

    /// The signatures for what the calibrator found, with notes on how
    /// they were made (one line each, for a person to read).
    fn finish(self: Box<Self>, found: &Healthy<'_>) -> Result<SignatureOutcome, DetectError>;
}

/// What a calibrator found on one bogie's healthy running, for a
/// [`SignatureObserver`] to make signatures of.
#[derive(Debug, Clone, Copy)]
pub struct Healthy<'a> {
    /// The bogie.
    pub bogie: Bogie,
    /// The detector.
    pub spec: &'a DetectorSpec,
    /// Its healthy baseline.
    pub baseline: &'a Baseline,
    /// Mean speed over the frames, m/s.
    pub mean_speed_mps: f64,
    /// Speeds of the indicator rows.
    pub row_speeds: &'a SpeedHistogram,
    /// Speeds to monitor beyond those recorded, m/s
    /// ([`CalibratorConfig::monitored_speeds_mps`]): the source simulates
    /// healthy running there ([`SignatureOutcome::simulated_healthy`]) and
    /// signatures over them.
    pub monitored_speeds_mps: Option<(f64, f64)>,
}

/// Signatures with how they were made.
#[derive(Debug, Clone, PartialEq)]
pub struct SignatureOutcome {
    /// The signatures; `None` when the source gives none for this bogie.
    pub signatures: Option<CalibratedSignatures>,
    /// How they were made, a line each.
    pub notes: Vec<String>,
    /// Blocks of the detector (one indicator row per window, with its
    /// speed) on healthy running simulated over the recorded speeds and
    /// [`Healthy::monitored_speeds_mps`], from which a sequential schedule
    /// is predicted beyond the recorded speeds; `None` when not asked for
    /// or not simulated.
    pub simulated_healthy: Option<crate::sequential::SimulatedRunning>,
}

/// What the calibrator saw of one bogie's frames.
#[derive(Debug, Clone, PartialEq)]
pub struct BogieReport {
    /// The bogie.
    pub bogie: Bogie,
    /// Frames pushed.
    pub frames: usize,
    /// Indicator rows the detector gave.
    pub rows: usize,
    /// Dropouts signalled.
    pub gaps: usize,
    /// Frames of the longest stretch without a dropout.
    pub longest_stretch: usize,
    /// Frames the detector rejected.
    pub rejected: usize,
    /// Why the first rejected frame was.
    pub first_rejected: Option<DetectError>,
    /// Notes of the decision and the signatures, a line each.
    pub notes: Vec<String>,
}

/// A finished calibration and what was seen on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibrated {
    /// The vehicle's calibration.
    pub calibration: VehicleCalibration,
    /// One report per calibrated bogie, in the configuration's order.
    pub reports: Vec<BogieReport>,
}

/// One bogie's share of a [`Calibrator`].
struct BogieFit<'s> {
    bogie: Bogie,
    detector: Box<dyn Detector>,
    frames: usize,
    rows: usize,
    gaps: usize,
    /// Frames since the last dropout, and of the longest stretch before.
    stretch: usize,
    longest: usize,
    rejected: usize,
    first_rejected: Option<DetectError>,
    speed_sum: f64,
    baseline: BaselineBuilder,
    immediate: ImmediateFit,
    blocks: Option<BlockCollector>,
    row_speeds: SpeedHistogram,
    observer: Option<Box<dyn SignatureObserver + 's>>,
    /// The second pass of a rule with memory: its fit, and the frames
    /// pushed again.
    replay: Option<(WindowFit, usize)>,
}

/// Calibrates a vehicle on its healthy running; see the [module](self).
pub struct Calibrator<'s> {
    config: CalibratorConfig,
    spec: DetectorSpec,
    names: Vec<String>,
    bogies: Vec<BogieFit<'s>>,
}

impl fmt::Debug for Calibrator<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Calibrator")
            .field("config", &self.config)
            .field(
                "frames",
                &self.bogies.iter().map(|b| b.frames).collect::<Vec<_>>(),
            )
            .finish_non_exhaustive()
    }
}

impl<'s> Calibrator<'s> {
    /// A calibrator of `config` ([`CalibratorConfig::check`]), its
    /// signatures from `signatures` (none without one: no isolation, and
    /// the GLR cannot be fitted).
    pub fn new(
        config: CalibratorConfig,
        signatures: Option<&'s dyn SignatureSource>,
    ) -> Result<Self, DetectError> {
        config.check()?;
        if let (DecisionRule::Sequential(s), None) = (config.decision, signatures) {
            if s.needs_signatures() {
                return Err(field(
                    "decision",
                    format!("the {s} statistic needs fault signatures; `chi2-cusum` and `mewma` need none"),
                ));
            }
        }
        let spec = config.spec();
        let probe = spec.build()?;
        let names = probe.indicator_names().to_vec();
        let timing = probe.timing();
        let sequential = matches!(config.decision, DecisionRule::Sequential(_));
        let bogies = config
            .bogies
            .iter()
            .map(|&bogie| {
                Ok(BogieFit {
                    bogie,
                    detector: spec.build()?,
                    frames: 0,
                    rows: 0,
                    gaps: 0,
                    stretch: 0,
                    longest: 0,
                    rejected: 0,
                    first_rejected: None,
                    speed_sum: 0.0,
                    baseline: BaselineBuilder::new(names.clone()),
                    immediate: ImmediateFit::new(&names, timing)?,
                    blocks: sequential.then(|| BlockCollector::new(&timing)),
                    row_speeds: SpeedHistogram::default(),
                    observer: signatures.map(|s| s.observer(bogie, config.sample_rate_hz)),
                    replay: None,
                })
            })
            .collect::<Result<_, DetectError>>()?;
        Ok(Self {
            config,
            spec,
            names,
            bogies,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &CalibratorConfig {
        &self.config
    }

    /// The detector every bogie runs.
    pub fn spec(&self) -> &DetectorSpec {
        &self.spec
    }

    fn fit_of(&mut self, bogie: Bogie) -> Result<&mut BogieFit<'s>, DetectError> {
        self.bogies
            .iter_mut()
            .find(|b| b.bogie == bogie)
            .ok_or_else(|| field("bogie", format!("the {bogie} bogie is not calibrated")))
    }

    /// Pushes `bogie`'s next frames. A frame the detector rejects (speed
    /// below its minimum, a non-finite or out-of-range value) is a gap of
    /// one frame: counted in the report, the windows restart. Errors: a
    /// bogie that is not calibrated.
    pub fn push(&mut self, bogie: Bogie, frames: &[Frame]) -> Result<(), DetectError> {
        let fit = self.fit_of(bogie)?;
        if let Some((window_fit, again)) = &mut fit.replay {
            for f in frames {
                if let Ok(Some(v)) = fit.detector.push(f) {
                    window_fit.push(v);
                }
                *again += 1;
            }
            return Ok(());
        }
        for f in frames {
            let index = fit.frames;
            fit.frames += 1;
            fit.stretch += 1;
            fit.speed_sum += f.speed_mps;
            if let Some(o) = &mut fit.observer {
                o.push(f);
            }
            match fit.detector.push(f) {
                Ok(Some(v)) => {
                    fit.rows += 1;
                    fit.baseline.push(v);
                    fit.immediate.push(v);
                    fit.row_speeds.push(f.speed_mps);
                    if let Some(b) = &mut fit.blocks {
                        b.push(index, f.speed_mps, v);
                    }
                }
                Ok(None) => {}
                Err(e) => {
                    fit.rejected += 1;
                    fit.first_rejected.get_or_insert(e);
                }
            }
        }
        Ok(())
    }

    /// A dropout in `bogie`'s frames before the next one pushed: the
    /// detector's windows restart.
    pub fn gap(&mut self, bogie: Bogie) -> Result<(), DetectError> {
        let fit = self.fit_of(bogie)?;
        fit.detector.reset();
        if fit.replay.is_none() {
            fit.gaps += 1;
            fit.longest = fit.longest.max(fit.stretch);
            fit.stretch = 0;
            if let Some(o) = &mut fit.observer {
                o.gap();
            }
        }
        Ok(())
    }

    /// Whether the decision needs the frames pushed a second time
    /// ([`DecisionRule::needs_replay`]).
    pub fn needs_replay(&self) -> bool {
        self.config.decision.needs_replay()
    }

    /// Starts the second pass of a per-window rule with memory: push the
    /// same frames and gaps again. Errors: a first pass without rows, or
    /// a rule that needs none.
    pub fn replay(&mut self) -> Result<(), DetectError> {
        if !self.needs_replay() {
            return Err(field(
                "decision",
                format!("the {} rule needs one pass", self.config.decision),
            ));
        }
        let rule = self.config.decision.window_rule();
        for fit in &mut self.bogies {
            let baseline = fit.baseline.finish()?;
            fit.detector.reset();
            let timing = fit.detector.timing();
            fit.replay = Some((WindowFit::new(&self.names, baseline, rule, timing)?, 0));
        }
        Ok(())
    }

    /// The vehicle's calibration. Errors: too little healthy running for
    /// a fit (a bogie's first error names it), a second pass that was
    /// needed and not made or saw other frames than the first, the
    /// signature source's errors.
    pub fn finish(self) -> Result<Calibrated, DetectError> {
        let Self {
            config,
            spec,
            names,
            bogies,
        } = self;
        let mut calibrations = Vec::new();
        let mut reports = Vec::new();
        for fit in bogies {
            let bogie = fit.bogie;
            let in_bogie = |e: DetectError| match e {
                DetectError::Calibration { reason } => DetectError::Calibration {
                    reason: format!("{bogie} bogie: {reason}"),
                },
                e => e,
            };
            let baseline = fit.baseline.finish().map_err(in_bogie)?;
            let mut notes = Vec::new();
            let calibration = match fit.replay {
                Some((window_fit, again)) => {
                    if again != fit.frames {
                        return Err(field(
                            "replay",
                            format!(
                                "the {bogie} bogie's second pass had {again} frames, the first {}",
                                fit.frames
                            ),
                        ));
                    }
                    window_fit.finish(config.false_alarms_per_hour)
                }
                None if config.decision.needs_replay() => Err(field(
                    "replay",
                    format!(
                        "the {} rule needs the frames pushed a second time after `replay`",
                        config.decision
                    ),
                )),
                None => fit
                    .immediate
                    .finish(baseline.clone(), config.false_alarms_per_hour),
            }
            .map_err(in_bogie)?;
            if let DecisionRule::Window(_) = config.decision {
                notes.push(format!(
                    "{}: {} s window, threshold {:.2} for {} false alarms/h (largest statistic in the healthy data {:.2}, {:.2} h)",
                    config.detector,
                    config.window_s,
                    calibration.threshold,
                    config.false_alarms_per_hour,
                    calibration.calibration_max,
                    calibration.hours
                ));
            }
            let signatures = match fit.observer {
                Some(o) => {
                    let outcome = o.finish(&Healthy {
                        bogie,
                        spec: &spec,
                        baseline: &calibration.baseline,
                        mean_speed_mps: fit.speed_sum / fit.frames.max(1) as f64,
                        row_speeds: &fit.row_speeds,
                        monitored_speeds_mps: config.monitored_speeds_mps,
                    })?;
                    notes.extend(outcome.notes);
                    (outcome.signatures, outcome.simulated_healthy)
                }
                None => (None, None),
            };
            let (signatures, simulated_healthy) = signatures;
            let sequential = match (config.decision, &fit.blocks) {
                (DecisionRule::Sequential(statistic), Some(blocks)) => {
                    let family = signatures.as_ref().and_then(|s| s.family.as_ref());
                    let predicted = match (config.monitored_speeds_mps, &simulated_healthy) {
                        (Some((lowest_mps, highest_mps)), Some(simulated)) => {
                            Some(PredictedRunning {
                                simulated,
                                lowest_mps,
                                highest_mps,
                            })
                        }
                        (Some(_), None) if beyond_recorded(
                            config.monitored_speeds_mps,
                            blocks.blocks(),
                            config.sequential.schedule.margin_mps,
                        ) => {
                            return Err(DetectError::Calibration {
                                reason: format!(
                                    "{bogie} bogie: monitoring speeds beyond those recorded needs healthy running simulated there, which the signature source did not give"
                                ),
                            })
                        }
                        _ => None,
                    };
                    let fitted = SequentialCalibration::fit_over_speed(
                        &names,
                        fit.detector.timing(),
                        blocks.blocks(),
                        signatures.as_ref().map(|s| &s.signatures),
                        OverSpeed { family, predicted },
                        &SequentialConfig {
                            statistic,
                            false_alarms_per_hour: config.false_alarms_per_hour,
                            ..config.sequential
                        },
                    )
                    .map_err(in_bogie)?;
                    notes.push(format!(
                        "{}: {} s window, {}",
                        config.detector,
                        config.window_s,
                        fitted.summary()
                    ));
                    Some(fitted)
                }
                _ => None,
            };
            let mut checked = DetectorCalibration::new(spec, bogie, calibration, signatures)?;
            if let Some(q) = sequential {
                checked = checked.with_sequential(q)?;
            }
            calibrations.push(checked);
            reports.push(BogieReport {
                bogie,
                frames: fit.frames,
                rows: fit.rows,
                gaps: fit.gaps,
                longest_stretch: fit.longest.max(fit.stretch),
                rejected: fit.rejected,
                first_rejected: fit.first_rejected,
                notes,
            });
        }
        Ok(Calibrated {
            calibration: VehicleCalibration::new(calibrations)?,
            reports,
        })
    }
}

/// Whether `monitored` reaches beyond the speeds of `blocks` by more than
/// `margin`, m/s.
fn beyond_recorded(monitored: Option<(f64, f64)>, blocks: &Blocks, margin: f64) -> bool {
    let Some((lo, hi)) = monitored else {
        return false;
    };
    let (slowest, fastest) = blocks
        .speed_mps
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    lo < slowest - margin || hi > fastest + margin
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(n: u64, seed: u64) -> Vec<Frame> {
        (0..n)
            .map(|k| {
                let k = k + seed;
                Frame {
                    bounce_mps2: ((k * 7919) % 1000) as f64 / 1000.0 - 0.5,
                    pitch_radps2: ((k * 104_729) % 997) as f64 / 997.0 - 0.5,
                    roll_radps2: ((k * 1_299_709) % 991) as f64 / 991.0 - 0.5,
                    speed_mps: 40.0 + (k % 7) as f64,
                }
            })
            .collect()
    }

    fn config(decision: DecisionRule) -> CalibratorConfig {
        CalibratorConfig {
            detector: DetectorKind::Rms,
            sample_rate_hz: 100.0,
            window_s: 1.0,
            decision,
            ..CalibratorConfig::default()
        }
    }

    /// The one-pass immediate fit is the two-pass one, a gap and all.
    #[test]
    fn one_pass_is_the_two_pass_fit() {
        let data = frames(30_000, 0);
        let mut c =
            Calibrator::new(config(DecisionRule::Window(Rule::Immediate)), None).expect("valid");
        for b in Bogie::ALL {
            c.push(b, &data[..12_345]).expect("valid");
            c.gap(b).expect("valid");
            c.push(b, &data[12_345..]).expect("valid");
        }
        let got = c.finish().expect("valid");
        let spec = config(DecisionRule::Window(Rule::Immediate)).spec();
        let mut det = spec.build().expect("valid");
        let mut base = BaselineBuilder::new(det.indicator_names().to_vec());
        let mut rows = Vec::new();
        for (i, f) in data.iter().enumerate() {
            if i == 12_345 {
                det.reset();
            }
            if let Ok(Some(v)) = det.push(f) {
                base.push(v);
                rows.push(v.to_vec());
            }
        }
        let mut fit = WindowFit::new(
            det.indicator_names(),
            base.finish().expect("valid"),
            Rule::Immediate,
            det.timing(),
        )
        .expect("valid");
        rows.iter().for_each(|r| fit.push(r));
        let want = fit.finish(0.01).expect("valid");
        for b in Bogie::ALL {
            assert_eq!(
                got.calibration.bogie(b).expect("valid").calibration(),
                &want
            );
        }
        assert_eq!(got.reports[0].gaps, 1);
        assert_eq!(got.reports[0].longest_stretch, 30_000 - 12_345);
        assert_eq!(got.reports[1].frames, 30_000);
    }

    #[test]
    fn rules_with_memory_need_the_second_pass() {
        let data = frames(20_000, 3);
        let rule = DecisionRule::Window(Rule::Persistence { samples: 5 });
        let run = |replay: bool, short: bool| {
            let mut c = Calibrator::new(
                CalibratorConfig {
                    bogies: vec![Bogie::Trailing],
                    ..config(rule)
                },
                None,
            )
            .expect("valid");
            c.push(Bogie::Trailing, &data).expect("valid");
            if replay {
                c.replay().expect("valid");
                let n = if short { data.len() - 1 } else { data.len() };
                c.push(Bogie::Trailing, &data[..n]).expect("valid");
            }
            c.finish()
        };
        let e = run(false, false).expect_err("refused").to_string();
        assert!(e.contains("second time"), "{e}");
        let e = run(true, true).expect_err("refused").to_string();
        assert!(e.contains("19999 frames"), "{e}");
        let cal = run(true, false).expect("valid");
        let c = cal
            .calibration
            .bogie(Bogie::Trailing)
            .expect("valid")
            .calibration();
        assert_eq!(c.rule, Rule::Persistence { samples: 5 });
        assert!(cal.calibration.bogie(Bogie::Leading).is_none());
    }

    #[test]
    fn bad_configurations_are_named() {
        let e = Calibrator::new(
            CalibratorConfig {
                bogies: vec![],
                ..CalibratorConfig::default()
            },
            None,
        )
        .expect_err("refused");
        assert!(e.to_string().contains("no bogie"), "{e}");
        let e = Calibrator::new(
            CalibratorConfig {
                bogies: vec![Bogie::Leading, Bogie::Leading],
                ..CalibratorConfig::default()
            },
            None,
        )
        .expect_err("refused");
        assert!(e.to_string().contains("at most once"), "{e}");
        let e = Calibrator::new(config(DecisionRule::Sequential(Statistic::Glr)), None)
            .expect_err("refused");
        assert!(e.to_string().contains("needs fault signatures"), "{e}");
        let mut c = Calibrator::new(
            CalibratorConfig {
                bogies: vec![Bogie::Leading],
                ..config(DecisionRule::Window(Rule::Immediate))
            },
            None,
        )
        .expect("valid");
        let e = c
            .push(Bogie::Trailing, &frames(10, 0))
            .expect_err("refused");
        assert!(
            e.to_string().contains("trailing bogie is not calibrated"),
            "{e}"
        );
        let e = c.finish().expect_err("refused");
        assert!(e.to_string().contains("leading bogie"), "{e}");
        let e = "sometimes".parse::<DecisionRule>().expect_err("refused");
        assert!(e.to_string().contains("glr, mewma"), "{e}");
    }

    #[test]
    fn decisions_read_back_as_written() {
        for s in [
            "immediate",
            "persistence:4",
            "cusum:2.5",
            "glr",
            "mewma:0.1",
            "hotelling",
        ] {
            let d: DecisionRule = s.parse().expect("valid");
            assert_eq!(d.to_string().parse::<DecisionRule>().expect("valid"), d);
        }
    }
}
