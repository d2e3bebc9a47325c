//! The gradient mesh: its model, its renderer, object initialisation, the fit, and the
//! whole vectorization as one call.
//!
//! ```
//! use std::ops::ControlFlow;
//! use ogm_mesh::{raster::Image, vectorize, Guides, Objects, VectorizeOptions};
//!
//! // A 40×40 image: a radial shading, as a photo of a smooth object might have.
//! let mut image = Image::new(40, 40, 3);
//! for y in 0..40 {
//!     for x in 0..40 {
//!         let d = ((x as f32 - 14.0).powi(2) + (y as f32 - 16.0).powi(2)).sqrt() / 40.0;
//!         image.pixel_mut(x, y).copy_from_slice(&[0.9 - d, 0.4 - 0.3 * d, 0.2]);
//!     }
//! }
//! let mut options = VectorizeOptions::default();
//! (options.init.cols, options.init.rows) = (4, 4);
//! let done = vectorize(&image, Objects::Auto, &Guides::default(), &options, |_| {
//!     ControlFlow::Continue(())
//! })?;
//! let rendered = done.artwork.render_at_scale(1.0)?;
//! let fitted = done.metrics(&image, &rendered)?;
//! options.fit.iterations = 0; // the initial mesh, unfitted
//! let initial = vectorize(&image, Objects::Auto, &Guides::default(), &options, |_| {
//!     ControlFlow::Continue(())
//! })?;
//! let before = initial.metrics(&image, &initial.artwork.render_at_scale(1.0)?)?;
//! assert!(fitted.psnr > before.psnr, "{} dB after, {} dB before", fitted.psnr, before.psnr);
//! # Ok::<(), ogm_mesh::MeshError>(())
//! ```
//!
//! The crate by layer, each a folder (`docs/architecture.md`):
//!
//! - **model** — [`GradientMesh`] / [`ControlPoint`]: a grid of Ferguson patches whose
//!   points carry the paper's variables (Sec. 3.1); construction from a surface such as a
//!   Coons patch ([`GradientMesh::even`], [`GradientMesh::from_surface`], Sec. 4.3), colour
//!   derivatives by monotone cubic interpolation ([`monotone_slopes`]), exact mesh-line
//!   insertion ([`GradientMesh::insert_u_line`]); [`MeshObject`], a mesh with its boundary
//!   splines; [`Artwork`], several meshes on a canvas in paint order.
//! - **render** — [`render`](render()): exact rasterisation with PDF's fold rule and
//!   anti-aliased outlines; a mesh-line [`overlay`](overlay()) to look at meshes.
//! - [`init`] — objects to initial meshes (Sec. 4.3, `docs/init.md`): boundary tracing,
//!   smoothing, four sides and their least-squares Bézier fit ([`fit_boundary`]), the Coons
//!   patch and mesh ([`initial_object_with`]), user guidance ([`Guides`]), several objects
//!   in paint order ([`initial_objects`], [`masks_from_labels`]).
//! - [`fit`] — optimised gradient meshes by coarse-to-fine sparse Levenberg–Marquardt
//!   (Sec. 4.1; `docs/fit.md`).
//! - [`pipeline`] — [`vectorize`]: image + objects + guides + options → fitted artwork and
//!   a report per object.
//! - [`metrics`] — the project's image-space error measures (`docs/metrics.md`).

mod error;
pub mod fit;
pub mod init;
pub mod metrics;
mod model;
pub mod pipeline;
mod render;
pub mod samples;

pub use crate::error::{MeshError, StartProblem};
pub use crate::init::boundary::{
    fit_boundary, fit_side, principal_axes, signed_area, smooth_closed, split_sides,
    trace_boundary, Axes, BoundaryFit, BoundaryOptions, SideFit,
};
pub use crate::init::{
    initial_mesh, initial_object, initial_object_with, initial_objects, masks_from_labels,
    polygon_mask, region_masks, Click, Detail, Guides, InitOptions, InitWarning, Initial, LineKind,
    ObjectSource, Part, RegionMasks, RegionOptions, CORNER_ZONE,
};
pub use crate::model::{check_topology, interpolate, interpolate_artwork, TopologyMismatch};
pub use crate::model::{monotone_slopes, Artwork, ControlPoint, GradientMesh, MeshObject};
pub use crate::pipeline::{vectorize, Objects, Vectorization, VectorizeOptions};
pub use crate::render::{
    locate, overlay, render, OverlayOptions, RenderOptions, Renderer, Seen, MAX_RENDER_SIDE,
};

pub use ogm_geom as geom;
pub use ogm_raster as raster;
