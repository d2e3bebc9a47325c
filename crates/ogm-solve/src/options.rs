//! Solver options and the per-iteration observer record.

use crate::SolveError;

/// Options of the Levenberg–Marquardt solver.
///
/// Convergence tests (as in MINPACK's `lmder`, Moré 1978):
/// - cost: an accepted step with relative actual **and** predicted decrease of `F`
///   both `<= cost_tolerance`;
/// - step: `‖D^½ h‖ <= step_tolerance · (‖D^½ x‖ + step_tolerance)`, with `D` the
///   Marquardt scaling, on any computed step;
/// - gradient: `max_j |gⱼ| / (‖Jⱼ‖·‖r‖) <= gradient_tolerance` (the cosine between
///   the residual and each Jacobian column, scale invariant).
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Maximum number of iterations (trial steps, accepted or not).
    pub max_iterations: usize,
    /// Relative cost-decrease tolerance.
    pub cost_tolerance: f64,
    /// Relative step tolerance.
    pub step_tolerance: f64,
    /// Gradient cosine tolerance.
    pub gradient_tolerance: f64,
    /// Initial damping `μ₀` (relative to the Marquardt scaling `D = diag(JᵀJ)`).
    pub initial_damping: f64,
    /// Damping above which the solve stops with [`Termination::NumericalFailure`].
    pub max_damping: f64,
    /// Lower clamp of the scaling `D`, so that columns with no curvature still damp.
    pub min_scaling: f64,
    /// Threads for the sparse Cholesky (1: sequential; 0: rayon's pool; `t`: `t`
    /// threads over independent subtrees; results are bit-identical for all).
    pub linear_solver_threads: usize,
    /// Keep the largest `diag(JᵀJ)` seen so far as scaling (Moré's choice, robust
    /// on badly scaled problems) instead of the current one.
    pub monotone_scaling: bool,
    /// Judge each trial point by the normal equations built there (their `F`) instead of
    /// by [`cost`](crate::NormalProblem::cost) first and the normal equations after
    /// acceptance: one evaluation of the problem per accepted step instead of two, at the
    /// price of a build (rather than a cost) per rejected one — worth it where builds cost
    /// little more than costs and most steps are accepted. The last iteration's trial is
    /// still judged by its cost (no step follows it). Off by default.
    pub normal_equations_on_trial: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            cost_tolerance: 1e-12,
            step_tolerance: 1e-12,
            gradient_tolerance: 1e-12,
            initial_damping: 1e-3,
            max_damping: 1e32,
            min_scaling: 1e-12,
            linear_solver_threads: 1,
            monotone_scaling: true,
            normal_equations_on_trial: false,
        }
    }
}

impl Options {
    pub(crate) fn validate(&self) -> Result<(), SolveError> {
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        if !nonneg(self.cost_tolerance)
            || !nonneg(self.step_tolerance)
            || !nonneg(self.gradient_tolerance)
        {
            return Err(SolveError::InvalidOptions(
                "tolerances must be finite and >= 0",
            ));
        }
        if !(self.initial_damping > 0.0 && self.initial_damping.is_finite()) {
            return Err(SolveError::InvalidOptions(
                "initial_damping must be finite and > 0",
            ));
        }
        if self.max_damping.is_nan() || self.max_damping <= self.initial_damping {
            return Err(SolveError::InvalidOptions(
                "max_damping must exceed initial_damping",
            ));
        }
        if !(self.min_scaling > 0.0 && self.min_scaling.is_finite()) {
            return Err(SolveError::InvalidOptions(
                "min_scaling must be finite and > 0",
            ));
        }
        Ok(())
    }
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// Relative decrease of the cost below `cost_tolerance`.
    ConvergedCost,
    /// Step below `step_tolerance`.
    ConvergedStep,
    /// Gradient cosine below `gradient_tolerance` (includes a zero cost).
    ConvergedGradient,
    /// `max_iterations` reached.
    IterationLimit,
    /// The damping exceeded `max_damping`, or the problem's normal equations became
    /// non-finite or invalid at an accepted point.
    NumericalFailure,
    /// The observer asked to stop.
    UserStop,
}

impl Termination {
    /// Whether this is one of the three convergence criteria.
    pub fn converged(self) -> bool {
        matches!(
            self,
            Self::ConvergedCost | Self::ConvergedStep | Self::ConvergedGradient
        )
    }
}

/// What the observer sees after each iteration (trial step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    /// Iteration number, from 0.
    pub iteration: usize,
    /// Current cost `F` (after the step if it was accepted).
    pub cost: f64,
    /// Damping `μ` used for this step.
    pub damping: f64,
    /// Whether the step was accepted.
    pub accepted: bool,
    /// Trial cost; `None` if the point was invalid or the factorisation failed.
    pub trial_cost: Option<f64>,
    /// Scaled norm `‖D^½ h‖` of the computed step, before any
    /// [`limit_step`](crate::NormalProblem::limit_step) shortening (the step test judges
    /// this one); 0 if the factorisation failed.
    pub step_norm: f64,
    /// Gain ratio `ρ = (F(x) − F(x+h)) / (L(0) − L(h))` of the step taken (after any
    /// shortening); `None` if no trial cost was computed.
    pub gain_ratio: Option<f64>,
}

/// What the solver reports at the end.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Why it stopped.
    pub termination: Termination,
    /// Iterations (trial steps) taken.
    pub iterations: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Calls to [`NormalProblem::cost`](crate::NormalProblem::cost).
    pub cost_evaluations: usize,
    /// Calls to [`NormalProblem::normal_equations`](crate::NormalProblem::normal_equations).
    pub normal_evaluations: usize,
    /// Failed (not positive definite) factorisations.
    pub factorization_failures: usize,
    /// Cost at the start.
    pub initial_cost: f64,
    /// Cost at the returned parameters (`<= initial_cost`).
    pub final_cost: f64,
    /// Current cost after each iteration (starts with the initial cost).
    pub cost_history: Vec<f64>,
}
