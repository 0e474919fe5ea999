// Normals, frames and Phong's model, ported from kernels/shading.rs in f32.

//@ onb
// Orthonormal basis around a unit n (Duff et al. 2017), branchless;
// n.z = -0 counts as >= 0.
struct ShBasis {
    t: vec3<f32>,
    b: vec3<f32>,
}

fn sh_onb(n: vec3<f32>) -> ShBasis {
    let sg = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sg + n.z);
    let c = n.x * n.y * a;
    let t = vec3<f32>(1.0 + sg * n.x * n.x * a, sg * c, -sg * n.x);
    let b = vec3<f32>(c, sg + n.y * n.y * a, -n.y);
    return ShBasis(t, b);
}

//@ tangent_frame uses normalize_or<vec3f> dot3 cross3 onb
// Orthonormal shading frame from a normal and a possibly degenerate tangent
// and bitangent: Gram-Schmidt twice, onb(n) when t is degenerate or within
// 1e-3 of parallel to n, b = +-cross(n, t) with the given handedness.
struct ShFrame {
    t: vec3<f32>,
    b: vec3<f32>,
    n: vec3<f32>,
}

fn sh_tangent_frame(n_in: vec3<f32>, t_in: vec3<f32>, b_in: vec3<f32>) -> ShFrame {
    let zero = vec3<f32>(0.0);
    let n = sh_normalize_or_vec3f(n_in, vec3<f32>(0.0, 0.0, 1.0));
    let t0 = sh_normalize_or_vec3f(t_in, zero);
    let tp1 = t0 - n * sh_dot3(n, t0);
    let tp = tp1 - n * sh_dot3(n, tp1);
    let len = sqrt(sh_dot3(tp, tp));
    var t = sh_onb(n).t;
    if len > 1e-3 {
        t = tp / len;
    }
    let nt = sh_cross3(n, t);
    let bg = sh_normalize_or_vec3f(b_in, zero);
    let s = select(1.0, -1.0, sh_dot3(nt, bg) < 0.0);
    return ShFrame(t, nt * s, n);
}

//@ tangent_space uses tangent_frame normalize_or<vec3f>
// A tangent-space normal (from sample_normal) in the frame of N, T, B; N
// where it is degenerate.
fn sh_tangent_space(ts_in: vec3<f32>, n: vec3<f32>, t: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    let f = sh_tangent_frame(n, t, b);
    let ts = sh_normalize_or_vec3f(ts_in, vec3<f32>(0.0, 0.0, 1.0));
    return sh_normalize_or_vec3f(f.t * ts.x + f.b * ts.y + f.n * ts.z, f.n);
}

//@ object_space uses normalize_or<vec3f>
// An object-space normal, normalized; N (itself falling back to +z) where
// it is zero.
fn sh_object_space(os: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return sh_normalize_or_vec3f(os, sh_normalize_or_vec3f(n, vec3<f32>(0.0, 0.0, 1.0)));
}

//@ bump uses normalize_or<vec3f> maxc<vec3f> finite<f> finite<vec3f> cross3 dot3 onb
// shading.rs bump_uv (pbrt-v4's BumpMap): the tangents displaced by
// amount dh N, crossed, normalized and turned to N's side; degenerate
// tangents fall back to onb(N), a degenerate result to N.
fn sh_bump(dh_du: f32, dh_dv: f32, amount: f32, n_in: vec3<f32>, dpdu_in: vec3<f32>, dpdv_in: vec3<f32>) -> vec3<f32> {
    let n = sh_normalize_or_vec3f(n_in, vec3<f32>(0.0, 0.0, 1.0));
    let c = sh_cross3(dpdu_in, dpdv_in);
    let degenerate = !(sh_maxc_vec3f(abs(c)) > 0x1p-126f) || !all(sh_finite_vec3f(c));
    var dpdu = dpdu_in;
    var dpdv = dpdv_in;
    if degenerate {
        let basis = sh_onb(n);
        dpdu = basis.t;
        dpdv = basis.b;
    }
    let a = select(0.0, amount, sh_finite_f(amount));
    let hu = select(0.0, dh_du, sh_finite_f(dh_du));
    let hv = select(0.0, dh_dv, sh_finite_f(dh_dv));
    let du = dpdu + n * (a * hu);
    let dv = dpdv + n * (a * hv);
    let m = sh_normalize_or_vec3f(sh_cross3(du, dv), n);
    return select(m, -m, sh_dot3(m, n) < 0.0);
}

