//! The case grid: argument values with the extreme cases of the numerics
//! notes (docs/numerics.md, cases 1-18) and shading points built from them.
//!
//! A built-in's arguments are read from the shading point: argument 0 from
//! `P` (and `time` as a fourth component), argument 1 from `Po` (and
//! `uv.x`), argument 2 from `Ng` (and `uv.y`); see [`arg`].

use shade_eval::ShadingPoint;
use shade_eval::kernels::vec::{V2, V3};

/// Rounds to f32 and back.
pub fn r32(x: f64) -> f64 {
    x as f32 as f64
}

/// Argument values, every one an f32 (so the reference is evaluated at the
/// very inputs the f32 runs get): zeros of both signs, a subnormal (case 16),
/// tiny, lattice and half-lattice points (case 1), pi and 2pi, the f32
/// integer limits 2^23 + 0.5 and 2^24 and far points (case 2), 1e4 and 1e5
/// (case 5), 1e6 (case 7), and values near the top of the f32 range.
pub fn values() -> Vec<f64> {
    [
        0.0,
        -0.0,
        1e-40,
        -1e-23,
        1e-7,
        0.25,
        0.5,
        -0.5,
        1.0,
        -1.0,
        1.5,
        -2.75,
        std::f64::consts::PI,
        -std::f64::consts::TAU,
        7.3,
        -100.5,
        1e4,
        -1e5,
        1e6,
        8388608.5,
        16777216.0,
        1e10,
        -1e10,
        3e38,
        -3e38,
    ]
    .into_iter()
    .map(r32)
    .collect()
}

/// A smaller list for three-argument built-ins (the product has |v|^3 points).
pub fn values_small() -> Vec<f64> {
    [0.0, -0.0, 1e-40, 0.25, 0.5, 1.0, -1.0, -2.75, 1e4, -1e5, 16777216.0, 1e10, 3e38, -3e38]
        .into_iter()
        .map(r32)
        .collect()
}

/// A default shading point with argument sources `a`, `b`, `c` (4 each).
pub fn with_args(a: [f64; 4], b: [f64; 4], c: [f64; 4]) -> ShadingPoint<f64> {
    ShadingPoint {
        p: V3::new(a[0], a[1], a[2]),
        time: a[3],
        po: V3::new(b[0], b[1], b[2]),
        ng: V3::new(c[0], c[1], c[2]),
        uv: V2::new(b[3], c[3]),
        ..ShadingPoint::default()
    }
}

/// Component `c` of argument `k` at `p`.
pub fn arg(p: &ShadingPoint<f64>, k: usize, c: usize) -> f64 {
    match k {
        0 => [p.p.x, p.p.y, p.p.z, p.time][c],
        1 => [p.po.x, p.po.y, p.po.z, p.uv.x][c],
        _ => [p.ng.x, p.ng.y, p.ng.z, p.uv.y][c],
    }
}

/// Points for built-ins of `arity` arguments: every component of every
/// argument runs through the values, and for two and three arguments
/// component 0 (and 3) through their full product.
pub fn arg_points(arity: usize) -> Vec<ShadingPoint<f64>> {
    let v = if arity >= 3 { values_small() } else { values() };
    let n = v.len();
    let g = |i: usize| v[i % n];
    let mut out = Vec::new();
    match arity {
        0 | 1 => {
            for i in 0..n {
                out.push(with_args([g(i), g(i + 1), g(i + 2), g(i + 3)], [0.0; 4], [0.0; 4]));
            }
        }
        2 => {
            for i in 0..n {
                for j in 0..n {
                    out.push(with_args(
                        [g(i), g(j + 1), g(i + j), g(i)],
                        [g(j), g(i + 1), g(i + 2 * j), g(j)],
                        [0.0; 4],
                    ));
                }
            }
        }
        _ => {
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        out.push(with_args(
                            [g(i), g(j + 1), g(k + 2), g(i)],
                            [g(j), g(k + 1), g(i + 2), g(j)],
                            [g(k), g(i + 1), g(j + 2), g(k)],
                        ));
                    }
                }
            }
        }
    }
    out
}

fn unit(v: V3<f64>) -> V3<f64> {
    let l = (v.x * v.x + v.y * v.y + v.z * v.z).sqrt();
    V3::new(v.x / l, v.y / l, v.z / l)
}

/// Orthonormal frames `(N, T, B)`: the axes (case 12 with n = (0,0,1),
/// (0,0,-1), (1,0,0)), a normal one f32 ulp from -z, and oblique ones.
pub fn frames() -> Vec<(V3<f64>, V3<f64>, V3<f64>)> {
    let ns = [
        V3::new(0.0, 0.0, 1.0),
        V3::new(0.0, 0.0, -1.0),
        V3::new(1.0, 0.0, 0.0),
        unit(V3::new(1e-3, 0.0, -1.0 + 2f64.powi(-23))),
        unit(V3::new(0.3, -0.5, 0.8)),
        unit(V3::new(-0.7, 0.1, 0.2)),
        unit(V3::new(0.0, 1.0, 1e-4)),
    ];
    ns.into_iter()
        .map(|n| {
            let helper = if n.x.abs() < 0.9 { V3::new(1.0, 0.0, 0.0) } else { V3::new(0.0, 1.0, 0.0) };
            let t = unit(helper - n * helper.dot(n));
            let b = n.cross(t);
            (n, t, b)
        })
        .collect()
}

/// Shading points on every frame at positions from 0 to 1e4, seen from
/// the front, at grazing angles and from behind; with footprints (dPdx,
/// dPdy) of 0 and of 1e-3 and uv derivatives to match.
pub fn frame_points() -> Vec<ShadingPoint<f64>> {
    let mut out = Vec::new();
    let positions =
        [V3::new(0.0, 0.0, 0.0), V3::new(0.37, -1.2, 0.5), V3::new(1e3, -7.5, 20.25), V3::new(1e4, 1e4, 3.0)];
    for (n, t, b) in frames() {
        for (k, p) in positions.iter().enumerate() {
            for view in [1.0, 1e-3, 0.0, -0.5] {
                // I = -(view N + sqrt(1 - view^2) T): view = cos of the angle to N.
                let i = (n * view + t * (1.0 - view * view).sqrt()) * -1.0;
                for fp in [0.0, 1e-3] {
                    out.push(ShadingPoint {
                        p: *p,
                        po: *p * 0.5,
                        n,
                        ng: n,
                        t,
                        b,
                        i,
                        uv: V2::new(p.x * 0.1 + 0.3, p.y * 0.1 - 0.2),
                        time: k as f64,
                        dpdx: t * fp,
                        dpdy: b * fp,
                        duvdx: V2::new(fp, 0.0),
                        duvdy: V2::new(0.0, fp),
                        dpdu: t,
                        dpdv: b * 1.5,
                        visible: u64::MAX,
                    });
                }
            }
        }
    }
    out
}
