//! Extreme inputs through the interpreter: cases 1-16 of docs/numerics.md
//! ("Extreme cases a harness should run"), in f32 and f64, through
//! `shade_conform::extreme` (its entries, bounds and fixtures; the same
//! cases run on the GPU in tests/gpu_extreme.rs and on Tint in
//! tests/browser_tint.rs). docs/accuracy.md holds the table this test
//! prints:
//!
//!     cargo test -p shadec --test shadec-tests extreme -- --nocapture
//!
//! For every point and component of every sub-case: no NaN or Inf in
//! either precision, both values inside the documented range, |f32 - f64|
//! within the sub-case's bound, and, where the language documents the
//! value, the f64 result is it.

use shade_conform::extreme;
use shade_eval::kernels::shading::TINY;

#[test]
fn extreme_cases_in_f32_and_f64() {
    let all = extreme::entries();
    assert_eq!(all.iter().map(|e| e.case).collect::<Vec<_>>(), (1..=16).collect::<Vec<_>>(), "one entry per case 1-16");
    let rows = extreme::run(None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(rows.len(), all.iter().map(|e| e.probes.len()).sum::<usize>(), "one row per sub-case");
    assert!(rows.iter().all(|r| r.gpu.is_none()));
    eprint!("{}", extreme::table(&rows));
    let failures: Vec<&String> = rows.iter().flat_map(|r| &r.f32.failures).collect();
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.iter().map(|s| s.as_str()).collect::<Vec<_>>().join("\n")
    );
}

/// The ends of the float range, where the two precisions part: what each
/// gives, pinned. f32 saturates at f32::MAX (as the WGSL library does),
/// but the f64 reference saturates at f64::MAX, so past 3.4e38 it is no
/// reference for f32 at all (docs/accuracy.md, findings). If the f64
/// reference is made to saturate at the f32 range, the f64 column changes.
#[test]
fn extreme_range_limits_in_f32_and_f64() {
    let tiny_ln = TINY.ln();
    // (expression, P, f64 value, f32 value)
    let cases: &[(&'static str, [f64; 3], f64, f64)] = &[
        // Documented: x <= 0 gives the logarithm of the smallest normal
        // float, -87.34 and -126; subnormal x counts as that too (the WGSL
        // library clamps at 2^-126; f32 cannot tell them apart).
        ("log(P.x)", [0.0, 0.0, 0.0], tiny_ln, tiny_ln),
        ("log(P.x)", [1e-40, 0.0, 0.0], tiny_ln, tiny_ln),
        ("log2(P.x)", [-1.0, 0.0, 0.0], -126.0, -126.0),
        ("log2(P.x)", [1e-40, 0.0, 0.0], -126.0, -126.0),
        // Documented: results saturate at the largest finite f32, in both
        // precisions (the f64 reference keeps the GPU's range).
        ("pow(P.x, 200.0)", [2.0, 0.0, 0.0], f32::MAX as f64, f32::MAX as f64),
        ("pow(P.x, -1.0)", [0.0, 0.0, 0.0], f32::MAX as f64, f32::MAX as f64),
        // The WGSL library gives 2^126 here (it clamps x to 2^-126).
        ("pow(P.x, -1.0)", [1e-40, 0.0, 0.0], f32::MAX as f64, f32::MAX as f64),
        ("inversesqrt(P.x)", [0.0, 0.0, 0.0], f32::MAX as f64, f32::MAX as f64),
        ("1.0 / P.x", [1e-40, 0.0, 0.0], f32::MAX as f64, f32::MAX as f64),
        ("length(P)", [3e38, 3e38, 3e38], f32::MAX as f64, f32::MAX as f64),
    ];
    let mut failures = Vec::new();
    eprintln!("| expression | P | f64 | f32 |");
    eprintln!("|---|---|---|---|");
    for &(expr, p, want64, want32) in cases {
        let (a, b) = extreme::eval_at(expr, p).unwrap_or_else(|e| panic!("{e}"));
        eprintln!("| `{expr}` | {p:?} | {a:e} | {b:e} |");
        let near = |x: f64, w: f64| x.is_finite() && (x - w).abs() <= 1e-6 * w.abs();
        if !near(a, want64) || !near(b, want32) {
            failures.push(format!("{expr} at {p:?}: f64 {a:e} (want {want64:e}), f32 {b:e} (want {want32:e})"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
