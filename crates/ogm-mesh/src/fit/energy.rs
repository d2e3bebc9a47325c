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
//! `G = [∇I_r ∇I_g ∇I_b]ᵀ`: per sample only the 78 products `w_i w_j` times `T` (3), `G` (6)
//! and 1 are accumulated, and the chain rule to the unknowns (`q` as [`Lin`] forms of the
//! unknowns, `docs/fit.md`) is applied once per patch.
//!
//! **Smoothness.** At a 4×4 grid of `(s, t)` per patch, the second differences
//! `m(s−Δs,t) − 2m(s,t) + m(s+Δs,t)` and `m(s,t−Δt) − 2m(s,t) + m(s,t+Δt)` (the paper
//! prints `t−Δt` twice; NOTES.md erratum 2), `Δ = 5×` the data sample spacing, continued into
//! the neighbouring patch across borders (`m_p(−Δs, t) = m_{p−1}(1 − Δs, t)`), skipped where
//! they would leave the mesh. `F_smooth = ½·λ·(1/N_s)·Σ|r_s/D|²` with `D` the image diagonal
//! in pixels, so `λ` means the same at every level and image size.
//!
//! **Folds.** A point where `det[∂m/∂u ∂m/∂v] ≤ 0` anywhere on a fixed 13×13 grid of a patch,
//! except where the level's starting mesh was already degenerate there
//! (the same at every level, so what a coarse level accepts the next accepts too), or whose border
//! parameters are out of order, is inadmissible (`None`): the solver rejects the step.

use glam::DVec2;
use ogm_geom::{CoonsPatch, PatchWeights};
use ogm_solve::{BlockPattern, BlockSymMatrix, NormalProblem};
use rayon::prelude::*;

use super::field::Field;
use super::layout::{CornerData, Layout};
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
    /// The stencils themselves, kept for the tests' residual vector.
    #[cfg_attr(not(test), allow(dead_code))]
    stencils: Vec<Stencil>,
    /// The smoothness energy as a constant quadratic form in the corner geometry of
    /// patch pairs: `(a, b, S_ab)` with `a ≤ b`, `S_ab = Σ_stencils W_a W_bᵀ` (12×12, the
    /// same for x and y).
    smooth_pairs: Vec<(usize, usize, [[f64; 12]; 12])>,
    data_weight: f64,
    smooth_weight: f64,
    /// The vector lines of the `E''` term and its weight `β·(1/N)·(max(cols, rows)/D)²`.
    lines: &'a VectorLines,
    line_weight: f64,
    pattern: BlockPattern,
}

/// One patch's data term over its own unknowns: (unknown indices, `JᵀJ` dense, `Jᵀr`,
/// `Σ|r|²`).
type LocalSystem = (Vec<usize>, Vec<f64>, Vec<f64>, f64);

