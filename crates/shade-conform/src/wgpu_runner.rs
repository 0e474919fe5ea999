//! [`WgpuRunner`]: runs a [`shade_job::Job`] through wgpu on the first
//! adapter it finds (Mesa's lavapipe where there is no GPU).

use shade_job::{Job, ResourceKind, RunError, Runner};

/// The Debian package that provides a Vulkan adapter without a GPU.
pub const ADAPTER_PACKAGE: &str = "mesa-vulkan-drivers";

/// A wgpu device and queue.
pub struct WgpuRunner {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
}

impl WgpuRunner {
    /// Opens the default adapter; `Err` says why there is none.
    pub fn new() -> Result<WgpuRunner, String> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::default(),
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| format!("no wgpu adapter ({e}); install `{ADAPTER_PACKAGE}` for Mesa's lavapipe"))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(
            adapter.request_device(&wgpu::DeviceDescriptor { required_limits: adapter.limits(), ..Default::default() }),
        )
        .map_err(|e| format!("cannot open the wgpu device on {}: {e}", info.name))?;
        Ok(WgpuRunner { device, queue, info })
    }

    fn buffer(&self, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        let size = (bytes.len().max(16) as u64).div_ceil(16) * 16;
        let b = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut padded = bytes.to_vec();
        padded.resize(size as usize, 0);
        self.queue.write_buffer(&b, 0, &padded);
        b
    }

    fn texture(&self, t: &shade_job::Texture) -> Result<wgpu::TextureView, RunError> {
        let base = t.levels.first().ok_or_else(|| RunError::Run("texture without levels".into()))?;
        let tex = self.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: base.width, height: base.height, depth_or_array_layers: 1 },
            mip_level_count: t.levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (k, lvl) in t.levels.iter().enumerate() {
            let data: Vec<u8> = lvl.texels.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
            self.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &tex,
                    mip_level: k as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &data,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(16 * lvl.width),
                    rows_per_image: Some(lvl.height),
                },
                wgpu::Extent3d { width: lvl.width, height: lvl.height, depth_or_array_layers: 1 },
            );
        }
        Ok(tex.create_view(&Default::default()))
    }
}

enum Bound {
    Buf(wgpu::Buffer),
    View(wgpu::TextureView),
}

impl Runner for WgpuRunner {
    fn describe(&self) -> String {
        format!("wgpu: {} ({}), {:?}", self.info.name, self.info.driver_info, self.info.backend)
    }

    fn run(&mut self, job: &Job) -> Result<Vec<Vec<u8>>, RunError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(&job.label),
            source: wgpu::ShaderSource::Wgsl(job.wgsl.clone().into()),
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RunError::Compile(e.to_string()));
        }
        let groups = job.resources.iter().map(|r| r.group + 1).max().unwrap_or(0) as usize;
        let mut layouts: Vec<Vec<wgpu::BindGroupLayoutEntry>> = vec![Vec::new(); groups];
        let mut bound: Vec<Bound> = Vec::new();
        let mut readbacks: Vec<(usize, u64)> = Vec::new();
        for (k, r) in job.resources.iter().enumerate() {
            let (ty, b) = match &r.kind {
                ResourceKind::Uniform(bytes) => (
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    Bound::Buf(self.buffer(bytes, wgpu::BufferUsages::UNIFORM)),
                ),
                ResourceKind::Storage { data, read_only } => {
                    if !read_only {
                        readbacks.push((k, data.len() as u64));
                    }
                    (
                        wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Storage { read_only: *read_only },
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        Bound::Buf(self.buffer(data, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC)),
                    )
                }
                ResourceKind::Texture(t) => (
                    wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    Bound::View(self.texture(t)?),
                ),
            };
            layouts[r.group as usize].push(wgpu::BindGroupLayoutEntry {
                binding: r.binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty,
                count: None,
            });
            bound.push(b);
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let bgls: Vec<wgpu::BindGroupLayout> = layouts
            .iter()
            .map(|e| self.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: None, entries: e }))
            .collect();
        let refs: Vec<Option<&wgpu::BindGroupLayout>> = bgls.iter().map(Some).collect();
        let pl = self.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &refs,
            immediate_size: 0,
        });
        let pipeline = self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(&job.label),
            layout: Some(&pl),
            module: &module,
            entry_point: Some(&job.entry_point),
            compilation_options: Default::default(),
            cache: None,
        });
        let bind_groups: Vec<wgpu::BindGroup> = (0..groups)
            .map(|g| {
                let entries: Vec<wgpu::BindGroupEntry> = job
                    .resources
                    .iter()
                    .zip(&bound)
                    .filter(|(r, _)| r.group as usize == g)
                    .map(|(r, b)| wgpu::BindGroupEntry {
                        binding: r.binding,
                        resource: match b {
                            Bound::Buf(buf) => buf.as_entire_binding(),
                            Bound::View(v) => wgpu::BindingResource::TextureView(v),
                        },
                    })
                    .collect();
                self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: None,
                    layout: &bgls[g],
                    entries: &entries,
                })
            })
            .collect();
        let mut enc = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            for (k, bg) in bind_groups.iter().enumerate() {
                pass.set_bind_group(k as u32, bg, &[]);
            }
            let [x, y, z] = job.workgroups;
            pass.dispatch_workgroups(x, y, z);
        }
        let mut staging = Vec::new();
        for &(k, len) in &readbacks {
            let Bound::Buf(src) = &bound[k] else { unreachable!("storage resources are buffers") };
            let size = src.size();
            let dst = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            enc.copy_buffer_to_buffer(src, 0, &dst, 0, size);
            staging.push((dst, len));
        }
        self.queue.submit([enc.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RunError::Run(e.to_string()));
        }
        for (dst, _) in &staging {
            dst.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        }
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| RunError::Run(e.to_string()))?;
        let mut out = Vec::new();
        for (dst, len) in &staging {
            let data = dst.slice(..).get_mapped_range().map_err(|e| RunError::Run(format!("{e:?}")))?;
            out.push(data[..*len as usize].to_vec());
        }
        Ok(out)
    }
}
