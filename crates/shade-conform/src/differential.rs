//! Differential testing of generated programs ([`crate::corpus`]) on every
//! executor:
//!
//! - **folding against run time**: the program with every global written
//!   as a literal (so the checker folds what it can) gives, at the point
//!   with those values, the same bits as the program itself, in f32 and in
//!   f64;
//! - **specialized against unspecialized**: the tree specialized for its
//!   defaults gives the same bits as the plain tree, in f32 and in f64, at
//!   every point;
//! - **f32 against f64** and **each WGSL runner against f64** (lavapipe
//!   through wgpu, Tint in a browser, or any other [`Runner`]): within the
//!   bound of [`crate::builtins`] (`K sens + own`, see its documentation),
//!   with `own` = [`OWN_REL`] x max(1, |f64|), and no NaN or Inf anywhere.
//!
//! A batch of programs shares one imported module of generated functions
//! and one job per runner. Every disagreement is a [`Finding`] that names
//! the seed and holds the program, so it can be replayed.

use std::collections::BTreeSet;
use std::sync::Arc;

use shade_eval::kernels::Real;
use shade_eval::kernels::mapping::projector_matrix;
use shade_eval::kernels::vec::{V2, V3};
use shade_eval::{Batch, Env, ShadingPoint, SlotTextures, Surface, Workspace};
use shade_ir::builtins::{Lowering, table};
use shade_ir::{Program, ShadeTree};
use shade_job::Runner;

use crate::builtins::{Case, Inputs, measure, test_texture};
use crate::corpus::{ConstPoint, Gen, LibraryLoader, checked_library};
use crate::{Lighting, Probe, SurfaceEnv};

/// Parameter blocks and textures of one job: wgpu's default limits per
/// shader stage (12 uniform buffers, 16 sampled textures) less the scene's.
const MAX_UNIFORMS: usize = 9;
const MAX_SLOTS: usize = 12;

/// The generated programs' own error, relative to max(1, |f64 value|),
/// on top of `K sens`: WGSL's `sin`/`cos` are within 2^-11 absolute, and a
/// generated program scales such a value by its literals (up to 8) and
/// lights it (lighting <= 2): 8 x 2 x 2^-11 = 7.8e-3.
pub const OWN_REL: f64 = 8.0 * 2.0 / 2048.0;

/// How much to run.
#[derive(Clone, Debug)]
pub struct Config {
    /// Programs that check clean, at least.
    pub programs: usize,
    /// The first seed; seeds run consecutively.
    pub first_seed: u64,
    /// Programs per batch (one module, one job per runner).
    pub batch: usize,
    /// Shading points per program.
    pub points: usize,
    /// Print each batch as it starts on a runner.
    pub verbose: bool,
}

impl Default for Config {
    fn default() -> Self {
        Config { programs: 200, first_seed: 0, batch: 1, points: 64, verbose: false }
    }
}

/// One disagreement.
#[derive(Clone, Debug)]
pub struct Finding {
    pub seed: u64,
    /// "checker", "fold", "specialize", "f32" or a runner's name.
    pub check: String,
    pub detail: String,
    /// The program and the module it imports.
    pub program: String,
    pub library: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "seed {} ({}): {}\n--- program\n{}--- {}\n{}",
            self.seed,
            self.check,
            self.detail,
            self.program,
            crate::corpus::LIBRARY,
            self.library
        )
    }
}

/// What a run did and found.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    /// Programs generated, and how many the checker rejected (a fold to a
    /// non-finite value, a documented restriction).
    pub generated: usize,
    pub rejected: usize,
    /// Programs compared on every executor.
    pub programs: usize,
    /// Constant forms compared, and how many of them the checker folded
    /// (a smaller tree than the program's).
    pub folds: usize,
    pub folded_whole: usize,
    /// Specialized trees compared.
    pub specialized: usize,
    /// Largest error over its bound: f32, then each runner by name.
    pub f32_ratio: f64,
    pub runner_ratio: Vec<(String, f64)>,
    /// Points compared per executor, and those outside the compared domain
    /// ([`RANGE`]).
    pub points: usize,
    pub out_of_range: usize,
    /// Built-in names called by some compared program, and those never called.
    pub called: BTreeSet<&'static str>,
    pub never_called: BTreeSet<&'static str>,
    pub findings: Vec<Finding>,
}

