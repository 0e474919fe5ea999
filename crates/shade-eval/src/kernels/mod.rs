//! Built-in kernels, one module per family. Every kernel is a plain function
//! generic over [`Real`], so the same code runs in f64 (the accuracy
//! reference) and in f32 (the arithmetic the GPU does).

pub use shade_math::Real;

pub mod mapping;
pub mod noise;
#[cfg(target_arch = "x86_64")]
mod noise_avx512;
pub mod noise_simd;
pub mod pattern;
pub mod shading;
pub mod texture;
pub mod vec;
