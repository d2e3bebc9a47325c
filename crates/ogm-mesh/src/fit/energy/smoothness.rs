//! The smoothness term `λ·E_s` (paper Eq. 5, erratum 2): second-difference stencils of
//! the mesh geometry, precomputed as constant quadratic forms over patch pairs.

use ogm_geom::PatchWeights;
#[cfg(test)]
use rayon::prelude::*;

use super::{flat_weights, Energy};
use crate::fit::layout::CornerData;
#[cfg(test)]
use crate::fit::lin::Lin;

/// One smoothness residual: `Σ coef·m(patch, u, v)` over three parameter points.
#[derive(Clone, Copy, Debug)]
pub(super) struct Stencil {
    pub(super) taps: [(usize, f64, f64, f64); 3],
}

/// The smoothness stencils of a `cols × rows` mesh with `samples` data samples per patch
/// side: at a 4×4 grid of `(s, t)` per patch, the second differences along `u` and `v`
/// with `Δ = min(5/n, ½)` (module docs), continued into the neighbouring patch across
/// borders and skipped where they would leave the mesh.
pub(super) fn stencils(cols: usize, rows: usize, samples: &[usize]) -> Vec<Stencil> {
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
                    let right = shift(c, s + delta, cols).map(|(cc, ss)| (r * cols + cc, ss, t));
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
    stencils
}

/// The smoothness energy as a constant quadratic form in the corner geometry of patch
/// pairs: `(a, b, S_ab)` with `a ≤ b` and `S_ab = Σ_stencils W_a W_bᵀ`, where a stencil's
/// residual is `Σ_patch W_patch · q_geo(patch)` (12 weights, the same for x and y).
pub(super) fn smooth_forms(stencils: &[Stencil]) -> Vec<(usize, usize, [[f64; 12]; 12])> {
    let mut forms: std::collections::BTreeMap<(usize, usize), [[f64; 12]; 12]> = Default::default();
    for st in stencils {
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
    forms.into_iter().map(|((a, b), m)| (a, b, m)).collect()
}

impl Energy<'_> {
    /// The geometry of a stencil tap as `[Lin; 2]` over the unknowns.
    #[cfg(test)]
    pub(super) fn tap_point(q: &[CornerData; 4], u: f64, v: f64) -> [Vec<(usize, f64)>; 2] {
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
    pub(super) fn smooth_residuals(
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

    /// `F_smooth = ½·w_s·(Σ_a q_aᵀS_aa q_a + 2Σ_{a<b} q_aᵀS_ab q_b)` per coordinate
    /// (at least 0).
    pub(super) fn smooth_cost(&self, corners: &[([CornerData; 4], [usize; 4])]) -> f64 {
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
        // A sum of squares, evaluated as a quadratic form: on a mesh whose second
        // differences vanish (an even frame mesh) rounding can leave it a hair below zero,
        // which a solver rightly refuses as an energy; it is 0 there.
        (0.5 * self.smooth_weight * total).max(0.0)
    }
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
