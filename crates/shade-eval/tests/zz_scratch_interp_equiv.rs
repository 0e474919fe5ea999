// TEMPORARY (h-bench): old vs new interpreter, bit for bit. Delete after use.
#[path = "../benches/native/mod.rs"]
mod native;
mod kernels {
    pub use shade_eval::kernels::*;
}
#[allow(dead_code, unused_imports, clippy::all)]
#[path = "/tmp/hb/interp.orig.rs"]
mod old;

use shade_eval::kernels::Real;
use shade_eval::textures::TextureCache;

fn run<R: Real>() {
    let examples = native::examples();
    let mut cache = TextureCache::new();
    let points = native::grid::<R>(1024);
    let mut checked = 0;
    for ex in &examples {
        let env = native::env::<R>(&ex.surface, &mut cache);
        let old_env = old::Env::<R> {
            params: env.params.clone(),
            textures: env.textures.iter().map(|t| old::SlotTextures { srgb: t.srgb.clone(), linear: t.linear.clone() }).collect(),
            projectors: env.projectors.clone(),
            lights: env.lights.iter().map(|l| old::Light { position: l.position, color: l.color }).collect(),
            ambient: env.ambient,
        };
        let old_surface = old::Surface::new(&ex.surface.tree().clone()).unwrap();
        for n in [1usize, 7, 64, 1024] {
            let mut ws = shade_eval::Workspace::new();
            let mut ows = old::Workspace::new();
            for chunk in points.chunks(n) {
                let mut b = shade_eval::Batch::new();
                let mut ob = old::Batch::new();
                for p in chunk {
                    b.push(p);
                    let q = old::ShadingPoint { p: p.p, po: p.po, n: p.n, ng: p.ng, uv: p.uv, t: p.t, b: p.b, i: p.i, time: p.time, dpdx: p.dpdx, dpdy: p.dpdy, duvdx: p.duvdx, duvdy: p.duvdy, dpdu: p.dpdu, dpdv: p.dpdv, visible: p.visible };
                    ob.push(&q);
                }
                let new = surface_eval(&ex.surface, &env, &b, &mut ws);
                let oc = old_surface.eval(&old_env, &ob, &mut ows);
                assert_eq!(new.0, oc.width, "{}", ex.name());
                assert_eq!(new.1, oc.uniform, "{}", ex.name());
                let nb: Vec<u64> = new.2.iter().map(|x| x.to_f64().to_bits()).collect();
                let obits: Vec<u64> = oc.data.iter().map(|x| x.to_f64().to_bits()).collect();
                assert_eq!(nb, obits, "{} batch {n}", ex.name());
                checked += 1;
            }
        }
    }
    eprintln!("{checked} batches identical");
}

fn surface_eval<R: Real>(s: &shade_eval::Surface, env: &shade_eval::Env<R>, b: &shade_eval::Batch<R>, ws: &mut shade_eval::Workspace<R>) -> (usize, bool, Vec<R>) {
    let c = s.eval(env, b, ws);
    (c.width, c.uniform, c.data.clone())
}

#[test]
fn same_f32() { run::<f32>(); }
#[test]
fn same_f64() { run::<f64>(); }
