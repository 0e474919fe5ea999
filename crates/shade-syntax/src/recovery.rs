//! Error recovery around the parser: brace repair before it, and the
//! suppression of follow-on errors after it.
//!
//! lalrpop's recovery (the `!` alternatives of the grammar) resynchronises at
//! the first token it can accept, which is good at statement level but has two
//! weak spots that these passes cover:
//!
//! - A missing `}` makes every following item part of the block, and a stray
//!   `}` at the top level swallows the next item's header. Items cannot start
//!   inside a block, so before parsing, the start of an item inside a block
//!   (`import "..."`, or `surface NAME (...) {` or `TYPE NAME (...) {`, which
//!   no statement looks like) closes the open blocks, with one diagnostic; a `}` that closes nothing
//!   is dropped, with one diagnostic; and a function header whose `)` is
//!   followed by a statement instead of `{` gets one, with one diagnostic.
//! - An error inside parentheses often gives a second error later in the same
//!   statement. After parsing, only the first parse error between two `;`,
//!   `{` or `}` tokens is kept; an `else` found after an earlier error in the
//!   same block is taken for the `else` of an `if` that error broke; and a
//!   parse error right after a lexing error that dropped text (an unknown
//!   character, an unterminated string or comment) is left out as its
//!   consequence.

use shade_diag::{Diagnostic, FileId, Span};

use crate::ast::{Ast, Item};
use crate::lexer::{Token, UNKNOWN_CHARACTER, UNTERMINATED_BLOCK_COMMENT, UNTERMINATED_STRING};
use crate::parse_errors::{UNEXPECTED_EOF, UNEXPECTED_TOKEN};

type Triple<'s> = (usize, Token<'s>, usize);

/// The token stream after brace repair.
pub struct Repaired<'s> {
    pub tokens: Vec<Triple<'s>>,
    /// One per repair.
    pub diagnostics: Vec<Diagnostic>,
    /// Offsets where `}` (before an item) or `{` (after a function header)
    /// tokens were inserted, zero-width.
    pub synthetic: Vec<usize>,
    /// Spans of the `{` still open at the end of the file.
    pub unclosed: Vec<Span>,
    /// Spans of the `}` that closed nothing, dropped (see [`stray_braces`]).
    pub strays: Vec<Span>,
}

