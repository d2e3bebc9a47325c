//! Fill-reducing orderings computed on the block graph (one node per parameter block).
//!
//! A [`BlockPattern`] with dense `s × s` blocks has a scalar graph whose nodes come in
//! cliques of `s` indistinguishable unknowns; ordering the block graph (`s²` times
//! fewer edges) and expanding each block to its unknowns, kept consecutive, gives the
//! same quality as a scalar ordering at a fraction of the cost, and keeps each block
//! inside one supernode (Ashcraft 1995, "Compressed graphs and the minimum degree
//! algorithm").

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;

use crate::{BlockPattern, SolveError};

/// Parts of at most this many blocks are not dissected further.
const ND_LEAF: usize = 2;
/// Most roots tried per dissection step (besides the pseudo-peripheral pair).
const ND_ROOTS: usize = 4;

/// The undirected block graph of a pattern (no self loops), with block sizes as
/// node weights.
#[derive(Debug, Clone)]
pub(crate) struct BlockGraph {
    ptr: Vec<usize>,
    adj: Vec<usize>,
    weight: Vec<usize>,
}

impl BlockGraph {
    /// The graph of the stored off-diagonal blocks of `pattern`.
    pub(crate) fn new(pattern: &BlockPattern) -> Self {
        let nb = pattern.num_blocks();
        let mut deg = vec![0usize; nb];
        for j in 0..nb {
            for k in pattern.column_blocks(j) {
                let i = pattern.block_row(k);
                if i != j {
                    deg[i] += 1;
                    deg[j] += 1;
                }
            }
        }
        let mut ptr = Vec::with_capacity(nb + 1);
        ptr.push(0);
        for d in &deg {
            ptr.push(ptr.last().copied().unwrap_or(0) + d);
        }
        let mut fill = ptr[..nb].to_vec();
        let mut adj = vec![0; ptr[nb]];
        // Each list gets its higher neighbours (this loop), then its lower ones (the next);
        // the lists are sorted afterwards.
        for j in 0..nb {
            for k in pattern.column_blocks(j) {
                let i = pattern.block_row(k);
                if i != j {
                    adj[fill[i]] = j;
                    fill[i] += 1;
                }
            }
        }
        for j in 0..nb {
            for k in pattern.column_blocks(j) {
                let i = pattern.block_row(k);
                if i != j {
                    adj[fill[j]] = i;
                    fill[j] += 1;
                }
            }
        }
        for v in 0..nb {
            adj[ptr[v]..ptr[v + 1]].sort_unstable();
        }
        let weight = (0..nb).map(|b| pattern.block_size(b)).collect();
        Self { ptr, adj, weight }
    }

    fn len(&self) -> usize {
        self.weight.len()
    }

    fn neighbours(&self, v: usize) -> &[usize] {
        &self.adj[self.ptr[v]..self.ptr[v + 1]]
    }
}

/// The cheaper of approximate minimum degree and nested dissection on the block
/// graph, judged by the multiply–add count of [`block_elimination`], then postordered
/// (children before parents, subtrees contiguous; same fill); returns `perm` with
/// `perm[new] = old`.
pub(crate) fn block_ordering(g: &BlockGraph) -> Result<Vec<usize>, SolveError> {
    let amd = amd_order(g)?;
    let nd = nested_dissection(g);
    let (amd_parent, amd_cost) = block_elimination(g, &amd);
    let (nd_parent, nd_cost) = block_elimination(g, &nd);
    Ok(if nd_cost < amd_cost {
        postorder(&nd, &nd_parent)
    } else {
        postorder(&amd, &amd_parent)
    })
}

/// Multiply–add count of the scalar Cholesky factorisation under the block order
/// `perm` (`perm[new] = old`); see [`block_elimination`].
#[cfg(test)]
pub(crate) fn factor_cost(g: &BlockGraph, perm: &[usize]) -> f64 {
    block_elimination(g, perm).1
}

