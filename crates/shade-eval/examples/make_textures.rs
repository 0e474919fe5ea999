//! Writes the small PNG textures the example shaders use.
//!
//! ```text
//! cargo run -p shade-eval --example make_textures -- [OUT_DIR]
//! ```
//!
//! `OUT_DIR` defaults to `examples/textures` in the workspace root. The
//! output is deterministic (integer hashes and f64 arithmetic only, no
//! random state), every image is at most 256 x 256, and each file stays
//! under 60 KB.
//!
//! Conventions shared with the kernels (`shade_eval::kernels`):
//! * `(u, v) = (0, 0)` is the bottom-left of the image, `v` up; texel
//!   centres are at `((i + 1/2)/w, (j + 1/2)/h)` with `j` counted from the
//!   bottom (so image row `y` has `j = h - 1 - y`).
//! * Colour textures are written sRGB-encoded (load them with
//!   `ColorSpace::Srgb`); normal maps and the gloss mask are linear data
//!   (`ColorSpace::Linear`), normals encoded as `0.5 n + 0.5`.
//! * The brick textures hold 4 x 8 bricks in the layout of
//!   `pattern::brick_mortar` at `(s, t) = (4 u, 8 v)` with mortar width 0.04.
//! * `earth.png` and `sphere_os_normal.png` are laid out for
//!   `mapping::spherical`; `label.png` for `mapping::cylindrical` (both
//!   periodic in `u`).

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use shade_eval::kernels::pattern::{brick_id, brick_mortar, smoothstep};
use shade_eval::kernels::shading::normalize_or;
use shade_eval::kernels::texture::linear_to_srgb;
use shade_eval::kernels::vec::V3;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Mortar width of the brick textures, in bricks (the default of `bricks.shade`).
const MORTAR: f64 = 0.04;
/// Bricks per texture along u and v.
const BRICKS_U: f64 = 4.0;
const BRICKS_V: f64 = 8.0;

type Rgb = [f64; 3];

// ---------------------------------------------------------------- helpers

/// A 32-bit integer hash (lowbias32 by Chris Wellons) of a few integers.
fn hash(ints: &[i64], seed: u32) -> u32 {
    let mut h = seed ^ 0x9e37_79b9;
    for &i in ints {
        h ^= (i as u32) ^ ((i >> 32) as u32).wrapping_mul(0x85eb_ca6b);
        h ^= h >> 16;
        h = h.wrapping_mul(0x7feb_352d);
        h ^= h >> 15;
        h = h.wrapping_mul(0x846c_a68b);
        h ^= h >> 16;
    }
    h
}

/// Hash to [0, 1).
fn hash01(ints: &[i64], seed: u32) -> f64 {
    f64::from(hash(ints, seed)) / 4_294_967_296.0
}

/// Trilinear value noise in [0, 1], quintic fade; periodic in each axis
/// with period `period` lattice cells (so a texture built on it can tile).
fn value_noise(p: [f64; 3], period: i64, seed: u32) -> f64 {
    let fade = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let cell = p.map(f64::floor);
    let f = [p[0] - cell[0], p[1] - cell[1], p[2] - cell[2]];
    let w = f.map(fade);
    let c = cell.map(|x| x as i64);
    let at = |dx: i64, dy: i64, dz: i64| {
        let k = [(c[0] + dx).rem_euclid(period), (c[1] + dy).rem_euclid(period), (c[2] + dz).rem_euclid(period)];
        hash01(&k, seed)
    };
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let x00 = lerp(at(0, 0, 0), at(1, 0, 0), w[0]);
    let x10 = lerp(at(0, 1, 0), at(1, 1, 0), w[0]);
    let x01 = lerp(at(0, 0, 1), at(1, 0, 1), w[0]);
    let x11 = lerp(at(0, 1, 1), at(1, 1, 1), w[0]);
    lerp(lerp(x00, x10, w[1]), lerp(x01, x11, w[1]), w[2])
}

