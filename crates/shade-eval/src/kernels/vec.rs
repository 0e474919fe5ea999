//! Small generic vectors for the kernels: [`V2`], [`V3`], [`V4`].
//!
//! Deliberately minimal: componentwise `+ - * /`, multiplication and
//! division by a scalar (`v * s`, `v / s`; the scalar goes on the right),
//! negation, [`dot`](V3::dot), [`cross`](V3::cross) (3-D only),
//! [`length`](V3::length), [`max_abs_component`](V3::max_abs_component) and
//! [`map`](V3::map). Everything is plain IEEE arithmetic in `R`, no
//! fused operations, so an f32 result is what WGSL computes up to its
//! documented operation bounds.
//!
//! [`length`](V3::length) is the naive `sqrt(dot(v, v))`: it overflows for
//! components above about `sqrt(R::MAX)` and underflows below about
//! `sqrt(R::MIN_POSITIVE)`. Use `shading::normalize_or` for a direction
//! that must survive such inputs.

use super::Real;
use std::ops::{Add, Div, Mul, Neg, Sub};

macro_rules! define_vec {
    ($(#[$doc:meta])* $name:ident { $($field:ident),+ }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Default)]
        pub struct $name<R> {
            $(
                #[allow(missing_docs)]
                pub $field: R,
            )+
        }

        impl<R: Real> $name<R> {
            /// Builds a vector from its components.
            #[inline]
            pub fn new($($field: R),+) -> Self {
                Self { $($field),+ }
            }

            /// All components equal to `s`.
            #[inline]
            pub fn splat(s: R) -> Self {
                Self { $($field: s),+ }
            }

            /// Sum of the componentwise products (left to right, unfused).
            #[inline]
            pub fn dot(self, o: Self) -> R {
                let mut acc = R::ZERO;
                $( acc += self.$field * o.$field; )+
                acc
            }

            /// `sqrt(dot(self, self))`; see the module note on overflow.
            #[inline]
            pub fn length(self) -> R {
                self.dot(self).sqrt()
            }

            /// Largest absolute value of the components (NaN components are
            /// skipped, as `max` skips them; all-NaN gives 0).
            #[inline]
            pub fn max_abs_component(self) -> R {
                let mut m = R::ZERO;
                $( m = m.max(self.$field.abs()); )+
                m
            }

            /// Applies `f` to every component.
            #[inline]
            pub fn map(self, mut f: impl FnMut(R) -> R) -> Self {
                Self { $($field: f(self.$field)),+ }
            }

            /// True when every component is finite.
            #[inline]
            pub fn is_finite(self) -> bool {
                true $( && self.$field.is_finite() )+
            }
        }

        impl<R: Real> Add for $name<R> {
            type Output = Self;
            #[inline]
            fn add(self, o: Self) -> Self {
                Self { $($field: self.$field + o.$field),+ }
            }
        }

        impl<R: Real> Sub for $name<R> {
            type Output = Self;
            #[inline]
            fn sub(self, o: Self) -> Self {
                Self { $($field: self.$field - o.$field),+ }
            }
        }

        impl<R: Real> Mul for $name<R> {
            type Output = Self;
            #[inline]
            fn mul(self, o: Self) -> Self {
                Self { $($field: self.$field * o.$field),+ }
            }
        }

        impl<R: Real> Div for $name<R> {
            type Output = Self;
            #[inline]
            fn div(self, o: Self) -> Self {
                Self { $($field: self.$field / o.$field),+ }
            }
        }

        impl<R: Real> Mul<R> for $name<R> {
            type Output = Self;
            #[inline]
            fn mul(self, s: R) -> Self {
                Self { $($field: self.$field * s),+ }
            }
        }

        impl<R: Real> Div<R> for $name<R> {
            type Output = Self;
            #[inline]
            fn div(self, s: R) -> Self {
                Self { $($field: self.$field / s),+ }
            }
        }

        impl<R: Real> Neg for $name<R> {
            type Output = Self;
            #[inline]
            fn neg(self) -> Self {
                Self { $($field: -self.$field),+ }
            }
        }
    };
}

define_vec!(
    /// A 2-vector (texture coordinates).
    V2 { x, y }
);
define_vec!(
    /// A 3-vector (points, directions, normals, RGB colours).
    V3 { x, y, z }
);
define_vec!(
    /// A 4-vector (RGBA colours, homogeneous points).
    V4 { x, y, z, w }
);

impl<R: Real> V3<R> {
    /// Right-handed cross product `self x o`.
    #[inline]
    pub fn cross(self, o: Self) -> Self {
        Self { x: self.y * o.z - self.z * o.y, y: self.z * o.x - self.x * o.z, z: self.x * o.y - self.y * o.x }
    }
}

impl<R: Real> V4<R> {
    /// The first three components.
    #[inline]
    pub fn xyz(self) -> V3<R> {
        V3::new(self.x, self.y, self.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic() {
        let a = V3::new(1.0f64, 2.0, 3.0);
        let b = V3::new(4.0f64, -5.0, 6.0);
        assert_eq!(a + b, V3::new(5.0, -3.0, 9.0));
        assert_eq!(a - b, V3::new(-3.0, 7.0, -3.0));
        assert_eq!(a * b, V3::new(4.0, -10.0, 18.0));
        assert_eq!(a / V3::splat(2.0), V3::new(0.5, 1.0, 1.5));
        assert_eq!(a * 2.0, V3::new(2.0, 4.0, 6.0));
        assert_eq!(a / 2.0, V3::new(0.5, 1.0, 1.5));
        assert_eq!(-a, V3::new(-1.0, -2.0, -3.0));
        assert_eq!(a.dot(b), 12.0);
        assert_eq!(a.cross(b), V3::new(27.0, 6.0, -13.0));
        assert_eq!(V3::new(3.0f32, 4.0, 0.0).length(), 5.0);
        assert_eq!(b.max_abs_component(), 6.0);
        assert_eq!(a.map(|c| c * c), V3::new(1.0, 4.0, 9.0));
        assert_eq!(V2::new(1.0f32, 2.0).dot(V2::new(3.0, 4.0)), 11.0);
        assert_eq!(V4::new(1.0f32, 2.0, 3.0, 4.0).xyz(), V3::new(1.0, 2.0, 3.0));
        assert!(!V3::new(1.0f32, f32::NAN, 0.0).is_finite());
        assert_eq!(V3::new(f32::NAN, f32::NAN, f32::NAN).max_abs_component(), 0.0);
    }

    #[test]
    fn cross_is_right_handed() {
        let x = V3::new(1.0f32, 0.0, 0.0);
        let y = V3::new(0.0f32, 1.0, 0.0);
        assert_eq!(x.cross(y), V3::new(0.0, 0.0, 1.0));
    }
}
