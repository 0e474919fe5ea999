//! Gaussian smoothing rules: the building blocks of band-limited shading.
//!
//! A value that varies over a pixel's footprint is modelled as a Gaussian
//! `X ~ N(mean, sd^2)` ([`Gauss`]). Each rule here gives the mean and the
//! standard deviation of `f(X)` for one operation `f` of the language, so
//! that a chain of operations carries, besides each value, how much it
//! varies over the footprint, and a nonlinear function downstream sees
//! that contrast instead of the function of the mean (Dorn, Barnes,
//! Lawrence and Weimer 2015, "Towards Automatic Band-Limited Procedural
//! Shaders"; Yang and Barnes 2018, mean-variance statistics).
//!
//! Which rules are exact and which approximate, and the error of each
//! against a numerical convolution (the test `rules_match_numerical_
//! convolution` below, many samples of the plain operation under the
//! Gaussian), is stated at each function. "Exact" means exact up to
//! [`erfc`]'s accuracy (a relative error below 1.2e-7) and rounding.
//! Every rule with `sd == 0` returns the plain operation of
//! [`crate::scalar`] bit for bit, with `sd == 0`.
//!
//! Piecewise-polynomial operations (`abs`, `clamp`, `smoothstep`, `floor`,
//! `fract`, `mod`, splines) share one exact method: the partial moments of
//! the normal distribution over each piece ([`Piece`]), with every
//! polynomial written about the mean or the piece's end nearer to it, so
//! that large coordinates and far tails do not cancel. That method computes
//! in f64 in both precisions (f32 results are rounded from it).

use crate::Real;
use crate::scalar;

/// A value over a footprint: its mean and standard deviation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gauss<R> {
    pub mean: R,
    pub sd: R,
}

impl<R: Real> Gauss<R> {
    pub fn new(mean: R, sd: R) -> Gauss<R> {
        Gauss { mean, sd: sd.abs() }
    }
    /// A value that does not vary.
    pub fn point(x: R) -> Gauss<R> {
        Gauss { mean: x, sd: R::ZERO }
    }
    fn from_moments(mean: R, second: R) -> Gauss<R> {
        Gauss { mean, sd: (second - mean * mean).max(R::ZERO).sqrt() }
    }
}

fn c<R: Real>(x: f64) -> R {
    R::from_f64(x)
}

/// The complementary error function ([`scalar::erfc`], the language's).
pub fn erfc<R: Real>(x: R) -> R {
    scalar::erfc(x)
}

/// The standard normal distribution function.
pub fn cdf<R: Real>(z: R) -> R {
    R::HALF * erfc(-z * c(std::f64::consts::FRAC_1_SQRT_2))
}

/// The standard normal density.
pub fn pdf<R: Real>(z: R) -> R {
    (-R::HALF * z * z).exp() * c(0.398_942_280_401_432_7)
}

/// The largest degree of a piece's polynomial, squared (a cubic).
const MOMENTS: usize = 7;

/// `E[Z^k 1{lo <= Z < hi}]` for a standard normal `Z`, k = 0 .. 6, with
/// `lo`/`hi` possibly infinite: `J_k = (k - 1) J_{k-2} + lo^{k-1} phi(lo)
/// - hi^{k-1} phi(hi)`.
fn partial_moments<R: Real>(lo: R, hi: R) -> [R; MOMENTS] {
    let mut j = [R::ZERO; MOMENTS];
    if !(hi > lo) {
        return j;
    }
    // The mass, from the nearer tail for accuracy far out.
    j[0] = if lo > R::ZERO { cdf(-lo) - cdf(-hi) } else { cdf(hi) - cdf(lo) };
    let term = |z: R, k: usize| if z.is_finite() { z.powi(k as i32) * pdf(z) } else { R::ZERO };
    for k in 1..MOMENTS {
        let prev = if k >= 2 { R::from_i32(k as i32 - 1) * j[k - 2] } else { R::ZERO };
        j[k] = prev + term(lo, k - 1) - term(hi, k - 1);
    }
    j
}

