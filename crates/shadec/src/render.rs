//! `shadec render`: the reference renderer's command line.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use shade_render::{RenderOptions, load_scene, render};

/// The built-in default scene and the files it uses, written to a temporary
/// directory when no scene is given.
const DEFAULT_FILES: &[(&str, &str)] = &[
    ("scenes/default.toml", include_str!("../../../examples/scenes/default.toml")),
    ("shaders/checkerboard.shade", include_str!("../../../examples/shaders/checkerboard.shade")),
    ("shaders/marble.shade", include_str!("../../../examples/shaders/marble.shade")),
    ("shaders/wood.shade", include_str!("../../../examples/shaders/wood.shade")),
    ("shaders/bump.shade", include_str!("../../../examples/shaders/bump.shade")),
    ("shaders/library.shade", include_str!("../../../examples/shaders/library.shade")),
];

pub struct RenderArgs {
    pub scene: Option<PathBuf>,
    pub output: PathBuf,
    pub spp: u32,
    pub size: Option<(u32, u32)>,
    pub f64: bool,
    pub time: f64,
    pub frames: Option<(u32, u32)>,
    pub fps: f64,
    pub root: Option<PathBuf>,
    pub quiet: bool,
    /// Render with shade-gpu (the emitted WGSL) instead of the interpreter.
    pub gpu: bool,
    pub color: bool,
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT"))?;
    let w: u32 = w.trim().parse().map_err(|_| format!("`{w}` is not a width"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("`{h}` is not a height"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err("sizes run from 1 to 16384".into());
    }
    Ok((w, h))
}

pub fn parse_frames(s: &str) -> Result<(u32, u32), String> {
    let (a, b) = s.split_once("..").ok_or_else(|| format!("`{s}` is not A..B"))?;
    let a: u32 = a.trim().parse().map_err(|_| format!("`{a}` is not a frame number"))?;
    let b: u32 = b.trim().parse().map_err(|_| format!("`{b}` is not a frame number"))?;
    if b < a {
        return Err(format!("`{s}`: the last frame comes before the first"));
    }
    Ok((a, b))
}

fn frame_path(pattern: &Path, frame: u32) -> PathBuf {
    let s = pattern.to_string_lossy();
    // %04d style: digits between % and d give the width.
    if let Some(start) = s.find('%') {
        if let Some(len) = s[start + 1..].find('d') {
            let width: usize = s[start + 1..start + 1 + len].trim_start_matches('0').parse().unwrap_or(0);
            let num = format!("{frame:0width$}");
            return PathBuf::from(format!("{}{}{}", &s[..start], num, &s[start + 2 + len..]));
        }
    }
    let stem = pattern.file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = pattern.extension().map(|x| x.to_string_lossy().into_owned()).unwrap_or_else(|| "png".into());
    pattern.with_file_name(format!("{stem}_{frame:04}.{ext}"))
}

fn write_default_scene() -> Result<PathBuf, String> {
    let dir = std::env::temp_dir().join(format!("shadec-default-{}", std::process::id()));
    for (rel, text) in DEFAULT_FILES {
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| format!("cannot write the default scene: {e}"))?;
        }
        std::fs::write(&path, text).map_err(|e| format!("cannot write the default scene: {e}"))?;
    }
    Ok(dir)
}

pub fn run(args: &RenderArgs) -> ExitCode {
    let ext = args.output.extension().map(|e| e.to_string_lossy().to_lowercase()).unwrap_or_default();
    if !matches!(ext.as_str(), "png" | "hdr") {
        eprintln!(
            "error: cannot write `{}`: the output must end in .png (8-bit sRGB) or .hdr (linear Radiance HDR)",
            args.output.display()
        );
        return ExitCode::from(2);
    }
    let (scene_path, temp) = match &args.scene {
        Some(p) => (p.clone(), None),
        None => match write_default_scene() {
            Ok(dir) => (dir.join("scenes/default.toml"), Some(dir)),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        },
    };
    let code = run_scene(args, &scene_path);
    if let Some(dir) = temp {
        let _ = std::fs::remove_dir_all(dir);
    }
    code
}

fn run_scene(args: &RenderArgs, scene_path: &Path) -> ExitCode {
    let text = match std::fs::read_to_string(scene_path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", scene_path.display());
            return ExitCode::from(2);
        }
    };
    let scene = match load_scene(scene_path, &text, args.root.as_deref()) {
        Ok(s) => s,
        Err(e) => {
            eprint!("{}", e.render(args.color));
            return ExitCode::from(1);
        }
    };
    let frames: Vec<(u32, f64, PathBuf)> = match args.frames {
        None => vec![(0, args.time, args.output.clone())],
        Some((a, b)) => {
            (a..=b).map(|f| (f, args.time + f as f64 / args.fps.max(1e-9), frame_path(&args.output, f))).collect()
        }
    };
    let gpu = if args.gpu {
        if args.f64 {
            eprintln!("error: `--gpu` renders in f32; drop `--precision f64`");
            return ExitCode::from(2);
        }
        match shade_gpu::Gpu::open() {
            Ok(g) => {
                if !args.quiet {
                    eprintln!("GPU: {}", g.describe());
                }
                Some(g)
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        }
    } else {
        None
    };
    let module = match &gpu {
        Some(_) => match shade_gpu::scene_module(&scene) {
            Ok(m) => Some(m),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        },
        None => None,
    };
    let show = !args.quiet && std::io::stderr().is_terminal() && gpu.is_none();
    for (frame, time, path) in frames {
        let opts = RenderOptions { spp: args.spp, size: args.size, f64: args.f64, time, shadows: true, filter: true };
        let total = shade_render::render::tile_count(&scene, &opts);
        let bar = if show {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} tiles {elapsed}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.set_message(format!("frame {frame}"));
            Some(bar)
        } else {
            None
        };
        let start = std::time::Instant::now();
        let image = match (&gpu, &module) {
            (Some(g), Some(m)) => match g.render_module(&scene, &opts, m) {
                Ok(r) => r.image,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(1);
                }
            },
            _ => render(&scene, &opts, &|n| {
                if let Some(b) = &bar {
                    b.inc(n)
                }
            }),
        };
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let saved = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("hdr")) {
            image::DynamicImage::ImageRgb32F(image.to_rgb32f()).save(&path)
        } else {
            image.to_srgb8().save(&path)
        };
        if let Err(e) = saved {
            eprintln!("error: cannot write `{}`: {e}", path.display());
            return ExitCode::from(2);
        }
        if !args.quiet {
            eprintln!(
                "wrote {} ({}x{}, {} spp, {:.2} s)",
                path.display(),
                image.width,
                image.height,
                args.spp.max(1),
                start.elapsed().as_secs_f64()
            );
        }
    }
    ExitCode::SUCCESS
}
