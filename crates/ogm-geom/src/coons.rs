//! [`CoonsPatch`]: the bilinearly blended Coons patch bounded by four Bézier splines
//! (paper Sec. 4.3: the object's boundary split into four sides seeds the mesh).
//!
//! ```text
//!            top T(u), v = 0, u: 0 → 1
//!    P00 ─────────────────────────────→ P10
//!     │                                  │
//!     │ left L(v)              right R(v)│
//!     │ u = 0, v: 0 → 1   u = 1, v: 0 → 1│
//!     ↓                                  ↓
//!    P01 ─────────────────────────────→ P11
//!            bottom B(u), v = 1, u: 0 → 1
//! ```
//!
//! ```text
//! C(u,v) = (1−v)·T(u) + v·B(u) + (1−u)·L(v) + u·R(v)
//!          − [(1−u)(1−v)·P00 + u(1−v)·P10 + (1−u)v·P01 + uv·P11]
//! ∂C/∂u  = (1−v)·T'(u) + v·B'(u) − L(v) + R(v)
//!          − [(1−v)·(P10 − P00) + v·(P11 − P01)]
//! ∂C/∂v  = −T(u) + B(u) + (1−u)·L'(v) + u·R'(v)
//!          − [(1−u)·(P01 − P00) + u·(P11 − P10)]
//! ```
//!
//! (Coons, "Surfaces for computer-aided design of space forms", MIT MAC-TR-41, 1967;
//! Farin, *Curves and Surfaces for CAGD*, ch. 22.) The patch interpolates its four sides.

use glam::DVec2;

use crate::{BezierSpline, GeomError, Surface};

/// A Coons patch over `(u, v) ∈ [0, 1]²` bounded by four splines; see the module docs for
/// the orientation of the sides.
#[derive(Clone, Debug, PartialEq)]
pub struct CoonsPatch {
    top: BezierSpline,
    right: BezierSpline,
    bottom: BezierSpline,
    left: BezierSpline,
    /// `P00, P10, P01, P11`.
    corners: [DVec2; 4],
}

/// Moves the two ends of `s` to `a` and `b`, carrying the adjacent handles along so the
/// end tangents are unchanged.
fn snap_ends(s: &BezierSpline, a: DVec2, b: DVec2) -> BezierSpline {
    let mut segs = s.segments().to_vec();
    let n = segs.len();
    let da = crate::to_point(a) - segs[0].p0;
    segs[0].p0 += da;
    segs[0].p1 += da;
    let db = crate::to_point(b) - segs[n - 1].p3;
    segs[n - 1].p3 += db;
    segs[n - 1].p2 += db;
    // Re-join: with one segment both ends were moved on the same cubic, which is fine; with
    // several, interior joins are untouched.
    BezierSpline::try_new(segs).expect("snapping the ends keeps a valid chain")
}

impl CoonsPatch {
    /// The patch bounded by `top` (v = 0), `right` (u = 1), `bottom` (v = 1) and `left`
    /// (u = 0), each oriented as in the module docs.
    ///
    /// The sides must meet at the four corners within `tolerance` (distance in the sides'
    /// units): `top.start ≈ left.start`, `top.end ≈ right.start`, `bottom.start ≈ left.end`,
    /// `bottom.end ≈ right.end`, else [`GeomError::CornerMismatch`]. Each corner is stored as
    /// the midpoint of the two ends meeting there, and the sides' ends are moved onto it
    /// (with their handles, so tangents are kept), so that the patch interpolates its stored
    /// sides exactly.
    pub fn try_new(
        top: BezierSpline,
        right: BezierSpline,
        bottom: BezierSpline,
        left: BezierSpline,
        tolerance: f64,
    ) -> Result<Self, GeomError> {
        if !tolerance.is_finite() || tolerance < 0.0 {
            return Err(GeomError::InvalidOption(
                "Coons corner tolerance must be finite and ≥ 0",
            ));
        }
        let pairs = [
            ("(0,0)", top.start(), left.start()),
            ("(1,0)", top.end(), right.start()),
            ("(0,1)", bottom.start(), left.end()),
            ("(1,1)", bottom.end(), right.end()),
        ];
        let mut corners = [DVec2::ZERO; 4];
        for (k, (corner, a, b)) in pairs.into_iter().enumerate() {
            let gap = a.distance(b);
            if gap > tolerance {
                return Err(GeomError::CornerMismatch {
                    corner,
                    gap,
                    tolerance,
                });
            }
            corners[k] = if a == b { a } else { a.midpoint(b) };
        }
        let [p00, p10, p01, p11] = corners;
        Ok(Self {
            top: snap_ends(&top, p00, p10),
            right: snap_ends(&right, p10, p11),
            bottom: snap_ends(&bottom, p01, p11),
            left: snap_ends(&left, p00, p01),
            corners,
        })
    }

