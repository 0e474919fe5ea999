//! The reference ray caster: what a shader should look like.
//!
//! [`load::load_scene`] reads a scene (TOML; docs/scenes.md), checks each
//! object's surface, applies parameter overrides and loads textures and
//! meshes inside an asset root. [`render::render`] casts one primary ray per
//! sample with ray differentials (Igehy 1999), casts shadow rays to each
//! light, and shades the visible points in batches through the interpreter,
//! tile by tile on all cores.

pub mod geometry;
pub mod load;
pub mod obj;
pub mod render;
pub mod scene;
pub mod validate;

pub use load::{LoadError, Scene, load_scene};
pub use render::{Image, RenderOptions, render};
