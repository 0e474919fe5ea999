// The GPU ray caster: appended after the surfaces' module (naga's WGSL),
// which defines ShadeInput and the shade_<surface> functions. Generated
// functions follow this text (crates/shade-gpu/src/dispatch.rs):
// `rc_nearest(o, d, hit: ptr<function, RcHit>) -> u32` and
// `rc_occluded(o, d, t_max) -> bool`, the loops over the scene's objects,
// and `rc_shade(surface: u32, input: ShadeInput) -> vec3<f32>`. Everything
// here mirrors crates/shade-render (render.rs, geometry.rs) operation for
// operation, in f32, except that only the nearest hit of a ray gets a hit
// record (the same values).

struct RcCamera {
    position: vec3<f32>,
    width: u32,
    forward: vec3<f32>,
    height: u32,
    right: vec3<f32>,
    // Strata per axis (n x n samples a pixel).
    strata: u32,
    up: vec3<f32>,
    tan_half_fov: f32,
    background: vec3<f32>,
    object_count: u32,
    // Screen-space steps of the direction for one sample.
    ddx: vec3<f32>,
    light_count: u32,
    ddy: vec3<f32>,
    time: f32,
    shadows: u32,
    row0: u32,
    aspect: f32,
    // 0: footprints off (RenderOptions::filter), point samples.
    filtering: u32,
    // The strata this dispatch casts: sample_first .. sample_first +
    // sample_count of the n x n (a full render: 0 and n * n; a progressive
    // one casts a few per frame and adds the results up).
    sample_first: u32,
    sample_count: u32,
}

// kind (RC_KIND_*, generated from plan.rs: ObjectKind) 0: sphere
// (a = center, radius); 1: plane (a = point, scale;
// b = normal; c = u; d = v); 2: mesh (its BVH nodes are root .. end); 3:
// an empty mesh (never hit).
struct RcObject {
    kind: u32,
    surface: u32,
    root: u32,
    end: u32,
    a: vec4<f32>,
    b: vec4<f32>,
    c: vec4<f32>,
    d: vec4<f32>,
}

// World position and u, object position and v, normal, tangent, bitangent.
struct RcVertex {
    p: vec4<f32>,
    po: vec4<f32>,
    n: vec4<f32>,
    t: vec4<f32>,
    b: vec4<f32>,
}

// Vertex indices and whether the uv layout gives a frame (w), and the
// triangle's frame (dP/du, dP/dv, or a basis around its normal).
struct RcTriangle {
    v: vec4<u32>,
    fu: vec4<f32>,
    fv: vec4<f32>,
}

// Leaf (count > 0): triangles rc_leaves[start .. start + count]; inner: its
// subtree follows it and ends before node start (plan.rs: threaded).
struct RcNode {
    lo: vec3<f32>,
    start: u32,
    hi: vec3<f32>,
    count: u32,
}

// A triangle in BVH leaf order: its corners (the world positions of its
// vertices) and its index into rc_triangles.
struct RcLeaf {
    a: vec3<f32>,
    tri: u32,
    b: vec3<f32>,
    c: vec3<f32>,
}

struct RcLight {
    position: vec3<f32>,
    color: vec3<f32>,
}

@group(3) @binding(0) var<uniform> rc_camera: RcCamera;
@group(3) @binding(1) var<storage, read> rc_objects: array<RcObject>;
@group(3) @binding(2) var<storage, read> rc_vertices: array<RcVertex>;
@group(3) @binding(3) var<storage, read> rc_triangles: array<RcTriangle>;
@group(3) @binding(4) var<storage, read> rc_nodes: array<RcNode>;
@group(3) @binding(5) var<storage, read> rc_leaves: array<RcLeaf>;
@group(3) @binding(6) var<storage, read> rc_lights: array<RcLight>;
// Per pixel: linear radiance and the index of the object the first sample
// hit (as f32; -1 for the background).
@group(3) @binding(7) var<storage, read_write> rc_output: array<vec4<f32>>;

const RC_T_MIN: f32 = 1e-9;
const RC_PI: f32 = 3.14159265358979;
const RC_TAU: f32 = 6.28318530717959;
const RC_NONE: u32 = 0xFFFFFFFFu;

struct RcHit {
    t: f32,
    p: vec3<f32>,
    po: vec3<f32>,
    ng: vec3<f32>,
    n: vec3<f32>,
    uv: vec2<f32>,
    dpdu: vec3<f32>,
    dpdv: vec3<f32>,
}

