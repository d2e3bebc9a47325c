//! [`GradientMesh`]: a grid of control points and the Ferguson patches they define.

use glam::{DVec2, DVec3};
use ogm_geom::{Corner, FergusonPatch, Vector};

use crate::{ControlPoint, MeshError};

/// A gradient mesh: `cols × rows` Ferguson patches on a grid of `(cols + 1) × (rows + 1)`
/// control points (paper Sec. 3.1).
///
/// Point `(i, j)` is column `i` (along `u`, left to right) and row `j` (along `v`, top to
/// bottom); patch `(c, r)` has corners `(c, r)`, `(c + 1, r)`, `(c, r + 1)`, `(c + 1, r + 1)`
/// as its `(u, v)` corners `(0,0) (1,0) (0,1) (1,1)`. Patches are ordered row-major
/// (`r · cols + c`), which is also their paint order (later patches paint over earlier
/// ones where a mesh overlaps itself, as in PDF shading types 6 and 7).
#[derive(Clone, Debug, PartialEq)]
pub struct GradientMesh {
    cols: usize,
    rows: usize,
    points: Vec<ControlPoint>,
}

impl GradientMesh {
    /// A mesh from its patch counts and `(cols + 1)·(rows + 1)` points, row-major.
    pub fn try_new(cols: usize, rows: usize, points: Vec<ControlPoint>) -> Result<Self, MeshError> {
        if cols == 0 || rows == 0 {
            return Err(MeshError::EmptyGrid { cols, rows });
        }
        let want = (cols + 1) * (rows + 1);
        if points.len() != want {
            return Err(MeshError::PointCount {
                cols,
                rows,
                expected: want,
                got: points.len(),
            });
        }
        Ok(Self { cols, rows, points })
    }

    /// Patches along `u` (columns).
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Patches along `v` (rows).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of patches.
    pub fn patch_count(&self) -> usize {
        self.cols * self.rows
    }

    /// All points, row-major (`j · (cols + 1) + i`).
    pub fn points(&self) -> &[ControlPoint] {
        &self.points
    }

    /// All points, mutable.
    pub fn points_mut(&mut self) -> &mut [ControlPoint] {
        &mut self.points
    }

    /// The mesh under the map `p ↦ diag(s)·p + t`: positions mapped, tangents and twists
    /// scaled by `s` (they are derivatives of the position), colours and α unchanged. Each
    /// patch's surface (Eq. 1) is linear in its geometric coefficients, so it is mapped
    /// exactly: the patch of the mapped mesh at `(u, v)` is the mapped point of the patch.
    pub fn map_geometry(&mut self, s: DVec2, t: DVec2) {
        for p in &mut self.points {
            p.pos = p.pos * s + t;
            p.m_u *= s;
            p.m_v *= s;
            p.m_uv *= s;
        }
    }

    /// Index of point `(i, j)` in [`GradientMesh::points`].
    #[inline]
    pub fn index(&self, i: usize, j: usize) -> usize {
        debug_assert!(i <= self.cols && j <= self.rows);
        j * (self.cols + 1) + i
    }

    /// Point `(i, j)`.
    #[inline]
    pub fn point(&self, i: usize, j: usize) -> &ControlPoint {
        &self.points[self.index(i, j)]
    }

    /// Point `(i, j)`, mutable.
    #[inline]
    pub fn point_mut(&mut self, i: usize, j: usize) -> &mut ControlPoint {
        let k = self.index(i, j);
        &mut self.points[k]
    }

    /// The geometry of patch `(c, r)` as a Ferguson patch over its own `[0, 1]²`.
    pub fn patch_geometry(&self, c: usize, r: usize) -> FergusonPatch<DVec2> {
        self.patch_with(c, r, |q| (q.pos, q.m_u, q.m_v, q.m_uv))
    }

    /// The colour of patch `(c, r)` as a Ferguson patch over its own `[0, 1]²` (Eq. 3).
    pub fn patch_color(&self, c: usize, r: usize) -> FergusonPatch<DVec3> {
        self.patch_with(c, r, |q| (q.color, q.c_u, q.c_v, q.c_uv))
    }

    /// Builds a patch from per-point `(value, d/du, d/dv, twist)`, applying the α
    /// convention of [`ControlPoint`]: a corner at `u = 1` scales its `u` derivative (and
    /// twist) by `α_u`, a corner at `v = 1` scales by `α_v`.
    fn patch_with<T: Vector>(
        &self,
        c: usize,
        r: usize,
        data: impl Fn(&ControlPoint) -> (T, T, T, T),
    ) -> FergusonPatch<T> {
        assert!(
            c < self.cols && r < self.rows,
            "patch ({c}, {r}) outside the mesh"
        );
        let corner = |a: usize, b: usize| {
            let q = self.point(c + a, r + b);
            let (p, du, dv, tw) = data(q);
            let su = if a == 1 { q.alpha_u } else { 1.0 };
            let sv = if b == 1 { q.alpha_v } else { 1.0 };
            Corner {
                p,
                du: du * su,
                dv: dv * sv,
                twist: tw * (su * sv),
            }
        };
        FergusonPatch::new([corner(0, 0), corner(1, 0), corner(0, 1), corner(1, 1)])
    }

    /// The same mesh with `u` and `v` exchanged (the grid transposed, every point
    /// [`ControlPoint::transposed`]). Lets one routine serve both directions.
    pub fn transposed(&self) -> Self {
        let (cols, rows) = (self.rows, self.cols);
        let mut points = Vec::with_capacity(self.points.len());
        for j in 0..=rows {
            for i in 0..=cols {
                points.push(self.point(j, i).transposed());
            }
        }
        Self { cols, rows, points }
    }

    /// The axis-aligned box `(min, max)` of the control polygons of all patches (it
    /// contains the whole mesh: Bézier patches lie in the hull of their control points).
    pub fn bounds(&self) -> (DVec2, DVec2) {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for r in 0..self.rows {
            for c in 0..self.cols {
                for row in self.patch_geometry(c, r).to_bezier().points {
                    for p in row {
                        lo = lo.min(p);
                        hi = hi.max(p);
                    }
                }
            }
        }
        (lo, hi)
    }

    /// Whether every number in the mesh is finite.
    pub fn is_finite(&self) -> bool {
        self.points.iter().all(ControlPoint::is_finite)
    }
}
