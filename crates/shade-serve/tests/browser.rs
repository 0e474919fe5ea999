//! The preview page in headless Chromium (WebGPU on SwiftShader where there
//! is no GPU): it renders the preview scene and agrees with the GPU
//! renderer (wgpu, `render --gpu`) within the GPU parity metric; an edit
//! changes the image; a syntax error shows the diagnostic at its line and
//! keeps the image; the fix restores rendering; a parameter control
//! changes the image without a rebuild; orbiting changes it and the
//! scene's view comes back; the server's CPU reference and its parity
//! numbers (GPU parity metric, FLIP); without WebGPU the page says so and
//! shows the server's render; no browser is left behind. A gallery scene
//! of fifteen objects (marble_far: more parameter blocks than a stage may
//! bind uniform buffers) renders and agrees with the GPU renderer, and the
//! CPU reference's progress goes up to 100%.
//!
//! Skips with a message where Chromium or its WebGPU is missing, unless
//! SHADEC_REQUIRE_GPU is set. SHADEC_SERVE_SCREENSHOTS=DIR writes the
//! page's screenshots (a good state and an error state) there.

mod common;

use std::time::Duration;

use common::*;
use serde_json::Value;
use shade_browser::{LaunchOptions, Page};
use shade_serve::Source;

const SIZE: (u32, u32) = (64, 48);
const SPP: u32 = 4;

fn open(url: &str) -> Option<Page> {
    let options = LaunchOptions { timeout: Duration::from_secs(90), ..Default::default() };
    match Page::open(url, &options) {
        Ok(p) => Some(p),
        Err(e) if e.is_missing() && !shade_job::gpu_required() => {
            eprintln!("SKIPPED (headless Chromium is not available): {e}");
            None
        }
        Err(e) => panic!("{e}"),
    }
}

/// The page's state (`window.shadePreview`), as JSON.
fn state(page: &mut Page) -> Value {
    let v = page
        .evaluate(
            "JSON.stringify({webgpu: shadePreview.webgpu, generation: shadePreview.generation, \
             samples: shadePreview.samples, total: shadePreview.total, pipelines: shadePreview.pipelines, \
             error: shadePreview.error, gpuError: shadePreview.gpuError, adapter: shadePreview.adapter, \
             status: shadePreview.status, log: shadePreview.log})",
        )
        .expect("state");
    serde_json::from_str(v.as_str().expect("a string")).expect("JSON")
}

/// Waits until the page renders generation `g` or later with every sample.
fn converged(page: &mut Page, at_least: u64) -> Value {
    let mut last = Value::Null;
    wait_until("the page has every sample", || {
        last = state(page);
        if let Some(e) = last["gpuError"].as_str() {
            panic!("the page reports a WebGPU error: {e}");
        }
        last["generation"].as_u64() >= Some(at_least)
            && last["total"].as_u64().is_some_and(|t| t > 0)
            && last["samples"] == last["total"]
    });
    last
}

/// The page's image: linear radiance and object ids.
fn image(page: &mut Page) -> (shade_render::Image, Vec<i32>) {
    let v = page.evaluate("shadePreview.readImage().then(JSON.stringify)").expect("readImage");
    let v: Value = serde_json::from_str(v.as_str().expect("string")).expect("JSON");
    let bytes = shade_browser::unbase64(v["data"].as_str().expect("data")).expect("base64");
    let f: Vec<f32> = bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    let (w, h) = (v["width"].as_u64().unwrap() as u32, v["height"].as_u64().unwrap() as u32);
    assert_eq!(f.len(), 4 * (w * h) as usize);
    let pixels = f.chunks_exact(4).map(|p| [p[0], p[1], p[2]]).collect();
    let ids = f.chunks_exact(4).map(|p| p[3] as i32).collect();
    (shade_render::Image { width: w, height: h, pixels }, ids)
}

fn mean_abs_diff(a: &shade_render::Image, b: &shade_render::Image) -> f64 {
    let s: f64 =
        a.pixels.iter().zip(&b.pixels).map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs() as f64).sum::<f64>()).sum();
    s / (3 * a.pixels.len()) as f64
}

