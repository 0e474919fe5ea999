//! What each node and built-in computes at one point: the one definition
//! that both evaluators run, the column interpreter (`interp.rs`, per
//! point of a batch or once for a uniform column) and the point program
//! (`point.rs`, one point at a time).
//!
//! Two tables, as macros, map the ops that work component by component to
//! their function: [`componentwise_builtin!`] (built-ins such as `abs` or
//! `clamp`) and [`binary_node!`] (`+`, `<`, `&&` ...). A macro rather than
//! a function returning a pointer, so that the column interpreter's loops
//! inline the function. Every other built-in is [`call_at`] (or
//! [`phong_at`], which also reads the point).

use shade_ir::{Constant, Node, NodeId, Op, ShadeTree, Type};
use shade_math::scalar::{self, sat};

use crate::interp::Env;
use crate::kernels::mapping;
use crate::kernels::texture::{self, Texture};
use crate::kernels::vec::{V2, V3, V4};
use crate::kernels::{Real, noise, pattern, shading};

/// One value at one point: its components first, unused ones zero.
pub(crate) type Val<R> = [R; 4];

/// The componentwise built-ins: `$m!(arity, function)` for each, `$other`
/// for every other op. The function maps one component of each operand
/// (all of the result's width) to that component of the result.
macro_rules! componentwise_builtin {
    ($op:expr, $m:ident, $other:expr) => {
        match $op {
            Op::Abs => $m!(1, scalar::abs),
            Op::Floor => $m!(1, scalar::floor),
            Op::Ceil => $m!(1, scalar::ceil),
            Op::Fract => $m!(1, scalar::fract),
            Op::Sqrt => $m!(1, scalar::sqrt),
            Op::InverseSqrt => $m!(1, scalar::inverse_sqrt),
            Op::Exp => $m!(1, scalar::exp),
            Op::Exp2 => $m!(1, scalar::exp2),
            Op::Log => $m!(1, scalar::log),
            Op::Log2 => $m!(1, scalar::log2),
            Op::Sin => $m!(1, scalar::sin),
            Op::Cos => $m!(1, scalar::cos),
            Op::Tan => $m!(1, scalar::tan),
            Op::Asin => $m!(1, scalar::asin),
            Op::Acos => $m!(1, scalar::acos),
            Op::Atan => $m!(1, scalar::atan),
            Op::Sign => $m!(1, scalar::sign),
            Op::Radians => $m!(1, scalar::radians),
            Op::Degrees => $m!(1, scalar::degrees),
            Op::Saturate => $m!(1, scalar::saturate),
            Op::Erf => $m!(1, scalar::erf),
            Op::Erfc => $m!(1, scalar::erfc),
            Op::Emission => $m!(1, crate::ops::identity),
            Op::Min => $m!(2, scalar::min),
            Op::Max => $m!(2, scalar::max),
            Op::Pow => $m!(2, scalar::pow),
            Op::Mod => $m!(2, scalar::modulo),
            Op::Step => $m!(2, scalar::step),
            Op::Atan2 => $m!(2, scalar::atan2),
            Op::AddMaterial => $m!(2, scalar::add),
            Op::ScaleMaterial => $m!(2, scalar::mul),
            Op::Clamp => $m!(3, scalar::clamp),
            Op::Mix => $m!(3, scalar::mix),
            Op::Smoothstep => $m!(3, scalar::smoothstep),
            _ => $other,
        }
    };
}
pub(crate) use componentwise_builtin;

