//! [`SpeedAlignedCcf::push_many`] in AVX2 vectors: the same operations as
//! the scalar [`SpeedAlignedCcf::push`] lane by lane (no fused
//! multiply-add, no reassociation), so the same bits.
//!
//! The 15 running sums sit in five vectors of four lanes, one per kind of
//! term ([`super::super::lanes`]): products at lag −, 0, +, energies of
//! the samples and of their delayed partners. A frame's 15 terms are five
//! multiplies after four permutations, and the same again for the terms
//! leaving the window.

use std::arch::x86_64::{
    __m256d, _mm256_add_pd, _mm256_cmp_pd, _mm256_movemask_pd, _mm256_mul_pd, _mm256_set1_pd,
    _mm256_setzero_pd, _mm256_sub_pd, _CMP_EQ_OQ,
};

use super::super::lanes::{coefficients, firsts, interleave, inverse_roots, load, seconds, store};
use super::{SpeedAlignedCcf, Sums};
use crate::error::SignalError;

/// The five sums of one kind each: lag −, lag 0, lag +, energies of the
/// samples, energies of the delayed partners.
#[derive(Clone, Copy)]
struct Lanes([__m256d; 5]);

impl Lanes {
    /// From the scalar layout (the nine products pair by pair, then the
    /// six energies). Inlined, as [`to_sums`](Self::to_sums): a call
    /// would take the sums' address and keep them in memory over the
    /// whole loop.
    #[inline(always)]
    fn from_sums(s: &[f64; 15]) -> Self {
        let v = |a: f64, b: f64, c: f64| load(&[a, b, c, 0.0]);
        Self([
            v(s[0], s[3], s[6]),
            v(s[1], s[4], s[7]),
            v(s[2], s[5], s[8]),
            v(s[9], s[10], s[11]),
            v(s[12], s[13], s[14]),
        ])
    }

    /// Back to the scalar layout.
    #[inline(always)]
    fn to_sums(self) -> [f64; 15] {
        let l = self.0.map(store);
        let mut s = [0.0; 15];
        for p in 0..3 {
            s[3 * p] = l[0][p];
            s[3 * p + 1] = l[1][p];
            s[3 * p + 2] = l[2][p];
            s[9 + p] = l[3][p];
            s[12 + p] = l[4][p];
        }
        s
    }
}

/// The five kinds of term of sample `h` and its delayed partner `d`,
/// as [`super::products`] forms them.
#[inline(always)]
fn terms(h: __m256d, d: __m256d) -> [__m256d; 5] {
    // SAFETY (all intrinsics here): register operations, AVX2 enabled
    // by the caller.
    unsafe {
        let (hx, hy) = (firsts(h), seconds(h));
        let (dx, dy) = (firsts(d), seconds(d));
        [
            _mm256_mul_pd(dx, hy),
            _mm256_mul_pd(hx, hy),
            _mm256_mul_pd(hx, dy),
            _mm256_mul_pd(h, h),
            _mm256_mul_pd(d, d),
        ]
    }
}

/// Whether [`SpeedAlignedCcf::push`] would take the frame in `h` (its
/// fourth lane zero) with `lag`: every value finite and the lag within
/// `0 ..= max_lag`. `h − h` is zero in a lane exactly when its value is
/// finite (NaN for a NaN or an infinity).
#[inline(always)]
fn acceptable(h: __m256d, lag: f64, max_lag: f64) -> bool {
    // SAFETY: register operations, AVX2 enabled by the caller.
    let finite = unsafe {
        let zero_when_finite = _mm256_sub_pd(h, h);
        let equal = _mm256_cmp_pd::<_CMP_EQ_OQ>(zero_when_finite, _mm256_setzero_pd());
        _mm256_movemask_pd(equal) == 0b1111
    };
    finite & (lag >= 0.0) & (lag <= max_lag)
}

/// [`SpeedAlignedCcf::push_many`] (`COEFFICIENTS`),
/// [`SpeedAlignedCcf::push_many_values`] (`VALUES`) or both
/// ([`SpeedAlignedCcf::push_many_both`]; what is not asked for is zeros);
/// `lags` already checked to be as long as `frames`.
///
/// # Safety
/// The processor must have AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn push_many<const VALUES: bool, const COEFFICIENTS: bool>(
    ccf: &mut SpeedAlignedCcf,
    frames: &[[f64; 3]],
    lags: &[f64],
    each: &mut impl FnMut(usize, &[f64; 9], &[f64; 9]),
) -> Result<(), SignalError> {
    // SAFETY: AVX2 is enabled here.
    unsafe { push_many_body::<VALUES, COEFFICIENTS>(ccf, frames, lags, each) }
}

