//! Decisions that accumulate evidence: a multivariate healthy baseline
//! scheduled on speed, sequential statistics on the whitened indicator
//! vector, thresholds from the in-control run length, alarm and cleared
//! events.
//!
//! The per-window rules of [`crate::decision`] judge each indicator row
//! alone against the largest `|z|` of strongly correlated indicators, so a
//! fault that moves the mean by a few noise units waits for one window to
//! cross an extreme-value threshold. Here:
//!
//! * **Blocks.** One indicator row per detector window (the rows a window
//!   apart on one grid, [`BlockGrid`], also across gaps): successive blocks do not overlap, so their
//!   values are close to independent and evidence can be summed. A fit
//!   needs only these ([`SequentialCalibration::fit_blocks`]), which a
//!   [`BlockCollector`] keeps as a record streams past.
//! * **Baseline.** The healthy mean and covariance as functions of speed
//!   ([`SpeedSchedule`]); each block is whitened at its own speed,
//!   `z = L⁻¹(x − μ(v))` with `LLᵀ = Σ(v)`. A block at a speed outside the
//!   calibrated range is not used and is reported.
//! * **Statistics** ([`Statistic`]): Hotelling's `T²` (each block alone),
//!   a CUSUM of `T²` (any change), and the GLR over the fault signatures
//!   (one CUSUM of the log-likelihood ratio per damper and severity; the
//!   largest detects, its hypothesis isolates).
//! * **Thresholds** for a target false-alarm rate per hour from the
//!   statistic's in-control run length, by resampling healthy blocks
//!   ([`ThresholdMethod`] says whether the target was interpolated or
//!   extrapolated along the exponential tail).
//! * **Events** ([`SequentialEvent`]): one alarm per excursion (time,
//!   statistic, speed, for the GLR the damper, severity and estimated
//!   onset), a cleared event once the statistic has stayed below the
//!   threshold for [`SequentialConfig::rearm_blocks`] blocks, and speed
//!   range exits and returns.
//!
//! ```
//! use railfdi_detect::sequential::{SequentialCalibration, SequentialConfig, SequentialEvent,
//!                                  Statistic};
//! use railfdi_detect::{Detector, DetectorConfig, DetectorKind, Frame};
//! // two hours of healthy frames at 200 Hz, then a change of bounce level
//! let config = DetectorConfig { sample_rate_hz: 200.0, window_s: 1.0, ..DetectorConfig::default() };
//! let mut state = 7u64;
//! let mut noise = move || {
//!     state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
//!     (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
//! };
//! let frames: Vec<Frame> = (0..1_440_000)
//!     .map(|_| Frame { bounce_mps2: noise(), pitch_radps2: noise(), roll_radps2: noise(),
//!                      speed_mps: 50.0 })
//!     .collect();
//! let mut det = DetectorKind::Rms.build_default(config)?;
//! let healthy = det.run(&frames);
//! let calibration = SequentialCalibration::fit(
//!     &healthy, None,
//!     &SequentialConfig { statistic: Statistic::ChiSquareCusum { allowance: 1.0 },
//!                         false_alarms_per_hour: 0.1, ..SequentialConfig::default() })?;
//! let faulty: Vec<Frame> = frames[..20_000].iter()
//!     .map(|f| Frame { bounce_mps2: 1.3 * f.bounce_mps2, ..*f })
//!     .collect();
//! det.reset();
//! let events = calibration.monitor()?.scan(&det.run(&faulty))?;
//! assert!(matches!(events.first(), Some(SequentialEvent::Alarm(_))));
//! # Ok::<(), railfdi_detect::DetectError>(())
//! ```

mod monitor;
pub(crate) mod schedule;
mod statistic;
mod threshold;

pub use monitor::{SequentialAlarm, SequentialEvent, SequentialMonitor};
pub use schedule::{Blocks, ScheduleConfig, SpeedBin, SpeedSchedule};
pub use statistic::{FaultHypothesis, Statistic};
pub use threshold::{
    poisson_interval, ThresholdMethod, MIN_COUNT, SPEED_HELD_HALF_WIDTH_MPS, SPEED_HELD_NEIGHBOURS,
    TAIL_MAX_COUNT,
};

use statistic::Kernel;

use crate::config::Timing;
use crate::decision::MonitorTiming;
use crate::detector::IndicatorSeries;
use crate::error::{field, non_negative, positive, DetectError};
use crate::isolate::Signatures;

