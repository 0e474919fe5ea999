//! The scalar semantics of the language, in one place.
//!
//! [`Real`] abstracts over f32 (what the GPU computes) and f64 (the
//! accuracy reference). [`scalar`] defines every per-component operation
//! of the language (`fract`, `mod`, `mix`, `sin` with its range reduction,
//! saturating arithmetic, ...) once, generic over `Real`. The interpreter
//! (shade-eval) calls these functions at run time, and constant folding
//! (shade-ir) calls the same functions at check time, in both precisions,
//! so that a folded constant is the value the program would compute.
//! The WGSL library (shade-wgsl's `math.wgsl`) is the port of this file.
//! [`smooth`] holds the Gaussian smoothing rules of the same operations
//! (mean and deviation of each over a footprint), the building blocks of
//! band-limited shading.

pub mod real;
pub mod scalar;
pub mod smooth;

pub use real::Real;
