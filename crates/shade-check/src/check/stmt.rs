//! Statements and flattening: bodies, blocks, declarations, assignments,
//! `if`/`else`, bounded `for` loops (unrolled), `break`/`continue` and
//! `return`, merged into selects under "done" conditions.

use super::*;

impl<'m> Checker<'m> {
    // ----- bodies ----------------------------------------------------------

    /// Checks `f`'s body with its parameters bound to `params` (one value per
    /// parameter) and returns the returned value.
    pub fn body(&mut self, item: ItemRef, params: Vec<(V, Type)>, report: bool) -> V {
        let f = self.function(item)?;
        let ret_ty = if self.infer_return == Some(item) {
            Type::Str
        } else {
            f.ret.map(|t| type_of(t.name)).unwrap_or(Type::Material)
        };
        let done = self.bool_const(false, f.span);
        let mut frame = Frame::new(item.0, done, ret_ty, report);
        for (k, p) in f.params.iter().enumerate() {
            if !report {
                break;
            }
            if let Some(first) = f.params[..k].iter().find(|q| q.name.name == p.name.name) {
                self.emit_always(
                    Diagnostic::error(
                        codes::DUPLICATE_VARIABLE,
                        format!("parameter `{}` is declared twice", p.name.name),
                    )
                    .with_primary(p.name.span, "declared again here")
                    .with_secondary(first.name.span, "first declared here")
                    .with_help("rename one of them"),
                );
            }
            if Global::from_name(&p.name.name).is_some() || p.name.name == "PI" {
                self.emit_always(
                    Diagnostic::error(
                        codes::REDECLARED_GLOBAL,
                        format!("`{}` is a global and cannot be a parameter", p.name.name),
                    )
                    .with_primary(p.name.span, "this name is taken by the shading point's globals")
                    .with_help("choose another name"),
                );
            }
        }
        for (p, (value, ty)) in f.params.iter().zip(params) {
            frame.scopes.declare(&p.name.name, frame.vars.len());
            frame.vars.push(Var {
                name: p.name.name.clone(),
                ty,
                span: p.name.span,
                value,
                used: false,
                is_param: true,
                poisoned: value.is_none(),
            });
        }
        self.frames.push(frame);
        let flow = self.block(&f.body);
        if flow == Flow::Continues
            && self.frames.last().is_some_and(|fr| fr.ret.is_some() || fr.vars.iter().all(|v| !v.poisoned))
        {
            let end = Span { start: f.body.span.end.saturating_sub(1), ..f.body.span };
            let any_return = self.frames.last().is_some_and(|fr| fr.ret.is_some());
            let msg = if any_return {
                format!("not every path through `{}` returns a value", f.name.name)
            } else {
                format!("`{}` never returns a value", f.name.name)
            };
            let what = if self.is_surface(item) { "a material" } else { ret_ty.name() };
            let d = Diagnostic::error(codes::MISSING_RETURN, msg)
                .with_primary(end, "control reaches the end of the body here")
                .with_secondary(f.name.span, format!("`{}` must return {what}", f.name.name))
                .with_help("add a `return` at the end of the body");
            self.emit(d);
        }
        let frame = self.frames.pop()?;
        if report {
            for var in frame.vars.iter().filter(|v| v.is_param && !v.used && !v.name.starts_with('_')) {
                self.emit_always(
                    Diagnostic::warning(codes::UNUSED_PARAMETER, format!("unused parameter `{}`", var.name))
                        .with_primary(var.span, "never read")
                        .with_help(format!("if this is intended, name it `_{}`", var.name)),
                );
            }
        }
        if flow == Flow::Continues { None } else { frame.ret }
    }

    pub(super) fn block(&mut self, block: &ast::Block) -> Flow {
        self.frame().scopes.push_block();
        let mut flow = Flow::Continues;
        let mut warned = false;
        for stmt in &block.stmts {
            if flow != Flow::Continues && !warned && !matches!(stmt.kind, StmtKind::Error) {
                warned = true;
                let note = if flow == Flow::Returns {
                    "every path before it has already returned"
                } else {
                    "a `break` or `continue` before it leaves this iteration"
                };
                let d = Diagnostic::warning(codes::UNREACHABLE, "unreachable statement")
                    .with_primary(stmt.span, "this is never run")
                    .with_note(note);
                self.emit(d);
            }
            let f = self.stmt(stmt);
            if flow == Flow::Continues {
                flow = f;
            }
        }
        self.pop_scope();
        flow
    }

