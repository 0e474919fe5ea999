//! What a host needs to know to drive a program's surfaces, in one place:
//! [`describe`] joins the checked program ([`shade_ir::Program`]: names,
//! language types, defaults, `///` docs and `[[ ... ]]` metadata) with what
//! the WGSL back end laid out ([`shade_wgsl::Output`]: uniform offsets and
//! sizes, groups and bindings, function names). Nothing here is computed a
//! second time: offsets, sizes and bindings are the back end's, metadata is
//! the checker's.
//!
//! `shadec info` prints an [`Info`] (as text or as JSON, whose schema is
//! `docs/info.schema.json`, also [`SCHEMA`]); build-time code generators read
//! the same value. The JSON is stable: fields are only ever added, and
//! [`FORMAT_VERSION`] changes when one changes meaning or goes away.

use std::collections::BTreeSet;
use std::fmt;

use serde::{Deserialize, Serialize};
use shade_diag::SourceMap;
use shade_ir::{Constant, Node, Op, Program, ShadeTree, Type};
use shade_wgsl::{Entry, Output, Resource};

/// The metadata of a parameter or texture slot, as the checker stores it.
pub type Meta = shade_ir::ParamMeta;
pub use shade_ir::Widget;

/// The version of the format [`Info`] serializes to.
pub const FORMAT_VERSION: u32 = 1;

/// The JSON Schema of [`Info`] (draft 2020-12).
pub const SCHEMA: &str = include_str!("../info.schema.json");

/// The description of the surfaces of one compiled module.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Info {
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The files that define the described surfaces, as diagnostics name them.
    pub files: Vec<String>,
    /// The surfaces, in module order.
    pub surfaces: Vec<SurfaceInfo>,
    /// Every binding of the module, by group and binding.
    pub bindings: Vec<BindingInfo>,
}

impl Info {
    pub fn surface(&self, name: &str) -> Option<&SurfaceInfo> {
        self.surfaces.iter().find(|s| s.name == name)
    }

    /// The JSON text (pretty-printed, fields in declaration order).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

/// One surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceInfo {
    pub name: String,
    /// Its `///` comments, one line each, joined by `\n`.
    pub doc: String,
    /// The file that defines it and the line of its name (1-based).
    pub file: String,
    pub line: u32,
    /// The WGSL function `shade_<surface>(input: ShadeInput) -> vec4<f32>`,
    /// as written.
    pub function: String,
    /// The entry points the module can have for it (`shadec compile --entry`).
    pub entry_points: Vec<EntryPointInfo>,
    /// Its uniform parameters, in uniform-block order.
    pub params: Vec<ParamInfo>,
    /// Bytes of its uniform block `Params_<surface>` (0 without parameters).
    pub params_size: u32,
    /// Its texture slots, in slot order.
    pub textures: Vec<TextureInfo>,
    /// The module-wide resources it reads: scene, lights, projectors.
    pub needs: Needs,
    /// Every binding its function reads, by group and binding.
    pub bindings: Vec<BindingInfo>,
    /// The shading-point globals it reads (`P`, `N`, `uv`, ...), in
    /// `ShadeInput` order.
    pub globals: Vec<String>,
    /// The built-in functions it calls, by their names in the language,
    /// sorted.
    pub builtins: Vec<String>,
}

/// An entry point of a surface.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EntryPointInfo {
    /// `compute` or `fragment` (the `--entry` value that adds it).
    pub stage: String,
    /// Its name in the module: `cs_<surface>`, `fs_<surface>`.
    pub name: String,
}

/// A uniform parameter: a member of `Params_<surface>`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamInfo {
    pub name: String,
    /// Its `///` comments, joined by `\n`.
    pub doc: String,
    /// The language type: `bool`, `int`, `float`, `vec2`, `vec3`, `vec4`, `color`.
    pub ty: String,
    /// The WGSL member's type (`bool` is `u32`, 0 or 1).
    pub wgsl_type: String,
    /// Byte offset and size in the uniform block.
    pub offset: u32,
    pub size: u32,
    /// The default value.
    pub default: Value,
    pub meta: Meta,
}

/// A parameter value: a bool, an int, a float, the components of a vector
/// or colour, or a wrap mode's name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Float(f64),
    Vector(Vec<f64>),
    /// A `wrap` parameter's mode (its uniform holds `Wrap::code`).
    Wrap(String),
}

