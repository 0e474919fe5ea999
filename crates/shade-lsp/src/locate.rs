//! What is at a byte offset: the innermost expression, the call being
//! written, whether the cursor is in an import string or after a dot.
//! The call context comes from tokens, not the tree, so it works while the
//! call is still incomplete.

use shade_diag::FileId;
use shade_syntax::ast::{Ast, ExprId, ExprKind};
use shade_syntax::lexer::{self, Token};

/// The smallest expression whose span holds `offset` (ends included).
pub fn innermost_expr(ast: &Ast, offset: usize) -> Option<ExprId> {
    let offset = offset as u32;
    ast.exprs
        .iter()
        .enumerate()
        .filter(|(_, e)| !matches!(e.kind, ExprKind::Error) && e.span.start <= offset && offset <= e.span.end)
        .min_by_key(|(i, e)| (e.span.end - e.span.start, u32::MAX - *i as u32))
        .map(|(i, _)| ExprId(i as u32))
}

/// The call whose argument list holds the cursor.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CallContext {
    /// The function's name (a type's name for a constructor).
    pub callee: String,
    /// `e.name(...)`.
    pub method: bool,
    /// Index of the argument being written, counting from 0.
    pub active: usize,
    /// Its name, when it is written `name: ...`.
    pub named: Option<String>,
    /// The names of the named arguments written so far.
    pub given: Vec<String>,
}

fn tokens(text: &str) -> Vec<(usize, Token<'_>, usize)> {
    lexer::tokenize(FileId(0), text).0
}

