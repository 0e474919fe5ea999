//! Shade trees to naga IR: the library items a module needs, its resource
//! variables, one function per surface and the entry points.

use std::collections::{BTreeMap, BTreeSet};
use std::num::NonZeroU32;

use naga::{
    AddressSpace, ArraySize, BinaryOperator, Block, Expression, Function, FunctionArgument, FunctionResult,
    GlobalVariable, Handle, Literal, MathFunction, Module, ResourceBinding, ScalarKind, Span, Statement, StructMember,
    SwizzleComponent, TypeInner, UnaryOperator, VectorSize,
};
use shade_ir::{BinaryOp, Constant, Global, Node, Op, ShadeTree, Type, UnaryOp, Wrap};

use crate::library::{self, Key};
use crate::{
    Binding, Entry, Error, Footprint, Layout, ParamBlock, ParamBlocks, ParamLayout, PermTable, Resource, SurfaceStats,
    internal, written_name,
};

/// Scene-wide resources: `sh_scene` (binding 0), `sh_lights` (1),
/// `sh_projectors` (2), `sh_perm_table` (3, with [`PermTable::Uniform`]).
pub const GROUP_SCENE: u32 = 0;
/// Each surface's uniform block and textures, numbered on across surfaces.
pub const GROUP_SURFACE: u32 = 1;
/// The compute entry points' `sh_inputs` (0) and `sh_outputs` (1).
pub const GROUP_ENTRY: u32 = 2;

/// Expressions deeper than this are given a `let` of their own, so naga's
/// writers (which recurse over inlined expressions) never recurse deeply.
const MAX_INLINE_DEPTH: u32 = 8;

pub struct Built {
    pub module: Module,
    pub stats: Vec<SurfaceStats>,
    pub bindings: Vec<Binding>,
    /// A comment for the top of the WGSL text.
    pub header: String,
}

mod layout;
mod node;
mod plan;

use layout::*;
use node::*;
use plan::*;

