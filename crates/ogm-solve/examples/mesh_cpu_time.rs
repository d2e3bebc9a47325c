//! On-CPU time (not wall time) of the stages of one LM iteration on the mesh-shaped
//! benchmark problem, for a machine shared with other jobs where wall-clock
//! benchmarks swing with the load:
//! `cargo run --release -p ogm-solve --example mesh_cpu_time [patches] [reps]`.
//!
//! Everything runs on one thread (rayon pool of 1, sequential Cholesky), timed by
//! the thread's scheduler run time from `/proc/thread-self/schedstat` (Linux; wall
//! time elsewhere), each stage repeated `reps` times (default 50).

#![allow(clippy::print_stdout)]

use std::time::Instant;

use ogm_solve::{BlockSymMatrix, NormalProblem, SparseCholesky, SparseLeastSquares};

#[path = "../tests/support/grid.rs"]
mod grid;
#[path = "../tests/support/meshlike.rs"]
mod meshlike;

/// Nanoseconds this thread has run on a CPU (falls back to a wall clock).
fn cpu_ns(start: &Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .unwrap_or_else(|| start.elapsed().as_nanos() as f64)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let patches: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(20);
    let reps: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(50);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    pool.install(|| {
        let clock = Instant::now();
        let mesh = meshlike::MeshLike::new(patches, 48);
        let x = mesh.start();
        let mut p = SparseLeastSquares::new(mesh).expect("problem");
        let pattern = p.pattern().clone();
        let n = pattern.dim();
        let mut a = BlockSymMatrix::zeros(pattern.clone());
        let mut g = vec![0.0; n];
        let shift = vec![1e-3; n];
        let mut h = vec![0.0; n];
        // Each stage repeated `reps` times in a row; the thread run time is only
        // updated at scheduler ticks, so time the whole loop and divide.
        let stage = |f: &mut dyn FnMut()| {
            let t0 = cpu_ns(&clock);
            for _ in 0..reps {
                f();
            }
            (cpu_ns(&clock) - t0) * 1e-6 / reps as f64
        };
        let mut chol = SparseCholesky::new(&pattern, 1).expect("symbolic");
        let ts = stage(&mut || chol = SparseCholesky::new(&pattern, 1).expect("symbolic"));
        let ta = stage(&mut || {
            a.set_zero();
            g.fill(0.0);
            p.normal_equations(&x, &mut a, &mut g).expect("valid");
        });
        let tf = stage(&mut || chol.factor(&a, &shift).expect("spd"));
        let tv = stage(&mut || {
            h.copy_from_slice(&g);
            chol.solve_in_place(&mut h).expect("solve");
        });
        println!(
            "{n} unknowns, nnz(L) = {}: CPU ms per call (mean of {reps}) symbolic {ts:.2}, \
             assemble {ta:.2}, factor {tf:.2}, solve {tv:.2}, iteration {:.2}",
            chol.factor_nnz(),
            ta + tf + tv
        );
    });
}
