//! Shade trees to naga IR: the library items a module needs, its resource
//! variables, one function per surface and the entry points.

use std::collections::{BTreeMap, BTreeSet};
use std::num::NonZeroU32;

use naga::{
    AddressSpace, ArraySize, BinaryOperator, Block, Expression, Function, FunctionArgument, FunctionResult,
    GlobalVariable, Handle, Literal, MathFunction, Module, ResourceBinding, ScalarKind, Span, Statement, StructMember,
    SwizzleComponent, TypeInner, UnaryOperator, VectorSize,
};
use shade_ir::{BinaryOp, Constant, Global, Node, Op, ShadeTree, Type, UnaryOp, Wrap};

use crate::library::{self, Key};
use crate::{
    Binding, Entry, Error, Footprint, Layout, ParamBlock, ParamBlocks, ParamLayout, Resource, SurfaceStats, internal,
    written_name,
};

/// Scene-wide resources: `sh_scene` (binding 0), `sh_lights` (1),
/// `sh_projectors` (2).
pub const GROUP_SCENE: u32 = 0;
/// Each surface's uniform block and textures, numbered on across surfaces.
pub const GROUP_SURFACE: u32 = 1;
/// The compute entry points' `sh_inputs` (0) and `sh_outputs` (1).
pub const GROUP_ENTRY: u32 = 2;

/// Expressions deeper than this are given a `let` of their own, so naga's
/// writers (which recurse over inlined expressions) never recurse deeply.
const MAX_INLINE_DEPTH: u32 = 8;

pub struct Built {
    pub module: Module,
    pub stats: Vec<SurfaceStats>,
    pub bindings: Vec<Binding>,
    /// A comment for the top of the WGSL text.
    pub header: String,
}

