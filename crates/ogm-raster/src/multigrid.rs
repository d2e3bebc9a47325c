//! A multigrid preconditioner for the harmonic fill's Laplace systems ([`crate::fill`]):
//! one V-cycle of aggregation multigrid (Vaněk, Mandel & Brezina 1996, without the
//! smoothing of the prolongation; Notay 2010 for aggregation as a CG preconditioner).
//!
//! The unknowns are pixels; `A` is the graph Laplacian with Dirichlet data folded into its
//! diagonal (`A_ii` = the pixel's neighbours in the domain, `A_ij = −1` for unknown
//! neighbours). A coarse level aggregates the unknowns of each 2 × 2 block of cells, with
//! the prolongation `P` piecewise constant and the Galerkin operator `A_c = Pᵀ A P`:
//! `A_c[I][J] = Σ_{i∈I, j∈J} A_ij`, again a weighted 4-neighbour stencil (the blocks next to
//! a block are its only neighbours), symmetric positive definite when `A` is. The cycle:
//! `ν` damped-Jacobi sweeps (`z ← z + ω D⁻¹(r − A z)`, `ω = 2/3`), the residual restricted
//! by `Pᵀ`, the coarse cycle, the correction prolongated by `P`, `ν` sweeps again; on the
//! coarsest level a Jacobi-preconditioned CG solve to a relative residual of 1e-12. The
//! same sweeps before and after make the cycle a symmetric positive definite operator
//! (its error propagation `Sᵛ(I − P A_c⁻¹ Pᵀ A)Sᵛ` is self-adjoint in the `A` inner
//! product), as conjugate gradients need.

/// An unknown's missing neighbour.
pub(crate) const NONE: u32 = u32::MAX;

/// Damped-Jacobi sweeps before and after the coarse correction.
const SWEEPS: usize = 2;
/// Jacobi damping `ω` (the graph Laplacians here have `λ(D⁻¹A) ≤ 2`).
const OMEGA: f64 = 2.0 / 3.0;
/// A level of at most this many unknowns is solved, not coarsened.
const COARSEST: usize = 512;
/// The largest coarsest level accepted when the unknowns stop aggregating ([`Multigrid::new`]).
const LARGEST_COARSEST: usize = 8 * COARSEST;

/// One level: `A = D − W` on its unknowns, neighbours in the directions left, right, up,
/// down of its cell grid.
struct Level {
    nbrs: Vec<[u32; 4]>,
    weights: Vec<[f64; 4]>,
    diag: Vec<f64>,
    /// The cell `(x, y)` of each unknown on this level's grid.
    cells: Vec<(u32, u32)>,
    /// The coarse unknown each unknown belongs to (empty on the coarsest level).
    parent: Vec<u32>,
}

impl Level {
    fn len(&self) -> usize {
        self.diag.len()
    }

    /// `y = A x`.
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        for i in 0..x.len() {
            let mut s = self.diag[i] * x[i];
            for (&j, &w) in self.nbrs[i].iter().zip(&self.weights[i]) {
                if j != NONE {
                    s -= w * x[j as usize];
                }
            }
            y[i] = s;
        }
    }

    /// The next coarser level (unknowns aggregated by 2 × 2 blocks of cells, in the order of
    /// their first unknown), with `self.parent` filled in.
    fn coarsen(&mut self) -> Level {
        let (cw, ch) = self.cells.iter().fold((0u32, 0u32), |(w, h), &(x, y)| {
            (w.max(x / 2 + 1), h.max(y / 2 + 1))
        });
        let mut grid = vec![NONE; cw as usize * ch as usize];
        let mut cells = Vec::new();
        self.parent = self
            .cells
            .iter()
            .map(|&(x, y)| {
                let (cx, cy) = (x / 2, y / 2);
                let g = &mut grid[cy as usize * cw as usize + cx as usize];
                if *g == NONE {
                    *g = cells.len() as u32;
                    cells.push((cx, cy));
                }
                *g
            })
            .collect();
        let n = cells.len();
        let mut coarse = Level {
            nbrs: vec![[NONE; 4]; n],
            weights: vec![[0.0; 4]; n],
            diag: vec![0.0; n],
            cells,
            parent: Vec::new(),
        };
        for i in 0..self.len() {
            let ci = self.parent[i] as usize;
            coarse.diag[ci] += self.diag[i];
            for (&j, &w) in self.nbrs[i].iter().zip(&self.weights[i]) {
                if j == NONE {
                    continue;
                }
                let cj = self.parent[j as usize];
                if cj as usize == ci {
                    coarse.diag[ci] -= w;
                    continue;
                }
                let ((xi, yi), (xj, yj)) = (coarse.cells[ci], coarse.cells[cj as usize]);
                let dir = match (xj as i64 - xi as i64, yj as i64 - yi as i64) {
                    (-1, 0) => 0,
                    (1, 0) => 1,
                    (0, -1) => 2,
                    (0, 1) => 3,
                    d => unreachable!(
                        "a 4-neighbour of a block's cell is in a 4-adjacent block, not {d:?}"
                    ),
                };
                coarse.nbrs[ci][dir] = cj;
                coarse.weights[ci][dir] += w;
            }
        }
        coarse
    }

    /// `ν` damped-Jacobi sweeps on `A z = r`.
    fn smooth(&self, r: &[f64], z: &mut [f64], tmp: &mut [f64]) {
        for _ in 0..SWEEPS {
            self.apply(z, tmp);
            for i in 0..z.len() {
                z[i] += OMEGA * (r[i] - tmp[i]) / self.diag[i];
            }
        }
    }
}

