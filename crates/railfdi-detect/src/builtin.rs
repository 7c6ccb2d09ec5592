//! The five built-in detectors (thesis ch. 4 and 5).
//!
//! | detector | indicators | kernel |
//! | --- | --- | --- |
//! | [`RmsDetector`] | `rms_fl`, `rms_fr`, `rms_rl`, `rms_rr` | running RMS of the corner accelerations (eq 5.1-5.4) |
//! | [`VarianceDetector`] | `var_fl` .. `var_rr` | running variance (eq 5.16-5.19) |
//! | [`CcfValueDetector`] | `ccfv_bp_lagm`, `ccfv_bp_lag0`, `ccfv_bp_lagp`, `ccfv_br_*`, `ccfv_pr_*` | running CCF values `R(−T), R(0), R(+T)` (eq 3.13) |
//! | [`CcfCoefficientDetector`] | `ccf_bp_lagm` .. `ccf_pr_lagp` | running CCF coefficients (eq 3.42-3.44) |
//! | [`RelativeVarianceDetector`] | `rv_fl` .. `rv_rr` | relative variances (eq 5.20-5.23) |
//!
//! Speed: the wheelbase delay `T_shift = 2 L_bx / V` is recomputed at
//! every frame from the frame's speed (re-lagging, not resampling): the CCF
//! kernels pair each new sample with the one `T_shift` earlier, at a
//! fractional lag by linear interpolation
//! ([`railfdi_signal::ccf::SpeedAlignedCcf`]), and the relative variance
//! aligns front and rear variances by `T_shift` rounded to a sample. A
//! speed change therefore needs no reset, and the window stays 2 s of time.
//! A distance-domain alternative is [`railfdi_signal::resample`].
//!
//! Defaults follow the thesis: CCF detectors with the notch, the corner
//! detectors (RMS, variance, RV) without a prefilter.

use railfdi_core::BogieGeometry;
use railfdi_signal::ccf::SpeedAlignedCcf;
use railfdi_signal::rv::RelativeVariance;
use railfdi_signal::sliding::SlidingMoments4;

use std::fmt;
use std::str::FromStr;

use crate::config::{DetectorConfig, Frame, InputStage, Prefilter, Prepared, Timing};
use crate::detector::{Detector, PushResult};
use crate::error::DetectError;
use crate::plugin::Plugin;

const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];
const CCF_NAMES: [&str; 9] = [
    "bp_lagm", "bp_lag0", "bp_lagp", "br_lagm", "br_lag0", "br_lagp", "pr_lagm", "pr_lag0",
    "pr_lagp",
];

fn names(prefix: &str, suffixes: &[&str]) -> Vec<String> {
    suffixes.iter().map(|s| format!("{prefix}_{s}")).collect()
}

/// Frames the input stage prepares at a time in the built-ins' block paths.
const RUN: usize = 64;

/// What [`for_prepared`] hands on: a run of frames the input stage passed
/// (the index of its first frame in the block, and the prepared frames),
/// or the one it refused (its index and why).
pub(crate) enum Passed<'a> {
    Run(usize, &'a [Prepared]),
    Refused(usize, DetectError),
}

