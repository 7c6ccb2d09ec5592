//! Frames, the detector configuration, prefilters, the timing a detector
//! reports, and the input stage every detector can use.
//!
//! [`DetectorConfig`] is the plain, `Default`-able description; it is
//! checked once, by [`InputStage::new`] (which every built-in detector
//! builds on), and not again. [`Timing`] is what a running detector says of
//! its own clock: sample rate, window, and from these the settle time and
//! block length that calibration and isolation use.

use std::fmt;
use std::str::FromStr;

pub use railfdi_core::{BogieGeometry, Frame};
use railfdi_signal::iir::{AnalogSection, Biquad, BiquadCoefficients, Cascade3};

use crate::error::{positive, DetectError};

/// Filter applied to bounce, pitch and roll before a detector's kernel
/// (SPEC §5).
///
/// ```
/// use railfdi_detect::Prefilter;
/// let p: Prefilter = "notch+lowpass:60".parse()?;
/// assert_eq!(p, Prefilter::NotchLowPass { cutoff_hz: 60.0 });
/// assert_eq!(p.to_string().parse::<Prefilter>()?, p);
/// // the notch's depth at 10.5 Hz, the low-pass's -3 dB at its cutoff
/// assert!(p.gain(10.5, 1000.0)? < 0.06);
/// assert!((p.gain(60.0, 1000.0)? / Prefilter::ThesisNotch.gain(60.0, 1000.0)? - 0.5f64.sqrt()).abs() < 1e-9);
/// assert!(p.gain(200.0, 1000.0)? < 0.01);
/// assert!("notch+lowpass:600".parse::<Prefilter>()?.sections(1000.0).is_err());
/// # Ok::<(), railfdi_detect::DetectError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Prefilter {
    /// No filter.
    None,
    /// The thesis band-stop (eq 3.24, 10.5 Hz, stop band about 5-20 Hz).
    ThesisNotch,
    /// A second-order band-pass between `low_hz` and `high_hz` (-3 dB),
    /// e.g. 20-60 Hz above the bogie modes.
    BandPass {
        /// Lower edge, Hz.
        low_hz: f64,
        /// Upper edge, Hz.
        high_hz: f64,
    },
    /// The thesis band-stop followed by a fourth-order Butterworth
    /// low-pass at `cutoff_hz` (-3 dB, -24 dB per octave above): the
    /// band the notch passes, without what lies far above the dampers'
    /// band (rail corrugation at 100-500 Hz, wheel and rail resonances).
    NotchLowPass {
        /// The low-pass cutoff, Hz.
        cutoff_hz: f64,
    },
}

impl Prefilter {
    /// Short name: `none`, `notch`, `bandpass`, `notch+lowpass` (without
    /// the edges; the [`Display`](fmt::Display) form has them).
    pub fn name(&self) -> &'static str {
        match self {
            Prefilter::None => "none",
            Prefilter::ThesisNotch => "notch",
            Prefilter::BandPass { .. } => "bandpass",
            Prefilter::NotchLowPass { .. } => "notch+lowpass",
        }
    }

    /// The filter's sections at `sample_rate_hz`, in order (none for
    /// [`Prefilter::None`]). Errors: an edge or cutoff that is not
    /// positive or not below Nyquist.
    pub fn sections(&self, sample_rate_hz: f64) -> Result<Vec<BiquadCoefficients>, DetectError> {
        let designs = match *self {
            Prefilter::None => Vec::new(),
            Prefilter::ThesisNotch => vec![Biquad::thesis_notch(sample_rate_hz)?],
            Prefilter::BandPass { low_hz, high_hz } => vec![Biquad::from_analog(
                &AnalogSection::bandpass(low_hz, high_hz)?,
                sample_rate_hz,
            )?],
            Prefilter::NotchLowPass { cutoff_hz } => {
                let mut d = vec![Biquad::thesis_notch(sample_rate_hz)?];
                d.extend(Biquad::lowpass_cascade(cutoff_hz, 2, sample_rate_hz)?);
                d
            }
        };
        Ok(designs.iter().map(|d| *d.coefficients()).collect())
    }

    /// The gain `|H|` at `frequency_hz` (1 for [`Prefilter::None`]).
    pub fn gain(&self, frequency_hz: f64, sample_rate_hz: f64) -> Result<f64, DetectError> {
        Ok(self
            .sections(sample_rate_hz)?
            .iter()
            .map(|c| c.gain(frequency_hz, sample_rate_hz))
            .product())
    }

    fn build(&self, sample_rate_hz: f64) -> Result<Option<Cascade3>, DetectError> {
        let sections = self.sections(sample_rate_hz)?;
        if sections.is_empty() {
            return Ok(None);
        }
        Ok(Some(Cascade3::new(&sections)?))
    }
}

