//! A generic sparse Levenberg–Marquardt solver for nonlinear least squares.
//!
//! Minimises `F(x) = ½‖r(x)‖²` with damped Gauss–Newton steps
//! `(JᵀJ + μD) h = −Jᵀr` solved by sparse Cholesky (faer; symbolic analysis once
//! per solve, or once for solves of one pattern in a [`Workspace`], numeric
//! refactorisation per iteration). It knows nothing of meshes.
//!
//! Three ways to state a problem:
//! - [`NormalProblem`]: the problem fills `JᵀJ` (a [`BlockSymMatrix`] with a fixed
//!   [`BlockPattern`], upper blocks) and `Jᵀr` itself, without materialising `J`;
//! - [`ResidualBlocks`] + [`SparseLeastSquares`]: residual blocks over parameter
//!   blocks, block-sparse Jacobian, parallel and deterministic evaluation;
//! - [`DenseProblem`] + [`DenseLeastSquares`]: residuals and a dense Jacobian, for
//!   small problems.
//!
//! Determinism: a solve gives bit-identical results whatever the size of rayon's
//! pool and whatever `linear_solver_threads`, as long as the problem's own
//! accumulation is order-fixed (the adapters here are): the multifrontal Cholesky
//! runs independent subtrees in parallel but computes every front by the same
//! sequential operations.
//!
//! ```
//! use ogm_solve::{DenseLeastSquares, DenseProblem, LevenbergMarquardt};
//! /// Fit y = a·exp(b·t) to three exact points.
//! struct Exp;
//! impl DenseProblem for Exp {
//!     fn num_params(&self) -> usize { 2 }
//!     fn num_residuals(&self) -> usize { 3 }
//!     fn residuals(&mut self, x: &[f64], r: &mut [f64]) -> bool {
//!         for (i, ri) in r.iter_mut().enumerate() {
//!             let t = i as f64;
//!             *ri = x[0] * (x[1] * t).exp() - 2.0 * (0.5 * t).exp();
//!         }
//!         true
//!     }
//!     fn jacobian(&mut self, x: &[f64], j: &mut [f64]) -> bool {
//!         for i in 0..3 {
//!             let t = i as f64;
//!             j[i] = (x[1] * t).exp();
//!             j[i + 3] = x[0] * t * (x[1] * t).exp();
//!         }
//!         true
//!     }
//! }
//! let mut problem = DenseLeastSquares::new(Exp).unwrap();
//! let mut x = [1.0, 0.0];
//! let report = LevenbergMarquardt::default().solve(&mut problem, &mut x).unwrap();
//! assert!(report.termination.converged());
//! assert!((x[0] - 2.0).abs() < 1e-9 && (x[1] - 0.5).abs() < 1e-9);
//! ```

mod cholesky;
mod dense;
mod error;
mod lm;
mod matrix;
mod multifrontal;
mod options;
mod ordering;
mod pattern;
mod problem;
mod sparse;

pub use crate::cholesky::SparseCholesky;
pub use crate::dense::{DenseLeastSquares, DenseProblem};
pub use crate::error::SolveError;
pub use crate::lm::{LevenbergMarquardt, Workspace};
pub use crate::matrix::{BlockColumnMut, BlockSymMatrix};
pub use crate::options::{Iteration, Options, Report, Termination};
pub use crate::pattern::BlockPattern;
pub use crate::problem::NormalProblem;
pub use crate::sparse::{ResidualBlocks, SparseLeastSquares};
