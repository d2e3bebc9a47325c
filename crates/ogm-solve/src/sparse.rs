//! Residual blocks with a block-sparse Jacobian, evaluated in parallel.

use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

use crate::dense::{dot, half_squared_norm};
use crate::{BlockPattern, BlockSymMatrix, NormalProblem, SolveError};

/// A least-squares problem made of residual blocks, each depending on a few
/// parameter blocks (the Jacobian's block-sparsity pattern, fixed for the solve).
///
/// Residual block `k` has `m_k` residuals and reads the parameter blocks
/// `p_k = [b₀, b₁, …]`; its *local* parameter vector is those blocks concatenated,
/// of length `n_k`, and its local Jacobian is `m_k × n_k`, column-major.
pub trait ResidualBlocks: Sync {
    /// Sizes of the parameter blocks (the parameter vector is their concatenation).
    fn param_block_sizes(&self) -> Vec<usize>;
    /// Number of residual blocks.
    fn num_residual_blocks(&self) -> usize;
    /// `(m_k, p_k)`: residual count and parameter blocks of residual block `k`
    /// (no block twice). Read once, when the adapter is built.
    fn residual_block(&self, k: usize) -> (usize, Vec<usize>);
    /// Evaluates residual block `k` at its local parameters `x_local` (length `n_k`):
    /// writes `r` (length `m_k`) and, if asked, the local Jacobian
    /// (`jac[i + m_k·j] = ∂rᵢ/∂x_localⱼ`). Returns `false` if not admissible.
    fn evaluate(&self, k: usize, x_local: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool;
}

/// Smallest local parameter count for which a residual block's `JₖᵀJₖ` is formed
/// by one (upper-triangular) GEMM rather than per-block column dot products.
const GEMM_MIN_LOCAL: usize = 8;

/// One term `J_aᵀ J_b` of a stored `JᵀJ` block: residual block and local column offsets.
#[derive(Debug, Clone, Copy)]
struct Term {
    k: usize,
    col_a: usize,
    col_b: usize,
}

/// Adapts [`ResidualBlocks`] to [`NormalProblem`].
///
/// Residual blocks are evaluated in parallel (rayon), and so are the local
/// `JₖᵀJₖ` of residual blocks with at least 8 local parameters (one upper-triangular
/// GEMM each, kept in a buffer); `JᵀJ` is then accumulated in parallel *per stored
/// block*, each summing its terms `J_aᵀJ_b` (read from that buffer, or column dot
/// products for small residual blocks) in increasing residual-block order, and the
/// cost is summed sequentially: the result is bit-for-bit the same for every thread
/// count.
#[derive(Debug, Clone)]
pub struct SparseLeastSquares<P> {
    problem: P,
    pattern: BlockPattern,
    /// Parameter blocks of each residual block (flattened) and their pointers.
    blocks: Vec<usize>,
    blocks_ptr: Vec<usize>,
    /// Per residual block: residual count, local parameter count.
    m: Vec<usize>,
    r: Vec<f64>,
    r_ptr: Vec<usize>,
    jac: Vec<f64>,
    jac_ptr: Vec<usize>,
    xloc: Vec<f64>,
    xloc_ptr: Vec<usize>,
    partial: Vec<Option<f64>>,
    /// Local `JₖᵀJₖ` (`nₖ × nₖ`, upper triangle) of the residual blocks with
    /// `nₖ >= GEMM_MIN_LOCAL` (empty for the others) and their pointers.
    gram: Vec<f64>,
    gram_ptr: Vec<usize>,
    /// `JᵀJ` terms per stored block.
    terms: Vec<Term>,
    terms_ptr: Vec<usize>,
    /// Gradient terms per parameter block: (residual block, local column offset).
    grad_terms: Vec<(usize, usize)>,
    grad_ptr: Vec<usize>,
    /// Start of each stored block in the value array, plus the end.
    value_ptr: Vec<usize>,
    /// Start of each parameter block, plus the end.
    param_ptr: Vec<usize>,
}

impl<P: ResidualBlocks> SparseLeastSquares<P> {
    /// Reads the structure of the problem and builds the pattern of `JᵀJ`.
    pub fn new(problem: P) -> Result<Self, SolveError> {
        let sizes = problem.param_block_sizes();
        let nb = sizes.len();
        let nres = problem.num_residual_blocks();
        let mut blocks = Vec::new();
        let mut blocks_ptr = vec![0];
        let mut m = Vec::with_capacity(nres);
        let (mut r_ptr, mut jac_ptr, mut xloc_ptr) = (vec![0], vec![0], vec![0]);
        let mut pairs = Vec::new();
        for k in 0..nres {
            let (mk, pk) = problem.residual_block(k);
            for (a, &ba) in pk.iter().enumerate() {
                if ba >= nb {
                    return Err(SolveError::BlockOutOfRange {
                        row: ba,
                        col: ba,
                        blocks: nb,
                    });
                }
                if pk[..a].contains(&ba) {
                    return Err(SolveError::DuplicateBlock { residual_block: k });
                }
                for &bb in &pk[..a] {
                    pairs.push((ba, bb));
                }
            }
            let nk: usize = pk.iter().map(|&b| sizes[b]).sum();
            blocks.extend_from_slice(&pk);
            blocks_ptr.push(blocks.len());
            m.push(mk);
            r_ptr.push(r_ptr[k] + mk);
            jac_ptr.push(jac_ptr[k] + mk * nk);
            xloc_ptr.push(xloc_ptr[k] + nk);
        }
        let pattern = BlockPattern::new(&sizes, pairs)?;
        // Terms of each stored block, in increasing k.
        let mut per_block: Vec<Vec<Term>> = vec![Vec::new(); pattern.num_stored_blocks()];
        let mut per_param: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nb];
        for k in 0..nres {
            let pk = &blocks[blocks_ptr[k]..blocks_ptr[k + 1]];
            let mut col = Vec::with_capacity(pk.len());
            let mut c = 0;
            for &b in pk {
                col.push(c);
                c += sizes[b];
            }
            for (a, &ba) in pk.iter().enumerate() {
                per_param[ba].push((k, col[a]));
                for (b, &bb) in pk.iter().enumerate() {
                    if ba <= bb {
                        let s = pattern
                            .block_index(ba, bb)
                            .unwrap_or_else(|| unreachable!("pair added above"));
                        per_block[s].push(Term {
                            k,
                            col_a: col[a],
                            col_b: col[b],
                        });
                    }
                }
            }
        }
        let (terms, terms_ptr) = flatten(per_block);
        let (grad_terms, grad_ptr) = flatten(per_param);
        let value_ptr: Vec<usize> = (0..pattern.num_stored_blocks())
            .map(|s| pattern.value_range(s).start)
            .chain([pattern.num_values()])
            .collect();
        let param_ptr: Vec<usize> = (0..=pattern.num_blocks())
            .map(|b| pattern.offset(b))
            .collect();
        let mut gram_ptr = vec![0];
        for k in 0..nres {
            let nk = xloc_ptr[k + 1] - xloc_ptr[k];
            let len = if nk >= GEMM_MIN_LOCAL { nk * nk } else { 0 };
            gram_ptr.push(gram_ptr[k] + len);
        }
        Ok(Self {
            gram: vec![0.0; gram_ptr[nres]],
            gram_ptr,
            r: vec![0.0; r_ptr[nres]],
            jac: vec![0.0; jac_ptr[nres]],
            xloc: vec![0.0; xloc_ptr[nres]],
            partial: vec![None; nres],
            problem,
            pattern,
            blocks,
            blocks_ptr,
            m,
            value_ptr,
            param_ptr,
            r_ptr,
            jac_ptr,
            xloc_ptr,
            terms,
            terms_ptr,
            grad_terms,
            grad_ptr,
        })
    }

