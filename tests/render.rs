//! The renderer: golden images, bad scenes, the command line.

use std::path::{Path, PathBuf};

use shade_render::{RenderOptions, load_scene, render};

use crate::common::root;

/// Renders a scene file with default options.
pub(crate) fn render_file(path: &Path) -> shade_render::Image {
    render_file_filtered(path, shade_ir::Filter::Footprint)
}

fn render_file_filtered(path: &Path, filter: shade_ir::Filter) -> shade_render::Image {
    let text = std::fs::read_to_string(path).expect("scene");
    let scene = shade_render::load::load_scene_filtered(path, &text, None, true, filter)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.render(false)));
    render(&scene, &RenderOptions::default(), &|_| {})
}

/// How far one 8-bit sRGB image is from another: the RMSE over all channels
/// (of 255), the share of pixels with a channel off by more than 8, and a
/// difference image (x8).
pub(crate) fn difference(got: &image::RgbImage, want: &image::RgbImage) -> (f64, f64, image::RgbImage) {
    let mut sq = 0.0;
    let mut off = 0usize;
    let mut diff = image::RgbImage::new(got.width(), got.height());
    for ((g, w), d) in got.pixels().zip(want.pixels()).zip(diff.pixels_mut()) {
        let mut worst = 0i32;
        for c in 0..3 {
            let e = g[c] as i32 - w[c] as i32;
            sq += (e * e) as f64;
            worst = worst.max(e.abs());
            d[c] = (e.abs() * 8).min(255) as u8;
        }
        if worst > 8 {
            off += 1;
        }
    }
    let n = (got.width() * got.height()) as f64;
    ((sq / (3.0 * n)).sqrt(), off as f64 / n, diff)
}

/// The golden-image metric: over 8-bit sRGB channels, the RMSE must be at
/// most 1.0 (of 255) and at most 0.5% of pixels may have a channel off by
/// more than 8. Rendering is deterministic on one machine; the slack covers
/// libm differences between machines.
pub(crate) fn compare(name: &str, got: &image::RgbImage, want: &image::RgbImage) -> Result<(), String> {
    if got.dimensions() != want.dimensions() {
        return Err(format!("{name}: size {:?}, reference {:?}", got.dimensions(), want.dimensions()));
    }
    let (rmse, share, diff) = difference(got, want);
    if rmse <= 1.0 && share <= 0.005 {
        return Ok(());
    }
    let dir = root().join("target/golden-diff");
    let _ = std::fs::create_dir_all(&dir);
    let diff_path = dir.join(format!("{name}.diff.png"));
    let got_path = dir.join(format!("{name}.png"));
    let _ = diff.save(&diff_path);
    let _ = got.save(&got_path);
    Err(format!(
        "{name}: RMSE {rmse:.3}/255, {:.3}% of pixels off by more than 8/255; difference image (x8): {}, render: {}",
        share * 100.0,
        diff_path.display(),
        got_path.display()
    ))
}

/// The golden scenes of tests/data/golden (the default filter) and of
/// tests/data/golden/bandlimit (rendered with `--filter bandlimit`).
#[test]
fn golden_images() {
    golden_dir(&root().join("tests/data/golden"), shade_ir::Filter::Footprint);
}

#[test]
fn band_limited_golden_images() {
    golden_dir(&root().join("tests/data/golden/bandlimit"), shade_ir::Filter::Bandlimit);
}

fn golden_dir(dir: &Path, filter: shade_ir::Filter) {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("golden dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 2);
    let bless = std::env::var_os("UPDATE_GOLDEN").is_some();
    let mut failures = Vec::new();
    for scene in &scenes {
        let name = scene.file_stem().and_then(|s| s.to_str()).unwrap_or("scene").to_string();
        let image = render_file_filtered(scene, filter).to_srgb8();
        let reference = dir.join(format!("{name}.png"));
        if bless {
            image.save(&reference).expect("write reference");
            continue;
        }
        let want = image::open(&reference)
            .unwrap_or_else(|e| panic!("{}: {e} (bless with UPDATE_GOLDEN=1)", reference.display()))
            .to_rgb8();
        if let Err(e) = compare(&name, &image, &want) {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_gallery_scene_loads_and_renders_small() {
    let dir = root().join("examples/scenes");
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("examples/scenes")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    assert!(!scenes.is_empty());
    for path in scenes {
        let text = std::fs::read_to_string(&path).expect("scene");
        let scene =
            load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}: {}", path.display(), e.render(false)));
        let opts = RenderOptions { size: Some((24, 24)), ..RenderOptions::default() };
        let image = render(&scene, &opts, &|_| {});
        assert!(image.pixels.iter().all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)), "{}", path.display());
        assert!(image.pixels.iter().any(|p| p.iter().any(|c| *c > 0.0)), "{} is black", path.display());
    }
}

#[test]
fn bad_scenes() {
    insta::glob!("data/bad_scenes", "*.toml", |path| {
        let text = std::fs::read_to_string(path).expect("scene");
        let err = match load_scene(path, &text, None) {
            Ok(_) => panic!("{} loaded without error", path.display()),
            Err(e) => e,
        };
        let text = err.render(false);
        // Machine paths (the asset root) are replaced for the snapshot.
        let root_str = root().display().to_string();
        insta::assert_snapshot!(text.replace(&root_str, "<root>"));
    });
}

#[test]
fn typo_in_parameter_exits_one_with_location_and_suggestion() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(["render", "tests/data/bad_scenes/param_typo.toml", "-o", "target/typo.png", "--color", "never"])
        .current_dir(root())
        .output()
        .expect("run shadec");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("param_typo.toml:10:1"), "{err}");
    assert!(err.contains("did you mean `scale`?"), "{err}");
}

