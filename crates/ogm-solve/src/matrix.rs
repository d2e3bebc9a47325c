//! Symmetric block-sparse matrix (upper blocks stored), the storage of `JᵀJ`.

use crate::{BlockPattern, SolveError};

/// A symmetric matrix with a fixed [`BlockPattern`], upper blocks stored.
///
/// Storage convention (what a problem filling `JᵀJ` must know):
/// - only blocks `(i, j)` with `i <= j` exist; the contribution `J_iᵀ J_j` of a
///   residual touching blocks `i > j` goes, transposed, into block `(j, i)`;
/// - each block is column-major, `rows_i × cols_j`: entry `(r, c)` at `r + c·rows_i`;
/// - of a diagonal block only the upper triangle (`r <= c`) is read: filling the whole
///   block (the natural `J_bᵀ J_b`) is fine, the strict lower part is ignored.
///
/// For parallel accumulation take the flat array with [`values_mut`](Self::values_mut)
/// and each block's range from [`BlockPattern::value_range`]; a deterministic order of
/// summation per block is the caller's business (see the crate docs).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockSymMatrix {
    pattern: BlockPattern,
    values: Vec<f64>,
}

impl BlockSymMatrix {
    /// The zero matrix with this pattern.
    pub fn zeros(pattern: BlockPattern) -> Self {
        let values = vec![0.0; pattern.num_values()];
        Self { pattern, values }
    }

    /// The pattern.
    pub fn pattern(&self) -> &BlockPattern {
        &self.pattern
    }

    /// Sets every value to zero.
    pub fn set_zero(&mut self) {
        self.values.fill(0.0);
    }

    /// All stored values (blocks in pattern order).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// All stored values, mutable (blocks in pattern order).
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// Block `(i, j)`, `i <= j`, column-major; `None` if not in the pattern.
    pub fn block(&self, i: usize, j: usize) -> Option<&[f64]> {
        let k = self.pattern.block_index(i, j)?;
        Some(&self.values[self.pattern.value_range(k)])
    }

    /// Block `(i, j)`, `i <= j`, column-major, mutable; `None` if not in the pattern.
    pub fn block_mut(&mut self, i: usize, j: usize) -> Option<&mut [f64]> {
        let k = self.pattern.block_index(i, j)?;
        let range = self.pattern.value_range(k);
        Some(&mut self.values[range])
    }

    /// The stored values cut by block column: item `j` holds the blocks `(i, j)`, `i ≤ j`,
    /// of column `j`. The columns are disjoint, so they can be filled in parallel, each in
    /// an order of its own (the same for any thread count).
    pub fn columns_mut(&mut self) -> Vec<BlockColumnMut<'_>> {
        let Self { pattern, values } = self;
        let pattern = &*pattern;
        let mut rest: &mut [f64] = values;
        let mut out = Vec::with_capacity(pattern.num_blocks());
        for column in 0..pattern.num_blocks() {
            // Never empty: the diagonal block is always stored.
            let blocks = pattern.column_blocks(column);
            let start = pattern.value_range(blocks.start).start;
            let end = pattern.value_range(blocks.end - 1).end;
            let (values, tail) = std::mem::take(&mut rest).split_at_mut(end - start);
            rest = tail;
            out.push(BlockColumnMut {
                pattern,
                column,
                start,
                values,
            });
        }
        out
    }

    /// Entry `(r, c)` of the full symmetric matrix (zero outside the pattern).
    pub fn get(&self, r: usize, c: usize) -> f64 {
        let (r, c) = if r <= c { (r, c) } else { (c, r) };
        let bi = self.block_of(r);
        let bj = self.block_of(c);
        let (lr, lc) = (r - self.pattern.offset(bi), c - self.pattern.offset(bj));
        match self.block(bi, bj) {
            Some(b) => b[lr + lc * self.pattern.block_size(bi)],
            None => 0.0,
        }
    }

    /// Diagonal of the matrix.
    pub fn diagonal(&self) -> Vec<f64> {
        let p = &self.pattern;
        let mut d = Vec::with_capacity(p.dim());
        for b in 0..p.num_blocks() {
            let k = p
                .block_index(b, b)
                .unwrap_or_else(|| unreachable!("diagonal block"));
            let blk = &self.values[p.value_range(k)];
            let s = p.block_size(b);
            d.extend((0..s).map(|c| blk[c + c * s]));
        }
        d
    }

    /// `y = A·x` with the full symmetric `A` (upper blocks mirrored).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) -> Result<(), SolveError> {
        let p = &self.pattern;
        for v in [x.len(), y.len()] {
            if v != p.dim() {
                return Err(SolveError::DimensionMismatch {
                    expected: p.dim(),
                    found: v,
                });
            }
        }
        y.fill(0.0);
        for j in 0..p.num_blocks() {
            let (oj, sj) = (p.offset(j), p.block_size(j));
            for k in p.column_blocks(j) {
                let i = p.block_row(k);
                let (oi, si) = (p.offset(i), p.block_size(i));
                let blk = &self.values[p.value_range(k)];
                for c in 0..sj {
                    for r in 0..si {
                        if i == j && r > c {
                            continue;
                        }
                        let a = blk[r + c * si];
                        y[oi + r] += a * x[oj + c];
                        if i != j || r != c {
                            y[oj + c] += a * x[oi + r];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    fn block_of(&self, unknown: usize) -> usize {
        let p = &self.pattern;
        let mut lo = 0;
        let mut hi = p.num_blocks();
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if p.offset(mid) <= unknown {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// One block column of a [`BlockSymMatrix`], mutable ([`BlockSymMatrix::columns_mut`]).
#[derive(Debug)]
pub struct BlockColumnMut<'m> {
    pattern: &'m BlockPattern,
    column: usize,
    /// Where the column's values start in the matrix's value array.
    start: usize,
    values: &'m mut [f64],
}

impl BlockColumnMut<'_> {
    /// The block column `j`.
    pub fn column(&self) -> usize {
        self.column
    }

    /// Block `(i, j)` of this column, `i ≤ j`, column-major, mutable; `None` if not in the
    /// pattern.
    pub fn block_mut(&mut self, i: usize) -> Option<&mut [f64]> {
        let k = self.pattern.block_index(i, self.column)?;
        let r = self.pattern.value_range(k);
        Some(&mut self.values[r.start - self.start..r.end - self.start])
    }
}
