//! The server never fails on any text: every bad and example file of the
//! workspace, the front end's fuzz inputs (random bytes, token streams,
//! mutated examples; the same generators as the workspace's tests/fuzz.rs)
//! and requests at every few bytes of each. And it answers in time.
//!
//! `SHADEC_LSP_FUZZ_CASES` sets the cases of each property (300 by default:
//! each case is a change and a dozen requests through the protocol).

use std::cell::RefCell;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use serde_json::json;

use crate::common::{Client, TempDir, workspace};

fn cases() -> u32 {
    std::env::var("SHADEC_LSP_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(300)
}

fn runner() -> TestRunner {
    TestRunner::new(Config { cases: cases(), failure_persistence: None, ..Config::default() })
}

/// Every request kind at one position; none may be an error.
fn poke(c: &mut Client, uri: &str, line: u32, character: u32) {
    let at = json!({ "textDocument": { "uri": uri }, "position": { "line": line, "character": character } });
    for method in
        ["textDocument/hover", "textDocument/definition", "textDocument/completion", "textDocument/signatureHelp"]
    {
        let r = c.request_raw(method, at.clone());
        assert!(r.response_result.is_ok(), "{method} at {line}:{character} of {uri}: {:?}", r.response_result);
    }
}

fn whole_file(c: &mut Client, uri: &str) {
    for method in ["textDocument/documentSymbol", "textDocument/semanticTokens/full"] {
        let r = c.request_raw(method, json!({ "textDocument": { "uri": uri } }));
        assert!(r.response_result.is_ok(), "{method} of {uri}: {:?}", r.response_result);
    }
}

/// Requests at every `stride`th byte (and the end) of `text`.
fn poke_all(c: &mut Client, uri: &str, text: &str, stride: usize) {
    let index = shade_lsp::text::LineIndex::new(text);
    let mut offsets: Vec<usize> = (0..text.len()).step_by(stride.max(1)).collect();
    offsets.push(text.len());
    for o in offsets {
        let p = index.position(o);
        poke(c, uri, p.line, p.character);
    }
    // Past the end of the text, too.
    poke(c, uri, 10_000, 3);
    whole_file(c, uri);
}

fn shade_files(dir: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(workspace().join(dir))
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "shade"))
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

#[test]
fn every_bad_warn_and_example_file() {
    let files: Vec<PathBuf> =
        ["tests/data/bad", "tests/data/warn", "examples/shaders"].iter().flat_map(|d| shade_files(d)).collect();
    assert!(files.len() > 50, "the workspace's test inputs: {}", files.len());
    let mut c = Client::start(Some(&workspace()));
    let mut with_errors = 0;
    for path in &files {
        let text = std::fs::read_to_string(path).expect("readable");
        let uri = c.open(path, &text);
        let diags = c.diagnostics(&uri);
        if diags.iter().any(|d| d["severity"] == 1) {
            with_errors += 1;
        }
        poke_all(&mut c, &uri, &text, 3);
        c.notify("textDocument/didClose", json!({ "textDocument": { "uri": uri } }));
        c.drain();
    }
    assert!(with_errors >= 40, "the bad files have errors: {with_errors}");
    c.shutdown();
}

