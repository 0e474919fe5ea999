//! Calls of constructors, plain functions and surfaces: argument binding,
//! inlining with recursion and size limits, defaults, and nested surface
//! parameters.

use super::*;

impl<'m> Checker<'m> {
    // ----- calls -----------------------------------------------------------

    pub(crate) fn visible(&self, name: &str) -> Option<Vec<ItemRef>> {
        let m = self.frames.last().map(|f| f.module).unwrap_or(0);
        self.scopes.get(m).and_then(|s| s.get(name)).cloned()
    }

    pub(super) fn call(&mut self, callee: &ast::Ident, args: &[ast::Arg], span: Span) -> V {
        let name = callee.name.as_str();
        // The instance name of `material a = f(...)` belongs to this call,
        // whatever it calls, never to calls in its arguments.
        let instance = self.pending_instance.take();
        if let Some(ty) = constructor_type(name) {
            let vals = self.eval_args(args);
            return self.construct(ty, callee, &vals, span);
        }
        if let Some(items) = self.visible(name) {
            let vals = self.eval_args(args);
            if items.len() > 1 {
                let mut d = Diagnostic::error(
                    codes::AMBIGUOUS_NAME,
                    format!("`{name}` is defined in more than one imported file"),
                )
                .with_primary(callee.span, "ambiguous");
                for item in &items {
                    if let Some(f) = self.function(*item) {
                        d = d.with_secondary(f.name.span, "defined here");
                    }
                }
                self.emit(d.with_help("rename one of the definitions"));
                return None;
            }
            return self.call_user(items[0], callee, &vals, span, instance);
        }
        let overloads = builtins::overloads(name);
        if overloads.is_empty() {
            let _ = self.eval_args(args);
            let mut names: Vec<String> = builtins::names().into_iter().map(str::to_string).collect();
            names.extend(["float", "int", "vec2", "vec3", "vec4", "color"].map(String::from));
            if let Some(s) = self.scopes.get(self.frames.last().map(|f| f.module).unwrap_or(0)) {
                names.extend(s.keys().cloned());
            }
            let mut d = Diagnostic::error(codes::UNKNOWN_FUNCTION, format!("cannot find function `{name}`"))
                .with_primary(callee.span, "not a built-in, nor defined or imported here");
            if let Some(best) = did_you_mean(name, names.iter().map(String::as_str)) {
                d = d.with_help(format!("did you mean `{best}`?"));
            } else {
                d = d.with_note("docs/language.md lists every built-in function");
            }
            self.emit(d);
            return None;
        }
        let vals = self.eval_args(args);
        self.call_builtin(name, &overloads, callee, &vals, span)
    }

    pub(super) fn check_arg_order(&mut self, vals: &[ArgVal]) -> bool {
        let mut named_seen = None;
        for v in vals {
            match (&v.name, named_seen) {
                (Some(n), _) => named_seen = Some(n.span),
                (None, Some(first)) => {
                    let d = Diagnostic::error(codes::POSITIONAL_AFTER_NAMED, "positional argument after a named one")
                        .with_primary(v.span, "positional")
                        .with_secondary(first, "named argument here")
                        .with_help("put positional arguments first, or name this one too");
                    self.emit(d);
                    return false;
                }
                (None, None) => {}
            }
        }
        true
    }

    /// Matches arguments to parameter names: for each parameter, the index of
    /// its argument. Errors are returned, not reported.
    pub(super) fn bind(params: &[&str], vals: &[ArgVal]) -> Result<Vec<Option<usize>>, BindError> {
        let mut slots: Vec<Option<usize>> = vec![None; params.len()];
        let mut next = 0;
        for (i, v) in vals.iter().enumerate() {
            match &v.name {
                None => {
                    if next >= params.len() {
                        return Err(BindError::TooMany { given: vals.len(), max: params.len(), at: i });
                    }
                    slots[next] = Some(i);
                    next += 1;
                }
                Some(n) => match params.iter().position(|p| *p == n.name) {
                    None => return Err(BindError::UnknownName(i)),
                    Some(k) if slots[k].is_some() => return Err(BindError::Duplicate(i, k)),
                    Some(k) => slots[k] = Some(i),
                },
            }
        }
        Ok(slots)
    }