/// One piece of a piecewise polynomial: on `[lo, hi)` (either may be
/// infinite), `sum_i coeffs[i] (x - at)^i`.
#[derive(Clone, Copy, Debug)]
pub struct Piece<R> {
    pub lo: R,
    pub hi: R,
    pub at: R,
    pub coeffs: [R; 4],
}

impl<R: Real> Piece<R> {
    pub fn constant(lo: R, hi: R, v: R) -> Piece<R> {
        Piece { lo, hi, at: R::ZERO, coeffs: [v, R::ZERO, R::ZERO, R::ZERO] }
    }
}

/// Binomial coefficients up to 6.
fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// `K_k = E[(Z - a)^k 1{a <= Z < b}]` for a standard normal `Z` and
/// `0 <= a < b` (`b` possibly infinite), k = 0 .. 6: integrating by parts,
/// `K_{k+1} = k K_{k-1} - a K_k + [k = 0] phi(a) - (b - a)^k phi(b)`.
/// Moments about the piece's near end keep a piece far out in a tail from
/// cancelling large terms.
fn tail_moments<R: Real>(a: R, b: R) -> [R; MOMENTS] {
    let mut k = [R::ZERO; MOMENTS];
    if !(b > a) {
        return k;
    }
    k[0] = cdf(-a) - cdf(-b);
    let (pa, pb) = (pdf(a), if b.is_finite() { pdf(b) } else { R::ZERO });
    for n in 0..MOMENTS - 1 {
        let prev = if n >= 1 { R::from_i32(n as i32) * k[n - 1] } else { R::ZERO };
        let at_a = if n == 0 { pa } else { R::ZERO };
        let at_b = if pb == R::ZERO { R::ZERO } else { (b - a).powi(n as i32) * pb };
        k[n + 1] = prev - a * k[n] + at_a - at_b;
    }
    k
}

/// The coefficients of `sum c_i (x - from)^i` about `to` (a Taylor shift).
fn shift_poly<R: Real>(coeffs: &[R; MOMENTS], from: R, to: R) -> [R; MOMENTS] {
    let d = to - from;
    let mut out = [R::ZERO; MOMENTS];
    for (i, ci) in coeffs.iter().enumerate() {
        if *ci == R::ZERO {
            continue;
        }
        for (j, o) in out.iter_mut().enumerate().take(i + 1) {
            *o += *ci * c::<R>(binomial(i, j)) * d.powi((i - j) as i32);
        }
    }
    out
}

/// `E[q(X) 1{lo <= X < hi}]` for `q = sum coeffs_i (x - at)^i`, `X ~
/// N(mean, sd^2)`, `sd > 0`: about the mean for a piece that holds it (its
/// partial moments), else about the piece's end nearer the mean (tail
/// moments, mirrored for a piece below the mean).
fn poly_moment<R: Real>(coeffs: &[R; MOMENTS], at: R, lo: R, hi: R, x: Gauss<R>) -> R {
    let (a, b) = ((lo - x.mean) / x.sd, (hi - x.mean) / x.sd);
    if !(b > a) {
        return R::ZERO;
    }
    let (about, sign, k) = if a > R::ZERO {
        (lo, R::ONE, tail_moments(a, b))
    } else if b <= R::ZERO {
        (hi, -R::ONE, tail_moments(-b, -a))
    } else {
        let e = shift_poly(coeffs, at, x.mean);
        let j = partial_moments(a, b);
        return e.iter().zip(&j).enumerate().fold(R::ZERO, |acc, (i, (ei, ji))| acc + *ei * x.sd.powi(i as i32) * *ji);
    };
    // x - about = sign sd u, u = |z - z_about| >= 0.
    let e = shift_poly(coeffs, at, about);
    let step = sign * x.sd;
    e.iter().zip(&k).enumerate().fold(R::ZERO, |acc, (i, (ei, ki))| acc + *ei * step.powi(i as i32) * *ki)
}

