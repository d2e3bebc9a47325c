//! Sparse Cholesky of `A + diag(shift)` for a [`BlockSymMatrix`], via faer.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::sparse::linalg::cholesky::simplicial::prefactorize_symbolic_cholesky;
use faer::sparse::linalg::cholesky::supernodal::{
    factorize_supernodal_numeric_llt, factorize_supernodal_numeric_llt_scratch,
    factorize_supernodal_symbolic_cholesky, factorize_supernodal_symbolic_cholesky_scratch,
    SupernodalLltRef, SymbolicSupernodalCholesky,
};
use faer::sparse::linalg::SymbolicSupernodalParams;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

use crate::multifrontal::Multifrontal;
use crate::ordering::{block_ordering, BlockGraph};
use crate::{BlockPattern, BlockSymMatrix, SolveError};

/// Sparse `LLᵀ` factorisation of `A + diag(shift)` with a fixed pattern.
///
/// The symbolic analysis is done once in [`new`](Self::new): a fill-reducing ordering
/// of the *block* graph (the cheaper of approximate minimum degree and nested
/// dissection by the predicted flop count), expanded to the unknowns with each
/// block kept consecutive; the lower triangle of the permuted matrix `PAPᵀ` as a
/// scalar CSC with a map from the block storage; faer's supernodal symbolic
/// factorisation (elimination tree, relaxed supernodes). Each
/// [`factor`](Self::factor) then gathers the values through the map straight into
/// the factor's storage, adds the shift on the diagonal and runs a multifrontal
/// numeric factorisation on faer's dense kernels (Duff & Reid 1983; Liu 1992), with
/// all memory allocated once; faer's left-looking supernodal factorisation (Ng &
/// Peyton 1993) is the fallback should the supernodes not be postordered.
pub struct SparseCholesky {
    n: usize,
    /// Scalar permutation: `perm[new] = old`.
    perm: Vec<usize>,
    /// Lower CSC of `PAPᵀ`: structure (rows sorted, checked once) and values.
    lower: SymbolicSparseColMat<usize>,
    csc_val: Vec<f64>,
    /// For each CSC entry, its index in the block value array.
    gather: Vec<usize>,
    /// CSC position of the diagonal entry of each unknown (original numbering).
    diag_pos: Vec<usize>,
    num_values: usize,
    symbolic: SymbolicSupernodalCholesky<usize>,
    /// Multifrontal plan (`None`: faer's left-looking factorisation).
    multifrontal: Option<Multifrontal>,
    /// For each CSC entry, its index in `l_values`.
    l_dest: Vec<usize>,
    l_values: Vec<f64>,
    /// Permuted right-hand side.
    work: Vec<f64>,
    mem: MemBuffer,
    /// faer's parallelism (fallback factorisation and solves): sequential.
    par: Par,
    /// Threads asked for, and the pool for `threads > 1` (multifrontal subtrees).
    threads: usize,
    pool: Option<rayon::ThreadPool>,
    factored: bool,
}

impl core::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("dim", &self.n)
            .field("matrix_nnz", &self.csc_val.len())
            .field("factor_nnz", &self.l_values.len())
            .field("supernodes", &self.symbolic.n_supernodes())
            .field("factored", &self.factored)
            .finish_non_exhaustive()
    }
}

fn symbolic_error(e: impl core::fmt::Debug) -> SolveError {
    SolveError::Symbolic(format!("{e:?}"))
}

impl SparseCholesky {
    /// Symbolic analysis of the pattern. `threads` is the parallelism of the numeric
    /// factorisation (independent subtrees of the elimination tree, sequential dense
    /// kernels): `1` is sequential, `0` uses rayon's current pool, `t > 1` a pool of
    /// `t` threads; the factor is bit-for-bit the same for every choice.
    pub fn new(pattern: &BlockPattern, threads: usize) -> Result<Self, SolveError> {
        Self::with_method(pattern, threads, true)
    }

