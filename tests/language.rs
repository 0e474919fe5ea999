//! Language forms that lower to plain nodes: bounded `for` loops with
//! `break` and `continue` (unrolled when checking), and material algebra
//! (`a + b`, `k * m`), on the interpreter, the WGSL back end and the
//! specializer.

use std::io::Write;
use std::process::{Command, Stdio};

use shade_eval::kernels::Real;
use shade_eval::kernels::vec::V3;
use shade_eval::{Batch, Env, ShadingPoint, Surface, Workspace};
use shade_ir::{Constant, Node, Op};
use shade_wgsl::{Code, Options};

use crate::common::{check_text, rendered, root};

/// The first channel of surface `k` of `text` at points with `P.x = x`.
fn eval_x<R: Real>(text: &str, k: usize, xs: &[f64]) -> Vec<f64> {
    let checked = check_text(text);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    let surface = Surface::new(&checked.program.surfaces[k]).expect("verifies");
    let env: Env<R> = Env::defaults(surface.tree());
    let mut batch = Batch::new();
    for &x in xs {
        let p = V3::new(R::from_f64(x), R::from_f64(0.25), R::from_f64(-0.5));
        batch.push(&ShadingPoint { p, po: p, ..ShadingPoint::default() });
    }
    let mut ws = Workspace::new();
    let col = surface.eval(&env, &batch, &mut ws);
    (0..xs.len()).map(|i| col.get(0, i, xs.len()).to_f64()).collect()
}

const LOOPS: &str = r#"
/// Sums the even i below 10 up to the first i above x (break and continue
/// under conditions known only while shading).
float evens(float x) {
    float s = 0.0;
    for (int i = 0; i < 10; i += 1) {
        if (float(i) > x) break;
        if (i % 2 == 1) continue;
        s += float(i);
    }
    return s;
}

/// The first half-integer step above x, or -1: a `return` inside a loop.
float first_above(float x) {
    for (int i = 0; i < 8; i++) {
        if (float(i) * 0.5 > x) {
            return float(i) * 0.5;
        }
    }
    return -1.0;
}

/// Nested loops with a constant bound taken from the outer counter.
float triangle() {
    int n = 0;
    for (int i = 0; i < 5; i += 1) {
        for (int j = 0; j < i; j += 1) {
            n += 1;
        }
    }
    return float(n);
}

surface a() { return emission(color(evens(P.x))); }
surface b() { return emission(color(first_above(P.x))); }
surface c() { return emission(color(triangle() + P.x * 0.0)); }
"#;