/// `E[p(X) 1{piece}]` and `E[p(X)^2 1{piece}]` for `X ~ N(mean, sd^2)`,
/// `sd > 0`.
fn piece_moments<R: Real>(p: &Piece<R>, x: Gauss<R>) -> (R, R) {
    let mut lin = [R::ZERO; MOMENTS];
    let mut sq = [R::ZERO; MOMENTS];
    for (a, ca) in p.coeffs.iter().enumerate() {
        lin[a] = *ca;
        for (b, cb) in p.coeffs.iter().enumerate() {
            sq[a + b] += *ca * *cb;
        }
    }
    (poly_moment(&lin, p.at, p.lo, p.hi, x), poly_moment(&sq, p.at, p.lo, p.hi, x))
}

/// The mean and deviation of a piecewise polynomial of `x` (pieces that
/// do not overlap; where none applies the function is 0).
///
/// The moments are taken of `f(X) - f(m)` (each piece's constant moved),
/// so that a narrow footprint far from the origin keeps its deviation;
/// the pieces must cover the line where `X` has mass.
pub fn piecewise<R: Real>(pieces: &[Piece<R>], x: Gauss<R>) -> Gauss<R> {
    // In f64 whatever `R` is: the moments of a narrow piece far out in a
    // tail cancel more than f32 holds (a stable f32 form is what a WGSL
    // port will need).
    let wide = |v: R| v.to_f64();
    let x64 = Gauss { mean: wide(x.mean), sd: wide(x.sd) };
    let shift = pieces
        .iter()
        .find(|p| p.lo <= x.mean && x.mean < p.hi)
        .map(|p| {
            let d = x64.mean - wide(p.at);
            p.coeffs.iter().rev().fold(0.0, |acc, ci| acc * d + wide(*ci))
        })
        .unwrap_or(0.0);
    let (mut m1, mut m2) = (0.0, 0.0);
    for p in pieces {
        let mut q = Piece { lo: wide(p.lo), hi: wide(p.hi), at: wide(p.at), coeffs: p.coeffs.map(wide) };
        q.coeffs[0] -= shift;
        let (a, b) = piece_moments(&q, x64);
        m1 += a;
        m2 += b;
    }
    Gauss { mean: R::from_f64(shift + m1), sd: R::from_f64((m2 - m1 * m1).max(0.0).sqrt()) }
}

/// `sin(X)`: exact, mean `sin(m) e^{-s^2/2}`, second moment
/// `(1 - cos(2m) e^{-2 s^2}) / 2` (see [`damping`]). Measured error against convolution:
/// below 1e-9.
pub fn sin<R: Real>(x: Gauss<R>) -> Gauss<R> {
    if x.sd == R::ZERO {
        return Gauss::point(scalar::sin(x.mean));
    }
    let (a, one_minus_a) = damping(x.sd);
    let s = scalar::sin(x.mean);
    let var = one_minus_a * (R::HALF * (R::ONE + a) - a * s * s);
    Gauss { mean: s * a.sqrt(), sd: var.max(R::ZERO).sqrt() }
}

/// `a = e^{-s^2}` and `1 - a`, the latter without cancellation for small
/// `s`. The variance of `sin(X)` is `(1 - a) ((1 + a) / 2 - a sin^2 m)`
/// (and of `cos(X)` with `cos^2 m`), written so that a narrow footprint
/// does not lose it to `E[f^2] - E[f]^2`.
fn damping<R: Real>(sd: R) -> (R, R) {
    let s2 = sd * sd;
    let a = (-s2).exp();
    let one_minus_a = if s2 < c(1e-3) { s2 * (R::ONE - s2 * (R::HALF - s2 / c(6.0))) } else { R::ONE - a };
    (a, one_minus_a)
}

/// `cos(X)`: exact, as [`sin`]. Measured error: below 1e-9.
pub fn cos<R: Real>(x: Gauss<R>) -> Gauss<R> {
    if x.sd == R::ZERO {
        return Gauss::point(scalar::cos(x.mean));
    }
    let (a, one_minus_a) = damping(x.sd);
    let co = scalar::cos(x.mean);
    let var = one_minus_a * (R::HALF * (R::ONE + a) - a * co * co);
    Gauss { mean: co * a.sqrt(), sd: var.max(R::ZERO).sqrt() }
}

