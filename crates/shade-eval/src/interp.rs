//! The interpreter: evaluates an expanded shade tree over a batch of
//! shading points, node by node.
//!
//! Each node's value over the batch is a column ([`Col`]): `width`
//! components, stored component-major, or a single value when the node is
//! uniform over the batch (constants, parameters and what only depends on
//! them). The loop over nodes runs once per batch, so the cost of
//! interpretation is spread over the batch's points. Evaluation returns
//! values, never errors: everything that can fail was found when the tree
//! was checked, verified and its textures loaded.

use std::sync::Arc;

use shade_ir::{Constant, Global, Node, Op, ShadeTree, Type, UnaryOp};

use crate::kernels::mapping::Mat4;
use crate::kernels::texture::Texture;
use crate::kernels::vec::{V2, V3};
use crate::kernels::{Real, noise_simd, pattern};
use crate::ops;
use crate::point::{BatchPoint, Program};

/// Batches of fewer points than this run the point program
/// ([`Surface::eval_points`]); the crossover is measured by
/// `examples/interleave.rs` (`--evaluator points|columns --batch N`) and
/// `benches/interp.rs` (group `crossover`), docs/performance.md.
pub const POINT_BELOW: usize = 6;

/// Inputs of a batch of shading points, one array per global.
#[derive(Clone, Debug, Default)]
pub struct Batch<R> {
    pub p: Vec<V3<R>>,
    pub po: Vec<V3<R>>,
    pub n: Vec<V3<R>>,
    pub ng: Vec<V3<R>>,
    pub uv: Vec<V2<R>>,
    pub t: Vec<V3<R>>,
    pub b: Vec<V3<R>>,
    pub i: Vec<V3<R>>,
    pub time: Vec<R>,
    pub dpdx: Vec<V3<R>>,
    pub dpdy: Vec<V3<R>>,
    pub duvdx: Vec<V2<R>>,
    pub duvdy: Vec<V2<R>>,
    pub dpdu: Vec<V3<R>>,
    pub dpdv: Vec<V3<R>>,
    /// Bit k set: light k reaches the point (shadow rays are the
    /// renderer's job); lights past the 64th are always visible.
    pub visible: Vec<u64>,
}

/// One shading point, for the one-point convenience call and for filling a
/// [`Batch`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingPoint<R> {
    pub p: V3<R>,
    pub po: V3<R>,
    pub n: V3<R>,
    pub ng: V3<R>,
    pub uv: V2<R>,
    pub t: V3<R>,
    pub b: V3<R>,
    pub i: V3<R>,
    pub time: R,
    pub dpdx: V3<R>,
    pub dpdy: V3<R>,
    pub duvdx: V2<R>,
    pub duvdy: V2<R>,
    pub dpdu: V3<R>,
    pub dpdv: V3<R>,
    /// Bit k set: light k reaches the point.
    pub visible: u64,
}

fn pick3<R>(v: &mut V3<R>, c: usize) -> &mut R {
    match c {
        0 => &mut v.x,
        1 => &mut v.y,
        _ => &mut v.z,
    }
}

impl<R: Real> ShadingPoint<R> {
    /// The value of a global, its components first (unused ones zero).
    pub fn global(&self, g: Global) -> [R; 3] {
        let v3 = |v: V3<R>| [v.x, v.y, v.z];
        let v2 = |v: V2<R>| [v.x, v.y, R::ZERO];
        match g {
            Global::P => v3(self.p),
            Global::Po => v3(self.po),
            Global::N => v3(self.n),
            Global::Ng => v3(self.ng),
            Global::Uv => v2(self.uv),
            Global::T => v3(self.t),
            Global::B => v3(self.b),
            Global::I => v3(self.i),
            Global::Time => [self.time, R::ZERO, R::ZERO],
            Global::DPdx => v3(self.dpdx),
            Global::DPdy => v3(self.dpdy),
            Global::DUvdx => v2(self.duvdx),
            Global::DUvdy => v2(self.duvdy),
            Global::DPdu => v3(self.dpdu),
            Global::DPdv => v3(self.dpdv),
        }
    }

    /// Component `c` of a global, to read or write.
    pub fn component_mut(&mut self, g: Global, c: usize) -> &mut R {
        match g {
            Global::P => pick3(&mut self.p, c),
            Global::Po => pick3(&mut self.po, c),
            Global::N => pick3(&mut self.n, c),
            Global::Ng => pick3(&mut self.ng, c),
            Global::Uv => {
                if c == 0 {
                    &mut self.uv.x
                } else {
                    &mut self.uv.y
                }
            }
            Global::T => pick3(&mut self.t, c),
            Global::B => pick3(&mut self.b, c),
            Global::I => pick3(&mut self.i, c),
            Global::Time => &mut self.time,
            Global::DPdx => pick3(&mut self.dpdx, c),
            Global::DPdy => pick3(&mut self.dpdy, c),
            Global::DUvdx => {
                if c == 0 {
                    &mut self.duvdx.x
                } else {
                    &mut self.duvdx.y
                }
            }
            Global::DUvdy => {
                if c == 0 {
                    &mut self.duvdy.x
                } else {
                    &mut self.duvdy.y
                }
            }
            Global::DPdu => pick3(&mut self.dpdu, c),
            Global::DPdv => pick3(&mut self.dpdv, c),
        }
    }

