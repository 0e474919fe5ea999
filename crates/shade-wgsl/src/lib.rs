//! The WGSL back end: shade trees to one validated `naga::Module`, written
//! as WGSL (or, through naga's other back ends, SPIR-V, GLSL, MSL, HLSL).
//!
//! # How a module is put together
//! 1. Each surface's tree is expanded ([`shade_ir::deriv::expand`]) and
//!    verified; the built-in calls it makes are mapped to items of the WGSL
//!    library in `src/builtins/*.wgsl` (see [`library`]).
//! 2. The closure of those items (only what the surfaces use) is parsed with
//!    naga's WGSL front end into the module.
//! 3. Each surface is then added as naga IR built directly: its uniform
//!    block type and variable, its texture variables, one function
//!    `shade_<surface>(input: ShadeInput) -> vec4<f32>` whose expressions are
//!    the tree's nodes in order, and the requested entry points.
//! 4. The module is validated; a failure is an internal compiler error.
//!
//! The interface (struct layouts, groups and bindings) is documented in
//! `docs/wgsl-interface.md`. This is the only crate that names naga.

pub mod library;

pub use library::perm_table_bytes;
mod lower;

use std::collections::BTreeSet;
use std::fmt;

use naga::valid::{Capabilities, ValidationFlags, Validator};
use shade_ir::{Program, ShadeTree};

pub use lower::{GROUP_ENTRY, GROUP_SCENE, GROUP_SURFACE};

/// What to write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Target {
    #[default]
    Wgsl,
    /// SPIR-V binary (little-endian words).
    SpirV,
    /// GLSL 4.50 core for the one entry point of the module.
    Glsl,
    /// Metal Shading Language.
    Msl,
    /// HLSL (shader model 5.1).
    Hlsl,
}

impl Target {
    pub const ALL: [Target; 5] = [Target::Wgsl, Target::SpirV, Target::Glsl, Target::Msl, Target::Hlsl];
    pub fn name(self) -> &'static str {
        match self {
            Target::Wgsl => "wgsl",
            Target::SpirV => "spirv",
            Target::Glsl => "glsl",
            Target::Msl => "msl",
            Target::Hlsl => "hlsl",
        }
    }
}

/// Which entry points to add besides the surface functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Entry {
    /// Only the functions `shade_<surface>`.
    #[default]
    None,
    /// `@compute @workgroup_size(64) fn cs_<surface>`: shades an array of
    /// `ShadeInput` into an array of `vec4<f32>`.
    Compute,
    /// `@fragment fn fs_<surface>(in: FragmentInput) -> @location(0) vec4<f32>`.
    Fragment,
}

impl Entry {
    /// The entry kinds that add an entry point.
    pub const POINTS: [Entry; 2] = [Entry::Compute, Entry::Fragment];

    pub fn name(self) -> &'static str {
        match self {
            Entry::None => "none",
            Entry::Compute => "compute",
            Entry::Fragment => "fragment",
        }
    }

    /// What the entry point's name puts before the surface's: `cs_`, `fs_`
    /// (empty for [`Entry::None`]).
    pub fn prefix(self) -> &'static str {
        match self {
            Entry::None => "",
            Entry::Compute => "cs_",
            Entry::Fragment => "fs_",
        }
    }

    /// The name the entry point of `surface` has in the written module
    /// (`cs_marble`, `fs_layer2_`), the one [`SurfaceStats::entry_point`]
    /// holds when it is compiled; `None` for [`Entry::None`].
    pub fn point_name(self, surface: &str) -> Option<String> {
        match self {
            Entry::None => None,
            _ => Some(written_name(&format!("{}{surface}", self.prefix()))),
        }
    }
}

/// Where the fragment entry points take the pixel footprint from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Footprint {
    /// The quad's derivatives of the interpolated position and uv (`dpdx`,
    /// `dpdy`): filtered patterns, octave clamping and mip-mapping.
    #[default]
    Derivatives,
    /// None: `dPdx`, `dPdy`, `duvdx` and `duvdy` are zero, every built-in
    /// point samples (what `shade_render::RenderOptions::filter = false`
    /// gives on the CPU). For reference comparisons and for seeing aliasing.
    Zero,
}

impl Footprint {
    pub fn name(self) -> &'static str {
        match self {
            Footprint::Derivatives => "derivatives",
            Footprint::Zero => "zero",
        }
    }
}

