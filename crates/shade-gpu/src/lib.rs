//! The GPU renderer: a scene of the reference ray caster ([`shade_render::Scene`])
//! rendered on whatever adapter wgpu finds.
//!
//! Every object's (specialized) surface is compiled by shade-wgsl into one
//! module (`Entry::None`); the ray caster in `raycast.wgsl` (camera, stratified
//! samples, spheres, planes and triangle meshes through the CPU's BVH,
//! ray differentials, shadow rays, accumulation) is appended to naga's text,
//! followed by generated code (`dispatch`): the loops over the scene's
//! objects, with only the intersection code of the shapes it has, and an
//! `rc_shade` that switches on the object's surface and calls its
//! `shade_<surface>`. Resources are bound as
//! docs/wgsl-interface.md says; the ray caster's own buffers are group 3.
//! The geometry is f32 here and f64 on the CPU, so silhouettes can differ;
//! elsewhere the two agree to the WGSL built-ins' accuracy (docs/accuracy.md).

mod dispatch;
pub mod parity;
pub mod plan;

use std::collections::HashMap;
use std::fmt;
use std::sync::Mutex;

use shade_ir::Program;
use shade_render::{Image, RenderOptions, Scene};
use shade_wgsl::{Entry, Options};

pub use plan::{Plan, PlanBinding, PlanParams, PlanResource};

/// The ray caster's WGSL (appended after the surfaces).
pub const RAYCAST_WGSL: &str = include_str!("raycast.wgsl");

/// The most lights the GPU renderer shades (`ShadeInput::visible` has 32 bits).
pub const MAX_LIGHTS: usize = 32;

/// The bind group of the ray caster's own resources.
pub const GROUP_RAYCAST: u32 = 3;

/// Rows per dispatch (keeps each dispatch short on real GPUs).
const BAND_ROWS: u32 = 64;

/// Why a scene was not rendered.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Error {
    /// wgpu found no adapter (or could not open a device on it).
    NoAdapter(String),
    /// The scene needs something the GPU renderer does not do.
    Unsupported(String),
    /// The surfaces did not compile, or the combined module was rejected.
    Compile(String),
    /// The device failed while rendering.
    Run(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NoAdapter(m) => write!(
                f,
                "no GPU adapter: {m}\nhelp: install a Vulkan driver; without a GPU, Mesa's CPU driver \
                 (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers libvulkan1`) works"
            ),
            Error::Unsupported(m) => write!(f, "the GPU renderer cannot render this scene: {m}"),
            Error::Compile(m) => write!(f, "{m}"),
            Error::Run(m) => write!(f, "GPU error: {m}"),
        }
    }
}

impl std::error::Error for Error {}

/// A rendered image and, per pixel, the object its first sample hit
/// (the index into `Scene::objects`, -1 for the background).
#[derive(Clone, Debug)]
pub struct Rendered {
    pub image: Image,
    pub ids: Vec<i32>,
    pub timing: Timing,
}

/// How long a render took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// Seconds the compute passes took on the device, summed from
    /// timestamp queries written at the start and end of each pass; `None`
    /// where the adapter has no timestamp queries.
    pub device_seconds: Option<f64>,
    /// Seconds from the first dispatch to the image read back, on the
    /// host's clock (the device's time plus submission and read-back).
    pub wall_seconds: f64,
    /// Seconds spent making the shader module and pipeline (0 when the
    /// module's pipeline was cached by an earlier render).
    pub pipeline_seconds: f64,
    /// Compute passes dispatched (one per band of rows).
    pub passes: u32,
}

/// The module for a scene: the surfaces' WGSL (one function per object),
/// the ray caster and the dispatch function, plus shade-wgsl's facts about it.
pub struct SceneModule {
    pub wgsl: String,
    pub output: shade_wgsl::Output,
}

/// The surface name object `k` gets in the module.
fn object_surface_name(k: usize, name: &str) -> String {
    format!("obj{k}_{name}")
}

