//! The module's interface: naga types of shade types, uniform blocks (one
//! per surface, or packed), resource variables, and the layout's groups,
//! bindings and name prefix.

use super::*;

/// Adds a type to the module (or finds the equal one).
pub(super) fn ty(module: &mut Module, inner: TypeInner) -> Handle<naga::Type> {
    module.types.insert(naga::Type { name: None, inner }, Span::UNDEFINED)
}

pub(super) fn scalar_of(t: Type) -> naga::Scalar {
    match t {
        Type::Bool => naga::Scalar::BOOL,
        Type::Int => naga::Scalar::I32,
        _ => naga::Scalar::F32,
    }
}

pub(super) fn vector_size(n: usize) -> VectorSize {
    match n {
        2 => VectorSize::Bi,
        3 => VectorSize::Tri,
        _ => VectorSize::Quad,
    }
}

/// The naga type of a shade type (materials are their radiance, vec3).
pub(super) fn shade_ty(module: &mut Module, t: Type) -> Handle<naga::Type> {
    let inner = match t {
        Type::Bool | Type::Int | Type::Float => TypeInner::Scalar(scalar_of(t)),
        Type::Material => TypeInner::Vector { size: VectorSize::Tri, scalar: naga::Scalar::F32 },
        _ => TypeInner::Vector { size: vector_size(t.width()), scalar: naga::Scalar::F32 },
    };
    ty(module, inner)
}

/// Uniform-block member of a parameter type: WGSL type, naga type, align, size.
pub(super) fn param_member(t: Type) -> (&'static str, TypeInner, u32, u32) {
    let v = |n| TypeInner::Vector { size: vector_size(n), scalar: naga::Scalar::F32 };
    match t {
        Type::Bool => ("u32", TypeInner::Scalar(naga::Scalar::U32), 4, 4),
        Type::Int => ("i32", TypeInner::Scalar(naga::Scalar::I32), 4, 4),
        Type::Wrap => ("u32", TypeInner::Scalar(naga::Scalar::U32), 4, 4),
        Type::Vec2 => ("vec2<f32>", v(2), 8, 8),
        Type::Vec3 | Type::Color => ("vec3<f32>", v(3), 16, 12),
        Type::Vec4 => ("vec4<f32>", v(4), 16, 16),
        _ => ("f32", TypeInner::Scalar(naga::Scalar::F32), 4, 4),
    }
}

pub(super) fn round_up(x: u32, a: u32) -> u32 {
    x.div_ceil(a) * a
}

pub(super) fn global_var(
    module: &mut Module,
    name: String,
    space: AddressSpace,
    group: u32,
    binding: u32,
    ty: Handle<naga::Type>,
) -> Handle<GlobalVariable> {
    module.global_variables.append(
        GlobalVariable {
            name: Some(name),
            space,
            binding: Some(ResourceBinding { group, binding }),
            ty,
            init: None,
            memory_decorations: Default::default(),
        },
        Span::UNDEFINED,
    )
}

pub(super) fn find_type(module: &Module, name: &str) -> Result<Handle<naga::Type>, Error> {
    module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .map(|(h, _)| h)
        .ok_or_else(|| internal(None, format!("the library defines no type `{name}`")))
}

pub(super) fn find_global(module: &Module, name: &str) -> Result<Handle<GlobalVariable>, Error> {
    module
        .global_variables
        .iter()
        .find(|(_, g)| g.name.as_deref() == Some(name))
        .map(|(h, _)| h)
        .ok_or_else(|| internal(None, format!("the library defines no variable `{name}`")))
}

/// A surface's uniform block: its members' layout, its struct type
/// (`Params_<surface>`, none without parameters) and its size.
pub(super) type SurfaceBlock = (Vec<ParamLayout>, Option<Handle<naga::Type>>, u32);

pub(super) fn param_block(module: &mut Module, tree: &ShadeTree) -> SurfaceBlock {
    let mut layout = Vec::new();
    let mut members = Vec::new();
    let (mut offset, mut align) = (0u32, 4u32);
    for p in &tree.params {
        let (wgsl, inner, a, size) = param_member(p.ty);
        offset = round_up(offset, a);
        align = align.max(a);
        let t = ty(module, inner);
        members.push(StructMember { name: Some(shade_ir::field_name(&p.name)), ty: t, binding: None, offset });
        let default = p.default.components().unwrap_or_default();
        layout.push(ParamLayout { name: p.name.clone(), wgsl_type: wgsl, offset, size, default });
        offset += size;
    }
    if members.is_empty() {
        return (layout, None, 0);
    }
    let params_size = round_up(offset, align);
    let st = module.types.insert(
        naga::Type {
            name: Some(format!("Params_{}", tree.name)),
            inner: TypeInner::Struct { members, span: params_size },
        },
        Span::UNDEFINED,
    );
    (layout, Some(st), params_size)
}

/// The packed parameter blocks ([`ParamBlocks::Packed`]): every surface's
/// block made first, then one struct of them at multiples of 16 bytes (the
/// uniform address space aligns a struct member to 16 and lets nothing
/// follow it closer than its size rounded up to 16).
pub(super) struct Packed {
    pub(super) blocks: Vec<Option<SurfaceBlock>>,
    /// Per surface, its member of the struct.
    pub(super) member: Vec<Option<u32>>,
    pub(super) var: Option<(Handle<GlobalVariable>, Binding)>,
}