fn screenshot(page: &mut Page, name: &str) {
    if let Some(dir) = std::env::var_os("SHADEC_SERVE_SCREENSHOTS") {
        let png = page.screenshot_png().expect("screenshot");
        std::fs::write(std::path::Path::new(&dir).join(name), png).expect("write screenshot");
    }
}

/// The GPU renderer's (wgpu) image of the same scene and view, or `None`
/// without an adapter.
fn wgpu_render(dir: &Scratch) -> Option<shade_gpu::Rendered> {
    let gpu = match shade_gpu::Gpu::open() {
        Ok(g) => g,
        Err(shade_gpu::Error::NoAdapter(m)) if !shade_job::gpu_required() => {
            eprintln!("SKIPPED (the comparison with wgpu needs an adapter): {m}");
            return None;
        }
        Err(e) => panic!("{e}"),
    };
    let text = shade_serve::preview_scene_text("plastic.shade", &["plastic".to_string()]);
    let scene = shade_render::load::load_scene_with(&dir.path("plastic.preview.toml"), &text, Some(&dir.0), false)
        .unwrap_or_else(|e| panic!("{}", e.render(false)));
    let opts =
        shade_render::RenderOptions { spp: SPP, size: Some(SIZE), f64: false, time: 0.0, shadows: true, filter: true };
    Some(gpu.render(&scene, &opts).expect("wgpu render"))
}