    /// The same point in another precision (each value converted through f64).
    pub fn convert<S: Real>(&self) -> ShadingPoint<S> {
        let mut out = ShadingPoint::<S> { visible: self.visible, ..ShadingPoint::default() };
        for g in Global::ALL {
            let v = self.global(g);
            for c in 0..g.components() {
                *out.component_mut(g, c) = S::from_f64(v[c].to_f64());
            }
        }
        out
    }
}

impl<R: Real> Default for ShadingPoint<R> {
    /// A point at the origin of a plane facing +z, seen from +z, with no
    /// footprint.
    fn default() -> Self {
        let z = R::ZERO;
        let o = R::ONE;
        ShadingPoint {
            p: V3::splat(z),
            po: V3::splat(z),
            n: V3::new(z, z, o),
            ng: V3::new(z, z, o),
            uv: V2::splat(z),
            t: V3::new(o, z, z),
            b: V3::new(z, o, z),
            i: V3::new(z, z, -o),
            time: z,
            dpdx: V3::splat(z),
            dpdy: V3::splat(z),
            duvdx: V2::splat(z),
            duvdy: V2::splat(z),
            dpdu: V3::new(o, z, z),
            dpdv: V3::new(z, o, z),
            visible: u64::MAX,
        }
    }
}

/// One global's values over a batch (`Batch::global_column`).
pub(crate) enum GlobalColumn<'b, R> {
    V3(&'b [V3<R>]),
    V2(&'b [V2<R>]),
    S(&'b [R]),
}

impl<R: Real> GlobalColumn<'_, R> {
    /// The value at point `i`, its components first.
    #[inline]
    pub(crate) fn at(&self, i: usize) -> [R; 4] {
        let z = R::ZERO;
        match self {
            GlobalColumn::V3(v) => [v[i].x, v[i].y, v[i].z, z],
            GlobalColumn::V2(v) => [v[i].x, v[i].y, z, z],
            GlobalColumn::S(v) => [v[i], z, z, z],
        }
    }
}

impl<R: Real> Batch<R> {
    /// The array that holds global `g`.
    pub(crate) fn global_column(&self, g: Global) -> GlobalColumn<'_, R> {
        use GlobalColumn::{S, V2, V3};
        match g {
            Global::P => V3(&self.p),
            Global::Po => V3(&self.po),
            Global::N => V3(&self.n),
            Global::Ng => V3(&self.ng),
            Global::T => V3(&self.t),
            Global::B => V3(&self.b),
            Global::I => V3(&self.i),
            Global::DPdx => V3(&self.dpdx),
            Global::DPdy => V3(&self.dpdy),
            Global::DPdu => V3(&self.dpdu),
            Global::DPdv => V3(&self.dpdv),
            Global::Uv => V2(&self.uv),
            Global::DUvdx => V2(&self.duvdx),
            Global::DUvdy => V2(&self.duvdy),
            Global::Time => S(&self.time),
        }
    }

    /// A batch of the default point ([`ShadingPoint::default`]) moved to
    /// each of `positions` (`P` and `Po`), rounded to `R`.
    pub fn at_positions(positions: &[[f64; 3]]) -> Self {
        let mut batch = Batch::new();
        for p in positions {
            let v = V3::new(R::from_f64(p[0]), R::from_f64(p[1]), R::from_f64(p[2]));
            batch.push(&ShadingPoint { p: v, po: v, ..ShadingPoint::default() });
        }
        batch
    }

    pub fn new() -> Self {
        Batch {
            p: Vec::new(),
            po: Vec::new(),
            n: Vec::new(),
            ng: Vec::new(),
            uv: Vec::new(),
            t: Vec::new(),
            b: Vec::new(),
            i: Vec::new(),
            time: Vec::new(),
            dpdx: Vec::new(),
            dpdy: Vec::new(),
            duvdx: Vec::new(),
            duvdy: Vec::new(),
            dpdu: Vec::new(),
            dpdv: Vec::new(),
            visible: Vec::new(),
        }
    }
    pub fn len(&self) -> usize {
        self.p.len()
    }
    pub fn is_empty(&self) -> bool {
        self.p.is_empty()
    }
    pub fn clear(&mut self) {
        self.p.clear();
        self.po.clear();
        self.n.clear();
        self.ng.clear();
        self.uv.clear();
        self.t.clear();
        self.b.clear();
        self.i.clear();
        self.time.clear();
        self.dpdx.clear();
        self.dpdy.clear();
        self.duvdx.clear();
        self.duvdy.clear();
        self.dpdu.clear();
        self.dpdv.clear();
        self.visible.clear();
    }
    pub fn push(&mut self, s: &ShadingPoint<R>) {
        self.p.push(s.p);
        self.po.push(s.po);
        self.n.push(s.n);
        self.ng.push(s.ng);
        self.uv.push(s.uv);
        self.t.push(s.t);
        self.b.push(s.b);
        self.i.push(s.i);
        self.time.push(s.time);
        self.dpdx.push(s.dpdx);
        self.dpdy.push(s.dpdy);
        self.duvdx.push(s.duvdx);
        self.duvdy.push(s.duvdy);
        self.dpdu.push(s.dpdu);
        self.dpdv.push(s.dpdv);
        self.visible.push(s.visible);
    }
}

/// A point light: position (world space) and radiant intensity (colour
/// times intensity); its contribution falls off as 1 / r^2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light<R> {
    pub position: V3<R>,
    pub color: V3<R>,
}

