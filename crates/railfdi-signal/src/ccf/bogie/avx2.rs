//! [`BogieCcf::push_many`] in AVX2 vectors: the same operations as the
//! scalar [`BogieCcf::push`] lane by lane, so the same bits.
//!
//! The 12 running sums sit in four vectors ([`super::super::lanes`]):
//! products at lag −, 0, + and the energies of the three channels. A
//! frame's 12 new terms are four multiplies after four permutations of
//! the sample and its lagged partner, and the same for the terms leaving
//! the window; its three inverse roots are one vector.

use std::arch::x86_64::{__m256d, _mm256_add_pd, _mm256_setzero_pd, _mm256_sub_pd};

use super::super::lanes::{coefficients, firsts, inverse_roots, load, mul, seconds, store};
use super::BogieCcf;
use crate::error::SignalError;

/// The four sums of one kind each: lag −, lag 0, lag +, energies.
#[derive(Clone, Copy)]
struct Lanes([__m256d; 4]);

impl Lanes {
    /// From the scalar layout (the nine products pair by pair, and the
    /// three energies).
    #[target_feature(enable = "avx2")]
    fn from_sums(s: &[f64; 9], e: &[f64; 3]) -> Self {
        let v = |a: f64, b: f64, c: f64| load(&[a, b, c, 0.0]);
        Self([
            v(s[0], s[3], s[6]),
            v(s[1], s[4], s[7]),
            v(s[2], s[5], s[8]),
            v(e[0], e[1], e[2]),
        ])
    }

    /// Back to the scalar layout.
    #[target_feature(enable = "avx2")]
    fn to_sums(self) -> ([f64; 9], [f64; 3]) {
        let l = self.0.map(store);
        let mut s = [0.0; 9];
        for p in 0..3 {
            s[3 * p] = l[0][p];
            s[3 * p + 1] = l[1][p];
            s[3 * p + 2] = l[2][p];
        }
        (s, [l[3][0], l[3][1], l[3][2]])
    }
}

/// The four kinds of term of sample `h` and its lagged partner `l`, as
/// the scalar path forms them.
#[inline(always)]
fn terms(h: __m256d, l: __m256d) -> [__m256d; 4] {
    let (hx, hy) = (firsts(h), seconds(h));
    [
        mul(firsts(l), hy),
        mul(hx, hy),
        mul(hx, seconds(l)),
        mul(h, h),
    ]
}

/// [`BogieCcf::push_many`].
///
/// # Safety
/// The processor must have AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn push_many(
    ccf: &mut BogieCcf,
    frames: &[[f64; 3]],
    each: &mut impl FnMut(usize, &[f64; 9]),
) -> Result<(), SignalError> {
    // the frames before the first non-finite one go through the vectors
    // unchecked; that one then goes to `push` for its error
    let taken = frames
        .iter()
        .position(|f| !(f[0].is_finite() & f[1].is_finite() & f[2].is_finite()))
        .unwrap_or(frames.len());
    let (n, lag) = (ccf.window, ccf.lag);
    let ready_at = (n + lag) as u64;
    let mut run = Lanes::from_sums(&ccf.run, &ccf.e_run);
    let mut fresh = Lanes::from_sums(&ccf.fresh, &ccf.e_fresh);
    let mut since_rebase = ccf.since_rebase;
    let mut t = ccf.frames;
    let (mask, inv_mask) = (ccf.mask, ccf.inv_mask);
    debug_assert_eq!(ccf.history.len(), mask + 1);
    debug_assert_eq!(ccf.inv_ring.len(), inv_mask + 1);
    let history = ccf.history.as_mut_ptr();
    let inv_ring = ccf.inv_ring.as_mut_ptr();
    for (i, f) in frames[..taken].iter().enumerate() {
        let h0 = load(&[f[0], f[1], f[2], 0.0]);
        let s = t as usize;
        // SAFETY: both rings have `mask + 1` and `inv_mask + 1` entries (a
        // power of two), so every index masked by its mask is in it.
        let (hl, hn, hln, il) = unsafe {
            // write first: with L = 0 the lagged sample is this frame
            *history.add(s & mask) = store(h0);
            (
                load(&*history.add(s.wrapping_sub(lag) & mask)),
                load(&*history.add(s.wrapping_sub(n) & mask)),
                load(&*history.add(s.wrapping_sub(lag + n) & mask)),
                inv_ring.add(s.wrapping_sub(lag) & inv_mask),
            )
        };
        let new = terms(h0, hl);
        let old = terms(hn, hln);
        for k in 0..4 {
            run.0[k] = _mm256_add_pd(run.0[k], _mm256_sub_pd(new[k], old[k]));
            fresh.0[k] = _mm256_add_pd(fresh.0[k], new[k]);
        }
        since_rebase += 1;
        if since_rebase == n {
            since_rebase = 0;
            run = fresh;
            fresh = Lanes([_mm256_setzero_pd(); 4]);
        }
        let [r_m, r_0, r_p, e] = run.0;
        let i0 = inverse_roots(e);
        // SAFETY: as above; the lagged entry is read after this frame's is
        // written (with L = 0 they are the same).
        let il = unsafe {
            *inv_ring.add(s & inv_mask) = store(i0);
            load(&*il)
        };
        t += 1;
        if t >= ready_at {
            each(i, &coefficients(r_m, r_0, r_p, i0, il));
        }
    }
    ccf.offered += t - ccf.frames;
    ccf.frames = t;
    (ccf.run, ccf.e_run) = run.to_sums();
    (ccf.fresh, ccf.e_fresh) = fresh.to_sums();
    ccf.since_rebase = since_rebase;
    match frames.get(taken) {
        Some(f) => {
            let refused = ccf.push(*f);
            debug_assert!(refused.is_err());
            refused
        }
        None => Ok(()),
    }
}
