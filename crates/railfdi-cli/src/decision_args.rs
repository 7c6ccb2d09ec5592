//! The detector and decision options `calibrate`, `evaluate` and `compare`
//! share, and the [`CalibratorConfig`] they ask for.

use railfdi_detect::calibrator::{CalibratorConfig, DecisionRule};
use railfdi_detect::sequential::{
    Resampling, SequentialConfig, Statistic, BASELINE_MARGIN, TRANSIENT_BLOCKS,
};
use railfdi_detect::{DetectorKind, Rule};

/// Options of the detector and its decision.
#[derive(Debug, clap::Args)]
pub(crate) struct DecisionArgs {
    /// Detector: rms, variance, ccf_value, ccf_coefficient, relative_variance.
    #[arg(long, default_value = "ccf_coefficient")]
    pub(crate) detector: DetectorKind,
    /// Running window of the detector, s (the thesis's 2 s by default).
    #[arg(long, default_value_t = 2.0)]
    pub(crate) window_s: f64,
    /// Target false alarms per hour of running, per bogie.
    #[arg(long, default_value_t = 0.01)]
    pub(crate) false_alarms_per_hour: f64,
    /// Alarm rule. Sequential, on one block per window, the healthy mean
    /// and covariance scheduled on speed: `glr` (the default: likelihood
    /// ratio over the fault signatures, detects and names the damper),
    /// `chi2-cusum[:K]` (CUSUM of Hotelling's T², any change), `mewma[:R]`
    /// (T² of the exponentially weighted mean, smoothing R: small
    /// persistent changes), `hotelling` (T² of each block). Per window on
    /// the largest |z|: `immediate` (the default of `calibrate
    /// --signatures none`, which the GLR cannot do without),
    /// `persistence:N` or `cusum:D`. The GLR is the measured best of
    /// `railfdi compare` (docs/compare/compare.md): of the decisions within
    /// twice the false-alarm target, it finds the most severe faults end
    /// to end.
    #[arg(long)]
    pub(crate) rule: Option<DecisionRule>,
    /// The GLR's margin for the healthy baseline's own error, standard
    /// errors of its mean: an error of the baseline within it along a
    /// fault hypothesis is no evidence for that fault.
    #[arg(long, default_value_t = BASELINE_MARGIN)]
    pub(crate) baseline_margin: f64,
    /// The GLR's transients: a run of up to this many blocks that neither
    /// healthy running nor any damper fault explains, followed by one that
    /// is explained (an isolated rail defect), is left out of the
    /// statistic and reported; a longer run enters it. 0 leaves nothing
    /// out.
    #[arg(long, default_value_t = TRANSIENT_BLOCKS)]
    pub(crate) transient_blocks: usize,
    /// How a sequential threshold resamples the healthy blocks:
    /// `in-time:N` (runs of N consecutive blocks; 1, the default, draws
    /// them independently) or `speed-held:N` (runs of N blocks held at one
    /// speed drawn over the calibrated range).
    #[arg(long, default_value = "in-time:1")]
    pub(crate) resampling: Resampling,
    /// Speeds to monitor beyond those recorded, LOW:HIGH m/s, or `none`
    /// (only the recorded speeds): healthy running is simulated there on
    /// the identified track and the sequential baseline predicted from
    /// it, corrected by what the recording shows at its own speeds; alarms
    /// at predicted speeds say so.
    #[arg(long, default_value = "none")]
    pub(crate) monitor_speeds: SpeedRange,
}

/// A range of speeds, `LOW:HIGH` m/s (`0 < LOW <= HIGH`), or `none`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SpeedRange(pub(crate) Option<(f64, f64)>);

impl std::str::FromStr for SpeedRange {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.trim() == "none" {
            return Ok(Self(None));
        }
        s.split_once(':')
            .and_then(|(lo, hi)| {
                Some((
                    lo.trim().parse::<f64>().ok()?,
                    hi.trim().parse::<f64>().ok()?,
                ))
            })
            .filter(|(lo, hi)| lo.is_finite() && hi.is_finite() && *lo > 0.0 && hi >= lo)
            .map(|r| Self(Some(r)))
            .ok_or_else(|| format!("{s}: LOW:HIGH in m/s with 0 < LOW <= HIGH, or none"))
    }
}

impl DecisionArgs {
    /// The rule asked for, or the GLR (the immediate per-window rule when
    /// `signatures` is false: the GLR's hypotheses are the signatures).
    pub(crate) fn rule(&self, signatures: bool) -> DecisionRule {
        self.rule.unwrap_or(if signatures {
            DecisionRule::Sequential(Statistic::Glr)
        } else {
            DecisionRule::Window(Rule::Immediate)
        })
    }

    /// The calibrator these options ask for, on the library's defaults
    /// otherwise (its rate, bogies and geometry are the caller's to set).
    pub(crate) fn calibrator(&self, signatures: bool) -> CalibratorConfig {
        CalibratorConfig {
            detector: self.detector,
            window_s: self.window_s,
            decision: self.rule(signatures),
            false_alarms_per_hour: self.false_alarms_per_hour,
            sequential: SequentialConfig {
                baseline_margin: self.baseline_margin,
                transient_blocks: self.transient_blocks,
                resampling: self.resampling,
                ..SequentialConfig::default()
            },
            monitored_speeds_mps: self.monitor_speeds.0,
            ..CalibratorConfig::default()
        }
    }
}
