//! Normals, frames and the Phong light model.
//!
//! # Conventions
//! * Frames are right-handed: `cross(t, b) = n` for the frames built here
//!   ([`onb`], and [`tangent_frame`] when the given bitangent agrees).
//! * Directions that must be unit are normalized inside with a documented
//!   fallback; nothing here divides by a length that can be 0.
//! * "Degenerate" means: a component is non-finite, or the largest
//!   `|component|` is below [`TINY`] (2^-126, the smallest normal f32), in
//!   both f32 and f64. Treating such vectors as zero in f64 too keeps f64,
//!   f32 and a GPU that flushes subnormals in agreement.
//! * Colours are linear RGB in a [`V3`].

use super::Real;
use super::vec::V3;

/// 2^-126, the smallest normal f32. Vectors whose largest component is
/// below this are treated as zero, in every precision.
pub const TINY: f64 = 1.1754943508222875e-38;

/// Largest component above which [`normalize_or`] pre-scales by 2^-100
/// (2^100), so that the division stays inside WGSL's accurate range
/// `|y| <= 2^126`.
const PRESCALE_ABOVE: f64 = 1.2676506002282294e30;
const PRESCALE: f64 = 7.888609052210118e-31; // 2^-100

/// Lower clamp of the squared light distance in [`phong_light`] (1e-8).
pub const R2_MIN: f64 = 1e-8;

/// Upper clamp of the Phong exponent (1e8).
pub const Q_MAX: f64 = 1e8;

/// Whether `v` counts as zero (see the module conventions).
fn degenerate<R: Real>(v: V3<R>) -> bool {
    !(v.is_finite() && v.max_abs_component() >= R::from_f64(TINY))
}

/// `v / |v|`, or `fallback` when `v` is degenerate (zero, below 2^-126 in
/// every component, or non-finite).
///
/// Stable for any finite magnitude: `v` is first divided by its largest
/// `|component|` `m` (pre-scaled by the exact power 2^-100 when `m > 2^100`),
/// so the squared length is in [1, 3] and never overflows or underflows;
/// then divided by that length. `(1e-23, 0, 0)` and `(1e20, 0, 0)` give
/// `(1, 0, 0)` exactly. `fallback` is returned as given (it should be
/// unit). Result length is 1 within a few ulp.
pub fn normalize_or<R: Real>(v: V3<R>, fallback: V3<R>) -> V3<R> {
    if degenerate(v) {
        return fallback;
    }
    let mut v = v;
    let mut m = v.max_abs_component();
    if m > R::from_f64(PRESCALE_ABOVE) {
        v = v * R::from_f64(PRESCALE);
        m *= R::from_f64(PRESCALE);
    }
    let u = v / m;
    u / u.length()
}

/// GLSL `reflect`: `i - 2 dot(n, i) n`. `n` is assumed unit (as in GLSL
/// and WGSL); with `|n| != 1` the result is not a mirror image (its
/// component along `n` is scaled by `1 - 2 |n|^2`). See [`reflect_unit`].
pub fn reflect<R: Real>(i: V3<R>, n: V3<R>) -> V3<R> {
    i - n * (R::TWO * n.dot(i))
}

/// [`reflect`] about `normalize_or(n, 0)`: the true mirror image of `i`
/// for any non-degenerate `n`; a degenerate `n` leaves `i` unchanged.
pub fn reflect_unit<R: Real>(i: V3<R>, n: V3<R>) -> V3<R> {
    reflect(i, normalize_or(n, V3::splat(R::ZERO)))
}

/// Orthonormal basis `(t, b)` around a unit normal `n` (Duff et al. 2017,
/// "Building an Orthonormal Basis, Revisited", branchless):
///
/// ```text
/// sign = n.z >= 0 ? 1 : -1          (never 0; WGSL: select(-1, 1, n.z >= 0))
/// a = -1 / (sign + n.z)             (|sign + n.z| >= 1: no division hazard)
/// c = n.x n.y a
/// t = (1 + sign n.x^2 a, sign c, -sign n.x)
/// b = (c, sign + n.y^2 a, -n.y)
/// ```
///
/// `(t, b, n)` is right-handed (`cross(t, b) = n`) and orthonormal to a
/// few ulp for unit `n`, including `n = (0, 0, -1)` and `(0, 0, -1 + 2^-23)`.
/// `n.z = -0.0` counts as `>= 0`. `n` must be unit: normalize it first.
pub fn onb<R: Real>(n: V3<R>) -> (V3<R>, V3<R>) {
    let sign = if n.z >= R::ZERO { R::ONE } else { -R::ONE };
    let a = -R::ONE / (sign + n.z);
    let c = n.x * n.y * a;
    let t = V3::new(R::ONE + sign * n.x * n.x * a, sign * c, -sign * n.x);
    let b = V3::new(c, sign + n.y * n.y * a, -n.y);
    (t, b)
}

