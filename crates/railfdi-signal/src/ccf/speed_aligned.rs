//! [`SpeedAlignedCcf`]: the nine bogie coefficients with a lag that may
//! change at every frame.

use crate::error::SignalError;

use super::{bogie_coefficients, check_window_lag, inverse_roots, BOGIE_PAIRS};

#[cfg(target_arch = "x86_64")]
mod avx2;

/// The loop a block of frames goes through: every one hands on the same
/// values to the last bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BlockPath {
    /// Frame by frame through [`SpeedAlignedCcf::push`].
    Portable,
    /// The sums in AVX2 vectors.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// The AVX2 loop with AVX-512's 32 registers.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl BlockPath {
    /// Every path, the portable one first.
    #[cfg(test)]
    const ALL: &[BlockPath] = &[
        BlockPath::Portable,
        #[cfg(target_arch = "x86_64")]
        BlockPath::Avx2,
        #[cfg(target_arch = "x86_64")]
        BlockPath::Avx512,
    ];

    /// Whether this processor runs the path for a kernel of lags up to
    /// `max_lag` (the vector loops convert lags through `i32`).
    fn runs_here(self, max_lag: usize) -> bool {
        match self {
            BlockPath::Portable => true,
            #[cfg(target_arch = "x86_64")]
            BlockPath::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2") && i32::try_from(max_lag).is_ok()
            }
            #[cfg(target_arch = "x86_64")]
            BlockPath::Avx512 => {
                BlockPath::Avx2.runs_here(max_lag)
                    && std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512vl")
            }
        }
    }

    /// The fastest path this processor runs.
    fn fastest(max_lag: usize) -> Self {
        #[cfg(target_arch = "x86_64")]
        for path in [BlockPath::Avx512, BlockPath::Avx2] {
            if path.runs_here(max_lag) {
                return path;
            }
        }
        BlockPath::Portable
    }
}

/// [`BogieCcf`](super::BogieCcf) with a lag that may change at every frame (the wheelbase
/// delay `T_shift = 2 L_bx / V` follows the speed).
///
/// Each frame pairs the newest sample with the one `L(k)` samples earlier
/// (linear interpolation between samples for a fractional lag): the
/// product of two samples that saw the same point of track at the current
/// speed. Products and the energies of the delayed samples enter the
/// window as they are formed and leave it `window` frames later, so a
/// speed change needs no reset and the coefficient stays bounded by
/// Cauchy-Schwarz. At a constant whole-sample lag the output equals
/// [`BogieCcf`](super::BogieCcf)'s (tested). Same output order, drift protection and input
/// policy.
///
/// ```
/// use railfdi_signal::ccf::SpeedAlignedCcf;
/// let mut ccf = SpeedAlignedCcf::new(500, 120)?;
/// for n in 0..1000 {
///     let t = n as f64 * 1e-3;
///     // the lag drifts from 40 to 60 samples
///     let lag = 40.0 + 20.0 * n as f64 / 1000.0;
///     ccf.push([(31.0 * t).sin(), (47.0 * t).sin(), (77.0 * t).cos()], lag)?;
/// }
/// assert!(ccf.coefficients().unwrap().iter().all(|c| c.abs() <= 1.0 + 1e-12));
/// # Ok::<(), railfdi_signal::SignalError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedAlignedCcf {
    window: usize,
    max_lag: usize,
    /// the last samples, each padded with a zero to four lanes (one
    /// vector load in the AVX2 kernel)
    history: Vec<[f64; 4]>,
    mask: usize,
    /// what entered the window, per frame: the sample and its delayed
    /// partner (zero before the first frames), padded as `history`
    entered: Vec<[[f64; 4]; 2]>,
    pos: usize,
    sums: Sums,
    frames: u64,
    offered: u64,
    rejected: u64,
}

/// The 15 running sums (9 products, 3 energies now, 3 of the delayed
/// samples), their fresh copies and the frames since the last rebase.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sums {
    run: [f64; 15],
    fresh: [f64; 15],
    since_rebase: usize,
}

