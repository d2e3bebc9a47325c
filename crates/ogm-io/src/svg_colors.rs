//! Corner colours for the editable SVG: one colour per mesh point such that the bilinear
//! interpolation a renderer applies inside each patch is as close as least squares can make
//! it to ogm's bicubic Hermite colour where it shows.
//!
//! With `c_p` the unknown colour of grid point `p`, `φ_k(u, v)` the bilinear weights of a
//! patch's four corners (`(1−u)(1−v), u(1−v), (1−u)v, uv`) and `f` the clamped exact colour,
//! the colours minimise
//!
//! ```text
//! E(c) = Σ_samples w · |Σ_k φ_k(u, v) c_k − f(u, v)|²  +  ε Σ_p A_p |c_p − f_p|²
//! ```
//!
//! over two kinds of samples: the *visible* ones, one per pixel centre of the artwork where
//! this mesh is the one shown (`ogm_mesh::locate`: paint order between meshes, the fold rule
//! within one), at the point shown, weighing the canvas area of a pixel; and `n × n` samples
//! at the cell centres of every patch, weighing [`HIDDEN_WEIGHT`] times the canvas area
//! `|det J(u, v)| / n²` they stand for, so that what the artwork hides (under a later mesh, a
//! fold's lower layer) keeps the colours of its own patches without pulling on what shows.
//! Without the visible samples (`visible = None`) the patch samples weigh fully: the colours
//! fitted over each patch's whole area. `f_p` is the point's own colour, `A_p` the area of
//! its patches, `ε` small, so that points whose patches have no area keep their colour and
//! the system stays positive definite. The normal equations
//! `(Φᵀ W Φ + ε D) c = Φᵀ W f + ε D f_p` couple each point with its 8 neighbours; they are
//! solved by conjugate gradients (one solve, three channels) and the result clamped to
//! `[0, 1]`.

use glam::DVec3;
use ogm_mesh::{Artwork, GradientMesh};

/// Samples per patch side.
const SAMPLES: usize = 8;
/// Weight `ε` of the pull towards each point's own colour.
const EPS: f64 = 1e-3;
/// Weight of the patch samples beside the visible ones (module docs).
const HIDDEN_WEIGHT: f64 = 1e-2;
/// A visible sample (module docs): the patch index and the `(u, v)` shown at a pixel centre.
pub(crate) type Shown = (usize, f64, f64);

/// The visible samples of every mesh of `art` (module docs): per mesh, the [`Shown`] point
/// of each pixel centre where it shows, and the canvas area of one pixel. `None` if the
/// artwork cannot be located (an empty or too large canvas).
pub(crate) fn visible_samples(art: &Artwork) -> Option<(Vec<Vec<Shown>>, f64)> {
    // Located at about 250,000 pixels, at most 4 a canvas unit (`visibility::located`).
    let (s, _, seen) = crate::visibility::located(art)?;
    let mut out = vec![Vec::new(); art.meshes.len()];
    for p in seen.into_iter().flatten() {
        out[p.mesh as usize].push((p.patch as usize, f64::from(p.u), f64::from(p.v)));
    }
    Some((out, 1.0 / (s * s)))
}