/// The shortest resampled healthy stream a threshold is fitted on, blocks.
pub const MIN_RESAMPLED_BLOCKS: usize = 10_000;

/// The GLR's default baseline margin ([`SequentialConfig::baseline_margin`]),
/// standard errors of the healthy mean.
pub const BASELINE_MARGIN: f64 = 3.0;

/// How [`SequentialMonitor`] leaves transients out of the GLR: a run of at
/// most `blocks` consecutive blocks that neither healthy running nor any
/// fault hypothesis explains, followed by one that is explained, is a
/// transient (an isolated rail defect, a crossing, a joint the track model
/// does not have) and does not enter the statistic; a longer run is a
/// persistent change and enters it, late by `blocks` blocks. A block is
/// unexplained when its squared whitened distance from the nearest segment
/// between healthy running and a hypothesis' change exceeds `level` (on
/// healthy running that distance is at most a χ² with `p` degrees of
/// freedom). The other statistics have no hypotheses to explain a change
/// and do not use it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransientGate {
    /// Longest run of unexplained blocks left out (0: none is).
    pub blocks: usize,
    /// Squared whitened distance above which a block is unexplained.
    pub level: f64,
}

impl TransientGate {
    /// No block is left out (calibrations stored before the gate).
    pub const OFF: TransientGate = TransientGate {
        blocks: 0,
        level: f64::INFINITY,
    };

    /// `blocks` blocks at the χ² quantile with `p` degrees of freedom of
    /// the standard normal deviate `z` (Wilson-Hilferty:
    /// `p (1 − 2/(9p) + z √(2/(9p)))³`: at `z` = 3.09, 1.7 % above the
    /// exact quantile for `p` = 3, 0.7 % for `p` = 8, less beyond).
    pub fn at_quantile(blocks: usize, p: usize, z: f64) -> Self {
        let k = p.max(1) as f64;
        let c = 2.0 / (9.0 * k);
        Self {
            blocks,
            level: k * (1.0 - c + z * c.sqrt()).max(0.0).powi(3),
        }
    }

    /// Whether this gate leaves any block out.
    pub fn is_on(&self) -> bool {
        self.blocks > 0 && self.level.is_finite()
    }
}

/// Most blocks [`TransientGate::blocks`] may hold: a longer run is no
/// transient.
pub const MAX_TRANSIENT_BLOCKS: usize = 100;

/// Default of [`SequentialConfig::transient_blocks`]: a rail defect's
/// response lies in one 2 s window, or in two where it straddles their
/// boundary.
pub const TRANSIENT_BLOCKS: usize = 2;

/// Default of [`SequentialConfig::transient_z`]: 3.09, the χ² quantile at
/// one healthy block in a thousand.
pub const TRANSIENT_Z: f64 = 3.09;

/// How the healthy blocks are resampled into the stream a sequential
/// threshold is fitted on. Written `in-time:N` or `speed-held:N`.
///
/// ```
/// use railfdi_detect::sequential::Resampling;
/// assert_eq!("speed-held:30".parse::<Resampling>()?, Resampling::SpeedHeld { run_blocks: 30 });
/// assert_eq!(Resampling::default().to_string(), "in-time:1");
/// assert!("in-time:0".parse::<Resampling>().is_err());
/// # Ok::<(), railfdi_detect::DetectError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resampling {
    /// Runs of `run_blocks` blocks consecutive in time from a random
    /// start: the moving block bootstrap (1, the default: blocks drawn
    /// independently). Longer runs keep what persists over neighbouring
    /// blocks, but a short healthy record then has few distinct runs and
    /// the tail of the resampled statistic cannot reach beyond them.
    InTime {
        /// Blocks per run (>= 1).
        run_blocks: usize,
    },
    /// Runs of `run_blocks` blocks held at one speed, drawn uniformly
    /// over the calibrated range, its blocks from those within
    /// [`SPEED_HELD_HALF_WIDTH_MPS`] of it (at least the
    /// [`SPEED_HELD_NEIGHBOURS`] nearest): the schedule's error at a speed
    /// then persists in the stream as it does while a vehicle holds that
    /// speed, and speeds the healthy record visited seldom weigh as much
    /// as the others.
    SpeedHeld {
        /// Blocks per run (>= 1).
        run_blocks: usize,
    },
}

