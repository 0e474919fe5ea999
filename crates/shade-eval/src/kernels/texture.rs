//! Image textures: loading (PNG, JPEG, Radiance HDR through the `image`
//! crate), sRGB decoding, a box-filtered mip chain, wrap modes, and
//! bilinear / trilinear lookups.
//!
//! # Conventions
//! * Texels are linear RGBA `f32`. sRGB files are decoded with the exact
//!   piecewise sRGB curve at load time ([`ColorSpace::Srgb`]); alpha is
//!   always linear. HDR files are linear already and never decoded.
//! * `(s, t) = (0, 0)` is the **bottom-left** of the image and `t` points
//!   up (the image file's first row is the top, `t` near 1). Texel `(i, j)`
//!   of a level `w x h` (`j = 0` the bottom row) covers
//!   `[i/w, (i+1)/w] x [j/h, (j+1)/h]`, its centre at `((i + 1/2)/w, (j + 1/2)/h)`.
//! * Wrapping is done in float before any integer conversion
//!   ([`wrap_index`]), so `s = 1e6` on a 1024-texel texture or
//!   `fract(-1e-9)` always gives an index in `[0, n-1]`.
//! * Evaluation never fails: lookups return finite values for any input
//!   (non-finite coordinates count as 0 on the CPU). Errors are reported
//!   only when a texture is built ([`TextureError`]).

// Negated comparisons (`!(x >= y)`) are deliberate: they send NaN down the
// safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::Real;
use super::vec::{V3, V4};
use std::fmt;
use std::path::Path;

/// How the colour channels of an 8- or 16-bit image file are encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// sRGB-encoded colour (albedo, slides): decoded to linear on load.
    Srgb,
    /// Linear data (normal maps, gloss masks): used as stored.
    Linear,
}

/// What lookups outside [0, 1] see.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    /// Period 1: `s` and `s + 1` are the same point.
    #[default]
    Repeat,
    /// Coordinates are clamped to [0, 1] (the edge texels extend outwards).
    Clamp,
    /// Period 2, mirrored: [1, 2] is [0, 1] reflected.
    Mirror,
}

/// Why a texture could not be built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TextureError {
    /// The file does not exist.
    NotFound,
    /// The file exists but could not be read or decoded (the message says why).
    Unreadable(String),
    /// The file's format or pixel layout is not one we read.
    UnsupportedFormat(String),
    /// The image has no texels (width or height 0).
    ZeroSize,
}

impl fmt::Display for TextureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TextureError::NotFound => write!(f, "texture file not found"),
            TextureError::Unreadable(why) => write!(f, "texture file is unreadable: {why}"),
            TextureError::UnsupportedFormat(why) => write!(f, "unsupported texture format: {why}"),
            TextureError::ZeroSize => write!(f, "texture has zero width or height"),
        }
    }
}

impl std::error::Error for TextureError {}

/// The sRGB electro-optical transfer function (IEC 61966-2-1):
/// `c / 12.92` for `c <= 0.04045`, else `((c + 0.055) / 1.055)^2.4`.
/// `c` is clamped to [0, 1] first; range [0, 1]. Maps 0 to 0 and 1 to 1
/// exactly.
pub fn srgb_to_linear<R: Real>(c: R) -> R {
    let c = c.max(R::ZERO).min(R::ONE);
    if c <= R::from_f64(0.04045) {
        c / R::from_f64(12.92)
    } else {
        ((c + R::from_f64(0.055)) / R::from_f64(1.055)).powf(R::from_f64(2.4))
    }
}

/// Inverse of [`srgb_to_linear`]: `12.92 c` for `c <= 0.0031308`, else
/// `1.055 c^(1/2.4) - 0.055`. `c` is clamped to [0, 1]; range [0, 1].
pub fn linear_to_srgb<R: Real>(c: R) -> R {
    let c = c.max(R::ZERO).min(R::ONE);
    if c <= R::from_f64(0.0031308) {
        c * R::from_f64(12.92)
    } else {
        (R::from_f64(1.055) * c.powf(R::ONE / R::from_f64(2.4)) - R::from_f64(0.055)).clamp(R::ZERO, R::ONE)
    }
}

/// Tangent- or object-space normal from a texel of a [`ColorSpace::Linear`]
/// normal map: `2 rgb - 1`, componentwise (range [-1, 1]^3 for texels in
/// [0, 1]). Not normalized: feed it to `shading::tangent_space_normal`
/// or `shading::object_space_normal`, which fall back to the geometric
/// normal when it is the zero vector.
pub fn decode_normal<R: Real>(rgb: V3<R>) -> V3<R> {
    rgb * R::TWO - V3::splat(R::ONE)
}

