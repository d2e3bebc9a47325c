//! Float images and everything the fit needs to know about pixels, independent of meshes.
//!
//! Images are stored as interleaved `f32` samples in `[0, 1]`, in the image's own stored
//! (sRGB-encoded) values: the energy works on what the file holds, as the paper does.
//! See `docs/color.md`.

mod error;
mod image;

pub use crate::error::RasterError;
pub use crate::image::{quantize_u8, Image};
