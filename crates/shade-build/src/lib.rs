//! Compiling `.shade` surfaces from a build script.
//!
//! [`Build`] lists the files and options; [`Build::run`] (for `build.rs`)
//! or [`Build::compile`] (returns errors as values) checks the files,
//! specializes and compiles the chosen surfaces with shade-wgsl, and writes
//! two files into `OUT_DIR` (each through a temporary file and a rename, so
//! a failing build leaves no half-written file):
//!
//! - `<name>.wgsl` (or `.spv`, `.glsl`, `.metal`, `.hlsl`): the module;
//! - `<name>.rs`: a Rust module generated from [`shade_info::describe`]
//!   (the compiler's own layout, never computed again here), which the app
//!   includes with `include!(concat!(env!("OUT_DIR"), "/<name>.rs"))`.
//!
//! The generated module holds, per surface, a `#[repr(C)]` `Params` struct
//! (bytemuck `Pod` and `Zeroable`; vectors are `[f32; N]`, `bool` is `u32`,
//! padding is explicit) with compile-time assertions of every field's
//! offset and of the size, `Default` from the `.shade` defaults, the
//! parameters' docs and metadata as constants, and the group and binding
//! of each resource; module-wide, the `Scene`, `Light` and `ShadeInput`
//! structs, the group constants and the code itself. With the `wgpu`
//! feature and [`Build::wgpu`], it also has functions that make the bind
//! group layouts and bind groups from the app's buffers and texture views.
//!
//! ```no_run
//! // build.rs
//! fn main() {
//!     shade_build::Build::new()
//!         .file("shaders/marble.shade")
//!         .entry(shade_build::Entry::Fragment)
//!         .surface_group(2)
//!         .run();
//! }
//! ```
//!
//! Errors are [`Error`] values whose `Display` (and `Debug`, so that
//! `fn main() -> Result<(), Error>` prints it readably) is the compiler's
//! rustc-style text, with the file, line and column.

mod generate;

use std::path::{Path, PathBuf};

use shade_check::{Sandbox, SandboxLoader};
use shade_diag::{Code, Diagnostic, SourceMap, Span};
use shade_ir::{Constant, Program};
pub use shade_wgsl::{Entry, Footprint, Layout, Target};

/// A surface name that no listed file defines (or defined twice).
pub const UNKNOWN_SURFACE: Code = Code("E0901");
/// A specialization value that names no parameter or does not parse.
pub const BAD_VALUE: Code = Code("E0902");
/// Options the compiler refuses (a bad prefix or import path, two resources
/// on one binding).
pub const BAD_OPTIONS: Code = Code("E0903");
/// A binding of the module that the app reserved for itself.
pub const RESERVED_BINDING: Code = Code("E0904");

/// What to compile, and how the generated module looks.
#[derive(Clone, Debug)]
pub struct Build {
    files: Vec<PathBuf>,
    root: Option<PathBuf>,
    surfaces: Option<Vec<String>>,
    target: Target,
    entry: Entry,
    footprint: Footprint,
    filter: shade_ir::Filter,
    layout: Layout,
    import_path: Option<String>,
    sets: Vec<(Option<String>, String, String)>,
    reserved: Vec<(u32, u32, String)>,
    out_dir: Option<PathBuf>,
    name: String,
    wgpu: bool,
}

impl Default for Build {
    fn default() -> Build {
        Build::new()
    }
}

/// Why nothing was generated: the rendered text of the diagnostics (or of
/// an I/O problem), with the file, line and column where there is one.
#[derive(Clone, PartialEq, Eq)]
pub struct Error {
    text: String,
    codes: Vec<String>,
}

impl Error {
    fn message(text: impl Into<String>) -> Error {
        Error { text: text.into(), codes: Vec::new() }
    }
    fn diagnostics(diags: &[Diagnostic], sources: &SourceMap) -> Error {
        Error {
            text: shade_diag::render(diags, sources, false),
            codes: diags.iter().filter(|d| d.is_error()).map(|d| d.code.0.to_string()).collect(),
        }
    }
    /// The rendered text (what `Display` shows).
    pub fn text(&self) -> &str {
        &self.text
    }
    /// The codes of the errors (`E0402`, ...), in order; empty for an I/O
    /// problem.
    pub fn codes(&self) -> &[String] {
        &self.codes
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.text.trim_end())
    }
}

