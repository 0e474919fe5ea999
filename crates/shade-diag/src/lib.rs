//! Diagnostics for shadec: errors and warnings as values with byte spans.
//!
//! Every phase (lexing, parsing, checking, scene loading) reports problems as
//! [`Diagnostic`] values that point into a [`SourceMap`]. Nothing here prints:
//! [`render`] turns diagnostics into rustc-style text through
//! codespan-reporting, and [`to_json`] into one JSON object per diagnostic for
//! editors. Every kind of error has a stable [`Code`].

use std::ops::Range;
use std::path::{Path, PathBuf};

use codespan_reporting::diagnostic as cs;
use codespan_reporting::files::{Files, SimpleFiles};
use codespan_reporting::term;

pub mod suggest;
pub use suggest::did_you_mean;

/// Index of a file in a [`SourceMap`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FileId(pub u32);

/// A byte range in one file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Span {
    pub file: FileId,
    pub start: u32,
    pub end: u32,
}

impl Span {
    pub fn new(file: FileId, range: Range<usize>) -> Span {
        Span { file, start: range.start as u32, end: range.end as u32 }
    }
    pub fn range(self) -> Range<usize> {
        self.start as usize..self.end as usize
    }
    /// The smallest span covering both (same file assumed).
    pub fn to(self, other: Span) -> Span {
        Span { file: self.file, start: self.start.min(other.start), end: self.end.max(other.end) }
    }
}

/// Severity of a diagnostic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    Warning,
    Error,
}

/// A stable diagnostic code such as `E0301`, documented in docs/diagnostics.md.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Code(pub &'static str);

/// A labelled span: the primary label says where, secondary ones say why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Label {
    pub span: Span,
    pub message: String,
    pub primary: bool,
}

/// One error or warning.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub code: Code,
    pub message: String,
    pub labels: Vec<Label>,
    pub notes: Vec<String>,
    pub help: Vec<String>,
}

impl Diagnostic {
    pub fn error(code: Code, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            code,
            message: message.into(),
            labels: Vec::new(),
            notes: Vec::new(),
            help: Vec::new(),
        }
    }
    pub fn warning(code: Code, message: impl Into<String>) -> Diagnostic {
        Diagnostic { severity: Severity::Warning, ..Diagnostic::error(code, message) }
    }
    /// Adds the primary label.
    pub fn with_primary(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.labels.push(Label { span, message: message.into(), primary: true });
        self
    }
    /// Adds a secondary label ("first defined here").
    pub fn with_secondary(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.labels.push(Label { span, message: message.into(), primary: false });
        self
    }
    pub fn with_note(mut self, note: impl Into<String>) -> Diagnostic {
        self.notes.push(note.into());
        self
    }
    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help.push(help.into());
        self
    }
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
    /// The span of the primary label, if any.
    pub fn primary_span(&self) -> Option<Span> {
        self.labels.iter().find(|l| l.primary).map(|l| l.span)
    }
}

/// The source files a run has read, by [`FileId`].
#[derive(Default, Clone, Debug)]
pub struct SourceMap {
    files: Vec<SourceFile>,
}

/// One source file: the name shown to users, its path on disk, its text.
#[derive(Clone, Debug)]
pub struct SourceFile {
    pub name: String,
    pub path: PathBuf,
    pub text: String,
}

impl SourceMap {
    pub fn new() -> SourceMap {
        SourceMap::default()
    }
    /// Adds a file; `name` is what diagnostics show (usually the path as given).
    pub fn add(&mut self, name: impl Into<String>, path: impl AsRef<Path>, text: impl Into<String>) -> FileId {
        self.files.push(SourceFile { name: name.into(), path: path.as_ref().to_path_buf(), text: text.into() });
        FileId((self.files.len() - 1) as u32)
    }
    pub fn get(&self, id: FileId) -> Option<&SourceFile> {
        self.files.get(id.0 as usize)
    }
    /// The text of a file, or "" for an unknown id.
    pub fn text(&self, id: FileId) -> &str {
        self.get(id).map(|f| f.text.as_str()).unwrap_or("")
    }
    pub fn find_path(&self, path: &Path) -> Option<FileId> {
        self.files.iter().position(|f| f.path == path).map(|i| FileId(i as u32))
    }
    /// The paths of every file, in the order they were added.
    pub fn paths(&self) -> impl Iterator<Item = PathBuf> + '_ {
        self.files.iter().map(|f| f.path.clone())
    }
    pub fn len(&self) -> usize {
        self.files.len()
    }
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
    /// One-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, id: FileId, offset: usize) -> (usize, usize) {
        let text = self.text(id);
        let offset = floor_char_boundary(text, offset.min(text.len()));
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let col = text[line_start..offset].chars().count() + 1;
        (line, col)
    }

    fn simple_files(&self) -> SimpleFiles<&str, &str> {
        let mut files = SimpleFiles::new();
        for f in &self.files {
            files.add(f.name.as_str(), f.text.as_str());
        }
        files
    }
}