impl Value {
    /// The value of a parameter of type `ty` from its components.
    pub fn of_components(ty: Type, components: &[f64]) -> Value {
        let first = components.first().copied().unwrap_or(0.0);
        match ty {
            Type::Bool => Value::Bool(first != 0.0),
            Type::Int => Value::Int(first as i64),
            Type::Float => Value::Float(first),
            Type::Wrap => Value::Wrap(shade_ir::Wrap::from_code(first).name().to_string()),
            _ => Value::Vector(components.to_vec()),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(i) => write!(f, "{i}"),
            Value::Wrap(w) => write!(f, "{w}"),
            Value::Float(x) => write!(f, "{x:?}"),
            Value::Vector(v) => {
                let parts: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
                write!(f, "({})", parts.join(", "))
            }
        }
    }
}

/// A texture slot: a `texture` parameter, or a file named in the body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TextureInfo {
    /// The parameter's name (or the file's stem for a literal path).
    pub name: String,
    /// Its `///` comments, joined by `\n`.
    pub doc: String,
    /// Index in the surface's slots (`Resource::Texture::slot`).
    pub slot: usize,
    /// The default file as written, relative to the file that wrote it.
    pub default_file: Option<String>,
    /// The wrap modes it is read with (`repeat`, `clamp`, `mirror`), sorted.
    pub wrap: Vec<String>,
    /// One binding per way it is read.
    pub reads: Vec<TextureRead>,
    pub meta: Meta,
}

/// One way a texture slot is read, with its binding. Every read is a
/// `texture_2d<f32>` read with `textureLoad`, filtered in the shader: the
/// host uploads the full mip chain, bottom row first (docs/wgsl-interface.md).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TextureRead {
    pub group: u32,
    pub binding: u32,
    /// The variable's name in the WGSL.
    pub name: String,
    /// The built-ins that read it: `sample` for a colour read; for a data
    /// read `sample_normal`, `sample_data`, or both (`"sample_normal, sample_data"`).
    pub sampled_by: String,
    pub color_space: ColorSpace,
}

/// How the host decodes a texture file before upload.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorSpace {
    /// Colour: 8- and 16-bit files are decoded from sRGB to linear.
    Srgb,
    /// Data (normal maps): uploaded as stored.
    Linear,
}

/// The module-wide resources a surface reads.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Needs {
    /// `sh_scene` (ambient, light count; also every fragment entry).
    pub scene: bool,
    /// `sh_lights` (it calls `phong`).
    pub lights: bool,
    /// The projectors it projects from, by name (`sh_projectors`).
    pub projectors: Vec<String>,
}

/// One `@group(g) @binding(b)`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BindingInfo {
    pub group: u32,
    pub binding: u32,
    /// The variable's name in the WGSL.
    pub name: String,
    pub resource: ResourceInfo,
}

/// A surface's block inside [`ResourceInfo::ParamBlocks`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ParamBlockInfo {
    pub surface: String,
    /// Its member's name in the WGSL struct.
    pub member: String,
    pub offset: u32,
    pub size: u32,
}

/// What a binding holds ([`shade_wgsl::Resource`]).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ResourceInfo {
    /// `var<uniform> sh_scene: Scene`.
    Scene,
    /// `var<storage, read> sh_lights: array<Light>`.
    Lights,
    /// `var<uniform> sh_projectors: array<mat4x4<f32>, N>`, one per name.
    Projectors { names: Vec<String> },
    /// `var<uniform> sh_perm_table: array<vec4<u32>, 64>`: Perlin's
    /// permutation (`shade_wgsl::perm_table_bytes`), with the uniform
    /// permutation table layout.
    PermTable,
    /// `var<uniform> params_<surface>: Params_<surface>` of `size` bytes.
    Params { surface: String, size: u32 },
    /// `var<uniform> sh_params: Params` of `size` bytes: every surface's
    /// block at its offset (the packed layout).
    ParamBlocks { blocks: Vec<ParamBlockInfo>, size: u32 },
    /// A texture slot of a surface.
    Texture { surface: String, slot: usize, param: String, color_space: ColorSpace },
    /// Compute entries: `var<storage, read> sh_inputs: array<ShadeInput>`.
    Inputs,
    /// Compute entries: `var<storage, read_write> sh_outputs: array<vec4<f32>>`.
    Outputs,
}

