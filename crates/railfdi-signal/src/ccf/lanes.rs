//! AVX2 pieces the bogie kernels' vector paths share
//! ([`super::BogieCcf::push_many`], [`super::SpeedAlignedCcf::push_many`]).
//!
//! A frame `[bounce, pitch, roll]` sits in a vector of four lanes, the
//! fourth a zero. The nine products of the three pairs BP, BR, PR at lags
//! −, 0, + are kept as three vectors, one per lag, whose lanes are the
//! pairs: each is a product of the pairs' first channels (the lane
//! permutation [`X`]) and their second channels ([`Y`]) of a sample or its
//! delayed partner. Every operation is the scalar path's, lane by lane
//! (no fused multiply-add, no reassociation), so the bits are the same.

use std::arch::x86_64::{
    __m256d, _mm256_blendv_pd, _mm256_cmp_pd, _mm256_div_pd, _mm256_loadu_pd, _mm256_mul_pd,
    _mm256_permute4x64_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_sqrt_pd, _mm256_storeu_pd,
    _CMP_GT_OQ,
};

/// Lanes `[x(BP), x(BR), x(PR), pad]` = channels `[0, 0, 1, 3]`.
const X: i32 = 0b11_01_00_00;
/// Lanes `[y(BP), y(BR), y(PR), pad]` = channels `[1, 2, 2, 3]`.
const Y: i32 = 0b11_10_10_01;

/// The pairs' first channels of `v`.
#[inline(always)]
pub(super) fn firsts(v: __m256d) -> __m256d {
    // SAFETY: a register operation; AVX2 is enabled wherever this is
    // inlined (only into the kernels' `avx2` functions).
    unsafe { _mm256_permute4x64_pd::<X>(v) }
}

/// The pairs' second channels of `v`.
#[inline(always)]
pub(super) fn seconds(v: __m256d) -> __m256d {
    // SAFETY: as `firsts`.
    unsafe { _mm256_permute4x64_pd::<Y>(v) }
}

#[inline(always)]
pub(super) fn load(a: &[f64; 4]) -> __m256d {
    // SAFETY: `a` is four readable f64 (AVX enabled as for `firsts`).
    unsafe { _mm256_loadu_pd(a.as_ptr()) }
}

#[inline(always)]
pub(super) fn store(v: __m256d) -> [f64; 4] {
    let mut a = [0.0; 4];
    // SAFETY: `a` is four writable f64.
    unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
    a
}

#[inline(always)]
pub(super) fn mul(a: __m256d, b: __m256d) -> __m256d {
    // SAFETY: a register operation (AVX enabled as for `firsts`).
    unsafe { _mm256_mul_pd(a, b) }
}

/// `1 / sqrt(e)` lane by lane, NaN where `e` is not positive (as
/// [`super::inverse_roots`]).
#[inline(always)]
pub(super) fn inverse_roots(e: __m256d) -> __m256d {
    // SAFETY: register operations (AVX enabled as for `firsts`).
    unsafe {
        let inv = _mm256_div_pd(_mm256_set1_pd(1.0), _mm256_sqrt_pd(e));
        let positive = _mm256_cmp_pd::<_CMP_GT_OQ>(e, _mm256_setzero_pd());
        _mm256_blendv_pd(_mm256_set1_pd(f64::NAN), inv, positive)
    }
}

/// The nine outputs in the library's order (pair by pair, lags −, 0, +)
/// from the three vectors of lag −, 0, + (lanes: pairs).
#[inline(always)]
pub(super) fn interleave(m: __m256d, z: __m256d, p: __m256d) -> [f64; 9] {
    let (m, z, p) = (store(m), store(z), store(p));
    [m[0], z[0], p[0], m[1], z[1], p[1], m[2], z[2], p[2]]
}

/// The nine coefficients (as [`super::bogie_coefficients`]) of the
/// products at lag −, 0, + and the inverse root energies of the undelayed
/// (`i0`) and delayed (`il`) channels.
#[inline(always)]
pub(super) fn coefficients(
    r_m: __m256d,
    r_0: __m256d,
    r_p: __m256d,
    i0: __m256d,
    il: __m256d,
) -> [f64; 9] {
    let (i0x, i0y, ilx, ily) = (firsts(i0), seconds(i0), firsts(il), seconds(il));
    interleave(
        mul(mul(r_m, ilx), i0y),
        mul(mul(r_0, i0x), i0y),
        mul(mul(r_p, i0x), ily),
    )
}
