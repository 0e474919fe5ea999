//! The WGSL back end (shade-wgsl) and `shadec compile`.
//!
//! - every example's WGSL is snapshotted (tests/snapshots/), and every module
//!   emitted here, for every entry kind, parses again with naga's WGSL front
//!   end and validates;
//! - compiling twice gives the same bytes;
//! - every target writes something plausible for one example;
//! - a generated corpus calls every overload of the built-in table once (the
//!   filtered forms through derivative expansion), and the hand-written
//!   programs in tests/data/wgsl/ cover the rest of the tree's nodes.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

use naga::valid::{Capabilities, ValidationFlags, Validator};
use shade_ir::builtins::{self, Lowering};
use shade_ir::{Node, Program, Type};
use shade_wgsl::{Code, Entry, Options, Target};

use crate::common::{check_path, check_text, rendered, root, shade_files};

const ENTRIES: [Entry; 3] = [Entry::None, Entry::Compute, Entry::Fragment];

fn program(path: &Path) -> Program {
    let checked = check_path(path);
    assert!(!checked.has_errors(), "{}:\n{}", path.display(), rendered(&checked));
    checked.program
}

fn compile(program: &Program, entry: Entry, target: Target) -> shade_wgsl::Output {
    let options = Options { surfaces: None, target, entry, ..Default::default() };
    shade_wgsl::compile(program, &options).unwrap_or_else(|e| panic!("{e}"))
}

fn wgsl(program: &Program, entry: Entry) -> String {
    match compile(program, entry, Target::Wgsl).code {
        Code::Text(t) => t,
        Code::Binary(_) => panic!("WGSL is text"),
    }
}

/// Parses WGSL with naga's front end and validates it.
fn reparse(text: &str, what: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(text)
        .unwrap_or_else(|e| panic!("{what}: emitted WGSL does not parse:\n{}", e.emit_to_string(text)));
    Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{what}: emitted WGSL does not validate:\n{}", e.emit_to_string(text)));
    module
}

#[test]
fn example_wgsl_snapshots() {
    insta::glob!("../examples/shaders", "*.shade", |path| {
        let text = wgsl(&program(path), Entry::None);
        insta::assert_snapshot!(text);
    });
}

#[test]
fn emitted_modules_parse_and_validate() {
    let mut files = shade_files("examples/shaders");
    files.extend(shade_files("tests/data/wgsl"));
    for path in files {
        let p = program(&path);
        for entry in ENTRIES {
            let text = wgsl(&p, entry);
            let module = reparse(&text, &format!("{} ({entry:?})", path.display()));
            let names: BTreeSet<&str> = module.functions.iter().filter_map(|(_, f)| f.name.as_deref()).collect();
            let out = compile(&p, entry, Target::Wgsl);
            for s in &out.surfaces {
                assert!(names.contains(s.function.as_str()), "{}: no function `{}`", path.display(), s.function);
                if entry != Entry::None {
                    let ep = s.entry_point.as_deref().expect("an entry point");
                    assert!(module.entry_points.iter().any(|e| e.name == ep), "no entry point `{ep}`");
                }
            }
        }
    }
}

#[test]
fn compiling_twice_gives_the_same_bytes() {
    for path in shade_files("examples/shaders").iter().chain(shade_files("tests/data/wgsl").iter()) {
        let p = program(path);
        for target in [Target::Wgsl, Target::SpirV, Target::Msl, Target::Hlsl] {
            let a = compile(&p, Entry::Compute, target).code;
            let b = compile(&program(path), Entry::Compute, target).code;
            assert!(a == b, "{} ({target:?}): two compilations differ", path.display());
        }
    }
}

/// `surface_bytes` is, per surface, the size of the WGSL module that holds
/// that surface alone, whatever the module it was asked for holds.
#[test]
fn surface_bytes_are_those_of_each_surface_alone() {
    let mut several = 0;
    for path in shade_files("examples/shaders").iter().chain(shade_files("tests/data/wgsl").iter()) {
        let p = program(path);
        if p.surfaces.is_empty() {
            continue;
        }
        several += usize::from(p.surfaces.len() > 1);
        for target in [Target::Wgsl, Target::SpirV] {
            let options = Options { entry: Entry::Compute, target, ..Default::default() };
            let sizes = shade_wgsl::surface_bytes(&p, &options).unwrap();
            assert_eq!(sizes.len(), p.surfaces.len());
            for (t, size) in p.surfaces.iter().zip(&sizes) {
                let alone = Options { surfaces: Some(vec![t.name.clone()]), target: Target::Wgsl, ..options.clone() };
                let code = shade_wgsl::compile(&p, &alone).unwrap().code;
                assert_eq!(*size, code.as_bytes().len(), "{}: `{}`", path.display(), t.name);
            }
        }
    }
    assert!(several > 0, "a file with several surfaces is among the examples");
}

