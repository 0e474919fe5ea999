//! Changing a parameter's type or removing one in a `.shade` file makes the
//! app fail to compile where it uses the parameter: tests/ui/changed_params.rs
//! is written against examples/shaders/marble.shade (`float scale`, `float
//! gain`). It compiles against the module generated from that file, and
//! fails, at the two lines that use them, against one generated from a
//! copy where `scale` is a `vec3` and `gain` is gone. rustc is run directly
//! (metadata only, with the bytemuck this test was built with), which
//! costs a second where a trybuild project would rebuild every dependency.

use std::path::{Path, PathBuf};
use std::process::Command;

fn generate(name: &str, text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compile_fail").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(dir.join("marble.shade"), text).expect("write");
    shade_build::Build::new()
        .root(&dir)
        .file(dir.join("marble.shade"))
        .out_dir(&dir)
        .compile()
        .unwrap_or_else(|e| panic!("{e}"))
        .rust
}

/// The bytemuck rlib beside this test binary (a dev-dependency).
fn bytemuck_rlib() -> (PathBuf, PathBuf) {
    let exe = std::env::current_exe().expect("test binary");
    let deps = exe.parent().expect("deps dir").to_path_buf();
    let mut found: Vec<(std::time::SystemTime, PathBuf)> = std::fs::read_dir(&deps)
        .expect("deps")
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let n = p.file_name().unwrap_or_default().to_string_lossy();
            n.starts_with("libbytemuck-") && n.ends_with(".rlib")
        })
        .filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p)))
        .collect();
    found.sort();
    let rlib = found.pop().expect("libbytemuck-*.rlib next to the test binary").1;
    (deps, rlib)
}

/// rustc's short diagnostics for the ui program against `module`.
fn compile(module: &Path) -> (bool, String) {
    let (deps, rlib) = bytemuck_rlib();
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compile_fail").join("out.rmeta");
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let result = Command::new(rustc)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["--edition", "2024", "--crate-type", "bin", "--crate-name", "changed_params", "--emit=metadata"])
        .args(["--error-format=short", "--color=never", "-o"])
        .arg(&out)
        .arg("-L")
        .arg(format!("dependency={}", deps.display()))
        .arg("--extern")
        .arg(format!("bytemuck={}", rlib.display()))
        .arg("tests/ui/changed_params.rs")
        .env("SHADE_BUILD_UI_MODULE", module)
        .output()
        .expect("rustc runs");
    (result.status.success(), String::from_utf8_lossy(&result.stderr).into_owned())
}

#[test]
fn a_changed_or_removed_parameter_fails_to_compile_where_it_is_used() {
    let marble = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/shaders/marble.shade"));
    let text = std::fs::read_to_string(marble).expect("marble.shade");
    let (ok, stderr) = compile(&generate("original", &text));
    assert!(ok, "the app does not compile against the original:\n{stderr}");

    // `scale` becomes a vec3 and `gain` goes (whatever metadata follows them).
    let changed: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("float gain"))
        .map(|l| if l.trim_start().starts_with("float scale") { "    vec3 scale = vec3(3.0)," } else { l })
        .map(|l| format!("{}\n", l.replace("gain * t", "5.0 * t").replace("scale * P.x", "scale.x * P.x")))
        .collect();
    assert_ne!(changed, text);
    let (ok, stderr) = compile(&generate("changed", &changed));
    assert!(!ok, "the app compiles against the changed file");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.contains(": error")).collect();
    assert_eq!(
        errors,
        [
            "tests/ui/changed_params.rs:9:20: error[E0308]: mismatched types: expected `[f32; 3]`, found floating-point number",
            "tests/ui/changed_params.rs:10:12: error[E0609]: no field `gain` on type `Params`: unknown field",
        ],
        "{stderr}"
    );
}
