//! The CPU side of shadec: the built-in kernels (noise, filtering, textures,
//! mappings, shading) generic over [`kernels::Real`] (f32 or f64).

pub mod input;
pub mod interp;
pub mod kernels;
mod ops;
mod point;
pub mod textures;

pub use interp::{Batch, Col, Env, Light, POINT_BELOW, ShadingPoint, SlotTextures, Surface, Workspace};