#[test]
fn every_target_writes_output() {
    let p = program(&root().join("examples/shaders/bricks.shade"));
    for target in Target::ALL {
        for entry in ENTRIES {
            let out = compile(&p, entry, target);
            let bytes = out.code.as_bytes();
            assert!(bytes.len() > 1000, "{target:?} {entry:?}: {} bytes", bytes.len());
            let text = out.code.text().unwrap_or("");
            match target {
                Target::Wgsl => assert!(text.contains("fn shade_bricks(")),
                Target::SpirV => {
                    assert_eq!(&bytes[..4], &0x0723_0203u32.to_le_bytes(), "SPIR-V magic number");
                    assert_eq!(bytes.len() % 4, 0);
                }
                Target::Glsl => assert!(text.starts_with("#version 450"), "{}", &text[..60]),
                Target::Msl => assert!(text.contains("metal_stdlib")),
                Target::Hlsl => assert!(text.contains("shade_bricks")),
            }
        }
    }
    // GLSL holds one entry point: one surface at a time.
    let two = program(&root().join("tests/data/wgsl/control.shade"));
    let err = shade_wgsl::compile(&two, &Options { target: Target::Glsl, ..Default::default() }).unwrap_err();
    assert!(err.to_string().contains("choose one surface"), "{err}");
    let one = Options {
        surfaces: Some(vec!["layer2".into()]),
        target: Target::Glsl,
        entry: Entry::Fragment,
        ..Default::default()
    };
    assert!(shade_wgsl::compile(&two, &one).is_ok());
}

#[test]
fn interface_layout_and_bindings() {
    let p = program(&root().join("examples/shaders/marble.shade"));
    let out = compile(&p, Entry::Compute, Target::Wgsl);
    let s = &out.surfaces[0];
    let layout: Vec<(&str, u32)> = s.params.iter().map(|l| (l.name.as_str(), l.offset)).collect();
    assert_eq!(layout, [("stone", 0), ("cloud", 16), ("vein", 32), ("scale", 44), ("gain", 48), ("octaves", 52)]);
    assert_eq!(s.params_size, 64);
    let bindings: Vec<(u32, u32, &str)> = out.bindings.iter().map(|b| (b.group, b.binding, b.name.as_str())).collect();
    assert_eq!(
        bindings,
        [(0, 0, "sh_scene"), (0, 1, "sh_lights"), (1, 0, "params_marble"), (2, 0, "sh_inputs"), (2, 1, "sh_outputs")]
    );
    // The layouts the docs state, as naga computes them.
    let module = reparse(out.code.text().unwrap(), "marble");
    let offsets = |name: &str| -> Vec<u32> {
        let (_, ty) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).expect(name);
        match &ty.inner {
            naga::TypeInner::Struct { members, .. } => members.iter().map(|m| m.offset).collect(),
            _ => panic!("{name} is not a struct"),
        }
    };
    assert_eq!(offsets("ShadeInput"), [0, 16, 32, 48, 64, 80, 96, 112, 124, 128, 144, 160, 168, 176, 192, 204]);
    assert_eq!(offsets("Scene"), [0, 12, 16, 28]);
    assert_eq!(offsets("Light"), [0, 16]);
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let size = |name: &str| {
        let (h, _) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).expect(name);
        layouter[h].size
    };
    assert_eq!((size("ShadeInput"), size("Scene"), size("Light"), size("Params_marble")), (208, 32, 32, 64));

    // Textures read both ways get two bindings; projectors are shared by name.
    let p = program(&root().join("tests/data/wgsl/resources.shade"));
    let out = compile(&p, Entry::None, Target::Wgsl);
    let names: Vec<(u32, u32, &str)> = out.bindings.iter().map(|b| (b.group, b.binding, b.name.as_str())).collect();
    assert_eq!(
        names,
        [
            (0, 0, "sh_scene"),
            (0, 1, "sh_lights"),
            (0, 2, "sh_projectors"),
            (1, 0, "tex_slide"),
            (1, 1, "tex_slide_linear"),
            (1, 2, "tex_normals"),
            (1, 3, "tex_normals_linear"),
            (1, 4, "tex_second_slide"),
        ]
    );
    let proj = out.bindings.iter().find(|b| b.name == "sh_projectors").unwrap();
    assert_eq!(proj.resource, shade_wgsl::Resource::Projectors(vec!["left".into(), "right".into()]));
}

