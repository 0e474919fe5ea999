//! Lowering one surface's nodes into a naga function (`Lowerer`), with
//! the expression and statement builder it writes through.

use super::*;

/// Appends expressions and statements to a function, covering every
/// expression that needs it with an `Emit`.
pub(super) struct FnBuilder {
    pub(super) f: Function,
    pub(super) emit_from: usize,
}

impl FnBuilder {
    pub(super) fn new(f: Function) -> FnBuilder {
        let emit_from = f.expressions.len();
        FnBuilder { f, emit_from }
    }
    pub(super) fn flush(&mut self) {
        let len = self.f.expressions.len();
        if len > self.emit_from {
            let range = self.f.expressions.range_from(self.emit_from);
            self.f.body.push(Statement::Emit(range), Span::UNDEFINED);
        }
        self.emit_from = len;
    }
    pub(super) fn expr(&mut self, e: Expression) -> Handle<Expression> {
        if e.needs_pre_emit() {
            self.flush();
            let h = self.f.expressions.append(e, Span::UNDEFINED);
            self.emit_from = self.f.expressions.len();
            h
        } else {
            self.f.expressions.append(e, Span::UNDEFINED)
        }
    }
    pub(super) fn stmt(&mut self, s: Statement) {
        self.flush();
        self.f.body.push(s, Span::UNDEFINED);
    }
    pub(super) fn call(
        &mut self,
        function: Handle<Function>,
        arguments: Vec<Handle<Expression>>,
    ) -> Handle<Expression> {
        self.flush();
        let result = self.f.expressions.append(Expression::CallResult(function), Span::UNDEFINED);
        self.emit_from = self.f.expressions.len();
        self.f.body.push(Statement::Call { function, arguments, result: Some(result) }, Span::UNDEFINED);
        result
    }
    pub(super) fn name(&mut self, h: Handle<Expression>, name: String) {
        self.f.named_expressions.insert(h, name);
    }
    pub(super) fn finish(mut self) -> Function {
        self.flush();
        self.f
    }
}

pub(super) fn literal_f32(x: f64) -> Result<Literal, String> {
    let v = x as f32;
    if v.is_finite() { Ok(Literal::F32(v)) } else { Err(format!("constant {x} does not fit in f32")) }
}

/// The member of `ShadeInput` that holds the shadow mask: the one after
/// the globals (`shade_ir::SHADING_POINT`).
pub(super) const VISIBLE_MEMBER: u32 = shade_ir::SHADING_POINT.len() as u32;

/// The member of `ShadeInput` that holds a global: its row of
/// `shade_ir::SHADING_POINT`, from which the struct is generated.
pub(super) fn global_member(g: Global) -> u32 {
    g as u32
}

pub(super) fn wrap_code(w: Wrap) -> u32 {
    w.code()
}

/// Module-wide handles the surfaces refer to.
pub(super) struct Shared {
    pub(super) functions: BTreeMap<String, Handle<Function>>,
    pub(super) shade_input: Handle<naga::Type>,
    pub(super) projectors: Option<Handle<GlobalVariable>>,
    pub(super) projector_index: BTreeMap<String, u32>,
}

/// A texture slot's variables: read as colour, read as linear data.
pub(super) type SlotVars = (Option<Handle<GlobalVariable>>, Option<Handle<GlobalVariable>>);

/// A surface's resources, made before its function.
pub(super) struct SurfaceVars {
    /// The uniform block's variable and, when the blocks are packed, the
    /// surface's member of it.
    pub(super) params: Option<(Handle<GlobalVariable>, Option<u32>)>,
    /// Per slot: the colour and the linear texture variable.
    pub(super) textures: Vec<SlotVars>,
}

pub(super) struct Lowerer<'a> {
    pub(super) module: &'a mut Module,
    pub(super) shared: &'a Shared,
    pub(super) vars: &'a SurfaceVars,
    pub(super) tree: &'a ShadeTree,
    pub(super) needs: &'a Needs,
    pub(super) b: FnBuilder,
    pub(super) input: Handle<Expression>,
    pub(super) values: Vec<Option<Handle<Expression>>>,
    pub(super) globals: BTreeMap<Global, Handle<Expression>>,
    pub(super) visible: Option<Handle<Expression>>,
    /// Loaded projector matrices, by index.
    pub(super) matrices: BTreeMap<u32, Handle<Expression>>,
    pub(super) depth: Vec<u32>,
}

