//! The generated Rust module, written from a [`shade_info::Info`] and the
//! interface structs: every offset, size and binding is the compiler's.

use std::fmt::Write as _;
use std::path::PathBuf;

use shade_info::{ColorSpace, Info, ParamInfo, ResourceInfo, SurfaceInfo};
use shade_ir::Program;
use shade_wgsl::{Code, Entry, Layout, StructLayout};

use crate::Error;

pub struct Options<'a> {
    pub entry: Entry,
    pub layout: &'a Layout,
    pub wgpu: bool,
    pub code: &'a Code,
    pub files: &'a [PathBuf],
    #[allow(dead_code)]
    pub program: &'a Program,
}

const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "else", "enum", "extern", "false", "fn", "for", "if", "impl", "in", "let",
    "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "static", "struct", "trait", "true", "type",
    "unsafe", "use", "where", "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen",
];

/// A Rust identifier for a shade name (`type` is `r#type`; `self` is
/// `self_`; a nested parameter `a.scale` is `a_scale`, as in the WGSL).
fn ident(name: &str) -> String {
    let name = shade_ir::field_name(name);
    match name.as_str() {
        "self" | "Self" | "super" | "crate" | "_" => format!("{name}_"),
        n if KEYWORDS.contains(&n) => format!("r#{n}"),
        n => n.to_string(),
    }
}

/// `SCREAMING_CASE` of a name, for constants.
fn upper(name: &str) -> String {
    name.to_ascii_uppercase()
}

/// The Rust field type of a WGSL member type.
fn rust_type(wgsl: &str) -> Result<(&'static str, u32), Error> {
    Ok(match wgsl {
        "f32" => ("f32", 4),
        "i32" => ("i32", 4),
        "u32" => ("u32", 4),
        "vec2<f32>" => ("[f32; 2]", 8),
        "vec3<f32>" => ("[f32; 3]", 12),
        "vec4<f32>" => ("[f32; 4]", 16),
        "vec3<u32>" => ("[u32; 3]", 12),
        other => return Err(Error::message(format!("error[E9001]: no Rust type for the WGSL member type `{other}`"))),
    })
}

fn f32_lit(x: f64) -> String {
    let v = x as f32;
    format!("{v:?}_f32")
}

fn f64_lit(x: f64) -> String {
    format!("{x:?}_f64")
}

fn str_lit(s: &str) -> String {
    format!("{s:?}")
}

fn opt_str(s: &Option<String>) -> String {
    match s {
        Some(s) => format!("Some({})", str_lit(s)),
        None => "None".into(),
    }
}

fn opt_f64(x: Option<f64>) -> String {
    match x {
        Some(x) => format!("Some({})", f64_lit(x)),
        None => "None".into(),
    }
}

/// The default value of a member as a Rust expression.
fn default_expr(wgsl: &str, components: &[f64]) -> String {
    let c = |k: usize| components.get(k).copied().unwrap_or(0.0);
    match wgsl {
        "i32" => format!("{}_i32", c(0) as i32),
        "u32" => format!("{}_u32", c(0) as u32),
        "vec2<f32>" | "vec3<f32>" | "vec4<f32>" => {
            let n: usize = wgsl[3..4].parse().unwrap_or(4);
            let parts: Vec<String> = (0..n).map(|k| f32_lit(c(k))).collect();
            format!("[{}]", parts.join(", "))
        }
        _ => f32_lit(c(0)),
    }
}

fn components(p: &ParamInfo) -> Vec<f64> {
    match &p.default {
        shade_info::Value::Bool(b) => vec![if *b { 1.0 } else { 0.0 }],
        shade_info::Value::Int(i) => vec![*i as f64],
        shade_info::Value::Float(x) => vec![*x],
        shade_info::Value::Vector(v) => v.clone(),
        shade_info::Value::Wrap(w) => vec![shade_ir::Wrap::from_name(w).map_or(0.0, |w| f64::from(w.code()))],
    }
}

