//! Turns lalrpop's parse errors into [`Diagnostic`]s with readable
//! "expected ..." lists.

use lalrpop_util::ParseError;
use shade_diag::{Code, Diagnostic, FileId, Span};

use crate::lexer::{LexError, Token};

/// `E0101`: a token the grammar does not allow here.
pub const UNEXPECTED_TOKEN: Code = Code("E0101");
/// `E0102`: the file ends in the middle of an item.
pub const UNEXPECTED_EOF: Code = Code("E0102");
/// `E0103`: a token after the end of what the parser reads.
pub const EXTRA_TOKEN: Code = Code("E0103");
/// `E0104`: an invalid token (not produced by the shade lexer, whose invalid
/// characters are reported as `E0001`; kept for completeness).
pub const INVALID_TOKEN: Code = Code("E0104");

/// The most expectations a message lists before it says "and N others".
const MAX_LISTED: usize = 6;

/// The diagnostic of a parse error. `positions` are the spans of the tokens
/// the parser read, in order (to point after the token before an error).
pub fn to_diagnostic(
    file: FileId,
    text: &str,
    positions: &[(usize, usize)],
    error: ParseError<usize, Token<'_>, LexError>,
) -> Diagnostic {
    match error {
        ParseError::UnrecognizedToken { token: (l, token, r), expected } => {
            let found = token.describe();
            let list = Expected::new(&expected);
            let message = match list.phrase() {
                Some(phrase) => format!("expected {phrase}, found {found}"),
                None => format!("unexpected {found}"),
            };
            let label = match list.short() {
                Some(short) => format!("expected {short}"),
                None => format!("unexpected {found}"),
            };
            let mut d = Diagnostic::error(UNEXPECTED_TOKEN, message).with_primary(Span::new(file, l..r), label);
            // A missing `;` is best shown after the token before it.
            let before = positions.partition_point(|p| p.0 < l).checked_sub(1).map(|i| positions[i].1);
            if let Some(end) = before {
                let new_line = text.get(end..l).is_some_and(|between| between.contains('\n'));
                if list.wants(";") && (new_line || token == Token::RBrace) {
                    d = d.with_secondary(Span::new(file, end..end), "add `;` here");
                }
            }
            d
        }
        ParseError::UnrecognizedEof { expected, .. } => {
            let list = Expected::new(&expected);
            let label = match list.phrase() {
                Some(phrase) => format!("expected {phrase}"),
                None => "the file ends here".to_string(),
            };
            let end = text.len();
            Diagnostic::error(UNEXPECTED_EOF, "unexpected end of file").with_primary(Span::new(file, end..end), label)
        }
        ParseError::ExtraToken { token: (l, token, r) } => {
            Diagnostic::error(EXTRA_TOKEN, format!("extra token: {}", token.describe()))
                .with_primary(Span::new(file, l..r), "expected the end of the file")
        }
        ParseError::InvalidToken { location } => {
            let end = (location + 1).min(text.len()).max(location);
            Diagnostic::error(INVALID_TOKEN, "invalid token")
                .with_primary(Span::new(file, location..end), "invalid token")
        }
        ParseError::User { error: LexError } => {
            // The token stream handed to the parser carries no errors.
            Diagnostic::error(INVALID_TOKEN, "invalid token")
        }
    }
}

/// Tokens that can start an expression, as lalrpop names the terminals.
const EXPRESSION_START: &[&str] = &[
    "Ident",
    "TypeKw",
    "IntLit",
    "FloatLit",
    "BadNumber",
    "StrLit",
    "\"true\"",
    "\"false\"",
    "\"(\"",
    "\"-\"",
    "\"+\"",
    "\"!\"",
];

/// Binary, ternary and assignment operators.
const OPERATORS: &[&str] = &[
    "\"+\"", "\"-\"", "\"*\"", "\"/\"", "\"%\"", "\"==\"", "\"!=\"", "\"<\"", "\"<=\"", "\">\"", "\">=\"", "\"&&\"",
    "\"||\"", "\"?\"", "\"=\"", "\"+=\"", "\"-=\"", "\"*=\"", "\"/=\"",
];

