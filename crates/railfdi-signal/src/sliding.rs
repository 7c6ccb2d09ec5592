//! Sliding-window mean, variance and RMS (thesis eq 5.16-5.19) with O(1)
//! work per sample and no drift.
//!
//! Drift protection: beside each running sum (add the new value, subtract
//! the one leaving) a fresh sum accumulates from zero the values that
//! arrive; after `window` samples the fresh sum covers exactly the current
//! window and replaces the running one. Rounding can therefore never build
//! up over more than two windows, whatever the length of the record, and
//! no sample ever costs more than O(1) (no periodic O(window) recompute).
//! The variance is accumulated about a shift (the window mean at the last
//! replacement), so a large constant offset does not cancel catastrophically.
//!
//! Non-finite samples are rejected with [`SignalError::NonFinite`] and do
//! not touch the state; they are counted in [`SlidingMoments::rejected`].
//!
//! ```
//! use railfdi_signal::sliding::SlidingMoments;
//! let mut m = SlidingMoments::new(4)?;
//! for x in [1.0, 2.0, 3.0, 4.0, 5.0] {
//!     m.push(x)?;
//! }
//! // window holds 2, 3, 4, 5
//! assert_eq!(m.mean(), Some(3.5));
//! assert!((m.variance().unwrap() - 1.25).abs() < 1e-15);
//! # Ok::<(), railfdi_signal::SignalError>(())
//! ```

use crate::error::SignalError;

/// Running and fresh partial sums of one quantity over a window.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct RebasedSum {
    pub(crate) running: f64,
    pub(crate) fresh: f64,
}

impl RebasedSum {
    #[inline]
    pub(crate) fn step(&mut self, new: f64, old: f64) {
        self.running += new - old;
        self.fresh += new;
    }

    #[inline]
    pub(crate) fn rebase(&mut self) {
        self.running = self.fresh;
        self.fresh = 0.0;
    }
}

/// Mean, variance (population, `/ n` as eq 5.16) and RMS over the last
/// `window` samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SlidingMoments {
    window: usize,
    buf: Vec<f64>,
    pos: usize,
    filled: usize,
    since_rebase: usize,
    shift: f64,
    s1: RebasedSum,
    s2: RebasedSum,
    accepted: u64,
    rejected: u64,
}

impl SlidingMoments {
    /// A window of `window` samples (at least 2).
    pub fn new(window: usize) -> Result<Self, SignalError> {
        if window < 2 {
            return Err(SignalError::Length {
                field: "window",
                value: window,
                reason: "a variance needs at least 2 samples",
            });
        }
        Ok(Self {
            window,
            buf: vec![0.0; window],
            pos: 0,
            filled: 0,
            since_rebase: 0,
            shift: 0.0,
            s1: RebasedSum::default(),
            s2: RebasedSum::default(),
            accepted: 0,
            rejected: 0,
        })
    }

    /// Window length, samples.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Adds one sample (removing the oldest once the window is full).
    #[inline]
    pub fn push(&mut self, x: f64) -> Result<(), SignalError> {
        if !x.is_finite() {
            self.rejected += 1;
            return Err(SignalError::NonFinite {
                index: self.accepted + self.rejected - 1,
                value: x,
            });
        }
        let old = self.buf[self.pos];
        self.buf[self.pos] = x;
        self.pos = if self.pos + 1 == self.window {
            0
        } else {
            self.pos + 1
        };
        if self.filled == 0 {
            // the first sample is the shift: the first window's sums are
            // of deviations from it, not of raw values (whose squares lose
            // eps·x² to cancellation far from zero)
            self.shift = x;
        }
        let d_new = x - self.shift;
        let (o1, o2) = if self.filled == self.window {
            let d = old - self.shift;
            (d, d * d)
        } else {
            self.filled += 1;
            (0.0, 0.0)
        };
        self.s1.step(d_new, o1);
        self.s2.step(d_new * d_new, o2);
        self.accepted += 1;
        self.since_rebase += 1;
        if self.since_rebase == self.window {
            self.rebase();
        }
        Ok(())
    }

    fn rebase(&mut self) {
        self.since_rebase = 0;
        self.s1.rebase();
        self.s2.rebase();
        // move the shift to the window mean: Σ(x−K')² = Σ(x−K)² − (Σ(x−K))²/n
        let n = self.window as f64;
        let d = self.s1.running / n;
        self.shift += d;
        self.s2.running -= self.s1.running * d;
        self.s1.running = 0.0;
    }

    /// `true` once `window` samples are in.
    pub fn is_full(&self) -> bool {
        self.filled == self.window
    }

