//! Expressions: names, operators, `?:`, methods, swizzles, texture values
//! and argument values.

use super::*;
use shade_ir::Wrap;

impl<'m> Checker<'m> {
    // ----- expressions -----------------------------------------------------

    pub(crate) fn expr(&mut self, id: ExprId) -> V {
        stacker::maybe_grow(RED_ZONE, STACK_GROW, || self.expr_inner(id))
    }

    pub(super) fn expr_inner(&mut self, id: ExprId) -> V {
        let ast = self.ast();
        let expr = ast.expr(id);
        let span = expr.span;
        match &expr.kind {
            ExprKind::Error => None,
            ExprKind::Paren(inner) => self.expr(*inner),
            ExprKind::Int(text) => match text.parse::<i32>() {
                Ok(i) => Some(self.constant(Constant::Int(i), span)),
                Err(_) => {
                    let d =
                        Diagnostic::error(codes::INT_OUT_OF_RANGE, format!("integer literal `{text}` is out of range"))
                            .with_primary(span, "ints are 32-bit: at most 2147483647")
                            .with_help(format!("write a float instead: `{text}.0`"));
                    self.emit(d);
                    None
                }
            },
            ExprKind::Float(text) => {
                // In range when it rounds to a finite f32: `3.4028235e38`, the
                // largest f32 as printed, is a little above f32::MAX in f64.
                let value = text.parse::<f64>().ok().filter(|v| v.is_finite() && (*v as f32).is_finite());
                match value {
                    Some(v) => Some(self.constant(Constant::Float(v), span)),
                    None => {
                        let d = Diagnostic::error(
                            codes::FLOAT_OUT_OF_RANGE,
                            format!("float literal `{text}` is out of range"),
                        )
                        .with_primary(span, "larger than the largest f32 (3.4028235e38)")
                        .with_note("shaders compute in f32 on the GPU; this would be infinite there");
                        self.emit(d);
                        None
                    }
                }
            }
            ExprKind::Bool(b) => Some(self.bool_const(*b, span)),
            ExprKind::Str(s) => {
                let id = self.projector(s);
                Some(self.constant(Constant::Projector(id), span))
            }
            ExprKind::Name(name) => self.name(name),
            ExprKind::Unary(op, a) => self.unary(*op, *a, span),
            ExprKind::Binary(op, a, b) => {
                let (sa, sb) = (ast.expr(*a).span, ast.expr(*b).span);
                let va = self.expr(*a);
                let vb = self.expr(*b);
                let (va, vb) = (va?, vb?);
                self.binary_values(binop(*op), va, vb, span, sa, sb)
            }
            ExprKind::Ternary { cond, then_expr, else_expr } => self.ternary(*cond, *then_expr, *else_expr, span),
            ExprKind::Call { callee, args } => self.call(callee, args, span),
            ExprKind::Method { receiver, method, args } => self.method(*receiver, method, args, span),
            ExprKind::Field { base, field } => {
                let v = self.expr(*base)?;
                let ty = self.b.ty(v);
                if ty == Type::Material && field.name == "normal" {
                    let d = Diagnostic::error(codes::UNKNOWN_METHOD, "`normal` is a method of materials")
                        .with_primary(field.span, "call it with the new normal")
                        .with_help("write `m.normal(n)`");
                    self.emit(d);
                    return None;
                }
                let swz = self.parse_swizzle(ty, field)?;
                let out = swizzle_type(ty, swz.len as usize);
                Some(self.add(Node::Swizzle(v, swz), out, span))
            }
        }
    }

    pub(super) fn projector(&mut self, name: &str) -> shade_ir::ProjectorId {
        let pos = match self.b.projectors.iter().position(|p| p == name) {
            Some(p) => p,
            None => {
                self.b.projectors.push(name.to_string());
                self.b.projectors.len() - 1
            }
        };
        shade_ir::ProjectorId(pos as u32)
    }

