//! The interpreter on every example surface, per shading point, against
//! hand-written Rust of three of them.
//!
//! Every surface of `examples/shaders/*.shade` is checked, its textures
//! loaded from their default paths, its projectors aimed at the origin from
//! (0, 0, 4), and lit by two point lights (see `native/mod.rs`). It is then
//! evaluated in f32 and in f64 over a grid of 1024 points on the unit
//! sphere (with the footprints of a 64-pixel render), in batches of 1, 64
//! and 1024 points: each iteration shades the next batch of the grid, so
//! every batch size covers the same points. Throughput is set to the batch
//! size, so criterion's `thrpt` is shading points per second and
//! `time / batch` is the time per point.
//!
//! `marble`, `checkerboard` and `bricks` also run as native Rust calling the
//! same kernels (`native/*`): group `marble/f32` has `interp/N` and
//! `native/N`. Before measuring, the bench asserts that native and
//! interpreter agree on the grid; otherwise the ratio would mean nothing.
//!
//! Group `crossover/NAME` runs the two evaluators (the point program and
//! the column interpreter) at batches of 1 to 32 points, to place
//! `POINT_BELOW`, below which `Surface::eval` takes the point program.
//!
//! Run: `cargo bench -p shade-eval --bench interp` (all, about 5 minutes);
//! `cargo bench -p shade-eval --bench interp -- marble/` for one surface.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use shade_eval::kernels::Real;
use shade_eval::kernels::vec::V3;
use shade_eval::textures::TextureCache;
use shade_eval::{Env, Workspace};

mod native;

use native::{Example, NativeFn};

/// Points in the grid; every batch size covers all of them.
const GRID: usize = 1024;
const BATCH_SIZES: [usize; 3] = [1, 64, 1024];

fn check_natives<R: Real>(examples: &[Example], cache: &mut TextureCache, precision: &str) {
    let points = native::grid::<R>(GRID);
    for (name, shade) in native::natives::<R>() {
        let ex = native::example(examples, name);
        let env: Env<R> = native::env(&ex.surface, cache);
        for n in BATCH_SIZES {
            let diff = native::max_difference(&ex.surface, &env, shade, &points, n);
            assert!(
                diff <= native::tolerance::<R>(),
                "{name} {precision} batch {n}: native and interpreter differ by {diff:e}"
            );
            if n == GRID {
                eprintln!("{name} {precision}: native agrees with the interpreter (max relative difference {diff:e})");
            }
        }
    }
}

fn bench_surface<R: Real>(c: &mut Criterion, ex: &Example, cache: &mut TextureCache, precision: &str) {
    let env: Env<R> = native::env(&ex.surface, cache);
    let points = native::grid::<R>(GRID);
    let natives = native::natives::<R>();
    let native: Option<NativeFn<R>> = natives.iter().find(|(n, _)| *n == ex.name()).map(|(_, f)| *f);
    let mut g = c.benchmark_group(format!("{}/{precision}", ex.name()));
    for n in BATCH_SIZES {
        let batches = native::batches(&points, n);
        g.throughput(Throughput::Elements(n as u64));
        let mut ws = Workspace::new();
        let mut k = 0;
        g.bench_function(BenchmarkId::new("interp", n), |b| {
            b.iter(|| {
                let batch = &batches[k];
                k = (k + 1) % batches.len();
                black_box(ex.surface.eval(&env, black_box(batch), &mut ws));
            })
        });
        if let Some(shade) = native {
            let mut out = vec![V3::splat(R::ZERO); n];
            let mut k = 0;
            g.bench_function(BenchmarkId::new("native", n), |b| {
                b.iter(|| {
                    let batch = &batches[k];
                    k = (k + 1) % batches.len();
                    shade(&env, black_box(batch), &mut out);
                    black_box(&out);
                })
            });
        }
    }
    g.finish();
}

fn benches(c: &mut Criterion) {
    let examples = native::examples();
    let mut cache = TextureCache::new();
    check_natives::<f32>(&examples, &mut cache, "f32");
    check_natives::<f64>(&examples, &mut cache, "f64");
    for ex in &examples {
        eprintln!("{} ({}.shade): {} nodes after expansion", ex.name(), ex.file, ex.surface.tree().nodes.len());
    }
    for ex in &examples {
        bench_surface::<f32>(c, ex, &mut cache, "f32");
        bench_surface::<f64>(c, ex, &mut cache, "f64");
    }
    for name in ["marble", "checkerboard", "bricks"] {
        bench_crossover::<f32>(c, native::example(&examples, name), &mut cache);
    }
}

/// The two evaluators at small batches, to place `POINT_BELOW`: group
/// `crossover/NAME` has `points/N` (the point program) and `columns/N`
/// (the column interpreter).
fn bench_crossover<R: Real>(c: &mut Criterion, ex: &Example, cache: &mut TextureCache) {
    let env: Env<R> = native::env(&ex.surface, cache);
    let points = native::grid::<R>(GRID);
    let mut g = c.benchmark_group(format!("crossover/{}", ex.name()));
    for n in [1, 2, 4, 8, 16, 32] {
        let batches = native::batches(&points, n);
        g.throughput(Throughput::Elements(n as u64));
        for (label, by_points) in [("points", true), ("columns", false)] {
            let mut ws = Workspace::new();
            let mut k = 0;
            g.bench_function(BenchmarkId::new(label, n), |b| {
                b.iter(|| {
                    let batch = &batches[k];
                    k = (k + 1) % batches.len();
                    let col = if by_points {
                        ex.surface.eval_points(&env, black_box(batch), &mut ws)
                    } else {
                        ex.surface.eval_columns(&env, black_box(batch), &mut ws)
                    };
                    black_box(col);
                })
            });
        }
    }
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500))
        .sample_size(20)
}

criterion_group! {
    name = interp;
    config = config();
    targets = benches
}
criterion_main!(interp);
