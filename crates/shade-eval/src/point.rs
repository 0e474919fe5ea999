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
//! globals are loaded once per point; the rest run per point. What keeps
//! a node cheap: registers read without bounds checks (checked once per
//! run, [`Regs`]) and written whole in one store; the cheap componentwise
//! ops on all four components at once (`lanes*`). Each closure
//! computes what its node computes in the column interpreter, by the same
//! functions (`ops.rs`), so the two give the same bits (the test
//! `point_program_matches_columns`).

use std::sync::Arc;

use shade_ir::{Global, Node, NodeId, Op, ShadeTree, Type, UnaryOp};

use crate::interp::{Batch, Env, ShadingPoint};
use crate::kernels::Real;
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
    /// Bit k set: light k reaches the point.
    pub visible: u64,
}

/// One node, compiled: reads its operands' registers, writes its own. A
/// box, not an `Arc`: calling through an `Arc<dyn Fn>` first finds the
/// closure past the counts, from the alignment its vtable holds, at every
/// node.
type Step<R> = Box<dyn Fn(&mut Regs<'_, R>, &Ctx<'_, R>) + Send + Sync>;

/// The registers of one run of a [`Program`]'s steps, read and written
/// without a bounds check.
///
/// Invariant: a `Regs` is made only by [`Regs::of`], which checks that it
/// holds at least the program's [`Program::registers`], and is passed only
/// to that program's steps; `Program::new` checks that every register a
/// step reads or writes is below that count.
pub(crate) struct Regs<'a, R> {
    r: &'a mut [Val<R>],
}

impl<'a, R> Regs<'a, R> {
    fn of(r: &'a mut [Val<R>], program: &Program<R>) -> Regs<'a, R> {
        assert!(r.len() >= program.registers, "{} registers for a program of {}", r.len(), program.registers);
        Regs { r }
    }
}

impl<R: Real> Regs<'_, R> {
    /// Writes register `k` whole, in one store where the machine has one
    /// for four f32 (two for f64): the next step may read it whole, and a
    /// load that spans several smaller stores waits for them to retire
    /// (a failed store forward) instead of taking its value from them.
    #[inline(always)]
    fn set(&mut self, k: usize, v: Val<R>) {
        debug_assert!(k < self.r.len());
        // SAFETY: as for `index`.
        let dst = unsafe { self.r.get_unchecked_mut(k) };
        #[cfg(target_arch = "x86_64")]
        {
            use std::any::TypeId;
            use std::arch::x86_64::{_mm_setr_pd, _mm_setr_ps, _mm_storeu_pd, _mm_storeu_ps};
            let at = dst.as_mut_ptr();
            if TypeId::of::<R>() == TypeId::of::<f32>() {
                // SAFETY: `R` is `f32`, and `dst` four of them; SSE is
                // part of x86_64.
                unsafe {
                    let [a, b, c, d]: [f32; 4] = std::mem::transmute_copy(&v);
                    _mm_storeu_ps(at.cast(), _mm_setr_ps(a, b, c, d));
                }
                return;
            }
            if TypeId::of::<R>() == TypeId::of::<f64>() {
                // SAFETY: as above, with four `f64` (SSE2 is part of x86_64).
                unsafe {
                    let [a, b, c, d]: [f64; 4] = std::mem::transmute_copy(&v);
                    _mm_storeu_pd(at.cast(), _mm_setr_pd(a, b));
                    _mm_storeu_pd(at.cast::<f64>().add(2), _mm_setr_pd(c, d));
                }
                return;
            }
        }
        *dst = v;
    }
}

impl<R> std::ops::Index<usize> for Regs<'_, R> {
    type Output = Val<R>;
    #[inline(always)]
    fn index(&self, k: usize) -> &Val<R> {
        debug_assert!(k < self.r.len());
        // SAFETY: `k` is a register of the program whose steps this run
        // serves, and there are at least that many (the type's invariant).
        unsafe { self.r.get_unchecked(k) }
    }
}

