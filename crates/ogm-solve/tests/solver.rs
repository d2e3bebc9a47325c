//! Behaviour of the pattern, the Cholesky, the LM iteration and the adapters.

mod support;

use std::ops::ControlFlow;

use ogm_solve::{
    BlockPattern, BlockSymMatrix, DenseLeastSquares, DenseProblem, LevenbergMarquardt,
    NormalProblem, Options, ResidualBlocks, SolveError, SparseCholesky, SparseLeastSquares,
    Termination, Workspace,
};
use support::grid::{noise, Grid};
use support::meshlike::{MeshLike, UNKNOWNS};

#[test]
fn pattern_merges_pairs_and_finds_blocks() {
    let p = BlockPattern::new(&[2, 3, 1], [(1, 0), (0, 1), (2, 0)]).unwrap();
    assert_eq!(p.dim(), 6);
    assert_eq!(p.num_stored_blocks(), 5); // 3 diagonal + (0,1) + (0,2)
    assert_eq!(p.num_values(), 4 + 9 + 1 + 6 + 2);
    let k = p.block_index(0, 1).unwrap();
    assert_eq!(p.block_coords(k), (0, 1));
    assert_eq!(p.value_range(k).len(), 6);
    assert_eq!(p.block_index(1, 0), None);
    assert_eq!(p.block_index(1, 2), None);
    assert_eq!(
        BlockPattern::new(&[2, 0], []),
        Err(SolveError::EmptyBlock { block: 1 })
    );
    assert!(matches!(
        BlockPattern::new(&[2], [(0, 3)]),
        Err(SolveError::BlockOutOfRange { .. })
    ));
}

#[test]
fn columns_are_the_matrix_blocks_cut_by_column() {
    // Every stored block, written through its column, is the block `block_mut` sees; a
    // block outside the pattern is `None` in both.
    let p = BlockPattern::new(&[2, 3, 1, 2], [(1, 0), (2, 0), (3, 1), (3, 2)]).unwrap();
    let mut a = BlockSymMatrix::zeros(p.clone());
    let mut b = BlockSymMatrix::zeros(p.clone());
    let mut columns = a.columns_mut();
    assert_eq!(columns.len(), 4);
    for col in &mut columns {
        let j = col.column();
        for i in 0..4 {
            match col.block_mut(i) {
                Some(blk) => {
                    for (e, v) in blk.iter_mut().enumerate() {
                        *v = (100 * i + 10 * j + e) as f64;
                    }
                }
                None => assert!(i > j || p.block_index(i, j).is_none(), "({i}, {j})"),
            }
        }
    }
    for k in 0..p.num_stored_blocks() {
        let (i, j) = p.block_coords(k);
        for (e, v) in b.block_mut(i, j).unwrap().iter_mut().enumerate() {
            *v = (100 * i + 10 * j + e) as f64;
        }
    }
    assert_eq!(a, b);
}

/// A random SPD block matrix: `A = BᵀB + I` restricted to a pattern by building it
/// from per-pair outer products.
fn random_spd(pattern: &BlockPattern, seed: u64) -> BlockSymMatrix {
    let n = pattern.dim();
    let mut a = BlockSymMatrix::zeros(pattern.clone());
    let mut seed = seed;
    for k in 0..pattern.num_stored_blocks() {
        let (i, j) = pattern.block_coords(k);
        let si = pattern.block_size(i);
        let blk = &mut a.values_mut()[pattern.value_range(k)];
        for (e, v) in blk.iter_mut().enumerate() {
            seed += 1;
            *v = 0.3 * noise(seed);
            let (r, c) = (e % si, e / si);
            if i == j && r == c {
                *v = n as f64; // diagonally dominant
            }
        }
    }
    a
}