/// A texture slot's images: decoded from sRGB (for `sample`) and/or read as
/// linear data (for `sample_normal` and `sample_data`), as the surface uses it.
#[derive(Clone, Debug, Default)]
pub struct SlotTextures {
    pub srgb: Option<Arc<Texture>>,
    pub linear: Option<Arc<Texture>>,
}

/// Everything a surface reads besides the shading points.
#[derive(Clone, Debug)]
pub struct Env<R> {
    /// One value per uniform parameter (`ShadeTree::params`).
    pub params: Vec<Constant>,
    /// One entry per texture slot (`ShadeTree::textures`).
    pub textures: Vec<SlotTextures>,
    /// One matrix per projector (`ShadeTree::projectors`).
    pub projectors: Vec<Mat4<R>>,
    pub lights: Vec<Light<R>>,
    /// Ambient radiance, multiplied by `ka`.
    pub ambient: V3<R>,
}

impl<R: Real> Env<R> {
    /// Parameter defaults, no textures or projectors, no lights.
    pub fn defaults(tree: &ShadeTree) -> Env<R> {
        Env {
            params: tree.params.iter().map(|p| p.default).collect(),
            textures: vec![SlotTextures::default(); tree.textures.len()],
            projectors: vec![identity(); tree.projectors.len()],
            lights: Vec::new(),
            ambient: V3::splat(R::ZERO),
        }
    }
}

fn identity<R: Real>() -> Mat4<R> {
    let mut m = [[R::ZERO; 4]; 4];
    for (k, row) in m.iter_mut().enumerate() {
        row[k] = R::ONE;
    }
    m
}

/// How each texture slot is read by a tree: (by `sample`, as data by
/// `sample_normal` or `sample_data`).
pub fn texture_usage(tree: &ShadeTree) -> Vec<(bool, bool)> {
    let mut usage = vec![(false, false); tree.textures.len()];
    for node in &tree.nodes {
        if let Some((op @ (Op::Sample | Op::SampleNormal | Op::SampleData), args)) = node.builtin() {
            if let Some(Constant::Texture(t)) = args.first().and_then(|a| tree.constant(*a)) {
                if let Some(u) = usage.get_mut(t.index()) {
                    if op == Op::Sample {
                        u.0 = true;
                    } else {
                        u.1 = true;
                    }
                }
            }
        }
    }
    usage
}

/// The values of one node over a batch.
#[derive(Clone, Debug, Default)]
pub struct Col<R> {
    pub width: usize,
    /// One value for the whole batch.
    pub uniform: bool,
    /// Component-major: component `c` of point `i` is `data[c * len + i]`
    /// (or `data[c]` when uniform).
    pub data: Vec<R>,
}

impl<R: Real> Col<R> {
    #[inline(always)]
    pub fn get(&self, c: usize, i: usize, len: usize) -> R {
        if self.uniform { self.data[c] } else { self.data[c * len + i] }
    }
    #[inline(always)]
    fn v3(&self, i: usize, len: usize) -> V3<R> {
        V3::new(self.get(0, i, len), self.get(1, i, len), self.get(2, i, len))
    }
    #[inline(always)]
    fn comps(&self, i: usize, len: usize) -> [R; 4] {
        let mut out = [R::ZERO; 4];
        for (c, o) in out.iter_mut().enumerate().take(self.width) {
            *o = self.get(c, i, len);
        }
        out
    }
}

/// Reusable storage for evaluation (one per thread).
#[derive(Default)]
pub struct Workspace<R> {
    cols: Vec<Col<R>>,
    /// The surface (its [`Surface::id`]) and parameter values the
    /// uniform-only columns were last computed for, and which columns
    /// came out uniform then: those are kept while both stay the same.
    kept: Option<(u64, Vec<Constant>)>,
    uniform: Vec<bool>,
    /// The point program's registers ([`crate::point`]), and the surface
    /// and parameter values its uniform registers hold.
    regs: Vec<[R; 4]>,
    regs_for: Option<(u64, Vec<Constant>)>,
}

impl<R: Real> Workspace<R> {
    pub fn new() -> Self {
        Workspace { cols: Vec::new(), kept: None, uniform: Vec::new(), regs: Vec::new(), regs_for: None }
    }

    /// The largest magnitude of any node's value at point `i` of the last
    /// [`Surface::eval_columns`] (a batch of `len` points): how close the program
    /// came to the end of the f32 range there.
    pub fn max_abs_at(&self, i: usize, len: usize) -> R {
        let mut m = R::ZERO;
        for col in &self.cols {
            if col.data.is_empty() {
                continue;
            }
            for c in 0..col.width {
                let x = col.get(c, i, len).abs();
                if !(x <= m) {
                    m = x;
                }
            }
        }
        m
    }
}

/// A surface ready to evaluate: expanded and verified.
#[derive(Clone, Debug)]
pub struct Surface {
    tree: ShadeTree,
    /// Per node: its value depends on constants and parameters only (no
    /// global, no texture, projector or light), so it is the same at every
    /// point of every batch with the same parameter values.
    params_only: Vec<bool>,
    /// Tells surfaces apart in a [`Workspace`] shared by several.
    id: u64,
    /// The tree compiled for one point at a time, in each precision.
    program32: Program<f32>,
    program64: Program<f64>,
}

