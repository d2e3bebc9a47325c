//! The outline term of one patch: its border edges held on the object's outline.

use glam::DVec2;
use ogm_geom::PatchWeights;

use super::data::PatchSums;
use super::{flat_weights, Energy};

impl Energy<'_> {
    /// The border edges of patch `p` (the sides of the mesh it lies on) as `(u, v)` of each
    /// of their `n` samples: `n = samples[p]` per edge, at the cell centres `(k + ½)/n`.
    pub(super) fn outline_params(&self, p: usize) -> Vec<(f64, f64)> {
        let (cols, rows) = (self.layout.cols, self.layout.rows);
        let (c, r) = (p % cols, p / cols);
        let n = self.samples[p];
        let mut out = Vec::new();
        let param = |k: usize| (k as f64 + 0.5) / n as f64;
        for (on, fixed, along_u) in [
            (r == 0, 0.0, true),
            (r + 1 == rows, 1.0, true),
            (c == 0, 0.0, false),
            (c + 1 == cols, 1.0, false),
        ] {
            if on {
                out.extend((0..n).map(|k| match along_u {
                    true => (param(k), fixed),
                    false => (fixed, param(k)),
                }));
            }
        }
        out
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
