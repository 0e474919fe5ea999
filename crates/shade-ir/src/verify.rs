//! `verify()`: the invariants the back ends rely on.

use crate::builtins::{self, Op};
use crate::ir::{BinaryOp, Constant, Node, ShadeTree, UnaryOp};
use crate::types::Type;

/// A broken invariant. Reaching one is a compiler bug, never a user error.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VerifyError {
    pub surface: String,
    pub node: Option<u32>,
    pub message: String,
}

impl std::fmt::Display for VerifyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.node {
            Some(n) => write!(f, "surface `{}`, node %{n}: {}", self.surface, self.message),
            None => write!(f, "surface `{}`: {}", self.surface, self.message),
        }
    }
}

impl std::error::Error for VerifyError {}

/// Checks every invariant of [`ShadeTree`]; see its documentation.
pub fn verify(tree: &ShadeTree) -> Result<(), VerifyError> {
    verify_impl(tree, true)
}

/// [`verify`], except that the root may have any non-static type (for trees
/// of a single expression, as `shadec eval` builds).
pub fn verify_any_root(tree: &ShadeTree) -> Result<(), VerifyError> {
    verify_impl(tree, false)
}

fn verify_impl(tree: &ShadeTree, material_root: bool) -> Result<(), VerifyError> {
    let err = |node: Option<usize>, message: String| VerifyError {
        surface: tree.name.clone(),
        node: node.map(|n| n as u32),
        message,
    };
    let n = tree.nodes.len();
    if tree.types.len() != n || tree.spans.len() != n {
        return Err(err(None, "nodes, types and spans differ in length".into()));
    }
    if tree.root.index() >= n {
        return Err(err(None, "root out of range".into()));
    }
    if (material_root && tree.ty(tree.root) != Type::Material) || tree.ty(tree.root).is_static() {
        return Err(err(Some(tree.root.index()), format!("root has type {}", tree.ty(tree.root))));
    }
    for (i, node) in tree.nodes.iter().enumerate() {
        let ty = tree.types[i];
        let ops = node.operands();
        for op in &ops {
            if op.index() >= i {
                return Err(err(Some(i), format!("operand %{} does not precede its user", op.0)));
            }
        }
        let t = |k: usize| tree.types[ops[k].index()];
        let ok = match node {
            Node::Const(c) => {
                if !c.is_finite() {
                    return Err(err(Some(i), "constant is not finite".into()));
                }
                match c {
                    Constant::Texture(id) if id.index() >= tree.textures.len() => false,
                    Constant::Projector(id) if id.index() >= tree.projectors.len() => false,
                    _ => c.ty() == ty,
                }
            }
            Node::Global(g) => g.ty() == ty,
            Node::Param(p) => tree.params.get(p.index()).is_some_and(|info| info.ty == ty && info.default.ty() == ty),
            Node::Unary(UnaryOp::Not, _) => ty == Type::Bool && t(0) == Type::Bool,
            Node::Unary(UnaryOp::Neg, _) => (ty.is_float_like() || ty == Type::Int) && t(0) == ty,
            Node::Binary(op, _, _) => {
                if op.is_logical() {
                    ty == Type::Bool && t(0) == Type::Bool && t(1) == Type::Bool
                } else if op.is_comparison() {
                    let eq = matches!(op, BinaryOp::Eq | BinaryOp::Ne);
                    ty == Type::Bool && t(0) == t(1) && (t(0).is_scalar() || (eq && t(0) == Type::Bool))
                } else {
                    (ty.is_float_like() || ty == Type::Int) && t(0) == ty && t(1) == ty
                }
            }
            Node::Select { .. } => t(0) == Type::Bool && t(1) == ty && t(2) == ty && !ty.is_static(),
            Node::Convert(_) => matches!(
                (t(0), ty),
                (Type::Int, Type::Float)
                    | (Type::Float, Type::Int)
                    | (Type::Bool, Type::Int | Type::Float)
                    | (Type::Vec3, Type::Color)
                    | (Type::Color, Type::Vec3)
            ),
            Node::Splat(_) => t(0) == Type::Float && ty.is_vector(),
            Node::Compose(xs) => {
                ty.is_vector()
                    && xs.iter().all(|x| tree.types[x.index()].is_float_like())
                    && xs.iter().map(|x| tree.types[x.index()].width()).sum::<usize>() == ty.width()
            }
            Node::Swizzle(_, s) => {
                let w = t(0).width();
                t(0).is_vector()
                    && s.len >= 1
                    && s.len <= 4
                    && s.indices().iter().all(|&k| (k as usize) < w)
                    && (ty.width() == s.len as usize && ty.is_float_like())
            }
            Node::Call(op, _) => {
                let tys: Vec<Type> = ops.iter().map(|o| tree.types[o.index()]).collect();
                match builtins::find(*op, &tys) {
                    None => return Err(err(Some(i), format!("no overload of {} takes {:?}", op.name(), tys))),
                    Some(o) => {
                        let statics_ok = ops
                            .iter()
                            .zip(&tys)
                            .all(|(o, t)| !t.is_static() || matches!(tree.node(*o), Node::Const(_)));
                        if !statics_ok {
                            return Err(err(Some(i), "a static operand is not a constant".into()));
                        }
                        o.ret == ty || (*op == Op::Spline && ty == tys[1])
                    }
                }
            }
        };
        if !ok {
            return Err(err(Some(i), format!("ill-typed node {node:?} of type {ty}")));
        }
    }
    Ok(())
}
