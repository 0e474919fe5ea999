//! Loading a file and everything it imports.

use std::path::{Component, Path, PathBuf};

use shade_diag::{Diagnostic, FileId, SourceMap, Span};
use shade_syntax::ast::{Ast, Item};

use crate::codes;

/// Where source text comes from. The command-line tool reads files; tests
/// and editors may serve text from memory.
pub trait Loader {
    /// Reads the file at `path`, or says why it cannot.
    fn read(&mut self, path: &Path) -> Result<String, String>;
}

/// Reads files from the file system.
pub struct FsLoader;

impl Loader for FsLoader {
    fn read(&mut self, path: &Path) -> Result<String, String> {
        crate::sandbox::read_source(path)
    }
}

/// One parsed file.
pub struct Module {
    /// The name diagnostics show: the root's name as given, imports relative to it.
    pub name: String,
    /// Normalized path (lexically: no `.` or `..` components where avoidable).
    pub path: PathBuf,
    pub ast: Ast,
    /// Modules this one imports directly.
    pub imports: Vec<usize>,
}

impl Module {
    pub fn dir(&self) -> PathBuf {
        self.path.parent().map(Path::to_path_buf).unwrap_or_default()
    }
}

/// Lexical normalization of a path: drops `.` and folds `dir/..`.
pub fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for comp in path.components() {
        match comp {
            Component::CurDir => {}
            Component::ParentDir => {
                let last_is_normal = matches!(out.components().next_back(), Some(Component::Normal(_)));
                if last_is_normal {
                    out.pop();
                } else {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

pub(crate) struct LoadCx<'a> {
    pub loader: &'a mut dyn Loader,
    pub sources: &'a mut SourceMap,
    pub diagnostics: &'a mut Vec<Diagnostic>,
    pub modules: Vec<Module>,
    /// Indices of modules being loaded (for cycle detection).
    stack: Vec<usize>,
}

impl<'a> LoadCx<'a> {
    pub fn new(loader: &'a mut dyn Loader, sources: &'a mut SourceMap, diagnostics: &'a mut Vec<Diagnostic>) -> Self {
        LoadCx { loader, sources, diagnostics, modules: Vec::new(), stack: Vec::new() }
    }

    /// [`LoadCx::add_root`], unless a module of that path is already
    /// loaded (as an earlier root or an import): then that module.
    pub fn add_root_once(&mut self, name: &str, path: &Path, text: String) -> usize {
        let normal = normalize(path);
        match self.modules.iter().position(|m| m.path == normal) {
            Some(m) => m,
            None => self.add_root(name, path, text),
        }
    }

    /// Adds a module from text already read, then loads its imports.
    pub fn add_root(&mut self, name: &str, path: &Path, text: String) -> usize {
        let path = normalize(path);
        let file = self.sources.add(name, &path, text);
        self.parse_and_follow(file, name.to_string(), path)
    }

    fn parse_and_follow(&mut self, file: FileId, name: String, path: PathBuf) -> usize {
        let (ast, diags) = shade_syntax::parse(file, self.sources.text(file));
        self.diagnostics.extend(diags);
        let index = self.modules.len();
        self.modules.push(Module { name, path, ast, imports: Vec::new() });
        self.stack.push(index);
        let imports: Vec<(String, Span)> = self.modules[index]
            .ast
            .items
            .iter()
            .filter_map(|item| match item {
                Item::Import(imp) => Some((imp.path.clone(), imp.path_span)),
                _ => None,
            })
            .collect();
        let dir = self.modules[index].dir();
        let name_dir = Path::new(&self.modules[index].name).parent().map(Path::to_path_buf).unwrap_or_default();
        for (rel, span) in imports {
            if let Some(m) = self.import(&dir, &name_dir, &rel, span) {
                if !self.modules[index].imports.contains(&m) {
                    self.modules[index].imports.push(m);
                }
            }
        }
        self.stack.pop();
        index
    }

    fn import(&mut self, dir: &Path, name_dir: &Path, rel: &str, span: Span) -> Option<usize> {
        let path = normalize(&dir.join(rel));
        if let Some(existing) = self.modules.iter().position(|m| m.path == path) {
            if let Some(pos) = self.stack.iter().position(|&s| s == existing) {
                let mut chain: Vec<String> =
                    self.stack[pos..].iter().map(|&m| display_name(Path::new(&self.modules[m].name))).collect();
                chain.push(display_name(Path::new(&self.modules[existing].name)));
                self.diagnostics.push(
                    Diagnostic::error(codes::IMPORT_CYCLE, format!("import cycle: {}", chain.join(" -> ")))
                        .with_primary(span, "this import closes the cycle")
                        .with_help("move what both files need into a third file that imports neither"),
                );
                return None;
            }
            return Some(existing);
        }
        match self.loader.read(&path) {
            Ok(text) => {
                let name = normalize(&name_dir.join(rel)).to_string_lossy().into_owned();
                let file = self.sources.add(name.clone(), &path, text);
                Some(self.parse_and_follow(file, name, path))
            }
            Err(why) => {
                let shown = normalize(&name_dir.join(rel));
                self.diagnostics.push(
                    Diagnostic::error(codes::CANNOT_READ_IMPORT, format!("cannot read imported file `{rel}`"))
                        .with_primary(span, format!("{why} ({})", shown.display()))
                        .with_note("import paths are relative to the file that imports them"),
                );
                None
            }
        }
    }
}

fn display_name(path: &Path) -> String {
    path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| path.display().to_string())
}
