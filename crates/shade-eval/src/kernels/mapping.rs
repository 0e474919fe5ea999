//! Texture-coordinate mappings: planar, cylindrical, spherical, and a slide
//! projector (perspective projection to a [0, 1]^2 slide).
//!
//! # Conventions
//! * `(u, v)` is the texture convention of `texture.rs`: `(0, 0)` is the
//!   bottom-left of the image and `v` points up.
//! * Cylindrical and spherical mappings go around the `+y` axis:
//!   `u = atan2(p.x, p.z) / (2 pi) + 1/2`, so `u = 1/2` looks along `+z`,
//!   `u = 3/4` along `+x`, `u = 1/4` along `-x`, and the seam (`u = 0`) is
//!   at `-z`. `u` is in [0, 1): a value that would be 1 (the `+0` side of
//!   the seam) is folded to 0.
//! * Points on the axis (`|p.x|, |p.z| < 2^-126`, the smallest normal f32,
//!   in every precision) get `u = 1/2`; `p = 0` gets `(1/2, 1/2)` in the
//!   spherical mapping. Non-finite points get the same defaults.
//! * Angles are computed from `p` divided by its largest component, so the
//!   arguments are in [-1, 1] whatever the magnitude of `p`.

// Negated comparisons (`!(x >= y)`) are deliberate: they send NaN down the
// safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::Real;
use super::vec::{V2, V3};

/// 2^-126: components below this count as zero (see the module notes).
use super::shading::TINY;

/// Projected points need `w > W_EPS` (1e-8, an absolute depth in world
/// units in front of the projector) to be visible.
pub const W_EPS: f64 = 1e-8;

/// `|x / w|` and `|y / w|` are clamped to this (2^20) in [`project`]:
/// points more than a million slide widths off axis, close to the
/// projector's plane, would otherwise divide to Inf.
pub const PROJECT_LIMIT: f64 = 1048576.0;

/// Planar mapping: `(dot(p, u_axis), dot(p, v_axis))`. The axes are used
/// as given (their length scales the texture).
pub fn planar<R: Real>(p: V3<R>, u_axis: V3<R>, v_axis: V3<R>) -> V2<R> {
    V2::new(p.dot(u_axis), p.dot(v_axis))
}

/// `u = atan2(x, z) / (2 pi) + 1/2` in [0, 1), 1/2 on the axis.
fn azimuth_u<R: Real>(x: R, z: R) -> R {
    let m = x.abs().max(z.abs());
    if !(m >= R::from_f64(TINY)) || !x.is_finite() || !z.is_finite() {
        return R::HALF;
    }
    let u = (x / m).atan2(z / m) / R::TAU + R::HALF;
    if u >= R::ONE { R::ZERO } else { u.max(R::ZERO) }
}

/// Cylindrical mapping around the `y` axis:
/// `u = atan2(p.x, p.z) / (2 pi) + 1/2` in [0, 1) (1/2 on the axis),
/// `v = p.y` (unchanged). f32 and f64 agree on `u` within 1e-6 modulo 1 for
/// the same input (a few ulp of atan2, divided by 2 pi).
pub fn cylindrical<R: Real>(p: V3<R>) -> V2<R> {
    V2::new(azimuth_u(p.x, p.z), p.y)
}

/// Spherical (latitude-longitude) mapping around the `y` axis: `u` as in
/// [`cylindrical`], `v = 1 - acos(clamp(p.y / |p|, -1, 1)) / pi`, so
/// `v = 1` at `+y`, 1/2 on the equator, 0 at `-y`.
///
/// Computed as the equal `v = 1/2 + atan2(p.y, sqrt(p.x^2 + p.z^2)) / pi`
/// (after dividing `p` by its largest component), which keeps full
/// accuracy at the poles where `acos` loses half the digits. `p = 0` (or
/// below 2^-126, or non-finite) gives `(1/2, 1/2)`. Range [0, 1) x [0, 1].
pub fn spherical<R: Real>(p: V3<R>) -> V2<R> {
    let m = p.max_abs_component();
    if !(m >= R::from_f64(TINY)) || !p.is_finite() {
        return V2::new(R::HALF, R::HALF);
    }
    let q = p / m;
    let rho = (q.x * q.x + q.z * q.z).sqrt();
    let lat = q.y.atan2(rho);
    let v = (R::HALF + lat / R::PI).clamp(R::ZERO, R::ONE);
    // The azimuth of p itself: q's x and z can be subnormal where |p.y|
    // dominates, and flushed to zero on a GPU.
    V2::new(azimuth_u(p.x, p.z), v)
}