    pub(super) fn read_var(&mut self, idx: usize, name: &ast::Ident) -> V {
        let (value, poisoned) = {
            let frame = self.frame();
            let var = &mut frame.vars[idx];
            var.used = true;
            (var.value, var.poisoned)
        };
        if value.is_none() && !poisoned {
            let decl = self.frames.last().map(|f| f.vars[idx].span);
            let mut d =
                Diagnostic::error(codes::USE_BEFORE_ASSIGN, format!("`{}` is used before it is assigned", name.name))
                    .with_primary(name.span, "may be unassigned here")
                    .with_help("give it a value where it is declared, or on every path before this use");
            if let Some(decl) = decl {
                d = d.with_secondary(decl, "declared here without a value");
            }
            self.emit(d);
            if let Some(frame) = self.frames.last_mut() {
                frame.vars[idx].poisoned = true;
            }
        }
        value
    }

    pub(super) fn name(&mut self, name: &ast::Ident) -> V {
        if let Some(idx) = self.lookup_var(&name.name) {
            return self.read_var(idx, name);
        }
        if let Some(g) = Global::from_name(&name.name) {
            return Some(self.add(Node::Global(g), g.ty(), name.span));
        }
        if name.name == "PI" {
            return Some(self.constant(Constant::Float(std::f64::consts::PI), name.span));
        }
        if let Some(w) = Wrap::from_name(&name.name) {
            return Some(self.constant(Constant::Wrap(w), name.span));
        }
        self.unknown_name(name);
        None
    }

    pub(super) fn unknown_name(&mut self, name: &ast::Ident) {
        if !self.reporting() || self.frames.last().is_some_and(|f| f.lost) {
            return;
        }
        let mut candidates: Vec<String> = Vec::new();
        if let Some(f) = self.frames.last() {
            candidates.extend(f.scopes.names().map(str::to_string));
            candidates.sort_unstable();
        }
        candidates.extend(Global::ALL.iter().map(|g| g.name().to_string()));
        candidates.push("PI".into());
        let mut d = Diagnostic::error(codes::UNKNOWN_NAME, format!("cannot find `{}` in this scope", name.name))
            .with_primary(name.span, "not found");
        if let Some(best) = did_you_mean(&name.name, candidates.iter().map(String::as_str)) {
            d = d.with_help(format!("did you mean `{best}`?"));
        } else if self.visible(&name.name).is_some() || !builtins::overloads(&name.name).is_empty() {
            d = d.with_help(format!("`{}` is a function: call it with `{}(...)`", name.name, name.name));
        }
        self.emit(d);
    }

    pub(super) fn unary(&mut self, op: ast::UnOp, a: ExprId, span: Span) -> V {
        let v = self.expr(a)?;
        let ty = self.b.ty(v);
        match op {
            ast::UnOp::Plus if ty.is_float_like() || ty == Type::Int => Some(v),
            ast::UnOp::Neg if ty.is_float_like() || ty == Type::Int => {
                Some(self.add(Node::Unary(UnaryOp::Neg, v), ty, span))
            }
            ast::UnOp::Not if ty == Type::Bool => Some(self.add(Node::Unary(UnaryOp::Not, v), Type::Bool, span)),
            _ => {
                let sym = match op {
                    ast::UnOp::Neg => "-",
                    ast::UnOp::Plus => "+",
                    ast::UnOp::Not => "!",
                };
                let mut d = Diagnostic::error(codes::BAD_OPERANDS, format!("cannot apply unary `{sym}` to `{ty}`"))
                    .with_primary(span, format!("`{ty}` here"));
                if op == ast::UnOp::Not && ty.is_scalar() {
                    d = d.with_help("compare instead: `x == 0.0`");
                }
                self.emit(d);
                None
            }
        }
    }

