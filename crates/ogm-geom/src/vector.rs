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

/// The parameter of the point of the segment `ab` nearest to `p`:
/// `t = clamp(⟨p − a, b − a⟩ / |b − a|², 0, 1)` (0 if the segment is a point).
pub fn segment_param(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The distance from `p` to the segment `ab`: `|p − (a + t·(b − a))|` with `t` from
/// [`segment_param`] (the distance to `a` if the segment is a point).
pub fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let t = segment_param(p, a, b);
    (p - (a + (b - a) * t)).length()
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_segment_distance_is_to_the_nearest_point_of_the_segment() {
        let (a, b) = (DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0));
        assert_eq!(segment_distance(DVec2::new(2.0, 3.0), a, b), 3.0);
        assert_eq!(segment_distance(DVec2::new(7.0, 4.0), a, b), 5.0);
        assert_eq!(segment_distance(DVec2::new(-3.0, -4.0), a, b), 5.0);
        assert_eq!(segment_distance(DVec2::new(3.0, 4.0), a, a), 5.0);
        assert_eq!(segment_param(DVec2::new(2.0, 3.0), a, b), 0.5);
        assert_eq!(segment_param(DVec2::new(-3.0, -4.0), a, b), 0.0);
        assert_eq!(segment_param(DVec2::new(9.0, 1.0), a, b), 1.0);
    }
}