    pub(super) fn pop_scope(&mut self) {
        let report = self.reporting();
        let frame = self.frame();
        let scope = frame.scopes.pop_block(&frame.vars);
        let mut unused = Vec::new();
        for idx in scope {
            let var = &frame.vars[idx];
            if !var.used && !var.is_param && !var.name.starts_with('_') {
                unused.push((var.name.clone(), var.span));
            }
        }
        if report {
            for (name, span) in unused {
                self.emit_always(
                    Diagnostic::warning(codes::UNUSED_VARIABLE, format!("unused variable `{name}`"))
                        .with_primary(span, "assigned but never read")
                        .with_help(format!("if this is intended, name it `_{name}`")),
                );
            }
        }
    }

    pub(super) fn lookup_var(&self, name: &str) -> Option<usize> {
        let frame = self.frames.last()?;
        frame.scopes.lookup(name)
    }

    pub(super) fn stmt(&mut self, stmt: &ast::Stmt) -> Flow {
        stacker::maybe_grow(RED_ZONE, STACK_GROW, || self.stmt_inner(stmt))
    }

    pub(super) fn stmt_inner(&mut self, stmt: &ast::Stmt) -> Flow {
        match &stmt.kind {
            StmtKind::Error => Flow::Continues,
            StmtKind::Block(b) => self.block(b),
            StmtKind::Expr(e) => {
                let _ = self.expr(*e);
                let d = Diagnostic::warning(codes::NO_EFFECT, "statement has no effect")
                    .with_primary(stmt.span, "this value is computed and dropped")
                    .with_help("assign it to a variable, or return it");
                self.emit(d);
                Flow::Continues
            }
            StmtKind::Decl { ty, name, init } => {
                self.decl(*ty, name, *init);
                Flow::Continues
            }
            StmtKind::Assign { target, op, value } => {
                self.assign(*target, *op, *value, stmt.span);
                Flow::Continues
            }
            StmtKind::Return(value) => {
                self.ret(*value, stmt.span);
                Flow::Returns
            }
            StmtKind::If { cond, then_branch, else_branch } => self.if_stmt(*cond, then_branch, else_branch.as_deref()),
            StmtKind::For { init, cond, step, body } => self.for_stmt(init, *cond, step, body, stmt.span),
            StmtKind::Break | StmtKind::Continue => self.jump(matches!(stmt.kind, StmtKind::Break), stmt.span),
        }
    }

    pub(super) fn decl(&mut self, ty: ast::TypeRef, name: &ast::Ident, init: Option<ExprId>) {
        let var_ty = type_of(ty.name);
        if Global::from_name(&name.name).is_some() || name.name == "PI" {
            let d = Diagnostic::error(
                codes::REDECLARED_GLOBAL,
                format!("`{}` is a global and cannot be declared", name.name),
            )
            .with_primary(name.span, "this name is taken by the shading point's globals")
            .with_help("choose another name");
            self.emit(d);
        }
        let scope_dup = {
            let frame = self.frames.last();
            frame.and_then(|f| f.scopes.in_innermost(&name.name).map(|i| f.vars[i].span))
        };
        if let Some(first) = scope_dup {
            let d = Diagnostic::error(
                codes::DUPLICATE_VARIABLE,
                format!("`{}` is declared twice in the same block", name.name),
            )
            .with_primary(name.span, "declared again here")
            .with_secondary(first, "first declared here")
            .with_help("assign to the existing variable instead, or choose another name");
            self.emit(d);
        }
        let mut poisoned = false;
        let value = match init {
            None => None,
            Some(e) => {
                let span = self.ast().expr(e).span;
                if matches!(self.ast().expr(e).kind, ast::ExprKind::Call { .. }) {
                    self.pending_instance = Some(name.name.clone());
                }
                let v = if var_ty == Type::Texture { self.texture_value(e) } else { self.expr(e) };
                self.pending_instance = None;
                let v = v.and_then(|v| {
                    self.coerce(v, var_ty, span, &format!("because `{}` is declared `{var_ty}`", name.name))
                });
                poisoned = v.is_none();
                v
            }
        };
        let frame = self.frame();
        let idx = frame.vars.len();
        frame.vars.push(Var {
            name: name.name.clone(),
            ty: var_ty,
            span: name.span,
            value,
            used: false,
            is_param: false,
            poisoned,
        });
        frame.scopes.declare(&name.name, idx);
    }

