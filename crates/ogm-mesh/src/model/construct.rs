//! Building a gradient mesh from a surface (a Coons patch, paper Sec. 4.3) and colours
//! sampled at its points (Sec. 3.1).

use glam::{DVec2, DVec3};
use ogm_geom::Surface;

use super::monotone::monotone_slopes;
use crate::{ControlPoint, GradientMesh, MeshError};

impl GradientMesh {
    /// An evenly divided `cols × rows` mesh over `surface` (mesh lines at `u = i/cols`,
    /// `v = j/rows`), coloured by `color(position)`. See [`GradientMesh::from_surface`].
    pub fn even(
        surface: &impl Surface,
        cols: usize,
        rows: usize,
        color: impl Fn(DVec2) -> DVec3,
    ) -> Result<Self, MeshError> {
        if cols == 0 || rows == 0 {
            return Err(MeshError::EmptyGrid { cols, rows });
        }
        let us: Vec<f64> = (0..=cols).map(|i| i as f64 / cols as f64).collect();
        let vs: Vec<f64> = (0..=rows).map(|j| j as f64 / rows as f64).collect();
        let mut mesh = Self::from_surface(surface, &us, &vs, color)?;
        // Even division: the interval ratios are 1 by construction, not 1 ± rounding.
        for q in mesh.points_mut() {
            q.alpha_u = 1.0;
            q.alpha_v = 1.0;
        }
        Ok(mesh)
    }

    /// A mesh whose mesh lines are the iso-lines `u = us[i]`, `v = vs[j]` of `surface`
    /// (both strictly increasing from 0 to 1).
    ///
    /// Geometry interpolates the surface at the grid nodes with the surface's tangents
    /// scaled to each patch's parameter interval: for point `i` on a `u` line,
    /// `m_u = S_u·(u_{i+1} − u_i)` and `α_u = (u_i − u_{i−1})/(u_{i+1} − u_i)` (the boundary
    /// formula of Sec. 4.1 applied to the surface), `α_u = 1` at the mesh's first and last
    /// columns; twists are zero. Colours are `color(position)`; colour derivatives come from
    /// monotone cubic interpolation along each mesh line, per channel ([`monotone_slopes`],
    /// Sec. 3.1), scaled to the patch intervals with the same `α`.
    pub fn from_surface(
        surface: &impl Surface,
        us: &[f64],
        vs: &[f64],
        color: impl Fn(DVec2) -> DVec3,
    ) -> Result<Self, MeshError> {
        check_knots("u", us)?;
        check_knots("v", vs)?;
        let (cols, rows) = (us.len() - 1, vs.len() - 1);
        // Interval lengths on the +side and scale to the −side, per knot.
        let side = |k: &[f64], i: usize| -> (f64, f64) {
            let n = k.len() - 1;
            if i == n {
                (k[n] - k[n - 1], 1.0)
            } else if i == 0 {
                (k[1] - k[0], 1.0)
            } else {
                (k[i + 1] - k[i], (k[i] - k[i - 1]) / (k[i + 1] - k[i]))
            }
        };
        let mut points = Vec::with_capacity((cols + 1) * (rows + 1));
        for (j, &v) in vs.iter().enumerate() {
            let (hv, av) = side(vs, j);
            for (i, &u) in us.iter().enumerate() {
                let (hu, au) = side(us, i);
                let pos = surface.point(u, v);
                points.push(ControlPoint {
                    pos,
                    m_u: surface.du(u, v) * hu,
                    m_v: surface.dv(u, v) * hv,
                    alpha_u: au,
                    alpha_v: av,
                    color: color(pos),
                    ..ControlPoint::default()
                });
            }
        }
        let mut mesh = GradientMesh::try_new(cols, rows, points)?;
        mesh.estimate_color_derivatives(us, vs);
        Ok(mesh)
    }

    /// Sets `c_u`, `c_v` of every point from monotone cubic interpolation of the point
    /// colours along each mesh line (per channel, Sec. 3.1), with mesh lines placed at the
    /// parameters `us`, `vs`; the derivative is scaled to the `+` side interval (the last
    /// point of a line: its `−` side interval), matching the α convention. Colour twists
    /// are zeroed.
    ///
    /// # Panics
    /// If `us`/`vs` do not have one knot per grid line.
    pub fn estimate_color_derivatives(&mut self, us: &[f64], vs: &[f64]) {
        assert_eq!(us.len(), self.cols() + 1);
        assert_eq!(vs.len(), self.rows() + 1);
        let (cols, rows) = (self.cols(), self.rows());
        let plus = |k: &[f64], i: usize| {
            if i + 1 < k.len() {
                k[i + 1] - k[i]
            } else {
                k[i] - k[i - 1]
            }
        };
        for j in 0..=rows {
            let line: Vec<DVec3> = (0..=cols).map(|i| self.point(i, j).color).collect();
            let d = slopes3(us, &line);
            for i in 0..=cols {
                self.point_mut(i, j).c_u = d[i] * plus(us, i);
            }
        }
        for i in 0..=cols {
            let line: Vec<DVec3> = (0..=rows).map(|j| self.point(i, j).color).collect();
            let d = slopes3(vs, &line);
            for j in 0..=rows {
                let p = self.point_mut(i, j);
                p.c_v = d[j] * plus(vs, j);
                p.c_uv = DVec3::ZERO;
            }
        }
    }
}

/// Per-channel monotone slopes of an RGB sequence.
fn slopes3(t: &[f64], c: &[DVec3]) -> Vec<DVec3> {
    let ch = |k: usize| monotone_slopes(t, &c.iter().map(|v| v[k]).collect::<Vec<_>>());
    let (r, g, b) = (ch(0), ch(1), ch(2));
    (0..c.len()).map(|i| DVec3::new(r[i], g[i], b[i])).collect()
}

/// Knots must run strictly increasing from exactly 0 to exactly 1.
fn check_knots(name: &str, k: &[f64]) -> Result<(), MeshError> {
    if k.len() < 2 || k[0] != 0.0 || k[k.len() - 1] != 1.0 {
        return Err(MeshError::Parameter(format!(
            "{name} mesh lines must start at 0 and end at 1 (got {k:?})"
        )));
    }
    if k.windows(2)
        .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(MeshError::Parameter(format!(
            "{name} mesh lines must be strictly increasing (got {k:?})"
        )));
    }
    Ok(())
}
