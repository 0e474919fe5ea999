//! The rule `shadec check` applies to texture defaults: a path is relative
//! to its `.shade` file and stays inside the asset root (for the server,
//! the workspace folder). A missing file is a warning (W0005), a path
//! outside the root an error (E0607).

use std::collections::BTreeSet;
use std::path::{Component, Path};

use shade_check::Checked;
use shade_diag::{Code, Diagnostic};

pub fn confine(checked: &mut Checked, root: &Path) {
    let root = std::fs::canonicalize(root).unwrap_or_else(|_| root.to_path_buf());
    let mut seen = BTreeSet::new();
    let mut found = Vec::new();
    for tree in &checked.program.surfaces {
        for t in &tree.textures {
            let Some(written) = &t.default_path else { continue };
            if !seen.insert((t.span.file, t.span.start)) {
                continue;
            }
            let p = Path::new(written);
            let outside = |why: String| {
                Diagnostic::error(Code("E0607"), format!("texture path `{written}` is not allowed"))
                    .with_primary(t.span, why)
            };
            if p.is_absolute() || p.components().any(|c| matches!(c, Component::Prefix(_) | Component::RootDir)) {
                found.push(outside(format!(
                    "absolute paths are not allowed; write a path relative to the file (root: {})",
                    root.display()
                )));
                continue;
            }
            let joined = t.base_dir.join(p);
            match std::fs::canonicalize(&joined) {
                Err(e) => found.push(
                    Diagnostic::warning(Code("W0005"), format!("texture file `{written}` not found"))
                        .with_primary(t.span, format!("{e} ({})", joined.display()))
                        .with_note("a scene may still set this texture; rendering without it is an error"),
                ),
                Ok(real) if !real.starts_with(&root) => found.push(outside(format!(
                    "`{written}` resolves to {}, outside the asset root {}; widen the root with `root = \"..\"` in the scene or `--root DIR`",
                    real.display(),
                    root.display()
                ))),
                Ok(_) => {}
            }
        }
    }
    checked.diagnostics.extend(found);
    checked.diagnostics.sort_by_key(|d| d.primary_span().map(|s| (s.file, s.start, s.end)));
}
