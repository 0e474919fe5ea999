//! From a scene file to a [`SceneDesc`]: the file parsed with spans, its
//! numbers validated, its paths resolved in the sandbox, each object's
//! shader checked and its parameters set.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DVec3;
use shade_diag::{Code, Diagnostic, FileId, SourceMap, Span};
use shade_ir::{Constant, Type};

use crate::schema::{ObjectDef, SceneFile};
use crate::{
    CameraSetup, LoadError, ObjectDesc, ProjectorDesc, Sandbox, SandboxLoader, SceneDesc, ShapeDesc, codes, validate,
};

fn v3(a: &crate::schema::Nums) -> DVec3 {
    DVec3::from(validate::get3(a))
}

struct Cx<'a> {
    file: FileId,
    diags: Vec<Diagnostic>,
    other: Vec<(Vec<Diagnostic>, SourceMap)>,
    sandbox: &'a Sandbox,
    dir: PathBuf,
    shaders: HashMap<PathBuf, Option<Arc<shade_check::Checked>>>,
    /// Every texture and mesh file resolved.
    read: Vec<PathBuf>,
    /// Warnings at the scene's lines.
    warnings: Vec<Diagnostic>,
}

impl Cx<'_> {
    fn span(&self, r: std::ops::Range<usize>) -> Span {
        Span::new(self.file, r)
    }
    fn error(&mut self, code: Code, msg: impl Into<String>, at: std::ops::Range<usize>, label: impl Into<String>) {
        let d = Diagnostic::error(code, msg).with_primary(self.span(at), label);
        self.diags.push(d);
    }
}

