//! From syntax to the typed shade tree.
//!
//! [`check_source`] parses a file and everything it imports (through a
//! [`Loader`], so that this crate does no I/O of its own), resolves names,
//! checks types against the one table of built-ins
//! ([`shade_ir::builtins`]), inlines plain functions and surface calls, and
//! returns a [`shade_ir::Program`] with one verified [`shade_ir::ShadeTree`]
//! per surface of the root file, together with every diagnostic found.
//!
//! Each function and surface is checked once on its own (its diagnostics are
//! reported then); calls check the callee's body again with the arguments
//! bound, with diagnostics muted except constant-folding errors, which only
//! the arguments can cause.

mod check;
pub mod codes;
mod meta;
mod modules;
pub mod sandbox;
mod types_help;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use shade_diag::{Code, Diagnostic, SourceMap, Span};
use shade_ir::{Constant, Node, Program, Type};
use shade_syntax::ast::Item;

use check::{Checker, ItemRef};
pub use check::{MAX_INLINED_CALLS, MAX_LOOP_ITERATIONS, MAX_TREE_NODES, MAX_UNROLLED_ITERATIONS, type_of};
pub use meta::range_warning;
pub use modules::{FsLoader, Loader, normalize};
pub use sandbox::{Sandbox, SandboxLoader};
pub use types_help::conversion_cost;

/// The result of checking a file.
pub struct Checked {
    /// One tree per surface of the root file that checked without errors.
    pub program: Program,
    /// Errors and warnings, sorted by file and position.
    pub diagnostics: Vec<Diagnostic>,
    /// Every file read, for rendering the diagnostics.
    pub sources: SourceMap,
}

impl Checked {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(|d| d.is_error())
    }
}

/// Checks the text of a root file that lives at `path`; its imports are
/// read through `loader`, relative to the importing file.
///
/// ```
/// use std::path::Path;
///
/// let text = "surface glow(color tint = color(1, 0.5, 0.2)) { return emission(tint * 2.0); }";
/// let checked = shade_check::check_source("glow.shade", Path::new("glow.shade"), text.into(), &mut shade_check::FsLoader);
/// assert!(!checked.has_errors());
/// let tree = &checked.program.surfaces[0];
/// assert_eq!((tree.name.as_str(), tree.params[0].name.as_str()), ("glow", "tint"));
///
/// // Errors are values with spans, rendered like rustc's.
/// let checked = shade_check::check_source("bad.shade", Path::new("bad.shade"), "surface s() { return emission(c); }".into(), &mut shade_check::FsLoader);
/// assert!(checked.has_errors());
/// let text = shade_diag::render(&checked.diagnostics, &checked.sources, false);
/// assert!(text.contains("bad.shade:1:"), "{text}");
/// ```
pub fn check_source(name: &str, path: &Path, text: String, loader: &mut dyn Loader) -> Checked {
    check_sources(vec![(name.to_string(), path.to_path_buf(), text)], loader)
}

