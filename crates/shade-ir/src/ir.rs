//! The shade tree of one surface: nodes in an arena, in topological order.

use std::hash::{Hash, Hasher};

use shade_diag::Span;

use crate::builtins::Op;
use crate::meta::ParamMeta;
use crate::types::{Global, Type, Wrap};

macro_rules! handle {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub u32);
        impl $name {
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }
    };
}

handle!(
    /// A node of a [`ShadeTree`]; operands always have smaller handles.
    NodeId
);
handle!(
    /// A uniform parameter of a surface ([`ShadeTree::params`]).
    ParamId
);
handle!(
    /// A texture slot of a surface ([`ShadeTree::textures`]).
    TextureId
);
handle!(
    /// A projector named by a surface ([`ShadeTree::projectors`]).
    ProjectorId
);

/// A constant value. Floats are kept in f64 and are always finite.
#[derive(Clone, Copy, Debug)]
pub enum Constant {
    Bool(bool),
    Int(i32),
    Float(f64),
    /// `vec2..4` or `color`: the first `ty.width()` components are used.
    Vector {
        ty: Type,
        c: [f64; 4],
    },
    Texture(TextureId),
    Wrap(Wrap),
    Projector(ProjectorId),
}

impl Constant {
    pub fn ty(&self) -> Type {
        match self {
            Constant::Bool(_) => Type::Bool,
            Constant::Int(_) => Type::Int,
            Constant::Float(_) => Type::Float,
            Constant::Vector { ty, .. } => *ty,
            Constant::Texture(_) => Type::Texture,
            Constant::Wrap(_) => Type::Wrap,
            Constant::Projector(_) => Type::Str,
        }
    }
    /// Float components of a numeric constant (ints and bools converted).
    pub fn components(&self) -> Option<Vec<f64>> {
        match *self {
            Constant::Bool(b) => Some(vec![if b { 1.0 } else { 0.0 }]),
            Constant::Int(i) => Some(vec![i as f64]),
            Constant::Float(f) => Some(vec![f]),
            Constant::Vector { ty, c } => Some(c[..ty.width()].to_vec()),
            // A wrap mode's uniform holds its code (a `wrap` parameter).
            Constant::Wrap(w) => Some(vec![f64::from(w.code())]),
            _ => None,
        }
    }
    /// Builds a float-like constant of type `ty` from its components.
    pub fn from_components(ty: Type, comps: &[f64]) -> Constant {
        if ty == Type::Float {
            return Constant::Float(comps.first().copied().unwrap_or(0.0));
        }
        let mut c = [0.0; 4];
        for (dst, src) in c.iter_mut().zip(comps) {
            *dst = *src;
        }
        Constant::Vector { ty, c }
    }
    pub fn is_finite(&self) -> bool {
        self.components().is_none_or(|cs| cs.iter().all(|c| c.is_finite()))
    }
    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Constant::Bool(b) => Some(*b),
            _ => None,
        }
    }
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Constant::Float(f) => Some(f),
            Constant::Int(i) => Some(i as f64),
            _ => None,
        }
    }
    fn key(&self) -> (u8, [u64; 4], u32) {
        match *self {
            Constant::Bool(b) => (0, [b as u64, 0, 0, 0], 0),
            Constant::Int(i) => (1, [i as u32 as u64, 0, 0, 0], 0),
            Constant::Float(f) => (2, [canon(f), 0, 0, 0], 0),
            Constant::Vector { ty, c } => (3, c.map(canon), ty as u32),
            Constant::Texture(t) => (4, [t.0 as u64, 0, 0, 0], 0),
            Constant::Wrap(w) => (5, [w as u64, 0, 0, 0], 0),
            Constant::Projector(p) => (6, [p.0 as u64, 0, 0, 0], 0),
        }
    }
}

/// Bits of a float with -0.0 kept apart from 0.0 (they differ under 1/x).
fn canon(f: f64) -> u64 {
    f.to_bits()
}

impl PartialEq for Constant {
    fn eq(&self, other: &Constant) -> bool {
        self.key() == other.key()
    }
}
impl Eq for Constant {}
impl Hash for Constant {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.key().hash(state)
    }
}

/// Unary operators (operand and result of the same type except `Not`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnaryOp {
    /// Negation of int or float-like values.
    Neg,
    /// Logical not of a bool.
    Not,
}

