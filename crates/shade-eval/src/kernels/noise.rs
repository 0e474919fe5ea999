//! Gradient noise: Ken Perlin's improved noise (2002) in 1 to 4 dimensions,
//! and the fractal sums built on it (fBm, turbulence) with pbrt-v4's
//! antialiasing octave clamp.
//!
//! Every function is total: any input, huge, subnormal, infinite or NaN,
//! gives a finite result inside the documented range.
//!
//! # Lattice
//! All dimensions share Perlin's 256-entry permutation table
//! ([`PERMUTATION`]), so every noise is periodic with period 256 along each
//! axis. The lattice cell of a coordinate `x` is `xi = floor(x)`, computed in
//! floating point, and its table index is `xi - 256 floor(xi / 256)` (an
//! integer in `0..=255`, exact in floating point). This equals Java's
//! `(int)Math.floor(x) & 255` wherever that is defined (`|x| < 2^31`) and stays
//! defined beyond it (1e10, 3e38), where an integer conversion would
//! saturate or overflow. The fraction inside the cell is `x - xi`, also
//! exact. From 2^23 (f32) or 2^52 (f64) on, every representable coordinate
//! is an integer, so the fraction is 0 and the noise there is 0: large
//! coordinates lose detail, never definedness.
//!
//! The code computes the same numbers without calling `floor` (a library
//! call on x86-64 without SSE4.1): for `|x| < 2^63` truncation to i64 is
//! exact and a compare turns it into floor; for `|x| >= 2^63` every float
//! is a multiple of 2^11, so the index and the fraction are 0. The tests
//! check it against the float formula above and against Java's.
//!
//! # Accuracy
//! In f64, [`noise3`] reproduces Perlin's Java reference (the tests require
//! 1e-12 on the stored reference points; it matches them bit for bit). In
//! f32 the error is dominated by the rounding of the *inputs*: at most
//! `L * sum_i |x_i - f32(x_i)|` with `L` a bound on the partial derivatives
//! ([`NOISE3_LIPSCHITZ`]), plus at most 134 u (u = 2^-24) of arithmetic.
//! Measured: 8.7e-7 on the reference points in [-10, 10], 6.1e-5 on those
//! in [-1000, 1000]; about 1.2 ulp(|p|) in general (1.2e-3 at 1e4, 1.2e-2
//! at 1e5).

use super::Real;

/// Ken Perlin's permutation of 0..=255, from the Java reference
/// implementation of improved noise (2002). It is the only source of
/// randomness of every noise here.
pub const PERMUTATION: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69, 142, 8, 99, 37, 240,
    21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219, 203, 117, 35, 11, 32, 57, 177, 33, 88,
    237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175, 74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83,
    111, 229, 122, 60, 211, 133, 230, 220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1, 216,
    80, 73, 209, 76, 132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173, 186,
    3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206, 59, 227, 47, 16, 58, 17,
    182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163, 70, 221, 153, 101, 155, 167, 43, 172, 9, 129,
    22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232, 178, 185, 112, 104, 218, 246, 97, 228, 251, 34, 242, 193, 238,
    210, 144, 12, 191, 179, 162, 241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157, 184,
    84, 204, 176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141, 128, 195,
    78, 66, 215, 61, 156, 180,
];

/// The permutation repeated twice (`P[i] = PERMUTATION[i & 255]`, as in the
/// Java reference), so that `P[P[x] + y + 1]` never wraps. Every index used
/// is below 512; the lookups mask with 511 so that no bounds check remains.
pub(super) static P: [u8; 512] = {
    let mut p = [0u8; 512];
    let mut i = 0;
    while i < 512 {
        p[i] = PERMUTATION[i & 255];
        i += 1;
    }
    p
};

#[inline(always)]
fn perm(i: usize) -> usize {
    P[i & 511] as usize
}

/// `1 / 4`: scale of [`noise1`]. The unscaled 1-D noise is
/// `lerp(s(t), g0 t, g1 (t - 1))` with gradients `g` in ±1..±8; its bound
/// `8 max_t (t (1 - s) + (1 - t) s)` is 8 * 1/2 = 4, reached at `t = 1/2` when
/// `g0 = 8, g1 = -8`, a pair that Perlin's table holds (the tests check that
/// the scaled noise reaches 1).
pub const NOISE1_SCALE: f64 = 0.25;

/// `1`: scale of [`noise2`]. With the 8 gradients (±1, ±1), (±1, 0), (0, ±1)
/// (the 12 edge gradients of improved noise projected on a plane) the best
/// a corner can contribute is `|dx| + |dy|`, whose fade-weighted sum is
/// `b(tx) + b(ty)` with `b(t) = t (1 - s(t)) + (1 - t) s(t) <= 1/2`: the
/// bound is 1, at the cell centre when all four gradients point at it.
pub const NOISE2_SCALE: f64 = 1.0;

/// `0.719`: scale of [`noise4`], measured. With the 32 edge gradients of
/// the 4-cube (one coordinate 0, the others ±1) a corner contributes at
/// most the sum of its three largest `|d_i|`; the fade-weighted best case
/// over a cell peaks at 1.5366 (off-centre, at (0.492, 0.5, 0.482, 0.356)
/// and its permutations and mirror images), but no cell of Perlin's table comes near it: the
/// unscaled noise at the centre of each of the 2^32 cells of the period,
/// followed by a grid and hill-climbing search in the 1893 cells whose
/// centre exceeds 1.05, peaks at 1.3908. `0.719 * 1.3908 = 0.99999`, so
/// the range is [-1, 1] and reached; the final clamp covers the theoretical
/// excess of any cell the search missed.
pub const NOISE4_SCALE: f64 = 0.719;

/// Bound on each partial derivative of [`noise3`] (`|dn/dx_i| <= L`),
/// used for the f32 error bound `L * sum_i |x_i - f32(x_i)|`. The fade
/// derivative is at most 15/8 and the difference of two corner values at
/// most 4, plus 1 for the gradient itself: `15/8 * 4 + 1 = 8.5` is a proof
/// bound. Central differences at 2e7 random points find at most 3.34, so
/// the bound is loose by a factor of about 2.5.
pub const NOISE3_LIPSCHITZ: f64 = 8.5;

/// Offsets added to `p` for the three components of [`vnoise3`]. They are
/// dyadic (multiples of 1/1024), so f32 and f64 add exactly the same
/// numbers, and far apart modulo the period 256 with unrelated fractions,
/// so the three components are decorrelated.
pub const VNOISE3_OFFSETS: [[f64; 3]; 3] = [
    [31.416015625, -47.853515625, 12.79296875],
    [-73.150390625, 19.3515625, -55.626953125],
    [88.21875, -5.93359375, 61.48046875],
];

/// Most octaves any fractal sum takes; larger counts are clamped.
pub const MAX_OCTAVES: i32 = 64;

/// Mean of `|noise3|`, added for octaves that turbulence clamps away.
/// Measured: 0.2199 (standard error 0.0004) over 200,000 uniformly random
/// points in [-1000, 1000]^3 (`shadec eval 'abs(noise(P))' --precision
/// f64`, docs/accuracy.md). pbrt-v4 uses 0.2, which makes a fully clamped
/// turbulence 9% darker than its point-sampled mean.
pub const TURBULENCE_MEAN: f64 = 0.22;