#[test]
fn live_preview_in_headless_chromium() {
    let dir = Scratch::new("browser");
    let f = dir.path("plastic.shade");
    write(&f, &shader("0.8, 0.3, 0.2"));
    let (server, _log) = start(Source::Shader(f.clone()), SIZE, SPP);
    let Some(mut page) = open(server.url()) else { return };
    let pid = page.process_id();
    page.set_viewport(1000, 620).expect("viewport");

    // It renders, and agrees with the GPU renderer.
    let s = converged(&mut page, 1);
    if s["webgpu"] != true {
        if shade_job::gpu_required() {
            panic!("the page has no WebGPU: {s}");
        }
        eprintln!("SKIPPED (the page has no WebGPU here): {s}");
        return;
    }
    eprintln!("page adapter: {}", s["adapter"]);
    assert_eq!(s["total"], SPP);
    let (first, first_ids) = image(&mut page);
    assert_eq!((first.width, first.height), SIZE);
    assert!(first_ids.iter().any(|&i| i == 0) && first_ids.iter().any(|&i| i == 1), "sphere and plane are seen");
    if let Some(r) = wgpu_render(&dir) {
        let d = shade_gpu::parity::compare(&first, &first_ids, &r.image, &r.ids);
        eprintln!("page against wgpu: {d:?}");
        assert!(d.over_share() <= 0.001, "{:.3}% of pixels off by more than 1/255: {d:?}", 100.0 * d.over_share());
        assert!(d.silhouette as f64 <= 0.01 * first.pixels.len() as f64, "{d:?}");
    }
    screenshot(&mut page, "serve-good.png");

    // An edit changes the image.
    let g1 = s["generation"].as_u64().unwrap();
    write(&f, &shader("0.2, 0.8, 0.3"));
    let s = converged(&mut page, g1 + 1);
    let (green, _) = image(&mut page);
    assert!(mean_abs_diff(&first, &green) > 0.01, "the edit changes the image");
    let pipelines = s["pipelines"].as_u64().unwrap();

    // A syntax error: the diagnostic with its line; the image is kept.
    write(&f, BROKEN);
    let mut last = Value::Null;
    wait_until("the page shows the error", || {
        last = state(&mut page);
        last["error"].is_string()
    });
    let text = last["error"].as_str().unwrap();
    assert!(text.contains("plastic.shade:6:"), "{text}");
    assert!(!text.contains(&*dir.0.to_string_lossy()), "paths are relative to the asset root: {text}");
    let shown = page.evaluate("document.getElementById('diagnostics').textContent").expect("panel");
    assert!(shown.as_str().is_some_and(|t| t.contains("plastic.shade:6:")), "the panel shows it: {shown}");
    let visible = page.evaluate("!document.getElementById('errors').hidden").expect("visible");
    assert_eq!(visible, Value::Bool(true));
    // The location is a link to the source around the line.
    page.evaluate("document.querySelector('#locations a').click(); true").expect("click");
    wait_until("the source excerpt is shown", || {
        page.evaluate("document.getElementById('diagnostics').textContent")
            .ok()
            .and_then(|v| v.as_str().map(|t| t.contains("   6 >     return phong(kd: base ks")))
            == Some(true)
    });
    std::thread::sleep(Duration::from_millis(300));
    let (kept, _) = image(&mut page);
    assert_eq!(mean_abs_diff(&kept, &green), 0.0, "the last good image is kept");
    assert_eq!(state(&mut page)["pipelines"].as_u64(), Some(pipelines));
    screenshot(&mut page, "serve-error.png");

    // The fix restores rendering (the same image as before the error).
    write(&f, &shader("0.2, 0.8, 0.3"));
    let g = last["status"]["generation"].as_u64().unwrap();
    let s = converged(&mut page, g + 1);
    assert!(s["error"].is_null());
    assert_eq!(page.evaluate("document.getElementById('errors').hidden").expect("hidden"), Value::Bool(true));
    let (fixed, _) = image(&mut page);
    assert!(mean_abs_diff(&fixed, &green) < 1e-6, "the fix renders as before");

    // A parameter control: no rebuild, a new image.
    let compiles = server.compiles();
    let pipelines = s["pipelines"].as_u64().unwrap();
    page.evaluate(
        "(() => { const i = document.querySelector('input[data-param=\"base\"][data-component=\"0\"]'); \
         i.value = 1.0; i.dispatchEvent(new Event('input')); return true; })()",
    )
    .expect("slider");
    std::thread::sleep(Duration::from_millis(100));
    let s = converged(&mut page, 0);
    let (moved, _) = image(&mut page);
    assert!(mean_abs_diff(&moved, &fixed) > 0.01, "the slider changes the image");
    assert_eq!(server.compiles(), compiles, "moving a slider does not rebuild");
    assert_eq!(s["pipelines"].as_u64(), Some(pipelines), "nor make a pipeline");
    let hud = page.evaluate("document.getElementById('hud').textContent").expect("hud");
    let hud = hud.as_str().unwrap_or("");
    assert!(hud.contains(&format!("samples {SPP}/{SPP}")) && hud.contains("ms/frame"), "{hud}");
    assert!(hud.contains(s["adapter"].as_str().unwrap_or("?")), "the adapter is named: {hud}");
    let sets = page.evaluate("shadePreview.setArguments()").expect("set arguments");
    assert!(sets.as_str().is_some_and(|t| t.starts_with("--set base=1,")), "{sets}");

    // A choice is a drop-down of its names, a bool a check box: each
    // changes the image without a rebuild, and is copied as `--set` by name.
    let options = page
        .evaluate("Array.from(document.querySelectorAll('select[data-object=\"0\"][data-param=\"finish\"] option')).map((o) => o.textContent).join(',')")
        .expect("options");
    assert_eq!(options.as_str(), Some("matte,glossy"), "the choices, in order");
    let selected = page
        .evaluate("document.querySelector('select[data-object=\"0\"][data-param=\"finish\"]').value")
        .expect("selected");
    assert_eq!(selected.as_str(), Some("1"), "the default, glossy");
    let mut last = moved.clone();
    for (what, js) in [
        (
            "finish",
            "const i = document.querySelector('select[data-object=\"0\"][data-param=\"finish\"]'); i.value = '0'; i.dispatchEvent(new Event('change'));",
        ),
        (
            "lit",
            "const i = document.querySelector('input[type=checkbox][data-object=\"0\"][data-param=\"lit\"]'); i.checked = false; i.dispatchEvent(new Event('input'));",
        ),
    ] {
        page.evaluate(&format!("(() => {{ {js} return true; }})()")).expect(what);
        std::thread::sleep(Duration::from_millis(100));
        converged(&mut page, 0);
        let (now, _) = image(&mut page);
        assert!(mean_abs_diff(&now, &last) > 0.002, "`{what}` changes the image");
        last = now;
    }
    assert_eq!(server.compiles(), compiles, "choices and check boxes do not rebuild");
    let sets = page.evaluate("shadePreview.setArguments()").expect("set arguments");
    let sets = sets.as_str().unwrap_or("");
    assert!(sets.contains("--set finish=matte") && sets.contains("--set lit=false"), "{sets}");
    screenshot(&mut page, "serve-controls.png");
    // Back to the scene's values, for what follows.
    page.evaluate(
        "(() => { const f = document.querySelector('select[data-object=\"0\"][data-param=\"finish\"]'); f.value = '1'; f.dispatchEvent(new Event('change')); \
         const l = document.querySelector('input[type=checkbox][data-object=\"0\"][data-param=\"lit\"]'); l.checked = true; l.dispatchEvent(new Event('input')); return true; })()",
    )
    .expect("reset");
    std::thread::sleep(Duration::from_millis(100));
    converged(&mut page, 0);
    let (again, _) = image(&mut page);
    assert!(mean_abs_diff(&again, &moved) < 1e-6, "the same image as before the choices");

    // Orbiting moves the camera: a new image, and back.
    page.evaluate("shadePreview.setView({yaw: 0.6, pitch: 0.2, zoom: 0.8})").expect("view");
    converged(&mut page, 0);
    let (turned, _) = image(&mut page);
    assert!(mean_abs_diff(&turned, &moved) > 0.01, "orbiting changes the image");
    page.evaluate("shadePreview.setView({yaw: 0, pitch: 0, zoom: 1})").expect("view");
    converged(&mut page, 0);
    let (back, _) = image(&mut page);
    assert!(mean_abs_diff(&back, &moved) < 1e-6, "the scene's view again");
    assert_eq!(server.compiles(), compiles, "orbiting does not rebuild");

    // The CPU reference of the page's view, with parity numbers.
    let v = page.evaluate("shadePreview.reference().then(JSON.stringify)").expect("reference");
    let v: Value = serde_json::from_str(v.as_str().unwrap()).expect("JSON");
    let p = &v["parity"];
    eprintln!("page against the CPU reference: {p}");
    assert!(p["pixels"].as_u64().is_some_and(|n| n > 0), "{v:.300}");
    // The GPU parity metric (the CPU renderer's f64 geometry may move a
    // silhouette pixel; shading is within 1/255 nearly everywhere).
    assert!(p["over_share"].as_f64().is_some_and(|x| x <= 0.001), "{p}");
    assert!(p["flip"].as_f64().is_some_and(|x| (0.0..0.01).contains(&x)), "{p}");
    assert!(p["silhouette"].as_u64().is_some_and(|n| n as f64 <= 0.01 * (SIZE.0 * SIZE.1) as f64), "{p}");
    assert!(v["png"].as_str().is_some_and(|s| s.len() > 100));

    // No browser is left behind.
    drop(page);
    #[cfg(target_os = "linux")]
    assert!(!std::path::Path::new(&format!("/proc/{pid}")).exists(), "the browser ({pid}) is gone");
    let _ = pid;
    server.shutdown();
}

