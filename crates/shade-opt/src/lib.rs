//! Specialization: leave out what a scene does not need.
//!
//! [`specialize`] rebuilds a shade tree with the parameters a scene (or
//! `--set`) fixes turned into constants, folds every node whose operands are
//! then constant, prunes `mix`/`layer`/`checker` children whose weight is
//! constantly 0 or 1 (and selects with a constant condition), drops the
//! nodes nothing uses, and renumbers the parameters, texture slots and
//! projectors that remain. A fold that would produce Inf or NaN is never
//! made: it becomes a diagnostic. Both back ends run the same pass.

use shade_diag::{Code, Diagnostic};
use shade_ir::builder::Builder;
use shade_ir::{BinaryOp, Constant, Node, NodeId, Op, ParamId, ParamInfo, ProjectorId, ShadeTree, TextureId, Type};

/// What the scene fixes.
#[derive(Clone, Debug, Default)]
pub struct Specialization {
    /// Per parameter of the tree: its value, if the scene fixes it.
    pub fixed: Vec<Option<Constant>>,
    /// The most octaves any `fbm` of the tree may take: a constant octave
    /// count above it is lowered to it (`turbulence` is left alone: it adds
    /// the mean of |noise| for every octave its footprint drops, so its
    /// count matters even where the octaves are not resolved). Sound when it is at
    /// least the ceiling of every point's footprint-clamped count (see
    /// `shade_render::render::octave_demand`): the sum then takes the same
    /// octaves at every point, so the result does not change.
    pub max_octaves: Option<i32>,
}

impl Specialization {
    /// Fixes every parameter to its default (a scene that sets nothing else).
    pub fn all_defaults(tree: &ShadeTree) -> Specialization {
        Specialization { fixed: tree.params.iter().map(|p| Some(p.default)).collect(), max_octaves: None }
    }
}

/// What specialization removed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub nodes_before: usize,
    pub nodes_after: usize,
    pub params_before: usize,
    pub params_after: usize,
    pub textures_before: usize,
    pub textures_after: usize,
    /// Distinct built-in operations called.
    pub ops_before: usize,
    pub ops_after: usize,
    /// `fbm` calls whose octave count `max_octaves` lowered.
    pub octaves_clamped: usize,
}

/// The code of a constant that would not be finite after specialization.
pub const NON_FINITE: Code = Code("E0701");

fn distinct_ops(tree: &ShadeTree) -> usize {
    let mut ops: Vec<Op> = tree.nodes.iter().filter_map(|n| n.builtin().map(|(op, _)| op)).collect();
    ops.sort();
    ops.dedup();
    ops.len()
}

fn is_const_weight(c: Option<Constant>, value: f64) -> bool {
    match c.and_then(|c| c.components()) {
        Some(cs) => !cs.is_empty() && cs.iter().all(|x| *x == value),
        None => false,
    }
}

/// Whether material node `m` is `emission` of constant black.
fn is_black(b: &Builder, m: NodeId) -> bool {
    match b.node(m) {
        Node::Call(Op::Emission, args) => is_const_weight(b.constant(args[0]), 0.0),
        _ => false,
    }
}

enum Simplified {
    Operand(NodeId),
    Constant(Constant),
}

/// Identities that hold for every value a shade tree can compute (results
/// are finite: both back ends saturate or stay in the f32 range, so
/// `0 * x = 0`): `x * 0 = 0`, `x * 1 = x`, `x + 0 = x`, `x - 0 = x`,
/// `x / 1 = x`, and `and`/`or` with a constant side. They let a weight
/// that a scene sets to 0 reach the `mix`/`layer` it feeds.
fn identity(b: &Builder, op: BinaryOp, x: NodeId, y: NodeId, ty: Type) -> Option<Simplified> {
    let numeric = |t: Type| t.is_float_like() || t == Type::Int;
    let all = |id: NodeId, v: f64| is_const_weight(b.constant(id), v) && numeric(b.ty(id));
    let same = |id: NodeId| b.ty(id) == ty;
    match op {
        BinaryOp::Mul if numeric(ty) && (all(x, 0.0) || all(y, 0.0)) => Some(Simplified::Constant(zero(ty)?)),
        BinaryOp::Mul if all(x, 1.0) && same(y) => Some(Simplified::Operand(y)),
        BinaryOp::Mul | BinaryOp::Div if all(y, 1.0) && same(x) => Some(Simplified::Operand(x)),
        BinaryOp::Add if all(x, 0.0) && same(y) => Some(Simplified::Operand(y)),
        BinaryOp::Add | BinaryOp::Sub if all(y, 0.0) && same(x) => Some(Simplified::Operand(x)),
        BinaryOp::And | BinaryOp::Or if ty == Type::Bool => {
            let (c, other) = match (b.constant(x).and_then(|c| c.as_bool()), b.constant(y).and_then(|c| c.as_bool())) {
                (Some(c), _) => (c, y),
                (None, Some(c)) => (c, x),
                (None, None) => return None,
            };
            Some(match (op, c) {
                (BinaryOp::And, false) => Simplified::Constant(Constant::Bool(false)),
                (BinaryOp::Or, true) => Simplified::Constant(Constant::Bool(true)),
                _ => Simplified::Operand(other),
            })
        }
        _ => None,
    }
}

