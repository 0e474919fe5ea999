//! The one table of built-in functions: every overload with its parameter
//! names, types and defaults, and the [`Op`] the back ends implement.
//!
//! The checker resolves a call against this table; docs/language.md lists
//! the same signatures (a test keeps the two in step).

use std::sync::OnceLock;

use crate::ir::Constant;
use crate::types::{Global, Type, Wrap};

/// A built-in operation. Operand types are those of the chosen overload; for
/// componentwise operations every operand has the result's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Op {
    // Componentwise, one operand.
    Abs,
    Floor,
    Ceil,
    Fract,
    Sqrt,
    InverseSqrt,
    Exp,
    Exp2,
    Log,
    Log2,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sign,
    Radians,
    Degrees,
    Saturate,
    Erf,
    Erfc,
    // Componentwise, two operands.
    Min,
    Max,
    Pow,
    /// Floored modulo `x - y floor(x / y)`; `mod(x, 0) = 0`.
    Mod,
    /// `step(edge, x)`: 0 below the edge, 1 from it on.
    Step,
    Atan2,
    // Componentwise, three operands.
    Clamp,
    Mix,
    Smoothstep,
    // Geometry.
    Length,
    Distance,
    Dot,
    Cross,
    /// Unit vector, scaled by its largest component first; the zero vector
    /// (or one below the smallest normal f32) gives the zero vector.
    Normalize,
    Reflect,
    Luminance,
    // Noise: the operand's width selects 1-4 D.
    /// Signed Perlin noise in [-1, 1].
    Noise,
    /// Unsigned noise in [0, 1].
    UNoise,
    /// Vector-valued noise, each component in [-1, 1].
    VNoise,
    /// `fbm(p, octaves, lacunarity, gain)`.
    Fbm,
    /// `turbulence(p, octaves, lacunarity, gain)`: sum of gain^i |noise|.
    Turbulence,
    /// Filter width of the operand (screen-space footprint).
    Filterwidth,
    // Patterns.
    /// Filtered checker in [0, 1]: 1 where the floor sum is odd.
    Checker,
    /// `brick_mortar(st, width)`: 1 in the mortar.
    BrickMortar,
    /// Integer brick coordinates of `st`.
    BrickId,
    /// Catmull-Rom spline `spline(t, k0, k1, k2, k3, ...)`.
    Spline,
    // Textures.
    /// `sample(texture, st, wrap)` -> linear colour.
    Sample,
    /// `sample_normal(texture, st, wrap)` -> 2 rgb - 1.
    SampleNormal,
    /// `sample_data(texture, st, wrap)` -> the texels as stored (no sRGB decoding).
    SampleData,
    // Mappings.
    Planar,
    Cylindrical,
    Spherical,
    /// `project(P, projector)` -> (u, v, visible).
    Project,
    // Shading normals.
    /// `tangent_space(n, N, T, B)`.
    TangentSpace,
    /// `object_space(n, N)`.
    ObjectSpace,
    /// `bump(height, amount, N, T, B)`.
    Bump,
    // Materials.
    /// `phong(ka, kd, ks, q, normal)`.
    Phong,
    /// `emission(color)`: radiance that ignores the lights.
    Emission,
    /// `mix(a, b, w)` of materials: mixes reflected radiance.
    MixMaterial,
    /// `a + b` of materials: the sum of their radiance.
    AddMaterial,
    /// `k * m` or `m * k` of a material and a colour: its radiance scaled.
    ScaleMaterial,
}

impl Op {
    /// Whether the op is a filtering built-in: one that needs the footprint
    /// of its coordinate. Such an op has two forms: `Node::Call` with its
    /// source operands (what the checker writes) and `Node::Filtered` with
    /// the operands of its filtered overload ([`Overload::is_filtered`]),
    /// footprint included (what [`crate::deriv::expand`] writes, and all the
    /// back ends run).
    pub fn is_filtering(self) -> bool {
        matches!(
            self,
            Op::Fbm
                | Op::Turbulence
                | Op::Filterwidth
                | Op::Checker
                | Op::BrickMortar
                | Op::Sample
                | Op::SampleNormal
                | Op::SampleData
                | Op::Bump
        )
    }

