//! The passes below the parser, with their results stated in the test
//! (expect-test, as rust-analyzer writes them): inlining, flattening and
//! constant folding (the checker's tree) and derivative expansion (the
//! tree both back ends run). Re-bless with `UPDATE_EXPECT=1 cargo test`
//! and review the diff.

use expect_test::{Expect, expect};

use crate::common::{check_text, rendered};

/// The checker's tree of the one surface of `src`.
fn check(src: &str, expect: Expect) {
    let checked = check_text(src);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    expect.assert_eq(&shade_ir::print::print_tree(&checked.program.surfaces[0], None));
}

/// The tree after derivative expansion (what the interpreter and the WGSL
/// back end run).
fn expand(src: &str, expect: Expect) {
    let checked = check_text(src);
    assert!(!checked.has_errors(), "{}", rendered(&checked));
    let tree = shade_ir::deriv::expand(&checked.program.surfaces[0]);
    shade_ir::verify_expanded(&tree).expect("the expanded tree verifies");
    expect.assert_eq(&shade_ir::print::print_tree(&tree, None));
}

#[test]
fn folding_computes_constants_in_the_interpreters_arithmetic() {
    // fract(-1e-9) is 0.999999999 in f64 and 0.99999994 in f32: a fold is
    // made only where both precisions agree, so it is left to run time.
    check(
        "surface s() { return emission(color(fract(-1e-9))); }",
        expect![[r#"
        surface s (4 nodes)  @ 8..9
          %0: float = const -0.000000001    @ 42..47
          %1: float = fract %0    @ 36..48
          %2: color = splat %1    @ 36..48
          %3: material = emission %2    @ 21..50
          return %3
    "#]],
    );
    // The constant parts fold (mix(1, 5, 0.25) = 1 x 0.75 + 5 x 0.25); P stays.
    check(
        "surface s() { return emission(color(P * (2.0 * 3.0) + mix(1.0, 5.0, 0.25))); }",
        expect![[r#"
        surface s (7 nodes)  @ 8..9
          %0: vec3 = global P    @ 36..37
          %1: vec3 = const vec3(6.0, 6.0, 6.0)    @ 40..51
          %2: vec3 = mul %0, %1    @ 36..51
          %3: vec3 = const vec3(2.0, 2.0, 2.0)    @ 54..73
          %4: vec3 = add %2, %3    @ 36..73
          %5: color = convert %4    @ 30..74
          %6: material = emission %5    @ 21..75
          return %6
    "#]],
    );
}

#[test]
fn a_function_called_twice_is_inlined_once() {
    check(
        "float f(float x) { return x * x + 1.0; }\nsurface s() { return emission(color(f(P.x) + f(P.x))); }",
        expect![[r#"
            surface s (8 nodes)  @ 49..50
              %0: vec3 = global P    @ 79..80
              %1: float = swizzle %0.x    @ 79..82
              %2: float = mul %1, %1    @ 26..31
              %3: float = const 1.0    @ 34..37
              %4: float = add %2, %3    @ 26..37
              %5: float = add %4, %4    @ 77..92
              %6: color = splat %5    @ 77..92
              %7: material = emission %6    @ 62..94
              return %7
        "#]],
    );
}

#[test]
fn if_and_early_return_flatten_into_selects() {
    check(
        "float g(float x) {\n    if (x < 0.0) return 0.0;\n    float y = 2.0 * x;\n    if (y > 1.0) { y = 1.0; }\n    return y;\n}\nsurface s() { return emission(color(g(P.x))); }",
        expect![[r#"
            surface s (12 nodes)  @ 125..126
              %0: vec3 = global P    @ 155..156
              %1: float = swizzle %0.x    @ 155..158
              %2: float = const 0.0    @ 31..34
              %3: bool = lt %1, %2    @ 27..34
              %4: float = const 2.0    @ 62..65
              %5: float = mul %4, %1    @ 62..69
              %6: float = const 1.0    @ 83..86
              %7: bool = gt %5, %6    @ 79..86
              %8: float = select %7 ? %6 : %5    @ 79..86
              %9: float = select %3 ? %2 : %8    @ 105..114
              %10: color = splat %9    @ 153..159
              %11: material = emission %10    @ 138..161
              return %11
        "#]],
    );
}

#[test]
fn derivative_expansion_gives_filtered_forms_their_footprint() {
    // checker(p) becomes its filtered form, checker.filtered(p, |dp/dx| +
    // |dp/dy|): the chain rule through the scale by 2.
    expand(
        "surface s() { return emission(color(checker(P * 2.0))); }",
        expect![[r#"
        surface s (13 nodes)  @ 8..9
          %0: vec3 = global P    @ 44..45
          %1: vec3 = global dPdx    @ 44..45
          %2: vec3 = global dPdy    @ 44..45
          %3: vec3 = const vec3(2.0, 2.0, 2.0)    @ 48..51
          %4: vec3 = mul %0, %3    @ 44..51
          %5: vec3 = mul %1, %3    @ 44..51
          %6: vec3 = mul %2, %3    @ 44..51
          %7: vec3 = abs %5    @ 36..52
          %8: vec3 = abs %6    @ 36..52
          %9: vec3 = add %7, %8    @ 36..52
          %10: float = checker.filtered %4, %9    @ 36..52
          %11: color = splat %10    @ 36..52
          %12: material = emission %11    @ 21..54
          return %12
    "#]],
    );
    // A constant argument has no footprint.
    expand(
        "surface s() { return emission(color(checker(vec3(0.5)))); }",
        expect![[r#"
        surface s (5 nodes)  @ 8..9
          %0: vec3 = const vec3(0.5, 0.5, 0.5)    @ 49..52
          %1: vec3 = const vec3(0.0, 0.0, 0.0)    @ 36..54
          %2: float = checker.filtered %0, %1    @ 36..54
          %3: color = splat %2    @ 36..54
          %4: material = emission %3    @ 21..56
          return %4
    "#]],
    );
}
