//! Compiles the parser that `tree-sitter generate` wrote into
//! editors/tree-sitter-shade/src (committed, so no tree-sitter CLI is
//! needed to build).

use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let src = manifest.join("../../editors/tree-sitter-shade/src");
    let parser = src.join("parser.c");
    println!("cargo:rerun-if-changed={}", parser.display());
    println!("cargo:rerun-if-changed={}", src.join("tree_sitter").display());
    cc::Build::new().std("c11").include(&src).file(&parser).warnings(false).compile("tree-sitter-shade");
}