    /// [`new`](Self::new), with faer's left-looking factorisation if not `multifrontal`.
    fn with_method(
        pattern: &BlockPattern,
        threads: usize,
        multifrontal: bool,
    ) -> Result<Self, SolveError> {
        let n = pattern.dim();
        let nb = pattern.num_blocks();
        let block_perm = block_ordering(&BlockGraph::new(pattern))?;
        let mut block_inv = vec![0; nb];
        for (new, &old) in block_perm.iter().enumerate() {
            block_inv[old] = new;
        }
        // New offsets of the blocks and the scalar permutation.
        let mut new_offset = vec![0; nb];
        let mut perm = Vec::with_capacity(n);
        for &b in &block_perm {
            new_offset[b] = perm.len();
            perm.extend(pattern.offset(b)..pattern.offset(b + 1));
        }
        // Block neighbours (both triangles) with their stored block, per block.
        let mut nbrs: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nb];
        for j in 0..nb {
            for k in pattern.column_blocks(j) {
                let i = pattern.block_row(k);
                nbrs[j].push((i, k));
                if i != j {
                    nbrs[i].push((j, k));
                }
            }
        }
        for list in &mut nbrs {
            list.sort_unstable_by_key(|&(i, _)| block_inv[i]);
        }
        // Lower CSC of PAPᵀ, block column by block column in the new order.
        // Entries of the lower triangle: off-diagonal blocks whole, diagonal blocks
        // as triangles.
        let nnz = pattern.num_values()
            - (0..nb)
                .map(|b| pattern.block_size(b) * (pattern.block_size(b) - 1) / 2)
                .sum::<usize>();
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(nnz);
        let mut gather = Vec::with_capacity(nnz);
        let mut diag_pos = vec![0; n];
        col_ptr.push(0);
        for &j in &block_perm {
            let sj = pattern.block_size(j);
            for c in 0..sj {
                for &(i, k) in &nbrs[j] {
                    if block_inv[i] < block_inv[j] {
                        continue;
                    }
                    let si = pattern.block_size(i);
                    let base = pattern.value_range(k).start;
                    // Entry (row r of block i, column c of block j) of the full matrix.
                    let first = if i == j { c } else { 0 };
                    for r in first..si {
                        if i == j && r == c {
                            diag_pos[pattern.offset(j) + c] = row_idx.len();
                        }
                        row_idx.push(new_offset[i] + r);
                        gather.push(match i.cmp(&j) {
                            // stored (i, j): rows of i, columns of j
                            core::cmp::Ordering::Less => base + r + c * si,
                            // stored (j, i) or the diagonal block's upper part
                            _ => base + c + r * sj,
                        });
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        debug_assert_eq!(row_idx.len(), nnz);
        // faer's symbolic analysis reads the upper triangle: the transpose.
        let (up_ptr, up_idx) = transpose_pattern(n, &col_ptr, &row_idx);
        let upper = SymbolicSparseColMatRef::new_checked(n, n, &up_ptr, None, &up_idx);
        let mut etree = vec![0isize; n];
        let mut col_counts = vec![0usize; n];
        let mut sym_mem = MemBuffer::try_new(StackReq::any_of(&[
            faer::sparse::linalg::cholesky::simplicial::prefactorize_symbolic_cholesky_scratch::<
                usize,
            >(n, up_idx.len()),
            factorize_supernodal_symbolic_cholesky_scratch::<usize>(n),
        ]))
        .map_err(symbolic_error)?;
        let etree = prefactorize_symbolic_cholesky(
            &mut etree,
            &mut col_counts,
            upper,
            MemStack::new(&mut sym_mem),
        );
        let symbolic = factorize_supernodal_symbolic_cholesky(
            upper,
            etree,
            &col_counts,
            MemStack::new(&mut sym_mem),
            SymbolicSupernodalParams::default(),
        )
        .map_err(symbolic_error)?;
        let multifrontal = Multifrontal::new(&symbolic).filter(|_| multifrontal);
        // The multifrontal path parallelises over subtrees; faer's kernels (and the
        // left-looking fallback) stay sequential, so results never depend on threads.
        let par = Par::Seq;
        let pool = match threads {
            0 | 1 => None,
            t => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(symbolic_error)?,
            ),
        };
        let l_dest = l_positions(&symbolic, &col_ptr, &row_idx);
        let req = StackReq::any_of(&[
            match &multifrontal {
                Some(_) => StackReq::EMPTY,
                None => factorize_supernodal_numeric_llt_scratch::<usize, f64>(
                    &symbolic,
                    par,
                    Default::default(),
                ),
            },
            symbolic.solve_in_place_scratch::<f64>(1, par),
        ]);
        let mem = MemBuffer::try_new(req).map_err(symbolic_error)?;
        let l_values = vec![0.0; symbolic.len_val()];
        Ok(Self {
            n,
            perm,
            csc_val: vec![0.0; row_idx.len()],
            lower: SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx),
            gather,
            diag_pos,
            num_values: pattern.num_values(),
            symbolic,
            multifrontal,
            l_dest,
            l_values,
            work: vec![0.0; n],
            mem,
            par,
            threads,
            pool,
            factored: false,
        })
    }

    /// Number of unknowns.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of nonzeros of the factor `L` (supernodal storage).
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// Numeric factorisation of `A + diag(shift)`; `a` must have the pattern given
    /// to [`new`](Self::new). Fails with [`SolveError::NotPositiveDefinite`] when a
    /// pivot is not positive (the factor is then unusable until the next success).
    pub fn factor(&mut self, a: &BlockSymMatrix, shift: &[f64]) -> Result<(), SolveError> {
        if shift.len() != self.n {
            return Err(SolveError::DimensionMismatch {
                expected: self.n,
                found: shift.len(),
            });
        }
        if a.values().len() != self.num_values || a.pattern().dim() != self.n {
            return Err(SolveError::DimensionMismatch {
                expected: self.num_values,
                found: a.values().len(),
            });
        }
        self.factored = false;
        let vals = a.values();
        if let Some(mf) = &mut self.multifrontal {
            let (begin, end) = (
                self.symbolic.supernode_begin(),
                self.symbolic.supernode_end(),
            );
            let val_ptr = self.symbolic.col_ptr_for_val();
            let col_ptr = self.lower.col_ptr();
            let (l_dest, gather, perm) = (&self.l_dest, &self.gather, &self.perm);
            let assemble = |s: usize, panel: &mut [f64]| {
                let base = val_ptr[s];
                let range = col_ptr[begin[s]]..col_ptr[end[s]];
                for (&d, &src) in l_dest[range.clone()].iter().zip(&gather[range]) {
                    panel[d - base] = vals[src];
                }
                let rows = panel.len() / (end[s] - begin[s]);
                for j in begin[s]..end[s] {
                    let t = j - begin[s];
                    panel[t + t * rows] += shift[perm[j]];
                }
            };
            let l_values = &mut self.l_values;
            let parallel = self.threads != 1;
            let res = match &self.pool {
                Some(pool) => pool.install(|| mf.factor(l_values, &assemble, parallel)),
                None => mf.factor(l_values, &assemble, parallel),
            };
            return match res {
                Ok(()) => {
                    self.factored = true;
                    Ok(())
                }
                Err(pivot) => Err(SolveError::NotPositiveDefinite { pivot }),
            };
        }
        for (dst, &src) in self.csc_val.iter_mut().zip(&self.gather) {
            *dst = vals[src];
        }
        for (&p, &s) in self.diag_pos.iter().zip(shift) {
            self.csc_val[p] += s;
        }
        let mat = SparseColMatRef::new(self.lower.as_ref(), &self.csc_val);
        let res = factorize_supernodal_numeric_llt(
            &mut self.l_values,
            mat,
            LltRegularization::default(),
            &self.symbolic,
            self.par,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        match res {
            Ok(_) => {
                self.factored = true;
                Ok(())
            }
            Err(LltError::NonPositivePivot { index }) => {
                Err(SolveError::NotPositiveDefinite { pivot: index })
            }
        }
    }

    /// Solves `(A + diag(shift)) x = rhs` in place with the last successful factorisation.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), SolveError> {
        if rhs.len() != self.n {
            return Err(SolveError::DimensionMismatch {
                expected: self.n,
                found: rhs.len(),
            });
        }
        if !self.factored {
            return Err(SolveError::NotPositiveDefinite { pivot: 0 });
        }
        for (w, &p) in self.work.iter_mut().zip(&self.perm) {
            *w = rhs[p];
        }
        let llt = SupernodalLltRef::new(&self.symbolic, &self.l_values);
        let x = MatMut::from_column_major_slice_mut(&mut self.work, self.n, 1);
        llt.solve_in_place_with_conj(Conj::No, x, self.par, MemStack::new(&mut self.mem));
        for (&w, &p) in self.work.iter().zip(&self.perm) {
            rhs[p] = w;
        }
        Ok(())
    }
}

/// Index in the supernodal value array of each lower-CSC entry (`col_ptr`, `row_idx`
/// of the permuted matrix).
fn l_positions(
    symbolic: &SymbolicSupernodalCholesky<usize>,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> Vec<usize> {
    let (begin, end) = (symbolic.supernode_begin(), symbolic.supernode_end());
    let mut dest = vec![0; row_idx.len()];
    // Per supernode, the place of each row of its pattern (the rows below its columns):
    // a row's entry is written before it is read, for every row of `A` below the
    // supernode is in its pattern.
    let mut place = vec![usize::MAX; symbolic.nrows()];
    for s in 0..symbolic.n_supernodes() {
        let pat = symbolic.supernode(s).pattern();
        let nc = end[s] - begin[s];
        let rows = nc + pat.len();
        let val = symbolic.col_ptr_for_val()[s];
        for (k, &i) in pat.iter().enumerate() {
            place[i] = k;
        }
        for j in begin[s]..end[s] {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let i = row_idx[p];
                let local = if i < end[s] {
                    i - begin[s]
                } else {
                    debug_assert_eq!(pat.get(place[i]), Some(&i), "A's pattern is inside L's");
                    nc + place[i]
                };
                dest[p] = val + local + (j - begin[s]) * rows;
            }
        }
    }
    dest
}

/// Pattern of the transpose of an `n × n` CSC pattern (rows come out sorted).
fn transpose_pattern(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let mut count = vec![0usize; n + 1];
    for &r in row_idx {
        count[r + 1] += 1;
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    let mut fill = count[..n].to_vec();
    let mut idx = vec![0; row_idx.len()];
    for j in 0..n {
        for &r in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            idx[fill[r]] = j;
            fill[r] += 1;
        }
    }
    (count, idx)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 9-point block stencil on `k × k` blocks of `s`, SPD by diagonal dominance.
    fn king_system(k: usize, s: usize) -> BlockSymMatrix {
        let p = crate::ordering::tests::king(k, s);
        let mut a = BlockSymMatrix::zeros(p.clone());
        let mut seed = 1u64;
        for b in 0..p.num_stored_blocks() {
            let (bi, bj) = p.block_coords(b);
            for (e, v) in a.values_mut()[p.value_range(b)].iter_mut().enumerate() {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *v = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                if bi == bj && e % s == e / s {
                    *v = (9 * s) as f64;
                }
            }
        }
        a
    }

    #[test]
    fn subtree_parallel_factor_is_bit_identical_for_any_thread_count() {
        let a = king_system(16, 3);
        let p = a.pattern().clone();
        let shift = vec![0.5; p.dim()];
        let factor = |threads: usize| {
            let mut c = SparseCholesky::new(&p, threads).unwrap();
            let tasks = c.multifrontal.as_ref().map_or(0, |m| m.num_tasks());
            c.factor(&a, &shift).unwrap();
            let bits: Vec<u64> = c.l_values.iter().map(|v| v.to_bits()).collect();
            (tasks, bits)
        };
        let (tasks, seq) = factor(1);
        assert!(tasks > 1, "the tree should be cut into several subtrees");
        for threads in [0, 2, 3] {
            assert!(factor(threads).1 == seq, "{threads} threads");
        }
    }

    #[test]
    fn multifrontal_matches_left_looking_and_detects_indefinite() {
        let a = king_system(9, 4);
        let p = a.pattern().clone();
        let n = p.dim();
        let shift: Vec<f64> = (0..n).map(|i| 0.01 * (i % 5) as f64).collect();
        let rhs: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
        let mut mf = SparseCholesky::new(&p, 1).unwrap();
        assert!(mf.multifrontal.is_some());
        let mut ll = SparseCholesky::with_method(&p, 1, false).unwrap();
        assert!(ll.multifrontal.is_none());
        let (mut x1, mut x2) = (rhs.clone(), rhs.clone());
        mf.factor(&a, &shift).unwrap();
        mf.solve_in_place(&mut x1).unwrap();
        ll.factor(&a, &shift).unwrap();
        ll.solve_in_place(&mut x2).unwrap();
        let mut ax = vec![0.0; n];
        a.mul_vec(&x1, &mut ax).unwrap();
        for i in 0..n {
            assert!((x1[i] - x2[i]).abs() < 1e-13, "{i}: {} vs {}", x1[i], x2[i]);
            assert!(
                (ax[i] + shift[i] * x1[i] - rhs[i]).abs() < 1e-11,
                "residual {i}"
            );
        }
        // A negative shift large enough to break positive definiteness.
        let bad = vec![-100.0; n];
        assert!(matches!(
            mf.factor(&a, &bad),
            Err(SolveError::NotPositiveDefinite { .. })
        ));
        assert!(mf.solve_in_place(&mut x1).is_err());
    }
}
