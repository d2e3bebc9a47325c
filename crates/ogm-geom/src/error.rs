//! [`GeomError`]: everything that can go wrong in ogm-geom.

/// Everything that can go wrong in ogm-geom.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GeomError {
    /// A spline was built from an empty list of segments.
    #[error("a spline needs at least one segment")]
    EmptySpline,
    /// Segment `index` of a spline does not start where segment `index − 1` ends.
    #[error("spline segment {index} does not start where the previous one ends (gap {gap})")]
    SplineGap {
        /// The segment whose start does not meet its predecessor's end.
        index: usize,
        /// The distance between the two points.
        gap: f64,
    },
    /// Two sides of a Coons patch do not meet at a corner (within the tolerance).
    #[error("Coons patch sides do not meet at corner {corner}: gap {gap} > tolerance {tolerance}")]
    CornerMismatch {
        /// The corner, named by its parameters: `"(0,0)"`, `"(1,0)"`, `"(0,1)"`, `"(1,1)"`.
        corner: &'static str,
        /// The distance between the two side ends meeting there.
        gap: f64,
        /// The tolerance that was allowed.
        tolerance: f64,
    },
    /// An input that must be finite (a coordinate, a tolerance) is NaN or infinite.
    #[error("{0} is not finite")]
    NonFinite(&'static str),
    /// An option is out of its valid range.
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
    /// Point inversion: no point of the surface lies within the tolerance of the target;
    /// `distance` is the smallest distance found.
    #[error("point is not covered by the surface (closest found at distance {distance})")]
    Outside {
        /// The smallest distance from the target to a surface point that was found.
        distance: f64,
    },
    /// Point inversion: the Jacobian is singular wherever Newton was started (a degenerate
    /// surface, e.g. collapsed to a curve or a point).
    #[error("the surface is degenerate (singular Jacobian) near the target")]
    Singular,
    /// Point inversion: Newton did not reach the tolerance within the iteration limit.
    #[error("point inversion did not converge in {iterations} iterations (residual {residual})")]
    NoConvergence {
        /// The iteration limit that was reached.
        iterations: usize,
        /// The smallest residual `|S(u, v) − target|` reached.
        residual: f64,
    },
}
