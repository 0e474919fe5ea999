//! Band-limiting (`shade_ir::bandlimit`): each smoothing rule, run as the
//! interpreter runs it, against a numerical convolution of the plain
//! operation under the Gaussian it assumes; and a zero footprint gives
//! the plain shader bit for bit.
//!
//! The deviation of `P.x` is `PIXEL_SD |dPdx|` (the gradient rule), so a
//! point with `dPdx = (s / PIXEL_SD, 0, 0)` puts `X ~ N(P.x, s^2)` into
//! the operation. The bounds are the measured worst errors (printed with
//! `--nocapture`), rounded up; docs/accuracy.md quotes them.

use std::path::Path;

use shade_check::Loader;
use shade_eval::input::{Column, parse_line};
use shade_eval::kernels::Real;
use shade_eval::{Batch, Env, Surface, Workspace};
use shade_ir::Filter;
use shade_ir::bandlimit::PIXEL_SD;

struct NoImports;

impl Loader for NoImports {
    fn read(&mut self, _path: &Path) -> Result<String, String> {
        Err("imports are not available here".into())
    }
}

fn surface(expr: &str, filter: Filter) -> Surface {
    let checked = shade_check::check_expression(expr, &[], &mut NoImports);
    assert!(!checked.has_errors(), "{expr} does not check");
    Surface::with_filter(&checked.program.surfaces[0], filter).expect("verifies")
}

/// The expression's value at `P = (m, 0.25, 0.5)` with the deviation `s`
/// along x.
fn at<R: Real>(surface: &Surface, points: &[(f64, f64)]) -> Vec<f64> {
    let env: Env<R> = Env::defaults(surface.tree());
    let cols: Vec<Column> = ["P", "dPdx"].iter().map(|c| Column::parse(c).expect("column")).collect();
    let mut batch: Batch<R> = Batch::new();
    for (m, s) in points {
        let line = format!("{m} 0.25 0.5 {} 0 0", s / PIXEL_SD);
        batch.push(&parse_line::<R>(&line, &cols).expect("line").expect("point"));
    }
    let mut ws = Workspace::new();
    let col = surface.eval(&env, &batch, &mut ws);
    (0..points.len()).map(|i| col.get(0, i, points.len()).to_f64()).collect()
}

/// `E f(X)`, `X ~ N(m, s^2)`, by the midpoint rule in probability:
/// `f` at `m + s Phi^-1(u)` for `N` evenly spaced `u`, so that a jump of
/// height 1 costs at most `1 / (2N)`, 5e-7 here (and the tails beyond
/// `Phi^-1(1 / 2N)`, 4.9 deviations, about as much for a bounded `f`).
fn convolve(f: &dyn Fn(f64) -> f64, m: f64, s: f64) -> f64 {
    const N: usize = 1_000_000;
    let mut acc = 0.0;
    for k in 0..N {
        let u = (k as f64 + 0.5) / N as f64;
        acc += f(m + s * inverse_normal(u));
    }
    acc / N as f64
}

/// The standard normal quantile: Acklam's rational approximation
/// (relative error below 1.2e-9), refined by one Halley step.
fn inverse_normal(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383577518672690e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] =
        [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // Halley's step on Phi(x) - p.
    let e = 0.5 * libm_erfc(-x / std::f64::consts::SQRT_2) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (x * x / 2.0).exp();
    x - u / (1.0 + x * u / 2.0)
}

fn erf(x: f64) -> f64 {
    shade_math::scalar::erf(x)
}

