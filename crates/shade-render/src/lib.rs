//! The reference ray caster: what a shader should look like.
//!
//! [`load::load_scene`] reads a scene through shade-scene (the file,
//! checked, with each surface's parameter values) and [`load::build`]
//! makes it renderable: surfaces prepared for the interpreter and
//! specialized, textures and meshes loaded, shapes built. [`render::render`]
//! casts one primary ray per sample with ray differentials (Igehy 1999),
//! casts shadow rays to each light, and shades the visible points in
//! batches through the interpreter, tile by tile on all cores.

pub mod bench;
pub mod geometry;
pub mod load;
pub mod obj;
pub mod render;

pub use load::{LoadError, Scene, build, load_scene};
pub use render::{Image, RenderOptions, render};
