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
//!   (`surface`, `import`, or `TYPE NAME (`, which no statement starts with)
//!   closes the open blocks, with one diagnostic; and a `}` that closes
//!   nothing is dropped, with one diagnostic.
//! - An error inside parentheses often gives a second error later in the same
//!   statement. After parsing, only the first parse error between two `;`,
//!   `{` or `}` tokens is kept; an `else` found after an earlier error in the
//!   same block is taken for the `else` of an `if` that error broke; and a
//!   parse error right after a lexing error that dropped text (an unknown
//!   character, an unterminated string or comment) is left out as its
//!   consequence.

use shade_diag::{Diagnostic, FileId, Span};

use crate::lexer::{Token, UNKNOWN_CHARACTER, UNTERMINATED_BLOCK_COMMENT, UNTERMINATED_STRING};
use crate::parse_errors::{UNEXPECTED_EOF, UNEXPECTED_TOKEN};

type Triple<'s> = (usize, Token<'s>, usize);

/// The token stream after brace repair.
pub struct Repaired<'s> {
    pub tokens: Vec<Triple<'s>>,
    /// One per repair.
    pub diagnostics: Vec<Diagnostic>,
    /// Offsets where `}` tokens were inserted (zero-width, before an item).
    pub synthetic: Vec<usize>,
    /// Spans of the `{` still open at the end of the file.
    pub unclosed: Vec<Span>,
}

pub fn repair_braces<'s>(file: FileId, tokens: Vec<Triple<'s>>) -> Repaired<'s> {
    let mut out = Vec::with_capacity(tokens.len());
    let mut diagnostics = Vec::new();
    let mut synthetic = Vec::new();
    let mut open: Vec<Span> = Vec::new();
    let starts_function = |i: usize| {
        matches!(tokens[i].1, Token::Type(_))
            && matches!(tokens.get(i + 1), Some((_, Token::Ident(_), _)))
            && matches!(tokens.get(i + 2), Some((_, Token::LParen, _)))
    };
    let mut is_item = vec![false; tokens.len()];
    for (i, flag) in is_item.iter_mut().enumerate() {
        *flag = matches!(tokens[i].1, Token::Surface | Token::Import) || starts_function(i);
    }
    for ((l, token, r), item) in tokens.into_iter().zip(is_item) {
        match token {
            Token::LBrace => open.push(Span::new(file, l..r)),
            Token::RBrace if open.is_empty() => {
                diagnostics.push(
                    Diagnostic::error(UNEXPECTED_TOKEN, "unexpected closing `}`")
                        .with_primary(Span::new(file, l..r), "no `{` to close"),
                );
                continue;
            }
            Token::RBrace => {
                open.pop();
            }
            _ if item && !open.is_empty() => {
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
        out.push((l, token, r));
    }
    Repaired { tokens: out, diagnostics, synthetic, unclosed: open }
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

    let delimiters: Vec<usize> = tokens
        .iter()
        .filter(|t| matches!(t.1, Token::Semi | Token::LBrace | Token::RBrace))
        .map(|t| t.0)
        .collect();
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
        let consequence = consequences.contains(&at) || orphan_else;
        if !consequence && !(same_statement && !eof) {
            kept.push(d);
        }
        if !eof {
            last = Some(at);
        }
    }
    kept
}