    /// The wrapped problem.
    pub fn problem(&self) -> &P {
        &self.problem
    }

    /// Unwraps the problem.
    pub fn into_inner(self) -> P {
        self.problem
    }

    /// Evaluates all residual blocks in parallel; returns the cost or `None`.
    fn evaluate(&mut self, x: &[f64], with_jacobian: bool) -> Option<f64> {
        let pattern = &self.pattern;
        let nres = self.m.len();
        let rs = split(&mut self.r, &self.r_ptr);
        let xs = split(&mut self.xloc, &self.xloc_ptr);
        let js = split(&mut self.jac, &self.jac_ptr);
        let problem = &self.problem;
        let (blocks, blocks_ptr) = (&self.blocks, &self.blocks_ptr);
        let jobs: Vec<_> = rs
            .into_iter()
            .zip(xs)
            .zip(js)
            .zip(self.partial.iter_mut())
            .enumerate()
            .collect();
        debug_assert_eq!(jobs.len(), nres);
        jobs.into_par_iter().for_each(|(k, (((r, xl), jac), out))| {
            let mut c = 0;
            for &b in &blocks[blocks_ptr[k]..blocks_ptr[k + 1]] {
                let (o, s) = (pattern.offset(b), pattern.block_size(b));
                xl[c..c + s].copy_from_slice(&x[o..o + s]);
                c += s;
            }
            let ok = problem.evaluate(k, xl, r, with_jacobian.then_some(jac));
            *out = ok.then(|| half_squared_norm(r));
        });
        let mut f = 0.0;
        for p in &self.partial {
            f += (*p)?;
        }
        Some(f)
    }
}

impl<P: ResidualBlocks> NormalProblem for SparseLeastSquares<P> {
    fn pattern(&self) -> &BlockPattern {
        &self.pattern
    }

    fn cost(&mut self, x: &[f64]) -> Option<f64> {
        self.evaluate(x, false)
    }

