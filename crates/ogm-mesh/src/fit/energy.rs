//! The fit's energy at one pyramid level, as an `ogm_solve::NormalProblem`:
//! data term `E` (paper Eq. 4) plus smoothness `λ·E_s` (Eq. 5, erratum 2).
//!
//! **Data term.** For every patch, a fixed `n × n` grid of parameter samples (cell centres,
//! `n` from the patch's size in pixels at this level); residual `r = I(m(u,v)) − f(u,v)` per
//! channel, `F_data = ½·(1/N)·Σ|r|²` over all `N` samples.
//!
//! **Structure.** With `w` the 12 Hermite weights of a sample (value, `∂/∂u`, `∂/∂v` data of
//! the 4 corners, Eq. 2) and `q` the corners' data (positions and tangents `P, DU, DV`,
//! colours `C, CU, CV`), `m = Σ w·(P|DU|DV)` and `f = Σ w·(C|CU|CV)`, so
//! `∂r_c/∂q_geo = w·∇I_c(m)` and `∂r_c/∂q_col = −w`. The Gauss–Newton matrix in `q` is then
//! `Σ (wwᵀ) ⊗ [T, −Gᵀ; −G, I₃]` with the structure tensor `T = Σ_c ∇I_c∇I_cᵀ` and
//! `G = [∇I_r ∇I_g ∇I_b]ᵀ`: only the sums of `w_i w_j` times `T` (3), `G` (6) and 1 are
//! needed, accumulated separably over the tensor grid of samples (each weight is a product
//! of a `u` and a `v` Hermite basis function: 100 products per sample instead of 780), and
//! the chain rule to the unknowns (`q` as [`Lin`](super::lin::Lin) forms of the unknowns, `docs/fit.md`) is
//! applied once per patch.
//!
//! **Smoothness.** At a 4×4 grid of `(s, t)` per patch, the second differences
//! `m(s−Δs,t) − 2m(s,t) + m(s+Δs,t)` and `m(s,t−Δt) − 2m(s,t) + m(s,t+Δt)` (the paper
//! prints `t−Δt` twice; NOTES.md erratum 2), `Δ = 5×` the data sample spacing (at most half
//! a patch, so that a stencil reaches at most one neighbouring patch), continued into
//! the neighbouring patch across borders (`m_p(−Δs, t) = m_{p−1}(1 − Δs, t)`), skipped where
//! they would leave the mesh. `F_smooth = ½·λ·(1/N_s)·Σ|r_s/D|²` with `D` the image diagonal
//! in pixels, so `λ` means the same at every level and image size. The model `JᵀJ` of the
//! stencils that couple points two apart is majorised onto the diagonal (`Assembly`).
//!
//! **Vector lines** (Eq. 6, with [`VectorLines`]). Per data sample inside a line's band,
//! `r = √(β/D²)·√w(m)·⟨∂m/∂u, ⊥V(m)⟩` (`∂m/∂v` for `v` lines), in the data term's `1/N`
//! mean: like the smoothness term, the tangents are measured in units of the image
//! diagonal.
//!
//! **Folds.** A point where `det[∂m/∂u ∂m/∂v] ≤ 0` anywhere on a fixed 13×13 grid of a patch,
//! except where the level's starting mesh was already degenerate there
//! (the same at every level, so what a coarse level accepts the next accepts too), or whose border
//! parameters are out of order, is inadmissible (`None`). `limit_step` shortens the step of
//! the points of every patch a trial step would fold, so that the solver rarely has to reject
//! a whole step.

use glam::DVec2;
use ogm_geom::{hermite, CoonsPatch, PatchWeights};
use ogm_solve::{BlockPattern, BlockSymMatrix, NormalProblem};
use rayon::prelude::*;

use super::field::Field;
use super::layout::{CornerData, Layout};
#[cfg(test)]
use super::lin::Lin;
use super::lines::VectorLines;
use crate::GradientMesh;

/// Intervals of the fixed grid (per patch side, corners included) on which the fold guard
/// checks `det[∂m/∂u ∂m/∂v] > 0`.
const FOLD_GRID: usize = 12;

/// One smoothness residual: `Σ coef·m(patch, u, v)` over three parameter points.
#[derive(Clone, Copy, Debug)]
struct Stencil {
    taps: [(usize, f64, f64, f64); 3],
}

/// The energy of one level.
pub(crate) struct Energy<'a> {
    pub(crate) layout: &'a Layout,
    pub(crate) boundary: &'a CoonsPatch,
    /// The image the data term compares with.
    pub(crate) image: &'a dyn Field,
    /// Where point colours `c = I(x, y)` are sampled (the image, or its foreground estimate).
    pub(crate) colors: &'a dyn Field,
    /// Samples per patch side, per patch.
    samples: Vec<usize>,
    /// Fold-guard points (per patch, row-major over the `(FOLD_GRID + 1)²` grid) where the
    /// starting mesh is already degenerate or folded — e.g. at a corner splitting a smooth
    /// boundary, where the two sides' tangents are parallel: the guard rejects only steps
    /// that *flip* the Jacobian sign, so these are exempt.
    exempt: Vec<Vec<bool>>,
    /// The `∂/∂u` and `∂/∂v` Hermite weights ([`flat_weights`]) at each fold-grid point.
    fold_weights: Vec<[[f64; 12]; 2]>,
    /// The stencils themselves, kept for the tests' residual vector.
    #[cfg_attr(not(test), allow(dead_code))]
    stencils: Vec<Stencil>,
    /// The smoothness energy as a constant quadratic form in the corner geometry of
    /// patch pairs: `(a, b, S_ab)` with `a ≤ b`, `S_ab = Σ_stencils W_a W_bᵀ` (12×12, the
    /// same for x and y).
    smooth_pairs: Vec<(usize, usize, [[f64; 12]; 12])>,
    data_weight: f64,
    smooth_weight: f64,
    /// The vector lines of the `E''` term and its weight `β/D²` (times the data weight
    /// `1/N` where it is used).
    lines: &'a VectorLines,
    line_weight: f64,
    pattern: BlockPattern,
}

/// A patch's corner points and the local unknowns (sorted; all if `None`) that the rows
/// (or columns) of a matrix given to `Energy::add_block` stand for.
type Rows<'r> = (&'r [usize; 4], Option<&'r [usize]>);

