#[test]
fn dump() {
    let src = std::fs::read_to_string("/tmp/dump.wgsl").unwrap();
    let m = naga::front::wgsl::parse_str(&src).unwrap();
    println!("{:#?}", m.types);
    for (_, g) in m.global_variables.iter() { println!("{:?}", g); }
    for (_, f) in m.functions.iter() { println!("FN {:?}\n{:#?}\n{:#?}", f.name, f.expressions, f.body); }
    for e in &m.entry_points { println!("EP {:#?}", e); }
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default()).validate(&m).unwrap();
    println!("{}", naga::back::wgsl::write_string(&m, &info, naga::back::wgsl::WriterFlags::empty()).unwrap());
}
