//! `shadec bake-normals`: known answers, bad input, and the baked map
//! rendered on the low-poly mesh against the detailed mesh.

use std::f64::consts::{PI, TAU};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::root;
use crate::render::difference;

/// A fresh directory under the system's temporary directory.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shadec-test-bake-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn shadec(args: &[&str], dir: &Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shadec")).args(args).current_dir(dir).output().expect("run shadec");
    assert!(out.stdout.is_empty(), "bake-normals prints nothing on stdout");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// A latitude-longitude unit sphere as OBJ text, radius `scale`, centred at
/// `offset`: `segments x rows` quads (pole rows triangles), uv as on the
/// renderer's sphere, normals the unit directions. `uv_of` may replace each
/// vertex's uv.
fn sphere_obj(
    segments: u32,
    rows: u32,
    scale: f64,
    offset: [f64; 3],
    uvs: bool,
    uv_of: &dyn Fn(f64, f64) -> [f64; 2],
) -> String {
    let mut s = String::new();
    let mut vt = String::new();
    let mut vn = String::new();
    for j in 0..=rows {
        let v = j as f64 / rows as f64;
        let theta = PI * (1.0 - v);
        for i in 0..=segments {
            let u = i as f64 / segments as f64;
            let phi = (u - 0.5) * TAU;
            let d = [theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos()];
            let _ =
                writeln!(s, "v {} {} {}", d[0] * scale + offset[0], d[1] * scale + offset[1], d[2] * scale + offset[2]);
            let t = uv_of(u, v);
            let _ = writeln!(vt, "vt {} {}", t[0], t[1]);
            let _ = writeln!(vn, "vn {} {} {}", d[0], d[1], d[2]);
        }
    }
    s.push_str(&vn);
    if uvs {
        s.push_str(&vt);
    }
    let row = segments + 1;
    let face = |s: &mut String, t: [u32; 3]| {
        let [a, b, c] = t.map(|i| i + 1);
        if uvs {
            let _ = writeln!(s, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}");
        } else {
            let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}");
        }
    };
    for j in 0..rows {
        for i in 0..segments {
            let a = j * row + i;
            if j > 0 {
                face(&mut s, [a, a + 1, a + 1 + row]);
            }
            if j + 1 < rows {
                face(&mut s, [a, a + 1 + row, a + row]);
            }
        }
    }
    s
}

fn same_uv(u: f64, v: f64) -> [f64; 2] {
    [u, v]
}

/// The point of the coarse `segments x rows` unit sphere at uv (the same
/// triangulation as [`sphere_obj`]), or `None` outside its triangles.
fn coarse_point(segments: u32, rows: u32, uv: [f64; 2]) -> Option<[f64; 3]> {
    let vertex = |i: u32, j: u32| {
        let (u, v) = (i as f64 / segments as f64, j as f64 / rows as f64);
        let (theta, phi) = (PI * (1.0 - v), (u - 0.5) * TAU);
        ([u, v], [theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos()])
    };
    let i = ((uv[0] * segments as f64).floor() as u32).min(segments - 1);
    let j = ((uv[1] * rows as f64).floor() as u32).min(rows - 1);
    let mut tris = Vec::new();
    if j > 0 {
        tris.push([vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1)]);
    }
    if j + 1 < rows {
        tris.push([vertex(i, j), vertex(i + 1, j + 1), vertex(i, j + 1)]);
    }
    for [(ta, pa), (tb, pb), (tc, pc)] in tris {
        let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
        let sub = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
        let det = cross(sub(tb, ta), sub(tc, ta));
        let b1 = cross(sub(uv, ta), sub(tc, ta)) / det;
        let b2 = cross(sub(tb, ta), sub(uv, ta)) / det;
        let b0 = 1.0 - b1 - b2;
        // Well inside, so that the texel is not on a shared edge.
        if b0 > 1e-6 && b1 > 1e-6 && b2 > 1e-6 {
            return Some([0, 1, 2].map(|k| b0 * pa[k] + b1 * pb[k] + b2 * pc[k]));
        }
    }
    None
}

/// Decodes a texel as `sample_normal` does: `2 c / max - 1`.
fn decode(c: [f64; 3], max: f64) -> [f64; 3] {
    c.map(|x| 2.0 * x / max - 1.0)
}

fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let d = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (len(a) * len(b));
    d.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Every decoded texel whose centre lies inside a coarse triangle, with the