/// Builds the module for the expanded, verified `trees`.
pub fn build(trees: &[ShadeTree], entry: Entry, footprint: Footprint, layout: &Layout) -> Result<Built, Error> {
    let all_needs: Vec<Needs> = trees.iter().map(needs).collect::<Result<_, _>>()?;
    // The fragment entries' shading-point helper and its library item.
    let (fragment_key, fragment_helper) = match footprint {
        Footprint::Derivatives => ("fragment", "sh_fragment_input"),
        Footprint::Zero => ("fragment_unfiltered", "sh_fragment_input_unfiltered"),
    };
    let mut keys: BTreeSet<Key> = BTreeSet::new();
    keys.insert(Key::plain("shade_input"));
    if entry == Entry::Fragment {
        keys.insert(Key::plain(fragment_key));
    }
    for n in &all_needs {
        keys.extend(n.keys.iter().cloned());
    }
    let replace: &[(&str, &str)] = match layout.perm_table {
        PermTable::Private => &[],
        PermTable::Uniform => &[library::PERM_UNIFORM],
    };
    let (text, _) = library::closure_with(&keys, replace).map_err(|m| internal(None, m))?;
    let mut module = naga::front::wgsl::parse_str(&text)
        .map_err(|e| internal(None, format!("the built-in library does not parse: {}", e.emit_to_string(&text))))?;
    let functions: BTreeMap<String, Handle<Function>> =
        module.functions.iter().filter_map(|(h, f)| f.name.clone().map(|n| (n, h))).collect();
    let shade_input = find_type(&module, "ShadeInput")?;

    let mut bindings: Vec<Binding> = Vec::new();
    let uses_scene = entry == Entry::Fragment || all_needs.iter().any(|n| n.phong);
    if uses_scene {
        bindings.push(Binding { group: GROUP_SCENE, binding: 0, name: "sh_scene".into(), resource: Resource::Scene });
    }
    if all_needs.iter().any(|n| n.phong) {
        bindings.push(Binding { group: GROUP_SCENE, binding: 1, name: "sh_lights".into(), resource: Resource::Lights });
    }
    let perm_table =
        (layout.perm_table == PermTable::Uniform && library::uses(&keys, library::PERM_UNIFORM.0)).then(|| Binding {
            group: GROUP_SCENE,
            binding: 3,
            name: "sh_perm_table".into(),
            resource: Resource::PermTable,
        });
    if let Some(b) = &perm_table {
        bindings.push(b.clone());
    }
    // Projectors, by name, in order of first use.
    let mut projector_names: Vec<String> = Vec::new();
    for (tree, n) in trees.iter().zip(&all_needs) {
        if n.project {
            for p in &tree.projectors {
                if !projector_names.contains(p) {
                    projector_names.push(p.clone());
                }
            }
        }
    }
    let projector_index: BTreeMap<String, u32> =
        projector_names.iter().enumerate().map(|(k, n)| (n.clone(), k as u32)).collect();
    let projectors = match NonZeroU32::new(projector_names.len() as u32) {
        None => None,
        Some(count) => {
            let m = ty(
                &mut module,
                TypeInner::Matrix { columns: VectorSize::Quad, rows: VectorSize::Quad, scalar: naga::Scalar::F32 },
            );
            let arr = ty(&mut module, TypeInner::Array { base: m, size: ArraySize::Constant(count), stride: 64 });
            bindings.push(Binding {
                group: GROUP_SCENE,
                binding: 2,
                name: "sh_projectors".into(),
                resource: Resource::Projectors(projector_names.clone()),
            });
            Some(global_var(&mut module, "sh_projectors".into(), AddressSpace::Uniform, GROUP_SCENE, 2, arr))
        }
    };
    let shared = Shared { functions, shade_input, projectors, projector_index };

    // Compute entry buffers.
    let entry_io = if entry == Entry::Compute {
        let inputs_ty = ty(&mut module, TypeInner::Array { base: shade_input, size: ArraySize::Dynamic, stride: 208 });
        let vec4 = ty(&mut module, TypeInner::Vector { size: VectorSize::Quad, scalar: naga::Scalar::F32 });
        let outputs_ty = ty(&mut module, TypeInner::Array { base: vec4, size: ArraySize::Dynamic, stride: 16 });
        let read = AddressSpace::Storage { access: naga::StorageAccess::LOAD };
        let rw = AddressSpace::Storage { access: naga::StorageAccess::LOAD | naga::StorageAccess::STORE };
        let inputs = global_var(&mut module, "sh_inputs".into(), read, GROUP_ENTRY, 0, inputs_ty);
        let outputs = global_var(&mut module, "sh_outputs".into(), rw, GROUP_ENTRY, 1, outputs_ty);
        Some((inputs, outputs))
    } else {
        None
    };

    let mut stats = Vec::new();
    let mut next_binding = 0u32;
    let mut packed = match layout.params {
        ParamBlocks::PerSurface => None,
        ParamBlocks::Packed => {
            let p = packed_blocks(&mut module, trees, next_binding);
            if let Some((_, b)) = &p.var {
                bindings.push(b.clone());
                next_binding += 1;
            }
            Some(p)
        }
    };
    let mut taken_names: BTreeSet<String> = BTreeSet::new();
    for (k, (tree, n)) in trees.iter().zip(&all_needs).enumerate() {
        let mut surface_bindings: Vec<Binding> = Vec::new();
        if n.phong || entry == Entry::Fragment {
            surface_bindings.push(bindings[0].clone());
        }
        if n.phong {
            surface_bindings.push(bindings[1].clone());
        }
        if let Some(b) = bindings.iter().find(|b| n.project && matches!(b.resource, Resource::Projectors(_))) {
            surface_bindings.push(b.clone());
        }
        if let Some(b) = perm_table.as_ref().filter(|_| library::uses(&n.keys, library::PERM_UNIFORM.0)) {
            surface_bindings.push(b.clone());
        }
        // The uniform block (its own, or its member of the packed one).
        let (layout, params_ty, params_size) = match &mut packed {
            Some(p) => p
                .blocks
                .get_mut(k)
                .and_then(Option::take)
                .ok_or_else(|| internal(Some(&tree.name), "its block was taken twice"))?,
            None => param_block(&mut module, tree),
        };
        let params = match (params_ty, &packed) {
            (None, _) => None,
            (Some(_), Some(p)) => {
                let (v, b) = p.var.as_ref().ok_or_else(|| internal(Some(&tree.name), "no packed uniform block"))?;
                surface_bindings.push(b.clone());
                Some((*v, p.member.get(k).copied().flatten()))
            }
            (Some(st), None) => {
                let name = format!("params_{}", tree.name);
                let b = Binding {
                    group: GROUP_SURFACE,
                    binding: next_binding,
                    name: written_name(&name),
                    resource: Resource::Params { surface: tree.name.clone(), size: params_size },
                };
                bindings.push(b.clone());
                surface_bindings.push(b);
                let v = global_var(&mut module, name, AddressSpace::Uniform, GROUP_SURFACE, next_binding, st);
                next_binding += 1;
                Some((v, None))
            }
        };
        // Textures, per slot and colour space.
        let tex_ty = ty(
            &mut module,
            TypeInner::Image {
                dim: naga::ImageDimension::D2,
                arrayed: false,
                class: naga::ImageClass::Sampled { kind: ScalarKind::Float, multi: false },
            },
        );
        let mut textures = Vec::new();
        for (slot, (info, usage)) in tree.textures.iter().zip(&n.textures).enumerate() {
            let mut pair = (None, None);
            for (linear, used) in [(false, usage.0), (true, usage.1)] {
                if !used {
                    continue;
                }
                let both = usage.0 && usage.1;
                let base =
                    if linear && both { format!("tex_{}_linear", info.name) } else { format!("tex_{}", info.name) };
                let name = if taken_names.contains(&written_name(&base)) {
                    base.replacen("tex_", &format!("tex_{}_", tree.name), 1)
                } else {
                    base
                };
                taken_names.insert(written_name(&name));
                let b = Binding {
                    group: GROUP_SURFACE,
                    binding: next_binding,
                    name: written_name(&name),
                    resource: Resource::Texture { surface: tree.name.clone(), slot, param: info.name.clone(), linear },
                };
                bindings.push(b.clone());
                surface_bindings.push(b);
                let v = global_var(&mut module, name, AddressSpace::Handle, GROUP_SURFACE, next_binding, tex_ty);
                next_binding += 1;
                if linear {
                    pair.1 = Some(v);
                } else {
                    pair.0 = Some(v);
                }
            }
            textures.push(pair);
        }
        let vars = SurfaceVars { params, textures };

        // The surface function.
        let fname = format!("shade_{}", tree.name);
        let vec4 = ty(&mut module, TypeInner::Vector { size: VectorSize::Quad, scalar: naga::Scalar::F32 });
        let f = Function {
            name: Some(fname.clone()),
            arguments: vec![FunctionArgument { name: Some("input".into()), ty: shared.shade_input, binding: None }],
            result: Some(FunctionResult { ty: vec4, binding: None }),
            ..Default::default()
        };
        let mut b = FnBuilder::new(f);
        let input = b.expr(Expression::FunctionArgument(0));
        let lowerer = Lowerer {
            module: &mut module,
            shared: &shared,
            vars: &vars,
            tree,
            needs: n,
            b,
            input,
            values: vec![None; tree.len()],
            globals: BTreeMap::new(),
            visible: None,
            matrices: BTreeMap::new(),
            depth: vec![0; tree.len()],
        };
        let function = lowerer.run()?;
        let fh = module.functions.append(function, Span::UNDEFINED);

        // Its entry point.
        let entry_point = match (entry, entry_io) {
            (Entry::Compute, Some((inputs, outputs))) => {
                surface_bindings.push(Binding {
                    group: GROUP_ENTRY,
                    binding: 0,
                    name: "sh_inputs".into(),
                    resource: Resource::Inputs,
                });
                surface_bindings.push(Binding {
                    group: GROUP_ENTRY,
                    binding: 1,
                    name: "sh_outputs".into(),
                    resource: Resource::Outputs,
                });
                Some(compute_entry(&mut module, &tree.name, fh, inputs, outputs))
            }
            (Entry::Fragment, _) => {
                let helper = shared
                    .functions
                    .get(fragment_helper)
                    .copied()
                    .ok_or_else(|| internal(None, format!("the library has no `{fragment_helper}`")))?;
                Some(fragment_entry(&mut module, &tree.name, fh, helper)?)
            }
            _ => None,
        };
        let functions = {
            let mut k = n.keys.clone();
            k.insert(Key::plain("shade_input"));
            if entry == Entry::Fragment {
                k.insert(Key::plain(fragment_key));
            }
            library::closure(&k).map_err(|m| internal(Some(&tree.name), m))?.1
        };
        stats.push(SurfaceStats {
            name: tree.name.clone(),
            function: written_name(&fname),
            entry_point: entry_point.map(|e| written_name(&e)),
            nodes: tree.len(),
            functions,
            bindings: surface_bindings,
            params: layout,
            params_size,
        });
    }
    if let Some((_, _)) = entry_io {
        bindings.push(Binding { group: GROUP_ENTRY, binding: 0, name: "sh_inputs".into(), resource: Resource::Inputs });
        bindings.push(Binding {
            group: GROUP_ENTRY,
            binding: 1,
            name: "sh_outputs".into(),
            resource: Resource::Outputs,
        });
    }
    apply_layout(&mut module, &mut bindings, &mut stats, layout)?;
    let mut header = String::from("// Generated by shadec; interface: docs/wgsl-interface.md.\n");
    for s in &stats {
        header.push_str(&format!("// surface {} -> {}\n", s.name, s.function));
        // The block's name and where it starts in its buffer.
        let block = s.bindings.iter().find_map(|b| match &b.resource {
            Resource::Params { .. } => Some((b.name.clone(), 0)),
            Resource::ParamBlocks { blocks, .. } => {
                blocks.iter().find(|p| p.surface == s.name).map(|p| (format!("{}.{}", b.name, p.member), p.offset))
            }
            _ => None,
        });
        for l in &s.params {
            let vals: Vec<String> = l.default.iter().map(|x| format!("{}", *x as f32)).collect();
            header.push_str(&format!(
                "//   {}.{}: {} at byte {} = {}\n",
                block.as_ref().map_or("", |b| b.0.as_str()),
                written_name(&shade_ir::field_name(&l.name)),
                l.wgsl_type,
                block.as_ref().map_or(0, |b| b.1) + l.offset,
                vals.join(", ")
            ));
        }
    }
    for b in &bindings {
        header.push_str(&format!(
            "// @group({}) @binding({}) {}: {}\n",
            b.group,
            b.binding,
            b.name,
            describe(&b.resource)
        ));
    }
    header.push('\n');
    Ok(Built { module, stats, bindings, header })
}

