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

/// The widest frame number a pattern may ask for (`%016d`).
pub const MAX_FRAME_WIDTH: usize = 16;

/// An output path with one frame-number field: `%d` or `%0Nd` (`N` up to
/// [`MAX_FRAME_WIDTH`]), and `%%` for a literal `%`. A path without a
/// field gets `_NNNN` before its extension.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FramePattern {
    before: String,
    width: Option<usize>,
    after: String,
}

impl FramePattern {
    pub fn parse(pattern: &Path) -> Result<FramePattern, String> {
        let s = pattern.to_string_lossy();
        let bad = |why: &str| format!("the output pattern `{s}` {why}; write `frame_%04d.png` (and `%%` for a `%`)");
        let mut before = String::new();
        let mut after = String::new();
        let mut width = None;
        let mut chars = s.char_indices().peekable();
        while let Some((_, c)) = chars.next() {
            let out = if width.is_some() { &mut after } else { &mut before };
            if c != '%' {
                out.push(c);
                continue;
            }
            if chars.peek().map(|(_, c)| *c) == Some('%') {
                chars.next();
                out.push('%');
                continue;
            }
            let mut digits = String::new();
            while let Some(&(_, d)) = chars.peek() {
                if !d.is_ascii_digit() {
                    break;
                }
                digits.push(d);
                chars.next();
            }
            if chars.next().map(|(_, c)| c) != Some('d') {
                return Err(bad("has a `%` that is not `%d`, `%0Nd` or `%%`"));
            }
            if width.is_some() {
                return Err(bad("has more than one frame-number field"));
            }
            let w = digits.trim_start_matches('0');
            let w: usize = if w.is_empty() { 0 } else { w.parse().unwrap_or(usize::MAX) };
            if w > MAX_FRAME_WIDTH || digits.len() > MAX_FRAME_WIDTH + 1 {
                return Err(bad(&format!("asks for a frame-number width above {MAX_FRAME_WIDTH}")));
            }
            width = Some(w);
        }
        Ok(FramePattern { before, width, after })
    }

    /// The path of frame `frame`.
    pub fn path(&self, frame: u32) -> PathBuf {
        match self.width {
            Some(width) => PathBuf::from(format!("{}{frame:0width$}{}", self.before, self.after)),
            None => {
                let p = Path::new(&self.before);
                let stem = p.file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_default();
                let ext = p.extension().map(|x| x.to_string_lossy().into_owned()).unwrap_or_else(|| "png".into());
                p.with_file_name(format!("{stem}_{frame:04}.{ext}"))
            }
        }
    }
}

/// `--spp`: 1 to 65,536.
pub fn parse_spp(s: &str) -> Result<u32, String> {
    let n: u32 = s.trim().parse().map_err(|_| format!("`{s}` is not a whole number"))?;
    if !(1..=shade_render::render::MAX_SPP).contains(&n) {
        return Err(format!("samples per pixel run from 1 to {}", shade_render::render::MAX_SPP));
    }
    Ok(n)
}

/// A finite number (`--time`).
pub fn parse_finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number"))?;
    if !v.is_finite() {
        return Err(format!("`{s}` is not finite"));
    }
    Ok(v)
}

/// A finite number above zero (`--fps`).
pub fn parse_positive(s: &str) -> Result<f64, String> {
    let v = parse_finite(s)?;
    if v <= 0.0 {
        return Err(format!("`{s}` must be above zero"));
    }
    Ok(v)
}

pub(crate) fn write_default_scene() -> Result<PathBuf, String> {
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
    eprint!("{}", scene.render_warnings(args.color));
    // Frames are made one at a time, never listed first.
    let pattern = match args.frames.map(|_| FramePattern::parse(&args.output)).transpose() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let (first, last) = args.frames.unwrap_or((0, 0));
    let frames = (first..=last).map(|f| match &pattern {
        None => (f, args.time, args.output.clone()),
        Some(p) => (f, args.time + f as f64 / args.fps, p.path(f)),
    });
    let inputs = scene.files.clone();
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
            let img = image::DynamicImage::ImageRgb32F(image.to_rgb32f());
            crate::output::write_image(&path, &img, image::ImageFormat::Hdr, &inputs)
        } else {
            let img = image::DynamicImage::ImageRgb8(image.to_srgb8());
            crate::output::write_image(&path, &img, image::ImageFormat::Png, &inputs)
        };
        if let Err(e) = saved {
            eprintln!("error: {e}");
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
