//! The band-limited forms (`--filter bandlimit`) on a WGSL implementation:
//! each smoothing rule of `shade_ir::bandlimit` (an expression of `P.x`,
//! band-limited by `shade_ir::deriv::expand_filtered`) at means and
//! deviations from none to huge, against the interpreter in f32 and f64.
//!
//! The deviation of `P.x` is `PIXEL_SD |dPdx|`, so a point with `dPdx =
//! (s / PIXEL_SD, 0, 0)` smooths over `N(P.x, s^2)`. The rules are nodes
//! of the shade tree like any other, so the GPU runs what the interpreter
//! runs; the bound on |GPU - f64| is [`BOUND`] plus the f32 interpreter's
//! own difference from f64 at the point.

use shade_eval::kernels::vec::V3;
use shade_ir::Filter;
use shade_ir::bandlimit::PIXEL_SD;
use shade_job::Runner;

use crate::extreme::{Shader, at, program};
use crate::{Lighting, Probe, SurfaceEnv, run_probe};

/// The expressions: one per rule (tests/bandlimit.rs of shade-eval checks
/// the same rules against numerical convolution).
pub const EXPRS: &[&str] = &[
    "sin(P.x)",
    "cos(P.x)",
    "exp(P.x)",
    "erf(P.x)",
    "erfc(P.x)",
    "abs(P.x)",
    "step(0.2, P.x)",
    "P.x < 0.5 ? 1.0 : 0.25",
    "max(P.x, 0.3)",
    "min(P.x, 0.3)",
    "clamp(P.x, -0.5, 1.0)",
    "saturate(P.x)",
    "fract(P.x)",
    "floor(P.x)",
    "ceil(P.x)",
    "mod(P.x, 0.7)",
    "step(0.3, fract(P.x))",
    "step(0.075, fract(P.x) * 0.25)",
    "smoothstep(0.0, 1.0, P.x)",
    "spline(P.x, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0)",
    "log(abs(P.x) + 1.0)",
    "sqrt(abs(P.x))",
    "noise(P * 3.0)",
    "0.5 + 0.5 * sin(40.0 * P.x + 6.0 * turbulence(P * 4.0, 6))",
];

/// Means of `P.x` and deviations `s` (0 is the plain operation).
pub const MEANS: &[f64] = &[-1.3, 0.0, 0.3, 0.95, 2.5, 1e3];
pub const SDS: &[f64] = &[0.0, 0.01, 0.1, 0.3, 1.0, 3.0, 1e3];

/// Allowed |GPU - f64| beyond the f32 interpreter's own |f32 - f64|,
/// relative to `1 + |value|`: WGSL's `sin` and `cos` are only absolute
/// 2^-11 on [-pi, pi], and a rule calls several (the measured worst on
/// lavapipe and Tint is in docs/accuracy.md).
pub const BOUND: f64 = 2.0 * 4.8828125e-4;

/// One rule's worst differences over the grid.
#[derive(Clone, Debug)]
pub struct Row {
    pub expr: &'static str,
    pub points: usize,
    pub f32_err: f64,
    pub gpu_err: Option<f64>,
    /// Worst (|GPU - f64| - |f32 - f64|) / (1 + |f64|) against [`BOUND`].
    pub gpu_excess: Option<f64>,
    pub nonfinite: usize,
}

impl Row {
    pub fn ok(&self) -> bool {
        self.nonfinite == 0 && self.gpu_excess.is_none_or(|e| e <= BOUND)
    }
}

/// The grid's shading points.
pub fn points() -> Vec<shade_eval::ShadingPoint<f64>> {
    let mut out = Vec::new();
    for m in MEANS {
        for s in SDS {
            let mut p = at(*m, 0.25, 0.5);
            p.dpdx = V3::new(s / PIXEL_SD, 0.0, 0.0);
            out.push(p);
        }
    }
    out
}

/// Runs every rule on the interpreter and, given one, the runner.
pub fn run(mut runner: Option<&mut dyn Runner>) -> Result<Vec<Row>, String> {
    let (mut prog, _) = program(&Shader::Exprs(EXPRS), std::path::Path::new("."))?;
    for t in &mut prog.surfaces {
        *t = shade_ir::deriv::expand_filtered(t, Filter::Bandlimit);
    }
    let envs = prog
        .surfaces
        .iter()
        .map(|t| SurfaceEnv {
            params: t.params.iter().map(|p| p.default).collect(),
            textures: Vec::new(),
            projectors: Vec::new(),
        })
        .collect();
    let pts = points();
    let probe = Probe {
        label: "band-limited rules".into(),
        program: prog,
        envs,
        lighting: Lighting { lights: Vec::new(), ambient: V3::splat(0.0) },
        points: pts.clone(),
    };
    let res = match runner.as_mut() {
        Some(r) => run_probe(&probe, Some(&mut **r))?,
        None => run_probe(&probe, None)?,
    };
    let mut rows = Vec::new();
    for (k, expr) in EXPRS.iter().enumerate() {
        let (mut f32_err, mut gpu_err, mut excess, mut nonfinite) = (0.0f64, None::<f64>, None::<f64>, 0);
        for i in 0..pts.len() {
            let (a, b) = (res.f64[k][i][0], res.f32[k][i][0]);
            if !b.is_finite() {
                nonfinite += 1;
            }
            let own = (a - b).abs();
            f32_err = f32_err.max(own);
            if let (Some(g), Some(f)) = (&res.gpu, &res.gpu_flags) {
                let v = g[k][i][0];
                if f[k][i] & 1 != 0 || !v.is_finite() {
                    nonfinite += 1;
                }
                let e = (v - a).abs();
                gpu_err = Some(gpu_err.map_or(e, |w| w.max(e)));
                let x = (e - own).max(0.0) / (1.0 + a.abs());
                excess = Some(excess.map_or(x, |w| w.max(x)));
            }
        }
        rows.push(Row { expr, points: pts.len(), f32_err, gpu_err, gpu_excess: excess, nonfinite });
    }
    Ok(rows)
}

/// The table docs/accuracy.md holds (titled `who`).
pub fn table(rows: &[Row], who: &str) -> String {
    let mut s =
        format!("| rule (band-limited) | points | max \\|f32 - f64\\| | max \\|{who} - f64\\| | excess / bound |\n");
    s.push_str("|---|---|---|---|---|\n");
    for r in rows {
        s.push_str(&format!(
            "| `{}` | {} | {:.1e} | {} | {} |\n",
            r.expr.replace('|', "\\|"),
            r.points,
            r.f32_err,
            r.gpu_err.map_or("-".into(), |e| format!("{e:.1e}")),
            r.gpu_excess.map_or("-".into(), |e| format!("{:.3}", e / BOUND)),
        ));
    }
    s
}
