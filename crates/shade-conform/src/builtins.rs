//! Every overload of the built-in table on the case grid.
//!
//! Each overload becomes one surface (a vec4 result two: `xyz` and `w`)
//! that calls it on arguments read from the shading point (see
//! [`crate::points::arg`]) and returns the result as the radiance of an
//! `emission`: `float r` as `color(r, 0, 0)`, `vec2 r` as
//! `color(r.x, r.y, 0)`, `vec3` as `color(r)`; materials are returned as
//! they are. The surfaces of one built-in name share a module, so one job
//! runs them all.
//!
//! # The bound
//!
//! Every run gets the same f32 inputs, and the f64 reference is evaluated
//! at those very inputs, so the error is the implementation's own. For
//! point `x`, component `c`, the bound is
//!
//! ```text
//! K * sens(x) + own(x)
//! ```
//!
//! - `sens(x)` = sum over the scalar inputs `x_i` the case reads of
//!   max(|f(x + ulp(x_i) e_i) - f(x)|, |f(x - ulp(x_i) e_i) - f(x)|), with
//!   `f` the f64 interpreter: the local Lipschitz constant times one ulp of
//!   each input (it is a jump where `x` is within an ulp of a
//!   discontinuity of `floor`, `step`, `mod`, a checker edge).
//!   `K` = [`K_SENS`] = 4 covers the f32 roundings of intermediates that
//!   act as input roundings: argument reduction of `sin` (error below one
//!   ulp of `x`), the 2.5-ulp division of WGSL in `mod` and `smoothstep`.
//! - `own(x)` is the operation's own error, from WGSL's accuracy table
//!   (numerics notes) or from the kernel's analysis; each case states it
//!   ([`Case::source`]).
//!
//! A run passes where its value is within the bound of the f64 value at
//! `x`, or at `x` with subnormal inputs flushed to zero, or raised to the
//! smallest normal 2^-126: WGSL allows subnormals to be flushed, and
//! `pow` clamps its base to 2^-126. NaN and Inf: the GPU's flags
//! (exponent bits all ones, tested in the shader) and the f32 interpreter's
//! values must have none.

use std::sync::Arc;

use shade_eval::kernels::texture::Texture;
use shade_eval::{ShadingPoint, SlotTextures};
use shade_ir::builtins::{Lowering, table};
use shade_ir::{Op, Type};
use shade_job::Runner;

use crate::points::{arg, arg_points, frame_points, r32, values};
use crate::{Lighting, Probe, SurfaceEnv, check_text, eval_f64, surfaces, ulp32};

/// Multiplier of the sensitivity term (see the module's documentation).
pub const K_SENS: f64 = 4.0;

/// f32 unit roundoff, 2^-24.
const U: f64 = 1.0 / 16777216.0;

type Pt = ShadingPoint<f64>;
pub type Own = Arc<dyn Fn(&Pt, usize, f64) -> f64 + Send + Sync>;

/// Which inputs a case's sensitivity perturbs (indices of [`scalar`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Inputs {
    /// `P`, `Po`, `Ng`, `uv`, `time`: the argument sources.
    Args,
    /// `P`, `dPdx`, `dPdy`: a filtered built-in.
    Filter,
    /// `P`, `Po`, `N`, `T`, `B`, `I`, `dPdu`, `dPdv`: shading.
    Frame,
    /// Every input of the shading point (a generated program).
    All,
}

impl Inputs {
    fn indices(self) -> Vec<usize> {
        match self {
            Inputs::Args => (0..6).chain(9..14).chain([23]).collect(),
            Inputs::Filter => (0..3).chain(24..30).collect(),
            Inputs::Frame => (0..9).chain(14..23).chain(34..40).collect(),
            Inputs::All => (0..SCALARS).collect(),
        }
    }
}

/// Scalar input `k` of a shading point (40 of them: the components of
/// every global, in `shade_ir::SHADING_POINT` order).
pub fn scalar(p: &mut Pt, k: usize) -> &mut f64 {
    let mut k = k.min(SCALARS - 1);
    for g in shade_ir::Global::ALL {
        if k < g.components() {
            return p.component_mut(g, k);
        }
        k -= g.components();
    }
    unreachable!("k < SCALARS")
}

/// How many scalar inputs a shading point has.
pub const SCALARS: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < shade_ir::SHADING_POINT.len() {
        n += match shade_ir::SHADING_POINT[i].ty {
            Type::Float => 1,
            Type::Vec2 => 2,
            _ => 3,
        };
        i += 1;
    }
    n
};

/// Maps every scalar input of `p` through `f`.
pub fn map_point(p: &Pt, f: impl Fn(f64) -> f64) -> Pt {
    let mut q = *p;
    for k in 0..SCALARS {
        let s = scalar(&mut q, k);
        *s = f(*s);
    }
    q
}

const MIN_NORMAL: f64 = 1.1754943508222875e-38;

fn flush(x: f64) -> f64 {
    if x.abs() < MIN_NORMAL { 0.0 * x.signum() } else { x }
}

fn raise(x: f64) -> f64 {
    if x != 0.0 && x.abs() < MIN_NORMAL { MIN_NORMAL.copysign(x) } else { x }
}

