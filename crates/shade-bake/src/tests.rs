use super::*;
use shade_eval::kernels::shading::tangent_space_normal;

/// A latitude-longitude sphere: u = atan2(x, z) / 2pi + 0.5 around y, v up,
/// the seam split, no degenerate pole triangles; `r(d)` the radius along
/// the unit direction `d` and `n(d)` the vertex normal.
pub fn lat_long(segments: u32, rows: u32, r: impl Fn(DVec3) -> f64, n: impl Fn(DVec3) -> DVec3, uvs: bool) -> Mesh {
    let (mut p, mut nn, mut uv, mut idx) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for j in 0..=rows {
        let v = j as f64 / rows as f64;
        let theta = std::f64::consts::PI * (1.0 - v);
        for i in 0..=segments {
            let u = i as f64 / segments as f64;
            let phi = (u - 0.5) * std::f64::consts::TAU;
            let d = DVec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
            p.push(d * r(d));
            nn.push(n(d));
            uv.push(DVec2::new(u, v));
        }
    }
    let row = segments + 1;
    for j in 0..rows {
        for i in 0..segments {
            let a = j * row + i;
            if j > 0 {
                idx.push([a, a + 1, a + 1 + row]);
            }
            if j + 1 < rows {
                idx.push([a, a + 1 + row, a + row]);
            }
        }
    }
    if !uvs {
        uv.clear();
    }
    Mesh::new(p.clone(), p, nn, uv, idx)
}

fn unit_sphere(segments: u32, rows: u32) -> Mesh {
    lat_long(segments, rows, |_| 1.0, |d| d, true)
}

fn angle(a: DVec3, b: DVec3) -> f64 {
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos().to_degrees()
}

