//! `shadec report`: end to end on a tiny image, the CSV's columns and
//! values, the cached reference, bad input; the renderer's `filter` switch.

use std::path::{Path, PathBuf};
use std::process::Command;

use shade_render::{RenderOptions, load_scene, render};

use crate::common::root;

fn shadec(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shadec")).args(args).current_dir(root()).output().expect("run shadec");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shadec-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn cached_references(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("output directory")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("reference-")))
        .collect();
    v.sort();
    v
}

const COLUMNS: &str = "strategy,spp,precision,filtering,specialization,median_s,min_s,max_s,rmse,relmse,flip";

/// Checks report.csv and returns its rows (cells).
fn check_csv(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("report.csv")).expect("report.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(COLUMNS));
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
    for r in &rows {
        assert_eq!(r.len(), 11, "{r:?}");
        let num = |i: usize| -> f64 {
            let v: f64 = r[i].parse().unwrap_or_else(|_| panic!("column {i} of {r:?} is not a number"));
            assert!(v.is_finite() && v >= 0.0, "column {i} of {r:?}");
            v
        };
        let (median, min, max) = (num(5), num(6), num(7));
        assert!(min <= median && median <= max, "{r:?}");
        assert!(max > 0.0, "{r:?}");
        let (rmse, relmse, flip) = (num(8), num(9), num(10));
        assert!(flip <= 1.0, "{r:?}");
        // Error against a converged reference: positive and not absurd
        // (radiance is about 0..1 here).
        assert!(rmse > 0.0 && rmse < 1.0 && relmse > 0.0, "{r:?}");
        assert!(["on", "off"].contains(&r[3].as_str()) && ["on", "off"].contains(&r[4].as_str()), "{r:?}");
        assert!(["f32", "f64"].contains(&r[2].as_str()), "{r:?}");
    }
    rows
}