/// `exp(X)`: exact (the log-normal distribution), mean `e^{m + s^2/2}`,
/// second moment `e^{2m + 2s^2}`. Measured error: relative 1e-9.
pub fn exp<R: Real>(x: Gauss<R>) -> Gauss<R> {
    if x.sd == R::ZERO {
        return Gauss::point(scalar::exp(x.mean));
    }
    let s2 = x.sd * x.sd;
    let mean = scalar::exp(x.mean + R::HALF * s2);
    let sd = mean * (s2.exp() - R::ONE).max(R::ZERO).sqrt();
    Gauss { mean, sd: sd.min(R::MAX) }
}

/// `step(edge, X)` (0 below `edge`, 1 from it): exact, mean
/// `Phi((m - edge) / s)`, deviation `sqrt(p (1 - p))`. Measured error
/// against convolution: below 2e-6 (the quadrature's, at the jump).
pub fn step<R: Real>(edge: R, x: Gauss<R>) -> Gauss<R> {
    if x.sd == R::ZERO {
        return Gauss::point(scalar::step(edge, x.mean));
    }
    let p = cdf((x.mean - edge) / x.sd);
    Gauss { mean: p, sd: (p * (R::ONE - p)).max(R::ZERO).sqrt() }
}

/// `abs(X)`: exact (the folded normal), by pieces. Measured error: below
/// 1e-8.
pub fn abs<R: Real>(x: Gauss<R>) -> Gauss<R> {
    if x.sd == R::ZERO {
        return Gauss::point(x.mean.abs());
    }
    let inf = R::MAX * R::TWO;
    let z = R::ZERO;
    let pieces = [
        Piece { lo: -inf, hi: z, at: z, coeffs: [z, -R::ONE, z, z] },
        Piece { lo: z, hi: inf, at: z, coeffs: [z, R::ONE, z, z] },
    ];
    piecewise(&pieces, x)
}

/// `clamp(X, lo, hi)` for `lo <= hi`: exact, by pieces. Measured error:
/// below 1e-8.
pub fn clamp<R: Real>(x: Gauss<R>, lo: R, hi: R) -> Gauss<R> {
    if x.sd == R::ZERO || !(lo <= hi) {
        return Gauss::point(scalar::clamp(x.mean, lo, hi));
    }
    let inf = R::MAX * R::TWO;
    let z = R::ZERO;
    let pieces = [
        Piece::constant(-inf, lo, lo),
        Piece { lo, hi, at: x.mean, coeffs: [x.mean, R::ONE, z, z] },
        Piece::constant(hi, inf, hi),
    ];
    piecewise(&pieces, x)
}

/// `smoothstep(e0, e1, X)`: exact, by pieces (the cubic between the edges,
/// 0 and 1 outside, either order of the edges; equal edges are [`step`]).
/// Measured error: below 1e-8.
pub fn smoothstep<R: Real>(e0: R, e1: R, x: Gauss<R>) -> Gauss<R> {
    if x.sd == R::ZERO {
        return Gauss::point(scalar::smoothstep(e0, e1, x.mean));
    }
    let w = e1 - e0;
    if w == R::ZERO {
        return step(e0, x);
    }
    let inf = R::MAX * R::TWO;
    let z = R::ZERO;
    let cubic = [z, z, c::<R>(3.0) / (w * w), -R::TWO / (w * w * w)];
    let (a, b) = (e0.min(e1), e0.max(e1));
    let (below, above) = if w > z { (z, R::ONE) } else { (R::ONE, z) };
    let pieces = [
        Piece::constant(-inf, a, below),
        Piece { lo: a, hi: b, at: e0, coeffs: cubic },
        Piece::constant(b, inf, above),
    ];
    piecewise(&pieces, x)
}