/// One surface of a probe: a built-in overload (or a part of its result).
#[derive(Clone)]
pub struct Case {
    /// The overload's signature (with a note for parts and variants).
    pub name: String,
    /// Statements of the surface body.
    pub body: String,
    /// Result components compared (1 to 3).
    pub width: usize,
    /// Offset of the first compared component in the built-in's result
    /// (3 for the `w` part of a vec4).
    pub offset: usize,
    pub inputs: Inputs,
    /// Component 0 is periodic with period 1 (the u of a wrapping mapping):
    /// errors are measured modulo 1.
    pub periodic: bool,
    pub own: Own,
    /// Where `own` comes from.
    pub source: String,
    /// Sensitivity to the rounding of intermediate values, per point and
    /// component, added to the inputs' (a generated program's perturbation
    /// sites, see [`crate::corpus::Gen::perturbing`]).
    pub sites: Option<Arc<Vec<[f64; 3]>>>,
}

/// The cases of one built-in name: one module, one job.
pub struct Group {
    pub name: String,
    pub cases: Vec<Case>,
    pub points: Vec<Pt>,
    /// Extra surface parameters (texture declarations).
    pub params: String,
    pub textures: Vec<SlotTextures>,
    pub projectors: Vec<shade_eval::kernels::mapping::Mat4<f64>>,
}

fn own(f: impl Fn(&Pt, usize, f64) -> f64 + Send + Sync + 'static) -> Own {
    Arc::new(f)
}

fn arg_expr(k: usize, ty: Type) -> String {
    let (v, w) = [("P", "time"), ("Po", "uv.x"), ("Ng", "uv.y")][k];
    match ty {
        Type::Float => format!("{v}.x"),
        Type::Vec2 => format!("{v}.xy"),
        Type::Vec3 => v.to_string(),
        Type::Color => format!("color({v})"),
        Type::Vec4 => format!("vec4({v}, {w})"),
        _ => unreachable!("not a numeric argument type"),
    }
}

fn width(ty: Type) -> usize {
    match ty {
        Type::Float => 1,
        Type::Vec2 => 2,
        Type::Vec3 | Type::Color | Type::Material => 3,
        Type::Vec4 => 4,
        _ => 0,
    }
}

/// Surface bodies returning `expr` of type `ty` as radiance; a vec4 gives
/// two (`xyz`, then `w`).
pub(crate) fn wrap(expr: &str, ty: Type) -> Vec<(String, usize, usize)> {
    let t = |s: &str| format!("{} r = {expr};\n    return {s};", ty.name());
    match ty {
        Type::Float => vec![(t("emission(color(r, 0.0, 0.0))"), 1, 0)],
        Type::Vec2 => vec![(t("emission(color(r.x, r.y, 0.0))"), 2, 0)],
        Type::Vec3 => vec![(t("emission(color(r))"), 3, 0)],
        Type::Color => vec![(t("emission(r)"), 3, 0)],
        Type::Vec4 => vec![(t("emission(color(r.xyz))"), 3, 0), (t("emission(color(r.w, 0.0, 0.0))"), 1, 3)],
        Type::Material => vec![(format!("return {expr};"), 3, 0)],
        _ => unreachable!("not a value type"),
    }
}

fn cases_for(sig: &str, expr: &str, ty: Type, inputs: Inputs, own: Own, source: &str) -> Vec<Case> {
    wrap(expr, ty)
        .into_iter()
        .map(|(body, width, offset)| Case {
            name: if ty == Type::Vec4 {
                format!("{sig} [{}]", if offset == 0 { "xyz" } else { "w" })
            } else {
                sig.into()
            },
            body,
            width,
            offset,
            inputs,
            periodic: false,
            own: own.clone(),
            source: source.into(),
            sites: None,
        })
        .collect()
}

fn periodic(mut cases: Vec<Case>) -> Vec<Case> {
    for c in &mut cases {
        c.periodic = true;
    }
    cases
}

/// Steps of bump's forward difference at `p` along u and v
/// (shade_ir::deriv: half the uv footprint, at least 1e-4, and at least
/// 2^-16 max|P_i| / |dP/du|, that term at most 1).
pub fn bump_steps(p: &Pt) -> [f64; 2] {
    let pm = p.p.x.abs().max(p.p.y.abs()).max(p.p.z.abs());
    let rel = |d: f64| (pm * shade_ir::deriv::BUMP_STEP_REL / d.max(1e-30)).min(1.0);
    [
        (0.5 * (p.duvdx.x.abs() + p.duvdy.x.abs())).max(1e-4).max(rel(p.dpdu.length())),
        (0.5 * (p.duvdx.y.abs() + p.duvdy.y.abs())).max(1e-4).max(rel(p.dpdv.length())),
    ]
}

/// Error of bump's tilted normal when the height has f32 error `eh` and
/// Lipschitz constant `lh` (per unit of P), with `amount`: the forward
/// difference over step h of the height at P + h dPdu, which f32 rounds to
/// within ulp(|P|), is off by (2 eh + lh ulp(|P|)) / h; times amount over
/// |dPdu| it tilts the unit normal by that much (at most 2). The larger of
/// the u and v directions.
pub fn bump_err(p: &Pt, eh: f64, lh: f64, amount: f64) -> f64 {
    let [hu, hv] = bump_steps(p);
    let pm = p.p.x.abs().max(p.p.y.abs()).max(p.p.z.abs());
    let du = (hu * p.dpdu.length()).min(hv * p.dpdv.length()).max(1e-30);
    (amount * (2.0 * eh + lh * ulp32(pm)) / du).min(2.0)
}

