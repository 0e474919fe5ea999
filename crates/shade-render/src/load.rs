//! From a scene ([`shade_scene::SceneDesc`]: the file read, checked and
//! its values set) to a [`Scene`] ready to render: each surface prepared
//! for the interpreter (and specialized for the scene's values), textures
//! and meshes loaded, shapes built.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DVec3;
use shade_diag::{Code, Diagnostic, SourceMap};
use shade_eval::kernels::mapping::{Mat4, projector_matrix};
use shade_eval::kernels::vec::V3;
use shade_eval::textures::TextureCache;
use shade_eval::{SlotTextures, Surface};
use shade_ir::{Constant, Filter};
pub use shade_scene::{CameraSetup, LoadError, PathError, Sandbox, SandboxLoader, codes};
use shade_scene::{ObjectDesc, SceneDesc, ShapeDesc};

use crate::geometry::{Mesh, Shape, cuboid, onb, quad};

/// A scene ready to render.
pub struct Scene {
    pub camera: CameraSetup,
    pub ambient: DVec3,
    /// (position, radiant intensity) per light.
    pub lights: Vec<(DVec3, DVec3)>,
    pub objects: Vec<Object>,
    /// Every file the scene was made from (the scene, its shaders and
    /// their imports, textures, meshes), as real paths: outputs may not
    /// overwrite them.
    pub files: Vec<PathBuf>,
    /// Warnings of a scene that loaded (W0006: a parameter value outside
    /// its declared range), with the source map they point into.
    pub warnings: Vec<(Vec<Diagnostic>, SourceMap)>,
}

impl Scene {
    /// The warnings as text, as [`LoadError::render`] writes errors.
    pub fn render_warnings(&self, color: bool) -> String {
        self.warnings.iter().map(|(d, m)| shade_diag::render(d, m, color)).collect()
    }
}

/// One object with its compiled surface and everything the surface reads.
pub struct Object {
    pub shape: Shape,
    /// The `.shade` file the surface comes from, as resolved in the sandbox.
    pub shader: PathBuf,
    pub surface: Arc<Surface>,
    pub params: Vec<Constant>,
    pub textures: Vec<SlotTextures>,
    pub projectors: Vec<Mat4<f64>>,
}

/// Loads a scene. `root` overrides the asset root (by default the scene's
/// directory, or its `root` key).
pub fn load_scene(path: &Path, text: &str, root: Option<&Path>) -> Result<Scene, LoadError> {
    load_scene_with(path, text, root, true)
}

/// [`load_scene`], choosing whether each surface is specialized for the
/// scene (its parameter values folded in; see shade-opt).
pub fn load_scene_with(path: &Path, text: &str, root: Option<&Path>, specialize: bool) -> Result<Scene, LoadError> {
    build(&shade_scene::read(path, text, root)?, specialize)
}

/// [`load_scene_with`] with a filter mode for the surfaces
/// ([`shade_ir::Filter::Bandlimit`] band-limits each one).
pub fn load_scene_filtered(
    path: &Path,
    text: &str,
    root: Option<&Path>,
    specialize: bool,
    filter: Filter,
) -> Result<Scene, LoadError> {
    build_filtered(&shade_scene::read(path, text, root)?, specialize, filter)
}

/// The renderable scene of `desc`, reporting its problems and those found
/// while loading its textures and meshes together, as one run.
pub fn build(desc: &SceneDesc, specialize: bool) -> Result<Scene, LoadError> {
    build_filtered(desc, specialize, Filter::Footprint)
}

/// [`build`], with each surface expanded for `filter`
/// (`shade_eval::Surface::with_filter`).
pub fn build_filtered(desc: &SceneDesc, specialize: bool, filter: Filter) -> Result<Scene, LoadError> {
    let mut cx = Cx { desc, diags: Vec::new(), other: Vec::new(), textures: TextureCache::new(), specialize, filter };
    let v3k = |a: DVec3| V3::new(a.x, a.y, a.z);
    let projectors: Vec<Mat4<f64>> = desc
        .projectors
        .iter()
        .map(|p| projector_matrix(v3k(p.position), v3k(p.target), v3k(p.up), p.fov_y, p.aspect))
        .collect();
    let mut objects = Vec::new();
    for o in &desc.objects {
        if let Some(o) = build_object(&mut cx, o, &projectors) {
            objects.push(o);
        }
    }
    if desc.has_errors() || !cx.diags.is_empty() || !cx.other.is_empty() {
        let mut all = desc.clone();
        all.errors.append(&mut cx.diags);
        all.other.append(&mut cx.other);
        return Err(all.error().unwrap_or_default());
    }
    Ok(Scene {
        camera: desc.camera,
        ambient: desc.ambient,
        lights: desc.lights.clone(),
        objects,
        files: desc.files.clone(),
        warnings: desc.warning_groups(),
    })
}

struct Cx<'a> {
    desc: &'a SceneDesc,
    /// Errors at the scene's lines.
    diags: Vec<Diagnostic>,
    other: Vec<(Vec<Diagnostic>, SourceMap)>,
    textures: TextureCache,
    specialize: bool,
    filter: Filter,
}

impl Cx<'_> {
    fn error(&mut self, code: Code, msg: impl Into<String>, at: std::ops::Range<usize>, label: impl Into<String>) {
        let d = Diagnostic::error(code, msg).with_primary(self.desc.span(at), label);
        self.diags.push(d);
    }
}

