//! One render described without a device: the module's WGSL, every
//! binding with its bytes (or texture), the camera uniform's layout and the
//! dispatch. [`crate::Gpu::render_module`] executes a plan with wgpu; other
//! executors (a browser's WebGPU) can execute the same plan, so the ray
//! caster's buffer layouts are written once, here and in `raycast.wgsl`.

use std::collections::HashMap;
use std::sync::Arc;

use glam::DVec3;
use shade_eval::kernels::texture::Texture;
use shade_render::geometry::Shape;
use shade_render::load::CameraSetup;
use shade_render::{RenderOptions, Scene};
use shade_wgsl::Resource;

use crate::{Error, GROUP_RAYCAST, SceneModule};

/// The size of the camera uniform (`RcCamera` in raycast.wgsl).
pub const CAMERA_SIZE: usize = 144;

/// The byte offset of `RcCamera::sample_first` (a `u32`); `sample_count`
/// follows it. A progressive executor writes these per frame.
pub const CAMERA_SAMPLE_OFFSET: usize = 128;

/// The binding of the camera uniform in group [`GROUP_RAYCAST`].
pub const CAMERA_BINDING: u32 = 0;

/// The binding of the output image (`rc_output`: per pixel linear radiance,
/// weighted by the share of the pixel's strata, and the object id) in group
/// [`GROUP_RAYCAST`].
pub const OUTPUT_BINDING: u32 = 7;

/// The compute entry point of the ray caster.
pub const ENTRY_POINT: &str = "rc_main";

/// Invocations per workgroup along x and y (`@workgroup_size(8, 8)`).
pub const WORKGROUP_SIZE: (u32, u32) = (8, 8);

/// What a binding holds.
#[derive(Clone, Debug)]
pub enum PlanResource {
    /// A uniform buffer's bytes (padded to a multiple of 16).
    Uniform(Vec<u8>),
    /// A read-only storage buffer's bytes (padded to a multiple of 16).
    Storage(Vec<u8>),
    /// An `rgba32float` texture with its full mip chain, not filterable.
    Texture(Arc<Texture>),
    /// The read-write output buffer of this many bytes (16 a pixel).
    Output(u64),
}

/// One binding of a render.
#[derive(Clone, Debug)]
pub struct PlanBinding {
    pub group: u32,
    pub binding: u32,
    /// A name for debugging and for hosts (`sh_scene`, `params`, `rc_camera`, ...).
    pub label: String,
    pub resource: PlanResource,
}

/// One object's surface parameters: a block inside the module's one
/// parameter buffer ([`shade_wgsl::ParamBlocks::Packed`]).
#[derive(Clone, Debug)]
pub struct PlanParams {
    /// The index into `Scene::objects`.
    pub object: usize,
    /// The surface's name in the module (`obj<k>_<surface>`).
    pub surface: String,
    pub group: u32,
    pub binding: u32,
    /// Where the block starts in the buffer (its parameters' offsets are
    /// from here).
    pub offset: u32,
}

/// A render of a scene, ready for any WebGPU executor.
#[derive(Clone, Debug)]
pub struct Plan {
    pub width: u32,
    pub height: u32,
    /// Strata per axis: a pixel's samples are `strata * strata`.
    pub strata: u32,
    /// Every binding of groups 0 to 3, in the order the module declares them.
    pub bindings: Vec<PlanBinding>,
    /// The parameter blocks among `bindings`, per object.
    pub params: Vec<PlanParams>,
}

/// Bindings per shader stage of a kind (WebGPU's `max*PerShaderStage`
/// limits), and the largest uniform buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StageLimits {
    pub uniform_buffers: u32,
    pub storage_buffers: u32,
    pub sampled_textures: u32,
    pub samplers: u32,
    /// Bytes (`maxUniformBufferBindingSize`).
    pub uniform_buffer_size: u64,
}

/// WebGPU's default limits: what every adapter gives a device that asks
/// for nothing more (SwiftShader gives no more for uniform buffers).
pub const WEBGPU_DEFAULT_LIMITS: StageLimits = StageLimits {
    uniform_buffers: 12,
    storage_buffers: 8,
    sampled_textures: 16,
    samplers: 16,
    uniform_buffer_size: 65536,
};

