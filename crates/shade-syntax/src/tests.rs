//! Unit tests of the lexer and the parser. The parser's results are compared
//! as S-expressions (see [`Sexp`]), so that the assertions stay short.

use std::fmt::Write;

use shade_diag::{Diagnostic, FileId, Span};

use crate::ast::*;
use crate::lexer::{Token, tokenize};
use crate::parse;

const F: FileId = FileId(7);

// ---------------------------------------------------------------- helpers

/// Prints a tree as S-expressions: `(+ a (* b c))`.
struct Sexp<'a> {
    ast: &'a Ast,
    out: String,
}

impl<'a> Sexp<'a> {
    fn new(ast: &'a Ast) -> Sexp<'a> {
        Sexp { ast, out: String::new() }
    }

    fn expr(&mut self, id: ExprId) {
        let e = self.ast.expr(id);
        match &e.kind {
            ExprKind::Int(s) | ExprKind::Float(s) => self.out.push_str(s),
            ExprKind::Str(s) => write!(self.out, "{s:?}").unwrap(),
            ExprKind::Bool(b) => write!(self.out, "{b}").unwrap(),
            ExprKind::Name(n) => self.out.push_str(&n.name),
            ExprKind::Unary(op, a) => {
                let op = match op {
                    UnOp::Neg => "-",
                    UnOp::Plus => "+",
                    UnOp::Not => "!",
                };
                write!(self.out, "({op} ").unwrap();
                self.expr(*a);
                self.out.push(')');
            }
            ExprKind::Binary(op, a, b) => {
                write!(self.out, "({} ", op.as_str()).unwrap();
                self.expr(*a);
                self.out.push(' ');
                self.expr(*b);
                self.out.push(')');
            }
            ExprKind::Ternary { cond, then_expr, else_expr } => {
                self.out.push_str("(? ");
                self.expr(*cond);
                self.out.push(' ');
                self.expr(*then_expr);
                self.out.push(' ');
                self.expr(*else_expr);
                self.out.push(')');
            }
            ExprKind::Call { callee, args } => {
                write!(self.out, "(call {}", callee.name).unwrap();
                self.args(args);
                self.out.push(')');
            }
            ExprKind::Method { receiver, method, args } => {
                self.out.push_str("(method ");
                self.expr(*receiver);
                write!(self.out, " {}", method.name).unwrap();
                self.args(args);
                self.out.push(')');
            }
            ExprKind::Field { base, field } => {
                self.out.push_str("(. ");
                self.expr(*base);
                write!(self.out, " {})", field.name).unwrap();
            }
            ExprKind::Paren(a) => {
                self.out.push_str("(paren ");
                self.expr(*a);
                self.out.push(')');
            }
            ExprKind::Error => self.out.push_str("<error>"),
        }
    }

    fn args(&mut self, args: &[Arg]) {
        for a in args {
            self.out.push(' ');
            if let Some(n) = &a.name {
                write!(self.out, "{}:", n.name).unwrap();
            }
            self.expr(a.value);
        }
    }

    fn stmt(&mut self, s: &Stmt) {
        match &s.kind {
            StmtKind::Decl { ty, name, init } => {
                write!(self.out, "(decl {} {}", ty.name.as_str(), name.name).unwrap();
                if let Some(init) = init {
                    self.out.push(' ');
                    self.expr(*init);
                }
                self.out.push(')');
            }
            StmtKind::Assign { target, op, value } => {
                let op = match op {
                    AssignOp::Assign => "=",
                    AssignOp::Add => "+=",
                    AssignOp::Sub => "-=",
                    AssignOp::Mul => "*=",
                    AssignOp::Div => "/=",
                };
                write!(self.out, "({op} ").unwrap();
                self.expr(*target);
                self.out.push(' ');
                self.expr(*value);
                self.out.push(')');
            }
            StmtKind::If { cond, then_branch, else_branch } => {
                self.out.push_str("(if ");
                self.expr(*cond);
                self.out.push(' ');
                self.stmt(then_branch);
                if let Some(e) = else_branch {
                    self.out.push(' ');
                    self.stmt(e);
                }
                self.out.push(')');
            }
            StmtKind::For { init, cond, step, body } => {
                self.out.push_str("(for ");
                self.stmt(init);
                self.out.push(' ');
                self.expr(*cond);
                self.out.push(' ');
                self.stmt(step);
                self.out.push(' ');
                self.stmt(body);
                self.out.push(')');
            }
            StmtKind::Break => self.out.push_str("(break)"),
            StmtKind::Continue => self.out.push_str("(continue)"),
            StmtKind::Return(v) => {
                self.out.push_str("(return");
                if let Some(v) = v {
                    self.out.push(' ');
                    self.expr(*v);
                }
                self.out.push(')');
            }
            StmtKind::Block(b) => self.block(b),
            StmtKind::Expr(e) => {
                self.out.push_str("(expr ");
                self.expr(*e);
                self.out.push(')');
            }
            StmtKind::Error => self.out.push_str("<error>"),
        }
    }

    fn block(&mut self, b: &Block) {
        self.out.push('{');
        for (i, s) in b.stmts.iter().enumerate() {
            if i > 0 {
                self.out.push(' ');
            }
            self.stmt(s);
        }
        self.out.push('}');
    }

    fn function(&mut self, kind: &str, f: &Function) {
        write!(self.out, "({kind}").unwrap();
        if let Some(ret) = f.ret {
            write!(self.out, " {}", ret.name.as_str()).unwrap();
        }
        write!(self.out, " {} (", f.name.name).unwrap();
        for (i, p) in f.params.iter().enumerate() {
            if i > 0 {
                self.out.push(' ');
            }
            write!(self.out, "({} {}", p.ty.name.as_str(), p.name.name).unwrap();
            if let Some(d) = p.default {
                self.out.push(' ');
                self.expr(d);
            }
            self.out.push(')');
        }
        self.out.push_str(") ");
        self.block(&f.body);
        self.out.push(')');
    }

    fn item(&mut self, item: &Item) {
        match item {
            Item::Import(i) => write!(self.out, "(import {:?})", i.path).unwrap(),
            Item::Surface(f) => self.function("surface", f),
            Item::Function(f) => self.function("fn", f),
        }
    }

    fn items(mut self) -> String {
        for (i, item) in self.ast.items.iter().enumerate() {
            if i > 0 {
                self.out.push('\n');
            }
            self.item(item);
        }
        self.out
    }
}

fn show_diags(diags: &[Diagnostic]) -> String {
    diags
        .iter()
        .map(|d| format!("{} {} @{:?}", d.code.0, d.message, d.primary_span().map(|s| s.range())))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Parses a file that must have no errors; returns its items as S-expressions.
fn items_of(text: &str) -> String {
    let (ast, diags) = parse(F, text);
    assert!(diags.is_empty(), "unexpected diagnostics for {text:?}:\n{}", show_diags(&diags));
    Sexp::new(&ast).items()
}

/// The statements of `float f() { <body> }`, space separated.
fn stmts_of(body: &str) -> String {
    let text = format!("float f() {{ {body} }}");
    let (ast, diags) = parse(F, &text);
    assert!(diags.is_empty(), "unexpected diagnostics for {text:?}:\n{}", show_diags(&diags));
    let Some(Item::Function(f)) = ast.items.first() else { panic!("no function in {text:?}") };
    let mut p = Sexp::new(&ast);
    p.block(&f.body);
    p.out[1..p.out.len() - 1].to_string()
}

fn check_stmts(body: &str, expected: &str) {
    assert_eq!(stmts_of(body), expected, "statements {body:?}");
}

/// Parses `e` as the value of `return e;`.
fn expr_of(e: &str) -> String {
    let s = stmts_of(&format!("return {e};"));
    s.strip_prefix("(return ").and_then(|s| s.strip_suffix(')')).unwrap().to_string()
}

fn check_expr(e: &str, expected: &str) {
    assert_eq!(expr_of(e), expected, "expression {e:?}");
}

/// Diagnostics of a file, with the parse tree.
fn diags_of(text: &str) -> (Ast, Vec<Diagnostic>) {
    parse(F, text)
}

fn codes(diags: &[Diagnostic]) -> Vec<&'static str> {
    diags.iter().map(|d| d.code.0).collect()
}

fn tokens(text: &str) -> Vec<Token<'_>> {
    let (toks, diags) = tokenize(F, text);
    assert!(diags.is_empty(), "unexpected diagnostics for {text:?}:\n{}", show_diags(&diags));
    toks.into_iter().map(|(_, t, _)| t).collect()
}

