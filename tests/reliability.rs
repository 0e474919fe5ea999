//! Reliability: inputs that once made shadec hang, abort, read outside its
//! asset root or lose a file (docs/reliability.md lists each limit). Every
//! test here failed before its fix.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::common::{check_text, rendered, root, shadec_in};

fn shadec_stdin(dir: &Path, args: &[&str], input: &str) -> (i32, String, String) {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run shadec");
    // shadec may exit (on an error in the expression) before it reads its
    // input; a closed pipe here is not the test's concern.
    let _ = child.stdin.take().unwrap().write_all(input.as_bytes());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh folder under target/ for one test.
fn scratch(name: &str) -> PathBuf {
    let d = root().join("target/reliability").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const EMIT: &str = "surface s(color c = color(0.5, 0.5, 0.5)) { return emission(c); }\n";

/// A tiny scene wearing `shader` (a file name in the same folder), with
/// `extra` appended (more objects, lights).
fn scene_text(shader: &str, extra: &str) -> String {
    format!(
        "[camera]\nposition = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nresolution = [8, 8]\n\n\
         [[object]]\nshape = \"sphere\"\nshader = \"{shader}\"\n{extra}"
    )
}

// ----- 1. exponential inlining ----------------------------------------------

#[test]
fn forty_levels_of_doubled_calls_check_clean() {
    let mut text = String::from("float f0(float x) { return noise(x); }\n");
    for k in 1..=40 {
        text.push_str(&format!("float f{k}(float x) {{ return f{}(x) + f{}(x); }}\n", k - 1, k - 1));
    }
    text.push_str("surface s() { return emission(color(f40(P.x))); }\n");
    let checked = check_text(&text);
    assert!(checked.diagnostics.is_empty(), "{}", rendered(&checked));
    // The result is small: the tree is hash-consed.
    assert!(checked.program.surfaces[0].nodes.len() < 200);
}

#[test]
fn thirty_levels_of_surfaces_calling_surfaces_check_clean() {
    let mut text = String::from("surface s0() { return emission(color(noise(P))); }\n");
    for k in 1..=30 {
        text.push_str(&format!("surface s{k}() {{ return layer(s{}(), s{}(), 0.5); }}\n", k - 1, k - 1));
    }
    let checked = check_text(&text);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    assert_eq!(checked.program.surfaces.len(), 31);
}

#[test]
fn a_tree_that_really_grows_is_refused_once_with_its_call_chain() {
    let mut text = String::from("float f0(float x) { return noise(x); }\n");
    for k in 1..=40 {
        text.push_str(&format!("float f{k}(float x) {{ return f{}(sin(x)) + f{}(x * 1.5); }}\n", k - 1, k - 1));
    }
    text.push_str("surface s() { return emission(color(f40(P.x))); }\n");
    let checked = check_text(&text);
    let too_large: Vec<_> = checked.diagnostics.iter().filter(|d| d.code.0 == "E0208").collect();
    assert_eq!(too_large.len(), 1, "{}", rendered(&checked));
    let text = rendered(&checked);
    assert!(text.contains("call chain: f"), "{text}");
}

// ----- 2. and 7. the sandbox --------------------------------------------------

#[test]
fn an_obj_material_library_is_never_opened() {
    let d = scratch("mtllib");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    // /dev/zero would abort the loader and a FIFO would hang it, were the
    // library opened.
    std::fs::write(
        d.join("m.obj"),
        "mtllib /dev/zero\nmtllib fifo.mtl\nusemtl x\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let _ = Command::new("mkfifo").arg(d.join("fifo.mtl")).status();
    let scene = scene_text("s.shade", "").replace("shape = \"sphere\"", "shape = \"mesh\"\nfile = \"m.obj\"");
    std::fs::write(d.join("scene.toml"), scene).unwrap();
    let (code, _, err) = shadec_in(&d, &["render", "scene.toml", "-o", "out.png", "--quiet"]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_fifo_as_a_mesh_is_an_error_not_a_hang() {
    let d = scratch("fifo_mesh");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    let status = Command::new("mkfifo").arg(d.join("m.obj")).status();
    if !status.is_ok_and(|s| s.success()) {
        eprintln!("SKIPPED: mkfifo is not available");
        return;
    }
    let scene = scene_text("s.shade", "").replace("shape = \"sphere\"", "shape = \"mesh\"\nfile = \"m.obj\"");
    std::fs::write(d.join("scene.toml"), scene).unwrap();
    let (code, _, err) = shadec_in(&d, &["render", "--color", "never", "scene.toml", "-o", "out.png"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("E0609") && err.contains("not a regular file"), "{err}");
}

#[test]
fn check_tree_and_eval_refuse_imports_outside_the_root() {
    let d = scratch("import_outside");
    std::fs::write(d.join("x.shade"), "import \"/etc/passwd\";\nsurface s() { return emission(color(1.0)); }\n")
        .unwrap();
    for args in [vec!["check", "--color", "never", "x.shade"], vec!["tree", "--color", "never", "x.shade"]] {
        let (code, _, err) = shadec_in(&d, &args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("outside the asset root"), "{args:?}: {err}");
        assert!(!err.contains("root:x:0:0"), "{args:?} printed a line of the file: {err}");
    }
    let (code, _, err) = shadec_stdin(&d, &["eval", "--color", "never", "--import", "x.shade", "P.x"], "0 0 0\n");
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("outside the asset root"), "{err}");
}

#[test]
fn a_scene_cannot_set_an_absolute_root() {
    let d = scratch("absolute_root");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    std::fs::write(d.join("scene.toml"), format!("root = \"/\"\n{}", scene_text("s.shade", ""))).unwrap();
    let (code, _, err) = shadec_in(&d, &["render", "--color", "never", "scene.toml", "-o", "out.png"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("E0607") && err.contains("scene.toml:1:"), "{err}");
}

// ----- 3. allocation at documented limits --------------------------------------

#[test]
fn frames_are_made_one_at_a_time() {
    // The whole range used to be listed first (171 GB for this one).
    let d = scratch("frames");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    std::fs::write(d.join("scene.toml"), scene_text("s.shade", "")).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(["render", "scene.toml", "--size", "2x2", "--frames", "0..4294967295", "-o", "f_%010d.png"])
        .current_dir(&d)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let first = BufReader::new(child.stderr.take().unwrap()).lines().next().map(|l| l.unwrap_or_default());
    let _ = child.kill();
    let _ = child.wait();
    let first = first.unwrap_or_default();
    assert!(first.starts_with("wrote f_0000000000.png"), "{first}");
}

#[cfg(unix)]
#[test]
fn memory_per_tile_is_bounded_whatever_the_samples() {
    // 8x8 pixels at 65,536 spp: 4,194,304 shading points in one tile, once
    // all held at once (about 180 bytes each, 750 MB); now shaded 16,384 at
    // a time, so the render fits in 400 MB of address space.
    let d = scratch("tile_memory");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    std::fs::write(d.join("scene.toml"), scene_text("s.shade", "")).unwrap();
    let bin = env!("CARGO_BIN_EXE_shadec");
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v 400000 && exec '{bin}' render scene.toml --size 8x8 --spp 65536 --quiet"))
        .current_dir(&d)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}

// ----- 4. frame patterns ----------------------------------------------------

#[test]
fn a_huge_frame_number_width_is_an_error_not_a_panic() {
    let d = scratch("pattern");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    std::fs::write(d.join("scene.toml"), scene_text("s.shade", "")).unwrap();
    for pattern in ["f_%999999999d.png", "f_%65536d.png", "f_%x.png", "f_%d_%d.png"] {
        let (code, _, err) = shadec_in(&d, &["render", "scene.toml", "--frames", "0..1", "-o", pattern]);
        assert_eq!(code, 2, "{pattern}: {err}");
        assert!(err.contains("output pattern"), "{pattern}: {err}");
    }
    let (code, _, err) = shadec_in(&d, &["render", "scene.toml", "--frames", "3..3", "-o", "a%%_%03d.png", "--quiet"]);
    assert_eq!(code, 0, "{err}");
    assert!(d.join("a%_003.png").is_file());
}

// ----- 5. no lost files ---------------------------------------------------------

#[test]
fn a_failed_write_keeps_the_previous_image() {
    let d = scratch("ulimit");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    std::fs::write(d.join("scene.toml"), scene_text("s.shade", "")).unwrap();
    let good = b"a good image from before".to_vec();
    std::fs::write(d.join("out.png"), &good).unwrap();
    // A file-size limit of 1 block (512 bytes): the 64x64 PNG is larger.
    let bin = env!("CARGO_BIN_EXE_shadec");
    let status = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -f 1 && exec '{bin}' render scene.toml --size 64x64 -o out.png --quiet"))
        .current_dir(&d)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&status.stderr);
    assert_eq!(status.status.code(), Some(2), "{err}");
    assert!(err.contains("cannot write"), "{err}");
    assert_eq!(std::fs::read(d.join("out.png")).unwrap(), good);
    let left: Vec<_> = std::fs::read_dir(&d).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name()).collect();
    assert_eq!(left.len(), 3, "a temporary file was left behind: {left:?}");
}

#[test]
fn an_output_that_is_an_input_is_refused() {
    let d = scratch("output_input");
    std::fs::write(d.join("x.shade"), EMIT).unwrap();
    let (code, _, err) = shadec_in(&d, &["compile", "x.shade", "-o", "x.shade"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("it is the input"), "{err}");
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("x.shade", d.join("link.wgsl")).unwrap();
        let (code, _, err) = shadec_in(&d, &["compile", "x.shade", "-o", "link.wgsl"]);
        assert_eq!(code, 2, "{err}");
    }
    assert_eq!(std::fs::read_to_string(d.join("x.shade")).unwrap(), EMIT);
    // A render may not overwrite its scene or shader either.
    std::fs::write(d.join("scene.toml"), scene_text("x.shade", "")).unwrap();
    let (code, _, err) = shadec_in(&d, &["render", "scene.toml", "-o", "x.shade.png", "--quiet"]);
    assert_eq!(code, 0, "{err}");
    std::fs::copy(d.join("x.shade"), d.join("shader.png")).unwrap();
    std::fs::write(d.join("scene2.toml"), scene_text("shader.png", "")).unwrap();
    let (code, _, err) = shadec_in(&d, &["render", "scene2.toml", "-o", "shader.png"]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(std::fs::read_to_string(d.join("shader.png")).unwrap(), EMIT);
}

// ----- 6. a linear front end ------------------------------------------------------

#[test]
fn did_you_mean_next_to_a_huge_name_finishes() {
    let long = "a".repeat(100_000);
    let text = format!("surface s() {{ float {long}b = 1.0; return emission(color({long}c)); }}\n");
    let checked = check_text(&text);
    assert!(checked.diagnostics.iter().any(|d| d.code.0 == "E0301"), "{}", rendered(&checked));
}

#[test]
fn thirty_thousand_declarations_check() {
    let mut text = String::from("surface s() {\n    float v0 = P.x;\n");
    for k in 1..30_000 {
        text.push_str(&format!("    float v{k} = v{} + 1.0;\n", k - 1));
    }
    text.push_str("    return emission(color(v29999));\n}\n");
    let checked = check_text(&text);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
}

#[test]
fn a_long_run_of_prefix_operators_before_an_error_recovers_in_linear_time() {
    // Read as a list now; the recursive rule put one parser state per
    // operator on the stack, and recovery cost its square (minutes here).
    let text = format!("surface s() {{ bool b = {}true return emission(color(1.0)); }}\n", "!".repeat(50_000));
    let checked = check_text(&text);
    assert!(checked.diagnostics.iter().any(|d| d.code.0 == "E0101"), "{}", rendered(&checked));
    // The same nodes as before: an even run of `!` is the operand itself.
    let checked = check_text(&format!(
        "surface s() {{ bool b = {}(P.x > 0.0); return emission(color(b ? 1.0 : 0.0)); }}\n",
        "!".repeat(10_000)
    ));
    assert!(!checked.has_errors(), "{}", rendered(&checked));
}

#[test]
fn a_thousand_files_importing_each_other_are_checked_once_each() {
    let d = scratch("import_chain");
    let n = 1000;
    let mut args = vec!["check".to_string()];
    for i in 0..n {
        let import = if i + 1 < n { format!("import \"f{}.shade\";\n", i + 1) } else { String::new() };
        std::fs::write(d.join(format!("f{i}.shade")), format!("{import}float g{i}(float x) {{ return x + {i}.0; }}\n"))
            .unwrap();
        args.push(format!("f{i}.shade"));
    }
    // In the worst order: each file imports all the files after it.
    args[1..].reverse();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, _, err) = shadec_in(&d, &args);
    assert_eq!(code, 0, "{err}");
}

// ----- 8. no internal compiler error from user input -----------------------------

#[test]
fn eval_of_a_static_value_is_a_user_error() {
    for expr in ["\"x\"", "repeat", "clamp", "mirror"] {
        let (code, _, err) = shadec_stdin(&root(), &["eval", "--color", "never", expr], "0 0 0\n");
        assert_eq!(code, 1, "{expr}: {err}");
        assert!(err.contains("E0420") && !err.contains("E9001"), "{expr}: {err}");
    }
}

// ----- 9. a closed stderr ------------------------------------------------------------

#[test]
fn a_closed_stderr_ends_quietly_with_exit_two() {
    let d = scratch("closed_stderr");
    let text: String = (0..3000).map(|i| format!("surface s{i}() {{ return emission(color(x{i})); }}\n")).collect();
    std::fs::write(d.join("bad.shade"), text).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(["check", "--color", "never", "bad.shade"])
        .current_dir(&d)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read one line, then close the pipe (as `2>&1 | head -1` does).
    let mut first = String::new();
    let mut reader = BufReader::new(child.stderr.take().unwrap());
    reader.read_line(&mut first).unwrap();
    drop(reader);
    let status = child.wait().unwrap();
    assert!(first.contains("E0301"), "{first}");
    assert_eq!(status.code(), Some(2));
}

// ----- 10. numbers of scenes and of the command line ------------------------------------

#[test]
fn every_bad_number_of_a_scene_is_reported_at_its_line() {
    let d = scratch("bad_numbers");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    let text = "[camera]\nposition = [nan, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = inf\nresolution = [32, 32, 32]\n\n\
                [[light]]\nposition = [0.0, inf, 0.0]\nintensity = nan\n\n\
                [[object]]\nshape = \"sphere\"\nshader = \"s.shade\"\ncenter = [0.0, 0.0, nan]\nradius = -1.0\n\n\
                [[object]]\nshape = \"mesh\"\nfile = \"m.obj\"\nscale = 0.0\nshader = \"s.shade\"\n";
    std::fs::write(d.join("scene.toml"), text).unwrap();
    std::fs::write(d.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let (code, _, err) = shadec_in(&d, &["render", "--color", "never", "scene.toml", "-o", "out.png"]);
    assert_eq!(code, 1, "{err}");
    let lines: Vec<usize> = err
        .lines()
        .filter_map(|l| l.trim().strip_prefix("┌─ scene.toml:"))
        .filter_map(|l| l.split(':').next()?.parse().ok())
        .collect();
    assert_eq!(lines, vec![2, 4, 5, 8, 9, 14, 15, 20], "{err}");
}

#[test]
fn a_huge_plane_normal_is_not_zero() {
    let d = scratch("huge_normal");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    let scene = scene_text("s.shade", "")
        .replace("shape = \"sphere\"", "shape = \"plane\"\npoint = [0.0, 0.0, -1.0]\nnormal = [1e308, 1e308, 0.0]");
    std::fs::write(d.join("scene.toml"), scene).unwrap();
    let (code, _, err) = shadec_in(&d, &["render", "scene.toml", "-o", "out.png", "--quiet"]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn command_line_numbers_are_checked() {
    let d = scratch("cli_numbers");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    std::fs::write(d.join("scene.toml"), scene_text("s.shade", "")).unwrap();
    for args in [
        vec!["render", "scene.toml", "--spp", "0"],
        vec!["render", "scene.toml", "--spp", "65537"],
        vec!["render", "scene.toml", "--fps", "0", "--frames", "0..1"],
        vec!["render", "scene.toml", "--time", "nan"],
        vec!["render", "scene.toml", "--time", "inf"],
    ] {
        let (code, _, err) = shadec_in(&d, &args);
        assert_eq!(code, 2, "{args:?}: {err}");
    }
    let (code, _, err) = shadec_in(&d, &["render", "scene.toml", "--time", "-1", "-o", "t.png", "--quiet"]);
    assert_eq!(code, 0, "{err}");
}

// ----- 11. docs and behaviour agree ---------------------------------------------------------

#[test]
fn the_largest_float_as_documented_is_accepted() {
    let checked = check_text("surface s() { return emission(color(3.4028235e38 * 0.0)); }\n");
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    let checked = check_text("surface s() { return emission(color(3.4028236e38 * 0.0)); }\n");
    assert!(checked.has_errors());
}

#[test]
fn eval_prints_the_shortest_form_and_takes_trailing_comments() {
    let (code, out, err) = shadec_stdin(&root(), &["eval", "P.x"], "1e308 0 0 # a comment\n0.5 0 0\n");
    assert_eq!(code, 0, "{err}");
    assert_eq!(out, "1e308\n0.5\n");
    let (code, _, err) = shadec_stdin(&root(), &["eval", "uv.x", "--columns", "uv,time,dPdx"], "1 2\n");
    assert_eq!(code, 1);
    assert!(err.contains("(uv time dPdx)"), "{err}");
}

#[test]
fn a_byte_order_mark_is_accepted_and_invalid_utf8_is_located() {
    let d = scratch("utf8");
    std::fs::write(d.join("bom.shade"), format!("\u{feff}{EMIT}")).unwrap();
    let (code, _, err) = shadec_in(&d, &["check", "bom.shade"]);
    assert_eq!(code, 0, "{err}");
    let mut bytes = b"surface s() {\n    return emission(color(1.0)); // caf".to_vec();
    bytes.extend_from_slice(&[0xe9, b'\n']);
    bytes.extend_from_slice(b"}\n\xff\n");
    std::fs::write(d.join("latin1.shade"), bytes).unwrap();
    let (code, _, err) = shadec_in(&d, &["check", "--color", "never", "latin1.shade"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("invalid UTF-8") && err.contains("latin1.shade:4:1"), "{err}");
}

#[test]
fn a_two_vertex_face_is_an_error() {
    let d = scratch("two_vertex_face");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    std::fs::write(d.join("m.obj"), "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\nf 1 2\n").unwrap();
    let scene = scene_text("s.shade", "").replace("shape = \"sphere\"", "shape = \"mesh\"\nfile = \"m.obj\"");
    std::fs::write(d.join("scene.toml"), scene).unwrap();
    let (code, _, err) = shadec_in(&d, &["render", "--color", "never", "scene.toml", "-o", "out.png"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("E0609") && err.contains("line 5"), "{err}");
}

// ----- the limits table -------------------------------------------------------

#[test]
fn documented_limits_match_the_code() {
    let limits: &[(&str, u64)] = &[
        ("shade_check::MAX_TREE_NODES", shade_check::MAX_TREE_NODES as u64),
        ("shade_check::MAX_INLINED_CALLS", shade_check::MAX_INLINED_CALLS as u64),
        ("shade_check::MAX_LOOP_ITERATIONS", shade_check::MAX_LOOP_ITERATIONS as u64),
        ("shade_check::MAX_UNROLLED_ITERATIONS", shade_check::MAX_UNROLLED_ITERATIONS as u64),
        ("shade_syntax::MAX_STATEMENT_DEPTH", shade_syntax::MAX_STATEMENT_DEPTH as u64),
        ("shade_check::sandbox::MAX_SOURCE_BYTES", shade_check::sandbox::MAX_SOURCE_BYTES),
        ("shade_render::obj::MAX_MESH_BYTES", shade_render::obj::MAX_MESH_BYTES),
        ("shade_render::render::MAX_SPP", shade_render::render::MAX_SPP as u64),
        ("shade_render::render::MAX_PENDING", shade_render::render::MAX_PENDING as u64),
        ("shade_scene::validate::MAX_RESOLUTION", shade_scene::validate::MAX_RESOLUTION as u64),
        ("shade_bake::MAX_SIZE", shade_bake::MAX_SIZE as u64),
        ("shade_diag::suggest::SUGGEST_MAX_LEN", shade_diag::suggest::SUGGEST_MAX_LEN as u64),
        ("shade_diag::suggest::SUGGEST_MAX_CANDIDATES", shade_diag::suggest::SUGGEST_MAX_CANDIDATES as u64),
        ("shade_serve::MAX_BODY", shade_serve::MAX_BODY as u64),
        ("shade_serve::MAX_REQUESTS", shade_serve::MAX_REQUESTS as u64),
    ];
    let doc = std::fs::read_to_string(root().join("docs/reliability.md")).unwrap();
    for (name, value) in limits {
        let row = doc
            .lines()
            .find(|l| l.starts_with('|') && l.contains(&format!("`{name}`")))
            .unwrap_or_else(|| panic!("docs/reliability.md has no row for `{name}`"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2], value.to_string(), "docs/reliability.md: `{name}`");
    }
    // The frame-number width lives in the binary: checked by behaviour.
    let d = scratch("frame_width");
    std::fs::write(d.join("s.shade"), EMIT).unwrap();
    std::fs::write(d.join("scene.toml"), scene_text("s.shade", "")).unwrap();
    let (code, _, err) =
        shadec_in(&d, &["render", "scene.toml", "--size", "1x1", "--frames", "0..0", "-o", "f%016d.png", "--quiet"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, _) =
        shadec_in(&d, &["render", "scene.toml", "--size", "1x1", "--frames", "0..0", "-o", "f%017d.png"]);
    assert_eq!(code, 2);
}
