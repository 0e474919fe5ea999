//! The scene format read on its own: every example scene, values set by
//! type and by name, every problem of a file in one run, and the crate's
//! promise that reading a scene needs neither the interpreter nor the
//! renderer.

use std::collections::{BTreeSet, VecDeque};
use std::path::{Path, PathBuf};

use shade_ir::{Constant, Wrap};
use shade_scene::{ShapeDesc, codes, load, read};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn example(name: &str) -> shade_scene::SceneDesc {
    let path = workspace().join("examples/scenes").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    load(&path, &text, None).unwrap_or_else(|e| panic!("{name}: {}", e.render(false)))
}

fn param(o: &shade_scene::ObjectDesc, name: &str) -> Constant {
    let k = o.tree().params.iter().position(|p| p.name == name).unwrap_or_else(|| panic!("no parameter `{name}`"));
    o.params[k]
}

#[test]
fn every_example_scene_reads_with_a_value_per_parameter_and_a_file_per_slot() {
    let dir = workspace().join("examples/scenes");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 15, "{names:?}");
    for name in &names {
        let scene = example(name);
        assert!(!scene.objects.is_empty(), "{name}");
        for o in &scene.objects {
            let tree = o.tree();
            assert_eq!(o.params.len(), tree.params.len(), "{name}");
            assert_eq!(o.textures.len(), tree.textures.len(), "{name}");
            assert_eq!(o.projectors.len(), tree.projectors.len(), "{name}");
            for (c, p) in o.params.iter().zip(&tree.params) {
                assert_eq!(c.ty(), p.ty, "{name}: `{}`", p.name);
            }
            assert!(scene.files.contains(&std::fs::canonicalize(&o.shader).unwrap()), "{name}");
            if let ShapeDesc::Mesh { file, .. } = &o.shape {
                assert!(scene.files.contains(file), "{name}: the mesh is one of the scene's files");
            }
        }
    }
}

#[test]
fn values_are_set_by_type_and_choices_by_name() {
    let scene = example("planar.toml");
    let [sphere, cube] = &scene.objects[..] else { panic!("two objects") };
    // The box sets `tiling = "mirror"`; the sphere keeps the declared default.
    assert_eq!(param(cube, "tiling"), Constant::Wrap(Wrap::Mirror));
    assert_eq!(param(sphere, "tiling"), sphere.tree().params.iter().find(|p| p.name == "tiling").unwrap().default);
    assert!(matches!(cube.shape, ShapeDesc::Box { .. }));
    assert!(matches!(sphere.shape, ShapeDesc::Sphere { radius, .. } if radius == 1.0));
}

/// A scratch folder of its own, removed afterwards.
struct Scratch(PathBuf);

impl Scratch {
    fn new(tag: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("shade-scene-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

const SHADER: &str = "surface plastic(color base = color(0.8, 0.2, 0.1), float roughness = 0.3 [[ min = 0, max = 1 ]]) {\n    return phong(kd: base, q: 1.0 + 100.0 * roughness);\n}\n";

#[test]
fn numbers_vectors_and_nested_tables_become_constants() {
    let dir = Scratch::new("values");
    dir.write("plastic.shade", SHADER);
    let path = dir.write(
        "scene.toml",
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\n\n[[object]]\nshape = \"plane\"\nnormal = [0, 0, 2]\nshader = \"plastic.shade\"\nparams = { base = 0.5, roughness = 1 }\n",
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let scene = load(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
    let o = &scene.objects[0];
    // One number for all components; an integer where a float is declared.
    assert_eq!(param(o, "base"), Constant::from_components(shade_ir::Type::Color, &[0.5; 4]));
    assert_eq!(param(o, "roughness"), Constant::Float(1.0));
    // The normal is kept as written; the renderer builds the plane's frame.
    assert!(matches!(o.shape, ShapeDesc::Plane { normal, .. } if normal == glam::DVec3::new(0.0, 0.0, 2.0)));
    assert_eq!((scene.camera.width, scene.camera.height), (256, 256), "the default resolution");
}

#[test]
fn every_problem_of_a_scene_is_reported_in_one_run() {
    let dir = Scratch::new("problems");
    // The mesh exists, beside the scene's folder: outside its asset root.
    dir.write("outside.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    std::fs::create_dir_all(dir.0.join("scene")).unwrap();
    dir.write("scene/plastic.shade", SHADER);
    let path = dir.write(
        "scene/scene.toml",
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov = 200\n\n\
         [[object]]\nshape = \"sphere\"\nshader = \"plastic.shade\"\nparams = { rougness = 0.5, base = true }\n\n\
         [[object]]\nshape = \"mesh\"\nfile = \"../outside.obj\"\nshader = \"plastic.shade\"\n\n\
         [[object]]\nshape = \"sphere\"\nradius = 2\nshader = \"plastic.shade\"\nparams = { roughness = 7 }\n",
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let scene = read(&path, &text, None).unwrap_or_else(|e| panic!("the file reads as a scene: {}", e.render(false)));
    let got: Vec<&str> = scene.errors.iter().map(|d| d.code.0).collect();
    assert_eq!(
        got.iter().copied().collect::<BTreeSet<_>>(),
        [codes::BAD_VALUE.0, codes::UNKNOWN_PARAMETER.0, codes::PARAMETER_TYPE.0, codes::PATH_OUTSIDE_ROOT.0]
            .into_iter()
            .collect::<BTreeSet<_>>(),
        "{}",
        scene.error().unwrap().render(false)
    );
    let text = scene.error().unwrap().render(false);
    assert!(text.contains("did you mean `roughness`?"), "{text}");
    // The third object reads, with a warning: 7 is outside [0, 1].
    assert_eq!(scene.objects.len(), 2, "the first and the third");
    assert_eq!(scene.warnings.len(), 1);
    assert!(load(&path, &std::fs::read_to_string(&path).unwrap(), None).is_err());
}

/// The path dependencies of a workspace crate, read from its manifest.
fn path_deps(manifest: &Path) -> Vec<(String, PathBuf)> {
    let text = std::fs::read_to_string(manifest).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let root: toml::Table = std::fs::read_to_string(workspace().join("Cargo.toml")).unwrap().parse().unwrap();
    let shared = &root["workspace"]["dependencies"];
    let mut out = Vec::new();
    if let Some(deps) = doc.get("dependencies").and_then(|d| d.as_table()) {
        for (name, spec) in deps {
            let path = match spec.get("path").and_then(|p| p.as_str()) {
                Some(p) => Some(manifest.parent().unwrap().join(p)),
                None if spec.get("workspace").is_some() => {
                    shared.get(name).and_then(|s| s.get("path")).and_then(|p| p.as_str()).map(|p| workspace().join(p))
                }
                None => None,
            };
            out.push((name.clone(), path.unwrap_or_default()));
        }
    }
    out
}

#[test]
fn reading_a_scene_links_neither_the_interpreter_nor_the_renderer() {
    let mut seen = BTreeSet::new();
    let mut queue = VecDeque::from([("shade-scene".to_string(), PathBuf::from(env!("CARGO_MANIFEST_DIR")))]);
    while let Some((name, dir)) = queue.pop_front() {
        if !seen.insert(name.clone()) || dir.as_os_str().is_empty() {
            continue;
        }
        for dep in path_deps(&dir.join("Cargo.toml")) {
            queue.push_back(dep);
        }
    }
    for heavy in ["shade-eval", "shade-render", "image", "tobj", "rayon", "naga"] {
        assert!(!seen.contains(heavy), "shade-scene depends on {heavy}: {seen:?}");
    }
    assert!(seen.contains("shade-check"), "{seen:?}");
}