/// `|t - n (n . t)| / |t|` below this (sin of about 0.06 degrees) counts as
/// "t parallel to n" in [`tangent_frame`].
pub const TANGENT_PARALLEL_SIN: f64 = 1e-3;

/// Orthonormal shading frame `(t, b, n)` from a normal and a (possibly
/// non-orthogonal, unnormalized, or degenerate) tangent and bitangent.
///
/// * `n` is normalized, falling back to `(0, 0, 1)` (a zero-area triangle).
/// * `t` is Gram-Schmidt orthogonalized against `n` and normalized. If `t`
///   is degenerate (zero, non-finite: a zero-area UV triangle) or within
///   [`TANGENT_PARALLEL_SIN`] of parallel to `n`, `(t, b)` fall back to
///   [`onb`]`(n)`.
/// * `b = s cross(n, t)`, where `s = -1` if `dot(cross(n, t), b_given) < 0`
///   and `+1` otherwise (also when the given `b` is degenerate). So the
///   frame keeps the handedness of the given one (mirrored UVs give
///   `s = -1`).
pub fn tangent_frame<R: Real>(n: V3<R>, t: V3<R>, b: V3<R>) -> (V3<R>, V3<R>, V3<R>) {
    let zero = V3::splat(R::ZERO);
    let n = normalize_or(n, V3::new(R::ZERO, R::ZERO, R::ONE));
    let t0 = normalize_or(t, zero);
    // Gram-Schmidt twice ("twice is enough"): the residual along n is then
    // a few ulp even when t is nearly parallel to n.
    let tp = t0 - n * n.dot(t0);
    let tp = tp - n * n.dot(tp);
    let len = tp.length();
    let t = if len > R::from_f64(TANGENT_PARALLEL_SIN) { tp / len } else { onb(n).0 };
    let nt = n.cross(t);
    let bg = normalize_or(b, zero);
    let s = if nt.dot(bg) < R::ZERO { -R::ONE } else { R::ONE };
    (t, nt * s, n)
}

/// Perturbed normal from a tangent-space normal (e.g. a decoded normal
/// map texel): `normalize(ts.x T + ts.y B + ts.z N)` in the frame
/// [`tangent_frame`]`(n, t, b)`, falling back to `N` (the normalized `n`)
/// when the result is degenerate, e.g. a texel that decodes to the zero
/// vector.
pub fn tangent_space_normal<R: Real>(ts: V3<R>, n: V3<R>, t: V3<R>, b: V3<R>) -> V3<R> {
    let (t, b, n) = tangent_frame(n, t, b);
    let ts = normalize_or(ts, V3::new(R::ZERO, R::ZERO, R::ONE));
    normalize_or(t * ts.x + b * ts.y + n * ts.z, n)
}

/// Object-space normal map: `normalize(os)`, falling back to the
/// normalized `n` (itself falling back to `(0, 0, 1)`).
pub fn object_space_normal<R: Real>(os: V3<R>, n: V3<R>) -> V3<R> {
    normalize_or(os, normalize_or(n, V3::new(R::ZERO, R::ZERO, R::ONE)))
}

/// Bump mapping from height derivatives along the tangent and bitangent:
/// `normalize(N - amount (dh_dt T + dh_db B))` in the orthonormal frame
/// [`tangent_frame`]`(n, t, b)`, falling back to `N`. The two slopes
/// `amount * dh` are clamped to +-1e30 so their sum cannot overflow.
pub fn bump_normal<R: Real>(n: V3<R>, t: V3<R>, b: V3<R>, dh_dt: R, dh_db: R, amount: R) -> V3<R> {
    let (t, b, n) = tangent_frame(n, t, b);
    let big = R::from_f64(1e30);
    let gt = (amount * dh_dt).clamp(-big, big);
    let gb = (amount * dh_db).clamp(-big, big);
    normalize_or(n - (t * gt + b * gb), n)
}

/// `ln(1 - h)` for `h` in [0, 1), accurate for small `h`: a 7-term series
/// for `h < 2^-8` (truncation `h^7 / 8 < 2^-59` relative), else `ln(1 - h)`
/// directly (where the rounding of `1 - h` costs at most `2^8 eps`
/// relative). Avoids `log` near 1, where WGSL's bound is only absolute.
fn ln_one_minus<R: Real>(h: R) -> R {
    if h < R::from_f64(0.00390625) {
        let mut s = R::ZERO;
        for k in (1..=7).rev() {
            s = s * h + R::ONE / R::from_i32(k);
        }
        -h * s
    } else {
        (R::ONE - h).ln()
    }
}

