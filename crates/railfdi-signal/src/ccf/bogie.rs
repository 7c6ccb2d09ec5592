//! [`BogieCcf`]: the thesis's nine coefficients of one bogie at a fixed lag.

use crate::error::SignalError;

use super::{bogie_coefficients, check_window_lag, inverse_roots, BOGIE_PAIRS};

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
    history: Vec<[f64; 3]>,
    mask: usize,
    run: [f64; 9],
    fresh: [f64; 9],
    e_run: [f64; 3],
    e_fresh: [f64; 3],
    inv_ring: Vec<[f64; 3]>,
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
            history: vec![[0.0; 3]; slots],
            mask: slots - 1,
            run: [0.0; 9],
            fresh: [0.0; 9],
            e_run: [0.0; 3],
            e_fresh: [0.0; 3],
            inv_ring: vec![[f64::NAN; 3]; inv_slots],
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
        let h0 = frame;
        // write first: with L = 0 the lagged sample is this frame
        self.history[t & m] = frame;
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
        let inv = inverse_roots([e[0], e[1], e[2], 1.0]);
        self.inv_ring[t & self.inv_mask] = [inv[0], inv[1], inv[2]];
        self.frames += 1;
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
        Some(bogie_coefficients(&self.run, i0, il))
    }

    /// Forgets every frame (counts of offered and rejected frames kept).
    pub fn reset(&mut self) {
        self.history.iter_mut().for_each(|h| *h = [0.0; 3]);
        self.inv_ring.iter_mut().for_each(|h| *h = [f64::NAN; 3]);
        self.run = [0.0; 9];
        self.fresh = [0.0; 9];
        self.e_run = [0.0; 3];
        self.e_fresh = [0.0; 3];
        self.frames = 0;
        self.since_rebase = 0;
    }
}
