//! How definitions read in hovers, completions and signature help.

use shade_ir::builtins::{self, ArgDefault, Lowering, Overload};
use shade_ir::{Global, Type};
use shade_syntax::ast::{Function, Param};

use crate::analysis::{Analysis, ItemLoc};
use crate::index::Def;

/// A signature with the byte ranges of its parameters in the label.
pub struct Signature {
    pub label: String,
    pub params: Vec<(usize, usize)>,
    /// Parameter names, in order.
    pub names: Vec<String>,
    /// Whether each parameter may be left out.
    pub optional: Vec<bool>,
    pub doc: String,
}

fn type_name(t: Type) -> &'static str {
    t.keyword()
}

pub fn default_text(d: &ArgDefault) -> String {
    match d {
        ArgDefault::Global(g) => g.name().to_string(),
        ArgDefault::Const(c) => shade_ir::print::constant_to_string(c, &[], &[]),
    }
}

/// `fbm(vec3 p, int octaves = 6, ...) -> float`, as the built-in table
/// writes it.
pub fn builtin_signature(o: &Overload) -> Signature {
    let mut label = format!("{}(", o.name);
    let mut params = Vec::new();
    let mut names = Vec::new();
    let mut optional = Vec::new();
    for (k, p) in o.params.iter().filter(|p| !p.implicit).enumerate() {
        if k > 0 {
            label.push_str(", ");
        }
        let start = label.len();
        label.push_str(&format!("{} {}", type_name(p.ty), p.name));
        if let Some(d) = &p.default {
            label.push_str(&format!(" = {}", default_text(d)));
        }
        params.push((start, label.len()));
        names.push(p.name.to_string());
        optional.push(p.default.is_some());
    }
    if o.lowering == Lowering::Variadic {
        label.push_str(", ...");
    }
    label.push_str(&format!(") -> {}", o.ret));
    Signature { label, params, names, optional, doc: o.doc.to_string() }
}

pub fn param_text(an: &Analysis, loc: ItemLoc, p: &Param) -> String {
    let mut s = format!("{} {}", p.ty.name.as_str(), p.name.name);
    if let Some(d) = p.default {
        let text = an.text(loc.file);
        let span = an.files[loc.file.0 as usize].ast.expr(d).span;
        if let Some(t) = text.get(span.range()) {
            s.push_str(" = ");
            s.push_str(&one_line(t));
        }
    }
    s
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// `float ridge(float n, float sharpness = 2.0)` or `surface marble(...)`.
pub fn user_signature(an: &Analysis, loc: ItemLoc) -> Option<Signature> {
    let f: &Function = an.function(loc)?;
    let head = match f.ret {
        None => "surface".to_string(),
        Some(r) => r.name.as_str().to_string(),
    };
    let mut label = format!("{head} {}(", f.name.name);
    let mut params = Vec::new();
    for (k, p) in f.params.iter().enumerate() {
        if k > 0 {
            label.push_str(", ");
        }
        let start = label.len();
        label.push_str(&param_text(an, loc, p));
        params.push((start, label.len()));
    }
    label.push(')');
    Some(Signature {
        label,
        params,
        names: f.params.iter().map(|p| p.name.name.clone()).collect(),
        optional: f.params.iter().map(|p| p.default.is_some()).collect(),
        doc: docs(&f.docs),
    })
}

pub fn docs(lines: &[String]) -> String {
    lines.iter().map(|l| l.strip_prefix(' ').unwrap_or(l)).collect::<Vec<_>>().join("\n")
}

pub fn global_doc(g: Global) -> &'static str {
    match g {
        Global::P => "World-space hit point (lights are in the same space).",
        Global::Po => "Object-space hit point: patterns that stick to a moving or instanced object use this.",
        Global::N => "Shading normal (unit).",
        Global::Ng => "Geometric normal (unit).",
        Global::Uv => "Surface parameterization.",
        Global::T => "Tangent along increasing u (unit, may be degenerate).",
        Global::B => "Bitangent along increasing v (unit, may be degenerate).",
        Global::I => "Direction from the eye to the point (unit).",
        Global::Time => "Scene time in seconds.",
        Global::DPdx | Global::DPdy => "Screen-space differential of P (the pixel footprint).",
        Global::DUvdx | Global::DUvdy => "Screen-space differential of uv (the pixel footprint).",
        Global::DPdu | Global::DPdv => "Derivative of P along a surface parameter (not normalized; may be degenerate).",
    }
}

