//! `Surface::eval` computes the noise built-ins over a batch with the
//! batched kernels (`kernels::noise_simd`); the values must be the
//! per-point kernels' bit for bit, in f32 and f64.

use std::path::Path;

use shade_check::Loader;
use shade_eval::kernels::Real;
use shade_eval::kernels::noise;
use shade_eval::{Batch, Env, Surface, Workspace};

struct NoImports;

impl Loader for NoImports {
    fn read(&mut self, _path: &Path) -> Result<String, String> {
        Err("imports are not available here".into())
    }
}

fn surface(expr: &str) -> Surface {
    let checked = shade_check::check_expression(expr, &[], &mut NoImports);
    assert!(!checked.has_errors(), "{expr} does not check");
    Surface::new(&checked.program.surfaces[0]).expect("verifies")
}

/// Points at growing scales up to 1e7, lattice points and signed zeros.
fn points(n: usize) -> Vec<[f64; 3]> {
    let mut s: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = |scale: f64| {
        s ^= s >> 12;
        s ^= s << 25;
        s ^= s >> 27;
        let bits = s.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        scale * (2.0 * (bits as f64 / (1u64 << 53) as f64) - 1.0)
    };
    let mut p: Vec<[f64; 3]> = vec![[0.0, -0.0, 0.0], [3.0, -7.0, 256.0], [-1e-9, 0.5, 1e7], [1e7, -1e7, 0.25]];
    let scales = [1.0, 10.0, 1e3, 1e5, 1e7];
    while p.len() < n {
        let k = scales[p.len() % scales.len()];
        p.push([next(k), next(k), next(k)]);
    }
    p
}

fn eval<R: Real>(surface: &Surface, points: &[[f64; 3]]) -> Vec<R> {
    let env: Env<R> = Env::defaults(surface.tree());
    let batch = Batch::at_positions(points);
    let mut ws = Workspace::new();
    let col = surface.eval(&env, &batch, &mut ws);
    (0..points.len()).map(|i| col.get(0, i, points.len())).collect()
}

fn same_bits<R: Real>() {
    let pts = points(300);
    type Kernel<R> = fn(R, R, R) -> R;
    let cases: [(&str, Kernel<R>); 8] = [
        ("noise(P)", |x, y, z| noise::noise3(x, y, z)),
        ("unoise(P)", |x, y, z| noise::unoise3(x, y, z)),
        ("noise(P.x)", |x, _, _| noise::noise1(x)),
        ("noise(P.xy)", |x, y, _| noise::noise2(x, y)),
        ("noise(vec4(P, P.y))", |x, y, z| noise::noise4(x, y, z, y)),
        ("fbm(P)", |x, y, z| noise::fbm3(x, y, z, 6, R::TWO, R::HALF, None)),
        ("turbulence(P, 8, 1.9, 0.6)", |x, y, z| {
            noise::turbulence3(x, y, z, 8, R::from_f64(1.9), R::from_f64(0.6), None)
        }),
        ("fbm(vec4(P, P.z), 5)", |x, y, z| noise::fbm4(x, y, z, z, 5, R::TWO, R::HALF, None)),
    ];
    for (expr, kernel) in cases {
        let got = eval::<R>(&surface(expr), &pts);
        let mut nonzero = 0;
        for (p, g) in pts.iter().zip(&got) {
            let [x, y, z] = p.map(R::from_f64);
            let want = kernel(x, y, z);
            nonzero += (want.abs() > R::from_f64(0.05)) as usize;
            assert_eq!(g.to_f64().to_bits(), want.to_f64().to_bits(), "{expr} at {p:?}: {g} vs {want}");
        }
        assert!(nonzero > pts.len() / 4, "{expr}: {nonzero} values away from 0");
    }
}

#[test]
fn batched_noise_built_ins_equal_the_kernels_f32() {
    same_bits::<f32>();
}

#[test]
fn batched_noise_built_ins_equal_the_kernels_f64() {
    same_bits::<f64>();
}
