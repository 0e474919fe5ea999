//! The integration tests of shadec: one binary, data-driven.
//!
//! - `bad`: every program under tests/data/bad/ fails to check; its rendered
//!   diagnostics are snapshotted (tests/snapshots/).
//! - `examples`: every example under examples/shaders/ checks clean; its typed
//!   shade tree is snapshotted.
//! - `expand`: inlining, flattening, folding and derivative expansion, with
//!   the resulting trees stated in the test (expect-test).
//! - `fuzz`: random bytes, token streams and mutated examples never panic.
//! - `deep`: very deep input is checked or rejected without a stack overflow.
//! - `cli`: exit codes and output formats of the `shadec` binary.
//! - `info`: `shadec info`: the JSON of every example against
//!   docs/info.schema.json, snapshots of marble's JSON and text, bad input.
//! - `wgsl`: the WGSL back end and `shadec compile`: snapshots of every
//!   example's WGSL, re-parsing and validation, determinism, every target,
//!   a corpus calling every built-in overload.
//! - `differential`: generated programs on every executor (folded against
//!   run time, specialized against plain, f32 against f64, the interpreter
//!   against lavapipe and Tint).
//! - `wgsl_corpus`: 1,000 generated well-typed programs compile to WGSL,
//!   plain and specialized, and validate.
//! - `extreme`: the extreme inputs of the numerics notes
//!   (shade_conform::extreme) through the interpreter in f32 and f64, with
//!   bounds on their difference (docs/accuracy.md).
//! - `fold`: constant folding gives the interpreter's bits in f32 and f64
//!   for every foldable operation over a grid of inputs.
//! - `report`: `shadec report` end to end on a tiny image (CSV columns and
//!   values, the cached reference reused), bad input, the `filter` switch.
//! - `builtin_values`: hand-stated values of built-ins
//!   (tests/data/builtin-values.txt) on the interpreter, lavapipe and Tint.
//! - `bake`: `shadec bake-normals`: a known answer (sphere onto sphere),
//!   bad input, and the baked map rendered against the detailed mesh.
//! - `gpu_builtins`: every built-in overload on a wgpu adapter (lavapipe)
//!   against the f64 interpreter, NaN/Inf flagged in the shader.
//! - `gpu_extreme`: the extreme cases of `extreme` (shade_conform::extreme)
//!   on a wgpu adapter (lavapipe) against the f64 interpreter.
//! - `stress`: `shadec stress` (CPU, and `--gpu` where an adapter exists).
//! - `browser_tint`: every emitted module compiles on Tint (headless
//!   Chromium's WebGPU), the examples run there like the interpreter, and
//!   the built-in grid and the extreme cases against the f64 interpreter.
//!
//! - `reliability`: inputs that once hung, aborted, escaped the sandbox or
//!   lost a file (docs/reliability.md).
//! - `language`: bounded `for` loops with `break`/`continue` and material
//!   algebra, on the interpreter, WGSL (naga) and the specializer; the
//!   hand-written fBm of examples/shaders/fbm_loop.shade against `fbm`.
//! - `gpu_parity`: the GPU renderer (shade-gpu) against the CPU renderer on
//!   every gallery scene, silhouettes apart; `shadec render --gpu`.
//! - `serve`: `shadec serve` as a process: its address, a clean stop on
//!   SIGINT and SIGTERM, bad input refused.
//! - `frames`: a shot across processes: `--shard K/N` runs against one plain
//!   `--frames` run byte for byte, `--skip-existing`, a killed render, bad
//!   shards, a failed frame among good ones.
//!
//! Re-bless snapshots with `INSTA_UPDATE=always cargo test` and review the diff.

mod common;

mod bad;
mod bake;
mod browser_tint;
mod builtin_values;
mod cli;
mod deep;
mod differential;
mod docs;
mod eval;
mod examples;
mod expand;
mod extreme;
mod fold;
mod frames;
mod fuzz;
mod gpu_builtins;
mod gpu_extreme;
mod gpu_parity;
mod info;
mod language;
mod reliability;
mod render;
mod report;
mod serve;
mod stress;
mod wgsl;
mod wgsl_corpus;
