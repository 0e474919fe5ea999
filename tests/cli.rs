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

/// `--filter`: the three modes by name on every command that has it, an
/// unknown one refused with the list, and `bandlimit` visibly band-limits.
#[test]
fn filter_modes_on_the_command_line() {
    let (code, out, err) = shadec(&["tree", "examples/shaders/stripes.shade", "--expanded", "--filter", "bandlimit"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("= erfc") || out.contains("= exp"), "the smoothed sine damps by exp: {out}");
    let (_, plain, _) = shadec(&["tree", "examples/shaders/stripes.shade", "--expanded"]);
    assert!(out.lines().count() > plain.lines().count(), "band-limiting adds its rules");
    let (code, _, err) = shadec(&["tree", "examples/shaders/stripes.shade", "--filter", "bandlimit"]);
    assert_eq!(code, 2, "--filter needs --expanded: {err}");
    let (code, _, err) = shadec(&["render", "examples/scenes/stripes.toml", "--filter", "blur", "-o", "x.png"]);
    assert_eq!(code, 2);
    for name in ["off", "footprint", "bandlimit"] {
        assert!(err.contains(name), "the error lists `{name}`: {err}");
    }
    let dir = std::env::temp_dir().join(format!("shadec-filter-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let wgsl = dir.join("stripes.wgsl");
    let (code, _, err) = shadec(&[
        "compile",
        "examples/shaders/stripes.shade",
        "--filter",
        "bandlimit",
        "-o",
        wgsl.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) =
        shadec(&["compile", "examples/shaders/stripes.shade", "-o", dir.join("plain.wgsl").to_str().expect("path")]);
    assert_eq!(code, 0, "{err}");
    let band = std::fs::read_to_string(&wgsl).expect("band-limited WGSL");
    let plain = std::fs::read_to_string(dir.join("plain.wgsl")).expect("plain WGSL");
    assert!(band.len() > plain.len() && band.contains("exp("), "the band-limited module holds the smoothed sine");
    for filter in ["off", "footprint", "bandlimit"] {
        let png = dir.join(format!("{filter}.png"));
        let (code, _, err) = shadec(&[
            "render",
            "examples/scenes/stripes.toml",
            "--size",
            "32x24",
            "--filter",
            filter,
            "-q",
            "-o",
            png.to_str().expect("path"),
        ]);
        assert_eq!(code, 0, "{filter}: {err}");
    }
    let img = |f: &str| image::open(dir.join(format!("{f}.png"))).expect("png").to_rgb8();
    // Point samples of sin(200 x) alias; the band-limited far field is
    // smooth, so its image differs from the point-sampled one.
    assert_ne!(img("off").as_raw(), img("bandlimit").as_raw());
    let _ = std::fs::remove_dir_all(&dir);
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