    /// Type rules of binary operators, on checked operands.
    pub(super) fn binary_values(&mut self, op: BinaryOp, a: NodeId, b: NodeId, span: Span, sa: Span, sb: Span) -> V {
        let (ta, tb) = (self.b.ty(a), self.b.ty(b));
        let bad = |this: &mut Self, help: Option<String>| {
            let sym = ast_symbol(op);
            let mut d = Diagnostic::error(codes::BAD_OPERANDS, format!("cannot apply `{sym}` to `{ta}` and `{tb}`"))
                .with_primary(sa, format!("`{ta}`"))
                .with_secondary(sb, format!("`{tb}`"));
            if let Some(h) = help {
                d = d.with_help(h);
            }
            let _ = span;
            this.emit(d);
            None
        };
        if op.is_logical() {
            if ta == Type::Bool && tb == Type::Bool {
                return Some(self.add(Node::Binary(op, a, b), Type::Bool, span));
            }
            return bad(self, Some("both sides of `&&` and `||` must be `bool`; compare first: `x > 0.0`".into()));
        }
        if op.is_comparison() {
            let eq = matches!(op, BinaryOp::Eq | BinaryOp::Ne);
            if eq && ta == Type::Bool && tb == Type::Bool {
                return Some(self.add(Node::Binary(op, a, b), Type::Bool, span));
            }
            if ta.is_scalar() && tb.is_scalar() {
                let t = if ta == Type::Int && tb == Type::Int { Type::Int } else { Type::Float };
                let a = self.convert(a, t, sa);
                let b = self.convert(b, t, sb);
                return Some(self.add(Node::Binary(op, a, b), Type::Bool, span));
            }
            if ta.is_vector() || tb.is_vector() {
                return bad(self, Some("comparisons take scalars: compare components (`a.x < b.x`) or lengths".into()));
            }
            return bad(self, None);
        }
        // Arithmetic.
        let numeric = |t: Type| t.is_float_like() || t == Type::Int;
        let weight = |t: Type| t.is_scalar() || t == Type::Color;
        match (op, ta, tb) {
            // Material algebra: the sum and the scaling of radiance.
            (BinaryOp::Add, Type::Material, Type::Material) => {
                return Some(self.add(Node::Call(Op::AddMaterial, vec![a, b]), Type::Material, span));
            }
            (BinaryOp::Mul, Type::Material, k) if weight(k) => {
                let k = self.convert(b, Type::Color, sb);
                return Some(self.add(Node::Call(Op::ScaleMaterial, vec![a, k]), Type::Material, span));
            }
            (BinaryOp::Mul, k, Type::Material) if weight(k) => {
                let k = self.convert(a, Type::Color, sa);
                return Some(self.add(Node::Call(Op::ScaleMaterial, vec![b, k]), Type::Material, span));
            }
            _ => {}
        }
        if !numeric(ta) || !numeric(tb) {
            let help = if ta == Type::Material || tb == Type::Material {
                Some(match op {
                    BinaryOp::Add | BinaryOp::Mul => "materials add to materials (`a + b`) and scale by a `float` or a `color` (`0.5 * m`); otherwise combine them with `mix(a, b, t)` or `layer(base, top, mask)`".to_string(),
                    BinaryOp::Div => "scale by the reciprocal instead: `m * (1.0 / k)`".to_string(),
                    _ => "materials can be added (`a + b`) and scaled (`k * m`); combine them with `mix(a, b, t)` or `layer(base, top, mask)`".to_string(),
                })
            } else if ta == Type::Bool || tb == Type::Bool {
                Some("convert with `float(b)`".into())
            } else {
                None
            };
            return bad(self, help);
        }
        let ty = if ta == tb {
            ta
        } else if ta.is_scalar() && tb.is_scalar() {
            Type::Float
        } else if ta.is_scalar() {
            tb
        } else if tb.is_scalar() {
            ta
        } else {
            let help = conversion_help(tb, ta).map(|h| format!("{h} on the right-hand side"));
            return bad(self, help);
        };
        if op == BinaryOp::Div && ta == Type::Int && tb == Type::Int {
            if let (Some(Constant::Int(x)), Some(Constant::Int(y))) = (self.b.constant(a), self.b.constant(b)) {
                if y != 0 && x % y != 0 {
                    let d = Diagnostic::warning(
                        codes::INTEGER_DIVISION,
                        format!("`{x} / {y}` divides integers: it is {}", x.wrapping_div(y)),
                    )
                    .with_primary(span, "an `int` division truncates toward zero")
                    .with_help(format!("for a fraction, write floats: `{x}.0 / {y}.0`"));
                    self.emit(d);
                }
            }
        }
        let a = self.convert(a, ty, sa);
        let b = self.convert(b, ty, sb);
        Some(self.add(Node::Binary(op, a, b), ty, span))
    }