/// Checks several root files together (as `shadec check a.shade b.shade`
/// does): every file, root or imported, is read, parsed and checked once,
/// however many roots import it, so checking n files costs the sum of
/// their sizes, not n times their imports. The program holds the surfaces
/// of every root, in order.
pub fn check_sources(roots: Vec<(String, PathBuf, String)>, loader: &mut dyn Loader) -> Checked {
    let mut sources = SourceMap::new();
    let mut diagnostics = Vec::new();
    let (modules, root_modules) = {
        let mut cx = modules::LoadCx::new(loader, &mut sources, &mut diagnostics);
        let mut root_modules = Vec::new();
        for (name, path, text) in roots {
            let m = cx.add_root_once(&name, &path, text);
            if !root_modules.contains(&m) {
                root_modules.push(m);
            }
        }
        (cx.modules, root_modules)
    };
    let scopes = build_scopes(&modules, &mut diagnostics);
    let mut checker = Checker::new(&modules, scopes);
    let mut per_module: Vec<Vec<shade_ir::ShadeTree>> = (0..modules.len()).map(|_| Vec::new()).collect();
    for (m, module) in modules.iter().enumerate() {
        for (i, item) in module.ast.items.iter().enumerate() {
            let before = checker.diagnostics.len();
            match item {
                Item::Import(_) => {}
                Item::Function(_) => check_function(&mut checker, (m, i)),
                Item::Surface(_) => {
                    if let Some(tree) = check_surface(&mut checker, (m, i)) {
                        if root_modules.contains(&m) {
                            per_module[m].push(tree);
                        }
                    }
                }
            }
            // Unused-name warnings in a body with errors are noise.
            if checker.diagnostics[before..].iter().any(|d| d.is_error()) {
                let mut k = before;
                while k < checker.diagnostics.len() {
                    let code = checker.diagnostics[k].code;
                    if code == codes::UNUSED_VARIABLE || code == codes::UNUSED_PARAMETER {
                        checker.diagnostics.remove(k);
                    } else {
                        k += 1;
                    }
                }
            }
        }
    }
    let mut program = Program::default();
    for m in root_modules {
        program.surfaces.append(&mut per_module[m]);
    }
    // A file with syntax errors gets no warnings: recovery makes them noise.
    let broken_files: Vec<shade_diag::FileId> = diagnostics
        .iter()
        .filter(|d| d.is_error() && (d.code.0.starts_with("E00") || d.code.0.starts_with("E01")))
        .filter_map(|d| d.primary_span().map(|s| s.file))
        .collect();
    diagnostics.extend(checker.diagnostics);
    diagnostics.retain(|d| d.is_error() || !d.primary_span().is_some_and(|s| broken_files.contains(&s.file)));
    diagnostics.sort_by_key(|d| d.primary_span().map(|s| (s.file, s.start, s.end)));
    diagnostics.dedup();
    Checked { program, diagnostics, sources }
}

/// Checks a single expression, as `shadec eval` does: `expr` may call the
/// functions and surfaces of the `imports` (paths as given). The result
/// has one tree, `__eval`, whose root is the expression's value (of any
/// non-static type; a material evaluates to its radiance).
pub fn check_expression(expr: &str, imports: &[String], loader: &mut dyn Loader) -> Checked {
    let mut text = String::new();
    for imp in imports {
        text.push_str(&format!("import {imp:?};\n"));
    }
    text.push_str(&format!("surface __eval() {{ return ({expr}); }}\n"));
    let mut sources = SourceMap::new();
    let mut diagnostics = Vec::new();
    let modules = {
        let mut cx = modules::LoadCx::new(loader, &mut sources, &mut diagnostics);
        cx.add_root("<expression>", Path::new("<expression>"), text);
        cx.modules
    };
    let scopes = build_scopes(&modules, &mut diagnostics);
    let mut checker = Checker::new(&modules, scopes);
    let mut program = Program::default();
    let item = modules[0].ast.items.iter().position(|i| matches!(i, Item::Surface(f) if f.name.name == "__eval"));
    if let Some(i) = item {
        checker.infer_return = Some((0, i));
        if let Some(tree) = check_surface(&mut checker, (0, i)) {
            program.surfaces.push(tree);
        }
    }
    diagnostics.extend(checker.diagnostics);
    diagnostics.retain(|d| d.is_error());
    diagnostics.dedup();
    Checked { program, diagnostics, sources }
}

/// Names that user definitions may not take.
fn reserved(name: &str) -> Option<&'static str> {
    if ["float", "int", "bool", "vec2", "vec3", "vec4", "color"].contains(&name) {
        return Some("a type constructor");
    }
    if !shade_ir::builtins::overloads(name).is_empty() {
        return Some("a built-in function");
    }
    None
}

