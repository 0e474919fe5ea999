//! `.shade` to WGSL end to end, against naga's own parse plus validate of
//! the emitted text, per example, in the same run.
//! `cargo bench -p shade-wgsl --bench compile`.
//!
//! - `shade_to_wgsl/<example>`: check the file (parse, types, inlining),
//!   expand derivatives, build the naga module (the built-in library parsed
//!   by naga's front end, the surfaces as IR), validate it, write WGSL;
//! - `naga_parse_validate/<example>`: naga parses the WGSL that the first
//!   wrote and validates it: the floor any WGSL consumer pays.

use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use naga::valid::{Capabilities, ValidationFlags, Validator};
use shade_wgsl::{Options, compile};

fn examples() -> Vec<PathBuf> {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/shaders"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("examples/shaders")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "shade"))
        .collect();
    files.sort();
    files
}

fn shade_to_wgsl(path: &Path, text: &str) -> String {
    let checked = shade_check::check_source("bench.shade", path, text.to_string(), &mut shade_check::FsLoader);
    assert!(!checked.diagnostics.iter().any(|d| d.is_error()), "{} has errors", path.display());
    let out = compile(&checked.program, &Options::default()).expect("compiles");
    out.code.text().expect("WGSL").to_string()
}

fn bench(c: &mut Criterion) {
    let mut end_to_end = c.benchmark_group("shade_to_wgsl");
    let mut cases = Vec::new();
    for path in examples() {
        let text = std::fs::read_to_string(&path).expect("readable");
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let wgsl = shade_to_wgsl(&path, &text);
        if wgsl.contains("fn shade_") {
            cases.push((name.clone(), wgsl));
            end_to_end.bench_function(&name, |b| b.iter(|| shade_to_wgsl(&path, &text)));
        }
    }
    end_to_end.finish();
    let mut naga_only = c.benchmark_group("naga_parse_validate");
    for (name, wgsl) in &cases {
        naga_only.bench_function(name, |b| {
            b.iter(|| {
                let module = naga::front::wgsl::parse_str(wgsl).expect("parses");
                Validator::new(ValidationFlags::all(), Capabilities::default()).validate(&module).expect("validates")
            })
        });
    }
    naga_only.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
