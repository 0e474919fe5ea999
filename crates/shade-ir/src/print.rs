//! A readable listing of a shade tree, one node a line.

use std::fmt::Write;

use shade_diag::SourceMap;

use crate::ir::{Constant, Node, ShadeTree, TextureInfo};

fn float(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 { format!("{x:.1}") } else { format!("{x}") }
}

/// A constant as source-like text (`color(0.5, 0.5, 0.5)`, `3.0`, `repeat`).
pub fn constant_to_string(c: &Constant, textures: &[TextureInfo], projectors: &[String]) -> String {
    match *c {
        Constant::Bool(b) => b.to_string(),
        Constant::Int(i) => i.to_string(),
        Constant::Float(f) => float(f),
        Constant::Vector { ty, c } => {
            let comps: Vec<String> = c[..ty.width()].iter().map(|x| float(*x)).collect();
            format!("{}({})", ty.name(), comps.join(", "))
        }
        Constant::Texture(t) => match textures.get(t.index()) {
            Some(info) => format!("texture {}", info.name),
            None => format!("texture #{}", t.0),
        },
        Constant::Wrap(w) => w.name().to_string(),
        Constant::Projector(p) => match projectors.get(p.index()) {
            Some(name) => format!("{name:?}"),
            None => format!("projector #{}", p.0),
        },
    }
}

/// Lists the tree: parameters, textures, then each node as
/// `%3: vec3 = mul %0, %2    @ line:col`. With a source map, locations are
/// printed as line:column.
pub fn print_tree(tree: &ShadeTree, map: Option<&SourceMap>) -> String {
    let mut out = String::new();
    let loc = |span: shade_diag::Span| match map {
        Some(map) => {
            let (l, c) = map.line_col(span.file, span.start as usize);
            let name = map.get(span.file).map(|f| f.name.as_str()).unwrap_or("?");
            let short = std::path::Path::new(name).file_name().and_then(|n| n.to_str()).unwrap_or(name);
            format!("{short}:{l}:{c}")
        }
        None => format!("{}..{}", span.start, span.end),
    };
    let _ = writeln!(out, "surface {} ({} nodes)  @ {}", tree.name, tree.nodes.len(), loc(tree.span));
    for (i, p) in tree.params.iter().enumerate() {
        let _ = writeln!(
            out,
            "  param ${i} {}: {} = {}",
            p.name,
            p.ty,
            constant_to_string(&p.default, &tree.textures, &tree.projectors)
        );
    }
    for (i, t) in tree.textures.iter().enumerate() {
        let _ = writeln!(out, "  texture #{i} {} = {:?}", t.name, t.default_path.as_deref().unwrap_or(""));
    }
    for (i, p) in tree.projectors.iter().enumerate() {
        let _ = writeln!(out, "  projector #{i} {p:?}");
    }
    for (i, node) in tree.nodes.iter().enumerate() {
        let ty = tree.types[i];
        let args = |ops: &[crate::ir::NodeId]| ops.iter().map(|o| format!("%{}", o.0)).collect::<Vec<_>>().join(", ");
        let body = match node {
            Node::Const(c) => format!("const {}", constant_to_string(c, &tree.textures, &tree.projectors)),
            Node::Global(g) => format!("global {}", g.name()),
            Node::Param(p) => match tree.params.get(p.index()) {
                Some(info) => format!("param ${} {}", p.0, info.name),
                None => format!("param ${}", p.0),
            },
            Node::Unary(op, a) => format!("{} %{}", format!("{op:?}").to_lowercase(), a.0),
            Node::Binary(op, a, b) => format!("{} %{}, %{}", op.name(), a.0, b.0),
            Node::Select { cond, accept, reject } => format!("select %{} ? %{} : %{}", cond.0, accept.0, reject.0),
            Node::Convert(a) => format!("convert %{}", a.0),
            Node::Splat(a) => format!("splat %{}", a.0),
            Node::Compose(xs) => format!("compose {}", args(xs)),
            Node::Swizzle(a, s) => {
                let letters: String = s.indices().iter().map(|&k| ['x', 'y', 'z', 'w'][(k & 3) as usize]).collect();
                format!("swizzle %{}.{letters}", a.0)
            }
            Node::Call(op, xs) => format!("{} {}", op.name(), args(xs)),
            Node::Filtered(op, xs) => format!("{}.filtered {}", op.name(), args(xs)),
        };
        let _ = writeln!(out, "  %{i}: {ty} = {body}    @ {}", loc(tree.spans[i]));
    }
    let _ = writeln!(out, "  return %{}", tree.root.0);
    out
}
