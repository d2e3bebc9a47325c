//! The data term `E` (paper Eq. 4) of one patch: the per-sample residuals
//! `r = I(m(u,v)) − f(u,v)` accumulated separably into the sums of Hermite weight
//! products that its Gauss–Newton block needs (module docs of `energy`), and the block
//! itself in corner-data (`q`) space.

use glam::DVec2;
use ogm_geom::{hermite, PatchWeights};
use rayon::prelude::*;

use super::{flat_weights, Energy};
use crate::fit::layout::CornerData;

/// Per-patch accumulation of the data term in `q` space.
pub(super) struct PatchSums {
    /// Per weight pair `(i, j)`, `j ≥ i`: `Σ w_i w_j·[1, T₀₀, T₀₁, T₁₁, G]` with `T` the
    /// structure tensor and `G = [∂I_c/∂x, ∂I_c/∂y]_c` (packed so that one loop updates all).
    pub(super) acc: [[[f64; 10]; 12]; 12],
    pub(super) g_geo: [[f64; 2]; 12],
    pub(super) g_col: [[f64; 3]; 12],
    /// The terms in the corner geometry alone (12 weights × 2 coordinates), weighted: the
    /// `E''` term and the outline term. Empty unless the patch has one of them and the
    /// Jacobian is wanted.
    pub(super) extra_h: Vec<f64>,
    pub(super) extra_g: [f64; 24],
    /// `Σ|r|²` of the data term, and the weighted `Σ r²` of the `E''` and outline terms.
    pub(super) cost: f64,
    pub(super) extra_cost: f64,
}