/// Cell index (0..=255) and fraction of a finite coordinate. The fraction
/// is in [0, 1), or exactly 1 for a tiny negative `x` (as in Java: `x -
/// floor(x)` rounds to 1), the same point as fraction 0 of the next cell.
#[inline(always)]
fn lattice<R: Real>(x: R) -> (usize, R) {
    let xd = x.to_f64();
    if xd.abs() < 9223372036854775808.0 {
        // |x| < 2^63: truncation to i64 is exact, corrected to floor.
        // floor(x) is representable in R, so the conversions are exact.
        let t = xd as i64;
        let i = t - ((xd < t as f64) as i64);
        ((i & 255) as usize, x - R::from_f64(i as f64))
    } else {
        // |x| >= 2^63: x is an integer multiple of 2^11 (f64) or 2^40
        // (f32), so floor(x) = x, the index x mod 256 is 0 and so is the
        // fraction.
        (0, R::ZERO)
    }
}

/// Perlin's quintic fade `6t^5 - 15t^4 + 10t^3`, in the Java reference's
/// evaluation order.
#[inline(always)]
pub(super) fn fade<R: Real>(t: R) -> R {
    t * t * t * (t * (t * R::from_f64(6.0) - R::from_f64(15.0)) + R::from_f64(10.0))
}

#[inline(always)]
pub(super) fn lerp<R: Real>(t: R, a: R, b: R) -> R {
    a + t * (b - a)
}

/// `smoothstep(e0, e1, x)` with the usual cubic `3t^2 - 2t^3`.
#[inline(always)]
pub(super) fn smoothstep<R: Real>(e0: R, e1: R, x: R) -> R {
    let t = ((x - e0) / (e1 - e0)).clamp(R::ZERO, R::ONE);
    t * t * (R::from_f64(3.0) - R::TWO * t)
}

/// The gradient tables, one row per hash value, padded to 4 lanes. They are
/// built at compile time from the branchy definitions (Perlin's Java `grad`
/// for 3-D), so a gradient is three loads and a dot product, with no
/// unpredictable branch. A dot product with entries in {-1, 0, 1} rounds
/// exactly like Java's `±u ± v`.
pub(super) struct Gradients<T> {
    /// 1-D: `±(1 + (h & 7))`, negative when `h & 8`.
    pub(super) g1: [T; 16],
    /// 2-D: (±1, ±1), (±1, 0), (0, ±1).
    pub(super) g2: [[T; 2]; 8],
    /// 3-D: Perlin's 12 edge gradients of the cube, 4 repeated.
    pub(super) g3: [[T; 4]; 16],
    /// 4-D: the 32 edge gradients of the 4-cube; `h >> 3` is the zero
    /// coordinate, bits 0..2 the signs of the other three, in order.
    pub(super) g4: [[T; 4]; 32],
}

const fn sign(negative: bool) -> f64 {
    if negative { -1.0 } else { 1.0 }
}

macro_rules! gradients {
    ($t:ty) => {{
        let mut g = Gradients::<$t> { g1: [0.0; 16], g2: [[0.0; 2]; 8], g3: [[0.0; 4]; 16], g4: [[0.0; 4]; 32] };
        let mut h = 0;
        while h < 16 {
            g.g1[h] = (sign(h & 8 != 0) * (1 + (h & 7)) as f64) as $t;
            // Java: u = h < 8 ? x : y; v = h < 4 ? y : h == 12 || h == 14 ? x : z;
            // ((h & 1) == 0 ? u : -u) + ((h & 2) == 0 ? v : -v).
            let u = if h < 8 { 0 } else { 1 };
            let v = if h < 4 {
                1
            } else if h == 12 || h == 14 {
                0
            } else {
                2
            };
            g.g3[h][u] += sign(h & 1 != 0) as $t;
            g.g3[h][v] += sign(h & 2 != 0) as $t;
            h += 1;
        }
        let mut h = 0;
        while h < 8 {
            if h < 4 {
                g.g2[h] = [sign(h & 1 != 0) as $t, sign(h & 2 != 0) as $t];
            } else {
                g.g2[h][if h < 6 { 0 } else { 1 }] = sign(h & 1 != 0) as $t;
            }
            h += 1;
        }
        let mut h = 0;
        while h < 32 {
            let zero = h >> 3;
            let (mut axis, mut bit) = (0, 0);
            while axis < 4 {
                if axis != zero {
                    g.g4[h][axis] = sign(h & (1 << bit) != 0) as $t;
                    bit += 1;
                }
                axis += 1;
            }
            h += 1;
        }
        g
    }};
}

pub(super) static GRADIENTS_F32: Gradients<f32> = gradients!(f32);
pub(super) static GRADIENTS_F64: Gradients<f64> = gradients!(f64);

/// The table in R's own precision, when R is f32 or f64 (always, in this
/// crate). The type test is resolved at compile time.
#[inline(always)]
fn native<R: Real>() -> Option<&'static Gradients<R>> {
    use std::any::Any;
    let t64: &'static dyn Any = &GRADIENTS_F64;
    let t32: &'static dyn Any = &GRADIENTS_F32;
    t64.downcast_ref().or_else(|| t32.downcast_ref())
}

#[inline(always)]
fn grad1<R: Real>(hash: usize, x: R) -> R {
    let h = hash & 15;
    match native::<R>() {
        Some(g) => g.g1[h] * x,
        None => R::from_f64(GRADIENTS_F64.g1[h]) * x,
    }
}

#[inline(always)]
fn grad2<R: Real>(hash: usize, x: R, y: R) -> R {
    let h = hash & 7;
    match native::<R>() {
        Some(g) => g.g2[h][0] * x + g.g2[h][1] * y,
        None => {
            let g = &GRADIENTS_F64.g2[h];
            R::from_f64(g[0]) * x + R::from_f64(g[1]) * y
        }
    }
}

#[inline(always)]
fn grad3<R: Real>(hash: usize, x: R, y: R, z: R) -> R {
    let h = hash & 15;
    match native::<R>() {
        Some(g) => g.g3[h][0] * x + g.g3[h][1] * y + g.g3[h][2] * z,
        None => {
            let g = &GRADIENTS_F64.g3[h];
            R::from_f64(g[0]) * x + R::from_f64(g[1]) * y + R::from_f64(g[2]) * z
        }
    }
}

#[inline(always)]
fn grad4<R: Real>(hash: usize, x: R, y: R, z: R, w: R) -> R {
    let h = hash & 31;
    match native::<R>() {
        Some(g) => {
            let g = &g.g4[h];
            g[0] * x + g[1] * y + g[2] * z + g[3] * w
        }
        None => {
            let g = &GRADIENTS_F64.g4[h];
            R::from_f64(g[0]) * x + R::from_f64(g[1]) * y + R::from_f64(g[2]) * z + R::from_f64(g[3]) * w
        }
    }
}

/// One-dimensional improved gradient noise.
///
/// `noise1(x) = 1/4 * lerp(s(t), g0 t, g1 (t - 1))` with `t = x - floor(x)`,
/// `s(t) = 6t^5 - 15t^4 + 10t^3` and gradients `g = ±1..±8` hashed from the
/// lattice points by Perlin's table (see [`NOISE1_SCALE`] for the scale).
///
/// Range: [-1, 1]; 0 at every integer; period 256. Infinite or NaN `x`
/// gives 0.
#[inline]
pub fn noise1<R: Real>(x: R) -> R {
    if !x.is_finite() {
        return R::ZERO;
    }
    let (xi, x) = lattice(x);
    let one = R::ONE;
    let n = lerp(fade(x), grad1(perm(xi), x), grad1(perm(xi + 1), x - one));
    (n * R::from_f64(NOISE1_SCALE)).clamp(-one, one)
}