/// Shading points on a sphere seen from (0, 0, 4), with a footprint like a
/// 64-pixel render's and a time per point.
pub fn points(n: usize) -> Vec<ShadingPoint<f64>> {
    let side = (n as f64).sqrt().ceil() as usize;
    (0..n)
        .map(|k| {
            let (a, b) = ((k % side) as f64 + 0.5, (k / side) as f64 + 0.5);
            let theta = std::f64::consts::PI * b / side as f64;
            let phi = 2.0 * std::f64::consts::PI * a / side as f64;
            let radius = 1.0 + 0.37 * (k % 3) as f64;
            let v = V3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
            let d = V3::new(v.x * radius, v.y * radius, v.z * radius - 4.0);
            let t = V3::new(phi.cos(), 0.0, -phi.sin());
            let bt = v.cross(t);
            let h = 1.0 / 64.0;
            ShadingPoint {
                p: v * radius,
                po: v,
                n: v,
                ng: v,
                uv: V2::new(a / side as f64, 1.0 - b / side as f64),
                t,
                b: bt,
                i: d * (1.0 / d.length()),
                time: 0.125 * (k % 5) as f64,
                dpdx: t * h,
                dpdy: bt * h,
                duvdx: V2::new(h / 6.3, 0.0),
                duvdy: V2::new(0.0, h / 3.1),
                dpdu: t * 6.28,
                dpdv: bt * 3.14,
                visible: u64::MAX,
            }
        })
        .collect()
}

fn env_for(tree: &ShadeTree) -> SurfaceEnv {
    let tex = Arc::new(test_texture());
    let slot = SlotTextures { srgb: Some(tex.clone()), linear: Some(tex) };
    let m = projector_matrix(V3::new(0.0, 3.0, 6.0), V3::new(0.0, 0.0, 0.0), V3::new(0.0, 1.0, 0.0), 0.8, 1.0);
    SurfaceEnv {
        params: tree.params.iter().map(|p| p.default).collect(),
        textures: vec![slot; tree.textures.len()],
        projectors: vec![m; tree.projectors.len()],
    }
}

/// The interpreter's values of `tree` at `points`, as bits, in precision R,
/// and per point the largest magnitude of any intermediate value.
fn eval_bits<R: Real>(
    tree: &ShadeTree,
    env: &SurfaceEnv,
    points: &[ShadingPoint<f64>],
) -> Result<(Vec<[u64; 3]>, Vec<f64>), String> {
    let surface = Surface::new(tree).map_err(|e| format!("{}: {e}", tree.name))?;
    let lighting = Lighting::default();
    let r3 = |v: V3<f64>| V3::new(R::from_f64(v.x), R::from_f64(v.y), R::from_f64(v.z));
    let env: Env<R> = Env {
        params: env.params.clone(),
        textures: env.textures.clone(),
        projectors: env.projectors.iter().map(|m| m.map(|r| r.map(R::from_f64))).collect(),
        lights: lighting
            .lights
            .iter()
            .map(|l| shade_eval::Light { position: r3(l.position), color: r3(l.color) })
            .collect(),
        ambient: r3(lighting.ambient),
    };
    let mut batch = Batch::new();
    for p in points {
        batch.push(&p.convert::<R>());
    }
    let n = points.len();
    // The point program must give the column interpreter's bits.
    let mut ws = Workspace::new();
    let col = surface.eval_points(&env, &batch, &mut ws);
    let by_point: Vec<[u64; 3]> = (0..n).map(|i| [0, 1, 2].map(|c| canonical(col.get(c, i, n).to_f64()))).collect();
    let mut ws = Workspace::new();
    let col = surface.eval_columns(&env, &batch, &mut ws);
    let values: Vec<[u64; 3]> = (0..n).map(|i| [0, 1, 2].map(|c| canonical(col.get(c, i, n).to_f64()))).collect();
    if let Some(d) = first_difference(&by_point, &values) {
        return Err(format!("{}: the point program and the column interpreter differ: {d}", tree.name));
    }
    let range = (0..n).map(|i| ws.max_abs_at(i, n).to_f64()).collect();
    Ok((values, range))
}