impl Energy<'_> {
    /// Data-term sums of patch `p`, or `None` if the patch folds at a sample.
    pub(super) fn patch_sums(
        &self,
        q: &[CornerData; 4],
        p: usize,
        with_jacobian: bool,
    ) -> Option<PatchSums> {
        let n = self.samples[p];
        let mut s = PatchSums {
            acc: [[[0.0; 10]; 12]; 12],
            g_geo: [[0.0; 2]; 12],
            g_col: [[0.0; 3]; 12],
            extra_h: if with_jacobian && (!self.lines.is_empty() || self.has_outline(p)) {
                vec![0.0; 24 * 24]
            } else {
                Vec::new()
            },
            extra_g: [0.0; 24],
            cost: 0.0,
            extra_cost: 0.0,
        };
        let (geo, col) = corner_values(q);
        if self.folds(&geo, p) {
            return None;
        }
        // The products w_i·w_j are accumulated separably: the samples form a tensor grid and
        // every weight is a product U_α(u)·V_β(v) of Hermite basis functions (Eq. 2), so per
        // row of samples `y[q] = Σ_b V_q(v_b)·vals_b` over the 10 products `q` of two
        // v-basis functions, then `z[p][q] += U_p(u_a)·y[q]`; `acc[i][j]` is
        // `z[(α_i, α_j)][(β_i, β_j)]`. 100 instead of 780 products per sample. Only the 67
        // of the 100 pairs `(p, q)` that some `(i, j)` uses are summed ([`Z_PAIRS`]).
        let mut z = [[0.0f64; 10]; Z_COUNT];
        let param = |k: usize| (k as f64 + 0.5) / n as f64;
        // The basis at the sample parameters (the same in u and v) and its pair products.
        let basis: Vec<[f64; 4]> = (0..n).map(|k| hermite::basis(param(k))).collect();
        let pairs: Vec<[f64; 10]> = basis.iter().map(|&b| basis_pairs(b)).collect();
        for a in 0..n {
            let u = param(a);
            let row = RowCubics::new(&geo, &col, &basis[a]);
            let mut y = [[0.0f64; 10]; 10];
            // Per v-basis function β: `Σ_b V_β(v_b)·[∇I·r (x, y), r (r, g, b)]` along the
            // row; the gradient's sums over weights `U_α V_β` are `Σ_a U_α(u_a)·(that)`.
            let mut yg = [[0.0f64; 5]; 4];
            for b in 0..n {
                let v = param(b);
                let (m, f) = row.at(&basis[b]);
                if !self.lines.is_empty() {
                    let w = flat_weights(&PatchWeights::tensor(basis[a], basis[b]));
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
                    r[0],
                    r[1],
                    r[2],
                ];
                let vals = [
                    1.0, t[0], t[1], t[2], gxa[0], gya[0], gxa[1], gya[1], gxa[2], gya[2],
                ];
                for (yb, &c) in yg.iter_mut().zip(&basis[b]) {
                    for (ye, g) in yb.iter_mut().zip(&gr) {
                        *ye += c * g;
                    }
                }
                for (yq, &c) in y.iter_mut().zip(&pairs[b]) {
                    for (ye, v) in yq.iter_mut().zip(&vals) {
                        *ye += c * v;
                    }
                }
            }
            if with_jacobian {
                for i in 0..12 {
                    let (ui, vi) = TENSOR_INDEX[i];
                    let (c, yb) = (basis[a][ui], &yg[vi]);
                    s.g_geo[i][0] += c * yb[0];
                    s.g_geo[i][1] += c * yb[1];
                    for ch in 0..3 {
                        s.g_col[i][ch] += c * yb[2 + ch];
                    }
                }
                for (zk, &(p, q)) in z.iter_mut().zip(&Z_PAIRS.0) {
                    let c = pairs[a][p];
                    for (ze, ye) in zk.iter_mut().zip(&y[q]) {
                        *ze += c * ye;
                    }
                }
            }
        }
        if self.has_outline(p) {
            let c = self.outline_terms(&geo, p, Some(&mut s));
            s.extra_cost += c;
        }
        if with_jacobian {
            for i in 0..12 {
                for j in i..12 {
                    s.acc[i][j] = z[Z_PAIRS.1[i][j]];
                }
            }
        }
        Some(s)
    }

    /// The data cost `Σ|r|²` of patch `p` (with the `E''` and outline terms', as in
    /// [`Self::patch_sums`], which it equals bit for bit), or `None` if the patch folds at
    /// a sample: the energy without the sums its Gauss–Newton block needs, sampling only
    /// the image's values.
    pub(super) fn patch_cost(&self, q: &[CornerData; 4], p: usize) -> Option<f64> {
        if !self.lines.is_empty() {
            return self.patch_sums(q, p, false).map(|s| s.cost + s.extra_cost);
        }
        let n = self.samples[p];
        let (geo, col) = corner_values(q);
        if self.folds(&geo, p) {
            return None;
        }
        let param = |k: usize| (k as f64 + 0.5) / n as f64;
        let basis: Vec<[f64; 4]> = (0..n).map(|k| hermite::basis(param(k))).collect();
        let mut cost = 0.0;
        for ba in &basis {
            let row = RowCubics::new(&geo, &col, ba);
            for bb in &basis {
                let (m, f) = row.at(bb);
                let val = self.image.value(m);
                let r = [val.x - f[0], val.y - f[1], val.z - f[2]];
                cost += r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            }
        }
        if self.has_outline(p) {
            cost += self.outline_terms(&geo, p, None);
        }
        Some(cost)
    }

    /// The Gauss–Newton gradient of one patch in `q` space (60 corner scalars: 15 per
    /// corner, `[P DU DV C CU CV]`, [`q_geo`], [`q_col`]), from its sums.
    pub(super) fn q_gradient(s: &PatchSums) -> [f64; 60] {
        let mut g = [0.0; 60];
        for i in 0..12 {
            for d in 0..2 {
                g[q_geo(i, d)] = s.g_geo[i][d];
            }
            for c in 0..3 {
                g[q_col(i, c)] = -s.g_col[i][c];
            }
        }
        if !s.extra_h.is_empty() {
            for a in 0..24 {
                g[q_geo(a / 2, a % 2)] += s.extra_g[a];
            }
        }
        g
    }

    /// Row `r` of the patch's Gauss–Newton matrix in `q` space (symmetric, 60 × 60), from
    /// its sums: with weights `w_i` (`acc` holds `Σ w_i w_j·[1, T, G]`),
    /// `geo(i,d)·geo(j,e)` is `Σ w_i w_j T_de`, `geo(i,d)·col(j,c)` is `−Σ w_i w_j G_cd`
    /// (`∂r_c/∂geo(i,d) = w_i G_cd`, `∂r_c/∂col(j,c) = −w_j`), `col(i,c)·col(j,c)` is
    /// `Σ w_i w_j`, other channels 0; the `E''` term's block added to the geometry. One row
    /// at a time, so that no 60 × 60 matrix is made per patch.
    pub(super) fn q_row(s: &PatchSums, r: usize, row: &mut [f64; 60]) {
        row.fill(0.0);
        let (k, o) = (r / 15, r % 15);
        let acc = |i: usize, j: usize| &s.acc[i.min(j)][i.max(j)];
        if o < 6 {
            let (i, d) = (3 * k + o / 2, o % 2);
            for j in 0..12 {
                let a = acc(i, j);
                for e in 0..2 {
                    row[q_geo(j, e)] = a[1 + d + e];
                }
                for c in 0..3 {
                    row[q_col(j, c)] = -a[4 + 2 * c + d];
                }
            }
            if !s.extra_h.is_empty() {
                let a = 2 * i + d;
                for b in 0..24 {
                    row[q_geo(b / 2, b % 2)] += s.extra_h[a * 24 + b];
                }
            }
        } else {
            let (i, c) = (3 * k + (o - 6) / 3, (o - 6) % 3);
            for j in 0..12 {
                let a = acc(i, j);
                for d in 0..2 {
                    row[q_geo(j, d)] = -a[4 + 2 * c + d];
                }
                row[q_col(j, c)] = a[0];
            }
        }
    }

    /// `Σ` data cost over patches (in patch order: deterministic), or `None` on a fold.
    pub(super) fn data_cost(&self, corners: &[([CornerData; 4], [usize; 4])]) -> Option<f64> {
        let costs: Option<Vec<f64>> = corners
            .par_iter()
            .enumerate()
            .map(|(p, (q, _))| self.patch_cost(q, p))
            .collect();
        costs.map(|c| 0.5 * self.data_weight * c.iter().sum::<f64>())
    }
}

