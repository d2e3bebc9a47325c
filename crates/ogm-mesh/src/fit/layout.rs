//! The fit's unknowns: which variables each control point has, how they make the patch
//! corner data, and their derivatives (paper Sec. 4.1, with the boundary constraint).
//!
//! | point | unknowns | fixed |
//! |---|---|---|
//! | interior | `x, y, m_u, m_v, α_u, α_v, c_u, c_v` (14) | `c = I(x, y)` |
//! | on the top/bottom side | `t, m_v, c_t, c_v` (9) | `p = S(t)`, `m_u`, `α_u` from `t` and the neighbours' `t`, `α_v = 1` |
//! | on the left/right side | `s, m_u, c_s, c_u` (9) | likewise along `v` |
//! | corner | `c_t, c_s` (6) | position, tangents along the sides |
//!
//! With free colours every point also has `c` (3 more). A border point's colour derivative
//! along its side is kept per unit of spline parameter (`c_t`, so `c_u = c_t·(t_{i+1} − t_i)`):
//! then, like the tangent `m_u = S'(t)·(t_{i+1} − t_i)`, the data a patch sees depend only on
//! its own four corners, and `α_u = (t_i − t_{i−1})/(t_{i+1} − t_i)` scales both (Sec. 4.1).

use glam::{DVec2, DVec3};
use ogm_geom::{BezierSpline, CoonsPatch};

use super::field::Field;
use super::lin::Lin;
use crate::{ControlPoint, GradientMesh, MeshError, MeshObject};

/// Where a point sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Interior,
    /// On the top (`v = 0`) or bottom side: slides along `u`.
    AlongU,
    /// On the left (`u = 0`) or right side: slides along `v`.
    AlongV,
    Corner,
}

/// Data of one patch corner, each scalar with its derivatives:
/// `[P.x, P.y, DU.x, DU.y, DV.x, DV.y, C.r, C.g, C.b, CU.rgb, CV.rgb]`.
pub(crate) type CornerData = [Lin; 15];

/// The unknown layout of a `cols × rows` mesh.
pub(crate) struct Layout {
    pub(crate) cols: usize,
    pub(crate) rows: usize,
    pub(crate) free_colors: bool,
    kinds: Vec<Kind>,
    offsets: Vec<usize>,
}

impl Layout {
    pub(crate) fn new(cols: usize, rows: usize, free_colors: bool) -> Self {
        let mut kinds = Vec::with_capacity((cols + 1) * (rows + 1));
        let mut offsets = vec![0];
        for j in 0..=rows {
            for i in 0..=cols {
                let (bu, bv) = (i == 0 || i == cols, j == 0 || j == rows);
                let kind = match (bu, bv) {
                    (false, false) => Kind::Interior,
                    (false, true) => Kind::AlongU,
                    (true, false) => Kind::AlongV,
                    (true, true) => Kind::Corner,
                };
                let size = match kind {
                    Kind::Interior => 14,
                    Kind::AlongU | Kind::AlongV => 9,
                    Kind::Corner => 6,
                } + if free_colors { 3 } else { 0 };
                kinds.push(kind);
                offsets.push(offsets.last().unwrap() + size);
            }
        }
        Self {
            cols,
            rows,
            free_colors,
            kinds,
            offsets,
        }
    }

    pub(crate) fn points(&self) -> usize {
        self.kinds.len()
    }

    pub(crate) fn index(&self, i: usize, j: usize) -> usize {
        j * (self.cols + 1) + i
    }

    /// The four corner points of patch `p` (row-major patch index), in the corner order
    /// `(0,0) (1,0) (0,1) (1,1)`.
    pub(crate) fn patch_points(&self, p: usize) -> [usize; 4] {
        let (c, r) = (p % self.cols, p / self.cols);
        [
            self.index(c, r),
            self.index(c + 1, r),
            self.index(c, r + 1),
            self.index(c + 1, r + 1),
        ]
    }

    pub(crate) fn len(&self) -> usize {
        *self.offsets.last().unwrap()
    }

    pub(crate) fn offset(&self, point: usize) -> usize {
        self.offsets[point]
    }

    pub(crate) fn block_size(&self, point: usize) -> usize {
        self.offsets[point + 1] - self.offsets[point]
    }

    pub(crate) fn block_sizes(&self) -> Vec<usize> {
        (0..self.points()).map(|p| self.block_size(p)).collect()
    }