fn build_scopes(modules: &[modules::Module], diagnostics: &mut Vec<Diagnostic>) -> Vec<HashMap<String, Vec<ItemRef>>> {
    let own: Vec<HashMap<String, ItemRef>> = modules
        .iter()
        .enumerate()
        .map(|(m, module)| {
            let mut map: HashMap<String, ItemRef> = HashMap::new();
            for (i, item) in module.ast.items.iter().enumerate() {
                let f = match item {
                    Item::Surface(f) | Item::Function(f) => f,
                    Item::Import(_) => continue,
                };
                if let Some(what) = reserved(&f.name.name) {
                    diagnostics.push(
                        Diagnostic::error(codes::RESERVED_NAME, format!("`{}` is {what}", f.name.name))
                            .with_primary(f.name.span, "cannot be redefined")
                            .with_help("choose another name"),
                    );
                    continue;
                }
                if let Some(&(_, first)) = map.get(&f.name.name) {
                    let first_span = match &module.ast.items[first] {
                        Item::Surface(g) | Item::Function(g) => g.name.span,
                        Item::Import(imp) => imp.span,
                    };
                    diagnostics.push(
                        Diagnostic::error(codes::DUPLICATE_DEFINITION, format!("`{}` is defined twice", f.name.name))
                            .with_primary(f.name.span, "defined again here")
                            .with_secondary(first_span, "first defined here")
                            .with_help("rename one of them"),
                    );
                    continue;
                }
                map.insert(f.name.name.clone(), (m, i));
            }
            map
        })
        .collect();
    modules
        .iter()
        .enumerate()
        .map(|(m, module)| {
            let mut scope: HashMap<String, Vec<ItemRef>> = HashMap::new();
            for (name, item) in &own[m] {
                scope.entry(name.clone()).or_default().push(*item);
            }
            for &imp in &module.imports {
                for (name, item) in &own[imp] {
                    // A file's own definition wins over an imported one of the same name.
                    if own[m].contains_key(name) {
                        continue;
                    }
                    let entry = scope.entry(name.clone()).or_default();
                    if !entry.contains(item) {
                        entry.push(*item);
                    }
                }
            }
            scope
        })
        .collect()
}

fn zero_of(ty: Type) -> Constant {
    match ty {
        Type::Bool => Constant::Bool(false),
        Type::Int => Constant::Int(0),
        Type::Float => Constant::Float(0.0),
        Type::Wrap => Constant::Wrap(shade_ir::Wrap::Repeat),
        t => Constant::from_components(t, &[0.0; 4]),
    }
}

/// Checks a plain function on its own, with opaque parameters.
fn check_function(checker: &mut Checker<'_>, item: ItemRef) {
    let Some(f) = checker.function(item) else { return };
    checker.reset_builder();
    checker.root_item = Some(item);
    let mut params = Vec::new();
    for (k, p) in f.params.iter().enumerate() {
        let ty = type_of(p.ty.name);
        meta::refuse_function_meta(p, &f.name.name, &mut checker.diagnostics);
        if let Some(def) = p.default {
            let _ = checker.default_value_in(item, &f.params[..k], &params, p, def, true);
        }
        params.push((Some(placeholder(checker, ty, &p.name.name, p.span, item.0)), ty));
    }
    let _ = checker.body(item, params, true);
    checker.root_item = None;
}

fn placeholder(checker: &mut Checker<'_>, ty: Type, name: &str, span: Span, module: usize) -> shade_ir::NodeId {
    match ty {
        Type::Texture => checker.texture_slot(Some(name), None, module, span),
        Type::Material => {
            let black = checker.b.constant_node(zero_of(Type::Color), span);
            checker.b.add(Node::Call(shade_ir::Op::Emission, vec![black]), Type::Material, span).0
        }
        _ => {
            let id = shade_ir::ParamId(checker.b.params.len() as u32);
            checker.b.params.push(shade_ir::ParamInfo {
                name: name.to_string(),
                ty,
                default: zero_of(ty),
                span,
                docs: Vec::new(),
                meta: Default::default(),
            });
            checker.b.add(Node::Param(id), ty, span).0
        }
    }
}

