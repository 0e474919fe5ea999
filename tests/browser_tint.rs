//! A second WGSL implementation: headless Chromium's WebGPU (Dawn, with Tint
//! as its compiler, on SwiftShader where there is no GPU), through
//! shade-browser.
//!
//! - every module emitted for the examples (each surface alone, plain and
//!   specialized for its defaults, with each entry kind), for the programs
//!   of tests/data/wgsl, and for the corpus that calls every built-in
//!   overload, compiles on Tint without an error (warnings are printed);
//! - every example surface, compiled with a compute entry point, runs over
//!   256 shading points and agrees with the f32 interpreter within a bound
//!   set by the WGSL accuracy rules for the built-ins its code calls.
//!
//! Both skip, with a message naming the Debian package, where Chromium is
//! missing, unless SHADEC_REQUIRE_GPU is set.

use std::path::Path;

use shade_browser::{BrowserRunner, MessageKind};
use shade_eval::kernels::Real;
use shade_eval::kernels::mapping::projector_matrix;
use shade_eval::kernels::vec::{V2, V3};
use shade_eval::textures::{TextureCache, default_paths};
use shade_eval::{Batch, Env, Light, ShadingPoint, Surface, Workspace};
use shade_ir::{Program, ShadeTree};
use shade_job::{Job, Level, Resource as JobResource, ResourceKind, Runner, Texture as JobTexture};
use shade_wgsl::{Entry, Options, Resource, Target};

use crate::common::{check_path, check_text, rendered, shade_files};

const ENTRIES: [Entry; 3] = [Entry::None, Entry::Compute, Entry::Fragment];

/// The browser, or `None` after a loud message where it is missing and not required.
fn browser() -> Option<BrowserRunner> {
    match BrowserRunner::launch() {
        Ok(b) => {
            eprintln!("WGSL implementation: {}", b.describe());
            Some(b)
        }
        Err(e) if e.is_missing() && !shade_job::gpu_required() => {
            eprintln!("SKIPPED (headless Chromium's WebGPU is not available): {e}");
            None
        }
        Err(e) => panic!("{e}"),
    }
}

fn program(path: &Path) -> Program {
    let checked = check_path(path);
    assert!(!checked.has_errors(), "{}:\n{}", path.display(), rendered(&checked));
    checked.program
}

/// The tree specialized for its defaults; `None` (with a message) where a
/// fold would not be finite (E0701), which is the user's error, not Tint's.
fn specialized(tree: &ShadeTree) -> Option<ShadeTree> {
    let spec = shade_opt::Specialization::all_defaults(tree);
    match shade_opt::specialize(tree, &spec) {
        Ok((t, _)) => Some(t),
        Err(d) => {
            let msgs: Vec<String> = d.iter().map(|d| format!("{}: {}", d.code.0, d.message)).collect();
            eprintln!("{}: not specialized: {}", tree.name, msgs.join("; "));
            None
        }
    }
}

fn compile(program: &Program, surfaces: Option<Vec<String>>, entry: Entry) -> shade_wgsl::Output {
    let options = Options { surfaces, target: Target::Wgsl, entry, ..Default::default() };
    shade_wgsl::compile(program, &options).unwrap_or_else(|e| panic!("{e}"))
}

fn text(out: &shade_wgsl::Output) -> String {
    out.code.text().expect("WGSL is text").to_string()
}

