//! Multifrontal numeric Cholesky on faer's supernodal symbolic structure.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::cholesky::llt::factor::{LltError, LltRegularization};
use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::{Accum, MatMut, Par};
use rayon::prelude::*;

/// Independent subtrees aimed at (their count does not depend on the thread count, so
/// neither does anything else).
const TASKS: usize = 8;

/// Plan of a multifrontal `LLᵀ` factorisation (Duff & Reid 1983; Liu 1992, "The
/// multifrontal method for sparse matrix solution: theory and practice").
///
/// Supernode `s` (columns `start..start+nc`, below-diagonal row pattern of length
/// `np`) owns the dense panel `L_s` (`(nc+np) × nc`, faer's supernodal value layout)
/// and an update matrix `U_s` (`np × np`, lower). In postorder: `L_s` gets the entries
/// of `A`, the children's update matrices are extend-added into `[L_s | U_s]` (children
/// in increasing order), then `L₁₁ = chol(F₁₁)`, `L₂₁ = F₂₁ L₁₁⁻ᵀ`,
/// `U_s = F₂₂ − L₂₁ L₂₁ᵀ`, all with sequential dense kernels.
///
/// The tree is cut once into disjoint subtrees ("tasks", each a contiguous range of
/// supernodes) and the "top" supernodes above them. Tasks run one after the other or
/// in parallel, each with its own update stack (children on top when their parent is
/// processed, by postorder), then the top runs on its own stack, reading the tasks'
/// root updates. Every supernode is computed by the same operations in the same order
/// either way, so the factor is bit-for-bit the same whatever the parallelism.
pub(crate) struct Multifrontal {
    /// Per supernode: first column, column count, pattern length, value offset.
    start: Vec<usize>,
    nc: Vec<usize>,
    np: Vec<usize>,
    val: Vec<usize>,
    /// Children of each supernode (increasing), flattened.
    children: Vec<usize>,
    children_ptr: Vec<usize>,
    /// Position of the pattern rows of `s` in its parent's front, as runs of
    /// consecutive rows `(first pattern index, first front row, length)`, flattened.
    runs: Vec<(usize, usize, usize)>,
    runs_ptr: Vec<usize>,
    /// Task of which `s` is the root (`usize::MAX` if none).
    task_of_root: Vec<usize>,
    /// Tasks: supernode ranges (increasing) and their stacks and scratch.
    tasks: Vec<Task>,
    /// Top supernodes (increasing), their stack and scratch.
    top: Vec<usize>,
    top_stack: Stack,
    top_mem: MemBuffer,
    /// Length of the value array.
    len_val: usize,
}

/// A subtree: its supernode range, update stack and dense-kernel scratch.
type Task = (core::ops::Range<usize>, Stack, MemBuffer);

