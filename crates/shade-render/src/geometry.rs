//! Shapes, triangle meshes with a BVH, and ray intersection.

use glam::{DVec2, DVec3};

/// A ray `o + t d` (d need not be unit).
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: DVec3,
    pub d: DVec3,
}

/// What a ray hit: geometry only; shading is the renderer's job.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f64,
    /// World-space point.
    pub p: DVec3,
    /// Object-space point (before the object's transform).
    pub po: DVec3,
    /// Geometric normal (unit, facing the ray's origin side is not implied).
    pub ng: DVec3,
    /// Interpolated shading normal (unit).
    pub n: DVec3,
    pub uv: DVec2,
    pub dpdu: DVec3,
    pub dpdv: DVec3,
}

/// Builds a tangent basis perpendicular to `n` (Duff et al. 2017).
pub fn onb(n: DVec3) -> (DVec3, DVec3) {
    let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
}

#[derive(Clone, Debug)]
pub enum Shape {
    Sphere {
        center: DVec3,
        radius: f64,
    },
    /// An infinite plane; uv are coordinates along `u` and `v` divided by `scale`.
    Plane {
        point: DVec3,
        normal: DVec3,
        u: DVec3,
        v: DVec3,
        scale: f64,
    },
    Mesh(Box<Mesh>),
}

impl Shape {
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        match self {
            Shape::Sphere { center, radius } => sphere(*center, *radius, ray, t_max),
            Shape::Plane { point, normal, u, v, scale } => {
                let denom = normal.dot(ray.d);
                if denom.abs() < 1e-300 {
                    return None;
                }
                let t = (*point - ray.o).dot(*normal) / denom;
                if !(t > T_MIN && t < t_max) {
                    return None;
                }
                let p = ray.o + ray.d * t;
                let rel = p - *point;
                let uv = DVec2::new(rel.dot(*u), rel.dot(*v)) / *scale;
                Some(Hit { t, p, po: p, ng: *normal, n: *normal, uv, dpdu: *u * *scale, dpdv: *v * *scale })
            }
            Shape::Mesh(m) => m.intersect(ray, t_max),
        }
    }
}

/// Rays start this far along to avoid hitting their own surface.
pub const T_MIN: f64 = 1e-9;

fn sphere(center: DVec3, radius: f64, ray: &Ray, t_max: f64) -> Option<Hit> {
    let oc = ray.o - center;
    let a = ray.d.dot(ray.d);
    let half_b = oc.dot(ray.d);
    // Numerically stable discriminant (Ray Tracing Gems, ch. 7).
    let l = oc - ray.d * (half_b / a);
    let disc = radius * radius - l.dot(l);
    if disc < 0.0 {
        return None;
    }
    let c = oc.dot(oc) - radius * radius;
    let q = -(half_b + half_b.signum() * (a * disc).sqrt());
    let (mut t0, mut t1) = if q != 0.0 { (c / q, q / a) } else { (0.0, 0.0) };
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    let scale = radius.abs().max(1e-300);
    let eps = T_MIN * scale.max(1.0);
    let t = if t0 > eps { t0 } else { t1 };
    if !(t > eps && t < t_max) {
        return None;
    }
    let p = ray.o + ray.d * t;
    let local = (p - center) / scale;
    let n = local.normalize_or(DVec3::Y);
    let (x, y, z) = (n.x, n.y, n.z);
    let phi = x.atan2(z);
    let u = phi / std::f64::consts::TAU + 0.5;
    let theta = y.clamp(-1.0, 1.0).acos();
    let v = 1.0 - theta / std::f64::consts::PI;
    let sin_t = theta.sin();
    let dpdu = DVec3::new(phi.cos(), 0.0, -phi.sin()) * (scale * sin_t * std::f64::consts::TAU);
    let dpdv = DVec3::new(theta.cos() * phi.sin(), -sin_t, theta.cos() * phi.cos()) * (-scale * std::f64::consts::PI);
    Some(Hit { t, p, po: p - center, ng: n, n, uv: DVec2::new(u, v), dpdu, dpdv })
}

