//! Writes the example meshes of `examples/meshes/`: small, triangulated
//! Wavefront OBJ files with uvs (`vt`) and normals (`vn`), the same bytes on
//! every run.
//!
//!     cargo run -p shade-render --example make_meshes [OUT_DIR]
//!
//! * `can.obj`: a capped cylinder, the can of `examples/scenes/cylindrical.toml`.
//!   Radius 0.55, from y = -1 to y = 1, its axis the y axis. The side has
//!   u around (u = atan2(x, z) / 2π + 0.5, as `cylindrical` and the sphere
//!   have it; the seam at -z is split so that u runs from 0 to 1) and v up
//!   (0 at the bottom, 1 at the top); each cap has its own planar uv,
//!   (x, z) mapped to [0, 1]² (u along +x; v along -z on the top and +z on
//!   the bottom, so both read right-handed from outside).
//! * `torus.obj`: a torus about the y axis, major radius 1, minor radius
//!   0.4, centred on the origin; u around the ring (the same way as the
//!   can), v around the tube: 0 (and 1) on the inner equator, 0.25 at the
//!   bottom, 0.5 on the outer equator, 0.75 on top, so that v runs up the
//!   outside as it does on the can and on a sphere. Both meshes have
//!   right-handed uv frames: dP/du x dP/dv points out of the surface, so
//!   tangent-space normal maps are not mirrored.
//! * `low_sphere.obj`: a unit sphere of 24 x 12 latitude-longitude quads
//!   (the pole rows triangles), uv as on the renderer's sphere (u around as
//!   on the can, v = 0 at -y and 1 at +y), normals the unit directions: the
//!   simple mesh of `examples/scenes/bake.toml`.
//! * `bumpy_sphere.obj`: the detailed mesh of that scene: a unit sphere of
//!   128 x 64 quads displaced along its normal by a sum of six sine waves
//!   (a smooth stand-in for noise, amplitude up to 0.072), the seam and
//!   poles shared, positions only (no `vt`, no `vn`): its normals are the
//!   area-weighted face normals that the renderer computes, the same in the
//!   render and in the bake.
//!
//! Every file is read back with `tobj` (as the renderer reads it) and
//! checked before the program says it is done.

use std::f64::consts::TAU;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One vertex: position, uv, normal.
#[derive(Clone, Copy)]
struct Vertex {
    p: [f64; 3],
    uv: [f64; 2],
    n: [f64; 3],
}

#[derive(Default)]
struct Obj {
    vertices: Vec<Vertex>,
    triangles: Vec<[u32; 3]>,
}

impl Obj {
    fn vertex(&mut self, p: [f64; 3], uv: [f64; 2], n: [f64; 3]) -> u32 {
        self.vertices.push(Vertex { p, uv, n });
        (self.vertices.len() - 1) as u32
    }

    /// Two triangles a-b-c, a-c-d of the quad a b c d (counter-clockwise
    /// seen from outside).
    fn quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        self.triangles.push([a, b, c]);
        self.triangles.push([a, c, d]);
    }

    /// OBJ text: one `v`, `vt`, `vn` per vertex and faces `f i/i/i ...`
    /// (1-based, the three indices equal).
    fn to_obj(&self, header: &str) -> String {
        let mut s = String::new();
        for line in header.lines() {
            let _ = writeln!(s, "# {line}");
        }
        let _ = writeln!(s, "# {} vertices, {} triangles", self.vertices.len(), self.triangles.len());
        let _ = writeln!(s, "o {}", header.lines().next().unwrap_or("mesh").split(':').next().unwrap_or("mesh"));
        for v in &self.vertices {
            let _ = writeln!(s, "v {} {} {}", num(v.p[0]), num(v.p[1]), num(v.p[2]));
        }
        for v in &self.vertices {
            let _ = writeln!(s, "vt {} {}", num(v.uv[0]), num(v.uv[1]));
        }
        for v in &self.vertices {
            let _ = writeln!(s, "vn {} {} {}", num(v.n[0]), num(v.n[1]), num(v.n[2]));
        }
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| i + 1);
            let _ = writeln!(s, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}");
        }
        s
    }

    /// OBJ text with positions and faces only (`f i j k`).
    fn to_obj_positions(&self, header: &str) -> String {
        let mut s = String::new();
        for line in header.lines() {
            let _ = writeln!(s, "# {line}");
        }
        let _ = writeln!(s, "# {} vertices, {} triangles", self.vertices.len(), self.triangles.len());
        let _ = writeln!(s, "o {}", header.lines().next().unwrap_or("mesh").split(':').next().unwrap_or("mesh"));
        for v in &self.vertices {
            let _ = writeln!(s, "v {} {} {}", num(v.p[0]), num(v.p[1]), num(v.p[2]));
        }
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| i + 1);
            let _ = writeln!(s, "f {a} {b} {c}");
        }
        s
    }
}

