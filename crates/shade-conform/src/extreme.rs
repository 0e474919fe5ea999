//! The extreme cases of the numerics notes: cases 1-16 of docs/numerics.md
//! ("Extreme cases a harness should run") through the interpreter in f32
//! and f64 and, given a [`Runner`], on a WGSL implementation.
//! docs/accuracy.md holds the tables the tests print (tests/extreme.rs on
//! the interpreter, tests/gpu_extreme.rs on wgpu, tests/browser_tint.rs on
//! Tint).
//!
//! [`entries`] is one [`Entry`] per case. Each has sub-cases ([`SubCase`]):
//! source in the shading language (expressions, or a small `.shade` file
//! next to textures written by [`Fixtures`]), the shading points to
//! evaluate it at, the documented range of every component, and a bound on
//! |f32 - f64| with where it comes from. [`run`] turns every sub-case into
//! a [`Probe`] and runs it with [`run_probe`]: the interpreter in both
//! precisions and, given a runner, the WGSL module that `shade_wgsl`
//! compiles from the same program. For every point and component it
//! checks: no NaN or Inf in either precision, both values inside the range,
//! |f32 - f64| within the bound (and, where a sub-case has one, that the
//! f64 value is the one the language documents); on the runner, no NaN or
//! Inf (flagged in the shader), the value inside the range, and
//! |GPU - f64| within the f32 bound plus the sub-case's WGSL term.
//!
//! An expression is wrapped into a surface the way [`crate::builtins`]
//! wraps a built-in (`float r` as `emission(color(r, 0, 0))`, a vector as
//! `emission(color(r))`, a material as it is) and only the components of
//! its type are compared; the values of all expressions (or of all
//! surfaces of a file) at a point are concatenated.
//!
//! The f32 run gets the f64 inputs rounded to f32, as a GPU would. So the
//! difference includes the rounding of the inputs, and where a result
//! amplifies it (`sin(1e4 x)`, noise and marble at 1e4, a filter narrower
//! than ulp(x)) the bound is ulp(input) times the derivative, computed per
//! point, not a small constant that pretends otherwise. Bounds marked
//! "analysis" are derived in the comments (from input rounding, noise's
//! Lipschitz constant, the f32 functions' ulp accuracy and the kernels' own
//! stated bounds); "exact" means both precisions give the same value bit
//! for bit by construction.
//!
//! # The bound on a WGSL implementation
//!
//! The f32 bound already holds the rounding of the inputs (the runner gets
//! the same f32 inputs) and the error of the interpreter's f32 functions.
//! A WGSL implementation may be less accurate than those functions, by as
//! much as WGSL's accuracy rules allow (docs/numerics.md); so the bound on
//! |GPU - f64| is the f32 bound plus the WGSL term of each sub-case
//! ([`SubCase::wgsl`]): the accuracy the built-in grid of
//! [`crate::builtins`] uses for the operations the sub-case calls, carried
//! through the sub-case's slope. `sin` is WGSL's 2^-11 absolute on the
//! reduced argument plus [`K_SENS`] ulps of the argument for the
//! reduction, `pow` [`crate::builtins::pow_own`], `normalize` 16 u, a
//! frame 32 u, `length` 12 ulp, the bilinear lookup and the filtered
//! checker the grid's terms.

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use shade_eval::kernels::mapping::{PROJECT_LIMIT, W_EPS, projector_matrix};
use shade_eval::kernels::shading::{TANGENT_PARALLEL_SIN, TINY};
use shade_eval::kernels::texture::{ColorSpace, Texture};
use shade_eval::kernels::vec::{V2, V3};
use shade_eval::kernels::{pattern, shading};
use shade_eval::textures::{TextureCache, default_paths};
use shade_eval::{Light, ShadingPoint};
use shade_ir::Program;
use shade_job::Runner;

use crate::builtins::{K_SENS, pow_own, wrap};
use crate::points::r32;
use crate::{Lighting, NoImports, Probe, SurfaceEnv, run_probe, ulp32};

type Pt = ShadingPoint<f64>;

// ---------------------------------------------------------------------------
// Constants the bounds are built from.

/// f32 machine epsilon, 2^-23 (ulp(1)).
const EPS: f64 = f32::EPSILON as f64;

/// Bound on every partial derivative of `noise` in 1 to 4 D (the proof
/// bounds: 1-D `(8 + 15/8 * 8 + 16) / 4 = 9.75`; 2-D and 3-D
/// `1 + 15/8 * 4 = 8.5` (kernels::noise::NOISE3_LIPSCHITZ); 4-D
/// `0.719 * (1 + 15/8 * 6) = 8.8`).
const NOISE_L: f64 = 10.0;

/// f32 arithmetic error of one noise evaluation on the same (f32) input:
/// 134 u = 8.0e-6 for noise3 (the first-order analysis in kernels/noise.rs,
/// NOISE3_ARITH_F32); noise4's four lerp levels give 178 u * 0.719 = 7.6e-6.
const NOISE_ARITH: f64 = 1e-5;

/// |f32(2 pi) - 2 pi| = 1.75e-7: what the f32 argument reduction of `sin`
/// loses per period.
fn tau32_err() -> f64 {
    (std::f32::consts::TAU as f64 - TAU).abs()
}

/// Lipschitz constant of marble's colour spline in its parameter t:
/// 3 spans * sum of max |Catmull-Rom weight'| (0.5 + 1.389 + 1.389 + 0.5 =
/// 3.78) * half the largest knot spread (0.78 / 2; the weights' derivatives
/// sum to 0, so knots count from their midpoint) = 4.42.
const SPLINE_L: f64 = 4.5;

/// Width of the texture of case 7 and the largest difference of two
/// neighbouring texels in it (linear values; checked when it is written).
const BIG: u32 = 1024;
const BIG_STEP: f64 = 0.036;

/// The projector of case 14: at the origin, looking along -z, so w = -P.z.
const PROJ_FOV: f64 = 0.6;

// ---------------------------------------------------------------------------
// Small helpers for bounds.

/// How far rounding to f32 moves `x` (0 for non-finite input, which stays
/// what it is).
fn d32(x: f64) -> f64 {
    if x.is_finite() { (x - r32(x)).abs() } else { 0.0 }
}

/// Distance of `a` and `b` modulo 256, noise's period.
fn dist256(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(256.0);
    d.min(256.0 - d)
}