/// Per node of `tree`: whether its value depends on constants and
/// parameters only. The ops that read the environment beyond its
/// parameters (textures, projectors, lights) never are.
fn params_only(tree: &ShadeTree) -> Vec<bool> {
    let mut only = vec![false; tree.nodes.len()];
    for (k, node) in tree.nodes.iter().enumerate() {
        let all = |ids: &[shade_ir::NodeId]| ids.iter().all(|id| only.get(id.index()).copied().unwrap_or(false));
        only[k] = match node {
            Node::Const(_) | Node::Param(_) => true,
            Node::Global(_) => false,
            Node::Unary(_, a) | Node::Convert(a) | Node::Splat(a) | Node::Swizzle(a, _) => all(&[*a]),
            Node::Binary(_, a, b) => all(&[*a, *b]),
            Node::Select { cond, accept, reject } => all(&[*cond, *accept, *reject]),
            Node::Compose(parts) => all(parts),
            Node::Call(op, args) | Node::Filtered(op, args) => {
                !matches!(op, Op::Sample | Op::SampleNormal | Op::SampleData | Op::Project | Op::Phong) && all(args)
            }
        };
    }
    only
}

impl Surface {
    /// Expands the derivatives of `tree` and verifies the result. A tree
    /// from the checker always passes; an error here is a compiler bug.
    pub fn new(tree: &ShadeTree) -> Result<Surface, shade_ir::VerifyError> {
        Surface::with_filter(tree, shade_ir::Filter::Footprint)
    }

    /// [`Surface::new`] with a filter mode: `Bandlimit` band-limits the
    /// tree as it expands it (`shade_ir::deriv::expand_filtered`); the
    /// others give `new`'s surface.
    pub fn with_filter(tree: &ShadeTree, filter: shade_ir::Filter) -> Result<Surface, shade_ir::VerifyError> {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let tree = shade_ir::deriv::expand_filtered(tree, filter);
        shade_ir::verify_expanded(&tree)?;
        let params_only = params_only(&tree);
        let (program32, program64) = (Program::new(&tree, &params_only), Program::new(&tree, &params_only));
        let id = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(Surface { tree, params_only, id, program32, program64 })
    }

    pub fn tree(&self) -> &ShadeTree {
        &self.tree
    }

    /// The point program in precision `R` (f32 or f64, the two `Real`s).
    fn program<R: Real>(&self) -> &Program<R> {
        let any: [&dyn std::any::Any; 2] = [&self.program32, &self.program64];
        any.into_iter().find_map(|p| p.downcast_ref::<Program<R>>()).expect("a `Real` is f32 or f64")
    }

    /// The most octaves any `fbm` of the tree takes over `batch`
    /// (`kernels::noise::fbm_octave_count` of each call at each point: the
    /// footprint rule of pbrt-v4), or `None` when the tree has no `fbm`.
    /// Evaluates the tree into `ws`.
    pub fn octave_demand<R: Real>(&self, env: &Env<R>, batch: &Batch<R>, ws: &mut Workspace<R>) -> Option<f64> {
        let len = batch.len();
        self.eval_columns(env, batch, ws);
        let mut most: Option<f64> = None;
        for node in &self.tree.nodes {
            // The tree is expanded: every `fbm` is filtered, with its footprint.
            let Node::Filtered(Op::Fbm, args) = node else { continue };
            let col = |k: usize| &ws.cols[args[k].index()];
            let (oct, lac, fp) = (col(1), col(2), col(4));
            for i in 0..len {
                let octaves = oct.get(0, i, len).to_f64().clamp(0.0, 64.0) as i32;
                let n = crate::kernels::noise::fbm_octave_count(octaves, lac.get(0, i, len), Some(fp.get(0, i, len)))
                    .to_f64();
                most = Some(most.map_or(n, |m: f64| m.max(n)));
            }
        }
        most
    }