    pub(super) fn report_bind(
        &mut self,
        err: BindError,
        fname: &str,
        params: &[&str],
        vals: &[ArgVal],
        call_span: Span,
        def: Option<Span>,
    ) {
        let d = match err {
            BindError::TooMany { given, max, at } => Diagnostic::error(
                codes::WRONG_ARGUMENT_COUNT,
                format!("`{fname}` takes at most {max} argument{}, {given} given", if max == 1 { "" } else { "s" }),
            )
            .with_primary(vals[at].span, "extra argument"),
            BindError::UnknownName(i) => {
                // Every misnamed argument of the call at once, in order.
                let unknown: Vec<(String, Span)> = vals[i..]
                    .iter()
                    .filter_map(|v| v.name.as_ref())
                    .filter(|n| !params.contains(&n.name.as_str()))
                    .map(|n| (n.name.clone(), n.span))
                    .collect();
                let (last, rest) = match unknown.split_last() {
                    Some((last, rest)) => (last.clone(), rest.to_vec()),
                    None => ((String::new(), call_span), Vec::new()),
                };
                let one = |n: &(String, Span)| {
                    let mut d = Diagnostic::error(
                        codes::UNKNOWN_ARGUMENT,
                        format!("`{fname}` has no parameter named `{}`", n.0),
                    )
                    .with_primary(n.1, "unknown parameter");
                    if let Some(best) = did_you_mean(&n.0, params.iter().copied()) {
                        d = d.with_help(format!("did you mean `{best}`?"));
                    } else {
                        d = d.with_note(format!("its parameters are: {}", params.join(", ")));
                    }
                    match def {
                        Some(def) => d.with_secondary(def, format!("`{fname}` is defined here")),
                        None => d,
                    }
                };
                for n in &rest {
                    let d = one(n);
                    self.emit(d);
                }
                let d = one(&last);
                self.emit(d);
                return;
            }
            BindError::Duplicate(i, k) => {
                Diagnostic::error(codes::DUPLICATE_ARGUMENT, format!("parameter `{}` is given twice", params[k]))
                    .with_primary(vals[i].span, "given again here")
            }
        };
        let d = match def {
            Some(def) => d.with_secondary(def, format!("`{fname}` is defined here")),
            None => d,
        };
        let _ = call_span;
        self.emit(d);
    }

    pub(super) fn call_user(
        &mut self,
        item: ItemRef,
        callee: &ast::Ident,
        vals: &[ArgVal],
        span: Span,
        instance: Option<String>,
    ) -> V {
        let f = self.function(item)?;
        if !self.check_arg_order(vals) {
            return None;
        }
        // Recursion: the callee is already being checked further up.
        let on_stack = self.call_stack.iter().position(|(it, _)| *it == item);
        let in_definition = self.definition_of() == Some(item);
        if on_stack.is_some() || in_definition {
            // Report each cycle once: while checking the definition of its
            // first member.
            let members: Vec<ItemRef> = match on_stack {
                Some(pos) => self.call_stack[pos..].iter().map(|(it, _)| *it).collect(),
                None => self.root_item.into_iter().chain(self.call_stack.iter().map(|(it, _)| *it)).collect(),
            };
            if members.iter().min() != self.root_item.as_ref() {
                return None;
            }
            let mut chain: Vec<String> = Vec::new();
            if let Some(root) = self.definition_of().and_then(|r| self.function(r)) {
                chain.push(root.name.name.clone());
            }
            for (it, _) in &self.call_stack {
                if let Some(g) = self.function(*it) {
                    chain.push(g.name.name.clone());
                }
            }
            chain.push(f.name.name.clone());
            let d = Diagnostic::error(codes::RECURSION, format!("recursive call: {}", chain.join(" -> ")))
                .with_primary(callee.span, "calls a function that is already being evaluated")
                .with_secondary(f.name.span, format!("`{}` defined here", f.name.name))
                .with_note("functions are inlined, so recursion is not supported; write the recursion out as a fixed number of steps");
            self.emit_always(d);
            return None;
        }
        let names: Vec<&str> = f.params.iter().map(|p| p.name.name.as_str()).collect();
        let slots = match Self::bind(&names, vals) {
            Ok(s) => s,
            Err(e) => {
                self.report_bind(e, &f.name.name, &names, vals, span, Some(f.name.span));
                return None;
            }
        };
        let caller_module = self.frames.last().map(|fr| fr.module).unwrap_or(0);
        self.call_stack.push((item, span));
        // Bind parameters in order, defaults see earlier parameters.
        let mut bound: Vec<(V, Type)> = Vec::new();
        let mut ok = true;
        for (k, p) in f.params.iter().enumerate() {
            let ty = type_of(p.ty.name);
            let value = match slots[k] {
                Some(i) => self.arg_value(
                    &vals[i],
                    ty,
                    caller_module,
                    &format!("for parameter `{}` of `{}`", p.name.name, f.name.name),
                ),
                None => match p.default {
                    Some(def) => self.default_value(item, &f.params[..k], &bound, p, def),
                    None => {
                        let d = Diagnostic::error(
                            codes::WRONG_ARGUMENT_COUNT,
                            format!("missing argument `{}` of `{}`", p.name.name, f.name.name),
                        )
                        .with_primary(span, format!("`{}` has no default", p.name.name))
                        .with_secondary(p.name.span, "parameter declared here")
                        .with_help(format!("pass it: `{}: ...`", p.name.name));
                        self.emit(d);
                        None
                    }
                },
            };
            if value.is_none() {
                ok = false;
            }
            bound.push((value, ty));
        }
        let nested = self.expose_nested && self.is_surface(item);
        if nested {
            let name = instance.unwrap_or_else(|| f.name.name.clone());
            let path = self.instances.iter().chain(std::iter::once(&name)).cloned().collect::<Vec<_>>().join(".");
            for (p, b) in f.params.iter().zip(bound.iter_mut()) {
                if let Some(v) = b.0 {
                    b.0 = Some(self.expose(&path, p, b.1, v));
                }
            }
            self.instances.push(name);
        }
        let result = if !ok {
            None
        } else if let Some(v) = self.inlined.get(&(item, bound.clone())) {
            *v
        } else if self.too_large || self.oversized.contains(&item) {
            // Whatever inlines an oversized tree is one too.
            if let Some(root) = self.root_item {
                self.oversized.insert(root);
            }
            None
        } else if self.b.nodes.len() > MAX_TREE_NODES || self.inlined.len() >= MAX_INLINED_CALLS {
            let what = if self.b.nodes.len() > MAX_TREE_NODES {
                format!("more than {MAX_TREE_NODES} nodes")
            } else {
                format!("more than {MAX_INLINED_CALLS} distinct inlined calls")
            };
            self.report_too_large(item, span, what);
            None
        } else {
            let v = self.body(item, bound.clone(), false);
            self.inlined.insert((item, bound), v);
            v
        };
        if nested {
            self.instances.pop();
        }
        self.call_stack.pop();
        result
    }

