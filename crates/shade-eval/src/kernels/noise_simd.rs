//! Batched noise: [`noise`](super::noise)'s improved noise (1-4 D), fBm and
//! turbulence over slices of points, vectorised where the CPU allows.
//!
//! # Same bits as the scalar kernels
//! Each point goes through the operations of the scalar function, in its
//! order and with its rounding: the same fade and lerp functions (shared
//! with [`super::noise`]), a clamp by selects that gives `clamp`'s value
//! for every non-NaN input, gradients that are the same ±1 / 0 factors
//! multiplied and added in the same order, and Perlin's table.
//! Only the control flow differs: the lattice cell is `floor(x)` (a vector
//! instruction) instead of a truncation to i64, the cell's table index is
//! `xi - 256 floor(xi / 256)` (exact, the formula the scalar code is tested
//! against), a non-finite point is replaced by the origin and its result
//! by 0, and the fractal sums run octave by octave over a chunk of points,
//! each point adding its own terms in its own order. Rust never contracts
//! `a * b + c` into a fused multiply-add, with or without the `fma` target
//! feature, so every target computes the same bits; the tests check it
//! against the scalar functions on every instruction set the CPU has.
//!
//! # Dispatch
//! [`Isa::detect`] picks AVX-512 (F, BW, CD, DQ, VL, on a CPU with Ice
//! Lake's AVX-512 extensions), else AVX2 with FMA, else the per-point
//! scalar functions. With AVX-512, 3-D and 4-D noise and the fractal sums
//! run the hand-written kernels of `noise_avx512.rs`. The others are
//! compiled once per target by `multiversion` from the plain code below and
//! vectorised by the compiler: with AVX-512 the table lookups become
//! gathers, with AVX2 (whose gathers the compiler's cost model avoids) the
//! arithmetic is vectorised and the lookups stay scalar loads. Where a
//! compiled clone loses to the per-point functions (4-D,
//! `COMPILED_PAYS`), those run instead.

use multiversion::multiversion;

use super::Real;
use super::noise::{MAX_OCTAVES, P, TURBULENCE_MEAN, fade, fbm_octave_count, lerp, smoothstep};

/// The instruction set a batch runs with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Isa {
    /// No vector unit to speak of: the per-point functions of
    /// [`super::noise`] in a loop (on x86-64 without SSE4.1, `floor` is a
    /// library call, which the batched code would make per coordinate).
    Scalar,
    /// AVX2 and FMA (8 f32 or 4 f64 lanes).
    Avx2,
    /// AVX-512 F, BW, CD, DQ and VL, on a CPU with Ice Lake's AVX-512 set
    /// (16 f32 or 8 f64 lanes).
    Avx512,
}

impl Isa {
    /// Every instruction set, best last.
    pub const ALL: [Isa; 3] = [Isa::Scalar, Isa::Avx2, Isa::Avx512];

    /// Whether this CPU can run `self`.
    pub fn available(self) -> bool {
        match self {
            Isa::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx512cd")
                    && std::arch::is_x86_feature_detected!("avx512dq")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                    // What `multiversion` also requires of an AVX-512
                    // clone (the Ice Lake set, where AVX-512 no longer
                    // lowers the clock much); without them it would run
                    // the portable clone.
                    && std::arch::is_x86_feature_detected!("avx512bitalg")
                    && std::arch::is_x86_feature_detected!("avx512ifma")
                    && std::arch::is_x86_feature_detected!("avx512vbmi")
                    && std::arch::is_x86_feature_detected!("avx512vbmi2")
                    && std::arch::is_x86_feature_detected!("avx512vnni")
                    && std::arch::is_x86_feature_detected!("avx512vpopcntdq")
                    && std::arch::is_x86_feature_detected!("gfni")
                    && std::arch::is_x86_feature_detected!("vaes")
                    && std::arch::is_x86_feature_detected!("vpclmulqdq")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The best instruction set this CPU has (detected once).
    pub fn detect() -> Isa {
        static BEST: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *BEST.get_or_init(|| Isa::ALL.into_iter().rev().find(|i| i.available()).unwrap_or(Isa::Scalar))
    }

    pub fn name(self) -> &'static str {
        match self {
            Isa::Scalar => "scalar",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }
}

/// Why a batch was not evaluated.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BatchError {
    /// The number of coordinate slices is not 1 to 4 (3 or 4 for the
    /// fractal sums).
    Dimension(usize),
    /// A slice's length is neither the output's nor 1 (a uniform value).
    Length { what: &'static str, len: usize, expected: usize },
}

impl std::fmt::Display for BatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BatchError::Dimension(d) => write!(f, "noise takes 1 to 4 coordinates (fbm 3 or 4), not {d}"),
            BatchError::Length { what, len, expected } => {
                write!(f, "{what} has {len} values for {expected} points (expected {expected} or 1)")
            }
        }
    }
}

impl std::error::Error for BatchError {}

/// A value known to be an integer in `0..=255`, as an index: added to
/// 2^52 in f64 (exact), the integer is the low bits of the sum. Unlike
/// `as i32`, whose saturation the compiler does one lane at a time, this
/// is three vector instructions.
#[inline(always)]
fn to_index<R: Real>(x: R) -> i32 {
    ((x.to_f64() + 4503599627370496.0).to_bits() & 255) as i32
}

