//! Derivative expansion: gives every filtering built-in its footprint.
//!
//! Filtering built-ins (`fbm`, `turbulence`, `checker`, `brick_mortar`,
//! `sample`, `sample_normal`, `filterwidth`) need the screen-space
//! derivatives of their coordinate, and `bump` the derivatives of its height
//! along the surface parameters u and v. [`expand`] computes them by forward
//! differentiation of the expression that produced the coordinate, seeded by
//! the renderer's differentials (`dPdx`, `duvdx`, ... and `dPdu`, `dPdv`), and
//! rewrites each such `Node::Call` into a `Node::Filtered`: its filtered
//! form, whose operands are those of the built-in's filtered overload
//! (`Overload::is_filtered`), footprint included. Nothing else writes a
//! `Node::Filtered`, and back ends only see expanded trees
//! (`verify_expanded` holds for what [`expand`] returns).
//!
//! Arithmetic, swizzles, selects and smooth elementwise functions are
//! differentiated analytically, so a coordinate like `P * 1e4` keeps an exact
//! footprint far from the origin. Everything else (noise, patterns, texture
//! lookups, mappings) uses a forward difference over the footprint itself,
//! `f(a + da) - f(a)`, as a GPU's quad derivatives do: finite, and free of
//! cancellation because those functions' values are of order one. The
//! angular coordinate of `cylindrical` and `spherical` is periodic, so its
//! difference is taken the short way round (across the seam it would
//! otherwise be a whole period).

/// Bump's forward-difference step, relative to max|P_i| / |dP/du| (2^-16):
/// the step moves P by 2^-16 |P|, 128 ulps of f32.
pub const BUMP_STEP_REL: f64 = 1.0 / 65536.0;

mod band;

use crate::bandlimit::{self, Filter};
use crate::builder::Builder;
use crate::builtins::Op;
use crate::ir::{BinaryOp, Constant, Node, NodeId, ShadeTree, Swizzle, UnaryOp};
use crate::types::{Global, Type};

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Dir {
    X,
    Y,
    U,
    V,
}

const DIRS: [Dir; 4] = [Dir::X, Dir::Y, Dir::U, Dir::V];

/// Whether a tree's filtering built-ins are all in their filtered form
/// (no `Node::Call` of a filtering op is left).
pub fn is_expanded(tree: &ShadeTree) -> bool {
    tree.nodes.iter().all(|n| !needs_expansion(n))
}

/// Whether `node` is a filtering built-in still in its source form.
fn needs_expansion(node: &Node) -> bool {
    matches!(node, Node::Call(op, _) if op.is_filtering())
}

/// Which operand of a filtering built-in's source form is its coordinate,
/// and which derivative directions it needs (`None` for any other node).
fn filtered_operand(node: &Node) -> Option<(usize, &'static [Dir])> {
    match node {
        Node::Call(op, _) if op.is_filtering() => Some(match op {
            Op::Sample | Op::SampleNormal | Op::SampleData => (1, &[Dir::X, Dir::Y]),
            Op::Bump => (0, &[Dir::U, Dir::V]),
            _ => (0, &[Dir::X, Dir::Y]),
        }),
        _ => None,
    }
}

fn differentiable(ty: Type) -> bool {
    ty.is_float_like()
}

/// Rewrites `tree` so that every filtering call carries its footprint.
/// Expanding an expanded tree returns it unchanged.
pub fn expand(tree: &ShadeTree) -> ShadeTree {
    if is_expanded(tree) {
        return tree.clone();
    }
    expand_with(tree, false)
}

/// [`expand`], then, for [`Filter::Bandlimit`], every nonlinear function
/// of a value that varies over the footprint replaced by its smoothed
/// mean ([`crate::bandlimit`]). `Off` and `Footprint` give [`expand`]'s
/// tree (`Off` is the renderer's zero footprint, not a different tree).
/// Band-limiting takes the checker's tree, before any expansion.
pub fn expand_filtered(tree: &ShadeTree, filter: Filter) -> ShadeTree {
    match filter {
        Filter::Bandlimit => expand_with(tree, true),
        Filter::Off | Filter::Footprint => expand(tree),
    }
}

