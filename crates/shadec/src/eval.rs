//! `shadec eval`: evaluate an expression or a surface at points read from
//! standard input.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use shade_diag::Diagnostic;
pub use shade_eval::input::Column;
use shade_eval::input::parse_line;
use shade_eval::kernels::Real;
use shade_eval::kernels::vec::V3;
use shade_eval::textures::{TextureCache, default_paths};
use shade_eval::{Batch, Env, Light, Surface, Workspace};

/// A result as `eval` prints it: the shortest form that reads back to the
/// same value, in exponent form when that is shorter (`1e308`, not 309
/// digits).
pub fn format_value(plain: String, exponent: String) -> String {
    if exponent.len() < plain.len() { exponent } else { plain }
}

pub struct EvalArgs {
    pub expr: String,
    pub f64: bool,
    pub imports: Vec<String>,
    pub columns: Vec<Column>,
    pub lights: Vec<[f64; 6]>,
    pub ambient: [f64; 3],
    /// The asset root of the imports (default: the current directory).
    pub root: Option<std::path::PathBuf>,
    pub color: bool,
    /// `bandlimit` band-limits the expression over the footprint the
    /// dPdx/dPdy columns give.
    pub filter: shade_ir::Filter,
}

pub fn run(args: &EvalArgs) -> ExitCode {
    let sandbox = shade_check::Sandbox::new(args.root.as_deref().unwrap_or(std::path::Path::new(".")));
    let checked =
        shade_check::check_expression(&args.expr, &args.imports, &mut shade_check::SandboxLoader { sandbox: &sandbox });
    if checked.has_errors() {
        eprint!("{}", shade_diag::render(&checked.diagnostics, &checked.sources, args.color));
        return ExitCode::from(1);
    }
    let Some(tree) = checked.program.surfaces.first() else {
        eprintln!("error: the expression did not give a value");
        return ExitCode::from(1);
    };
    let surface = match Surface::with_filter(tree, args.filter) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: internal compiler error: {e}; please report it with the expression");
            return ExitCode::from(2);
        }
    };
    let mut cache = TextureCache::new();
    let textures = match cache.load_for(surface.tree(), &default_paths(surface.tree())) {
        Ok(t) => t,
        Err(errors) => {
            let diags: Vec<Diagnostic> = errors.iter().map(|e| e.to_diagnostic()).collect();
            eprint!("{}", shade_diag::render(&diags, &checked.sources, args.color));
            return ExitCode::from(1);
        }
    };
    if args.f64 { evaluate::<f64>(args, &surface, textures) } else { evaluate::<f32>(args, &surface, textures) }
}

fn evaluate<R: Real + std::fmt::LowerExp>(
    args: &EvalArgs,
    surface: &Surface,
    textures: Vec<shade_eval::SlotTextures>,
) -> ExitCode {
    let mut env: Env<R> = Env::defaults(surface.tree());
    env.textures = textures;
    env.lights = args
        .lights
        .iter()
        .map(|l| Light {
            position: V3::new(R::from_f64(l[0]), R::from_f64(l[1]), R::from_f64(l[2])),
            color: V3::new(R::from_f64(l[3]), R::from_f64(l[4]), R::from_f64(l[5])),
        })
        .collect();
    env.ambient = V3::new(R::from_f64(args.ambient[0]), R::from_f64(args.ambient[1]), R::from_f64(args.ambient[2]));
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut batch: Batch<R> = Batch::new();
    let mut ws = Workspace::new();
    let flush = |batch: &mut Batch<R>, ws: &mut Workspace<R>, out: &mut dyn Write| -> std::io::Result<()> {
        if batch.is_empty() {
            return Ok(());
        }
        let col = surface.eval(&env, batch, ws);
        for i in 0..batch.len() {
            let comps: Vec<String> = (0..col.width)
                .map(|c| {
                    let v = col.get(c, i, batch.len());
                    format_value(format!("{v}"), format!("{v:e}"))
                })
                .collect();
            writeln!(out, "{}", comps.join(" "))?;
        }
        batch.clear();
        Ok(())
    };
    for (lineno, line) in stdin.lock().lines().enumerate() {
        let line = match line {
            Ok(l) => l,
            Err(e) => {
                eprintln!("error: cannot read standard input: {e}");
                return ExitCode::from(2);
            }
        };
        let point = match parse_line::<R>(&line, &args.columns) {
            Ok(Some(p)) => p,
            Ok(None) => continue,
            Err(e) => {
                let _ = flush(&mut batch, &mut ws, &mut out);
                let _ = out.flush();
                eprintln!("error: line {}: {}", lineno + 1, e.message(&args.columns));
                return ExitCode::from(1);
            }
        };
        batch.push(&point);
        if batch.len() >= 256 && flush(&mut batch, &mut ws, &mut out).is_err() {
            return ExitCode::from(2);
        }
    }
    if flush(&mut batch, &mut ws, &mut out).is_err() || out.flush().is_err() {
        return ExitCode::from(2);
    }
    ExitCode::SUCCESS
}