    pub fn name(self) -> String {
        let dbg = format!("{self:?}");
        let mut out = String::new();
        for (i, ch) in dbg.chars().enumerate() {
            if ch.is_ascii_uppercase() {
                if i > 0 {
                    out.push('_');
                }
                out.push(ch.to_ascii_lowercase());
            } else {
                out.push(ch);
            }
        }
        out
    }
}

/// Where an omitted argument comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArgDefault {
    Const(Constant),
    Global(Global),
}

/// One parameter of an overload.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSig {
    pub name: &'static str,
    pub ty: Type,
    pub default: Option<ArgDefault>,
    /// Filled in by the checker from the shading point, never written by
    /// the user (such as `N`, `T`, `B` for `tangent_space`).
    pub implicit: bool,
}

/// How a call to an overload becomes IR.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lowering {
    /// `Call(op, args)` with the arguments in parameter order.
    Direct,
    /// `checker(st, a, b)` = `mix(a, b, checker(st))`.
    CheckerMix,
    /// `layer(base, top, mask)` = `mix(base, top, mask)`.
    Layer,
    /// `spline(t, k0, ...)`: variadic knots of the same type.
    Variadic,
    /// Not callable from source: what an operator lowers to (the material
    /// algebra), or the filtered form of a filtering built-in
    /// ([`Overload::is_filtered`]), the operands of the `Node::Filtered`
    /// that [`crate::deriv::expand`] writes.
    Internal,
}

/// One overload of a built-in function.
#[derive(Clone, Debug, PartialEq)]
pub struct Overload {
    pub name: &'static str,
    pub op: Op,
    pub params: Vec<ParamSig>,
    pub ret: Type,
    pub lowering: Lowering,
    pub doc: &'static str,
}

impl Overload {
    /// Whether this is the filtered form of a filtering built-in: the
    /// operands of a `Node::Filtered`, never of a `Node::Call`.
    pub fn is_filtered(&self) -> bool {
        self.lowering == Lowering::Internal && self.op.is_filtering()
    }

    /// `noise(vec3 p) -> float`
    pub fn signature(&self) -> String {
        let params: Vec<String> = self
            .params
            .iter()
            .filter(|p| !p.implicit)
            .map(|p| {
                let mut s = format!("{} {}", p.ty.keyword(), p.name);
                if let Some(d) = &p.default {
                    s.push_str(" = ");
                    s.push_str(&describe_default(d));
                }
                s
            })
            .collect();
        let dots = if self.lowering == Lowering::Variadic { ", ..." } else { "" };
        format!("{}({}{}) -> {}", self.name, params.join(", "), dots, self.ret)
    }
}

fn describe_default(d: &ArgDefault) -> String {
    match d {
        ArgDefault::Global(g) => g.name().to_string(),
        ArgDefault::Const(c) => crate::print::constant_to_string(c, &[], &[]),
    }
}

/// Numeric types with float components, for componentwise overloads.
pub const GEN_TYPES: [Type; 5] = [Type::Float, Type::Vec2, Type::Vec3, Type::Vec4, Type::Color];
const VEC_TYPES: [Type; 4] = [Type::Vec2, Type::Vec3, Type::Vec4, Type::Color];

fn p(name: &'static str, ty: Type) -> ParamSig {
    ParamSig { name, ty, default: None, implicit: false }
}
fn pd(name: &'static str, ty: Type, default: Constant) -> ParamSig {
    ParamSig { name, ty, default: Some(ArgDefault::Const(default)), implicit: false }
}
fn implicit(name: &'static str, g: Global) -> ParamSig {
    ParamSig { name, ty: g.ty(), default: Some(ArgDefault::Global(g)), implicit: true }
}
fn fl(x: f64) -> Constant {
    Constant::Float(x)
}
fn col(x: f64) -> Constant {
    Constant::Vector { ty: Type::Color, c: [x, x, x, 0.0] }
}
fn v3(x: f64, y: f64, z: f64) -> Constant {
    Constant::Vector { ty: Type::Vec3, c: [x, y, z, 0.0] }
}

