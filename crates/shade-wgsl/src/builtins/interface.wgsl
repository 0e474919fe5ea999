// The interface between a host and the emitted surfaces (docs/wgsl-interface.md).
// Items start at a `//@ name` line and run to the next one; `uses` names the
// items an item needs.

//@ shade_input
// The shading point, world space except Po: `struct ShadeInput`, generated
// from the one table of globals, shade_ir::SHADING_POINT (names, types and
// byte offsets; docs/wgsl-interface.md), followed by `visible: u32`. Bit k of
// visible clear: light k is in shadow for this point (lights from the 32nd
// on are always visible); hosts that cast no shadow rays write 0xFFFFFFFF.

//@ scene
// Scene-wide values: ambient radiance (multiplied by ka), how many lights of
// sh_lights to use, the eye position and the time (the last two are read by
// the fragment entry points only). Size 32.
struct Scene {
    ambient: vec3<f32>,
    light_count: u32,
    eye: vec3<f32>,
    time: f32,
}
@group(0) @binding(0) var<uniform> sh_scene: Scene;

//@ lights uses scene
// A point light: world-space position and radiant intensity (colour times
// intensity), falling off as 1 / r^2. Stride 32.
struct Light {
    position: vec3<f32>,
    color: vec3<f32>,
}
@group(0) @binding(1) var<storage, read> sh_lights: array<Light>;

//@ fragment uses scene normalize_or<vec3f> cross3 dot3
// What a vertex shader hands to the fragment entry points, world space
// except Po.
struct FragmentInput {
    @location(0) @interpolate(perspective, center) P: vec3<f32>,
    @location(1) @interpolate(perspective, center) N: vec3<f32>,
    @location(2) @interpolate(perspective, center) uv: vec2<f32>,
    @location(3) @interpolate(perspective, center) T: vec3<f32>,
    @location(4) @interpolate(perspective, center) B: vec3<f32>,
    @location(5) @interpolate(perspective, center) Po: vec3<f32>,
}

// The shading point of a fragment: the differentials are the quad's
// derivatives (dpdx, dpdy) of P and uv; N, T, B are renormalized; Ng is the
// normal of the pixel's footprint turned to N's side; I points from the eye
// to P; dPdu, dPdv are T and B as interpolated (not renormalized: smooth
// across triangles, as the CPU renderer's mesh tangents are), and where T
// and B are zero or parallel they solve dP/dx = dPdu du/dx + dPdv dv/dx
// (and the same along y), falling back to the normalized T and B where the
// uv mapping is degenerate too.
fn sh_fragment_input(f: FragmentInput) -> ShadeInput {
    let dPdx = dpdx(f.P);
    let dPdy = dpdy(f.P);
    let duvdx = dpdx(f.uv);
    let duvdy = dpdy(f.uv);
    let n = sh_normalize_or_vec3f(f.N, vec3<f32>(0.0, 0.0, 1.0));
    let t = sh_normalize_or_vec3f(f.T, vec3<f32>(0.0));
    let b = sh_normalize_or_vec3f(f.B, vec3<f32>(0.0));
    let g = sh_normalize_or_vec3f(sh_cross3(dPdx, dPdy), n);
    let ng = select(g, -g, sh_dot3(g, n) < 0.0);
    let i = sh_normalize_or_vec3f(f.P - sh_scene.eye, -n);
    var dpdu = f.T;
    var dpdv = f.B;
    let tb = sh_cross3(f.T, f.B);
    if !(sh_dot3(tb, tb) > 0.0) {
        dpdu = t;
        dpdv = b;
        let det = duvdx.x * duvdy.y - duvdx.y * duvdy.x;
        if abs(det) > 1e-30 {
            dpdu = (dPdx * duvdy.y - dPdy * duvdx.y) / det;
            dpdv = (dPdy * duvdx.x - dPdx * duvdy.x) / det;
        }
    }
    return ShadeInput(f.P, f.Po, n, ng, f.uv, t, b, i, sh_scene.time, dPdx, dPdy, duvdx, duvdy, dpdu, dpdv, 0xFFFFFFFFu);
}

//@ fragment_unfiltered uses fragment
// The shading point of a fragment with a zero footprint (point sampling, as
// the CPU renderer without filtering): sh_fragment_input's, with dPdx, dPdy,
// duvdx and duvdy zero. Ng, dPdu and dPdv still come from the derivatives.
fn sh_fragment_input_unfiltered(f: FragmentInput) -> ShadeInput {
    var s = sh_fragment_input(f);
    s.dPdx = vec3<f32>(0.0);
    s.dPdy = vec3<f32>(0.0);
    s.duvdx = vec2<f32>(0.0);
    s.duvdy = vec2<f32>(0.0);
    return s;
}
