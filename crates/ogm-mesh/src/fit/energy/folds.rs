//! The fold guard: a patch is inadmissible where `det[∂m/∂u ∂m/∂v] ≤ 0` at a point of a
//! fixed grid that was healthy in the level's starting mesh; trial steps that would fold a
//! patch are shortened point by point instead of rejected whole.

use glam::DVec2;
use ogm_geom::hermite;
use rayon::prelude::*;

use super::data::TENSOR_INDEX;
use super::Energy;
use crate::GradientMesh;

/// Intervals of the fixed grid (per patch side, corners included) on which the fold guard
/// checks `det[∂m/∂u ∂m/∂v] > 0`.
const FOLD_GRID: usize = 12;

/// Per patch (row-major), the fold-grid points where `mesh` is already degenerate or
/// folded — e.g. at a corner splitting a smooth boundary, where the two sides' tangents
/// are parallel: the guard rejects only steps that *flip* a healthy Jacobian's sign.
pub(super) fn exemptions(mesh: &GradientMesh) -> Vec<Vec<bool>> {
    let cols = mesh.cols();
    let rows = mesh.rows();
    (0..cols * rows)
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
        .collect()
}

/// The Hermite basis `[h00, h01, h10, h11]` and its derivative at the fold grid's
/// parameters `k / FOLD_GRID` (the same along `u` and `v`).
pub(super) fn fold_basis() -> Vec<[[f64; 4]; 2]> {
    (0..=FOLD_GRID)
        .map(|k| {
            let t = k as f64 / FOLD_GRID as f64;
            [hermite::basis(t), hermite::basis_deriv(t)]
        })
        .collect()
}

impl Energy<'_> {
    /// Whether patch `p` with corner geometry `geo` (the 12 `P`, `DU`, `DV` of its corners)
    /// folds: `det[∂m/∂u ∂m/∂v] ≤ 0` at a point of the fold grid that is not exempt. The
    /// grid is the same at every level, so a mesh admissible at a coarse level stays
    /// admissible at the next.
    ///
    /// Evaluated separably, as the data term is: along a grid row `u = u_a` the derivatives
    /// are cubics in `v`, `∂m/∂u = Σ_β V_β(v)·Σ_{i: βᵢ = β} U'_{αᵢ}(u_a)·geoᵢ` and
    /// `∂m/∂v = Σ_β V'_β(v)·Σ_{i: βᵢ = β} U_{αᵢ}(u_a)·geoᵢ` ([`TENSOR_INDEX`]), so a grid
    /// point costs 8 terms instead of 24.
    pub(super) fn folds(&self, geo: &[DVec2; 12], p: usize) -> bool {
        const N: usize = FOLD_GRID + 1;
        let exempt = &self.exempt[p];
        for a in 0..N {
            let row = &exempt[a * N..(a + 1) * N];
            if row.iter().all(|&e| e) {
                continue;
            }
            let [bu, du] = &self.fold_basis[a];
            let (mut gu, mut gv) = ([DVec2::ZERO; 4], [DVec2::ZERO; 4]);
            for i in 0..12 {
                let (al, be) = TENSOR_INDEX[i];
                gu[be] += geo[i] * du[al];
                gv[be] += geo[i] * bu[al];
            }
            for (b, &free) in row.iter().enumerate() {
                if free {
                    continue;
                }
                let [bv, dv] = &self.fold_basis[b];
                let (mut mu, mut mv) = (DVec2::ZERO, DVec2::ZERO);
                for k in 0..4 {
                    mu += gu[k] * bv[k];
                    mv += gv[k] * dv[k];
                }
                // Not `det > 0` (NaN counts as folded).
                if mu.perp_dot(mv).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return true;
                }
            }
        }
        false
    }

    /// Shortens the step of the points of every patch the step would fold (and of every
    /// border point it would push past a neighbour), halving their part of `h` until the
    /// trial mesh is admissible: one patch near a tight spot then no longer blocks the
    /// step of all the others (`docs/fit.md`, Folds).
    pub(super) fn shorten_step(&self, x: &[f64], h: &mut [f64]) -> bool {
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
}