impl SpeedAlignedCcf {
    /// Window in frames; lags up to `max_lag` samples (below the window).
    pub fn new(window: usize, max_lag: usize) -> Result<Self, SignalError> {
        check_window_lag(window, max_lag)?;
        let slots = (max_lag + 2).next_power_of_two();
        Ok(Self {
            window,
            max_lag,
            history: vec![[0.0; 4]; slots],
            mask: slots - 1,
            entered: vec![[[0.0; 4]; 2]; window],
            pos: 0,
            sums: Sums {
                run: [0.0; 15],
                fresh: [0.0; 15],
                since_rebase: 0,
            },
            frames: 0,
            offered: 0,
            rejected: 0,
        })
    }

    /// Window, frames.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Largest lag accepted, samples.
    pub fn max_lag(&self) -> usize {
        self.max_lag
    }

    /// Frames accepted since the start or the last reset.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Frames offered in all.
    pub fn offered(&self) -> u64 {
        self.offered
    }

    /// Frames rejected (non-finite values or a bad lag) in all.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// `true` once `window + max_lag` frames are in, so every product in
    /// the window pairs real samples.
    pub fn is_ready(&self) -> bool {
        self.frames >= (self.window + self.max_lag) as u64
    }

    /// Adds one frame `[bounce, pitch, roll]` with the current lag in
    /// samples (finite, `0 <= lag <= max_lag`).
    #[inline(always)]
    pub fn push(&mut self, frame: [f64; 3], lag: f64) -> Result<(), SignalError> {
        let mut sums = self.sums;
        let taken = self.take(&mut sums, frame, lag);
        self.sums = sums;
        taken
    }

    /// [`push`](Self::push) with the running sums in `sums` (a copy the
    /// caller keeps, so a block of frames keeps them in registers).
    #[inline(always)]
    fn take(&mut self, sums: &mut Sums, frame: [f64; 3], lag: f64) -> Result<(), SignalError> {
        self.offered += 1;
        if let Some(&value) = frame.iter().find(|v| !v.is_finite()) {
            self.rejected += 1;
            return Err(SignalError::NonFinite {
                index: self.offered - 1,
                value,
            });
        }
        if !(lag.is_finite() && lag >= 0.0 && lag <= self.max_lag as f64) {
            self.rejected += 1;
            return Err(SignalError::NotFinite {
                field: "lag (must be within 0 ..= max_lag)",
                value: lag,
            });
        }
        let t = self.frames as usize;
        let m = self.mask;
        self.history[t & m] = [frame[0], frame[1], frame[2], 0.0];
        // the lag is checked non-negative, so truncation is its floor (and
        // no call to `floor`, which baseline x86-64 has no instruction for)
        let whole = lag as usize;
        let frac = lag - whole as f64;
        let a = self.history[t.wrapping_sub(whole) & m];
        let b = self.history[t.wrapping_sub(whole + 1) & m];
        // loops, not `array::map`: the compiler left those out of line
        // (a third of the CCF detector's time)
        let mut d = [0.0; 4];
        for c in 0..3 {
            d[c] = a[c] + frac * (b[c] - a[c]);
        }
        let h = [frame[0], frame[1], frame[2], 0.0];
        let q = products(&h, &d);
        // what leaves the window: the products of the pair that entered
        // `window` frames ago, formed again (the same bits)
        let [h_old, d_old] = std::mem::replace(&mut self.entered[self.pos], [h, d]);
        let old = products(&h_old, &d_old);
        self.pos = if self.pos + 1 == self.window {
            0
        } else {
            self.pos + 1
        };
        for i in 0..15 {
            sums.run[i] += q[i] - old[i];
            sums.fresh[i] += q[i];
        }
        sums.since_rebase += 1;
        if sums.since_rebase == self.window {
            sums.since_rebase = 0;
            sums.run = sums.fresh;
            sums.fresh = [0.0; 15];
        }
        self.frames += 1;
        Ok(())
    }

