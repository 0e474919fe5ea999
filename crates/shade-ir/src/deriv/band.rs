//! The band-limiting mode of derivative expansion: each old node's
//! band-limited value (`Expander::val`) and its deviation over the
//! footprint (`Expander::dev`). The rules are in [`crate::bandlimit`].
//!
//! A value with no smoothed or noise node upstream (`clean`) takes its
//! deviation from its gradient (`PIXEL_SD` times the length of its screen
//! derivatives), which keeps correlations: `200 P.x - 199 P.x` has the
//! deviation of `P.x`. Past a smoothed node the deviation is propagated
//! (Yang and Barnes's mean-variance statistics): each rule gives the
//! deviation of its result, sums add variances (independence assumed),
//! products drop the covariance, and any other function of such a value
//! takes its gradient's.

use super::{Dir, Expander};
use crate::bandlimit::{self, ABS_NOISE_VAR, NOISE_DAMP, NOISE_VAR, PIXEL_SD};
use crate::builtins::Op;
use crate::ir::{BinaryOp, Node, NodeId, UnaryOp};
use crate::types::Type;

impl Expander<'_> {
    fn nodes(&mut self, i: usize) -> bandlimit::Nodes<'_> {
        let span = self.tree.spans[i];
        bandlimit::Nodes { b: &mut self.b, span }
    }

    /// `sqrt(a^2 + b^2)` of optional deviations.
    fn quadrature(&mut self, a: Option<NodeId>, b: Option<NodeId>, i: usize) -> Option<NodeId> {
        match (a, b) {
            (None, x) | (x, None) => x,
            (Some(a), Some(b)) => {
                let mut n = self.nodes(i);
                let a2 = n.mul(a, a);
                let b2 = n.mul(b, b);
                let s = n.addn(a2, b2);
                Some(n.call1(Op::Sqrt, s))
            }
        }
    }

    /// `PIXEL_SD` times the length of the screen gradient of `a - b`
    /// (old nodes; `b` may be absent), componentwise.
    fn gradient_sd(&mut self, a: NodeId, b: Option<NodeId>, i: usize) -> Option<NodeId> {
        let mut sq: Option<NodeId> = None;
        for d in [Dir::X, Dir::Y] {
            let da = self.deriv[d as usize][a.index()];
            let db = b.and_then(|b| self.deriv[d as usize][b.index()]);
            let g = match (da, db) {
                (None, None) => continue,
                (Some(x), None) => x,
                (None, Some(y)) => self.nodes(i).neg(y),
                (Some(x), Some(y)) => self.nodes(i).sub(x, y),
            };
            let mut n = self.nodes(i);
            let g2 = n.mul(g, g);
            sq = Some(match sq {
                None => g2,
                Some(s) => n.addn(s, g2),
            });
        }
        let s = sq?;
        let mut n = self.nodes(i);
        let r = n.call1(Op::Sqrt, s);
        Some(n.mulk(r, PIXEL_SD))
    }

    /// The deviation of `a - b` (`b` may be absent), `None` where it is
    /// zero: by the gradient where both are clean, else in quadrature.
    fn deviation(&mut self, a: NodeId, b: Option<NodeId>, i: usize) -> Option<NodeId> {
        let clean = self.clean[a.index()] && b.is_none_or(|b| self.clean[b.index()]);
        let s = if clean {
            self.gradient_sd(a, b, i)?
        } else {
            let (da, db) = (self.dev[a.index()], b.and_then(|b| self.dev[b.index()]));
            self.quadrature(da, db, i)?
        };
        // A deviation that folds to zero does not vary: no rule.
        match self.b.constant(s).and_then(|c| c.components()) {
            Some(cs) if cs.iter().all(|c| *c == 0.0) => None,
            _ => Some(s),
        }
    }

    /// Computes `val[i]`, `dev[i]` and `clean[i]` for old node `i` (after
    /// `copy(i)` and its derivatives).
    pub(super) fn band(&mut self, i: usize) {
        let old = self.tree.nodes[i].clone();
        let plain = self.map[i];
        let ops = old.operands();
        let ty = self.tree.types[i];
        // The builder may have simplified the plain node to an operand.
        if let Some(o) = ops.iter().find(|o| self.map[o.index()] == plain).copied() {
            self.val[i] = self.val[o.index()];
            self.dev[i] = self.dev[o.index()];
            self.clean[i] = self.clean[o.index()];
            return;
        }
        let upstream_clean = ops.iter().all(|o| self.clean[o.index()]);
        if let Some((v, d)) = self.rule(i) {
            self.val[i] = v;
            self.dev[i] = d;
            self.clean[i] = false;
            return;
        }
        self.val[i] = self.rebuilt(i);
        let source =
            matches!(old, Node::Filtered(Op::Fbm | Op::Turbulence, _) | Node::Call(Op::Fbm | Op::Turbulence, _));
        self.clean[i] = upstream_clean && !source;
        if !ty.is_float_like() {
            return;
        }
        self.dev[i] = if source {
            let lin = self.gradient_sd(NodeId(i as u32), None, i);
            let op = if matches!(old, Node::Filtered(Op::Fbm, _) | Node::Call(Op::Fbm, _)) {
                Op::Fbm
            } else {
                Op::Turbulence
            };
            let removed = self.fractal_removed(op, plain, i);
            self.quadrature(lin, removed, i)
        } else if self.clean[i] {
            self.gradient_sd(NodeId(i as u32), None, i)
        } else {
            self.propagated(i)
        };
    }

    /// The plain node of old node `i` with each operand's band-limited
    /// value in place of its plain one (the plain node when none differs).
    fn rebuilt(&mut self, i: usize) -> NodeId {
        let plain = self.map[i];
        let ops = self.tree.nodes[i].operands();
        if ops.iter().all(|o| self.val[o.index()] == self.map[o.index()]) {
            return plain;
        }
        let subst: Vec<(NodeId, NodeId)> = ops.iter().map(|o| (self.map[o.index()], self.val[o.index()])).collect();
        let node = self.b.node(plain).map_operands(|x| subst.iter().find(|(p, _)| *p == x).map_or(x, |(_, v)| *v));
        let ty = self.b.ty(plain);
        self.add(node, ty, i)
    }

    /// `step(e, c fract(u))` as one pattern (`c` a value that does not
    /// vary; the RenderMan idiom for joints and stripes): `step(e, c
    /// fract(u)) = 1 - floor(u) + floor(u - q)` with `q = clamp(e / c, 0,
    /// 1)` for `c > 0`, and `E floor` is exact. Smoothing the fract first
    /// and the step of it second would take `fract(u)` over the pixel,
    /// which is close to 0 and to 1 beside a jump, for a Gaussian.
    fn step_of_fract(&mut self, i: usize, edge: NodeId, x: NodeId) -> Option<(NodeId, Option<NodeId>)> {
        let ty = self.tree.types[i];
        let (fr, scale) = match self.tree.node(x).clone() {
            Node::Call(Op::Fract, a) => (a[0], None),
            Node::Binary(BinaryOp::Mul, a, b) => {
                let fract_of = |k: NodeId| match self.tree.node(k) {
                    Node::Call(Op::Fract, f) => Some(f[0]),
                    _ => None,
                };
                match (fract_of(a), fract_of(b)) {
                    (Some(u), None) if self.dev[b.index()].is_none() && self.deriv_free(b) => (u, Some(b)),
                    (None, Some(u)) if self.dev[a.index()].is_none() && self.deriv_free(a) => (u, Some(a)),
                    _ => return None,
                }
            }
            _ => return None,
        };
        if self.tree.types[fr.index()] != ty || self.dev[edge.index()].is_some() || !self.deriv_free(edge) {
            return None;
        }
        let s = self.deviation(fr, None, i)?;
        let (u, e) = (self.val[fr.index()], self.val[edge.index()]);
        let c = scale.map(|c| self.val[c.index()]);
        let plain = self.rebuilt(i);
        let mut n = self.nodes(i);
        let q = match c {
            Some(c) => {
                let cp = n.positive(c);
                n.div(e, cp)
            }
            None => e,
        };
        let (lo, hi) = (n.k(0.0, ty), n.k(1.0, ty));
        let q = n.call(Op::Clamp, vec![q, lo, hi]);
        let (f0, _) = n.floor(u, s);
        let shifted = n.sub(u, q);
        let (f1, _) = n.floor(shifted, s);
        let one = n.k(1.0, ty);
        let a = n.sub(one, f0);
        let mean = n.addn(a, f1);
        let mean = n.call(Op::Clamp, vec![mean, lo, hi]);
        let sd = n.bernoulli(mean);
        let zero = n.k(0.0, ty);
        let sd = n.where_varying(s, u, sd, zero);
        let mut v = n.where_varying(s, u, mean, plain);
        if let Some(c) = c {
            // Only for a positive scale: the identity needs c > 0.
            let cm = n.max_component(c);
            let z = n.k(0.0, Type::Float);
            let ok = n.add(Node::Binary(BinaryOp::Gt, cm, z), Type::Bool);
            v = n.select(ok, v, plain);
        }
        Some((v, Some(sd)))
    }

    /// Whether old node `k` has no screen derivative (it does not vary
    /// over the footprint).
    fn deriv_free(&self, k: NodeId) -> bool {
        self.deriv[Dir::X as usize][k.index()].is_none() && self.deriv[Dir::Y as usize][k.index()].is_none()
    }

    /// The smoothed value and deviation of old node `i`, if a rule applies
    /// and its operand varies.
    fn rule(&mut self, i: usize) -> Option<(NodeId, Option<NodeId>)> {
        let ty = self.tree.types[i];
        if !ty.is_float_like() {
            return None;
        }
        if let Node::Call(Op::Step, args) = &self.tree.nodes[i] {
            let (edge, x) = (args[0], args[1]);
            if let Some(r) = self.step_of_fract(i, edge, x) {
                return Some(r);
            }
        }
        match self.tree.nodes[i].clone() {
            Node::Call(op, args) => {
                let k = bandlimit::smoothed_operand(op)?;
                let same_types = args.iter().all(|a| self.tree.types[a.index()] == ty);
                let noise = matches!(op, Op::Noise | Op::UNoise | Op::VNoise);
                if !(same_types || op == Op::Spline || noise) {
                    return None;
                }
                let s = match op {
                    Op::Step | Op::Min | Op::Max => self.deviation(args[1], Some(args[0]), i)?,
                    _ => self.deviation(args[k], None, i)?,
                };
                let means: Vec<NodeId> = args.iter().map(|a| self.val[a.index()]).collect();
                let plain = self.rebuilt(i);
                let lin = if noise { self.gradient_sd(NodeId(i as u32), None, i) } else { None };
                let mut n = self.nodes(i);
                let (smooth, sd) = match op {
                    Op::Sin | Op::Cos => {
                        // Exact at s = 0 as written (e^0 = 1): no select.
                        let (mean, sd) = n.sinusoid(op, means[0], s);
                        return Some((mean, Some(sd)));
                    }
                    Op::Exp => {
                        let s2 = n.mul(s, s);
                        let h = n.mulk(s2, 0.5);
                        let a = n.addn(means[0], h);
                        let mean = n.call1(Op::Exp, a);
                        let g = n.call1(Op::Exp, s2);
                        let g = n.addk(g, -1.0);
                        let r = n.root(g);
                        let sd = n.mul(mean, r);
                        return Some((mean, Some(sd)));
                    }
                    Op::Erf | Op::Erfc => {
                        // E erf(X) = erf(m / sqrt(1 + 2 s^2)); the deviation
                        // by the slope there.
                        let s2 = n.mul(s, s);
                        let q = n.mulk(s2, 2.0);
                        let q = n.addk(q, 1.0);
                        let r = n.call1(Op::Sqrt, q);
                        let mm = n.div(means[0], r);
                        let mean = n.call1(op, mm);
                        let m2 = n.mul(mm, mm);
                        let nm2 = n.neg(m2);
                        let e = n.call1(Op::Exp, nm2);
                        let slope = n.mulk(e, 2.0 / std::f64::consts::PI.sqrt());
                        let sr = n.div(s, r);
                        (mean, n.mul(slope, sr))
                    }
                    Op::Abs => {
                        // E|X| = 2 E relu(X) - m; E X^2 = m^2 + s^2.
                        let r = n.relu(means[0], s);
                        let r2 = n.mulk(r, 2.0);
                        let mean = n.sub(r2, means[0]);
                        let m2 = n.mul(means[0], means[0]);
                        let s2 = n.mul(s, s);
                        let q = n.addn(m2, s2);
                        let mm = n.mul(mean, mean);
                        let v = n.sub(q, mm);
                        (mean, n.root(v))
                    }
                    Op::Max | Op::Min => {
                        // max(a, b) = a + relu(b - a) = b + relu(a - b), and
                        // min(a, b) = b - relu(b - a) = a - relu(a - b): from
                        // the side that is more often the result, so that a
                        // far-off other side does not cancel it.
                        let (a, b) = (means[0], means[1]);
                        let d = n.sub(b, a);
                        let nd = n.neg(d);
                        let (r, sd) = n.relu_moments(d, s);
                        let (r2, _) = n.relu_moments(nd, s);
                        let (from_a, from_b) =
                            if op == Op::Max { (n.addn(a, r), n.addn(b, r2)) } else { (n.sub(a, r2), n.sub(b, r)) };
                        // For max, a is the base where a >= b; for min where a <= b.
                        let cmp = if op == Op::Max { BinaryOp::Ge } else { BinaryOp::Le };
                        (n.pick(cmp, a, b, from_a, from_b), sd)
                    }
                    Op::Clamp | Op::Saturate => {
                        // clamp(x, lo, hi) = lo + relu(x - lo) - relu(x - hi)
                        // for lo <= hi; deviation s P(lo < X < hi).
                        let (lo, hi) =
                            if op == Op::Clamp { (means[1], means[2]) } else { (n.k(0.0, ty), n.k(1.0, ty)) };
                        let a = n.sub(means[0], lo);
                        let b = n.sub(means[0], hi);
                        let ra = n.relu(a, s);
                        let rb = n.relu(b, s);
                        let d = n.sub(ra, rb);
                        let below = n.addn(lo, d);
                        // Above the middle: hi - relu(hi - x) + relu(lo - x),
                        // so that a mean far above hi does not cancel.
                        let na = n.neg(a);
                        let nb = n.neg(b);
                        let rna = n.relu(na, s);
                        let rnb = n.relu(nb, s);
                        let d2 = n.sub(rna, rnb);
                        let above = n.addn(hi, d2);
                        let mid = n.addn(lo, hi);
                        let mid = n.mulk(mid, 0.5);
                        let v = n.pick(BinaryOp::Le, means[0], mid, below, above);
                        // P(lo < X < hi) = P(X > lo) - P(X > hi).
                        let pa = n.prob(b, s);
                        let pb = n.prob(a, s);
                        let inside = n.sub(pb, pa);
                        let sd = n.mul(s, inside);
                        let v = if op == Op::Clamp {
                            // Bounds in the wrong order: the plain clamp.
                            let lo_s = n.max_component(lo);
                            let hi_s = n.max_component(hi);
                            let ok = n.add(Node::Binary(BinaryOp::Le, lo_s, hi_s), Type::Bool);
                            n.select(ok, v, plain)
                        } else {
                            v
                        };
                        (v, sd)
                    }
                    Op::Step => {
                        let d = n.sub(means[1], means[0]);
                        let p = n.prob(d, s);
                        let sd = n.bernoulli(p);
                        (p, sd)
                    }
                    Op::Fract => n.fract(means[0], s),
                    Op::Floor => n.floor(means[0], s),
                    Op::Ceil => {
                        // ceil(x) = -floor(-x).
                        let m = n.neg(means[0]);
                        let (f, sd) = n.floor(m, s);
                        (n.neg(f), sd)
                    }
                    Op::Mod => {
                        // mod(x, y) = y fract(x / y); y = 0 gives 0 as the plain op.
                        let y = means[1];
                        let ay = n.call1(Op::Abs, y);
                        let ayp = n.positive(ay);
                        let one = n.k(1.0, ty);
                        let most = n.max_component(ay);
                        let zero = n.k(0.0, Type::Float);
                        let yz = n.add(Node::Binary(BinaryOp::Eq, most, zero), Type::Bool);
                        let ys = n.select(yz, one, y);
                        let q = n.div(means[0], ys);
                        let sq = n.div(s, ayp);
                        let (f, fsd) = n.fract(q, sq);
                        (n.mul(y, f), n.mul(ay, fsd))
                    }
                    Op::Noise | Op::UNoise | Op::VNoise => {
                        // The mean plus e^{-D |s|^2} of the rest; what the
                        // footprint removed stays as deviation.
                        let s2 = if n.ty(s) == Type::Float {
                            n.mul(s, s)
                        } else {
                            n.add(Node::Call(Op::Dot, vec![s, s]), Type::Float)
                        };
                        let h = n.mulk(s2, -NOISE_DAMP);
                        let a = n.call1(Op::Exp, h);
                        let var = if op == Op::UNoise { NOISE_VAR / 4.0 } else { NOISE_VAR };
                        let a2 = n.mul(a, a);
                        let one = n.k(1.0, Type::Float);
                        let rest = n.sub(one, a2);
                        let removed = n.mulk(rest, var);
                        let removed = n.root(removed);
                        let a = n.splat(a, ty);
                        let removed = n.splat(removed, ty);
                        let mid = n.k(if op == Op::UNoise { 0.5 } else { 0.0 }, ty);
                        let d = n.sub(plain, mid);
                        let ad = n.mul(a, d);
                        let mean = n.addn(mid, ad);
                        let sd = match lin {
                            Some(l) => {
                                let kept = n.mul(a, l);
                                let k2 = n.mul(kept, kept);
                                let r2 = n.mul(removed, removed);
                                let t = n.addn(k2, r2);
                                n.call1(Op::Sqrt, t)
                            }
                            None => removed,
                        };
                        (mean, sd)
                    }
                    Op::Spline => {
                        let (lo, hi) = (n.k(0.0, Type::Float), n.k(1.0, Type::Float));
                        n.clamped(op, &means, 0, lo, hi, s, ty)
                    }
                    Op::Smoothstep => {
                        let lo = n.call(Op::Min, vec![means[0], means[1]]);
                        let hi = n.call(Op::Max, vec![means[0], means[1]]);
                        n.clamped(op, &means, 2, lo, hi, s, ty)
                    }
                    _ => n.hermite(op, &means, k, s, ty),
                };
                let m = match op {
                    Op::Step | Op::Min | Op::Max => n.sub(means[1], means[0]),
                    _ => means[k],
                };
                let zero = n.k(0.0, ty);
                let sd = n.where_varying(s, m, sd, zero);
                Some((n.where_varying(s, m, smooth, plain), Some(sd)))
            }
            Node::Select { cond, accept, reject } => {
                let Node::Binary(cmp, a, b) = self.tree.node(cond).clone() else { return None };
                if !cmp.is_comparison()
                    || matches!(cmp, BinaryOp::Eq | BinaryOp::Ne)
                    || self.tree.types[a.index()] != Type::Float
                {
                    return None;
                }
                let s = self.deviation(a, Some(b), i)?;
                let (va, vb) = (self.val[a.index()], self.val[b.index()]);
                let (acc, rej) = (self.val[accept.index()], self.val[reject.index()]);
                let (da, dr) = (self.dev[accept.index()], self.dev[reject.index()]);
                let plain = self.rebuilt(i);
                let mut n = self.nodes(i);
                // P(a < b) = Phi((b - a) / s); P(a > b) = Phi((a - b) / s).
                let d = if matches!(cmp, BinaryOp::Lt | BinaryOp::Le) { n.sub(vb, va) } else { n.sub(va, vb) };
                let p = n.prob(d, s);
                let spread = n.bernoulli(p);
                let p = n.splat(p, ty);
                let diff = n.sub(acc, rej);
                let pd = n.mul(diff, p);
                let smooth = n.addn(rej, pd);
                let ad = n.call1(Op::Abs, diff);
                let spread = n.splat(spread, ty);
                let mut sd = n.mul(ad, spread);
                // The sides' own deviations, weighted by how often each is taken.
                for (side, w) in [(da, Some(p)), (dr, None)] {
                    if let Some(side) = side {
                        let w = match w {
                            Some(p) => p,
                            None => {
                                let one = n.k(1.0, ty);
                                n.sub(one, p)
                            }
                        };
                        let t = n.mul(side, w);
                        let t2 = n.mul(t, t);
                        let s2 = n.mul(sd, sd);
                        let v = n.addn(s2, t2);
                        sd = n.call1(Op::Sqrt, v);
                    }
                }
                let zero = n.k(0.0, ty);
                let sd = n.where_varying(s, d, sd, zero);
                Some((n.where_varying(s, d, smooth, plain), Some(sd)))
            }
            _ => None,
        }
    }

    /// The deviation of old node `i`, not clean and without a rule,
    /// from its operands' deviations.
    fn propagated(&mut self, i: usize) -> Option<NodeId> {
        let ty = self.tree.types[i];
        let d = |this: &Self, k: NodeId| this.dev[k.index()];
        match self.tree.nodes[i].clone() {
            Node::Unary(UnaryOp::Neg, a) | Node::Swizzle(a, _) | Node::Splat(a) => {
                let da = d(self, a)?;
                let node = self.tree.nodes[i].map_operands(|_| da);
                Some(self.add(node, ty, i))
            }
            Node::Convert(a) if self.tree.types[a.index()].is_float_like() => {
                let da = d(self, a)?;
                Some(self.add(Node::Convert(da), ty, i))
            }
            Node::Compose(parts) => {
                if parts.iter().all(|p| d(self, *p).is_none()) {
                    return None;
                }
                let comps: Vec<NodeId> = parts
                    .iter()
                    .map(|p| d(self, *p).unwrap_or_else(|| self.zero(self.tree.types[p.index()], i)))
                    .collect();
                Some(self.add(Node::Compose(comps), ty, i))
            }
            Node::Binary(op, a, b) => {
                let (sa, sb) = (d(self, a), d(self, b));
                let (ma, mb) = (self.val[a.index()], self.val[b.index()]);
                match op {
                    BinaryOp::Add | BinaryOp::Sub => self.quadrature(sa, sb, i),
                    BinaryOp::Mul => {
                        // Var(ab) = sa^2 sb^2 + ma^2 sb^2 + mb^2 sa^2.
                        let mut n = self.nodes(i);
                        let x = sa.map(|sa| n.mul(sa, mb));
                        let y = sb.map(|sb| n.mul(sb, ma));
                        let z = sa.zip(sb).map(|(sa, sb)| n.mul(sa, sb));
                        let xy = self.quadrature(x, y, i);
                        self.quadrature(xy, z, i)
                    }
                    BinaryOp::Div => {
                        // By the delta method: |1/b| (sa (+) |a/b| sb).
                        let mut n = self.nodes(i);
                        let ab = n.call1(Op::Abs, mb);
                        let ab = n.positive(ab);
                        let q = n.div(ma, ab);
                        let y = sb.map(|sb| n.mul(sb, q));
                        let num = self.quadrature(sa, y, i)?;
                        Some(self.nodes(i).div(num, ab))
                    }
                    _ => None,
                }
            }
            Node::Select { cond, accept, reject } => {
                let (da, db) = (d(self, accept), d(self, reject));
                if da.is_none() && db.is_none() {
                    return None;
                }
                let da = da.unwrap_or_else(|| self.zero(ty, i));
                let db = db.unwrap_or_else(|| self.zero(ty, i));
                let c = self.val[cond.index()];
                Some(self.add(Node::Select { cond: c, accept: da, reject: db }, ty, i))
            }
            Node::Call(Op::Mix, args) if args.iter().all(|a| self.tree.types[a.index()] == ty) => {
                let (sa, sb, st) = (d(self, args[0]), d(self, args[1]), d(self, args[2]));
                let (a, b, t) = (self.val[args[0].index()], self.val[args[1].index()], self.val[args[2].index()]);
                let mut n = self.nodes(i);
                let one = n.k(1.0, ty);
                let omt = n.sub(one, t);
                let x = sa.map(|sa| n.mul(sa, omt));
                let y = sb.map(|sb| n.mul(sb, t));
                let z = st.map(|st| {
                    let diff = n.sub(b, a);
                    n.mul(st, diff)
                });
                let xy = self.quadrature(x, y, i);
                self.quadrature(xy, z, i)
            }
            _ => self.gradient_sd(NodeId(i as u32), None, i),
        }
    }

    /// The deviation of the octaves that the footprint clamped away from
    /// a filtered `fbm` or `turbulence` (`plain`, in the new tree):
    /// `V sum_{n <= i < octaves} gain^{2i}` with the continuous octave
    /// count `n` of the filter, `V` the variance of one octave of noise
    /// ([`NOISE_VAR`]) or of its absolute value ([`ABS_NOISE_VAR`]).
    fn fractal_removed(&mut self, op: Op, plain: NodeId, i: usize) -> Option<NodeId> {
        let Node::Filtered(_, xs) = self.b.node(plain).clone() else { return None };
        if xs.len() != 5 {
            return None;
        }
        let (oct, lac, gain, fp) = (xs[1], xs[2], xs[3], xs[4]);
        if self.b.constant(fp).and_then(|c| c.as_f64()) == Some(0.0) {
            return None;
        }
        let var = if op == Op::Fbm { NOISE_VAR } else { ABS_NOISE_VAR };
        let mut n = self.nodes(i);
        let f = Type::Float;
        let most = n.add(Node::Convert(oct), f);
        let (lo, hi) = (n.k(0.0, f), n.k(64.0, f));
        let most = n.add(Node::Call(Op::Clamp, vec![most, lo, hi]), f);
        // The filter's octave count (`fbm_octave_count`).
        let fpp = n.positive(fp);
        let l2 = n.call1(Op::Log2, fpp);
        let h = n.mulk(l2, -0.5);
        let num = n.addk(h, -1.0);
        let one = n.k(1.0, f);
        let lac_ok = n.add(Node::Binary(BinaryOp::Gt, lac, one), Type::Bool);
        let lacp = n.positive(lac);
        let ll = n.call1(Op::Log2, lacp);
        let ll = n.select(lac_ok, ll, one);
        let cnt = n.div(num, ll);
        let cnt = n.call(Op::Clamp, vec![cnt, lo, most]);
        // g^{2n} (1 - g^{2 (octaves - n)}) / (1 - g^2), |g| at most 0.95.
        let g = n.call1(Op::Abs, gain);
        let (tiny, top) = (n.k(1e-6, f), n.k(0.95, f));
        let g = n.call(Op::Clamp, vec![g, tiny, top]);
        let lg = n.call1(Op::Log2, g);
        let a = n.mul(cnt, lg);
        let a = n.mulk(a, 2.0);
        let first = n.call1(Op::Exp2, a);
        let rest = n.sub(most, cnt);
        let b = n.mul(rest, lg);
        let b = n.mulk(b, 2.0);
        let tail = n.call1(Op::Exp2, b);
        let keep = n.sub(one, tail);
        let g2 = n.mul(g, g);
        let den = n.sub(one, g2);
        let sum = n.mul(first, keep);
        let sum = n.div(sum, den);
        let v = n.mulk(sum, var);
        Some(n.root(v))
    }
}
