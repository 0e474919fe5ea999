//! Completion: named arguments of the call being written, variables and
//! parameters in scope, globals, built-ins (as snippets with their named
//! parameters and defaults), functions and surfaces defined here or
//! imported, constructors, wrap modes, keywords; import paths inside an
//! `import` string; swizzles and `normal` after a dot.

use std::path::Path;

use lsp_types::{
    CompletionItem, CompletionItemKind, CompletionItemLabelDetails, CompletionTextEdit, Documentation,
    InsertTextFormat, MarkupContent, MarkupKind, TextEdit,
};
use shade_diag::FileId;
use shade_ir::{Global, builtins};

use crate::analysis::Analysis;
use crate::describe::{self, Signature, builtin_signature, user_signature};
use crate::index::Def;
use crate::locate::{Place, call_at, place_at};
use crate::text::LineIndex;
use crate::types::def_type;

const KEYWORDS: &[&str] = &["surface", "import", "if", "else", "return", "for", "break", "continue", "true", "false"];
const TYPES: &[&str] = &["bool", "int", "float", "vec2", "vec3", "vec4", "color", "texture", "material"];
const CONSTRUCTORS: &[&str] = &["float", "int", "bool", "vec2", "vec3", "vec4", "color"];

pub fn complete(an: &Analysis, file: FileId, offset: usize) -> Vec<CompletionItem> {
    let text = an.text(file);
    match place_at(text, offset) {
        Place::Nothing => Vec::new(),
        Place::Member => members(),
        Place::ImportPath { typed, start } => {
            let dir = an.files.get(file.0 as usize).and_then(|f| f.path.parent()).map(Path::to_path_buf);
            let own = an.files.get(file.0 as usize).map(|f| f.path.clone());
            let index = LineIndex::new(text);
            let range = index.range(start, offset);
            dir.map(|d| import_paths(&d, &typed, own.as_deref(), range)).unwrap_or_default()
        }
        Place::Code { .. } => code(an, file, offset),
    }
}

fn markdown(s: String) -> Option<Documentation> {
    (!s.is_empty()).then_some(Documentation::MarkupContent(MarkupContent { kind: MarkupKind::Markdown, value: s }))
}

fn members() -> Vec<CompletionItem> {
    let mut out = vec![CompletionItem {
        label: "normal".into(),
        kind: Some(CompletionItemKind::METHOD),
        detail: Some("normal(vec3 n) -> material".into()),
        insert_text: Some("normal(${1:n})".into()),
        insert_text_format: Some(InsertTextFormat::SNIPPET),
        ..Default::default()
    }];
    for s in ["x", "y", "z", "w", "xy", "xz", "yz", "xyz", "r", "g", "b", "a", "rgb"] {
        out.push(CompletionItem {
            label: s.into(),
            kind: Some(CompletionItemKind::FIELD),
            detail: Some("swizzle".into()),
            ..Default::default()
        });
    }
    out
}

/// A call snippet: the parameters without defaults as placeholders, or
/// with `named`, every parameter, those with defaults as `name: default`.
fn snippet(name: &str, sig: &Signature, defaults: &[Option<String>], named: bool) -> String {
    let mut parts = Vec::new();
    let mut k = 1;
    for (i, p) in sig.names.iter().enumerate() {
        match defaults.get(i).cloned().flatten() {
            Some(d) if named => {
                parts.push(format!("{p}: ${{{k}:{}}}", escape(&d)));
                k += 1;
            }
            Some(_) => {}
            None if sig.optional.get(i) == Some(&true) => {}
            None => {
                parts.push(format!("${{{k}:{p}}}"));
                k += 1;
            }
        }
    }
    format!("{name}({})", parts.join(", "))
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('$', "\\$").replace('}', "\\}")
}