/// `none`, `notch` or `bandpass:LOW:HIGH` (edges in Hz), as
/// [`FromStr`] reads it.
impl fmt::Display for Prefilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Prefilter::BandPass { low_hz, high_hz } => write!(f, "bandpass:{low_hz}:{high_hz}"),
            Prefilter::NotchLowPass { cutoff_hz } => write!(f, "notch+lowpass:{cutoff_hz}"),
            other => f.write_str(other.name()),
        }
    }
}

impl FromStr for Prefilter {
    type Err = DetectError;

    /// `none`, `notch`, `bandpass:LOW:HIGH` (Hz, 0 < LOW < HIGH) or
    /// `notch+lowpass:CUTOFF` (Hz). Whether the band fits below Nyquist is
    /// checked with the sample rate, when the detector is built.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let unknown = || DetectError::UnknownName {
            what: "prefilter",
            value: s.to_string(),
            expected: "none, notch, bandpass:LOW:HIGH or notch+lowpass:CUTOFF (Hz)",
        };
        match s.trim() {
            "none" => Ok(Prefilter::None),
            "notch" => Ok(Prefilter::ThesisNotch),
            other if other.starts_with("notch+lowpass:") => {
                let cutoff = other["notch+lowpass:".len()..].trim();
                let cutoff_hz = positive("cutoff_hz", cutoff.parse().map_err(|_| unknown())?)?;
                Ok(Prefilter::NotchLowPass { cutoff_hz })
            }
            other => {
                let rest = other.strip_prefix("bandpass:").ok_or_else(unknown)?;
                let (lo, hi) = rest.split_once(':').ok_or_else(unknown)?;
                let low_hz = positive("low_hz", lo.trim().parse().map_err(|_| unknown())?)?;
                let high_hz = positive("high_hz", hi.trim().parse().map_err(|_| unknown())?)?;
                if low_hz >= high_hz {
                    return Err(unknown());
                }
                Ok(Prefilter::BandPass { low_hz, high_hz })
            }
        }
    }
}

/// What every built-in detector needs: sampling, window, bogie geometry,
/// prefilter and the lowest speed it must handle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorConfig {
    /// Sample rate of the frames, Hz (default 1000).
    pub sample_rate_hz: f64,
    /// Running window, s (default 2, as the thesis).
    pub window_s: f64,
    /// Corner positions of the monitored bogie (default: thesis Table 2.1,
    /// `L_bx` = 1.25 m, `L_by` = 0.75 m).
    pub geometry: BogieGeometry,
    /// Prefilter (default here: the thesis notch; the built-in detectors
    /// built with their kind's default take
    /// [`crate::DetectorKind::default_prefilter`]: the notch and a 40 Hz
    /// low-pass for the CCF detectors, none for corner variance and RMS).
    pub prefilter: Prefilter,
    /// Lowest speed accepted, m/s (default 10): sets the longest wheelbase
    /// delay the kernels hold. Slower frames are gaps.
    pub min_speed_mps: f64,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self {
            sample_rate_hz: 1000.0,
            window_s: 2.0,
            geometry: BogieGeometry::THESIS,
            prefilter: Prefilter::ThesisNotch,
            min_speed_mps: 10.0,
        }
    }
}

impl DetectorConfig {
    /// Defaults with the bogie geometry `geometry` (a vehicle's, e.g.
    /// `CheckedParams::bogie_geometry` of the vehicle crate).
    pub fn for_geometry(geometry: BogieGeometry) -> Self {
        Self {
            geometry,
            ..Self::default()
        }
    }

    /// The timing of a detector built with this configuration.
    pub fn timing(&self) -> Timing {
        Timing {
            sample_rate_hz: self.sample_rate_hz,
            window_s: self.window_s,
        }
    }

    /// Window in samples (rounded).
    pub fn window_samples(&self) -> usize {
        (self.window_s * self.sample_rate_hz).round() as usize
    }

