//! Rays per second of the reference renderer: constant shading against full
//! shading on the default scene, 1 against 2 threads, and a 100,000-triangle
//! mesh. `cargo bench -p shade-render --bench render`.

use std::path::Path;
use std::sync::Arc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DVec2, DVec3};
use shade_render::geometry::{Mesh, Shape};
use shade_render::load::Object;
use shade_render::{RenderOptions, Scene, load_scene, render};

fn workspace() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn scene(path: &str) -> Scene {
    let p = workspace().join(path);
    let text = std::fs::read_to_string(&p).expect("scene");
    load_scene(&p, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)))
}

/// The same scene with every object wearing a constant emission.
fn constant(mut s: Scene) -> Scene {
    let checked = shade_check::check_source(
        "constant.shade",
        Path::new("constant.shade"),
        "surface flat() { return emission(color(0.5)); }".into(),
        &mut shade_check::FsLoader,
    );
    let surface = Arc::new(shade_eval::Surface::new(&checked.program.surfaces[0]).expect("verifies"));
    for o in &mut s.objects {
        o.surface = surface.clone();
        o.params.clear();
        o.textures.clear();
        o.projectors.clear();
    }
    s
}

/// A UV sphere of about `n` triangles.
fn sphere_mesh(n: usize) -> Mesh {
    let rings = ((n / 2) as f64).sqrt() as usize;
    let segs = rings;
    let mut p = Vec::new();
    let mut uv = Vec::new();
    for j in 0..=rings {
        for i in 0..=segs {
            let (u, v) = (i as f64 / segs as f64, j as f64 / rings as f64);
            let (th, ph) = (std::f64::consts::PI * v, std::f64::consts::TAU * u);
            p.push(DVec3::new(th.sin() * ph.sin(), th.cos(), th.sin() * ph.cos()));
            uv.push(DVec2::new(u, 1.0 - v));
        }
    }
    let mut idx = Vec::new();
    for j in 0..rings as u32 {
        for i in 0..segs as u32 {
            let a = j * (segs as u32 + 1) + i;
            let b = a + segs as u32 + 1;
            idx.push([a, b, a + 1]);
            idx.push([a + 1, b, b + 1]);
        }
    }
    Mesh::new(p.clone(), p.clone(), p, uv, idx)
}

fn bench(c: &mut Criterion) {
    let full = scene("examples/scenes/default.toml");
    let flat = constant(scene("examples/scenes/default.toml"));
    let (w, h) = (128u32, 96u32);
    let opts = RenderOptions { size: Some((w, h)), ..RenderOptions::default() };
    let mut g = c.benchmark_group("render");
    g.sample_size(10)
        .measurement_time(std::time::Duration::from_secs(3))
        .warm_up_time(std::time::Duration::from_millis(500));
    g.throughput(Throughput::Elements((w * h) as u64));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        g.bench_function(format!("default scene, full shading, {threads} thread(s)"), |b| {
            b.iter(|| pool.install(|| render(&full, &opts, &|_| {})))
        });
        g.bench_function(format!("default scene, constant shading, {threads} thread(s)"), |b| {
            b.iter(|| pool.install(|| render(&flat, &opts, &|_| {})))
        });
    }
    // A 100,000-triangle mesh filling the frame, 512x512, constant shading.
    let mut big = constant(scene("examples/scenes/default.toml"));
    let template = big.objects.remove(0);
    let mesh = sphere_mesh(100_000);
    eprintln!("mesh: {} triangles", mesh.triangle_count());
    big.objects = vec![Object { shape: Shape::Mesh(Box::new(mesh)), ..template }];
    big.camera.position = DVec3::new(0.0, 0.0, 3.2);
    big.camera.forward = DVec3::NEG_Z;
    big.camera.right = DVec3::X;
    big.camera.up = DVec3::Y;
    let opts = RenderOptions { size: Some((512, 512)), shadows: false, ..RenderOptions::default() };
    g.throughput(Throughput::Elements(512 * 512));
    g.bench_function("100k-triangle mesh, 512x512, 2 threads", |b| b.iter(|| render(&big, &opts, &|_| {})));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