/// One `#[repr(C)]` struct with explicit padding, its asserts, and
/// (optionally) a `Default`. `members`: (rust name, wgsl type, offset, doc, default).
struct Member {
    field: String,
    wgsl: String,
    offset: u32,
    doc: String,
    default: Option<String>,
}

fn write_struct(
    out: &mut String,
    indent: &str,
    name: &str,
    doc: &str,
    size: u32,
    members: &[Member],
) -> Result<(), Error> {
    let mut fields = Vec::new(); // (field, rust type, offset, size, default)
    let mut cursor = 0u32;
    for m in members {
        let (ty, sz) = rust_type(&m.wgsl)?;
        if m.offset > cursor {
            fields.push((
                format!("_pad{cursor}"),
                format!("[u32; {}]", (m.offset - cursor) / 4),
                cursor,
                None,
                String::new(),
            ));
        }
        fields.push((m.field.clone(), ty.to_string(), m.offset, m.default.clone(), m.doc.clone()));
        cursor = m.offset + sz;
    }
    if size > cursor {
        fields.push((format!("_pad{cursor}"), format!("[u32; {}]", (size - cursor) / 4), cursor, None, String::new()));
    }
    for line in doc.lines() {
        let _ = writeln!(out, "{indent}/// {line}");
    }
    let _ = writeln!(out, "{indent}#[repr(C)]");
    let _ = writeln!(out, "{indent}#[allow(non_snake_case)]");
    let _ = writeln!(out, "{indent}#[derive(Clone, Copy, Debug, PartialEq)]");
    let _ = writeln!(out, "{indent}pub struct {name} {{");
    for (field, ty, offset, _, fdoc) in &fields {
        if field.starts_with("_pad") {
            let _ = writeln!(out, "{indent}    /// Padding (byte {offset}).");
        } else {
            for line in fdoc.lines() {
                let _ = writeln!(out, "{indent}    /// {line}");
            }
            let _ = writeln!(out, "{indent}    /// Byte offset {offset}.");
        }
        let _ = writeln!(out, "{indent}    pub {field}: {ty},");
    }
    let _ = writeln!(out, "{indent}}}");
    // Layout asserts: every field where the compiler put it, the size, and
    // no implicit padding (the fields cover every byte), which is what
    // makes the Pod implementation sound.
    let _ = writeln!(out, "{indent}const _: () = {{");
    for (field, _, offset, _, _) in &fields {
        let _ = writeln!(out, "{indent}    assert!(::core::mem::offset_of!({name}, {field}) == {offset});");
    }
    let _ = writeln!(out, "{indent}    assert!(::core::mem::size_of::<{name}>() == {size});");
    let _ = writeln!(out, "{indent}    assert!(::core::mem::align_of::<{name}>() == 4);");
    let _ = writeln!(out, "{indent}}};");
    let _ = writeln!(
        out,
        "{indent}// SAFETY: every field is f32, i32, u32 or an array of them (any bit pattern is valid), the\n\
         {indent}// struct is repr(C) with explicit padding fields and no implicit padding (asserted above)."
    );
    let _ = writeln!(out, "{indent}unsafe impl ::bytemuck::Zeroable for {name} {{}}");
    let _ = writeln!(out, "{indent}unsafe impl ::bytemuck::Pod for {name} {{}}");
    if members.iter().any(|m| m.default.is_some()) {
        let _ = writeln!(out, "{indent}impl ::core::default::Default for {name} {{");
        let _ = writeln!(out, "{indent}    fn default() -> Self {{");
        let _ = writeln!(out, "{indent}        Self {{");
        for (field, ty, _, default, _) in &fields {
            let value = match default {
                Some(d) => d.clone(),
                None if field.starts_with("_pad") => {
                    format!("[0; {}]", ty.trim_start_matches("[u32; ").trim_end_matches(']'))
                }
                None => "::core::default::Default::default()".into(),
            };
            let _ = writeln!(out, "{indent}            {field}: {value},");
        }
        let _ = writeln!(out, "{indent}        }}");
        let _ = writeln!(out, "{indent}    }}");
        let _ = writeln!(out, "{indent}}}");
    }
    Ok(())
}

