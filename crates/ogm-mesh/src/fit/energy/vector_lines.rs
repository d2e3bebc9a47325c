//! The vector-line term `E''` (paper Eq. 6) at one data sample.

use glam::DVec2;
use ogm_geom::PatchWeights;

use super::data::PatchSums;
use super::{flat_weights, Energy};

impl Energy<'_> {
    /// The `E''` term (Eq. 6) at one sample: for each family, the residual
    /// `r = √(β')·√w(m)·⟨∂m/∂u, ⊥V(m)⟩` (`∂m/∂v` for `v` lines), with its gradient in the
    /// corner geometry: `√β'·[√w·w'_i·⊥V + ⟨∂m/∂u, ⊥V⟩·w_i·∇√w]` (the line direction is
    /// constant along a segment; `√w` moves with `m`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn line_terms(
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
            s.extra_cost += r * r;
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
                s.extra_g[a] += g[a] * r;
                for b in 0..24 {
                    s.extra_h[a * 24 + b] += g[a] * g[b];
                }
            }
        }
    }
}