/// marble_far: fifteen objects with parameters (more than the twelve
/// uniform buffers a stage gets on SwiftShader), all in one parameter
/// buffer. The page renders it as the GPU renderer does, a parameter
/// control writes its object's block, and the CPU reference reports its
/// progress in tiles up to all of them.
#[test]
fn a_scene_of_many_objects_renders_with_reference_progress() {
    const SIZE: (u32, u32) = (96, 72);
    const SPP: u32 = 16;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/marble_far.toml");
    let path = std::fs::canonicalize(&path).expect("marble_far.toml");
    let (server, _log) = start(Source::Scene(path.clone()), SIZE, SPP);
    let Some(mut page) = open(server.url()) else { return };
    let s = converged(&mut page, 1);
    if s["webgpu"] != true {
        if shade_job::gpu_required() {
            panic!("the page has no WebGPU: {s}");
        }
        eprintln!("SKIPPED (the page has no WebGPU here): {s}");
        return;
    }
    let objects = page.evaluate("JSON.stringify(shadePreview.objects())").expect("objects");
    let objects: Vec<Value> = serde_json::from_str(objects.as_str().expect("a string")).expect("JSON");
    let blocks: Vec<&Value> = objects.iter().filter(|o| o["params"].is_object()).collect();
    assert!(blocks.len() > 12, "marble_far has {} objects with parameters", blocks.len());
    // One buffer: the same binding for every block, at distinct offsets.
    let offsets: std::collections::BTreeSet<u64> =
        blocks.iter().map(|o| o["params"]["offset"].as_u64().expect("offset")).collect();
    assert_eq!(offsets.len(), blocks.len(), "{objects:?}");
    assert!(blocks.iter().all(|o| o["params"]["binding"] == blocks[0]["params"]["binding"]), "{objects:?}");
    let (img, ids) = image(&mut page);
    assert_eq!((img.width, img.height), SIZE);
    let lit = img.pixels.iter().filter(|p| p.iter().any(|&c| c > 0.02)).count();
    assert!(lit > img.pixels.len() / 4, "the image is not blank: {lit} lit pixels");
    let seen: std::collections::BTreeSet<i32> = ids.iter().copied().filter(|&i| i >= 0).collect();
    assert!(seen.len() > 12, "most objects are seen: {seen:?}");
    let gpu = match shade_gpu::Gpu::open() {
        Ok(g) => Some(g),
        Err(shade_gpu::Error::NoAdapter(m)) if !shade_job::gpu_required() => {
            eprintln!("SKIPPED (the comparison with wgpu needs an adapter): {m}");
            None
        }
        Err(e) => panic!("{e}"),
    };
    if let Some(gpu) = gpu {
        let text = std::fs::read_to_string(&path).expect("scene");
        let scene = shade_render::load::load_scene_with(&path, &text, None, false)
            .unwrap_or_else(|e| panic!("{}", e.render(false)));
        let opts = shade_render::RenderOptions {
            spp: SPP,
            size: Some(SIZE),
            f64: false,
            time: 0.0,
            shadows: true,
            filter: true,
        };
        let r = gpu.render(&scene, &opts).expect("wgpu render");
        let d = shade_gpu::parity::compare(&img, &ids, &r.image, &r.ids);
        eprintln!("marble_far, page against wgpu: {d:?}");
        assert!(d.over_share() <= 0.001, "{:.3}% of pixels off by more than 1/255: {d:?}", 100.0 * d.over_share());
        assert!(d.silhouette as f64 <= 0.01 * img.pixels.len() as f64, "{d:?}");
    }

    // A parameter of the most visible marble past the first: its block
    // (not at offset 0) is written, and only that object changes.
    let marble = |k: i32| {
        objects.get(k as usize).is_some_and(|o| {
            o["parameters"].as_array().is_some_and(|p| p.iter().any(|n| n == "stone"))
                && o["params"]["offset"].as_u64().is_some_and(|x| x > 0)
        })
    };
    let last = (1..objects.len() as i32)
        .filter(|&k| marble(k))
        .max_by_key(|&k| ids.iter().filter(|&&i| i == k).count())
        .expect("a marble with a block past the first");
    assert!(ids.iter().filter(|&&i| i == last).count() > 20, "object {last} is seen");
    let set = page.evaluate(&format!("shadePreview.setParam({last}, 'stone', [1.0, 0.0, 0.0])")).expect("setParam");
    assert_eq!(set, Value::Bool(true));
    converged(&mut page, 0);
    let (moved, moved_ids) = image(&mut page);
    let changed: Vec<i32> = (0..ids.len())
        .filter(|&i| moved.pixels[i].iter().zip(&img.pixels[i]).any(|(a, b)| (a - b).abs() > 0.01))
        .map(|i| moved_ids[i])
        .collect();
    // (A pixel at its silhouette may have first hit a neighbour.)
    let own = changed.iter().filter(|&&i| i == last).count();
    assert!(own > 20, "the parameter changes object {last}: {changed:?}");
    assert!(own * 10 >= changed.len() * 9, "and little else: {own} of {} changed pixels are its", changed.len());

    // The CPU reference agrees with the page.
    let v = page.evaluate("shadePreview.reference().then(JSON.stringify)").expect("reference");
    let v: Value = serde_json::from_str(v.as_str().unwrap()).expect("JSON");
    let p = &v["parity"];
    eprintln!("marble_far, page against the CPU reference: {p}");
    assert!(p["over_share"].as_f64().is_some_and(|x| x <= 0.001), "{p}");
    drop(page);
    server.shutdown();

    // At the scene's own size (a render of seconds), the reference's
    // progress in tiles as the page sees it: monotonic, under way, then
    // all of them.
    const FULL: (u32, u32) = (256, 256);
    let (server, log) = start(Source::Scene(path.clone()), FULL, 4 * SPP);
    let Some(mut page) = open(server.url()) else { return };
    wait_until("the page has a plan", || state(&mut page)["generation"].as_u64() >= Some(1));
    page.evaluate("shadePreview.reference().then((v) => v.width)").expect("reference");
    eprintln!("{:?}", log.lock().unwrap().iter().filter(|l| l.contains("reference")).collect::<Vec<_>>());
    let seen = page.evaluate("JSON.stringify(shadePreview.referenceProgress)").expect("progress");
    let seen: Vec<Value> = serde_json::from_str(seen.as_str().unwrap()).expect("JSON");
    eprintln!("progress seen: {seen:?}");
    let tiles = (FULL.0.div_ceil(16) * FULL.1.div_ceil(16)) as u64;
    let done: Vec<u64> = seen.iter().map(|p| p["done"].as_u64().expect("done")).collect();
    assert!(seen.iter().all(|p| p["total"] == tiles && p["render"] == seen[0]["render"]), "{seen:?}");
    assert!(done.windows(2).all(|w| w[0] < w[1]), "monotonic: {done:?}");
    assert_eq!(done.last(), Some(&tiles), "it reaches every tile: {done:?}");
    assert!(done[0] < tiles, "a render under way is seen: {done:?}");
    let text = page.evaluate("document.getElementById('refprogress').textContent").expect("text");
    assert!(
        text.as_str().is_some_and(|t| t.starts_with(&format!("CPU reference: 100% ({tiles}/{tiles} tiles)"))),
        "{text}"
    );
    drop(page);
    server.shutdown();
}

