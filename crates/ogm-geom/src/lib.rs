//! Curve and patch mathematics for gradient meshes.
//!
//! - [`hermite`]: the cubic Hermite basis (paper Eq. 2, erratum 1 corrected) and
//!   [`Hermite`] segments, with exact conversion to and from cubic Béziers.
//! - [`FergusonPatch`]: the bicubic Hermite patch (Eq. 2–3), generic over what it carries
//!   ([`Vector`]: positions, colours), its Jacobian weights ([`PatchWeights`]) and exact
//!   conversion to and from tensor-product Bézier patches ([`BezierPatch`]) and the power
//!   basis ([`PowerPatch`]).
//! - [`BezierSpline`]: chains of kurbo cubic Béziers over one parameter `t ∈ [0, 1]`
//!   (evaluation, derivatives, nearest point, arc length, exact subdivision).
//! - [`CoonsPatch`]: the bilinearly blended Coons patch bounded by four splines (Sec. 4.3).
//! - [`Surface`]: the capability `(u, v) ↦ point, ∂/∂u, ∂/∂v` shared by both patch kinds,
//!   and point inversion on it ([`invert`], [`Inverter`]), which reports failure
//!   ([`GeomError`]) instead of returning garbage.
//!
//! This crate depends on no other ogm crate.
//!
//! ```
//! use glam::DVec2;
//! use ogm_geom::{Corner, FergusonPatch};
//! let c = |x: f64, y: f64| Corner { p: DVec2::new(x, y), du: DVec2::X, dv: DVec2::Y, twist: DVec2::ZERO };
//! let patch = FergusonPatch::new([c(0.0, 0.0), c(1.0, 0.0), c(0.0, 1.0), c(1.0, 1.0)]);
//! assert_eq!(patch.eval(1.0, 1.0), DVec2::new(1.0, 1.0));
//! assert!((patch.eval(0.5, 0.25) - DVec2::new(0.5, 0.25)).length() < 1e-12);
//! ```
//!
//! A Coons patch from four sides, and point inversion on it:
//!
//! ```
//! use glam::DVec2;
//! use ogm_geom::{invert, BezierSpline, CoonsPatch, InvertOptions, Surface};
//! let [p00, p10, p01, p11] = [(0.0, 0.0), (4.0, 0.0), (0.0, 3.0), (4.0, 3.0)].map(DVec2::from);
//! let line = BezierSpline::line;
//! let patch = CoonsPatch::try_new(line(p00, p10), line(p10, p11), line(p01, p11), line(p00, p01), 1e-9)?;
//! let target = patch.point(0.25, 0.5);
//! let (u, v) = invert(&patch, target, &InvertOptions::default())?;
//! assert!((u - 0.25).abs() < 1e-9 && (v - 0.5).abs() < 1e-9);
//! // A point off the patch is an error, not a guess.
//! assert!(invert(&patch, DVec2::new(5.0, 1.0), &InvertOptions::default()).is_err());
//! # Ok::<(), ogm_geom::GeomError>(())
//! ```

pub mod hermite;

mod coons;
mod error;
mod ferguson;
mod invert;
mod spline;
mod surface;
mod vector;

pub use crate::coons::CoonsPatch;
pub use crate::error::GeomError;
pub use crate::invert::{invert, InvertOptions, Inverter};
pub use crate::spline::BezierSpline;

pub use crate::ferguson::{
    bernstein, BezierPatch, Corner, FergusonPatch, PatchWeights, PowerPatch,
};
pub use crate::hermite::Hermite;
pub use crate::surface::Surface;
pub use crate::vector::{from_point, from_vec2, segment_distance, segment_param, to_point, Vector};

pub use glam;
pub use kurbo;
