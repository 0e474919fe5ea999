//! What each node of a tree becomes: the library item or naga expression
//! of every built-in (one table, `plan_call`), and what a surface needs
//! from the module before anything is built (`needs`).

use super::*;

/// How a built-in call is lowered.
#[derive(Clone, Debug)]
pub(super) enum Plan {
    Math(MathFunction),
    Clamp,
    Radians,
    /// A library function taking the operands in order.
    Helper {
        key: Key,
        name: String,
    },
    /// `sh_splineN_T(t, array(k0, ..))`.
    Spline {
        key: Key,
        name: String,
        elem: Type,
    },
    /// `sh_sample(tex, st, filter, wrap)`.
    Sample {
        key: Key,
        name: String,
        linear: bool,
    },
    /// `sh_project(sh_projectors[k], p)`.
    Project {
        key: Key,
        name: String,
    },
    /// `sh_phong(ka, kd, ks, q, normal, P, I, input.visible)`.
    Phong {
        key: Key,
        name: String,
    },
    Identity,
}

impl Plan {
    pub(super) fn key(&self) -> Option<&Key> {
        match self {
            Plan::Helper { key, .. }
            | Plan::Spline { key, .. }
            | Plan::Sample { key, .. }
            | Plan::Project { key, .. }
            | Plan::Phong { key, .. } => Some(key),
            _ => None,
        }
    }
}

pub(super) fn suffix(t: Type) -> Result<&'static str, String> {
    Ok(match t {
        Type::Float => "f",
        Type::Vec2 => "vec2f",
        Type::Vec3 | Type::Color | Type::Material => "vec3f",
        Type::Vec4 => "vec4f",
        other => return Err(format!("no float type for {other}")),
    })
}

pub(super) fn typed(base: &str, t: Type) -> Result<Plan, String> {
    let s = suffix(t)?;
    Ok(Plan::Helper { key: Key::typed(base, s), name: format!("sh_{base}_{s}") })
}

pub(super) fn plain(base: &str) -> Plan {
    Plan::Helper { key: Key::plain(base), name: format!("sh_{base}") }
}

/// The library's lowering of each built-in: the one table from `Op` to the
/// WGSL that implements it. `filtered`: the node is a `Node::Filtered`, the
/// only form of a filtering built-in (footprint included) the back end takes.
pub(super) fn plan_call(op: Op, filtered: bool, tys: &[Type]) -> Result<Plan, String> {
    let t0 = tys.first().copied().unwrap_or(Type::Float);
    let width = t0.width();
    match (op.is_filtering(), filtered) {
        (true, false) => {
            return Err(format!("`{}` reached the back end without its footprint operands", op.name()));
        }
        (false, true) => return Err(format!("`{}` has no filtered form", op.name())),
        _ => {}
    }
    Ok(match op {
        Op::Abs => Plan::Math(MathFunction::Abs),
        Op::Floor => Plan::Math(MathFunction::Floor),
        Op::Ceil => Plan::Math(MathFunction::Ceil),
        Op::Sign => Plan::Math(MathFunction::Sign),
        Op::Atan => Plan::Math(MathFunction::Atan),
        Op::Saturate => Plan::Math(MathFunction::Saturate),
        Op::Erf => typed("erf", t0)?,
        Op::Erfc => typed("erfc", t0)?,
        Op::Min => Plan::Math(MathFunction::Min),
        Op::Max => Plan::Math(MathFunction::Max),
        Op::Clamp => Plan::Clamp,
        Op::Radians => Plan::Radians,
        Op::Fract => typed("fract", t0)?,
        Op::Sqrt => typed("sqrt", t0)?,
        Op::InverseSqrt => typed("inversesqrt", t0)?,
        Op::Exp => typed("exp", t0)?,
        Op::Exp2 => typed("exp2", t0)?,
        Op::Log => typed("log", t0)?,
        Op::Log2 => typed("log2", t0)?,
        Op::Sin => typed("sin", t0)?,
        Op::Cos => typed("cos", t0)?,
        Op::Tan => typed("tan", t0)?,
        Op::Asin => typed("asin", t0)?,
        Op::Acos => typed("acos", t0)?,
        Op::Degrees => typed("degrees", t0)?,
        Op::Pow => typed("pow", t0)?,
        Op::Mod => typed("mod", t0)?,
        Op::Step => typed("step", t0)?,
        Op::Atan2 => typed("atan2", t0)?,
        Op::Mix => typed("mix", t0)?,
        Op::Smoothstep => typed("smoothstep", t0)?,
        Op::Length => typed("length", t0)?,
        Op::Distance => typed("distance", t0)?,
        Op::Dot => typed("dot", t0)?,
        Op::Normalize => typed("normalize", t0)?,
        Op::Cross => plain("cross"),
        Op::Reflect => plain("reflect"),
        Op::Luminance => plain("luminance"),
        Op::Noise => plain(&format!("noise{width}d")),
        Op::UNoise => plain(&format!("unoise{width}d")),
        Op::VNoise => plain("vnoise3d"),
        Op::Fbm => plain(&format!("fbm{width}d")),
        Op::Turbulence => plain(&format!("turbulence{width}d")),
        Op::Filterwidth => typed("filterwidth", t0)?,
        Op::Checker => plain(&format!("checker{width}d")),
        Op::BrickMortar => plain("brick_mortar"),
        Op::BrickId => plain("brick_id"),
        Op::Spline => {
            let elem = tys.get(1).copied().unwrap_or(Type::Float);
            let s = suffix(elem)?;
            let knots = tys.len() - 1;
            Plan::Spline { key: Key::spline(s, knots), name: format!("sh_spline{knots}_{s}"), elem }
        }
        Op::Sample => Plan::Sample { key: Key::plain("sample"), name: "sh_sample".into(), linear: false },
        Op::SampleNormal => {
            Plan::Sample { key: Key::plain("sample_normal"), name: "sh_sample_normal".into(), linear: true }
        }
        Op::SampleData => Plan::Sample { key: Key::plain("sample_data"), name: "sh_sample_data".into(), linear: true },
        Op::Planar => plain("planar"),
        Op::Cylindrical => plain("cylindrical"),
        Op::Spherical => plain("spherical"),
        Op::Project => Plan::Project { key: Key::plain("project"), name: "sh_project".into() },
        Op::TangentSpace => plain("tangent_space"),
        Op::ObjectSpace => plain("object_space"),
        Op::Bump => plain("bump"),
        Op::Phong => Plan::Phong { key: Key::plain("phong"), name: "sh_phong".into() },
        Op::Emission => Plan::Identity,
        Op::MixMaterial => plain("mix_material"),
        Op::AddMaterial => plain("add_material"),
        Op::ScaleMaterial => plain("scale_material"),
    })
}