/// Index of texel `i` (an integer-valued float; it is floored first) in a
/// row of `n` texels under `wrap`, always in `[0, n - 1]`.
///
/// * `Repeat`: `i - n floor(i / n)`; `Mirror`: the same with period `2n`,
///   then `m >= n` maps to `2n - 1 - m`; `Clamp`: `i` itself.
/// * The reduction is done in float, an off-by-one of the rounded quotient
///   is corrected, and the result is clamped to `[0, n - 1]` before the
///   conversion, so huge, negative or NaN `i` (NaN gives 0) never index out
///   of bounds. `n = 0` gives 0.
pub fn wrap_index<R: Real>(i: R, n: usize, wrap: Wrap) -> usize {
    if n == 0 {
        return 0;
    }
    let nf = R::from_f64(n as f64);
    let i = i.floor();
    let reduce = |x: R, p: R| {
        let mut m = x - p * (x / p).floor();
        if m < R::ZERO {
            m += p;
        }
        if m >= p {
            m -= p;
        }
        m
    };
    let m = match wrap {
        Wrap::Repeat => reduce(i, nf),
        Wrap::Clamp => i,
        Wrap::Mirror => {
            let p = nf * R::TWO;
            let m = reduce(i, p);
            if m >= nf { p - R::ONE - m } else { m }
        }
    };
    let m = m.max(R::ZERO).min(nf - R::ONE);
    (m.to_f64() as usize).min(n - 1)
}

/// Continuous coordinate reduced for `wrap`: [0, 1) for Repeat, [0, 2) for
/// Mirror, [0, 1] for Clamp; non-finite gives 0.
fn reduce_coord<R: Real>(s: R, wrap: Wrap) -> R {
    let s = if s.is_finite() { s } else { R::ZERO };
    match wrap {
        Wrap::Repeat => s.fract(),
        Wrap::Clamp => s.clamp(R::ZERO, R::ONE),
        Wrap::Mirror => (s - R::TWO * (s * R::HALF).floor()).clamp(R::ZERO, R::TWO),
    }
}

/// One level of the mip chain.
#[derive(Clone, Debug, PartialEq)]
pub struct MipLevel {
    /// Width in texels (>= 1).
    pub width: usize,
    /// Height in texels (>= 1).
    pub height: usize,
    /// `width * height` linear RGBA texels, row `j = 0` the bottom (`t = 0`)
    /// row, each row left to right.
    pub texels: Vec<[f32; 4]>,
}

impl MipLevel {
    /// Texel `(i, j)` (`j = 0` bottom), indices already in range.
    #[inline]
    pub fn texel(&self, i: usize, j: usize) -> [f32; 4] {
        self.texels[j * self.width + i]
    }
}

/// A texture: linear RGBA f32 texels and their mip chain.
///
/// Level 0 is the image; each next level has size
/// `max(1, floor(w / 2)) x max(1, floor(h / 2))`, down to 1 x 1, and each of
/// its texels is the area-weighted box average of the texels of the level
/// above that its footprint covers. For even sizes this is the plain 2 x 2
/// box filter; for odd sizes the footprint is 2.5 or 3 texels wide, so the
/// mean of every level equals the image's mean (up to f32 rounding).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    levels: Vec<MipLevel>,
}

impl Texture {
    /// A texture from `width * height * 4` interleaved linear RGBA floats,
    /// rows top to bottom (as in image files; the first row is `t` near 1).
    /// Non-finite values are replaced by 0.
    ///
    /// Errors: `ZeroSize` for a 0 width or height; `Unreadable` when the
    /// data length is not `width * height * 4`.
    pub fn from_rgba_f32(width: usize, height: usize, data: &[f32]) -> Result<Texture, TextureError> {
        if width == 0 || height == 0 {
            return Err(TextureError::ZeroSize);
        }
        let want = width.checked_mul(height).and_then(|n| n.checked_mul(4));
        if want != Some(data.len()) {
            return Err(TextureError::Unreadable(format!(
                "expected {width} x {height} x 4 floats, got {}",
                data.len()
            )));
        }
        let mut texels = vec![[0.0f32; 4]; width * height];
        for (k, px) in data.chunks_exact(4).enumerate() {
            let (i, j_top) = (k % width, k / width);
            let j = height - 1 - j_top;
            let mut t = [0.0f32; 4];
            for c in 0..4 {
                t[c] = if px[c].is_finite() { px[c] } else { 0.0 };
            }
            texels[j * width + i] = t;
        }
        Ok(Texture::from_level(MipLevel { width, height, texels }))
    }