impl Default for Resampling {
    /// Blocks drawn independently in time.
    fn default() -> Self {
        Resampling::InTime { run_blocks: 1 }
    }
}

impl Resampling {
    /// Blocks per run.
    pub fn run_blocks(&self) -> usize {
        match *self {
            Resampling::InTime { run_blocks } | Resampling::SpeedHeld { run_blocks } => run_blocks,
        }
    }

    /// Checks that a run has at least one block.
    pub fn validate(&self) -> Result<(), DetectError> {
        if self.run_blocks() == 0 {
            return Err(field(
                "resampling",
                format!("{self}: a run needs at least 1 block"),
            ));
        }
        Ok(())
    }
}

impl std::fmt::Display for Resampling {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Resampling::InTime { run_blocks } => write!(f, "in-time:{run_blocks}"),
            Resampling::SpeedHeld { run_blocks } => write!(f, "speed-held:{run_blocks}"),
        }
    }
}

impl std::str::FromStr for Resampling {
    type Err = DetectError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let unknown = || DetectError::UnknownName {
            what: "resampling",
            value: s.to_string(),
            expected: "in-time:N or speed-held:N (N blocks per run, >= 1)",
        };
        let (kind, n) = s.trim().split_once(':').ok_or_else(unknown)?;
        let run_blocks: usize = n.trim().parse().map_err(|_| unknown())?;
        let r = match kind.trim() {
            "in-time" => Resampling::InTime { run_blocks },
            "speed-held" => Resampling::SpeedHeld { run_blocks },
            _ => return Err(unknown()),
        };
        r.validate().map_err(|_| unknown())?;
        Ok(r)
    }
}

/// How a [`SequentialCalibration`] is fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SequentialConfig {
    /// The statistic.
    pub statistic: Statistic,
    /// Target false alarms per hour of running.
    pub false_alarms_per_hour: f64,
    /// Speed bins of the baseline.
    pub schedule: ScheduleConfig,
    /// Blocks the statistic must stay at or below the threshold before an
    /// alarm clears and the next can be raised (>= 1): a fault whose
    /// evidence dips below the threshold now and then (at a speed where it
    /// shows less) keeps one standing alarm, and false alarms close
    /// together count as one.
    pub rearm_blocks: usize,
    /// Length of the resampled healthy stream the threshold is fitted on,
    /// blocks.
    pub resampled_blocks: usize,
    /// Folds of the cross-fitting: the blocks are dealt into this many
    /// folds in turn, and each block's increment is computed against a
    /// schedule fitted on the other folds (>= 2), so the threshold carries
    /// the schedule's estimation error.
    pub folds: usize,
    /// How the healthy blocks are resampled into the stream the
    /// threshold is fitted on.
    pub resampling: Resampling,
    /// Seed of the resampling.
    pub seed: u64,
    /// The GLR's margin for the healthy baseline's own error, in standard
    /// errors of its mean (>= 0): each hypothesis' increment loses
    /// `margin · |w| · √(Σ c_k²/n_k)` (`w` its whitened change; `n_k` the
    /// blocks of the speed bins the mean interpolates, with weights
    /// `c_k`), so an error of the baseline within the margin along a
    /// hypothesis is no evidence for it. A baseline from 150 blocks (300 s
    /// of 2 s windows) is off by 0.08 noise units on average, which a
    /// mild hypothesis' drift of `|w|²/2` does not outweigh: its CUSUM then
    /// climbs on healthy running for as long as the vehicle runs. The cost
    /// is a slower rise under a fault by the same amount per block. The
    /// other statistics ignore it.
    pub baseline_margin: f64,
    /// The GLR's [`TransientGate::blocks`] (0: no transient is left out).
    pub transient_blocks: usize,
    /// The GLR's gate level as a standard normal deviate
    /// ([`TransientGate::at_quantile`]): a healthy block is unexplained
    /// with about the normal tail probability above it. The healthy blocks
    /// the threshold is fitted on are gated alike, so the false-alarm rate
    /// holds with the gate.
    pub transient_z: f64,
}