/// Every module this test sends to Tint, with a name for messages.
fn modules() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for path in shade_files("examples/shaders") {
        let p = program(&path);
        let file = path.file_name().unwrap().to_string_lossy().to_string();
        for tree in &p.surfaces {
            let one = Program { surfaces: vec![tree.clone()] };
            let special = specialized(tree).expect("every example specializes for its defaults");
            let special = Program { surfaces: vec![special] };
            for entry in ENTRIES {
                out.push((format!("{file} {} {}", tree.name, entry.name()), text(&compile(&one, None, entry))));
                out.push((
                    format!("{file} {} specialized {}", tree.name, entry.name()),
                    text(&compile(&special, None, entry)),
                ));
            }
        }
    }
    for path in shade_files("tests/data/wgsl") {
        let p = program(&path);
        let file = path.file_name().unwrap().to_string_lossy().to_string();
        let special: Option<Vec<ShadeTree>> = p.surfaces.iter().map(specialized).collect();
        for entry in ENTRIES {
            out.push((format!("tests/data/wgsl/{file} {}", entry.name()), text(&compile(&p, None, entry))));
            if let Some(surfaces) = &special {
                let special = Program { surfaces: surfaces.clone() };
                out.push((
                    format!("tests/data/wgsl/{file} specialized {}", entry.name()),
                    text(&compile(&special, None, entry)),
                ));
            }
        }
    }
    let corpus = check_text(&crate::wgsl::corpus());
    assert!(!corpus.has_errors(), "{}", rendered(&corpus));
    for entry in ENTRIES {
        out.push((format!("built-in corpus {}", entry.name()), text(&compile(&corpus.program, None, entry))));
    }
    out
}