/// One patch's data-term system over its local unknowns ([`Energy::local_terms`]).
struct LocalSystem {
    vars: Vec<usize>,
    /// The local unknowns the corner geometry depends on (sorted), and the terms of each
    /// geometry scalar (`2i + d`: weight index `i`, coordinate `d`) over them, by position
    /// in `geo_rows`: what the smoothness term needs.
    geo_rows: Vec<usize>,
    geo_terms: Vec<Vec<(usize, f64)>>,
    /// `JᵀJ`, `vars.len()²`, row-major.
    h: Vec<f64>,
    /// `Jᵀr`.
    g: Vec<f64>,
    cost: f64,
}

/// Per-patch accumulation of the data term in `q` space.
struct PatchSums {
    /// Per weight pair `(i, j)`, `j ≥ i`: `Σ w_i w_j·[1, T₀₀, T₀₁, T₁₁, G]` with `T` the
    /// structure tensor and `G = [∂I_c/∂x, ∂I_c/∂y]_c` (packed so that one loop updates all).
    acc: [[[f64; 10]; 12]; 12],
    g_geo: [[f64; 2]; 12],
    g_col: [[f64; 3]; 12],
    /// The `E''` term in corner geometry (12 weights × 2 coordinates), weighted.
    line_h: Vec<f64>,
    line_g: [f64; 24],
    /// `Σ|r|²` of the data term, and the weighted `Σ r²` of the `E''` term.
    cost: f64,
    line_cost: f64,
}

