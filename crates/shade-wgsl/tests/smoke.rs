use std::path::Path;

#[test]
fn examples_compile() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaders");
    let mut paths: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    paths.sort();
    let mut failed = 0;
    for path in paths {
        if path.extension().and_then(|e| e.to_str()) != Some("shade") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let checked = shade_check::check_source("x.shade", &path, text, &mut shade_check::FsLoader);
        for entry in [shade_wgsl::Entry::None, shade_wgsl::Entry::Compute, shade_wgsl::Entry::Fragment] {
            let opts = shade_wgsl::Options { entry, ..Default::default() };
            match shade_wgsl::compile(&checked.program, &opts) {
                Ok(out) => {
                    if std::env::var_os("SHOW").is_some() && entry == shade_wgsl::Entry::None {
                        println!("=== {}\n{}", path.display(), out.code.text().unwrap());
                    }
                }
                Err(e) => {
                    failed += 1;
                    println!("{} {:?}: {e}", path.display(), entry);
                }
            }
        }
    }
    assert_eq!(failed, 0);
}