fn log2_err(x: f64) -> f64 {
    if (0.5..=2.0).contains(&x) { 2f64.powi(-21) } else { 3.0 * ulp32(x.log2()) }
}

/// WGSL's bound on `pow(x, y)` with result `r`, inherited from
/// `exp2(y log2 x)`: |y| ln 2 err(log2 x) + (3 + 2 |y log2 x|) ULP, relative,
/// plus 2 ulp of the result (one ulp where x <= 0, which the back end
/// guards).
pub fn pow_own(x: f64, y: f64, r: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return ulp32(r);
    }
    let z = (y * x.log2()).abs();
    r.abs() * (y.abs() * std::f64::consts::LN_2 * log2_err(x) + (3.0 + 2.0 * z) * 2.0 * U) + 2.0 * ulp32(r)
}

/// The operation's own bound for a componentwise built-in.
fn componentwise_own(op: Op) -> Option<(Own, &'static str)> {
    let a = |p: &Pt, k: usize, c: usize| arg(p, k, c);
    Some(match op {
        Op::Abs
        | Op::Floor
        | Op::Ceil
        | Op::Fract
        | Op::Sign
        | Op::Saturate
        | Op::Min
        | Op::Max
        | Op::Step
        | Op::Clamp => (own(|_, _, r| 0.5 * ulp32(r)), "exact in f32 (WGSL: correctly rounded); 0.5 ulp of the result"),
        Op::Sqrt => (own(|_, _, r| 5.0 * ulp32(r)), "WGSL: inherited from 1/inverseSqrt: 2 + 2.5 ULP, 5 ulp"),
        Op::Erf | Op::Erfc => (
            own(|_, _, r| 2.5e-7 * r.abs() + 3e-8 + 4.0 * ulp32(r)),
            "the library's erfcc fit: relative 1.2e-7 (2.5e-7 with f32 rounding), erf's series below |x| = 0.5",
        ),
        Op::InverseSqrt => (own(|_, _, r| 2.0 * ulp32(r)), "WGSL: inverseSqrt 2 ULP"),
        Op::Exp | Op::Exp2 => (
            own(move |p, c, r| (3.0 + 2.0 * a(p, 0, c).abs()) * ulp32(r) + ulp32(r)),
            "WGSL: exp, exp2 3 + 2|x| ULP (+1 ulp: exp's scaling by log2 e)",
        ),
        Op::Log | Op::Log2 => (
            own(move |p, c, r| {
                let x = a(p, 0, c);
                if (0.5..=2.0).contains(&x) { 2f64.powi(-21) } else { 3.0 * ulp32(r) + ulp32(r) }
            }),
            "WGSL: log, log2 absolute 2^-21 on [0.5, 2], 3 ULP elsewhere (+1 ulp: log's scaling)",
        ),
        Op::Sin | Op::Cos => (
            own(|_, _, r| 2f64.powi(-11) + ulp32(r)),
            "WGSL: absolute 2^-11 on [-pi, pi]; the f32 reduction to it is in K sens",
        ),
        Op::Tan => (
            own(|_, _, r| 2.0 * 2f64.powi(-11) * (1.0 + r * r) + 3.0 * ulp32(r)),
            "inherited from sin / cos (WGSL): 2^-11 each, times d tan = 1 + tan^2, + 2.5 ULP division",
        ),
        Op::Asin | Op::Acos => (
            own(|_, _, r| 4096.0 * ulp32(r) + 2f64.powi(-11)),
            "WGSL: inherited from atan2(x, sqrt(1 - x^2)): 4096 ULP + sqrt of 1 - x^2's rounding (< 2^-11)",
        ),
        Op::Atan | Op::Atan2 => (own(|_, _, r| 4096.0 * ulp32(r) + 1e-30), "WGSL: atan, atan2 4096 ULP"),
        Op::Radians | Op::Degrees => {
            (own(|_, _, r| 1.5 * ulp32(r)), "correctly rounded product with f32(pi/180): 0.5 ulp + constant's 0.5 ulp")
        }
        Op::Pow => (
            own(move |p, c, r| pow_own(a(p, 0, c), a(p, 1, c), r)),
            "WGSL: inherited from exp2(y log2 x): |y| ln2 err(log2 x) + (3 + 2|y log2 x|) ULP, relative",
        ),
        Op::Mod => (
            own(move |p, c, r| {
                let (x, y) = (a(p, 0, c), a(p, 1, c));
                let q = if y != 0.0 { x / y } else { 0.0 };
                ulp32(x) + ulp32(r) + y.abs() * 3.0 * ulp32(q)
            }),
            "x - y floor(x / y): WGSL division 2.5 ULP of x/y times |y|, + ulp(x) cancellation",
        ),
        Op::Mix => (
            own(move |p, c, r| {
                let (x, y, t) = (a(p, 0, c), a(p, 1, c), a(p, 2, c));
                ulp32(1.0 - t) * x.abs() + ulp32(x * (1.0 - t)) + ulp32(y * t) + ulp32(r)
            }),
            "a (1 - t) + b t in f32: rounding of 1 - t times |a|, of the two products and of the sum",
        ),
        Op::Smoothstep => (
            own(move |p, c, _| {
                let (e0, e1, x) = (a(p, 0, c), a(p, 1, c), a(p, 2, c));
                let u = if e1 != e0 { ((x - e0) / (e1 - e0)).clamp(0.0, 1.0) } else { 0.0 };
                1.5 * u * 10.0 * U + 4.0 * U
            }),
            "u = (x - e0)/(e1 - e0): 2 roundings + WGSL division 2.5 ULP (<= 10 u relative); d/du = 1.5",
        ),
        _ => return None,
    })
}