/// The plan of a float `/` or `%`.
pub(super) fn plan_binary(op: BinaryOp, ty: Type) -> Result<Option<Plan>, String> {
    Ok(match op {
        BinaryOp::Div if ty.is_float_like() => Some(typed("div", ty)?),
        BinaryOp::Rem if ty.is_float_like() => Some(typed("rem", ty)?),
        _ => None,
    })
}

/// What a surface needs from the module, found before anything is built.
pub(super) struct Needs {
    pub(super) keys: BTreeSet<Key>,
    pub(super) plans: Vec<Option<Plan>>,
    pub(super) live: Vec<bool>,
    pub(super) uses: Vec<u32>,
    /// Per texture slot: read by `sample`, read as data (`sample_normal`, `sample_data`).
    pub(super) textures: Vec<(bool, bool)>,
    pub(super) phong: bool,
    pub(super) project: bool,
}

pub(super) fn needs(tree: &ShadeTree) -> Result<Needs, Error> {
    let err = |m: String| internal(Some(&tree.name), m);
    let live = tree.live();
    let mut uses = vec![0u32; tree.len()];
    let mut plans = vec![None; tree.len()];
    let mut keys = BTreeSet::new();
    let mut textures = vec![(false, false); tree.textures.len()];
    let (mut phong, mut project) = (false, false);
    for (i, node) in tree.nodes.iter().enumerate() {
        if !live[i] {
            continue;
        }
        for op in node.operands() {
            uses[op.index()] += 1;
        }
        let plan = match node {
            Node::Call(op, args) | Node::Filtered(op, args) => {
                let tys: Vec<Type> = args.iter().map(|a| tree.ty(*a)).collect();
                let filtered = matches!(node, Node::Filtered(..));
                let plan = plan_call(*op, filtered, &tys).map_err(err)?;
                match &plan {
                    Plan::Sample { linear, .. } => match tree.constant(args[0]) {
                        Some(Constant::Texture(t)) if t.index() < textures.len() => {
                            let u = &mut textures[t.index()];
                            if *linear {
                                u.1 = true;
                            } else {
                                u.0 = true;
                            }
                        }
                        _ => return Err(err(format!("node %{i}: texture operand is not a texture slot"))),
                    },
                    Plan::Phong { .. } => phong = true,
                    Plan::Project { .. } => project = true,
                    _ => {}
                }
                Some(plan)
            }
            Node::Binary(op, _, _) => plan_binary(*op, tree.ty(shade_ir::NodeId(i as u32))).map_err(err)?,
            _ => None,
        };
        if let Some(k) = plan.as_ref().and_then(Plan::key) {
            keys.insert(k.clone());
        }
        plans[i] = plan;
    }
    Ok(Needs { keys, plans, live, uses, textures, phong, project })
}
