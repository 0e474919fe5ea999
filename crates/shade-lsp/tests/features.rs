//! Each feature through the protocol.

use std::path::Path;

use serde_json::{Value, json};
use shade_check::FsLoader;
use shade_lsp::text::LineIndex;

use crate::common::{Client, TempDir, pos, uri};

/// What the checker reports for a file, as (code, range, message, json).
fn expected(path: &Path, text: &str) -> Vec<(String, Value, String, Value)> {
    let checked = shade_check::check_source(&path.display().to_string(), path, text.to_string(), &mut FsLoader);
    let index = LineIndex::new(text);
    checked
        .diagnostics
        .iter()
        .filter(|d| d.primary_span().is_some_and(|s| s.file.0 == 0))
        .map(|d| {
            let s = d.primary_span().expect("primary");
            let range = serde_json::to_value(index.range(s.start as usize, s.end as usize)).expect("range");
            (d.code.0.to_string(), range, d.message.clone(), shade_diag::to_json(d, &checked.sources))
        })
        .collect()
}

fn got(diags: &[Value]) -> Vec<(String, Value, String, Value)> {
    diags
        .iter()
        .map(|d| {
            let first = d["message"].as_str().unwrap_or("").lines().next().unwrap_or("").to_string();
            (d["code"].as_str().unwrap_or("").to_string(), d["range"].clone(), first, d["data"].clone())
        })
        .collect()
}

const BROKEN: &str = "/// Twice.\nfloat twice(float x) { return 2.0 * x; }\nfloat twice(float y) { return y; }\n\nsurface s(float unused = 1.0) {\n    float a = missing + 1.0;\n    vec3 v = vec3(a);\n    color c = v;\n    return phong(kd: c);\n}\n\nfloat g(float q) { return q + true; }\n";

#[test]
fn diagnostics_on_open_and_change_match_the_checker() {
    let dir = TempDir::new("diag");
    let path = dir.write("broken.shade", BROKEN);
    let mut c = Client::start(Some(&dir.0));
    let u = c.open(&path, BROKEN);
    let diags = c.diagnostics(&u);
    let want = expected(&path, BROKEN);
    assert!(want.len() >= 3, "the example should have several problems: {want:?}");
    assert_eq!(got(&diags), want);
    // Help lines, notes and secondary labels come along.
    let dup = diags.iter().find(|d| d["code"] == "E0204").expect("duplicate definition");
    assert!(dup["message"].as_str().unwrap().contains("help: rename one of them"), "{dup}");
    let related = dup["relatedInformation"].as_array().expect("related locations");
    assert!(related.iter().any(|r| r["message"] == "first defined here" && r["location"]["uri"] == u.as_str()));
    assert_eq!(dup["severity"], 1);

    // An incremental change: `missing` becomes `1.0`.
    let (line, ch) = pos(BROKEN, "missing", 0);
    c.notify(
        "textDocument/didChange",
        json!({
            "textDocument": { "uri": u, "version": 2 },
            "contentChanges": [{ "range": { "start": { "line": line, "character": ch }, "end": { "line": line, "character": ch + 7 } }, "text": "1.0" }]
        }),
    );
    let diags = c.diagnostics(&u);
    let fixed = BROKEN.replace("missing", "1.0");
    let want = expected(&path, &fixed);
    assert_eq!(got(&diags), want);
    assert!(!diags.iter().any(|d| d["code"] == "E0301"), "{diags:?}");
    // Hover sees the new text.
    let (line, ch) = pos(&fixed, "a = 1.0", 4);
    let h = c.at("textDocument/hover", &u, line, ch);
    assert!(h["contents"]["value"].as_str().unwrap().contains("float"), "{h}");
    c.shutdown();
}

const LIB: &str = "//! Helpers.\n\n/// Perlin's bias.\nfloat bias(float b, float t = 0.5) {\n    return pow(t, log(b) / log(0.5));\n}\n";
const MAIN: &str = "import \"lib.shade\";\n\n/// A marble-ish surface.\nsurface s(float scale = 3.0, texture tex = \"none.png\") {\n    float n = fbm(P * scale, octaves: 4);\n    float k = bias(b: n, t: 0.25);\n    color c = sample(tex, uv, repeat);\n    return phong(kd: c * k);\n}\n";

fn project() -> (TempDir, std::path::PathBuf, std::path::PathBuf) {
    let dir = TempDir::new("proj");
    let lib = dir.write("lib.shade", LIB);
    let main = dir.write("main.shade", MAIN);
    (dir, lib, main)
}