impl<'a> Energy<'a> {
    /// Sets up the energy for `mesh` (its current shape fixes the sampling density):
    /// about one sample per `spacing` pixels at this level (`level_scale = 2^−k`), between
    /// 3 and `max_samples` per patch side.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        layout: &'a Layout,
        boundary: &'a CoonsPatch,
        image: &'a dyn Field,
        colors: &'a dyn Field,
        mesh: &GradientMesh,
        level_scale: f64,
        lambda: f64,
        diagonal: f64,
        lines: &'a VectorLines,
        beta: f64,
    ) -> Self {
        let (cols, rows) = (layout.cols, layout.rows);
        let spacing = 1.5;
        let max_samples = 24;
        let mut samples = Vec::with_capacity(cols * rows);
        for r in 0..rows {
            for c in 0..cols {
                let n = (patch_extent(mesh, c, r) * level_scale / spacing).ceil();
                samples.push(if n.is_finite() {
                    (n as usize).clamp(3, max_samples)
                } else {
                    3
                });
            }
        }
        let n_data: usize = samples.iter().map(|n| n * n).sum();
        // Smoothness stencils.
        let mut stencils = Vec::new();
        let grid = 4;
        for r in 0..rows {
            for c in 0..cols {
                let n = samples[r * cols + c] as f64;
                let delta = (5.0 / n).min(0.5);
                for a in 0..grid {
                    for b in 0..grid {
                        let (s, t) = (
                            (a as f64 + 0.5) / grid as f64,
                            (b as f64 + 0.5) / grid as f64,
                        );
                        let here = (r * cols + c, s, t);
                        // Along u: neighbours in this patch or the one left/right.
                        let left = shift(c, s - delta, cols).map(|(cc, ss)| (r * cols + cc, ss, t));
                        let right =
                            shift(c, s + delta, cols).map(|(cc, ss)| (r * cols + cc, ss, t));
                        if let (Some(l), Some(rt)) = (left, right) {
                            stencils.push(Stencil {
                                taps: [
                                    (l.0, l.1, l.2, 1.0),
                                    (here.0, s, t, -2.0),
                                    (rt.0, rt.1, rt.2, 1.0),
                                ],
                            });
                        }
                        let up = shift(r, t - delta, rows).map(|(rr, tt)| (rr * cols + c, s, tt));
                        let down = shift(r, t + delta, rows).map(|(rr, tt)| (rr * cols + c, s, tt));
                        if let (Some(u), Some(d)) = (up, down) {
                            stencils.push(Stencil {
                                taps: [
                                    (u.0, u.1, u.2, 1.0),
                                    (here.0, s, t, -2.0),
                                    (d.0, d.1, d.2, 1.0),
                                ],
                            });
                        }
                    }
                }
            }
        }
        let smooth_weight = if stencils.is_empty() {
            0.0
        } else {
            lambda / (stencils.len() as f64 * diagonal * diagonal)
        };
        // Block pattern: the four corners of each patch (3×3 point neighbourhoods). The
        // smoothness stencils that cross a patch border also couple points two apart; their
        // curvature is majorised onto this pattern (`Assembly`), which makes the
        // factorisation of a 20×20 mesh about 3.5× cheaper.
        let mut pairs = Vec::new();
        for p in 0..cols * rows {
            let k = layout.patch_points(p);
            for &a in &k {
                for &b in &k {
                    pairs.push((a, b));
                }
            }
        }
        let pattern = BlockPattern::new(&layout.block_sizes(), pairs).expect("valid blocks");
        let mut forms: std::collections::BTreeMap<(usize, usize), [[f64; 12]; 12]> =
            Default::default();
        for st in &stencils {
            // W per patch: the stencil's residual is Σ_patch W_patch · q_geo(patch).
            let mut ws: Vec<(usize, [f64; 12])> = Vec::new();
            for &(patch, u, v, coef) in &st.taps {
                let tap = flat_weights(&PatchWeights::value(u, v));
                let w = match ws.iter_mut().find(|e| e.0 == patch) {
                    Some(e) => &mut e.1,
                    None => {
                        ws.push((patch, [0.0; 12]));
                        &mut ws.last_mut().unwrap().1
                    }
                };
                for (wi, ti) in w.iter_mut().zip(tap) {
                    *wi += coef * ti;
                }
            }
            for (pa, wa) in &ws {
                for (pb, wb) in &ws {
                    if pa > pb {
                        continue;
                    }
                    let m = forms.entry((*pa, *pb)).or_insert([[0.0; 12]; 12]);
                    for i in 0..12 {
                        for j in 0..12 {
                            m[i][j] += wa[i] * wb[j];
                        }
                    }
                }
            }
        }
        let smooth_pairs = forms.into_iter().map(|((a, b), m)| (a, b, m)).collect();
        let exempt = (0..cols * rows)
            .map(|p| {
                let g = mesh.patch_geometry(p % cols, p / cols);
                let mut dets = Vec::with_capacity((FOLD_GRID + 1) * (FOLD_GRID + 1));
                for a in 0..=FOLD_GRID {
                    for b in 0..=FOLD_GRID {
                        let (u, v) = (a as f64 / FOLD_GRID as f64, b as f64 / FOLD_GRID as f64);
                        dets.push(g.deriv_u(u, v).perp_dot(g.deriv_v(u, v)));
                    }
                }
                let largest = dets.iter().copied().fold(0.0f64, f64::max);
                // Only points whose Jacobian is healthy (at least 10% of the patch's largest)
                // must keep its sign; near-degenerate ones — at a corner splitting a smooth
                // boundary, where the two sides' tangents are parallel, or where a Coons
                // patch of a concave outline folds — are free.
                dets.iter()
                    .map(|&d| d.is_nan() || d <= 0.1 * largest)
                    .collect()
            })
            .collect();
        let fold_weights = (0..=FOLD_GRID)
            .flat_map(|a| (0..=FOLD_GRID).map(move |b| (a, b)))
            .map(|(a, b)| {
                let (u, v) = (a as f64 / FOLD_GRID as f64, b as f64 / FOLD_GRID as f64);
                [
                    flat_weights(&PatchWeights::deriv_u(u, v)),
                    flat_weights(&PatchWeights::deriv_v(u, v)),
                ]
            })
            .collect();
        Self {
            layout,
            exempt,
            fold_weights,
            boundary,
            image,
            colors,
            samples,
            stencils,
            smooth_pairs,
            data_weight: 1.0 / n_data as f64,
            smooth_weight,
            lines,
            line_weight: beta / (diagonal * diagonal),
            pattern,
        }
    }

    /// The corner data of patch `p` (order `(0,0) (1,0) (0,1) (1,1)`) and its 4 point ids.
    fn patch_corners(&self, x: &[f64], p: usize) -> ([CornerData; 4], [usize; 4]) {
        let cols = self.layout.cols;
        let (c, r) = (p % cols, p / cols);
        let q = |a: usize, b: usize| {
            self.layout
                .corner(x, self.boundary, self.colors, c + a, r + b, a, b)
        };
        let ids = self.layout.patch_points(p);
        ([q(0, 0), q(1, 0), q(0, 1), q(1, 1)], ids)
    }

    /// Whether patch `p` with corner geometry `geo` (the 12 `P`, `DU`, `DV` of its corners)
    /// folds: `det[∂m/∂u ∂m/∂v] ≤ 0` at a point of the fold grid that is not exempt. The
    /// grid is the same at every level, so a mesh admissible at a coarse level stays
    /// admissible at the next.
    fn folds(&self, geo: &[DVec2; 12], p: usize) -> bool {
        for a in 0..=FOLD_GRID {
            for b in 0..=FOLD_GRID {
                if self.exempt[p][a * (FOLD_GRID + 1) + b] {
                    continue;
                }
                let [wu, wv] = &self.fold_weights[a * (FOLD_GRID + 1) + b];
                let (mut mu, mut mv) = (DVec2::ZERO, DVec2::ZERO);
                for i in 0..12 {
                    mu += geo[i] * wu[i];
                    mv += geo[i] * wv[i];
                }
                // Not `det > 0` (NaN counts as folded).
                if mu.perp_dot(mv).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return true;
                }
            }
        }
        false
    }

    /// The corner geometry of patch `p` at `x`, grouped per weight index `3k + g`.
    fn patch_geometry(&self, x: &[f64], p: usize) -> [DVec2; 12] {
        let (q, _) = self.patch_corners(x, p);
        let mut geo = [DVec2::ZERO; 12];
        for k in 0..4 {
            for g in 0..3 {
                geo[3 * k + g] = DVec2::new(q[k][2 * g].value, q[k][2 * g + 1].value);
            }
        }
        geo
    }

    /// Data-term sums of patch `p`, or `None` if the patch folds at a sample.
    fn patch_sums(&self, q: &[CornerData; 4], p: usize, with_jacobian: bool) -> Option<PatchSums> {
        let n = self.samples[p];
        let mut s = PatchSums {
            acc: [[[0.0; 10]; 12]; 12],
            g_geo: [[0.0; 2]; 12],
            g_col: [[0.0; 3]; 12],
            line_h: if with_jacobian && !self.lines.is_empty() {
                vec![0.0; 24 * 24]
            } else {
                Vec::new()
            },
            line_g: [0.0; 24],
            cost: 0.0,
            line_cost: 0.0,
        };
        // Corner data values, grouped per weight index 3k + g.
        let mut geo = [DVec2::ZERO; 12];
        let mut col = [[0.0f64; 3]; 12];
        for k in 0..4 {
            for g in 0..3 {
                geo[3 * k + g] = DVec2::new(q[k][2 * g].value, q[k][2 * g + 1].value);
                for ch in 0..3 {
                    col[3 * k + g][ch] = q[k][6 + 3 * g + ch].value;
                }
            }
        }
        if self.folds(&geo, p) {
            return None;
        }
        // The products w_i·w_j are accumulated separably: the samples form a tensor grid and
        // every weight is a product U_α(u)·V_β(v) of Hermite basis functions (Eq. 2), so per
        // row of samples `y[q] = Σ_b V_q(v_b)·vals_b` over the 10 products `q` of two
        // v-basis functions, then `z[p][q] += U_p(u_a)·y[q]`; `acc[i][j]` is
        // `z[(α_i, α_j)][(β_i, β_j)]`. 100 instead of 780 products per sample.
        let mut z = [[[0.0f64; 10]; 10]; 10];
        let param = |k: usize| (k as f64 + 0.5) / n as f64;
        // The basis at the sample parameters (the same in u and v) and its pair products.
        let basis: Vec<[f64; 4]> = (0..n).map(|k| hermite::basis(param(k))).collect();
        let pairs: Vec<[f64; 10]> = basis.iter().map(|&b| basis_pairs(b)).collect();
        for a in 0..n {
            let u = param(a);
            let mut y = [[0.0f64; 10]; 10];
            for b in 0..n {
                let v = param(b);
                let w = flat_weights(&PatchWeights::tensor(basis[a], basis[b]));
                let mut m = DVec2::ZERO;
                let mut f = [0.0f64; 3];
                for i in 0..12 {
                    m += geo[i] * w[i];
                    for ch in 0..3 {
                        f[ch] += col[i][ch] * w[i];
                    }
                }
                if !self.lines.is_empty() {
                    self.line_terms(&mut s, &geo, &w, u, v, m, with_jacobian);
                }
                let (val, gx, gy) = self.image.sample(m);
                let r = [val.x - f[0], val.y - f[1], val.z - f[2]];
                s.cost += r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                if !with_jacobian {
                    continue;
                }
                let gxa = gx.to_array();
                let gya = gy.to_array();
                let t = [
                    gxa.iter().map(|g| g * g).sum::<f64>(),
                    gxa.iter().zip(&gya).map(|(a, b)| a * b).sum::<f64>(),
                    gya.iter().map(|g| g * g).sum::<f64>(),
                ];
                let gr = [
                    gxa[0] * r[0] + gxa[1] * r[1] + gxa[2] * r[2],
                    gya[0] * r[0] + gya[1] * r[1] + gya[2] * r[2],
                ];
                let vals = [
                    1.0, t[0], t[1], t[2], gxa[0], gya[0], gxa[1], gya[1], gxa[2], gya[2],
                ];
                for i in 0..12 {
                    s.g_geo[i][0] += w[i] * gr[0];
                    s.g_geo[i][1] += w[i] * gr[1];
                    for ch in 0..3 {
                        s.g_col[i][ch] += w[i] * r[ch];
                    }
                }
                for (yq, &c) in y.iter_mut().zip(&pairs[b]) {
                    for (ye, v) in yq.iter_mut().zip(&vals) {
                        *ye += c * v;
                    }
                }
            }
            if with_jacobian {
                for (zp, &c) in z.iter_mut().zip(&pairs[a]) {
                    for (zq, yq) in zp.iter_mut().zip(&y) {
                        for (ze, ye) in zq.iter_mut().zip(yq) {
                            *ze += c * ye;
                        }
                    }
                }
            }
        }
        if with_jacobian {
            for i in 0..12 {
                for j in i..12 {
                    let (ui, vi) = TENSOR_INDEX[i];
                    let (uj, vj) = TENSOR_INDEX[j];
                    s.acc[i][j] = z[PAIR[ui][uj]][PAIR[vi][vj]];
                }
            }
        }
        Some(s)
    }

    /// The `E''` term (Eq. 6) at one sample: for each family, the residual
    /// `r = √(β')·√w(m)·⟨∂m/∂u, ⊥V(m)⟩` (`∂m/∂v` for `v` lines), with its gradient in the
    /// corner geometry: `√β'·[√w·w'_i·⊥V + ⟨∂m/∂u, ⊥V⟩·w_i·∇√w]` (the line direction is
    /// constant along a segment; `√w` moves with `m`).
    #[allow(clippy::too_many_arguments)]
    fn line_terms(
        &self,
        s: &mut PatchSums,
        geo: &[DVec2; 12],
        w: &[f64; 12],
        u: f64,
        v: f64,
        m: DVec2,
        with_jacobian: bool,
    ) {
        let lw = self.line_weight.sqrt();
        let pw = |w: PatchWeights| flat_weights(&w);
        for (family, wd) in [
            (0, pw(PatchWeights::deriv_u(u, v))),
            (1, pw(PatchWeights::deriv_v(u, v))),
        ] {
            let Some(fs) = self.lines.sample(family, m) else {
                continue;
            };
            let dm: DVec2 = (0..12).map(|i| geo[i] * wd[i]).sum();
            let dn = dm.dot(fs.normal);
            let r = lw * fs.sqrt_w * dn;
            s.line_cost += r * r;
            if !with_jacobian {
                continue;
            }
            let mut g = [0.0; 24];
            for i in 0..12 {
                let gi = (fs.normal * (fs.sqrt_w * wd[i]) + fs.grad_sqrt_w * (dn * w[i])) * lw;
                g[2 * i] = gi.x;
                g[2 * i + 1] = gi.y;
            }
            for a in 0..24 {
                s.line_g[a] += g[a] * r;
                for b in 0..24 {
                    s.line_h[a * 24 + b] += g[a] * g[b];
                }
            }
        }
    }

    /// The Gauss–Newton matrix and gradient of one patch in `q` space (60 corner scalars:
    /// 15 per corner, `[P DU DV C CU CV]`), from its sums.
    fn q_system(s: &PatchSums) -> (Vec<f64>, [f64; 60]) {
        let mut h = vec![0.0; 60 * 60];
        let mut g = [0.0; 60];
        let geo = |i: usize, d: usize| 15 * (i / 3) + 2 * (i % 3) + d;
        let col = |i: usize, c: usize| 15 * (i / 3) + 6 + 3 * (i % 3) + c;
        for i in 0..12 {
            for d in 0..2 {
                g[geo(i, d)] = s.g_geo[i][d];
            }
            for c in 0..3 {
                g[col(i, c)] = -s.g_col[i][c];
            }
            for j in 0..12 {
                let (lo, hi) = if i <= j { (i, j) } else { (j, i) };
                let acc = &s.acc[lo][hi];
                let st = [acc[1], acc[2], acc[3]];
                let tm = [[st[0], st[1]], [st[1], st[2]]];
                for d in 0..2 {
                    for e in 0..2 {
                        h[geo(i, d) * 60 + geo(j, e)] = tm[d][e];
                    }
                    for c in 0..3 {
                        // ∂r_c/∂geo(i,d) · ∂r_c/∂col(j,c) = w_i G[c][d] · (−w_j).
                        let v = -acc[4 + 2 * c + d];
                        h[geo(i, d) * 60 + col(j, c)] = v;
                        h[col(j, c) * 60 + geo(i, d)] = v;
                    }
                }
                for c in 0..3 {
                    h[col(i, c) * 60 + col(j, c)] = acc[0];
                }
            }
        }
        if !s.line_h.is_empty() {
            for a in 0..24 {
                let qa = geo(a / 2, a % 2);
                g[qa] += s.line_g[a];
                for b in 0..24 {
                    h[qa * 60 + geo(b / 2, b % 2)] += s.line_h[a * 24 + b];
                }
            }
        }
        (h, g)
    }

    /// Why `x` is not admissible, if it is not: for a clear error on a bad starting mesh.
    pub(crate) fn diagnose(&self, x: &[f64]) -> Result<(), String> {
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(format!("unknown {i} is not finite"));
        }
        if !self.layout.border_ordered(x) {
            return Err("border points are out of order along a side".into());
        }
        let corners = self.all_corners(x);
        for (p, (q, _)) in corners.iter().enumerate() {
            match self.patch_sums(q, p, false) {
                None => {
                    let cols = self.layout.cols;
                    return Err(format!(
                        "patch ({}, {}) folds (its Jacobian is not positive)",
                        p % cols,
                        p / cols
                    ));
                }
                Some(s) if !s.cost.is_finite() => {
                    return Err(format!("patch {p} has a non-finite error"))
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// The corner data of every patch, computed once per evaluation.
    fn all_corners(&self, x: &[f64]) -> Vec<([CornerData; 4], [usize; 4])> {
        let n = self.layout.cols * self.layout.rows;
        (0..n)
            .into_par_iter()
            .map(|p| self.patch_corners(x, p))
            .collect()
    }

    /// `Σ` data cost over patches (in patch order: deterministic), or `None` on a fold.
    fn data_cost(&self, corners: &[([CornerData; 4], [usize; 4])]) -> Option<f64> {
        let costs: Option<Vec<f64>> = corners
            .par_iter()
            .enumerate()
            .map(|(p, (q, _))| self.patch_sums(q, p, false).map(|s| s.cost + s.line_cost))
            .collect();
        costs.map(|c| 0.5 * self.data_weight * c.iter().sum::<f64>())
    }

    /// The geometry of a stencil tap as `[Lin; 2]` over the unknowns.
    #[cfg(test)]
    fn tap_point(q: &[CornerData; 4], u: f64, v: f64) -> [Vec<(usize, f64)>; 2] {
        let w = PatchWeights::value(u, v);
        let mut out = [Vec::new(), Vec::new()];
        for k in 0..4 {
            let ws = [w.p[k], w.du[k], w.dv[k]];
            for g in 0..3 {
                for d in 0..2 {
                    let lin: Lin = q[k][2 * g + d];
                    out[d].push((usize::MAX, ws[g] * lin.value));
                    for (var, c) in lin.terms() {
                        out[d].push((var, ws[g] * c));
                    }
                }
            }
        }
        out
    }

    /// Smoothness residuals (2 per stencil) as value and sparse gradient.
    #[cfg(test)]
    fn smooth_residuals(
        &self,
        corners: &[([CornerData; 4], [usize; 4])],
    ) -> Vec<(f64, Vec<(usize, f64)>)> {
        self.stencils
            .par_iter()
            .flat_map_iter(|s| {
                let mut comps = [Vec::new(), Vec::new()];
                for &(patch, u, v, coef) in &s.taps {
                    let t = Self::tap_point(&corners[patch].0, u, v);
                    for d in 0..2 {
                        comps[d].extend(t[d].iter().map(|&(var, c)| (var, c * coef)));
                    }
                }
                comps.into_iter().map(|mut terms| {
                    terms.sort_unstable_by_key(|t| t.0);
                    let mut merged: Vec<(usize, f64)> = Vec::new();
                    for (var, c) in terms {
                        match merged.last_mut() {
                            Some(last) if last.0 == var => last.1 += c,
                            _ => merged.push((var, c)),
                        }
                    }
                    let value = merged
                        .iter()
                        .filter(|t| t.0 == usize::MAX)
                        .map(|t| t.1)
                        .sum();
                    merged.retain(|t| t.0 != usize::MAX);
                    (value, merged)
                })
            })
            .collect()
    }

    /// `F_smooth = ½·w_s·(Σ_a q_aᵀS_aa q_a + 2Σ_{a<b} q_aᵀS_ab q_b)` per coordinate.
    fn smooth_cost(&self, corners: &[([CornerData; 4], [usize; 4])]) -> f64 {
        let geo = |p: usize, i: usize, d: usize| corners[p].0[i / 3][2 * (i % 3) + d].value;
        let mut total = 0.0;
        for (a, b, m) in &self.smooth_pairs {
            let mut e = 0.0;
            for d in 0..2 {
                for i in 0..12 {
                    let qa = geo(*a, i, d);
                    for j in 0..12 {
                        e += qa * m[i][j] * geo(*b, j, d);
                    }
                }
            }
            total += if a == b { e } else { 2.0 * e };
        }
        0.5 * self.smooth_weight * total
    }

    /// A patch's local unknowns (the blocks of its four corner points `ids`, concatenated)
    /// and, for each of its 60 corner scalars (`q`, flattened corner by corner), the
    /// scalar's linear terms in those local unknowns.
    fn local_terms(
        &self,
        q: &[CornerData; 4],
        ids: &[usize; 4],
    ) -> (Vec<usize>, Vec<Vec<(usize, f64)>>) {
        let mut starts = [0; 4];
        let mut vars = Vec::with_capacity(4 * 17);
        for (k, &id) in ids.iter().enumerate() {
            starts[k] = vars.len();
            let o = self.layout.offset(id);
            vars.extend(o..o + self.layout.block_size(id));
        }
        let local = |var: usize| {
            (0..4)
                .find_map(|k| {
                    let o = self.layout.offset(ids[k]);
                    (o..o + self.layout.block_size(ids[k]))
                        .contains(&var)
                        .then(|| starts[k] + var - o)
                })
                .expect("a patch's data depend on its corners")
        };
        let terms = q
            .iter()
            .flat_map(|c| c.iter())
            .map(|l| l.terms().map(|(v, c)| (local(v), c)).collect())
            .collect();
        (vars, terms)
    }

    /// Adds `k·E_a H E_bᵀ` (and its transpose, unless `same`) into `JᵀJ` (upper block
    /// storage, column-major blocks): `h` is `n_a × n_b` (row-major) over the local
    /// unknowns of patches with corner points `ids_a` and `ids_b` ([`Self::local_terms`]).
    /// With `same` (`a = b`), `h` is symmetric and added once.
    ///
    /// A block of two points outside the pattern (two apart, coupled by a smoothness
    /// stencil across a patch border) is kept aside ([`Assembly`]).
    fn add_block(
        &self,
        asm: &mut Assembly<'_>,
        a: Rows<'_>,
        b: Rows<'_>,
        h: &[f64],
        same: bool,
        k: f64,
    ) {
        let size = |id: usize| self.layout.block_size(id);
        let (sel_a, sel_b) = (self.corner_rows(a), self.corner_rows(b));
        let nb = sel_b.iter().map(Vec::len).sum::<usize>();
        for (ka, ea) in sel_a.iter().enumerate() {
            for (kb, eb) in sel_b.iter().enumerate() {
                let (pa, pb) = (a.0[ka], b.0[kb]);
                let (ra, rb) = (size(pa), size(pb));
                // Each entry `(r, c)` of the block with its value in `h`.
                let entries = ea.iter().flat_map(|&(ia, r)| {
                    eb.iter().map(move |&(ib, c)| (r, c, k * h[ia * nb + ib]))
                });
                if pa == pb {
                    // The same point: its diagonal block (stored whole), where for two
                    // different patches H and Hᵀ meet.
                    let block = asm.jtj.block_mut(pa, pa).expect("diagonal blocks exist");
                    for (r, c, v) in entries {
                        block[c * ra + r] += v;
                        if !same {
                            block[r * ra + c] += v;
                        }
                    }
                } else if same && pa > pb {
                    // The mirror of an upper block of a symmetric `h`.
                } else {
                    let (lo, hi) = (pa.min(pb), pa.max(pb));
                    let block = match asm.jtj.block_mut(lo, hi) {
                        Some(block) => block,
                        None => asm
                            .far
                            .entry((lo, hi))
                            .or_insert_with(|| vec![0.0; size(lo) * size(hi)]),
                    };
                    for (r, c, v) in entries {
                        block[if pa < pb { c * ra + r } else { r * rb + c }] += v;
                    }
                }
            }
        }
    }

    /// The rows of `h` that belong to each corner point: `(row of h, row in the point's
    /// block)`, from the local unknowns listed (all of them if `None`).
    fn corner_rows(&self, (ids, rows): Rows<'_>) -> [Vec<(usize, usize)>; 4] {
        let mut out: [Vec<(usize, usize)>; 4] = Default::default();
        let mut start = 0;
        let mut at = 0;
        for (k, &id) in ids.iter().enumerate() {
            let n = self.layout.block_size(id);
            match rows {
                None => out[k].extend((0..n).map(|r| (start + r, r))),
                Some(rows) => {
                    while at < rows.len() && rows[at] < start + n {
                        out[k].push((at, rows[at] - start));
                        at += 1;
                    }
                }
            }
            start += n;
        }
        out
    }
}

/// `JᵀJ` under assembly: blocks inside the pattern go straight into the matrix; blocks
/// outside it (points two apart, coupled by smoothness across a patch border) are summed
/// aside, by `(lower, higher)` point, column-major, and majorised at the end.
struct Assembly<'m> {
    jtj: &'m mut BlockSymMatrix,
    far: std::collections::BTreeMap<(usize, usize), Vec<f64>>,
}

impl Assembly<'_> {
    /// Moves the blocks outside the pattern onto the diagonal: each entry `a` of a far
    /// block (with its mirror) becomes `|a|` on both its diagonal entries, since
    /// `[[|a|, 0], [0, |a|]] − [[0, a], [a, 0]] ⪰ 0`. The model `JᵀJ` then bounds the
    /// exact Gauss–Newton matrix from above (steps come out a little shorter) and keeps
    /// the pattern of 3×3 point neighbourhoods, while the cost and the gradient stay exact.
    fn finish(self) {
        let jtj = self.jtj;
        for ((lo, hi), block) in self.far {
            let (nl, nh) = (jtj.pattern().block_size(lo), jtj.pattern().block_size(hi));
            let mut dl = vec![0.0; nl];
            let mut dh = vec![0.0; nh];
            for c in 0..nh {
                for r in 0..nl {
                    let v = block[c * nl + r].abs();
                    dl[r] += v;
                    dh[c] += v;
                }
            }
            for (p, d) in [(lo, dl), (hi, dh)] {
                let n = d.len();
                let diag = jtj.block_mut(p, p).expect("diagonal blocks exist");
                for (r, v) in d.into_iter().enumerate() {
                    diag[r * n + r] += v;
                }
            }
        }
    }
}

