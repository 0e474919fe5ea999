//! Times the GPU renderer on one scene with its module's WGSL as made, and
//! with edited copies of it: for A/B experiments on the emitted code.
//!
//!     cargo run --release -p shade-gpu --example ab -- SCENE [--dump OUT.wgsl] [A.wgsl B.wgsl ...]
//!
//! `--dump` writes the module as made. Each module renders once to make its
//! pipeline, then all of them in turn, `SHADEC_BENCH_RUNS` rounds (default
//! 3; `SHADEC_BENCH_SIZE` and `SHADEC_BENCH_SPP` as for the gallery bench),
//! and the device time of each render is printed (wall time where the
//! adapter has no timestamp queries). An edited copy must keep the
//! module's bindings. `AB_SKIP_MADE=1` times only the files; `AB_PAUSE=1`
//! sleeps 20 s at the end, printing the process id, so that a debugger can
//! copy out llvmpipe's JIT code (docs/performance.md).

use std::process::ExitCode;

use shade_render::bench::Settings;
use shade_render::{RenderOptions, load_scene};

fn run(args: &[String]) -> Result<(), String> {
    let path = args.first().ok_or("usage: ab SCENE [--dump OUT.wgsl] [A.wgsl ...]")?;
    let settings = Settings::from_env((128, 128), 4, 3);
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let scene = load_scene(std::path::Path::new(path), &text, None).map_err(|e| e.render(false))?;
    let made = shade_gpu::scene_module(&scene).map_err(|e| e.to_string())?;
    let mut files = Vec::new();
    let mut k = 1;
    while k < args.len() {
        if args[k] == "--dump" {
            let out = args.get(k + 1).ok_or("--dump needs a file")?;
            std::fs::write(out, &made.wgsl).map_err(|e| format!("{out}: {e}"))?;
            k += 2;
        } else {
            files.push(args[k].clone());
            k += 1;
        }
    }
    let mut modules = Vec::new();
    if files.is_empty() || std::env::var_os("AB_SKIP_MADE").is_none() {
        modules.push(("as made".to_string(), made));
    }
    for f in files {
        let mut m = shade_gpu::scene_module(&scene).map_err(|e| e.to_string())?;
        m.wgsl = std::fs::read_to_string(&f).map_err(|e| format!("{f}: {e}"))?;
        modules.push((f, m));
    }
    let gpu = shade_gpu::Gpu::open().map_err(|e| e.to_string())?;
    let opts = RenderOptions { spp: settings.spp, size: Some(settings.size), ..Default::default() };
    for (name, m) in &modules {
        gpu.render_module(&scene, &opts, m).map_err(|e| format!("{name}: {e}"))?;
    }
    let mut times = vec![Vec::new(); modules.len()];
    for _ in 0..settings.runs {
        for (i, (name, m)) in modules.iter().enumerate() {
            let r = gpu.render_module(&scene, &opts, m).map_err(|e| format!("{name}: {e}"))?;
            times[i].push(1e3 * r.timing.device_seconds.unwrap_or(r.timing.wall_seconds));
        }
    }
    for ((name, _), t) in modules.iter().zip(&times) {
        let mut sorted = t.clone();
        sorted.sort_by(f64::total_cmp);
        let all: Vec<String> = t.iter().map(|x| format!("{x:.1}")).collect();
        let median = sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN);
        println!("{name}: median {median:.1} ms, all [{}]", all.join(", "));
    }
    if std::env::var_os("AB_PAUSE").is_some() {
        eprintln!("pid {}", std::process::id());
        std::thread::sleep(std::time::Duration::from_secs(20));
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