fn geometry_own(op: Op, n: usize) -> Option<(Own, &'static str)> {
    let nf = n as f64;
    Some(match op {
        Op::Length => (own(|_, _, r| 12.0 * ulp32(r)), "scaled by the largest component, dot, WGSL sqrt 5 ULP: 12 ulp"),
        Op::Distance => (
            own(move |p, _, r| 12.0 * ulp32(r) + (0..n).map(|c| ulp32(arg(p, 0, c) - arg(p, 1, c))).sum::<f64>()),
            "length(a - b): 12 ulp + the rounding of a - b",
        ),
        Op::Dot => (
            own(move |p, _, r| {
                (nf + 1.0) * U * (0..n).map(|c| (arg(p, 0, c) * arg(p, 1, c)).abs()).sum::<f64>() + ulp32(r)
            }),
            "sum of n products, correctly rounded: (n + 1) u sum |a_i b_i|",
        ),
        Op::Normalize => {
            (own(|_, _, _| 16.0 * U), "unit result: scaling, length (12 ulp), WGSL division 2.5 ULP: 16 u")
        }
        _ => return None,
    })
}

fn reflect_own(p: &Pt, _c: usize, _r: f64) -> f64 {
    let i = (0..3).map(|c| arg(p, 0, c).abs()).fold(0.0, f64::max);
    48.0 * U * i
}

fn cross_own(p: &Pt, c: usize, r: f64) -> f64 {
    let (j, k) = ((c + 1) % 3, (c + 2) % 3);
    2.0 * U * ((arg(p, 0, j) * arg(p, 1, k)).abs() + (arg(p, 0, k) * arg(p, 1, j)).abs()) + ulp32(r)
}

const NOISE_OWN: f64 = 1e-5;

/// The texture of the `sample` cases: 16 x 8, smooth colour ramps.
pub fn test_texture() -> Texture {
    let (w, h) = (16usize, 8usize);
    let mut data = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let (s, t) = (i as f32 / w as f32, j as f32 / h as f32);
            data.extend([0.5 + 0.4 * (std::f32::consts::TAU * s).sin(), t, 0.25 + 0.5 * s * t, 1.0]);
        }
    }
    Texture::from_rgba_f32(w, h, &data).expect("valid texture")
}

/// Largest difference of neighbouring texels of [`test_texture`] (linear).
const TEX_STEP: f64 = 0.16;

/// Points for filtered built-ins: every value as P (and P / 2, P * 3 in the
/// other components) with footprints dPdx = (w, w/2, 0), dPdy = (0, w/4, w).
pub fn filter_points() -> Vec<Pt> {
    let mut out = Vec::new();
    for v in values() {
        for w in [0.0, 1e-40, 1e-4, 0.01, 0.5, 1e4] {
            let p = Pt {
                p: shade_eval::kernels::vec::V3::new(v, r32(v * 0.5), r32(v * 3.0 + 0.25)),
                dpdx: shade_eval::kernels::vec::V3::new(w, r32(0.5 * w), 0.0),
                dpdy: shade_eval::kernels::vec::V3::new(0.0, r32(0.25 * w), r32(w)),
                ..Pt::default()
            };
            out.push(p);
        }
    }
    out
}

/// The largest |argument| an operation is run on, where it has a limit: the
/// products and sums inside `mix`, `dot`, `cross`, ... overflow for larger
/// arguments (WGSL gives no accuracy for an intermediate that overflows),
/// and fBm multiplies its point by lacunarity^i (2^39 with 40 octaves).
pub fn domain_limit(name: &str) -> Option<f64> {
    match name {
        "mix" | "smoothstep" | "dot" | "cross" | "reflect" | "planar" | "mod" | "distance" | "layer" | "spline" => {
            Some(1e18)
        }
        "fbm" | "turbulence" => Some(1e10),
        _ => None,
    }
}

fn in_domain(name: &str, p: &Pt) -> bool {
    let Some(l) = domain_limit(name) else { return true };
    let mut q = *p;
    (0..40).all(|k| scalar(&mut q, k).abs() <= l)
}

fn add_to(groups: &mut Vec<Group>, name: &str, case: Vec<Case>, points: Vec<Pt>) {
    let points: Vec<Pt> = points.into_iter().filter(|p| in_domain(name, p)).collect();
    if let Some(g) = groups.iter_mut().find(|g| g.name == name && g.params.is_empty() && g.points == points) {
        g.cases.extend(case);
    } else {
        groups.push(Group {
            name: name.into(),
            cases: case,
            points,
            params: String::new(),
            textures: Vec::new(),
            projectors: Vec::new(),
        });
    }
}