impl Default for SequentialConfig {
    /// The GLR at 0.01 false alarms per hour, default speed bins, 30
    /// blocks (a minute of 2 s windows) to clear, 200 000 resampled blocks
    /// one at a time, five folds, a baseline margin of
    /// [`BASELINE_MARGIN`].
    fn default() -> Self {
        Self {
            statistic: Statistic::Glr,
            false_alarms_per_hour: 0.01,
            schedule: ScheduleConfig::default(),
            rearm_blocks: 30,
            resampled_blocks: 200_000,
            folds: 5,
            resampling: Resampling::default(),
            seed: 0,
            baseline_margin: BASELINE_MARGIN,
            transient_blocks: TRANSIENT_BLOCKS,
            transient_z: TRANSIENT_Z,
        }
    }
}

/// A calibrated sequential decision.
#[derive(Debug, Clone, PartialEq)]
pub struct SequentialCalibration {
    /// The statistic.
    pub statistic: Statistic,
    /// Healthy mean and covariance over speed.
    pub schedule: SpeedSchedule,
    /// The GLR's fault hypotheses (empty for the other statistics).
    pub hypotheses: Vec<FaultHypothesis>,
    /// Speeds of each hypothesis' [`FaultHypothesis::over_speed`], m/s,
    /// increasing; empty: the hypotheses' changes hold at every speed.
    pub hypothesis_speeds_mps: Vec<f64>,
    /// Threshold on the statistic.
    pub threshold: f64,
    /// Target false alarms per hour.
    pub false_alarms_per_hour: f64,
    /// How the threshold was obtained.
    pub method: ThresholdMethod,
    /// Healthy blocks it was fitted on.
    pub blocks: usize,
    /// Blocks below the threshold that clear an alarm.
    pub rearm_blocks: usize,
    /// The GLR's baseline margin ([`SequentialConfig::baseline_margin`];
    /// 0 for calibrations stored before it).
    pub baseline_margin: f64,
    /// How the GLR leaves transients out ([`TransientGate::OFF`] for the
    /// other statistics and for calibrations stored before it).
    pub transient: TransientGate,
    /// The detector's timing.
    pub timing: MonitorTiming,
}

/// Rows between blocks: one detector window.
pub fn block_rows(timing: &MonitorTiming) -> usize {
    (timing.window_s * timing.sample_rate_hz).round().max(1.0) as usize
}

/// The blocks of a series: its first row, then the rows on the grid of one
/// window (in frames) from it ([`BlockGrid`]).
pub fn blocks_of(series: &IndicatorSeries) -> Blocks {
    let mut out = BlockCollector::new(&series.timing);
    let p = series.names.len();
    for r in 0..series.len() {
        out.push(
            series.index[r],
            series.speed_mps.get(r).copied().unwrap_or(f64::NAN),
            &series.values[r * p..(r + 1) * p],
        );
    }
    out.into_blocks()
}

/// [`blocks_of`] as the rows arrive: keeps the rows on the block grid
/// (one per window), so a calibration need not hold the others.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockCollector {
    grid: BlockGrid,
    blocks: Blocks,
}

impl BlockCollector {
    /// The blocks of a detector with `timing`.
    pub fn new(timing: &Timing) -> Self {
        Self {
            grid: BlockGrid::new(timing.window_samples()),
            blocks: Blocks::default(),
        }
    }

    /// The row of `frame` (frames in increasing order, counted across
    /// dropouts), at `speed_mps`.
    pub fn push(&mut self, frame: usize, speed_mps: f64, values: &[f64]) {
        if self.grid.take(frame) {
            self.blocks.speed_mps.push(speed_mps);
            self.blocks.values.extend_from_slice(values);
        }
    }

    /// The blocks so far.
    pub fn blocks(&self) -> &Blocks {
        &self.blocks
    }

    /// The blocks.
    pub fn into_blocks(self) -> Blocks {
        self.blocks
    }
}

/// Which indicator rows are blocks: the first row offered, then every row
/// whose frame lies a whole number of windows after it. After a gap the
/// blocks stay on the same grid, so a record with a dropout has the very
/// blocks of the clean record outside the windows that touch the dropout.
/// (Detectors give a row at every frame once their window is full, so a
/// grid frame always comes within a window of a restart.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockGrid {
    hop: usize,
    anchor: Option<usize>,
}

impl BlockGrid {
    /// A grid of `hop` frames (at least 1).
    pub fn new(hop: usize) -> Self {
        Self {
            hop: hop.max(1),
            anchor: None,
        }
    }