pub fn repair_braces<'s>(file: FileId, tokens: Vec<Triple<'s>>) -> Repaired<'s> {
    // `surface NAME (` and `TYPE NAME (` start function headers.
    let header = |i: usize| {
        matches!(tokens[i].1, Token::Type(_) | Token::Surface)
            && matches!(tokens.get(i + 1), Some((_, Token::Ident(_), _)))
            && matches!(tokens.get(i + 2), Some((_, Token::LParen, _)))
    };
    // For each `(`, the index of its `)`, unless a `{`, `}` or `;` comes
    // first (then the parentheses are broken, and no header ends there).
    let mut closing: Vec<Option<usize>> = vec![None; tokens.len()];
    let mut parens = Vec::new();
    for (j, t) in tokens.iter().enumerate() {
        match t.1 {
            Token::LParen => parens.push(j),
            Token::RParen => {
                if let Some(open) = parens.pop() {
                    closing[open] = Some(j);
                }
            }
            Token::LBrace | Token::RBrace | Token::Semi => parens.clear(),
            _ => {}
        }
    }
    // The index of the token after the parameters of the header at `i`.
    let after_params = |i: usize| closing[i + 2].map(|j| j + 1);
    // What surely starts an item: `import "..."`, or a header followed by
    // `{`. (`vec3 p(1, 2, 3);` is a broken declaration, not an item.)
    let item_start: Vec<bool> = (0..tokens.len())
        .map(|i| match tokens[i].1 {
            Token::Import => matches!(tokens.get(i + 1), Some((_, Token::Str(_), _))),
            _ => header(i) && after_params(i).and_then(|j| tokens.get(j)).is_some_and(|t| matches!(t.1, Token::LBrace)),
        })
        .collect();

    let mut out = Vec::with_capacity(tokens.len());
    let mut diagnostics = Vec::new();
    let mut synthetic = Vec::new();
    let mut strays = Vec::new();
    let mut open: Vec<Span> = Vec::new();
    // Where a function body should start with `{`, and the function's name.
    let mut body_start: Option<(usize, Span)> = None;
    for (i, (l, token, r)) in tokens.iter().cloned().enumerate() {
        if body_start.is_some_and(|(at, _)| at == i) {
            let (_, name) = body_start.take().unwrap_or((i, Span::new(file, l..r)));
            // Only where a statement clearly starts: `(f(x), y) z` is no
            // header's end.
            if matches!(
                token,
                Token::Type(_) | Token::Ident(_) | Token::If | Token::For | Token::Return | Token::RBrace
            ) {
                diagnostics.push(
                    Diagnostic::error(UNEXPECTED_TOKEN, format!("expected `{{`, found {}", token.describe()))
                        .with_primary(Span::new(file, l..r), "expected `{`")
                        .with_secondary(name, "the body of this function starts with `{`"),
                );
                out.push((l, Token::LBrace, l));
                open.push(Span::new(file, l..l));
                synthetic.push(l);
            }
        }
        match token {
            Token::LBrace => open.push(Span::new(file, l..r)),
            Token::RBrace if open.is_empty() => {
                strays.push(Span::new(file, l..r));
                continue;
            }
            Token::RBrace => {
                open.pop();
            }
            _ if item_start[i] && !open.is_empty() => {
                let mut d = Diagnostic::error(UNEXPECTED_TOKEN, format!("expected `}}`, found {}", token.describe()))
                    .with_primary(Span::new(file, l..r), "an item cannot start inside a block");
                for &brace in open.iter().rev().take(3) {
                    d = d.with_secondary(brace, "this `{` is not closed");
                }
                diagnostics.push(d.with_help("close the block with `}` before this item"));
                for _ in open.drain(..) {
                    out.push((l, Token::RBrace, l));
                }
                synthetic.push(l);
            }
            _ => {}
        }
        if open.is_empty() && header(i) {
            let name = Span::new(file, tokens[i + 1].0..tokens[i + 1].2);
            body_start = after_params(i).filter(|&j| j < tokens.len()).map(|j| (j, name));
        }
        out.push((l, token, r));
    }
    Repaired { tokens: out, diagnostics, synthetic, unclosed: open, strays }
}