    /// Wheelbase delay `2 L_bx f_s / V` in samples at speed `V`.
    pub fn lag_samples(&self, speed_mps: f64) -> f64 {
        2.0 * self.geometry.semi_wheelbase_m() * self.sample_rate_hz / speed_mps
    }

    /// Longest lag (at the minimum speed), whole samples, rounded up.
    pub fn max_lag_samples(&self) -> usize {
        (self.lag_samples(self.min_speed_mps).ceil() as usize).saturating_add(1)
    }

    /// Checks every field: positive rate, window and minimum speed, a
    /// window longer than the longest lag, a prefilter below Nyquist.
    pub fn validate(&self) -> Result<(), DetectError> {
        positive("sample_rate_hz", self.sample_rate_hz)?;
        positive("window_s", self.window_s)?;
        positive("min_speed_mps", self.min_speed_mps)?;
        let window = self.window_samples();
        let lag = self.max_lag_samples();
        if window > MAX_WINDOW_SAMPLES {
            return Err(DetectError::WindowTooLong {
                window_s: self.window_s,
                sample_rate_hz: self.sample_rate_hz,
                max: MAX_WINDOW_SAMPLES,
            });
        }
        if window <= lag {
            return Err(DetectError::WindowShorterThanLag {
                window,
                lag,
                min_speed_mps: self.min_speed_mps,
            });
        }
        self.prefilter.build(self.sample_rate_hz)?;
        Ok(())
    }
}

/// Longest window a detector holds, samples: 10⁷, over two hours at 1 kHz
/// (each channel's window is kept in memory).
pub const MAX_WINDOW_SAMPLES: usize = 10_000_000;

/// Largest acceleration magnitude a frame may carry, m/s² for bounce and
/// rad/s² for pitch and roll: 10⁶, some 10⁵ g, far beyond any
/// accelerometer's range yet small enough that a window's sums of squares
/// stay exact to the last bits of the others. A larger value (a corrupted
/// sample, a unit slip) makes its frame a gap, reported as
/// [`DetectError::OutOfRange`], instead of turning the indicators to NaN.
pub const MAX_ACCELERATION: f64 = 1e6;

/// Time a detector's indicators need after a change before they show only
/// the new state, beyond one window: the notch's ring-down (its slowest
/// pole decays by e⁻⁵ in about 0.1 s at 1 kHz) and the wheelbase lag at the
/// slowest speed the defaults accept (0.25 s at 10 m/s; about 0.05 s at the
/// usual 50 m/s), rounded to 0.2 s.
pub const SETTLE_MARGIN_S: f64 = 0.2;

/// A detector's clock, as it reports it ([`crate::Detector::timing`]):
/// what calibration, isolation and the alarm monitor need to know of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Sample rate of the frames, Hz.
    pub sample_rate_hz: f64,
    /// Length of the running window, s: an indicator row describes the
    /// last `window_s` seconds.
    pub window_s: f64,
}

impl Timing {
    /// Window in samples (rounded).
    pub fn window_samples(&self) -> usize {
        (self.window_s * self.sample_rate_hz).round() as usize
    }

    /// Time after a change (a fault onset, the start of a record) from
    /// which the indicators describe only the new state: the window plus
    /// [`SETTLE_MARGIN_S`].
    pub fn settle_s(&self) -> f64 {
        self.window_s + SETTLE_MARGIN_S
    }

    /// Block length of the extreme-value fit of a calibration: two windows,
    /// so block maxima are nearly independent.
    pub fn block_s(&self) -> f64 {
        2.0 * self.window_s
    }

    /// Checks that rate and window are finite and positive.
    pub fn validate(&self) -> Result<(), DetectError> {
        positive("sample_rate_hz", self.sample_rate_hz)?;
        positive("window_s", self.window_s)?;
        Ok(())
    }
}

