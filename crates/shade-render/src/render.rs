//! Casting rays and shading tiles.

use glam::{DVec2, DVec3};
use rayon::prelude::*;
use shade_eval::kernels::Real;
use shade_eval::kernels::vec::{V2, V3};
use shade_eval::{Batch, Env, Light, ShadingPoint, Workspace};

use crate::geometry::{Hit, Ray};
use crate::load::{Object, Scene};

/// How to render.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Samples per pixel (stratified: rounded up to a square).
    pub spp: u32,
    /// Overrides the camera's resolution.
    pub size: Option<(u32, u32)>,
    /// Shade in f64 (the reference) instead of f32.
    pub f64: bool,
    /// Scene time (seconds), the shaders' `time`.
    pub time: f64,
    /// Cast shadow rays.
    pub shadows: bool,
    /// Analytic filtering: ray differentials give each shading point its
    /// footprint (filtered patterns, octave clamping, mip-mapping). When
    /// false every footprint is 0 (point sampling; only supersampling
    /// anti-aliases).
    pub filter: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { spp: 1, size: None, f64: false, time: 0.0, shadows: true, filter: true }
    }
}

/// A linear-radiance image, row by row from the top.
#[derive(Clone, Debug)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    /// 8-bit sRGB, clamped.
    pub fn to_srgb8(&self) -> image::RgbImage {
        let mut out = image::RgbImage::new(self.width, self.height);
        for (i, px) in out.pixels_mut().enumerate() {
            let c = self.pixels[i];
            let enc = |x: f32| {
                let x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 };
                let s = if x <= 0.0031308 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 };
                (s * 255.0 + 0.5).clamp(0.0, 255.0) as u8
            };
            *px = image::Rgb([enc(c[0]), enc(c[1]), enc(c[2])]);
        }
        out
    }

    /// Linear float RGB (for Radiance HDR output).
    pub fn to_rgb32f(&self) -> image::Rgb32FImage {
        let mut out = image::Rgb32FImage::new(self.width, self.height);
        for (i, px) in out.pixels_mut().enumerate() {
            *px = image::Rgb(self.pixels[i]);
        }
        out
    }
}

const TILE: u32 = 16;

/// The most samples per pixel (256 x 256 strata).
pub const MAX_SPP: u32 = 65_536;
/// The most shading points one tile holds before they are shaded and
/// added up: memory per tile is bounded by this, whatever the samples per
/// pixel (a 16x16 tile at 65,536 spp is shaded in 1,024 rounds).
pub const MAX_PENDING: usize = 1 << 14;

/// Renders `scene`. `progress` is called with the number of finished tiles.
///
/// Memory: the image (12 bytes a pixel) and, per thread, one tile's
/// accumulators and at most [`MAX_PENDING`] shading points.
pub fn render(scene: &Scene, opts: &RenderOptions, progress: &(dyn Fn(u64) + Sync)) -> Image {
    let (w, h) = opts.size.unwrap_or((scene.camera.width, scene.camera.height));
    let (w, h) = (w.max(1), h.max(1));
    let mut pixels = vec![[0f32; 3]; w as usize * h as usize];
    // One band of TILE rows at a time per task, written in place.
    pixels.par_chunks_mut(w as usize * TILE as usize).enumerate().for_each(|(ty, band)| {
        let tiles: Vec<Vec<[f64; 3]>> = (0..w.div_ceil(TILE))
            .into_par_iter()
            .map(|tx| {
                let px = if opts.f64 {
                    render_tile::<f64>(scene, opts, w, h, tx, ty as u32)
                } else {
                    render_tile::<f32>(scene, opts, w, h, tx, ty as u32)
                };
                progress(1);
                px
            })
            .collect();
        for (tx, px) in tiles.into_iter().enumerate() {
            let x0 = tx as u32 * TILE;
            let tw = TILE.min(w - x0);
            for (k, c) in px.into_iter().enumerate() {
                let (x, y) = (x0 + k as u32 % tw, k as u32 / tw);
                band[(y * w + x) as usize] = [c[0] as f32, c[1] as f32, c[2] as f32];
            }
        }
    });
    Image { width: w, height: h, pixels }
}

