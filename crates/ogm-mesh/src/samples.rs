//! Deterministic sample meshes for tests, benchmarks, golden images and documentation.

use glam::{DVec2, DVec3};
use ogm_geom::Surface;

use crate::{ControlPoint, GradientMesh};

/// A smooth, non-folding warp of the square `[0, size]²` (used as a surface to build
/// curved meshes from).
struct Warp {
    size: f64,
}

impl Warp {
    const A: f64 = 0.06;
}

impl Surface for Warp {
    /// `x = s·(u + A·sin(πv)·sin(2πu)/2)`, `y = s·(v + A·sin(πu)·sin(2πv)/2)`, inset by 4%.
    fn point(&self, u: f64, v: f64) -> DVec2 {
        use std::f64::consts::PI;
        let s = self.size * 0.92;
        let o = self.size * 0.04;
        DVec2::new(
            o + s * (u + 0.5 * Self::A * (PI * v).sin() * (2.0 * PI * u).sin()),
            o + s * (v + 0.5 * Self::A * (PI * u).sin() * (2.0 * PI * v).sin()),
        )
    }
    fn du(&self, u: f64, v: f64) -> DVec2 {
        use std::f64::consts::PI;
        let s = self.size * 0.92;
        DVec2::new(
            s * (1.0 + Self::A * PI * (PI * v).sin() * (2.0 * PI * u).cos()),
            s * 0.5 * Self::A * PI * (PI * u).cos() * (2.0 * PI * v).sin(),
        )
    }
    fn dv(&self, u: f64, v: f64) -> DVec2 {
        use std::f64::consts::PI;
        let s = self.size * 0.92;
        DVec2::new(
            s * 0.5 * Self::A * PI * (PI * v).cos() * (2.0 * PI * u).sin(),
            s * (1.0 + Self::A * PI * (PI * u).sin() * (2.0 * PI * v).cos()),
        )
    }
}

/// A colour field with saturated, smoothly varying hues over `[0, size]²`.
pub fn rainbow(p: DVec2, size: f64) -> DVec3 {
    let (x, y) = (p.x / size, p.y / size);
    DVec3::new(
        0.5 + 0.45 * (5.0 * x + 1.0).sin(),
        0.5 + 0.45 * (4.0 * y - 0.5 * x).cos(),
        0.5 + 0.45 * (3.0 * (x + y)).sin(),
    )
}

/// A curved `cols × rows` mesh filling most of a `size × size` canvas, with the
/// [`rainbow`] colours and monotone colour derivatives.
pub fn curved(cols: usize, rows: usize, size: f64) -> GradientMesh {
    GradientMesh::even(&Warp { size }, cols, rows, |p| rainbow(p, size))
        .expect("cols and rows are positive")
}

/// A curved mesh with mesh lines at uneven parameters (so `α ≠ 1`), for continuity and
/// insertion tests.
pub fn uneven(size: f64) -> GradientMesh {
    let us = [0.0, 0.2, 0.55, 0.7, 1.0];
    let vs = [0.0, 0.35, 0.5, 1.0];
    GradientMesh::from_surface(&Warp { size }, &us, &vs, |p| rainbow(p, size))
        .expect("knots are valid")
}

/// One patch over `[0, size]²` that folds over itself along `v`: the bottom corners' `v`
/// tangents point back up, so the bottom of the patch (larger `v`) overlaps its middle.
/// Colour runs red (top) to blue (bottom), so the fold rule is visible.
pub fn folded(size: f64) -> GradientMesh {
    let s = size;
    let red = DVec3::new(0.9, 0.15, 0.1);
    let blue = DVec3::new(0.1, 0.2, 0.9);
    let p = |x: f64, y: f64, m_v: DVec2, color: DVec3| ControlPoint {
        pos: DVec2::new(x, y),
        m_u: DVec2::new(0.8 * s, 0.0),
        m_v,
        color,
        ..ControlPoint::default()
    };
    let top = DVec2::new(0.0, 0.9 * s);
    let back = DVec2::new(0.0, -1.6 * s);
    let points = vec![
        p(0.1 * s, 0.1 * s, top, red),
        p(0.9 * s, 0.1 * s, top, red),
        p(0.1 * s, 0.55 * s, back, blue),
        p(0.9 * s, 0.55 * s, back, blue),
    ];
    GradientMesh::try_new(1, 1, points).expect("2x2 points make a 1x1 mesh")
}
