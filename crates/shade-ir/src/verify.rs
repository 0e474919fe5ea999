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

/// Which of its two forms a filtering built-in must take.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// A tree from the checker: `Call` with its source operands.
    Checked,
    /// After derivative expansion: `Filtered` with its footprint.
    Expanded,
}

/// Checks every invariant of [`ShadeTree`]; see its documentation. The
/// tree is one the checker wrote: a [`Node::Filtered`] is an error.
pub fn verify(tree: &ShadeTree) -> Result<(), VerifyError> {
    verify_impl(tree, true, Stage::Checked)
}

/// [`verify`], except that the root may have any non-static type (for trees
/// of a single expression, as `shadec eval` builds).
pub fn verify_any_root(tree: &ShadeTree) -> Result<(), VerifyError> {
    verify_impl(tree, false, Stage::Checked)
}

/// The invariants of [`verify_any_root`] for a tree after derivative
/// expansion (`deriv::expand`): every filtering built-in is a
/// [`Node::Filtered`], whose operands (footprint included) fit its filtered
/// overload. What the back ends run must pass this, so a missing footprint
/// is an error here, never a silent zero.
pub fn verify_expanded(tree: &ShadeTree) -> Result<(), VerifyError> {
    verify_impl(tree, false, Stage::Expanded)
}

