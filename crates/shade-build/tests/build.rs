//! The build crate as a library: what it writes, and every bad input as an
//! error value with its rendered text (nothing written, nothing panics).

use std::path::{Path, PathBuf};

use shade_build::{Build, Entry};

fn examples() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples")).canonicalize().expect("examples")
}

/// A fresh folder under the target directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn writes_the_module_and_lists_every_file_read() {
    let out = scratch("ok");
    let ex = examples();
    let g = Build::new()
        .root(&ex)
        .file(ex.join("shaders/bricks.shade"))
        .file(ex.join("shaders/checkerboard.shade"))
        .entry(Entry::Fragment)
        .surface_group(2)
        .out_dir(&out)
        .compile()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(files_in(&out), ["shade.rs", "shade.wgsl"]);
    let rust = std::fs::read_to_string(&g.rust).expect("rust");
    assert!(rust.contains("pub mod bricks {"), "{rust}");
    assert!(rust.contains("pub const SURFACE_GROUP: u32 = 2;"));
    assert!(rust.contains("unsafe impl ::bytemuck::Pod for Params {}"));
    let wgsl = std::fs::read_to_string(&g.code).expect("wgsl");
    assert!(wgsl.contains("@group(2) @binding(0)"));
    // The file, what it imports, and the textures it samples.
    let names: Vec<String> = g.read.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert!(names.contains(&"bricks.shade".to_string()), "{names:?}");
    assert!(names.contains(&"wood.shade".to_string()), "{names:?}");
    assert!(names.contains(&"brick_albedo.png".to_string()), "{names:?}");
    assert!(names.contains(&"brick_normal.png".to_string()), "{names:?}");
}

/// Compiles `text` (written into a scratch folder as `s.shade`, with the
/// example textures beside it) and returns the error's text.
fn error_of(name: &str, text: &str, build: impl FnOnce(Build) -> Build) -> shade_build::Error {
    let dir = scratch(name);
    std::fs::write(dir.join("s.shade"), text).expect("write");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).expect("out");
    let b = build(Build::new().root(&dir).file(dir.join("s.shade")).out_dir(&out));
    let e = b.compile().expect_err("an error");
    assert!(files_in(&out).is_empty(), "a failed build wrote {:?}", files_in(&out));
    e
}

const GOOD: &str = "surface s(float k = 1.0) { return emission(color(k)); }\n";

#[test]
fn a_missing_file_is_an_error() {
    let e = error_of("missing", GOOD, |b| b.file("no/such/file.shade"));
    assert!(e.text().starts_with("error: cannot read `no/such/file.shade`:"), "{e}");
}

#[test]
fn syntax_and_type_errors_are_rendered_with_line_and_column() {
    let e = error_of("syntax", "surface s( { return emission(color(1)); }\n", |b| b);
    assert!(e.text().contains("s.shade:1:"), "{e}");
    assert!(e.text().starts_with("error[E0"), "{e}");
    let e = error_of(
        "type",
        "surface s() {\n    float x = color(1, 2, 3) + true;\n    return emission(color(x));\n}\n",
        |b| b,
    );
    assert!(e.text().contains("s.shade:2:"), "{e}");
    assert!(e.text().starts_with("error[E0"), "{e}");
    // Debug is the same readable text (what `fn main() -> Result<(), Error>` prints).
    assert!(format!("{e:?}").contains("s.shade:2:"));
}

#[test]
fn an_unknown_surface_is_an_error_with_a_suggestion() {
    let e = error_of("unknown", GOOD, |b| b.surface("t"));
    assert_eq!(e.codes(), ["E0901"]);
    assert!(e.text().contains("no surface `t` in"), "{e}");
    assert!(e.text().contains("the files define: s"), "{e}");
}

#[test]
fn a_texture_that_cannot_be_read_is_an_error_at_its_place() {
    let src = "surface s(texture t = \"missing.png\") {\n    return emission(sample(t, uv));\n}\n";
    let e = error_of("texture", src, |b| b);
    assert_eq!(e.codes(), ["E0501"], "{e}");
    assert!(e.text().contains("cannot load texture"), "{e}");
    assert!(e.text().contains("s.shade:1:"), "{e}");
    let dir = scratch("texture_bad");
    std::fs::write(dir.join("bad.png"), b"not a png").expect("write");
    std::fs::write(dir.join("s.shade"), src.replace("missing.png", "bad.png")).expect("write");
    let e = Build::new().root(&dir).file(dir.join("s.shade")).out_dir(&dir).compile().expect_err("error");
    assert_eq!(e.codes(), ["E0501"], "{e}");
    assert!(e.text().contains("s.shade:1:"), "{e}");
}