/// Block elimination tree (`parent[j]` in the new numbering, `usize::MAX` for a root)
/// and the multiply–add count of the scalar Cholesky factorisation under the block
/// order `perm` (`perm[new] = old`): `Σ_cols c(c+1)/2` with `c` the below-diagonal
/// count of each scalar column (George & Liu 1981, §2.2). Block column structures
/// come from the elimination tree:
/// `struct(L_j) = adj⁺(j) ∪ ⋃_{children c} struct(L_c) \ {j}`.
fn block_elimination(g: &BlockGraph, perm: &[usize]) -> (Vec<usize>, f64) {
    let n = g.len();
    let mut inv = vec![0; n];
    for (new, &old) in perm.iter().enumerate() {
        inv[old] = new;
    }
    let mut structs: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut parent = vec![usize::MAX; n];
    let mut mark = vec![usize::MAX; n];
    let mut cost = 0.0;
    for j in 0..n {
        mark[j] = j;
        let mut s = Vec::new();
        for &u in g.neighbours(perm[j]) {
            let i = inv[u];
            if i > j && mark[i] != j {
                mark[i] = j;
                s.push(i);
            }
        }
        for c in core::mem::take(&mut children[j]) {
            for &i in &core::mem::take(&mut structs[c]) {
                if i > j && mark[i] != j {
                    mark[i] = j;
                    s.push(i);
                }
            }
        }
        let below: usize = s.iter().map(|&i| g.weight[perm[i]]).sum();
        let w = g.weight[perm[j]];
        for t in 0..w {
            let c = (below + w - 1 - t) as f64;
            cost += 0.5 * c * (c + 1.0);
        }
        if let Some(&p) = s.iter().min() {
            children[p].push(j);
            parent[j] = p;
        }
        structs[j] = s;
    }
    (parent, cost)
}

/// Renumbers `perm` in a depth-first postorder of its elimination forest `parent`
/// (children and roots visited in increasing order).
fn postorder(perm: &[usize], parent: &[usize]) -> Vec<usize> {
    let n = perm.len();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut roots = Vec::new();
    for j in 0..n {
        match parent[j] {
            usize::MAX => roots.push(j),
            p => children[p].push(j),
        }
    }
    let mut out = Vec::with_capacity(n);
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for &r in &roots {
        stack.push((r, 0));
        while let Some(&mut (v, ref mut next)) = stack.last_mut() {
            if let Some(&c) = children[v].get(*next) {
                *next += 1;
                stack.push((c, 0));
            } else {
                out.push(perm[v]);
                stack.pop();
            }
        }
    }
    out
}

/// Approximate minimum degree (Amestoy, Davis & Duff 1996; faer's implementation) on
/// the block graph.
fn amd_order(g: &BlockGraph) -> Result<Vec<usize>, SolveError> {
    let n = g.len();
    // Upper-triangular CSC of the graph (sorted rows).
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0);
    for j in 0..n {
        row_idx.extend(g.neighbours(j).iter().copied().filter(|&i| i < j));
        col_ptr.push(row_idx.len());
    }
    let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(n, row_idx.len()))
        .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
    amd::order(
        &mut perm,
        &mut perm_inv,
        sym,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
    Ok(perm)
}

/// Nested dissection (George 1973; George & Liu 1978, automatic version with level
/// structures): each connected part is split by a level of a rooted level structure
/// (only the nodes of level `ℓ` adjacent to level `ℓ+1`), the two sides are ordered
/// recursively and the separator is numbered last. Roots tried: the ends of a
/// pseudo-peripheral pair (Gibbs, Poole & Stockmeyer 1976) and nodes spread over the
/// far level; the separator kept minimises the quotient `w(S) / min(w(A), w(B))`,
/// which prefers straight cuts on 9-point stencils (where the levels from a corner
/// are L-shaped). Deterministic.
fn nested_dissection(g: &BlockGraph) -> Vec<usize> {
    let n = g.len();
    let mut nd = Dissector {
        g,
        tag: vec![0; n],
        next_tag: 1,
        level: vec![usize::MAX; n],
        order: Vec::with_capacity(n),
    };
    let all: Vec<usize> = (0..n).collect();
    nd.order_part(all);
    nd.order
}

struct Dissector<'a> {
    g: &'a BlockGraph,
    /// Part membership: nodes of the part being processed carry its tag.
    tag: Vec<usize>,
    next_tag: usize,
    /// BFS level scratch (reset after each use).
    level: Vec<usize>,
    order: Vec<usize>,
}

