//! Constant folding against the interpreter: for every foldable operation
//! over a grid of inputs (the extreme values included), the expression on
//! constants (folded when the checker builds the tree) gives the same bits
//! as the same expression on the shading point's coordinates (computed at
//! run time), in f32 and in f64.

use shade_eval::kernels::Real;
use shade_eval::kernels::vec::V3;
use shade_eval::{Batch, Env, ShadingPoint, Surface, Workspace};

use crate::common::{NoImports, rendered};

const UNARY: &[&str] =
    &["abs", "floor", "ceil", "fract", "sqrt", "exp", "exp2", "sin", "cos", "sign", "radians", "degrees", "saturate"];
const BINARY_CALLS: &[&str] = &["min", "max", "pow", "mod", "step"];
const OPERATORS: &[&str] = &["+", "-", "*", "/", "%"];
const TERNARY: &[&str] = &["clamp", "mix"];

/// Inputs: ordinary values, values that round differently in f32, tiny
/// negatives (the `fract` edge), huge and tiny magnitudes.
const GRID: &[f64] = &[
    0.0,
    0.5,
    1.0,
    -1.0,
    2.5,
    -3.75,
    0.1,
    -0.3,
    1e-9,
    -1e-9,
    1e-30,
    -1e-30,
    3.0e7,
    16777217.0,
    1e20,
    -1e20,
    3.0e38,
    100.0,
    7.0,
    std::f64::consts::PI,
    1.0e4 + 0.1,
];

fn literal(x: f64) -> String {
    if x < 0.0 { format!("(-{:?})", -x) } else { format!("{x:?}") }
}

/// The expression's surface, or `None` when it does not check (a fold to a
/// value that is not finite is an error, E0406).
fn surface(expr: &str) -> Option<Surface> {
    let checked = shade_check::check_expression(expr, &[], &mut NoImports);
    if checked.has_errors() {
        assert!(checked.diagnostics.iter().all(|d| d.code.0 == "E0406"), "{expr}: {}", rendered(&checked));
        return None;
    }
    Some(Surface::new(&checked.program.surfaces[0]).expect("verifies"))
}

fn at<R: Real>(s: &Surface, p: [f64; 3]) -> R {
    let env: Env<R> = Env::defaults(s.tree());
    let mut batch = Batch::new();
    let v = V3::new(R::from_f64(p[0]), R::from_f64(p[1]), R::from_f64(p[2]));
    batch.push(&ShadingPoint { p: v, po: v, ..ShadingPoint::default() });
    let mut ws = Workspace::new();
    s.eval(&env, &batch, &mut ws).get(0, 0, 1)
}

fn is_constant(s: &Surface) -> bool {
    s.tree().nodes.len() == 1
}

/// Checks one case; returns whether the constant form folded completely.
fn case(name: &str, args: &[f64], build: &dyn Fn(&[String]) -> String) -> bool {
    let consts: Vec<String> = args.iter().map(|&x| literal(x)).collect();
    let vars: Vec<String> = ["P.x", "P.y", "P.z"][..args.len()].iter().map(|s| s.to_string()).collect();
    let (folded_expr, runtime_expr) = (build(&consts), build(&vars));
    let Some(folded) = surface(&folded_expr) else { return false };
    let runtime = surface(&runtime_expr).expect("the run-time form checks");
    let mut p = [0.0; 3];
    p[..args.len()].copy_from_slice(args);
    let (a, b) = (at::<f64>(&folded, p), at::<f64>(&runtime, p));
    assert_eq!(a.to_bits(), b.to_bits(), "{name} f64: `{folded_expr}` = {a:e}, at run time {b:e}");
    let (a, b) = (at::<f32>(&folded, p), at::<f32>(&runtime, p));
    assert_eq!(a.to_bits(), b.to_bits(), "{name} f32: `{folded_expr}` = {a:e}, at run time {b:e}");
    is_constant(&folded)
}

#[test]
fn folding_gives_the_run_time_bits_in_both_precisions() {
    let (mut cases, mut folded) = (0, 0);
    for op in UNARY {
        for &x in GRID {
            cases += 1;
            folded += case(op, &[x], &|a| format!("{op}({})", a[0])) as usize;
        }
    }
    for op in BINARY_CALLS {
        for &x in GRID {
            for &y in GRID {
                cases += 1;
                folded += case(op, &[x, y], &|a| format!("{op}({}, {})", a[0], a[1])) as usize;
            }
        }
    }
    for op in OPERATORS {
        for &x in GRID {
            for &y in GRID {
                cases += 1;
                folded += case(op, &[x, y], &|a| format!("({} {op} {})", a[0], a[1])) as usize;
            }
        }
    }
    let few = [0.0, -1e-9, 0.5, 1.0, -2.5, 3.0e38, 0.1];
    for op in TERNARY {
        for &x in &few {
            for &y in &few {
                for &z in &few {
                    cases += 1;
                    folded += case(op, &[x, y, z], &|a| format!("{op}({}, {}, {})", a[0], a[1], a[2])) as usize;
                }
            }
        }
    }
    eprintln!("{cases} cases, {folded} folded to a constant");
    // Most cases fold: the rule leaves a node only where f32 and f64 differ.
    assert!(folded * 2 > cases, "only {folded} of {cases} folded");
}

#[test]
fn fract_and_mod_of_a_tiny_negative_stay_below_one() {
    for expr in ["fract(-1e-9)", "mod(-1e-9, 1.0)"] {
        let s = surface(expr).unwrap();
        let v32 = at::<f32>(&s, [0.0; 3]);
        let v64 = at::<f64>(&s, [0.0; 3]);
        assert!((0.0..1.0).contains(&v32), "{expr} in f32: {v32}");
        assert!((0.0..1.0).contains(&v64), "{expr} in f64: {v64}");
    }
    // The run-time value, not the f64 one rounded up to 1.
    let s = surface("fract(-1e-9)").unwrap();
    assert_eq!(at::<f32>(&s, [0.0; 3]), 0.99999994);
}