fn rc_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

fn rc_finite3(v: vec3<f32>) -> bool {
    return rc_finite(v.x) && rc_finite(v.y) && rc_finite(v.z);
}

// glam's normalize_or: v / |v| when 1 / |v| is finite and positive.
fn rc_normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let rcp = 1.0 / sqrt(dot(v, v));
    if rc_finite(rcp) && rcp > 0.0 {
        return v * rcp;
    }
    return fallback;
}

// Duff et al. 2017, as geometry::onb.
fn rc_onb_t(n: vec3<f32>) -> vec3<f32> {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
}

fn rc_onb_b(n: vec3<f32>) -> vec3<f32> {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return vec3<f32>(b, sign + n.y * n.y * a, -n.y);
}

// ---- 64-bit hash (render.rs: hash01) on pairs of u32 (lo, hi). ----

fn rc_mulhi(a: u32, b: u32) -> u32 {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    return p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
}

fn rc_mul64(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    return vec2<u32>(a.x * b.x, rc_mulhi(a.x, b.x) + a.x * b.y + a.y * b.x);
}

// x ^= x >> 33.
fn rc_xs33(x: vec2<u32>) -> vec2<u32> {
    return vec2<u32>(x.x ^ (x.y >> 1u), x.y);
}

// hash01 to [0, 1): the top 24 of the 53 bits the CPU uses.
fn rc_hash01(seed: vec2<u32>) -> f32 {
    var x = rc_xs33(seed);
    x = rc_mul64(x, vec2<u32>(0xed558ccdu, 0xff51afd7u));
    x = rc_xs33(x);
    x = rc_mul64(x, vec2<u32>(0x1a85ec53u, 0xc4ceb9feu));
    x = rc_xs33(x);
    return f32(x.y >> 8u) / 16777216.0;
}

// ---- Intersection (geometry.rs). ----

// The sphere's hit distance below t_max, or -1 where the ray misses it
// (geometry.rs: sphere, up to its hit record).
fn rc_sphere_t(center: vec3<f32>, radius: f32, o: vec3<f32>, d: vec3<f32>, t_max: f32) -> f32 {
    let oc = o - center;
    let a = dot(d, d);
    let half_b = dot(oc, d);
    let l = oc - d * (half_b / a);
    let disc = radius * radius - dot(l, l);
    if disc < 0.0 {
        return -1.0;
    }
    let c = dot(oc, oc) - radius * radius;
    let q = -(half_b + select(-1.0, 1.0, half_b >= 0.0) * sqrt(a * disc));
    var t0 = 0.0;
    var t1 = 0.0;
    if q != 0.0 {
        t0 = c / q;
        t1 = q / a;
    }
    if t0 > t1 {
        let s = t0;
        t0 = t1;
        t1 = s;
    }
    let scale = max(abs(radius), 1e-30);
    let eps = RC_T_MIN * max(scale, 1.0);
    let t = select(t1, t0, t0 > eps);
    if !(t > eps && t < t_max) {
        return -1.0;
    }
    return t;
}

// The sphere's hit record at distance t (geometry.rs: sphere, from its hit
// point on). Only the nearest hit of a ray gets one: its trigonometry is
// the most of an intersection's cost, and a SIMD group of invocations would
// otherwise run it for every sphere that any of its rays hits.
fn rc_sphere_hit(center: vec3<f32>, radius: f32, o: vec3<f32>, d: vec3<f32>, t: f32) -> RcHit {
    let scale = max(abs(radius), 1e-30);
    let p = o + d * t;
    let local = (p - center) / scale;
    let n = rc_normalize_or(local, vec3<f32>(0.0, 1.0, 0.0));
    let phi = atan2(n.x, n.z);
    let u = phi / RC_TAU + 0.5;
    let theta = acos(clamp(n.y, -1.0, 1.0));
    let v = 1.0 - theta / RC_PI;
    let sin_t = sin(theta);
    var hit: RcHit;
    hit.t = t;
    hit.p = p;
    hit.po = p - center;
    hit.ng = n;
    hit.n = n;
    hit.uv = vec2<f32>(u, v);
    hit.dpdu = vec3<f32>(cos(phi), 0.0, -sin(phi)) * (scale * sin_t * RC_TAU);
    hit.dpdv = vec3<f32>(cos(theta) * sin(phi), -sin_t, cos(theta) * cos(phi)) * (-scale * RC_PI);
    return hit;
}

