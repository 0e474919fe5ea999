//! The type of every expression of a file, inferred over the syntax tree
//! with the checker's rules (promotion of operands, overload resolution by
//! the cheapest implicit conversions, swizzles). `None` where the checker
//! would report an error or the type cannot be known.

use shade_diag::FileId;
use shade_ir::builtins::{self, Lowering, Overload};
use shade_ir::{Type, Wrap};
use shade_syntax::ast::{Arg, BinOp, ExprId, ExprKind, UnOp};

use crate::analysis::Analysis;
use crate::index::Def;

pub use shade_check::{conversion_cost, type_of};

/// The type of a name's definition, for variables, parameters and globals.
pub fn def_type(an: &Analysis, def: Def) -> Option<Type> {
    match def {
        Def::Var(span) => an.index.vars.get(&span).map(|v| type_of(v.ty)),
        Def::Param(loc, k) => an.function(loc).and_then(|f| f.params.get(k)).map(|p| type_of(p.ty.name)),
        Def::Global(g) => Some(g.ty()),
        Def::Pi => Some(Type::Float),
        Def::Wrap(_) => Some(Type::Wrap),
        _ => None,
    }
}

/// Types of all expressions of `file`, by [`ExprId`].
pub fn expr_types(an: &Analysis, file: FileId) -> Vec<Option<Type>> {
    let Some(f) = an.files.get(file.0 as usize) else { return Vec::new() };
    let ast = &f.ast;
    let n = ast.exprs.len();
    let mut types: Vec<Option<Type>> = vec![None; n];
    let mut done = vec![false; n];
    let children = |id: usize| -> Vec<ExprId> {
        match &ast.exprs[id].kind {
            ExprKind::Unary(_, a) | ExprKind::Paren(a) | ExprKind::Field { base: a, .. } => vec![*a],
            ExprKind::Binary(_, a, b) => vec![*a, *b],
            ExprKind::Ternary { cond, then_expr, else_expr } => vec![*cond, *then_expr, *else_expr],
            ExprKind::Call { args, .. } => args.iter().map(|a| a.value).collect(),
            ExprKind::Method { receiver, args, .. } => {
                let mut v = vec![*receiver];
                v.extend(args.iter().map(|a| a.value));
                v
            }
            _ => Vec::new(),
        }
    };
    for start in 0..n {
        if done[start] {
            continue;
        }
        let mut stack = vec![start];
        while let Some(&id) = stack.last() {
            if done[id] {
                stack.pop();
                continue;
            }
            let pending: Vec<usize> =
                children(id).into_iter().map(|c| c.0 as usize).filter(|&c| c < n && !done[c]).collect();
            if pending.is_empty() || stack.len() > n {
                types[id] = infer_one(an, file, ExprId(id as u32), &types);
                done[id] = true;
                stack.pop();
            } else {
                stack.extend(pending);
            }
        }
    }
    types
}

fn infer_one(an: &Analysis, file: FileId, id: ExprId, types: &[Option<Type>]) -> Option<Type> {
    let ast = &an.files[file.0 as usize].ast;
    let t = |e: ExprId| types.get(e.0 as usize).copied().flatten();
    match &ast.expr(id).kind {
        ExprKind::Int(_) => Some(Type::Int),
        ExprKind::Float(_) => Some(Type::Float),
        ExprKind::Str(_) => Some(Type::Str),
        ExprKind::Bool(_) => Some(Type::Bool),
        ExprKind::Error => None,
        ExprKind::Paren(a) => t(*a),
        ExprKind::Name(_) => def_type(an, *an.index.expr_defs.get(file.0 as usize)?.get(&id)?),
        ExprKind::Unary(op, a) => {
            let ta = t(*a)?;
            match op {
                UnOp::Not => (ta == Type::Bool).then_some(Type::Bool),
                _ => (ta.is_float_like() || ta == Type::Int).then_some(ta),
            }
        }
        ExprKind::Binary(op, a, b) => binary(*op, t(*a)?, t(*b)?),
        ExprKind::Ternary { then_expr, else_expr, .. } => {
            let (ta, tb) = (t(*then_expr)?, t(*else_expr)?);
            if conversion_cost(ta, tb).is_some() {
                Some(tb)
            } else if conversion_cost(tb, ta).is_some() {
                Some(ta)
            } else {
                None
            }
        }
        ExprKind::Field { base, field } => {
            let tb = t(*base)?;
            let len = field.name.len();
            if !tb.is_vector() || !(1..=4).contains(&len) {
                return None;
            }
            Some(if tb == Type::Color && len == 3 { Type::Color } else { Type::vec_of(len)? })
        }
        ExprKind::Method { method, .. } => (method.name == "normal").then_some(Type::Material),
        ExprKind::Call { args, .. } => match an.index.expr_defs.get(file.0 as usize)?.get(&id)? {
            Def::Constructor(ty) => Some(type_of(*ty)),
            Def::Item(loc) => {
                if an.is_surface(*loc) {
                    Some(Type::Material)
                } else {
                    an.function(*loc)?.ret.map(|r| type_of(r.name))
                }
            }
            Def::Builtin(name) => {
                let arg_types: Vec<(Option<&str>, Option<Type>, bool)> = args
                    .iter()
                    .map(|a: &Arg| {
                        let lit = matches!(ast.expr(a.value).kind, ExprKind::Str(_));
                        (a.name.as_ref().map(|n| n.name.as_str()), t(a.value), lit)
                    })
                    .collect();
                resolve(name, &arg_types).map(|o| o.ret)
            }
            _ => None,
        },
    }
}