    /// Evaluates the tree over `batch`; returns the root's column (for a
    /// surface: reflected radiance, width 3). Batches of fewer than
    /// [`POINT_BELOW`] points run the point program one point at a time,
    /// larger ones the column interpreter ([`Surface::eval_columns`]): the
    /// same values, bit for bit.
    pub fn eval<'w, R: Real>(&self, env: &Env<R>, batch: &Batch<R>, ws: &'w mut Workspace<R>) -> &'w Col<R> {
        if batch.len() < POINT_BELOW { self.eval_points(env, batch, ws) } else { self.eval_columns(env, batch, ws) }
    }

    /// [`Surface::eval`] by the point program, whatever the batch's size.
    pub fn eval_points<'w, R: Real>(&self, env: &Env<R>, batch: &Batch<R>, ws: &'w mut Workspace<R>) -> &'w Col<R> {
        let len = batch.len();
        self.prepare_registers(env, ws);
        let program = self.program::<R>();
        let (root, width) = program.root();
        // The root's column now holds per-point values: the column
        // interpreter must not take it for a kept uniform one. Its other
        // kept columns stay when they are this surface's and in place.
        let ours = ws.kept.as_ref().is_some_and(|(id, _)| *id == self.id);
        if ws.cols.len() != self.tree.nodes.len() || !ours {
            ws.cols.resize_with(self.tree.nodes.len(), Col::default);
            ws.kept = None;
        } else if let Some(u) = ws.uniform.get_mut(root) {
            *u = false;
        }
        let out = &mut ws.cols[root];
        (out.width, out.uniform) = (width, false);
        out.data.clear();
        if len == 1 {
            // The usual case here (`shade_point`, one point a batch): the
            // root's components straight into the column.
            program.run_varying(&mut ws.regs, env, &self.tree, &BatchPoint { batch, i: 0 });
            out.data.extend_from_slice(&ws.regs[root][..width]);
        } else {
            out.data.resize(width * len, R::ZERO);
            for i in 0..len {
                program.run_varying(&mut ws.regs, env, &self.tree, &BatchPoint { batch, i });
                let v = ws.regs[root];
                for (c, x) in v.iter().enumerate().take(width) {
                    out.data[c * len + i] = *x;
                }
            }
        }
        &ws.cols[root]
    }

    /// The point program's registers sized for this surface, with the
    /// uniform ones computed for `env`'s parameter values (kept from the
    /// last call with the same surface and values).
    fn prepare_registers<R: Real>(&self, env: &Env<R>, ws: &mut Workspace<R>) {
        let n = self.program::<R>().registers();
        let same = ws.regs_for.as_ref().is_some_and(|(id, p)| *id == self.id && same_values(p, &env.params));
        if !same || ws.regs.len() != n {
            ws.regs.clear();
            ws.regs.resize(n, [R::ZERO; 4]);
            self.program::<R>().run_uniform(&mut ws.regs, env, &self.tree);
            ws.regs_for = Some((self.id, env.params.clone()));
        }
    }

    /// [`Surface::eval`] by the column interpreter, whatever the batch's
    /// size; afterwards every node's column is in `ws`
    /// ([`Workspace::max_abs_at`]).
    pub fn eval_columns<'w, R: Real>(&self, env: &Env<R>, batch: &Batch<R>, ws: &'w mut Workspace<R>) -> &'w Col<R> {
        let len = batch.len();
        let tree = &self.tree;
        ws.cols.resize_with(tree.nodes.len(), Col::default);
        // The columns that depend on parameters only and came out uniform
        // are kept from the last batch of this surface with these values.
        let keep = ws.kept.as_ref().is_some_and(|(id, p)| *id == self.id && same_values(p, &env.params))
            && ws.uniform.len() == tree.nodes.len();
        if !keep {
            ws.kept = Some((self.id, env.params.clone()));
            ws.uniform.clear();
            ws.uniform.resize(tree.nodes.len(), false);
        }
        for (k, node) in tree.nodes.iter().enumerate() {
            if keep && ws.uniform[k] {
                continue;
            }
            let ty = tree.types[k];
            let (before, rest) = ws.cols.split_at_mut(k);
            let out = &mut rest[0];
            eval_node(node, ty, before, out, env, batch, len, tree);
            ws.uniform[k] = self.params_only[k] && out.uniform;
        }
        &ws.cols[tree.root.index()]
    }

    /// Radiance of one point, by the point program (the value
    /// [`Surface::eval`] gives there).
    pub fn shade_point<R: Real>(&self, env: &Env<R>, point: &ShadingPoint<R>) -> [R; 4] {
        let mut ws = Workspace::new();
        self.shade_point_in(env, point, &mut ws)
    }

    /// [`Surface::shade_point`] with reusable storage: the registers that
    /// depend on parameters only are kept while the surface and the
    /// parameter values stay the same.
    pub fn shade_point_in<R: Real>(&self, env: &Env<R>, point: &ShadingPoint<R>, ws: &mut Workspace<R>) -> [R; 4] {
        self.prepare_registers(env, ws);
        self.program::<R>().run_varying(&mut ws.regs, env, &self.tree, point);
        let (root, width) = self.program::<R>().root();
        let mut v = [R::ZERO; 4];
        v[..width].copy_from_slice(&ws.regs[root][..width]);
        v
    }
}

/// Whether two lists of parameter values are the same, bit for bit (a
/// NaN is the same as itself): the key of kept columns and registers,
/// compared on every batch, so without a call per value.
#[inline]
fn same_values(a: &[Constant], b: &[Constant]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| match (x, y) {
            (Constant::Float(x), Constant::Float(y)) => x.to_bits() == y.to_bits(),
            (Constant::Int(x), Constant::Int(y)) => x == y,
            (Constant::Bool(x), Constant::Bool(y)) => x == y,
            (Constant::Vector { ty: s, c: x }, Constant::Vector { ty: t, c: y }) => {
                s == t && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())
            }
            _ => x == y,
        })
}

fn set_len<R: Real>(out: &mut Col<R>, width: usize, uniform: bool, len: usize) -> usize {
    let n = if uniform { 1 } else { len };
    out.width = width;
    out.uniform = uniform;
    out.data.clear();
    out.data.resize(width * n, R::ZERO);
    n
}

fn from_vec<R: Real>(out: &mut Col<R>, width: usize, len: usize, f: impl Fn(usize) -> [R; 4]) {
    let n = set_len(out, width, false, len);
    for i in 0..n {
        let v = f(i);
        for (c, x) in v.iter().enumerate().take(width) {
            out.data[c * n + i] = *x;
        }
    }
}

/// Evaluates `f` at every point (or once, when all operands are uniform).
fn pointwise<R: Real>(
    out: &mut Col<R>,
    width: usize,
    ops: &[&Col<R>],
    len: usize,
    mut f: impl FnMut(usize, usize) -> [R; 4],
) {
    let uniform = ops.iter().all(|c| c.uniform);
    let n = set_len(out, width, uniform, len);
    for i in 0..n {
        let v = f(i, n);
        for (c, x) in v.iter().enumerate().take(width) {
            out.data[c * n + i] = *x;
        }
    }
}