/// The binary operators: `$m!(function)` for `op` on operands of type
/// `int` (when `$int`) or float-like.
macro_rules! binary_node {
    ($op:expr, $int:expr, $m:ident) => {{
        use shade_ir::BinaryOp as B;
        use $crate::ops::{bool_of, int_op};
        match $op {
            B::Add if $int => $m!(|x, y| int_op(x, y, |p, q| p.wrapping_add(q))),
            B::Sub if $int => $m!(|x, y| int_op(x, y, |p, q| p.wrapping_sub(q))),
            B::Mul if $int => $m!(|x, y| int_op(x, y, |p, q| p.wrapping_mul(q))),
            B::Div if $int => $m!(|x, y| int_op(x, y, |p, q| if q == 0 { p } else { p.wrapping_div(q) })),
            B::Rem if $int => $m!(|x, y| int_op(x, y, |p, q| if q == 0 { 0 } else { p.wrapping_rem(q) })),
            B::Add => $m!(scalar::add),
            B::Sub => $m!(scalar::sub),
            B::Mul => $m!(scalar::mul),
            B::Div => $m!(scalar::div),
            B::Rem => $m!(scalar::rem),
            B::Lt => $m!(|x, y| bool_of(x < y)),
            B::Le => $m!(|x, y| bool_of(x <= y)),
            B::Gt => $m!(|x, y| bool_of(x > y)),
            B::Ge => $m!(|x, y| bool_of(x >= y)),
            B::Eq => $m!(|x, y| bool_of(x == y)),
            B::Ne => $m!(|x, y| bool_of(x != y)),
            B::And => $m!(|x: R, y: R| bool_of(x != R::ZERO && y != R::ZERO)),
            B::Or => $m!(|x: R, y: R| bool_of(x != R::ZERO || y != R::ZERO)),
        }
    }};
}
pub(crate) use binary_node;

#[inline(always)]
pub(crate) fn identity<R: Real>(x: R) -> R {
    x
}

#[inline(always)]
pub(crate) fn bool_of<R: Real>(x: bool) -> R {
    if x { R::ONE } else { R::ZERO }
}

/// `!x` of a boolean stored as 0 or 1.
#[inline(always)]
pub(crate) fn not<R: Real>(x: R) -> R {
    if x != R::ZERO { R::ZERO } else { R::ONE }
}

/// `int(x)` of a float: truncated, NaN to zero, clamped to the i32 range
/// (as f32 holds it).
#[inline(always)]
pub(crate) fn float_to_int<R: Real>(x: R) -> R {
    if x.is_nan() { R::ZERO } else { x.trunc().clamp(R::from_f64(-2147483648.0), R::from_f64(2147483520.0)) }
}

/// An `int` operation in wrapping i32 arithmetic, on ints stored as floats.
#[inline(always)]
pub(crate) fn int_op<R: Real>(x: R, y: R, f: impl Fn(i32, i32) -> i32) -> R {
    let to_i = |v: R| v.to_f64().clamp(i32::MIN as f64, i32::MAX as f64) as i32;
    R::from_f64(f(to_i(x), to_i(y)) as f64)
}

/// The components of a constant and how many there are (at least one: a
/// static operand reads as a single zero), without allocating.
pub(crate) fn constant_comps<R: Real>(c: &Constant) -> ([R; 4], usize) {
    let z = R::ZERO;
    match *c {
        Constant::Bool(b) => ([if b { R::ONE } else { z }, z, z, z], 1),
        Constant::Int(i) => ([R::from_f64(i as f64), z, z, z], 1),
        Constant::Float(f) => ([R::from_f64(f), z, z, z], 1),
        Constant::Vector { ty, c } => (c.map(R::from_f64), ty.width().clamp(1, 4)),
        Constant::Wrap(w) => ([R::from_f64(f64::from(w.code())), z, z, z], 1),
        Constant::Texture(_) | Constant::Projector(_) => ([z; 4], 1),
    }
}

/// The value of parameter node `p` of width `w` under `env` (the default
/// where `env` has none).
pub(crate) fn param_value<R: Real>(p: shade_ir::ParamId, w: usize, env: &Env<R>, tree: &ShadeTree) -> Val<R> {
    let c = env.params.get(p.index()).copied().unwrap_or_else(|| tree.params[p.index()].default);
    let (comps, width) = constant_comps::<R>(&c);
    let mut out = [R::ZERO; 4];
    out[..w.min(width)].copy_from_slice(&comps[..w.min(width)]);
    out
}

/// The width of a node's value: its type's, 3 for a material (radiance).
pub(crate) fn value_width(ty: Type) -> usize {
    ty.width().max(if ty == Type::Material { 3 } else { 1 })
}