const VOCABULARY: &[&str] = &[
    "surface",
    "import",
    "if",
    "else",
    "return",
    "true",
    "false",
    "bool",
    "int",
    "float",
    "vec2",
    "vec3",
    "vec4",
    "color",
    "texture",
    "material",
    "P",
    "N",
    "uv",
    "time",
    "x",
    "y",
    "m",
    "noise",
    "fbm",
    "phong",
    "mix",
    "layer",
    "checker",
    "sample",
    "normal",
    "kd",
    "ks",
    "q",
    "clamp",
    "spline",
    "0",
    "1",
    "2147483648",
    "1.5",
    ".5",
    "1.",
    "2e-3",
    "1e39",
    "\"a.png\"",
    "\"",
    "+",
    "-",
    "*",
    "/",
    "%",
    "=",
    "+=",
    "-=",
    "*=",
    "/=",
    "==",
    "!=",
    "<",
    "<=",
    ">",
    ">=",
    "&&",
    "||",
    "!",
    "?",
    ":",
    ",",
    ";",
    ".",
    "(",
    ")",
    "{",
    "}",
    "//",
    "/*",
    "*/",
    "///",
    "//!",
    "@",
    "#",
    "é",
    "\n",
    "import \"lib.shade\";",
    "import \"main.shade\";",
    "import \"gone.shade\";",
    "😀",
];

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, &'static str),
    Duplicate(usize, usize),
    Swap(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0usize..40).prop_map(|(a, n)| Mutation::Delete(a, n)),
        (any::<usize>(), prop::sample::select(VOCABULARY)).prop_map(|(a, t)| Mutation::Insert(a, t)),
        (any::<usize>(), 0usize..60).prop_map(|(a, n)| Mutation::Duplicate(a, n)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
    ]
}

