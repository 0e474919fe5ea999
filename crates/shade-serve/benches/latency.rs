//! Edit-to-pixels latency of `shadec serve` in headless Chromium, and the
//! page's frame rate.
//!
//! For every gallery scene (a copy of examples/ in a scratch directory),
//! the preview server and the page are started; then, `EDITS` times, a
//! comment is appended to the scene's first `.shade` file and the time
//! from that write to the page's first frame of the new build is taken
//! (the page is polled over the DevTools protocol, every 2 ms). The p50,
//! p95 and max are printed as a Markdown table. Then the default scene is
//! shown at 256x256 and the samples the page accumulates per second (one
//! frame casts one sample of every pixel) are counted over 5 s.
//!
//!     cargo bench -p shade-serve --bench latency
//!
//! Environment: SHADE_SERVE_BENCH_EDITS (default 50), SHADE_SERVE_BENCH_SCENES
//! (comma-separated scene names; default all), SHADE_SERVE_BENCH_SIZE
//! (default 128x96), SHADEC_CHROMIUM (the browser).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::Value;
use shade_browser::{LaunchOptions, Page};
use shade_serve::{Options, Server, Source};

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for e in std::fs::read_dir(from).expect("read dir") {
        let e = e.expect("entry");
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).expect("copy");
        }
    }
}

fn state(page: &mut Page) -> Value {
    let v = page
        .evaluate(
            "JSON.stringify({g: shadePreview.generation, s: shadePreview.samples, t: shadePreview.total, \
             e: shadePreview.gpuError, status: shadePreview.status})",
        )
        .expect("state");
    serde_json::from_str(v.as_str().expect("string")).expect("JSON")
}

fn wait(page: &mut Page, what: &str, mut f: impl FnMut(&Value) -> bool) -> Result<Value, String> {
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let s = state(page);
        if let Some(e) = s["e"].as_str() {
            return Err(e.lines().next().unwrap_or(e).to_string());
        }
        if f(&s) {
            return Ok(s);
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}: {s}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let k = ((sorted.len() as f64 - 1.0) * q).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}

fn start(source: Source, size: (u32, u32), spp: u32) -> (Server, Page) {
    let mut o = Options::new(source);
    o.size = Some(size);
    o.spp = spp;
    o.poll = Duration::from_millis(20);
    let server = Server::start(o, Arc::new(|_: &str| {})).expect("server");
    let page = Page::open(server.url(), &LaunchOptions { timeout: Duration::from_secs(300), ..Default::default() })
        .unwrap_or_else(|e| panic!("{e}"));
    (server, page)
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let edits: usize = std::env::var("SHADE_SERVE_BENCH_EDITS").ok().and_then(|s| s.parse().ok()).unwrap_or(50);
    let only: Option<Vec<String>> =
        std::env::var("SHADE_SERVE_BENCH_SCENES").ok().map(|s| s.split(',').map(str::to_string).collect());
    let size = std::env::var("SHADE_SERVE_BENCH_SIZE")
        .ok()
        .and_then(|s| {
            let (w, h) = s.split_once('x')?;
            Some((w.parse().ok()?, h.parse().ok()?))
        })
        .unwrap_or((128, 96));
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
    let dir = std::env::temp_dir().join(format!("shade-serve-bench-{}-{nanos}", std::process::id()));
    copy_dir(&examples, &dir);
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(dir.join("scenes"))
        .expect("scenes")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            only.as_ref().is_none_or(|o| o.contains(&name))
        })
        .collect();
    scenes.sort();
    println!("edit-to-pixels latency, {edits} edits a scene, {}x{}, 1 sample:\n", size.0, size.1);
    println!("| scene | p50 (ms) | p95 (ms) | max (ms) |\n|---|---:|---:|---:|");
    for scene in &scenes {
        let name = scene.file_stem().unwrap().to_string_lossy().into_owned();
        let (server, mut page) = start(Source::Scene(scene.clone()), size, 1);
        let s = match wait(&mut page, "the first image", |s| s["g"].as_u64() > Some(0) && s["s"] == s["t"]) {
            Ok(s) => s,
            Err(e) => {
                println!("| {name} | not shown: {e} | | |");
                continue;
            }
        };
        let shader = s["status"]["files"]
            .as_array()
            .and_then(|f| f.iter().filter_map(Value::as_str).find(|p| p.ends_with(".shade")).map(PathBuf::from))
            .expect("a .shade file");
        let mut times = Vec::with_capacity(edits);
        for k in 0..edits {
            let g = state(&mut page)["g"].as_u64().unwrap_or(0);
            let mut text = std::fs::read_to_string(&shader).expect("read");
            text.push_str(&format!("// edit {k}\n"));
            let t0 = Instant::now();
            std::fs::write(&shader, text).expect("write");
            wait(&mut page, "the edit's first frame", |s| s["g"].as_u64() > Some(g) && s["s"].as_u64() >= Some(1))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            times.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        println!(
            "| {name} | {:.0} | {:.0} | {:.0} |",
            quantile(&times, 0.5),
            quantile(&times, 0.95),
            times.last().copied().unwrap_or(0.0)
        );
        drop(page);
        server.shutdown();
    }
    // Frames per second at 256x256 on the default scene.
    if only.as_ref().is_none_or(|o| o.iter().any(|n| n == "default")) {
        let (server, mut page) = start(Source::Scene(dir.join("scenes/default.toml")), (256, 256), 65536);
        let s0 = wait(&mut page, "the first frames", |s| s["g"].as_u64() > Some(0) && s["s"].as_u64() >= Some(2))
            .unwrap_or_else(|e| panic!("default: {e}"));
        let t0 = Instant::now();
        std::thread::sleep(Duration::from_secs(5));
        let s1 = state(&mut page);
        let frames = s1["s"].as_u64().unwrap_or(0) - s0["s"].as_u64().unwrap_or(0);
        println!(
            "\ndefault scene at 256x256: {:.1} frames (samples of every pixel) a second",
            frames as f64 / t0.elapsed().as_secs_f64()
        );
        let adapter = page.evaluate("shadePreview.adapter").unwrap_or_default();
        println!("adapter: {adapter}");
        drop(page);
        server.shutdown();
    }
    let _ = std::fs::remove_dir_all(&dir);
}