    pub(super) fn ternary(&mut self, cond: ExprId, a: ExprId, b: ExprId, span: Span) -> V {
        let ast = self.ast();
        let cspan = ast.expr(cond).span;
        let (sa, sb) = (ast.expr(a).span, ast.expr(b).span);
        let c = self.expr(cond).and_then(|c| self.condition(c, cspan));
        let va = self.expr(a);
        let vb = self.expr(b);
        let (c, va, vb) = (c?, va?, vb?);
        let (ta, tb) = (self.b.ty(va), self.b.ty(vb));
        let ty = if ta == tb {
            ta
        } else if conversion_cost(ta, tb).is_some() {
            tb
        } else if conversion_cost(tb, ta).is_some() {
            ta
        } else {
            let mut d = Diagnostic::error(
                codes::INCOMPATIBLE_BRANCHES,
                format!("`?:` branches have different types: `{ta}` and `{tb}`"),
            )
            .with_primary(sa, format!("`{ta}`"))
            .with_secondary(sb, format!("`{tb}`"));
            if let Some(h) = conversion_help(tb, ta) {
                d = d.with_help(format!("{h} on the right"));
            }
            self.emit(d);
            return None;
        };
        if ty.is_static() {
            if let Some(Constant::Bool(k)) = self.b.constant(c) {
                return Some(if k { va } else { vb });
            }
            let d = Diagnostic::error(codes::NOT_STATIC, format!("a `{ty}` cannot be chosen while shading"))
                .with_primary(cspan, "this condition is only known at run time")
                .with_help("choose between the sampled colours instead: `c ? sample(a, st) : sample(b, st)`");
            self.emit(d);
            return None;
        }
        let va = self.convert(va, ty, sa);
        let vb = self.convert(vb, ty, sb);
        Some(self.select(c, va, vb, span))
    }

    pub(super) fn method(&mut self, receiver: ExprId, method: &ast::Ident, args: &[ast::Arg], span: Span) -> V {
        let m = self.expr(receiver);
        let vals = self.eval_args(args);
        let m = m?;
        let ty = self.b.ty(m);
        if ty != Type::Material || method.name != "normal" {
            let mut d = Diagnostic::error(codes::UNKNOWN_METHOD, format!("no method `{}` on `{ty}`", method.name))
                .with_primary(method.span, "unknown method");
            if ty == Type::Material {
                d = d.with_help("materials have one method: `m.normal(n)`");
            } else if method.name == "normal" {
                d = d.with_note("`.normal(n)` replaces the shading normal of a material");
            } else if !builtins::overloads(&method.name).is_empty() {
                d = d.with_help(format!("call it as a function: `{}(x, ...)`", method.name));
            }
            self.emit(d);
            return None;
        }
        if vals.len() != 1 || vals[0].name.as_ref().is_some_and(|n| n.name != "n") {
            let d =
                Diagnostic::error(codes::WRONG_ARGUMENT_COUNT, "`normal` takes one argument, the new shading normal")
                    .with_primary(span, format!("given {} arguments", vals.len()))
                    .with_help("write `m.normal(n)` with a `vec3` normal");
            self.emit(d);
            return None;
        }
        let n = vals[0].value?;
        let n = self.coerce(n, Type::Vec3, vals[0].span, "as the shading normal")?;
        let mut memo = HashMap::new();
        Some(self.renormal(m, n, span, &mut memo))
    }

