//! Name resolution over the syntax trees: what every identifier refers
//! to, where each variable is visible. It follows the checker's rules
//! (variables, then globals, `PI` and wrap modes; calls: constructors,
//! then functions defined or imported, then built-ins) without checking
//! types, so it works on broken files too.

use std::collections::HashMap;

use shade_diag::{FileId, Span};
use shade_ir::{Global, Wrap, builtins};
use shade_syntax::ast::{Arg, Ast, ExprId, ExprKind, Function, Item, Stmt, StmtKind, TypeName};

use crate::analysis::{File, ItemLoc, visible_items};

/// What a name refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Def {
    Item(ItemLoc),
    /// The `k`th parameter of a function or surface.
    Param(ItemLoc, usize),
    /// A local variable, by the span of its name where it is declared.
    Var(Span),
    Global(Global),
    Builtin(&'static str),
    Constructor(TypeName),
    Wrap(Wrap),
    Pi,
    /// An imported file (from its `import` string).
    File(FileId),
}

/// One use or definition of a name.
#[derive(Clone, Debug)]
pub struct Occurrence {
    pub span: Span,
    pub def: Def,
    /// The name at its definition (not a use).
    pub declaration: bool,
}

/// A local variable.
#[derive(Clone, Debug)]
pub struct VarInfo {
    pub name: String,
    pub ty: TypeName,
    pub item: ItemLoc,
}

/// A name visible in a byte range of a file.
#[derive(Clone, Debug)]
pub struct Visible {
    pub from: u32,
    pub to: u32,
    pub name: String,
    pub def: Def,
}

#[derive(Default)]
pub struct Index {
    /// By file: every occurrence, sorted by position.
    pub occurrences: Vec<Vec<Occurrence>>,
    /// By file: what each `Name` expression and call refers to.
    pub expr_defs: Vec<HashMap<ExprId, Def>>,
    /// By file: parameters and variables with where they are visible.
    pub visible: Vec<Vec<Visible>>,
    pub vars: HashMap<Span, VarInfo>,
}

impl Index {
    pub fn build(files: &[File]) -> Index {
        let mut index = Index::default();
        for (i, file) in files.iter().enumerate() {
            let id = FileId(i as u32);
            let items: HashMap<String, ItemLoc> = {
                let mut map = HashMap::new();
                for (name, loc) in visible_items(files, id) {
                    map.entry(name).or_insert(loc);
                }
                map
            };
            let mut w = Walker {
                ast: &file.ast,
                items: &items,
                scopes: Vec::new(),
                occurrences: Vec::new(),
                expr_defs: HashMap::new(),
                visible: Vec::new(),
                vars: &mut index.vars,
                item: ItemLoc { file: id, item: 0 },
                files,
            };
            for &(span, target) in &file.imports {
                if let Some(t) = target {
                    w.occurrences.push(Occurrence { span, def: Def::File(t), declaration: false });
                }
            }
            for (k, item) in file.ast.items.iter().enumerate() {
                if let Item::Surface(f) | Item::Function(f) = item {
                    w.item = ItemLoc { file: id, item: k };
                    w.function(f);
                }
            }
            let mut occ = w.occurrences;
            occ.sort_by_key(|o| (o.span.start, o.span.end));
            let (expr_defs, visible) = (w.expr_defs, w.visible);
            index.occurrences.push(occ);
            index.expr_defs.push(expr_defs);
            index.visible.push(visible);
        }
        index
    }

    /// The innermost occurrence at a byte offset (touching its end counts).
    pub fn at(&self, file: FileId, offset: usize) -> Option<&Occurrence> {
        let occ = self.occurrences.get(file.0 as usize)?;
        let offset = offset as u32;
        occ.iter()
            .filter(|o| o.span.start <= offset && offset <= o.span.end)
            .min_by_key(|o| (o.span.end - o.span.start, u32::MAX - o.span.start))
    }

    /// Names visible at an offset, innermost first.
    pub fn visible_at(&self, file: FileId, offset: usize) -> Vec<&Visible> {
        let offset = offset as u32;
        let mut out: Vec<&Visible> = self
            .visible
            .get(file.0 as usize)
            .map(|v| v.iter().filter(|v| v.from <= offset && offset <= v.to).collect())
            .unwrap_or_default();
        out.sort_by_key(|v| std::cmp::Reverse(v.from));
        let mut seen = Vec::new();
        out.retain(|v| {
            if seen.contains(&v.name) {
                false
            } else {
                seen.push(v.name.clone());
                true
            }
        });
        out
    }
}

struct Walker<'a> {
    ast: &'a Ast,
    items: &'a HashMap<String, ItemLoc>,
    /// Names in scope, innermost last, with the offset where each scope ends.
    scopes: Vec<(u32, Vec<(String, Def)>)>,
    occurrences: Vec<Occurrence>,
    expr_defs: HashMap<ExprId, Def>,
    visible: Vec<Visible>,
    vars: &'a mut HashMap<Span, VarInfo>,
    item: ItemLoc,
    files: &'a [File],
}