    pub(super) fn assign(&mut self, target: ExprId, op: AssignOp, value: ExprId, span: Span) {
        let ast = self.ast();
        if broken(ast, target, 32) {
            // The parser could not read the target (a missing `;` before
            // it, usually) and has said so: the statement is not what was
            // written, so neither it nor its value is checked.
            self.frame().lost = true;
            return;
        }
        let target_expr = ast.expr(target);
        let (name, field) = match &target_expr.kind {
            ExprKind::Name(n) => (n, None),
            ExprKind::Field { base, field } => match &ast.expr(*base).kind {
                ExprKind::Name(n) => (n, Some(field)),
                _ => return self.bad_target(target_expr.span),
            },
            ExprKind::Paren(inner) => return self.assign(*inner, op, value, span),
            _ => return self.bad_target(target_expr.span),
        };
        let Some(idx) = self.lookup_var(&name.name) else {
            let rhs = self.expr(value);
            let _ = rhs;
            if Global::from_name(&name.name).is_some() || name.name == "PI" {
                let d = Diagnostic::error(
                    codes::ASSIGN_TO_READ_ONLY,
                    format!("cannot assign to the global `{}`", name.name),
                )
                .with_primary(name.span, "globals are read-only")
                .with_help(format!("copy it first: `vec3 p = {};`", name.name));
                self.emit(d);
            } else {
                self.unknown_name(name);
            }
            return;
        };
        let var_ty = self.frames.last().map(|f| f.vars[idx].ty).unwrap_or(Type::Float);
        let rhs_span = self.ast().expr(value).span;
        let rhs = if var_ty == Type::Texture && field.is_none() && op == AssignOp::Assign {
            self.texture_value(value)
        } else {
            self.expr(value)
        };
        let current = self.frames.last().and_then(|f| f.vars[idx].value);
        let new_value = match field {
            None => {
                let combined = match op {
                    AssignOp::Assign => rhs,
                    _ => {
                        if let Some(frame) = self.frames.last_mut() {
                            frame.vars[idx].used = true;
                        }
                        let cur = self.read_var(idx, name);
                        let bop = compound(op);
                        match (cur, rhs) {
                            (Some(c), Some(r)) => self.binary_values(bop, c, r, span, name.span, rhs_span),
                            _ => None,
                        }
                    }
                };
                combined
                    .and_then(|v| self.coerce(v, var_ty, rhs_span, &format!("because `{}` is `{var_ty}`", name.name)))
            }
            Some(field) => {
                if let Some(frame) = self.frames.last_mut() {
                    frame.vars[idx].used = true;
                }
                let cur = self.read_var(idx, name);
                match (cur, rhs) {
                    (Some(cur), Some(rhs)) => self.assign_swizzle(cur, field, op, rhs, span, rhs_span),
                    _ => None,
                }
            }
        };
        let new_value = match (new_value, current) {
            (Some(new), Some(old)) => self.guarded(new, old, span),
            (new, _) => new,
        };
        let frame = self.frame();
        let var = &mut frame.vars[idx];
        if new_value.is_none() {
            var.poisoned = true;
        }
        var.value = new_value.or(if field.is_some() { current } else { None });
    }

    /// The value a variable has after an assignment of `new` over `old`:
    /// `new`, or `old` where a `break` or `continue` skips the assignment.
    pub(super) fn guarded(&mut self, new: NodeId, old: NodeId, span: Span) -> V {
        let skip = self.frames.last().map(|f| f.skip)?;
        match self.b.constant(skip) {
            Some(Constant::Bool(false)) => Some(new),
            Some(Constant::Bool(true)) => Some(old),
            _ if new == old => Some(new),
            _ if self.b.ty(new).is_static() => {
                let ty = self.b.ty(new);
                let d = Diagnostic::error(codes::NOT_STATIC, format!("a `{ty}` cannot be chosen while shading"))
                    .with_primary(span, "this assignment is skipped by a `break` or `continue` only known at run time")
                    .with_help("assign the variable outside the loop, and choose between sampled values instead");
                self.emit(d);
                None
            }
            _ => Some(self.select(skip, old, new, span)),
        }
    }

