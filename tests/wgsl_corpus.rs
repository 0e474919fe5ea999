//! The generated corpus: well-typed programs built at random from the
//! built-in table by `shade_conform::corpus` (every callable overload,
//! nested calls, arithmetic, selects, locals, globals, parameters, literals,
//! an imported module), each checked, then compiled to WGSL plain and
//! specialized, every module parsed again by naga's WGSL front end and
//! validated. tests/differential.rs runs the same programs on every
//! executor.
//!
//! `SHADEC_CORPUS_CASES` (default 1000) sets how many programs must check
//! clean and compile; the seed of a failing case is in the message.

use shade_conform::corpus::{Gen, LibraryLoader, checked_library};
use shade_ir::builtins::{self, Lowering};
use shade_wgsl::{Entry, Options};

use crate::common::rendered;

fn cases() -> usize {
    std::env::var("SHADEC_CORPUS_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(1000)
}

fn reparse(text: &str, what: &str) {
    let module =
        naga::front::wgsl::parse_str(text).unwrap_or_else(|e| panic!("{what}: {}\n{text}", e.emit_to_string(text)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{what}: does not validate: {e:?}"));
}

#[test]
fn generated_well_typed_programs_compile_and_validate() {
    let table = builtins::table();
    let want = cases();
    let (mut clean, mut rejected, mut seed) = (0usize, 0usize, 0u64);
    let mut called = vec![false; table.len()];
    while clean < want {
        assert!(seed < 4 * want as u64 + 100, "only {clean} of {seed} generated programs check clean");
        let (lib, fns) = checked_library(table, seed / 50);
        let text = Gen::new(table, seed).with_library(&fns).program("generated");
        seed += 1;
        let checked = shade_check::check_source(
            "input.shade",
            std::path::Path::new("input.shade"),
            text.clone(),
            &mut LibraryLoader::new(&lib),
        );
        if checked.has_errors() {
            // Generated programs may fold to a non-finite constant (e.g.
            // `pow(0.0, -1.5)`) or hit a documented restriction; those are
            // user errors, reported as such.
            let report = rendered(&checked);
            assert!(!report.contains("internal compiler error"), "seed {}: {report}\n{text}", seed - 1);
            rejected += 1;
            continue;
        }
        clean += 1;
        for (k, o) in table.iter().enumerate() {
            if text.contains(&format!("{}(", o.name)) {
                called[k] = true;
            }
        }
        let program = &checked.program;
        let entry = [Entry::None, Entry::Compute, Entry::Fragment][clean % 3];
        let options = Options { surfaces: None, entry, ..Default::default() };
        let out = shade_wgsl::compile(program, &options).unwrap_or_else(|e| panic!("seed {}: {e}\n{text}", seed - 1));
        reparse(out.code.text().expect("WGSL is text"), &format!("seed {}", seed - 1));
        // Specialized: every parameter fixed at its default.
        let tree = &program.surfaces[0];
        let special = match shade_opt::specialize(tree, &shade_opt::Specialization::all_defaults(tree)) {
            Ok((t, _)) => t,
            Err(d) => {
                // Folding may meet a non-finite value only through E0701.
                assert!(d.iter().all(|d| d.code.0 == "E0701"), "seed {}: {d:?}", seed - 1);
                continue;
            }
        };
        shade_ir::verify(&special).unwrap_or_else(|e| panic!("seed {}: specialized tree: {e}\n{text}", seed - 1));
        let program = shade_ir::Program { surfaces: vec![special] };
        let out = shade_wgsl::compile(&program, &options)
            .unwrap_or_else(|e| panic!("seed {} (specialized): {e}\n{text}", seed - 1));
        reparse(out.code.text().expect("WGSL is text"), &format!("seed {} (specialized)", seed - 1));
    }
    let names: std::collections::BTreeSet<&str> = table
        .iter()
        .zip(&called)
        .filter(|(o, c)| !**c && o.lowering != Lowering::Internal)
        .map(|(o, _)| o.name)
        .collect();
    eprintln!(
        "corpus: {clean} programs compiled, {rejected} rejected by the checker; built-ins never called: {names:?}"
    );
    assert!(rejected <= clean, "the generator should mostly produce clean programs ({rejected} rejected)");
}
