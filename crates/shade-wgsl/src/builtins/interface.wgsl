// The interface between a host and the emitted surfaces (docs/wgsl-interface.md).
// Items start at a `//@ name` line and run to the next one; `uses` names the
// items an item needs.

//@ shade_input
// The shading point, world space except Po. Byte layout (uniform and storage
// rules alike): P 0, Po 16, N 32, Ng 48, uv 64, T 80, B 96, I 112, time 124,
// dPdx 128, dPdy 144, duvdx 160, duvdy 168, dPdu 176, dPdv 192; size 208.
struct ShadeInput {
    P: vec3<f32>,
    Po: vec3<f32>,
    N: vec3<f32>,
    Ng: vec3<f32>,
    uv: vec2<f32>,
    T: vec3<f32>,
    B: vec3<f32>,
    I: vec3<f32>,
    time: f32,
    dPdx: vec3<f32>,
    dPdy: vec3<f32>,
    duvdx: vec2<f32>,
    duvdy: vec2<f32>,
    dPdu: vec3<f32>,
    dPdv: vec3<f32>,
}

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