    /// Whether the row of `frame` is a block; frames come in increasing
    /// order.
    pub fn take(&mut self, frame: usize) -> bool {
        match self.anchor {
            None => {
                self.anchor = Some(frame);
                true
            }
            Some(a) => frame >= a && (frame - a).is_multiple_of(self.hop),
        }
    }

    /// Forgets the anchor.
    pub fn reset(&mut self) {
        self.anchor = None;
    }
}

/// What a sequential fit knows beyond its healthy blocks
/// ([`SequentialCalibration::fit_over_speed`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct OverSpeed<'a> {
    /// Fault signatures over speed: the GLR judges each block against the
    /// changes at its own speed ([`FaultHypothesis::over_family`]).
    pub family: Option<&'a crate::SignatureFamily>,
    /// Healthy running simulated at speeds that include the recorded ones,
    /// and the speeds to monitor, m/s: the schedule is extended over them
    /// by prediction ([`SpeedSchedule::predict`]).
    pub predicted: Option<PredictedRunning<'a>>,
}

/// Healthy running simulated at several speeds, the recorded ones among
/// them, for a schedule predicted beyond the recorded speeds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimulatedRunning {
    /// Blocks of the detector (one indicator row per window, with its
    /// speed).
    pub blocks: Blocks,
    /// The model's own error of the healthy mean the blocks predict, by
    /// speed: `(speed m/s, variance)`, the variance in units of the
    /// indicators' block variance (e.g. the spread of the prediction over
    /// vehicles within their tolerances). It adds to the prediction's
    /// sampling error; empty: none is known.
    pub model_error: Vec<(f64, f64)>,
}

/// Simulated healthy running and the speeds to predict with it.
#[derive(Debug, Clone, Copy)]
pub struct PredictedRunning<'a> {
    /// The simulated running.
    pub simulated: &'a SimulatedRunning,
    /// Slowest speed to monitor, m/s.
    pub lowest_mps: f64,
    /// Fastest speed to monitor, m/s.
    pub highest_mps: f64,
}

impl SequentialCalibration {
    /// Fits the schedule and the threshold on healthy running. The GLR
    /// needs `signatures` of the same indicators; the others ignore them.
    pub fn fit(
        healthy: &IndicatorSeries,
        signatures: Option<&Signatures>,
        config: &SequentialConfig,
    ) -> Result<Self, DetectError> {
        Self::fit_blocks(
            &healthy.names,
            healthy.timing,
            &blocks_of(healthy),
            signatures,
            config,
        )
    }

    /// As [`SequentialCalibration::fit`] on the blocks alone (one
    /// indicator row per window, [`blocks_of`]) of a detector with
    /// indicators `names` and `timing`: what a calibration that streams
    /// its record keeps of it.
    pub fn fit_blocks(
        names: &[String],
        timing: Timing,
        blocks: &Blocks,
        signatures: Option<&Signatures>,
        config: &SequentialConfig,
    ) -> Result<Self, DetectError> {
        Self::fit_over_speed(
            names,
            timing,
            blocks,
            signatures,
            OverSpeed::default(),
            config,
        )
    }