fn expand_with(tree: &ShadeTree, band: bool) -> ShadeTree {
    let n = tree.nodes.len();
    // need[d][i]: node i's derivative along d is used.
    let mut need = vec![vec![false; n]; 4];
    for i in (0..n).rev() {
        if let (Some((k, dirs)), Node::Call(_, args)) = (filtered_operand(&tree.nodes[i]), &tree.nodes[i]) {
            for d in dirs {
                need[*d as usize][args[k].index()] = true;
            }
        }
        if band && differentiable(tree.types[i]) {
            // Every value's deviation may be read (unused derivatives are
            // dropped with the other dead nodes).
            need[Dir::X as usize][i] = true;
            need[Dir::Y as usize][i] = true;
        }
        for d in 0..4 {
            if need[d][i] {
                for op in tree.nodes[i].operands() {
                    if differentiable(tree.types[op.index()]) {
                        need[d][op.index()] = true;
                    }
                }
            }
        }
    }
    let mut x = Expander {
        tree,
        b: Builder::new(),
        map: vec![NodeId(0); n],
        deriv: vec![vec![None; n]; 4],
        steps: [None, None],
        band,
        val: vec![NodeId(0); n],
        dev: vec![None; n],
        clean: vec![true; n],
    };
    x.b.params = tree.params.clone();
    x.b.textures = tree.textures.clone();
    x.b.projectors = tree.projectors.clone();
    for i in 0..n {
        x.copy(i);
        for d in DIRS {
            if need[d as usize][i] {
                let dv = x.derivative(i, d);
                x.deriv[d as usize][i] = dv;
            }
        }
        if band {
            x.band(i);
        }
    }
    let root = if band { x.val[tree.root.index()] } else { x.map[tree.root.index()] };
    x.b.finish(tree.name.clone(), tree.span, tree.docs.clone(), root)
}

struct Expander<'t> {
    tree: &'t ShadeTree,
    b: Builder,
    map: Vec<NodeId>,
    /// Derivative of each old node along each direction, in the new tree;
    /// `None` is zero.
    deriv: Vec<Vec<Option<NodeId>>>,
    /// Runtime step sizes along u and v for differences.
    steps: [Option<NodeId>; 2],
    /// Band-limiting: each old node's band-limited value (`map` keeps
    /// the plain one, which derivatives differentiate), its deviation over
    /// the footprint (`None` is zero), and whether no smoothed or noise
    /// node is upstream of it (its deviation is then its gradient's).
    band: bool,
    val: Vec<NodeId>,
    dev: Vec<Option<NodeId>>,
    clean: Vec<bool>,
}