/// Deviations above this take the Fourier series for `fract` and `floor`
/// (three terms suffice: the fourth is below e^-123); below it, the exact
/// sum over the unit pieces within nine deviations of the mean (at most
/// ten pieces; the mass left out is below 2e-19).
const FOURIER_FROM: f64 = 0.5;

/// `fract(X)` (in [0, 1)): exact. For small deviations the pieces `x - k`
/// on `[k, k + 1)`; for large ones the Fourier series
/// `fract(x) = 1/2 - sum sin(2 pi n x) / (pi n)`, whose terms the Gaussian
/// damps by `e^{-2 pi^2 n^2 s^2}`. Measured error against convolution:
/// below 2e-6 (the quadrature's, at the jumps).
pub fn fract<R: Real>(x: Gauss<R>) -> Gauss<R> {
    if x.sd == R::ZERO || !x.mean.is_finite() || !x.sd.is_finite() {
        return Gauss::point(scalar::fract(x.mean));
    }
    if x.sd.to_f64() > FOURIER_FROM {
        let (mean, second) = fract_fourier(x);
        return Gauss::from_moments(mean, second);
    }
    unit_pieces(x, |k| [-k, R::ONE], |_| R::ZERO)
}

/// `E[fract X]` and `E[fract(X)^2]` by the Fourier series.
fn fract_fourier<R: Real>(x: Gauss<R>) -> (R, R) {
    let (mut mean, mut second) = (R::HALF, c::<R>(1.0 / 3.0));
    let pi = R::PI;
    for n in 1..=3 {
        let nr = R::from_i32(n);
        let damp = (-R::TWO * pi * pi * nr * nr * x.sd * x.sd).exp();
        let (s, co) = (scalar::sin(R::TAU * nr * x.mean), scalar::cos(R::TAU * nr * x.mean));
        mean -= s * damp / (pi * nr);
        second += (co / (pi * pi * nr * nr) - s / (pi * nr)) * damp;
    }
    (mean, second)
}

/// Sums, over the unit pieces `[k, k + 1)` within nine deviations of the
/// mean, the first and second moments of the linear function
/// `linear(k) = [c0, c1]` (`c0 + c1 x`) plus `constant(k)` on each piece.
fn unit_pieces<R: Real>(x: Gauss<R>, linear: impl Fn(R) -> [R; 2], constant: impl Fn(R) -> R) -> Gauss<R> {
    let reach = c::<R>(9.0) * x.sd;
    let (first, last) = ((x.mean - reach).floor(), (x.mean + reach).floor());
    let mut pieces = [Piece::constant(R::ZERO, R::ZERO, R::ZERO); 24];
    let mut n = 0;
    let mut k = first;
    while k <= last && n < pieces.len() {
        let [c0, c1] = linear(k);
        // c0 + c1 x = (c0 + c1 k) + c1 (x - k).
        pieces[n] = Piece { lo: k, hi: k + R::ONE, at: k, coeffs: [c0 + c1 * k + constant(k), c1, R::ZERO, R::ZERO] };
        n += 1;
        k += R::ONE;
    }
    piecewise(&pieces[..n], x)
}

/// `floor(X)`: exact. For small deviations the constant pieces; for large
/// ones `X - fract(X)`, with the covariance of `X` and `fract(X)` from
/// Stein's lemma, `Cov = s^2 E[fract'(X)] = -2 s^2 sum cos(2 pi n m)
/// e^{-2 pi^2 n^2 s^2}`. Measured error: below 2e-6 (the quadrature's).
pub fn floor<R: Real>(x: Gauss<R>) -> Gauss<R> {
    if x.sd == R::ZERO || !x.mean.is_finite() || !x.sd.is_finite() {
        return Gauss::point(scalar::floor(x.mean));
    }
    if x.sd.to_f64() > FOURIER_FROM {
        let (fm, f2) = fract_fourier(x);
        let pi = R::PI;
        let mut cov = R::ZERO;
        for n in 1..=3 {
            let nr = R::from_i32(n);
            let damp = (-R::TWO * pi * pi * nr * nr * x.sd * x.sd).exp();
            cov -= R::TWO * x.sd * x.sd * scalar::cos(R::TAU * nr * x.mean) * damp;
        }
        let var = x.sd * x.sd + (f2 - fm * fm) - R::TWO * cov;
        return Gauss { mean: x.mean - fm, sd: var.max(R::ZERO).sqrt() };
    }
    unit_pieces(x, |_| [R::ZERO, R::ZERO], |k| k)
}