/// Two-dimensional improved gradient noise.
///
/// The bilinear blend, by the quintic fade `s(t) = 6t^5 - 15t^4 + 10t^3` of
/// the fractions, of `g_c . (p - c)` over the four corners `c` of the
/// lattice cell, with `g_c` one of (±1, ±1), (±1, 0), (0, ±1) chosen by
/// `P[P[cx] + cy] & 7`. Scale 1 ([`NOISE2_SCALE`]).
///
/// Range: [-1, 1]; 0 at lattice points; period 256 in each axis. A
/// non-finite coordinate gives 0.
#[inline]
pub fn noise2<R: Real>(x: R, y: R) -> R {
    if !(x.is_finite() && y.is_finite()) {
        return R::ZERO;
    }
    let (xi, x) = lattice(x);
    let (yi, y) = lattice(y);
    let one = R::ONE;
    let (u, v) = (fade(x), fade(y));
    let a = perm(xi) + yi;
    let b = perm(xi + 1) + yi;
    let n = lerp(
        v,
        lerp(u, grad2(perm(a), x, y), grad2(perm(b), x - one, y)),
        lerp(u, grad2(perm(a + 1), x, y - one), grad2(perm(b + 1), x - one, y - one)),
    );
    (n * R::from_f64(NOISE2_SCALE)).clamp(-one, one)
}

/// Ken Perlin's improved noise (SIGGRAPH 2002), exactly as his Java
/// reference computes it.
///
/// `noise3(p)` is the trilinear blend, by the quintic fade
/// `s(t) = 6t^5 - 15t^4 + 10t^3` of the fractions `t = p - floor(p)`, of
/// `grad(h_c, p - c)` over the eight corners `c` of the lattice cell, where
/// `h_c = P[P[P[cx] + cy] + cz]` and `grad` picks one of the 12 edge
/// gradients (±1, ±1, 0), (±1, 0, ±1), (0, ±1, ±1) by `h_c & 15`.
///
/// Range: [-1, 1]. 0 at every lattice point; period 256 in each axis. A
/// non-finite coordinate gives 0.
///
/// The result is clamped to [-1, 1], and that clamp is not only a guard
/// against rounding: Perlin's formula itself can exceed 1. The best case of
/// the fade-weighted corner terms peaks at 1.03635 off-centre (at fractions
/// (0.5, 0.4815, 0.3553) and their mirror images), and Perlin's table
/// realises it: a grid search refined by hill climbing in each of the 2^24
/// cells of the period finds 1.0363538 near (19.3553, 95.5185, 5.5), and
/// about 2.5e-8 of space (5 of 2e8 random points) where |Java| > 1. There
/// this function returns ±1 where the Java reference does not; everywhere
/// else it is the Java value.
#[inline]
pub fn noise3<R: Real>(x: R, y: R, z: R) -> R {
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return R::ZERO;
    }
    let (xi, x) = lattice(x);
    let (yi, y) = lattice(y);
    let (zi, z) = lattice(z);
    let one = R::ONE;
    let (u, v, w) = (fade(x), fade(y), fade(z));
    let a = perm(xi) + yi;
    let aa = perm(a) + zi;
    let ab = perm(a + 1) + zi;
    let b = perm(xi + 1) + yi;
    let ba = perm(b) + zi;
    let bb = perm(b + 1) + zi;
    let (x1, y1, z1) = (x - one, y - one, z - one);
    let n = lerp(
        w,
        lerp(
            v,
            lerp(u, grad3(perm(aa), x, y, z), grad3(perm(ba), x1, y, z)),
            lerp(u, grad3(perm(ab), x, y1, z), grad3(perm(bb), x1, y1, z)),
        ),
        lerp(
            v,
            lerp(u, grad3(perm(aa + 1), x, y, z1), grad3(perm(ba + 1), x1, y, z1)),
            lerp(u, grad3(perm(ab + 1), x, y1, z1), grad3(perm(bb + 1), x1, y1, z1)),
        ),
    );
    n.clamp(-one, one)
}

/// Four-dimensional improved gradient noise (for example space and time).
///
/// The quadrilinear blend, by the quintic fade of the fractions, of
/// `g_c . (p - c)` over the 16 corners of the lattice cell, with `g_c` one
/// of the 32 edge gradients of the 4-cube (one coordinate 0, the others
/// ±1) chosen by `P[P[P[P[cx] + cy] + cz] + cw] & 31`, times 0.719
/// ([`NOISE4_SCALE`], the measured maximum 1.3908 normalised to 1).
///
/// Range: [-1, 1]; 0 at lattice points; period 256 in each axis. A
/// non-finite coordinate gives 0.
#[inline]
pub fn noise4<R: Real>(x: R, y: R, z: R, w: R) -> R {
    if !(x.is_finite() && y.is_finite() && z.is_finite() && w.is_finite()) {
        return R::ZERO;
    }
    let (xi, x) = lattice(x);
    let (yi, y) = lattice(y);
    let (zi, z) = lattice(z);
    let (wi, w) = lattice(w);
    let one = R::ONE;
    let (fx, fy, fz, fw) = (fade(x), fade(y), fade(z), fade(w));
    let (x1, y1, z1, w1) = (x - one, y - one, z - one, w - one);
    let a = perm(xi) + yi;
    let b = perm(xi + 1) + yi;
    let aa = perm(a) + zi;
    let ab = perm(a + 1) + zi;
    let ba = perm(b) + zi;
    let bb = perm(b + 1) + zi;
    // Corner hash base for (dx, dy, dz): add 0 or 1 for dw.
    let (aaa, aab) = (perm(aa) + wi, perm(aa + 1) + wi);
    let (aba, abb) = (perm(ab) + wi, perm(ab + 1) + wi);
    let (baa, bab) = (perm(ba) + wi, perm(ba + 1) + wi);
    let (bba, bbb) = (perm(bb) + wi, perm(bb + 1) + wi);
    let slice = |dw: usize, w: R| {
        lerp(
            fz,
            lerp(
                fy,
                lerp(fx, grad4(perm(aaa + dw), x, y, z, w), grad4(perm(baa + dw), x1, y, z, w)),
                lerp(fx, grad4(perm(aba + dw), x, y1, z, w), grad4(perm(bba + dw), x1, y1, z, w)),
            ),
            lerp(
                fy,
                lerp(fx, grad4(perm(aab + dw), x, y, z1, w), grad4(perm(bab + dw), x1, y, z1, w)),
                lerp(fx, grad4(perm(abb + dw), x, y1, z1, w), grad4(perm(bbb + dw), x1, y1, z1, w)),
            ),
        )
    };
    let n = lerp(fw, slice(0, w), slice(1, w1));
    (n * R::from_f64(NOISE4_SCALE)).clamp(-one, one)
}

/// Unsigned 1-D noise: `0.5 + 0.5 * noise1(x)`, range [0, 1].
#[inline]
pub fn unoise1<R: Real>(x: R) -> R {
    R::HALF + R::HALF * noise1(x)
}

/// Unsigned 2-D noise: `0.5 + 0.5 * noise2(x, y)`, range [0, 1].
#[inline]
pub fn unoise2<R: Real>(x: R, y: R) -> R {
    R::HALF + R::HALF * noise2(x, y)
}

