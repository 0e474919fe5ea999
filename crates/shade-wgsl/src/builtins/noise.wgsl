// Ken Perlin's improved gradient noise in 1-4 D and the fractal sums over
// it, ported from shade-eval's kernels/noise.rs operation for operation in
// f32. The lattice cell is found in float (`floor`, then the index modulo
// 256 in float), never by converting a huge coordinate to an integer.

//@ perm
// Perlin's permutation of 0..=255 (the Java reference's table). A private
// variable, not a `const`: indexing a constant array with a run-time index
// makes naga's SPIR-V writer copy the whole array into a local at every
// lookup.
var<private> SH_PERM: array<u32, 256> = array<u32, 256>(
    151u, 160u, 137u, 91u, 90u, 15u, 131u, 13u, 201u, 95u, 96u, 53u, 194u, 233u, 7u, 225u,
    140u, 36u, 103u, 30u, 69u, 142u, 8u, 99u, 37u, 240u, 21u, 10u, 23u, 190u, 6u, 148u,
    247u, 120u, 234u, 75u, 0u, 26u, 197u, 62u, 94u, 252u, 219u, 203u, 117u, 35u, 11u, 32u,
    57u, 177u, 33u, 88u, 237u, 149u, 56u, 87u, 174u, 20u, 125u, 136u, 171u, 168u, 68u, 175u,
    74u, 165u, 71u, 134u, 139u, 48u, 27u, 166u, 77u, 146u, 158u, 231u, 83u, 111u, 229u, 122u,
    60u, 211u, 133u, 230u, 220u, 105u, 92u, 41u, 55u, 46u, 245u, 40u, 244u, 102u, 143u, 54u,
    65u, 25u, 63u, 161u, 1u, 216u, 80u, 73u, 209u, 76u, 132u, 187u, 208u, 89u, 18u, 169u,
    200u, 196u, 135u, 130u, 116u, 188u, 159u, 86u, 164u, 100u, 109u, 198u, 173u, 186u, 3u, 64u,
    52u, 217u, 226u, 250u, 124u, 123u, 5u, 202u, 38u, 147u, 118u, 126u, 255u, 82u, 85u, 212u,
    207u, 206u, 59u, 227u, 47u, 16u, 58u, 17u, 182u, 189u, 28u, 42u, 223u, 183u, 170u, 213u,
    119u, 248u, 152u, 2u, 44u, 154u, 163u, 70u, 221u, 153u, 101u, 155u, 167u, 43u, 172u, 9u,
    129u, 22u, 39u, 253u, 19u, 98u, 108u, 110u, 79u, 113u, 224u, 232u, 178u, 185u, 112u, 104u,
    218u, 246u, 97u, 228u, 251u, 34u, 242u, 193u, 238u, 210u, 144u, 12u, 191u, 179u, 162u, 241u,
    81u, 51u, 145u, 235u, 249u, 14u, 239u, 107u, 49u, 192u, 214u, 31u, 181u, 199u, 106u, 157u,
    184u, 84u, 204u, 176u, 115u, 121u, 50u, 45u, 127u, 4u, 150u, 254u, 138u, 236u, 205u, 93u,
    222u, 114u, 67u, 29u, 24u, 72u, 243u, 141u, 128u, 195u, 78u, 66u, 215u, 61u, 156u, 180u,);

// P[i & 255]: the table repeated, as the reference's P[i] for i < 512.
fn sh_perm(i: u32) -> u32 {
    return SH_PERM[i & 255u];
}

//@ perm_uniform
// The same table in a uniform buffer the host binds, four entries a vector
// (Layout::perm_table, PermTable::Uniform; its bytes:
// shade_wgsl::perm_table_bytes): where invocations run as the SIMD lanes of
// a CPU (llvmpipe), a private array is read one lane at a time and a
// uniform one in a single gather.
@group(0) @binding(3)
var<uniform> sh_perm_table: array<vec4<u32>, 64>;