impl StageLimits {
    /// What exceeds `limits`, one phrase each ("9 storage buffers, at most 8").
    pub fn over(&self, limits: &StageLimits) -> Vec<String> {
        let mut out = Vec::new();
        let mut check = |n: u64, m: u64, what: &str| {
            if n > m {
                out.push(format!("{n} {what}, at most {m}"));
            }
        };
        check(self.uniform_buffers.into(), limits.uniform_buffers.into(), "uniform buffers");
        check(self.storage_buffers.into(), limits.storage_buffers.into(), "storage buffers");
        check(self.sampled_textures.into(), limits.sampled_textures.into(), "sampled textures");
        check(self.samplers.into(), limits.samplers.into(), "samplers");
        check(self.uniform_buffer_size, limits.uniform_buffer_size, "bytes in a uniform buffer");
        out
    }
}

impl Plan {
    /// What the render binds in its one (compute) stage. Textures are read
    /// with `textureLoad`, so there are no samplers.
    pub fn usage(&self) -> StageLimits {
        let mut u = StageLimits {
            uniform_buffers: 0,
            storage_buffers: 0,
            sampled_textures: 0,
            samplers: 0,
            uniform_buffer_size: 0,
        };
        for b in &self.bindings {
            match &b.resource {
                PlanResource::Uniform(d) => {
                    u.uniform_buffers += 1;
                    u.uniform_buffer_size = u.uniform_buffer_size.max(d.len() as u64);
                }
                PlanResource::Storage(_) | PlanResource::Output(_) => u.storage_buffers += 1,
                PlanResource::Texture(_) => u.sampled_textures += 1,
            }
        }
        u
    }

    /// Workgroups to dispatch for `rows` rows.
    pub fn workgroups(&self, rows: u32) -> (u32, u32, u32) {
        (self.width.div_ceil(WORKGROUP_SIZE.0), rows.div_ceil(WORKGROUP_SIZE.1), 1)
    }
}

/// Strata per axis for `spp` samples a pixel (as the CPU renderer rounds).
pub fn strata(spp: u32) -> u32 {
    ((spp.max(1) as f64).sqrt().ceil() as u32).min(256)
}

/// The image size of a render.
pub fn size(scene: &Scene, opts: &RenderOptions) -> (u32, u32) {
    let (w, h) = opts.size.unwrap_or((scene.camera.width, scene.camera.height));
    (w.max(1), h.max(1))
}

/// The camera uniform (`RcCamera`) for a view of `scene` at `w`x`h` with
/// `strata` per axis, casting the rows from `row0` and the strata
/// `samples.0 .. samples.0 + samples.1`.
pub fn camera_bytes(
    scene: &Scene,
    cam: &CameraSetup,
    opts: &RenderOptions,
    (w, h): (u32, u32),
    strata: u32,
    row0: u32,
    samples: (u32, u32),
) -> Vec<u8> {
    let n = strata.max(1);
    let aspect = w as f64 / h as f64;
    let sx = 2.0 * cam.tan_half_fov * aspect / w as f64;
    let sy = 2.0 * cam.tan_half_fov / h as f64;
    let ddx = cam.right * (sx / n as f64);
    let ddy = -cam.up * (sy / n as f64);
    let mut b = Vec::with_capacity(CAMERA_SIZE);
    push_v3(&mut b, cam.position);
    b.extend(w.to_le_bytes());
    push_v3(&mut b, cam.forward);
    b.extend(h.to_le_bytes());
    push_v3(&mut b, cam.right);
    b.extend(n.to_le_bytes());
    push_v3(&mut b, cam.up);
    b.extend((cam.tan_half_fov as f32).to_le_bytes());
    push_v3(&mut b, cam.background);
    b.extend((scene.objects.len() as u32).to_le_bytes());
    push_v3(&mut b, ddx);
    b.extend((scene.lights.len() as u32).to_le_bytes());
    push_v3(&mut b, ddy);
    b.extend((opts.time as f32).to_le_bytes());
    b.extend((opts.shadows as u32).to_le_bytes());
    b.extend(row0.to_le_bytes());
    b.extend((aspect as f32).to_le_bytes());
    b.extend((opts.filter as u32).to_le_bytes());
    debug_assert_eq!(b.len(), CAMERA_SAMPLE_OFFSET);
    b.extend(samples.0.to_le_bytes());
    b.extend(samples.1.to_le_bytes());
    b.resize(CAMERA_SIZE, 0);
    b
}