/// `(1 - h)^q` for `h` clamped to [0, 1] and `q` clamped to [0, 1e8], with
/// `0^0 = 1` (so `q = 0` gives 1 everywhere). `exp(q ln(1 - h))`, where
/// an exponent below -87 (2^-126) gives exactly 0. Range [0, 1].
fn lobe_from_one_minus<R: Real>(h: R, q: R) -> R {
    let q = q.max(R::ZERO).min(R::from_f64(Q_MAX));
    if q == R::ZERO {
        return R::ONE;
    }
    let h = h.max(R::ZERO).min(R::ONE);
    if h >= R::ONE {
        return R::ZERO;
    }
    let e = q * ln_one_minus(h);
    if e < R::from_f64(-87.0) { R::ZERO } else { e.exp().min(R::ONE) }
}

/// `pow(clamp(c, 0, 1), clamp(q, 0, 1e8))` with `pow(0, 0) = 1`, computed
/// stably for a cosine `c` near 1 (`1 + 2^-23` and `-0.0` are fine;
/// `c < 2^-126` counts as 0, as a GPU flushing subnormals would see it).
/// Range [0, 1].
pub fn pow_clamped<R: Real>(c: R, q: R) -> R {
    let c = c.max(R::ZERO).min(R::ONE);
    let h = if c < R::from_f64(TINY) {
        R::ONE
    } else {
        R::ONE - c // exact for c >= 1/2 (Sterbenz)
    };
    lobe_from_one_minus(h, q)
}

/// Specular lobe `max(0, dot(v, r))^q` for unit `v` and `r`, computed from
/// `h = |r - v|^2 / 2` (equal to `1 - dot(v, r)` for unit vectors, but
/// immune to their length rounding: `|r - v|^2 = (|r| - |v|)^2 +
/// 2 |r| |v| (1 - cos)`, so a length error `e` perturbs `h` by a relative
/// `e`, not an absolute one). This keeps f32 usable at `q = 1e7`, where
/// `1 - dot(v, r)` in f32 would be off by `q * 6e-8 = 0.6` in the exponent.
pub fn phong_lobe<R: Real>(v: V3<R>, r: V3<R>, q: R) -> R {
    let d = r - v;
    lobe_from_one_minus(d.dot(d) * R::HALF, q)
}

/// Phong's model for one light, as in the lecture:
/// `[ka + kd (n.l)+ + ks (v.r)+^q] * li / r2`, componentwise on RGB.
///
/// * `n`: surface normal, `v`: direction to the viewer, `l`: direction to
///   the light, all from the surface point. They are normalized inside:
///   `n` falls back to `(0, 0, 1)`, `v` and `l` fall back to the
///   normalized `n` (a light at the point shines along the normal).
/// * `r = reflect(-l, n) = 2 (n.l) n - l`, the mirror direction of the
///   light.
/// * `(n.l)+ = clamp(n.l, 0, 1)`; the specular term is [`phong_lobe`]
///   (cosine clamped to [0, 1] before the power, `q` clamped to
///   [0, 1e8], `0^0 = 1`). As in the lecture's formula the specular term
///   is not gated by `n.l > 0`.
/// * `r2` (squared distance to the light) is clamped below by 1e-8.
///
/// Finite for finite colours (`li / r2 <= li * 1e8`).
#[allow(clippy::too_many_arguments)]
pub fn phong_light<R: Real>(
    n: V3<R>,
    v: V3<R>,
    l: V3<R>,
    ka: V3<R>,
    kd: V3<R>,
    ks: V3<R>,
    q: R,
    li: V3<R>,
    r2: R,
) -> V3<R> {
    let n = normalize_or(n, V3::new(R::ZERO, R::ZERO, R::ONE));
    let v = normalize_or(v, n);
    let l = normalize_or(l, n);
    let nl = n.dot(l);
    let diffuse = nl.clamp(R::ZERO, R::ONE);
    let r = n * (R::TWO * nl) - l;
    let spec = phong_lobe(v, r, q);
    let r2 = r2.max(R::from_f64(R2_MIN));
    (ka + kd * diffuse + ks * spec) * li / r2
}