/// Reads a scene and everything it says, collecting every problem: an
/// error only when the file cannot be read as a scene at all. The result
/// holds the objects that read well and the problems of the others
/// ([`SceneDesc::error`]). `root` overrides the asset root (by default the
/// scene's directory, or its `root` key).
pub fn read(path: &Path, text: &str, root: Option<&Path>) -> Result<SceneDesc, LoadError> {
    let mut map = SourceMap::new();
    let file = map.add(path.display().to_string(), path, text);
    // An unknown key stops serde at once: its line is blanked (offsets
    // kept) and the scene read again, so that every misspelt key is
    // reported in one run, with what the rest of the scene gives.
    let mut early: Vec<Diagnostic> = Vec::new();
    let mut current = std::borrow::Cow::Borrowed(text);
    let scene = loop {
        let parsed: Result<SceneFile, toml::de::Error> = toml::from_str(&current);
        let e = match parsed {
            Ok(s) => break Some(s),
            Err(e) => e,
        };
        {
            let span = e.span().unwrap_or(0..0);
            // Points and colours are read as lists (their length is checked
            // later, with the others): say what serde's "sequence" means.
            let msg =
                e.message().trim().replace("expected a sequence", "expected an array of numbers such as [0, 1, 0]");
            let code = if msg.contains("missing field") {
                codes::MISSING_KEY
            } else if msg.contains("invalid type") || msg.contains("invalid value") || msg.contains("invalid length") {
                codes::BAD_VALUE
            } else {
                codes::SYNTAX
            };
            let mut d = Diagnostic::error(code, format!("invalid scene: {msg}"))
                .with_primary(Span::new(file, span.clone()), "here");
            if let Some(h) = unknown_field_help(&msg) {
                d = d.with_help(h);
            }
            if code == codes::SYNTAX && !msg.starts_with("unknown field") && !early.is_empty() {
                // Made by a repair below (a key given twice): not the user's.
                break None;
            }
            let again = msg.starts_with("unknown field") && early.len() < MAX_UNKNOWN_KEYS;
            early.push(d);
            let next = respell_key(&current, span.clone(), &msg).or_else(|| blank_line(&current, span.start));
            match next.filter(|_| again) {
                Some(next) => current = std::borrow::Cow::Owned(next),
                None => break None,
            }
        }
    };
    let Some(scene) = scene else {
        early.sort_by_key(|d| d.primary_span().map(|s| (s.file, s.start, s.end)));
        return Err(LoadError { groups: vec![(early, map)] });
    };
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let dir = if dir.as_os_str().is_empty() { PathBuf::from(".") } else { dir };
    let root_dir = match (root, &scene.root) {
        (Some(r), _) => r.to_path_buf(),
        (None, Some(r)) => dir.join(r.get_ref()),
        (None, None) => dir.clone(),
    };
    let sandbox = Sandbox::new(&root_dir);
    let mut cx = Cx {
        file,
        diags: Vec::new(),
        other: Vec::new(),
        sandbox: &sandbox,
        dir: dir.clone(),
        shaders: HashMap::new(),
        read: Vec::new(),
        warnings: Vec::new(),
    };
    cx.diags.append(&mut early);
    cx.diags.extend(validate::check_numbers(&scene, file));
    let cam = &scene.camera;
    let position = v3(&cam.position);
    let forward = (v3(&cam.look_at) - position).normalize_or(DVec3::NEG_Z);
    let right = forward.cross(v3(&cam.up)).normalize_or(DVec3::X);
    let up = right.cross(forward);
    let res = cam.resolution.get_ref();
    let side = |k: usize| res.get(k).copied().unwrap_or(1).clamp(1, validate::MAX_RESOLUTION) as u32;
    let (w, h) = (side(0), side(1));
    let camera = CameraSetup {
        position,
        forward,
        right,
        up,
        tan_half_fov: (cam.fov.get_ref().clamp(0.01, 179.0).to_radians() * 0.5).tan(),
        width: w,
        height: h,
        background: cam.background.as_ref().map(v3).unwrap_or(DVec3::ZERO),
    };
    let lights = scene.lights.iter().map(|l| (v3(&l.position), v3(&l.color) * *l.intensity.get_ref())).collect();
    let projectors: Vec<ProjectorDesc> = scene
        .projectors
        .iter()
        .map(|p| ProjectorDesc {
            name: p.name.get_ref().clone(),
            position: v3(&p.position),
            target: v3(&p.target),
            up: v3(&p.up),
            fov_y: p.fov.get_ref().clamp(0.01, 179.0).to_radians(),
            aspect: p.aspect.get_ref().max(1e-6),
        })
        .collect();
    let mut objects = Vec::new();
    for obj in &scene.objects {
        if let Some(o) = read_object(&mut cx, obj.get_ref(), obj.span(), &projectors) {
            objects.push(o);
        }
    }
    let mut files: Vec<PathBuf> = std::fs::canonicalize(path).into_iter().collect();
    files.extend(cx.shaders.values().flatten().flat_map(|c| c.sources.paths()));
    files.extend(cx.read.iter().cloned());
    files.sort();
    files.dedup();
    let ambient = scene.ambient.as_ref().map(v3).unwrap_or(DVec3::ZERO);
    Ok(SceneDesc {
        camera,
        ambient,
        lights,
        projectors,
        objects,
        files,
        map,
        file,
        errors: cx.diags,
        other: cx.other,
        warnings: cx.warnings,
        sandbox,
        dir,
    })
}

/// [`read`], an error when anything went wrong.
pub fn load(path: &Path, text: &str, root: Option<&Path>) -> Result<SceneDesc, LoadError> {
    let scene = read(path, text, root)?;
    match scene.error() {
        Some(e) => Err(e),
        None => Ok(scene),
    }
}

/// The most misspelt keys of one scene reported before the rest is read.
const MAX_UNKNOWN_KEYS: usize = 64;

/// `text` with the unknown key at `span` respelt as the key the message
/// suggests, when it fits in the key and the spaces after it (byte offsets
/// kept), so that the rest of the scene reads as meant.
fn respell_key(text: &str, span: std::ops::Range<usize>, msg: &str) -> Option<String> {
    let help = unknown_field_help(msg)?;
    let best = help.strip_prefix("did you mean `")?.strip_suffix("`?")?;
    let key = text.get(span.clone())?;
    let room = key.len() + text[span.end..].bytes().take_while(|b| *b == b' ').count();
    if !key.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_') || best.len() > room {
        return None;
    }
    let mut out = String::with_capacity(text.len());
    out.push_str(&text[..span.start]);
    out.push_str(best);
    let used = best.len().saturating_sub(key.len());
    out.extend(std::iter::repeat_n(' ', key.len().saturating_sub(best.len())));
    out.push_str(&text[span.end + used..]);
    Some(out)
}