fn bits<R: Real>(tree: &ShadeTree, env: &SurfaceEnv, points: &[ShadingPoint<f64>]) -> Result<Vec<[u64; 3]>, String> {
    Ok(eval_bits::<R>(tree, env, points)?.0)
}

/// Bits of a value, with every NaN the same.
fn canonical(x: f64) -> u64 {
    if x.is_nan() { f64::NAN.to_bits() } else { x.to_bits() }
}

fn first_difference(a: &[[u64; 3]], b: &[[u64; 3]]) -> Option<String> {
    a.iter().zip(b).enumerate().find_map(|(i, (x, y))| {
        (x != y).then(|| {
            let v = |w: &[u64; 3]| w.map(f64::from_bits);
            format!("point {i}: {:?} against {:?}", v(x), v(y))
        })
    })
}

/// Relative size of one perturbation: 16 f32 ulps (2^-20), so that the
/// sum over the sites, times `K_SENS`, covers WGSL's few-ulp operations and
/// a discontinuity (`floor`, `step`, a checker edge, a select) within 16
/// ulps of an intermediate value.
pub const SITE_REL: f64 = 1.0 / 1048576.0;

/// The compared domain: points where every intermediate value of the f64
/// evaluation is at most 2^60 in magnitude. Beyond it an f32 product or sum
/// can leave the f32 range, where the language saturates each operation
/// (and WGSL leaves overflow undefined) while f64 carries on, so the
/// executors need not agree; such points get an infinite bound (only NaN
/// and Inf are still checked) and are counted in [`Summary::out_of_range`].
pub const RANGE: f64 = 1152921504606846976.0;

/// Per point and component: the sum over the program's perturbation sites
/// of the largest change of its f64 value when that one intermediate value
/// is scaled by 1 +- [`SITE_REL`].
fn site_sensitivity(
    table: &[shade_ir::builtins::Overload],
    fns: &[crate::corpus::LibFn],
    lib: &str,
    seed: u64,
    name: &str,
    pts: &[ShadingPoint<f64>],
) -> Result<Arc<Vec<[f64; 3]>>, String> {
    let mut g = Gen::new(table, seed).with_library(fns).calling(seed as usize).perturbing();
    let text = g.program(name);
    let checked = shade_check::check_source(
        &format!("{name}.shade"),
        std::path::Path::new(&format!("{name}.shade")),
        text,
        &mut LibraryLoader::new(lib),
    );
    let mut total = vec![[0.0f64; 3]; pts.len()];
    if checked.has_errors() {
        // Not every perturbed form checks (a perturbation parameter where a
        // constant is required); then only the inputs' sensitivity counts.
        return Ok(Arc::new(total));
    }
    let tree = &checked.program.surfaces[0];
    let env = env_for(tree);
    let value = |env: &SurfaceEnv| -> Result<Vec<[f64; 3]>, String> {
        Ok(bits::<f64>(tree, env, pts)?.iter().map(|v| v.map(f64::from_bits)).collect())
    };
    let base = value(&env)?;
    // Outside the compared domain: an intermediate value beyond RANGE.
    let (_, range) = eval_bits::<f64>(tree, &env, pts)?;
    for (i, m) in range.iter().enumerate() {
        if !(*m <= RANGE) {
            total[i] = [f64::INFINITY; 3];
        }
    }
    for q in g.site_names() {
        let Some(k) = tree.params.iter().position(|p| p.name == q) else { continue };
        let mut best = vec![[0.0f64; 3]; pts.len()];
        for dir in [1.0, -1.0] {
            let mut e = env.clone();
            e.params[k] = shade_ir::Constant::Float(dir * SITE_REL);
            for (i, v) in value(&e)?.iter().enumerate() {
                for c in 0..3 {
                    let d = (v[c] - base[i][c]).abs();
                    best[i][c] = best[i][c].max(if d.is_nan() { f64::INFINITY } else { d });
                }
            }
        }
        for i in 0..pts.len() {
            for c in 0..3 {
                total[i][c] += best[i][c];
            }
        }
    }
    Ok(Arc::new(total))
}

