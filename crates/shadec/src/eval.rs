//! `shadec eval`: evaluate an expression or a surface at points read from
//! standard input.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use shade_diag::{Code, Diagnostic, Span};
use shade_eval::kernels::Real;
use shade_eval::kernels::vec::{V2, V3};
use shade_eval::textures::{TextureCache, default_paths};
use shade_eval::{Batch, Env, Light, ShadingPoint, Surface, Workspace};
use shade_ir::Global;

/// Which global a group of input columns sets: any global of the
/// shading point except the surface derivatives `dPdu` and `dPdv` (which
/// the renderer derives), named and sized as `shade_ir::Global` says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column(pub Global);

impl Column {
    pub fn parse(name: &str) -> Option<Column> {
        Global::from_name(name).filter(|g| !matches!(g, Global::DPdu | Global::DPdv)).map(Column)
    }
    /// Every column name, in the order of `Global::ALL`.
    pub fn names() -> Vec<&'static str> {
        Global::ALL.iter().filter(|g| Column::parse(g.name()).is_some()).map(|g| g.name()).collect()
    }
    pub fn name(self) -> &'static str {
        self.0.name()
    }
    fn width(self) -> usize {
        self.0.ty().width()
    }
}

/// One line of `eval` input: `None` for a blank or comment line, else the
/// `width` numbers it holds. A `#` starts a comment, also after numbers.
pub fn parse_line(line: &str, width: usize, names: &[&str]) -> Result<Option<Vec<f64>>, String> {
    let data = line.split('#').next().unwrap_or("").trim();
    if data.is_empty() {
        return Ok(None);
    }
    let mut values = Vec::with_capacity(width);
    for f in data.split_whitespace() {
        match f.parse::<f64>() {
            Ok(v) => values.push(v),
            Err(_) => return Err(format!("`{f}` is not a number")),
        }
    }
    if values.len() != width {
        return Err(format!("expected {width} numbers ({}), found {}", names.join(" "), values.len()));
    }
    Ok(Some(values))
}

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
}

fn set<R: Real>(p: &mut ShadingPoint<R>, col: Column, v: &[f64]) {
    let r = |k: usize| R::from_f64(v[k]);
    let v3 = || V3::new(r(0), r(1), r(2));
    let v2 = || V2::new(r(0), r(1));
    match col.0 {
        Global::P => {
            p.p = v3();
            p.po = v3();
        }
        Global::Po => p.po = v3(),
        Global::N => p.n = v3(),
        Global::Ng => p.ng = v3(),
        Global::Uv => p.uv = v2(),
        Global::T => p.t = v3(),
        Global::B => p.b = v3(),
        Global::I => p.i = v3(),
        Global::Time => p.time = r(0),
        Global::DPdx => p.dpdx = v3(),
        Global::DPdy => p.dpdy = v3(),
        Global::DUvdx => p.duvdx = v2(),
        Global::DUvdy => p.duvdy = v2(),
        Global::DPdu => p.dpdu = v3(),
        Global::DPdv => p.dpdv = v3(),
    }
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
    let surface = match Surface::new(tree) {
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
            let diags: Vec<Diagnostic> = errors.iter().map(texture_diagnostic).collect();
            eprint!("{}", shade_diag::render(&diags, &checked.sources, args.color));
            return ExitCode::from(1);
        }
    };
    if args.f64 { evaluate::<f64>(args, &surface, textures) } else { evaluate::<f32>(args, &surface, textures) }
}

/// A texture that could not be loaded, as a diagnostic at the `.shade`
/// location that named it.
pub fn texture_diagnostic(e: &shade_eval::textures::TextureLoadError) -> Diagnostic {
    let span: Span = e.span;
    match (&e.path, &e.error) {
        (Some(path), Some(err)) => {
            Diagnostic::error(Code("E0501"), format!("cannot load texture `{}`", path.display()))
                .with_primary(span, err.to_string())
                .with_note("texture paths are relative to the .shade file that names them")
        }
        _ => Diagnostic::error(Code("E0502"), "texture has no file")
            .with_primary(span, "sampled here, but no file was given")
            .with_help("give the parameter a default (`texture t = \"file.png\"`) or set it in the scene"),
    }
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
    let width: usize = args.columns.iter().map(|c| c.width()).sum();
    let names: Vec<&str> = args.columns.iter().map(|c| c.name()).collect();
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
        let values = match parse_line(&line, width, &names) {
            Ok(Some(v)) => v,
            Ok(None) => continue,
            Err(e) => {
                let _ = flush(&mut batch, &mut ws, &mut out);
                let _ = out.flush();
                eprintln!("error: line {}: {e}", lineno + 1);
                return ExitCode::from(1);
            }
        };
        let mut point = ShadingPoint::default();
        let mut k = 0;
        for c in &args.columns {
            set(&mut point, *c, &values[k..k + c.width()]);
            k += c.width();
        }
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