/// The levels of one system, finest first.
pub(crate) struct Multigrid {
    levels: Vec<Level>,
}

impl Multigrid {
    /// The hierarchy of the fine system `A = diag(degree) − adjacency(nbrs)` whose unknown
    /// `i` sits at pixel `cells[i]`; `nbrs` in the order left, right, up, down. Every
    /// connected part of the unknowns must touch Dirichlet data (`degree_i` larger than its
    /// unknown neighbours somewhere), so that `A` is positive definite.
    ///
    /// `None` if the unknowns stop aggregating (thin shapes: a line of pixels halves only
    /// one way) while more than [`LARGEST_COARSEST`] remain: the coarsest level, solved
    /// in every cycle, would cost more than the cycle saves.
    pub(crate) fn new(nbrs: &[[u32; 4]], degree: &[f64], cells: Vec<(u32, u32)>) -> Option<Self> {
        let weights = nbrs
            .iter()
            .map(|n| n.map(|j| if j == NONE { 0.0 } else { 1.0 }))
            .collect();
        let mut levels = vec![Level {
            nbrs: nbrs.to_vec(),
            weights,
            diag: degree.to_vec(),
            cells,
            parent: Vec::new(),
        }];
        loop {
            let last = levels.last_mut().expect("the fine level");
            if last.len() <= COARSEST {
                break;
            }
            let coarse = last.coarsen();
            // Thin shapes stop aggregating (a line of pixels halves only one way): then the
            // last level is solved as it is, if it is small enough.
            if 4 * coarse.len() > 3 * last.len() {
                last.parent.clear();
                if last.len() > LARGEST_COARSEST {
                    return None;
                }
                break;
            }
            levels.push(coarse);
        }
        Some(Self { levels })
    }

    /// The levels (for the tests and the docs' measurements).
    #[cfg(test)]
    pub(crate) fn depth(&self) -> usize {
        self.levels.len()
    }

    /// Scratch vectors for [`Multigrid::cycle`], made once per solve: one caller's.
    pub(crate) fn workspace(&self) -> Workspace {
        let scratch = self
            .levels
            .windows(2)
            .map(|pair| {
                let (n, nc) = (pair[0].len(), pair[1].len());
                Scratch {
                    tmp: vec![0.0; n],
                    rc: vec![0.0; nc],
                    zc: vec![0.0; nc],
                }
            })
            .collect();
        Workspace { scratch }
    }

    /// `z = B r`, one V-cycle (`B ≈ A⁻¹`, symmetric positive definite), with `ws` from
    /// [`Multigrid::workspace`].
    pub(crate) fn cycle(&self, ws: &mut Workspace, r: &[f64], z: &mut [f64]) {
        self.cycle_at(0, &mut ws.scratch, r, z);
    }

    fn cycle_at(&self, l: usize, scratch: &mut [Scratch], r: &[f64], z: &mut [f64]) {
        let level = &self.levels[l];
        z.fill(0.0);
        let Some((here, coarser)) = scratch.split_first_mut() else {
            jacobi_cg(level, r, z);
            return;
        };
        let Scratch { tmp, rc, zc } = here;
        level.smooth(r, z, tmp);
        level.apply(z, tmp);
        rc.fill(0.0);
        for i in 0..r.len() {
            rc[level.parent[i] as usize] += r[i] - tmp[i];
        }
        self.cycle_at(l + 1, coarser, rc, zc);
        for i in 0..z.len() {
            z[i] += zc[level.parent[i] as usize];
        }
        level.smooth(r, z, tmp);
    }
}

/// The scratch vectors of one level of a cycle: `A z` on the level, and the restricted
/// residual and the correction on the next.
struct Scratch {
    tmp: Vec<f64>,
    rc: Vec<f64>,
    zc: Vec<f64>,
}

/// Scratch vectors of [`Multigrid::cycle`], one [`Scratch`] per level but the coarsest: no
/// allocation in a solve's iterations.
pub(crate) struct Workspace {
    scratch: Vec<Scratch>,
}

/// Jacobi-preconditioned CG for `A z = r` from `z = 0`, to a relative residual of 1e-12 (the
/// coarsest level's solve).
fn jacobi_cg(level: &Level, b: &[f64], x: &mut [f64]) {
    let n = b.len();
    let bnorm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    if bnorm == 0.0 {
        return;
    }
    let mut r = b.to_vec();
    let mut z: Vec<f64> = (0..n).map(|i| r[i] / level.diag[i]).collect();
    let mut p = z.clone();
    let mut q = vec![0.0; n];
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    for _ in 0..10 * n + 100 {
        if r.iter().map(|v| v * v).sum::<f64>().sqrt() <= 1e-12 * bnorm {
            break;
        }
        level.apply(&p, &mut q);
        let pq: f64 = p.iter().zip(&q).map(|(a, b)| a * b).sum();
        if pq <= 0.0 {
            break;
        }
        let alpha = rz / pq;
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * q[i];
            z[i] = r[i] / level.diag[i];
        }
        let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz_new / rz;
        rz = rz_new;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
}
