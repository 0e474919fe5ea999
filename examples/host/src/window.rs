//! The frame in a window (feature `window`): drawn by the same pipelines
//! as the PNG path, at the window's size, then shown with a blit into the
//! window's surface. Drag with the left button to turn the camera around
//! the point it looks at; Escape or closing the window quits.

use std::sync::Arc;

use glam::{DQuat, DVec3};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use crate::{Camera, Frame, Renderer};

const BLIT: &str = r#"
@group(0) @binding(0) var image: texture_2d<f32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

// Linear radiance, clamped; an sRGB surface encodes it.
@fragment
fn fs_linear(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let c = textureLoad(image, vec2<i32>(p.xy), 0).rgb;
    return vec4<f32>(clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
}

// The same, encoded to sRGB here for a surface that does not.
@fragment
fn fs_encode(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let c = clamp(textureLoad(image, vec2<i32>(p.xy), 0).rgb, vec3<f32>(0.0), vec3<f32>(1.0));
    let s = select(1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055, 12.92 * c, c <= vec3<f32>(0.0031308));
    return vec4<f32>(s, 1.0);
}
"#;

/// Opens a window showing `frame` until it is closed.
pub fn run(frame: Frame, title: &str) -> Result<(), String> {
    let event_loop = EventLoop::new().map_err(|e| format!("cannot open a window: {e}"))?;
    let mut app = App { frame, title: title.to_string(), state: None, error: None, drag: None };
    event_loop.run_app(&mut app).map_err(|e| e.to_string())?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct App {
    frame: Frame,
    title: String,
    state: Option<State>,
    error: Option<String>,
    /// The cursor's last position while the left button is down.
    drag: Option<Option<(f64, f64)>>,
}

struct State {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
    blit: wgpu::RenderPipeline,
}

impl State {
    fn new(event_loop: &ActiveEventLoop, title: &str) -> Result<State, String> {
        let attributes =
            Window::default_attributes().with_title(title).with_inner_size(winit::dpi::LogicalSize::new(640.0, 480.0));
        let window = Arc::new(event_loop.create_window(attributes).map_err(|e| format!("cannot open a window: {e}"))?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            display: Some(Box::new(event_loop.owned_display_handle())),
            ..wgpu::InstanceDescriptor::new_without_display_handle_from_env()
        });
        let surface =
            instance.create_surface(window.clone()).map_err(|e| format!("cannot draw into the window: {e}"))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| format!("no GPU adapter can draw into the window: {e}"))?;
        let renderer = Renderer::from_adapter(&adapter, crate::shaders::SOURCE).map_err(|e| e.to_string())?;
        let size = window.inner_size();
        let config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or("the adapter cannot present to this window")?;
        let caps = surface.get_capabilities(&adapter);
        let srgb = caps.formats.iter().copied().find(|f| f.is_srgb());
        let config = wgpu::SurfaceConfiguration { format: srgb.unwrap_or(config.format), ..config };
        surface.configure(renderer.device(), &config);
        let device = renderer.device();
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blit"),
            source: wgpu::ShaderSource::Wgsl(BLIT.into()),
        });
        let blit = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("blit"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(if config.format.is_srgb() { "fs_linear" } else { "fs_encode" }),
                compilation_options: Default::default(),
                targets: &[Some(config.format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        Ok(State { window, surface, config, renderer, blit })
    }

    fn draw(&mut self, frame: &Frame) -> Result<(), String> {
        let (w, h) = (self.config.width, self.config.height);
        let image = self.renderer.render(frame, w, h).map_err(|e| e.to_string())?;
        let device = self.renderer.device();
        let queue = self.renderer.queue();
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("image"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        queue.write_texture(
            texture.as_image_copy(),
            bytemuck::cast_slice(&image.pixels),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(16 * w), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        let view = texture.create_view(&Default::default());
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("blit"),
            layout: &self.blit.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) }],
        });
        let target = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(device, &self.config);
                self.window.request_redraw();
                return Ok(());
            }
            // Occluded or timed out: the next redraw tries again.
            _ => return Ok(()),
        };
        let target_view = target.texture.create_view(&Default::default());
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("blit"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.blit);
            pass.set_bind_group(0, &group, &[]);
            pass.draw(0..3, 0..1);
        }
        queue.submit([encoder.finish()]);
        self.window.pre_present_notify();
        queue.present(target);
        Ok(())
    }
}

/// Turns the camera around the point it looks at: `yaw` about the world's
/// up axis, `pitch` about the camera's right axis (radians).
fn orbit(c: &mut Camera, yaw: f64, pitch: f64) {
    // The point of the view axis nearest the origin (or 5 units ahead).
    let t = -c.position.dot(c.forward);
    let target = c.position + c.forward * if t > 1e-3 { t } else { 5.0 };
    let r = DQuat::from_axis_angle(DVec3::Y, yaw) * DQuat::from_axis_angle(c.right, pitch);
    let offset = r * (c.position - target);
    let forward = (-offset).normalize();
    // Keep clear of the poles, where right would vanish.
    if forward.dot(DVec3::Y).abs() > 0.995 {
        return;
    }
    c.position = target + offset;
    c.forward = forward;
    c.right = forward.cross(DVec3::Y).normalize();
    c.up = c.right.cross(forward);
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        match State::new(event_loop, &self.title) {
            Ok(s) => {
                s.window.request_redraw();
                self.state = Some(s);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(state) = self.state.as_mut() else { return };
        match event {
            WindowEvent::CloseRequested
            | WindowEvent::KeyboardInput {
                event: KeyEvent { logical_key: Key::Named(NamedKey::Escape), state: ElementState::Pressed, .. },
                ..
            } => event_loop.exit(),
            WindowEvent::Resized(size) => {
                state.config.width = size.width.max(1);
                state.config.height = size.height.max(1);
                state.surface.configure(state.renderer.device(), &state.config);
                state.window.request_redraw();
            }
            WindowEvent::MouseInput { state: button_state, button: MouseButton::Left, .. } => {
                self.drag = (button_state == ElementState::Pressed).then_some(None);
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let Some(last) = self.drag.as_mut() {
                    if let Some((x, y)) = *last {
                        orbit(&mut self.frame.camera, -(position.x - x) * 0.01, -(position.y - y) * 0.01);
                        let p = self.frame.camera.position;
                        self.frame.scene.eye = [p.x as f32, p.y as f32, p.z as f32];
                        state.window.request_redraw();
                    }
                    *last = Some((position.x, position.y));
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = state.draw(&self.frame) {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }
}
