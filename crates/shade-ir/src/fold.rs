//! Constant folding of one node whose operands are all constants.
//!
//! Folding never produces Inf or NaN: such a result is reported as
//! [`FoldError`] so that the caller turns it into a diagnostic (a WGSL
//! constant that is not finite is a shader-creation error).
//!
//! A folded value is what the program computes at run time: every float
//! operation is evaluated with the interpreter's own functions
//! (`shade_math::scalar`) in f64 and in f32 (on the operands rounded to
//! f32, as an f32 program sees them). The node is folded only when the two
//! agree (the f64 result rounded to f32 is the f32 result, bit for bit);
//! otherwise it stays a node and is computed at run time in the program's
//! precision. So a constant gives the same bits folded or not, in both
//! precisions (tests/fold.rs checks this for every foldable operation).

use shade_math::scalar;

use crate::builtins::Op;
use crate::ir::{BinaryOp, Constant, Node, UnaryOp};
use crate::types::Type;

/// Why a node with constant operands was not folded into a constant.
#[derive(Clone, Debug, PartialEq)]
pub enum FoldError {
    /// The result would be infinite or NaN.
    NonFinite(&'static str),
    /// Integer overflow or division by zero in a constant expression.
    IntOverflow(&'static str),
}

impl FoldError {
    pub fn message(&self) -> String {
        match self {
            FoldError::NonFinite(what) => format!("constant expression {what} is not a finite number"),
            FoldError::IntOverflow(what) => format!("constant integer expression {what} overflows"),
        }
    }
}

/// Folds `node` of type `ty` given its operands' constants. `Ok(None)` means
/// the node is not foldable (an operand is not constant, or the operation is
/// not folded at check time).
pub fn fold(node: &Node, ty: Type, operand: &dyn Fn(usize) -> Option<Constant>) -> Result<Option<Constant>, FoldError> {
    let ops = node.operands();
    let mut cs = Vec::with_capacity(ops.len());
    for i in 0..ops.len() {
        match operand(i) {
            Some(c) => cs.push(c),
            None => {
                // A select with a constant condition folds to one side even
                // when that side is not constant; the builder handles that.
                return Ok(None);
            }
        }
    }
    let result = match node {
        Node::Const(c) => Some(*c),
        Node::Global(_) | Node::Param(_) => None,
        Node::Unary(UnaryOp::Not, _) => cs[0].as_bool().map(|b| Constant::Bool(!b)),
        Node::Unary(UnaryOp::Neg, _) => match cs[0] {
            Constant::Int(i) => Some(Constant::Int(i.checked_neg().ok_or(FoldError::IntOverflow("-x"))?)),
            c => map_float(&c, ty, |x| -x),
        },
        Node::Binary(op, _, _) => fold_binary(*op, &cs[0], &cs[1], ty)?,
        Node::Select { .. } => cs[0].as_bool().map(|b| if b { cs[1] } else { cs[2] }),
        Node::Convert(_) => convert(&cs[0], ty),
        Node::Splat(_) => cs[0].as_f64().map(|x| Constant::from_components(ty, &[x; 4])),
        Node::Compose(_) => {
            let comps: Option<Vec<Vec<f64>>> = cs.iter().map(|c| c.components()).collect();
            comps.map(|cs| Constant::from_components(ty, &cs.concat()))
        }
        Node::Swizzle(_, s) => cs[0].components().and_then(|comps| {
            let picked: Option<Vec<f64>> = s.indices().iter().map(|&i| comps.get(i as usize).copied()).collect();
            picked.map(|p| Constant::from_components(ty, &p))
        }),
        Node::Call(op, _) => fold_call(*op, &cs, ty),
        // No filtering built-in folds (its value depends on the footprint's
        // filter, computed at run time).
        Node::Filtered(..) => None,
    };
    match result {
        Some(c) if !c.is_finite() => Err(FoldError::NonFinite(describe(node))),
        other => Ok(other),
    }
}

fn describe(node: &Node) -> &'static str {
    match node {
        Node::Binary(BinaryOp::Div, ..) => "(a division)",
        Node::Binary(BinaryOp::Mul, ..) => "(a product)",
        Node::Binary(..) => "(an arithmetic operation)",
        Node::Call(Op::Pow, _) => "(pow)",
        Node::Call(Op::Exp | Op::Exp2, _) => "(exp)",
        Node::Call(..) | Node::Filtered(..) => "(a built-in call)",
        _ => "",
    }
}

fn map_float(c: &Constant, ty: Type, f: impl Fn(f64) -> f64) -> Option<Constant> {
    let comps: Vec<f64> = c.components()?.into_iter().map(f).collect();
    Some(Constant::from_components(ty, &comps))
}

fn zip_float(a: &Constant, b: &Constant, ty: Type, f: impl Fn(f64, f64) -> f64) -> Option<Constant> {
    let a = a.components()?;
    let b = b.components()?;
    let comps: Vec<f64> = a.iter().zip(&b).map(|(x, y)| f(*x, *y)).collect();
    Some(Constant::from_components(ty, &comps))
}

fn fold_binary(op: BinaryOp, a: &Constant, b: &Constant, ty: Type) -> Result<Option<Constant>, FoldError> {
    if let (Constant::Bool(x), Constant::Bool(y)) = (a, b) {
        return Ok(match op {
            BinaryOp::And => Some(Constant::Bool(*x && *y)),
            BinaryOp::Or => Some(Constant::Bool(*x || *y)),
            BinaryOp::Eq => Some(Constant::Bool(x == y)),
            BinaryOp::Ne => Some(Constant::Bool(x != y)),
            _ => None,
        });
    }
    if let (Constant::Int(x), Constant::Int(y)) = (a, b) {
        let (x, y) = (*x, *y);
        let int = |r: Option<i32>, what| r.map(Constant::Int).ok_or(FoldError::IntOverflow(what)).map(Some);
        return match op {
            BinaryOp::Add => int(x.checked_add(y), "(a sum)"),
            BinaryOp::Sub => int(x.checked_sub(y), "(a difference)"),
            BinaryOp::Mul => int(x.checked_mul(y), "(a product)"),
            BinaryOp::Div if y == 0 => Err(FoldError::IntOverflow("(division by zero)")),
            BinaryOp::Div => int(x.checked_div(y), "(a division)"),
            BinaryOp::Rem if y == 0 => Err(FoldError::IntOverflow("(remainder by zero)")),
            BinaryOp::Rem => int(x.checked_rem(y), "(a remainder)"),
            BinaryOp::Lt => Ok(Some(Constant::Bool(x < y))),
            BinaryOp::Le => Ok(Some(Constant::Bool(x <= y))),
            BinaryOp::Gt => Ok(Some(Constant::Bool(x > y))),
            BinaryOp::Ge => Ok(Some(Constant::Bool(x >= y))),
            BinaryOp::Eq => Ok(Some(Constant::Bool(x == y))),
            BinaryOp::Ne => Ok(Some(Constant::Bool(x != y))),
            BinaryOp::And | BinaryOp::Or => Ok(None),
        };
    }
    if op.is_comparison() {
        let (x, y) = match (a.as_f64(), b.as_f64()) {
            (Some(x), Some(y)) => (x, y),
            _ => return Ok(None),
        };
        let cmp = |x: f64, y: f64| match op {
            BinaryOp::Lt => x < y,
            BinaryOp::Le => x <= y,
            BinaryOp::Gt => x > y,
            BinaryOp::Ge => x >= y,
            BinaryOp::Eq => x == y,
            _ => x != y,
        };
        let r = cmp(x, y);
        // In f32 the operands may round to values that compare otherwise.
        if r != cmp(x as f32 as f64, y as f32 as f64) {
            return Ok(None);
        }
        return Ok(Some(Constant::Bool(r)));
    }
    let f: fn(f64, f64) -> f64 = match op {
        BinaryOp::Add => |x, y| x + y,
        BinaryOp::Sub => |x, y| x - y,
        BinaryOp::Mul => |x, y| x * y,
        BinaryOp::Div => |x, y| x / y,
        BinaryOp::Rem => |x, y| x % y,
        _ => return Ok(None),
    };
    let raw = match zip_float(a, b, ty, f).map(|c| to_f32_range(c, ty)) {
        Some(c) if !c.is_finite() => return Ok(Some(c)),
        other => other,
    };
    let both: Fns2 = match op {
        BinaryOp::Add => (scalar::add, scalar::add),
        BinaryOp::Sub => (scalar::sub, scalar::sub),
        BinaryOp::Mul => (scalar::mul, scalar::mul),
        BinaryOp::Div => (scalar::div, scalar::div),
        _ => (scalar::rem, scalar::rem),
    };
    Ok(raw.and(agreed(&[*a, *b], ty, &|x| both.0(x[0], x[1]), &|x| both.1(x[0], x[1]))))
}

type Fns1 = (fn(f64) -> f64, fn(f32) -> f32);
type Fns2 = (fn(f64, f64) -> f64, fn(f32, f32) -> f32);
type Fns3 = (fn(f64, f64, f64) -> f64, fn(f32, f32, f32) -> f32);

/// The run-time value of a per-component operation on constants, when f64
/// and f32 agree on it (see the module docs); `None` when they do not.
fn agreed(
    cs: &[Constant],
    ty: Type,
    f64_op: &dyn Fn(&[f64]) -> f64,
    f32_op: &dyn Fn(&[f32]) -> f32,
) -> Option<Constant> {
    let comps: Vec<Vec<f64>> = cs.iter().map(|c| c.components()).collect::<Option<_>>()?;
    let width = comps.iter().map(Vec::len).max()?;
    let mut out = Vec::with_capacity(width);
    for i in 0..width {
        let x: Vec<f64> = comps.iter().map(|c| if c.len() == 1 { c[0] } else { c[i] }).collect();
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        let (r64, r32) = (f64_op(&x), f32_op(&x32));
        if (r64 as f32).to_bits() != r32.to_bits() {
            return None;
        }
        out.push(r64);
    }
    Some(Constant::from_components(ty, &out))
}

/// Values that overflow f32 are not finite on the GPU.
fn to_f32_range(c: Constant, ty: Type) -> Constant {
    match c.components() {
        Some(cs) => Constant::from_components(
            ty,
            &cs.iter().map(|&x| if x.abs() > f32::MAX as f64 { f64::INFINITY } else { x }).collect::<Vec<_>>(),
        ),
        None => c,
    }
}

fn convert(c: &Constant, ty: Type) -> Option<Constant> {
    match (c, ty) {
        (Constant::Int(i), Type::Float) => Some(Constant::Float(*i as f64)),
        (Constant::Bool(b), Type::Float) => Some(Constant::Float(if *b { 1.0 } else { 0.0 })),
        (Constant::Bool(b), Type::Int) => Some(Constant::Int(*b as i32)),
        (Constant::Float(f), Type::Int) => {
            // Truncation that saturates, as WGSL's i32(f).
            let t = f.trunc().clamp(i32::MIN as f64, 2147483520.0);
            Some(Constant::Int(t as i32))
        }
        (Constant::Vector { c, .. }, Type::Vec3 | Type::Color) => Some(Constant::Vector { ty, c: *c }),
        (c, t) if c.ty() == t => Some(*c),
        _ => None,
    }
}

fn fold_call(op: Op, cs: &[Constant], ty: Type) -> Option<Constant> {
    let raw = fold_call_raw(op, cs, ty)?;
    if !raw.is_finite() {
        // Reported as an error by the caller, as WGSL rejects it.
        return Some(raw);
    }
    let unary: Option<Fns1> = match op {
        Op::Abs => Some((scalar::abs, scalar::abs)),
        Op::Floor => Some((scalar::floor, scalar::floor)),
        Op::Ceil => Some((scalar::ceil, scalar::ceil)),
        Op::Fract => Some((scalar::fract, scalar::fract)),
        Op::Sqrt => Some((scalar::sqrt, scalar::sqrt)),
        Op::Exp => Some((scalar::exp, scalar::exp)),
        Op::Exp2 => Some((scalar::exp2, scalar::exp2)),
        Op::Sin => Some((scalar::sin, scalar::sin)),
        Op::Cos => Some((scalar::cos, scalar::cos)),
        Op::Sign => Some((scalar::sign, scalar::sign)),
        Op::Radians => Some((scalar::radians, scalar::radians)),
        Op::Degrees => Some((scalar::degrees, scalar::degrees)),
        Op::Saturate => Some((scalar::saturate, scalar::saturate)),
        _ => None,
    };
    if let Some(f) = unary {
        return agreed(cs, ty, &|x| f.0(x[0]), &|x| f.1(x[0]));
    }
    let binary: Option<Fns2> = match op {
        Op::Min => Some((scalar::min, scalar::min)),
        Op::Max => Some((scalar::max, scalar::max)),
        Op::Pow => Some((scalar::pow, scalar::pow)),
        Op::Mod => Some((scalar::modulo, scalar::modulo)),
        Op::Step => Some((scalar::step, scalar::step)),
        _ => None,
    };
    if let Some(f) = binary {
        return agreed(cs, ty, &|x| f.0(x[0], x[1]), &|x| f.1(x[0], x[1]));
    }
    let ternary: Option<Fns3> = match op {
        Op::Clamp => Some((scalar::clamp, scalar::clamp)),
        Op::Mix => Some((scalar::mix, scalar::mix)),
        _ => None,
    };
    let f = ternary?;
    agreed(cs, ty, &|x| f.0(x[0], x[1], x[2]), &|x| f.1(x[0], x[1], x[2]))
}

/// The plain formula of each foldable call, in f64, only to tell whether
/// WGSL would see a constant that is not finite.
fn fold_call_raw(op: Op, cs: &[Constant], ty: Type) -> Option<Constant> {
    let unary = |f: fn(f64) -> f64| map_float(&cs[0], ty, f);
    let binary = |f: fn(f64, f64) -> f64| zip_float(&cs[0], &cs[1], ty, f);
    let c = match op {
        Op::Abs => unary(f64::abs),
        Op::Floor => unary(f64::floor),
        Op::Ceil => unary(f64::ceil),
        Op::Fract => unary(|x| x - x.floor()),
        Op::Sqrt => unary(|x| x.max(0.0).sqrt()),
        Op::Exp => unary(f64::exp),
        Op::Exp2 => unary(f64::exp2),
        Op::Sin => unary(f64::sin),
        Op::Cos => unary(f64::cos),
        Op::Sign => unary(|x| {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }),
        Op::Radians => unary(f64::to_radians),
        Op::Degrees => unary(f64::to_degrees),
        Op::Saturate => unary(|x| x.clamp(0.0, 1.0)),
        Op::Min => binary(f64::min),
        Op::Max => binary(f64::max),
        Op::Pow => binary(|x, y| if x < 0.0 { 0.0 } else { x.powf(y) }),
        Op::Mod => binary(|x, y| if y == 0.0 { 0.0 } else { x - y * (x / y).floor() }),
        Op::Step => binary(|e, x| if x < e { 0.0 } else { 1.0 }),
        Op::Clamp => {
            let lo = zip_float(&cs[0], &cs[1], ty, f64::max)?;
            zip_float(&lo, &cs[2], ty, f64::min)
        }
        Op::Mix => {
            let (a, b, t) = (cs[0].components()?, cs[1].components()?, cs[2].components()?);
            let comps: Vec<f64> = (0..a.len()).map(|i| a[i] + (b[i] - a[i]) * t[i]).collect();
            Some(Constant::from_components(ty, &comps))
        }
        _ => None,
    }?;
    Some(to_f32_range(c, ty))
}