/// The input stage of the built-in detectors, public so that a detector
/// defined elsewhere gets the same checks: each frame's accelerations must
/// be finite and its speed finite and at least the configured minimum (a
/// bad frame is an error and a gap, and resets the prefilter), then the
/// prefilter runs on bounce, pitch and roll and the wheelbase delay at the
/// frame's speed is computed. Building it checks the configuration, once.
///
/// ```
/// use railfdi_detect::{DetectorConfig, Frame, InputStage};
/// let mut stage = InputStage::new(DetectorConfig::default())?;
/// let f = Frame { bounce_mps2: 0.1, pitch_radps2: 0.0, roll_radps2: 0.0, speed_mps: 50.0 };
/// let p = stage.prepare(&f)?;
/// assert!((p.lag_samples - 50.0).abs() < 1e-12); // 2 L_bx / V = 2.5 m / 50 m/s at 1 kHz
/// assert!(stage.prepare(&Frame { speed_mps: 2.0, ..f }).is_err());
/// assert_eq!((stage.offered(), stage.rejected()), (2, 1));
/// # Ok::<(), railfdi_detect::DetectError>(())
/// ```
#[derive(Debug, Clone)]
pub struct InputStage {
    config: DetectorConfig,
    filters: Option<Cascade3>,
    offered: u64,
    rejected: u64,
    /// The last frame's speed and its lag: at a constant speed the lag's
    /// division is done once.
    last_lag: (f64, f64),
}

/// A checked, filtered frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prepared {
    /// Bounce, pitch and roll after the prefilter.
    pub bpr: [f64; 3],
    /// Wheelbase delay `2 L_bx f_s / V` at this frame's speed, samples
    /// (fractional).
    pub lag_samples: f64,
}

impl InputStage {
    /// Checks `config` and designs its prefilter.
    pub fn new(config: DetectorConfig) -> Result<Self, DetectError> {
        config.validate()?;
        let filters = config.prefilter.build(config.sample_rate_hz)?;
        Ok(Self {
            config,
            filters,
            offered: 0,
            rejected: 0,
            last_lag: (f64::NAN, f64::NAN),
        })
    }

    /// The (checked) configuration.
    pub fn config(&self) -> &DetectorConfig {
        &self.config
    }

    /// The timing of a detector built on this stage.
    pub fn timing(&self) -> Timing {
        self.config.timing()
    }

    /// Frames offered so far.
    pub fn offered(&self) -> u64 {
        self.offered
    }

    /// Frames rejected so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// What is wrong with frame `index`, if anything: a non-finite or
    /// out-of-range acceleration, or an unusable speed.
    #[inline]
    fn fault_of(&self, frame: &Frame, index: u64) -> Option<DetectError> {
        for (channel, value) in ["bounce", "pitch", "roll"].into_iter().zip(frame.bpr()) {
            if !value.is_finite() {
                return Some(DetectError::NonFinite {
                    index,
                    channel,
                    value,
                });
            }
            if value.abs() > MAX_ACCELERATION {
                return Some(DetectError::OutOfRange {
                    index,
                    channel,
                    value,
                    limit: MAX_ACCELERATION,
                });
            }
        }
        let v = frame.speed_mps;
        if v.is_finite() && v >= self.config.min_speed_mps {
            return None;
        }
        Some(DetectError::Speed {
            index,
            speed_mps: v,
            min_speed_mps: self.config.min_speed_mps,
        })
    }

    /// Checks and filters one frame. On a bad frame returns the error
    /// (naming the frame's index among all offered) and resets the
    /// prefilter; the caller resets its windows, so the frame is a gap.
    #[inline]
    pub fn prepare(&mut self, frame: &Frame) -> Result<Prepared, DetectError> {
        self.offered += 1;
        if let Some(e) = self.fault_of(frame, self.offered - 1) {
            self.rejected += 1;
            self.reset();
            return Err(e);
        }
        Ok(self.filter(frame))
    }

    /// The prefilter and the lag of a frame that passed the checks.
    #[inline(always)]
    fn filter(&mut self, frame: &Frame) -> Prepared {
        filtered(&self.config, &mut self.filters, &mut self.last_lag, frame)
    }