/// Checks a surface as an entry point: its numeric parameters become
/// uniforms, its texture parameters texture slots.
fn check_surface(checker: &mut Checker<'_>, item: ItemRef) -> Option<shade_ir::ShadeTree> {
    let f = checker.function(item)?;
    checker.reset_builder();
    checker.root_item = Some(item);
    checker.expose_nested = checker.infer_return != Some(item);
    let errors_before = checker.diagnostics.iter().filter(|d| d.is_error()).count();
    let mut entry = true;
    let mut params = Vec::new();
    for (k, p) in f.params.iter().enumerate() {
        let ty = type_of(p.ty.name);
        let value = match (ty, p.default) {
            (Type::Texture, Some(def)) => checker.default_value_in(item, &f.params[..k], &params, p, def, true),
            (Type::Texture, None) => Some(checker.texture_slot(Some(&p.name.name), None, item.0, p.span)),
            (Type::Material, Some(def)) => checker.default_value_in(item, &f.params[..k], &params, p, def, true),
            (Type::Material, None) => {
                entry = false;
                Some(placeholder(checker, ty, &p.name.name, p.span, item.0))
            }
            (_, def) => {
                let default = match def {
                    None => Some(zero_of(ty)),
                    Some(def) => {
                        let v = checker.default_value_in(item, &f.params[..k], &params, p, def, true);
                        match v.map(|v| checker.b.constant(v)) {
                            Some(Some(c)) => Some(c),
                            Some(None) => {
                                let span = f.params[k].span;
                                checker.diagnostics.push(
                                    Diagnostic::error(
                                        codes::DEFAULT_NOT_CONSTANT,
                                        format!("the default of surface parameter `{}` is not a constant", p.name.name),
                                    )
                                    .with_primary(span, "depends on the shading point or on other parameters")
                                    .with_help("give a constant default and compute the rest in the body"),
                                );
                                None
                            }
                            None => None,
                        }
                    }
                };
                let default_span = p.default.map_or(p.name.span, |d| checker.modules[item.0].ast.expr(d).span);
                let meta = meta::check_param_meta(
                    p,
                    ty,
                    default.as_ref().map(|c| (c, default_span)),
                    &mut checker.diagnostics,
                );
                default.map(|c| {
                    let id = shade_ir::ParamId(checker.b.params.len() as u32);
                    checker.b.params.push(shade_ir::ParamInfo {
                        name: p.name.name.clone(),
                        ty,
                        default: c,
                        span: p.name.span,
                        docs: p.docs.clone(),
                        meta,
                    });
                    checker.b.add(Node::Param(id), ty, p.name.span).0
                })
            }
        };
        let own_slot = p
            .default
            .is_none_or(|d| matches!(checker.modules[item.0].ast.expr(d).kind, shade_syntax::ast::ExprKind::Str(_)));
        if matches!(ty, Type::Texture | Type::Material) {
            let meta = meta::check_param_meta(p, ty, None, &mut checker.diagnostics);
            if ty == Type::Texture && own_slot {
                if let Some(v) = value {
                    if let Some(Constant::Texture(t)) = checker.b.constant(v) {
                        if let Some(info) = checker.b.textures.get_mut(t.index()) {
                            info.name = p.name.name.clone();
                            info.docs = p.docs.clone();
                            info.meta = meta;
                        }
                    }
                }
            }
        }
        params.push((value, ty));
    }
    let root = checker.body(item, params, true);
    checker.root_item = None;
    checker.expose_nested = false;
    let root = root?;
    if checker.infer_return == Some(item) && checker.b.ty(root).is_static() {
        // `shadec eval` of a string, a wrap mode or a texture.
        let ty = checker.b.ty(root);
        let span = checker.b.spans.get(root.index()).copied().unwrap_or(f.name.span);
        checker.diagnostics.push(
            Diagnostic::error(codes::NOT_A_VALUE, format!("a `{ty}` cannot be evaluated at points"))
                .with_primary(span, format!("this is a `{ty}`, known before any point is shaded"))
                .with_help("evaluate a number, vector, colour, bool or material, e.g. `sample(t, uv)` for a texture"),
        );
        return None;
    }
    let errors_after = checker.diagnostics.iter().filter(|d| d.is_error()).count();
    if !entry || errors_after > errors_before {
        return None;
    }
    let builder = checker.take_builder();
    let tree = builder.finish(f.name.name.clone(), f.name.span, f.docs.clone(), root);
    let verified =
        if checker.infer_return == Some(item) { shade_ir::verify_any_root(&tree) } else { shade_ir::verify(&tree) };
    if let Err(e) = verified {
        checker.diagnostics.push(
            Diagnostic::error(Code("E9001"), format!("internal compiler error: {e}"))
                .with_primary(f.name.span, "while checking this surface")
                .with_note("this is a bug in shadec, not in your shader; please report it with this file"),
        );
        return None;
    }
    Some(tree)
}
