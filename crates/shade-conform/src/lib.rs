//! Conformance of the WGSL back end against the f64 interpreter.
//!
//! A [`Probe`] is a program (one or more surfaces), the environment each
//! surface reads (lights, textures, projectors) and a list of shading
//! points in f64. [`run_probe`] evaluates every surface at every point with
//! the interpreter in f64 (the reference) and in f32 (on the points rounded
//! to f32), and, given a [`shade_job::Runner`], on a WGSL implementation:
//! the surfaces are compiled by `shade_wgsl` with no entry point and this
//! crate appends its own compute entry (see [`conform_entry`]) that writes
//! each surface's value and a word of flags per value, set where a
//! component's exponent bits are all ones (`bitcast<u32>`), so NaN and Inf
//! are found on the GPU side by every runner, never with `x != x`.
//!
//! [`builtins`] runs every overload of the built-in table on a grid of
//! inputs with the extreme cases of the numerics notes; [`stress`] runs the
//! built-ins and the example surfaces on extreme and stiff cases and
//! reports error amplification; [`extreme`] runs the extreme cases 1-16 of
//! the numerics notes with their documented ranges and bounds;
//! [`bandlimit`] runs the band-limited form of each smoothing rule. All take
//! `&mut dyn Runner`, so any WGSL implementation (wgpu here, a browser
//! elsewhere) plugs in.

pub mod bandlimit;
pub mod builtins;
pub mod corpus;
pub mod differential;
pub mod extreme;
pub mod points;
pub mod stress;
mod wgpu_runner;

use std::sync::Arc;

use shade_eval::kernels::mapping::Mat4;
use shade_eval::kernels::vec::V3;
use shade_eval::{Batch, Env, Light, ShadingPoint, SlotTextures, Surface, Workspace};
use shade_ir::{Constant, Program};
use shade_job::{Job, Level, Resource, ResourceKind, RunError, Runner, Texture};
pub use wgpu_runner::{ADAPTER_PACKAGE, WgpuRunner};

/// The environment of one surface in f64 (textures are f32 in both).
#[derive(Clone, Debug)]
pub struct SurfaceEnv {
    pub params: Vec<Constant>,
    pub textures: Vec<SlotTextures>,
    pub projectors: Vec<Mat4<f64>>,
}

/// What every probe shares: the lights and the ambient radiance.
#[derive(Clone, Debug)]
pub struct Lighting {
    pub lights: Vec<Light<f64>>,
    pub ambient: V3<f64>,
}

impl Default for Lighting {
    /// Two lights, as the renderer's default scene has.
    fn default() -> Self {
        Lighting {
            lights: vec![
                Light { position: V3::new(4.0, 5.0, 6.0), color: V3::new(40.0, 38.0, 35.0) },
                Light { position: V3::new(-5.0, 2.0, 3.0), color: V3::new(10.0, 12.0, 15.0) },
            ],
            ambient: V3::new(0.1, 0.12, 0.15),
        }
    }
}

/// Surfaces, their environments and the points to shade.
#[derive(Clone, Debug)]
pub struct Probe {
    pub label: String,
    pub program: Program,
    /// One per surface of `program`, in order.
    pub envs: Vec<SurfaceEnv>,
    pub lighting: Lighting,
    pub points: Vec<ShadingPoint<f64>>,
}

/// Results of a probe: `[surface][point]` radiance (3 components).
#[derive(Clone, Debug)]
pub struct Results {
    pub f64: Vec<Vec<[f64; 3]>>,
    pub f32: Vec<Vec<[f64; 3]>>,
    /// The runner's values, if one ran.
    pub gpu: Option<Vec<Vec<[f64; 3]>>>,
    /// The runner's flags `[surface][point]`: bit c set where component c
    /// was NaN or Inf (exponent bits all ones).
    pub gpu_flags: Option<Vec<Vec<u32>>>,
    /// f32 interpreter values that are NaN or Inf (must be none).
    pub f32_nonfinite: usize,
}

/// Rounds a shading point to f32 (as a GPU receives it).
pub fn to_f32(p: &ShadingPoint<f64>) -> ShadingPoint<f32> {
    p.convert()
}

/// The f64 point of an f32 one (exact).
pub fn to_f64(p: &ShadingPoint<f32>) -> ShadingPoint<f64> {
    p.convert()
}

pub(crate) fn env_f64(e: &SurfaceEnv, l: &Lighting) -> Env<f64> {
    Env {
        params: e.params.clone(),
        textures: e.textures.clone(),
        projectors: e.projectors.clone(),
        lights: l.lights.clone(),
        ambient: l.ambient,
    }
}

