//! `shadec compile`: surfaces to WGSL (or SPIR-V, GLSL, MSL, HLSL) through
//! the shade-wgsl back end.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;
use shade_ir::{Constant, Program, Type};

pub const AFTER_HELP: &str = "\
Examples:
  shadec compile examples/shaders/marble.shade -o marble.wgsl
  shadec compile bricks.shade --surface bricks --entry compute --stats
  shadec compile marble.shade --set scale=4 --set stone=0.9,0.9,0.85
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

pub struct Args {
    pub file: PathBuf,
    pub output: Option<PathBuf>,
    pub surfaces: Vec<String>,
    pub sets: Vec<String>,
    pub target: TargetArg,
    pub entry: EntryArg,
    pub stats: bool,
    pub color: bool,
}

pub fn run(args: Args) -> ExitCode {
    let checked = match crate::load(&args.file) {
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
    let mut program = checked.program.clone();
    if program.surfaces.is_empty() {
        eprintln!("error: `{}` defines no surface that can be shaded on its own", args.file.display());
        return ExitCode::from(1);
    }
    let selected: Vec<String> = if args.surfaces.is_empty() {
        program.surfaces.iter().map(|s| s.name.clone()).collect()
    } else {
        args.surfaces.clone()
    };
    for name in &selected {
        if program.surface(name).is_none() {
            let names: Vec<&str> = program.surfaces.iter().map(|s| s.name.as_str()).collect();
            eprintln!("error: no surface `{name}` in `{}` (it has: {})", args.file.display(), names.join(", "));
            return ExitCode::from(2);
        }
    }
    for set in &args.sets {
        if let Err(msg) = apply_set(&mut program, &selected, set) {
            eprintln!("error: --set {set}: {msg}");
            return ExitCode::from(2);
        }
    }
    let options = shade_wgsl::Options {
        surfaces: (!args.surfaces.is_empty()).then(|| args.surfaces.clone()),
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
    };
    let out = match shade_wgsl::compile(&program, &options) {
        Ok(out) => out,
        Err(e @ shade_wgsl::Error::Internal { .. }) => {
            eprintln!("error: {e}");
            return ExitCode::from(3);
        }
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if let Err(msg) = write_output(args.output.as_deref(), out.code.as_bytes()) {
        eprintln!("error: {msg}");
        return ExitCode::from(2);
    }
    if args.stats {
        eprint!("{}", stats_text(&out));
    }
    ExitCode::SUCCESS
}

fn write_output(path: Option<&Path>, bytes: &[u8]) -> Result<(), String> {
    match path {
        None => write_stdout(bytes),
        Some(p) if p.as_os_str() == "-" => write_stdout(bytes),
        Some(p) => std::fs::write(p, bytes).map_err(|e| format!("cannot write `{}`: {e}", p.display())),
    }
}

fn write_stdout(bytes: &[u8]) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    out.write_all(bytes).and_then(|_| out.flush()).map_err(|e| format!("cannot write to standard output: {e}"))
}

/// One line per surface: nodes, built-in functions, bindings, WGSL bytes.
pub fn stats_text(out: &shade_wgsl::Output) -> String {
    let mut s = String::new();
    for st in &out.surfaces {
        s.push_str(&format!(
            "{}: {} nodes, {} built-in functions, {} bindings, {} bytes of WGSL\n",
            st.name,
            st.nodes,
            st.functions,
            st.bindings.len(),
            st.bytes
        ));
    }
    s
}

/// `--set name=value`: replaces the default of parameter `name` in every
/// selected surface that has one (it stays a uniform).
fn apply_set(program: &mut Program, selected: &[String], set: &str) -> Result<(), String> {
    let (name, value) = set.split_once('=').ok_or("expected NAME=VALUE")?;
    let (name, value) = (name.trim(), value.trim());
    let mut found = false;
    for tree in program.surfaces.iter_mut().filter(|t| selected.contains(&t.name)) {
        for p in tree.params.iter_mut().filter(|p| p.name == name) {
            p.default = parse_value(value, p.ty).map_err(|m| format!("`{name}` is a {}: {m}", p.ty))?;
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
            format!("no parameter `{name}` (there are: {})", names.join(", "))
        })
    }
}

/// A literal of type `ty`: `true`/`false`, an integer, a number, or a
/// comma-separated vector (one number is repeated in every component).
pub fn parse_value(text: &str, ty: Type) -> Result<Constant, String> {
    let number = |t: &str| -> Result<f64, String> {
        let x: f64 = t.trim().parse().map_err(|_| format!("`{}` is not a number", t.trim()))?;
        if x.is_finite() && (x as f32).is_finite() {
            Ok(x)
        } else {
            Err(format!("`{}` is not a finite 32-bit float", t.trim()))
        }
    };
    match ty {
        Type::Bool => match text {
            "true" => Ok(Constant::Bool(true)),
            "false" => Ok(Constant::Bool(false)),
            _ => Err(format!("expected `true` or `false`, found `{text}`")),
        },
        Type::Int => text.parse::<i32>().map(Constant::Int).map_err(|_| format!("`{text}` is not an int")),
        Type::Float => number(text).map(Constant::Float),
        t if t.is_vector() => {
            let parts: Vec<&str> = text.split(',').collect();
            let comps: Vec<f64> = parts.iter().map(|p| number(p)).collect::<Result<_, _>>()?;
            let n = t.width();
            match comps.len() {
                1 => Ok(Constant::from_components(t, &vec![comps[0]; n])),
                k if k == n => Ok(Constant::from_components(t, &comps)),
                k => Err(format!("expected {n} components, found {k}")),
            }
        }
        other => Err(format!("parameters of type {other} cannot be set")),
    }
}