#[test]
fn cholesky_solves_block_system_with_shift() {
    let p = BlockPattern::new(&[3, 2, 4, 1], [(0, 1), (1, 2), (0, 3), (2, 3)]).unwrap();
    let a = random_spd(&p, 7);
    let n = p.dim();
    let shift: Vec<f64> = (0..n).map(|i| 0.5 + i as f64 * 0.1).collect();
    let x_true: Vec<f64> = (0..n).map(|i| noise(100 + i as u64)).collect();
    let mut b = vec![0.0; n];
    a.mul_vec(&x_true, &mut b).unwrap();
    for i in 0..n {
        b[i] += shift[i] * x_true[i];
    }
    // mul_vec agrees with entrywise get()
    for r in 0..n {
        let s: f64 = (0..n).map(|c| a.get(r, c) * x_true[c]).sum::<f64>() + shift[r] * x_true[r];
        assert!((s - b[r]).abs() < 1e-12);
    }
    let mut chol = SparseCholesky::new(&p, 1).unwrap();
    chol.factor(&a, &shift).unwrap();
    chol.solve_in_place(&mut b).unwrap();
    for i in 0..n {
        assert!(
            (b[i] - x_true[i]).abs() < 1e-12,
            "{i}: {} vs {}",
            b[i],
            x_true[i]
        );
    }
}

/// The 9-point (king) block stencil on a `k × k` grid of blocks with the given sizes.
fn king_pattern(k: usize, sizes: &[usize]) -> BlockPattern {
    let mut pairs = Vec::new();
    for y in 0..k {
        for x in 0..k {
            let v = x + k * y;
            for (dx, dy) in [(1, 0), (0, 1), (1, 1)] {
                if x + dx < k && y + dy < k {
                    pairs.push((v, x + dx + k * (y + dy)));
                }
            }
            if x > 0 && y + 1 < k {
                pairs.push((v, x - 1 + k * (y + 1)));
            }
        }
    }
    let sizes: Vec<usize> = (0..k * k).map(|b| sizes[b % sizes.len()]).collect();
    BlockPattern::new(&sizes, pairs).unwrap()
}

#[test]
fn cholesky_solves_reordered_king_stencil_with_mixed_blocks() {
    // Large enough for the block ordering to permute heavily (and nested dissection
    // to be considered), block sizes mixed so offsets differ from block indices.
    for k in [5, 14] {
        let p = king_pattern(k, &[3, 1, 2]);
        let a = random_spd(&p, 11);
        let n = p.dim();
        let shift: Vec<f64> = (0..n).map(|i| 0.1 * (i % 7) as f64).collect();
        let x_true: Vec<f64> = (0..n).map(|i| noise(500 + i as u64)).collect();
        let mut b = vec![0.0; n];
        a.mul_vec(&x_true, &mut b).unwrap();
        for i in 0..n {
            b[i] += shift[i] * x_true[i];
        }
        let mut chol = SparseCholesky::new(&p, 1).unwrap();
        chol.factor(&a, &shift).unwrap();
        chol.solve_in_place(&mut b).unwrap();
        let err = (0..n).map(|i| (b[i] - x_true[i]).abs()).fold(0.0, f64::max);
        assert!(err < 1e-12, "k = {k}: max error {err}");
    }
}

#[test]
fn cholesky_reports_indefinite_matrix() {
    let p = BlockPattern::dense(2).unwrap();
    let mut a = BlockSymMatrix::zeros(p.clone());
    a.values_mut().copy_from_slice(&[1.0, 0.0, 2.0, 1.0]); // [[1, 2], [2, 1]]
    let mut chol = SparseCholesky::new(&p, 1).unwrap();
    assert!(matches!(
        chol.factor(&a, &[0.0, 0.0]),
        Err(SolveError::NotPositiveDefinite { .. })
    ));
    let mut rhs = [1.0, 1.0];
    assert!(chol.solve_in_place(&mut rhs).is_err());
    chol.factor(&a, &[2.0, 2.0]).unwrap(); // [[3, 2], [2, 3]]
    chol.solve_in_place(&mut rhs).unwrap();
    assert!((rhs[0] - 0.2).abs() < 1e-15 && (rhs[1] - 0.2).abs() < 1e-15);
}

