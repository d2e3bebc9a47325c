//! One LM iteration (assemble `JᵀJ`, factor, solve) on a 20×20-patch mesh-shaped
//! problem (441 points × 14 unknowns, 9-neighbour blocks), and its parts.

use criterion::{criterion_group, criterion_main, Criterion};
use ogm_solve::{BlockSymMatrix, NormalProblem, SparseCholesky, SparseLeastSquares};

#[path = "../tests/support/grid.rs"]
mod grid;
#[path = "../tests/support/meshlike.rs"]
mod meshlike;

fn bench(c: &mut Criterion) {
    let mesh = meshlike::MeshLike::new(20, 48);
    let x = mesh.start();
    let mut p = SparseLeastSquares::new(mesh).expect("problem");
    let pattern = p.pattern().clone();
    let n = pattern.dim();
    let mut a = BlockSymMatrix::zeros(pattern.clone());
    let mut g = vec![0.0; n];
    let shift: Vec<f64> = vec![1e-3; n];
    for threads in [1, 2] {
        let mut chol = SparseCholesky::new(&pattern, threads).expect("symbolic");
        let mut h = vec![0.0; n];
        c.bench_function(&format!("mesh20/iteration/threads{threads}"), |b| {
            b.iter(|| {
                a.set_zero();
                g.fill(0.0);
                p.normal_equations(&x, &mut a, &mut g).expect("valid");
                chol.factor(&a, &shift).expect("spd");
                h.copy_from_slice(&g);
                chol.solve_in_place(&mut h).expect("solve");
            })
        });
        c.bench_function(&format!("mesh20/factor_solve/threads{threads}"), |b| {
            b.iter(|| {
                chol.factor(&a, &shift).expect("spd");
                h.copy_from_slice(&g);
                chol.solve_in_place(&mut h).expect("solve");
            })
        });
    }
    c.bench_function("mesh20/assemble", |b| {
        b.iter(|| {
            a.set_zero();
            g.fill(0.0);
            p.normal_equations(&x, &mut a, &mut g).expect("valid");
        })
    });
    c.bench_function("mesh20/symbolic", |b| {
        b.iter(|| SparseCholesky::new(&pattern, 1).expect("symbolic"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
