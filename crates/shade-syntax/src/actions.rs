//! Node construction for the grammar's actions (`grammar/shade.lalrpop`).
//!
//! Each helper takes the pieces an alternative matched and the byte offsets
//! `l..r` of the whole alternative, and either returns the node or, for
//! expressions, pushes it into the arena and returns its [`ExprId`]. Items are
//! pushed into [`Ast::items`] directly.

#![allow(clippy::too_many_arguments)]

use lalrpop_util::ErrorRecovery;
use shade_diag::{Diagnostic, FileId, Span};

use crate::ast::{
    Arg, AssignOp, Ast, BinOp, Block, ExprId, ExprKind, Function, Ident, Import, Item, Meta, MetaEntry, MetaValue,
    MetaValueKind, Param, Stmt, StmtKind, TypeName, TypeRef, UnOp,
};
use crate::lexer::{LexError, Token};

/// The errors the parser recovered from.
pub type Errors<'s> = Vec<ErrorRecovery<usize, Token<'s>, LexError>>;

fn sp(file: FileId, l: usize, r: usize) -> Span {
    Span::new(file, l..r.max(l))
}

// ---------------------------------------------------------------- items

pub fn import(ast: &mut Ast, file: FileId, path: String, pl: usize, pr: usize, l: usize, r: usize) {
    ast.items.push(Item::Import(Import { path, path_span: sp(file, pl, pr), span: sp(file, l, r) }));
}

/// `import "path"` without its `;`: the import is kept, the error reported.
pub fn import_without_semicolon<'s>(
    ast: &mut Ast,
    file: FileId,
    errors: &mut Errors<'s>,
    e: ErrorRecovery<usize, Token<'s>, LexError>,
    path: String,
    pl: usize,
    pr: usize,
    l: usize,
) {
    errors.push(e);
    import(ast, file, path, pl, pr, l, pr);
}

/// An item the parser could not read, up to a `;` or a block.
pub fn error_item<'s>(errors: &mut Errors<'s>, e: ErrorRecovery<usize, Token<'s>, LexError>) {
    errors.push(e);
}

pub fn surface(ast: &mut Ast, file: FileId, name: Ident, params: Vec<Param>, body: Block, l: usize, r: usize) {
    let f = Function { docs: Vec::new(), ret: None, name, params, body, span: sp(file, l, r) };
    ast.items.push(Item::Surface(f));
}

pub fn function(
    ast: &mut Ast,
    file: FileId,
    ret: TypeRef,
    name: Ident,
    params: Vec<Param>,
    body: Block,
    l: usize,
    r: usize,
) {
    let f = Function { docs: Vec::new(), ret: Some(ret), name, params, body, span: sp(file, l, r) };
    ast.items.push(Item::Function(f));
}

pub fn param(
    file: FileId,
    ty: TypeRef,
    name: Ident,
    default: Option<ExprId>,
    meta: Option<Meta>,
    l: usize,
    r: usize,
) -> Param {
    Param { docs: Vec::new(), ty, name, default, meta, span: sp(file, l, r) }
}

// ---------------------------------------------------------------- metadata

pub fn meta(file: FileId, entries: Vec<MetaEntry>, l: usize, r: usize) -> Meta {
    Meta { entries, span: sp(file, l, r) }
}

pub fn meta_entry(file: FileId, key: Ident, value: MetaValue, l: usize, r: usize) -> MetaEntry {
    MetaEntry { key, value, span: sp(file, l, r) }
}

pub fn meta_value(file: FileId, kind: MetaValueKind, l: usize, r: usize) -> MetaValue {
    MetaValue { kind, span: sp(file, l, r) }
}

/// `-1`, `-0.5`: a negative number literal.
pub fn meta_negative(file: FileId, digits: &str, l: usize, r: usize) -> MetaValue {
    meta_value(file, MetaValueKind::Number(format!("-{digits}")), l, r)
}

/// A metadata value the parser recovered from.
pub fn meta_error<'s>(
    file: FileId,
    errors: &mut Errors<'s>,
    e: ErrorRecovery<usize, Token<'s>, LexError>,
    l: usize,
    r: usize,
) -> MetaValue {
    errors.push(e);
    meta_value(file, MetaValueKind::Error, l, r)
}

// ---------------------------------------------------------------- statements

pub fn block(file: FileId, stmts: Vec<Stmt>, l: usize, r: usize) -> Block {
    Block { stmts, span: sp(file, l, r) }
}