/// Binary operators. Arithmetic operands have the same type (the checker
/// inserts conversions); comparisons take scalars and give `bool`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinaryOp {
    Add,
    Sub,
    Mul,
    /// Float division; int division truncates and `x / 0 = x` (as WGSL).
    Div,
    /// Truncated remainder (sign of the dividend, as WGSL); `x % 0 = 0`.
    Rem,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

impl BinaryOp {
    pub fn name(self) -> &'static str {
        match self {
            BinaryOp::Add => "add",
            BinaryOp::Sub => "sub",
            BinaryOp::Mul => "mul",
            BinaryOp::Div => "div",
            BinaryOp::Rem => "rem",
            BinaryOp::Lt => "lt",
            BinaryOp::Le => "le",
            BinaryOp::Gt => "gt",
            BinaryOp::Ge => "ge",
            BinaryOp::Eq => "eq",
            BinaryOp::Ne => "ne",
            BinaryOp::And => "and",
            BinaryOp::Or => "or",
        }
    }
    pub fn is_comparison(self) -> bool {
        matches!(self, BinaryOp::Lt | BinaryOp::Le | BinaryOp::Gt | BinaryOp::Ge | BinaryOp::Eq | BinaryOp::Ne)
    }
    pub fn is_logical(self) -> bool {
        matches!(self, BinaryOp::And | BinaryOp::Or)
    }
}

/// A swizzle: up to four component indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Swizzle {
    pub len: u8,
    pub idx: [u8; 4],
}

impl Swizzle {
    pub fn indices(&self) -> &[u8] {
        &self.idx[..self.len as usize]
    }
}

/// One node of the shade tree. Operands are [`NodeId`]s of earlier nodes.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    Const(Constant),
    Global(Global),
    /// A uniform parameter (a value the scene may set).
    Param(ParamId),
    Unary(UnaryOp, NodeId),
    Binary(BinaryOp, NodeId, NodeId),
    /// `cond ? accept : reject`; both sides are computed.
    Select {
        cond: NodeId,
        accept: NodeId,
        reject: NodeId,
    },
    /// Numeric conversion to the node's type: int -> float, float -> int
    /// (truncating, saturating), bool -> int/float, vec3 <-> color.
    Convert(NodeId),
    /// A scalar broadcast to every component of the node's type.
    Splat(NodeId),
    /// A vector built from scalars and vectors whose widths add up.
    Compose(Vec<NodeId>),
    /// Components of a vector.
    Swizzle(NodeId, Swizzle),
    /// A built-in operation; see [`Op`] for each one's operands. A filtering
    /// built-in ([`Op::is_filtering`]) as a `Call` has its source operands
    /// and no footprint: it is what the checker writes, and what derivative
    /// expansion rewrites into a [`Node::Filtered`].
    Call(Op, Vec<NodeId>),
    /// The filtered form of a filtering built-in ([`Op::is_filtering`]):
    /// the operands of its filtered overload
    /// ([`crate::builtins::find_filtered`]), footprint included. Only
    /// [`crate::deriv::expand`] writes it; the back ends run only this
    /// form of a filtering op.
    Filtered(Op, Vec<NodeId>),
}

impl Node {
    /// The operands, in order.
    pub fn operands(&self) -> Vec<NodeId> {
        match self {
            Node::Const(_) | Node::Global(_) | Node::Param(_) => Vec::new(),
            Node::Unary(_, a) | Node::Convert(a) | Node::Splat(a) | Node::Swizzle(a, _) => vec![*a],
            Node::Binary(_, a, b) => vec![*a, *b],
            Node::Select { cond, accept, reject } => vec![*cond, *accept, *reject],
            Node::Compose(xs) | Node::Call(_, xs) | Node::Filtered(_, xs) => xs.clone(),
        }
    }
    /// A built-in call in either form (`Call` or `Filtered`): its op and
    /// operands.
    pub fn builtin(&self) -> Option<(Op, &[NodeId])> {
        match self {
            Node::Call(op, xs) | Node::Filtered(op, xs) => Some((*op, xs)),
            _ => None,
        }
    }
    /// Rewrites every operand through `f`.
    pub fn map_operands(&self, mut f: impl FnMut(NodeId) -> NodeId) -> Node {
        match self {
            Node::Const(_) | Node::Global(_) | Node::Param(_) => self.clone(),
            Node::Unary(op, a) => Node::Unary(*op, f(*a)),
            Node::Convert(a) => Node::Convert(f(*a)),
            Node::Splat(a) => Node::Splat(f(*a)),
            Node::Swizzle(a, s) => Node::Swizzle(f(*a), *s),
            Node::Binary(op, a, b) => Node::Binary(*op, f(*a), f(*b)),
            Node::Select { cond, accept, reject } => {
                Node::Select { cond: f(*cond), accept: f(*accept), reject: f(*reject) }
            }
            Node::Compose(xs) => Node::Compose(xs.iter().map(|x| f(*x)).collect()),
            Node::Call(op, xs) => Node::Call(*op, xs.iter().map(|x| f(*x)).collect()),
            Node::Filtered(op, xs) => Node::Filtered(*op, xs.iter().map(|x| f(*x)).collect()),
        }
    }
}

