//! Generated programs on every executor (`shade_conform::differential`):
//! constant folding against run time and specialized against plain (the
//! same bits, f32 and f64), f32 against f64, and the interpreter against
//! lavapipe (wgpu) and against Tint (headless Chromium's WebGPU), within
//! the bounds of `shade_conform::builtins`.
//!
//! `SHADEC_DIFF_PROGRAMS` (default 240) sets how many programs;
//! `SHADEC_DIFF_SEED` the first seed. A longer run, reporting every
//! finding with its program (docs/reliability.md):
//!
//!     SHADEC_DIFF_PROGRAMS=20000 cargo test --release -p shadec --test shadec-tests differential -- --nocapture
//!
//! Without an adapter or a browser those executors are skipped with a
//! SKIPPED line, unless SHADEC_REQUIRE_GPU is set.

use shade_browser::BrowserRunner;
use shade_conform::differential::{Config, run};
use shade_conform::{ADAPTER_PACKAGE, WgpuRunner};
use shade_job::{Runner, gpu_required};

fn var(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|s| s.parse().ok())
}

#[test]
fn generated_programs_agree_on_every_executor() {
    let config = Config {
        programs: var("SHADEC_DIFF_PROGRAMS").unwrap_or(240) as usize,
        first_seed: var("SHADEC_DIFF_SEED").unwrap_or(0),
        verbose: std::env::var_os("SHADEC_DIFF_VERBOSE").is_some(),
        batch: var("SHADEC_DIFF_BATCH").unwrap_or(1) as usize,
        ..Config::default()
    };
    let mut wgpu = match WgpuRunner::new() {
        Ok(r) => Some(r),
        Err(e) if gpu_required() => panic!("differential: {e} (SHADEC_REQUIRE_GPU is set)"),
        Err(e) => {
            eprintln!("SKIPPED differential on wgpu: {e}; install `{ADAPTER_PACKAGE}`");
            None
        }
    };
    let mut browser = match BrowserRunner::launch() {
        Ok(b) => Some(b),
        Err(e) if e.is_missing() && !gpu_required() => {
            eprintln!("SKIPPED differential on Tint (headless Chromium's WebGPU is not available): {e}");
            None
        }
        Err(e) => panic!("{e}"),
    };
    // SHADEC_DIFF_RUNNERS=lavapipe (or tint) runs one of them only.
    let only = std::env::var("SHADEC_DIFF_RUNNERS").ok();
    let wanted = |name: &str| only.as_deref().is_none_or(|o| o.split(',').any(|x| x == name));
    if !wanted("lavapipe") {
        wgpu = None;
    }
    if !wanted("tint") {
        browser = None;
    }
    let mut runners: Vec<(&str, &mut dyn Runner)> = Vec::new();
    if let Some(r) = wgpu.as_mut() {
        runners.push(("lavapipe", r));
    }
    if let Some(b) = browser.as_mut() {
        runners.push(("tint", b));
    }
    let start = std::time::Instant::now();
    let summary = run(&config, &mut runners).unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "differential: {} programs ({} generated, {} rejected by the checker) x {} points ({} outside the compared \
         range) in {:.1} s; {} constant forms compared ({} smaller after folding), {} specialized; worst error/bound: \
         f32 {:.3}{}",
        summary.programs,
        summary.generated,
        summary.rejected,
        config.points,
        summary.out_of_range,
        start.elapsed().as_secs_f64(),
        summary.folds,
        summary.folded_whole,
        summary.specialized,
        summary.f32_ratio,
        summary.runner_ratio.iter().map(|(n, r)| format!(", {n} {r:.3}")).collect::<String>()
    );
    eprintln!("built-ins never called: {:?}", summary.never_called);
    for f in summary.findings.iter().take(20) {
        eprintln!("FINDING {f}\n");
    }
    assert!(summary.programs >= config.programs);
    let callable = shade_ir::builtins::table().iter().filter(|o| o.lowering != shade_ir::builtins::Lowering::Internal);
    if config.programs >= 2 * callable.count() {
        assert!(summary.never_called.is_empty(), "built-ins never called: {:?}", summary.never_called);
    }
    assert!(summary.folds * 2 >= summary.programs, "only {} constant forms check", summary.folds);
    assert!(summary.specialized * 2 >= summary.programs, "only {} programs specialize", summary.specialized);
    // Open findings (docs/reliability.md): each must still be found, with
    // the same error over bound, whenever its seed is in the run.
    let is_known = |f: &shade_conform::differential::Finding| {
        KNOWN.iter().any(|(seed, check, ratio)| f.seed == *seed && f.check == *check && f.detail.starts_with(ratio))
    };
    let seeds = config.first_seed..config.first_seed + summary.generated as u64;
    for (seed, check, ratio) in KNOWN.iter().filter(|(seed, ..)| seeds.contains(seed)) {
        assert!(
            summary.findings.iter().any(|f| f.seed == *seed && f.check == *check && f.detail.starts_with(ratio)),
            "the open finding of seed {seed} on {check} ({ratio}) is gone or changed: update KNOWN and docs/reliability.md"
        );
    }
    let new: Vec<_> = summary.findings.iter().filter(|f| !is_known(f)).collect();
    assert!(
        new.is_empty(),
        "{} findings (the first {} above); seeds: {:?}",
        new.len(),
        summary.findings.len().min(20),
        new.iter().map(|f| (f.seed, f.check.as_str())).collect::<Vec<_>>()
    );
}

/// Findings not fixed yet, each described in docs/reliability.md
/// ("Open findings"): (seed, executor, the start of its detail line).
const KNOWN: &[(u64, &str, &str)] = &[];