fn v2<R: Real>(v: &Val<R>) -> V2<R> {
    V2::new(v[0], v[1])
}

pub(crate) fn v3<R: Real>(v: &Val<R>) -> V3<R> {
    V3::new(v[0], v[1], v[2])
}

fn of2<R: Real>(v: V2<R>) -> Val<R> {
    [v.x, v.y, R::ZERO, R::ZERO]
}

fn of3<R: Real>(v: V3<R>) -> Val<R> {
    [v.x, v.y, v.z, R::ZERO]
}

fn of1<R: Real>(x: R) -> Val<R> {
    [x, R::ZERO, R::ZERO, R::ZERO]
}

/// Euclidean length without overflow: scaled by the largest component.
pub(crate) fn length<R: Real>(v: &[R]) -> R {
    let m = v.iter().fold(R::ZERO, |m, x| m.max(x.abs()));
    if !(m > R::ZERO) || !m.is_finite() {
        return if m.is_finite() { R::ZERO } else { sat(R::MAX) };
    }
    let s = v.iter().fold(R::ZERO, |s, x| {
        let y = *x / m;
        s + y * y
    });
    sat(m * s.sqrt())
}

fn wrap_of(c: Option<&Constant>) -> texture::Wrap {
    match c {
        Some(Constant::Wrap(shade_ir::Wrap::Clamp)) => texture::Wrap::Clamp,
        Some(Constant::Wrap(shade_ir::Wrap::Mirror)) => texture::Wrap::Mirror,
        _ => texture::Wrap::Repeat,
    }
}

/// The image a `sample` / `sample_normal` / `sample_data` call reads (its
/// slot's sRGB or linear image), and its wrap mode (a constant or a
/// parameter), from the call's operands `args`.
pub(crate) fn texture_of<'e, R: Real>(
    op: Op,
    args: &[NodeId],
    env: &'e Env<R>,
    tree: &ShadeTree,
) -> (Option<&'e Texture>, texture::Wrap) {
    let slot = match tree.constant(args[0]) {
        Some(Constant::Texture(t)) => env.textures.get(t.index()),
        _ => None,
    };
    let tex = slot.and_then(|s| if op == Op::Sample { s.srgb.as_deref() } else { s.linear.as_deref() });
    let wrap = match (tree.constant(args[2]), tree.node(args[2])) {
        // A `wrap` parameter: its value is uniform over the batch.
        (None, Node::Param(p)) => wrap_of(env.params.get(p.index())),
        (c, _) => wrap_of(c),
    };
    (tex, wrap)
}

/// A texture lookup at `st` with footprint `fw` (`sample_normal` decodes
/// the texel to a unit normal).
pub(crate) fn sample_at<R: Real>(
    tex: Option<&Texture>,
    wrap: texture::Wrap,
    normal: bool,
    st: V2<R>,
    fw: V2<R>,
) -> Val<R> {
    let c = match tex {
        Some(t) => t.sample(st.x, st.y, fw.x, fw.y, wrap),
        // No image bound (a caller that skipped loading): mid grey, flat normal.
        None if normal => V4::new(R::HALF, R::HALF, R::ONE, R::ONE),
        None => V4::new(R::HALF, R::HALF, R::HALF, R::ONE),
    };
    if normal { of3(texture::decode_normal(V3::new(c.x, c.y, c.z))) } else { of3(V3::new(c.x, c.y, c.z)) }
}

/// The matrix a `project` call applies (`None`: no projector bound).
fn projector_of<R: Real>(args: &[NodeId], env: &Env<R>, tree: &ShadeTree) -> Option<mapping::Mat4<R>> {
    match tree.constant(args[1]) {
        Some(Constant::Projector(p)) => env.projectors.get(p.index()).copied(),
        _ => None,
    }
}

/// What a call reads from the environment besides its operands: the image
/// and wrap mode of a texture lookup, the matrix of `project`. The same at
/// every point, so found once per batch.
pub(crate) struct Bound<'e, R> {
    texture: Option<&'e Texture>,
    wrap: texture::Wrap,
    projector: Option<mapping::Mat4<R>>,
}

