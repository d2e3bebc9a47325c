//! Assembly of the Gauss–Newton system `JᵀJ`, `Jᵀr` over the unknowns: each patch's
//! data-term block chained to its local unknowns, the smoothness forms of patch pairs, and
//! the majorisation of couplings that fall outside the 3×3 point pattern.

use ogm_solve::BlockSymMatrix;
use rayon::prelude::*;

use super::data::q_geo;
use super::{Energy, LocalSystem, Rows};
use crate::fit::layout::CornerData;
use crate::fit::lin::Terms;

/// Patches whose dense local systems are made (in parallel) and added at a time.
const LOCAL_CHUNK: usize = 256;

impl Energy<'_> {
    /// A patch's local unknowns (the blocks of its four corner points `ids`, concatenated)
    /// and, for each of its 60 corner scalars (`q`, flattened corner by corner), the
    /// scalar's linear terms in those local unknowns.
    fn local_terms(&self, q: &[CornerData; 4], ids: &[usize; 4]) -> (Vec<usize>, [Terms; 60]) {
        let mut starts = [0; 4];
        let mut vars = Vec::with_capacity(4 * 17);
        for (k, &id) in ids.iter().enumerate() {
            starts[k] = vars.len();
            let o = self.layout.offset(id);
            vars.extend(o..o + self.layout.block_size(id));
        }
        let local = |var: usize| {
            (0..4)
                .find_map(|k| {
                    let o = self.layout.offset(ids[k]);
                    (o..o + self.layout.block_size(ids[k]))
                        .contains(&var)
                        .then(|| starts[k] + var - o)
                })
                .expect("a patch's data depend on its corners")
        };
        let mut scalars = q.iter().flat_map(|c| c.iter());
        let terms = std::array::from_fn(|_| {
            let l = scalars.next().expect("60 corner scalars");
            Terms::from_pairs(l.terms().map(|(v, c)| (local(v), c)))
        });
        (vars, terms)
    }

    /// Adds every addend `k·E_a H E_bᵀ` (and its transpose, unless `same`) into `JᵀJ`
    /// (upper block storage, column-major blocks): `h` is `n_a × n_b` (row-major) over the
    /// local unknowns of patches with corner points `ids_a` and `ids_b`
    /// ([`Self::local_terms`]). With `same` (`a = b`), `h` is symmetric and added once.
    ///
    /// The block columns are filled in parallel, each block summing its addends in their
    /// order (and, within one, corner pair by corner pair): the same sums as adding them
    /// one after another, for any thread count. A block of two points outside the pattern
    /// (two apart, coupled by a smoothness stencil across a patch border) is kept aside
    /// ([`Assembly`]), in the same order.
    fn add_blocks(&self, asm: &mut Assembly<'_>, addends: &[Addend<'_>]) {
        let sels: Vec<_> = addends
            .par_iter()
            .map(|d| (self.corner_rows(d.a), self.corner_rows(d.b)))
            .collect();
        let pattern = asm.jtj.pattern();
        // The addends each block column takes, in order; those with blocks outside.
        let mut touch: Vec<Vec<u32>> = vec![Vec::new(); pattern.num_blocks()];
        let mut far = Vec::new();
        for (s, d) in addends.iter().enumerate() {
            for (pa, pb) in Self::pairs(d) {
                let (lo, hi) = (pa.min(pb), pa.max(pb));
                if pa == pb || pattern.block_index(lo, hi).is_some() {
                    if touch[hi].last() != Some(&(s as u32)) {
                        touch[hi].push(s as u32);
                    }
                } else if far.last() != Some(&s) {
                    far.push(s);
                }
            }
        }
        let size = |id: usize| self.layout.block_size(id);
        asm.jtj.columns_mut().par_iter_mut().for_each(|col| {
            for &s in &touch[col.column()] {
                let (d, (sel_a, sel_b)) = (&addends[s as usize], &sels[s as usize]);
                Self::add_addend(d, sel_a, sel_b, size, col);
            }
        });
        let mut aside = Far {
            pattern: asm.jtj.pattern(),
            far: &mut asm.far,
            size,
        };
        for s in far {
            let (d, (sel_a, sel_b)) = (&addends[s], &sels[s]);
            Self::add_addend(d, sel_a, sel_b, size, &mut aside);
        }
    }

    /// The corner-point pairs `(p_a, p_b)` of an addend that give a block (the mirror of an
    /// upper block of a symmetric `h` gives none), in the order they are added.
    fn pairs<'d>(d: &'d Addend<'_>) -> impl Iterator<Item = (usize, usize)> + 'd {
        d.a.0.iter().flat_map(move |&pa| {
            d.b.0
                .iter()
                .map(move |&pb| (pa, pb))
                .filter(move |&(pa, pb)| !(d.same && pa > pb))
        })
    }

    /// Adds the addend's entries into the blocks `block(lo, hi)` gives (`None`: not here).
    fn add_addend(
        d: &Addend<'_>,
        sel_a: &[Vec<(usize, usize)>; 4],
        sel_b: &[Vec<(usize, usize)>; 4],
        size: impl Fn(usize) -> usize,
        blocks: &mut impl Blocks,
    ) {
        let (h, k) = (d.h, d.k);
        let nb = sel_b.iter().map(Vec::len).sum::<usize>();
        for (ka, ea) in sel_a.iter().enumerate() {
            for (kb, eb) in sel_b.iter().enumerate() {
                let (pa, pb) = (d.a.0[ka], d.b.0[kb]);
                if d.same && pa > pb {
                    // The mirror of an upper block of a symmetric `h`.
                    continue;
                }
                let Some(block) = blocks.block(pa.min(pb), pa.max(pb)) else {
                    continue;
                };
                let (ra, rb) = (size(pa), size(pb));
                // Each entry `(r, c)` of the block takes `k·h[ia][ib]`.
                for &(ia, r) in ea {
                    let hr = &h[ia * nb..(ia + 1) * nb];
                    if pa == pb {
                        // The same point: its diagonal block (stored whole), where for two
                        // different patches H and Hᵀ meet.
                        for &(ib, c) in eb {
                            let v = k * hr[ib];
                            block[c * ra + r] += v;
                            if !d.same {
                                block[r * ra + c] += v;
                            }
                        }
                    } else if pa < pb {
                        for &(ib, c) in eb {
                            block[c * ra + r] += k * hr[ib];
                        }
                    } else {
                        let row = &mut block[r * rb..(r + 1) * rb];
                        for &(ib, c) in eb {
                            row[c] += k * hr[ib];
                        }
                    }
                }
            }
        }
    }

    /// The rows of `h` that belong to each corner point: `(row of h, row in the point's
    /// block)`, from the local unknowns listed (all of them if `None`).
    fn corner_rows(&self, (ids, rows): Rows<'_>) -> [Vec<(usize, usize)>; 4] {
        let mut out: [Vec<(usize, usize)>; 4] = Default::default();
        let mut start = 0;
        let mut at = 0;
        for (k, &id) in ids.iter().enumerate() {
            let n = self.layout.block_size(id);
            match rows {
                None => out[k].extend((0..n).map(|r| (start + r, r))),
                Some(rows) => {
                    while at < rows.len() && rows[at] < start + n {
                        out[k].push((at, rows[at] - start));
                        at += 1;
                    }
                }
            }
            start += n;
        }
        out
    }

    pub(super) fn assemble(
        &self,
        x: &[f64],
        jtj: &mut BlockSymMatrix,
        jtr: &mut [f64],
    ) -> Option<f64> {
        if !self.layout.border_ordered(x) || x.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let dw = self.data_weight;
        let corners = self.all_corners(x);
        // Per patch, in parallel: the local system over the patch's unknowns, made and
        // added into `JᵀJ` chunk by chunk (in patch order, so the sums are the same for any
        // thread count) so that only one chunk's dense blocks are held at a time. On a fold
        // the matrix is left half-assembled and `None` returned: the solver discards it.
        let mut asm = Assembly {
            jtj,
            far: Default::default(),
        };
        let mut cost = 0.0;
        let mut locals: Vec<LocalSystem> = Vec::with_capacity(corners.len());
        for (c, chunk) in corners.chunks(LOCAL_CHUNK).enumerate() {
            let made: Option<Vec<LocalSystem>> = chunk
                .par_iter()
                .enumerate()
                .map(|(i, (q, ids))| {
                    let p = c * LOCAL_CHUNK + i;
                    let sums = self.patch_sums(q, p, true)?;
                    let gq = Self::q_gradient(&sums);
                    let (vars, terms) = self.local_terms(q, ids);
                    let nl = vars.len();
                    // M = Lᵀ Hq (nl × 60), a row of Hq at a time, then H = M L.
                    let mut m = vec![0.0; nl * 60];
                    let mut hq = [0.0; 60];
                    for i in 0..60 {
                        if terms[i].is_empty() {
                            continue;
                        }
                        Self::q_row(&sums, i, &mut hq);
                        for &(a, ca) in &terms[i] {
                            for j in 0..60 {
                                m[a * 60 + j] += ca * hq[j];
                            }
                        }
                    }
                    // H[a][b] = Σ_j M[a][j]·L[j][b], over the scalars `j` that depend on
                    // `b` in increasing order: each entry summed once, in place. Only
                    // the blocks that `add_blocks` reads (H is symmetric, added once:
                    // corner pairs whose first point is not after the second); the
                    // others stay 0.
                    let by_unknown = by_unknown(&terms, nl);
                    let sizes = ids.map(|id| self.layout.block_size(id));
                    let mut h = Vec::with_capacity(nl * nl);
                    let mut rows = m.chunks_exact(60);
                    for (&pa, &na) in ids.iter().zip(&sizes) {
                        for ma in rows.by_ref().take(na) {
                            let mut cols = by_unknown.as_slice();
                            for (&pb, &nb) in ids.iter().zip(&sizes) {
                                let (these, rest) = cols.split_at(nb);
                                cols = rest;
                                if pa > pb {
                                    h.extend(std::iter::repeat_n(0.0, nb));
                                    continue;
                                }
                                h.extend(these.iter().map(|list| {
                                    list.iter().fold(0.0, |sum, &(j, cb)| sum + ma[j] * cb)
                                }));
                            }
                        }
                    }
                    let mut g = vec![0.0; nl];
                    for i in 0..60 {
                        for &(a, ca) in &terms[i] {
                            g[a] += ca * gq[i];
                        }
                    }
                    let mut geo_rows: Vec<usize> = (0..24)
                        .flat_map(|n| terms[q_geo(n / 2, n % 2)].iter().map(|t| t.0))
                        .collect();
                    geo_rows.sort_unstable();
                    geo_rows.dedup();
                    let geo_terms = std::array::from_fn(|n| {
                        Terms::from_pairs(
                            terms[q_geo(n / 2, n % 2)]
                                .iter()
                                .map(|&(l, c)| (geo_rows.binary_search(&l).expect("listed"), c)),
                        )
                    });
                    Some(LocalSystem {
                        vars,
                        geo_rows,
                        geo_terms,
                        h,
                        g,
                        cost: sums.cost + sums.extra_cost,
                    })
                })
                .collect();
            let made = made?;
            let addends: Vec<Addend<'_>> = made
                .iter()
                .zip(chunk)
                .map(|(l, (_, ids))| Addend {
                    a: (ids, None),
                    b: (ids, None),
                    h: &l.h,
                    same: true,
                    k: dw,
                })
                .collect();
            self.add_blocks(&mut asm, &addends);
            for mut l in made {
                cost += l.cost;
                for (&v, &g) in l.vars.iter().zip(&l.g) {
                    jtr[v] += dw * g;
                }
                l.h = Vec::new();
                locals.push(l);
            }
        }
        let mut f = 0.5 * dw * cost;
        // Smoothness: per pair of patches `(a, b)`, `L_aᵀ S_ab L_b` (and the gradient
        // `L_aᵀ S_ab q_b`, `L_bᵀ S_abᵀ q_a`) in the patches' local unknowns, in parallel by
        // chunks, added in pair order.
        let sw = self.smooth_weight;
        if sw > 0.0 {
            f += self.smooth_cost(&corners);
            for chunk in self.smooth_pairs.chunks(256) {
                let systems: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = chunk
                    .par_iter()
                    .map(|(pa, pb, s)| {
                        let (la, lb) = (&locals[*pa], &locals[*pb]);
                        let (qa, qb) = (&corners[*pa].0, &corners[*pb].0);
                        let value = |q: &[CornerData; 4], i: usize, d: usize| {
                            q[i / 3][2 * (i % 3) + d].value
                        };
                        let (na, nb) = (la.geo_rows.len(), lb.geo_rows.len());
                        let mut m = vec![0.0; na * nb];
                        let mut ga = vec![0.0; na];
                        let mut gb = vec![0.0; nb];
                        let mut t = vec![0.0; 12 * nb];
                        for d in 0..2 {
                            // T = S L_b (12 × nb), then M += L_aᵀ T.
                            t.fill(0.0);
                            for j in 0..12 {
                                for &(b, cb) in &lb.geo_terms[2 * j + d] {
                                    for i in 0..12 {
                                        t[i * nb + b] += s[i][j] * cb;
                                    }
                                }
                            }
                            for i in 0..12 {
                                let sq: f64 = (0..12).map(|j| s[i][j] * value(qb, j, d)).sum();
                                for &(a, ca) in &la.geo_terms[2 * i + d] {
                                    ga[a] += ca * sq;
                                    for b in 0..nb {
                                        m[a * nb + b] += ca * t[i * nb + b];
                                    }
                                }
                                if pa != pb {
                                    let sq: f64 = (0..12).map(|j| s[j][i] * value(qa, j, d)).sum();
                                    for &(b, cb) in &lb.geo_terms[2 * i + d] {
                                        gb[b] += cb * sq;
                                    }
                                }
                            }
                        }
                        (m, ga, gb)
                    })
                    .collect();
                let mut addends = Vec::with_capacity(chunk.len());
                for ((pa, pb, _), (m, ga, gb)) in chunk.iter().zip(&systems) {
                    let (la, lb) = (&locals[*pa], &locals[*pb]);
                    for (&row, g) in la.geo_rows.iter().zip(ga) {
                        jtr[la.vars[row]] += sw * g;
                    }
                    if pa != pb {
                        for (&row, g) in lb.geo_rows.iter().zip(gb) {
                            jtr[lb.vars[row]] += sw * g;
                        }
                    }
                    addends.push(Addend {
                        a: (&corners[*pa].1, Some(la.geo_rows.as_slice())),
                        b: (&corners[*pb].1, Some(lb.geo_rows.as_slice())),
                        h: m,
                        same: pa == pb,
                        k: sw,
                    });
                }
                self.add_blocks(&mut asm, &addends);
            }
        }
        asm.finish();
        Some(f)
    }
}