/// `{ stmts <error> }`: the unreadable tail becomes a [`StmtKind::Error`].
pub fn block_with_error<'s>(
    file: FileId,
    errors: &mut Errors<'s>,
    mut stmts: Vec<Stmt>,
    e: ErrorRecovery<usize, Token<'s>, LexError>,
    el: usize,
    er: usize,
    l: usize,
    r: usize,
) -> Block {
    errors.push(e);
    stmts.push(Stmt { kind: StmtKind::Error, span: sp(file, el, er) });
    Block { stmts, span: sp(file, l, r) }
}

pub fn if_stmt(file: FileId, cond: ExprId, then: Stmt, els: Option<Stmt>, l: usize, r: usize) -> Stmt {
    let kind = StmtKind::If { cond, then_branch: Box::new(then), else_branch: els.map(Box::new) };
    Stmt { kind, span: sp(file, l, r) }
}

pub fn decl(file: FileId, ty: TypeRef, name: Ident, init: Option<ExprId>, l: usize, r: usize) -> Stmt {
    Stmt { kind: StmtKind::Decl { ty, name, init }, span: sp(file, l, r) }
}

pub fn assign(file: FileId, target: ExprId, op: AssignOp, value: ExprId, l: usize, r: usize) -> Stmt {
    Stmt { kind: StmtKind::Assign { target, op, value }, span: sp(file, l, r) }
}

pub fn return_stmt(file: FileId, value: Option<ExprId>, l: usize, r: usize) -> Stmt {
    Stmt { kind: StmtKind::Return(value), span: sp(file, l, r) }
}

pub fn block_stmt(b: Block) -> Stmt {
    Stmt { span: b.span, kind: StmtKind::Block(b) }
}

/// `e;`; a statement that is nothing but an unreadable expression is a
/// [`StmtKind::Error`].
pub fn expr_stmt(ast: &Ast, file: FileId, e: ExprId, l: usize, r: usize) -> Stmt {
    let kind = match ast.expr(e).kind {
        ExprKind::Error => StmtKind::Error,
        _ => StmtKind::Expr(e),
    };
    Stmt { kind, span: sp(file, l, r) }
}

/// `<error> { ... }`: a statement the parser could not read, up to a block.
pub fn error_stmt<'s>(
    file: FileId,
    errors: &mut Errors<'s>,
    e: ErrorRecovery<usize, Token<'s>, LexError>,
    l: usize,
    r: usize,
) -> Stmt {
    errors.push(e);
    Stmt { kind: StmtKind::Error, span: sp(file, l, r) }
}

// ---------------------------------------------------------------- expressions

pub fn ternary(ast: &mut Ast, file: FileId, cond: ExprId, then: ExprId, els: ExprId, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Ternary { cond, then_expr: then, else_expr: els }, sp(file, l, r))
}

pub fn binary(ast: &mut Ast, file: FileId, op: BinOp, lhs: ExprId, rhs: ExprId, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Binary(op, lhs, rhs), sp(file, l, r))
}

pub fn unary(ast: &mut Ast, file: FileId, op: UnOp, e: ExprId, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Unary(op, e), sp(file, l, r))
}

/// `ops` (each with its start) applied to `e`, the last one innermost:
/// each node spans from its operator to the end of the operand `r`.
pub fn prefixed(ast: &mut Ast, file: FileId, ops: Vec<(usize, UnOp)>, e: ExprId, r: usize) -> ExprId {
    ops.into_iter().rev().fold(e, |e, (l, op)| unary(ast, file, op, e, l, r))
}

pub fn method(
    ast: &mut Ast,
    file: FileId,
    receiver: ExprId,
    method: Ident,
    args: Vec<Arg>,
    l: usize,
    r: usize,
) -> ExprId {
    ast.push(ExprKind::Method { receiver, method, args }, sp(file, l, r))
}

pub fn field(ast: &mut Ast, file: FileId, base: ExprId, field: Ident, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Field { base, field }, sp(file, l, r))
}

pub fn int(ast: &mut Ast, file: FileId, s: &str, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Int(s.to_string()), sp(file, l, r))
}

pub fn float(ast: &mut Ast, file: FileId, s: &str, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Float(s.to_string()), sp(file, l, r))
}

pub fn string(ast: &mut Ast, file: FileId, s: String, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Str(s), sp(file, l, r))
}

