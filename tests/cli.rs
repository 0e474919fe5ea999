//! The `shadec` binary: exit codes, locations, JSON.

use std::process::Command;

use crate::common::root;

fn shadec(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shadec")).args(args).current_dir(root()).output().expect("run shadec");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn example_files() -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(root().join("examples/shaders"))
        .expect("examples/shaders")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "shade"))
        .map(|p| p.strip_prefix(root()).unwrap_or(&p).to_string_lossy().into_owned())
        .collect();
    files.sort();
    files
}

#[test]
fn examples_check_with_exit_zero() {
    let files = example_files();
    assert!(files.len() >= 12, "expected the gallery of examples, found {}", files.len());
    let mut args = vec!["check", "--deny-warnings"];
    args.extend(files.iter().map(String::as_str));
    let (code, _, err) = shadec(&args);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn type_error_exits_one_with_location_and_help() {
    let (code, _, err) = shadec(&["check", "--color", "never", "tests/data/bad/vec3_to_color.shade"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("tests/data/bad/vec3_to_color.shade:"), "{err}");
    let has_line_col = err.lines().any(|l| {
        l.split("vec3_to_color.shade:").nth(1).is_some_and(|rest| {
            let mut it = rest.split(':');
            it.next().is_some_and(|a| a.trim().parse::<u32>().is_ok())
                && it.next().is_some_and(|b| b.trim().parse::<u32>().is_ok())
        })
    });
    assert!(has_line_col, "no file:line:col in\n{err}");
    assert!(err.contains("help: convert with `color(v)`"), "{err}");
}

#[test]
fn json_format_is_one_object_per_line() {
    let (code, out, _) = shadec(&[
        "check",
        "--format",
        "json",
        "tests/data/bad/five_syntax_errors.shade",
        "tests/data/bad/vec3_to_color.shade",
    ]);
    assert_eq!(code, 1);
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines.len() >= 6, "{out}");
    for line in lines {
        let v: serde_json::Value = serde_json::from_str(line).expect("each line is one JSON object");
        for key in ["severity", "code", "message", "file", "start", "end", "line", "column", "labels", "notes", "help"]
        {
            assert!(v.get(key).is_some(), "missing {key} in {line}");
        }
        assert!(v["line"].as_u64().is_some_and(|l| l >= 1));
    }
}

#[test]
fn five_syntax_errors_are_five_diagnostics() {
    let (code, out, _) = shadec(&["check", "--format", "json", "tests/data/bad/five_syntax_errors.shade"]);
    assert_eq!(code, 1);
    let errors = out.lines().filter(|l| l.contains("\"severity\":\"error\"")).count();
    assert_eq!(errors, 5, "{out}");
}

#[test]
fn io_problems_exit_two() {
    let (code, _, err) = shadec(&["check", "tests/data/no_such_file.shade"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read"), "{err}");
    let (code, _, _) = shadec(&["check"]);
    assert_eq!(code, 2, "usage error");
}

#[test]
fn warnings_fail_only_when_denied() {
    let file = "tests/data/warn/unused.shade";
    let (code, _, err) = shadec(&["check", file]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("W0001"), "{err}");
    let (code, _, _) = shadec(&["check", "--deny-warnings", file]);
    assert_eq!(code, 1);
}

#[test]
fn tree_prints_each_surface() {
    let (code, out, err) = shadec(&["tree", "examples/shaders/marble.shade"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("surface marble"), "{out}");
    assert!(out.contains("= turbulence"), "{out}");
    let (code, _, err) = shadec(&["tree", "examples/shaders/marble.shade", "--surface", "nope"]);
    assert_eq!(code, 2);
    assert!(err.contains("no surface `nope`"), "{err}");
}

#[test]
fn help_and_version() {
    let (code, out, _) = shadec(&["--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("Examples:"), "{out}");
    let (code, out, _) = shadec(&["--version"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("shadec "), "{out}");
}