    /// Pushes `frames[i]` with lag `lags[i]` in order and hands each
    /// frame's nine coefficients, once ready, to `each` with the frame's
    /// index: the same values, bit for bit, as [`push`](Self::push) then
    /// [`coefficients`](Self::coefficients) frame by frame. On a processor
    /// with AVX2 (chosen at run time) the 15 sums are kept in five vectors
    /// and a frame's terms are formed in them, the same operations lane by
    /// lane as the scalar path.
    ///
    /// Stops at the first frame [`push`](Self::push) refuses (non-finite
    /// value or lag out of range), with its error; the frames before it
    /// are in and handed on. `lags` of another length than `frames` is an
    /// error ([`SignalError::Mismatch`]) before any frame is taken.
    ///
    /// ```
    /// use railfdi_signal::ccf::SpeedAlignedCcf;
    /// let frames: Vec<[f64; 3]> = (0..1000)
    ///     .map(|n| {
    ///         let t = n as f64 * 1e-3;
    ///         [(31.0 * t).sin(), (47.0 * t).sin(), (77.0 * t).cos()]
    ///     })
    ///     .collect();
    /// let lags: Vec<f64> = (0..1000).map(|n| 40.0 + 20.0 * n as f64 / 1000.0).collect();
    /// let (mut one, mut many) = (SpeedAlignedCcf::new(500, 120)?, SpeedAlignedCcf::new(500, 120)?);
    /// let mut by_frame = Vec::new();
    /// for (f, l) in frames.iter().zip(&lags) {
    ///     one.push(*f, *l)?;
    ///     by_frame.extend(one.coefficients());
    /// }
    /// let mut by_block = Vec::new();
    /// many.push_many(&frames, &lags, |_, c| by_block.push(*c))?;
    /// assert_eq!(by_frame, by_block);
    /// # Ok::<(), railfdi_signal::SignalError>(())
    /// ```
    pub fn push_many(
        &mut self,
        frames: &[[f64; 3]],
        lags: &[f64],
        mut each: impl FnMut(usize, &[f64; 9]),
    ) -> Result<(), SignalError> {
        self.push_many_as::<false, true>(frames, lags, &mut |i, _, c| each(i, c))
    }

    /// [`push_many`](Self::push_many) handing on the nine CCF values
    /// ([`values`](Self::values)) instead of the coefficients.
    pub fn push_many_values(
        &mut self,
        frames: &[[f64; 3]],
        lags: &[f64],
        mut each: impl FnMut(usize, &[f64; 9]),
    ) -> Result<(), SignalError> {
        self.push_many_as::<true, false>(frames, lags, &mut |i, v, _| each(i, v))
    }

    /// [`push_many`](Self::push_many) handing on both the nine CCF values
    /// and the nine coefficients of each frame (`each(index, values,
    /// coefficients)`), from one pass over the frames: what
    /// [`push_many_values`](Self::push_many_values) and
    /// [`push_many`](Self::push_many) each give, bit for bit, for the
    /// work of the second alone.
    ///
    /// ```
    /// use railfdi_signal::ccf::SpeedAlignedCcf;
    /// let frames: Vec<[f64; 3]> = (0..800)
    ///     .map(|n| {
    ///         let t = n as f64 * 1e-3;
    ///         [(31.0 * t).sin(), (47.0 * t).sin(), (77.0 * t).cos()]
    ///     })
    ///     .collect();
    /// let lags = vec![12.5; frames.len()];
    /// let mut values = Vec::new();
    /// SpeedAlignedCcf::new(500, 20)?.push_many_values(&frames, &lags, |_, v| values.push(*v))?;
    /// let mut coefficients = Vec::new();
    /// SpeedAlignedCcf::new(500, 20)?.push_many(&frames, &lags, |_, c| coefficients.push(*c))?;
    /// let mut both = (Vec::new(), Vec::new());
    /// SpeedAlignedCcf::new(500, 20)?.push_many_both(&frames, &lags, |_, v, c| {
    ///     both.0.push(*v);
    ///     both.1.push(*c);
    /// })?;
    /// assert_eq!(both, (values, coefficients));
    /// # Ok::<(), railfdi_signal::SignalError>(())
    /// ```
    pub fn push_many_both(
        &mut self,
        frames: &[[f64; 3]],
        lags: &[f64],
        mut each: impl FnMut(usize, &[f64; 9], &[f64; 9]),
    ) -> Result<(), SignalError> {
        self.push_many_as::<true, true>(frames, lags, &mut each)
    }

