//! Times the GPU renderer on one scene with its module's WGSL as made, or
//! replaced by a file: for A/B experiments on the emitted code.
//!
//!     cargo run --release -p shade-gpu --example ab -- SCENE [--dump OUT.wgsl] [A.wgsl B.wgsl ...]
//!
//! With files, each is timed in turn, alternating, `SHADEC_BENCH_RUNS`
//! rounds (default 3); the device time of each render is printed.

use shade_render::bench::Settings;
use shade_render::{RenderOptions, load_scene};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: ab SCENE [--dump OUT.wgsl] [A.wgsl ...]");
        std::process::exit(2);
    };
    let settings = Settings::from_env((128, 128), 4, 3);
    let text = std::fs::read_to_string(path).expect("scene");
    let scene = load_scene(std::path::Path::new(path), &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
    let module = shade_gpu::scene_module(&scene).expect("module");
    let mut files = Vec::new();
    let mut k = 1;
    while k < args.len() {
        if args[k] == "--dump" {
            std::fs::write(&args[k + 1], &module.wgsl).expect("dump");
            k += 2;
        } else {
            files.push(args[k].clone());
            k += 1;
        }
    }
    let mut modules = vec![("as made".to_string(), module)];
    if !files.is_empty() && std::env::var_os("AB_SKIP_MADE").is_some() {
        modules.clear();
    }
    for f in files {
        let mut m = shade_gpu::scene_module(&scene).expect("module");
        m.wgsl = std::fs::read_to_string(&f).expect("wgsl");
        modules.push((f, m));
    }
    let gpu = shade_gpu::Gpu::open().expect("adapter");
    let opts = RenderOptions { spp: settings.spp, size: Some(settings.size), ..Default::default() };
    let mut times = vec![Vec::new(); modules.len()];
    for (_, m) in &modules {
        gpu.render_module(&scene, &opts, m).expect("render");
    }
    for _ in 0..settings.runs {
        for (i, (_, m)) in modules.iter().enumerate() {
            let r = gpu.render_module(&scene, &opts, m).expect("render");
            times[i].push(1e3 * r.timing.device_seconds.unwrap_or(r.timing.wall_seconds));
        }
    }
    for ((name, _), t) in modules.iter().zip(&times) {
        let mut s = t.clone();
        s.sort_by(f64::total_cmp);
        println!(
            "{name}: median {:.1} ms, all {:?}",
            s[s.len() / 2],
            t.iter().map(|x| (x * 10.0).round() / 10.0).collect::<Vec<_>>()
        );
    }
    if std::env::var_os("AB_PAUSE").is_some() {
        eprintln!("pid {}", std::process::id());
        std::thread::sleep(std::time::Duration::from_secs(20));
    }
}
