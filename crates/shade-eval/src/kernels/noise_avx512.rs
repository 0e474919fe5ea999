//! 3-D noise, fBm and turbulence written with AVX-512 intrinsics: the
//! batched kernels of [`super::noise_simd`] on a CPU with AVX-512 VBMI,
//! bit for bit the values of the scalar functions of [`super::noise`].
//!
//! # Why by hand
//! The compiler-vectorised kernels look Perlin's table up with gathers
//! (seven per 16 points) and pick each gradient by compares and selects.
//! Here the 256-byte table lives in four registers and a lookup is two
//! `vpermi2b` and a blend, for 64 bytes at a time: each lane packs the four
//! hashes of one level into the bytes of its 32-bit word (byte additions
//! wrap at 256, which is the table's `& 255`), so the whole hash of 16
//! points is four lookups. A gradient factor is one `vpermps`
//! (`vpermi2pd` in f64) from a 16-entry register indexed by the hash's low
//! four bits.
//!
//! # Same bits
//! Every value goes through the operations of the scalar code in its
//! order: the lattice cell and fraction of [`super::noise_simd`]'s `cell`,
//! the same fade and lerp (separate multiplies and adds, never fused),
//! and the gradient sum `g0 x + g1 y + g2 z` of the scalar table's row. The
//! sum is computed as `fma(g2, z, fma(g1, y, g0 x))`, which rounds the same:
//! each product by a factor of ±1 or 0 is exact, so a fused add rounds
//! what the separate add rounds, with the same sign rule for zeros. The
//! tests of [`super::noise_simd`] compare every instruction set with the
//! scalar functions, bit for bit.

use std::arch::x86_64::*;

use super::Real;
use super::noise::{GRADIENTS_F32, GRADIENTS_F64, P, TURBULENCE_MEAN, octave_base};
use super::noise_simd::{Fractal, LaneSetup};

/// Perlin's permutation of 0..=255 in four registers of 64 bytes.
#[derive(Clone, Copy)]
struct Perm([__m512i; 4]);

impl Perm {
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn load() -> Perm {
        let p = P.as_ptr() as *const __m512i;
        unsafe { Perm([0, 1, 2, 3].map(|k| _mm512_loadu_si512(p.add(k)))) }
    }

