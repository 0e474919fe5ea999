//! The integration tests of shadec: one binary, data-driven.
//!
//! - `bad`: every program under tests/data/bad/ fails to check; its rendered
//!   diagnostics are snapshotted (tests/snapshots/).
//! - `examples`: every example under examples/shaders/ checks clean; its typed
//!   shade tree is snapshotted.
//! - `fuzz`: random bytes, token streams and mutated examples never panic.
//! - `deep`: very deep input is checked or rejected without a stack overflow.
//! - `cli`: exit codes and output formats of the `shadec` binary.
//! - `wgsl`: the WGSL back end and `shadec compile`: snapshots of every
//!   example's WGSL, re-parsing and validation, determinism, every target,
//!   a corpus calling every built-in overload.
//! - `extreme`: the extreme inputs of the numerics notes through the
//!   interpreter in f32 and f64, with bounds on their difference
//!   (docs/accuracy.md).
//!
//! - `gpu_parity`: the GPU renderer (shade-gpu) against the CPU renderer on
//!   every gallery scene, silhouettes apart; `shadec render --gpu`.
//!
//! Re-bless snapshots with `INSTA_UPDATE=always cargo test` and review the diff.

mod common;

mod bad;
mod cli;
mod deep;
mod docs;
mod eval;
mod examples;
mod extreme;
mod fuzz;
mod gpu_parity;
mod render;
mod wgsl;
