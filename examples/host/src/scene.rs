//! A shadec scene file as this app draws it: the scene's camera, lights,
//! projectors and objects (spheres tessellated, planes as large squares,
//! meshes as they are), each object's parameter values written into its
//! surface's `Params` and its textures handed over with their mip chains.

use glam::{DVec2, DVec3};
use shade_render::geometry::Shape;

use crate::{Camera, Error, Frame, Level, Mesh, Object, Texture, shaders};

/// How finely spheres are cut: rows of quads (twice as many columns).
pub const SPHERE_ROWS: u32 = 256;
/// Half the side of the square that stands for an infinite plane.
pub const PLANE_EXTENT: f64 = 400.0;

fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn texture(t: &shade_eval::kernels::texture::Texture) -> Texture {
    Texture {
        levels: (0..t.level_count())
            .map(|k| {
                let l = t.level(k);
                Level { width: l.width as u32, height: l.height as u32, texels: l.texels.clone() }
            })
            .collect(),
    }
}

/// A sphere of `rows` x `2 rows` quads with the CPU sphere's uv mapping
/// (u around +y from -z, v from the south pole); object space is centred.
pub fn sphere(center: DVec3, radius: f64, rows: u32) -> shade_render::geometry::Mesh {
    use std::f64::consts::{PI, TAU};
    let cols = 2 * rows;
    let (mut p, mut po, mut n, mut uv, mut tris) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for r in 0..=rows {
        let theta = PI * (1.0 - r as f64 / rows as f64);
        for c in 0..=cols {
            let phi = TAU * (c as f64 / cols as f64 - 0.5);
            let d = DVec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
            p.push(center + d * radius);
            po.push(d * radius);
            n.push(d);
            uv.push(DVec2::new(phi / TAU + 0.5, 1.0 - theta / PI));
        }
    }
    for r in 0..rows {
        for c in 0..cols {
            let a = r * (cols + 1) + c;
            let d = a + cols + 1;
            tris.push([a, a + 1, d + 1]);
            tris.push([a, d + 1, d]);
        }
    }
    shade_render::geometry::Mesh::new(p, po, n, uv, tris)
}

/// A square of the plane through `point` (half side `extent`) with the CPU
/// plane's uv (`(rel . u, rel . v) / scale`); object space is world space.
pub fn plane(point: DVec3, normal: DVec3, u: DVec3, v: DVec3, scale: f64, extent: f64) -> shade_render::geometry::Mesh {
    let mut p = Vec::new();
    let mut uv = Vec::new();
    for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let rel = u * (su * extent) + v * (sv * extent);
        p.push(point + rel);
        uv.push(DVec2::new(rel.dot(u) / scale, rel.dot(v) / scale));
    }
    shade_render::geometry::Mesh::new(p.clone(), p, vec![normal; 4], uv, vec![[0, 1, 2], [0, 2, 3]])
}

/// The triangles this app draws for `shape`: spheres cut into
/// [`SPHERE_ROWS`] rows, planes as squares of half side [`PLANE_EXTENT`],
/// meshes as they are.
pub fn triangles(shape: &Shape) -> shade_render::geometry::Mesh {
    match shape {
        Shape::Sphere { center, radius } => sphere(*center, *radius, SPHERE_ROWS),
        Shape::Plane { point, normal, u, v, scale } => plane(*point, *normal, *u, *v, *scale, PLANE_EXTENT),
        Shape::Mesh(m) => (**m).clone(),
    }
}

/// The frame of a loaded scene at `time`. Surfaces are looked up in the
/// generated module by name; a surface the module does not have is an
/// error, as is a texture the scene did not load.
pub fn frame(scene: &shade_render::Scene, time: f64) -> Result<Frame, Error> {
    let c = &scene.camera;
    let mut objects = Vec::new();
    for (k, o) in scene.objects.iter().enumerate() {
        let mesh = match &o.shape {
            Shape::Mesh(m) => Mesh::from_mesh(m),
            other => Mesh::from_mesh(&triangles(other)),
        };
        let tree = o.surface.tree();
        let meta = shaders::SURFACES
            .iter()
            .find(|m| m.name == tree.name)
            .ok_or_else(|| Error::Unsupported(format!("object {k}: the module has no surface `{}`", tree.name)))?;
        // The object's values are in the order of the surface's parameters,
        // which is the order the compiler laid them out in.
        if meta.params.len() != o.params.len() {
            return Err(Error::Unsupported(format!(
                "object {k}: {} values for the {} parameters of `{}`",
                o.params.len(),
                meta.params.len(),
                tree.name
            )));
        }
        let mut params = vec![0u8; meta.params_size as usize];
        for (m, value) in meta.params.iter().zip(&o.params) {
            crate::write_param(&mut params, m, &value.components().unwrap_or_default());
        }
        let mut textures = Vec::new();
        for t in meta.textures {
            let slot = o.textures.get(t.slot);
            let tex = slot.and_then(|s| match t.color_space {
                shaders::ColorSpace::Srgb => s.srgb.as_deref(),
                shaders::ColorSpace::Linear => s.linear.as_deref(),
            });
            let tex = tex.ok_or_else(|| {
                Error::Unsupported(format!("object {k}: texture `{}` of `{}` is not loaded", t.name, tree.name))
            })?;
            textures.push(texture(tex));
        }
        objects.push(Object { mesh, surface: tree.name.clone(), params, textures });
    }
    // Each projector name's matrix, from an object whose surface uses it.
    let projectors = shaders::PROJECTORS
        .iter()
        .map(|name| {
            scene
                .objects
                .iter()
                .find_map(|o| {
                    let k = o.surface.tree().projectors.iter().position(|p| p == name)?;
                    o.projectors.get(k).copied()
                })
                .map(|m| m.map(|row| row.map(|x| x as f32)))
                // A projector no object of this scene uses is never read.
                .unwrap_or([[0.0; 4]; 4])
        })
        .collect();
    Ok(Frame {
        camera: Camera {
            position: c.position,
            forward: c.forward,
            right: c.right,
            up: c.up,
            tan_half_fov: c.tan_half_fov,
        },
        background: f3(c.background),
        scene: shaders::Scene {
            ambient: f3(scene.ambient),
            light_count: scene.lights.len() as u32,
            eye: f3(c.position),
            time: time as f32,
            ..bytemuck::Zeroable::zeroed()
        },
        lights: scene
            .lights
            .iter()
            .map(|(p, i)| shaders::Light { position: f3(*p), color: f3(*i), ..bytemuck::Zeroable::zeroed() })
            .collect(),
        projectors,
        objects,
    })
}
