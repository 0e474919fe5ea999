//! The syntax tree of one `.shade` file.
//!
//! Expressions live in an arena ([`Ast::exprs`]) and refer to each other by
//! [`ExprId`], so that very deep inputs (a sum of 100,000 terms) are neither
//! built nor dropped recursively. Every node carries its byte [`Span`].

use shade_diag::Span;

/// Handle of an expression in [`Ast::exprs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ExprId(pub u32);

/// A parsed file: its items, its expression arena and its doc comments.
#[derive(Clone, Debug, Default)]
pub struct Ast {
    /// `//!` comments at the top of the file, without the marker.
    pub inner_docs: Vec<String>,
    pub items: Vec<Item>,
    pub exprs: Vec<Expr>,
    /// Diagnostics the grammar's actions found (a type name of another
    /// language, a `while` loop); `parse` moves them into its list.
    pub pending: Vec<shade_diag::Diagnostic>,
    /// `do` keywords whose `while (...);` tail is still to come (that tail
    /// is part of the one error `do` gave).
    pub open_do: usize,
}

impl Ast {
    pub fn expr(&self, id: ExprId) -> &Expr {
        &self.exprs[id.0 as usize]
    }
    /// Appends an expression and returns its handle.
    pub fn push(&mut self, kind: ExprKind, span: Span) -> ExprId {
        self.exprs.push(Expr { kind, span });
        ExprId((self.exprs.len() - 1) as u32)
    }
}

/// A name with its span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum Item {
    Import(Import),
    Surface(Function),
    Function(Function),
}

/// `import "path.shade";`
#[derive(Clone, Debug)]
pub struct Import {
    /// The string's contents, escapes decoded.
    pub path: String,
    /// Span of the string literal.
    pub path_span: Span,
    pub span: Span,
}

/// A type written in the source: `float`, `vec3`, `material`, ...
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TypeName {
    Bool,
    Int,
    Float,
    Vec2,
    Vec3,
    Vec4,
    Color,
    Texture,
    Material,
    /// `wrap`: a wrap mode. Not a keyword (it is also the name of the
    /// texture built-ins' parameter); recognised where a type is expected.
    Wrap,
}

impl TypeName {
    pub fn as_str(self) -> &'static str {
        match self {
            TypeName::Bool => "bool",
            TypeName::Int => "int",
            TypeName::Float => "float",
            TypeName::Vec2 => "vec2",
            TypeName::Vec3 => "vec3",
            TypeName::Vec4 => "vec4",
            TypeName::Color => "color",
            TypeName::Texture => "texture",
            TypeName::Material => "material",
            TypeName::Wrap => "wrap",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TypeRef {
    pub name: TypeName,
    pub span: Span,
}

/// A surface (`surface name(...) { ... }`, returns a material) or a plain
/// function (`float name(...) { ... }`).
#[derive(Clone, Debug)]
pub struct Function {
    /// `///` comments directly before the definition, without the marker.
    pub docs: Vec<String>,
    /// Return type; `None` for a surface (always `material`).
    pub ret: Option<TypeRef>,
    pub name: Ident,
    pub params: Vec<Param>,
    pub body: Block,
    /// The whole definition.
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Param {
    /// `///` comments directly before the parameter, without the marker.
    pub docs: Vec<String>,
    pub ty: TypeRef,
    pub name: Ident,
    pub default: Option<ExprId>,
    /// The `[[ key = value, ... ]]` after the default, if written.
    pub meta: Option<Meta>,
    pub span: Span,
}

/// `[[ key = value, ... ]]`: a parameter's metadata, as written (the
/// checker knows the keys and what each takes).
#[derive(Clone, Debug)]
pub struct Meta {
    pub entries: Vec<MetaEntry>,
    /// From the first `[` to the last `]`.
    pub span: Span,
}

/// `key = value` in [`Meta`].
#[derive(Clone, Debug)]
pub struct MetaEntry {
    pub key: Ident,
    pub value: MetaValue,
    pub span: Span,
}

/// A metadata value: a literal, a name or a list of values.
#[derive(Clone, Debug)]
pub struct MetaValue {
    pub kind: MetaValueKind,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum MetaValueKind {
    /// A number literal as written, with its sign: `-0.5`, `3`, `1e3`.
    Number(String),
    /// A string literal, escapes decoded.
    Str(String),
    Bool(bool),
    /// A name such as `slider` (type keywords too: `color`).
    Name(String),
    /// `[v, ...]`.
    List(Vec<MetaValue>),
    /// A value the parser could not read; its error is already reported.
    Error,
}

#[derive(Clone, Debug)]
pub struct Block {
    pub stmts: Vec<Stmt>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AssignOp {
    Assign,
    Add,
    Sub,
    Mul,
    Div,
}

#[derive(Clone, Debug)]
pub enum StmtKind {
    /// `float x = e;` or `float x;`
    Decl {
        ty: TypeRef,
        name: Ident,
        init: Option<ExprId>,
    },
    /// `x = e;`, `x += e;`, `x.rgb = e;` (target is an expression; the checker
    /// accepts names and swizzles of names).
    Assign {
        target: ExprId,
        op: AssignOp,
        value: ExprId,
    },
    If {
        cond: ExprId,
        then_branch: Box<Stmt>,
        else_branch: Option<Box<Stmt>>,
    },
    Return(Option<ExprId>),
    /// `for (int i = a; cond; i += s) body`: `init` is a declaration and
    /// `step` an assignment (`i++` is read as `i += 1`). The checker unrolls
    /// it.
    For {
        init: Box<Stmt>,
        cond: ExprId,
        step: Box<Stmt>,
        body: Box<Stmt>,
    },
    /// `break;`
    Break,
    /// `continue;`
    Continue,
    Block(Block),
    /// An expression evaluated for nothing (the checker warns).
    Expr(ExprId),
    /// A statement the parser could not read; its error is already reported.
    Error,
}

#[derive(Clone, Debug)]
pub struct Stmt {
    pub kind: StmtKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Rem,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

impl BinOp {
    pub fn as_str(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Rem => "%",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Eq => "==",
            BinOp::Ne => "!=",
            BinOp::And => "&&",
            BinOp::Or => "||",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnOp {
    Neg,
    Plus,
    Not,
}

/// `name: value` or a positional `value`.
#[derive(Clone, Debug)]
pub struct Arg {
    pub name: Option<Ident>,
    pub value: ExprId,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum ExprKind {
    /// An integer literal as written (the checker reports overflow).
    Int(String),
    /// A float literal as written (the checker reports overflow to Inf).
    Float(String),
    /// A string literal, escapes decoded.
    Str(String),
    Bool(bool),
    Name(Ident),
    Unary(UnOp, ExprId),
    Binary(BinOp, ExprId, ExprId),
    Ternary {
        cond: ExprId,
        then_expr: ExprId,
        else_expr: ExprId,
    },
    /// `f(args)`; also constructors such as `color(1, 0, 0)` and `vec3(p)`,
    /// whose callee is the type's name.
    Call {
        callee: Ident,
        args: Vec<Arg>,
    },
    /// `e.name(args)`: a method-style modifier such as `m.normal(n)`.
    Method {
        receiver: ExprId,
        method: Ident,
        args: Vec<Arg>,
    },
    /// `e.xyz`, `c.rgb`: a swizzle or component.
    Field {
        base: ExprId,
        field: Ident,
    },
    /// `(e)`: kept so that spans and pretty-printing stay faithful.
    Paren(ExprId),
    /// An expression the parser could not read; its error is already reported.
    Error,
}

#[derive(Clone, Debug)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}