/// Sum of `octaves` octaves of value noise, normalized to [0, 1].
fn fbm(p: [f64; 3], octaves: u32, period: i64, seed: u32) -> f64 {
    let (mut sum, mut amp, mut norm, mut freq) = (0.0, 1.0, 0.0, 1.0);
    for o in 0..octaves {
        let q = p.map(|x| x * freq);
        sum += amp * value_noise(q, period * freq as i64, seed.wrapping_add(o * 7919));
        norm += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    sum / norm
}

fn mix3(a: Rgb, b: Rgb, t: f64) -> Rgb {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]
}

fn scale3(a: Rgb, s: f64) -> Rgb {
    a.map(|c| c * s)
}

fn to_u8(x: f64) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Linear colour to an sRGB-encoded byte triple.
fn srgb8(c: Rgb) -> [u8; 3] {
    c.map(|x| to_u8(linear_to_srgb(x)))
}

/// Unit normal to the linear encoding `0.5 n + 0.5`.
fn normal8(n: V3<f64>) -> [u8; 3] {
    [to_u8(0.5 * n.x + 0.5), to_u8(0.5 * n.y + 0.5), to_u8(0.5 * n.z + 0.5)]
}

/// Evaluates `f(u, v)` at every texel centre (v up) and returns rows top
/// first, as image files store them.
fn render<const C: usize>(w: u32, h: u32, f: impl Fn(f64, f64) -> [u8; C]) -> Vec<u8> {
    let mut out = Vec::with_capacity((w * h) as usize * C);
    for y in 0..h {
        let v = 1.0 - (f64::from(y) + 0.5) / f64::from(h);
        for x in 0..w {
            let u = (f64::from(x) + 0.5) / f64::from(w);
            out.extend_from_slice(&f(u, v));
        }
    }
    out
}

fn write_png(dir: &Path, name: &str, w: u32, h: u32, color: ExtendedColorType, data: &[u8]) -> std::io::Result<()> {
    let path = dir.join(name);
    let file = std::io::BufWriter::new(std::fs::File::create(&path)?);
    PngEncoder::new_with_quality(file, CompressionType::Best, FilterType::Adaptive)
        .write_image(data, w, h, color)
        .map_err(std::io::Error::other)?;
    let size = std::fs::metadata(&path)?.len();
    println!("{:<22} {w:>3} x {h:<3} {:>6} bytes", name, size);
    if size > 60_000 {
        eprintln!("warning: {name} is over 60 KB");
    }
    Ok(())
}

/// Unit direction of the spherical texel `(u, v)` (inverse of
/// `mapping::spherical`: `u = atan2(x, z)/(2 pi) + 1/2`, `v = 1/2 + lat/pi`).
fn sphere_dir(u: f64, v: f64) -> V3<f64> {
    let lat = (v - 0.5) * PI;
    let lon = (u - 0.5) * 2.0 * PI;
    V3::new(lat.cos() * lon.sin(), lat.sin(), lat.cos() * lon.cos())
}

// ---------------------------------------------------------------- bricks

/// Signed distance (in texels of a 256 x 256 texture) from `(u, v)` to the
/// nearest brick edge; negative inside the mortar. Vertical joints are
/// measured in s (64 texels a brick), horizontal ones in t (32 a brick).
fn brick_edge_distance(u: f64, v: f64, size: f64) -> f64 {
    let (s, t) = (u * BRICKS_U, v * BRICKS_V);
    let (px_s, px_t) = (size / BRICKS_U, size / BRICKS_V);
    let odd = t.floor().rem_euclid(2.0);
    let s_row = s - 0.5 * odd;
    let d = |x: f64| (x - x.round()).abs();
    let ds = (d(s_row) - 0.5 * MORTAR) * px_s;
    let dt = (d(t) - 0.5 * MORTAR) * px_t;
    ds.min(dt)
}

/// Brick column and row wrapped to the texture's 4 x 8 bricks.
fn wrapped_brick(u: f64, v: f64) -> (i64, i64) {
    let (c, r) = brick_id(u * BRICKS_U, v * BRICKS_V);
    ((c as i64).rem_euclid(BRICKS_U as i64), (r as i64).rem_euclid(BRICKS_V as i64))
}