/// Keeps the parse errors that are not consequences of earlier errors.
/// `lexer` are the lexer's diagnostics, `tokens` the stream the parser read.
pub fn suppress_cascades(
    parse: Vec<Diagnostic>,
    lexer: &[Diagnostic],
    synthetic: &[usize],
    tokens: &[Triple<'_>],
    text_len: usize,
) -> Vec<Diagnostic> {
    let start = |d: &Diagnostic| d.primary_span().map_or(0, |s| s.start as usize);
    // The first token after text the lexer dropped, or the end of the file.
    let next_token = |offset: usize| {
        let i = tokens.partition_point(|t| t.0 < offset);
        tokens.get(i).map_or(text_len, |t| t.0)
    };
    let mut consequences: Vec<usize> = lexer
        .iter()
        .filter(|d| [UNKNOWN_CHARACTER, UNTERMINATED_STRING, UNTERMINATED_BLOCK_COMMENT].contains(&d.code))
        .filter_map(|d| d.primary_span())
        .map(|s| next_token(s.end as usize))
        .collect();
    consequences.extend_from_slice(synthetic);
    consequences.sort_unstable();

    let delimiters: Vec<usize> =
        tokens.iter().filter(|t| matches!(t.1, Token::Semi | Token::LBrace | Token::RBrace)).map(|t| t.0).collect();
    let delimiters_before = |offset: usize| delimiters.partition_point(|&d| d < offset);
    // Each `else` with the start of the block around it (0 at the top level).
    let mut elses: Vec<(usize, usize)> = Vec::new();
    let mut open = Vec::new();
    for t in tokens {
        match t.1 {
            Token::LBrace => open.push(t.0),
            Token::RBrace => {
                open.pop();
            }
            Token::Else => elses.push((t.0, open.last().copied().unwrap_or(0))),
            _ => {}
        }
    }
    let block_of_else = |offset: usize| elses.binary_search_by_key(&offset, |e| e.0).ok().map(|i| elses[i].1);

    let mut parse = parse;
    parse.sort_by_key(start);
    let mut kept = Vec::with_capacity(parse.len());
    let mut last: Option<usize> = None;
    for d in parse {
        let at = start(&d);
        let same_statement = last.is_some_and(|p| delimiters_before(p) == delimiters_before(at));
        let eof = d.code == UNEXPECTED_EOF;
        // An `else` that lost its `if` to an earlier error in the same block.
        let orphan_else = block_of_else(at).is_some_and(|block| last.is_some_and(|p| p >= block));
        let consequence = consequences.binary_search(&at).is_ok() || orphan_else;
        let follow_on = same_statement && !eof;
        if !consequence && !follow_on {
            kept.push(d);
        }
        if !eof {
            last = Some(at);
        }
    }
    kept
}

/// The diagnostics of the `}` that closed nothing. A `}` too many inside a
/// function ends it early and leaves its remaining statements at the top
/// level, up to the stray `}`: the errors there (`parse`, those between the
/// last item before the `}` and the `}`) are left out for one diagnostic
/// that points at where the function ended. A `}` left without its `{` by an
/// unterminated string that swallowed the `{` gets no diagnostic of its own.
pub fn stray_braces(
    strays: &[Span],
    ast: &Ast,
    text: &str,
    lexer: &[Diagnostic],
    parse: &mut Vec<Diagnostic>,
) -> Vec<Diagnostic> {
    // `{` swallowed by unterminated strings, with where the string ends.
    let swallowed: Vec<(usize, usize)> = lexer
        .iter()
        .filter(|d| d.code == UNTERMINATED_STRING)
        .filter_map(|d| d.primary_span())
        .filter_map(|s| {
            let inside = text.get(s.range())?;
            let open = inside.matches('{').count().saturating_sub(inside.matches('}').count());
            (open > 0).then_some((s.end as usize, open))
        })
        .collect();
    let mut swallowed = swallowed.into_iter().peekable();
    let mut credit = 0;

    // Items, strays and (once sorted) parse errors are in source order.
    let start_of = |d: &Diagnostic| d.primary_span().map_or(0, |s| s.start);
    parse.sort_by_key(start_of);
    let mut leaked = vec![false; parse.len()];
    let mut out = Vec::new();
    for &stray in strays {
        let at = stray.start;
        let i = ast.items.partition_point(|item| item_span(item).end <= at);
        let before = i.checked_sub(1).map(|i| &ast.items[i]);
        let end = before.map_or(0, |item| item_span(item).end);
        let range = parse.partition_point(|d| start_of(d) < end)..parse.partition_point(|d| start_of(d) < at);
        let any_leaked = !range.is_empty();
        leaked[range].iter_mut().for_each(|l| *l = true);

        while let Some(&(pos, n)) = swallowed.peek() {
            if pos > at as usize {
                break;
            }
            credit += n;
            swallowed.next();
        }
        if credit > 0 {
            credit -= 1;
            continue;
        }
        let mut d =
            Diagnostic::error(UNEXPECTED_TOKEN, "unexpected closing `}`").with_primary(stray, "no `{` to close");
        if any_leaked && let Some(Item::Surface(f) | Item::Function(f)) = before {
            let close = Span { start: f.span.end.saturating_sub(1), ..f.span };
            d = d.with_secondary(close, format!("`{}` already ends here", f.name.name)).with_note(
                "the code between the two is outside any function; is there a `}` too many before this one?",
            );
        }
        out.push(d);
    }
    let mut leaked = leaked.into_iter();
    parse.retain(|_| !leaked.next().unwrap_or(false));
    out
}

fn item_span(item: &Item) -> Span {
    match item {
        Item::Import(i) => i.span,
        Item::Surface(f) | Item::Function(f) => f.span,
    }
}
