//! Deep input is checked or rejected, never a stack overflow.

use crate::common::{assert_sound, check_text};

/// Runs `f` on a thread with the default 2 MiB stack of Rust's threads.
fn on_small_stack(f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new().stack_size(2 * 1024 * 1024).spawn(f).expect("spawn").join().expect("no panic");
}

#[test]
fn ten_thousand_nested_parentheses() {
    on_small_stack(|| {
        let n = 10_000;
        let src =
            format!("surface s() {{ float x = {}P.x{}; return phong(kd: color(x)); }}", "(".repeat(n), ")".repeat(n));
        let checked = check_text(&src);
        assert_sound(&checked);
        assert!(!checked.has_errors(), "{:?}", checked.diagnostics.first());
        assert_eq!(checked.program.surfaces.len(), 1);
    });
}

#[test]
fn hundred_thousand_term_sum() {
    on_small_stack(|| {
        let terms: Vec<String> =
            (0..100_000).map(|i| if i % 2 == 0 { "P.x".to_string() } else { format!("{}.5", i % 7) }).collect();
        let src = format!("surface s() {{ float x = {}; return phong(kd: color(x)); }}", terms.join(" + "));
        let checked = check_text(&src);
        assert_sound(&checked);
        assert!(!checked.has_errors(), "{:?}", checked.diagnostics.first());
    });
}

#[test]
fn deeply_nested_ifs_and_unclosed_parentheses() {
    on_small_stack(|| {
        let n = 5_000;
        let src = format!(
            "surface s() {{ float x = 0.0; {} x = 1.0; return phong(kd: color(x)); }}",
            "if (P.x > 0.0) ".repeat(n)
        );
        let checked = check_text(&src);
        assert_sound(&checked);
        let src = format!("surface s() {{ float x = {}; }}", "(".repeat(20_000));
        let checked = check_text(&src);
        assert_sound(&checked);
        assert!(checked.has_errors());
    });
}
