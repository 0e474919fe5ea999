//! Shared by `benches/interp.rs` and `tests/native_agrees.rs`: the example
//! surfaces with their scene (textures, projectors, lights), the grid of
//! shading points, and hand-written Rust ("native") versions of three
//! examples that call the same kernels with the same parameters, footprints
//! and lights as the interpreter does, so that they compute the same values.
//!
//! The native shaders follow the expanded trees (`shadec tree --expanded`):
//! same operand order, the same overflow-safe `length`, `normalize` and
//! range-reduced `sin` as the interpreter, so the values agree to rounding
//! (in practice bit for bit; the check allows a small tolerance). What they
//! skip is what a compiled shader would skip: the interpreter's saturation
//! of every intermediate (a no-op on finite values) and its per-node loops.

// `!(x > y)` is deliberate: it is true for NaN, as in the interpreter.
#![allow(dead_code, clippy::neg_cmp_op_on_partial_ord)]

use std::path::{Path, PathBuf};

use shade_eval::kernels::mapping::projector_matrix;
use shade_eval::kernels::texture::{self, Texture, Wrap};
use shade_eval::kernels::vec::{V2, V3};
use shade_eval::kernels::{Real, noise, pattern, shading};
use shade_eval::textures::{TextureCache, default_paths};
use shade_eval::{Batch, Env, Light, ShadingPoint, Surface};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// One surface of an example file.
pub struct Example {
    /// File stem (`marble` for `marble.shade`).
    pub file: String,
    pub surface: Surface,
}

impl Example {
    pub fn name(&self) -> &str {
        &self.surface.tree().name
    }
}

/// Every surface of every `examples/shaders/*.shade`, sorted by file.
pub fn examples() -> Vec<Example> {
    let dir = root().join("examples/shaders");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("examples/shaders")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "shade"))
        .collect();
    files.sort();
    let mut out = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(&path).expect("example is readable");
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let checked = shade_check::check_source(&name, &path, text, &mut shade_check::FsLoader);
        assert!(!checked.has_errors(), "{}", shade_diag::render(&checked.diagnostics, &checked.sources, false));
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        for tree in &checked.program.surfaces {
            out.push(Example { file: stem.clone(), surface: Surface::new(tree).expect("verifies") });
        }
    }
    out
}

/// The surface named `name` (panics if there is none).
pub fn example<'a>(examples: &'a [Example], name: &str) -> &'a Example {
    examples.iter().find(|e| e.name() == name).unwrap_or_else(|| panic!("no example surface `{name}`"))
}

/// Two point lights: a key light above right and a dimmer fill on the left.
pub fn lights<R: Real>() -> Vec<Light<R>> {
    let r = R::from_f64;
    vec![
        Light { position: V3::new(r(3.0), r(4.0), r(5.0)), color: V3::splat(r(30.0)) },
        Light { position: V3::new(r(-4.0), r(1.0), r(3.0)), color: V3::new(r(6.0), r(7.0), r(9.0)) },
    ]
}

/// The scene of `surface`: parameter defaults, textures from their default
/// paths, every projector at (0, 0, 4) looking at the origin, the two
/// [`lights`] and an ambient of 0.05 (as tests/eval.rs, plus a fill light).
pub fn env<R: Real>(surface: &Surface, cache: &mut TextureCache) -> Env<R> {
    let tree = surface.tree();
    let mut env: Env<R> = Env::defaults(tree);
    env.textures = cache.load_for(tree, &default_paths(tree)).unwrap_or_else(|e| {
        panic!("{}: textures: {}", tree.name, e.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", "))
    });
    let r = R::from_f64;
    env.projectors = vec![
        projector_matrix(
            V3::new(r(0.0), r(0.0), r(4.0)),
            V3::splat(r(0.0)),
            V3::new(r(0.0), r(1.0), r(0.0)),
            r(0.6),
            r(1.0)
        );
        tree.projectors.len()
    ];
    env.lights = lights();
    env.ambient = V3::splat(r(0.05));
    env
}

