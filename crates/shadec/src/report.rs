//! `shadec report`: error against run time for each way of rendering a
//! scene.
//!
//! A reference image (f64, point samples, strata doubled per side until two
//! successive estimates agree) is rendered once and cached; then every
//! [`Entry`] (a strategy at one setting, with its render closure) is timed
//! `--repeats` times and its first image compared with the reference. The
//! measurements go to `report.csv`, `report.md` and `report.svg`
//! (shade-report).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use shade_ir::Filter;
use shade_render::load::load_scene_filtered;
use shade_render::{Image, RenderOptions, Scene, render};
use shade_report::{ReferenceInfo, Row, Timing};

pub const AFTER_HELP: &str = "\
Strategies (--strategies, comma-separated; default: all):
  supersample             point samples (no analytic filtering), f32, specialized, at each spp
  filtered                analytic filtering from ray differentials, f32, specialized, at each spp
  filtered-f64            as `filtered`, shading in f64
  filtered-unspecialized  as `filtered`, surfaces not specialized for the scene
  bandlimited             as `filtered`, every surface band-limited (--filter bandlimit:
                          each nonlinear function smoothed over the footprint)
  gpu                     the GPU renderer (emitted WGSL, f32, analytic filtering,
                          specialized) on the first adapter wgpu finds; left out,
                          with a message, where there is none. The shader and
                          pipeline are compiled once, before timing

--filter sets the filter of the `filtered` strategies and `gpu` (default
footprint); `supersample` is always off and `bandlimited` always bandlimit.

The spp of each level are 1, 2, 4, ... up to --max-spp, rounded up to a
square (the renderer stratifies n x n), duplicates dropped: 1, 4, 9, 16, 36,
64, 144, 256.

Reference: f64, no filtering, n x n strata with n = 4, 8, 16, ... until the
RMSE between two successive estimates is below --reference-tol or n x n
would pass --reference-spp. It is cached in the output directory under a
hash of the scene file, the size and these settings.

Examples:
  shadec report examples/scenes/checkerboard.toml -o out/
  shadec report examples/scenes/turbulence.toml -o out/ --size 64x64 --max-spp 16 --strategies supersample,filtered";

pub struct ReportArgs {
    pub scene: PathBuf,
    pub out: PathBuf,
    pub size: Option<(u32, u32)>,
    pub max_spp: u32,
    pub strategies: Option<Vec<String>>,
    pub reference_spp: u32,
    pub reference_tol: f64,
    pub repeats: usize,
    pub root: Option<PathBuf>,
    pub quiet: bool,
    pub color: bool,
    /// The filter of the `filtered` strategies and `gpu`.
    pub filter: Filter,
}

/// The strategies this module provides, with what `--help` says of them.
pub const STRATEGIES: [&str; 6] =
    ["supersample", "filtered", "filtered-f64", "filtered-unspecialized", "bandlimited", "gpu"];

/// The scenes the strategies render: specialized with `--filter`, and,
/// where asked for, unspecialized and band-limited.
struct Scenes<'a> {
    specialized: &'a Scene,
    unspecialized: Option<&'a Scene>,
    bandlimited: Option<&'a Scene>,
    filter: Filter,
}

type RenderFn<'a> = Box<dyn Fn() -> Result<Image, String> + 'a>;

/// One strategy at one setting: what the CSV row says of it, and how to
/// render it. Every renderer that can draw the scene contributes entries.
pub struct Entry<'a> {
    pub strategy: String,
    pub spp: u32,
    pub precision: &'static str,
    pub filtering: bool,
    pub specialization: bool,
    pub render: RenderFn<'a>,
}

/// The samples per pixel the renderer takes when asked for `spp`.
fn effective_spp(spp: u32) -> u32 {
    let n = ((spp.max(1) as f64).sqrt().ceil() as u32).min(256);
    n * n
}

/// 1, 2, 4, ... up to `max`, as effective counts without duplicates.
pub fn spp_levels(max: u32) -> Vec<u32> {
    let mut out: Vec<u32> = Vec::new();
    let mut s = 1u32;
    while s <= max.max(1) {
        let e = effective_spp(s);
        if !out.contains(&e) && e <= effective_spp(max) {
            out.push(e);
        }
        s = match s.checked_mul(2) {
            Some(v) => v,
            None => break,
        };
    }
    out
}

