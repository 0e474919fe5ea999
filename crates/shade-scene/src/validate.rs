//! Checking every number of a scene where it is written: lengths of
//! points and colours, finiteness, ranges, degenerate directions. Every
//! problem is reported, at its key's line and column, before anything is
//! built from the numbers; the loader only converts values that passed.

use shade_diag::{Diagnostic, FileId, Span};
use toml::Spanned;

use crate::codes;
use crate::schema::{Num, Nums, SceneFile};

/// The largest image side a scene may ask for.
pub const MAX_RESOLUTION: i64 = 16384;

struct V {
    file: FileId,
    diags: Vec<Diagnostic>,
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// Any finite numbers.
    Point,
    /// Finite, not all zero.
    Direction,
    /// Finite and not negative.
    Colour,
}

impl V {
    fn bad(&mut self, at: std::ops::Range<usize>, msg: String, label: impl Into<String>) {
        self.diags.push(Diagnostic::error(codes::BAD_VALUE, msg).with_primary(Span::new(self.file, at), label));
    }

    fn nums(&mut self, key: &str, v: &Nums, kind: Kind) -> bool {
        let xs = v.get_ref();
        if xs.len() != 3 {
            self.bad(v.span(), format!("`{key}` must be 3 numbers, found {}", xs.len()), "write `[x, y, z]`");
            return false;
        }
        if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
            self.bad(v.span(), format!("`{key}` must be finite"), format!("{x} is not a finite number"));
            return false;
        }
        match kind {
            Kind::Colour if xs.iter().any(|x| *x < 0.0) => {
                self.bad(v.span(), format!("`{key}` must not be negative"), "a colour or intensity is 0 or more");
                false
            }
            Kind::Direction if xs.iter().all(|x| *x == 0.0) => {
                self.bad(v.span(), format!("`{key}` must not be zero"), "a direction needs a length");
                false
            }
            _ => true,
        }
    }

    fn opt(&mut self, key: &str, v: &Option<Nums>, kind: Kind) -> bool {
        v.as_ref().is_none_or(|v| self.nums(key, v, kind))
    }

    /// A finite number in `lo..hi` (open at an end given as `open_*`).
    fn num(&mut self, key: &str, v: &Num, lo: f64, hi: f64, open_lo: bool, open_hi: bool) -> bool {
        let x = *v.get_ref();
        let ok = x.is_finite() && (if open_lo { x > lo } else { x >= lo }) && (if open_hi { x < hi } else { x <= hi });
        if !ok {
            let range = match (hi.is_finite(), open_lo) {
                (false, true) => format!("above {lo}"),
                (false, false) => format!("{lo} or more"),
                (true, _) => format!("between {lo} and {hi}{}", if open_lo || open_hi { " (exclusive)" } else { "" }),
            };
            self.bad(v.span(), format!("`{key}` must be {range}"), format!("{key} = {x}"));
        }
        ok
    }

    fn opt_num(&mut self, key: &str, v: &Option<Num>, lo: f64, open_lo: bool) -> bool {
        v.as_ref().is_none_or(|v| self.num(key, v, lo, f64::INFINITY, open_lo, false))
    }
}

/// The three numbers of `v` (which passed validation).
pub fn get3(v: &Nums) -> [f64; 3] {
    let x = v.get_ref();
    [0, 1, 2].map(|k| x.get(k).copied().unwrap_or(0.0))
}

/// `a - b` is not zero and not parallel to `up` (both passed validation).
fn frame_ok(from: &Nums, to: &Nums, up: &Nums) -> Result<(), &'static str> {
    let (a, b, u) = (get3(from), get3(to), get3(up));
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let scale = d.iter().chain(u.iter()).fold(0.0f64, |m, x| m.max(x.abs()));
    if d.iter().all(|x| *x == 0.0) || !d.iter().all(|x| x.is_finite()) {
        return Err("looks at its own position");
    }
    let (d, u) = (d.map(|x| x / scale), u.map(|x| x / scale));
    let c = [d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2], d[0] * u[1] - d[1] * u[0]];
    let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if len(c) <= 1e-12 * len(d) * len(u) {
        return Err("has `up` parallel to the direction it looks in");
    }
    Ok(())
}

