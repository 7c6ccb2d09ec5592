//! Relative variance of the four corner accelerations (thesis eq
//! 5.20-5.23), with the front/rear alignment `m`.
//!
//! The rear wheelset sees the track `m` samples after the front one
//! (`m = T_shift f_s = 2 L_bx f_s / V`). Eq 5.20-5.21 divide the front
//! variances at `k` by a sum that uses the rear variances at `k + m`;
//! eq 5.22-5.23 the rear at `k` by one with the front at `k − m`. Causally,
//! at sample `k` this emits the set
//!
//! ```text
//! D      = V_FL(k−m) + V_FR(k−m) + V_RL(k) + V_RR(k)
//! RV_FL  = 4 V_FL(k−m) / D     RV_FR = 4 V_FR(k−m) / D
//! RV_RL  = 4 V_RL(k)   / D     RV_RR = 4 V_RR(k)   / D
//! ```
//!
//! which is eq 5.20-5.21 for sample `k − m` and eq 5.22-5.23 for sample
//! `k`: all four describe the same stretch of track and share one
//! denominator, so they sum to 4 exactly (up to rounding).
//!
//! ```
//! use railfdi_signal::rv::RelativeVariance;
//! let mut rv = RelativeVariance::new(100, 5)?;
//! let mut last = None;
//! for n in 0..300 {
//!     let s = ((n * 7919) % 97) as f64 - 48.0;
//!     // front-left twice as strong as the rest
//!     last = rv.push([2.0 * s, s, s, s])?.or(last);
//! }
//! let r = last.unwrap();
//! assert!((r.iter().sum::<f64>() - 4.0).abs() < 1e-12);
//! assert!(r[0] > 2.0);
//! # Ok::<(), railfdi_signal::SignalError>(())
//! ```

use crate::error::SignalError;
use crate::sliding::SlidingMoments4;

/// Streaming relative variance over a window with alignment `m`.
#[derive(Debug, Clone, PartialEq)]
pub struct RelativeVariance {
    corners: SlidingMoments4,
    alignment: usize,
    /// past front variances: at least `alignment + 1` slots, a power of
    /// two (a frame's slot is its count masked, not divided)
    front: Vec<[f64; 2]>,
    full_frames: u64,
    offered: u64,
    rejected: u64,
}

impl RelativeVariance {
    /// Variances over `window` samples (>= 2), rear aligned `alignment`
    /// samples after front.
    pub fn new(window: usize, alignment: usize) -> Result<Self, SignalError> {
        let mut rv = Self::with_max_alignment(window, alignment)?;
        rv.alignment = alignment;
        Ok(rv)
    }

    /// For [`Self::push_aligned`]: any alignment up to `max_alignment`
    /// samples may be given with each frame (it follows the speed). Output
    /// starts once `window + max_alignment` frames are in.
    pub fn with_max_alignment(window: usize, max_alignment: usize) -> Result<Self, SignalError> {
        Ok(Self {
            corners: SlidingMoments4::new(window)?,
            alignment: max_alignment,
            front: vec![[0.0; 2]; (max_alignment + 1).next_power_of_two()],
            full_frames: 0,
            offered: 0,
            rejected: 0,
        })
    }

    /// The alignment `m` (the maximum, for [`Self::with_max_alignment`]), samples.
    pub fn alignment(&self) -> usize {
        self.alignment
    }

    /// Frames offered in all.
    pub fn offered(&self) -> u64 {
        self.offered
    }

    /// Frames rejected (non-finite) in all.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Adds corner accelerations `[FL, FR, RL, RR]`; returns the aligned
    /// relative variances once `window + m` frames are in (NaN if the
    /// four variances are all zero). A non-finite value rejects the whole
    /// frame and leaves the state as it was.
    #[inline]
    pub fn push(&mut self, corners: [f64; 4]) -> Result<Option<[f64; 4]>, SignalError> {
        self.push_aligned(corners, self.alignment)
    }

    /// As [`Self::push`] with this frame's alignment `m` (at most the
    /// maximum given at construction, else an error and the frame is
    /// rejected). Output starts once `window + max alignment` frames are in.
    #[inline(always)]
    pub fn push_aligned(
        &mut self,
        corners: [f64; 4],
        alignment: usize,
    ) -> Result<Option<[f64; 4]>, SignalError> {
        self.offered += 1;
        // `self.alignment` is the largest (for `new`, the only) one
        if alignment > self.alignment {
            self.rejected += 1;
            return Err(SignalError::Length {
                field: "alignment",
                value: alignment,
                reason: "above the maximum alignment given at construction",
            });
        }
        if let Some(&value) = corners.iter().find(|v| !v.is_finite()) {
            self.rejected += 1;
            return Err(SignalError::NonFinite {
                index: self.offered - 1,
                value,
            });
        }
        self.corners.push(corners)?;
        let Some(v) = self.corners.variance() else {
            return Ok(None);
        };
        let mask = self.front.len() - 1;
        let k = self.full_frames;
        self.front[k as usize & mask] = [v[0], v[1]];
        self.full_frames += 1;
        if k < self.alignment as u64 {
            return Ok(None);
        }
        // written `alignment` frames ago and not since: the ring has more
        // than `self.alignment >= alignment` slots
        let [fl, fr] = self.front[(k - alignment as u64) as usize & mask];
        let d = fl + fr + v[2] + v[3];
        let r = if d > 0.0 {
            let s = 4.0 / d;
            [s * fl, s * fr, s * v[2], s * v[3]]
        } else {
            [f64::NAN; 4]
        };
        Ok(Some(r))
    }

    /// Empties the windows (counts are kept).
    pub fn reset(&mut self) {
        self.corners.reset();
        self.front.iter_mut().for_each(|f| *f = [0.0; 2]);
        self.full_frames = 0;
    }
}

/// Batch form: one entry per input frame, `None` until ready.
pub fn relative_variance(
    corners: &[[f64; 4]],
    window: usize,
    alignment: usize,
) -> Result<Vec<Option<[f64; 4]>>, SignalError> {
    let mut rv = RelativeVariance::new(window, alignment)?;
    corners.iter().map(|c| rv.push(*c)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_corner_rejects_the_whole_frame() {
        let mut a = RelativeVariance::new(8, 2).expect("valid");
        let mut b = a.clone();
        for n in 0..30 {
            let s = ((n * 37) % 11) as f64;
            let f = [s, 0.5 * s, s - 1.0, 2.0];
            if n == 12 {
                assert!(matches!(
                    a.push([1.0, 1.0, f64::NAN, 1.0]),
                    Err(SignalError::NonFinite { index: 12, .. })
                ));
            }
            assert_eq!(a.push(f).map_err(|_| ()), b.push(f).map_err(|_| ()));
        }
        assert_eq!((a.offered(), a.rejected()), (31, 1));
        assert!(RelativeVariance::new(1, 0).is_err());
    }

    #[test]
    fn first_output_after_window_plus_alignment() {
        let mut rv = RelativeVariance::new(5, 3).expect("valid");
        let first = (0..20)
            .position(|n| {
                rv.push([n as f64, 1.0 + n as f64, 2.0, n as f64 * 0.5])
                    .expect("finite")
                    .is_some()
            })
            .expect("some output");
        assert_eq!(first, 5 + 3 - 1);
    }
}