/// The expectations of one error, grouped: "an item", "a statement", "an
/// expression", single tokens, "an operator".
struct Expected {
    /// "an item", "a statement" or "an expression", if one of them applies.
    group: Option<&'static str>,
    tokens: Vec<String>,
    operator: bool,
}

impl Expected {
    fn new(expected: &[String]) -> Expected {
        let has = |name: &str| expected.iter().any(|e| e == name);
        let mut rest: Vec<&str> = expected.iter().map(String::as_str).collect();
        fn remove(set: &[&str], rest: &mut Vec<&str>) {
            rest.retain(|e| !set.contains(e));
        }

        let mut group = None;
        if has("\"import\"") && has("\"surface\"") {
            group = Some("an item");
            // An identifier starts only the error forms of an item (a type of
            // another language, a function without a type): not listed.
            remove(&["\"import\"", "\"surface\"", "TypeKw", "Ident"], &mut rest);
        }
        // The operators first, as `+` and `-` also start expressions.
        let operator_count = OPERATORS.iter().filter(|o| has(o) && !matches!(**o, "\"+\"" | "\"-\"")).count();
        let operator = operator_count >= 3;
        if operator {
            remove(OPERATORS, &mut rest);
        }
        let expression = has("Ident") && has("IntLit") && has("\"(\"");
        if expression {
            let statement = has("\"if\"") && has("\"return\"");
            group = Some(if statement { "a statement" } else { "an expression" });
            remove(EXPRESSION_START, &mut rest);
            if statement {
                remove(
                    &["\"if\"", "\"return\"", "\"{\"", "\"for\"", "\"break\"", "\"continue\"", "\"while\"", "\"do\""],
                    &mut rest,
                );
            }
        }
        let tokens = rest.into_iter().filter_map(terminal_name).collect();
        Expected { group, tokens, operator }
    }

    fn items(&self) -> Vec<String> {
        let mut items: Vec<String> = self.group.iter().map(|g| g.to_string()).collect();
        items.extend(self.tokens.iter().cloned());
        if self.operator {
            items.push("an operator".to_string());
        }
        items
    }

    /// "`;`", "`;` or `)`", "one of `;`, `)`, or an operator"; `None` if
    /// nothing is expected.
    fn phrase(&self) -> Option<String> {
        let mut items = self.items();
        let others = items.len().saturating_sub(MAX_LISTED);
        items.truncate(MAX_LISTED);
        match items.len() {
            0 => None,
            1 => Some(items.remove(0)),
            2 if others == 0 => Some(format!("{} or {}", items[0], items[1])),
            _ if others > 0 => Some(format!("one of {}, and {others} others", items.join(", "))),
            _ => {
                let last = items.pop().unwrap_or_default();
                Some(format!("one of {}, or {last}", items.join(", ")))
            }
        }
    }

    /// The phrase, if it is short enough for a label.
    fn short(&self) -> Option<String> {
        if self.items().len() <= 2 { self.phrase() } else { None }
    }

    /// Whether the token spelled `token` is expected.
    fn wants(&self, token: &str) -> bool {
        self.tokens.iter().any(|t| t.strip_prefix('`').and_then(|t| t.strip_suffix('`')) == Some(token))
    }
}

/// How a message names a terminal of the grammar, or `None` for terminals
/// not worth listing.
fn terminal_name(name: &str) -> Option<String> {
    if let Some(quoted) = name.strip_prefix('"').and_then(|n| n.strip_suffix('"')) {
        return Some(format!("`{}`", quoted.replace("\\\"", "\"")));
    }
    Some(
        match name {
            "Ident" => "an identifier",
            "TypeKw" => "a type",
            "IntLit" => "an integer literal",
            "FloatLit" => "a float literal",
            "StrLit" => "a string literal",
            "BadNumber" => return None,
            other => other,
        }
        .to_string(),
    )
}