pub fn call_at(text: &str, offset: usize) -> Option<CallContext> {
    let offset = floor(text, offset);
    let toks = tokens(&text[..offset]);
    let mut depth = 0usize;
    let mut commas = 0usize;
    let mut named: Option<String> = None;
    let mut given = Vec::new();
    let mut seen_comma = false;
    for i in (0..toks.len()).rev() {
        match &toks[i].1 {
            Token::RParen => depth += 1,
            Token::LParen if depth > 0 => depth -= 1,
            Token::LParen => {
                let (callee, method) = match toks.get(i.wrapping_sub(1)).map(|t| &t.1) {
                    Some(Token::Ident(name)) => {
                        let method = matches!(toks.get(i.wrapping_sub(2)).map(|t| &t.1), Some(Token::Dot));
                        (name.to_string(), method)
                    }
                    Some(Token::Type(t)) => (t.as_str().to_string(), false),
                    _ => {
                        // A parenthesized expression: look further out.
                        commas = 0;
                        named = None;
                        given.clear();
                        seen_comma = false;
                        continue;
                    }
                };
                given.reverse();
                return Some(CallContext { callee, method, active: commas, named, given });
            }
            Token::Semi | Token::LBrace | Token::RBrace if depth == 0 => return None,
            Token::Comma if depth == 0 => {
                commas += 1;
                seen_comma = true;
            }
            Token::Colon if depth == 0 => {
                if let Some((_, Token::Ident(name), _)) = toks.get(i.wrapping_sub(1)) {
                    let before = toks.get(i.wrapping_sub(2)).map(|t| &t.1);
                    if matches!(before, Some(Token::LParen | Token::Comma)) {
                        if seen_comma {
                            given.push(name.to_string());
                        } else {
                            named = Some(name.to_string());
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// Where the cursor is, for completion.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Place {
    /// Inside the string of an `import`: the text from the opening quote to
    /// the cursor, and the byte offset just after the quote.
    ImportPath { typed: String, start: usize },
    /// After `e.`: a swizzle or a method.
    Member,
    /// Anywhere else: the identifier written so far before the cursor.
    Code { prefix: String },
    /// In a comment or another string: nothing to complete.
    Nothing,
}

pub fn place_at(text: &str, offset: usize) -> Place {
    let offset = floor(text, offset);
    let toks = tokens(text);
    let mut prev: Option<&Token> = None;
    for (start, tok, end) in &toks {
        if *start >= offset {
            break;
        }
        if offset <= *end {
            match tok {
                Token::Str(_) if offset > *start => {
                    let closed = *end - *start >= 2 && text[..*end].ends_with('"');
                    if offset == *end && closed {
                        return Place::Nothing;
                    }
                    if matches!(prev, Some(Token::Import)) {
                        return Place::ImportPath { typed: text[start + 1..offset].to_string(), start: start + 1 };
                    }
                    return Place::Nothing;
                }
                Token::OuterDoc(_) | Token::InnerDoc(_) => return Place::Nothing,
                t if matches!(t, Token::Ident(_) | Token::Type(_)) || t.is_keyword() => {
                    if matches!(prev, Some(Token::Dot)) {
                        return Place::Member;
                    }
                    return Place::Code { prefix: text[*start..offset].to_string() };
                }
                Token::Dot if offset == *end => return Place::Member,
                _ => {}
            }
        }
        prev = Some(tok);
    }
    if in_comment(text, offset) {
        return Place::Nothing;
    }
    Place::Code { prefix: String::new() }
}

/// Whether `offset` is inside a `//` or `/* */` comment.
pub fn in_comment(text: &str, offset: usize) -> bool {
    comments(text).iter().any(|&(s, e)| s < offset && offset <= e)
}

/// Byte ranges of the comments of a text (not doc comments, which are
/// tokens): whatever the lexer skips that starts with `//` or `/*`.
pub fn comments(text: &str) -> Vec<(usize, usize)> {
    let toks = tokens(text);
    let mut out = Vec::new();
    let mut pos = 0;
    let mut gaps: Vec<(usize, usize)> = Vec::new();
    for (s, _, e) in &toks {
        if *s > pos {
            gaps.push((pos, *s));
        }
        pos = pos.max(*e);
    }
    gaps.push((pos, text.len()));
    for (s, e) in gaps {
        let gap = &text[s..e];
        let mut i = 0;
        while i < gap.len() {
            let rest = &gap[i..];
            if rest.starts_with("//") {
                let len = rest.find('\n').unwrap_or(rest.len());
                out.push((s + i, s + i + len));
                i += len;
            } else if let Some(body) = rest.strip_prefix("/*") {
                let len = body.find("*/").map_or(rest.len(), |k| k + 4);
                out.push((s + i, s + i + len));
                i += len;
            } else {
                i += rest.chars().next().map_or(1, char::len_utf8);
            }
        }
    }
    out
}

fn floor(text: &str, offset: usize) -> usize {
    let mut o = offset.min(text.len());
    while o > 0 && !text.is_char_boundary(o) {
        o -= 1;
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn call_context_counts_arguments() {
        let t = "float f() { return fbm(P * 2.0, vec3(1, 2), gain: ";
        let c = call_at(t, t.len()).unwrap();
        assert_eq!(c.callee, "fbm");
        assert_eq!(c.active, 2);
        assert_eq!(c.named.as_deref(), Some("gain"));
        let t = "float f() { return fbm(P, octaves: 3, ";
        let c = call_at(t, t.len()).unwrap();
        assert_eq!((c.active, c.given.clone()), (2, vec!["octaves".to_string()]));
        let t = "float f() { return vec3(1, (2";
        assert_eq!(call_at(t, t.len()).unwrap().callee, "vec3");
        assert_eq!(call_at("float f() { x; ", 15), None);
    }

    #[test]
    fn places() {
        let t = "import \"lib/a";
        assert_eq!(place_at(t, t.len()), Place::ImportPath { typed: "lib/a".into(), start: 8 });
        assert_eq!(place_at("x = p.", 6), Place::Member);
        assert_eq!(place_at("x = nois", 8), Place::Code { prefix: "nois".into() });
        assert_eq!(place_at("// nois", 7), Place::Nothing);
        assert_eq!(comments("a /* b */ c // d\n"), vec![(2, 9), (12, 16)]);
    }
}