fn zero(ty: Type) -> Option<Constant> {
    match ty {
        Type::Int => Some(Constant::Int(0)),
        Type::Float => Some(Constant::Float(0.0)),
        t if t.is_vector() => Some(Constant::from_components(t, &[0.0; 4])),
        _ => None,
    }
}

/// Specializes `tree`; errors are constants that would be infinite or NaN.
///
/// ```
/// use std::path::Path;
/// use shade_opt::{Specialization, specialize};
///
/// let text = "surface s(float k = 0.0) { return mix(emission(color(1, 0, 0)), emission(color(noise(P))), k); }";
/// let checked = shade_check::check_source("s.shade", Path::new("s.shade"), text.into(), &mut shade_check::FsLoader);
/// let tree = &checked.program.surfaces[0];
/// // Fix `k` to its default, 0: the noise side of the mix is pruned.
/// let (special, stats) = specialize(tree, &Specialization::all_defaults(tree)).unwrap();
/// assert_eq!((stats.params_before, stats.params_after), (1, 0));
/// assert!(stats.nodes_after < stats.nodes_before);
/// assert!(!shade_opt::uses_noise(&special));
/// ```
pub fn specialize(tree: &ShadeTree, spec: &Specialization) -> Result<(ShadeTree, Stats), Vec<Diagnostic>> {
    let mut b = Builder::new();
    b.params = tree.params.clone();
    b.textures = tree.textures.clone();
    b.projectors = tree.projectors.clone();
    let mut map: Vec<NodeId> = Vec::with_capacity(tree.nodes.len());
    let mut errors = Vec::new();
    let mut octaves_clamped = 0;
    for (i, node) in tree.nodes.iter().enumerate() {
        let ty = tree.types[i];
        let span = tree.spans[i];
        let mut node = node.map_operands(|o| map[o.index()]);
        // Only fbm: turbulence stands in the mean of |noise| for each octave
        // its footprint drops, so lowering its count would change it.
        if let (Node::Call(Op::Fbm, args) | Node::Filtered(Op::Fbm, args), Some(cap)) = (&mut node, spec.max_octaves) {
            if let Some(Constant::Int(octaves)) = args.get(1).and_then(|a| b.constant(*a)) {
                if octaves > cap.max(0) {
                    args[1] = b.constant_node(Constant::Int(cap.max(0)), span);
                    octaves_clamped += 1;
                }
            }
        }
        let id = match node {
            Node::Param(p) => match spec.fixed.get(p.index()).copied().flatten() {
                Some(c) if c.ty() == ty && c.is_finite() => b.constant_node(c, span),
                _ => b.add(Node::Param(p), ty, span).0,
            },
            Node::Call(Op::Mix | Op::MixMaterial, ref args) if is_const_weight(b.constant(args[2]), 0.0) => args[0],
            Node::Call(Op::Mix | Op::MixMaterial, ref args) if is_const_weight(b.constant(args[2]), 1.0) => args[1],
            // Material algebra: a weight of 1 keeps the material, a weight
            // of 0 (or a black emission added) drops it, as for `mix`.
            Node::Call(Op::ScaleMaterial, ref args) if is_const_weight(b.constant(args[1]), 1.0) => args[0],
            Node::Call(Op::ScaleMaterial, ref args) if is_const_weight(b.constant(args[1]), 0.0) => {
                let black = b.constant_node(Constant::from_components(shade_ir::Type::Color, &[0.0; 4]), span);
                b.add(Node::Call(Op::Emission, vec![black]), ty, span).0
            }
            Node::Call(Op::AddMaterial, ref args) if is_black(&b, args[1]) => args[0],
            Node::Call(Op::AddMaterial, ref args) if is_black(&b, args[0]) => args[1],
            Node::Binary(op, x, y) if identity(&b, op, x, y, ty).is_some() => match identity(&b, op, x, y, ty) {
                Some(Simplified::Operand(id)) => id,
                Some(Simplified::Constant(c)) => b.constant_node(c, span),
                None => unreachable!("guarded"),
            },
            node => {
                let (id, err) = b.add(node, ty, span);
                if let Some(e) = err {
                    errors.push(
                        Diagnostic::error(NON_FINITE, e.message())
                            .with_primary(span, "with the scene's parameters, this is infinite, NaN or an overflow")
                            .with_note(
                                "WGSL rejects constants that are not finite; change the parameter or the expression",
                            ),
                    );
                }
                id
            }
        };
        map.push(id);
    }
    if !errors.is_empty() {
        errors.dedup();
        return Err(errors);
    }
    let root = map[tree.root.index()];
    let mut out = b.finish(tree.name.clone(), tree.span, tree.docs.clone(), root);
    renumber(&mut out);
    if let Some(cap) = spec.max_octaves {
        // Count only the clamped sums that survived pruning.
        let live = out
            .nodes
            .iter()
            .filter(|n| match n {
                Node::Call(Op::Fbm, args) | Node::Filtered(Op::Fbm, args) => {
                    matches!(args.get(1).and_then(|a| out.constant(*a)), Some(Constant::Int(o)) if *o == cap.max(0))
                }
                _ => false,
            })
            .count();
        octaves_clamped = octaves_clamped.min(live);
    }
    let stats = Stats {
        nodes_before: tree.nodes.len(),
        nodes_after: out.nodes.len(),
        params_before: tree.params.len(),
        params_after: out.params.len(),
        textures_before: tree.textures.len(),
        textures_after: out.textures.len(),
        ops_before: distinct_ops(tree),
        ops_after: distinct_ops(&out),
        octaves_clamped,
    };
    Ok((out, stats))
}