/// `x.clamp(-1, 1)` for a non-NaN `x` (the noise sums never are NaN): the
/// same value, signed zeros included, with two compares and selects
/// instead of `max` and `min`'s NaN handling.
#[inline(always)]
fn clamp_unit<R: Real>(x: R) -> R {
    let one = R::ONE;
    if x < -one {
        -one
    } else if x > one {
        one
    } else {
        x
    }
}

/// Perlin's doubled table in pairs: entry `i` holds `P[i]` in its low 16
/// bits and `P[(i + 1) & 511]` in its high 16, so that one 32-bit gather
/// fetches both of the lookups `perm(i)` and `perm(i + 1)` that the noise
/// makes at every level of the hash (half the gathers).
static PAIRS: [i32; 512] = {
    let mut p = [0i32; 512];
    let mut i = 0;
    while i < 512 {
        p[i] = P[i] as i32 | (P[(i + 1) & 511] as i32) << 16;
        i += 1;
    }
    p
};

/// `(perm(i), perm(i + 1))` of the scalar code (`P[i & 511]`,
/// `P[(i + 1) & 511]`).
#[inline(always)]
fn perm2(i: i32) -> (i32, i32) {
    let v = PAIRS[(i & 511) as usize];
    (v & 0xffff, v >> 16)
}

/// Cell index (0..=255) and fraction, the values of the scalar `lattice`
/// for every finite `x`: `floor(x) + 0` is the cell (the `+ 0` turns the
/// `-0` of `floor(-0)` into the `+0` the scalar code subtracts), its index
/// `xi - 256 floor(xi / 256)` is exact, and so is `x - xi`. Beyond 2^63
/// both give index 0 and fraction 0.
#[inline(always)]
fn cell<R: Real>(x: R) -> (i32, R) {
    let xi = x.floor() + R::ZERO;
    let m = xi - R::from_f64(256.0) * (xi * R::from_f64(1.0 / 256.0)).floor();
    (to_index(m), x - xi)
}

/// `-1` where `bit` of `h` is set, else `1`.
#[inline(always)]
fn sign_of(h: i32, bit: i32) -> i32 {
    1 - (((h >> bit) & 1) << 1)
}

/// The scalar `grad1`: `g1[h] * x`.
#[inline(always)]
fn grad1<R: Real>(hash: i32, x: R) -> R {
    let h = hash & 15;
    R::from_i32(sign_of(h, 3) * (1 + (h & 7))) * x
}

/// The scalar `grad2`: `g2[h][0] * x + g2[h][1] * y`.
#[inline(always)]
fn grad2<R: Real>(hash: i32, x: R, y: R) -> R {
    let h = hash & 7;
    let s0 = sign_of(h, 0);
    let (g0, g1) = if h < 4 {
        (s0, sign_of(h, 1))
    } else if h < 6 {
        (s0, 0)
    } else {
        (0, s0)
    };
    R::from_i32(g0) * x + R::from_i32(g1) * y
}

/// The scalar `grad3`: Perlin's `u`, `v` choice, as the factors of the
/// table row (`u` gets `±1` by bit 0, `v` by bit 1, the third axis 0).
#[inline(always)]
fn grad3<R: Real>(hash: i32, x: R, y: R, z: R) -> R {
    let h = hash & 15;
    let (s1, s2) = (sign_of(h, 0), sign_of(h, 1));
    let u_is_x = h < 8;
    let v_is_y = h < 4;
    let v_is_x = h == 12 || h == 14;
    let v_is_z = !v_is_y && !v_is_x;
    let g0 = if u_is_x { s1 } else { 0 } + if v_is_x { s2 } else { 0 };
    let g1 = if u_is_x { 0 } else { s1 } + if v_is_y { s2 } else { 0 };
    let g2 = if v_is_z { s2 } else { 0 };
    R::from_i32(g0) * x + R::from_i32(g1) * y + R::from_i32(g2) * z
}

/// The scalar `grad4`: `h >> 3` is the zero axis, bits 0..2 the signs of
/// the other three in order.
#[inline(always)]
fn grad4<R: Real>(hash: i32, x: R, y: R, z: R, w: R) -> R {
    let h = hash & 31;
    let zero = h >> 3;
    let g = |axis: i32| {
        if axis == zero { 0 } else { sign_of(h, axis - (axis > zero) as i32) }
    };
    R::from_i32(g(0)) * x + R::from_i32(g(1)) * y + R::from_i32(g(2)) * z + R::from_i32(g(3)) * w
}

/// Replaces a non-finite point by the origin (the scalar functions return
/// 0 there; the caller selects 0 for the result).
#[inline(always)]
fn finite_or_origin<R: Real, const D: usize>(p: [R; D]) -> (bool, [R; D]) {
    let ok = p.iter().fold(true, |ok, v| ok & v.is_finite());
    (ok, if ok { p } else { [R::ZERO; D] })
}

#[inline(always)]
fn noise1_point<R: Real>(x: R) -> R {
    let (ok, [x]) = finite_or_origin([x]);
    let (xi, x) = cell(x);
    let one = R::ONE;
    let (h0, h1) = perm2(xi);
    let n = lerp(fade(x), grad1(h0, x), grad1(h1, x - one));
    let n = clamp_unit(n * R::from_f64(super::noise::NOISE1_SCALE));
    if ok { n } else { R::ZERO }
}

