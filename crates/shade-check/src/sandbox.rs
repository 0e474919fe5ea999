//! The one rule for reading files: every command that reads a `.shade`
//! file's imports, a scene's shaders, textures or meshes goes through a
//! [`Sandbox`], so no input can make shadec read outside its asset root.
//!
//! A path is relative to the file that names it, may not be absolute, and
//! must stay inside the root once `..` and symbolic links are resolved.
//! Only regular files are read (a FIFO would hang, a device never end), and
//! source files at most [`MAX_SOURCE_BYTES`] long.

use std::io::Read;
use std::path::{Component, Path, PathBuf};

use shade_diag::Code;

use crate::Checked;
use crate::modules::Loader;

/// A path outside the asset root.
pub const PATH_OUTSIDE_ROOT: Code = Code("E0607");
/// A file that cannot be read.
pub const CANNOT_READ: Code = Code("E0608");

/// The longest `.shade` or scene file read, in bytes.
pub const MAX_SOURCE_BYTES: u64 = 64 << 20;

/// Where assets may be read from.
#[derive(Clone, Debug)]
pub struct Sandbox {
    root: PathBuf,
}

/// Why a path cannot be used: outside the root (E0607) or unreadable (E0608).
#[derive(Clone, Debug)]
pub struct PathError {
    pub code: Code,
    pub message: String,
}

impl From<PathError> for String {
    fn from(e: PathError) -> String {
        e.message
    }
}

impl std::fmt::Display for PathError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl Sandbox {
    /// Confines reads to `root` (made absolute and free of `..`).
    pub fn new(root: &Path) -> Sandbox {
        let root = std::fs::canonicalize(root).unwrap_or_else(|_| root.to_path_buf());
        Sandbox { root }
    }

    /// The root a command uses for `file` when none is given: the current
    /// directory when `file` lies inside it, else the file's own directory.
    pub fn for_file(file: &Path) -> Sandbox {
        let here = std::fs::canonicalize(".").ok();
        let real = std::fs::canonicalize(file).ok();
        match (here, real) {
            (Some(here), Some(real)) if real.starts_with(&here) => Sandbox { root: here },
            (_, Some(real)) => Sandbox { root: real.parent().map(Path::to_path_buf).unwrap_or(real) },
            _ => Sandbox::new(file.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))),
        }
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Resolves `written` relative to `base`; refuses absolute paths and
    /// anything that leaves the root (through `..` or a symbolic link).
    pub fn resolve(&self, base: &Path, written: &str) -> Result<PathBuf, PathError> {
        let p = Path::new(written);
        if p.is_absolute() || p.components().any(|c| matches!(c, Component::Prefix(_) | Component::RootDir)) {
            return Err(PathError {
                code: PATH_OUTSIDE_ROOT,
                message: format!(
                    "absolute paths are not allowed; write a path relative to the file (root: {})",
                    self.root.display()
                ),
            });
        }
        self.confine(&base.join(p), written)
    }

    /// `path` made real, if it is inside the root.
    pub fn confine(&self, path: &Path, written: &str) -> Result<PathBuf, PathError> {
        let real = std::fs::canonicalize(path)
            .map_err(|e| PathError { code: CANNOT_READ, message: format!("{e} ({})", path.display()) })?;
        if !real.starts_with(&self.root) {
            return Err(PathError {
                code: PATH_OUTSIDE_ROOT,
                message: format!(
                    "`{written}` resolves to {}, outside the asset root {}; widen the root with `root = \"..\"` in the scene or `--root DIR`",
                    real.display(),
                    self.root.display()
                ),
            });
        }
        Ok(real)
    }
}

/// Reads a source file: a regular file of at most [`MAX_SOURCE_BYTES`],
/// decoded as UTF-8 (a byte-order mark is dropped; invalid bytes become
/// U+FFFD, which the lexer reports at its place).
pub fn read_source(path: &Path) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_SOURCE_BYTES {
        return Err(format!("{} bytes is more than the limit of {MAX_SOURCE_BYTES} bytes", meta.len()));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_SOURCE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_SOURCE_BYTES {
        return Err(format!("more than the limit of {MAX_SOURCE_BYTES} bytes"));
    }
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(&bytes);
    Ok(String::from_utf8_lossy(bytes).into_owned())
}

/// Reads `.shade` files inside the sandbox only.
pub struct SandboxLoader<'a> {
    pub sandbox: &'a Sandbox,
}

impl Loader for SandboxLoader<'_> {
    fn read(&mut self, path: &Path) -> Result<String, String> {
        let written = path.display().to_string();
        let real = self.sandbox.confine(path, &written).map_err(|e| e.message)?;
        read_source(&real)
    }
}

/// The rule scenes follow, applied to the texture defaults of a checked
/// file (as `shadec check` and the language server report them): a path is
/// relative to its `.shade` file and stays inside the root; a path outside
/// is an error (E0607), a file that does not exist a warning (W0005: a
/// scene may still set the texture).
pub fn confine_textures(checked: &mut Checked, sandbox: &Sandbox) {
    let mut seen = std::collections::BTreeSet::new();
    let mut found = Vec::new();
    for tree in &checked.program.surfaces {
        for t in &tree.textures {
            let Some(written) = &t.default_path else { continue };
            if !seen.insert((t.span.file, t.span.start)) {
                continue;
            }
            match sandbox.resolve(&t.base_dir, written) {
                Ok(_) => {}
                Err(why) if why.code == PATH_OUTSIDE_ROOT => found.push(
                    shade_diag::Diagnostic::error(
                        PATH_OUTSIDE_ROOT,
                        format!("texture path `{written}` is not allowed"),
                    )
                    .with_primary(t.span, why),
                ),
                Err(why) => found.push(
                    shade_diag::Diagnostic::warning(Code("W0005"), format!("texture file `{written}` not found"))
                        .with_primary(t.span, why)
                        .with_note("a scene may still set this texture; rendering without it is an error"),
                ),
            }
        }
    }
    checked.diagnostics.extend(found);
    checked.diagnostics.sort_by_key(|d| d.primary_span().map(|s| (s.file, s.start, s.end)));
}
