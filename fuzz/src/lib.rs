//! One entry function per fuzz target, shared by the cargo-fuzz targets
//! (`fuzz/fuzz_targets/`) and the seed replay test
//! (`crates/shade-render/tests/fuzz_seeds.rs`),
//! which includes this file as a module. Each function takes arbitrary
//! bytes, drives the public API the command-line tool uses, and panics only
//! when an invariant fails. See docs/reliability.md.

use std::path::{Path, PathBuf};

use shade_check::{Checked, Loader};
use shade_diag::SourceMap;

/// The files a `check` or `wgsl` input holds, separated by NUL bytes: the
/// root first, then the files the root may import by these names.
const FILES: [&str; 4] = ["main.shade", "a.shade", "b.shade", "c.shade"];

/// Serves the files of one input from memory, by file name.
struct MapLoader {
    files: Vec<(&'static str, String)>,
}

impl Loader for MapLoader {
    fn read(&mut self, path: &Path) -> Result<String, String> {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        self.files.iter().find(|(n, _)| *n == name).map(|(_, t)| t.clone()).ok_or_else(|| "no such file".to_string())
    }
}

fn check_files(data: &[u8]) -> Option<Checked> {
    let text = std::str::from_utf8(data).ok()?;
    let mut parts = text.split('\0');
    let root = parts.next().unwrap_or("").to_string();
    let files = FILES[1..].iter().copied().zip(parts.map(str::to_string)).collect();
    let mut loader = MapLoader { files };
    Some(shade_check::check_source(FILES[0], Path::new(FILES[0]), root, &mut loader))
}

/// Every diagnostic's primary span lies inside its file, on character
/// boundaries.
fn assert_spans(diagnostics: &[shade_diag::Diagnostic], sources: &SourceMap) {
    for d in diagnostics {
        if let Some(span) = d.primary_span() {
            let text = sources.text(span.file);
            let r = span.range();
            assert!(r.start <= r.end && r.end <= text.len(), "span {r:?} outside its file of {} bytes", text.len());
            assert!(text.is_char_boundary(r.start) && text.is_char_boundary(r.end), "span {r:?} splits a character");
        }
    }
}

/// Every diagnostic renders, serialises, and points inside its file.
fn assert_diagnostics(diagnostics: &[shade_diag::Diagnostic], sources: &SourceMap) {
    assert_spans(diagnostics, sources);
    let _ = shade_diag::render(diagnostics, sources, false);
    for d in diagnostics {
        let json = shade_diag::to_json(d, sources);
        assert!(json["code"].is_string(), "diagnostic without a code: {json}");
    }
}

/// Lexes and parses one file: tokens in order and in range, diagnostics
/// inside the file.
pub fn lex_parse(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let mut sources = SourceMap::new();
    let file = sources.add("input.shade", "input.shade", text);
    let (tokens, _) = shade_syntax::lexer::tokenize(file, text);
    let mut last = 0;
    for (start, _, end) in &tokens {
        assert!(last <= *start && start <= end && *end <= text.len(), "token {start}..{end} out of order or range");
        assert!(
            text.is_char_boundary(*start) && text.is_char_boundary(*end),
            "token {start}..{end} splits a character"
        );
        last = *end;
    }
    let (_, diagnostics) = shade_syntax::parse(file, text);
    // Rendering is the `check` target's business (it costs more than parsing).
    assert_spans(&diagnostics, &sources);
}

/// Checks a root file and the files it imports.
pub fn check(data: &[u8]) {
    let Some(checked) = check_files(data) else { return };
    assert_diagnostics(&checked.diagnostics, &checked.sources);
    if checked.has_errors() {
        return;
    }
    for tree in &checked.program.surfaces {
        if let Err(e) = shade_ir::verify(tree) {
            panic!("tree of surface `{}` of a clean program fails verify: {e}", tree.name);
        }
    }
}

/// Checks, lowers to WGSL with compute entry points, and validates twice:
/// naga validates the module inside `compile`, then the written text is
/// parsed back and validated. Any failure on a program that checked clean
/// is a bug.
pub fn wgsl(data: &[u8]) {
    let Some(checked) = check_files(data) else { return };
    if checked.has_errors() || checked.program.surfaces.is_empty() {
        return;
    }
    let options = shade_wgsl::Options { entry: shade_wgsl::Entry::Compute, ..Default::default() };
    let out = shade_wgsl::compile(&checked.program, &options).unwrap_or_else(|e| panic!("{e}"));
    let text = out.code.text().expect("WGSL is text");
    let module = naga::front::wgsl::parse_str(text)
        .unwrap_or_else(|e| panic!("emitted WGSL does not parse:\n{}", e.emit_to_string(text)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("emitted WGSL does not validate:\n{}", e.emit_to_string(text)));
}

/// Loads a scene file as if it were `examples/scenes/fuzz.toml`, with the
/// sandbox root at `examples` (so the example shaders, meshes and textures
/// are reachable and nothing outside is).
pub fn scene(data: &[u8], examples: &Path) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = examples.join("scenes").join("fuzz.toml");
    load_and_probe(&path, text, Some(examples));
}

fn load_and_probe(path: &Path, text: &str, root: Option<&Path>) {
    match shade_render::load_scene(path, text, root) {
        Ok(scene) => {
            let cam = scene.camera;
            assert!((1..=16384).contains(&cam.width) && (1..=16384).contains(&cam.height));
            let ray = shade_render::geometry::Ray { o: cam.position, d: cam.forward };
            let _ = shade_render::render::nearest(&scene, &ray, f64::INFINITY);
        }
        Err(e) => {
            assert!(
                !e.groups.is_empty() && e.groups.iter().any(|(d, _)| !d.is_empty()),
                "a load error without diagnostics"
            );
            for (diagnostics, sources) in &e.groups {
                assert_diagnostics(diagnostics, sources);
            }
            let _ = e.render(false);
        }
    }
}

/// A directory of this thread's own, for the files the loaders read.
fn scratch() -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    thread_local! {
        static DIR: PathBuf = {
            let k = NEXT.fetch_add(1, Ordering::Relaxed);
            let dir = std::env::temp_dir().join(format!("shadec-fuzz-{}-{k}", std::process::id()));
            std::fs::create_dir_all(&dir).expect("scratch directory");
            dir
        };
    }
    DIR.with(PathBuf::clone)
}