/// A stack of update matrices: values and `(offset, np, supernode)` entries.
#[derive(Debug)]
struct Stack {
    buf: Vec<f64>,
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
        let mut kids: Vec<Vec<usize>> = vec![Vec::new(); ns];
        let (mut start, mut nc, mut np, mut val) = (vec![], vec![], vec![], vec![]);
        for s in 0..ns {
            let pat = symbolic.supernode(s).pattern();
            if let Some(&r) = pat.first() {
                parent[s] = col_to_snode[r];
                kids[parent[s]].push(s);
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
                if p <= s {
                    return None;
                }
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
        // Subtree costs and first supernode of each subtree. A front with `c` columns and
        // `p` rows below them costs `c³/3` (Cholesky of F₁₁) + `c²p` (L₂₁ = F₂₁L₁₁⁻ᵀ) +
        // `cp²` (F₂₂ − L₂₁L₂₁ᵀ) multiply–adds, to leading order (Liu 1992, §3).
        let mut cost: Vec<f64> = (0..ns)
            .map(|s| {
                let (c, p) = (nc[s] as f64, np[s] as f64);
                c * c * c / 3.0 + c * c * p + c * p * p
            })
            .collect();
        let mut first: Vec<usize> = (0..ns).collect();
        for s in 0..ns {
            if parent[s] != usize::MAX {
                let p = parent[s];
                cost[p] += cost[s];
                first[p] = first[p].min(first[s]);
            }
        }
        // Cut: split the costliest candidate subtree into its children until there
        // are enough tasks or the costliest is small.
        let total: f64 = (0..ns)
            .filter(|&s| parent[s] == usize::MAX)
            .map(|s| cost[s])
            .sum();
        let mut cand: Vec<usize> = (0..ns).filter(|&s| parent[s] == usize::MAX).collect();
        let mut top = Vec::new();
        while cand.len() < TASKS {
            let Some((i, &h)) = cand
                .iter()
                .enumerate()
                .max_by(|a, b| cost[*a.1].total_cmp(&cost[*b.1]).then(b.1.cmp(a.1)))
            else {
                break;
            };
            if kids[h].is_empty() || cost[h] <= total / (2 * TASKS) as f64 {
                break;
            }
            cand.swap_remove(i);
            cand.extend_from_slice(&kids[h]);
            top.push(h);
        }
        cand.sort_unstable();
        top.sort_unstable();
        let mut task_of_root = vec![usize::MAX; ns];
        let widest = nc.iter().copied().max().unwrap_or(0);
        let scratch = || {
            MemBuffer::try_new(cholesky_in_place_scratch::<f64>(
                widest,
                Par::Seq,
                Default::default(),
            ))
            .ok()
        };
        let mut tasks = Vec::with_capacity(cand.len());
        for (t, &r) in cand.iter().enumerate() {
            task_of_root[r] = t;
            let range = first[r]..r + 1;
            // The subtree must be exactly this range (postorder).
            if range
                .clone()
                .any(|s| s != r && (parent[s] < first[r] || parent[s] > r))
            {
                return None;
            }
            tasks.push((range, Stack::new(), scratch()?));
        }
        let mut mf = Self {
            start,
            nc,
            np,
            val,
            children: Vec::new(),
            children_ptr: vec![0],
            runs,
            runs_ptr,
            task_of_root,
            tasks,
            top,
            top_stack: Stack::new(),
            top_mem: scratch()?,
            len_val: symbolic.len_val(),
        };
        for k in &kids {
            mf.children.extend_from_slice(k);
            mf.children_ptr.push(mf.children.len());
        }
        // Size the stacks by simulation (also checks the discipline).
        for t in 0..mf.tasks.len() {
            let peak = mf.simulate(mf.tasks[t].0.clone())?;
            mf.tasks[t].1.buf = vec![0.0; peak];
        }
        let peak = mf.simulate(mf.top.iter().copied())?;
        mf.top_stack.buf = vec![0.0; peak];
        Some(mf)
    }

    /// Number of independent subtrees.
    #[cfg(test)]
    pub(crate) fn num_tasks(&self) -> usize {
        self.tasks.len()
    }

    fn kids(&self, s: usize) -> &[usize] {
        &self.children[self.children_ptr[s]..self.children_ptr[s + 1]]
    }

    /// Update matrices of the children of `s` kept on the current stack (task roots
    /// stay on their task's stack; empty patterns have none).
    fn stacked_kids(&self, s: usize) -> impl Iterator<Item = usize> + '_ {
        self.kids(s)
            .iter()
            .copied()
            .filter(|&c| self.task_of_root[c] == usize::MAX && self.np[c] > 0)
    }

    /// Peak stack length when processing the supernodes `order` on one stack; `None`
    /// if the stacked children of some supernode are not the top entries.
    fn simulate(&self, order: impl Iterator<Item = usize>) -> Option<usize> {
        let mut entries: Vec<(usize, usize)> = Vec::new(); // (end offset, supernode)
        let mut peak = 0;
        for s in order {
            let k = self.stacked_kids(s).count();
            if entries.len() < k
                || entries[entries.len() - k..]
                    .iter()
                    .map(|e| e.1)
                    .ne(self.stacked_kids(s))
            {
                return None;
            }
            let top = entries.last().map_or(0, |e| e.0);
            entries.truncate(entries.len() - k);
            let base = entries.last().map_or(0, |e| e.0);
            let np2 = self.np[s] * self.np[s];
            peak = peak.max(top + np2);
            if np2 > 0 {
                entries.push((base + np2, s));
            }
        }
        Some(peak)
    }