#[test]
fn every_emitted_module_compiles_on_tint() {
    let modules = modules();
    let Some(mut browser) = browser() else { return };
    let start = std::time::Instant::now();
    let texts: Vec<&str> = modules.iter().map(|(_, t)| t.as_str()).collect();
    let infos = browser.compilation_infos(&texts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(infos.len(), modules.len());
    let mut errors = Vec::new();
    let (mut warnings, mut notes) = (0, 0);
    for ((name, code), messages) in modules.iter().zip(&infos) {
        for m in messages {
            let line = code.lines().nth(m.line.saturating_sub(1) as usize).unwrap_or("").trim();
            let report = format!("{name}: {m}\n    {line}");
            match m.kind {
                MessageKind::Error => errors.push(report),
                MessageKind::Warning => {
                    warnings += 1;
                    eprintln!("Tint warning: {report}");
                }
                MessageKind::Info => notes += 1,
            }
        }
    }
    let bytes: usize = texts.iter().map(|t| t.len()).sum();
    eprintln!(
        "Tint: {} modules ({} KiB of WGSL) in {:.2} s: {} errors, {warnings} warnings, {notes} info messages",
        modules.len(),
        bytes / 1024,
        start.elapsed().as_secs_f64(),
        errors.len()
    );
    assert!(modules.len() >= 14 * 6, "only {} modules", modules.len());
    assert!(errors.is_empty(), "Tint rejects emitted WGSL:\n{}", errors.join("\n"));
}

/// 256 points on a unit sphere seen from the eye at (0, 0, 4), with a
/// footprint like a 64-pixel render's.
fn points<R: Real>(n: usize) -> Vec<ShadingPoint<R>> {
    let side = (n as f64).sqrt().ceil() as usize;
    let eye = [0.0, 0.0, 4.0];
    (0..n)
        .map(|k| {
            let (a, b) = ((k % side) as f64 + 0.5, (k / side) as f64 + 0.5);
            let theta = std::f64::consts::PI * b / side as f64;
            let phi = 2.0 * std::f64::consts::PI * a / side as f64;
            let p = [theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos()];
            let d = [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let r = |x: f64| R::from_f64(x);
            let v = V3::new(r(p[0]), r(p[1]), r(p[2]));
            let t = V3::new(r(phi.cos()), r(0.0), r(-phi.sin()));
            let b3 = v.cross(t);
            let h = 1.0 / 64.0;
            ShadingPoint {
                p: v,
                po: v * r(0.5),
                n: v,
                ng: v,
                uv: V2::new(r(a / side as f64), r(1.0 - b / side as f64)),
                t,
                b: b3,
                i: V3::new(r(d[0] / len), r(d[1] / len), r(d[2] / len)),
                time: r(0.25),
                dpdx: t * r(h),
                dpdy: b3 * r(h),
                duvdx: V2::new(r(h / 6.3), r(0.0)),
                duvdy: V2::new(r(0.0), r(h / 3.1)),
                dpdu: t * r(6.28),
                dpdv: b3 * r(3.14),
                visible: u64::MAX,
            }
        })
        .collect()
}

const LIGHT_POSITION: [f32; 3] = [3.0, 4.0, 5.0];
const LIGHT_COLOR: f32 = 30.0;
const AMBIENT: f32 = 0.05;

/// The interpreter's environment for a tree (textures from their default
/// files, every projector the same matrix, one light).
fn env(tree: &ShadeTree, cache: &mut TextureCache) -> Env<f32> {
    let mut env: Env<f32> = Env::defaults(tree);
    env.textures = cache.load_for(tree, &default_paths(tree)).unwrap_or_else(|e| {
        panic!("{}: textures: {}", tree.name, e.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", "))
    });
    let m = projector_matrix(V3::new(0.0, 0.0, 4.0), V3::splat(0.0), V3::new(0.0, 1.0, 0.0), 0.6, 1.0);
    env.projectors = vec![m; tree.projectors.len()];
    let [x, y, z] = LIGHT_POSITION;
    env.lights.push(Light { position: V3::new(x, y, z), color: V3::splat(LIGHT_COLOR) });
    env.ambient = V3::splat(AMBIENT);
    env
}

/// A compute job for the one surface of `program`, with the same
/// environment and points as `env` and `points`.
fn job(program: &Program, env: &Env<f32>, points: &[ShadingPoint<f32>]) -> Job {
    let out = compile(program, None, Entry::Compute);
    let s = &out.surfaces[0];
    let mut resources = Vec::new();
    for b in &out.bindings {
        let kind = match &b.resource {
            Resource::Scene => {
                let mut bytes = shade_job::f32_bytes(&[AMBIENT; 3]);
                bytes.extend(1u32.to_le_bytes());
                bytes.extend(shade_job::f32_bytes(&[0.0, 0.0, 4.0, 0.25]));
                ResourceKind::Uniform(bytes)
            }
            Resource::Lights => {
                let [x, y, z] = LIGHT_POSITION;
                let data = shade_job::f32_bytes(&[x, y, z, 0.0, LIGHT_COLOR, LIGHT_COLOR, LIGHT_COLOR, 0.0]);
                ResourceKind::Storage { data, read_only: true }
            }
            Resource::Projectors(names) => {
                let m = env.projectors.first().copied().expect("a projector");
                let row_major: Vec<f32> = m.iter().flatten().copied().collect();
                ResourceKind::Uniform(names.iter().flat_map(|_| shade_job::f32_bytes(&row_major)).collect())
            }
            Resource::PermTable => ResourceKind::Uniform(shade_wgsl::perm_table_bytes()),
            Resource::ParamBlocks { .. } => panic!("the default layout has a block per surface"),
            Resource::Params { size, .. } => {
                let mut bytes = vec![0u8; *size as usize];
                for p in &s.params {
                    for (k, v) in p.default.iter().enumerate() {
                        let word = match p.wgsl_type {
                            "u32" => (*v as u32).to_le_bytes(),
                            "i32" => (*v as i32).to_le_bytes(),
                            _ => (*v as f32).to_le_bytes(),
                        };
                        let at = p.offset as usize + 4 * k;
                        bytes[at..at + 4].copy_from_slice(&word);
                    }
                }
                ResourceKind::Uniform(bytes)
            }
            Resource::Texture { slot, linear, .. } => {
                let slot = &env.textures[*slot];
                let t = if *linear { &slot.linear } else { &slot.srgb };
                let t = t.as_ref().expect("the texture is loaded");
                let levels = (0..t.level_count())
                    .map(|k| {
                        let l = t.level(k);
                        Level { width: l.width as u32, height: l.height as u32, texels: l.texels.clone() }
                    })
                    .collect();
                ResourceKind::Texture(JobTexture { levels })
            }
            Resource::Inputs => ResourceKind::Storage { data: shade_conform::input_bytes(points), read_only: true },
            Resource::Outputs => ResourceKind::Storage { data: vec![0; 16 * points.len()], read_only: false },
        };
        resources.push(JobResource { group: b.group, binding: b.binding, kind });
    }
    Job {
        label: s.name.clone(),
        wgsl: text(&out),
        entry_point: s.entry_point.clone().expect("a compute entry point"),
        resources,
        workgroups: [(points.len() as u32).div_ceil(64), 1, 1],
    }
}

/// WGSL built-ins whose f32 accuracy is an absolute or ULP bound rather
/// than correct rounding (numerics notes, WGSL "Floating Point Accuracy").
const APPROXIMATE: [&str; 8] = ["sin(", "cos(", "exp(", "exp2(", "log(", "log2(", "pow(", "atan2("];

/// The error allowed for a module, absolute, times `1 + |cpu|`, from WGSL's
/// f32 accuracy rules for what the module calls (docs/accuracy.md):
///
/// - `+ - *` are correctly rounded, `/` is within 2.5 ULP, `inverseSqrt`
///   2 ULP; every module also calls Phong's lobe `exp(q log(1 - h))`
///   (`log` absolute 2^-21 on [0.5, 2] and 3 ULP elsewhere, `exp`
///   3 + 2|x| ULP, exponents below -87 give 0). With the examples' largest
///   exponent, q = 250, the exponent is off by at most 250 * 2^-21 = 1.2e-4
///   and `exp` adds (3 + 2 * 87) ULP = 1.1e-5 of a lobe below 1: 2e-4 with
///   the arithmetic's rounding.
/// - `sin` and `cos` are within 2^-11 absolute (on the reduced argument);
///   marble's stripe `0.5 + 0.5 sin` feeds a colour spline whose slope is
///   below 4, lit by at most 30 / r^2 < 1: 4 * 2^-11 covers one such error
///   with a factor 2 to spare.
/// - `atan2` is within 4096 ULP; of an angle up to pi that is 9.8e-4 rad,
///   which moves a spherical or cylindrical lookup by up to
///   9.8e-4 / pi * width texels; with texels in [0, 1] (colours, or normals
///   decoded to [-1, 1] and divided by 2) and bilinear filtering, the
///   looked-up value moves by at most that many texel steps, times 2.
fn bound(approximate: &[&str], widest_texture: usize) -> f64 {
    let mut b = 2e-4;
    if approximate.iter().any(|f| *f == "sin(" || *f == "cos(") {
        b += 4.0 * 2f64.powi(-11);
    }
    if approximate.contains(&"atan2(") {
        b += 2.0 * 4096.0 * 2f64.powi(-22) / std::f64::consts::PI * widest_texture as f64;
    }
    b
}

fn calls(wgsl: &str, builtin: &str) -> bool {
    wgsl.match_indices(builtin)
        .any(|(i, _)| i == 0 || !wgsl.as_bytes()[i - 1].is_ascii_alphanumeric() && wgsl.as_bytes()[i - 1] != b'_')
}

#[test]
fn example_surfaces_run_on_webgpu_like_the_interpreter() {
    let Some(mut browser) = browser() else { return };
    let points = points::<f32>(256);
    let mut cache = TextureCache::new();
    let mut failures = Vec::new();
    let mut ran = 0;
    let start = std::time::Instant::now();
    for path in shade_files("examples/shaders") {
        let p = program(&path);
        for tree in &p.surfaces {
            let special = specialized(tree).expect("every example specializes for its defaults");
            for (variant, tree) in [("plain", tree.clone()), ("specialized", special)] {
                let env = env(&tree, &mut cache);
                let surface = Surface::new(&tree).expect("verifies");
                let mut batch = Batch::new();
                for pt in &points {
                    batch.push(pt);
                }
                let mut ws = Workspace::new();
                let col = surface.eval(&env, &batch, &mut ws).clone();
                let one = Program { surfaces: vec![tree.clone()] };
                let job = job(&one, &env, &points);
                let out = browser.run(&job).unwrap_or_else(|e| panic!("{} ({variant}): {e}", tree.name));
                let gpu = shade_job::bytes_f32(&out[0]);
                assert_eq!(gpu.len(), 4 * points.len());
                let approximate: Vec<&str> = APPROXIMATE.iter().copied().filter(|b| calls(&job.wgsl, b)).collect();
                let widest = env
                    .textures
                    .iter()
                    .flat_map(|t| [&t.srgb, &t.linear])
                    .flatten()
                    .map(|t| t.width())
                    .max()
                    .unwrap_or(1);
                let absolute = bound(&approximate, widest);
                let mut worst = (0.0f64, 0usize, 0usize);
                let mut over = 0;
                for i in 0..points.len() {
                    for c in 0..3 {
                        let cpu = f64::from(col.get(c, i, points.len()));
                        let g = f64::from(gpu[4 * i + c]);
                        let err = (g - cpu).abs();
                        let bound = absolute * (1.0 + cpu.abs());
                        if !(err <= bound) {
                            over += 1;
                        }
                        if !(err <= worst.0) {
                            worst = (err, i, c);
                        }
                    }
                    assert_eq!(gpu[4 * i + 3], 1.0, "{}: w of point {i}", tree.name);
                }
                let (err, i, c) = worst;
                eprintln!(
                    "{:<16} {:<11} max |gpu - cpu| {err:.3e} (point {i}, component {c}; bound {absolute:.1e} x (1 + |cpu|); calls {})",
                    tree.name,
                    variant,
                    if approximate.is_empty() {
                        "none of sin/cos/exp/log/pow/atan2".to_string()
                    } else {
                        approximate.join(" ").replace('(', "")
                    }
                );
                if over > 0 {
                    failures
                        .push(format!("{} ({variant}): {over} components over the bound, worst {err:e}", tree.name));
                }
                ran += 1;
            }
        }
    }
    eprintln!(
        "{ran} jobs of {} points in {:.2} s on {}",
        points.len(),
        start.elapsed().as_secs_f64(),
        browser.describe()
    );
    assert!(ran >= 2 * 14, "only {ran} jobs ran");
    assert!(failures.is_empty(), "WebGPU and the interpreter disagree:\n{}", failures.join("\n"));
}

/// The per-built-in grid of tests/gpu_builtins.rs (every overload, the
/// extreme cases of the numerics notes) on Tint, against the f64
/// interpreter with the same bounds (docs/accuracy.md, "Built-ins on
/// Tint"). NaN and Inf are flagged in the shader through `bitcast<u32>`.
#[test]
fn builtins_on_tint_against_f64() {
    let Some(mut browser) = browser() else { return };
    let start = std::time::Instant::now();
    let rows = shade_conform::builtins::run_all(Some(&mut browser)).expect("grid runs");
    println!("| built-in | points | max error (Tint) | error / bound | NaN/Inf |");
    println!("|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| `{}` | {} | {} | {} | {} |",
            r.name.replace('|', "\\|"),
            r.points,
            r.gpu_err.map_or("-".into(), |e| format!("{e:.1e}")),
            r.gpu_ratio.map_or("-".into(), |g| format!("{g:.2}")),
            r.gpu_nonfinite
        );
    }
    eprintln!("{} overloads in {:.1} s on {}", rows.len(), start.elapsed().as_secs_f64(), browser.describe());
    assert!(rows.len() > 150, "{} cases", rows.len());
    assert!(rows.iter().all(|r| r.gpu_err.is_some()), "every case ran on Tint");
    let bad: Vec<String> = rows
        .iter()
        .filter(|r| !r.ok())
        .map(|r| {
            format!("{}: error/bound {:?} at {}; NaN/Inf on Tint {}", r.name, r.gpu_ratio, r.worst, r.gpu_nonfinite)
        })
        .collect();
    assert!(bad.is_empty(), "bounds broken on Tint:\n{}", bad.join("\n"));
}

/// Open findings on Tint (docs/reliability.md, "Open findings"): (case,
/// sub-case, worst |Tint - f64| / bound as printed); see
/// tests/gpu_extreme.rs.
const EXTREME_KNOWN: &[(u32, &str, &str)] = &[];

/// The extreme cases of the numerics notes (shade_conform::extreme) on
/// Tint, with the checks and bounds of tests/gpu_extreme.rs
/// (docs/accuracy.md, "Extreme cases on the GPU").
#[test]
fn extreme_cases_on_tint_against_f64() {
    let Some(mut browser) = browser() else { return };
    crate::gpu_extreme::check_on(&mut browser, "Tint", EXTREME_KNOWN);
}

/// The band-limited rules on Tint, with the checks of
/// tests/gpu_extreme.rs (docs/accuracy.md, "Band-limiting on the GPU").
#[test]
fn band_limited_rules_on_tint_against_f64() {
    let Some(mut browser) = browser() else { return };
    crate::gpu_extreme::check_band_on(&mut browser, "Tint");
}