    /// Each byte `b` of `idx` replaced by `perm[b]`.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn lookup(&self, idx: __m512i) -> __m512i {
        let lo = _mm512_permutex2var_epi8(self.0[0], idx, self.0[1]);
        let hi = _mm512_permutex2var_epi8(self.0[2], idx, self.0[3]);
        _mm512_mask_blend_epi8(_mm512_movepi8_mask(idx), lo, hi)
    }

    /// The hashes of the 8 corners of 3-D cells, for cell indices
    /// `xi`, `yi`, `zi` in the low byte of each 32-bit lane: corner `dx,
    /// dy, dz` (`dz * 4 + dx * 2 + dy`) in the low byte of lane `i` of
    /// result `k`, as the scalar code's `perm(aa)`, `perm(ab)`, `perm(ba)`,
    /// `perm(bb)` (`dz = 0`) and `perm(aa + 1)` .. `perm(bb + 1)`.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn corners32(&self, xi: __m512i, yi: __m512i, zi: __m512i) -> [__m512i; 8] {
        // The low byte of each lane in all four of its bytes.
        let spread = _mm512_set4_epi32(0x0c0c_0c0c, 0x0808_0808, 0x0404_0404, 0);
        // Bytes 0, 0, 1, 1 of each lane.
        let pairs = _mm512_set4_epi32(0x0d0d_0c0c, 0x0909_0808, 0x0505_0404, 0x0101_0000);
        let bytes = |v: __m512i, add: i32| _mm512_add_epi8(_mm512_shuffle_epi8(v, spread), _mm512_set1_epi32(add));
        unsafe {
            // [perm(xi), perm(xi + 1)] = [pa, pb]
            let r1 = self.lookup(bytes(xi, 0x0000_0100));
            // [a, a + 1, b, b + 1] with a = pa + yi, b = pb + yi
            let r2 = self.lookup(_mm512_add_epi8(_mm512_shuffle_epi8(r1, pairs), bytes(yi, 0x0100_0100)));
            // [aa, ab, ba, bb]
            let corner = _mm512_add_epi8(r2, bytes(zi, 0));
            let h = [self.lookup(corner), self.lookup(_mm512_add_epi8(corner, _mm512_set1_epi32(0x0101_0101)))];
            std::array::from_fn(|k| _mm512_srlv_epi32(h[k / 4], _mm512_set1_epi32(8 * (k % 4) as i32)))
        }
    }

    /// [`Perm::corners32`] for cell indices in the low byte of each 64-bit
    /// lane, the corner hashes in 64-bit lanes: the eight of a lane fit in
    /// its bytes, so this takes three lookups.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn corners64(&self, xi: __m512i, yi: __m512i, zi: __m512i) -> [__m512i; 8] {
        // The same byte pattern in every lane: a shuffle picks bytes from
        // its own 128 bits, where the odd lane's bytes are 8 to 15.
        let per_lane = |p: i64| _mm512_set4_epi64(p + 0x0808_0808_0808_0808, p, p + 0x0808_0808_0808_0808, p);
        // The low byte of each lane in all eight of its bytes.
        let spread = per_lane(0);
        // Bytes 0, 0, 1, 1 of each lane, then 2, 3, 2, 3 (unused).
        let pairs = per_lane(0x0302_0302_0101_0000);
        // Bytes 0, 1, 2, 3, 0, 1, 2, 3.
        let quads = per_lane(0x0302_0100_0302_0100);
        let bytes = |v: __m512i, add: i64| _mm512_add_epi8(_mm512_shuffle_epi8(v, spread), _mm512_set1_epi64(add));
        unsafe {
            // [pa, pb]
            let r1 = self.lookup(bytes(xi, 0x0100));
            // [a, a + 1, b, b + 1]
            let r2 = self.lookup(_mm512_add_epi8(_mm512_shuffle_epi8(r1, pairs), bytes(yi, 0x0100_0100)));
            // [aa, ab, ba, bb, aa + 1, ab + 1, ba + 1, bb + 1]
            let corner = _mm512_add_epi8(_mm512_shuffle_epi8(r2, quads), bytes(zi, 0x0101_0101_0000_0000));
            let h = self.lookup(corner);
            std::array::from_fn(|k| _mm512_srlv_epi64(h, _mm512_set1_epi64(8 * k as i64)))
        }
    }
}

/// A register of f32 or f64 lanes, with the operations the kernels use.
/// Masks have one bit per lane.
trait Lanes: Copy {
    type R: Real;
    /// Lanes per register.
    const N: usize;
    /// A 16-entry table of one gradient factor.
    type Table: Copy;