/// Per-patch accumulation of the data term in `q` space.
struct PatchSums {
    s1: [[f64; 12]; 12],
    st: [[[f64; 3]; 12]; 12],
    sg: [[[f64; 6]; 12]; 12],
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
                let b = mesh.patch_geometry(c, r).to_bezier().points;
                let mut ext = 0.0f64;
                for k in 0..4 {
                    let lu: f64 = (0..3).map(|i| (b[k][i + 1] - b[k][i]).length()).sum();
                    let lv: f64 = (0..3).map(|i| (b[i + 1][k] - b[i][k]).length()).sum();
                    ext = ext.max(lu).max(lv);
                }
                let n = (ext * level_scale / spacing).ceil();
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
        // Block pattern: the four corners of each patch, and the points of two
        // neighbouring patches (smoothness stencils cross borders).
        let mut pairs = Vec::new();
        let corners = |p: usize| {
            let (c, r) = (p % cols, p / cols);
            [
                layout.index(c, r),
                layout.index(c + 1, r),
                layout.index(c, r + 1),
                layout.index(c + 1, r + 1),
            ]
        };
        for p in 0..cols * rows {
            let k = corners(p);
            for &a in &k {
                for &b in &k {
                    pairs.push((a, b));
                }
            }
        }
        for s in &stencils {
            let mut pts: Vec<usize> = s.taps.iter().flat_map(|t| corners(t.0)).collect();
            pts.sort_unstable();
            pts.dedup();
            for &a in &pts {
                for &b in &pts {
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
        Self {
            layout,
            exempt,
            boundary,
            image,
            colors,
            samples,
            stencils,
            smooth_pairs,
            data_weight: 1.0 / n_data as f64,
            smooth_weight,
            lines,
            line_weight: beta * (cols.max(rows) as f64 / diagonal).powi(2),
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
        let ids = [
            self.layout.index(c, r),
            self.layout.index(c + 1, r),
            self.layout.index(c, r + 1),
            self.layout.index(c + 1, r + 1),
        ];
        ([q(0, 0), q(1, 0), q(0, 1), q(1, 1)], ids)
    }

    /// Data-term sums of patch `p`, or `None` if the patch folds at a sample.
    fn patch_sums(&self, q: &[CornerData; 4], p: usize, with_jacobian: bool) -> Option<PatchSums> {
        let n = self.samples[p];
        let mut s = PatchSums {
            s1: [[0.0; 12]; 12],
            st: [[[0.0; 3]; 12]; 12],
            sg: [[[0.0; 6]; 12]; 12],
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
        let weights = flat_weights;
        // The fold guard, on a grid that is the same at every level (so a mesh admissible
        // at a coarse level stays admissible at the next).
        for a in 0..=FOLD_GRID {
            for b in 0..=FOLD_GRID {
                let (u, v) = (a as f64 / FOLD_GRID as f64, b as f64 / FOLD_GRID as f64);
                let (wu, wv) = (
                    weights(&PatchWeights::deriv_u(u, v)),
                    weights(&PatchWeights::deriv_v(u, v)),
                );
                let (mut mu, mut mv) = (DVec2::ZERO, DVec2::ZERO);
                for i in 0..12 {
                    mu += geo[i] * wu[i];
                    mv += geo[i] * wv[i];
                }
                let exempt = self.exempt[p][a * (FOLD_GRID + 1) + b];
                if !exempt && mu.perp_dot(mv).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
                {
                    return None;
                }
            }
        }
        for a in 0..n {
            for b in 0..n {
                let (u, v) = ((a as f64 + 0.5) / n as f64, (b as f64 + 0.5) / n as f64);
                let w = weights(&PatchWeights::value(u, v));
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
                let gmat = [gxa[0], gya[0], gxa[1], gya[1], gxa[2], gya[2]];
                for i in 0..12 {
                    let wi = w[i];
                    if wi == 0.0 {
                        continue;
                    }
                    s.g_geo[i][0] += wi * gr[0];
                    s.g_geo[i][1] += wi * gr[1];
                    for ch in 0..3 {
                        s.g_col[i][ch] += wi * r[ch];
                    }
                    for j in i..12 {
                        let ww = wi * w[j];
                        s.s1[i][j] += ww;
                        for e in 0..3 {
                            s.st[i][j][e] += ww * t[e];
                        }
                        for e in 0..6 {
                            s.sg[i][j][e] += ww * gmat[e];
                        }
                    }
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
                let st = s.st[lo][hi];
                let tm = [[st[0], st[1]], [st[1], st[2]]];
                for d in 0..2 {
                    for e in 0..2 {
                        h[geo(i, d) * 60 + geo(j, e)] = tm[d][e];
                    }
                    for c in 0..3 {
                        // ∂r_c/∂geo(i,d) · ∂r_c/∂col(j,c) = w_i G[c][d] · (−w_j).
                        let v = -s.sg[lo][hi][2 * c + d];
                        h[geo(i, d) * 60 + col(j, c)] = v;
                        h[col(j, c) * 60 + geo(i, d)] = v;
                    }
                }
                for c in 0..3 {
                    h[col(i, c) * 60 + col(j, c)] = s.s1[lo][hi];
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

    /// Unknown index → (point block, index inside the block).
    fn locate(&self, var: usize) -> (usize, usize) {
        let mut lo = 0;
        let mut hi = self.layout.points();
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.layout.offset(mid) <= var {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (lo, var - self.layout.offset(lo))
    }

    /// Adds the dense symmetric matrix `h` (`n × n`, over unknowns `vars`, which come in
    /// runs of whole point blocks `groups`) scaled by `k` into `JᵀJ` (upper block storage,
    /// column-major blocks), one block lookup per pair of groups.
    fn add_dense(
        &self,
        jtj: &mut BlockSymMatrix,
        groups: &[(usize, usize)],
        h: &[f64],
        n: usize,
        k: f64,
    ) {
        for &(ba, sa) in groups {
            for &(bb, sb) in groups {
                if ba > bb {
                    continue;
                }
                let rows = self.layout.block_size(ba);
                let cols = self.layout.block_size(bb);
                let block = jtj
                    .block_mut(ba, bb)
                    .expect("the pattern holds every coupled pair");
                for lb in 0..cols {
                    for la in 0..rows {
                        block[lb * rows + la] += k * h[(sa + la) * n + sb + lb];
                    }
                }
            }
        }
    }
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
                // Local unknowns: the four corner blocks, concatenated.
                let vars: Vec<usize> = ids
                    .iter()
                    .flat_map(|&id| {
                        self.layout.offset(id)..self.layout.offset(id) + self.layout.block_size(id)
                    })
                    .collect();
                let local = |var: usize| {
                    vars.iter()
                        .position(|&v| v == var)
                        .expect("a patch's data depend on its corners")
                };
                let flat: Vec<&Lin> = q.iter().flat_map(|c| c.iter()).collect();
                let terms: Vec<Vec<(usize, f64)>> = flat
                    .iter()
                    .map(|l| l.terms().map(|(v, c)| (local(v), c)).collect())
                    .collect();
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
                Some((vars, h, g, sums.cost + sums.line_cost))
            })
            .collect();
        let locals = locals?;
        let mut cost = 0.0;
        for ((vars, h, g, c), (_, ids)) in locals.iter().zip(&corners) {
            cost += c;
            let nl = vars.len();
            for a in 0..nl {
                jtr[vars[a]] += dw * g[a];
            }
            let mut groups = [(0, 0); 4];
            let mut start = 0;
            for (k, &id) in ids.iter().enumerate() {
                groups[k] = (id, start);
                start += self.layout.block_size(id);
            }
            self.add_dense(jtj, &groups, h, nl, dw);
        }
        let mut f = 0.5 * dw * cost;
        // Smoothness.
        let sw = self.smooth_weight;
        if sw > 0.0 {
            f += self.smooth_cost(&corners);
            let geo = |p: usize, i: usize, d: usize| corners[p].0[i / 3][2 * (i % 3) + d];
            for (pa, pb, m) in &self.smooth_pairs {
                // Local unknowns: the union of both patches' point blocks.
                let mut groups: Vec<(usize, usize)> = Vec::new();
                let mut n = 0;
                for &id in corners[*pa].1.iter().chain(&corners[*pb].1) {
                    if !groups.iter().any(|g| g.0 == id) {
                        groups.push((id, n));
                        n += self.layout.block_size(id);
                    }
                }
                let local = |var: usize| {
                    let (blk, l) = self.locate(var);
                    groups
                        .iter()
                        .find(|g| g.0 == blk)
                        .expect("a corner's unknowns")
                        .1
                        + l
                };
                let mut h = vec![0.0; n * n];
                for d in 0..2 {
                    for i in 0..12 {
                        let la = geo(*pa, i, d);
                        // Gradient: S_ab q_b on a's side, S_abᵀ q_a on b's side.
                        let sq: f64 = (0..12).map(|j| m[i][j] * geo(*pb, j, d).value).sum();
                        for (va, ca) in la.terms() {
                            jtr[va] += sw * ca * sq;
                        }
                        if pa != pb {
                            let lb = geo(*pb, i, d);
                            let sq: f64 = (0..12).map(|j| m[j][i] * geo(*pa, j, d).value).sum();
                            for (vb, cb) in lb.terms() {
                                jtr[vb] += sw * cb * sq;
                            }
                        }
                        for j in 0..12 {
                            if m[i][j] == 0.0 {
                                continue;
                            }
                            let lb = geo(*pb, j, d);
                            for (va, ca) in la.terms() {
                                let ia = local(va);
                                for (vb, cb) in lb.terms() {
                                    let ib = local(vb);
                                    let v = m[i][j] * ca * cb;
                                    h[ia * n + ib] += v;
                                    if pa != pb {
                                        h[ib * n + ia] += v;
                                    }
                                }
                            }
                        }
                    }
                }
                self.add_dense(jtj, &groups, &h, n, sw);
            }
        }
        Some(f)
    }
}