fn color_space(c: ColorSpace) -> &'static str {
    match c {
        ColorSpace::Srgb => "ColorSpace::Srgb",
        ColorSpace::Linear => "ColorSpace::Linear",
    }
}

const PRELUDE: &str = r#"/// One parameter of a surface: its place in `Params`, its default, its
/// docs and its `[[ ... ]]` metadata.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamMeta {
    pub name: &'static str,
    /// `///` comments in the `.shade` file.
    pub doc: &'static str,
    /// The language type (`float`, `color`, ...).
    pub ty: &'static str,
    /// The WGSL member type (`bool` is `u32`).
    pub wgsl_type: &'static str,
    pub offset: u32,
    pub size: u32,
    /// The default's components (`true` is 1).
    pub default: &'static [f64],
    pub label: Option<&'static str>,
    pub help: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub step: Option<f64>,
    /// `slider`, `number`, `color`, `checkbox`, `choice`, `file`.
    pub widget: Option<&'static str>,
    pub units: Option<&'static str>,
    pub choices: &'static [&'static str],
}

/// How the host decodes a texture file before upload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorSpace {
    /// Colour: 8- and 16-bit files are decoded from sRGB to linear.
    Srgb,
    /// Data (normal maps): uploaded as stored.
    Linear,
}

/// One binding of a texture slot. Every texture is a `texture_2d<f32>` read
/// with `textureLoad` (no sampler: the shader filters), linear RGBA with
/// the full mip chain, bottom row first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureMeta {
    pub name: &'static str,
    pub doc: &'static str,
    pub slot: usize,
    pub group: u32,
    pub binding: u32,
    /// The variable's name in the WGSL.
    pub variable: &'static str,
    pub color_space: ColorSpace,
    /// The default file as written in the `.shade` file (relative to it).
    pub default_file: Option<&'static str>,
}

/// One compiled surface, for hosts that pick surfaces by name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceMeta {
    pub name: &'static str,
    /// `shade_<surface>` as written in the module.
    pub function: &'static str,
    /// Its entry point, if the module has entry points.
    pub entry_point: Option<&'static str>,
    /// Its uniform block: binding and size (`None`: no parameters).
    pub params_binding: Option<u32>,
    pub params_size: u32,
    pub params: &'static [ParamMeta],
    pub textures: &'static [TextureMeta],
}

/// One `@group(g) @binding(b)` of the module.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BindingMeta {
    pub group: u32,
    pub binding: u32,
    pub name: &'static str,
}
"#;

