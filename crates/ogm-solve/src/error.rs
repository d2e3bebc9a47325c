//! The crate's error type.

/// Everything that can go wrong in `ogm-solve`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// A block of the pattern has zero unknowns.
    #[error("block {block} has zero unknowns")]
    EmptyBlock {
        /// Index of the offending block.
        block: usize,
    },
    /// A block pair names a block that does not exist.
    #[error("block pair ({row}, {col}) is out of range for {blocks} blocks")]
    BlockOutOfRange {
        /// Block row of the pair.
        row: usize,
        /// Block column of the pair.
        col: usize,
        /// Number of blocks in the pattern.
        blocks: usize,
    },
    /// A residual block lists the same parameter block twice.
    #[error("residual block {residual_block} lists a parameter block twice")]
    DuplicateBlock {
        /// Index of the offending residual block.
        residual_block: usize,
    },
    /// A vector or slice does not have the length the pattern implies.
    #[error("dimension mismatch: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Length required by the pattern or problem.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// The problem reported its starting point invalid, or a non-finite cost,
    /// gradient or normal matrix there.
    #[error("the starting point is invalid or gives non-finite values")]
    InvalidStart,
    /// The matrix handed to the Cholesky factorisation is not numerically
    /// positive definite.
    #[error("matrix is not positive definite (pivot {pivot})")]
    NotPositiveDefinite {
        /// Index (in the fill-reducing order) of the first failing pivot.
        pivot: usize,
    },
    /// The sparse symbolic analysis failed (out of memory or index overflow).
    #[error("symbolic factorisation failed: {0}")]
    Symbolic(String),
    /// An option is out of its valid range.
    #[error("invalid option: {0}")]
    InvalidOptions(&'static str),
}
