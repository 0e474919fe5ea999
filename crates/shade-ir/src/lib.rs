//! The typed shade tree: the IR between the checker and the back ends.
//!
//! A checked surface is a [`ShadeTree`]: a flat arena of [`Node`]s addressed
//! by [`NodeId`], in topological order (every operand precedes its user), so
//! that evaluation, printing and rewriting are loops, never recursion, however
//! deep the source expression was. Each node has a [`Type`] and a source
//! [`shade_diag::Span`] in parallel vectors.
//!
//! There is no control flow: `if`/`else`, `?:` and early `return` are
//! flattened into [`Node::Select`], and plain functions and surface calls are
//! inlined. Materials are values too: `phong(...)` builds a material node,
//! `mix`/`layer`/`checker` of materials mix the radiance they reflect.
//!
//! Built-in calls are [`Node::Call`] with an [`Op`]; [`builtins::table`]
//! holds every overload with parameter names, types and defaults, the one
//! table both the checker and docs/language.md use. A filtering built-in
//! ([`Op::is_filtering`]) is a [`Node::Call`] as the checker writes it and a
//! [`Node::Filtered`], footprint included, once [`deriv::expand`] has run:
//! [`verify`] checks the invariants of the first, [`verify_expanded`] those
//! of the second, which the back ends rely on.

pub mod bandlimit;
pub mod builder;
pub mod builtins;
pub mod deriv;
pub mod fold;
pub mod ir;
pub mod meta;
pub mod print;
pub mod types;
mod verify;

pub use bandlimit::Filter;
pub use builtins::Op;
pub use ir::{
    BinaryOp, Constant, Node, NodeId, ParamId, ParamInfo, Program, ProjectorId, ShadeTree, Swizzle, TextureId,
    TextureInfo, UnaryOp, field_name,
};
pub use meta::{ParamMeta, Widget};
pub use types::{
    Global, GlobalRow, SHADE_INPUT_SIZE, SHADE_INPUT_VISIBLE_OFFSET, SHADING_POINT, Type, Wrap, shade_input_wgsl,
};
pub use verify::{VerifyError, verify, verify_any_root, verify_expanded};