/// Unsigned 3-D noise: `0.5 + 0.5 * noise3(x, y, z)`, range [0, 1].
#[inline]
pub fn unoise3<R: Real>(x: R, y: R, z: R) -> R {
    R::HALF + R::HALF * noise3(x, y, z)
}

/// Unsigned 4-D noise: `0.5 + 0.5 * noise4(x, y, z, w)`, range [0, 1].
#[inline]
pub fn unoise4<R: Real>(x: R, y: R, z: R, w: R) -> R {
    R::HALF + R::HALF * noise4(x, y, z, w)
}

/// Vector-valued noise: `[noise3(p + o0), noise3(p + o1), noise3(p + o2)]`
/// with the fixed offsets `o_k` of [`VNOISE3_OFFSETS`]:
/// o0 = (31.416015625, -47.853515625, 12.79296875),
/// o1 = (-73.150390625, 19.3515625, -55.626953125),
/// o2 = (88.21875, -5.93359375, 61.48046875).
///
/// Each component is in [-1, 1]; non-finite input gives zeros.
#[inline]
pub fn vnoise3<R: Real>(x: R, y: R, z: R) -> [R; 3] {
    VNOISE3_OFFSETS.map(|o| noise3(x + R::from_f64(o[0]), y + R::from_f64(o[1]), z + R::from_f64(o[2])))
}

/// The (fractional) number of octaves a fractal sum takes: `octaves`
/// clamped to `0..=64`, and, when a `footprint` is given, reduced by
/// pbrt-v4's antialiasing rule
///
/// `n = clamp((-1 - log2(footprint) / 2) / log2(lacunarity), 0, octaves)`.
///
/// `footprint` is `max(|dp/dx|^2, |dp/dy|^2)`, the squared width `w^2` of
/// the pixel in noise space. Octave `i` has frequency `lacunarity^i`; it is
/// kept while `lacunarity^i w < 1/2` (Nyquist for a unit lattice), that is
/// `i < log_lacunarity(1 / (2 w))`, which is the formula above and exactly
/// pbrt's `-1 - log2(footprint) / 2` for lacunarity 2. A lacunarity that is
/// not a finite number above 1 uses base 2.
///
/// Special footprints: `<= 0` (zero derivatives; `log2(0) = -inf`) means no
/// clamping, all octaves; `+inf` or NaN means nothing is resolved, 0
/// octaves. The result is in `[0, octaves]`, never NaN.
pub fn fbm_octave_count<R: Real>(octaves: i32, lacunarity: R, footprint: Option<R>) -> R {
    let max = R::from_i32(octaves.clamp(0, MAX_OCTAVES));
    let Some(footprint) = footprint else {
        return max;
    };
    if footprint.is_nan() || footprint == R::from_f64(f64::INFINITY) {
        return R::ZERO;
    }
    if footprint <= R::ZERO {
        return max;
    }
    let n = (-R::ONE - footprint.log2() * R::HALF) / octave_base(lacunarity);
    if n.is_nan() { R::ZERO } else { n.clamp(R::ZERO, max) }
}

/// `log2(lacunarity)`, the divisor of [`fbm_octave_count`]'s formula, or 1
/// (base 2) for a lacunarity that is not a finite number above 1.
#[inline]
pub fn octave_base<R: Real>(lacunarity: R) -> R {
    if lacunarity.is_finite() && lacunarity > R::ONE { lacunarity.log2() } else { R::ONE }
}

/// Shared octave loop. `noise_at(frequency)` evaluates the base noise at
/// `frequency * p`.
#[inline(always)]
fn fractal<R: Real>(
    octaves: i32,
    lacunarity: R,
    gain: R,
    footprint: Option<R>,
    turbulent: bool,
    noise_at: impl Fn(R) -> R,
) -> R {
    let max = octaves.clamp(0, MAX_OCTAVES);
    let n = fbm_octave_count(octaves, lacunarity, footprint);
    let whole = n.floor();
    let full = whole.to_f64() as i32;
    let fade_last = smoothstep(R::from_f64(0.3), R::from_f64(0.7), n - whole);
    let mean = R::from_f64(TURBULENCE_MEAN);
    let (mut sum, mut amplitude, mut frequency) = (R::ZERO, R::ONE, R::ONE);
    for i in 0..max {
        let a = amplitude.abs();
        // Stop once the amplitude underflows (or overflows for |gain| > 1,
        // or is NaN): the remaining octaves add nothing representable.
        if !(a >= R::MIN_POSITIVE && a <= R::MAX) {
            break;
        }
        let term = if i < full {
            let v = noise_at(frequency);
            if turbulent { v.abs() } else { v }
        } else if i == full && fade_last > R::ZERO {
            let v = noise_at(frequency);
            if turbulent { lerp(fade_last, mean, v.abs()) } else { fade_last * v }
        } else if turbulent {
            mean
        } else {
            break;
        };
        sum += amplitude * term;
        frequency *= lacunarity;
        amplitude *= gain;
    }
    sum.clamp(-R::MAX, R::MAX)
}

/// Fractional Brownian motion over [`noise3`]:
///
/// `fbm3(p) = sum_{i < n} gain^i noise3(lacunarity^i p)`, with the octave
/// count `n` from [`fbm_octave_count`]: `floor(n)` octaves in full, the next
/// one weighted by `smoothstep(0.3, 0.7, fract(n))` (so the sum is
/// continuous in the footprint). `footprint: None` (or `Some(0)`) sums all
/// `octaves` (clamped to 0..=64); an infinite or NaN footprint gives 0, the
/// mean.
///
/// Range: `|fbm3| <= sum_{i < octaves} |gain|^i` (2 for gain 1/2). Octaves
/// whose amplitude underflows are skipped; the result is always finite
/// (saturated at the largest finite value for absurd gains).
pub fn fbm3<R: Real>(x: R, y: R, z: R, octaves: i32, lacunarity: R, gain: R, footprint: Option<R>) -> R {
    fractal(octaves, lacunarity, gain, footprint, false, |f| noise3(x * f, y * f, z * f))
}

/// Turbulence over [`noise3`], pbrt-v4's `Turbulence` generalised:
///
/// `turbulence3(p) = sum_{i < n} gain^i |noise3(lacunarity^i p)|`, the
/// octave count `n` as in [`fbm3`]; the partial octave is
/// `lerp(smoothstep(0.3, 0.7, fract(n)), 0.22, |noise3|)` and every octave
/// clamped away adds `0.22 gain^i` ([`TURBULENCE_MEAN`], the mean of
/// `|noise|`), so a
/// blurred turbulence keeps the brightness of a sharp one. For gain 1/2 it
/// is the classic `1/f |noise|`. Unlike pbrt's loop, which also adds 0.2
/// for the partial octave and one past the last, the unclamped sum here
/// equals the plain sum of `octaves` octaves.
///
/// Range: `[0, sum_{i < octaves} |gain|^i]`; an infinite or NaN footprint
/// gives the mean `0.22 sum |gain|^i`. Always finite.
pub fn turbulence3<R: Real>(x: R, y: R, z: R, octaves: i32, lacunarity: R, gain: R, footprint: Option<R>) -> R {
    fractal(octaves, lacunarity, gain, footprint, true, |f| noise3(x * f, y * f, z * f))
}

