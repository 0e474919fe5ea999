//! 3-D and 4-D noise, fBm and turbulence written with AVX-512 intrinsics:
//! the batched kernels of [`super::noise_simd`] on a CPU with AVX-512 VBMI,
//! bit for bit the values of the scalar functions of [`super::noise`].
//!
//! # Why by hand
//! The compiler-vectorised kernels look Perlin's table up with gathers
//! (seven per 16 points in 3-D) and pick each gradient by compares and
//! selects; in 4-D they lose to the per-point functions. Here the
//! 256-byte table lives in four registers and a lookup is two `vpermi2b`
//! and a blend, for 64 bytes at a time: each lane packs the hashes of one
//! level into the bytes of its word (byte additions wrap at 256, which is
//! the table's `& 255`), so the corner hashes of 16 f32 points take four
//! lookups (3-D) or eight (4-D), and those of 8 f64 points three or five. A
//! gradient factor is one `vpermps` (`vpermi2pd` in f64) from a 16-entry
//! register indexed by the hash's low four bits; 4-D's 32 entries take
//! `vpermi2ps`, or two `vpermi2pd` and a blend.
//!
//! # Same bits
//! Every value goes through the operations of the scalar code in its
//! order: the same fade and lerp (separate multiplies and adds, never
//! fused), and the gradient sum `g0 x + g1 y + g2 z (+ g3 w)` of the scalar
//! table's row. The sum is computed as `fma(g2, z, fma(g1, y, g0 x))`,
//! which rounds the same: each product by a factor of ±1 or 0 is exact, so
//! a fused add rounds what the separate add rounds, with the same sign rule
//! for zeros. The cell index is the low byte of the integer conversion of
//! `floor(x)` ([`Lanes::index`]). The tests of [`super::noise_simd`]
//! compare every instruction set with the scalar functions, bit for bit.

use std::arch::x86_64::*;

use super::Real;
use super::noise::{GRADIENTS_F32, GRADIENTS_F64, NOISE4_SCALE, P, TURBULENCE_MEAN, octave_base};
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

    /// The hashes of the 8 corners of 3-D cells, for cell indices `xi`,
    /// `yi`, `zi` in the low byte of each 32-bit lane: byte `dx * 2 + dy`
    /// of register `dz` holds the hash of corner `dx, dy, dz`, the scalar
    /// code's `perm(aa)`, `perm(ab)`, `perm(ba)`, `perm(bb)` (`dz = 0`) and
    /// `perm(aa + 1)` .. `perm(bb + 1)`.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn hash32(&self, xi: __m512i, yi: __m512i, zi: __m512i) -> [__m512i; 2] {
        // Bytes 0, 0, 1, 1 of each lane.
        let pairs = _mm512_set4_epi32(0x0d0d_0c0c, 0x0909_0808, 0x0505_0404, 0x0101_0000);
        unsafe {
            // [perm(xi), perm(xi + 1)] = [pa, pb]
            let r1 = self.lookup(spread32(xi, 0x0000_0100));
            // [a, a + 1, b, b + 1] with a = pa + yi, b = pb + yi
            let r2 = self.lookup(_mm512_add_epi8(_mm512_shuffle_epi8(r1, pairs), spread32(yi, 0x0100_0100)));
            // [aa, ab, ba, bb]
            let corner = _mm512_add_epi8(r2, spread32(zi, 0));
            [self.lookup(corner), self.lookup(_mm512_add_epi8(corner, _mm512_set1_epi32(0x0101_0101)))]
        }
    }

    /// [`Perm::hash32`] for cell indices in the low byte of each 64-bit
    /// lane: the eight hashes of a lane fit in its bytes (byte `dz * 4 + dx
    /// * 2 + dy`), so this takes three lookups.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn hash64(&self, xi: __m512i, yi: __m512i, zi: __m512i) -> __m512i {
        // Bytes 0, 0, 1, 1 of each lane, then 2, 3, 2, 3 (unused).
        let pairs = per_lane64(0x0302_0302_0101_0000);
        // Bytes 0, 1, 2, 3, 0, 1, 2, 3.
        let quads = per_lane64(0x0302_0100_0302_0100);
        unsafe {
            // [pa, pb]
            let r1 = self.lookup(spread64(xi, 0x0100));
            // [a, a + 1, b, b + 1]
            let r2 = self.lookup(_mm512_add_epi8(_mm512_shuffle_epi8(r1, pairs), spread64(yi, 0x0100_0100)));
            // [aa, ab, ba, bb, aa + 1, ab + 1, ba + 1, bb + 1]
            let corner = _mm512_add_epi8(_mm512_shuffle_epi8(r2, quads), spread64(zi, 0x0101_0101_0000_0000));
            self.lookup(corner)
        }
    }
}

