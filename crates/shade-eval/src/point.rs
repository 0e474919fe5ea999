//! The point program: a surface's expanded tree as a flat list of
//! instructions over one point's registers.
//!
//! The column interpreter (`interp.rs`) spends its per-node costs (a
//! column to size, a match on the node, the uniform bookkeeping) once per
//! batch; for a batch of one point (`Surface::shade_point`, silhouettes,
//! small objects) they are most of the time. Here the tree is compiled once,
//! when the surface is made, into instructions that name their operands'
//! registers: a register is one value, up to four components on the stack.
//! The nodes that depend on parameters only run when the parameter values
//! change; the rest run per point. Each instruction computes what its node
//! computes in the column interpreter, by the same functions (`ops.rs`),
//! so the two give the same bits (the test `point_program_matches_columns`).

use shade_ir::{BinaryOp, Global, Node, NodeId, Op, ParamId, ShadeTree, Swizzle, Type, UnaryOp};

use crate::interp::{Batch, Env, ShadingPoint};
use crate::kernels::Real;
use crate::kernels::vec::V3;
use crate::ops::{self, Val};
use shade_math::scalar;

/// Where a point's globals come from.
pub(crate) trait PointSource<R> {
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

#[derive(Clone, Copy, Debug)]
enum Kind {
    Const,
    Param(ParamId),
    Global(Global),
    Neg,
    Not,
    ToInt,
    Copy,
    Binary(BinaryOp, bool),
    Select,
    Splat,
    Compose,
    Swizzle(Swizzle),
    Builtin(Op, Type),
}

/// One node: its register (`out`, the node's index), its value's width,
/// and its operands, `args[start..start + len]` of the program.
#[derive(Clone, Copy, Debug)]
struct Instr {
    out: u32,
    w: u8,
    kind: Kind,
    start: u32,
    len: u32,
}

/// A surface's tree compiled for one point at a time.
#[derive(Clone, Debug)]
pub(crate) struct Program {
    /// The nodes that depend on constants and parameters only.
    uniform: Vec<Instr>,
    /// The others, in the tree's order.
    varying: Vec<Instr>,
    /// Operand registers, and (in step) their nodes, types and widths.
    args: Vec<u32>,
    arg_nodes: Vec<NodeId>,
    arg_types: Vec<Type>,
    arg_widths: Vec<u8>,
    root: usize,
    root_width: usize,
    nodes: usize,
}

impl Program {
    /// Compiles an expanded, verified tree; `params_only[k]`: node k
    /// depends on constants and parameters only.
    pub(crate) fn new(tree: &ShadeTree, params_only: &[bool]) -> Program {
        let mut p = Program {
            uniform: Vec::new(),
            varying: Vec::new(),
            args: Vec::new(),
            arg_nodes: Vec::new(),
            arg_types: Vec::new(),
            arg_widths: Vec::new(),
            root: tree.root.index(),
            root_width: ops::value_width(tree.types[tree.root.index()]),
            nodes: tree.nodes.len(),
        };
        for (k, node) in tree.nodes.iter().enumerate() {
            let ty = tree.types[k];
            let one = |a: &NodeId| std::slice::from_ref(a).to_vec();
            let (kind, operands): (Kind, Vec<NodeId>) = match node {
                Node::Const(_) => (Kind::Const, Vec::new()),
                Node::Param(q) => (Kind::Param(*q), Vec::new()),
                Node::Global(g) => (Kind::Global(*g), Vec::new()),
                Node::Unary(UnaryOp::Neg, a) => (Kind::Neg, one(a)),
                Node::Unary(UnaryOp::Not, a) => (Kind::Not, one(a)),
                Node::Binary(op, a, b) => (Kind::Binary(*op, tree.types[a.index()] == Type::Int), vec![*a, *b]),
                Node::Select { cond, accept, reject } => (Kind::Select, vec![*cond, *accept, *reject]),
                Node::Convert(a) if tree.types[a.index()] == Type::Float && ty == Type::Int => (Kind::ToInt, one(a)),
                Node::Convert(a) => (Kind::Copy, one(a)),
                Node::Splat(a) => (Kind::Splat, one(a)),
                Node::Compose(parts) => (Kind::Compose, parts.clone()),
                Node::Swizzle(a, s) => (Kind::Swizzle(*s), one(a)),
                Node::Call(op, args) | Node::Filtered(op, args) => (Kind::Builtin(*op, ty), args.clone()),
            };
            let start = p.args.len() as u32;
            for a in &operands {
                p.args.push(a.index() as u32);
                p.arg_nodes.push(*a);
                p.arg_types.push(tree.types[a.index()]);
                p.arg_widths.push(ops::value_width(tree.types[a.index()]) as u8);
            }
            let ins = Instr { out: k as u32, w: ops::value_width(ty) as u8, kind, start, len: operands.len() as u32 };
            if params_only[k] { p.uniform.push(ins) } else { p.varying.push(ins) }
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
    pub(crate) fn run_uniform<R: Real>(&self, regs: &mut [Val<R>], env: &Env<R>, tree: &ShadeTree) {
        // No instruction of this list reads the point.
        let nowhere = ShadingPoint::<R>::default();
        self.run(&self.uniform, regs, env, tree, &nowhere);
    }

    /// Computes the other registers at one point; the root's is the result.
    pub(crate) fn run_varying<R: Real>(
        &self,
        regs: &mut [Val<R>],
        env: &Env<R>,
        tree: &ShadeTree,
        point: &impl PointSource<R>,
    ) {
        self.run(&self.varying, regs, env, tree, point);
    }

    fn run<R: Real>(
        &self,
        list: &[Instr],
        regs: &mut [Val<R>],
        env: &Env<R>,
        tree: &ShadeTree,
        point: &impl PointSource<R>,
    ) {
        for ins in list {
            let (start, len) = (ins.start as usize, ins.len as usize);
            let args = &self.args[start..start + len];
            let reg = |k: usize| regs[args[k] as usize];
            let arg = |k: usize| args[k] as usize;
            let (w, out) = (ins.w as usize, ins.out as usize);
            // The componentwise kinds write their register component by
            // component (`continue`); the others make a whole value.
            let v: Val<R> = match ins.kind {
                Kind::Const => match &tree.nodes[ins.out as usize] {
                    Node::Const(c) => {
                        let (mut comps, width) = ops::constant_comps::<R>(c);
                        comps[width..].fill(R::ZERO);
                        comps
                    }
                    _ => [R::ZERO; 4],
                },
                Kind::Param(q) => ops::param_value(q, w, env, tree),
                Kind::Global(g) => point.global(g),
                Kind::Neg => {
                    map1(regs, out, w, arg(0), scalar::neg);
                    continue;
                }
                Kind::Not => {
                    map1(regs, out, 1, arg(0), ops::not);
                    continue;
                }
                Kind::ToInt => {
                    map1(regs, out, 1, arg(0), ops::float_to_int);
                    continue;
                }
                Kind::Copy => {
                    map1(regs, out, w, arg(0), ops::identity);
                    continue;
                }
                Kind::Binary(op, int) => {
                    let (x, y) = (arg(0), arg(1));
                    macro_rules! m {
                        ($f:expr) => {
                            map2(regs, out, w, x, y, $f)
                        };
                    }
                    ops::binary_node!(op, int, m);
                    continue;
                }
                Kind::Select => {
                    let pick = regs[arg(0)][0] != R::ZERO;
                    map1(regs, out, w, if pick { arg(1) } else { arg(2) }, ops::identity);
                    continue;
                }
                Kind::Splat => {
                    let x = regs[arg(0)][0];
                    for c in 0..w.min(4) {
                        regs[out][c] = x;
                    }
                    continue;
                }
                Kind::Compose => {
                    let mut v = [R::ZERO; 4];
                    let mut c = 0;
                    for (k, &a) in args.iter().enumerate() {
                        let part = regs[a as usize];
                        for x in part.iter().take(self.arg_widths[start + k] as usize) {
                            if c < 4 {
                                v[c] = *x;
                            }
                            c += 1;
                        }
                    }
                    v
                }
                Kind::Swizzle(s) => {
                    let a = reg(0);
                    let mut v = [R::ZERO; 4];
                    for (k, &src) in s.indices().iter().enumerate() {
                        v[k] = a[src as usize & 3];
                    }
                    v
                }
                Kind::Builtin(op, ty) => {
                    macro_rules! m {
                        (1, $f:expr) => {{
                            map1(regs, out, w, arg(0), $f);
                            continue;
                        }};
                        (2, $f:expr) => {{
                            map2(regs, out, w, arg(0), arg(1), $f);
                            continue;
                        }};
                        (3, $f:expr) => {{
                            map3(regs, out, w, [arg(0), arg(1), arg(2)], $f);
                            continue;
                        }};
                    }
                    ops::componentwise_builtin!(op, m, {
                        // Operands on the stack for the usual arities.
                        const INLINE: usize = 8;
                        let (stack, heap): ([Val<R>; INLINE], Vec<Val<R>>);
                        let vals: &[Val<R>] = if len <= INLINE {
                            stack = std::array::from_fn(|k| if k < len { reg(k) } else { [R::ZERO; 4] });
                            &stack[..len]
                        } else {
                            heap = args.iter().map(|&a| regs[a as usize]).collect();
                            &heap
                        };
                        if op == Op::Phong {
                            let (p, i) = (point.global(Global::P), point.global(Global::I));
                            let at = |v: Val<R>| V3::new(v[0], v[1], v[2]);
                            ops::phong_at(vals, at(p), at(i), point.visible(), env)
                        } else {
                            let arg_ty = &self.arg_types[start..start + len];
                            let nodes = &self.arg_nodes[start..start + len];
                            ops::call_at(op, ty, vals, arg_ty, nodes, env, tree)
                        }
                    })
                }
            };
            for (r, x) in regs[out].iter_mut().zip(v) {
                *r = x;
            }
        }
    }
}

// Componentwise results are written a component at a time, and read so
// by the next componentwise node: a whole register built on the stack and
// stored at once stalls the load that follows (a failed store forward per
// node).

#[inline(always)]
fn map1<R: Real>(regs: &mut [Val<R>], out: usize, w: usize, a: usize, f: impl Fn(R) -> R) {
    for c in 0..w.min(4) {
        let x = regs[a][c];
        regs[out][c] = f(x);
    }
}

#[inline(always)]
fn map2<R: Real>(regs: &mut [Val<R>], out: usize, w: usize, a: usize, b: usize, f: impl Fn(R, R) -> R) {
    for c in 0..w.min(4) {
        let (x, y) = (regs[a][c], regs[b][c]);
        regs[out][c] = f(x, y);
    }
}

#[inline(always)]
fn map3<R: Real>(regs: &mut [Val<R>], out: usize, w: usize, a: [usize; 3], f: impl Fn(R, R, R) -> R) {
    for c in 0..w.min(4) {
        let (x, y, z) = (regs[a[0]][c], regs[a[1]][c], regs[a[2]][c]);
        regs[out][c] = f(x, y, z);
    }
}
