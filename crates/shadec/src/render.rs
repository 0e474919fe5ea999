//! `shadec render`: the reference renderer's command line.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use shade_render::load::load_scene_filtered;
use shade_render::{RenderOptions, render};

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
    /// `--shard K/N`: only the frames of this shard.
    pub shard: Shard,
    /// `--skip-existing`: a frame whose file exists is not rendered.
    pub skip_existing: bool,
    pub root: Option<PathBuf>,
    pub quiet: bool,
    /// Render with shade-gpu (the emitted WGSL) instead of the interpreter.
    pub gpu: bool,
    /// `--timing`: print the GPU render's [`shade_gpu::Timing`] per frame.
    pub timing: bool,
    pub filter: shade_ir::Filter,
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

/// `--shard K/N`: shard `index` of `count` renders the frames `f` with
/// `f mod count == index`, so `count` processes with the indices `0` to
/// `count - 1` render every frame of a range once between them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// Every frame (`0/1`), without `--shard`.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// The frames of `first..=last` that belong to this shard, in order,
    /// made one at a time.
    pub fn frames(self, first: u32, last: u32) -> impl Iterator<Item = u32> {
        let (index, count) = (u64::from(self.index), u64::from(self.count.max(1)));
        let first = u64::from(first);
        // The first frame at or after `first` with `frame mod count == index`.
        let start = first + (index + count - first % count) % count;
        (start..=u64::from(last)).step_by(count as usize).filter_map(|f| u32::try_from(f).ok())
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `--shard K/N`: `N` at least 1 and `K` from 0 to `N - 1`.
pub fn parse_shard(s: &str) -> Result<Shard, String> {
    let (k, n) = s.split_once('/').ok_or_else(|| format!("`{s}` is not K/N (shard K of N, e.g. 0/4)"))?;
    let index: u32 = k.trim().parse().map_err(|_| format!("`{k}` is not a shard index (a whole number from 0)"))?;
    let count: u32 =
        n.trim().parse().map_err(|_| format!("`{n}` is not a number of shards (a whole number from 1)"))?;
    if count == 0 {
        return Err(format!("`{s}`: the number of shards N must be at least 1"));
    }
    if index >= count {
        return Err(format!("`{s}`: the shard index K runs from 0 to N - 1 ({})", count - 1));
    }
    Ok(Shard { index, count })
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
    let scene = match load_scene_filtered(scene_path, &text, args.root.as_deref(), true, args.filter) {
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
    let frames = args.shard.frames(first, last).map(|f| match &pattern {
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
    // Every frame is tried; a failed one is reported and the rest go on.
    let mut tally = Tally::default();
    for (frame, time, path) in frames {
        if args.skip_existing && path.exists() {
            tally.skipped += 1;
            if !args.quiet {
                eprintln!("skipped {} (it exists)", path.display());
            }
            continue;
        }
        let opts = RenderOptions {
            spp: args.spp,
            size: args.size,
            f64: args.f64,
            time,
            shadows: true,
            filter: args.filter.uses_footprint(),
        };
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
        let mut timing = None;
        let image = match (&gpu, &module) {
            (Some(g), Some(m)) => g
                .render_module(&scene, &opts, m)
                .map(|r| {
                    timing = Some(r.timing);
                    r.image
                })
                .map_err(|e| e.to_string()),
            _ => Ok(render(&scene, &opts, &|n| {
                if let Some(b) = &bar {
                    b.inc(n)
                }
            })),
        };
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let image = match image {
            Ok(image) => image,
            Err(e) => {
                eprintln!("error: frame {frame}: {e}");
                tally.fail(frame, 1);
                continue;
            }
        };
        let saved = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("hdr")) {
            let img = image::DynamicImage::ImageRgb32F(image.to_rgb32f());
            crate::output::write_image(&path, &img, image::ImageFormat::Hdr, &inputs)
        } else {
            let img = image::DynamicImage::ImageRgb8(image.to_srgb8());
            crate::output::write_image(&path, &img, image::ImageFormat::Png, &inputs)
        };
        if let Err(e) = saved {
            eprintln!("error: {e}");
            tally.fail(frame, 2);
            continue;
        }
        tally.written += 1;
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
        if let (true, Some(t)) = (args.timing, timing) {
            eprintln!("frame {frame}: {}", timing_text(&t));
        }
    }
    if args.frames.is_some() && (!args.quiet || !tally.failed.is_empty()) {
        eprintln!("{}", tally.summary(args.shard, first, last));
    }
    match tally.code {
        0 => ExitCode::SUCCESS,
        c => ExitCode::from(c),
    }
}

/// How the frames of one run went.
#[derive(Default)]
struct Tally {
    written: u64,
    skipped: u64,
    /// The first failed frames (at most [`Tally::LISTED`]) ...
    failed: Vec<u32>,
    /// ... and how many failed in all.
    failures: u64,
    /// The exit status: the highest of the failed frames' (1: the render
    /// failed, 2: the file could not be written), 0 when none failed.
    code: u8,
}

impl Tally {
    const LISTED: usize = 10;

    fn fail(&mut self, frame: u32, code: u8) {
        if self.failed.len() < Self::LISTED {
            self.failed.push(frame);
        }
        self.failures += 1;
        self.code = self.code.max(code);
    }

    fn summary(&self, shard: Shard, first: u32, last: u32) -> String {
        let of = if shard == Shard::ALL {
            format!("frames {first}..{last}")
        } else {
            format!("shard {shard} of frames {first}..{last}")
        };
        let done = format!("{} written, {} skipped", self.written, self.skipped);
        if self.failures == 0 {
            return format!("{of}: {done}");
        }
        let mut list: Vec<String> = self.failed.iter().map(u32::to_string).collect();
        if self.failures > self.failed.len() as u64 {
            list.push("...".into());
        }
        format!("error: {of}: {} failed ({}), {done}", self.failures, list.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_share_a_range_once_between_them() {
        for (first, last) in [(0, 4), (3, 3), (7, 30), (u32::MAX - 9, u32::MAX)] {
            for count in 1..=7 {
                let mut all: Vec<u32> = Vec::new();
                for index in 0..count {
                    let frames: Vec<u32> = Shard { index, count }.frames(first, last).collect();
                    assert!(frames.iter().all(|f| f % count == index), "{index}/{count}: {frames:?}");
                    all.extend(frames);
                }
                all.sort();
                assert_eq!(all, (first..=last).collect::<Vec<_>>(), "{first}..{last} in {count}");
            }
        }
        assert_eq!(Shard { index: 1, count: 3 }.frames(0, 4).collect::<Vec<_>>(), [1, 4]);
        assert_eq!(Shard::ALL.frames(2, 4).collect::<Vec<_>>(), [2, 3, 4]);
    }

    #[test]
    fn shards_parse_or_say_why_not() {
        assert_eq!(parse_shard("2/8"), Ok(Shard { index: 2, count: 8 }));
        assert_eq!(parse_shard("0/1"), Ok(Shard::ALL));
        for bad in ["8/8", "0/0", "1", "a/2", "1/b", "-1/2", "1/-2", "", "/", "4294967296/2"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }
}

/// `--timing`'s line: the device time (or why there is none), the wall
/// time and the pipeline's.
pub fn timing_text(t: &shade_gpu::Timing) -> String {
    let device = match t.device_seconds {
        Some(s) => format!("{:.3} ms on the device ({} passes, timestamp queries)", 1e3 * s, t.passes),
        None => format!("device time unknown (no timestamp queries on this adapter; {} passes)", t.passes),
    };
    format!("{device}, {:.3} ms wall, {:.3} ms making the pipeline", 1e3 * t.wall_seconds, 1e3 * t.pipeline_seconds)
}
