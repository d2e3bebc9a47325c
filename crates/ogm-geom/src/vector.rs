//! [`Vector`]: what a patch can carry (positions, colours, scalars).

use std::ops::{Add, Mul, Sub};

use glam::{DVec2, DVec3};

/// A value a Hermite curve or Ferguson patch can interpolate: anything that forms a real
/// vector space (positions as [`DVec2`], RGB colours as [`DVec3`], plain `f64`).
pub trait Vector:
    Copy + Default + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self>
{
}

impl Vector for f64 {}
impl Vector for DVec2 {}
impl Vector for DVec3 {}

/// Converts a glam vector to a kurbo point.
pub fn to_point(v: DVec2) -> kurbo::Point {
    kurbo::Point::new(v.x, v.y)
}

/// Converts a kurbo point to a glam vector.
pub fn from_point(p: kurbo::Point) -> DVec2 {
    DVec2::new(p.x, p.y)
}

/// Converts a kurbo vector to a glam vector.
pub fn from_vec2(v: kurbo::Vec2) -> DVec2 {
    DVec2::new(v.x, v.y)
}