#[test]
fn report_runs_end_to_end_and_reuses_its_reference() {
    let dir = temp_dir("e2e");
    let out = dir.to_string_lossy().into_owned();
    let args = [
        "report",
        "examples/scenes/checkerboard.toml",
        "-o",
        &out,
        "--size",
        "32x24",
        "--max-spp",
        "4",
        "--strategies",
        "supersample,filtered",
        "--reference-spp",
        "64",
        "--repeats",
        "2",
    ];
    let (code, _, err) = shadec(&args);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("from the cache"), "{err}");
    let rows = check_csv(&dir);
    // Two strategies at 1 and 4 spp (2 is rounded up to 4 and dropped).
    let got: Vec<(String, String, String)> = rows.iter().map(|r| (r[0].clone(), r[1].clone(), r[3].clone())).collect();
    let want: Vec<(String, String, String)> =
        [("supersample", "1", "off"), ("supersample", "4", "off"), ("filtered", "1", "on"), ("filtered", "4", "on")]
            .iter()
            .map(|(a, b, c)| (a.to_string(), b.to_string(), c.to_string()))
            .collect();
    assert_eq!(got, want);
    // Four times the samples: less error, for point samples at least.
    let rmse = |i: usize| rows[i][8].parse::<f64>().unwrap();
    assert!(rmse(1) < rmse(0), "supersampling 4 spp {} vs 1 spp {}", rmse(1), rmse(0));

    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    assert!(md.contains("## Pareto front (RMSE)") && md.contains("| supersample | 4 |"), "{md}");
    assert!(!md.contains("reused from the cache"), "{md}");
    let svg = std::fs::read_to_string(dir.join("report.svg")).expect("report.svg");
    assert!(svg.starts_with("<svg") && svg.contains("polyline"), "report.svg");
    assert!(dir.join("reference.png").is_file());

    let refs = cached_references(&dir);
    assert_eq!(refs.len(), 1, "{refs:?}");
    let before = std::fs::read(&refs[0]).unwrap();

    // Second run: the same reference, from the cache, the same errors.
    let (code, _, err) = shadec(&args);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("from the cache"), "{err}");
    assert_eq!(cached_references(&dir), refs);
    assert_eq!(std::fs::read(&refs[0]).unwrap(), before);
    let again = check_csv(&dir);
    for (a, b) in rows.iter().zip(&again) {
        assert_eq!(a[8..], b[8..], "errors differ between runs");
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("reused from the cache"), "{md}");

    // Another size is another reference.
    let mut other = args;
    other[5] = "16x12";
    other[9] = "supersample";
    let (code, _, err) = shadec(&other);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("from the cache"), "{err}");
    assert_eq!(cached_references(&dir).len(), 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn report_rejects_bad_input_with_a_message() {
    let dir = temp_dir("bad");
    let out = dir.to_string_lossy().into_owned();
    let (code, _, err) = shadec(&["report", "examples/scenes/checkerboard.toml", "-o", &out, "--strategies", "nope"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("unknown strategy `nope`") && err.contains("supersample"), "{err}");
    let (code, _, err) = shadec(&["report", "examples/scenes/no-such.toml", "-o", &out]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot read"), "{err}");
    let (code, _, err) = shadec(&["report", "examples/scenes/checkerboard.toml", "-o", &out, "--repeats", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--repeats"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn filter_switch_turns_footprints_off() {
    let path = root().join("examples/scenes/checkerboard.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let scene = load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
    let on = RenderOptions { size: Some((32, 32)), ..RenderOptions::default() };
    assert!(on.filter, "filtering is on by default");
    let off = RenderOptions { filter: false, ..on.clone() };
    let a = render(&scene, &on, &|_| {});
    let b = render(&scene, &off, &|_| {});
    let differ = a.pixels.iter().zip(&b.pixels).filter(|(x, y)| x != y).count();
    // Near the horizon the filtered checker averages; point samples do not.
    assert!(differ > 32, "only {differ} of 1024 pixels changed without filtering");
    // Near the camera a pixel covers less than a square: both agree there
    // (the bottom row of the image).
    let bottom = |img: &shade_render::Image| img.pixels[31 * 32..].to_vec();
    let d = shade_report_rmse(&bottom(&a), &bottom(&b));
    assert!(d < 0.05, "bottom row differs by RMSE {d}");
}

fn shade_report_rmse(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    let s: f64 = a.iter().zip(b).flat_map(|(x, y)| (0..3).map(move |c| (x[c] as f64 - y[c] as f64).powi(2))).sum();
    (s / (3 * a.len()) as f64).sqrt()
}

#[test]
fn a_reference_of_one_estimate_is_cached_too() {
    // A cap of 4 spp allows a single estimate: nothing to compare it with,
    // so it cannot converge, and it must still be reused.
    let dir = temp_dir("one");
    let out = dir.to_string_lossy().into_owned();
    let args = [
        "report",
        "examples/scenes/turbulence.toml",
        "-o",
        &out,
        "--size",
        "16x12",
        "--max-spp",
        "1",
        "--strategies",
        "filtered",
        "--reference-spp",
        "4",
        "--repeats",
        "1",
    ];
    let (code, _, err) = shadec(&args);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("reference: 4 spp, capped"), "{err}");
    let (code, _, err) = shadec(&args);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("from the cache"), "{err}");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("not converged"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The `gpu` strategy: its rows are there and finite where an adapter is;
/// without one, asking for it by name is an error (exit 2), and the default
/// list leaves it out with a note. Skips loudly without an adapter unless
/// SHADEC_REQUIRE_GPU is set.
#[test]
fn report_gpu_strategy_rows() {
    let dir = temp_dir("gpu");
    let out = dir.to_string_lossy().into_owned();
    let args = [
        "report",
        "examples/scenes/checkerboard.toml",
        "-o",
        &out,
        "--size",
        "16x12",
        "--max-spp",
        "4",
        "--strategies",
        "gpu,filtered",
        "--reference-spp",
        "16",
        "--repeats",
        "1",
        "-q",
    ];
    let (code, _, err) = shadec(&args);
    match shade_gpu::Gpu::open() {
        Ok(_) => {
            assert_eq!(code, 0, "{err}");
            let rows = check_csv(&dir);
            let gpu: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == "gpu").collect();
            assert_eq!(gpu.len(), 2, "gpu at 1 and 4 spp: {rows:?}");
            // Same samples, same filtering as `filtered`: the errors agree
            // to well within the error itself.
            for g in gpu {
                let cpu = rows.iter().find(|r| r[0] == "filtered" && r[1] == g[1]).expect("filtered row");
                let (a, b) = (g[8].parse::<f64>().unwrap(), cpu[8].parse::<f64>().unwrap());
                assert!((a - b).abs() < 0.1 * b, "gpu RMSE {a} vs filtered {b} at {} spp", g[1]);
            }
        }
        Err(e) if shade_job::gpu_required() => panic!("no adapter: {e} (SHADEC_REQUIRE_GPU is set)"),
        Err(e) => {
            eprintln!("SKIPPED report_gpu_strategy_rows: {e}; install `mesa-vulkan-drivers`");
            assert_eq!(code, 2, "{err}");
            assert!(err.contains("gpu:"), "{err}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