    /// The patch with straight sides between four corners `P00, P10, P01, P11`: the
    /// bilinear map `C(u,v) = (1−u)(1−v)P00 + u(1−v)P10 + (1−u)v·P01 + uv·P11`.
    pub fn from_corners(corners: [DVec2; 4]) -> Self {
        let [p00, p10, p01, p11] = corners;
        Self {
            top: BezierSpline::line(p00, p10),
            right: BezierSpline::line(p10, p11),
            bottom: BezierSpline::line(p01, p11),
            left: BezierSpline::line(p00, p01),
            corners,
        }
    }

    /// The axis-aligned rectangle from `(x0, y0)` (at `u = v = 0`) to `(x1, y1)` (at
    /// `u = v = 1`): `C(u, v) = (x0 + u(x1 − x0), y0 + v(y1 − y0))`, the full-frame case.
    pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Self::from_corners([
            DVec2::new(x0, y0),
            DVec2::new(x1, y0),
            DVec2::new(x0, y1),
            DVec2::new(x1, y1),
        ])
    }

    /// The `v = 0` side, `u: 0 → 1`.
    pub fn top(&self) -> &BezierSpline {
        &self.top
    }

    /// The `u = 1` side, `v: 0 → 1`.
    pub fn right(&self) -> &BezierSpline {
        &self.right
    }

    /// The `v = 1` side, `u: 0 → 1`.
    pub fn bottom(&self) -> &BezierSpline {
        &self.bottom
    }

    /// The `u = 0` side, `v: 0 → 1`.
    pub fn left(&self) -> &BezierSpline {
        &self.left
    }

    /// The corners `P00, P10, P01, P11` (order `(u,v) = (0,0) (1,0) (0,1) (1,1)`, as for
    /// [`crate::FergusonPatch`]).
    pub fn corners(&self) -> [DVec2; 4] {
        self.corners
    }

    /// `(C, ∂C/∂u, ∂C/∂v)` at `(u, v)`, sharing the side evaluations.
    pub fn eval_with_derivs(&self, u: f64, v: f64) -> (DVec2, DVec2, DVec2) {
        let [p00, p10, p01, p11] = self.corners;
        let (t, b, l, r) = (
            self.top.eval(u),
            self.bottom.eval(u),
            self.left.eval(v),
            self.right.eval(v),
        );
        let (tu, bu, lv, rv) = (
            self.top.deriv(u),
            self.bottom.deriv(u),
            self.left.deriv(v),
            self.right.deriv(v),
        );
        let (iu, iv) = (1.0 - u, 1.0 - v);
        let bilinear = p00 * (iu * iv) + p10 * (u * iv) + p01 * (iu * v) + p11 * (u * v);
        let p = t * iv + b * v + l * iu + r * u - bilinear;
        let du = tu * iv + bu * v - l + r - ((p10 - p00) * iv + (p11 - p01) * v);
        let dv = b - t + lv * iu + rv * u - ((p01 - p00) * iu + (p11 - p10) * u);
        (p, du, dv)
    }

    /// `(∂C/∂u, ∂C/∂v)` at every `(us[i], vs[j])`, row-major (`j · us.len() + i`): the same
    /// numbers as [`CoonsPatch::eval_with_derivs`], bit for bit, with each side evaluated
    /// once per parameter instead of once per sample (`2·(|us| + |vs|)` curve evaluations
    /// and as many derivatives, not `4·|us|·|vs|` of each): the module docs' `∂C/∂u`
    /// needs `T′(u), B′(u)` per column and `L(v), R(v)` per row, `∂C/∂v` needs `T(u), B(u)`
    /// per column and `L′(v), R′(v)` per row.
    pub fn derivs_on_grid(&self, us: &[f64], vs: &[f64]) -> Vec<(DVec2, DVec2)> {
        let [p00, p10, p01, p11] = self.corners;
        let along_u: Vec<_> = us
            .iter()
            .map(|&u| {
                let (t, b) = (self.top.eval(u), self.bottom.eval(u));
                (t, b, self.top.deriv(u), self.bottom.deriv(u))
            })
            .collect();
        let mut out = Vec::with_capacity(us.len() * vs.len());
        for &v in vs {
            let (l, r) = (self.left.eval(v), self.right.eval(v));
            let (lv, rv) = (self.left.deriv(v), self.right.deriv(v));
            let iv = 1.0 - v;
            for (&u, &(t, b, tu, bu)) in us.iter().zip(&along_u) {
                let iu = 1.0 - u;
                let du = tu * iv + bu * v - l + r - ((p10 - p00) * iv + (p11 - p01) * v);
                let dv = b - t + lv * iu + rv * u - ((p01 - p00) * iu + (p11 - p10) * u);
                out.push((du, dv));
            }
        }
        out
    }
}