#[cfg(test)]
impl Energy<'_> {
    /// `(data cost by [`Self::patch_cost`], the same by [`Self::patch_sums`])` at `x`, for
    /// the test that they are equal bit for bit.
    pub(crate) fn data_costs_both_ways(&self, x: &[f64]) -> (Option<f64>, Option<f64>) {
        let corners = self.all_corners(x);
        let by_sums: Option<Vec<f64>> = corners
            .iter()
            .enumerate()
            .map(|(p, (q, _))| self.patch_sums(q, p, false).map(|s| s.cost + s.extra_cost))
            .collect();
        (
            self.data_cost(&corners),
            by_sums.map(|c| 0.5 * self.data_weight * c.iter().sum::<f64>()),
        )
    }
}

/// The `q`-space index of coordinate `d` of geometry weight `i` (`P`, `DU`, `DV` of corner
/// `i / 3`): 15 scalars a corner, geometry first.
#[inline]
pub(super) fn q_geo(i: usize, d: usize) -> usize {
    15 * (i / 3) + 2 * (i % 3) + d
}

/// The `q`-space index of channel `c` of colour weight `i` (`C`, `CU`, `CV` of corner
/// `i / 3`).
#[inline]
pub(super) fn q_col(i: usize, c: usize) -> usize {
    15 * (i / 3) + 6 + 3 * (i % 3) + c
}

/// A patch's corner data values grouped per weight index `3k + g` ([`flat_weights`]):
/// the geometry (`P`, `DU`, `DV` of corner `k`) and the colour (`C`, `CU`, `CV`).
fn corner_values(q: &[CornerData; 4]) -> ([DVec2; 12], [[f64; 3]; 12]) {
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
    (geo, col)
}

