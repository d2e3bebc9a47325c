//! The fixed block-sparsity pattern of a symmetric matrix such as `JᵀJ`.

use crate::SolveError;

/// Block-sparsity pattern of a symmetric matrix, upper triangle stored.
///
/// The unknowns are split into consecutive blocks of `sizes[b]` unknowns. A stored
/// block `(i, j)` always has `i <= j` (block row ≤ block column); the diagonal
/// blocks `(b, b)` are always present. Stored blocks are ordered by block column,
/// then block row, and each is laid out column-major (`rows_i × cols_j`) in one
/// flat value array: this is the storage of [`BlockSymMatrix`](crate::BlockSymMatrix).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockPattern {
    /// First unknown of each block, plus the total at the end.
    offsets: Vec<usize>,
    /// Start of each block column in `rows` / `value_offsets`.
    col_ptr: Vec<usize>,
    /// Block row of each stored block, sorted within its column.
    rows: Vec<usize>,
    /// Start of each stored block in the value array, plus the total at the end.
    value_offsets: Vec<usize>,
}

impl BlockPattern {
    /// Builds the pattern from block sizes and the coupled block pairs.
    ///
    /// Pairs may come in any order and orientation (`(i, j)` and `(j, i)` mean the
    /// same stored block `(min, max)`); duplicates are merged; diagonal blocks are
    /// added automatically.
    pub fn new(
        sizes: &[usize],
        pairs: impl IntoIterator<Item = (usize, usize)>,
    ) -> Result<Self, SolveError> {
        let blocks = sizes.len();
        if let Some(block) = sizes.iter().position(|&s| s == 0) {
            return Err(SolveError::EmptyBlock { block });
        }
        let mut offsets = Vec::with_capacity(blocks + 1);
        offsets.push(0);
        for &s in sizes {
            offsets.push(offsets.last().copied().unwrap_or(0) + s);
        }
        let mut cols: Vec<Vec<usize>> = (0..blocks).map(|b| vec![b]).collect();
        for (row, col) in pairs {
            if row >= blocks || col >= blocks {
                return Err(SolveError::BlockOutOfRange { row, col, blocks });
            }
            let (i, j) = if row <= col { (row, col) } else { (col, row) };
            cols[j].push(i);
        }
        let mut col_ptr = Vec::with_capacity(blocks + 1);
        let mut rows = Vec::new();
        let mut value_offsets = vec![0];
        col_ptr.push(0);
        for (j, mut c) in cols.into_iter().enumerate() {
            c.sort_unstable();
            c.dedup();
            for i in c {
                rows.push(i);
                let end = value_offsets.last().copied().unwrap_or(0) + sizes[i] * sizes[j];
                value_offsets.push(end);
            }
            col_ptr.push(rows.len());
        }
        Ok(Self {
            offsets,
            col_ptr,
            rows,
            value_offsets,
        })
    }

    /// A pattern with a single dense block of `n` unknowns (for small problems).
    pub fn dense(n: usize) -> Result<Self, SolveError> {
        Self::new(&[n], [])
    }

    /// Number of blocks.
    pub fn num_blocks(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Total number of unknowns.
    pub fn dim(&self) -> usize {
        self.offsets.last().copied().unwrap_or(0)
    }

    /// Number of unknowns in block `b`.
    pub fn block_size(&self, b: usize) -> usize {
        self.offsets[b + 1] - self.offsets[b]
    }

    /// First unknown of block `b` (so block `b` is `offset(b)..offset(b + 1)`).
    pub fn offset(&self, b: usize) -> usize {
        self.offsets[b]
    }

    /// Number of stored blocks (upper triangle including the diagonal).
    pub fn num_stored_blocks(&self) -> usize {
        self.rows.len()
    }

    /// Number of stored scalar values (all stored blocks, diagonal blocks in full).
    pub fn num_values(&self) -> usize {
        self.value_offsets.last().copied().unwrap_or(0)
    }

    /// Index of stored block `(i, j)`, `i <= j`; `None` if not in the pattern or if `i > j`.
    pub fn block_index(&self, i: usize, j: usize) -> Option<usize> {
        if i > j || j >= self.num_blocks() {
            return None;
        }
        let (lo, hi) = (self.col_ptr[j], self.col_ptr[j + 1]);
        self.rows[lo..hi].binary_search(&i).ok().map(|k| lo + k)
    }

    /// Block coordinates `(i, j)` of stored block `k`.
    pub fn block_coords(&self, k: usize) -> (usize, usize) {
        let j = self.col_ptr.partition_point(|&p| p <= k) - 1;
        (self.rows[k], j)
    }

    /// Range of stored block `k` in the flat value array (column-major `rows_i × cols_j`).
    pub fn value_range(&self, k: usize) -> core::ops::Range<usize> {
        self.value_offsets[k]..self.value_offsets[k + 1]
    }

    /// Stored blocks of block column `j`: indices `k` whose coordinates are `(rows, j)`.
    pub(crate) fn column_blocks(&self, j: usize) -> core::ops::Range<usize> {
        self.col_ptr[j]..self.col_ptr[j + 1]
    }

    /// Block row of stored block `k`.
    pub(crate) fn block_row(&self, k: usize) -> usize {
        self.rows[k]
    }
}
