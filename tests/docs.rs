//! The docs tell the truth about the built-in table.

use shade_ir::builtins::{Lowering, table};

use crate::common::root;

#[test]
fn language_reference_lists_every_builtin_signature() {
    let doc = std::fs::read_to_string(root().join("docs/language.md")).expect("docs/language.md");
    let missing: Vec<String> = table()
        .iter()
        .filter(|o| o.lowering != Lowering::Internal)
        .map(|o| o.signature())
        .filter(|sig| !doc.contains(sig.as_str()))
        .collect();
    assert!(missing.is_empty(), "docs/language.md lacks these signatures:\n{}", missing.join("\n"));
}

#[test]
fn diagnostics_reference_lists_every_code() {
    let doc = std::fs::read_to_string(root().join("docs/diagnostics.md")).expect("docs/diagnostics.md");
    let mut codes = Vec::new();
    for dir in [
        "crates/shade-check/src",
        "crates/shade-syntax/src",
        "crates/shade-render/src",
        "crates/shade-opt/src",
        "crates/shadec/src",
        "crates/shade-eval/src",
        "crates/shade-build/src",
    ] {
        for entry in std::fs::read_dir(root().join(dir)).expect("source dir").flatten() {
            let text = std::fs::read_to_string(entry.path()).unwrap_or_default();
            for piece in text.split("Code(\"").skip(1) {
                if let Some(code) = piece.get(..5) {
                    if code.starts_with('E') || code.starts_with('W') {
                        codes.push(code.to_string());
                    }
                }
            }
        }
    }
    codes.sort();
    codes.dedup();
    assert!(codes.len() > 30, "found only {} codes", codes.len());
    let missing: Vec<&String> = codes.iter().filter(|c| !doc.contains(c.as_str())).collect();
    assert!(missing.is_empty(), "docs/diagnostics.md lacks: {missing:?}");
}

#[test]
fn wgsl_interface_lists_the_shading_point_table() {
    let doc = std::fs::read_to_string(root().join("docs/wgsl-interface.md")).expect("docs/wgsl-interface.md");
    for row in shade_ir::SHADING_POINT {
        let line = format!("| `{}` | `{}` | {} |", row.name, row.wgsl, row.offset);
        assert!(doc.contains(&line), "docs/wgsl-interface.md lacks `{line}`");
    }
    let visible = format!("| `visible` | `u32` | {} |", shade_ir::SHADE_INPUT_VISIBLE_OFFSET);
    assert!(doc.contains(&visible), "docs/wgsl-interface.md lacks `{visible}`");
    assert!(doc.contains(&format!("Size {} bytes", shade_ir::SHADE_INPUT_SIZE)));
}

/// Every `const NAME: Code = Code("...")` of the workspace names a code no
/// other constant names: two crates cannot give one code two meanings.
#[test]
fn every_diagnostic_code_is_defined_once() {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    for krate in std::fs::read_dir(root().join("crates")).expect("crates").flatten() {
        walk(&krate.path().join("src"), &mut files);
    }
    let mut seen: std::collections::BTreeMap<String, String> = std::collections::BTreeMap::new();
    let mut clashes = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap_or_default();
        for (k, line) in text.lines().enumerate() {
            let Some(at) = line.find(": Code = Code(\"") else { continue };
            let code: String = line[at + 15..].chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
            let place = format!("{}:{}", f.strip_prefix(root()).unwrap_or(f).display(), k + 1);
            if let Some(first) = seen.insert(code.clone(), place.clone()) {
                clashes.push(format!("{code}: {first} and {place}"));
            }
        }
    }
    assert!(seen.len() > 60, "found only {} code constants", seen.len());
    assert!(clashes.is_empty(), "codes defined twice:\n{}", clashes.join("\n"));
}