/// A triangle mesh in world space, with its object-space positions kept for `Po`.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub positions: Vec<DVec3>,
    pub object_positions: Vec<DVec3>,
    pub normals: Vec<DVec3>,
    pub uvs: Vec<DVec2>,
    /// Per-vertex tangents (dP/du) and bitangents (dP/dv), area-weighted.
    pub tangents: Vec<DVec3>,
    pub bitangents: Vec<DVec3>,
    pub indices: Vec<[u32; 3]>,
    bvh: Vec<BvhNode>,
    /// Triangle order used by the BVH leaves.
    order: Vec<u32>,
}

#[derive(Clone, Copy, Debug)]
struct BvhNode {
    lo: DVec3,
    hi: DVec3,
    /// Leaf: first triangle in `order`; inner: index of the left child
    /// (the right child follows it).
    start: u32,
    count: u32,
}

impl Mesh {
    /// Builds a mesh; missing normals are taken from faces, missing uvs are
    /// zero, and tangents come from the uv layout with a fallback basis for
    /// zero-area uv triangles.
    pub fn new(
        positions: Vec<DVec3>,
        object_positions: Vec<DVec3>,
        normals: Vec<DVec3>,
        uvs: Vec<DVec2>,
        indices: Vec<[u32; 3]>,
    ) -> Mesh {
        let nv = positions.len();
        let mut m = Mesh { positions, object_positions, normals, uvs, indices, ..Mesh::default() };
        let valid = |i: u32| (i as usize) < nv;
        m.indices.retain(|t| t.iter().all(|&i| valid(i)));
        if m.normals.len() != nv {
            m.normals = vec![DVec3::ZERO; nv];
            for t in &m.indices {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                let fnrm = (b - a).cross(c - a);
                for &i in t {
                    m.normals[i as usize] += fnrm;
                }
            }
        }
        for n in &mut m.normals {
            *n = n.normalize_or(DVec3::Y);
        }
        if m.uvs.len() != nv {
            m.uvs = vec![DVec2::ZERO; nv];
        }
        m.tangents = vec![DVec3::ZERO; nv];
        m.bitangents = vec![DVec3::ZERO; nv];
        for t in &m.indices {
            let (dpdu, dpdv, _) = m.triangle_frame(t);
            for &i in t {
                m.tangents[i as usize] += dpdu;
                m.bitangents[i as usize] += dpdv;
            }
        }
        m.build_bvh();
        m
    }

    /// dP/du, dP/dv of a triangle from its uv layout (pbrt-v4), or a basis
    /// around the face normal when the uv triangle has no area.
    fn triangle_frame(&self, t: &[u32; 3]) -> (DVec3, DVec3, bool) {
        let [a, b, c] = t.map(|i| self.positions[i as usize]);
        let [ua, ub, uc] = t.map(|i| self.uvs[i as usize]);
        let (duv02, duv12) = (ua - uc, ub - uc);
        let (dp02, dp12) = (a - c, b - c);
        let det = duv02.x * duv12.y - duv02.y * duv12.x;
        let ng = (b - a).cross(c - a);
        let area = ng.length();
        if det.abs() > 1e-12 && area > 0.0 {
            let inv = 1.0 / det;
            let dpdu = (dp02 * duv12.y - dp12 * duv02.y) * inv;
            let dpdv = (dp12 * duv02.x - dp02 * duv12.x) * inv;
            if dpdu.cross(dpdv).length_squared() > 0.0 && dpdu.is_finite() && dpdv.is_finite() {
                return (dpdu, dpdv, true);
            }
        }
        let n = if area > 0.0 { ng / area } else { DVec3::Z };
        let (u, v) = onb(n);
        (u, v, false)
    }

    fn bounds(&self, tri: u32) -> (DVec3, DVec3) {
        let t = self.indices[tri as usize];
        let [a, b, c] = t.map(|i| self.positions[i as usize]);
        (a.min(b).min(c), a.max(b).max(c))
    }