/// The WGSL (and generated Rust) field name of a parameter: the name with
/// each `.` of a nested parameter (`a.scale`, docs/language.md section 7)
/// written `_`.
pub fn field_name(name: &str) -> String {
    name.replace('.', "_")
}

/// A uniform parameter: a value of the surface the scene may override.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamInfo {
    pub name: String,
    pub ty: Type,
    pub default: Constant,
    pub span: Span,
    /// The `///` comments before the parameter, without the marker.
    pub docs: Vec<String>,
    /// Its `[[ ... ]]` metadata (empty when none was written).
    pub meta: ParamMeta,
}

/// A texture slot: its parameter name and the file it defaults to.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureInfo {
    pub name: String,
    /// The default path as written, relative to `base_dir`.
    pub default_path: Option<String>,
    /// Directory of the file that wrote the default.
    pub base_dir: std::path::PathBuf,
    pub span: Span,
    /// The `///` comments before the texture parameter, without the marker.
    pub docs: Vec<String>,
    /// The texture parameter's `[[ ... ]]` metadata.
    pub meta: ParamMeta,
}

/// The shade tree of one surface, ready for the back ends.
///
/// Invariants (checked by [`crate::verify`]): `nodes`, `types` and `spans`
/// have one entry per node; every operand precedes its user; operand types
/// fit their operator; `root` has type `material`; constants are finite.
/// A tree from the checker has no [`Node::Filtered`]; after derivative
/// expansion every filtering built-in is one, never a [`Node::Call`]
/// (checked by [`crate::verify_expanded`]).
#[derive(Clone, Debug)]
pub struct ShadeTree {
    pub name: String,
    pub span: Span,
    pub docs: Vec<String>,
    pub params: Vec<ParamInfo>,
    pub textures: Vec<TextureInfo>,
    pub projectors: Vec<String>,
    pub nodes: Vec<Node>,
    pub types: Vec<Type>,
    pub spans: Vec<Span>,
    pub root: NodeId,
}

impl ShadeTree {
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.index()]
    }
    pub fn ty(&self, id: NodeId) -> Type {
        self.types[id.index()]
    }
    pub fn span(&self, id: NodeId) -> Span {
        self.spans[id.index()]
    }
    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
    /// The constant a node holds, if it is a `Const`.
    pub fn constant(&self, id: NodeId) -> Option<&Constant> {
        match self.nodes.get(id.index()) {
            Some(Node::Const(c)) => Some(c),
            _ => None,
        }
    }
    /// Nodes reachable from the root, as a mask.
    pub fn live(&self) -> Vec<bool> {
        let mut live = vec![false; self.nodes.len()];
        if let Some(l) = live.get_mut(self.root.index()) {
            *l = true;
        }
        for i in (0..self.nodes.len()).rev() {
            if live[i] {
                for op in self.nodes[i].operands() {
                    if let Some(l) = live.get_mut(op.index()) {
                        *l = true;
                    }
                }
            }
        }
        live
    }
    /// Removes every node the root does not use, keeping the order.
    pub fn compact(&mut self) {
        let live = self.live();
        let mut remap = vec![NodeId(u32::MAX); self.nodes.len()];
        let mut nodes = Vec::new();
        let mut types = Vec::new();
        let mut spans = Vec::new();
        for (i, node) in self.nodes.iter().enumerate() {
            if live[i] {
                remap[i] = NodeId(nodes.len() as u32);
                nodes.push(node.map_operands(|op| remap[op.index()]));
                types.push(self.types[i]);
                spans.push(self.spans[i]);
            }
        }
        self.root = remap[self.root.index()];
        self.nodes = nodes;
        self.types = types;
        self.spans = spans;
    }
}

/// Every surface of a checked program.
#[derive(Clone, Debug, Default)]
pub struct Program {
    pub surfaces: Vec<ShadeTree>,
}

impl Program {
    pub fn surface(&self, name: &str) -> Option<&ShadeTree> {
        self.surfaces.iter().find(|s| s.name == name)
    }
}