    fn normal_equations(
        &mut self,
        x: &[f64],
        jtj: &mut BlockSymMatrix,
        jtr: &mut [f64],
    ) -> Option<f64> {
        let f = self.evaluate(x, true)?;
        let (jac, jac_ptr, m, r, r_ptr) = (&self.jac, &self.jac_ptr, &self.m, &self.r, &self.r_ptr);
        let xloc_ptr = &self.xloc_ptr;
        // Local Gram matrices of the large residual blocks.
        split(&mut self.gram, &self.gram_ptr)
            .into_par_iter()
            .enumerate()
            .filter(|(_, g)| !g.is_empty())
            .for_each(|(k, g)| {
                let (mk, nk) = (m[k], xloc_ptr[k + 1] - xloc_ptr[k]);
                let j = MatRef::from_column_major_slice(&jac[jac_ptr[k]..jac_ptr[k + 1]], mk, nk);
                matmul(
                    MatMut::from_column_major_slice_mut(g, nk, nk),
                    BlockStructure::TriangularUpper,
                    Accum::Replace,
                    j.transpose(),
                    BlockStructure::Rectangular,
                    j,
                    BlockStructure::Rectangular,
                    1.0,
                    Par::Seq,
                );
            });
        let pattern = &self.pattern;
        let (gram, gram_ptr) = (&self.gram, &self.gram_ptr);
        let (terms, terms_ptr) = (&self.terms, &self.terms_ptr);
        let blocks_out = split(jtj.values_mut(), &self.value_ptr);
        blocks_out.into_par_iter().enumerate().for_each(|(s, out)| {
            let (bi, bj) = pattern.block_coords(s);
            let (si, sj) = (pattern.block_size(bi), pattern.block_size(bj));
            for t in &terms[terms_ptr[s]..terms_ptr[s + 1]] {
                // out += J_aᵀ J_b, summed in increasing k (fixed order, any thread
                // count); of a diagonal block only the upper triangle.
                let g = &gram[gram_ptr[t.k]..gram_ptr[t.k + 1]];
                let mk = m[t.k];
                let jk = &jac[jac_ptr[t.k]..jac_ptr[t.k + 1]];
                let nk = xloc_ptr[t.k + 1] - xloc_ptr[t.k];
                for c in 0..sj {
                    let rows = if bi == bj { c + 1 } else { si };
                    let (ca, cb) = (t.col_a, t.col_b + c);
                    let dst = &mut out[c * si..c * si + rows];
                    if g.is_empty() {
                        let cb_col = &jk[cb * mk..(cb + 1) * mk];
                        for (rr, o) in dst.iter_mut().enumerate() {
                            *o += dot(&jk[(ca + rr) * mk..(ca + rr + 1) * mk], cb_col);
                        }
                    } else if ca <= cb {
                        // Upper triangle of JₖᵀJₖ: column cb, rows ca.. (contiguous).
                        for (o, &v) in dst.iter_mut().zip(&g[cb * nk + ca..cb * nk + ca + rows]) {
                            *o += v;
                        }
                    } else {
                        // Below the diagonal: read the mirrored entries (row cb).
                        for (rr, o) in dst.iter_mut().enumerate() {
                            *o += g[cb + (ca + rr) * nk];
                        }
                    }
                }
            }
        });
        let (grad_terms, gptr) = (&self.grad_terms, &self.grad_ptr);
        split(jtr, &self.param_ptr)
            .into_par_iter()
            .enumerate()
            .for_each(|(b, out)| {
                for &(k, col) in &grad_terms[gptr[b]..gptr[b + 1]] {
                    let mk = m[k];
                    let jk = &jac[jac_ptr[k]..jac_ptr[k + 1]];
                    let rk = &r[r_ptr[k]..r_ptr[k + 1]];
                    for (c, o) in out.iter_mut().enumerate() {
                        *o += dot(&jk[(col + c) * mk..(col + c + 1) * mk], rk);
                    }
                }
            });
        Some(f)
    }
}

fn flatten<T>(lists: Vec<Vec<T>>) -> (Vec<T>, Vec<usize>) {
    let mut ptr = Vec::with_capacity(lists.len() + 1);
    ptr.push(0);
    let mut flat = Vec::new();
    for l in lists {
        flat.extend(l);
        ptr.push(flat.len());
    }
    (flat, ptr)
}

/// Splits `v` into consecutive mutable chunks `v[ptr[i]..ptr[i + 1]]`.
fn split<'a>(mut v: &'a mut [f64], ptr: &[usize]) -> Vec<&'a mut [f64]> {
    let mut out = Vec::with_capacity(ptr.len().saturating_sub(1));
    for w in ptr.windows(2) {
        let (head, tail) = v.split_at_mut(w[1] - w[0]);
        out.push(head);
        v = tail;
    }
    out
}