/// The same text as `Display`: a build script's `main` that returns
/// `Result<(), Error>` prints this.
impl std::fmt::Debug for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "\n{}", self.text.trim_end())
    }
}

impl std::error::Error for Error {}

/// What [`Build::compile`] wrote and read.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The generated Rust module.
    pub rust: PathBuf,
    /// The compiled module (WGSL text, or SPIR-V bytes).
    pub code: PathBuf,
    /// Every file read: the `.shade` files, their imports and their
    /// textures (what `cargo:rerun-if-changed` lists).
    pub read: Vec<PathBuf>,
    /// Warnings, rendered (empty when there are none).
    pub warnings: String,
    /// The description the Rust module was generated from.
    pub info: shade_info::Info,
}

impl Build {
    /// No files yet; fragment-less WGSL (`Entry::None`), the default
    /// layout, output `shade.rs` and `shade.wgsl` in `OUT_DIR`.
    pub fn new() -> Build {
        Build {
            files: Vec::new(),
            root: None,
            surfaces: None,
            target: Target::Wgsl,
            entry: Entry::None,
            footprint: Footprint::Derivatives,
            filter: shade_ir::Filter::Footprint,
            layout: Layout::default(),
            import_path: None,
            sets: Vec::new(),
            reserved: Vec::new(),
            out_dir: None,
            name: "shade".into(),
            wgpu: false,
        }
    }
    /// Adds a `.shade` file (relative to the current directory, which for a
    /// build script is the package's root).
    pub fn file(mut self, path: impl AsRef<Path>) -> Build {
        self.files.push(path.as_ref().to_path_buf());
        self
    }
    /// The asset root: imports and textures must stay inside it (default:
    /// `CARGO_MANIFEST_DIR`, else the current directory).
    pub fn root(mut self, dir: impl AsRef<Path>) -> Build {
        self.root = Some(dir.as_ref().to_path_buf());
        self
    }
    /// Compiles only this surface (call again for more; default: every
    /// surface of the files).
    pub fn surface(mut self, name: &str) -> Build {
        self.surfaces.get_or_insert_with(Vec::new).push(name.to_string());
        self
    }
    pub fn target(mut self, target: Target) -> Build {
        self.target = target;
        self
    }
    pub fn entry(mut self, entry: Entry) -> Build {
        self.entry = entry;
        self
    }
    /// Where the fragment entry points take the pixel footprint from
    /// (default: the quad's derivatives; `Footprint::Zero` point samples).
    pub fn footprint(mut self, footprint: Footprint) -> Build {
        self.footprint = footprint;
        self
    }
    /// How the surfaces filter over the footprint (default
    /// `Filter::Footprint`; `Filter::Bandlimit` emits the band-limited
    /// surfaces, docs/language.md section 9.10).
    pub fn filter(mut self, filter: shade_ir::Filter) -> Build {
        self.filter = filter;
        self
    }
    /// The whole layout at once (groups, first binding, prefix).
    pub fn layout(mut self, layout: Layout) -> Build {
        self.layout = layout;
        self
    }
    /// The group of the scene resources (`sh_scene`, `sh_lights`, `sh_projectors`,
    /// `sh_perm_table`).
    pub fn scene_group(mut self, group: u32) -> Build {
        self.layout.scene_group = group;
        self
    }
    /// The group of the surfaces' uniform blocks and textures (Bevy's
    /// material group, for instance).
    pub fn surface_group(mut self, group: u32) -> Build {
        self.layout.surface_group = group;
        self
    }
    /// The group of the compute entries' inputs and outputs.
    pub fn entry_group(mut self, group: u32) -> Build {
        self.layout.entry_group = group;
        self
    }
    /// The first binding of the surface group.
    pub fn first_surface_binding(mut self, binding: u32) -> Build {
        self.layout.first_surface_binding = binding;
        self
    }
    /// Put before every module-scope WGSL name.
    pub fn prefix(mut self, prefix: &str) -> Build {
        self.layout.prefix = prefix.to_string();
        self
    }
    /// Emit a naga_oil composable module under this `#define_import_path`.
    pub fn import_path(mut self, path: &str) -> Build {
        self.import_path = Some(path.to_string());
        self
    }
    /// Fixes a parameter (of every compiled surface that has it) to a
    /// value, written as `shadec compile --set` takes it (`4`, `true`,
    /// `0.9,0.9,0.85`); it is folded into the code and leaves `Params`.
    pub fn set(mut self, name: &str, value: &str) -> Build {
        self.sets.push((None, name.to_string(), value.to_string()));
        self
    }
    /// As [`Build::set`], for one surface only.
    pub fn set_for(mut self, surface: &str, name: &str, value: &str) -> Build {
        self.sets.push((Some(surface.to_string()), name.to_string(), value.to_string()));
        self
    }
    /// A binding the app uses itself: a module resource there is an error.
    pub fn reserve(mut self, group: u32, binding: u32, what: &str) -> Build {
        self.reserved.push((group, binding, what.to_string()));
        self
    }
    /// Where to write (default: `OUT_DIR`).
    pub fn out_dir(mut self, dir: impl AsRef<Path>) -> Build {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }
    /// The base name of the generated files (default `shade`).
    pub fn name(mut self, name: &str) -> Build {
        self.name = name.to_string();
        self
    }
    /// Generate the wgpu helpers (bind group layouts, bind groups); the
    /// crate that includes the module must depend on wgpu 30.
    #[cfg(feature = "wgpu")]
    pub fn wgpu(mut self, on: bool) -> Build {
        self.wgpu = on;
        self
    }