/// Every group, in table order of the names.
pub fn groups() -> Vec<Group> {
    let mut groups: Vec<Group> = Vec::new();
    macro_rules! add {
        ($($a:expr),* $(,)?) => { add_to(&mut groups, $($a),*) };
    }
    let mut special = Vec::new();
    for o in table() {
        if o.lowering == Lowering::Internal {
            continue;
        }
        let sig = o.signature();
        let tys: Vec<Type> = o.params.iter().filter(|p| !p.implicit).map(|p| p.ty).collect();
        let numeric = tys.iter().all(|t| width(*t) > 0 && *t != Type::Material);
        if o.lowering == Lowering::Direct && numeric && tys.len() <= 3 {
            let args: Vec<String> = tys.iter().enumerate().map(|(k, t)| arg_expr(k, *t)).collect();
            let call = format!("{}({})", o.name, args.join(", "));
            let n = width(tys[0]);
            let found = componentwise_own(o.op).or_else(|| geometry_own(o.op, n)).or_else(|| match o.op {
                Op::Cross => Some((own(cross_own), "two products and a difference, each correctly rounded")),
                Op::Reflect => Some((own(reflect_own), "i - 2 dot(n', i) n' with n' normalized: 48 u |i|")),
                Op::Luminance => Some((own(|_, _, r| 4.0 * U * r.abs().max(1.0)), "3-term dot with constants: 4 u")),
                Op::Noise => Some((own(|_, _, _| NOISE_OWN), "kernels/noise.rs: f32 arithmetic 134 u")),
                Op::VNoise => Some((
                    own(
                        |p, _, _| {
                            if p.p.x.abs().max(p.p.y.abs()).max(p.p.z.abs()) >= 4194304.0 { 2.0 } else { NOISE_OWN }
                        },
                    ),
                    "1e-5 as noise; from |p| = 2^22 on the decorrelating offsets round away in f32: the range, 2",
                )),
                Op::UNoise => Some((own(|_, _, _| 0.5 * NOISE_OWN), "0.5 + 0.5 noise")),
                _ => None,
            });
            if let Some((own, source)) = found {
                let arity = if matches!(o.op, Op::Noise | Op::UNoise | Op::VNoise) { 2 } else { tys.len() };
                add!(o.name, cases_for(&sig, &call, o.ret, Inputs::Args, own, source), arg_points(arity));
                continue;
            }
        }
        special.push(o);
    }
    // The rest, one by one.
    for o in special {
        let sig = o.signature();
        let ar = |k| arg_points(k);
        match (o.op, o.lowering) {
            (Op::Fbm | Op::Turbulence, _) => {
                let p = arg_expr(0, o.params[0].ty);
                for (oct, note) in [("", ""), (", 40", " [40 octaves]")] {
                    let mut c = cases_for(
                        &format!("{sig}{note}"),
                        &format!("{}({p}{oct})", o.name),
                        Type::Float,
                        Inputs::Args,
                        own(|_, _, _| 2.0 * NOISE_OWN),
                        "sum of gain^i noise: 2 x noise's 1e-5 (lacunarity 2 scales exactly)",
                    );
                    add!(o.name, std::mem::take(&mut c), ar(2));
                }
                // With a footprint: the octave count comes from log2 of it.
                let c = cases_for(
                    &format!("{sig} [footprint]"),
                    &format!("{}({p})", o.name),
                    Type::Float,
                    Inputs::Filter,
                    own(|_, _, _| 2.0 * NOISE_OWN + 2.5 * 2f64.powi(-21)),
                    "2e-5 + fade smoothstep(fract(n)) slope 2.5 x WGSL log2 2^-21",
                );
                add!(&format!("{} footprint", o.name), c, filter_points());
            }
            (Op::Filterwidth, _) => {
                let c = cases_for(
                    &sig,
                    &format!("filterwidth({})", arg_expr(0, o.params[0].ty)),
                    Type::Float,
                    Inputs::Filter,
                    own(|_, _, r| 2.0 * ulp32(r)),
                    "|dx| + |dy|, maximum: two roundings",
                );
                add!("filterwidth", c, filter_points());
            }
            (Op::Checker, Lowering::Direct) => {
                let c = cases_for(
                    &sig,
                    &format!("checker({})", arg_expr(0, o.params[0].ty)),
                    Type::Float,
                    Inputs::Filter,
                    own(|p, _, _| {
                        let x = p.p.x.abs().max(p.p.y.abs()).max(p.p.z.abs());
                        let w = (p.dpdx.x.abs() + p.dpdy.x.abs()).max(1e-30);
                        (8.0 * (ulp32(x) + ulp32(w)) / w).min(1.0) + 1e-6
                    }),
                    "box filter (p +- w/2) cancels: 8 ulp(|p|) / w, at most 1",
                );
                add!("checker", c, filter_points());
            }
            (_, Lowering::CheckerMix) => {
                let (a, b) = match o.ret {
                    Type::Float => ("0.25", "0.75"),
                    Type::Color => ("color(0.1, 0.2, 0.3)", "color(0.9)"),
                    _ => ("emission(color(0.2))", "emission(color(0.8, 0.4, 0.1))"),
                };
                let c = cases_for(
                    &sig,
                    &format!("checker({}, {a}, {b})", arg_expr(0, o.params[0].ty)),
                    o.ret,
                    Inputs::Filter,
                    own(|p, _, _| {
                        let x = p.p.x.abs().max(p.p.y.abs()).max(p.p.z.abs());
                        let w = (p.dpdx.x.abs() + p.dpdy.x.abs()).max(1e-30);
                        (8.0 * (ulp32(x) + ulp32(w)) / w).min(1.0) + 1e-6
                    }),
                    "mix(a, b, checker): checker's bound times |b - a| <= 1",
                );
                add!("checker", c, filter_points());
            }
            (Op::BrickMortar | Op::BrickId, _) => {
                let call = if o.op == Op::BrickMortar { "brick_mortar(P.xy)" } else { "brick_id(P.xy)" };
                let c = cases_for(
                    &sig,
                    call,
                    o.ret,
                    Inputs::Filter,
                    own(|p, _, _| {
                        let w = (p.dpdx.x.abs() + p.dpdy.x.abs()).max(1e-30);
                        (8.0 * ulp32(p.p.x.abs().max(p.p.y.abs())) / w).min(1.0) + 1e-6
                    }),
                    "floor and a filtered step: 8 ulp(|st|) / w, at most 1",
                );
                add!(o.name, c, filter_points());
            }
            (Op::Sample | Op::SampleNormal | Op::SampleData, _) => {
                let mut cs = Vec::new();
                for w in ["repeat", "clamp", "mirror"] {
                    cs.extend(cases_for(
                        &format!("{sig} [{w}]"),
                        &format!("{}(tex, P.xy, {w})", o.name),
                        o.ret,
                        Inputs::Filter,
                        own(|p, _, _| {
                            let s = p.p.x.abs().max(p.p.y.abs());
                            2.0 * TEX_STEP * 16.0 * (ulp32(s) + ulp32(s * 16.0))
                                + 4.0 * TEX_STEP * 2f64.powi(-21)
                                + 1e-6
                        }),
                        "bilinear in f32: texel step x 16 x 2 ulp of s; trilinear weight from WGSL log2 2^-21",
                    ));
                }
                let tex = Arc::new(test_texture());
                groups.push(Group {
                    name: o.name.into(),
                    cases: cs,
                    points: filter_points(),
                    params: "texture tex = \"ramp.png\"".into(),
                    textures: vec![SlotTextures { srgb: Some(tex.clone()), linear: Some(tex) }],
                    projectors: Vec::new(),
                });
            }
            (Op::Planar, _) => add!(
                "planar",
                cases_for(
                    &sig,
                    "planar(P, Po, Ng)",
                    Type::Vec2,
                    Inputs::Args,
                    own(|p, c, r| {
                        4.0 * U * (0..3).map(|k| (arg(p, 0, k) * arg(p, 1 + c, k)).abs()).sum::<f64>() + ulp32(r)
                    }),
                    "two dot products: 4 u sum |p_i u_i|",
                ),
                ar(3),
            ),
            (Op::Cylindrical | Op::Spherical, _) => add!(
                o.name,
                periodic(cases_for(
                    &sig,
                    &format!("{}(P)", o.name),
                    Type::Vec2,
                    Inputs::Args,
                    own(|p, _, r| 4096.0 * ulp32(std::f64::consts::PI) / std::f64::consts::PI
                        + 2.0 * ulp32(r)
                        + 12.0 * U * p.p.y.abs().min(1.0)),
                    "WGSL atan2 / acos 4096 ULP of pi, over pi; u modulo 1",
                )),
                ar(2),
            ),
            (Op::Project, _) => {
                let c = cases_for(
                    &sig,
                    "project(P, \"slide\")",
                    Type::Vec3,
                    Inputs::Args,
                    own(|_, _, r| 4.0 * ulp32(r) + 1e-6),
                    "x / w, WGSL division 2.5 ULP; w > epsilon tested in f32 (in K sens)",
                );
                groups.push(Group {
                    name: "project".into(),
                    cases: c,
                    points: ar(2),
                    params: String::new(),
                    textures: Vec::new(),
                    projectors: vec![[
                        [1.0, 0.0, 0.0, 0.0],
                        [0.0, 1.0, 0.0, 0.0],
                        [0.0, 0.0, 1.0, 0.0],
                        [0.0, 0.0, -1.0, 0.0],
                    ]],
                });
            }
            (Op::TangentSpace | Op::ObjectSpace, _) => add!(
                o.name,
                cases_for(
                    &sig,
                    &format!("{}(Po)", o.name),
                    Type::Vec3,
                    Inputs::Frame,
                    own(|_, _, _| 32.0 * U),
                    "a frame product and a normalize: 32 u (unit result)",
                ),
                frame_points(),
            ),
            (Op::Bump, _) => {
                let mut cs = cases_for(
                    &format!("{sig} [noise]"),
                    "bump(noise(P * 3.0), 0.5)",
                    Type::Vec3,
                    Inputs::Frame,
                    own(|p, _, _| 64.0 * U + bump_err(p, NOISE_OWN, 3.0 * 10.0, 0.5)),
                    "64 u + f32 forward difference: 0.5 (2e-5 + 30 ulp(|P|)) / (h |dPdu|), at most 2",
                );
                cs.extend(cases_for(
                    &format!("{sig} [linear]"),
                    "bump(P.x * 2.0 + P.y, 1.0)",
                    Type::Vec3,
                    Inputs::Frame,
                    own(|p, _, _| 64.0 * U + bump_err(p, 2.0 * ulp32(p.p.x.abs() * 2.0 + p.p.y.abs()), 3.0, 1.0)),
                    "64 u + f32 forward difference: (2 ulp(h) + 3 ulp(|P|)) / (h |dPdu|), at most 2",
                ));
                add!("bump", cs, frame_points());
            }
            (Op::Phong, _) => {
                let mut cs = Vec::new();
                for q in ["1.0", "60.0", "10000.0", "1000000.0", "10000000.0"] {
                    cs.extend(cases_for(
                        &format!("{sig} [q = {q}]"),
                        &format!("phong(ka: color(0.1), kd: color(0.5, 0.4, 0.3), ks: color(0.4), q: {q}, normal: N)"),
                        Type::Material,
                        Inputs::Frame,
                        own(|_, _, r| 3e-5 * r.abs() + 1e-6),
                        "WGSL pow: (3 + 2|q log2 c|) ULP <= 3e-5 relative while the lobe is above 2^-126",
                    ));
                }
                add!("phong", cs, frame_points());
            }
            (Op::Emission, _) => add!(
                "emission",
                cases_for(&sig, "emission(color(P))", Type::Material, Inputs::Args, own(|_, _, _| 0.0), "exact"),
                ar(1),
            ),
            (Op::MixMaterial | Op::Mix, Lowering::Direct | Lowering::Layer) => {
                let (a, b) = match o.params[0].ty {
                    Type::Float => ("P.x".to_string(), "Po.x".to_string()),
                    Type::Color => ("color(P)".into(), "color(Po)".into()),
                    _ => ("emission(color(P))".into(), "emission(color(Po))".into()),
                };
                add!(
                    o.name,
                    cases_for(
                        &sig,
                        &format!("{}({a}, {b}, Ng.x)", o.name),
                        o.ret,
                        Inputs::Args,
                        own(|p, c, r| {
                            let (x, y, t) = (arg(p, 0, c), arg(p, 1, c), p.ng.x);
                            ulp32(y - x) * t.abs() + ulp32((y - x) * t) + ulp32(r) + 2.0 * ulp32(x.abs().max(y.abs()))
                        }),
                        "mix in f32: rounding of b - a (or of (1 - t) a + t b) times |t|, of the products and sum",
                    ),
                    ar(3),
                );
            }
            (Op::Spline, _) => {
                let call = if o.ret == Type::Float {
                    "spline(P.x, Po.x, Po.y, Po.z, Ng.x)"
                } else {
                    "spline(P.x, color(Po), color(Ng), color(Po.yzx), color(Ng.zxy))"
                };
                add!(
                    "spline",
                    cases_for(
                        &sig,
                        call,
                        o.ret,
                        Inputs::Args,
                        own(|p, _, r| {
                            let k = [p.po.x, p.po.y, p.po.z, p.ng.x, p.ng.y, p.ng.z]
                                .iter()
                                .fold(0.0f64, |m, v| m.max(v.abs()));
                            24.0 * U * k + ulp32(r)
                        }),
                        "Catmull-Rom weights (sum |w| <= 1.3) over 4 knots in f32: 24 u max |k|",
                    ),
                    ar(3),
                );
            }
            _ => panic!("built-in without a conformance case: {sig}"),
        }
    }
    groups
}

