//! Normal-map baking: the shading normals of a detailed mesh, stored in the
//! uv layout of a simplified one ("Generating normal maps").
//!
//! For each texel of the simple mesh's uv layout, [`bake`] finds the point
//! of the simple mesh that the texel centre covers and its frame (the one a
//! renderer ray gets there: [`Mesh::surface_point`]), casts a ray along the
//! simple mesh's normal, both ways, into the BVH of the detailed mesh and
//! keeps the nearest hit within the cage distance. The detailed mesh's
//! interpolated normal at that hit is stored in object space or in the
//! simple mesh's tangent space, the frame that `tangent_space` of the
//! shading language rebuilds from `N`, `T` and `B`
//! ([`shade_eval::kernels::shading::tangent_frame`]), so that a render of
//! the simple mesh with the map gives back the detailed normal. Texels that
//! no triangle covers, and covered texels whose rays miss, are filled from
//! their neighbours (breadth first), so that bilinear and mip-mapped
//! lookups near uv edges read no background.
//!
//! The map's row 0 is the top of the image, at v = 1, as `sample` reads
//! files: texel (i, j) has its centre at u = (i + 1/2) / size,
//! v = 1 - (j + 1/2) / size. Encoding: `rgb = n / 2 + 1/2`, linear (not
//! sRGB), which `sample_normal` decodes as `2 rgb - 1`.
//!
//! Nothing here reads files; [`NormalMap::to_rgb8`] and
//! [`NormalMap::to_rgb16`] give images to write.

use std::fmt;
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{DVec2, DVec3};
use rayon::prelude::*;
use shade_eval::kernels::shading::tangent_frame;
use shade_eval::kernels::vec::V3;
use shade_render::geometry::{Mesh, Ray, onb};

/// Where the stored normals live.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Space {
    /// In the simple mesh's shading frame (T, B, N): read with
    /// `tangent_space(sample_normal(map, uv))`.
    Tangent,
    /// In the meshes' own coordinates: read with
    /// `object_space(sample_normal(map, uv))`.
    Object,
}

#[derive(Clone, Debug)]
pub struct Options {
    /// The map is `size` x `size` texels.
    pub size: u32,
    pub space: Space,
    /// The cage: rays reach this far from the simple surface, both ways.
    /// `None`: 5% of the diagonal of the simple mesh's bounding box.
    pub max_distance: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options { size: 512, space: Space::Tangent, max_distance: None }
    }
}

/// What a bake did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    pub size: u32,
    /// Texels whose centre lies in a uv triangle of the simple mesh.
    pub covered: usize,
    /// Covered texels whose centre lies inside two or more triangles (the
    /// uv layout is not unique there; the first triangle wins).
    pub overlapping: usize,
    /// Covered texels whose rays found no detailed surface within the cage;
    /// filled from their neighbours.
    pub misses: usize,
    /// Texels outside every triangle, filled from their neighbours.
    pub dilated: usize,
    /// The cage distance used.
    pub max_distance: f64,
    /// The farthest hit from the simple surface.
    pub farthest_hit: f64,
    /// Triangles with uvs outside [0, 1]^2 (only their part inside is baked).
    pub outside_unit_square: usize,
    /// Triangles with no uv area (nothing is baked for them).
    pub degenerate_uv: usize,
}

impl Stats {
    pub fn overlapping_share(&self) -> f64 {
        if self.covered == 0 { 0.0 } else { self.overlapping as f64 / self.covered as f64 }
    }

    pub fn miss_share(&self) -> f64 {
        if self.covered == 0 { 0.0 } else { self.misses as f64 / self.covered as f64 }
    }
}

/// A baked map: unit normals, row 0 at the top (v = 1).
#[derive(Clone, Debug)]
pub struct NormalMap {
    pub size: u32,
    pub space: Space,
    pub normals: Vec<[f32; 3]>,
    /// Per texel: the simple mesh's surface point baked there (covered
    /// texels whose ray hit), for checks.
    pub points: Vec<Option<[f32; 3]>>,
    pub stats: Stats,
}

impl NormalMap {
    pub fn get(&self, i: u32, j: u32) -> [f32; 3] {
        self.normals[(j * self.size + i) as usize]
    }