pub fn module(info: &Info, structs: &[StructLayout], options: &Options) -> Result<String, Error> {
    let mut out = String::new();
    let files: Vec<String> = options.files.iter().map(|f| f.display().to_string()).collect();
    let _ = writeln!(out, "// Generated by shade-build from {}. Do not edit.", files.join(", "));
    let _ = writeln!(out, "// The interface: docs/wgsl-interface.md.\n");
    out.push_str(PRELUDE);
    match options.code {
        Code::Text(t) => {
            let _ = writeln!(out, "\n/// The compiled module.\npub const SOURCE: &str = {};", str_lit(t));
        }
        Code::Binary(b) => {
            let _ = writeln!(
                out,
                "\n/// The compiled module (SPIR-V, little-endian words).\npub const SOURCE: &[u8] = &{b:?};"
            );
        }
    }
    let l = options.layout;
    let _ = writeln!(
        out,
        "/// The group of `sh_scene`, `sh_lights` and `sh_projectors`.\npub const SCENE_GROUP: u32 = {};",
        l.scene_group
    );
    let _ = writeln!(
        out,
        "/// The group of the surfaces' uniform blocks and textures.\npub const SURFACE_GROUP: u32 = {};",
        l.surface_group
    );
    let _ = writeln!(
        out,
        "/// The group of the compute entries' inputs and outputs.\npub const ENTRY_GROUP: u32 = {};",
        l.entry_group
    );
    let _ = writeln!(
        out,
        "/// Every binding of the module, by group and binding.\npub const BINDINGS: &[BindingMeta] = &["
    );
    for b in &info.bindings {
        let _ = writeln!(
            out,
            "    BindingMeta {{ group: {}, binding: {}, name: {} }},",
            b.group,
            b.binding,
            str_lit(&b.name)
        );
    }
    let _ = writeln!(out, "];");
    for b in &info.bindings {
        let what = match &b.resource {
            ResourceInfo::Scene => "SCENE",
            ResourceInfo::Lights => "LIGHTS",
            ResourceInfo::Projectors { .. } => "PROJECTORS",
            ResourceInfo::PermTable => "PERM_TABLE",
            ResourceInfo::Inputs => "INPUTS",
            ResourceInfo::Outputs => "OUTPUTS",
            _ => continue,
        };
        let _ = writeln!(
            out,
            "/// The binding of `{}` (group {}).\npub const {what}_BINDING: u32 = {};",
            b.name, b.group, b.binding
        );
        if let ResourceInfo::PermTable = b.resource {
            let bytes: Vec<String> = shade_wgsl::perm_table_bytes().iter().map(|x| x.to_string()).collect();
            let _ = writeln!(
                out,
                "/// The bytes of `{}`: Perlin's permutation, four u32 a 16-byte vector.\npub const PERM_TABLE_BYTES: [u8; {}] = [{}];",
                b.name,
                bytes.len(),
                bytes.join(", ")
            );
        }
        if let ResourceInfo::Projectors { names } = &b.resource {
            let list: Vec<String> = names.iter().map(|n| str_lit(n)).collect();
            let _ = writeln!(
                out,
                "/// The projectors of `sh_projectors`, one matrix each, in this order.\npub const PROJECTORS: &[&str] = &[{}];",
                list.join(", ")
            );
        }
    }
    // Scene, Light, ShadeInput.
    for s in structs {
        let members: Vec<Member> = s
            .members
            .iter()
            .map(|m| Member {
                field: ident(&m.name),
                wgsl: m.wgsl_type.clone(),
                offset: m.offset,
                doc: String::new(),
                default: None,
            })
            .collect();
        let doc = format!("`{}` of the WGSL interface, {} bytes (docs/wgsl-interface.md).", s.name, s.size);
        write_struct(&mut out, "", &s.name, &doc, s.size, &members)?;
    }
    for s in &info.surfaces {
        surface(&mut out, s, options)?;
    }
    let _ = writeln!(out, "\n/// Every compiled surface, in module order.\npub const SURFACES: &[SurfaceMeta] = &[");
    for s in &info.surfaces {
        let m = ident(&s.name);
        let entry = if options.entry == Entry::None { "None".to_string() } else { format!("Some({m}::ENTRY_POINT)") };
        let binding = if s.params_size > 0 { format!("Some({m}::PARAMS_BINDING)") } else { "None".into() };
        let _ = writeln!(
            out,
            "    SurfaceMeta {{ name: {m}::NAME, function: {m}::FUNCTION, entry_point: {entry}, params_binding: {binding}, params_size: {m}::PARAMS_SIZE, params: {m}::PARAMS, textures: {m}::TEXTURES }},"
        );
    }
    let _ = writeln!(out, "];");
    if options.wgpu {
        wgpu_module(&mut out, info, options);
    }
    Ok(out)
}

