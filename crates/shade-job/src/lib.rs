//! A compute dispatch described as plain data.
//!
//! The project runs emitted WGSL on more than one WGSL implementation (wgpu
//! on whatever adapter it finds, and headless Chromium's WebGPU, which is
//! Dawn and Tint). Each of them takes the same [`Job`]: the module's text,
//! one compute entry point, the bytes of every resource it binds and the
//! number of workgroups; each gives back the bytes of the read-write storage
//! buffers after the dispatch. Comparing implementations is then comparing
//! bytes.
//!
//! This crate has no dependencies and knows nothing of any GPU API.

use std::fmt;

/// One compute dispatch.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    /// A name for messages (the surface or built-in under test).
    pub label: String,
    /// The whole WGSL module.
    pub wgsl: String,
    /// The `@compute` entry point to run.
    pub entry_point: String,
    /// Every resource the entry point uses, each once.
    pub resources: Vec<Resource>,
    /// `dispatch_workgroups(x, y, z)`.
    pub workgroups: [u32; 3],
}

/// A resource at `@group(group) @binding(binding)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Resource {
    pub group: u32,
    pub binding: u32,
    pub kind: ResourceKind,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ResourceKind {
    /// `var<uniform>`: the buffer's bytes (padded to 16 by the runner).
    Uniform(Vec<u8>),
    /// `var<storage, read>` (`read_only`) or `var<storage, read_write>`.
    /// Read-write buffers are read back after the dispatch.
    Storage { data: Vec<u8>, read_only: bool },
    /// `texture_2d<f32>` read with `textureLoad` only.
    Texture(Texture),
}

/// An `rgba32float` texture (unfilterable), with its mip chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Each level's width, height and texels, row after row, level 0 first.
    pub levels: Vec<Level>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[f32; 4]>,
}

/// Why a job did not run.
#[derive(Clone, Debug, PartialEq)]
pub enum RunError {
    /// The implementation rejected the module (its compiler's messages).
    Compile(String),
    /// Anything else: device lost, bad binding, readback failure, timeout.
    Run(String),
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Compile(m) => write!(f, "shader compilation failed: {m}"),
            RunError::Run(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for RunError {}

/// A WGSL implementation that runs jobs.
pub trait Runner {
    /// What runs the jobs, e.g. "wgpu: llvmpipe (LLVM 15.0.6, 256 bits), Vulkan".
    fn describe(&self) -> String;
    /// Runs one job; returns the contents of each read-write storage buffer
    /// after the dispatch, in the order of `job.resources`.
    fn run(&mut self, job: &Job) -> Result<Vec<Vec<u8>>, RunError>;
}

/// The environment variable that makes adapter-needing tests mandatory
/// (CI sets it): with it, a missing adapter or browser fails the test;
/// without it, the test skips with a message naming what to install.
pub const REQUIRE_GPU_VAR: &str = "SHADEC_REQUIRE_GPU";

/// Whether tests must find a WGSL implementation rather than skip.
pub fn gpu_required() -> bool {
    std::env::var_os(REQUIRE_GPU_VAR).is_some_and(|v| !v.is_empty() && v != "0")
}

/// Writes `values` as little-endian bytes.
pub fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Reads little-endian `f32`s (a trailing partial word is ignored).
pub fn bytes_f32(bytes: &[u8]) -> Vec<f32> {
    bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

/// Reads little-endian `u32`s (a trailing partial word is ignored).
pub fn bytes_u32(bytes: &[u8]) -> Vec<u32> {
    bytes.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_round_trip() {
        let v = [1.0f32, -0.0, f32::MAX, 1e-40];
        let back = bytes_f32(&f32_bytes(&v));
        assert_eq!(v.map(f32::to_bits).to_vec(), back.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        assert_eq!(bytes_u32(&f32_bytes(&[1.0])), vec![0x3f80_0000]);
    }
}
