//! Every seed of the fuzz targets (tests/data/fuzz-seeds/<target>/) through
//! the same entry function its target calls (fuzz/src/lib.rs), so that the
//! inputs the fuzzers found, crashes fixed since included, stay harmless
//! without a fuzzer. See docs/reliability.md.

#[path = "../../../fuzz/src/lib.rs"]
mod targets;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

/// The workspace root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("workspace root")
}

fn replay(target: &str, run: impl Fn(&[u8])) {
    let dir = root().join("tests/data/fuzz-seeds").join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no seeds for {target}");
    let mut failed = Vec::new();
    for file in &files {
        let data = std::fs::read(file).expect("seed is readable");
        if catch_unwind(AssertUnwindSafe(|| run(&data))).is_err() {
            failed.push(file.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    targets::remove_scratch();
    assert!(failed.is_empty(), "{target}: {} of {} seeds panic: {failed:?}", failed.len(), files.len());
}

#[test]
fn fuzz_seeds_lex_parse() {
    replay("fuzz_lex_parse", targets::lex_parse);
}

#[test]
fn fuzz_seeds_check() {
    replay("fuzz_check", targets::check);
}

#[test]
fn fuzz_seeds_wgsl() {
    replay("fuzz_wgsl", targets::wgsl);
}

#[test]
fn fuzz_seeds_scene() {
    let examples = root().join("examples");
    replay("fuzz_scene", |data| targets::scene(data, Path::new(&examples)));
}

#[test]
fn fuzz_seeds_obj() {
    replay("fuzz_obj", targets::obj);
}

#[test]
fn fuzz_seeds_image() {
    replay("fuzz_image", targets::image);
}

#[test]
fn fuzz_seeds_eval_line() {
    replay("fuzz_eval_line", targets::eval_line);
}

/// The hand-made image seeds are valid files of each format and layout, so
/// the image target starts from inputs its decoders accept.
#[test]
fn fuzz_seeds_images_decode() {
    use shade_eval::kernels::texture::{ColorSpace, Texture};
    let dir = root().join("tests/data/fuzz-seeds/fuzz_image");
    for (name, w, h) in [
        ("gray8.png", 2, 2),
        ("graya8.png", 3, 1),
        ("rgba16.png", 1, 2),
        ("palette.png", 2, 1),
        ("rgb8_3x3.png", 3, 3),
        ("tiny.hdr", 3, 2),
        ("gray8x8.jpg", 8, 8),
        ("gray16x8.jpg", 16, 8),
        ("ycc8x8.jpg", 8, 8),
    ] {
        let t = Texture::load(dir.join(name), ColorSpace::Srgb).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((t.width(), t.height()), (w, h), "{name}");
    }
}