    /// For `build.rs`: compiles, prints `cargo:rerun-if-changed` for every
    /// file read and `cargo:warning` for each warning, and on an error
    /// prints it and exits with status 1 (cargo shows it as the build
    /// script's error).
    pub fn run(&self) -> Generated {
        let read = self.inputs();
        for f in &read {
            println!("cargo:rerun-if-changed={}", f.display());
        }
        match self.compile() {
            Ok(g) => {
                for f in g.read.iter().filter(|f| !read.contains(f)) {
                    println!("cargo:rerun-if-changed={}", f.display());
                }
                for line in g.warnings.lines().filter(|l| l.starts_with("warning")) {
                    println!("cargo:warning={line}");
                }
                g
            }
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        }
    }

    /// The listed files, as given (read even when they fail to check).
    fn inputs(&self) -> Vec<PathBuf> {
        self.files.clone()
    }

    fn sandbox(&self) -> Sandbox {
        match (&self.root, std::env::var_os("CARGO_MANIFEST_DIR")) {
            (Some(root), _) => Sandbox::new(root),
            (None, Some(dir)) => Sandbox::new(Path::new(&dir)),
            (None, None) => Sandbox::new(Path::new(".")),
        }
    }

    /// Checks, compiles and generates; writes nothing on an error.
    ///
    /// ```
    /// let dir = std::env::temp_dir().join(format!("shade-build-doc-{}", std::process::id()));
    /// std::fs::create_dir_all(&dir).unwrap();
    /// let file = dir.join("glow.shade");
    /// std::fs::write(&file, "surface glow(color tint = color(1, 0.5, 0.2)) { return emission(tint); }").unwrap();
    /// let generated = shade_build::Build::new().root(&dir).file(&file).out_dir(&dir).compile().unwrap();
    /// let rust = std::fs::read_to_string(&generated.rust).unwrap();
    /// assert!(rust.contains("pub struct Params"));
    /// assert!(std::fs::read_to_string(&generated.code).unwrap().contains("fn shade_glow("));
    /// assert_eq!(generated.read, vec![file.clone()]);
    ///
    /// // An error is a value with the file, line and column; nothing is written.
    /// std::fs::write(&file, "surface glow() { return emission(tint); }").unwrap();
    /// let error = shade_build::Build::new().root(&dir).file(&file).out_dir(&dir).name("bad").compile().unwrap_err();
    /// assert!(error.text().contains("glow.shade:1:"), "{error}");
    /// assert!(!dir.join("bad.rs").exists());
    /// # std::fs::remove_dir_all(&dir).unwrap();
    /// ```
    pub fn compile(&self) -> Result<Generated, Error> {
        let out_dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => std::env::var_os("OUT_DIR").map(PathBuf::from).ok_or_else(|| {
                Error::message("error: OUT_DIR is not set: call this from a build script, or set out_dir")
            })?,
        };
        if self.files.is_empty() {
            return Err(Error::message("error: no .shade file given: add one with `file`"));
        }
        if self.name.is_empty() || self.name.contains(['/', '\\']) {
            return Err(Error::message(format!("error: `{}` is not a file name for the generated files", self.name)));
        }
        let sandbox = self.sandbox();
        let mut roots = Vec::new();
        for f in &self.files {
            let text = shade_check::sandbox::read_source(f)
                .map_err(|e| Error::message(format!("error: cannot read `{}`: {e}", f.display())))?;
            roots.push((f.display().to_string(), f.clone(), text));
        }
        let mut checked = shade_check::check_sources(roots, &mut SandboxLoader { sandbox: &sandbox });
        shade_check::sandbox::confine_textures(&mut checked, &sandbox);
        let mut read: Vec<PathBuf> = checked.sources.paths().collect();
        if checked.has_errors() {
            return Err(Error::diagnostics(&checked.diagnostics, &checked.sources));
        }
        let warnings = shade_diag::render(&checked.diagnostics, &checked.sources, false);
        let sources = &checked.sources;
        let program = &checked.program;
        let fail = |d: Diagnostic| Error::diagnostics(&[d], sources);