pub(super) fn packed_blocks(module: &mut Module, trees: &[ShadeTree], binding: u32) -> Packed {
    let blocks: Vec<_> = trees.iter().map(|t| param_block(module, t)).collect();
    let mut members = Vec::new();
    let mut described = Vec::new();
    let mut member = Vec::new();
    let mut offset = 0u32;
    for (tree, (_, st, size)) in trees.iter().zip(&blocks) {
        let Some(st) = st else {
            member.push(None);
            continue;
        };
        offset = round_up(offset, 16);
        member.push(Some(members.len() as u32));
        members.push(StructMember { name: Some(tree.name.clone()), ty: *st, binding: None, offset });
        described.push(ParamBlock {
            surface: tree.name.clone(),
            member: written_name(&tree.name),
            offset,
            size: *size,
        });
        offset += round_up(*size, 16);
    }
    let var = if members.is_empty() {
        None
    } else {
        let size = round_up(offset, 16);
        let st = module.types.insert(
            naga::Type { name: Some("Params".into()), inner: TypeInner::Struct { members, span: size } },
            Span::UNDEFINED,
        );
        let v = global_var(module, "sh_params".into(), AddressSpace::Uniform, GROUP_SURFACE, binding, st);
        let b = Binding {
            group: GROUP_SURFACE,
            binding,
            name: "sh_params".into(),
            resource: Resource::ParamBlocks { blocks: described, size },
        };
        Some((v, b))
    };
    Packed { blocks: blocks.into_iter().map(Some).collect(), member, var }
}

/// Moves the resources to the layout's groups and bindings, puts its prefix
/// before every module-scope name, and refuses two resources on one binding.
pub(super) fn apply_layout(
    module: &mut Module,
    bindings: &mut Vec<Binding>,
    stats: &mut [SurfaceStats],
    layout: &Layout,
) -> Result<(), Error> {
    let move_binding = |group: &mut u32, binding: &mut u32| {
        if *group == GROUP_SURFACE {
            *binding += layout.first_surface_binding;
        }
        *group = layout.group_of(*group);
    };
    let prefix = &layout.prefix;
    let rename = |name: &mut String| *name = written_name(&format!("{prefix}{name}"));
    for (_, var) in module.global_variables.iter_mut() {
        if let Some(b) = &mut var.binding {
            move_binding(&mut b.group, &mut b.binding);
        }
    }
    for b in bindings.iter_mut().chain(stats.iter_mut().flat_map(|s| s.bindings.iter_mut())) {
        move_binding(&mut b.group, &mut b.binding);
        if !prefix.is_empty() {
            rename(&mut b.name);
        }
    }
    bindings.sort_by_key(|b| (b.group, b.binding));
    if let Some(w) = bindings.windows(2).find(|w| (w[0].group, w[0].binding) == (w[1].group, w[1].binding)) {
        return Err(Error::Unsupported(format!(
            "`{}` and `{}` would both be @group({}) @binding({}): choose other groups or a first surface binding",
            w[0].name, w[1].name, w[0].group, w[0].binding
        )));
    }
    if prefix.is_empty() {
        return Ok(());
    }
    for s in stats.iter_mut() {
        rename(&mut s.function);
        if let Some(e) = &mut s.entry_point {
            rename(e);
        }
    }
    let with_prefix = |name: &mut Option<String>| {
        if let Some(n) = name {
            *n = format!("{prefix}{n}");
        }
    };
    let types: Vec<(Handle<naga::Type>, naga::Type)> = module.types.iter().map(|(h, t)| (h, t.clone())).collect();
    for (h, mut t) in types {
        if t.name.is_some() {
            with_prefix(&mut t.name);
            module.types.replace(h, t);
        }
    }
    for (_, f) in module.functions.iter_mut() {
        with_prefix(&mut f.name);
    }
    for (_, v) in module.global_variables.iter_mut() {
        with_prefix(&mut v.name);
    }
    for (_, c) in module.constants.iter_mut() {
        with_prefix(&mut c.name);
    }
    for (_, o) in module.overrides.iter_mut() {
        with_prefix(&mut o.name);
    }
    for e in module.entry_points.iter_mut() {
        e.name = format!("{prefix}{}", e.name);
    }
    Ok(())
}

pub(super) fn describe(r: &Resource) -> String {
    match r {
        Resource::Scene => "Scene (uniform)".into(),
        Resource::Lights => "array<Light> (storage, read)".into(),
        Resource::PermTable => "array<vec4<u32>, 64> (uniform): Perlin's permutation".into(),
        Resource::Projectors(names) => format!("array<mat4x4<f32>, {}> (uniform): {}", names.len(), names.join(", ")),
        Resource::Params { surface, size } => {
            format!("{} (uniform, {size} bytes)", written_name(&format!("Params_{surface}")))
        }
        Resource::ParamBlocks { blocks, size } => {
            let at: Vec<String> = blocks.iter().map(|b| format!("{} at {}", b.member, b.offset)).collect();
            format!("Params (uniform, {size} bytes): {}", at.join(", "))
        }
        Resource::Texture { param, linear, .. } => {
            format!("texture_2d<f32> `{param}`, {}", if *linear { "linear data" } else { "colour, sRGB decoded" })
        }
        Resource::Inputs => "array<ShadeInput> (storage, read)".into(),
        Resource::Outputs => "array<vec4<f32>> (storage, read_write)".into(),
    }
}