/// The least-squares corner colours of `mesh` (module docs), indexed like
/// [`GradientMesh::index`] (`j · (cols + 1) + i`), with its `visible` samples
/// (`(patch, u, v)` and the canvas area each stands for) if given.
pub(crate) fn fit_corner_colors(
    mesh: &GradientMesh,
    visible: Option<(&[Shown], f64)>,
) -> Vec<DVec3> {
    let (cols, rows) = (mesh.cols(), mesh.rows());
    let (nx, ny) = (cols + 1, rows + 1);
    let np = nx * ny;
    // A as a 3x3 stencil per point: a[p][(dj + 1) * 3 + (di + 1)].
    let mut a = vec![[0.0f64; 9]; np];
    let mut y = vec![DVec3::ZERO; np];
    let mut area = vec![0.0f64; np];
    let colors: Vec<_> = (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (c, r)))
        .map(|(c, r)| mesh.patch_color(c, r))
        .collect();
    // One sample of patch `(c, r)` at `(u, v)`, weighing `w`.
    let mut add = |c: usize, r: usize, u: f64, v: f64, w: f64| {
        let f = colors[r * cols + c]
            .eval(u, v)
            .clamp(DVec3::ZERO, DVec3::ONE);
        let phi = [(1.0 - u) * (1.0 - v), u * (1.0 - v), (1.0 - u) * v, u * v];
        let corners = [(c, r), (c + 1, r), (c, r + 1), (c + 1, r + 1)];
        for (k, &(ik, jk)) in corners.iter().enumerate() {
            let p = jk * nx + ik;
            y[p] += f * (w * phi[k]);
            area[p] += w * phi[k];
            for (l, &(il, jl)) in corners.iter().enumerate() {
                let s = (jl + 1 - jk) * 3 + (il + 1 - ik);
                a[p][s] += w * phi[k] * phi[l];
            }
        }
    };
    let n = SAMPLES;
    let patch_weight = if visible.is_some() {
        HIDDEN_WEIGHT
    } else {
        1.0
    };
    for r in 0..rows {
        for c in 0..cols {
            let g = mesh.patch_geometry(c, r);
            for jv in 0..n {
                for iu in 0..n {
                    let (u, v) = ((iu as f64 + 0.5) / n as f64, (jv as f64 + 0.5) / n as f64);
                    let w = g.deriv_u(u, v).perp_dot(g.deriv_v(u, v)).abs() / (n * n) as f64;
                    if w.is_finite() && w > 0.0 {
                        add(c, r, u, v, w * patch_weight);
                    }
                }
            }
        }
    }
    if let Some((samples, pixel_area)) = visible {
        for &(patch, u, v) in samples {
            let (u, v) = (u.clamp(0.0, 1.0), v.clamp(0.0, 1.0));
            add(patch % cols, patch / cols, u, v, pixel_area);
        }
    }
    let own: Vec<DVec3> = (0..np)
        .map(|p| mesh.points()[p].color.clamp(DVec3::ZERO, DVec3::ONE))
        .collect();
    // Regulariser: ε times the point's area (at least a unit, for points of empty patches).
    for p in 0..np {
        let d = EPS * area[p].max(1.0);
        a[p][4] += d;
        y[p] += own[p] * d;
    }
    let mul = |x: &[DVec3]| -> Vec<DVec3> {
        (0..np)
            .map(|p| {
                let (i, j) = ((p % nx) as isize, (p / nx) as isize);
                let mut s = DVec3::ZERO;
                for dj in -1..=1isize {
                    for di in -1..=1isize {
                        let (ii, jj) = (i + di, j + dj);
                        if ii < 0 || jj < 0 || ii >= nx as isize || jj >= ny as isize {
                            continue;
                        }
                        let coef = a[p][((dj + 1) * 3 + (di + 1)) as usize];
                        s += x[jj as usize * nx + ii as usize] * coef;
                    }
                }
                s
            })
            .collect()
    };
    // Conjugate gradients, per channel (the channels share the matrix), from the own colours.
    let mut x = own.clone();
    let ax = mul(&x);
    let mut res: Vec<DVec3> = (0..np).map(|p| y[p] - ax[p]).collect();
    let mut dir = res.clone();
    let dot = |u: &[DVec3], v: &[DVec3]| -> DVec3 {
        u.iter().zip(v).fold(DVec3::ZERO, |s, (a, b)| s + *a * *b)
    };
    let mut rr = dot(&res, &res);
    let tol = dot(&y, &y) * 1e-24;
    for _ in 0..(4 * np).max(50) {
        if rr.cmple(tol).all() {
            break;
        }
        let ad = mul(&dir);
        let dad = dot(&dir, &ad);
        let alpha = DVec3::select(dad.cmpgt(DVec3::ZERO), rr / dad, DVec3::ZERO);
        for p in 0..np {
            x[p] += dir[p] * alpha;
            res[p] -= ad[p] * alpha;
        }
        let rr2 = dot(&res, &res);
        let beta = DVec3::select(rr.cmpgt(DVec3::ZERO), rr2 / rr, DVec3::ZERO);
        for p in 0..np {
            dir[p] = res[p] + dir[p] * beta;
        }
        rr = rr2;
    }
    x.into_iter()
        .map(|c| {
            if c.is_finite() {
                c.clamp(DVec3::ZERO, DVec3::ONE)
            } else {
                DVec3::ZERO
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use glam::{DVec2, DVec3};
    use ogm_mesh::{samples, Artwork, ControlPoint, GradientMesh};

    use super::{fit_corner_colors, visible_samples, Shown};

    /// The squared error of the bilinear interpolation of `colors` (indexed like the mesh's
    /// points) against the mesh's own colour at `samples`.
    fn bilinear_error(mesh: &GradientMesh, colors: &[DVec3], samples: &[Shown]) -> f64 {
        samples
            .iter()
            .map(|&(patch, u, v)| {
                let (c, r) = (patch % mesh.cols(), patch / mesh.cols());
                let at = |i, j| colors[mesh.index(i, j)];
                let bilinear = at(c, r) * ((1.0 - u) * (1.0 - v))
                    + at(c + 1, r) * (u * (1.0 - v))
                    + at(c, r + 1) * ((1.0 - u) * v)
                    + at(c + 1, r + 1) * (u * v);
                let own = mesh
                    .patch_color(c, r)
                    .eval(u, v)
                    .clamp(DVec3::ZERO, DVec3::ONE);
                (bilinear - own).length_squared()
            })
            .sum()
    }

    #[test]
    fn colours_fitted_to_what_shows_draw_it_closer_than_colours_fitted_to_every_patch() {
        // A curved rainbow mesh of 2×2 patches (its colour far from bilinear), all but
        // its left third under a flat grey mesh painted later.
        let under = samples::curved(2, 2, 100.0);
        let p = |x: f64, y: f64| ControlPoint {
            pos: DVec2::new(x, y),
            m_u: DVec2::new(75.0, 0.0),
            m_v: DVec2::new(0.0, 110.0),
            color: DVec3::splat(0.5),
            ..ControlPoint::default()
        };
        let over = GradientMesh::try_new(
            1,
            1,
            vec![
                p(30.0, -5.0),
                p(105.0, -5.0),
                p(30.0, 105.0),
                p(105.0, 105.0),
            ],
        )
        .unwrap();
        let art = Artwork {
            width: 100,
            height: 100,
            meshes: vec![under.clone(), over],
        };
        let (visible, area) = visible_samples(&art).unwrap();
        let shown = &visible[0];
        // Only the left third of the lower mesh shows.
        assert!(shown.len() > 1000 && visible[1].len() > 5000);
        let whole = fit_corner_colors(&under, None);
        let fitted = fit_corner_colors(&under, Some((shown, area)));
        let (e_whole, e_fitted) = (
            bilinear_error(&under, &whole, shown),
            bilinear_error(&under, &fitted, shown),
        );
        // Measured: 58.3 against 93.1.
        assert!(
            e_fitted < 0.7 * e_whole,
            "visible fit {e_fitted} against whole-patch fit {e_whole}"
        );
        // Alone, nothing hides it: the visible fit is (nearly) the whole-patch one.
        let alone = Artwork::single(100, 100, under.clone());
        let (visible, area) = visible_samples(&alone).unwrap();
        let fitted = fit_corner_colors(&under, Some((&visible[0], area)));
        let most = whole
            .iter()
            .zip(&fitted)
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0, f64::max);
        assert!(most < 0.005, "{most}");
    }
}