fn build() -> Vec<Overload> {
    let mut t: Vec<Overload> = Vec::new();
    fn direct(name: &'static str, op: Op, params: Vec<ParamSig>, ret: Type, doc: &'static str) -> Overload {
        Overload { name, op, params, ret, lowering: Lowering::Direct, doc }
    }
    macro_rules! add {
        ($($a:expr),* $(,)?) => { t.push(direct($($a),*)) };
    }
    let unary: &[(&'static str, Op, &'static str)] = &[
        ("abs", Op::Abs, "absolute value"),
        ("floor", Op::Floor, "largest integer not above x"),
        ("ceil", Op::Ceil, "smallest integer not below x"),
        ("fract", Op::Fract, "x - floor(x), in [0, 1)"),
        ("sqrt", Op::Sqrt, "square root; negative input gives 0"),
        ("inversesqrt", Op::InverseSqrt, "1 / sqrt(x); x <= 0 gives the largest finite float"),
        ("exp", Op::Exp, "e^x, saturating at the largest finite float"),
        ("exp2", Op::Exp2, "2^x, saturating at the largest finite float"),
        ("log", Op::Log, "natural logarithm; x <= 0 gives log of the smallest normal float"),
        ("log2", Op::Log2, "base-2 logarithm; x <= 0 gives log2 of the smallest normal float"),
        ("sin", Op::Sin, "sine (argument reduced exactly before evaluation)"),
        ("cos", Op::Cos, "cosine (argument reduced exactly before evaluation)"),
        ("tan", Op::Tan, "tangent, clamped to a finite range"),
        ("asin", Op::Asin, "arc sine of x clamped to [-1, 1]"),
        ("acos", Op::Acos, "arc cosine of x clamped to [-1, 1]"),
        ("atan", Op::Atan, "arc tangent"),
        ("sign", Op::Sign, "-1, 0 or 1"),
        ("radians", Op::Radians, "degrees to radians"),
        ("degrees", Op::Degrees, "radians to degrees"),
        ("saturate", Op::Saturate, "clamp to [0, 1]"),
        ("erf", Op::Erf, "the error function, 2/sqrt(pi) times the integral of e^{-t^2} from 0 to x"),
        ("erfc", Op::Erfc, "1 - erf(x), with its relative accuracy kept in the upper tail"),
    ];
    for &(name, op, doc) in unary {
        for ty in GEN_TYPES {
            add!(name, op, vec![p("x", ty)], ty, doc);
        }
    }
    let binary: &[(&'static str, Op, &'static str, &'static str, &'static str)] = &[
        ("min", Op::Min, "a", "b", "componentwise minimum"),
        ("max", Op::Max, "a", "b", "componentwise maximum"),
        ("pow", Op::Pow, "x", "y", "x^y for x >= 0; negative x gives 0; saturates at the largest finite float"),
        ("mod", Op::Mod, "x", "y", "floored modulo x - y floor(x / y), in [0, y); mod(x, 0) = 0"),
        ("step", Op::Step, "edge", "x", "0 where x < edge, else 1"),
        ("atan2", Op::Atan2, "y", "x", "angle of (x, y) in [-pi, pi]; atan2(+-0, x) = 0 for x >= 0, pi for x < 0"),
    ];
    for &(name, op, a, b, doc) in binary {
        for ty in GEN_TYPES {
            add!(name, op, vec![p(a, ty), p(b, ty)], ty, doc);
        }
    }
    for ty in GEN_TYPES {
        add!("clamp", Op::Clamp, vec![p("x", ty), p("lo", ty), p("hi", ty)], ty, "min(max(x, lo), hi)");
    }
    for ty in GEN_TYPES {
        add!(
            "mix",
            Op::Mix,
            vec![p("a", ty), p("b", ty), p("t", ty)],
            ty,
            "a (1 - t) + b t, componentwise (exact at t = 0 and t = 1)"
        );
    }
    for ty in GEN_TYPES {
        add!(
            "smoothstep",
            Op::Smoothstep,
            vec![p("e0", ty), p("e1", ty), p("x", ty)],
            ty,
            "Hermite step 3u^2 - 2u^3, u = clamp((x - e0) / (e1 - e0), 0, 1); e0 == e1 gives step(e0, x)",
        );
    }
    for ty in VEC_TYPES {
        add!("length", Op::Length, vec![p("v", ty)], Type::Float, "Euclidean length, without overflow");
        add!("distance", Op::Distance, vec![p("a", ty), p("b", ty)], Type::Float, "length(a - b)");
        add!("dot", Op::Dot, vec![p("a", ty), p("b", ty)], Type::Float, "dot product");
        add!(
            "normalize",
            Op::Normalize,
            vec![p("v", ty)],
            ty,
            "unit vector along v, scaled by its largest component first; the zero vector gives the zero vector",
        );
    }
    add!("cross", Op::Cross, vec![p("a", Type::Vec3), p("b", Type::Vec3)], Type::Vec3, "cross product");
    add!(
        "reflect",
        Op::Reflect,
        vec![p("i", Type::Vec3), p("n", Type::Vec3)],
        Type::Vec3,
        "i - 2 dot(n, i) n with n normalized first",
    );
    add!("luminance", Op::Luminance, vec![p("c", Type::Color)], Type::Float, "Rec. 709 luminance");

    for ty in [Type::Float, Type::Vec2, Type::Vec3, Type::Vec4] {
        add!("noise", Op::Noise, vec![p("p", ty)], Type::Float, "Perlin's improved noise, signed, in [-1, 1]");
        add!("unoise", Op::UNoise, vec![p("p", ty)], Type::Float, "0.5 + 0.5 noise(p), in [0, 1]");
    }
    add!(
        "vnoise",
        Op::VNoise,
        vec![p("p", Type::Vec3)],
        Type::Vec3,
        "three decorrelated noise(p) values, each in [-1, 1]",
    );
    let octave_params = |ty| {
        vec![
            p("p", ty),
            pd("octaves", Type::Int, Constant::Int(6)),
            pd("lacunarity", Type::Float, fl(2.0)),
            pd("gain", Type::Float, fl(0.5)),
        ]
    };
    for ty in [Type::Vec3, Type::Vec4] {
        add!(
            "fbm",
            Op::Fbm,
            octave_params(ty),
            Type::Float,
            "sum of gain^i noise(lacunarity^i p), octaves clamped by the filter width",
        );
        add!(
            "turbulence",
            Op::Turbulence,
            octave_params(ty),
            Type::Float,
            "sum of gain^i |noise(lacunarity^i p)|, octaves clamped by the filter width",
        );
    }
    for ty in [Type::Float, Type::Vec2, Type::Vec3] {
        add!("filterwidth", Op::Filterwidth, vec![p("x", ty)], Type::Float, "screen-space filter width of x");
    }
    for ty in [Type::Vec2, Type::Vec3] {
        add!(
            "checker",
            Op::Checker,
            vec![p("p", ty)],
            Type::Float,
            "filtered checkerboard in [0, 1]: 1 where the sum of floor(p) is odd, box-filtered by the footprint",
        );
        for val in [Type::Float, Type::Color, Type::Material] {
            t.push(Overload {
                name: "checker",
                op: if val == Type::Material { Op::MixMaterial } else { Op::Mix },
                params: vec![p("p", ty), p("a", val), p("b", val)],
                ret: val,
                lowering: Lowering::CheckerMix,
                doc: "a on even squares, b on odd ones: mix(a, b, checker(p))",
            });
        }
    }
    add!(
        "brick_mortar",
        Op::BrickMortar,
        vec![p("st", Type::Vec2), pd("width", Type::Float, fl(0.05))],
        Type::Float,
        "1 in the mortar between 1x1 bricks (odd rows shifted by half a brick), 0 on bricks; filtered",
    );
    add!("brick_id", Op::BrickId, vec![p("st", Type::Vec2)], Type::Vec2, "integer coordinates of the brick at st");
    let wrap = || pd("wrap", Type::Wrap, Constant::Wrap(Wrap::Repeat));
    add!(
        "sample",
        Op::Sample,
        vec![p("tex", Type::Texture), p("st", Type::Vec2), wrap()],
        Type::Color,
        "trilinear-filtered texture lookup, linear colour; (0, 0) is the image's bottom-left",
    );
    add!(
        "sample_normal",
        Op::SampleNormal,
        vec![p("tex", Type::Texture), p("st", Type::Vec2), wrap()],
        Type::Vec3,
        "normal-map lookup decoded as 2 rgb - 1 (texture read as linear data)",
    );
    add!(
        "sample_data",
        Op::SampleData,
        vec![p("tex", Type::Texture), p("st", Type::Vec2), wrap()],
        Type::Color,
        "trilinear-filtered lookup of a data texture (gloss, roughness, masks): the texels as stored, no sRGB decoding",
    );
    add!(
        "planar",
        Op::Planar,
        vec![p("p", Type::Vec3), pd("u", Type::Vec3, v3(1.0, 0.0, 0.0)), pd("v", Type::Vec3, v3(0.0, 1.0, 0.0))],
        Type::Vec2,
        "(dot(p, u), dot(p, v))",
    );
    add!(
        "cylindrical",
        Op::Cylindrical,
        vec![p("p", Type::Vec3)],
        Type::Vec2,
        "around the y axis: (atan2(p.x, p.z) / 2pi + 0.5, p.y)",
    );
    add!(
        "spherical",
        Op::Spherical,
        vec![p("p", Type::Vec3)],
        Type::Vec2,
        "(atan2(p.x, p.z) / 2pi + 0.5, 1 - acos(p.y / |p|) / pi)",
    );
    add!(
        "project",
        Op::Project,
        vec![p("p", Type::Vec3), p("projector", Type::Str)],
        Type::Vec3,
        "(u, v, 1) on the named projector's slide, (0, 0, 0) behind it",
    );
    add!(
        "tangent_space",
        Op::TangentSpace,
        vec![p("n", Type::Vec3), implicit("N", Global::N), implicit("T", Global::T), implicit("B", Global::B)],
        Type::Vec3,
        "a tangent-space normal (from sample_normal) turned into a shading normal",
    );
    add!(
        "object_space",
        Op::ObjectSpace,
        vec![p("n", Type::Vec3), implicit("N", Global::N)],
        Type::Vec3,
        "an object-space normal, normalized (N where it is zero)",
    );
    add!(
        "bump",
        Op::Bump,
        vec![
            p("height", Type::Float),
            pd("amount", Type::Float, fl(1.0)),
            implicit("N", Global::N),
            implicit("T", Global::T),
            implicit("B", Global::B),
        ],
        Type::Vec3,
        "shading normal tilted by the height's derivatives along T and B",
    );
    add!(
        "phong",
        Op::Phong,
        vec![
            pd("ka", Type::Color, col(0.0)),
            pd("kd", Type::Color, col(0.5)),
            pd("ks", Type::Color, col(0.0)),
            pd("q", Type::Float, fl(20.0)),
            ParamSig { name: "normal", ty: Type::Vec3, default: Some(ArgDefault::Global(Global::N)), implicit: false },
        ],
        Type::Material,
        "Phong's model: sum over lights of [ka + kd (n.l) + ks (v.r)^q] L / r^2",
    );
    add!("emission", Op::Emission, vec![p("c", Type::Color)], Type::Material, "radiance c, whatever the lights");
    add!(
        "mix",
        Op::MixMaterial,
        vec![p("a", Type::Material), p("b", Type::Material), p("t", Type::Float)],
        Type::Material,
        "mixes the radiance the two materials reflect: (1 - t) a + t b",
    );
    for val in [Type::Float, Type::Color, Type::Material] {
        t.push(Overload {
            name: "layer",
            op: if val == Type::Material { Op::MixMaterial } else { Op::Mix },
            params: vec![p("base", val), p("top", val), p("mask", Type::Float)],
            ret: val,
            lowering: Lowering::Layer,
            doc: "top over base where mask is 1: mix(base, top, mask)",
        });
    }
    for val in [Type::Float, Type::Color] {
        t.push(Overload {
            name: "spline",
            op: Op::Spline,
            params: vec![p("t", Type::Float), p("k0", val), p("k1", val), p("k2", val), p("k3", val)],
            ret: val,
            lowering: Lowering::Variadic,
            doc: "Catmull-Rom spline through k1 .. k(n-2) as t goes from 0 to 1 (t clamped); at least 4 knots",
        });
    }
    // Not callable from source: the material algebra, then the filtered
    // forms (the operands of `Node::Filtered`, see crate::deriv).
    let internal = |name, op, params, ret, doc| Overload { name, op, params, ret, lowering: Lowering::Internal, doc };
    // Material algebra: what `a + b`, `k * m` and `m * k` lower to.
    t.push(internal(
        "add_material",
        Op::AddMaterial,
        vec![p("a", Type::Material), p("b", Type::Material)],
        Type::Material,
        "a + b: the sum of the radiance the two materials reflect and emit",
    ));
    t.push(internal(
        "scale_material",
        Op::ScaleMaterial,
        vec![p("m", Type::Material), p("k", Type::Color)],
        Type::Material,
        "k * m: the material's radiance times k, per channel",
    ));
    for ty in [Type::Vec3, Type::Vec4] {
        for (name, op) in [("fbm", Op::Fbm), ("turbulence", Op::Turbulence)] {
            let mut params = octave_params(ty);
            params.push(p("footprint", Type::Float));
            t.push(internal(name, op, params, Type::Float, "footprint = max(|dp/dx|^2, |dp/dy|^2); 0 clamps nothing"));
        }
    }
    for ty in [Type::Float, Type::Vec2, Type::Vec3] {
        t.push(internal(
            "filterwidth",
            Op::Filterwidth,
            vec![p("dx", ty), p("dy", ty)],
            Type::Float,
            "max over components of |dx| + |dy|, at least 1e-6",
        ));
    }
    for ty in [Type::Vec2, Type::Vec3] {
        t.push(internal(
            "checker",
            Op::Checker,
            vec![p("p", ty), p("width", ty)],
            Type::Float,
            "width = |dp/dx| + |dp/dy| componentwise",
        ));
    }
    t.push(internal(
        "brick_mortar",
        Op::BrickMortar,
        vec![p("st", Type::Vec2), p("width", Type::Float), p("filter", Type::Vec2)],
        Type::Float,
        "filter = |dst/dx| + |dst/dy|",
    ));
    for (name, op, ret) in [
        ("sample", Op::Sample, Type::Color),
        ("sample_normal", Op::SampleNormal, Type::Vec3),
        ("sample_data", Op::SampleData, Type::Color),
    ] {
        t.push(internal(
            name,
            op,
            vec![p("tex", Type::Texture), p("st", Type::Vec2), p("wrap", Type::Wrap), p("filter", Type::Vec2)],
            ret,
            "filter = |dst/dx| + |dst/dy|",
        ));
    }
    t.push(internal(
        "bump",
        Op::Bump,
        vec![
            p("dh_du", Type::Float),
            p("dh_dv", Type::Float),
            p("amount", Type::Float),
            p("N", Type::Vec3),
            p("dPdu", Type::Vec3),
            p("dPdv", Type::Vec3),
        ],
        Type::Vec3,
        "normalize(cross(dPdu + amount dh_du N, dPdv + amount dh_dv N)), turned to N's side",
    ));
    t
}