fn env_f32(e: &SurfaceEnv, l: &Lighting) -> Env<f32> {
    let v3 = |v: V3<f64>| V3::new(v.x as f32, v.y as f32, v.z as f32);
    Env {
        params: e.params.clone(),
        textures: e.textures.clone(),
        projectors: e.projectors.iter().map(|m| m.map(|r| r.map(|x| x as f32))).collect(),
        lights: l.lights.iter().map(|x| Light { position: v3(x.position), color: v3(x.color) }).collect(),
        ambient: v3(l.ambient),
    }
}

/// The interpreter's value of `surface` at each point, in f64.
pub fn eval_f64(surface: &Surface, env: &Env<f64>, points: &[ShadingPoint<f64>]) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(points.len());
    let mut ws = Workspace::new();
    for chunk in points.chunks(1024) {
        let mut batch = Batch::new();
        for p in chunk {
            batch.push(p);
        }
        let col = surface.eval(env, &batch, &mut ws);
        for i in 0..chunk.len() {
            out.push([0, 1, 2].map(|c| col.get(c, i, chunk.len())));
        }
    }
    out
}

fn eval_f32(surface: &Surface, env: &Env<f32>, points: &[ShadingPoint<f32>]) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(points.len());
    let mut ws = Workspace::new();
    for chunk in points.chunks(1024) {
        let mut batch = Batch::new();
        for p in chunk {
            batch.push(p);
        }
        let col = surface.eval(env, &batch, &mut ws);
        for i in 0..chunk.len() {
            out.push([0, 1, 2].map(|c| col.get(c, i, chunk.len()) as f64));
        }
    }
    out
}

/// Expanded, verified surfaces of a probe.
pub fn surfaces(program: &Program) -> Result<Vec<Surface>, String> {
    program.surfaces.iter().map(|t| Surface::new(t).map_err(|e| format!("{}: {e}", t.name))).collect()
}

/// Runs a probe: f64 and f32 on the interpreter, and on `runner` if given.
pub fn run_probe(probe: &Probe, runner: Option<&mut dyn Runner>) -> Result<Results, String> {
    let surfaces = surfaces(&probe.program)?;
    let pts32: Vec<ShadingPoint<f32>> = probe.points.iter().map(to_f32).collect();
    let mut f64s = Vec::new();
    let mut f32s = Vec::new();
    let mut f32_nonfinite = 0;
    for (s, e) in surfaces.iter().zip(&probe.envs) {
        f64s.push(eval_f64(s, &env_f64(e, &probe.lighting), &probe.points));
        let v = eval_f32(s, &env_f32(e, &probe.lighting), &pts32);
        f32_nonfinite += v.iter().flatten().filter(|x| !x.is_finite()).count();
        f32s.push(v);
    }
    let (gpu, gpu_flags) = match runner {
        None => (None, None),
        Some(r) => {
            let (job, per_point) = build_job(probe, &pts32)?;
            let out = r.run(&job).map_err(|e: RunError| format!("{}: {e}", probe.label))?;
            let values = shade_job::bytes_f32(&out[0]);
            let flags = shade_job::bytes_u32(&out[1]);
            let n = probe.points.len();
            let mut g = vec![Vec::with_capacity(n); per_point];
            let mut f = vec![Vec::with_capacity(n); per_point];
            for i in 0..n {
                for s in 0..per_point {
                    let k = i * per_point + s;
                    g[s].push([0, 1, 2].map(|c| values[4 * k + c] as f64));
                    f[s].push(flags[k]);
                }
            }
            (Some(g), Some(f))
        }
    };
    Ok(Results { f64: f64s, f32: f32s, gpu, gpu_flags, f32_nonfinite })
}

fn put(buf: &mut [u8], off: usize, v: &[f32]) {
    for (k, x) in v.iter().enumerate() {
        buf[off + 4 * k..off + 4 * k + 4].copy_from_slice(&x.to_le_bytes());
    }
}

/// Size of `ShadeInput` (docs/wgsl-interface.md): `shade_ir::SHADE_INPUT_SIZE`.
pub const SHADE_INPUT_SIZE: usize = shade_ir::SHADE_INPUT_SIZE as usize;

