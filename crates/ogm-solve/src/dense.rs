//! Convenience path for small problems: residuals and a dense Jacobian.

use crate::{BlockPattern, BlockSymMatrix, NormalProblem, SolveError};

/// A least-squares problem given by its residual vector and dense Jacobian.
pub trait DenseProblem {
    /// Number of parameters `n`.
    fn num_params(&self) -> usize;
    /// Number of residuals `m`.
    fn num_residuals(&self) -> usize;
    /// Writes `r(x)` (length `m`); returns `false` if `x` is not admissible.
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) -> bool;
    /// Writes the Jacobian column-major, `jac[i + m·j] = ∂rᵢ/∂xⱼ`; returns `false`
    /// if `x` is not admissible.
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) -> bool;
}

/// Adapts a [`DenseProblem`] to [`NormalProblem`]: one dense `n × n` block,
/// `JᵀJ` and `Jᵀr` formed by column dot products, `F = ½ Σ rᵢ²`.
#[derive(Debug, Clone)]
pub struct DenseLeastSquares<P> {
    problem: P,
    pattern: BlockPattern,
    r: Vec<f64>,
    jac: Vec<f64>,
}

impl<P: DenseProblem> DenseLeastSquares<P> {
    /// Wraps the problem.
    pub fn new(problem: P) -> Result<Self, SolveError> {
        let (n, m) = (problem.num_params(), problem.num_residuals());
        Ok(Self {
            pattern: BlockPattern::dense(n)?,
            r: vec![0.0; m],
            jac: vec![0.0; m * n],
            problem,
        })
    }

    /// The wrapped problem.
    pub fn problem(&self) -> &P {
        &self.problem
    }

    /// Unwraps the problem.
    pub fn into_inner(self) -> P {
        self.problem
    }
}

impl<P: DenseProblem> NormalProblem for DenseLeastSquares<P> {
    fn pattern(&self) -> &BlockPattern {
        &self.pattern
    }

    fn cost(&mut self, x: &[f64]) -> Option<f64> {
        self.problem
            .residuals(x, &mut self.r)
            .then(|| half_squared_norm(&self.r))
    }

    fn normal_equations(
        &mut self,
        x: &[f64],
        jtj: &mut BlockSymMatrix,
        jtr: &mut [f64],
    ) -> Option<f64> {
        if !self.problem.residuals(x, &mut self.r) || !self.problem.jacobian(x, &mut self.jac) {
            return None;
        }
        let m = self.r.len();
        let n = jtr.len();
        let blk = jtj.block_mut(0, 0)?;
        for c in 0..n {
            let jc = &self.jac[c * m..(c + 1) * m];
            for r in 0..=c {
                blk[r + c * n] = dot(&self.jac[r * m..(r + 1) * m], jc);
            }
            jtr[c] = dot(jc, &self.r);
        }
        Some(half_squared_norm(&self.r))
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(crate) fn half_squared_norm(r: &[f64]) -> f64 {
    0.5 * dot(r, r)
}