/// Relative luminance of linear RGB with the Rec. 709 / sRGB weights
/// `0.2126 r + 0.7152 g + 0.0722 b`.
pub fn luminance<R: Real>(c: V3<R>) -> R {
    R::from_f64(0.2126) * c.x + R::from_f64(0.7152) * c.y + R::from_f64(0.0722) * c.z
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v<R: Real>(x: f64, y: f64, z: f64) -> V3<R> {
        V3::new(R::from_f64(x), R::from_f64(y), R::from_f64(z))
    }
    /// f64 copy of a vector, for comparisons.
    trait To64 {
        fn to64(self) -> V3<f64>;
    }
    impl<R: Real> To64 for V3<R> {
        fn to64(self) -> V3<f64> {
            V3::new(self.x.to_f64(), self.y.to_f64(), self.z.to_f64())
        }
    }
    fn dist(a: V3<f64>, b: V3<f64>) -> f64 {
        (a - b).max_abs_component()
    }
    macro_rules! both {
        ($f:ident) => {
            $f::<f32>();
            $f::<f64>();
        };
    }

    fn normalize_cases<R: Real>() {
        let fb = v::<R>(0.0, 1.0, 0.0);
        // Case 10.
        assert_eq!(normalize_or(v::<R>(0.0, 0.0, 0.0), fb), fb);
        assert_eq!(normalize_or(v::<R>(1e-23, 0.0, 0.0), fb), v(1.0, 0.0, 0.0));
        assert_eq!(normalize_or(v::<R>(1e20, 0.0, 0.0), fb), v(1.0, 0.0, 0.0));
        assert_eq!(normalize_or(v::<R>(-1e20, 0.0, 0.0), fb), v(-1.0, 0.0, 0.0));
        // Case 16: subnormal (in f32) inputs are zero in both precisions.
        assert_eq!(normalize_or(v::<R>(1e-40, 0.0, 0.0), fb), fb);
        assert_eq!(normalize_or(v::<R>(1e-40, -1e-40, 1e-40), fb), fb);
        // The smallest normal f32 is not degenerate.
        let n = normalize_or(v::<R>(TINY, TINY, 0.0), fb);
        assert!((n.to64().length() - 1.0).abs() < 1e-6);
        // Huge and mixed magnitudes.
        let big = R::MAX;
        let n = normalize_or(V3::new(big, big, big), fb);
        let s = 1.0 / 3f64.sqrt();
        assert!(dist(n.to64(), V3::splat(s)) < 1e-6, "{n:?}");
        let n = normalize_or(v::<R>(3e-30, 4e-30, 0.0), fb);
        assert!(dist(n.to64(), V3::new(0.6, 0.8, 0.0)) < 1e-6, "{n:?}");
        // Non-finite.
        let inf = R::from_f64(f64::INFINITY);
        let nan = R::from_f64(f64::NAN);
        assert_eq!(normalize_or(V3::new(inf, R::ZERO, R::ZERO), fb), fb);
        assert_eq!(normalize_or(V3::new(nan, R::ONE, R::ZERO), fb), fb);
        // Unit length within a few ulp for ordinary vectors.
        for &(x, y, z) in &[(1.0, 2.0, 3.0), (-0.3, 1e-3, 7.0), (1e10, -1e9, 3.0)] {
            let n = normalize_or(v::<R>(x, y, z), fb);
            assert!((n.to64().length() - 1.0).abs() < 4.0 * R::EPSILON.to_f64());
        }
    }

    #[test]
    fn normalize_case_10_and_16() {
        both!(normalize_cases);
    }

    fn reflect_cases<R: Real>() {
        // Case 11: normals of length 0.5 and 2.
        let i = v::<R>(1.0, -1.0, 0.0);
        let want = v::<f64>(1.0, 1.0, 0.0);
        for &len in &[0.5, 1.0, 2.0] {
            let n = v::<R>(0.0, len, 0.0);
            let r = reflect(i, n);
            assert!(r.is_finite());
            // GLSL semantics: the n-component is scaled by 1 - 2 |n|^2.
            let want_raw = V3::new(1.0, -(1.0 - 2.0 * len * len), 0.0);
            assert!(dist(r.to64(), want_raw) < 1e-6);
            assert!(dist(reflect_unit(i, n).to64(), want) < 1e-6);
        }
        // A degenerate normal leaves i unchanged in reflect_unit.
        assert_eq!(reflect_unit(i, V3::splat(R::ZERO)), i);
        // Reflecting about a unit normal keeps the length.
        let n = normalize_or(v::<R>(1.0, 2.0, 2.0), V3::default());
        let i = v::<R>(0.3, -0.4, 0.5);
        let r = reflect(i, n);
        assert!((r.to64().length() - i.to64().length()).abs() < 1e-6);
    }

    #[test]
    fn reflect_case_11() {
        both!(reflect_cases);
    }

    fn check_orthonormal<R: Real>(t: V3<R>, b: V3<R>, n: V3<R>, tol: f64) {
        let (t, b, n) = (t.to64(), b.to64(), n.to64());
        assert!((t.length() - 1.0).abs() < tol, "|t| {t:?}");
        assert!((b.length() - 1.0).abs() < tol, "|b| {b:?}");
        assert!(t.dot(b).abs() < tol && t.dot(n).abs() < tol && b.dot(n).abs() < tol);
        // Right-handed.
        assert!(dist(t.cross(b), n) < tol, "{t:?} x {b:?} != {n:?}");
    }

    fn onb_cases<R: Real>() {
        // Case 12 normals, plus a few general ones.
        let e = R::EPSILON; // 2^-23 in f32, 2^-52 in f64
        let normals = [
            v::<R>(0.0, 0.0, 1.0),
            v::<R>(0.0, 0.0, -1.0),
            V3::new(R::ZERO, R::ZERO, -R::ONE + e),
            v::<R>(1.0, 0.0, 0.0),
            V3::new(R::ZERO, R::ZERO, -R::ZERO),
            v::<R>(0.0, 1.0, 0.0),
            normalize_or(v::<R>(1.0, 2.0, -3.0), V3::default()),
            normalize_or(v::<R>(1e-4, -1e-4, -1.0), V3::default()),
        ];
        // Bound: Duff et al. report errors of a few ulp; 8 eps.
        let tol = 8.0 * R::EPSILON.to_f64();
        for &n in &normals {
            let (t, b) = onb(n);
            assert!(t.is_finite() && b.is_finite(), "{n:?}");
            // (0,0,-1+eps) is not exactly unit; measure against its own length.
            let tol = tol + (n.to64().length() - 1.0).abs() * 2.0;
            check_orthonormal(t, b, n, tol);
        }
        let (t, b) = onb(v::<R>(0.0, 0.0, -1.0));
        assert_eq!((t, b), (v(1.0, 0.0, 0.0), v(0.0, -1.0, 0.0)));
    }

    #[test]
    fn onb_case_12() {
        both!(onb_cases);
    }

    fn tangent_frame_cases<R: Real>() {
        let tol = 8.0 * R::EPSILON.to_f64();
        let n = v::<R>(0.0, 0.0, 2.0);
        // Non-orthogonal tangent: Gram-Schmidt.
        let (t, b, nn) = tangent_frame(n, v(1.0, 0.0, 1.0), v(0.0, 1.0, 0.0));
        assert!(dist(t.to64(), V3::new(1.0, 0.0, 0.0)) < tol);
        assert!(dist(b.to64(), V3::new(0.0, 1.0, 0.0)) < tol);
        assert_eq!(nn, v(0.0, 0.0, 1.0));
        // Mirrored bitangent keeps its handedness.
        let (_, b, _) = tangent_frame(n, v(1.0, 0.0, 0.0), v(0.0, -3.0, 0.0));
        assert!(dist(b.to64(), V3::new(0.0, -1.0, 0.0)) < tol);
        // Case 13: zero-area UV triangle (t zero, NaN, Inf, parallel to n),
        // zero-area triangle (n zero).
        let nan = R::from_f64(f64::NAN);
        let inf = R::from_f64(f64::INFINITY);
        let ns = [v::<R>(0.0, 0.0, 1.0), v::<R>(0.3, -0.2, -0.9), v::<R>(0.0, 0.0, 0.0)];
        let ts = [
            v::<R>(0.0, 0.0, 0.0),
            V3::splat(nan),
            V3::new(inf, R::ZERO, R::ZERO),
            v::<R>(0.0, 0.0, 5.0),
            v::<R>(0.3, -0.2, -0.9),
            v::<R>(1e-30, 0.0, 0.0),
            v::<R>(1.0, 0.0, 0.0),
        ];
        let bs = [v::<R>(0.0, 1.0, 0.0), v::<R>(0.0, 0.0, 0.0), V3::splat(nan)];
        for &n in &ns {
            for &t in &ts {
                for &b in &bs {
                    let (ft, fb, fnn) = tangent_frame(n, t, b);
                    assert!(ft.is_finite() && fb.is_finite() && fnn.is_finite());
                    // Orthonormal; handedness +-1.
                    let tol = 8.0 * R::EPSILON.to_f64();
                    let (a, c, d) = (ft.to64(), fb.to64(), fnn.to64());
                    assert!((a.length() - 1.0).abs() < tol && (c.length() - 1.0).abs() < tol);
                    assert!(a.dot(c).abs() < tol && a.dot(d).abs() < tol && c.dot(d).abs() < tol);
                    assert!((a.cross(c).dot(d).abs() - 1.0).abs() < tol);
                }
            }
        }
        // n zero falls back to +z.
        let (_, _, nn) = tangent_frame(V3::splat(R::ZERO), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0));
        assert_eq!(nn, v(0.0, 0.0, 1.0));
    }

    #[test]
    fn tangent_frame_case_13() {
        both!(tangent_frame_cases);
    }

    fn normal_map_cases<R: Real>() {
        let n = v::<R>(0.0, 1.0, 0.0);
        let t = v::<R>(1.0, 0.0, 0.0);
        let b = v::<R>(0.0, 0.0, -1.0);
        // Case 15: a texel that decodes to the zero vector gives n.
        assert_eq!(tangent_space_normal(V3::splat(R::ZERO), n, t, b), n);
        assert_eq!(tangent_space_normal(V3::splat(R::from_f64(1e-40)), n, t, b), n);
        assert_eq!(object_space_normal(V3::splat(R::ZERO), v(0.0, 3.0, 0.0)), n);
        assert_eq!(object_space_normal(V3::splat(R::ZERO), V3::splat(R::ZERO)), v(0.0, 0.0, 1.0));
        // (0,0,1) in tangent space is n.
        let p = tangent_space_normal(v(0.0, 0.0, 1.0), n, t, b);
        assert!(dist(p.to64(), n.to64()) < 1e-6);
        // (1,0,1)/sqrt2 tilts towards t.
        let p = tangent_space_normal(v(1.0, 0.0, 1.0), n, t, b);
        let s = 0.5f64.sqrt();
        assert!(dist(p.to64(), V3::new(s, s, 0.0)) < 1e-6);
        // Object space: normalized.
        let p = object_space_normal(v::<R>(0.0, 0.0, -7.0), n);
        assert_eq!(p, v(0.0, 0.0, -1.0));
        // Bump: slope 1 along t tilts by 45 degrees away from t.
        let p = bump_normal(n, t, b, R::ONE, R::ZERO, R::ONE);
        assert!(dist(p.to64(), V3::new(-s, s, 0.0)) < 1e-6);
        // No bump, or huge slopes, stay finite and unit.
        assert_eq!(bump_normal(n, t, b, R::ZERO, R::ZERO, R::ONE), n);
        let big = R::MAX;
        let p = bump_normal(n, t, b, big, big, big);
        assert!(p.is_finite() && (p.to64().length() - 1.0).abs() < 1e-6);
        let p = bump_normal(V3::splat(R::ZERO), V3::splat(R::ZERO), b, R::ONE, R::ONE, R::ONE);
        assert!(p.is_finite() && (p.to64().length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn normal_maps_case_15() {
        both!(normal_map_cases);
    }

    fn pow_cases<R: Real>() {
        // Case 9: q = 1, 1e4, 1e6, 1e7 with cos = 1 + 2^-23, 0, -0.0; case 16.
        let e23 = R::from_f64(2f64.powi(-23));
        let cosines = [R::ONE + e23, R::ONE, R::ZERO, -R::ZERO, R::from_f64(1e-40), R::from_f64(-1.0)];
        for &q in &[0.0, 1.0, 1e4, 1e6, 1e7, 1e9, f64::INFINITY] {
            for &c in &cosines {
                let p = pow_clamped(c, R::from_f64(q));
                assert!(p.is_finite() && p >= R::ZERO && p <= R::ONE, "c={c} q={q}: {p}");
            }
            assert_eq!(pow_clamped(R::ONE + e23, R::from_f64(q)), R::ONE);
        }
        // pow(0, 0) = 1, pow(0, q > 0) = 0; subnormal cos counts as 0.
        assert_eq!(pow_clamped(R::ZERO, R::ZERO), R::ONE);
        assert_eq!(pow_clamped(-R::ZERO, R::ZERO), R::ONE);
        assert_eq!(pow_clamped(-R::ZERO, R::ONE), R::ZERO);
        assert_eq!(pow_clamped(R::from_f64(1e-40), R::from_f64(0.5)), R::ZERO);
        // Ordinary values.
        let p = pow_clamped(R::HALF, R::from_f64(3.0)).to_f64();
        assert!((p - 0.125).abs() < 1e-6);
        let p = pow_clamped(R::from_f64(0.999), R::from_f64(1000.0)).to_f64();
        assert!((p - 0.999f64.powf(1000.0)).abs() < 1e-4);
        // NaN exponent/cosine on the CPU: finite.
        let nan = R::from_f64(f64::NAN);
        assert!(pow_clamped(nan, R::ONE).is_finite() && pow_clamped(R::HALF, nan).is_finite());
    }

    #[test]
    fn pow_case_9_and_16() {
        both!(pow_cases);
    }

    #[test]
    fn pow_f32_vs_f64() {
        // Same f32 cosine in both: h = 1 - c is exact in both precisions
        // for c >= 1/2, so the only f32 error is ln/exp rounding: about
        // (|q ln(1-h)| + 2) eps relative. Where the value is >= 1e-6,
        // |q ln(1-h)| <= 14, so 16 eps = 1.9e-6 relative; bound 2e-6
        // relative + 1e-30 absolute. Measured below.
        let mut worst = 0.0f64;
        for &q in &[1.0f32, 10.0, 1e4, 1e6, 1e7] {
            for k in 0..2000 {
                let c = 1.0f32 - k as f32 * 2f32.powi(-24) * (1.0 + (k / 100) as f32 * 50.0);
                let a = pow_clamped(c, q) as f64;
                let b = pow_clamped(c as f64, q as f64);
                worst = worst.max((a - b).abs() / b.max(1e-6));
            }
        }
        eprintln!("pow_clamped f32 vs f64 worst relative: {worst:e}");
        assert!(worst < 2e-6, "worst relative {worst}");
    }

    #[allow(clippy::too_many_arguments)]
    fn phong_ref(n: V3<f64>, vv: V3<f64>, l: V3<f64>, ka: f64, kd: f64, ks: f64, q: f64, li: f64, r2: f64) -> f64 {
        let n = n / n.length();
        let vv = vv / vv.length();
        let l = l / l.length();
        let nl = n.dot(l);
        let r = n * (2.0 * nl) - l;
        let c = vv.dot(r).clamp(0.0, 1.0);
        (ka + kd * nl.clamp(0.0, 1.0) + ks * c.powf(q)) * li / r2
    }

    #[test]
    fn phong_reference_values() {
        let n = V3::new(0.0, 0.0, 1.0);
        let ka = V3::splat(0.1);
        let kd = V3::new(0.5, 0.6, 0.7);
        let ks = V3::splat(0.4);
        let li = V3::splat(2.0);
        // Light 60 degrees from n, viewer at the mirror direction: full spec.
        let s3 = 3f64.sqrt() / 2.0;
        let l = V3::new(s3, 0.0, 0.5);
        let vm = V3::new(-s3, 0.0, 0.5);
        let c = phong_light(n, vm, l, ka, kd, ks, 10.0, li, 4.0);
        // (0.1 + 0.5*0.5 + 0.4*1) * 2 / 4 = 0.375 for red.
        assert!((c.x - 0.375).abs() < 1e-12, "{c:?}");
        assert!((c.y - (0.1 + 0.3 + 0.4) * 0.5).abs() < 1e-12);
        // Viewer along n: cos(v, r) = 0.5, spec = 0.4 * 0.5^10.
        let c = phong_light(n, n, l, ka, kd, ks, 10.0, li, 4.0);
        let want = (0.1 + 0.25 + 0.4 * 0.5f64.powi(10)) * 0.5;
        assert!((c.x - want).abs() < 1e-12, "{} vs {want}", c.x);
        // Against the direct formula on a spread of directions.
        for i in 0..50 {
            let a = i as f64 * 0.37;
            let l = V3::new(a.cos(), (a * 1.3).sin(), 0.4 + 0.5 * a.sin());
            let vv = V3::new((a * 0.7).sin(), a.cos(), 0.9);
            let nn = V3::new(0.1, -0.2, 1.0);
            for &q in &[1.0, 7.5, 100.0] {
                let got = phong_light(nn, vv, l, ka, kd, ks, q, li, 3.0).x;
                let want = phong_ref(nn, vv, l, 0.1, 0.5, 0.4, q, 2.0, 3.0);
                assert!((got - want).abs() < 1e-9, "{got} vs {want}");
            }
        }
        // Light below the horizon: no diffuse; ambient stays.
        let c = phong_light(n, n, V3::new(0.0, 0.0, -1.0), ka, kd, ks, 10.0, li, 1.0);
        assert!((c.x - 0.2).abs() < 1e-12);
        assert!((luminance(V3::new(1.0, 1.0, 1.0)) - 1.0f64).abs() < 1e-12);
        assert_eq!(luminance(V3::new(0.0f32, 1.0, 0.0)), 0.7152);
    }

    fn phong_extreme_cases<R: Real>() {
        let one = V3::splat(R::ONE);
        let n = v::<R>(0.0, 0.0, 1.0);
        // Light and viewer exactly at the mirror direction, and at the
        // cases of 9: cos = 1 (+rounding), 0, -0.0 (grazing).
        let l = normalize_or(v::<R>(1.0, 0.0, 1.0), n);
        let vm = normalize_or(v::<R>(-1.0, 0.0, 1.0), n);
        let grazing = v::<R>(1.0, 0.0, 0.0);
        let grazing_neg = V3::new(R::ONE, R::ZERO, -R::ZERO);
        let dirs = [vm, n, grazing, grazing_neg, V3::splat(R::ZERO), v(1e-40, 0.0, 0.0)];
        for &q in &[0.0, 1.0, 1e4, 1e6, 1e7, 1e12] {
            for &vv in &dirs {
                for &ll in &dirs {
                    for &r2 in &[1.0, 0.0, 1e-30, -1.0] {
                        let c = phong_light(n, vv, ll, one, one, one, R::from_f64(q), one, R::from_f64(r2));
                        assert!(c.is_finite(), "q={q} v={vv:?} l={ll:?}: {c:?}");
                        assert!(c.x >= R::ZERO && c.x.to_f64() <= 3.0 / R2_MIN * 1.0001);
                    }
                }
            }
            let c = phong_light(n, vm, l, one, one, one, R::from_f64(q), one, R::ONE);
            // Exactly mirrored: spec ~ 1 (within rounding of the f32 inputs).
            let want = 1.0 + 0.5f64.sqrt() + 1.0;
            // v is exactly the mirror of l here (n = +z), so h = 0.
            assert!((c.x.to_f64() - want).abs() < 1e-6, "q={q}: {c:?}");
        }
    }

    #[test]
    fn phong_case_9() {
        both!(phong_extreme_cases);
    }

    #[test]
    fn phong_f32_vs_f64_large_q() {
        // Same f32 inputs, lobe swept across its width at each q. The f32
        // error is dominated by the unit-vector rounding of v and r (a few
        // 2^-24 in direction), which shifts h = |r - v|^2/2 by about
        // |r - v| * 4 * 2^-24; in the exponent that is q |r - v| 2.4e-7,
        // at most 2.4e-7 sqrt(2 q K) where the lobe exceeds e^-K. For
        // q = 1e7 and K = 30, 6e-3 relative; we bound the absolute error by
        // 1e-2 ks (ks = 1) over the whole sweep.
        let mut worst = 0.0f64;
        for &q in &[1.0, 100.0, 1e4, 1e6, 1e7] {
            let width = (2.0 / q as f64).sqrt() * 4.0;
            for k in -200..=200 {
                let a = 0.6 + width * k as f64 / 200.0;
                let l64 = V3::new(a.sin(), 0.0, a.cos());
                let v64 = V3::new(-(0.6f64).sin(), 0.01, (0.6f64).cos());
                let l32 = V3::new(l64.x as f32, l64.y as f32, l64.z as f32);
                let v32 = V3::new(v64.x as f32, v64.y as f32, v64.z as f32);
                let n32 = V3::new(0.0f32, 0.0, 1.0);
                let z32 = V3::splat(0.0f32);
                let o32 = V3::splat(1.0f32);
                let c32 = phong_light(n32, v32, l32, z32, z32, o32, q, o32, 1.0);
                let c64 = phong_light(
                    n32.to64(),
                    v32.to64(),
                    l32.to64(),
                    V3::splat(0.0),
                    V3::splat(0.0),
                    V3::splat(1.0),
                    q as f64,
                    V3::splat(1.0),
                    1.0,
                );
                assert!(c32.is_finite());
                worst = worst.max((c32.x as f64 - c64.x).abs());
            }
        }
        assert!(worst < 1e-2, "worst {worst}");
        eprintln!("phong f32 vs f64 worst abs error over q <= 1e7: {worst:e}");
    }
}

/// Bump mapping from the height's derivatives along the surface
/// parameters (pbrt-v4's `BumpMap`): the displaced tangents are
/// `dPdu + amount dh_du N` and `dPdv + amount dh_dv N`, and the new normal
/// is their normalized cross product, turned to the side of `n`.
///
/// Degenerate tangents (zero, parallel, non-finite) fall back to the
/// orthonormal basis of `n` ([`onb`]); a degenerate result gives `n`.
pub fn bump_uv<R: Real>(n: V3<R>, dpdu: V3<R>, dpdv: V3<R>, dh_du: R, dh_dv: R, amount: R) -> V3<R> {
    let n = normalize_or(n, V3::new(R::ZERO, R::ZERO, R::ONE));
    let cross = dpdu.cross(dpdv);
    let degenerate = !(cross.max_abs_component() > R::from_f64(TINY)) || !cross.is_finite();
    let (dpdu, dpdv) = if degenerate { onb(n) } else { (dpdu, dpdv) };
    let safe = |x: R| if x.is_finite() { x } else { R::ZERO };
    let a = safe(amount);
    let du = dpdu + n * (a * safe(dh_du));
    let dv = dpdv + n * (a * safe(dh_dv));
    let m = normalize_or(du.cross(dv), n);
    if m.dot(n) < R::ZERO { -m } else { m }
}
