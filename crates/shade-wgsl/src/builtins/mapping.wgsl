// Texture-coordinate mappings, ported from kernels/mapping.rs in f32:
// planar, cylindrical and spherical around +y, and the slide projector.

//@ planar
// (dot(p, u), dot(p, v)), left to right.
fn sh_planar(p: vec3<f32>, u: vec3<f32>, v: vec3<f32>) -> vec2<f32> {
    return vec2<f32>((p.x * u.x + p.y * u.y) + p.z * u.z, (p.x * v.x + p.y * v.y) + p.z * v.z);
}

//@ azimuth uses finite<f>
// u = atan2(x, z) / 2 pi + 1/2 in [0, 1); 1/2 on the axis or for non-finite
// input. Above 2^100 both coordinates are scaled by the exact 2^-100 first,
// so the divisions stay where WGSL bounds them.
fn sh_azimuth_u(x_in: f32, z_in: f32) -> f32 {
    let m0 = max(abs(x_in), abs(z_in));
    if !(m0 >= 0x1p-126f) || !sh_finite_f(x_in) || !sh_finite_f(z_in) {
        return 0.5;
    }
    let big = m0 > 0x1p100f;
    let x = select(x_in, x_in * 0x1p-100f, big);
    let z = select(z_in, z_in * 0x1p-100f, big);
    let m = select(m0, m0 * 0x1p-100f, big);
    // A zero x / m is taken as +0 (an implementation may ignore the sign of
    // a zero, and SwiftShader's atan2 gets -0 wrong): u = 1/2 for z > 0, and
    // 1, which wraps to 0, for z < 0, as the interpreter's -0 gives.
    let xs = x / m;
    let zs = z / m;
    let u = select(atan2(xs, zs), select(0.0, 3.1415927, zs < 0.0), xs == 0.0) / 6.2831855 + 0.5;
    return select(max(u, 0.0), 0.0, u >= 1.0);
}

//@ cylindrical uses azimuth
fn sh_cylindrical(p: vec3<f32>) -> vec2<f32> {
    return vec2<f32>(sh_azimuth_u(p.x, p.z), p.y);
}

//@ spherical uses azimuth finite<vec3f>
// (u as cylindrical, 1/2 + atan2(y, sqrt(x^2 + z^2)) / pi) of p divided by
// its largest |component|; (1/2, 1/2) at the origin.
fn sh_spherical(p_in: vec3<f32>) -> vec2<f32> {
    let m0 = max(max(max(0.0, abs(p_in.x)), abs(p_in.y)), abs(p_in.z));
    if !(m0 >= 0x1p-126f) || !all(sh_finite_vec3f(p_in)) {
        return vec2<f32>(0.5, 0.5);
    }
    let big = m0 > 0x1p100f;
    let p = select(p_in, p_in * 0x1p-100f, big);
    let m = select(m0, m0 * 0x1p-100f, big);
    let q = p / m;
    let rho = sqrt(q.x * q.x + q.z * q.z);
    // rho > 0 where q.y = 0 (|q| has a component of 1): latitude 0 for
    // either zero.
    let lat = select(atan2(q.y, rho), 0.0, q.y == 0.0);
    let v = clamp(0.5 + lat / 3.1415927, 0.0, 1.0);
    // The azimuth of p_in (azimuth scales x and z by their own largest):
    // q's x and z, and p's where p was scaled, can be subnormal or zero
    // where |p.y| dominates, and GPUs flush subnormals to zero.
    return vec2<f32>(sh_azimuth_u(p_in.x, p_in.z), v);
}

//@ project uses finite<f>
// Applies a projector matrix and divides: (x/w, y/w, 1) in front of the
// projector (w > 1e-8), else (0, 0, 0). Column i of `h` holds row i of the
// CPU's row-major matrix (upload mapping::projector_matrix as it is).
fn sh_project(h: mat4x4<f32>, p: vec3<f32>) -> vec3<f32> {
    let c3 = h[3];
    let w = ((c3.x * p.x + c3.y * p.y) + c3.z * p.z) + c3.w;
    if !(w > 1e-8) || !sh_finite_f(w) {
        return vec3<f32>(0.0);
    }
    let lim = w * 1048576.0;
    let c0 = h[0];
    let c1 = h[1];
    let x = clamp(((c0.x * p.x + c0.y * p.y) + c0.z * p.z) + c0.w, -lim, lim);
    let y = clamp(((c1.x * p.x + c1.y * p.y) + c1.z * p.z) + c1.w, -lim, lim);
    return vec3<f32>(x / w, y / w, 1.0);
}
