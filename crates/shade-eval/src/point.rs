//! The point program: a surface's expanded tree compiled for one point
//! at a time.
//!
//! The column interpreter (`interp.rs`) spends its per-node costs (a
//! column to size, a match on the node, the uniform bookkeeping) once per
//! batch; for a batch of one point (`Surface::shade_point`, silhouettes,
//! small objects) they are most of the time. Here the tree is compiled once,
//! when the surface is made (in f32 and in f64), into one closure per node
//! that reads its operands' registers and writes its own: a register is one
//! value, four components. A closure is specialized on the operation and
//! the width, so running a node costs one indirect call. The nodes that
//! depend on parameters only run when the parameter values change; the
//! globals are loaded once per point; the rest run per point. Each closure
//! computes what its node computes in the column interpreter, by the same
//! functions (`ops.rs`), so the two give the same bits (the test
//! `point_program_matches_columns`).

use std::sync::Arc;

use shade_ir::{Global, Node, NodeId, Op, ShadeTree, Type, UnaryOp};

use crate::interp::{Batch, Env, ShadingPoint};
use crate::kernels::Real;
use crate::kernels::vec::V3;
use crate::ops::{self, Val};
use shade_math::scalar;

/// Where a point's globals come from.
pub(crate) trait PointSource<R>: Sync {
    fn global(&self, g: Global) -> Val<R>;
    /// Bit k set: light k reaches the point.
    fn visible(&self) -> u64;
}

impl<R: Real> PointSource<R> for ShadingPoint<R> {
    fn global(&self, g: Global) -> Val<R> {
        let v = ShadingPoint::global(self, g);
        [v[0], v[1], v[2], R::ZERO]
    }
    fn visible(&self) -> u64 {
        self.visible
    }
}

/// Point `i` of a batch.
pub(crate) struct BatchPoint<'b, R> {
    pub batch: &'b Batch<R>,
    pub i: usize,
}

impl<R: Real> PointSource<R> for BatchPoint<'_, R> {
    fn global(&self, g: Global) -> Val<R> {
        self.batch.global_column(g).at(self.i)
    }
    fn visible(&self) -> u64 {
        self.batch.visible.get(self.i).copied().unwrap_or(u64::MAX)
    }
}

/// What a step reads besides the registers.
pub(crate) struct Ctx<'a, R> {
    pub env: &'a Env<R>,
    pub tree: &'a ShadeTree,
    pub point: &'a dyn PointSource<R>,
}

/// One node, compiled: reads its operands' registers, writes its own.
type Step<R> = Arc<dyn Fn(&mut [Val<R>], &Ctx<'_, R>) + Send + Sync>;

/// A surface's tree compiled for one point at a time, in precision `R`.
#[derive(Clone)]
pub(crate) struct Program<R> {
    /// The nodes that depend on constants and parameters only.
    uniform: Vec<Step<R>>,
    /// The others but the globals, in the tree's order.
    varying: Vec<Step<R>>,
    /// The globals the tree reads, and their registers: loaded at each
    /// point before the steps run.
    globals: Vec<(usize, Global)>,
    root: usize,
    root_width: usize,
    nodes: usize,
}

impl<R> std::fmt::Debug for Program<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Program {{ {} uniform and {} varying steps }}", self.uniform.len(), self.varying.len())
    }
}

impl<R: Real> Program<R> {
    /// Compiles an expanded, verified tree; `params_only[k]`: node k
    /// depends on constants and parameters only.
    pub(crate) fn new(tree: &ShadeTree, params_only: &[bool]) -> Program<R> {
        let mut p = Program {
            uniform: Vec::new(),
            varying: Vec::new(),
            globals: Vec::new(),
            root: tree.root.index(),
            root_width: ops::value_width(tree.types[tree.root.index()]),
            nodes: tree.nodes.len(),
        };
        for (k, node) in tree.nodes.iter().enumerate() {
            if let Node::Global(g) = node {
                p.globals.push((k, *g));
                continue;
            }
            let step = compile::<R>(tree, k, node);
            if params_only[k] { p.uniform.push(step) } else { p.varying.push(step) }
        }
        p
    }

    pub(crate) fn registers(&self) -> usize {
        self.nodes
    }

    pub(crate) fn root(&self) -> (usize, usize) {
        (self.root, self.root_width)
    }