    /// Reads an image file through the `image` crate: PNG, JPEG or Radiance
    /// HDR (by content, falling back to the extension); gray, gray-alpha,
    /// RGB or RGBA; 8-bit, 16-bit or float.
    ///
    /// 8- and 16-bit colour channels are divided by 255 or 65535 and, for
    /// [`ColorSpace::Srgb`], decoded with [`srgb_to_linear`] (in f64, then
    /// rounded to f32). Float (HDR) images are linear whatever
    /// `color_space` says. Gray is replicated to RGB; a missing alpha is 1.
    ///
    /// Errors: `NotFound` when the file does not exist, `UnsupportedFormat`
    /// when the format or pixel layout is not supported, `Unreadable` for
    /// other I/O or decoding failures, `ZeroSize` for an empty image.
    pub fn load(path: impl AsRef<Path>, color_space: ColorSpace) -> Result<Texture, TextureError> {
        use image::{DynamicImage, ImageError, ImageReader};
        let path = path.as_ref();
        let io_error = |e: std::io::Error| {
            if e.kind() == std::io::ErrorKind::NotFound {
                TextureError::NotFound
            } else {
                TextureError::Unreadable(format!("{}: {e}", path.display()))
            }
        };
        let reader = ImageReader::open(path).map_err(io_error)?;
        let reader = reader.with_guessed_format().map_err(io_error)?;
        let img = reader.decode().map_err(|e| match e {
            ImageError::Unsupported(u) => TextureError::UnsupportedFormat(format!("{}: {u}", path.display())),
            ImageError::IoError(e) => io_error(e),
            other => TextureError::Unreadable(format!("{}: {other}", path.display())),
        })?;
        let (width, height) = (img.width() as usize, img.height() as usize);
        if width == 0 || height == 0 {
            return Err(TextureError::ZeroSize);
        }
        let srgb = color_space == ColorSpace::Srgb;
        let u8f = |x: u8| f64::from(x) / 255.0;
        let u16f = |x: u16| f64::from(x) / 65535.0;
        let f32f = |x: f32| f64::from(x);
        let texels = match &img {
            DynamicImage::ImageLuma8(b) => expand(b.as_raw(), 1, u8f, srgb),
            DynamicImage::ImageLumaA8(b) => expand(b.as_raw(), 2, u8f, srgb),
            DynamicImage::ImageRgb8(b) => expand(b.as_raw(), 3, u8f, srgb),
            DynamicImage::ImageRgba8(b) => expand(b.as_raw(), 4, u8f, srgb),
            DynamicImage::ImageLuma16(b) => expand(b.as_raw(), 1, u16f, srgb),
            DynamicImage::ImageLumaA16(b) => expand(b.as_raw(), 2, u16f, srgb),
            DynamicImage::ImageRgb16(b) => expand(b.as_raw(), 3, u16f, srgb),
            DynamicImage::ImageRgba16(b) => expand(b.as_raw(), 4, u16f, srgb),
            DynamicImage::ImageRgb32F(b) => expand(b.as_raw(), 3, f32f, false),
            DynamicImage::ImageRgba32F(b) => expand(b.as_raw(), 4, f32f, false),
            other => {
                return Err(TextureError::UnsupportedFormat(format!(
                    "{}: pixel layout {:?}",
                    path.display(),
                    other.color()
                )));
            }
        };
        Texture::from_rgba_f32(width, height, &texels)
    }

    fn from_level(level0: MipLevel) -> Texture {
        let mut levels = vec![level0];
        loop {
            let last = levels.last().expect("level 0 exists");
            if last.width == 1 && last.height == 1 {
                break;
            }
            let next = downsample(last);
            levels.push(next);
        }
        Texture { levels }
    }

    /// Width of level 0.
    pub fn width(&self) -> usize {
        self.levels[0].width
    }

    /// Height of level 0.
    pub fn height(&self) -> usize {
        self.levels[0].height
    }

    /// Number of mip levels (`floor(log2(max(w, h))) + 1`).
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Mip level `level`, clamped to the last one.
    pub fn level(&self, level: usize) -> &MipLevel {
        &self.levels[level.min(self.levels.len() - 1)]
    }