/// `text` with the line holding byte `at` turned into spaces (byte offsets
/// kept), or `None` if there is nothing left to blank there.
fn blank_line(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    if text[start..end].trim().is_empty() {
        return None;
    }
    let mut out = String::with_capacity(text.len());
    out.push_str(&text[..start]);
    // Every byte offset is kept: a multi-byte character becomes as many spaces.
    out.extend(
        text[start..end].chars().flat_map(|c| std::iter::repeat_n(if c == '\r' { '\r' } else { ' ' }, c.len_utf8())),
    );
    out.push_str(&text[end..]);
    Some(out)
}

fn unknown_field_help(msg: &str) -> Option<String> {
    // toml/serde say: unknown field `radus`, expected one of `a`, `b`, ...
    let rest = msg.strip_prefix("unknown field `")?;
    let (name, tail) = rest.split_once('`')?;
    let expected: Vec<&str> = tail.split('`').skip(1).step_by(2).collect();
    let best = expected
        .iter()
        .filter(|e| strsim::jaro_winkler(name, e) > 0.8)
        .max_by(|a, b| strsim::jaro_winkler(name, a).total_cmp(&strsim::jaro_winkler(name, b)))?;
    Some(format!("did you mean `{best}`?"))
}

fn require<'v, T>(
    cx: &mut Cx<'_>,
    v: &'v Option<T>,
    key: &str,
    shape: &str,
    at: &std::ops::Range<usize>,
) -> Option<&'v T> {
    if v.is_none() {
        cx.error(
            codes::MISSING_KEY,
            format!("a {shape} needs `{key}`"),
            at.clone(),
            format!("this {shape} has no `{key}`"),
        );
    }
    v.as_ref()
}

