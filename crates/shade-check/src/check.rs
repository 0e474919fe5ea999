//! Checking function bodies into shade-tree nodes.
//!
//! Bodies are flattened as they are checked: every variable holds the node
//! of its current value, `if`/`else` merges the two branches' values with
//! selects, and `return` records the value under a "done" condition, so the
//! result is a dataflow graph with no control flow. Calls of plain functions
//! and surfaces check the callee's body again with the arguments bound (the
//! callee was already checked on its own, so diagnostics are muted then).

use std::collections::HashMap;

use shade_diag::{Diagnostic, Span};
use shade_ir::builder::Builder;
use shade_ir::builtins::{self, ArgDefault, Lowering, Overload};
use shade_ir::{BinaryOp, Constant, Global, Node, NodeId, Op, Swizzle, Type, UnaryOp, Wrap};
use shade_syntax::ast::{self, AssignOp, Ast, ExprId, ExprKind, Function, Item, StmtKind, TypeName};

use crate::codes;
use crate::modules::Module;
use crate::types_help::{conversion_cost, conversion_help};

/// A checked value: its node, or `None` after an error (already reported).
pub(crate) type V = Option<NodeId>;

/// Reference to a function or surface: (module, item index).
pub(crate) type ItemRef = (usize, usize);

const RED_ZONE: usize = 64 * 1024;
const STACK_GROW: usize = 2 * 1024 * 1024;

/// The IR type a type name of the syntax stands for.
pub fn type_of(name: TypeName) -> Type {
    match name {
        TypeName::Bool => Type::Bool,
        TypeName::Int => Type::Int,
        TypeName::Float => Type::Float,
        TypeName::Vec2 => Type::Vec2,
        TypeName::Vec3 => Type::Vec3,
        TypeName::Vec4 => Type::Vec4,
        TypeName::Color => Type::Color,
        TypeName::Texture => Type::Texture,
        TypeName::Material => Type::Material,
    }
}

struct Var {
    name: String,
    ty: Type,
    span: Span,
    value: V,
    used: bool,
    is_param: bool,
    /// Whether an assignment failed to type-check (suppresses "used before assigned").
    poisoned: bool,
}

/// The state of one body being checked.
struct Frame {
    module: usize,
    vars: Vec<Var>,
    scopes: Scopes,
    /// True (a bool node) where the body has already returned.
    done: NodeId,
    ret: V,
    ret_ty: Type,
    /// Diagnostics of this frame are reported (false when inlining).
    report: bool,
    /// True (a bool node) where the statements being checked do not run:
    /// after a `break` or `continue` of the innermost loop. Assignments
    /// keep the old value there.
    skip: NodeId,
    /// True where the innermost loop has been left (`break`, or its
    /// condition failed); meaningful while `loops > 0`.
    broken: NodeId,
    /// How many `for` loops enclose the statement being checked.
    loops: usize,
    /// Set once the parser swallowed a statement into an unreadable
    /// assignment target (a missing `;`): declarations may be lost, so
    /// names not found after it are not reported.
    lost: bool,
}

/// The variables in scope: a stack of blocks, each the indices (into
/// `Frame::vars`) of the variables it declares, and for each name the stack
/// of its declarations, so that a lookup costs one hash probe however many
/// variables a body declares.
struct Scopes {
    blocks: Vec<Vec<usize>>,
    by_name: HashMap<String, Vec<(usize, usize)>>,
}

impl Scopes {
    fn new() -> Scopes {
        Scopes { blocks: vec![Vec::new()], by_name: HashMap::new() }
    }

    fn push_block(&mut self) {
        self.blocks.push(Vec::new());
    }

    /// Closes the innermost block and returns the variables it declared.
    fn pop_block(&mut self, vars: &[Var]) -> Vec<usize> {
        let block = self.blocks.pop().unwrap_or_default();
        for &idx in &block {
            if let Some(stack) = self.by_name.get_mut(&vars[idx].name) {
                stack.pop();
                if stack.is_empty() {
                    self.by_name.remove(&vars[idx].name);
                }
            }
        }
        block
    }