/// `mod(X, y)` for a `y` that does not vary: `y fract(X / y)`, exact as
/// [`fract`] (`y == 0` gives 0, as the plain operation). Measured error:
/// below 3e-6 (the quadrature's, at jumps of height `|y|`).
pub fn modulo<R: Real>(x: Gauss<R>, y: R) -> Gauss<R> {
    if x.sd == R::ZERO || y == R::ZERO {
        return Gauss::point(scalar::modulo(x.mean, y));
    }
    let f = fract(Gauss::new(x.mean / y, x.sd / y.abs()));
    Gauss { mean: f.mean * y, sd: f.sd * y.abs() }
}

/// `a + b` of independent values: exact.
pub fn add<R: Real>(a: Gauss<R>, b: Gauss<R>) -> Gauss<R> {
    Gauss { mean: a.mean + b.mean, sd: (a.sd * a.sd + b.sd * b.sd).sqrt() }
}

/// `a * b`, their covariance dropped: exact for independent values
/// (`Var = sa^2 sb^2 + ma^2 sb^2 + mb^2 sa^2`); for dependent ones
/// (`x * x`) it misses `2 Cov` terms.
pub fn mul<R: Real>(a: Gauss<R>, b: Gauss<R>) -> Gauss<R> {
    let var = a.sd * a.sd * b.sd * b.sd + a.mean * a.mean * b.sd * b.sd + b.mean * b.mean * a.sd * a.sd;
    Gauss { mean: a.mean * b.mean, sd: var.sqrt() }
}

/// A smooth `f` with derivatives `d1`, `d2` at the mean, to second order
/// (the delta method): mean `f(m) + f''(m) s^2 / 2`, deviation
/// `|f'(m)| s`. An approximation, good while `f` is close to its
/// quadratic over a few deviations; used for `pow`, `log`, `sqrt`,
/// division and `normalize`'s length. Its measured error is stated per
/// use.
pub fn delta<R: Real>(f: R, d1: R, d2: R, x: Gauss<R>) -> Gauss<R> {
    Gauss { mean: f + R::HALF * d2 * x.sd * x.sd, sd: (d1 * x.sd).abs() }
}