#[test]
fn hover_shows_signatures_docs_types_and_defaults() {
    let (dir, _lib, main) = project();
    let mut c = Client::start(Some(&dir.0));
    let u = c.open(&main, MAIN);
    let _ = c.diagnostics(&u);
    let hover = |c: &mut Client, needle: &str, delta: usize| -> String {
        let (l, ch) = pos(MAIN, needle, delta);
        let h = c.at("textDocument/hover", &u, l, ch);
        h["contents"]["value"].as_str().unwrap_or("").to_string()
    };
    let fbm = hover(&mut c, "fbm(", 1);
    assert!(fbm.contains("fbm(vec3 p, int octaves = 6, float lacunarity = 2.0, float gain = 0.5) -> float"), "{fbm}");
    let doc = shade_ir::builtins::overloads("fbm")[0].doc;
    assert!(!doc.is_empty() && fbm.contains(doc), "{fbm}");
    let bias = hover(&mut c, "bias(", 1);
    assert!(bias.contains("float bias(float b, float t = 0.5)") && bias.contains("Perlin's bias."), "{bias}");
    assert!(bias.contains("lib.shade"), "{bias}");
    let scale = hover(&mut c, "P * scale", 5);
    assert!(scale.contains("float scale = 3.0") && scale.contains("parameter of surface `s`"), "{scale}");
    let n = hover(&mut c, "b: n", 3);
    assert!(n.contains("float n") && n.contains("local variable"), "{n}");
    let times = hover(&mut c, "P * scale", 2);
    assert!(times.contains("vec3"), "the type of `P * scale`: {times}");
    let p = hover(&mut c, "P * scale", 0);
    assert!(p.contains("vec3 P"), "{p}");
    let wrap = hover(&mut c, "repeat", 1);
    assert!(wrap.contains("wrap repeat"), "{wrap}");
    let octaves = hover(&mut c, "octaves: 4", 2);
    assert!(octaves.contains("int octaves = 6"), "{octaves}");
    let surface = hover(&mut c, "surface s", 8);
    assert!(surface.contains("surface s(float scale = 3.0, texture tex = \"none.png\")"), "{surface}");
    assert!(surface.contains("A marble-ish surface."), "{surface}");
    let import = hover(&mut c, "lib.shade", 2);
    assert!(import.contains("Helpers."), "{import}");
    c.shutdown();
}

const ANNOTATED: &str = "surface s(\n    /// Stripes per unit.\n    float scale = 3.0 [[ min = 0.1,\n        max = 20, label = \"Scale\" ]],\n) {\n    return phong(kd: color(scale));\n}\n";

#[test]
fn hover_on_a_parameter_shows_its_metadata_and_docs() {
    let dir = TempDir::new("annotated");
    let main = dir.write("main.shade", ANNOTATED);
    let mut c = Client::start(Some(&dir.0));
    let u = c.open(&main, ANNOTATED);
    let diags = c.diagnostics(&u);
    assert!(diags.is_empty(), "{diags:?}");
    for (needle, delta) in [("color(scale)", 7), ("scale = 3.0", 1)] {
        let (l, ch) = pos(ANNOTATED, needle, delta);
        let h = c.at("textDocument/hover", &u, l, ch);
        let text = h["contents"]["value"].as_str().unwrap_or("");
        assert!(text.contains("float scale = 3.0"), "{text}");
        assert!(text.contains("[[ min = 0.1, max = 20, label = \"Scale\" ]]"), "{text}");
        assert!(text.contains("Stripes per unit."), "{text}");
    }
    c.shutdown();
}

fn range_text<'a>(text: &'a str, r: &Value) -> &'a str {
    let index = LineIndex::new(text);
    let p = |v: &Value| lsp_types::Position {
        line: v["line"].as_u64().unwrap() as u32,
        character: v["character"].as_u64().unwrap() as u32,
    };
    &text[index.offset(p(&r["start"]))..index.offset(p(&r["end"]))]
}

