//! What specialization saves on the gallery scenes: the nodes of every
//! object's (expanded) tree with the scene's parameters as uniforms and
//! folded in, and the renderer's time both ways (96x64, 1 spp, 1 thread,
//! so that shading dominates). `cargo bench -p shade-render --bench specialize`.

use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use shade_render::load::load_scene_with;
use shade_render::{RenderOptions, Scene, render};

fn scenes() -> Vec<PathBuf> {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/scenes"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("examples/scenes")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn load(path: &Path, specialize: bool) -> Scene {
    let text = std::fs::read_to_string(path).expect("scene");
    load_scene_with(path, &text, None, specialize).unwrap_or_else(|e| panic!("{}", e.render(false)))
}

fn nodes(scene: &Scene) -> usize {
    scene.objects.iter().map(|o| o.surface.tree().nodes.len()).sum()
}

fn bench(c: &mut Criterion) {
    let opts = RenderOptions { size: Some((96, 64)), ..RenderOptions::default() };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let mut g = c.benchmark_group("specialize");
    g.sample_size(10)
        .measurement_time(std::time::Duration::from_secs(2))
        .warm_up_time(std::time::Duration::from_millis(300));
    eprintln!("{:<16} {:>12} {:>12}", "scene", "nodes plain", "specialized");
    for path in scenes() {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let plain = load(&path, false);
        let special = load(&path, true);
        eprintln!("{name:<16} {:>12} {:>12}", nodes(&plain), nodes(&special));
        g.bench_function(format!("{name}/plain"), |b| b.iter(|| pool.install(|| render(&plain, &opts, &|_| {}))));
        g.bench_function(format!("{name}/specialized"), |b| {
            b.iter(|| pool.install(|| render(&special, &opts, &|_| {})))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
