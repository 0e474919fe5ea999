//! The native shaders of the interpreter bench (`benches/native/`) compute
//! what the interpreter computes, so the bench's interpreter/native ratios
//! compare the same work.

#[path = "../benches/native/mod.rs"]
mod native;

use shade_eval::kernels::Real;
use shade_eval::textures::TextureCache;

fn agree<R: Real>(precision: &str) {
    let examples = native::examples();
    let mut cache = TextureCache::new();
    let points = native::grid::<R>(1024);
    for (name, shade) in native::natives::<R>() {
        let ex = native::example(&examples, name);
        let env = native::env::<R>(&ex.surface, &mut cache);
        for n in [1, 64, 1024] {
            let diff = native::max_difference(&ex.surface, &env, shade, &points, n);
            eprintln!("{name} {precision} batch {n}: max relative difference {diff:e}");
            assert!(diff <= native::tolerance::<R>(), "{name} {precision} batch {n}: differ by {diff:e}");
        }
    }
}

#[test]
fn native_shaders_agree_in_f32() {
    agree::<f32>("f32");
}

#[test]
fn native_shaders_agree_in_f64() {
    agree::<f64>("f64");
}
