//! The cubic Hermite basis and Hermite curve segments (paper Eq. 2, with erratum 1).
//!
//! A cubic Hermite segment runs from `p0` to `p1` with end tangents `t0`, `t1`:
//!
//! ```text
//! H(t) = h00(t)·p0 + h01(t)·p1 + h10(t)·t0 + h11(t)·t1
//! h00 = 1 − 3t² + 2t³     h01 = 3t² − 2t³
//! h10 = t − 2t² + t³      h11 = t³ − t²
//! ```
//!
//! In the paper's matrix form `H(t) = U·C·[p0 p1 t0 t1]ᵀ`, `U = [1 t t² t³]`, with
//! `C = [[1,0,0,0],[0,0,1,0],[−3,3,−2,−1],[2,−2,1,1]]`. The paper prints the last row as
//! `[−2 2 1 1]`, which does not interpolate (`../shared/paper/NOTES.md`, erratum 1).

use kurbo::CubicBez;

use crate::{from_point, to_point, Vector};

/// The Hermite matrix `C` of Eq. 2 (corrected): `U·C = [h00 h01 h10 h11]`.
pub const HERMITE_MATRIX: [[f64; 4]; 4] = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [-3.0, 3.0, -2.0, -1.0],
    [2.0, -2.0, 1.0, 1.0],
];

/// The four Hermite basis functions at `t`: `[h00, h01, h10, h11]` (weights of `p0`, `p1`,
/// `t0`, `t1`).
#[inline]
pub fn basis(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        1.0 - 3.0 * t2 + 2.0 * t3,
        3.0 * t2 - 2.0 * t3,
        t - 2.0 * t2 + t3,
        t3 - t2,
    ]
}

/// First derivatives of the basis: `[h00', h01', h10', h11']`
/// = `[−6t + 6t², 6t − 6t², 1 − 4t + 3t², 3t² − 2t]`.
#[inline]
pub fn basis_deriv(t: f64) -> [f64; 4] {
    let t2 = t * t;
    [
        -6.0 * t + 6.0 * t2,
        6.0 * t - 6.0 * t2,
        1.0 - 4.0 * t + 3.0 * t2,
        3.0 * t2 - 2.0 * t,
    ]
}

/// Second derivatives of the basis: `[12t − 6, 6 − 12t, 6t − 4, 6t − 2]`.
#[inline]
pub fn basis_deriv2(t: f64) -> [f64; 4] {
    [12.0 * t - 6.0, 6.0 - 12.0 * t, 6.0 * t - 4.0, 6.0 * t - 2.0]
}

/// A cubic Hermite segment: end values and end tangents (derivatives w.r.t. `t ∈ [0, 1]`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Hermite<T> {
    /// Value at `t = 0`.
    pub p0: T,
    /// Value at `t = 1`.
    pub p1: T,
    /// Derivative at `t = 0`.
    pub t0: T,
    /// Derivative at `t = 1`.
    pub t1: T,
}

impl<T: Vector> Hermite<T> {
    /// A segment from its ends and end tangents.
    pub fn new(p0: T, p1: T, t0: T, t1: T) -> Self {
        Self { p0, p1, t0, t1 }
    }

    /// Combines the four data with basis weights `w`.
    #[inline]
    pub fn combine(&self, w: [f64; 4]) -> T {
        self.p0 * w[0] + self.p1 * w[1] + self.t0 * w[2] + self.t1 * w[3]
    }

    /// `H(t)`.
    pub fn eval(&self, t: f64) -> T {
        self.combine(basis(t))
    }

    /// `H'(t)`.
    pub fn deriv(&self, t: f64) -> T {
        self.combine(basis_deriv(t))
    }

    /// `H''(t)`.
    pub fn deriv2(&self, t: f64) -> T {
        self.combine(basis_deriv2(t))
    }

    /// The segment restricted to `[a, b]` and re-parametrised over `[0, 1]`: values at the
    /// ends, tangents scaled by `b − a` (exact: a cubic restricted is a cubic).
    pub fn subsegment(&self, a: f64, b: f64) -> Self {
        let s = b - a;
        Self::new(
            self.eval(a),
            self.eval(b),
            self.deriv(a) * s,
            self.deriv(b) * s,
        )
    }

    /// The cubic Bézier control values of the same curve:
    /// `b0 = p0, b1 = p0 + t0/3, b2 = p1 − t1/3, b3 = p1`.
    pub fn to_bezier(&self) -> [T; 4] {
        let third = 1.0 / 3.0;
        [
            self.p0,
            self.p0 + self.t0 * third,
            self.p1 - self.t1 * third,
            self.p1,
        ]
    }

    /// The Hermite form of a cubic Bézier: `t0 = 3(b1 − b0)`, `t1 = 3(b3 − b2)`.
    pub fn from_bezier(b: [T; 4]) -> Self {
        Self::new(b[0], b[3], (b[1] - b[0]) * 3.0, (b[3] - b[2]) * 3.0)
    }
}

impl Hermite<glam::DVec2> {
    /// This segment as a kurbo cubic Bézier (exact).
    pub fn to_cubic_bez(&self) -> CubicBez {
        let b = self.to_bezier();
        CubicBez::new(
            to_point(b[0]),
            to_point(b[1]),
            to_point(b[2]),
            to_point(b[3]),
        )
    }

    /// The Hermite form of a kurbo cubic Bézier (exact).
    pub fn from_cubic_bez(c: CubicBez) -> Self {
        Self::from_bezier([
            from_point(c.p0),
            from_point(c.p1),
            from_point(c.p2),
            from_point(c.p3),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_rows_give_the_basis() {
        for &t in &[0.0, 0.25, 0.5, 0.9, 1.0] {
            let u = [1.0, t, t * t, t * t * t];
            let b = basis(t);
            for (j, bj) in b.iter().enumerate() {
                let uc: f64 = (0..4).map(|i| u[i] * HERMITE_MATRIX[i][j]).sum();
                assert!((uc - bj).abs() < 1e-15);
            }
        }
        // The interpolation property that erratum 1 breaks.
        assert_eq!(basis(0.0), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(basis(1.0), [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(basis_deriv(0.0), [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(basis_deriv(1.0), [0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let h = 1e-6;
        for &t in &[0.1, 0.4, 0.77] {
            let (b0, b1, d, d0, d1, dd) = (
                basis(t - h),
                basis(t + h),
                basis_deriv(t),
                basis_deriv(t - h),
                basis_deriv(t + h),
                basis_deriv2(t),
            );
            for i in 0..4 {
                assert!(((b1[i] - b0[i]) / (2.0 * h) - d[i]).abs() < 1e-8);
                assert!(((d1[i] - d0[i]) / (2.0 * h) - dd[i]).abs() < 1e-7);
            }
        }
    }
}