impl From<&shade_wgsl::Binding> for BindingInfo {
    fn from(b: &shade_wgsl::Binding) -> BindingInfo {
        let resource = match &b.resource {
            Resource::Scene => ResourceInfo::Scene,
            Resource::Lights => ResourceInfo::Lights,
            Resource::PermTable => ResourceInfo::PermTable,
            Resource::Projectors(names) => ResourceInfo::Projectors { names: names.clone() },
            Resource::Params { surface, size } => ResourceInfo::Params { surface: surface.clone(), size: *size },
            Resource::ParamBlocks { blocks, size } => ResourceInfo::ParamBlocks {
                blocks: blocks
                    .iter()
                    .map(|b| ParamBlockInfo {
                        surface: b.surface.clone(),
                        member: b.member.clone(),
                        offset: b.offset,
                        size: b.size,
                    })
                    .collect(),
                size: *size,
            },
            Resource::Texture { surface, slot, param, linear } => ResourceInfo::Texture {
                surface: surface.clone(),
                slot: *slot,
                param: param.clone(),
                color_space: if *linear { ColorSpace::Linear } else { ColorSpace::Srgb },
            },
            Resource::Inputs => ResourceInfo::Inputs,
            Resource::Outputs => ResourceInfo::Outputs,
        };
        BindingInfo { group: b.group, binding: b.binding, name: b.name.clone(), resource }
    }
}