    pub(super) fn bool_or(&mut self, a: NodeId, b: NodeId, span: Span) -> NodeId {
        match (self.b.constant(a), self.b.constant(b)) {
            (Some(Constant::Bool(true)), _) | (_, Some(Constant::Bool(false))) => a,
            (Some(Constant::Bool(false)), _) | (_, Some(Constant::Bool(true))) => b,
            _ if a == b => a,
            _ => self.add(Node::Binary(BinaryOp::Or, a, b), Type::Bool, span),
        }
    }

    pub(super) fn bool_not(&mut self, a: NodeId, span: Span) -> NodeId {
        match self.b.constant(a) {
            Some(Constant::Bool(k)) => self.bool_const(!k, span),
            _ => self.add(Node::Unary(UnaryOp::Not, a), Type::Bool, span),
        }
    }

    pub(super) fn is_false(&self, n: NodeId) -> bool {
        matches!(self.b.constant(n), Some(Constant::Bool(false)))
    }

    pub(super) fn is_true(&self, n: NodeId) -> bool {
        matches!(self.b.constant(n), Some(Constant::Bool(true)))
    }

    /// `break;` or `continue;`: the rest of the iteration is skipped (and,
    /// for `break`, the rest of the loop).
    pub(super) fn jump(&mut self, is_break: bool, span: Span) -> Flow {
        let word = if is_break { "break" } else { "continue" };
        if self.frames.last().is_none_or(|f| f.loops == 0) {
            let d = Diagnostic::error(codes::JUMP_OUTSIDE_LOOP, format!("`{word}` outside a loop"))
                .with_primary(span, format!("`{word}` only works inside a `for` loop"))
                .with_help("to leave a function early, use `return`");
            self.emit(d);
            return Flow::Continues;
        }
        let t = self.bool_const(true, span);
        let frame = self.frame();
        let (skip, broken) = (frame.skip, frame.broken);
        if is_break {
            // Left where this statement runs: `broken || !skip`.
            let runs = self.bool_not(skip, span);
            let b = self.bool_or(broken, runs, span);
            self.frame().broken = b;
        }
        self.frame().skip = t;
        Flow::Jumps
    }

    /// `for (int i = a; cond; step) body`, unrolled: the condition must be
    /// known when checking (or the loop is left by a `break` in time), and
    /// each iteration's assignments are guarded by `break` and `continue`.
    pub(super) fn for_stmt(
        &mut self,
        init: &ast::Stmt,
        cond: ExprId,
        step: &ast::Stmt,
        body: &ast::Stmt,
        span: Span,
    ) -> Flow {
        let StmtKind::Decl { ty, name, init: Some(first) } = &init.kind else {
            return Flow::Continues;
        };
        let cond_span = self.ast().expr(cond).span;
        let head = Span { end: cond_span.end.max(span.start), ..span };
        if type_of(ty.name) != Type::Int {
            let d = Diagnostic::error(
                codes::LOOP_COUNTER_NOT_INT,
                format!("the counter of a `for` loop must be an `int`, not a `{}`", ty.name.as_str()),
            )
            .with_primary(ty.span, "the counter's type")
            .with_note("loops are unrolled when checking, counting in integers")
            .with_help(format!(
                "count with an `int` and compute the `{}` in the body: `for (int i = 0; i < n; i += 1) {{ {} {} = float(i) ...; }}`",
                ty.name.as_str(),
                ty.name.as_str(),
                name.name
            ));
            self.emit(d);
            return Flow::Continues;
        }
        self.frame().scopes.push_block();
        self.decl(*ty, name, Some(*first));
        let (skip0, broken0) = {
            let f = self.frame();
            f.loops += 1;
            (f.skip, f.broken)
        };
        // A loop where statements do not run never runs.
        self.frame().broken = skip0;
        let mut flow = Flow::Continues;
        let mut trips = 0usize;
        let mut guarded = false;
        loop {
            let broken = self.frame().broken;
            self.frame().skip = broken;
            if self.is_true(broken) {
                break;
            }
            let errors_before = self.diagnostics.len();
            let c = self.expr(cond).and_then(|c| self.condition(c, cond_span));
            let Some(c) = c else { break };
            if self.is_false(c) {
                break;
            }
            let deferred = !self.is_true(c) && self.loops_deferred();
            if !self.is_true(c) {
                // Only known while shading: iterate under the condition, as
                // long as the limit allows (a `break` may end it in time).
                guarded = true;
                let not_c = self.bool_not(c, cond_span);
                let b = self.bool_or(broken, not_c, cond_span);
                let f = self.frame();
                f.broken = b;
                f.skip = b;
            }
            trips += 1;
            self.unrolled += 1;
            if trips > MAX_LOOP_ITERATIONS || self.unrolled > MAX_UNROLLED_ITERATIONS {
                self.loop_limit(guarded, trips, head, cond_span);
                break;
            }
            let first_unguarded = trips == 1 && !guarded && self.is_false(skip0);
            self.frame().scopes.push_block();
            let body_flow = self.stmt(body);
            self.pop_scope();
            if first_unguarded && body_flow == Flow::Returns {
                flow = Flow::Returns;
            }
            if deferred
                || (self.diagnostics.len() > errors_before
                    && self.diagnostics[errors_before..].iter().any(|d| d.is_error()))
            {
                break;
            }
            // `continue` ends here; the step runs in every lane (the
            // counter lives in the loop, its value past a `break` is unused).
            let no = self.bool_const(false, cond_span);
            self.frame().skip = no;
            self.stmt(step);
            if self.frames.last().is_some_and(|f| self.is_true(f.done)) {
                break;
            }
            if self.b.nodes.len() > MAX_TREE_NODES {
                self.loop_limit(guarded, trips, head, cond_span);
                break;
            }
        }
        let f = self.frame();
        f.skip = skip0;
        f.broken = broken0;
        f.loops -= 1;
        self.pop_scope();
        flow
    }

