//! A synthetic problem shaped like a gradient-mesh fit: a grid of control points with
//! 14 unknowns each, one residual block per patch reading its 4 corner points
//! (so `JᵀJ` has the 9-neighbour block stencil).

#![allow(dead_code, unreachable_pub)]

use ogm_solve::ResidualBlocks;

use super::grid::noise;

/// `patches × patches` patches, `(patches + 1)²` points of `UNKNOWNS` unknowns,
/// `samples` residuals per patch: `rₜ = sₜ + 0.1 sₜ² − yₜ`, `sₜ = Σ hₜc x_c`.
#[derive(Debug, Clone)]
pub struct MeshLike {
    pub patches: usize,
    pub samples: usize,
    weights: Vec<f64>,
    targets: Vec<f64>,
}

/// Unknowns per control point (position, tangents, scales, colour derivatives).
pub const UNKNOWNS: usize = 14;

impl MeshLike {
    pub fn new(patches: usize, samples: usize) -> Self {
        let nloc = 4 * UNKNOWNS;
        let weights = (0..samples * nloc)
            .map(|i| noise(i as u64) / nloc as f64)
            .collect();
        let targets = (0..patches * patches * samples)
            .map(|i| 0.5 * noise(1_000_000 + i as u64))
            .collect();
        Self {
            patches,
            samples,
            weights,
            targets,
        }
    }

    pub fn num_points(&self) -> usize {
        (self.patches + 1) * (self.patches + 1)
    }

    pub fn start(&self) -> Vec<f64> {
        (0..self.num_points() * UNKNOWNS)
            .map(|i| noise(7 + i as u64))
            .collect()
    }
}

impl ResidualBlocks for MeshLike {
    fn param_block_sizes(&self) -> Vec<usize> {
        vec![UNKNOWNS; self.num_points()]
    }

    fn num_residual_blocks(&self) -> usize {
        self.patches * self.patches
    }

    fn residual_block(&self, k: usize) -> (usize, Vec<usize>) {
        let (i, j) = (k % self.patches, k / self.patches);
        let w = self.patches + 1;
        let p = i + w * j;
        (self.samples, vec![p, p + 1, p + w, p + w + 1])
    }

    fn evaluate(&self, k: usize, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool {
        let m = self.samples;
        let n = x.len();
        let mut s = vec![0.0; m];
        for c in 0..n {
            for t in 0..m {
                s[t] += self.weights[t + m * c] * x[c];
            }
        }
        for t in 0..m {
            r[t] = s[t] + 0.1 * s[t] * s[t] - self.targets[k * m + t];
        }
        if let Some(j) = jac {
            for c in 0..n {
                for t in 0..m {
                    j[t + m * c] = self.weights[t + m * c] * (1.0 + 0.2 * s[t]);
                }
            }
        }
        true
    }
}