fn spans(text: &str) -> Vec<(usize, usize)> {
    tokenize(F, text).0.into_iter().map(|(l, _, r)| (l, r)).collect()
}

// ---------------------------------------------------------------- lexer

#[test]
fn lexes_identifiers_and_keywords() {
    use Token::*;
    assert_eq!(
        tokens("surface import if else return true false foo _bar x1 surfaces iff"),
        vec![
            Surface,
            Import,
            If,
            Else,
            Return,
            True,
            False,
            Ident("foo"),
            Ident("_bar"),
            Ident("x1"),
            Ident("surfaces"),
            Ident("iff"),
        ]
    );
    assert_eq!(
        tokens("bool int float vec2 vec3 vec4 color texture material colour vec5"),
        vec![
            Type(TypeName::Bool),
            Type(TypeName::Int),
            Type(TypeName::Float),
            Type(TypeName::Vec2),
            Type(TypeName::Vec3),
            Type(TypeName::Vec4),
            Type(TypeName::Color),
            Type(TypeName::Texture),
            Type(TypeName::Material),
            Ident("colour"),
            Ident("vec5"),
        ]
    );
}

#[test]
fn lexes_operators() {
    use Token::*;
    assert_eq!(
        tokens("+ - * / % = += -= *= /= == != < <= > >= && || ! ? : , ; . ( ) { }"),
        vec![
            Plus,
            Minus,
            Star,
            Slash,
            Percent,
            Assign,
            PlusAssign,
            MinusAssign,
            StarAssign,
            SlashAssign,
            EqEq,
            NotEq,
            Lt,
            Le,
            Gt,
            Ge,
            AndAnd,
            OrOr,
            Bang,
            Question,
            Colon,
            Comma,
            Semi,
            Dot,
            LParen,
            RParen,
            LBrace,
            RBrace,
        ]
    );
    // Longest match without spaces.
    assert_eq!(tokens("a+=-b"), vec![Ident("a"), PlusAssign, Minus, Ident("b")]);
    assert_eq!(tokens("a<=b==!c"), vec![Ident("a"), Le, Ident("b"), EqEq, Bang, Ident("c")]);
}

#[test]
fn token_spans_are_byte_offsets() {
    assert_eq!(spans("float x = 1.5;"), vec![(0, 5), (6, 7), (8, 9), (10, 13), (13, 14)]);
    // After a multi-byte character in a comment and in a string.
    assert_eq!(spans("// é\nx \"é\" y"), vec![(6, 7), (8, 12), (13, 14)]);
}

#[test]
fn lexes_numbers() {
    use Token::*;
    assert_eq!(tokens("0 42 007"), vec![Int("0"), Int("42"), Int("007")]);
    assert_eq!(
        tokens("1. .5 1e5 1.5e-3 2.E+4 3.25 0.0 1E7 .5e2"),
        vec![
            Float("1."),
            Float(".5"),
            Float("1e5"),
            Float("1.5e-3"),
            Float("2.E+4"),
            Float("3.25"),
            Float("0.0"),
            Float("1E7"),
            Float(".5e2"),
        ]
    );
    // A swizzle is not a number.
    assert_eq!(tokens("p.xy"), vec![Ident("p"), Dot, Ident("xy")]);
    assert_eq!(tokens("p.x+1."), vec![Ident("p"), Dot, Ident("x"), Plus, Float("1.")]);
    assert_eq!(tokens("f(1.,2)"), vec![Ident("f"), LParen, Float("1."), Comma, Int("2"), RParen]);
}

#[test]
fn malformed_numbers_are_reported() {
    for (text, bad) in [("1e", "1e"), ("1e+", "1e+"), ("1.5e-;", "1.5e-"), (".5E", ".5E"), ("2.e", "2.e")] {
        let (toks, diags) = tokenize(F, text);
        assert_eq!(codes(&diags), ["E0005"], "{text}");
        assert_eq!(diags[0].message, format!("malformed number literal `{bad}`"));
        assert_eq!(diags[0].primary_span(), Some(Span::new(F, 0..bad.len())));
        assert_eq!(toks[0].1, Token::BadNumber(bad));
    }
    // The parser reads it as an erroneous expression: one diagnostic only.
    let (_, diags) = diags_of("float f() { float x = 1e + 2; return x; }");
    assert_eq!(codes(&diags), ["E0005"], "{}", show_diags(&diags));
}

