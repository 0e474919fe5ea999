//! A wgpu renderer of its own that draws triangle meshes with the example
//! surfaces, compiled at build time by shade-build (build.rs): the
//! generated `Scene`, `Light` and `Params` structs fill the buffers, the
//! generated layouts and bind groups bind them, and each object is drawn
//! with its surface's fragment entry point (`fs_<surface>`) behind a vertex
//! shader of the app's own. Renders offscreen (headless, so it runs on
//! lavapipe) into linear radiance and a per-pixel object id.

use std::collections::HashMap;

use glam::{DVec2, DVec3};
use wgpu::util::DeviceExt as _;

/// The generated module: `shaders::SOURCE`, `shaders::marble::Params`, ...
pub mod shaders {
    include!(concat!(env!("OUT_DIR"), "/shade.rs"));
}

/// The same surfaces compiled with `Footprint::Zero`: fragment entries
/// that point sample, for comparing with the CPU renderer without
/// filtering. Its interface is `shaders`' (a test pins it).
pub mod unfiltered {
    include!(concat!(env!("OUT_DIR"), "/shade_unfiltered.rs"));
}

pub mod scene;
#[cfg(feature = "window")]
pub mod window;

/// One vertex: what `FragmentInput` interpolates.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub p: [f32; 3],
    pub n: [f32; 3],
    pub uv: [f32; 2],
    /// Along +u (not normalized: interpolated, then normalized by the shader).
    pub t: [f32; 3],
    pub b: [f32; 3],
    pub po: [f32; 3],
}

#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}
pub(crate) fn f2(v: DVec2) -> [f32; 2] {
    [v.x as f32, v.y as f32]
}

impl Mesh {
    /// A triangle mesh with per-vertex tangents, as the CPU renderer holds it.
    pub fn from_mesh(m: &shade_render::geometry::Mesh) -> Mesh {
        let vertices = (0..m.positions.len())
            .map(|i| Vertex {
                p: f3(m.positions[i]),
                n: f3(m.normals[i]),
                uv: f2(m.uvs[i]),
                t: f3(m.tangents[i]),
                b: f3(m.bitangents[i]),
                po: f3(m.object_positions[i]),
            })
            .collect();
        Mesh { vertices, indices: m.indices.iter().flatten().copied().collect() }
    }
}

/// The pinhole camera of the CPU renderer: the ray through pixel (px, py)
/// is `forward + right (2 fx - 1) tan aspect + up (1 - 2 fy) tan`.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub position: DVec3,
    pub forward: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    pub tan_half_fov: f64,
}

/// One mip level of a texture: linear RGBA, row after row, bottom row first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Level {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[f32; 4]>,
}

/// A texture as this app uploads it (`shaders::gpu::TEXTURE_FORMAT`): level
/// 0 first, each level half the one before (`max(1, w >> k)`), down to 1 x 1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Texture {
    pub levels: Vec<Level>,
}

/// One object: a mesh, the name of its surface, its parameters as the
/// bytes of the surface's `Params` (empty for a surface without any) and
/// one texture per entry of the surface's `TEXTURES`, in that order.
pub struct Object {
    pub mesh: Mesh,
    pub surface: String,
    pub params: Vec<u8>,
    pub textures: Vec<Texture>,
}

pub struct Frame {
    pub camera: Camera,
    pub background: [f32; 3],
    pub scene: shaders::Scene,
    pub lights: Vec<shaders::Light>,
    /// One row-major world-to-projector matrix per name of
    /// `shaders::PROJECTORS`, in that order.
    pub projectors: Vec<[[f32; 4]; 4]>,
    pub objects: Vec<Object>,
}

/// Linear radiance and, per pixel, the index of the object drawn there (-1: none).
pub struct Rendered {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 4]>,
    pub ids: Vec<i32>,
}