    /// [`prepare`](Self::prepare) over `frames` in order, the results
    /// into `out`, up to the first frame it refuses: returns how many
    /// passed (at most `out.len()`) and the refused frame's error, if one
    /// was. The same results, bit for bit, as frame by frame; on a
    /// processor with AVX2 (chosen at run time) the three channels are
    /// filtered side by side.
    ///
    /// ```
    /// use railfdi_detect::{DetectorConfig, Frame, InputStage};
    /// use railfdi_detect::config::Prepared;
    /// let f = |n: usize| Frame { bounce_mps2: (n as f64).sin(), pitch_radps2: 0.1, roll_radps2: 0.0, speed_mps: 50.0 };
    /// let mut frames: Vec<Frame> = (0..10).map(f).collect();
    /// frames[7].speed_mps = 1.0; // below the minimum speed
    /// let (mut one, mut many) = (InputStage::new(DetectorConfig::default())?, InputStage::new(DetectorConfig::default())?);
    /// let mut out = [Prepared { bpr: [0.0; 3], lag_samples: 0.0 }; 16];
    /// let (passed, refused) = many.prepare_many(&frames, &mut out);
    /// assert_eq!(passed, 7);
    /// assert!(refused.is_some());
    /// for (frame, p) in frames.iter().zip(&out[..passed]) {
    ///     assert_eq!(one.prepare(frame)?, *p);
    /// }
    /// assert_eq!(many.offered(), 8);
    /// # Ok::<(), railfdi_detect::DetectError>(())
    /// ```
    pub fn prepare_many(
        &mut self,
        frames: &[Frame],
        out: &mut [Prepared],
    ) -> (usize, Option<DetectError>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked just above).
            return unsafe { self.prepare_many_avx2(frames, out) };
        }
        self.prepare_many_body(frames, out)
    }

    /// [`prepare_many`](Self::prepare_many) with the prefilter's state in
    /// vectors over the loop: the same operations, lane by lane and
    /// section by section, as [`Cascade3::process`].
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn prepare_many_avx2(
        &mut self,
        frames: &[Frame],
        out: &mut [Prepared],
    ) -> (usize, Option<DetectError>) {
        match self.filters.map(|f| f.len()) {
            Some(1) => self.cascade_avx2::<1>(frames, out),
            Some(2) => self.cascade_avx2::<2>(frames, out),
            Some(3) => self.cascade_avx2::<3>(frames, out),
            _ => self.prepare_many_body(frames, out),
        }
    }

    /// [`prepare_many_avx2`](Self::prepare_many_avx2) for a cascade of
    /// `N` sections (the stage's filter has `N`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn cascade_avx2<const N: usize>(
        &mut self,
        frames: &[Frame],
        out: &mut [Prepared],
    ) -> (usize, Option<DetectError>) {
        use std::arch::x86_64::{
            __m256d, _mm256_add_pd, _mm256_blend_pd, _mm256_loadu_pd, _mm256_mul_pd,
            _mm256_set1_pd, _mm256_setzero_pd, _mm256_storeu_pd, _mm256_sub_pd,
        };
        let Some(mut filters) = self.filters else {
            return self.prepare_many_body(frames, out);
        };
        let sections = filters.sections();
        // per section: b0, b1, b2, a1, a2
        let coef: [[__m256d; 5]; N] = std::array::from_fn(|k| {
            let BiquadCoefficients { b, a } = *sections[k].coefficients();
            [b[0], b[1], b[2], a[1], a[2]].map(|c| _mm256_set1_pd(c))
        });
        // per section: x[n−1], x[n−2], y[n−1], y[n−2]
        let mut state: [[__m256d; 4]; N] = std::array::from_fn(|k| {
            let st = sections[k].state();
            // SAFETY: each an array of four f64
            [0, 1, 2, 3].map(|j| unsafe { _mm256_loadu_pd(st[j].as_ptr()) })
        });
        let mut last_lag = self.last_lag;
        let mut passed = frames.len().min(out.len());
        for (i, (frame, p)) in frames.iter().zip(out.iter_mut()).enumerate() {
            if !self.passes(frame) {
                passed = i;
                break;
            }
            // SAFETY: a `Frame` is four f64 (`repr(C)`), readable as one
            // vector; the speed in the fourth lane is replaced by zero
            let mut x = unsafe {
                _mm256_blend_pd::<0b1000>(
                    _mm256_loadu_pd(std::ptr::from_ref(frame).cast()),
                    _mm256_setzero_pd(),
                )
            };
            for k in 0..N {
                let [b0, b1, b2, a1, a2] = coef[k];
                let [x1, x2, y1, y2] = state[k];
                // `Biquad3::process`'s sum, in its order
                let y = _mm256_sub_pd(
                    _mm256_sub_pd(
                        _mm256_add_pd(
                            _mm256_add_pd(_mm256_mul_pd(b0, x), _mm256_mul_pd(b1, x1)),
                            _mm256_mul_pd(b2, x2),
                        ),
                        _mm256_mul_pd(a2, y2),
                    ),
                    _mm256_mul_pd(a1, y1),
                );
                state[k] = [x, x1, y, y1];
                x = y;
            }
            let mut bpr = [0.0; 4];
            // SAFETY: `bpr` is four writable f64
            unsafe { _mm256_storeu_pd(bpr.as_mut_ptr(), x) };
            *p = Prepared {
                bpr: [bpr[0], bpr[1], bpr[2]],
                lag_samples: lag_at(&self.config, &mut last_lag, frame.speed_mps),
            };
        }
        for (section, vectors) in filters.sections_mut().iter_mut().zip(state) {
            let mut st = [[0.0; 4]; 4];
            for (to, from) in st.iter_mut().zip(vectors) {
                // SAFETY: four writable f64
                unsafe { _mm256_storeu_pd(to.as_mut_ptr(), from) };
            }
            section.set_state(st);
        }
        self.filters = Some(filters);
        self.last_lag = last_lag;
        self.finish_many(frames, out, passed)
    }

    #[inline(always)]
    fn prepare_many_body(
        &mut self,
        frames: &[Frame],
        out: &mut [Prepared],
    ) -> (usize, Option<DetectError>) {
        // the filter's state and the last lag stay in locals over the
        // loop: kept in `self`, they were stored at every frame and the
        // next frame's vector loads waited on those stores
        let mut filters = self.filters;
        let mut last_lag = self.last_lag;
        let mut passed = frames.len().min(out.len());
        for (i, (frame, p)) in frames.iter().zip(out.iter_mut()).enumerate() {
            if !self.passes(frame) {
                passed = i;
                break;
            }
            *p = filtered(&self.config, &mut filters, &mut last_lag, frame);
        }
        self.filters = filters;
        self.last_lag = last_lag;
        self.finish_many(frames, out, passed)
    }

    /// Whether a frame passes the checks: what [`fault_of`](Self::fault_of)
    /// finds nothing wrong with, without naming the fault.
    #[inline(always)]
    fn passes(&self, frame: &Frame) -> bool {
        // (a NaN fails every comparison, an infinity the bound)
        frame.bpr().iter().all(|v| v.abs() <= MAX_ACCELERATION)
            && frame.speed_mps >= self.config.min_speed_mps
            && frame.speed_mps.is_finite()
    }

    /// The end of a block after `passed` frames went through: counts them
    /// and hands the next frame, if the block stopped at one, to
    /// [`prepare`](Self::prepare) for its error.
    #[inline(always)]
    fn finish_many(
        &mut self,
        frames: &[Frame],
        out: &mut [Prepared],
        passed: usize,
    ) -> (usize, Option<DetectError>) {
        self.offered += passed as u64;
        let Some(frame) = frames.get(passed).filter(|_| passed < out.len()) else {
            return (passed, None);
        };
        match self.prepare(frame) {
            Err(e) => (passed, Some(e)),
            // not reached: `prepare` refuses what fails `passes`
            Ok(q) => {
                out[passed] = q;
                (passed + 1, None)
            }
        }
    }

    /// Clears the prefilter's state (the counters are kept).
    pub fn reset(&mut self) {
        if let Some(f) = &mut self.filters {
            f.reset();
        }
    }
}

/// [`InputStage`]'s prefilter and lag of a frame that passed the checks,
/// on the state given (the stage's own, or a copy of it in a loop).
#[inline(always)]
fn filtered(
    config: &DetectorConfig,
    filters: &mut Option<Cascade3>,
    last_lag: &mut (f64, f64),
    frame: &Frame,
) -> Prepared {
    let mut bpr = frame.bpr();
    if let Some(f) = filters {
        bpr = f.process(bpr);
    }
    Prepared {
        bpr,
        lag_samples: lag_at(config, last_lag, frame.speed_mps),
    }
}

/// The wheelbase delay at speed `v`, samples, through the last speed and
/// its lag: at a constant speed the division is done once.
#[inline(always)]
fn lag_at(config: &DetectorConfig, last_lag: &mut (f64, f64), v: f64) -> f64 {
    if v != last_lag.0 {
        *last_lag = (v, config.lag_samples(v));
    }
    last_lag.1
}