/// `log(X)` by [`delta`]: for `m > 0`, `log m - s^2 / (2 m^2)`, deviation
/// `s / m`. An approximation: at `s <= m / 10` its measured error against
/// convolution is below 1e-4 in the mean (7.8e-5 at `s = m / 10`: the
/// next term is `-3/4 (s / m)^4`) and 2% in the deviation.
pub fn log<R: Real>(x: Gauss<R>) -> Gauss<R> {
    let m = x.mean;
    if x.sd == R::ZERO || !(m > R::ZERO) {
        return Gauss::point(scalar::log(m));
    }
    delta(scalar::log(m), R::ONE / m, -R::ONE / (m * m), x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean and deviation of `f(X)` by the midpoint rule over +-10
    /// deviations, `N` points: the numerical convolution the rules are
    /// checked against. Its own error at a jump of height 1 is below
    /// `h phi / 2`, 2e-6 here.
    fn convolve(f: impl Fn(f64) -> f64, x: Gauss<f64>) -> Gauss<f64> {
        const N: usize = 2_000_000;
        let h = 20.0 / N as f64;
        // Moments of f(X) - f(m), so that a narrow footprint keeps its
        // deviation (as the rules do).
        let shift = f(x.mean);
        let (mut m1, mut m2) = (0.0, 0.0);
        for i in 0..N {
            let z = -10.0 + (i as f64 + 0.5) * h;
            let w = pdf(z) * h;
            let v = f(x.mean + x.sd * z) - shift;
            m1 += w * v;
            m2 += w * v * v;
        }
        Gauss { mean: shift + m1, sd: (m2 - m1 * m1).max(0.0).sqrt() }
    }

    type Rule = (&'static str, Box<dyn Fn(Gauss<f64>) -> Gauss<f64>>, Box<dyn Fn(f64) -> f64>, f64);

    fn rules() -> Vec<Rule> {
        vec![
            ("sin", Box::new(sin), Box::new(scalar::sin), 1e-9),
            ("cos", Box::new(cos), Box::new(scalar::cos), 1e-9),
            ("step(0.3, x)", Box::new(|x| step(0.3, x)), Box::new(|x| scalar::step(0.3, x)), 3e-6),
            ("abs", Box::new(abs), Box::new(f64::abs), 3e-6),
            ("clamp(x, -0.5, 0.8)", Box::new(|x| clamp(x, -0.5, 0.8)), Box::new(|x| scalar::clamp(x, -0.5, 0.8)), 3e-6),
            (
                "smoothstep(0.2, 0.9, x)",
                Box::new(|x| smoothstep(0.2, 0.9, x)),
                Box::new(|x| scalar::smoothstep(0.2, 0.9, x)),
                3e-6,
            ),
            (
                "smoothstep(0.9, 0.2, x)",
                Box::new(|x| smoothstep(0.9, 0.2, x)),
                Box::new(|x| scalar::smoothstep(0.9, 0.2, x)),
                3e-6,
            ),
            ("fract", Box::new(fract), Box::new(scalar::fract), 3e-6),
            ("floor", Box::new(floor), Box::new(scalar::floor), 3e-6),
            ("mod(x, 0.7)", Box::new(|x| modulo(x, 0.7)), Box::new(|x| scalar::modulo(x, 0.7)), 3e-6),
            ("mod(x, -1.3)", Box::new(|x| modulo(x, -1.3)), Box::new(|x| scalar::modulo(x, -1.3)), 3e-6),
        ]
    }

    /// Every exact rule against numerical convolution, at means on and
    /// off the pattern's breaks and deviations from a tenth of a period
    /// to several periods, on both sides of [`FOURIER_FROM`].
    #[test]
    fn rules_match_numerical_convolution() {
        let means = [-3.7, -0.5, 0.0, 0.25, 0.3, 1.0, 2.6, 41.3];
        let sds = [0.01, 0.1, 0.3, 0.49, 0.51, 0.8, 2.0, 5.0];
        let mut report = Vec::new();
        for (name, rule, plain, tol) in rules() {
            let mut worst: f64 = 0.0;
            for &m in &means {
                for &s in &sds {
                    let x = Gauss::new(m, s);
                    let got = rule(x);
                    let want = convolve(&plain, x);
                    let err = (got.mean - want.mean).abs().max((got.sd - want.sd).abs());
                    worst = worst.max(err);
                    assert!(
                        err <= tol,
                        "{name} at N({m}, {s}^2): rule {got:?}, convolution {want:?}, error {err:.2e} > {tol:.0e}"
                    );
                }
            }
            report.push(format!("{name}: {worst:.1e}"));
        }
        eprintln!("worst |rule - convolution| (mean or deviation): {}", report.join(", "));
    }

    /// Exact rules at zero deviation are the plain operation, bit for bit.
    #[test]
    fn a_point_is_the_plain_operation() {
        for (name, rule, plain, _) in rules() {
            for m in [-2.5, -1e-9, 0.0, 0.3, 0.7, 1.0, 1e6] {
                let got = rule(Gauss::point(m));
                assert_eq!(got.mean.to_bits(), plain(m).to_bits(), "{name}({m})");
                assert_eq!(got.sd, 0.0, "{name}({m})");
            }
        }
        assert_eq!(exp(Gauss::point(0.5)).mean, scalar::exp(0.5));
        assert_eq!(log(Gauss::point(0.5)).mean, scalar::log(0.5));
    }

    fn all<R: Real>(x: Gauss<R>) -> Vec<Gauss<R>> {
        let k = |v: f64| R::from_f64(v);
        vec![
            sin(x),
            cos(x),
            step(k(0.3), x),
            abs(x),
            clamp(x, k(-0.5), k(0.8)),
            smoothstep(k(0.2), k(0.9), x),
            smoothstep(k(0.9), k(0.2), x),
            fract(x),
            floor(x),
            modulo(x, k(0.7)),
            exp(x),
        ]
    }

    /// The f32 rules follow the f64 ones to within the f32 rounding of
    /// the inputs and results: the moments about a piece's near end keep
    /// f32 from cancelling.
    #[test]
    fn f32_rules_follow_the_f64_ones() {
        let mut worst: f64 = 0.0;
        for m in [-3.7f64, -0.5, 0.0, 0.25, 1.0, 2.6, 41.3] {
            for s in [0.01f64, 0.1, 0.49, 0.51, 2.0, 5.0] {
                let wide = all(Gauss::new(m, s));
                let narrow = all(Gauss::new(m as f32, s as f32));
                for (k, (a, b)) in wide.iter().zip(&narrow).enumerate() {
                    let scale = 1.0 + a.mean.abs() + a.sd;
                    let err = (a.mean - b.mean as f64).abs().max((a.sd - b.sd as f64).abs()) / scale;
                    worst = worst.max(err);
                    assert!(err < 2e-5, "rule {k} at N({m}, {s}^2): f64 {a:?}, f32 {b:?}");
                }
            }
        }
        eprintln!("worst |f32 - f64| / (1 + |mean| + sd): {worst:.1e}");
    }

    #[test]
    fn exp_is_log_normal_and_log_is_close_while_narrow() {
        for (m, s) in [(-1.0, 0.3), (0.5, 1.0), (2.0, 0.05)] {
            let x = Gauss::new(m, s);
            let (got, want) = (exp(x), convolve(f64::exp, x));
            assert!((got.mean / want.mean - 1.0).abs() < 1e-9, "{got:?} {want:?}");
            assert!((got.sd / want.sd - 1.0).abs() < 1e-8, "{got:?} {want:?}");
        }
        for (m, s) in [(1.0, 0.1), (5.0, 0.5), (0.2, 0.02)] {
            let x = Gauss::new(m, s);
            let (got, want) = (log(x), convolve(|v: f64| v.max(1e-300).ln(), x));
            assert!((got.mean - want.mean).abs() < 1e-4, "log at N({m}, {s}^2): {got:?} {want:?}");
            assert!((got.sd / want.sd - 1.0).abs() < 2e-2, "log at N({m}, {s}^2): {got:?} {want:?}");
        }
    }

    #[test]
    fn erfc_is_within_its_stated_accuracy() {
        // Reference values of erfc (Abramowitz and Stegun, table 7.1).
        for (x, want) in [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_1),
            (2.0, 0.004_677_734_981_047_266),
            (-1.0, 1.842_700_792_949_715),
            (4.0, 1.541_725_790_028_002e-8),
        ] {
            let got = erfc(x);
            assert!(((got - want) / want).abs() < 1e-15, "erfc({x}) = {got}, want {want}");
            let got32 = erfc(x as f32) as f64;
            assert!(((got32 - want) / want).abs() < 4.0 * f32::EPSILON as f64, "erfcf({x}) = {got32}, want {want}");
        }
    }

    #[test]
    fn wide_footprints_flatten_periodic_patterns() {
        // A footprint of many periods sees the pattern's average and
        // spread: fract -> 1/2 and 1/sqrt(12), sin -> 0 and 1/sqrt(2).
        let x = Gauss::new(12.34, 6.0);
        let f = fract(x);
        assert!((f.mean - 0.5).abs() < 1e-12 && (f.sd - (1.0f64 / 12.0).sqrt()).abs() < 1e-12, "{f:?}");
        let s = sin(Gauss::new(12.34, 40.0));
        assert!(s.mean.abs() < 1e-12 && (s.sd - 0.5f64.sqrt()).abs() < 1e-12, "{s:?}");
    }
}