pub fn boolean(ast: &mut Ast, file: FileId, b: bool, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Bool(b), sp(file, l, r))
}

/// An expression whose error is already reported (by the lexer).
pub fn error_expr(ast: &mut Ast, file: FileId, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Error, sp(file, l, r))
}

/// An expression the parser recovered from.
pub fn recovered_expr<'s>(
    ast: &mut Ast,
    file: FileId,
    errors: &mut Errors<'s>,
    e: ErrorRecovery<usize, Token<'s>, LexError>,
    l: usize,
    r: usize,
) -> ExprId {
    errors.push(e);
    ast.push(ExprKind::Error, sp(file, l, r))
}

pub fn name(ast: &mut Ast, n: Ident) -> ExprId {
    let span = n.span;
    ast.push(ExprKind::Name(n), span)
}

pub fn call(ast: &mut Ast, file: FileId, callee: Ident, args: Vec<Arg>, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Call { callee, args }, sp(file, l, r))
}

/// `color(1, 0, 0)`: a call whose callee is the type's name.
pub fn constructor(ast: &mut Ast, file: FileId, ty: TypeRef, args: Vec<Arg>, l: usize, r: usize) -> ExprId {
    let callee = Ident { name: ty.name.as_str().to_string(), span: ty.span };
    ast.push(ExprKind::Call { callee, args }, sp(file, l, r))
}

pub fn paren(ast: &mut Ast, file: FileId, e: ExprId, l: usize, r: usize) -> ExprId {
    ast.push(ExprKind::Paren(e), sp(file, l, r))
}

pub fn arg(file: FileId, name: Option<Ident>, value: ExprId, l: usize, r: usize) -> Arg {
    Arg { name, value, span: sp(file, l, r) }
}

// ---------------------------------------------------------------- pieces

pub fn ident(file: FileId, s: &str, l: usize, r: usize) -> Ident {
    Ident { name: s.to_string(), span: sp(file, l, r) }
}

pub fn type_ref(file: FileId, t: TypeName, l: usize, r: usize) -> TypeRef {
    TypeRef { name: t, span: sp(file, l, r) }
}

// ---------------------------------------------------------------- loops

/// `name(...) { ... }`: a function without its return type.
pub fn function_without_type(ast: &mut Ast, name: Ident) {
    ast.pending.push(
        Diagnostic::error(crate::UNEXPECTED_TOKEN, format!("expected an item, found identifier `{}`", name.name))
            .with_primary(name.span, "expected an item")
            .with_help(format!("a function starts with its return type: `float {}(...)`", name.name)),
    );
}

/// `for (init; cond; step) body`.
pub fn for_stmt(file: FileId, head: (Stmt, ExprId, Stmt), body: Stmt, l: usize, r: usize) -> Stmt {
    let (init, cond, step) = head;
    let kind = StmtKind::For { init: Box::new(init), cond, step: Box::new(step), body: Box::new(body) };
    Stmt { kind, span: sp(file, l, r) }
}

/// `i++` or `i--` in a `for` step: `i += 1` or `i -= 1`.
pub fn increment(ast: &mut Ast, file: FileId, target: ExprId, op: AssignOp, l: usize, r: usize) -> Stmt {
    let one = ast.push(ExprKind::Int("1".to_string()), sp(file, r.saturating_sub(1).max(l), r));
    assign(file, target, op, one, l, r)
}

pub fn break_stmt(file: FileId, l: usize, r: usize) -> Stmt {
    Stmt { kind: StmtKind::Break, span: sp(file, l, r) }
}

pub fn continue_stmt(file: FileId, l: usize, r: usize) -> Stmt {
    Stmt { kind: StmtKind::Continue, span: sp(file, l, r) }
}

fn loop_not_supported(ast: &mut Ast, span: Span, what: &str) {
    ast.pending.push(
        Diagnostic::error(crate::UNSUPPORTED_LOOP, format!("`{what}` loops are not supported"))
            .with_primary(span, "not supported: use a bounded `for`")
            .with_note("a shade tree has no control flow: loops are unrolled when the shader is checked")
            .with_help("write `for (int i = 0; i < 8; i += 1) { ... }` with a bound known when checking"),
    );
}

/// `while (cond)`: one error; the statement after it (the body) is read
/// and checked as a statement of its own.
pub fn while_header(ast: &mut Ast, file: FileId, l: usize, kw_r: usize) -> Stmt {
    loop_not_supported(ast, sp(file, l, kw_r), "while");
    Stmt { kind: StmtKind::Error, span: sp(file, l, kw_r) }
}

