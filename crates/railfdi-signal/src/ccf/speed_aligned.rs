//! [`SpeedAlignedCcf`]: the nine bogie coefficients with a lag that may
//! change at every frame.

use crate::error::SignalError;

use super::{bogie_coefficients, check_window_lag, inverse_roots, BOGIE_PAIRS};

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
    history: Vec<[f64; 3]>,
    mask: usize,
    /// what entered the window, per frame: the sample and its delayed
    /// partner (zero before the first frames)
    entered: Vec<[[f64; 3]; 2]>,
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
            history: vec![[0.0; 3]; slots],
            mask: slots - 1,
            entered: vec![[[0.0; 3]; 2]; window],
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
        self.history[t & m] = frame;
        // the lag is checked non-negative, so truncation is its floor (and
        // no call to `floor`, which baseline x86-64 has no instruction for)
        let whole = lag as usize;
        let frac = lag - whole as f64;
        let a = self.history[t.wrapping_sub(whole) & m];
        let b = self.history[t.wrapping_sub(whole + 1) & m];
        // loops, not `array::map`: the compiler left those out of line
        // (a third of the CCF detector's time)
        let mut d = [0.0; 3];
        for c in 0..3 {
            d[c] = a[c] + frac * (b[c] - a[c]);
        }
        let q = products(frame, d);
        // what leaves the window: the products of the pair that entered
        // `window` frames ago, formed again (the same bits)
        let [h_old, d_old] = std::mem::replace(&mut self.entered[self.pos], [frame, d]);
        let old = products(h_old, d_old);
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

    /// Frames whose coefficients [`push_many`](Self::push_many) forms
    /// together, after their sums.
    pub const BLOCK: usize = 16;

    /// Pushes `frames[i]` with lag `lags[i]` in order and hands each
    /// frame's nine coefficients, once ready, to `each` with the frame's
    /// index: the same values, bit for bit, as [`push`](Self::push) then
    /// [`coefficients`](Self::coefficients) frame by frame. The sums of a
    /// [`BLOCK`](Self::BLOCK) of frames are formed first and the block's
    /// square roots and divisions after them, so those of successive
    /// frames overlap instead of each waiting on the last.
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
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked just above).
            return unsafe { self.push_many_avx2(frames, lags, &mut each) };
        }
        self.push_many_body(frames, lags, &mut each)
    }

    /// [`SpeedAlignedCcf::push_many`] compiled for AVX2 (no fused
    /// multiply-add, so the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn push_many_avx2(
        &mut self,
        frames: &[[f64; 3]],
        lags: &[f64],
        each: &mut impl FnMut(usize, &[f64; 9]),
    ) -> Result<(), SignalError> {
        self.push_many_body(frames, lags, each)
    }

    #[inline(always)]
    fn push_many_body(
        &mut self,
        frames: &[[f64; 3]],
        lags: &[f64],
        each: &mut impl FnMut(usize, &[f64; 9]),
    ) -> Result<(), SignalError> {
        if lags.len() != frames.len() {
            return Err(SignalError::Mismatch {
                what: "frames and their lags",
                left: frames.len(),
                right: lags.len(),
            });
        }
        const B: usize = SpeedAlignedCcf::BLOCK;
        let ready_at = (self.window + self.max_lag) as u64;
        let mut runs = [[0.0; 15]; B];
        let mut sums = self.sums;
        let mut result = Ok(());
        for (c, (chunk, lag_chunk)) in frames.chunks(B).zip(lags.chunks(B)).enumerate() {
            let mut taken = 0;
            let mut refused = None;
            let first = self.frames;
            for (k, (f, l)) in chunk.iter().zip(lag_chunk).enumerate() {
                if let Err(e) = self.take(&mut sums, *f, *l) {
                    refused = Some(e);
                    break;
                }
                runs[k] = sums.run;
                taken = k + 1;
            }
            for (k, run) in runs.iter().enumerate().take(taken) {
                if first + k as u64 + 1 >= ready_at {
                    each(c * B + k, &coefficients_of(run));
                }
            }
            if let Some(e) = refused {
                result = Err(e);
                break;
            }
        }
        self.sums = sums;
        result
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
        self.history.iter_mut().for_each(|h| *h = [0.0; 3]);
        self.entered.iter_mut().for_each(|e| *e = [[0.0; 3]; 2]);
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
fn products(h: [f64; 3], d: [f64; 3]) -> [f64; 15] {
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