/// Why a program and a module could not be described together.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Error {
    /// The module has a surface the program does not (they were not
    /// compiled from each other).
    MissingSurface { surface: String },
    /// A parameter of the program has no member in the module's uniform
    /// block, or the other way round (the module was specialized).
    ParamMismatch { surface: String, param: String },
    /// Compiling the program failed ([`describe_program`]).
    Compile(shade_wgsl::Error),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::MissingSurface { surface } => write!(f, "the module has a surface `{surface}` the program lacks"),
            Error::ParamMismatch { surface, param } => write!(
                f,
                "parameter `{param}` of surface `{surface}` is not laid out in the module (describe the module compiled from the program, without --set or --scene)"
            ),
            Error::Compile(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for Error {}

/// Describes every surface of `output`, which must have been compiled from
/// `program` (without specialization); `sources` names the files.
pub fn describe(program: &Program, output: &Output, sources: &SourceMap) -> Result<Info, Error> {
    let mut files: Vec<String> = Vec::new();
    let mut surfaces = Vec::new();
    for stats in &output.surfaces {
        let tree = program.surface(&stats.name).ok_or_else(|| Error::MissingSurface { surface: stats.name.clone() })?;
        let (file, line) = match sources.get(tree.span.file) {
            Some(f) => (f.name.clone(), sources.line_col(tree.span.file, tree.span.start as usize).0 as u32),
            None => (String::new(), 0),
        };
        if !files.contains(&file) {
            files.push(file.clone());
        }
        let mismatch = |param: &str| Error::ParamMismatch { surface: tree.name.clone(), param: param.to_string() };
        if stats.params.len() != tree.params.len() {
            let extra = stats.params.iter().find(|l| !tree.params.iter().any(|p| p.name == l.name));
            let missing = tree.params.iter().find(|p| !stats.params.iter().any(|l| l.name == p.name));
            let name = extra.map(|l| l.name.clone()).or(missing.map(|p| p.name.clone())).unwrap_or_default();
            return Err(mismatch(&name));
        }
        let mut params = Vec::new();
        for (p, layout) in tree.params.iter().zip(&stats.params) {
            if p.name != layout.name {
                return Err(mismatch(&p.name));
            }
            params.push(ParamInfo {
                name: p.name.clone(),
                doc: p.docs.join("\n"),
                ty: p.ty.keyword().to_string(),
                wgsl_type: layout.wgsl_type.to_string(),
                offset: layout.offset,
                size: layout.size,
                default: Value::of_components(p.ty, &layout.default),
                meta: p.meta.clone(),
            });
        }
        let bindings: Vec<BindingInfo> = stats.bindings.iter().map(BindingInfo::from).collect();
        let wraps = texture_wraps(tree);
        let readers = texture_readers(tree);
        let textures = tree
            .textures
            .iter()
            .enumerate()
            .map(|(slot, t)| TextureInfo {
                name: t.name.clone(),
                doc: t.docs.join("\n"),
                slot,
                default_file: t.default_path.clone(),
                wrap: wraps.get(slot).map(|w| w.iter().map(|w| w.name().to_string()).collect()).unwrap_or_default(),
                reads: stats
                    .bindings
                    .iter()
                    .filter_map(|b| match &b.resource {
                        Resource::Texture { surface, slot: s, linear, .. } if *surface == tree.name && *s == slot => {
                            Some(TextureRead {
                                group: b.group,
                                binding: b.binding,
                                name: b.name.clone(),
                                sampled_by: readers.get(slot).map_or(String::new(), |r| {
                                    r.iter()
                                        .filter(|op| (**op != Op::Sample) == *linear)
                                        .map(|op| op.name())
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                }),
                                color_space: if *linear { ColorSpace::Linear } else { ColorSpace::Srgb },
                            })
                        }
                        _ => None,
                    })
                    .collect(),
                meta: t.meta.clone(),
            })
            .collect();
        let mut needs = Needs::default();
        for b in &stats.bindings {
            match &b.resource {
                Resource::Scene => needs.scene = true,
                Resource::Lights => needs.lights = true,
                Resource::Projectors(_) => needs.projectors = tree.projectors.clone(),
                _ => {}
            }
        }
        let entry_points = Entry::POINTS
            .iter()
            .filter_map(|&e| e.point_name(&tree.name).map(|name| EntryPointInfo { stage: e.name().to_string(), name }))
            .collect();
        surfaces.push(SurfaceInfo {
            name: tree.name.clone(),
            doc: tree.docs.join("\n"),
            file,
            line,
            function: stats.function.clone(),
            entry_points,
            params,
            params_size: stats.params_size,
            textures,
            needs,
            bindings,
            globals: globals(tree),
            builtins: builtins(tree),
        });
    }
    Ok(Info {
        format_version: FORMAT_VERSION,
        files,
        surfaces,
        bindings: output.bindings.iter().map(BindingInfo::from).collect(),
    })
}

/// Compiles every surface of `program` to WGSL (no entry point, no
/// specialization) and describes them.
pub fn describe_program(program: &Program, sources: &SourceMap) -> Result<Info, Error> {
    describe_surfaces(program, None, sources)
}

/// As [`describe_program`], for the named surfaces only (in this order).
///
/// ```
/// use std::path::Path;
///
/// let text = "surface glow(float power = 2.0 [[ min = 0, max = 10, label = \"Power\" ]]) { return emission(color(power)); }";
/// let checked = shade_check::check_source("glow.shade", Path::new("glow.shade"), text.into(), &mut shade_check::FsLoader);
/// let info = shade_info::describe_surfaces(&checked.program, Some(vec!["glow".into()]), &checked.sources).unwrap();
/// let power = &info.surfaces[0].params[0];
/// assert_eq!((power.name.as_str(), power.wgsl_type.as_str(), power.offset, power.size), ("power", "f32", 0, 4));
/// assert_eq!(info.surfaces[0].params_size, 4);
/// assert!(info.to_json().contains("\"label\": \"Power\""));
/// ```
pub fn describe_surfaces(program: &Program, surfaces: Option<Vec<String>>, sources: &SourceMap) -> Result<Info, Error> {
    let options = shade_wgsl::Options { surfaces, ..shade_wgsl::Options::default() };
    let output = shade_wgsl::compile(program, &options).map_err(Error::Compile)?;
    describe(program, &output, sources)
}

/// The globals a tree reads, in `Global::ALL` order.
fn globals(tree: &ShadeTree) -> Vec<String> {
    let used: BTreeSet<shade_ir::Global> =
        tree.nodes.iter().filter_map(|n| if let Node::Global(g) = n { Some(*g) } else { None }).collect();
    used.into_iter().map(|g| g.name().to_string()).collect()
}

/// The language names of the built-ins a tree calls, sorted.
fn builtins(tree: &ShadeTree) -> Vec<String> {
    let ops: BTreeSet<String> = tree.nodes.iter().filter_map(|n| n.builtin().map(|(op, _)| builtin_name(op))).collect();
    ops.into_iter().collect()
}

/// The name a program calls `op` by: the first overload of the table that
/// lowers to it and can be written in source.
fn builtin_name(op: Op) -> String {
    shade_ir::builtins::table()
        .iter()
        .find(|o| o.op == op && o.lowering != shade_ir::builtins::Lowering::Internal)
        .map(|o| o.name.to_string())
        .unwrap_or_else(|| op.name())
}

/// Per texture slot, the texture built-ins that read it.
fn texture_readers(tree: &ShadeTree) -> Vec<BTreeSet<Op>> {
    let mut out = vec![BTreeSet::new(); tree.textures.len()];
    for node in &tree.nodes {
        let Some((op @ (Op::Sample | Op::SampleNormal | Op::SampleData), args)) = node.builtin() else { continue };
        if let Some(Constant::Texture(t)) = args.first().and_then(|a| tree.constant(*a))
            && let Some(set) = out.get_mut(t.index())
        {
            set.insert(op);
        }
    }
    out
}

/// Per texture slot, the wrap modes of the texture calls that read it.
fn texture_wraps(tree: &ShadeTree) -> Vec<BTreeSet<shade_ir::Wrap>> {
    let mut out = vec![BTreeSet::new(); tree.textures.len()];
    for node in &tree.nodes {
        let Some((Op::Sample | Op::SampleNormal | Op::SampleData, args)) = node.builtin() else { continue };
        let tex = args.first().and_then(|a| tree.constant(*a));
        let wrap = args.get(2).and_then(|a| tree.constant(*a));
        if let (Some(Constant::Texture(t)), Some(Constant::Wrap(w))) = (tex, wrap)
            && let Some(set) = out.get_mut(t.index())
        {
            set.insert(*w);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checked(text: &str) -> shade_check::Checked {
        let mut loader = shade_check::FsLoader;
        shade_check::check_source("t.shade", std::path::Path::new("t.shade"), text.to_string(), &mut loader)
    }

    #[test]
    fn layout_comes_from_the_back_end() {
        let c = checked(
            "/// Two colours.\nsurface s(color a = color(1, 0, 0), float k = 0.5, int n = 3, bool b = true) {\n\
             return phong(kd: b ? a * k : color(float(n)));\n}\n",
        );
        assert!(!c.has_errors());
        let info = describe_program(&c.program, &c.sources).expect("describe");
        let s = info.surface("s").expect("surface s");
        assert_eq!(s.doc, "Two colours.");
        assert_eq!((s.file.as_str(), s.line), ("t.shade", 2));
        let layout: Vec<(&str, &str, &str, u32, u32)> =
            s.params.iter().map(|p| (p.name.as_str(), p.ty.as_str(), p.wgsl_type.as_str(), p.offset, p.size)).collect();
        assert_eq!(
            layout,
            [
                ("a", "color", "vec3<f32>", 0, 12),
                ("k", "float", "f32", 12, 4),
                ("n", "int", "i32", 16, 4),
                ("b", "bool", "u32", 20, 4)
            ]
        );
        assert_eq!(s.params_size, 32);
        assert_eq!(s.params[0].default, Value::Vector(vec![1.0, 0.0, 0.0]));
        assert_eq!(s.params[2].default, Value::Int(3));
        assert_eq!(s.params[3].default, Value::Bool(true));
        assert!(s.needs.lights && s.needs.scene);
        assert_eq!(s.builtins, ["phong"]);
        let names: Vec<&str> = s.entry_points.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["cs_s", "fs_s"]);
        let back: Info = serde_json::from_str(&info.to_json()).expect("round trip");
        assert_eq!(back, info);
    }

    #[test]
    fn docs_and_metadata_come_from_the_source() {
        let c = checked(
            "surface s(\n    /// How far apart.\n    float k = 0.5 [[ min = 0, max = 1, step = 0.1, label = \"K\", units = \"m\" ]],\n\
             int mode = 1 [[ choices = [\"a\", \"b\"] ]],\n    /// The picture.\n\
             texture t = \"t.png\" [[ label = \"Picture\", widget = file ]],\n) {\n\
             return phong(kd: sample(t, uv, wrap: clamp) * k * float(mode));\n}\n",
        );
        assert!(!c.has_errors(), "{}", shade_diag::render(&c.diagnostics, &c.sources, false));
        let info = describe_program(&c.program, &c.sources).expect("describe");
        let s = &info.surfaces[0];
        assert_eq!(s.params[0].doc, "How far apart.");
        let want = Meta {
            min: Some(0.0),
            max: Some(1.0),
            step: Some(0.1),
            label: Some("K".into()),
            units: Some("m".into()),
            ..Meta::default()
        };
        assert_eq!(s.params[0].meta, want);
        assert_eq!(s.params[1].meta.widget, Some(Widget::Choice));
        assert_eq!(s.params[1].meta.choices, ["a", "b"]);
        let t = &s.textures[0];
        assert_eq!((t.name.as_str(), t.doc.as_str(), t.default_file.as_deref()), ("t", "The picture.", Some("t.png")));
        assert_eq!((t.meta.label.as_deref(), t.meta.widget), (Some("Picture"), Some(Widget::File)));
        assert_eq!(t.wrap, ["clamp"]);
        assert_eq!(t.reads.len(), 1);
        assert_eq!((t.reads[0].sampled_by.as_str(), t.reads[0].color_space), ("sample", ColorSpace::Srgb));
    }

    #[test]
    fn a_specialized_module_is_refused() {
        let c = checked("surface s(float k = 0.5) { return phong(kd: color(k)); }\n");
        let mut output = shade_wgsl::compile(&c.program, &shade_wgsl::Options::default()).expect("compile");
        output.surfaces[0].params.clear();
        assert_eq!(
            describe(&c.program, &output, &c.sources),
            Err(Error::ParamMismatch { surface: "s".into(), param: "k".into() })
        );
    }
}