/// `do`: one error; the body follows, then `while (cond);`.
pub fn do_keyword(ast: &mut Ast, file: FileId, l: usize, r: usize) -> Stmt {
    loop_not_supported(ast, sp(file, l, r), "do ... while");
    ast.open_do += 1;
    Stmt { kind: StmtKind::Error, span: sp(file, l, r) }
}

/// `while (cond);`: the tail of a `do` loop (already reported), or a
/// `while` loop with an empty body.
pub fn while_tail(ast: &mut Ast, file: FileId, l: usize, kw_r: usize, r: usize) -> Stmt {
    if ast.open_do > 0 {
        ast.open_do -= 1;
    } else {
        loop_not_supported(ast, sp(file, l, kw_r), "while");
    }
    Stmt { kind: StmtKind::Error, span: sp(file, l, r) }
}

// ---------------------------------------------------------------- type names of other languages

/// The shade type a type name of another shading language means, with what
/// to say about it.
pub fn foreign_type(name: &str) -> (Option<TypeName>, &'static str) {
    let t = match name {
        "point" | "normal" | "vector" | "float3" | "vec3f" | "vec3d" | "dvec3" | "double3" | "half3" | "Vec3"
        | "Vector3" => (Some(TypeName::Vec3), "points, normals and directions are all `vec3` in shade"),
        "float2" | "vec2f" | "half2" | "double2" | "point2" | "Vec2" => (Some(TypeName::Vec2), "2-vectors are `vec2`"),
        "float4" | "vec4f" | "half4" | "double4" | "Vec4" => (Some(TypeName::Vec4), "4-vectors are `vec4`"),
        "half" | "double" | "real" | "f32" | "f64" | "scalar" | "Float" => {
            (Some(TypeName::Float), "shade has one float type: `float` (f32 on the GPU)")
        }
        "color3" | "color3f" | "rgb" | "Color" | "colour" | "RGB" => {
            (Some(TypeName::Color), "colours are `color` (linear RGB)")
        }
        "uint" | "i32" | "u32" | "long" | "short" | "integer" => {
            (Some(TypeName::Int), "integers are `int` (32-bit, signed)")
        }
        "boolean" | "Bool" => (Some(TypeName::Bool), "truth values are `bool`"),
        "closure" | "bsdf" | "shader" => (Some(TypeName::Material), "a BSDF is a `material` in shade"),
        "string" => (None, "there is no string type: a texture file is a `texture`, written as a string literal"),
        "matrix" | "mat3" | "mat4" | "float3x3" | "float4x4" => {
            (None, "there is no matrix type: use `vec3` columns, or `project` for a projector's matrix")
        }
        "void" => (None, "every function returns a value: give it the type of what it returns"),
        _ => return (did_you_mean_type(name), ""),
    };
    t
}

fn did_you_mean_type(name: &str) -> Option<TypeName> {
    const ALL: [TypeName; 9] = [
        TypeName::Bool,
        TypeName::Int,
        TypeName::Float,
        TypeName::Vec2,
        TypeName::Vec3,
        TypeName::Vec4,
        TypeName::Color,
        TypeName::Texture,
        TypeName::Material,
    ];
    let best = shade_diag::did_you_mean(name, ALL.iter().map(|t| t.as_str()))?;
    ALL.into_iter().find(|t| t.as_str() == best)
}

/// A type written as a name that is not a shade type (`point`, `half`,
/// `flaot`): one error saying what to write, and the type it most likely
/// means (`float` when nothing fits) so that checking goes on.
pub fn foreign_type_ref(ast: &mut Ast, name: Ident) -> TypeRef {
    if name.name == "wrap" {
        return TypeRef { name: TypeName::Wrap, span: name.span };
    }
    let (ty, why) = foreign_type(&name.name);
    let mut d = Diagnostic::error(crate::UNKNOWN_TYPE, format!("unknown type `{}`", name.name))
        .with_primary(name.span, "not a type of shade");
    d = match ty {
        Some(t) => d.with_help(format!("use `{}`", t.as_str())),
        None => d.with_help("the types are bool, int, float, vec2, vec3, vec4, color, texture and material"),
    };
    if !why.is_empty() {
        d = d.with_note(why);
    }
    ast.pending.push(d);
    TypeRef { name: ty.unwrap_or(TypeName::Float), span: name.span }
}
