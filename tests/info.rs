//! `shadec info`: the description of a file's surfaces, from shade-info.

use std::process::Command;

use crate::common::{root, shade_files};

fn shadec(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shadec")).args(args).current_dir(root()).output().expect("run shadec");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn schema() -> jsonschema::Validator {
    let text = std::fs::read_to_string(root().join("docs/info.schema.json")).expect("docs/info.schema.json");
    assert_eq!(text, shade_info::SCHEMA, "shade-info embeds the schema in docs/");
    let schema: serde_json::Value = serde_json::from_str(&text).expect("the schema is JSON");
    jsonschema::draft202012::new(&schema).expect("the schema is a valid draft 2020-12 schema")
}

fn relative(path: &std::path::Path) -> String {
    path.strip_prefix(root()).unwrap_or(path).to_string_lossy().replace('\\', "/")
}

#[test]
fn every_example_matches_the_schema() {
    let validator = schema();
    let files = shade_files("examples/shaders");
    assert!(files.len() >= 12, "found only {} examples", files.len());
    let mut described = 0;
    for path in files {
        let file = relative(&path);
        let (code, out, err) = shadec(&["info", &file, "--format", "json"]);
        assert_eq!(code, 0, "{file}: {err}");
        let value: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{file}: {e}\n{out}"));
        let errors: Vec<String> =
            validator.iter_errors(&value).map(|e| format!("{} at {}", e, e.instance_path())).collect();
        assert!(errors.is_empty(), "{file} does not match docs/info.schema.json:\n{}", errors.join("\n"));
        // The JSON reads back as the library's type, unchanged.
        let info: shade_info::Info = serde_json::from_value(value.clone()).expect("reads back as shade_info::Info");
        assert_eq!(serde_json::to_value(&info).expect("serializes"), value, "{file}");
        described += info.surfaces.len();
        let (code, _, err) = shadec(&["info", &file]);
        assert_eq!(code, 0, "{file}: {err}");
    }
    assert!(described >= 15, "described only {described} surfaces");
}

#[test]
fn every_example_parameter_is_annotated() {
    for path in shade_files("examples/shaders") {
        let file = relative(&path);
        let (_, out, _) = shadec(&["info", &file, "--format", "json"]);
        let info: shade_info::Info = serde_json::from_str(&out).expect("info JSON");
        for s in &info.surfaces {
            assert!(!s.doc.is_empty(), "{file}: surface {} has no /// doc", s.name);
            for p in &s.params {
                assert!(
                    p.meta.label.is_some() && (p.meta.widget.is_some() || p.meta.min.is_some()),
                    "{file}: {}.{}",
                    s.name,
                    p.name
                );
            }
            for t in &s.textures {
                assert!(t.meta.label.is_some(), "{file}: texture {}.{}", s.name, t.name);
            }
        }
    }
}

#[test]
fn marble_json() {
    let (code, out, err) = shadec(&["info", "examples/shaders/marble.shade", "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    insta::assert_snapshot!(out);
}

#[test]
fn marble_human() {
    let (code, out, err) = shadec(&["info", "examples/shaders/marble.shade"]);
    assert_eq!(code, 0, "{err}");
    insta::assert_snapshot!(out);
}

/// Textures (two ways of reading one slot is not in the gallery, but two
/// slots are), one surface chosen by name.
#[test]
fn bricks_json_one_surface() {
    let (code, out, err) =
        shadec(&["info", "examples/shaders/bricks.shade", "--surface", "bricks", "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let info: shade_info::Info = serde_json::from_str(&out).expect("info JSON");
    let s = info.surface("bricks").expect("bricks");
    let slots: Vec<(&str, Option<&str>, &str, &str)> = s
        .textures
        .iter()
        .map(|t| (t.name.as_str(), t.default_file.as_deref(), t.reads[0].sampled_by.as_str(), t.reads[0].name.as_str()))
        .collect();
    assert_eq!(
        slots,
        [
            ("albedo", Some("../textures/brick_albedo.png"), "sample", "tex_albedo"),
            ("bumps", Some("../textures/brick_normal.png"), "sample_normal", "tex_bumps"),
        ]
    );
    assert_eq!(s.textures[1].reads[0].color_space, shade_info::ColorSpace::Linear);
    assert_eq!(s.textures[0].wrap, ["repeat"]);
    // The layout is the back end's: the same offsets the WGSL header states.
    let (_, wgsl, _) = shadec(&["compile", "examples/shaders/bricks.shade", "-o", "-"]);
    for p in &s.params {
        let line = format!("params_bricks.{}: {} at byte {} =", p.name, p.wgsl_type, p.offset);
        assert!(wgsl.contains(&line), "the WGSL header lacks `{line}`");
    }
}

#[test]
fn bad_input_is_a_diagnostic_and_an_exit_status() {
    let (code, out, err) = shadec(&["info", "examples/shaders/no_such_file.shade"]);
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty() && err.contains("cannot read"), "{err}");

    let (code, out, err) =
        shadec(&["info", "tests/data/bad/missing_semicolon.shade", "--format", "json", "--color", "never"]);
    assert_eq!(code, 1, "{err}");
    assert!(out.is_empty(), "{out}");
    assert!(err.contains("error[E01") && err.contains("missing_semicolon.shade:"), "{err}");

    let (code, _, err) = shadec(&["info", "tests/data/bad/meta_unfit.shade", "--color", "never"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("error[E0806]") && err.contains("meta_unfit.shade:3:41"), "{err}");

    let (code, out, err) = shadec(&["info", "examples/shaders/marble.shade", "--surface", "marbel"]);
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty(), "{out}");
    assert!(err.contains("no surface `marbel`") && err.contains("did you mean `marble`?"), "{err}");

    let (code, _, err) = shadec(&["info", "examples/shaders/library.shade"]);
    assert_eq!(code, 0, "{err}");
}

/// A module with every surface's parameters in one block
/// (`ParamBlocks::Packed`, as the GPU renderer compiles scenes) is
/// described as the schema says, and reads back unchanged.
#[test]
fn packed_parameter_blocks_match_the_schema() {
    let validator = schema();
    let path = root().join("examples/shaders/bricks.shade");
    let text = std::fs::read_to_string(&path).expect("bricks.shade");
    let checked = shade_check::check_source("bricks.shade", &path, text, &mut shade_check::FsLoader);
    assert!(!checked.has_errors());
    let layout = shade_wgsl::Layout { params: shade_wgsl::ParamBlocks::Packed, ..Default::default() };
    let output =
        shade_wgsl::compile(&checked.program, &shade_wgsl::Options { layout, ..Default::default() }).expect("compiles");
    let info = shade_info::describe(&checked.program, &output, &checked.sources).expect("describes");
    let value = serde_json::to_value(&info).expect("serializes");
    let errors: Vec<String> =
        validator.iter_errors(&value).map(|e| format!("{} at {}", e, e.instance_path())).collect();
    assert!(errors.is_empty(), "does not match docs/info.schema.json:\n{}", errors.join("\n"));
    let blocks = value["bindings"]
        .as_array()
        .expect("bindings")
        .iter()
        .find(|b| b["resource"]["kind"] == "param_blocks")
        .unwrap_or_else(|| panic!("no packed block: {value}"));
    assert_eq!(blocks["name"], "sh_params");
    assert!(blocks["resource"]["blocks"].as_array().is_some_and(|b| !b.is_empty()), "{blocks}");
    let back: shade_info::Info = serde_json::from_value(value.clone()).expect("reads back");
    assert_eq!(serde_json::to_value(&back).expect("serializes"), value);
}