fn surface(out: &mut String, s: &SurfaceInfo, options: &Options) -> Result<(), Error> {
    let _ = writeln!(out);
    for line in s.doc.lines() {
        let _ = writeln!(out, "/// {line}");
    }
    if !s.doc.is_empty() {
        let _ = writeln!(out, "///");
    }
    let _ = writeln!(out, "/// Surface `{}` ({}:{}).", s.name, s.file, s.line);
    let _ = writeln!(out, "pub mod {} {{", ident(&s.name));
    let _ = writeln!(out, "    #[allow(unused_imports)]\n    use super::{{ColorSpace, ParamMeta, TextureMeta}};");
    let _ = writeln!(out, "    pub const NAME: &str = {};", str_lit(&s.name));
    let _ = writeln!(
        out,
        "    /// `fn {}(input: ShadeInput) -> vec4<f32>`.\n    pub const FUNCTION: &str = {};",
        s.function,
        str_lit(&s.function)
    );
    let prefix = &options.layout.prefix;
    match options.entry {
        Entry::None => {}
        e => {
            let name = shade_wgsl::written_name(&format!("{prefix}{}", e.point_name(&s.name).unwrap_or_default()));
            let _ = writeln!(
                out,
                "    /// The {} entry point.\n    pub const ENTRY_POINT: &str = {};",
                e.name(),
                str_lit(&name)
            );
        }
    }
    let _ = writeln!(
        out,
        "    /// The uniform block's size in bytes (0: the surface has no parameters).\n    pub const PARAMS_SIZE: u32 = {};",
        s.params_size
    );
    for b in &s.bindings {
        if let ResourceInfo::Params { .. } = b.resource {
            let _ = writeln!(
                out,
                "    /// The binding of `{}` (group {}).\n    pub const PARAMS_BINDING: u32 = {};",
                b.name, b.group, b.binding
            );
        }
    }
    // Textures.
    let _ =
        writeln!(out, "    /// Every texture binding the surface reads.\n    pub const TEXTURES: &[TextureMeta] = &[");
    for t in &s.textures {
        for r in &t.reads {
            let _ = writeln!(
                out,
                "        TextureMeta {{ name: {}, doc: {}, slot: {}, group: {}, binding: {}, variable: {}, color_space: {}, default_file: {} }},",
                str_lit(&t.name),
                str_lit(&t.doc),
                t.slot,
                r.group,
                r.binding,
                str_lit(&r.name),
                color_space(r.color_space),
                opt_str(&t.default_file)
            );
        }
    }
    let _ = writeln!(out, "    ];");
    for t in &s.textures {
        for r in &t.reads {
            let c = texture_const(&r.name, prefix);
            let _ = writeln!(
                out,
                "    /// The binding of `{}` (texture `{}`, {:?}).\n    pub const {c}_BINDING: u32 = {};",
                r.name, t.name, r.color_space, r.binding
            );
        }
    }
    // Parameters.
    let _ = writeln!(out, "    /// Every uniform parameter, in block order.\n    pub const PARAMS: &[ParamMeta] = &[");
    for p in &s.params {
        let comps: Vec<String> = components(p).iter().map(|x| f64_lit(*x)).collect();
        let choices: Vec<String> = p.meta.choices.iter().map(|c| str_lit(c)).collect();
        let _ = writeln!(
            out,
            "        ParamMeta {{ name: {}, doc: {}, ty: {}, wgsl_type: {}, offset: {}, size: {}, default: &[{}], label: {}, help: {}, min: {}, max: {}, step: {}, widget: {}, units: {}, choices: &[{}] }},",
            str_lit(&p.name),
            str_lit(&p.doc),
            str_lit(&p.ty),
            str_lit(&p.wgsl_type),
            p.offset,
            p.size,
            comps.join(", "),
            opt_str(&p.meta.label),
            opt_str(&p.meta.help),
            opt_f64(p.meta.min),
            opt_f64(p.meta.max),
            opt_f64(p.meta.step),
            opt_str(&p.meta.widget.map(|w| w.name().to_string())),
            opt_str(&p.meta.units),
            choices.join(", ")
        );
    }
    let _ = writeln!(out, "    ];");
    if !s.params.is_empty() {
        let members: Vec<Member> = s
            .params
            .iter()
            .map(|p| {
                let mut doc = p.doc.clone();
                if p.ty == "bool" {
                    doc.push_str(if doc.is_empty() { "A `bool`: 0 or 1." } else { "\nA `bool`: 0 or 1." });
                }
                Member {
                    field: ident(&p.name),
                    wgsl: p.wgsl_type.clone(),
                    offset: p.offset,
                    doc,
                    default: Some(default_expr(&p.wgsl_type, &components(p))),
                }
            })
            .collect();
        let doc = format!(
            "The uniform block `Params_{}` of `{}`, laid out as the compiler laid it out; `Default` is the `.shade` defaults.",
            s.name, s.name
        );
        let mut text = String::new();
        write_struct(&mut text, "    ", "Params", &doc, s.params_size, &members)?;
        out.push_str(&text);
    }
    let _ = writeln!(out, "}}");
    Ok(())
}

