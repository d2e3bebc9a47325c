//! The outline term of one patch: its border edges held on the object's outline.

use glam::DVec2;
use ogm_geom::PatchWeights;

use super::data::PatchSums;
use super::{flat_weights, Energy};

/// The sides of the mesh that patch `p` of a `cols × rows` grid lies on: `[top, bottom,
/// left, right]` (`v = 0`, `v = 1`, `u = 0`, `u = 1`).
pub(super) fn border_sides(cols: usize, rows: usize, p: usize) -> [bool; 4] {
    let (c, r) = (p % cols, p / cols);
    [r == 0, r + 1 == rows, c == 0, c + 1 == cols]
}

impl Energy<'_> {
    /// The border edges of patch `p` ([`border_sides`], in that order) as `(u, v)` of each
    /// of their `n` samples: `n = samples[p]` per edge, at the cell centres `(k + ½)/n`.
    pub(super) fn outline_params(&self, p: usize) -> impl Iterator<Item = (f64, f64)> {
        let n = self.samples[p];
        let param = move |k: usize| (k as f64 + 0.5) / n as f64;
        let edges = [(0.0, true), (1.0, true), (0.0, false), (1.0, false)];
        edges
            .into_iter()
            .zip(border_sides(self.layout.cols, self.layout.rows, p))
            .filter(|&(_, on)| on)
            .flat_map(move |((fixed, along_u), _)| {
                (0..n).map(move |k| match along_u {
                    true => (param(k), fixed),
                    false => (fixed, param(k)),
                })
            })
    }

    /// The outline term of patch `p` (`docs/fit.md`, *The outline term*): at each sample of
    /// its border edges, `r = √w_o · d(m(u, v))` with `d` the signed distance to the outline
    /// ([`OutlineField`](crate::fit::outline::OutlineField)) and gradient in the corner
    /// geometry `√w_o · ∇d · w_i` (`w_i` the Hermite weights of `m`); `w_o = μ·N/(N_o·D²)`,
    /// so that with the data term's `1/N` the term is `½·μ·(1/N_o)·Σ (d/D)²` over the mesh's
    /// `N_o` border samples. Added to `s.extra_*`; the cost alone if `s` is `None`.
    pub(super) fn outline_terms(
        &self,
        geo: &[DVec2; 12],
        p: usize,
        mut s: Option<&mut PatchSums>,
    ) -> f64 {
        let Some(field) = self.outline else {
            return 0.0;
        };
        let sw = self.outline_weight.sqrt();
        let mut cost = 0.0;
        for (u, v) in self.outline_params(p) {
            let w = flat_weights(&PatchWeights::value(u, v));
            let m: DVec2 = (0..12).map(|i| geo[i] * w[i]).sum();
            let (d, grad) = field.sample(m);
            let r = sw * d;
            cost += r * r;
            let Some(s) = s.as_deref_mut() else {
                continue;
            };
            if s.extra_h.is_empty() {
                continue;
            }
            let mut g = [0.0; 24];
            for i in 0..12 {
                let gi = grad * (sw * w[i]);
                g[2 * i] = gi.x;
                g[2 * i + 1] = gi.y;
            }
            for a in 0..24 {
                if g[a] == 0.0 {
                    continue;
                }
                s.extra_g[a] += g[a] * r;
                for b in 0..24 {
                    s.extra_h[a * 24 + b] += g[a] * g[b];
                }
            }
        }
        cost
    }
}