fn code(an: &Analysis, file: FileId, offset: usize) -> Vec<CompletionItem> {
    let mut out = Vec::new();
    let text = an.text(file);
    // Named arguments of the call being written come first.
    if let Some(call) = call_at(text, offset).filter(|c| !c.method && c.named.is_none()) {
        let mut names: Vec<(String, String)> = Vec::new();
        if let Some((_, loc)) = an.visible_items(file).into_iter().find(|(n, _)| *n == call.callee) {
            if let Some(f) = an.function(loc) {
                for p in &f.params {
                    names.push((p.name.name.clone(), describe::param_text(an, loc, p)));
                }
            }
        } else {
            for o in builtins::overloads(&call.callee) {
                let sig = builtin_signature(o);
                for (i, n) in sig.names.iter().enumerate() {
                    let (a, b) = sig.params[i];
                    if !names.iter().any(|(m, _)| m == n) {
                        names.push((n.clone(), sig.label[a..b].to_string()));
                    }
                }
            }
            if matches!(call.callee.as_str(), "sample" | "sample_normal" | "sample_data") {
                for w in crate::types::wrap_names() {
                    out.push(item(w, CompletionItemKind::ENUM_MEMBER, "wrap mode", "0"));
                }
            }
        }
        for (n, detail) in names.into_iter().filter(|(n, _)| !call.given.contains(n)) {
            out.push(CompletionItem {
                label: format!("{n}:"),
                kind: Some(CompletionItemKind::FIELD),
                detail: Some(detail),
                insert_text: Some(format!("{n}: ")),
                sort_text: Some(format!("0{n}")),
                ..Default::default()
            });
        }
    }
    for v in an.index.visible_at(file, offset) {
        let ty = def_type(an, v.def).map(|t| t.to_string()).unwrap_or_default();
        let kind = if matches!(v.def, Def::Param(..)) { "parameter" } else { "variable" };
        let mut it = item(&v.name, CompletionItemKind::VARIABLE, &format!("{ty} ({kind})"), "1");
        it.label_details = Some(CompletionItemLabelDetails { detail: None, description: Some(ty) });
        out.push(it);
    }
    for g in Global::ALL {
        let mut it = item(g.name(), CompletionItemKind::CONSTANT, &format!("{} (global)", g.ty()), "2");
        it.documentation = markdown(describe::global_doc(g).to_string());
        out.push(it);
    }
    out.push(item("PI", CompletionItemKind::CONSTANT, "float", "2"));
    for (name, loc) in an.visible_items(file) {
        let Some(sig) = user_signature(an, loc) else { continue };
        let defaults: Vec<Option<String>> = an
            .function(loc)
            .map(|f| {
                f.params
                    .iter()
                    .map(|p| {
                        p.default.map(|d| {
                            an.text(loc.file)
                                .get(an.files[loc.file.0 as usize].ast.expr(d).span.range())
                                .unwrap_or("")
                                .to_string()
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        let mut doc = sig.doc.clone();
        if loc.file != file {
            let n = an.checked.sources.get(loc.file).map(|f| f.name.clone()).unwrap_or_default();
            doc.push_str(&format!("\n\n*from `{}`*", describe::short_name(&n)));
        }
        out.push(CompletionItem {
            label: name.clone(),
            kind: Some(CompletionItemKind::FUNCTION),
            detail: Some(sig.label.clone()),
            documentation: markdown(doc),
            insert_text: Some(snippet(&name, &sig, &defaults, false)),
            insert_text_format: Some(InsertTextFormat::SNIPPET),
            sort_text: Some(format!("3{name}")),
            ..Default::default()
        });
    }
    for name in builtins::names() {
        let overloads = builtins::overloads(name);
        let Some(first) = overloads.first() else { continue };
        let sig = builtin_signature(first);
        let defaults: Vec<Option<String>> = first
            .params
            .iter()
            .filter(|p| !p.implicit)
            .map(|p| p.default.as_ref().map(describe::default_text))
            .collect();
        let doc = describe::builtin_markdown(name);
        out.push(CompletionItem {
            label: name.to_string(),
            kind: Some(CompletionItemKind::FUNCTION),
            detail: Some(sig.label.clone()),
            label_details: Some(CompletionItemLabelDetails { detail: None, description: Some("built-in".into()) }),
            documentation: markdown(doc.clone()),
            insert_text: Some(snippet(name, &sig, &defaults, false)),
            insert_text_format: Some(InsertTextFormat::SNIPPET),
            sort_text: Some(format!("4{name}")),
            ..Default::default()
        });
        if defaults.iter().any(Option::is_some) {
            out.push(CompletionItem {
                label: format!("{name}(…named)"),
                filter_text: Some(name.to_string()),
                kind: Some(CompletionItemKind::SNIPPET),
                detail: Some(sig.label.clone()),
                documentation: markdown(doc),
                insert_text: Some(snippet(name, &sig, &defaults, true)),
                insert_text_format: Some(InsertTextFormat::SNIPPET),
                sort_text: Some(format!("4{name}~")),
                ..Default::default()
            });
        }
    }
    for c in CONSTRUCTORS {
        let mut it = item(c, CompletionItemKind::CONSTRUCTOR, "constructor", "5");
        it.insert_text = Some(format!("{c}($1)"));
        it.insert_text_format = Some(InsertTextFormat::SNIPPET);
        out.push(it);
    }
    for t in TYPES.iter().filter(|t| !CONSTRUCTORS.contains(t)) {
        out.push(item(t, CompletionItemKind::KEYWORD, "type", "6"));
    }
    for w in crate::types::wrap_names() {
        if !out.iter().any(|i| i.label == w) {
            out.push(item(w, CompletionItemKind::ENUM_MEMBER, "wrap mode", "6"));
        }
    }
    for k in KEYWORDS {
        out.push(item(k, CompletionItemKind::KEYWORD, "keyword", "7"));
    }
    out
}

fn item(label: &str, kind: CompletionItemKind, detail: &str, sort: &str) -> CompletionItem {
    CompletionItem {
        label: label.to_string(),
        kind: Some(kind),
        detail: Some(detail.to_string()),
        sort_text: Some(format!("{sort}{label}")),
        ..Default::default()
    }
}

/// `.shade` files and folders beside the importing file, under the folder
/// part of what is typed.
fn import_paths(dir: &Path, typed: &str, own: Option<&Path>, range: lsp_types::Range) -> Vec<CompletionItem> {
    let (folder, _) = typed.rsplit_once('/').map(|(a, b)| (format!("{a}/"), b)).unwrap_or((String::new(), typed));
    let Ok(entries) = std::fs::read_dir(dir.join(&folder)) else { return Vec::new() };
    let mut out = Vec::new();
    for e in entries.flatten().take(1000) {
        let path = e.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else { continue };
        if name.starts_with('.') {
            continue;
        }
        let is_dir = path.is_dir();
        if !is_dir && path.extension().is_none_or(|x| x != "shade") {
            continue;
        }
        if own.is_some_and(|o| shade_check::normalize(&path) == o) {
            continue;
        }
        let new_text = if is_dir { format!("{folder}{name}/") } else { format!("{folder}{name}") };
        out.push(CompletionItem {
            label: new_text.clone(),
            kind: Some(if is_dir { CompletionItemKind::FOLDER } else { CompletionItemKind::FILE }),
            text_edit: Some(CompletionTextEdit::Edit(TextEdit { range, new_text })),
            ..Default::default()
        });
    }
    out.sort_by(|a, b| a.label.cmp(&b.label));
    out
}