    /// A parameter `p` of a surface instantiated at `path` inside the tree
    /// being built, bound to `v`: when `v` is a constant of a uniform type,
    /// it becomes the tree's parameter `path.p` with `v` as its default.
    /// The same name met again with the same type and default (a loop, a
    /// second call) is the same parameter; a name whose WGSL field would
    /// clash with another parameter's stays a constant.
    pub(super) fn expose(&mut self, path: &str, p: &ast::Param, ty: Type, v: NodeId) -> NodeId {
        if !matches!(ty, Type::Bool | Type::Int | Type::Float | Type::Vec2 | Type::Vec3 | Type::Vec4 | Type::Color) {
            return v;
        }
        let Some(c) = self.b.constant(v) else { return v };
        let name = format!("{path}.{}", p.name.name);
        let field = shade_ir::field_name(&name);
        if let Some(k) = self.b.params.iter().position(|q| shade_ir::field_name(&q.name) == field) {
            let q = &self.b.params[k];
            if q.name == name && q.ty == ty && q.default == c {
                return self.add(Node::Param(shade_ir::ParamId(k as u32)), ty, p.name.span);
            }
            return v;
        }
        let meta = crate::meta::check_param_meta(p, ty, None, &mut Vec::new());
        let id = shade_ir::ParamId(self.b.params.len() as u32);
        self.b.params.push(shade_ir::ParamInfo { name, ty, default: c, span: p.name.span, docs: p.docs.clone(), meta });
        self.add(Node::Param(id), ty, p.name.span)
    }

    /// The item whose body the outermost frame checks.
    pub(super) fn definition_of(&self) -> Option<ItemRef> {
        self.root_item
    }

    /// Evaluates a parameter default in the callee's module, with the
    /// earlier parameters bound.
    pub(crate) fn default_value(
        &mut self,
        item: ItemRef,
        earlier: &[ast::Param],
        bound: &[(V, Type)],
        p: &ast::Param,
        def: ExprId,
    ) -> V {
        self.default_value_in(item, earlier, bound, p, def, false)
    }

    pub(crate) fn default_value_in(
        &mut self,
        item: ItemRef,
        earlier: &[ast::Param],
        bound: &[(V, Type)],
        p: &ast::Param,
        def: ExprId,
        report: bool,
    ) -> V {
        let ty = type_of(p.ty.name);
        let done = self.bool_const(false, p.span);
        let mut frame = Frame::new(item.0, done, ty, report);
        for (q, (v, t)) in earlier.iter().zip(bound) {
            frame.scopes.declare(&q.name.name, frame.vars.len());
            frame.vars.push(Var {
                name: q.name.name.clone(),
                ty: *t,
                span: q.name.span,
                value: *v,
                used: true,
                is_param: true,
                poisoned: v.is_none(),
            });
        }
        self.frames.push(frame);
        let span = self.ast().expr(def).span;
        let v = if ty == Type::Texture { self.texture_value(def) } else { self.expr(def) };
        let v = v.and_then(|v| self.coerce(v, ty, span, "as the default value"));
        self.frames.pop();
        v
    }

