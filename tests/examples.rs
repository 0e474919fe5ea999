//! Every example checks clean, and its typed tree is snapshotted.

use crate::common::{check_path, rendered};

#[test]
fn examples_check_clean() {
    insta::glob!("../examples/shaders", "*.shade", |path| {
        let checked = check_path(path);
        assert!(checked.diagnostics.is_empty(), "{}:\n{}", path.display(), rendered(&checked));
        let mut out = String::new();
        for tree in &checked.program.surfaces {
            shade_ir::verify(tree).expect("example trees verify");
            let expanded = shade_ir::deriv::expand(tree);
            shade_ir::verify_expanded(&expanded).expect("expanded trees verify");
            assert!(shade_ir::deriv::is_expanded(&expanded));
            let band = shade_ir::deriv::expand_filtered(tree, shade_ir::Filter::Bandlimit);
            shade_ir::verify_expanded(&band).expect("band-limited trees verify");
            out.push_str(&shade_ir::print::print_tree(tree, Some(&checked.sources)));
        }
        insta::assert_snapshot!(out);
    });
}