/// How the scene's surfaces are compiled: no entry points, every object's
/// parameters in one uniform buffer, so that a scene of any number of
/// objects binds the same few buffers (see [`limits`]), and Perlin's table
/// in a uniform buffer (on llvmpipe a private array, read one SIMD lane at
/// a time, made the noise scenes 2 to 3 times slower).
pub fn module_options() -> Options {
    let layout = shade_wgsl::Layout {
        params: shade_wgsl::ParamBlocks::Packed,
        perm_table: shade_wgsl::PermTable::Uniform,
        ..Default::default()
    };
    Options { entry: Entry::None, layout, ..Default::default() }
}

/// Compiles the scene's surfaces into one module and appends the ray caster,
/// for a render whose parameter values are the scene's: objects that shade
/// alike share one case of `rc_shade` (see [`scene_module_live`] for a
/// module whose parameters change per object while it runs).
pub fn scene_module(scene: &Scene) -> Result<SceneModule, Error> {
    build_module(scene, true)
}

/// [`scene_module`] with a case of `rc_shade` for every object, each
/// reading its own parameter block: for a host that changes one object's
/// parameters while the module runs (the preview page's controls).
pub fn scene_module_live(scene: &Scene) -> Result<SceneModule, Error> {
    build_module(scene, false)
}

fn build_module(scene: &Scene, share_alike: bool) -> Result<SceneModule, Error> {
    if scene.lights.len() > MAX_LIGHTS {
        return Err(Error::Unsupported(format!(
            "it has {} lights; the GPU renderer shadows at most {MAX_LIGHTS} (ShadeInput::visible has 32 bits)",
            scene.lights.len()
        )));
    }
    let surfaces = scene
        .objects
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let mut t = o.surface.tree().clone();
            t.name = object_surface_name(k, &t.name);
            t
        })
        .collect();
    let program = Program { surfaces };
    let output = if scene.objects.is_empty() {
        None
    } else {
        Some(
            shade_wgsl::compile(&program, &module_options())
                .map_err(|e| Error::Compile(format!("cannot compile the scene's surfaces for the GPU: {e}")))?,
        )
    };
    let mut wgsl = String::new();
    let output = match output {
        Some(o) => {
            wgsl.push_str(o.code.text().unwrap_or_default());
            o
        }
        None => {
            // No objects: the library's ShadeInput alone (from a trivial module).
            let empty = shade_wgsl::Output {
                code: shade_wgsl::Code::Text(String::new()),
                surfaces: Vec::new(),
                bindings: Vec::new(),
            };
            wgsl.push_str(&shade_ir::shade_input_wgsl());
            empty
        }
    };
    wgsl.push('\n');
    wgsl.push_str(RAYCAST_WGSL);
    wgsl.push('\n');
    let kinds: Vec<plan::ObjectKind> = scene.objects.iter().map(|o| plan::ObjectKind::of(&o.shape)).collect();
    wgsl.push_str(&dispatch::intersect_wgsl(&kinds));
    wgsl.push('\n');
    // Objects that shade alike (same surface tree, parameters, projectors
    // and textures) share one case and one call: a SIMD device runs every
    // case that some lane of a group takes, so a case per object costs a
    // copy of the same code for each object a group of pixels sees.
    let mut cases: Vec<(usize, Vec<usize>)> = Vec::new();
    // By a key made once per object, so that a scene of many objects
    // groups in linear time.
    let mut by_key: HashMap<String, usize> = HashMap::new();
    for k in 0..output.surfaces.len() {
        let key = share_alike.then(|| shading_key(scene, k)).flatten();
        match key.as_ref().and_then(|key| by_key.get(key)) {
            Some(&case) => cases[case].1.push(k),
            None => {
                if let Some(key) = key {
                    by_key.insert(key, cases.len());
                }
                cases.push((k, vec![k]));
            }
        }
    }
    let cases: Vec<(String, Vec<usize>)> =
        cases.into_iter().map(|(first, ks)| (output.surfaces[first].function.clone(), ks)).collect();
    wgsl.push_str(&dispatch::shade_wgsl(&cases));
    Ok(SceneModule { wgsl, output })
}