impl Dissector<'_> {
    /// Appends an ordering of `nodes` (any set) to `self.order`.
    fn order_part(&mut self, nodes: Vec<usize>) {
        for comp in self.components(&nodes) {
            self.order_connected(comp);
        }
    }

    fn new_tag(&mut self, nodes: &[usize]) -> usize {
        let t = self.next_tag;
        self.next_tag += 1;
        for &v in nodes {
            self.tag[v] = t;
        }
        t
    }

    /// Connected components of the subgraph induced by `nodes`, in order of their
    /// smallest node.
    fn components(&mut self, nodes: &[usize]) -> Vec<Vec<usize>> {
        let t = self.new_tag(nodes);
        let done = self.new_tag(&[]);
        let mut sorted = nodes.to_vec();
        sorted.sort_unstable();
        let mut comps = Vec::new();
        for &s in &sorted {
            if self.tag[s] != t {
                continue;
            }
            self.tag[s] = done;
            let mut comp = vec![s];
            let mut head = 0;
            while head < comp.len() {
                let v = comp[head];
                head += 1;
                for &u in self.g.neighbours(v) {
                    if self.tag[u] == t {
                        self.tag[u] = done;
                        comp.push(u);
                    }
                }
            }
            comps.push(comp);
        }
        comps
    }

    /// Rooted level structure of the part tagged `t` from `root`: nodes in BFS order
    /// and the start of each level (plus the end). Leaves `self.level` set for them.
    fn levels(&mut self, t: usize, root: usize) -> (Vec<usize>, Vec<usize>) {
        let mut nodes = vec![root];
        let mut starts = vec![0];
        self.level[root] = 0;
        let mut head = 0;
        while head < nodes.len() {
            let v = nodes[head];
            let lv = self.level[v];
            head += 1;
            for &u in self.g.neighbours(v) {
                if self.tag[u] == t && self.level[u] == usize::MAX {
                    self.level[u] = lv + 1;
                    if starts.len() == lv + 1 {
                        starts.push(nodes.len());
                    }
                    nodes.push(u);
                }
            }
        }
        starts.push(nodes.len());
        (nodes, starts)
    }

    fn clear_levels(&mut self, nodes: &[usize]) {
        for &v in nodes {
            self.level[v] = usize::MAX;
        }
    }

    fn order_connected(&mut self, comp: Vec<usize>) {
        if comp.len() <= ND_LEAF {
            let mut comp = comp;
            comp.sort_unstable();
            self.order.extend(comp);
            return;
        }
        let t = self.new_tag(&comp);
        let total: usize = comp.iter().map(|&v| self.g.weight[v]).sum();
        // Pseudo-peripheral node (GPS): restart from a minimum-degree node of the
        // last level while the eccentricity grows.
        let mut root = comp.iter().copied().min().unwrap_or(0);
        let (mut nodes, mut starts) = self.levels(t, root);
        loop {
            let last = &nodes[starts[starts.len() - 2]..];
            let cand = last
                .iter()
                .copied()
                .min_by_key(|&v| (self.degree_in(t, v), v))
                .unwrap_or(root);
            self.clear_levels(&nodes);
            let (n2, s2) = self.levels(t, cand);
            if s2.len() > starts.len() {
                root = cand;
                nodes = n2;
                starts = s2;
            } else {
                self.clear_levels(&n2);
                let (n3, s3) = self.levels(t, root);
                nodes = n3;
                starts = s3;
                break;
            }
        }
        let far: Vec<usize> = nodes[starts[starts.len() - 2]..].to_vec();
        self.clear_levels(&nodes);
        let mut roots = vec![root];
        let step = far.len().div_ceil(ND_ROOTS).max(1);
        roots.extend(far.iter().copied().step_by(step));
        roots.dedup();

        // Best separator over roots and levels.
        let mut best: Option<(f64, Vec<usize>)> = None;
        for &r in &roots {
            let (nodes, starts) = self.levels(t, r);
            let nlev = starts.len() - 1;
            let mut before = 0usize;
            for l in 0..nlev {
                let lvl = &nodes[starts[l]..starts[l + 1]];
                let wl: usize = lvl.iter().map(|&v| self.g.weight[v]).sum();
                if l >= 1 && l + 1 < nlev {
                    let sep: Vec<usize> = lvl
                        .iter()
                        .copied()
                        .filter(|&v| {
                            self.g
                                .neighbours(v)
                                .iter()
                                .any(|&u| self.tag[u] == t && self.level[u] == l + 1)
                        })
                        .collect();
                    let ws: usize = sep.iter().map(|&v| self.g.weight[v]).sum();
                    let a = before + wl - ws;
                    let b = total - before - wl;
                    let q = ws as f64 / a.min(b).max(1) as f64;
                    if best.as_ref().is_none_or(|(bq, _)| q < *bq) {
                        best = Some((q, sep));
                    }
                }
                before += wl;
            }
            self.clear_levels(&nodes);
        }
        let Some((_, sep)) = best else {
            // Diameter < 3: nearly a clique, no useful separator.
            let mut comp = comp;
            comp.sort_unstable();
            self.order.extend(comp);
            return;
        };
        let st = self.new_tag(&sep);
        let rest: Vec<usize> = comp
            .iter()
            .copied()
            .filter(|&v| self.tag[v] != st)
            .collect();
        let mut sep = sep;
        sep.sort_unstable();
        self.order_part(rest);
        self.order.extend(sep);
    }

    fn degree_in(&self, t: usize, v: usize) -> usize {
        self.g
            .neighbours(v)
            .iter()
            .filter(|&&u| self.tag[u] == t)
            .count()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// `k × k` blocks of size `s` with the 9-point (king) stencil.
    pub(crate) fn king(k: usize, s: usize) -> BlockPattern {
        let mut pairs = Vec::new();
        for y in 0..k {
            for x in 0..k {
                let v = x + k * y;
                if x + 1 < k {
                    pairs.push((v, v + 1));
                }
                if y + 1 < k {
                    pairs.push((v, v + k));
                    if x + 1 < k {
                        pairs.push((v, v + k + 1));
                    }
                    if x > 0 {
                        pairs.push((v, v + k - 1));
                    }
                }
            }
        }
        BlockPattern::new(&vec![s; k * k], pairs).unwrap()
    }

    fn is_permutation(p: &[usize]) -> bool {
        let mut seen = vec![false; p.len()];
        p.iter()
            .all(|&v| v < p.len() && !std::mem::replace(&mut seen[v], true))
    }

    #[test]
    fn orderings_are_permutations_and_beat_natural_order() {
        let g = BlockGraph::new(&king(21, 3));
        let best = block_ordering(&g).unwrap();
        assert!(is_permutation(&best));
        let natural: Vec<usize> = (0..g.len()).collect();
        let amd = amd_order(&g).unwrap();
        let nd = nested_dissection(&g);
        assert!(is_permutation(&amd) && is_permutation(&nd));
        let (cn, ca, cd) = (
            factor_cost(&g, &natural),
            factor_cost(&g, &amd),
            factor_cost(&g, &nd),
        );
        assert!(ca < cn && cd < cn, "natural {cn}, amd {ca}, nd {cd}");
        // Postordering keeps the fill.
        assert_eq!(factor_cost(&g, &best), ca.min(cd));
    }

    #[test]
    fn factor_cost_of_dense_block_is_the_dense_count() {
        // One block of 5: columns have 4, 3, 2, 1, 0 entries below the diagonal.
        let g = BlockGraph::new(&BlockPattern::dense(5).unwrap());
        assert_eq!(factor_cost(&g, &[0]), 10.0 + 6.0 + 3.0 + 1.0);
        // A path of 3 blocks of 1 in natural order: no fill, 1 + 1 + 0.
        let p = BlockPattern::new(&[1, 1, 1], [(0, 1), (1, 2)]).unwrap();
        let g = BlockGraph::new(&p);
        assert_eq!(factor_cost(&g, &[0, 1, 2]), 2.0);
        // Middle first: eliminating 1 couples 0 and 2 (fill), 3 + 1 + 0.
        assert_eq!(factor_cost(&g, &[1, 0, 2]), 4.0);
    }

    #[test]
    fn nested_dissection_handles_disconnected_graphs() {
        let p = BlockPattern::new(
            &[2; 30],
            (0..28).filter(|i| i % 10 != 9).map(|i| (i, i + 1)),
        )
        .unwrap();
        let nd = nested_dissection(&BlockGraph::new(&p));
        assert!(is_permutation(&nd));
    }
}
