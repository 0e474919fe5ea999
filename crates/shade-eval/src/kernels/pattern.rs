//! Scalar helpers and antialiased procedural patterns: `smoothstep`,
//! `step`, `mix`, floored modulo, box-filtered checkerboards (2-D and
//! solid 3-D), bricks with mortar, and RenderMan's Catmull-Rom `spline`.
//!
//! # Conventions
//! * Filter widths are the full widths of a box filter in pattern units
//!   (for a pattern in `s`, e.g. `abs(ds/dx) + abs(ds/dy)`); their sign is
//!   ignored. A width below [`FILTER_WIDTH_MIN`] (0 included, NaN too)
//!   turns the filter off and gives the exact unfiltered value.
//! * Every coordinate is reduced modulo the pattern's period *in float*
//!   first (`x - p * floor(x / p)`, exact for the power-of-two periods
//!   used here), never through an integer conversion, so the filtered
//!   formulas see small arguments and do not cancel far from the origin.
//!   Far out the only error left is the input's own rounding (an f32 `s`
//!   near 1e6 is a multiple of 1/16).
//! * Small filter widths use the exact ramp form of the box integral
//!   across the one edge the box can touch (`clamp(2 d / w, -1, 1)`),
//!   which has no cancellation at all; only widths comparable to the
//!   period use the difference-of-integrals form, whose cancellation error
//!   (about `eps / w`) is then harmless.
//! * Results stay in their documented range for any finite input, and on
//!   the CPU NaN inputs give a finite in-range value too (Rust's
//!   `min`/`max` drop NaN). The formulas use no Inf/NaN tricks, so a WGSL
//!   transcription computes the same thing.

// Negated comparisons (`!(x >= y)`) are deliberate: they send NaN down the
// safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::Real;
use super::vec::V3;
use std::ops::{Add, Mul};

/// Filter widths below this (2^-20, about 9.5e-7 pattern units, i.e. a
/// millionth of a checker period) switch filtering off: the unfiltered
/// value is returned exactly. At such widths the box average differs from
/// the point value only within half a width of an edge.
pub const FILTER_WIDTH_MIN: f64 = 9.5367431640625e-7;

/// Widths are capped here before the integral forms (1e30), so an infinite
/// width still gives the mean value and never Inf - Inf.
const FILTER_WIDTH_MAX: f64 = 1e30;

pub use shade_math::scalar::{fmod_floored, mix_raw as mix, smoothstep, step};

/// `x - floor(x)`, kept in [0, 1) (see [`Real::fract`]: a result that
/// rounds up to 1, e.g. for `x = -1e-9`, becomes `1 - eps/2`).
pub fn fract<R: Real>(x: R) -> R {
    x.fract()
}

/// Parity of `floor(x)` as 0 (even) or 1 (odd), computed in float.
/// Floats at or above 2^mantissa are even integers, so huge `x` gives 0.
fn floor_parity<R: Real>(x: R) -> R {
    let f = x.floor();
    let p = f - R::TWO * (f * R::HALF).floor();
    // p is exactly 0 or 1 for finite x; NaN lands on 0.
    if p == R::ONE { R::ONE } else { R::ZERO }
}

/// Box-filtered square wave: the average of `c(x) = +1` where `floor(x)`
/// is even and `-1` where it is odd, over `[p - w/2, p + w/2]`.
///
/// The building block of the checkerboards (Inigo Quilez's
/// "checkerfiltering", made stable):
/// * `w < FILTER_WIDTH_MIN`: the point value `c(p)` exactly.
/// * `w <= 1`: `p` is reduced to `q` in [0, 2); the box touches at most
///   the nearest integer edge `e = floor(q + 1/2)`, and the exact average
///   is `c_right(e) * clamp(2 (q - e) / w, -1, 1)`. Every step is exact
///   except the final division, so there is no cancellation at any `p`.
/// * `w > 1`: Quilez's closed form
///   `2 (|fract((q - w/2)/2) - 1/2| - |fract((q + w/2)/2) - 1/2|) / w`,
///   whose rounding error is below `4 eps` here; it tends to 0 (the mean)
///   as `w` grows.
///
/// Range [-1, 1].
pub fn square_wave_box<R: Real>(p: R, w: R) -> R {
    let w = w.abs();
    if !(w >= R::from_f64(FILTER_WIDTH_MIN)) {
        return R::ONE - R::TWO * floor_parity(p);
    }
    let two = R::TWO;
    let q = (p - two * (p * R::HALF).floor()).clamp(R::ZERO, two);
    let i = if w <= R::ONE {
        let e = (q + R::HALF).floor();
        let d = q - e;
        let c_right = if e == R::ONE { -R::ONE } else { R::ONE };
        c_right * (two * d / w).clamp(-R::ONE, R::ONE)
    } else {
        let w = w.min(R::from_f64(FILTER_WIDTH_MAX));
        let a = (q - w * R::HALF) * R::HALF;
        let b = (q + w * R::HALF) * R::HALF;
        let fa = a - a.floor();
        let fb = b - b.floor();
        two * ((fa - R::HALF).abs() - (fb - R::HALF).abs()) / w
    };
    i.clamp(-R::ONE, R::ONE)
}