/// Componentwise map over operands of the result's width.
///
/// The loops are specialised on which operands vary, so that one or two
/// operands (nearly every node) run over plain slices, without a branch on
/// `uniform` or a bounds check per element.
fn componentwise<R: Real, const K: usize>(
    out: &mut Col<R>,
    width: usize,
    ops: [&Col<R>; K],
    len: usize,
    f: impl Fn([R; K]) -> R,
) {
    let uniform = ops.iter().all(|c| c.uniform);
    let n = set_len(out, width, uniform, len);
    for c in 0..width {
        let dst = &mut out.data[c * n..(c + 1) * n];
        let varying = |k: usize| &ops[k].data[c * n..(c + 1) * n];
        if uniform {
            dst[0] = f(std::array::from_fn(|k| ops[k].data[c]));
        } else if K == 1 {
            for (o, &x) in dst.iter_mut().zip(varying(0)) {
                *o = f([x; K]);
            }
        } else if K == 2 && !ops[0].uniform && !ops[1].uniform {
            for ((o, &x), &y) in dst.iter_mut().zip(varying(0)).zip(varying(1)) {
                *o = f(two(x, y));
            }
        } else if K == 2 && !ops[0].uniform {
            let y = ops[1].data[c];
            for (o, &x) in dst.iter_mut().zip(varying(0)) {
                *o = f(two(x, y));
            }
        } else if K == 2 {
            let x = ops[0].data[c];
            for (o, &y) in dst.iter_mut().zip(varying(1)) {
                *o = f(two(x, y));
            }
        } else {
            for (i, o) in dst.iter_mut().enumerate() {
                *o = f(std::array::from_fn(|k| ops[k].get(c, i, n)));
            }
        }
    }
}

/// `[x, y]` as the operand array of a two-operand [`componentwise`].
#[inline(always)]
fn two<R: Copy, const K: usize>(x: R, y: R) -> [R; K] {
    std::array::from_fn(|k| if k == 0 { x } else { y })
}

use shade_math::scalar;

#[allow(clippy::too_many_arguments)]
fn eval_node<R: Real>(
    node: &Node,
    ty: Type,
    cols: &[Col<R>],
    out: &mut Col<R>,
    env: &Env<R>,
    batch: &Batch<R>,
    len: usize,
    tree: &ShadeTree,
) {
    let w = ops::value_width(ty);
    let col = |id: shade_ir::NodeId| &cols[id.index()];
    match node {
        Node::Const(c) => {
            let (comps, width) = ops::constant_comps::<R>(c);
            set_len(out, width, true, len);
            out.data.copy_from_slice(&comps[..width]);
        }
        Node::Param(p) => {
            let v = ops::param_value(*p, w, env, tree);
            set_len(out, w, true, len);
            out.data.copy_from_slice(&v[..w]);
        }
        Node::Global(g) => match batch.global_column(*g) {
            GlobalColumn::V3(v) => from_vec(out, 3, len, |i| [v[i].x, v[i].y, v[i].z, R::ZERO]),
            GlobalColumn::V2(v) => from_vec(out, 2, len, |i| [v[i].x, v[i].y, R::ZERO, R::ZERO]),
            GlobalColumn::S(v) => from_vec(out, 1, len, |i| [v[i], R::ZERO, R::ZERO, R::ZERO]),
        },
        Node::Unary(UnaryOp::Neg, a) => componentwise(out, w, [col(*a)], len, |[x]| scalar::neg(x)),
        Node::Unary(UnaryOp::Not, a) => componentwise(out, 1, [col(*a)], len, |[x]| ops::not(x)),
        Node::Binary(op, a, b) => {
            let int = tree.types[a.index()] == Type::Int;
            let (a, b) = (col(*a), col(*b));
            macro_rules! cw2 {
                ($f:expr) => {
                    componentwise(out, w, [a, b], len, |[x, y]| $f(x, y))
                };
            }
            ops::binary_node!(op, int, cw2)
        }
        Node::Select { cond, accept, reject } => {
            let (c, a, b) = (col(*cond), col(*accept), col(*reject));
            let uniform = c.uniform && a.uniform && b.uniform;
            let n = set_len(out, w, uniform, len);
            for k in 0..w {
                for i in 0..n {
                    let pick = c.get(0, i, n) != R::ZERO;
                    out.data[k * n + i] = if pick { a.get(k, i, n) } else { b.get(k, i, n) };
                }
            }
        }
        Node::Convert(a) => {
            let from = tree.types[a.index()];
            let a = col(*a);
            match (from, ty) {
                (Type::Float, Type::Int) => componentwise(out, 1, [a], len, |[x]| ops::float_to_int(x)),
                _ => componentwise(out, w, [a], len, |[x]| x),
            }
        }
        Node::Splat(a) => {
            let a = col(*a);
            let n = set_len(out, w, a.uniform, len);
            for k in 0..w {
                for i in 0..n {
                    out.data[k * n + i] = a.get(0, i, n);
                }
            }
        }
        Node::Compose(parts) => {
            let uniform = parts.iter().all(|p| col(*p).uniform);
            let n = set_len(out, w, uniform, len);
            let mut k = 0;
            for c in parts.iter().map(|p| col(*p)) {
                for j in 0..c.width {
                    for i in 0..n {
                        out.data[k * n + i] = c.get(j, i, n);
                    }
                    k += 1;
                }
            }
        }
        Node::Swizzle(a, s) => {
            let a = col(*a);
            let n = set_len(out, w, a.uniform, len);
            for (k, &src) in s.indices().iter().enumerate() {
                for i in 0..n {
                    out.data[k * n + i] = a.get(src as usize, i, n);
                }
            }
        }
        Node::Call(op, _) if op.is_filtering() => {
            unreachable!("`Surface::new` verified the tree expanded: no `{}` is left unfiltered", op.name())
        }
        // A filtering built-in in its filtered form (footprint included), or
        // any other built-in: `call` tells them apart by the op alone.
        Node::Call(op, args) | Node::Filtered(op, args) => {
            // Operands on the stack for the usual arities: no allocation per node.
            const INLINE: usize = 8;
            match args.first() {
                Some(first) if args.len() <= INLINE => {
                    let mut a = [col(*first); INLINE];
                    let mut arg_ty = [Type::Float; INLINE];
                    for (k, x) in args.iter().enumerate() {
                        a[k] = col(*x);
                        arg_ty[k] = tree.types[x.index()];
                    }
                    let k = args.len();
                    call(*op, ty, w, &a[..k], &arg_ty[..k], args, out, env, batch, len, tree);
                }
                _ => {
                    let a: Vec<&Col<R>> = args.iter().map(|x| col(*x)).collect();
                    let arg_ty: Vec<Type> = args.iter().map(|x| tree.types[x.index()]).collect();
                    call(*op, ty, w, &a, &arg_ty, args, out, env, batch, len, tree);
                }
            }
        }
    }
}