/// `r(x) = x² − 4`, declared invalid for `x > 3`, from `x = 0.5`: the first
/// Gauss–Newton step lands at 4.25.
struct Fenced;
impl DenseProblem for Fenced {
    fn num_params(&self) -> usize {
        1
    }
    fn num_residuals(&self) -> usize {
        1
    }
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) -> bool {
        r[0] = x[0] * x[0] - 4.0;
        x[0] <= 3.0
    }
    fn jacobian(&mut self, x: &[f64], j: &mut [f64]) -> bool {
        j[0] = 2.0 * x[0];
        x[0] <= 3.0
    }
}

#[test]
fn invalid_trial_points_are_rejected_steps() {
    let mut p = DenseLeastSquares::new(Fenced).unwrap();
    let mut x = [0.5];
    let mut invalid = 0;
    let solver = LevenbergMarquardt::new(Options {
        initial_damping: 1e-8,
        ..Options::default()
    });
    let report = solver
        .solve_with_observer(&mut p, &mut x, |it| {
            if !it.accepted && it.trial_cost.is_none() {
                invalid += 1;
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    assert!(invalid >= 1, "the first step must hit the fence");
    assert!(report.termination.converged(), "{:?}", report.termination);
    assert!((x[0] - 2.0).abs() < 1e-10);
    assert!(report.cost_history.windows(2).all(|w| w[1] <= w[0]));
}

#[test]
fn observer_can_stop_early() {
    let mut p = DenseLeastSquares::new(Fenced).unwrap();
    let mut x = [0.5];
    let report = LevenbergMarquardt::default()
        .solve_with_observer(&mut p, &mut x, |it| {
            if it.iteration == 1 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(report.termination, Termination::UserStop);
    assert_eq!(report.iterations, 2);
    assert_eq!(report.cost_history.len(), 3);
}

#[test]
fn invalid_start_is_an_error_not_a_crash() {
    let mut p = DenseLeastSquares::new(Fenced).unwrap();
    let mut x = [5.0];
    assert_eq!(
        LevenbergMarquardt::default().solve(&mut p, &mut x),
        Err(SolveError::InvalidStart)
    );
    let mut x = [f64::NAN];
    assert!(LevenbergMarquardt::default().solve(&mut p, &mut x).is_err());
    let mut x = [1.0, 2.0];
    assert!(matches!(
        LevenbergMarquardt::default().solve(&mut p, &mut x),
        Err(SolveError::DimensionMismatch { .. })
    ));
}

/// A `NormalProblem` lying about its curvature (an indefinite `JᵀJ`) while the cost
/// is `½(x₀² + x₁²)`: factorisations fail until the damping dominates.
struct Indefinite {
    pattern: BlockPattern,
}
impl NormalProblem for Indefinite {
    fn pattern(&self) -> &BlockPattern {
        &self.pattern
    }
    fn cost(&mut self, x: &[f64]) -> Option<f64> {
        Some(0.5 * (x[0] * x[0] + x[1] * x[1]))
    }
    fn normal_equations(
        &mut self,
        x: &[f64],
        jtj: &mut BlockSymMatrix,
        jtr: &mut [f64],
    ) -> Option<f64> {
        jtj.block_mut(0, 0)?.copy_from_slice(&[1.0, 0.0, 3.0, 1.0]);
        jtr.copy_from_slice(x);
        self.cost(x)
    }
}

#[test]
fn indefinite_model_raises_damping_and_still_descends() {
    let mut p = Indefinite {
        pattern: BlockPattern::dense(2).unwrap(),
    };
    let mut x = [1.0, -2.0];
    let report = LevenbergMarquardt::new(Options {
        max_iterations: 50,
        ..Options::default()
    })
    .solve(&mut p, &mut x)
    .unwrap();
    assert!(report.factorization_failures > 0);
    assert!(report.accepted > 0);
    assert!(report.final_cost < report.initial_cost);
    assert!(x.iter().all(|v| v.is_finite()));
}

/// `½((x₀ − 3)² + (x₁ − 1)²)`, admissible only for `x₀ < 2`; `limit_step` halves the
/// `x₀` part of a step until it stays admissible (as the fit does per patch).
struct HalfPlane {
    pattern: BlockPattern,
    inadmissible_trials: usize,
}
impl NormalProblem for HalfPlane {
    fn pattern(&self) -> &BlockPattern {
        &self.pattern
    }
    fn cost(&mut self, x: &[f64]) -> Option<f64> {
        if x[0] >= 2.0 {
            self.inadmissible_trials += 1;
            return None;
        }
        Some(0.5 * ((x[0] - 3.0).powi(2) + (x[1] - 1.0).powi(2)))
    }
    fn normal_equations(
        &mut self,
        x: &[f64],
        jtj: &mut BlockSymMatrix,
        jtr: &mut [f64],
    ) -> Option<f64> {
        jtj.block_mut(0, 0)?.copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
        jtr.copy_from_slice(&[x[0] - 3.0, x[1] - 1.0]);
        self.cost(x)
    }
    fn limit_step(&mut self, x: &[f64], h: &mut [f64]) -> bool {
        let mut changed = false;
        while x[0] + h[0] >= 2.0 {
            h[0] *= 0.5;
            changed = true;
        }
        changed
    }
}

#[test]
fn limited_steps_stay_admissible_and_are_judged_by_the_model() {
    let mut p = HalfPlane {
        pattern: BlockPattern::dense(2).unwrap(),
        inadmissible_trials: 0,
    };
    let mut x = [0.0, 5.0];
    let mut ratios = Vec::new();
    let report = LevenbergMarquardt::new(Options {
        max_iterations: 60,
        ..Options::default()
    })
    .solve_with_observer(&mut p, &mut x, |it| {
        ratios.push(it.gain_ratio);
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(p.inadmissible_trials, 0);
    // The problem is exactly quadratic, so a step judged by the right model has ρ = 1,
    // shortened or not (the damped step's closed form would give ρ ≈ 2 here); 1e-6
    // leaves room for the cancellation in F(x) − F(x+h) of the last, tiny steps.
    for r in &ratios {
        let r = r.expect("every trial is admissible");
        assert!((r - 1.0).abs() < 1e-6, "gain ratio {r}");
    }
    assert_eq!(report.termination, Termination::ConvergedCost);
    // The free unknown converges although every step of the fenced one is shortened;
    // the fenced one approaches its fence.
    assert!((x[1] - 1.0).abs() < 1e-9, "{x:?}");
    assert!(x[0] < 2.0 && 2.0 - x[0] < 1e-9, "{x:?}");
    assert_eq!(report.accepted, report.iterations, "{report:?}");
}

#[test]
fn grid_10k_unknowns_recovers_planted_solution() {
    let grid = Grid::new(71, 71); // 10 082 unknowns
    let truth = grid.truth().to_vec();
    let mut x = grid.start();
    let mut p = SparseLeastSquares::new(grid).unwrap();
    assert_eq!(p.pattern().dim(), 10_082);
    let report = LevenbergMarquardt::default().solve(&mut p, &mut x).unwrap();
    assert!(report.termination.converged(), "{report:?}");
    let err = x
        .iter()
        .zip(&truth)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(err < 1e-9, "max error {err:e}");
    assert!(report.final_cost < 1e-20 * report.initial_cost);
    assert!(report.iterations < 30, "{} iterations", report.iterations);
}

#[test]
fn results_are_bit_identical_across_thread_counts() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let grid = Grid::new(30, 20);
            let mut x = grid.start();
            let mut p = SparseLeastSquares::new(grid).unwrap();
            let r = LevenbergMarquardt::default().solve(&mut p, &mut x).unwrap();
            (x, r.cost_history)
        })
    };
    let (x1, h1) = run(1);
    let (x2, h2) = run(2);
    let (x3, h3) = run(3);
    assert!(x1.iter().zip(&x2).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(x1.iter().zip(&x3).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(h1, h2);
    assert_eq!(h1, h3);
}

/// The grid seen as a dense problem, to cross-check the sparse assembly.
struct DenseGrid(Grid);
impl DenseProblem for DenseGrid {
    fn num_params(&self) -> usize {
        2 * self.0.nx * self.0.ny
    }
    fn num_residuals(&self) -> usize {
        2 * self.0.num_residual_blocks()
    }
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) -> bool {
        let g = &self.0;
        let mut ok = true;
        for k in 0..g.num_residual_blocks() {
            let (_, blocks) = g.residual_block(k);
            let xl: Vec<f64> = blocks
                .iter()
                .flat_map(|&b| [x[2 * b], x[2 * b + 1]])
                .collect();
            ok &= g.evaluate(k, &xl, &mut r[2 * k..2 * k + 2], None);
        }
        ok
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) -> bool {
        let g = &self.0;
        let m = self.num_residuals();
        jac.fill(0.0);
        for k in 0..g.num_residual_blocks() {
            let (_, blocks) = g.residual_block(k);
            let xl: Vec<f64> = blocks
                .iter()
                .flat_map(|&b| [x[2 * b], x[2 * b + 1]])
                .collect();
            let mut r = [0.0; 2];
            let mut jl = vec![0.0; 2 * xl.len()];
            g.evaluate(k, &xl, &mut r, Some(&mut jl));
            for (s, &b) in blocks.iter().enumerate() {
                for c in 0..2 {
                    for rr in 0..2 {
                        jac[2 * k + rr + m * (2 * b + c)] = jl[rr + 2 * (2 * s + c)];
                    }
                }
            }
        }
        true
    }
}

#[test]
fn sparse_assembly_matches_dense_assembly() {
    let grid = Grid::new(4, 3);
    let x = grid.start();
    let mut sparse = SparseLeastSquares::new(grid.clone()).unwrap();
    let mut dense = DenseLeastSquares::new(DenseGrid(grid)).unwrap();
    let n = x.len();
    let mut a_s = BlockSymMatrix::zeros(sparse.pattern().clone());
    let mut a_d = BlockSymMatrix::zeros(dense.pattern().clone());
    let (mut g_s, mut g_d) = (vec![0.0; n], vec![0.0; n]);
    let f_s = sparse.normal_equations(&x, &mut a_s, &mut g_s).unwrap();
    let f_d = dense.normal_equations(&x, &mut a_d, &mut g_d).unwrap();
    assert!((f_s - f_d).abs() <= 1e-14 * f_d);
    assert_eq!(sparse.cost(&x), Some(f_s));
    for r in 0..n {
        assert!((g_s[r] - g_d[r]).abs() < 1e-12);
        for c in 0..n {
            assert!((a_s.get(r, c) - a_d.get(r, c)).abs() < 1e-12, "({r}, {c})");
        }
    }
}

/// A mesh-like problem whose odd residual blocks list their parameter blocks in
/// reverse (so some local pairs map to transposed stored blocks).
struct Reversed(MeshLike);
impl Reversed {
    fn flip(k: usize, local: &[f64], stride: usize, out: &mut [f64]) {
        // Block `a` of `local` (each block `stride` values) goes to block `3 - a`.
        for a in 0..4 {
            let src = &local[a * stride..(a + 1) * stride];
            let d = if k % 2 == 1 { 3 - a } else { a };
            out[d * stride..(d + 1) * stride].copy_from_slice(src);
        }
    }
}
impl ResidualBlocks for Reversed {
    fn param_block_sizes(&self) -> Vec<usize> {
        self.0.param_block_sizes()
    }
    fn num_residual_blocks(&self) -> usize {
        self.0.num_residual_blocks()
    }
    fn residual_block(&self, k: usize) -> (usize, Vec<usize>) {
        let (m, mut blocks) = self.0.residual_block(k);
        if k % 2 == 1 {
            blocks.reverse();
        }
        (m, blocks)
    }
    fn evaluate(&self, k: usize, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool {
        let mut xo = vec![0.0; x.len()];
        Self::flip(k, x, UNKNOWNS, &mut xo);
        let Some(jac) = jac else {
            return self.0.evaluate(k, &xo, r, None);
        };
        let mut jo = vec![0.0; jac.len()];
        let ok = self.0.evaluate(k, &xo, r, Some(&mut jo));
        Self::flip(k, &jo, UNKNOWNS * r.len(), jac);
        ok
    }
}

#[test]
fn gemm_assembly_with_transposed_pairs_matches_direct_sums() {
    let p = Reversed(MeshLike::new(3, 10));
    let x = p.0.start();
    let n = x.len();
    // Reference: Σₖ JₖᵀJₖ and Σₖ Jₖᵀrₖ scattered into dense storage.
    let (mut a_ref, mut g_ref) = (vec![0.0; n * n], vec![0.0; n]);
    for k in 0..p.num_residual_blocks() {
        let (m, blocks) = p.residual_block(k);
        let idx: Vec<usize> = blocks
            .iter()
            .flat_map(|&b| b * UNKNOWNS..(b + 1) * UNKNOWNS)
            .collect();
        let xl: Vec<f64> = idx.iter().map(|&i| x[i]).collect();
        let (mut r, mut j) = (vec![0.0; m], vec![0.0; m * idx.len()]);
        assert!(p.evaluate(k, &xl, &mut r, Some(&mut j)));
        for (a, &ia) in idx.iter().enumerate() {
            g_ref[ia] += (0..m).map(|t| j[t + m * a] * r[t]).sum::<f64>();
            for (b, &ib) in idx.iter().enumerate() {
                a_ref[ia + n * ib] += (0..m).map(|t| j[t + m * a] * j[t + m * b]).sum::<f64>();
            }
        }
    }
    let mut sparse = SparseLeastSquares::new(p).unwrap();
    let mut a = BlockSymMatrix::zeros(sparse.pattern().clone());
    let mut g = vec![0.0; n];
    sparse.normal_equations(&x, &mut a, &mut g).unwrap();
    for r in 0..n {
        assert!((g[r] - g_ref[r]).abs() < 1e-12, "gradient {r}");
        for c in 0..n {
            let d = (a.get(r, c) - a_ref[r + n * c]).abs();
            assert!(
                d < 1e-12,
                "({r}, {c}): {} vs {}",
                a.get(r, c),
                a_ref[r + n * c]
            );
        }
    }
}

#[test]
fn the_last_iteration_builds_no_normal_equations_and_returns_the_same_point() {
    // k iterations give the point and costs of the first k of a longer run (stopped by its
    // observer after iteration k − 1), with one normal-equation build fewer when the last
    // step is accepted: no step follows it, so its JᵀJ would go unused.
    let k = 4;
    let grid = Grid::new(12, 9);
    let opts = Options {
        max_iterations: k,
        ..Options::default()
    };
    let mut x_short = grid.start();
    let mut p = SparseLeastSquares::new(grid.clone()).unwrap();
    let short = LevenbergMarquardt::new(opts)
        .solve(&mut p, &mut x_short)
        .unwrap();
    let mut x_long = grid.start();
    let mut p = SparseLeastSquares::new(grid).unwrap();
    let long = LevenbergMarquardt::default()
        .solve_with_observer(&mut p, &mut x_long, |it| {
            if it.iteration + 1 == k {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(short.iterations, k);
    assert_eq!(long.iterations, k);
    assert_eq!(short.termination, Termination::IterationLimit);
    assert!(x_short
        .iter()
        .zip(&x_long)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(short.cost_history, long.cost_history);
    assert_eq!(short.final_cost, long.final_cost);
    assert_eq!(short.accepted, k, "every step of this problem is accepted");
    assert_eq!(long.normal_evaluations, 1 + k);
    assert_eq!(short.normal_evaluations, k);
}

#[test]
fn trials_judged_by_their_normal_equations_take_the_same_steps_with_one_evaluation_each() {
    // Where the problem's cost and its normal equations' F come from the same residuals,
    // judging a trial by the normal equations built there gives the same iterates bit for
    // bit, with one evaluation per trial instead of a cost and then a build per accepted
    // step; rejected trials (the fence) are rejected all the same.
    let run = |on: bool, fenced: bool, k: usize| {
        let opts = Options {
            max_iterations: k,
            normal_equations_on_trial: on,
            initial_damping: if fenced { 1e-8 } else { 1e-3 },
            ..Options::default()
        };
        let solver = LevenbergMarquardt::new(opts);
        if fenced {
            let mut p = DenseLeastSquares::new(Fenced).unwrap();
            let mut x = vec![0.5];
            let r = solver.solve(&mut p, &mut x).unwrap();
            (x, r)
        } else {
            let grid = Grid::new(12, 9);
            let mut x = grid.start();
            let mut p = SparseLeastSquares::new(grid).unwrap();
            let r = solver.solve(&mut p, &mut x).unwrap();
            (x, r)
        }
    };
    for (fenced, k) in [(false, 6), (true, 40)] {
        let (x_off, off) = run(false, fenced, k);
        let (x_on, on) = run(true, fenced, k);
        assert!(x_off
            .iter()
            .zip(&x_on)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(off.cost_history, on.cost_history);
        assert_eq!(off.termination, on.termination);
        assert_eq!(off.accepted, on.accepted);
        // Off: a cost per trial, a build per accepted step that is not the last iteration's.
        // On: a build per trial, a cost only for the last iteration's.
        let trials = off.cost_evaluations;
        let last = usize::from(on.iterations == k);
        assert_eq!(on.cost_evaluations, last, "fenced {fenced}");
        assert_eq!(on.normal_evaluations, 1 + trials - last, "fenced {fenced}");
        assert!(on.normal_evaluations + on.cost_evaluations < off.normal_evaluations + trials);
    }
}

#[test]
fn solves_in_one_workspace_give_the_bits_of_fresh_solves() {
    // A workspace taken over by solves of one pattern (the fit's levels) and handed on to
    // another pattern: every solve's iterates and costs are those of a solve on its own,
    // with the trial's normal equations (a second matrix held) and without.
    let solves = [
        (12, 9, 5, true),
        (12, 9, 8, false),
        (12, 9, 4, true),
        (7, 5, 6, true),
    ];
    let solve = |(c, r, k, on): (usize, usize, usize, bool), ws: Option<&mut Workspace>| {
        let solver = LevenbergMarquardt::new(Options {
            max_iterations: k,
            normal_equations_on_trial: on,
            ..Options::default()
        });
        let grid = Grid::new(c, r);
        let mut x = grid.start();
        let mut p = SparseLeastSquares::new(grid).unwrap();
        let report = match ws {
            Some(ws) => solver.solve_in(&mut p, &mut x, ws, |_| ControlFlow::Continue(())),
            None => solver.solve(&mut p, &mut x),
        }
        .unwrap();
        (x, report)
    };
    let mut ws = Workspace::default();
    for s in solves {
        let (x_fresh, fresh) = solve(s, None);
        let (x_kept, kept) = solve(s, Some(&mut ws));
        assert!(fresh.final_cost < fresh.initial_cost, "{s:?}");
        assert!(x_fresh
            .iter()
            .zip(&x_kept)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(fresh.cost_history, kept.cost_history, "{s:?}");
        assert_eq!(fresh.normal_evaluations, kept.normal_evaluations, "{s:?}");
    }
}