/// The surfaces' `sh_scene` uniform (docs/wgsl-interface.md) for a camera.
pub fn scene_bytes(scene: &Scene, cam: &CameraSetup, opts: &RenderOptions) -> Vec<u8> {
    let mut bytes = Vec::new();
    push_v3(&mut bytes, scene.ambient);
    bytes.extend((scene.lights.len() as u32).to_le_bytes());
    push_v3(&mut bytes, cam.position);
    bytes.extend((opts.time as f32).to_le_bytes());
    sized(bytes, 32)
}

/// The bytes of a parameter block: each parameter's value from
/// `Object::params` (by name) at its offset, others at their default.
pub fn params_bytes(scene: &Scene, m: &SceneModule, object: usize, size: u32) -> Vec<u8> {
    let mut bytes = vec![0u8; size as usize];
    let Some(stats) = m.output.surfaces.get(object) else { return sized(bytes, 16) };
    let o = scene.objects.get(object);
    for l in &stats.params {
        let value: Vec<f64> = o
            .and_then(|o| {
                let k = o.surface.tree().params.iter().position(|p| p.name == l.name)?;
                o.params.get(k).and_then(|c| c.components())
            })
            .unwrap_or_else(|| l.default.clone());
        write_param(&mut bytes, l.offset as usize, l.wgsl_type, &value);
    }
    sized(bytes, 16)
}

/// Writes one parameter's components as its WGSL type stores them.
pub fn write_param(bytes: &mut [u8], off: usize, wgsl_type: &str, value: &[f64]) {
    let mut put = |i: usize, b: [u8; 4]| {
        if let Some(d) = bytes.get_mut(off + 4 * i..off + 4 * i + 4) {
            d.copy_from_slice(&b);
        }
    };
    match wgsl_type {
        "i32" => put(0, (value.first().copied().unwrap_or(0.0) as i32).to_le_bytes()),
        "u32" => put(0, (value.first().copied().unwrap_or(0.0) as u32).to_le_bytes()),
        _ => {
            for (i, x) in value.iter().enumerate() {
                put(i, (*x as f32).to_le_bytes());
            }
        }
    }
}

/// Describes the render of `scene` with module `m` (see [`crate::Gpu::render_module`]).
pub fn plan(scene: &Scene, opts: &RenderOptions, m: &SceneModule) -> Result<Plan, Error> {
    let (w, h) = size(scene, opts);
    let by_name: HashMap<&str, usize> =
        m.output.surfaces.iter().enumerate().map(|(k, s)| (s.name.as_str(), k)).collect();
    let mut bindings = Vec::new();
    let mut params = Vec::new();
    for b in &m.output.bindings {
        let (label, resource) = match &b.resource {
            Resource::Scene => ("sh_scene".to_string(), PlanResource::Uniform(scene_bytes(scene, &scene.camera, opts))),
            Resource::Lights => ("sh_lights".to_string(), PlanResource::Storage(sized(light_bytes(scene), 32))),
            Resource::PermTable => ("sh_perm_table".to_string(), PlanResource::Uniform(shade_wgsl::perm_table_bytes())),
            Resource::Projectors(names) => {
                let mut bytes = Vec::new();
                for name in names {
                    let m = projector(scene, name)
                        .ok_or_else(|| Error::Compile(format!("no matrix for projector `{name}`")))?;
                    for row in m {
                        for x in row {
                            bytes.extend((x as f32).to_le_bytes());
                        }
                    }
                }
                ("sh_projectors".to_string(), PlanResource::Uniform(sized(bytes, 64)))
            }
            Resource::Params { surface, size } => {
                let k =
                    *by_name.get(surface.as_str()).ok_or_else(|| Error::Compile(format!("no surface `{surface}`")))?;
                params.push(PlanParams {
                    object: k,
                    surface: surface.clone(),
                    group: b.group,
                    binding: b.binding,
                    offset: 0,
                });
                (format!("params_{surface}"), PlanResource::Uniform(params_bytes(scene, m, k, *size)))
            }
            Resource::ParamBlocks { blocks, size } => {
                let mut bytes = vec![0u8; *size as usize];
                for blk in blocks {
                    let surface = &blk.surface;
                    let k = *by_name
                        .get(surface.as_str())
                        .ok_or_else(|| Error::Compile(format!("no surface `{surface}`")))?;
                    let (at, n) = (blk.offset as usize, blk.size as usize);
                    let block = params_bytes(scene, m, k, blk.size);
                    bytes
                        .get_mut(at..at + n)
                        .zip(block.get(..n))
                        .ok_or_else(|| Error::Compile(format!("the block of `{surface}` lies outside its buffer")))
                        .map(|(d, s)| d.copy_from_slice(s))?;
                    params.push(PlanParams {
                        object: k,
                        surface: surface.clone(),
                        group: b.group,
                        binding: b.binding,
                        offset: blk.offset,
                    });
                }
                ("sh_params".to_string(), PlanResource::Uniform(sized(bytes, 16)))
            }
            Resource::Texture { surface, slot, param, linear } => {
                let k =
                    *by_name.get(surface.as_str()).ok_or_else(|| Error::Compile(format!("no surface `{surface}`")))?;
                let s = scene.objects.get(k).and_then(|o| o.textures.get(*slot));
                let tex = s.and_then(|s| if *linear { s.linear.clone() } else { s.srgb.clone() });
                let tex = tex.ok_or_else(|| Error::Run(format!("texture `{param}` of `{surface}` is not loaded")))?;
                (format!("texture_{surface}_{param}"), PlanResource::Texture(tex))
            }
            Resource::Inputs | Resource::Outputs => {
                return Err(Error::Compile("the scene module has compute entry buffers".into()));
            }
        };
        bindings.push(PlanBinding { group: b.group, binding: b.binding, label, resource });
    }
    let flat = flatten(scene);
    let n = strata(opts.spp);
    let camera = camera_bytes(scene, &scene.camera, opts, (w, h), n, 0, (0, n * n));
    let g3 = [
        ("rc_camera", PlanResource::Uniform(camera)),
        ("rc_objects", PlanResource::Storage(sized(flat.objects, 80))),
        ("rc_vertices", PlanResource::Storage(sized(flat.vertices, 80))),
        ("rc_triangles", PlanResource::Storage(sized(flat.triangles, 48))),
        ("rc_nodes", PlanResource::Storage(sized(flat.nodes, 32))),
        ("rc_leaves", PlanResource::Storage(sized(flat.leaves, 48))),
        ("rc_lights", PlanResource::Storage(sized(light_bytes(scene), 32))),
        ("rc_output", PlanResource::Output(16 * w as u64 * h as u64)),
    ];
    for (k, (label, resource)) in g3.into_iter().enumerate() {
        bindings.push(PlanBinding { group: GROUP_RAYCAST, binding: k as u32, label: label.into(), resource });
    }
    Ok(Plan { width: w, height: h, strata: n, bindings, params })
}