fn binary(op: BinOp, ta: Type, tb: Type) -> Option<Type> {
    match op {
        BinOp::And | BinOp::Or => (ta == Type::Bool && tb == Type::Bool).then_some(Type::Bool),
        BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne => {
            let eq_bools = matches!(op, BinOp::Eq | BinOp::Ne) && ta == Type::Bool && tb == Type::Bool;
            (eq_bools || (ta.is_scalar() && tb.is_scalar())).then_some(Type::Bool)
        }
        _ => {
            // Material algebra: `a + b`, `k * m`, `m * k`.
            let weight = |t: Type| t.is_scalar() || t == Type::Color;
            match (op, ta, tb) {
                (BinOp::Add, Type::Material, Type::Material) => return Some(Type::Material),
                (BinOp::Mul, Type::Material, k) | (BinOp::Mul, k, Type::Material) if weight(k) => {
                    return Some(Type::Material);
                }
                _ => {}
            }
            let numeric = |t: Type| t.is_float_like() || t == Type::Int;
            if !numeric(ta) || !numeric(tb) {
                None
            } else if ta == tb {
                Some(ta)
            } else if ta.is_scalar() && tb.is_scalar() {
                Some(Type::Float)
            } else if ta.is_scalar() {
                Some(tb)
            } else if tb.is_scalar() {
                Some(ta)
            } else {
                None
            }
        }
    }
}

/// The overload of a built-in a call would pick: `(name, type, is a string
/// literal)` per argument. With no argument types known, the first
/// overload whose arity fits.
pub fn resolve(name: &str, args: &[(Option<&str>, Option<Type>, bool)]) -> Option<&'static Overload> {
    let overloads = builtins::overloads(name);
    let mut best: Option<(u32, &'static Overload)> = None;
    for o in &overloads {
        let params: Vec<_> = o.params.iter().filter(|p| !p.implicit).collect();
        let cost = if o.lowering == Lowering::Variadic {
            let knot = params.get(1).map(|p| p.ty);
            let mut cost = 0;
            let mut fits = args.len() >= 5;
            for (k, (_, ty, _)) in args.iter().enumerate() {
                let want = if k == 0 { Some(Type::Float) } else { knot };
                match (ty, want) {
                    (Some(ty), Some(w)) => match conversion_cost(*ty, w) {
                        Some(c) => cost += c,
                        None => fits = false,
                    },
                    _ => fits = false,
                }
            }
            fits.then_some(cost)
        } else {
            bind_cost(&params, args)
        };
        if let Some(c) = cost
            && best.is_none_or(|(b, _)| c < b)
        {
            best = Some((c, o));
        }
    }
    best.map(|(_, o)| o).or_else(|| {
        // Nothing fits: when every overload agrees on the result, that is it.
        let first = overloads.first()?;
        overloads.iter().all(|o| o.ret == first.ret).then_some(*first)
    })
}

fn bind_cost(params: &[&builtins::ParamSig], args: &[(Option<&str>, Option<Type>, bool)]) -> Option<u32> {
    let mut slot: Vec<Option<usize>> = vec![None; params.len()];
    let mut next = 0;
    for (i, (name, _, _)) in args.iter().enumerate() {
        let k = match name {
            Some(n) => params.iter().position(|p| p.name == *n)?,
            None => {
                let k = next;
                next += 1;
                k
            }
        };
        if k >= params.len() || slot[k].is_some() {
            return None;
        }
        slot[k] = Some(i);
    }
    let mut cost = 0;
    for (k, p) in params.iter().enumerate() {
        match slot[k] {
            None if p.default.is_none() => return None,
            None => {}
            Some(i) => {
                let (_, ty, lit) = args[i];
                cost += match ty {
                    _ if lit && (p.ty == Type::Texture || p.ty == Type::Str) => 0,
                    Some(Type::Wrap) if p.ty == Type::Wrap => 0,
                    Some(t) => conversion_cost(t, p.ty)?,
                    None => return None,
                };
            }
        }
    }
    Some(cost)
}

/// `repeat`, `clamp`, `mirror`.
pub fn wrap_names() -> impl Iterator<Item = &'static str> {
    Wrap::ALL.into_iter().map(Wrap::name)
}