fn entry_point(name: String, stage: naga::ShaderStage, workgroup: [u32; 3], function: Function) -> naga::EntryPoint {
    naga::EntryPoint {
        name,
        stage,
        early_depth_test: None,
        workgroup_size: workgroup,
        workgroup_size_overrides: None,
        function,
        mesh_info: None,
        task_payload: None,
        incoming_ray_payload: None,
    }
}

/// `@compute @workgroup_size(64) fn cs_<s>(@builtin(global_invocation_id) id)`:
/// `sh_outputs[id.x] = shade_<s>(sh_inputs[id.x])` for ids inside the input.
fn compute_entry(
    module: &mut Module,
    surface: &str,
    shade: Handle<Function>,
    inputs: Handle<GlobalVariable>,
    outputs: Handle<GlobalVariable>,
) -> String {
    let uvec3 = ty(module, TypeInner::Vector { size: VectorSize::Tri, scalar: naga::Scalar::U32 });
    let f = Function {
        name: None,
        arguments: vec![FunctionArgument {
            name: Some("id".into()),
            ty: uvec3,
            binding: Some(naga::Binding::BuiltIn(naga::BuiltIn::GlobalInvocationId)),
        }],
        ..Default::default()
    };
    let mut b = FnBuilder::new(f);
    let id = b.expr(Expression::FunctionArgument(0));
    let i = b.expr(Expression::AccessIndex { base: id, index: 0 });
    b.name(i, "i".into());
    let inp = b.expr(Expression::GlobalVariable(inputs));
    let len = b.expr(Expression::ArrayLength(inp));
    let outside = b.expr(Expression::Binary { op: BinaryOperator::GreaterEqual, left: i, right: len });
    let mut ret = Block::new();
    ret.push(Statement::Return { value: None }, Span::UNDEFINED);
    b.stmt(Statement::If { condition: outside, accept: ret, reject: Block::new() });
    let ptr = b.expr(Expression::Access { base: inp, index: i });
    let input = b.expr(Expression::Load { pointer: ptr });
    let value = b.call(shade, vec![input]);
    let out = b.expr(Expression::GlobalVariable(outputs));
    let dst = b.expr(Expression::Access { base: out, index: i });
    b.stmt(Statement::Store { pointer: dst, value });
    let name = format!("{}{surface}", Entry::Compute.prefix());
    module.entry_points.push(entry_point(name.clone(), naga::ShaderStage::Compute, [64, 1, 1], b.finish()));
    name
}