// The plane's hit distance below t_max, or -1.
fn rc_plane_t(obj: RcObject, o: vec3<f32>, d: vec3<f32>, t_max: f32) -> f32 {
    let normal = obj.b.xyz;
    let denom = dot(normal, d);
    if denom == 0.0 {
        return -1.0;
    }
    let t = dot(obj.a.xyz - o, normal) / denom;
    if !(t > RC_T_MIN && t < t_max) {
        return -1.0;
    }
    return t;
}

fn rc_plane_hit(obj: RcObject, o: vec3<f32>, d: vec3<f32>, t: f32) -> RcHit {
    let p = o + d * t;
    let rel = p - obj.a.xyz;
    let scale = obj.a.w;
    var hit: RcHit;
    hit.t = t;
    hit.p = p;
    hit.po = p;
    hit.ng = obj.b.xyz;
    hit.n = obj.b.xyz;
    hit.uv = vec2<f32>(dot(rel, obj.c.xyz), dot(rel, obj.d.xyz)) / scale;
    hit.dpdu = obj.c.xyz * scale;
    hit.dpdv = obj.d.xyz * scale;
    return hit;
}

fn rc_slab(node: RcNode, o: vec3<f32>, inv: vec3<f32>, t_max: f32) -> bool {
    let t0 = (node.lo - o) * inv;
    let t1 = (node.hi - o) * inv;
    let tmin = min(t0, t1);
    let tmax = max(t0, t1);
    let enter = max(max(max(tmin.x, tmin.y), tmin.z), 0.0);
    let exit = min(min(min(tmax.x, tmax.y), tmax.z), t_max);
    // Conservative in f32: boxes are entered a little early.
    return !(enter > exit * (1.0 + 1e-5) + 1e-7);
}

// Möller-Trumbore: (t, b1, b2) in *out.
fn rc_triangle(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, o: vec3<f32>, d: vec3<f32>, t_max: f32, out: ptr<function, vec3<f32>>) -> bool {
    let e1 = b - a;
    let e2 = c - a;
    let pv = cross(d, e2);
    let det = dot(e1, pv);
    if det == 0.0 {
        return false;
    }
    let inv = 1.0 / det;
    let tv = o - a;
    let u = dot(tv, pv) * inv;
    if !(u >= 0.0 && u <= 1.0) {
        return false;
    }
    let qv = cross(tv, e1);
    let v = dot(d, qv) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let tt = dot(e2, qv) * inv;
    if tt > RC_T_MIN && tt < t_max {
        *out = vec3<f32>(tt, u, v);
        return true;
    }
    return false;
}

fn rc_safe_inv(x: f32) -> f32 {
    let s = select(-1e-30, 1e-30, x >= 0.0);
    return 1.0 / select(x, s, abs(x) < 1e-30);
}

// The nearest triangle of the mesh whose BVH nodes are root .. end (in
// the order of plan.rs: threaded): (t, b1, b2) in *best and the triangle in
// *best_tri; any: stop at the first hit. The same triangles in the same
// order as the CPU's traversal with its stack.
fn rc_mesh(
    root: u32, end: u32, o: vec3<f32>, d: vec3<f32>, t_max: f32, any: bool, best: ptr<function, vec3<f32>>,
    best_tri: ptr<function, u32>,
) -> bool {
    let inv = vec3<f32>(rc_safe_inv(d.x), rc_safe_inv(d.y), rc_safe_inv(d.z));
    var t_best = t_max;
    var found = false;
    var at = root;
    while at < end {
        let node = rc_nodes[at];
        if !rc_slab(node, o, inv, t_best) {
            // Past the node's subtree: its end, or the next node after a leaf.
            at = select(node.start, at + 1u, node.count > 0u);
            continue;
        }
        if node.count > 0u {
            for (var k = 0u; k < node.count; k++) {
                let leaf = node.start + k;
                var r: vec3<f32>;
                if rc_triangle(rc_leaves[leaf].a, rc_leaves[leaf].b, rc_leaves[leaf].c, o, d, t_best, &r) {
                    t_best = r.x;
                    *best = r;
                    *best_tri = rc_leaves[leaf].tri;
                    found = true;
                    if any {
                        return true;
                    }
                }
            }
        }
        at += 1u;
    }
    return found;
}