fn sh_perm(i: u32) -> u32 {
    let j = i & 255u;
    return sh_perm_table[j >> 2u][j & 3u];
}

//@ lattice
// Index (0..=255) of the lattice cell whose corner is xi = floor(x), computed
// in float: exact for every finite xi.
fn sh_cell(xi: f32) -> u32 {
    let q = floor(xi * 0.00390625);
    return u32(clamp(xi - q * 256.0, 0.0, 255.0)) & 255u;
}

// Perlin's quintic 6t^5 - 15t^4 + 10t^3, in the reference's order.
fn sh_fade(t: f32) -> f32 {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

fn sh_lerp(t: f32, a: f32, b: f32) -> f32 {
    return a + t * (b - a);
}

fn sh_signed(negate: bool, v: f32) -> f32 {
    return select(v, -v, negate);
}

//@ noise1d uses perm lattice finite<f>
fn sh_grad1(hash: u32, x: f32) -> f32 {
    let h = hash & 15u;
    let g = f32(1u + (h & 7u));
    return sh_signed((h & 8u) != 0u, g * x);
}

// Signed 1-D noise in [-1, 1], scale 1/4; 0 for non-finite x.
fn sh_noise1d(p: f32) -> f32 {
    if !sh_finite_f(p) {
        return 0.0;
    }
    let fx = floor(p);
    let xi = sh_cell(fx);
    let x = p - fx;
    let n = sh_lerp(sh_fade(x), sh_grad1(sh_perm(xi), x), sh_grad1(sh_perm(xi + 1u), x - 1.0));
    return clamp(n * 0.25, -1.0, 1.0);
}

//@ noise2d uses perm lattice finite<vec2f>
fn sh_grad2(hash: u32, x: f32, y: f32) -> f32 {
    let h = hash & 7u;
    if h < 4u {
        return sh_signed((h & 1u) != 0u, x) + sh_signed((h & 2u) != 0u, y);
    }
    return sh_signed((h & 1u) != 0u, select(y, x, h < 6u));
}

// Signed 2-D noise in [-1, 1] (scale 1); 0 for non-finite p.
fn sh_noise2d(p: vec2<f32>) -> f32 {
    if !all(sh_finite_vec2f(p)) {
        return 0.0;
    }
    let f = floor(p);
    let xi = sh_cell(f.x);
    let yi = sh_cell(f.y);
    let x = p.x - f.x;
    let y = p.y - f.y;
    let u = sh_fade(x);
    let v = sh_fade(y);
    let a = sh_perm(xi) + yi;
    let b = sh_perm(xi + 1u) + yi;
    let n = sh_lerp(
        v,
        sh_lerp(u, sh_grad2(sh_perm(a), x, y), sh_grad2(sh_perm(b), x - 1.0, y)),
        sh_lerp(u, sh_grad2(sh_perm(a + 1u), x, y - 1.0), sh_grad2(sh_perm(b + 1u), x - 1.0, y - 1.0)),
    );
    return clamp(n, -1.0, 1.0);
}

//@ noise3d uses perm lattice finite<vec3f>
// Perlin's 3-D gradient (the reference's `grad`): 12 edge gradients of the
// cube, 4 repeated.
fn sh_grad3(hash: u32, x: f32, y: f32, z: f32) -> f32 {
    let h = hash & 15u;
    let u = select(y, x, h < 8u);
    let v = select(select(z, x, h == 12u || h == 14u), y, h < 4u);
    return sh_signed((h & 1u) != 0u, u) + sh_signed((h & 2u) != 0u, v);
}

// Perlin's improved noise in [-1, 1]; 0 for non-finite p.
fn sh_noise3d(p: vec3<f32>) -> f32 {
    if !all(sh_finite_vec3f(p)) {
        return 0.0;
    }
    let f = floor(p);
    let xi = sh_cell(f.x);
    let yi = sh_cell(f.y);
    let zi = sh_cell(f.z);
    let x = p.x - f.x;
    let y = p.y - f.y;
    let z = p.z - f.z;
    let u = sh_fade(x);
    let v = sh_fade(y);
    let w = sh_fade(z);
    let a = sh_perm(xi) + yi;
    let aa = sh_perm(a) + zi;
    let ab = sh_perm(a + 1u) + zi;
    let b = sh_perm(xi + 1u) + yi;
    let ba = sh_perm(b) + zi;
    let bb = sh_perm(b + 1u) + zi;
    let x1 = x - 1.0;
    let y1 = y - 1.0;
    let z1 = z - 1.0;
    let n = sh_lerp(
        w,
        sh_lerp(
            v,
            sh_lerp(u, sh_grad3(sh_perm(aa), x, y, z), sh_grad3(sh_perm(ba), x1, y, z)),
            sh_lerp(u, sh_grad3(sh_perm(ab), x, y1, z), sh_grad3(sh_perm(bb), x1, y1, z)),
        ),
        sh_lerp(
            v,
            sh_lerp(u, sh_grad3(sh_perm(aa + 1u), x, y, z1), sh_grad3(sh_perm(ba + 1u), x1, y, z1)),
            sh_lerp(u, sh_grad3(sh_perm(ab + 1u), x, y1, z1), sh_grad3(sh_perm(bb + 1u), x1, y1, z1)),
        ),
    );
    return clamp(n, -1.0, 1.0);
}

//@ noise4d uses perm lattice finite<vec4f>
// 4-D gradient: the 32 edge gradients of the 4-cube; h >> 3 picks the zero
// coordinate, the low three bits the signs of the others.
fn sh_grad4(hash: u32, x: f32, y: f32, z: f32, w: f32) -> f32 {
    let h = hash & 31u;
    let k = h >> 3u;
    let a = select(x, y, k == 0u);
    let b = select(z, y, k >= 2u);
    let c = select(w, z, k == 3u);
    return sh_signed((h & 1u) != 0u, a) + sh_signed((h & 2u) != 0u, b) + sh_signed((h & 4u) != 0u, c);
}

// One w-slice of the 4-D cell: corner hash bases for (dx, dy, dz) plus dw.
fn sh_noise4d_slice(
    aaa: u32, aab: u32, aba: u32, abb: u32, baa: u32, bab: u32, bba: u32, bbb: u32,
    dw: u32, x: f32, y: f32, z: f32, w: f32, fx: f32, fy: f32, fz: f32,
) -> f32 {
    let x1 = x - 1.0;
    let y1 = y - 1.0;
    let z1 = z - 1.0;
    return sh_lerp(
        fz,
        sh_lerp(
            fy,
            sh_lerp(fx, sh_grad4(sh_perm(aaa + dw), x, y, z, w), sh_grad4(sh_perm(baa + dw), x1, y, z, w)),
            sh_lerp(fx, sh_grad4(sh_perm(aba + dw), x, y1, z, w), sh_grad4(sh_perm(bba + dw), x1, y1, z, w)),
        ),
        sh_lerp(
            fy,
            sh_lerp(fx, sh_grad4(sh_perm(aab + dw), x, y, z1, w), sh_grad4(sh_perm(bab + dw), x1, y, z1, w)),
            sh_lerp(fx, sh_grad4(sh_perm(abb + dw), x, y1, z1, w), sh_grad4(sh_perm(bbb + dw), x1, y1, z1, w)),
        ),
    );
}

// Signed 4-D noise in [-1, 1] (scale 0.719); 0 for non-finite p.
fn sh_noise4d(p: vec4<f32>) -> f32 {
    if !all(sh_finite_vec4f(p)) {
        return 0.0;
    }
    let f = floor(p);
    let xi = sh_cell(f.x);
    let yi = sh_cell(f.y);
    let zi = sh_cell(f.z);
    let wi = sh_cell(f.w);
    let x = p.x - f.x;
    let y = p.y - f.y;
    let z = p.z - f.z;
    let w = p.w - f.w;
    let fx = sh_fade(x);
    let fy = sh_fade(y);
    let fz = sh_fade(z);
    let fw = sh_fade(w);
    let a = sh_perm(xi) + yi;
    let b = sh_perm(xi + 1u) + yi;
    let aa = sh_perm(a) + zi;
    let ab = sh_perm(a + 1u) + zi;
    let ba = sh_perm(b) + zi;
    let bb = sh_perm(b + 1u) + zi;
    let aaa = sh_perm(aa) + wi;
    let aab = sh_perm(aa + 1u) + wi;
    let aba = sh_perm(ab) + wi;
    let abb = sh_perm(ab + 1u) + wi;
    let baa = sh_perm(ba) + wi;
    let bab = sh_perm(ba + 1u) + wi;
    let bba = sh_perm(bb) + wi;
    let bbb = sh_perm(bb + 1u) + wi;
    let s0 = sh_noise4d_slice(aaa, aab, aba, abb, baa, bab, bba, bbb, 0u, x, y, z, w, fx, fy, fz);
    let s1 = sh_noise4d_slice(aaa, aab, aba, abb, baa, bab, bba, bbb, 1u, x, y, z, w - 1.0, fx, fy, fz);
    return clamp(sh_lerp(fw, s0, s1) * 0.719, -1.0, 1.0);
}

//@ unoise1d uses noise1d
// Unsigned noise 0.5 + 0.5 noise, in [0, 1].
fn sh_unoise1d(p: f32) -> f32 {
    return 0.5 + 0.5 * sh_noise1d(p);
}

//@ unoise2d uses noise2d
fn sh_unoise2d(p: vec2<f32>) -> f32 {
    return 0.5 + 0.5 * sh_noise2d(p);
}

//@ unoise3d uses noise3d
fn sh_unoise3d(p: vec3<f32>) -> f32 {
    return 0.5 + 0.5 * sh_noise3d(p);
}

//@ unoise4d uses noise4d
fn sh_unoise4d(p: vec4<f32>) -> f32 {
    return 0.5 + 0.5 * sh_noise4d(p);
}

//@ vnoise3d uses noise3d
// Three decorrelated noises: noise3 at p plus fixed dyadic offsets.
fn sh_vnoise3d(p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(
        sh_noise3d(vec3<f32>(p.x + 31.416015625, p.y + -47.853515625, p.z + 12.79296875)),
        sh_noise3d(vec3<f32>(p.x + -73.150390625, p.y + 19.3515625, p.z + -55.626953125)),
        sh_noise3d(vec3<f32>(p.x + 88.21875, p.y + -5.93359375, p.z + 61.48046875)),
    );
}

//@ octaves uses finite<f>
// How many octaves a fractal sum takes (fractional): `octaves` clamped to
// 0..=64, reduced by pbrt-v4's rule
// (-1 - log2(footprint) / 2) / log2(lacunarity). A footprint <= 0 clamps
// nothing; +Inf or NaN leaves no octave.
fn sh_octave_count(octaves: i32, lacunarity: f32, footprint: f32) -> f32 {
    let mx = f32(clamp(octaves, 0, 64));
    let bits = bitcast<u32>(footprint);
    let nan = (bits & 0x7f800000u) == 0x7f800000u && (bits & 0x007fffffu) != 0u;
    if nan || bits == 0x7f800000u {
        return 0.0;
    }
    if footprint <= 0.0 {
        return mx;
    }
    let good = sh_finite_f(lacunarity) && lacunarity > 1.0;
    let log_lacunarity = select(1.0, log2(select(2.0, lacunarity, good)), good);
    let n = (-1.0 - log2(footprint) * 0.5) / log_lacunarity;
    return clamp(n, 0.0, mx);
}

// noise.rs's smoothstep, with the edges as f32 values.
fn sh_fade_octave(e0: f32, e1: f32, x: f32) -> f32 {
    let t = clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

//@ fractal3d uses noise3d octaves finite<f>
// The octave loop of fbm (turbulent = false) and turbulence over noise3:
// floor(n) octaves in full, the next faded by smoothstep(0.3, 0.7, fract(n));
// turbulence adds 0.22 gain^i (TURBULENCE_MEAN) for every octave clamped away.
fn sh_fractal3d(p: vec3<f32>, octaves: i32, lacunarity: f32, gain: f32, footprint: f32, turbulent: bool) -> f32 {
    let mx = clamp(octaves, 0, 64);
    let n = sh_octave_count(octaves, lacunarity, footprint);
    let whole = floor(n);
    let full = i32(whole);
    let fade_last = sh_fade_octave(0.3, 0.7, n - whole);
    var sum = 0.0;
    var amplitude = 1.0;
    var frequency = 1.0;
    for (var i = 0; i < mx; i++) {
        let a = abs(amplitude);
        if !(a >= 0x1p-126f && sh_finite_f(a)) {
            break;
        }
        var term: f32;
        if i < full {
            let v = sh_noise3d(p * frequency);
            term = select(v, abs(v), turbulent);
        } else if i == full && fade_last > 0.0 {
            let v = sh_noise3d(p * frequency);
            term = select(fade_last * v, sh_lerp(fade_last, 0.22, abs(v)), turbulent);
        } else if turbulent {
            term = 0.22;
        } else {
            break;
        }
        sum += amplitude * term;
        frequency *= lacunarity;
        amplitude *= gain;
    }
    return clamp(sum, -0x1.fffffep+127f, 0x1.fffffep+127f);
}

//@ fractal4d uses noise4d octaves finite<f>
// The same over noise4 (all four coordinates scaled by the frequency).
fn sh_fractal4d(p: vec4<f32>, octaves: i32, lacunarity: f32, gain: f32, footprint: f32, turbulent: bool) -> f32 {
    let mx = clamp(octaves, 0, 64);
    let n = sh_octave_count(octaves, lacunarity, footprint);
    let whole = floor(n);
    let full = i32(whole);
    let fade_last = sh_fade_octave(0.3, 0.7, n - whole);
    var sum = 0.0;
    var amplitude = 1.0;
    var frequency = 1.0;
    for (var i = 0; i < mx; i++) {
        let a = abs(amplitude);
        if !(a >= 0x1p-126f && sh_finite_f(a)) {
            break;
        }
        var term: f32;
        if i < full {
            let v = sh_noise4d(p * frequency);
            term = select(v, abs(v), turbulent);
        } else if i == full && fade_last > 0.0 {
            let v = sh_noise4d(p * frequency);
            term = select(fade_last * v, sh_lerp(fade_last, 0.22, abs(v)), turbulent);
        } else if turbulent {
            term = 0.22;
        } else {
            break;
        }
        sum += amplitude * term;
        frequency *= lacunarity;
        amplitude *= gain;
    }
    return clamp(sum, -0x1.fffffep+127f, 0x1.fffffep+127f);
}

//@ fbm3d uses fractal3d
fn sh_fbm3d(p: vec3<f32>, octaves: i32, lacunarity: f32, gain: f32, footprint: f32) -> f32 {
    return sh_fractal3d(p, octaves, lacunarity, gain, footprint, false);
}

//@ turbulence3d uses fractal3d
fn sh_turbulence3d(p: vec3<f32>, octaves: i32, lacunarity: f32, gain: f32, footprint: f32) -> f32 {
    return sh_fractal3d(p, octaves, lacunarity, gain, footprint, true);
}

//@ fbm4d uses fractal4d
fn sh_fbm4d(p: vec4<f32>, octaves: i32, lacunarity: f32, gain: f32, footprint: f32) -> f32 {
    return sh_fractal4d(p, octaves, lacunarity, gain, footprint, false);
}

//@ turbulence4d uses fractal4d
fn sh_turbulence4d(p: vec4<f32>, octaves: i32, lacunarity: f32, gain: f32, footprint: f32) -> f32 {
    return sh_fractal4d(p, octaves, lacunarity, gain, footprint, true);
}
