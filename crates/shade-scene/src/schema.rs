//! The scene file (TOML): camera, lights, projectors, objects and the
//! surfaces they wear. See docs/scenes.md.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

/// A number with its place in the scene file.
pub type Num = Spanned<f64>;
/// A list of numbers (a point, a direction, a colour) with its place;
/// its length is checked when the scene is loaded.
pub type Nums = Spanned<Vec<f64>>;

fn at0<T>(v: T) -> Spanned<T> {
    Spanned::new(0..0, v)
}

/// The file as written.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub camera: Camera,
    /// Widens the directory assets may be read from (relative to the scene).
    pub root: Option<Spanned<String>>,
    /// Ambient radiance, multiplied by each material's `ka`.
    #[serde(default)]
    pub ambient: Option<Nums>,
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
    pub position: Nums,
    pub look_at: Nums,
    #[serde(default = "default_up")]
    pub up: Nums,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: Num,
    #[serde(default = "default_resolution")]
    pub resolution: Spanned<Vec<i64>>,
    /// Background radiance where no object is hit.
    #[serde(default)]
    pub background: Option<Nums>,
}

fn default_up() -> Nums {
    at0(vec![0.0, 1.0, 0.0])
}
fn default_fov() -> Num {
    at0(40.0)
}
fn default_resolution() -> Spanned<Vec<i64>> {
    at0(vec![256, 256])
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct LightDef {
    pub position: Nums,
    #[serde(default = "white")]
    pub color: Nums,
    /// Radiant intensity; the light contributes color * intensity / r^2.
    #[serde(default = "one")]
    pub intensity: Num,
}

fn white() -> Nums {
    at0(vec![1.0, 1.0, 1.0])
}
fn one() -> Num {
    at0(1.0)
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct ProjectorDef {
    pub name: Spanned<String>,
    pub position: Nums,
    pub target: Nums,
    #[serde(default = "default_up")]
    pub up: Nums,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: Num,
    /// Width over height of the slide.
    #[serde(default = "one")]
    pub aspect: Num,
}

/// One object: a shape and the surface it wears. Which keys apply depends
/// on `shape` (sphere: center, radius; plane: point, normal, uv_scale; quad:
/// corner, edge_u, edge_v; box: min, max; mesh: file, translate, scale).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub struct ObjectDef {
    pub shape: Spanned<String>,
    pub center: Option<Nums>,
    pub radius: Option<Num>,
    pub point: Option<Nums>,
    pub normal: Option<Nums>,
    pub uv_scale: Option<Num>,
    pub corner: Option<Nums>,
    pub edge_u: Option<Nums>,
    pub edge_v: Option<Nums>,
    pub min: Option<Nums>,
    pub max: Option<Nums>,
    pub file: Option<Spanned<String>>,
    pub translate: Option<Nums>,
    pub scale: Option<Num>,
    /// The `.shade` file whose surface the object wears.
    pub shader: Spanned<String>,
    /// Which surface of that file (optional when it has one).
    pub surface: Option<Spanned<String>>,
    /// Overrides of the surface's parameters (numbers, booleans, arrays of
    /// numbers; texture parameters take file names).
    #[serde(default)]
    pub params: BTreeMap<Spanned<String>, Spanned<toml::Value>>,
}