/// fBm over [`noise4`] (for example `(p, time)`); the same rules and range
/// as [`fbm3`]. All four coordinates are scaled by the octave frequency.
#[allow(clippy::too_many_arguments)]
pub fn fbm4<R: Real>(x: R, y: R, z: R, w: R, octaves: i32, lacunarity: R, gain: R, footprint: Option<R>) -> R {
    fractal(octaves, lacunarity, gain, footprint, false, |f| noise4(x * f, y * f, z * f, w * f))
}

/// Turbulence over [`noise4`]; the same rules and range as
/// [`turbulence3`].
#[allow(clippy::too_many_arguments)]
pub fn turbulence4<R: Real>(x: R, y: R, z: R, w: R, octaves: i32, lacunarity: R, gain: R, footprint: Option<R>) -> R {
    fractal(octaves, lacunarity, gain, footprint, true, |f| noise4(x * f, y * f, z * f, w * f))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit roundoff of f32.
    const U32: f64 = 1.0 / 16777216.0;

    /// Worst-case arithmetic error of [`noise3`] in f32, first order: the
    /// fade is good to 8u, a gradient to 2u; each of the three lerp levels
    /// adds at most `4 (8u + 2u)` (fade error and rounding of `b - a` and
    /// `t (b - a)`, with `|b - a| <= 4`) plus `4u` for the final add:
    /// `2u + 3 * 44u = 134u`.
    const NOISE3_ARITH_F32: f64 = 134.0 * U32;

    fn reference(name: &str) -> Vec<[f64; 4]> {
        let path = format!("{}/../../tests/data/perlin/improved-noise-{name}.txt", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        text.lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
                assert_eq!(v.len(), 4, "bad line in {path}: {l}");
                [v[0], v[1], v[2], v[3]]
            })
            .collect()
    }

    /// A small deterministic generator (xorshift64*), uniform in [lo, hi).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let bits = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
            lo + (hi - lo) * (bits as f64 / (1u64 << 53) as f64)
        }
    }

    /// The branchy definitions the tables are built from (Java's `grad` for
    /// 3-D); the tables must give the same values, bit for bit.
    fn signed<R: Real>(negate: bool, v: R) -> R {
        if negate { -v } else { v }
    }

    fn definitions<R: Real>(h: usize, x: R, y: R, z: R, w: R) -> [R; 4] {
        let h1 = h & 15;
        let g1 = signed(h1 & 8 != 0, R::from_i32(1 + (h1 & 7) as i32) * x);
        let h2 = h & 7;
        let g2 = if h2 < 4 {
            signed(h2 & 1 != 0, x) + signed(h2 & 2 != 0, y)
        } else {
            signed(h2 & 1 != 0, if h2 < 6 { x } else { y })
        };
        let h3 = h & 15;
        let u = if h3 < 8 { x } else { y };
        let v = if h3 < 4 {
            y
        } else if h3 == 12 || h3 == 14 {
            x
        } else {
            z
        };
        let g3 = signed(h3 & 1 != 0, u) + signed(h3 & 2 != 0, v);
        let h4 = h & 31;
        let (a, b, c) = match h4 >> 3 {
            0 => (y, z, w),
            1 => (x, z, w),
            2 => (x, y, w),
            _ => (x, y, z),
        };
        let g4 = signed(h4 & 1 != 0, a) + signed(h4 & 2 != 0, b) + signed(h4 & 4 != 0, c);
        [g1, g2, g3, g4]
    }

    fn tables_match<R: Real>() {
        let mut rng = Rng(17);
        for _ in 0..200 {
            let [x, y, z, w] = [0; 4].map(|_| R::from_f64(rng.next(-1.0, 1.0)));
            for h in 0..256usize {
                let want = definitions(h, x, y, z, w);
                let got = [grad1(h, x), grad2(h, x, y), grad3(h, x, y, z), grad4(h, x, y, z, w)];
                assert_eq!(got, want, "hash {h}");
            }
        }
    }

    #[test]
    fn gradient_tables_match_the_definitions() {
        tables_match::<f32>();
        tables_match::<f64>();
        // Both precisions have their own table (no conversion at run time).
        assert!(native::<f32>().is_some() && native::<f64>().is_some());
        // The 4-D table holds each edge gradient once.
        let mut rows: Vec<[i32; 4]> = GRADIENTS_F64.g4.iter().map(|r| r.map(|v| v as i32)).collect();
        rows.sort();
        rows.dedup();
        assert_eq!(rows.len(), 32);
        assert!(rows.iter().all(|r| r.iter().filter(|&&v| v == 0).count() == 1));
    }

    #[test]
    fn permutation_is_a_permutation() {
        let mut seen = [false; 256];
        for &v in &PERMUTATION {
            assert!(!seen[v as usize], "{v} twice");
            seen[v as usize] = true;
        }
        assert_eq!(&PERMUTATION[..6], &[151, 160, 137, 91, 90, 15]);
        for i in 0..512 {
            assert_eq!(P[i], PERMUTATION[i & 255]);
        }
    }

    #[test]
    fn matches_java_reference_in_f64() {
        for name in ["unit", "wide"] {
            let data = reference(name);
            assert!(data.len() >= 64);
            let mut max_err: f64 = 0.0;
            for &[x, y, z, n] in &data {
                let err = (noise3(x, y, z) - n).abs();
                max_err = max_err.max(err);
            }
            println!("noise3 f64 vs reference ({name}, {} points): max error {max_err:e}", data.len());
            assert!(max_err <= 1e-12, "{name}: {max_err:e}");
        }
    }

    #[test]
    fn f32_error_against_reference() {
        for name in ["unit", "wide"] {
            let data = reference(name);
            let (mut max_err, mut max_arith, mut max_ratio, mut max_input): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
            for &[x, y, z, n] in &data {
                let (xf, yf, zf) = (x as f32, y as f32, z as f32);
                let got = noise3(xf, yf, zf) as f64;
                // What rounding the inputs to f32 can cost, through the
                // Lipschitz bound, plus the f32 arithmetic.
                let moved = (x - xf as f64).abs() + (y - yf as f64).abs() + (z - zf as f64).abs();
                let bound = NOISE3_LIPSCHITZ * moved + NOISE3_ARITH_F32;
                let err = (got - n).abs();
                // The arithmetic alone: f32 against f64 at the same inputs.
                let arith = (got - noise3(xf as f64, yf as f64, zf as f64)).abs();
                assert!(err <= bound, "{name} ({x}, {y}, {z}): error {err:e} > bound {bound:e}");
                assert!(arith <= NOISE3_ARITH_F32, "{name} ({x}, {y}, {z}): arithmetic {arith:e}");
                max_err = max_err.max(err);
                max_arith = max_arith.max(arith);
                max_input = max_input.max(moved);
                max_ratio = max_ratio.max(err / bound);
            }
            println!(
                "noise3 f32 vs reference ({name}): max error {max_err:.3e}; f32 arithmetic alone (f32 \
                 against f64 at the same rounded inputs) at most {max_arith:.3e}; largest input \
                 rounding (sum over x, y, z) {max_input:.3e}; largest error / bound {max_ratio:.3}"
            );
        }
    }

    /// The f32 error at growing distances from the origin, against f64 at
    /// the exact (f64) point: it follows the ulp of the coordinates.
    #[test]
    fn f32_error_by_range() {
        for range in [10.0, 1e3, 1e4, 1e5, 1e6] {
            let mut rng = Rng(21);
            let (mut max_err, mut max_bound): (f64, f64) = (0.0, 0.0);
            for _ in 0..20_000 {
                let p = [0; 3].map(|_| rng.next(-range, range));
                let q = p.map(|v| v as f32);
                let err = (noise3(q[0], q[1], q[2]) as f64 - noise3(p[0], p[1], p[2])).abs();
                let moved: f64 = (0..3).map(|i| (p[i] - q[i] as f64).abs()).sum();
                let bound = NOISE3_LIPSCHITZ * moved + NOISE3_ARITH_F32;
                assert!(err <= bound, "{p:?}: {err:e} > {bound:e}");
                max_err = max_err.max(err);
                max_bound = max_bound.max(bound);
            }
            let ulp = (range as f32).next_up() as f64 - range;
            println!(
                "noise3 f32 vs f64, |p_i| < {range:e}: max error {max_err:.3e} (ulp of {range:e} in \
                 f32 {ulp:.2e}; largest bound {max_bound:.3e})"
            );
        }
    }

    #[test]
    fn zero_at_lattice_points() {
        let mut rng = Rng(7);
        for _ in 0..2000 {
            let c: Vec<f64> = (0..4).map(|_| rng.next(-300.0, 300.0).floor()).collect();
            assert_eq!(noise1(c[0]), 0.0);
            assert_eq!(noise2(c[0], c[1]), 0.0);
            assert_eq!(noise3(c[0], c[1], c[2]), 0.0);
            assert_eq!(noise4(c[0], c[1], c[2], c[3]), 0.0);
            let f: Vec<f32> = c.iter().map(|&v| v as f32).collect();
            assert_eq!(noise1(f[0]), 0.0);
            assert_eq!(noise2(f[0], f[1]), 0.0);
            assert_eq!(noise3(f[0], f[1], f[2]), 0.0);
            assert_eq!(noise4(f[0], f[1], f[2], f[3]), 0.0);
        }
    }

    #[test]
    fn cell_centre_f32_matches_f64() {
        let d = noise3(0.5f64, 0.5, 0.5);
        let s = noise3(0.5f32, 0.5, 0.5) as f64;
        println!("noise3(0.5, 0.5, 0.5): f64 {d}, f32 {s}");
        assert!((d - s).abs() <= 1e-6);
        assert!(d != 0.0);
        // At the centre every fade is 1/2, so the value is the mean of
        // the eight corner gradients dotted with (±1/2, ±1/2, ±1/2).
        let mut mean = 0.0;
        for c in 0..8usize {
            let (dx, dy, dz) = ((c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64);
            let h = perm(perm(perm(dx as usize) + dy as usize) + dz as usize);
            mean += grad3(h, 0.5 - dx, 0.5 - dy, 0.5 - dz) / 8.0;
        }
        assert!((d - mean).abs() <= 1e-15, "{d} vs {mean}");
    }

    /// The index as specified: `xi - 256 floor(xi / 256)` in floating point.
    fn float_index<R: Real>(x: R) -> usize {
        let xi = x.floor();
        (xi - R::from_f64(256.0) * (xi / R::from_f64(256.0)).floor()).to_f64() as usize
    }

    #[test]
    fn lattice_index_matches_java_and_stays_defined() {
        let mut rng = Rng(11);
        let mut values: Vec<f64> = (0..20000).map(|_| rng.next(-1e6, 1e6)).collect();
        values.extend([
            0.0,
            -0.0,
            -1e-300,
            1e-300,
            255.5,
            256.0,
            -256.0,
            -255.5,
            2147483647.0,
            2147483647.5,
            -2147483648.0,
            -2147483648.5,
            2147483648.0,
            1e10,
            1e10 + 3.0,
            -1e10,
            -1e10 + 5.0,
            4503599627370497.0,
            9e15,
        ]);
        for v in values {
            let (i, f) = lattice(v);
            let java = (v.floor() as i64).rem_euclid(256) as usize;
            assert_eq!(i, java, "{v}");
            assert_eq!(i, float_index(v), "{v}");
            // As in Java, a tiny negative x gives the fraction 1 (in cell
            // -1), the same point as fraction 0 of cell 0.
            assert!((0.0..=1.0).contains(&f), "{v}: fraction {f}");
            assert_eq!(f, v - v.floor(), "{v}");
            let v32 = v as f32;
            let (i32_, f32_) = lattice(v32);
            assert_eq!(i32_, (v32.floor() as i64).rem_euclid(256) as usize, "{v32}");
            assert_eq!(f32_, v32 - v32.floor(), "{v32}");
        }
        // From 2^63 on every float is a multiple of 2^11: index 0.
        for v in [3e38f64, -3e38, f64::MAX, -f64::MAX, 1e300, 9223372036854775808.0, -9.3e18, 1e19 + 4096.0] {
            assert_eq!(lattice(v), (0, 0.0), "{v}");
            assert_eq!(float_index(v), 0, "{v}");
        }
        for v in [3e38f32, -3e38, f32::MAX, -f32::MAX, 9.3e18, -1e30] {
            assert_eq!(lattice(v), (0, 0.0), "{v}");
            assert_eq!(float_index(v), 0, "{v}");
        }
        // Just below 2^63 the i64 path must agree with the float formula.
        for v in [9.2e18f64, -9.2e18, 4.6e18 + 2048.0, 1e18 + 256.0 * 3.0 + 128.0] {
            assert_eq!(lattice(v).0, float_index(v), "{v}");
        }
    }

    fn check_all<R: Real>(vals: &[R]) {
        for &x in vals {
            for &y in &vals[..3] {
                let all = [
                    noise1(x),
                    noise2(x, y),
                    noise2(y, x),
                    noise3(x, y, y),
                    noise3(y, x, y),
                    noise3(y, y, x),
                    noise3(x, x, x),
                    noise4(x, y, y, y),
                    noise4(y, y, y, x),
                    noise4(x, x, x, x),
                ];
                for v in all {
                    assert!(v.is_finite() && v >= -R::ONE && v <= R::ONE, "{x}, {y}: {v}");
                }
                for v in [unoise1(x), unoise2(x, y), unoise3(x, y, x), unoise4(y, x, y, x)] {
                    assert!(v.is_finite() && v >= R::ZERO && v <= R::ONE, "{x}, {y}: {v}");
                }
                for v in vnoise3(x, y, x) {
                    assert!(v.is_finite() && v >= -R::ONE && v <= R::ONE, "{x}, {y}: {v}");
                }
            }
        }
    }

    #[test]
    fn extreme_coordinates_are_safe() {
        let f64s = [
            0.3,
            -1.7,
            0.5,
            8388608.5,
            16777216.0,
            1e10,
            -1e10,
            3e38,
            -3e38,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        check_all(&f64s);
        let f32s: Vec<f32> = f64s.iter().map(|&v| v as f32).collect();
        check_all(&f32s);
        for v in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            assert_eq!(noise3(v, 0.3, 0.3), 0.0);
            assert_eq!(noise3(0.3, 0.3, v), 0.0);
            assert_eq!(noise1(v), 0.0);
            assert_eq!(noise4(0.3, 0.3, 0.3, v), 0.0);
            assert_eq!(noise3(v as f32, 0.3, 0.3), 0.0);
        }
        // 2^23 + 0.5 is exact in f64 (fraction 1/2) but rounds to 2^23 in
        // f32 (fraction 0); past 2^24 (f32) every value is a lattice point.
        assert_ne!(noise3(8388608.5f64, 0.3, 0.3), 0.0);
        assert_eq!(noise3(8388608.5f32, 0.0, 0.0), 0.0);
        assert_eq!(noise3(16777216.0f32, 0.0, 0.0), 0.0);
        // The period is 256 even far out: 1e10 is 0 mod 256.
        let far = noise3(1e10f64 + 0.25, 0.3, 0.7);
        assert!((far - noise3(0.25, 0.3, 0.7)).abs() <= 1e-9);
    }

    /// Dense grid; every value in range, and `max |n|` close to the bound
    /// (the scale is not too small).
    fn range_on_grid(f: impl Fn(f64) -> f64, steps: usize, expect_peak: f64) -> f64 {
        let mut peak: f64 = 0.0;
        for i in 0..steps {
            let v = f(i as f64);
            assert!(v.is_finite() && (-1.0..=1.0).contains(&v));
            peak = peak.max(v.abs());
        }
        assert!(peak >= expect_peak, "peak {peak}");
        peak
    }

    #[test]
    fn noise1_range_and_continuity() {
        // 256 cells, fine enough to get within 1e-5 of the cell maxima.
        let peak = range_on_grid(|i| noise1(i / 1024.0), 256 * 1024, 0.9999);
        println!("noise1 peak over its period: {peak}");
        let mut prev = noise1(-3.0f64);
        for i in 1..200_000 {
            let x = -3.0 + i as f64 * 1e-4;
            let v = noise1(x);
            assert!((v - prev).abs() <= 10.0 * 1e-4, "jump at {x}");
            prev = v;
            let v32 = noise1(x as f32) as f64;
            assert!((v32 - v).abs() <= 1e-5, "{x}");
        }
    }

    #[test]
    fn noise2_range_and_continuity() {
        // The whole period on a 1/8 grid, which holds every cell centre,
        // where the bound 1 is reached when all four gradients point in.
        let n = 256 * 8;
        let peak = range_on_grid(
            |i| {
                let (a, b) = (i as usize % n, i as usize / n);
                noise2(a as f64 / 8.0, b as f64 / 8.0)
            },
            n * n,
            0.9999,
        );
        println!("noise2 peak over its period (1/8 grid): {peak}");
        let mut rng = Rng(3);
        let h = 1e-4;
        for _ in 0..100_000 {
            let (x, y) = (rng.next(-50.0, 50.0), rng.next(-50.0, 50.0));
            let v = noise2(x, y);
            assert!((noise2(x + h, y) - v).abs() <= 9.0 * h);
            assert!((noise2(x, y + h) - v).abs() <= 9.0 * h);
        }
        // Across a cell edge.
        let (a, b) = (noise2(4.0 - 1e-9, 0.3), noise2(4.0 + 1e-9, 0.3));
        assert!((a - b).abs() <= 1e-7);
    }

    #[test]
    fn noise4_range_and_continuity() {
        let mut rng = Rng(5);
        let mut peak: f64 = 0.0;
        for _ in 0..400_000 {
            let p: Vec<f64> = (0..4).map(|_| rng.next(-40.0, 40.0)).collect();
            let v = noise4(p[0], p[1], p[2], p[3]);
            assert!(v.is_finite() && (-1.0..=1.0).contains(&v));
            peak = peak.max(v.abs());
            let v32 = noise4(p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32) as f64;
            assert!((v32 - v).abs() <= 1e-4, "{p:?}: {v32} vs {v}");
            let h = 1e-4;
            // Each partial is at most 0.719 (15/8 * 6 + 1) < 9.
            assert!((noise4(p[0] + h, p[1], p[2], p[3]) - v).abs() <= 9.0 * h);
            assert!((noise4(p[0], p[1], p[2], p[3] + h) - v).abs() <= 9.0 * h);
        }
        println!("noise4 peak on 400000 random points: {peak}");
        assert!(peak >= 0.6);
        let (a, b) = (noise4(0.2, 0.4, 9.0 - 1e-9, 0.5), noise4(0.2, 0.4, 9.0 + 1e-9, 0.5));
        assert!((a - b).abs() <= 1e-7);
    }

    #[test]
    fn noise3_is_clamped_where_java_exceeds_one() {
        // Near the largest value of Perlin's formula (1.0363538 unclamped).
        assert_eq!(noise3(19.355256692568467f64, 95.51850778659184, 5.5), 1.0);
        assert_eq!(noise3(19.355_257_f32, 95.518_51, 5.5), 1.0);
        // A cell centre whose eight gradients all point at it: exactly 1.
        assert_eq!(noise3(96.5f64, 207.5, 93.5), 1.0);
        // The measured maxima of the scaled noises.
        let n4 = noise4(120.55076661109922f64, 97.58464185595516, 76.59121180772782, 182.51283823251723);
        assert!((-1.0..=-0.9999).contains(&n4), "{n4}");
    }

    #[test]
    fn noise3_range_and_continuity() {
        let mut rng = Rng(9);
        let h = 1e-4;
        for _ in 0..200_000 {
            let p: Vec<f64> = (0..3).map(|_| rng.next(-300.0, 300.0)).collect();
            let v = noise3(p[0], p[1], p[2]);
            assert!((-1.0..=1.0).contains(&v));
            assert!((noise3(p[0], p[1] + h, p[2]) - v).abs() <= NOISE3_LIPSCHITZ * h);
        }
        // Period 256.
        let (a, b) = (noise3(3.25, -7.5, 100.125), noise3(3.25 + 256.0, -7.5 - 512.0, 100.125));
        assert!((a - b).abs() <= 1e-12);
    }

    #[test]
    fn vnoise3_components_are_decorrelated() {
        let mut rng = Rng(13);
        let n = 50_000;
        let samples: Vec<[f64; 3]> = (0..n)
            .map(|_| vnoise3(rng.next(-100.0, 100.0), rng.next(-100.0, 100.0), rng.next(-100.0, 100.0)))
            .collect();
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let mean = |k: usize| samples.iter().map(|s| s[k]).sum::<f64>() / n as f64;
            let (mi, mj) = (mean(i), mean(j));
            let cov: f64 = samples.iter().map(|s| (s[i] - mi) * (s[j] - mj)).sum();
            let vi: f64 = samples.iter().map(|s| (s[i] - mi).powi(2)).sum();
            let vj: f64 = samples.iter().map(|s| (s[j] - mj).powi(2)).sum();
            let r = cov / (vi * vj).sqrt();
            assert!(r.abs() < 0.05, "components {i}, {j}: correlation {r}");
        }
        // Offsets are dyadic: f32 adds exactly what f64 adds.
        for o in VNOISE3_OFFSETS.iter().flatten() {
            assert_eq!(*o as f32 as f64, *o);
        }
        let v = vnoise3(1.5f64, 2.5, 3.5);
        assert_eq!(v[0], noise3(1.5 + 31.416015625, 2.5 - 47.853515625, 3.5 + 12.79296875));
    }

    const FOOTPRINTS: [f64; 8] = [0.0, -1.0, 1e-30, 1e-6, 1.0, 1e30, f64::INFINITY, f64::NAN];

    fn fractal_is_safe<R: Real>() {
        let amplitude_sum = |gain: f64, n: i32| (0..n).map(|i| gain.abs().powi(i)).sum::<f64>();
        for octaves in [0, 1, 6, 40, 64, 65, 1000, -3] {
            for p in [[1e3, -1e3, 1e3], [1e3, 0.5, -999.75], [0.0, 0.0, 0.0], [3e38, 1.0, 1.0]] {
                let [x, y, z] = p.map(R::from_f64);
                let fps = FOOTPRINTS.map(|f| Some(R::from_f64(f)));
                for fp in fps.into_iter().chain([None]) {
                    for (lac, gain) in [(2.0, 0.5), (1.99, 0.5), (3.0, 0.7), (2.0, 1.0)] {
                        let (lr, gr) = (R::from_f64(lac), R::from_f64(gain));
                        let bound = amplitude_sum(gain, octaves.clamp(0, 64)) * (1.0 + 1e-5);
                        let f = fbm3(x, y, z, octaves, lr, gr, fp).to_f64();
                        let t = turbulence3(x, y, z, octaves, lr, gr, fp).to_f64();
                        assert!(f.is_finite() && f.abs() <= bound, "fbm {p:?} {octaves} {fp:?}: {f}");
                        assert!(t.is_finite() && (0.0..=bound).contains(&t), "turb {p:?}: {t}");
                        let f4 = fbm4(x, y, z, x, octaves, lr, gr, fp).to_f64();
                        let t4 = turbulence4(x, y, z, y, octaves, lr, gr, fp).to_f64();
                        assert!(f4.is_finite() && f4.abs() <= bound);
                        assert!(t4.is_finite() && (0.0..=bound).contains(&t4));
                    }
                }
            }
        }
        // Degenerate parameters: still finite.
        let one = R::ONE;
        for (lac, gain) in [
            (f64::NAN, 0.5),
            (2.0, f64::NAN),
            (f64::INFINITY, 0.5),
            (2.0, f64::INFINITY),
            (0.0, 0.5),
            (-2.0, -0.5),
            (1e30, 0.5),
            (2.0, 1e3),
            (2.0, 1e-3),
            (1.0, 1.0),
        ] {
            for fp in [None, Some(R::from_f64(1e-4))] {
                let (l, g) = (R::from_f64(lac), R::from_f64(gain));
                assert!(fbm3(one * R::from_f64(1e3), one, one, 64, l, g, fp).is_finite());
                assert!(turbulence3(one * R::from_f64(1e3), one, one, 64, l, g, fp).is_finite());
                assert!(fbm4(one, one, one, one, 64, l, g, fp).is_finite());
            }
        }
    }

    #[test]
    fn fractal_extremes_are_finite_f32() {
        fractal_is_safe::<f32>();
    }

    #[test]
    fn fractal_extremes_are_finite_f64() {
        fractal_is_safe::<f64>();
    }

    #[test]
    fn fractal_special_footprints() {
        let (x, y, z) = (1e3f64, -1e3, 0.3e3);
        let plain: f64 =
            (0..40).map(|i| 0.5f64.powi(i) * noise3(x * 2f64.powi(i), y * 2f64.powi(i), z * 2f64.powi(i))).sum();
        let plain_t: f64 =
            (0..40).map(|i| 0.5f64.powi(i) * noise3(x * 2f64.powi(i), y * 2f64.powi(i), z * 2f64.powi(i)).abs()).sum();
        for fp in [None, Some(0.0), Some(-0.0), Some(1e-300)] {
            assert!((fbm3(x, y, z, 40, 2.0, 0.5, fp) - plain).abs() <= 1e-12, "{fp:?}");
            assert!((turbulence3(x, y, z, 40, 2.0, 0.5, fp) - plain_t).abs() <= 1e-12, "{fp:?}");
        }
        let mean: f64 = (0..40).map(|i| TURBULENCE_MEAN * 0.5f64.powi(i)).sum();
        for fp in [Some(f64::INFINITY), Some(f64::NAN), Some(1e30)] {
            assert_eq!(fbm3(x, y, z, 40, 2.0, 0.5, fp), 0.0, "{fp:?}");
            assert!((turbulence3(x, y, z, 40, 2.0, 0.5, fp) - mean).abs() <= 1e-12, "{fp:?}");
        }
        assert_eq!(fbm_octave_count(40, 2.0f64, Some(0.0)), 40.0);
        assert_eq!(fbm_octave_count(40, 2.0f64, Some(f64::NAN)), 0.0);
        assert_eq!(fbm_octave_count(100, 2.0f64, None), 64.0);
        assert_eq!(fbm_octave_count(-5, 2.0f64, None), 0.0);
        // 1e-30 = 2^-99.66: -1 + 49.83 = 48.83 octaves (in f32 too).
        let n = fbm_octave_count(64, 2.0f32, Some(1e-30));
        assert!((n - (-1.0 - 1e-30f64.log2() / 2.0) as f32).abs() <= 1e-4, "{n}");
        assert_eq!(fbm_octave_count(40, 2.0f32, Some(1e-30)), 40.0);
        // pbrt's rule for lacunarity 2: footprint 4^-k keeps k - 1 octaves.
        for k in 1..20 {
            let fp = 0.25f64.powi(k);
            assert!((fbm_octave_count(64, 2.0, Some(fp)) - (k - 1) as f64).abs() <= 1e-12);
        }
        // Lacunarity 4: frequencies 4^i, so half as many octaves.
        assert!((fbm_octave_count(64, 4.0f64, Some(0.25f64.powi(9))) - 4.0).abs() <= 1e-12);
    }

    #[test]
    fn octave_clamp_is_monotone_and_continuous() {
        let (x, y, z) = (12.3f64, -4.56, 7.89);
        let step = 1e-3; // in log2(footprint)
        let mut prev_n = f64::INFINITY;
        let mut prev: Option<(f64, f64)> = None;
        let (mut max_jump_f, mut max_jump_t): (f64, f64) = (0.0, 0.0);
        let mut lf = -50.0;
        while lf <= 10.0 {
            let fp = lf.exp2();
            let n = fbm_octave_count(8, 2.0, Some(fp));
            assert!(n <= prev_n, "more octaves at a larger footprint ({fp})");
            prev_n = n;
            let f = fbm3(x, y, z, 8, 2.0, 0.5, Some(fp));
            let t = turbulence3(x, y, z, 8, 2.0, 0.5, Some(fp));
            if let Some((pf, pt)) = prev {
                max_jump_f = max_jump_f.max((f - pf).abs());
                max_jump_t = max_jump_t.max((t - pt).abs());
            }
            prev = Some((f, t));
            lf += step;
        }
        // dn = step / 2 per step; the fade's slope is at most 1.5 / 0.4 =
        // 3.75, an octave weighs at most 1 and |noise| (or | |noise| - 0.22 |)
        // at most 1.
        let bound = step / 2.0 * 3.75 * (1.0 + 1e-9);
        println!(
            "largest change per 1e-3 of log2(footprint): fbm {max_jump_f:.3e}, turbulence {max_jump_t:.3e} (bound {bound:.3e})"
        );
        assert!(max_jump_f <= bound && max_jump_t <= bound);
        // Without the fade, octave 0 would switch in at once: check that
        // its value is not tiny, so the test above means something.
        assert!(noise3(x, y, z).abs() > 0.05);
    }

    #[test]
    fn underflowing_amplitudes_stop() {
        // gain 1e-3 in f32: the amplitude underflows after 13 octaves.
        let v = fbm3(1e3f32, 2e3, -1e3, 64, 2.0, 1e-3, None);
        assert!(v.is_finite());
        let a = fbm3(1e3f32, 2e3, -1e3, 12, 2.0, 1e-3, None);
        assert!((v - a).abs() <= 1e-30);
    }
}
