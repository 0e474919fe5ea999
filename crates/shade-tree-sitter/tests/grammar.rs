//! The tree-sitter grammar against the compiler's own parser: every valid
//! program parses without an `ERROR` or `MISSING` node, every program with
//! errors parses without a crash, a file has a tree-sitter error exactly
//! when shade-syntax reports a lexing or parsing error in it, and the
//! queries compile against the grammar.

use std::fs;
use std::path::{Path, PathBuf};

use shade_diag::FileId;
use streaming_iterator::StreamingIterator;
use tree_sitter::{Language, Node, Parser, Query, QueryCursor, Tree};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn language() -> Language {
    shade_tree_sitter::LANGUAGE.into()
}

fn parse(text: &str) -> Tree {
    let mut parser = Parser::new();
    parser.set_language(&language()).expect("the generated parser's ABI is supported by the tree-sitter crate");
    parser.parse(text, None).expect("no timeout or cancellation is set, so parsing returns a tree")
}

/// The `.shade` files directly in `dir` (relative to the workspace root),
/// sorted.
fn shade_files(dir: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = fs::read_dir(root().join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|entry| entry.expect("directory entry").path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "shade"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no .shade files in {dir}");
    files
}

/// `path` relative to the workspace root, for messages.
fn shown(path: &Path) -> String {
    let root = root();
    path.strip_prefix(&root).unwrap_or(path).display().to_string()
}

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", shown(path)))
}