/// The extent of patch `(c, r)` in pixels: the longest of its eight Bézier control
/// polygons (four along `u`, four along `v`), an upper bound of its curves' lengths.
pub(crate) fn patch_extent(mesh: &GradientMesh, c: usize, r: usize) -> f64 {
    let b = mesh.patch_geometry(c, r).to_bezier().points;
    let mut ext = 0.0f64;
    for k in 0..4 {
        let lu: f64 = (0..3).map(|i| (b[k][i + 1] - b[k][i]).length()).sum();
        let lv: f64 = (0..3).map(|i| (b[i + 1][k] - b[i][k]).length()).sum();
        ext = ext.max(lu).max(lv);
    }
    ext
}

/// The 12 Hermite weights of one `(u, v)` (Eq. 2) for the corners' value, `∂/∂u` and
/// `∂/∂v` data, in the order `3k + g` (corner `k`; `g` = 0: `P`, 1: `DU`, 2: `DV`) that the
/// energy's corner data use; twists are zero in the fit.
#[inline]
fn flat_weights(pw: &PatchWeights) -> [f64; 12] {
    let mut w = [0.0; 12];
    for k in 0..4 {
        w[3 * k] = pw.p[k];
        w[3 * k + 1] = pw.du[k];
        w[3 * k + 2] = pw.dv[k];
    }
    w
}