/// Runs the programs of `config` on the interpreter (f32 and f64, folded,
/// specialized) and on every runner.
pub fn run(config: &Config, runners: &mut [(&str, &mut dyn Runner)]) -> Result<Summary, String> {
    let table = table();
    let mut summary =
        Summary { runner_ratio: runners.iter().map(|(n, _)| (n.to_string(), 0.0)).collect(), ..Summary::default() };
    // f32 numbers, so that every executor reads the very inputs of the f64 reference.
    let pts: Vec<ShadingPoint<f64>> = points(config.points).iter().map(|p| crate::to_f64(&crate::to_f32(p))).collect();
    let mut seed = config.first_seed;
    let mut batch_index = 0u64;
    // A program that did not fit the previous job's binding limits.
    let mut carried: (Vec<ShadeTree>, Vec<(u64, String, String)>, Vec<Arc<Vec<[f64; 3]>>>) =
        (Vec::new(), Vec::new(), Vec::new());
    while summary.programs < config.programs {
        if summary.generated > 4 * config.programs + 100 {
            return Err(format!("only {} of {} generated programs check clean", summary.programs, summary.generated));
        }
        let (lib, fns) = checked_library(table, config.first_seed.wrapping_add(batch_index));
        batch_index += 1;
        let mut trees: Vec<ShadeTree> = std::mem::take(&mut carried.0);
        let mut texts: Vec<(u64, String, String)> = std::mem::take(&mut carried.1);
        let mut site_sens: Vec<Arc<Vec<[f64; 3]>>> = std::mem::take(&mut carried.2);
        let (mut uniforms, mut slots) = (0, 0);
        for t in &trees {
            uniforms += usize::from(!t.params.is_empty());
            slots += t.textures.len();
        }
        while trees.len() < config.batch.max(1) && summary.programs + trees.len() < config.programs {
            let name = format!("g{seed}");
            let text = Gen::new(table, seed).with_library(&fns).calling(seed as usize).program(&name);
            let this_seed = seed;
            seed += 1;
            summary.generated += 1;
            let finding = |check: &str, detail: String| Finding {
                seed: this_seed,
                check: check.into(),
                detail,
                program: text.clone(),
                library: lib.clone(),
            };
            let checked = shade_check::check_source(
                &format!("{name}.shade"),
                std::path::Path::new(&format!("{name}.shade")),
                text.clone(),
                &mut LibraryLoader::new(&lib),
            );
            if checked.has_errors() {
                let report = shade_diag::render(&checked.diagnostics, &checked.sources, false);
                if report.contains("internal compiler error") {
                    summary.findings.push(finding("checker", report));
                }
                summary.rejected += 1;
                continue;
            }
            let tree = checked.program.surfaces[0].clone();
            let env = env_for(&tree);
            for (k, o) in table.iter().enumerate() {
                if o.lowering != Lowering::Internal && text.contains(&format!("{}(", o.name)) {
                    summary.called.insert(table[k].name);
                }
            }

            // Specialized for its defaults: the same bits everywhere.
            match shade_opt::specialize(&tree, &shade_opt::Specialization::all_defaults(&tree)) {
                Ok((special, _)) => {
                    summary.specialized += 1;
                    for (precision, a, b) in [
                        ("f32", bits::<f32>(&tree, &env, &pts)?, bits::<f32>(&special, &env, &pts)?),
                        ("f64", bits::<f64>(&tree, &env, &pts)?, bits::<f64>(&special, &env, &pts)?),
                    ] {
                        if let Some(d) = first_difference(&a, &b) {
                            summary
                                .findings
                                .push(finding("specialize", format!("{precision}: plain {d} (specialized)")));
                        }
                    }
                }
                Err(d) if d.iter().all(|d| d.code.0 == "E0701") => {}
                Err(d) => {
                    let m: Vec<String> = d.iter().map(|d| format!("{}: {}", d.code.0, d.message)).collect();
                    summary.findings.push(finding("specialize", m.join("; ")));
                }
            }

            // The constant form folds to the run-time bits.
            let cp = ConstPoint::new(this_seed);
            let constant = Gen::new(table, this_seed)
                .with_library(&fns)
                .calling(this_seed as usize)
                .constant_globals(cp)
                .program(&name);
            let folded = shade_check::check_source(
                &format!("{name}.shade"),
                std::path::Path::new(&format!("{name}.shade")),
                constant.clone(),
                &mut LibraryLoader::new(&lib),
            );
            if !folded.has_errors() {
                summary.folds += 1;
                let ftree = &folded.program.surfaces[0];
                if ftree.nodes.len() < tree.nodes.len() {
                    summary.folded_whole += 1;
                }
                let at = [cp.point()];
                for (precision, a, b) in [
                    ("f32", bits::<f32>(&tree, &env, &at)?, bits::<f32>(ftree, &env_for(ftree), &at)?),
                    ("f64", bits::<f64>(&tree, &env, &at)?, bits::<f64>(ftree, &env_for(ftree), &at)?),
                ] {
                    if let Some(d) = first_difference(&a, &b) {
                        let mut f = finding("fold", format!("{precision}: run time {d} (folded)"));
                        f.detail.push_str(&format!("\n--- constant form\n{constant}"));
                        summary.findings.push(f);
                    }
                }
            }
            // A job has at most MAX_UNIFORMS parameter blocks and MAX_SLOTS
            // textures (wgpu's default limits per shader stage, with room
            // for the scene's own).
            let (u, t) = (usize::from(!tree.params.is_empty()), tree.textures.len());
            if !trees.is_empty() && (uniforms + u > MAX_UNIFORMS || slots + t > MAX_SLOTS) {
                let sites = site_sensitivity(table, &fns, &lib, this_seed, &name, &pts)?;
                summary.out_of_range += sites.iter().filter(|v| v[0].is_infinite()).count();
                carried = (vec![tree], vec![(this_seed, text, lib.clone())], vec![sites]);
                break;
            }
            uniforms += u;
            slots += t;
            let sites = site_sensitivity(table, &fns, &lib, this_seed, &name, &pts)?;
            summary.out_of_range += sites.iter().filter(|v| v[0].is_infinite()).count();
            texts.push((this_seed, text, lib.clone()));
            site_sens.push(sites);
            trees.push(tree);
        }
        if trees.is_empty() {
            continue;
        }
        summary.programs += trees.len();
        summary.points += trees.len() * pts.len();
        let envs = trees.iter().map(env_for).collect();
        let probe = Probe {
            label: format!("generated programs from seed {}", texts[0].0),
            program: Program { surfaces: trees },
            envs,
            lighting: Lighting::default(),
            points: pts.clone(),
        };
        let cases: Vec<Case> = texts
            .iter()
            .zip(&site_sens)
            .map(|((s, _, _), sites)| Case {
                name: format!("g{s}"),
                body: String::new(),
                width: 3,
                offset: 0,
                inputs: Inputs::All,
                periodic: false,
                own: Arc::new(|_: &ShadingPoint<f64>, _: usize, r: f64| OWN_REL * r.abs().max(1.0)),
                source: "generated program".into(),
                sites: Some(sites.clone()),
            })
            .collect();
        let record = |reports: Vec<crate::builtins::CaseReport>, who: Option<usize>, summary: &mut Summary| {
            for (r, (s, text, lib)) in reports.iter().zip(&texts) {
                let (ratio, nonfinite) = match who {
                    None => (r.f32_ratio, r.f32_nonfinite),
                    Some(_) => (r.gpu_ratio.unwrap_or(0.0), r.gpu_nonfinite),
                };
                let name = match who {
                    None => "f32".to_string(),
                    Some(k) => summary.runner_ratio[k].0.clone(),
                };
                match who {
                    None => summary.f32_ratio = summary.f32_ratio.max(ratio),
                    Some(k) => summary.runner_ratio[k].1 = summary.runner_ratio[k].1.max(ratio),
                }
                if !(ratio <= 1.0) || nonfinite > 0 {
                    summary.findings.push(Finding {
                        seed: *s,
                        check: name,
                        detail: format!("error/bound {ratio:.3}, {nonfinite} NaN/Inf; worst {}", r.worst),
                        program: text.clone(),
                        library: lib.clone(),
                    });
                }
            }
        };
        record(measure(&probe, &cases, None)?, None, &mut summary);
        for (k, (name, runner)) in runners.iter_mut().enumerate() {
            if config.verbose {
                eprintln!("{}: {} programs on {name}", probe.label, texts.len());
            }
            record(measure(&probe, &cases, Some(&mut **runner))?, Some(k), &mut summary);
        }
    }
    summary.never_called = table
        .iter()
        .filter(|o| o.lowering != Lowering::Internal && !summary.called.contains(o.name))
        .map(|o| o.name)
        .collect();
    Ok(summary)
}
