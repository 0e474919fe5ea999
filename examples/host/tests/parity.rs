//! The host app against `shadec render`'s CPU renderer on every gallery
//! scene: the scene's camera, lights, projectors, textures and objects
//! (spheres tessellated, planes as large squares, meshes as they are) drawn
//! by the app's wgpu pipeline with each surface's fragment entry point,
//! compared with the project's GPU parity metric (shade_gpu::parity: 8-bit
//! sRGB, silhouettes apart) and held to tests/gpu_parity.rs's bounds. The
//! CPU renders the same triangles.
//!
//! The bounds hold for the point-sampling module (`unfiltered`, built with
//! `Footprint::Zero`) against the CPU without filtering: there the two
//! paths shade the same points with the same inputs. With filtering the
//! footprints differ by design (a fragment's are the 2x2 quad's finite
//! differences of the interpolated position and uv, the CPU's are ray
//! differentials), so those differences are measured and printed, not
//! bounded. What differs in both: a fragment entry casts no shadow rays
//! (all lights visible), so the CPU renders without shadows.

use std::path::{Path, PathBuf};

use shade_gpu::parity::{Diff, compare, cpu_object_ids};
use shade_host::{Error, Renderer, unfiltered};
use shade_render::geometry::Shape;
use shade_render::load::load_scene_with;
use shade_render::{Image, RenderOptions, render};

const SIZE: (u32, u32) = (64, 48);
/// Non-silhouette pixels that may be off by more than 1/255 (tests/gpu_parity.rs's bound).
const MAX_OVER_SHARE: f64 = 0.001;
/// Silhouette pixels a scene may have, as a share of the image (tests/gpu_parity.rs's bound).
const MAX_SILHOUETTE_SHARE: f64 = 0.01;
/// Scenes made to alias (the band-limiting gallery): point sampled, their
/// far field is a pattern many times finer than a pixel, so the phase each
/// sample picks follows the last bits of its position, which a rasterizer's
/// interpolation and a ray-plane intersection round differently. Their
/// colours are printed, not bounded, as the filtered ones; their geometry
/// is bounded as every scene's.
const ALIASED_BY_DESIGN: &[&str] = &["brickwork_far", "stripes"];

fn renderers() -> Option<(Renderer, Renderer)> {
    match Renderer::new() {
        Ok(r) => Some((r, Renderer::with_source(unfiltered::SOURCE).expect("the point-sampling module"))),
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

fn root() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).to_path_buf()
}

fn scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .expect("examples/scenes")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// The two modules differ only in the fragment entries' footprint.
#[test]
fn the_point_sampling_module_has_the_same_interface() {
    assert_eq!(format!("{:?}", shade_host::shaders::SURFACES), format!("{:?}", unfiltered::SURFACES));
    assert_eq!(format!("{:?}", shade_host::shaders::BINDINGS), format!("{:?}", unfiltered::BINDINGS));
    assert_eq!(shade_host::shaders::PROJECTORS, unfiltered::PROJECTORS);
    assert_ne!(shade_host::shaders::SOURCE, unfiltered::SOURCE);
    assert!(unfiltered::SOURCE.contains("sh_fragment_input_unfiltered"));
    assert!(!shade_host::shaders::SOURCE.contains("sh_fragment_input_unfiltered"));
}

#[test]
fn gallery_scenes_through_the_host_match_the_cpu() {
    let Some((filtered, point)) = renderers() else { return };
    let (w, h) = SIZE;
    let mut failures = Vec::new();
    let mut rows: Vec<(String, Diff, Diff)> = Vec::new();
    let out = root().join("../target/host-parity");
    let _ = std::fs::create_dir_all(&out);
    for path in scenes() {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).expect("scene");
        // Not specialized: every object keeps its parameters as values.
        let mut scene =
            load_scene_with(&path, &text, None, false).unwrap_or_else(|e| panic!("{name}: {}", e.render(false)));
        // The CPU renders the triangles the app draws (spheres and planes
        // tessellated as shade_host::scene::triangles cuts them), so that
        // the two differ in shading only.
        for o in &mut scene.objects {
            if !matches!(o.shape, Shape::Mesh(_)) {
                o.shape = Shape::Mesh(Box::new(shade_host::scene::triangles(&o.shape)));
            }
        }
        let frame = shade_host::scene::frame(&scene, 0.0).unwrap_or_else(|e| panic!("{name}: {e}"));
        let ids = cpu_object_ids(&scene, w, h, 1);
        let mut diffs = Vec::new();
        for (filter, r) in [(false, &point), (true, &filtered)] {
            let opts = RenderOptions { spp: 1, size: Some(SIZE), f64: false, time: 0.0, shadows: false, filter };
            let cpu = render(&scene, &opts, &|_| {});
            let host = r.render(&frame, w, h).unwrap_or_else(|e| panic!("{name}: {e}"));
            let image = Image { width: w, height: h, pixels: host.pixels.iter().map(|p| [p[0], p[1], p[2]]).collect() };
            let d = compare(&image, &host.ids, &cpu, &ids);
            // Both pictures, for a look when the numbers are off.
            let tag = if filter { "filtered" } else { "point" };
            let _ = shade_host::to_png(&host).save(out.join(format!("{name}-{tag}-host.png")));
            let _ = cpu.to_srgb8().save(out.join(format!("{name}-{tag}-cpu.png")));
            let sil = d.silhouette as f64 / (w * h) as f64;
            // Geometry (camera, meshes, tessellation) is held to the bound in
            // both; colours only where the two shade the same footprints.
            let bounded = !filter && !ALIASED_BY_DESIGN.contains(&name.as_str());
            if (bounded && d.over_share() > MAX_OVER_SHARE) || sil > MAX_SILHOUETTE_SHARE {
                let at = d.worst.unwrap_or(0);
                failures.push(format!(
                    "{name} ({tag}): {} of {} pixels off by > 1/255 (max {:.4} at ({}, {}), object {}: host {:?}, \
                     CPU {:?}), {} silhouette pixels",
                    d.over,
                    d.pixels,
                    d.max,
                    at as u32 % w,
                    at as u32 / w,
                    ids[at],
                    host.pixels[at],
                    cpu.pixels[at],
                    d.silhouette
                ));
            }
            diffs.push(d);
        }
        let filtered = diffs.pop().unwrap();
        rows.push((name, diffs.pop().unwrap(), filtered));
    }
    println!("host: {}; {w}x{h}, 1 spp, no shadows; differences of 8-bit sRGB values", filtered.describe());
    println!(
        "| scene | point sampled: max diff | share > 1/255 | filtered: max diff | share > 1/255 | silhouette pixels |"
    );
    println!("|---|---|---|---|---|---|");
    for (name, p, f) in &rows {
        println!(
            "| {name} | {:.4} | {:.2}% | {:.4} | {:.2}% | {} |",
            p.max,
            100.0 * p.over_share(),
            f.max,
            100.0 * f.over_share(),
            p.silhouette
        );
    }
    assert!(failures.is_empty(), "scenes over the thresholds:\n{}", failures.join("\n"));
}
