//! `shadec compile`: surfaces to WGSL (or SPIR-V, GLSL, MSL, HLSL) through
//! the shade-wgsl back end.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;
use shade_ir::{Constant, Program};

pub const AFTER_HELP: &str = "\
Examples:
  shadec compile examples/shaders/marble.shade -o marble.wgsl
  shadec compile bricks.shade --surface bricks --entry compute --stats
  shadec compile marble.shade --set scale=4 --set stone=0.9,0.9,0.85
  shadec compile examples/shaders/bricks.shade --scene examples/scenes/bricks.toml --stats
  shadec compile marble.shade --target spirv --entry fragment -o marble.spv

The interface (structs, groups, bindings, byte layouts) is described in
docs/wgsl-interface.md. Exit status: 0 on success, 1 when the file has
errors, 2 for usage or I/O problems, 3 for an internal compiler error.";

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum TargetArg {
    Wgsl,
    Spirv,
    Glsl,
    Msl,
    Hlsl,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum EntryArg {
    /// Only the functions `shade_<surface>`.
    None,
    /// A `@compute @workgroup_size(64)` entry per surface over arrays of
    /// ShadeInput and vec4 results.
    Compute,
    /// A `@fragment` entry per surface taking the interpolated FragmentInput.
    Fragment,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum FootprintArg {
    /// `dpdx`/`dpdy` of the interpolated position and uv.
    Derivatives,
    /// None: every built-in point samples.
    Zero,
}

pub struct Args {
    pub file: PathBuf,
    pub output: Option<PathBuf>,
    pub surfaces: Vec<String>,
    pub scene: Option<PathBuf>,
    pub root: Option<PathBuf>,
    pub spp: u32,
    pub sets: Vec<String>,
    pub target: TargetArg,
    pub entry: EntryArg,
    pub footprint: FootprintArg,
    /// `bandlimit` emits the band-limited surfaces; `off` sets the fragment
    /// entries' footprint to zero.
    pub filter: shade_ir::Filter,
    pub stats: bool,
    pub color: bool,
}

pub fn run(args: Args) -> ExitCode {
    let checked = match crate::load(&args.file, args.root.as_deref()) {
        Ok(c) => c,
        Err(msg) => {
            eprintln!("error: {msg}");
            return ExitCode::from(2);
        }
    };
    crate::report(&checked, crate::Format::Human, args.color);
    if checked.has_errors() {
        return ExitCode::from(1);
    }
    let program = checked.program.clone();
    if program.surfaces.is_empty() {
        eprintln!("error: `{}` defines no surface that can be shaded on its own", args.file.display());
        return ExitCode::from(1);
    }
    for name in &args.surfaces {
        if program.surface(name).is_none() {
            let names: Vec<&str> = program.surfaces.iter().map(|s| s.name.as_str()).collect();
            eprintln!("error: no surface `{name}` in `{}` (it has: {})", args.file.display(), names.join(", "));
            return ExitCode::from(2);
        }
    }
    // What the scene (if any) fixes: per surface of the file it uses, the
    // parameters on whose values all its objects agree.
    let mut fixed: Vec<Vec<Option<Constant>>> = program.surfaces.iter().map(|t| vec![None; t.params.len()]).collect();
    let mut selected: Vec<String> = args.surfaces.clone();
    let mut octave_caps: Vec<Option<i32>> = vec![None; program.surfaces.len()];
    if let Some(scene) = &args.scene {
        match scene_uses(&args.file, scene, args.root.as_deref(), args.spp, &program, args.color) {
            Ok((uses, caps)) => {
                octave_caps = caps;
                if uses.iter().all(|u| u.is_none()) {
                    eprintln!("error: no object of `{}` wears a surface of `{}`", scene.display(), args.file.display());
                    return ExitCode::from(1);
                }
                for (k, u) in uses.into_iter().enumerate() {
                    if let Some(values) = u {
                        fixed[k] = values;
                        if args.surfaces.is_empty() {
                            selected.push(program.surfaces[k].name.clone());
                        }
                    }
                }
            }
            Err(code) => return code,
        }
    } else if selected.is_empty() {
        selected = program.surfaces.iter().map(|s| s.name.clone()).collect();
    }
    let mut warnings = Vec::new();
    for set in &args.sets {
        if let Err(msg) = apply_set(&program, &selected, &mut fixed, set, &mut warnings) {
            eprintln!("error: --set {set}: {msg}");
            return ExitCode::from(2);
        }
    }
    eprint!("{}", shade_diag::render(&warnings, &checked.sources, args.color));
    let specializing = args.scene.is_some() || !args.sets.is_empty();
    let mut special = Program { surfaces: Vec::new() };
    let mut spec_stats = Vec::new();
    let mut errors = Vec::new();
    for name in &selected {
        let k = program.surfaces.iter().position(|t| &t.name == name).expect("selected surfaces exist");
        let tree = &program.surfaces[k];
        if !specializing {
            special.surfaces.push(tree.clone());
            continue;
        }
        let spec = shade_opt::Specialization { fixed: fixed[k].clone(), max_octaves: octave_caps[k] };
        match shade_opt::specialize(tree, &spec) {
            Ok((t, st)) => {
                special.surfaces.push(t);
                spec_stats.push(st);
            }
            Err(diags) => errors.extend(diags),
        }
    }
    if !errors.is_empty() {
        eprint!("{}", shade_diag::render(&errors, &checked.sources, args.color));
        return ExitCode::from(1);
    }
    let options = shade_wgsl::Options {
        surfaces: Some(selected.clone()),
        target: match args.target {
            TargetArg::Wgsl => shade_wgsl::Target::Wgsl,
            TargetArg::Spirv => shade_wgsl::Target::SpirV,
            TargetArg::Glsl => shade_wgsl::Target::Glsl,
            TargetArg::Msl => shade_wgsl::Target::Msl,
            TargetArg::Hlsl => shade_wgsl::Target::Hlsl,
        },
        entry: match args.entry {
            EntryArg::None => shade_wgsl::Entry::None,
            EntryArg::Compute => shade_wgsl::Entry::Compute,
            EntryArg::Fragment => shade_wgsl::Entry::Fragment,
        },
        footprint: match (args.footprint, args.filter) {
            (FootprintArg::Zero, _) | (_, shade_ir::Filter::Off) => shade_wgsl::Footprint::Zero,
            (FootprintArg::Derivatives, _) => shade_wgsl::Footprint::Derivatives,
        },
        filter: args.filter,
        ..Default::default()
    };
    let out = match compile_or_report(&special, &options) {
        Ok(out) => out,
        Err(code) => return code,
    };
    if let Err(msg) =
        write_output(args.output.as_deref(), out.code.as_bytes(), &checked.sources.paths().collect::<Vec<_>>())
    {
        eprintln!("error: {msg}");
        return ExitCode::from(2);
    }
    if args.stats {
        if specializing {
            // The same surfaces, every parameter a uniform: what the scene saved.
            let plain = match compile_or_report(&program, &options) {
                Ok(out) => out,
                Err(code) => return code,
            };
            let sizes = (shade_wgsl::surface_bytes(&program, &options), shade_wgsl::surface_bytes(&special, &options));
            let (Ok(plain_bytes), Ok(bytes)) = sizes else {
                eprintln!("error: internal compiler error: a surface does not compile alone");
                return ExitCode::from(3);
            };
            eprint!("{}", stats_comparison(&plain, &out, &plain_bytes, &bytes, &spec_stats));
        } else {
            let Ok(bytes) = shade_wgsl::surface_bytes(&special, &options) else {
                eprintln!("error: internal compiler error: a surface does not compile alone");
                return ExitCode::from(3);
            };
            eprint!("{}", stats_text(&out, &bytes));
        }
    }
    ExitCode::SUCCESS
}

fn compile_or_report(program: &Program, options: &shade_wgsl::Options) -> Result<shade_wgsl::Output, ExitCode> {
    match shade_wgsl::compile(program, options) {
        Ok(out) => Ok(out),
        Err(e @ shade_wgsl::Error::Internal { .. }) => {
            eprintln!("error: {e}");
            Err(ExitCode::from(3))
        }
        Err(e) => {
            eprintln!("error: {e}");
            Err(ExitCode::from(2))
        }
    }
}

/// Fixed parameter values per surface of `program`, in order: `None` when
/// no object of the scene wears it, else per parameter the value every such
/// object gives it (`None` where they differ: it stays a uniform). With
/// them, per surface, the most octaves its `fbm` calls take anywhere in a
/// render of the scene at its resolution and `spp` samples per pixel.
#[allow(clippy::type_complexity)]
fn scene_uses(
    file: &Path,
    scene: &Path,
    root: Option<&Path>,
    spp: u32,
    program: &Program,
    color: bool,
) -> Result<(Vec<Option<Vec<Option<Constant>>>>, Vec<Option<i32>>), ExitCode> {
    let text = std::fs::read_to_string(scene).map_err(|e| {
        eprintln!("error: cannot read `{}`: {e}", scene.display());
        ExitCode::from(2)
    })?;
    let loaded = shade_scene::load(scene, &text, root).map_err(|e| {
        eprint!("{}", e.render(color));
        ExitCode::from(1)
    })?;
    eprint!("{}", loaded.render_warnings(color));
    let canonical = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let file = canonical(file);
    let mut uses: Vec<Option<Vec<Option<Constant>>>> = vec![None; program.surfaces.len()];
    let mut caps: Vec<Option<i32>> = vec![None; program.surfaces.len()];
    let options = shade_render::RenderOptions { spp, ..Default::default() };
    let demand = shade_render::render::scene_octave_demand(&loaded, &options).map_err(|e| {
        eprint!("{}", e.render(color));
        ExitCode::from(1)
    })?;
    for (object, demand) in loaded.objects.iter().zip(demand).filter(|(o, _)| canonical(&o.shader) == file) {
        let name = &object.tree().name;
        let Some(k) = program.surfaces.iter().position(|t| &t.name == name) else { continue };
        // An object no sample hits needs no octaves (and keeps the others').
        if let Some(n) = demand {
            let n = n.ceil().clamp(0.0, 64.0) as i32;
            caps[k] = Some(caps[k].map_or(n, |c| c.max(n)));
        }
        let values: Vec<Option<Constant>> = object.params.iter().map(|c| Some(*c)).collect();
        uses[k] = Some(match uses[k].take() {
            None => values,
            Some(agreed) => agreed.into_iter().zip(values).map(|(a, b)| if a == b { a } else { None }).collect(),
        });
    }
    Ok((uses, caps))
}

/// Writes the module to `path` (atomically, never over one of `inputs`) or
/// to standard output.
fn write_output(path: Option<&Path>, bytes: &[u8], inputs: &[PathBuf]) -> Result<(), String> {
    match path {
        None => write_stdout(bytes),
        Some(p) if p.as_os_str() == "-" => write_stdout(bytes),
        Some(p) => crate::output::write_atomically(p, bytes, inputs),
    }
}

fn write_stdout(bytes: &[u8]) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    out.write_all(bytes).and_then(|_| out.flush()).map_err(|e| format!("cannot write to standard output: {e}"))
}

/// One line per surface: nodes, built-in functions, bindings, WGSL bytes
/// (`bytes`: of the surface alone, [`shade_wgsl::surface_bytes`]).
pub fn stats_text(out: &shade_wgsl::Output, bytes: &[usize]) -> String {
    let mut s = String::new();
    for (st, bytes) in out.surfaces.iter().zip(bytes) {
        s.push_str(&format!(
            "{}: {} nodes, {} built-in functions, {} bindings, {} bytes of WGSL\n",
            st.name,
            st.nodes,
            st.functions,
            st.bindings.len(),
            bytes
        ));
    }
    s
}

/// `--set name=value`: fixes parameter `name` of every selected surface
/// that has one to `value` (specialization folds it into the code).
fn apply_set(
    program: &Program,
    selected: &[String],
    fixed: &mut [Vec<Option<Constant>>],
    set: &str,
    warnings: &mut Vec<shade_diag::Diagnostic>,
) -> Result<(), String> {
    let (name, value) = set.split_once('=').ok_or("expected NAME=VALUE")?;
    let (name, value) = (name.trim(), value.trim());
    let mut found = false;
    for (k, tree) in program.surfaces.iter().enumerate().filter(|(_, t)| selected.contains(&t.name)) {
        for (i, p) in tree.params.iter().enumerate().filter(|(_, p)| p.name == name) {
            let article = if p.ty.name().starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
            let c = shade_opt::parse_param(value, p).map_err(|m| format!("`{name}` is {article} `{}`: {m}", p.ty))?;
            if let Some(w) = shade_check::range_warning(p, &c) {
                let range = w.with_primary(p.span, format!("`--set {set}`: the range is declared here"));
                if !warnings.contains(&range) {
                    warnings.push(range);
                }
            }
            fixed[k][i] = Some(c);
            found = true;
        }
    }
    if found {
        Ok(())
    } else {
        let mut names: Vec<&str> = program
            .surfaces
            .iter()
            .filter(|t| selected.contains(&t.name))
            .flat_map(|t| t.params.iter().map(|p| p.name.as_str()))
            .collect();
        names.sort_unstable();
        names.dedup();
        Err(if names.is_empty() {
            "the surface has no parameters".to_string()
        } else {
            match shade_diag::did_you_mean(name, names.iter().copied()) {
                Some(best) => {
                    format!("no parameter `{name}`: did you mean `{best}`? (there are: {})", names.join(", "))
                }
                None => format!("no parameter `{name}` (there are: {})", names.join(", ")),
            }
        })
    }
}

/// Per surface: what specialization left of the generic module.
pub fn stats_comparison(
    plain: &shade_wgsl::Output,
    special: &shade_wgsl::Output,
    plain_bytes: &[usize],
    special_bytes: &[usize],
    spec: &[shade_opt::Stats],
) -> String {
    let mut s = String::new();
    for (k, (a, b)) in plain.surfaces.iter().zip(&special.surfaces).enumerate() {
        let bytes = (plain_bytes.get(k).copied().unwrap_or(0), special_bytes.get(k).copied().unwrap_or(0));
        let params = spec.get(k).map(|st| (st.params_before, st.params_after)).unwrap_or_default();
        s.push_str(&format!(
            "{}: {} -> {} nodes, {} -> {} built-in functions, {} -> {} bindings, {} -> {} uniform parameters, {} -> {} bytes of WGSL\n",
            a.name,
            a.nodes,
            b.nodes,
            a.functions,
            b.functions,
            a.bindings.len(),
            b.bindings.len(),
            params.0,
            params.1,
            bytes.0,
            bytes.1
        ));
    }
    for (a, st) in special.surfaces.iter().zip(spec) {
        if st.octaves_clamped > 0 {
            s.push_str(&format!(
                "{}: {} fbm call(s) clamped to the octaves the scene's footprints resolve\n",
                a.name, st.octaves_clamped
            ));
        }
    }
    s.push_str(&format!("module: {} -> {} bytes\n", plain.code.as_bytes().len(), special.code.as_bytes().len()));
    s
}