/// `frames` through the input stage `front` in runs of up to [`RUN`],
/// each run of passed frames and each refused frame to `on`, in order:
/// what [`InputStage::prepare`] frame by frame gives, with the channels
/// filtered side by side ([`InputStage::prepare_many`]).
#[inline(always)]
pub(crate) fn for_prepared(
    front: &mut InputStage,
    frames: &[Frame],
    mut on: impl FnMut(Passed<'_>),
) {
    let mut prepared = [Prepared {
        bpr: [0.0; 3],
        lag_samples: 0.0,
    }; RUN];
    let mut i = 0;
    while i < frames.len() {
        let end = frames.len().min(i + RUN);
        let (passed, refused) = front.prepare_many(&frames[i..end], &mut prepared);
        if passed > 0 {
            on(Passed::Run(i, &prepared[..passed]));
        }
        i += passed;
        if let Some(e) = refused {
            on(Passed::Refused(i, e));
            i += 1;
        }
    }
}

/// A frame's rows of two detectors that share a kernel, for
/// [`crate::DetectorSet`]: both rows once the window is full, `None`
/// before, or why the frame was refused (for both).
pub(crate) type PairRows<'a, const N: usize> =
    Result<Option<(&'a [f64; N], &'a [f64; N])>, DetectError>;

/// Which detector: a built-in, or a plug-in registered by name
/// ([`crate::plugin::register`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DetectorKind {
    /// Running RMS of the corner accelerations.
    Rms,
    /// Running variance of the corner accelerations.
    Variance,
    /// Running CCF values.
    CcfValue,
    /// Running CCF coefficients.
    CcfCoefficient,
    /// Relative variances.
    RelativeVariance,
    /// A detector registered by name ([`crate::plugin`]).
    Plugin(&'static Plugin),
}

/// Cutoff of the low-pass in the CCF detectors' default prefilter, Hz
/// ([`DetectorKind::default_prefilter`]). Measured with `railfdi evaluate`
/// at 30, 40, 60 and 100 Hz on the line family and at 30 and 40 Hz on the
/// catalogue tracks: 40 Hz found the most severe faults end to end over
/// both (docs/history.md, "The shipped prefilter and the transient gate").
pub const CCF_LOWPASS_HZ: f64 = 40.0;

impl DetectorKind {
    /// All five, in table order.
    pub const ALL: [DetectorKind; 5] = [
        DetectorKind::Rms,
        DetectorKind::Variance,
        DetectorKind::CcfValue,
        DetectorKind::CcfCoefficient,
        DetectorKind::RelativeVariance,
    ];

    /// Name: `rms`, `variance`, `ccf_value`, `ccf_coefficient`,
    /// `relative_variance`, or the plug-in's.
    pub const fn name(self) -> &'static str {
        match self {
            DetectorKind::Plugin(p) => p.name(),
            DetectorKind::Rms => "rms",
            DetectorKind::Variance => "variance",
            DetectorKind::CcfValue => "ccf_value",
            DetectorKind::CcfCoefficient => "ccf_coefficient",
            DetectorKind::RelativeVariance => "relative_variance",
        }
    }

    /// The kind called `name`: a built-in, or a registered plug-in.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .or_else(|| crate::plugin::registered(name))
    }

    /// The names of [`DetectorKind::ALL`], comma-separated (for messages).
    pub const NAMES: &'static str = "rms, variance, ccf_value, ccf_coefficient, relative_variance";

    /// The prefilter this detector ships with (the calibrator's, `calibrate`'s
    /// and [`build_default`](Self::build_default)'s): for the CCF
    /// detectors the thesis notch followed by a low-pass at
    /// [`CCF_LOWPASS_HZ`] ([`Prefilter::NotchLowPass`]), none for the
    /// corner detectors, a plug-in's own. The low-pass keeps the
    /// indicators to the band the vehicle model describes: on lines with
    /// corrugation (100-500 Hz at 30-70 m/s) the notch alone let the
    /// detector see a response the signatures, simulated on the
    /// identified random track, do not have, and severity read towards
    /// healthy (docs/history.md, "lines as surveyed ones are").
    pub fn default_prefilter(self) -> Prefilter {
        match self {
            DetectorKind::CcfValue | DetectorKind::CcfCoefficient => Prefilter::NotchLowPass {
                cutoff_hz: CCF_LOWPASS_HZ,
            },
            DetectorKind::Plugin(p) => p.default_prefilter(),
            _ => Prefilter::None,
        }
    }

    /// The thesis's prefilter for this detector: the notch for the CCF
    /// detectors (ch. 4), none for the corner detectors (ch. 5), a
    /// plug-in's default. The reproduction of the thesis's tables uses it.
    pub fn thesis_prefilter(self) -> Prefilter {
        match self {
            DetectorKind::CcfValue | DetectorKind::CcfCoefficient => Prefilter::ThesisNotch,
            DetectorKind::Plugin(p) => p.default_prefilter(),
            _ => Prefilter::None,
        }
    }

    /// `true` for the normalised indicators (CCF coefficient, RV), whose
    /// healthy level does not scale with track roughness or speed.
    pub const fn is_normalised(self) -> bool {
        matches!(
            self,
            DetectorKind::CcfCoefficient | DetectorKind::RelativeVariance
        )
    }

    /// Builds the detector with `config`, its prefilter replaced by this
    /// kind's default.
    pub fn build_default(self, config: DetectorConfig) -> Result<Box<dyn Detector>, DetectError> {
        self.build(DetectorConfig {
            prefilter: self.default_prefilter(),
            ..config
        })
    }

    /// Builds the detector with `config`, its prefilter replaced by the
    /// thesis's ([`thesis_prefilter`](Self::thesis_prefilter)).
    pub fn build_thesis(self, config: DetectorConfig) -> Result<Box<dyn Detector>, DetectError> {
        self.build(DetectorConfig {
            prefilter: self.thesis_prefilter(),
            ..config
        })
    }

    /// Builds the detector with exactly `config`.
    pub fn build(self, config: DetectorConfig) -> Result<Box<dyn Detector>, DetectError> {
        Ok(match self {
            DetectorKind::Rms => Box::new(RmsDetector::new(config)?),
            DetectorKind::Variance => Box::new(VarianceDetector::new(config)?),
            DetectorKind::CcfValue => Box::new(CcfValueDetector::new(config)?),
            DetectorKind::CcfCoefficient => Box::new(CcfCoefficientDetector::new(config)?),
            DetectorKind::RelativeVariance => Box::new(RelativeVarianceDetector::new(config)?),
            DetectorKind::Plugin(p) => p.build(config)?,
        })
    }
}

