//! The interpreter against the native shaders of `benches/interp.rs`,
//! timed in alternation: one pass of the interpreter over the grid of 1024
//! points, then one pass of the native shader over the same points, and
//! again, for many rounds. Both see the same load, round by round, so the
//! ratio of the two is far steadier on a shared machine than criterion's
//! one benchmark after the other.
//!
//!     cargo run --release -p shade-eval --example interleave -- [SURFACE ...] [--batch N] [--rounds R] [--evaluator E]
//!
//! Defaults: marble, checkerboard and bricks; batch 1; 300 rounds; the
//! evaluator `Surface::eval` picks (`--evaluator points` or `columns`
//! forces one, to place `POINT_BELOW`). For each surface and precision it
//! prints the fastest pass of each (ns a point), the ratio of the two
//! fastest, and the quartiles of the per-round ratios.

#[path = "../benches/native/mod.rs"]
#[allow(dead_code)]
mod native;

use std::hint::black_box;
use std::time::Instant;

use shade_eval::kernels::Real;
use shade_eval::kernels::vec::V3;
use shade_eval::textures::TextureCache;
use shade_eval::{Env, Workspace};

const GRID: usize = 1024;

fn run<R: Real>(name: &str, precision: &str, batch: usize, rounds: usize, evaluator: &str) -> Result<(), String> {
    let examples = native::examples();
    let ex = examples.iter().find(|e| e.name() == name).ok_or(format!("no example surface `{name}`"))?;
    let natives = native::natives::<R>();
    let shade =
        natives.iter().find(|(n, _)| *n == name).map(|(_, f)| *f).ok_or(format!("`{name}` has no native shader"))?;
    let env: Env<R> = native::env(&ex.surface, &mut TextureCache::new());
    let batches = native::batches(&native::grid::<R>(GRID), batch);
    let mut ws = Workspace::new();
    let mut out = vec![V3::splat(R::ZERO); batch];
    let mut interp = || {
        let t = Instant::now();
        for b in &batches {
            black_box(match evaluator {
                "points" => ex.surface.eval_points(&env, black_box(b), &mut ws),
                "columns" => ex.surface.eval_columns(&env, black_box(b), &mut ws),
                _ => ex.surface.eval(&env, black_box(b), &mut ws),
            });
        }
        t.elapsed().as_secs_f64()
    };
    let mut native = || {
        let t = Instant::now();
        for b in &batches {
            shade(&env, black_box(b), &mut out[..b.len()]);
            black_box(&out);
        }
        t.elapsed().as_secs_f64()
    };
    for _ in 0..5 {
        interp();
        native();
    }
    let (mut best_i, mut best_n, mut ratios) = (f64::MAX, f64::MAX, Vec::with_capacity(rounds));
    for _ in 0..rounds {
        let (i, n) = (interp(), native());
        best_i = best_i.min(i);
        best_n = best_n.min(n);
        ratios.push(i / n);
    }
    ratios.sort_by(f64::total_cmp);
    let q = |f: f64| ratios[((ratios.len() - 1) as f64 * f).round() as usize];
    let ns = |s: f64| s * 1e9 / GRID as f64;
    println!(
        "{name:<13} {precision} batch {batch:<4} {evaluator:<7} interp {:7.1} ns  native {:7.1} ns  ratio of fastest {:.3}  per round {:.3} / {:.3} / {:.3} (quartiles)",
        ns(best_i),
        ns(best_n),
        best_i / best_n,
        q(0.25),
        q(0.5),
        q(0.75)
    );
    Ok(())
}

fn main() {
    let mut names = Vec::new();
    let (mut batch, mut rounds, mut evaluator) = (1usize, 300usize, String::from("eval"));
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut number = |what: &str| -> usize {
            match args.next().and_then(|v| v.parse().ok()) {
                Some(n) if n > 0 => n,
                _ => {
                    eprintln!("interleave: {what} takes a positive whole number");
                    std::process::exit(2);
                }
            }
        };
        match a.as_str() {
            "--batch" => batch = number("--batch"),
            "--rounds" => rounds = number("--rounds"),
            "--evaluator" => match args.next() {
                Some(e) if ["eval", "points", "columns"].contains(&e.as_str()) => evaluator = e,
                _ => {
                    eprintln!("interleave: --evaluator takes eval, points or columns");
                    std::process::exit(2);
                }
            },
            _ => names.push(a),
        }
    }
    if names.is_empty() {
        names = ["marble", "checkerboard", "bricks"].map(String::from).to_vec();
    }
    for name in &names {
        for result in
            [run::<f32>(name, "f32", batch, rounds, &evaluator), run::<f64>(name, "f64", batch, rounds, &evaluator)]
        {
            if let Err(e) = result {
                eprintln!("interleave: {e}");
                std::process::exit(1);
            }
        }
    }
}