/// Box-filtered 2-D checkerboard of unit squares: 1 where
/// `floor(s) + floor(t)` is odd, 0 where it is even, averaged over the box
/// of widths `ws` by `wt` centred on `(s, t)`.
///
/// `0.5 - 0.5 i(s, ws) i(t, wt)` with `i` = [`square_wave_box`]; this is
/// the exact box average because the checker is the product of two square
/// waves. Width 0 gives the exact unfiltered value; huge widths give 0.5.
/// Stable far from the origin (see the module notes): f32 and f64 agree
/// within 1e-6 for the same inputs at `|s|, |t|` up to 1e4 and any width.
///
/// Range [0, 1].
pub fn checker2<R: Real>(s: R, t: R, ws: R, wt: R) -> R {
    let i = square_wave_box(s, ws) * square_wave_box(t, wt);
    (R::HALF - R::HALF * i).clamp(R::ZERO, R::ONE)
}

/// Box-filtered solid (3-D) checkerboard of unit cubes: 1 where
/// `floor(p.x) + floor(p.y) + floor(p.z)` is odd, 0 where even, averaged
/// over the box of per-axis widths `w` centred on `p`:
/// `0.5 - 0.5 i.x i.y i.z` with `i` = [`square_wave_box`] per axis.
///
/// Range [0, 1].
pub fn checker3<R: Real>(p: V3<R>, w: V3<R>) -> R {
    let i = square_wave_box(p.x, w.x) * square_wave_box(p.y, w.y) * square_wave_box(p.z, w.z);
    (R::HALF - R::HALF * i).clamp(R::ZERO, R::ONE)
}

/// Box-filtered pulse train of period 1: the indicator of
/// `dist(x, nearest integer) < h / 2` (pulses of width `h` centred on the
/// integers), averaged over `[x - w/2, x + w/2]`.
///
/// * `h` is clamped to [0, 1]; `h = 0` gives 0 and `h = 1` gives 1.
/// * `w < FILTER_WIDTH_MIN`: the unfiltered indicator.
/// * `w <= min(h, 1 - h)`: the box touches at most one edge, and the exact
///   average is the ramp `clamp(1/2 + (h/2 - d) / w, 0, 1)` with `d` the
///   distance to the nearest integer (no cancellation: near the edge
///   `h/2 - d` is an exact subtraction).
/// * otherwise the difference of the pulse integral
///   `I(z) = floor(z) h + min(fract(z), h)` at the ends of the box
///   (shifted by `h/2`), divided by `w`, after reducing `x` to [0, 1);
///   its rounding error is about `4 eps / min(h, 1 - h)`. It tends to `h`
///   (the duty cycle) as `w` grows.
///
/// Range [0, 1].
pub fn pulse_train_box<R: Real>(x: R, h: R, w: R) -> R {
    let h = h.clamp(R::ZERO, R::ONE);
    if h <= R::ZERO {
        return R::ZERO;
    }
    if h >= R::ONE {
        return R::ONE;
    }
    let w = w.abs();
    let q = (x - x.floor()).clamp(R::ZERO, R::ONE);
    let half_h = h * R::HALF;
    if !(w >= R::from_f64(FILTER_WIDTH_MIN)) {
        let d = (q - (q + R::HALF).floor()).abs();
        return if d < half_h { R::ONE } else { R::ZERO };
    }
    let v = if w <= h.min(R::ONE - h) {
        let d = (q - (q + R::HALF).floor()).abs();
        R::HALF + (half_h - d) / w
    } else {
        let w = w.min(R::from_f64(FILTER_WIDTH_MAX));
        let y = q + half_h;
        let a = y - w * R::HALF;
        let b = y + w * R::HALF;
        let fa = a.floor();
        let fb = b.floor();
        let ia = fa * h + (a - fa).min(h);
        let ib = fb * h + (b - fb).min(h);
        (ib - ia) / w
    };
    v.clamp(R::ZERO, R::ONE)
}