    /// As [`SequentialCalibration::fit_blocks`], with the GLR's changes
    /// following speed over a family of signatures, and the schedule
    /// predicted at speeds the blocks do not cover ([`OverSpeed`]). The
    /// threshold is fitted on the recorded blocks alone.
    pub fn fit_over_speed(
        names: &[String],
        timing: Timing,
        blocks: &Blocks,
        signatures: Option<&Signatures>,
        over: OverSpeed<'_>,
        config: &SequentialConfig,
    ) -> Result<Self, DetectError> {
        config.statistic.validate()?;
        let rate = positive("false_alarms_per_hour", config.false_alarms_per_hour)?;
        non_negative("baseline_margin", config.baseline_margin)?;
        config.resampling.validate()?;
        if config.folds < 2
            || config.rearm_blocks == 0
            || config.resampled_blocks < MIN_RESAMPLED_BLOCKS
        {
            return Err(field(
                "sequential",
                format!(
                    "need at least 2 folds, 1 re-arm block and {MIN_RESAMPLED_BLOCKS} resampled blocks, got {}, {} and {}",
                    config.folds, config.rearm_blocks, config.resampled_blocks
                ),
            ));
        }
        timing.validate()?;
        let timing = MonitorTiming::from(timing);
        let p = names.len();
        let hypotheses = match (config.statistic, signatures) {
            (Statistic::Glr, None) => {
                return Err(field(
                    "statistic",
                    "the GLR needs fault signatures of the detector",
                ))
            }
            (Statistic::Glr, Some(s)) => {
                if s.names() != names {
                    return Err(DetectError::Indicators {
                        what: format!("signatures of {:?}, the series has {names:?}", s.names()),
                    });
                }
                match over.family {
                    Some(f) if f.members().len() > 1 => FaultHypothesis::over_family(s, f)?,
                    _ => FaultHypothesis::from_signatures(s),
                }
            }
            _ => Vec::new(),
        };
        let hypothesis_speeds_mps = match hypotheses.first() {
            Some(h) if !h.over_speed.is_empty() => over
                .family
                .map_or_else(Vec::new, |f| f.speeds_mps().to_vec()),
            _ => Vec::new(),
        };
        let n = blocks.len(p);
        let transient = match config.statistic {
            Statistic::Glr if config.transient_blocks > MAX_TRANSIENT_BLOCKS => {
                return Err(field(
                    "transient_blocks",
                    format!(
                        "must be at most {MAX_TRANSIENT_BLOCKS}, got {}",
                        config.transient_blocks
                    ),
                ))
            }
            Statistic::Glr if config.transient_blocks > 0 => {
                if !config.transient_z.is_finite() {
                    return Err(field(
                        "transient_z",
                        format!("must be finite, got {}", config.transient_z),
                    ));
                }
                TransientGate::at_quantile(config.transient_blocks, p, config.transient_z)
            }
            _ => TransientGate::OFF,
        };
        let schedule = SpeedSchedule::fit(names, blocks, &config.schedule)?;
        // cross-fitted increments: each block against a schedule that has
        // not seen it, so the threshold carries the estimation error
        let width = Kernel::width(config.statistic, hypotheses.len(), p);
        let folds = config.folds.min(n / (p + 2)).max(2);
        let mut kernel = Kernel::new(config.statistic, p, config.baseline_margin);
        let mut out = vec![0.0; width];
        // each block's increments at its place in time (block `k` is the
        // `k / folds`-th of fold `k mod folds`), so what persists over
        // neighbouring blocks stays neighbouring for the threshold
        let mut in_time: Vec<Option<(f64, Vec<f64>)>> = vec![None; n];
        for fold in 0..folds {
            let (train, test) = blocks.split_fold(fold, folds, p);
            let fitted = SpeedSchedule::fit(
                names,
                &train,
                &ScheduleConfig {
                    min_blocks_per_bin: config.schedule.min_blocks_per_bin.min(train.len(p) / 2),
                    ..config.schedule
                },
            )?;
            for k in 0..test.len(p) {
                if kernel.increments(
                    &fitted,
                    &hypotheses,
                    &hypothesis_speeds_mps,
                    test.speed_mps[k],
                    test.row(k, p),
                    &mut out,
                ) && kernel.unexplained() <= transient.level
                {
                    // (an unexplained healthy block is a transient the
                    // monitor leaves out, as resampled blocks are drawn
                    // alone)
                    in_time[fold + k * folds] = Some((test.speed_mps[k], out.clone()));
                }
            }
        }
        let (speeds, increments): (Vec<f64>, Vec<Vec<f64>>) = in_time.into_iter().flatten().unzip();
        let increments: Vec<f64> = increments.into_iter().flatten().collect();
        let resampled = match config.statistic {
            // no memory: resampling adds nothing to the tail; the
            // excursions of the cross-fitted values in time order (so
            // exceedances that cluster count once, as the monitor counts
            // them), else their exceedance tail
            Statistic::Hotelling => threshold::fit_threshold(
                &increments,
                timing.window_s,
                rate,
                config.rearm_blocks,
                (increments.len() / 5).max(3 * MIN_COUNT),
            )
            .or_else(|_| {
                threshold::exceedance_threshold(&increments, rate * timing.window_s / 3600.0)
            }),
            _ => {
                let stream = threshold::resampled_stream(
                    config.statistic,
                    &increments,
                    width,
                    config.resampled_blocks,
                    config.resampling.run_blocks(),
                    match config.resampling {
                        Resampling::InTime { .. } => threshold::Runs::InTime,
                        Resampling::SpeedHeld { .. } => {
                            threshold::Runs::SpeedHeld { speeds: &speeds }
                        }
                    },
                    config.seed,
                );
                threshold::fit_threshold(
                    &stream,
                    timing.window_s,
                    rate,
                    config.rearm_blocks,
                    TAIL_MAX_COUNT,
                )
            }
        };
        // the GLR: an extrapolated threshold never below its likelihood
        // bound. The bound holds the target wherever the whitened healthy
        // vector is standard normal around a right baseline; an
        // extrapolation can only show where the healthy record is worse
        // than that (heavier tails, a persistent error), as a higher
        // threshold. Below the bound its tail is that of a few hundred
        // resampled blocks, which cannot reach beyond the largest of
        // them: on one vehicle's two bogies (150 blocks, 300 s, each) the
        // fits were 0.30 and 1.60 times the bound, and the bogie at 0.30
        // raised 9 alarms in 50 min of healthy running on new track. An
        // interpolated threshold (the stream holds the target count) is
        // taken as it is. Where the statistic never rose on the stream
        // (every hypothesis far from healthy) the bound is all there is.
        let fit = match (config.statistic, resampled) {
            (_, Ok(fit)) if fit.method == ThresholdMethod::Interpolated => fit,
            (Statistic::Glr, fit) => {
                let bound = threshold::ThresholdFit {
                    threshold: threshold::likelihood_bound(hypotheses.len(), timing.window_s, rate),
                    method: ThresholdMethod::LikelihoodBound {
                        hypotheses: hypotheses.len(),
                    },
                };
                match fit {
                    Ok(fit) if fit.threshold > bound.threshold => fit,
                    _ => bound,
                }
            }
            (_, Ok(fit)) => fit,
            (_, Err(e)) => return Err(e),
        };
        let schedule = match over.predicted {
            Some(pr) => {
                let simulated = SpeedSchedule::fit(names, &pr.simulated.blocks, &config.schedule)
                    .map_err(|e| DetectError::Calibration {
                    reason: format!("the simulated healthy running: {e}"),
                })?;
                schedule.predict(
                    &simulated,
                    pr.lowest_mps,
                    pr.highest_mps,
                    &pr.simulated.model_error,
                )?
            }
            None => schedule,
        };
        let calibration = Self {
            statistic: config.statistic,
            schedule,
            hypotheses,
            hypothesis_speeds_mps,
            threshold: fit.threshold,
            false_alarms_per_hour: rate,
            method: fit.method,
            blocks: n,
            rearm_blocks: config.rearm_blocks,
            baseline_margin: config.baseline_margin,
            transient,
            timing,
        };
        calibration.validate()?;
        Ok(calibration)
    }

