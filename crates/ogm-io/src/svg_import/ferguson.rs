//! Bézier → Ferguson: an SVG mesh gradient's grid of cubic Bézier patches with bilinear
//! colour converted into an ogm [`GradientMesh`], and how closely it reproduces them.
//!
//! SVG patches are cubic Bézier patches with bilinear colour; an ogm mesh is
//! a grid of Ferguson patches whose points carry *one* tangent per direction, the other
//! side scaled by `α` (G1), one twist (other quadrants scaled by `α`), and colour
//! derivatives tied to the same `α`. The conversion is:
//!
//! - position and colour: exact (shared corners);
//! - `m_u = M₊` (the tangent of the side on the `+u` side, `3(b₁ − b₀)`),
//!   `α_u = ⟨M₋, M₊⟩/|M₊|²` (exact when the two sides are parallel, i.e. the mesh is smooth
//!   there; a corner loses the perpendicular part of `M₋`); at the last column `m_u = M₋`,
//!   `α_u = 1`; likewise `v`;
//! - the twist: least squares over the (up to) four quadrants,
//!   `m_uv = Σ s_q T_q / Σ s_q²` with scales `s_q ∈ {1, α_u, α_v, α_u α_v}`;
//! - colour derivatives: a bilinear patch has `∂f/∂u` = the colour difference along its
//!   side, so `c_u = (C₊ + α_u C₋)/(1 + α_u²)` (least squares between the two sides'
//!   differences), and the colour twist `c₁₁ − c₁₀ − c₀₁ + c₀₀` by the same least squares.
//!
//! A mesh written by [`crate::write_svg`] comes back with geometry exact to the written
//! precision (and, where the writer left out a sub-patch's `tensor`, within its 0.05 px
//! Coons tolerance of the interior points); its colour differs from the bilinear patches by the disagreement of the
//! neighbouring differences. [`ImportReport`] measures both on a sample grid of every patch.

use glam::{DVec2, DVec3};
use ogm_geom::{BezierPatch, Corner, FergusonPatch};
use ogm_mesh::{ControlPoint, GradientMesh, MeshError};

use super::meshgradient::SvgPatch;

/// Least-squares scalar `t` for `s_q t ≈ T_q`: `Σ s_q T_q / Σ s_q²`.
fn least_squares<T: ogm_geom::Vector>(terms: &[(f64, T)]) -> T {
    let den: f64 = terms.iter().map(|(s, _)| s * s).sum();
    if den == 0.0 {
        return T::default();
    }
    terms.iter().fold(T::default(), |a, &(s, t)| a + t * s) * (1.0 / den)
}

/// The `α` and tangent for a point with tangents `minus` (from the `−` side) and `plus`.
fn tangent(minus: Option<DVec2>, plus: Option<DVec2>) -> (DVec2, f64) {
    match (minus, plus) {
        (Some(m), Some(p)) => {
            let pp = p.length_squared();
            let a = if pp > 0.0 { m.dot(p) / pp } else { 0.0 };
            if a > 1e-9 {
                (p, a)
            } else if pp > 0.0 {
                (p, (m.length() / pp.sqrt()).max(1e-9))
            } else {
                (m, 1.0) // degenerate +side: keep the −side tangent
            }
        }
        (Some(m), None) => (m, 1.0),
        (None, Some(p)) => (p, 1.0),
        (None, None) => (DVec2::ZERO, 1.0),
    }
}

