//! The interpreter: reference values, batches, every example over a grid.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use shade_eval::kernels::Real;
use shade_eval::kernels::mapping::projector_matrix;
use shade_eval::kernels::vec::{V2, V3};
use shade_eval::textures::{TextureCache, default_paths};
use shade_eval::{Batch, Env, Light, ShadingPoint, Surface, Workspace};

use crate::common::{check_path, root};

fn reference(name: &str) -> Vec<[f64; 4]> {
    let text = std::fs::read_to_string(root().join("tests/data/perlin").join(name)).expect("reference data");
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().expect("number")).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect()
}

fn expression(expr: &str) -> Surface {
    let checked = shade_check::check_expression(expr, &[], &mut crate::common::NoImports);
    assert!(!checked.has_errors(), "{}", crate::common::rendered(&checked));
    Surface::new(&checked.program.surfaces[0]).expect("verifies")
}

fn eval_points<R: Real>(surface: &Surface, points: &[[f64; 3]]) -> Vec<f64> {
    let env: Env<R> = Env::defaults(surface.tree());
    let batch = Batch::at_positions(points);
    let mut ws = Workspace::new();
    let col = surface.eval(&env, &batch, &mut ws);
    (0..points.len()).map(|i| col.get(0, i, points.len()).to_f64()).collect()
}

#[test]
fn perlin_reference_in_f64_and_f32() {
    let noise = expression("noise(P)");
    for file in ["improved-noise-unit.txt", "improved-noise-wide.txt"] {
        let refs = reference(file);
        let points: Vec<[f64; 3]> = refs.iter().map(|r| [r[0], r[1], r[2]]).collect();
        let f64s = eval_points::<f64>(&noise, &points);
        let f32s = eval_points::<f32>(&noise, &points);
        let err64 = refs.iter().zip(&f64s).map(|(r, v)| (r[3] - v).abs()).fold(0.0, f64::max);
        let err32 = refs.iter().zip(&f32s).map(|(r, v)| (r[3] - v).abs()).fold(0.0, f64::max);
        eprintln!("{file}: max |error| f64 {err64:e}, f32 {err32:e}");
        assert!(err64 <= 1e-12, "{file}: f64 error {err64:e}");
        // f32: the inputs' rounding (ulp(10) = 9.5e-7, ulp(1000) = 6.1e-5)
        // times noise's Lipschitz constant (< 8.5), plus arithmetic.
        let bound = if file.contains("wide") { 8.5 * 6.2e-5 + 1e-5 } else { 8.5 * 9.6e-7 + 1e-5 };
        assert!(err32 <= bound, "{file}: f32 error {err32:e} above {bound:e}");
    }
}