/// An argument of type `ty` for a call in the generated corpus: a parameter
/// of the surface, or a literal for the static types.
fn argument(ty: Type, k: usize, params: &mut Vec<String>) -> String {
    let name = format!("a{k}");
    let decl = match ty {
        Type::Bool => format!("bool {name} = true"),
        Type::Int => format!("int {name} = 3"),
        Type::Float => format!("float {name} = 0.37"),
        Type::Vec2 => format!("vec2 {name} = vec2(0.3, 0.6)"),
        Type::Vec3 => format!("vec3 {name} = vec3(0.3, 0.6, 0.9)"),
        Type::Vec4 => format!("vec4 {name} = vec4(0.3, 0.6, 0.9, 1.2)"),
        Type::Color => format!("color {name} = color(0.3, 0.6, 0.9)"),
        Type::Texture => format!("texture {name} = \"../examples/textures/slide.png\""),
        Type::Material => return format!("phong(kd: color(0.{k}))"),
        Type::Wrap => return "mirror".into(),
        Type::Str => return "\"slide\"".into(),
    };
    params.push(decl);
    name
}

/// A material made of a value of type `ty`.
fn as_material(e: &str, ty: Type) -> String {
    match ty {
        Type::Material => e.to_string(),
        Type::Float => format!("emission(color({e}))"),
        Type::Int => format!("emission(color(float({e})))"),
        Type::Vec2 => format!("emission(color(vec3({e}, 0.0)))"),
        Type::Vec3 => format!("emission(color({e}))"),
        Type::Vec4 => format!("emission(color(({e}).xyz))"),
        Type::Color => format!("emission({e})"),
        other => panic!("no material from {other}"),
    }
}

/// One surface per callable overload of the built-in table.
pub(crate) fn corpus() -> String {
    let mut text = String::new();
    for (n, o) in builtins::table().iter().enumerate() {
        if o.lowering == Lowering::Internal {
            continue;
        }
        let mut params = Vec::new();
        let mut args = Vec::new();
        let explicit: Vec<_> = o.params.iter().filter(|p| !p.implicit).collect();
        let variadic = o.lowering == Lowering::Variadic;
        for (k, p) in explicit.iter().enumerate() {
            let a = argument(p.ty, k, &mut params);
            args.push(a);
        }
        if variadic {
            // Two more knots than the minimum.
            for k in explicit.len()..explicit.len() + 2 {
                let a = argument(explicit[1].ty, k, &mut params);
                args.push(a);
            }
        }
        let call = format!("{}({})", o.name, args.join(", "));
        text.push_str(&format!(
            "surface o{n}({}) {{\n    return {};\n}}\n\n",
            params.join(", "),
            as_material(&call, o.ret)
        ));
    }
    // The operators that lower to internal overloads: material algebra
    // (`add_material`, `scale_material`).
    text.push_str(
        "surface material_algebra(float w = 0.5) {\n    \
         return phong(kd: color(0.5)) + w * emission(color(P)) * color(1.0, 0.5, 0.25);\n}\n\n",
    );
    text
}

