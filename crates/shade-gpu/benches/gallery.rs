//! The GPU renderer against the CPU renderer on every gallery scene, at
//! equal settings, in one process: one command for anyone with a GPU.
//!
//!     cargo bench -p shade-gpu --bench gallery
//!
//! Settings: `SHADEC_BENCH_SIZE` (default 128x128), `SHADEC_BENCH_SPP`
//! (default 4), `SHADEC_BENCH_RUNS` (default 3; the median is reported).
//! Each scene is loaded as `shadec render` loads it (specialized); the GPU
//! renders it once first to make its pipeline, then `RUNS` times. The
//! device time comes from timestamp queries where the adapter has them.
//! Prints a Markdown table (docs/performance.md keeps this machine's).

use std::time::Instant;

use shade_render::bench::{Settings, gallery_scenes, load_average};
use shade_render::{RenderOptions, load_scene, render};

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() {
    let settings = Settings::from_env((128, 128), 4, 3);
    let ((w, h), spp, runs) = (settings.size, settings.spp, settings.runs);
    let gpu = match shade_gpu::Gpu::open() {
        Ok(g) => g,
        Err(e) => {
            eprintln!("SKIPPED: no GPU adapter ({e})");
            return;
        }
    };
    let names = gallery_scenes();
    println!("adapter: {}; {w}x{h}, {spp} spp, median of {runs} runs", gpu.describe());
    println!("load average: {}", load_average());
    println!();
    println!("| scene | CPU renderer (ms) | GPU wall (ms) | GPU device (ms) | GPU wall / CPU | pipeline (ms) |");
    println!("|---|---:|---:|---:|---:|---:|");
    for path in names {
        let text = std::fs::read_to_string(&path).expect("scene");
        let scene = match load_scene(&path, &text, None) {
            Ok(s) => s,
            Err(e) => panic!("{}: {}", path.display(), e.render(false)),
        };
        let opts = RenderOptions { spp, size: Some((w, h)), ..Default::default() };
        let cpu = median(
            (0..runs)
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(render(&scene, &opts, &|_| {}));
                    t.elapsed().as_secs_f64()
                })
                .collect(),
        );
        let module = shade_gpu::scene_module(&scene).expect("module");
        let first = gpu.render_module(&scene, &opts, &module).expect("GPU render");
        let timed: Vec<shade_gpu::Timing> =
            (0..runs).map(|_| gpu.render_module(&scene, &opts, &module).expect("GPU render").timing).collect();
        let wall = median(timed.iter().map(|t| t.wall_seconds).collect());
        let device = timed.iter().map(|t| t.device_seconds).collect::<Option<Vec<f64>>>().map(median);
        let name = path.file_stem().unwrap_or_default().to_string_lossy();
        println!(
            "| {name} | {:.1} | {:.1} | {} | {:.2} | {:.0} |",
            1e3 * cpu,
            1e3 * wall,
            device.map_or("-".into(), |d| format!("{:.1}", 1e3 * d)),
            wall / cpu,
            1e3 * first.timing.pipeline_seconds
        );
    }
}