/// One case's measurements.
#[derive(Clone, Debug, Default)]
pub struct CaseReport {
    pub name: String,
    pub source: String,
    pub points: usize,
    /// Largest |f32 - f64| (relative where |f64| > 1).
    pub f32_err: f64,
    /// Largest |gpu - f64| (relative where |f64| > 1), if a runner ran.
    pub gpu_err: Option<f64>,
    /// Largest error over its bound (a bound holds where this is <= 1).
    pub f32_ratio: f64,
    pub gpu_ratio: Option<f64>,
    /// Largest error over max(sens, ulp(f64 value)): the error in units of
    /// the output change that one ulp of each input makes (or of one
    /// rounding of the result, where that is larger).
    pub f32_amp: f64,
    pub gpu_amp: Option<f64>,
    /// NaN or Inf results (f32 interpreter, GPU flags).
    pub f32_nonfinite: usize,
    pub gpu_nonfinite: usize,
    /// The worst point, for messages.
    pub worst: String,
}

impl CaseReport {
    pub fn ok(&self) -> bool {
        self.f32_ratio <= 1.0
            && self.gpu_ratio.is_none_or(|r| r <= 1.0)
            && self.f32_nonfinite == 0
            && self.gpu_nonfinite == 0
    }
}

fn program_text(group: &Group) -> String {
    let mut text = String::new();
    for (k, c) in group.cases.iter().enumerate() {
        text.push_str(&format!("surface s{k}({}) {{\n    {}\n}}\n", group.params, c.body));
    }
    text
}

