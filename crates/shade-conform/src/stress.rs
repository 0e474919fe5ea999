//! Stress cases: the built-in grid, the example surfaces and stiff inputs
//! (where small input changes give large output changes), with the error
//! amplification of each: the error over the output change that rounding
//! every input by one f32 ulp makes ([`crate::builtins::CaseReport`]).
//!
//! Unlike the built-in grid, the stiff cases and the example surfaces take
//! f64 inputs that are not f32 numbers (`1e7 + 0.123456789`, rotated
//! frames, scaled points): the f32 and GPU runs get them rounded, as a
//! renderer would hand them over, so their error includes the inputs'
//! rounding, and the bound is `K sens + floor` with the floor stated per
//! case.

use std::path::Path;

use shade_eval::ShadingPoint;
use shade_eval::kernels::vec::{V2, V3};
use shade_eval::textures::{TextureCache, default_paths};
use shade_job::Runner;

use crate::builtins::{self, Case, CaseReport, Group, Inputs, measure};
use crate::points::frame_points;
use crate::{Lighting, Probe, SurfaceEnv};

type Pt = ShadingPoint<f64>;

/// One row of the stress table.
#[derive(Clone, Debug)]
pub struct Row {
    /// "built-in", "stiff" or "example".
    pub kind: &'static str,
    pub report: CaseReport,
}

/// Coordinates from 1 to 1e7, none an f32 number.
pub fn coordinates() -> Vec<f64> {
    (0..=7).map(|k| 10f64.powi(k) + 0.123456789 * (k as f64 + 1.0)).collect()
}

fn coordinate_points() -> Vec<Pt> {
    let mut out = Vec::new();
    for x in coordinates() {
        for (dy, dz) in [(0.3, 0.7), (-1.1, 0.05), (2.5, -3.25)] {
            out.push(Pt { p: V3::new(x, x * 0.5 + dy, dz), po: V3::new(x, dy, dz), ..Pt::default() });
        }
    }
    out
}

fn floor(v: f64) -> builtins::Own {
    std::sync::Arc::new(move |_: &Pt, _: usize, r: f64| v * r.abs().max(1.0))
}

fn case(name: &str, body: &str, width: usize, inputs: Inputs, floor_v: f64, source: &str) -> Case {
    Case {
        name: name.into(),
        body: body.into(),
        width,
        offset: 0,
        inputs,
        periodic: false,
        own: floor(floor_v),
        source: source.into(),
        sites: None,
    }
}

/// Scales the position (and its footprint and the uv) of a point.
fn scaled(p: &Pt, s: f64) -> Pt {
    Pt {
        p: p.p * s,
        po: p.po * s,
        uv: V2::new(p.uv.x * s, p.uv.y * s),
        dpdx: p.dpdx * s,
        dpdy: p.dpdy * s,
        duvdx: p.duvdx * s,
        duvdy: p.duvdy * s,
        dpdu: p.dpdu * s,
        dpdv: p.dpdv * s,
        ..*p
    }
}

/// Shading points for whole surfaces: the frames of [`frame_points`]
/// (normal, grazing and back-facing views; with and without footprint) at
/// scale 1, scaled by 1e-4 and by 1e4, and moved to the f32 integer limit
/// 2^23 + 0.5 and to 1e5 and 1e7.
pub fn surface_points() -> Vec<Pt> {
    let base: Vec<Pt> = frame_points().into_iter().step_by(3).collect();
    let mut out = Vec::new();
    for s in [1.0, 1e-4, 1e4] {
        out.extend(base.iter().map(|p| scaled(p, s)));
    }
    for x in [8388608.5, 1e5 + 0.3, 1e7 + 0.3] {
        out.extend(base.iter().take(8).map(|p| Pt {
            p: p.p + V3::new(x, 0.0, 0.0),
            po: p.po + V3::new(x, 0.0, 0.0),
            ..*p
        }));
    }
    out
}

fn unit(v: V3<f64>) -> V3<f64> {
    v * (1.0 / v.length())
}