/// Fixed 4 decimals, trailing zeros trimmed, no negative zero: the same
/// text on every platform.
fn num(x: f64) -> String {
    let r = (x * 1e4).round() / 1e4;
    let r = if r == 0.0 { 0.0 } else { r };
    let s = format!("{r:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" { "0".to_string() } else { s.to_string() }
}

/// A latitude-longitude sphere, radius `r(d)` along the unit direction `d`,
/// normals `d`: `(segments + 1) x (rows + 1)` vertices (the seam split, each
/// pole one vertex per column), quads a-b-c-d as on the can, the two pole
/// rows triangles (no zero-area triangles).
fn low_sphere(segments: u32, rows: u32) -> Obj {
    let mut m = Obj::default();
    for j in 0..=rows {
        let v = j as f64 / rows as f64;
        let theta = std::f64::consts::PI * (1.0 - v);
        for i in 0..=segments {
            let u = i as f64 / segments as f64;
            let (x, z) = around(u, theta.sin());
            let p = [x, theta.cos(), z];
            m.vertex(p, [u, v], p);
        }
    }
    let row = segments + 1;
    for j in 0..rows {
        for i in 0..segments {
            let a = j * row + i;
            if j > 0 {
                m.triangles.push([a, a + 1, a + 1 + row]);
            }
            if j + 1 < rows {
                m.triangles.push([a, a + 1 + row, a + row]);
            }
        }
    }
    m
}

/// The displacement of `bumpy_sphere.obj` at a unit direction: six plane
/// waves of fixed directions, frequencies and phases.
fn bumps(d: [f64; 3]) -> f64 {
    const WAVES: [([f64; 3], f64); 6] = [
        ([11.0, 4.0, 2.0], 0.3),
        ([-3.0, 12.0, 4.0], 1.1),
        ([4.0, -3.0, 12.5], 2.0),
        ([-9.0, -7.0, 6.0], 0.7),
        ([7.0, 8.0, -8.0], 2.6),
        ([2.0, -11.0, -8.0], 1.9),
    ];
    WAVES.iter().map(|(w, ph)| (w[0] * d[0] + w[1] * d[1] + w[2] * d[2] + ph).sin()).sum::<f64>() * 0.012
}

/// A closed sphere displaced by [`bumps`], positions only: one vertex per
/// pole, the seam shared.
fn bumpy_sphere(segments: u32, rows: u32) -> Obj {
    let mut m = Obj::default();
    let dir = |i: u32, j: u32| {
        let theta = std::f64::consts::PI * (1.0 - j as f64 / rows as f64);
        let (x, z) = around(i as f64 / segments as f64, theta.sin());
        [x, theta.cos(), z]
    };
    let mut push = |d: [f64; 3]| {
        let r = 1.0 + bumps(d);
        m.vertex([d[0] * r, d[1] * r, d[2] * r], [0.0, 0.0], d)
    };
    let south = push([0.0, -1.0, 0.0]);
    let mut ring = Vec::new();
    for j in 1..rows {
        ring.push((0..segments).map(|i| push(dir(i, j))).collect::<Vec<u32>>());
    }
    let north = push([0.0, 1.0, 0.0]);
    let s = segments as usize;
    for i in 0..s {
        let k = (i + 1) % s;
        m.triangles.push([south, ring[0][k], ring[0][i]]);
        let top = &ring[ring.len() - 1];
        m.triangles.push([north, top[i], top[k]]);
        for j in 0..ring.len() - 1 {
            let (lo, hi) = (&ring[j], &ring[j + 1]);
            m.triangles.push([lo[i], lo[k], hi[k]]);
            m.triangles.push([lo[i], hi[k], hi[i]]);
        }
    }
    m
}

/// The point at angle `u` (0..1) around the y axis at distance `r`, with
/// the convention u = atan2(x, z) / 2π + 0.5 (u = 0 and 1 at -z).
fn around(u: f64, r: f64) -> (f64, f64) {
    let phi = (u - 0.5) * TAU;
    (r * phi.sin(), r * phi.cos())
}

fn can(radius: f64, y0: f64, y1: f64, segments: u32, rows: u32) -> Obj {
    let mut m = Obj::default();
    // Side: (segments + 1) columns so that the seam has u = 0 and u = 1.
    let side = m.vertices.len() as u32;
    for j in 0..=rows {
        let v = j as f64 / rows as f64;
        let y = y0 + (y1 - y0) * v;
        for i in 0..=segments {
            let u = i as f64 / segments as f64;
            let (x, z) = around(u, radius);
            m.vertex([x, y, z], [u, v], [x / radius, 0.0, z / radius]);
        }
    }
    let row = segments + 1;
    for j in 0..rows {
        for i in 0..segments {
            let a = side + j * row + i;
            // u turns counter-clockwise seen from +y: a, a+1 (along u), then up.
            m.quad(a, a + 1, a + 1 + row, a + row);
        }
    }
    // Caps: a centre and a ring each, uv planar in (x, z).
    for (y, ny) in [(y1, 1.0), (y0, -1.0)] {
        let uv_of = |x: f64, z: f64| [0.5 + 0.5 * x / radius, 0.5 - ny * 0.5 * z / radius];
        let centre = m.vertex([0.0, y, 0.0], uv_of(0.0, 0.0), [0.0, ny, 0.0]);
        let first = m.vertices.len() as u32;
        for i in 0..segments {
            let (x, z) = around(i as f64 / segments as f64, radius);
            m.vertex([x, y, z], uv_of(x, z), [0.0, ny, 0.0]);
        }
        for i in 0..segments {
            let a = first + i;
            let b = first + (i + 1) % segments;
            // Counter-clockwise seen from outside the cap.
            if ny > 0.0 { m.triangles.push([centre, a, b]) } else { m.triangles.push([centre, b, a]) }
        }
    }
    m
}

fn torus(major: f64, minor: f64, ring: u32, tube: u32) -> Obj {
    let mut m = Obj::default();
    for j in 0..=tube {
        let v = j as f64 / tube as f64;
        // v = 0: the inner equator; 0.25: the bottom; 0.5: the outer
        // equator; 0.75: the top.
        let theta = v * TAU;
        let (radial, up) = (-theta.cos(), -theta.sin());
        for i in 0..=ring {
            let u = i as f64 / ring as f64;
            let (cx, cz) = around(u, 1.0);
            let r = major + minor * radial;
            let p = [cx * r, minor * up, cz * r];
            let n = [cx * radial, up, cz * radial];
            m.vertex(p, [u, v], n);
        }
    }
    let row = ring + 1;
    for j in 0..tube {
        for i in 0..ring {
            let a = j * row + i;
            m.quad(a, a + 1, a + row + 1, a + row);
        }
    }
    m
}

/// Every triangle's winding agrees with its vertex normals (faces point
/// outward), so flat-shaded and smooth-shaded views agree.
fn check_winding(m: &Obj, name: &str) {
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| m.vertices[i as usize]);
        let e1 = [b.p[0] - a.p[0], b.p[1] - a.p[1], b.p[2] - a.p[2]];
        let e2 = [c.p[0] - a.p[0], c.p[1] - a.p[1], c.p[2] - a.p[2]];
        let f = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
        let n = [a.n[0] + b.n[0] + c.n[0], a.n[1] + b.n[1] + c.n[1], a.n[2] + b.n[2] + c.n[2]];
        let d = f[0] * n[0] + f[1] * n[1] + f[2] * n[2];
        assert!(d > 0.0, "{name}: triangle {t:?} winds against its normals");
    }
}

