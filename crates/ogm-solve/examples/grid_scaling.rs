//! Cost per LM iteration against the number of unknowns on the planted 2-D grid
//! problem (5-point stencil, 2 unknowns per node), printed as a Markdown table:
//! `cargo run --release -p ogm-solve --example grid_scaling`.

#![allow(clippy::print_stdout)]

use std::time::Instant;

use ogm_solve::{
    BlockSymMatrix, LevenbergMarquardt, NormalProblem, SparseCholesky, SparseLeastSquares,
};

#[path = "../tests/support/grid.rs"]
mod grid;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    println!("| unknowns | nnz(L) | assemble ms | factor ms | solve ms | iteration ms | µs / unknown | LM iterations | LM total s | max error |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for side in [50, 71, 100, 141, 224, 316] {
        let g = grid::Grid::new(side, side);
        let truth = g.truth().to_vec();
        let x0 = g.start();
        let mut p = SparseLeastSquares::new(g).expect("problem");
        let pattern = p.pattern().clone();
        let n = pattern.dim();
        let mut chol = SparseCholesky::new(&pattern, 1).expect("symbolic");
        let mut a = BlockSymMatrix::zeros(pattern);
        let mut gr = vec![0.0; n];
        let shift = vec![1e-3; n];
        let (mut ta, mut tf, mut ts) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..5 {
            let t = Instant::now();
            a.set_zero();
            gr.fill(0.0);
            p.normal_equations(&x0, &mut a, &mut gr).expect("valid");
            ta.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            chol.factor(&a, &shift).expect("spd");
            tf.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            chol.solve_in_place(&mut gr).expect("solve");
            ts.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let (ta, tf, ts) = (median(ta), median(tf), median(ts));
        let it = ta + tf + ts;
        let mut x = x0.clone();
        let t = Instant::now();
        let report = LevenbergMarquardt::default()
            .solve(&mut p, &mut x)
            .expect("solve");
        let total = t.elapsed().as_secs_f64();
        let err = x
            .iter()
            .zip(&truth)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        println!(
            "| {n} | {} | {ta:.2} | {tf:.2} | {ts:.2} | {it:.2} | {:.3} | {} | {total:.2} | {err:.1e} |",
            chol.factor_nnz(),
            it * 1e3 / n as f64,
            report.iterations,
        );
    }
}