/// Points on a unit sphere seen from +z, with a footprint like a 64-pixel
/// render's (the grid of tests/eval.rs; 6.28 and 3.14 are its uv scales,
/// not approximations of tau and pi).
#[allow(clippy::approx_constant)]
pub fn grid<R: Real>(n: usize) -> Vec<ShadingPoint<R>> {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut out = Vec::new();
    for k in 0..n {
        let (a, b) = ((k % side) as f64 + 0.5, (k / side) as f64 + 0.5);
        let theta = std::f64::consts::PI * b / side as f64;
        let phi = 2.0 * std::f64::consts::PI * a / side as f64;
        let p = [theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos()];
        let r = |x: f64| R::from_f64(x);
        let v = V3::new(r(p[0]), r(p[1]), r(p[2]));
        let t = V3::new(r(phi.cos()), r(0.0), r(-phi.sin()));
        let b3 = v.cross(t);
        let h = 1.0 / 64.0;
        out.push(ShadingPoint {
            p: v,
            po: v,
            n: v,
            ng: v,
            uv: V2::new(r(a / side as f64), r(1.0 - b / side as f64)),
            t,
            b: b3,
            i: V3::new(r(-p[0]), r(-p[1]), r(-p[2] - 3.0)),
            time: r(0.25),
            dpdx: t * r(h),
            dpdy: b3 * r(h),
            duvdx: V2::new(r(h / 6.3), r(0.0)),
            duvdy: V2::new(r(0.0), r(h / 3.1)),
            dpdu: t * r(6.28),
            dpdv: b3 * r(3.14),
            visible: u64::MAX,
        });
    }
    out
}

