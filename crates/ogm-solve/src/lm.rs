//! The Levenberg–Marquardt iteration.

use core::ops::ControlFlow;

use crate::{
    BlockSymMatrix, Iteration, NormalProblem, Options, Report, SolveError, SparseCholesky,
    Termination,
};

/// Levenberg–Marquardt solver for [`NormalProblem`]s.
///
/// Each iteration solves the damped normal equations
/// `(JᵀJ + μ·D) h = −Jᵀr` by sparse Cholesky, with Marquardt's scaling
/// `D = diag(JᵀJ)` (kept monotone as in Moré 1978 by default, clamped below by
/// `min_scaling`), and judges the step by the gain ratio
/// `ρ = (F(x) − F(x+h)) / (L(0) − L(h))`, with the model decrease
/// `L(0) − L(h) = −hᵀJᵀr − ½hᵀJᵀJh` (`= ½ hᵀ(μ D h − Jᵀr)` for the computed step).
/// Damping update (Nielsen 1999; Madsen, Nielsen & Tingleff 2004, Alg. 3.16):
/// accepted (`ρ > 0`): `μ ← μ·max(⅓, 1 − (2ρ − 1)³)`, `ν ← 2`; rejected:
/// `μ ← μ·ν`, `ν ← 2ν`. A rejected step is also one whose trial point is invalid
/// (`cost` returned `None` or a non-finite value) or whose factorisation is not
/// positive definite. A problem may shorten a step it cannot take whole
/// ([`NormalProblem::limit_step`]); the shortened step is judged by the same model,
/// evaluated as written.
///
/// Guarantees: the returned parameters have cost `<=` the starting cost and are
/// finite (a step is only taken when its cost is lower and finite); the step is
/// judged against the cost returned by the very
/// [`normal_equations`](NormalProblem::normal_equations) call that built the model.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LevenbergMarquardt {
    /// The options.
    pub options: Options,
}

impl LevenbergMarquardt {
    /// A solver with these options.
    pub fn new(options: Options) -> Self {
        Self { options }
    }

    /// Minimises the problem from `x`, overwriting `x` with the result.
    pub fn solve<P: NormalProblem + ?Sized>(
        &self,
        problem: &mut P,
        x: &mut [f64],
    ) -> Result<Report, SolveError> {
        self.solve_with_observer(problem, x, |_| ControlFlow::Continue(()))
    }

    /// Like [`solve`](Self::solve), calling `observer` after every iteration; it may
    /// return [`ControlFlow::Break`] to stop ([`Termination::UserStop`]).
    pub fn solve_with_observer<P, O>(
        &self,
        problem: &mut P,
        x: &mut [f64],
        observer: O,
    ) -> Result<Report, SolveError>
    where
        P: NormalProblem + ?Sized,
        O: FnMut(&Iteration) -> ControlFlow<()>,
    {
        self.solve_in(problem, x, &mut Workspace::default(), observer)
    }

    /// Like [`solve_with_observer`](Self::solve_with_observer), in `workspace`: a solve
    /// after one on a problem of the same [`BlockPattern`](crate::BlockPattern) (and the
    /// same `linear_solver_threads`) takes over its sparse Cholesky's symbolic analysis
    /// and its memory instead of making them anew. The results are the same bits.
    pub fn solve_in<P, O>(
        &self,
        problem: &mut P,
        x: &mut [f64],
        workspace: &mut Workspace,
        observer: O,
    ) -> Result<Report, SolveError>
    where
        P: NormalProblem + ?Sized,
        O: FnMut(&Iteration) -> ControlFlow<()>,
    {
        let opts = &self.options;
        opts.validate()?;
        let pattern = problem.pattern();
        let n = pattern.dim();
        if x.len() != n {
            return Err(SolveError::DimensionMismatch {
                expected: n,
                found: x.len(),
            });
        }
        if !all_finite(x) {
            return Err(SolveError::InvalidStart);
        }
        let threads = opts.linear_solver_threads;
        let mut held = match workspace.held.take() {
            Some(h) if h.threads == threads && h.a.pattern() == pattern => h,
            _ => Held {
                threads,
                chol: SparseCholesky::new(pattern, threads)?,
                a: BlockSymMatrix::zeros(pattern.clone()),
                trial: None,
            },
        };
        let report = self.iterate(problem, x, &mut held, observer);
        workspace.held = Some(held);
        report
    }