fn apply(text: &str, muts: &[Mutation]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for m in muts {
        let len = bytes.len().max(1);
        match *m {
            Mutation::Delete(a, n) => {
                let a = a % len;
                let b = (a + n).min(bytes.len());
                if a < b {
                    bytes.drain(a..b);
                }
            }
            Mutation::Insert(a, t) => {
                let a = (a % len).min(bytes.len());
                bytes.splice(a..a, t.bytes());
            }
            Mutation::Duplicate(a, n) => {
                let a = (a % len).min(bytes.len());
                let b = (a + n).min(bytes.len());
                let piece: Vec<u8> = bytes[a..b].to_vec();
                bytes.splice(b..b, piece);
            }
            Mutation::Swap(a, b) => {
                if !bytes.is_empty() {
                    let (a, b) = (a % bytes.len(), b % bytes.len());
                    bytes.swap(a, b);
                }
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// A session with `main.shade` importing `lib.shade` (an example), whose
/// text each case replaces; requests at random places.
struct Fuzz {
    c: Client,
    uri: String,
    version: i32,
    _dir: TempDir,
}

impl Fuzz {
    fn new() -> Fuzz {
        let dir = TempDir::new("fuzz");
        let lib = std::fs::read_to_string(workspace().join("examples/shaders/library.shade")).expect("library");
        dir.write("lib.shade", &lib);
        let main = dir.write("main.shade", "");
        let mut c = Client::start(Some(&dir.0));
        let uri = c.open(&main, "");
        let _ = c.diagnostics(&uri);
        Fuzz { c, uri, version: 1, _dir: dir }
    }

    fn case(&mut self, text: &str, positions: &[(u32, u32)]) {
        self.version += 1;
        self.c.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": self.uri, "version": self.version }, "contentChanges": [{ "text": text }] }),
        );
        let diags = self.c.diagnostics(&self.uri);
        for d in &diags {
            assert!(d["code"].is_string() && d["message"].is_string(), "{d}");
        }
        let index = shade_lsp::text::LineIndex::new(text);
        let end = index.position(text.len());
        let uri = self.uri.clone();
        for &(l, ch) in positions {
            poke(&mut self.c, &uri, l % (end.line + 2), ch % 120);
        }
        whole_file(&mut self.c, &uri);
        self.c.drain();
    }
}

fn examples() -> Vec<String> {
    shade_files("examples/shaders").iter().filter_map(|p| std::fs::read_to_string(p).ok()).collect()
}

fn positions() -> impl Strategy<Value = Vec<(u32, u32)>> {
    prop::collection::vec((any::<u32>(), any::<u32>()), 3..6)
}

#[test]
fn fuzz_inputs_never_fail() {
    let f = RefCell::new(Fuzz::new());
    let run = |name: &str, strategy: BoxedStrategy<String>| {
        runner()
            .run(&(strategy, positions()), |(text, pos)| {
                f.borrow_mut().case(&text, &pos);
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    };
    run(
        "random bytes",
        prop::collection::vec(any::<u8>(), 0..400).prop_map(|b| String::from_utf8_lossy(&b).into_owned()).boxed(),
    );
    run(
        "token streams",
        prop::collection::vec(prop::sample::select(VOCABULARY), 0..80).prop_map(|t| t.join(" ")).boxed(),
    );
    let texts = examples();
    let n = texts.len();
    run(
        "mutated examples",
        (0..n, prop::collection::vec(mutation(), 1..6)).prop_map(move |(i, m)| apply(&texts[i], &m)).boxed(),
    );
    f.into_inner().c.shutdown();
}

/// Incremental edits at random ranges, with the server's text and ours
/// kept in step: hover at the end of the edit must answer for our text.
#[test]
fn random_incremental_edits() {
    let mut f = Fuzz::new();
    let start = std::fs::read_to_string(workspace().join("examples/shaders/marble.shade")).expect("marble");
    f.case(&start, &[]);
    let state = RefCell::new((f, start));
    runner()
        .run(&(any::<usize>(), 0usize..30, prop::sample::select(VOCABULARY)), |(a, n, ins)| {
            let (f, text) = &mut *state.borrow_mut();
            let len = text.len().max(1);
            let mut a = a % len;
            while !text.is_char_boundary(a) {
                a -= 1;
            }
            let mut b = (a + n).min(text.len());
            while !text.is_char_boundary(b) {
                b -= 1;
            }
            let index = shade_lsp::text::LineIndex::new(text);
            let (ra, rb) = (index.position(a), index.position(b));
            f.version += 1;
            f.c.notify(
                "textDocument/didChange",
                json!({ "textDocument": { "uri": f.uri, "version": f.version }, "contentChanges": [{ "range": { "start": ra, "end": rb }, "text": ins }] }),
            );
            text.replace_range(a..b, ins);
            let _ = f.c.diagnostics(&f.uri);
            let p = shade_lsp::text::LineIndex::new(text).position(a);
            let uri = f.uri.clone();
            poke(&mut f.c, &uri, p.line, p.character);
            Ok(())
        })
        .expect("incremental edits");
    let (mut f, text) = state.into_inner();
    // The server's text is ours: its symbols name what our text defines.
    let syms = f.c.request("textDocument/documentSymbol", json!({ "textDocument": { "uri": f.uri } }));
    let (ast, _) = shade_syntax::parse(shade_diag::FileId(0), &text);
    assert_eq!(syms.as_array().map(|a| a.len()).unwrap_or(0), ast.items.len(), "{text}");
    f.c.shutdown();
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Latency of each request on the largest example, and on a file of 40
/// copies of the helper library (with the names made unique). Printed;
/// the bound (the median of 5 runs under 200 ms on the example) is
/// generous, so the test is not flaky on a loaded machine.
#[test]
fn latency() {
    let largest = shade_files("examples/shaders")
        .into_iter()
        .max_by_key(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0))
        .expect("an example");
    let lib = std::fs::read_to_string(workspace().join("examples/shaders/library.shade")).expect("library");
    let (ast, _) = shade_syntax::parse(shade_diag::FileId(0), &lib);
    let names: Vec<String> = ast
        .items
        .iter()
        .filter_map(|i| match i {
            shade_syntax::ast::Item::Function(f) | shade_syntax::ast::Item::Surface(f) => Some(f.name.name.clone()),
            _ => None,
        })
        .collect();
    let mut big = String::new();
    for k in 0..40 {
        let mut copy = lib.clone();
        for n in &names {
            copy = replace_word(&copy, n, &format!("{n}_{k}"));
        }
        big.push_str(&copy);
    }
    let dir = TempDir::new("latency");
    let big_path = dir.write("big.shade", &big);
    for (label, path, text, bound) in [
        (
            largest.file_name().unwrap().to_string_lossy().into_owned(),
            largest.clone(),
            std::fs::read_to_string(&largest).unwrap(),
            Some(Duration::from_millis(200)),
        ),
        (format!("big.shade ({} bytes)", big.len()), big_path, big.clone(), None),
    ] {
        let mut c = Client::start(Some(&workspace()));
        let uri = c.open(&path, &text);
        let _ = c.diagnostics(&uri);
        let mid = shade_lsp::text::LineIndex::new(&text).position(text.rfind("return").unwrap_or(0) + 8);
        let at = json!({ "textDocument": { "uri": uri }, "position": mid });
        let doc = json!({ "textDocument": { "uri": uri } });
        let mut refs = at.clone();
        refs["context"] = json!({ "includeDeclaration": true });
        let mut report = Vec::new();
        let mut time = |name: &str, f: &mut dyn FnMut(&mut Client)| {
            let runs: Vec<Duration> = (0..5)
                .map(|_| {
                    let t = Instant::now();
                    f(&mut c);
                    t.elapsed()
                })
                .collect();
            let m = median(runs);
            report.push(format!("{name} {:.2} ms", m.as_secs_f64() * 1e3));
            if let Some(b) = bound {
                assert!(m < b, "{name} took {m:?} on {label}");
            }
        };
        let mut version = 1;
        time("change+diagnostics", &mut |c| {
            version += 1;
            c.notify(
                "textDocument/didChange",
                json!({ "textDocument": { "uri": uri, "version": version }, "contentChanges": [{ "text": text }] }),
            );
            let _ = c.diagnostics(&uri);
        });
        for method in
            ["textDocument/hover", "textDocument/definition", "textDocument/completion", "textDocument/signatureHelp"]
        {
            time(method.trim_start_matches("textDocument/"), &mut |c| {
                let _ = c.request(method, at.clone());
            });
        }
        time("references", &mut |c| {
            let _ = c.request("textDocument/references", refs.clone());
        });
        for method in ["textDocument/documentSymbol", "textDocument/semanticTokens/full"] {
            time(method.trim_start_matches("textDocument/"), &mut |c| {
                let _ = c.request(method, doc.clone());
            });
        }
        println!("latency on {label} (median of 5): {}", report.join(", "));
        c.shutdown();
    }
}

fn replace_word(text: &str, word: &str, with: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find(word) {
        let before = rest[..i].chars().next_back();
        let after = rest[i + word.len()..].chars().next();
        let ident = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
        out.push_str(&rest[..i]);
        out.push_str(if ident(before) || ident(after) { word } else { with });
        rest = &rest[i + word.len()..];
    }
    out.push_str(rest);
    out
}

/// Very deep inputs (as the front end's deep tests make them): a sum of
/// 100,000 terms, blocks nested past the limit, 20,000 nested parentheses.
#[test]
fn deep_inputs() {
    let dir = TempDir::new("deep");
    let sum = format!("float f() {{ return {}1.0; }}\n", "1.0 + ".repeat(100_000));
    let blocks = format!("surface s() {{ {} return phong(); {} }}\n", "{ ".repeat(1500), "} ".repeat(1500));
    let parens = format!("float g() {{ return {}1.0{}; }}\n", "(".repeat(20_000), ")".repeat(20_000));
    let mut c = Client::start(Some(&dir.0));
    for (name, text) in [("sum", sum), ("blocks", blocks), ("parens", parens)] {
        let path = dir.write(&format!("{name}.shade"), &text);
        let uri = c.open(&path, &text);
        let _ = c.diagnostics(&uri);
        let index = shade_lsp::text::LineIndex::new(&text);
        for o in [0, 20, text.len() / 2, text.len() - 5, text.len()] {
            let p = index.position(o);
            poke(&mut c, &uri, p.line, p.character);
        }
        whole_file(&mut c, &uri);
        c.notify("textDocument/didClose", json!({ "textDocument": { "uri": uri } }));
        c.drain();
    }
    c.shutdown();
}