    /// 8-bit linear encoding `round(255 (n / 2 + 1/2))`.
    pub fn to_rgb8(&self) -> image::RgbImage {
        let q = |c: f32| ((c * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8;
        image::RgbImage::from_fn(self.size, self.size, |i, j| {
            let n = self.get(i, j);
            image::Rgb([q(n[0]), q(n[1]), q(n[2])])
        })
    }

    /// 16-bit linear encoding `round(65535 (n / 2 + 1/2))`.
    pub fn to_rgb16(&self) -> image::ImageBuffer<image::Rgb<u16>, Vec<u16>> {
        let q = |c: f32| ((c * 0.5 + 0.5).clamp(0.0, 1.0) * 65535.0).round() as u16;
        image::ImageBuffer::from_fn(self.size, self.size, |i, j| {
            let n = self.get(i, j);
            image::Rgb([q(n[0]), q(n[1]), q(n[2])])
        })
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum BakeError {
    /// `which` is "detailed" or "simple".
    NoTriangles {
        which: &'static str,
    },
    /// Every uv triangle of the simple mesh has zero area.
    NoUvLayout,
    /// No texel centre lies in a uv triangle inside [0, 1]^2.
    NoCoverage {
        size: u32,
    },
    /// The bounding boxes, the simple one grown by the cage, do not meet.
    Disjoint {
        simple: (DVec3, DVec3),
        detailed: (DVec3, DVec3),
        max_distance: f64,
    },
    /// Every ray missed.
    AllMissed {
        rays: usize,
        max_distance: f64,
    },
    BadOption(String),
}

fn fmt_box(b: &(DVec3, DVec3)) -> String {
    format!("({:.3}, {:.3}, {:.3})..({:.3}, {:.3}, {:.3})", b.0.x, b.0.y, b.0.z, b.1.x, b.1.y, b.1.z)
}

impl fmt::Display for BakeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BakeError::NoTriangles { which } => write!(f, "the {which} mesh has no triangles"),
            BakeError::NoUvLayout => {
                write!(f, "the simple mesh has no uv layout (every uv triangle has zero area)")
            }
            BakeError::NoCoverage { size } => write!(
                f,
                "no texel of the {size} x {size} map lies in a uv triangle (uvs outside [0, 1]^2, or triangles smaller than a texel)"
            ),
            BakeError::Disjoint { simple, detailed, max_distance } => write!(
                f,
                "the meshes do not overlap in space: the simple mesh spans {}, the detailed one {}, farther apart than the cage distance {max_distance:.4} (use --max-distance, or move the meshes onto each other)",
                fmt_box(simple),
                fmt_box(detailed)
            ),
            BakeError::AllMissed { rays, max_distance } => write!(
                f,
                "all {rays} rays missed the detailed mesh within the cage distance {max_distance:.4} (the meshes do not overlap in space; a larger --max-distance may help)"
            ),
            BakeError::BadOption(s) => f.write_str(s),
        }
    }
}

impl std::error::Error for BakeError {}

fn bbox(m: &Mesh) -> (DVec3, DVec3) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for t in &m.indices {
        for &i in t {
            lo = lo.min(m.positions[i as usize]);
            hi = hi.max(m.positions[i as usize]);
        }
    }
    (lo, hi)
}

/// The largest map side. A bake holds about [`BYTES_PER_TEXEL`] bytes a
/// texel at once (the uv coverage, the hits, the dilation masks), so the
/// largest map needs about 4.7 GB; larger sizes are refused before
/// anything is allocated.
pub const MAX_SIZE: u32 = 8192;
/// Peak memory of a bake per texel, in bytes (see [`MAX_SIZE`]).
pub const BYTES_PER_TEXEL: u64 = 70;

/// The triangle and barycentrics `(b1, b2)` a texel centre lies in.
#[derive(Clone, Copy)]
struct Cover {
    tri: u32,
    b1: f64,
    b2: f64,
}

