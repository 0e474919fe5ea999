//! One checked root file with everything it imports: the checker's
//! diagnostics, each file's syntax tree and the symbol index.

use std::path::{Path, PathBuf};

use shade_check::{Checked, Loader, normalize};
use shade_diag::{FileId, SourceMap, Span};
use shade_syntax::ast::{Ast, Function, Item};

use crate::index::Index;

/// At most this many files in one index-only analysis.
const MAX_FILES: usize = 10_000;

/// Parses every file of a source map (parsing is deterministic, so the
/// spans are those the checker saw) and resolves its imports.
fn parse_all(sources: &SourceMap) -> Vec<File> {
    let mut files: Vec<File> = (0..sources.len())
        .map(|i| {
            let id = FileId(i as u32);
            let (ast, _) = shade_syntax::parse(id, sources.text(id));
            let path = sources.get(id).map(|s| s.path.clone()).unwrap_or_default();
            File { path, ast, imports: Vec::new() }
        })
        .collect();
    for file in &mut files {
        let dir = file.path.parent().map(Path::to_path_buf).unwrap_or_default();
        file.imports = file
            .ast
            .items
            .iter()
            .filter_map(|item| match item {
                Item::Import(imp) => {
                    let target = normalize(&dir.join(&imp.path));
                    Some((imp.path_span, sources.find_path(&target)))
                }
                _ => None,
            })
            .collect();
    }
    files
}

/// One file of an analysis.
pub struct File {
    pub path: PathBuf,
    pub ast: Ast,
    /// Each `import` of the file: the string's span and the file it names,
    /// when that file was read.
    pub imports: Vec<(Span, Option<FileId>)>,
}

/// A function or surface: the file and the item's index in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ItemLoc {
    pub file: FileId,
    pub item: usize,
}

pub struct Analysis {
    /// What `shadec check` reports for the root (file 0).
    pub checked: Checked,
    /// By [`FileId`]: the files of `checked.sources`, parsed again (parsing
    /// is deterministic, so the spans are the checker's).
    pub files: Vec<File>,
    pub index: Index,
}

impl Analysis {
    /// Checks `text` as the root file at `path` (absolute), reading imports
    /// through `loader`.
    pub fn new(path: &Path, text: String, loader: &mut dyn Loader) -> Analysis {
        let path = normalize(path);
        let name = path.display().to_string();
        let checked = shade_check::check_source(&name, &path, text, loader);
        let files = parse_all(&checked.sources);
        let index = Index::build(&files);
        Analysis { checked, files, index }
    }

    /// Reads and parses the root and its imports without checking them
    /// (no diagnostics): enough for finding references.
    pub fn index_only(path: &Path, text: String, loader: &mut dyn Loader) -> Analysis {
        let path = normalize(path);
        let mut sources = SourceMap::new();
        sources.add(path.display().to_string(), &path, text);
        let mut i = 0;
        while i < sources.len() && sources.len() < MAX_FILES {
            let id = FileId(i as u32);
            let (ast, _) = shade_syntax::parse(id, sources.text(id));
            let dir = sources.get(id).and_then(|f| f.path.parent()).map(Path::to_path_buf).unwrap_or_default();
            for item in &ast.items {
                if let Item::Import(imp) = item {
                    let target = normalize(&dir.join(&imp.path));
                    if sources.find_path(&target).is_none()
                        && let Ok(text) = loader.read(&target)
                    {
                        sources.add(target.display().to_string(), &target, text);
                    }
                }
            }
            i += 1;
        }
        let files = parse_all(&sources);
        let index = Index::build(&files);
        let checked = Checked { program: Default::default(), diagnostics: Vec::new(), sources };
        Analysis { checked, files, index }
    }

    pub fn text(&self, file: FileId) -> &str {
        self.checked.sources.text(file)
    }

    pub fn file_of(&self, path: &Path) -> Option<FileId> {
        self.checked.sources.find_path(&normalize(path))
    }

    pub fn function(&self, loc: ItemLoc) -> Option<&Function> {
        match self.files.get(loc.file.0 as usize)?.ast.items.get(loc.item)? {
            Item::Surface(f) | Item::Function(f) => Some(f),
            Item::Import(_) => None,
        }
    }

    pub fn is_surface(&self, loc: ItemLoc) -> bool {
        matches!(self.files.get(loc.file.0 as usize).and_then(|f| f.ast.items.get(loc.item)), Some(Item::Surface(_)))
    }

    /// The functions and surfaces a file can call, by name: its own, then
    /// those of the files it imports directly (its own win).
    pub fn visible_items(&self, file: FileId) -> Vec<(String, ItemLoc)> {
        visible_items(&self.files, file)
    }
}

pub(crate) fn visible_items(files: &[File], file: FileId) -> Vec<(String, ItemLoc)> {
    let own = |f: FileId| -> Vec<(String, ItemLoc)> {
        let Some(file) = files.get(f.0 as usize) else { return Vec::new() };
        file.ast
            .items
            .iter()
            .enumerate()
            .filter_map(|(i, item)| match item {
                Item::Surface(g) | Item::Function(g) => Some((g.name.name.clone(), ItemLoc { file: f, item: i })),
                Item::Import(_) => None,
            })
            .collect()
    };
    let mut out = own(file);
    let Some(this) = files.get(file.0 as usize) else { return out };
    let mut seen_files = vec![file];
    for &(_, target) in &this.imports {
        let Some(target) = target else { continue };
        if seen_files.contains(&target) {
            continue;
        }
        seen_files.push(target);
        for (name, loc) in own(target) {
            if !out.iter().any(|(n, l)| *n == name && l.file == file) {
                out.push((name, loc));
            }
        }
    }
    out
}