/// Points where Phong's lobe is lit: the view direction is the mirror
/// direction of the first light (cos = 1), or off it by 1e-4, 3.5e-4 (the
/// smallest angle f32 resolves near cos = 1), 1e-3 and 1e-2 radians; at
/// grazing normals (the light 89.9 degrees off N) too.
pub fn phong_points() -> Vec<Pt> {
    let light = Lighting::default().lights[0].position;
    let mut out = Vec::new();
    for p in [V3::new(0.0, 0.0, 0.0), V3::new(0.5, -0.25, 0.125), V3::new(-1.5, 2.0, 0.3)] {
        let l = unit(light - p);
        let side = unit(l.cross(V3::new(0.0, 0.0, 1.0)) + V3::new(0.0, 1e-3, 0.0));
        for tilt in [0.5f64, 1.2, 1.5690509975429023] {
            // N turned away from l by `tilt` radians (the last: 89.9 degrees).
            let n = unit(l * tilt.cos() + side * tilt.sin());
            let r = n * (2.0 * n.dot(l)) - l;
            let axis = unit(r.cross(side));
            for delta in [0.0f64, 1e-4, 3.5e-4, 1e-3, 1e-2] {
                let v = unit(r * delta.cos() + axis * delta.sin());
                let t = unit(side - n * side.dot(n));
                out.push(Pt { p, po: p, n, ng: n, t, b: n.cross(t), i: v * -1.0, ..Pt::default() });
            }
        }
    }
    out
}

/// The stiff cases.
pub fn stiff_groups() -> Vec<Group> {
    let group = |name: &str, cases: Vec<Case>, points: Vec<Pt>| Group {
        name: name.into(),
        cases,
        points,
        params: String::new(),
        textures: Vec::new(),
        projectors: Vec::new(),
    };
    let sin_floor = 2f64.powi(-11) + 2e-5;
    let sin_src = "WGSL sin 2^-11 (on the reduced argument) + turbulence's 2e-5";
    let mut groups = vec![group(
        "marble, high gain",
        vec![
            case(
                "sin(1e4 x + turbulence(P))",
                "float s = sin(1e4 * P.x + turbulence(P, 6));\n    return emission(color(s, 0.0, 0.0));",
                1,
                Inputs::Args,
                sin_floor,
                sin_src,
            ),
            case(
                "sin(x + 1e4 turbulence(P))",
                "float s = sin(P.x + 1e4 * turbulence(P, 6));\n    return emission(color(s, 0.0, 0.0));",
                1,
                Inputs::Args,
                2f64.powi(-11) + 1e4 * 2e-5,
                "WGSL sin 2^-11 + 1e4 x turbulence's 2e-5",
            ),
        ],
        coordinate_points(),
    )];
    let mut fractal = Vec::new();
    for f in ["fbm", "turbulence"] {
        for oct in [40, 64] {
            fractal.push(case(
                &format!("{f}(P, {oct})"),
                &format!("float s = {f}(P, {oct});\n    return emission(color(s, 0.0, 0.0));"),
                1,
                Inputs::Args,
                2e-5,
                "sum of 0.5^i x noise's 1e-5 (kernels/noise.rs analysis)",
            ));
        }
    }
    fractal.push(case(
        "noise(P)",
        "float s = noise(P);\n    return emission(color(s, 0.0, 0.0));",
        1,
        Inputs::Args,
        1e-5,
        "kernels/noise.rs: 134 u of f32 arithmetic",
    ));
    groups.push(group("fbm and turbulence, 1 to 1e7", fractal, coordinate_points()));
    let mut phong = Vec::new();
    for q in ["10000.0", "1000000.0", "10000000.0"] {
        phong.push(case(
            &format!("phong q = {q}"),
            &format!("return phong(kd: color(0.2), ks: color(0.8), q: {q});"),
            3,
            Inputs::Frame,
            3e-5,
            "WGSL pow (3 + 2|q log2 c|) ULP while the lobe is above 2^-126: 3e-5 relative",
        ));
    }
    groups.push(group("Phong, large q, grazing", phong, phong_points()));
    groups
}

/// Floor of the example surfaces (relative above 1).
pub const EXAMPLE_FLOOR: f64 = 5e-3;

/// f32 error of a bump height built from a few noise calls (10 x noise's 1e-5).
pub const BUMP_EH: f64 = 1e-4;
/// Lipschitz constant of the examples' bump heights per unit of P
/// (`ridged(P * 6)`: 6 x 2 x noise's 8.5 = 102).
pub const BUMP_LH: f64 = 102.0;
/// Change of the examples' radiance over all normals: (kd + ks) sum L / r^2
/// with the two lights of the default lighting, at most 2.
pub const BUMP_RADIANCE: f64 = 2.0;