fn read_object(
    cx: &mut Cx<'_>,
    o: &ObjectDef,
    at: std::ops::Range<usize>,
    projectors: &[ProjectorDesc],
) -> Option<ObjectDesc> {
    let shape_name = o.shape.get_ref().as_str();
    let shape = match shape_name {
        "sphere" => ShapeDesc::Sphere {
            center: o.center.as_ref().map(v3).unwrap_or(DVec3::ZERO),
            radius: o.radius.as_ref().map_or(1.0, |r| *r.get_ref()),
        },
        "plane" => ShapeDesc::Plane {
            point: o.point.as_ref().map(v3).unwrap_or(DVec3::ZERO),
            normal: o.normal.as_ref().map(v3).unwrap_or(DVec3::Y),
            uv_scale: o.uv_scale.as_ref().map_or(1.0, |s| *s.get_ref()),
        },
        "quad" => {
            let c = require(cx, &o.corner, "corner", "quad", &at)?;
            let eu = require(cx, &o.edge_u, "edge_u", "quad", &at)?;
            let ev = require(cx, &o.edge_v, "edge_v", "quad", &at)?;
            ShapeDesc::Quad { corner: v3(c), edge_u: v3(eu), edge_v: v3(ev) }
        }
        "box" => {
            let lo = require(cx, &o.min, "min", "box", &at)?;
            let hi = require(cx, &o.max, "max", "box", &at)?;
            ShapeDesc::Box { min: v3(lo), max: v3(hi) }
        }
        "mesh" => {
            let Some(file) = &o.file else {
                cx.error(codes::MISSING_KEY, "a mesh needs `file`", at.clone(), "this mesh has no `file`");
                return None;
            };
            let path = match cx.sandbox.resolve(&cx.dir, file.get_ref()) {
                Ok(p) => {
                    cx.read.push(p.clone());
                    p
                }
                Err(why) => {
                    cx.error(why.code, format!("cannot use mesh `{}`", file.get_ref()), file.span(), why);
                    return None;
                }
            };
            ShapeDesc::Mesh {
                file: path,
                written: file.get_ref().clone(),
                at: file.span(),
                translate: o.translate.as_ref().map(v3).unwrap_or(DVec3::ZERO),
                scale: o.scale.as_ref().map_or(1.0, |s| *s.get_ref()),
            }
        }
        other => {
            let known = ["sphere", "plane", "quad", "box", "mesh"];
            let mut d = Diagnostic::error(codes::BAD_VALUE, format!("unknown shape `{other}`"))
                .with_primary(cx.span(o.shape.span()), "not a shape")
                .with_note("shapes: sphere, plane, quad, box, mesh");
            if let Some(best) =
                known.iter().max_by(|a, b| strsim::jaro_winkler(other, a).total_cmp(&strsim::jaro_winkler(other, b)))
            {
                if strsim::jaro_winkler(other, best) > 0.7 {
                    d = d.with_help(format!("did you mean `{best}`?"));
                }
            }
            cx.diags.push(d);
            return None;
        }
    };
    let shader_path = match cx.sandbox.resolve(&cx.dir, o.shader.get_ref()) {
        Ok(p) => p,
        Err(why) => {
            cx.error(why.code, format!("cannot use shader `{}`", o.shader.get_ref()), o.shader.span(), why);
            if let Some(best) = similar_file(cx.sandbox.root(), &cx.dir, o.shader.get_ref()) {
                if let Some(d) = cx.diags.last_mut() {
                    *d = d.clone().with_help(format!("did you mean `{best}`?"));
                }
            }
            return None;
        }
    };
    let checked = shader(cx, &shader_path, o.shader.get_ref())?;
    let names: Vec<&str> = checked.program.surfaces.iter().map(|s| s.name.as_str()).collect();
    let surface = match &o.surface {
        Some(name) => match checked.program.surfaces.iter().position(|t| t.name == *name.get_ref()) {
            Some(k) => k,
            None => {
                let mut d = Diagnostic::error(
                    codes::UNKNOWN_SURFACE,
                    format!("no surface `{}` in `{}`", name.get_ref(), o.shader.get_ref()),
                )
                .with_primary(cx.span(name.span()), "unknown surface")
                .with_note(format!("it defines: {}", names.join(", ")));
                if let Some(best) = shade_like_best(name.get_ref(), &names) {
                    d = d.with_help(format!("did you mean `{best}`?"));
                }
                cx.diags.push(d);
                return None;
            }
        },
        None => {
            if checked.program.surfaces.len() != 1 {
                cx.error(
                    codes::UNKNOWN_SURFACE,
                    format!("`{}` defines {} surfaces; say which", o.shader.get_ref(), checked.program.surfaces.len()),
                    o.shader.span(),
                    format!("add `surface = \"...\"` (one of: {})", names.join(", ")),
                );
                return None;
            }
            0
        }
    };
    let st = &checked.program.surfaces[surface];
    let mut params: Vec<Constant> = st.params.iter().map(|p| p.default).collect();
    let mut texture_paths: Vec<Option<PathBuf>> = vec![None; st.textures.len()];
    let mut unresolved: Vec<(usize, Diagnostic)> = Vec::new();
    for (k, t) in st.textures.iter().enumerate() {
        if let Some(p) = &t.default_path {
            match cx.sandbox.resolve(&t.base_dir, p) {
                Ok(real) => {
                    cx.read.push(real.clone());
                    texture_paths[k] = Some(real)
                }
                Err(why) => unresolved.push((
                    k,
                    Diagnostic::error(why.code, format!("cannot use texture `{p}`")).with_primary(t.span, why),
                )),
            }
        }
    }
    // A nested parameter (`a.scale`, of a surface instantiated inside this
    // one) may be written quoted (`"a.scale" = 2.0`), as a dotted key
    // (`a.scale = 2.0`) or as a table (`a = { scale = 2.0 }`): TOML reads
    // the last two as tables, flattened here to dotted names. The entries
    // of a table share its span.
    let mut entries: Vec<(String, std::ops::Range<usize>, std::ops::Range<usize>, &toml::Value)> = Vec::new();
    for (key, value) in &o.params {
        flatten_param(key.get_ref(), key.span(), value.span(), value.get_ref(), &mut entries);
    }
    for (name, key_span, value_span, value) in &entries {
        let name = name.as_str();
        if let Some(k) = st.params.iter().position(|p| p.name == name) {
            let ty = st.params[k].ty;
            let by_name = value.as_str().and_then(|name| shade_opt::choice_value(name, &st.params[k]));
            if let Some(Err(why)) = &by_name {
                cx.error(
                    codes::PARAMETER_TYPE,
                    format!("parameter `{name}` has no choice `{}`", value.as_str().unwrap_or("")),
                    value_span.clone(),
                    why.clone(),
                );
                continue;
            }
            let converted = match by_name {
                Some(Ok(c)) => Some(c),
                _ => convert_param(value, ty),
            };
            match converted {
                Some(c) => {
                    if let Some(w) = shade_check::range_warning(&st.params[k], &c) {
                        let decl = match checked.sources.get(st.params[k].span.file) {
                            Some(f) => {
                                let (line, col) =
                                    checked.sources.line_col(st.params[k].span.file, st.params[k].span.start as usize);
                                format!("`{name}` is declared at {}:{line}:{col}", f.name)
                            }
                            None => format!("`{name}` is declared in `{}`", o.shader.get_ref()),
                        };
                        cx.warnings.push(
                            w.with_primary(cx.span(value_span.clone()), "outside the declared range").with_note(decl),
                        );
                    }
                    params[k] = c
                }
                None => cx.error(
                    codes::PARAMETER_TYPE,
                    format!("parameter `{name}` has type `{ty}`"),
                    value_span.clone(),
                    format!("expected {}", describe(ty)),
                ),
            }
        } else if let Some(k) = st.textures.iter().position(|t| t.name == name) {
            match value.as_str() {
                Some(p) => {
                    // The scene's file replaces the default, broken or not.
                    unresolved.retain(|(slot, _)| *slot != k);
                    match cx.sandbox.resolve(&cx.dir, p) {
                        Ok(real) => {
                            cx.read.push(real.clone());
                            texture_paths[k] = Some(real)
                        }
                        Err(why) => {
                            cx.error(why.code, format!("cannot use texture `{p}`"), value_span.clone(), why);
                            texture_paths[k] = Some(PathBuf::new());
                        }
                    }
                }
                None => cx.error(
                    codes::PARAMETER_TYPE,
                    format!("`{name}` is a texture"),
                    value_span.clone(),
                    "expected a file name (a string)",
                ),
            }
        } else {
            let mut known: Vec<&str> = st.params.iter().map(|p| p.name.as_str()).collect();
            known.extend(st.textures.iter().map(|t| t.name.as_str()));
            let mut d =
                Diagnostic::error(codes::UNKNOWN_PARAMETER, format!("surface `{}` has no parameter `{name}`", st.name))
                    .with_primary(cx.span(key_span.clone()), "unknown parameter");
            if let Some(best) = shade_like_best(name, &known) {
                d = d.with_help(format!("did you mean `{best}`?"));
            } else if !known.is_empty() {
                d = d.with_note(format!("its parameters are: {}", known.join(", ")));
            }
            cx.diags.push(d);
        }
    }
    let mut proj = Vec::new();
    for name in &st.projectors {
        match projectors.iter().position(|p| p.name == *name) {
            Some(k) => proj.push(k),
            None => {
                let known: Vec<&str> = projectors.iter().map(|p| p.name.as_str()).collect();
                let mut d = Diagnostic::error(
                    codes::UNKNOWN_PROJECTOR,
                    format!("surface `{}` projects from `{name}`, which the scene does not define", st.name),
                )
                .with_primary(cx.span(o.shader.span()), "worn here")
                .with_help(format!("add a [[projector]] with name = \"{name}\""));
                if let Some(best) = shade_like_best(name, &known) {
                    d = d.with_help(format!("did you mean `{best}`?"));
                }
                cx.diags.push(d);
            }
        }
    }
    if proj.len() != st.projectors.len() {
        return None;
    }
    Some(ObjectDesc {
        shape,
        shader: shader_path,
        shader_at: o.shader.span(),
        checked: checked.clone(),
        surface,
        params,
        textures: texture_paths,
        unresolved_textures: unresolved,
        projectors: proj,
    })
}

