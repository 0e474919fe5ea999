//! Every per-component operation of the language, generic over [`Real`].
//!
//! The language never yields Inf or NaN: results saturate at the largest
//! finite f32 in both precisions ([`sat`]), and each operation says what
//! it gives where the plain formula would not be finite.

use crate::Real;

/// The smallest normal f32, 2^-126: the floor of `log`'s argument, and the
/// length below which a vector does not normalize.
pub const TINY: f64 = 1.1754943508222875e-38;

/// `x` when finite, else `fallback`.
pub fn finite_or<R: Real>(x: R, fallback: R) -> R {
    if x.is_finite() { x } else { fallback }
}

/// Saturates to the largest finite f32 (the language's range in both
/// precisions, so that the f64 reference and the GPU saturate at the same
/// value); NaN becomes 0.
pub fn sat<R: Real>(x: R) -> R {
    let big = R::from_f64(f32::MAX as f64);
    if x.is_nan() { R::ZERO } else { x.clamp(-big, big) }
}

pub fn add<R: Real>(x: R, y: R) -> R {
    sat(x + y)
}
pub fn sub<R: Real>(x: R, y: R) -> R {
    sat(x - y)
}
pub fn mul<R: Real>(x: R, y: R) -> R {
    sat(x * y)
}
/// Division that saturates instead of producing Inf, and gives 0 for 0/0.
/// A zero divisor counts as +0: `x / 0` is the largest finite value of
/// `x`'s sign whatever the zero's sign, as WGSL implementations need not
/// keep the sign of a zero (SwiftShader's does not).
pub fn div<R: Real>(x: R, y: R) -> R {
    let y = if y == R::ZERO { R::ZERO } else { y };
    let q = x / y;
    if q.is_nan() { R::ZERO } else { sat(q) }
}
/// The `%` operator: truncated remainder; 0 for a zero divisor.
pub fn rem<R: Real>(x: R, y: R) -> R {
    if y == R::ZERO { R::ZERO } else { sat(x % y) }
}
pub fn neg<R: Real>(x: R) -> R {
    -x
}

pub fn abs<R: Real>(x: R) -> R {
    x.abs()
}
pub fn floor<R: Real>(x: R) -> R {
    x.floor()
}
pub fn ceil<R: Real>(x: R) -> R {
    x.ceil()
}
/// `x - floor(x)`, kept in [0, 1) (see [`Real::fract`]: a result that
/// rounds up to 1, e.g. for `x = -1e-9`, becomes the largest value below
/// 1); non-finite `x` gives 0.
///
/// ```
/// use shade_math::scalar::fract;
///
/// assert_eq!(fract(2.25f64), 0.25);
/// assert_eq!(fract(-0.25f32), 0.75);
/// // Never 1, in either precision.
/// assert!(fract(-1e-9f32) < 1.0);
/// assert_eq!(fract(f64::NAN), 0.0);
/// ```
pub fn fract<R: Real>(x: R) -> R {
    if x.is_finite() { x.fract() } else { R::ZERO }
}
pub fn sqrt<R: Real>(x: R) -> R {
    x.max(R::ZERO).sqrt()
}
pub fn inverse_sqrt<R: Real>(x: R) -> R {
    if x > R::ZERO { sat(R::ONE / x.sqrt()) } else { sat(R::MAX) }
}
pub fn exp<R: Real>(x: R) -> R {
    sat(x.exp())
}
pub fn exp2<R: Real>(x: R) -> R {
    sat(x.exp2())
}
/// The argument is floored at [`TINY`] in both precisions (log(0) =
/// -87.34), as the WGSL library does.
pub fn log<R: Real>(x: R) -> R {
    x.max(R::from_f64(TINY)).ln()
}
pub fn log2<R: Real>(x: R) -> R {
    x.max(R::from_f64(TINY)).log2()
}
/// `sin` with the argument reduced to [-pi, pi] first (exact for the f64
/// reference, as the GPU needs for its accuracy guarantee); 0 for a
/// non-finite argument.
pub fn sin<R: Real>(x: R) -> R {
    if !x.is_finite() {
        return R::ZERO;
    }
    let r = x - R::TAU * (x / R::TAU).round();
    r.sin()
}
/// `cos` reduced as [`sin`]; 1 for a non-finite argument.
pub fn cos<R: Real>(x: R) -> R {
    if !x.is_finite() {
        return R::ONE;
    }
    let r = x - R::TAU * (x / R::TAU).round();
    r.cos()
}
pub fn tan<R: Real>(x: R) -> R {
    sat(finite_or(sin(x) / cos(x), R::ZERO))
}
pub fn asin<R: Real>(x: R) -> R {
    x.clamp(-R::ONE, R::ONE).asin()
}
pub fn acos<R: Real>(x: R) -> R {
    x.clamp(-R::ONE, R::ONE).acos()
}
pub fn atan<R: Real>(x: R) -> R {
    x.atan()
}
/// The sign of a zero `y` is not significant (WGSL lets an implementation
/// ignore it): 0 for x >= 0, pi for x < 0.
pub fn atan2<R: Real>(y: R, x: R) -> R {
    if y == R::ZERO { if x < R::ZERO { R::PI } else { R::ZERO } } else { y.atan2(x) }
}
pub fn sign<R: Real>(x: R) -> R {
    if x > R::ZERO {
        R::ONE
    } else if x < R::ZERO {
        -R::ONE
    } else {
        R::ZERO
    }
}
pub fn radians<R: Real>(x: R) -> R {
    x * R::from_f64(std::f64::consts::PI / 180.0)
}
pub fn degrees<R: Real>(x: R) -> R {
    sat(x * R::from_f64(180.0 / std::f64::consts::PI))
}
/// The error function, from `libm` (musl's: within an ulp or two in both
/// precisions; f32 computes `erff`).
pub fn erf<R: Real>(x: R) -> R {
    if R::MANTISSA_DIGITS > 24 {
        R::from_f64(libm::erf(x.to_f64()))
    } else {
        R::from_f64(f64::from(libm::erff(x.to_f64() as f32)))
    }
}
/// The complementary error function `1 - erf(x)`, from `libm` (f32
/// computes `erfcf`).
pub fn erfc<R: Real>(x: R) -> R {
    if R::MANTISSA_DIGITS > 24 {
        R::from_f64(libm::erfc(x.to_f64()))
    } else {
        R::from_f64(f64::from(libm::erfcf(x.to_f64() as f32)))
    }
}
pub fn saturate<R: Real>(x: R) -> R {
    x.clamp(R::ZERO, R::ONE)
}
pub fn min<R: Real>(x: R, y: R) -> R {
    x.min(y)
}
pub fn max<R: Real>(x: R, y: R) -> R {
    x.max(y)
}
/// An overflow saturates (`sat` also sends NaN to 0): pow(2, 200) and
/// pow(0, -1) give the largest finite value; a negative base gives 0.
pub fn pow<R: Real>(x: R, y: R) -> R {
    if x < R::ZERO || x.is_nan() { R::ZERO } else { sat(x.powf(y)) }
}
/// The language's `mod`: [`fmod_floored`]; 0 for a zero divisor or a
/// non-finite `x`.
pub fn modulo<R: Real>(x: R, y: R) -> R {
    if y == R::ZERO || !x.is_finite() { R::ZERO } else { fmod_floored(x, y) }
}
/// GLSL `step`: 0 when `x < edge`, otherwise 1 (so `step(e, e) = 1`).
pub fn step<R: Real>(edge: R, x: R) -> R {
    if x < edge { R::ZERO } else { R::ONE }
}
pub fn clamp<R: Real>(x: R, lo: R, hi: R) -> R {
    x.max(lo).min(hi)
}
/// The language's `mix`: [`mix_raw`], saturated.
/// The language's `mix` (and `layer`'s): [`mix_raw`] with each product
/// saturated before the sum, so that a product beyond the f32 range (an
/// extreme weight) saturates in both precisions alike instead of
/// overflowing in f32 only.
pub fn mix<R: Real>(a: R, b: R, t: R) -> R {
    sat(sat(a * (R::ONE - t)) + sat(b * t))
}