#[derive(Debug)]
pub enum Error {
    /// wgpu found no adapter.
    NoAdapter(String),
    /// A surface name the module does not have, or one that needs what
    /// this app does not bind (textures, projectors).
    Unsupported(String),
    Gpu(String),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::NoAdapter(m) => write!(f, "no GPU adapter: {m}"),
            Error::Unsupported(m) | Error::Gpu(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

const VERTEX: &str = r#"
struct Camera {
    position: vec3<f32>,
    tan_half_fov: f32,
    forward: vec3<f32>,
    aspect: f32,
    right: vec3<f32>,
    near: f32,
    up: vec3<f32>,
    far: f32,
}
@group(2) @binding(0) var<uniform> camera: Camera;

struct In {
    @location(0) P: vec3<f32>,
    @location(1) N: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) T: vec3<f32>,
    @location(4) B: vec3<f32>,
    @location(5) Po: vec3<f32>,
}
struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) P: vec3<f32>,
    @location(1) N: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) T: vec3<f32>,
    @location(4) B: vec3<f32>,
    @location(5) Po: vec3<f32>,
}

@vertex
fn vs_main(v: In) -> Out {
    let d = v.P - camera.position;
    let w = dot(d, camera.forward);
    let x = dot(d, camera.right) / (camera.tan_half_fov * camera.aspect);
    let y = dot(d, camera.up) / camera.tan_half_fov;
    let z = (w - camera.near) * camera.far / (camera.far - camera.near);
    return Out(vec4<f32>(x, y, z, w), v.P, v.N, v.uv, v.T, v.B, v.Po);
}

struct Id { id: i32, pad0: i32, pad1: i32, pad2: i32 }
@group(0) @binding(0) var<uniform> object_id: Id;

@fragment
fn fs_id() -> @location(0) i32 {
    return object_id.id;
}
"#;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraUniform {
    position: [f32; 3],
    tan_half_fov: f32,
    forward: [f32; 3],
    aspect: f32,
    right: [f32; 3],
    near: f32,
    up: [f32; 3],
    far: f32,
}

const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
const ID: wgpu::TextureFormat = wgpu::TextureFormat::R32Sint;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    scene_layout: wgpu::BindGroupLayout,
    camera_layout: wgpu::BindGroupLayout,
    id_layout: wgpu::BindGroupLayout,
    surface_layouts: HashMap<&'static str, wgpu::BindGroupLayout>,
    pipelines: HashMap<&'static str, wgpu::RenderPipeline>,
    id_pipeline: wgpu::RenderPipeline,
}

fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRS: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
        0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x3, 4 => Float32x3, 5 => Float32x3
    ];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRS,
    }
}

fn depth_state() -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Less),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

impl Renderer {
    /// Opens the first adapter and builds one pipeline per compiled surface
    /// of the module built with filtering (`shaders::SOURCE`).
    pub fn new() -> Result<Renderer, Error> {
        Renderer::with_source(shaders::SOURCE)
    }