fn brick_albedo(u: f64, v: f64) -> [u8; 3] {
    let size = 256.0;
    let (ws, wt) = (BRICKS_U / size, BRICKS_V / size);
    let mortar = brick_mortar(u * BRICKS_U, v * BRICKS_V, MORTAR, ws, wt);
    let (c, r) = wrapped_brick(u, v);
    // Per-brick variation: hue between red and brown, brightness +-20 %.
    let a = hash01(&[c, r], 11);
    let b = hash01(&[c, r], 12);
    let red = [0.42, 0.12, 0.07];
    let brown = [0.33, 0.16, 0.08];
    let mut brick = scale3(mix3(red, brown, a), 0.8 + 0.4 * b);
    // A little low-frequency mottling (tiles: period 8 cells over the texture).
    let n = fbm([u * 8.0, v * 8.0, 0.5], 2, 8, 13);
    brick = scale3(brick, 0.85 + 0.3 * n);
    // Darker near the edges (the bevel of the normal map).
    let e = brick_edge_distance(u, v, size);
    brick = scale3(brick, 0.8 + 0.2 * smoothstep(0.0, 3.0, e));
    let mortar_color = [0.30, 0.28, 0.26];
    srgb8(mix3(brick, mortar_color, mortar))
}

/// Height of the brick wall: 0 in the mortar, rising to 1 over a 3-texel
/// bevel, plus faint noise on the faces.
fn brick_height(u: f64, v: f64) -> f64 {
    let e = brick_edge_distance(u, v, 256.0);
    let face = fbm([u * 16.0, v * 16.0, 2.5], 2, 16, 21);
    smoothstep(0.0, 3.0, e) * (1.0 + 0.04 * (face - 0.5))
}

fn brick_normal(u: f64, v: f64) -> [u8; 3] {
    // Central differences half a texel apart; height in texels times `depth`.
    let texel = 1.0 / 256.0;
    let depth = 1.5;
    let dhdx = (brick_height(u + 0.5 * texel, v) - brick_height(u - 0.5 * texel, v)) * depth;
    let dhdy = (brick_height(u, v + 0.5 * texel) - brick_height(u, v - 0.5 * texel)) * depth;
    let n = normalize_or(V3::new(-dhdx, -dhdy, 1.0), V3::new(0.0, 0.0, 1.0));
    normal8(n)
}

// ---------------------------------------------------------------- slide

fn hsv(h: f64, s: f64, v: f64) -> Rgb {
    let k = |n: f64| {
        let k = (n + h * 6.0).rem_euclid(6.0);
        v - v * s * (k.min(4.0 - k).clamp(0.0, 1.0))
    };
    [k(5.0), k(3.0), k(1.0)]
}

/// 256 x 192 (4:3) slide: white frame, colour bars above, a hue ramp with a
/// target below, and a red triangle in the top-left corner showing which
/// way is up and left.
fn slide(u: f64, v: f64) -> [u8; 3] {
    let (w, h) = (256.0, 192.0);
    let (x, y) = (u * w, v * h); // texels, y up
    let border = 8.0;
    if x < border || y < border || x > w - border || y > h - border {
        return srgb8([0.9, 0.9, 0.9]);
    }
    if x < border + 2.0 || y < border + 2.0 || x > w - border - 2.0 || y > h - border - 2.0 {
        return srgb8([0.0, 0.0, 0.0]);
    }
    // Orientation mark: triangle in the top-left.
    let (tx, ty) = (x - border - 2.0, (h - border - 2.0) - y);
    if tx + ty < 28.0 {
        return srgb8([0.8, 0.02, 0.02]);
    }
    let bars: [Rgb; 7] = [
        [0.75, 0.75, 0.75],
        [0.75, 0.75, 0.0],
        [0.0, 0.75, 0.75],
        [0.0, 0.75, 0.0],
        [0.75, 0.0, 0.75],
        [0.75, 0.0, 0.0],
        [0.0, 0.0, 0.75],
    ];
    let inner_w = w - 2.0 * (border + 2.0);
    let fx = (x - border - 2.0) / inner_w;
    let c = if v > 0.55 {
        bars[((fx * 7.0) as usize).min(6)]
    } else if v > 0.45 {
        // Gray steps.
        let k = (fx * 8.0).floor() / 7.0;
        [k, k, k]
    } else {
        hsv(fx, 0.9, 0.9)
    };
    // A target ring centred on the slide.
    let r = ((x - w / 2.0).powi(2) + (y - h / 2.0).powi(2)).sqrt();
    let ring = (r - 40.0).abs() < 2.5 || (r < 3.0);
    let c = if ring { [1.0, 1.0, 1.0] } else { c };
    srgb8(c)
}

