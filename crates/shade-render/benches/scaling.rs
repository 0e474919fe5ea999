//! How the renderer scales from one core to two: every gallery scene
//! rendered by a rayon pool of 1 thread and of 2, alternately, `RUNS`
//! times each, on a machine with nothing else running:
//!
//!     taskset -c 0,1 cargo bench -p shade-render --bench scaling
//!
//! Settings: `SHADEC_BENCH_SIZE` (default 256x256), `SHADEC_BENCH_SPP`
//! (default 4), `SHADEC_BENCH_RUNS` (default 5). Prints, per scene, the
//! median time at each thread count with the spread (slowest over fastest
//! run) and the speed-up, and the load average before and after, as a
//! Markdown table (docs/performance.md keeps this machine's).

use std::time::Instant;

use shade_render::bench::{Settings, gallery_scenes, load_average};
use shade_render::{RenderOptions, load_scene, render};

fn main() {
    let settings = Settings::from_env((256, 256), 4, 5);
    let ((w, h), spp, runs) = (settings.size, settings.spp, settings.runs);
    let pools: Vec<rayon::ThreadPool> =
        [1, 2].iter().map(|n| rayon::ThreadPoolBuilder::new().num_threads(*n).build().expect("pool")).collect();
    let paths = gallery_scenes();
    println!(
        "{w}x{h}, {spp} spp, {runs} runs per thread count, alternating; {} cores available; load before: {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        load_average()
    );
    println!();
    println!("| scene | 1 thread (s) | spread | 2 threads (s) | spread | speed-up |");
    println!("|---|---:|---:|---:|---:|---:|");
    let mut speedups = Vec::new();
    for path in paths {
        let text = std::fs::read_to_string(&path).expect("scene");
        let scene = load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
        let opts = RenderOptions { spp, size: Some((w, h)), ..Default::default() };
        let mut times = [Vec::new(), Vec::new()];
        // One warm-up render, then alternate so that drift hits both.
        pools[1].install(|| std::hint::black_box(render(&scene, &opts, &|_| {})));
        for _ in 0..runs {
            for (k, pool) in pools.iter().enumerate() {
                let t = Instant::now();
                pool.install(|| std::hint::black_box(render(&scene, &opts, &|_| {})));
                times[k].push(t.elapsed().as_secs_f64());
            }
        }
        let stats = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            (v[v.len() / 2], v[v.len() - 1] / v[0])
        };
        let (one, s1) = stats(&mut times[0]);
        let (two, s2) = stats(&mut times[1]);
        speedups.push(one / two);
        let name = path.file_stem().unwrap_or_default().to_string_lossy();
        println!("| {name} | {one:.3} | {s1:.2} | {two:.3} | {s2:.2} | {:.2}x |", one / two);
    }
    speedups.sort_by(f64::total_cmp);
    if let (Some(lo), Some(hi)) = (speedups.first(), speedups.last()) {
        println!();
        println!(
            "speed-up from {lo:.2}x to {hi:.2}x, median {:.2}x; load after: {}",
            speedups[speedups.len() / 2],
            load_average()
        );
    }
}