/// `bytes` grown to at least `min` and to a multiple of 16 (at least 16).
fn sized(mut bytes: Vec<u8>, min: usize) -> Vec<u8> {
    let size = bytes.len().max(min).max(16).div_ceil(16) * 16;
    bytes.resize(size, 0);
    bytes
}

fn push_f32s(out: &mut Vec<u8>, v: &[f32]) {
    for x in v {
        out.extend(x.to_le_bytes());
    }
}

/// A vec3 without its padding (12 bytes).
fn push_v3(out: &mut Vec<u8>, v: DVec3) {
    push_f32s(out, &[v.x as f32, v.y as f32, v.z as f32]);
}

/// A vec4: xyz and w.
fn push_v4(out: &mut Vec<u8>, v: DVec3, w: f32) {
    push_f32s(out, &[v.x as f32, v.y as f32, v.z as f32, w]);
}

fn light_bytes(scene: &Scene) -> Vec<u8> {
    let mut b = Vec::new();
    for (p, c) in &scene.lights {
        push_v4(&mut b, *p, 0.0);
        push_v4(&mut b, *c, 0.0);
    }
    b
}

/// The scene's matrix for a projector name, from any object that uses it.
fn projector(scene: &Scene, name: &str) -> Option<shade_eval::kernels::mapping::Mat4<f64>> {
    scene.objects.iter().find_map(|o| {
        let k = o.surface.tree().projectors.iter().position(|p| p == name)?;
        o.projectors.get(k).copied()
    })
}

/// How the ray caster intersects an object: `RcObject::kind` in
/// raycast.wgsl, and which intersection code the scene module holds
/// (crate::dispatch).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObjectKind {
    Sphere = 0,
    Plane = 1,
    /// A triangle mesh through its BVH.
    Mesh = 2,
    /// A mesh without triangles: never hit.
    EmptyMesh = 3,
}

impl ObjectKind {
    pub const ALL: [ObjectKind; 4] = [ObjectKind::Sphere, ObjectKind::Plane, ObjectKind::Mesh, ObjectKind::EmptyMesh];