/// For a path that names no file: the path with the closest file name of
/// the same extension in its directory, if one is a likely typo. Only a
/// directory inside the asset root is listed.
fn similar_file(root: &Path, dir: &Path, written: &str) -> Option<String> {
    let written_path = Path::new(written);
    let name = written_path.file_name()?.to_str()?;
    let parent = written_path.parent().unwrap_or(Path::new(""));
    let ext = written_path.extension();
    let listed = std::fs::canonicalize(dir.join(parent)).ok()?;
    if !listed.starts_with(std::fs::canonicalize(root).ok()?) {
        return None;
    }
    let mut names: Vec<String> = std::fs::read_dir(listed)
        .ok()?
        .flatten()
        .filter(|e| e.path().extension() == ext && e.path().is_file())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .collect();
    names.sort();
    let best = shade_diag::did_you_mean(name, names.iter().map(String::as_str))?;
    Some(if parent.as_os_str().is_empty() { best.to_string() } else { format!("{}/{best}", parent.display()) })
}

fn shade_like_best<'a>(name: &str, candidates: &[&'a str]) -> Option<&'a str> {
    shade_diag::did_you_mean(name, candidates.iter().copied())
}

fn describe(ty: Type) -> String {
    match ty {
        Type::Float => "a number".into(),
        Type::Int => "an integer".into(),
        Type::Bool => "true or false".into(),
        Type::Wrap => "a wrap mode: \"repeat\", \"clamp\" or \"mirror\"".into(),
        t if t.is_vector() => format!("an array of {} numbers (or one number for all)", t.width()),
        t => format!("a {t}"),
    }
}

