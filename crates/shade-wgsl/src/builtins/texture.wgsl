// Texture lookups done by hand with textureLoad, as kernels/texture.rs does
// them: wrap in float before any integer conversion, bilinear within a level,
// trilinear between the two nearest levels of the mip chain. Textures hold
// linear RGBA (sRGB decoded by the host) with the full chain the CPU's
// `Texture` builds (each level max(1, floor(w / 2)) x max(1, floor(h / 2))),
// row 0 the bottom row (t = 0). Wrap modes: 0 repeat, 1 clamp, 2 mirror.

//@ texture uses fract<f> finite<f>
// The continuous coordinate reduced for the wrap mode: [0, 1) for repeat,
// [0, 1] for clamp, [0, 2] for mirror; non-finite gives 0.
fn sh_tex_reduce(s_in: f32, wrap: u32) -> f32 {
    let s = select(0.0, s_in, sh_finite_f(s_in));
    if wrap == 0u {
        return sh_fract_f(s);
    }
    if wrap == 1u {
        return clamp(s, 0.0, 1.0);
    }
    return clamp(s - 2.0 * floor(s * 0.5), 0.0, 2.0);
}

// Texel index of texel i (floored first) in a row of n under the wrap mode,
// always in [0, n - 1].
fn sh_tex_wrap_index(i_in: f32, n: u32, wrap: u32) -> i32 {
    let nf = f32(n);
    let i = floor(i_in);
    var m = i;
    if wrap != 1u {
        let p = select(nf, nf * 2.0, wrap == 2u);
        var r = i - p * floor(i / p);
        if r < 0.0 {
            r += p;
        }
        if r >= p {
            r -= p;
        }
        m = select(r, p - 1.0 - r, wrap == 2u && r >= nf);
    }
    m = min(max(m, 0.0), nf - 1.0);
    return min(i32(m), i32(n) - 1);
}

// Bilinear lookup in one level: x = s w - 1/2, texels floor(x) and
// floor(x) + 1 wrapped, weight x - floor(x); the same along t.
fn sh_tex_bilinear(tex: texture_2d<f32>, level: i32, st: vec2<f32>, wrap: u32) -> vec4<f32> {
    // The level's size, max(1, size0 >> level), as the CPU's chain has it.
    let size = max(textureDimensions(tex) >> vec2<u32>(u32(level)), vec2<u32>(1u));
    let xs = sh_tex_reduce(st.x, wrap) * f32(size.x) - 0.5;
    let x0 = floor(xs);
    let fx = clamp(xs - x0, 0.0, 1.0);
    let i0 = sh_tex_wrap_index(x0, size.x, wrap);
    let i1 = sh_tex_wrap_index(x0 + 1.0, size.x, wrap);
    let ys = sh_tex_reduce(st.y, wrap) * f32(size.y) - 0.5;
    let y0 = floor(ys);
    let fy = clamp(ys - y0, 0.0, 1.0);
    let j0 = sh_tex_wrap_index(y0, size.y, wrap);
    let j1 = sh_tex_wrap_index(y0 + 1.0, size.y, wrap);
    let t00 = textureLoad(tex, vec2<i32>(i0, j0), level);
    let t10 = textureLoad(tex, vec2<i32>(i1, j0), level);
    let t01 = textureLoad(tex, vec2<i32>(i0, j1), level);
    let t11 = textureLoad(tex, vec2<i32>(i1, j1), level);
    let bottom = t00 * (1.0 - fx) + t10 * fx;
    let top = t01 * (1.0 - fx) + t11 * fx;
    return bottom * (1.0 - fy) + top * fy;
}

// Continuous mip level for uv-space filter widths: log2 of the footprint in
// level-0 texels (capped at 2^30), 0 up to one texel, at most the last level.
fn sh_tex_mip_level(tex: texture_2d<f32>, width_s: f32, width_t: f32) -> f32 {
    let size = textureDimensions(tex);
    let fs = abs(width_s) * f32(size.x);
    let ft = abs(width_t) * f32(size.y);
    let footprint = max(max(0.0, fs), ft);
    if !(footprint > 1.0) {
        return 0.0;
    }
    let last = f32(textureNumLevels(tex) - 1u);
    return clamp(log2(min(footprint, 1073741824.0)), 0.0, last);
}

// Trilinear lookup: bilinear in the two levels around the mip level, blended.
fn sh_tex_sample(tex: texture_2d<f32>, st: vec2<f32>, fw: vec2<f32>, wrap: u32) -> vec4<f32> {
    let lambda = sh_tex_mip_level(tex, fw.x, fw.y);
    let l0 = floor(lambda);
    let f = lambda - l0;
    let level = i32(l0);
    let a = sh_tex_bilinear(tex, level, st, wrap);
    if f <= 0.0 || level + 1 >= i32(textureNumLevels(tex)) {
        return a;
    }
    let b = sh_tex_bilinear(tex, level + 1, st, wrap);
    return a * (1.0 - f) + b * f;
}

//@ sample uses texture
// sample(): the linear colour (rgb) of a texture that the host decoded from sRGB.
fn sh_sample(tex: texture_2d<f32>, st: vec2<f32>, fw: vec2<f32>, wrap: u32) -> vec3<f32> {
    return sh_tex_sample(tex, st, fw, wrap).xyz;
}

//@ sample_normal uses texture
// sample_normal(): a texel of a linear (data) texture decoded as 2 rgb - 1.
fn sh_sample_normal(tex: texture_2d<f32>, st: vec2<f32>, fw: vec2<f32>, wrap: u32) -> vec3<f32> {
    return sh_tex_sample(tex, st, fw, wrap).xyz * 2.0 - vec3<f32>(1.0);
}

//@ sample_data uses texture
// sample_data(): the rgb of a linear (data) texture, as stored.
fn sh_sample_data(tex: texture_2d<f32>, st: vec2<f32>, fw: vec2<f32>, wrap: u32) -> vec3<f32> {
    return sh_tex_sample(tex, st, fw, wrap).xyz;
}