/// Options of [`compile`].
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Surfaces to compile, by name, in this order; `None` compiles every
    /// surface of the program in program order.
    pub surfaces: Option<Vec<String>>,
    pub target: Target,
    pub entry: Entry,
    /// Where the module's resources go and how its names start.
    pub layout: Layout,
    /// Write a [naga_oil] composable module: `#define_import_path` with this
    /// path (`a::b`) first, no entry points (needs [`Entry::None`] and
    /// [`Target::Wgsl`]). A shader that imports it calls `shade_<surface>`.
    ///
    /// [naga_oil]: https://crates.io/crates/naga_oil
    pub import_path: Option<String>,
    /// The fragment entry points' footprint ([`Entry::Fragment`] only;
    /// compute entries read it from `ShadeInput`, which the host fills).
    pub footprint: Footprint,
    /// How the surfaces filter over the footprint: `Bandlimit` emits the
    /// band-limited trees (`shade_ir::deriv::expand_filtered`); `Off` and
    /// `Footprint` the same module (a zero footprint is the host's).
    pub filter: shade_ir::Filter,
}

/// The groups, first binding and name prefix of a module, so that it can sit
/// in a host's own bind group layout (the default is docs/wgsl-interface.md's:
/// groups 0, 1 and 2, surface bindings from 0, no prefix).
///
/// ```
/// let layout = shade_wgsl::Layout { surface_group: 2, prefix: "my_".into(), ..Default::default() };
/// assert_eq!(layout.group_of(shade_wgsl::GROUP_SURFACE), 2);
/// assert_eq!(layout.group_of(shade_wgsl::GROUP_SCENE), 0);
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// The group of `sh_scene`, `sh_lights`, `sh_projectors` and `sh_perm_table`
    /// (bindings 0, 1, 2, 3).
    pub scene_group: u32,
    /// The group of the surfaces' uniform blocks and textures.
    pub surface_group: u32,
    /// The group of the compute entries' `sh_inputs` and `sh_outputs` (0, 1).
    pub entry_group: u32,
    /// The binding of the first surface resource; the others follow.
    pub first_surface_binding: u32,
    /// Put before every module-scope name (types, functions, variables,
    /// constants, entry points): `my_shade_marble`, `my_Params_marble`.
    /// Empty or a WGSL identifier.
    pub prefix: String,
    /// One uniform block per surface, or all of them in one.
    pub params: ParamBlocks,
    /// Where noise reads Perlin's permutation table.
    pub perm_table: PermTable,
}

/// Where the noise built-ins read Perlin's permutation table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PermTable {
    /// A `var<private>` array in the module: nothing to bind.
    #[default]
    Private,
    /// `var<uniform> sh_perm_table: array<vec4<u32>, 64>` at binding 3 of
    /// the scene group ([`Resource::PermTable`]), whose bytes are
    /// [`perm_table_bytes`]. The same values; much faster where invocations
    /// run as the SIMD lanes of a CPU (Mesa's llvmpipe), which reads a
    /// private array one lane at a time.
    Uniform,
}

/// Where the surfaces' parameters go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ParamBlocks {
    /// Each surface's own `var<uniform> params_<surface>: Params_<surface>`
    /// ([`Resource::Params`]), one binding each.
    #[default]
    PerSurface,
    /// One `var<uniform> sh_params: Params` at the first surface binding,
    /// a struct with one member per surface with parameters (its
    /// `Params_<surface>`, at a multiple of 16 bytes), described by
    /// [`Resource::ParamBlocks`]: a module with many surfaces then binds one
    /// uniform buffer, not one per surface (WebGPU's
    /// `maxUniformBuffersPerShaderStage` is 12 by default).
    Packed,
}

impl ParamBlocks {
    pub fn name(self) -> &'static str {
        match self {
            ParamBlocks::PerSurface => "per-surface",
            ParamBlocks::Packed => "packed",
        }
    }
}

impl Default for Layout {
    fn default() -> Layout {
        Layout {
            scene_group: GROUP_SCENE,
            surface_group: GROUP_SURFACE,
            entry_group: GROUP_ENTRY,
            first_surface_binding: 0,
            prefix: String::new(),
            params: ParamBlocks::PerSurface,
            perm_table: PermTable::Private,
        }
    }
}