    /// The same decision with the schedule's mean moved to a vehicle's own
    /// healthy running (e.g. a minute after installation): the average
    /// offset of its blocks from the schedule is added to every bin. At
    /// least 5 of its blocks must be at calibrated speeds.
    pub fn rebased(&self, own: &IndicatorSeries) -> Result<Self, DetectError> {
        if own.names != self.schedule.names() {
            return Err(DetectError::Indicators {
                what: "the vehicle's series has other indicators than the calibration".into(),
            });
        }
        let p = own.names.len();
        let blocks = blocks_of(own);
        let mut offset = vec![0.0; p];
        let mut used = 0usize;
        let mut mean = vec![0.0; p];
        let mut cov = vec![0.0; p * p];
        for k in 0..blocks.len(p) {
            let v = blocks.speed_mps[k];
            if !self.schedule.covers(v) {
                continue;
            }
            self.schedule.at(v, &mut mean, &mut cov);
            for ((o, x), m) in offset.iter_mut().zip(blocks.row(k, p)).zip(&mean) {
                *o += x - m;
            }
            used += 1;
        }
        if used < 5 {
            return Err(DetectError::Calibration {
                reason: format!(
                    "{used} blocks of the vehicle's own running at calibrated speeds; need at least 5"
                ),
            });
        }
        offset.iter_mut().for_each(|o| *o /= used as f64);
        if offset.iter().any(|o| !o.is_finite()) {
            return Err(DetectError::Calibration {
                reason: "the vehicle's own running has non-finite indicators".into(),
            });
        }
        let mut out = self.clone();
        out.schedule.shift_mean(&offset);
        Ok(out)
    }