/// The CPU renderer's entries for the chosen strategies.
fn cpu_entries<'a>(
    scenes: &Scenes<'a>,
    size: (u32, u32),
    levels: &[u32],
    wanted: &dyn Fn(&str) -> bool,
) -> Vec<Entry<'a>> {
    let mut out = Vec::new();
    let footprint = scenes.filter.uses_footprint();
    let kinds: [(&str, bool, bool, bool); 5] = [
        // name, filtering, f64, specialized
        ("supersample", false, false, true),
        ("filtered", footprint, false, true),
        ("filtered-f64", footprint, true, true),
        ("filtered-unspecialized", footprint, false, false),
        ("bandlimited", true, false, true),
    ];
    for (name, filter, f64, spec) in kinds {
        if !wanted(name) {
            continue;
        }
        let scene = match (name, spec) {
            ("bandlimited", _) => scenes.bandlimited.unwrap_or(scenes.specialized),
            (_, true) => scenes.specialized,
            (_, false) => scenes.unspecialized.unwrap_or(scenes.specialized),
        };
        for &spp in levels {
            let opts = RenderOptions { spp, size: Some(size), f64, filter, ..RenderOptions::default() };
            out.push(Entry {
                strategy: name.to_string(),
                spp,
                precision: if f64 { "f64" } else { "f32" },
                filtering: filter,
                specialization: spec,
                render: Box::new(move || Ok(render(scene, &opts, &|_| {}))),
            });
        }
    }
    out
}

/// The GPU and the scene's module, or `None` with a message where there is
/// no adapter or the scene needs what the GPU renderer does not do; an error
/// there where the GPU was asked for by name (`explicit`).
fn open_gpu(scene: &Scene, explicit: bool) -> Result<Option<(shade_gpu::Gpu, shade_gpu::SceneModule)>, String> {
    let gpu = match shade_gpu::Gpu::open() {
        Ok(g) => g,
        Err(e) if explicit => return Err(format!("gpu: {e}")),
        Err(e) => {
            eprintln!("note: no `gpu` strategy: {e}");
            return Ok(None);
        }
    };
    // One untimed 1x1 render compiles the shader and pipeline, which later
    // renders of the module reuse: the timings are of rendering only, as
    // the CPU's are.
    let module = shade_gpu::scene_module(scene).and_then(|m| {
        let opts = RenderOptions { size: Some((1, 1)), ..RenderOptions::default() };
        gpu.render_module(scene, &opts, &m).map(|_| m)
    });
    match module {
        Ok(module) => Ok(Some((gpu, module))),
        Err(e) if explicit => Err(format!("gpu: {e}")),
        Err(e) => {
            eprintln!("note: no `gpu` strategy: {e}");
            Ok(None)
        }
    }
}

/// The GPU renderer's entries: filtered, f32, specialized, at each spp.
fn gpu_entries<'a>(
    gpu: &'a shade_gpu::Gpu,
    module: &'a shade_gpu::SceneModule,
    scene: &'a Scene,
    size: (u32, u32),
    levels: &[u32],
    filter: Filter,
) -> Vec<Entry<'a>> {
    levels
        .iter()
        .map(|&spp| {
            let opts =
                RenderOptions { spp, size: Some(size), filter: filter.uses_footprint(), ..RenderOptions::default() };
            Entry {
                strategy: "gpu".to_string(),
                spp,
                precision: "f32",
                filtering: filter.uses_footprint(),
                specialization: true,
                render: Box::new(move || {
                    gpu.render_module(scene, &opts, module).map(|r| r.image).map_err(|e| e.to_string())
                }),
            }
        })
        .collect()
}

/// The cached reference: a JSON header line, then the pixels as
/// little-endian f32.
struct Reference {
    image: Image,
    info: ReferenceInfo,
}

fn cache_key(scene_text: &str, size: (u32, u32), args: &ReportArgs) -> u64 {
    let root = args.root.as_ref().map(|r| r.to_string_lossy().into_owned()).unwrap_or_default();
    let key = format!(
        "shadec-reference-v1\n{}x{}\ncap {}\ntol {:e}\nroot {root}\n{}",
        size.0, size.1, args.reference_spp, args.reference_tol, scene_text
    );
    shade_report::fnv1a(key.as_bytes())
}