/// Packs shading points as `array<ShadeInput>`, each global at its offset
/// of `shade_ir::SHADING_POINT`. The `visible` word is set to all ones:
/// every light is visible.
pub fn input_bytes(pts: &[ShadingPoint<f32>]) -> Vec<u8> {
    let mut out = vec![0u8; SHADE_INPUT_SIZE * pts.len()];
    for (k, s) in pts.iter().enumerate() {
        let b = &mut out[SHADE_INPUT_SIZE * k..SHADE_INPUT_SIZE * (k + 1)];
        for row in shade_ir::SHADING_POINT {
            let v = s.global(row.global);
            put(b, row.offset as usize, &v[..row.global.components()]);
        }
        let at = shade_ir::SHADE_INPUT_VISIBLE_OFFSET as usize;
        b[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    }
    out
}

/// The compute entry appended to the module of `functions` (the surface
/// functions, in order): for point `i` and surface `s` it writes
/// `cf_values[i * S + s] = shade_s(cf_inputs[i])` and in `cf_flags[i * S + s]`
/// bit c where component c has all exponent bits set (NaN or Inf).
pub fn conform_entry(functions: &[String]) -> String {
    let s = functions.len();
    let mut w = String::new();
    w.push_str(
        "\n// Conformance entry: values and non-finite flags (exponent bits all ones).\n\
         @group(2) @binding(0) var<storage, read> cf_inputs: array<ShadeInput>;\n\
         @group(2) @binding(1) var<storage, read_write> cf_values: array<vec4<f32>>;\n\
         @group(2) @binding(2) var<storage, read_write> cf_flags: array<u32>;\n\
         fn cf_nonfinite(v: vec4<f32>) -> u32 {\n\
         \x20   let e = bitcast<vec4<u32>>(v) & vec4<u32>(0x7f800000u);\n\
         \x20   let m = e == vec4<u32>(0x7f800000u);\n\
         \x20   return select(0u, 1u, m.x) | select(0u, 2u, m.y) | select(0u, 4u, m.z) | select(0u, 8u, m.w);\n\
         }\n\
         @compute @workgroup_size(64)\n\
         fn cf_main(@builtin(global_invocation_id) id: vec3<u32>) {\n\
         \x20   let i = id.x;\n\
         \x20   if i >= arrayLength(&cf_inputs) { return; }\n\
         \x20   let input = cf_inputs[i];\n",
    );
    for (k, f) in functions.iter().enumerate() {
        w.push_str(&format!(
            "    let v{k} = {f}(input);\n    cf_values[i * {s}u + {k}u] = v{k};\n    cf_flags[i * {s}u + {k}u] = cf_nonfinite(v{k});\n"
        ));
    }
    w.push_str("}\n");
    w
}

fn texture_resource(t: &shade_eval::kernels::texture::Texture) -> Texture {
    Texture {
        levels: (0..t.level_count())
            .map(|k| {
                let l = t.level(k);
                Level { width: l.width as u32, height: l.height as u32, texels: l.texels.clone() }
            })
            .collect(),
    }
}

/// The job that runs every surface of `probe` at `pts`; also returns the
/// number of surfaces (values per point).
pub fn build_job(probe: &Probe, pts: &[ShadingPoint<f32>]) -> Result<(Job, usize), String> {
    let program = &probe.program;
    let out = shade_wgsl::compile(program, &shade_wgsl::Options::default()).map_err(|e| e.to_string())?;
    let mut wgsl = out.code.text().ok_or("WGSL output is not text")?.to_string();
    let functions: Vec<String> = out.surfaces.iter().map(|s| s.function.clone()).collect();
    wgsl.push_str(&conform_entry(&functions));
    let mut resources = Vec::new();
    let tree_index = |name: &str| program.surfaces.iter().position(|t| t.name == name);
    for b in &out.bindings {
        let kind = match &b.resource {
            shade_wgsl::Resource::Scene => {
                let mut bytes = vec![0u8; 32];
                let a = probe.lighting.ambient;
                put(&mut bytes, 0, &[a.x as f32, a.y as f32, a.z as f32]);
                bytes[12..16].copy_from_slice(&(probe.lighting.lights.len() as u32).to_le_bytes());
                put(&mut bytes, 16, &[0.0, 0.0, 8.0, 0.0]);
                ResourceKind::Uniform(bytes)
            }
            shade_wgsl::Resource::Lights => {
                let n = probe.lighting.lights.len().max(1);
                let mut bytes = vec![0u8; 32 * n];
                for (k, l) in probe.lighting.lights.iter().enumerate() {
                    put(&mut bytes, 32 * k, &[l.position.x as f32, l.position.y as f32, l.position.z as f32]);
                    put(&mut bytes, 32 * k + 16, &[l.color.x as f32, l.color.y as f32, l.color.z as f32]);
                }
                ResourceKind::Storage { data: bytes, read_only: true }
            }
            shade_wgsl::Resource::PermTable => ResourceKind::Uniform(shade_wgsl::perm_table_bytes()),
            shade_wgsl::Resource::Projectors(names) => {
                let mut bytes = vec![0u8; 64 * names.len()];
                for (k, name) in names.iter().enumerate() {
                    let m = program
                        .surfaces
                        .iter()
                        .zip(&probe.envs)
                        .find_map(|(t, e)| t.projectors.iter().position(|p| p == name).map(|i| e.projectors[i]))
                        .ok_or_else(|| format!("no matrix for projector `{name}`"))?;
                    let flat: Vec<f32> = m.iter().flatten().map(|x| *x as f32).collect();
                    put(&mut bytes, 64 * k, &flat);
                }
                ResourceKind::Uniform(bytes)
            }
            shade_wgsl::Resource::Params { surface, size } => {
                let t = tree_index(surface).ok_or("unknown surface")?;
                let stats = out.surfaces.iter().find(|s| &s.name == surface).ok_or("no stats")?;
                let mut bytes = vec![0u8; *size as usize];
                for (l, c) in stats.params.iter().zip(&probe.envs[t].params) {
                    let off = l.offset as usize;
                    match c {
                        Constant::Bool(v) => bytes[off..off + 4].copy_from_slice(&(*v as u32).to_le_bytes()),
                        Constant::Int(v) => bytes[off..off + 4].copy_from_slice(&v.to_le_bytes()),
                        Constant::Wrap(w) => bytes[off..off + 4].copy_from_slice(&w.code().to_le_bytes()),
                        c => {
                            let comps: Vec<f32> =
                                c.components().unwrap_or_default().iter().map(|x| *x as f32).collect();
                            let n = (l.size as usize / 4).min(comps.len());
                            put(&mut bytes, off, &comps[..n]);
                        }
                    }
                }
                ResourceKind::Uniform(bytes)
            }
            shade_wgsl::Resource::ParamBlocks { .. } => {
                return Err("the conformance job binds one uniform block per surface".into());
            }
            shade_wgsl::Resource::Texture { surface, slot, linear, .. } => {
                let t = tree_index(surface).ok_or("unknown surface")?;
                let s = &probe.envs[t].textures[*slot];
                let tex: &Arc<_> = if *linear { s.linear.as_ref() } else { s.srgb.as_ref() }
                    .ok_or_else(|| format!("texture slot {slot} of `{surface}` not loaded"))?;
                ResourceKind::Texture(texture_resource(tex))
            }
            shade_wgsl::Resource::Inputs | shade_wgsl::Resource::Outputs => continue,
        };
        resources.push(Resource { group: b.group, binding: b.binding, kind });
    }
    let n = pts.len();
    let s = functions.len();
    resources.push(Resource {
        group: 2,
        binding: 0,
        kind: ResourceKind::Storage { data: input_bytes(pts), read_only: true },
    });
    resources.push(Resource {
        group: 2,
        binding: 1,
        kind: ResourceKind::Storage { data: vec![0u8; 16 * n * s], read_only: false },
    });
    resources.push(Resource {
        group: 2,
        binding: 2,
        kind: ResourceKind::Storage { data: vec![0u8; 4 * n * s], read_only: false },
    });
    let job = Job {
        label: probe.label.clone(),
        wgsl,
        entry_point: "cf_main".into(),
        resources,
        workgroups: [(n as u32).div_ceil(64).max(1), 1, 1],
    };
    Ok((job, s))
}

/// Checks `text` as a `.shade` file (no imports) into a program.
pub fn check_text(name: &str, text: &str) -> Result<Program, String> {
    let checked = shade_check::check_source(name, std::path::Path::new(name), text.to_string(), &mut NoImports);
    if checked.has_errors() {
        let msgs: Vec<String> = checked.diagnostics.iter().map(|d| d.message.clone()).collect();
        return Err(format!("{name}: {}\n{text}", msgs.join("; ")));
    }
    Ok(checked.program)
}

/// A loader that finds no file.
pub struct NoImports;

impl shade_check::Loader for NoImports {
    fn read(&mut self, path: &std::path::Path) -> Result<String, String> {
        Err(format!("{}: imports are not available here", path.display()))
    }
}

/// An f32 ulp of `x` (of the f32 nearest to |x|).
pub fn ulp32(x: f64) -> f64 {
    let a = (x.abs() as f32).min(f32::MAX / 2.0);
    if !a.is_finite() {
        return 0.0;
    }
    (f32::from_bits(a.to_bits() + 1) - a) as f64
}
