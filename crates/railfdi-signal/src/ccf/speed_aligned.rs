//! [`SpeedAlignedCcf`]: the nine bogie coefficients with a lag that may
//! change at every frame.

use crate::error::SignalError;

use super::{bogie_coefficients, check_window_lag, BOGIE_PAIRS};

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
    /// what entered the window, per frame: 9 products, 3 energies now,
    /// 3 energies of the delayed samples
    entered: Vec<[f64; 15]>,
    pos: usize,
    run: [f64; 15],
    fresh: [f64; 15],
    frames: u64,
    offered: u64,
    rejected: u64,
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
            entered: vec![[0.0; 15]; window],
            pos: 0,
            run: [0.0; 15],
            fresh: [0.0; 15],
            frames: 0,
            offered: 0,
            rejected: 0,
            since_rebase: 0,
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
    #[inline]
    pub fn push(&mut self, frame: [f64; 3], lag: f64) -> Result<(), SignalError> {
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
        let whole = lag.floor();
        let frac = lag - whole;
        let a = self.history[t.wrapping_sub(whole as usize) & m];
        let b = self.history[t.wrapping_sub(whole as usize + 1) & m];
        // loops, not `array::map`: the compiler left those out of line
        // (a third of the CCF detector's time)
        let mut d = [0.0; 3];
        for c in 0..3 {
            d[c] = a[c] + frac * (b[c] - a[c]);
        }
        let h = frame;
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
        let old = std::mem::replace(&mut self.entered[self.pos], q);
        self.pos = if self.pos + 1 == self.window {
            0
        } else {
            self.pos + 1
        };
        for i in 0..15 {
            self.run[i] += q[i] - old[i];
            self.fresh[i] += q[i];
        }
        self.since_rebase += 1;
        if self.since_rebase == self.window {
            self.since_rebase = 0;
            self.run = self.fresh;
            self.fresh = [0.0; 15];
        }
        self.frames += 1;
        Ok(())
    }

    /// The nine CCF values, once ready.
    pub fn values(&self) -> Option<[f64; 9]> {
        if !self.is_ready() {
            return None;
        }
        let mut v = [0.0; 9];
        v.copy_from_slice(&self.run[..9]);
        Some(v)
    }

    /// The nine coefficients, once ready (NaN for a silent channel).
    #[inline]
    pub fn coefficients(&self) -> Option<[f64; 9]> {
        if !self.is_ready() {
            return None;
        }
        // the six roots and divisions side by side, so they vectorise
        // (the same values as `inv_sqrt` one at a time)
        let mut inv = [0.0; 6];
        for (i, e) in inv.iter_mut().zip(&self.run[9..15]) {
            *i = 1.0 / e.sqrt();
        }
        for (i, e) in inv.iter_mut().zip(&self.run[9..15]) {
            // zero, negative or NaN energy: a silent channel
            if e.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                *i = f64::NAN;
            }
        }
        let i0 = [inv[0], inv[1], inv[2]];
        let il = [inv[3], inv[4], inv[5]];
        Some(bogie_coefficients(&self.run, i0, il))
    }

    /// Forgets every frame (counts of offered and rejected frames kept).
    pub fn reset(&mut self) {
        self.history.iter_mut().for_each(|h| *h = [0.0; 3]);
        self.entered.iter_mut().for_each(|e| *e = [0.0; 15]);
        self.pos = 0;
        self.run = [0.0; 15];
        self.fresh = [0.0; 15];
        self.frames = 0;
        self.since_rebase = 0;
    }
}
