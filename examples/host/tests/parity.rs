//! The host app against `shadec render`'s CPU renderer on gallery scenes:
//! the scene's camera, lights and objects (spheres tessellated, planes as
//! large squares, meshes as they are) drawn by the app's wgpu pipeline with
//! each surface's fragment entry point, compared with the project's GPU
//! parity metric (shade_gpu::parity: 8-bit sRGB, silhouettes apart).
//!
//! What differs by design: a fragment entry casts no shadow rays (all
//! lights visible), so the CPU renders without shadows; its footprints are
//! the 2x2 quad's derivatives of the interpolated position and uv, where
//! the CPU uses ray differentials; spheres are triangles here. Scenes whose
//! surfaces read textures are not drawn (this app binds none).

use std::path::{Path, PathBuf};

use shade_gpu::parity::{compare, cpu_object_ids};
use shade_host::{Camera, Error, Frame, Mesh, Object, Renderer, shaders};
use shade_render::geometry::Shape;
use shade_render::load::load_scene_with;
use shade_render::{Image, RenderOptions, render};

const SIZE: (u32, u32) = (64, 48);
/// Non-silhouette pixels that may be off by more than 1/255 (tests/gpu_parity.rs's bound).
const MAX_OVER_SHARE: f64 = 0.001;
/// Silhouette pixels a scene may have, as a share of the image (tests/gpu_parity.rs's bound).
const MAX_SILHOUETTE_SHARE: f64 = 0.01;
/// The gallery scenes whose surfaces read no texture, and whether their
/// colours are held to `MAX_OVER_SHARE`: corona's surface does not depend
/// on the footprint, so the two paths must agree as the GPU renderer does;
/// the others filter (checker, fbm, turbulence) with footprints that differ
/// by design (quad derivatives against ray differentials), and their
/// differences are measured and printed, not bounded. Every scene's
/// geometry (camera, meshes, tessellation) is held to `MAX_SILHOUETTE_SHARE`.
const SCENES: [(&str, bool); 4] = [("checkerboard", false), ("marble", false), ("corona", true), ("wood", false)];

fn renderer() -> Option<Renderer> {
    match Renderer::new() {
        Ok(r) => Some(r),
        Err(Error::NoAdapter(m)) => {
            if shade_job::gpu_required() {
                panic!("{} is set but there is no GPU adapter: {m}", shade_job::REQUIRE_GPU_VAR);
            }
            eprintln!(
                "SKIPPED: the host parity test needs a wgpu adapter ({m}); install mesa-vulkan-drivers \
                 (and libvulkan1) for Mesa's CPU driver, or set {} to make this a failure",
                shade_job::REQUIRE_GPU_VAR
            );
            None
        }
        Err(e) => panic!("{e}"),
    }
}

fn frame_of(scene: &shade_render::Scene) -> Frame {
    let c = &scene.camera;
    let objects = scene
        .objects
        .iter()
        .map(|o| {
            let mesh = match &o.shape {
                Shape::Sphere { center, radius } => Mesh::sphere(*center, *radius, 256),
                Shape::Plane { point, normal, u, v, scale } => Mesh::plane(*point, *normal, *u, *v, *scale, 400.0),
                Shape::Mesh(m) => Mesh::from_mesh(m),
            };
            let tree = o.surface.tree();
            let meta = shaders::SURFACES.iter().find(|m| m.name == tree.name).expect("a compiled surface");
            // The object's values, in the order of the surface's parameters,
            // which is the order the compiler laid them out in.
            assert_eq!(meta.params.len(), o.params.len(), "{}", tree.name);
            let mut params = vec![0u8; meta.params_size as usize];
            for (m, value) in meta.params.iter().zip(&o.params) {
                shade_host::write_param(&mut params, m, &value.components().unwrap_or_default());
            }
            Object { mesh, surface: tree.name.clone(), params }
        })
        .collect();
    let f = |v: glam::DVec3| [v.x as f32, v.y as f32, v.z as f32];
    Frame {
        camera: Camera {
            position: c.position,
            forward: c.forward,
            right: c.right,
            up: c.up,
            tan_half_fov: c.tan_half_fov,
        },
        background: f(c.background),
        scene: shaders::Scene {
            ambient: f(scene.ambient),
            light_count: scene.lights.len() as u32,
            eye: f(c.position),
            time: 0.0,
            ..bytemuck::Zeroable::zeroed()
        },
        lights: scene
            .lights
            .iter()
            .map(|(p, i)| shaders::Light { position: f(*p), color: f(*i), ..bytemuck::Zeroable::zeroed() })
            .collect(),
        objects,
    }
}

#[test]
fn gallery_scenes_through_the_host_match_the_cpu() {
    let Some(r) = renderer() else { return };
    let root: PathBuf = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).to_path_buf();
    let (w, h) = SIZE;
    let mut failures = Vec::new();
    println!("host: {}; {w}x{h}, 1 spp, no shadows; differences of 8-bit sRGB values", r.describe());
    println!("| scene | max diff | RMS | share > 1/255 | silhouette pixels |");
    println!("|---|---|---|---|---|");
    for (name, colours_bounded) in SCENES {
        let path = root.join(format!("scenes/{name}.toml"));
        let text = std::fs::read_to_string(&path).expect("scene");
        // Not specialized: every object keeps its parameters as values.
        let scene =
            load_scene_with(&path, &text, None, false).unwrap_or_else(|e| panic!("{name}: {}", e.render(false)));
        let opts = RenderOptions { spp: 1, size: Some(SIZE), f64: false, time: 0.0, shadows: false, filter: true };
        let cpu = render(&scene, &opts, &|_| {});
        let ids = cpu_object_ids(&scene, w, h, 1);
        let host = r.render(&frame_of(&scene), w, h).unwrap_or_else(|e| panic!("{name}: {e}"));
        let image = Image { width: w, height: h, pixels: host.pixels.iter().map(|p| [p[0], p[1], p[2]]).collect() };
        let d = compare(&image, &host.ids, &cpu, &ids);
        // Both pictures, for a look when the numbers are off.
        let dir = root.join("../target/host-parity");
        if std::fs::create_dir_all(&dir).is_ok() {
            let _ = shade_host::to_png(&host).save(dir.join(format!("{name}-host.png")));
            let _ = cpu.to_srgb8().save(dir.join(format!("{name}-cpu.png")));
        }
        println!("| {name} | {:.4} | {:.5} | {:.2}% | {} |", d.max, d.rms, 100.0 * d.over_share(), d.silhouette);
        let sil = d.silhouette as f64 / (w * h) as f64;
        if (colours_bounded && d.over_share() > MAX_OVER_SHARE) || sil > MAX_SILHOUETTE_SHARE {
            let at = d.worst.unwrap_or(0);
            failures.push(format!(
                "{name}: {} of {} pixels off by > 1/255 (max {:.4} at ({}, {}): host {:?}, CPU {:?}), {} silhouette pixels",
                d.over, d.pixels, d.max, at as u32 % w, at as u32 / w, host.pixels[at], cpu.pixels[at], d.silhouette
            ));
        }
    }
    assert!(failures.is_empty(), "scenes over the thresholds:\n{}", failures.join("\n"));
}
