//! Mesh-line insertion: splitting a column (or row) of patches at a parameter value
//! without changing the surface.

use glam::{DVec2, DVec3};
use ogm_geom::{FergusonPatch, PatchWeights};

use crate::{ControlPoint, GradientMesh, MeshError};

impl GradientMesh {
    /// Inserts a `v`-running mesh line (a new column of points) through patch column `col`
    /// at its local parameter `u = s ∈ (0, 1)`, splitting every patch of the column in two.
    ///
    /// A bicubic restricted to `[0, s]` or `[s, 1]` in `u` is again a bicubic, so the split
    /// is exact: the new points take `m(s, v_j)`, `m_u = ∂m/∂u·(1 − s)` with
    /// `α_u = s/(1 − s)`, `m_v = ∂m/∂v`, twist `∂²m/∂u∂v·(1 − s)` (the same for colours), and
    /// the old points of the column rescale their `u` data (`m_u, c_u, twists ×s` and
    /// `α_u ÷ s` on the left, `α_u ×(1 − s)` on the right) so that every other patch is
    /// unchanged.
    ///
    /// Exactness needs one more thing of the model: where a new point sits on an interior
    /// row line, the patches above and below must see its `v` tangent as `α_v·m_v` and
    /// `m_v`. That holds when `α_v` is equal at the two old points on that row line (every
    /// mesh built by [`GradientMesh::from_surface`] has it); otherwise the new `α_v` is the
    /// least-squares ratio of the two tangents and the split is close, not exact.
    pub fn insert_u_line(&mut self, col: usize, s: f64) -> Result<(), MeshError> {
        if col >= self.cols() {
            return Err(MeshError::Parameter(format!(
                "column {col} is outside a mesh of {} columns",
                self.cols()
            )));
        }
        if !(s > 0.0 && s < 1.0) {
            return Err(MeshError::Parameter(format!(
                "split parameter {s} is not inside (0, 1)"
            )));
        }
        let (cols, rows) = (self.cols(), self.rows());
        let mut new_col = Vec::with_capacity(rows + 1);
        for j in 0..=rows {
            // The patch below the row line (v = 0 of patch row j) or, on the last line,
            // the patch above it (v = 1 of patch row j − 1).
            let below = (j < rows).then(|| (self.patch_geometry(col, j), self.patch_color(col, j)));
            let above = (j > 0).then(|| {
                (
                    self.patch_geometry(col, j - 1),
                    self.patch_color(col, j - 1),
                )
            });
            let g_b = below.as_ref().map(|(g, c)| split_data(g, c, s, 0.0));
            let g_a = above.as_ref().map(|(g, c)| split_data(g, c, s, 1.0));
            let q = match (g_b, g_a) {
                (Some(b), Some(a)) => {
                    let alpha_v = ratio(a.m_v, b.m_v, self.point(col, j).alpha_v);
                    ControlPoint { alpha_v, ..b.point }
                }
                (Some(b), None) => ControlPoint {
                    alpha_v: 1.0,
                    ..b.point
                },
                (None, Some(a)) => ControlPoint {
                    alpha_v: 1.0,
                    ..a.point
                },
                (None, None) => unreachable!("a mesh has at least one row"),
            };
            new_col.push(q);
        }
        let mut points = Vec::with_capacity((cols + 2) * (rows + 1));
        for (j, q_new) in new_col.into_iter().enumerate() {
            for i in 0..=cols {
                let mut q = *self.point(i, j);
                if i == col {
                    q.m_u *= s;
                    q.c_u *= s;
                    q.m_uv *= s;
                    q.c_uv *= s;
                    q.alpha_u /= s;
                }
                if i == col + 1 {
                    q.alpha_u *= 1.0 - s;
                }
                points.push(q);
                if i == col {
                    points.push(q_new);
                }
            }
        }
        *self = GradientMesh::try_new(cols + 1, rows, points)?;
        Ok(())
    }

    /// Inserts a `u`-running mesh line (a new row of points) through patch row `row` at its
    /// local parameter `v = t ∈ (0, 1)`; the transpose of [`GradientMesh::insert_u_line`].
    pub fn insert_v_line(&mut self, row: usize, t: f64) -> Result<(), MeshError> {
        let mut m = self.transposed();
        m.insert_u_line(row, t)?;
        *self = m.transposed();
        Ok(())
    }
}

/// The new point's data at `(s, v)` of a patch (`v` = 0 or 1), as a control point with
/// `+u`-side scaling, plus its raw `∂m/∂v` there (for the `α_v` ratio).
struct Split {
    point: ControlPoint,
    m_v: DVec2,
}

fn split_data(g: &FergusonPatch<DVec2>, c: &FergusonPatch<DVec3>, s: f64, v: f64) -> Split {
    let r = 1.0 - s;
    let uv = PatchWeights::deriv_uv(s, v);
    let m_v = g.deriv_v(s, v);
    // Taken on the v = 1 edge (the last row line only), these are the −v side's values,
    // which equal the point's own with α_v = 1.
    let point = ControlPoint {
        pos: g.eval(s, v),
        m_u: g.deriv_u(s, v) * r,
        m_v,
        alpha_u: s / r,
        alpha_v: 1.0,
        color: c.eval(s, v),
        c_u: c.deriv_u(s, v) * r,
        c_v: c.deriv_v(s, v),
        m_uv: g.combine(&uv) * r,
        c_uv: c.combine(&uv) * r,
    };
    Split { point, m_v }
}

/// The scale `α` with `above ≈ α·below` (least squares), or `fallback` if `below` vanishes.
fn ratio(above: DVec2, below: DVec2, fallback: f64) -> f64 {
    let bb = below.length_squared();
    if bb > 0.0 {
        above.dot(below) / bb
    } else {
        fallback
    }
}