    /// Whether a loop bound that is not constant is left to the calls: in
    /// a plain function checked on its own, the parameters are not known
    /// yet (each call checks the loop again with its arguments). The body
    /// is then checked once, for its own diagnostics.
    pub(super) fn loops_deferred(&self) -> bool {
        self.reporting()
            && self.frames.len() == 1
            && self.root_item.is_some_and(|r| !self.is_surface(r) && self.infer_return != Some(r))
    }

    pub(super) fn loop_limit(&mut self, guarded: bool, trips: usize, head: Span, cond_span: Span) {
        let d = if guarded {
            Diagnostic::error(codes::LOOP_BOUND_UNKNOWN, "the bound of this loop is not known when checking")
                .with_primary(cond_span, "this condition depends on values known only while shading")
                .with_note(format!(
                    "loops are unrolled when checking, at most {MAX_LOOP_ITERATIONS} iterations; the bound must be a constant, or a parameter of a function called with a constant"
                ))
                .with_help("give it a constant maximum and leave early: `for (int i = 0; i < 16; i += 1) { if (i >= n) break; ... }`")
        } else if trips > MAX_LOOP_ITERATIONS {
            Diagnostic::error(
                codes::TOO_MANY_ITERATIONS,
                format!("this loop runs more than {MAX_LOOP_ITERATIONS} times"),
            )
            .with_primary(head, format!("unrolled when checking: at most {MAX_LOOP_ITERATIONS} iterations"))
            .with_help("lower the bound, or split the work into a built-in such as `fbm`")
        } else {
            Diagnostic::error(codes::TOO_MANY_ITERATIONS, "these loops unroll into too large a shade tree")
                .with_primary(
                    head,
                    format!("more than {MAX_UNROLLED_ITERATIONS} iterations or {MAX_TREE_NODES} nodes in all"),
                )
                .with_help("lower the bounds of the loops")
        };
        self.emit_bound(d);
    }

    pub(super) fn bad_target(&mut self, span: Span) {
        let d = Diagnostic::error(codes::INVALID_ASSIGN_TARGET, "cannot assign to this expression")
            .with_primary(span, "not a variable")
            .with_help("assign to a variable (`x = ...`) or to components of one (`c.rg = ...`)");
        self.emit(d);
    }