fn libm_erfc(x: f64) -> f64 {
    shade_math::smooth::erfc(x)
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Catmull-Rom through 0, 0, 0.5, 1 (knots 0, 0, 0, 0.5, 1, 1), t clamped.
fn spline(t: f64) -> f64 {
    let k = [0.0, 0.0, 0.0, 0.5, 1.0, 1.0];
    let spans = (k.len() - 3) as f64;
    let x = t.clamp(0.0, 1.0) * spans;
    let i = (x.floor() as usize).min(k.len() - 4);
    let u = x - i as f64;
    let (p0, p1, p2, p3) = (k[i], k[i + 1], k[i + 2], k[i + 3]);
    0.5 * ((2.0 * p1)
        + (-p0 + p2) * u
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u * u
        + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * u * u * u)
}

struct Rule {
    expr: &'static str,
    plain: fn(f64) -> f64,
    means: &'static [f64],
    sds: &'static [f64],
    /// Largest |rule - convolution| allowed (f64; f32 adds 1e-5 times
    /// `1 + |value|`).
    bound: f64,
}

const MEANS: &[f64] = &[-1.3, 0.0, 0.3, 0.95, 2.5];
const SDS: &[f64] = &[0.01, 0.1, 0.3, 0.5, 1.0, 3.0];

fn rules() -> Vec<Rule> {
    vec![
        Rule { expr: "sin(P.x)", plain: f64::sin, means: MEANS, sds: SDS, bound: 2e-7 },
        Rule { expr: "cos(P.x)", plain: f64::cos, means: MEANS, sds: SDS, bound: 2e-7 },
        Rule { expr: "exp(P.x)", plain: f64::exp, means: MEANS, sds: &[0.01, 0.1, 0.3, 0.5, 1.0], bound: 2e-4 },
        Rule { expr: "erf(P.x)", plain: erf, means: MEANS, sds: SDS, bound: 1e-6 },
        Rule { expr: "erfc(P.x)", plain: |x| 1.0 - erf(x), means: MEANS, sds: SDS, bound: 1e-6 },
        Rule { expr: "abs(P.x)", plain: f64::abs, means: MEANS, sds: SDS, bound: 1e-6 },
        Rule {
            expr: "step(0.2, P.x)",
            plain: |x| if x < 0.2 { 0.0 } else { 1.0 },
            means: MEANS,
            sds: SDS,
            bound: 1e-6,
        },
        Rule {
            expr: "P.x < 0.5 ? 1.0 : 0.25",
            plain: |x| if x < 0.5 { 1.0 } else { 0.25 },
            means: MEANS,
            sds: SDS,
            bound: 1e-6,
        },
        Rule { expr: "max(P.x, 0.3)", plain: |x| x.max(0.3), means: MEANS, sds: SDS, bound: 1e-6 },
        Rule { expr: "min(P.x, 0.3)", plain: |x| x.min(0.3), means: MEANS, sds: SDS, bound: 1e-6 },
        Rule { expr: "clamp(P.x, -0.5, 1.0)", plain: |x| x.clamp(-0.5, 1.0), means: MEANS, sds: SDS, bound: 1e-6 },
        Rule { expr: "saturate(P.x)", plain: |x| x.clamp(0.0, 1.0), means: MEANS, sds: SDS, bound: 1e-6 },
        Rule { expr: "fract(P.x)", plain: |x| x - x.floor(), means: MEANS, sds: SDS, bound: 3e-6 },
        Rule { expr: "floor(P.x)", plain: f64::floor, means: MEANS, sds: SDS, bound: 3e-6 },
        Rule { expr: "ceil(P.x)", plain: f64::ceil, means: MEANS, sds: SDS, bound: 3e-6 },
        Rule { expr: "mod(P.x, 0.7)", plain: |x| x - 0.7 * (x / 0.7).floor(), means: MEANS, sds: SDS, bound: 3e-6 },
        // `step` of `fract` as one pattern (exact through `floor`; the
        // check's own error at the several jumps measures 3.0e-6).
        Rule {
            expr: "step(0.3, fract(P.x))",
            plain: |x| if x - x.floor() < 0.3 { 0.0 } else { 1.0 },
            means: MEANS,
            sds: SDS,
            bound: 5e-6,
        },
        Rule {
            expr: "step(0.075, fract(P.x) * 0.25)",
            plain: |x| if (x - x.floor()) * 0.25 < 0.075 { 0.0 } else { 1.0 },
            means: MEANS,
            sds: SDS,
            bound: 5e-6,
        },
        // The quadrature rules: approximations, worst where a kink of the
        // spline sits within a deviation or two.
        Rule {
            expr: "smoothstep(0.0, 1.0, P.x)",
            plain: |x| smoothstep(0.0, 1.0, x),
            means: MEANS,
            sds: SDS,
            bound: 1e-4,
        },
        Rule { expr: "spline(P.x, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0)", plain: spline, means: MEANS, sds: SDS, bound: 1e-3 },
        Rule { expr: "log(P.x)", plain: f64::ln, means: &[1.0, 2.5, 10.0], sds: &[0.01, 0.05, 0.1], bound: 1e-6 },
        Rule { expr: "sqrt(P.x)", plain: f64::sqrt, means: &[1.0, 2.5, 10.0], sds: &[0.01, 0.05, 0.1], bound: 1e-6 },
    ]
}

fn check<R: Real>(slack: f64) {
    let mut failures = Vec::new();
    for rule in rules() {
        let s = surface(rule.expr, Filter::Bandlimit);
        let points: Vec<(f64, f64)> =
            rule.means.iter().flat_map(|m| rule.sds.iter().map(move |sd| (*m, *sd))).collect();
        let got = at::<R>(&s, &points);
        let mut worst: (f64, f64, f64) = (0.0, 0.0, 0.0);
        for ((m, sd), g) in points.iter().zip(&got) {
            let want = convolve(&rule.plain, *m, *sd);
            let err = (g - want).abs();
            let allowed = rule.bound + slack * (1.0 + want.abs());
            assert!(g.is_finite(), "{}: not finite at m = {m}, s = {sd}", rule.expr);
            if err > worst.0 {
                worst = (err, *m, *sd);
            }
            if err > allowed {
                failures.push(format!("{} at m = {m}, s = {sd}: {g} against {want} (error {err:.2e})", rule.expr));
            }
        }
        println!("{:<44} worst error {:.2e} at m = {}, s = {}", rule.expr, worst.0, worst.1, worst.2);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn rules_match_numerical_convolution_in_f64() {
    check::<f64>(0.0);
}

#[test]
fn rules_match_numerical_convolution_in_f32() {
    check::<f32>(1e-5);
}

/// The tree rules follow the f64 reference rules of `shade_math::smooth`
/// (exact, by partial moments) wherever both have one: one definition of
/// each smoothed operation, the tree's pinned to the reference's.
#[test]
fn tree_rules_follow_the_reference_rules() {
    use shade_math::smooth::{self as sm, Gauss};
    type Reference = fn(f64, f64) -> f64;
    let cases: [(&str, Reference, f64); 10] = [
        ("sin(P.x)", |m, s| sm::sin(Gauss::new(m, s)).mean, 1e-12),
        ("cos(P.x)", |m, s| sm::cos(Gauss::new(m, s)).mean, 1e-12),
        ("exp(P.x)", |m, s| sm::exp(Gauss::new(m, s)).mean, 1e-9),
        ("step(0.2, P.x)", |m, s| sm::step(0.2, Gauss::new(m, s)).mean, 1e-9),
        ("abs(P.x)", |m, s| sm::abs(Gauss::new(m, s)).mean, 1e-9),
        ("clamp(P.x, -0.5, 1.0)", |m, s| sm::clamp(Gauss::new(m, s), -0.5, 1.0).mean, 1e-9),
        ("smoothstep(0.0, 1.0, P.x)", |m, s| sm::smoothstep(0.0, 1.0, Gauss::new(m, s)).mean, 5e-5),
        ("fract(P.x)", |m, s| sm::fract(Gauss::new(m, s)).mean, 1e-9),
        ("floor(P.x)", |m, s| sm::floor(Gauss::new(m, s)).mean, 1e-9),
        ("mod(P.x, 0.7)", |m, s| sm::modulo(Gauss::new(m, s), 0.7).mean, 1e-9),
    ];
    for (expr, reference, bound) in cases {
        let s = surface(expr, Filter::Bandlimit);
        let points: Vec<(f64, f64)> = MEANS.iter().flat_map(|m| SDS.iter().map(move |sd| (*m, *sd))).collect();
        for ((m, sd), got) in points.iter().zip(at::<f64>(&s, &points)) {
            let want = reference(*m, *sd);
            assert!(
                (got - want).abs() <= bound * (1.0 + want.abs()),
                "{expr} at m = {m}, s = {sd}: {got} against {want}"
            );
        }
    }
}

/// With no footprint the band-limited tree computes the plain one's value
/// bit for bit, for every rule and at extreme coordinates.
#[test]
fn a_zero_footprint_gives_the_plain_value_bit_for_bit() {
    let xs = [-1e7, -2.5, -1.0, -1e-9, 0.0, 1e-9, 0.2, 0.3, 0.5, 0.95, 1.0, 3.75, 1e4, 1e7];
    for rule in rules() {
        let plain = surface(rule.expr, Filter::Footprint);
        let band = surface(rule.expr, Filter::Bandlimit);
        let points: Vec<(f64, f64)> = xs.iter().map(|x| (*x, 0.0)).collect();
        for (a, b) in at::<f32>(&plain, &points).iter().zip(at::<f32>(&band, &points)) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{}: {a} against {b}", rule.expr);
        }
        for (a, b) in at::<f64>(&plain, &points).iter().zip(at::<f64>(&band, &points)) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{}: {a} against {b}", rule.expr);
        }
    }
}

/// The range docs/language.md gives the plain operation, which the mean
/// of it over any Gaussian keeps.
fn documented_range(expr: &str) -> Option<(f64, f64)> {
    if expr.starts_with("P.x < 0.5") {
        return Some((0.25, 1.0));
    }
    let op = expr.split('(').next().unwrap_or_default();
    Some(match op {
        "sin" | "cos" | "erf" => (-1.0, 1.0),
        "erfc" => (0.0, 2.0),
        "abs" | "exp" | "sqrt" => (0.0, f64::MAX),
        "step" | "saturate" | "smoothstep" => (0.0, 1.0),
        // fract in [0, 1) and mod(x, 0.7) in [0, 0.7): a mean may reach the
        // upper end in f32.
        "fract" => (0.0, 1.0),
        "mod" => (0.0, 0.7),
        "clamp" => (-0.5, 1.0),
        "max" => (0.3, f64::MAX),
        "min" => (f64::MIN, 0.3),
        _ => return None,
    })
}

/// Huge and zero deviations, deviations far larger than the value, at
/// extreme coordinates: every rule stays finite and inside the plain
/// operation's documented range.
#[test]
fn extreme_deviations_stay_finite() {
    let xs = [-1e7, -1.0, 0.0, 0.3, 1e4, 1e7];
    let sds = [0.0, 1e-30, 1e-9, 1.0, 1e3, 1e7, 1e12];
    for rule in rules() {
        let band = surface(rule.expr, Filter::Bandlimit);
        let points: Vec<(f64, f64)> = xs.iter().flat_map(|x| sds.iter().map(move |s| (*x, *s))).collect();
        let range = documented_range(rule.expr);
        for ((x, s), v) in points.iter().zip(at::<f32>(&band, &points)) {
            assert!(v.is_finite(), "{} at x = {x}, s = {s}: {v}", rule.expr);
            if let Some((lo, hi)) = range {
                // The ends as f32 numbers (the bounds of an f32 result).
                let (lo, hi) = (f64::from(lo as f32), f64::from(hi as f32));
                assert!((lo..=hi).contains(&v), "{} at x = {x}, s = {s}: {v} outside [{lo}, {hi}]", rule.expr);
            }
        }
    }
}
