//! Running cross-correlation at a few lags (thesis eq 3.13, 3.42-3.44).
//!
//! For each chosen channel pair `(x, y)` and lag `m` (samples), over the
//! last `window` samples:
//!
//! * the CCF value `R_xy(m) = Σ x(n + m) · y(n)` (eq 3.13), summed over the
//!   `window` most recent products, the newest being `x(k) y(k − m)` for
//!   `m ≥ 0` and `x(k + m) y(k)` for `m < 0`;
//! * the coefficient `C_xy(m) = R_xy(m) / sqrt(Σ x² · Σ y²)` (eq 3.17,
//!   3.42), with both energies over exactly the samples that enter the
//!   products. The thesis normalises by the unshifted windows instead; the
//!   two differ by edge terms of order `|m| / window` (2.5 % of the window
//!   at 50 samples of 2000) and ours is bounded by Cauchy-Schwarz,
//!   `|C| ≤ 1` up to rounding.
//!
//! Work per frame is O(1) per pair and lag (one new and one leaving
//! product, summed with the same drift protection as
//! [`crate::sliding`]: a fresh sum replaces the running one every `window`
//! frames). Energies for a delay `d` are the zero-delay energies of `d`
//! frames earlier, kept (as `1/sqrt`) in a short ring, so a frame costs
//! one square root per channel whatever the lags. Before the first frames arrive the
//! history is zero, and coefficients are reported once `window + max |m|`
//! frames are in, so every sum then covers real samples only.
//!
//! A frame with a non-finite value is rejected ([`SignalError::NonFinite`])
//! without touching the state. Skipping it would shift every later sample
//! by one against its lag partner, so callers should treat it as a gap
//! ([`SlidingCcf::reset`]) or substitute a value.
//!
//! ```
//! use railfdi_signal::ccf::SlidingCcf;
//! // x is y delayed by 5 samples, so C_xy(+5) = 1
//! let mut ccf = SlidingCcf::new(200, 2, &[(0, 1)], &[-5, 0, 5])?;
//! let y = |n: usize| ((n * 7919) % 101) as f64 - 50.0;
//! for n in 0..400 {
//!     let x = if n >= 5 { y(n - 5) } else { 0.0 };
//!     ccf.push(&[x, y(n)])?;
//! }
//! assert!((ccf.coefficient(0, 2).unwrap() - 1.0).abs() < 1e-12);
//! # Ok::<(), railfdi_signal::SignalError>(())
//! ```
//!
//! Three kernels, one file each: [`SlidingCcf`] (any pairs and lags),
//! [`BogieCcf`] (the thesis's nine coefficients, unrolled) and
//! [`SpeedAlignedCcf`] (the same with a lag that follows the speed).

use crate::error::SignalError;

mod bogie;
mod general;
#[cfg(target_arch = "x86_64")]
mod lanes;
mod speed_aligned;

pub use bogie::BogieCcf;
pub use general::SlidingCcf;
pub use speed_aligned::SpeedAlignedCcf;

/// The pairs of [`BogieCcf`]: (bounce, pitch), (bounce, roll), (pitch, roll).
pub const BOGIE_PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// `1 / sqrt(e)` of each entry, NaN for a silent (zero, negative or NaN)
/// energy. Branch-free over the whole array, so the roots and divisions
/// of several channels or frames are taken side by side in vectors.
#[inline(always)]
pub(super) fn inverse_roots<const N: usize>(e: [f64; N]) -> [f64; N] {
    let mut inv = [0.0; N];
    for (i, e) in inv.iter_mut().zip(&e) {
        *i = 1.0 / e.sqrt();
    }
    for (i, e) in inv.iter_mut().zip(&e) {
        if e.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            *i = f64::NAN;
        }
    }
    inv
}

/// The nine coefficients from the nine running products and the inverse
/// root energies of the undelayed (`i0`) and delayed (`il`) channels.
#[inline]
pub(super) fn bogie_coefficients(run: &[f64], i0: [f64; 3], il: [f64; 3]) -> [f64; 9] {
    let mut c = [0.0; 9];
    for (p, (x, y)) in BOGIE_PAIRS.into_iter().enumerate() {
        c[3 * p] = run[3 * p] * il[x] * i0[y];
        c[3 * p + 1] = run[3 * p + 1] * i0[x] * i0[y];
        c[3 * p + 2] = run[3 * p + 2] * i0[x] * il[y];
    }
    c
}

/// Window of at least 2 and a lag below it.
pub(super) fn check_window_lag(window: usize, lag: usize) -> Result<(), SignalError> {
    if window < 2 {
        return Err(SignalError::Length {
            field: "window",
            value: window,
            reason: "a correlation needs at least 2 samples",
        });
    }
    if lag >= window {
        return Err(SignalError::LagTooLong {
            lag: lag as i64,
            lag_abs: lag as u64,
            window,
        });
    }
    Ok(())
}

/// The running coefficient recomputed from scratch over the window ending
/// at sample `k` (inclusive) of whole signals: O(window) per call. The
/// reference for tests and the baseline of the benchmark.
pub fn coefficient_direct(x: &[f64], y: &[f64], window: usize, lag: i64, k: usize) -> Option<f64> {
    let a = lag.unsigned_abs() as usize;
    let (xd, yd) = if lag >= 0 { (0, a) } else { (a, 0) };
    if k + 1 < window + a || k >= x.len() || k >= y.len() {
        return None;
    }
    let (mut r, mut ex, mut ey) = (0.0, 0.0, 0.0);
    for j in k + 1 - window..=k {
        let (xv, yv) = (x[j - xd], y[j - yd]);
        r += xv * yv;
        ex += xv * xv;
        ey += yv * yv;
    }
    let d = ex * ey;
    (d > 0.0).then(|| r / d.sqrt())
}
