//! The extreme cases of the numerics notes (`shade_conform::extreme`:
//! cases 1-16 of docs/numerics.md, the entries tests/extreme.rs runs on the
//! interpreter) on a WGSL implementation: wgpu's first adapter (Mesa's
//! lavapipe without a GPU). docs/accuracy.md, "Extreme cases on the GPU",
//! holds the table this test prints:
//!
//!     SHADEC_REQUIRE_GPU=1 cargo test -p shadec --test shadec-tests gpu_extreme -- --nocapture
//!
//! At every point and component of every sub-case: no NaN or Inf (flagged
//! in the shader; the interpreter has none), the value inside the
//! documented range, and |GPU - f64| within the sub-case's f32 bound plus
//! its WGSL term (the accuracy of the WGSL built-ins it calls, as the
//! built-in grid states it). tests/browser_tint.rs runs the same on Tint
//! through [`check_on`].
//!
//! Without an adapter the test skips with a message, unless
//! SHADEC_REQUIRE_GPU is set.

use shade_conform::extreme::{self, Row};
use shade_job::Runner;

use crate::gpu_builtins::runner;

/// Open findings on lavapipe (docs/reliability.md, "Open findings"):
/// (case, sub-case, worst |GPU - f64| / bound as printed). Each must still
/// fail with this very ratio, so a fix or a change shows.
const KNOWN: &[(u32, &str, &str)] = &[];

/// Runs every sub-case on `runner`, prints the table (titled `who`) and
/// asserts the GPU's rows: every sub-case ran, and every failure is one of
/// `known`, with its ratio. No sub-case is left out: every feature the
/// cases use (8-bit and HDR textures in three wrap modes, a projector,
/// lights, footprints, tangents) binds in shade-conform's conformance job,
/// and a sub-case that did not would fail `extreme::run` here. The
/// interpreter's own assertions are tests/extreme.rs's; they hold here too.
pub fn check_on(runner: &mut dyn Runner, who: &str, known: &[(u32, &str, &str)]) -> Vec<Row> {
    let start = std::time::Instant::now();
    let rows = extreme::run(Some(runner)).unwrap_or_else(|e| panic!("{who}: {e}"));
    println!("{}", extreme::gpu_table(&rows, who));
    eprintln!("{} sub-cases in {:.1} s on {}", rows.len(), start.elapsed().as_secs_f64(), runner.describe());
    let all: usize = extreme::entries().iter().map(|e| e.probes.len()).sum();
    assert_eq!(rows.len(), all, "one row per sub-case");
    let f32_failures: Vec<&String> = rows.iter().flat_map(|r| &r.f32.failures).collect();
    assert!(f32_failures.is_empty(), "interpreter failures (see tests/extreme.rs): {f32_failures:?}");
    let ratio = |r: &Row| format!("{:.3}", r.gpu.as_ref().map_or(f64::NAN, |g| g.worst_ratio));
    for (case, what, pinned) in known {
        let row = rows.iter().find(|r| r.case == *case && r.what == *what);
        let row = row.unwrap_or_else(|| panic!("{who}: no sub-case {case} `{what}`: update the known findings"));
        let g = row.gpu.as_ref().expect("ran on the runner");
        assert!(
            !g.failures.is_empty() && ratio(row) == *pinned,
            "{who}: the open finding of case {case} `{what}` (worst diff / bound {pinned}) is gone or changed \
             (now {}, {} failures): update the known findings and docs/reliability.md",
            ratio(row),
            g.failures.len()
        );
    }
    let mut bad = Vec::new();
    for r in &rows {
        let g = r.gpu.as_ref().unwrap_or_else(|| panic!("{who}: case {} `{}` did not run", r.case, r.what));
        if known.iter().any(|(c, w, _)| *c == r.case && *w == r.what) {
            continue;
        }
        bad.extend(g.failures.iter().cloned());
    }
    assert!(bad.is_empty(), "{who}: {} failures:\n{}", bad.len(), bad.join("\n"));
    rows
}

/// The band-limited rules (`shade_conform::bandlimit`) on `runner`: no NaN
/// or Inf, and |GPU - f64| within the f32 interpreter's own difference plus
/// `bandlimit::BOUND` (relative to 1 + |value|). Prints the table of
/// docs/accuracy.md ("Band-limiting on the GPU").
pub fn check_band_on(runner: &mut dyn Runner, who: &str) {
    let rows = shade_conform::bandlimit::run(Some(runner)).unwrap_or_else(|e| panic!("{who}: {e}"));
    println!("{}", shade_conform::bandlimit::table(&rows, who));
    assert_eq!(rows.len(), shade_conform::bandlimit::EXPRS.len());
    let bad: Vec<String> = rows.iter().filter(|r| !r.ok()).map(|r| format!("{r:?}")).collect();
    assert!(bad.is_empty(), "{who}: band-limited rules off:\n{}", bad.join("\n"));
}

#[test]
fn gpu_band_limited_rules_against_f64() {
    let Some(mut r) = runner("gpu_band_limited_rules_against_f64") else { return };
    check_band_on(&mut r, "GPU");
}

#[test]
fn gpu_extreme_cases_against_f64() {
    let Some(mut r) = runner("gpu_extreme_cases_against_f64") else { return };
    check_on(&mut r, "GPU", KNOWN);
}
