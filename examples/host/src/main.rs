//! `cargo run -p shade-host -- [MESH.obj] [-o out.png]`: the marble surface
//! on a mesh (default examples/meshes/torus.obj), lit by two lights, drawn
//! by this app's own wgpu pipeline with the surface's fragment entry point,
//! written as a PNG. `--scene SCENE.toml` draws a shadec scene file instead
//! (its camera, lights, objects and textures).

use std::path::PathBuf;
use std::process::ExitCode;

use glam::DVec3;
use shade_host::{Camera, Frame, Mesh, Object, Renderer, shaders};

fn usage() -> ExitCode {
    eprintln!("usage: shade-host [MESH.obj] [--scene SCENE.toml] [-o out.png | --window]");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let mut mesh_path = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../meshes/torus.obj"));
    let mut scene_path: Option<PathBuf> = None;
    let mut out = PathBuf::from("host.png");
    let mut window = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "-o" | "--scene" => match args.next() {
                Some(p) if a == "-o" => out = PathBuf::from(p),
                Some(p) => scene_path = Some(PathBuf::from(p)),
                None => {
                    eprintln!("error: {a} needs a file name");
                    return usage();
                }
            },
            "--window" => window = true,
            "-h" | "--help" => {
                println!(
                    "shade-host [MESH.obj] [--scene SCENE.toml] [-o out.png | --window]: draws the marble surface on a \
                     mesh, or a shadec scene file, with this app's own wgpu pipeline, into a PNG or a window"
                );
                return ExitCode::SUCCESS;
            }
            other if other.starts_with('-') => {
                eprintln!("error: unknown option `{other}`");
                return usage();
            }
            other => mesh_path = PathBuf::from(other),
        }
    }
    if window && !cfg!(feature = "window") {
        eprintln!("error: this build has no windows: run `cargo run -p shade-host --features window -- --window`");
        return ExitCode::from(2);
    }
    if let Some(path) = scene_path {
        return draw_scene(&path, &out, window);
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
        // No object projects; the module still binds one matrix per projector name.
        projectors: vec![[[0.0; 4]; 4]; shaders::PROJECTORS.len()],
        objects: vec![Object {
            mesh: Mesh::from_mesh(&mesh),
            surface: shaders::marble::NAME.into(),
            params: bytemuck::bytes_of(&params).to_vec(),
            textures: Vec::new(),
        }],
    };
    if window {
        drop(renderer);
        return show(frame, &format!("marble on {}", mesh_path.display()));
    }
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

/// A shadec scene file (its camera, lights, objects, textures) drawn by this
/// app at the camera's resolution.
fn draw_scene(path: &std::path::Path, out: &std::path::Path, window: bool) -> ExitCode {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read `{}`: {e}", path.display());
            return ExitCode::from(2);
        }
    };
    // Not specialized: the generated module keeps every parameter a uniform.
    let scene = match shade_render::load::load_scene_with(path, &text, None, false) {
        Ok(s) => s,
        Err(e) => {
            eprint!("{}", e.render(false));
            return ExitCode::from(1);
        }
    };
    let frame = match shade_host::scene::frame(&scene, 0.0) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    if window {
        return show(frame, &path.display().to_string());
    }
    let renderer = match Renderer::new() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let (w, h) = (scene.camera.width, scene.camera.height);
    let image = match renderer.render(&frame, w, h) {
        Ok(r) => shade_host::to_png(&r),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    if let Err(e) = image.save(out) {
        eprintln!("error: cannot write `{}`: {e}", out.display());
        return ExitCode::from(2);
    }
    println!("{} ({})", out.display(), renderer.describe());
    ExitCode::SUCCESS
}

/// The frame in a window until it is closed.
#[cfg(feature = "window")]
fn show(frame: Frame, title: &str) -> ExitCode {
    match shade_host::window::run(frame, title) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

#[cfg(not(feature = "window"))]
fn show(_: Frame, _: &str) -> ExitCode {
    unreachable!("--window is refused above in builds without the `window` feature")
}
