//! [`BogieCcf`]: the thesis's nine coefficients of one bogie at a fixed lag.

use crate::error::SignalError;

use super::{bogie_coefficients, check_window_lag, inverse_roots, BOGIE_PAIRS};

#[cfg(target_arch = "x86_64")]
mod avx2;

/// The thesis's nine running coefficients of one bogie, as a fixed-size
/// kernel: channels bounce, pitch, roll; pairs BP, BR, PR; lags `−L, 0, +L`
/// (`L = T_shift` in samples). Same definitions, drift protection and
/// input policy as [`SlidingCcf`](super::SlidingCcf), whose general loops it unrolls (it is
/// about 3x faster, `cargo bench --bench signal`).
///
/// Output order, as thesis Tables 4.1/4.2: `BP(−T), BP(0), BP(+T), BR(−T),
/// BR(0), BR(+T), PR(−T), PR(0), PR(+T)`.
///
/// ```
/// use railfdi_signal::ccf::BogieCcf;
/// let mut ccf = BogieCcf::new(2000, 50)?;
/// for n in 0..2100 {
///     let t = n as f64 * 1e-3;
///     ccf.push([(31.0 * t).sin(), (31.0 * t).sin(), (77.0 * t).cos()])?;
/// }
/// let c = ccf.coefficients().unwrap();
/// assert!((c[1] - 1.0).abs() < 1e-12); // bounce = pitch: C_BP(0) = 1
/// # Ok::<(), railfdi_signal::SignalError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BogieCcf {
    window: usize,
    lag: usize,
    /// the last samples, each padded with a zero to four lanes (one
    /// vector load in the AVX2 kernel)
    history: Vec<[f64; 4]>,
    mask: usize,
    run: [f64; 9],
    fresh: [f64; 9],
    e_run: [f64; 3],
    e_fresh: [f64; 3],
    /// `1 / sqrt` of the three energies after each frame (the fourth lane
    /// unused)
    inv_ring: Vec<[f64; 4]>,
    inv_mask: usize,
    frames: u64,
    offered: u64,
    rejected: u64,
    since_rebase: usize,
}

impl BogieCcf {
    /// Window and lag `L` in samples; the window must exceed `L`.
    pub fn new(window: usize, lag: usize) -> Result<Self, SignalError> {
        check_window_lag(window, lag)?;
        let slots = (window + lag + 1).next_power_of_two();
        let inv_slots = (lag + 1).next_power_of_two();
        Ok(Self {
            window,
            lag,
            history: vec![[0.0; 4]; slots],
            mask: slots - 1,
            run: [0.0; 9],
            fresh: [0.0; 9],
            e_run: [0.0; 3],
            e_fresh: [0.0; 3],
            inv_ring: vec![[f64::NAN; 4]; inv_slots],
            inv_mask: inv_slots - 1,
            frames: 0,
            offered: 0,
            rejected: 0,
            since_rebase: 0,
        })
    }

    /// Window, samples.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Lag `L`, samples.
    pub fn lag(&self) -> usize {
        self.lag
    }

    /// Frames accepted since the start or the last reset.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Frames offered in all.
    pub fn offered(&self) -> u64 {
        self.offered
    }

    /// Frames rejected (non-finite) in all.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// `true` once `window + L` frames are in.
    pub fn is_ready(&self) -> bool {
        self.frames >= (self.window + self.lag) as u64
    }

    /// Adds one frame `[bounce, pitch, roll]`.
    #[inline]
    pub fn push(&mut self, frame: [f64; 3]) -> Result<(), SignalError> {
        self.offered += 1;
        if let Some(&value) = frame.iter().find(|v| !v.is_finite()) {
            self.rejected += 1;
            return Err(SignalError::NonFinite {
                index: self.offered - 1,
                value,
            });
        }
        let t = self.frames as usize;
        let m = self.mask;
        let (n, l) = (self.window, self.lag);
        let h0 = [frame[0], frame[1], frame[2], 0.0];
        // write first: with L = 0 the lagged sample is this frame
        self.history[t & m] = h0;
        let hl = self.history[t.wrapping_sub(l) & m];
        let hn = self.history[t.wrapping_sub(n) & m];
        let hln = self.history[t.wrapping_sub(l + n) & m];
        for (p, (x, y)) in BOGIE_PAIRS.into_iter().enumerate() {
            let new = [hl[x] * h0[y], h0[x] * h0[y], h0[x] * hl[y]];
            let old = [hln[x] * hn[y], hn[x] * hn[y], hn[x] * hln[y]];
            for j in 0..3 {
                self.run[3 * p + j] += new[j] - old[j];
                self.fresh[3 * p + j] += new[j];
            }
        }
        for ch in 0..3 {
            let (v, o) = (h0[ch] * h0[ch], hn[ch] * hn[ch]);
            self.e_run[ch] += v - o;
            self.e_fresh[ch] += v;
        }
        self.since_rebase += 1;
        if self.since_rebase == n {
            self.since_rebase = 0;
            self.run = self.fresh;
            self.fresh = [0.0; 9];
            self.e_run = self.e_fresh;
            self.e_fresh = [0.0; 3];
        }
        let e = self.e_run;
        let inv = inverse_roots([e[0], e[1], e[2], 0.0]);
        self.inv_ring[t & self.inv_mask] = inv;
        self.frames += 1;
        Ok(())
    }