    pub(super) fn assign_swizzle(
        &mut self,
        cur: NodeId,
        field: &ast::Ident,
        op: AssignOp,
        rhs: NodeId,
        span: Span,
        rhs_span: Span,
    ) -> V {
        let base_ty = self.b.ty(cur);
        let swz = self.parse_swizzle(base_ty, field)?;
        let idx = swz.indices().to_vec();
        let mut seen = [false; 4];
        for &i in &idx {
            if seen[i as usize] {
                let d = Diagnostic::error(codes::INVALID_SWIZZLE, format!("`.{}` names a component twice", field.name))
                    .with_primary(field.span, "cannot assign to a repeated component");
                self.emit(d);
                return None;
            }
            seen[i as usize] = true;
        }
        let part_ty = swizzle_type(base_ty, swz.len as usize);
        let old_part = self.add(Node::Swizzle(cur, swz), part_ty, span);
        let new_part = match op {
            AssignOp::Assign => rhs,
            _ => self.binary_values(compound(op), old_part, rhs, span, field.span, rhs_span)?,
        };
        let new_part = self.coerce(new_part, part_ty, rhs_span, &format!("for `.{}`", field.name))?;
        let mut comps = Vec::new();
        for k in 0..base_ty.width() {
            let src = match idx.iter().position(|&i| i as usize == k) {
                Some(_) if part_ty == Type::Float => new_part,
                Some(j) => {
                    self.add(Node::Swizzle(new_part, Swizzle { len: 1, idx: [j as u8, 0, 0, 0] }), Type::Float, span)
                }
                None => self.add(Node::Swizzle(cur, Swizzle { len: 1, idx: [k as u8, 0, 0, 0] }), Type::Float, span),
            };
            comps.push(src);
        }
        Some(self.add(Node::Compose(comps), base_ty, span))
    }

    pub(super) fn ret(&mut self, value: Option<ExprId>, span: Span) {
        let ret_ty = self.frames.last().map(|f| f.ret_ty).unwrap_or(Type::Material);
        let v = match value {
            None => {
                let d = Diagnostic::error(codes::RETURN_WITHOUT_VALUE, "`return` needs a value here")
                    .with_primary(span, format!("expected a `{ret_ty}`"));
                self.emit(d);
                None
            }
            Some(e) => {
                let espan = self.ast().expr(e).span;
                let v = self.expr(e);
                if ret_ty == Type::Str {
                    // Inferred: the first return fixes the type.
                    if let (Some(v), Some(frame)) = (v, self.frames.last_mut()) {
                        let ty = self.b.ty(v);
                        if !ty.is_static() {
                            frame.ret_ty = ty;
                        }
                    }
                    v
                } else {
                    v.and_then(|v| self.coerce(v, ret_ty, espan, "as the return value"))
                }
            }
        };
        let t = self.bool_const(true, span);
        let (done, old, skip) = {
            let f = self.frame();
            (f.done, f.ret, f.skip)
        };
        // Where a `break` or `continue` skips this `return`, the earlier
        // value (if any) stands and the body has not returned yet.
        let kept = self.bool_or(done, skip, span);
        let new_ret = match (old, v) {
            (Some(old), Some(v)) => Some(self.select(kept, old, v, span)),
            (None, v) => v,
            (old, None) => old,
        };
        let new_done = if self.is_false(skip) { t } else { self.select(skip, done, t, span) };
        let frame = self.frame();
        frame.ret = new_ret;
        frame.done = new_done;
        if v.is_none() {
            // Keep checking, but never report "missing return" for a body
            // whose return value already failed.
            if let Some(var) = frame.vars.first_mut() {
                var.poisoned = true;
            } else {
                frame.vars.push(Var {
                    name: "_".into(),
                    ty: Type::Float,
                    span,
                    value: None,
                    used: true,
                    is_param: false,
                    poisoned: true,
                });
            }
        }
    }

