//! `cargo run -p shade-host -- [MESH.obj] [-o out.png]`: the marble surface
//! on a mesh (default examples/meshes/torus.obj), lit by two lights, drawn
//! by this app's own wgpu pipeline with the surface's fragment entry point,
//! written as a PNG.

use std::path::PathBuf;
use std::process::ExitCode;

use glam::DVec3;
use shade_host::{Camera, Frame, Mesh, Object, Renderer, shaders};

fn main() -> ExitCode {
    let mut mesh_path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../meshes/torus.obj"));
    let mut out = PathBuf::from("host.png");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "-o" => match args.next() {
                Some(p) => out = PathBuf::from(p),
                None => {
                    eprintln!("error: -o needs a file name");
                    return ExitCode::from(2);
                }
            },
            other => mesh_path = PathBuf::from(other),
        }
    }
    let obj = match shade_render::obj::read_obj(&mesh_path) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", mesh_path.display());
            return ExitCode::from(2);
        }
    };
    let mesh = shade_render::geometry::Mesh::new(
        obj.positions.clone(),
        obj.positions.clone(),
        obj.normals.clone(),
        obj.uvs.clone(),
        obj.triangles.clone(),
    );
    let renderer = match Renderer::new() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    // The generated struct: a typo or a parameter the file lost is a compile error here.
    let params = shaders::marble::Params { scale: 2.5, vein: [0.35, 0.08, 0.08], ..Default::default() };
    let eye = DVec3::new(0.0, 3.0, 4.0);
    let forward = (DVec3::ZERO - eye).normalize();
    let right = forward.cross(DVec3::Y).normalize();
    let frame = Frame {
        camera: Camera {
            position: eye,
            forward,
            right,
            up: right.cross(forward),
            tan_half_fov: (21f64).to_radians().tan(),
        },
        background: [0.06, 0.06, 0.08],
        scene: shaders::Scene {
            ambient: [0.05, 0.05, 0.05],
            light_count: 2,
            eye: [eye.x as f32, eye.y as f32, eye.z as f32],
            time: 0.0,
            ..bytemuck::Zeroable::zeroed()
        },
        lights: vec![
            shaders::Light { position: [-3.0, 5.0, 3.0], color: [60.0, 60.0, 60.0], ..bytemuck::Zeroable::zeroed() },
            shaders::Light { position: [4.0, 2.0, 3.0], color: [21.0, 22.5, 25.0], ..bytemuck::Zeroable::zeroed() },
        ],
        objects: vec![Object {
            mesh: Mesh::from_mesh(&mesh),
            surface: shaders::marble::NAME.into(),
            params: bytemuck::bytes_of(&params).to_vec(),
        }],
    };
    let image = match renderer.render(&frame, 512, 384) {
        Ok(r) => shade_host::to_png(&r),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    if let Err(e) = image.save(&out) {
        eprintln!("error: cannot write `{}`: {e}", out.display());
        return ExitCode::from(2);
    }
    println!("{} ({})", out.display(), renderer.describe());
    ExitCode::SUCCESS
}