impl Layout {
    /// The group that the default group `group` (a `GROUP_*`) becomes.
    pub fn group_of(&self, group: u32) -> u32 {
        match group {
            GROUP_SCENE => self.scene_group,
            GROUP_SURFACE => self.surface_group,
            GROUP_ENTRY => self.entry_group,
            other => other,
        }
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn check_options(options: &Options) -> Result<(), Error> {
    let prefix = &options.layout.prefix;
    if !prefix.is_empty() && !is_identifier(prefix) {
        return Err(Error::Unsupported(format!(
            "name prefix `{prefix}` is not a WGSL identifier (letters, digits and `_`, not starting with a digit)"
        )));
    }
    if prefix.starts_with("__") {
        return Err(Error::Unsupported(format!("name prefix `{prefix}`: WGSL reserves names that start with `__`")));
    }
    if let Some(path) = &options.import_path {
        if path.split("::").any(|seg| !is_identifier(seg)) {
            return Err(Error::Unsupported(format!(
                "import path `{path}` is not a list of identifiers separated by `::`"
            )));
        }
        if options.entry != Entry::None {
            return Err(Error::Unsupported(format!(
                "a composable module has no entry points: use entry `none`, not `{}`",
                options.entry.name()
            )));
        }
        if options.target != Target::Wgsl {
            return Err(Error::Unsupported(format!("a composable module is WGSL, not {}", options.target.name())));
        }
    }
    Ok(())
}

/// The compiled module.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Code {
    Text(String),
    Binary(Vec<u8>),
}

impl Code {
    pub fn as_bytes(&self) -> &[u8] {
        match self {
            Code::Text(t) => t.as_bytes(),
            Code::Binary(b) => b,
        }
    }
    pub fn text(&self) -> Option<&str> {
        match self {
            Code::Text(t) => Some(t),
            Code::Binary(_) => None,
        }
    }
}

/// What a binding holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Resource {
    /// `var<uniform> sh_scene: Scene` (ambient, light count, eye, time).
    Scene,
    /// `var<storage, read> sh_lights: array<Light>`.
    Lights,
    /// `var<uniform> sh_projectors: array<mat4x4<f32>, N>`, one matrix per
    /// name, in this order.
    Projectors(Vec<String>),
    /// A surface's uniform parameters (`Params_<surface>`), `size` bytes.
    Params { surface: String, size: u32 },
    /// `var<uniform> sh_perm_table: array<vec4<u32>, 64>`: Perlin's
    /// permutation, [`perm_table_bytes`] ([`PermTable::Uniform`]).
    PermTable,
    /// Every surface's parameters in one uniform block
    /// ([`ParamBlocks::Packed`]), `size` bytes: each surface's block at its
    /// offset.
    ParamBlocks { blocks: Vec<ParamBlock>, size: u32 },
    /// A texture slot of a surface. `linear` is false for a texture read by
    /// `sample` (colour: the host decodes sRGB files to linear on upload) and
    /// true for one read by `sample_normal` (data, uploaded as stored).
    Texture { surface: String, slot: usize, param: String, linear: bool },
    /// Compute entry input: `var<storage, read> sh_inputs: array<ShadeInput>`.
    Inputs,
    /// Compute entry output: `var<storage, read_write> sh_outputs: array<vec4<f32>>`.
    Outputs,
}

/// A surface's block inside [`Resource::ParamBlocks`]: its
/// `Params_<surface>` at byte `offset`, `size` bytes (its
/// [`ParamLayout`] offsets are from there).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParamBlock {
    pub surface: String,
    /// The member's name in the WGSL struct.
    pub member: String,
    pub offset: u32,
    pub size: u32,
}

/// One `@group(g) @binding(b)` of the module.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Binding {
    pub group: u32,
    pub binding: u32,
    /// The variable's name in the WGSL.
    pub name: String,
    pub resource: Resource,
}

/// One member of a surface's uniform block.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamLayout {
    pub name: String,
    /// WGSL type of the member (`bool` parameters are `u32`, 0 or 1).
    pub wgsl_type: &'static str,
    pub offset: u32,
    pub size: u32,
    /// The parameter's default (its components; `true` is 1).
    pub default: Vec<f64>,
}

/// Per-surface facts about the module.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceStats {
    pub name: String,
    /// The surface function's name in the WGSL (`shade_<surface>`; naga
    /// appends `_` to a name that ends in a digit).
    pub function: String,
    /// Its entry point, if one was asked for.
    pub entry_point: Option<String>,
    /// Nodes of the expanded tree.
    pub nodes: usize,
    /// Built-in library functions the surface needs (its closure).
    pub functions: usize,
    /// The bindings the surface reads.
    pub bindings: Vec<Binding>,
    /// The uniform block's members and size (0 when it has no parameters);
    /// with [`ParamBlocks::Packed`] the offsets are from the surface's
    /// [`ParamBlock::offset`].
    pub params: Vec<ParamLayout>,
    pub params_size: u32,
}

