//! Sparse Cholesky of `A + diag(shift)` for a [`BlockSymMatrix`], via faer.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltError;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use crate::{BlockPattern, BlockSymMatrix, SolveError};

/// Sparse `LLᵀ` factorisation of `A + diag(shift)` with a fixed pattern.
///
/// The symbolic analysis (AMD fill-reducing ordering, elimination tree, supernodes)
/// is done once in [`new`](Self::new); each [`factor`](Self::factor) refills the
/// values of the scalar upper-triangular CSC matrix in place and refactorises
/// numerically, reusing all memory (George & Liu; faer's simplicial / supernodal
/// Cholesky).
pub struct SparseCholesky {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// For each CSC entry, its index in the block value array.
    gather: Vec<usize>,
    /// Position of each diagonal entry in the CSC arrays.
    diag_pos: Vec<usize>,
    csc_val: Vec<f64>,
    num_values: usize,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    mem: MemBuffer,
    par: Par,
    factored: bool,
}

impl core::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("dim", &self.n)
            .field("matrix_nnz", &self.row_idx.len())
            .field("factor_nnz", &self.l_values.len())
            .field("factored", &self.factored)
            .finish_non_exhaustive()
    }
}

impl SparseCholesky {
    /// Symbolic analysis of the pattern. `threads` is faer's parallelism for the
    /// numeric factorisation and solves: `1` is sequential (bit-for-bit reproducible),
    /// `0` uses rayon's global pool, `t > 1` uses `t` threads.
    pub fn new(pattern: &BlockPattern, threads: usize) -> Result<Self, SolveError> {
        let n = pattern.dim();
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        let mut gather = Vec::new();
        let mut diag_pos = Vec::with_capacity(n);
        col_ptr.push(0);
        for j in 0..pattern.num_blocks() {
            let sj = pattern.block_size(j);
            for c in 0..sj {
                for k in pattern.column_blocks(j) {
                    let i = pattern.block_row(k);
                    let (oi, si) = (pattern.offset(i), pattern.block_size(i));
                    let base = pattern.value_range(k).start + c * si;
                    let rows = if i == j { c + 1 } else { si };
                    for r in 0..rows {
                        if i == j && r == c {
                            diag_pos.push(row_idx.len());
                        }
                        row_idx.push(oi + r);
                        gather.push(base + r);
                    }
                }
                col_ptr.push(row_idx.len());
            }
        }
        let csc_val = vec![0.0; row_idx.len()];
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_cholesky(
            sym,
            Side::Upper,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
        let par = match threads {
            1 => Par::Seq,
            t => Par::rayon(t),
        };
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, par),
        ]);
        let mem = MemBuffer::try_new(req).map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
        let l_values = vec![0.0; symbolic.len_val()];
        Ok(Self {
            n,
            col_ptr,
            row_idx,
            gather,
            diag_pos,
            csc_val,
            num_values: pattern.num_values(),
            symbolic,
            l_values,
            mem,
            par,
            factored: false,
        })
    }

    /// Number of unknowns.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of nonzeros of the factor `L`.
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
        for (dst, &src) in self.csc_val.iter_mut().zip(&self.gather) {
            *dst = vals[src];
        }
        for (&p, &s) in self.diag_pos.iter().zip(shift) {
            self.csc_val[p] += s;
        }
        let sym = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        let mat = SparseColMatRef::new(sym, &self.csc_val);
        let stack = MemStack::new(&mut self.mem);
        let res = self.symbolic.factorize_numeric_llt(
            &mut self.l_values,
            mat,
            Side::Upper,
            LltRegularization::default(),
            self.par,
            stack,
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
        let llt = LltRef::new(&self.symbolic, &self.l_values);
        let n = self.n;
        let rhs = MatMut::from_column_major_slice_mut(rhs, n, 1);
        let stack = MemStack::new(&mut self.mem);
        llt.solve_in_place_with_conj(Conj::No, rhs, self.par, stack);
        Ok(())
    }
}
