//! Types of shade-tree values.

use std::fmt;

/// The type of a value in the shade tree.
///
/// `Texture`, `Wrap` and `Str` are *static* types: their values are known
/// when the program is checked (a texture slot, a wrap mode, a projector
/// name) and they only appear as constant operands of built-in calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Type {
    Bool,
    Int,
    Float,
    Vec2,
    Vec3,
    Vec4,
    Color,
    /// A BRDF with its parameters; evaluates to reflected radiance.
    Material,
    Texture,
    Wrap,
    Str,
}

impl Type {
    /// The type as a declaration writes it (`wrap` for a wrap mode; the
    /// string type has no keyword and reads `string`).
    pub fn keyword(self) -> &'static str {
        match self {
            Type::Wrap => "wrap",
            Type::Str => "string",
            t => t.name(),
        }
    }
    /// Number of scalar components (1 for scalars, 0 for non-numeric types).
    pub fn width(self) -> usize {
        match self {
            Type::Bool | Type::Int | Type::Float => 1,
            Type::Vec2 => 2,
            Type::Vec3 | Type::Color => 3,
            Type::Vec4 => 4,
            Type::Material | Type::Texture | Type::Wrap | Type::Str => 0,
        }
    }
    /// `float`, `vec2..4` or `color`: types with float components.
    pub fn is_float_like(self) -> bool {
        matches!(self, Type::Float | Type::Vec2 | Type::Vec3 | Type::Vec4 | Type::Color)
    }
    /// `vec2..4` or `color`.
    pub fn is_vector(self) -> bool {
        matches!(self, Type::Vec2 | Type::Vec3 | Type::Vec4 | Type::Color)
    }
    pub fn is_scalar(self) -> bool {
        matches!(self, Type::Int | Type::Float)
    }
    pub fn is_static(self) -> bool {
        matches!(self, Type::Texture | Type::Wrap | Type::Str)
    }
    /// The float vector type with `n` components (1 gives `float`).
    pub fn vec_of(n: usize) -> Option<Type> {
        match n {
            1 => Some(Type::Float),
            2 => Some(Type::Vec2),
            3 => Some(Type::Vec3),
            4 => Some(Type::Vec4),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Type::Bool => "bool",
            Type::Int => "int",
            Type::Float => "float",
            Type::Vec2 => "vec2",
            Type::Vec3 => "vec3",
            Type::Vec4 => "vec4",
            Type::Color => "color",
            Type::Material => "material",
            Type::Texture => "texture",
            Type::Wrap => "wrap mode",
            Type::Str => "string",
        }
    }
}

impl fmt::Display for Type {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Texture addressing outside [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Wrap {
    Repeat,
    Clamp,
    Mirror,
}

impl Wrap {
    pub const ALL: [Wrap; 3] = [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror];
    pub fn name(self) -> &'static str {
        match self {
            Wrap::Repeat => "repeat",
            Wrap::Clamp => "clamp",
            Wrap::Mirror => "mirror",
        }
    }
    pub fn from_name(name: &str) -> Option<Wrap> {
        Wrap::ALL.into_iter().find(|w| w.name() == name)
    }
    /// The mode's number where it is a run-time value (a `wrap` parameter's
    /// uniform, the `wrap` operand of the WGSL texture functions): its index
    /// in `ALL`.
    pub fn code(self) -> u32 {
        Wrap::ALL.iter().position(|w| *w == self).unwrap_or(0) as u32
    }
    /// The mode of a run-time code; out-of-range codes are `repeat`, as in
    /// the WGSL texture functions.
    pub fn from_code(code: f64) -> Wrap {
        Wrap::ALL.into_iter().find(|w| f64::from(w.code()) == code).unwrap_or(Wrap::Repeat)
    }
}

/// The shading point's inputs, supplied by the renderer. Everything is in
/// world space except `Po`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Global {
    /// World-space hit point (lights are in the same space).
    P,
    /// Object-space hit point: patterns that must stick to a moving or
    /// instanced object use this.
    Po,
    /// Shading normal (unit).
    N,
    /// Geometric normal (unit).
    Ng,
    /// Surface parameterization.
    Uv,
    /// Tangent along increasing u (unit, may be degenerate).
    T,
    /// Bitangent along increasing v (unit, may be degenerate).
    B,
    /// Direction from the eye to the point (unit).
    I,
    /// Scene time in seconds.
    Time,
    /// Screen-space differentials of P and uv (the pixel footprint).
    DPdx,
    DPdy,
    DUvdx,
    DUvdy,
    /// Derivatives of P along the surface parameters (not normalized; may
    /// be degenerate). T and B are these, normalized.
    DPdu,
    DPdv,
}