/// Per local unknown `b` (of `nl`), the corner scalars `j` that depend on it and their
/// coefficients, `j` increasing: the columns of `L` in `q = L·x`.
fn by_unknown(terms: &[Terms; 60], nl: usize) -> Vec<Vec<(usize, f64)>> {
    let mut out = vec![Vec::new(); nl];
    for (j, t) in terms.iter().enumerate() {
        for &(b, cb) in t {
            out[b].push((j, cb));
        }
    }
    out
}

/// Where [`Energy::add_blocks`] adds: the blocks `(lo, hi)` that are here, or `None`.
trait Blocks {
    fn block(&mut self, lo: usize, hi: usize) -> Option<&mut [f64]>;
}

/// One block column of `JᵀJ`: its blocks in the pattern.
impl Blocks for ogm_solve::BlockColumnMut<'_> {
    fn block(&mut self, lo: usize, hi: usize) -> Option<&mut [f64]> {
        if hi == self.column() {
            self.block_mut(lo)
        } else {
            None
        }
    }
}

/// The blocks outside the pattern, summed aside ([`Assembly`]).
struct Far<'a, S> {
    pattern: &'a ogm_solve::BlockPattern,
    far: &'a mut std::collections::BTreeMap<(usize, usize), Vec<f64>>,
    size: S,
}