#[inline(always)]
fn noise2_point<R: Real>(x: R, y: R) -> R {
    let (ok, [x, y]) = finite_or_origin([x, y]);
    let (xi, x) = cell(x);
    let (yi, y) = cell(y);
    let one = R::ONE;
    let (u, v) = (fade(x), fade(y));
    let (pa, pb) = perm2(xi);
    let (a, b) = (pa + yi, pb + yi);
    let (ha0, ha1) = perm2(a);
    let (hb0, hb1) = perm2(b);
    let n = lerp(
        v,
        lerp(u, grad2(ha0, x, y), grad2(hb0, x - one, y)),
        lerp(u, grad2(ha1, x, y - one), grad2(hb1, x - one, y - one)),
    );
    let n = clamp_unit(n * R::from_f64(super::noise::NOISE2_SCALE));
    if ok { n } else { R::ZERO }
}

#[inline(always)]
fn noise3_point<R: Real>(x: R, y: R, z: R) -> R {
    let (ok, [x, y, z]) = finite_or_origin([x, y, z]);
    let (xi, x) = cell(x);
    let (yi, y) = cell(y);
    let (zi, z) = cell(z);
    let one = R::ONE;
    let (u, v, w) = (fade(x), fade(y), fade(z));
    let (pa, pb) = perm2(xi);
    let (a, b) = (pa + yi, pb + yi);
    let (pa0, pa1) = perm2(a);
    let (pb0, pb1) = perm2(b);
    let (aa, ab, ba, bb) = (pa0 + zi, pa1 + zi, pb0 + zi, pb1 + zi);
    let (haa0, haa1) = perm2(aa);
    let (hab0, hab1) = perm2(ab);
    let (hba0, hba1) = perm2(ba);
    let (hbb0, hbb1) = perm2(bb);
    let (x1, y1, z1) = (x - one, y - one, z - one);
    let n = lerp(
        w,
        lerp(
            v,
            lerp(u, grad3(haa0, x, y, z), grad3(hba0, x1, y, z)),
            lerp(u, grad3(hab0, x, y1, z), grad3(hbb0, x1, y1, z)),
        ),
        lerp(
            v,
            lerp(u, grad3(haa1, x, y, z1), grad3(hba1, x1, y, z1)),
            lerp(u, grad3(hab1, x, y1, z1), grad3(hbb1, x1, y1, z1)),
        ),
    );
    let n = clamp_unit(n);
    if ok { n } else { R::ZERO }
}

#[inline(always)]
fn noise4_point<R: Real>(x: R, y: R, z: R, w: R) -> R {
    let (ok, [x, y, z, w]) = finite_or_origin([x, y, z, w]);
    let (xi, x) = cell(x);
    let (yi, y) = cell(y);
    let (zi, z) = cell(z);
    let (wi, w) = cell(w);
    let one = R::ONE;
    let (fx, fy, fz, fw) = (fade(x), fade(y), fade(z), fade(w));
    let (x1, y1, z1, w1) = (x - one, y - one, z - one, w - one);
    let (pa, pb) = perm2(xi);
    let (a, b) = (pa + yi, pb + yi);
    let (pa0, pa1) = perm2(a);
    let (pb0, pb1) = perm2(b);
    let (aa, ab, ba, bb) = (pa0 + zi, pa1 + zi, pb0 + zi, pb1 + zi);
    // Corner hash base for (dx, dy, dz): dw = 0 or 1 is the pair's half.
    let (paa0, paa1) = perm2(aa);
    let (pab0, pab1) = perm2(ab);
    let (pba0, pba1) = perm2(ba);
    let (pbb0, pbb1) = perm2(bb);
    let h = |base: i32| perm2(base + wi);
    let (aaa, aab, aba, abb) = (h(paa0), h(paa1), h(pab0), h(pab1));
    let (baa, bab, bba, bbb) = (h(pba0), h(pba1), h(pbb0), h(pbb1));
    let pick = |p: (i32, i32), dw: bool| if dw { p.1 } else { p.0 };
    let slice = |dw: bool, w: R| {
        lerp(
            fz,
            lerp(
                fy,
                lerp(fx, grad4(pick(aaa, dw), x, y, z, w), grad4(pick(baa, dw), x1, y, z, w)),
                lerp(fx, grad4(pick(aba, dw), x, y1, z, w), grad4(pick(bba, dw), x1, y1, z, w)),
            ),
            lerp(
                fy,
                lerp(fx, grad4(pick(aab, dw), x, y, z1, w), grad4(pick(bab, dw), x1, y, z1, w)),
                lerp(fx, grad4(pick(abb, dw), x, y1, z1, w), grad4(pick(bbb, dw), x1, y1, z1, w)),
            ),
        )
    };
    let n = lerp(fw, slice(false, w), slice(true, w1));
    let n = clamp_unit(n * R::from_f64(super::noise::NOISE4_SCALE));
    if ok { n } else { R::ZERO }
}

/// The noise of dimension `D` over equal-length slices, one loop per
/// dimension so that each vectorises on its own.
#[inline(always)]
fn noise_slices<R: Real, const D: usize>(p: [&[R]; D], out: &mut [R]) {
    let n = out.len();
    match D {
        1 => {
            let xs = &p[0][..n];
            for (o, &x) in out.iter_mut().zip(xs) {
                *o = noise1_point(x);
            }
        }
        2 => {
            let (xs, ys) = (&p[0][..n], &p[1 % D][..n]);
            for i in 0..n {
                out[i] = noise2_point(xs[i], ys[i]);
            }
        }
        3 => {
            let (xs, ys, zs) = (&p[0][..n], &p[1 % D][..n], &p[2 % D][..n]);
            for i in 0..n {
                out[i] = noise3_point(xs[i], ys[i], zs[i]);
            }
        }
        _ => {
            let (xs, ys, zs, ws) = (&p[0][..n], &p[1 % D][..n], &p[2 % D][..n], &p[3 % D][..n]);
            for i in 0..n {
                out[i] = noise4_point(xs[i], ys[i], zs[i], ws[i]);
            }
        }
    }
}

