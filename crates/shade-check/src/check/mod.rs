//! Checking function bodies into shade-tree nodes.
//!
//! Bodies are flattened as they are checked: every variable holds the node
//! of its current value, `if`/`else` merges the two branches' values with
//! selects, and `return` records the value under a "done" condition, so the
//! result is a dataflow graph with no control flow. Calls of plain functions
//! and surfaces check the callee's body again with the arguments bound (the
//! callee was already checked on its own, so diagnostics are muted then).

use std::collections::HashMap;

/// The closest candidate by edit distance, if close enough to be a typo.
pub(crate) use shade_diag::did_you_mean;
use shade_diag::{Diagnostic, Span};
use shade_ir::builder::Builder;
use shade_ir::builtins::{self, ArgDefault, Lowering, Overload};
use shade_ir::{BinaryOp, Constant, Global, Node, NodeId, Op, Swizzle, Type, UnaryOp};
use shade_syntax::ast::{self, AssignOp, Ast, ExprId, ExprKind, Function, Item, StmtKind, TypeName};

use crate::codes;
use crate::modules::Module;
use crate::types_help::{conversion_cost, conversion_help};

mod call;
mod expr;
mod overload;
mod stmt;

use call::BindError;
use expr::{broken, compound, swizzle_type};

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
        TypeName::Wrap => Type::Wrap,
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

impl Frame {
    /// The frame of a body (or a default) of module `module` returning
    /// `ret_ty`, with no variables yet; `done` is the constant `false`.
    fn new(module: usize, done: NodeId, ret_ty: Type, report: bool) -> Frame {
        Frame {
            module,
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
        }
    }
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
    /// Whether surfaces instantiated inside the tree expose their constant
    /// parameters as parameters of the tree, named `instance.param`.
    pub expose_nested: bool,
    /// The instance names of the surface calls being inlined, outermost
    /// first: `["a"]` inside `material a = marble(...)`.
    instances: Vec<String>,
    /// The variable a declaration is about to initialise with a call: the
    /// instance name of that call.
    pending_instance: Option<String>,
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
            expose_nested: false,
            instances: Vec::new(),
            pending_instance: None,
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
        // Reported once per tree (`too_large`), muted frame or not.
        self.emit_always(d);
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

    // ----- diagnostics ------------------------------------------------------
    //
    // Every diagnostic of a body goes through one of these three. A body is
    // checked once on its own (reporting) and again at every call, with the
    // arguments bound (muted: the first check said it all).

    /// Reports `d` when the current frame reports; muted inside inlined calls.
    fn emit(&mut self, d: Diagnostic) {
        if self.reporting() {
            self.diagnostics.push(d);
        }
    }

    /// Reports `d` even inside an inlined call, for what appears only once
    /// arguments are bound (a constant that overflows, a loop past its
    /// limit, a tree too large); there it also points at the outermost call.
    /// Repeats are removed when the file's diagnostics are sorted.
    fn emit_bound(&mut self, d: Diagnostic) {
        let d = match self.call_stack.first() {
            Some((_, call)) if !self.reporting() => d.with_secondary(*call, "in this call"),
            _ => d,
        };
        self.diagnostics.push(d);
    }

    /// Reports `d` unconditionally: for checks that decide themselves when
    /// to report (a definition's parameters, checked once with `report`;
    /// a recursion cycle, reported while checking its first member).
    fn emit_always(&mut self, d: Diagnostic) {
        self.diagnostics.push(d);
    }

    fn frame(&mut self) -> &mut Frame {
        self.frames.last_mut().expect("a frame is pushed while checking a body")
    }

    // ----- nodes -----------------------------------------------------------

    fn add(&mut self, node: Node, ty: Type, span: Span) -> NodeId {
        let (id, err) = self.b.add(node, ty, span);
        if let Some(err) = err {
            let d = Diagnostic::error(codes::NON_FINITE_CONSTANT, err.message())
                .with_primary(span, "this evaluates to infinity, NaN or an overflow")
                .with_note("WGSL rejects constants that are not finite, so shadec does too");
            self.emit_bound(d);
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
}