    pub(super) fn construct(&mut self, ty: Type, callee: &ast::Ident, vals: &[ArgVal], span: Span) -> V {
        if let Some(named) = vals.iter().find_map(|v| v.name.as_ref()) {
            let d = Diagnostic::error(
                codes::INVALID_CONSTRUCTOR,
                format!("`{}` takes positional arguments only", callee.name),
            )
            .with_primary(named.span, "named argument")
            .with_help(format!("write `{}(a, b, ...)`", callee.name));
            self.emit(d);
            return None;
        }
        let mut parts = Vec::new();
        for v in vals {
            if v.literal.is_some() {
                let d = Diagnostic::error(
                    codes::INVALID_CONSTRUCTOR,
                    format!("`{}` cannot be built from a string", callee.name),
                )
                .with_primary(v.span, "string");
                self.emit(d);
                return None;
            }
            parts.push((v.value?, v.span));
        }
        let tys: Vec<Type> = parts.iter().map(|(v, _)| self.b.ty(*v)).collect();
        let fail = |this: &mut Self, msg: String, help: Option<String>| {
            let mut d =
                Diagnostic::error(codes::INVALID_CONSTRUCTOR, msg).with_primary(span, "cannot build this value");
            if let Some(h) = help {
                d = d.with_help(h);
            }
            this.emit(d);
            None
        };
        match ty {
            Type::Float | Type::Int => {
                if parts.len() != 1 {
                    return fail(self, format!("`{}` takes one argument, {} given", callee.name, parts.len()), None);
                }
                let (v, s) = parts[0];
                let from = tys[0];
                if from == ty {
                    return Some(v);
                }
                if from.is_scalar() || from == Type::Bool {
                    return Some(self.add(Node::Convert(v), ty, s));
                }
                fail(self, format!("cannot convert `{from}` to `{ty}`"), conversion_help(from, ty))
            }
            Type::Bool => {
                fail(self, "there is no `bool(...)` conversion".into(), Some("compare instead: `x != 0.0`".into()))
            }
            _ => {
                let w = ty.width();
                if parts.len() == 1 {
                    let (v, s) = parts[0];
                    let from = tys[0];
                    if from == ty {
                        return Some(v);
                    }
                    if from.is_scalar() || from == Type::Bool {
                        return Some(self.convert(v, ty, s));
                    }
                    if matches!((from, ty), (Type::Vec3, Type::Color) | (Type::Color, Type::Vec3)) {
                        return Some(self.add(Node::Convert(v), ty, span));
                    }
                }
                let mut total = 0;
                for (t, (_, s)) in tys.iter().zip(&parts) {
                    if !(t.is_float_like() || *t == Type::Int) {
                        let d = Diagnostic::error(
                            codes::INVALID_CONSTRUCTOR,
                            format!("`{}` cannot take a `{t}`", callee.name),
                        )
                        .with_primary(*s, format!("`{t}`"));
                        self.emit(d);
                        return None;
                    }
                    total += t.width();
                }
                if total != w {
                    let given: Vec<&str> = tys.iter().map(|t| t.name()).collect();
                    let help = if parts.len() == 1 { conversion_help(tys[0], ty) } else { None };
                    return fail(
                        self,
                        format!("`{}` needs {w} components, these give {total} ({})", callee.name, given.join(", ")),
                        help.or(Some(format!("pass one scalar (broadcast) or components adding up to {w}"))),
                    );
                }
                let comps: Vec<NodeId> = parts
                    .iter()
                    .zip(&tys)
                    .map(|((v, s), t)| if *t == Type::Int { self.convert(*v, Type::Float, *s) } else { *v })
                    .collect();
                Some(self.add(Node::Compose(comps), ty, span))
            }
        }
    }
}

pub(super) enum BindError {
    TooMany { given: usize, max: usize, at: usize },
    UnknownName(usize),
    Duplicate(usize, usize),
}

pub(super) fn constructor_type(name: &str) -> Option<Type> {
    Some(match name {
        "float" => Type::Float,
        "int" => Type::Int,
        "bool" => Type::Bool,
        "vec2" => Type::Vec2,
        "vec3" => Type::Vec3,
        "vec4" => Type::Vec4,
        "color" => Type::Color,
        _ => return None,
    })
}