    /// Bilinear lookup in mip level `level` (clamped to the last level).
    ///
    /// The coordinate is reduced for `wrap` in float first (Repeat:
    /// `fract(s)`; Mirror: `s mod 2`; Clamp: `clamp(s, 0, 1)`), then
    /// `x = s w - 1/2`, texels `floor(x)` and `floor(x) + 1` through
    /// [`wrap_index`], weight `x - floor(x)`; the same for `t`. Texel
    /// centres are returned exactly (up to the rounding of `s w`). The result
    /// is a convex combination of 4 texels, so it stays in their range.
    pub fn sample_bilinear<R: Real>(&self, level: usize, s: R, t: R, wrap: Wrap) -> V4<R> {
        let lvl = self.level(level);
        let axis = |c: R, n: usize| {
            let x = reduce_coord(c, wrap) * R::from_f64(n as f64) - R::HALF;
            let x0 = x.floor();
            let f = (x - x0).clamp(R::ZERO, R::ONE);
            (wrap_index(x0, n, wrap), wrap_index(x0 + R::ONE, n, wrap), f)
        };
        let (i0, i1, fx) = axis(s, lvl.width);
        let (j0, j1, fy) = axis(t, lvl.height);
        let get = |i: usize, j: usize| {
            let p = lvl.texel(i, j);
            V4::new(
                R::from_f64(f64::from(p[0])),
                R::from_f64(f64::from(p[1])),
                R::from_f64(f64::from(p[2])),
                R::from_f64(f64::from(p[3])),
            )
        };
        let lerp = |a: V4<R>, b: V4<R>, f: R| a * (R::ONE - f) + b * f;
        let bottom = lerp(get(i0, j0), get(i1, j0), fx);
        let top = lerp(get(i0, j1), get(i1, j1), fx);
        lerp(bottom, top, fy)
    }

    /// Mip level (continuous) for uv-space filter widths: `log2(max(|width_s| w0,
    /// |width_t| h0))` (the footprint in level-0 texels), 0 for footprints of at
    /// most one texel (widths 0 and NaN included), clamped to
    /// `[0, level_count - 1]`. The footprint is capped at 2^30 before the log.
    pub fn mip_level<R: Real>(&self, width_s: R, width_t: R) -> R {
        let fs = width_s.abs() * R::from_f64(self.width() as f64);
        let ft = width_t.abs() * R::from_f64(self.height() as f64);
        let footprint = R::ZERO.max(fs).max(ft);
        if !(footprint > R::ONE) {
            return R::ZERO;
        }
        let footprint = footprint.min(R::from_f64(1073741824.0));
        let last = R::from_f64((self.levels.len() - 1) as f64);
        footprint.log2().clamp(R::ZERO, last)
    }

    /// Trilinear lookup: [`Texture::mip_level`] for the uv-space filter widths,
    /// then a linear blend of the bilinear lookups in the two nearest levels
    /// (a single level when the level is an integer or the last one).
    pub fn sample<R: Real>(&self, s: R, t: R, width_s: R, width_t: R, wrap: Wrap) -> V4<R> {
        let lambda = self.mip_level(width_s, width_t);
        let l0 = lambda.floor();
        let f = lambda - l0;
        let l0i = l0.to_f64() as usize;
        let a = self.sample_bilinear(l0i, s, t, wrap);
        if f <= R::ZERO || l0i + 1 >= self.levels.len() {
            return a;
        }
        let b = self.sample_bilinear(l0i + 1, s, t, wrap);
        a * (R::ONE - f) + b * f
    }
}

/// Interleaved samples with `channels` channels to RGBA f32, colour
/// channels through `to_unit` and (when `srgb`) [`srgb_to_linear`].
fn expand<T: Copy>(raw: &[T], channels: usize, to_unit: impl Fn(T) -> f64, srgb: bool) -> Vec<f32> {
    let colour = |x: T| {
        let c = to_unit(x);
        (if srgb { srgb_to_linear(c) } else { c }) as f32
    };
    let mut out = Vec::with_capacity(raw.len() / channels * 4);
    for px in raw.chunks_exact(channels) {
        let (rgb, a) = match channels {
            1 => ([colour(px[0]); 3], 1.0),
            2 => ([colour(px[0]); 3], to_unit(px[1]) as f32),
            3 => ([colour(px[0]), colour(px[1]), colour(px[2])], 1.0),
            _ => ([colour(px[0]), colour(px[1]), colour(px[2])], to_unit(px[3]) as f32),
        };
        out.extend_from_slice(&[rgb[0], rgb[1], rgb[2], a]);
    }
    out
}

/// Area weights of the input texels under each output texel of a 1-D
/// reduction from `n` to `m` texels: output `i` covers input
/// `[i n/m, (i+1) n/m]`. Each list is `(input index, weight)`, summing to 1.
fn box_weights(n: usize, m: usize) -> Vec<Vec<(usize, f64)>> {
    let r = n as f64 / m as f64;
    (0..m)
        .map(|i| {
            let (a, b) = (i as f64 * r, (i + 1) as f64 * r);
            let (lo, hi) = (a.floor() as usize, (b.ceil() as usize).min(n));
            (lo..hi)
                .filter_map(|j| {
                    let overlap = b.min(j as f64 + 1.0) - a.max(j as f64);
                    (overlap > 0.0).then_some((j, overlap / r))
                })
                .collect()
        })
        .collect()
}