#[test]
fn default_scene_renders_from_anywhere() {
    let dir = std::env::temp_dir().join(format!("shadec-test-default-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(["render", "-o", "out.png", "--size", "48x32", "--quiet"])
        .current_dir(&dir)
        .output()
        .expect("run shadec");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = image::open(dir.join("out.png")).expect("an image").to_rgb8();
    assert_eq!(img.dimensions(), (48, 32));
    let distinct: std::collections::BTreeSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 100, "the default scene should show something, got {} colours", distinct.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frames_render_a_numbered_sequence() {
    let dir = std::env::temp_dir().join(format!("shadec-test-frames-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(["render", "--frames", "0..2", "--fps", "4", "-o"])
        .arg(dir.join("f_%03d.png"))
        .args(["--size", "16x16", "--quiet"])
        .current_dir(root())
        .output()
        .expect("run shadec");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for k in 0..=2 {
        assert!(dir.join(format!("f_{k:03}.png")).exists(), "frame {k}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Octave clamping by the scene's footprints changes no pixel of a render
/// made with the same options, and does clamp something on scenes seen
/// from afar.
#[test]
fn octave_clamping_by_footprint_changes_no_pixel() {
    let mut clamped = 0;
    for name in ["marble_far", "turbulence", "bricks", "default"] {
        let path = root().join(format!("examples/scenes/{name}.toml"));
        let text = std::fs::read_to_string(&path).expect("scene");
        let mut scene = load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
        for spp in [1, 4] {
            let opts = RenderOptions { size: Some((64, 48)), spp, ..RenderOptions::default() };
            let before = render(&scene, &opts, &|_| {});
            let demand = shade_render::render::octave_demand(&scene, &opts);
            let originals: Vec<_> = scene.objects.iter().map(|o| o.surface.clone()).collect();
            for (o, d) in scene.objects.iter_mut().zip(&demand) {
                let Some(d) = d else { continue };
                let tree = o.surface.tree();
                let spec = shade_opt::Specialization {
                    fixed: vec![None; tree.params.len()],
                    max_octaves: Some(d.ceil() as i32),
                };
                let (special, stats) = shade_opt::specialize(tree, &spec).expect("specializes");
                clamped += stats.octaves_clamped;
                o.surface = std::sync::Arc::new(shade_eval::Surface::new(&special).expect("verifies"));
            }
            let after = render(&scene, &opts, &|_| {});
            assert!(before.pixels == after.pixels, "{name} at {spp} spp: clamping octaves changed the picture");
            for (o, s) in scene.objects.iter_mut().zip(originals) {
                o.surface = s;
            }
        }
    }
    assert!(clamped > 0, "no fbm was clamped");
}

/// A parameter value outside its declared `[[ min, max ]]` is a warning at
/// the scene's line (W0006); the scene loads and the value is used.
#[test]
fn value_outside_declared_range_warns_at_the_scene_line() {
    let path = root().join("tests/data/scenes/out_of_range.toml");
    let text = std::fs::read_to_string(&path).expect("scene");
    let scene = load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
    let warnings = scene.render_warnings(false).replace(&root().display().to_string(), "<root>");
    assert_eq!(warnings.matches("warning[W0006]").count(), 2, "{warnings}");
    assert!(warnings.contains("`gain` = 50 is outside its declared range [0, 10]"), "{warnings}");
    assert!(warnings.contains("out_of_range.toml:13:8"), "{warnings}");
    assert!(warnings.contains("`octaves` = 0 is outside its declared range [1, 10]"), "{warnings}");
    assert!(warnings.contains("out_of_range.toml:14:11"), "{warnings}");
    assert!(warnings.contains("`gain` is declared at ") && warnings.contains("marble.shade:10:11"), "{warnings}");
    // Unspecialized, the value is still a parameter: the one given.
    let plain = shade_render::load::load_scene_with(&path, &text, None, false)
        .unwrap_or_else(|e| panic!("{}", e.render(false)));
    let tree = plain.objects[0].surface.tree();
    let gain = tree.params.iter().position(|p| p.name == "gain").expect("gain");
    assert_eq!(plain.objects[0].params[gain].as_f64(), Some(50.0));

    let out = std::process::Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args([
            "render",
            "tests/data/scenes/out_of_range.toml",
            "-o",
            "target/out_of_range.png",
            "--quiet",
            "--color",
            "never",
        ])
        .current_dir(root())
        .output()
        .expect("run shadec");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("warning[W0006]") && err.contains("out_of_range.toml:13:8"), "{err}");
}

/// `shadec compile --set` outside the range warns too, at the declaration.
#[test]
fn set_outside_declared_range_warns() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(["compile", "examples/shaders/marble.shade", "--set", "gain=-1", "-o", "-", "--color", "never"])
        .current_dir(root())
        .output()
        .expect("run shadec");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("warning[W0006]: `gain` = -1 is outside its declared range [0, 10]"), "{err}");
    assert!(err.contains("marble.shade:10:11") && err.contains("`--set gain=-1`"), "{err}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args(["compile", "examples/shaders/marble.shade", "--set", "gain=2", "-o", "-"])
        .current_dir(root())
        .output()
        .expect("run shadec");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && !err.contains("W0006"), "{err}");
}