fn floor_char_boundary(text: &str, mut offset: usize) -> usize {
    while offset > 0 && !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

fn clamp_range(text: &str, span: Span) -> Range<usize> {
    let start = floor_char_boundary(text, (span.start as usize).min(text.len()));
    let end = floor_char_boundary(text, (span.end as usize).min(text.len())).max(start);
    start..end
}

fn to_codespan(d: &Diagnostic, map: &SourceMap) -> cs::Diagnostic<usize> {
    let severity = match d.severity {
        Severity::Error => cs::Severity::Error,
        Severity::Warning => cs::Severity::Warning,
    };
    let labels = d
        .labels
        .iter()
        .filter(|l| map.get(l.span.file).is_some())
        .map(|l| {
            let range = clamp_range(map.text(l.span.file), l.span);
            let style = if l.primary { cs::LabelStyle::Primary } else { cs::LabelStyle::Secondary };
            cs::Label::new(style, l.span.file.0 as usize, range).with_message(l.message.clone())
        })
        .collect();
    let mut notes = d.notes.clone();
    notes.extend(d.help.iter().map(|h| format!("help: {h}")));
    cs::Diagnostic::new(severity)
        .with_code(d.code.0)
        .with_message(d.message.clone())
        .with_labels(labels)
        .with_notes(notes)
}

/// Renders diagnostics as rustc-style text. `color` adds ANSI colours.
///
/// ```
/// use shade_diag::{Code, Diagnostic, SourceMap, Span};
///
/// let mut map = SourceMap::new();
/// let file = map.add("a.shade", "a.shade", "float x = y;\n");
/// let d = Diagnostic::error(Code("E0301"), "cannot find `y` in this scope")
///     .with_primary(Span::new(file, 10..11), "not found")
///     .with_help("declare `y` first");
/// let text = shade_diag::render(&[d], &map, false);
/// assert!(text.starts_with("error[E0301]: cannot find `y` in this scope"));
/// assert!(text.contains("a.shade:1:11"));
/// assert!(text.contains("help: declare `y` first"));
/// ```
pub fn render(diagnostics: &[Diagnostic], map: &SourceMap, color: bool) -> String {
    let files = map.simple_files();
    let config = term::Config::default();
    let mut out = String::new();
    for d in diagnostics {
        let cd = to_codespan(d, map);
        let mut buf = if color { term::termcolor::Buffer::ansi() } else { term::termcolor::Buffer::no_color() };
        if term::emit_to_write_style(&mut buf, &config, &files, &cd).is_err() {
            // Rendering failed (it should not): fall back to the bare message.
            out.push_str(&format!("{}: {}\n", d.code.0, d.message));
            continue;
        }
        out.push_str(&String::from_utf8_lossy(buf.as_slice()));
    }
    out
}

/// One JSON object describing a diagnostic (see docs/diagnostics.md for the schema).
pub fn to_json(d: &Diagnostic, map: &SourceMap) -> serde_json::Value {
    let files = map.simple_files();
    let label_json = |l: &Label| {
        let file = map.get(l.span.file);
        let range = file.map(|f| clamp_range(&f.text, l.span)).unwrap_or(0..0);
        let (line, column) = map.line_col(l.span.file, range.start);
        let (end_line, end_column) = map.line_col(l.span.file, range.end);
        let _ = files.name(l.span.file.0 as usize);
        serde_json::json!({
            "file": file.map(|f| f.name.as_str()).unwrap_or(""),
            "start": range.start,
            "end": range.end,
            "line": line,
            "column": column,
            "end_line": end_line,
            "end_column": end_column,
            "message": l.message,
            "primary": l.primary,
        })
    };
    let primary = d.labels.iter().find(|l| l.primary).map(label_json);
    serde_json::json!({
        "severity": match d.severity { Severity::Error => "error", Severity::Warning => "warning" },
        "code": d.code.0,
        "message": d.message,
        "file": primary.as_ref().map(|p| p["file"].clone()),
        "start": primary.as_ref().map(|p| p["start"].clone()),
        "end": primary.as_ref().map(|p| p["end"].clone()),
        "line": primary.as_ref().map(|p| p["line"].clone()),
        "column": primary.as_ref().map(|p| p["column"].clone()),
        "labels": d.labels.iter().map(label_json).collect::<Vec<_>>(),
        "notes": d.notes,
        "help": d.help,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_characters() {
        let mut map = SourceMap::new();
        let f = map.add("a.shade", "a.shade", "ab\ncé d");
        assert_eq!(map.line_col(f, 0), (1, 1));
        assert_eq!(map.line_col(f, 3), (2, 1));
        assert_eq!(map.line_col(f, 7), (2, 4));
    }

    #[test]
    fn render_and_json_agree_on_location() {
        let mut map = SourceMap::new();
        let f = map.add("a.shade", "a.shade", "float x = 1;\nfloat y = z;\n");
        let d = Diagnostic::error(Code("E0301"), "unknown name `z`")
            .with_primary(Span::new(f, 23..24), "not found in this scope")
            .with_help("did you mean `x`?");
        let text = render(std::slice::from_ref(&d), &map, false);
        assert!(text.contains("a.shade:2:11"), "{text}");
        assert!(text.contains("help: did you mean `x`?"), "{text}");
        let json = to_json(&d, &map);
        assert_eq!(json["line"], 2);
        assert_eq!(json["column"], 11);
        assert_eq!(json["code"], "E0301");
    }
}