/// Row parity (0 or 1) and the row-shifted `s` of the brick layout.
fn brick_row<R: Real>(s: R, t: R) -> (R, R, R) {
    let row = t.floor();
    let odd = floor_parity(t);
    (row, odd, s - R::HALF * odd)
}

/// Mortar mask of a running-bond brick wall, box-filtered.
///
/// Layout: bricks of 1 x 1 in `(s, t)` units (scale `s` and `t` to get
/// other proportions); row `floor(t)`; odd rows are shifted by +1/2 in `s`
/// (their vertical joints are at `s = k + 1/2`). The mortar is everything
/// within `mortar_width / 2` of a brick edge: horizontal joints around
/// every integer `t`, vertical joints around every integer of the
/// row-shifted `s`.
///
/// Filtering: each joint family is a [`pulse_train_box`], exact along its
/// own axis (`wt` across horizontal joints, `ws` across vertical ones); the
/// two are combined as a union `m_s + m_t - m_s m_t`. The row (hence the
/// joint offset) is taken at the filter centre, so within `wt / 2` of a
/// row edge the vertical-joint part is an approximation. As the widths
/// grow the value tends to the mortar's area fraction `1 - (1 - h)^2`.
///
/// Returns 1 in the mortar, 0 inside a brick; range [0, 1]. Stable for
/// `|s|, |t|` up to 1e6 and beyond (all reductions are in float).
pub fn brick_mortar<R: Real>(s: R, t: R, mortar_width: R, ws: R, wt: R) -> R {
    let (_, _, s_row) = brick_row(s, t);
    let mt = pulse_train_box(t, mortar_width, wt);
    let ms = pulse_train_box(s_row, mortar_width, ws);
    (ms + mt - ms * mt).clamp(R::ZERO, R::ONE)
}

/// Integer coordinates `(column, row)` of the brick containing `(s, t)`,
/// as floats, in the layout of [`brick_mortar`]: `row = floor(t)`,
/// `column = floor(s - 1/2)` in odd rows and `floor(s)` in even ones.
/// Exact for every float input (huge inputs are their own floor).
pub fn brick_id<R: Real>(s: R, t: R) -> (R, R) {
    let (row, _, s_row) = brick_row(s, t);
    (s_row.floor(), row)
}

/// Catmull-Rom weights for the four control points at local parameter
/// `x` in [0, 1]; exact interpolation at both ends (weights 0,1,0,0 and
/// 0,0,1,0), and they sum to 1.
fn catmull_rom_weights<R: Real>(x: R) -> [R; 4] {
    let h = R::HALF;
    let x2 = x * x;
    let w0 = ((-h * x + R::ONE) * x - h) * x;
    let w1 = (R::from_f64(1.5) * x - R::from_f64(2.5)) * x2 + R::ONE;
    let w2 = ((R::from_f64(-1.5) * x + R::TWO) * x + h) * x;
    let w3 = (h * x - h) * x2;
    [w0, w1, w2, w3]
}

fn spline_generic<R, T>(t: R, knots: &[T]) -> T
where
    R: Real,
    T: Copy + Default + Add<Output = T> + Mul<R, Output = T>,
{
    let n = knots.len();
    if n == 0 {
        return T::default();
    }
    let nspans = n.saturating_sub(3).max(1);
    let spans = R::from_f64(nspans as f64);
    // max/min drop NaN, so NaN lands on 0 on the CPU.
    let x = t.max(R::ZERO).min(R::ONE) * spans;
    let seg = x.floor().clamp(R::ZERO, spans - R::ONE);
    let f = (x - seg).clamp(R::ZERO, R::ONE);
    let seg = (seg.to_f64() as usize).min(nspans - 1);
    let k = |i: usize| knots[(seg + i).min(n - 1)];
    let w = catmull_rom_weights(f);
    k(0) * w[0] + k(1) * w[1] + k(2) * w[2] + k(3) * w[3]
}

/// RenderMan's `spline(t, k0, ..., kn-1)` with the Catmull-Rom basis.
///
/// * Needs at least 4 knots; the curve runs through `knots[1]` (at `t = 0`)
///   .. `knots[n-2]` (at `t = 1`), one span per consecutive pair, the
///   first and last knot only steering the tangents.
/// * `t` is clamped to [0, 1] (NaN counts as 0 on the CPU), and the span
///   index is clamped to `[0, n-4]`, so `t = 1` (or `1 + eps`, `Inf`) reads
///   the last span at local parameter 1 and no index is ever out of bounds.
/// * Fewer than 4 knots never panics: missing knots repeat the last one,
///   with a single span (`n = 0` gives 0).
///
/// The result is a weighted sum of at most 4 knots with weights in
/// [-0.0741, 1.0] that sum to 1, so it is finite for finite knots.
pub fn spline<R: Real>(t: R, knots: &[R]) -> R {
    spline_generic(t, knots)
}

