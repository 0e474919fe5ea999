//! `Options::layout` (groups, first binding, name prefix) and the naga_oil
//! composable form (`Options::import_path`), on every example surface.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use naga::valid::{Capabilities, ValidationFlags, Validator};
use shade_ir::Program;
use shade_wgsl::{Entry, Layout, Options, Resource, compile};

fn examples() -> Vec<PathBuf> {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/shaders"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("examples/shaders")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "shade"))
        .collect();
    files.sort();
    files
}

fn program(path: &Path) -> Program {
    let text = std::fs::read_to_string(path).expect("example");
    let checked = shade_check::check_source("example.shade", path, text, &mut shade_check::FsLoader);
    assert!(!checked.has_errors(), "{} has errors", path.display());
    checked.program
}

fn marble() -> Program {
    program(&Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/shaders/marble.shade")))
}

fn validate(text: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(text).unwrap_or_else(|e| panic!("{}", e.emit_to_string(text)));
    Validator::new(ValidationFlags::all(), Capabilities::default()).validate(&module).expect("validates");
    module
}

#[test]
fn groups_and_first_binding_move_every_resource() {
    let layout =
        Layout { scene_group: 3, surface_group: 2, entry_group: 4, first_surface_binding: 5, ..Default::default() };
    for entry in [Entry::Fragment, Entry::Compute] {
        let plain = compile(&marble(), &Options { entry, ..Default::default() }).expect("compiles");
        let moved =
            compile(&marble(), &Options { entry, layout: layout.clone(), ..Default::default() }).expect("compiles");
        let module = validate(moved.code.text().expect("wgsl"));
        assert_eq!(plain.bindings.len(), moved.bindings.len());
        let by_name = |v: &[shade_wgsl::Binding]| {
            let mut v = v.to_vec();
            v.sort_by(|a, b| a.name.cmp(&b.name));
            v
        };
        for (a, b) in by_name(&plain.bindings).iter().zip(&by_name(&moved.bindings)) {
            assert_eq!(b.group, layout.group_of(a.group));
            let shift = if a.group == shade_wgsl::GROUP_SURFACE { 5 } else { 0 };
            assert_eq!(b.binding, a.binding + shift, "{}", a.name);
            assert_eq!(a.name, b.name);
            // The module's variable sits where the binding list says.
            let var = module.global_variables.iter().find(|(_, v)| v.name.as_deref() == Some(&b.name)).expect("var").1;
            let rb = var.binding.as_ref().expect("bound");
            assert_eq!((rb.group, rb.binding), (b.group, b.binding), "{}", b.name);
        }
        let params = moved.surfaces[0].bindings.iter().find(|b| matches!(b.resource, Resource::Params { .. }));
        assert_eq!(params.map(|b| (b.group, b.binding)), Some((2, 5)));
    }
}

#[test]
fn the_default_layout_is_the_documented_one() {
    let a = compile(&marble(), &Options { entry: Entry::Fragment, ..Default::default() }).expect("compiles");
    let b = compile(&marble(), &Options { entry: Entry::Fragment, layout: Layout::default(), ..Default::default() })
        .expect("compiles");
    assert_eq!(a.code, b.code);
    assert!(a.code.text().unwrap().contains("@group(1) @binding(0) \nvar<uniform> params_marble: Params_marble;"));
}

#[test]
fn a_prefix_goes_before_every_module_scope_name() {
    for path in examples() {
        let p = program(&path);
        let layout = Layout { prefix: "app_".into(), ..Default::default() };
        let out = compile(&p, &Options { entry: Entry::Fragment, layout, ..Default::default() }).expect("compiles");
        let text = out.code.text().expect("wgsl");
        let module = validate(text);
        let named = module
            .types
            .iter()
            .filter_map(|(_, t)| t.name.clone())
            .chain(module.functions.iter().filter_map(|(_, f)| f.name.clone()))
            .chain(module.global_variables.iter().filter_map(|(_, v)| v.name.clone()))
            .chain(module.constants.iter().filter_map(|(_, c)| c.name.clone()))
            .chain(module.entry_points.iter().map(|e| e.name.clone()));
        for name in named {
            assert!(name.starts_with("app_"), "{}: `{name}` has no prefix", path.display());
        }
        for s in &out.surfaces {
            assert!(text.contains(&format!("fn {}(", s.function)), "{}", s.function);
            let ep = s.entry_point.as_deref().expect("entry");
            assert!(ep.starts_with("app_fs_"), "{ep}");
            assert!(module.entry_points.iter().any(|e| e.name == ep), "{ep}");
        }
        for b in &out.bindings {
            assert!(module.global_variables.iter().any(|(_, v)| v.name.as_deref() == Some(&b.name)), "{}", b.name);
        }
    }
}

#[test]
fn bad_layouts_are_errors() {
    let p = marble();
    let bad = |layout: Layout| compile(&p, &Options { layout, ..Default::default() }).unwrap_err().to_string();
    // marble uses phong: sh_scene and sh_lights are bindings 0 and 1 of the scene group.
    let e = bad(Layout { scene_group: 1, surface_group: 1, ..Default::default() });
    assert_eq!(
        e,
        "`sh_scene` and `params_marble` would both be @group(1) @binding(0): choose other groups or a first surface binding"
    );
    let ok = compile(
        &p,
        &Options {
            layout: Layout { scene_group: 1, first_surface_binding: 3, ..Default::default() },
            ..Default::default()
        },
    );
    assert!(ok.is_ok());
    assert!(bad(Layout { prefix: "1x".into(), ..Default::default() }).contains("not a WGSL identifier"));
    assert!(bad(Layout { prefix: "a-b".into(), ..Default::default() }).contains("not a WGSL identifier"));
    assert!(bad(Layout { prefix: "__x".into(), ..Default::default() }).contains("reserves"));
    let e = compile(&p, &Options { import_path: Some("a::1b".into()), ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains("import path `a::1b`"), "{e}");
    let e = compile(&p, &Options { import_path: Some("a".into()), entry: Entry::Fragment, ..Default::default() })
        .unwrap_err();
    assert!(e.to_string().contains("no entry points"), "{e}");
}

/// The composable form of a file: `#define_import_path`, then a module
/// with no entry points that naga validates on its own.
fn composable(path: &Path, import_path: &str) -> (Program, String) {
    let p = program(path);
    let out = compile(&p, &Options { import_path: Some(import_path.into()), ..Default::default() }).expect("compiles");
    let text = out.code.text().expect("wgsl").to_string();
    let first = format!("#define_import_path {import_path}\n");
    assert!(text.starts_with(&first), "{}", &text[..80.min(text.len())]);
    let module = validate(&text[first.len()..]);
    assert!(module.entry_points.is_empty());
    (p, text)
}

/// Every example, as a naga_oil module, imported by a host fragment shader
/// of its own that calls each of its surfaces; the composed module
/// validates.
#[test]
fn every_example_composes_with_naga_oil() {
    use naga_oil::compose::{ComposableModuleDescriptor, Composer, NagaModuleDescriptor, ShaderLanguage, ShaderType};
    for path in examples() {
        let stem = path.file_stem().unwrap().to_string_lossy().replace('-', "_");
        let import_path = format!("shade::{stem}");
        let (p, text) = composable(&path, &import_path);
        let mut composer = Composer::default();
        let added = composer.add_composable_module(ComposableModuleDescriptor {
            source: &text,
            file_path: &format!("{stem}.wgsl"),
            language: ShaderLanguage::Wgsl,
            as_name: None,
            additional_imports: &[],
            shader_defs: HashMap::new(),
        });
        if let Err(e) = added {
            panic!("{}: {}", path.display(), e.emit_to_string(&composer));
        }
        let functions: Vec<String> =
            p.surfaces.iter().map(|s| shade_wgsl::written_name(&format!("shade_{}", s.name))).collect();
        let mut host = format!("#import {import_path}::{{ShadeInput, {}}}\n\n", functions.join(", "));
        host.push_str(
            "@fragment\nfn main(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>) -> @location(0) vec4<f32> {\n\
             \x20   var input: ShadeInput;\n    input.P = p;\n    input.Po = p;\n    input.N = n;\n    input.Ng = n;\n\
             \x20   input.I = vec3<f32>(0.0, 0.0, -1.0);\n    input.visible = 0xffffffffu;\n\
             \x20   var sum = vec4<f32>(0.0);\n",
        );
        for f in &functions {
            host.push_str(&format!("    sum += {f}(input);\n"));
        }
        host.push_str("    return sum;\n}\n");
        let module = composer
            .make_naga_module(NagaModuleDescriptor {
                source: &host,
                file_path: "host.wgsl",
                shader_type: ShaderType::Wgsl,
                shader_defs: HashMap::new(),
                additional_imports: &[],
            })
            .unwrap_or_else(|e| panic!("{}: {}\n{host}", path.display(), e.emit_to_string(&composer)));
        Validator::new(ValidationFlags::all(), Capabilities::default())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
        assert_eq!(module.entry_points.len(), 1);
    }
}

/// Every example surface in one program, renamed apart.
fn every_surface() -> Program {
    let mut surfaces = Vec::new();
    for path in examples() {
        for mut t in program(&path).surfaces {
            t.name = format!("s{}_{}", surfaces.len(), t.name);
            surfaces.push(t);
        }
    }
    Program { surfaces }
}

#[test]
fn packed_parameters_are_one_uniform_block() {
    let p = every_surface();
    let layout = Layout { params: shade_wgsl::ParamBlocks::Packed, first_surface_binding: 2, ..Default::default() };
    for entry in [Entry::None, Entry::Fragment, Entry::Compute] {
        let plain = compile(&p, &Options { entry, ..Default::default() }).expect("compiles");
        let packed = compile(&p, &Options { entry, layout: layout.clone(), ..Default::default() }).expect("compiles");
        let text = packed.code.text().expect("wgsl");
        let module = validate(text);
        let per_surface = plain.bindings.iter().filter(|b| matches!(b.resource, Resource::Params { .. })).count();
        assert!(per_surface > 12, "the examples have {per_surface} surfaces with parameters");
        let uniforms: Vec<_> = packed
            .bindings
            .iter()
            .filter(|b| matches!(b.resource, Resource::Params { .. } | Resource::ParamBlocks { .. }))
            .collect();
        assert_eq!(uniforms.len(), 1, "{uniforms:?}");
        let b = uniforms[0];
        assert_eq!((b.group, b.binding, b.name.as_str()), (shade_wgsl::GROUP_SURFACE, 2, "sh_params"));
        let Resource::ParamBlocks { blocks, size } = &b.resource else { panic!("{b:?}") };
        assert_eq!(blocks.len(), per_surface);
        // The blocks are in order, 16-aligned, apart, and inside the buffer.
        let mut end = 0;
        for blk in blocks {
            assert_eq!(blk.offset % 16, 0, "{blk:?}");
            assert!(blk.offset >= end, "{blk:?} overlaps the block before");
            end = blk.offset + blk.size;
        }
        assert!(end <= *size && size % 16 == 0);
        // naga lays the struct out at the same offsets.
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).expect("layout");
        let (h, t) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("Params")).expect("Params");
        assert_eq!(layouter[h].size, *size);
        let naga::TypeInner::Struct { members, .. } = &t.inner else { panic!("not a struct") };
        let offsets: Vec<u32> = members.iter().map(|m| m.offset).collect();
        assert_eq!(offsets, blocks.iter().map(|b| b.offset).collect::<Vec<_>>());
        // Each surface keeps its block's layout, reads the one binding, and
        // the textures follow it.
        for (a, s) in plain.surfaces.iter().zip(&packed.surfaces) {
            assert_eq!(a.params, s.params, "{}", s.name);
            assert_eq!(a.params_size, s.params_size, "{}", s.name);
            let reads = s.bindings.iter().any(|x| x.name == "sh_params");
            assert_eq!(reads, !s.params.is_empty(), "{}", s.name);
        }
        let textures = |o: &shade_wgsl::Output| {
            o.bindings.iter().filter(|b| matches!(b.resource, Resource::Texture { .. })).count()
        };
        assert_eq!(textures(&packed), textures(&plain));
        assert!(packed.bindings.iter().all(|x| x.group != shade_wgsl::GROUP_SURFACE || x.binding >= 2));
        assert!(text.contains(&format!("//   sh_params.{}.", blocks[1].member)), "the header names the member");
    }
}

#[test]
fn packed_parameters_take_the_prefix() {
    let layout = Layout { params: shade_wgsl::ParamBlocks::Packed, prefix: "app_".into(), ..Default::default() };
    let out = compile(&marble(), &Options { layout, ..Default::default() }).expect("compiles");
    let text = out.code.text().expect("wgsl");
    validate(text);
    assert!(text.contains("var<uniform> app_sh_params: app_Params;"), "{text:.2000}");
    let b = out.bindings.iter().find(|b| matches!(b.resource, Resource::ParamBlocks { .. })).expect("packed");
    assert_eq!((b.name.as_str(), b.group, b.binding), ("app_sh_params", shade_wgsl::GROUP_SURFACE, 0));
}
