//! The checker's diagnostics as LSP diagnostics, grouped by file.

use std::collections::BTreeMap;
use std::path::PathBuf;

use lsp_types::{DiagnosticRelatedInformation, DiagnosticSeverity, Location, NumberOrString};
use shade_diag::{Diagnostic, Severity, SourceMap};

use crate::text::LineIndex;
use crate::uri;

/// One LSP diagnostic per checker diagnostic, by the path of the file of
/// its primary label (the root's path for one without a label).
///
/// The message is the checker's, followed by its notes and help lines
/// (`note: ...`, `help: ...`); every label, the primary one first, is a
/// related location; `data` is the object `shadec check --format json`
/// prints for it.
pub fn to_lsp(diagnostics: &[Diagnostic], sources: &SourceMap) -> BTreeMap<PathBuf, Vec<lsp_types::Diagnostic>> {
    let mut out: BTreeMap<PathBuf, Vec<lsp_types::Diagnostic>> = BTreeMap::new();
    let indexes: Vec<LineIndex> =
        (0..sources.len()).map(|i| LineIndex::new(sources.text(shade_diag::FileId(i as u32)))).collect();
    let range_of = |span: shade_diag::Span| {
        indexes.get(span.file.0 as usize).map(|ix| ix.range(span.start as usize, span.end as usize))
    };
    for d in diagnostics {
        let primary = d.primary_span();
        let file = primary.map_or(shade_diag::FileId(0), |s| s.file);
        let Some(path) = sources.get(file).map(|f| f.path.clone()) else { continue };
        let range = primary.and_then(range_of).unwrap_or_default();
        let mut message = d.message.clone();
        for n in &d.notes {
            message.push_str(&format!("\nnote: {n}"));
        }
        for h in &d.help {
            message.push_str(&format!("\nhelp: {h}"));
        }
        let mut labels: Vec<&shade_diag::Label> = d.labels.iter().filter(|l| l.primary).collect();
        labels.extend(d.labels.iter().filter(|l| !l.primary));
        let related: Vec<DiagnosticRelatedInformation> = labels
            .into_iter()
            .filter(|l| !l.message.is_empty())
            .filter_map(|l| {
                let path = &sources.get(l.span.file)?.path;
                Some(DiagnosticRelatedInformation {
                    location: Location { uri: uri::from_path(path)?, range: range_of(l.span)? },
                    message: l.message.clone(),
                })
            })
            .collect();
        out.entry(path).or_default().push(lsp_types::Diagnostic {
            range,
            severity: Some(match d.severity {
                Severity::Error => DiagnosticSeverity::ERROR,
                Severity::Warning => DiagnosticSeverity::WARNING,
            }),
            code: Some(NumberOrString::String(d.code.0.to_string())),
            source: Some("shadec".to_string()),
            message,
            related_information: (!related.is_empty()).then_some(related),
            data: Some(shade_diag::to_json(d, sources)),
            ..Default::default()
        });
    }
    out
}