/// Every triangle's uv frame is right-handed: dP/du x dP/dv points the way
/// its normals do (so normal maps read the same as on a quad).
fn check_uv_frame(m: &Obj, name: &str) {
    for t in &m.triangles {
        let [a, b, c] = t.map(|i| m.vertices[i as usize]);
        let sub = |x: [f64; 3], y: [f64; 3]| [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
        let (e1, e2) = (sub(b.p, a.p), sub(c.p, a.p));
        let (d1, d2) = ([b.uv[0] - a.uv[0], b.uv[1] - a.uv[1]], [c.uv[0] - a.uv[0], c.uv[1] - a.uv[1]]);
        let det = d1[0] * d2[1] - d1[1] * d2[0];
        assert!(det.abs() > 1e-12, "{name}: triangle {t:?} has no uv area");
        // dP/du and dP/dv from the triangle's edges and uv differences.
        let dpdu: Vec<f64> = (0..3).map(|k| (e1[k] * d2[1] - e2[k] * d1[1]) / det).collect();
        let dpdv: Vec<f64> = (0..3).map(|k| (e2[k] * d1[0] - e1[k] * d2[0]) / det).collect();
        let f = [
            dpdu[1] * dpdv[2] - dpdu[2] * dpdv[1],
            dpdu[2] * dpdv[0] - dpdu[0] * dpdv[2],
            dpdu[0] * dpdv[1] - dpdu[1] * dpdv[0],
        ];
        let n = [a.n[0] + b.n[0] + c.n[0], a.n[1] + b.n[1] + c.n[1], a.n[2] + b.n[2] + c.n[2]];
        assert!(f[0] * n[0] + f[1] * n[1] + f[2] * n[2] > 0.0, "{name}: triangle {t:?} has a mirrored uv frame");
    }
}

/// Reads the file back as the renderer does and compares counts.
fn verify(path: &Path, m: &Obj, attributes: bool) {
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, _) =
        tobj::load_obj(path, &opts).unwrap_or_else(|e| panic!("{}: tobj cannot read it: {e}", path.display()));
    let mut tris = 0;
    for model in &models {
        let mesh = &model.mesh;
        let nv = mesh.positions.len() / 3;
        if attributes {
            assert_eq!(mesh.texcoords.len(), 2 * nv, "{}: uvs missing", path.display());
            assert_eq!(mesh.normals.len(), 3 * nv, "{}: normals missing", path.display());
        }
        tris += mesh.indices.len() / 3;
    }
    assert_eq!(tris, m.triangles.len(), "{}: triangle count", path.display());
}