#[test]
fn every_builtin_overload_compiles() {
    let text = corpus();
    let checked = check_text(&text);
    assert!(!checked.has_errors(), "{}\n{text}", rendered(&checked));
    let program = &checked.program;
    let table = builtins::table();
    // Which overloads the trees call, before and after expansion.
    let mut seen = vec![false; table.len()];
    for tree in &program.surfaces {
        for e in [tree.clone(), shade_ir::deriv::expand(tree)] {
            for node in &e.nodes {
                if let Some((op, args)) = node.builtin() {
                    let tys: Vec<Type> = args.iter().map(|a| e.ty(*a)).collect();
                    let found = match node {
                        Node::Filtered(..) => builtins::find_filtered(op, &tys),
                        _ => builtins::find(op, &tys),
                    };
                    if let Some(o) = found {
                        let k = table.iter().position(|x| std::ptr::eq(x, o)).unwrap();
                        seen[k] = true;
                    }
                }
            }
        }
    }
    let missing: Vec<String> = table
        .iter()
        .zip(&seen)
        .filter(|(o, s)| !**s && !matches!(o.lowering, Lowering::CheckerMix | Lowering::Layer))
        .map(|(o, _)| o.signature())
        .collect();
    assert!(missing.is_empty(), "overloads no tree calls: {missing:#?}");
    for entry in ENTRIES {
        let text = wgsl(program, entry);
        reparse(&text, &format!("corpus ({entry:?})"));
    }
    // Every surface alone, too (pruning keeps what each one needs).
    for tree in &program.surfaces {
        let options = Options { surfaces: Some(vec![tree.name.clone()]), ..Default::default() };
        let out = shade_wgsl::compile(program, &options).unwrap_or_else(|e| panic!("{e}"));
        reparse(out.code.text().unwrap(), &tree.name);
    }
}

#[test]
fn only_the_needed_builtins_are_emitted() {
    let checked = check_text("surface flat(color c = color(0.5)) { return emission(c); }");
    let out = compile(&checked.program, Entry::None, Target::Wgsl);
    let text = out.code.text().unwrap();
    assert_eq!(out.surfaces[0].functions, 0);
    assert!(!text.contains("fn sh_"), "{text}");
    assert!(!text.contains("sh_lights"), "{text}");
    let checked = check_text("surface n(float s = 2.0) { return emission(color(noise(P * s))); }");
    let text = wgsl(&checked.program, Entry::None);
    assert!(text.contains("fn sh_noise3d(") && text.contains("SH_PERM"), "{text}");
    assert!(!text.contains("sh_noise4d") && !text.contains("sh_phong") && !text.contains("sh_tex_"), "{text}");
}

#[test]
fn a_uniform_permutation_table_is_bound_and_holds_perlins_table() {
    let layout = shade_wgsl::Layout { perm_table: shade_wgsl::PermTable::Uniform, ..Default::default() };
    let options = Options { layout, entry: Entry::Compute, ..Default::default() };
    // Perlin's table, from the interpreter's kernels: the one the CPU uses.
    let want: Vec<u8> =
        shade_eval::kernels::noise::PERMUTATION.iter().flat_map(|&p| u32::from(p).to_le_bytes()).collect();
    assert_eq!(shade_wgsl::perm_table_bytes(), want);
    let checked = check_text("surface n(float s = 2.0) { return emission(color(fbm(P * s, 3))); }");
    let out = shade_wgsl::compile(&checked.program, &options).unwrap_or_else(|e| panic!("{e}"));
    let text = out.code.text().unwrap();
    assert!(!text.contains("SH_PERM") && text.contains("sh_perm_table"), "{text}");
    reparse(text, "n");
    let table: Vec<&shade_wgsl::Binding> =
        out.bindings.iter().filter(|b| b.resource == shade_wgsl::Resource::PermTable).collect();
    assert_eq!(table.len(), 1);
    assert_eq!((table[0].group, table[0].binding, table[0].name.as_str()), (0, 3, "sh_perm_table"));
    assert!(out.surfaces[0].bindings.iter().any(|b| b.resource == shade_wgsl::Resource::PermTable));
    // Moved with the scene group; absent where nothing reads noise.
    let moved = Options { layout: shade_wgsl::Layout { scene_group: 3, ..options.layout.clone() }, ..options.clone() };
    let out = shade_wgsl::compile(&checked.program, &moved).unwrap_or_else(|e| panic!("{e}"));
    assert!(out.bindings.iter().any(|b| b.resource == shade_wgsl::Resource::PermTable && b.group == 3));
    let flat = check_text("surface f(color c = color(0.5)) { return emission(c); }");
    let out = shade_wgsl::compile(&flat.program, &options).unwrap_or_else(|e| panic!("{e}"));
    assert!(out.bindings.iter().all(|b| b.resource != shade_wgsl::Resource::PermTable));
}

