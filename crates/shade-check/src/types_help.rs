//! Implicit conversions and the help lines that say how to convert.

use shade_ir::Type;

/// Cost of an implicit conversion, or `None` when there is none.
/// Lower is better; overload resolution picks the cheapest total.
pub fn conversion_cost(from: Type, to: Type) -> Option<u32> {
    if from == to {
        return Some(0);
    }
    match (from, to) {
        (Type::Int, Type::Float) => Some(1),
        (Type::Float, t) if t.is_vector() => Some(2),
        (Type::Int, t) if t.is_vector() => Some(3),
        _ => None,
    }
}

/// What to write to turn a `from` into a `to`, for a help line.
pub fn conversion_help(from: Type, to: Type) -> Option<String> {
    let s = match (from, to) {
        (Type::Vec3, Type::Color) => "convert with `color(v)`".to_string(),
        (Type::Color, Type::Vec3) => "convert with `vec3(c)`".to_string(),
        (Type::Vec4, Type::Color) => "take the first three components: `color(v.xyz)`".to_string(),
        (Type::Vec4, Type::Vec3) => "take the first three components: `v.xyz`".to_string(),
        (Type::Vec3 | Type::Vec4, Type::Vec2) => "take two components: `v.xy`".to_string(),
        (Type::Color, Type::Vec4) => "add an alpha: `vec4(c, 1.0)`".to_string(),
        (Type::Vec3, Type::Vec4) => "add a component: `vec4(v, 1.0)`".to_string(),
        (Type::Vec2, Type::Vec3) => "add a component: `vec3(v, 0.0)`".to_string(),
        (Type::Float, Type::Int) => "convert with `int(x)` (truncates toward zero)".to_string(),
        (Type::Bool, Type::Float) => "convert with `float(b)` (1.0 for true)".to_string(),
        (Type::Bool, Type::Int) => "convert with `int(b)` (1 for true)".to_string(),
        (Type::Int | Type::Float, Type::Bool) => "compare instead: `x != 0.0`".to_string(),
        (Type::Color, Type::Float) => "take one channel (`c.r`) or the brightness (`luminance(c)`)".to_string(),
        (t, Type::Float) if t.is_vector() => "take a component (`v.x`) or the length (`length(v)`)".to_string(),
        (Type::Color, Type::Material) => "make a material: `phong(kd: c)` or `emission(c)`".to_string(),
        (Type::Material, _) => "a material has no value of its own; pass one of its inputs instead".to_string(),
        (Type::Str, Type::Texture) => "write the file name as a string literal in place".to_string(),
        _ => return None,
    };
    Some(s)
}