/// The `u`- and `v`-basis indices `(α, β)` of weight `3k + g` ([`flat_weights`]; basis
/// `[h00, h01, h10, h11]`, corner `k = a + 2b`): `P` is `h0a(u)·h0b(v)`, `DU` is
/// `h1a(u)·h0b(v)`, `DV` is `h0a(u)·h1b(v)` ([`PatchWeights::tensor`]).
const TENSOR_INDEX: [(usize, usize); 12] = {
    let mut t = [(0, 0); 12];
    let mut k = 0;
    while k < 4 {
        let (a, b) = (k & 1, k >> 1);
        t[3 * k] = (a, b);
        t[3 * k + 1] = (2 + a, b);
        t[3 * k + 2] = (a, 2 + b);
        k += 1;
    }
    t
};

/// Index of the product of basis functions `x` and `y` in [`basis_pairs`].
const PAIR: [[usize; 4]; 4] = {
    let mut p = [[0; 4]; 4];
    let mut n = 0;
    let mut x = 0;
    while x < 4 {
        let mut y = x;
        while y < 4 {
            p[x][y] = n;
            p[y][x] = n;
            n += 1;
            y += 1;
        }
        x += 1;
    }
    p
};

/// The 10 products `b_x·b_y`, `x ≤ y`, of four basis values, in [`PAIR`] order.
#[inline]
fn basis_pairs(b: [f64; 4]) -> [f64; 10] {
    let mut out = [0.0; 10];
    for x in 0..4 {
        for y in x..4 {
            out[PAIR[x][y]] = b[x] * b[y];
        }
    }
    out
}

