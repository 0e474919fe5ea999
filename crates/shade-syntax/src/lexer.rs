//! The lexer: a [logos] state machine that turns source text into
//! `(start, token, end)` triples for the lalrpop parser.
//!
//! Problems that do not stop lexing are reported as [`Diagnostic`]s:
//! unknown characters (the character is dropped from the stream), unterminated
//! strings and block comments, invalid escapes and malformed numbers. A string
//! with a problem still yields a [`Token::Str`], and a malformed number yields
//! [`Token::BadNumber`], which the parser reads as an erroneous expression, so
//! one mistake gives one diagnostic.

use logos::{Lexer, Logos, Skip};
use shade_diag::{Code, Diagnostic, FileId, Span};

use crate::ast::TypeName;

/// `E0001`: a character that starts no token.
pub const UNKNOWN_CHARACTER: Code = Code("E0001");
/// `E0002`: a string literal without its closing quote on the same line.
pub const UNTERMINATED_STRING: Code = Code("E0002");
/// `E0003`: a `/*` comment without `*/`.
pub const UNTERMINATED_BLOCK_COMMENT: Code = Code("E0003");
/// `E0004`: an escape other than `\"`, `\\`, `\n`, `\t` in a string.
pub const INVALID_ESCAPE: Code = Code("E0004");
/// `E0005`: a number such as `1e` or `1.5e+` whose exponent has no digits.
pub const MALFORMED_NUMBER: Code = Code("E0005");

/// State the lexer callbacks share: the file being lexed and the
/// diagnostics they report.
#[derive(Debug)]
pub struct LexExtras {
    pub file: FileId,
    pub diagnostics: Vec<Diagnostic>,
}

impl Default for LexExtras {
    fn default() -> LexExtras {
        LexExtras { file: FileId(0), diagnostics: Vec::new() }
    }
}

/// The logos error: a character that starts no token. The message is built
/// by [`tokenize`], which knows the span.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LexError;