/// Number of tiles `render` reports progress for.
pub fn tile_count(scene: &Scene, opts: &RenderOptions) -> u64 {
    let (w, h) = opts.size.unwrap_or((scene.camera.width, scene.camera.height));
    (w.max(1).div_ceil(TILE) * h.max(1).div_ceil(TILE)) as u64
}

/// A deterministic hash to [0, 1) for sample jitter.
fn hash01(mut x: u64) -> f64 {
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51afd7ed558ccd);
    x ^= x >> 33;
    x = x.wrapping_mul(0xc4ceb9fe1a85ec53);
    x ^= x >> 33;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

struct Pending<R> {
    batch: Batch<R>,
    /// (pixel within the tile, weight) per batch entry.
    target: Vec<(usize, f64)>,
}

fn render_tile<R: Real>(scene: &Scene, opts: &RenderOptions, w: u32, h: u32, tx: u32, ty: u32) -> Vec<[f64; 3]> {
    let mut ws = Workspace::new();
    trace_tile::<R>(scene, opts, w, h, tx, ty, &mut |pending, accum| {
        for (k, p) in pending.iter().enumerate() {
            if p.batch.is_empty() {
                continue;
            }
            let env = env_for::<R>(scene, &scene.objects[k]);
            let col = scene.objects[k].surface.eval(&env, &p.batch, &mut ws);
            let len = p.batch.len();
            for (e, (local, wgt)) in p.target.iter().enumerate() {
                for c in 0..3 {
                    let v = if col.width > c { col.get(c, e, len).to_f64() } else { 0.0 };
                    accum[*local][c] += if v.is_finite() { v } else { 0.0 } * wgt;
                }
            }
        }
    })
}

/// [`octave_demand`] of the scene `desc` describes, per object of `desc`
/// (in order): the renderable scene is built (textures and meshes loaded)
/// only to be traced. Its problems are those [`crate::build`] reports.
pub fn scene_octave_demand(
    desc: &shade_scene::SceneDesc,
    opts: &RenderOptions,
) -> Result<Vec<Option<f64>>, crate::LoadError> {
    let scene = crate::build(desc, false)?;
    Ok(octave_demand(&scene, opts))
}

/// The most octaves each object's `fbm` calls take over every sample of a
/// render with `opts` (see `Surface::octave_demand`): `None` for an object
/// that no sample hits or whose surface has no `fbm`.
/// Specialization may clamp octave counts to this without changing the
/// picture of such a render.
pub fn octave_demand(scene: &Scene, opts: &RenderOptions) -> Vec<Option<f64>> {
    let (w, h) = opts.size.unwrap_or((scene.camera.width, scene.camera.height));
    let (w, h) = (w.max(1), h.max(1));
    let tiles: Vec<(u32, u32)> =
        (0..h.div_ceil(TILE)).flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx, ty))).collect();
    let per_tile: Vec<Vec<Option<f64>>> = tiles
        .par_iter()
        .map(|&(tx, ty)| {
            let mut ws = Workspace::new();
            let mut most: Vec<Option<f64>> = vec![None; scene.objects.len()];
            trace_tile::<f64>(scene, opts, w, h, tx, ty, &mut |pending, _| {
                for (k, p) in pending.iter().enumerate() {
                    if p.batch.is_empty() {
                        continue;
                    }
                    let env = env_for::<f64>(scene, &scene.objects[k]);
                    let d = scene.objects[k].surface.octave_demand(&env, &p.batch, &mut ws);
                    most[k] = match (most[k], d) {
                        (Some(a), Some(b)) => Some(f64::max(a, b)),
                        (a, b) => a.or(b),
                    };
                }
            });
            most
        })
        .collect();
    let mut most = vec![None; scene.objects.len()];
    for tile in per_tile {
        for (m, d) in most.iter_mut().zip(tile) {
            *m = match (*m, d) {
                (Some(a), Some(b)) => Some(f64::max(a, b)),
                (a, b) => a.or(b),
            };
        }
    }
    most
}

