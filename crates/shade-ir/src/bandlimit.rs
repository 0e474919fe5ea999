//! Band-limiting: the smoothing rules of [`crate::deriv::expand_with`]'s
//! `bandlimit` mode, written as shade-tree nodes so that both back ends
//! run them as they run any other node.
//!
//! Each float value that depends on the shading point carries, besides
//! its value, a standard deviation over the pixel's footprint: `PIXEL_SD`
//! times its screen-space gradient (the derivatives that expansion
//! already computes, so that a linear chain like `200 P.x - P.x` keeps
//! its correlation), plus, in quadrature, the deviation that filtered
//! noise removed (`ext`, carried through affine operations). A nonlinear
//! operation then gives the mean of itself over a Gaussian of that
//! deviation instead of its value at the mean:
//!
//! | op | rule | kind |
//! |---|---|---|
//! | `sin`, `cos` | `sin(m) e^{-s^2/2}` | exact |
//! | `exp` | `e^{m + s^2/2}` | exact |
//! | `erf`, `erfc` | `erf(m / sqrt(1 + 2 s^2))` | exact |
//! | `step`, comparisons in a select | `Phi((x - edge) / s)` | exact |
//! | `step(e, c fract(u))`, one pattern | `1 - floor(u) + floor(u - e/c)` smoothed | exact |
//! | `abs` | `m (2 Phi(m/s) - 1) + 2 s phi(m/s)` | exact |
//! | `min`, `max`, `clamp`, `saturate` | sums of `relu`, `E relu(Y) = m Phi(m/s) + s phi(m/s)` | exact (bounds taken as fixed) |
//! | `fract`, `floor`, `ceil`, `mod` | the four nearest jumps (`s <= 0.3`), else three Fourier terms | exact to 1e-6 |
//! | `noise`, `unoise`, `vnoise` | the mean plus `e^{-8/3 |s|^2}` times the rest | measured fit |
//! | `smoothstep`, `spline`, `pow`, `log`, `log2`, `exp2`, `sqrt`, `inversesqrt`, `tan`, `asin`, `acos`, `atan` | 5-point Gauss-Hermite quadrature | approximation |
//!
//! `Phi` is the normal distribution function, from the language's `erfc`
//! (libm's on the CPU; in WGSL a fit with relative error below 1.2e-7). Each rule is selected by `s > 0`, so a
//! zero footprint gives the plain operation bit for bit, and a deviation
//! that folds to zero (a value that does not depend on the point) folds
//! the rule away. The measured error of each rule against a numerical
//! convolution is in docs/accuracy.md ("Band-limiting").

use shade_diag::Span;

use crate::builder::Builder;
use crate::builtins::Op;
use crate::ir::{BinaryOp, Constant, Node, NodeId, Swizzle, UnaryOp};
use crate::types::Type;

/// How a surface is filtered over a pixel's footprint: the one list the
/// command line, the renderer and the WGSL back end use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Filter {
    /// Point sampling: every footprint is zero.
    Off,
    /// The filtering built-ins take their footprint (filtered checker,
    /// octave clamping, mip-maps); nonlinear functions take the filtered
    /// mean.
    #[default]
    Footprint,
    /// As `Footprint`, and every nonlinear function of a value that varies
    /// over the footprint is replaced by its Gaussian-smoothed mean.
    Bandlimit,
}

impl Filter {
    pub const ALL: [Filter; 3] = [Filter::Off, Filter::Footprint, Filter::Bandlimit];
    pub fn name(self) -> &'static str {
        match self {
            Filter::Off => "off",
            Filter::Footprint => "footprint",
            Filter::Bandlimit => "bandlimit",
        }
    }
    pub fn names() -> Vec<&'static str> {
        Filter::ALL.iter().map(|f| f.name()).collect()
    }
    pub fn parse(s: &str) -> Option<Filter> {
        Filter::ALL.into_iter().find(|f| f.name() == s)
    }
    /// Whether the renderer passes ray differentials (footprints) at all.
    pub fn uses_footprint(self) -> bool {
        self != Filter::Off
    }
}

/// The standard deviation of a pixel's box filter, in pixels: `1 /
/// sqrt(12)`. A value's deviation over the footprint is this times its
/// screen-space gradient.
pub const PIXEL_SD: f64 = 0.288_675_134_594_812_9;

/// Variance of `noise(P)` (3-D improved noise) over random points, and of
/// `|noise(P)|`: measured with `shadec eval` over 20,000 points in
/// [-1000, 1000]^3 (0.0735 and 0.0735 - 0.22^2).
pub const NOISE_VAR: f64 = 0.0735;
pub const ABS_NOISE_VAR: f64 = 0.0251;