/// The result of [`compile`].
#[derive(Clone, Debug)]
pub struct Output {
    pub code: Code,
    pub surfaces: Vec<SurfaceStats>,
    /// Every binding of the module, by group and binding.
    pub bindings: Vec<Binding>,
}

/// Why nothing was compiled.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Error {
    /// `Options::surfaces` names a surface the program does not have.
    UnknownSurface { name: String, available: Vec<String> },
    /// The options do not fit the target (GLSL needs one entry point).
    Unsupported(String),
    /// A bug in the compiler: a tree that does not verify, a built-in form
    /// the back end does not know, or a module naga rejects.
    Internal { surface: Option<String>, message: String },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::UnknownSurface { name, available } => {
                write!(f, "no surface `{name}`")?;
                if available.is_empty() {
                    write!(f, " (the program defines no surface that can be shaded on its own)")
                } else {
                    write!(f, " (it has: {})", available.join(", "))
                }
            }
            Error::Unsupported(m) => f.write_str(m),
            Error::Internal { surface, message } => {
                write!(f, "internal compiler error")?;
                if let Some(s) = surface {
                    write!(f, " in surface `{s}`")?;
                }
                write!(f, ": {message}\nnote: this is a bug in shadec, not in your program; please report it")
            }
        }
    }
}

impl std::error::Error for Error {}

fn internal(surface: Option<&str>, message: impl Into<String>) -> Error {
    Error::Internal { surface: surface.map(str::to_string), message: message.into() }
}

/// The byte layout of one struct of the interface, as naga lays it out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StructLayout {
    /// The name in WGSL (without any [`Layout::prefix`]).
    pub name: String,
    pub size: u32,
    pub members: Vec<MemberLayout>,
}

/// One member of a [`StructLayout`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemberLayout {
    pub name: String,
    /// `f32`, `u32`, `i32`, `vec2<f32>`, `vec3<f32>`, `vec4<f32>`.
    pub wgsl_type: String,
    pub offset: u32,
    pub size: u32,
}

/// The structs a host writes into buffers: `Scene`, `Light` and
/// `ShadeInput` (docs/wgsl-interface.md), read from the library's own
/// WGSL as naga lays it out, so a host's copy can be checked against it.
///
/// ```
/// let structs = shade_wgsl::host_structs().unwrap();
/// let scene = structs.iter().find(|s| s.name == "Scene").unwrap();
/// assert_eq!(scene.size, 32);
/// assert_eq!(scene.members[1].name, "light_count");
/// assert_eq!(scene.members[1].offset, 12);
/// ```
pub fn host_structs() -> Result<Vec<StructLayout>, Error> {
    let keys: BTreeSet<library::Key> = ["shade_input", "lights"].into_iter().map(library::Key::plain).collect();
    let (text, _) = library::closure(&keys).map_err(|m| internal(None, m))?;
    let module = naga::front::wgsl::parse_str(&text)
        .map_err(|e| internal(None, format!("the built-in library does not parse: {}", e.emit_to_string(&text))))?;
    let mut out = Vec::new();
    for name in ["Scene", "Light", "ShadeInput"] {
        let (_, t) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .ok_or_else(|| internal(None, format!("the library defines no type `{name}`")))?;
        let naga::TypeInner::Struct { members, span } = &t.inner else {
            return Err(internal(None, format!("`{name}` is not a struct")));
        };
        let members = members
            .iter()
            .map(|m| {
                let (wgsl_type, size) = match &module.types[m.ty].inner {
                    naga::TypeInner::Scalar(s) => (scalar_name(*s), 4),
                    naga::TypeInner::Vector { size, scalar } => {
                        let n = *size as u32;
                        (format!("vec{n}<{}>", scalar_name(*scalar)), 4 * n)
                    }
                    other => return Err(internal(None, format!("`{name}` has a member of type {other:?}"))),
                };
                Ok(MemberLayout { name: m.name.clone().unwrap_or_default(), wgsl_type, offset: m.offset, size })
            })
            .collect::<Result<_, Error>>()?;
        out.push(StructLayout { name: name.to_string(), size: *span, members });
    }
    Ok(out)
}