/// The patch's position and colour along one row of samples `u = u_a`, as cubics in `v`:
/// `m(u_a, v) = Σᵢ U_{αᵢ}(u_a) V_{βᵢ}(v)·geoᵢ = Σ_β V_β(v)·G_β` with
/// `G_β = Σ_{i: βᵢ = β} U_{αᵢ}(u_a)·geoᵢ` (paper Eqs. 1–3: every Hermite weight is a
/// product of a `u`- and a `v`-basis function, [`TENSOR_INDEX`]), likewise the colour
/// `f`; a sample then costs 4 terms instead of 12.
struct RowCubics {
    geo: [DVec2; 4],
    col: [[f64; 3]; 4],
}

impl RowCubics {
    /// The row's cubics from the corner values ([`corner_values`]) and the `u`-basis
    /// `[h00, h01, h10, h11]` at `u_a`.
    #[inline]
    fn new(geo: &[DVec2; 12], col: &[[f64; 3]; 12], bu: &[f64; 4]) -> Self {
        let mut row = Self {
            geo: [DVec2::ZERO; 4],
            col: [[0.0; 3]; 4],
        };
        for i in 0..12 {
            let (a, b) = TENSOR_INDEX[i];
            row.geo[b] += geo[i] * bu[a];
            for ch in 0..3 {
                row.col[b][ch] += col[i][ch] * bu[a];
            }
        }
        row
    }

    /// Position `m` and colour `f` at the sample whose `v`-basis is `bv`.
    #[inline]
    fn at(&self, bv: &[f64; 4]) -> (DVec2, [f64; 3]) {
        let mut m = DVec2::ZERO;
        let mut f = [0.0f64; 3];
        for b in 0..4 {
            m += self.geo[b] * bv[b];
            for ch in 0..3 {
                f[ch] += self.col[b][ch] * bv[b];
            }
        }
        (m, f)
    }
}

/// The `u`- and `v`-basis indices `(α, β)` of weight `3k + g` ([`flat_weights`]; basis
/// `[h00, h01, h10, h11]`, corner `k = a + 2b`): `P` is `h0a(u)·h0b(v)`, `DU` is
/// `h1a(u)·h0b(v)`, `DV` is `h0a(u)·h1b(v)` ([`PatchWeights::tensor`]).
pub(super) const TENSOR_INDEX: [(usize, usize); 12] = {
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

/// How many `(u-pair, v-pair)` products of [`PAIR`] indices the weight pairs `(i, j)`,
/// `i ≤ j`, of a patch use: 67 of the 10 × 10 (no weight is `U_{2|3}·V_{2|3}`, a twist).
const Z_COUNT: usize = 67;

/// The `(u-pair, v-pair)` products that weight pairs use, in first-use order, and for each
/// `(i, j)`, `i ≤ j`, the index of its own (`(PAIR[α_i][α_j], PAIR[β_i][β_j])`,
/// [`TENSOR_INDEX`]).
const Z_PAIRS: ([(usize, usize); Z_COUNT], [[usize; 12]; 12]) = {
    let mut list = [(0, 0); Z_COUNT];
    let mut index = [[0; 12]; 12];
    let mut n = 0;
    let mut i = 0;
    while i < 12 {
        let mut j = i;
        while j < 12 {
            let (ui, vi) = TENSOR_INDEX[i];
            let (uj, vj) = TENSOR_INDEX[j];
            let pq = (PAIR[ui][uj], PAIR[vi][vj]);
            let mut k = 0;
            while k < n && (list[k].0 != pq.0 || list[k].1 != pq.1) {
                k += 1;
            }
            if k == n {
                list[n] = pq;
                n += 1;
            }
            index[i][j] = k;
            j += 1;
        }
        i += 1;
    }
    assert!(n == Z_COUNT, "Z_COUNT is the number of products used");
    (list, index)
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