/// What decides how object `k` shades every point: two objects with the
/// same key can share one surface function (with its parameter block,
/// projectors and textures). The key holds the checked tree, the parameter
/// values and projector matrices as written out, and the addresses of the
/// loaded textures (the texture cache shares one load per file).
fn shading_key(scene: &Scene, k: usize) -> Option<String> {
    let o = scene.objects.get(k)?;
    let texture = |t: &Option<std::sync::Arc<shade_eval::kernels::texture::Texture>>| {
        t.as_ref().map_or(0, |t| std::sync::Arc::as_ptr(t) as usize)
    };
    let textures: Vec<(usize, usize)> = o.textures.iter().map(|t| (texture(&t.srgb), texture(&t.linear))).collect();
    Some(format!("{:?}|{:?}|{:?}|{textures:?}", o.surface.tree(), o.params, o.projectors))
}

/// Validates WGSL text with naga (the same naga wgpu uses); the error with
/// its location.
pub fn validate(wgsl: &str) -> Result<(), String> {
    use wgpu::naga;
    let module = naga::front::wgsl::parse_str(wgsl).map_err(|e| e.emit_to_string(wgsl))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .map_err(|e| e.emit_to_string(wgsl))?;
    Ok(())
}

/// An open device.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    name: String,
    /// The device writes timestamp queries ([`Timing::device_seconds`]).
    timestamps: bool,
    /// Bind group layouts and pipeline per module text, made on the first
    /// render of a module.
    pipelines: Mutex<HashMap<String, Pipeline>>,
}

type Pipeline = (Vec<wgpu::BindGroupLayout>, wgpu::ComputePipeline);

