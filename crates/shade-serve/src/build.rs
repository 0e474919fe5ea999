//! From the files on disk to what the page runs: the scene loaded without
//! specialization (every parameter stays a uniform the page can write),
//! its module, the plan, and the plan as JSON.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use glam::DVec3;
use serde_json::{Value, json};
use shade_gpu::{Plan, PlanResource, SceneModule};
use shade_render::load::CameraSetup;
use shade_render::{RenderOptions, Scene};

use crate::Options;

/// What to preview.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    /// A scene file (TOML).
    Scene(PathBuf),
    /// A `.shade` file, shown on the default preview scene (a sphere on a
    /// plane, two lights).
    Shader(PathBuf),
}

/// A build that failed: the diagnostics as the command line renders them,
/// one JSON object per diagnostic (shade_diag's format), and the files to
/// watch for a fix.
#[derive(Clone, Debug)]
pub struct Failure {
    pub text: String,
    pub diagnostics: Vec<Value>,
    pub files: Vec<PathBuf>,
}

impl Failure {
    fn plain(text: String, files: Vec<PathBuf>) -> Failure {
        Failure {
            text: format!("error: {text}\n"),
            diagnostics: vec![json!({ "severity": "error", "message": text })],
            files,
        }
    }
}

/// A scene that built.
pub(crate) struct Built {
    /// Locked while the reference renderer uses it with another camera.
    pub scene: Mutex<Scene>,
    pub camera: CameraSetup,
    pub objects: usize,
    pub plan: Plan,
    pub opts: RenderOptions,
    pub plan_json: String,
    /// The point the camera orbits.
    pub pivot: DVec3,
    /// `(group, binding)` of the surfaces' `sh_scene` uniform, if bound.
    pub scene_binding: Option<(u32, u32)>,
    pub files: Vec<PathBuf>,
    pub root: PathBuf,
    pub warnings: String,
}

impl Built {
    pub fn objects(&self) -> usize {
        self.objects
    }
}

/// The default preview scene for a `.shade` file named `file_name` with
/// these surfaces (the sphere gets the first, the floor the second, or the
/// first again); with none, the loader picks (and reports why it cannot).
pub fn preview_scene_text(file_name: &str, surfaces: &[String]) -> String {
    let q = |s: &str| Value::String(s.to_string()).to_string();
    let pick = |k: usize| match surfaces.len() {
        0 => String::new(),
        n => format!("surface = {}\n", q(&surfaces[k % n])),
    };
    format!(
        "# The default preview scene: a sphere on a plane, lit.\n\
         ambient = [0.04, 0.04, 0.05]\n\n\
         [camera]\nposition = [0.0, 1.4, 4.4]\nlook_at = [0.0, 0.1, 0.0]\nfov = 38\nresolution = [256, 192]\n\
         background = [0.05, 0.06, 0.09]\n\n\
         [[light]]\nposition = [4.0, 6.0, 5.0]\nintensity = 80.0\n\n\
         [[light]]\nposition = [-5.0, 3.0, 2.0]\ncolor = [0.6, 0.7, 1.0]\nintensity = 25.0\n\n\
         [[object]]\nshape = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nshader = {f}\n{s0}\n\
         [[object]]\nshape = \"plane\"\nnormal = [0.0, 1.0, 0.0]\npoint = [0.0, -1.0, 0.0]\nuv_scale = 4.0\nshader = {f}\n{s1}",
        f = q(file_name),
        s0 = pick(0),
        s1 = pick(1),
    )
}

/// The surfaces a `.shade` file defines (those that check).
fn surfaces_of(path: &Path, root: &Path) -> Vec<String> {
    let sandbox = shade_check::Sandbox::new(root);
    let Ok(text) = shade_check::sandbox::read_source(path) else { return Vec::new() };
    let mut loader = shade_check::SandboxLoader { sandbox: &sandbox };
    let checked = shade_check::check_source(&path.display().to_string(), path, text, &mut loader);
    checked.program.surfaces.iter().map(|s| s.name.clone()).collect()
}