/// `noise` averaged over a Gaussian footprint of deviation `s` per axis
/// keeps `e^{-8 s^2}` of its deviation (fitted to measurements at s = 0.1
/// to 0.5, docs/accuracy.md); per axis `e^{-(8/3) s_i^2}`.
pub const NOISE_DAMP: f64 = 8.0 / 3.0;

/// The factor on `fbm` and `turbulence`'s footprint when band-limiting.
/// The plain filter drops an octave once its lattice frequency passes
/// `1 / (2 |dP|)`; a pixel's Gaussian (`PIXEL_SD`) halves an octave of
/// frequency `f` only at `e^{-8 (PIXEL_SD |dP| f)^2} = 1/2`, `f = 1.02 /
/// |dP|`: one octave later, a footprint a quarter the size. What the
/// smaller footprint still removes is carried as deviation.
pub const OCTAVE_FOOTPRINT: f64 = 0.25;

/// Deviations below this, relative to `1 + |mean|`, are not smoothed
/// ([`Nodes::where_varying`]).
pub const SMALLEST_SD: f64 = 1e-6;

/// Deviations above this take the Fourier series for `fract` and `floor`.
const FOURIER_FROM: f64 = 0.3;

/// Gauss-Hermite nodes `sqrt(2) x_i` and weights `w_i / sqrt(pi)` (5 points).
const GAUSS_HERMITE: [(f64, f64); 5] = [
    (0.0, 0.533_333_333_333_333_3),
    (1.355_626_179_974_265_9, 0.222_075_922_005_612_6),
    (-1.355_626_179_974_265_9, 0.222_075_922_005_612_6),
    (2.856_970_013_872_805_7, 0.011_257_411_327_720_69),
    (-2.856_970_013_872_805_7, 0.011_257_411_327_720_69),
];

/// Gauss-Legendre nodes and weights on [-1, 1] (6 points).
const GAUSS_LEGENDRE: [(f64, f64); 6] = [
    (-0.932_469_514_203_152, 0.171_324_492_379_170_5),
    (-0.661_209_386_466_264_6, 0.360_761_573_048_138_6),
    (-0.238_619_186_083_196_9, 0.467_913_934_572_691_3),
    (0.238_619_186_083_196_9, 0.467_913_934_572_691_3),
    (0.661_209_386_466_264_6, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152, 0.171_324_492_379_170_5),
];

/// Whether `op` has a smoothing rule, and which operand carries the
/// deviation (for `step`, `min` and `max` the difference of the two).
pub fn smoothed_operand(op: Op) -> Option<usize> {
    Some(match op {
        Op::Sin
        | Op::Cos
        | Op::Exp
        | Op::Abs
        | Op::Fract
        | Op::Floor
        | Op::Ceil
        | Op::Saturate
        | Op::Clamp
        | Op::Mod
        | Op::Min
        | Op::Max
        | Op::Pow
        | Op::Log
        | Op::Log2
        | Op::Exp2
        | Op::Sqrt
        | Op::InverseSqrt
        | Op::Tan
        | Op::Asin
        | Op::Acos
        | Op::Atan
        | Op::Erf
        | Op::Erfc
        | Op::Spline
        | Op::Noise
        | Op::UNoise
        | Op::VNoise => 0,
        Op::Step => 1,
        Op::Smoothstep => 2,
        _ => return None,
    })
}

/// Node construction for the rules, all at one span.
pub(crate) struct Nodes<'b> {
    pub b: &'b mut Builder,
    pub span: Span,
}