    /// The same with another WGSL text of the same interface (the same
    /// surfaces, parameters and bindings as `shaders`), such as
    /// `unfiltered::SOURCE`, whose fragment entries point sample.
    pub fn with_source(source: &str) -> Result<Renderer, Error> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .map_err(|e| Error::NoAdapter(e.to_string()))?;
        Renderer::from_adapter(&adapter, source)
    }

    /// Opens a device on `adapter` (one that can present to a window, say)
    /// and builds the pipelines of `source`.
    pub fn from_adapter(adapter: &wgpu::Adapter, source: &str) -> Result<Renderer, Error> {
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
            .map_err(|e| Error::Gpu(format!("cannot open the device: {e}")))?;
        let scene_layout = shaders::gpu::scene_bind_group_layout(&device);
        let camera_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let id_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("object id"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let vertex = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("vertex"),
            source: wgpu::ShaderSource::Wgsl(VERTEX.into()),
        });
        let fragment = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("surfaces"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let mut surface_layouts = HashMap::new();
        let mut pipelines = HashMap::new();
        for (meta, entries) in shaders::SURFACES.iter().zip(shaders::gpu::SURFACE_LAYOUT_ENTRIES) {
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(meta.name),
                entries: &entries(),
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(meta.name),
                bind_group_layouts: &[Some(&scene_layout), Some(&layout), Some(&camera_layout)],
                immediate_size: 0,
            });
            let Some(entry) = meta.entry_point else { continue };
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(meta.name),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &vertex,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(vertex_layout())],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(depth_state()),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &fragment,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    targets: &[Some(COLOR.into())],
                }),
                multiview_mask: None,
                cache: None,
            });
            surface_layouts.insert(meta.name, layout);
            pipelines.insert(meta.name, pipeline);
        }
        let id_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ids"),
            bind_group_layouts: &[Some(&id_layout), None, Some(&camera_layout)],
            immediate_size: 0,
        });
        let id_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("ids"),
            layout: Some(&id_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &vertex,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(vertex_layout())],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(depth_state()),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &vertex,
                entry_point: Some("fs_id"),
                compilation_options: Default::default(),
                targets: &[Some(ID.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        Ok(Renderer {
            device,
            queue,
            info,
            scene_layout,
            camera_layout,
            id_layout,
            surface_layouts,
            pipelines,
            id_pipeline,
        })
    }

    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// The adapter, in words.
    pub fn describe(&self) -> String {
        format!("{} ({:?}, {})", self.info.name, self.info.backend, self.info.driver)
    }

    /// Uploads a texture in `shaders::gpu::TEXTURE_FORMAT` with its whole mip chain.
    fn upload(&self, name: &str, tex: &Texture) -> Result<wgpu::TextureView, Error> {
        let Some(first) = tex.levels.first() else {
            return Err(Error::Unsupported(format!("texture `{name}` has no levels")));
        };
        let desc = shaders::gpu::texture_descriptor(Some(name), first.width, first.height);
        if tex.levels.len() != desc.mip_level_count as usize {
            return Err(Error::Unsupported(format!(
                "texture `{name}` has {} mip levels where a {}x{} texture has {}",
                tex.levels.len(),
                first.width,
                first.height,
                desc.mip_level_count
            )));
        }
        let t = self.device.create_texture(&desc);
        for (k, level) in tex.levels.iter().enumerate() {
            if level.texels.len() != (level.width * level.height) as usize {
                return Err(Error::Unsupported(format!("texture `{name}`, level {k}: not width x height texels")));
            }
            self.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &t,
                    mip_level: k as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                bytemuck::cast_slice(&level.texels),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(16 * level.width),
                    rows_per_image: Some(level.height),
                },
                wgpu::Extent3d { width: level.width, height: level.height, depth_or_array_layers: 1 },
            );
        }
        Ok(t.create_view(&Default::default()))
    }

    /// Renders `frame` at `width` x `height`, one sample per pixel centre.
    pub fn render(&self, frame: &Frame, width: u32, height: u32) -> Result<Rendered, Error> {
        let d = &self.device;
        let buffer = |label: &str, bytes: &[u8], usage| {
            d.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: bytes, usage })
        };
        let c = &frame.camera;
        let camera = CameraUniform {
            position: f3(c.position),
            tan_half_fov: c.tan_half_fov as f32,
            forward: f3(c.forward),
            aspect: width as f32 / height as f32,
            right: f3(c.right),
            near: 1e-3,
            up: f3(c.up),
            far: 1e4,
        };
        let camera_buffer = buffer("camera", bytemuck::bytes_of(&camera), wgpu::BufferUsages::UNIFORM);
        let camera_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera"),
            layout: &self.camera_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: camera_buffer.as_entire_binding() }],
        });
        // The scene group, through the generated helper.
        let scene_buffer = buffer("scene", bytemuck::bytes_of(&frame.scene), wgpu::BufferUsages::UNIFORM);
        let lights: Vec<shaders::Light> =
            if frame.lights.is_empty() { vec![bytemuck::Zeroable::zeroed()] } else { frame.lights.clone() };
        let light_buffer = buffer("lights", bytemuck::cast_slice(&lights), wgpu::BufferUsages::STORAGE);
        if frame.projectors.len() != shaders::PROJECTORS.len() {
            return Err(Error::Unsupported(format!(
                "{} projector matrices for the module's {} projectors ({})",
                frame.projectors.len(),
                shaders::PROJECTORS.len(),
                shaders::PROJECTORS.join(", ")
            )));
        }
        // A uniform buffer may not be empty: one zero matrix when no surface projects.
        let mut projectors: Vec<[[f32; 4]; 4]> = frame.projectors.clone();
        if projectors.is_empty() {
            projectors.push([[0.0; 4]; 4]);
        }
        let projector_buffer = buffer("projectors", bytemuck::cast_slice(&projectors), wgpu::BufferUsages::UNIFORM);
        let scene_group = shaders::gpu::scene_bind_group(
            d,
            &self.scene_layout,
            &shaders::gpu::SceneResources {
                scene: &scene_buffer,
                lights: &light_buffer,
                projectors: &projector_buffer,
            },
        );
        let mut draws = Vec::new();
        for (k, o) in frame.objects.iter().enumerate() {
            let (Some(pipeline), Some(layout)) =
                (self.pipelines.get(o.surface.as_str()), self.surface_layouts.get(o.surface.as_str()))
            else {
                return Err(Error::Unsupported(format!("surface `{}` is not drawn by this app", o.surface)));
            };
            let meta = shaders::SURFACES.iter().find(|m| m.name == o.surface).expect("a pipeline's surface");
            if o.params.len() != meta.params_size as usize {
                return Err(Error::Unsupported(format!(
                    "object {k}: {} bytes of parameters for `{}`, whose Params has {}",
                    o.params.len(),
                    o.surface,
                    meta.params_size
                )));
            }
            if o.textures.len() != meta.textures.len() {
                return Err(Error::Unsupported(format!(
                    "object {k}: {} textures for `{}`, which reads {}",
                    o.textures.len(),
                    o.surface,
                    meta.textures.len()
                )));
            }
            let params = meta.params_binding.map(|b| (b, buffer(&o.surface, &o.params, wgpu::BufferUsages::UNIFORM)));
            let views: Vec<(u32, wgpu::TextureView)> = meta
                .textures
                .iter()
                .zip(&o.textures)
                .map(|(t, tex)| Ok((t.binding, self.upload(t.name, tex)?)))
                .collect::<Result<_, Error>>()?;
            let mut entries: Vec<wgpu::BindGroupEntry> = Vec::new();
            if let Some((b, buf)) = &params {
                entries.push(wgpu::BindGroupEntry { binding: *b, resource: buf.as_entire_binding() });
            }
            for (b, view) in &views {
                entries.push(wgpu::BindGroupEntry { binding: *b, resource: wgpu::BindingResource::TextureView(view) });
            }
            let group =
                d.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(&o.surface), layout, entries: &entries });
            let vertices = buffer("vertices", bytemuck::cast_slice(&o.mesh.vertices), wgpu::BufferUsages::VERTEX);
            let indices = buffer("indices", bytemuck::cast_slice(&o.mesh.indices), wgpu::BufferUsages::INDEX);
            let id = buffer("id", bytemuck::cast_slice(&[k as i32, 0, 0, 0]), wgpu::BufferUsages::UNIFORM);
            let id_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("id"),
                layout: &self.id_layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: id.as_entire_binding() }],
            });
            draws.push((pipeline, group, vertices, indices, o.mesh.indices.len() as u32, id_group));
        }
        let target = |format, usage| {
            d.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let copy = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let color = target(COLOR, copy);
        let ids = target(ID, copy);
        let depth = target(DEPTH, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let (color_view, id_view, depth_view) = (
            color.create_view(&Default::default()),
            ids.create_view(&Default::default()),
            depth.create_view(&Default::default()),
        );
        let mut encoder = d.create_command_encoder(&Default::default());
        let bg = frame.background;
        for pass_ids in [false, true] {
            let (view, clear) = if pass_ids {
                (&id_view, wgpu::Color { r: -1.0, g: 0.0, b: 0.0, a: 0.0 })
            } else {
                (&color_view, wgpu::Color { r: bg[0] as f64, g: bg[1] as f64, b: bg[2] as f64, a: 1.0 })
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: None,
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(2, &camera_group, &[]);
            for (pipeline, group, vertices, indices, count, id_group) in &draws {
                if pass_ids {
                    pass.set_pipeline(&self.id_pipeline);
                    pass.set_bind_group(0, id_group, &[]);
                } else {
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(0, &scene_group, &[]);
                    pass.set_bind_group(1, group, &[]);
                }
                pass.set_vertex_buffer(0, vertices.slice(..));
                pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..*count, 0, 0..1);
            }
        }
        let row = |bytes_per_pixel: u32| (width * bytes_per_pixel).div_ceil(256) * 256;
        let readback = |tex: &wgpu::Texture, bpp: u32, encoder: &mut wgpu::CommandEncoder| {
            let buf = d.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size: (row(bpp) * height) as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            encoder.copy_texture_to_buffer(
                tex.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &buf,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row(bpp)),
                        rows_per_image: Some(height),
                    },
                },
                wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            );
            buf
        };
        let color_buf = readback(&color, 16, &mut encoder);
        let id_buf = readback(&ids, 4, &mut encoder);
        self.queue.submit([encoder.finish()]);
        let read = |buf: &wgpu::Buffer, bpp: u32| -> Result<Vec<u8>, Error> {
            let slice = buf.slice(..);
            let (tx, rx) = std::sync::mpsc::channel();
            slice.map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
            d.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Error::Gpu(e.to_string()))?;
            rx.recv().map_err(|e| Error::Gpu(e.to_string()))?.map_err(|e| Error::Gpu(e.to_string()))?;
            let data = slice.get_mapped_range().map_err(|e| Error::Gpu(e.to_string()))?;
            let mut out = Vec::with_capacity((width * height * bpp) as usize);
            for y in 0..height {
                let start = (y * row(bpp)) as usize;
                out.extend_from_slice(&data[start..start + (width * bpp) as usize]);
            }
            Ok(out)
        };
        let color_bytes = read(&color_buf, 16)?;
        let id_bytes = read(&id_buf, 4)?;
        Ok(Rendered {
            width,
            height,
            pixels: bytemuck::pod_collect_to_vec(&color_bytes),
            ids: bytemuck::pod_collect_to_vec(&id_bytes),
        })
    }
}