    /// Checks every field: the statistic, hypotheses for the GLR (of the
    /// schedule's length, finite), a finite positive threshold and rate,
    /// at least one re-arm block, and the timing.
    pub fn validate(&self) -> Result<(), DetectError> {
        self.statistic.validate()?;
        let p = self.schedule.names().len();
        if self.statistic.needs_signatures() && self.hypotheses.is_empty() {
            return Err(field("sequential.hypotheses", "the GLR has no hypothesis"));
        }
        let speeds = &self.hypothesis_speeds_mps;
        if speeds.iter().any(|v| !(v.is_finite() && *v > 0.0))
            || speeds.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(field(
                "sequential.hypothesis_speeds_mps",
                format!("{speeds:?}: need finite positive speeds, increasing"),
            ));
        }
        for (i, h) in self.hypotheses.iter().enumerate() {
            if h.change.len() != p || h.change.iter().any(|x| !x.is_finite()) {
                return Err(field(
                    format!("sequential.hypotheses[{i}].change"),
                    format!("need {p} finite values"),
                ));
            }
            if h.over_speed.len() != speeds.len()
                || h.over_speed
                    .iter()
                    .any(|c| c.len() != p || c.iter().any(|x| !x.is_finite()))
            {
                return Err(field(
                    format!("sequential.hypotheses[{i}].over_speed"),
                    format!(
                        "need {} changes of {p} finite values, one per hypothesis speed",
                        speeds.len()
                    ),
                ));
            }
            if !(0.0..1.0).contains(&h.remaining) {
                return Err(field(
                    format!("sequential.hypotheses[{i}].remaining"),
                    format!("must be in [0, 1), got {}", h.remaining),
                ));
            }
        }
        for (name, v) in [
            ("sequential.threshold", self.threshold),
            (
                "sequential.false_alarms_per_hour",
                self.false_alarms_per_hour,
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(field(name, format!("must be finite and > 0, got {v}")));
            }
        }
        if self.rearm_blocks == 0 {
            return Err(field("sequential.rearm_blocks", "must be >= 1"));
        }
        non_negative("sequential.baseline_margin", self.baseline_margin)?;
        if self.transient.blocks > MAX_TRANSIENT_BLOCKS {
            return Err(field(
                "sequential.transient.blocks",
                format!(
                    "must be at most {MAX_TRANSIENT_BLOCKS}, got {}",
                    self.transient.blocks
                ),
            ));
        }
        if self.transient.blocks > 0
            && (self.transient.level.is_nan() || self.transient.level <= 0.0)
        {
            return Err(field(
                "sequential.transient.level",
                format!("must be > 0, got {}", self.transient.level),
            ));
        }
        self.timing.validate()
    }

    /// A fresh monitor with this calibration.
    pub fn monitor(&self) -> Result<SequentialMonitor, DetectError> {
        SequentialMonitor::new(self.clone())
    }

    /// One line: statistic, threshold, rate, method, speeds.
    pub fn summary(&self) -> String {
        let (lo, hi) = self.schedule.range_mps();
        let predicted = match self.schedule.predicted_mps() {
            Some((a, b)) => format!(
                ", predicted over {a:.1}-{b:.1} m/s ({} bins)",
                self.schedule.bins().iter().filter(|b| b.predicted).count()
            ),
            None => String::new(),
        };
        let over_speed = if self.hypothesis_speeds_mps.is_empty() {
            String::new()
        } else {
            format!(
                ", hypotheses at {} m/s",
                self.hypothesis_speeds_mps
                    .iter()
                    .map(|v| format!("{v:.1}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let transient = if self.transient.is_on() {
            format!(
                ", transients of up to {} blocks beyond distance {:.1} left out",
                self.transient.blocks, self.transient.level
            )
        } else {
            String::new()
        };
        format!(
            "{} threshold {:.2} for {} false alarms/h ({}, from {} healthy blocks), speeds {lo:.1}-{hi:.1} m/s recorded in {} bins{predicted}{over_speed}{transient}",
            self.statistic,
            self.threshold,
            self.false_alarms_per_hour,
            self.method,
            self.blocks,
            self.schedule.bins().iter().filter(|b| !b.predicted).count()
        )
    }
}

#[cfg(test)]
mod tests;

/// Reproducible noise for the unit tests: a 64-bit LCG.
#[cfg(test)]
pub(crate) fn test_unit(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    ((*state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}