#[test]
fn definition_and_references_cross_imports() {
    let (dir, lib, main) = project();
    let mut c = Client::start(Some(&dir.0));
    let u = c.open(&main, MAIN);
    let _ = c.diagnostics(&u);
    let lib_uri = uri(&lib);
    // A function of the imported file.
    let (l, ch) = pos(MAIN, "bias(", 2);
    let d = c.at("textDocument/definition", &u, l, ch);
    assert_eq!(d["uri"], lib_uri.as_str(), "{d}");
    assert_eq!(range_text(LIB, &d["range"]), "bias");
    assert_eq!(d["range"]["start"]["line"], 3);
    // A named argument: the parameter in the other file.
    let (l, ch) = pos(MAIN, "t: 0.25", 0);
    let d = c.at("textDocument/definition", &u, l, ch);
    assert_eq!(d["uri"], lib_uri.as_str());
    assert_eq!(range_text(LIB, &d["range"]), "t");
    // The import string: the file.
    let (l, ch) = pos(MAIN, "lib.shade", 1);
    let d = c.at("textDocument/definition", &u, l, ch);
    assert_eq!(d["uri"], lib_uri.as_str());
    // A variable.
    let (l, ch) = pos(MAIN, "b: n", 3);
    let d = c.at("textDocument/definition", &u, l, ch);
    assert_eq!(d["uri"], u.as_str());
    assert_eq!(d["range"]["start"]["line"], 4);
    assert_eq!(range_text(MAIN, &d["range"]), "n");
    // A built-in has no definition in source.
    let (l, ch) = pos(MAIN, "fbm", 1);
    assert_eq!(c.at("textDocument/definition", &u, l, ch), Value::Null);

    // References of `bias` from its own file, which is not open: the
    // workspace is searched.
    let (l, ch) = pos(LIB, "bias(", 1);
    let refs = c.request(
        "textDocument/references",
        json!({ "textDocument": { "uri": lib_uri }, "position": { "line": l, "character": ch }, "context": { "includeDeclaration": true } }),
    );
    let refs = refs.as_array().expect("locations");
    assert_eq!(refs.len(), 2, "{refs:?}");
    assert!(refs.iter().any(|r| r["uri"] == u.as_str() && range_text(MAIN, &r["range"]) == "bias"));
    assert!(refs.iter().any(|r| r["uri"] == lib_uri.as_str() && range_text(LIB, &r["range"]) == "bias"));
    // Parameter `t` of bias: its declaration, its use and the named argument.
    let (l, ch) = pos(LIB, "float t", 6);
    let refs = c.request(
        "textDocument/references",
        json!({ "textDocument": { "uri": lib_uri }, "position": { "line": l, "character": ch }, "context": { "includeDeclaration": false } }),
    );
    let refs = refs.as_array().expect("locations");
    assert_eq!(refs.len(), 2, "{refs:?}");
    c.shutdown();
}

#[test]
fn completion_offers_builtins_as_snippets_variables_imports_and_paths() {
    let (dir, _lib, main) = project();
    dir.write("more/extra.shade", "float extra() { return 1.0; }\n");
    let mut c = Client::start(Some(&dir.0));
    let text = MAIN.replace("    return phong", "    float z = \n    return phong");
    let u = c.open(&main, &text);
    let _ = c.diagnostics(&u);
    let (l, ch) = pos(&text, "float z = ", 10);
    let items = c.at("textDocument/completion", &u, l, ch);
    let items = items.as_array().expect("a list");
    let find = |label: &str| items.iter().find(|i| i["label"] == label).unwrap_or_else(|| panic!("no `{label}`"));
    let fbm = find("fbm");
    assert_eq!(fbm["insertTextFormat"], 2, "a snippet: {fbm}");
    assert_eq!(fbm["insertText"], "fbm(${1:p})");
    let named = find("fbm(…named)");
    assert_eq!(named["insertText"], "fbm(${1:p}, octaves: ${2:6}, lacunarity: ${3:2.0}, gain: ${4:0.5})");
    assert_eq!(find("bias")["insertText"], "bias(${1:b})");
    for label in ["n", "k", "c", "scale", "tex", "P", "uv", "PI", "repeat", "mirror", "vec3", "if"] {
        find(label);
    }
    assert!(!items.iter().any(|i| i["label"] == "z"), "`z` is not in scope in its own initializer");
    // Named arguments of the call being written.
    let text2 = MAIN.replace("octaves: 4", "octaves: 4, ");
    c.notify(
        "textDocument/didChange",
        json!({ "textDocument": { "uri": u, "version": 3 }, "contentChanges": [{ "text": text2 }] }),
    );
    let _ = c.diagnostics(&u);
    let (l, ch) = pos(&text2, "octaves: 4, ", 12);
    let items = c.at("textDocument/completion", &u, l, ch);
    let labels: Vec<&str> = items.as_array().unwrap().iter().filter_map(|i| i["label"].as_str()).collect();
    assert!(labels.contains(&"gain:") && labels.contains(&"lacunarity:"), "{labels:?}");
    assert!(!labels.contains(&"octaves:"), "already given: {labels:?}");
    // Import paths.
    let text3 = format!("import \"\";\n{MAIN}");
    c.notify(
        "textDocument/didChange",
        json!({ "textDocument": { "uri": u, "version": 4 }, "contentChanges": [{ "text": text3 }] }),
    );
    let _ = c.diagnostics(&u);
    let items = c.at("textDocument/completion", &u, 0, 8);
    let labels: Vec<&str> = items.as_array().unwrap().iter().filter_map(|i| i["label"].as_str()).collect();
    assert!(labels.contains(&"lib.shade") && labels.contains(&"more/"), "{labels:?}");
    assert!(!labels.contains(&"main.shade"), "not itself: {labels:?}");
    c.shutdown();
}

