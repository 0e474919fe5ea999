//! The point program (small batches, `Surface::shade_point`) gives bit for
//! bit what the column interpreter gives: on every example surface, plain
//! and band-limited (whose trees use most built-ins), in f32 and f64, at
//! the default parameter values and at moved ones, over points with
//! footprints, and in a workspace shared with the column interpreter
//! (whose kept columns the point program must not spoil). The random
//! programs of `shade-conform`'s differential test
//! check the same on every program they generate.

#[path = "../benches/native/mod.rs"]
mod native;

use shade_eval::kernels::Real;
use shade_eval::textures::TextureCache;
use shade_eval::{Surface, Workspace};
use shade_ir::Filter;

fn bits<R: Real>(x: R) -> u64 {
    let x = x.to_f64();
    if x.is_nan() { f64::NAN.to_bits() } else { x.to_bits() }
}

fn check<R: Real>() {
    let examples = native::examples();
    let mut cache = TextureCache::new();
    // Points with the footprints of a 64-pixel render, and the same points
    // with footprints 1000 times as large (octaves and filters cut).
    let mut points = native::grid::<R>(96);
    for p in points.clone() {
        let k = R::from_f64(1000.0);
        points.push(shade_eval::ShadingPoint { dpdx: p.dpdx * k, dpdy: p.dpdy * k, ..p });
    }
    let n = points.len();
    let batch = &native::batches(&points, n)[0];
    let mut compared = 0;
    let mut shared = Workspace::new();
    for ex in &examples {
        for filter in [Filter::Footprint, Filter::Bandlimit] {
            let surface = Surface::with_filter(ex.surface.tree(), filter).expect("verified");
            let base = native::env::<R>(&surface, &mut cache);
            for env in [base.clone(), native::moved(&base)] {
                let want = surface.eval_columns(&env, batch, &mut Workspace::new()).clone();
                // Columns kept in the shared workspace, then the point program
                // on 3 points over it, then the columns again with those kept.
                surface.eval_columns(&env, batch, &mut shared);
                surface.eval_points(&env, &native::batches(&points[..3], 3)[0], &mut shared);
                let again = surface.eval_columns(&env, batch, &mut shared).clone();
                let got = surface.eval_points(&env, batch, &mut shared).clone();
                assert_eq!(got.width, want.width, "{}", ex.file);
                for i in 0..n {
                    let one = surface.shade_point_in(&env, &points[i], &mut shared);
                    for c in 0..want.width {
                        let w = want.get(c, i, n);
                        let what = || format!("{} ({filter:?}) point {i} component {c}: column {w}", ex.file);
                        assert_eq!(bits(got.get(c, i, n)), bits(w), "{}, point program {}", what(), got.get(c, i, n));
                        assert_eq!(bits(one[c]), bits(w), "{}, shade_point {}", what(), one[c]);
                        let a = again.get(c, i, n);
                        assert_eq!(bits(a), bits(w), "{}, columns after the point program {}", what(), a);
                        compared += 1;
                    }
                }
            }
        }
    }
    assert!(compared > 10_000, "{compared}");
}

#[test]
fn point_program_matches_columns_f32() {
    check::<f32>();
}

#[test]
fn point_program_matches_columns_f64() {
    check::<f64>();
}