#[test]
fn the_library_items_instantiate_and_validate() {
    // Every item for every type it is written for, in one module.
    let keys: BTreeSet<shade_wgsl::library::Key> = shade_wgsl::library::all_keys()
        .into_iter()
        .filter(|k| shade_wgsl::library::closure(&BTreeSet::from([k.clone()])).is_ok())
        .collect();
    assert!(keys.len() > 100, "{} keys", keys.len());
    let (text, functions) = shade_wgsl::library::closure(&keys).unwrap();
    assert!(functions > 100);
    reparse(&text, "the whole library");
}

#[test]
fn deep_trees_compile_without_deep_recursion() {
    // A 20000-term sum: each node is used once, so without `let`s every
    // writer would recurse 20000 deep.
    let mut text = String::from("surface deep(float s = 0.5) {\n    float x = s;\n");
    for _ in 0..20000 {
        text.push_str("    x = x * 0.999 + s;\n");
    }
    text.push_str("    return emission(color(x));\n}\n");
    let checked = check_text(&text);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    let handle = std::thread::Builder::new()
        .stack_size(1 << 20)
        .spawn(move || {
            let out = compile(&checked.program, Entry::Compute, Target::Wgsl);
            let text = out.code.text().unwrap().to_string();
            for target in [Target::SpirV, Target::Msl, Target::Hlsl, Target::Glsl] {
                let options = Options { surfaces: None, target, entry: Entry::Compute, ..Default::default() };
                shade_wgsl::compile(&checked.program, &options).unwrap();
            }
            text
        })
        .unwrap();
    let text = handle.join().expect("no stack overflow");
    let deepest = text.lines().map(|l| l.matches('(').count()).max().unwrap_or(0);
    assert!(deepest < 40, "a line nests {deepest} deep");
}

#[test]
fn unknown_surface_is_a_user_error() {
    let p = program(&root().join("examples/shaders/marble.shade"));
    let err =
        shade_wgsl::compile(&p, &Options { surfaces: Some(vec!["nope".into()]), ..Default::default() }).unwrap_err();
    assert_eq!(err.to_string(), "no surface `nope` (it has: marble)");
}

#[test]
fn internal_errors_say_so() {
    let e = shade_wgsl::Error::Internal { surface: Some("s".into()), message: "naga rejects it".into() };
    let text = e.to_string();
    assert!(text.starts_with("internal compiler error in surface `s`"), "{text}");
    assert!(text.contains("please report it"), "{text}");
}

