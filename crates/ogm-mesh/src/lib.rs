//! The gradient mesh: its model, its renderer, object initialisation, and the fit.
//!
//! - [`GradientMesh`] / [`ControlPoint`]: a grid of Ferguson patches whose points carry the
//!   paper's variables (Sec. 3.1); [`Artwork`]: several meshes on a canvas, in paint order.
//! - Construction from a surface such as a Coons patch ([`GradientMesh::even`],
//!   [`GradientMesh::from_surface`], Sec. 4.3), colour derivatives by monotone cubic
//!   interpolation ([`monotone_slopes`]), exact mesh-line insertion
//!   ([`GradientMesh::insert_u_line`]).
//! - Initialisation from objects (Sec. 4.3, `docs/init.md`): boundary tracing, smoothing,
//!   four sides and their least-squares Bézier fit ([`fit_boundary`]), the Coons patch and
//!   mesh ([`initial_object_with`]), user guidance ([`Guides`]; `ogm-io` reads guide
//!   files, SVG or JSON), several
//!   objects in paint order ([`initial_objects`], [`masks_from_labels`]), and a mesh-line
//!   [`overlay`](overlay()) to look at them.
//! - [`render`](render()): exact rasterisation with PDF's fold rule and anti-aliased outlines.
//! - [`metrics`]: the project's image-space error measures (`docs/metrics.md`).
//! - [`fit`]: optimised gradient meshes by coarse-to-fine sparse Levenberg–Marquardt
//!   (Sec. 4.1; `docs/fit.md`), [`MeshObject`] being a mesh with its boundary splines.

mod artwork;
mod boundary;
mod build;
mod coverage;
mod error;
pub mod fit;
mod guides;
mod init;
mod insert;
mod mesh;
pub mod metrics;
mod monotone;
mod object;
mod objects;
mod overlay;
mod point;
mod render;
pub mod samples;

pub use crate::artwork::Artwork;
pub use crate::boundary::{
    fit_boundary, fit_side, principal_axes, signed_area, smooth_closed, split_sides,
    trace_boundary, Axes, BoundaryFit, BoundaryOptions, SideFit,
};
pub use crate::error::MeshError;
pub use crate::guides::{Click, Guides, LineKind};
pub use crate::init::{
    initial_mesh, initial_object, initial_object_with, polygon_mask, InitOptions, InitWarning,
    Initial, CORNER_ZONE,
};
pub use crate::mesh::GradientMesh;
pub use crate::monotone::monotone_slopes;
pub use crate::object::MeshObject;
pub use crate::objects::{initial_objects, masks_from_labels};
pub use crate::overlay::{overlay, OverlayOptions};
pub use crate::point::ControlPoint;
pub use crate::render::{render, RenderOptions, MAX_RENDER_SIDE};

pub use ogm_geom as geom;
pub use ogm_raster as raster;
