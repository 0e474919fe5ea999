//! `ShadeInput` in the emitted WGSL is the table `shade_ir::SHADING_POINT`:
//! the same members in the same order, and naga's layout gives each the
//! table's offset (then `visible: u32` and the size).

use shade_ir::{SHADE_INPUT_SIZE, SHADE_INPUT_VISIBLE_OFFSET, SHADING_POINT};

#[test]
fn the_generated_shade_input_has_the_tables_layout() {
    let text = shade_ir::shade_input_wgsl();
    let module = naga::front::wgsl::parse_str(&text).expect("the generated struct parses");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    let (handle, ty) = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("ShadeInput")).expect("ShadeInput");
    let naga::TypeInner::Struct { members, span } = &ty.inner else { panic!("not a struct") };
    assert_eq!(*span, SHADE_INPUT_SIZE);
    assert_eq!(layouter[handle].size, SHADE_INPUT_SIZE);
    assert_eq!(members.len(), SHADING_POINT.len() + 1);
    for (m, row) in members.iter().zip(SHADING_POINT) {
        assert_eq!(m.name.as_deref(), Some(row.name));
        assert_eq!(m.offset, row.offset, "{}", row.name);
    }
    let visible = members.last().expect("visible");
    assert_eq!(visible.name.as_deref(), Some("visible"));
    assert_eq!(visible.offset, SHADE_INPUT_VISIBLE_OFFSET);
}

#[test]
fn every_module_carries_the_generated_struct() {
    let checked = shade_check::check_source(
        "s.shade",
        std::path::Path::new("s.shade"),
        "surface s() { return emission(color(P + N)); }".into(),
        &mut NoImports,
    );
    assert!(!checked.has_errors());
    let out = shade_wgsl::compile(&checked.program, &shade_wgsl::Options::default()).expect("compiles");
    let module = naga::front::wgsl::parse_str(out.code.text().expect("text")).expect("parses");
    let ty = module.types.iter().find(|(_, t)| t.name.as_deref() == Some("ShadeInput")).expect("ShadeInput").1;
    let naga::TypeInner::Struct { members, .. } = &ty.inner else { panic!("not a struct") };
    let names: Vec<&str> = members.iter().filter_map(|m| m.name.as_deref()).collect();
    let mut want: Vec<&str> = SHADING_POINT.iter().map(|r| r.name).collect();
    want.push("visible");
    assert_eq!(names, want);
}

struct NoImports;

impl shade_check::Loader for NoImports {
    fn read(&mut self, _: &std::path::Path) -> Result<String, String> {
        Err("no imports".into())
    }
}