/// Rasterizes the uv layout: per texel, the first triangle containing its
/// centre (edges inclusive), and how many texels lie strictly inside a
/// second triangle.
fn rasterize(simple: &Mesh, size: u32, stats: &mut Stats) -> Vec<Option<Cover>> {
    let n = size as usize;
    let mut cover: Vec<Option<Cover>> = vec![None; n * n];
    let mut overlap = vec![false; n * n];
    let s = size as f64;
    for (tri, idx) in simple.indices.iter().enumerate() {
        let [a, b, c] = idx.map(|i| simple.uvs[i as usize]);
        if [a, b, c].iter().any(|p| p.x < 0.0 || p.x > 1.0 || p.y < 0.0 || p.y > 1.0) {
            stats.outside_unit_square += 1;
        }
        // Texel space: x = u size, y = (1 - v) size (row 0 on top).
        let to = |p: DVec2| DVec2::new(p.x * s, (1.0 - p.y) * s);
        let (pa, pb, pc) = (to(a), to(b), to(c));
        let det = (pb - pa).perp_dot(pc - pa);
        if !(det.abs() > 1e-12) {
            stats.degenerate_uv += 1;
            continue;
        }
        let lo = pa.min(pb).min(pc);
        let hi = pa.max(pb).max(pc);
        let i0 = (lo.x - 0.5).ceil().max(0.0) as usize;
        let j0 = (lo.y - 0.5).ceil().max(0.0) as usize;
        let i1 = ((hi.x - 0.5).floor().min(s - 1.0)).max(-1.0);
        let j1 = ((hi.y - 0.5).floor().min(s - 1.0)).max(-1.0);
        if i1 < 0.0 || j1 < 0.0 {
            continue;
        }
        let (i1, j1) = (i1 as usize, j1 as usize);
        let eps = 1e-9;
        for j in j0..=j1 {
            for i in i0..=i1 {
                let p = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
                let b1 = (p - pa).perp_dot(pc - pa) / det;
                let b2 = (pb - pa).perp_dot(p - pa) / det;
                let b0 = 1.0 - b1 - b2;
                if b0 < -eps || b1 < -eps || b2 < -eps {
                    continue;
                }
                let k = j * n + i;
                match cover[k] {
                    None => cover[k] = Some(Cover { tri: tri as u32, b1, b2 }),
                    Some(_) => {
                        // Strictly inside: not just a shared edge.
                        if b0 > 1e-6 && b1 > 1e-6 && b2 > 1e-6 {
                            overlap[k] = true;
                        }
                    }
                }
            }
        }
    }
    stats.covered = cover.iter().filter(|c| c.is_some()).count();
    stats.overlapping = overlap.iter().filter(|&&o| o).count();
    cover
}

/// The tangent-space coordinates of `n` in the frame the renderer and
/// `tangent_space` build at a point with normal `nrm` and surface
/// derivatives `dpdu`, `dpdv`: render.rs normalizes dP/du and dP/dv (with
/// `onb` as the fallback) and `tangent_frame` orthonormalizes them.
pub fn to_tangent_space(n: DVec3, nrm: DVec3, dpdu: DVec3, dpdv: DVec3) -> DVec3 {
    let (f0, f1) = onb(nrm);
    let t = dpdu.normalize_or(f0);
    let b = dpdv.normalize_or(f1);
    let v = |d: DVec3| V3::new(d.x, d.y, d.z);
    let (t, b, nn) = tangent_frame(v(nrm), v(t), v(b));
    let d = |a: V3<f64>| n.x * a.x + n.y * a.y + n.z * a.z;
    DVec3::new(d(t), d(b), d(nn))
}