impl<S: Fn(usize) -> usize> Blocks for Far<'_, S> {
    fn block(&mut self, lo: usize, hi: usize) -> Option<&mut [f64]> {
        if lo == hi || self.pattern.block_index(lo, hi).is_some() {
            return None;
        }
        let n = (self.size)(lo) * (self.size)(hi);
        Some(self.far.entry((lo, hi)).or_insert_with(|| vec![0.0; n]))
    }
}

/// `k·E_a H E_bᵀ` to add into `JᵀJ` ([`Energy::add_blocks`]).
struct Addend<'s> {
    a: Rows<'s>,
    b: Rows<'s>,
    h: &'s [f64],
    same: bool,
    k: f64,
}

/// `JᵀJ` under assembly: blocks inside the pattern go straight into the matrix; blocks
/// outside it (points two apart, coupled by smoothness across a patch border) are summed
/// aside, by `(lower, higher)` point, column-major, and majorised at the end.
struct Assembly<'m> {
    jtj: &'m mut BlockSymMatrix,
    far: std::collections::BTreeMap<(usize, usize), Vec<f64>>,
}

impl Assembly<'_> {
    /// Moves the blocks outside the pattern onto the diagonal: each entry `a` of a far
    /// block (with its mirror) becomes `|a|` on both its diagonal entries, since
    /// `[[|a|, 0], [0, |a|]] − [[0, a], [a, 0]] ⪰ 0`. The model `JᵀJ` then bounds the
    /// exact Gauss–Newton matrix from above (steps come out a little shorter) and keeps
    /// the pattern of 3×3 point neighbourhoods, while the cost and the gradient stay exact.
    fn finish(self) {
        let jtj = self.jtj;
        for ((lo, hi), block) in self.far {
            let (nl, nh) = (jtj.pattern().block_size(lo), jtj.pattern().block_size(hi));
            let mut dl = vec![0.0; nl];
            let mut dh = vec![0.0; nh];
            for c in 0..nh {
                for r in 0..nl {
                    let v = block[c * nl + r].abs();
                    dl[r] += v;
                    dh[c] += v;
                }
            }
            for (p, d) in [(lo, dl), (hi, dh)] {
                let n = d.len();
                let diag = jtj.block_mut(p, p).expect("diagonal blocks exist");
                for (r, v) in d.into_iter().enumerate() {
                    diag[r * n + r] += v;
                }
            }
        }
    }
}
