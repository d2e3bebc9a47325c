//! Float images and everything the fit needs to know about pixels, independent of meshes.
//!
//! Images are stored as interleaved `f32` samples in `[0, 1]`, in the image's own stored
//! (sRGB-encoded) values: the energy works on what the file holds, as the paper does.
//! See `docs/color.md`.
//!
//! Pixel-centre convention (the whole project uses it): pixel `(i, j)` covers
//! `[i, i+1) × [j, j+1)` with its centre, where its sample lives, at `(i + 0.5, j + 0.5)`;
//! `x` grows to the right, `y` downwards. Pyramid level `k` maps `x ↦ x / 2^k` exactly.
//! Borders are clamp-to-edge everywhere (filters and samplers). See `docs/raster.md`.

mod components;
mod contour;
mod distance;
mod error;
mod fill;
mod filter;
mod gradient;
mod image;
mod kernel;
mod mask;
mod pyramid;
mod sample;

pub use crate::components::{Components, Connectivity, PixelRect, Region};
pub use crate::contour::{Contour, ContourOptions};
pub use crate::error::RasterError;
pub use crate::fill::{foreground_colors, inpaint, FillOptions, ForegroundOptions};
pub use crate::filter::{derivatives, gaussian_blur};
pub use crate::gradient::{GradientImage, GradientOptions, Sample};
pub use crate::image::{quantize_u8, Image};
pub use crate::kernel::{Kernel, DEFAULT_TRUNCATE};
pub use crate::mask::Mask;
pub use crate::pyramid::{GradientPyramid, Pyramid, PyramidOptions};
