//! Hand-stated values of built-ins (tests/data/builtin-values.txt): known
//! exact results (lattice zeros of noise, `smoothstep` and `mix` at their
//! ends, checker parities and box averages, Phong at known angles), each
//! run on every executor as one expectation: the interpreter in f64 and in
//! f32, lavapipe through wgpu and Tint in headless Chromium. A bug copied
//! faithfully from the interpreter into WGSL passes the f64 comparisons of
//! the other tests; it fails here.
//!
//! Without an adapter or a browser those executors are skipped with a
//! SKIPPED line, unless SHADEC_REQUIRE_GPU is set.

use shade_browser::BrowserRunner;
use shade_conform::builtins::test_texture;
use shade_conform::{ADAPTER_PACKAGE, Lighting, Probe, SurfaceEnv, WgpuRunner, run_probe};
use shade_eval::kernels::vec::V3;
use shade_eval::{Light, ShadingPoint};
use shade_job::{Runner, gpu_required};

use crate::common::{NoImports, rendered, root};

struct Row {
    line: usize,
    expr: String,
    point: ShadingPoint<f64>,
    expected: f64,
    tolerance: f64,
}

fn v3(s: &str, line: usize) -> V3<f64> {
    let c: Vec<f64> = s.split(',').map(|x| x.trim().parse().unwrap_or_else(|_| panic!("line {line}: `{s}`"))).collect();
    assert_eq!(c.len(), 3, "line {line}: `{s}` is not three numbers");
    V3::new(c[0], c[1], c[2])
}

fn rows() -> Vec<Row> {
    let text = std::fs::read_to_string(root().join("tests/data/builtin-values.txt")).expect("the table");
    let mut out = Vec::new();
    for (k, l) in text.lines().enumerate() {
        let line = k + 1;
        if l.trim().is_empty() || l.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = l.split('|').map(str::trim).collect();
        assert!(f.len() >= 4, "line {line}: expected `expression | point | expected | tolerance | why`");
        let mut p = ShadingPoint::<f64> {
            n: V3::new(0.0, 0.0, 1.0),
            ng: V3::new(0.0, 0.0, 1.0),
            t: V3::new(1.0, 0.0, 0.0),
            b: V3::new(0.0, 1.0, 0.0),
            i: V3::new(0.0, 0.0, -1.0),
            visible: u64::MAX,
            ..ShadingPoint::default()
        };
        for kv in f[1].split_whitespace() {
            let (k, v) = kv.split_once('=').unwrap_or_else(|| panic!("line {line}: `{kv}` is not name=x,y,z"));
            let v = v3(v, line);
            match k {
                "P" => p.p = v,
                "Po" => p.po = v,
                "N" => p.n = v,
                "dPdx" => p.dpdx = v,
                "dPdy" => p.dpdy = v,
                _ => panic!("line {line}: unknown global `{k}`"),
            }
        }
        let num = |s: &str| s.parse::<f64>().unwrap_or_else(|_| panic!("line {line}: `{s}` is not a number"));
        out.push(Row { line, expr: f[0].to_string(), point: p, expected: num(f[2]), tolerance: num(f[3]) });
    }
    out
}

/// The surface of a row: a float as the red channel of an emission, or a
/// material as it is.
fn surface(row: &Row, k: usize) -> String {
    let float = format!("surface v{k}() {{\n    return emission(color({}, 0.0, 0.0));\n}}\n", row.expr);
    let checked = shade_check::check_source("v.shade", std::path::Path::new("v.shade"), float.clone(), &mut NoImports);
    if !checked.has_errors() {
        return float;
    }
    let material = format!("surface v{k}() {{\n    return {};\n}}\n", row.expr);
    let m = shade_check::check_source("v.shade", std::path::Path::new("v.shade"), material.clone(), &mut NoImports);
    assert!(
        !m.has_errors(),
        "line {}: `{}` checks as neither a float nor a material:\n{}",
        row.line,
        row.expr,
        rendered(&checked)
    );
    material
}

#[test]
fn hand_stated_builtin_values_hold_on_every_executor() {
    let rows = rows();
    assert!(rows.len() >= 40, "{} rows", rows.len());
    let lighting = Lighting {
        lights: vec![Light { position: V3::new(0.0, 0.0, 4.0), color: V3::splat(16.0) }],
        ambient: V3::splat(0.0),
    };
    let mut wgpu = match WgpuRunner::new() {
        Ok(r) => Some(r),
        Err(e) if gpu_required() => panic!("builtin values: {e} (SHADEC_REQUIRE_GPU is set)"),
        Err(e) => {
            eprintln!("SKIPPED builtin values on wgpu: {e}; install `{ADAPTER_PACKAGE}`");
            None
        }
    };
    let mut browser = match BrowserRunner::launch() {
        Ok(b) => Some(b),
        Err(e) if e.is_missing() && !gpu_required() => {
            eprintln!("SKIPPED builtin values on Tint (headless Chromium's WebGPU is not available): {e}");
            None
        }
        Err(e) => panic!("{e}"),
    };
    let mut runners: Vec<(&str, &mut dyn Runner)> = Vec::new();
    if let Some(r) = wgpu.as_mut() {
        runners.push(("lavapipe", r));
    }
    if let Some(b) = browser.as_mut() {
        runners.push(("tint", b));
    }
    let mut failures = Vec::new();
    let mut checked = 0;
    for (k, row) in rows.iter().enumerate() {
        let text = surface(row, k);
        let program = shade_conform::check_text("v.shade", &text).unwrap_or_else(|e| panic!("line {}: {e}", row.line));
        let tex = std::sync::Arc::new(test_texture());
        let envs = program
            .surfaces
            .iter()
            .map(|t| SurfaceEnv {
                params: t.params.iter().map(|p| p.default).collect(),
                textures: vec![
                    shade_eval::SlotTextures { srgb: Some(tex.clone()), linear: Some(tex.clone()) };
                    t.textures.len()
                ],
                projectors: Vec::new(),
            })
            .collect();
        let probe = Probe {
            label: format!("line {}", row.line),
            program,
            envs,
            lighting: lighting.clone(),
            points: vec![row.point],
        };
        let mut results: Vec<(String, f64)> = Vec::new();
        let cpu = run_probe(&probe, None).unwrap_or_else(|e| panic!("{e}"));
        results.push(("f64".into(), cpu.f64[0][0][0]));
        results.push(("f32".into(), cpu.f32[0][0][0]));
        for (name, runner) in runners.iter_mut() {
            let r = run_probe(&probe, Some(&mut **runner)).unwrap_or_else(|e| panic!("{name}: {e}"));
            results.push((name.to_string(), r.gpu.expect("ran")[0][0][0]));
        }
        for (who, got) in &results {
            checked += 1;
            if !((got - row.expected).abs() <= row.tolerance) {
                failures.push(format!(
                    "line {}: `{}` on {who}: {got:?}, expected {} (tolerance {})",
                    row.line, row.expr, row.expected, row.tolerance
                ));
            }
        }
    }
    eprintln!(
        "builtin values: {} rows, {checked} values on f64, f32{}",
        rows.len(),
        runners.iter().map(|(n, _)| format!(", {n}")).collect::<String>()
    );
    assert!(failures.is_empty(), "hand-stated values broken:\n{}", failures.join("\n"));
}