// ---------------------------------------------------------------- gloss

/// 256 x 256 grayscale gloss mask: polished (0.7) with darker worn spots
/// and a few bright and dark scratches. Tiles.
fn gloss(u: f64, v: f64) -> [u8; 1] {
    let mut g: f64 = 0.7;
    // Spots: value noise thresholded softly.
    let n = fbm([u * 6.0, v * 6.0, 4.5], 3, 6, 31);
    g -= 0.5 * smoothstep(0.58, 0.68, n);
    // Scratches: 14 straight segments, each a thin line (in texels).
    for k in 0..14i64 {
        let a = [hash01(&[k, 0], 41), hash01(&[k, 1], 41)];
        let ang = hash01(&[k, 2], 41) * PI;
        let len = 0.15 + 0.35 * hash01(&[k, 3], 41);
        let (dx, dy) = (ang.cos(), ang.sin());
        // Nearest periodic copy of the start point.
        let mut best = f64::MAX;
        for ox in -1..=1 {
            for oy in -1..=1 {
                let px = u - a[0] - f64::from(ox);
                let py = v - a[1] - f64::from(oy);
                let along = (px * dx + py * dy).clamp(0.0, len);
                let d = ((px - along * dx).powi(2) + (py - along * dy).powi(2)).sqrt();
                best = best.min(d);
            }
        }
        let line = 1.0 - smoothstep(0.0, 1.2 / 256.0, best);
        let bright = if k % 3 == 0 { -0.55 } else { 0.3 };
        g += bright * line;
    }
    [to_u8(g.clamp(0.0, 1.0))]
}

// ---------------------------------------------------------------- earth

/// 256 x 128 latitude-longitude map for `mapping::spherical`: ocean
/// (darker where deep), continents from fbm on the sphere, ice caps.
fn earth(u: f64, v: f64) -> [u8; 3] {
    let d = sphere_dir(u, v);
    let p = [d.x * 2.0 + 10.0, d.y * 2.0 + 10.0, d.z * 2.0 + 10.0];
    let n = fbm(p, 4, 1 << 20, 51);
    let lat = (v - 0.5) * 180.0;
    let sea_level = 0.52;
    let ocean_deep = [0.01, 0.03, 0.12];
    let ocean_shallow = [0.03, 0.12, 0.30];
    let c = if n < sea_level {
        mix3(ocean_deep, ocean_shallow, smoothstep(0.35, sea_level, n))
    } else {
        let dry = fbm([p[0] * 1.5 + 3.0, p[1] * 1.5, p[2] * 1.5], 2, 1 << 20, 52);
        let green = [0.06, 0.18, 0.04];
        let desert = [0.45, 0.34, 0.17];
        let land = mix3(green, desert, smoothstep(0.45, 0.65, dry + 0.3 * (1.0 - lat.abs() / 90.0) - 0.15));
        let mountains = smoothstep(0.62, 0.72, n);
        mix3(land, [0.30, 0.27, 0.24], mountains)
    };
    let ice = smoothstep(68.0, 72.0, lat.abs() + 6.0 * (n - 0.5));
    srgb8(mix3(c, [0.85, 0.88, 0.92], ice))
}

// ---------------------------------------------------------------- label