    fn build_bvh(&mut self) {
        let n = self.indices.len();
        self.order = (0..n as u32).collect();
        self.bvh.clear();
        if n == 0 {
            return;
        }
        let centroids: Vec<DVec3> = (0..n as u32)
            .map(|i| {
                let (lo, hi) = self.bounds(i);
                (lo + hi) * 0.5
            })
            .collect();
        let boxes: Vec<(DVec3, DVec3)> = (0..n as u32).map(|i| self.bounds(i)).collect();
        // Iterative build: (node index, start, end).
        let mut stack = vec![(0usize, 0usize, n)];
        self.bvh.push(BvhNode { lo: DVec3::ZERO, hi: DVec3::ZERO, start: 0, count: 0 });
        while let Some((node, start, end)) = stack.pop() {
            let mut lo = DVec3::splat(f64::INFINITY);
            let mut hi = DVec3::splat(f64::NEG_INFINITY);
            let mut clo = lo;
            let mut chi = hi;
            for &t in &self.order[start..end] {
                let (a, b) = boxes[t as usize];
                lo = lo.min(a);
                hi = hi.max(b);
                clo = clo.min(centroids[t as usize]);
                chi = chi.max(centroids[t as usize]);
            }
            let count = end - start;
            let extent = chi - clo;
            let axis = if extent.x >= extent.y && extent.x >= extent.z {
                0
            } else if extent.y >= extent.z {
                1
            } else {
                2
            };
            if count <= 4 || extent[axis] <= 0.0 {
                self.bvh[node] = BvhNode { lo, hi, start: start as u32, count: count as u32 };
                continue;
            }
            let mid = start + count / 2;
            self.order[start..end].select_nth_unstable_by(count / 2, |a, b| {
                centroids[*a as usize][axis].total_cmp(&centroids[*b as usize][axis])
            });
            let left = self.bvh.len();
            self.bvh.push(BvhNode { lo: DVec3::ZERO, hi: DVec3::ZERO, start: 0, count: 0 });
            let right = self.bvh.len();
            self.bvh.push(BvhNode { lo: DVec3::ZERO, hi: DVec3::ZERO, start: 0, count: 0 });
            self.bvh[node] = BvhNode { lo, hi, start: left as u32, count: 0 };
            let _ = right;
            stack.push((right, mid, end));
            stack.push((left, start, mid));
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The BVH as stored, root first: (lo, hi, start, count) per node; a
    /// leaf (count > 0) holds `bvh_order()[start .. start + count]`, an inner
    /// node its children `start` and `start + 1`. Empty for a mesh without
    /// triangles. (For renderers that flatten the mesh, e.g. on a GPU.)
    pub fn bvh_nodes(&self) -> Vec<(DVec3, DVec3, u32, u32)> {
        self.bvh.iter().map(|n| (n.lo, n.hi, n.start, n.count)).collect()
    }

    /// Triangle indices in the order the BVH leaves refer to them.
    pub fn bvh_order(&self) -> &[u32] {
        &self.order
    }

    /// Triangle `tri`'s dP/du, dP/dv from its uv layout, or a basis around
    /// its normal, and whether the uv layout gave them.
    pub fn frame(&self, tri: usize) -> (DVec3, DVec3, bool) {
        self.triangle_frame(&self.indices[tri])
    }

    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        if self.bvh.is_empty() {
            return None;
        }
        let inv = DVec3::new(1.0 / ray.d.x, 1.0 / ray.d.y, 1.0 / ray.d.z);
        let mut best: Option<(f64, u32, f64, f64)> = None;
        let mut t_best = t_max;
        let mut stack = [0u32; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = self.bvh[stack[sp] as usize];
            if !slab(node.lo, node.hi, ray.o, inv, t_best) {
                continue;
            }
            if node.count > 0 {
                for &tri in &self.order[node.start as usize..(node.start + node.count) as usize] {
                    if let Some((t, b1, b2)) = self.triangle(tri, ray, t_best) {
                        t_best = t;
                        best = Some((t, tri, b1, b2));
                    }
                }
            } else if sp + 2 <= stack.len() {
                stack[sp] = node.start;
                stack[sp + 1] = node.start + 1;
                sp += 2;
            }
        }
        let (t, tri, b1, b2) = best?;
        Some(self.hit(ray, t, tri, b1, b2))
    }

    /// The surface point of triangle `tri` at barycentrics `(1 - b1 - b2, b1, b2)`
    /// with the frame a ray hitting it there gets (interpolated normal,
    /// tangents and uv); `t` is 0 and `p` the interpolated position.
    pub fn surface_point(&self, tri: usize, b1: f64, b2: f64) -> Hit {
        let idx = self.indices[tri];
        let w = [1.0 - b1 - b2, b1, b2];
        let p = idx.iter().zip(w).fold(DVec3::ZERO, |s, (&i, w)| s + self.positions[i as usize] * w);
        self.hit(&Ray { o: p, d: DVec3::ZERO }, 0.0, tri as u32, b1, b2)
    }

    /// Möller-Trumbore; returns (t, b1, b2).
    fn triangle(&self, tri: u32, ray: &Ray, t_max: f64) -> Option<(f64, f64, f64)> {
        let t = self.indices[tri as usize];
        let [a, b, c] = t.map(|i| self.positions[i as usize]);
        let e1 = b - a;
        let e2 = c - a;
        let pv = ray.d.cross(e2);
        let det = e1.dot(pv);
        if det.abs() < 1e-300 {
            return None;
        }
        let inv = 1.0 / det;
        let tv = ray.o - a;
        let u = tv.dot(pv) * inv;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let qv = tv.cross(e1);
        let v = ray.d.dot(qv) * inv;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let tt = e2.dot(qv) * inv;
        if tt > T_MIN && tt < t_max { Some((tt, u, v)) } else { None }
    }

    fn hit(&self, ray: &Ray, t: f64, tri: u32, b1: f64, b2: f64) -> Hit {
        let idx = self.indices[tri as usize];
        let b0 = 1.0 - b1 - b2;
        let w = [b0, b1, b2];
        let lerp3 = |v: &[DVec3]| idx.iter().zip(w).fold(DVec3::ZERO, |s, (&i, w)| s + v[i as usize] * w);
        let uv = idx.iter().zip(w).fold(DVec2::ZERO, |s, (&i, w)| s + self.uvs[i as usize] * w);
        let [a, b, c] = idx.map(|i| self.positions[i as usize]);
        let ng = (b - a).cross(c - a).normalize_or(DVec3::Z);
        let n = lerp3(&self.normals).normalize_or(ng);
        let (fu, fv, ok) = self.triangle_frame(&idx);
        let (mut dpdu, mut dpdv) = (lerp3(&self.tangents), lerp3(&self.bitangents));
        if !ok || dpdu.cross(dpdv).length_squared() <= 0.0 {
            dpdu = fu;
            dpdv = fv;
        }
        let po = lerp3(&self.object_positions);
        Hit { t, p: ray.o + ray.d * t, po, ng, n, uv, dpdu, dpdv }
    }
}

fn slab(lo: DVec3, hi: DVec3, o: DVec3, inv: DVec3, t_max: f64) -> bool {
    let t0 = (lo - o) * inv;
    let t1 = (hi - o) * inv;
    let tmin = t0.min(t1);
    let tmax = t0.max(t1);
    let enter = tmin.x.max(tmin.y).max(tmin.z).max(0.0);
    let exit = tmax.x.min(tmax.y).min(tmax.z).min(t_max);
    // NaN (0 * inf) compares false: treat as overlap to stay conservative.
    !(enter > exit * (1.0 + 4.0 * f64::EPSILON))
}

/// A quad as a two-triangle mesh: corner, edges, uv in [0, 1]^2.
pub fn quad(corner: DVec3, eu: DVec3, ev: DVec3) -> Mesh {
    let p = vec![corner, corner + eu, corner + eu + ev, corner + ev];
    let n = eu.cross(ev).normalize_or(DVec3::Z);
    let uv = vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0)];
    Mesh::new(p.clone(), p, vec![n; 4], uv, vec![[0, 1, 2], [0, 2, 3]])
}

