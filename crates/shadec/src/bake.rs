//! `shadec bake-normals`: reads the two OBJ meshes, bakes through
//! `shade_bake`, writes the PNG and reports what the bake did.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use shade_bake::{Options, Space};
use shade_render::geometry::Mesh;

pub const AFTER_HELP: &str = "\
Examples:
  shadec bake-normals --detailed examples/meshes/bumpy_sphere.obj --simple examples/meshes/low_sphere.obj -o normal.png
  shadec bake-normals --detailed hi.obj --simple lo.obj -o os.png --space object --size 1024 --max-distance 0.1

For each texel of the simple mesh's uv layout a ray is cast along the simple
mesh's normal, both ways, up to the cage distance; the detailed mesh's
normal at the nearest hit is stored as rgb = n / 2 + 1/2 (linear, not sRGB),
the encoding `sample_normal` decodes. Read a tangent-space map with
`tangent_space(sample_normal(map, uv))` and an object-space one with
`object_space(sample_normal(map, uv))`. Texels outside every uv triangle,
and texels whose rays miss, are filled from their neighbours.

Exit status: 0 on success, 1 for unusable meshes, 2 for I/O problems.";

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum SpaceArg {
    /// In the simple mesh's T, B, N frame (the frame the renderer uses).
    Tangent,
    /// In the meshes' own coordinates.
    Object,
}

#[derive(Args)]
pub struct BakeArgs {
    /// The detailed mesh (OBJ): its normals are baked.
    #[arg(long)]
    detailed: PathBuf,
    /// The simplified mesh (OBJ, with uvs): the map follows its uv layout.
    #[arg(long)]
    simple: PathBuf,
    /// Output PNG.
    #[arg(short, long, default_value = "normal.png")]
    output: PathBuf,
    /// The map is N x N texels.
    #[arg(long, default_value_t = 512)]
    size: u32,
    #[arg(long, value_enum, default_value = "tangent")]
    space: SpaceArg,
    /// How far rays reach from the simple surface, both ways (default: 5%
    /// of the diagonal of the simple mesh's bounding box).
    #[arg(long)]
    max_distance: Option<f64>,
    /// Bits per channel of the PNG (8 or 16).
    #[arg(long, default_value_t = 8, value_parser = parse_bits)]
    bits: u8,
    /// No progress bar or summary (warnings are still printed).
    #[arg(long, short)]
    quiet: bool,
}

fn parse_bits(s: &str) -> Result<u8, String> {
    match s {
        "8" => Ok(8),
        "16" => Ok(16),
        _ => Err(format!("`{s}` is not 8 or 16")),
    }
}

/// A mesh read from an OBJ file, in its own coordinates.
struct Loaded {
    mesh: Mesh,
    has_uvs: bool,
}

/// Reads an OBJ file as the renderer does (triangulated, one index per
/// vertex). `Err((exit code, message))`.
fn read_obj(path: &Path) -> Result<Loaded, (u8, String)> {
    if !path.is_file() {
        return Err((2, format!("cannot read `{}`: no such file", path.display())));
    }
    let m =
        shade_render::obj::read_obj(path).map_err(|e| (1, format!("cannot load mesh `{}`: {e}", path.display())))?;
    let has_uvs = !m.uvs.is_empty();
    let pos = m.positions;
    Ok(Loaded { mesh: Mesh::new(pos.clone(), pos, m.normals, m.uvs, m.triangles), has_uvs })
}