#[test]
fn loops_unroll_with_break_continue_and_return() {
    let xs = [-1.0, 0.0, 0.5, 1.0, 2.5, 3.0, 4.0, 5.5, 8.0, 12.0];
    let evens = |x: f64| (0..10).take_while(|&i| i as f64 <= x).filter(|i| i % 2 == 0).map(|i| i as f64).sum::<f64>();
    let first = |x: f64| (0..8).map(|i| i as f64 * 0.5).find(|&v| v > x).unwrap_or(-1.0);
    for (got, x) in eval_x::<f64>(LOOPS, 0, &xs).into_iter().zip(xs) {
        assert_eq!(got, evens(x), "evens({x})");
    }
    for (got, x) in eval_x::<f32>(LOOPS, 1, &xs).into_iter().zip(xs) {
        assert_eq!(got, first(x), "first_above({x})");
    }
    assert_eq!(eval_x::<f64>(LOOPS, 2, &[0.0]), vec![10.0]);
    // Every tree is plain nodes: it verifies and compiles to valid WGSL.
    let checked = check_text(LOOPS);
    for tree in &checked.program.surfaces {
        shade_ir::verify_expanded(&shade_ir::deriv::expand(tree)).expect("expanded trees verify");
    }
    shade_wgsl::compile(&checked.program, &Options::default()).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn a_constant_bound_unrolls_to_no_select() {
    // With constant bounds and no jumps, the unrolled loop is straight-line
    // arithmetic: 1 + 2 + 4 + 8 folds to 15.
    let text = "surface s() { float k = 0.0; float w = 1.0; \
                for (int i = 0; i < 4; i += 1) { k += w; w *= 2.0; } return emission(color(k)); }";
    let checked = check_text(text);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    let tree = &checked.program.surfaces[0];
    assert!(!tree.nodes.iter().any(|n| matches!(n, Node::Select { .. })));
    assert!(
        tree.nodes
            .iter()
            .any(|n| matches!(n, Node::Const(c) if c.components().map(|v| v.to_vec()) == Some(vec![15.0; 3])))
    );
}

/// `shadec eval` of the hand-written fBm of examples/shaders/fbm_loop.shade
/// minus the built-in `fbm`: 0 at every point, in f32 and f64.
#[test]
fn fbm_by_hand_equals_the_builtin() {
    let input: String = (0..64)
        .map(|k| {
            let t = k as f64 * 0.37;
            format!("{} {} {}\n", 3.0 * t.sin() + 0.1, 2.0 * t.cos() - 0.3, t * 0.5 - 4.0)
        })
        .collect();
    let run = |expr: &str, precision: &str| -> Vec<f64> {
        let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
            .current_dir(root())
            .args(["eval", expr, "--import", "examples/shaders/fbm_loop.shade", "--precision", precision])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("run shadec eval");
        child.stdin.take().expect("stdin").write_all(input.as_bytes()).expect("write");
        let out = child.wait_with_output().expect("wait");
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stdout).lines().map(|l| l.trim().parse().expect("one number a line")).collect()
    };
    for precision in ["f32", "f64"] {
        let diff = run("fbm_by_hand(P, 6, 2.0, 0.5) - fbm(P)", precision);
        assert_eq!(diff.len(), 64);
        assert!(diff.iter().all(|d| *d == 0.0), "{precision}: {diff:?}");
        let values = run("fbm_by_hand(P, 6, 2.0, 0.5)", precision);
        assert!(values.iter().filter(|v| v.abs() > 0.05).count() > 32, "the sums are not trivial: {values:?}");
    }
}

const ALGEBRA: &str = r#"
surface sum() { return emission(color(0.25)) + 0.5 * emission(color(P.x)); }
surface tint() { return emission(color(P.x)) * color(1.0, 0.5, 0.0) + phong(kd: color(0.0)) * 2; }
surface glow(float w = 0.5) {
    return phong(kd: color(0.5)) + w * emission(color(noise(P)));
}
"#;

#[test]
fn materials_add_and_scale() {
    let xs = [0.0, 0.5, 1.0, 3.0];
    for (got, x) in eval_x::<f64>(ALGEBRA, 0, &xs).into_iter().zip(xs) {
        assert_eq!(got, 0.25 + 0.5 * x);
    }
    for (got, x) in eval_x::<f32>(ALGEBRA, 1, &xs).into_iter().zip(xs) {
        assert_eq!(got, x);
    }
    let checked = check_text(ALGEBRA);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    let ops: Vec<Op> = checked.program.surfaces[0]
        .nodes
        .iter()
        .filter_map(|n| match n {
            Node::Call(op, _) => Some(*op),
            _ => None,
        })
        .collect();
    assert!(ops.contains(&Op::AddMaterial) && ops.contains(&Op::ScaleMaterial), "{ops:?}");
    // Both back ends: the WGSL module validates (naga) and calls the helpers.
    let out = shade_wgsl::compile(&checked.program, &Options::default()).unwrap_or_else(|e| panic!("{e}"));
    let Code::Text(wgsl) = out.code else { panic!("WGSL is text") };
    assert!(wgsl.contains("sh_add_material") && wgsl.contains("sh_scale_material"));
}