/// An axis-aligned box as a mesh: each face has its own uv square.
pub fn cuboid(lo: DVec3, hi: DVec3) -> Mesh {
    let d = hi - lo;
    let faces = [
        (DVec3::new(lo.x, lo.y, hi.z), DVec3::X * d.x, DVec3::Y * d.y),
        (DVec3::new(hi.x, lo.y, lo.z), -DVec3::X * d.x, DVec3::Y * d.y),
        (DVec3::new(hi.x, lo.y, hi.z), -DVec3::Z * d.z, DVec3::Y * d.y),
        (DVec3::new(lo.x, lo.y, lo.z), DVec3::Z * d.z, DVec3::Y * d.y),
        (DVec3::new(lo.x, hi.y, hi.z), DVec3::X * d.x, -DVec3::Z * d.z),
        (DVec3::new(lo.x, lo.y, lo.z), DVec3::X * d.x, DVec3::Z * d.z),
    ];
    let mut p = Vec::new();
    let mut n = Vec::new();
    let mut uv = Vec::new();
    let mut idx = Vec::new();
    for (corner, eu, ev) in faces {
        let base = p.len() as u32;
        let nn = eu.cross(ev).normalize_or(DVec3::Z);
        for (k, q) in [corner, corner + eu, corner + eu + ev, corner + ev].into_iter().enumerate() {
            p.push(q);
            n.push(nn);
            uv.push([DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0)][k]);
        }
        idx.push([base, base + 1, base + 2]);
        idx.push([base, base + 2, base + 3]);
    }
    Mesh::new(p.clone(), p, n, uv, idx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bvh_agrees_with_brute_force() {
        // A grid of triangles; rays from many directions.
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for j in 0..20 {
            for i in 0..20 {
                let base = p.len() as u32;
                let (x, y) = (i as f64 * 0.1, j as f64 * 0.1);
                let z = ((i * 7 + j * 3) % 5) as f64 * 0.01;
                p.extend([DVec3::new(x, y, z), DVec3::new(x + 0.1, y, z), DVec3::new(x, y + 0.1, z)]);
                idx.push([base, base + 1, base + 2]);
            }
        }
        let m = Mesh::new(p.clone(), p, Vec::new(), Vec::new(), idx);
        for k in 0..200 {
            let s = k as f64 * 0.0137;
            let ray = Ray { o: DVec3::new(s % 2.0, (s * 1.7) % 2.0, 1.0), d: DVec3::new(0.01, -0.02, -1.0) };
            let fast = m.intersect(&ray, f64::INFINITY).map(|h| h.t);
            let mut slow: Option<f64> = None;
            for tri in 0..m.indices.len() as u32 {
                if let Some((t, _, _)) = m.triangle(tri, &ray, slow.unwrap_or(f64::INFINITY)) {
                    slow = Some(t);
                }
            }
            assert_eq!(fast, slow, "ray {k}");
        }
    }

    #[test]
    fn surface_point_is_what_a_ray_gets() {
        let m = cuboid(DVec3::new(-1.0, -0.5, -0.7), DVec3::new(0.8, 0.9, 0.6));
        let mut hits = 0;
        for k in 0..50 {
            let s = k as f64 * 0.173;
            let ray =
                Ray { o: DVec3::new(s.sin() * 3.0, s.cos() * 2.0, 4.0), d: DVec3::new(-s.sin(), -0.3 * s.cos(), -1.0) };
            let Some(h) = m.intersect(&ray, f64::INFINITY) else { continue };
            let (tri, (_, b1, b2)) = (0..m.indices.len() as u32)
                .filter_map(|t| m.triangle(t, &ray, f64::INFINITY).map(|x| (t, x)))
                .min_by(|a, b| a.1.0.total_cmp(&b.1.0))
                .expect("a triangle");
            let sp = m.surface_point(tri as usize, b1, b2);
            assert!(sp.p.distance(h.p) < 1e-9 && sp.n == h.n && sp.uv == h.uv, "ray {k}");
            assert!(sp.dpdu == h.dpdu && sp.dpdv == h.dpdv && sp.po == h.po, "ray {k}");
            hits += 1;
        }
        assert!(hits > 25, "{hits} rays hit");
    }

    #[test]
    fn sphere_hit_and_frame() {
        let ray = Ray { o: DVec3::new(0.0, 0.0, 5.0), d: DVec3::new(0.0, 0.0, -1.0) };
        let h = sphere(DVec3::ZERO, 1.0, &ray, f64::INFINITY).expect("hit");
        assert!((h.t - 4.0).abs() < 1e-12);
        assert!((h.uv.x - 0.5).abs() < 1e-12 && (h.uv.y - 0.5).abs() < 1e-12);
        assert!(h.dpdu.dot(h.n).abs() < 1e-12 && h.dpdv.dot(h.n).abs() < 1e-12);
        assert!(h.dpdv.y > 0.0, "v grows upward");
    }
}