/// A surface's tree compiled for one point at a time, in precision `R`.
#[derive(Clone)]
pub(crate) struct Program<R> {
    /// The nodes that depend on constants and parameters only.
    uniform: Arc<[Step<R>]>,
    /// The others but the globals, in the tree's order.
    varying: Arc<[Step<R>]>,
    /// The globals the tree reads, and their registers: loaded at each
    /// point before the steps run.
    globals: Vec<(usize, Global)>,
    root: usize,
    root_width: usize,
    /// Registers: one a node, and past them `P` and `I` where `phong`
    /// reads them and the tree has no node for them.
    registers: usize,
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
        let mut globals = Vec::new();
        for (k, node) in tree.nodes.iter().enumerate() {
            if let Node::Global(g) = node {
                globals.push((k, *g));
            }
        }
        // `phong` reads the point's position and the view direction: from
        // their nodes' registers, or from registers of their own past the
        // nodes', loaded with the other globals.
        let mut registers = tree.nodes.len();
        let mut register_of = |g: Global| match globals.iter().find(|(_, h)| *h == g) {
            Some(&(k, _)) => k,
            None => {
                globals.push((registers, g));
                registers += 1;
                registers - 1
            }
        };
        let has_phong = tree.nodes.iter().any(|n| matches!(n, Node::Call(Op::Phong, _) | Node::Filtered(Op::Phong, _)));
        let lit = if has_phong { [register_of(Global::P), register_of(Global::I)] } else { [0, 0] };
        let (mut uniform, mut varying) = (Vec::new(), Vec::new());
        for (k, node) in tree.nodes.iter().enumerate() {
            // `Regs`' invariant: a step writes register `k` and reads
            // registers of earlier nodes or `lit`'s, all below `registers`.
            assert!(node.operands().iter().all(|a| a.index() < k), "node %{k} reads a later node");
            assert!(lit.iter().all(|&r| r < registers));
            if matches!(node, Node::Global(_)) {
                continue;
            }
            let step = compile::<R>(tree, k, node, lit);
            if params_only[k] { uniform.push(step) } else { varying.push(step) }
        }
        Program {
            uniform: uniform.into(),
            varying: varying.into(),
            globals,
            root: tree.root.index(),
            root_width: ops::value_width(tree.types[tree.root.index()]),
            registers,
        }
    }

    pub(crate) fn registers(&self) -> usize {
        self.registers
    }

    pub(crate) fn root(&self) -> (usize, usize) {
        (self.root, self.root_width)
    }

    /// Computes the registers of the nodes that depend on parameters only.
    pub(crate) fn run_uniform(&self, regs: &mut [Val<R>], env: &Env<R>, tree: &ShadeTree) {
        // No step of this list reads the point.
        let ctx = Ctx { env, tree, visible: 0 };
        let mut regs = Regs::of(regs, self);
        for step in self.uniform.iter() {
            step(&mut regs, &ctx);
        }
    }

    /// Computes the other registers at one point; the root's is the result.
    pub(crate) fn run_varying(&self, regs: &mut [Val<R>], env: &Env<R>, tree: &ShadeTree, point: &impl PointSource<R>) {
        let mut regs = Regs::of(regs, self);
        for &(k, g) in &self.globals {
            regs.set(k, point.global(g));
        }
        let ctx = Ctx { env, tree, visible: point.visible() };
        for step in self.varying.iter() {
            step(&mut regs, &ctx);
        }
    }
}

// Every step writes its register whole (`Regs::set`): a register written
// in parts and read whole stalls the load (a failed store forward), at
// every node.