/// [`spline`] for colours (or any 3-vectors), componentwise.
pub fn spline3<R: Real>(t: R, knots: &[V3<R>]) -> V3<R> {
    spline_generic(t, knots)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r<R: Real>(x: f64) -> R {
        R::from_f64(x)
    }

    /// Runs a generic check in both precisions.
    macro_rules! both {
        ($f:ident) => {
            $f::<f32>();
            $f::<f64>();
        };
    }

    fn smoothstep_cases<R: Real>() {
        assert_eq!(smoothstep(r::<R>(0.0), r(1.0), r(-1.0)), R::ZERO);
        assert_eq!(smoothstep(r::<R>(0.0), r(1.0), r(2.0)), R::ONE);
        assert_eq!(smoothstep(r::<R>(0.0), r(1.0), r(0.5)), R::HALF);
        assert_eq!(smoothstep(r::<R>(0.0), r(2.0), r(0.5)).to_f64(), 0.15625);
        // e0 == e1 is a step.
        assert_eq!(smoothstep(r::<R>(1.0), r(1.0), r(0.999)), R::ZERO);
        assert_eq!(smoothstep(r::<R>(1.0), r(1.0), r(1.0)), R::ONE);
        // Reversed edges fall.
        assert_eq!(smoothstep(r::<R>(1.0), r(0.0), r(0.0)), R::ONE);
        assert_eq!(smoothstep(r::<R>(1.0), r(0.0), r(1.0)), R::ZERO);
        // Tiny interval, huge x: no overflow.
        let v = smoothstep(r::<R>(0.0), R::MIN_POSITIVE, R::MAX);
        assert_eq!(v, R::ONE);
        let v = smoothstep(-R::MAX, R::MAX, r(0.0));
        assert!(v.is_finite() && v >= R::ZERO && v <= R::ONE);
        assert_eq!(step(r::<R>(0.5), r(0.5)), R::ONE);
        assert_eq!(step(r::<R>(0.5), r(0.4)), R::ZERO);
    }

    #[test]
    fn smoothstep_step_mix() {
        both!(smoothstep_cases);
        assert_eq!(mix(2.0f32, 5.0, 0.0), 2.0);
        assert_eq!(mix(2.0f32, 5.0, 1.0), 5.0);
        assert_eq!(mix(0.1f32, 0.7, 1.0), 0.7);
        assert_eq!(mix(-f32::MAX, f32::MAX, 0.5), 0.0);
    }

    fn fmod_cases<R: Real>() {
        assert_eq!(fmod_floored(r::<R>(5.5), r(2.0)).to_f64(), 1.5);
        assert_eq!(fmod_floored(r::<R>(-0.5), r(2.0)).to_f64(), 1.5);
        assert_eq!(fmod_floored(r::<R>(0.5), r(-2.0)).to_f64(), -1.5);
        assert_eq!(fmod_floored(r::<R>(3.0), r(0.0)), R::ZERO);
        let cases = [-1e-9, 1e-30, -1e-30, 1e30, -1e30, 1e6 + 0.25, -7.0, 7.0];
        for &x in &cases {
            for &y in &[1.0, 3.0, 0.1, 1024.0, -1.0, -3.0] {
                let m = fmod_floored(r::<R>(x), r::<R>(y));
                let y = r::<R>(y);
                assert!(m.is_finite(), "fmod({x}, {y}) = {m}");
                if y > R::ZERO {
                    assert!(m >= R::ZERO && m < y, "fmod({x}, {y}) = {m}");
                } else {
                    assert!(m <= R::ZERO && m > y, "fmod({x}, {y}) = {m}");
                }
            }
        }
        assert!(fmod_floored(R::MAX, r(3.0)).is_finite());
        // fract stays below one (case 6's input).
        let f = fract(r::<R>(-1e-9));
        assert!(f >= R::ZERO && f < R::ONE);
    }

    #[test]
    fn fmod_and_fract() {
        both!(fmod_cases);
        // The rounding case: -1e-9 + 1 rounds to 1 in f32.
        let m = fmod_floored(-1e-9f32, 1.0);
        assert!(m < 1.0 && m > 0.999_999);
    }

    /// The unfiltered checker, evaluated in f64 directly from the
    /// definition (parity of floor(s) + floor(t)).
    fn checker_ref(s: f64, t: f64) -> f64 {
        let k = s.floor() + t.floor();
        if k.rem_euclid(2.0) == 1.0 { 1.0 } else { 0.0 }
    }

    fn checker_unfiltered_cases<R: Real>() {
        let pts = [
            -2.5,
            -1.5,
            -1.0,
            -0.5,
            -1e-9,
            0.0,
            0.25,
            0.999,
            1.0,
            1.5,
            2.0,
            3.7,
            1e3 + 0.5,
            1e4 + 0.5,
            1e6 + 0.5,
            1e6 + 1.5,
            -1e6 - 0.5,
        ];
        for &s in &pts {
            for &t in &pts {
                let (sr, tr) = (r::<R>(s), r::<R>(t));
                // Reference on the R-rounded input.
                let want = checker_ref(sr.to_f64(), tr.to_f64());
                assert_eq!(checker2(sr, tr, R::ZERO, R::ZERO).to_f64(), want, "({s}, {t})");
                // Below the threshold is unfiltered too.
                let tiny = r::<R>(FILTER_WIDTH_MIN * 0.5);
                assert_eq!(checker2(sr, tr, tiny, tiny).to_f64(), want, "({s}, {t})");
            }
        }
        // Huge coordinates (all even integers in f32).
        let big = checker2(r::<R>(3e38), r::<R>(0.5), R::ZERO, R::ZERO);
        assert_eq!(big, R::ZERO);
    }

    #[test]
    fn checker2_unfiltered_parity() {
        both!(checker_unfiltered_cases);
    }

    /// Midpoint-rule average of the unfiltered checker over `[s - w/2, s + w/2]`
    /// at `t = 0.5` (even row). Its error is at most `1/n` per edge inside the
    /// box: one of the n cells straddles the edge, the integrand jumps by 1 there.
    fn numeric_avg_1d(s: f64, w: f64, n: usize) -> f64 {
        let mut acc = 0.0;
        for k in 0..n {
            let x = s - 0.5 * w + w * (k as f64 + 0.5) / n as f64;
            acc += checker_ref(x, 0.5);
        }
        acc / n as f64
    }

    #[test]
    fn checker2_filtered_is_the_box_average() {
        const N: usize = 20_000;
        let widths = [1e-4, 3e-4, 1e-3, 1e-2, 0.1, 0.3, 0.5, 0.9, 1.0, 1.3, 2.0, 3.7];
        for &base in &[0.3, 1.0, 1e3, 1e4] {
            for &w in &widths {
                for k in -6..=6 {
                    let s = base + 0.13 * k as f64 * w;
                    let got = checker2(s, 0.5, w, 0.0);
                    let want = numeric_avg_1d(s, w, N);
                    let edges = w.ceil() + 1.0;
                    // 1/N per edge crossed (see numeric_avg_1d), plus rounding.
                    let tol = edges / N as f64 + 1e-12;
                    assert!((got - want).abs() <= tol, "s={s} w={w}: got {got}, numeric {want}");
                }
            }
        }
        // 2-D: separable grid average; per axis error 2/M on the square wave,
        // so 0.5 (2/M + 2/M) = 2/M on the checker.
        const M: usize = 400;
        for &(s, t, ws, wt) in &[(0.9, 2.05, 0.3, 0.2), (1e3 + 0.02, -3.98, 0.1, 0.5)] {
            let mut acc = 0.0;
            for i in 0..M {
                for j in 0..M {
                    let x = s - 0.5 * ws + ws * (i as f64 + 0.5) / M as f64;
                    let y = t - 0.5 * wt + wt * (j as f64 + 0.5) / M as f64;
                    acc += checker_ref(x, y);
                }
            }
            let want = acc / (M * M) as f64;
            let got = checker2(s, t, ws, wt);
            assert!((got - want).abs() <= 2.0 / M as f64, "{got} vs {want}");
        }
    }

    #[test]
    fn checker2_extreme_case_8() {
        // numerics.md case 8: x = 1, 1e3, 1e4, radius 1e-4 .. 0.1, in f32
        // and f64. f32 vs f64 on the same (f32) inputs: the ramp branch is
        // exact up to the final division and the 0.5 - 0.5 i i step (a few
        // roundings of 2^-24 each); the w > 1 branch adds at most 4 eps.
        // Bound 1e-6 (= 16 * 2^-24, rounded up).
        const BOUND: f64 = 1e-6;
        let mut worst = 0.0f64;
        for &x in &[1.0, 1e3, 1e4, -1e4] {
            for &w in &[1e-4, 3e-4, 1e-3, 1e-2, 0.1, 0.2, 1.5] {
                for k in -8..=8 {
                    let s32 = (x + 0.07 * k as f64 * w) as f32;
                    let w32 = w as f32;
                    for &t in &[0.5f32, 0.0, 1e4 + 0.25] {
                        let v32 = checker2(s32, t, w32, w32);
                        let v64 = checker2(s32 as f64, t as f64, w32 as f64, w32 as f64);
                        assert!(v32.is_finite() && (0.0..=1.0).contains(&v32));
                        assert!(v64.is_finite() && (0.0..=1.0).contains(&v64));
                        worst = worst.max((v32 as f64 - v64).abs());
                    }
                }
                // Exactly on the edge the 1-D average is 1/2, so the checker is 1/2.
                assert_eq!(checker2(x as f32, 0.5, w as f32, 0.0), 0.5);
                assert_eq!(checker2(x, 0.5, w, 0.0), 0.5);
            }
        }
        eprintln!("checker2 f32 vs f64 worst (case 8): {worst:e}");
        assert!(worst <= BOUND, "f32 vs f64 worst {worst}");
        // Far from the origin the f32 filter still resolves a 1e-4 box:
        // 1e4 + 2.5e-5 (an f32 neighbour of 1e4 is 9.8e-4 away, so use an
        // exactly representable offset) is a quarter of the way into the box.
        let s = 1e4f32 + 0.0009765625; // next float above 1e4
        let v = checker2(s, 0.5, 0.004, 0.0);
        // box [s-0.002, s+0.002], edge at 1e4 (right of it is cell 1e4: even -> 0),
        // fraction in the odd cell (left) = (0.002 - 0.0009765625)/0.004.
        let want = (0.002 - 0.0009765625) / 0.004;
        assert!((v as f64 - want).abs() < 1e-6, "{v} vs {want}");
    }

    fn checker_width_limits<R: Real>() {
        for &w in &[1e10, 1e30, f64::INFINITY] {
            let v = checker2(r::<R>(0.3), r::<R>(0.7), r::<R>(w), r::<R>(w));
            assert!((v.to_f64() - 0.5).abs() < 1e-9, "w={w}: {v}");
            let v = checker2(r::<R>(0.3), r::<R>(0.7), r::<R>(w), R::ZERO);
            assert!((v.to_f64() - 0.5).abs() < 1e-9, "w={w}: {v}");
        }
        // A width of exactly one period (2) averages to the mean anywhere.
        for &s in &[0.0, 0.3, 1.7, 1e3 + 0.1] {
            let v = checker2(r::<R>(s), r::<R>(0.5), r::<R>(2.0), R::ZERO);
            assert!((v.to_f64() - 0.5).abs() < 1e-6, "s={s}: {v}");
        }
        // NaN inputs stay finite and in range.
        let nan = R::from_f64(f64::NAN);
        for v in [
            checker2(nan, r(0.5), r(0.1), r(0.1)),
            checker2(r(0.5), r(0.5), nan, nan),
            checker3(V3::splat(nan), V3::splat(r(0.1))),
        ] {
            assert!(v.is_finite() && v >= R::ZERO && v <= R::ONE);
        }
    }

    #[test]
    fn checker_limits() {
        both!(checker_width_limits);
    }

    #[test]
    fn checker3_parity_and_filter() {
        let zero = V3::splat(0.0f64);
        for &(x, y, z) in &[(0.5f64, 0.5, 0.5), (1.5, 0.5, 0.5), (1.5, 1.5, 0.5), (1.5, 1.5, 1.5)] {
            let want = (x.floor() + y.floor() + z.floor()).rem_euclid(2.0);
            assert_eq!(checker3(V3::new(x, y, z), zero), want);
            assert_eq!(checker3(V3::new(x as f32, y as f32, z as f32), V3::splat(0.0)) as f64, want);
        }
        // Filtering along one axis only equals the 2-D one with the third
        // coordinate in an even cell.
        let p = V3::new(0.98, 2.3, 0.5);
        let w = V3::new(0.1, 0.0, 0.0);
        assert!((checker3(p, w) - checker2(0.98, 2.3, 0.1, 0.0)).abs() < 1e-15);
        // Large widths on every axis go to 0.5.
        assert!((checker3(p, V3::splat(1e20)) - 0.5).abs() < 1e-12);
    }

    fn mortar_ref(s: f64, t: f64, h: f64) -> f64 {
        let odd = t.floor().rem_euclid(2.0);
        let s_row = s - 0.5 * odd;
        let d = |x: f64| (x - x.round()).abs();
        if d(t) < h / 2.0 || d(s_row) < h / 2.0 { 1.0 } else { 0.0 }
    }

    #[test]
    fn brick_layout() {
        let h = 0.1;
        assert_eq!(brick_mortar(0.5, 0.5, h, 0.0, 0.0), 0.0);
        assert_eq!(brick_mortar(0.02, 0.5, h, 0.0, 0.0), 1.0);
        assert_eq!(brick_mortar(0.98, 0.5, h, 0.0, 0.0), 1.0);
        assert_eq!(brick_mortar(0.02, 1.5, h, 0.0, 0.0), 0.0);
        assert_eq!(brick_mortar(0.5, 1.5, h, 0.0, 0.0), 1.0);
        assert_eq!(brick_mortar(0.3, 1.01, h, 0.0, 0.0), 1.0);
        assert_eq!(brick_mortar(0.3, 0.96, h, 0.0, 0.0), 1.0);
        assert_eq!(brick_mortar(0.3, 0.94, h, 0.0, 0.0), 0.0);
        assert_eq!(brick_id(0.3, 0.5), (0.0, 0.0));
        assert_eq!(brick_id(0.3, 1.5), (-1.0, 1.0));
        assert_eq!(brick_id(0.7, 1.5), (0.0, 1.0));
        assert_eq!(brick_id(-0.3, -0.5), (-1.0, -1.0));
        assert_eq!(brick_id(-0.3, -1.5), (-1.0, -2.0));
        assert_eq!(brick_id(1e6 + 0.25, 1e6 + 1.5), (1e6 - 1.0, 1e6 + 1.0));
        assert_eq!(brick_id(1e6f32 + 0.25, 1e6 + 1.5), (1e6 - 1.0, 1e6 + 1.0));
        // No mortar / all mortar.
        assert_eq!(brick_mortar(0.0, 0.0, 0.0, 0.1, 0.1), 0.0);
        assert_eq!(brick_mortar(0.5, 0.5, 1.0, 0.1, 0.1), 1.0);
        // Unfiltered grid against the definition.
        for i in 0..200 {
            for j in 0..50 {
                let (s, t) = (-3.0 + i as f64 * 0.0371, -2.0 + j as f64 * 0.0913);
                assert_eq!(brick_mortar(s, t, h, 0.0, 0.0), mortar_ref(s, t, h), "({s},{t})");
            }
        }
    }

    #[test]
    fn brick_filtered_is_the_box_average_along_each_axis() {
        // Along s in the middle of a row and along t at an s that is inside
        // a brick in both rows, the filter is the exact 1-D box average.
        // Midpoint rule with N samples: error <= 1/N per edge inside the box.
        const N: usize = 20_000;
        let h = 0.1;
        for &w in &[1e-4, 1e-3, 0.05, 0.1, 0.3, 1.0, 2.5] {
            for &base in &[0.0, 0.05, 0.5, 1e3, 1e4 + 0.05] {
                for k in -5..=5 {
                    let x = base + 0.17 * k as f64 * w;
                    let edges = 2.0 * w.ceil() + 2.0;
                    let tol = edges / N as f64 + 1e-9;
                    let avg = |f: &dyn Fn(f64) -> f64| {
                        (0..N).map(|i| f(x - 0.5 * w + w * (i as f64 + 0.5) / N as f64)).sum::<f64>() / N as f64
                    };
                    let want_s = avg(&|y| mortar_ref(y, 0.5, h));
                    let got_s = brick_mortar(x, 0.5, h, w, 0.0);
                    assert!((got_s - want_s).abs() <= tol, "s={x} w={w}: {got_s} vs {want_s}");
                    let want_t = avg(&|y| mortar_ref(0.25, y, h));
                    let got_t = brick_mortar(0.25, x, h, 0.0, w);
                    assert!((got_t - want_t).abs() <= tol, "t={x} w={w}: {got_t} vs {want_t}");
                }
            }
        }
        // Huge widths: the mortar's area fraction.
        let v = brick_mortar(0.3, 0.7, h, 1e30, 1e30);
        assert!((v - (1.0 - 0.9 * 0.9)).abs() < 1e-9, "{v}");
    }

    #[test]
    fn brick_far_from_origin_f32_vs_f64() {
        // s, t up to 1e6. On the same (f32) inputs: the ramp branch is exact
        // up to one division (2^-24 relative) and the union (3 roundings);
        // the integral branch (w > min(h, 1-h) = 0.1) has cancellation error
        // about 4 eps / 0.1 = 4.8e-6. Bound 1e-5.
        const BOUND: f64 = 1e-5;
        let mut worst = 0.0f64;
        for &base in &[0.0, 1e3, 1e4, 1e5, 1e6, -1e6] {
            for &w in &[0.0, 1e-4, 1e-3, 0.01, 0.1, 0.5, 4.0] {
                for k in 0..40 {
                    let s = (base + k as f64 * 0.0625) as f32;
                    let t = (base + 0.5 + k as f64 * 0.03125) as f32;
                    let (w32, h32) = (w as f32, 0.1f32);
                    let a = brick_mortar(s, t, h32, w32, w32);
                    let b = brick_mortar(s as f64, t as f64, h32 as f64, w32 as f64, w32 as f64);
                    assert!(a.is_finite() && (0.0..=1.0).contains(&a));
                    assert!(b.is_finite() && (0.0..=1.0).contains(&b));
                    worst = worst.max((a as f64 - b).abs());
                    let (i32s, j32s) = brick_id(s, t);
                    let (i64s, j64s) = brick_id(s as f64, t as f64);
                    assert_eq!((i32s as f64, j32s as f64), (i64s, j64s));
                }
            }
        }
        eprintln!("brick_mortar f32 vs f64 worst: {worst:e}");
        assert!(worst <= BOUND, "worst {worst}");
    }

    fn spline_cases<R: Real>() {
        let k: Vec<R> = [0.0, 1.0, 4.0, 2.0, 7.0, 9.0, 3.0].iter().map(|&x| r(x)).collect();
        // Passes through k[1] .. k[n-2], one span per quarter.
        assert_eq!(spline(r::<R>(0.0), &k).to_f64(), 1.0);
        assert_eq!(spline(r::<R>(0.25), &k).to_f64(), 4.0);
        assert_eq!(spline(r::<R>(0.5), &k).to_f64(), 2.0);
        assert_eq!(spline(r::<R>(0.75), &k).to_f64(), 7.0);
        assert_eq!(spline(r::<R>(1.0), &k).to_f64(), 9.0);
        // Case 4: the ends of sin's range and beyond; never out of bounds.
        let eps = R::EPSILON;
        let nan = R::from_f64(f64::NAN);
        let inf = R::from_f64(f64::INFINITY);
        for t in [
            R::ZERO,
            -R::ZERO,
            R::ONE,
            R::ONE + eps,
            R::ONE - eps * R::HALF,
            -eps,
            r(-1e-30),
            r(2.0),
            nan,
            inf,
            -inf,
            R::MAX,
        ] {
            let v = spline(t, &k);
            assert!(v.is_finite(), "t={t}: {v}");
            // Catmull-Rom overshoot is bounded by the knot range here.
            assert!(v.to_f64() >= -1.0 && v.to_f64() <= 10.0, "t={t}: {v}");
        }
        assert_eq!(spline(nan, &k).to_f64(), 1.0);
        assert_eq!(spline(inf, &k).to_f64(), 9.0);
        // Short knot lists do not panic.
        assert_eq!(spline::<R>(r(0.5), &[]), R::ZERO);
        assert_eq!(spline(r::<R>(0.5), &[r(3.0)]).to_f64(), 3.0);
        assert!(spline(r::<R>(1.0), &[r(1.0), r(2.0)]).is_finite());
        assert_eq!(spline(r::<R>(1.0), &[r(1.0), r(2.0), r(5.0)]).to_f64(), 5.0);
        // Colours.
        let c: Vec<V3<R>> = (0..5).map(|i| V3::splat(r::<R>(i as f64))).collect();
        assert_eq!(spline3(r::<R>(0.0), &c), V3::splat(r(1.0)));
        assert_eq!(spline3(R::ONE + eps, &c), V3::splat(r(3.0)));
        assert_eq!(spline3(r::<R>(0.25), &c), V3::splat(r(1.5)));
    }

    #[test]
    fn spline_knots_and_clamping() {
        both!(spline_cases);
        // f32 vs f64 on the same inputs: 4 weights (each a few roundings,
        // |w| <= 1) times knots of size <= 9, summed: about 8 * 9 * 2^-24
        // = 4.3e-6; bound 1e-5.
        let k64 = [0.0, 1.0, 4.0, 2.0, 7.0, 9.0];
        let k32: Vec<f32> = k64.iter().map(|&x| x as f32).collect();
        let mut worst = 0.0f64;
        for i in 0..=1000 {
            let t = i as f32 / 1000.0;
            let a = spline(t, &k32) as f64;
            let b = spline(t as f64, &k64);
            worst = worst.max((a - b).abs());
        }
        eprintln!("spline f32 vs f64 worst: {worst:e}");
        assert!(worst < 1e-5, "worst {worst}");
    }
}