impl Lowerer<'_> {
    pub(super) fn err(&self, i: usize, m: impl std::fmt::Display) -> Error {
        internal(Some(&self.tree.name), format!("node %{i}: {m}"))
    }

    pub(super) fn value(&self, i: usize, op: shade_ir::NodeId) -> Result<Handle<Expression>, Error> {
        self.values
            .get(op.index())
            .copied()
            .flatten()
            .ok_or_else(|| self.err(i, format!("operand %{} has no value", op.0)))
    }

    pub(super) fn function(&self, i: usize, name: &str) -> Result<Handle<Function>, Error> {
        self.shared
            .functions
            .get(name)
            .copied()
            .ok_or_else(|| self.err(i, format!("library function `{name}` is missing")))
    }

    pub(super) fn global(&mut self, g: Global) -> Handle<Expression> {
        if let Some(h) = self.globals.get(&g) {
            return *h;
        }
        let h = self.b.expr(Expression::AccessIndex { base: self.input, index: global_member(g) });
        self.b.name(h, g.name().to_string());
        self.globals.insert(g, h);
        h
    }

    /// `input.visible`: the shadow mask (bit k clear: light k is occluded).
    pub(super) fn visible(&mut self) -> Handle<Expression> {
        if let Some(h) = self.visible {
            return h;
        }
        let h = self.b.expr(Expression::AccessIndex { base: self.input, index: VISIBLE_MEMBER });
        self.b.name(h, "visible".to_string());
        self.visible = Some(h);
        h
    }

    pub(super) fn literal(&mut self, l: Literal) -> Handle<Expression> {
        self.b.expr(Expression::Literal(l))
    }

    pub(super) fn constant(&mut self, i: usize, c: &Constant) -> Result<Option<Handle<Expression>>, Error> {
        Ok(Some(match *c {
            Constant::Bool(b) => self.literal(Literal::Bool(b)),
            Constant::Int(v) => self.literal(Literal::I32(v)),
            Constant::Float(x) => {
                let l = literal_f32(x).map_err(|m| self.err(i, m))?;
                self.literal(l)
            }
            Constant::Vector { ty: t, c } => {
                let mut components = Vec::new();
                for x in &c[..t.width()] {
                    let l = literal_f32(*x).map_err(|m| self.err(i, m))?;
                    components.push(self.literal(l));
                }
                let ty = shade_ty(self.module, t);
                self.b.expr(Expression::Compose { ty, components })
            }
            Constant::Texture(_) | Constant::Wrap(_) | Constant::Projector(_) => return Ok(None),
        }))
    }

    pub(super) fn math(&mut self, fun: MathFunction, args: &[Handle<Expression>]) -> Handle<Expression> {
        self.b.expr(Expression::Math {
            fun,
            arg: args[0],
            arg1: args.get(1).copied(),
            arg2: args.get(2).copied(),
            arg3: None,
        })
    }

    pub(super) fn lower_node(&mut self, i: usize) -> Result<Option<Handle<Expression>>, Error> {
        let tree = self.tree;
        let node = &tree.nodes[i];
        let ty = tree.types[i];
        Ok(Some(match node {
            Node::Const(c) => return self.constant(i, c),
            Node::Global(g) => self.global(*g),
            Node::Param(p) => {
                let (var, member) = self.vars.params.ok_or_else(|| self.err(i, "a parameter but no uniform block"))?;
                let mut base = self.b.expr(Expression::GlobalVariable(var));
                if let Some(m) = member {
                    base = self.b.expr(Expression::AccessIndex { base, index: m });
                }
                let ptr = self.b.expr(Expression::AccessIndex { base, index: p.0 });
                let load = self.b.expr(Expression::Load { pointer: ptr });
                let h = if ty == Type::Bool {
                    self.b.name(load, format!("{}_bits", shade_ir::field_name(&tree.params[p.index()].name)));
                    let zero = self.literal(Literal::U32(0));
                    self.b.expr(Expression::Binary { op: BinaryOperator::NotEqual, left: load, right: zero })
                } else {
                    load
                };
                self.b.name(h, shade_ir::field_name(&tree.params[p.index()].name));
                h
            }
            Node::Unary(op, a) => {
                let expr = self.value(i, *a)?;
                let op = match op {
                    UnaryOp::Neg => UnaryOperator::Negate,
                    UnaryOp::Not => UnaryOperator::LogicalNot,
                };
                self.b.expr(Expression::Unary { op, expr })
            }
            Node::Binary(op, a, c) => {
                let (left, right) = (self.value(i, *a)?, self.value(i, *c)?);
                if let Some(Plan::Helper { name, .. }) = &self.needs.plans[i] {
                    let f = self.function(i, name)?;
                    self.b.call(f, vec![left, right])
                } else {
                    let op = match op {
                        BinaryOp::Add => BinaryOperator::Add,
                        BinaryOp::Sub => BinaryOperator::Subtract,
                        BinaryOp::Mul => BinaryOperator::Multiply,
                        BinaryOp::Div => BinaryOperator::Divide,
                        BinaryOp::Rem => BinaryOperator::Modulo,
                        BinaryOp::Lt => BinaryOperator::Less,
                        BinaryOp::Le => BinaryOperator::LessEqual,
                        BinaryOp::Gt => BinaryOperator::Greater,
                        BinaryOp::Ge => BinaryOperator::GreaterEqual,
                        BinaryOp::Eq => BinaryOperator::Equal,
                        BinaryOp::Ne => BinaryOperator::NotEqual,
                        BinaryOp::And => BinaryOperator::LogicalAnd,
                        BinaryOp::Or => BinaryOperator::LogicalOr,
                    };
                    self.b.expr(Expression::Binary { op, left, right })
                }
            }
            Node::Select { cond, accept, reject } => {
                let condition = self.value(i, *cond)?;
                let accept = self.value(i, *accept)?;
                let reject = self.value(i, *reject)?;
                self.b.expr(Expression::Select { condition, accept, reject })
            }
            Node::Convert(a) => {
                let expr = self.value(i, *a)?;
                let from = tree.ty(*a);
                match (from, ty) {
                    (Type::Vec3, Type::Color) | (Type::Color, Type::Vec3) => expr,
                    (_, Type::Float) => self.b.expr(Expression::As { expr, kind: ScalarKind::Float, convert: Some(4) }),
                    (_, Type::Int) => self.b.expr(Expression::As { expr, kind: ScalarKind::Sint, convert: Some(4) }),
                    _ => return Err(self.err(i, format!("no conversion from {from} to {ty}"))),
                }
            }
            Node::Splat(a) => {
                let value = self.value(i, *a)?;
                self.b.expr(Expression::Splat { size: vector_size(ty.width()), value })
            }
            Node::Compose(parts) => {
                let mut components = Vec::new();
                for p in parts {
                    components.push(self.value(i, *p)?);
                }
                let t = shade_ty(self.module, ty);
                self.b.expr(Expression::Compose { ty: t, components })
            }
            Node::Swizzle(a, s) => {
                let vector = self.value(i, *a)?;
                let idx = s.indices();
                if idx.len() == 1 {
                    self.b.expr(Expression::AccessIndex { base: vector, index: idx[0] as u32 })
                } else {
                    let comp = |k: usize| match idx.get(k).copied().unwrap_or(0) {
                        0 => SwizzleComponent::X,
                        1 => SwizzleComponent::Y,
                        2 => SwizzleComponent::Z,
                        _ => SwizzleComponent::W,
                    };
                    self.b.expr(Expression::Swizzle {
                        size: vector_size(idx.len()),
                        vector,
                        pattern: [comp(0), comp(1), comp(2), comp(3)],
                    })
                }
            }
            Node::Call(_, args) | Node::Filtered(_, args) => {
                let plan = self.needs.plans[i].clone().ok_or_else(|| self.err(i, "call without a plan"))?;
                return self.lower_call(i, &plan, args).map(Some);
            }
        }))
    }

    pub(super) fn lower_call(
        &mut self,
        i: usize,
        plan: &Plan,
        args: &[shade_ir::NodeId],
    ) -> Result<Handle<Expression>, Error> {
        let tree = self.tree;
        let vals = |s: &Self| -> Result<Vec<Handle<Expression>>, Error> {
            args.iter().filter(|a| !tree.ty(**a).is_static()).map(|a| s.value(i, *a)).collect()
        };
        Ok(match plan {
            Plan::Math(fun) => {
                let v = vals(self)?;
                self.math(*fun, &v)
            }
            Plan::Clamp => {
                let v = vals(self)?;
                let lo = self.math(MathFunction::Max, &[v[0], v[1]]);
                self.math(MathFunction::Min, &[lo, v[2]])
            }
            Plan::Radians => {
                let v = vals(self)?;
                let k = self.literal(Literal::F32((std::f64::consts::PI / 180.0) as f32));
                let k = if tree.ty(args[0]).is_vector() {
                    self.b.expr(Expression::Splat { size: vector_size(tree.ty(args[0]).width()), value: k })
                } else {
                    k
                };
                self.b.expr(Expression::Binary { op: BinaryOperator::Multiply, left: v[0], right: k })
            }
            Plan::Identity => vals(self)?[0],
            Plan::Helper { name, .. } => {
                let f = self.function(i, name)?;
                let v = vals(self)?;
                self.b.call(f, v)
            }
            Plan::Spline { name, elem, .. } => {
                let f = self.function(i, name)?;
                let v = vals(self)?;
                let (base, stride) = if *elem == Type::Float { (Type::Float, 4) } else { (Type::Vec3, 16) };
                let base = shade_ty(self.module, base);
                let n = NonZeroU32::new((v.len() - 1) as u32).ok_or_else(|| self.err(i, "spline without knots"))?;
                let array = ty(self.module, TypeInner::Array { base, size: ArraySize::Constant(n), stride });
                let knots = self.b.expr(Expression::Compose { ty: array, components: v[1..].to_vec() });
                self.b.call(f, vec![v[0], knots])
            }
            Plan::Sample { name, linear, .. } => {
                let f = self.function(i, name)?;
                let slot = match tree.constant(args[0]) {
                    Some(Constant::Texture(t)) => t.index(),
                    _ => return Err(self.err(i, "texture operand is not a constant")),
                };
                // A constant mode, or a `wrap` parameter's uniform (u32).
                let wrap = match (tree.constant(args[2]), tree.node(args[2])) {
                    (Some(Constant::Wrap(w)), _) => Some(*w),
                    (_, Node::Param(_)) => None,
                    _ => return Err(self.err(i, "wrap operand is neither a constant nor a parameter")),
                };
                let (color, data) = self.vars.textures.get(slot).copied().unwrap_or((None, None));
                let var =
                    if *linear { data } else { color }.ok_or_else(|| self.err(i, "texture slot has no variable"))?;
                let tex = self.b.expr(Expression::GlobalVariable(var));
                let st = self.value(i, args[1])?;
                let filter = self.value(i, args[3])?;
                let w = match wrap {
                    Some(w) => self.literal(Literal::U32(wrap_code(w))),
                    None => self.value(i, args[2])?,
                };
                self.b.call(f, vec![tex, st, filter, w])
            }
            Plan::Project { name, .. } => {
                let f = self.function(i, name)?;
                let pname = match tree.constant(args[1]) {
                    Some(Constant::Projector(p)) => tree.projectors.get(p.index()).cloned(),
                    _ => None,
                }
                .ok_or_else(|| self.err(i, "projector operand is not a projector"))?;
                let k = *self.shared.projector_index.get(&pname).ok_or_else(|| self.err(i, "unknown projector"))?;
                let m = match self.matrices.get(&k) {
                    Some(m) => *m,
                    None => {
                        let var = self.shared.projectors.ok_or_else(|| self.err(i, "no projector array"))?;
                        let base = self.b.expr(Expression::GlobalVariable(var));
                        let ptr = self.b.expr(Expression::AccessIndex { base, index: k });
                        let m = self.b.expr(Expression::Load { pointer: ptr });
                        self.b.name(m, written_name(&format!("projector_{pname}")));
                        self.matrices.insert(k, m);
                        m
                    }
                };
                let p = self.value(i, args[0])?;
                self.b.call(f, vec![m, p])
            }
            Plan::Phong { name, .. } => {
                let f = self.function(i, name)?;
                let mut v = vals(self)?;
                v.push(self.global(Global::P));
                v.push(self.global(Global::I));
                v.push(self.visible());
                self.b.call(f, v)
            }
        })
    }

    pub(super) fn run(mut self) -> Result<Function, Error> {
        let tree = self.tree;
        for i in 0..tree.len() {
            if !self.needs.live[i] {
                continue;
            }
            let h = self.lower_node(i)?;
            self.values[i] = h;
            let node = &tree.nodes[i];
            let leaf = matches!(node, Node::Const(_) | Node::Global(_) | Node::Param(_));
            let is_call = matches!(node, Node::Call(..) | Node::Filtered(..))
                || matches!(self.needs.plans[i], Some(Plan::Helper { .. }));
            let Some(h) = h else { continue };
            if leaf || is_call || self.b.f.expressions[h].needs_pre_emit() {
                // Calls are bound by `let` anyway; leaves are named or trivial.
                if is_call && self.needs.uses[i] > 1 {
                    self.b.name(h, format!("n{i}"));
                }
                continue;
            }
            let d = 1 + node.operands().iter().map(|o| self.depth[o.index()]).max().unwrap_or(0);
            if self.needs.uses[i] > 1 || d >= MAX_INLINE_DEPTH {
                if !self.b.f.named_expressions.contains_key(&h) {
                    self.b.name(h, format!("n{i}"));
                }
                self.depth[i] = 0;
            } else {
                self.depth[i] = d;
            }
        }
        let root = self.value(tree.root.index(), tree.root)?;
        let one = self.literal(Literal::F32(1.0));
        let vec4 = ty(self.module, TypeInner::Vector { size: VectorSize::Quad, scalar: naga::Scalar::F32 });
        let out = self.b.expr(Expression::Compose { ty: vec4, components: vec![root, one] });
        self.b.stmt(Statement::Return { value: Some(out) });
        Ok(self.b.finish())
    }
}
