//! The gradient mesh: its model, its renderer, and (to come) the energies and the fit.
//!
//! - [`GradientMesh`] / [`ControlPoint`]: a grid of Ferguson patches whose points carry the
//!   paper's variables (Sec. 3.1); [`Artwork`]: several meshes on a canvas, in paint order.
//! - Construction from a surface such as a Coons patch ([`GradientMesh::even`],
//!   [`GradientMesh::from_surface`], Sec. 4.3), colour derivatives by monotone cubic
//!   interpolation ([`monotone_slopes`]), exact mesh-line insertion
//!   ([`GradientMesh::insert_u_line`]).
//! - [`render`]: exact rasterisation with PDF's fold rule and anti-aliased outlines.
//! - [`metrics`]: the project's image-space error measures (`docs/metrics.md`).

mod artwork;
mod build;
mod coverage;
mod error;
pub mod fit;
mod init;
mod insert;
mod mesh;
pub mod metrics;
mod monotone;
mod object;
mod point;
mod render;
pub mod samples;

pub use crate::artwork::Artwork;
pub use crate::error::MeshError;
pub use crate::init::{initial_mesh, initial_object, mask_bounds};
pub use crate::mesh::GradientMesh;
pub use crate::monotone::monotone_slopes;
pub use crate::object::MeshObject;
pub use crate::point::ControlPoint;
pub use crate::render::{render, RenderOptions, MAX_RENDER_SIDE};

pub use ogm_geom as geom;
pub use ogm_raster as raster;
