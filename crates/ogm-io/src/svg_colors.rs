//! Corner colours for the editable SVG: one colour per mesh point such that the bilinear
//! interpolation a renderer applies inside each patch is as close as least squares can make
//! it to ogm's bicubic Hermite colour, measured over the canvas area.
//!
//! With `c_p` the unknown colour of grid point `p`, `φ_k(u, v)` the bilinear weights of a
//! patch's four corners (`(1−u)(1−v), u(1−v), (1−u)v, uv`), `f` the clamped exact colour and
//! `w = |det J(u, v)| / n²` the canvas area a sample stands for (`n × n` samples at the cell
//! centres of each patch), the colours minimise
//!
//! ```text
//! E(c) = Σ_patches Σ_samples w · |Σ_k φ_k(u, v) c_k − f(u, v)|²  +  ε Σ_p A_p |c_p − f_p|²
//! ```
//!
//! (`f_p` the point's own colour, `A_p` the area of its patches, `ε` small, so that points
//! whose patches have no area keep their colour and the system stays positive definite).
//! The normal equations `(Φᵀ W Φ + ε D) c = Φᵀ W f + ε D f_p` couple each point with its
//! 8 neighbours; they are solved by conjugate gradients (one solve, three channels) and the
//! result clamped to `[0, 1]`.

use glam::DVec3;
use ogm_mesh::GradientMesh;

/// Samples per patch side.
const SAMPLES: usize = 8;
/// Weight `ε` of the pull towards each point's own colour.
const EPS: f64 = 1e-3;

/// The least-squares corner colours of `mesh` (module docs), indexed like
/// [`GradientMesh::index`] (`j · (cols + 1) + i`).
pub(crate) fn fit_corner_colors(mesh: &GradientMesh) -> Vec<DVec3> {
    let (cols, rows) = (mesh.cols(), mesh.rows());
    let (nx, ny) = (cols + 1, rows + 1);
    let np = nx * ny;
    // A as a 3x3 stencil per point: a[p][(dj + 1) * 3 + (di + 1)].
    let mut a = vec![[0.0f64; 9]; np];
    let mut y = vec![DVec3::ZERO; np];
    let mut area = vec![0.0f64; np];
    let n = SAMPLES;
    for r in 0..rows {
        for c in 0..cols {
            let g = mesh.patch_geometry(c, r);
            let col = mesh.patch_color(c, r);
            let corners = [(c, r), (c + 1, r), (c, r + 1), (c + 1, r + 1)];
            for jv in 0..n {
                for iu in 0..n {
                    let (u, v) = ((iu as f64 + 0.5) / n as f64, (jv as f64 + 0.5) / n as f64);
                    let w = g.deriv_u(u, v).perp_dot(g.deriv_v(u, v)).abs() / (n * n) as f64;
                    if !(w.is_finite() && w > 0.0) {
                        continue;
                    }
                    let f = col.eval(u, v).clamp(DVec3::ZERO, DVec3::ONE);
                    let phi = [(1.0 - u) * (1.0 - v), u * (1.0 - v), (1.0 - u) * v, u * v];
                    for (k, &(ik, jk)) in corners.iter().enumerate() {
                        let p = jk * nx + ik;
                        y[p] += f * (w * phi[k]);
                        area[p] += w * phi[k];
                        for (l, &(il, jl)) in corners.iter().enumerate() {
                            let s = (jl + 1 - jk) * 3 + (il + 1 - ik);
                            a[p][s] += w * phi[k] * phi[l];
                        }
                    }
                }
            }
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
