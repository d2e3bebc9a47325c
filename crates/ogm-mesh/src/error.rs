//! The error type of ogm-mesh: [`MeshError`], with the structured causes of a failed fit
//! ([`StartProblem`]) and of a refused option ([`MeshError::InvalidOption`]).

use std::fmt;

use crate::ObjectSource;

/// Everything that can go wrong in ogm-mesh.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// A grid needs at least one patch in each direction.
    #[error("invalid mesh grid: a mesh needs at least 1x1 patches, got {cols}x{rows}")]
    EmptyGrid {
        /// Patches along `u`.
        cols: usize,
        /// Patches along `v`.
        rows: usize,
    },
    /// A grid's point list does not have one point per grid node.
    #[error("invalid mesh grid: a {cols}x{rows} mesh needs {expected} points, got {got}")]
    PointCount {
        /// Patches along `u`.
        cols: usize,
        /// Patches along `v`.
        rows: usize,
        /// `(cols + 1)·(rows + 1)`.
        expected: usize,
        /// Points given.
        got: usize,
    },
    /// A mesh object's border parameters do not match its grid.
    #[error("invalid mesh object: its mesh, grid and border parameters disagree")]
    BorderMismatch,
    /// Mesh-line parameters must be strictly increasing inside `(0, 1)`.
    #[error("invalid mesh-line parameter: {0}")]
    Parameter(String),
    /// An option is out of its range; the message names the option and the range.
    #[error("invalid option {name} = {value}: {expected}")]
    InvalidOption {
        /// The option, as a field path such as `fit.lambda`.
        name: &'static str,
        /// The value given.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
    /// An object mask or boundary cannot seed a mesh: empty, too small or too thin for the
    /// grid, with holes when filling is refused, or a boundary that cannot be split into
    /// four sides.
    #[error("{0}")]
    Object(String),
    /// User guidance is unusable: a coordinate that is not finite, a boundary that encloses
    /// no area ([`Guides::check`](crate::Guides::check)).
    #[error("guides: {0}")]
    Guides(String),
    /// Something failed for one of several objects.
    #[error("object {}{}: {source}", .object + 1, .from.map_or(String::new(), |m| format!(" ({m})")))]
    InObject {
        /// The object, counted from 0 in paint order.
        object: usize,
        /// The mask it came from, where that is known.
        from: Option<ObjectSource>,
        /// What failed.
        source: Box<MeshError>,
    },
    /// A mask given as an object has no object pixel.
    #[error("{mask} is empty")]
    EmptyMask {
        /// Which mask.
        mask: ObjectSource,
    },
    /// A side of an object's boundary is too short for the grid's patches along it.
    #[error("the {side} side is {length:.1} px long, too short for {patches} patches of at least {min_patch_size} px: use a coarser grid")]
    SideTooShort {
        /// `"top"`, `"right"`, `"bottom"` or `"left"`.
        side: &'static str,
        /// Its length, pixels.
        length: f64,
        /// The patches it would carry.
        patches: usize,
        /// The smallest patch side allowed, pixels.
        min_patch_size: f64,
    },
    /// The mesh handed to the fit cannot start it at pyramid level `level`.
    #[error("cannot fit this mesh at level {level}: {problem}")]
    BadStart {
        /// The pyramid level (0 = full resolution).
        level: usize,
        /// What is wrong with it.
        problem: StartProblem,
    },
    /// A mesh has more control points than the fit takes on ([`FitOptions::max_points`]).
    ///
    /// [`FitOptions::max_points`]: crate::fit::FitOptions::max_points
    #[error("the mesh has {points} points, more than the fit's limit of {limit} (memory grows faster than the mesh): use a coarser grid")]
    TooLarge {
        /// The mesh's points.
        points: usize,
        /// The limit.
        limit: usize,
    },
    /// No artwork of a size budget's runs was within it
    /// ([`vectorize_within_size`](crate::pipeline::vectorize_within_size)).
    #[error("the smallest artwork made measures {smallest}, more than the limit of {limit}")]
    OverSize {
        /// The smallest size made.
        smallest: usize,
        /// The limit.
        limit: usize,
    },
    /// The Levenberg–Marquardt solver failed.
    #[error("the solver failed: {0}")]
    Solve(#[from] ogm_solve::SolveError),
    /// A geometric construction failed (a Coons patch, a point inversion).
    #[error("geometry: {0}")]
    Geometry(#[from] ogm_geom::GeomError),
    /// A pixel operation failed (contour tracing, foreground estimation, pyramids).
    #[error("raster: {0}")]
    Raster(#[from] ogm_raster::RasterError),
    /// A render was asked for a size that cannot be made.
    #[error("invalid render size: {0}")]
    RenderSize(String),
    /// Images or masks that should agree in size do not.
    #[error("size mismatch: {0}")]
    SizeMismatch(String),
}

impl MeshError {
    pub(crate) fn in_object(object: usize, from: Option<ObjectSource>, source: MeshError) -> Self {
        Self::InObject {
            object,
            from,
            source: Box::new(source),
        }
    }

    pub(crate) fn invalid_option(
        name: &'static str,
        value: impl fmt::Display,
        expected: &'static str,
    ) -> Self {
        Self::InvalidOption {
            name,
            value: value.to_string(),
            expected,
        }
    }
}

/// Why a mesh cannot start the fit ([`MeshError::BadStart`]).
#[derive(Clone, Debug, PartialEq)]
pub enum StartProblem {
    /// An unknown (a coordinate, tangent or colour) is NaN or infinite.
    NonFinite {
        /// Its index in the unknown vector.
        unknown: usize,
    },
    /// Border points are out of order along a side of the boundary.
    BorderOrder,
    /// A patch folds: its Jacobian is not positive at a point of the fold grid.
    Fold {
        /// The patch's column.
        col: usize,
        /// The patch's row.
        row: usize,
    },
    /// A patch's data error is not finite.
    NonFiniteError {
        /// The patch's column.
        col: usize,
        /// The patch's row.
        row: usize,
    },
}

impl fmt::Display for StartProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { unknown } => write!(f, "unknown {unknown} is not finite"),
            Self::BorderOrder => write!(f, "border points are out of order along a side"),
            Self::Fold { col, row } => write!(
                f,
                "patch ({col}, {row}) folds (its Jacobian is not positive)"
            ),
            Self::NonFiniteError { col, row } => {
                write!(f, "patch ({col}, {row}) has a non-finite error")
            }
        }
    }
}