/// Where parameter `s` (possibly outside `[0, 1]`) of patch index `c` lands: the same
/// patch, or a neighbour (`(c ± 1, s ∓ 1)`), or `None` outside the mesh.
fn shift(c: usize, s: f64, n: usize) -> Option<(usize, f64)> {
    if (0.0..=1.0).contains(&s) {
        Some((c, s))
    } else if s < 0.0 && c > 0 {
        Some((c - 1, s + 1.0))
    } else if s > 1.0 && c + 1 < n {
        Some((c + 1, s - 1.0))
    } else {
        None
    }
}

#[cfg(test)]
impl Energy<'_> {
    /// Every residual, weighted so that `F = ½‖r‖²` (data, then smoothness), for tests.
    pub(crate) fn residuals(&self, x: &[f64]) -> Vec<f64> {
        let mut out = Vec::new();
        let sd = self.data_weight.sqrt();
        for p in 0..self.layout.cols * self.layout.rows {
            let (q, _) = self.patch_corners(x, p);
            let c = |k: usize, i: usize| q[k][i].value;
            let n = self.samples[p];
            for a in 0..n {
                for b in 0..n {
                    let (u, v) = ((a as f64 + 0.5) / n as f64, (b as f64 + 0.5) / n as f64);
                    let w = PatchWeights::value(u, v);
                    let mut m = DVec2::ZERO;
                    let mut f = [0.0; 3];
                    for k in 0..4 {
                        let ws = [w.p[k], w.du[k], w.dv[k]];
                        for g in 0..3 {
                            m += DVec2::new(c(k, 2 * g), c(k, 2 * g + 1)) * ws[g];
                            for ch in 0..3 {
                                f[ch] += c(k, 6 + 3 * g + ch) * ws[g];
                            }
                        }
                    }
                    let (val, _, _) = self.image.sample(m);
                    out.extend([
                        (val.x - f[0]) * sd,
                        (val.y - f[1]) * sd,
                        (val.z - f[2]) * sd,
                    ]);
                    for family in 0..2 {
                        if let Some(fs) = self.lines.sample(family, m) {
                            let wd = if family == 0 {
                                PatchWeights::deriv_u(u, v)
                            } else {
                                PatchWeights::deriv_v(u, v)
                            };
                            let mut dm = DVec2::ZERO;
                            for k in 0..4 {
                                let ws = [wd.p[k], wd.du[k], wd.dv[k]];
                                for g in 0..3 {
                                    dm += DVec2::new(c(k, 2 * g), c(k, 2 * g + 1)) * ws[g];
                                }
                            }
                            out.push(sd * self.line_weight.sqrt() * fs.sqrt_w * dm.dot(fs.normal));
                        }
                    }
                }
            }
        }
        let ss = self.smooth_weight.sqrt();
        out.extend(
            self.smooth_residuals(&self.all_corners(x))
                .iter()
                .map(|(v, _)| v * ss),
        );
        out
    }
}