    /// Rebuilds material `m` with every Phong lobe's normal set to `n`.
    pub(super) fn renormal(&mut self, m: NodeId, n: NodeId, span: Span, memo: &mut HashMap<NodeId, NodeId>) -> NodeId {
        if let Some(done) = memo.get(&m) {
            return *done;
        }
        let out = stacker::maybe_grow(RED_ZONE, STACK_GROW, || match self.b.node(m).clone() {
            Node::Call(Op::Phong, ops) if ops.len() == 5 => {
                let mut ops = ops;
                ops[4] = n;
                self.add(Node::Call(Op::Phong, ops), Type::Material, span)
            }
            Node::Call(Op::MixMaterial, ops) if ops.len() == 3 => {
                let a = self.renormal(ops[0], n, span, memo);
                let b = self.renormal(ops[1], n, span, memo);
                self.add(Node::Call(Op::MixMaterial, vec![a, b, ops[2]]), Type::Material, span)
            }
            Node::Call(Op::AddMaterial, ops) if ops.len() == 2 => {
                let a = self.renormal(ops[0], n, span, memo);
                let b = self.renormal(ops[1], n, span, memo);
                self.add(Node::Call(Op::AddMaterial, vec![a, b]), Type::Material, span)
            }
            Node::Call(Op::ScaleMaterial, ops) if ops.len() == 2 => {
                let a = self.renormal(ops[0], n, span, memo);
                self.add(Node::Call(Op::ScaleMaterial, vec![a, ops[1]]), Type::Material, span)
            }
            Node::Select { cond, accept, reject } => {
                let a = self.renormal(accept, n, span, memo);
                let b = self.renormal(reject, n, span, memo);
                self.select(cond, a, b, span)
            }
            _ => m,
        });
        memo.insert(m, out);
        out
    }

    pub(super) fn eval_args(&mut self, args: &[ast::Arg]) -> Vec<ArgVal> {
        let ast = self.ast();
        args.iter()
            .map(|a| {
                let literal = match &ast.expr(a.value).kind {
                    ExprKind::Str(s) => Some(s.clone()),
                    _ => None,
                };
                let value = if literal.is_some() { None } else { self.expr(a.value) };
                ArgVal {
                    name: a.name.clone(),
                    ty: value.map(|v| self.b.ty(v)).or(literal.as_ref().map(|_| Type::Str)),
                    value,
                    span: ast.expr(a.value).span,
                    literal,
                }
            })
            .collect()
    }

    /// A texture-typed expression: a string literal names a file (relative
    /// to this module), anything else must check to a texture value.
    pub(super) fn texture_value(&mut self, e: ExprId) -> V {
        let ast = self.ast();
        let expr = ast.expr(e);
        if let ExprKind::Str(path) = &expr.kind {
            let module = self.frames.last().map(|f| f.module).unwrap_or(0);
            return Some(self.texture_slot(None, Some(path.clone()), module, expr.span));
        }
        self.expr(e)
    }

    pub(crate) fn texture_slot(
        &mut self,
        name: Option<&str>,
        path: Option<String>,
        module: usize,
        span: Span,
    ) -> NodeId {
        let base_dir = self.modules.get(module).map(|m| m.dir()).unwrap_or_default();
        let existing = path.as_ref().and_then(|p| {
            self.b.textures.iter().position(|t| t.default_path.as_deref() == Some(p.as_str()) && t.base_dir == base_dir)
        });
        let index = match existing {
            Some(i) => i,
            None => {
                let name = name.map(str::to_string).unwrap_or_else(|| {
                    let p = path.clone().unwrap_or_default();
                    std::path::Path::new(&p).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or(p)
                });
                self.b.textures.push(shade_ir::TextureInfo {
                    name,
                    default_path: path,
                    base_dir,
                    span,
                    docs: Vec::new(),
                    meta: Default::default(),
                });
                self.b.textures.len() - 1
            }
        };
        self.constant(Constant::Texture(shade_ir::TextureId(index as u32)), span)
    }

    pub(super) fn arg_value(&mut self, arg: &ArgVal, to: Type, module: usize, what: &str) -> V {
        if let Some(lit) = &arg.literal {
            if to == Type::Texture {
                return Some(self.texture_slot(None, Some(lit.clone()), module, arg.span));
            }
            if to == Type::Str {
                let id = self.projector(lit);
                return Some(self.constant(Constant::Projector(id), arg.span));
            }
            let d = Diagnostic::error(
                codes::MISMATCHED_TYPES,
                format!("mismatched types: expected `{to}`, found a string"),
            )
            .with_primary(arg.span, format!("expected `{to}` {what}"));
            self.emit(d);
            return None;
        }
        let v = arg.value?;
        self.coerce(v, to, arg.span, what)
    }
}