fn verify_impl(tree: &ShadeTree, material_root: bool, stage: Stage) -> Result<(), VerifyError> {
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
            Node::Call(op, _) | Node::Filtered(op, _) => {
                let filtered = matches!(node, Node::Filtered(..));
                match (stage, filtered, op.is_filtering()) {
                    (_, true, false) => {
                        return Err(err(
                            Some(i),
                            format!("`{}` is not a filtering built-in: it has no filtered form", op.name()),
                        ));
                    }
                    (Stage::Checked, true, true) => {
                        return Err(err(
                            Some(i),
                            format!("filtered `{}` in a tree that derivative expansion has not run on", op.name()),
                        ));
                    }
                    (Stage::Expanded, false, true) => {
                        return Err(err(
                            Some(i),
                            format!(
                                "`{}` is not in its filtered form: it has no footprint (the tree was not expanded)",
                                op.name()
                            ),
                        ));
                    }
                    _ => {}
                }
                let tys: Vec<Type> = ops.iter().map(|o| tree.types[o.index()]).collect();
                let found = if filtered { builtins::find_filtered(*op, &tys) } else { builtins::find(*op, &tys) };
                let form = if filtered { "filtered overload" } else { "overload" };
                match found {
                    None => return Err(err(Some(i), format!("no {form} of {} takes {:?}", op.name(), tys))),
                    Some(o) => {
                        let statics_ok = ops.iter().zip(&tys).all(|(o, t)| {
                            !t.is_static()
                                || matches!(tree.node(*o), Node::Const(_))
                                || (*t == Type::Wrap && matches!(tree.node(*o), Node::Param(_)))
                        });
                        if !statics_ok {
                            return Err(err(
                                Some(i),
                                "a static operand is neither a constant nor (for a wrap mode) a parameter".into(),
                            ));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::Builder;
    use crate::types::Global;
    use shade_diag::{FileId, Span};

    fn span() -> Span {
        Span::new(FileId(0), 0..0)
    }

    /// `emission(color(checker(P.xy)))`, before or after expansion.
    fn checker_tree() -> ShadeTree {
        let mut b = Builder::new();
        let p = b.add(Node::Global(Global::P), Type::Vec3, span()).0;
        let st = b.add(Node::Swizzle(p, crate::ir::Swizzle { len: 2, idx: [0, 1, 0, 0] }), Type::Vec2, span()).0;
        let c = b.add(Node::Call(Op::Checker, vec![st]), Type::Float, span()).0;
        let col = b.add(Node::Splat(c), Type::Color, span()).0;
        let m = b.add(Node::Call(Op::Emission, vec![col]), Type::Material, span()).0;
        b.finish("t".into(), span(), Vec::new(), m)
    }

    #[test]
    fn a_plain_tree_verifies_but_is_not_expanded() {
        let tree = checker_tree();
        verify(&tree).expect("well-formed");
        let e = verify_expanded(&tree).expect_err("checker has no footprint");
        assert!(e.message.contains("`checker` is not in its filtered form: it has no footprint"), "{e}");
        assert_eq!(e.node, Some(2));
    }

    #[test]
    fn an_expanded_tree_verifies_expanded_and_only_so() {
        let tree = crate::deriv::expand(&checker_tree());
        verify_expanded(&tree).expect("expanded");
        assert!(tree.nodes.iter().any(|n| matches!(n, Node::Filtered(Op::Checker, _))));
        assert!(!tree.nodes.iter().any(|n| matches!(n, Node::Call(Op::Checker, _))));
        // A filtered form is no part of a tree the checker writes.
        let e = verify(&tree).expect_err("a filtered checker before expansion");
        assert!(e.message.contains("filtered `checker` in a tree that derivative expansion has not run on"), "{e}");
        let e = verify_any_root(&tree).expect_err("the same with any root");
        assert!(e.message.contains("filtered `checker`"), "{e}");
    }

    /// The expanded checker tree with its filtered checker replaced by
    /// what `args` makes of its operands.
    fn with_checker(args: &dyn Fn(&[crate::ir::NodeId]) -> Node) -> ShadeTree {
        let mut tree = crate::deriv::expand(&checker_tree());
        let k = tree.nodes.iter().position(|n| matches!(n, Node::Filtered(Op::Checker, _))).unwrap();
        let Node::Filtered(_, xs) = tree.nodes[k].clone() else { unreachable!() };
        tree.nodes[k] = args(&xs);
        tree
    }

    #[test]
    fn a_filtered_form_needs_its_footprint() {
        // The footprint dropped: the source operands in the filtered form.
        let tree = with_checker(&|xs| Node::Filtered(Op::Checker, vec![xs[0]]));
        let e = verify_expanded(&tree).expect_err("no footprint");
        assert!(e.message.contains("no filtered overload of checker takes [Vec2]"), "{e}");
        // The filtered operands in the source form: ill-typed, not "already filtered".
        let tree = with_checker(&|xs| Node::Call(Op::Checker, xs.to_vec()));
        let e = verify_expanded(&tree).expect_err("a call is never filtered");
        assert!(e.message.contains("`checker` is not in its filtered form"), "{e}");
        let e = verify(&tree).expect_err("nor before expansion");
        assert!(e.message.contains("no overload of checker takes [Vec2, Vec2]"), "{e}");
        // A footprint of the wrong type.
        let tree = with_checker(&|xs| Node::Filtered(Op::Checker, vec![xs[0], xs[0], xs[0]]));
        assert!(verify_expanded(&tree).is_err());
    }

    #[test]
    fn only_filtering_builtins_have_a_filtered_form() {
        let mut b = Builder::new();
        let p = b.add(Node::Global(Global::P), Type::Vec3, span()).0;
        let n = b.add(Node::Filtered(Op::Noise, vec![p]), Type::Float, span()).0;
        let col = b.add(Node::Splat(n), Type::Color, span()).0;
        let m = b.add(Node::Call(Op::Emission, vec![col]), Type::Material, span()).0;
        let tree = b.finish("t".into(), span(), Vec::new(), m);
        for e in [verify(&tree).unwrap_err(), verify_expanded(&tree).unwrap_err()] {
            assert!(e.message.contains("`noise` is not a filtering built-in"), "{e}");
            assert_eq!(e.node, Some(1));
        }
    }

    #[test]
    fn a_wrong_type_is_reported_with_its_node() {
        let mut b = Builder::new();
        let p = b.add(Node::Global(Global::P), Type::Vec3, span()).0;
        let m = b.add(Node::Call(Op::Emission, vec![p]), Type::Material, span()).0;
        let e = verify(&b.finish("t".into(), span(), Vec::new(), m)).expect_err("emission of a vec3");
        assert!(e.message.contains("no overload of emission"), "{e}");
    }
}