impl NormalProblem for Energy<'_> {
    fn pattern(&self) -> &BlockPattern {
        &self.pattern
    }

    fn cost(&mut self, x: &[f64]) -> Option<f64> {
        if !self.layout.border_ordered(x) || x.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let corners = self.all_corners(x);
        Some(self.data_cost(&corners)? + self.smooth_cost(&corners))
    }

    /// Shortens the step of the points of every patch the step would fold (and of every
    /// border point it would push past a neighbour), halving their part of `h` until the
    /// trial mesh is admissible: one patch near a tight spot then no longer blocks the
    /// step of all the others (`docs/fit.md`, Folds).
    fn limit_step(&mut self, x: &[f64], h: &mut [f64]) -> bool {
        const HALVINGS: usize = 12;
        let (cols, rows) = (self.layout.cols, self.layout.rows);
        let mut trial: Vec<f64> = x.iter().zip(h.iter()).map(|(a, b)| a + b).collect();
        let mut changed = false;
        // Patches to (re)check: all at first, then those around the points just shortened
        // (a patch's admissibility depends only on its four corners).
        let mut candidates: Vec<usize> = (0..cols * rows).collect();
        for round in 0..=HALVINGS {
            let mut bad = self.layout.border_disorder(&trial);
            let folded: Vec<usize> = candidates
                .par_iter()
                .copied()
                .filter(|&p| self.folds(&self.patch_geometry(&trial, p), p))
                .collect();
            bad.extend(folded.into_iter().flat_map(|p| self.layout.patch_points(p)));
            if bad.is_empty() {
                break;
            }
            bad.sort_unstable();
            bad.dedup();
            changed = true;
            // The last round gives up on these points' steps altogether.
            let factor = if round == HALVINGS { 0.0 } else { 0.5 };
            candidates.clear();
            for &id in &bad {
                let o = self.layout.offset(id);
                for k in o..o + self.layout.block_size(id) {
                    h[k] *= factor;
                    trial[k] = x[k] + h[k];
                }
                // The (up to) four patches around point (i, j).
                let (i, j) = (id % (cols + 1), id / (cols + 1));
                let (il, ju) = (i.wrapping_sub(1), j.wrapping_sub(1));
                for (c, r) in [(i, j), (il, j), (i, ju), (il, ju)] {
                    if c < cols && r < rows {
                        candidates.push(r * cols + c);
                    }
                }
            }
            candidates.sort_unstable();
            candidates.dedup();
        }
        changed
    }

    fn normal_equations(
        &mut self,
        x: &[f64],
        jtj: &mut BlockSymMatrix,
        jtr: &mut [f64],
    ) -> Option<f64> {
        if !self.layout.border_ordered(x) || x.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let dw = self.data_weight;
        let corners = self.all_corners(x);
        // Per patch, in parallel: the local system over the patch's unknowns.
        let locals: Option<Vec<LocalSystem>> = corners
            .par_iter()
            .enumerate()
            .map(|(p, (q, ids))| {
                let sums = self.patch_sums(q, p, true)?;
                let (hq, gq) = Self::q_system(&sums);
                let (vars, terms) = self.local_terms(q, ids);
                let nl = vars.len();
                // M = Lᵀ Hq (nl × 60), then H = M L.
                let mut m = vec![0.0; nl * 60];
                for i in 0..60 {
                    for &(a, ca) in &terms[i] {
                        for j in 0..60 {
                            m[a * 60 + j] += ca * hq[i * 60 + j];
                        }
                    }
                }
                let mut h = vec![0.0; nl * nl];
                for j in 0..60 {
                    for &(b, cb) in &terms[j] {
                        for a in 0..nl {
                            h[a * nl + b] += m[a * 60 + j] * cb;
                        }
                    }
                }
                let mut g = vec![0.0; nl];
                for i in 0..60 {
                    for &(a, ca) in &terms[i] {
                        g[a] += ca * gq[i];
                    }
                }
                let geo_q = |i: usize, d: usize| 15 * (i / 3) + 2 * (i % 3) + d;
                let mut geo_rows: Vec<usize> = (0..24)
                    .flat_map(|n| terms[geo_q(n / 2, n % 2)].iter().map(|t| t.0))
                    .collect();
                geo_rows.sort_unstable();
                geo_rows.dedup();
                let geo_terms = (0..24)
                    .map(|n| {
                        terms[geo_q(n / 2, n % 2)]
                            .iter()
                            .map(|&(l, c)| (geo_rows.binary_search(&l).expect("listed"), c))
                            .collect()
                    })
                    .collect();
                Some(LocalSystem {
                    vars,
                    geo_rows,
                    geo_terms,
                    h,
                    g,
                    cost: sums.cost + sums.line_cost,
                })
            })
            .collect();
        let locals = locals?;
        let mut asm = Assembly {
            jtj,
            far: Default::default(),
        };
        let mut cost = 0.0;
        for (l, (_, ids)) in locals.iter().zip(&corners) {
            cost += l.cost;
            for (&v, &g) in l.vars.iter().zip(&l.g) {
                jtr[v] += dw * g;
            }
            self.add_block(&mut asm, (ids, None), (ids, None), &l.h, true, dw);
        }
        let mut f = 0.5 * dw * cost;
        // Smoothness: per pair of patches `(a, b)`, `L_aᵀ S_ab L_b` (and the gradient
        // `L_aᵀ S_ab q_b`, `L_bᵀ S_abᵀ q_a`) in the patches' local unknowns, in parallel by
        // chunks, added in pair order.
        let sw = self.smooth_weight;
        if sw > 0.0 {
            f += self.smooth_cost(&corners);
            for chunk in self.smooth_pairs.chunks(256) {
                let systems: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = chunk
                    .par_iter()
                    .map(|(pa, pb, s)| {
                        let (la, lb) = (&locals[*pa], &locals[*pb]);
                        let (qa, qb) = (&corners[*pa].0, &corners[*pb].0);
                        let value = |q: &[CornerData; 4], i: usize, d: usize| {
                            q[i / 3][2 * (i % 3) + d].value
                        };
                        let (na, nb) = (la.geo_rows.len(), lb.geo_rows.len());
                        let mut m = vec![0.0; na * nb];
                        let mut ga = vec![0.0; na];
                        let mut gb = vec![0.0; nb];
                        let mut t = vec![0.0; 12 * nb];
                        for d in 0..2 {
                            // T = S L_b (12 × nb), then M += L_aᵀ T.
                            t.fill(0.0);
                            for j in 0..12 {
                                for &(b, cb) in &lb.geo_terms[2 * j + d] {
                                    for i in 0..12 {
                                        t[i * nb + b] += s[i][j] * cb;
                                    }
                                }
                            }
                            for i in 0..12 {
                                let sq: f64 = (0..12).map(|j| s[i][j] * value(qb, j, d)).sum();
                                for &(a, ca) in &la.geo_terms[2 * i + d] {
                                    ga[a] += ca * sq;
                                    for b in 0..nb {
                                        m[a * nb + b] += ca * t[i * nb + b];
                                    }
                                }
                                if pa != pb {
                                    let sq: f64 = (0..12).map(|j| s[j][i] * value(qa, j, d)).sum();
                                    for &(b, cb) in &lb.geo_terms[2 * i + d] {
                                        gb[b] += cb * sq;
                                    }
                                }
                            }
                        }
                        (m, ga, gb)
                    })
                    .collect();
                for ((pa, pb, _), (m, ga, gb)) in chunk.iter().zip(systems) {
                    let (la, lb) = (&locals[*pa], &locals[*pb]);
                    for (&row, g) in la.geo_rows.iter().zip(ga) {
                        jtr[la.vars[row]] += sw * g;
                    }
                    if pa != pb {
                        for (&row, g) in lb.geo_rows.iter().zip(gb) {
                            jtr[lb.vars[row]] += sw * g;
                        }
                    }
                    let a = (&corners[*pa].1, Some(la.geo_rows.as_slice()));
                    let b = (&corners[*pb].1, Some(lb.geo_rows.as_slice()));
                    self.add_block(&mut asm, a, b, &m, pa == pb, sw);
                }
            }
        }
        asm.finish();
        Some(f)
    }
}