impl Walker<'_> {
    fn function(&mut self, f: &Function) {
        self.occurrences.push(Occurrence { span: f.name.span, def: Def::Item(self.item), declaration: true });
        self.scopes.push((f.body.span.end, Vec::new()));
        for (k, p) in f.params.iter().enumerate() {
            if let Some(d) = p.default {
                self.expr(d);
            }
            let def = Def::Param(self.item, k);
            self.occurrences.push(Occurrence { span: p.name.span, def, declaration: true });
            self.bind(&p.name.name, def, p.span.end);
        }
        for s in &f.body.stmts {
            self.stmt(s);
        }
        self.scopes.pop();
    }

    fn bind(&mut self, name: &str, def: Def, from: u32) {
        let Some((to, scope)) = self.scopes.last_mut() else { return };
        scope.push((name.to_string(), def));
        self.visible.push(Visible { from, to: *to, name: name.to_string(), def });
    }

    fn lookup(&self, name: &str) -> Option<Def> {
        for (_, scope) in self.scopes.iter().rev() {
            if let Some((_, d)) = scope.iter().rev().find(|(n, _)| n == name) {
                return Some(*d);
            }
        }
        None
    }

    fn stmt(&mut self, s: &Stmt) {
        match &s.kind {
            StmtKind::Decl { ty, name, init } => {
                if let Some(e) = init {
                    self.expr(*e);
                }
                let def = Def::Var(name.span);
                self.vars.insert(name.span, VarInfo { name: name.name.clone(), ty: ty.name, item: self.item });
                self.occurrences.push(Occurrence { span: name.span, def, declaration: true });
                self.bind(&name.name, def, s.span.end);
            }
            StmtKind::Assign { target, value, .. } => {
                self.expr(*value);
                self.expr(*target);
            }
            StmtKind::If { cond, then_branch, else_branch } => {
                self.expr(*cond);
                self.scoped(then_branch);
                if let Some(e) = else_branch {
                    self.scoped(e);
                }
            }
            StmtKind::Return(e) => {
                if let Some(e) = e {
                    self.expr(*e);
                }
            }
            StmtKind::Block(b) => {
                self.scopes.push((b.span.end, Vec::new()));
                for s in &b.stmts {
                    self.stmt(s);
                }
                self.scopes.pop();
            }
            StmtKind::For { init, cond, step, body } => {
                self.scopes.push((s.span.end, Vec::new()));
                self.stmt(init);
                self.expr(*cond);
                self.stmt(step);
                self.scoped(body);
                self.scopes.pop();
            }
            StmtKind::Expr(e) => self.expr(*e),
            StmtKind::Break | StmtKind::Continue | StmtKind::Error => {}
        }
    }

    /// A branch of an `if`: a scope of its own even without braces.
    fn scoped(&mut self, s: &Stmt) {
        self.scopes.push((s.span.end, Vec::new()));
        self.stmt(s);
        self.scopes.pop();
    }

    /// Resolves the names of an expression tree (without recursion: trees
    /// may be very deep).
    fn expr(&mut self, root: ExprId) {
        let mut work = vec![root];
        while let Some(id) = work.pop() {
            let Some(e) = self.ast.exprs.get(id.0 as usize) else { continue };
            match &e.kind {
                ExprKind::Int(_) | ExprKind::Float(_) | ExprKind::Str(_) | ExprKind::Bool(_) | ExprKind::Error => {}
                ExprKind::Name(n) => {
                    let def = self.lookup(&n.name).or_else(|| name_def(&n.name));
                    if let Some(def) = def {
                        self.occurrences.push(Occurrence { span: n.span, def, declaration: false });
                        self.expr_defs.insert(id, def);
                    }
                }
                ExprKind::Unary(_, a) | ExprKind::Paren(a) => work.push(*a),
                ExprKind::Field { base, .. } => work.push(*base),
                ExprKind::Binary(_, a, b) => {
                    work.push(*a);
                    work.push(*b);
                }
                ExprKind::Ternary { cond, then_expr, else_expr } => {
                    work.extend([*cond, *then_expr, *else_expr]);
                }
                ExprKind::Call { callee, args } => {
                    let def = self.callee(&callee.name);
                    if let Some(def) = def {
                        self.occurrences.push(Occurrence { span: callee.span, def, declaration: false });
                        self.expr_defs.insert(id, def);
                    }
                    self.args(def, args, &mut work);
                }
                ExprKind::Method { receiver, args, .. } => {
                    work.push(*receiver);
                    self.args(None, args, &mut work);
                }
            }
        }
    }

    fn args(&mut self, callee: Option<Def>, args: &[Arg], work: &mut Vec<ExprId>) {
        for a in args {
            work.push(a.value);
            let (Some(name), Some(Def::Item(loc))) = (&a.name, callee) else { continue };
            let f = match self.files.get(loc.file.0 as usize).and_then(|f| f.ast.items.get(loc.item)) {
                Some(Item::Surface(f) | Item::Function(f)) => f,
                _ => continue,
            };
            if let Some(k) = f.params.iter().position(|p| p.name.name == name.name) {
                self.occurrences.push(Occurrence { span: name.span, def: Def::Param(loc, k), declaration: false });
            }
        }
    }

    fn callee(&self, name: &str) -> Option<Def> {
        if let Some(t) = constructor(name) {
            return Some(Def::Constructor(t));
        }
        if let Some(loc) = self.items.get(name) {
            return Some(Def::Item(*loc));
        }
        builtins::overloads(name).first().map(|o| Def::Builtin(o.name))
    }
}

/// A name that is not a variable: a global, `PI` or a wrap mode.
pub fn name_def(name: &str) -> Option<Def> {
    if let Some(g) = Global::from_name(name) {
        return Some(Def::Global(g));
    }
    if name == "PI" {
        return Some(Def::Pi);
    }
    Wrap::from_name(name).map(Def::Wrap)
}

pub fn constructor(name: &str) -> Option<TypeName> {
    Some(match name {
        "float" => TypeName::Float,
        "int" => TypeName::Int,
        "bool" => TypeName::Bool,
        "vec2" => TypeName::Vec2,
        "vec3" => TypeName::Vec3,
        "vec4" => TypeName::Vec4,
        "color" => TypeName::Color,
        _ => return None,
    })
}