#[test]
fn eval_cli_prints_the_reference() {
    let refs = reference("improved-noise-unit.txt");
    let input: String = refs.iter().map(|r| format!("{} {} {}\n", r[0], r[1], r[2])).collect();
    let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(["eval", "noise(P)", "--precision", "f64"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("run shadec eval");
    child.stdin.take().expect("stdin").write_all(input.as_bytes()).expect("write");
    let out = child.wait_with_output().expect("wait");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let values: Vec<f64> = text.lines().map(|l| l.trim().parse().expect("one number a line")).collect();
    assert_eq!(values.len(), refs.len());
    for (r, v) in refs.iter().zip(values) {
        assert!((r[3] - v).abs() <= 1e-12, "{} vs {v}", r[3]);
    }
}

#[test]
fn eval_cli_names_a_malformed_line() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(["eval", "noise(P)"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run shadec eval");
    child.stdin.take().expect("stdin").write_all(b"0.1 0.2 0.3\n# a comment\n0.5 zero 1\n").expect("write");
    let out = child.wait_with_output().expect("wait");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 3"), "{err}");
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1, "the good line before it is printed");
}

#[test]
fn batch_equals_point_by_point() {
    let checked = check_path(&root().join("examples/shaders/marble.shade"));
    let surface = Surface::new(&checked.program.surfaces[0]).expect("verifies");
    let mut env: Env<f64> = Env::defaults(surface.tree());
    env.lights.push(Light { position: V3::new(2.0, 3.0, 4.0), color: V3::splat(20.0) });
    let points = grid::<f64>(64);
    let mut batch = Batch::new();
    for p in &points {
        batch.push(p);
    }
    let mut ws = Workspace::new();
    let col = surface.eval(&env, &batch, &mut ws).clone();
    for (i, p) in points.iter().enumerate() {
        let one = surface.shade_point(&env, p);
        for (c, x) in one.iter().enumerate().take(3) {
            assert_eq!(*x, col.get(c, i, points.len()), "point {i} component {c}");
        }
    }
}

/// Points on a unit sphere seen from +z, with a footprint like a 64-pixel
/// render's.
fn grid<R: Real>(n: usize) -> Vec<ShadingPoint<R>> {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut out = Vec::new();
    for k in 0..n {
        let (a, b) = ((k % side) as f64 + 0.5, (k / side) as f64 + 0.5);
        let theta = std::f64::consts::PI * b / side as f64;
        let phi = 2.0 * std::f64::consts::PI * a / side as f64;
        let p = [theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos()];
        let r = |x: f64| R::from_f64(x);
        let v = V3::new(r(p[0]), r(p[1]), r(p[2]));
        let t = V3::new(r(phi.cos()), r(0.0), r(-phi.sin()));
        let b3 = v.cross(t);
        let h = 1.0 / 64.0;
        out.push(ShadingPoint {
            p: v,
            po: v,
            n: v,
            ng: v,
            uv: V2::new(r(a / side as f64), r(1.0 - b / side as f64)),
            t,
            b: b3,
            i: V3::new(r(-p[0]), r(-p[1]), r(-p[2] - 3.0)),
            time: r(0.25),
            dpdx: t * r(h),
            dpdy: b3 * r(h),
            duvdx: V2::new(r(h / 6.3), r(0.0)),
            duvdy: V2::new(r(0.0), r(h / 3.1)),
            dpdu: t * r(6.28),
            dpdv: b3 * r(3.14),
            visible: u64::MAX,
        });
    }
    out
}

fn check_example_grid<R: Real>(path: &Path, cache: &mut TextureCache) -> usize {
    let checked = check_path(path);
    let mut count = 0;
    for tree in &checked.program.surfaces {
        let surface = Surface::new(tree).expect("verifies");
        let mut env: Env<R> = Env::defaults(surface.tree());
        env.textures = cache.load_for(surface.tree(), &default_paths(surface.tree())).unwrap_or_else(|e| {
            panic!("{}: textures: {}", path.display(), e.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", "))
        });
        let r = |x: f64| R::from_f64(x);
        env.projectors = vec![
            projector_matrix(
                V3::new(r(0.0), r(0.0), r(4.0)),
                V3::splat(r(0.0)),
                V3::new(r(0.0), r(1.0), r(0.0)),
                r(0.6),
                r(1.0)
            );
            surface.tree().projectors.len()
        ];
        env.lights.push(Light { position: V3::new(r(3.0), r(4.0), r(5.0)), color: V3::splat(r(30.0)) });
        env.ambient = V3::splat(r(0.05));
        let points = grid::<R>(1024);
        let mut batch = Batch::new();
        for p in &points {
            batch.push(p);
        }
        let mut ws = Workspace::new();
        let col = surface.eval(&env, &batch, &mut ws);
        for i in 0..points.len() {
            for c in 0..col.width {
                let v = col.get(c, i, points.len());
                assert!(v.is_finite(), "{} {}: component {c} of point {i} is {v}", path.display(), tree.name);
                assert!(v >= R::ZERO, "{} {}: negative radiance {v}", path.display(), tree.name);
            }
        }
        count += 1;
    }
    count
}

#[test]
fn every_example_surface_is_finite_on_a_grid() {
    let mut files: Vec<_> = std::fs::read_dir(root().join("examples/shaders"))
        .expect("examples")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "shade"))
        .collect();
    files.sort();
    let mut cache = TextureCache::new();
    let mut surfaces = 0;
    for f in &files {
        surfaces += check_example_grid::<f32>(f, &mut cache);
        surfaces += check_example_grid::<f64>(f, &mut cache);
    }
    assert!(surfaces >= 2 * 12, "only {surfaces} surfaces evaluated");
}