/// Bakes the normals of `detailed` into the uv layout of `simple`. Both
/// meshes are taken in their own (object) coordinates. `progress` is
/// called with the number of rows done so far.
pub fn bake(
    detailed: &Mesh,
    simple: &Mesh,
    opts: &Options,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<NormalMap, BakeError> {
    if opts.size == 0 || opts.size > MAX_SIZE {
        return Err(BakeError::BadOption(format!("map size {} is not in 1..={MAX_SIZE}", opts.size)));
    }
    if let Some(d) = opts.max_distance
        && !(d > 0.0 && d.is_finite())
    {
        return Err(BakeError::BadOption(format!("--max-distance must be positive and finite, not {d}")));
    }
    if detailed.indices.is_empty() {
        return Err(BakeError::NoTriangles { which: "detailed" });
    }
    if simple.indices.is_empty() {
        return Err(BakeError::NoTriangles { which: "simple" });
    }
    let uv_area: f64 = simple
        .indices
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| simple.uvs[i as usize]);
            (b - a).perp_dot(c - a).abs()
        })
        .sum();
    if !(uv_area > 1e-12) {
        return Err(BakeError::NoUvLayout);
    }
    let sbox = bbox(simple);
    let dbox = bbox(detailed);
    let max_distance = opts.max_distance.unwrap_or(0.05 * (sbox.1 - sbox.0).length()).max(1e-12);
    let grown = (sbox.0 - DVec3::splat(max_distance), sbox.1 + DVec3::splat(max_distance));
    if (grown.0.cmpgt(dbox.1)).any() || (dbox.0.cmpgt(grown.1)).any() {
        return Err(BakeError::Disjoint { simple: sbox, detailed: dbox, max_distance });
    }

    let size = opts.size;
    let n = size as usize;
    let mut stats = Stats { size, max_distance, ..Stats::default() };
    let cover = rasterize(simple, size, &mut stats);
    if stats.covered == 0 {
        return Err(BakeError::NoCoverage { size });
    }

    let done = AtomicUsize::new(0);
    // Per texel: the stored normal, the point and the hit distance where a
    // ray hit; rows are written in place, never collected first.
    let mut normals = vec![[0.0f32; 3]; n * n];
    let mut points: Vec<Option<[f32; 3]>> = vec![None; n * n];
    let mut dists = vec![f64::NAN; n * n];
    normals.par_chunks_mut(n).zip(points.par_chunks_mut(n)).zip(dists.par_chunks_mut(n)).enumerate().for_each(
        |(j, ((nrow, prow), drow))| {
            for i in 0..n {
                let Some(c) = cover[j * n + i] else { continue };
                let sp = simple.surface_point(c.tri as usize, c.b1, c.b2);
                let dir = sp.n;
                let fwd = detailed.intersect(&Ray { o: sp.p, d: dir }, max_distance);
                let bwd = detailed.intersect(&Ray { o: sp.p, d: -dir }, max_distance);
                let Some(hit) = (match (fwd, bwd) {
                    (Some(a), Some(b)) => Some(if a.t <= b.t { a } else { b }),
                    (a, b) => a.or(b),
                }) else {
                    continue;
                };
                let nd = hit.n;
                let stored = match opts.space {
                    Space::Object => nd,
                    Space::Tangent => to_tangent_space(nd, sp.n, sp.dpdu, sp.dpdv),
                }
                .normalize_or(DVec3::Z);
                let f = |d: DVec3| [d.x as f32, d.y as f32, d.z as f32];
                nrow[i] = f(stored);
                prow[i] = Some(f(sp.p));
                drow[i] = hit.t;
            }
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
        },
    );
    let mut known = vec![false; n * n];
    for k in 0..n * n {
        if points[k].is_some() {
            known[k] = true;
            stats.farthest_hit = stats.farthest_hit.max(dists[k]);
        } else if cover[k].is_some() {
            stats.misses += 1;
        }
    }
    drop(dists);
    if !known.iter().any(|&k| k) {
        return Err(BakeError::AllMissed { rays: stats.covered, max_distance });
    }
    stats.dilated = n * n - stats.covered;
    dilate(&mut normals, &mut known, n);
    let space = opts.space;
    Ok(NormalMap { size, space, normals, points, stats })
}

/// Fills every texel that is not `known`, layer by layer outwards from the
/// known ones: each gets the normalized mean of its known 8-neighbours.
fn dilate(normals: &mut [[f32; 3]], known: &mut [bool], n: usize) {
    let neighbours = |k: usize| {
        let (i, j) = ((k % n) as isize, (k / n) as isize);
        (-1..=1isize)
            .flat_map(move |dj| (-1..=1isize).map(move |di| (i + di, j + dj)))
            .filter(move |&(x, y)| (x, y) != (i, j) && x >= 0 && y >= 0 && x < n as isize && y < n as isize)
            .map(move |(x, y)| y as usize * n + x as usize)
    };
    let mut queued = known.to_vec();
    let mut layer: Vec<usize> = Vec::new();
    for k in 0..n * n {
        if !known[k] && neighbours(k).any(|m| known[m]) {
            layer.push(k);
            queued[k] = true;
        }
    }
    while !layer.is_empty() {
        let values: Vec<[f32; 3]> = layer
            .iter()
            .map(|&k| {
                let mut s = [0.0f32; 3];
                let mut first = None;
                for m in neighbours(k).filter(|&m| known[m]) {
                    let v = normals[m];
                    first.get_or_insert(v);
                    for c in 0..3 {
                        s[c] += v[c];
                    }
                }
                let len = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
                if len > 1e-6 { [s[0] / len, s[1] / len, s[2] / len] } else { first.unwrap_or([0.0, 0.0, 1.0]) }
            })
            .collect();
        for (&k, v) in layer.iter().zip(values) {
            normals[k] = v;
            known[k] = true;
        }
        let mut next = Vec::new();
        for &k in &layer {
            for m in neighbours(k) {
                if !queued[m] {
                    queued[m] = true;
                    next.push(m);
                }
            }
        }
        layer = next;
    }
}

#[cfg(test)]
mod tests;