    /// Computes the registers of the nodes that depend on parameters only.
    pub(crate) fn run_uniform(&self, regs: &mut [Val<R>], env: &Env<R>, tree: &ShadeTree) {
        // No step of this list reads the point.
        let nowhere = ShadingPoint::<R>::default();
        let ctx = Ctx { env, tree, point: &nowhere };
        for step in &self.uniform {
            step(regs, &ctx);
        }
    }

    /// Computes the other registers at one point; the root's is the result.
    pub(crate) fn run_varying(&self, regs: &mut [Val<R>], env: &Env<R>, tree: &ShadeTree, point: &impl PointSource<R>) {
        for &(k, g) in &self.globals {
            regs[k] = point.global(g);
        }
        let ctx = Ctx { env, tree, point };
        for step in &self.varying {
            step(regs, &ctx);
        }
    }
}

// Every step reads and writes whole registers (one 16- or 32-byte move):
// a register written in parts and read whole, or the reverse, stalls the
// load (a failed store forward), at every node.

fn compile<R: Real>(tree: &ShadeTree, k: usize, node: &Node) -> Step<R> {
    let ty = tree.types[k];
    let w = ops::value_width(ty);
    let out = k;
    let z = R::ZERO;
    let ix = |a: &NodeId| a.index();
    match node {
        Node::Const(c) => {
            let (mut v, width) = ops::constant_comps::<R>(c);
            v[width..].fill(R::ZERO);
            Arc::new(move |r, _| r[out] = v)
        }
        Node::Param(q) => {
            let q = *q;
            Arc::new(move |r, cx| r[out] = ops::param_value(q, w, cx.env, cx.tree))
        }
        // `Program::new` loads globals itself (`run_varying`).
        Node::Global(_) => Arc::new(|_, _| {}),
        Node::Unary(UnaryOp::Neg, a) => map1(out, w, ix(a), scalar::neg),
        Node::Unary(UnaryOp::Not, a) => map1(out, 1, ix(a), ops::not),
        Node::Convert(a) if tree.types[a.index()] == Type::Float && ty == Type::Int => {
            map1(out, 1, ix(a), ops::float_to_int)
        }
        Node::Convert(a) => map1(out, w, ix(a), ops::identity),
        Node::Binary(op, a, b) => {
            let int = tree.types[a.index()] == Type::Int;
            let (a, b) = (ix(a), ix(b));
            macro_rules! m {
                ($f:expr) => {
                    map2(out, w, a, b, $f)
                };
            }
            ops::binary_node!(op, int, m)
        }
        Node::Select { cond, accept, reject } => {
            let (c, a, b) = (ix(cond), ix(accept), ix(reject));
            // Both sides have the node's width (unused components zero).
            Arc::new(move |r, _| {
                let from = if r[c][0] != R::ZERO { a } else { b };
                r[out] = r[from];
            })
        }
        Node::Splat(a) => {
            let a = ix(a);
            Arc::new(move |r, _| {
                let x = r[a][0];
                r[out] = std::array::from_fn(|j| if j < w { x } else { R::ZERO });
            })
        }
        Node::Compose(parts) => {
            // (register, component) of each component of the result.
            let mut from = Vec::new();
            for p in parts {
                for j in 0..ops::value_width(tree.types[p.index()]) {
                    from.push((p.index(), j));
                }
            }
            from.truncate(4);
            Arc::new(move |r, _| {
                let mut v = [R::ZERO; 4];
                for (j, &(p, c)) in from.iter().enumerate() {
                    v[j] = r[p][c];
                }
                r[out] = v;
            })
        }
        Node::Swizzle(a, s) => {
            let (a, s) = (ix(a), *s);
            Arc::new(move |r, _| {
                let a = r[a];
                let mut v = [R::ZERO; 4];
                for (j, &src) in s.indices().iter().enumerate() {
                    v[j] = a[src as usize & 3];
                }
                r[out] = v;
            })
        }
        Node::Call(op, args) | Node::Filtered(op, args) => {
            let op = *op;
            let regs: Vec<usize> = args.iter().map(ix).collect();
            macro_rules! m {
                (1, $f:expr) => {
                    map1(out, w, regs[0], $f)
                };
                (2, $f:expr) => {
                    map2(out, w, regs[0], regs[1], $f)
                };
                (3, $f:expr) => {
                    map3(out, w, [regs[0], regs[1], regs[2]], $f)
                };
            }
            ops::componentwise_builtin!(op, m, {
                match op {
                    // The usual heavy built-ins read their operands' registers
                    // directly; the rest through `call_at`.
                    Op::Fbm | Op::Turbulence => {
                        let dim = tree.types[args[0].index()].width();
                        let [p, o, l, g, f] = [0, 1, 2, 3, 4].map(|j| regs[j]);
                        Arc::new(move |r, _| {
                            r[out] = [ops::fractal_at(op, dim, &r[p], r[o][0], r[l][0], r[g][0], r[f][0]), z, z, z];
                        })
                    }
                    Op::Spline => {
                        let (x, knots) = (regs[0], regs[1..].to_vec());
                        Arc::new(move |r, _| r[out] = ops::spline_at(ty, r[x][0], knots.len(), |j| r[knots[j]]))
                    }
                    Op::Phong => Arc::new(move |r, cx| {
                        let at = |v: Val<R>| V3::new(v[0], v[1], v[2]);
                        let (p, i) = (cx.point.global(Global::P), cx.point.global(Global::I));
                        let v = |k: usize| ops::v3(&r[regs[k]]);
                        let (q, visible) = (r[regs[3]][0], cx.point.visible());
                        r[out] = ops::phong_at(v(0), v(1), v(2), q, v(4), at(p), at(i), visible, cx.env);
                    }),
                    _ => {
                        let arg_ty: Vec<Type> = args.iter().map(|a| tree.types[a.index()]).collect();
                        let nodes = args.clone();
                        macro_rules! at {
                            ($op:expr) => {
                                Arc::new(move |r, cx| {
                                    let bound = ops::bind($op, &nodes, cx.env, cx.tree);
                                    r[out] = ops::call_at($op, ty, |j| r[regs[j]], &arg_ty, &bound);
                                })
                            };
                        }
                        ops::call_at_op!(op, at, unreachable!("`{}` has no point evaluation", op.name()))
                    }
                }
            })
        }
    }
}