/// Casts the primary rays of one tile and returns the background's share
/// of each pixel; the shading points its samples hit are handed, per
/// object, to `shade`, at most [`MAX_PENDING`] at a time.
fn trace_tile<R: Real>(
    scene: &Scene,
    opts: &RenderOptions,
    w: u32,
    h: u32,
    tx: u32,
    ty: u32,
    shade: &mut dyn FnMut(&[Pending<R>], &mut [[f64; 3]]),
) -> Vec<[f64; 3]> {
    let (x0, y0) = (tx * TILE, ty * TILE);
    let (tw, th) = (TILE.min(w - x0), TILE.min(h - y0));
    let mut accum = vec![[0f64; 3]; (tw * th) as usize];
    let cam = &scene.camera;
    let aspect = w as f64 / h as f64;
    // At most 256 x 256 = MAX_SPP strata a pixel (keeps n * n in range).
    let n = ((opts.spp.clamp(1, MAX_SPP) as f64).sqrt().ceil() as u32).min(256);
    let weight = 1.0 / (n * n) as f64;
    let mut pending: Vec<Pending<R>> =
        scene.objects.iter().map(|_| Pending { batch: Batch::new(), target: Vec::new() }).collect();
    let mut held = 0usize;
    // Screen-space steps of the direction for one pixel (and per sample).
    let sx = 2.0 * cam.tan_half_fov * aspect / w as f64;
    let sy = 2.0 * cam.tan_half_fov / h as f64;
    let ddx = cam.right * (sx / n as f64);
    let ddy = -cam.up * (sy / n as f64);
    for j in 0..th {
        for i in 0..tw {
            let (px, py) = (x0 + i, y0 + j);
            let local = (j * tw + i) as usize;
            for s in 0..n * n {
                let (a, b) = ((s % n) as f64, (s / n) as f64);
                let seed = ((py as u64) << 40) ^ ((px as u64) << 16) ^ s as u64;
                let (jx, jy) = if n > 1 { (hash01(seed), hash01(seed ^ 0x9e3779b97f4a7c15)) } else { (0.5, 0.5) };
                let fx = (px as f64 + (a + jx) / n as f64) / w as f64;
                let fy = (py as f64 + (b + jy) / n as f64) / h as f64;
                let dir = cam.forward
                    + cam.right * ((2.0 * fx - 1.0) * cam.tan_half_fov * aspect)
                    + cam.up * ((1.0 - 2.0 * fy) * cam.tan_half_fov);
                let ray = Ray { o: cam.position, d: dir };
                match nearest(scene, &ray, f64::INFINITY) {
                    None => {
                        let bg = cam.background;
                        for c in 0..3 {
                            accum[local][c] += bg[c] * weight;
                        }
                    }
                    Some((k, hit)) => {
                        let sp = shading_point::<R>(scene, opts, &ray, ddx, ddy, &hit);
                        pending[k].batch.push(&sp);
                        pending[k].target.push((local, weight));
                        held += 1;
                        if held >= MAX_PENDING {
                            shade(&pending, &mut accum);
                            for p in &mut pending {
                                p.batch.clear();
                                p.target.clear();
                            }
                            held = 0;
                        }
                    }
                }
            }
        }
    }
    if held > 0 {
        shade(&pending, &mut accum);
    }
    accum
}

fn env_for<R: Real>(scene: &Scene, obj: &Object) -> Env<R> {
    let r = R::from_f64;
    let v = |d: DVec3| V3::new(r(d.x), r(d.y), r(d.z));
    Env {
        params: obj.params.clone(),
        textures: obj.textures.clone(),
        projectors: obj.projectors.iter().map(|m| m.map(|row| row.map(r))).collect(),
        lights: scene.lights.iter().map(|(p, c)| Light { position: v(*p), color: v(*c) }).collect(),
        ambient: v(scene.ambient),
    }
}

/// The nearest hit over all objects: (object index, hit).
pub fn nearest(scene: &Scene, ray: &Ray, t_max: f64) -> Option<(usize, Hit)> {
    let mut best: Option<(usize, Hit)> = None;
    let mut t = t_max;
    for (k, o) in scene.objects.iter().enumerate() {
        if let Some(hit) = o.shape.intersect(ray, t) {
            t = hit.t;
            best = Some((k, hit));
        }
    }
    best
}

