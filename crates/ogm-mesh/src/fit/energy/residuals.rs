//! Every residual of the energy as a vector (data, vector lines, outline, smoothness), for the
//! tests' finite-difference checks of the analytic Gauss–Newton system.

use glam::DVec2;
use ogm_geom::PatchWeights;

use super::Energy;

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
        // The outline term, at each border sample.
        for p in 0..self.layout.cols * self.layout.rows {
            if !self.has_outline(p) {
                continue;
            }
            let geo = self.patch_geometry(x, p);
            let so = (self.data_weight * self.outline_weight).sqrt();
            for (u, v) in self.outline_params(p) {
                let w = PatchWeights::value(u, v);
                let mut m = DVec2::ZERO;
                for k in 0..4 {
                    m += geo[3 * k] * w.p[k] + geo[3 * k + 1] * w.du[k] + geo[3 * k + 2] * w.dv[k];
                }
                let field = self.outline.expect("has_outline");
                out.push(so * field.sample(m).0);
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