    unsafe fn table(t: &[Self::R; 16]) -> Self::Table;
    /// The entry of the table at the low four bits of each lane of `h`
    /// (integer lanes as wide as `Self`'s).
    unsafe fn pick(t: &Self::Table, h: __m512i) -> Self;
    unsafe fn splat(v: Self::R) -> Self;
    /// The first `s.len()` (at most `N`) lanes from `s`, the rest 0.
    unsafe fn load(s: &[Self::R]) -> Self;
    /// The first `s.len()` (at most `N`) lanes into `s`.
    unsafe fn store(self, s: &mut [Self::R]);
    unsafe fn add(self, b: Self) -> Self;
    unsafe fn sub(self, b: Self) -> Self;
    unsafe fn mul(self, b: Self) -> Self;
    unsafe fn div(self, b: Self) -> Self;
    /// `self * b + c` rounded once.
    unsafe fn fma(self, b: Self, c: Self) -> Self;
    unsafe fn floor(self) -> Self;
    unsafe fn abs(self) -> Self;
    unsafe fn min(self, b: Self) -> Self;
    unsafe fn max(self, b: Self) -> Self;
    /// Ordered comparisons: false where either side is NaN.
    unsafe fn lt(self, b: Self) -> u16;
    unsafe fn le(self, b: Self) -> u16;
    unsafe fn gt(self, b: Self) -> u16;
    unsafe fn ge(self, b: Self) -> u16;
    unsafe fn eq(self, b: Self) -> u16;
    unsafe fn nan(self) -> u16;
    /// NaN or infinite lanes.
    unsafe fn non_finite(self) -> u16;
    /// `a` where `m`, else `b`.
    unsafe fn select(m: u16, a: Self, b: Self) -> Self;
    /// Integer-valued lanes as integer lanes of the same width whose low
    /// byte is the value modulo 256: the conversion, exact below 2^31
    /// (f32) or 2^63 (f64); beyond, where every value is a multiple of
    /// 256, it gives the "integer indefinite" `0x80..0`, whose low byte is 0
    /// too.
    unsafe fn index(self) -> __m512i;
    /// Lanes in the `i32` range, truncated, in 32-bit lanes (lane `i` to
    /// lane `i`).
    unsafe fn to_i32(self) -> __m512i;
    /// The 8 corner hashes of 3-D cells ([`Perm::corners32`]) in integer
    /// lanes as wide as `Self`'s.
    unsafe fn corners(perm: &Perm, xi: __m512i, yi: __m512i, zi: __m512i) -> [__m512i; 8];
}

