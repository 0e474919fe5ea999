//! `shadec stress`: the built-in grid, stiff cases and example surfaces in
//! f32 (and on a wgpu adapter) against f64; exit 0 when every bound holds
//! and no NaN or Inf appears (docs/accuracy.md, "Stress cases").

use std::process::Command;

use shade_conform::{ADAPTER_PACKAGE, WgpuRunner};

use crate::common::root;

fn stress(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .arg("stress")
        .args(args)
        .current_dir(root())
        .output()
        .expect("run shadec");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn examples() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("examples/shaders"))
        .expect("examples")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".shade") && n != "library.shade")
        .collect();
    v.sort();
    v
}

#[test]
fn stress_on_the_cpu_exits_0() {
    let (code, out, err) = stress(&[]);
    assert_eq!(code, 0, "stdout:\n{out}\nstderr:\n{err}");
    for name in examples() {
        assert!(out.contains(&format!("example   {name}: ")), "no row for {name}:\n{out}");
    }
    for stiff in ["sin(1e4 x + turbulence(P))", "phong q = 10000000.0", "fbm(P, 64)", "turbulence(P, 40)"] {
        assert!(out.contains(stiff), "no row for {stiff}");
    }
    assert!(err.contains(" 0 broken"), "{err}");
}

#[test]
fn stress_json_rows_hold_their_bounds() {
    let (code, out, err) = stress(&["--json"]);
    assert_eq!(code, 0, "{err}");
    let mut n = 0;
    for line in out.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("one JSON object per line");
        assert_eq!(v["ok"], true, "{line}");
        assert_eq!(v["f32_nonfinite"], 0, "{line}");
        assert!(v["f32_error_over_bound"].as_f64().is_some_and(|r| r <= 1.0), "{line}");
        n += 1;
    }
    assert!(n > 200, "{n} rows");
}

#[test]
fn stress_on_the_gpu() {
    let adapter = WgpuRunner::new();
    let (code, out, err) = stress(&["--gpu"]);
    match adapter {
        Ok(_) => {
            assert_eq!(code, 0, "stdout:\n{out}\nstderr:\n{err}");
            assert!(err.contains("runner: wgpu"), "{err}");
            assert!(!out.lines().skip(1).any(|l| l.split_whitespace().nth(5) == Some("-")), "GPU column empty");
        }
        Err(e) if shade_job::gpu_required() => panic!("{e} (SHADEC_REQUIRE_GPU is set)"),
        Err(e) => {
            eprintln!("SKIPPED stress --gpu: {e}; install `{ADAPTER_PACKAGE}`");
            assert_eq!(code, 1, "--gpu without an adapter must fail: {err}");
            assert!(err.contains(ADAPTER_PACKAGE), "{err}");
        }
    }
}

/// Case 18 of the numerics notes: folding that would give Inf is an error.
#[test]
fn folding_to_inf_is_an_error() {
    for expr in ["1e39", "pow(0.0, -1.0)"] {
        let text = format!("surface s() {{ return emission(color({expr})); }}\n");
        assert!(shade_conform::check_text("fold.shade", &text).is_err(), "{expr} must not fold");
    }
}
