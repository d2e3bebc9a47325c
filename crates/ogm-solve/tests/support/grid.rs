//! A nonlinear 2-D grid problem with a planted solution (5-point stencil, 2 unknowns
//! per node), for the large sparse test and the scaling table.

#![allow(dead_code, unreachable_pub)]

use ogm_solve::ResidualBlocks;

/// `nx × ny` nodes; residual blocks: one data block per node, one edge block per
/// right and lower neighbour pair. Zero residual exactly at [`Grid::truth`].
#[derive(Debug, Clone)]
pub struct Grid {
    pub nx: usize,
    pub ny: usize,
    truth: Vec<f64>,
    edges: Vec<(usize, usize)>,
}

/// Data map `φ(u) = (u₀ + 0.1u₀³, u₁ + 0.1u₁³ + 0.2u₀)` (injective: triangular, increasing).
fn phi(u: &[f64]) -> [f64; 2] {
    [
        u[0] + 0.1 * u[0].powi(3),
        u[1] + 0.1 * u[1].powi(3) + 0.2 * u[0],
    ]
}

/// Edge map `ψ(d) = (d₀ + 0.1d₀², d₁ + 0.1d₀d₁)` of the difference `d = u_p − u_q`.
fn psi(d: [f64; 2]) -> [f64; 2] {
    [d[0] + 0.1 * d[0] * d[0], d[1] + 0.1 * d[0] * d[1]]
}

/// Deterministic pseudo-random value in `[-1, 1]` (SplitMix64 of `i`).
pub fn noise(i: u64) -> f64 {
    let mut z = i.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

impl Grid {
    /// The grid with `nx × ny` nodes (`2·nx·ny` unknowns).
    pub fn new(nx: usize, ny: usize) -> Self {
        let mut truth = Vec::with_capacity(2 * nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let (fi, fj) = (i as f64, j as f64);
                truth.push(1.0 + 0.5 * (0.1 * fi + 0.2 * fj).sin());
                truth.push((0.05 * fi - 0.15 * fj).cos());
            }
        }
        let mut edges = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let p = i + nx * j;
                if i + 1 < nx {
                    edges.push((p, p + 1));
                }
                if j + 1 < ny {
                    edges.push((p, p + nx));
                }
            }
        }
        Self {
            nx,
            ny,
            truth,
            edges,
        }
    }

    /// The planted solution.
    pub fn truth(&self) -> &[f64] {
        &self.truth
    }

    /// The start: truth plus deterministic noise of amplitude 0.3.
    pub fn start(&self) -> Vec<f64> {
        self.truth
            .iter()
            .enumerate()
            .map(|(i, t)| t + 0.3 * noise(i as u64))
            .collect()
    }

    fn nodes(&self) -> usize {
        self.nx * self.ny
    }
}

impl ResidualBlocks for Grid {
    fn param_block_sizes(&self) -> Vec<usize> {
        vec![2; self.nodes()]
    }

    fn num_residual_blocks(&self) -> usize {
        self.nodes() + self.edges.len()
    }

    fn residual_block(&self, k: usize) -> (usize, Vec<usize>) {
        if k < self.nodes() {
            (2, vec![k])
        } else {
            let (p, q) = self.edges[k - self.nodes()];
            (2, vec![p, q])
        }
    }

    fn evaluate(&self, k: usize, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool {
        let t = &self.truth;
        if k < self.nodes() {
            let (a, b) = (phi(x), phi(&t[2 * k..2 * k + 2]));
            r[0] = a[0] - b[0];
            r[1] = a[1] - b[1];
            if let Some(j) = jac {
                // column-major 2×2: ∂φ/∂u
                j[0] = 1.0 + 0.3 * x[0] * x[0];
                j[1] = 0.2;
                j[2] = 0.0;
                j[3] = 1.0 + 0.3 * x[1] * x[1];
            }
        } else {
            let (p, q) = self.edges[k - self.nodes()];
            let d = [x[0] - x[2], x[1] - x[3]];
            let ds = [t[2 * p] - t[2 * q], t[2 * p + 1] - t[2 * q + 1]];
            let (a, b) = (psi(d), psi(ds));
            r[0] = a[0] - b[0];
            r[1] = a[1] - b[1];
            if let Some(j) = jac {
                // ∂ψ/∂d, then ∂/∂u_p = +∂ψ/∂d, ∂/∂u_q = −∂ψ/∂d (column-major 2×4)
                let jd = [1.0 + 0.2 * d[0], 0.1 * d[1], 0.0, 1.0 + 0.1 * d[0]];
                for c in 0..2 {
                    for rr in 0..2 {
                        j[rr + 2 * c] = jd[rr + 2 * c];
                        j[rr + 2 * (c + 2)] = -jd[rr + 2 * c];
                    }
                }
            }
        }
        r.iter().all(|v| v.is_finite())
    }
}