/// coarse point there.
fn texels(path: &Path, segments: u32, rows: u32) -> Vec<([f64; 3], [f64; 3])> {
    let img = image::open(path).expect("baked map");
    let (max, pixels): (f64, Vec<[f64; 3]>) = match &img {
        image::DynamicImage::ImageRgb16(b) => (65535.0, b.pixels().map(|p| p.0.map(|c| c as f64)).collect()),
        other => (255.0, other.to_rgb8().pixels().map(|p| p.0.map(|c| c as f64)).collect()),
    };
    let size = img.width();
    assert_eq!(img.height(), size);
    let mut out = Vec::new();
    for j in 0..size {
        for i in 0..size {
            let uv = [(i as f64 + 0.5) / size as f64, 1.0 - (j as f64 + 0.5) / size as f64];
            if let Some(p) = coarse_point(segments, rows, uv) {
                out.push((decode(pixels[(j * size + i) as usize], max), p));
            }
        }
    }
    out
}

/// The known answer: a detailed unit sphere baked onto a coarse one in
/// object space gives the normalized position of the coarse point (both
/// meshes' normals are their vertex directions, so the ray is radial). The
/// bound is the 8-bit quantization: each channel is within 1/255 of the
/// value after decoding, at most sqrt(3)/255 rad = 0.39 degrees; 16 bits
/// make it 0.0015 degrees.
#[test]
fn sphere_onto_sphere_object_space_is_the_normalized_position() {
    let dir = temp_dir("known");
    std::fs::write(dir.join("hi.obj"), sphere_obj(64, 32, 1.0, [0.0; 3], false, &same_uv)).expect("write");
    std::fs::write(dir.join("lo.obj"), sphere_obj(12, 6, 1.0, [0.0; 3], true, &same_uv)).expect("write");
    for (bits, bound) in [("8", 0.39), ("16", 0.0015)] {
        let args = ["bake-normals", "--detailed", "hi.obj", "--simple", "lo.obj", "-o", "os.png", "--size", "64"];
        let (code, err) = shadec(&[&args[..], &["--space", "object", "--bits", bits]].concat(), &dir);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("0 misses filled") && err.contains("0 overlapping"), "{err}");
        let t = texels(&dir.join("os.png"), 12, 6);
        assert!(t.len() > 64 * 64 * 8 / 10, "{} texels", t.len());
        let worst = t.iter().map(|(n, p)| angle_deg(*n, *p)).fold(0.0, f64::max);
        eprintln!(
            "{bits}-bit object-space bake of a sphere: worst angle to the position {worst:.4} degrees (bound {bound})"
        );
        assert!(worst <= bound, "{bits} bits: worst {worst} degrees");
    }
    // In tangent space the same bake is (0, 0, 1) everywhere.
    let args = ["bake-normals", "--detailed", "hi.obj", "--simple", "lo.obj", "-o", "ts.png", "--size", "64"];
    let (code, err) = shadec(&args, &dir);
    assert_eq!(code, 0, "{err}");
    let worst =
        texels(&dir.join("ts.png"), 12, 6).iter().map(|(n, _)| angle_deg(*n, [0.0, 0.0, 1.0])).fold(0.0, f64::max);
    eprintln!("8-bit tangent-space bake of a sphere: worst angle to (0, 0, 1) {worst:.4} degrees (bound 0.39)");
    assert!(worst <= 0.39, "worst {worst} degrees");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_gets_a_clear_message() {
    let dir = temp_dir("bad");
    let hi = sphere_obj(32, 16, 1.0, [0.0; 3], false, &same_uv);
    std::fs::write(dir.join("hi.obj"), &hi).expect("write");
    std::fs::write(dir.join("lo.obj"), sphere_obj(8, 4, 1.0, [0.0; 3], true, &same_uv)).expect("write");
    std::fs::write(dir.join("lo_nouv.obj"), sphere_obj(8, 4, 1.0, [0.0; 3], false, &same_uv)).expect("write");
    std::fs::write(dir.join("far.obj"), sphere_obj(32, 16, 1.0, [10.0, 0.0, 0.0], false, &same_uv)).expect("write");
    std::fs::write(dir.join("small.obj"), sphere_obj(32, 16, 0.5, [0.0; 3], false, &same_uv)).expect("write");
    // Every uv squeezed into the left half: the right half of the sphere
    // lands on the left half again.
    let folded = |u: f64, v: f64| [if u > 0.5 { 1.0 - u } else { u }, v];
    std::fs::write(dir.join("lo_folded.obj"), sphere_obj(8, 4, 1.0, [0.0; 3], true, &folded)).expect("write");
    // Only the upper half of the detailed sphere.
    let ys: Vec<f64> = hi
        .lines()
        .filter(|l| l.starts_with("v "))
        .map(|l| l.split_whitespace().nth(2).and_then(|y| y.parse().ok()).unwrap_or(0.0))
        .collect();
    let upper: String = hi
        .lines()
        .filter(|l| {
            !l.starts_with("f ")
                || l.split_whitespace().skip(1).all(|v| {
                    let i: usize = v.split('/').next().and_then(|x| x.parse().ok()).unwrap_or(1);
                    ys[i - 1] >= -1e-9
                })
        })
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.join("upper.obj"), upper).expect("write");
    let bake = |hi: &str, lo: &str, extra: &[&str]| {
        let args = ["bake-normals", "--detailed", hi, "--simple", lo, "-o", "out.png", "--size", "32"];
        shadec(&[&args[..], extra].concat(), &dir)
    };

    let (code, err) = bake("hi.obj", "lo_nouv.obj", &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("`lo_nouv.obj` has no uvs"), "{err}");

    let (code, err) = bake("far.obj", "lo.obj", &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("do not overlap in space") && err.contains("far.obj"), "{err}");

    let (code, err) = bake("small.obj", "lo.obj", &["--max-distance", "0.1"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("rays missed") && err.contains("do not overlap in space"), "{err}");

    let (code, err) = bake("hi.obj", "lo_folded.obj", &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("warning: the uv layout of `lo_folded.obj` overlaps itself"), "{err}");
    let share: f64 = err
        .split(" covered texels (")
        .nth(1)
        .and_then(|s| s.split('%').next())
        .and_then(|s| s.parse().ok())
        .expect("share in the warning");
    // The middle rows overlap entirely; in the pole rows a triangle (the
    // upper-left half of its quad) meets its mirror image (the upper-right
    // half) in a quarter of the quad. Covered: 2 x 1/8 + 2 x 3/4 x 1/8 of
    // the map, overlapping 2 x 1/8 + 2 x 1/4 x 1/8: 5/7 = 71.4%.
    assert!((share - 500.0 / 7.0).abs() < 2.0, "overlap share {share}%, expected 71.4%");

    let (code, err) = bake("upper.obj", "lo.obj", &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("found no surface of `upper.obj`") && err.contains("filled from their neighbours"), "{err}");
    let share: f64 = err
        .split(" rays (")
        .nth(1)
        .and_then(|s| s.split('%').next())
        .and_then(|s| s.parse().ok())
        .expect("share in the warning");
    assert!((40.0..60.0).contains(&share), "miss share {share}%: the lower half should miss");
    assert!(image::open(dir.join("out.png")).is_ok(), "the map is written, the misses filled");

    let (code, err) = bake("missing.obj", "lo.obj", &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot read `missing.obj`"), "{err}");

    let (code, err) = bake("hi.obj", "lo.obj", &["--max-distance=-1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--max-distance must be positive"), "{err}");

    let args = ["bake-normals", "--detailed", "hi.obj", "--simple", "lo.obj", "-o", "out.jpg"];
    let (code, err) = shadec(&args, &dir);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("must be a .png"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The committed example map is what the documented command makes.
#[test]
fn example_map_is_what_the_command_makes() {
    let dir = temp_dir("example");
    let out = dir.join("map.png");
    let out_s = out.to_string_lossy().into_owned();
    let args = [
        "bake-normals",
        "--detailed",
        "examples/meshes/bumpy_sphere.obj",
        "--simple",
        "examples/meshes/low_sphere.obj",
        "-o",
        &out_s,
        "--size",
        "256",
    ];
    let (code, err) = shadec(&args, &root());
    assert_eq!(code, 0, "{err}");
    let got = image::open(&out).expect("map").to_rgb8();
    let want = image::open(root().join("examples/textures/bumpy_sphere_normal.png")).expect("example map").to_rgb8();
    assert_eq!(got.dimensions(), want.dimensions());
    let worst =
        got.pixels().zip(want.pixels()).flat_map(|(a, b)| (0..3).map(move |c| (a[c] as i32 - b[c] as i32).abs())).max();
    assert!(worst <= Some(1), "the example map differs from a fresh bake by {worst:?} levels");
    let _ = std::fs::remove_dir_all(&dir);
}

/// RMSE (8-bit sRGB, of 255) of the low-poly renders with and without the
/// map against the detailed render, over the pixels all three cover, one
/// pixel away from any silhouette; and that pixel count.
fn low_poly_vs_detailed(opts: &shade_render::RenderOptions) -> [(f64, f64, usize); 2] {
    let dir = root().join("tests/data/bake");
    let img = |name: &str| {
        let path = dir.join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&path).expect("scene");
        let scene = shade_render::load_scene(&path, &text, None).unwrap_or_else(|e| panic!("{}", e.render(false)));
        shade_render::render(&scene, opts, &|_| {}).to_srgb8()
    };
    let (detailed, baked, flat) = (img("detailed"), img("baked"), img("flat"));
    let bg = detailed.get_pixel(0, 0).0;
    let covered = |x: u32, y: u32| [&detailed, &baked, &flat].iter().all(|i| i.get_pixel(x, y).0 != bg);
    let (w, h) = detailed.dimensions();
    let inside = |x: u32, y: u32| {
        x > 0 && y > 0 && x + 1 < w && y + 1 < h && (0..3).all(|dy| (0..3).all(|dx| covered(x + dx - 1, y + dy - 1)))
    };
    // The low-poly sphere's disc: centre and radius from its pixels.
    let disc: Vec<(f64, f64)> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| flat.get_pixel(x, y).0 != bg)
        .map(|(x, y)| (x as f64, y as f64))
        .collect();
    let n = disc.len() as f64;
    let (cx, cy) = (disc.iter().map(|p| p.0).sum::<f64>() / n, disc.iter().map(|p| p.1).sum::<f64>() / n);
    let radius = (n / std::f64::consts::PI).sqrt();
    let central = |x: u32, y: u32| inside(x, y) && (x as f64 - cx).hypot(y as f64 - cy) < 0.7 * radius;
    let measure = |keep: &dyn Fn(u32, u32) -> bool, name: &str| {
        let mask = |i: &image::RgbImage| {
            image::RgbImage::from_fn(w, h, |x, y| if keep(x, y) { *i.get_pixel(x, y) } else { image::Rgb([0, 0, 0]) })
        };
        let count = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| keep(x, y)).count();
        assert!(count > 500, "{count} pixels");
        // `difference` averages over every pixel; the masked-out ones are equal.
        let scale = ((w * h) as f64 / count as f64).sqrt();
        let (rmse_baked, _, diff) = difference(&mask(&baked), &mask(&detailed));
        let (rmse_flat, _, _) = difference(&mask(&flat), &mask(&detailed));
        let out = root().join("target/golden-diff");
        let _ = std::fs::create_dir_all(&out);
        let _ = diff.save(out.join(format!("bake-{name}.diff.png")));
        (rmse_baked * scale, rmse_flat * scale, count)
    };
    [measure(&inside, "all"), measure(&central, "central")]
}