#[test]
fn signature_help_follows_the_argument() {
    let (dir, _lib, main) = project();
    let mut c = Client::start(Some(&dir.0));
    let text = MAIN.replace("fbm(P * scale, octaves: 4);", "fbm(P * scale, gain: ");
    let u = c.open(&main, &text);
    let _ = c.diagnostics(&u);
    let (l, ch) = pos(&text, "gain: ", 6);
    let h = c.at("textDocument/signatureHelp", &u, l, ch);
    let sig = &h["signatures"][h["activeSignature"].as_u64().unwrap() as usize];
    assert!(sig["label"].as_str().unwrap().starts_with("fbm(vec3 p"), "{h}");
    assert_eq!(h["activeParameter"], 3, "`gain` is the fourth parameter: {h}");
    let (l, ch) = pos(&text, "fbm(", 4);
    let h = c.at("textDocument/signatureHelp", &u, l, ch);
    assert_eq!(h["activeParameter"], 0);
    // A function of the imported file.
    let (l, ch) = pos(&text, "b: n, t", 6);
    let h = c.at("textDocument/signatureHelp", &u, l, ch);
    assert_eq!(h["signatures"][0]["label"], "float bias(float b, float t = 0.5)");
    assert_eq!(h["activeParameter"], 1);
    // Outside any call.
    assert_eq!(c.at("textDocument/signatureHelp", &u, 0, 0), Value::Null);
    c.shutdown();
}