        // Surfaces: each name once across the files, each asked-for one present.
        for (k, t) in program.surfaces.iter().enumerate() {
            if let Some(first) = program.surfaces[..k].iter().find(|s| s.name == t.name) {
                return Err(fail(
                    Diagnostic::error(UNKNOWN_SURFACE, format!("surface `{}` is defined twice", t.name))
                        .with_primary(t.span, "defined again here")
                        .with_secondary(first.span, "first defined here")
                        .with_help("the generated module has one item per surface name: rename one"),
                ));
            }
        }
        let available: Vec<&str> = program.surfaces.iter().map(|s| s.name.as_str()).collect();
        let selected: Vec<String> = match &self.surfaces {
            Some(names) => names.clone(),
            None => available.iter().map(|s| s.to_string()).collect(),
        };
        let files = self.files.iter().map(|f| format!("`{}`", f.display())).collect::<Vec<_>>().join(", ");
        if selected.is_empty() {
            return Err(Error::message(format!("error: {files} define no surface that can be shaded on its own")));
        }
        for name in &selected {
            if program.surface(name).is_none() {
                let mut d = Diagnostic::error(UNKNOWN_SURFACE, format!("no surface `{name}` in {files}"))
                    .with_note(format!("the files define: {}", available.join(", ")));
                if let Some(s) = shade_diag::suggest::did_you_mean(name, available.iter().copied()) {
                    d = d.with_help(format!("did you mean `{s}`?"));
                }
                return Err(fail(d));
            }
        }

        // Textures: each file a selected surface samples must load.
        let mut cache = shade_eval::textures::TextureCache::new();
        for name in &selected {
            let Some(tree) = program.surface(name) else { continue };
            let paths = shade_eval::textures::default_paths(tree);
            read.extend(paths.iter().flatten().cloned());
            if let Err(errors) = cache.load_for(tree, &paths) {
                let diags: Vec<Diagnostic> = errors.iter().map(|e| e.to_diagnostic()).collect();
                return Err(Error::diagnostics(&diags, sources));
            }
        }
        read.sort();
        read.dedup();

        // Specialization.
        let mut special = Program { surfaces: Vec::new() };
        for name in &selected {
            let Some(tree) = program.surface(name) else { continue };
            let mut fixed: Vec<Option<Constant>> = vec![None; tree.params.len()];
            for (only, pname, value) in &self.sets {
                if only.as_ref().is_some_and(|o| o != name) {
                    continue;
                }
                if let Some(i) = tree.params.iter().position(|p| &p.name == pname) {
                    let p = &tree.params[i];
                    fixed[i] = Some(shade_opt::parse_param(value, p).map_err(|m| {
                        fail(
                            Diagnostic::error(BAD_VALUE, format!("cannot set `{pname}` to `{value}`"))
                                .with_primary(p.span, format!("`{pname}` is a {}: {m}", p.ty)),
                        )
                    })?);
                }
            }
            if fixed.iter().all(Option::is_none) {
                special.surfaces.push(tree.clone());
                continue;
            }
            let spec = shade_opt::Specialization { fixed, max_octaves: None };
            match shade_opt::specialize(tree, &spec) {
                Ok((t, _)) => special.surfaces.push(t),
                Err(diags) => return Err(Error::diagnostics(&diags, sources)),
            }
        }
        for (only, pname, _) in &self.sets {
            let known = selected
                .iter()
                .filter(|s| only.as_ref().is_none_or(|o| o == *s))
                .any(|s| program.surface(s).is_some_and(|t| t.params.iter().any(|p| &p.name == pname)));
            if !known {
                let scope = only.as_ref().map_or("the compiled surfaces".to_string(), |o| format!("surface `{o}`"));
                return Err(fail(Diagnostic::error(BAD_VALUE, format!("no parameter `{pname}` in {scope}"))));
            }
        }