impl Surface for CoonsPatch {
    fn point(&self, u: f64, v: f64) -> DVec2 {
        let [p00, p10, p01, p11] = self.corners;
        let (iu, iv) = (1.0 - u, 1.0 - v);
        self.top.eval(u) * iv
            + self.bottom.eval(u) * v
            + self.left.eval(v) * iu
            + self.right.eval(v) * u
            - (p00 * (iu * iv) + p10 * (u * iv) + p01 * (iu * v) + p11 * (u * v))
    }
    fn du(&self, u: f64, v: f64) -> DVec2 {
        self.eval_with_derivs(u, v).1
    }
    fn dv(&self, u: f64, v: f64) -> DVec2 {
        self.eval_with_derivs(u, v).2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::{CubicBez, Point};

    #[test]
    fn derivs_on_grid_are_eval_with_derivs_bit_for_bit() {
        let s = |a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]| {
            BezierSpline::try_new(vec![CubicBez::new(
                Point::new(a[0], a[1]),
                Point::new(b[0], b[1]),
                Point::new(c[0], c[1]),
                Point::new(d[0], d[1]),
            )])
            .unwrap()
        };
        let patch = CoonsPatch::try_new(
            s([0.0, 0.0], [3.0, -2.0], [7.0, 1.0], [10.0, 0.0]),
            s([10.0, 0.0], [12.0, 3.0], [9.0, 6.0], [11.0, 8.0]),
            s([0.5, 8.5], [4.0, 11.0], [7.0, 7.0], [11.0, 8.0]),
            s([0.0, 0.0], [-2.0, 3.0], [2.0, 5.0], [0.5, 8.5]),
            0.0,
        )
        .unwrap();
        let (us, vs) = ([0.0, 0.1, 0.37, 0.9, 1.0], [0.05, 0.5, 0.77]);
        let grid = patch.derivs_on_grid(&us, &vs);
        assert_eq!(grid.len(), us.len() * vs.len());
        for (j, &v) in vs.iter().enumerate() {
            for (i, &u) in us.iter().enumerate() {
                let (_, du, dv) = patch.eval_with_derivs(u, v);
                assert_eq!(grid[j * us.len() + i], (du, dv), "at ({u}, {v})");
            }
        }
    }

    #[test]
    fn rect_is_affine() {
        let c = CoonsPatch::rect(2.0, 3.0, 10.0, 7.0);
        let (p, du, dv) = c.eval_with_derivs(0.25, 0.75);
        assert!((p - DVec2::new(4.0, 6.0)).length() < 1e-14);
        assert!((du - DVec2::new(8.0, 0.0)).length() < 1e-13);
        assert!((dv - DVec2::new(0.0, 4.0)).length() < 1e-13);
        assert_eq!(c.point(1.0, 1.0), DVec2::new(10.0, 7.0));
    }

    #[test]
    fn corner_mismatch_is_reported_and_small_gaps_are_closed() {
        let a = DVec2::new(0.0, 0.0);
        let b = DVec2::new(1.0, 0.0);
        let c = DVec2::new(0.0, 1.0);
        let d = DVec2::new(1.0, 1.0);
        let off = DVec2::new(0.0, 1e-3);
        let l = BezierSpline::line;
        let err = CoonsPatch::try_new(l(a, b), l(b, d), l(c, d), l(a + off, c), 1e-4);
        assert!(matches!(
            err,
            Err(GeomError::CornerMismatch {
                corner: "(0,0)",
                ..
            })
        ));
        let ok = CoonsPatch::try_new(l(a, b), l(b, d), l(c, d), l(a + off, c), 1e-2).unwrap();
        assert_eq!(ok.corners()[0], a + off * 0.5);
        assert_eq!(ok.point(0.0, 0.0), a + off * 0.5);
        assert_eq!(ok.top().start(), ok.left().start());
    }
}