/// Points per chunk of the fractal sums: the per-point state lives on the
/// stack.
const CHUNK: usize = 64;

/// A value per point, or one for all points.
#[inline(always)]
fn at<T: Copy>(s: &[T], i: usize) -> T {
    if s.len() == 1 { s[0] } else { s[i] }
}

/// The parameters of a fractal sum, each a slice of one value per point or
/// a single value for all points.
#[derive(Clone, Copy, Debug)]
pub struct Fractal<'a, R> {
    /// Octave counts as the interpreter holds them (floats), clamped to
    /// `0..=64` and truncated, as the interpreter does.
    pub octaves: &'a [R],
    pub lacunarity: &'a [R],
    pub gain: &'a [R],
    /// `None`: no antialiasing clamp.
    pub footprint: Option<&'a [R]>,
    /// Turbulence (`|noise|`, clamped octaves add the mean) instead of fBm.
    pub turbulent: bool,
}

/// The octave count the interpreter takes from its float operand.
#[inline]
pub fn octaves_of<R: Real>(v: R) -> i32 {
    v.to_f64().clamp(0.0, MAX_OCTAVES as f64) as i32
}

/// What the scalar `fractal` computes before its octave loop, for point
/// `i`.
pub(super) struct LaneSetup<R> {
    pub(super) lacunarity: R,
    pub(super) gain: R,
    /// The weight of the octave after the whole ones.
    pub(super) fade_last: R,
    /// The octave count, clamped to `0..=MAX_OCTAVES`.
    pub(super) max: i32,
    /// The whole octaves the footprint keeps.
    pub(super) full: i32,
}

impl<R: Real> LaneSetup<R> {
    #[inline(always)]
    pub(super) fn of(f: &Fractal<'_, R>, i: usize) -> Self {
        let octaves = octaves_of(at(f.octaves, i));
        let lacunarity = at(f.lacunarity, i);
        let n = fbm_octave_count(octaves, lacunarity, f.footprint.map(|s| at(s, i)));
        let whole = n.floor();
        LaneSetup {
            lacunarity,
            gain: at(f.gain, i),
            fade_last: smoothstep(R::from_f64(0.3), R::from_f64(0.7), n - whole),
            max: octaves.clamp(0, MAX_OCTAVES),
            full: whole.to_f64() as i32,
        }
    }
}

/// The scalar `fractal` over one chunk (at most [`CHUNK`] points), octave
/// by octave: each point's terms, amplitudes and frequencies are the
/// scalar loop's, in its order.
#[inline(always)]
fn fractal_chunk<R: Real, const D: usize>(p: [&[R]; D], f: &Fractal<'_, R>, base: usize, out: &mut [R]) {
    let m = out.len();
    let zero = R::ZERO;
    let mut sum = [zero; CHUNK];
    let mut amplitude = [R::ONE; CHUNK];
    let mut frequency = [R::ONE; CHUNK];
    let mut lac = [zero; CHUNK];
    let mut gain = [zero; CHUNK];
    let mut max = [0i32; CHUNK];
    let mut full = [0i32; CHUNK];
    let mut fade_last = [zero; CHUNK];
    let mut live = [false; CHUNK];
    let mut top = 0;
    for j in 0..m {
        let s = LaneSetup::of(f, base + j);
        (lac[j], gain[j], fade_last[j], max[j], full[j]) = (s.lacunarity, s.gain, s.fade_last, s.max, s.full);
        live[j] = true;
        top = top.max(max[j]);
    }
    let mean = R::from_f64(TURBULENCE_MEAN);
    // 0: no term (stopped); 1: a full octave; 2: the faded one; 3: the mean.
    let mut kind = [0u8; CHUNK];
    let mut scaled = [[zero; CHUNK]; D];
    let mut value = [zero; CHUNK];
    for octave in 0..top {
        // Branch-free, so that the loops over the chunk vectorise.
        let mut any_live = false;
        let mut any_noise = false;
        for j in 0..m {
            let a = amplitude[j].abs();
            let stop = !live[j] || octave >= max[j] || !(a >= R::MIN_POSITIVE && a <= R::MAX);
            let full_octave = octave < full[j];
            let faded = octave == full[j] && fade_last[j] > zero;
            let k: u8 = if stop {
                0
            } else if full_octave {
                1
            } else if faded {
                2
            } else if f.turbulent {
                3
            } else {
                0
            };
            live[j] = k != 0;
            any_live |= k != 0;
            any_noise |= k == 1 || k == 2;
            kind[j] = k;
        }
        if !any_live {
            break;
        }
        if any_noise {
            for (c, s) in scaled.iter_mut().enumerate() {
                let src = &p[c][base..base + m];
                for j in 0..m {
                    s[j] = src[j] * frequency[j];
                }
            }
            noise_slices::<R, D>(std::array::from_fn(|c| &scaled[c][..m]), &mut value[..m]);
        }
        for j in 0..m {
            let (k, v) = (kind[j], value[j]);
            let shaped = if f.turbulent { v.abs() } else { v };
            let partial = if f.turbulent { lerp(fade_last[j], mean, shaped) } else { fade_last[j] * shaped };
            let term = if k == 1 {
                shaped
            } else if k == 2 {
                partial
            } else {
                mean
            };
            let added = sum[j] + amplitude[j] * term;
            let (next_f, next_a) = (frequency[j] * lac[j], amplitude[j] * gain[j]);
            let on = k != 0;
            sum[j] = if on { added } else { sum[j] };
            frequency[j] = if on { next_f } else { frequency[j] };
            amplitude[j] = if on { next_a } else { amplitude[j] };
        }
    }
    for j in 0..m {
        out[j] = sum[j].clamp(-R::MAX, R::MAX);
    }
}

