//! Helpers shared by the test modules.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use shade_check::{Checked, FsLoader, Loader};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("workspace root")
}

/// Checks a file, naming it in diagnostics by its path relative to the
/// workspace root (so snapshots hold no machine paths).
pub fn check_path(path: &Path) -> Checked {
    let root = root();
    let text = std::fs::read_to_string(path).expect("test input is readable");
    let name = path.strip_prefix(&root).unwrap_or(path).to_string_lossy().replace('\\', "/");
    shade_check::check_source(&name, path, text, &mut FsLoader)
}

/// Serves files from memory; every import fails.
pub struct NoImports;

impl Loader for NoImports {
    fn read(&mut self, _path: &Path) -> Result<String, String> {
        Err("imports are not available here".into())
    }
}

/// Checks text with no imports available.
pub fn check_text(text: &str) -> Checked {
    shade_check::check_source("input.shade", Path::new("input.shade"), text.to_string(), &mut NoImports)
}

/// Renders every diagnostic without colour.
pub fn rendered(checked: &Checked) -> String {
    shade_diag::render(&checked.diagnostics, &checked.sources, false)
}

/// What must hold for any input: diagnostics render and serialise, and
/// every tree of a clean program verifies.
pub fn assert_sound(checked: &Checked) {
    let _ = rendered(checked);
    for d in &checked.diagnostics {
        let json = shade_diag::to_json(d, &checked.sources);
        assert!(json["code"].is_string());
    }
    if !checked.has_errors() {
        for tree in &checked.program.surfaces {
            if let Err(e) = shade_ir::verify(tree) {
                panic!("tree of a clean program fails verify: {e}");
            }
        }
    } else {
        assert!(checked.diagnostics.iter().any(|d| d.is_error()));
    }
}

/// The `.shade` files of a directory under the repository root, sorted.
pub fn shade_files(dir: &str) -> Vec<PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(root().join(dir))
        .expect("test data directory")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "shade"))
        .collect();
    files.sort();
    files
}

/// Runs `shadec` in `dir` with no standard input: the exit code, the
/// standard output and the standard error.
pub fn shadec_in(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .expect("run shadec");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