fn scalar_name(s: naga::Scalar) -> String {
    match s.kind {
        naga::ScalarKind::Uint => "u32".into(),
        naga::ScalarKind::Sint => "i32".into(),
        naga::ScalarKind::Bool => "bool".into(),
        _ => "f32".into(),
    }
}

/// The name naga's WGSL writer gives an identifier `base` (it collapses
/// `__`, and appends `_` to a name that ends in a digit or is a WGSL keyword
/// or built-in), before any suffix that keeps names unique.
pub fn written_name(base: &str) -> String {
    let mut s = String::new();
    for c in base.chars() {
        if !(c == '_' && s.ends_with('_')) {
            s.push(c);
        }
    }
    while s.ends_with('_') {
        s.pop();
    }
    let keyword = naga::keywords::wgsl::RESERVED.contains(&s.as_str())
        || naga::keywords::wgsl::BUILTIN_IDENTIFIERS.contains(&s.as_str());
    if s.ends_with(|c: char| c.is_ascii_digit()) || keyword {
        s.push('_');
    }
    s
}

/// Compiles the chosen surfaces of `program` into one module.
pub fn compile(program: &Program, options: &Options) -> Result<Output, Error> {
    check_options(options)?;
    let trees = select(program, options)?;
    if options.target == Target::Glsl && trees.len() != 1 {
        return Err(Error::Unsupported(format!(
            "GLSL holds one entry point per shader: choose one surface (there are {})",
            trees.len()
        )));
    }
    let entry = match (options.target, options.entry) {
        (Target::Glsl, Entry::None) => Entry::Compute,
        (_, e) => e,
    };
    let expanded = expand_all(&trees, options.filter)?;
    let built = lower::build(&expanded, entry, options.footprint, &options.layout)?;
    let mut code = write(&built, options.target)?;
    if let (Some(path), Code::Text(text)) = (&options.import_path, &code) {
        code = Code::Text(format!("#define_import_path {path}\n\n{text}"));
    }
    Ok(Output { code, surfaces: built.stats.clone(), bindings: built.bindings.clone() })
}

/// Bytes of WGSL of a module holding each chosen surface alone (what
/// [`compile`] would write for it with the same entry and layout), in the
/// order [`compile`] gives its surfaces: a size that does not depend on
/// which other surfaces share the module. Each surface is built again, so
/// this costs a compile per surface; only statistics ask for it.
pub fn surface_bytes(program: &Program, options: &Options) -> Result<Vec<usize>, Error> {
    check_options(options)?;
    let trees = select(program, options)?;
    let entry = match (options.target, options.entry) {
        (Target::Glsl, Entry::None) => Entry::Compute,
        (_, e) => e,
    };
    let expanded = expand_all(&trees, options.filter)?;
    expanded
        .iter()
        .map(|tree| {
            let alone = lower::build(std::slice::from_ref(tree), entry, options.footprint, &options.layout)?;
            Ok(write(&alone, Target::Wgsl)?.as_bytes().len())
        })
        .collect()
}

fn select<'p>(program: &'p Program, options: &Options) -> Result<Vec<&'p ShadeTree>, Error> {
    match &options.surfaces {
        None => Ok(program.surfaces.iter().collect()),
        Some(names) => {
            let mut seen = BTreeSet::new();
            let mut out = Vec::new();
            for name in names {
                let tree = program.surface(name).ok_or_else(|| Error::UnknownSurface {
                    name: name.clone(),
                    available: program.surfaces.iter().map(|s| s.name.clone()).collect(),
                })?;
                if seen.insert(name.clone()) {
                    out.push(tree);
                }
            }
            Ok(out)
        }
    }
}

fn expand_all(trees: &[&ShadeTree], filter: shade_ir::Filter) -> Result<Vec<ShadeTree>, Error> {
    trees
        .iter()
        .map(|t| {
            let e = shade_ir::deriv::expand_filtered(t, filter);
            // Every filtering built-in in its filtered form, footprint included.
            shade_ir::verify_expanded(&e)
                .map_err(|err| internal(Some(&t.name), format!("expanded tree fails to verify: {err}")))?;
            if e.ty(e.root) != shade_ir::Type::Material {
                return Err(internal(Some(&t.name), format!("expanded tree has a root of type {}", e.ty(e.root))));
            }
            Ok(e)
        })
        .collect()
}