/// The [`Bound`] of a call of `op` with operand nodes `args`.
#[inline(always)]
pub(crate) fn bind<'e, R: Real>(op: Op, args: &[NodeId], env: &'e Env<R>, tree: &ShadeTree) -> Bound<'e, R> {
    match op {
        Op::Sample | Op::SampleNormal | Op::SampleData => {
            let (texture, wrap) = texture_of(op, args, env, tree);
            Bound { texture, wrap, projector: None }
        }
        Op::Project => Bound { texture: None, wrap: texture::Wrap::Repeat, projector: projector_of(args, env, tree) },
        _ => Bound { texture: None, wrap: texture::Wrap::Repeat, projector: None },
    }
}

/// `phong(ka, kd, ks, q, n)` at the point `p` seen along `i`, lit by the
/// lights of `env` that `visible` marks (bit k: light k; lights past the
/// 64th always).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn phong_at<R: Real>(
    ka: V3<R>,
    kd: V3<R>,
    ks: V3<R>,
    q: R,
    normal: V3<R>,
    p: V3<R>,
    i: V3<R>,
    visible: u64,
    env: &Env<R>,
) -> Val<R> {
    let v = -i;
    let mut sum = ka * env.ambient;
    for (k, light) in env.lights.iter().enumerate() {
        if k < 64 && visible & (1u64 << k) == 0 {
            continue;
        }
        let d = light.position - p;
        let r2 = d.dot(d);
        sum = sum + shading::phong_light(normal, v, d, ka, kd, ks, q, light.color, r2);
    }
    [sat(sum.x), sat(sum.y), sat(sum.z), R::ZERO]
}

/// `noise` (`signed`) or `unoise` of a point of `dim` components, per point.
#[inline]
pub(crate) fn noise_at<R: Real>(p: &Val<R>, dim: usize, signed: bool) -> R {
    let v = match dim {
        1 => noise::noise1(p[0]),
        2 => noise::noise2(p[0], p[1]),
        3 => noise::noise3(p[0], p[1], p[2]),
        _ => noise::noise4(p[0], p[1], p[2], p[3]),
    };
    if signed { v } else { R::HALF + R::HALF * v }
}

/// The built-ins of [`call_at`]: `$m!(op)` with the op matched as a
/// constant, so that the inlined `call_at` folds to that op's code (no
/// match per point), `$other` for every other op.
macro_rules! call_at_op {
    ($op:expr, $m:ident, $other:expr) => {
        match $op {
            Op::Length => $m!(Op::Length),
            Op::Distance => $m!(Op::Distance),
            Op::Dot => $m!(Op::Dot),
            Op::Normalize => $m!(Op::Normalize),
            Op::Cross => $m!(Op::Cross),
            Op::Reflect => $m!(Op::Reflect),
            Op::Luminance => $m!(Op::Luminance),
            Op::Noise => $m!(Op::Noise),
            Op::UNoise => $m!(Op::UNoise),
            Op::VNoise => $m!(Op::VNoise),
            Op::Fbm => $m!(Op::Fbm),
            Op::Turbulence => $m!(Op::Turbulence),
            Op::Filterwidth => $m!(Op::Filterwidth),
            Op::Checker => $m!(Op::Checker),
            Op::BrickMortar => $m!(Op::BrickMortar),
            Op::BrickId => $m!(Op::BrickId),
            Op::Spline => $m!(Op::Spline),
            Op::MixMaterial => $m!(Op::MixMaterial),
            Op::Sample => $m!(Op::Sample),
            Op::SampleNormal => $m!(Op::SampleNormal),
            Op::SampleData => $m!(Op::SampleData),
            Op::Planar => $m!(Op::Planar),
            Op::Cylindrical => $m!(Op::Cylindrical),
            Op::Spherical => $m!(Op::Spherical),
            Op::Project => $m!(Op::Project),
            Op::TangentSpace => $m!(Op::TangentSpace),
            Op::ObjectSpace => $m!(Op::ObjectSpace),
            Op::Bump => $m!(Op::Bump),
            _ => $other,
        }
    };
}
pub(crate) use call_at_op;

