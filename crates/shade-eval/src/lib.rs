//! The CPU side of shadec: the built-in kernels (noise, filtering, textures,
//! mappings, shading) generic over [`kernels::Real`] (f32 or f64).

pub mod kernels;