    pub fn of(shape: &Shape) -> ObjectKind {
        match shape {
            Shape::Sphere { .. } => ObjectKind::Sphere,
            Shape::Plane { .. } => ObjectKind::Plane,
            Shape::Mesh(m) if m.triangle_count() == 0 => ObjectKind::EmptyMesh,
            Shape::Mesh(_) => ObjectKind::Mesh,
        }
    }

    /// The value of `RcObject::kind`.
    pub fn code(self) -> u32 {
        self as u32
    }
}

/// A mesh's BVH nodes (`Mesh::bvh_nodes`: root first, an inner node's
/// children at `start` and `start + 1`) in the order the CPU's traversal
/// visits them when nothing is culled (the second child first), each inner
/// node's `start` replaced by where its subtree ends in that order: so a
/// traversal needs no stack (the next node is the following one, or past
/// a culled inner node's subtree), and it tests triangles in the CPU's
/// order, which decides between hits at the same distance.
fn threaded(nodes: &[(DVec3, DVec3, u32, u32)]) -> Vec<(DVec3, DVec3, u32, u32)> {
    let mut out = Vec::with_capacity(nodes.len());
    // (node, the index of its entry in `out` once placed): a node is
    // placed when popped, and its end is fixed when its subtree is done.
    enum Step {
        Visit(usize),
        End(usize),
    }
    let mut steps = if nodes.is_empty() { Vec::new() } else { vec![Step::Visit(0)] };
    while let Some(step) = steps.pop() {
        match step {
            Step::Visit(k) => {
                let (lo, hi, start, count) = nodes[k];
                let at = out.len();
                out.push((lo, hi, start, count));
                if count == 0 {
                    steps.push(Step::End(at));
                    steps.push(Step::Visit(start as usize));
                    steps.push(Step::Visit(start as usize + 1));
                }
            }
            Step::End(at) => out[at].2 = out.len() as u32,
        }
    }
    out
}

/// The scene's geometry as the ray caster's buffers (raycast.wgsl layouts).
pub(crate) struct Flat {
    pub objects: Vec<u8>,
    pub vertices: Vec<u8>,
    pub triangles: Vec<u8>,
    pub nodes: Vec<u8>,
    /// Per triangle in BVH leaf order: its corners, with its index in the
    /// first's w (a triangle test reads nothing else).
    pub leaves: Vec<u8>,
}