        // Compile.
        if self.layout.params != shade_wgsl::ParamBlocks::PerSurface {
            return Err(fail(Diagnostic::error(
                BAD_OPTIONS,
                "the generated helpers bind one uniform block per surface: use `ParamBlocks::PerSurface`",
            )));
        }
        let options = shade_wgsl::Options {
            surfaces: Some(selected.clone()),
            target: self.target,
            entry: self.entry,
            layout: self.layout.clone(),
            import_path: self.import_path.clone(),
            footprint: self.footprint,
            filter: self.filter,
        };
        let output = shade_wgsl::compile(&special, &options).map_err(|e| match e {
            shade_wgsl::Error::Internal { .. } => Error::message(format!("error[E9001]: {e}")),
            other => fail(Diagnostic::error(BAD_OPTIONS, other.to_string())),
        })?;
        for b in &output.bindings {
            if let Some((_, _, what)) = self.reserved.iter().find(|r| (r.0, r.1) == (b.group, b.binding)) {
                let (span, label) = resource_span(&special, &b.resource);
                let mut d = Diagnostic::error(
                    RESERVED_BINDING,
                    format!(
                        "`{}` would be @group({}) @binding({}), which the app reserves for {what}",
                        b.name, b.group, b.binding
                    ),
                )
                .with_help("move the module with surface_group, scene_group or first_surface_binding");
                if let Some(span) = span {
                    d = d.with_primary(span, label);
                }
                return Err(fail(d));
            }
        }
        let info = shade_info::describe(&special, &output, sources)
            .map_err(|e| Error::message(format!("error[E9001]: internal compiler error: {e}")))?;
        let structs = shade_wgsl::host_structs().map_err(|e| Error::message(format!("error[E9001]: {e}")))?;
        let options = generate::Options {
            entry: self.entry,
            layout: &self.layout,
            wgpu: self.wgpu,
            code: &output.code,
            files: &self.files,
            program: &special,
        };
        let rust = generate::module(&info, &structs, &options)?;

        // Write both files, each through a temporary file.
        let ext = match self.target {
            Target::Wgsl => "wgsl",
            Target::SpirV => "spv",
            Target::Glsl => "glsl",
            Target::Msl => "metal",
            Target::Hlsl => "hlsl",
        };
        let code_path = out_dir.join(format!("{}.{ext}", self.name));
        let rust_path = out_dir.join(format!("{}.rs", self.name));
        write_atomically(&code_path, output.code.as_bytes())?;
        write_atomically(&rust_path, rust.as_bytes())?;
        Ok(Generated { rust: rust_path, code: code_path, read, warnings, info })
    }
}

/// Where a resource is declared in the `.shade` source.
fn resource_span(program: &Program, resource: &shade_wgsl::Resource) -> (Option<Span>, String) {
    use shade_wgsl::Resource;
    match resource {
        Resource::Texture { surface, slot, .. } => (
            program.surface(surface).and_then(|t| t.textures.get(*slot)).map(|t| t.span),
            "this texture is bound there".into(),
        ),
        Resource::Params { surface, .. } => (
            program.surface(surface).and_then(|t| t.params.first()).map(|p| p.span),
            "the uniform block of these parameters is bound there".into(),
        ),
        _ => (program.surfaces.first().map(|t| t.span), "this surface reads the scene resources".into()),
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and
/// a rename (`shade_write`), so a failure leaves the previous file (or none)
/// in place.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    shade_write::write_atomically(path, bytes, &[]).map_err(|e| Error::message(format!("error: {e}")))
}