/// [`push_many`] compiled with AVX-512's 32 vector registers (the same
/// 256-bit operations): the ten running sums and the constants stay in
/// registers instead of going to the stack at every frame.
///
/// # Safety
/// The processor must have AVX-512F and AVX-512VL.
#[target_feature(enable = "avx2,avx512f,avx512vl")]
pub(super) unsafe fn push_many_avx512<const VALUES: bool, const COEFFICIENTS: bool>(
    ccf: &mut SpeedAlignedCcf,
    frames: &[[f64; 3]],
    lags: &[f64],
    each: &mut impl FnMut(usize, &[f64; 9], &[f64; 9]),
) -> Result<(), SignalError> {
    // SAFETY: AVX2 is enabled here.
    unsafe { push_many_body::<VALUES, COEFFICIENTS>(ccf, frames, lags, each) }
}

/// The loop of [`push_many`] and [`push_many_avx512`].
///
/// # Safety
/// AVX2 must be enabled in the caller, which this is inlined into.
#[inline(always)]
unsafe fn push_many_body<const VALUES: bool, const COEFFICIENTS: bool>(
    ccf: &mut SpeedAlignedCcf,
    frames: &[[f64; 3]],
    lags: &[f64],
    each: &mut impl FnMut(usize, &[f64; 9], &[f64; 9]),
) -> Result<(), SignalError> {
    // the frames before the first one `push` refuses go through the
    // vectors; that one then goes to `push` for its error
    let max_lag = ccf.max_lag as f64;
    let mut taken = frames.len();
    let ready_at = (ccf.window + ccf.max_lag) as u64;
    let window = ccf.window;
    let mut run = Lanes::from_sums(&ccf.sums.run);
    let mut fresh = Lanes::from_sums(&ccf.sums.fresh);
    let mut since_rebase = ccf.sums.since_rebase;
    let mut t = ccf.frames;
    let mut pos = ccf.pos;
    let mask = ccf.mask;
    debug_assert_eq!(ccf.history.len(), mask + 1);
    debug_assert_eq!(ccf.entered.len(), window);
    debug_assert!(i32::try_from(ccf.max_lag).is_ok());
    let history = ccf.history.as_mut_ptr();
    let entered = ccf.entered.as_mut_ptr();
    for (i, (f, &lag)) in frames.iter().zip(lags).enumerate() {
        let h = load(&[f[0], f[1], f[2], 0.0]);
        if !acceptable(h, lag, max_lag) {
            taken = i;
            break;
        }
        let slot = t as usize;
        // SAFETY: `history` has `mask + 1` entries (a power of two), so
        // every index masked by `mask` is in it; `pos < window`, the
        // length of `entered`; the lag is finite and within
        // `0 ..= max_lag` (`acceptable` above), so its truncation is an integer
        // that fits.
        let (a, b, old_pair) = unsafe {
            *history.add(slot & mask) = store(h);
            // through i32: one instruction each way (the caller checks
            // that `max_lag` fits)
            let whole_i32: i32 = lag.to_int_unchecked();
            let frac = _mm256_set1_pd(lag - f64::from(whole_i32));
            let whole = whole_i32 as usize;
            let a = load(&*history.add(slot.wrapping_sub(whole) & mask));
            let b = load(&*history.add(slot.wrapping_sub(whole + 1) & mask));
            (
                a,
                _mm256_mul_pd(frac, _mm256_sub_pd(b, a)),
                &mut *entered.add(pos),
            )
        };
        let d = _mm256_add_pd(a, b);
        let (h_old, d_old) = (load(&old_pair[0]), load(&old_pair[1]));
        *old_pair = [store(h), store(d)];
        pos = if pos + 1 == window { 0 } else { pos + 1 };
        let q = terms(h, d);
        let old = terms(h_old, d_old);
        for k in 0..5 {
            run.0[k] = _mm256_add_pd(run.0[k], _mm256_sub_pd(q[k], old[k]));
            fresh.0[k] = _mm256_add_pd(fresh.0[k], q[k]);
        }
        since_rebase += 1;
        if since_rebase == window {
            since_rebase = 0;
            run = fresh;
            fresh = Lanes([_mm256_setzero_pd(); 5]);
        }
        t += 1;
        if t >= ready_at {
            let [r_m, r_0, r_p, e_h, e_d] = run.0;
            let values = if VALUES {
                interleave(r_m, r_0, r_p)
            } else {
                [0.0; 9]
            };
            let normalised = if COEFFICIENTS {
                coefficients(r_m, r_0, r_p, inverse_roots(e_h), inverse_roots(e_d))
            } else {
                [0.0; 9]
            };
            each(i, &values, &normalised);
        }
    }
    ccf.offered += t - ccf.frames;
    ccf.frames = t;
    ccf.pos = pos;
    ccf.sums = Sums {
        run: run.to_sums(),
        fresh: fresh.to_sums(),
        since_rebase,
    };
    match frames.get(taken) {
        Some(f) => {
            let refused = ccf.push(*f, lags[taken]);
            debug_assert!(refused.is_err());
            refused
        }
        None => Ok(()),
    }
}