/// A row-major 4 x 4 matrix: `out[i] = m[i][0] p.x + m[i][1] p.y + m[i][2] p.z + m[i][3]`.
pub type Mat4<R> = [[R; 4]; 4];

/// Homogeneous matrix of a slide projector at `position` looking at
/// `target`, with vertical field of view `fov_y_radians` and
/// `aspect = width / height` of the slide.
///
/// For a world point `p`, `H p = (x, y, z, w)` with
/// * `w = z` = depth of `p` along the view direction `f = normalize(target - position)`,
/// * `x / w = 1/2 + (p - position).r / (2 w tan(fov/2) aspect)`,
/// * `y / w = 1/2 + (p - position).u / (2 w tan(fov/2))`,
///
/// where `r = normalize(f x up)` (slide right) and `u = r x f` (slide up).
/// So inside the frustum `(x/w, y/w)` is in [0, 1]^2 with `(0, 0)` the
/// bottom-left of the slide, and a point on the view axis (the target)
/// maps to `(1/2, 1/2)`. Use [`project`] to divide.
///
/// Degenerate inputs: `target == position` looks along `-z`; `up`
/// parallel to the view direction (or zero) uses the [`onb`] tangent of
/// `f` as `r`; `fov_y` is clamped to [1e-6, pi - 1e-6] and `|aspect|` to
/// at least 1e-6.
///
/// The translation column is `-(m[i][0] pos.x + m[i][1] pos.y + m[i][2] pos.z)`,
/// summed in the order [`project`] uses, so the projector's own position
/// gives exactly `w = 0` (not visible), whatever the rounding.
///
/// [`onb`]: super::shading::onb
pub fn projector_matrix<R: Real>(position: V3<R>, target: V3<R>, up: V3<R>, fov_y_radians: R, aspect: R) -> Mat4<R> {
    use super::shading::{normalize_or, onb};
    let f = normalize_or(target - position, V3::new(R::ZERO, R::ZERO, -R::ONE));
    let r = normalize_or(f.cross(up), onb(f).0);
    let u = r.cross(f);
    let lo = R::from_f64(1e-6);
    let fov = fov_y_radians.clamp(lo, R::PI - lo);
    let tan_half = (fov * R::HALF).tan();
    let aspect = aspect.abs().max(lo);
    let sx = R::HALF / (tan_half * aspect);
    let sy = R::HALF / tan_half;
    let rows = [r * sx + f * R::HALF, u * sy + f * R::HALF, f, f];
    let mut m = [[R::ZERO; 4]; 4];
    for (i, a) in rows.iter().enumerate() {
        m[i] = [a.x, a.y, a.z, R::ZERO];
        m[i][3] = -row_dot(&m[i], position);
    }
    m
}

/// `m[0] p.x + m[1] p.y + m[2] p.z` (left to right) + `m[3]`.
fn row_apply<R: Real>(m: &[R; 4], p: V3<R>) -> R {
    row_dot(m, p) + m[3]
}

fn row_dot<R: Real>(m: &[R; 4], p: V3<R>) -> R {
    m[0] * p.x + m[1] * p.y + m[2] * p.z
}