fn build_object(cx: &mut Cx<'_>, o: &ObjectDesc, projectors: &[Mat4<f64>]) -> Option<Object> {
    let shape = match &o.shape {
        ShapeDesc::Sphere { center, radius } => Shape::Sphere { center: *center, radius: *radius },
        ShapeDesc::Plane { point, normal, uv_scale } => {
            // Scaled first, so that huge components do not overflow.
            let n = *normal;
            let n = (n / n.abs().max_element().max(f64::MIN_POSITIVE)).normalize_or(DVec3::Y);
            let u = if n.y.abs() > 0.9 {
                (DVec3::X - n * n.x).normalize_or(onb(n).0)
            } else {
                DVec3::Y.cross(n).normalize_or(onb(n).0)
            };
            let v = n.cross(u);
            Shape::Plane { point: *point, normal: n, u, v, scale: *uv_scale }
        }
        ShapeDesc::Quad { corner, edge_u, edge_v } => Shape::Mesh(Box::new(quad(*corner, *edge_u, *edge_v))),
        ShapeDesc::Box { min, max } => Shape::Mesh(Box::new(cuboid(min.min(*max), min.max(*max)))),
        ShapeDesc::Mesh { file, written, at, translate, scale } => {
            let crate::obj::ObjMesh { positions: pos, normals: nrm, uvs, triangles: idx } =
                match crate::obj::read_obj(file) {
                    Ok(m) => m,
                    Err(e) => {
                        cx.error(codes::BAD_MESH, format!("cannot load mesh `{written}`"), at.clone(), e);
                        return None;
                    }
                };
            let world: Vec<DVec3> = pos.iter().map(|p| *p * *scale + *translate).collect();
            Shape::Mesh(Box::new(Mesh::new(world, pos, nrm, uvs, idx)))
        }
    };
    let checked = &o.checked;
    let surface = match Surface::with_filter(o.tree(), cx.filter) {
        Ok(s) => Arc::new(s),
        Err(e) => {
            cx.error(
                Code("E9001"),
                format!("internal compiler error: {e}"),
                o.shader_at.clone(),
                "while preparing this surface",
            );
            return None;
        }
    };
    let st = surface.tree();
    let params = o.params.clone();
    let texture_paths = &o.textures;
    let unresolved = o.unresolved_textures.clone();
    let failed: Vec<usize> = unresolved.iter().map(|(k, _)| *k).collect();
    let used = shade_eval::interp::texture_usage(st);
    let mut group: Vec<Diagnostic> =
        unresolved.into_iter().filter(|(k, _)| used.get(*k).is_some_and(|u| u.0 || u.1)).map(|(_, d)| d).collect();
    let textures = match cx.textures.load_for(st, texture_paths) {
        Ok(t) if group.is_empty() => t,
        Ok(_) => {
            cx.other.push((group, checked.sources.clone()));
            return None;
        }
        Err(errors) => {
            group.extend(
                errors
                    .iter()
                    .filter(|e| {
                        !failed.contains(&e.slot.index())
                            && texture_paths[e.slot.index()].as_ref().is_none_or(|p| !p.as_os_str().is_empty())
                    })
                    .map(|e| match (&e.path, &e.error) {
                        (Some(p), Some(err)) => {
                            Diagnostic::error(codes::CANNOT_READ, format!("cannot load texture `{}`", p.display()))
                                .with_primary(e.span, err.to_string())
                        }
                        _ => Diagnostic::error(codes::MISSING_KEY, "texture has no file")
                            .with_primary(e.span, "sampled, but no file is given")
                            .with_help(format!(
                                "set it in the scene: `params.{} = \"file.png\"`",
                                st.textures[e.slot.index()].name
                            )),
                    }),
            );
            if !group.is_empty() {
                cx.other.push((group, checked.sources.clone()));
            }
            return None;
        }
    };
    let proj: Vec<Mat4<f64>> = o.projectors.iter().map(|k| projectors[*k]).collect();
    if !cx.specialize {
        return Some(Object { shape, shader: o.shader.clone(), surface, params, textures, projectors: proj });
    }
    // Fold the scene's parameter values into the tree (shade-opt).
    let spec = shade_opt::Specialization { fixed: params.iter().map(|c| Some(*c)).collect(), max_octaves: None };
    // Band-limiting runs on the checker's tree (it expands as it smooths):
    // specialize that one, not the expanded tree, or it would run twice.
    let source = if cx.filter == Filter::Bandlimit { o.tree() } else { st };
    let special = match shade_opt::specialize(source, &spec) {
        Ok((t, _)) => t,
        Err(diags) => {
            cx.other.push((diags, checked.sources.clone()));
            return None;
        }
    };
    let textures = special
        .textures
        .iter()
        .map(|t| {
            let k = st.textures.iter().position(|o| o.name == t.name && o.span == t.span).unwrap_or(0);
            textures.get(k).cloned().unwrap_or_default()
        })
        .collect();
    let proj = special
        .projectors
        .iter()
        .map(|name| {
            let k = st.projectors.iter().position(|o| o == name).unwrap_or(0);
            proj.get(k).copied().unwrap_or([[0.0; 4]; 4])
        })
        .collect();
    let params = special.params.iter().map(|p| p.default).collect();
    let surface = match Surface::with_filter(&special, cx.filter) {
        Ok(s) => Arc::new(s),
        Err(e) => {
            cx.error(
                Code("E9001"),
                format!("internal compiler error: {e}"),
                o.shader_at.clone(),
                "while specializing this surface",
            );
            return None;
        }
    };
    Some(Object { shape, shader: o.shader.clone(), surface, params, textures, projectors: proj })
}
