//! `shadec`: the command-line tool. The only crate that prints or touches
//! the file system on the user's behalf.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

mod bake;
mod compile;
mod eval;
mod info;
#[cfg(test)]
mod jobs;
mod output;
mod render;
mod report;
mod serve;
mod stress;
use shade_check::{Checked, Sandbox, SandboxLoader};
use shade_diag::Severity;
use shade_ir::Filter;

const EXAMPLES: &str = "\
Examples:
  shadec check examples/shaders/*.shade        check files, print diagnostics
  shadec check --format json marble.shade      one JSON object per diagnostic and line
  shadec tree examples/shaders/marble.shade    print the typed shade tree
  shadec tree checker.shade --surface checker_floor
  shadec info examples/shaders/marble.shade    describe its surfaces for a host (--format json)

Exit status: 0 when clean, 1 when a file has errors (or warnings with
--deny-warnings), 2 for usage or I/O problems.";

#[derive(Parser)]
#[command(name = "shadec", version, about = "A compiler for .shade surface shaders: checks them and prints their shade trees.", after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum Format {
    /// rustc-style text on stderr
    Human,
    /// one JSON object per diagnostic, one per line, on stdout
    Json,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum ColorChoice {
    Auto,
    Always,
    Never,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene with the reference ray caster (the built-in default
    /// scene when none is given).
    #[command(
        after_help = "Examples:\n  shadec render -o out.png\n  shadec render examples/scenes/marble.toml -o marble.png --spp 4\n  shadec render examples/scenes/mesh.toml --gpu -o mesh.png\n  shadec render examples/scenes/corona.toml --frames 0..47 --fps 24 -o frame_%04d.png\n  shadec render examples/scenes/corona.toml --frames 0..47 --shard 2/8 --skip-existing -o frame_%04d.png"
    )]
    Render {
        /// The scene file (TOML, see docs/scenes.md).
        scene: Option<PathBuf>,
        /// Output image: .png (8-bit sRGB) or .hdr (linear).
        #[arg(short, long, default_value = "out.png")]
        output: PathBuf,
        /// Samples per pixel (stratified; rounded up to a square number, at
        /// most 65,536).
        #[arg(long, default_value_t = 1, value_parser = render::parse_spp)]
        spp: u32,
        /// Image size WIDTHxHEIGHT (default: the scene's).
        #[arg(long, value_parser = render::parse_size)]
        size: Option<(u32, u32)>,
        /// Shading precision.
        #[arg(long, value_enum, default_value = "f32")]
        precision: Precision,
        /// Scene time in seconds (the shaders' `time`; may be negative).
        #[arg(long, default_value_t = 0.0, value_parser = render::parse_finite, allow_hyphen_values = true)]
        time: f64,
        /// Render frames A..B (inclusive); `time` advances by 1/fps a frame
        /// and `-o` takes a pattern such as frame_%04d.png.
        #[arg(long, value_parser = render::parse_frames)]
        frames: Option<(u32, u32)>,
        /// Frames per second of --frames (above zero).
        #[arg(long, default_value_t = 24.0, value_parser = render::parse_positive)]
        fps: f64,
        /// Render only shard K of N of --frames: the frames f with
        /// f mod N == K (K from 0 to N - 1), so N processes or machines
        /// share a shot.
        #[arg(long, value_name = "K/N", value_parser = render::parse_shard, requires = "frames")]
        shard: Option<render::Shard>,
        /// Do not render a frame whose output file already exists (say so
        /// instead); a rerun after a failure renders only what is missing.
        #[arg(long)]
        skip_existing: bool,
        /// Directory assets may be read from (default: the scene's directory,
        /// or its `root` key).
        #[arg(long)]
        root: Option<PathBuf>,
        /// No progress bar or summary.
        #[arg(long, short)]
        quiet: bool,
        /// Render on the GPU (wgpu, any adapter it finds) with the emitted
        /// WGSL instead of the interpreter; f32 only.
        #[arg(long)]
        gpu: bool,
        /// With --gpu: print each frame's time on the device (timestamp
        /// queries, where the adapter has them), its wall time and the time
        /// spent making the pipeline.
        #[arg(long, requires = "gpu")]
        timing: bool,
        /// How each pixel's footprint filters the surfaces: `off` (point
        /// samples), `footprint` (the filtering built-ins take it) or
        /// `bandlimit` (also every nonlinear function of a value that
        /// varies over it; docs/language.md, "Filtering").
        #[arg(long, default_value = "footprint", value_parser = filter_parser())]
        filter: Filter,
        #[arg(long, value_enum, default_value = "auto")]
        color: ColorChoice,
    },
    /// Measure error against run time for each way of rendering a scene:
    /// supersampling, analytic filtering, f32/f64, specialization; writes
    /// report.csv, report.md and report.svg.
    #[command(after_help = report::AFTER_HELP)]
    Report {
        /// The scene file (TOML, see docs/scenes.md).
        scene: PathBuf,
        /// Output directory (also holds the cached reference).
        #[arg(short, long, default_value = "report")]
        output: PathBuf,
        /// Image size WIDTHxHEIGHT (default: the scene's).
        #[arg(long, value_parser = render::parse_size)]
        size: Option<(u32, u32)>,
        /// Highest samples per pixel of the supersampling levels.
        #[arg(long, default_value_t = 256)]
        max_spp: u32,
        /// Only these strategies (comma-separated; see below).
        #[arg(long, value_delimiter = ',')]
        strategies: Option<Vec<String>>,
        /// Cap on the reference's samples per pixel.
        #[arg(long, default_value_t = 4096)]
        reference_spp: u32,
        /// The reference has converged when the RMSE between two successive
        /// estimates (linear radiance) is below this.
        #[arg(long, default_value_t = 2e-3)]
        reference_tol: f64,
        /// Timed runs per setting (the median and min..max are reported).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Directory assets may be read from (default: the scene's directory,
        /// or its `root` key).
        #[arg(long)]
        root: Option<PathBuf>,
        /// No progress bar or summary.
        #[arg(long, short)]
        quiet: bool,
        /// The filter of the `filtered` strategies and `gpu` (see below).
        #[arg(long, default_value = "footprint", value_parser = filter_parser())]
        filter: Filter,
        #[arg(long, value_enum, default_value = "auto")]
        color: ColorChoice,
    },
    /// Preview a scene (or a .shade file on a default scene) live in the
    /// browser with WebGPU; recompiles on every change.
    #[command(after_help = serve::AFTER_HELP)]
    Serve {
        /// A scene (TOML) or a .shade file (default: the built-in scene).
        input: Option<PathBuf>,
        /// The port (0 picks a free one).
        #[arg(long, default_value_t = 8000)]
        port: u16,
        /// The address to listen on (default 127.0.0.1, this machine only).
        #[arg(long)]
        host: Option<String>,
        /// Open the page in the default browser.
        #[arg(long)]
        open: bool,
        /// Samples per pixel the page accumulates (rounded up to a square).
        #[arg(long, default_value_t = 64, value_parser = render::parse_spp)]
        spp: u32,
        /// Image size WIDTHxHEIGHT (default: the scene's).
        #[arg(long, value_parser = render::parse_size)]
        size: Option<(u32, u32)>,
        /// Directory assets may be read from (default: the scene's
        /// directory or its `root` key; a .shade file's directory).
        #[arg(long)]
        root: Option<PathBuf>,
    },
    /// Evaluate an expression at points read from standard input, one line
    /// per point, and print one result per line (shortest round-trip form).
    ///
    /// Each input line holds the numbers of the --columns, in order (by
    /// default `x y z` of P). Globals not given take the values of a point
    /// on a plane facing +z seen from +z, with no footprint.
    #[command(
        after_help = "Examples:\n  echo '0.5 0.5 0.5' | shadec eval 'noise(P)' --precision f64\n  shadec eval 'marble()' --import examples/shaders/marble.shade --columns P,N < points.txt"
    )]
    Eval {
        /// The expression, e.g. 'noise(P * 4.0)' or 'marble(scale: 2.0)'.
        expr: String,
        /// f64 (the accuracy reference) or f32 (what the GPU computes).
        #[arg(long, value_enum, default_value = "f64")]
        precision: Precision,
        /// A .shade file whose functions and surfaces the expression may call.
        #[arg(long = "import")]
        imports: Vec<String>,
        /// The globals each input line sets, in order: P Po N Ng uv T B I
        /// time dPdx dPdy duvdx duvdy (vectors take 3 numbers, uv 2, time 1).
        #[arg(long, value_delimiter = ',', default_value = "P")]
        columns: Vec<String>,
        /// A point light `x,y,z,r,g,b` (radiant intensity); repeatable.
        /// Without one, a white light of intensity 1 sits at (0, 0, 10).
        #[arg(long = "light", value_delimiter = ',', num_args = 1, action = clap::ArgAction::Append)]
        lights: Vec<f64>,
        /// Ambient radiance `r,g,b`, multiplied by each material's ka.
        #[arg(long, value_delimiter = ',', default_value = "0,0,0")]
        ambient: Vec<f64>,
        /// Directory the imports (and what they import) may be read from
        /// (default: the current directory).
        #[arg(long)]
        root: Option<PathBuf>,
        /// `bandlimit` gives each nonlinear function's mean over the
        /// footprint that the dPdx/dPdy columns describe (docs/language.md,
        /// "Filtering").
        #[arg(long, default_value = "footprint", value_parser = filter_parser())]
        filter: Filter,
        #[arg(long, value_enum, default_value = "auto")]
        color: ColorChoice,
    },
    /// Check .shade files and report every error and warning.
    Check {
        /// Files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// How to print diagnostics.
        #[arg(long, value_enum, default_value = "human")]
        format: Format,
        /// Treat warnings as errors (exit 1 when there are any).
        #[arg(long)]
        deny_warnings: bool,
        /// Directory imports and textures may be read from (default: the
        /// current directory, or the file's own when it lies outside).
        #[arg(long)]
        root: Option<PathBuf>,
        /// Colour the human output.
        #[arg(long, value_enum, default_value = "auto")]
        color: ColorChoice,
    },
    /// Compile surfaces to WGSL (or SPIR-V, GLSL, MSL, HLSL) through naga.
    #[command(after_help = compile::AFTER_HELP)]
    Compile {
        file: PathBuf,
        /// Output file (`-` or none: standard output).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Only this surface (repeatable; default: every surface, or with
        /// --scene every surface the scene's objects wear).
        #[arg(long = "surface")]
        surfaces: Vec<String>,
        /// Specialize for a scene (TOML): parameters on which all objects
        /// wearing a surface agree are folded into the code, surfaces the
        /// scene does not use are left out.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Directory the file's imports and textures, and the scene's assets,
        /// may be read from (default: the current directory, or the file's
        /// own when it lies outside; for the scene, its directory or its
        /// `root` key).
        #[arg(long)]
        root: Option<PathBuf>,
        /// Samples per pixel the scene will be rendered with: with --scene,
        /// octave counts are clamped to what the footprints of such a render
        /// resolve (more samples, smaller footprints, more octaves).
        #[arg(long, default_value_t = 1, requires = "scene")]
        spp: u32,
        /// Fix a parameter: NAME=VALUE with VALUE `0.5`, `3`, `true` or
        /// `1,0.5,0.2` (repeatable); it is folded into the code and leaves
        /// the uniform block.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        sets: Vec<String>,
        #[arg(long, value_enum, default_value = "wgsl")]
        target: compile::TargetArg,
        /// Entry points to add (GLSL needs one: `none` gives `compute` there).
        #[arg(long, value_enum, default_value = "none")]
        entry: compile::EntryArg,
        /// Where fragment entries take the pixel footprint from: the quad's
        /// derivatives (filtering), or none (point sampling, as `render`
        /// without filtering).
        #[arg(long, value_enum, default_value = "derivatives")]
        footprint: compile::FootprintArg,
        /// `bandlimit` emits the band-limited surfaces (each nonlinear
        /// function smoothed over the footprint); `off` point samples
        /// (fragment entries take a zero footprint).
        #[arg(long, default_value = "footprint", value_parser = filter_parser())]
        filter: Filter,
        /// Print per surface: nodes, built-in functions, bindings, WGSL bytes
        /// (on stderr); with --scene or --set, before and after specializing.
        #[arg(long)]
        stats: bool,
        #[arg(long, value_enum, default_value = "auto")]
        color: ColorChoice,
    },
    /// Bake a normal map: the normals of a detailed mesh, stored in the uv
    /// layout of a simplified one.
    #[command(after_help = bake::AFTER_HELP)]
    BakeNormals(bake::BakeArgs),
    /// Run every built-in and example surface on extreme and stiff inputs
    /// and compare f32 (and, with --gpu, the GPU) with the f64 interpreter.
    #[command(after_help = stress::AFTER_HELP)]
    Stress {
        /// Also run the emitted WGSL on a wgpu adapter.
        #[arg(long)]
        gpu: bool,
        /// One JSON object per case and line on stdout.
        #[arg(long)]
        json: bool,
        /// Directory of the example surfaces.
        #[arg(long, default_value = "examples/shaders")]
        examples: PathBuf,
    },
    /// Run the language server on standard input and output (see
    /// docs/editors.md).
    Lsp,
    /// Print the typed shade tree of each surface of a file.
    Tree {
        file: PathBuf,
        /// Only this surface.
        #[arg(long)]
        surface: Option<String>,
        /// Show the tree after derivative expansion (the footprints that
        /// filtering built-ins receive).
        #[arg(long)]
        expanded: bool,
        /// With --expanded: expand for this filter (`bandlimit` shows the
        /// smoothing rules in place).
        #[arg(long, default_value = "footprint", value_parser = filter_parser(), requires = "expanded")]
        filter: Filter,
        /// Directory imports and textures may be read from (default: the
        /// current directory, or the file's own when it lies outside).
        #[arg(long)]
        root: Option<PathBuf>,
        #[arg(long, value_enum, default_value = "auto")]
        color: ColorChoice,
    },
    /// Describe a file's surfaces for a host: parameters (types, uniform
    /// layout, defaults, metadata, docs), texture slots, bindings, entry
    /// points, globals and built-ins.
    #[command(after_help = info::AFTER_HELP)]
    Info {
        file: PathBuf,
        /// Only this surface.
        #[arg(long)]
        surface: Option<String>,
        #[arg(long, value_enum, default_value = "human")]
        format: info::InfoFormat,
        /// Directory imports may be read from (default: the current
        /// directory, or the file's own when it lies outside).
        #[arg(long)]
        root: Option<PathBuf>,
        /// Colour of the diagnostics on stderr.
        #[arg(long, value_enum, default_value = "auto")]
        color: ColorChoice,
    },
}

/// What happens when shadec cannot write to its standard output or error
/// (a closed pipe, `2>&-`): it stops quietly with exit status 2, the code
/// of I/O problems, instead of a panic's 101. A write past a file-size
/// limit (`ulimit -f`) fails as an error the command reports, instead of
/// killing the process (SIGXFSZ is ignored).
fn quiet_on_closed_streams() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to "ignore" at start-up, before
    // any thread exists; no handler code runs.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to std") {
            std::process::exit(2);
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    quiet_on_closed_streams();
    let cli = Cli::parse();
    match cli.command {
        Command::Render {
            scene,
            output,
            spp,
            size,
            precision,
            time,
            frames,
            fps,
            shard,
            skip_existing,
            root,
            quiet,
            gpu,
            timing,
            filter,
            color,
        } => render::run(&render::RenderArgs {
            scene,
            output,
            spp,
            size,
            f64: precision == Precision::F64,
            time,
            frames,
            fps,
            shard: shard.unwrap_or(render::Shard::ALL),
            skip_existing,
            root,
            quiet,
            gpu,
            timing,
            filter,
            color: use_color(color),
        }),
        Command::Report {
            scene,
            output,
            size,
            max_spp,
            strategies,
            reference_spp,
            reference_tol,
            repeats,
            root,
            quiet,
            filter,
            color,
        } => report::run(&report::ReportArgs {
            scene,
            out: output,
            size,
            max_spp,
            strategies,
            reference_spp,
            reference_tol,
            repeats,
            root,
            quiet,
            color: use_color(color),
            filter,
        }),
        Command::Eval { expr, precision, imports, columns, lights, ambient, root, filter, color } => {
            eval_command(expr, precision, imports, columns, lights, ambient, root, filter, color)
        }
        Command::Check { files, format, deny_warnings, root, color } => {
            check(&files, format, deny_warnings, root.as_deref(), color)
        }
        Command::Compile {
            file,
            output,
            surfaces,
            scene,
            root,
            spp,
            sets,
            target,
            entry,
            footprint,
            filter,
            stats,
            color,
        } => compile::run(compile::Args {
            file,
            output,
            surfaces,
            scene,
            root,
            spp,
            sets,
            target,
            entry,
            footprint,
            filter,
            stats,
            color: use_color(color),
        }),
        Command::Serve { input, port, host, open, spp, size, root } => {
            serve::run(&serve::ServeArgs { input, host, port, open, spp, size, root })
        }
        Command::BakeNormals(args) => bake::run(&args),
        Command::Stress { gpu, json, examples } => stress::run(gpu, json, &examples),
        Command::Tree { file, surface, expanded, filter, root, color } => {
            tree(&file, surface.as_deref(), expanded.then_some(filter), root.as_deref(), color)
        }
        Command::Info { file, surface, format, root, color } => {
            info::run(&file, surface.as_deref(), format, root.as_deref(), use_color(color))
        }
        Command::Lsp => match shade_lsp::run_stdio() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
    }
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum Precision {
    F32,
    F64,
}

fn eval_command(
    expr: String,
    precision: Precision,
    imports: Vec<String>,
    columns: Vec<String>,
    lights: Vec<f64>,
    ambient: Vec<f64>,
    root: Option<PathBuf>,
    filter: Filter,
    color: ColorChoice,
) -> ExitCode {
    let mut cols = Vec::new();
    for c in &columns {
        match eval::Column::parse(c.trim()) {
            Some(col) => cols.push(col),
            None => {
                eprintln!("error: unknown column `{c}` (known: {})", eval::Column::names().join(" "));
                return ExitCode::from(2);
            }
        }
    }
    if lights.len() % 6 != 0 {
        eprintln!("error: --light takes six numbers `x,y,z,r,g,b`");
        return ExitCode::from(2);
    }
    let mut lights: Vec<[f64; 6]> = lights.chunks(6).map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]]).collect();
    if lights.is_empty() {
        lights.push([0.0, 0.0, 10.0, 1.0, 1.0, 1.0]);
    }
    if ambient.len() != 3 {
        eprintln!("error: --ambient takes three numbers `r,g,b`");
        return ExitCode::from(2);
    }
    let args = eval::EvalArgs {
        expr,
        f64: precision == Precision::F64,
        imports,
        columns: cols,
        lights,
        ambient: [ambient[0], ambient[1], ambient[2]],
        root,
        color: use_color(color),
        filter,
    };
    eval::run(&args)
}

/// `--filter`: one of [`Filter::names`].
pub fn filter_parser() -> impl clap::builder::TypedValueParser<Value = Filter> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(Filter::names())
        .map(|s: String| Filter::parse(&s).expect("a possible value is a filter's name"))
}

fn use_color(choice: ColorChoice) -> bool {
    match choice {
        ColorChoice::Always => true,
        ColorChoice::Never => false,
        ColorChoice::Auto => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
    }
}

/// The asset root of a command that reads the `.shade` file `path`:
/// `--root` when given, else [`Sandbox::for_file`].
fn sandbox_for(path: &Path, root: Option<&Path>) -> Sandbox {
    match root {
        Some(r) => Sandbox::new(r),
        None => Sandbox::for_file(path),
    }
}

/// Reads and checks one root file; `Err` is an I/O problem (exit 2).
/// Its imports and texture defaults are confined to the asset root.
fn load(path: &Path, root: Option<&Path>) -> Result<Checked, String> {
    let text = shade_check::sandbox::read_source(path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let name = path.display().to_string();
    let sandbox = sandbox_for(path, root);
    let mut checked = shade_check::check_source(&name, path, text, &mut SandboxLoader { sandbox: &sandbox });
    shade_check::sandbox::confine_textures(&mut checked, &sandbox);
    Ok(checked)
}

fn report(checked: &Checked, format: Format, color: bool) {
    match format {
        Format::Human => {
            let text = shade_diag::render(&checked.diagnostics, &checked.sources, color);
            eprint!("{text}");
        }
        Format::Json => {
            let stdout = std::io::stdout();
            let mut out = stdout.lock();
            for d in &checked.diagnostics {
                let _ = writeln!(out, "{}", shade_diag::to_json(d, &checked.sources));
            }
        }
    }
}

fn check(files: &[PathBuf], format: Format, deny_warnings: bool, root: Option<&Path>, color: ColorChoice) -> ExitCode {
    let color = use_color(color);
    let mut failed = false;
    let mut io_error = false;
    let (mut errors, mut warnings) = (0, 0);
    // Files that share an asset root are checked together, so that a file
    // imported by several of them is read and checked once.
    let mut groups: Vec<(Sandbox, Vec<(String, PathBuf, String)>)> = Vec::new();
    for path in files {
        let text = match shade_check::sandbox::read_source(path) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: cannot read `{}`: {e}", path.display());
                io_error = true;
                continue;
            }
        };
        if path.extension().is_some_and(|x| x == "toml") {
            // A scene: loaded as `render` would (its shaders, textures and
            // meshes), every problem reported, nothing rendered.
            let (e, w) = check_scene(path, &text, root, format, color);
            errors += e;
            warnings += w;
            failed |= e > 0 || (deny_warnings && w > 0);
            continue;
        }
        let sandbox = sandbox_for(path, root);
        let root_file = (path.display().to_string(), path.clone(), text);
        match groups.iter_mut().find(|(s, _)| s.root() == sandbox.root()) {
            Some((_, roots)) => roots.push(root_file),
            None => groups.push((sandbox, vec![root_file])),
        }
    }
    for (sandbox, roots) in groups {
        let mut checked = shade_check::check_sources(roots, &mut SandboxLoader { sandbox: &sandbox });
        shade_check::sandbox::confine_textures(&mut checked, &sandbox);
        report(&checked, format, color);
        let e = checked.diagnostics.iter().filter(|d| d.severity == Severity::Error).count();
        let w = checked.diagnostics.len() - e;
        errors += e;
        warnings += w;
        if e > 0 || (deny_warnings && w > 0) {
            failed = true;
        }
    }
    if format == Format::Human && (errors > 0 || warnings > 0) {
        eprintln!("{} file(s) checked: {errors} error(s), {warnings} warning(s)", files.len());
    }
    if io_error {
        ExitCode::from(2)
    } else if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

/// `shadec check scene.toml`: the scene's errors and warnings; returns
/// their counts.
fn check_scene(path: &Path, text: &str, root: Option<&Path>, format: Format, color: bool) -> (usize, usize) {
    let groups = match shade_render::load_scene(path, text, root) {
        Ok(scene) => scene.warnings,
        Err(e) => e.groups,
    };
    let (mut errors, mut warnings) = (0, 0);
    for (diagnostics, sources) in &groups {
        match format {
            Format::Human => eprint!("{}", shade_diag::render(diagnostics, sources, color)),
            Format::Json => {
                let stdout = std::io::stdout();
                let mut out = stdout.lock();
                for d in diagnostics {
                    let _ = writeln!(out, "{}", shade_diag::to_json(d, sources));
                }
            }
        }
        let e = diagnostics.iter().filter(|d| d.severity == Severity::Error).count();
        errors += e;
        warnings += diagnostics.len() - e;
    }
    (errors, warnings)
}

/// `expanded`: expand each tree for that filter first.
fn tree(
    path: &Path,
    surface: Option<&str>,
    expanded: Option<Filter>,
    root: Option<&Path>,
    color: ColorChoice,
) -> ExitCode {
    let checked = match load(path, root) {
        Ok(c) => c,
        Err(msg) => {
            eprintln!("error: {msg}");
            return ExitCode::from(2);
        }
    };
    report(&checked, Format::Human, use_color(color));
    if checked.has_errors() {
        return ExitCode::from(1);
    }
    let trees: Vec<_> = checked.program.surfaces.iter().filter(|s| surface.is_none_or(|n| s.name == n)).collect();
    if trees.is_empty() {
        match surface {
            Some(name) => {
                let names: Vec<&str> = checked.program.surfaces.iter().map(|s| s.name.as_str()).collect();
                eprintln!("error: no surface `{name}` in `{}` (it has: {})", path.display(), names.join(", "));
                return ExitCode::from(2);
            }
            None => {
                eprintln!("error: `{}` defines no surface that can be shaded on its own", path.display());
                return ExitCode::from(1);
            }
        }
    }
    let mut out = std::io::stdout().lock();
    for t in trees {
        let t = match expanded {
            Some(filter) => shade_ir::deriv::expand_filtered(t, filter),
            None => t.clone(),
        };
        let _ = write!(out, "{}", shade_ir::print::print_tree(&t, Some(&checked.sources)));
    }
    ExitCode::SUCCESS
}