/// Removes this thread's scratch directory.
pub fn remove_scratch() {
    let _ = std::fs::remove_dir_all(scratch());
}

const MESH_SCENE: &str = r#"
[camera]
position = [0.0, 0.5, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 40
resolution = [8, 8]

[[object]]
shape = "mesh"
file = "mesh.obj"
shader = "plain.shade"
"#;

/// Loads the bytes as the OBJ mesh of a one-object scene, as
/// `shadec render` does.
pub fn obj(data: &[u8]) {
    let dir = scratch();
    let shader = dir.join("plain.shade");
    if !shader.exists() {
        std::fs::write(&shader, "surface plain() { return phong(kd: color(0.5)); }\n").expect("write shader");
    }
    std::fs::write(dir.join("mesh.obj"), data).expect("write mesh");
    load_and_probe(&dir.join("scene.toml"), MESH_SCENE, None);
}

/// Decodes the bytes as a texture file (PNG, JPEG or Radiance HDR, by
/// content) and samples it.
pub fn image(data: &[u8]) {
    use shade_eval::kernels::texture::{ColorSpace, Texture, Wrap};
    let path = scratch().join("texture");
    std::fs::write(&path, data).expect("write texture");
    let space = if data.len().is_multiple_of(2) { ColorSpace::Srgb } else { ColorSpace::Linear };
    let Ok(t) = Texture::load(&path, space) else { return };
    assert!(t.width() >= 1 && t.height() >= 1 && t.level_count() >= 1);
    let last = t.level(t.level_count() - 1);
    assert!(last.width == 1 && last.height == 1, "the mip chain ends at {} x {}", last.width, last.height);
    for (s, tc) in [(0.0f32, 0.0f32), (0.5, 0.5), (0.999, 0.001), (-3.25, 7.5)] {
        let _ = t.sample(s, tc, 0.01, 0.01, Wrap::Repeat);
        let _ = t.sample(s, tc, 1.0, 0.3, Wrap::Mirror);
        let _ = t.sample(s, tc, 0.0, 0.0, Wrap::Clamp);
    }
}

/// The input lines of `shadec eval`: the first line names the columns,
/// comma-separated as `--columns` takes them; each further line is a point.
pub fn eval_line(data: &[u8]) {
    use shade_eval::input::{Column, parse_line};
    let Ok(text) = std::str::from_utf8(data) else { return };
    let mut lines = text.lines();
    let Some(spec) = lines.next() else { return };
    let mut columns = Vec::new();
    for c in spec.split(',') {
        match Column::parse(c.trim()) {
            Some(c) => columns.push(c),
            None => return,
        }
    }
    let width: usize = columns.iter().map(|c| c.width()).sum();
    for line in lines {
        let single = parse_line::<f32>(line, &columns);
        let double = parse_line::<f64>(line, &columns);
        assert_eq!(
            single.as_ref().map(Option::is_some),
            double.as_ref().map(Option::is_some),
            "f32 and f64 disagree on {line:?}"
        );
        if let Ok(Some(_)) = double {
            let words = shade_eval::input::data_of(line).split_whitespace().count();
            assert_eq!(words, width, "accepted {line:?} for {width} numbers");
        }
    }
}
