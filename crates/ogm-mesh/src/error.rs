//! The error type of ogm-mesh.

/// Everything that can go wrong in ogm-mesh.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// A grid needs at least one patch in each direction and one point per grid node.
    #[error("invalid mesh grid: {0}")]
    Grid(String),
    /// Mesh-line parameters must be strictly increasing inside `(0, 1)`.
    #[error("invalid mesh-line parameter: {0}")]
    Parameter(String),
    /// A render was asked for a size that cannot be made.
    #[error("invalid render size: {0}")]
    RenderSize(String),
    /// Images or masks that should agree in size do not.
    #[error("size mismatch: {0}")]
    SizeMismatch(String),
}