fn rc_mesh_hit(o: vec3<f32>, d: vec3<f32>, found: vec3<f32>, index: u32) -> RcHit {
    let tri = rc_triangles[index];
    let b1 = found.y;
    let b2 = found.z;
    let b0 = 1.0 - b1 - b2;
    let va = rc_vertices[tri.v.x];
    let vb = rc_vertices[tri.v.y];
    let vc = rc_vertices[tri.v.z];
    var h: RcHit;
    h.t = found.x;
    h.p = o + d * found.x;
    h.po = va.po.xyz * b0 + vb.po.xyz * b1 + vc.po.xyz * b2;
    h.uv = vec2<f32>(va.p.w, va.po.w) * b0 + vec2<f32>(vb.p.w, vb.po.w) * b1 + vec2<f32>(vc.p.w, vc.po.w) * b2;
    h.ng = rc_normalize_or(cross(vb.p.xyz - va.p.xyz, vc.p.xyz - va.p.xyz), vec3<f32>(0.0, 0.0, 1.0));
    h.n = rc_normalize_or(va.n.xyz * b0 + vb.n.xyz * b1 + vc.n.xyz * b2, h.ng);
    var dpdu = va.t.xyz * b0 + vb.t.xyz * b1 + vc.t.xyz * b2;
    var dpdv = va.b.xyz * b0 + vb.b.xyz * b1 + vc.b.xyz * b2;
    let c = cross(dpdu, dpdv);
    if tri.v.w == 0u || !(dot(c, c) > 0.0) {
        dpdu = tri.fu.xyz;
        dpdv = tri.fv.xyz;
    }
    h.dpdu = dpdu;
    h.dpdv = dpdv;
    return h;
}

// ---- Shading points (render.rs: shading_point). ----

// Where the differential ray o + t rd meets the tangent plane (p, n), less p;
// false when it does not.
fn rc_plane_offset(o: vec3<f32>, rd: vec3<f32>, p: vec3<f32>, n: vec3<f32>, out: ptr<function, vec3<f32>>) -> bool {
    let denom = dot(n, rd);
    if denom == 0.0 {
        return false;
    }
    let t = dot(n, p - o) / denom;
    let q = o + rd * t;
    if !rc_finite3(q) {
        return false;
    }
    *out = q - p;
    return true;
}

// dp = du dpdu + dv dpdv in the least-squares sense.
fn rc_uv_derivative(dp: vec3<f32>, dpdu: vec3<f32>, dpdv: vec3<f32>) -> vec2<f32> {
    let a00 = dot(dpdu, dpdu);
    let a01 = dot(dpdu, dpdv);
    let a11 = dot(dpdv, dpdv);
    let det = a00 * a11 - a01 * a01;
    if !(abs(det) > 0.0) || !rc_finite(det) {
        return vec2<f32>(0.0);
    }
    let b0 = dot(dpdu, dp);
    let b1 = dot(dpdv, dp);
    let r = vec2<f32>((a11 * b0 - a01 * b1) / det, (a00 * b1 - a01 * b0) / det);
    if rc_finite(r.x) && rc_finite(r.y) {
        return r;
    }
    return vec2<f32>(0.0);
}

