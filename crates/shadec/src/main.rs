//! `shadec`: the command-line tool. The only crate that prints or touches
//! the file system on the user's behalf.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use shade_check::{Checked, FsLoader};
use shade_diag::Severity;

const EXAMPLES: &str = "\
Examples:
  shadec check examples/shaders/*.shade        check files, print diagnostics
  shadec check --format json marble.shade      one JSON object per diagnostic and line
  shadec tree examples/shaders/marble.shade    print the typed shade tree
  shadec tree checker.shade --surface checker_floor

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
        /// Colour the human output.
        #[arg(long, value_enum, default_value = "auto")]
        color: ColorChoice,
    },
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
        #[arg(long, value_enum, default_value = "auto")]
        color: ColorChoice,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { files, format, deny_warnings, color } => check(&files, format, deny_warnings, color),
        Command::Tree { file, surface, expanded, color } => tree(&file, surface.as_deref(), expanded, color),
    }
}

fn use_color(choice: ColorChoice) -> bool {
    match choice {
        ColorChoice::Always => true,
        ColorChoice::Never => false,
        ColorChoice::Auto => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
    }
}

/// Reads and checks one root file; `Err` is an I/O problem (exit 2).
fn load(path: &Path) -> Result<Checked, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    let name = path.display().to_string();
    Ok(shade_check::check_source(&name, path, text, &mut FsLoader))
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

fn check(files: &[PathBuf], format: Format, deny_warnings: bool, color: ColorChoice) -> ExitCode {
    let color = use_color(color);
    let mut failed = false;
    let mut io_error = false;
    let (mut errors, mut warnings) = (0, 0);
    for path in files {
        match load(path) {
            Err(msg) => {
                eprintln!("error: {msg}");
                io_error = true;
            }
            Ok(checked) => {
                report(&checked, format, color);
                let e = checked.diagnostics.iter().filter(|d| d.severity == Severity::Error).count();
                let w = checked.diagnostics.len() - e;
                errors += e;
                warnings += w;
                if e > 0 || (deny_warnings && w > 0) {
                    failed = true;
                }
            }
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

fn tree(path: &Path, surface: Option<&str>, expanded: bool, color: ColorChoice) -> ExitCode {
    let checked = match load(path) {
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
        let t = if expanded { shade_ir::deriv::expand(t) } else { t.clone() };
        let _ = write!(out, "{}", shade_ir::print::print_tree(&t, Some(&checked.sources)));
    }
    ExitCode::SUCCESS
}