    /// Pushes `frames` in order and hands each frame's nine coefficients,
    /// once ready, to `each` with the frame's index: the same values, bit
    /// for bit, as [`push`](Self::push) then
    /// [`coefficients`](Self::coefficients) frame by frame. On a processor
    /// with AVX2 (chosen at run time) the 12 sums are kept in four vectors
    /// and a frame's terms and inverse roots are formed in them.
    ///
    /// Stops at the first non-finite frame, with the error
    /// [`push`](Self::push) gives; the frames before it are in and handed
    /// on.
    ///
    /// ```
    /// use railfdi_signal::ccf::BogieCcf;
    /// let frames: Vec<[f64; 3]> = (0..3000)
    ///     .map(|n| {
    ///         let t = n as f64 * 1e-3;
    ///         [(31.0 * t).sin(), (47.0 * t).sin(), (77.0 * t).cos()]
    ///     })
    ///     .collect();
    /// let (mut one, mut many) = (BogieCcf::new(2000, 50)?, BogieCcf::new(2000, 50)?);
    /// let mut by_frame = Vec::new();
    /// for f in &frames {
    ///     one.push(*f)?;
    ///     by_frame.extend(one.coefficients());
    /// }
    /// let mut by_block = Vec::new();
    /// many.push_many(&frames, |_, c| by_block.push(*c))?;
    /// assert_eq!(by_frame, by_block);
    /// # Ok::<(), railfdi_signal::SignalError>(())
    /// ```
    pub fn push_many(
        &mut self,
        frames: &[[f64; 3]],
        mut each: impl FnMut(usize, &[f64; 9]),
    ) -> Result<(), SignalError> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked just above).
            return unsafe { avx2::push_many(self, frames, &mut each) };
        }
        self.push_many_scalar(frames, &mut each)
    }

    /// The portable path of [`push_many`](Self::push_many): frame by
    /// frame through [`push`](Self::push).
    fn push_many_scalar(
        &mut self,
        frames: &[[f64; 3]],
        each: &mut impl FnMut(usize, &[f64; 9]),
    ) -> Result<(), SignalError> {
        for (i, f) in frames.iter().enumerate() {
            self.push(*f)?;
            if let Some(c) = self.coefficients() {
                each(i, &c);
            }
        }
        Ok(())
    }

    /// The nine CCF values `R(m)`, once ready.
    pub fn values(&self) -> Option<[f64; 9]> {
        self.is_ready().then_some(self.run)
    }

    /// The nine coefficients, once ready (NaN for a silent channel).
    #[inline]
    pub fn coefficients(&self) -> Option<[f64; 9]> {
        if !self.is_ready() {
            return None;
        }
        let t = (self.frames as usize).wrapping_sub(1);
        let i0 = self.inv_ring[t & self.inv_mask];
        let il = self.inv_ring[t.wrapping_sub(self.lag) & self.inv_mask];
        Some(bogie_coefficients(
            &self.run,
            [i0[0], i0[1], i0[2]],
            [il[0], il[1], il[2]],
        ))
    }

    /// Forgets every frame (counts of offered and rejected frames kept).
    pub fn reset(&mut self) {
        self.history.iter_mut().for_each(|h| *h = [0.0; 4]);
        self.inv_ring.iter_mut().for_each(|h| *h = [f64::NAN; 4]);
        self.run = [0.0; 9];
        self.fresh = [0.0; 9];
        self.e_run = [0.0; 3];
        self.e_fresh = [0.0; 3];
        self.frames = 0;
        self.since_rebase = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frame by frame through `push`, the portable block path and the one
    /// chosen here (AVX2 where the processor has it) give the same bits,
    /// at lag 0 (the lagged sample is the frame itself) and others, and
    /// stop at the same refusal.
    #[test]
    fn block_paths_are_push_frame_by_frame() {
        let n = 900;
        let mut frames: Vec<[f64; 3]> = (0..n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                [(31.0 * t).sin(), (47.0 * t).cos(), (77.0 * t).sin() + 0.1]
            })
            .collect();
        frames[800][2] = f64::NAN;
        for lag in [0, 1, 7] {
            let mut one = BogieCcf::new(200, lag).expect("valid");
            let mut want = Vec::new();
            for (i, f) in frames[..800].iter().enumerate() {
                one.push(*f).expect("finite");
                if let Some(c) = one.coefficients() {
                    want.push((i, c.map(f64::to_bits)));
                }
            }
            for portable in [true, false] {
                let mut k = BogieCcf::new(200, lag).expect("valid");
                let mut got = Vec::new();
                let mut keep = |i: usize, c: &[f64; 9]| got.push((i, c.map(f64::to_bits)));
                let r = if portable {
                    k.push_many_scalar(&frames, &mut keep)
                } else {
                    k.push_many(&frames, &mut keep)
                };
                assert!(matches!(r, Err(SignalError::NonFinite { index: 800, .. })));
                assert_eq!(got, want, "lag {lag}, portable {portable}");
                assert_eq!((k.frames(), k.offered(), k.rejected()), (800, 801, 1));
            }
        }
    }
}