    fn declare(&mut self, name: &str, idx: usize) {
        let depth = self.blocks.len().saturating_sub(1);
        if let Some(block) = self.blocks.last_mut() {
            block.push(idx);
        }
        self.by_name.entry(name.to_string()).or_default().push((depth, idx));
    }

    fn lookup(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).and_then(|s| s.last()).map(|&(_, idx)| idx)
    }

    /// The variable of this name declared in the innermost block, if any.
    fn in_innermost(&self, name: &str) -> Option<usize> {
        let depth = self.blocks.len().saturating_sub(1);
        self.by_name.get(name).and_then(|s| s.last()).filter(|&&(d, _)| d == depth).map(|&(_, idx)| idx)
    }

    fn names(&self) -> impl Iterator<Item = &str> {
        self.by_name.keys().map(String::as_str)
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Flow {
    Continues,
    Returns,
    /// A `break` or `continue`: the rest of the block does not run.
    Jumps,
}

/// An evaluated call argument.
#[derive(Clone)]
struct ArgVal {
    name: Option<ast::Ident>,
    value: V,
    ty: Option<Type>,
    span: Span,
    /// The text of a string literal argument (may become a texture).
    literal: Option<String>,
}

pub(crate) struct Checker<'m> {
    pub modules: &'m [Module],
    /// For each module: name -> definitions visible there.
    pub scopes: Vec<HashMap<String, Vec<ItemRef>>>,
    pub diagnostics: Vec<Diagnostic>,
    pub b: Builder,
    frames: Vec<Frame>,
    /// Functions being inlined, with the span of each call.
    call_stack: Vec<(ItemRef, Span)>,
    /// The function or surface whose definition is being checked.
    pub root_item: Option<ItemRef>,
    /// A surface whose return type is inferred (the wrapper `shadec eval`
    /// puts around an expression).
    pub infer_return: Option<ItemRef>,
    /// Inlined calls already checked with the same callee and arguments in
    /// the current builder: their value is a node of the hash-consed
    /// builder, so a second call costs a lookup, not a second check.
    inlined: HashMap<(ItemRef, Vec<(V, Type)>), V>,
    /// Set once the tree being built passed a limit; calls then stop
    /// inlining (the error is reported once).
    too_large: bool,
    /// Functions and surfaces whose own check passed a size limit (already
    /// reported there): calls of them stop at once, in every later tree.
    oversized: std::collections::HashSet<ItemRef>,
    /// Loop iterations unrolled in the current tree, all loops together.
    unrolled: usize,
}

/// The most nodes one shade tree (a surface or function with everything
/// it calls inlined) may have.
pub const MAX_TREE_NODES: usize = 1 << 20;
/// The most distinct inlined calls (callee and argument values) while
/// checking one surface or function.
pub const MAX_INLINED_CALLS: usize = 1 << 16;
/// The most iterations one `for` loop may run (it is unrolled when checked).
pub const MAX_LOOP_ITERATIONS: usize = 256;
/// The most loop iterations unrolled in one shade tree, nested loops and
/// inlined calls included.
pub const MAX_UNROLLED_ITERATIONS: usize = 1 << 16;

impl<'m> Checker<'m> {
    pub fn new(modules: &'m [Module], scopes: Vec<HashMap<String, Vec<ItemRef>>>) -> Self {
        Checker {
            modules,
            scopes,
            diagnostics: Vec::new(),
            b: Builder::new(),
            frames: Vec::new(),
            call_stack: Vec::new(),
            root_item: None,
            infer_return: None,
            inlined: HashMap::new(),
            too_large: false,
            oversized: std::collections::HashSet::new(),
            unrolled: 0,
        }
    }

    /// Starts a new tree: a fresh builder, and no inlined calls remembered
    /// (they name nodes of the old builder).
    pub fn reset_builder(&mut self) {
        self.b = Builder::new();
        self.inlined.clear();
        self.too_large = false;
        self.unrolled = 0;
    }

    /// Takes the finished builder out, leaving a fresh one.
    pub fn take_builder(&mut self) -> Builder {
        let b = std::mem::take(&mut self.b);
        self.reset_builder();
        b
    }