#[inline(always)]
fn fractal_slices<R: Real, const D: usize>(p: [&[R]; D], f: &Fractal<'_, R>, out: &mut [R]) {
    let n = out.len();
    for (k, o) in out.chunks_mut(CHUNK).enumerate() {
        let base = k * CHUNK;
        if base >= n {
            break;
        }
        fractal_chunk::<R, D>(p, f, base, o);
    }
}

/// The scalar path: the per-point functions, one point at a time.
fn noise_points<R: Real, const D: usize>(p: [&[R]; D], out: &mut [R]) {
    let c = |k: usize, i: usize| p[k.min(D - 1)][i];
    for (i, o) in out.iter_mut().enumerate() {
        *o = match D {
            1 => super::noise::noise1(c(0, i)),
            2 => super::noise::noise2(c(0, i), c(1, i)),
            3 => super::noise::noise3(c(0, i), c(1, i), c(2, i)),
            _ => super::noise::noise4(c(0, i), c(1, i), c(2, i), c(3, i)),
        };
    }
}

/// The scalar path of the fractal sums (3-D or 4-D).
fn fractal_points<R: Real, const D: usize>(p: [&[R]; D], f: &Fractal<'_, R>, out: &mut [R]) {
    use super::noise::{fbm3, fbm4, turbulence3, turbulence4};
    let c = |k: usize, i: usize| p[k.min(D - 1)][i];
    for (i, o) in out.iter_mut().enumerate() {
        let oct = octaves_of(at(f.octaves, i));
        let (lac, gain, fp) = (at(f.lacunarity, i), at(f.gain, i), f.footprint.map(|s| at(s, i)));
        let (x, y, z) = (c(0, i), c(1, i), c(2, i));
        *o = match (D, f.turbulent) {
            (3, false) => fbm3(x, y, z, oct, lac, gain, fp),
            (3, true) => turbulence3(x, y, z, oct, lac, gain, fp),
            (_, false) => fbm4(x, y, z, c(3, i), oct, lac, gain, fp),
            (_, true) => turbulence4(x, y, z, c(3, i), oct, lac, gain, fp),
        };
    }
}

macro_rules! versions {
    ($name:ident, $body:ident, ($($arg:ident: $ty:ty),*)) => {
        mod $name {
            use super::*;

            #[multiversion(targets("x86_64+avx2+fma"))]
            pub(super) fn avx2<R: Real, const D: usize>($($arg: $ty),*) {
                $body::<R, D>($($arg),*)
            }

            #[multiversion(targets("x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl"))]
            pub(super) fn avx512<R: Real, const D: usize>($($arg: $ty),*) {
                $body::<R, D>($($arg),*)
            }
        }
    };
}

