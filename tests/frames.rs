//! Frames across machines: `shadec render --frames` with `--shard K/N` and
//! `--skip-existing`, every frame written through a temporary file
//! (docs/scenes.md, "Rendering a shot on many machines").

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::common::root;

/// A shader whose colour changes with `time` at any resolution, so that
/// every frame of a shot differs from the others.
const SHADER: &str = "surface s() {\n    return emission(color(fract(0.37 * time + 0.5 * P.x), fract(0.21 * time + 0.5 * P.y), 0.5));\n}\n";

const SCENE: &str = "[camera]\nposition = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\nresolution = [32, 24]\n\n\
                     [[object]]\nshape = \"sphere\"\nshader = \"s.shade\"\n";

/// A fresh folder under target/ holding the scene.
fn scratch(name: &str) -> PathBuf {
    let d = root().join("target/frames").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("s.shade"), SHADER).unwrap();
    std::fs::write(d.join("scene.toml"), SCENE).unwrap();
    d
}

fn shadec(dir: &Path, args: &[&str]) -> (i32, String) {
    let (code, _, err) = crate::common::shadec_in(dir, args);
    (code, err)
}

/// The files of `dir` whose names start with `prefix`, sorted.
fn files(dir: &Path, prefix: &str) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(prefix))
        .collect();
    names.sort();
    names
}