/// 256 x 128 can label for `mapping::cylindrical` (periodic in u): stripes
/// top and bottom, a wavy band in the middle, and three white roundels.
fn label(u: f64, v: f64) -> [u8; 3] {
    let cream = [0.80, 0.74, 0.60];
    let red = [0.55, 0.03, 0.03];
    let blue = [0.02, 0.06, 0.30];
    let gold = [0.70, 0.45, 0.05];
    let mut c = cream;
    if !(0.12..=0.88).contains(&v) {
        c = red;
    } else if !(0.15..=0.85).contains(&v) {
        c = gold;
    }
    // Wavy band: two periods of a sine around the can.
    let wave = 0.5 + 0.06 * (2.0 * PI * 2.0 * u).sin();
    if (v - wave).abs() < 0.12 {
        c = blue;
        if (v - wave).abs() < 0.015 {
            c = gold;
        }
    }
    // Three roundels, spaced evenly around the can, in the upper cream field.
    for k in 0..3 {
        let cu = (k as f64 + 0.5) / 3.0;
        let du = {
            let d = (u - cu).rem_euclid(1.0);
            d.min(1.0 - d) * 256.0
        };
        let dv = (v - 0.74) * 128.0;
        let r = (du * du + dv * dv).sqrt();
        if r < 11.0 {
            c = if r < 8.0 { [0.95, 0.95, 0.92] } else { red };
        }
    }
    srgb8(c)
}

// ---------------------------------------------------------------- sphere normals

/// Dimple centres: a Fibonacci lattice of 48 points on the unit sphere.
fn dimples() -> Vec<V3<f64>> {
    let n = 48;
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - y * y).sqrt();
            let a = golden * i as f64;
            V3::new(r * a.cos(), y, r * a.sin())
        })
        .collect()
}

/// 256 x 128 object-space normal map of a unit sphere with 48 shallow
/// round dimples, in the spherical layout (texel direction = the normal
/// of the undimpled sphere there).
fn sphere_normal(u: f64, v: f64, centres: &[V3<f64>]) -> [u8; 3] {
    let d = sphere_dir(u, v);
    // Height H(a) = -depth (1 - (a/r)^2)^2 for angle a < r to a centre; the
    // normal is d - grad_s H, grad_s a = -(c - d (d.c)) / sin a.
    let (radius, depth) = (0.16, 0.03);
    let mut grad = V3::new(0.0, 0.0, 0.0);
    for &c in centres {
        let cosa = d.dot(c).clamp(-1.0, 1.0);
        let a = cosa.acos();
        if a < radius && a > 1e-9 {
            let x = a / radius;
            let dh_da = -depth * 2.0 * (1.0 - x * x) * (-2.0 * x / radius);
            let tangent = (c - d * cosa) / a.sin();
            grad = grad + tangent * (-dh_da);
        }
    }
    let n = normalize_or(d - grad, d);
    normal8(n)
}

// ---------------------------------------------------------------- main

fn main() -> std::io::Result<()> {
    let dir: PathBuf = match std::env::args_os().nth(1) {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/textures"),
    };
    std::fs::create_dir_all(&dir)?;
    use ExtendedColorType::{L8, Rgb8};
    let rgb = |f: &dyn Fn(f64, f64) -> [u8; 3], w, h| render(w, h, f);

    write_png(&dir, "brick_albedo.png", 256, 256, Rgb8, &rgb(&brick_albedo, 256, 256))?;
    write_png(&dir, "brick_normal.png", 256, 256, Rgb8, &rgb(&brick_normal, 256, 256))?;
    write_png(&dir, "slide.png", 256, 192, Rgb8, &rgb(&slide, 256, 192))?;
    write_png(&dir, "gloss.png", 256, 256, L8, &render(256, 256, gloss))?;
    write_png(&dir, "earth.png", 256, 128, Rgb8, &rgb(&earth, 256, 128))?;
    write_png(&dir, "label.png", 256, 128, Rgb8, &rgb(&label, 256, 128))?;
    let centres = dimples();
    let sphere = |u, v| sphere_normal(u, v, &centres);
    write_png(&dir, "sphere_os_normal.png", 256, 128, Rgb8, &rgb(&sphere, 256, 128))?;
    Ok(())
}