/// Every `ERROR` and `MISSING` node, as `kind at line:column`.
fn errors(tree: &Tree) -> Vec<String> {
    fn walk(node: Node<'_>, out: &mut Vec<String>) {
        if node.is_error() || node.is_missing() {
            let at = node.start_position();
            let what = if node.is_missing() { format!("MISSING {}", node.kind()) } else { "ERROR".to_string() };
            out.push(format!("{what} at {}:{}", at.row + 1, at.column + 1));
        }
        if node.has_error() {
            let mut cursor = node.walk();
            for child in node.children(&mut cursor) {
                walk(child, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(tree.root_node(), &mut out);
    out
}

/// The codes shade-syntax uses for lexing and parsing errors; the others it
/// can report (E0105, statements nested too deeply) and every later check
/// are not the grammar's concern.
const SYNTAX_CODES: [&str; 11] =
    ["E0001", "E0002", "E0003", "E0004", "E0005", "E0101", "E0102", "E0103", "E0104", "E0106", "E0107"];

fn has_syntax_error(text: &str) -> bool {
    let (_, diagnostics) = shade_syntax::parse(FileId(0), text);
    diagnostics.iter().any(|d| SYNTAX_CODES.contains(&d.code.0))
}

#[test]
fn valid_programs_have_no_error_or_missing_node() {
    let files: Vec<PathBuf> = ["examples/shaders", "tests/data/warn"].iter().flat_map(|dir| shade_files(dir)).collect();
    let mut failures = Vec::new();
    for path in &files {
        let text = read(path);
        assert!(!has_syntax_error(&text), "{} is not a valid program for shade-syntax", shown(path));
        let tree = parse(&text);
        assert_eq!(tree.root_node().kind(), "source_file");
        assert_eq!(tree.root_node().end_byte(), text.len(), "{}: the tree does not cover the file", shown(path));
        let found = errors(&tree);
        if !found.is_empty() || tree.root_node().has_error() {
            failures.push(format!("{}: {}", shown(path), found.join(", ")));
        }
    }
    assert!(failures.is_empty(), "tree-sitter errors in valid programs:\n{}", failures.join("\n"));
}

#[test]
fn programs_with_errors_parse_and_agree_with_shade_syntax() {
    let files: Vec<PathBuf> = ["tests/data/bad", "tests/data/bad/lib", "tests/data/bad_scenes", "tests/data/wgsl"]
        .iter()
        .flat_map(|dir| shade_files(dir))
        .collect();
    let mut disagreements = Vec::new();
    let mut with_errors = 0;
    for path in &files {
        let text = read(path);
        let tree = parse(&text);
        assert_eq!(tree.root_node().kind(), "source_file");
        let expected = has_syntax_error(&text);
        let found = errors(&tree);
        // `has_error` and the walk must agree: a tree that says it has an
        // error has a node that shows where.
        assert_eq!(tree.root_node().has_error(), !found.is_empty(), "{}", shown(path));
        if expected {
            with_errors += 1;
        }
        let tree_sitter_error = !found.is_empty();
        if expected != tree_sitter_error {
            disagreements.push(format!(
                "{}: shade-syntax {}, tree-sitter {}",
                shown(path),
                if expected { "reports a syntax error" } else { "accepts it" },
                if found.is_empty() { "accepts it".to_string() } else { found.join(", ") },
            ));
        }
    }
    // The set holds programs with syntax errors as well as ones that only
    // the checker rejects; both kinds must be there for the comparison to
    // mean something.
    assert!(with_errors >= 5, "only {with_errors} files with syntax errors");
    assert!(files.len() - with_errors >= 5, "only {} files without syntax errors", files.len() - with_errors);
    assert!(disagreements.is_empty(), "tree-sitter and shade-syntax disagree:\n{}", disagreements.join("\n"));
}

#[test]
fn damaged_input_parses_without_a_crash() {
    // Every prefix of a real program, and a deeply nested expression and
    // block: a tree comes back, with errors where the text is cut.
    let text = read(&root().join("examples/shaders/library.shade"));
    let mut cut = 0;
    for end in (0..=text.len()).step_by(37).filter(|&end| text.is_char_boundary(end)) {
        let tree = parse(&text[..end]);
        // The root is an `ERROR` node when no item could be recovered.
        let kind = tree.root_node().kind();
        assert!(kind == "source_file" || kind == "ERROR", "root {kind} for {end} bytes");
        if tree.root_node().has_error() {
            cut += 1;
        }
    }
    assert!(cut > 0, "no prefix of library.shade had an error");
    let deep = format!("float f() {{ return {}1{}; }}", "(".repeat(5000), ")".repeat(5000));
    assert!(!parse(&deep).root_node().has_error());
    let blocks = format!("float f() {{ {} return 1; {} }}", "{".repeat(2000), "}".repeat(2000));
    assert!(!parse(&blocks).root_node().has_error());
}

fn query(source: &str, name: &str) -> Query {
    Query::new(&language(), source).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The capture names `query` gives to the first `snippet` in `text` at or
/// after the first `context`.
fn captures_of(query: &Query, text: &str, context: &str, snippet: &str) -> Vec<String> {
    let tree = parse(text);
    let from = text.find(context).unwrap_or_else(|| panic!("{context:?} not in the text"));
    let start = from + text[from..].find(snippet).unwrap_or_else(|| panic!("{snippet:?} not in the text"));
    let range = start..start + snippet.len();
    let mut cursor = QueryCursor::new();
    let mut names = Vec::new();
    let mut matches = cursor.matches(query, tree.root_node(), text.as_bytes());
    while let Some(m) = matches.next() {
        for capture in m.captures() {
            if capture.node.byte_range() == range {
                names.push(query.capture_names()[capture.index as usize].to_string());
            }
        }
    }
    names
}

#[test]
fn queries_compile_and_capture() {
    let highlights = query(shade_tree_sitter::HIGHLIGHTS_QUERY, "highlights.scm");
    let helix = query(shade_tree_sitter::HELIX_HIGHLIGHTS_QUERY, "helix/highlights.scm");
    let locals = query(shade_tree_sitter::LOCALS_QUERY, "locals.scm");
    let folds = query(shade_tree_sitter::FOLDS_QUERY, "folds.scm");

    let text = "//! File.\n/// Doc.\nsurface s(float k = 2.0) {\n    vec3 q = P.xyz;\n    \
                q.xz *= noise(P, octaves: 3);\n    return phong(kd: color(k));\n}\n";
    let has_in = |query: &Query, context: &str, snippet: &str, name: &str| {
        let names = captures_of(query, text, context, snippet);
        assert!(names.iter().any(|n| n == name), "{snippet:?}: expected @{name}, got {names:?}");
    };
    let has = |query: &Query, snippet: &str, name: &str| has_in(query, snippet, snippet, name);
    has(&highlights, "surface", "keyword.function");
    has(&highlights, "return", "keyword.return");
    has(&highlights, "vec3", "type.builtin");
    has_in(&highlights, "s(float", "s", "function");
    has_in(&highlights, "q.xz", "q", "variable");
    has_in(&highlights, "kd:", "kd", "variable.parameter");
    has_in(&highlights, "color(k)", "color", "constructor");
    has(&highlights, "k", "variable.parameter");
    has(&highlights, "2.0", "number.float");
    has_in(&highlights, "octaves: 3", "3", "number");
    has(&highlights, "P", "variable.builtin");
    has(&highlights, "noise", "function.builtin");
    has(&highlights, "octaves", "variable.parameter");
    has(&highlights, "xyz", "variable.member");
    has(&highlights, "*=", "operator");
    has(&highlights, "//! File.", "comment.documentation");
    has(&highlights, "/// Doc.", "comment.documentation");

    has(&helix, "surface", "keyword.function");
    has(&helix, "return", "keyword.control.return");
    has(&helix, "vec3", "type.builtin");
    has(&helix, "2.0", "constant.numeric.float");
    has(&helix, "noise", "function.builtin");
    has(&helix, "/// Doc.", "comment.block.documentation");

    has(&locals, "k", "local.definition.parameter");
    has(&locals, "q", "local.definition.var");

    let body = &text[text.find('{').expect("a body")..text.rfind('}').expect("a body") + 1];
    has(&folds, body, "fold");
}
