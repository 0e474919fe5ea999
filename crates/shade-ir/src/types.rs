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

impl Global {
    pub const ALL: [Global; 15] = [
        Global::P,
        Global::Po,
        Global::N,
        Global::Ng,
        Global::Uv,
        Global::T,
        Global::B,
        Global::I,
        Global::Time,
        Global::DPdx,
        Global::DPdy,
        Global::DUvdx,
        Global::DUvdy,
        Global::DPdu,
        Global::DPdv,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Global::P => "P",
            Global::Po => "Po",
            Global::N => "N",
            Global::Ng => "Ng",
            Global::Uv => "uv",
            Global::T => "T",
            Global::B => "B",
            Global::I => "I",
            Global::Time => "time",
            Global::DPdx => "dPdx",
            Global::DPdy => "dPdy",
            Global::DUvdx => "duvdx",
            Global::DUvdy => "duvdy",
            Global::DPdu => "dPdu",
            Global::DPdv => "dPdv",
        }
    }
    pub fn ty(self) -> Type {
        match self {
            Global::Uv | Global::DUvdx | Global::DUvdy => Type::Vec2,
            Global::Time => Type::Float,
            _ => Type::Vec3,
        }
    }
    pub fn from_name(name: &str) -> Option<Global> {
        Global::ALL.into_iter().find(|g| g.name() == name)
    }
}