/// Distance of `a` and `b` modulo 1 (repeat-wrapped texture coordinates).
fn dist1(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

fn arr(v: V3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Sum of the components' f32 rounding over the largest |component|: a
/// bound on the angle between `v` and its f32 rounding.
fn dir_err(v: V3<f64>) -> f64 {
    let m = v.max_abs_component();
    if !(m >= TINY) || !v.is_finite() {
        return 0.0;
    }
    arr(v).iter().map(|x| d32(*x)).sum::<f64>() / m
}

fn unit_or(v: V3<f64>, fallback: V3<f64>) -> V3<f64> {
    if !(v.max_abs_component() >= TINY) || !v.is_finite() { fallback } else { v / v.length() }
}

/// |f32 noise(p32) - f64 noise(p)| for coordinates `p` whose f32
/// counterparts are `p32`: the Lipschitz constant times the (periodic)
/// input difference, at most 2 (the range), plus the f32 arithmetic. Zero
/// when every coordinate is an integer in both: then every corner term is 0
/// and both precisions return exactly 0.
fn noise_err(p: &[f64], p32: &[f64]) -> f64 {
    let lattice = p.iter().zip(p32).all(|(a, b)| a == b && a.fract() == 0.0);
    if lattice {
        return 0.0;
    }
    let d: f64 = p.iter().zip(p32).map(|(a, b)| dist256(*a, *b)).sum();
    (NOISE_L * d).min(2.0) + NOISE_ARITH
}

/// |f32 - f64| of fbm/turbulence over noise3 with lacunarity 2, gain 1/2,
/// `octaves` octaves, at `p` (f64) and `p32` (what the f32 program feeds
/// it). Octave k evaluates noise at 2^k p, exactly in both precisions (a
/// power of two), so its error is `noise_err(2^k p, 2^k p32)` weighted by
/// 2^-k: the input rounding is amplified by 2^k and damped by 2^-k, until
/// the octave saturates at the range. Plus the arithmetic: 2 * NOISE_ARITH
/// over the octaves, 40 additions of 1.2e-7, and with a footprint the
/// octave count n (f32 log2: |dn| < 1e-5) moving the fade of the partial
/// octave (slope 3.75).
fn fractal_err(p: [f64; 3], p32: [f64; 3], octaves: i32, footprint: bool) -> f64 {
    let mut e = 0.0;
    for k in 0..octaves {
        let f = 2f64.powi(k);
        let a = p.map(|x| x * f);
        let b = p32.map(|x| x * f);
        let d: f64 = a.iter().zip(&b).map(|(x, y)| dist256(*x, *y)).sum();
        e += 0.5f64.powi(k) * (NOISE_L * d).min(2.0);
    }
    e + 2.0 * NOISE_ARITH + 5e-6 + if footprint { 3.75 * 1e-5 } else { 0.0 }
}

/// |f32 sin - f64 sin| at an argument of magnitude `a` whose f32 value is
/// already off by `da`. The interpreter reduces `x - 2 pi round(x / 2 pi)`
/// in the working precision: in f32 that loses k |f32(2 pi) - 2 pi| (k
/// periods) plus the rounding of the product (ulp(a) / 2; the subtraction
/// is exact by Sterbenz), then f32 sin adds an ulp of the result. The f64
/// reference itself is off by k |f64(2 pi) - 2 pi| (2.5e-16 a period) and
/// an ulp.
fn sin_err(a: f64, da: f64) -> f64 {
    let k = (a.abs() / TAU).round();
    let reduce = if k > 0.0 { k * tau32_err() + ulp32(a) / 2.0 } else { 0.0 };
    da + reduce + EPS + k * 2.5e-16 + 1e-15
}

// ---------------------------------------------------------------------------
// WGSL's accuracy, as the built-in grid states it (crate::builtins).

/// f32 unit roundoff, 2^-24.
const U: f64 = EPS / 2.0;

/// WGSL `sin` at an argument of magnitude `a`: 2^-11 absolute on the
/// reduced argument, the reduction within [`K_SENS`] ulps of `a` (slope at
/// most 1), and an ulp of the result.
fn sin_wgsl(a: f64) -> f64 {
    2f64.powi(-11) + K_SENS * ulp32(a) + EPS
}

/// A bilinear lookup in an n-texel-wide texture whose neighbouring texels
/// differ by at most `step`, at a wrapped coordinate in [0, 1]: step x n x
/// 2 ulp of s (and of s n), the trilinear weight from WGSL log2 (2^-21), and
/// WGSL's `fract` (which may return 1.0: an ulp of 1).
fn texture_wgsl(n: f64, step: f64) -> f64 {
    2.0 * step * n * (2.0 * ulp32(1.0) + ulp32(n)) + 4.0 * step * 2f64.powi(-21) + 1e-6
}

/// The frame's WGSL term: a frame product and a normalize, 32 u, divided
/// by sin(T, N) where Gram-Schmidt is used.
fn frame_wgsl(p: &Pt) -> f64 {
    let s = tangent_sin(p);
    if s.is_nan() || s < TANGENT_PARALLEL_SIN - 1e-4 { 32.0 * U } else { 32.0 * U * (1.0 + 1.0 / s) }
}

/// The filtered checker's box (p +- w/2) cancels in f32: 8 ulp(|p|) / w, at
/// most 1, plus the kernel's 1e-6; unfiltered (w = 0) it is `floor` alone,
/// exact.
fn checker_wgsl(p: &Pt) -> f64 {
    let w = p.dpdx.x.abs() + p.dpdy.x.abs();
    if w == 0.0 {
        return 0.0;
    }
    let x = p.p.x.abs().max(p.p.y.abs());
    (8.0 * (ulp32(x) + ulp32(w)) / w).min(1.0) + 1e-6
}

/// The octave count of a filtered fBm comes from WGSL `log2` of the
/// footprint (2^-21 on [0.5, 2], 3 ULP elsewhere, and |log2| <= 149 for an
/// f32), through the fade of the partial octave (slope 3.75).
fn octaves_wgsl() -> f64 {
    3.75 * (2f64.powi(-21) + 3.0 * ulp32(149.0))
}

// ---------------------------------------------------------------------------
// Sub-cases and entries.

/// The shader of a sub-case.
#[derive(Clone, Copy, Debug)]
pub enum Shader {
    /// Expressions, each wrapped into a surface that returns it (see the
    /// module's documentation); the values of all are concatenated.
    Exprs(&'static [&'static str]),
    /// A `.shade` file (name, text) written into the fixture directory next
    /// to the textures; the values of its surfaces (emission of the colour
    /// under test) are concatenated.
    File(&'static str, &'static str),
}

/// A projector given by its placement (the matrix is built in f64 and
/// rounded to f32 for the f32 run and the runner, as a host would upload it).
#[derive(Clone, Copy, Debug)]
pub struct Projector {
    pub pos: [f64; 3],
    pub target: [f64; 3],
    pub up: [f64; 3],
    pub fov: f64,
    pub aspect: f64,
}

pub type Want = fn(&Pt, &[f64]) -> Result<(), String>;

/// A bound, or a term of one, at a point.
pub type Term = fn(&Pt) -> f64;

/// One sub-case: a shader, where to evaluate it, what must hold.
pub struct SubCase {
    pub what: &'static str,
    pub shader: Shader,
    pub points: Vec<Pt>,
    /// Every component of every result lies in [lo, hi].
    pub range: (f64, f64),
    /// Bound on |f32 - f64| of every component at a point.
    pub bound: fn(&Pt) -> f64,
    /// Where the bound comes from (shown in the table).
    pub from: &'static str,
    /// What WGSL's accuracy adds to `bound` on a runner, and where it
    /// comes from.
    pub wgsl: Option<(Term, &'static str)>,
    /// What the f64 value must be, where the language says.
    pub want: Option<Want>,
    pub lights: Vec<([f64; 3], [f64; 3])>,
    pub projector: Option<Projector>,
}

fn probe(
    what: &'static str,
    shader: Shader,
    points: Vec<Pt>,
    range: (f64, f64),
    bound: fn(&Pt) -> f64,
    from: &'static str,
) -> SubCase {
    SubCase { what, shader, points, range, bound, from, wgsl: None, want: None, lights: Vec::new(), projector: None }
}

impl SubCase {
    fn want(mut self, w: Want) -> SubCase {
        self.want = Some(w);
        self
    }
    fn wgsl(mut self, term: Term, from: &'static str) -> SubCase {
        self.wgsl = Some((term, from));
        self
    }
    fn light(mut self, position: [f64; 3], color: [f64; 3]) -> SubCase {
        self.lights.push((position, color));
        self
    }
    fn projector(mut self, p: Projector) -> SubCase {
        self.projector = Some(p);
        self
    }
}

/// One case of the numerics notes.
pub struct Entry {
    pub case: u32,
    pub what: &'static str,
    pub probes: Vec<SubCase>,
}

fn v3(x: f64, y: f64, z: f64) -> V3<f64> {
    V3::new(x, y, z)
}

/// A default shading point (plane facing +z, seen from +z, no footprint)
/// at P = Po = (x, y, z).
pub fn at(x: f64, y: f64, z: f64) -> Pt {
    Pt { p: v3(x, y, z), po: v3(x, y, z), ..Pt::default() }
}

fn zero() -> V3<f64> {
    V3::splat(0.0)
}

/// Every combination of `a` and `b`.
fn grid<A: Copy, B: Copy>(a: &[A], b: &[B], f: impl Fn(A, B) -> Pt) -> Vec<Pt> {
    a.iter().flat_map(|x| b.iter().map(|y| f(*x, *y)).collect::<Vec<_>>()).collect()
}

fn close(got: &[f64], want: &[f64], tol: f64) -> Result<(), String> {
    let bad = got.len() != want.len() || got.iter().zip(want).any(|(g, w)| (g - w).abs() > tol * (1.0 + w.abs()));
    if bad { Err(format!("got {got:?}, want {want:?} (tolerance {tol:e})")) } else { Ok(()) }
}

// ---------------------------------------------------------------------------
// The cases.

const MARBLE_MAP: &str = "spline(0.5 + 0.5 * sin(P.x), color(0.92, 0.90, 0.86), color(0.92, 0.90, 0.86), \
     color(0.92, 0.90, 0.86), color(0.70, 0.68, 0.72), color(0.20, 0.12, 0.25), color(0.20, 0.12, 0.25))";
const MARBLE_T: &str = "spline(P.y, color(0.92, 0.90, 0.86), color(0.92, 0.90, 0.86), \
     color(0.92, 0.90, 0.86), color(0.70, 0.68, 0.72), color(0.20, 0.12, 0.25), color(0.20, 0.12, 0.25))";
const STONE: [f64; 3] = [0.92, 0.90, 0.86];
const VEIN: [f64; 3] = [0.20, 0.12, 0.25];

/// The frame `tangent_space` builds from N, T, B: its T, B and N.
const FRAME: &[&str] =
    &["tangent_space(vec3(1.0, 0.0, 0.0))", "tangent_space(vec3(0.0, 1.0, 0.0))", "tangent_space(vec3(0.0, 0.0, 1.0))"];

/// One entry per case 1 to 16, in order.
pub fn entries() -> Vec<Entry> {
    vec![
        case1(),
        case2(),
        case3(),
        case4(),
        case5(),
        case6(),
        case7(),
        case8(),
        case9(),
        case10(),
        case11(),
        case12(),
        case13(),
        case14(),
        case15(),
        case16(),
    ]
}

const NOISE_1_TO_4: Shader = Shader::Exprs(&["noise(P.x)", "noise(P.xy)", "noise(P)", "noise(vec4(P, P.x + P.y))"]);

fn noise_bound(p: &Pt) -> f64 {
    // The 4-D call also reads P.x + P.y (exact for the points used: their
    // sum is an integer or a half-integer in both precisions, or huge).
    let c = [p.p.x, p.p.y, p.p.z, p.p.x];
    noise_err(&c, &c.map(r32))
}

fn case1() -> Entry {
    let lattice = [
        [0.0, 0.0, 0.0],
        [1.0, 2.0, 3.0],
        [-5.0, 7.0, -256.0],
        [255.0, 256.0, 257.0],
        [-1.0, -1.0, -1.0],
        [1000.0, -1000.0, 4096.0],
    ];
    let centres = [[0.5, 0.5, 0.5], [-0.5, 255.5, 0.5], [100.5, -0.5, 7.5], [-1000.5, 0.5, 1000.5]];
    let pts = |ps: &[[f64; 3]]| ps.iter().map(|p| at(p[0], p[1], p[2])).collect::<Vec<_>>();
    Entry {
        case: 1,
        what: "noise at lattice points and cell centres",
        probes: vec![
            // Range [0, 0]: exactly zero in both precisions.
            probe(
                "noise 1-4 D at lattice points",
                NOISE_1_TO_4,
                pts(&lattice),
                (0.0, 0.0),
                noise_bound,
                "exact (every corner term is 0)",
            )
            .wgsl(|_| 0.0, "exact: every corner term is 0 in any f32 arithmetic"),
            probe(
                "noise 1-4 D at cell centres",
                NOISE_1_TO_4,
                pts(&centres),
                (-1.0, 1.0),
                noise_bound,
                "analysis: f32 arithmetic of noise (134 u)",
            )
            .wgsl(|_| 0.0, "none: noise is +, *, floor (correctly rounded in WGSL), its 1e-5 is in the f32 bound"),
        ],
    }
}

fn case2() -> Entry {
    let xs = [8388608.5, 16777216.0, 1e10, -1e10, 3e38, -3e38];
    let mut points = Vec::new();
    for &x in &xs {
        points.push(at(x, 0.3, 0.7));
        points.push(at(0.3, x, 0.7));
        points.push(at(0.25, 0.5, x));
        points.push(at(x, x, x));
    }
    Entry {
        case: 2,
        what: "noise at 2^23 + 0.5, 2^24, +-1e10, +-3e38",
        probes: vec![
            probe(
                "noise 1-4 D, one or all coordinates huge",
                Shader::Exprs(&["noise(P)", "noise(P.x)", "noise(P.xy)", "noise(vec4(P, 0.25))"]),
                points,
                (-1.0, 1.0),
                |p| {
                    // The 4-D call's fourth coordinate, 0.25, is never a lattice
                    // value.
                    let c = [p.p.x, p.p.y, p.p.z, 0.25];
                    noise_err(&c, &c.map(r32))
                },
                "analysis: L * (input rounding mod 256), at most 2",
            )
            .wgsl(|_| 0.0, "none: as case 1"),
        ],
    }
}

fn case3() -> Entry {
    let ps = [[1000.3, -999.7, 1000.1], [1000.25, -999.5, 1000.125], [-999.999, 1000.0, 0.5]];
    // Footprint |dP/dx| = |dP/dy|: none, tiny (its square underflows in
    // f32), fractional octave counts, huge (its square overflows in f32).
    let widths = [0.0, 1e-30, 1e-20, 1e-3, 0.3, 1e3, 1e20, 1e30];
    let points = grid(&ps, &widths, |p, w| Pt { dpdx: v3(w, 0.0, 0.0), dpdy: v3(0.0, w, 0.0), ..at(p[0], p[1], p[2]) });
    Entry {
        case: 3,
        what: "fbm / turbulence, 40 octaves, |p| = 1e3",
        probes: vec![
            probe(
                "fbm(P, 40), turbulence(P, 40); dPdx, dPdy 0 .. 1e30",
                Shader::Exprs(&["fbm(P, 40)", "turbulence(P, 40)"]),
                points,
                (-2.0, 2.0),
                |p| {
                    let c = arr(p.p);
                    fractal_err(c, c.map(r32), 40, p.dpdx.max_abs_component() > 0.0)
                },
                "analysis: sum over octaves of 2^-k min(2, L 2^k rounding)",
            )
            .wgsl(
                |p| if p.dpdx.max_abs_component() > 0.0 { octaves_wgsl() } else { 0.0 },
                "octave count from WGSL log2 (3 ULP of at most 149) through the fade, 3.75",
            ),
        ],
    }
}

fn case4() -> Entry {
    let xs = [
        FRAC_PI_2,
        -FRAC_PI_2,
        3.0 * FRAC_PI_2,
        FRAC_PI_2 + TAU,
        FRAC_PI_2 + 100.0 * TAU,
        -FRAC_PI_2 - 1e4 * TAU,
        PI,
        0.0,
    ];
    let ts = [0.0, 1.0, 1.0 + EPS, -1.0 / 16777216.0, 0.5, 1e30, -1e30];
    Entry {
        case: 4,
        what: "marble's colour map at the ends of sin's range",
        probes: vec![
            probe(
                "spline(0.5 + 0.5 sin(x), marble colours), x = +-pi/2 + 2 pi k",
                Shader::Exprs(&[MARBLE_MAP]),
                xs.iter().map(|&x| at(x, 0.0, 0.0)).collect(),
                // Catmull-Rom overshoot: weights >= -0.0741 each, two of them.
                (0.0, 1.04),
                |p| SPLINE_L * 0.5 * sin_err(p.p.x, d32(p.p.x)) + 2e-6,
                "analysis: spline slope * sin error (input, reduction, 1 ulp)",
            )
            .wgsl(|p| SPLINE_L * 0.5 * sin_wgsl(p.p.x), "spline slope * WGSL sin (2^-11 + 4 ulp(x) reduction)")
            .want(|p, v| {
                // sin = +-1 exactly in f64: the first or the last knot shown.
                if p.p.x == FRAC_PI_2 {
                    close(v, &VEIN, 1e-12)
                } else if p.p.x == -FRAC_PI_2 {
                    close(v, &STONE, 1e-12)
                } else {
                    Ok(())
                }
            }),
            probe(
                "spline(t, marble colours), t = 0, 1, 1 + 2^-23, -2^-24, +-1e30",
                Shader::Exprs(&[MARBLE_T]),
                ts.iter().map(|&t| at(0.0, t, 0.0)).collect(),
                (0.0, 1.04),
                |p| SPLINE_L * d32(p.p.y.clamp(0.0, 1.0)) + 2e-6,
                "analysis: spline slope * rounding of t",
            )
            .wgsl(|_| 0.0, "none: the spline is +, *, clamp")
            .want(|p, v| match p.p.y {
                t if t >= 1.0 => close(v, &VEIN, 1e-12),
                t if t <= 0.0 => close(v, &STONE, 1e-12),
                _ => Ok(()),
            }),
        ],
    }
}

/// Marble's stripe at P: `0.5 + 0.5 sin(3 P.x + 5 turbulence(3 P, 6))`.
fn marble_err(p: &Pt) -> f64 {
    let c = arr(p.p);
    let c3 = c.map(|x| 3.0 * x);
    let c3_32 = c.map(|x| (3.0f32 * x as f32) as f64);
    let turb = fractal_err(c3, c3_32, 6, false);
    let lin = (3.0 * c[0] - c3_32[0]).abs();
    let a = 3.0 * c[0].abs() + 10.0;
    let da = lin + 5.0 * turb + ulp32(10.0) / 2.0 + ulp32(a) / 2.0;
    (0.5 * sin_err(a, da) + EPS).min(1.0)
}

/// Wood's ring phase at P: `length(cross(P, y)) * 6 + 0.6 fbm(1.5 P, 4)`.
fn wood_err(p: &Pt) -> f64 {
    let c = arr(p.p);
    let r = (c[0] * c[0] + c[2] * c[2]).sqrt();
    let dr = d32(c[0]) + d32(c[2]) + 4.0 * EPS * r;
    let c15 = c.map(|x| 1.5 * x);
    let c15_32 = c.map(|x| (1.5f32 * x as f32) as f64);
    let fbm = fractal_err(c15, c15_32, 4, false);
    6.0 * dr + ulp32(6.0 * r) / 2.0 + 0.6 * fbm + ulp32(1.2) / 2.0 + ulp32(6.0 * r + 1.2) / 2.0
}

fn case5() -> Entry {
    let far = [
        [1e4, 0.3, 0.7],
        [1e4 + 0.3, 0.3, 0.7],
        [1e5, 0.3, 0.7],
        [1e5 + 0.3, 0.3, 0.7],
        [-1e5 + 0.7, 0.25, 0.5],
        [12345.678, -0.5, 0.125],
    ];
    let far_pts: Vec<Pt> = far.iter().map(|p| at(p[0], p[1], p[2])).collect();
    Entry {
        case: 5,
        what: "marble / wood at x = 1e4, 1e5",
        probes: vec![
            probe(
                "sin(1e4 * P.x), P.x = 0.3 .. 10",
                Shader::Exprs(&["sin(1e4 * P.x)"]),
                [1.0, 1.5, 0.3, 7.7, -9.3, 10.0].iter().map(|&x| at(x, 0.0, 0.0)).collect(),
                (-1.0, 1.0),
                |p| {
                    let x = p.p.x;
                    let a32 = (1e4f32 * x as f32) as f64;
                    sin_err(1e4 * x, (1e4 * x - a32).abs())
                },
                "analysis: 1e4 * rounding of P.x + ulp(1e4 x) + reduction",
            )
            .wgsl(|p| sin_wgsl(1e4 * p.p.x), "WGSL sin: 2^-11 + 4 ulp(1e4 x) reduction"),
            probe(
                "sin(P.x), P.x = 1e4, 1e5 (+ fractions)",
                Shader::Exprs(&["sin(P.x)"]),
                far_pts.clone(),
                (-1.0, 1.0),
                |p| sin_err(p.p.x, d32(p.p.x)),
                "analysis: rounding of P.x + reduction (k |f32(2pi) - 2pi|)",
            )
            .wgsl(|p| sin_wgsl(p.p.x), "WGSL sin: 2^-11 + 4 ulp(x) reduction"),
            probe(
                "marble stripe 0.5 + 0.5 sin(3 P.x + 5 turbulence(3 P, 6))",
                Shader::Exprs(&["0.5 + 0.5 * sin(3.0 * P.x + 5.0 * turbulence(P * 3.0, 6))"]),
                far_pts.clone(),
                (0.0, 1.0),
                marble_err,
                "analysis: input rounding * (3 + 5 * 6 octaves * L), at most 1",
            )
            .wgsl(|p| 0.5 * sin_wgsl(3.0 * p.p.x.abs() + 10.0), "0.5 * WGSL sin at 3 x + 10"),
            probe(
                "wood ring phase length(cross(P, y)) * 6 + 0.6 fbm(1.5 P, 4)",
                Shader::Exprs(&["length(cross(P, vec3(0.0, 1.0, 0.0))) * 6.0 + 0.6 * fbm(P * 1.5, 4)"]),
                far_pts,
                (-1.2, 6.0 * 1.0001e5 + 1.2),
                wood_err,
                "analysis: 6 * rounding of |P| + ulp(6 r) + 0.6 * fbm error",
            )
            .wgsl(|p| 6.0 * 12.0 * ulp32(p.p.x.hypot(p.p.z)), "6 * WGSL length (12 ulp)"),
        ],
    }
}

/// |f32 - f64| of a bilinear lookup in an n-texel-wide texture whose
/// neighbouring texels differ by at most `step`, when the coordinates
/// differ by (ds, dt): n * step * (ds + dt), at most 1 (texels are in
/// [0, 1]), plus the lookup's arithmetic (8 eps) and a mip-level blend
/// moved by f32 log2 (1e-6).
fn texture_err(n: f64, step: f64, ds: f64, dt: f64) -> f64 {
    (n * step * (ds + dt)).min(1.0) + 8.0 * EPS + 1e-6
}

/// The reduced coordinate `fract(x)` in f32 and f64.
fn fract_pair(x: f64) -> (f64, f64) {
    (pattern::fract(x), pattern::fract(x as f32) as f64)
}

fn case6() -> Entry {
    let xs = [-1e-9, -1e-30, -0.0, 1e-9, 1.0 - 1e-9, -1.0 - 1e-9, -2.5e-8];
    let points: Vec<Pt> = xs.iter().map(|&x| at(x, 0.375, 0.0)).collect();
    // Repeat: the lookup is periodic, so the distance that matters is
    // modulo 1. Clamp and mirror are not: fract(-1 - 1e-9) is 0 in f32
    // (the input rounds to -1) and 1 - 1e-9 in f64, the two ends of the
    // texture.
    let repeat = |p: &Pt| {
        let (a, b) = fract_pair(p.p.x);
        texture_err(4.0, 1.0, dist1(a, b), 0.0)
    };
    let plain = |p: &Pt| {
        let (a, b) = fract_pair(p.p.x);
        texture_err(4.0, 1.0, (a - b).abs(), 0.0)
    };
    let from = "analysis: width * texel step * |fract32 - fract64|";
    Entry {
        case: 6,
        what: "texture wrap of fract(-1e-9) (4 x 4 texture)",
        probes: vec![
            probe(
                "sample(t, fract(P.xy)), repeat",
                Shader::File(
                    "wrap_repeat.shade",
                    "surface s(texture t = \"tex4.png\") { return emission(sample(t, fract(P.xy))); }",
                ),
                points.clone(),
                (0.0, 1.0),
                repeat,
                from,
            )
            .wgsl(|_| texture_wgsl(4.0, 1.0), "bilinear lookup (grid's term) + WGSL fract"),
            probe(
                "sample(t, fract(P.xy), wrap: clamp)",
                Shader::File(
                    "wrap_clamp.shade",
                    "surface s(texture t = \"tex4.png\") { return emission(sample(t, fract(P.xy), wrap: clamp)); }",
                ),
                points.clone(),
                (0.0, 1.0),
                plain,
                from,
            )
            .wgsl(|_| texture_wgsl(4.0, 1.0), "bilinear lookup (grid's term) + WGSL fract"),
            probe(
                "sample(t, fract(P.xy), wrap: mirror)",
                Shader::File(
                    "wrap_mirror.shade",
                    "surface s(texture t = \"tex4.png\") { return emission(sample(t, fract(P.xy), wrap: mirror)); }",
                ),
                points,
                (0.0, 1.0),
                plain,
                from,
            )
            .wgsl(|_| texture_wgsl(4.0, 1.0), "bilinear lookup (grid's term) + WGSL fract"),
        ],
    }
}

fn case7() -> Entry {
    let uvs = [
        [1e6, 1e6],
        [1e6 + 0.5, 0.25],
        [-1e6, 1e6 + 0.25],
        [1e6 + 0.3, 0.7],
        [0.3, -1e6 - 0.3],
        [16777216.0, 3e38],
        [1e20, -1e20],
    ];
    // Footprints: none, one texel, a mip blend (level 6.7), the 1 x 1 level.
    let widths = [0.0, 1.0 / BIG as f64, 0.1, 10.0];
    let points = grid(&uvs, &widths, |uv, w| Pt {
        uv: V2::new(uv[0], uv[1]),
        duvdx: V2::new(w, 0.0),
        duvdy: V2::new(0.0, w),
        ..Pt::default()
    });
    Entry {
        case: 7,
        what: "uv = 1e6 on a 1024 x 1024 texture",
        probes: vec![
            probe(
                "sample(t, uv), repeat; footprint 0, 1 texel, 0.1, 10",
                Shader::File("big.shade", "surface s(texture t = \"tex1024.png\") { return emission(sample(t, uv)); }"),
                points,
                (0.0, 1.0),
                |p| {
                    let ds = dist1(pattern::fract(p.uv.x), pattern::fract(p.uv.x as f32) as f64);
                    let dt = dist1(pattern::fract(p.uv.y), pattern::fract(p.uv.y as f32) as f64);
                    texture_err(BIG as f64, BIG_STEP, ds, dt)
                },
                "analysis: 1024 * texel step * rounding of uv mod 1, at most 1",
            )
            .wgsl(
                |_| texture_wgsl(BIG as f64, BIG_STEP),
                "bilinear lookup (grid's term), trilinear weight from WGSL log2",
            ),
        ],
    }
}

/// Exact box average of the square wave (+1 where floor is even) over
/// [x - w/2, x + w/2], through its antiderivative, the triangle wave
/// F(x) = 1 - |(x mod 2) - 1|; x is reduced mod 2 first (exact), so nothing
/// cancels beyond 1e-16 / w.
fn square_box(x: f64, w: f64) -> f64 {
    let q = x.rem_euclid(2.0);
    let f = |a: f64| 1.0 - (a.rem_euclid(2.0) - 1.0).abs();
    if w == 0.0 {
        return if q < 1.0 { 1.0 } else { -1.0 };
    }
    (f(q + w / 2.0) - f(q - w / 2.0)) / w
}

fn case8() -> Entry {
    // Coordinates f32 holds exactly, and ones it rounds: 1 + 3e-5 by 1.7e-8,
    // 1e3 + 0.3 by 1.2e-5, 1e4 - 2e-5 by 2e-5 (to 1e4, across an edge).
    let exact = [1.0, 1e3, 1e4, 1e4 + 0.5];
    let rounded = [1.0 + 3e-5, 1e3 + 0.3, 1e4 - 2e-5];
    let ys = [0.25, 1.0];
    let ws = [0.0, 1e-4, 1e-3, 1e-2, 0.1];
    let points = |xs: &[f64]| {
        let mut out = Vec::new();
        for &x in xs {
            for &y in &ys {
                for &w in &ws {
                    out.push(Pt { dpdx: v3(w, 0.0, 0.0), dpdy: v3(0.0, w, 0.0), ..at(x, y, 0.0) });
                }
            }
        }
        out
    };
    let box_avg: Want = |p, v| {
        let w = p.dpdx.x;
        let want = 0.5 - 0.5 * square_box(p.p.x, w) * square_box(p.p.y, w);
        close(v, &[want], 1e-9)
    };
    let checker = || Shader::Exprs(&["checker(P.xy)"]);
    let from = "analysis: rounding of P / width + 1e-6 (kernel bound for equal inputs)";
    Entry {
        case: 8,
        what: "filtered checker at x = 1, 1e3, 1e4, width 1e-4 .. 0.1",
        probes: vec![
            probe(
                "checker(P.xy), width 0, 1e-4 .. 0.1, P exact in f32",
                checker(),
                points(&exact),
                (0.0, 1.0),
                checker_err,
                from,
            )
            .wgsl(checker_wgsl, "box filter cancellation 8 ulp(|p|) / w, at most 1 (grid's term)")
            .want(box_avg),
            probe(
                "checker(P.xy), width 0, 1e-4 .. 0.1, P rounded by f32",
                checker(),
                points(&rounded),
                (0.0, 1.0),
                checker_err,
                from,
            )
            .wgsl(checker_wgsl, "box filter cancellation 8 ulp(|p|) / w, at most 1 (grid's term)")
            .want(box_avg),
        ],
    }
}

/// The box average moves by at most 1/w per unit of a coordinate and by
/// |dw|/w with the width; the kernel states 1e-6 for identical inputs.
/// Unfiltered (w = 0) it is exact, unless rounding moves a coordinate
/// across an edge (1e4 - 2e-5 rounds to 1e4).
fn checker_err(p: &Pt) -> f64 {
    let w = p.dpdx.x;
    let (x, y) = (p.p.x, p.p.y);
    if w == 0.0 {
        let flips = x.floor() != r32(x).floor() || y.floor() != r32(y).floor();
        return if flips { 1.0 } else { 0.0 };
    }
    ((d32(x) + d32(y)) / w + 2.0 * d32(w) / w).min(1.0) + 1e-6
}

/// Phong with q = time, kd = 0, ks = 1 and one unit light at the origin:
/// the value is the specular lobe max(0, v.r)^q over r^2 = |P|^2.
fn phong_want(p: &Pt, v: &[f64]) -> Result<(), String> {
    let n = unit_or(p.n, v3(0.0, 0.0, 1.0));
    let l = unit_or(-p.p, n);
    let view = unit_or(-p.i, n);
    let r = n * (2.0 * n.dot(l)) - l;
    let cos = view.dot(r).clamp(0.0, 1.0);
    let want = cos.powf(p.time) / p.p.dot(p.p);
    close(&v[..1], &[want], 1e-8)
}

/// The lobe exp(q ln(1 - h)), h = |r - v|^2 / 2 ~ theta^2 / 2, moves with the
/// angle theta between r and v by at most q theta exp(-q theta^2 / 2) <=
/// sqrt(q) exp(-1/2) per radian. The angle moves with the rounding of P
/// (the light direction), of N (twice: it mirrors l) and of I, and with 8
/// eps of arithmetic (three normalizations and the reflection); the lobe's
/// own f32 arithmetic (ln, exp, h relative to itself) and 1 / r^2 add 4 eps.
fn phong_err(p: &Pt) -> f64 {
    let q = p.time;
    let dtheta = dir_err(p.p) + 2.0 * dir_err(p.n) + dir_err(p.i) + 8.0 * EPS;
    q.sqrt() * (-0.5f64).exp() * dtheta + 4.0 * EPS
}

/// A direction d (small integers) whose f32 normalization has a squared
/// length above 1, so that with n = l = v = d the f32 cosine v.r is
/// (1 + 2^-23)(1 + 2^-22): "cos = 1 + 2^-23".
fn long_unit() -> V3<f64> {
    for a in 1..8 {
        for b in 1..8 {
            for c in 1..8 {
                let d = V3::new(a as f32, b as f32, c as f32);
                let u = shading::normalize_or(d, V3::splat(0.0));
                let nl = u.dot(u);
                let r = u * (2.0 * nl) - u;
                if nl > 1.0 && u.dot(r) > 1.0 {
                    return v3(a as f64, b as f64, c as f64);
                }
            }
        }
    }
    panic!("no direction with an f32 cosine above 1");
}

fn case9() -> Entry {
    let qs = [1.0, 1e4, 1e6, 1e7];
    let d = long_unit();
    let mut points = Vec::new();
    for &q in &qs {
        let base = Pt { time: q, ..Pt::default() };
        // Light straight above the normal, viewer too: v = r, cos = 1.
        points.push(Pt { p: v3(0.0, 0.0, -1.0), ..base });
        // n = l = v = d (not axis-aligned): the f32 cosine is above 1.
        points.push(Pt { p: -d, n: d, i: -d, ..base });
        // Light at grazing incidence, viewer along n: r = -l, cos = 0.
        points.push(Pt { p: v3(-1.0, 0.0, 0.0), ..base });
        // Viewer opposite the mirror direction: cos = -1, clamped to 0.
        points.push(Pt { p: v3(-0.6, 0.0, -0.8), i: v3(-0.6, 0.0, 0.8), ..base });
        // r tilted by theta = 1/sqrt(q) and 3/sqrt(q): lobe e^-1/2 and e^-4.5,
        // the steepest part of the lobe.
        for k in [1.0, 3.0] {
            let t = k / q.sqrt();
            points.push(Pt { p: v3(-t.sin(), 0.0, -t.cos()), ..base });
        }
    }
    let pow_points =
        grid(&qs, &[1.0 + EPS, 1.0, 1.0 - EPS / 2.0, 0.999, 0.5, 0.0, -0.0], |q, x| Pt { time: q, ..at(x, 0.0, 0.0) });
    Entry {
        case: 9,
        what: "Phong q = 1, 1e4, 1e6, 1e7 at cos = 1 + 2^-23, 0, -0",
        probes: vec![
            probe(
                "phong(kd: 0, ks: 1, q: time), one light",
                Shader::Exprs(&["phong(kd: 0.0, ks: 1.0, q: time)"]),
                points,
                (0.0, 1.0),
                phong_err,
                "analysis: sqrt(q) e^-1/2 * angle rounding + 4 eps",
            )
            .wgsl(
                |p| p.time.sqrt() * (-0.5f64).exp() * 3.0 * 16.0 * U + 3e-5 + 1e-6,
                "three WGSL normalizes (16 u) through the lobe's slope + WGSL pow 3e-5 (grid's phong)",
            )
            .light([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])
            .want(phong_want),
            probe(
                "pow(clamp(x, 0, 1), q), x = 1 + 2^-23, 1 - 2^-24, 0, -0",
                Shader::Exprs(&["pow(clamp(P.x, 0.0, 1.0), time)"]),
                pow_points,
                (0.0, 1.0),
                |p| {
                    let x = p.p.x.clamp(0.0, 1.0);
                    if x == 0.0 {
                        return 0.0;
                    }
                    let v = x.powf(p.time);
                    // The rounding of x moves x^q by x^q |(x32 / x)^q - 1|
                    // (about q x^q dx / x); f32 powf is good to an ulp or two.
                    v * ((p.time * (r32(x) / x).ln()).exp() - 1.0).abs() + 2.0 * EPS * v
                },
                "analysis: x^q |(f32(x) / x)^q - 1| + 2 ulp",
            )
            .wgsl(
                |p| {
                    let x = p.p.x.clamp(0.0, 1.0);
                    pow_own(r32(x), p.time, x.powf(p.time))
                },
                "WGSL pow (grid's term): |y| ln2 err(log2 x) + (3 + 2 |y log2 x|) ULP",
            ),
        ],
    }
}

fn case10() -> Entry {
    let vs = [
        [0.0, 0.0, 0.0],
        [1e-23, 0.0, 0.0],
        [1e20, 0.0, 0.0],
        [-1e20, 1e20, 0.0],
        [3e38, -3e38, 3e38],
        [1e-38, 0.0, 0.0],
        [1.2e-38, 0.0, 0.0],
        [1e-30, 2e-30, -2e-30],
        [1e-23, 1.0, 0.0],
    ];
    Entry {
        case: 10,
        what: "normalize of 0, tiny and huge vectors",
        probes: vec![
            probe(
                "normalize(P)",
                Shader::Exprs(&["normalize(P)"]),
                vs.iter().map(|v| at(v[0], v[1], v[2])).collect(),
                (-1.0, 1.0),
                |p| 2.0 * dir_err(p.p) + 4.0 * EPS,
                "analysis: 2 * direction rounding + 4 eps",
            )
            .wgsl(|_| 16.0 * U, "WGSL normalize 16 u (grid's term)")
            .want(|p, v| {
                // The language: below 2^-126 in every component is zero,
                // and zero normalizes to zero.
                let u = unit_or(p.p, zero());
                close(v, &arr(u), 1e-15)
            }),
        ],
    }
}

fn case11() -> Entry {
    let is = [v3(0.6, -0.8, 0.0), v3(0.0, -1.0, 0.0), v3(0.48, -0.6, 0.64)];
    let ns = [v3(0.0, 0.5, 0.0), v3(0.0, 2.0, 0.0), v3(0.3, 0.4, 0.0), v3(1.2, 1.6, 0.0), v3(0.0, 0.0, -2.0)];
    let points = grid(&is, &ns, |i, n| Pt { i, n, ..Pt::default() });
    Entry {
        case: 11,
        what: "reflect with normals of length 0.5 and 2",
        probes: vec![
            probe(
                "reflect(I, N) (normalizes N)",
                Shader::Exprs(&["reflect(I, N)"]),
                points.clone(),
                (-1.0, 1.0),
                |p| {
                    let di: f64 = arr(p.i).iter().map(|x| d32(*x)).sum();
                    di + 4.0 * p.i.length() * dir_err(p.n) + 8.0 * EPS
                },
                "analysis: rounding of I + 4 |I| * rounding of N's direction + 8 eps",
            )
            .wgsl(|p| 48.0 * U * p.i.max_abs_component(), "WGSL reflect 48 u |I| (grid's term)")
            .want(|p, v| {
                let n = p.n / p.n.length();
                close(v, &arr(p.i - n * (2.0 * n.dot(p.i))), 1e-15)
            }),
            // What reflect would do with WGSL's formula (it assumes a unit
            // normal): the component along N is scaled by 1 - 2 |N|^2.
            probe(
                "I - 2 dot(N, I) N (WGSL's reflect)",
                Shader::Exprs(&["I - 2.0 * dot(N, I) * N"]),
                points,
                (-9.0, 9.0),
                |p| {
                    let (li, ln) = (p.i.length(), p.n.length());
                    let di: f64 = arr(p.i).iter().map(|x| d32(*x)).sum();
                    let dn: f64 = arr(p.n).iter().map(|x| d32(*x)).sum();
                    (1.0 + 2.0 * ln * ln) * di + 4.0 * ln * li * dn + 8.0 * EPS * (1.0 + 2.0 * ln * ln) * li
                },
                "analysis: first-order error of the formula",
            )
            .wgsl(|_| 0.0, "none: +, *, correctly rounded in WGSL")
            .want(|p, v| close(v, &arr(p.i - p.n * (2.0 * p.n.dot(p.i))), 1e-15)),
        ],
    }
}

/// The frame (T, B, N) from FRAME: orthonormal, B = +-cross(N, T), N the
/// given normal normalized (or (0, 0, 1)).
fn frame_want(p: &Pt, v: &[f64]) -> Result<(), String> {
    let t = v3(v[0], v[1], v[2]);
    let b = v3(v[3], v[4], v[5]);
    let n = v3(v[6], v[7], v[8]);
    let want_n = unit_or(p.n, v3(0.0, 0.0, 1.0));
    let tol = 1e-12;
    let unit = |x: V3<f64>| (x.length() - 1.0).abs() <= tol;
    let ortho = t.dot(b).abs() <= tol && t.dot(n).abs() <= tol && b.dot(n).abs() <= tol;
    let handed = (t.cross(b) - n).max_abs_component() <= tol || (t.cross(b) + n).max_abs_component() <= tol;
    let n_ok = (n - want_n).max_abs_component() <= tol;
    if unit(t) && unit(b) && unit(n) && ortho && handed && n_ok {
        Ok(())
    } else {
        Err(format!("not an orthonormal frame around {want_n:?}: T {t:?}, B {b:?}, N {n:?}"))
    }
}

/// Sine of the angle between T and the normalized N (NaN for a degenerate
/// or non-finite T).
fn tangent_sin(p: &Pt) -> f64 {
    let n = unit_or(p.n, v3(0.0, 0.0, 1.0));
    if !(p.t.max_abs_component() >= TINY) || !p.t.is_finite() {
        return f64::NAN;
    }
    let t = p.t / p.t.length();
    (t - n * n.dot(t)).length()
}

/// The frame moves with the rounding of N (Duff's basis and the
/// projection are smooth in n, slope below 2: 4 * direction rounding) and,
/// when T is used (Gram-Schmidt), with the rounding of T and the
/// cancellation in T - N (N.T), both amplified by 1 / sin(T, N); 8 eps of
/// arithmetic (the kernel's own orthonormality bound). Within 1e-4 of the
/// parallel threshold the two precisions may take different branches, and
/// only the range bounds the difference.
fn frame_err(p: &Pt) -> f64 {
    let s = tangent_sin(p);
    let base = 8.0 * EPS + 4.0 * dir_err(p.n);
    if s.is_nan() || s < TANGENT_PARALLEL_SIN - 1e-4 {
        return base;
    }
    if (s - TANGENT_PARALLEL_SIN).abs() <= 1e-4 {
        return 2.0;
    }
    base + (2.0 * dir_err(p.t) + 4.0 * EPS + 4.0 * dir_err(p.n)) / s
}

fn case12() -> Entry {
    let normals = [
        v3(0.0, 0.0, 1.0),
        v3(0.0, 0.0, -1.0),
        v3(0.0, 0.0, -1.0 + EPS),
        v3(1.0, 0.0, 0.0),
        v3(1e-4, -1e-4, -1.0),
        v3(0.0, 0.0, -0.0),
    ];
    let mut points = Vec::new();
    for &n in &normals {
        // T degenerate: the frame comes from N alone (Duff et al.).
        points.push(Pt { n, ng: n, t: zero(), b: zero(), ..Pt::default() });
        // A valid tangent perpendicular to N.
        let t = if n.x.abs() > 0.5 { v3(0.0, 1.0, 0.0) } else { v3(1.0, 0.0, 0.0) };
        points.push(Pt { n, ng: n, t, b: n.cross(t), ..Pt::default() });
    }
    Entry {
        case: 12,
        what: "orthonormal basis for n = (0,0,+-1), (0,0,-1+2^-23), (1,0,0)",
        probes: vec![
            probe(
                "tangent_space(x, y, z axes): the frame's T, B, N",
                Shader::Exprs(FRAME),
                points,
                (-1.0, 1.0),
                frame_err,
                "analysis: 8 eps (kernel) + N rounding",
            )
            .wgsl(frame_wgsl, "frame 32 u (grid's term), / sin(T, N) for Gram-Schmidt")
            .want(frame_want),
        ],
    }
}

/// `bump(noise(4 P), 1)` with the frame from N (dPdu x dPdv degenerate):
/// the slope along u is (noise(4 (P + h dPdu)) - noise(4 P)) / h with
/// h = max(1e-4, min(1, 2^-16 max|P_i| / |dPdu|)) (no uv footprint;
/// shade_ir::deriv). Each noise value moves by L * 4 * (rounding
/// of its input) + NOISE_ARITH, the difference is divided by h, and the
/// normal normalize(N - s_u T - s_v B) moves by at most the change of the
/// slopes (plus the frame's own error).
fn bump_err(p: &Pt) -> f64 {
    let pm = arr(p.p).iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let slope = |d: V3<f64>| {
        let h = (pm * shade_ir::deriv::BUMP_STEP_REL / d.length().max(1e-30)).min(1.0).max(1e-4);
        let a = arr(p.p);
        let shifted: f64 =
            (0..3).map(|k| d32(a[k]) + ulp32(a[k] + h * arr(d)[k]) / 2.0 + ulp32(h * arr(d)[k]) / 2.0).sum();
        let base: f64 = a.iter().map(|x| d32(*x)).sum();
        let df = NOISE_L * 4.0 * base + NOISE_ARITH;
        let dg = NOISE_L * 4.0 * shifted + NOISE_ARITH;
        (df + dg + EPS) / h + 4.0 * NOISE_L * d.length() * d32(h) / h
    };
    (slope(p.dpdu) + slope(p.dpdv) + frame_err(p)).min(2.0)
}

fn case13() -> Entry {
    let n = v3(0.6, 0.0, 0.8);
    let perp = v3(0.8, 0.0, -0.6);
    let flat = Pt { n, ng: n, ..at(0.3, 0.2, 0.1) };
    let nan = V3::splat(f64::NAN);
    let points = vec![
        // Zero-area UV triangle: no tangents at all.
        Pt { t: zero(), b: zero(), dpdu: zero(), dpdv: zero(), ..flat },
        // ... or the renderer's 0/0 and x/0 for them.
        Pt { t: nan, b: nan, dpdu: nan, dpdv: nan, ..flat },
        Pt { t: v3(f64::INFINITY, 0.0, 0.0), b: zero(), ..flat },
        // T parallel to N, or nearly: sin 5e-4 (frame from N) and 2e-3
        // (Gram-Schmidt, amplified by 1 / sin).
        Pt { t: n, b: zero(), ..flat },
        Pt { t: n * -3.0, b: v3(0.0, 1.0, 0.0), ..flat },
        Pt { t: n + perp * 5e-4, b: v3(0.0, 1.0, 0.0), ..flat },
        Pt { t: n + perp * 2e-3, b: v3(0.0, 1.0, 0.0), ..flat },
        // Zero-area triangle: no normal (falls back to (0, 0, 1)).
        Pt {
            n: zero(),
            ng: zero(),
            t: v3(1.0, 0.0, 0.0),
            b: v3(0.0, 1.0, 0.0),
            dpdu: v3(1.0, 0.0, 0.0),
            dpdv: v3(2.0, 0.0, 0.0),
            ..flat
        },
        Pt { n: zero(), ng: zero(), t: zero(), b: zero(), dpdu: zero(), dpdv: zero(), ..flat },
        Pt { n: v3(1e-40, 0.0, 0.0), ng: zero(), t: v3(0.0, 1.0, 0.0), ..flat },
    ];
    Entry {
        case: 13,
        what: "degenerate tangent frames (zero-area UV triangle, zero-area triangle)",
        probes: vec![
            probe(
                "tangent_space(axes): the frame's T, B, N",
                Shader::Exprs(FRAME),
                points.clone(),
                (-1.0, 1.0),
                frame_err,
                "analysis: as case 12, / sin(T, N) for Gram-Schmidt",
            )
            .wgsl(frame_wgsl, "frame 32 u (grid's term), / sin(T, N) for Gram-Schmidt")
            .want(frame_want),
            probe(
                "tangent_space(normalize(vec3(0.5, -0.25, 1)))",
                Shader::Exprs(&["tangent_space(normalize(vec3(0.5, -0.25, 1.0)))"]),
                points.clone(),
                (-1.0, 1.0),
                |p| 2.0 * frame_err(p) + 4.0 * EPS,
                "analysis: frame error * |n| + 4 eps",
            )
            .wgsl(|p| 2.0 * frame_wgsl(p) + 16.0 * U, "2 * frame term + WGSL normalize 16 u")
            .want(|_, v| {
                let l = v3(v[0], v[1], v[2]).length();
                if (l - 1.0).abs() <= 1e-12 { Ok(()) } else { Err(format!("|n| = {l}")) }
            }),
            // No tangents: the height has no slope along u or v, and the
            // normal is N exactly.
            probe(
                "bump(noise(P * 4), 1), dPdu = dPdv = 0",
                Shader::Exprs(&["bump(noise(P * 4.0), 1.0)"]),
                points.iter().copied().filter(|p| p.dpdu == zero() && p.dpdv == zero()).collect(),
                (-1.0, 1.0),
                |p| 2.0 * frame_err(p) + 4.0 * EPS,
                "analysis: as the frame",
            )
            .wgsl(|p| 64.0 * U + frame_wgsl(p), "bump 64 u (grid's term) + frame term")
            .want(|p, v| close(v, &arr(unit_or(p.n, v3(0.0, 0.0, 1.0))), 1e-12)),
            // dPdu parallel to dPdv (a zero-area triangle): the frame comes
            // from N, but the height still has a slope along u, a forward
            // difference over h = 1e-4.
            probe(
                "bump(noise(P * 4), 1), dPdu parallel to dPdv",
                Shader::Exprs(&["bump(noise(P * 4.0), 1.0)"]),
                vec![
                    Pt { dpdu: v3(1.0, 0.0, 0.0), dpdv: v3(2.0, 0.0, 0.0), ..flat },
                    Pt { n: zero(), ng: zero(), dpdu: v3(1.0, 0.0, 0.0), dpdv: v3(2.0, 0.0, 0.0), ..flat },
                    Pt { dpdu: v3(0.0, 1.0, 0.0), dpdv: v3(0.0, -1.0, 0.0), ..flat },
                ],
                (-1.0, 1.0),
                bump_err,
                "analysis: noise error / h (h = 1e-4) per slope",
            )
            .wgsl(|p| 64.0 * U + frame_wgsl(p), "bump 64 u (grid's term) + frame term")
            .want(|_, v| {
                let l = v3(v[0], v[1], v[2]).length();
                if (l - 1.0).abs() <= 1e-12 { Ok(()) } else { Err(format!("|n| = {l}")) }
            }),
        ],
    }
}

/// The analytic projection of case 14's projector (origin, looking along
/// -z, up +y): w = -P.z; visible when w > 1e-8, then
/// u = 1/2 + x / (2 w tan(fov/2)), v likewise, clamped to +-2^20.
fn projection(p: V3<f64>) -> [f64; 3] {
    let w = -p.z;
    if !(w > W_EPS) {
        return [0.0; 3];
    }
    let k = 2.0 * w * (PROJ_FOV / 2.0).tan();
    let lim = PROJECT_LIMIT;
    let c = |x: f64| (0.5 + x / k).clamp(-lim, lim);
    [c(p.x), c(p.y), 1.0]
}

fn case14() -> Entry {
    let pts = [
        [0.125, 0.25, -1.0],
        [0.125, -0.25, -1e-30],
        [0.125, 0.25, 0.0],
        [0.125, 0.25, -0.0],
        [0.125, 0.25, 1.0],
        [0.0, 0.0, 0.0],
        [0.125, 0.25, -9.5367431640625e-7],
        [0.125, 0.25, -1e-7],
        [0.3, -0.7, -1e-8],
        [1e30, 0.0, -1.0],
        [0.1, 0.2, -3.0],
    ];
    let origin = Projector { pos: [0.0; 3], target: [0.0, 0.0, -1.0], up: [0.0, 1.0, 0.0], fov: PROJ_FOV, aspect: 1.0 };
    let off = Projector { pos: [0.3, 1.7, -2.9], target: [0.0; 3], up: [0.0, 1.0, 0.0], fov: PROJ_FOV, aspect: 1.0 };
    let f = v3(-0.3, -1.7, 2.9) / v3(-0.3, -1.7, 2.9).length();
    let centre = v3(0.3, 1.7, -2.9);
    Entry {
        case: 14,
        what: "projector w = 1, 1e-30, 0, -1 and at its centre",
        probes: vec![
            probe(
                "project(P, \"p\"), projector at the origin looking along -z",
                Shader::Exprs(&["project(P, \"p\")"]),
                pts.iter().map(|p| at(p[0], p[1], p[2])).collect(),
                (-PROJECT_LIMIT, PROJECT_LIMIT),
                |p| {
                    let w = -p.p.z;
                    if !(w > W_EPS) {
                        return 0.0;
                    }
                    // Relative: the matrix (tan, 1/tan) and the division
                    // carry 16 eps; the rounding of P moves x / w. Where the
                    // unclamped value is past +-2^20 by more than that, both
                    // precisions return exactly +-2^20.
                    let k = 2.0 * w * (PROJ_FOV / 2.0).tan();
                    let comp = |x: f64| {
                        let u = 0.5 + x / k;
                        let b = 16.0 * EPS * (u.abs() + 1.0) + d32(x) / k + d32(p.p.z) * u.abs() / w;
                        if u.abs() - b > PROJECT_LIMIT { 0.0 } else { b }
                    };
                    comp(p.p.x).max(comp(p.p.y))
                },
                "analysis: 16 eps * |(u, v)| + rounding of P / w",
            )
            .wgsl(
                |p| 4.0 * ulp32(projection(p.p)[..2].iter().fold(0.0f64, |m, x| m.max(x.abs()))) + 1e-6,
                "WGSL division: 4 ulp of (u, v) + 1e-6 (grid's term)",
            )
            .projector(origin)
            .want(|p, v| close(v, &projection(p.p), 1e-12)),
            probe(
                "project(P, \"p\") at the projector's centre and on its axis",
                Shader::Exprs(&["project(P, \"p\")"]),
                vec![
                    at(centre.x, centre.y, centre.z),
                    at(centre.x + 0.5 * f.x, centre.y + 0.5 * f.y, centre.z + 0.5 * f.z),
                ],
                (-PROJECT_LIMIT, PROJECT_LIMIT),
                |p| {
                    if p.p == v3(0.3, 1.7, -2.9) {
                        return 0.0;
                    }
                    // On the axis at depth 1/2: (u, v) = (1/2, 1/2) moves by
                    // the rounding of P and of the projector over 2 w tan.
                    let d: f64 = arr(p.p).iter().chain(&[0.3, 1.7, -2.9]).map(|x| d32(*x)).sum();
                    16.0 * EPS * 2.0 + 2.0 * d / (2.0 * 0.5 * (PROJ_FOV / 2.0).tan())
                },
                "exact at the centre (w = 0); analysis on the axis",
            )
            .wgsl(|_| 4.0 * ulp32(1.0) + 1e-6, "WGSL division: 4 ulp of (u, v) + 1e-6 (grid's term)")
            .projector(off)
            .want(|p, v| {
                if p.p == v3(0.3, 1.7, -2.9) { close(v, &[0.0; 3], 0.0) } else { close(v, &[0.5, 0.5, 1.0], 1e-12) }
            }),
        ],
    }
}

fn case15() -> Entry {
    let ns = [v3(0.6, 0.0, 0.8), v3(0.0, 0.0, -1.0), zero()];
    let texels = [zero(), v3(-0.0, 0.0, -0.0), v3(1e-40, 0.0, 0.0), v3(1e-39, -1e-39, 0.0)];
    let points = grid(&ns, &texels, |n, p| Pt { n, ng: n, t: v3(0.8, 0.0, -0.6), p, po: p, ..Pt::default() });
    let uvs = [[0.125, 0.375], [0.3, 0.7], [0.123, 0.456], [1e6 + 0.3, -0.2]];
    let n = v3(0.6, 0.0, 0.8);
    let tex_points: Vec<Pt> = uvs
        .iter()
        .map(|uv| Pt { n, ng: n, t: v3(0.8, 0.0, -0.6), uv: V2::new(uv[0], uv[1]), ..Pt::default() })
        .collect();
    let same_n = |p: &Pt, v: &[f64]| {
        let n = arr(unit_or(p.n, v3(0.0, 0.0, 1.0)));
        let want: Vec<f64> = (0..v.len() / 3).flat_map(|_| n).collect();
        close(v, &want, 1e-15)
    };
    Entry {
        case: 15,
        what: "a normal-map texel that decodes to the zero vector",
        probes: vec![
            probe(
                "tangent_space, object_space of vec3(0) and of P = 0, -0, subnormal",
                Shader::Exprs(&["tangent_space(vec3(0.0))", "object_space(vec3(0.0))", "tangent_space(P)", "object_space(P)"]),
                points,
                (-1.0, 1.0),
                |p| 4.0 * dir_err(p.n) + 8.0 * EPS,
                "analysis: N rounding + 8 eps",
            )
.wgsl(|_| 32.0 * U, "frame 32 u (grid's term)")
            .want(same_n),
            probe(
                "tangent_space, object_space of sample_normal of a 0.5-grey HDR map",
                Shader::File(
                    "zero_normal.shade",
                    "surface ts(texture t = \"half.hdr\") { return emission(color(tangent_space(sample_normal(t, uv)))); }\n\
                     surface os(texture t = \"half.hdr\") { return emission(color(object_space(sample_normal(t, uv)))); }",
                ),
                tex_points,
                (-1.0, 1.0),
                |p| 4.0 * dir_err(p.n) + 8.0 * EPS,
                "analysis: N rounding + 8 eps",
            )
.wgsl(|_| 32.0 * U, "frame 32 u (grid's term)")
            .want(same_n),
        ],
    }
}

fn case16() -> Entry {
    let vs = [
        [1e-40, 0.0, 0.0],
        [1e-40, -1e-40, 1e-40],
        [-1e-40, 0.0, 0.0],
        [1.401298464324817e-45, 0.0, 0.0],
        [1e-40, 1e-40, 1.0],
    ];
    Entry {
        case: 16,
        what: "subnormal inputs (1e-40) to sin, normalize, pow",
        probes: vec![
            probe(
                "sin(x), normalize(P), pow(x, 2), pow(x, 0.5), pow(0.5, x)",
                Shader::Exprs(&["sin(P.x)", "normalize(P)", "pow(P.x, 2.0)", "pow(P.x, 0.5)", "pow(0.5, P.x)"]),
                vs.iter().map(|v| at(v[0], v[1], v[2])).collect(),
                (-1.0, 1.0),
                |p| {
                    // Every value is within [-1, 1] and the f32 functions are
                    // good to 2 ulp there; the inputs move by at most 2^-150,
                    // times the largest slope (0.5 / sqrt(x), of sqrt).
                    let x = p.p.x.abs().max(f64::MIN_POSITIVE);
                    4.0 * EPS + d32(p.p.x) * (1.0 + 0.5 / x.sqrt())
                },
                "analysis: 2 ulp + input rounding * slope",
            )
            .wgsl(|_| 2f64.powi(-11) + 16.0 * U + 4.0 * EPS, "WGSL sin 2^-11, normalize 16 u, pow 3 ULP of 1")
            .want(|p, v| {
                let x = p.p.x;
                let n = arr(unit_or(p.p, zero()));
                let pow = |a: f64, b: f64| if a < 0.0 { 0.0 } else { a.powf(b) };
                let want = [x.sin(), n[0], n[1], n[2], pow(x, 2.0), pow(x, 0.5), 0.5f64.powf(x)];
                close(v, &want, 1e-15)
            }),
        ],
    }
}

// ---------------------------------------------------------------------------
// Fixtures: textures and .shade files in a temporary directory.

/// The textures the cases read, in a temporary directory of their own
/// (removed on drop).
pub struct Fixtures {
    pub dir: PathBuf,
}

impl Drop for Fixtures {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Writes the textures: a 4 x 4 8-bit sRGB image with full-range jumps
/// (case 6), a smooth 1024 x 1024 one (case 7, its neighbouring texels
/// checked to differ by at most [`BIG_STEP`]) and a 0.5-grey HDR normal map
/// (case 15).
pub fn fixtures() -> Result<Fixtures, String> {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let k = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("shade-conform-extreme-{}-{k}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let fx = Fixtures { dir };
    let dir = &fx.dir;
    let io = |name: &str, e: &dyn std::fmt::Display| format!("{name}: {e}");
    // 4 x 4, 8-bit sRGB, with full-range jumps between neighbours (0 and 1
    // next to each other, across the wrap too).
    let bytes = [0u8, 255, 64, 200];
    image::RgbImage::from_fn(4, 4, |i, j| {
        let a = bytes[i as usize];
        let b = bytes[(i as usize + j as usize) % 4];
        image::Rgb([a, b, 255 - a])
    })
    .save(dir.join("tex4.png"))
    .map_err(|e| io("tex4.png", &e))?;
    // 1024 x 1024, smooth (period 256 in both axes, so smooth across the
    // wrap): neighbouring texels differ by at most BIG_STEP once decoded.
    let wave = |i: u32, a: f64, phase: f64| (128.0 + a * (TAU * i as f64 / 256.0 + phase).sin()).round() as u8;
    image::RgbImage::from_fn(BIG, BIG, |i, j| {
        image::Rgb([wave(i, 100.0, 0.0), wave(j, 100.0, 1.0), wave(i + j, 50.0, 2.0)])
    })
    .save(dir.join("tex1024.png"))
    .map_err(|e| io("tex1024.png", &e))?;
    let big = Texture::load(dir.join("tex1024.png"), ColorSpace::Srgb).map_err(|e| io("tex1024.png", &e))?;
    let lvl = big.level(0);
    let mut step: f64 = 0.0;
    for j in 0..lvl.height {
        for i in 0..lvl.width {
            let a = lvl.texel(i, j);
            for b in [lvl.texel((i + 1) % lvl.width, j), lvl.texel(i, (j + 1) % lvl.height)] {
                for c in 0..3 {
                    step = step.max((a[c] - b[c]).abs() as f64);
                }
            }
        }
    }
    if step > BIG_STEP {
        return Err(format!("texel step {step} above {BIG_STEP}"));
    }
    // A normal map of 0.5 grey in floats (Radiance HDR stores 0.5 exactly):
    // every texel decodes to 2 * 0.5 - 1 = 0.
    image::Rgb32FImage::from_pixel(4, 4, image::Rgb([0.5, 0.5, 0.5]))
        .save(dir.join("half.hdr"))
        .map_err(|e| io("half.hdr", &e))?;
    Ok(fx)
}

// ---------------------------------------------------------------------------
// A sub-case as a probe of the crate.

/// The program of a shader and the number of components compared per
/// surface (the width of each expression's type; 3 for a file's
/// surfaces, which return materials).
pub fn program(shader: &Shader, dir: &Path) -> Result<(Program, Vec<usize>), String> {
    match shader {
        Shader::Exprs(exprs) => {
            let mut text = String::new();
            let mut widths = Vec::new();
            for (k, e) in exprs.iter().enumerate() {
                let checked = shade_check::check_expression(e, &[], &mut NoImports);
                let tree = checked.program.surfaces.first().filter(|_| !checked.has_errors()).ok_or_else(|| {
                    let msgs: Vec<String> = checked.diagnostics.iter().map(|d| d.message.clone()).collect();
                    format!("{e}: {}", msgs.join("; "))
                })?;
                let ty = tree.ty(tree.root);
                match wrap(e, ty).as_slice() {
                    [(body, width, 0)] => {
                        text.push_str(&format!("surface e{k}() {{\n    {body}\n}}\n"));
                        widths.push(*width);
                    }
                    _ => return Err(format!("{e}: a result of type {} is not compared", ty.name())),
                }
            }
            Ok((crate::check_text("expressions.shade", &text)?, widths))
        }
        Shader::File(name, text) => {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
            let checked = shade_check::check_source(name, &path, text.to_string(), &mut NoImports);
            if checked.has_errors() {
                let msgs: Vec<String> = checked.diagnostics.iter().map(|d| d.message.clone()).collect();
                return Err(format!("{name}: {}", msgs.join("; ")));
            }
            let n = checked.program.surfaces.len();
            Ok((checked.program, vec![3; n]))
        }
    }
}

/// The probe of a sub-case (its textures loaded through `cache`), and the
/// widths of its surfaces.
pub fn to_probe(sub: &SubCase, dir: &Path, cache: &mut TextureCache) -> Result<(Probe, Vec<usize>), String> {
    let (program, widths) = program(&sub.shader, dir)?;
    let v = |a: [f64; 3]| V3::new(a[0], a[1], a[2]);
    let mut envs = Vec::new();
    for tree in &program.surfaces {
        let textures = cache
            .load_for(tree, &default_paths(tree))
            .map_err(|e| format!("{}: {}", sub.what, e.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")))?;
        let projectors = match sub.projector {
            Some(p) => vec![projector_matrix(v(p.pos), v(p.target), v(p.up), p.fov, p.aspect); tree.projectors.len()],
            None if tree.projectors.is_empty() => Vec::new(),
            None => return Err(format!("{}: a projector without placement", sub.what)),
        };
        envs.push(SurfaceEnv { params: tree.params.iter().map(|p| p.default).collect(), textures, projectors });
    }
    let lighting = Lighting {
        lights: sub.lights.iter().map(|(p, c)| Light { position: v(*p), color: v(*c) }).collect(),
        ambient: V3::splat(0.0),
    };
    Ok((Probe { label: sub.what.to_string(), program, envs, lighting, points: sub.points.clone() }, widths))
}

/// The values of one run (`[surface][point]`), concatenated per point over
/// the compared components.
fn concat(values: &[Vec<[f64; 3]>], widths: &[usize], n: usize) -> Vec<Vec<f64>> {
    (0..n).map(|i| values.iter().zip(widths).flat_map(|(v, w)| v[i][..*w].to_vec()).collect()).collect()
}

pub fn describe(p: &Pt) -> String {
    format!(
        "P {:?} N {:?} T {:?} B {:?} I {:?} uv {:?} time {} dPdx {:?} duvdx {:?} dPdu {:?} dPdv {:?}",
        arr(p.p),
        arr(p.n),
        arr(p.t),
        arr(p.b),
        arr(p.i),
        [p.uv.x, p.uv.y],
        p.time,
        arr(p.dpdx),
        [p.duvdx.x, p.duvdx.y],
        arr(p.dpdu),
        arr(p.dpdv)
    )
}

/// The measurements of one run (f32 or a runner) of a sub-case.
#[derive(Clone, Debug)]
pub struct Stats {
    /// The largest |value - f64|.
    pub max_diff: f64,
    /// The bound at the point of the largest difference.
    pub bound_there: f64,
    /// The smallest and largest bound over the points.
    pub bounds: (f64, f64),
    /// The largest difference / bound over all points (0/0 = 0).
    pub worst_ratio: f64,
    /// Components that are NaN or Inf.
    pub nonfinite: usize,
    /// Every violation, with the point.
    pub failures: Vec<String>,
}

/// One line of the tables: a sub-case.
#[derive(Clone, Debug)]
pub struct Row {
    pub case: u32,
    pub what: String,
    pub points: usize,
    pub from: &'static str,
    /// The interpreter in f32 against f64 (and the f64 value against what
    /// the language documents: its failures are here too).
    pub f32: Stats,
    /// The runner against f64, if one ran.
    pub gpu: Option<Stats>,
    /// Where the WGSL term of the runner's bound comes from.
    pub wgsl_from: &'static str,
}

/// Checks one run's values `got` against `v64`; `bound` per point.
fn measure(
    entry: &Entry,
    sub: &SubCase,
    who: &str,
    v64: &[Vec<f64>],
    got: &[Vec<f64>],
    flags: Option<&[Vec<bool>]>,
    bound: &dyn Fn(&Pt) -> f64,
) -> Stats {
    let mut st = Stats {
        max_diff: 0.0,
        bound_there: bound(&sub.points[0]),
        bounds: (f64::INFINITY, 0.0),
        worst_ratio: 0.0,
        nonfinite: 0,
        failures: Vec::new(),
    };
    let (lo, hi) = sub.range;
    for (k, pt) in sub.points.iter().enumerate() {
        let b = bound(pt);
        st.bounds = (st.bounds.0.min(b), st.bounds.1.max(b));
        let mut fail = |what: String| {
            st.failures.push(format!(
                "case {} ({}; {}): {who}: {what}\n    at {}",
                entry.case,
                entry.what,
                sub.what,
                describe(pt)
            ))
        };
        if !(b >= 0.0) {
            fail(format!("bad bound {b}"));
        }
        if v64[k].len() != got[k].len() {
            fail(format!("{} components, f64 has {}", got[k].len(), v64[k].len()));
            continue;
        }
        for (c, (&a, &g)) in v64[k].iter().zip(&got[k]).enumerate() {
            let flagged = flags.is_some_and(|f| f[k][c]);
            if !a.is_finite() || !g.is_finite() || flagged {
                st.nonfinite += usize::from(!g.is_finite() || flagged);
                fail(format!("component {c} not finite: f64 {a}, {who} {g} (flagged {flagged})"));
                continue;
            }
            for (name, x) in [("f64", a), (who, g)] {
                if x < lo || x > hi {
                    fail(format!("component {c}: {name} value {x:e} outside [{lo}, {hi}]"));
                }
            }
            let d = (a - g).abs();
            if d > b {
                fail(format!("component {c}: |{who} - f64| = {d:e} above the bound {b:e} (f64 {a:e}, {who} {g:e})"));
            }
            if d > st.max_diff {
                st.max_diff = d;
                st.bound_there = b;
            }
            let ratio = if d == 0.0 { 0.0 } else { d / b };
            st.worst_ratio = st.worst_ratio.max(ratio);
        }
    }
    st
}

/// Runs one sub-case: the interpreter in f64 and f32 and, given one, the
/// runner.
pub fn run_sub(
    entry: &Entry,
    sub: &SubCase,
    fx: &Fixtures,
    cache: &mut TextureCache,
    runner: Option<&mut dyn Runner>,
) -> Result<Row, String> {
    let (probe, widths) = to_probe(sub, &fx.dir, cache)?;
    let wgsl = match (&runner, sub.wgsl) {
        (Some(_), None) => return Err(format!("case {} ({}): no WGSL term for a runner", entry.case, sub.what)),
        (_, w) => w,
    };
    let res = run_probe(&probe, runner)?;
    let n = sub.points.len();
    let v64 = concat(&res.f64, &widths, n);
    let v32 = concat(&res.f32, &widths, n);
    let mut f32 = measure(entry, sub, "f32", &v64, &v32, None, &sub.bound);
    if let Some(want) = sub.want {
        for (k, pt) in sub.points.iter().enumerate() {
            if let Err(e) = want(pt, &v64[k]) {
                f32.failures.push(format!(
                    "case {} ({}; {}): f64 value: {e}\n    at {}",
                    entry.case,
                    entry.what,
                    sub.what,
                    describe(pt)
                ));
            }
        }
    }
    let gpu = match (&res.gpu, &res.gpu_flags, wgsl) {
        (Some(g), Some(f), Some((term, _))) => {
            let vg = concat(g, &widths, n);
            let flags: Vec<Vec<bool>> = (0..n)
                .map(|i| f.iter().zip(&widths).flat_map(|(s, w)| (0..*w).map(move |c| s[i] & (1 << c) != 0)).collect())
                .collect();
            let bound = |p: &Pt| (sub.bound)(p) + term(p);
            Some(measure(entry, sub, "gpu", &v64, &vg, Some(&flags), &bound))
        }
        _ => None,
    };
    Ok(Row {
        case: entry.case,
        what: sub.what.to_string(),
        points: n,
        from: sub.from,
        f32,
        gpu,
        wgsl_from: wgsl.map_or("", |w| w.1),
    })
}

/// Runs every sub-case of every entry (the interpreter, and the runner if
/// given); one row per sub-case.
pub fn run(mut runner: Option<&mut dyn Runner>) -> Result<Vec<Row>, String> {
    let fx = fixtures()?;
    let mut cache = TextureCache::new();
    let mut rows = Vec::new();
    for entry in &entries() {
        for sub in &entry.probes {
            let row = match runner.as_mut() {
                Some(r) => run_sub(entry, sub, &fx, &mut cache, Some(&mut **r))?,
                None => run_sub(entry, sub, &fx, &mut cache, None)?,
            };
            rows.push(row);
        }
    }
    Ok(rows)
}

/// The value of `expr` (its first component) at P = `p` in f64 and in f32.
pub fn eval_at(expr: &'static str, p: [f64; 3]) -> Result<(f64, f64), String> {
    let exprs: &'static [&'static str] = Box::leak(Box::new([expr]));
    let sub = probe(expr, Shader::Exprs(exprs), vec![at(p[0], p[1], p[2])], (0.0, 0.0), |_| 0.0, "");
    let (probe, _) = to_probe(&sub, Path::new("."), &mut TextureCache::new())?;
    let res = run_probe(&probe, None)?;
    Ok((res.f64[0][0][0], res.f32[0][0][0]))
}

/// A Markdown table of the interpreter's rows (docs/accuracy.md); `|`
/// inside a cell is escaped.
pub fn table(rows: &[Row]) -> String {
    let mut s = String::from(
        "| case | sub-case | points | max \\|f32 - f64\\| | bound there | bounds over the points | worst diff / bound | bound from |\n",
    );
    s.push_str("|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {:.2e} | {:.2e} | {:.1e} .. {:.1e} | {:.3} | {} |\n",
            r.case,
            md(&r.what),
            r.points,
            r.f32.max_diff,
            r.f32.bound_there,
            r.f32.bounds.0,
            r.f32.bounds.1,
            r.f32.worst_ratio,
            md(r.from)
        ));
    }
    s
}

/// A Markdown table of the runner's rows, titled `who`.
pub fn gpu_table(rows: &[Row], who: &str) -> String {
    let mut s = format!(
        "| case | sub-case | points | max \\|{who} - f64\\| | bound there | worst diff / bound | NaN/Inf | WGSL term of the bound |\n"
    );
    s.push_str("|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let Some(g) = &r.gpu else { continue };
        s.push_str(&format!(
            "| {} | {} | {} | {:.2e} | {:.2e} | {:.3} | {} | {} |\n",
            r.case,
            md(&r.what),
            r.points,
            g.max_diff,
            g.bound_there,
            g.worst_ratio,
            g.nonfinite,
            md(r.wgsl_from)
        ));
    }
    s
}

fn md(s: &str) -> String {
    s.replace('|', "\\|")
}
