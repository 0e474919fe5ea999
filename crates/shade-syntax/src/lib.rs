//! Lexer, parser and syntax tree of `.shade` files.
//!
//! [`parse`] turns a file's text into an [`ast::Ast`] and the diagnostics of
//! lexing and parsing. It never fails and never panics: on errors the tree is
//! partial (unreadable statements and expressions become `Error` nodes) and
//! every problem is a [`Diagnostic`] with a stable code:
//!
//! | code    | problem                                   |
//! |---------|-------------------------------------------|
//! | `E0001` | unknown character                         |
//! | `E0002` | unterminated string literal               |
//! | `E0003` | unterminated block comment                |
//! | `E0004` | invalid escape in a string literal        |
//! | `E0005` | malformed number literal (`1e`, `1e+`)    |
//! | `E0101` | unexpected token                          |
//! | `E0102` | unexpected end of file                    |
//! | `E0103` | extra token                               |
//! | `E0104` | invalid token                             |
//! | `E0105` | statements nested too deeply              |
//! | `E0106` | unknown type name (`point`, `half`, ...)  |
//! | `E0107` | `while` or `do` loop (not supported)      |
//!
//! The grammar is `grammar/shade.lalrpop` at the workspace root.

pub mod ast;
pub mod lexer;

mod actions;
mod parse_errors;
mod recovery;

#[cfg(test)]
mod tests;

lalrpop_util::lalrpop_mod!(
    #[allow(clippy::all, clippy::pedantic, unused_parens, unused_imports, dead_code)]
    grammar,
    "shade.rs"
);

use shade_diag::{Code, Diagnostic, FileId, Span};

use crate::ast::{Ast, Block, Item, Stmt, StmtKind};
use crate::lexer::Token;

pub use crate::parse_errors::{EXTRA_TOKEN, INVALID_TOKEN, UNEXPECTED_EOF, UNEXPECTED_TOKEN};

/// `E0105`: statements (blocks and `if`s) nested more than
/// [`MAX_STATEMENT_DEPTH`] levels deep.
pub const NESTED_TOO_DEEPLY: Code = Code("E0105");

/// `E0106`: a type name that is not a shade type, such as `point`,
/// `normal`, `half` or `float3` (the help says which type to write).
pub const UNKNOWN_TYPE: Code = Code("E0106");

/// `E0107`: a `while` or `do ... while` loop; only bounded `for` loops exist.
pub const UNSUPPORTED_LOOP: Code = Code("E0107");

/// How deeply statements may nest. Statements are owned trees that later
/// passes walk (and drop) recursively, so a function nested deeper loses its
/// body, with an error. Expressions live in an arena and have no such limit.
pub const MAX_STATEMENT_DEPTH: usize = 1000;