/// Frames 0..4 of the scene, one plain run, in `dir/plain/`.
fn plain_run(dir: &Path) -> Vec<Vec<u8>> {
    std::fs::create_dir_all(dir.join("plain")).unwrap();
    let (code, err) =
        shadec(dir, &["render", "scene.toml", "--frames", "0..4", "--fps", "2", "-o", "plain/f_%02d.png"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("frames 0..4: 5 written, 0 skipped"), "{err}");
    let frames: Vec<Vec<u8>> =
        (0..5).map(|f| std::fs::read(dir.join(format!("plain/f_{f:02}.png"))).unwrap()).collect();
    for (i, a) in frames.iter().enumerate() {
        for b in &frames[i + 1..] {
            assert_ne!(a, b, "two frames of the test shot are the same; a misnumbered frame would go unseen");
        }
    }
    frames
}

#[test]
fn three_shards_make_the_frames_of_one_plain_run() {
    let d = scratch("shards");
    let plain = plain_run(&d);
    std::fs::create_dir_all(d.join("sharded")).unwrap();
    let bin = env!("CARGO_BIN_EXE_shadec");
    let children: Vec<_> = (0..3)
        .map(|k| {
            Command::new(bin)
                .args(["render", "scene.toml", "--frames", "0..4", "--fps", "2", "--shard"])
                .arg(format!("{k}/3"))
                .args(["-o", "sharded/f_%02d.png"])
                .current_dir(&d)
                .stdin(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("run shadec")
        })
        .collect();
    for (k, child) in children.into_iter().enumerate() {
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "shard {k}: {err}");
        // Frame f is shard f mod 3's: shard 0 has 0 and 3, 1 has 1 and 4, 2 has 2.
        for f in 0..5 {
            let wrote = err.contains(&format!("wrote sharded/f_{f:02}.png"));
            assert_eq!(wrote, f % 3 == k, "shard {k}, frame {f}: {err}");
        }
        let n = if k == 2 { 1 } else { 2 };
        assert!(err.contains(&format!("shard {k}/3 of frames 0..4: {n} written, 0 skipped")), "{err}");
    }
    assert_eq!(files(&d.join("sharded"), ""), (0..5).map(|f| format!("f_{f:02}.png")).collect::<Vec<_>>());
    for (f, want) in plain.iter().enumerate() {
        let got = std::fs::read(d.join(format!("sharded/f_{f:02}.png"))).unwrap();
        assert!(got == *want, "frame {f} of the shards differs from the plain run's");
    }
}

#[test]
fn a_shard_with_no_frames_in_the_range_succeeds_and_writes_nothing() {
    let d = scratch("empty_shard");
    let (code, err) = shadec(&d, &["render", "scene.toml", "--frames", "0..1", "--shard", "4/5", "-o", "f_%02d.png"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("shard 4/5 of frames 0..1: 0 written, 0 skipped"), "{err}");
    assert!(files(&d, "f_").is_empty());
}

#[test]
fn skip_existing_leaves_a_frame_alone_and_renders_the_missing_ones() {
    let d = scratch("skip");
    let plain = plain_run(&d);
    std::fs::create_dir_all(d.join("out")).unwrap();
    // Frame 2 exists (with content no render makes), an hour old.
    let kept = d.join("out/f_02.png");
    std::fs::write(&kept, b"not a png, and not to be touched").unwrap();
    let hour_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
    std::fs::File::options().write(true).open(&kept).unwrap().set_modified(hour_ago).unwrap();
    let before = std::fs::metadata(&kept).unwrap().modified().unwrap();
    let (code, err) = shadec(
        &d,
        &["render", "scene.toml", "--frames", "0..4", "--fps", "2", "--skip-existing", "-o", "out/f_%02d.png"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("skipped out/f_02.png (it exists)"), "{err}");
    assert!(!err.contains("wrote out/f_02.png"), "{err}");
    assert!(err.contains("frames 0..4: 4 written, 1 skipped"), "{err}");
    assert_eq!(std::fs::read(&kept).unwrap(), b"not a png, and not to be touched");
    assert_eq!(std::fs::metadata(&kept).unwrap().modified().unwrap(), before);
    for f in [0, 1, 3, 4] {
        assert!(std::fs::read(d.join(format!("out/f_{f:02}.png"))).unwrap() == plain[f], "frame {f}");
    }
    // A second run finds every frame and renders none.
    let (code, err) = shadec(
        &d,
        &["render", "scene.toml", "--frames", "0..4", "--fps", "2", "--skip-existing", "-o", "out/f_%02d.png"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("wrote"), "{err}");
    assert!(err.contains("frames 0..4: 0 written, 5 skipped"), "{err}");
}

/// A render killed part way through a shot leaves each frame either as it
/// was before or complete, never truncated under its final name; the only
/// thing it may leave besides is the one hidden temporary file it was
/// writing.
#[test]
fn a_killed_render_leaves_no_truncated_frame() {
    let d = scratch("killed");
    let frames = 400u32;
    let name = |f: u32| format!("f_{f:03}.png");
    let previous = b"the previous frame".to_vec();
    for f in 0..frames {
        std::fs::write(d.join(name(f)), &previous).unwrap();
    }
    // Big enough frames that the shot is far from done when frame 0 is.
    let mut child = Command::new(env!("CARGO_BIN_EXE_shadec"))
        .args([
            "render",
            "scene.toml",
            "--frames",
            "0..399",
            "--size",
            "256x192",
            "--spp",
            "16",
            "-q",
            "-o",
            "f_%03d.png",
        ])
        .current_dir(&d)
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("run shadec");
    let first = d.join(name(0));
    loop {
        if std::fs::read(&first).unwrap() != previous {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the render ended ({status}) before writing frame 0");
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // Meanwhile a reader of frames 1 to 3 sees each as it was or whole.
    // Kill the render as soon as one of its temporary files is seen, in the
    // middle of writing a frame where the timing allows, or else once frame
    // 3 is written. What is asserted holds whenever the kill lands.
    let whole =
        |bytes: &[u8]| bytes == previous || image::load_from_memory_with_format(bytes, image::ImageFormat::Png).is_ok();
    loop {
        let mut done = child.try_wait().unwrap().is_some();
        for f in 1..=3 {
            let bytes = std::fs::read(d.join(name(f))).unwrap();
            assert!(whole(&bytes), "frame {f} was seen truncated ({} bytes)", bytes.len());
            done |= f == 3 && bytes != previous;
        }
        if done || files(&d, ".").iter().any(|n| n.ends_with(".tmp")) {
            break;
        }
    }
    let _ = child.kill();
    child.wait().unwrap();
    let finals: Vec<String> = (0..frames).map(name).collect();
    let mut rendered = 0;
    for f in &finals {
        let bytes = std::fs::read(d.join(f)).unwrap();
        if bytes == previous {
            continue;
        }
        let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
            .unwrap_or_else(|e| panic!("{f} is neither the previous file nor a whole PNG: {e}"));
        assert_eq!((img.width(), img.height()), (256, 192), "{f}");
        rendered += 1;
    }
    assert!(rendered >= 1, "frame 0 was seen written");
    let others: Vec<String> = files(&d, "").into_iter().filter(|n| !finals.contains(n)).collect();
    let temporaries: Vec<&String> = others.iter().filter(|n| n.starts_with(".f_") && n.ends_with(".tmp")).collect();
    assert!(temporaries.len() <= 1, "{others:?}");
    assert_eq!(others.len(), 2 + temporaries.len(), "unexpected files: {others:?}");
}

#[test]
fn bad_shards_are_clear_errors() {
    let d = scratch("bad");
    for (shard, why) in [
        ("3/3", "the shard index K runs from 0 to N - 1 (2)"),
        ("0/0", "the number of shards N must be at least 1"),
        ("1", "is not K/N"),
        ("x/2", "`x` is not a shard index"),
        ("1/y", "`y` is not a number of shards"),
        ("-1/3", "`-1` is not a shard index"),
    ] {
        let flag = format!("--shard={shard}");
        let (code, err) = shadec(&d, &["render", "scene.toml", "--frames", "0..4", &flag, "-o", "f_%02d.png"]);
        assert_eq!(code, 2, "{shard}: {err}");
        assert!(err.contains(&format!("invalid value '{shard}' for '--shard <K/N>'")), "{shard}: {err}");
        assert!(err.contains(why), "{shard}: {err}");
        assert!(!err.contains("panicked"), "{shard}: {err}");
    }
    // A shard is a share of a range of frames.
    let (code, err) = shadec(&d, &["render", "scene.toml", "--shard", "0/2", "-o", "one.png"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--frames"), "{err}");
    assert!(files(&d, "f_").is_empty() && files(&d, "one").is_empty());
}

#[test]
fn a_failed_frame_does_not_stop_the_others() {
    let d = scratch("failed");
    // Frame 1's name is taken by a directory: it cannot be written.
    std::fs::create_dir(d.join("f_01.png")).unwrap();
    let (code, err) = shadec(&d, &["render", "scene.toml", "--frames", "0..3", "-o", "f_%02d.png"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot write `f_01.png`"), "{err}");
    assert!(err.contains("error: frames 0..3: 1 failed (1), 3 written, 0 skipped"), "{err}");
    for f in [0, 2, 3] {
        assert!(d.join(format!("f_{f:02}.png")).is_file(), "frame {f}");
    }
    // The summary is printed with --quiet too when a frame failed.
    let (code, err) = shadec(&d, &["render", "scene.toml", "--frames", "0..3", "-q", "-o", "f_%02d.png"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("1 failed (1)"), "{err}");
}