#[test]
fn lexes_strings() {
    use Token::*;
    assert_eq!(tokens(r#""a.shade" """#), vec![Str("a.shade".into()), Str("".into())]);
    assert_eq!(tokens(r#""q\"b\\s\nn\tt""#), vec![Str("q\"b\\s\nn\tt".into())]);
    assert_eq!(spans(r#"x "a\"b" y"#), vec![(0, 1), (2, 8), (9, 10)]);
}

#[test]
fn invalid_escape_is_reported_and_string_kept() {
    let (toks, diags) = tokenize(F, r#""a\qb" x"#);
    assert_eq!(codes(&diags), ["E0004"]);
    assert_eq!(diags[0].message, "unknown character escape `\\q`");
    assert_eq!(diags[0].primary_span(), Some(Span::new(F, 2..4)));
    assert_eq!(toks.len(), 2);
    assert_eq!(toks[0], (0, Token::Str("aqb".into()), 6));
}

#[test]
fn unterminated_string_is_reported() {
    // At the end of the file.
    let (toks, diags) = tokenize(F, r#"x = "abc"#);
    assert_eq!(codes(&diags), ["E0002"]);
    assert_eq!(diags[0].message, "unterminated string literal");
    assert_eq!(diags[0].primary_span(), Some(Span::new(F, 4..8)));
    assert_eq!(toks.last().unwrap().1, Token::Str("abc".into()));
    // At the end of a line: lexing goes on on the next line.
    let (toks, diags) = tokenize(F, "\"abc\ny;");
    assert_eq!(codes(&diags), ["E0002"]);
    let toks: Vec<_> = toks.into_iter().map(|t| t.1).collect();
    assert_eq!(toks, vec![Token::Str("abc".into()), Token::Ident("y"), Token::Semi]);
    // A backslash just before the end.
    let (_, diags) = tokenize(F, "\"abc\\");
    assert_eq!(codes(&diags), ["E0002"]);
}

#[test]
fn comments_are_skipped() {
    use Token::*;
    assert_eq!(
        tokens("a // comment\nb /* block\n still */ c /**/ d"),
        vec![Ident("a"), Ident("b"), Ident("c"), Ident("d")]
    );
    // Block comments do not nest.
    assert_eq!(tokens("a /* x /* y */ b"), vec![Ident("a"), Ident("b")]);
    assert_eq!(tokens("a / b"), vec![Ident("a"), Slash, Ident("b")]);
    assert_eq!(tokens("a // no newline at the end"), vec![Ident("a")]);
    assert_eq!(tokens("a /* // */ b"), vec![Ident("a"), Ident("b")]);
}

#[test]
fn unterminated_block_comment_is_reported() {
    let (toks, diags) = tokenize(F, "a /* b\n c");
    assert_eq!(codes(&diags), ["E0003"]);
    assert_eq!(diags[0].message, "unterminated block comment");
    assert_eq!(diags[0].primary_span(), Some(Span::new(F, 2..4)));
    assert_eq!(toks, vec![(0, Token::Ident("a"), 1)]);
}

#[test]
fn lexes_doc_comments() {
    use Token::*;
    assert_eq!(
        tokens("/// outer\n//! inner\n///no space\n///\n////plain\n//// plain\n///  two spaces\n//!"),
        vec![
            OuterDoc("outer"),
            InnerDoc("inner"),
            OuterDoc("no space"),
            OuterDoc(""),
            OuterDoc(" two spaces"),
            InnerDoc("")
        ]
    );
    assert_eq!(spans("x /// d\ny"), vec![(0, 1), (2, 7), (8, 9)]);
    assert_eq!(tokens("/// doc\r\nx"), vec![OuterDoc("doc"), Ident("x")]);
}

#[test]
fn unknown_characters_are_reported_and_lexing_goes_on() {
    let (toks, diags) = tokenize(F, "a @ b # c $é d");
    let toks: Vec<_> = toks.into_iter().map(|t| t.1).collect();
    assert_eq!(toks, vec![Token::Ident("a"), Token::Ident("b"), Token::Ident("c"), Token::Ident("d")]);
    assert_eq!(codes(&diags), ["E0001"; 4]);
    let messages: Vec<_> = diags.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        ["unknown character `@`", "unknown character `#`", "unknown character `$`", "unknown character `é`"]
    );
    let spans: Vec<_> = diags.iter().map(|d| d.primary_span().unwrap().range()).collect();
    assert_eq!(spans, [2..3, 6..7, 10..11, 11..13]);
    // Single `&` and `|`.
    let (_, diags) = tokenize(F, "a & b | c");
    assert_eq!(codes(&diags), ["E0001", "E0001"]);
    // Control characters are shown escaped.
    let (_, diags) = tokenize(F, "a \u{0} b");
    assert_eq!(diags[0].message, "unknown character `\\u{0}`");
}

#[test]
fn describes_tokens() {
    assert_eq!(Token::Ident("foo").describe(), "identifier `foo`");
    assert_eq!(Token::Plus.describe(), "`+`");
    assert_eq!(Token::PlusAssign.describe(), "`+=`");
    assert_eq!(Token::Float("1.5").describe(), "float literal");
    assert_eq!(Token::Int("1").describe(), "integer literal");
    assert_eq!(Token::Str("x".into()).describe(), "string literal");
    assert_eq!(Token::If.describe(), "keyword `if`");
    assert_eq!(Token::Type(TypeName::Vec3).describe(), "type `vec3`");
}

// ---------------------------------------------------------------- parser

#[test]
fn parses_items() {
    assert_eq!(items_of(""), "");
    assert_eq!(items_of("import \"a.shade\";"), "(import \"a.shade\")");
    assert_eq!(items_of("surface s() {}"), "(surface s () {})");
    assert_eq!(
        items_of("float f(float a, int b = 2,) { return a; }"),
        "(fn float f ((float a) (int b 2)) {(return a)})"
    );
    assert_eq!(items_of("material m(color c,) {}"), "(fn material m ((color c)) {})");
    assert_eq!(
        items_of("import \"x\"; surface a(float f = 1.0) { } vec3 g() { }"),
        "(import \"x\")\n(surface a ((float f 1.0)) {})\n(fn vec3 g () {})"
    );
}

#[test]
fn item_spans() {
    let text = "import \"a.shade\";\nsurface s(float x = 1) { return x; }";
    let (ast, diags) = parse(F, text);
    assert!(diags.is_empty());
    let Item::Import(i) = &ast.items[0] else { panic!() };
    assert_eq!(i.span.range(), 0..17);
    assert_eq!(i.path_span.range(), 7..16);
    let Item::Surface(s) = &ast.items[1] else { panic!() };
    assert_eq!(&text[s.span.range()], "surface s(float x = 1) { return x; }");
    assert_eq!(&text[s.name.span.range()], "s");
    assert_eq!(&text[s.params[0].span.range()], "float x = 1");
    assert_eq!(&text[s.params[0].ty.span.range()], "float");
    assert_eq!(&text[s.body.span.range()], "{ return x; }");
    assert_eq!(&text[s.body.stmts[0].span.range()], "return x;");
    assert!(s.params[0].name.span.file == F);
}

#[test]
fn parses_statements() {
    check_stmts("float x;", "(decl float x)");
    check_stmts("vec3 p = P * 2;", "(decl vec3 p (* P 2))");
    check_stmts("x = 1; x += 2; x -= 3; x *= 4; x /= 5;", "(= x 1) (+= x 2) (-= x 3) (*= x 4) (/= x 5)");
    check_stmts("c.rgb = c.bgr;", "(= (. c rgb) (. c bgr))");
    check_stmts("return;", "(return)");
    check_stmts("return 1;", "(return 1)");
    check_stmts("{ x = 1; { } }", "{(= x 1) {}}");
    check_stmts("f(x); m.normal(n);", "(expr (call f x)) (expr (method m normal n))");
    check_stmts("if (a) x = 1;", "(if a (= x 1))");
    check_stmts("if (a) x = 1; else { x = 2; }", "(if a (= x 1) {(= x 2)})");
    check_stmts("if (a) if (b) x = 1; else x = 2;", "(if a (if b (= x 1) (= x 2)))");
    check_stmts("if (a) if (b) x = 1; else x = 2; else x = 3;", "(if a (if b (= x 1) (= x 2)) (= x 3))");
    check_stmts("if (a) x = 1; else if (b) x = 2; else x = 3;", "(if a (= x 1) (if b (= x 2) (= x 3)))");
    check_stmts("if (a) { if (b) x = 1; } else x = 2;", "(if a {(if b (= x 1))} (= x 2))");
    check_stmts("if (a) if (b) if (c) x = 1; else x = 2;", "(if a (if b (if c (= x 1) (= x 2))))");
    check_stmts("color(1, 0, 0);", "(expr (call color 1 0 0))");
    check_stmts("float(i).x = 1;", "(= (. (call float i) x) 1)");
}

#[test]
fn statement_spans() {
    let text = "float f() { if (a) x = 1; else x = 2; }";
    let (ast, _) = parse(F, text);
    let Item::Function(f) = &ast.items[0] else { panic!() };
    let s = &f.body.stmts[0];
    assert_eq!(&text[s.span.range()], "if (a) x = 1; else x = 2;");
    let StmtKind::If { cond, then_branch, else_branch } = &s.kind else { panic!() };
    assert_eq!(&text[ast.expr(*cond).span.range()], "a");
    assert_eq!(&text[then_branch.span.range()], "x = 1;");
    assert_eq!(&text[else_branch.as_ref().unwrap().span.range()], "x = 2;");
}

#[test]
fn parses_expressions() {
    check_expr("1", "1");
    check_expr("2.5e3", "2.5e3");
    check_expr("\"a\\n\"", "\"a\\n\"");
    check_expr("true", "true");
    check_expr("false", "false");
    check_expr("x", "x");
    check_expr("(x)", "(paren x)");
    check_expr("f()", "(call f)");
    check_expr("f(1, 2,)", "(call f 1 2)");
    check_expr("phong(kd: c, ks: 0.35, q: 50.0)", "(call phong kd:c ks:0.35 q:50.0)");
    check_expr("f(a, b: c,)", "(call f a b:c)");
    check_expr("color(1, 0, 0)", "(call color 1 0 0)");
    check_expr("vec3(p)", "(call vec3 p)");
    check_expr("float(i)", "(call float i)");
    check_expr("material(x)", "(call material x)");
    check_expr("p.xy", "(. p xy)");
    check_expr("p.xyz.x", "(. (. p xyz) x)");
    check_expr("m.normal(n)", "(method m normal n)");
    check_expr("m.normal(n).tint(c: c)", "(method (method m normal n) tint c:c)");
    check_expr("f(x).y", "(. (call f x) y)");
    check_expr("(a + b).x", "(. (paren (+ a b)) x)");
    check_expr("color(1).r", "(. (call color 1) r)");
    check_expr("-x", "(- x)");
    check_expr("+x", "(+ x)");
    check_expr("!x", "(! x)");
    check_expr("- -x", "(- (- x))");
    check_expr("-p.x", "(- (. p x))");
    check_expr("!f(x)", "(! (call f x))");
    check_expr("c ? a : b", "(? c a b)");
    check_expr("f(c ? a : b)", "(call f (? c a b))");
    check_expr("f(k: c ? a : b)", "(call f k:(? c a b))");
}

#[test]
fn precedence_and_associativity() {
    check_expr("a + b * c", "(+ a (* b c))");
    check_expr("a * b + c", "(+ (* a b) c)");
    check_expr("a - b - c", "(- (- a b) c)");
    check_expr("a / b / c", "(/ (/ a b) c)");
    check_expr("a % b * c", "(* (% a b) c)");
    check_expr("a + b < c * d", "(< (+ a b) (* c d))");
    check_expr("a < b == c >= d", "(== (< a b) (>= c d))");
    check_expr("a < b < c", "(< (< a b) c)");
    check_expr("a == b != c", "(!= (== a b) c)");
    check_expr("a && b == c", "(&& a (== b c))");
    check_expr("a || b && c", "(|| a (&& b c))");
    check_expr("a && b || c", "(|| (&& a b) c)");
    check_expr("!a && b || c", "(|| (&& (! a) b) c)");
    check_expr("-a * b", "(* (- a) b)");
    check_expr("-a.x * -b", "(* (- (. a x)) (- b))");
    check_expr("a || b ? c : d", "(? (|| a b) c d)");
    check_expr("a ? b : c ? d : e", "(? a b (? c d e))");
    check_expr("a ? b ? c : d : e", "(? a (? b c d) e)");
    check_expr("(a + b) * c", "(* (paren (+ a b)) c)");
    check_expr("a <= b && c > d", "(&& (<= a b) (> c d))");
    check_expr("1 - -1", "(- 1 (- 1))");
}

#[test]
fn expression_spans() {
    let text = "float f() { return -(a + b.x) * g(c, k: d); }";
    let (ast, diags) = parse(F, text);
    assert!(diags.is_empty());
    let shown: Vec<&str> = ast.exprs.iter().map(|e| &text[e.span.range()]).collect();
    for want in
        ["a", "b", "b.x", "a + b.x", "(a + b.x)", "-(a + b.x)", "g(c, k: d)", "-(a + b.x) * g(c, k: d)", "c", "d"]
    {
        assert!(shown.contains(&want), "no expression spans {want:?}: {shown:?}");
    }
    let Some(Expr { kind: ExprKind::Call { callee, args }, .. }) =
        ast.exprs.iter().find(|e| matches!(e.kind, ExprKind::Call { .. }))
    else {
        panic!()
    };
    assert_eq!(&text[callee.span.range()], "g");
    assert_eq!(&text[args[1].span.range()], "k: d");
    assert_eq!(&text[args[1].name.as_ref().unwrap().span.range()], "k");
    // A constructor's callee spans the type keyword.
    let text = "float f() { return vec3(1); }";
    let (ast, _) = parse(F, text);
    let callee = ast
        .exprs
        .iter()
        .find_map(|e| match &e.kind {
            ExprKind::Call { callee, .. } => Some(callee),
            _ => None,
        })
        .unwrap();
    assert_eq!(callee.name, "vec3");
    assert_eq!(&text[callee.span.range()], "vec3");
}

#[test]
fn doc_comments_attach_to_items() {
    let text = "//! The file.\n//! Second line.\n\n/// A surface.\n///  Indented.\nsurface s() { /// stray\n }\n\
                import \"a\";\n/// A function.\n// plain comment between\nfloat f() {}\n////not a doc\nint g() {}";
    let (ast, diags) = parse(F, text);
    assert!(diags.is_empty(), "{}", show_diags(&diags));
    assert_eq!(ast.inner_docs, ["The file.", "Second line."]);
    let docs: Vec<Vec<String>> = ast
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Surface(f) | Item::Function(f) => Some(f.docs.clone()),
            Item::Import(_) => None,
        })
        .collect();
    assert_eq!(
        docs,
        vec![vec!["A surface.".to_string(), " Indented.".to_string()], vec!["A function.".to_string()], vec![]]
    );
}

#[test]
fn parameters_take_docs_and_metadata() {
    let text = "surface s(\n    /// How big.\n    /// In metres.\n    float size = 2.0 [[ min = -1, max = 1e3, label = \"Size\", widget = slider ]],\n\
                color c [[ widget = color, choices = [\"a\", \"b\",], ]],\n    int n = 1,\n) { return phong(); }";
    let (ast, diags) = parse(F, text);
    assert!(diags.is_empty(), "{}", show_diags(&diags));
    let Item::Surface(f) = &ast.items[0] else { panic!() };
    assert_eq!(f.params[0].docs, ["How big.", "In metres."]);
    assert!(f.params[1].docs.is_empty() && f.params[2].meta.is_none());
    let meta = f.params[0].meta.as_ref().expect("metadata");
    assert_eq!(&text[meta.span.range()], "[[ min = -1, max = 1e3, label = \"Size\", widget = slider ]]");
    let shown: Vec<(String, String)> = meta
        .entries
        .iter()
        .map(|e| {
            let v = match &e.value.kind {
                MetaValueKind::Number(n) => n.clone(),
                MetaValueKind::Str(s) => format!("{s:?}"),
                MetaValueKind::Name(n) => n.clone(),
                other => format!("{other:?}"),
            };
            (e.key.name.clone(), v)
        })
        .collect();
    let want = [("min", "-1"), ("max", "1e3"), ("label", "\"Size\""), ("widget", "slider")];
    assert_eq!(shown, want.map(|(k, v)| (k.to_string(), v.to_string())));
    let meta = f.params[1].meta.as_ref().expect("metadata");
    assert!(matches!(&meta.entries[0].value.kind, MetaValueKind::Name(n) if n == "color"));
    let MetaValueKind::List(items) = &meta.entries[1].value.kind else { panic!() };
    assert_eq!(items.len(), 2);
    assert_eq!(&text[meta.entries[1].span.range()], "choices = [\"a\", \"b\",]");
}

#[test]
fn bad_metadata_is_one_syntax_error() {
    let text = "surface s(float k = 1 [[ min = 1 + 2 ]]) { return phong(); }";
    let (ast, diags) = parse(F, text);
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    let Item::Surface(f) = &ast.items[0] else { panic!("{:?}", ast.items) };
    assert_eq!(f.params[0].name.name, "k");
}

// ---------------------------------------------------------------- errors

#[test]
fn reports_unexpected_token() {
    let text = "float f() { x = 1 }";
    let (_, diags) = diags_of(text);
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    let d = &diags[0];
    assert!(d.message.starts_with("expected one of "), "{}", d.message);
    assert!(d.message.contains("`;`"), "{}", d.message);
    assert!(d.message.ends_with("found `}`"), "{}", d.message);
    assert_eq!(d.primary_span(), Some(Span::new(F, 18..19)));

    let (_, diags) = diags_of("float f() { float = 2; }");
    assert_eq!(diags[0].message, "expected an identifier or `(`, found `=`");
    assert_eq!(diags[0].labels[0].message, "expected an identifier or `(`");
    let (_, diags) = diags_of("surface s(float) {}");
    assert_eq!(diags[0].message, "expected an identifier, found `)`");

    let (_, diags) = diags_of("float f() { return ; } ;");
    assert_eq!(diags[0].message, "expected an item, found `;`");
    let (_, diags) = diags_of("float f() { x = ; }");
    assert_eq!(diags[0].message, "expected an expression, found `;`");
    let (_, diags) = diags_of("float f() { return x y; }");
    assert_eq!(diags[0].message, "expected one of `;`, `.`, `(`, or an operator, found identifier `y`");
    let (_, diags) = diags_of("float f() { if x }");
    assert_eq!(diags[0].message, "expected `(`, found identifier `x`");
    let (_, diags) = diags_of("float f() { ) }");
    assert_eq!(diags[0].message, "expected a statement or `}`, found `)`");
}

#[test]
fn reports_unexpected_end_of_file() {
    let text = "surface s() { float x = 1;\n";
    let (_, diags) = diags_of(text);
    assert_eq!(codes(&diags), ["E0102"], "{}", show_diags(&diags));
    assert_eq!(diags[0].message, "unexpected end of file");
    assert_eq!(diags[0].primary_span(), Some(Span::new(F, text.len()..text.len())));
    assert_eq!(diags[0].labels[0].message, "expected a statement or `}`");
}

#[test]
fn keeps_items_before_a_fatal_error() {
    let (ast, diags) = diags_of("float f() { return 1; }\nsurface s(");
    assert_eq!(codes(&diags), ["E0102"]);
    assert_eq!(Sexp::new(&ast).items(), "(fn float f () {(return 1)})");
}

#[test]
fn recovers_in_statements() {
    let (ast, diags) = diags_of("float f() { x = 1 + ; y = 2; return y; }");
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    assert_eq!(Sexp::new(&ast).items(), "(fn float f () {(= x (+ 1 <error>)) (= y 2) (return y)})");

    let (ast, diags) = diags_of("float f() { if a { x = 1; } return 2; }");
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    assert_eq!(Sexp::new(&ast).items(), "(fn float f () {<error> (return 2)})");

    let (ast, diags) = diags_of("float f() { x = g(1, , 2); return 2; }");
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    assert_eq!(Sexp::new(&ast).items(), "(fn float f () {(= x (call g 1 <error> 2)) (return 2)})");

    let (ast, diags) = diags_of("float f() { x = 1; return x }\nfloat g() { }");
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    assert_eq!(Sexp::new(&ast).items(), "(fn float f () {(= x 1) <error>})\n(fn float g () {})");
}

#[test]
fn recovers_in_items() {
    let (ast, diags) = diags_of("float x = 1;\nsurface 3s() { return 1; }\nfloat g() { }");
    assert_eq!(codes(&diags), ["E0101", "E0101"], "{}", show_diags(&diags));
    assert_eq!(Sexp::new(&ast).items(), "(fn float g () {})");
}

#[test]
fn each_error_is_reported_once() {
    let text = "\
import \"a.shade\"
surface s(float a = 1.0) {
    float x = 1 +;
    vec3 p = vec3(1, 2 3);
    if (x > ) x = 1.;
    return phong(kd: color(0.5), ks: );
}
float g(float h, { return h; }
float ridge(float h) { return 1 - abs(h) }
";
    let (ast, diags) = diags_of(text);
    assert_eq!(codes(&diags), ["E0101"; 7], "{}", show_diags(&diags));
    let lines: Vec<usize> =
        diags.iter().map(|d| text[..d.primary_span().unwrap().start as usize].matches('\n').count() + 1).collect();
    assert_eq!(lines, [2, 3, 4, 5, 6, 8, 9]);
    // The items around the errors are kept.
    let names: Vec<&str> = ast
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Surface(f) | Item::Function(f) => Some(f.name.name.as_str()),
            Item::Import(_) => None,
        })
        .collect();
    assert_eq!(names, ["s", "ridge"]);
    assert!(matches!(ast.items[0], Item::Import(_)));
}

#[test]
fn five_errors_in_five_statements_or_items() {
    let text = "\
surface s(float a = 1.0) {
    float x = 1 +;
    vec3 p = vec3(1, 2 3);
    if (x > ) x = 1.;
    return phong(kd: color(0.5), ks: 0.5);
}
float g(float h, { return h; }
float ridge(float h) { return 1 - abs(h) }
";
    let (ast, diags) = diags_of(text);
    assert_eq!(codes(&diags), ["E0101"; 5], "{}", show_diags(&diags));
    let lines: Vec<usize> =
        diags.iter().map(|d| text[..d.primary_span().unwrap().start as usize].matches('\n').count() + 1).collect();
    assert_eq!(lines, [2, 3, 4, 7, 8]);
    assert_eq!(ast.items.len(), 2);
}

#[test]
fn a_stray_brace_is_one_diagnostic() {
    // At the top level: the next item is kept.
    let (ast, diags) = diags_of("float f() { return 1; }\n}\nfloat g() { return 2; }");
    assert_eq!(show_diags(&diags), "E0101 unexpected closing `}` @Some(24..25)");
    assert_eq!(ast.items.len(), 2);
    // A `}` too many inside a function: the statements after it are outside
    // any function, up to the function's own `}`; one diagnostic says so.
    let text = "float f() {\n    if (a) { x = 1; } }\n    float y = 2;\n    return y;\n}\nfloat g() { return 1; }";
    let (ast, diags) = diags_of(text);
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    assert_eq!(diags[0].message, "unexpected closing `}`");
    assert_eq!(diags[0].labels[1].message, "`f` already ends here");
    assert_eq!(diags[0].labels[1].span.range(), 34..35);
    assert_eq!(Sexp::new(&ast).items(), "(fn float f () {(if a {(= x 1)})})\n(fn float g () {(return 1)})");
}

#[test]
fn a_missing_closing_brace_is_one_diagnostic() {
    let text = "surface s() {\n    float x = 1;\n\nsurface t() { return 1; }\nfloat g() { return 2; }";
    let (ast, diags) = diags_of(text);
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    assert_eq!(diags[0].message, "expected `}`, found keyword `surface`");
    assert_eq!(diags[0].labels[1].message, "this `{` is not closed");
    assert_eq!(diags[0].labels[1].span.range(), 12..13);
    assert_eq!(
        Sexp::new(&ast).items(),
        "(surface s () {(decl float x 1)})\n(surface t () {(return 1)})\n(fn float g () {(return 2)})"
    );
    // Before a function.
    let (ast, diags) = diags_of("float f() { if (a) { x = 1; }\nfloat g() { return 2; }");
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    assert_eq!(ast.items.len(), 2);
    // A C++-style declaration is not taken for a function.
    let (ast, diags) = diags_of("float f() { vec3 p(1, 2, 3); return 1; }");
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    assert_eq!(Sexp::new(&ast).items(), "(fn float f () {<error> (return 1)})");
    // At the end of the file, the open braces are labelled.
    let (_, diags) = diags_of("surface s() {\n    if (a) {\n        x = 1;\n");
    assert_eq!(codes(&diags), ["E0102"]);
    let unclosed: Vec<_> = diags[0].labels.iter().filter(|l| !l.primary).map(|l| l.span.range()).collect();
    assert_eq!(unclosed, [25..26, 12..13]);
}

#[test]
fn a_missing_opening_brace_is_one_diagnostic() {
    let (ast, diags) = diags_of("float f(float x)\n    float y = x;\n    return y;\n}\nfloat g() { return 2; }");
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    assert_eq!(diags[0].message, "expected `{`, found type `float`");
    assert_eq!(
        Sexp::new(&ast).items(),
        "(fn float f ((float x)) {(decl float y x) (return y)})\n(fn float g () {(return 2)})"
    );
}

#[test]
fn one_error_per_statement() {
    // The second error of a statement follows from the first.
    let (_, diags) = diags_of("float f() { x = g(1 2, 3 4); y = ; }");
    assert_eq!(codes(&diags), ["E0101", "E0101"], "{}", show_diags(&diags));
    assert_eq!(diags[0].primary_span().unwrap().range(), 20..21);
    assert_eq!(diags[1].primary_span().unwrap().range(), 33..34);
    // An `else` whose `if` an earlier error broke.
    let (_, diags) = diags_of("float f() { float x\n if (a) x = 1; else x = 2; return x; }");
    assert_eq!(codes(&diags), ["E0101"], "{}", show_diags(&diags));
    // But an `else` without any `if` is reported.
    let (_, diags) = diags_of("float f() { x = 1; else x = 2; }");
    assert_eq!(diags[0].message, "expected a statement or `}`, found keyword `else`");
}

#[test]
fn lexing_errors_are_not_reported_twice() {
    // The parser does not report the token after a dropped character...
    let (_, diags) = diags_of("float f() { float x = 1 @ 2; return x; }");
    assert_eq!(codes(&diags), ["E0001"], "{}", show_diags(&diags));
    let (_, diags) = diags_of("float f() { float \u{e9} = 1.0; return 1; }");
    assert_eq!(codes(&diags), ["E0001"], "{}", show_diags(&diags));
    // ...nor the end of a file an unterminated string or comment ate...
    let (_, diags) = diags_of("float f() { return \"abc; }");
    assert_eq!(codes(&diags), ["E0002"], "{}", show_diags(&diags));
    let (_, diags) = diags_of("float f() { return 1; /* }");
    assert_eq!(codes(&diags), ["E0003"], "{}", show_diags(&diags));
    // ...nor the `}` whose `{` a string swallowed.
    let text = "surface s(texture t = \"a.png) {\n    return phong(kd: sample(t, uv));\n}\nfloat g() { return 1; }";
    let (ast, diags) = diags_of(text);
    assert_eq!(codes(&diags), ["E0002"], "{}", show_diags(&diags));
    assert_eq!(Sexp::new(&ast).items(), "(fn float g () {(return 1)})");
    // A later error is still reported.
    let (_, diags) = diags_of("float f() { float x = 1 @ 2; x = ; return x; }");
    assert_eq!(codes(&diags), ["E0001", "E0101"], "{}", show_diags(&diags));
}

#[test]
fn lexer_errors_do_not_stop_parsing() {
    let (ast, diags) = diags_of("float f() { float x = 1 @ + 2; return \"a\\q\"; }\nfloat g() {}");
    assert_eq!(codes(&diags), ["E0001", "E0004"], "{}", show_diags(&diags));
    assert_eq!(Sexp::new(&ast).items(), "(fn float f () {(decl float x (+ 1 2)) (return \"aq\")})\n(fn float g () {})");
}

#[test]
fn never_panics_on_nasty_inputs() {
    let nasty = [
        "",
        "}",
        "{",
        ")",
        "\"abc",
        "x = \"abc",
        "surface",
        "surface s",
        "surface s(",
        "surface s() {",
        "surface s() { return",
        "(((",
        ")))",
        "float",
        "import",
        "import \"x\"",
        "/*",
        "/* never closed",
        "@#$",
        "é",
        "\u{0}",
        "///",
        "//!",
        "1e",
        ";;;;",
        "float f() { else }",
        "float f() { if (a) else b; }",
        "float f() { return ? : ; }",
        "float f(,) {}",
        "float f(float) {}",
        "float f() { x.(); }",
        "float f() { x: 1; }",
        "float f() { f(a:); }",
        "float f() { } } } {",
        "surface s() { return 1; } surface",
        "\"\\",
        "float f() { \"\n\" }",
    ];
    for text in nasty {
        let result = std::panic::catch_unwind(|| parse(F, text));
        let Ok((_, diags)) = result else { panic!("parse panicked on {text:?}") };
        if !text.is_empty() && text != "///" && text != "//!" {
            assert!(!diags.is_empty(), "no diagnostic for {text:?}");
        }
        for d in &diags {
            let span = d.primary_span().expect("every diagnostic has a primary label");
            assert!(span.start <= span.end && span.end as usize <= text.len(), "{text:?}: {d:?}");
            assert!(!d.message.ends_with('.'), "{}", d.message);
        }
    }
}

#[test]
fn every_prefix_of_an_example_parses_without_panic() {
    let text = EXAMPLE;
    for end in (0..=text.len()).filter(|&i| text.is_char_boundary(i)) {
        let _ = parse(F, &text[..end]);
    }
}

// ---------------------------------------------------------------- deep input

fn on_small_stack(f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new().stack_size(2 << 20).spawn(f).unwrap().join().unwrap();
}

#[test]
fn deep_parentheses_do_not_overflow() {
    on_small_stack(|| {
        let n = 10_000;
        let text = format!("float f() {{ return {}1{}; }}", "(".repeat(n), ")".repeat(n));
        let (ast, diags) = parse(F, &text);
        assert!(diags.is_empty(), "{}", show_diags(&diags));
        assert_eq!(ast.exprs.len(), n + 1);
        let parens = ast.exprs.iter().filter(|e| matches!(e.kind, ExprKind::Paren(_))).count();
        assert_eq!(parens, n);
    });
}

#[test]
fn long_sums_do_not_overflow() {
    on_small_stack(|| {
        let n = 100_000;
        let text = format!("float f() {{ return {}; }}", vec!["1"; n].join(" + "));
        let (ast, diags) = parse(F, &text);
        assert!(diags.is_empty(), "{}", show_diags(&diags));
        assert_eq!(ast.exprs.len(), 2 * n - 1);
        // Left-associative: the root's left operand is the sum of n - 1 terms.
        let Item::Function(f) = &ast.items[0] else { panic!() };
        let StmtKind::Return(Some(root)) = f.body.stmts[0].kind else { panic!() };
        let ExprKind::Binary(BinOp::Add, lhs, rhs) = ast.expr(root).kind else { panic!() };
        assert_eq!(ast.expr(rhs).span.range(), text.len() - 4..text.len() - 3);
        assert!(matches!(ast.expr(lhs).kind, ExprKind::Binary(BinOp::Add, _, _)));
    });
}

#[test]
fn deep_unary_and_ternary_chains_do_not_overflow() {
    on_small_stack(|| {
        let n = 10_000;
        let text = format!("float f() {{ return {}x; }}", "-".repeat(n));
        let (ast, diags) = parse(F, &text);
        assert!(diags.is_empty(), "{}", show_diags(&diags));
        assert_eq!(ast.exprs.len(), n + 1);
        let text = format!("float f() {{ return {}0; }}", "c ? 1 : ".repeat(n));
        let (_, diags) = parse(F, &text);
        assert!(diags.is_empty(), "{}", show_diags(&diags));
    });
}

// ---------------------------------------------------------------- examples

const EXAMPLE: &str = r#"//! Perlin's marble: a colour map of sin(x + turbulence).
surface marble(
    color vein   = color(0.20, 0.12, 0.25),
    color stone  = color(0.92, 0.90, 0.86),
    float scale  = 3.0,
    int   octaves = 6,
) {
    float t = turbulence(P * scale, octaves);
    float s = 0.5 + 0.5 * sin(scale * P.x + gain * t);
    return phong(kd: spline(s, vein, stone, stone, vein), ks: 0.35, q: 50.0);
}
import "marble.shade";
/// A floor.
surface checker_floor(float freq = 8.0) {
    material black = phong(kd: color(0.02), ks: 0.8, q: 200.0);
    return checker(uv * freq, marble(scale: 2.0), black);
}
surface dusty(texture albedo = "textures/brick_albedo.png", vec2 bricks = vec2(4.0, 8.0)) {
    vec2 st = uv * bricks;
    material brick = phong(kd: sample(albedo, st), ks: 0.05, q: 8.0)
                        .normal(tangent_space(sample_normal(bumps, st)));
    float x;
    if (st.x > 1.) x = 1.; else if (st.y < .5) { x += 2e-3; } else x = -x;
    color lit = hp.z > 0.0 ? sample(slide, hp.xy / hp.z, wrap: clamp) : color(0.0);
    return layer(mix(brick, joint, mortar), phong(kd: color(0.6, 0.55, 0.45)), !a && b || c);
}
float ridge(float h, float offset = 1.0) { return offset - abs(h); }
"#;

#[test]
fn parses_the_examples() {
    let (ast, diags) = parse(F, EXAMPLE);
    assert!(diags.is_empty(), "{}", show_diags(&diags));
    assert_eq!(ast.inner_docs, ["Perlin's marble: a colour map of sin(x + turbulence)."]);
    let out = Sexp::new(&ast).items();
    let expected = "\
(surface marble ((color vein (call color 0.20 0.12 0.25)) (color stone (call color 0.92 0.90 0.86)) (float scale 3.0) (int octaves 6)) \
{(decl float t (call turbulence (* P scale) octaves)) \
(decl float s (+ 0.5 (* 0.5 (call sin (+ (* scale (. P x)) (* gain t)))))) \
(return (call phong kd:(call spline s vein stone stone vein) ks:0.35 q:50.0))})
(import \"marble.shade\")
(surface checker_floor ((float freq 8.0)) \
{(decl material black (call phong kd:(call color 0.02) ks:0.8 q:200.0)) \
(return (call checker (* uv freq) (call marble scale:2.0) black))})
(surface dusty ((texture albedo \"textures/brick_albedo.png\") (vec2 bricks (call vec2 4.0 8.0))) \
{(decl vec2 st (* uv bricks)) \
(decl material brick (method (call phong kd:(call sample albedo st) ks:0.05 q:8.0) normal (call tangent_space (call sample_normal bumps st)))) \
(decl float x) \
(if (> (. st x) 1.) (= x 1.) (if (< (. st y) .5) {(+= x 2e-3)} (= x (- x)))) \
(decl color lit (? (> (. hp z) 0.0) (call sample slide (/ (. hp xy) (. hp z)) wrap:clamp) (call color 0.0))) \
(return (call layer (call mix brick joint mortar) (call phong kd:(call color 0.6 0.55 0.45)) (|| (&& (! a) b) c)))})
(fn float ridge ((float h) (float offset 1.0)) {(return (- offset (call abs h)))})";
    assert_eq!(out, expected);
    let docs: Vec<_> = ast
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Surface(f) => Some((f.name.name.as_str(), f.docs.clone())),
            _ => None,
        })
        .collect();
    assert_eq!(docs[1], ("checker_floor", vec!["A floor.".to_string()]));
    assert!(docs[0].1.is_empty());
}

#[test]
fn parses_the_example_files() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaders");
    let Ok(entries) = std::fs::read_dir(&dir) else { return };
    let mut parsed = 0;
    for entry in entries.flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "shade") {
            let text = std::fs::read_to_string(&path).unwrap();
            let (ast, diags) = parse(F, &text);
            assert!(diags.is_empty(), "{}:\n{}", path.display(), show_diags(&diags));
            assert!(!ast.items.is_empty(), "{}", path.display());
            parsed += 1;
        }
    }
    assert!(parsed > 0, "no .shade file in {}", dir.display());
}

/// A small deterministic generator (xorshift), to throw token soup at the
/// parser.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

#[test]
fn token_soup_never_panics() {
    const PIECES: &[&str] = &[
        "float", "vec3", "color", "x", "f", "(", ")", "{", "}", ";", "=", "+=", "+", "-", "*", "!", "&&", "<", "?",
        ":", ",", ".", "1", "2.5", "1e", "\"s\"", "\"a\\q\"", "\"", "if", "else", "return", "surface", "import",
        "true", "@", "é", "/*", "*/", "//", "///", "//!", "\n", " ",
    ];
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    for _ in 0..3000 {
        let len = rng.below(40);
        let text: String = (0..len).map(|_| PIECES[rng.below(PIECES.len())]).collect::<Vec<_>>().join(" ");
        let result = std::panic::catch_unwind(|| parse(F, &text));
        let Ok((ast, diags)) = result else { panic!("parse panicked on {text:?}") };
        for d in &diags {
            let span = d.primary_span().expect("every diagnostic has a primary label");
            assert!(span.start <= span.end && span.end as usize <= text.len(), "{text:?}: {d:?}");
        }
        for e in &ast.exprs {
            assert!(e.span.start <= e.span.end && e.span.end as usize <= text.len(), "{text:?}: {e:?}");
        }
    }
}

#[test]
fn deeply_nested_statements_are_an_error_not_an_overflow() {
    on_small_stack(|| {
        let n = 10_000;
        let text = format!("float f() {{ {} }}\nfloat g() {{ return 1; }}", "{".repeat(n) + &"}".repeat(n));
        let (ast, diags) = parse(F, &text);
        assert_eq!(codes(&diags), ["E0105"], "{}", show_diags(&diags));
        assert_eq!(Sexp::new(&ast).items(), "(fn float f () {})\n(fn float g () {(return 1)})");
        let text = format!("float f() {{ {} x = 1; }}", "if (a) ".repeat(n));
        let (_, diags) = parse(F, &text);
        assert_eq!(codes(&diags), ["E0105"], "{}", show_diags(&diags));
        let text = format!("float f() {{ if (a) x = 1; {} else x = 2; }}", "else if (a) x = 1; ".repeat(n));
        let (_, diags) = parse(F, &text);
        assert_eq!(codes(&diags), ["E0105"], "{}", show_diags(&diags));
        // At the limit, all is well.
        let n = crate::MAX_STATEMENT_DEPTH;
        let text = format!("float f() {{ {} }}", "{".repeat(n) + &"}".repeat(n));
        let (_, diags) = parse(F, &text);
        assert!(diags.is_empty(), "{}", show_diags(&diags));
    });
}

/// One slip gives one diagnostic, or two where the recovery cannot tell
/// (never the cascade of an item's statements parsed as items).
#[test]
fn one_missing_or_doubled_token_gives_at_most_two_diagnostics() {
    let (toks, _) = tokenize(F, EXAMPLE);
    let mut counts = [0usize; 3];
    for &(l, ref token, r) in &toks {
        if matches!(token, Token::OuterDoc(_) | Token::InnerDoc(_)) {
            continue;
        }
        for text in [format!("{}{}", &EXAMPLE[..l], &EXAMPLE[r..]), format!("{} {}", &EXAMPLE[..r], &EXAMPLE[l..])] {
            let (_, diags) = parse(F, &text);
            assert!(diags.len() <= 2, "{text}\n{}", show_diags(&diags));
            counts[diags.len()] += 1;
        }
    }
    // Most slips give exactly one.
    assert!(counts[1] > 10 * counts[2], "{counts:?}");
}

/// Inputs that defeat the recovery heuristics must not make them quadratic.
#[test]
fn pathological_inputs_parse_in_linear_time() {
    let n = 20_000;
    let inputs = [
        "float a ( ".repeat(n),
        "@ x ; ".repeat(n),
        "} float f() { } } ".repeat(n),
        "\"{\n} ".repeat(n),
        "float f() { x = (1 2) ; else ; }".repeat(n / 4),
        "if ( ".repeat(n),
        "{ ".repeat(n),
    ];
    for text in &inputs {
        let start = std::time::Instant::now();
        let (_, diags) = parse(F, text);
        let took = start.elapsed();
        assert!(!diags.is_empty());
        assert!(took.as_secs_f64() < 10.0, "{:?} took {took:?}", &text[..20]);
        eprintln!("{:?}: {} diagnostics in {took:?}", &text[..12], diags.len());
    }
}

#[test]
fn parses_for_loops_break_and_continue() {
    check_stmts("for (int i = 0; i < 4; i += 1) { break; }", "(for (decl int i 0) (< i 4) (+= i 1) {(break)})");
    check_stmts("for (int i = 8; i > 0; i--) continue;", "(for (decl int i 8) (> i 0) (-= i 1) (continue))");
    check_stmts(
        "for (int i = 0; i < 2; i++) if (P.x > 0.0) x = 1; else x = 2;",
        "(for (decl int i 0) (< i 2) (+= i 1) (if (> (. P x) 0.0) (= x 1) (= x 2)))",
    );
}

#[test]
fn while_and_do_are_one_error_each() {
    let (_, diags) = diags_of("float f() { while (x < 1) { x += 1; } do { x = 2; } while (x > 0); return x; }");
    assert_eq!(codes(&diags), vec!["E0107", "E0107"], "{}", show_diags(&diags));
    let (_, diags) = diags_of("float f() { while (x < 1); return x; }");
    assert_eq!(codes(&diags), vec!["E0107"], "{}", show_diags(&diags));
}

#[test]
fn foreign_type_names_are_one_error_each_and_read_as_the_type_meant() {
    let (ast, diags) = diags_of("point f(normal n) { half h = 0.5; vector v = n * h; return v; }");
    assert_eq!(codes(&diags), vec!["E0106"; 4], "{}", show_diags(&diags));
    assert_eq!(diags[0].help, vec!["use `vec3`".to_string()]);
    assert_eq!(diags[2].help, vec!["use `float`".to_string()]);
    let Some(Item::Function(f)) = ast.items.first() else { panic!("the function is kept") };
    assert_eq!(f.ret.map(|t| t.name), Some(TypeName::Vec3));
    assert_eq!(f.params[0].ty.name, TypeName::Vec3);
    let (_, diags) = diags_of("float f() { float y = 0.5f; return y; }");
    assert_eq!(codes(&diags), vec!["E0005"], "{}", show_diags(&diags));
}
