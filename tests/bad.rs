//! Bad programs: each must fail with a diagnostic worth reading.

use crate::common::{assert_sound, check_path, rendered};

#[test]
fn bad_programs() {
    insta::glob!("data/bad", "*.shade", |path| {
        let checked = check_path(path);
        assert_sound(&checked);
        assert!(checked.has_errors(), "{} checked without errors", path.display());
        insta::assert_snapshot!(rendered(&checked));
    });
}

/// Programs that check with warnings only: each must warn, never fail.
#[test]
fn warned_programs() {
    insta::glob!("data/warn", "*.shade", |path| {
        let checked = check_path(path);
        assert_sound(&checked);
        assert!(!checked.has_errors(), "{} has errors:\n{}", path.display(), rendered(&checked));
        assert!(!checked.diagnostics.is_empty(), "{} checked without warnings", path.display());
        insta::assert_snapshot!(rendered(&checked));
    });
}

/// The corpus must stay large enough to cover every phase.
#[test]
fn corpus_is_large() {
    let dir = crate::common::root().join("tests/data/bad");
    let count = std::fs::read_dir(dir)
        .expect("tests/data/bad")
        .filter(|e| e.as_ref().is_ok_and(|e| e.path().extension().is_some_and(|x| x == "shade")))
        .count();
    assert!(count >= 40, "only {count} bad programs");
}