versions!(noise_impl, noise_slices, (p: [&[R]; D], out: &mut [R]));
versions!(fractal_impl, fractal_slices, (p: [&[R]; D], f: &Fractal<'_, R>, out: &mut [R]));

/// The instruction set a request runs with: `isa` when the CPU has it,
/// else the best one below it.
fn usable(isa: Isa) -> Isa {
    match isa {
        Isa::Avx512 if Isa::Avx512.available() => Isa::Avx512,
        Isa::Avx512 | Isa::Avx2 if Isa::Avx2.available() => Isa::Avx2,
        _ => Isa::Scalar,
    }
}

/// Per dimension, whether the compiler-vectorised clones beat the per-point
/// functions. In 4-D they are 3 to 4 times slower (noise: 160 against 40
/// ns a point with AVX2, 135 with AVX-512; fBm with AVX-512: 0.9 against
/// 0.25 to 0.3 µs; why was not looked into), so 4-D batches without the
/// hand-written kernels run the per-point functions.
const COMPILED_PAYS: [bool; 5] = [true, true, true, true, false];

/// The hand-written AVX-512 kernels (3-D and 4-D noise and fractal sums),
/// which say false where they did not run; none on other targets.
#[cfg(target_arch = "x86_64")]
use super::noise_avx512 as hand;

#[cfg(not(target_arch = "x86_64"))]
mod hand {
    use super::{Fractal, Real};

    pub(super) fn noise_batch<R: Real, const D: usize>(_: [&[R]; D], _: &mut [R]) -> bool {
        false
    }

    pub(super) fn fractal_batch<R: Real, const D: usize>(_: [&[R]; D], _: &Fractal<'_, R>, _: &mut [R]) -> bool {
        false
    }
}

fn check_lengths<R>(p: &[&[R]], n: usize) -> Result<(), BatchError> {
    if !(1..=4).contains(&p.len()) {
        return Err(BatchError::Dimension(p.len()));
    }
    for s in p {
        if s.len() != n {
            return Err(BatchError::Length { what: "a coordinate", len: s.len(), expected: n });
        }
    }
    Ok(())
}

fn check_param<R>(what: &'static str, s: &[R], n: usize) -> Result<(), BatchError> {
    if s.len() == n || s.len() == 1 { Ok(()) } else { Err(BatchError::Length { what, len: s.len(), expected: n }) }
}

/// `out[i] = noiseD(p[0][i], .., p[D-1][i])` for D = `p.len()` (1 to 4),
/// with `isa` (or the best instruction set below it that the CPU has).
/// Bit for bit the values of [`super::noise::noise1`] to
/// [`super::noise::noise4`].
pub fn noise_with<R: Real>(isa: Isa, p: &[&[R]], out: &mut [R]) -> Result<(), BatchError> {
    let n = out.len();
    check_lengths(p, n)?;
    macro_rules! go {
        ($d:literal) => {{
            let q: [&[R]; $d] = std::array::from_fn(|c| p[c]);
            match usable(isa) {
                Isa::Scalar => noise_points::<R, $d>(q, out),
                Isa::Avx2 if !COMPILED_PAYS[$d] => noise_points::<R, $d>(q, out),
                Isa::Avx2 => noise_impl::avx2::<R, $d>(q, out),
                Isa::Avx512 => {
                    if hand::noise_batch::<R, $d>(q, out) {
                        // Done by the hand-written kernels.
                    } else if COMPILED_PAYS[$d] {
                        noise_impl::avx512::<R, $d>(q, out)
                    } else {
                        noise_points::<R, $d>(q, out)
                    }
                }
            }
        }};
    }
    match p.len() {
        1 => go!(1),
        2 => go!(2),
        3 => go!(3),
        _ => go!(4),
    }
    Ok(())
}

/// [`noise_with`] on the best instruction set of this CPU.
pub fn noise<R: Real>(p: &[&[R]], out: &mut [R]) -> Result<(), BatchError> {
    noise_with(Isa::detect(), p, out)
}

/// fBm or turbulence over noise of dimension `p.len()` (3 or 4), with `isa` (or the best instruction set below it
/// that the CPU has). Bit for bit the values of
/// [`super::noise::fbm3`], [`super::noise::turbulence3`],
/// [`super::noise::fbm4`] and [`super::noise::turbulence4`] with the
/// octave count [`octaves_of`] of each point's `octaves`.
pub fn fractal_with<R: Real>(isa: Isa, p: &[&[R]], f: &Fractal<'_, R>, out: &mut [R]) -> Result<(), BatchError> {
    let n = out.len();
    if !(p.len() == 3 || p.len() == 4) {
        return Err(BatchError::Dimension(p.len()));
    }
    check_lengths(p, n)?;
    check_param("octaves", f.octaves, n)?;
    check_param("lacunarity", f.lacunarity, n)?;
    check_param("gain", f.gain, n)?;
    if let Some(fp) = f.footprint {
        check_param("footprint", fp, n)?;
    }
    macro_rules! go {
        ($d:literal) => {{
            let q: [&[R]; $d] = std::array::from_fn(|c| p[c]);
            match usable(isa) {
                Isa::Scalar => fractal_points::<R, $d>(q, f, out),
                Isa::Avx2 if !COMPILED_PAYS[$d] => fractal_points::<R, $d>(q, f, out),
                Isa::Avx2 => fractal_impl::avx2::<R, $d>(q, f, out),
                Isa::Avx512 => {
                    if hand::fractal_batch::<R, $d>(q, f, out) {
                        // Done by the hand-written kernels.
                    } else if COMPILED_PAYS[$d] {
                        fractal_impl::avx512::<R, $d>(q, f, out)
                    } else {
                        fractal_points::<R, $d>(q, f, out)
                    }
                }
            }
        }};
    }
    match p.len() {
        3 => go!(3),
        _ => go!(4),
    }
    Ok(())
}

/// [`fractal_with`] on the best instruction set of this CPU.
pub fn fractal<R: Real>(p: &[&[R]], f: &Fractal<'_, R>, out: &mut [R]) -> Result<(), BatchError> {
    fractal_with(Isa::detect(), p, f, out)
}

#[cfg(test)]
mod tests {
    use super::super::noise as scalar;
    use super::*;

    /// xorshift64*, uniform in [lo, hi).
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

    /// Coordinates that exercise every branch of the scalar lattice code:
    /// random points at growing scales up to 1e7, lattice points, cell
    /// edges, signed zeros, tiny negatives (fraction rounding to 1), the
    /// ends of the f32 and f64 integer ranges, huge and non-finite values.
    fn coordinates(seed: u64, count: usize) -> Vec<f64> {
        let mut rng = Rng(seed);
        let mut v = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            255.0,
            256.0,
            -256.0,
            255.999,
            -1e-9,
            1e-9,
            -1e-30,
            5e-324,
            -5e-324,
            1e-40,
            8388607.5,
            8388608.5,
            -8388608.5,
            16777216.0,
            16777217.0,
            4503599627370495.5,
            9007199254740993.0,
            2147483647.5,
            -2147483648.5,
            1e7,
            -1e7,
            1e7 + 0.25,
            -1e7 - 0.75,
            1e10 + 0.5,
            9.2e18,
            9223372036854775808.0,
            -9.3e18,
            3e38,
            -3e38,
            1e300,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for scale in [1.0, 10.0, 1e3, 1e5, 1e7] {
            for _ in 0..count {
                v.push(rng.next(-scale, scale));
            }
            for _ in 0..count / 8 {
                v.push(rng.next(-scale, scale).floor());
            }
        }
        v
    }

    /// `D` coordinate columns of `n` points, each column a different
    /// shuffle of the coordinate list, so that edge values meet ordinary
    /// ones in other axes.
    fn columns<R: Real>(d: usize, n: usize, seed: u64) -> Vec<Vec<R>> {
        let values = coordinates(seed, 400);
        let mut rng = Rng(seed ^ 0x5555);
        (0..d)
            .map(|c| {
                (0..n)
                    .map(|i| {
                        // Column 0 walks the list in order (every value
                        // appears), the others pick at random.
                        let k =
                            if c == 0 { i % values.len() } else { (rng.next(0.0, 1.0) * values.len() as f64) as usize };
                        R::from_f64(values[k.min(values.len() - 1)])
                    })
                    .collect()
            })
            .collect()
    }

    fn bits<R: Real>(v: R) -> u64 {
        v.to_f64().to_bits()
    }

    fn scalar_noise<R: Real>(p: &[Vec<R>], i: usize) -> R {
        match p.len() {
            1 => scalar::noise1(p[0][i]),
            2 => scalar::noise2(p[0][i], p[1][i]),
            3 => scalar::noise3(p[0][i], p[1][i], p[2][i]),
            _ => scalar::noise4(p[0][i], p[1][i], p[2][i], p[3][i]),
        }
    }

    fn noise_bits_match<R: Real>() {
        let n = 4000;
        for d in 1..=4 {
            let p = columns::<R>(d, n, 31 + d as u64);
            let refs: Vec<&[R]> = p.iter().map(|c| c.as_slice()).collect();
            let want: Vec<R> = (0..n).map(|i| scalar_noise(&p, i)).collect();
            // Values that are not all 0: the comparison means something.
            assert!(want.iter().filter(|v| v.abs() > R::from_f64(0.1)).count() > n / 10);
            for isa in Isa::ALL {
                for len in [0, 1, 7, 8, 63, 64, 65, n] {
                    let mut out = vec![R::from_f64(7.0); len];
                    let part: Vec<&[R]> = refs.iter().map(|c| &c[..len]).collect();
                    noise_with(isa, &part, &mut out).unwrap();
                    for i in 0..len {
                        assert_eq!(
                            bits(out[i]),
                            bits(want[i]),
                            "{} noise{d} {isa:?} at {:?}: {} vs scalar {}",
                            std::any::type_name::<R>(),
                            p.iter().map(|c| c[i]).collect::<Vec<_>>(),
                            out[i],
                            want[i]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn noise_batches_equal_scalar_bit_for_bit_f32() {
        noise_bits_match::<f32>();
    }

    #[test]
    fn noise_batches_equal_scalar_bit_for_bit_f64() {
        noise_bits_match::<f64>();
    }

    fn scalar_fractal<R: Real>(p: &[Vec<R>], i: usize, f: &Fractal<'_, R>) -> R {
        let oct = octaves_of(at(f.octaves, i));
        let (lac, gain) = (at(f.lacunarity, i), at(f.gain, i));
        let fp = f.footprint.map(|s| at(s, i));
        match (p.len(), f.turbulent) {
            (3, false) => scalar::fbm3(p[0][i], p[1][i], p[2][i], oct, lac, gain, fp),
            (3, true) => scalar::turbulence3(p[0][i], p[1][i], p[2][i], oct, lac, gain, fp),
            (_, false) => scalar::fbm4(p[0][i], p[1][i], p[2][i], p[3][i], oct, lac, gain, fp),
            (_, true) => scalar::turbulence4(p[0][i], p[1][i], p[2][i], p[3][i], oct, lac, gain, fp),
        }
    }

    fn fractal_bits_match<R: Real>() {
        let n = 700;
        let r = R::from_f64;
        let mut rng = Rng(77);
        // Per-point parameters, including the octave clamp's special
        // footprints (0, negative, infinite, NaN, huge, tiny) and counts
        // beyond 64 or below 0.
        let octaves: Vec<R> = (0..n).map(|i| r([0.0, 1.0, 6.0, 6.7, 8.0, 40.0, 64.0, 70.0, -2.0][i % 9])).collect();
        let footprints: Vec<R> = (0..n)
            .map(|i| match i % 11 {
                0 => r(0.0),
                1 => r(-1.0),
                2 => r(f64::INFINITY),
                3 => r(f64::NAN),
                4 => r(1e30),
                5 => r(1e-30),
                _ => r(rng.next(-14.0, 1.0).exp2()),
            })
            .collect();
        let lacs: Vec<R> = (0..n).map(|i| r([2.0, 1.99, 3.0, 0.5, 2.0][i % 5])).collect();
        let gains: Vec<R> = (0..n).map(|i| r([0.5, 0.7, 1.0, 1e-3, 0.5, -0.5][i % 6])).collect();
        let one = [r(2.0)];
        let half = [r(0.5)];
        let six = [r(6.0)];
        let mut checked_nonzero = 0;
        for d in [3, 4] {
            let p = columns::<R>(d, n, 101 + d as u64);
            let refs: Vec<&[R]> = p.iter().map(|c| c.as_slice()).collect();
            for turbulent in [false, true] {
                let cases: [Fractal<'_, R>; 4] = [
                    Fractal { octaves: &six, lacunarity: &one, gain: &half, footprint: None, turbulent },
                    Fractal { octaves: &six, lacunarity: &one, gain: &half, footprint: Some(&footprints), turbulent },
                    Fractal { octaves: &octaves, lacunarity: &lacs, gain: &gains, footprint: None, turbulent },
                    Fractal {
                        octaves: &octaves,
                        lacunarity: &lacs,
                        gain: &gains,
                        footprint: Some(&footprints),
                        turbulent,
                    },
                ];
                for f in &cases {
                    let want: Vec<R> = (0..n).map(|i| scalar_fractal(&p, i, f)).collect();
                    checked_nonzero += want.iter().filter(|v| v.abs() > r(0.05)).count();
                    for isa in Isa::ALL {
                        let mut out = vec![r(7.0); n];
                        fractal_with(isa, &refs, f, &mut out).unwrap();
                        for i in 0..n {
                            assert_eq!(
                                bits(out[i]),
                                bits(want[i]),
                                "{} fractal{d} turbulent {turbulent} {isa:?} at point {i}: {} vs scalar {}",
                                std::any::type_name::<R>(),
                                out[i],
                                want[i]
                            );
                        }
                    }
                }
            }
        }
        assert!(checked_nonzero > n * 4);
    }

    #[test]
    fn fractal_batches_equal_scalar_bit_for_bit_f32() {
        fractal_bits_match::<f32>();
    }

    #[test]
    fn fractal_batches_equal_scalar_bit_for_bit_f64() {
        fractal_bits_match::<f64>();
    }

    /// The arithmetic gradients are the table rows, factor for factor,
    /// signed zeros included.
    #[test]
    fn gradients_equal_the_tables() {
        let g64 = &scalar::GRADIENTS_F64;
        let g32 = &scalar::GRADIENTS_F32;
        for [x, y, z, w] in [[0.3f64, -0.7, 0.0, -0.0], [-0.0, 0.0, -0.0, 0.0], [1.5, -2.25, 0.125, 3.0]] {
            for h in 0..256i32 {
                let k = h as usize;
                let t1 = g64.g1[k & 15] * x;
                let t2 = g64.g2[k & 7][0] * x + g64.g2[k & 7][1] * y;
                let g = g64.g3[k & 15];
                let t3 = g[0] * x + g[1] * y + g[2] * z;
                let g = g64.g4[k & 31];
                let t4 = g[0] * x + g[1] * y + g[2] * z + g[3] * w;
                assert_eq!(grad1(h, x).to_bits(), t1.to_bits(), "1-D {h}");
                assert_eq!(grad2(h, x, y).to_bits(), t2.to_bits(), "2-D {h}");
                assert_eq!(grad3(h, x, y, z).to_bits(), t3.to_bits(), "3-D {h}");
                assert_eq!(grad4(h, x, y, z, w).to_bits(), t4.to_bits(), "4-D {h}");
                let (a, b, c, e) = (x as f32, y as f32, z as f32, w as f32);
                let g = g32.g3[k & 15];
                assert_eq!(grad3(h, a, b, c).to_bits(), (g[0] * a + g[1] * b + g[2] * c).to_bits());
                let g = g32.g4[k & 31];
                assert_eq!(grad4(h, a, b, c, e).to_bits(), (g[0] * a + g[1] * b + g[2] * c + g[3] * e).to_bits());
            }
        }
    }

    #[test]
    fn perlin_reference_through_the_batch_f64() {
        for name in ["unit", "wide"] {
            let path = format!("{}/../../tests/data/perlin/improved-noise-{name}.txt", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(&path).unwrap();
            let rows: Vec<Vec<f64>> = text
                .lines()
                .filter(|l| !l.trim().is_empty())
                .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
                .collect();
            assert!(rows.len() >= 64);
            let col = |k: usize| rows.iter().map(|r| r[k]).collect::<Vec<f64>>();
            let (x, y, z, want) = (col(0), col(1), col(2), col(3));
            for isa in Isa::ALL {
                let mut out = vec![0.0; rows.len()];
                noise_with(isa, &[&x, &y, &z], &mut out).unwrap();
                let err = out.iter().zip(&want).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(err <= 1e-12, "{name} {isa:?}: {err:e}");
            }
        }
    }

    #[test]
    fn bad_shapes_are_errors() {
        let x = [0.5f32; 4];
        let mut out = [0.0f32; 4];
        assert_eq!(noise(&[], &mut out), Err(BatchError::Dimension(0)));
        assert_eq!(noise(&[&x[..]; 5], &mut out), Err(BatchError::Dimension(5)));
        assert!(matches!(noise(&[&x[..3]], &mut out), Err(BatchError::Length { len: 3, expected: 4, .. })));
        let f = Fractal { octaves: &x[..2], lacunarity: &x, gain: &x, footprint: None, turbulent: false };
        assert!(matches!(fractal(&[&x, &x, &x], &f, &mut out), Err(BatchError::Length { what: "octaves", .. })));
        let f = Fractal { octaves: &x[..1], lacunarity: &x, gain: &x[..1], footprint: Some(&x[..3]), turbulent: true };
        assert!(matches!(fractal(&[&x, &x, &x], &f, &mut out), Err(BatchError::Length { what: "footprint", .. })));
        let f = Fractal { octaves: &x, lacunarity: &x, gain: &x, footprint: None, turbulent: false };
        assert_eq!(fractal(&[&x[..], &x[..]], &f, &mut out), Err(BatchError::Dimension(2)));
        assert!(BatchError::Dimension(5).to_string().contains("1 to 4"));
    }

    #[test]
    fn detection_picks_an_available_set() {
        let isa = Isa::detect();
        assert!(isa.available());
        println!("noise batches run with {}", isa.name());
        // Nothing better than the choice is available.
        assert!(Isa::ALL.iter().skip_while(|&&i| i != isa).skip(1).all(|i| !i.available()));
    }
}