/// `tex_wood` → `TEX_WOOD` (without the module's name prefix).
fn texture_const(variable: &str, prefix: &str) -> String {
    upper(variable.strip_prefix(prefix).unwrap_or(variable).trim_end_matches('_'))
}

fn wgpu_module(out: &mut String, info: &Info, options: &Options) {
    let stages = match options.entry {
        Entry::Compute => "::wgpu::ShaderStages::COMPUTE",
        Entry::Fragment => "::wgpu::ShaderStages::FRAGMENT",
        Entry::None => "::wgpu::ShaderStages::FRAGMENT.union(::wgpu::ShaderStages::COMPUTE)",
    };
    let uniform = |binding: u32, size: u32| {
        format!(
            "::wgpu::BindGroupLayoutEntry {{ binding: {binding}, visibility: {stages}, ty: ::wgpu::BindingType::Buffer {{ ty: ::wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: ::core::num::NonZeroU64::new({size}) }}, count: None }}"
        )
    };
    let storage = |binding: u32, read_only: bool| {
        format!(
            "::wgpu::BindGroupLayoutEntry {{ binding: {binding}, visibility: {stages}, ty: ::wgpu::BindingType::Buffer {{ ty: ::wgpu::BufferBindingType::Storage {{ read_only: {read_only} }}, has_dynamic_offset: false, min_binding_size: None }}, count: None }}"
        )
    };
    let texture = |binding: u32| {
        format!(
            "::wgpu::BindGroupLayoutEntry {{ binding: {binding}, visibility: {stages}, ty: ::wgpu::BindingType::Texture {{ sample_type: ::wgpu::TextureSampleType::Float {{ filterable: false }}, view_dimension: ::wgpu::TextureViewDimension::D2, multisampled: false }}, count: None }}"
        )
    };
    let _ = writeln!(out, "\n/// wgpu helpers: bind group layouts and bind groups for the module's groups.");
    let _ = writeln!(out, "pub mod gpu {{");
    let _ = writeln!(
        out,
        "    /// The format to upload every texture in (linear RGBA, full mip chain, bottom row first; a\n    /// `ColorSpace::Srgb` slot's 8- and 16-bit files decoded from sRGB first). No sampler: the shader filters.\n    pub const TEXTURE_FORMAT: ::wgpu::TextureFormat = ::wgpu::TextureFormat::Rgba32Float;"
    );
    let _ = writeln!(
        out,
        "    /// A texture of `TEXTURE_FORMAT` with the full mip chain (`max(1, w >> k)` down to 1 x 1).\n    pub fn texture_descriptor(label: Option<&str>, width: u32, height: u32) -> ::wgpu::TextureDescriptor<'_> {{\n        let levels = 32 - width.max(height).max(1).leading_zeros();\n        ::wgpu::TextureDescriptor {{ label, size: ::wgpu::Extent3d {{ width, height, depth_or_array_layers: 1 }}, mip_level_count: levels, sample_count: 1, dimension: ::wgpu::TextureDimension::D2, format: TEXTURE_FORMAT, usage: ::wgpu::TextureUsages::TEXTURE_BINDING | ::wgpu::TextureUsages::COPY_DST, view_formats: &[] }}\n    }}"
    );
    // The scene group.
    let scene: Vec<&shade_info::BindingInfo> = info
        .bindings
        .iter()
        .filter(|b| {
            matches!(
                b.resource,
                ResourceInfo::Scene | ResourceInfo::Lights | ResourceInfo::Projectors { .. } | ResourceInfo::PermTable
            )
        })
        .collect();
    if !scene.is_empty() {
        let _ = writeln!(
            out,
            "    /// The buffers of the scene group (`super::SCENE_GROUP`).\n    pub struct SceneResources<'a> {{"
        );
        for b in &scene {
            let (field, doc) = scene_field(&b.resource);
            let _ = writeln!(out, "        /// {doc}\n        pub {field}: &'a ::wgpu::Buffer,");
        }
        let _ = writeln!(out, "    }}");
        let _ = writeln!(
            out,
            "    /// The layout entries of the scene group.\n    pub fn scene_layout_entries() -> ::std::vec::Vec<::wgpu::BindGroupLayoutEntry> {{\n        ::std::vec!["
        );
        for b in &scene {
            let e = match b.resource {
                ResourceInfo::Lights => storage(b.binding, true),
                ResourceInfo::Scene => uniform(b.binding, 32),
                ResourceInfo::PermTable => uniform(b.binding, 1024),
                _ => uniform(b.binding, 64),
            };
            let _ = writeln!(out, "            {e},");
        }
        let _ = writeln!(out, "        ]\n    }}");
        let _ = writeln!(
            out,
            "    pub fn scene_bind_group_layout(device: &::wgpu::Device) -> ::wgpu::BindGroupLayout {{\n        device.create_bind_group_layout(&::wgpu::BindGroupLayoutDescriptor {{ label: Some(\"shade scene\"), entries: &scene_layout_entries() }})\n    }}"
        );
        let _ = writeln!(
            out,
            "    pub fn scene_bind_group(device: &::wgpu::Device, layout: &::wgpu::BindGroupLayout, r: &SceneResources<'_>) -> ::wgpu::BindGroup {{"
        );
        let _ = writeln!(
            out,
            "        device.create_bind_group(&::wgpu::BindGroupDescriptor {{ label: Some(\"shade scene\"), layout, entries: &["
        );
        for b in &scene {
            let (field, _) = scene_field(&b.resource);
            let _ = writeln!(
                out,
                "            ::wgpu::BindGroupEntry {{ binding: {}, resource: r.{field}.as_entire_binding() }},",
                b.binding
            );
        }
        let _ = writeln!(out, "        ] }})\n    }}");
    }
    // One surface group per surface.
    for s in &info.surfaces {
        let m = ident(&s.name);
        let _ =
            writeln!(out, "    /// Surface `{}`'s resources in `super::SURFACE_GROUP`.\n    pub mod {m} {{", s.name);
        let _ = writeln!(
            out,
            "        /// The buffer and texture views of the surface group.\n        pub struct Resources<'a> {{"
        );
        let mut entries = Vec::new();
        let mut binds = Vec::new();
        for b in &s.bindings {
            match &b.resource {
                ResourceInfo::Params { size, .. } => {
                    let _ = writeln!(
                        out,
                        "            /// `{}`: a uniform buffer of `Params` ({size} bytes).\n            pub params: &'a ::wgpu::Buffer,",
                        b.name
                    );
                    entries.push(uniform(b.binding, *size));
                    binds.push(format!(
                        "::wgpu::BindGroupEntry {{ binding: {}, resource: r.params.as_entire_binding() }}",
                        b.binding
                    ));
                }
                ResourceInfo::Texture { param, color_space, .. } => {
                    let field = texture_const(&b.name, &options.layout.prefix).to_ascii_lowercase();
                    let _ = writeln!(
                        out,
                        "            /// `{}`: a view of texture `{param}` ({color_space:?}), `TEXTURE_FORMAT`, every mip level.\n            pub {field}: &'a ::wgpu::TextureView,",
                        b.name
                    );
                    entries.push(texture(b.binding));
                    binds.push(format!("::wgpu::BindGroupEntry {{ binding: {}, resource: ::wgpu::BindingResource::TextureView(r.{field}) }}", b.binding));
                }
                _ => {}
            }
        }
        if binds.is_empty() {
            let _ = writeln!(out, "            pub _none: ::core::marker::PhantomData<&'a ()>,");
        }
        let _ = writeln!(out, "        }}");
        let _ = writeln!(
            out,
            "        pub fn layout_entries() -> ::std::vec::Vec<::wgpu::BindGroupLayoutEntry> {{\n            ::std::vec!["
        );
        for e in &entries {
            let _ = writeln!(out, "                {e},");
        }
        let _ = writeln!(out, "            ]\n        }}");
        let _ = writeln!(
            out,
            "        pub fn bind_group_layout(device: &::wgpu::Device) -> ::wgpu::BindGroupLayout {{\n            device.create_bind_group_layout(&::wgpu::BindGroupLayoutDescriptor {{ label: Some({}), entries: &layout_entries() }})\n        }}",
            str_lit(&s.name)
        );
        let _ = writeln!(
            out,
            "        #[allow(unused_variables)]\n        pub fn bind_group(device: &::wgpu::Device, layout: &::wgpu::BindGroupLayout, r: &Resources<'_>) -> ::wgpu::BindGroup {{\n            device.create_bind_group(&::wgpu::BindGroupDescriptor {{ label: Some({}), layout, entries: &[",
            str_lit(&s.name)
        );
        for b in &binds {
            let _ = writeln!(out, "                {b},");
        }
        let _ = writeln!(out, "            ] }})\n        }}");
        if s.params_size > 0 {
            let _ = writeln!(
                out,
                "        /// A uniform buffer holding `params`.\n        pub fn params_buffer(device: &::wgpu::Device, params: &super::super::{m}::Params) -> ::wgpu::Buffer {{\n            use ::wgpu::util::DeviceExt as _;\n            device.create_buffer_init(&::wgpu::util::BufferInitDescriptor {{ label: Some({}), contents: ::bytemuck::bytes_of(params), usage: ::wgpu::BufferUsages::UNIFORM | ::wgpu::BufferUsages::COPY_DST }})\n        }}",
                str_lit(&s.name)
            );
        }
        let _ = writeln!(out, "    }}");
    }
    let _ = writeln!(out, "    /// Each surface's `layout_entries`, in `super::SURFACES` order.");
    let _ = writeln!(
        out,
        "    pub const SURFACE_LAYOUT_ENTRIES: &[fn() -> ::std::vec::Vec<::wgpu::BindGroupLayoutEntry>] = &["
    );
    for s in &info.surfaces {
        let _ = writeln!(out, "        {}::layout_entries,", ident(&s.name));
    }
    let _ = writeln!(out, "    ];");
    let _ = writeln!(out, "}}");
}

fn scene_field(r: &ResourceInfo) -> (&'static str, &'static str) {
    match r {
        ResourceInfo::Scene => ("scene", "`sh_scene`: a uniform buffer of one `Scene` (32 bytes)."),
        ResourceInfo::Lights => ("lights", "`sh_lights`: a storage buffer of at least one `Light` (32 bytes each)."),
        ResourceInfo::PermTable => ("perm_table", "`sh_perm_table`: a uniform buffer of `super::PERM_TABLE_BYTES`."),
        _ => ("projectors", "`sh_projectors`: a uniform buffer of one 4x4 f32 matrix per name of `PROJECTORS`."),
    }
}
