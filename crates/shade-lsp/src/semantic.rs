//! Semantic tokens: keywords, types, numbers, strings, comments and every
//! identifier by what it refers to (function, built-in, parameter,
//! variable, global, wrap mode).

use std::collections::HashMap;

use lsp_types::{SemanticToken, SemanticTokenModifier, SemanticTokenType, SemanticTokensLegend};
use shade_diag::FileId;
use shade_syntax::lexer::{self, Token};

use crate::analysis::Analysis;
use crate::index::Def;
use crate::locate::comments;

pub const TYPES: &[SemanticTokenType] = &[
    SemanticTokenType::KEYWORD,
    SemanticTokenType::TYPE,
    SemanticTokenType::FUNCTION,
    SemanticTokenType::PARAMETER,
    SemanticTokenType::VARIABLE,
    SemanticTokenType::NUMBER,
    SemanticTokenType::STRING,
    SemanticTokenType::COMMENT,
    SemanticTokenType::ENUM_MEMBER,
];
const KEYWORD: u32 = 0;
const TYPE: u32 = 1;
const FUNCTION: u32 = 2;
const PARAMETER: u32 = 3;
const VARIABLE: u32 = 4;
const NUMBER: u32 = 5;
const STRING: u32 = 6;
const COMMENT: u32 = 7;
const ENUM_MEMBER: u32 = 8;

pub const MODIFIERS: &[SemanticTokenModifier] = &[
    SemanticTokenModifier::DECLARATION,
    SemanticTokenModifier::DEFAULT_LIBRARY,
    SemanticTokenModifier::READONLY,
    SemanticTokenModifier::DOCUMENTATION,
];
const DECLARATION: u32 = 1;
const DEFAULT_LIBRARY: u32 = 2;
const READONLY: u32 = 4;
const DOCUMENTATION: u32 = 8;

pub fn legend() -> SemanticTokensLegend {
    SemanticTokensLegend { token_types: TYPES.to_vec(), token_modifiers: MODIFIERS.to_vec() }
}

pub fn tokens(an: &Analysis, file: FileId) -> Vec<SemanticToken> {
    let text = an.text(file);
    let occ: HashMap<(u32, u32), (Def, bool)> = an
        .index
        .occurrences
        .get(file.0 as usize)
        .map(|v| v.iter().map(|o| ((o.span.start, o.span.end), (o.def, o.declaration))).collect())
        .unwrap_or_default();
    let mut raw: Vec<(usize, usize, u32, u32)> = Vec::new();
    for (s, tok, e) in lexer::tokenize(file, text).0 {
        let kind = match tok {
            t if t.is_keyword() => Some((KEYWORD, 0)),
            Token::Type(_) => Some((TYPE, 0)),
            Token::Int(_) | Token::Float(_) | Token::BadNumber(_) => Some((NUMBER, 0)),
            Token::Str(_) => Some((STRING, 0)),
            Token::OuterDoc(_) | Token::InnerDoc(_) => Some((COMMENT, DOCUMENTATION)),
            Token::Ident(_) => occ.get(&(s as u32, e as u32)).map(|&(def, decl)| {
                let d = if decl { DECLARATION } else { 0 };
                match def {
                    Def::Item(_) => (FUNCTION, d),
                    Def::Builtin(_) => (FUNCTION, DEFAULT_LIBRARY),
                    Def::Param(..) => (PARAMETER, d),
                    Def::Var(_) => (VARIABLE, d),
                    Def::Global(_) | Def::Pi => (VARIABLE, READONLY | DEFAULT_LIBRARY),
                    Def::Wrap(_) => (ENUM_MEMBER, DEFAULT_LIBRARY),
                    Def::Constructor(_) => (TYPE, 0),
                    Def::File(_) => (STRING, 0),
                }
            }),
            _ => None,
        };
        if let Some((t, m)) = kind {
            raw.push((s, e, t, m));
        }
    }
    for (s, e) in comments(text) {
        raw.push((s, e, COMMENT, 0));
    }
    raw.sort_by_key(|r| r.0);
    encode(text, &raw)
}

/// Relative encoding, one token per line piece (tokens may not span
/// lines). One pass over the text: positions are counted as the sorted
/// tokens go, so a single very long line costs no more than many short ones.
fn encode(text: &str, raw: &[(usize, usize, u32, u32)]) -> Vec<SemanticToken> {
    let mut out = Vec::new();
    // The cursor: a byte offset and its line and UTF-16 column.
    let (mut at, mut line, mut col) = (0usize, 0u32, 0u32);
    let advance = |to: usize, at: &mut usize, line: &mut u32, col: &mut u32| {
        for ch in text[*at..to].chars() {
            if ch == '\n' {
                *line += 1;
                *col = 0;
            } else {
                *col += ch.len_utf16() as u32;
            }
        }
        *at = to;
    };
    let (mut prev_line, mut prev_col) = (0u32, 0u32);
    for &(s, e, t, m) in raw {
        if s < at {
            continue; // overlapping: cannot happen for tokens and comment gaps
        }
        let mut start = s;
        while start < e {
            let piece_end = text[start..e].find('\n').map_or(e, |i| start + i);
            advance(start, &mut at, &mut line, &mut col);
            let (a_line, a_col) = (line, col);
            advance(piece_end, &mut at, &mut line, &mut col);
            if col > a_col && line == a_line {
                let delta_line = a_line - prev_line;
                let delta_start = if delta_line == 0 { a_col - prev_col } else { a_col };
                out.push(SemanticToken {
                    delta_line,
                    delta_start,
                    length: col - a_col,
                    token_type: t,
                    token_modifiers_bitset: m,
                });
                prev_line = a_line;
                prev_col = a_col;
            }
            start = piece_end + 1;
        }
    }
    out
}
