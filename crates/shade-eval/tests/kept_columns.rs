//! A `Workspace` keeps the columns that depend on parameters only from
//! one batch to the next of the same surface with the same values. Shared
//! between every example surface, with parameter values changed between
//! batches and batch sizes varied, it gives bit for bit what a fresh
//! workspace gives.

#[path = "../benches/native/mod.rs"]
mod native;

use shade_eval::kernels::Real;
use shade_eval::textures::TextureCache;
use shade_eval::{Env, Workspace};

fn check<R: Real>() {
    let examples = native::examples();
    let mut cache = TextureCache::new();
    let points = native::grid::<R>(64);
    let envs: Vec<[Env<R>; 2]> = examples
        .iter()
        .map(|ex| {
            let e = native::env::<R>(&ex.surface, &mut cache);
            let m = native::moved(&e);
            [e, m]
        })
        .collect();
    let mut shared = Workspace::new();
    let mut runs = 0;
    for round in 0..3 {
        for n in [1, 7, 1, 64] {
            let batches = native::batches(&points, n);
            for (k, ex) in examples.iter().enumerate() {
                // The same surface batch after batch, its values changed
                // every other batch (and, between surfaces, another one).
                for (b, batch) in batches.iter().take(4).enumerate() {
                    let env = &envs[k][(round + b / 2) % 2];
                    let got = ex.surface.eval(env, batch, &mut shared).clone();
                    let want = ex.surface.eval(env, batch, &mut Workspace::new()).clone();
                    assert_eq!(got.width, want.width, "{}", ex.file);
                    for c in 0..want.width {
                        for i in 0..batch.len() {
                            let (a, b) = (got.get(c, i, batch.len()), want.get(c, i, batch.len()));
                            assert!(
                                a.to_f64().to_bits() == b.to_f64().to_bits(),
                                "{} batch {n} round {round}: {a} against {b}",
                                ex.file
                            );
                        }
                    }
                    runs += 1;
                }
            }
        }
    }
    assert!(runs > 100, "{runs}");
}

#[test]
fn kept_columns_give_what_a_fresh_workspace_gives_f32() {
    check::<f32>();
}

#[test]
fn kept_columns_give_what_a_fresh_workspace_gives_f64() {
    check::<f64>();
}