pub(crate) fn flatten(scene: &Scene) -> Flat {
    let mut f = Flat {
        objects: Vec::new(),
        vertices: Vec::new(),
        triangles: Vec::new(),
        nodes: Vec::new(),
        leaves: Vec::new(),
    };
    let (mut vbase, mut tbase, mut nbase, mut obase) = (0u32, 0u32, 0u32, 0u32);
    for (k, o) in scene.objects.iter().enumerate() {
        let kind = ObjectKind::of(&o.shape);
        let (root, end, vecs): (u32, u32, [(DVec3, f32); 4]) = match &o.shape {
            Shape::Sphere { center, radius } => {
                (0, 0, [(*center, *radius as f32), (DVec3::ZERO, 0.0), (DVec3::ZERO, 0.0), (DVec3::ZERO, 0.0)])
            }
            Shape::Plane { point, normal, u, v, scale } => {
                (0, 0, [(*point, *scale as f32), (*normal, 0.0), (*u, 0.0), (*v, 0.0)])
            }
            Shape::Mesh(m) => {
                let nodes = threaded(&m.bvh_nodes());
                let zero = [(DVec3::ZERO, 0.0); 4];
                if kind == ObjectKind::EmptyMesh {
                    (0, 0, zero)
                } else {
                    for i in 0..m.positions.len() {
                        push_v4(&mut f.vertices, m.positions[i], m.uvs[i].x as f32);
                        push_v4(&mut f.vertices, m.object_positions[i], m.uvs[i].y as f32);
                        push_v4(&mut f.vertices, m.normals[i], 0.0);
                        push_v4(&mut f.vertices, m.tangents[i], 0.0);
                        push_v4(&mut f.vertices, m.bitangents[i], 0.0);
                    }
                    for (t, idx) in m.indices.iter().enumerate() {
                        let (fu, fv, ok) = m.frame(t);
                        for i in idx {
                            f.triangles.extend((vbase + i).to_le_bytes());
                        }
                        f.triangles.extend((ok as u32).to_le_bytes());
                        push_v4(&mut f.triangles, fu, 0.0);
                        push_v4(&mut f.triangles, fv, 0.0);
                    }
                    for (lo, hi, start, count) in &nodes {
                        push_v3(&mut f.nodes, *lo);
                        let s = if *count > 0 { obase + start } else { nbase + start };
                        f.nodes.extend(s.to_le_bytes());
                        push_v3(&mut f.nodes, *hi);
                        f.nodes.extend(count.to_le_bytes());
                    }
                    for &t in m.bvh_order() {
                        let [a, b, c] = m.indices[t as usize].map(|i| m.positions[i as usize]);
                        push_v3(&mut f.leaves, a);
                        f.leaves.extend((tbase + t).to_le_bytes());
                        push_v4(&mut f.leaves, b, 0.0);
                        push_v4(&mut f.leaves, c, 0.0);
                    }
                    let root = nbase;
                    vbase += m.positions.len() as u32;
                    tbase += m.indices.len() as u32;
                    nbase += nodes.len() as u32;
                    obase += m.bvh_order().len() as u32;
                    (root, nbase, zero)
                }
            }
        };
        f.objects.extend(kind.code().to_le_bytes());
        f.objects.extend((k as u32).to_le_bytes());
        f.objects.extend(root.to_le_bytes());
        f.objects.extend(end.to_le_bytes());
        for (v, w) in vecs {
            push_v4(&mut f.objects, v, w);
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;
    use shade_render::geometry::Mesh;

    /// A strip of `n` triangles with scattered sizes, so the BVH is deep
    /// and uneven.
    fn strip(n: u32) -> Mesh {
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for i in 0..n {
            let x = f64::from(i) + f64::from((i * 7919) % 13) * 0.1;
            let s = 0.2 + f64::from((i * 104729) % 7) * 0.1;
            let b = positions.len() as u32;
            positions.extend([
                DVec3::new(x, 0.0, 0.0),
                DVec3::new(x + s, 0.0, 0.0),
                DVec3::new(x, s, f64::from(i % 3)),
            ]);
            indices.push([b, b + 1, b + 2]);
        }
        let k = positions.len();
        Mesh::new(positions.clone(), positions, Vec::new(), vec![DVec2::ZERO; k], indices)
    }

    /// The CPU's traversal (geometry.rs: Mesh::intersect, a stack popping
    /// the second child first), culling the nodes `cull` says: the leaves
    /// it reaches, as (start, count).
    fn stack_order(nodes: &[(DVec3, DVec3, u32, u32)], cull: &dyn Fn(DVec3, DVec3) -> bool) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        let mut stack = vec![0u32];
        while let Some(k) = stack.pop() {
            let (lo, hi, start, count) = nodes[k as usize];
            if cull(lo, hi) {
                continue;
            }
            if count > 0 {
                out.push((start, count));
            } else {
                stack.push(start);
                stack.push(start + 1);
            }
        }
        out
    }

    /// The stackless walk of raycast.wgsl's rc_mesh over threaded nodes.
    fn threaded_order(nodes: &[(DVec3, DVec3, u32, u32)], cull: &dyn Fn(DVec3, DVec3) -> bool) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        let mut at = 0usize;
        while at < nodes.len() {
            let (lo, hi, start, count) = nodes[at];
            if cull(lo, hi) {
                at = if count > 0 { at + 1 } else { start as usize };
                continue;
            }
            if count > 0 {
                out.push((start, count));
            }
            at += 1;
        }
        out
    }

    #[test]
    fn threaded_nodes_walk_the_leaves_in_the_cpu_order() {
        for n in [1, 2, 5, 12, 100, 1000] {
            let m = strip(n);
            let nodes = m.bvh_nodes();
            let t = threaded(&nodes);
            assert_eq!(t.len(), nodes.len());
            // Every leaf once, with nothing culled, then with boxes culled
            // by where they lie (as a ray's slab test culls them).
            let culls: [&dyn Fn(DVec3, DVec3) -> bool; 4] = [
                &|_, _| false,
                &|lo, _| lo.x > f64::from(n) * 0.5,
                &|lo, hi| (lo.x + hi.x) as u64 % 3 == 1,
                &|_, hi| hi.z < 1.5,
            ];
            for (c, cull) in culls.iter().enumerate() {
                let want = stack_order(&nodes, cull);
                assert_eq!(threaded_order(&t, cull), want, "{n} triangles, cull {c}");
            }
            let all: u32 = stack_order(&nodes, &|_, _| false).iter().map(|l| l.1).sum();
            assert_eq!(all, n);
        }
    }
}