/// The low byte of each 32-bit lane of `v` in its four bytes, plus `add`'s
/// bytes.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
fn spread32(v: __m512i, add: i32) -> __m512i {
    let spread = _mm512_set4_epi32(0x0c0c_0c0c, 0x0808_0808, 0x0404_0404, 0);
    _mm512_add_epi8(_mm512_shuffle_epi8(v, spread), _mm512_set1_epi32(add))
}

/// The same byte-shuffle pattern for every 64-bit lane: a shuffle picks
/// bytes from its own 128 bits, where the odd lane's bytes are 8 to 15.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
fn per_lane64(p: i64) -> __m512i {
    _mm512_set4_epi64(p + 0x0808_0808_0808_0808, p, p + 0x0808_0808_0808_0808, p)
}

/// The low byte of each 64-bit lane of `v` in its eight bytes, plus
/// `add`'s bytes.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
fn spread64(v: __m512i, add: i64) -> __m512i {
    _mm512_add_epi8(_mm512_shuffle_epi8(v, per_lane64(0)), _mm512_set1_epi64(add))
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
    /// The comparison `P` (`_CMP_LT_OQ`, ...; the ordered ones are false
    /// where either side is NaN).
    unsafe fn cmp<const P: i32>(self, b: Self) -> u16;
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
    /// The hashes of the corners of 3-D cells ([`Perm::hash32`]), corner
    /// `dz * 4 + dx * 2 + dy` in the low byte of each lane of its register
    /// (integer lanes as wide as `Self`'s).
    unsafe fn corners(perm: &Perm, i: [__m512i; 3]) -> [__m512i; 8];
    /// The same for 4-D cells, corner `dw * 8 + dz * 4 + dx * 2 + dy`: the
    /// 3-D hashes, plus `wi` (and `wi + 1`) looked up once more.
    unsafe fn corners4(perm: &Perm, i: [__m512i; 4]) -> [__m512i; 16];
    /// A 32-entry table of one gradient factor.
    type Table32: Copy;
    unsafe fn table32(t: &[Self::R; 32]) -> Self::Table32;
    /// The entry at the low five bits of each lane of `h`.
    unsafe fn pick32(t: &Self::Table32, h: __m512i) -> Self;
}

