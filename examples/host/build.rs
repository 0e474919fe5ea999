//! Compiles every example surface into one module with fragment entry
//! points (groups 0 and 1 as docs/wgsl-interface.md says; the app's camera
//! is group 2, binding 0, which the module must leave alone), twice: with
//! filtering (`shade.rs`) and point sampling (`shade_unfiltered.rs`).

fn main() {
    let mut files: Vec<std::path::PathBuf> = std::fs::read_dir("../shaders")
        .expect("examples/shaders")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "shade"))
        .collect();
    files.sort();
    let mut build =
        shade_build::Build::new().root("..").entry(shade_build::Entry::Fragment).reserve(2, 0, "the camera");
    for f in &files {
        build = build.file(f);
    }
    build.clone().wgpu(true).run();
    build.footprint(shade_build::Footprint::Zero).name("shade_unfiltered").run();
}
