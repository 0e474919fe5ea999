//! Hover: what a name is (signature, docs, default, type), or the type of
//! the expression under the cursor.

use lsp_types::{Hover, HoverContents, MarkupContent, MarkupKind};
use shade_diag::FileId;
use shade_syntax::ast::ExprKind;

use crate::analysis::Analysis;
use crate::describe::{self, builtin_signature};
use crate::index::Def;
use crate::locate;
use crate::text::LineIndex;
use crate::types::{self, expr_types};

pub fn hover(an: &Analysis, file: FileId, offset: usize) -> Option<Hover> {
    let text = an.text(file);
    let index = LineIndex::new(text);
    let markdown = |value: String, start: u32, end: u32| Hover {
        contents: HoverContents::Markup(MarkupContent { kind: MarkupKind::Markdown, value }),
        range: Some(index.range(start as usize, end as usize)),
    };
    if let Some(occ) = an.index.at(file, offset) {
        let mut value = describe::def_markdown(an, occ.def, file)?;
        if let Def::Builtin(name) = occ.def {
            // Name the overload this call picks, when it can be told.
            if let Some(o) = picked_overload(an, file, occ.span.start as usize, name) {
                value = format!("```shade\n{}\n```\n\nall overloads:\n\n{value}", builtin_signature(o).label);
            }
        }
        return Some(markdown(value, occ.span.start, occ.span.end));
    }
    let ast = &an.files.get(file.0 as usize)?.ast;
    // A named argument of a built-in: its parameter.
    for e in &ast.exprs {
        let ExprKind::Call { callee, args } = &e.kind else { continue };
        for a in args {
            let Some(n) = &a.name else { continue };
            if n.span.start as usize <= offset && offset <= n.span.end as usize {
                for o in shade_ir::builtins::overloads(&callee.name) {
                    if let Some(p) = o.params.iter().find(|p| p.name == n.name && !p.implicit) {
                        let mut s = format!("{} {}", p.ty.keyword(), p.name);
                        if let Some(d) = &p.default {
                            s.push_str(&format!(" = {}", describe::default_text(d)));
                        }
                        let value = format!("```shade\n{s}\n```\n\nparameter of built-in `{}`", o.name);
                        return Some(markdown(value, n.span.start, n.span.end));
                    }
                }
            }
        }
    }
    let id = locate::innermost_expr(ast, offset)?;
    let ty = expr_types(an, file).get(id.0 as usize).copied().flatten()?;
    let span = ast.expr(id).span;
    Some(markdown(format!("```shade\n{ty}\n```"), span.start, span.end))
}

/// The overload of the built-in call whose callee starts at `start`.
fn picked_overload(
    an: &Analysis,
    file: FileId,
    start: usize,
    name: &str,
) -> Option<&'static shade_ir::builtins::Overload> {
    if shade_ir::builtins::overloads(name).len() < 2 {
        return None;
    }
    let ast = &an.files.get(file.0 as usize)?.ast;
    let all = expr_types(an, file);
    let e = ast
        .exprs
        .iter()
        .find(|e| matches!(&e.kind, ExprKind::Call { callee, .. } if callee.span.start as usize == start))?;
    let ExprKind::Call { args, .. } = &e.kind else { return None };
    let arg_types: Vec<(Option<&str>, Option<shade_ir::Type>, bool)> = args
        .iter()
        .map(|a| {
            let lit = matches!(ast.expr(a.value).kind, ExprKind::Str(_));
            (a.name.as_ref().map(|n| n.name.as_str()), all.get(a.value.0 as usize).copied().flatten(), lit)
        })
        .collect();
    if arg_types.iter().any(|a| a.1.is_none() && !a.2) {
        return None;
    }
    types::resolve(name, &arg_types)
}