/// GLSL `mix`: `a (1 - t) + b t`. This form is exact at both ends
/// (`t = 0` gives `a`, `t = 1` gives `b`) and does not overflow for
/// `a = -b = R::MAX`. `t` is not clamped.
pub fn mix_raw<R: Real>(a: R, b: R, t: R) -> R {
    a * (R::ONE - t) + b * t
}

/// GLSL `smoothstep`: 0 for `x <= e0`, 1 for `x >= e1`, and the Hermite
/// cubic `t^2 (3 - 2t)` of `t = (x - e0) / (e1 - e0)` in between.
///
/// * `e0 == e1` is defined (GLSL leaves it undefined): it is
///   `step(e0, x)`.
/// * `e0 > e1` gives the mirrored (falling) curve, as the formula does.
/// * `x - e0` is clamped to the interval between 0 and `e1 - e0` before
///   dividing, so the quotient is in [0, 1] and never overflows.
///
/// Range [0, 1].
pub fn smoothstep<R: Real>(e0: R, e1: R, x: R) -> R {
    let d = e1 - e0;
    if d == R::ZERO {
        return step(e0, x);
    }
    let n = (x - e0).clamp(d.min(R::ZERO), d.max(R::ZERO));
    let t = (n / d).clamp(R::ZERO, R::ONE);
    t * t * (R::from_f64(3.0) - R::TWO * t)
}

/// Floored modulo `x - y floor(x / y)`, with the sign of `y`.
///
/// * Range: `[0, y)` for `y > 0`, `(y, 0]` for `y < 0`; `y == 0` gives 0.
///   Rounding can push the raw formula onto `y` itself (`x = -1e-9`,
///   `y = 1` in f32) or just past 0; the result is clamped back inside,
///   to `y (1 - eps)` or 0, which are the nearest representatives.
/// * Accuracy: exact when `y` is a power of two; otherwise the error is
///   about `ulp(x)` (the rounding of `y * floor(x / y)`).
/// * Computed entirely in float, so it is safe for huge `x` (no integer
///   conversion).
pub fn fmod_floored<R: Real>(x: R, y: R) -> R {
    if y == R::ZERO {
        return R::ZERO;
    }
    let r = x - y * (x / y).floor();
    let top = y - y * R::EPSILON;
    if y > R::ZERO { r.max(R::ZERO).min(top) } else { r.max(top).min(R::ZERO) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fract_and_mod_stay_below_one() {
        assert!(fract(-1e-9f32) < 1.0);
        assert!(fract(-1e-9f64) < 1.0);
        assert!(modulo(-1e-9f32, 1.0) < 1.0);
        assert_eq!(fract(f32::INFINITY), 0.0);
    }

    #[test]
    fn arithmetic_saturates() {
        assert_eq!(mul(1e30f32, 1e30), f32::MAX);
        assert_eq!(mul(1e300f64, 1e300), f32::MAX as f64);
        assert_eq!(div(0.0f32, 0.0), 0.0);
        assert_eq!(pow(0.0f64, -1.0), f32::MAX as f64);
    }
}