//@ phong_light uses normalize_or<vec3f> dot3
// log(1 - h) for h in [0, 1), accurate for small h (7-term series below
// 2^-8).
fn sh_ln_one_minus(h: f32) -> f32 {
    if h < 0.00390625 {
        var s = 1.0 / 7.0;
        s = s * h + 1.0 / 6.0;
        s = s * h + 1.0 / 5.0;
        s = s * h + 1.0 / 4.0;
        s = s * h + 1.0 / 3.0;
        s = s * h + 1.0 / 2.0;
        s = s * h + 1.0;
        return -h * s;
    }
    return log(1.0 - h);
}

// (1 - h)^q with h clamped to [0, 1] and q to [0, 1e8], 0^0 = 1, as
// exp(q log(1 - h)); exponents below -87 give 0. In [0, 1].
fn sh_lobe_from_one_minus(h_in: f32, q_in: f32) -> f32 {
    let q = min(max(q_in, 0.0), 1e8);
    if q == 0.0 {
        return 1.0;
    }
    let h = min(max(h_in, 0.0), 1.0);
    if h >= 1.0 {
        return 0.0;
    }
    let e = q * sh_ln_one_minus(h);
    if e < -87.0 {
        return 0.0;
    }
    return min(exp(e), 1.0);
}

// Phong's model for one light, [ka + kd (n.l)+ + ks (v.r)+^q] li / r2, with
// the lobe computed from h = |r - v|^2 / 2 (stable at large q) and r2
// clamped below by 1e-8.
fn sh_phong_light(
    n_in: vec3<f32>, v_in: vec3<f32>, l_in: vec3<f32>, ka: vec3<f32>, kd: vec3<f32>, ks: vec3<f32>, q: f32,
    li: vec3<f32>, r2_in: f32,
) -> vec3<f32> {
    let n = sh_normalize_or_vec3f(n_in, vec3<f32>(0.0, 0.0, 1.0));
    let v = sh_normalize_or_vec3f(v_in, n);
    let l = sh_normalize_or_vec3f(l_in, n);
    let nl = sh_dot3(n, l);
    let diffuse = clamp(nl, 0.0, 1.0);
    let r = n * (2.0 * nl) - l;
    let d = r - v;
    let spec = sh_lobe_from_one_minus(sh_dot3(d, d) * 0.5, q);
    let r2 = max(r2_in, 1e-8);
    return (ka + kd * diffuse + ks * spec) * li / r2;
}

//@ phong uses phong_light lights dot3 sat<vec3f>
// Reflected radiance: ka * ambient plus, for each light, sh_phong_light with
// v = -I and l, r2 from the light's position; saturated. Lights whose bit in
// `visible` (ShadeInput::visible) is clear are skipped (k < 32 only).
fn sh_phong(
    ka: vec3<f32>, kd: vec3<f32>, ks: vec3<f32>, q: f32, normal: vec3<f32>, p: vec3<f32>, i: vec3<f32>, visible: u32,
) -> vec3<f32> {
    var sum = ka * sh_scene.ambient;
    let count = min(sh_scene.light_count, arrayLength(&sh_lights));
    for (var k = 0u; k < count; k++) {
        if k < 32u && (visible & (1u << k)) == 0u {
            continue;
        }
        let light = sh_lights[k];
        let d = light.position - p;
        sum = sum + sh_phong_light(normal, -i, d, ka, kd, ks, q, light.color, sh_dot3(d, d));
    }
    return sh_sat_vec3f(sum);
}

//@ mix_material uses sat<vec3f>
// mix of two materials' radiance: a (1 - t) + b t (exact at t = 0 and 1),
// each product and the sum saturated, as the CPU's mix.
fn sh_mix_material(a: vec3<f32>, b: vec3<f32>, t: f32) -> vec3<f32> {
    return sh_sat_vec3f(sh_sat_vec3f(a * (1.0 - t)) + sh_sat_vec3f(b * t));
}

//@ add_material uses sat<vec3f>
// a + b of materials: the sum of their radiance, saturated as the CPU's.
fn sh_add_material(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    return sh_sat_vec3f(a + b);
}

//@ scale_material uses sat<vec3f>
// k * m of a material: its radiance times k per channel, saturated.
fn sh_scale_material(m: vec3<f32>, k: vec3<f32>) -> vec3<f32> {
    return sh_sat_vec3f(m * k);
}
