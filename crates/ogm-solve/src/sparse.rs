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

/// Smallest local parameter count for which a residual block's `JₖᵀJₖ` is formed by
/// one (upper-triangular) GEMM rather than column dot products.
const GEMM_MIN_LOCAL: usize = 8;

/// Where one parameter-block pair `(a, b)` of a residual block goes in `JᵀJ`.
#[derive(Debug, Clone, Copy)]
struct Target {
    /// Index of the stored block among those its colour touches.
    slot: usize,
    /// Local column offsets and sizes of blocks `a` and `b` (`a` before `b` locally).
    col_a: usize,
    size_a: usize,
    col_b: usize,
    size_b: usize,
    kind: TargetKind,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TargetKind {
    /// `a == b`: a diagonal block, upper triangle.
    Diagonal,
    /// Stored block `(a, b)`: `J_aᵀ J_b`.
    Direct,
    /// Stored block `(b, a)` (`b < a` globally): `(J_aᵀ J_b)ᵀ`.
    Transposed,
}

/// Adapts [`ResidualBlocks`] to [`NormalProblem`].
///
/// Residual blocks are evaluated in parallel (rayon). `JᵀJ` and `Jᵀr` are then
/// accumulated residual block by residual block (`JₖᵀJₖ` by one upper-triangular
/// GEMM when the block has at least 8 local parameters), in parallel *within a
/// colour*: residual blocks are greedily coloured (in increasing index) so that two
/// blocks of one colour share no parameter block, hence write disjoint parts of
/// `JᵀJ` and `Jᵀr`; colours run one after the other. Every entry thus sums its terms
/// in colour order, and the cost is summed sequentially: the result is bit-for-bit
/// the same for every thread count.
#[derive(Debug, Clone)]
pub struct SparseLeastSquares<P> {
    problem: P,
    pattern: BlockPattern,
    /// Parameter blocks of each residual block (flattened) and their pointers.
    blocks: Vec<usize>,
    blocks_ptr: Vec<usize>,
    /// Per residual block: residual count.
    m: Vec<usize>,
    r: Vec<f64>,
    r_ptr: Vec<usize>,
    jac: Vec<f64>,
    jac_ptr: Vec<usize>,
    xloc: Vec<f64>,
    xloc_ptr: Vec<usize>,
    partial: Vec<Option<f64>>,
    /// Residual blocks by colour (increasing within a colour).
    color_res: Vec<usize>,
    color_ptr: Vec<usize>,
    /// Stored blocks touched by each colour (sorted) and their pointers.
    color_blocks: Vec<usize>,
    color_blocks_ptr: Vec<usize>,
    /// Parameter blocks touched by each colour (sorted) and their pointers.
    color_params: Vec<usize>,
    color_params_ptr: Vec<usize>,
    /// `JᵀJ` targets of each residual block and their pointers.
    targets: Vec<Target>,
    targets_ptr: Vec<usize>,
    /// Gradient targets of each residual block: (slot among its colour's parameter
    /// blocks, local column offset, size).
    grad_targets: Vec<(usize, usize, usize)>,
    /// Start of each stored block in the value array, plus the end.
    value_ptr: Vec<usize>,
    /// Start of each parameter block, plus the end.
    param_ptr: Vec<usize>,
    /// Largest local parameter count (scratch size of `JₖᵀJₖ`).
    max_local: usize,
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
        let value_ptr: Vec<usize> = (0..pattern.num_stored_blocks())
            .map(|s| pattern.value_range(s).start)
            .chain([pattern.num_values()])
            .collect();
        let param_ptr: Vec<usize> = (0..=pattern.num_blocks())
            .map(|b| pattern.offset(b))
            .collect();
        // Greedy colouring: the smallest colour no residual block sharing a
        // parameter block already has.
        let mut param_colors: Vec<Vec<usize>> = vec![Vec::new(); nb];
        let mut color_of = Vec::with_capacity(nres);
        let mut used = Vec::new();
        for k in 0..nres {
            used.clear();
            for &b in &blocks[blocks_ptr[k]..blocks_ptr[k + 1]] {
                used.extend_from_slice(&param_colors[b]);
            }
            used.sort_unstable();
            used.dedup();
            let c = used
                .iter()
                .enumerate()
                .find(|&(i, &u)| i != u)
                .map_or(used.len(), |(i, _)| i);
            for &b in &blocks[blocks_ptr[k]..blocks_ptr[k + 1]] {
                param_colors[b].push(c);
            }
            color_of.push(c);
        }
        let ncolors = color_of.iter().map(|&c| c + 1).max().unwrap_or(0);
        let mut by_color: Vec<Vec<usize>> = vec![Vec::new(); ncolors];
        for (k, &c) in color_of.iter().enumerate() {
            by_color[c].push(k);
        }
        let mut targets = Vec::new();
        let mut targets_ptr = vec![0; nres + 1];
        let mut grad_targets = Vec::new();
        let mut color_blocks = Vec::new();
        let mut color_blocks_ptr = vec![0];
        let mut color_params = Vec::new();
        let mut color_params_ptr = vec![0];
        let mut per_res_targets: Vec<Vec<Target>> = vec![Vec::new(); nres];
        let mut per_res_grad: Vec<Vec<(usize, usize, usize)>> = vec![Vec::new(); nres];
        let mut max_local = 0;
        for list in &by_color {
            // Stored blocks and parameter blocks of this colour, sorted.
            let mut touched = Vec::new();
            let mut params = Vec::new();
            for &k in list {
                let pk = &blocks[blocks_ptr[k]..blocks_ptr[k + 1]];
                params.extend_from_slice(pk);
                for (a, &ba) in pk.iter().enumerate() {
                    for &bb in &pk[a..] {
                        touched.push(stored_block(&pattern, ba, bb));
                    }
                }
            }
            touched.sort_unstable();
            params.sort_unstable();
            for &k in list {
                let pk = &blocks[blocks_ptr[k]..blocks_ptr[k + 1]];
                let mut col = Vec::with_capacity(pk.len());
                let mut c = 0;
                for &b in pk {
                    col.push(c);
                    c += sizes[b];
                }
                max_local = max_local.max(c);
                for (a, &ba) in pk.iter().enumerate() {
                    let gslot = params.binary_search(&ba).unwrap_or_else(|_| unreachable!());
                    per_res_grad[k].push((gslot, col[a], sizes[ba]));
                    for (b, &bb) in pk.iter().enumerate().skip(a) {
                        let st = stored_block(&pattern, ba, bb);
                        let slot = touched
                            .binary_search(&st)
                            .unwrap_or_else(|_| unreachable!());
                        let kind = match ba.cmp(&bb) {
                            core::cmp::Ordering::Equal => TargetKind::Diagonal,
                            core::cmp::Ordering::Less => TargetKind::Direct,
                            core::cmp::Ordering::Greater => TargetKind::Transposed,
                        };
                        per_res_targets[k].push(Target {
                            slot,
                            col_a: col[a],
                            size_a: sizes[ba],
                            col_b: col[b],
                            size_b: sizes[bb],
                            kind,
                        });
                    }
                }
            }
            color_blocks.extend(touched);
            color_blocks_ptr.push(color_blocks.len());
            color_params.extend(params);
            color_params_ptr.push(color_params.len());
        }
        for k in 0..nres {
            targets.extend_from_slice(&per_res_targets[k]);
            targets_ptr[k + 1] = targets.len();
            grad_targets.extend_from_slice(&per_res_grad[k]);
        }
        let (color_res, color_ptr) = flatten(by_color);
        Ok(Self {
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
            color_res,
            color_ptr,
            color_blocks,
            color_blocks_ptr,
            color_params,
            color_params_ptr,
            targets,
            targets_ptr,
            grad_targets,
            max_local,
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
        let (targets, targets_ptr) = (&self.targets, &self.targets_ptr);
        let xloc_ptr = &self.xloc_ptr;
        let (grad_targets, blocks_ptr) = (&self.grad_targets, &self.blocks_ptr);
        let max_local = self.max_local;
        for c in 0..self.color_ptr.len() - 1 {
            let res = &self.color_res[self.color_ptr[c]..self.color_ptr[c + 1]];
            let sblocks =
                &self.color_blocks[self.color_blocks_ptr[c]..self.color_blocks_ptr[c + 1]];
            let params = &self.color_params[self.color_params_ptr[c]..self.color_params_ptr[c + 1]];
            let vp = &self.value_ptr;
            let pp = &self.param_ptr;
            let mut outs =
                split_ranges(jtj.values_mut(), sblocks.iter().map(|&s| vp[s]..vp[s + 1]));
            let mut gouts = split_ranges(jtr, params.iter().map(|&b| pp[b]..pp[b + 1]));
            let jobs: Vec<_> = res
                .iter()
                .map(|&k| {
                    let ts = &targets[targets_ptr[k]..targets_ptr[k + 1]];
                    let gs = &grad_targets[blocks_ptr[k]..blocks_ptr[k + 1]];
                    let o: Vec<&mut [f64]> = ts.iter().map(|t| take(&mut outs[t.slot])).collect();
                    let g: Vec<&mut [f64]> = gs.iter().map(|t| take(&mut gouts[t.0])).collect();
                    (k, o, g)
                })
                .collect();
            jobs.into_par_iter().for_each_init(
                || vec![0.0; max_local * max_local],
                |gram, (k, mut o, mut g)| {
                    let mk = m[k];
                    let jk = &jac[jac_ptr[k]..jac_ptr[k + 1]];
                    let rk = &r[r_ptr[k]..r_ptr[k + 1]];
                    let nk = xloc_ptr[k + 1] - xloc_ptr[k];
                    let ts = &targets[targets_ptr[k]..targets_ptr[k + 1]];
                    add_gram(jk, mk, nk, ts, &mut o, gram);
                    let gs = &grad_targets[blocks_ptr[k]..blocks_ptr[k + 1]];
                    for (&(_, col, size), out) in gs.iter().zip(g.iter_mut()) {
                        for (cc, o) in out.iter_mut().enumerate().take(size) {
                            *o += dot(&jk[(col + cc) * mk..(col + cc + 1) * mk], rk);
                        }
                    }
                },
            );
        }
        Some(f)
    }
}

/// Adds the blocks of `JₖᵀJₖ` (`J = jk`, `mk × nk` column-major) to their stored
/// blocks `outs` (one per target, same order). With `nk >= GEMM_MIN_LOCAL` the upper
/// triangle of `JₖᵀJₖ` is formed by one GEMM in `gram` and copied out; otherwise each
/// needed entry is a column dot product. Summation order is fixed either way.
fn add_gram(
    jk: &[f64],
    mk: usize,
    nk: usize,
    targets: &[Target],
    outs: &mut [&mut [f64]],
    gram: &mut [f64],
) {
    let col = |c: usize| &jk[c * mk..(c + 1) * mk];
    if nk >= GEMM_MIN_LOCAL && mk > 0 {
        let j = MatRef::from_column_major_slice(jk, mk, nk);
        let mut g = MatMut::from_column_major_slice_mut(&mut gram[..nk * nk], nk, nk);
        matmul(
            g.as_mut(),
            BlockStructure::TriangularUpper,
            Accum::Replace,
            j.transpose(),
            BlockStructure::Rectangular,
            j,
            BlockStructure::Rectangular,
            1.0,
            Par::Seq,
        );
        let g = g.as_ref();
        for (t, out) in targets.iter().zip(outs.iter_mut()) {
            let (sa, sb) = (t.size_a, t.size_b);
            match t.kind {
                TargetKind::Diagonal => {
                    for c in 0..sb {
                        for rr in 0..=c {
                            out[rr + c * sa] += g[(t.col_a + rr, t.col_b + c)];
                        }
                    }
                }
                TargetKind::Direct => {
                    for c in 0..sb {
                        for rr in 0..sa {
                            out[rr + c * sa] += g[(t.col_a + rr, t.col_b + c)];
                        }
                    }
                }
                TargetKind::Transposed => {
                    for c in 0..sb {
                        for rr in 0..sa {
                            out[c + rr * sb] += g[(t.col_a + rr, t.col_b + c)];
                        }
                    }
                }
            }
        }
    } else {
        for (t, out) in targets.iter().zip(outs.iter_mut()) {
            let (sa, sb) = (t.size_a, t.size_b);
            for c in 0..sb {
                let rows = if t.kind == TargetKind::Diagonal {
                    c + 1
                } else {
                    sa
                };
                for rr in 0..rows {
                    let v = dot(col(t.col_a + rr), col(t.col_b + c));
                    match t.kind {
                        TargetKind::Transposed => out[c + rr * sb] += v,
                        _ => out[rr + c * sa] += v,
                    }
                }
            }
        }
    }
}

/// Index of the stored block holding the pair `(a, b)` in either orientation.
fn stored_block(pattern: &BlockPattern, a: usize, b: usize) -> usize {
    pattern
        .block_index(a.min(b), a.max(b))
        .unwrap_or_else(|| unreachable!("pair is in the pattern"))
}

fn take<'a>(slot: &mut Option<&'a mut [f64]>) -> &'a mut [f64] {
    slot.take()
        .unwrap_or_else(|| unreachable!("a colour touches each block once"))
}

/// Disjoint mutable sub-slices `v[range]` for increasing, non-overlapping ranges.
fn split_ranges(
    mut v: &mut [f64],
    ranges: impl Iterator<Item = core::ops::Range<usize>>,
) -> Vec<Option<&mut [f64]>> {
    let mut out = Vec::new();
    let mut at = 0;
    for rg in ranges {
        let (_, tail) = v.split_at_mut(rg.start - at);
        let (head, tail) = tail.split_at_mut(rg.len());
        out.push(Some(head));
        v = tail;
        at = rg.end;
    }
    out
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