/// The low-poly sphere (528 triangles) with the baked map against the
/// detailed mesh (16,128 triangles), 96 x 96, 4 samples per pixel: the map
/// must bring the low-poly render much closer to the detailed one than the
/// low-poly mesh's own normals do. Measured RMSE (8-bit sRGB): on the
/// central disc (within 0.7 of the silhouette radius) 2.41/255 with the map,
/// 8.95/255 without; on all pixels inside both silhouettes 7.05/255 and
/// 9.74/255, where the rim dominates: at grazing angles the detailed
/// surface, up to 0.07 above or below the coarse one, is seen at other
/// points than the ray from the coarse surface found (parallax), and its
/// outline differs. Difference images: target/golden-diff/bake-*.diff.png
/// (x8).
#[test]
fn baked_render_matches_the_detailed_render() {
    let opts = shade_render::RenderOptions { spp: 4, ..shade_render::RenderOptions::default() };
    let [all, central] = low_poly_vs_detailed(&opts);
    for ((baked, flat, n), part) in [(all, "inside the silhouettes"), (central, "central disc")] {
        eprintln!(
            "low-poly vs detailed render, {part}, {n} pixels: RMSE {baked:.2}/255 with the baked map, {flat:.2}/255 without"
        );
    }
    assert!(central.0 <= 3.0, "central disc: RMSE {:.2}/255 with the map", central.0);
    assert!(central.0 * 3.0 <= central.1, "central disc: {:.2} with the map vs {:.2} without", central.0, central.1);
    assert!(all.0 <= 8.0, "inside the silhouettes: RMSE {:.2}/255 with the map", all.0);
    assert!(all.0 <= 0.8 * all.1, "inside the silhouettes: {:.2} with the map vs {:.2} without", all.0, all.1);
}