    /// Offset of the free colour `c` inside a block (the last three).
    fn color_slot(&self, point: usize) -> usize {
        self.offsets[point + 1] - 3
    }

    /// The side spline a point with this `(i, j)` slides along in `u` (top or bottom) and
    /// in `v` (left or right), for border points.
    fn u_side<'b>(&self, b: &'b CoonsPatch, j: usize) -> &'b BezierSpline {
        if j == 0 {
            b.top()
        } else {
            b.bottom()
        }
    }

    fn v_side<'b>(&self, b: &'b CoonsPatch, i: usize) -> &'b BezierSpline {
        if i == 0 {
            b.left()
        } else {
            b.right()
        }
    }

    /// The spline parameter of border point `(i, j)` along `u` as a [`Lin`]: a variable
    /// for side points, 0 or 1 at corners.
    fn t_u(&self, x: &[f64], i: usize, j: usize) -> Lin {
        if i == 0 {
            Lin::constant(0.0)
        } else if i == self.cols {
            Lin::constant(1.0)
        } else {
            let o = self.offset(self.index(i, j));
            Lin::var(o, x[o])
        }
    }

    fn t_v(&self, x: &[f64], i: usize, j: usize) -> Lin {
        if j == 0 {
            Lin::constant(0.0)
        } else if j == self.rows {
            Lin::constant(1.0)
        } else {
            let o = self.offset(self.index(i, j));
            Lin::var(o, x[o])
        }
    }

    /// The unknown vector of a mesh object.
    pub(crate) fn pack(&self, obj: &MeshObject) -> Result<Vec<f64>, MeshError> {
        let mesh = &obj.mesh;
        if (mesh.cols(), mesh.rows()) != (self.cols, self.rows)
            || obj.us.len() != self.cols + 1
            || obj.vs.len() != self.rows + 1
            || obj.us_bottom.len() != self.cols + 1
            || obj.vs_right.len() != self.rows + 1
        {
            return Err(MeshError::BorderMismatch);
        }
        let mut x = vec![0.0; self.len()];
        for j in 0..=self.rows {
            for i in 0..=self.cols {
                let k = self.index(i, j);
                let q = mesh.point(i, j);
                let o = self.offset(k);
                let us = if j == self.rows {
                    &obj.us_bottom
                } else {
                    &obj.us
                };
                let vs = if i == self.cols {
                    &obj.vs_right
                } else {
                    &obj.vs
                };
                let b = &mut x[o..o + self.block_size(k)];
                let du_plus = |t: &[f64], i: usize| {
                    if i < t.len() - 1 {
                        t[i + 1] - t[i]
                    } else {
                        t[i] - t[i - 1]
                    }
                };
                match self.kinds[k] {
                    Kind::Interior => {
                        b[..14].copy_from_slice(&[
                            q.pos.x, q.pos.y, q.m_u.x, q.m_u.y, q.m_v.x, q.m_v.y, q.alpha_u,
                            q.alpha_v, q.c_u.x, q.c_u.y, q.c_u.z, q.c_v.x, q.c_v.y, q.c_v.z,
                        ]);
                    }
                    Kind::AlongU => {
                        let ct = q.c_u / du_plus(us, i);
                        b[..9].copy_from_slice(&[
                            us[i], q.m_v.x, q.m_v.y, ct.x, ct.y, ct.z, q.c_v.x, q.c_v.y, q.c_v.z,
                        ]);
                    }
                    Kind::AlongV => {
                        let cs = q.c_v / du_plus(vs, j);
                        b[..9].copy_from_slice(&[
                            vs[j], q.m_u.x, q.m_u.y, cs.x, cs.y, cs.z, q.c_u.x, q.c_u.y, q.c_u.z,
                        ]);
                    }
                    Kind::Corner => {
                        let ct = q.c_u / du_plus(us, i);
                        let cs = q.c_v / du_plus(vs, j);
                        b[..6].copy_from_slice(&[ct.x, ct.y, ct.z, cs.x, cs.y, cs.z]);
                    }
                }
                if self.free_colors {
                    let s = self.color_slot(k) - o;
                    b[s..s + 3].copy_from_slice(&q.color.to_array());
                }
            }
        }
        Ok(x)
    }

    /// The border parameters `(top, bottom, left, right)` held in `x`.
    pub(crate) fn border_params(&self, x: &[f64]) -> [Vec<f64>; 4] {
        let u = |j: usize| (0..=self.cols).map(|i| self.t_u(x, i, j).value).collect();
        let v = |i: usize| (0..=self.rows).map(|j| self.t_v(x, i, j).value).collect();
        [u(0), u(self.rows), v(0), v(self.cols)]
    }

    /// Whether the border parameters are strictly increasing inside `(0, 1)` along every
    /// side (a step that breaks this folds the border and is rejected).
    pub(crate) fn border_ordered(&self, x: &[f64]) -> bool {
        self.border_disorder(x).is_empty()
    }

    /// The points on either side of every break in the border order (a pair of
    /// neighbours along a side whose parameters do not increase).
    pub(crate) fn border_disorder(&self, x: &[f64]) -> Vec<usize> {
        let mut out = Vec::new();
        for j in [0, self.rows] {
            for i in 0..self.cols {
                if !increasing(self.t_u(x, i, j).value, self.t_u(x, i + 1, j).value) {
                    out.extend([self.index(i, j), self.index(i + 1, j)]);
                }
            }
        }
        for i in [0, self.cols] {
            for j in 0..self.rows {
                if !increasing(self.t_v(x, i, j).value, self.t_v(x, i, j + 1).value) {
                    out.extend([self.index(i, j), self.index(i, j + 1)]);
                }
            }
        }
        out
    }

    /// The data of point `(i, j)` as corner `(a, b)` of a patch (`a = 1`: the point is
    /// the patch's `u = 1` corner, so it shows its `−u` side), with derivatives.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn corner(
        &self,
        x: &[f64],
        bnd: &CoonsPatch,
        colors: &dyn Field,
        i: usize,
        j: usize,
        a: usize,
        b: usize,
    ) -> CornerData {
        let k = self.index(i, j);
        let o = self.offset(k);
        let v = |n: usize| Lin::var(o + n, x[o + n]);
        let v2 = |n: usize| [v(n), v(n + 1)];
        let v3 = |n: usize| [v(n), v(n + 1), v(n + 2)];
        let c = Lin::constant;
        let (pos, du, dv): ([Lin; 2], [Lin; 2], [Lin; 2]);
        let (cu, cv): ([Lin; 3], [Lin; 3]);
        match self.kinds[k] {
            Kind::Interior => {
                pos = v2(0);
                let (su, sv) = (
                    if a == 1 { v(6) } else { c(1.0) },
                    if b == 1 { v(7) } else { c(1.0) },
                );
                du = v2(2).map(|m| m.mul(su));
                dv = v2(4).map(|m| m.mul(sv));
                cu = v3(8).map(|m| m.mul(su));
                cv = v3(11).map(|m| m.mul(sv));
            }
            Kind::AlongU => {
                let s = self.u_side(bnd, j);
                let t = v(0);
                pos = spline_point(s, t);
                let delta = self.delta_u(x, i, j, a);
                du = spline_tangent(s, t).map(|d| d.mul(delta));
                dv = v2(1);
                cu = v3(3).map(|ct| ct.mul(delta));
                cv = v3(6);
            }
            Kind::AlongV => {
                let s = self.v_side(bnd, i);
                let t = v(0);
                pos = spline_point(s, t);
                let delta = self.delta_v(x, i, j, b);
                dv = spline_tangent(s, t).map(|d| d.mul(delta));
                du = v2(1);
                cv = v3(3).map(|cs| cs.mul(delta));
                cu = v3(6);
            }
            Kind::Corner => {
                let (su, sv) = (self.u_side(bnd, j), self.v_side(bnd, i));
                let (tu, tv) = (self.t_u(x, i, j), self.t_v(x, i, j));
                pos = spline_point(su, tu);
                let (dlu, dlv) = (self.delta_u(x, i, j, a), self.delta_v(x, i, j, b));
                du = spline_tangent(su, tu).map(|d| d.mul(dlu));
                dv = spline_tangent(sv, tv).map(|d| d.mul(dlv));
                cu = v3(0).map(|ct| ct.mul(dlu));
                cv = v3(3).map(|cs| cs.mul(dlv));
            }
        }
        let col: [Lin; 3] = if self.free_colors {
            let s = self.color_slot(k);
            [
                Lin::var(s, x[s]),
                Lin::var(s + 1, x[s + 1]),
                Lin::var(s + 2, x[s + 2]),
            ]
        } else {
            let (val, gx, gy) = colors.sample(DVec2::new(pos[0].value, pos[1].value));
            let ch = |vc: f64, gxc: f64, gyc: f64| {
                pos[0]
                    .chain(vc, gxc)
                    .lincomb(1.0, pos[1].chain(0.0, gyc), 1.0)
            };
            [
                ch(val.x, gx.x, gy.x),
                ch(val.y, gx.y, gy.y),
                ch(val.z, gx.z, gy.z),
            ]
        };
        [
            pos[0], pos[1], du[0], du[1], dv[0], dv[1], col[0], col[1], col[2], cu[0], cu[1],
            cu[2], cv[0], cv[1], cv[2],
        ]
    }

    /// The parameter interval of the patch on side `a` of border point `(i, j)` along `u`:
    /// `t_{i+1} − t_i` (a = 0) or `t_i − t_{i−1}` (a = 1).
    fn delta_u(&self, x: &[f64], i: usize, j: usize, a: usize) -> Lin {
        let t = self.t_u(x, i, j);
        if a == 0 {
            self.t_u(x, i + 1, j).lincomb(1.0, t, -1.0)
        } else {
            t.lincomb(1.0, self.t_u(x, i - 1, j), -1.0)
        }
    }

    fn delta_v(&self, x: &[f64], i: usize, j: usize, b: usize) -> Lin {
        let t = self.t_v(x, i, j);
        if b == 0 {
            self.t_v(x, i, j + 1).lincomb(1.0, t, -1.0)
        } else {
            t.lincomb(1.0, self.t_v(x, i, j - 1), -1.0)
        }
    }

    /// The mesh the unknowns `x` describe.
    pub(crate) fn unpack(&self, x: &[f64], bnd: &CoonsPatch, colors: &dyn Field) -> GradientMesh {
        let mut points = Vec::with_capacity(self.points());
        for j in 0..=self.rows {
            for i in 0..=self.cols {
                // Seen from the + side where there is one (the point's own m_u, m_v), and
                // α = (− side)/(+ side).
                let a_plus = usize::from(i == self.cols);
                let b_plus = usize::from(j == self.rows);
                let d = self.corner(x, bnd, colors, i, j, a_plus, b_plus);
                let val = |k: usize| d[k].value;
                let mut q = ControlPoint {
                    pos: DVec2::new(val(0), val(1)),
                    m_u: DVec2::new(val(2), val(3)),
                    m_v: DVec2::new(val(4), val(5)),
                    color: DVec3::new(val(6), val(7), val(8)),
                    c_u: DVec3::new(val(9), val(10), val(11)),
                    c_v: DVec3::new(val(12), val(13), val(14)),
                    ..ControlPoint::default()
                };
                let k = self.index(i, j);
                let o = self.offset(k);
                match self.kinds[k] {
                    Kind::Interior => {
                        q.alpha_u = x[o + 6];
                        q.alpha_v = x[o + 7];
                    }
                    Kind::AlongU => {
                        q.alpha_u = self.delta_u(x, i, j, 1).value / self.delta_u(x, i, j, 0).value;
                    }
                    Kind::AlongV => {
                        q.alpha_v = self.delta_v(x, i, j, 1).value / self.delta_v(x, i, j, 0).value;
                    }
                    Kind::Corner => {}
                }
                points.push(q);
            }
        }
        GradientMesh::try_new(self.cols, self.rows, points).expect("the layout matches its grid")
    }
}

/// `a < b` (false if either is NaN).
fn increasing(a: f64, b: f64) -> bool {
    a < b
}

/// `S(t)` per component, with `∂/∂t = S'(t)`.
fn spline_point(s: &BezierSpline, t: Lin) -> [Lin; 2] {
    let (p, d) = (
        s.eval(t.value.clamp(0.0, 1.0)),
        s.deriv(t.value.clamp(0.0, 1.0)),
    );
    [t.chain(p.x, d.x), t.chain(p.y, d.y)]
}

/// `S'(t)` per component, with `∂/∂t = S''(t)`.
fn spline_tangent(s: &BezierSpline, t: Lin) -> [Lin; 2] {
    let tc = t.value.clamp(0.0, 1.0);
    let (d, dd) = (s.deriv(tc), s.deriv2(tc));
    [t.chain(d.x, dd.x), t.chain(d.y, dd.y)]
}
