//! Calls of built-ins: overload resolution over the built-in table, the
//! positional-argument lint, `spline`, and the no-overload diagnostics.

use super::*;

impl<'m> Checker<'m> {
    pub(super) fn call_builtin(
        &mut self,
        name: &str,
        overloads: &[&'static Overload],
        callee: &ast::Ident,
        vals: &[ArgVal],
        span: Span,
    ) -> V {
        if !self.check_arg_order(vals) {
            return None;
        }
        if vals.iter().any(|v| v.value.is_none() && v.literal.is_none()) {
            return None; // an argument failed; already reported
        }
        if overloads[0].lowering == Lowering::Variadic {
            return self.call_spline(overloads, callee, vals, span);
        }
        let module = self.frames.last().map(|f| f.module).unwrap_or(0);
        // Find the cheapest overload.
        let mut best: Option<(u32, &'static Overload, Vec<Option<usize>>)> = None;
        let mut first_bind_err = None;
        for o in overloads {
            let params: Vec<&str> = o.params.iter().filter(|p| !p.implicit).map(|p| p.name).collect();
            let slots = match Self::bind(&params, vals) {
                Ok(s) => s,
                Err(e) => {
                    first_bind_err.get_or_insert((e, params));
                    continue;
                }
            };
            let mut cost = 0;
            let mut fits = true;
            for (k, p) in o.params.iter().filter(|p| !p.implicit).enumerate() {
                match slots[k] {
                    Some(i) => {
                        let arg = &vals[i];
                        let c = match (&arg.literal, arg.ty) {
                            (Some(_), _) if p.ty == Type::Texture || p.ty == Type::Str => Some(0),
                            (Some(_), _) => None,
                            (None, Some(t)) => conversion_cost(t, p.ty),
                            (None, None) => None,
                        };
                        match c {
                            Some(c) => cost += c,
                            None => fits = false,
                        }
                    }
                    None if p.default.is_none() => fits = false,
                    None => {}
                }
            }
            if fits && best.as_ref().is_none_or(|(c, _, _)| cost < *c) {
                best = Some((cost, o, slots));
            }
        }
        let Some((_, o, slots)) = best else {
            self.report_no_overload(name, overloads, callee, vals, span, first_bind_err);
            return None;
        };
        self.lint_positional(o, &slots, vals);
        let mut operands = Vec::new();
        let mut k = 0;
        for p in &o.params {
            let v = if p.implicit {
                None
            } else {
                let slot = slots[k];
                k += 1;
                slot
            };
            let value = match v {
                Some(i) => self.arg_value(&vals[i], p.ty, module, &format!("for `{}`", p.name))?,
                None => match p.default {
                    Some(ArgDefault::Const(c)) => self.constant(c, span),
                    Some(ArgDefault::Global(g)) => self.add(Node::Global(g), g.ty(), span),
                    None => return None,
                },
            };
            operands.push(value);
        }
        match o.lowering {
            Lowering::Direct | Lowering::Variadic | Lowering::Internal => {
                Some(self.add(Node::Call(o.op, operands), o.ret, span))
            }
            Lowering::CheckerMix => {
                let w = self.add(Node::Call(Op::Checker, vec![operands[0]]), Type::Float, span);
                self.mix_like(o, operands[1], operands[2], w, span)
            }
            Lowering::Layer => self.mix_like(o, operands[0], operands[1], operands[2], span),
        }
    }

    /// W0007: positional arguments to a built-in whose optional
    /// parameters are easy to swap: more than two of one type with
    /// defaults (`phong`'s `ka`, `kd`, `ks`), where a positional colour
    /// silently lands on `ka`.
    pub(super) fn lint_positional(&mut self, o: &Overload, slots: &[Option<usize>], vals: &[ArgVal]) {
        if !self.reporting() {
            return;
        }
        let params: Vec<&shade_ir::builtins::ParamSig> = o.params.iter().filter(|p| !p.implicit).collect();
        let swappable = |ty: Type| params.iter().filter(|p| p.ty == ty && p.default.is_some()).count() > 2;
        let mut positional = Vec::new();
        for (k, p) in params.iter().enumerate() {
            if let Some(i) = slots.get(k).copied().flatten() {
                if vals[i].name.is_none() {
                    positional.push((p.name, i));
                }
            }
        }
        let Some(&(first_name, first)) =
            positional.iter().find(|(n, _)| params.iter().any(|p| p.name == *n && swappable(p.ty)))
        else {
            return;
        };
        let named: Vec<String> = positional.iter().map(|(n, _)| format!("{n}: ...")).collect();
        let same: Vec<&str> = {
            let ty = params.iter().find(|p| p.name == first_name).map(|p| p.ty);
            params.iter().filter(|p| Some(p.ty) == ty && p.default.is_some()).map(|p| p.name).collect()
        };
        let d = Diagnostic::warning(
            codes::POSITIONAL_EASY_TO_SWAP,
            format!("positional argument to `{}`, whose parameters are easy to swap", o.name),
        )
        .with_primary(vals[first].span, format!("this is `{first_name}`"))
        .with_note(format!(
            "`{}` has optional parameters {} of one type; a positional argument fills them in that order",
            o.name,
            same.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
        ))
        .with_help(format!("name the arguments: `{}({})`", o.name, named.join(", ")));
        self.emit(d);
    }

    pub(super) fn mix_like(&mut self, o: &Overload, a: NodeId, b: NodeId, w: NodeId, span: Span) -> V {
        if o.ret == Type::Material {
            return Some(self.add(Node::Call(Op::MixMaterial, vec![a, b, w]), Type::Material, span));
        }
        let w = self.convert(w, o.ret, span);
        Some(self.add(Node::Call(Op::Mix, vec![a, b, w]), o.ret, span))
    }

    pub(super) fn call_spline(
        &mut self,
        overloads: &[&'static Overload],
        callee: &ast::Ident,
        vals: &[ArgVal],
        span: Span,
    ) -> V {
        if let Some(n) = vals.iter().find_map(|v| v.name.as_ref()) {
            let d = Diagnostic::error(codes::UNKNOWN_ARGUMENT, "`spline` takes positional arguments only")
                .with_primary(n.span, "named argument")
                .with_help("write `spline(t, k0, k1, k2, k3, ...)`");
            self.emit(d);
            return None;
        }
        if vals.len() < 5 {
            let d = Diagnostic::error(
                codes::WRONG_ARGUMENT_COUNT,
                format!(
                    "`spline` needs a parameter and at least 4 knots, {} knots given",
                    vals.len().saturating_sub(1)
                ),
            )
            .with_primary(span, "too few knots")
            .with_note(
                "the curve runs through the second to the second-to-last knot; repeat the end knots to reach them",
            );
            self.emit(d);
            return None;
        }
        let knot_ty = if vals[1..].iter().any(|v| v.ty == Some(Type::Color) || v.ty.is_some_and(|t| t.is_vector())) {
            Type::Color
        } else {
            Type::Float
        };
        if !overloads.iter().any(|o| o.ret == knot_ty) {
            return None;
        }
        let mut ops = Vec::new();
        let t = self.arg_value(&vals[0], Type::Float, 0, "for the spline parameter `t`")?;
        ops.push(t);
        for (i, v) in vals[1..].iter().enumerate() {
            let k = self.arg_value(v, knot_ty, 0, &format!("for knot {i} (all knots have one type)"))?;
            ops.push(k);
        }
        let _ = callee;
        Some(self.add(Node::Call(Op::Spline, ops), knot_ty, span))
    }

    pub(super) fn report_no_overload(
        &mut self,
        name: &str,
        overloads: &[&'static Overload],
        callee: &ast::Ident,
        vals: &[ArgVal],
        span: Span,
        bind_err: Option<(BindError, Vec<&'static str>)>,
    ) {
        let arity_fits: Vec<&&Overload> = overloads
            .iter()
            .filter(|o| {
                let params: Vec<&str> = o.params.iter().filter(|p| !p.implicit).map(|p| p.name).collect();
                Self::bind(&params, vals).is_ok()
            })
            .collect();
        if arity_fits.is_empty() {
            if let Some((e, params)) = bind_err {
                self.report_bind(e, name, &params, vals, span, None);
                return;
            }
        }
        // Single candidate by arity: say which argument does not fit.
        if arity_fits.len() == 1 {
            let o = arity_fits[0];
            let params: Vec<&str> = o.params.iter().filter(|p| !p.implicit).map(|p| p.name).collect();
            if let Ok(slots) = Self::bind(&params, vals) {
                for (k, p) in o.params.iter().filter(|p| !p.implicit).enumerate() {
                    match slots[k] {
                        None if p.default.is_none() => {
                            let d = Diagnostic::error(
                                codes::WRONG_ARGUMENT_COUNT,
                                format!("missing argument `{}` of `{name}`", p.name),
                            )
                            .with_primary(span, format!("`{}` is required", p.name))
                            .with_note(format!("signature: {}", o.signature()));
                            self.emit(d);
                            return;
                        }
                        Some(i) => {
                            let arg = &vals[i];
                            let from = arg.ty.unwrap_or(Type::Str);
                            let fits = if arg.literal.is_some() {
                                p.ty == Type::Texture || p.ty == Type::Str
                            } else {
                                conversion_cost(from, p.ty).is_some()
                            };
                            if !fits {
                                let mut d = Diagnostic::error(
                                    codes::MISMATCHED_TYPES,
                                    format!("mismatched types: expected `{}`, found `{from}`", p.ty),
                                )
                                .with_primary(arg.span, format!("expected `{}` for `{}`", p.ty, p.name))
                                .with_note(format!("signature: {}", o.signature()));
                                if let Some(h) = conversion_help(from, p.ty) {
                                    d = d.with_help(h);
                                }
                                self.emit(d);
                                return;
                            }
                        }
                        None => {}
                    }
                }
            }
        }
        let given: Vec<String> =
            vals.iter().map(|v| v.ty.map(|t| t.name().to_string()).unwrap_or("string".into())).collect();
        let mut d = Diagnostic::error(
            codes::NO_MATCHING_OVERLOAD,
            format!("no overload of `{name}` takes ({})", given.join(", ")),
        )
        .with_primary(callee.span, "no matching signature");
        let sigs: Vec<String> = overloads.iter().map(|o| o.signature()).collect();
        let mut unique = sigs.clone();
        unique.dedup();
        d = d.with_note(format!("candidates:\n    {}", unique.join("\n    ")));
        // A help line for the first argument that some conversion would fix.
        'outer: for o in overloads {
            let params: Vec<&shade_ir::builtins::ParamSig> = o.params.iter().filter(|p| !p.implicit).collect();
            if params.len() < vals.len() {
                continue;
            }
            for (p, v) in params.iter().zip(vals) {
                if let Some(t) = v.ty {
                    if conversion_cost(t, p.ty).is_none() {
                        if let Some(h) = conversion_help(t, p.ty) {
                            d = d.with_help(h);
                            break 'outer;
                        }
                    }
                }
            }
        }
        self.emit(d);
    }
}