fn code(s: &str) -> String {
    format!("```shade\n{s}\n```")
}

/// Markdown for a definition.
pub fn def_markdown(an: &Analysis, def: Def, from: shade_diag::FileId) -> Option<String> {
    Some(match def {
        Def::Item(loc) => {
            let sig = user_signature(an, loc)?;
            let mut s = code(&sig.label);
            if !sig.doc.is_empty() {
                s.push_str("\n\n");
                s.push_str(&sig.doc);
            }
            if loc.file != from {
                let name = an.checked.sources.get(loc.file).map(|f| f.name.clone()).unwrap_or_default();
                s.push_str(&format!("\n\n*from `{}`*", short_name(&name)));
            }
            s
        }
        Def::Param(loc, k) => {
            let f = an.function(loc)?;
            let p = f.params.get(k)?;
            let what = if an.is_surface(loc) { "surface" } else { "function" };
            let mut s = format!("{}\n\nparameter of {what} `{}`", code(&param_text(an, loc, p)), f.name.name);
            if p.default.is_none() {
                s.push_str(" (no default: callers must give it)");
            }
            if let Some(meta) = &p.meta
                && let Some(t) = an.text(loc.file).get(meta.span.range())
            {
                s.push_str(&format!("\n\n{}", code(&one_line(t))));
            }
            let doc = docs(&p.docs);
            if !doc.is_empty() {
                s.push_str("\n\n");
                s.push_str(&doc);
            }
            s
        }
        Def::Var(span) => {
            let v = an.index.vars.get(&span)?;
            format!("{}\n\nlocal variable", code(&format!("{} {}", v.ty.as_str(), v.name)))
        }
        Def::Global(g) => format!("{}\n\n{}", code(&format!("{} {}", g.ty(), g.name())), global_doc(g)),
        Def::Pi => code("float PI = 3.141592653589793"),
        Def::Wrap(w) => format!("{}\n\ntexture wrap mode", code(&format!("wrap {}", w.name()))),
        Def::Constructor(t) => format!("{}\n\nconstructor of `{}`", code(&format!("{}(...)", t.as_str())), t.as_str()),
        Def::Builtin(name) => builtin_markdown(name),
        Def::File(f) => {
            let file = an.checked.sources.get(f)?;
            let mut s = format!("`{}`", short_name(&file.name));
            let docs = docs(&an.files.get(f.0 as usize)?.ast.inner_docs);
            if !docs.is_empty() {
                s.push_str("\n\n");
                s.push_str(&docs);
            }
            s
        }
    })
}

pub fn builtin_markdown(name: &str) -> String {
    let overloads = builtins::overloads(name);
    let sigs: Vec<String> = overloads.iter().map(|o| builtin_signature(o).label).collect();
    let mut docs: Vec<&str> = Vec::new();
    for o in &overloads {
        if !o.doc.is_empty() && !docs.contains(&o.doc) {
            docs.push(o.doc);
        }
    }
    let mut s = code(&sigs.join("\n"));
    if !docs.is_empty() {
        s.push_str("\n\n");
        s.push_str(&docs.join("\n\n"));
    }
    s.push_str("\n\n*built-in*");
    s
}

/// The last component of a file name.
pub fn short_name(name: &str) -> &str {
    name.rsplit(['/', '\\']).next().unwrap_or(name)
}