/// The next mip level: `max(1, floor(w/2)) x max(1, floor(h/2))`,
/// separable area-weighted box filter (f64 accumulation).
fn downsample(src: &MipLevel) -> MipLevel {
    let (w, h) = (src.width, src.height);
    let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
    let wx = box_weights(w, nw);
    let wy = box_weights(h, nh);
    // Horizontal pass: nw x h.
    let mut tmp = vec![[0.0f64; 4]; nw * h];
    for j in 0..h {
        for (i, ws) in wx.iter().enumerate() {
            let mut acc = [0.0f64; 4];
            for &(k, wt) in ws {
                let p = src.texel(k, j);
                for c in 0..4 {
                    acc[c] += wt * f64::from(p[c]);
                }
            }
            tmp[j * nw + i] = acc;
        }
    }
    let mut texels = vec![[0.0f32; 4]; nw * nh];
    for (j, ws) in wy.iter().enumerate() {
        for i in 0..nw {
            let mut acc = [0.0f64; 4];
            for &(k, wt) in ws {
                let p = tmp[k * nw + i];
                for c in 0..4 {
                    acc[c] += wt * p[c];
                }
            }
            texels[j * nw + i] = acc.map(|x| x as f32);
        }
    }
    MipLevel { width: nw, height: nh, texels }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gray(w: usize, h: usize, f: impl Fn(usize, usize) -> f32) -> Texture {
        // f(i, j) with j = 0 the bottom row; data is written top row first.
        let mut data = Vec::new();
        for jt in 0..h {
            let j = h - 1 - jt;
            for i in 0..w {
                let v = f(i, j);
                data.extend_from_slice(&[v, v, v, 1.0]);
            }
        }
        Texture::from_rgba_f32(w, h, &data).unwrap()
    }

    #[test]
    fn mip_chain_sizes_and_means() {
        let sizes =
            |t: &Texture| (0..t.level_count()).map(|l| (t.level(l).width, t.level(l).height)).collect::<Vec<_>>();
        let t = gray(256, 256, |_, _| 0.5);
        assert_eq!(t.level_count(), 9);
        assert_eq!(sizes(&t).last(), Some(&(1, 1)));
        let t = gray(5, 3, |i, j| (i * 3 + j) as f32);
        assert_eq!(sizes(&t), vec![(5, 3), (2, 1), (1, 1)]);
        let t2 = gray(7, 1, |i, _| i as f32);
        assert_eq!(sizes(&t2), vec![(7, 1), (3, 1), (1, 1)]);
        let t3 = gray(1, 1, |_, _| 2.0);
        assert_eq!(sizes(&t3), vec![(1, 1)]);
        let t4 = gray(1024, 3, |_, _| 0.0);
        assert_eq!(t4.level_count(), 11);
        assert_eq!(t4.level(1).height, 1);
        // Every level keeps the mean (area weights tile the input exactly).
        for tex in [&t, &t2, &gray(6, 6, |i, j| (i * i + j) as f32), &gray(13, 5, |i, j| ((i * 7 + j * 3) % 5) as f32)]
        {
            let mean = |l: &MipLevel| l.texels.iter().map(|p| p[0] as f64).sum::<f64>() / l.texels.len() as f64;
            let m0 = mean(tex.level(0));
            for l in 0..tex.level_count() {
                assert!((mean(tex.level(l)) - m0).abs() < 1e-5, "level {l}");
            }
        }
        // Even sizes: the plain 2x2 box.
        let t = gray(4, 2, |i, j| (i + 4 * j) as f32);
        let l1 = t.level(1);
        assert_eq!((l1.width, l1.height), (2, 1));
        assert_eq!(l1.texel(0, 0)[0], (0.0 + 1.0 + 4.0 + 5.0) / 4.0);
        assert_eq!(l1.texel(1, 0)[0], (2.0 + 3.0 + 6.0 + 7.0) / 4.0);
        // Odd: 3 -> 1 averages three texels equally.
        let t = gray(3, 1, |i, _| [1.0, 2.0, 6.0][i]);
        assert_eq!(t.level(1).texel(0, 0)[0], 3.0);
    }

    /// 3 x 2 texture, texel (i, j) = 10 j + i (j = 0 bottom).
    fn three_by_two() -> Texture {
        gray(3, 2, |i, j| (10 * j + i) as f32)
    }

    fn wrap_cases<R: Real>() {
        let t = three_by_two();
        let at = |s: f64, u: f64, w: Wrap| t.sample_bilinear(0, R::from_f64(s), R::from_f64(u), w).x.to_f64();
        let c = |i: f64, j: f64| ((i + 0.5) / 3.0, (j + 0.5) / 2.0);
        let tol = 1e-5;
        for j in 0..2 {
            for i in 0..3 {
                let (s, u) = c(i as f64, j as f64);
                let want = (10 * j + i) as f64;
                for w in [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror] {
                    assert!((at(s, u, w) - want).abs() < tol, "{w:?} ({i},{j})");
                }
                for k in [-2.0, -1.0, 1.0, 3.0] {
                    assert!((at(s + k, u + k, Wrap::Repeat) - want).abs() < tol);
                }
                // Mirror: [1, 2] is [0, 1] reflected; period 2.
                let want_m = (10 * (1 - j) + (2 - i)) as f64;
                assert!((at(1.0 + s, 1.0 + u, Wrap::Mirror) - want_m).abs() < tol);
                assert!((at(2.0 - s, 2.0 - u, Wrap::Mirror) - want).abs() < tol);
                assert!((at(s + 2.0, u - 4.0, Wrap::Mirror) - want).abs() < tol);
                assert!((at(-s, u, Wrap::Mirror) - want).abs() < tol);
            }
        }
        // Across the seam at s = 1 (x = 2.5): Repeat blends texels 2 and 0.
        let (_, u0) = c(0.0, 0.0);
        assert!((at(1.0, u0, Wrap::Repeat) - 1.0).abs() < tol);
        assert!((at(0.0, u0, Wrap::Repeat) - 1.0).abs() < tol);
        assert!((at(1.0, u0, Wrap::Clamp) - 2.0).abs() < tol);
        assert!((at(1.0, u0, Wrap::Mirror) - 2.0).abs() < tol);
        assert!((at(0.0, u0, Wrap::Mirror) - 0.0).abs() < tol);
        // Clamp far outside.
        assert!((at(-7.0, -7.0, Wrap::Clamp) - 0.0).abs() < tol);
        assert!((at(7.0, 7.0, Wrap::Clamp) - 12.0).abs() < tol);
        // Top-left of the image file is (s, t) = (0, 1): texel (0, 1) = 10.
        assert!((at(0.01, 0.99, Wrap::Clamp) - 10.0).abs() < tol);
    }

    #[test]
    fn wrap_modes_on_3x2() {
        wrap_cases::<f32>();
        wrap_cases::<f64>();
        assert_eq!(wrap_index(-1.0f32, 3, Wrap::Repeat), 2);
        assert_eq!(wrap_index(3.0f32, 3, Wrap::Repeat), 0);
        assert_eq!(wrap_index(-1.0f64, 3, Wrap::Mirror), 0);
        assert_eq!(wrap_index(3.0f64, 3, Wrap::Mirror), 2);
        assert_eq!(wrap_index(5.0f64, 3, Wrap::Mirror), 0);
        assert_eq!(wrap_index(6.0f64, 3, Wrap::Mirror), 0);
        assert_eq!(wrap_index(-4.0f64, 3, Wrap::Clamp), 0);
        assert_eq!(wrap_index(9.0f64, 3, Wrap::Clamp), 2);
        assert_eq!(wrap_index(f32::NAN, 3, Wrap::Repeat), 0);
        assert_eq!(wrap_index(f32::INFINITY, 3, Wrap::Mirror), 0);
        assert_eq!(wrap_index(1.0f32, 0, Wrap::Repeat), 0);
    }

    fn extreme_cases<R: Real>(t: &Texture) {
        let n = t.width();
        let v = |x: f64| R::from_f64(x);
        let (lo, hi) = (0.0, (n * n) as f64);
        // Case 6: fract(-1e-9) and -1e-9 itself; case 7: 1e6.
        let coords = [
            R::from_f64(-1e-9).fract(),
            v(-1e-9),
            v(1e6),
            v(-1e6),
            v(1e6 + 0.3),
            v(3e38),
            v(-3e38),
            v(f64::NAN),
            v(f64::INFINITY),
        ];
        for &s in &coords {
            for &u in &coords {
                for w in [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror] {
                    for &width in &[0.0, 1e-3, 0.1, 1e6] {
                        let c = t.sample(s, u, v(width), v(width), w);
                        assert!(c.is_finite());
                        assert!(c.x.to_f64() >= lo - 1e-3 && c.x.to_f64() <= hi, "{s} {u} {w:?}: {c:?}");
                    }
                }
            }
            for w in [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror] {
                let x = s * v(n as f64);
                assert!(wrap_index(x, n, w) < n);
                assert!(wrap_index(x - R::ONE, n, w) < n);
                assert!(wrap_index(x + R::ONE, n, w) < n);
            }
        }
    }

    #[test]
    fn extreme_cases_6_and_7() {
        // 1024 x 1024, texel (i, j) = i + 1024 j (exact in f32).
        let t = gray(1024, 1024, |i, j| (i + 1024 * j) as f32);
        extreme_cases::<f32>(&t);
        extreme_cases::<f64>(&t);
        // Case 7 exactly: s = 1e6 is an integer, so x = -1/2: halfway between
        // texel 1023 and texel 0 (Repeat).
        let c = t.sample_bilinear(0, 1e6f32, 0.5 / 1024.0, Wrap::Repeat);
        assert_eq!(c.x, 511.5);
        // f32 vs f64 on the same inputs: the fraction of s w is exact after
        // the reduction for these inputs; the blend of texel values up to
        // 2^20 rounds at 2^20 * 2^-24 * 3 = 0.19; bound 0.25 (absolute, in
        // texel-value units of a ramp up to 1e6).
        let mut worst = 0.0f64;
        for k in 0..200 {
            let s = (1e6 + k as f64 * 0.37) as f32;
            let u = (-1e6 + k as f64 * 0.11) as f32;
            let a = t.sample_bilinear(0, s, u, Wrap::Repeat).x as f64;
            let b = t.sample_bilinear(0, s as f64, u as f64, Wrap::Repeat).x;
            worst = worst.max((a - b).abs());
        }
        eprintln!("texture 1e6 f32 vs f64 worst: {worst:e}");
        assert!(worst <= 0.25, "worst {worst}");
        // fract(-1e-9) is just below 1 in f32, i.e. the right edge: it wraps
        // to blend texel 1023 with texel 0 in Repeat, index in range.
        let s = (-1e-9f32).fract();
        assert!(s < 1.0);
        let c = t.sample_bilinear(0, s, 0.5 / 1024.0, Wrap::Repeat);
        assert!(c.x >= 0.0 && c.x <= 1023.0);
    }

    #[test]
    fn trilinear_level_selection() {
        let t = gray(8, 8, |i, j| ((i + j) % 2) as f32);
        assert_eq!(t.level_count(), 4);
        assert_eq!(t.mip_level(0.0f64, 0.0), 0.0);
        assert_eq!(t.mip_level(f64::NAN, f64::NAN), 0.0);
        assert_eq!(t.mip_level(1.0 / 8.0, 0.0f64), 0.0);
        assert_eq!(t.mip_level(2.0 / 8.0, 0.0f64), 1.0);
        assert_eq!(t.mip_level(0.0f64, -4.0 / 8.0), 2.0);
        assert_eq!(t.mip_level(1e30f64, 0.0), 3.0);
        assert_eq!(t.mip_level(f32::INFINITY, 0.0), 3.0);
        assert!((t.mip_level(3.0 / 8.0, 0.0f64) - 3f64.log2()).abs() < 1e-12);
        // Width 0: the unfiltered checker at a texel centre.
        let c = t.sample(1.5 / 8.0, 0.5 / 8.0, 0.0f64, 0.0, Wrap::Repeat);
        assert_eq!(c.x, 1.0);
        // Level 1 of a texel checker is uniform 0.5; so is everything beyond.
        for &w in &[2.0 / 8.0, 0.3, 1.0, 1e9] {
            let c = t.sample(0.3f32, 0.7, w, w, Wrap::Repeat);
            assert!((c.x - 0.5).abs() < 1e-6, "w={w}: {c:?}");
        }
        // Halfway between level 0 and 1 at a texel centre: (1 + 0.5) / 2.
        let w = 2f64.sqrt() / 8.0;
        let c = t.sample(1.5 / 8.0, 0.5 / 8.0, w, 0.0, Wrap::Repeat);
        assert!((c.x - 0.75).abs() < 1e-9, "{c:?}");
    }

    #[test]
    fn srgb_curve_and_decode_normal() {
        assert_eq!(srgb_to_linear(0.0f64), 0.0);
        assert_eq!(srgb_to_linear(1.0f64), 1.0);
        assert!((srgb_to_linear(128.0f64 / 255.0) - 0.215_860_500_113_899_26).abs() < 1e-12);
        assert!((srgb_to_linear(128.0f32 / 255.0) - 0.215_860_5).abs() < 1e-6);
        assert!((srgb_to_linear(0.04045f64) - 0.04045 / 12.92).abs() < 1e-15);
        for k in 0..=255 {
            let c = k as f64 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-9);
        }
        assert_eq!(decode_normal(V3::new(0.5f32, 0.5, 1.0)), V3::new(0.0, 0.0, 1.0));
        assert_eq!(decode_normal(V3::new(0.0f64, 1.0, 0.5)), V3::new(-1.0, 1.0, 0.0));
    }

    fn temp_path(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("shade-eval-texture-tests-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn load_files() {
        use image::{ImageBuffer, Rgb, Rgba};
        // 8-bit sRGB PNG: 0, 128, 255 in the top row, alpha 128 in the bottom.
        let p8 = temp_path("srgb8.png");
        let img: ImageBuffer<Rgba<u8>, Vec<u8>> = ImageBuffer::from_fn(3, 2, |x, y| {
            let v = [0u8, 128, 255][x as usize];
            Rgba([v, v, v, if y == 0 { 255 } else { 128 }])
        });
        img.save(&p8).unwrap();
        let t = Texture::load(&p8, ColorSpace::Srgb).unwrap();
        assert_eq!((t.width(), t.height()), (3, 2));
        let top = |i| t.level(0).texel(i, 1);
        assert_eq!(top(0)[0], 0.0);
        assert!((top(1)[0] as f64 - 0.215_860_500_113_899_26).abs() < 1e-7);
        assert_eq!(top(2)[0], 1.0);
        assert_eq!(top(2)[3], 1.0);
        assert!((t.level(0).texel(0, 0)[3] - 128.0 / 255.0).abs() < 1e-7); // alpha stays linear
        let t = Texture::load(&p8, ColorSpace::Linear).unwrap();
        assert!((t.level(0).texel(1, 1)[0] - 128.0 / 255.0).abs() < 1e-7);

        // 16-bit gray PNG.
        let p16 = temp_path("gray16.png");
        let img: ImageBuffer<image::Luma<u16>, Vec<u16>> =
            ImageBuffer::from_fn(2, 1, |x, _| image::Luma([[0u16, 65535][x as usize]]));
        img.save(&p16).unwrap();
        let t = Texture::load(&p16, ColorSpace::Srgb).unwrap();
        assert_eq!(t.level(0).texel(1, 0), [1.0, 1.0, 1.0, 1.0]);
        assert_eq!(t.level(0).texel(0, 0), [0.0, 0.0, 0.0, 1.0]);

        // HDR stays linear even when asked for sRGB.
        let phdr = temp_path("lin.hdr");
        let img: ImageBuffer<Rgb<f32>, Vec<f32>> =
            ImageBuffer::from_fn(2, 2, |x, y| Rgb([0.5, 4.0 * (x + 1) as f32, y as f32]));
        image::DynamicImage::ImageRgb32F(img).save(&phdr).unwrap();
        let t = Texture::load(&phdr, ColorSpace::Srgb).unwrap();
        let p = t.level(0).texel(1, 1); // top-right: x = 1, y = 0
        assert!((p[0] - 0.5).abs() < 1e-2 && (p[1] - 8.0).abs() < 1e-1 && p[2] == 0.0, "{p:?}");

        // JPEG decodes (lossy; check the size and a plausible value).
        let pj = temp_path("flat.jpg");
        let img: ImageBuffer<Rgb<u8>, Vec<u8>> = ImageBuffer::from_fn(8, 8, |_, _| Rgb([200, 200, 200]));
        img.save(&pj).unwrap();
        let t = Texture::load(&pj, ColorSpace::Linear).unwrap();
        assert_eq!((t.width(), t.height()), (8, 8));
        assert!((t.level(0).texel(3, 3)[0] - 200.0 / 255.0).abs() < 0.02);

        // Errors.
        assert_eq!(Texture::load(temp_path("missing.png"), ColorSpace::Srgb), Err(TextureError::NotFound));
        let bad = temp_path("garbage.png");
        std::fs::write(&bad, b"this is not a png").unwrap();
        assert!(matches!(Texture::load(&bad, ColorSpace::Srgb), Err(TextureError::Unreadable(_))));
        let unknown = temp_path("garbage.xyz");
        std::fs::write(&unknown, b"neither is this").unwrap();
        assert!(matches!(Texture::load(&unknown, ColorSpace::Srgb), Err(TextureError::UnsupportedFormat(_))));
        assert_eq!(Texture::from_rgba_f32(0, 4, &[]), Err(TextureError::ZeroSize));
        assert!(matches!(Texture::from_rgba_f32(2, 2, &[0.0; 15]), Err(TextureError::Unreadable(_))));
        // Non-finite texels are zeroed.
        let t = Texture::from_rgba_f32(1, 1, &[f32::NAN, f32::INFINITY, 1.0, 1.0]).unwrap();
        assert_eq!(t.level(0).texel(0, 0), [0.0, 0.0, 1.0, 1.0]);
        for e in [
            TextureError::NotFound,
            TextureError::Unreadable("x".into()),
            TextureError::UnsupportedFormat("y".into()),
            TextureError::ZeroSize,
        ] {
            assert!(!e.to_string().is_empty());
        }
        let _ = std::fs::remove_dir_all(p8.parent().unwrap());
    }
}