#[test]
fn a_binding_the_app_reserves_is_an_error_at_the_parameter() {
    let e = error_of("reserved", GOOD, |b| b.reserve(1, 0, "its camera"));
    assert_eq!(e.codes(), ["E0904"]);
    assert!(
        e.text().starts_with(
            "error[E0904]: `params_s` would be @group(1) @binding(0), which the app reserves for its camera"
        ),
        "{e}"
    );
    assert!(e.text().contains("s.shade:1:17"), "{e}");
    // Moved out of the way, it builds.
    let dir = scratch("reserved_ok");
    std::fs::write(dir.join("s.shade"), GOOD).expect("write");
    Build::new()
        .root(&dir)
        .file(dir.join("s.shade"))
        .out_dir(&dir)
        .reserve(1, 0, "x")
        .first_surface_binding(1)
        .compile()
        .expect("builds");
}

#[test]
fn bad_options_and_values_are_errors() {
    let e = error_of("prefix", GOOD, |b| b.prefix("9x"));
    assert_eq!(e.codes(), ["E0903"]);
    assert!(e.text().contains("name prefix `9x` is not a WGSL identifier"), "{e}");
    let e = error_of("collide", "surface s(float k = 1.0) { return phong(kd: color(k)); }\n", |b| b.scene_group(1));
    assert_eq!(e.codes(), ["E0903"]);
    assert!(e.text().contains("would both be @group(1) @binding(0)"), "{e}");
    let e = error_of("set", GOOD, |b| b.set("k", "red"));
    assert_eq!(e.codes(), ["E0902"]);
    assert!(e.text().contains("cannot set `k` to `red`"), "{e}");
    assert!(e.text().contains("s.shade:1:"), "{e}");
    let e = error_of("set_unknown", GOOD, |b| b.set("q", "1"));
    assert!(e.text().contains("no parameter `q`"), "{e}");
    let e = error_of("no_out_dir", GOOD, |b| b.name("a/b"));
    assert!(e.text().contains("not a file name"), "{e}");
    let packed = shade_build::Layout { params: shade_wgsl::ParamBlocks::Packed, ..Default::default() };
    let e = error_of("packed", GOOD, |b| b.layout(packed));
    assert_eq!(e.codes(), ["E0903"]);
    assert!(e.text().contains("one uniform block per surface"), "{e}");
}

#[test]
fn specialization_removes_the_parameter_from_the_struct() {
    let dir = scratch("special");
    let ex = examples();
    let g = Build::new()
        .root(&ex)
        .file(ex.join("shaders/marble.shade"))
        .set("scale", "4")
        .out_dir(&dir)
        .compile()
        .unwrap_or_else(|e| panic!("{e}"));
    let rust = std::fs::read_to_string(&g.rust).expect("rust");
    assert!(!rust.contains("pub scale: f32"), "{rust}");
    assert!(rust.contains("pub gain: f32"));
    let marble = g.info.surface("marble").expect("marble");
    assert!(marble.params.iter().all(|p| p.name != "scale"));
}

#[test]
fn a_uniform_permutation_table_is_in_the_scene_group_with_its_bytes() {
    let out = scratch("perm");
    std::fs::write(out.join("n.shade"), "surface n(float s = 2.0) { return emission(color(noise(P * s))); }\n")
        .expect("write");
    let layout = shade_wgsl::Layout { perm_table: shade_wgsl::PermTable::Uniform, ..Default::default() };
    let b = Build::new().root(&out).file(out.join("n.shade")).layout(layout).out_dir(&out);
    #[cfg(feature = "wgpu")]
    let b = b.wgpu(true);
    let g = b.compile().unwrap_or_else(|e| panic!("{e}"));
    let rust = std::fs::read_to_string(&g.rust).expect("rust");
    assert!(rust.contains("pub const PERM_TABLE_BINDING: u32 = 3;"), "{rust}");
    let bytes: Vec<String> = shade_wgsl::perm_table_bytes().iter().map(|b| b.to_string()).collect();
    assert!(rust.contains(&format!("pub const PERM_TABLE_BYTES: [u8; 1024] = [{}];", bytes.join(", "))), "{rust}");
    #[cfg(feature = "wgpu")]
    assert!(rust.contains("pub perm_table: &'a ::wgpu::Buffer,"), "{rust}");
    let wgsl = std::fs::read_to_string(&g.code).expect("wgsl");
    assert!(wgsl.contains("var<uniform> sh_perm_table: array<vec4<u32>, 64>"), "{wgsl}");
    assert!(!wgsl.contains("SH_PERM"), "{wgsl}");
}