/// The components `0..dim` of a varying operand, one slice each (unused
/// entries repeat the last), or `None` for a uniform or short column.
fn component_slices<R: Real>(c: &Col<R>, dim: usize, len: usize) -> Option<[&[R]; 4]> {
    if c.uniform || !(1..=4).contains(&dim) || c.width < dim || c.data.len() < dim * len {
        return None;
    }
    Some(std::array::from_fn(|k| &c.data[k.min(dim - 1) * len..(k.min(dim - 1) + 1) * len]))
}

/// A scalar operand as a slice: one value when uniform, else one per point.
fn scalar_slice<R: Real>(c: &Col<R>, len: usize) -> Option<&[R]> {
    c.data.get(..if c.uniform { 1 } else { len })
}

/// The fewest points the batched noise kernels take: below it the
/// per-point functions (the same bits) cost less than the batched kernels'
/// dispatch and set-up (`benches/interp.rs` at batch 1).
const BATCHED_FROM: usize = 8;

/// `noise(p)` over a varying `p` by the batched kernels (the same bits as
/// the per-point functions); false when `p` is uniform (one point: the
/// per-point path) or the shapes do not fit.
fn batched_noise<R: Real>(out: &mut Col<R>, p: &Col<R>, dim: usize, len: usize) -> bool {
    if len < BATCHED_FROM {
        return false;
    }
    let Some(p) = component_slices(p, dim, len) else {
        return false;
    };
    set_len(out, 1, false, len);
    noise_simd::noise(&p[..dim], &mut out.data).is_ok()
}

/// `fbm` / `turbulence` over a varying point by the batched kernels (the
/// same bits as the per-point functions); false when the point is uniform
/// or the shapes do not fit.
fn batched_fractal<R: Real>(out: &mut Col<R>, a: &[&Col<R>], dim: usize, turbulent: bool, len: usize) -> bool {
    if !(dim == 3 || dim == 4) || len < BATCHED_FROM {
        return false;
    }
    let Some(p) = component_slices(a[0], dim, len) else {
        return false;
    };
    let (Some(octaves), Some(lacunarity), Some(gain)) =
        (scalar_slice(a[1], len), scalar_slice(a[2], len), scalar_slice(a[3], len))
    else {
        return false;
    };
    let Some(footprint) = scalar_slice(a[4], len) else {
        return false;
    };
    let footprint = Some(footprint);
    let f = noise_simd::Fractal { octaves, lacunarity, gain, footprint, turbulent };
    set_len(out, 1, false, len);
    noise_simd::fractal(&p[..dim], &f, &mut out.data).is_ok()
}