/// The error and its causes, one line each.
fn chain(err: &dyn std::error::Error) -> String {
    let mut s = err.to_string();
    let mut cur = err.source();
    while let Some(e) = cur {
        s.push_str(": ");
        s.push_str(&e.to_string());
        cur = e.source();
    }
    s
}

/// How naga's WGSL writer spells the largest finite f32 (the shortest decimal
/// that reads back as it, `{}` of `f32::MAX`).
const F32_MAX_DECIMAL: &str = "340282350000000000000000000000000000000f";

/// Writes `f32::MAX` as the hexadecimal literal `0x1.fffffep+127f`.
///
/// naga writes it in decimal, and that decimal, 3.4028235e38, is slightly
/// larger than the value itself (3.40282346...e38). WGSL makes a literal
/// outside the finite range of its type a shader-creation error, and Tint
/// (Chromium's and Dawn's compiler) rejects it: "value cannot be
/// represented as 'f32'". Every other f32's shortest decimal lies below the
/// midpoint to the next f32 and so inside the range; only `f32::MAX` (and
/// its negation) needs this.
fn exact_f32_max(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(F32_MAX_DECIMAL) {
        let before = rest[..i].chars().next_back();
        out.push_str(&rest[..i]);
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.') {
            out.push_str(F32_MAX_DECIMAL);
        } else {
            out.push_str("0x1.fffffep+127f");
        }
        rest = &rest[i + F32_MAX_DECIMAL.len()..];
    }
    out.push_str(rest);
    out
}

fn write(built: &lower::Built, target: Target) -> Result<Code, Error> {
    let module = &built.module;
    let info = Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(module)
        .map_err(|e| internal(None, format!("naga rejects the generated module: {}", chain(e.as_inner()))))?;
    let backend =
        |e: &dyn std::error::Error| internal(None, format!("naga's {} writer failed: {}", target.name(), chain(e)));
    match target {
        Target::Wgsl => {
            let text = naga::back::wgsl::write_string(module, &info, naga::back::wgsl::WriterFlags::empty())
                .map_err(|e| backend(&e))?;
            Ok(Code::Text(format!("{}{}", built.header, exact_f32_max(&text))))
        }
        Target::SpirV => {
            let words = naga::back::spv::write_vec(module, &info, &naga::back::spv::Options::default(), None)
                .map_err(|e| backend(&e))?;
            Ok(Code::Binary(words.iter().flat_map(|w| w.to_le_bytes()).collect()))
        }
        Target::Glsl => {
            let ep = module.entry_points.first().ok_or_else(|| {
                Error::Unsupported("GLSL needs an entry point: use --entry compute or fragment".into())
            })?;
            let options =
                naga::back::glsl::Options { version: naga::back::glsl::Version::Desktop(450), ..Default::default() };
            let pipeline = naga::back::glsl::PipelineOptions {
                shader_stage: ep.stage,
                entry_point: ep.name.clone(),
                multiview: None,
            };
            let mut text = String::new();
            let mut w = naga::back::glsl::Writer::new(
                &mut text,
                module,
                &info,
                &options,
                &pipeline,
                naga::proc::BoundsCheckPolicies::default(),
            )
            .map_err(|e| backend(&e))?;
            w.write().map_err(|e| backend(&e))?;
            Ok(Code::Text(text))
        }
        Target::Msl => {
            let options = naga::back::msl::Options::default();
            let pipeline = naga::back::msl::PipelineOptions::default();
            let (text, _) =
                naga::back::msl::write_string(module, &info, &options, &pipeline).map_err(|e| backend(&e))?;
            Ok(Code::Text(text))
        }
        Target::Hlsl => {
            let options = naga::back::hlsl::Options::default();
            let pipeline = naga::back::hlsl::PipelineOptions::default();
            let mut text = String::new();
            let mut w = naga::back::hlsl::Writer::new(&mut text, &options, &pipeline);
            w.write(module, &info, None).map_err(|e| backend(&e))?;
            Ok(Code::Text(text))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_max_is_written_exactly() {
        assert_eq!(format!("{}f", f32::MAX), F32_MAX_DECIMAL);
        let text = format!("clamp(x, -{m}, {m}) + a{m} + 1{m}", m = F32_MAX_DECIMAL);
        assert_eq!(
            exact_f32_max(&text),
            format!("clamp(x, -0x1.fffffep+127f, 0x1.fffffep+127f) + a{m} + 1{m}", m = F32_MAX_DECIMAL)
        );
    }
}
