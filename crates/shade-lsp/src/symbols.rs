//! Document symbols: imports, surfaces and functions with their parameters.

use lsp_types::{DocumentSymbol, SymbolKind};
use shade_diag::FileId;
use shade_syntax::ast::Item;

use crate::analysis::{Analysis, ItemLoc};
use crate::describe::param_text;
use crate::text::LineIndex;

#[allow(deprecated)] // `DocumentSymbol::deprecated` must be written out.
pub fn document_symbols(an: &Analysis, file: FileId) -> Vec<DocumentSymbol> {
    let Some(f) = an.files.get(file.0 as usize) else { return Vec::new() };
    let index = LineIndex::new(an.text(file));
    let range = |s: shade_diag::Span| index.range(s.start as usize, s.end as usize);
    let mut out = Vec::new();
    for (i, item) in f.ast.items.iter().enumerate() {
        let loc = ItemLoc { file, item: i };
        match item {
            Item::Import(imp) => out.push(DocumentSymbol {
                name: imp.path.clone(),
                detail: Some("import".into()),
                kind: SymbolKind::FILE,
                tags: None,
                deprecated: None,
                range: range(imp.span),
                selection_range: range(imp.path_span),
                children: None,
            }),
            Item::Surface(g) | Item::Function(g) => {
                let surface = matches!(item, Item::Surface(_));
                let children = g
                    .params
                    .iter()
                    .map(|p| DocumentSymbol {
                        name: p.name.name.clone(),
                        detail: Some(param_text(an, loc, p)),
                        kind: SymbolKind::VARIABLE,
                        tags: None,
                        deprecated: None,
                        range: range(p.span),
                        selection_range: range(p.name.span),
                        children: None,
                    })
                    .collect();
                let detail = if surface {
                    "surface".to_string()
                } else {
                    g.ret.map(|r| r.name.as_str()).unwrap_or("").to_string()
                };
                out.push(DocumentSymbol {
                    name: g.name.name.clone(),
                    detail: Some(detail),
                    kind: if surface { SymbolKind::CLASS } else { SymbolKind::FUNCTION },
                    tags: None,
                    deprecated: None,
                    range: range(g.span),
                    selection_range: range(g.name.span),
                    children: Some(children),
                });
            }
        }
    }
    out
}
