//! The low-level problem trait: the problem builds the normal equations itself.

use crate::{BlockPattern, BlockSymMatrix};

/// A nonlinear least-squares problem `min F(x) = ½‖r(x)‖²` that assembles its own
/// normal equations (Gauss–Newton model `JᵀJ`, gradient `Jᵀr`).
///
/// This is the path for problems that can build `JᵀJ` without materialising `J`
/// (the gradient-mesh fit). For problems that give residuals and a Jacobian, see
/// [`DenseLeastSquares`](crate::DenseLeastSquares) and
/// [`SparseLeastSquares`](crate::SparseLeastSquares).
///
/// Contract: [`cost`](Self::cost) and [`normal_equations`](Self::normal_equations)
/// must compute `F` from the very same residuals (same samples, same weights), so that
/// the cost a step is judged by equals the cost the next model is built at.
pub trait NormalProblem {
    /// The block pattern of `JᵀJ`; fixed for the whole solve (read once per solve).
    fn pattern(&self) -> &BlockPattern;

    /// `F(x) = ½ Σ rᵢ(x)²`, or `None` if `x` is not admissible (e.g. the mesh
    /// folds): the solver then rejects the step and raises the damping.
    fn cost(&mut self, x: &[f64]) -> Option<f64>;

    /// Adds `JᵀJ` into `jtj` and `Jᵀr` into `jtr` at `x` (both are zero on entry)
    /// and returns `F(x)` computed from the same residuals, or `None` if `x` is not
    /// admissible. `jtj` follows the storage convention of [`BlockSymMatrix`].
    fn normal_equations(
        &mut self,
        x: &[f64],
        jtj: &mut BlockSymMatrix,
        jtr: &mut [f64],
    ) -> Option<f64>;

    /// Shortens, in place, a trial step `h` from `x` that the problem cannot take whole
    /// (e.g. one that would leave its admissible set in a few places), and returns whether
    /// it changed `h`. The solver judges a changed step by its own quadratic model,
    /// `L(0) − L(h) = −hᵀJᵀr − ½hᵀJᵀJh`, and still evaluates `x + h` (its
    /// [`cost`](Self::cost), or its normal equations with
    /// [`Options::normal_equations_on_trial`](crate::Options::normal_equations_on_trial)).
    /// The default leaves every step whole.
    fn limit_step(&mut self, x: &[f64], h: &mut [f64]) -> bool {
        let _ = (x, h);
        false
    }
}