/// Appends `value` under `name`, a table's entries as `name.key`.
fn flatten_param<'v>(
    name: &str,
    key_span: std::ops::Range<usize>,
    value_span: std::ops::Range<usize>,
    value: &'v toml::Value,
    out: &mut Vec<(String, std::ops::Range<usize>, std::ops::Range<usize>, &'v toml::Value)>,
) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                flatten_param(&format!("{name}.{k}"), key_span.clone(), value_span.clone(), v, out);
            }
        }
        v => out.push((name.to_string(), key_span, value_span, v)),
    }
}

fn convert_param(v: &toml::Value, ty: Type) -> Option<Constant> {
    let num = |v: &toml::Value| match v {
        toml::Value::Float(f) if f.is_finite() && f.abs() <= f32::MAX as f64 => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match ty {
        Type::Float => num(v).map(Constant::Float),
        Type::Int => match v {
            toml::Value::Integer(i) => i32::try_from(*i).ok().map(Constant::Int),
            _ => None,
        },
        Type::Bool => v.as_bool().map(Constant::Bool),
        t if t.is_vector() => {
            let w = t.width();
            match v {
                toml::Value::Array(a) if a.len() == w => {
                    let comps: Option<Vec<f64>> = a.iter().map(num).collect();
                    comps.map(|c| Constant::from_components(t, &c))
                }
                other => num(other).map(|x| Constant::from_components(t, &[x; 4])),
            }
        }
        _ => None,
    }
}

fn shader(cx: &mut Cx<'_>, path: &Path, written: &str) -> Option<Arc<shade_check::Checked>> {
    if let Some(c) = cx.shaders.get(path) {
        return c.clone();
    }
    let text = match shade_check::sandbox::read_source(path) {
        Ok(t) => t,
        Err(e) => {
            cx.diags.push(Diagnostic::error(codes::CANNOT_READ, format!("cannot read `{written}`: {e}")));
            cx.shaders.insert(path.to_path_buf(), None);
            return None;
        }
    };
    let name = cx.dir.join(written);
    let name = shade_check::normalize(&name).display().to_string();
    let checked = shade_check::check_source(&name, path, text, &mut SandboxLoader { sandbox: cx.sandbox });
    let result = if checked.has_errors() {
        cx.other.push((checked.diagnostics.clone(), checked.sources.clone()));
        None
    } else {
        Some(Arc::new(checked))
    };
    cx.shaders.insert(path.to_path_buf(), result.clone());
    result
}