/// Loads and compiles what `options` names.
pub(crate) fn build(options: &Options) -> Result<Built, Failure> {
    let (scene_path, text, root, mut files) = match &options.source {
        Source::Scene(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| Failure::plain(format!("cannot read `{}`: {e}", p.display()), vec![p.clone()]))?;
            (p.clone(), text, options.root.clone(), vec![p.clone()])
        }
        Source::Shader(f) => {
            let dir = f.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
            let root = options.root.clone().unwrap_or_else(|| dir.clone());
            let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let stem = f.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let text = preview_scene_text(&name, &surfaces_of(f, &root));
            (dir.join(format!("{stem}.preview.toml")), text, Some(root), vec![f.clone()])
        }
    };
    let scene = match shade_render::load::load_scene_with(&scene_path, &text, root.as_deref(), false) {
        Ok(s) => s,
        Err(e) => {
            let mut diagnostics = Vec::new();
            for (ds, map) in &e.groups {
                diagnostics.extend(ds.iter().map(|d| shade_diag::to_json(d, map)));
                files.extend(map.paths());
            }
            files.retain(|p| p.is_file());
            // Paths as the page shows them: relative to the asset root.
            let base = root.clone().unwrap_or_else(|| parent_dir(&scene_path));
            let prefix = format!("{}/", std::fs::canonicalize(&base).unwrap_or(base).display());
            let strip = |f: &mut Value| {
                if let Some(rel) = f.as_str().and_then(|s| s.strip_prefix(&prefix)).map(str::to_string) {
                    *f = Value::String(rel);
                }
            };
            for d in &mut diagnostics {
                strip(&mut d["file"]);
                for l in d["labels"].as_array_mut().into_iter().flatten() {
                    strip(&mut l["file"]);
                }
            }
            return Err(Failure { text: e.render(false).replace(&prefix, ""), diagnostics, files });
        }
    };
    files.extend(scene.files.iter().cloned());
    files.sort();
    files.dedup();
    let module = shade_gpu::scene_module_live(&scene).map_err(|e| Failure::plain(e.to_string(), files.clone()))?;
    let opts =
        RenderOptions { spp: options.spp, size: options.size, f64: false, time: 0.0, shadows: true, filter: true };
    let plan =
        shade_gpu::plan::plan(&scene, &opts, &module).map_err(|e| Failure::plain(e.to_string(), files.clone()))?;
    let scene_binding = module
        .output
        .bindings
        .iter()
        .find(|b| matches!(b.resource, shade_wgsl::Resource::Scene))
        .map(|b| (b.group, b.binding));
    let mut plan_json = plan_json(&scene, &module, &plan);
    plan_json["scene_file"] = json!(matches!(options.source, Source::Scene(_)));
    let plan_json = plan_json.to_string();
    let root = root.unwrap_or_else(|| parent_dir(&scene_path));
    let root = std::fs::canonicalize(&root).unwrap_or(root);
    let camera = scene.camera;
    let pivot = crate::view::pivot(&camera);
    Ok(Built {
        camera,
        objects: scene.objects.len(),
        warnings: scene.render_warnings(false),
        scene: Mutex::new(scene),
        plan,
        opts,
        plan_json,
        pivot,
        scene_binding,
        files,
        root,
    })
}

/// The directory of a file (`.` for a bare name).
fn parent_dir(p: &Path) -> PathBuf {
    p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf()
}