impl Expander<'_> {
    fn span(&self, i: usize) -> shade_diag::Span {
        self.tree.spans[i]
    }

    fn add(&mut self, node: Node, ty: Type, i: usize) -> NodeId {
        self.b.add(node, ty, self.span(i)).0
    }

    fn konst(&mut self, c: Constant, i: usize) -> NodeId {
        self.b.constant_node(c, self.span(i))
    }

    fn zero(&mut self, ty: Type, i: usize) -> NodeId {
        let c = if ty == Type::Float { Constant::Float(0.0) } else { Constant::from_components(ty, &[0.0; 4]) };
        self.konst(c, i)
    }

    fn global(&mut self, g: Global, i: usize) -> NodeId {
        self.add(Node::Global(g), g.ty(), i)
    }

    fn bin(&mut self, op: BinaryOp, a: NodeId, b: NodeId, i: usize) -> NodeId {
        let ty = self.b.ty(a);
        self.add(Node::Binary(op, a, b), ty, i)
    }

    fn call(&mut self, op: Op, args: Vec<NodeId>, ty: Type, i: usize) -> NodeId {
        self.add(Node::Call(op, args), ty, i)
    }

    /// `a * s` where `s` is a float and `a` any float-like value.
    fn scale(&mut self, a: NodeId, s: NodeId, i: usize) -> NodeId {
        let ty = self.b.ty(a);
        let s = if ty == Type::Float { s } else { self.add(Node::Splat(s), ty, i) };
        self.bin(BinaryOp::Mul, a, s, i)
    }

    fn float(&mut self, x: f64, i: usize) -> NodeId {
        self.konst(Constant::Float(x), i)
    }

    /// `|dx| + |dy|` of old node `k`, componentwise (zero without derivatives).
    fn width(&mut self, k: usize, i: usize) -> NodeId {
        let ty = self.tree.types[k];
        let dx = self.deriv[Dir::X as usize][k];
        let dy = self.deriv[Dir::Y as usize][k];
        match (dx, dy) {
            (None, None) => self.zero(ty, i),
            (a, b) => {
                let mut acc = None;
                for d in [a, b].into_iter().flatten() {
                    let abs = self.call(Op::Abs, vec![d], ty, i);
                    acc = Some(match acc {
                        None => abs,
                        Some(s) => self.bin(BinaryOp::Add, s, abs, i),
                    });
                }
                acc.unwrap_or_else(|| self.zero(ty, i))
            }
        }
    }

    fn copy(&mut self, i: usize) {
        let node = self.tree.nodes[i].map_operands(|o| self.map[o.index()]);
        let ty = self.tree.types[i];
        let old_args = match &self.tree.nodes[i] {
            Node::Call(_, args) => args.clone(),
            _ => Vec::new(),
        };
        let new = match node {
            Node::Call(op, args) if op.is_filtering() => {
                let args = self.expanded_args(op, &args, &old_args, i);
                self.add(Node::Filtered(op, args), ty, i)
            }
            node => self.add(node, ty, i),
        };
        self.map[i] = new;
    }

    fn expanded_args(&mut self, op: Op, args: &[NodeId], old: &[NodeId], i: usize) -> Vec<NodeId> {
        let mut out = args.to_vec();
        match op {
            Op::Fbm | Op::Turbulence => {
                let k = old[0].index();
                let mut fp = None;
                for d in [Dir::X, Dir::Y] {
                    if let Some(dv) = self.deriv[d as usize][k] {
                        let ty = self.b.ty(dv);
                        let sq = self.call(Op::Dot, vec![dv, dv], Type::Float, i);
                        let _ = ty;
                        fp = Some(match fp {
                            None => sq,
                            Some(f) => self.call(Op::Max, vec![f, sq], Type::Float, i),
                        });
                    }
                }
                let mut fp = fp.unwrap_or_else(|| self.float(0.0, i));
                if self.band {
                    // Band-limited, an octave is kept until the pixel's
                    // Gaussian halves it (`bandlimit::OCTAVE_FOOTPRINT`).
                    let k = self.float(bandlimit::OCTAVE_FOOTPRINT, i);
                    fp = self.bin(BinaryOp::Mul, fp, k, i);
                }
                out.push(fp);
            }
            Op::Filterwidth => {
                let k = old[0].index();
                let ty = self.tree.types[k];
                let dx = self.deriv[Dir::X as usize][k].unwrap_or_else(|| self.zero(ty, i));
                let dy = self.deriv[Dir::Y as usize][k].unwrap_or_else(|| self.zero(ty, i));
                out = vec![dx, dy];
            }
            Op::Checker | Op::BrickMortar => {
                let w = self.width(old[0].index(), i);
                out.push(w);
            }
            Op::Sample | Op::SampleNormal | Op::SampleData => {
                let w = self.width(old[1].index(), i);
                out.push(w);
            }
            Op::Bump => {
                let k = old[0].index();
                let dhu = self.deriv[Dir::U as usize][k].unwrap_or_else(|| self.float(0.0, i));
                let dhv = self.deriv[Dir::V as usize][k].unwrap_or_else(|| self.float(0.0, i));
                let n = args[2];
                let dpdu = self.global(Global::DPdu, i);
                let dpdv = self.global(Global::DPdv, i);
                out = vec![dhu, dhv, args[1], n, dpdu, dpdv];
            }
            _ => {}
        }
        out
    }

    fn step(&mut self, d: Dir, i: usize) -> Option<NodeId> {
        let slot = match d {
            Dir::U => 0,
            Dir::V => 1,
            _ => return None,
        };
        if let Some(s) = self.steps[slot] {
            return Some(s);
        }
        // pbrt's bump step: half the uv footprint, or a small default.
        let comp = Swizzle { len: 1, idx: [slot as u8, 0, 0, 0] };
        let dx = self.global(Global::DUvdx, i);
        let dy = self.global(Global::DUvdy, i);
        let cx = self.add(Node::Swizzle(dx, comp), Type::Float, i);
        let cy = self.add(Node::Swizzle(dy, comp), Type::Float, i);
        let ax = self.call(Op::Abs, vec![cx], Type::Float, i);
        let ay = self.call(Op::Abs, vec![cy], Type::Float, i);
        let sum = self.bin(BinaryOp::Add, ax, ay, i);
        let half = self.float(0.5, i);
        let h = self.bin(BinaryOp::Mul, sum, half, i);
        let floor = self.float(1e-4, i);
        let h = self.call(Op::Max, vec![h, floor], Type::Float, i);
        // And at least 2^-16 max|P_i| / |dP/du| (at most 1): the shifted
        // point P + h dP/du must move by many ulps of |P| in f32 (at
        // |P| = 1e4 one ulp is 1e-3), or the difference is rounding.
        let p = self.global(Global::P, i);
        let ap = self.call(Op::Abs, vec![p], Type::Vec3, i);
        let axis = |k: u8| Swizzle { len: 1, idx: [k, 0, 0, 0] };
        let px = self.add(Node::Swizzle(ap, axis(0)), Type::Float, i);
        let py = self.add(Node::Swizzle(ap, axis(1)), Type::Float, i);
        let pz = self.add(Node::Swizzle(ap, axis(2)), Type::Float, i);
        let m = self.call(Op::Max, vec![px, py], Type::Float, i);
        let m = self.call(Op::Max, vec![m, pz], Type::Float, i);
        let dp = self.global(if slot == 0 { Global::DPdu } else { Global::DPdv }, i);
        let len = self.call(Op::Length, vec![dp], Type::Float, i);
        let tiny = self.float(1e-30, i);
        let len = self.call(Op::Max, vec![len, tiny], Type::Float, i);
        let rel = self.float(BUMP_STEP_REL, i);
        let scaled = self.bin(BinaryOp::Mul, m, rel, i);
        let fl = self.bin(BinaryOp::Div, scaled, len, i);
        let one = self.float(1.0, i);
        let fl = self.call(Op::Min, vec![fl, one], Type::Float, i);
        let h = self.call(Op::Max, vec![h, fl], Type::Float, i);
        self.steps[slot] = Some(h);
        Some(h)
    }

    /// The derivative of old node `i` along `d`, in the new tree.
    fn derivative(&mut self, i: usize, d: Dir) -> Option<NodeId> {
        let ty = self.tree.types[i];
        if !differentiable(ty) {
            return None;
        }
        let node = self.tree.nodes[i].clone();
        let dv = |this: &Self, k: NodeId| this.deriv[d as usize][k.index()];
        let m = |this: &Self, k: NodeId| this.map[k.index()];
        match node {
            Node::Const(_) | Node::Param(_) => None,
            Node::Global(g) => {
                let seed = match (g, d) {
                    (Global::P | Global::Po, Dir::X) => Global::DPdx,
                    (Global::P | Global::Po, Dir::Y) => Global::DPdy,
                    (Global::P | Global::Po, Dir::U) => Global::DPdu,
                    (Global::P | Global::Po, Dir::V) => Global::DPdv,
                    (Global::Uv, Dir::X) => Global::DUvdx,
                    (Global::Uv, Dir::Y) => Global::DUvdy,
                    (Global::Uv, Dir::U) => {
                        return Some(self.konst(Constant::Vector { ty: Type::Vec2, c: [1.0, 0.0, 0.0, 0.0] }, i));
                    }
                    (Global::Uv, Dir::V) => {
                        return Some(self.konst(Constant::Vector { ty: Type::Vec2, c: [0.0, 1.0, 0.0, 0.0] }, i));
                    }
                    _ => return None,
                };
                Some(self.global(seed, i))
            }
            Node::Unary(UnaryOp::Neg, a) => {
                let da = dv(self, a)?;
                Some(self.add(Node::Unary(UnaryOp::Neg, da), ty, i))
            }
            Node::Unary(UnaryOp::Not, _) => None,
            Node::Binary(op, a, b) => {
                let (da, db) = (dv(self, a), dv(self, b));
                let (na, nb) = (m(self, a), m(self, b));
                match op {
                    BinaryOp::Add | BinaryOp::Sub => match (da, db) {
                        (None, None) => None,
                        (Some(x), None) => Some(x),
                        (None, Some(y)) if op == BinaryOp::Add => Some(y),
                        (None, Some(y)) => Some(self.add(Node::Unary(UnaryOp::Neg, y), ty, i)),
                        (Some(x), Some(y)) => Some(self.bin(op, x, y, i)),
                    },
                    BinaryOp::Mul => {
                        let t1 = da.map(|x| self.bin(BinaryOp::Mul, x, nb, i));
                        let t2 = db.map(|y| self.bin(BinaryOp::Mul, na, y, i));
                        match (t1, t2) {
                            (Some(p), Some(q)) => Some(self.bin(BinaryOp::Add, p, q, i)),
                            (p, q) => p.or(q),
                        }
                    }
                    BinaryOp::Div => {
                        // d(a/b) = da/b - (a/b) db/b
                        let t1 = da.map(|x| self.bin(BinaryOp::Div, x, nb, i));
                        let t2 = db.map(|y| {
                            let q = self.map[i];
                            let qy = self.bin(BinaryOp::Mul, q, y, i);
                            self.bin(BinaryOp::Div, qy, nb, i)
                        });
                        match (t1, t2) {
                            (Some(p), Some(q)) => Some(self.bin(BinaryOp::Sub, p, q, i)),
                            (Some(p), None) => Some(p),
                            (None, Some(q)) => Some(self.add(Node::Unary(UnaryOp::Neg, q), ty, i)),
                            (None, None) => None,
                        }
                    }
                    BinaryOp::Rem => da,
                    _ => None,
                }
            }
            Node::Select { cond, accept, reject } => {
                let (da, db) = (dv(self, accept), dv(self, reject));
                if da.is_none() && db.is_none() {
                    return None;
                }
                let da = da.unwrap_or_else(|| self.zero(ty, i));
                let db = db.unwrap_or_else(|| self.zero(ty, i));
                let c = m(self, cond);
                Some(self.add(Node::Select { cond: c, accept: da, reject: db }, ty, i))
            }
            Node::Convert(a) => {
                let da = dv(self, a)?;
                Some(self.add(Node::Convert(da), ty, i))
            }
            Node::Splat(a) => {
                let da = dv(self, a)?;
                Some(self.add(Node::Splat(da), ty, i))
            }
            Node::Swizzle(a, s) => {
                let da = dv(self, a)?;
                Some(self.add(Node::Swizzle(da, s), ty, i))
            }
            Node::Compose(parts) => {
                let ds: Vec<Option<NodeId>> = parts.iter().map(|p| dv(self, *p)).collect();
                if ds.iter().all(Option::is_none) {
                    return None;
                }
                let comps: Vec<NodeId> = parts
                    .iter()
                    .zip(ds)
                    .map(|(p, d)| d.unwrap_or_else(|| self.zero(self.tree.types[p.index()], i)))
                    .collect();
                Some(self.add(Node::Compose(comps), ty, i))
            }
            Node::Call(op, args) | Node::Filtered(op, args) => self.call_derivative(i, op, &args, d),
        }
    }

    fn call_derivative(&mut self, i: usize, op: Op, args: &[NodeId], d: Dir) -> Option<NodeId> {
        let ty = self.tree.types[i];
        let ds: Vec<Option<NodeId>> = args.iter().map(|a| self.deriv[d as usize][a.index()]).collect();
        if ds.iter().all(Option::is_none) {
            return None;
        }
        let na: Vec<NodeId> = args.iter().map(|a| self.map[a.index()]).collect();
        let f = self.map[i];
        let unary = |this: &mut Self, k: NodeId| -> Option<NodeId> {
            let da = ds[0]?;
            Some(this.bin(BinaryOp::Mul, k, da, i))
        };
        match op {
            Op::Floor | Op::Ceil | Op::Sign | Op::Step | Op::BrickId => None,
            Op::Fract | Op::Mod => ds[0],
            Op::Sin => {
                let c = self.call(Op::Cos, vec![na[0]], ty, i);
                unary(self, c)
            }
            Op::Cos => {
                let s = self.call(Op::Sin, vec![na[0]], ty, i);
                let s = self.add(Node::Unary(UnaryOp::Neg, s), ty, i);
                unary(self, s)
            }
            Op::Exp => unary(self, f),
            Op::Erf | Op::Erfc => {
                // d erf = 2 / sqrt(pi) e^{-x^2} dx; erfc's is its negative.
                let x2 = self.bin(BinaryOp::Mul, na[0], na[0], i);
                let n = self.add(Node::Unary(UnaryOp::Neg, x2), ty, i);
                let e = self.call(Op::Exp, vec![n], ty, i);
                let k = 2.0 / std::f64::consts::PI.sqrt() * if op == Op::Erf { 1.0 } else { -1.0 };
                let kc = self.konst(Constant::from_components(ty, &[k; 4]), i);
                let e = self.bin(BinaryOp::Mul, e, kc, i);
                unary(self, e)
            }
            Op::Abs => {
                let s = self.call(Op::Sign, vec![na[0]], ty, i);
                unary(self, s)
            }
            Op::Radians | Op::Degrees => {
                let k = if op == Op::Radians { std::f64::consts::PI / 180.0 } else { 180.0 / std::f64::consts::PI };
                let kf = self.float(k, i);
                let da = ds[0]?;
                Some(self.scale(da, kf, i))
            }
            Op::Mix => {
                // d(a + (b - a) t) = da + (db - da) t + (b - a) dt
                let z = self.zero(ty, i);
                let (da, db, dt) = (ds[0].unwrap_or(z), ds[1].unwrap_or(z), ds[2].unwrap_or(z));
                let ddiff = self.bin(BinaryOp::Sub, db, da, i);
                let t1 = self.bin(BinaryOp::Mul, ddiff, na[2], i);
                let diff = self.bin(BinaryOp::Sub, na[1], na[0], i);
                let t2 = self.bin(BinaryOp::Mul, diff, dt, i);
                let s = self.bin(BinaryOp::Add, da, t1, i);
                Some(self.bin(BinaryOp::Add, s, t2, i))
            }
            Op::Dot => {
                let z = self.zero(self.tree.types[args[0].index()], i);
                let (da, db) = (ds[0].unwrap_or(z), ds[1].unwrap_or(z));
                let p = self.call(Op::Dot, vec![da, na[1]], Type::Float, i);
                let q = self.call(Op::Dot, vec![na[0], db], Type::Float, i);
                Some(self.bin(BinaryOp::Add, p, q, i))
            }
            Op::Cross => {
                let z = self.zero(Type::Vec3, i);
                let (da, db) = (ds[0].unwrap_or(z), ds[1].unwrap_or(z));
                let p = self.call(Op::Cross, vec![da, na[1]], Type::Vec3, i);
                let q = self.call(Op::Cross, vec![na[0], db], Type::Vec3, i);
                Some(self.bin(BinaryOp::Add, p, q, i))
            }
            Op::Luminance => {
                let da = ds[0]?;
                Some(self.call(Op::Luminance, vec![da], Type::Float, i))
            }
            Op::Phong
            | Op::Emission
            | Op::MixMaterial
            | Op::AddMaterial
            | Op::ScaleMaterial
            | Op::Filterwidth
            | Op::Bump => None,
            _ => self.difference(i, op, args, &ds, &na, d),
        }
    }

    /// The difference of two angular coordinates (`u` of `cylindrical` and
    /// `spherical`, period 1) taken the short way round: `du - floor(du +
    /// 1/2)`, so that a footprint across the seam is as small as anywhere
    /// else instead of a whole period.
    fn wrap_period(&mut self, diff: NodeId, i: usize) -> NodeId {
        let comp = |k: u8| Swizzle { len: 1, idx: [k, 0, 0, 0] };
        let du = self.add(Node::Swizzle(diff, comp(0)), Type::Float, i);
        let dv = self.add(Node::Swizzle(diff, comp(1)), Type::Float, i);
        let half = self.float(0.5, i);
        let shifted = self.bin(BinaryOp::Add, du, half, i);
        let turns = self.call(Op::Floor, vec![shifted], Type::Float, i);
        let du = self.bin(BinaryOp::Sub, du, turns, i);
        self.add(Node::Compose(vec![du, dv]), Type::Vec2, i)
    }

    /// `(f(a + h da) - f(a)) / h`, with h = 1 for screen directions.
    fn difference(
        &mut self,
        i: usize,
        op: Op,
        args: &[NodeId],
        ds: &[Option<NodeId>],
        na: &[NodeId],
        d: Dir,
    ) -> Option<NodeId> {
        let ty = self.tree.types[i];
        let f = self.map[i];
        let h = self.step(d, i);
        // The call as the new tree has it: a filtering built-in's
        // difference is of its filtered form, the same footprint.
        let (mut shifted, filtered) = match self.b.node(f).clone() {
            Node::Call(_, expanded) => (expanded, false),
            Node::Filtered(_, expanded) => (expanded, true),
            _ => (na.to_vec(), false),
        };
        for (k, dk) in ds.iter().enumerate() {
            if let Some(dk) = dk {
                let a_ty = self.tree.types[args[k].index()];
                if !differentiable(a_ty) {
                    continue;
                }
                let step = match h {
                    Some(h) => self.scale(*dk, h, i),
                    None => *dk,
                };
                if k < shifted.len() {
                    shifted[k] = self.bin(BinaryOp::Add, na[k], step, i);
                }
            }
        }
        let g = if filtered { self.add(Node::Filtered(op, shifted), ty, i) } else { self.call(op, shifted, ty, i) };
        let mut diff = self.bin(BinaryOp::Sub, g, f, i);
        if matches!(op, Op::Cylindrical | Op::Spherical) {
            diff = self.wrap_period(diff, i);
        }
        match h {
            Some(h) => {
                let ht = if ty == Type::Float { h } else { self.add(Node::Splat(h), ty, i) };
                Some(self.bin(BinaryOp::Div, diff, ht, i))
            }
            None => Some(diff),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::ParamInfo;
    use shade_diag::{FileId, Span};

    fn span() -> Span {
        Span::new(FileId(0), 0..0)
    }

    /// `emission(color(fbm(P) + checker(P.xy) + filterwidth(P.x) +
    /// bump(noise(P), amount).x))`: filtering built-ins of each kind, in
    /// their source form.
    fn tree() -> ShadeTree {
        let mut b = Builder::new();
        b.params.push(ParamInfo {
            name: "amount".into(),
            ty: Type::Float,
            default: Constant::Float(0.5),
            span: span(),
            docs: Vec::new(),
            meta: Default::default(),
        });
        let add = |b: &mut Builder, n: Node, ty: Type| b.add(n, ty, span()).0;
        let p = add(&mut b, Node::Global(Global::P), Type::Vec3);
        let oct = add(&mut b, Node::Const(Constant::Int(4)), Type::Int);
        let lac = add(&mut b, Node::Const(Constant::Float(2.0)), Type::Float);
        let gain = add(&mut b, Node::Const(Constant::Float(0.5)), Type::Float);
        let f = add(&mut b, Node::Call(Op::Fbm, vec![p, oct, lac, gain]), Type::Float);
        let st = add(&mut b, Node::Swizzle(p, Swizzle { len: 2, idx: [0, 1, 0, 0] }), Type::Vec2);
        let c = add(&mut b, Node::Call(Op::Checker, vec![st]), Type::Float);
        let x = add(&mut b, Node::Swizzle(p, Swizzle { len: 1, idx: [0, 0, 0, 0] }), Type::Float);
        let w = add(&mut b, Node::Call(Op::Filterwidth, vec![x]), Type::Float);
        let h = add(&mut b, Node::Call(Op::Noise, vec![p]), Type::Float);
        let amount = add(&mut b, Node::Param(crate::ir::ParamId(0)), Type::Float);
        let n = add(&mut b, Node::Global(Global::N), Type::Vec3);
        let t = add(&mut b, Node::Global(Global::T), Type::Vec3);
        let bt = add(&mut b, Node::Global(Global::B), Type::Vec3);
        let bump = add(&mut b, Node::Call(Op::Bump, vec![h, amount, n, t, bt]), Type::Vec3);
        let bx = add(&mut b, Node::Swizzle(bump, Swizzle { len: 1, idx: [0, 0, 0, 0] }), Type::Float);
        let s = add(&mut b, Node::Binary(BinaryOp::Add, f, c), Type::Float);
        let s = add(&mut b, Node::Binary(BinaryOp::Add, s, w), Type::Float);
        let s = add(&mut b, Node::Binary(BinaryOp::Add, s, bx), Type::Float);
        let col = add(&mut b, Node::Splat(s), Type::Color);
        let m = add(&mut b, Node::Call(Op::Emission, vec![col]), Type::Material);
        b.finish("t".into(), span(), Vec::new(), m)
    }

    #[test]
    fn expansion_writes_every_filtering_builtin_in_its_filtered_form() {
        let plain = tree();
        crate::verify(&plain).expect("the source form verifies");
        assert!(!is_expanded(&plain));
        let e = expand(&plain);
        crate::verify_expanded(&e).expect("the filtered form verifies expanded");
        assert!(is_expanded(&e));
        let filtered: Vec<Op> =
            e.nodes.iter().filter_map(|n| if let Node::Filtered(op, _) = n { Some(*op) } else { None }).collect();
        for op in [Op::Fbm, Op::Checker, Op::Filterwidth, Op::Bump] {
            assert!(filtered.contains(&op), "{op:?} in {filtered:?}");
        }
        assert!(filtered.iter().all(|op| op.is_filtering()));
        assert!(!e.nodes.iter().any(|n| matches!(n, Node::Call(op, _) if op.is_filtering())));
        // Each filtered form has the operands of its filtered overload.
        for n in &e.nodes {
            if let Node::Filtered(op, xs) = n {
                let tys: Vec<Type> = xs.iter().map(|x| e.ty(*x)).collect();
                assert!(crate::builtins::find_filtered(*op, &tys).is_some_and(|o| o.is_filtered()), "{op:?} {tys:?}");
            }
        }
        // Expanding again changes nothing.
        assert_eq!(expand(&e).nodes, e.nodes);
    }

    #[test]
    fn a_constant_coordinate_has_a_zero_footprint_operand() {
        // `checker(vec2(0.5))`: no derivatives, so the footprint is an
        // explicit zero constant, an operand like any other.
        let mut b = Builder::new();
        let st = b.constant_node(Constant::Vector { ty: Type::Vec2, c: [0.5, 0.5, 0.0, 0.0] }, span());
        let c = b.add(Node::Call(Op::Checker, vec![st]), Type::Float, span()).0;
        let col = b.add(Node::Splat(c), Type::Color, span()).0;
        let m = b.add(Node::Call(Op::Emission, vec![col]), Type::Material, span()).0;
        let e = expand(&b.finish("t".into(), span(), Vec::new(), m));
        crate::verify_expanded(&e).expect("expanded");
        let Some(Node::Filtered(Op::Checker, xs)) = e.nodes.iter().find(|n| matches!(n, Node::Filtered(..))) else {
            panic!("no filtered checker")
        };
        assert_eq!(e.constant(xs[1]), Some(&Constant::Vector { ty: Type::Vec2, c: [0.0; 4] }));
    }
}
