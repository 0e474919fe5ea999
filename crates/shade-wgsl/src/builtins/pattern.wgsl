// Antialiased patterns (checkerboards, bricks) and the Catmull-Rom spline,
// ported from shade-eval's kernels/pattern.rs operation for operation in f32.
// Filter widths are full box widths in pattern units; below 2^-20 the
// unfiltered value is returned. Coordinates are reduced modulo the period in
// float first.

//@ parity
// floor(x) odd: 1, even: 0 (computed in float; huge x is even).
fn sh_floor_parity(x: f32) -> f32 {
    let f = floor(x);
    let p = f - 2.0 * floor(f * 0.5);
    return select(0.0, 1.0, p == 1.0);
}

//@ square_wave uses parity
// Box-filtered square wave: +1 where floor(p) is even, -1 where odd,
// averaged over [p - w/2, p + w/2].
fn sh_square_wave_box(p: f32, w_in: f32) -> f32 {
    let w = abs(w_in);
    if !(w >= 9.5367431640625e-7) {
        return 1.0 - 2.0 * sh_floor_parity(p);
    }
    let q = clamp(p - 2.0 * floor(p * 0.5), 0.0, 2.0);
    var i: f32;
    if w <= 1.0 {
        let e = floor(q + 0.5);
        let d = q - e;
        let c_right = select(1.0, -1.0, e == 1.0);
        i = c_right * clamp(2.0 * d / w, -1.0, 1.0);
    } else {
        let wc = min(w, 1e30);
        let a = (q - wc * 0.5) * 0.5;
        let b = (q + wc * 0.5) * 0.5;
        let fa = a - floor(a);
        let fb = b - floor(b);
        i = 2.0 * (abs(fa - 0.5) - abs(fb - 0.5)) / wc;
    }
    return clamp(i, -1.0, 1.0);
}

//@ checker2d uses square_wave
// Box-filtered checkerboard of unit squares: 1 where floor(s) + floor(t) is
// odd, in [0, 1].
fn sh_checker2d(p: vec2<f32>, w: vec2<f32>) -> f32 {
    let i = sh_square_wave_box(p.x, w.x) * sh_square_wave_box(p.y, w.y);
    return clamp(0.5 - 0.5 * i, 0.0, 1.0);
}

//@ checker3d uses square_wave
// The solid checkerboard of unit cubes.
fn sh_checker3d(p: vec3<f32>, w: vec3<f32>) -> f32 {
    let i = sh_square_wave_box(p.x, w.x) * sh_square_wave_box(p.y, w.y) * sh_square_wave_box(p.z, w.z);
    return clamp(0.5 - 0.5 * i, 0.0, 1.0);
}

//@ pulse_train
// Box-filtered pulses of width h centred on the integers, in [0, 1].
fn sh_pulse_train_box(x: f32, h_in: f32, w_in: f32) -> f32 {
    let h = clamp(h_in, 0.0, 1.0);
    if h <= 0.0 {
        return 0.0;
    }
    if h >= 1.0 {
        return 1.0;
    }
    let w = abs(w_in);
    let q = clamp(x - floor(x), 0.0, 1.0);
    let half_h = h * 0.5;
    if !(w >= 9.5367431640625e-7) {
        let d = abs(q - floor(q + 0.5));
        return select(0.0, 1.0, d < half_h);
    }
    var v: f32;
    if w <= min(h, 1.0 - h) {
        let d = abs(q - floor(q + 0.5));
        v = 0.5 + (half_h - d) / w;
    } else {
        let wc = min(w, 1e30);
        let y = q + half_h;
        let a = y - wc * 0.5;
        let b = y + wc * 0.5;
        let fa = floor(a);
        let fb = floor(b);
        let ia = fa * h + min(a - fa, h);
        let ib = fb * h + min(b - fb, h);
        v = (ib - ia) / wc;
    }
    return clamp(v, 0.0, 1.0);
}

//@ brick_mortar uses parity pulse_train
// Mortar of a running-bond wall of 1 x 1 bricks (odd rows shifted by 1/2):
// 1 in the mortar, 0 on bricks, box-filtered by the widths `fw`.
fn sh_brick_mortar(st: vec2<f32>, mortar_width: f32, fw: vec2<f32>) -> f32 {
    let odd = sh_floor_parity(st.y);
    let s_row = st.x - 0.5 * odd;
    let mt = sh_pulse_train_box(st.y, mortar_width, fw.y);
    let ms = sh_pulse_train_box(s_row, mortar_width, fw.x);
    return clamp(ms + mt - ms * mt, 0.0, 1.0);
}

//@ brick_id uses parity
// (column, row) of the brick containing st.
fn sh_brick_id(st: vec2<f32>) -> vec2<f32> {
    let row = floor(st.y);
    let odd = sh_floor_parity(st.y);
    let s_row = st.x - 0.5 * odd;
    return vec2<f32>(floor(s_row), row);
}

//@ catmull_rom
// Catmull-Rom weights of the four control points at x in [0, 1].
fn sh_catmull_rom(x: f32) -> vec4<f32> {
    let h = 0.5;
    let x2 = x * x;
    let w0 = ((-h * x + 1.0) * x - h) * x;
    let w1 = (1.5 * x - 2.5) * x2 + 1.0;
    let w2 = ((-1.5 * x + 2.0) * x + h) * x;
    let w3 = (h * x - h) * x2;
    return vec4<f32>(w0, w1, w2, w3);
}

//@ spline<T,N> uses catmull_rom
// RenderMan's spline(t, k0 .. k(N-1)): one span per consecutive pair of
// k1 .. k(N-2), t clamped to [0, 1], the span index clamped, so no knot
// index is ever out of bounds.
fn sh_spline$N_$S(t: f32, k: array<$T, $N>) -> $T {
    let nspans = max($N - 3, 1);
    let spans = f32(nspans);
    let x = min(max(t, 0.0), 1.0) * spans;
    let segf = clamp(floor(x), 0.0, spans - 1.0);
    let f = clamp(x - segf, 0.0, 1.0);
    let seg = min(i32(segf), nspans - 1);
    let w = sh_catmull_rom(f);
    let last = $N - 1;
    return k[min(seg, last)] * w.x + k[min(seg + 1, last)] * w.y + k[min(seg + 2, last)] * w.z
        + k[min(seg + 3, last)] * w.w;
}
