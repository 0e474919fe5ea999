//! The interpreter and the native shaders of `benches/interp.rs` over the
//! same points, for counting instructions with callgrind: counts are the
//! same from run to run whatever else the machine is doing, where times on
//! a shared machine move by tens of percent.
//!
//!     cargo build --release -p shade-eval --example count
//!     valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!         target/release/examples/count marble f32 points 1 10
//!
//! Arguments: surface (an example's name), precision (`f32`, `f64`),
//! evaluator (`eval`: what `Surface::eval` picks, `points`, `columns`, or
//! `native`: the hand-written shader), batch size, and how many times to
//! shade the grid of 1024 points. Divide callgrind's total (less the count
//! of a run with 0 repetitions: loading and checking) by 1024 times the
//! repetitions for instructions per point.

#[path = "../benches/native/mod.rs"]
#[allow(dead_code)]
mod native;

use std::hint::black_box;

use shade_eval::kernels::Real;
use shade_eval::kernels::vec::V3;
use shade_eval::textures::TextureCache;
use shade_eval::{Env, Workspace};

fn run<R: Real>(name: &str, evaluator: &str, batch: usize, reps: usize) -> Result<(), String> {
    let examples = native::examples();
    let ex = examples.iter().find(|e| e.name() == name).ok_or(format!("no example surface `{name}`"))?;
    let env: Env<R> = native::env(&ex.surface, &mut TextureCache::new());
    let batches = native::batches(&native::grid::<R>(1024), batch.max(1));
    let natives = native::natives::<R>();
    let shade = natives.iter().find(|(n, _)| *n == name).map(|(_, f)| *f);
    let mut ws = Workspace::new();
    let mut out = vec![V3::splat(R::ZERO); batch.max(1)];
    for _ in 0..reps {
        for b in &batches {
            match evaluator {
                "eval" => drop(black_box(ex.surface.eval(&env, b, &mut ws))),
                "points" => drop(black_box(ex.surface.eval_points(&env, b, &mut ws))),
                "columns" => drop(black_box(ex.surface.eval_columns(&env, b, &mut ws))),
                "native" => {
                    let f = shade.ok_or(format!("`{name}` has no native shader"))?;
                    f(&env, b, &mut out[..b.len()]);
                    black_box(&out);
                }
                other => return Err(format!("unknown evaluator `{other}` (eval, points, columns, native)")),
            }
        }
    }
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [name, precision, evaluator, batch, reps] = args.as_slice() else {
        eprintln!("usage: count SURFACE f32|f64 eval|points|columns|native BATCH REPETITIONS");
        std::process::exit(2);
    };
    let (Ok(batch), Ok(reps)) = (batch.parse::<usize>(), reps.parse::<usize>()) else {
        eprintln!("count: BATCH and REPETITIONS are whole numbers");
        std::process::exit(2);
    };
    let result = match precision.as_str() {
        "f32" => run::<f32>(name, evaluator, batch, reps),
        "f64" => run::<f64>(name, evaluator, batch, reps),
        other => Err(format!("unknown precision `{other}` (f32, f64)")),
    };
    if let Err(e) = result {
        eprintln!("count: {e}");
        std::process::exit(1);
    }
}