fn read_reference(path: &Path, size: (u32, u32)) -> Option<Reference> {
    let bytes = std::fs::read(path).ok()?;
    let nl = bytes.iter().position(|&b| b == b'\n')?;
    let header: serde_json::Value = serde_json::from_slice(&bytes[..nl]).ok()?;
    let (w, h) = (header["width"].as_u64()? as u32, header["height"].as_u64()? as u32);
    let data = &bytes[nl + 1..];
    if (w, h) != size || data.len() != w as usize * h as usize * 12 {
        return None;
    }
    let floats: Vec<f32> = data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    let pixels = floats.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let info = ReferenceInfo {
        spp: header["spp"].as_u64()? as u32,
        // Null when there was one estimate only (JSON has no infinity).
        last_delta: header["last_delta"].as_f64().unwrap_or(f64::INFINITY),
        tolerance: header["tolerance"].as_f64()?,
        converged: header["converged"].as_bool()?,
        cached: true,
        seconds: header["seconds"].as_f64()?,
    };
    Some(Reference { image: Image { width: w, height: h, pixels }, info })
}

fn write_reference(path: &Path, r: &Reference) -> std::io::Result<()> {
    let header = serde_json::json!({
        "width": r.image.width,
        "height": r.image.height,
        "spp": r.info.spp,
        "last_delta": r.info.last_delta,
        "tolerance": r.info.tolerance,
        "converged": r.info.converged,
        "seconds": r.info.seconds,
    });
    let mut bytes = header.to_string().into_bytes();
    bytes.push(b'\n');
    for p in &r.image.pixels {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    crate::output::write_atomically(path, &bytes, &[]).map_err(std::io::Error::other)
}

/// Renders the reference: n x n strata, n doubling from 4, until the RMSE
/// between successive estimates is below the tolerance or the cap is hit.
fn render_reference(scene: &Scene, size: (u32, u32), args: &ReportArgs, bar: &indicatif::ProgressBar) -> Reference {
    let start = Instant::now();
    let cap = args.reference_spp.max(1);
    let mut n = 4u32.min(((cap as f64).sqrt().floor() as u32).max(1));
    let mut prev: Option<Image> = None;
    let mut last_delta = f64::INFINITY;
    loop {
        let spp = n * n;
        bar.set_message(format!("reference at {spp} spp"));
        let opts = RenderOptions { spp, size: Some(size), f64: true, filter: false, ..RenderOptions::default() };
        let img = render(scene, &opts, &|_| {});
        if let Some(p) = &prev {
            last_delta = shade_report::rmse(&img.pixels, &p.pixels);
        }
        let converged = last_delta < args.reference_tol;
        let next = n * 2;
        if converged || next > 256 || next * next > cap {
            let info = ReferenceInfo {
                spp,
                last_delta,
                tolerance: args.reference_tol,
                converged,
                cached: false,
                seconds: start.elapsed().as_secs_f64(),
            };
            return Reference { image: img, info };
        }
        prev = Some(img);
        n = next;
    }
}

fn fail(msg: String) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}