impl Lanes for __m512 {
    type R = f32;
    const N: usize = 16;
    type Table = __m512;

    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn table(t: &[f32; 16]) -> __m512 {
        unsafe { _mm512_loadu_ps(t.as_ptr()) }
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn pick(t: &__m512, h: __m512i) -> __m512 {
        _mm512_permutexvar_ps(h, *t)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn splat(v: f32) -> __m512 {
        _mm512_set1_ps(v)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn load(s: &[f32]) -> __m512 {
        unsafe { _mm512_maskz_loadu_ps(tail(s.len()), s.as_ptr()) }
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn store(self, s: &mut [f32]) {
        unsafe { _mm512_mask_storeu_ps(s.as_mut_ptr(), tail(s.len()), self) }
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn add(self, b: __m512) -> __m512 {
        _mm512_add_ps(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn sub(self, b: __m512) -> __m512 {
        _mm512_sub_ps(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn mul(self, b: __m512) -> __m512 {
        _mm512_mul_ps(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn div(self, b: __m512) -> __m512 {
        _mm512_div_ps(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn fma(self, b: __m512, c: __m512) -> __m512 {
        _mm512_fmadd_ps(self, b, c)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn floor(self) -> __m512 {
        _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn abs(self) -> __m512 {
        _mm512_abs_ps(self)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn min(self, b: __m512) -> __m512 {
        _mm512_min_ps(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn max(self, b: __m512) -> __m512 {
        _mm512_max_ps(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn lt(self, b: __m512) -> u16 {
        _mm512_cmp_ps_mask::<_CMP_LT_OQ>(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn le(self, b: __m512) -> u16 {
        _mm512_cmp_ps_mask::<_CMP_LE_OQ>(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn gt(self, b: __m512) -> u16 {
        _mm512_cmp_ps_mask::<_CMP_GT_OQ>(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn ge(self, b: __m512) -> u16 {
        _mm512_cmp_ps_mask::<_CMP_GE_OQ>(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn eq(self, b: __m512) -> u16 {
        _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn nan(self) -> u16 {
        // Quiet and signalling NaN.
        _mm512_fpclass_ps_mask::<0x81>(self)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn non_finite(self) -> u16 {
        // Quiet NaN, +inf, -inf, signalling NaN.
        _mm512_fpclass_ps_mask::<0x99>(self)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn select(m: u16, a: __m512, b: __m512) -> __m512 {
        _mm512_mask_blend_ps(m, b, a)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn index(self) -> __m512i {
        _mm512_cvttps_epi32(self)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn to_i32(self) -> __m512i {
        _mm512_cvttps_epi32(self)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn corners(perm: &Perm, xi: __m512i, yi: __m512i, zi: __m512i) -> [__m512i; 8] {
        unsafe { perm.corners32(xi, yi, zi) }
    }
}

impl Lanes for __m512d {
    type R = f64;
    const N: usize = 8;
    /// Entries 0..8 and 8..16.
    type Table = (__m512d, __m512d);

    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn table(t: &[f64; 16]) -> (__m512d, __m512d) {
        unsafe { (_mm512_loadu_pd(t.as_ptr()), _mm512_loadu_pd(t.as_ptr().add(8))) }
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn pick(t: &(__m512d, __m512d), h: __m512i) -> __m512d {
        _mm512_permutex2var_pd(t.0, h, t.1)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn splat(v: f64) -> __m512d {
        _mm512_set1_pd(v)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn load(s: &[f64]) -> __m512d {
        unsafe { _mm512_maskz_loadu_pd(tail(s.len()) as u8, s.as_ptr()) }
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn store(self, s: &mut [f64]) {
        unsafe { _mm512_mask_storeu_pd(s.as_mut_ptr(), tail(s.len()) as u8, self) }
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn add(self, b: __m512d) -> __m512d {
        _mm512_add_pd(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn sub(self, b: __m512d) -> __m512d {
        _mm512_sub_pd(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn mul(self, b: __m512d) -> __m512d {
        _mm512_mul_pd(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn div(self, b: __m512d) -> __m512d {
        _mm512_div_pd(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn fma(self, b: __m512d, c: __m512d) -> __m512d {
        _mm512_fmadd_pd(self, b, c)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn floor(self) -> __m512d {
        _mm512_roundscale_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn abs(self) -> __m512d {
        _mm512_abs_pd(self)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn min(self, b: __m512d) -> __m512d {
        _mm512_min_pd(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn max(self, b: __m512d) -> __m512d {
        _mm512_max_pd(self, b)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn lt(self, b: __m512d) -> u16 {
        _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self, b) as u16
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn le(self, b: __m512d) -> u16 {
        _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self, b) as u16
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn gt(self, b: __m512d) -> u16 {
        _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self, b) as u16
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn ge(self, b: __m512d) -> u16 {
        _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self, b) as u16
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn eq(self, b: __m512d) -> u16 {
        _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self, b) as u16
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn nan(self) -> u16 {
        // Quiet and signalling NaN.
        _mm512_fpclass_pd_mask::<0x81>(self) as u16
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn non_finite(self) -> u16 {
        _mm512_fpclass_pd_mask::<0x99>(self) as u16
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn select(m: u16, a: __m512d, b: __m512d) -> __m512d {
        _mm512_mask_blend_pd(m as u8, b, a)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn index(self) -> __m512i {
        _mm512_cvttpd_epi64(self)
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn to_i32(self) -> __m512i {
        _mm512_zextsi256_si512(_mm512_cvttpd_epi32(self))
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn corners(perm: &Perm, xi: __m512i, yi: __m512i, zi: __m512i) -> [__m512i; 8] {
        unsafe { perm.corners64(xi, yi, zi) }
    }
}

/// A mask of the first `n` lanes (`n <= 16`).
#[inline(always)]
fn tail(n: usize) -> u16 {
    if n >= 16 { u16::MAX } else { (1u16 << n) - 1 }
}

/// The gradient factors of [`super::noise`]'s 3-D table, one table per axis.
#[derive(Clone, Copy)]
struct Grad3<L: Lanes>([L::Table; 3]);

/// The per-axis columns of a gradient table whose rows are `[R; 4]`.
fn columns<R: Real>(rows: &[[R; 4]; 16]) -> [[R; 16]; 3] {
    std::array::from_fn(|axis| std::array::from_fn(|h| rows[h][axis]))
}

/// What a kernel of one precision needs: its lane type, and the tables.
trait Precision: Real {
    type L: Lanes<R = Self>;
    fn grad3_columns() -> [[Self; 16]; 3];
}

impl Precision for f32 {
    type L = __m512;
    fn grad3_columns() -> [[f32; 16]; 3] {
        columns(&GRADIENTS_F32.g3)
    }
}

impl Precision for f64 {
    type L = __m512d;
    fn grad3_columns() -> [[f64; 16]; 3] {
        columns(&GRADIENTS_F64.g3)
    }
}

/// What every kernel call loads once.
struct Consts<L: Lanes> {
    perm: Perm,
    grad: Grad3<L>,
}

impl<L: Lanes> Consts<L>
where
    L::R: Precision,
{
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn load() -> Self {
        let cols = <L::R as Precision>::grad3_columns();
        unsafe { Consts { perm: Perm::load(), grad: Grad3(cols.each_ref().map(|c| L::table(c))) } }
    }
}

/// Perlin's fade, in the scalar order.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn fade<L: Lanes>(t: L) -> L {
    let c = |v: f64| unsafe { L::splat(L::R::from_f64(v)) };
    unsafe { t.mul(t).mul(t).mul(t.mul(t.mul(c(6.0)).sub(c(15.0))).add(c(10.0))) }
}

/// `a + t (b - a)`, in the scalar order.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn lerp<L: Lanes>(t: L, a: L, b: L) -> L {
    unsafe { a.add(t.mul(b.sub(a))) }
}

/// The cell index (in the low byte of each integer lane, [`Lanes::index`])
/// and fraction of each lane: the values of the scalar `lattice` for every
/// finite `x`. `floor(x) + 0` is the cell (the `+ 0` turns the `-0` of
/// `floor(-0)` into the `+0` the scalar code subtracts) and `x - xi` is
/// exact.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn cell<L: Lanes>(x: L) -> (__m512i, L) {
    unsafe {
        let xi = x.floor().add(L::splat(L::R::ZERO));
        (xi.index(), x.sub(xi))
    }
}

/// `g0 x + g1 y + g2 z` for the gradient row at the low four bits of each
/// lane of `h`.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn grad3<L: Lanes>(g: &Grad3<L>, h: __m512i, x: L, y: L, z: L) -> L {
    unsafe { L::pick(&g.0[2], h).fma(z, L::pick(&g.0[1], h).fma(y, L::pick(&g.0[0], h).mul(x))) }
}

/// [`super::noise::noise3`] of each lane.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn noise3<L: Lanes>(k: &Consts<L>, x: L, y: L, z: L) -> L {
    unsafe {
        let zero = L::splat(L::R::ZERO);
        let one = L::splat(L::R::ONE);
        let bad = x.non_finite() | y.non_finite() | z.non_finite();
        let (x, y, z) = (L::select(bad, zero, x), L::select(bad, zero, y), L::select(bad, zero, z));
        let (xi, x) = cell(x);
        let (yi, y) = cell(y);
        let (zi, z) = cell(z);
        let (u, v, w) = (fade(x), fade(y), fade(z));
        let (x1, y1, z1) = (x.sub(one), y.sub(one), z.sub(one));
        // Corner dz * 4 + dx * 2 + dy.
        let h = L::corners(&k.perm, xi, yi, zi);
        let g = &k.grad;
        let slice = |c: usize, z: L| {
            lerp(
                v,
                lerp(u, grad3(g, h[c], x, y, z), grad3(g, h[c + 2], x1, y, z)),
                lerp(u, grad3(g, h[c + 1], x, y1, z), grad3(g, h[c + 3], x1, y1, z)),
            )
        };
        let n = lerp(w, slice(0, z), slice(4, z1));
        L::select(bad, zero, n.max(L::splat(-L::R::ONE)).min(one))
    }
}

/// `out[i] = noise3(x[i], y[i], z[i])`; the slices have `out`'s length.
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn noise3_slices<L: Lanes>(x: &[L::R], y: &[L::R], z: &[L::R], out: &mut [L::R])
where
    L::R: Precision,
{
    unsafe {
        let k = Consts::<L>::load();
        for (j, o) in out.chunks_mut(L::N).enumerate() {
            let r = j * L::N..j * L::N + o.len();
            noise3(&k, L::load(&x[r.clone()]), L::load(&y[r.clone()]), L::load(&z[r])).store(o);
        }
    }
}

/// The fractal sum of 3-D noise over each lane, the scalar loop of
/// [`super::noise`] with a mask per lane.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn fractal3<L: Lanes>(k: &Consts<L>, p: [L; 3], s: &Octaves<L>, turbulent: bool) -> L {
    unsafe {
        let zero = L::splat(L::R::ZERO);
        let one = L::splat(L::R::ONE);
        let mean = L::splat(L::R::from_f64(TURBULENCE_MEAN));
        let (min_pos, max) = (L::splat(L::R::MIN_POSITIVE), L::splat(L::R::MAX));
        let faded_any = s.fade_last.gt(zero);
        let (mut sum, mut amplitude, mut frequency) = (zero, one, one);
        let mut live = s.live;
        for octave in 0..s.top {
            let a = amplitude.abs();
            let o = _mm512_set1_epi32(octave);
            let keep = live & _mm512_cmplt_epi32_mask(o, s.max) & a.ge(min_pos) & a.le(max);
            let full = keep & _mm512_cmplt_epi32_mask(o, s.full);
            let faded = keep & !full & _mm512_cmpeq_epi32_mask(o, s.full) & faded_any;
            let on = if turbulent { keep } else { full | faded };
            if on == 0 {
                break;
            }
            live = on;
            let v = if full | faded != 0 {
                let f = frequency;
                noise3(k, p[0].mul(f), p[1].mul(f), p[2].mul(f))
            } else {
                zero
            };
            let shaped = if turbulent { v.abs() } else { v };
            let partial = if turbulent { lerp(s.fade_last, mean, shaped) } else { s.fade_last.mul(shaped) };
            let term = L::select(full, shaped, L::select(faded, partial, mean));
            sum = L::select(on, sum.add(amplitude.mul(term)), sum);
            frequency = L::select(on, frequency.mul(s.lacunarity), frequency);
            amplitude = L::select(on, amplitude.mul(s.gain), amplitude);
        }
        // `clamp(-MAX, MAX)`, NaN kept.
        let neg = L::splat(-L::R::MAX);
        L::select(sum.lt(neg), neg, L::select(sum.gt(max), max, sum))
    }
}

/// The per-lane set-up of a fractal sum ([`LaneSetup`]) as registers.
#[derive(Clone, Copy)]
struct Octaves<L: Lanes> {
    lacunarity: L,
    gain: L,
    fade_last: L,
    /// Octave limits and whole octaves, in 32-bit lanes.
    max: __m512i,
    full: __m512i,
    /// The lanes that hold points.
    live: u16,
    /// The largest octave limit of those lanes.
    top: i32,
}

impl<L: Lanes> Octaves<L> {
    /// From the set-up of each of the first `n` lanes.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn new(n: usize, setup: impl Fn(usize) -> LaneSetup<L::R>) -> Self {
        let zero = L::R::ZERO;
        let (mut lac, mut gain, mut fade) = ([zero; 16], [zero; 16], [zero; 16]);
        let (mut max, mut full) = ([0i32; 16], [0i32; 16]);
        let mut top = 0;
        for j in 0..n {
            let s = setup(j);
            (lac[j], gain[j], fade[j], max[j], full[j]) = (s.lacunarity, s.gain, s.fade_last, s.max, s.full);
            top = top.max(s.max);
        }
        unsafe {
            Octaves {
                lacunarity: L::load(&lac[..n]),
                gain: L::load(&gain[..n]),
                fade_last: L::load(&fade[..n]),
                max: _mm512_loadu_si512(max.as_ptr() as *const __m512i),
                full: _mm512_loadu_si512(full.as_ptr() as *const __m512i),
                live: tail(n),
                top,
            }
        }
    }
}

/// The set-up of a fractal sum whose octave count, lacunarity and gain are
/// the same for every point and whose footprint is not: `LaneSetup::of`
/// in vector operations, but for the logarithm of the footprint, which is
/// the scalar `log2` of each lane.
struct PerFootprint<L: Lanes> {
    /// The set-up without a footprint (octave limit, lacunarity, gain).
    plain: Octaves<L>,
    /// `log2(lacunarity)`, or 1 ([`octave_base`]).
    base: L::R,
}

impl<L: Lanes> PerFootprint<L> {
    fn new(f: &Fractal<'_, L::R>) -> Option<Self> {
        let uniform = f.octaves.len() == 1 && f.lacunarity.len() == 1 && f.gain.len() == 1;
        let plain = Fractal { footprint: None, ..*f };
        // SAFETY: only made inside the kernels, which have the instructions.
        uniform.then(|| PerFootprint {
            plain: unsafe { Octaves::new(L::N, |_| LaneSetup::of(&plain, 0)) },
            base: octave_base(f.lacunarity[0]),
        })
    }

    /// The set-up of the points with footprints `fp` (at most `N`).
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn lanes(&self, fp: &[L::R]) -> Octaves<L> {
        let mut log = [L::R::ZERO; 16];
        for (l, f) in log.iter_mut().zip(fp) {
            *l = f.log2();
        }
        unsafe {
            let c = |v: f64| L::splat(L::R::from_f64(v));
            let r = |v: L::R| L::splat(v);
            let (zero, one) = (c(0.0), c(1.0));
            let clamp = |x: L, lo: L, hi: L| L::select(x.lt(lo), lo, L::select(x.gt(hi), hi, x));
            let max = r(L::R::from_i32(self.plain.top));
            // fbm_octave_count
            let footprint = L::load(fp);
            let n = c(-1.0).sub(L::load(&log[..fp.len()]).mul(c(0.5))).div(r(self.base));
            let n = L::select(n.nan(), zero, clamp(n, zero, max));
            let none = footprint.nan() | footprint.eq(c(f64::INFINITY));
            let n = L::select(none, zero, L::select(footprint.le(zero), max, n));
            // The whole octaves, and smoothstep(0.3, 0.7) of the rest.
            let whole = n.floor();
            let (e0, e1) = (L::R::from_f64(0.3), L::R::from_f64(0.7));
            let t = clamp(n.sub(whole).sub(r(e0)).div(r(e1 - e0)), zero, one);
            let fade_last = t.mul(t).mul(c(3.0).sub(c(2.0).mul(t)));
            Octaves { fade_last, full: whole.to_i32(), live: tail(fp.len()), ..self.plain }
        }
    }
}

#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn fractal3_slices<L: Lanes>(p: [&[L::R]; 3], f: &Fractal<'_, L::R>, out: &mut [L::R])
where
    L::R: Precision,
{
    unsafe {
        let k = Consts::<L>::load();
        // Parameters that are the same for every point are set up once.
        let uniform = f.octaves.len() == 1
            && f.lacunarity.len() == 1
            && f.gain.len() == 1
            && f.footprint.is_none_or(|s| s.len() == 1);
        let once = uniform.then(|| Octaves::<L>::new(L::N, |_| LaneSetup::of(f, 0)));
        // Else, often, only the footprint varies.
        let per_footprint = if uniform { None } else { PerFootprint::<L>::new(f) };
        for (j, o) in out.chunks_mut(L::N).enumerate() {
            let base = j * L::N;
            let r = base..base + o.len();
            let q = [L::load(&p[0][r.clone()]), L::load(&p[1][r.clone()]), L::load(&p[2][r.clone()])];
            let v = match (&once, &per_footprint, f.footprint) {
                (Some(s), _, _) => fractal3(&k, q, s, f.turbulent),
                (None, Some(s), Some(fp)) => fractal3(&k, q, &s.lanes(&fp[r]), f.turbulent),
                _ => fractal3(&k, q, &Octaves::new(o.len(), |i| LaneSetup::of(f, base + i)), f.turbulent),
            };
            v.store(o);
        }
    }
}

/// Whether this CPU runs these kernels: the extensions every function
/// here is compiled with (`target_feature`).
pub(super) fn available() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512bw")
        && std::arch::is_x86_feature_detected!("avx512dq")
        && std::arch::is_x86_feature_detected!("avx512vl")
        && std::arch::is_x86_feature_detected!("avx512vbmi")
        && std::arch::is_x86_feature_detected!("fma")
}

fn same<R: 'static, T: 'static>() -> bool {
    std::any::TypeId::of::<R>() == std::any::TypeId::of::<T>()
}

/// `s` as a slice of `T`; only called where `same::<R, T>()`.
fn cast<R: 'static, T: 'static>(s: &[R]) -> &[T] {
    assert!(same::<R, T>());
    // SAFETY: R and T are the same type.
    unsafe { std::slice::from_raw_parts(s.as_ptr() as *const T, s.len()) }
}

fn cast_mut<R: 'static, T: 'static>(s: &mut [R]) -> &mut [T] {
    assert!(same::<R, T>());
    // SAFETY: R and T are the same type.
    unsafe { std::slice::from_raw_parts_mut(s.as_mut_ptr() as *mut T, s.len()) }
}

fn cast_fractal<'a, R: Real, T: Real>(f: &Fractal<'a, R>) -> Fractal<'a, T> {
    Fractal {
        octaves: cast(f.octaves),
        lacunarity: cast(f.lacunarity),
        gain: cast(f.gain),
        footprint: f.footprint.map(cast),
        turbulent: f.turbulent,
    }
}

/// [`super::noise::noise3`] over slices of `out`'s length (or longer).
/// False, with nothing written, where the CPU lacks the instructions
/// ([`available`]).
pub(super) fn noise3_batch<R: Real>(p: [&[R]; 3], out: &mut [R]) -> bool {
    fn go<T: Precision>(p: [&[T]; 3], out: &mut [T]) {
        let n = out.len();
        // SAFETY: the caller checked the instructions.
        unsafe { noise3_slices::<T::L>(&p[0][..n], &p[1][..n], &p[2][..n], out) }
    }
    if !available() {
        return false;
    }
    if same::<R, f32>() {
        go::<f32>(p.map(cast), cast_mut(out));
    } else if same::<R, f64>() {
        go::<f64>(p.map(cast), cast_mut(out));
    } else {
        return false;
    }
    true
}

/// fBm or turbulence of [`super::noise::noise3`] over slices of `out`'s
/// length, the parameters checked by the caller ([`super::noise_simd::fractal_with`]).
/// False, with nothing written, where the CPU lacks the instructions.
pub(super) fn fractal3_batch<R: Real>(p: [&[R]; 3], f: &Fractal<'_, R>, out: &mut [R]) -> bool {
    fn go<T: Precision>(p: [&[T]; 3], f: &Fractal<'_, T>, out: &mut [T]) {
        let n = out.len();
        // SAFETY: the caller checked the instructions.
        unsafe { fractal3_slices::<T::L>(p.map(|s| &s[..n]), f, out) }
    }
    if !available() {
        return false;
    }
    if same::<R, f32>() {
        go::<f32>(p.map(cast), &cast_fractal(f), cast_mut(out));
    } else if same::<R, f64>() {
        go::<f64>(p.map(cast), &cast_fractal(f), cast_mut(out));
    } else {
        return false;
    }
    true
}