// The componentwise steps, one closure per width.

fn map1<R: Real>(out: usize, w: usize, a: usize, f: impl Fn(R) -> R + Copy + Send + Sync + 'static) -> Step<R> {
    let z = R::ZERO;
    match w {
        1 => Arc::new(move |r, _| {
            let x = r[a];
            r[out] = [f(x[0]), z, z, z];
        }),
        2 => Arc::new(move |r, _| {
            let x = r[a];
            r[out] = [f(x[0]), f(x[1]), z, z];
        }),
        3 => Arc::new(move |r, _| {
            let x = r[a];
            r[out] = [f(x[0]), f(x[1]), f(x[2]), z];
        }),
        _ => Arc::new(move |r, _| {
            let x = r[a];
            r[out] = x.map(f);
        }),
    }
}

fn map2<R: Real>(
    out: usize,
    w: usize,
    a: usize,
    b: usize,
    f: impl Fn(R, R) -> R + Copy + Send + Sync + 'static,
) -> Step<R> {
    let z = R::ZERO;
    match w {
        1 => Arc::new(move |r, _| {
            let (x, y) = (r[a], r[b]);
            r[out] = [f(x[0], y[0]), z, z, z];
        }),
        2 => Arc::new(move |r, _| {
            let (x, y) = (r[a], r[b]);
            r[out] = [f(x[0], y[0]), f(x[1], y[1]), z, z];
        }),
        3 => Arc::new(move |r, _| {
            let (x, y) = (r[a], r[b]);
            r[out] = [f(x[0], y[0]), f(x[1], y[1]), f(x[2], y[2]), z];
        }),
        _ => Arc::new(move |r, _| {
            let (x, y) = (r[a], r[b]);
            r[out] = std::array::from_fn(|j| f(x[j], y[j]));
        }),
    }
}

fn map3<R: Real>(
    out: usize,
    w: usize,
    a: [usize; 3],
    f: impl Fn(R, R, R) -> R + Copy + Send + Sync + 'static,
) -> Step<R> {
    let z = R::ZERO;
    Arc::new(move |r, _| {
        let (x, y, v) = (r[a[0]], r[a[1]], r[a[2]]);
        let mut o = [z; 4];
        for j in 0..w.min(4) {
            o[j] = f(x[j], y[j], v[j]);
        }
        r[out] = o;
    })
}