/// Every overload, in table order.
pub fn table() -> &'static [Overload] {
    static TABLE: OnceLock<Vec<Overload>> = OnceLock::new();
    TABLE.get_or_init(build)
}

/// The overloads of one name that source code may call.
pub fn overloads(name: &str) -> Vec<&'static Overload> {
    table().iter().filter(|o| o.name == name && o.lowering != Lowering::Internal).collect()
}

/// Every built-in function name, sorted and without repeats.
pub fn names() -> Vec<&'static str> {
    let mut names: Vec<&'static str> =
        table().iter().filter(|o| o.lowering != Lowering::Internal).map(|o| o.name).collect();
    names.sort_unstable();
    names.dedup();
    names
}

/// The overload a `Call` node of this op with these operand types came from
/// (never a filtered form: see [`find_filtered`]).
pub fn find(op: Op, operand_types: &[Type]) -> Option<&'static Overload> {
    find_where(op, operand_types, false)
}

/// The filtered overload a `Filtered` node of this op with these operand
/// types came from; `None` for an op that is not filtering.
pub fn find_filtered(op: Op, operand_types: &[Type]) -> Option<&'static Overload> {
    find_where(op, operand_types, true)
}

fn find_where(op: Op, operand_types: &[Type], filtered: bool) -> Option<&'static Overload> {
    table().iter().find(|o| {
        o.op == op
            && o.is_filtered() == filtered
            && o.lowering != Lowering::CheckerMix
            && o.lowering != Lowering::Layer
            && if o.lowering == Lowering::Variadic {
                operand_types.len() >= 5
                    && operand_types[0] == Type::Float
                    && operand_types[1..].iter().all(|t| *t == o.params[1].ty)
            } else {
                o.params.len() == operand_types.len() && o.params.iter().zip(operand_types).all(|(p, t)| p.ty == *t)
            }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_op_has_a_direct_overload() {
        let t = table();
        for o in t {
            if o.lowering == Lowering::Direct || o.lowering == Lowering::Variadic {
                let tys: Vec<Type> = o.params.iter().map(|p| p.ty).collect();
                assert!(find(o.op, &tys).is_some(), "{}", o.signature());
            }
        }
    }

    #[test]
    fn filtering_ops_have_both_forms() {
        for o in table() {
            let tys: Vec<Type> = o.params.iter().map(|p| p.ty).collect();
            if o.is_filtered() {
                assert!(find(o.op, &tys).is_none(), "{} is only a filtered form", o.signature());
                assert!(std::ptr::eq(find_filtered(o.op, &tys).unwrap(), o), "{}", o.signature());
            } else if o.lowering == Lowering::Direct {
                assert!(find_filtered(o.op, &tys).is_none(), "{} is not a filtered form", o.signature());
            }
        }
        let ops: Vec<Op> = table().iter().map(|o| o.op).collect();
        for op in ops {
            let filtered = table().iter().any(|o| o.op == op && o.is_filtered());
            let source = table().iter().any(|o| o.op == op && o.lowering == Lowering::Direct);
            assert_eq!(filtered, op.is_filtering(), "{op:?}");
            if op.is_filtering() {
                assert!(source, "{op:?} has a source form");
            }
        }
        // The material algebra is internal without being a filtered form.
        let add = table().iter().find(|o| o.op == Op::AddMaterial).unwrap();
        assert!(add.lowering == Lowering::Internal && !add.is_filtered());
    }

    #[test]
    fn signatures_read_well() {
        let o = overloads("fbm")[0];
        assert_eq!(o.signature(), "fbm(vec3 p, int octaves = 6, float lacunarity = 2.0, float gain = 0.5) -> float");
        assert_eq!(Op::MixMaterial.name(), "mix_material");
    }
}