    /// The block paths: each ready frame's values (if `VALUES`, zeros
    /// otherwise) and coefficients (if `COEFFICIENTS`) to `each`.
    fn push_many_as<const VALUES: bool, const COEFFICIENTS: bool>(
        &mut self,
        frames: &[[f64; 3]],
        lags: &[f64],
        each: &mut impl FnMut(usize, &[f64; 9], &[f64; 9]),
    ) -> Result<(), SignalError> {
        if lags.len() != frames.len() {
            return Err(SignalError::Mismatch {
                what: "frames and their lags",
                left: frames.len(),
                right: lags.len(),
            });
        }
        let path = BlockPath::fastest(self.max_lag);
        self.push_many_through::<VALUES, COEFFICIENTS>(path, frames, lags, each)
    }

    /// [`push_many_as`](Self::push_many_as) through `path`, one this
    /// processor runs ([`BlockPath::fastest`] or one it accepts).
    fn push_many_through<const VALUES: bool, const COEFFICIENTS: bool>(
        &mut self,
        path: BlockPath,
        frames: &[[f64; 3]],
        lags: &[f64],
        each: &mut impl FnMut(usize, &[f64; 9], &[f64; 9]),
    ) -> Result<(), SignalError> {
        debug_assert!(path.runs_here(self.max_lag));
        match path {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the processor has AVX-512F and VL (`runs_here`).
            BlockPath::Avx512 => unsafe {
                avx2::push_many_avx512::<VALUES, COEFFICIENTS>(self, frames, lags, each)
            },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the processor has AVX2 (`runs_here`).
            BlockPath::Avx2 => unsafe {
                avx2::push_many::<VALUES, COEFFICIENTS>(self, frames, lags, each)
            },
            _ => self.push_many_scalar::<VALUES, COEFFICIENTS>(frames, lags, each),
        }
    }

    /// The portable path of [`push_many`](Self::push_many): frame by
    /// frame through [`push`](Self::push).
    fn push_many_scalar<const VALUES: bool, const COEFFICIENTS: bool>(
        &mut self,
        frames: &[[f64; 3]],
        lags: &[f64],
        each: &mut impl FnMut(usize, &[f64; 9], &[f64; 9]),
    ) -> Result<(), SignalError> {
        for (i, (f, l)) in frames.iter().zip(lags).enumerate() {
            self.push(*f, *l)?;
            if self.is_ready() {
                let none = || Some([0.0; 9]);
                let values = if VALUES { self.values() } else { none() };
                let coefficients = if COEFFICIENTS {
                    self.coefficients()
                } else {
                    none()
                };
                if let (Some(v), Some(c)) = (values, coefficients) {
                    each(i, &v, &c);
                }
            }
        }
        Ok(())
    }

    /// The nine CCF values, once ready.
    pub fn values(&self) -> Option<[f64; 9]> {
        if !self.is_ready() {
            return None;
        }
        let mut v = [0.0; 9];
        v.copy_from_slice(&self.sums.run[..9]);
        Some(v)
    }

    /// The nine coefficients, once ready (NaN for a silent channel).
    #[inline]
    pub fn coefficients(&self) -> Option<[f64; 9]> {
        if !self.is_ready() {
            return None;
        }
        Some(coefficients_of(&self.sums.run))
    }

    /// Forgets every frame (counts of offered and rejected frames kept).
    pub fn reset(&mut self) {
        self.history.iter_mut().for_each(|h| *h = [0.0; 4]);
        self.entered.iter_mut().for_each(|e| *e = [[0.0; 4]; 2]);
        self.pos = 0;
        self.sums = Sums {
            run: [0.0; 15],
            fresh: [0.0; 15],
            since_rebase: 0,
        };
        self.frames = 0;
    }
}

/// The 15 sums' terms of sample `h` and its delayed partner `d`: the nine
/// products (pairs at lags −, 0, +), then the energies of `h` and of `d`.
#[inline(always)]
fn products(h: &[f64; 4], d: &[f64; 4]) -> [f64; 15] {
    let mut q = [0.0; 15];
    for (p, (x, y)) in BOGIE_PAIRS.into_iter().enumerate() {
        q[3 * p] = d[x] * h[y];
        q[3 * p + 1] = h[x] * h[y];
        q[3 * p + 2] = h[x] * d[y];
    }
    for c in 0..3 {
        q[9 + c] = h[c] * h[c];
        q[12 + c] = d[c] * d[c];
    }
    q
}