/// Without WebGPU the page says so and shows the server's CPU render.
#[test]
fn without_webgpu_the_page_shows_the_cpu_render() {
    let dir = Scratch::new("nogpu");
    let f = dir.path("plastic.shade");
    write(&f, &shader("0.8, 0.3, 0.2"));
    let (server, _log) = start(Source::Shader(f), (32, 24), 1);
    let options = LaunchOptions { timeout: Duration::from_secs(90), ..Default::default() };
    let mut page = match Page::open(server.url(), &options) {
        Ok(p) => p,
        Err(e) if e.is_missing() && !shade_job::gpu_required() => {
            eprintln!("SKIPPED (headless Chromium is not available): {e}");
            return;
        }
        Err(e) => panic!("{e}"),
    };
    // A browser without WebGPU: `navigator.gpu` hidden before the page's
    // script runs, and the page loaded again.
    page.command("Page.enable", serde_json::json!({})).expect("Page.enable");
    page.command(
        "Page.addScriptToEvaluateOnNewDocument",
        serde_json::json!({ "source": "Object.defineProperty(Navigator.prototype, 'gpu', { get: () => undefined });" }),
    )
    .expect("script");
    page.command("Page.reload", serde_json::json!({})).expect("reload");
    let mut seen = Ok(Value::Null);
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while seen != Ok(Value::Bool(true)) {
        assert!(std::time::Instant::now() < deadline, "the page did not load again without WebGPU: {seen:?}");
        std::thread::sleep(Duration::from_millis(50));
        seen = page.evaluate("navigator.gpu === undefined && document.readyState === 'complete'");
    }
    wait_until("the CPU render is shown", || {
        page.evaluate("document.getElementById('fallback').src.startsWith('data:image/png;base64,')").expect("fallback")
            == Value::Bool(true)
    });
    let text = page.evaluate("document.getElementById('nogpu').textContent").expect("message");
    assert!(text.as_str().is_some_and(|t| t.contains("No WebGPU here")), "{text}");
    assert_eq!(page.evaluate("document.getElementById('nogpu').hidden").expect("shown"), Value::Bool(false));
    drop(page);
    server.shutdown();
}
