//! Multifrontal numeric Cholesky on faer's supernodal symbolic structure.

use faer::dyn_stack::{MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::{Accum, MatMut, Par};

/// Plan of a multifrontal `LLᵀ` factorisation (Duff & Reid 1983; Liu 1992, "The
/// multifrontal method for sparse matrix solution: theory and practice").
///
/// Supernode `s` (columns `start..start+nc`, below-diagonal row pattern of length
/// `np`) owns the dense panel `L_s` (`(nc+np) × nc`, faer's supernodal value layout)
/// and an update matrix `U_s` (`np × np`, lower). In postorder: `L_s` gets the entries
/// of `A`, the children's update matrices are extend-added into `[L_s | U_s]`, then
/// `L₁₁ = chol(F₁₁)`, `L₂₁ = F₂₁ L₁₁⁻ᵀ`, `U_s = F₂₂ − L₂₁ L₂₁ᵀ`. Update matrices live
/// on one stack (children are on top when their parent is processed, by postorder), so
/// all dense work is on contiguous memory and nothing is allocated per factorisation.
#[derive(Debug, Clone)]
pub(crate) struct Multifrontal {
    /// Per supernode: first column, column count, pattern length, value offset.
    start: Vec<usize>,
    nc: Vec<usize>,
    np: Vec<usize>,
    val: Vec<usize>,
    /// Number of children of each supernode.
    nchild: Vec<usize>,
    /// Position of the pattern rows of `s` in its parent's front, as runs of
    /// consecutive rows `(first pattern index, first front row, length)`, flattened.
    runs: Vec<(usize, usize, usize)>,
    runs_ptr: Vec<usize>,
    /// Update-matrix stack: values and (offset, np, supernode) entries.
    stack: Vec<f64>,
    entries: Vec<(usize, usize, usize)>,
}

impl Multifrontal {
    /// The plan for `symbolic`; `None` if its supernodes are not in a postorder with
    /// contiguous subtrees (then the stack discipline does not hold).
    pub(crate) fn new(symbolic: &SymbolicSupernodalCholesky<usize>) -> Option<Self> {
        let ns = symbolic.n_supernodes();
        let n = symbolic.nrows();
        let (begin, end) = (symbolic.supernode_begin(), symbolic.supernode_end());
        let mut col_to_snode = vec![0; n];
        for s in 0..ns {
            col_to_snode[begin[s]..end[s]].fill(s);
        }
        let mut parent = vec![usize::MAX; ns];
        let mut nchild = vec![0; ns];
        let (mut start, mut nc, mut np, mut val) = (vec![], vec![], vec![], vec![]);
        for s in 0..ns {
            let pat = symbolic.supernode(s).pattern();
            if let Some(&r) = pat.first() {
                parent[s] = col_to_snode[r];
                nchild[parent[s]] += 1;
            }
            start.push(begin[s]);
            nc.push(end[s] - begin[s]);
            np.push(pat.len());
            val.push(symbolic.col_ptr_for_val()[s]);
        }
        // Relative maps: row r of s's pattern → its index in the parent's front.
        let mut runs: Vec<(usize, usize, usize)> = Vec::new();
        let mut runs_ptr = vec![0];
        let mut local = vec![usize::MAX; n];
        for s in 0..ns {
            if parent[s] != usize::MAX {
                let p = parent[s];
                for (i, &r) in symbolic.supernode(p).pattern().iter().enumerate() {
                    local[r] = nc[p] + i;
                }
                let first_run = runs.len();
                for (i, &r) in symbolic.supernode(s).pattern().iter().enumerate() {
                    let l = if r < end[p] { r - begin[p] } else { local[r] };
                    if l == usize::MAX {
                        return None;
                    }
                    let open = runs.len() > first_run;
                    match runs.last_mut() {
                        Some(run) if open && run.1 + run.2 == l => run.2 += 1,
                        _ => runs.push((i, l, 1)),
                    }
                }
                for &r in symbolic.supernode(p).pattern() {
                    local[r] = usize::MAX;
                }
            }
            runs_ptr.push(runs.len());
        }
        // Simulate the stack: the children of s must be its top entries.
        let mut entries: Vec<(usize, usize, usize)> = Vec::with_capacity(ns);
        let (mut top, mut peak) = (0usize, 0usize);
        for s in 0..ns {
            let k = nchild[s];
            if entries.len() < k
                || entries[entries.len() - k..]
                    .iter()
                    .any(|e| parent[e.2] != s)
            {
                return None;
            }
            let base = entries.get(entries.len() - k).map_or(top, |e| e.0);
            peak = peak.max(top + np[s] * np[s]);
            entries.truncate(entries.len() - k);
            top = base;
            if np[s] > 0 {
                entries.push((top, np[s], s));
                top += np[s] * np[s];
            }
        }
        Some(Self {
            start,
            nc,
            np,
            val,
            nchild,
            runs,
            runs_ptr,
            stack: vec![0.0; peak],
            entries,
        })
    }

    /// Workspace of [`factor`](Self::factor).
    pub(crate) fn scratch(&self, par: Par) -> StackReq {
        let widest = self.nc.iter().copied().max().unwrap_or(0);
        cholesky_in_place_scratch::<f64>(widest, par, Default::default())
    }

    /// Factorises into `l_values`. `assemble(s, first_column, panel)` must write the
    /// entries of `A` of supernode `s` into its zeroed panel (`(nc+np) × nc`,
    /// column-major: the lower part of the diagonal block and the pattern rows). On a
    /// non-positive pivot returns its (permuted) index.
    pub(crate) fn factor(
        &mut self,
        l_values: &mut [f64],
        mut assemble: impl FnMut(usize, &mut [f64]),
        par: Par,
        mem: &mut MemStack,
    ) -> Result<(), usize> {
        self.entries.clear();
        let mut top = 0;
        for s in 0..self.start.len() {
            let (nc, np) = (self.nc[s], self.np[s]);
            let rows = nc + np;
            let ls = &mut l_values[self.val[s]..self.val[s] + rows * nc];
            ls.fill(0.0);
            assemble(s, ls);
            let k = self.nchild[s];
            let first = self.entries.len() - k;
            let base = self.entries.get(first).map_or(top, |e| e.0);
            let (below, above) = self.stack.split_at_mut(top);
            let u = &mut above[..np * np];
            u.fill(0.0);
            // Extend-add the children's update matrices (lower triangles).
            for &(off, npc, c) in &self.entries[first..] {
                let uc = &below[off..off + npc * npc];
                let runs = &self.runs[self.runs_ptr[c]..self.runs_ptr[c + 1]];
                for &(i0, r0, len) in runs {
                    for j in i0..i0 + len {
                        let dj = r0 + (j - i0);
                        let src = &uc[j * npc..(j + 1) * npc];
                        // Column j of U_c, rows j.. (lower triangle), run by run.
                        let (col, shift) = if dj < nc {
                            (&mut ls[dj * rows..(dj + 1) * rows], 0)
                        } else {
                            (&mut u[(dj - nc) * np..(dj - nc + 1) * np], nc)
                        };
                        for &(k0, q0, klen) in runs {
                            if k0 + klen <= j {
                                continue;
                            }
                            let a = k0.max(j);
                            let d = q0 + (a - k0) - shift;
                            let dst = &mut col[d..d + (k0 + klen - a)];
                            for (x, &v) in dst.iter_mut().zip(&src[a..k0 + klen]) {
                                *x += v;
                            }
                        }
                    }
                }
            }
            // Dense partial factorisation of the front.
            let mut f = MatMut::from_column_major_slice_mut(ls, rows, nc);
            let (mut f11, mut f21) = f.rb_mut().split_at_row_mut(nc);
            if let Err(LltError::NonPositivePivot { index }) = cholesky_in_place(
                f11.rb_mut(),
                LltRegularization::default(),
                par,
                mem,
                Default::default(),
            ) {
                return Err(self.start[s] + index);
            }
            if np > 0 {
                solve_lower_triangular_in_place(f11.rb(), f21.rb_mut().transpose_mut(), par);
                let um = MatMut::from_column_major_slice_mut(u, np, np);
                matmul(
                    um,
                    BlockStructure::TriangularLower,
                    Accum::Add,
                    f21.rb(),
                    BlockStructure::Rectangular,
                    f21.rb().transpose(),
                    BlockStructure::Rectangular,
                    -1.0,
                    par,
                );
            }
            // Pop the children, move U_s down in their place.
            self.entries.truncate(first);
            self.stack.copy_within(top..top + np * np, base);
            top = base;
            if np > 0 {
                self.entries.push((top, np, s));
                top += np * np;
            }
        }
        Ok(())
    }
}