/// One row of the shading point's table.
#[derive(Clone, Copy, Debug)]
pub struct GlobalRow {
    pub global: Global,
    /// The name in the language and the member of WGSL's `ShadeInput`.
    pub name: &'static str,
    pub ty: Type,
    /// The member's WGSL type.
    pub wgsl: &'static str,
    /// Byte offset of the member in `ShadeInput` (uniform and storage
    /// layout rules alike: a `vec3<f32>` is 16-aligned).
    pub offset: u32,
}

const fn row(global: Global, name: &'static str, ty: Type, offset: u32) -> GlobalRow {
    let wgsl = match ty {
        Type::Float => "f32",
        Type::Vec2 => "vec2<f32>",
        _ => "vec3<f32>",
    };
    GlobalRow { global, name, ty, wgsl, offset }
}

/// The shading point: the one definition of its fields, in order, with
/// their types and their place in WGSL's `ShadeInput` (docs/wgsl-interface.md).
/// The interpreter's point, the emitted `ShadeInput` struct, the GPU
/// renderer's copy and the hosts' packers are derived from it.
///
/// ```
/// use shade_ir::types::{SHADING_POINT, Type};
///
/// let uv = SHADING_POINT.iter().find(|g| g.name == "uv").unwrap();
/// assert_eq!((uv.ty, uv.wgsl, uv.offset), (Type::Vec2, "vec2<f32>", 64));
/// assert!(shade_ir::types::shade_input_wgsl().contains("uv: vec2<f32>,"));
/// ```
pub const SHADING_POINT: [GlobalRow; 15] = [
    row(Global::P, "P", Type::Vec3, 0),
    row(Global::Po, "Po", Type::Vec3, 16),
    row(Global::N, "N", Type::Vec3, 32),
    row(Global::Ng, "Ng", Type::Vec3, 48),
    row(Global::Uv, "uv", Type::Vec2, 64),
    row(Global::T, "T", Type::Vec3, 80),
    row(Global::B, "B", Type::Vec3, 96),
    row(Global::I, "I", Type::Vec3, 112),
    row(Global::Time, "time", Type::Float, 124),
    row(Global::DPdx, "dPdx", Type::Vec3, 128),
    row(Global::DPdy, "dPdy", Type::Vec3, 144),
    row(Global::DUvdx, "duvdx", Type::Vec2, 160),
    row(Global::DUvdy, "duvdy", Type::Vec2, 168),
    row(Global::DPdu, "dPdu", Type::Vec3, 176),
    row(Global::DPdv, "dPdv", Type::Vec3, 192),
];

/// `ShadeInput`'s last member, after the globals: `visible: u32`, the
/// per-light shadow mask (bit k clear: light k is in shadow).
pub const SHADE_INPUT_VISIBLE_OFFSET: u32 = 204;
/// Size of `ShadeInput` in bytes.
pub const SHADE_INPUT_SIZE: u32 = 208;

// The table is in the enum's order, and its offsets follow WGSL's layout
// rules (each member aligned to 16 bytes for a vec3, 8 for a vec2, 4 for a
// scalar, right after the previous one), ending where `visible` starts.
const _: () = {
    let mut end: u32 = 0;
    let mut i = 0;
    while i < SHADING_POINT.len() {
        let r = SHADING_POINT[i];
        assert!(r.global as usize == i);
        let (align, size): (u32, u32) = match r.ty {
            Type::Float => (4, 4),
            Type::Vec2 => (8, 8),
            _ => (16, 12),
        };
        let at = end.div_ceil(align) * align;
        assert!(r.offset == at);
        end = at + size;
        i += 1;
    }
    assert!(SHADE_INPUT_VISIBLE_OFFSET == end);
    assert!(SHADE_INPUT_SIZE == (end + 4).div_ceil(16) * 16);
};

/// WGSL's `struct ShadeInput`, from [`SHADING_POINT`].
pub fn shade_input_wgsl() -> String {
    let mut s = String::from("struct ShadeInput {\n");
    for r in SHADING_POINT {
        s.push_str(&format!("    {}: {},\n", r.name, r.wgsl));
    }
    s.push_str("    visible: u32,\n}\n");
    s
}

impl Global {
    pub const ALL: [Global; 15] = {
        let mut all = [Global::P; 15];
        let mut i = 0;
        while i < 15 {
            all[i] = SHADING_POINT[i].global;
            i += 1;
        }
        all
    };
    pub fn row(self) -> &'static GlobalRow {
        &SHADING_POINT[self as usize]
    }
    pub fn name(self) -> &'static str {
        self.row().name
    }
    pub fn ty(self) -> Type {
        self.row().ty
    }
    /// Byte offset in `ShadeInput`.
    pub fn offset(self) -> u32 {
        self.row().offset
    }
    /// Scalar components (3, 2 or 1).
    pub fn components(self) -> usize {
        match self.ty() {
            Type::Float => 1,
            Type::Vec2 => 2,
            _ => 3,
        }
    }
    pub fn from_name(name: &str) -> Option<Global> {
        Global::ALL.into_iter().find(|g| g.name() == name)
    }
}