/// The arithmetic, comparisons and selects of a [`Lanes`] impl, from the
/// intrinsics of its width (`$mask`: the mask type of its compares).
macro_rules! arithmetic {
    ($t:ty, $mask:ty, $add:ident, $sub:ident, $mul:ident, $div:ident, $fma:ident, $round:ident, $abs:ident,
     $cmp:ident, $class:ident, $blend:ident) => {
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn add(self, b: $t) -> $t {
            $add(self, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn sub(self, b: $t) -> $t {
            $sub(self, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn mul(self, b: $t) -> $t {
            $mul(self, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn div(self, b: $t) -> $t {
            $div(self, b)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn fma(self, b: $t, c: $t) -> $t {
            $fma(self, b, c)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn floor(self) -> $t {
            $round::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn abs(self) -> $t {
            $abs(self)
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn cmp<const P: i32>(self, b: $t) -> u16 {
            u16::from($cmp::<P>(self, b))
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn nan(self) -> u16 {
            // Quiet and signalling NaN.
            u16::from($class::<0x81>(self))
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn non_finite(self) -> u16 {
            // Quiet NaN, +inf, -inf, signalling NaN.
            u16::from($class::<0x99>(self))
        }
        #[inline]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
        unsafe fn select(m: u16, a: $t, b: $t) -> $t {
            // The mask's bits past the lanes are ignored.
            $blend(m as $mask, b, a)
        }
    };
}

impl Lanes for __m512 {
    type R = f32;
    const N: usize = 16;
    type Table = __m512;

    arithmetic!(
        __m512,
        u16,
        _mm512_add_ps,
        _mm512_sub_ps,
        _mm512_mul_ps,
        _mm512_div_ps,
        _mm512_fmadd_ps,
        _mm512_roundscale_ps,
        _mm512_abs_ps,
        _mm512_cmp_ps_mask,
        _mm512_fpclass_ps_mask,
        _mm512_mask_blend_ps
    );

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
    unsafe fn corners(perm: &Perm, i: [__m512i; 3]) -> [__m512i; 8] {
        let h = unsafe { perm.hash32(i[0], i[1], i[2]) };
        std::array::from_fn(|k| _mm512_srlv_epi32(h[k / 4], _mm512_set1_epi32(8 * (k % 4) as i32)))
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn corners4(perm: &Perm, i: [__m512i; 4]) -> [__m512i; 16] {
        unsafe {
            let h = perm.hash32(i[0], i[1], i[2]);
            let w = spread32(i[3], 0);
            let w1 = _mm512_add_epi8(w, _mm512_set1_epi32(0x0101_0101));
            let h4 = [h[0], h[1]].map(|r| [w, w1].map(|w| perm.lookup(_mm512_add_epi8(r, w))));
            // Register dw * 2 + dz.
            let h4 = [h4[0][0], h4[1][0], h4[0][1], h4[1][1]];
            std::array::from_fn(|k| _mm512_srlv_epi32(h4[k / 4], _mm512_set1_epi32(8 * (k % 4) as i32)))
        }
    }
    type Table32 = (__m512, __m512);
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn table32(t: &[f32; 32]) -> (__m512, __m512) {
        unsafe { (_mm512_loadu_ps(t.as_ptr()), _mm512_loadu_ps(t.as_ptr().add(16))) }
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn pick32(t: &(__m512, __m512), h: __m512i) -> __m512 {
        _mm512_permutex2var_ps(t.0, h, t.1)
    }
}

impl Lanes for __m512d {
    type R = f64;
    const N: usize = 8;
    /// Entries 0..8 and 8..16.
    type Table = (__m512d, __m512d);

    arithmetic!(
        __m512d,
        u8,
        _mm512_add_pd,
        _mm512_sub_pd,
        _mm512_mul_pd,
        _mm512_div_pd,
        _mm512_fmadd_pd,
        _mm512_roundscale_pd,
        _mm512_abs_pd,
        _mm512_cmp_pd_mask,
        _mm512_fpclass_pd_mask,
        _mm512_mask_blend_pd
    );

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
    unsafe fn corners(perm: &Perm, i: [__m512i; 3]) -> [__m512i; 8] {
        let h = unsafe { perm.hash64(i[0], i[1], i[2]) };
        std::array::from_fn(|k| _mm512_srlv_epi64(h, _mm512_set1_epi64(8 * k as i64)))
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn corners4(perm: &Perm, i: [__m512i; 4]) -> [__m512i; 16] {
        unsafe {
            let h = perm.hash64(i[0], i[1], i[2]);
            let w = spread64(i[3], 0);
            let h4 = [
                perm.lookup(_mm512_add_epi8(h, w)),
                perm.lookup(_mm512_add_epi8(h, _mm512_add_epi8(w, _mm512_set1_epi8(1)))),
            ];
            std::array::from_fn(|k| _mm512_srlv_epi64(h4[k / 8], _mm512_set1_epi64(8 * (k % 8) as i64)))
        }
    }
    /// Entries 0..8, 8..16, 16..24, 24..32.
    type Table32 = [__m512d; 4];
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn table32(t: &[f64; 32]) -> [__m512d; 4] {
        unsafe { [0, 1, 2, 3].map(|k| _mm512_loadu_pd(t.as_ptr().add(8 * k))) }
    }
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn pick32(t: &[__m512d; 4], h: __m512i) -> __m512d {
        let lo = _mm512_permutex2var_pd(t[0], h, t[1]);
        let hi = _mm512_permutex2var_pd(t[2], h, t[3]);
        _mm512_mask_blend_pd(_mm512_test_epi64_mask(h, _mm512_set1_epi64(16)), lo, hi)
    }
}

/// A mask of the first `n` lanes (`n <= 16`).
#[inline(always)]
fn tail(n: usize) -> u16 {
    if n >= 16 { u16::MAX } else { (1u16 << n) - 1 }
}

/// The per-axis columns of a gradient table with `N` rows of `[R; 4]`.
fn columns<R: Real, const N: usize, const A: usize>(rows: &[[R; 4]; N]) -> [[R; N]; A] {
    std::array::from_fn(|axis| std::array::from_fn(|h| rows[h][axis]))
}

/// What a kernel of one precision needs: its lane type, and the tables.
trait Precision: Real {
    type L: Lanes<R = Self>;
    /// [`super::noise`]'s gradient tables, 3-D and 4-D.
    fn gradients() -> &'static super::noise::Gradients<Self>;
}

impl Precision for f32 {
    type L = __m512;
    fn gradients() -> &'static super::noise::Gradients<f32> {
        &GRADIENTS_F32
    }
}

impl Precision for f64 {
    type L = __m512d;
    fn gradients() -> &'static super::noise::Gradients<f64> {
        &GRADIENTS_F64
    }
}

/// What every kernel call loads once: the permutation, and the gradient
/// factors one table per axis.
struct Consts<L: Lanes> {
    perm: Perm,
    grad3: [L::Table; 3],
    grad4: [L::Table32; 4],
}

impl<L: Lanes> Consts<L>
where
    L::R: Precision,
{
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn load() -> Self {
        let g = <L::R as Precision>::gradients();
        let c3: [[L::R; 16]; 3] = columns(&g.g3);
        let c4: [[L::R; 32]; 4] = columns(&g.g4);
        unsafe {
            Consts {
                perm: Perm::load(),
                grad3: c3.each_ref().map(|c| L::table(c)),
                grad4: c4.each_ref().map(|c| L::table32(c)),
            }
        }
    }
}

/// `x.clamp(lo, hi)` as Rust's `clamp` computes it (a NaN `x` stays NaN).
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn clamp<L: Lanes>(x: L, lo: L, hi: L) -> L {
    unsafe { L::select(x.cmp::<_CMP_LT_OQ>(lo), lo, L::select(x.cmp::<_CMP_GT_OQ>(hi), hi, x)) }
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

/// `g0 x + g1 y + g2 z` for the 3-D gradient row at the low four bits of
/// each lane of `h`.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn grad3<L: Lanes>(k: &Consts<L>, h: __m512i, x: L, y: L, z: L) -> L {
    let g = &k.grad3;
    unsafe { L::pick(&g[2], h).fma(z, L::pick(&g[1], h).fma(y, L::pick(&g[0], h).mul(x))) }
}

/// `g0 x + g1 y + g2 z + g3 w` for the 4-D gradient row at the low five
/// bits of each lane of `h`.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn grad4<L: Lanes>(k: &Consts<L>, h: __m512i, x: L, y: L, z: L, w: L) -> L {
    let g = &k.grad4;
    unsafe {
        let t = L::pick32(&g[1], h).fma(y, L::pick32(&g[0], h).mul(x));
        L::pick32(&g[3], h).fma(w, L::pick32(&g[2], h).fma(z, t))
    }
}

/// Non-finite points replaced by the origin, and the mask of them (whose
/// results are 0).
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn finite_or_origin<L: Lanes, const D: usize>(p: [L; D]) -> (u16, [L; D]) {
    unsafe {
        let bad = p.iter().fold(0, |m, v| m | v.non_finite());
        let zero = L::splat(L::R::ZERO);
        (bad, p.map(|v| L::select(bad, zero, v)))
    }
}

/// [`super::noise::noise3`] of each lane.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn noise3<L: Lanes>(k: &Consts<L>, p: [L; 3]) -> L {
    unsafe {
        let one = L::splat(L::R::ONE);
        let (bad, p) = finite_or_origin(p);
        let [(xi, x), (yi, y), (zi, z)] = p.map(|v| cell(v));
        let (u, v, w) = (fade(x), fade(y), fade(z));
        let (x1, y1, z1) = (x.sub(one), y.sub(one), z.sub(one));
        let h = L::corners(&k.perm, [xi, yi, zi]);
        let slice = |c: usize, z: L| {
            lerp(
                v,
                lerp(u, grad3(k, h[c], x, y, z), grad3(k, h[c + 2], x1, y, z)),
                lerp(u, grad3(k, h[c + 1], x, y1, z), grad3(k, h[c + 3], x1, y1, z)),
            )
        };
        let n = lerp(w, slice(0, z), slice(4, z1));
        L::select(bad, L::splat(L::R::ZERO), clamp(n, L::splat(-L::R::ONE), one))
    }
}

/// [`super::noise::noise4`] of each lane.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn noise4<L: Lanes>(k: &Consts<L>, p: [L; 4]) -> L {
    unsafe {
        let one = L::splat(L::R::ONE);
        let (bad, p) = finite_or_origin(p);
        let [(xi, x), (yi, y), (zi, z), (wi, w)] = p.map(|v| cell(v));
        let (fx, fy, fz, fw) = (fade(x), fade(y), fade(z), fade(w));
        let (x1, y1, z1, w1) = (x.sub(one), y.sub(one), z.sub(one), w.sub(one));
        let h = L::corners4(&k.perm, [xi, yi, zi, wi]);
        // Corner dw * 8 + dz * 4 + dx * 2 + dy.
        let slice = |c: usize, w: L| {
            lerp(
                fz,
                lerp(
                    fy,
                    lerp(fx, grad4(k, h[c], x, y, z, w), grad4(k, h[c + 2], x1, y, z, w)),
                    lerp(fx, grad4(k, h[c + 1], x, y1, z, w), grad4(k, h[c + 3], x1, y1, z, w)),
                ),
                lerp(
                    fy,
                    lerp(fx, grad4(k, h[c + 4], x, y, z1, w), grad4(k, h[c + 6], x1, y, z1, w)),
                    lerp(fx, grad4(k, h[c + 5], x, y1, z1, w), grad4(k, h[c + 7], x1, y1, z1, w)),
                ),
            )
        };
        let n = lerp(fw, slice(0, w), slice(8, w1)).mul(L::splat(L::R::from_f64(NOISE4_SCALE)));
        L::select(bad, L::splat(L::R::ZERO), clamp(n, L::splat(-L::R::ONE), one))
    }
}

/// The noise of dimension `D` (3 or 4) of each lane.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn noise_d<L: Lanes, const D: usize>(k: &Consts<L>, p: [L; D]) -> L {
    unsafe {
        if D == 3 {
            noise3(k, std::array::from_fn(|c| p[c]))
        } else {
            noise4(k, std::array::from_fn(|c| p[c.min(D - 1)]))
        }
    }
}

/// `out[i] = noiseD(p[0][i], ..)`; the slices have `out`'s length.
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn noise_slices<L: Lanes, const D: usize>(p: [&[L::R]; D], out: &mut [L::R])
where
    L::R: Precision,
{
    unsafe {
        let k = Consts::<L>::load();
        for (j, o) in out.chunks_mut(L::N).enumerate() {
            let r = j * L::N..j * L::N + o.len();
            noise_d::<L, D>(&k, p.map(|s| L::load(&s[r.clone()]))).store(o);
        }
    }
}

/// The fractal sum of `D`-dimensional noise over each lane, the scalar
/// loop of [`super::noise`] with a mask per lane.
#[inline]
#[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
unsafe fn fractal<L: Lanes, const D: usize>(k: &Consts<L>, p: [L; D], s: &Octaves<L>, turbulent: bool) -> L {
    unsafe {
        let zero = L::splat(L::R::ZERO);
        let one = L::splat(L::R::ONE);
        let mean = L::splat(L::R::from_f64(TURBULENCE_MEAN));
        let (min_pos, max) = (L::splat(L::R::MIN_POSITIVE), L::splat(L::R::MAX));
        let faded_any = s.fade_last.cmp::<_CMP_GT_OQ>(zero);
        let (mut sum, mut amplitude, mut frequency) = (zero, one, one);
        let mut live = s.live;
        for octave in 0..s.top {
            let a = amplitude.abs();
            let o = _mm512_set1_epi32(octave);
            let keep =
                live & _mm512_cmplt_epi32_mask(o, s.max) & a.cmp::<_CMP_GE_OQ>(min_pos) & a.cmp::<_CMP_LE_OQ>(max);
            let full = keep & _mm512_cmplt_epi32_mask(o, s.full);
            let faded = keep & !full & _mm512_cmpeq_epi32_mask(o, s.full) & faded_any;
            let on = if turbulent { keep } else { full | faded };
            if on == 0 {
                break;
            }
            live = on;
            let v = if full | faded != 0 { noise_d::<L, D>(k, p.map(|c| c.mul(frequency))) } else { zero };
            let shaped = if turbulent { v.abs() } else { v };
            let partial = if turbulent { lerp(s.fade_last, mean, shaped) } else { s.fade_last.mul(shaped) };
            let term = L::select(full, shaped, L::select(faded, partial, mean));
            sum = L::select(on, sum.add(amplitude.mul(term)), sum);
            frequency = L::select(on, frequency.mul(s.lacunarity), frequency);
            amplitude = L::select(on, amplitude.mul(s.gain), amplitude);
        }
        // `clamp(-MAX, MAX)`, NaN kept.
        let neg = L::splat(-L::R::MAX);
        clamp(sum, neg, max)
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
    /// `None` unless the octave count, lacunarity and gain are uniform.
    #[inline]
    #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl,avx512vbmi,fma")]
    unsafe fn new(f: &Fractal<'_, L::R>) -> Option<Self> {
        if !(f.octaves.len() == 1 && f.lacunarity.len() == 1 && f.gain.len() == 1) {
            return None;
        }
        let plain = Fractal { footprint: None, ..*f };
        let plain = unsafe { Octaves::new(L::N, |_| LaneSetup::of(&plain, 0)) };
        Some(PerFootprint { plain, base: octave_base(f.lacunarity[0]) })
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
            let max = r(L::R::from_i32(self.plain.top));
            // fbm_octave_count
            let footprint = L::load(fp);
            let n = c(-1.0).sub(L::load(&log[..fp.len()]).mul(c(0.5))).div(r(self.base));
            let n = L::select(n.nan(), zero, clamp(n, zero, max));
            let none = footprint.nan() | footprint.cmp::<_CMP_EQ_OQ>(c(f64::INFINITY));
            let n = L::select(none, zero, L::select(footprint.cmp::<_CMP_LE_OQ>(zero), max, n));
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
unsafe fn fractal_slices<L: Lanes, const D: usize>(p: [&[L::R]; D], f: &Fractal<'_, L::R>, out: &mut [L::R])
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
            let q = p.map(|s| L::load(&s[r.clone()]));
            let v = match (&once, &per_footprint, f.footprint) {
                (Some(s), _, _) => fractal(&k, q, s, f.turbulent),
                (None, Some(s), Some(fp)) => fractal(&k, q, &s.lanes(&fp[r]), f.turbulent),
                _ => fractal(&k, q, &Octaves::new(o.len(), |i| LaneSetup::of(f, base + i)), f.turbulent),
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

/// [`super::noise::noise3`] or [`super::noise::noise4`] (`D` = 3 or 4)
/// over slices of `out`'s length (or longer). False, with nothing written,
/// where the CPU lacks the instructions ([`available`]) or `D` is another.
pub(super) fn noise_batch<R: Real, const D: usize>(p: [&[R]; D], out: &mut [R]) -> bool {
    fn go<T: Precision, const D: usize>(p: [&[T]; D], out: &mut [T]) {
        let n = out.len();
        // SAFETY: the caller checked the instructions.
        unsafe { noise_slices::<T::L, D>(p.map(|s| &s[..n]), out) }
    }
    if !(D == 3 || D == 4) || !available() {
        return false;
    }
    if same::<R, f32>() {
        go::<f32, D>(p.map(cast), cast_mut(out));
    } else if same::<R, f64>() {
        go::<f64, D>(p.map(cast), cast_mut(out));
    } else {
        return false;
    }
    true
}

/// fBm or turbulence of 3-D or 4-D noise over slices of `out`'s length,
/// the parameters checked by the caller ([`super::noise_simd::fractal_with`]).
/// False, with nothing written, where the CPU lacks the instructions.
pub(super) fn fractal_batch<R: Real, const D: usize>(p: [&[R]; D], f: &Fractal<'_, R>, out: &mut [R]) -> bool {
    fn go<T: Precision, const D: usize>(p: [&[T]; D], f: &Fractal<'_, T>, out: &mut [T]) {
        let n = out.len();
        // SAFETY: the caller checked the instructions.
        unsafe { fractal_slices::<T::L, D>(p.map(|s| &s[..n]), f, out) }
    }
    if !(D == 3 || D == 4) || !available() {
        return false;
    }
    if same::<R, f32>() {
        go::<f32, D>(p.map(cast), &cast_fractal(f), cast_mut(out));
    } else if same::<R, f64>() {
        go::<f64, D>(p.map(cast), &cast_fractal(f), cast_mut(out));
    } else {
        return false;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::super::noise_simd::Isa;
    use super::*;

    /// Where the dispatch picks AVX-512, these kernels run (its feature
    /// set includes theirs), for 3-D and 4-D and only those; their values
    /// are pinned bit for bit by the tests of `noise_simd`.
    #[test]
    fn the_hand_written_kernels_run_where_avx512_is_picked() {
        if Isa::Avx512.available() {
            assert!(available());
        }
        let x: Vec<f32> = (0..37).map(|i| i as f32 * 0.37 - 5.0).collect();
        let mut out = vec![7.0f32; x.len()];
        assert_eq!(noise_batch::<f32, 3>([&x, &x, &x], &mut out), available());
        assert_eq!(noise_batch::<f32, 4>([&x, &x, &x, &x], &mut out), available());
        assert!(!noise_batch::<f32, 2>([&x, &x], &mut out));
        let one = [1.0f64];
        let f = Fractal { octaves: &one, lacunarity: &one, gain: &one, footprint: None, turbulent: false };
        let x64: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
        let mut out64 = vec![7.0; x.len()];
        assert_eq!(fractal_batch::<f64, 3>([&x64, &x64, &x64], &f, &mut out64), available());
        if available() {
            // One octave of gain 1 is the noise itself.
            for (i, &v) in x64.iter().enumerate() {
                assert_eq!(out64[i].to_bits(), super::super::noise::noise3(v, v, v).to_bits());
            }
        }
    }
}