    /// Reports, once per tree, that inlining `item` at `span` would pass a
    /// size limit, naming the chain of calls that led there.
    fn report_too_large(&mut self, item: ItemRef, span: Span, what: String) {
        self.too_large = true;
        if let Some(root) = self.root_item {
            self.oversized.insert(root);
        }
        let mut chain: Vec<String> = Vec::new();
        if let Some(root) = self.root_item.and_then(|r| self.function(r)) {
            chain.push(root.name.name.clone());
        }
        for (it, _) in &self.call_stack {
            if let Some(g) = self.function(*it) {
                chain.push(g.name.name.clone());
            }
        }
        if self.call_stack.last().map(|(it, _)| *it) != Some(item) {
            if let Some(f) = self.function(item) {
                chain.push(f.name.name.clone());
            }
        }
        let mut d = Diagnostic::error(codes::TREE_TOO_LARGE, format!("the shade tree is too large: {what}"))
            .with_primary(span, "inlining this call passes the limit")
            .with_note(format!("call chain: {}", chain.join(" -> ")))
            .with_help("every call is inlined: compute a value once, store it in a variable and reuse it");
        if let Some((_, first)) = self.call_stack.first() {
            if *first != span {
                d = d.with_secondary(*first, "in this call");
            }
        }
        self.diagnostics.push(d);
    }