/// The `amount` of the first `bump` of a surface (a constant or a
/// parameter's value), if it has one.
fn bump_amount(tree: &shade_ir::ShadeTree, params: &[shade_ir::Constant]) -> Option<f64> {
    let e = shade_ir::deriv::expand(tree);
    e.nodes.iter().find_map(|n| match n {
        shade_ir::Node::Filtered(shade_ir::Op::Bump, args) => Some(match e.node(args[2]) {
            shade_ir::Node::Const(c) => c.as_f64().unwrap_or(1.0).abs(),
            shade_ir::Node::Param(k) => params.get(k.index()).and_then(|c| c.as_f64()).unwrap_or(1.0).abs(),
            _ => 1.0,
        }),
        _ => None,
    })
}

/// The example surfaces of `dir` (every `*.shade`), textures loaded.
pub fn example_probes(dir: &Path) -> Result<Vec<(Probe, Vec<Case>)>, String> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "shade"))
        .collect();
    files.sort();
    let mut cache = TextureCache::new();
    let mut out = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let checked = shade_check::check_source(&path.display().to_string(), &path, text, &mut shade_check::FsLoader);
        if checked.has_errors() {
            return Err(format!("{}: does not check", path.display()));
        }
        let program = checked.program;
        if program.surfaces.is_empty() {
            continue;
        }
        let mut envs = Vec::new();
        let mut cases = Vec::new();
        for t in &program.surfaces {
            let textures = cache.load_for(t, &default_paths(t)).map_err(|e| {
                format!(
                    "{}: {}: textures: {}",
                    path.display(),
                    t.name,
                    e.iter().map(|x| x.to_string()).collect::<Vec<_>>().join("; ")
                )
            })?;
            let projectors = t
                .projectors
                .iter()
                .map(|_| {
                    shade_eval::kernels::mapping::projector_matrix(
                        V3::new(0.0, 3.0, 6.0),
                        V3::new(0.0, 0.0, 0.0),
                        V3::new(0.0, 1.0, 0.0),
                        0.8,
                        1.0,
                    )
                })
                .collect();
            envs.push(SurfaceEnv { params: t.params.iter().map(|p| p.default).collect(), textures, projectors });
            let name = path.file_name().map(|f| f.to_string_lossy().to_string()).unwrap_or_default();
            let mut c = case(
                &format!("{name}: {}", t.name),
                "",
                3,
                Inputs::Frame,
                EXAMPLE_FLOOR,
                "WGSL sin/cos 2^-11 through a colour map of Lipschitz <= 4.5 and lighting <= 2, + pow's 3e-5: 5e-3",
            );
            if let Some(amount) = bump_amount(t, &envs.last().expect("pushed").params) {
                c.own = std::sync::Arc::new(move |p: &Pt, _: usize, r: f64| {
                    EXAMPLE_FLOOR * r.abs().max(1.0) + BUMP_RADIANCE * builtins::bump_err(p, BUMP_EH, BUMP_LH, amount)
                });
                c.source = format!(
                    "5e-3 as the others, + {BUMP_RADIANCE} x bump's f32 forward difference: amount (2 x {BUMP_EH:e} + \
                     {BUMP_LH} ulp(|P|)) / (h |dPdu|), at most 2"
                );
            }
            cases.push(c);
        }
        let label = path.display().to_string();
        out.push((Probe { label, program, envs, lighting: Lighting::default(), points: surface_points() }, cases));
    }
    Ok(out)
}

/// Runs everything: the built-in grid, the stiff cases and the examples.
pub fn run(examples: &Path, mut runner: Option<&mut dyn Runner>) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    let mut go = |probe: &Probe, cases: &[Case], kind: &'static str, runner: &mut Option<&mut dyn Runner>| {
        let r = match runner.as_mut() {
            Some(r) => measure(probe, cases, Some(&mut **r))?,
            None => measure(probe, cases, None)?,
        };
        rows.extend(r.into_iter().map(|report| Row { kind, report }));
        Ok::<(), String>(())
    };
    for g in builtins::groups() {
        go(&builtins::probe(&g)?, &g.cases, "built-in", &mut runner)?;
    }
    for g in stiff_groups() {
        go(&builtins::probe(&g)?, &g.cases, "stiff", &mut runner)?;
    }
    for (probe, cases) in example_probes(examples)? {
        go(&probe, &cases, "example", &mut runner)?;
    }
    Ok(rows)
}