impl Gpu {
    /// Opens the first adapter wgpu finds (a real GPU, or a CPU driver such
    /// as Mesa's lavapipe).
    pub fn open() -> Result<Gpu, Error> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| Error::NoAdapter(format!("wgpu found none ({e})")))?;
        let info = adapter.get_info();
        let name = format!("{} ({:?})", info.name, info.backend);
        // Timestamp queries where the adapter has them ([`Timing`]).
        let required_features = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("shade-gpu"),
            required_limits: adapter.limits(),
            required_features,
            ..Default::default()
        }))
        .map_err(|e| Error::NoAdapter(format!("cannot open a device on {name}: {e}")))?;
        let timestamps = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        Ok(Gpu { device, queue, name, timestamps, pipelines: Mutex::new(HashMap::new()) })
    }

    /// The adapter, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)".
    pub fn describe(&self) -> &str {
        &self.name
    }

    /// Whether renders measure their device time ([`Timing::device_seconds`]).
    pub fn has_timestamps(&self) -> bool {
        self.timestamps
    }

    fn buffer(&self, label: &str, bytes: &[u8], min: usize, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        let size = (bytes.len().max(min).max(16) as u64).div_ceil(16) * 16;
        let b = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if !bytes.is_empty() {
            self.queue.write_buffer(&b, 0, &pad4(bytes));
        }
        b
    }

    fn texture(&self, tex: &shade_eval::kernels::texture::Texture) -> wgpu::TextureView {
        let t = self.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: tex.width() as u32, height: tex.height() as u32, depth_or_array_layers: 1 },
            mip_level_count: tex.level_count() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for k in 0..tex.level_count() {
            let lvl = tex.level(k);
            let data: Vec<u8> = lvl.texels.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
            self.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &t,
                    mip_level: k as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &data,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(16 * lvl.width as u32),
                    rows_per_image: Some(lvl.height as u32),
                },
                wgpu::Extent3d { width: lvl.width as u32, height: lvl.height as u32, depth_or_array_layers: 1 },
            );
        }
        t.create_view(&Default::default())
    }

    /// Renders `scene` as [`shade_render::render`] does (`opts.f64` is
    /// ignored: the GPU computes in f32; `opts.filter` zeroes the
    /// footprints as on the CPU).
    pub fn render(&self, scene: &Scene, opts: &RenderOptions) -> Result<Rendered, Error> {
        let module = scene_module(scene)?;
        self.render_module(scene, opts, &module)
    }

    /// Renders with a module made by [`scene_module`]: executes the
    /// [`plan::plan`] of the render, in bands of rows.
    pub fn render_module(&self, scene: &Scene, opts: &RenderOptions, m: &SceneModule) -> Result<Rendered, Error> {
        let plan = plan::plan(scene, opts, m)?;
        self.execute(scene, opts, m, &plan)
    }

    /// Runs `plan` (of `scene` with module `m`) and reads the image back.
    pub fn execute(
        &self,
        scene: &Scene,
        opts: &RenderOptions,
        m: &SceneModule,
        plan: &Plan,
    ) -> Result<Rendered, Error> {
        let (w, h) = (plan.width, plan.height);
        let pixels = w as u64 * h as u64;
        let out_size = 16 * pixels;
        if out_size > self.device.limits().max_storage_buffer_binding_size as u64 {
            return Err(Error::Unsupported(format!("{w}x{h} is too large for one storage buffer on this device")));
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let output = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rc_output"),
            size: out_size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let mut layouts: Vec<Vec<wgpu::BindGroupLayoutEntry>> = vec![Vec::new(); 4];
        let mut resources: Vec<Vec<(u32, Res)>> = (0..4).map(|_| Vec::new()).collect();
        let mut camera_buf = None;
        for b in &plan.bindings {
            let g = b.group as usize;
            if g >= 4 {
                return Err(Error::Compile(format!("binding {} of group {} is out of range", b.binding, b.group)));
            }
            let (ty, res) = match &b.resource {
                PlanResource::Uniform(bytes) => {
                    let buf = self.buffer(&b.label, bytes, 16, wgpu::BufferUsages::UNIFORM);
                    if b.group == GROUP_RAYCAST && b.binding == plan::CAMERA_BINDING {
                        camera_buf = Some(buf.clone());
                    }
                    (uniform(), Res::Buf(buf))
                }
                PlanResource::Storage(bytes) => {
                    (storage(true), Res::Buf(self.buffer(&b.label, bytes, 16, wgpu::BufferUsages::STORAGE)))
                }
                PlanResource::Texture(tex) => (
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    Res::View(self.texture(tex)),
                ),
                PlanResource::Output(_) => (storage(false), Res::Out),
            };
            layouts[g].push(wgpu::BindGroupLayoutEntry {
                binding: b.binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty,
                count: None,
            });
            resources[g].push((b.binding, res));
        }
        let camera_buf = camera_buf.ok_or_else(|| Error::Compile("the plan has no camera uniform".into()))?;

        // The shader module and pipeline depend only on the WGSL (the
        // layouts follow from its bindings), so they are made once per
        // module and reused by later renders of it.
        let made = std::time::Instant::now();
        let cached = self.pipelines.lock().ok().and_then(|c| c.get(&m.wgsl).cloned());
        let fresh = cached.is_none();
        let (bgls, pipeline) = match cached {
            Some(c) => c,
            None => {
                let shader = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("shade-gpu scene"),
                    source: wgpu::ShaderSource::Wgsl(m.wgsl.clone().into()),
                });
                let bgls: Vec<wgpu::BindGroupLayout> = layouts
                    .iter()
                    .map(|e| {
                        self.device
                            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: None, entries: e })
                    })
                    .collect();
                let refs: Vec<Option<&wgpu::BindGroupLayout>> = bgls.iter().map(Some).collect();
                let pl = self.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: None,
                    bind_group_layouts: &refs,
                    immediate_size: 0,
                });
                let pipeline = self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(plan::ENTRY_POINT),
                    layout: Some(&pl),
                    module: &shader,
                    entry_point: Some(plan::ENTRY_POINT),
                    compilation_options: Default::default(),
                    cache: None,
                });
                (bgls, pipeline)
            }
        };
        let groups: Vec<wgpu::BindGroup> = (0..4)
            .map(|k| {
                let es: Vec<wgpu::BindGroupEntry> = resources[k]
                    .iter()
                    .map(|(b, r)| wgpu::BindGroupEntry {
                        binding: *b,
                        resource: match r {
                            Res::Buf(buf) => buf.as_entire_binding(),
                            Res::View(v) => wgpu::BindingResource::TextureView(v),
                            Res::Out => output.as_entire_binding(),
                        },
                    })
                    .collect();
                self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: None,
                    layout: &bgls[k],
                    entries: &es,
                })
            })
            .collect();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Compile(format!("the device rejects the scene's module or bindings: {e}")));
        }
        if fresh && let Ok(mut c) = self.pipelines.lock() {
            c.insert(m.wgsl.clone(), (bgls, pipeline.clone()));
        }
        let pipeline_seconds = if fresh { made.elapsed().as_secs_f64() } else { 0.0 };
        let passes = h.div_ceil(BAND_ROWS);
        // Two timestamps per pass (at most 4,096 queries: 2,048 bands).
        let queries = (self.timestamps && 2 * passes <= wgpu::QUERY_SET_MAX_QUERIES).then(|| {
            let count = 2 * passes;
            let bytes = u64::from(count) * wgpu::QUERY_SIZE as u64;
            let set = self.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass times"),
                ty: wgpu::QueryType::Timestamp,
                count,
            });
            let resolve = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pass times"),
                size: bytes,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let read = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pass times read back"),
                size: bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            (set, resolve, read, count, bytes)
        });
        let started = std::time::Instant::now();
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: out_size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let n = plan.strata;
        let mut row0 = 0;
        let mut band = 0u32;
        while row0 < h {
            let rows = BAND_ROWS.min(h - row0);
            let cam = plan::camera_bytes(scene, &scene.camera, opts, (w, h), n, row0, (0, n * n));
            self.queue.write_buffer(&camera_buf, 0, &cam);
            let mut enc = self.device.create_command_encoder(&Default::default());
            {
                let timestamp_writes = queries.as_ref().map(|(set, ..)| wgpu::ComputePassTimestampWrites {
                    query_set: set,
                    beginning_of_pass_write_index: Some(2 * band),
                    end_of_pass_write_index: Some(2 * band + 1),
                });
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes });
                pass.set_pipeline(&pipeline);
                for (k, bg) in groups.iter().enumerate() {
                    pass.set_bind_group(k as u32, bg, &[]);
                }
                let (x, y, z) = plan.workgroups(rows);
                pass.dispatch_workgroups(x, y, z);
            }
            if row0 + rows >= h {
                enc.copy_buffer_to_buffer(&output, 0, &readback, 0, out_size);
                if let Some((set, resolve, read, count, bytes)) = &queries {
                    enc.resolve_query_set(set, 0..*count, resolve, 0);
                    enc.copy_buffer_to_buffer(resolve, 0, read, 0, *bytes);
                }
            }
            self.queue.submit([enc.finish()]);
            self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Error::Run(e.to_string()))?;
            row0 += rows;
            band += 1;
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Run(e.to_string()));
        }
        let (tx, rx) = std::sync::mpsc::channel();
        readback.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Error::Run(e.to_string()))?;
        rx.recv()
            .map_err(|e| Error::Run(e.to_string()))?
            .map_err(|e| Error::Run(format!("cannot read the image back: {e}")))?;
        let data = readback.slice(..).get_mapped_range().map_err(|e| Error::Run(e.to_string()))?.to_vec();
        let wall_seconds = started.elapsed().as_secs_f64();
        let device_seconds = match &queries {
            Some((_, _, read, ..)) => Some(self.pass_seconds(read)?),
            None => None,
        };
        let timing = Timing { device_seconds, wall_seconds, pipeline_seconds, passes };
        let f: Vec<f32> = data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        let mut px = Vec::with_capacity(pixels as usize);
        let mut ids = Vec::with_capacity(pixels as usize);
        for p in f.chunks_exact(4) {
            px.push([p[0], p[1], p[2]]);
            ids.push(p[3] as i32);
        }
        Ok(Rendered { image: Image { width: w, height: h, pixels: px }, ids, timing })
    }

    /// The summed durations of the passes whose start and end timestamps
    /// `read` holds, in seconds.
    fn pass_seconds(&self, read: &wgpu::Buffer) -> Result<f64, Error> {
        let (tx, rx) = std::sync::mpsc::channel();
        read.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| Error::Run(e.to_string()))?;
        rx.recv()
            .map_err(|e| Error::Run(e.to_string()))?
            .map_err(|e| Error::Run(format!("cannot read the pass times back: {e}")))?;
        let bytes = read.slice(..).get_mapped_range().map_err(|e| Error::Run(e.to_string()))?.to_vec();
        let ticks: Vec<u64> =
            bytes.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect();
        let period = f64::from(self.queue.get_timestamp_period());
        Ok(ticks.chunks_exact(2).map(|p| p[1].saturating_sub(p[0]) as f64).sum::<f64>() * period * 1e-9)
    }
}