/// Applies a projector matrix and divides: `(x/w, y/w, 1)` when the point
/// is in front of the projector (`w > W_EPS`, 1e-8), else `(0, 0, 0)`.
///
/// `visible` (the third component) only says "in front"; `(u, v)` is in
/// [0, 1]^2 exactly when the point is also inside the frustum, so a
/// shader masks the slide with both. `x` and `y` are clamped to
/// `+-PROJECT_LIMIT w` before the division, so the result is finite and
/// within +-2^20 for any finite input (w = 1e-30, 0, -1 give (0, 0, 0)).
pub fn project<R: Real>(h: &Mat4<R>, p: V3<R>) -> V3<R> {
    let w = row_apply(&h[3], p);
    if !(w > R::from_f64(W_EPS)) || !(w <= R::MAX) {
        return V3::splat(R::ZERO);
    }
    let lim = w * R::from_f64(PROJECT_LIMIT);
    let x = row_apply(&h[0], p).clamp(-lim, lim);
    let y = row_apply(&h[1], p).clamp(-lim, lim);
    V3::new(x / w, y / w, R::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v<R: Real>(x: f64, y: f64, z: f64) -> V3<R> {
        V3::new(R::from_f64(x), R::from_f64(y), R::from_f64(z))
    }
    fn circ(a: f64, b: f64) -> f64 {
        let d = (a - b).rem_euclid(1.0);
        d.min(1.0 - d)
    }
    macro_rules! both {
        ($f:ident) => {
            $f::<f32>();
            $f::<f64>();
        };
    }

    fn axes<R: Real>() {
        let c = |x, y, z| cylindrical(v::<R>(x, y, z));
        assert_eq!(c(0.0, 2.0, 1.0), V2::new(R::HALF, R::from_f64(2.0)));
        assert_eq!(c(1.0, 0.0, 0.0).x.to_f64(), 0.75);
        assert_eq!(c(-1.0, 0.0, 0.0).x.to_f64(), 0.25);
        assert_eq!(c(0.0, 0.0, -1.0).x, R::ZERO);
        assert_eq!(cylindrical(V3::new(-R::ZERO, R::ZERO, -R::ONE)).x, R::ZERO);
        // On the axis.
        assert_eq!(c(0.0, 5.0, 0.0).x, R::HALF);
        assert_eq!(cylindrical(V3::new(-R::ZERO, R::ONE, -R::ZERO)).x, R::HALF);
        assert_eq!(c(1e-40, 5.0, -1e-40).x, R::HALF);
        // Huge.
        assert_eq!(cylindrical(V3::new(R::MAX, R::ZERO, R::ZERO)).x.to_f64(), 0.75);
        let s = |x, y, z| spherical(v::<R>(x, y, z));
        assert_eq!(s(0.0, 0.0, 0.0), V2::new(R::HALF, R::HALF));
        assert_eq!(s(1e-40, 0.0, 0.0), V2::new(R::HALF, R::HALF));
        assert_eq!(s(0.0, 3.0, 0.0), V2::new(R::HALF, R::ONE));
        assert_eq!(s(0.0, -3.0, 0.0), V2::new(R::HALF, R::ZERO));
        assert_eq!(s(0.0, 0.0, 2.0), V2::new(R::HALF, R::HALF));
        assert_eq!(s(1.0, 0.0, 0.0).x.to_f64(), 0.75);
        let p = spherical(V3::new(R::MAX, R::MAX, R::ZERO));
        assert!((p.y.to_f64() - 0.75).abs() < 1e-6 && (p.x.to_f64() - 0.75).abs() < 1e-6);
        let nan = R::from_f64(f64::NAN);
        assert_eq!(spherical(V3::new(nan, R::ONE, R::ONE)), V2::new(R::HALF, R::HALF));
        assert_eq!(cylindrical(V3::new(nan, R::ONE, R::ONE)).x, R::HALF);
        // 45 degrees up.
        let p = s(0.0, 1.0, 1.0);
        assert!((p.y.to_f64() - 0.75).abs() < 1e-6);
        let p = planar(v::<R>(1.0, 2.0, 3.0), v(1.0, 0.0, 0.0), v(0.0, 0.0, 2.0));
        assert_eq!(p, V2::new(R::ONE, R::from_f64(6.0)));
    }

    #[test]
    fn mapping_axes_and_degenerate_points() {
        both!(axes);
    }

    #[test]
    fn spherical_matches_acos_form_and_f32() {
        // The atan2 form equals the documented acos form (f64, away from the
        // poles where acos is inaccurate), and f32 agrees with f64 on the
        // same inputs within 1e-6 (atan2 is a few ulp; divided by pi or 2 pi,
        // plus the division by the max component: about 4 * 2^-24 = 2.4e-7).
        let mut worst = 0.0f64;
        for i in 0..400 {
            let a = i as f64 * 0.173;
            let p = V3::new(a.cos() * (1.0 + a), (a * 0.37).sin() * 3.0, (a * 1.1).sin() * 2.0);
            for &scale in &[1e-30, 1.0, 1e30] {
                let p = p * scale;
                let s = spherical(p);
                let acos_v = 1.0 - (p.y / p.length()).clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
                if scale == 1.0 {
                    assert!((s.y - acos_v).abs() < 1e-12, "{p:?}");
                }
                let p32 = V3::new(p.x as f32, p.y as f32, p.z as f32);
                let s32 = spherical(p32);
                let s64 = spherical(V3::new(p32.x as f64, p32.y as f64, p32.z as f64));
                worst = worst.max(circ(s32.x as f64, s64.x)).max((s32.y as f64 - s64.y).abs());
                let c32 = cylindrical(p32).x as f64;
                let c64 = cylindrical(V3::new(p32.x as f64, p32.y as f64, p32.z as f64)).x;
                worst = worst.max(circ(c32, c64));
                assert!((0.0..1.0).contains(&s32.x) && (0.0..=1.0).contains(&s32.y));
            }
        }
        eprintln!("spherical/cylindrical f32 vs f64 worst: {worst:e}");
        assert!(worst < 1e-6, "worst {worst}");
    }

    fn projector_cases<R: Real>() {
        let pos = v::<R>(1.0, 2.0, 3.0);
        let target = v::<R>(1.0, 2.0, -7.0);
        let up = v::<R>(0.0, 1.0, 0.0);
        let fov = R::from_f64(std::f64::consts::FRAC_PI_2); // tan(fov/2) = 1
        let h = projector_matrix(pos, target, up, fov, R::from_f64(2.0));
        // Straight ahead at the target: the slide centre.
        let c = project(&h, target);
        assert_eq!(c.z, R::ONE);
        assert!((c.x.to_f64() - 0.5).abs() < 1e-6 && (c.y.to_f64() - 0.5).abs() < 1e-6, "{c:?}");
        // Depth 10; the top edge is 10 up, the right edge 20 right (aspect 2).
        let w = row_apply(&h[3], target);
        assert!((w.to_f64() - 10.0).abs() < 1e-5);
        let top_right = project(&h, v(21.0, 12.0, -7.0));
        assert!((top_right.x.to_f64() - 1.0).abs() < 1e-6 && (top_right.y.to_f64() - 1.0).abs() < 1e-6);
        let bottom_left = project(&h, v(-19.0, -8.0, -7.0));
        assert!(bottom_left.x.to_f64().abs() < 1e-6 && bottom_left.y.to_f64().abs() < 1e-6);
        // Case 14: the projector's centre is exactly w = 0; behind is hidden.
        assert_eq!(row_apply(&h[3], pos), R::ZERO);
        assert_eq!(project(&h, pos), V3::splat(R::ZERO));
        assert_eq!(project(&h, v(1.0, 2.0, 4.0)), V3::splat(R::ZERO));
        // A point in the projector's plane far off axis: w = 0.
        assert_eq!(project(&h, v(1e6, 2.0, 3.0)), V3::splat(R::ZERO));
        // Nearly in the plane, far off axis: clamped, finite.
        let p = project(&h, v(1e20, 2.0, 3.0 - 1e-3));
        assert!(p.is_finite() && p.x.to_f64().abs() <= PROJECT_LIMIT && p.z == R::ONE);
    }

    #[test]
    fn projector_centre_and_case_14() {
        both!(projector_cases);
        // Hand-made matrices with a constant w row: w = 1, 1e-30, 0, -1.
        for &(w, visible) in &[(1.0, true), (1e-30, false), (0.0, false), (-1.0, false), (-0.0, false)] {
            let mut h = [[0.0f64; 4]; 4];
            h[0] = [1.0, 0.0, 0.0, 0.0];
            h[1] = [0.0, 1.0, 0.0, 0.0];
            h[3] = [0.0, 0.0, 0.0, w];
            let p = project(&h, V3::new(0.25, 0.75, 0.0));
            let h32 = h.map(|row| row.map(|x| x as f32));
            let p32 = project(&h32, V3::new(0.25f32, 0.75, 0.0));
            assert!(p.is_finite() && p32.is_finite());
            if visible {
                assert_eq!(p, V3::new(0.25, 0.75, 1.0));
                assert_eq!(p32, V3::new(0.25, 0.75, 1.0));
            } else {
                assert_eq!(p, V3::splat(0.0));
                assert_eq!(p32, V3::splat(0.0));
            }
        }
        // NaN / Inf w.
        let mut h = [[0.0f32; 4]; 4];
        h[3][3] = f32::INFINITY;
        assert_eq!(project(&h, V3::splat(0.0)), V3::splat(0.0));
        h[3][3] = f32::NAN;
        assert_eq!(project(&h, V3::splat(0.0)), V3::splat(0.0));
    }

    #[test]
    fn projector_degenerate_setup_and_f32() {
        // up parallel to the view direction, target == position, fov 0, aspect 0.
        let h = projector_matrix(V3::splat(0.0f32), V3::new(0.0, 5.0, 0.0), V3::new(0.0, 1.0, 0.0), 0.0, 0.0);
        assert!(h.iter().flatten().all(|x| x.is_finite()));
        let c = project(&h, V3::new(0.0, 5.0, 0.0));
        assert!((c.x - 0.5).abs() < 1e-6 && (c.y - 0.5).abs() < 1e-6 && c.z == 1.0);
        let h = projector_matrix(V3::splat(1.0f64), V3::splat(1.0), V3::new(0.0, 0.0, 0.0), 1.0, 1.0);
        assert!(h.iter().flatten().all(|x| x.is_finite()));
        let c = project(&h, V3::new(1.0, 1.0, -4.0));
        assert!((c.x - 0.5).abs() < 1e-12 && (c.y - 0.5).abs() < 1e-12 && c.z == 1.0);
        // f32 vs f64 (same f32 inputs), points in the frustum at depths 1..100
        // from a projector at distance ~10 from the origin: each row is a dot
        // product of size ~ (|p| + |pos|) * scale, rounding ~ 4 eps of that,
        // divided by w >= 1: about 4 * 2^-24 * 30 = 7e-6. Bound 2e-5.
        let pos = V3::new(3.0f32, 4.0, 8.0);
        let tgt = V3::new(0.0f32, 0.5, 0.0);
        let up = V3::new(0.1f32, 1.0, 0.0);
        let h32 = projector_matrix(pos, tgt, up, 0.7, 1.5);
        let d = |a: V3<f32>| V3::new(a.x as f64, a.y as f64, a.z as f64);
        let h64 = projector_matrix(d(pos), d(tgt), d(up), 0.7f32 as f64, 1.5);
        let mut worst = 0.0f64;
        for i in 0..500 {
            let a = i as f32 * 0.37;
            let p = tgt + V3::new(a.sin() * 3.0, (a * 1.7).cos() * 2.0, (a * 0.3).sin() * 4.0);
            let a32 = project(&h32, p);
            let a64 = project(&h64, d(p));
            assert_eq!(a32.z as f64, a64.z);
            worst = worst.max((a32.x as f64 - a64.x).abs()).max((a32.y as f64 - a64.y).abs());
        }
        eprintln!("projector f32 vs f64 worst: {worst:e}");
        assert!(worst < 2e-5, "worst {worst}");
    }
}
