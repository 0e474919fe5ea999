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
use crate::text::LineIndex;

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
            Token::Surface | Token::Import | Token::If | Token::Else | Token::Return | Token::True | Token::False => {
                Some((KEYWORD, 0))
            }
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

/// Relative encoding, one token per line piece (tokens may not span lines).
fn encode(text: &str, raw: &[(usize, usize, u32, u32)]) -> Vec<SemanticToken> {
    let index = LineIndex::new(text);
    let mut out = Vec::new();
    let (mut line, mut col) = (0u32, 0u32);
    for &(s, e, t, m) in raw {
        let mut start = s;
        while start < e {
            let piece_end = text[start..e].find('\n').map_or(e, |i| start + i);
            let a = index.position(start);
            let b = index.position(piece_end);
            if b.character > a.character && b.line == a.line {
                let delta_line = a.line - line;
                let delta_start = if delta_line == 0 { a.character - col } else { a.character };
                out.push(SemanticToken {
                    delta_line,
                    delta_start,
                    length: b.character - a.character,
                    token_type: t,
                    token_modifiers_bitset: m,
                });
                line = a.line;
                col = a.character;
            }
            start = piece_end + 1;
        }
    }
    out
}
