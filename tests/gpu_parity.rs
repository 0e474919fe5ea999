//! The GPU renderer (shade-gpu) against the CPU renderer on every gallery
//! scene, and `shadec render --gpu`.
//!
//! Each scene of examples/scenes/ is rendered at 64x48, 1 spp, on the CPU in
//! f32 and f64 and on the GPU. Silhouette pixels (where the two renders'
//! primary rays hit different objects, or only one hits) are counted apart;
//! on every other pixel the GPU must be within 1/255 (8-bit sRGB) of the
//! CPU's f32 render on at least 99.9% of them. The table printed with
//! `--nocapture` is the one in docs/accuracy.md.

use std::path::{Path, PathBuf};

use shade_gpu::parity::{Diff, compare, cpu_object_ids};
use shade_gpu::{Error, Gpu};
use shade_ir::Filter;
use shade_render::load::load_scene_filtered;
use shade_render::{RenderOptions, Scene, render};

use crate::common::root;

/// Image size of the comparison.
const SIZE: (u32, u32) = (64, 48);
/// Non-silhouette pixels of a scene that may be off by more than 1/255.
const MAX_OVER_SHARE: f64 = 0.001;
/// Silhouette pixels a scene may have (f32 against f64 geometry), as a share
/// of the image.
const MAX_SILHOUETTE_SHARE: f64 = 0.01;

/// The device, or None after a loud message (a failure when CI demands one).
fn gpu() -> Option<Gpu> {
    match Gpu::open() {
        Ok(g) => Some(g),
        Err(Error::NoAdapter(m)) => {
            if shade_job::gpu_required() {
                panic!("{} is set but there is no GPU adapter: {m}", shade_job::REQUIRE_GPU_VAR);
            }
            eprintln!(
                "SKIPPED: GPU parity tests need a wgpu adapter ({m}); install mesa-vulkan-drivers \
                 (and libvulkan1) for Mesa's CPU driver, or set {} to make this a failure",
                shade_job::REQUIRE_GPU_VAR
            );
            None
        }
        Err(e) => panic!("{e}"),
    }
}

fn scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("examples/scenes"))
        .expect("examples/scenes")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

fn load(path: &Path) -> Scene {
    load_filtered(path, Filter::Footprint)
}

fn load_filtered(path: &Path, filter: Filter) -> Scene {
    let text = std::fs::read_to_string(path).expect("scene");
    load_scene_filtered(path, &text, None, true, filter)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.render(false)))
}

fn pct(x: f64) -> String {
    format!("{:.2}%", 100.0 * x)
}

#[test]
fn gallery_scenes_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    // SHADEC_GPU_PARITY_ONLY=a,b restricts the run to those scenes (to debug one).
    let only: Option<Vec<String>> =
        std::env::var("SHADEC_GPU_PARITY_ONLY").ok().map(|s| s.split(',').map(str::to_string).collect());
    parity(&gpu, only, Filter::Footprint);
}

/// The band-limited surfaces (`--filter bandlimit`) of the aliasing-prone
/// scenes: the smoothing rules are shade-tree nodes, so the GPU runs what
/// the CPU runs, within the same thresholds.
#[test]
fn band_limited_scenes_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let names = ["brickwork_far", "checkerboard", "marble_far", "stripes", "turbulence", "wood_far"];
    parity(&gpu, Some(names.iter().map(|s| s.to_string()).collect()), Filter::Bandlimit);
}