/// Whether expression `e` is one the parser could not read (through at
/// most `depth` parentheses).
pub(super) fn broken(ast: &Ast, e: ExprId, depth: usize) -> bool {
    if depth == 0 {
        return false;
    }
    match &ast.expr(e).kind {
        ExprKind::Error => true,
        ExprKind::Paren(i) => broken(ast, *i, depth - 1),
        _ => false,
    }
}

pub(super) fn compound(op: AssignOp) -> BinaryOp {
    match op {
        AssignOp::Add => BinaryOp::Add,
        AssignOp::Sub => BinaryOp::Sub,
        AssignOp::Mul => BinaryOp::Mul,
        AssignOp::Div | AssignOp::Assign => BinaryOp::Div,
    }
}

pub(super) fn binop(op: ast::BinOp) -> BinaryOp {
    match op {
        ast::BinOp::Add => BinaryOp::Add,
        ast::BinOp::Sub => BinaryOp::Sub,
        ast::BinOp::Mul => BinaryOp::Mul,
        ast::BinOp::Div => BinaryOp::Div,
        ast::BinOp::Rem => BinaryOp::Rem,
        ast::BinOp::Lt => BinaryOp::Lt,
        ast::BinOp::Le => BinaryOp::Le,
        ast::BinOp::Gt => BinaryOp::Gt,
        ast::BinOp::Ge => BinaryOp::Ge,
        ast::BinOp::Eq => BinaryOp::Eq,
        ast::BinOp::Ne => BinaryOp::Ne,
        ast::BinOp::And => BinaryOp::And,
        ast::BinOp::Or => BinaryOp::Or,
    }
}

pub(super) fn ast_symbol(op: BinaryOp) -> &'static str {
    match op {
        BinaryOp::Add => "+",
        BinaryOp::Sub => "-",
        BinaryOp::Mul => "*",
        BinaryOp::Div => "/",
        BinaryOp::Rem => "%",
        BinaryOp::Lt => "<",
        BinaryOp::Le => "<=",
        BinaryOp::Gt => ">",
        BinaryOp::Ge => ">=",
        BinaryOp::Eq => "==",
        BinaryOp::Ne => "!=",
        BinaryOp::And => "&&",
        BinaryOp::Or => "||",
    }
}

/// The type of a swizzle of `len` components of a `base`.
pub(super) fn swizzle_type(base: Type, len: usize) -> Type {
    if base == Type::Color && len == 3 { Type::Color } else { Type::vec_of(len).unwrap_or(Type::Float) }
}

impl Checker<'_> {
    pub(super) fn parse_swizzle(&mut self, base: Type, field: &ast::Ident) -> Option<Swizzle> {
        let text = field.name.as_str();
        if !base.is_vector() {
            let d = Diagnostic::error(codes::INVALID_SWIZZLE, format!("`{base}` has no field `{text}`"))
                .with_primary(field.span, "unknown field")
                .with_note("components (`.x`, `.rgb`) exist on vectors and colours only");
            self.emit(d);
            return None;
        }
        let xyzw = "xyzw";
        let rgba = "rgba";
        let set = if text.chars().all(|c| xyzw.contains(c)) {
            xyzw
        } else if text.chars().all(|c| rgba.contains(c)) {
            rgba
        } else {
            ""
        };
        let width = base.width();
        let ok_len = (1..=4).contains(&text.len());
        let idx: Vec<u8> =
            if set.is_empty() { Vec::new() } else { text.chars().map(|c| set.find(c).unwrap_or(0) as u8).collect() };
        if set.is_empty() || !ok_len || idx.iter().any(|&i| i as usize >= width) {
            let letters: String = xyzw.chars().take(width).collect();
            let alt: String = rgba.chars().take(width).collect();
            let d = Diagnostic::error(codes::INVALID_SWIZZLE, format!("`{base}` has no component `{text}`"))
                .with_primary(field.span, "invalid swizzle")
                .with_help(format!("a `{base}` has components `{letters}` (or `{alt}`); use up to four, from one set"));
            self.emit(d);
            return None;
        }
        let mut arr = [0u8; 4];
        arr[..idx.len()].copy_from_slice(&idx);
        Some(Swizzle { len: idx.len() as u8, idx: arr })
    }
}