/// `@fragment fn fs_<s>(in: FragmentInput) -> @location(0) vec4<f32>`:
/// `shade_<s>(sh_fragment_input(in))`.
fn fragment_entry(
    module: &mut Module,
    surface: &str,
    shade: Handle<Function>,
    helper: Handle<Function>,
) -> Result<String, Error> {
    let input_ty = find_type(module, "FragmentInput")?;
    let _ = find_global(module, "sh_scene")?;
    let vec4 = ty(module, TypeInner::Vector { size: VectorSize::Quad, scalar: naga::Scalar::F32 });
    let f = Function {
        name: None,
        arguments: vec![FunctionArgument { name: Some("in".into()), ty: input_ty, binding: None }],
        result: Some(FunctionResult {
            ty: vec4,
            binding: Some(naga::Binding::Location {
                location: 0,
                interpolation: None,
                sampling: None,
                blend_src: None,
                per_primitive: false,
            }),
        }),
        ..Default::default()
    };
    let mut b = FnBuilder::new(f);
    let arg = b.expr(Expression::FunctionArgument(0));
    let input = b.call(helper, vec![arg]);
    let value = b.call(shade, vec![input]);
    b.stmt(Statement::Return { value: Some(value) });
    let name = format!("{}{surface}", Entry::Fragment.prefix());
    module.entry_points.push(entry_point(name.clone(), naga::ShaderStage::Fragment, [0, 0, 0], b.finish()));
    Ok(name)
}