pub fn run(args: &BakeArgs) -> ExitCode {
    if args.output.extension().is_none_or(|e| !e.eq_ignore_ascii_case("png")) {
        eprintln!("error: the output `{}` must be a .png file", args.output.display());
        return ExitCode::from(2);
    }
    if let Some(d) = args.max_distance
        && !(d > 0.0 && d.is_finite())
    {
        eprintln!("error: --max-distance must be positive and finite, not {d}");
        return ExitCode::from(2);
    }
    if !(1..=shade_bake::MAX_SIZE).contains(&args.size) {
        eprintln!(
            "error: --size {} is not in 1..={}: a bake holds about {} bytes a texel",
            args.size,
            shade_bake::MAX_SIZE,
            shade_bake::BYTES_PER_TEXEL
        );
        return ExitCode::from(2);
    }
    let load = |p: &Path| {
        read_obj(p).map_err(|(code, msg)| {
            eprintln!("error: {msg}");
            ExitCode::from(code)
        })
    };
    let detailed = match load(&args.detailed) {
        Ok(m) => m,
        Err(c) => return c,
    };
    let simple = match load(&args.simple) {
        Ok(m) => m,
        Err(c) => return c,
    };
    if !simple.has_uvs {
        eprintln!(
            "error: the simple mesh `{}` has no uvs (`vt` on every face vertex): a normal map is baked into its uv layout",
            args.simple.display()
        );
        return ExitCode::from(1);
    }
    let opts = Options {
        size: args.size,
        space: if args.space == SpaceArg::Tangent { Space::Tangent } else { Space::Object },
        max_distance: args.max_distance,
    };
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = show.then(|| {
        let bar = indicatif::ProgressBar::new(args.size as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("baking [{bar:30}] {pos}/{len} rows {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let start = std::time::Instant::now();
    let result = shade_bake::bake(&detailed.mesh, &simple.mesh, &opts, &|rows| {
        if let Some(b) = &bar {
            b.set_position(rows as u64)
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let map = match result {
        Ok(m) => m,
        Err(e) => {
            let names = format!("`{}` onto `{}`", args.detailed.display(), args.simple.display());
            eprintln!("error: cannot bake {names}: {e}");
            return ExitCode::from(1);
        }
    };
    let s = &map.stats;
    let simple_name = args.simple.display();
    if s.overlapping > 0 {
        eprintln!(
            "warning: the uv layout of `{simple_name}` overlaps itself: {} of {} covered texels ({:.2}%) lie in more than one triangle; the first triangle's normal is stored there",
            s.overlapping,
            s.covered,
            100.0 * s.overlapping_share()
        );
    }
    if s.misses > 0 {
        eprintln!(
            "warning: {} of {} rays ({:.2}%) found no surface of `{}` within {:.4}; those texels were filled from their neighbours (a larger --max-distance may reach it)",
            s.misses,
            s.covered,
            100.0 * s.miss_share(),
            args.detailed.display(),
            s.max_distance
        );
    }
    if s.outside_unit_square > 0 {
        eprintln!(
            "warning: {} triangles of `{simple_name}` have uvs outside [0, 1]^2; only their part inside is baked",
            s.outside_unit_square
        );
    }
    if s.degenerate_uv > 0 {
        eprintln!("warning: {} triangles of `{simple_name}` have no uv area and get no texels", s.degenerate_uv);
    }
    let img = if args.bits == 16 {
        image::DynamicImage::ImageRgb16(map.to_rgb16())
    } else {
        image::DynamicImage::ImageRgb8(map.to_rgb8())
    };
    let inputs = [args.detailed.clone(), args.simple.clone()];
    if let Err(e) = crate::output::write_image(&args.output, &img, image::ImageFormat::Png, &inputs) {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    if !args.quiet {
        let total = (s.size as usize).pow(2);
        eprintln!(
            "wrote {} ({} x {}, {}-space, {}-bit, {:.2} s): {} texels covered ({:.1}%), {} overlapping ({:.2}%), {} misses filled ({:.2}%), {} texels dilated; cage distance {:.4}, farthest hit {:.4}",
            args.output.display(),
            s.size,
            s.size,
            if opts.space == Space::Tangent { "tangent" } else { "object" },
            args.bits,
            start.elapsed().as_secs_f64(),
            s.covered,
            100.0 * s.covered as f64 / total as f64,
            s.overlapping,
            100.0 * s.overlapping_share(),
            s.misses,
            100.0 * s.miss_share(),
            s.dilated,
            s.max_distance,
            s.farthest_hit
        );
    }
    ExitCode::SUCCESS
}