/// Parses one file. Always returns a tree, partial when there are errors,
/// and the diagnostics of the lexer and the parser in source order.
///
/// ```
/// use shade_diag::FileId;
///
/// let (ast, errors) = shade_syntax::parse(FileId(0), "surface red() { return emission(color(1, 0, 0)); }");
/// assert!(errors.is_empty());
/// assert_eq!(ast.items.len(), 1);
///
/// // A missing `;` is an error with a span; the tree is still there.
/// let (_, errors) = shade_syntax::parse(FileId(0), "float f() { float x = 1.0 return x; }");
/// assert_eq!(errors.len(), 1);
/// assert!(errors[0].is_error());
/// ```
pub fn parse(file: FileId, text: &str) -> (Ast, Vec<Diagnostic>) {
    let (tokens, mut diagnostics) = lexer::tokenize(file, text);
    let mut ast = Ast::default();

    // Doc comments are not part of the grammar: `//!` goes to the file,
    // `///` to the item that starts with the next token.
    let mut outer_docs = Vec::new();
    let mut stream = Vec::with_capacity(tokens.len());
    for (l, token, r) in tokens {
        match token {
            Token::OuterDoc(text) => outer_docs.push((r, text)),
            Token::InnerDoc(text) => ast.inner_docs.push(text.to_string()),
            token => stream.push((l, token, r)),
        }
    }
    let next_token_start: Vec<Option<usize>> = outer_docs
        .iter()
        .map(|&(end, _)| {
            let i = stream.partition_point(|t| t.0 < end);
            stream.get(i).map(|t| t.0)
        })
        .collect();

    let repaired = recovery::repair_braces(file, stream);
    let stream = repaired.tokens;
    let positions: Vec<(usize, usize)> = stream.iter().map(|&(l, _, r)| (l, r)).collect();
    let mut errors = Vec::new();
    let result = grammar::FileParser::new().parse(
        file,
        &mut ast,
        &mut errors,
        stream.iter().cloned().map(Ok::<_, lexer::LexError>),
    );
    let mut parse_diagnostics: Vec<Diagnostic> =
        errors.into_iter().map(|e| parse_errors::to_diagnostic(file, text, &positions, e.error)).collect();
    if let Err(e) = result {
        let mut d = parse_errors::to_diagnostic(file, text, &positions, e);
        if d.code == UNEXPECTED_EOF {
            for &brace in repaired.unclosed.iter().rev().take(3) {
                d = d.with_secondary(brace, "this `{` is not closed");
            }
        }
        parse_diagnostics.push(d);
    }
    let mut parse_diagnostics =
        recovery::suppress_cascades(parse_diagnostics, &diagnostics, &repaired.synthetic, &stream, text.len());
    let strays = recovery::stray_braces(&repaired.strays, &ast, text, &diagnostics, &mut parse_diagnostics);
    diagnostics.extend(repaired.diagnostics);
    diagnostics.extend(strays);
    diagnostics.extend(parse_diagnostics);
    diagnostics.append(&mut ast.pending);
    ast.open_do = 0;
    limit_nesting(&mut ast, &mut diagnostics);
    diagnostics.sort_by_key(|d| d.primary_span().map_or(0, |s| s.start));

    // Items are in source order; a doc comment goes to the item or the
    // parameter that starts with the next token.
    for (&(_, doc), next) in outer_docs.iter().zip(next_token_start) {
        let Some(start) = next else { continue };
        let i = ast.items.partition_point(|item| item_start(item) < start);
        if let Some(Item::Surface(f) | Item::Function(f)) = ast.items.get_mut(i)
            && f.span.start as usize == start
        {
            f.docs.push(doc.to_string());
            continue;
        }
        if let Some(Item::Surface(f) | Item::Function(f)) = i.checked_sub(1).and_then(|i| ast.items.get_mut(i))
            && let Some(p) = f.params.iter_mut().find(|p| p.span.start as usize == start)
        {
            p.docs.push(doc.to_string());
        }
    }

    (ast, diagnostics)
}

fn item_start(item: &Item) -> usize {
    match item {
        Item::Import(i) => i.span.start as usize,
        Item::Surface(f) | Item::Function(f) => f.span.start as usize,
    }
}

/// Reports functions whose statements nest deeper than
/// [`MAX_STATEMENT_DEPTH`] and empties their bodies, without recursion.
fn limit_nesting(ast: &mut Ast, diagnostics: &mut Vec<Diagnostic>) {
    for item in &mut ast.items {
        let (Item::Surface(f) | Item::Function(f)) = item else { continue };
        let mut work: Vec<(&Stmt, usize)> = f.body.stmts.iter().map(|s| (s, 1)).collect();
        let mut too_deep: Option<Span> = None;
        while let Some((stmt, depth)) = work.pop() {
            if depth > MAX_STATEMENT_DEPTH {
                too_deep = Some(stmt.span);
                break;
            }
            match &stmt.kind {
                StmtKind::Block(b) => work.extend(b.stmts.iter().map(|s| (s, depth + 1))),
                StmtKind::If { then_branch, else_branch, .. } => {
                    work.push((then_branch, depth + 1));
                    work.extend(else_branch.iter().map(|s| (&**s, depth + 1)));
                }
                StmtKind::For { body, .. } => work.push((body, depth + 1)),
                _ => {}
            }
        }
        let Some(span) = too_deep else { continue };
        diagnostics.push(
            Diagnostic::error(NESTED_TOO_DEEPLY, "statements nested too deeply")
                .with_primary(span, format!("more than {MAX_STATEMENT_DEPTH} levels of blocks and `if`s"))
                .with_secondary(f.name.span, "in this function")
                .with_help("split the function, or join conditions with `&&`"),
        );
        let body = std::mem::take(&mut f.body.stmts);
        dismantle(Block { stmts: body, span: f.body.span });
    }
}

/// Drops a block without recursion.
fn dismantle(block: Block) {
    let mut work = block.stmts;
    while let Some(stmt) = work.pop() {
        match stmt.kind {
            StmtKind::Block(b) => work.extend(b.stmts),
            StmtKind::If { then_branch, else_branch, .. } => {
                work.push(*then_branch);
                work.extend(else_branch.map(|s| *s));
            }
            StmtKind::For { body, .. } => work.push(*body),
            _ => {}
        }
    }
}