/// Converts a grid of SVG patches into a gradient mesh (module docs) and measures how
/// closely it reproduces them: `(mesh, max geometry error, max colour error)`.
pub(super) fn to_mesh(
    cols: usize,
    rows: usize,
    patches: &[SvgPatch],
) -> Result<(GradientMesh, f64, f64), MeshError> {
    let geo: Vec<FergusonPatch<DVec2>> = patches
        .iter()
        .map(|p| FergusonPatch::from_bezier(&BezierPatch { points: p.points }))
        .collect();
    let at = |c: usize, r: usize| r * cols + c;
    let node_color = |i: usize, j: usize| -> DVec3 {
        let (c, a) = if i < cols { (i, 0) } else { (i - 1, 1) };
        let (r, b) = if j < rows { (j, 0) } else { (j - 1, 1) };
        patches[at(c, r)].colors[b][a]
    };
    let mut points = Vec::with_capacity((cols + 1) * (rows + 1));
    for j in 0..=rows {
        for i in 0..=cols {
            // Adjacent patches: (patch col, patch row, corner index a + 2b).
            let quad = |dc: isize, dr: isize| -> Option<(usize, usize)> {
                let c = i as isize + dc;
                let r = j as isize + dr;
                (c >= 0 && r >= 0 && (c as usize) < cols && (r as usize) < rows)
                    .then_some((c as usize, r as usize))
            };
            let corner = |dc: isize, dr: isize| -> Option<Corner<DVec2>> {
                let (c, r) = quad(dc, dr)?;
                let k = usize::from(dc < 0) + 2 * usize::from(dr < 0);
                Some(geo[at(c, r)].corners[k])
            };
            let any = |a: Option<Corner<DVec2>>, b: Option<Corner<DVec2>>| a.or(b);
            // u tangents: +u side patches (0, 0) or (0, −1); −u side (−1, 0) or (−1, −1).
            let mu_plus = any(corner(0, 0), corner(0, -1)).map(|k| k.du);
            let mu_minus = any(corner(-1, 0), corner(-1, -1)).map(|k| k.du);
            let mv_plus = any(corner(0, 0), corner(-1, 0)).map(|k| k.dv);
            let mv_minus = any(corner(0, -1), corner(-1, -1)).map(|k| k.dv);
            let (m_u, alpha_u) = tangent(mu_minus, mu_plus);
            let (m_v, alpha_v) = tangent(mv_minus, mv_plus);
            let scales = [
                (0, 0, 1.0),
                (-1, 0, alpha_u),
                (0, -1, alpha_v),
                (-1, -1, alpha_u * alpha_v),
            ];
            let tw: Vec<(f64, DVec2)> = scales
                .iter()
                .filter_map(|&(dc, dr, s)| corner(dc, dr).map(|k| (s, k.twist)))
                .collect();
            let color = node_color(i, j);
            let du_plus = (i < cols).then(|| node_color(i + 1, j) - color);
            let du_minus = (i > 0).then(|| color - node_color(i - 1, j));
            let dv_plus = (j < rows).then(|| node_color(i, j + 1) - color);
            let dv_minus = (j > 0).then(|| color - node_color(i, j - 1));
            let deriv = |plus: Option<DVec3>, minus: Option<DVec3>, a: f64| {
                least_squares(
                    &[plus.map(|d| (1.0, d)), minus.map(|d| (a, d))]
                        .into_iter()
                        .flatten()
                        .collect::<Vec<_>>(),
                )
            };
            let ctw: Vec<(f64, DVec3)> = scales
                .iter()
                .filter_map(|&(dc, dr, s)| {
                    let (c, r) = quad(dc, dr)?;
                    let k = &patches[at(c, r)].colors;
                    Some((s, k[1][1] - k[1][0] - k[0][1] + k[0][0]))
                })
                .collect();
            points.push(ControlPoint {
                pos: any(
                    corner(0, 0),
                    any(corner(-1, 0), any(corner(0, -1), corner(-1, -1))),
                )
                .map(|k| k.p)
                .unwrap_or_default(),
                m_u,
                m_v,
                alpha_u,
                alpha_v,
                color,
                c_u: deriv(du_plus, du_minus, alpha_u),
                c_v: deriv(dv_plus, dv_minus, alpha_v),
                m_uv: least_squares(&tw),
                c_uv: least_squares(&ctw),
            });
        }
    }
    let mesh = GradientMesh::try_new(cols, rows, points)?;
    let (mut ge, mut ce) = (0.0f64, 0.0f64);
    for r in 0..rows {
        for c in 0..cols {
            let g = mesh.patch_geometry(c, r);
            let f = mesh.patch_color(c, r);
            let p = &patches[at(c, r)];
            let b = BezierPatch { points: p.points };
            for t in 0..=8 {
                for s in 0..=8 {
                    let (u, v) = (s as f64 / 8.0, t as f64 / 8.0);
                    ge = ge.max((g.eval(u, v) - b.eval(u, v)).length());
                    let k = &p.colors;
                    let bl = (k[0][0] * (1.0 - u) + k[0][1] * u) * (1.0 - v)
                        + (k[1][0] * (1.0 - u) + k[1][1] * u) * v;
                    ce = ce.max((f.eval(u, v) - bl).abs().max_element());
                }
            }
        }
    }
    Ok((mesh, ge, ce))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangents_from_parallel_sides_are_exact() {
        let (m, a) = tangent(Some(DVec2::new(2.0, 1.0)), Some(DVec2::new(4.0, 2.0)));
        assert_eq!(m, DVec2::new(4.0, 2.0));
        assert!((a - 0.5).abs() < 1e-15);
        let (m, a) = tangent(Some(DVec2::new(3.0, 0.0)), None);
        assert_eq!((m, a), (DVec2::new(3.0, 0.0), 1.0));
    }
}