fn rc_shading_input(o: vec3<f32>, d: vec3<f32>, hit: RcHit, object: u32) -> ShadeInput {
    let dir = normalize(d);
    let flip = dot(hit.ng, dir) > 0.0;
    let ng = select(hit.ng, -hit.ng, flip);
    var n = select(hit.n, -hit.n, flip);
    if dot(n, ng) <= 0.0 {
        n = ng;
    }
    var dpdx = vec3<f32>(0.0);
    var dpdy = vec3<f32>(0.0);
    var ox: vec3<f32>;
    var oy: vec3<f32>;
    if rc_plane_offset(o, d + rc_camera.ddx, hit.p, ng, &ox) && rc_plane_offset(o, d + rc_camera.ddy, hit.p, ng, &oy) {
        dpdx = ox;
        dpdy = oy;
    }
    if rc_camera.filtering == 0u {
        dpdx = vec3<f32>(0.0);
        dpdy = vec3<f32>(0.0);
    }
    let duvdx = rc_uv_derivative(dpdx, hit.dpdu, hit.dpdv);
    let duvdy = rc_uv_derivative(dpdy, hit.dpdu, hit.dpdv);
    var visible = 0xFFFFFFFFu;
    if rc_camera.shadows != 0u {
        let ap = abs(hit.p);
        let scale = max(max(max(ap.x, ap.y), ap.z), 1.0);
        // The CPU offsets the origin by 1e-7 (in f64); f32 hit points are
        // not that exact, so the offset is 1e-5 here. A light behind the
        // surface (on the side away from the viewer) is then occluded by the
        // surface itself, which the CPU's ray finds at once and this origin
        // can miss at grazing angles: that is tested directly, with the
        // CPU's own grazing limit for a sphere (its ray from 1e-7 outside
        // misses the sphere when -cos < sqrt(1 - (r / (r + 1e-7 scale))^2)).
        let origin = hit.p + ng * (1e-5 * scale);
        var graze = 0.0;
        if rc_objects[object].kind == RC_KIND_SPHERE {
            // 1 - (r / (r + d))^2 is 2 d / r to first order (f32 would lose it).
            let r = abs(rc_objects[object].a.w);
            graze = sqrt(2e-7 * scale / max(r, 1e-30));
        }
        for (var k = 0u; k < min(rc_camera.light_count, 32u); k++) {
            let to = rc_lights[k].position - origin;
            let dist = length(to);
            let l = rc_lights[k].position - hit.p;
            let behind = dot(l, ng) < -graze * length(l);
            if dist > 0.0 && (behind || rc_occluded(origin, to / dist, dist * (1.0 - 1e-5))) {
                visible &= ~(1u << k);
            }
        }
    }
    let t = rc_normalize_or(hit.dpdu, rc_onb_t(n));
    let b = rc_normalize_or(hit.dpdv, rc_onb_b(n));
    return ShadeInput(
        hit.p, hit.po, n, ng, hit.uv, t, b, dir, rc_camera.time, dpdx, dpdy, duvdx, duvdy, hit.dpdu, hit.dpdv, visible,
    );
}

// One invocation per pixel of the rows from row0 on (a band per dispatch): every stratum of the pixel
// (render.rs: render_tile), the background where a ray hits nothing.
@compute @workgroup_size(8, 8)
fn rc_main(@builtin(global_invocation_id) id: vec3<u32>) {
    let cam = rc_camera;
    let px = id.x;
    let py = id.y + cam.row0;
    if px >= cam.width || py >= cam.height {
        return;
    }
    let n = max(cam.strata, 1u);
    let nf = f32(n);
    let weight = 1.0 / f32(n * n);
    var accum = vec3<f32>(0.0);
    var first = RC_NONE;
    let s_end = min(cam.sample_first + min(cam.sample_count, n * n), n * n);
    for (var s = cam.sample_first; s < s_end; s++) {
        let a = f32(s % n);
        let b = f32(s / n);
        var jx = 0.5;
        var jy = 0.5;
        if n > 1u {
            // seed = (py << 40) ^ (px << 16) ^ s as a 64-bit pair.
            let seed = vec2<u32>((px << 16u) ^ s, (py << 8u) ^ (px >> 16u));
            jx = rc_hash01(seed);
            jy = rc_hash01(seed ^ vec2<u32>(0x7f4a7c15u, 0x9e3779b9u));
        }
        let fx = (f32(px) + (a + jx) / nf) / f32(cam.width);
        let fy = (f32(py) + (b + jy) / nf) / f32(cam.height);
        let dir = cam.forward + cam.right * ((2.0 * fx - 1.0) * cam.tan_half_fov * cam.aspect)
            + cam.up * ((1.0 - 2.0 * fy) * cam.tan_half_fov);
        var hit: RcHit;
        let k = rc_nearest(cam.position, dir, &hit);
        if s == cam.sample_first {
            first = k;
        }
        if k == RC_NONE {
            accum += cam.background * weight;
        } else {
            let input = rc_shading_input(cam.position, dir, hit, k);
            let c = rc_shade(rc_objects[k].surface, input);
            let f = vec3<f32>(select(0.0, c.x, rc_finite(c.x)), select(0.0, c.y, rc_finite(c.y)), select(0.0, c.z, rc_finite(c.z)));
            accum += f * weight;
        }
    }
    let id_out = select(f32(first), -1.0, first == RC_NONE);
    rc_output[py * cam.width + px] = vec4<f32>(accum, id_out);
}