    /// The iteration of [`solve_in`](Self::solve_in), on `held`'s factorisation and
    /// matrices (of the problem's pattern).
    fn iterate<P, O>(
        &self,
        problem: &mut P,
        x: &mut [f64],
        held: &mut Held,
        mut observer: O,
    ) -> Result<Report, SolveError>
    where
        P: NormalProblem + ?Sized,
        O: FnMut(&Iteration) -> ControlFlow<()>,
    {
        let opts = &self.options;
        let n = x.len();
        let chol = &mut held.chol;
        let mut a = &mut held.a;
        a.set_zero();
        let mut g = vec![0.0; n];
        let mut report = Report {
            termination: Termination::IterationLimit,
            iterations: 0,
            accepted: 0,
            cost_evaluations: 0,
            normal_evaluations: 1,
            factorization_failures: 0,
            initial_cost: f64::NAN,
            final_cost: f64::NAN,
            cost_history: Vec::new(),
        };
        let mut f = build(problem, x, a, &mut g).ok_or(SolveError::InvalidStart)?;
        report.initial_cost = f;
        report.cost_history.push(f);
        let mut diag = a.diagonal();
        let mut scale = vec![0.0; n];
        update_scaling(&diag, &mut scale, opts, true);

        let mut mu = opts.initial_damping;
        let mut nu = 2.0_f64;
        let mut shift = vec![0.0; n];
        let mut h = vec![0.0; n];
        let mut x_new = vec![0.0; n];
        // The normal equations at the trial point (`normal_equations_on_trial`).
        let mut trial_eq = match opts.normal_equations_on_trial {
            true => {
                let pattern = a.pattern();
                let ta = held
                    .trial
                    .get_or_insert_with(|| BlockSymMatrix::zeros(pattern.clone()));
                Some((ta, vec![0.0; n]))
            }
            false => None,
        };

        for it in 0..opts.max_iterations {
            if gradient_cosine(&g, &diag, f) <= opts.gradient_tolerance {
                report.termination = Termination::ConvergedGradient;
                break;
            }
            for (sh, &s) in shift.iter_mut().zip(&scale) {
                *sh = mu * s;
            }
            let solved = chol.factor(a, &shift).is_ok() && {
                for (hj, gj) in h.iter_mut().zip(&g) {
                    *hj = -gj;
                }
                chol.solve_in_place(&mut h).is_ok() && all_finite(&h)
            };
            let mut info = Iteration {
                iteration: it,
                cost: f,
                damping: mu,
                accepted: false,
                trial_cost: None,
                step_norm: 0.0,
                gain_ratio: None,
            };
            let mut converged_cost = false;
            let mut failure = false;
            if solved {
                let step_norm = scaled_norm(&h, &scale);
                let x_norm = scaled_norm(x, &scale);
                info.step_norm = step_norm;
                if step_norm <= opts.step_tolerance * (x_norm + opts.step_tolerance) {
                    report.termination = Termination::ConvergedStep;
                    break;
                }
                // The model's decrease L(0) − L(h) = −gᵀh − ½ hᵀ(JᵀJ)h: evaluated as such for
                // a step the problem shortened, in closed form for the computed one.
                let predicted = if problem.limit_step(x, &mut h) {
                    a.mul_vec(&h, &mut x_new)?;
                    h.iter()
                        .zip(&g)
                        .zip(&x_new)
                        .map(|((&hj, &gj), &ahj)| -hj * (gj + 0.5 * ahj))
                        .sum::<f64>()
                } else {
                    // (JᵀJ + μD)h = −g gives L(0) − L(h) = ½ hᵀ(μ D h − g).
                    0.5 * h
                        .iter()
                        .zip(&shift)
                        .zip(&g)
                        .map(|((&hj, &sj), &gj)| hj * (sj * hj - gj))
                        .sum::<f64>()
                };
                for ((xn, &xj), &hj) in x_new.iter_mut().zip(x.iter()).zip(&h) {
                    *xn = xj + hj;
                }
                // Judged by its cost, or by the normal equations built there, which are
                // kept if the step is accepted (`normal_equations_on_trial`).
                let last = it + 1 == opts.max_iterations;
                let trial = match trial_eq.as_mut().filter(|_| !last) {
                    Some((ta, tg)) => {
                        ta.set_zero();
                        tg.fill(0.0);
                        report.normal_evaluations += 1;
                        build(problem, &x_new, ta, tg)
                    }
                    None => {
                        report.cost_evaluations += 1;
                        problem.cost(&x_new).filter(|c| c.is_finite())
                    }
                };
                info.trial_cost = trial;
                info.gain_ratio = trial.map(|ft| (f - ft) / predicted);
                if let Some(ft) = trial.filter(|&ft| ft < f && predicted > 0.0) {
                    let rho = (f - ft) / predicted;
                    let actual_rel = (f - ft) / f;
                    let predicted_rel = predicted / f;
                    x.copy_from_slice(&x_new);
                    report.accepted += 1;
                    info.accepted = true;
                    if it + 1 == opts.max_iterations {
                        // The last iteration: no step follows, so the normal equations at
                        // the new point would go unused (one build in ten at ten
                        // iterations); its cost is the trial's.
                        f = ft;
                        info.cost = f;
                        report.iterations += 1;
                        report.cost_history.push(f);
                        let stop = observer(&info).is_break();
                        if actual_rel <= opts.cost_tolerance && predicted_rel <= opts.cost_tolerance
                        {
                            report.termination = Termination::ConvergedCost;
                        } else if stop {
                            report.termination = Termination::UserStop;
                        }
                        break;
                    }
                    // (Not the last iteration: that one has ended above.)
                    let rebuilt = match trial_eq.as_mut() {
                        Some((ta, tg)) => {
                            std::mem::swap(&mut a, ta);
                            std::mem::swap(&mut g, tg);
                            Some(ft)
                        }
                        None => {
                            a.set_zero();
                            g.fill(0.0);
                            report.normal_evaluations += 1;
                            build(problem, x, a, &mut g)
                        }
                    };
                    match rebuilt {
                        Some(fr) => {
                            f = fr;
                            diag = a.diagonal();
                            update_scaling(&diag, &mut scale, opts, false);
                            mu *= (1.0 / 3.0_f64).max(1.0 - (2.0 * rho - 1.0).powi(3));
                            mu = mu.max(f64::MIN_POSITIVE);
                            nu = 2.0;
                            converged_cost = actual_rel <= opts.cost_tolerance
                                && predicted_rel <= opts.cost_tolerance;
                        }
                        None => {
                            // The problem accepted `x` in `cost` but not in
                            // `normal_equations`: keep the (lower-cost) point, stop.
                            f = ft;
                            failure = true;
                        }
                    }
                    info.cost = f;
                }
            } else {
                report.factorization_failures += 1;
            }
            if !info.accepted {
                mu *= nu;
                nu = (nu * 2.0).min(1e16);
                if mu > opts.max_damping {
                    failure = true;
                }
            }
            report.iterations += 1;
            report.cost_history.push(f);
            let stop = observer(&info).is_break();
            if failure {
                report.termination = Termination::NumericalFailure;
                break;
            }
            if converged_cost {
                report.termination = Termination::ConvergedCost;
                break;
            }
            if stop {
                report.termination = Termination::UserStop;
                break;
            }
        }
        report.final_cost = f;
        Ok(report)
    }
}