fn occluded(scene: &Scene, ray: &Ray, t_max: f64) -> bool {
    scene.objects.iter().any(|o| o.shape.intersect(ray, t_max).is_some())
}

/// Where a differential ray meets the tangent plane at the hit.
fn plane_offset(ray_o: DVec3, ray_d: DVec3, p: DVec3, n: DVec3) -> Option<DVec3> {
    let denom = n.dot(ray_d);
    if denom.abs() < 1e-300 {
        return None;
    }
    let t = n.dot(p - ray_o) / denom;
    let q = ray_o + ray_d * t;
    q.is_finite().then_some(q)
}

/// Solves dp = du dpdu + dv dpdv in the least-squares sense (pbrt).
fn uv_derivative(dp: DVec3, dpdu: DVec3, dpdv: DVec3) -> DVec2 {
    let (a00, a01, a11) = (dpdu.dot(dpdu), dpdu.dot(dpdv), dpdv.dot(dpdv));
    let det = a00 * a11 - a01 * a01;
    if !(det.abs() > 1e-300) {
        return DVec2::ZERO;
    }
    let (b0, b1) = (dpdu.dot(dp), dpdv.dot(dp));
    let d = DVec2::new((a11 * b0 - a01 * b1) / det, (a00 * b1 - a01 * b0) / det);
    if d.is_finite() { d } else { DVec2::ZERO }
}

fn shading_point<R: Real>(
    scene: &Scene,
    opts: &RenderOptions,
    ray: &Ray,
    ddx: DVec3,
    ddy: DVec3,
    hit: &Hit,
) -> ShadingPoint<R> {
    let dir = ray.d.normalize();
    // Two-sided shading: normals face the viewer.
    let flip = hit.ng.dot(dir) > 0.0;
    let ng = if flip { -hit.ng } else { hit.ng };
    let mut n = if flip { -hit.n } else { hit.n };
    if n.dot(ng) <= 0.0 {
        n = ng;
    }
    let (dpdx, dpdy) = match (plane_offset(ray.o, ray.d + ddx, hit.p, ng), plane_offset(ray.o, ray.d + ddy, hit.p, ng))
    {
        (Some(px), Some(py)) => (px - hit.p, py - hit.p),
        _ => (DVec3::ZERO, DVec3::ZERO),
    };
    let (dpdx, dpdy) = if opts.filter { (dpdx, dpdy) } else { (DVec3::ZERO, DVec3::ZERO) };
    let duvdx = uv_derivative(dpdx, hit.dpdu, hit.dpdv);
    let duvdy = uv_derivative(dpdy, hit.dpdu, hit.dpdv);
    let mut visible = u64::MAX;
    if opts.shadows {
        let scale = hit.p.abs().max_element().max(1.0);
        let origin = hit.p + ng * (1e-7 * scale);
        for (k, (lp, _)) in scene.lights.iter().enumerate().take(64) {
            let to = *lp - origin;
            let dist = to.length();
            if dist > 0.0 && occluded(scene, &Ray { o: origin, d: to / dist }, dist * (1.0 - 1e-9)) {
                visible &= !(1u64 << k);
            }
        }
    }
    let r = R::from_f64;
    let v3 = |d: DVec3| V3::new(r(d.x), r(d.y), r(d.z));
    let v2 = |d: DVec2| V2::new(r(d.x), r(d.y));
    let t = hit.dpdu.normalize_or(crate::geometry::onb(n).0);
    let b = hit.dpdv.normalize_or(crate::geometry::onb(n).1);
    ShadingPoint {
        p: v3(hit.p),
        po: v3(hit.po),
        n: v3(n),
        ng: v3(ng),
        uv: v2(hit.uv),
        t: v3(t),
        b: v3(b),
        i: v3(dir),
        time: r(opts.time),
        dpdx: v3(dpdx),
        dpdy: v3(dpdy),
        duvdx: v2(duvdx),
        duvdy: v2(duvdy),
        dpdu: v3(hit.dpdu),
        dpdv: v3(hit.dpdv),
        visible,
    }
}
