//! Compiles `grammar/shade.lalrpop` into `$OUT_DIR/shade.rs` (`grammar` is a
//! link to the workspace's `grammar/`, so that the packaged crate holds it).

fn main() {
    println!("cargo:rerun-if-changed=grammar/shade.lalrpop");
    let out_dir = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR for build scripts");
    let result =
        lalrpop::Configuration::new().set_in_dir("grammar").set_out_dir(out_dir).emit_rerun_directives(false).process();
    if let Err(e) = result {
        // lalrpop has already printed the details (conflicts, syntax errors).
        panic!("cannot compile grammar/shade.lalrpop: {e}");
    }
}