/// `points` cut into batches of `n` (the last one may be shorter).
pub fn batches<R: Real>(points: &[ShadingPoint<R>], n: usize) -> Vec<Batch<R>> {
    points
        .chunks(n)
        .map(|chunk| {
            let mut b = Batch::new();
            for p in chunk {
                b.push(p);
            }
            b
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Helpers with the interpreter's semantics.

fn r<R: Real>(x: f64) -> R {
    R::from_f64(x)
}

/// The language's `sin`: argument reduced to [-pi, pi] first.
#[inline]
fn sin<R: Real>(x: R) -> R {
    if !x.is_finite() {
        return R::ZERO;
    }
    (x - R::TAU * (x / R::TAU).round()).sin()
}

/// The language's `length`: scaled by the largest component.
#[inline]
fn length<R: Real>(v: V3<R>) -> R {
    let m = v.max_abs_component();
    if !(m > R::ZERO) || !m.is_finite() {
        return if m.is_finite() { R::ZERO } else { R::MAX };
    }
    let s = v / m;
    m * s.dot(s).sqrt()
}

/// The language's `normalize` (zero for a degenerate vector).
fn normalize<R: Real>(v: V3<R>) -> V3<R> {
    let m = v.max_abs_component();
    if !(m > r(shading::TINY)) || !length(v).is_finite() {
        return V3::splat(R::ZERO);
    }
    let s = v / m;
    s / length(s)
}

/// `max(|dp/dx|^2, |dp/dy|^2)` of `p * scale`: the footprint the checker
/// passes to `fbm` and `turbulence`.
#[inline]
fn footprint<R: Real>(dpdx: V3<R>, dpdy: V3<R>, scale: R) -> R {
    let (dx, dy) = (dpdx * scale, dpdy * scale);
    dx.dot(dx).max(dy.dot(dy))
}

/// `phong(ka, kd, ks, q)` with shading normal `n` at point `i` of `batch`:
/// ambient plus the sum over the visible lights, as the interpreter's `Phong`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn phong<R: Real>(env: &Env<R>, batch: &Batch<R>, i: usize, ka: V3<R>, kd: V3<R>, ks: V3<R>, q: R, n: V3<R>) -> V3<R> {
    let (p, v) = (batch.p[i], -batch.i[i]);
    let mask = batch.visible.get(i).copied().unwrap_or(u64::MAX);
    let mut sum = ka * env.ambient;
    for (k, light) in env.lights.iter().enumerate() {
        if k < 64 && mask & (1u64 << k) == 0 {
            continue;
        }
        let d = light.position - p;
        sum = sum + shading::phong_light(n, v, d, ka, kd, ks, q, light.color, d.dot(d));
    }
    sum
}

/// `mix(a, b, t)` of two materials (their radiances).
#[inline]
fn mix<R: Real>(a: V3<R>, b: V3<R>, t: R) -> V3<R> {
    a + (b - a) * t
}

// ---------------------------------------------------------------------------
// marble.shade

/// The parameters of `marble` (defaults as in marble.shade).
#[derive(Clone, Copy, Debug)]
pub struct Marble<R> {
    pub stone: V3<R>,
    pub cloud: V3<R>,
    pub vein: V3<R>,
    pub scale: R,
    pub gain: R,
    pub octaves: i32,
}

impl<R: Real> Default for Marble<R> {
    fn default() -> Self {
        Marble {
            stone: V3::new(r(0.92), r(0.90), r(0.86)),
            cloud: V3::new(r(0.70), r(0.68), r(0.72)),
            vein: V3::new(r(0.20), r(0.12), r(0.25)),
            scale: r(3.0),
            gain: r(5.0),
            octaves: 6,
        }
    }
}

impl<R: Real> Marble<R> {
    #[inline]
    fn radiance(&self, env: &Env<R>, batch: &Batch<R>, i: usize) -> V3<R> {
        let p = batch.p[i];
        let q = p * self.scale;
        let fp = footprint(batch.dpdx[i], batch.dpdy[i], self.scale);
        let t = noise::turbulence3(q.x, q.y, q.z, self.octaves, R::TWO, R::HALF, Some(fp));
        let s = R::HALF + R::HALF * sin(self.scale * p.x + self.gain * t);
        let (a, b, c) = (self.stone, self.cloud, self.vein);
        let kd = pattern::spline3(s, &[a, a, a, b, c, c]);
        phong(env, batch, i, V3::splat(R::ZERO), kd, V3::splat(r(0.35)), r(60.0), batch.n[i])
    }

    /// Radiance of every point of `batch` into `out`.
    pub fn shade(&self, env: &Env<R>, batch: &Batch<R>, out: &mut [V3<R>]) {
        for (i, o) in out.iter_mut().enumerate().take(batch.len()) {
            *o = self.radiance(env, batch, i);
        }
    }
}

// ---------------------------------------------------------------------------
// wood.shade

/// The parameters of `wood` (defaults as in wood.shade).
#[derive(Clone, Copy, Debug)]
pub struct Wood<R> {
    pub light: V3<R>,
    pub dark: V3<R>,
    pub axis: V3<R>,
    pub rings: R,
    pub wobble: R,
    pub grain: R,
}

impl<R: Real> Default for Wood<R> {
    fn default() -> Self {
        Wood {
            light: V3::new(r(0.78), r(0.56), r(0.32)),
            dark: V3::new(r(0.42), r(0.24), r(0.11)),
            axis: V3::new(r(0.0), r(1.0), r(0.0)),
            rings: r(6.0),
            wobble: r(0.6),
            grain: r(0.15),
        }
    }
}

impl<R: Real> Wood<R> {
    /// `a` is `normalize(axis)`, computed once per batch.
    #[inline]
    fn radiance(&self, a: V3<R>, env: &Env<R>, batch: &Batch<R>, i: usize) -> V3<R> {
        let p = batch.p[i];
        let rr = length(p.cross(a));
        let s = r(1.5);
        let q = p * s;
        let fp = footprint(batch.dpdx[i], batch.dpdy[i], s);
        let f = noise::fbm3(q.x, q.y, q.z, 4, R::TWO, R::HALF, Some(fp));
        let t = pattern::fract(rr * self.rings + self.wobble * f);
        let (l, d) = (self.light, self.dark);
        let kd = pattern::spline3(t, &[l, l, l, d, d]);
        let along = a * p.dot(a);
        let w = (p - along) * V3::splat(r(40.0)) + along * V3::splat(r(4.0));
        let pores = noise::unoise3(w.x, w.y, w.z);
        let kd = kd * (R::ONE - self.grain * pores);
        phong(env, batch, i, V3::splat(R::ZERO), kd, V3::splat(r(0.12)), r(25.0), batch.n[i])
    }

    pub fn shade(&self, env: &Env<R>, batch: &Batch<R>, out: &mut [V3<R>]) {
        let a = normalize(self.axis);
        for (i, o) in out.iter_mut().enumerate().take(batch.len()) {
            *o = self.radiance(a, env, batch, i);
        }
    }
}

// ---------------------------------------------------------------------------
// checkerboard.shade

/// `checkerboard`: marble (scale 2, gain 4) and wood (10 rings, a darker
/// late wood) on a filtered checker of `freq` squares per unit of uv.
#[derive(Clone, Copy, Debug)]
pub struct Checkerboard<R> {
    pub freq: R,
    pub marble: Marble<R>,
    pub wood: Wood<R>,
}

impl<R: Real> Default for Checkerboard<R> {
    fn default() -> Self {
        Checkerboard {
            freq: r(8.0),
            marble: Marble { scale: r(2.0), gain: r(4.0), ..Marble::default() },
            wood: Wood { rings: r(10.0), dark: V3::new(r(0.30), r(0.16), r(0.07)), ..Wood::default() },
        }
    }
}

impl<R: Real> Checkerboard<R> {
    pub fn shade(&self, env: &Env<R>, batch: &Batch<R>, out: &mut [V3<R>]) {
        let a = normalize(self.wood.axis);
        for (i, o) in out.iter_mut().enumerate().take(batch.len()) {
            let m = self.marble.radiance(env, batch, i);
            let w = self.wood.radiance(a, env, batch, i);
            let st = batch.uv[i] * self.freq;
            let (dx, dy) = (batch.duvdx[i] * self.freq, batch.duvdy[i] * self.freq);
            let fw = dx.map(R::abs) + dy.map(R::abs);
            let c = pattern::checker2(st.x, st.y, fw.x, fw.y);
            *o = mix(m, w, c);
        }
    }
}

// ---------------------------------------------------------------------------
// bricks.shade

/// The parameters of `bricks` (defaults as in bricks.shade).
#[derive(Clone, Copy, Debug)]
pub struct Bricks<R> {
    pub repeats: V2<R>,
    pub mortar_width: R,
    pub mortar_color: V3<R>,
    pub dust_color: V3<R>,
    pub dust_amount: R,
    pub dust_scale: R,
}

impl<R: Real> Default for Bricks<R> {
    fn default() -> Self {
        Bricks {
            repeats: V2::new(r(1.0), r(1.0)),
            mortar_width: r(0.04),
            mortar_color: V3::new(r(0.55), r(0.53), r(0.50)),
            dust_color: V3::new(r(0.62), r(0.57), r(0.48)),
            dust_amount: r(0.9),
            dust_scale: r(3.0),
        }
    }
}

impl<R: Real> Bricks<R> {
    /// `env.textures`: slot 0 the albedo (sRGB), slot 1 the normal map (linear).
    pub fn shade(&self, env: &Env<R>, batch: &Batch<R>, out: &mut [V3<R>]) {
        let albedo: &Texture = env.textures[0].srgb.as_deref().expect("albedo texture");
        let bumps: &Texture = env.textures[1].linear.as_deref().expect("normal map");
        let zero = V3::splat(R::ZERO);
        let bricks = V2::new(r(4.0), r(8.0));
        for (i, o) in out.iter_mut().enumerate().take(batch.len()) {
            let (p, n) = (batch.p[i], batch.n[i]);
            let st = batch.uv[i] * self.repeats;
            let (sx, sy) = (batch.duvdx[i] * self.repeats, batch.duvdy[i] * self.repeats);
            let cells = st * bricks;
            let fc = (sx * bricks).map(R::abs) + (sy * bricks).map(R::abs);
            let mortar = pattern::brick_mortar(cells.x, cells.y, self.mortar_width, fc.x, fc.y);
            let fw = sx.map(R::abs) + sy.map(R::abs);
            let kd = albedo.sample(st.x, st.y, fw.x, fw.y, Wrap::Repeat).xyz();
            let ts = texture::decode_normal(bumps.sample(st.x, st.y, fw.x, fw.y, Wrap::Repeat).xyz());
            let bent = shading::tangent_space_normal(ts, n, batch.t[i], batch.b[i]);
            let brick = phong(env, batch, i, zero, kd, V3::splat(r(0.05)), r(8.0), bent);
            let joint = phong(env, batch, i, zero, self.mortar_color, V3::splat(r(0.02)), r(4.0), n);
            let wall = mix(brick, joint, mortar);
            let up = pattern::smoothstep(r(0.3), r(0.9), n.y);
            let q = p * self.dust_scale;
            let fp = footprint(batch.dpdx[i], batch.dpdy[i], self.dust_scale);
            let f = noise::fbm3(q.x, q.y, q.z, 5, R::TWO, R::HALF, Some(fp));
            let patches = pattern::smoothstep(r(0.45), r(0.65), R::HALF + R::HALF * f);
            let dust = self.dust_amount * up * patches;
            let dusty = phong(env, batch, i, zero, self.dust_color, zero, r(5.0), n);
            *o = mix(wall, dusty, dust);
        }
    }
}

// ---------------------------------------------------------------------------

/// A native shader over a batch.
pub type NativeFn<R> = fn(&Env<R>, &Batch<R>, &mut [V3<R>]);

/// The native versions: (surface name, shader with default parameters).
pub fn natives<R: Real>() -> Vec<(&'static str, NativeFn<R>)> {
    vec![
        ("marble", |env, batch, out| std::hint::black_box(Marble::default()).shade(env, batch, out)),
        ("checkerboard", |env, batch, out| std::hint::black_box(Checkerboard::default()).shade(env, batch, out)),
        ("bricks", |env, batch, out| std::hint::black_box(Bricks::default()).shade(env, batch, out)),
    ]
}

/// Largest difference between the interpreter and `native` over `points`
/// (evaluated in batches of `n`), relative to max(1, |value|).
pub fn max_difference<R: Real>(
    surface: &Surface,
    env: &Env<R>,
    native: NativeFn<R>,
    points: &[ShadingPoint<R>],
    n: usize,
) -> f64 {
    let mut ws = shade_eval::Workspace::new();
    let mut out = vec![V3::splat(R::ZERO); n];
    let mut worst = 0.0f64;
    for batch in batches(points, n) {
        let len = batch.len();
        native(env, &batch, &mut out[..len]);
        let col = surface.eval(env, &batch, &mut ws);
        for (i, o) in out.iter().enumerate().take(len) {
            for (c, x) in [o.x, o.y, o.z].into_iter().enumerate() {
                let (a, b) = (col.get(c, i, len).to_f64(), x.to_f64());
                assert!(a.is_finite() && b.is_finite(), "point {i} component {c}: interpreter {a}, native {b}");
                worst = worst.max((a - b).abs() / a.abs().max(1.0));
            }
        }
    }
    worst
}

/// The tolerance for [`max_difference`]: a few hundred ulps of the precision.
pub fn tolerance<R: Real>() -> f64 {
    512.0 * R::EPSILON.to_f64()
}

/// The parameters of `env` moved: every number scaled, every bool flipped.
#[allow(dead_code)] // the tests' (kept_columns.rs, point_program.rs), not the bench's
pub fn moved<R: Real>(env: &Env<R>) -> Env<R> {
    use shade_ir::{Constant, Type};
    let mut e = env.clone();
    for p in &mut e.params {
        *p = match *p {
            Constant::Float(x) => Constant::Float(x * 0.75 + 0.1),
            Constant::Int(i) => Constant::Int((i - 1).max(1)),
            Constant::Bool(b) => Constant::Bool(!b),
            Constant::Vector { ty, c } if ty != Type::Bool => Constant::Vector { ty, c: c.map(|x| x * 0.5 + 0.05) },
            other => other,
        };
    }
    e
}