    /// Factorises into `l_values`. `assemble(s, panel)` must write the entries of `A`
    /// of supernode `s` into its zeroed panel (`(nc+np) × nc`, column-major: the
    /// lower part of the diagonal block and the pattern rows); it is called from
    /// several threads when `parallel`. On a non-positive pivot returns its
    /// (permuted) index (the smallest among the failing fronts).
    pub(crate) fn factor(
        &mut self,
        l_values: &mut [f64],
        assemble: &(impl Fn(usize, &mut [f64]) + Sync),
        parallel: bool,
    ) -> Result<(), usize> {
        debug_assert_eq!(l_values.len(), self.len_val);
        let plan = Plan {
            start: &self.start,
            nc: &self.nc,
            np: &self.np,
            children: &self.children,
            children_ptr: &self.children_ptr,
            runs: &self.runs,
            runs_ptr: &self.runs_ptr,
            task_of_root: &self.task_of_root,
        };
        // Disjoint value ranges of the tasks.
        let mut chunks = Vec::with_capacity(self.tasks.len());
        let mut rest = &mut l_values[..];
        let mut at = 0;
        for (range, _, _) in &self.tasks {
            let lo = self.val[range.start];
            let hi = self.val.get(range.end).copied().unwrap_or(self.len_val);
            let (_, tail) = rest.split_at_mut(lo - at);
            let (chunk, tail) = tail.split_at_mut(hi - lo);
            chunks.push((lo, chunk));
            rest = tail;
            at = hi;
        }
        let run_task = |((range, stack, mem), (lo, chunk)): (&mut Task, (usize, &mut [f64]))| {
            stack.entries.clear();
            let mut r = Ok(());
            for s in range.clone() {
                let panel = plan.panel(s, self.val[s] - lo);
                r = plan.front(
                    s,
                    &mut chunk[panel],
                    stack,
                    &[],
                    assemble,
                    MemStack::new(mem),
                );
                if r.is_err() {
                    break;
                }
            }
            r
        };
        let results: Vec<Result<(), usize>> = if parallel {
            self.tasks
                .par_iter_mut()
                .zip(chunks)
                .map(run_task)
                .collect()
        } else {
            self.tasks.iter_mut().zip(chunks).map(run_task).collect()
        };
        if let Some(pivot) = results.iter().filter_map(|r| r.err()).min() {
            return Err(pivot);
        }
        let roots: Vec<&Stack> = self.tasks.iter().map(|t| &t.1).collect();
        self.top_stack.entries.clear();
        for &s in &self.top {
            let panel = plan.panel(s, self.val[s]);
            plan.front(
                s,
                &mut l_values[panel],
                &mut self.top_stack,
                &roots,
                assemble,
                MemStack::new(&mut self.top_mem),
            )?;
        }
        Ok(())
    }
}

impl Stack {
    fn new() -> Self {
        Self {
            buf: Vec::new(),
            entries: Vec::new(),
        }
    }
}

/// The immutable part of the plan, shared by the tasks.
#[derive(Clone, Copy)]
struct Plan<'a> {
    start: &'a [usize],
    nc: &'a [usize],
    np: &'a [usize],
    children: &'a [usize],
    children_ptr: &'a [usize],
    runs: &'a [(usize, usize, usize)],
    runs_ptr: &'a [usize],
    task_of_root: &'a [usize],
}

impl Plan<'_> {
    /// Value range of the panel of `s`, its values starting at `offset`.
    fn panel(&self, s: usize, offset: usize) -> core::ops::Range<usize> {
        offset..offset + (self.nc[s] + self.np[s]) * self.nc[s]
    }

    /// Processes front `s`: children's updates come from the top of `stack` or, for
    /// task roots, from the bottom of `roots[task]`; pushes `U_s` on `stack`.
    fn front(
        &self,
        s: usize,
        ls: &mut [f64],
        stack: &mut Stack,
        roots: &[&Stack],
        assemble: &impl Fn(usize, &mut [f64]),
        mem: &mut MemStack,
    ) -> Result<(), usize> {
        let (nc, np) = (self.nc[s], self.np[s]);
        let rows = nc + np;
        ls.fill(0.0);
        assemble(s, ls);
        let kids = &self.children[self.children_ptr[s]..self.children_ptr[s + 1]];
        let on_stack = kids
            .iter()
            .filter(|&&c| self.task_of_root[c] == usize::MAX && self.np[c] > 0)
            .count();
        let first = stack.entries.len() - on_stack;
        let top = stack.entries.last().map_or(0, |e| e.0 + e.1 * e.1);
        let base = stack.entries.get(first).map_or(top, |e| e.0);
        let (below, above) = stack.buf.split_at_mut(top);
        let u = &mut above[..np * np];
        u.fill(0.0);
        // Extend-add the children's update matrices (lower triangles), in increasing
        // child order.
        let mut next = first;
        for &c in kids {
            let npc = self.np[c];
            if npc == 0 {
                continue;
            }
            let uc: &[f64] = match self.task_of_root[c] {
                usize::MAX => {
                    let off = stack.entries[next].0;
                    next += 1;
                    &below[off..off + npc * npc]
                }
                t => &roots[t].buf[..npc * npc],
            };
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
            Par::Seq,
            mem,
            Default::default(),
        ) {
            return Err(self.start[s] + index);
        }
        if np > 0 {
            solve_lower_triangular_in_place(f11.rb(), f21.rb_mut().transpose_mut(), Par::Seq);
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
                Par::Seq,
            );
        }
        // Pop the children, move U_s down in their place (a task root's update ends
        // at the bottom of its task's stack).
        stack.entries.truncate(first);
        stack.buf.copy_within(top..top + np * np, base);
        if np > 0 {
            stack.entries.push((base, np, s));
        }
        Ok(())
    }
}
