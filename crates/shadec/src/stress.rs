//! `shadec stress`: the built-in grid, stiff cases and example surfaces
//! in f32 (and on a wgpu adapter with `--gpu`) against the f64 interpreter.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use shade_conform::WgpuRunner;
use shade_conform::stress::Row;
use shade_job::Runner;

pub const AFTER_HELP: &str = "\
Examples:
  shadec stress                 f32 interpreter against f64
  shadec stress --gpu           also the emitted WGSL on a wgpu adapter
  shadec stress --gpu --json    one JSON object per case

Columns: the largest error against f64 (relative where |f64| > 1), the
largest error over its bound (the bound holds at <= 1), the amplification
(error over the output change one f32 ulp of every input makes) and the
NaN/Inf count. Exit status: 1 if a bound is broken or a NaN or Inf
appears, 0 otherwise; --gpu without an adapter is an error (1).";

fn opt(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.2e}"))
}

fn json_num(x: f64) -> serde_json::Value {
    if x.is_finite() { serde_json::json!(x) } else { serde_json::Value::String(format!("{x}")) }
}

pub fn run(gpu: bool, json: bool, examples: &Path) -> ExitCode {
    let mut runner = None;
    if gpu {
        match WgpuRunner::new() {
            Ok(r) => runner = Some(r),
            Err(e) => {
                eprintln!("error: --gpu: {e}");
                return ExitCode::from(1);
            }
        }
    }
    if let Some(r) = &runner {
        eprintln!("runner: {}", r.describe());
    }
    let rows = match shade_conform::stress::run(examples, runner.as_mut().map(|r| r as &mut dyn Runner)) {
        Ok(rows) => rows,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let mut out = std::io::stdout().lock();
    if json {
        for Row { kind, report: r } in &rows {
            let v = serde_json::json!({
                "kind": kind,
                "case": r.name,
                "points": r.points,
                "f32_error": json_num(r.f32_err),
                "f32_error_over_bound": json_num(r.f32_ratio),
                "f32_amplification": json_num(r.f32_amp),
                "f32_nonfinite": r.f32_nonfinite,
                "gpu_error": r.gpu_err.map(json_num),
                "gpu_error_over_bound": r.gpu_ratio.map(json_num),
                "gpu_amplification": r.gpu_amp.map(json_num),
                "gpu_nonfinite": r.gpu_nonfinite,
                "bound": r.source,
                "worst": r.worst,
                "ok": r.ok(),
            });
            let _ = writeln!(out, "{v}");
        }
    } else {
        let _ = writeln!(
            out,
            "{:<9} {:<58} {:>6} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>6}  bound",
            "kind", "case", "points", "f32 err", "/bound", "amplif.", "gpu err", "/bound", "amplif.", "NaN/Inf"
        );
        for Row { kind, report: r } in &rows {
            let _ = writeln!(
                out,
                "{:<9} {:<58} {:>6} {:>9.2e} {:>9.2e} {:>9.2e} {:>9} {:>9} {:>9} {:>6}  {}",
                kind,
                r.name,
                r.points,
                r.f32_err,
                r.f32_ratio,
                r.f32_amp,
                opt(r.gpu_err),
                opt(r.gpu_ratio),
                opt(r.gpu_amp),
                r.f32_nonfinite + r.gpu_nonfinite,
                r.source
            );
        }
    }
    let bad: Vec<&Row> = rows.iter().filter(|r| !r.report.ok()).collect();
    for r in &bad {
        eprintln!("bound broken: {}: {}", r.report.name, r.report.worst);
    }
    eprintln!("{} cases, {} broken", rows.len(), bad.len());
    if bad.is_empty() { ExitCode::SUCCESS } else { ExitCode::from(1) }
}