/// The nine coefficients of the 15 running sums.
#[inline(always)]
fn coefficients_of(run: &[f64; 15]) -> [f64; 9] {
    let e = &run[9..15];
    let inv = inverse_roots([e[0], e[1], e[2], e[3], e[4], e[5]]);
    let i0 = [inv[0], inv[1], inv[2]];
    let il = [inv[3], inv[4], inv[5]];
    bogie_coefficients(run, i0, il)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What one path of `push_many` did on a fresh kernel: its result,
    /// the outputs handed on and the kernel's counts after it.
    type Pass = (String, Vec<(usize, [f64; 18])>, (u64, u64, u64));

    fn pass<const VALUES: bool, const COEFFICIENTS: bool>(
        path: BlockPath,
        frames: &[[f64; 3]],
        lags: &[f64],
    ) -> Pass {
        let mut k = SpeedAlignedCcf::new(300, 20).expect("valid");
        let mut out = Vec::new();
        // both halves kept: the one not asked for must be zeros
        let mut keep = |i: usize, v: &[f64; 9], c: &[f64; 9]| {
            let mut row = [0.0; 18];
            row[..9].copy_from_slice(v);
            row[9..].copy_from_slice(c);
            out.push((i, row))
        };
        let r = k.push_many_through::<VALUES, COEFFICIENTS>(path, frames, lags, &mut keep);
        (
            format!("{r:?}"),
            out,
            (k.frames(), k.offered(), k.rejected()),
        )
    }

    /// Every path this processor runs hands on what the portable one
    /// (what a processor without AVX2 runs) does, and stops at the same
    /// refusal: a NaN or an infinity in each channel, a lag above the
    /// largest, a negative one, a NaN.
    #[test]
    fn every_block_path_equals_the_portable_one() {
        let n = 700;
        let frames: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                [(31.0 * t).sin(), (47.0 * t).cos(), (77.0 * t).sin() + 0.1]
            })
            .collect();
        let lags: Vec<f64> = (0..n)
            .map(|k| 10.0 + 9.5 * (k as f64 * 0.01).sin())
            .collect();
        let mut refusals = Vec::new();
        for (what, value) in [("NonFinite", f64::NAN), ("NonFinite", f64::NEG_INFINITY)] {
            for channel in 0..3 {
                let mut f = frames.clone();
                f[650][channel] = value;
                refusals.push((what, f, lags.clone()));
            }
        }
        for lag in [20.5, -0.5, f64::NAN] {
            let mut l = lags.clone();
            l[650] = lag;
            refusals.push(("lag (must", frames.clone(), l));
        }
        let paths = BlockPath::ALL.iter().filter(|p| p.runs_here(20));
        for (&path, (what, frames, lags)) in
            paths.flat_map(|p| refusals.iter().map(move |r| (p, r)))
        {
            let coefficients = pass::<false, true>(BlockPath::Portable, frames, lags);
            assert_eq!(
                coefficients,
                pass::<false, true>(path, frames, lags),
                "{path:?}"
            );
            let values = pass::<true, false>(BlockPath::Portable, frames, lags);
            assert_eq!(values, pass::<true, false>(path, frames, lags), "{path:?}");
            let both = pass::<true, true>(BlockPath::Portable, frames, lags);
            assert_eq!(both, pass::<true, true>(path, frames, lags), "{path:?}");
            assert!(coefficients.0.contains(what), "{}", coefficients.0);
            check_halves(&both, &values, &coefficients);
        }
    }

    /// `both`'s rows are the two single passes' halves; what a single pass
    /// was not asked for is zeros. Ready from frame 319 (window + max
    /// lag), refused at 650.
    fn check_halves(both: &Pass, values: &Pass, coefficients: &Pass) {
        // both halves are the two single passes' halves
        for (((i, b), (iv, v)), (ic, c)) in both.1.iter().zip(&values.1).zip(&coefficients.1) {
            assert_eq!((i, &b[..9], &b[9..]), (iv, &v[..9], &c[9..]));
            assert_eq!(i, ic);
            assert!(v[9..].iter().chain(&c[..9]).all(|x| *x == 0.0));
        }
        assert_eq!(both.1.len(), values.1.len());
        assert_eq!(coefficients.1.len(), 650 - 319);
        assert_eq!(coefficients.2, (650, 651, 1));
    }
}