    pub(super) fn if_stmt(&mut self, cond: ExprId, then_branch: &ast::Stmt, else_branch: Option<&ast::Stmt>) -> Flow {
        let cond_span = self.ast().expr(cond).span;
        let c = self.expr(cond).and_then(|c| self.condition(c, cond_span));
        let before: Vec<V> = self.frames.last().map(|f| f.vars.iter().map(|v| v.value).collect()).unwrap_or_default();
        let (done0, ret0) = self.frames.last().map(|f| (f.done, f.ret)).unwrap_or((NodeId(0), None));
        let (skip0, broken0) = self.frames.last().map(|f| (f.skip, f.broken)).unwrap_or((NodeId(0), NodeId(0)));
        let then_flow = self.stmt(then_branch);
        let (then_vals, then_done, then_ret) = self.snapshot(before.len());
        let (then_skip, then_broken) = self.frames.last().map(|f| (f.skip, f.broken)).unwrap_or((skip0, broken0));
        self.restore(&before, done0, ret0);
        if let Some(f) = self.frames.last_mut() {
            f.skip = skip0;
            f.broken = broken0;
        }
        let else_flow = match else_branch {
            Some(s) => self.stmt(s),
            None => Flow::Continues,
        };
        let (else_vals, else_done, else_ret) = self.snapshot(before.len());
        let (else_skip, else_broken) = self.frames.last().map(|f| (f.skip, f.broken)).unwrap_or((skip0, broken0));
        let span = cond_span;
        // Merge the two branches. After a failed condition, a variable the
        // branches disagree on is poisoned (no follow-up errors).
        let mut poison = Vec::new();
        let merged: Vec<V> = then_vals
            .iter()
            .zip(&else_vals)
            .enumerate()
            .map(|(i, (a, b))| match (c, a, b) {
                (_, Some(a), Some(b)) if a == b => Some(*a),
                (Some(c), Some(a), Some(b)) if self.b.ty(*a).is_static() => {
                    if let Some(Constant::Bool(k)) = self.b.constant(c) {
                        return Some(if k { *a } else { *b });
                    }
                    let ty = self.b.ty(*a);
                    let d = Diagnostic::error(codes::NOT_STATIC, format!("a `{ty}` cannot be chosen while shading"))
                        .with_primary(span, "this condition is only known at run time")
                        .with_help("assign the variable once, and choose between sampled values instead");
                    self.emit(d);
                    poison.push(i);
                    None
                }
                (Some(c), Some(a), Some(b)) => Some(self.select(c, *a, *b, span)),
                (None, a, b) => {
                    if a != b {
                        poison.push(i);
                    }
                    None
                }
                _ => None,
            })
            .collect();
        if let Some(frame) = self.frames.last_mut() {
            for i in poison {
                frame.vars[i].poisoned = true;
            }
        }
        let done = match c {
            Some(c) => self.select(c, then_done, else_done, span),
            None => then_done,
        };
        let (skip, broken) = match c {
            Some(c) => (self.select(c, then_skip, else_skip, span), self.select(c, then_broken, else_broken, span)),
            None => (skip0, broken0),
        };
        let ret = match (c, then_ret, else_ret) {
            (Some(c), Some(a), Some(b)) => Some(self.select(c, a, b, span)),
            (_, a, b) => a.or(b),
        };
        let frame = self.frame();
        for (var, value) in frame.vars.iter_mut().zip(merged) {
            var.value = value;
        }
        frame.done = done;
        frame.ret = ret;
        frame.skip = skip;
        frame.broken = broken;
        match (then_flow, else_flow) {
            (Flow::Returns, Flow::Returns) => Flow::Returns,
            (Flow::Continues, _) | (_, Flow::Continues) => Flow::Continues,
            _ => Flow::Jumps,
        }
    }

    pub(super) fn snapshot(&self, n: usize) -> (Vec<V>, NodeId, V) {
        let f = self.frames.last().expect("frame");
        (f.vars[..n].iter().map(|v| v.value).collect(), f.done, f.ret)
    }

    pub(super) fn restore(&mut self, values: &[V], done: NodeId, ret: V) {
        let f = self.frame();
        for (var, v) in f.vars.iter_mut().zip(values) {
            var.value = *v;
        }
        f.done = done;
        f.ret = ret;
    }

    pub(super) fn condition(&mut self, c: NodeId, span: Span) -> V {
        let ty = self.b.ty(c);
        if ty == Type::Bool {
            return Some(c);
        }
        let mut d = Diagnostic::error(codes::CONDITION_NOT_BOOL, format!("condition must be a `bool`, found `{ty}`"))
            .with_primary(span, "expected `bool`");
        if ty.is_scalar() {
            d = d.with_help("compare explicitly: `x != 0.0`");
        }
        self.emit(d);
        None
    }
}