    pub fn function(&self, item: ItemRef) -> Option<&'m Function> {
        let modules = self.modules;
        match modules.get(item.0)?.ast.items.get(item.1)? {
            Item::Surface(f) | Item::Function(f) => Some(f),
            Item::Import(_) => None,
        }
    }

    fn is_surface(&self, item: ItemRef) -> bool {
        let modules = self.modules;
        matches!(modules.get(item.0).and_then(|m| m.ast.items.get(item.1)), Some(Item::Surface(_)))
    }

    fn ast(&self) -> &'m Ast {
        let modules = self.modules;
        let m = self.frames.last().map(|f| f.module).unwrap_or(0);
        &modules[m].ast
    }

    fn reporting(&self) -> bool {
        self.frames.last().is_some_and(|f| f.report)
    }

    fn emit(&mut self, d: Diagnostic) {
        if self.reporting() {
            self.diagnostics.push(d);
        }
    }

    fn frame(&mut self) -> &mut Frame {
        self.frames.last_mut().expect("a frame is pushed while checking a body")
    }

    // ----- nodes -----------------------------------------------------------

    fn add(&mut self, node: Node, ty: Type, span: Span) -> NodeId {
        let (id, err) = self.b.add(node, ty, span);
        if let Some(err) = err {
            let mut d = Diagnostic::error(codes::NON_FINITE_CONSTANT, err.message())
                .with_primary(span, "this evaluates to infinity, NaN or an overflow")
                .with_note("WGSL rejects constants that are not finite, so shadec does too");
            if !self.reporting() {
                // Found only once arguments were bound: point at the call too.
                if let Some((_, call)) = self.call_stack.first() {
                    d = d.with_secondary(*call, "in this call");
                }
                self.diagnostics.push(d);
            } else {
                self.diagnostics.push(d);
            }
        }
        id
    }

    fn constant(&mut self, c: Constant, span: Span) -> NodeId {
        self.b.constant_node(c, span)
    }

    fn bool_const(&mut self, b: bool, span: Span) -> NodeId {
        self.constant(Constant::Bool(b), span)
    }

    fn select(&mut self, cond: NodeId, a: NodeId, b: NodeId, span: Span) -> NodeId {
        let ty = self.b.ty(a);
        // select(c, true, false) is c itself.
        if ty == Type::Bool {
            if let (Some(Constant::Bool(true)), Some(Constant::Bool(false))) = (self.b.constant(a), self.b.constant(b))
            {
                return cond;
            }
        }
        self.add(Node::Select { cond, accept: a, reject: b }, ty, span)
    }

    /// Converts `v` of type `from` to `to` implicitly, or reports a mismatch.
    fn coerce(&mut self, v: NodeId, to: Type, span: Span, what: &str) -> V {
        let from = self.b.ty(v);
        if from == to {
            return Some(v);
        }
        match conversion_cost(from, to) {
            Some(_) => Some(self.convert(v, to, span)),
            None => {
                let mut d = Diagnostic::error(
                    codes::MISMATCHED_TYPES,
                    format!("mismatched types: expected `{to}`, found `{from}`"),
                )
                .with_primary(span, format!("expected `{to}` {what}"));
                if let Some(h) = conversion_help(from, to) {
                    d = d.with_help(h);
                }
                self.emit(d);
                None
            }
        }
    }

    /// An implicit conversion known to exist.
    fn convert(&mut self, v: NodeId, to: Type, span: Span) -> NodeId {
        let from = self.b.ty(v);
        if from == to {
            return v;
        }
        let v = if from == Type::Int || from == Type::Bool { self.add(Node::Convert(v), Type::Float, span) } else { v };
        if to == Type::Float || self.b.ty(v) == to {
            return v;
        }
        if to == Type::Int {
            return self.add(Node::Convert(v), Type::Int, span);
        }
        if self.b.ty(v) == Type::Float {
            return self.add(Node::Splat(v), to, span);
        }
        self.add(Node::Convert(v), to, span)
    }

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
        let mut frame = Frame {
            module: item.0,
            vars: Vec::new(),
            scopes: Scopes::new(),
            done,
            ret: None,
            ret_ty,
            report,
            skip: done,
            broken: done,
            loops: 0,
            lost: false,
        };
        for (k, p) in f.params.iter().enumerate() {
            if !report {
                break;
            }
            if let Some(first) = f.params[..k].iter().find(|q| q.name.name == p.name.name) {
                self.diagnostics.push(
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
                self.diagnostics.push(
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
                self.diagnostics.push(
                    Diagnostic::warning(codes::UNUSED_PARAMETER, format!("unused parameter `{}`", var.name))
                        .with_primary(var.span, "never read")
                        .with_help(format!("if this is intended, name it `_{}`", var.name)),
                );
            }
        }
        if flow == Flow::Continues { None } else { frame.ret }
    }

    fn block(&mut self, block: &ast::Block) -> Flow {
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

    fn pop_scope(&mut self) {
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
                self.diagnostics.push(
                    Diagnostic::warning(codes::UNUSED_VARIABLE, format!("unused variable `{name}`"))
                        .with_primary(span, "assigned but never read")
                        .with_help(format!("if this is intended, name it `_{name}`")),
                );
            }
        }
    }

    fn lookup_var(&self, name: &str) -> Option<usize> {
        let frame = self.frames.last()?;
        frame.scopes.lookup(name)
    }

    fn stmt(&mut self, stmt: &ast::Stmt) -> Flow {
        stacker::maybe_grow(RED_ZONE, STACK_GROW, || self.stmt_inner(stmt))
    }

    fn stmt_inner(&mut self, stmt: &ast::Stmt) -> Flow {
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

    fn decl(&mut self, ty: ast::TypeRef, name: &ast::Ident, init: Option<ExprId>) {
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
                let v = if var_ty == Type::Texture { self.texture_value(e) } else { self.expr(e) };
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

    fn assign(&mut self, target: ExprId, op: AssignOp, value: ExprId, span: Span) {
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
    fn guarded(&mut self, new: NodeId, old: NodeId, span: Span) -> V {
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

    fn bool_or(&mut self, a: NodeId, b: NodeId, span: Span) -> NodeId {
        match (self.b.constant(a), self.b.constant(b)) {
            (Some(Constant::Bool(true)), _) | (_, Some(Constant::Bool(false))) => a,
            (Some(Constant::Bool(false)), _) | (_, Some(Constant::Bool(true))) => b,
            _ if a == b => a,
            _ => self.add(Node::Binary(BinaryOp::Or, a, b), Type::Bool, span),
        }
    }

    fn bool_not(&mut self, a: NodeId, span: Span) -> NodeId {
        match self.b.constant(a) {
            Some(Constant::Bool(k)) => self.bool_const(!k, span),
            _ => self.add(Node::Unary(UnaryOp::Not, a), Type::Bool, span),
        }
    }

    fn is_false(&self, n: NodeId) -> bool {
        matches!(self.b.constant(n), Some(Constant::Bool(false)))
    }

    fn is_true(&self, n: NodeId) -> bool {
        matches!(self.b.constant(n), Some(Constant::Bool(true)))
    }

    /// `break;` or `continue;`: the rest of the iteration is skipped (and,
    /// for `break`, the rest of the loop).
    fn jump(&mut self, is_break: bool, span: Span) -> Flow {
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
    fn for_stmt(&mut self, init: &ast::Stmt, cond: ExprId, step: &ast::Stmt, body: &ast::Stmt, span: Span) -> Flow {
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
    fn loops_deferred(&self) -> bool {
        self.reporting()
            && self.frames.len() == 1
            && self.root_item.is_some_and(|r| !self.is_surface(r) && self.infer_return != Some(r))
    }

    fn loop_limit(&mut self, guarded: bool, trips: usize, head: Span, cond_span: Span) {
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
        if self.reporting() {
            self.diagnostics.push(d);
        } else if let Some((_, call)) = self.call_stack.first() {
            // Found only once arguments were bound: point at the call too.
            let call = *call;
            self.diagnostics.push(d.with_secondary(call, "in this call"));
        }
    }

    fn bad_target(&mut self, span: Span) {
        let d = Diagnostic::error(codes::INVALID_ASSIGN_TARGET, "cannot assign to this expression")
            .with_primary(span, "not a variable")
            .with_help("assign to a variable (`x = ...`) or to components of one (`c.rg = ...`)");
        self.emit(d);
    }

    fn assign_swizzle(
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

    fn ret(&mut self, value: Option<ExprId>, span: Span) {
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

    fn if_stmt(&mut self, cond: ExprId, then_branch: &ast::Stmt, else_branch: Option<&ast::Stmt>) -> Flow {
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

    fn snapshot(&self, n: usize) -> (Vec<V>, NodeId, V) {
        let f = self.frames.last().expect("frame");
        (f.vars[..n].iter().map(|v| v.value).collect(), f.done, f.ret)
    }

    fn restore(&mut self, values: &[V], done: NodeId, ret: V) {
        let f = self.frame();
        for (var, v) in f.vars.iter_mut().zip(values) {
            var.value = *v;
        }
        f.done = done;
        f.ret = ret;
    }

    fn condition(&mut self, c: NodeId, span: Span) -> V {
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

    // ----- expressions -----------------------------------------------------

    pub(crate) fn expr(&mut self, id: ExprId) -> V {
        stacker::maybe_grow(RED_ZONE, STACK_GROW, || self.expr_inner(id))
    }

    fn expr_inner(&mut self, id: ExprId) -> V {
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

    fn projector(&mut self, name: &str) -> shade_ir::ProjectorId {
        let pos = match self.b.projectors.iter().position(|p| p == name) {
            Some(p) => p,
            None => {
                self.b.projectors.push(name.to_string());
                self.b.projectors.len() - 1
            }
        };
        shade_ir::ProjectorId(pos as u32)
    }

    fn read_var(&mut self, idx: usize, name: &ast::Ident) -> V {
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

    fn name(&mut self, name: &ast::Ident) -> V {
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

    fn unknown_name(&mut self, name: &ast::Ident) {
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

    fn unary(&mut self, op: ast::UnOp, a: ExprId, span: Span) -> V {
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
    fn binary_values(&mut self, op: BinaryOp, a: NodeId, b: NodeId, span: Span, sa: Span, sb: Span) -> V {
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

    fn ternary(&mut self, cond: ExprId, a: ExprId, b: ExprId, span: Span) -> V {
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

    fn method(&mut self, receiver: ExprId, method: &ast::Ident, args: &[ast::Arg], span: Span) -> V {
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
    fn renormal(&mut self, m: NodeId, n: NodeId, span: Span, memo: &mut HashMap<NodeId, NodeId>) -> NodeId {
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

    fn eval_args(&mut self, args: &[ast::Arg]) -> Vec<ArgVal> {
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
    fn texture_value(&mut self, e: ExprId) -> V {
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

    fn arg_value(&mut self, arg: &ArgVal, to: Type, module: usize, what: &str) -> V {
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

    // ----- calls -----------------------------------------------------------

    pub(crate) fn visible(&self, name: &str) -> Option<Vec<ItemRef>> {
        let m = self.frames.last().map(|f| f.module).unwrap_or(0);
        self.scopes.get(m).and_then(|s| s.get(name)).cloned()
    }

    fn call(&mut self, callee: &ast::Ident, args: &[ast::Arg], span: Span) -> V {
        let name = callee.name.as_str();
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
            return self.call_user(items[0], callee, &vals, span);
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

    fn check_arg_order(&mut self, vals: &[ArgVal]) -> bool {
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
    fn bind(params: &[&str], vals: &[ArgVal]) -> Result<Vec<Option<usize>>, BindError> {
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

    fn report_bind(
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

    fn call_user(&mut self, item: ItemRef, callee: &ast::Ident, vals: &[ArgVal], span: Span) -> V {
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
            self.diagnostics.push(d);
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
        self.call_stack.pop();
        result
    }

    /// The item whose body the outermost frame checks.
    fn definition_of(&self) -> Option<ItemRef> {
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
        let mut frame = Frame {
            module: item.0,
            vars: Vec::new(),
            scopes: Scopes::new(),
            done,
            ret: None,
            ret_ty: ty,
            report,
            skip: done,
            broken: done,
            loops: 0,
            lost: false,
        };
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

    fn construct(&mut self, ty: Type, callee: &ast::Ident, vals: &[ArgVal], span: Span) -> V {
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

    fn call_builtin(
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
    fn lint_positional(&mut self, o: &Overload, slots: &[Option<usize>], vals: &[ArgVal]) {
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

    fn mix_like(&mut self, o: &Overload, a: NodeId, b: NodeId, w: NodeId, span: Span) -> V {
        if o.ret == Type::Material {
            return Some(self.add(Node::Call(Op::MixMaterial, vec![a, b, w]), Type::Material, span));
        }
        let w = self.convert(w, o.ret, span);
        Some(self.add(Node::Call(Op::Mix, vec![a, b, w]), o.ret, span))
    }

    fn call_spline(&mut self, overloads: &[&'static Overload], callee: &ast::Ident, vals: &[ArgVal], span: Span) -> V {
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

    fn report_no_overload(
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

enum BindError {
    TooMany { given: usize, max: usize, at: usize },
    UnknownName(usize),
    Duplicate(usize, usize),
}

/// Whether expression `e` is one the parser could not read (through at
/// most `depth` parentheses).
fn broken(ast: &Ast, e: ExprId, depth: usize) -> bool {
    if depth == 0 {
        return false;
    }
    match &ast.expr(e).kind {
        ExprKind::Error => true,
        ExprKind::Paren(i) => broken(ast, *i, depth - 1),
        _ => false,
    }
}

fn compound(op: AssignOp) -> BinaryOp {
    match op {
        AssignOp::Add => BinaryOp::Add,
        AssignOp::Sub => BinaryOp::Sub,
        AssignOp::Mul => BinaryOp::Mul,
        AssignOp::Div | AssignOp::Assign => BinaryOp::Div,
    }
}

fn binop(op: ast::BinOp) -> BinaryOp {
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

fn ast_symbol(op: BinaryOp) -> &'static str {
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

fn constructor_type(name: &str) -> Option<Type> {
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

/// The type of a swizzle of `len` components of a `base`.
fn swizzle_type(base: Type, len: usize) -> Type {
    if base == Type::Color && len == 3 { Type::Color } else { Type::vec_of(len).unwrap_or(Type::Float) }
}

impl Checker<'_> {
    fn parse_swizzle(&mut self, base: Type, field: &ast::Ident) -> Option<Swizzle> {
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

/// The closest candidate by edit distance, if close enough to be a typo.
pub(crate) use shade_diag::did_you_mean;
