//! The front end never panics: random bytes, random token streams and
//! mutated examples always give a program or at least one diagnostic.
//!
//! `SHADEC_FUZZ_CASES` sets the number of cases of each property (10,000 by
//! default, so CI runs at least that many).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

use crate::common::{assert_sound, check_text, root};

fn cases() -> u32 {
    std::env::var("SHADEC_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(10_000)
}

fn runner() -> TestRunner {
    TestRunner::new(Config { cases: cases(), failure_persistence: None, ..Config::default() })
}

const VOCABULARY: &[&str] = &[
    "surface",
    "import",
    "if",
    "else",
    "return",
    "true",
    "false",
    "bool",
    "int",
    "float",
    "vec2",
    "vec3",
    "vec4",
    "color",
    "texture",
    "material",
    "P",
    "N",
    "uv",
    "time",
    "x",
    "y",
    "m",
    "noise",
    "fbm",
    "phong",
    "mix",
    "layer",
    "checker",
    "sample",
    "normal",
    "kd",
    "ks",
    "q",
    "clamp",
    "spline",
    "0",
    "1",
    "2147483648",
    "1.5",
    ".5",
    "1.",
    "2e-3",
    "1e39",
    "\"a.png\"",
    "\"",
    "+",
    "-",
    "*",
    "/",
    "%",
    "=",
    "+=",
    "-=",
    "*=",
    "/=",
    "==",
    "!=",
    "<",
    "<=",
    ">",
    ">=",
    "&&",
    "||",
    "!",
    "?",
    ":",
    ",",
    ";",
    ".",
    "(",
    ")",
    "{",
    "}",
    "//",
    "/*",
    "*/",
    "///",
    "//!",
    "@",
    "#",
    "é",
    "\n",
];

fn token_stream() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(VOCABULARY), 0..80).prop_map(|toks| toks.join(" "))
}

fn examples() -> Vec<String> {
    let dir = root().join("examples/shaders");
    let mut texts: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter(|e| e.path().extension().is_some_and(|x| x == "shade"))
                .filter_map(|e| std::fs::read_to_string(e.path()).ok())
                .collect()
        })
        .unwrap_or_default();
    texts.sort();
    if texts.is_empty() {
        texts.push("surface s(float f = 1.0) { return phong(kd: color(f)); }".into());
    }
    texts
}

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, &'static str),
    Duplicate(usize, usize),
    Swap(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0usize..40).prop_map(|(a, n)| Mutation::Delete(a, n)),
        (any::<usize>(), prop::sample::select(VOCABULARY)).prop_map(|(a, t)| Mutation::Insert(a, t)),
        (any::<usize>(), 0usize..60).prop_map(|(a, n)| Mutation::Duplicate(a, n)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
    ]
}

fn apply(text: &str, muts: &[Mutation]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for m in muts {
        let len = bytes.len().max(1);
        match *m {
            Mutation::Delete(a, n) => {
                let a = a % len;
                let b = (a + n).min(bytes.len());
                if a < b {
                    bytes.drain(a..b);
                }
            }
            Mutation::Insert(a, t) => {
                let a = (a % len).min(bytes.len());
                bytes.splice(a..a, t.bytes());
            }
            Mutation::Duplicate(a, n) => {
                let a = (a % len).min(bytes.len());
                let b = (a + n).min(bytes.len());
                let piece: Vec<u8> = bytes[a..b].to_vec();
                bytes.splice(b..b, piece);
            }
            Mutation::Swap(a, b) => {
                if !bytes.is_empty() {
                    let (a, b) = (a % bytes.len(), b % bytes.len());
                    bytes.swap(a, b);
                }
            }
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

#[test]
fn random_bytes_never_panic() {
    runner()
        .run(&prop::collection::vec(any::<u8>(), 0..400), |bytes| {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            assert_sound(&check_text(&text));
            Ok(())
        })
        .expect("random bytes");
}

#[test]
fn random_token_streams_never_panic() {
    runner()
        .run(&token_stream(), |text| {
            assert_sound(&check_text(&text));
            Ok(())
        })
        .expect("token streams");
}

#[test]
fn mutated_examples_never_panic() {
    let texts = examples();
    let n = texts.len();
    runner()
        .run(&(0..n, prop::collection::vec(mutation(), 1..6)), |(i, muts)| {
            let text = apply(&texts[i], &muts);
            assert_sound(&check_text(&text));
            Ok(())
        })
        .expect("mutated examples");
}
