//! Every overload of the built-in table on a WGSL implementation (wgpu on
//! the first adapter: Mesa's lavapipe without a GPU), against the f64
//! interpreter, with the bounds of `shade_conform::builtins` (docs/accuracy.md,
//! "Built-ins on the GPU (lavapipe)"):
//!
//!     cargo test -p shadec --test shadec-tests gpu_builtins -- --nocapture
//!
//! Without an adapter the GPU tests skip with a message, unless
//! SHADEC_REQUIRE_GPU is set.

use shade_conform::builtins::{self, CaseReport};
use shade_conform::points::with_args;
use shade_conform::{ADAPTER_PACKAGE, Lighting, Probe, SurfaceEnv, WgpuRunner, check_text, run_probe};
use shade_ir::builtins::{Lowering, table};
use shade_job::{Runner, gpu_required};

/// The runner, or `None` after a loud message (a panic when required).
pub(crate) fn runner(test: &str) -> Option<WgpuRunner> {
    match WgpuRunner::new() {
        Ok(r) => Some(r),
        Err(e) if gpu_required() => panic!("{test}: {e} (SHADEC_REQUIRE_GPU is set)"),
        Err(e) => {
            eprintln!("SKIPPED {test}: {e}; install `{ADAPTER_PACKAGE}` (or set SHADEC_REQUIRE_GPU to fail instead)");
            None
        }
    }
}

fn table_text(rows: &[CaseReport]) -> String {
    let mut s =
        String::from("| built-in | points | max error (GPU) | max error (f32) | error / bound | bound from |\n");
    s.push_str("|---|---|---|---|---|---|\n");
    for r in rows {
        s.push_str(&format!(
            "| `{}` | {} | {} | {:.1e} | {} | {} |\n",
            r.name.replace('|', "\\|"),
            r.points,
            r.gpu_err.map_or("-".into(), |e| format!("{e:.1e}")),
            r.f32_err,
            r.gpu_ratio.map_or(format!("{:.2}", r.f32_ratio), |g| format!("{:.2}", g.max(r.f32_ratio))),
            r.source
        ));
    }
    s
}

fn assert_all_ok(rows: &[CaseReport]) {
    let bad: Vec<String> = rows
        .iter()
        .filter(|r| !r.ok())
        .map(|r| format!("{}: {} NaN/Inf gpu {}, f32 {}", r.name, r.worst, r.gpu_nonfinite, r.f32_nonfinite))
        .collect();
    assert!(bad.is_empty(), "bounds broken:\n{}", bad.join("\n"));
}

#[test]
fn every_overload_has_a_case() {
    let names: Vec<String> = builtins::groups().iter().flat_map(|g| g.cases.iter().map(|c| c.name.clone())).collect();
    for o in table().iter().filter(|o| o.lowering != Lowering::Internal) {
        let sig = o.signature();
        assert!(names.iter().any(|n| n.starts_with(&sig)), "no conformance case for {sig}");
    }
}

#[test]
fn builtins_in_f32_against_f64() {
    let rows = builtins::run_all(None).expect("grid runs");
    assert!(rows.len() > 150, "{} cases", rows.len());
    assert_all_ok(&rows);
}

#[test]
fn builtins_on_the_gpu_against_f64() {
    let Some(mut r) = runner("builtins_on_the_gpu_against_f64") else { return };
    eprintln!("runner: {}", r.describe());
    let rows = builtins::run_all(Some(&mut r)).expect("grid runs");
    println!("{}", table_text(&rows));
    assert!(rows.iter().all(|r| r.gpu_err.is_some()));
    assert_all_ok(&rows);
}

/// The flags are computed in the shader: a product that overflows on the
/// GPU (which does not saturate `*`, docs/wgsl-interface.md) is reported as
/// Inf, and finite values are not.
#[test]
fn gpu_flags_nan_and_inf_through_bitcast() {
    let Some(mut r) = runner("gpu_flags_nan_and_inf_through_bitcast") else { return };
    let program = check_text("flags.shade", "surface s() {\n    return emission(color(P.x * P.y, P.x, 0.0));\n}\n")
        .expect("checks");
    let big = 3e38f32 as f64;
    let probe = Probe {
        label: "flags".into(),
        envs: vec![SurfaceEnv { params: Vec::new(), textures: Vec::new(), projectors: Vec::new() }],
        program,
        lighting: Lighting::default(),
        points: vec![
            with_args([big, big, 0.0, 0.0], [0.0; 4], [0.0; 4]),
            with_args([2.0, 3.0, 0.0, 0.0], [0.0; 4], [0.0; 4]),
        ],
    };
    let res = run_probe(&probe, Some(&mut r)).expect("runs");
    let flags = &res.gpu_flags.expect("ran")[0];
    assert_eq!(flags[0] & 1, 1, "3e38 * 3e38 must be flagged as Inf: flags {flags:?}");
    assert_eq!(flags[0] & 2, 0, "3e38 is finite: flags {flags:?}");
    assert_eq!(flags[1], 0, "2 * 3 is finite: flags {flags:?}");
    assert_eq!(res.gpu.expect("ran")[0][1], [6.0, 2.0, 0.0]);
    // The interpreter saturates instead.
    assert!(res.f32[0][0][0].is_finite());
}
