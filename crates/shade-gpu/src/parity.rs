//! Comparing two renders of one scene pixel by pixel, with silhouettes
//! (pixels where the two hit different objects) counted apart.

use shade_render::geometry::Ray;
use shade_render::render::nearest;
use shade_render::{Image, Scene};

/// Per pixel, the object the CPU renderer's first sample hits (index into
/// `Scene::objects`, -1 for the background): the ray of stratum 0 exactly as
/// `shade_render::render` casts it (the pixel centre at 1 spp).
pub fn cpu_object_ids(scene: &Scene, w: u32, h: u32, spp: u32) -> Vec<i32> {
    let cam = &scene.camera;
    let aspect = w as f64 / h as f64;
    let n = ((spp.max(1) as f64).sqrt().ceil() as u32).min(256);
    let mut ids = Vec::with_capacity((w * h) as usize);
    for py in 0..h {
        for px in 0..w {
            let (jx, jy) = if n > 1 {
                let seed = ((py as u64) << 40) ^ ((px as u64) << 16);
                (hash01(seed), hash01(seed ^ 0x9e3779b97f4a7c15))
            } else {
                (0.5, 0.5)
            };
            let fx = (px as f64 + jx / n as f64) / w as f64;
            let fy = (py as f64 + jy / n as f64) / h as f64;
            let d = cam.forward
                + cam.right * ((2.0 * fx - 1.0) * cam.tan_half_fov * aspect)
                + cam.up * ((1.0 - 2.0 * fy) * cam.tan_half_fov);
            let hit = nearest(scene, &Ray { o: cam.position, d }, f64::INFINITY);
            ids.push(hit.map_or(-1, |(k, _)| k as i32));
        }
    }
    ids
}

/// render.rs's sample jitter.
fn hash01(mut x: u64) -> f64 {
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51afd7ed558ccd);
    x ^= x >> 33;
    x = x.wrapping_mul(0xc4ceb9fe1a85ec53);
    x ^= x >> 33;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// How two renders differ, over 8-bit sRGB channels (as the golden tests
/// compare): `max` and `rms` are of the sRGB-encoded values in [0, 1]
/// before quantization, `over` counts pixels with a channel whose 8-bit codes
/// differ by more than 1 (off by more than 1/255).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Diff {
    /// Pixels where both hit the same object (or both miss).
    pub pixels: usize,
    pub max: f64,
    pub rms: f64,
    pub over: usize,
    /// Pixels where one hits another object than the other, or only one hits.
    pub silhouette: usize,
    /// Silhouette pixels off by more than 1/255.
    pub silhouette_over: usize,
    /// The non-silhouette pixel with the largest difference (row-major index).
    pub worst: Option<usize>,
}

impl Diff {
    /// The share of non-silhouette pixels off by more than 1/255.
    pub fn over_share(&self) -> f64 {
        if self.pixels == 0 { 0.0 } else { self.over as f64 / self.pixels as f64 }
    }
}

fn encode(x: f32) -> f64 {
    let x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 };
    (if x <= 0.0031308 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 }) as f64
}

/// Compares `a` and `b` (same size); `ids_a`, `ids_b` are their object ids.
pub fn compare(a: &Image, ids_a: &[i32], b: &Image, ids_b: &[i32]) -> Diff {
    assert_eq!((a.width, a.height), (b.width, b.height), "images of different sizes");
    let (qa, qb) = (a.to_srgb8(), b.to_srgb8());
    let mut d = Diff::default();
    let mut sum = 0.0;
    for i in 0..a.pixels.len() {
        let off = (0..3).any(|c| (qa.as_raw()[3 * i + c] as i32 - qb.as_raw()[3 * i + c] as i32).abs() > 1);
        if ids_a[i] != ids_b[i] {
            d.silhouette += 1;
            d.silhouette_over += off as usize;
            continue;
        }
        d.pixels += 1;
        d.over += off as usize;
        for c in 0..3 {
            let e = (encode(a.pixels[i][c]) - encode(b.pixels[i][c])).abs();
            if e > d.max {
                d.max = e;
                d.worst = Some(i);
            }
            sum += e * e;
        }
    }
    d.rms = if d.pixels > 0 { (sum / (3 * d.pixels) as f64).sqrt() } else { 0.0 };
    d
}