fn main() {
    let out: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/meshes"));
    std::fs::create_dir_all(&out).unwrap_or_else(|e| panic!("cannot create {}: {e}", out.display()));
    let out = std::fs::canonicalize(&out).unwrap_or(out);
    let meshes = [
        (
            "can.obj",
            can(0.55, -1.0, 1.0, 64, 4),
            "can: a capped cylinder, radius 0.55, y from -1 to 1, axis y\n\
             side uv: u = atan2(x, z) / 2pi + 0.5 around, v up (0 bottom, 1 top)\n\
             caps: planar uv of (x, z) in [0, 1]^2\n\
             written by crates/shade-render/examples/make_meshes.rs",
        ),
        (
            "torus.obj",
            torus(1.0, 0.4, 48, 24),
            "torus: about the y axis, major radius 1, minor radius 0.4\n\
             uv: u = atan2(x, z) / 2pi + 0.5 around the ring; v around the tube: 0 inner equator, 0.25 bottom, 0.5 outer equator, 0.75 top\n\
             written by crates/shade-render/examples/make_meshes.rs",
        ),
        (
            "low_sphere.obj",
            low_sphere(24, 12),
            "low_sphere: a unit sphere of 24 x 12 latitude-longitude quads, the simple mesh to bake normals into\n\
             uv: u = atan2(x, z) / 2pi + 0.5 around, v = 0 at -y, 1 at +y; normals: the unit directions\n\
             written by crates/shade-render/examples/make_meshes.rs",
        ),
        (
            "bumpy_sphere.obj",
            bumpy_sphere(128, 64),
            "bumpy_sphere: a unit sphere of 128 x 64 quads displaced by a sum of six sine waves, the detailed mesh\n\
             positions only: the renderer and shadec bake-normals take normals from the faces\n\
             written by crates/shade-render/examples/make_meshes.rs",
        ),
    ];
    for (name, mesh, header) in &meshes {
        check_winding(mesh, name);
        let attributes = *name != "bumpy_sphere.obj";
        if attributes {
            check_uv_frame(mesh, name);
        }
        let path = out.join(name);
        let text = if attributes { mesh.to_obj(header) } else { mesh.to_obj_positions(header) };
        std::fs::write(&path, &text).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        verify(&path, mesh, attributes);
        println!(
            "{}: {} vertices, {} triangles, {} bytes",
            path.display(),
            mesh.vertices.len(),
            mesh.triangles.len(),
            text.len()
        );
    }
}
