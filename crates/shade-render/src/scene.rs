//! The scene file (TOML): camera, lights, projectors, objects and the
//! surfaces they wear. See docs/scenes.md.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

/// The file as written.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub camera: Camera,
    /// Widens the directory assets may be read from (relative to the scene).
    pub root: Option<Spanned<String>>,
    /// Ambient radiance, multiplied by each material's `ka`.
    #[serde(default)]
    pub ambient: Option<[f64; 3]>,
    #[serde(default, rename = "light")]
    pub lights: Vec<LightDef>,
    #[serde(default, rename = "projector")]
    pub projectors: Vec<ProjectorDef>,
    #[serde(default, rename = "object")]
    pub objects: Vec<Spanned<ObjectDef>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    pub position: [f64; 3],
    pub look_at: [f64; 3],
    #[serde(default = "default_up")]
    pub up: [f64; 3],
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: f64,
    #[serde(default = "default_resolution")]
    pub resolution: [u32; 2],
    /// Background radiance where no object is hit.
    #[serde(default)]
    pub background: Option<[f64; 3]>,
}

fn default_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f64 {
    40.0
}
fn default_resolution() -> [u32; 2] {
    [256, 256]
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct LightDef {
    pub position: [f64; 3],
    #[serde(default = "white")]
    pub color: [f64; 3],
    /// Radiant intensity; the light contributes color * intensity / r^2.
    #[serde(default = "one")]
    pub intensity: f64,
}

fn white() -> [f64; 3] {
    [1.0, 1.0, 1.0]
}
fn one() -> f64 {
    1.0
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct ProjectorDef {
    pub name: Spanned<String>,
    pub position: [f64; 3],
    pub target: [f64; 3],
    #[serde(default = "default_up")]
    pub up: [f64; 3],
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: f64,
    /// Width over height of the slide.
    #[serde(default = "one")]
    pub aspect: f64,
}

/// One object: a shape and the surface it wears. Which keys apply depends
/// on `shape` (sphere: center, radius; plane: point, normal, uv_scale; quad:
/// corner, edge_u, edge_v; box: min, max; mesh: file, translate, scale).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct ObjectDef {
    pub shape: Spanned<String>,
    pub center: Option<[f64; 3]>,
    pub radius: Option<f64>,
    pub point: Option<[f64; 3]>,
    pub normal: Option<[f64; 3]>,
    pub uv_scale: Option<f64>,
    pub corner: Option<[f64; 3]>,
    pub edge_u: Option<[f64; 3]>,
    pub edge_v: Option<[f64; 3]>,
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    pub file: Option<Spanned<String>>,
    pub translate: Option<[f64; 3]>,
    pub scale: Option<f64>,
    /// The `.shade` file whose surface the object wears.
    pub shader: Spanned<String>,
    /// Which surface of that file (optional when it has one).
    pub surface: Option<Spanned<String>>,
    /// Overrides of the surface's parameters (numbers, booleans, arrays of
    /// numbers; texture parameters take file names).
    #[serde(default)]
    pub params: BTreeMap<Spanned<String>, Spanned<toml::Value>>,
}