/// A built-in that is neither componentwise ([`componentwise_builtin!`])
/// nor `phong`, at one point: `a(k)` reads operand k's value, `arg_ty`
/// holds the operands' types, `args` their nodes (for the constant slots: texture,
/// wrap, projector). Filtering ops take their filtered operands (the tree
/// is expanded). Called with a constant `op` ([`call_at_op!`]), it folds
/// to that op's code.
#[inline(always)]
pub(crate) fn call_at<R: Real>(
    op: Op,
    ty: Type,
    a: impl Fn(usize) -> Val<R>,
    arg_ty: &[Type],
    bound: &Bound<'_, R>,
) -> Val<R> {
    let r = R::from_f64;
    match op {
        Op::Length | Op::Distance | Op::Dot => {
            let wa = arg_ty[0].width();
            let x = a(0);
            let y = if arg_ty.len() > 1 { a(1) } else { [R::ZERO; 4] };
            let v = match op {
                Op::Dot => (0..wa).fold(R::ZERO, |s, k| s + x[k] * y[k]),
                Op::Distance => length(&std::array::from_fn::<R, 4, _>(|k| x[k] - y[k])[..wa]),
                _ => length(&x[..wa]),
            };
            of1(sat(v))
        }
        Op::Normalize => {
            let wa = arg_ty[0].width();
            let x = a(0);
            let l = length(&x[..wa]);
            let m = x[..wa].iter().fold(R::ZERO, |m, v| m.max(v.abs()));
            if !(m > r(shading::TINY)) || !l.is_finite() {
                return [R::ZERO; 4];
            }
            let s: [R; 4] = std::array::from_fn(|k| x[k] / m);
            let ls = length(&s[..wa]);
            std::array::from_fn(|k| s[k] / ls)
        }
        Op::Cross => {
            let c = v3(&a(0)).cross(v3(&a(1)));
            [sat(c.x), sat(c.y), sat(c.z), R::ZERO]
        }
        Op::Reflect => of3(shading::reflect_unit(v3(&a(0)), v3(&a(1)))),
        Op::Luminance => of1(shading::luminance(v3(&a(0)))),
        Op::Noise | Op::UNoise => of1(noise_at(&a(0), arg_ty[0].width(), op == Op::Noise)),
        Op::VNoise => {
            let v = noise::vnoise3(a(0)[0], a(0)[1], a(0)[2]);
            [v[0], v[1], v[2], R::ZERO]
        }
        Op::Fbm | Op::Turbulence => of1(fractal_at(op, arg_ty[0].width(), &a(0), a(1)[0], a(2)[0], a(3)[0], a(4)[0])),
        Op::Filterwidth => {
            let wa = arg_ty[0].width();
            let (dx, dy) = (a(0), a(1));
            let m = (0..wa).fold(R::ZERO, |m, k| m.max(dx[k].abs() + dy[k].abs()));
            of1(sat(m.max(r(1e-6))))
        }
        Op::Checker => {
            let (p, fw) = (a(0), a(1));
            of1(if arg_ty[0].width() == 2 {
                pattern::checker2(p[0], p[1], fw[0], fw[1])
            } else {
                pattern::checker3(v3(&p), v3(&fw))
            })
        }
        Op::BrickMortar => {
            let (st, fw) = (v2(&a(0)), v2(&a(2)));
            of1(pattern::brick_mortar(st.x, st.y, a(1)[0], fw.x, fw.y))
        }
        Op::BrickId => {
            let st = v2(&a(0));
            let (x, y) = pattern::brick_id(st.x, st.y);
            of2(V2::new(x, y))
        }
        Op::Spline => spline_at(ty, a(0)[0], arg_ty.len() - 1, |j| a(1 + j)),
        Op::MixMaterial => {
            // The one `mix` (exact at t = 0 and t = 1, where specialization
            // prunes to one side), by the float `t`.
            let t = a(2)[0];
            [
                scalar::mix(a(0)[0], a(1)[0], t),
                scalar::mix(a(0)[1], a(1)[1], t),
                scalar::mix(a(0)[2], a(1)[2], t),
                R::ZERO,
            ]
        }
        Op::Sample | Op::SampleNormal | Op::SampleData => {
            sample_at(bound.texture, bound.wrap, op == Op::SampleNormal, v2(&a(1)), v2(&a(3)))
        }
        Op::Planar => of2(mapping::planar(v3(&a(0)), v3(&a(1)), v3(&a(2)))),
        Op::Cylindrical => of2(mapping::cylindrical(v3(&a(0)))),
        Op::Spherical => of2(mapping::spherical(v3(&a(0)))),
        Op::Project => match &bound.projector {
            Some(m) => of3(mapping::project(m, v3(&a(0)))),
            None => [R::ZERO; 4],
        },
        Op::TangentSpace => of3(shading::tangent_space_normal(v3(&a(0)), v3(&a(1)), v3(&a(2)), v3(&a(3)))),
        Op::ObjectSpace => of3(shading::object_space_normal(v3(&a(0)), v3(&a(1)))),
        Op::Bump => of3(shading::bump_uv(v3(&a(3)), v3(&a(4)), v3(&a(5)), a(0)[0], a(1)[0], a(2)[0])),
        // The componentwise ones and `phong` have their own paths; a
        // filtering op is always filtered in an expanded tree.
        _ => unreachable!("`{}` is not evaluated by `call_at`", op.name()),
    }
}