#[test]
fn document_symbols_and_semantic_tokens() {
    let (dir, _lib, main) = project();
    let mut c = Client::start(Some(&dir.0));
    let u = c.open(&main, MAIN);
    let _ = c.diagnostics(&u);
    let syms = c.request("textDocument/documentSymbol", json!({ "textDocument": { "uri": u } }));
    let syms = syms.as_array().expect("symbols");
    let names: Vec<&str> = syms.iter().filter_map(|s| s["name"].as_str()).collect();
    assert_eq!(names, ["lib.shade", "s"]);
    let params: Vec<&str> = syms[1]["children"].as_array().unwrap().iter().filter_map(|s| s["name"].as_str()).collect();
    assert_eq!(params, ["scale", "tex"]);
    assert_eq!(syms[1]["children"][0]["detail"], "float scale = 3.0");

    let toks = c.request("textDocument/semanticTokens/full", json!({ "textDocument": { "uri": u } }));
    let data: Vec<u64> = toks["data"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert_eq!(data.len() % 5, 0);
    // Decode and find `fbm`: a function from the default library.
    let (mut line, mut col) = (0, 0);
    let mut found = Vec::new();
    for t in data.chunks(5) {
        if t[0] > 0 {
            col = 0;
        }
        line += t[0];
        col += t[1];
        found.push((line, col, t[2], t[3], t[4]));
    }
    let (l, ch) = pos(MAIN, "fbm", 0);
    let fbm = found.iter().find(|t| t.0 == l as u64 && t.1 == ch as u64).expect("a token at fbm");
    assert_eq!((fbm.2, fbm.3, fbm.4), (3, 2, 2), "length 3, function, defaultLibrary");
    let (l, ch) = pos(MAIN, "scale,", 0);
    assert!(found.iter().any(|t| t.0 == l as u64 && t.1 == ch as u64 && t.3 == 3), "parameter `scale` in the call");
    assert!(found.iter().any(|t| t.0 == 0 && t.1 == 0 && t.3 == 0), "`import` is a keyword");
    c.shutdown();
}

#[test]
fn importers_see_changes_deleted_files_and_cycles() {
    let (dir, lib, main) = project();
    let mut c = Client::start(Some(&dir.0));
    let u = c.open(&main, MAIN);
    let diags = c.diagnostics(&u);
    assert!(!diags.iter().any(|d| d["severity"] == 1), "{diags:?}");
    // Opening the imported file and breaking it: its importer is checked again.
    let lib_uri = c.open(&lib, LIB);
    let _ = c.diagnostics(&lib_uri);
    let _ = c.diagnostics(&u);
    c.notify(
        "textDocument/didChange",
        json!({ "textDocument": { "uri": lib_uri, "version": 2 }, "contentChanges": [{ "text": LIB.replace("float bias", "float bias_renamed") }] }),
    );
    let diags = c.diagnostics(&u);
    assert!(diags.iter().any(|d| d["code"] == "E0401" || d["message"].as_str().unwrap().contains("bias")), "{diags:?}");
    c.notify("textDocument/didClose", json!({ "textDocument": { "uri": lib_uri } }));
    let diags = c.diagnostics(&u);
    assert!(!diags.iter().any(|d| d["severity"] == 1), "closed: the disk's text again: {diags:?}");

    // The imported file is deleted.
    std::fs::remove_file(&lib).expect("delete");
    c.notify("workspace/didChangeWatchedFiles", json!({ "changes": [{ "uri": lib_uri, "type": 3 }] }));
    let diags = c.diagnostics(&u);
    assert!(diags.iter().any(|d| d["code"] == "E0201"), "{diags:?}");
    let (l, ch) = pos(MAIN, "bias(", 1);
    let h = c.at("textDocument/hover", &u, l, ch);
    assert_eq!(h, Value::Null, "an unknown function has no hover");
    let _ = c.at("textDocument/completion", &u, l, ch);
    let _ = c.at("textDocument/definition", &u, l, ch);

    // The import becomes a cycle.
    let cyc = "import \"main.shade\";\nfloat bias(float b, float t = 0.5) { return b * t; }\n";
    std::fs::write(&lib, cyc).expect("write");
    c.drain();
    c.notify("workspace/didChangeWatchedFiles", json!({ "changes": [{ "uri": lib_uri, "type": 1 }] }));
    // Checking main.shade finds the cycle at the import in lib.shade.
    let diags = c.diagnostics(&lib_uri);
    assert!(diags.iter().any(|d| d["code"] == "E0202"), "{diags:?}");
    let (l, ch) = pos(MAIN, "bias(", 1);
    let d = c.at("textDocument/definition", &u, l, ch);
    assert_eq!(d["uri"], lib_uri.as_str());
    let _ = c.at("textDocument/hover", &u, l, ch);
    let refs = c.request(
        "textDocument/references",
        json!({ "textDocument": { "uri": u }, "position": { "line": l, "character": ch }, "context": { "includeDeclaration": true } }),
    );
    assert_eq!(refs.as_array().unwrap().len(), 2, "{refs}");
    // With both open, each file shows the cycle seen from the other.
    c.drain();
    c.open(&lib, cyc);
    let diags = c.diagnostics(&u);
    assert!(diags.iter().any(|d| d["code"] == "E0202"), "{diags:?}");
    c.shutdown();
}

#[test]
fn unknown_requests_are_errors_not_crashes() {
    let mut c = Client::start(None);
    let r = c.request_raw("textDocument/formatting", json!({ "textDocument": { "uri": "file:///nowhere.shade" }, "options": { "tabSize": 4, "insertSpaces": true } }));
    assert!(r.response_result.is_err());
    let r = c.request_raw("textDocument/hover", json!({ "bad": true }));
    assert!(r.response_result.is_err());
    // A document that is not open and not on disk.
    assert_eq!(c.at("textDocument/hover", "file:///nowhere/at/all.shade", 0, 0), Value::Null);
    // A document that is not a file.
    c.notify("textDocument/didOpen", json!({ "textDocument": { "uri": "untitled:Untitled-1", "languageId": "shade", "version": 1, "text": "surface s() { return phong(kd: color(x)); }" } }));
    let diags = c.diagnostics("untitled:Untitled-1");
    assert!(diags.iter().any(|d| d["code"] == "E0301"), "{diags:?}");
    c.shutdown();
}