impl fmt::Display for DetectorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for DetectorKind {
    type Err = DetectError;

    /// One of [`DetectorKind::NAMES`], or a registered plug-in's name.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s.trim()).ok_or_else(|| DetectError::UnknownName {
            what: "detector",
            value: s.to_string(),
            expected: Self::NAMES,
        })
    }
}

/// What builds a built-in detector: its kind and exact configuration. A
/// built-in reports it ([`Detector::spec`]) and a stored calibration keeps
/// it, so the detector that reads a recording is the one that was
/// calibrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorSpec {
    /// Which built-in.
    pub kind: DetectorKind,
    /// Its configuration, prefilter included.
    pub config: DetectorConfig,
}

impl DetectorSpec {
    /// `kind` with `config`, its prefilter replaced by the kind's default.
    pub fn with_default_prefilter(kind: DetectorKind, config: DetectorConfig) -> Self {
        Self {
            kind,
            config: DetectorConfig {
                prefilter: kind.default_prefilter(),
                ..config
            },
        }
    }

    /// Builds the detector.
    pub fn build(&self) -> Result<Box<dyn Detector>, DetectError> {
        self.kind.build(self.config)
    }
}

/// Running moments of the four corner accelerations; `rms` picks RMS or
/// variance.
#[derive(Debug, Clone)]
pub(crate) struct CornerMoments {
    front: InputStage,
    corners: SlidingMoments4,
    out: [f64; 4],
    names: Vec<String>,
    rms: bool,
}

impl CornerMoments {
    const KIND: [DetectorKind; 2] = [DetectorKind::Variance, DetectorKind::Rms];

    pub(crate) fn new(config: DetectorConfig, rms: bool) -> Result<Self, DetectError> {
        let front = InputStage::new(config)?;
        Ok(Self {
            front,
            corners: SlidingMoments4::new(config.window_samples())?,
            out: [0.0; 4],
            names: names(if rms { "rms" } else { "var" }, &CORNERS),
            rms,
        })
    }

    fn push(&mut self, frame: &Frame) -> Result<Option<&[f64]>, DetectError> {
        let p = match self.front.prepare(frame) {
            Ok(p) => p,
            Err(e) => {
                self.reset_windows();
                return Err(e);
            }
        };
        Ok(self.take(&p)?.map(|out| {
            self.out = out;
            &self.out[..]
        }))
    }

    /// The windows' step for a frame the input stage passed, and the
    /// frame's row once they are full. (The windows refuse a non-finite
    /// corner, which the input stage's bounds leave no way to reach.)
    #[inline(always)]
    fn take(&mut self, p: &Prepared) -> Result<Option<[f64; 4]>, DetectError> {
        let c = self.front.config().geometry.to_corners(p.bpr);
        self.corners.push(c)?;
        Ok(if self.rms {
            self.corners.rms()
        } else {
            self.corners.variance()
        })
    }