/// `spline(x, knots...)` of floats (`ty` float) or colours, with `n`
/// knots, knot `j` read by `knot(j)`.
#[inline]
pub(crate) fn spline_at<R: Real>(ty: Type, x: R, n: usize, knot: impl Fn(usize) -> Val<R>) -> Val<R> {
    // The knots on the stack for up to 16 (the usual case), else on the heap.
    const INLINE: usize = 16;
    if ty == Type::Float {
        let (mut stack, heap): ([R; INLINE], Vec<R>);
        let ks: &[R] = if n <= INLINE {
            stack = [R::ZERO; INLINE];
            for (j, k) in stack.iter_mut().enumerate().take(n) {
                *k = knot(j)[0];
            }
            &stack[..n]
        } else {
            heap = (0..n).map(|j| knot(j)[0]).collect();
            &heap
        };
        of1(pattern::spline(x, ks))
    } else {
        let (mut stack, heap): ([V3<R>; INLINE], Vec<V3<R>>);
        let ks: &[V3<R>] = if n <= INLINE {
            stack = [V3::splat(R::ZERO); INLINE];
            for (j, k) in stack.iter_mut().enumerate().take(n) {
                *k = v3(&knot(j));
            }
            &stack[..n]
        } else {
            heap = (0..n).map(|j| v3(&knot(j))).collect();
            &heap
        };
        of3(pattern::spline3(x, ks))
    }
}

/// `fbm` or `turbulence` (`op`) of a point of `dim` components (3 or 4),
/// with its octaves, lacunarity, gain and footprint.
#[inline]
pub(crate) fn fractal_at<R: Real>(
    op: Op,
    dim: usize,
    p: &Val<R>,
    octaves: R,
    lacunarity: R,
    gain: R,
    footprint: R,
) -> R {
    let oct = octaves.to_f64().clamp(0.0, 64.0) as i32;
    let fp = Some(footprint);
    match (dim, op) {
        (3, Op::Fbm) => noise::fbm3(p[0], p[1], p[2], oct, lacunarity, gain, fp),
        (3, _) => noise::turbulence3(p[0], p[1], p[2], oct, lacunarity, gain, fp),
        (_, Op::Fbm) => noise::fbm4(p[0], p[1], p[2], p[3], oct, lacunarity, gain, fp),
        _ => noise::turbulence4(p[0], p[1], p[2], p[3], oct, lacunarity, gain, fp),
    }
}