/// Keeps only the parameters, texture slots and projectors still used.
fn renumber(tree: &mut ShadeTree) {
    let mut params = vec![None; tree.params.len()];
    let mut textures = vec![None; tree.textures.len()];
    let mut projectors = vec![None; tree.projectors.len()];
    let (mut np, mut nt, mut nj) = (0u32, 0u32, 0u32);
    for node in &tree.nodes {
        match node {
            Node::Param(p) if params[p.index()].is_none() => {
                params[p.index()] = Some(np);
                np += 1;
            }
            Node::Const(Constant::Texture(t)) if textures[t.index()].is_none() => {
                textures[t.index()] = Some(nt);
                nt += 1;
            }
            Node::Const(Constant::Projector(p)) if projectors[p.index()].is_none() => {
                projectors[p.index()] = Some(nj);
                nj += 1;
            }
            _ => {}
        }
    }
    for node in &mut tree.nodes {
        match node {
            Node::Param(p) => *p = ParamId(params[p.index()].unwrap_or(0)),
            Node::Const(Constant::Texture(t)) => *t = TextureId(textures[t.index()].unwrap_or(0)),
            Node::Const(Constant::Projector(p)) => *p = ProjectorId(projectors[p.index()].unwrap_or(0)),
            _ => {}
        }
    }
    let keep = |v: &[Option<u32>], n: u32| -> Vec<usize> {
        let mut order = vec![0usize; n as usize];
        for (old, new) in v.iter().enumerate() {
            if let Some(new) = new {
                order[*new as usize] = old;
            }
        }
        order
    };
    tree.params = keep(&params, np).into_iter().map(|k| tree.params[k].clone()).collect();
    tree.textures = keep(&textures, nt).into_iter().map(|k| tree.textures[k].clone()).collect();
    tree.projectors = keep(&projectors, nj).into_iter().map(|k| tree.projectors[k].clone()).collect();
}