#[test]
fn specialization_prunes_a_zero_weight_material() {
    let checked = check_text(ALGEBRA);
    let tree = &checked.program.surfaces[2];
    let uses_noise = |t: &shade_ir::ShadeTree| t.nodes.iter().any(|n| matches!(n, Node::Call(Op::Noise, _)));
    assert!(uses_noise(tree));
    let spec = |w: f64| shade_opt::Specialization { fixed: vec![Some(Constant::Float(w))], max_octaves: None };
    let (zero, _) = shade_opt::specialize(tree, &spec(0.0)).expect("specializes");
    assert!(!uses_noise(&zero), "weight 0 prunes the glow");
    assert!(!zero.nodes.iter().any(|n| matches!(n, Node::Call(Op::AddMaterial | Op::ScaleMaterial, _))));
    let (one, _) = shade_opt::specialize(tree, &spec(1.0)).expect("specializes");
    assert!(uses_noise(&one));
    assert!(!one.nodes.iter().any(|n| matches!(n, Node::Call(Op::ScaleMaterial, _))), "weight 1 drops the scaling");
}

fn shadec_io(args: &[&str], input: &str) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .current_dir(root())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run shadec");
    child.stdin.take().expect("stdin").write_all(input.as_bytes()).expect("write");
    let out = child.wait_with_output().expect("wait");
    (out.status.code(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// The Phong model of the lecture, L = [ka + kd (n.l) + ks (v.r)^q] I / r^2
/// per light, plus ka times the scene's ambient once (docs/scenes.md,
/// language.md section 10): `ka` counts once per light, whatever the
/// light's direction.
#[test]
fn phong_ka_counts_per_light_and_once_for_the_ambient() {
    let expr = "phong(ka: color(1.0), kd: color(0.0))";
    for light in ["0,0,2,4,4,4", "0,0,-2,4,4,4"] {
        let (code, out, err) =
            shadec_io(&["eval", expr, "--light", light, "--ambient", "0.5,0.5,0.5", "--precision", "f64"], "0 0 0\n");
        assert_eq!(code, Some(0), "{err}");
        let first: f64 = out.split_whitespace().next().expect("a value").parse().expect("a number");
        assert_eq!(first, 1.0 * 4.0 / 4.0 + 0.5, "light {light}: {out}");
    }
    let (_, out, err) =
        shadec_io(&["eval", expr, "--light", "0,0,2,4,4,4", "--light", "0,2,0,8,8,8", "--precision", "f64"], "0 0 0\n");
    let first: f64 = out.split_whitespace().next().expect("a value").parse().expect(&err);
    assert_eq!(first, 4.0 / 4.0 + 8.0 / 4.0, "two lights: {out}");
}

/// `shadec check scene.toml` checks a scene as `render` loads it: every
/// misspelt key in one run, in source order, and a clean scene is silent.
#[test]
fn check_reports_every_problem_of_a_scene() {
    let (code, _, err) =
        shadec_io(&["check", "--color", "never", "tests/data/bad_scenes/several_unknown_keys.toml"], "");
    assert_eq!(code, Some(1), "{err}");
    let keys: Vec<usize> = ["`positon`", "`intensty`", "`radus`"].iter().map(|k| err.find(k).expect(k)).collect();
    assert!(keys.windows(2).all(|w| w[0] < w[1]), "in source order: {err}");
    assert!(err.contains("`fov` must be"), "the bad value after the first typo is reported too: {err}");
    let (code, out, err) = shadec_io(&["check", "examples/scenes/bricks.toml"], "");
    assert_eq!((code, out.as_str(), err.as_str()), (Some(0), "", ""));
}

/// A data texture reads as stored: an 8-bit grey of 180 is 180/255 through
/// `sample_data`, and its sRGB decoding (0.456) through `sample`.
#[test]
fn sample_data_reads_texels_as_stored() {
    let dir = root().join("target/tmp/sample-data");
    std::fs::create_dir_all(&dir).expect("temp dir");
    image::GrayImage::from_pixel(4, 4, image::Luma([180u8])).save(dir.join("grey.png")).expect("write png");
    let run = |expr: &str| -> Vec<f64> {
        let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
            .current_dir(&dir)
            .args(["eval", expr, "--precision", "f64"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("run shadec eval");
        child.stdin.take().expect("stdin").write_all(b"0.375 0.625 0\n").expect("write");
        let out = child.wait_with_output().expect("wait");
        assert!(out.status.success(), "{expr}");
        String::from_utf8_lossy(&out.stdout).split_whitespace().map(|v| v.parse().expect("a number")).collect()
    };
    let data = run("sample_data(\"grey.png\", P.xy)");
    let colour = run("sample(\"grey.png\", P.xy)");
    let srgb = (180.0f64 / 255.0 + 0.055) / 1.055;
    let decoded = srgb.powf(2.4);
    assert_eq!(data.len(), 3);
    assert!(data.iter().all(|v| (v - 180.0 / 255.0).abs() < 1e-6), "sample_data: {data:?}");
    assert!(colour.iter().all(|v| (v - decoded).abs() < 1e-3), "sample: {colour:?}, want {decoded}");
}

/// Writes `files` (name, contents) under target/tmp/`name`, with the brick
/// image beside them, and renders `scene.toml` there at 32x24.
fn render_in(name: &str, files: &[(&str, &str)]) -> Result<Vec<[f32; 3]>, String> {
    let dir = root().join("target/tmp").join(name);
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::copy(root().join("examples/textures/brick_albedo.png"), dir.join("bricks.png")).expect("copy texture");
    for (file, text) in files {
        std::fs::write(dir.join(file), text).expect("write");
    }
    let path = dir.join("scene.toml");
    let text = std::fs::read_to_string(&path).expect("scene");
    let scene = shade_render::load_scene(&path, &text, None).map_err(|e| e.render(false))?;
    let opts = shade_render::RenderOptions { size: Some((32, 24)), ..Default::default() };
    Ok(shade_render::render(&scene, &opts, &|_| {}).pixels)
}

const WRAP_SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
[[light]]
position = [0.0, 1.0, 4.0]
intensity = 20.0
[[object]]
shape = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
shader = "tiles.shade"
"#;

/// A `wrap` parameter: the scene sets it by name, and the image is the one
/// of the mode written in the shader; a misspelt mode is an error with a
/// did-you-mean.
#[test]
fn a_wrap_parameter_is_set_by_name() {
    let by_param =
        "surface tiles(wrap mode = repeat) { return emission(sample(\"bricks.png\", P.xy * 0.7, wrap: mode)); }";
    let fixed =
        |w: &str| format!("surface tiles() {{ return emission(sample(\"bricks.png\", P.xy * 0.7, wrap: {w})); }}");
    let scene = |extra: &str| format!("{WRAP_SCENE}{extra}");
    let mirrored = render_in(
        "wrap-param",
        &[("tiles.shade", by_param), ("scene.toml", &scene("params = { mode = \"mirror\" }\n"))],
    )
    .expect("renders");
    let default = render_in("wrap-param", &[("tiles.shade", by_param), ("scene.toml", &scene(""))]).expect("renders");
    let want_mirror =
        render_in("wrap-param", &[("tiles.shade", &fixed("mirror")), ("scene.toml", &scene(""))]).expect("renders");
    let want_repeat =
        render_in("wrap-param", &[("tiles.shade", &fixed("repeat")), ("scene.toml", &scene(""))]).expect("renders");
    assert_eq!(mirrored, want_mirror);
    assert_eq!(default, want_repeat);
    assert_ne!(mirrored, default, "the mode changes the image");
    let err = render_in(
        "wrap-param",
        &[("tiles.shade", by_param), ("scene.toml", &scene("params = { mode = \"mirorr\" }\n"))],
    )
    .expect_err("a misspelt mode");
    assert!(err.contains("E0606") && err.contains("did you mean `mirror`?"), "{err}");
    let (code, out, _) = shadec_io(&["compile", "examples/shaders/planar.shade", "--set", "tiling=mirror"], "");
    assert_eq!(code, Some(0));
    assert!(out.contains("wrap: u32") || out.contains(", 2u)"), "mirror is folded to its code: {out}");
    let (code, _, err) = shadec_io(&["compile", "examples/shaders/planar.shade", "--set", "tiling=clmap"], "");
    assert_eq!(code, Some(2), "a bad --set is a usage error");
    assert!(err.contains("did you mean `clamp`?"), "{err}");
}

/// Nested parameters: `a.scale` of the checkerboard's marble square, set
/// from a scene in each TOML form, gives the image of the shader with that
/// argument written in; unset, the image of the default.
#[test]
fn nested_parameters_are_set_from_a_scene() {
    let board = |scale: &str| {
        format!(
            "import \"marble.shade\";\nsurface board() {{\n    material a = marble(scale: {scale});\n    material b = phong(kd: color(0.2));\n    return checker(P.xy * 2.0, a, b);\n}}\n"
        )
    };
    let marble = std::fs::read_to_string(root().join("examples/shaders/marble.shade")).expect("marble");
    let scene = |extra: &str| format!("{}{extra}", WRAP_SCENE.replace("tiles.shade", "board.shade"));
    let text = board("2.0");
    let mut loader = shade_check::FsLoader;
    let dir = root().join("target/tmp/nested");
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("marble.shade"), &marble).expect("write");
    let checked = shade_check::check_source("board.shade", &dir.join("board.shade"), text.clone(), &mut loader);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    let names: Vec<&str> = checked.program.surfaces[0].params.iter().map(|p| p.name.as_str()).collect();
    assert!(names.contains(&"a.scale") && names.contains(&"a.gain"), "{names:?}");
    let want =
        render_in("nested", &[("marble.shade", &marble), ("board.shade", &board("3.5")), ("scene.toml", &scene(""))])
            .expect("renders");
    let plain = render_in("nested", &[("board.shade", &board("2.0")), ("scene.toml", &scene(""))]).expect("renders");
    assert_ne!(want, plain, "the scale changes the image");
    for form in [
        "[object.params]\n\"a.scale\" = 3.5\n",
        "[object.params]\na.scale = 3.5\n",
        "params = { a = { scale = 3.5 } }\n",
    ] {
        let got =
            render_in("nested", &[("board.shade", &board("2.0")), ("scene.toml", &scene(form))]).expect("renders");
        assert_eq!(got, want, "{form}");
    }
    let err = render_in(
        "nested",
        &[("board.shade", &board("2.0")), ("scene.toml", &scene("[object.params]\n\"a.scael\" = 3.5\n"))],
    )
    .expect_err("a misspelt nested name");
    assert!(err.contains("E0605") && err.contains("did you mean `a.scale`?"), "{err}");
    let err = render_in(
        "nested",
        &[("board.shade", &board("2.0")), ("scene.toml", &scene("[object.params]\n\"a.scale\" = true\n"))],
    )
    .expect_err("a wrong type");
    assert!(err.contains("E0606"), "{err}");
}

/// An `int` with `choices` is set by the choice's name or by its number,
/// from a scene and from `--set`.
#[test]
fn a_choice_is_set_by_name_or_number() {
    let shader = "surface tiles(int pattern = 0 [[ choices = [\"checks\", \"bricks\", \"noise\"] ]]) {\n    return emission(color(float(pattern) * 0.25));\n}\n";
    let scene = |extra: &str| format!("{WRAP_SCENE}{extra}");
    let by_name =
        render_in("choice", &[("tiles.shade", shader), ("scene.toml", &scene("params = { pattern = \"noise\" }\n"))])
            .expect("renders");
    let by_number =
        render_in("choice", &[("tiles.shade", shader), ("scene.toml", &scene("params = { pattern = 2 }\n"))])
            .expect("renders");
    assert_eq!(by_name, by_number);
    assert!(by_name.iter().any(|p| (p[0] - 0.5).abs() < 1e-6), "pattern 2 emits 0.5");
    let err =
        render_in("choice", &[("tiles.shade", shader), ("scene.toml", &scene("params = { pattern = \"brick\" }\n"))])
            .expect_err("not a choice");
    assert!(err.contains("did you mean `bricks`?"), "{err}");
    let dir = root().join("target/tmp/choice");
    let (code, out, err) =
        shadec_io(&["compile", &dir.join("tiles.shade").display().to_string(), "--set", "pattern=bricks"], "");
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("0.25f"), "pattern 1 folded: {out}");
}

/// The footprint of a periodic mapping's angular coordinate is as small on
/// the seam as beside it: the forward difference is taken the short way
/// round, not across a whole period.
#[test]
fn periodic_mappings_have_small_footprints_on_the_seam() {
    for mapping in ["spherical", "cylindrical"] {
        let text = format!("surface s() {{ return emission(color(filterwidth({mapping}(P).x))); }}");
        let checked = check_text(&text);
        assert!(!checked.has_errors(), "{}", rendered(&checked));
        let surface = Surface::new(&checked.program.surfaces[0]).expect("verifies");
        for precision_f32 in [false, true] {
            let widths = |points: &[(V3<f64>, V3<f64>)]| -> Vec<f64> {
                let run = |p: V3<f64>, d: V3<f64>| -> f64 {
                    if precision_f32 {
                        let c = |v: V3<f64>| V3::new(v.x as f32, v.y as f32, v.z as f32);
                        let env: Env<f32> = Env::defaults(surface.tree());
                        let mut batch = Batch::new();
                        batch.push(&ShadingPoint { p: c(p), po: c(p), dpdx: c(d), ..ShadingPoint::default() });
                        let mut ws = Workspace::new();
                        surface.eval(&env, &batch, &mut ws).get(0, 0, 1).to_f64()
                    } else {
                        let env: Env<f64> = Env::defaults(surface.tree());
                        let mut batch = Batch::new();
                        batch.push(&ShadingPoint { p, po: p, dpdx: d, ..ShadingPoint::default() });
                        let mut ws = Workspace::new();
                        surface.eval(&env, &batch, &mut ws).get(0, 0, 1).to_f64()
                    }
                };
                points.iter().map(|(p, d)| run(*p, *d)).collect()
            };
            // On the seam (u = 0 at -z), stepping across it along x; and a
            // quarter turn away (at +x), stepping along z by the same amount.
            let step = 0.01;
            let seam = widths(&[
                (V3::new(-0.001, 0.3, -1.0), V3::new(step, 0.0, 0.0)),
                (V3::new(0.0, 0.3, -1.0), V3::new(step, 0.0, 0.0)),
                (V3::new(-0.004, 0.3, -1.0), V3::new(step, 0.0, 0.0)),
            ]);
            let side = widths(&[(V3::new(1.0, 0.3, 0.0), V3::new(0.0, 0.0, step))]);
            for w in &seam {
                assert!(
                    (w - side[0]).abs() < 0.1 * side[0],
                    "{mapping} (f32: {precision_f32}): seam {seam:?}, side {side:?}"
                );
            }
            assert!(side[0] > 0.0 && side[0] < 0.01, "{mapping}: {side:?}");
        }
    }
}

/// The instance name of a declaration belongs to its own call, built-in or
/// not: in `material a = mix(marble(), ...)` the marble is named after the
/// surface, not `a`; a wrap parameter without a default is `repeat`.
#[test]
fn instance_names_and_wrap_defaults() {
    let marble = std::fs::read_to_string(root().join("examples/shaders/marble.shade")).expect("marble");
    let dir = root().join("target/tmp/instance-names");
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("marble.shade"), &marble).expect("write");
    let text = "import \"marble.shade\";\nsurface s(wrap edge) {\n    material a = mix(marble(scale: 3.0), emission(color(0.0)), 0.5);\n    material b = marble(gain: 1.0);\n    return b + a;\n}\n";
    let mut loader = shade_check::FsLoader;
    let checked = shade_check::check_source("s.shade", &dir.join("s.shade"), text.to_string(), &mut loader);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    let tree = &checked.program.surfaces.iter().find(|t| t.name == "s").expect("s");
    let names: Vec<&str> = tree.params.iter().map(|p| p.name.as_str()).collect();
    assert!(names.contains(&"marble.scale") && names.contains(&"b.gain"), "{names:?}");
    assert!(!names.iter().any(|n| n.starts_with("a.")), "{names:?}");
    let edge = tree.params.iter().find(|p| p.name == "edge").expect("edge");
    assert_eq!(edge.default, Constant::Wrap(shade_ir::Wrap::Repeat));
}