fn parity(gpu: &Gpu, only: Option<Vec<String>>, filter: Filter) {
    let (w, h) = SIZE;
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for path in scenes() {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        if only.as_ref().is_some_and(|o| !o.contains(&name)) {
            continue;
        }
        let scene = load_filtered(&path, filter);
        let opts = RenderOptions { spp: 1, size: Some(SIZE), f64: false, time: 0.0, shadows: true, filter: true };
        let cpu32 = render(&scene, &opts, &|_| {});
        let cpu64 = render(&scene, &RenderOptions { f64: true, ..opts.clone() }, &|_| {});
        let ids = cpu_object_ids(&scene, w, h, 1);
        let g = gpu.render(&scene, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let d32 = compare(&g.image, &g.ids, &cpu32, &ids);
        let d64 = compare(&g.image, &g.ids, &cpu64, &ids);
        let c = compare(&cpu32, &ids, &cpu64, &ids);
        let sil_share = d32.silhouette as f64 / (w * h) as f64;
        let at = d32.worst.unwrap_or(0);
        if d32.over > 0 {
            println!(
                "{name}: largest difference at ({}, {}), object {}: GPU {:?}, CPU f32 {:?}, f64 {:?}",
                at as u32 % w,
                at as u32 / w,
                ids[at],
                g.image.pixels[at],
                cpu32.pixels[at],
                cpu64.pixels[at]
            );
        }
        if d32.over_share() > MAX_OVER_SHARE || sil_share > MAX_SILHOUETTE_SHARE {
            failures.push(format!(
                "{name}: {} of {} non-silhouette pixels off by > 1/255 (max {:.4} at ({}, {}), object {}: \
                 GPU {:?}, CPU {:?}), {} silhouette pixels",
                d32.over,
                d32.pixels,
                d32.max,
                at as u32 % w,
                at as u32 / w,
                ids[at],
                g.image.pixels[at],
                cpu32.pixels[at],
                d32.silhouette
            ));
        }
        rows.push((name, d32, d64, c));
    }
    println!(
        "GPU: {}; {}x{}, 1 spp, --filter {}; differences of 8-bit sRGB values",
        gpu.describe(),
        w,
        h,
        filter.name()
    );
    println!(
        "| scene | max diff | RMS | share > 1/255 | silhouette pixels (> 1/255) | GPU vs f64: share > 1/255 | f32 vs f64: share > 1/255 |"
    );
    println!("|---|---|---|---|---|---|---|");
    let share = |d: &Diff| pct(d.over_share());
    for (name, d32, d64, c) in &rows {
        println!(
            "| {name} | {:.4} | {:.5} | {} | {} ({}) | {} | {} |",
            d32.max,
            d32.rms,
            share(d32),
            d32.silhouette,
            d32.silhouette_over,
            share(d64),
            share(c)
        );
    }
    assert!(failures.is_empty(), "scenes over the thresholds:\n{}", failures.join("\n"));
}

/// Stratified samples (spp > 1) land where the CPU's land: the GPU's 64-bit
/// jitter hash matches render.rs, so the two agree as closely as at 1 spp.
#[test]
fn stratified_samples_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let scene = load(&root().join("examples/scenes/checkerboard.toml"));
    let opts = RenderOptions { spp: 4, size: Some((32, 24)), f64: false, time: 0.0, shadows: true, filter: true };
    let cpu = render(&scene, &opts, &|_| {});
    let ids = cpu_object_ids(&scene, 32, 24, 4);
    let g = gpu.render(&scene, &opts).expect("render");
    let d = compare(&g.image, &g.ids, &cpu, &ids);
    // A wrong jitter moves every sample: most pixels of a checkerboard would differ.
    assert!(d.over_share() <= 0.01, "{d:?}");
    assert!(d.silhouette <= 8, "{d:?}");
}

/// With filtering off (`RenderOptions::filter`, the report's
/// `supersample`) the GPU takes point samples as the CPU does: a filtered
/// checkerboard and a point-sampled one differ near the horizon, and each
/// GPU render matches the CPU render of the same setting.
#[test]
fn point_samples_match_the_cpu() {
    let Some(gpu) = gpu() else { return };
    let scene = load(&root().join("examples/scenes/checkerboard.toml"));
    let on = RenderOptions { spp: 1, size: Some((32, 24)), f64: false, time: 0.0, shadows: true, filter: true };
    let off = RenderOptions { filter: false, ..on.clone() };
    let ids = cpu_object_ids(&scene, 32, 24, 1);
    let (g_on, g_off) = (gpu.render(&scene, &on).expect("render"), gpu.render(&scene, &off).expect("render"));
    let d = compare(&g_off.image, &g_off.ids, &render(&scene, &off, &|_| {}), &ids);
    assert!(d.over_share() <= 0.01, "filter off: {d:?}");
    let d = compare(&g_on.image, &g_on.ids, &render(&scene, &on, &|_| {}), &ids);
    assert!(d.over_share() <= 0.01, "filter on: {d:?}");
    let differ = g_on.image.pixels.iter().zip(&g_off.image.pixels).filter(|(a, b)| a != b).count();
    assert!(differ > 16, "filter off changed only {differ} GPU pixels");
}