/// Writes `value`'s components at the parameter's place in `bytes` (a
/// `Params` as bytes), as its WGSL type stores them.
pub fn write_param(bytes: &mut [u8], meta: &shaders::ParamMeta, value: &[f64]) {
    let at = meta.offset as usize;
    for (k, x) in value.iter().enumerate().take((meta.size / 4) as usize) {
        let word = match meta.wgsl_type {
            "i32" => (*x as i32).to_le_bytes(),
            "u32" => (*x as u32).to_le_bytes(),
            _ => (*x as f32).to_le_bytes(),
        };
        bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&word);
    }
}

/// A surface's `Params` bytes from its defaults.
pub fn default_params(meta: &shaders::SurfaceMeta) -> Vec<u8> {
    let mut bytes = vec![0u8; meta.params_size as usize];
    for p in meta.params {
        write_param(&mut bytes, p, p.default);
    }
    bytes
}

/// 8-bit sRGB of linear radiance (clamped), as `shadec render` writes PNGs.
pub fn to_png(r: &Rendered) -> image::RgbImage {
    let encode = |x: f32| {
        let x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 };
        let s = if x <= 0.0031308 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 };
        (s * 255.0 + 0.5) as u8
    };
    image::RgbImage::from_fn(r.width, r.height, |x, y| {
        let p = r.pixels[(y * r.width + x) as usize];
        image::Rgb([encode(p[0]), encode(p[1]), encode(p[2])])
    })
}