    /// Samples accepted so far.
    pub fn accepted(&self) -> u64 {
        self.accepted
    }

    /// Non-finite samples rejected so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Window mean, once full.
    pub fn mean(&self) -> Option<f64> {
        self.is_full()
            .then(|| self.shift + self.s1.running / self.window as f64)
    }

    /// Window variance `Σ (x − x̄)² / n`, once full.
    pub fn variance(&self) -> Option<f64> {
        self.is_full().then(|| {
            let n = self.window as f64;
            let s1 = self.s1.running;
            (self.s2.running - s1 * s1 / n).max(0.0) / n
        })
    }

    /// Window RMS `sqrt(Σ x² / n)`, once full.
    pub fn rms(&self) -> Option<f64> {
        self.is_full().then(|| {
            let n = self.window as f64;
            let (s1, s2, k) = (self.s1.running, self.s2.running, self.shift);
            ((s2 + 2.0 * k * s1 + n * k * k).max(0.0) / n).sqrt()
        })
    }

    /// Empties the window (counts are kept).
    pub fn reset(&mut self) {
        self.buf.iter_mut().for_each(|v| *v = 0.0);
        self.pos = 0;
        self.filled = 0;
        self.since_rebase = 0;
        self.shift = 0.0;
        self.s1 = RebasedSum::default();
        self.s2 = RebasedSum::default();
    }

    /// The samples now in the window, oldest first (for exact checks).
    pub fn window_samples(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.filled);
        if self.filled == self.window {
            v.extend_from_slice(&self.buf[self.pos..]);
            v.extend_from_slice(&self.buf[..self.pos]);
        } else {
            v.extend_from_slice(&self.buf[..self.filled]);
        }
        v
    }
}

/// Four [`SlidingMoments`] in lockstep (the four corners of a bogie): one
/// window, the samples of a frame side by side in four lanes, so that a
/// frame's four updates are formed together. Lane by lane the same
/// operations as [`SlidingMoments`], so the same bits (tested); a frame
/// with a non-finite value is refused whole.
///
/// ```
/// use railfdi_signal::sliding::{SlidingMoments, SlidingMoments4};
/// let mut four = SlidingMoments4::new(50)?;
/// let mut each = [(); 4].map(|_| SlidingMoments::new(50).unwrap());
/// for n in 0..200 {
///     let x = [n as f64, (n as f64).sin(), 1e6 + (n % 7) as f64, -0.5];
///     four.push(x)?;
///     for (m, v) in each.iter_mut().zip(x) {
///         m.push(v)?;
///     }
/// }
/// let v = four.variance().unwrap();
/// for c in 0..4 {
///     assert_eq!(v[c], each[c].variance().unwrap());
///     assert_eq!(four.rms().unwrap()[c], each[c].rms().unwrap());
/// }
/// # Ok::<(), railfdi_signal::SignalError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SlidingMoments4 {
    window: usize,
    buf: Vec<[f64; 4]>,
    pos: usize,
    filled: usize,
    since_rebase: usize,
    shift: [f64; 4],
    s1_running: [f64; 4],
    s1_fresh: [f64; 4],
    s2_running: [f64; 4],
    s2_fresh: [f64; 4],
    accepted: u64,
    rejected: u64,
}

impl SlidingMoments4 {
    /// A window of `window` samples (at least 2).
    pub fn new(window: usize) -> Result<Self, SignalError> {
        SlidingMoments::new(window)?;
        Ok(Self {
            window,
            buf: vec![[0.0; 4]; window],
            pos: 0,
            filled: 0,
            since_rebase: 0,
            shift: [0.0; 4],
            s1_running: [0.0; 4],
            s1_fresh: [0.0; 4],
            s2_running: [0.0; 4],
            s2_fresh: [0.0; 4],
            accepted: 0,
            rejected: 0,
        })
    }