/// Whether any node of `tree` has type `ty`'s noise operations (for tests
/// and statistics: "no noise code for a scene whose surfaces use no noise").
pub fn uses_noise(tree: &ShadeTree) -> bool {
    let _ = Type::Float;
    tree.nodes
        .iter()
        .any(|n| matches!(n.builtin(), Some((Op::Noise | Op::UNoise | Op::VNoise | Op::Fbm | Op::Turbulence, _))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_parameters_fold_and_prune() {
        use shade_ir::{ParamInfo, Type};
        let span = shade_diag::Span::new(shade_diag::FileId(0), 0..0);
        let mut b = Builder::new();
        b.params.push(ParamInfo {
            name: "w".into(),
            ty: Type::Float,
            default: Constant::Float(0.3),
            span,
            docs: Vec::new(),
            meta: Default::default(),
        });
        let black = b.constant_node(Constant::from_components(Type::Color, &[0.0; 4]), span);
        let a = b.add(Node::Call(Op::Emission, vec![black]), Type::Material, span).0;
        let p = b.add(Node::Global(shade_ir::Global::P), Type::Vec3, span).0;
        let n = b.add(Node::Call(Op::Noise, vec![p]), Type::Float, span).0;
        let c = b.add(Node::Splat(n), Type::Color, span).0;
        let m = b.add(Node::Call(Op::Emission, vec![c]), Type::Material, span).0;
        let w = b.add(Node::Param(ParamId(0)), Type::Float, span).0;
        let root = b.add(Node::Call(Op::MixMaterial, vec![a, m, w]), Type::Material, span).0;
        let tree = b.finish("t".into(), span, Vec::new(), root);
        assert!(uses_noise(&tree));
        let (free, _) = specialize(&tree, &Specialization { fixed: vec![None], max_octaves: None }).expect("ok");
        assert_eq!(free.params.len(), 1);
        let (zero, stats) =
            specialize(&tree, &Specialization { fixed: vec![Some(Constant::Float(0.0))], max_octaves: None })
                .expect("ok");
        assert!(!uses_noise(&zero), "weight 0 prunes the noisy side");
        assert_eq!(zero.params.len(), 0);
        assert!(stats.nodes_after < stats.nodes_before);
        shade_ir::verify(&zero).expect("verifies");
    }
}

/// The value of parameter `p` written as `text` (`--set`, a build
/// script): a literal of its type (`parse_value`), or, for a choice (a
/// `wrap` parameter, or an `int` with `choices`), the name of a choice.
pub fn parse_param(text: &str, p: &ParamInfo) -> Result<Constant, String> {
    let number = p.ty == Type::Int && text.parse::<i32>().is_ok();
    match choice_value(text, p) {
        Some(v) if !number => v,
        _ => parse_value(text, p.ty),
    }
}

/// For a choice parameter (a `wrap`, or an `int` with `choices`), the value
/// that the choice named `name` stands for: the mode, or the choice's
/// index. `None` for other parameters.
pub fn choice_value(name: &str, p: &ParamInfo) -> Option<Result<Constant, String>> {
    if p.meta.choices.is_empty() || !matches!(p.ty, Type::Int | Type::Wrap) {
        return None;
    }
    let k = p.meta.choices.iter().position(|c| c == name);
    Some(match k {
        Some(_) if p.ty == Type::Wrap => {
            shade_ir::Wrap::from_name(name).map(Constant::Wrap).ok_or_else(|| format!("`{name}` is not a wrap mode"))
        }
        Some(k) => Ok(Constant::Int(k as i32)),
        None => {
            let list = p.meta.choices.iter().map(|c| format!("`{c}`")).collect::<Vec<_>>().join(", ");
            Err(match shade_diag::did_you_mean(name, p.meta.choices.iter().map(String::as_str)) {
                Some(best) => format!("`{name}` is not one of {list}: did you mean `{best}`?"),
                None => format!("`{name}` is not one of {list}"),
            })
        }
    })
}

/// A literal of type `ty`: `true`/`false`, an integer, a number, or a
/// comma-separated vector (one number is repeated in every component).
pub fn parse_value(text: &str, ty: Type) -> Result<Constant, String> {
    let number = |t: &str| -> Result<f64, String> {
        let x: f64 = t.trim().parse().map_err(|_| format!("`{}` is not a number", t.trim()))?;
        if x.is_finite() && (x as f32).is_finite() {
            Ok(x)
        } else {
            Err(format!("`{}` is not a finite 32-bit float", t.trim()))
        }
    };
    match ty {
        Type::Bool => match text {
            "true" => Ok(Constant::Bool(true)),
            "false" => Ok(Constant::Bool(false)),
            _ => Err(format!("expected `true` or `false`, found `{text}`")),
        },
        Type::Int => text.parse::<i32>().map(Constant::Int).map_err(|_| format!("`{text}` is not an int")),
        Type::Float => number(text).map(Constant::Float),
        t if t.is_vector() => {
            let parts: Vec<&str> = text.split(',').collect();
            let comps: Vec<f64> = parts.iter().map(|p| number(p)).collect::<Result<_, _>>()?;
            let n = t.width();
            match comps.len() {
                1 => Ok(Constant::from_components(t, &vec![comps[0]; n])),
                k if k == n => Ok(Constant::from_components(t, &comps)),
                k => Err(format!("expected {n} components, found {k}")),
            }
        }
        other => Err(format!("parameters of type {other} cannot be set")),
    }
}