fn shadec(args: &[&str]) -> (i32, Vec<u8>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shadec")).args(args).current_dir(root()).output().expect("run shadec");
    (out.status.code().unwrap_or(-1), out.stdout, String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn cli_compile() {
    let marble = "examples/shaders/marble.shade";
    let (code, out, err) = shadec(&["compile", marble]);
    assert_eq!(code, 0, "{err}");
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("fn shade_marble("));
    // -o - is stdout; --stats goes to stderr.
    let (code, out2, err) = shadec(&["compile", marble, "-o", "-", "--stats"]);
    assert_eq!(code, 0);
    assert_eq!(String::from_utf8(out2).unwrap(), text);
    assert!(err.starts_with("marble: 32 nodes, ") && err.contains("built-in functions, 3 bindings, "), "{err}");
    // -o FILE.
    let dir = std::env::temp_dir().join(format!("shadec-wgsl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("marble.spv");
    let (code, out, err) =
        shadec(&["compile", marble, "--target", "spirv", "--entry", "compute", "-o", file.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.is_empty());
    assert_eq!(&std::fs::read(&file).unwrap()[..4], &0x0723_0203u32.to_le_bytes());
    let _ = std::fs::remove_dir_all(&dir);
    // --set fixes a parameter: it is folded into the code and leaves the
    // uniform block; the others keep their layout rules.
    let (code, out, err) =
        shadec(&["compile", marble, "--set", "scale=4", "--set", "stone=0.5,0.25,1", "--set", "octaves=3", "--stats"]);
    assert_eq!(code, 0, "{err}");
    let text = String::from_utf8(out).unwrap();
    assert!(!text.contains("params_marble.scale") && !text.contains("params_marble.stone"), "{text}");
    assert!(text.contains("params_marble.cloud: vec3<f32> at byte 0 = "), "{text}");
    assert!(err.contains("6 -> 3 uniform parameters"), "{err}");
    let (code, _, err) = shadec(&["compile", marble, "--set", "octaves=2.5"]);
    assert_eq!(code, 2);
    assert!(err.contains("`octaves` is an `int`: `2.5` is not an int"), "{err}");
    let (code, _, err) = shadec(&["compile", marble, "--set", "stone=1,2"]);
    assert_eq!(code, 2);
    assert!(err.contains("expected 3 components, found 2"), "{err}");
    let (code, _, err) = shadec(&["compile", marble, "--set", "nope=1"]);
    assert_eq!(code, 2);
    assert!(err.contains("no parameter `nope` (there are: cloud, gain, octaves, scale, stone, vein)"), "{err}");
    let (code, _, err) = shadec(&["compile", marble, "--set", "scal=1"]);
    assert_eq!(code, 2);
    assert!(err.contains("no parameter `scal`: did you mean `scale`?"), "{err}");
    let (code, _, err) = shadec(&["compile", marble, "--surface", "nope"]);
    assert_eq!(code, 2);
    assert!(err.contains("no surface `nope`"), "{err}");
    // Errors in the file are reported exactly as `shadec check` reports them.
    let bad = "tests/data/bad/color_plus_vec3.shade";
    let (code, _, check_err) = shadec(&["check", "--color", "never", bad]);
    assert_eq!(code, 1);
    let (code, out, err) = shadec(&["compile", "--color", "never", bad]);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    assert!(check_err.starts_with(&err), "check:\n{check_err}\ncompile:\n{err}");
    let (code, _, err) = shadec(&["compile", "no/such/file.shade"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read"), "{err}");
}

/// `A -> B` pairs of a `--stats` line, by the word that follows them.
fn before_after(stats: &str, what: &str) -> (usize, usize) {
    let at = stats.find(what).unwrap_or_else(|| panic!("no `{what}` in {stats}"));
    let head = stats[..at].trim_end();
    let pair = head.rsplit(", ").next().unwrap().rsplit(": ").next().unwrap();
    let (a, b) = pair.split_once(" -> ").unwrap_or_else(|| panic!("no pair before `{what}` in {stats}"));
    (a.trim().parse().unwrap(), b.trim().parse().unwrap())
}

#[test]
fn compile_for_a_scene() {
    let bricks = "examples/shaders/bricks.shade";
    // A scene whose objects set dust to 0: the dust layer and every noise
    // function are left out.
    let (code, out, err) = shadec(&["compile", bricks, "--scene", "tests/data/scenes/bricks_no_dust.toml", "--stats"]);
    assert_eq!(code, 0, "{err}");
    let text = String::from_utf8(out).unwrap();
    reparse(&text, "bricks for bricks_no_dust");
    assert!(!text.contains("noise") && !text.contains("SH_PERM"), "noise code left in:\n{text}");
    let (nodes, funcs) = (before_after(&err, " nodes"), before_after(&err, " built-in functions"));
    assert!(nodes.1 < nodes.0 && funcs.1 < funcs.0, "{err}");
    let (plain_code, plain, _) = shadec(&["compile", bricks]);
    assert_eq!(plain_code, 0);
    assert!(String::from_utf8(plain).unwrap().contains("fn sh_noise3d("));
    // The gallery scene: parameters on which the three objects agree are
    // folded, the others stay uniforms.
    let (code, _, err) = shadec(&["compile", bricks, "--scene", "examples/scenes/bricks.toml", "--stats"]);
    assert_eq!(code, 0, "{err}");
    let params = before_after(&err, " uniform parameters");
    assert_eq!(params, (6, 3), "{err}");
    // Corona's fbm is clamped to the octaves the scene's footprints resolve.
    let (code, _, err) =
        shadec(&["compile", "examples/shaders/corona.shade", "--scene", "examples/scenes/corona.toml", "--stats"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("corona: 1 fbm call(s) clamped to the octaves"), "{err}");
    // A scene that wears nothing of the file.
    let (code, _, err) =
        shadec(&["compile", "examples/shaders/marble.shade", "--scene", "examples/scenes/bricks.toml"]);
    assert_eq!(code, 1);
    assert!(err.contains("wears a surface of"), "{err}");
    // A fixed value that makes a constant infinite is the user's error (E0701).
    let (code, _, err) = shadec(&["compile", "--color", "never", "tests/data/wgsl/overflow.shade", "--set", "k=1e30"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("E0701"), "{err}");
}