fn v(a: [f32; 3]) -> DVec3 {
    DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

#[test]
fn sphere_onto_sphere_object_space_is_the_position() {
    let hi = unit_sphere(96, 48);
    let lo = unit_sphere(12, 6);
    let opts = Options { size: 64, space: Space::Object, max_distance: None };
    let map = bake(&hi, &lo, &opts, &|_| {}).expect("bake");
    let mut worst = 0.0f64;
    let mut checked = 0;
    for (nrm, p) in map.normals.iter().zip(&map.points) {
        if let Some(p) = p {
            worst = worst.max(angle(v(*nrm), v(*p)));
            checked += 1;
        }
    }
    eprintln!("object space: {checked} texels, worst angle to the position {worst:.2e} degrees");
    assert_eq!(map.stats.misses, 0);
    assert_eq!(map.stats.overlapping, 0);
    // The pole rows are triangles: 1/12 of the layout each is left out.
    assert!(checked > 64 * 64 * 8 / 10, "{checked} texels covered");
    // Both meshes' normals are their vertex directions, so the ray along the
    // coarse normal is radial and the answer exact up to f32 rounding.
    assert!(worst < 1e-3, "worst angle {worst} degrees");
}

#[test]
fn sphere_onto_sphere_tangent_space_is_flat() {
    let hi = unit_sphere(96, 48);
    let lo = unit_sphere(12, 6);
    let opts = Options { size: 64, space: Space::Tangent, max_distance: None };
    let map = bake(&hi, &lo, &opts, &|_| {}).expect("bake");
    let mut worst = 0.0f64;
    for (nrm, p) in map.normals.iter().zip(&map.points) {
        if p.is_some() {
            worst = worst.max(angle(v(*nrm), DVec3::Z));
        }
    }
    eprintln!("tangent space: worst angle to (0, 0, 1) {worst:.2e} degrees");
    // The detailed normal along the (radial) ray is the coarse normal.
    assert!(worst < 1e-3, "worst angle {worst} degrees");
}

/// A bumpy sphere baked in tangent space, decoded the way `tangent_space`
/// decodes it at the simple mesh's point, gives back the detailed normal.
#[test]
fn tangent_space_decodes_to_the_detailed_normal() {
    let bumps = |d: DVec3| 1.0 + 0.04 * (5.0 * d.x).sin() * (4.0 * d.y + 1.0).sin() * (3.0 * d.z).cos();
    let hi = lat_long(96, 48, bumps, |d| d, false);
    // Face normals instead of the radial ones: rebuild with computed normals.
    let hi = Mesh::new(hi.positions.clone(), hi.positions.clone(), Vec::new(), Vec::new(), hi.indices.clone());
    let lo = unit_sphere(16, 8);
    let opts = Options { size: 32, space: Space::Tangent, max_distance: Some(0.2) };
    let map = bake(&hi, &lo, &opts, &|_| {}).expect("bake");
    let mut worst = 0.0f64;
    let mut tilted = 0.0f64;
    for j in 0..32u32 {
        for i in 0..32u32 {
            let (u, vv) = ((i as f64 + 0.5) / 32.0, 1.0 - (j as f64 + 0.5) / 32.0);
            let k = (j * 32 + i) as usize;
            let Some(p) = map.points[k] else { continue };
            // The simple point again, and the detailed normal along its ray.
            let sp = find_point(&lo, DVec2::new(u, vv)).expect("covered texel has a triangle");
            assert!(sp.p.distance(v(p)) < 1e-5);
            let f = sp.n;
            let a = hi.intersect(&Ray { o: sp.p, d: f }, 0.2);
            let b = hi.intersect(&Ray { o: sp.p, d: -f }, 0.2);
            let h = match (a, b) {
                (Some(a), Some(b)) => {
                    if a.t <= b.t {
                        a
                    } else {
                        b
                    }
                }
                (a, b) => a.or(b).expect("hit"),
            };
            let r = |d: DVec3| V3::new(d.x, d.y, d.z);
            let t = sp.dpdu.normalize_or(onb(sp.n).0);
            let bt = sp.dpdv.normalize_or(onb(sp.n).1);
            let got = tangent_space_normal(r(v(map.normals[k])), r(sp.n), r(t), r(bt));
            worst = worst.max(angle(DVec3::new(got.x, got.y, got.z), h.n));
            tilted = tilted.max(angle(h.n, sp.n));
        }
    }
    eprintln!("decoded vs detailed normal: worst {worst:.2e} degrees (the detail tilts normals by up to {tilted:.1})");
    assert!(tilted > 5.0, "the detail should tilt the normals");
    assert!(worst < 1e-3, "worst {worst} degrees");
}

fn find_point(m: &Mesh, uv: DVec2) -> Option<shade_render::geometry::Hit> {
    for (tri, idx) in m.indices.iter().enumerate() {
        let [a, b, c] = idx.map(|i| m.uvs[i as usize]);
        let det = (b - a).perp_dot(c - a);
        let b1 = (uv - a).perp_dot(c - a) / det;
        let b2 = (b - a).perp_dot(uv - a) / det;
        if b1 >= -1e-9 && b2 >= -1e-9 && 1.0 - b1 - b2 >= -1e-9 {
            return Some(m.surface_point(tri, b1, b2));
        }
    }
    None
}

#[test]
fn every_texel_is_filled_and_unit() {
    let map = bake(&unit_sphere(48, 24), &unit_sphere(8, 4), &Options { size: 16, ..Options::default() }, &|_| {})
        .expect("bake");
    assert_eq!(map.stats.covered + map.stats.dilated, 16 * 16);
    assert!(map.stats.dilated > 0, "the pole rows leave texels outside every triangle");
    for n in &map.normals {
        assert!((v(*n).length() - 1.0).abs() < 1e-5, "{n:?}");
    }
}

#[test]
fn no_uvs_is_an_error() {
    let lo = lat_long(8, 4, |_| 1.0, |d| d, false);
    let e = bake(&unit_sphere(16, 8), &lo, &Options::default(), &|_| {}).unwrap_err();
    assert_eq!(e, BakeError::NoUvLayout);
    assert!(e.to_string().contains("no uv layout"));
}

#[test]
fn disjoint_meshes_are_an_error() {
    let hi = unit_sphere(16, 8);
    let far: Vec<DVec3> = hi.positions.iter().map(|p| *p + DVec3::new(10.0, 0.0, 0.0)).collect();
    let hi = Mesh::new(far.clone(), far, hi.normals.clone(), hi.uvs.clone(), hi.indices.clone());
    let e = bake(&hi, &unit_sphere(8, 4), &Options { size: 16, ..Options::default() }, &|_| {}).unwrap_err();
    assert!(matches!(e, BakeError::Disjoint { .. }), "{e}");
    assert!(e.to_string().contains("do not overlap in space"), "{e}");
}

#[test]
fn rays_that_all_miss_are_an_error() {
    // Overlapping boxes, but the detailed sphere is much smaller than the cage reaches.
    let small: Vec<DVec3> = unit_sphere(16, 8).positions.iter().map(|p| *p * 0.5).collect();
    let s = unit_sphere(16, 8);
    let hi = Mesh::new(small.clone(), small, s.normals.clone(), s.uvs.clone(), s.indices.clone());
    let opts = Options { size: 16, max_distance: Some(0.1), ..Options::default() };
    let e = bake(&hi, &unit_sphere(8, 4), &opts, &|_| {}).unwrap_err();
    assert!(matches!(e, BakeError::AllMissed { .. }), "{e}");
}

#[test]
fn misses_are_counted_and_filled() {
    // The detailed mesh covers only the upper half (y > 0).
    let s = unit_sphere(32, 16);
    let keep: Vec<[u32; 3]> =
        s.indices.iter().copied().filter(|t| t.iter().all(|&i| s.positions[i as usize].y >= -1e-9)).collect();
    let hi = Mesh::new(s.positions.clone(), s.positions.clone(), s.normals.clone(), Vec::new(), keep);
    let map = bake(&hi, &unit_sphere(8, 4), &Options { size: 32, ..Options::default() }, &|_| {}).expect("bake");
    let share = map.stats.miss_share();
    assert!(share > 0.3 && share < 0.6, "miss share {share}");
    for n in &map.normals {
        assert!((v(*n).length() - 1.0).abs() < 1e-5);
    }
}

#[test]
fn overlapping_uvs_are_counted() {
    // Every quad of the sphere mapped onto the same uv square.
    let s = unit_sphere(8, 4);
    let (mut p, mut n, mut uv, mut idx) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for t in &s.indices {
        let base = p.len() as u32;
        for (k, &i) in t.iter().enumerate() {
            p.push(s.positions[i as usize]);
            n.push(s.normals[i as usize]);
            uv.push([DVec2::new(0.1, 0.1), DVec2::new(0.9, 0.1), DVec2::new(0.9, 0.9)][k]);
        }
        idx.push([base, base + 1, base + 2]);
    }
    let lo = Mesh::new(p.clone(), p, n, uv, idx);
    let map = bake(&unit_sphere(32, 16), &lo, &Options { size: 32, ..Options::default() }, &|_| {}).expect("bake");
    assert!(map.stats.overlapping_share() > 0.9, "{:?}", map.stats);
}

#[test]
fn encoding_is_half_plus_half() {
    let map = NormalMap {
        size: 1,
        space: Space::Tangent,
        normals: vec![[0.0, 0.0, 1.0]],
        points: vec![None],
        stats: Stats::default(),
    };
    assert_eq!(map.to_rgb8().get_pixel(0, 0).0, [128, 128, 255]);
    assert_eq!(map.to_rgb16().get_pixel(0, 0).0, [32768, 32768, 65535]);
}