/// Node `k` as a step; `lit`: the registers of `P` and `I`, for `phong`.
fn compile<R: Real>(tree: &ShadeTree, k: usize, node: &Node, lit: [usize; 2]) -> Step<R> {
    let ty = tree.types[k];
    let w = ops::value_width(ty);
    let out = k;
    let z = R::ZERO;
    let ix = |a: &NodeId| a.index();
    match node {
        Node::Const(c) => {
            let (mut v, width) = ops::constant_comps::<R>(c);
            v[width..].fill(R::ZERO);
            Box::new(move |r, _| r.set(out, v))
        }
        Node::Param(q) => {
            let q = *q;
            Box::new(move |r, cx| r.set(out, ops::param_value(q, w, cx.env, cx.tree)))
        }
        // `Program::new` loads globals itself (`run_varying`).
        Node::Global(_) => Box::new(|_, _| {}),
        Node::Unary(UnaryOp::Neg, a) => lanes1(out, w, ix(a), scalar::neg),
        Node::Unary(UnaryOp::Not, a) => map1(out, 1, ix(a), ops::not),
        Node::Convert(a) if tree.types[a.index()] == Type::Float && ty == Type::Int => {
            map1(out, 1, ix(a), ops::float_to_int)
        }
        Node::Convert(a) => map1(out, w, ix(a), ops::identity),
        Node::Binary(op, a, b) => {
            let int = tree.types[a.index()] == Type::Int;
            let (a, b) = (ix(a), ix(b));
            let lanes = !int && !matches!(op, shade_ir::BinaryOp::Div | shade_ir::BinaryOp::Rem);
            macro_rules! m {
                ($f:expr) => {
                    if lanes { lanes2(out, w, a, b, $f) } else { map2(out, w, a, b, $f) }
                };
            }
            ops::binary_node!(op, int, m)
        }
        Node::Select { cond, accept, reject } => {
            let (c, a, b) = (ix(cond), ix(accept), ix(reject));
            // Both sides have the node's width (unused components zero).
            Box::new(move |r, _| {
                let from = if r[c][0] != R::ZERO { a } else { b };
                r.set(out, r[from]);
            })
        }
        Node::Splat(a) => {
            let a = ix(a);
            match w {
                1 => Box::new(move |r, _| r.set(out, [r[a][0], z, z, z])),
                2 => Box::new(move |r, _| r.set(out, [r[a][0], r[a][0], z, z])),
                3 => Box::new(move |r, _| r.set(out, [r[a][0], r[a][0], r[a][0], z])),
                _ => Box::new(move |r, _| r.set(out, [r[a][0]; 4])),
            }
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
            Box::new(move |r, _| {
                let mut v = [R::ZERO; 4];
                for (j, &(p, c)) in from.iter().enumerate() {
                    v[j] = r[p][c];
                }
                r.set(out, v);
            })
        }
        Node::Swizzle(a, s) => {
            let (a, s) = (ix(a), *s);
            Box::new(move |r, _| {
                let a = r[a];
                let mut v = [R::ZERO; 4];
                for (j, &src) in s.indices().iter().enumerate() {
                    v[j] = a[src as usize & 3];
                }
                r.set(out, v);
            })
        }
        Node::Call(op, args) | Node::Filtered(op, args) => {
            let op = *op;
            let regs: Vec<usize> = args.iter().map(ix).collect();
            // The built-ins that compile to a few instructions without a
            // branch or a call run on all four components at once.
            let lanes = matches!(op, Op::Abs | Op::Saturate | Op::Min | Op::Max | Op::Step | Op::Clamp | Op::Mix);
            macro_rules! m {
                (1, $f:expr) => {
                    if lanes { lanes1(out, w, regs[0], $f) } else { map1(out, w, regs[0], $f) }
                };
                (2, $f:expr) => {
                    if lanes { lanes2(out, w, regs[0], regs[1], $f) } else { map2(out, w, regs[0], regs[1], $f) }
                };
                (3, $f:expr) => {
                    if lanes {
                        lanes3(out, w, [regs[0], regs[1], regs[2]], $f)
                    } else {
                        map3(out, w, [regs[0], regs[1], regs[2]], $f)
                    }
                };
            }
            ops::componentwise_builtin!(op, m, {
                match op {
                    // The usual heavy built-ins read their operands' registers
                    // directly; the rest through `call_at`.
                    Op::Fbm | Op::Turbulence => {
                        let dim = tree.types[args[0].index()].width();
                        let [p, o, l, g, f] = [0, 1, 2, 3, 4].map(|j| regs[j]);
                        Box::new(move |r, _| {
                            r.set(out, [ops::fractal_at(op, dim, &r[p], r[o][0], r[l][0], r[g][0], r[f][0]), z, z, z]);
                        })
                    }
                    Op::Spline => {
                        let (x, knots) = (regs[0], regs[1..].to_vec());
                        Box::new(move |r, _| r.set(out, ops::spline_at(ty, r[x][0], knots.len(), |j| r[knots[j]])))
                    }
                    Op::Phong => {
                        let [ka, kd, ks, q, n] = [0, 1, 2, 3, 4].map(|j| regs[j]);
                        let [p, i] = lit;
                        Box::new(move |r, cx| {
                            let v = |k: usize| ops::v3(&r[k]);
                            r.set(
                                out,
                                ops::phong_at(v(ka), v(kd), v(ks), r[q][0], v(n), v(p), v(i), cx.visible, cx.env),
                            );
                        })
                    }
                    _ => {
                        let arg_ty: Vec<Type> = args.iter().map(|a| tree.types[a.index()]).collect();
                        let nodes = args.clone();
                        macro_rules! at {
                            ($op:expr) => {
                                Box::new(move |r, cx| {
                                    let bound = ops::bind($op, &nodes, cx.env, cx.tree);
                                    r.set(out, ops::call_at($op, ty, |j| r[regs[j]], &arg_ty, &bound));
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
        1 => Box::new(move |r, _| {
            let x = r[a];
            r.set(out, [f(x[0]), z, z, z]);
        }),
        2 => Box::new(move |r, _| {
            let x = r[a];
            r.set(out, [f(x[0]), f(x[1]), z, z]);
        }),
        3 => Box::new(move |r, _| {
            let x = r[a];
            r.set(out, [f(x[0]), f(x[1]), f(x[2]), z]);
        }),
        _ => Box::new(move |r, _| {
            let x = r[a];
            r.set(out, x.map(f));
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
        1 => Box::new(move |r, _| {
            let (x, y) = (r[a], r[b]);
            r.set(out, [f(x[0], y[0]), z, z, z]);
        }),
        2 => Box::new(move |r, _| {
            let (x, y) = (r[a], r[b]);
            r.set(out, [f(x[0], y[0]), f(x[1], y[1]), z, z]);
        }),
        3 => Box::new(move |r, _| {
            let (x, y) = (r[a], r[b]);
            r.set(out, [f(x[0], y[0]), f(x[1], y[1]), f(x[2], y[2]), z]);
        }),
        _ => Box::new(move |r, _| {
            let (x, y) = (r[a], r[b]);
            r.set(out, std::array::from_fn(|j| f(x[j], y[j])));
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
    Box::new(move |r, _| {
        let (x, y, v) = (r[a[0]], r[a[1]], r[a[2]]);
        let mut o = [z; 4];
        for j in 0..w.min(4) {
            o[j] = f(x[j], y[j], v[j]);
        }
        r.set(out, o);
    })
}

// The componentwise steps of cheap functions: `f` of all four components,
// which the compiler turns into vector instructions, and the components
// past the width `W` zeroed (`keep`), `W` a constant per step (`by_width!`).

/// `$at::<R, W>(args...)` with `W` the width `$w` (1 to 4).
macro_rules! by_width {
    ($w:expr, $at:ident($($arg:expr),*)) => {
        match $w {
            1 => $at::<R, 1>($($arg),*),
            2 => $at::<R, 2>($($arg),*),
            3 => $at::<R, 3>($($arg),*),
            _ => $at::<R, 4>($($arg),*),
        }
    };
}

/// `v` with the components past `W` zeroed.
#[inline(always)]
fn keep<R: Real, const W: usize>(v: Val<R>) -> Val<R> {
    std::array::from_fn(|j| if j < W { v[j] } else { R::ZERO })
}

fn lanes1<R: Real>(out: usize, w: usize, a: usize, f: impl Fn(R) -> R + Copy + Send + Sync + 'static) -> Step<R> {
    fn at<R: Real, const W: usize>(out: usize, a: usize, f: impl Fn(R) -> R + Copy + Send + Sync + 'static) -> Step<R> {
        Box::new(move |r, _| {
            r.set(out, keep::<R, W>(r[a].map(f)));
        })
    }
    by_width!(w, at(out, a, f))
}

fn lanes2<R: Real>(
    out: usize,
    w: usize,
    a: usize,
    b: usize,
    f: impl Fn(R, R) -> R + Copy + Send + Sync + 'static,
) -> Step<R> {
    fn at<R: Real, const W: usize>(
        out: usize,
        a: usize,
        b: usize,
        f: impl Fn(R, R) -> R + Copy + Send + Sync + 'static,
    ) -> Step<R> {
        Box::new(move |r, _| {
            let (x, y) = (r[a], r[b]);
            r.set(out, keep::<R, W>(std::array::from_fn(|j| f(x[j], y[j]))));
        })
    }
    by_width!(w, at(out, a, b, f))
}

fn lanes3<R: Real>(
    out: usize,
    w: usize,
    a: [usize; 3],
    f: impl Fn(R, R, R) -> R + Copy + Send + Sync + 'static,
) -> Step<R> {
    fn at<R: Real, const W: usize>(
        out: usize,
        a: [usize; 3],
        f: impl Fn(R, R, R) -> R + Copy + Send + Sync + 'static,
    ) -> Step<R> {
        Box::new(move |r, _| {
            let (x, y, u) = (r[a[0]], r[a[1]], r[a[2]]);
            r.set(out, keep::<R, W>(std::array::from_fn(|j| f(x[j], y[j], u[j]))));
        })
    }
    by_width!(w, at(out, a, f))
}