/// One token. Identifiers and number literals borrow the source text;
/// strings own their decoded contents.
#[derive(Logos, Clone, Debug, PartialEq)]
#[logos(extras = LexExtras)]
#[logos(error = LexError)]
#[logos(skip r"[ \t\r\n\f]+")]
#[logos(skip(r"//[^\n]*", allow_greedy = true))]
#[logos(skip(r"/\*", callback = block_comment))]
pub enum Token<'s> {
    #[regex("[A-Za-z_][A-Za-z0-9_]*")]
    Ident(&'s str),

    #[token("surface")]
    Surface,
    #[token("import")]
    Import,
    #[token("if")]
    If,
    #[token("else")]
    Else,
    #[token("return")]
    Return,
    #[token("for")]
    For,
    #[token("break")]
    Break,
    #[token("continue")]
    Continue,
    /// `while` and `do`: reserved so that a loop of another language gets
    /// one clear error (E0107), not a cascade.
    #[token("while")]
    While,
    #[token("do")]
    Do,
    #[token("true")]
    True,
    #[token("false")]
    False,

    /// A type keyword: `bool int float vec2 vec3 vec4 color texture material`.
    #[token("bool", |_| TypeName::Bool)]
    #[token("int", |_| TypeName::Int)]
    #[token("float", |_| TypeName::Float)]
    #[token("vec2", |_| TypeName::Vec2)]
    #[token("vec3", |_| TypeName::Vec3)]
    #[token("vec4", |_| TypeName::Vec4)]
    #[token("color", |_| TypeName::Color)]
    #[token("texture", |_| TypeName::Texture)]
    #[token("material", |_| TypeName::Material)]
    Type(TypeName),

    /// An integer literal as written.
    #[regex("[0-9]+")]
    Int(&'s str),
    /// A float literal as written: `1.`, `.5`, `1e5`, `1.5e-3`, `2.E+4`.
    #[regex(r"[0-9]+\.[0-9]*([eE][+-]?[0-9]+)?")]
    #[regex(r"\.[0-9]+([eE][+-]?[0-9]+)?")]
    #[regex(r"[0-9]+[eE][+-]?[0-9]+")]
    Float(&'s str),
    /// A number whose exponent has no digits (`1e`, `1.5e+`); already
    /// reported, the parser reads it as an erroneous expression.
    #[regex(r"[0-9]+(\.[0-9]*)?[eE][+-]?", malformed_number)]
    #[regex(r"\.[0-9]+[eE][+-]?", malformed_number)]
    // A C or HLSL suffix: `0.5f`, `1.0h`, `2.5d`, `1e3f`.
    #[regex(r"[0-9]+\.[0-9]*([eE][+-]?[0-9]+)?[fFhHdD]", suffixed_number)]
    #[regex(r"\.[0-9]+([eE][+-]?[0-9]+)?[fFhHdD]", suffixed_number)]
    #[regex(r"[0-9]+[eE][+-]?[0-9]+[fFhHdD]", suffixed_number)]
    BadNumber(&'s str),
    /// A string literal, escapes decoded.
    #[token("\"", string)]
    Str(String),

    /// `/// text`: the text after the marker and one space.
    #[regex(r"///([^/\n][^\n]*)?", |lex| doc_text(lex.slice()), priority = 20, allow_greedy = true)]
    OuterDoc(&'s str),
    /// `//! text`: the text after the marker and one space.
    #[regex(r"//![^\n]*", |lex| doc_text(lex.slice()), priority = 20, allow_greedy = true)]
    InnerDoc(&'s str),

    #[token("+")]
    Plus,
    #[token("-")]
    Minus,
    #[token("*")]
    Star,
    #[token("/")]
    Slash,
    #[token("%")]
    Percent,
    #[token("=")]
    Assign,
    #[token("+=")]
    PlusAssign,
    #[token("-=")]
    MinusAssign,
    #[token("*=")]
    StarAssign,
    #[token("/=")]
    SlashAssign,
    #[token("==")]
    EqEq,
    #[token("!=")]
    NotEq,
    #[token("<")]
    Lt,
    #[token("<=")]
    Le,
    #[token(">")]
    Gt,
    #[token(">=")]
    Ge,
    #[token("&&")]
    AndAnd,
    #[token("||")]
    OrOr,
    #[token("!")]
    Bang,
    #[token("?")]
    Question,
    #[token(":")]
    Colon,
    #[token(",")]
    Comma,
    #[token(";")]
    Semi,
    #[token(".")]
    Dot,
    #[token("(")]
    LParen,
    #[token(")")]
    RParen,
    #[token("{")]
    LBrace,
    #[token("}")]
    RBrace,
    /// `[`: opens parameter metadata `[[ ... ]]` and lists in it.
    #[token("[")]
    LBracket,
    #[token("]")]
    RBracket,
}

impl Token<'_> {
    /// Whether the token is a keyword (`surface`, `if`, `true`, ...): the
    /// one list that diagnostics, the language server's highlighting and
    /// its completion context take.
    pub fn is_keyword(&self) -> bool {
        matches!(
            self,
            Token::Surface
                | Token::Import
                | Token::If
                | Token::Else
                | Token::Return
                | Token::For
                | Token::Break
                | Token::Continue
                | Token::While
                | Token::Do
                | Token::True
                | Token::False
        )
    }

    /// How messages name the token: "identifier `foo`", "`+`", "float
    /// literal", "keyword `if`".
    pub fn describe(&self) -> String {
        match self {
            Token::Ident(name) => format!("identifier `{name}`"),
            Token::Type(t) => format!("type `{}`", t.as_str()),
            Token::Int(_) => "integer literal".to_string(),
            Token::Float(_) => "float literal".to_string(),
            Token::BadNumber(_) => "malformed number literal".to_string(),
            Token::Str(_) => "string literal".to_string(),
            Token::OuterDoc(_) | Token::InnerDoc(_) => "doc comment".to_string(),
            t if t.is_keyword() => format!("keyword `{}`", self.text()),
            _ => format!("`{}`", self.text()),
        }
    }

    /// The fixed spelling of a keyword or operator; for tokens with contents
    /// (names, literals, comments) the contents.
    pub fn text(&self) -> &str {
        match self {
            Token::Ident(s) | Token::Int(s) | Token::Float(s) | Token::BadNumber(s) => s,
            Token::OuterDoc(s) | Token::InnerDoc(s) => s,
            Token::Str(s) => s,
            Token::Type(t) => t.as_str(),
            Token::Surface => "surface",
            Token::Import => "import",
            Token::If => "if",
            Token::Else => "else",
            Token::Return => "return",
            Token::For => "for",
            Token::Break => "break",
            Token::Continue => "continue",
            Token::While => "while",
            Token::Do => "do",
            Token::True => "true",
            Token::False => "false",
            Token::Plus => "+",
            Token::Minus => "-",
            Token::Star => "*",
            Token::Slash => "/",
            Token::Percent => "%",
            Token::Assign => "=",
            Token::PlusAssign => "+=",
            Token::MinusAssign => "-=",
            Token::StarAssign => "*=",
            Token::SlashAssign => "/=",
            Token::EqEq => "==",
            Token::NotEq => "!=",
            Token::Lt => "<",
            Token::Le => "<=",
            Token::Gt => ">",
            Token::Ge => ">=",
            Token::AndAnd => "&&",
            Token::OrOr => "||",
            Token::Bang => "!",
            Token::Question => "?",
            Token::Colon => ":",
            Token::Comma => ",",
            Token::Semi => ";",
            Token::Dot => ".",
            Token::LParen => "(",
            Token::RParen => ")",
            Token::LBrace => "{",
            Token::RBrace => "}",
            Token::LBracket => "[",
            Token::RBracket => "]",
        }
    }
}

/// A doc comment's text: the three-character marker and one space removed
/// (and a `\r` of a CRLF line end).
fn doc_text(slice: &str) -> &str {
    let text = &slice[3..];
    let text = text.strip_prefix(' ').unwrap_or(text);
    text.strip_suffix('\r').unwrap_or(text)
}

fn span<'s>(lex: &Lexer<'s, Token<'s>>, range: std::ops::Range<usize>) -> Span {
    Span::new(lex.extras.file, range)
}

/// After `/*`: skips to the first `*/` (comments do not nest), or to the end
/// of the file with a diagnostic.
fn block_comment<'s>(lex: &mut Lexer<'s, Token<'s>>) -> Skip {
    let rest = lex.remainder();
    match rest.find("*/") {
        Some(i) => lex.bump(i + 2),
        None => {
            let start = lex.span().start;
            let d = Diagnostic::error(UNTERMINATED_BLOCK_COMMENT, "unterminated block comment")
                .with_primary(span(lex, start..start + 2), "comment starts here")
                .with_note("block comments do not nest and end at the first `*/`")
                .with_help("add `*/` where the comment should end");
            lex.extras.diagnostics.push(d);
            lex.bump(rest.len());
        }
    }
    Skip
}

/// After `"`: reads to the closing quote on the same line, decoding escapes.
/// Problems are reported and the string is still produced.
fn string<'s>(lex: &mut Lexer<'s, Token<'s>>) -> String {
    let rest = lex.remainder();
    let start = lex.span().start;
    // Byte offset in the file of `rest[i]`.
    let at = |i: usize| start + 1 + i;
    let mut out = String::new();
    let mut chars = rest.char_indices();
    let unterminated = |lex: &mut Lexer<'s, Token<'s>>, end: usize, at_newline: bool| {
        let mut d = Diagnostic::error(UNTERMINATED_STRING, "unterminated string literal")
            .with_primary(span(lex, start..end), "missing closing `\"`");
        if at_newline {
            d = d.with_help("a string literal ends on the line it starts; write a line break as `\\n`");
        }
        lex.extras.diagnostics.push(d);
    };
    loop {
        match chars.next() {
            None => {
                unterminated(lex, at(rest.len()), false);
                lex.bump(rest.len());
                break;
            }
            Some((i, '"')) => {
                lex.bump(i + 1);
                break;
            }
            Some((i, '\n')) => {
                let end = if i > 0 && rest.as_bytes()[i - 1] == b'\r' { i - 1 } else { i };
                unterminated(lex, at(end), true);
                lex.bump(i);
                break;
            }
            Some((i, '\\')) => match chars.next() {
                Some((_, '"')) => out.push('"'),
                Some((_, '\\')) => out.push('\\'),
                Some((_, 'n')) => out.push('\n'),
                Some((_, 't')) => out.push('\t'),
                Some((_, '\n')) | None => {
                    // A backslash at the end of the line or file: the string
                    // is unterminated, the backslash belongs to it.
                    unterminated(lex, at(i + 1), true);
                    lex.bump(i + 1);
                    break;
                }
                Some((j, c)) => {
                    let shown = if c.is_control() { c.escape_default().to_string() } else { c.to_string() };
                    let d = Diagnostic::error(INVALID_ESCAPE, format!("unknown character escape `\\{shown}`"))
                        .with_primary(span(lex, at(i)..at(j + c.len_utf8())), "unknown escape")
                        .with_help("the escapes are `\\\"`, `\\\\`, `\\n` and `\\t`");
                    lex.extras.diagnostics.push(d);
                    out.push(c);
                }
            },
            Some((_, c)) => out.push(c),
        }
    }
    out
}

/// A number whose exponent has no digits: reported, then passed on.
fn malformed_number<'s>(lex: &mut Lexer<'s, Token<'s>>) -> &'s str {
    let slice = lex.slice();
    let d = Diagnostic::error(MALFORMED_NUMBER, format!("malformed number literal `{slice}`"))
        .with_primary(span(lex, lex.span()), "the exponent has no digits")
        .with_help("write the exponent's digits, as in `1e5` or `1.5e-3`");
    lex.extras.diagnostics.push(d);
    slice
}

/// The message for a character that starts no token.
/// A number with a type suffix: one error saying to drop it.
fn suffixed_number<'s>(lex: &mut Lexer<'s, Token<'s>>) -> &'s str {
    let text = lex.slice();
    let (digits, suffix) = text.split_at(text.len() - 1);
    let d = Diagnostic::error(MALFORMED_NUMBER, format!("number literal `{text}` has a suffix"))
        .with_primary(span(lex, lex.span()), format!("`{suffix}` is not part of a number"))
        .with_note("shade's literals have no suffixes: every literal with a `.` or an exponent is a `float`")
        .with_help(format!("write `{digits}`"));
    lex.extras.diagnostics.push(d);
    text
}

fn unknown_character(file: FileId, text: &str, range: std::ops::Range<usize>) -> Diagnostic {
    let c = text[range.start..].chars().next().unwrap_or('\u{fffd}');
    if c == '\u{fffd}' {
        return Diagnostic::error(UNKNOWN_CHARACTER, "invalid UTF-8")
            .with_primary(Span::new(file, range), "these bytes are not UTF-8 (shown as U+FFFD)")
            .with_help("save the file as UTF-8");
    }
    let shown = if c.is_control() || c.is_whitespace() { c.escape_unicode().to_string() } else { c.to_string() };
    let mut d = Diagnostic::error(UNKNOWN_CHARACTER, format!("unknown character `{shown}`"))
        .with_primary(Span::new(file, range), "not part of any token");
    match c {
        '\u{201c}' | '\u{201d}' => d = d.with_help("to write a string, use the ASCII quote `\"`"),
        '&' => d = d.with_help("the logical and is written `&&`"),
        '|' => d = d.with_help("the logical or is written `||`"),
        '^' => d = d.with_help("to raise to a power, write `pow(x, y)`"),
        _ if !c.is_ascii() => d = d.with_note("outside strings and comments, only ASCII characters are allowed"),
        _ => {}
    }
    d
}

/// Lexes a whole file. Returns every token with its byte span, doc comments
/// included, and the diagnostics; characters that start no token are
/// reported and left out of the list.
pub fn tokenize(file: FileId, text: &str) -> (Vec<(usize, Token<'_>, usize)>, Vec<Diagnostic>) {
    let mut lex = Token::lexer_with_extras(text, LexExtras { file, diagnostics: Vec::new() });
    let mut tokens = Vec::new();
    let mut unknown = Vec::new();
    while let Some(result) = lex.next() {
        let range = lex.span();
        match result {
            Ok(token) => tokens.push((range.start, token, range.end)),
            Err(LexError) => {
                // One diagnostic per character, even if logos skipped several.
                let mut start = range.start;
                while start < range.end {
                    let c = text[start..].chars().next();
                    let len = c.map_or(1, char::len_utf8);
                    let end = (start + len).min(range.end);
                    // A byte-order mark at the start is not text.
                    if !(start == 0 && c == Some('\u{feff}')) {
                        unknown.push(unknown_character(file, text, start..end));
                    }
                    start = end;
                }
            }
        }
    }
    let mut diagnostics = lex.extras.diagnostics;
    diagnostics.extend(unknown);
    diagnostics.sort_by_key(|d| d.primary_span().map_or(0, |s| s.start));
    (tokens, diagnostics)
}