/// Every problem with the numbers of `scene`, in source order.
pub fn check_numbers(scene: &SceneFile, file: FileId) -> Vec<Diagnostic> {
    let mut v = V { file, diags: Vec::new() };
    let cam = &scene.camera;
    let ok = v.nums("position", &cam.position, Kind::Point)
        & v.nums("look_at", &cam.look_at, Kind::Point)
        & v.nums("up", &cam.up, Kind::Direction);
    if ok {
        if let Err(why) = frame_ok(&cam.position, &cam.look_at, &cam.up) {
            v.bad(cam.look_at.span(), format!("the camera {why}"), "change `look_at` or `up`");
        }
    }
    v.num("fov", &cam.fov, 0.0, 180.0, true, true);
    let res = cam.resolution.get_ref();
    if res.len() != 2 || res.iter().any(|r| !(1..=MAX_RESOLUTION).contains(r)) {
        v.bad(
            cam.resolution.span(),
            format!("`resolution` must be [width, height], each from 1 to {MAX_RESOLUTION}"),
            format!("found {res:?}"),
        );
    }
    v.opt("background", &cam.background, Kind::Colour);
    v.opt("ambient", &scene.ambient, Kind::Colour);
    if let Some(root) = &scene.root {
        let p = std::path::Path::new(root.get_ref());
        if p.is_absolute() || p.has_root() {
            v.diags.push(
                Diagnostic::error(codes::PATH_OUTSIDE_ROOT, "`root` must be a path relative to the scene")
                    .with_primary(Span::new(file, root.span()), "an absolute path")
                    .with_help("write it relative to the scene's folder, e.g. `root = \"..\"`, or pass `--root DIR`"),
            );
        }
    }
    for l in &scene.lights {
        v.nums("position", &l.position, Kind::Point);
        v.nums("color", &l.color, Kind::Colour);
        v.num("intensity", &l.intensity, 0.0, f64::INFINITY, false, false);
    }
    for p in &scene.projectors {
        let ok = v.nums("position", &p.position, Kind::Point)
            & v.nums("target", &p.target, Kind::Point)
            & v.nums("up", &p.up, Kind::Direction);
        if ok {
            if let Err(why) = frame_ok(&p.position, &p.target, &p.up) {
                v.bad(p.target.span(), format!("the projector {why}"), "change `target` or `up`");
            }
        }
        v.num("fov", &p.fov, 0.0, 180.0, true, true);
        v.num("aspect", &p.aspect, 0.0, f64::INFINITY, true, false);
    }
    for o in &scene.objects {
        let o = o.get_ref();
        v.opt("center", &o.center, Kind::Point);
        v.opt_num("radius", &o.radius, 0.0, true);
        v.opt("point", &o.point, Kind::Point);
        v.opt("normal", &o.normal, Kind::Direction);
        v.opt_num("uv_scale", &o.uv_scale, 0.0, true);
        v.opt("corner", &o.corner, Kind::Point);
        let eu = v.opt("edge_u", &o.edge_u, Kind::Direction);
        let ev = v.opt("edge_v", &o.edge_v, Kind::Direction);
        if let (true, true, Some(a), Some(b)) = (eu, ev, &o.edge_u, &o.edge_v) {
            let zero = Spanned::new(0..0, vec![0.0; 3]);
            if frame_ok(&zero, a, b).is_err() {
                v.bad(b.span(), "a quad's `edge_u` and `edge_v` are parallel".into(), "the quad has no area");
            }
        }
        v.opt("min", &o.min, Kind::Point);
        v.opt("max", &o.max, Kind::Point);
        v.opt("translate", &o.translate, Kind::Point);
        v.opt_num("scale", &o.scale, 0.0, true);
    }
    v.diags.sort_by_key(|d| d.primary_span().map(|s| (s.start, s.end)));
    v.diags
}