    /// Window length, samples.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Adds one frame of four samples (removing the oldest once the
    /// window is full); refuses it whole if a value is not finite.
    #[inline(always)]
    pub fn push(&mut self, x: [f64; 4]) -> Result<(), SignalError> {
        if let Some(&value) = x.iter().find(|v| !v.is_finite()) {
            self.rejected += 1;
            return Err(SignalError::NonFinite {
                index: self.accepted + self.rejected - 1,
                value,
            });
        }
        let old = std::mem::replace(&mut self.buf[self.pos], x);
        self.pos = if self.pos + 1 == self.window {
            0
        } else {
            self.pos + 1
        };
        if self.filled == 0 {
            self.shift = x;
        }
        let full = self.filled == self.window;
        if !full {
            self.filled += 1;
        }
        // lane by lane as `SlidingMoments::push`, written over the four
        // lanes so that the compiler forms them in one vector
        let mut d_new = [0.0; 4];
        let mut o1 = [0.0; 4];
        let mut o2 = [0.0; 4];
        for c in 0..4 {
            d_new[c] = x[c] - self.shift[c];
            let d = old[c] - self.shift[c];
            o1[c] = if full { d } else { 0.0 };
            o2[c] = if full { d * d } else { 0.0 };
        }
        for c in 0..4 {
            let sq = d_new[c] * d_new[c];
            self.s1_running[c] += d_new[c] - o1[c];
            self.s1_fresh[c] += d_new[c];
            self.s2_running[c] += sq - o2[c];
            self.s2_fresh[c] += sq;
        }
        self.accepted += 1;
        self.since_rebase += 1;
        if self.since_rebase == self.window {
            self.rebase();
        }
        Ok(())
    }

    fn rebase(&mut self) {
        self.since_rebase = 0;
        let n = self.window as f64;
        for c in 0..4 {
            self.s1_running[c] = self.s1_fresh[c];
            self.s1_fresh[c] = 0.0;
            self.s2_running[c] = self.s2_fresh[c];
            self.s2_fresh[c] = 0.0;
            let d = self.s1_running[c] / n;
            self.shift[c] += d;
            self.s2_running[c] -= self.s1_running[c] * d;
            self.s1_running[c] = 0.0;
        }
    }

    /// `true` once `window` frames are in.
    pub fn is_full(&self) -> bool {
        self.filled == self.window
    }

    /// Frames accepted so far.
    pub fn accepted(&self) -> u64 {
        self.accepted
    }

    /// Frames refused so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// The four window means, once full.
    pub fn mean(&self) -> Option<[f64; 4]> {
        let n = self.window as f64;
        self.is_full()
            .then(|| std::array::from_fn(|c| self.shift[c] + self.s1_running[c] / n))
    }

    /// The four window variances `Σ (x − x̄)² / n`, once full.
    #[inline(always)]
    pub fn variance(&self) -> Option<[f64; 4]> {
        let n = self.window as f64;
        self.is_full().then(|| {
            std::array::from_fn(|c| {
                let s1 = self.s1_running[c];
                (self.s2_running[c] - s1 * s1 / n).max(0.0) / n
            })
        })
    }

    /// The four window RMS values `sqrt(Σ x² / n)`, once full.
    #[inline(always)]
    pub fn rms(&self) -> Option<[f64; 4]> {
        let n = self.window as f64;
        self.is_full().then(|| {
            std::array::from_fn(|c| {
                let (s1, s2, k) = (self.s1_running[c], self.s2_running[c], self.shift[c]);
                ((s2 + 2.0 * k * s1 + n * k * k).max(0.0) / n).sqrt()
            })
        })
    }

    /// Empties the window (counts are kept).
    pub fn reset(&mut self) {
        self.buf.iter_mut().for_each(|v| *v = [0.0; 4]);
        self.pos = 0;
        self.filled = 0;
        self.since_rebase = 0;
        self.shift = [0.0; 4];
        self.s1_running = [0.0; 4];
        self.s1_fresh = [0.0; 4];
        self.s2_running = [0.0; 4];
        self.s2_fresh = [0.0; 4];
    }
}

/// Exact two-pass mean and population variance of a slice.
pub fn two_pass_variance(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_does_not_cancel() {
        let mut m = SlidingMoments::new(100).expect("valid");
        let x = |i: usize| 1e8 + ((i * 7919) % 13) as f64 * 1e-3;
        for i in 0..10_000 {
            m.push(x(i)).expect("finite");
        }
        let (mean, var) = two_pass_variance(&m.window_samples());
        assert!((m.variance().expect("full") / var - 1.0).abs() < 1e-6);
        assert!((m.mean().expect("full") - mean).abs() < 1e-7);
        assert!((m.rms().expect("full") / 1e8 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn nan_is_rejected_and_counted() {
        let mut m = SlidingMoments::new(3).expect("valid");
        m.push(1.0).expect("finite");
        m.push(2.0).expect("finite");
        assert_eq!(
            m.push(f64::NAN)
                .map_err(|e| matches!(e, SignalError::NonFinite { index: 2, .. })),
            Err(true)
        );
        m.push(3.0).expect("finite");
        assert_eq!(m.mean(), Some(2.0));
        assert_eq!((m.accepted(), m.rejected()), (3, 1));
        assert!(SlidingMoments::new(1).is_err());
    }
}