/// The plan as the page reads it.
fn plan_json(scene: &Scene, module: &SceneModule, plan: &Plan) -> Value {
    let bindings: Vec<Value> = plan
        .bindings
        .iter()
        .map(|b| {
            let mut o = json!({ "group": b.group, "binding": b.binding, "label": b.label });
            match &b.resource {
                PlanResource::Uniform(d) => {
                    o["kind"] = json!("uniform");
                    o["data"] = json!(base64(d));
                }
                PlanResource::Storage(d) => {
                    o["kind"] = json!("storage");
                    o["data"] = json!(base64(d));
                }
                PlanResource::Texture(t) => {
                    o["kind"] = json!("texture");
                    let levels: Vec<Value> = (0..t.level_count())
                        .map(|k| {
                            let l = t.level(k);
                            let bytes: Vec<u8> = l.texels.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
                            json!({ "width": l.width, "height": l.height, "data": base64(&bytes) })
                        })
                        .collect();
                    o["levels"] = json!(levels);
                }
                PlanResource::Output(size) => {
                    o["kind"] = json!("output");
                    o["size"] = json!(size);
                }
            }
            o
        })
        .collect();
    let objects: Vec<Value> = scene
        .objects
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let tree = o.surface.tree();
            let stats = module.output.surfaces.get(k);
            let block = plan.params.iter().find(|p| p.object == k);
            let parameters: Vec<Value> = stats
                .map(|s| {
                    s.params
                        .iter()
                        .filter_map(|l| {
                            let i = tree.params.iter().position(|p| p.name == l.name)?;
                            let p = &tree.params[i];
                            let value =
                                o.params.get(i).and_then(|c| c.components()).unwrap_or_else(|| l.default.clone());
                            Some(json!({
                                "name": l.name,
                                "type": p.ty.to_string(),
                                "wgsl_type": l.wgsl_type,
                                "offset": l.offset,
                                "size": l.size,
                                "value": value,
                                "default": l.default,
                                "meta": serde_json::to_value(&p.meta).unwrap_or(Value::Null),
                                "docs": p.docs.join("\n"),
                            }))
                        })
                        .collect()
                })
                .unwrap_or_default();
            json!({
                "index": k,
                "surface": tree.name,
                "function": stats.map(|s| s.function.clone()),
                "shader": o.shader.display().to_string(),
                "params": block.map(|b| json!({ "group": b.group, "binding": b.binding, "offset": b.offset })),
                "parameters": parameters,
            })
        })
        .collect();
    json!({
        "width": plan.width,
        "height": plan.height,
        "strata": plan.strata,
        "samples": plan.strata * plan.strata,
        "entry": shade_gpu::plan::ENTRY_POINT,
        "workgroup_size": [shade_gpu::plan::WORKGROUP_SIZE.0, shade_gpu::plan::WORKGROUP_SIZE.1],
        "camera": {
            "group": shade_gpu::GROUP_RAYCAST,
            "binding": shade_gpu::plan::CAMERA_BINDING,
            "sample_offset": shade_gpu::plan::CAMERA_SAMPLE_OFFSET,
        },
        "output": { "group": shade_gpu::GROUP_RAYCAST, "binding": shade_gpu::plan::OUTPUT_BINDING },
        "wgsl": module.wgsl,
        "bindings": bindings,
        "objects": objects,
    })
}

/// Standard base64 with padding (what the page's `atob` reads).
pub(crate) fn base64(bytes: &[u8]) -> String {
    use ::base64::Engine;
    ::base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// Decodes standard base64 with padding (what the page's `btoa` writes);
/// `None` on a stray byte.
pub(crate) fn unbase64(text: &str) -> Option<Vec<u8>> {
    use ::base64::Engine;
    ::base64::engine::general_purpose::STANDARD.decode(text).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips() {
        for n in 0..20u8 {
            let bytes: Vec<u8> = (0..n).map(|k| k.wrapping_mul(37).wrapping_add(200)).collect();
            assert_eq!(unbase64(&base64(&bytes)).as_deref(), Some(&bytes[..]));
        }
        assert_eq!(base64(b"foob"), "Zm9vYg==");
        assert_eq!(unbase64("Zm9v!"), None);
    }

    #[test]
    fn preview_scene_quotes_names() {
        let t = preview_scene_text("a \"b\".shade", &["s1".into(), "s2".into()]);
        assert!(t.contains("shader = \"a \\\"b\\\".shade\""), "{t}");
        assert!(t.contains("surface = \"s1\"") && t.contains("surface = \"s2\""), "{t}");
    }
}