enum Res {
    Buf(wgpu::Buffer),
    View(wgpu::TextureView),
    Out,
}

fn uniform() -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

fn storage(read_only: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only },
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

fn pad4(bytes: &[u8]) -> Vec<u8> {
    let mut v = bytes.to_vec();
    v.resize(bytes.len().div_ceil(16) * 16, 0);
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use plan::flatten;

    /// A scene with every shape kind, a texture, a projector and phong.
    fn scene() -> Scene {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
        let path = root.join("projector.toml");
        let text = std::fs::read_to_string(&path).expect("scene");
        shade_render::load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)))
    }

    #[test]
    fn combined_module_validates() {
        for name in ["projector.toml", "mesh.toml", "default.toml", "bump.toml"] {
            let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
            let path = root.join(name);
            let text = std::fs::read_to_string(&path).expect("scene");
            let s = shade_render::load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
            let m = scene_module(&s).expect("module");
            validate(&m.wgsl).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(m.output.surfaces.len(), s.objects.len());
            assert!(m.wgsl.contains("fn rc_shade("));
        }
    }

    #[test]
    fn objects_that_shade_alike_share_a_case() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
        // marble_far: every sphere has the same surface and parameters.
        let path = root.join("marble_far.toml");
        let text = std::fs::read_to_string(&path).expect("scene");
        let s = shade_render::load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
        let m = scene_module(&s).expect("module");
        validate(&m.wgsl).unwrap_or_else(|e| panic!("{e}"));
        let n = s.objects.len();
        assert!(n > 1);
        let all: Vec<String> = (0..n).map(|k| format!("{k}u")).collect();
        let rc_shade = &m.wgsl[m.wgsl.find("fn rc_shade(").expect("rc_shade")..];
        assert!(rc_shade.contains(&format!("case {}: {{", all.join(", "))), "{rc_shade}");
        // A live module (the preview page changes one object's parameters
        // while it runs) keeps a case per object.
        let live = scene_module_live(&s).expect("module");
        let rc_live = &live.wgsl[live.wgsl.find("fn rc_shade(").expect("rc_shade")..];
        for k in 0..n {
            assert!(rc_live.contains(&format!("case {k}u: {{")), "{rc_live}");
        }
        // wood: the ball's parameters differ from the block's.
        let path = root.join("wood.toml");
        let text = std::fs::read_to_string(&path).expect("scene");
        let s = shade_render::load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
        let m = scene_module(&s).expect("module");
        let rc_shade = &m.wgsl[m.wgsl.find("fn rc_shade(").expect("rc_shade")..];
        assert!(rc_shade.contains("case 0u: {") && rc_shade.contains("case 1u: {"), "{rc_shade}");
    }

    #[test]
    fn scene_without_objects_validates() {
        let mut s = scene();
        s.objects.clear();
        let m = scene_module(&s).expect("module");
        validate(&m.wgsl).unwrap_or_else(|e| panic!("{e}"));
        assert!(m.output.bindings.is_empty());
    }

    #[test]
    fn refuses_more_than_32_lights() {
        let mut s = scene();
        s.lights = vec![(DVec3::ONE, DVec3::ONE); 33];
        let e = scene_module(&s).err().expect("refused");
        assert!(e.to_string().contains("at most 32"), "{e}");
    }

    /// The camera uniform's size and the offset of `sample_first` that
    /// executors write, against naga's layout of `RcCamera`.
    #[test]
    fn camera_layout_matches_the_wgsl() {
        use wgpu::naga;
        let s = scene();
        let m = scene_module(&s).expect("module");
        let module = naga::front::wgsl::parse_str(&m.wgsl).expect("parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).expect("layout");
        let (handle, ty) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("RcCamera")).expect("RcCamera");
        assert_eq!(layouter[handle].size as usize, plan::CAMERA_SIZE);
        let naga::TypeInner::Struct { members, .. } = &ty.inner else { panic!("not a struct") };
        let off = |n: &str| members.iter().find(|x| x.name.as_deref() == Some(n)).expect(n).offset as usize;
        assert_eq!(off("sample_first"), plan::CAMERA_SAMPLE_OFFSET);
        assert_eq!(off("sample_count"), plan::CAMERA_SAMPLE_OFFSET + 4);
        let cam = plan::camera_bytes(&s, &s.camera, &RenderOptions::default(), (8, 4), 2, 0, (1, 3));
        assert_eq!(cam.len(), plan::CAMERA_SIZE);
        assert_eq!(&cam[plan::CAMERA_SAMPLE_OFFSET..plan::CAMERA_SAMPLE_OFFSET + 8], &[1, 0, 0, 0, 3, 0, 0, 0]);
    }

    /// The plan binds every resource of the module and the ray caster's eight.
    #[test]
    fn plan_binds_the_module_and_the_ray_caster() {
        let s = scene();
        let m = scene_module(&s).expect("module");
        let opts = RenderOptions { spp: 4, size: Some((16, 8)), ..Default::default() };
        let p = plan::plan(&s, &opts, &m).expect("plan");
        assert_eq!((p.width, p.height, p.strata), (16, 8, 2));
        assert_eq!(p.bindings.len(), m.output.bindings.len() + 8);
        assert_eq!(
            p.params.len(),
            m.output.bindings.iter().filter(|b| matches!(b.resource, shade_wgsl::Resource::Params { .. })).count()
        );
        let out =
            p.bindings.iter().find(|b| b.group == GROUP_RAYCAST && b.binding == plan::OUTPUT_BINDING).expect("output");
        assert!(matches!(out.resource, PlanResource::Output(n) if n == 16 * 16 * 8));
    }

    /// Every gallery scene binds no more than WebGPU's default limits allow
    /// a stage (a browser on SwiftShader gives no more), marble_far's
    /// eleven objects with parameters included: their blocks share one
    /// uniform buffer.
    #[test]
    fn gallery_scenes_fit_webgpu_default_limits() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
        let mut names: Vec<_> = std::fs::read_dir(&root)
            .expect("examples/scenes")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        names.sort();
        assert!(names.len() >= 19, "{names:?}");
        let mut most_blocks = 0;
        for path in names {
            let text = std::fs::read_to_string(&path).expect("scene");
            // Specialized (`render --gpu`) and with every parameter a
            // uniform (`serve`).
            for specialize in [true, false] {
                let s = shade_render::load::load_scene_with(&path, &text, None, specialize)
                    .unwrap_or_else(|e| panic!("{}", e.render(false)));
                let m = scene_module(&s).expect("module");
                let p = plan::plan(&s, &RenderOptions::default(), &m).expect("plan");
                let u = p.usage();
                eprintln!("{} (specialized {specialize}): {u:?}, {} parameter blocks", path.display(), p.params.len());
                let over = u.over(&plan::WEBGPU_DEFAULT_LIMITS);
                assert!(over.is_empty(), "{}: {}", path.display(), over.join("; "));
                let uniforms = p.bindings.iter().filter(|b| matches!(b.resource, PlanResource::Uniform(_))).count();
                assert_eq!(uniforms as u32, u.uniform_buffers);
                // sh_scene, sh_projectors, the camera and the one parameter buffer at most.
                assert!(u.uniform_buffers <= 4, "{}: {u:?}", path.display());
                most_blocks = most_blocks.max(p.params.len());
            }
        }
        assert!(most_blocks > plan::WEBGPU_DEFAULT_LIMITS.uniform_buffers as usize, "a scene has {most_blocks} blocks");
    }

    #[test]
    fn limits_name_what_is_over() {
        let u = plan::StageLimits { uniform_buffers: 13, ..plan::WEBGPU_DEFAULT_LIMITS };
        assert_eq!(u.over(&plan::WEBGPU_DEFAULT_LIMITS), vec!["13 uniform buffers, at most 12".to_string()]);
        assert!(plan::WEBGPU_DEFAULT_LIMITS.over(&plan::WEBGPU_DEFAULT_LIMITS).is_empty());
    }

    #[test]
    fn flattened_layout_sizes() {
        let s = scene();
        let f = flatten(&s);
        assert_eq!(f.objects.len(), 80 * s.objects.len());
        assert_eq!(f.vertices.len() % 80, 0);
        assert_eq!(f.triangles.len() % 48, 0);
        assert_eq!(f.nodes.len() % 32, 0);
        assert_eq!(f.leaves.len() % 48, 0);
    }
}