/// One built-in over the batch. A filtering op ([`Op::is_filtering`]) is
/// its filtered form here, with the operands of its filtered overload
/// (footprint included): the tree of a [`Surface`] passed
/// `verify_expanded`, so no filtering op reaches this as a plain call.
#[allow(clippy::too_many_arguments)]
fn call<R: Real>(
    op: Op,
    ty: Type,
    w: usize,
    a: &[&Col<R>],
    arg_ty: &[Type],
    args: &[shade_ir::NodeId],
    out: &mut Col<R>,
    env: &Env<R>,
    batch: &Batch<R>,
    len: usize,
    tree: &ShadeTree,
) {
    macro_rules! cw {
        (1, $f:expr) => {
            componentwise(out, w, [a[0]], len, |[x]| $f(x))
        };
        (2, $f:expr) => {
            componentwise(out, w, [a[0], a[1]], len, |[x, y]| $f(x, y))
        };
        (3, $f:expr) => {
            componentwise(out, w, [a[0], a[1], a[2]], len, |[x, y, z]| $f(x, y, z))
        };
    }
    ops::componentwise_builtin!(op, cw, {
        match op {
            Op::Noise | Op::UNoise if batched_noise(out, a[0], arg_ty[0].width(), len) => {
                if op == Op::UNoise {
                    for v in out.data.iter_mut() {
                        *v = R::HALF + R::HALF * *v;
                    }
                }
            }
            Op::Fbm | Op::Turbulence if batched_fractal(out, a, arg_ty[0].width(), op == Op::Turbulence, len) => {}
            Op::Spline => spline(out, ty, a, len),
            Op::MixMaterial => {
                // `ops::call_at`'s `mix_material` a component at a time: the
                // same `mix` by the float `t`.
                let uniform = a.iter().all(|c| c.uniform);
                let n = set_len(out, 3, uniform, len);
                for k in 0..3 {
                    for i in 0..n {
                        let t = a[2].get(0, i, n);
                        out.data[k * n + i] = scalar::mix(a[0].get(k, i, n), a[1].get(k, i, n), t);
                    }
                }
            }
            Op::Phong => {
                // Depends on the point (P, I) even when its inputs are uniform.
                let n = set_len(out, 3, false, len);
                for i in 0..n {
                    let mask = batch.visible.get(i).copied().unwrap_or(u64::MAX);
                    let (ka, kd, ks, q, normal) =
                        (a[0].v3(i, n), a[1].v3(i, n), a[2].v3(i, n), a[3].get(0, i, n), a[4].v3(i, n));
                    let v = ops::phong_at(ka, kd, ks, q, normal, batch.p[i], batch.i[i], mask, env);
                    for (k, x) in v.iter().enumerate().take(3) {
                        out.data[k * n + i] = *x;
                    }
                }
            }
            _ => {
                macro_rules! at {
                    ($op:expr) => {{
                        let bound = ops::bind($op, args, env, tree);
                        pointwise(out, w, a, len, |i, n| {
                            ops::call_at(
                                $op,
                                ty,
                                #[inline(always)]
                                |k| a[k].comps(i, n),
                                arg_ty,
                                &bound,
                            )
                        })
                    }};
                }
                ops::call_at_op!(op, at, unreachable!("`{}` has no evaluation over columns", op.name()))
            }
        }
    })
}

/// `spline` over the batch. The knots go into one buffer (on the stack for
/// up to 16), read once per batch when they are uniform (parameters,
/// constants: the usual case), else once per point; no allocation per
/// point. The kernels of [`ops::spline_at`].
fn spline<R: Real>(out: &mut Col<R>, ty: Type, a: &[&Col<R>], len: usize) {
    const INLINE: usize = 16;
    let knots = &a[1..];
    let fixed = knots.iter().all(|c| c.uniform);
    let uniform = a.iter().all(|c| c.uniform);
    if ty == Type::Float {
        let (mut stack, mut heap) = ([R::ZERO; INLINE], Vec::new());
        let ks: &mut [R] = if knots.len() <= INLINE {
            &mut stack[..knots.len()]
        } else {
            heap.resize(knots.len(), R::ZERO);
            &mut heap
        };
        if fixed {
            for (k, c) in ks.iter_mut().zip(knots) {
                *k = c.data[0];
            }
        }
        let n = set_len(out, 1, uniform, len);
        for i in 0..n {
            if !fixed {
                for (k, c) in ks.iter_mut().zip(knots) {
                    *k = c.get(0, i, n);
                }
            }
            out.data[i] = pattern::spline(a[0].get(0, i, n), ks);
        }
    } else {
        let (mut stack, mut heap) = ([V3::splat(R::ZERO); INLINE], Vec::new());
        let ks: &mut [V3<R>] = if knots.len() <= INLINE {
            &mut stack[..knots.len()]
        } else {
            heap.resize(knots.len(), V3::splat(R::ZERO));
            &mut heap
        };
        if fixed {
            for (k, c) in ks.iter_mut().zip(knots) {
                *k = c.v3(0, 1);
            }
        }
        let n = set_len(out, 3, uniform, len);
        for i in 0..n {
            if !fixed {
                for (k, c) in ks.iter_mut().zip(knots) {
                    *k = c.v3(i, n);
                }
            }
            let v = pattern::spline3(a[0].get(0, i, n), ks);
            out.data[i] = v.x;
            out.data[n + i] = v.y;
            out.data[2 * n + i] = v.z;
        }
    }
}

#[cfg(test)]
mod shading_point_tests {
    use super::*;

    /// `global`, `component_mut` and `convert` cover every component of
    /// every row of `shade_ir::SHADING_POINT`, each its own field.
    #[test]
    fn accessors_cover_the_table() {
        let mut p = ShadingPoint::<f64>::default();
        let mut k = 0.0;
        for g in Global::ALL {
            for c in 0..g.components() {
                k += 1.0;
                *p.component_mut(g, c) = k;
            }
        }
        let mut k = 0.0;
        for g in Global::ALL {
            let v = p.global(g);
            for (c, x) in v.iter().enumerate() {
                if c < g.components() {
                    k += 1.0;
                    assert_eq!(*x, k, "{} component {c}", g.name());
                } else {
                    assert_eq!(*x, 0.0);
                }
            }
        }
        let q: ShadingPoint<f32> = p.convert();
        for g in Global::ALL {
            assert_eq!(q.global(g).map(f64::from), p.global(g), "{}", g.name());
        }
    }
}