/// The probe of a group.
pub fn probe(group: &Group) -> Result<Probe, String> {
    let program = check_text(&format!("{}.shade", group.name.replace(' ', "_")), &program_text(group))?;
    let envs = program
        .surfaces
        .iter()
        .map(|t| SurfaceEnv {
            params: t.params.iter().map(|p| p.default).collect(),
            textures: if t.textures.is_empty() { Vec::new() } else { group.textures.clone() },
            projectors: if t.projectors.is_empty() { Vec::new() } else { group.projectors.clone() },
        })
        .collect();
    Ok(Probe { label: group.name.clone(), program, envs, lighting: Lighting::default(), points: group.points.clone() })
}

fn rel(err: f64, r: f64) -> f64 {
    err / r.abs().max(1.0)
}

/// Runs one group; one report per case.
pub fn run_group(group: &Group, runner: Option<&mut dyn Runner>) -> Result<Vec<CaseReport>, String> {
    measure(&probe(group)?, &group.cases, runner)
}

/// Runs `probe` (surface `s` is `cases[s]`) and measures each case against
/// its bound.
pub fn measure(probe: &Probe, cases: &[Case], runner: Option<&mut dyn Runner>) -> Result<Vec<CaseReport>, String> {
    let res = crate::run_probe(probe, runner)?;
    let surfaces = surfaces(&probe.program)?;
    let n = probe.points.len();
    let mut reports = Vec::new();
    for (s, case) in cases.iter().enumerate() {
        let env = crate::env_f64(&probe.envs[s], &probe.lighting);
        let alt: Vec<Vec<[f64; 3]>> = [flush as fn(f64) -> f64, raise]
            .iter()
            .map(|f| {
                let pts: Vec<Pt> = probe.points.iter().map(|p| map_point(p, f)).collect();
                eval_f64(&surfaces[s], &env, &pts)
            })
            .collect();
        // Sensitivity: one f64 evaluation per input and direction.
        let mut sens = vec![[0.0f64; 3]; n];
        for k in case.inputs.indices() {
            let mut best = vec![[0.0f64; 3]; n];
            for dir in [1.0, -1.0] {
                let pts: Vec<Pt> = probe
                    .points
                    .iter()
                    .map(|p| {
                        let mut q = *p;
                        let x = scalar(&mut q, k);
                        *x += dir * ulp32(*x);
                        q
                    })
                    .collect();
                let v = eval_f64(&surfaces[s], &env, &pts);
                for i in 0..n {
                    for c in 0..3 {
                        best[i][c] = best[i][c].max((v[i][c] - res.f64[s][i][c]).abs());
                    }
                }
            }
            for i in 0..n {
                for c in 0..3 {
                    sens[i][c] += best[i][c];
                }
            }
        }
        if let Some(extra) = &case.sites {
            for i in 0..n {
                for c in 0..3 {
                    sens[i][c] += extra[i][c];
                }
            }
        }
        let mut rep =
            CaseReport { name: case.name.clone(), source: case.source.clone(), points: n, ..Default::default() };
        let mut worst = (-1.0f64, String::new());
        let mut run = |vals: &[[f64; 3]], who: &str| -> (f64, f64, f64) {
            let (mut err_max, mut ratio_max, mut amp_max) = (0.0f64, 0.0f64, 0.0f64);
            for i in 0..n {
                for c in 0..case.width {
                    let r = res.f64[s][i][c];
                    let got = vals[i][c];
                    let d = |a: f64| {
                        let e = (got - a).abs();
                        if case.periodic && c == 0 { e.min((1.0 - e).abs()) } else { e }
                    };
                    let err = [r, alt[0][i][c], alt[1][i][c]].map(d).into_iter().fold(f64::INFINITY, f64::min);
                    let bound = K_SENS * sens[i][c] + (case.own)(&probe.points[i], c + case.offset, r) + MIN_NORMAL;
                    err_max = err_max.max(rel((got - r).abs(), r));
                    amp_max = amp_max.max(err / sens[i][c].max(ulp32(r)).max(MIN_NORMAL));
                    let ratio = if err == 0.0 {
                        0.0
                    } else if bound > 0.0 && err.is_finite() {
                        err / bound
                    } else {
                        f64::INFINITY
                    };
                    ratio_max = ratio_max.max(ratio);
                    if ratio > worst.0 {
                        let p = &probe.points[i];
                        worst = (
                            ratio,
                            format!(
                                "{who} at P {:?} Po {:?} Ng {:?} time {} uv {:?} dPdx {:?} N {:?} I {:?}: component {c}: \
                                 got {got:e}, f64 {r:e} (flushed {:e}, raised {:e}), bound {bound:e} (sens {:e})",
                                [p.p.x, p.p.y, p.p.z],
                                [p.po.x, p.po.y, p.po.z],
                                [p.ng.x, p.ng.y, p.ng.z],
                                p.time,
                                [p.uv.x, p.uv.y],
                                [p.dpdx.x, p.dpdx.y, p.dpdx.z],
                                [p.n.x, p.n.y, p.n.z],
                                [p.i.x, p.i.y, p.i.z],
                                alt[0][i][c],
                                alt[1][i][c],
                                sens[i][c]
                            ),
                        );
                    }
                }
            }
            (err_max, ratio_max, amp_max)
        };
        let (e, q, a) = run(&res.f32[s], "f32");
        rep.f32_err = e;
        rep.f32_ratio = q;
        rep.f32_amp = a;
        rep.f32_nonfinite = res.f32[s].iter().flat_map(|v| &v[..case.width]).filter(|x| !x.is_finite()).count();
        if let (Some(g), Some(f)) = (&res.gpu, &res.gpu_flags) {
            let (e, q, a) = run(&g[s], "gpu");
            rep.gpu_err = Some(e);
            rep.gpu_ratio = Some(q);
            rep.gpu_amp = Some(a);
            let mask = (1u32 << case.width) - 1;
            rep.gpu_nonfinite = f[s].iter().filter(|x| **x & mask != 0).count();
        }
        rep.worst = worst.1;
        reports.push(rep);
    }
    Ok(reports)
}

/// Runs every group.
pub fn run_all(mut runner: Option<&mut dyn Runner>) -> Result<Vec<CaseReport>, String> {
    let mut out = Vec::new();
    for g in groups() {
        let r = match runner.as_mut() {
            Some(r) => run_group(&g, Some(&mut **r))?,
            None => run_group(&g, None)?,
        };
        out.extend(r);
    }
    Ok(out)
}