#[test]
fn render_gpu_writes_an_image() {
    if gpu().is_none() {
        return;
    }
    let out = std::env::temp_dir().join(format!("shadec-gpu-{}.png", std::process::id()));
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_shadec"))
        .arg("render")
        .arg(root().join("examples/scenes/mesh.toml"))
        .args(["--gpu", "--size", "32x24", "-q", "-o"])
        .arg(&out)
        .output()
        .expect("run shadec");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let img = image::open(&out).expect("png").to_rgb8();
    let _ = std::fs::remove_file(&out);
    assert_eq!(img.dimensions(), (32, 24));
    assert!(img.pixels().any(|p| p.0 != img.get_pixel(0, 0).0), "a flat image");
}

/// A render's timing: one pass per band of 64 rows, the pipeline made on
/// the first render of a module and reused by the next, the device time
/// (where the adapter writes timestamps) positive and no more than the
/// wall time it is part of; `--timing` prints it.
#[test]
fn gpu_renders_are_timed() {
    let Some(gpu) = gpu() else { return };
    let scene = load(&root().join("examples/scenes/marble.toml"));
    let opts = RenderOptions { spp: 1, size: Some((40, 130)), ..Default::default() };
    let module = shade_gpu::scene_module(&scene).expect("module");
    let first = gpu.render_module(&scene, &opts, &module).expect("render").timing;
    let again = gpu.render_module(&scene, &opts, &module).expect("render").timing;
    assert_eq!((first.passes, again.passes), (3, 3), "130 rows in bands of 64");
    assert!(first.pipeline_seconds > 0.0 && again.pipeline_seconds == 0.0, "{first:?} {again:?}");
    for t in [first, again] {
        assert!(t.wall_seconds > 0.0, "{t:?}");
        match t.device_seconds {
            Some(d) => assert!(d > 0.0 && d <= t.wall_seconds, "{t:?}"),
            None => assert!(!gpu.has_timestamps(), "{t:?}"),
        }
    }
    eprintln!("{} ({}): {first:?}", gpu.describe(), if gpu.has_timestamps() { "timestamps" } else { "no timestamps" });
    let out = std::env::temp_dir().join(format!("shadec-gpu-timing-{}.png", std::process::id()));
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_shadec"))
        .arg("render")
        .arg(root().join("examples/scenes/marble.toml"))
        .args(["--gpu", "--timing", "--size", "32x24", "-q", "-o"])
        .arg(&out)
        .output()
        .expect("run shadec");
    let _ = std::fs::remove_file(&out);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(err.contains("frame 0: ") && err.contains(" ms wall, ") && err.contains("making the pipeline"), "{err}");
}

/// Without an adapter (here: a backend this platform lacks) `--gpu` fails
/// with a message naming the package to install. Needs no GPU.
#[test]
fn render_gpu_without_adapter_is_a_clear_error() {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_shadec"))
        .arg("render")
        .arg(root().join("examples/scenes/default.toml"))
        .args(["--gpu", "--size", "8x8", "-q", "-o"])
        .arg(std::env::temp_dir().join("shadec-no-gpu.png"))
        .env("WGPU_BACKEND", if cfg!(target_os = "macos") { "dx12" } else { "metal" })
        .output()
        .expect("run shadec");
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(err.contains("no GPU adapter") && err.contains("mesa-vulkan-drivers"), "{err}");
}