    /// The block path: the input stage in runs ([`for_prepared`]), each
    /// frame's RMS (if `RMS`, zeros otherwise) and variance (if
    /// `VARIANCE`) of one step of the windows to `each`. The same rows,
    /// frame for frame, as [`push`](Self::push).
    #[inline(always)]
    pub(crate) fn push_many_rows<const RMS: bool, const VARIANCE: bool>(
        &mut self,
        frames: &[Frame],
        each: &mut impl FnMut(usize, PairRows<'_, 4>),
    ) {
        let geometry = self.front.config().geometry;
        let corners = &mut self.corners;
        for_prepared(&mut self.front, frames, |passed| match passed {
            Passed::Run(start, prepared) => {
                for (k, p) in prepared.iter().enumerate() {
                    if let Err(e) = corners.push(geometry.to_corners(p.bpr)) {
                        each(start + k, Err(e.into()));
                        continue;
                    }
                    let rms = if RMS { corners.rms() } else { Some([0.0; 4]) };
                    let variance = if VARIANCE {
                        corners.variance()
                    } else {
                        Some([0.0; 4])
                    };
                    match (rms, variance) {
                        (Some(r), Some(v)) => each(start + k, Ok(Some((&r, &v)))),
                        _ => each(start + k, Ok(None)),
                    }
                }
            }
            Passed::Refused(i, e) => {
                corners.reset();
                each(i, Err(e));
            }
        });
    }

    fn push_many(&mut self, frames: &[Frame], each: &mut dyn FnMut(usize, PushResult<'_>)) {
        if self.rms {
            self.push_many_rows::<true, false>(frames, &mut |i, r| {
                each(i, r.map(|r| r.map(|(rms, _)| &rms[..])))
            });
        } else {
            self.push_many_rows::<false, true>(frames, &mut |i, r| {
                each(i, r.map(|r| r.map(|(_, variance)| &variance[..])))
            });
        }
    }

    fn reset_windows(&mut self) {
        self.corners.reset();
    }

    pub(crate) fn reset_all(&mut self) {
        self.reset_windows();
        self.front.reset();
    }

    fn kind(&self) -> DetectorKind {
        Self::KIND[usize::from(self.rms)]
    }
}

/// A public detector wrapping one of the shared implementations.
macro_rules! wrapped_detector {
    ($(#[$doc:meta])* $name:ident, $inner:ident, $flag:expr, $label:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone)]
        pub struct $name($inner);

        impl $name {
            /// Builds the detector; the configuration is checked.
            pub fn new(config: DetectorConfig) -> Result<Self, DetectError> {
                $inner::new(config, $flag).map(Self)
            }
        }

        impl Detector for $name {
            fn name(&self) -> &str {
                $label
            }
            fn indicator_names(&self) -> &[String] {
                &self.0.names
            }
            fn timing(&self) -> Timing {
                self.0.front.timing()
            }
            fn spec(&self) -> Option<DetectorSpec> {
                Some(DetectorSpec {
                    kind: self.0.kind(),
                    config: *self.0.front.config(),
                })
            }
            fn push(&mut self, frame: &Frame) -> Result<Option<&[f64]>, DetectError> {
                self.0.push(frame)
            }
            fn push_many(&mut self, frames: &[Frame], each: &mut dyn FnMut(usize, PushResult<'_>)) {
                self.0.push_many(frames, each)
            }
            fn reset(&mut self) {
                self.0.reset_all();
            }
        }
    };
}

wrapped_detector!(
    /// Running RMS of the corner accelerations (thesis Table 5.1). Its level
    /// scales with track roughness and speed.
    RmsDetector,
    CornerMoments,
    true,
    "rms"
);
wrapped_detector!(
    /// Running variance of the corner accelerations (eq 5.16-5.19). Its
    /// level scales with track roughness and speed squared.
    VarianceDetector,
    CornerMoments,
    false,
    "variance"
);

/// Nine running CCF quantities; `normalised` picks coefficient or value.
#[derive(Debug, Clone)]
pub(crate) struct Ccf {
    front: InputStage,
    kernel: SpeedAlignedCcf,
    out: [f64; 9],
    names: Vec<String>,
    normalised: bool,
}

impl Ccf {
    const KIND: [DetectorKind; 2] = [DetectorKind::CcfValue, DetectorKind::CcfCoefficient];

    pub(crate) fn new(config: DetectorConfig, normalised: bool) -> Result<Self, DetectError> {
        let front = InputStage::new(config)?;
        let kernel = SpeedAlignedCcf::new(config.window_samples(), config.max_lag_samples())?;
        Ok(Self {
            front,
            kernel,
            out: [0.0; 9],
            names: names(if normalised { "ccf" } else { "ccfv" }, &CCF_NAMES),
            normalised,
        })
    }

    fn push(&mut self, frame: &Frame) -> Result<Option<&[f64]>, DetectError> {
        let p = match self.front.prepare(frame) {
            Ok(p) => p,
            Err(e) => {
                self.kernel.reset();
                return Err(e);
            }
        };
        self.kernel.push(p.bpr, p.lag_samples)?;
        let v = if self.normalised {
            self.kernel.coefficients()
        } else {
            self.kernel.values()
        };
        Ok(v.map(|v| {
            self.out = v;
            &self.out[..]
        }))
    }

    /// The frames the input stage passes go to the kernel in runs
    /// ([`SpeedAlignedCcf::push_many`], or
    /// [`SpeedAlignedCcf::push_many_values`] for the values), which keeps
    /// its sums in vectors over the run. The same results, frame for
    /// frame.
    fn push_many(&mut self, frames: &[Frame], each: &mut dyn FnMut(usize, PushResult<'_>)) {
        if self.normalised {
            self.push_many_rows::<false, true>(frames, &mut |i, r| {
                each(i, r.map(|r| r.map(|(_, c)| &c[..])))
            });
        } else {
            self.push_many_rows::<true, false>(frames, &mut |i, r| {
                each(i, r.map(|r| r.map(|(v, _)| &v[..])))
            });
        }
    }

    /// The block path: each frame's CCF values (if `VALUES`, zeros
    /// otherwise) and coefficients (if `COEFFICIENTS`) to `each`, both
    /// from one pass of the kernel ([`SpeedAlignedCcf::push_many_both`]).
    #[inline(always)]
    pub(crate) fn push_many_rows<const VALUES: bool, const COEFFICIENTS: bool>(
        &mut self,
        frames: &[Frame],
        each: &mut impl FnMut(usize, PairRows<'_, 9>),
    ) {
        let mut bpr = [[0.0; 3]; RUN];
        let mut lags = [0.0; RUN];
        let mut values = [[0.0; 9]; RUN];
        let mut coefficients = [[0.0; 9]; RUN];
        let kernel = &mut self.kernel;
        for_prepared(&mut self.front, frames, |passed| match passed {
            Passed::Run(start, prepared) => {
                for (k, p) in prepared.iter().enumerate() {
                    bpr[k] = p.bpr;
                    lags[k] = p.lag_samples;
                }
                let n = prepared.len();
                let mut from = 0;
                while from < n {
                    let (b, l) = (&bpr[from..n], &lags[from..n]);
                    let first = start + from;
                    let before = kernel.frames();
                    // the kernel's rows are kept and handed on after it
                    // returns, so its loop makes no call per frame; they
                    // start once the window is full and then come at
                    // every frame
                    let mut first_row = usize::MAX;
                    let pushed = match (VALUES, COEFFICIENTS) {
                        (true, true) => kernel.push_many_both(b, l, |k, v, c| {
                            values[k] = *v;
                            coefficients[k] = *c;
                            first_row = first_row.min(k);
                        }),
                        (true, false) => kernel.push_many_values(b, l, |k, v| {
                            values[k] = *v;
                            first_row = first_row.min(k);
                        }),
                        _ => kernel.push_many(b, l, |k, c| {
                            coefficients[k] = *c;
                            first_row = first_row.min(k);
                        }),
                    };
                    let accepted = (kernel.frames() - before) as usize;
                    for k in 0..accepted {
                        let rows = (k >= first_row).then(|| (&values[k], &coefficients[k]));
                        each(first + k, Ok(rows));
                    }
                    match pushed {
                        Ok(()) => from = n,
                        Err(e) => {
                            // the kernel refused one frame (as `push`
                            // reports it) and goes on after it
                            each(first + accepted, Err(e.into()));
                            from += accepted + 1;
                        }
                    }
                }
            }
            Passed::Refused(i, e) => {
                kernel.reset();
                each(i, Err(e));
            }
        });
    }

    pub(crate) fn reset_all(&mut self) {
        self.kernel.reset();
        self.front.reset();
    }

    fn kind(&self) -> DetectorKind {
        Self::KIND[usize::from(self.normalised)]
    }
}

wrapped_detector!(
    /// Running CCF values `R_xy(−T), R_xy(0), R_xy(+T)` of bounce/pitch,
    /// bounce/roll and pitch/roll (eq 3.13 over the window). Not normalised:
    /// its level scales with the vibration level.
    CcfValueDetector,
    Ccf,
    false,
    "ccf_value"
);
wrapped_detector!(
    /// Running CCF coefficients `C_xy(−T), C_xy(0), C_xy(+T)` (eq 3.42-3.44),
    /// normalised to [−1, 1].
    CcfCoefficientDetector,
    Ccf,
    true,
    "ccf_coefficient"
);

/// Relative variances of the four corners, front and rear aligned by the
/// wheelbase delay at the current speed (eq 5.20-5.23).
#[derive(Debug, Clone)]
pub struct RelativeVarianceDetector {
    front: InputStage,
    kernel: RelativeVariance,
    out: [f64; 4],
    names: Vec<String>,
}

impl RelativeVarianceDetector {
    /// Builds the detector; the configuration is checked.
    pub fn new(config: DetectorConfig) -> Result<Self, DetectError> {
        let front = InputStage::new(config)?;
        let kernel = RelativeVariance::with_max_alignment(
            config.window_samples(),
            config.max_lag_samples(),
        )?;
        Ok(Self {
            front,
            kernel,
            out: [0.0; 4],
            names: names("rv", &CORNERS),
        })
    }
}

impl Detector for RelativeVarianceDetector {
    fn name(&self) -> &str {
        "relative_variance"
    }
    fn indicator_names(&self) -> &[String] {
        &self.names
    }
    fn timing(&self) -> Timing {
        self.front.timing()
    }
    fn spec(&self) -> Option<DetectorSpec> {
        Some(DetectorSpec {
            kind: DetectorKind::RelativeVariance,
            config: *self.front.config(),
        })
    }
    fn push(&mut self, frame: &Frame) -> Result<Option<&[f64]>, DetectError> {
        let p = match self.front.prepare(frame) {
            Ok(p) => p,
            Err(e) => {
                self.kernel.reset();
                return Err(e);
            }
        };
        Ok(
            Self::step(&mut self.kernel, &self.front.config().geometry, &p)?.map(|v| {
                self.out = v;
                &self.out[..]
            }),
        )
    }
    /// The input stage in runs ([`InputStage::prepare_many`]), then the
    /// kernel's step frame by frame: the same rows as [`Detector::push`].
    fn push_many(&mut self, frames: &[Frame], each: &mut dyn FnMut(usize, PushResult<'_>)) {
        let geometry = self.front.config().geometry;
        let kernel = &mut self.kernel;
        for_prepared(&mut self.front, frames, |passed| match passed {
            Passed::Run(start, prepared) => {
                for (k, p) in prepared.iter().enumerate() {
                    match Self::step(kernel, &geometry, p) {
                        Ok(v) => each(start + k, Ok(v.as_ref().map(|v| &v[..]))),
                        Err(e) => each(start + k, Err(e)),
                    }
                }
            }
            Passed::Refused(i, e) => {
                kernel.reset();
                each(i, Err(e));
            }
        });
    }
    fn reset(&mut self) {
        self.kernel.reset();
        self.front.reset();
    }
}

impl RelativeVarianceDetector {
    /// The kernel's step for a frame the input stage passed: front and
    /// rear aligned by its wheelbase delay rounded to a sample.
    #[inline(always)]
    fn step(
        kernel: &mut RelativeVariance,
        geometry: &BogieGeometry,
        p: &Prepared,
    ) -> Result<Option<[f64; 4]>, DetectError> {
        let c = geometry.to_corners(p.bpr);
        let m = nearest_sample(p.lag_samples);
        Ok(kernel.push_aligned(c, m)?)
    }
}

/// `x.round() as usize` (halves away from zero, saturating, NaN to 0)
/// without a call to `round`, which baseline x86-64 has no instruction
/// for: the truncation is one, and `x − trunc(x)` is exact.
#[inline(always)]
fn nearest_sample(x: f64) -> usize {
    let whole = x as usize;
    whole.saturating_add(usize::from(x - whole as f64 >= 0.5))
}

#[cfg(test)]
mod tests {
    use super::nearest_sample;
    use proptest::prelude::*;

    #[test]
    fn the_nearest_sample_is_the_rounded_one_at_the_edges() {
        let edges = [
            0.0,
            -0.0,
            0.5,
            1.5,
            2.5,
            0.49999999999999994,
            1.4999999999999998,
            -0.5,
            -0.7,
            -3.0,
            4503599627370495.5,
            9007199254740993.0,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MAX,
            f64::MIN_POSITIVE,
        ];
        for x in edges {
            assert_eq!(nearest_sample(x), x.round() as usize, "{x}");
        }
    }

    proptest! {
        #[test]
        fn the_nearest_sample_is_the_rounded_one(
            whole in 0u32..100_000,
            frac in prop_oneof![0.0f64..1.0, Just(0.5), Just(0.0)],
        ) {
            let x = f64::from(whole) + frac;
            prop_assert_eq!(nearest_sample(x), x.round() as usize);
        }
    }
}