/// How a built-in call is lowered.
#[derive(Clone, Debug)]
enum Plan {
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
    fn key(&self) -> Option<&Key> {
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

fn suffix(t: Type) -> Result<&'static str, String> {
    Ok(match t {
        Type::Float => "f",
        Type::Vec2 => "vec2f",
        Type::Vec3 | Type::Color | Type::Material => "vec3f",
        Type::Vec4 => "vec4f",
        other => return Err(format!("no float type for {other}")),
    })
}

fn typed(base: &str, t: Type) -> Result<Plan, String> {
    let s = suffix(t)?;
    Ok(Plan::Helper { key: Key::typed(base, s), name: format!("sh_{base}_{s}") })
}

fn plain(base: &str) -> Plan {
    Plan::Helper { key: Key::plain(base), name: format!("sh_{base}") }
}

/// The library's lowering of each built-in: the one table from `Op` to the
/// WGSL that implements it.
fn plan_call(op: Op, tys: &[Type]) -> Result<Plan, String> {
    let t0 = tys.first().copied().unwrap_or(Type::Float);
    let width = t0.width();
    let unexpanded = || Err(format!("`{}` reached the back end without its footprint operands", op.name()));
    Ok(match op {
        Op::Abs => Plan::Math(MathFunction::Abs),
        Op::Floor => Plan::Math(MathFunction::Floor),
        Op::Ceil => Plan::Math(MathFunction::Ceil),
        Op::Sign => Plan::Math(MathFunction::Sign),
        Op::Atan => Plan::Math(MathFunction::Atan),
        Op::Saturate => Plan::Math(MathFunction::Saturate),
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
        Op::Fbm | Op::Turbulence if tys.len() != 5 => return unexpanded(),
        Op::Fbm => plain(&format!("fbm{width}d")),
        Op::Turbulence => plain(&format!("turbulence{width}d")),
        Op::Filterwidth if tys.len() != 2 => return unexpanded(),
        Op::Filterwidth => typed("filterwidth", t0)?,
        Op::Checker if tys.len() != 2 => return unexpanded(),
        Op::Checker => plain(&format!("checker{width}d")),
        Op::BrickMortar if tys.len() != 3 => return unexpanded(),
        Op::BrickMortar => plain("brick_mortar"),
        Op::BrickId => plain("brick_id"),
        Op::Spline => {
            let elem = tys.get(1).copied().unwrap_or(Type::Float);
            let s = suffix(elem)?;
            let knots = tys.len() - 1;
            Plan::Spline { key: Key::spline(s, knots), name: format!("sh_spline{knots}_{s}"), elem }
        }
        Op::Sample | Op::SampleNormal | Op::SampleData if tys.len() != 4 => return unexpanded(),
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
        Op::Bump if tys.len() != 6 => return unexpanded(),
        Op::Bump => plain("bump"),
        Op::Phong => Plan::Phong { key: Key::plain("phong"), name: "sh_phong".into() },
        Op::Emission => Plan::Identity,
        Op::MixMaterial => plain("mix_material"),
        Op::AddMaterial => plain("add_material"),
        Op::ScaleMaterial => plain("scale_material"),
    })
}

/// The plan of a float `/` or `%`.
fn plan_binary(op: BinaryOp, ty: Type) -> Result<Option<Plan>, String> {
    Ok(match op {
        BinaryOp::Div if ty.is_float_like() => Some(typed("div", ty)?),
        BinaryOp::Rem if ty.is_float_like() => Some(typed("rem", ty)?),
        _ => None,
    })
}

/// What a surface needs from the module, found before anything is built.
struct Needs {
    keys: BTreeSet<Key>,
    plans: Vec<Option<Plan>>,
    live: Vec<bool>,
    uses: Vec<u32>,
    /// Per texture slot: read by `sample`, read as data (`sample_normal`, `sample_data`).
    textures: Vec<(bool, bool)>,
    phong: bool,
    project: bool,
}

fn needs(tree: &ShadeTree) -> Result<Needs, Error> {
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
            Node::Call(op, args) => {
                let tys: Vec<Type> = args.iter().map(|a| tree.ty(*a)).collect();
                let plan = plan_call(*op, &tys).map_err(err)?;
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

/// Adds a type to the module (or finds the equal one).
fn ty(module: &mut Module, inner: TypeInner) -> Handle<naga::Type> {
    module.types.insert(naga::Type { name: None, inner }, Span::UNDEFINED)
}

fn scalar_of(t: Type) -> naga::Scalar {
    match t {
        Type::Bool => naga::Scalar::BOOL,
        Type::Int => naga::Scalar::I32,
        _ => naga::Scalar::F32,
    }
}

fn vector_size(n: usize) -> VectorSize {
    match n {
        2 => VectorSize::Bi,
        3 => VectorSize::Tri,
        _ => VectorSize::Quad,
    }
}

/// The naga type of a shade type (materials are their radiance, vec3).
fn shade_ty(module: &mut Module, t: Type) -> Handle<naga::Type> {
    let inner = match t {
        Type::Bool | Type::Int | Type::Float => TypeInner::Scalar(scalar_of(t)),
        Type::Material => TypeInner::Vector { size: VectorSize::Tri, scalar: naga::Scalar::F32 },
        _ => TypeInner::Vector { size: vector_size(t.width()), scalar: naga::Scalar::F32 },
    };
    ty(module, inner)
}

/// Uniform-block member of a parameter type: WGSL type, naga type, align, size.
fn param_member(t: Type) -> (&'static str, TypeInner, u32, u32) {
    let v = |n| TypeInner::Vector { size: vector_size(n), scalar: naga::Scalar::F32 };
    match t {
        Type::Bool => ("u32", TypeInner::Scalar(naga::Scalar::U32), 4, 4),
        Type::Int => ("i32", TypeInner::Scalar(naga::Scalar::I32), 4, 4),
        Type::Wrap => ("u32", TypeInner::Scalar(naga::Scalar::U32), 4, 4),
        Type::Vec2 => ("vec2<f32>", v(2), 8, 8),
        Type::Vec3 | Type::Color => ("vec3<f32>", v(3), 16, 12),
        Type::Vec4 => ("vec4<f32>", v(4), 16, 16),
        _ => ("f32", TypeInner::Scalar(naga::Scalar::F32), 4, 4),
    }
}

fn round_up(x: u32, a: u32) -> u32 {
    x.div_ceil(a) * a
}

/// Appends expressions and statements to a function, covering every
/// expression that needs it with an `Emit`.
struct FnBuilder {
    f: Function,
    emit_from: usize,
}

impl FnBuilder {
    fn new(f: Function) -> FnBuilder {
        let emit_from = f.expressions.len();
        FnBuilder { f, emit_from }
    }
    fn flush(&mut self) {
        let len = self.f.expressions.len();
        if len > self.emit_from {
            let range = self.f.expressions.range_from(self.emit_from);
            self.f.body.push(Statement::Emit(range), Span::UNDEFINED);
        }
        self.emit_from = len;
    }
    fn expr(&mut self, e: Expression) -> Handle<Expression> {
        if e.needs_pre_emit() {
            self.flush();
            let h = self.f.expressions.append(e, Span::UNDEFINED);
            self.emit_from = self.f.expressions.len();
            h
        } else {
            self.f.expressions.append(e, Span::UNDEFINED)
        }
    }
    fn stmt(&mut self, s: Statement) {
        self.flush();
        self.f.body.push(s, Span::UNDEFINED);
    }
    fn call(&mut self, function: Handle<Function>, arguments: Vec<Handle<Expression>>) -> Handle<Expression> {
        self.flush();
        let result = self.f.expressions.append(Expression::CallResult(function), Span::UNDEFINED);
        self.emit_from = self.f.expressions.len();
        self.f.body.push(Statement::Call { function, arguments, result: Some(result) }, Span::UNDEFINED);
        result
    }
    fn name(&mut self, h: Handle<Expression>, name: String) {
        self.f.named_expressions.insert(h, name);
    }
    fn finish(mut self) -> Function {
        self.flush();
        self.f
    }
}

fn literal_f32(x: f64) -> Result<Literal, String> {
    let v = x as f32;
    if v.is_finite() { Ok(Literal::F32(v)) } else { Err(format!("constant {x} does not fit in f32")) }
}

/// The member of `ShadeInput` that holds the shadow mask: the one after
/// the globals (`shade_ir::SHADING_POINT`).
const VISIBLE_MEMBER: u32 = shade_ir::SHADING_POINT.len() as u32;

/// The member of `ShadeInput` that holds a global: its row of
/// `shade_ir::SHADING_POINT`, from which the struct is generated.
fn global_member(g: Global) -> u32 {
    g as u32
}

fn wrap_code(w: Wrap) -> u32 {
    w.code()
}

/// Module-wide handles the surfaces refer to.
struct Shared {
    functions: BTreeMap<String, Handle<Function>>,
    shade_input: Handle<naga::Type>,
    projectors: Option<Handle<GlobalVariable>>,
    projector_index: BTreeMap<String, u32>,
}

/// A texture slot's variables: read as colour, read as linear data.
type SlotVars = (Option<Handle<GlobalVariable>>, Option<Handle<GlobalVariable>>);

/// A surface's resources, made before its function.
struct SurfaceVars {
    /// The uniform block's variable and, when the blocks are packed, the
    /// surface's member of it.
    params: Option<(Handle<GlobalVariable>, Option<u32>)>,
    /// Per slot: the colour and the linear texture variable.
    textures: Vec<SlotVars>,
}

struct Lowerer<'a> {
    module: &'a mut Module,
    shared: &'a Shared,
    vars: &'a SurfaceVars,
    tree: &'a ShadeTree,
    needs: &'a Needs,
    b: FnBuilder,
    input: Handle<Expression>,
    values: Vec<Option<Handle<Expression>>>,
    globals: BTreeMap<Global, Handle<Expression>>,
    visible: Option<Handle<Expression>>,
    /// Loaded projector matrices, by index.
    matrices: BTreeMap<u32, Handle<Expression>>,
    depth: Vec<u32>,
}

impl Lowerer<'_> {
    fn err(&self, i: usize, m: impl std::fmt::Display) -> Error {
        internal(Some(&self.tree.name), format!("node %{i}: {m}"))
    }

    fn value(&self, i: usize, op: shade_ir::NodeId) -> Result<Handle<Expression>, Error> {
        self.values
            .get(op.index())
            .copied()
            .flatten()
            .ok_or_else(|| self.err(i, format!("operand %{} has no value", op.0)))
    }

    fn function(&self, i: usize, name: &str) -> Result<Handle<Function>, Error> {
        self.shared
            .functions
            .get(name)
            .copied()
            .ok_or_else(|| self.err(i, format!("library function `{name}` is missing")))
    }

    fn global(&mut self, g: Global) -> Handle<Expression> {
        if let Some(h) = self.globals.get(&g) {
            return *h;
        }
        let h = self.b.expr(Expression::AccessIndex { base: self.input, index: global_member(g) });
        self.b.name(h, g.name().to_string());
        self.globals.insert(g, h);
        h
    }

    /// `input.visible`: the shadow mask (bit k clear: light k is occluded).
    fn visible(&mut self) -> Handle<Expression> {
        if let Some(h) = self.visible {
            return h;
        }
        let h = self.b.expr(Expression::AccessIndex { base: self.input, index: VISIBLE_MEMBER });
        self.b.name(h, "visible".to_string());
        self.visible = Some(h);
        h
    }

    fn literal(&mut self, l: Literal) -> Handle<Expression> {
        self.b.expr(Expression::Literal(l))
    }

    fn constant(&mut self, i: usize, c: &Constant) -> Result<Option<Handle<Expression>>, Error> {
        Ok(Some(match *c {
            Constant::Bool(b) => self.literal(Literal::Bool(b)),
            Constant::Int(v) => self.literal(Literal::I32(v)),
            Constant::Float(x) => {
                let l = literal_f32(x).map_err(|m| self.err(i, m))?;
                self.literal(l)
            }
            Constant::Vector { ty: t, c } => {
                let mut components = Vec::new();
                for x in &c[..t.width()] {
                    let l = literal_f32(*x).map_err(|m| self.err(i, m))?;
                    components.push(self.literal(l));
                }
                let ty = shade_ty(self.module, t);
                self.b.expr(Expression::Compose { ty, components })
            }
            Constant::Texture(_) | Constant::Wrap(_) | Constant::Projector(_) => return Ok(None),
        }))
    }

    fn math(&mut self, fun: MathFunction, args: &[Handle<Expression>]) -> Handle<Expression> {
        self.b.expr(Expression::Math {
            fun,
            arg: args[0],
            arg1: args.get(1).copied(),
            arg2: args.get(2).copied(),
            arg3: None,
        })
    }

    fn lower_node(&mut self, i: usize) -> Result<Option<Handle<Expression>>, Error> {
        let tree = self.tree;
        let node = &tree.nodes[i];
        let ty = tree.types[i];
        Ok(Some(match node {
            Node::Const(c) => return self.constant(i, c),
            Node::Global(g) => self.global(*g),
            Node::Param(p) => {
                let (var, member) = self.vars.params.ok_or_else(|| self.err(i, "a parameter but no uniform block"))?;
                let mut base = self.b.expr(Expression::GlobalVariable(var));
                if let Some(m) = member {
                    base = self.b.expr(Expression::AccessIndex { base, index: m });
                }
                let ptr = self.b.expr(Expression::AccessIndex { base, index: p.0 });
                let load = self.b.expr(Expression::Load { pointer: ptr });
                let h = if ty == Type::Bool {
                    self.b.name(load, format!("{}_bits", shade_ir::field_name(&tree.params[p.index()].name)));
                    let zero = self.literal(Literal::U32(0));
                    self.b.expr(Expression::Binary { op: BinaryOperator::NotEqual, left: load, right: zero })
                } else {
                    load
                };
                self.b.name(h, shade_ir::field_name(&tree.params[p.index()].name));
                h
            }
            Node::Unary(op, a) => {
                let expr = self.value(i, *a)?;
                let op = match op {
                    UnaryOp::Neg => UnaryOperator::Negate,
                    UnaryOp::Not => UnaryOperator::LogicalNot,
                };
                self.b.expr(Expression::Unary { op, expr })
            }
            Node::Binary(op, a, c) => {
                let (left, right) = (self.value(i, *a)?, self.value(i, *c)?);
                if let Some(Plan::Helper { name, .. }) = &self.needs.plans[i] {
                    let f = self.function(i, name)?;
                    self.b.call(f, vec![left, right])
                } else {
                    let op = match op {
                        BinaryOp::Add => BinaryOperator::Add,
                        BinaryOp::Sub => BinaryOperator::Subtract,
                        BinaryOp::Mul => BinaryOperator::Multiply,
                        BinaryOp::Div => BinaryOperator::Divide,
                        BinaryOp::Rem => BinaryOperator::Modulo,
                        BinaryOp::Lt => BinaryOperator::Less,
                        BinaryOp::Le => BinaryOperator::LessEqual,
                        BinaryOp::Gt => BinaryOperator::Greater,
                        BinaryOp::Ge => BinaryOperator::GreaterEqual,
                        BinaryOp::Eq => BinaryOperator::Equal,
                        BinaryOp::Ne => BinaryOperator::NotEqual,
                        BinaryOp::And => BinaryOperator::LogicalAnd,
                        BinaryOp::Or => BinaryOperator::LogicalOr,
                    };
                    self.b.expr(Expression::Binary { op, left, right })
                }
            }
            Node::Select { cond, accept, reject } => {
                let condition = self.value(i, *cond)?;
                let accept = self.value(i, *accept)?;
                let reject = self.value(i, *reject)?;
                self.b.expr(Expression::Select { condition, accept, reject })
            }
            Node::Convert(a) => {
                let expr = self.value(i, *a)?;
                let from = tree.ty(*a);
                match (from, ty) {
                    (Type::Vec3, Type::Color) | (Type::Color, Type::Vec3) => expr,
                    (_, Type::Float) => self.b.expr(Expression::As { expr, kind: ScalarKind::Float, convert: Some(4) }),
                    (_, Type::Int) => self.b.expr(Expression::As { expr, kind: ScalarKind::Sint, convert: Some(4) }),
                    _ => return Err(self.err(i, format!("no conversion from {from} to {ty}"))),
                }
            }
            Node::Splat(a) => {
                let value = self.value(i, *a)?;
                self.b.expr(Expression::Splat { size: vector_size(ty.width()), value })
            }
            Node::Compose(parts) => {
                let mut components = Vec::new();
                for p in parts {
                    components.push(self.value(i, *p)?);
                }
                let t = shade_ty(self.module, ty);
                self.b.expr(Expression::Compose { ty: t, components })
            }
            Node::Swizzle(a, s) => {
                let vector = self.value(i, *a)?;
                let idx = s.indices();
                if idx.len() == 1 {
                    self.b.expr(Expression::AccessIndex { base: vector, index: idx[0] as u32 })
                } else {
                    let comp = |k: usize| match idx.get(k).copied().unwrap_or(0) {
                        0 => SwizzleComponent::X,
                        1 => SwizzleComponent::Y,
                        2 => SwizzleComponent::Z,
                        _ => SwizzleComponent::W,
                    };
                    self.b.expr(Expression::Swizzle {
                        size: vector_size(idx.len()),
                        vector,
                        pattern: [comp(0), comp(1), comp(2), comp(3)],
                    })
                }
            }
            Node::Call(_, args) => {
                let plan = self.needs.plans[i].clone().ok_or_else(|| self.err(i, "call without a plan"))?;
                return self.lower_call(i, &plan, args).map(Some);
            }
        }))
    }

    fn lower_call(&mut self, i: usize, plan: &Plan, args: &[shade_ir::NodeId]) -> Result<Handle<Expression>, Error> {
        let tree = self.tree;
        let vals = |s: &Self| -> Result<Vec<Handle<Expression>>, Error> {
            args.iter().filter(|a| !tree.ty(**a).is_static()).map(|a| s.value(i, *a)).collect()
        };
        Ok(match plan {
            Plan::Math(fun) => {
                let v = vals(self)?;
                self.math(*fun, &v)
            }
            Plan::Clamp => {
                let v = vals(self)?;
                let lo = self.math(MathFunction::Max, &[v[0], v[1]]);
                self.math(MathFunction::Min, &[lo, v[2]])
            }
            Plan::Radians => {
                let v = vals(self)?;
                let k = self.literal(Literal::F32((std::f64::consts::PI / 180.0) as f32));
                let k = if tree.ty(args[0]).is_vector() {
                    self.b.expr(Expression::Splat { size: vector_size(tree.ty(args[0]).width()), value: k })
                } else {
                    k
                };
                self.b.expr(Expression::Binary { op: BinaryOperator::Multiply, left: v[0], right: k })
            }
            Plan::Identity => vals(self)?[0],
            Plan::Helper { name, .. } => {
                let f = self.function(i, name)?;
                let v = vals(self)?;
                self.b.call(f, v)
            }
            Plan::Spline { name, elem, .. } => {
                let f = self.function(i, name)?;
                let v = vals(self)?;
                let (base, stride) = if *elem == Type::Float { (Type::Float, 4) } else { (Type::Vec3, 16) };
                let base = shade_ty(self.module, base);
                let n = NonZeroU32::new((v.len() - 1) as u32).ok_or_else(|| self.err(i, "spline without knots"))?;
                let array = ty(self.module, TypeInner::Array { base, size: ArraySize::Constant(n), stride });
                let knots = self.b.expr(Expression::Compose { ty: array, components: v[1..].to_vec() });
                self.b.call(f, vec![v[0], knots])
            }
            Plan::Sample { name, linear, .. } => {
                let f = self.function(i, name)?;
                let slot = match tree.constant(args[0]) {
                    Some(Constant::Texture(t)) => t.index(),
                    _ => return Err(self.err(i, "texture operand is not a constant")),
                };
                // A constant mode, or a `wrap` parameter's uniform (u32).
                let wrap = match (tree.constant(args[2]), tree.node(args[2])) {
                    (Some(Constant::Wrap(w)), _) => Some(*w),
                    (_, Node::Param(_)) => None,
                    _ => return Err(self.err(i, "wrap operand is neither a constant nor a parameter")),
                };
                let (color, data) = self.vars.textures.get(slot).copied().unwrap_or((None, None));
                let var =
                    if *linear { data } else { color }.ok_or_else(|| self.err(i, "texture slot has no variable"))?;
                let tex = self.b.expr(Expression::GlobalVariable(var));
                let st = self.value(i, args[1])?;
                let filter = self.value(i, args[3])?;
                let w = match wrap {
                    Some(w) => self.literal(Literal::U32(wrap_code(w))),
                    None => self.value(i, args[2])?,
                };
                self.b.call(f, vec![tex, st, filter, w])
            }
            Plan::Project { name, .. } => {
                let f = self.function(i, name)?;
                let pname = match tree.constant(args[1]) {
                    Some(Constant::Projector(p)) => tree.projectors.get(p.index()).cloned(),
                    _ => None,
                }
                .ok_or_else(|| self.err(i, "projector operand is not a projector"))?;
                let k = *self.shared.projector_index.get(&pname).ok_or_else(|| self.err(i, "unknown projector"))?;
                let m = match self.matrices.get(&k) {
                    Some(m) => *m,
                    None => {
                        let var = self.shared.projectors.ok_or_else(|| self.err(i, "no projector array"))?;
                        let base = self.b.expr(Expression::GlobalVariable(var));
                        let ptr = self.b.expr(Expression::AccessIndex { base, index: k });
                        let m = self.b.expr(Expression::Load { pointer: ptr });
                        self.b.name(m, written_name(&format!("projector_{pname}")));
                        self.matrices.insert(k, m);
                        m
                    }
                };
                let p = self.value(i, args[0])?;
                self.b.call(f, vec![m, p])
            }
            Plan::Phong { name, .. } => {
                let f = self.function(i, name)?;
                let mut v = vals(self)?;
                v.push(self.global(Global::P));
                v.push(self.global(Global::I));
                v.push(self.visible());
                self.b.call(f, v)
            }
        })
    }

    fn run(mut self) -> Result<Function, Error> {
        let tree = self.tree;
        for i in 0..tree.len() {
            if !self.needs.live[i] {
                continue;
            }
            let h = self.lower_node(i)?;
            self.values[i] = h;
            let node = &tree.nodes[i];
            let leaf = matches!(node, Node::Const(_) | Node::Global(_) | Node::Param(_));
            let is_call = matches!(node, Node::Call(..)) || matches!(self.needs.plans[i], Some(Plan::Helper { .. }));
            let Some(h) = h else { continue };
            if leaf || is_call || self.b.f.expressions[h].needs_pre_emit() {
                // Calls are bound by `let` anyway; leaves are named or trivial.
                if is_call && self.needs.uses[i] > 1 {
                    self.b.name(h, format!("n{i}"));
                }
                continue;
            }
            let d = 1 + node.operands().iter().map(|o| self.depth[o.index()]).max().unwrap_or(0);
            if self.needs.uses[i] > 1 || d >= MAX_INLINE_DEPTH {
                if !self.b.f.named_expressions.contains_key(&h) {
                    self.b.name(h, format!("n{i}"));
                }
                self.depth[i] = 0;
            } else {
                self.depth[i] = d;
            }
        }
        let root = self.value(tree.root.index(), tree.root)?;
        let one = self.literal(Literal::F32(1.0));
        let vec4 = ty(self.module, TypeInner::Vector { size: VectorSize::Quad, scalar: naga::Scalar::F32 });
        let out = self.b.expr(Expression::Compose { ty: vec4, components: vec![root, one] });
        self.b.stmt(Statement::Return { value: Some(out) });
        Ok(self.b.finish())
    }
}

fn global_var(
    module: &mut Module,
    name: String,
    space: AddressSpace,
    group: u32,
    binding: u32,
    ty: Handle<naga::Type>,
) -> Handle<GlobalVariable> {
    module.global_variables.append(
        GlobalVariable {
            name: Some(name),
            space,
            binding: Some(ResourceBinding { group, binding }),
            ty,
            init: None,
            memory_decorations: Default::default(),
        },
        Span::UNDEFINED,
    )
}

fn find_type(module: &Module, name: &str) -> Result<Handle<naga::Type>, Error> {
    module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .map(|(h, _)| h)
        .ok_or_else(|| internal(None, format!("the library defines no type `{name}`")))
}

fn find_global(module: &Module, name: &str) -> Result<Handle<GlobalVariable>, Error> {
    module
        .global_variables
        .iter()
        .find(|(_, g)| g.name.as_deref() == Some(name))
        .map(|(h, _)| h)
        .ok_or_else(|| internal(None, format!("the library defines no variable `{name}`")))
}

/// A surface's uniform block: its members' layout, its struct type
/// (`Params_<surface>`, none without parameters) and its size.
type SurfaceBlock = (Vec<ParamLayout>, Option<Handle<naga::Type>>, u32);

fn param_block(module: &mut Module, tree: &ShadeTree) -> SurfaceBlock {
    let mut layout = Vec::new();
    let mut members = Vec::new();
    let (mut offset, mut align) = (0u32, 4u32);
    for p in &tree.params {
        let (wgsl, inner, a, size) = param_member(p.ty);
        offset = round_up(offset, a);
        align = align.max(a);
        let t = ty(module, inner);
        members.push(StructMember { name: Some(shade_ir::field_name(&p.name)), ty: t, binding: None, offset });
        let default = p.default.components().unwrap_or_default();
        layout.push(ParamLayout { name: p.name.clone(), wgsl_type: wgsl, offset, size, default });
        offset += size;
    }
    if members.is_empty() {
        return (layout, None, 0);
    }
    let params_size = round_up(offset, align);
    let st = module.types.insert(
        naga::Type {
            name: Some(format!("Params_{}", tree.name)),
            inner: TypeInner::Struct { members, span: params_size },
        },
        Span::UNDEFINED,
    );
    (layout, Some(st), params_size)
}

/// The packed parameter blocks ([`ParamBlocks::Packed`]): every surface's
/// block made first, then one struct of them at multiples of 16 bytes (the
/// uniform address space aligns a struct member to 16 and lets nothing
/// follow it closer than its size rounded up to 16).
struct Packed {
    blocks: Vec<Option<SurfaceBlock>>,
    /// Per surface, its member of the struct.
    member: Vec<Option<u32>>,
    var: Option<(Handle<GlobalVariable>, Binding)>,
}

fn packed_blocks(module: &mut Module, trees: &[ShadeTree], binding: u32) -> Packed {
    let blocks: Vec<_> = trees.iter().map(|t| param_block(module, t)).collect();
    let mut members = Vec::new();
    let mut described = Vec::new();
    let mut member = Vec::new();
    let mut offset = 0u32;
    for (tree, (_, st, size)) in trees.iter().zip(&blocks) {
        let Some(st) = st else {
            member.push(None);
            continue;
        };
        offset = round_up(offset, 16);
        member.push(Some(members.len() as u32));
        members.push(StructMember { name: Some(tree.name.clone()), ty: *st, binding: None, offset });
        described.push(ParamBlock {
            surface: tree.name.clone(),
            member: written_name(&tree.name),
            offset,
            size: *size,
        });
        offset += round_up(*size, 16);
    }
    let var = if members.is_empty() {
        None
    } else {
        let size = round_up(offset, 16);
        let st = module.types.insert(
            naga::Type { name: Some("Params".into()), inner: TypeInner::Struct { members, span: size } },
            Span::UNDEFINED,
        );
        let v = global_var(module, "sh_params".into(), AddressSpace::Uniform, GROUP_SURFACE, binding, st);
        let b = Binding {
            group: GROUP_SURFACE,
            binding,
            name: "sh_params".into(),
            resource: Resource::ParamBlocks { blocks: described, size },
        };
        Some((v, b))
    };
    Packed { blocks: blocks.into_iter().map(Some).collect(), member, var }
}

/// Builds the module for the expanded, verified `trees`.
pub fn build(trees: &[ShadeTree], entry: Entry, footprint: Footprint, layout: &Layout) -> Result<Built, Error> {
    let all_needs: Vec<Needs> = trees.iter().map(needs).collect::<Result<_, _>>()?;
    // The fragment entries' shading-point helper and its library item.
    let (fragment_key, fragment_helper) = match footprint {
        Footprint::Derivatives => ("fragment", "sh_fragment_input"),
        Footprint::Zero => ("fragment_unfiltered", "sh_fragment_input_unfiltered"),
    };
    let mut keys: BTreeSet<Key> = BTreeSet::new();
    keys.insert(Key::plain("shade_input"));
    if entry == Entry::Fragment {
        keys.insert(Key::plain(fragment_key));
    }
    for n in &all_needs {
        keys.extend(n.keys.iter().cloned());
    }
    let (text, _) = library::closure(&keys).map_err(|m| internal(None, m))?;
    let mut module = naga::front::wgsl::parse_str(&text)
        .map_err(|e| internal(None, format!("the built-in library does not parse: {}", e.emit_to_string(&text))))?;
    let functions: BTreeMap<String, Handle<Function>> =
        module.functions.iter().filter_map(|(h, f)| f.name.clone().map(|n| (n, h))).collect();
    let shade_input = find_type(&module, "ShadeInput")?;

    let mut bindings: Vec<Binding> = Vec::new();
    let uses_scene = entry == Entry::Fragment || all_needs.iter().any(|n| n.phong);
    if uses_scene {
        bindings.push(Binding { group: GROUP_SCENE, binding: 0, name: "sh_scene".into(), resource: Resource::Scene });
    }
    if all_needs.iter().any(|n| n.phong) {
        bindings.push(Binding { group: GROUP_SCENE, binding: 1, name: "sh_lights".into(), resource: Resource::Lights });
    }
    // Projectors, by name, in order of first use.
    let mut projector_names: Vec<String> = Vec::new();
    for (tree, n) in trees.iter().zip(&all_needs) {
        if n.project {
            for p in &tree.projectors {
                if !projector_names.contains(p) {
                    projector_names.push(p.clone());
                }
            }
        }
    }
    let projector_index: BTreeMap<String, u32> =
        projector_names.iter().enumerate().map(|(k, n)| (n.clone(), k as u32)).collect();
    let projectors = match NonZeroU32::new(projector_names.len() as u32) {
        None => None,
        Some(count) => {
            let m = ty(
                &mut module,
                TypeInner::Matrix { columns: VectorSize::Quad, rows: VectorSize::Quad, scalar: naga::Scalar::F32 },
            );
            let arr = ty(&mut module, TypeInner::Array { base: m, size: ArraySize::Constant(count), stride: 64 });
            bindings.push(Binding {
                group: GROUP_SCENE,
                binding: 2,
                name: "sh_projectors".into(),
                resource: Resource::Projectors(projector_names.clone()),
            });
            Some(global_var(&mut module, "sh_projectors".into(), AddressSpace::Uniform, GROUP_SCENE, 2, arr))
        }
    };
    let shared = Shared { functions, shade_input, projectors, projector_index };

    // Compute entry buffers.
    let entry_io = if entry == Entry::Compute {
        let inputs_ty = ty(&mut module, TypeInner::Array { base: shade_input, size: ArraySize::Dynamic, stride: 208 });
        let vec4 = ty(&mut module, TypeInner::Vector { size: VectorSize::Quad, scalar: naga::Scalar::F32 });
        let outputs_ty = ty(&mut module, TypeInner::Array { base: vec4, size: ArraySize::Dynamic, stride: 16 });
        let read = AddressSpace::Storage { access: naga::StorageAccess::LOAD };
        let rw = AddressSpace::Storage { access: naga::StorageAccess::LOAD | naga::StorageAccess::STORE };
        let inputs = global_var(&mut module, "sh_inputs".into(), read, GROUP_ENTRY, 0, inputs_ty);
        let outputs = global_var(&mut module, "sh_outputs".into(), rw, GROUP_ENTRY, 1, outputs_ty);
        Some((inputs, outputs))
    } else {
        None
    };

    let mut stats = Vec::new();
    let mut next_binding = 0u32;
    let mut packed = match layout.params {
        ParamBlocks::PerSurface => None,
        ParamBlocks::Packed => {
            let p = packed_blocks(&mut module, trees, next_binding);
            if let Some((_, b)) = &p.var {
                bindings.push(b.clone());
                next_binding += 1;
            }
            Some(p)
        }
    };
    let mut taken_names: BTreeSet<String> = BTreeSet::new();
    for (k, (tree, n)) in trees.iter().zip(&all_needs).enumerate() {
        let mut surface_bindings: Vec<Binding> = Vec::new();
        if n.phong || entry == Entry::Fragment {
            surface_bindings.push(bindings[0].clone());
        }
        if n.phong {
            surface_bindings.push(bindings[1].clone());
        }
        if let Some(b) = bindings.iter().find(|b| n.project && matches!(b.resource, Resource::Projectors(_))) {
            surface_bindings.push(b.clone());
        }
        // The uniform block (its own, or its member of the packed one).
        let (layout, params_ty, params_size) = match &mut packed {
            Some(p) => p
                .blocks
                .get_mut(k)
                .and_then(Option::take)
                .ok_or_else(|| internal(Some(&tree.name), "its block was taken twice"))?,
            None => param_block(&mut module, tree),
        };
        let params = match (params_ty, &packed) {
            (None, _) => None,
            (Some(_), Some(p)) => {
                let (v, b) = p.var.as_ref().ok_or_else(|| internal(Some(&tree.name), "no packed uniform block"))?;
                surface_bindings.push(b.clone());
                Some((*v, p.member.get(k).copied().flatten()))
            }
            (Some(st), None) => {
                let name = format!("params_{}", tree.name);
                let b = Binding {
                    group: GROUP_SURFACE,
                    binding: next_binding,
                    name: written_name(&name),
                    resource: Resource::Params { surface: tree.name.clone(), size: params_size },
                };
                bindings.push(b.clone());
                surface_bindings.push(b);
                let v = global_var(&mut module, name, AddressSpace::Uniform, GROUP_SURFACE, next_binding, st);
                next_binding += 1;
                Some((v, None))
            }
        };
        // Textures, per slot and colour space.
        let tex_ty = ty(
            &mut module,
            TypeInner::Image {
                dim: naga::ImageDimension::D2,
                arrayed: false,
                class: naga::ImageClass::Sampled { kind: ScalarKind::Float, multi: false },
            },
        );
        let mut textures = Vec::new();
        for (slot, (info, usage)) in tree.textures.iter().zip(&n.textures).enumerate() {
            let mut pair = (None, None);
            for (linear, used) in [(false, usage.0), (true, usage.1)] {
                if !used {
                    continue;
                }
                let both = usage.0 && usage.1;
                let base =
                    if linear && both { format!("tex_{}_linear", info.name) } else { format!("tex_{}", info.name) };
                let name = if taken_names.contains(&written_name(&base)) {
                    base.replacen("tex_", &format!("tex_{}_", tree.name), 1)
                } else {
                    base
                };
                taken_names.insert(written_name(&name));
                let b = Binding {
                    group: GROUP_SURFACE,
                    binding: next_binding,
                    name: written_name(&name),
                    resource: Resource::Texture { surface: tree.name.clone(), slot, param: info.name.clone(), linear },
                };
                bindings.push(b.clone());
                surface_bindings.push(b);
                let v = global_var(&mut module, name, AddressSpace::Handle, GROUP_SURFACE, next_binding, tex_ty);
                next_binding += 1;
                if linear {
                    pair.1 = Some(v);
                } else {
                    pair.0 = Some(v);
                }
            }
            textures.push(pair);
        }
        let vars = SurfaceVars { params, textures };

        // The surface function.
        let fname = format!("shade_{}", tree.name);
        let vec4 = ty(&mut module, TypeInner::Vector { size: VectorSize::Quad, scalar: naga::Scalar::F32 });
        let f = Function {
            name: Some(fname.clone()),
            arguments: vec![FunctionArgument { name: Some("input".into()), ty: shared.shade_input, binding: None }],
            result: Some(FunctionResult { ty: vec4, binding: None }),
            ..Default::default()
        };
        let mut b = FnBuilder::new(f);
        let input = b.expr(Expression::FunctionArgument(0));
        let lowerer = Lowerer {
            module: &mut module,
            shared: &shared,
            vars: &vars,
            tree,
            needs: n,
            b,
            input,
            values: vec![None; tree.len()],
            globals: BTreeMap::new(),
            visible: None,
            matrices: BTreeMap::new(),
            depth: vec![0; tree.len()],
        };
        let function = lowerer.run()?;
        let fh = module.functions.append(function, Span::UNDEFINED);

        // Its entry point.
        let entry_point = match (entry, entry_io) {
            (Entry::Compute, Some((inputs, outputs))) => {
                surface_bindings.push(Binding {
                    group: GROUP_ENTRY,
                    binding: 0,
                    name: "sh_inputs".into(),
                    resource: Resource::Inputs,
                });
                surface_bindings.push(Binding {
                    group: GROUP_ENTRY,
                    binding: 1,
                    name: "sh_outputs".into(),
                    resource: Resource::Outputs,
                });
                Some(compute_entry(&mut module, &tree.name, fh, inputs, outputs))
            }
            (Entry::Fragment, _) => {
                let helper = shared
                    .functions
                    .get(fragment_helper)
                    .copied()
                    .ok_or_else(|| internal(None, format!("the library has no `{fragment_helper}`")))?;
                Some(fragment_entry(&mut module, &tree.name, fh, helper)?)
            }
            _ => None,
        };
        let functions = {
            let mut k = n.keys.clone();
            k.insert(Key::plain("shade_input"));
            if entry == Entry::Fragment {
                k.insert(Key::plain(fragment_key));
            }
            library::closure(&k).map_err(|m| internal(Some(&tree.name), m))?.1
        };
        stats.push(SurfaceStats {
            name: tree.name.clone(),
            function: written_name(&fname),
            entry_point: entry_point.map(|e| written_name(&e)),
            nodes: tree.len(),
            functions,
            bindings: surface_bindings,
            params: layout,
            params_size,
            bytes: 0,
        });
    }
    if let Some((_, _)) = entry_io {
        bindings.push(Binding { group: GROUP_ENTRY, binding: 0, name: "sh_inputs".into(), resource: Resource::Inputs });
        bindings.push(Binding {
            group: GROUP_ENTRY,
            binding: 1,
            name: "sh_outputs".into(),
            resource: Resource::Outputs,
        });
    }
    apply_layout(&mut module, &mut bindings, &mut stats, layout)?;
    let mut header = String::from("// Generated by shadec; interface: docs/wgsl-interface.md.\n");
    for s in &stats {
        header.push_str(&format!("// surface {} -> {}\n", s.name, s.function));
        // The block's name and where it starts in its buffer.
        let block = s.bindings.iter().find_map(|b| match &b.resource {
            Resource::Params { .. } => Some((b.name.clone(), 0)),
            Resource::ParamBlocks { blocks, .. } => {
                blocks.iter().find(|p| p.surface == s.name).map(|p| (format!("{}.{}", b.name, p.member), p.offset))
            }
            _ => None,
        });
        for l in &s.params {
            let vals: Vec<String> = l.default.iter().map(|x| format!("{}", *x as f32)).collect();
            header.push_str(&format!(
                "//   {}.{}: {} at byte {} = {}\n",
                block.as_ref().map_or("", |b| b.0.as_str()),
                written_name(&shade_ir::field_name(&l.name)),
                l.wgsl_type,
                block.as_ref().map_or(0, |b| b.1) + l.offset,
                vals.join(", ")
            ));
        }
    }
    for b in &bindings {
        header.push_str(&format!(
            "// @group({}) @binding({}) {}: {}\n",
            b.group,
            b.binding,
            b.name,
            describe(&b.resource)
        ));
    }
    header.push('\n');
    Ok(Built { module, stats, bindings, header })
}

/// Moves the resources to the layout's groups and bindings, puts its prefix
/// before every module-scope name, and refuses two resources on one binding.
fn apply_layout(
    module: &mut Module,
    bindings: &mut Vec<Binding>,
    stats: &mut [SurfaceStats],
    layout: &Layout,
) -> Result<(), Error> {
    let move_binding = |group: &mut u32, binding: &mut u32| {
        if *group == GROUP_SURFACE {
            *binding += layout.first_surface_binding;
        }
        *group = layout.group_of(*group);
    };
    let prefix = &layout.prefix;
    let rename = |name: &mut String| *name = written_name(&format!("{prefix}{name}"));
    for (_, var) in module.global_variables.iter_mut() {
        if let Some(b) = &mut var.binding {
            move_binding(&mut b.group, &mut b.binding);
        }
    }
    for b in bindings.iter_mut().chain(stats.iter_mut().flat_map(|s| s.bindings.iter_mut())) {
        move_binding(&mut b.group, &mut b.binding);
        if !prefix.is_empty() {
            rename(&mut b.name);
        }
    }
    bindings.sort_by_key(|b| (b.group, b.binding));
    if let Some(w) = bindings.windows(2).find(|w| (w[0].group, w[0].binding) == (w[1].group, w[1].binding)) {
        return Err(Error::Unsupported(format!(
            "`{}` and `{}` would both be @group({}) @binding({}): choose other groups or a first surface binding",
            w[0].name, w[1].name, w[0].group, w[0].binding
        )));
    }
    if prefix.is_empty() {
        return Ok(());
    }
    for s in stats.iter_mut() {
        rename(&mut s.function);
        if let Some(e) = &mut s.entry_point {
            rename(e);
        }
    }
    let with_prefix = |name: &mut Option<String>| {
        if let Some(n) = name {
            *n = format!("{prefix}{n}");
        }
    };
    let types: Vec<(Handle<naga::Type>, naga::Type)> = module.types.iter().map(|(h, t)| (h, t.clone())).collect();
    for (h, mut t) in types {
        if t.name.is_some() {
            with_prefix(&mut t.name);
            module.types.replace(h, t);
        }
    }
    for (_, f) in module.functions.iter_mut() {
        with_prefix(&mut f.name);
    }
    for (_, v) in module.global_variables.iter_mut() {
        with_prefix(&mut v.name);
    }
    for (_, c) in module.constants.iter_mut() {
        with_prefix(&mut c.name);
    }
    for (_, o) in module.overrides.iter_mut() {
        with_prefix(&mut o.name);
    }
    for e in module.entry_points.iter_mut() {
        e.name = format!("{prefix}{}", e.name);
    }
    Ok(())
}

fn describe(r: &Resource) -> String {
    match r {
        Resource::Scene => "Scene (uniform)".into(),
        Resource::Lights => "array<Light> (storage, read)".into(),
        Resource::Projectors(names) => format!("array<mat4x4<f32>, {}> (uniform): {}", names.len(), names.join(", ")),
        Resource::Params { surface, size } => {
            format!("{} (uniform, {size} bytes)", written_name(&format!("Params_{surface}")))
        }
        Resource::ParamBlocks { blocks, size } => {
            let at: Vec<String> = blocks.iter().map(|b| format!("{} at {}", b.member, b.offset)).collect();
            format!("Params (uniform, {size} bytes): {}", at.join(", "))
        }
        Resource::Texture { param, linear, .. } => {
            format!("texture_2d<f32> `{param}`, {}", if *linear { "linear data" } else { "colour, sRGB decoded" })
        }
        Resource::Inputs => "array<ShadeInput> (storage, read)".into(),
        Resource::Outputs => "array<vec4<f32>> (storage, read_write)".into(),
    }
}

fn entry_point(name: String, stage: naga::ShaderStage, workgroup: [u32; 3], function: Function) -> naga::EntryPoint {
    naga::EntryPoint {
        name,
        stage,
        early_depth_test: None,
        workgroup_size: workgroup,
        workgroup_size_overrides: None,
        function,
        mesh_info: None,
        task_payload: None,
        incoming_ray_payload: None,
    }
}

/// `@compute @workgroup_size(64) fn cs_<s>(@builtin(global_invocation_id) id)`:
/// `sh_outputs[id.x] = shade_<s>(sh_inputs[id.x])` for ids inside the input.
fn compute_entry(
    module: &mut Module,
    surface: &str,
    shade: Handle<Function>,
    inputs: Handle<GlobalVariable>,
    outputs: Handle<GlobalVariable>,
) -> String {
    let uvec3 = ty(module, TypeInner::Vector { size: VectorSize::Tri, scalar: naga::Scalar::U32 });
    let f = Function {
        name: None,
        arguments: vec![FunctionArgument {
            name: Some("id".into()),
            ty: uvec3,
            binding: Some(naga::Binding::BuiltIn(naga::BuiltIn::GlobalInvocationId)),
        }],
        ..Default::default()
    };
    let mut b = FnBuilder::new(f);
    let id = b.expr(Expression::FunctionArgument(0));
    let i = b.expr(Expression::AccessIndex { base: id, index: 0 });
    b.name(i, "i".into());
    let inp = b.expr(Expression::GlobalVariable(inputs));
    let len = b.expr(Expression::ArrayLength(inp));
    let outside = b.expr(Expression::Binary { op: BinaryOperator::GreaterEqual, left: i, right: len });
    let mut ret = Block::new();
    ret.push(Statement::Return { value: None }, Span::UNDEFINED);
    b.stmt(Statement::If { condition: outside, accept: ret, reject: Block::new() });
    let ptr = b.expr(Expression::Access { base: inp, index: i });
    let input = b.expr(Expression::Load { pointer: ptr });
    let value = b.call(shade, vec![input]);
    let out = b.expr(Expression::GlobalVariable(outputs));
    let dst = b.expr(Expression::Access { base: out, index: i });
    b.stmt(Statement::Store { pointer: dst, value });
    let name = format!("{}{surface}", Entry::Compute.prefix());
    module.entry_points.push(entry_point(name.clone(), naga::ShaderStage::Compute, [64, 1, 1], b.finish()));
    name
}

/// `@fragment fn fs_<s>(in: FragmentInput) -> @location(0) vec4<f32>`:
/// `shade_<s>(sh_fragment_input(in))`.
fn fragment_entry(
    module: &mut Module,
    surface: &str,
    shade: Handle<Function>,
    helper: Handle<Function>,
) -> Result<String, Error> {
    let input_ty = find_type(module, "FragmentInput")?;
    let _ = find_global(module, "sh_scene")?;
    let vec4 = ty(module, TypeInner::Vector { size: VectorSize::Quad, scalar: naga::Scalar::F32 });
    let f = Function {
        name: None,
        arguments: vec![FunctionArgument { name: Some("in".into()), ty: input_ty, binding: None }],
        result: Some(FunctionResult {
            ty: vec4,
            binding: Some(naga::Binding::Location {
                location: 0,
                interpolation: None,
                sampling: None,
                blend_src: None,
                per_primitive: false,
            }),
        }),
        ..Default::default()
    };
    let mut b = FnBuilder::new(f);
    let arg = b.expr(Expression::FunctionArgument(0));
    let input = b.call(helper, vec![arg]);
    let value = b.call(shade, vec![input]);
    b.stmt(Statement::Return { value: Some(value) });
    let name = format!("{}{surface}", Entry::Fragment.prefix());
    module.entry_points.push(entry_point(name.clone(), naga::ShaderStage::Fragment, [0, 0, 0], b.finish()));
    Ok(name)
}