/// What a solve leaves to the next ([`LevenbergMarquardt::solve_in`]): its sparse
/// Cholesky (symbolic analysis, factor memory) and its normal-equation matrices, taken
/// over by a solve on a problem of the same pattern — one mesh fitted level after level
/// (faer's habit: memory made once, handed to each call).
#[derive(Default)]
pub struct Workspace {
    held: Option<Held>,
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace")
            .field("pattern", &self.held.as_ref().map(|h| h.a.pattern()))
            .finish()
    }
}

/// A [`Workspace`]'s contents, for one pattern and thread count.
struct Held {
    threads: usize,
    chol: SparseCholesky,
    /// `JᵀJ` at the current point, and at the trial point (`normal_equations_on_trial`).
    a: BlockSymMatrix,
    trial: Option<BlockSymMatrix>,
}

/// Builds the normal equations; `None` if invalid or non-finite.
fn build<P: NormalProblem + ?Sized>(
    problem: &mut P,
    x: &[f64],
    a: &mut BlockSymMatrix,
    g: &mut [f64],
) -> Option<f64> {
    let f = problem.normal_equations(x, a, g)?;
    (f.is_finite() && f >= 0.0 && all_finite(a.values()) && all_finite(g)).then_some(f)
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Marquardt scaling `Dⱼ = max(min_scaling, diag(JᵀJ)ⱼ)`, monotone if asked.
fn update_scaling(diag: &[f64], scale: &mut [f64], opts: &Options, first: bool) {
    for (s, &d) in scale.iter_mut().zip(diag) {
        let d = d.max(opts.min_scaling);
        *s = if opts.monotone_scaling && !first {
            s.max(d)
        } else {
            d
        };
    }
}

/// `‖D^½ v‖₂`.
fn scaled_norm(v: &[f64], scale: &[f64]) -> f64 {
    v.iter()
        .zip(scale)
        .map(|(&vj, &sj)| sj * vj * vj)
        .sum::<f64>()
        .sqrt()
}

/// `maxⱼ |gⱼ| / (‖Jⱼ‖ ‖r‖)` with `‖Jⱼ‖² = (JᵀJ)ⱼⱼ`, `‖r‖² = 2F` (MINPACK's `gnorm`).
fn gradient_cosine(g: &[f64], diag: &[f64], f: f64) -> f64 {
    if f <= 0.0 {
        return 0.0;
    }
    let rnorm = (2.0 * f).sqrt();
    g.iter()
        .zip(diag)
        .filter(|(_, &d)| d > 0.0)
        .map(|(&gj, &d)| gj.abs() / (d.sqrt() * rnorm))
        .fold(0.0, f64::max)
}
