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
    /// An object mask or boundary cannot seed a mesh: empty, too small or too thin for the
    /// grid, with holes when filling is refused, or a boundary that cannot be split into
    /// four sides.
    #[error("{0}")]
    Object(String),
    /// A guidance file (SVG or JSON) is malformed; the message names the element.
    #[error("guides: {0}")]
    Guides(String),
    /// A geometric construction failed (a Coons patch, a point inversion).
    #[error("geometry: {0}")]
    Geometry(#[from] ogm_geom::GeomError),
    /// A pixel operation failed (contour tracing, foreground estimation).
    #[error("raster: {0}")]
    Raster(#[from] ogm_raster::RasterError),
    /// A render was asked for a size that cannot be made.
    #[error("invalid render size: {0}")]
    RenderSize(String),
    /// Images or masks that should agree in size do not.
    #[error("size mismatch: {0}")]
    SizeMismatch(String),
}