impl Nodes<'_> {
    pub fn add(&mut self, node: Node, ty: Type) -> NodeId {
        self.b.add(node, ty, self.span).0
    }
    pub fn ty(&self, a: NodeId) -> Type {
        self.b.ty(a)
    }
    /// A constant of type `ty` with every component `x`.
    pub fn k(&mut self, x: f64, ty: Type) -> NodeId {
        let c = if ty == Type::Float { Constant::Float(x) } else { Constant::from_components(ty, &[x; 4]) };
        self.b.constant_node(c, self.span)
    }
    pub fn bin(&mut self, op: BinaryOp, a: NodeId, b: NodeId) -> NodeId {
        let ty = self.ty(a);
        self.add(Node::Binary(op, a, b), ty)
    }
    pub fn addn(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Add, a, b)
    }
    pub fn sub(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Sub, a, b)
    }
    pub fn mul(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Mul, a, b)
    }
    pub fn div(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.bin(BinaryOp::Div, a, b)
    }
    pub fn neg(&mut self, a: NodeId) -> NodeId {
        let ty = self.ty(a);
        self.add(Node::Unary(UnaryOp::Neg, a), ty)
    }
    pub fn mulk(&mut self, a: NodeId, x: f64) -> NodeId {
        let k = self.k(x, self.ty(a));
        self.mul(a, k)
    }
    pub fn addk(&mut self, a: NodeId, x: f64) -> NodeId {
        let k = self.k(x, self.ty(a));
        self.addn(a, k)
    }
    pub fn call(&mut self, op: Op, args: Vec<NodeId>) -> NodeId {
        let ty = self.ty(args[0]);
        self.add(Node::Call(op, args), ty)
    }
    pub fn call1(&mut self, op: Op, a: NodeId) -> NodeId {
        self.call(op, vec![a])
    }
    /// `a` broadcast to `ty` (unchanged when it has that type).
    pub fn splat(&mut self, a: NodeId, ty: Type) -> NodeId {
        if self.ty(a) == ty { a } else { self.add(Node::Splat(a), ty) }
    }
    /// The largest component of `a` (a float).
    pub fn max_component(&mut self, a: NodeId) -> NodeId {
        let w = self.ty(a).width();
        if self.ty(a) == Type::Float {
            return a;
        }
        let mut acc = None;
        for k in 0..w as u8 {
            let c = self.add(Node::Swizzle(a, Swizzle { len: 1, idx: [k, 0, 0, 0] }), Type::Float);
            acc = Some(match acc {
                None => c,
                Some(m) => self.call(Op::Max, vec![m, c]),
            });
        }
        acc.unwrap_or(a)
    }
    /// `cond ? a : b` for a scalar `cond`.
    pub fn select(&mut self, cond: NodeId, a: NodeId, b: NodeId) -> NodeId {
        let ty = self.ty(a);
        self.add(Node::Select { cond, accept: a, reject: b }, ty)
    }
    /// `smooth` where some component of `s` passes [`SMALLEST_SD`] times
    /// `1 + |m|` (`m` the operand's mean), else `plain`: a zero footprint
    /// gives the plain operation bit for bit, and so does a deviation too
    /// small to change an f32 result away from a jump (an integer from
    /// `floor` stays one).
    pub fn where_varying(&mut self, s: NodeId, m: NodeId, smooth: NodeId, plain: NodeId) -> NodeId {
        let sm = self.max_component(s);
        let am = self.call1(Op::Abs, m);
        let am = self.max_component(am);
        let scale = self.addk(am, 1.0);
        let floor = self.mulk(scale, SMALLEST_SD);
        let cond = self.add(Node::Binary(BinaryOp::Gt, sm, floor), Type::Bool);
        self.select(cond, smooth, plain)
    }
    /// `x op y ? a : b` for scalars; for vectors (the IR's select takes a
    /// scalar condition) `a`.
    pub fn pick(&mut self, op: BinaryOp, x: NodeId, y: NodeId, a: NodeId, b: NodeId) -> NodeId {
        if self.ty(x) != Type::Float {
            return a;
        }
        let cond = self.add(Node::Binary(op, x, y), Type::Bool);
        self.select(cond, a, b)
    }
    /// `max(s, tiny)`: a divisor that is never zero.
    pub fn positive(&mut self, s: NodeId) -> NodeId {
        let tiny = self.k(1e-30, self.ty(s));
        self.call(Op::Max, vec![s, tiny])
    }

    /// The standard normal distribution function, componentwise:
    /// `erfc(-z / sqrt 2) / 2` (the language's `erfc`: libm's on the CPU,
    /// a fit with relative error below 1.2e-7 in WGSL; exactly 0 or 1 far
    /// out).
    pub fn cdf(&mut self, z: NodeId) -> NodeId {
        let a = self.mulk(z, -std::f64::consts::FRAC_1_SQRT_2);
        let e = self.call1(Op::Erfc, a);
        self.mulk(e, 0.5)
    }
    /// `P(Y > 0)` for `Y ~ N(d, s^2)`: `Phi(d / s)`, with `s` kept off zero
    /// (a zero deviation gives 0 or 1, and 1/2 for `d = 0`; the rules select
    /// the plain operation there).
    pub fn prob(&mut self, d: NodeId, s: NodeId) -> NodeId {
        let sp = self.positive(s);
        let z = self.div(d, sp);
        self.cdf(z)
    }
    /// The standard normal density, componentwise.
    pub fn pdf(&mut self, z: NodeId) -> NodeId {
        let z2 = self.mul(z, z);
        let h = self.mulk(z2, -0.5);
        let e = self.call1(Op::Exp, h);
        self.mulk(e, 0.398_942_280_401_432_7)
    }
    /// `E max(Y, 0)` for `Y ~ N(m, s^2)`, `s > 0`: `m Phi(m/s) + s phi(m/s)`.
    pub fn relu(&mut self, m: NodeId, s: NodeId) -> NodeId {
        self.relu_moments(m, s).0
    }
    /// `E[floor X] - floor(m)` for `X ~ N(m, s^2)`, `fr = fract(m)`, by the
    /// four nearest jumps (for `s <= 0.3` what is left out is below 1e-9).
    fn floor_jumps(&mut self, fr: NodeId, s: NodeId) -> NodeId {
        let mut acc: Option<NodeId> = None;
        for (shift, sign) in [(-1.0, 1.0), (-2.0, 1.0), (0.0, -1.0), (1.0, -1.0)] {
            // Jumps above the mean, at floor(m) + 1 and + 2, add P(X >= k);
            // those at floor(m) and - 1 take P(X < k) away.
            let d = match (sign > 0.0, shift == 0.0) {
                (true, _) => self.addk(fr, shift),
                (false, true) => self.neg(fr),
                (false, false) => {
                    let nf = self.neg(fr);
                    self.addk(nf, -shift)
                }
            };
            let p = self.prob(d, s);
            let p = if sign > 0.0 { p } else { self.neg(p) };
            acc = Some(match acc {
                None => p,
                Some(a) => self.addn(a, p),
            });
        }
        acc.unwrap_or(fr)
    }
    /// `E[fract X]` by the Fourier series `1/2 - sum sin(2 pi n x) / (pi n)`,
    /// three terms damped by `e^{-2 pi^2 n^2 s^2}` (for `s > 0.3` the
    /// fourth is below 1e-30).
    fn fract_fourier(&mut self, fr: NodeId, s: NodeId) -> NodeId {
        use std::f64::consts::PI;
        let ty = self.ty(fr);
        let mut acc = self.k(0.5, ty);
        let s2 = self.mul(s, s);
        for n in 1..=3 {
            let nf = n as f64;
            let arg = self.mulk(fr, 2.0 * PI * nf);
            let sn = self.call1(Op::Sin, arg);
            let d = self.mulk(s2, -2.0 * PI * PI * nf * nf);
            let damp = self.call1(Op::Exp, d);
            let term = self.mul(sn, damp);
            let term = self.mulk(term, 1.0 / (PI * nf));
            acc = self.sub(acc, term);
        }
        acc
    }
    /// `t` where `s > 0.3` (componentwise), else `pieces`.
    fn by_width(&mut self, s: NodeId, pieces: NodeId, fourier: NodeId) -> NodeId {
        let ty = self.ty(s);
        let edge = self.k(FOURIER_FROM, ty);
        let w = self.call(Op::Step, vec![edge, s]);
        let d = self.sub(fourier, pieces);
        let dw = self.mul(d, w);
        self.addn(pieces, dw)
    }
    /// The variance of the jump part of `floor X` for a narrow footprint:
    /// with `u = P(X >= floor(m) + 1)` and `d = P(X < floor(m))`, `u + d -
    /// (u - d)^2` (zero, not `s^2`, for a footprint inside one step, so
    /// that an integer fed on to `mod` or `fract` stays an integer).
    fn jump_variance(&mut self, fr: NodeId, s: NodeId) -> NodeId {
        let up = self.addk(fr, -1.0);
        let u = self.prob(up, s);
        let nf = self.neg(fr);
        let d = self.prob(nf, s);
        let sum = self.addn(u, d);
        let diff = self.sub(u, d);
        let d2 = self.mul(diff, diff);
        let v = self.sub(sum, d2);
        let z = self.k(0.0, self.ty(v));
        self.call(Op::Max, vec![v, z])
    }
    /// `E[fract X]` and an estimate of its deviation: the variance `s^2`
    /// plus the jump's, saturating at the uniform distribution's 1/12
    /// (`v / 12 / (v + 1/12)`).
    pub fn fract(&mut self, m: NodeId, s: NodeId) -> (NodeId, NodeId) {
        let fr = self.call1(Op::Fract, m);
        let j = self.floor_jumps(fr, s);
        let pieces = self.sub(fr, j);
        let fourier = self.fract_fourier(fr, s);
        let mean = self.by_width(s, pieces, fourier);
        let s2 = self.mul(s, s);
        let jv = self.jump_variance(fr, s);
        let v = self.addn(s2, jv);
        let num = self.mulk(v, 1.0 / 12.0);
        let den = self.addk(v, 1.0 / 12.0);
        let v = self.div(num, den);
        (mean, self.call1(Op::Sqrt, v))
    }
    /// `E[floor X]`, and its deviation: the jump's for a narrow footprint,
    /// `s` for a wide one.
    pub fn floor(&mut self, m: NodeId, s: NodeId) -> (NodeId, NodeId) {
        let fl = self.call1(Op::Floor, m);
        let fr = self.call1(Op::Fract, m);
        let j = self.floor_jumps(fr, s);
        let fourier = self.fract_fourier(fr, s);
        let fj = self.sub(fr, fourier);
        let extra = self.by_width(s, j, fj);
        let jv = self.jump_variance(fr, s);
        let jd = self.call1(Op::Sqrt, jv);
        let sd = self.by_width(s, jd, s);
        (self.addn(fl, extra), sd)
    }
    /// `sin` or `cos` of `N(m, s^2)`: the mean `f(m) e^{-s^2/2}` and the
    /// deviation from `Var = (1 - a) ((1 + a) / 2 - a f(m)^2)`, `a =
    /// e^{-s^2}`, with `1 - a` by its series for small `s`.
    pub fn sinusoid(&mut self, op: Op, m: NodeId, s: NodeId) -> (NodeId, NodeId) {
        let ty = self.ty(m);
        let f = self.call1(op, m);
        let s2 = self.mul(s, s);
        let h = self.mulk(s2, -0.5);
        let damp = self.call1(Op::Exp, h);
        let mean = self.mul(f, damp);
        let ns2 = self.neg(s2);
        let a = self.call1(Op::Exp, ns2);
        let one = self.k(1.0, ty);
        let big = self.sub(one, a);
        // s^2 (1 - s^2 (1/2 - s^2 / 6))
        let t = self.mulk(s2, -1.0 / 6.0);
        let t = self.addk(t, 0.5);
        let t = self.mul(s2, t);
        let t = self.sub(one, t);
        let small = self.mul(s2, t);
        let edge = self.k(1e-3, ty);
        let w = self.call(Op::Step, vec![edge, s2]);
        let d = self.sub(big, small);
        let dw = self.mul(d, w);
        let oma = self.addn(small, dw);
        let opa = self.addk(a, 1.0);
        let half = self.mulk(opa, 0.5);
        let f2 = self.mul(f, f);
        let af2 = self.mul(a, f2);
        let inner = self.sub(half, af2);
        let var = self.mul(oma, inner);
        (mean, self.root(var))
    }
    /// `sqrt(max(v, 0))`.
    pub fn root(&mut self, v: NodeId) -> NodeId {
        let z = self.k(0.0, self.ty(v));
        let v = self.call(Op::Max, vec![v, z]);
        self.call1(Op::Sqrt, v)
    }
    /// `sqrt(p (1 - p))`: the deviation of a step taken with probability `p`.
    pub fn bernoulli(&mut self, p: NodeId) -> NodeId {
        let one = self.k(1.0, self.ty(p));
        let q = self.sub(one, p);
        let v = self.mul(p, q);
        self.root(v)
    }
    /// `E max(Y, 0)` and its deviation, from `E relu(Y)^2 = (m^2 + s^2)
    /// Phi(m/s) + m s phi(m/s)`.
    pub fn relu_moments(&mut self, m: NodeId, s: NodeId) -> (NodeId, NodeId) {
        let sp = self.positive(s);
        let z = self.div(m, sp);
        let cdf = self.cdf(z);
        let pdf = self.pdf(z);
        let a = self.mul(m, cdf);
        let b = self.mul(s, pdf);
        let mean = self.addn(a, b);
        let m2 = self.mul(m, m);
        let s2 = self.mul(s, s);
        let q = self.addn(m2, s2);
        let q = self.mul(q, cdf);
        let ms = self.mul(m, s);
        let ms = self.mul(ms, pdf);
        let second = self.addn(q, ms);
        let mean2 = self.mul(mean, mean);
        let var = self.sub(second, mean2);
        (mean, self.root(var))
    }
    /// `E f(X)` and the deviation of `f(X)` for an `f` that is constant
    /// outside `[lo, hi]` (`spline`'s clamped `t`, `smoothstep`): the
    /// masses of the two tails at `f(lo)` and `f(hi)`, and the inside by
    /// 6-point Gauss-Legendre quadrature of `f` times the normal density
    /// on each side of the mean, over `[lo, hi]` cut to within `5 s` of
    /// it, so that a narrow Gaussian and a wide one are both resolved
    /// (for a smooth `f` the error is below 4e-6 a side: a half normal
    /// over five deviations).
    #[allow(clippy::too_many_arguments)]
    pub fn clamped(
        &mut self,
        op: Op,
        args: &[NodeId],
        k: usize,
        lo: NodeId,
        hi: NodeId,
        s: NodeId,
        out: Type,
    ) -> (NodeId, NodeId) {
        let m = args[k];
        let f = Type::Float;
        let sp = self.positive(s);
        let reach = self.mulk(sp, 5.0);
        let below = self.sub(m, reach);
        let above = self.addn(m, reach);
        let a = self.call(Op::Max, vec![lo, below]);
        let b = self.call(Op::Min, vec![hi, above]);
        // The mean, inside [a, b]: the two panels [a, c] and [c, b].
        let c = self.call(Op::Max, vec![m, a]);
        let c = self.call(Op::Min, vec![c, b]);
        let zero = self.k(0.0, f);
        let at = |this: &mut Self, t: NodeId| {
            let mut shifted = args.to_vec();
            shifted[k] = t;
            this.add(Node::Call(op, shifted), out)
        };
        // The tails.
        let dl = self.sub(lo, m);
        let p_lo = self.prob(dl, s);
        let dh = self.sub(m, hi);
        let p_hi = self.prob(dh, s);
        let f_lo = at(self, lo);
        let f_hi = at(self, hi);
        let pl = self.splat(p_lo, out);
        let ph = self.splat(p_hi, out);
        let a1 = self.mul(f_lo, pl);
        let b1 = self.mul(f_hi, ph);
        let mut mean = self.addn(a1, b1);
        let fl2 = self.mul(f_lo, f_lo);
        let fh2 = self.mul(f_hi, f_hi);
        let a2 = self.mul(fl2, pl);
        let b2 = self.mul(fh2, ph);
        let mut second = self.addn(a2, b2);
        for (from, to) in [(a, c), (c, b)] {
            let width = self.sub(to, from);
            let width = self.call(Op::Max, vec![width, zero]);
            let mid = self.addn(from, to);
            let mid = self.mulk(mid, 0.5);
            let half = self.mulk(width, 0.5);
            for (x, w) in GAUSS_LEGENDRE {
                let off = self.mulk(half, x);
                let t = self.addn(mid, off);
                let d = self.sub(t, m);
                let z = self.div(d, sp);
                let dens = self.pdf(z);
                let dens = self.div(dens, sp);
                let wt = self.mul(dens, half);
                let wt = self.mulk(wt, w);
                let wt = self.splat(wt, out);
                let ft = at(self, t);
                let term = self.mul(ft, wt);
                mean = self.addn(mean, term);
                let term2 = self.mul(term, ft);
                second = self.addn(second, term2);
            }
        }
        let m2 = self.mul(mean, mean);
        let var = self.sub(second, m2);
        (mean, self.root(var))
    }

    /// `E f(X)` and the deviation of `f(X)` by Gauss-Hermite quadrature
    /// over operand `k` of `op` (with `args[k]` the mean).
    pub fn hermite(&mut self, op: Op, args: &[NodeId], k: usize, s: NodeId, out: Type) -> (NodeId, NodeId) {
        let m = args[k];
        let mut mean: Option<NodeId> = None;
        let mut second: Option<NodeId> = None;
        for (x, w) in GAUSS_HERMITE {
            let mut shifted = args.to_vec();
            let off = self.mulk(s, x);
            shifted[k] = self.addn(m, off);
            let f = self.add(Node::Call(op, shifted), out);
            let wf = self.mulk(f, w);
            let wf2 = self.mul(wf, f);
            mean = Some(match mean {
                None => wf,
                Some(a) => self.addn(a, wf),
            });
            second = Some(match second {
                None => wf2,
                Some(a) => self.addn(a, wf2),
            });
        }
        let (mean, second) = (mean.expect("five points"), second.expect("five points"));
        let m2 = self.mul(mean, mean);
        let var = self.sub(second, m2);
        (mean, self.root(var))
    }
}