pub fn run(args: &ReportArgs) -> ExitCode {
    if args.repeats == 0 {
        return fail("--repeats must be at least 1".into());
    }
    if !(args.reference_tol > 0.0 && args.reference_tol.is_finite()) {
        return fail("--reference-tol must be a positive number".into());
    }
    if let Some(list) = &args.strategies {
        for s in list {
            if !STRATEGIES.contains(&s.as_str()) {
                return fail(format!("unknown strategy `{s}` (known: {})", STRATEGIES.join(", ")));
            }
        }
    }
    let wanted = |name: &str| args.strategies.as_ref().is_none_or(|l| l.iter().any(|s| s == name));
    let text = match std::fs::read_to_string(&args.scene) {
        Ok(t) => t,
        Err(e) => return fail(format!("cannot read `{}`: {e}", args.scene.display())),
    };
    let load = |specialize: bool, filter: Filter| {
        load_scene_filtered(&args.scene, &text, args.root.as_deref(), specialize, filter).map_err(|e| {
            eprint!("{}", e.render(args.color));
            ExitCode::from(1)
        })
    };
    let specialized = match load(true, args.filter) {
        Ok(s) => s,
        Err(code) => return code,
    };
    eprint!("{}", specialized.render_warnings(args.color));
    // The unspecialized and band-limited scenes, where a strategy asks.
    let extra = |asked: bool, specialize: bool, filter: Filter| -> Result<Option<Scene>, ExitCode> {
        if asked { load(specialize, filter).map(Some) } else { Ok(None) }
    };
    let unspecialized = match extra(wanted("filtered-unspecialized"), false, args.filter) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let bandlimited = match extra(wanted("bandlimited") && args.filter != Filter::Bandlimit, true, Filter::Bandlimit) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let size = args.size.unwrap_or((specialized.camera.width, specialized.camera.height));
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        return fail(format!("cannot create `{}`: {e}", args.out.display()));
    }

    let levels = spp_levels(args.max_spp);
    let gpu = if wanted("gpu") { open_gpu(&specialized, args.strategies.is_some()) } else { Ok(None) };
    let gpu = match gpu {
        Ok(g) => g,
        Err(msg) => return fail(msg),
    };
    let scenes = Scenes {
        specialized: &specialized,
        unspecialized: unspecialized.as_ref(),
        bandlimited: bandlimited.as_ref(),
        filter: args.filter,
    };
    let mut entries = cpu_entries(&scenes, size, &levels, &wanted);
    if let Some((gpu, module)) = &gpu {
        entries.extend(gpu_entries(gpu, module, &specialized, size, &levels, args.filter));
    }
    if entries.is_empty() {
        return fail("no strategy to run".into());
    }

    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new((entries.len() * args.repeats) as u64 + 1);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{msg:32} [{bar:30}] {pos}/{len} {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    };

    let cache = args.out.join(format!("reference-{:016x}.bin", cache_key(&text, size, args)));
    let reference = match read_reference(&cache, size) {
        Some(r) => r,
        None => {
            let r = render_reference(&specialized, size, args, &bar);
            if let Err(e) = write_reference(&cache, &r) {
                bar.finish_and_clear();
                return fail(format!("cannot write `{}`: {e}", cache.display()));
            }
            r
        }
    };
    bar.inc(1);
    let png = image::DynamicImage::ImageRgb8(reference.image.to_srgb8());
    if let Err(e) = crate::output::write_image(&args.out.join("reference.png"), &png, image::ImageFormat::Png, &[]) {
        bar.finish_and_clear();
        return fail(e);
    }
    let ref_srgb = reference.image.to_srgb8().into_raw();

    // One untimed render first, so that no timing includes starting the
    // thread pool.
    if let Err(msg) = (entries[0].render)() {
        bar.finish_and_clear();
        return fail(format!("{}: {msg}", entries[0].strategy));
    }
    let mut rows = Vec::new();
    for e in &entries {
        bar.set_message(format!("{} {} spp", e.strategy, e.spp));
        let mut times = Vec::with_capacity(args.repeats);
        let mut first: Option<Image> = None;
        for _ in 0..args.repeats {
            let start = Instant::now();
            let img = match (e.render)() {
                Ok(i) => i,
                Err(msg) => {
                    bar.finish_and_clear();
                    return fail(format!("{}: {msg}", e.strategy));
                }
            };
            times.push(start.elapsed().as_secs_f64());
            bar.inc(1);
            if first.is_none() {
                first = Some(img);
            }
        }
        let Some(img) = first else { continue };
        if (img.width, img.height) != size {
            bar.finish_and_clear();
            return fail(format!(
                "{}: rendered {}x{}, expected {}x{}",
                e.strategy, img.width, img.height, size.0, size.1
            ));
        }
        rows.push(Row {
            strategy: e.strategy.clone(),
            spp: e.spp,
            precision: e.precision.to_string(),
            filtering: e.filtering,
            specialization: e.specialization,
            time: Timing::of(&times),
            rmse: shade_report::rmse(&img.pixels, &reference.image.pixels),
            relmse: shade_report::relmse(&img.pixels, &reference.image.pixels),
            flip: shade_report::flip(&img.to_srgb8().into_raw(), &ref_srgb, size.0, size.1),
        });
    }
    bar.finish_and_clear();

    let title = args.scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
    let md = shade_report::markdown(&title, size, args.repeats, &reference.info, &rows);
    let csv_path = args.out.join("report.csv");
    let md_path = args.out.join("report.md");
    let svg_path = args.out.join("report.svg");
    for (path, body) in [(&csv_path, shade_report::csv(&rows)), (&md_path, md)] {
        if let Err(e) = crate::output::write_atomically(path, body.as_bytes(), &[]) {
            return fail(e);
        }
    }
    let svg = shade_report::plot_svg(&format!("{title}: error against time"), &rows)
        .and_then(|svg| crate::output::write_atomically(&svg_path, svg.as_bytes(), &[]));
    if let Err(e) = svg {
        return fail(e);
    }
    if !args.quiet {
        let r = &reference.info;
        eprintln!(
            "reference: {} spp, {} (last change {:.2e}, tolerance {:.1e}){}",
            r.spp,
            if r.converged { "converged" } else { "capped" },
            r.last_delta,
            r.tolerance,
            if r.cached { ", from the cache" } else { "" }
        );
        eprintln!(
            "wrote {}, {} and {} ({} rows)",
            csv_path.display(),
            md_path.display(),
            svg_path.display(),
            rows.len()
        );
    }
    ExitCode::SUCCESS
}
