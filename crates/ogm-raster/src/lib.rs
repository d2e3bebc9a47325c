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
//!
//! ```
//! use ogm_raster::{GradientOptions, GradientPyramid, Image, Mask, PyramidOptions};
//!
//! // A 64×64 horizontal ramp, R = 0.01·x at pixel centres.
//! let mut img = Image::new(64, 64, 3);
//! for y in 0..64 {
//!     for x in 0..64 {
//!         let v = 0.01 * (x as f32 + 0.5);
//!         img.pixel_mut(x, y).copy_from_slice(&[v, 0.5, 0.5]);
//!     }
//! }
//! let pyr = GradientPyramid::new(&img, &PyramidOptions::default(), &GradientOptions::default())?;
//! // Level 1 sees the point (30, 20) of level 0 at (15, 10); gradients are per level pixel.
//! let s = pyr.level(1).sample(15.0, 10.0);
//! assert!((s.value[0] - 0.30).abs() < 1e-4 && (s.dx[0] - 0.02).abs() < 1e-4);
//! let [jxx, _jxy, jyy] = s.structure_tensor();
//! assert!(jxx > 0.0 && jyy.abs() < 1e-9);
//!
//! // Masks: a disk, eroded by 2 px, and its sub-pixel outer contour.
//! let disk = Mask::from_fn(64, 64, |x, y| {
//!     (x as f64 + 0.5 - 32.0).hypot(y as f64 + 0.5 - 32.0) < 20.0
//! });
//! disk.check_size(&img)?;
//! assert!(disk.erode(2.0).count() < disk.count());
//! let contour = disk.outer_contour(&Default::default())?;
//! assert!(contour.signed_area() > 0.0);
//! # Ok::<(), ogm_raster::RasterError>(())
//! ```

mod components;
mod contour;
mod decode;
mod distance;
mod error;
mod fill;
mod filter;
mod gradient;
mod image;
mod kernel;
mod mask;
mod multigrid;
mod palette_tiff;
mod png;
mod pyramid;
mod sample;
mod segment;
mod spread;

pub use crate::components::{Components, Connectivity, PixelRect, Region};
pub use crate::contour::{Contour, ContourOptions};
pub use crate::decode::LoadOptions;
pub use crate::error::RasterError;
pub use crate::fill::{foreground_colors, inpaint, FillOptions, ForegroundOptions};
pub use crate::filter::{derivatives, gaussian_blur};
pub use crate::gradient::{GradientImage, GradientOptions, Sample};
pub use crate::image::{quantize_u8, Image};
pub use crate::kernel::{Kernel, DEFAULT_TRUNCATE};
pub use crate::mask::Mask;
pub use crate::png::{encode_png_u8, encode_png_u8_with, PngCompression, PngRows};
pub use crate::pyramid::{GradientPyramid, Pyramid, PyramidOptions};
pub use crate::segment::{segment, SegmentOptions, Segmentation};
pub use crate::spread::spread_nearest;

/// Helpers shared by this crate's unit tests.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::Image;

    /// A grey image of `f` sampled at pixel centres `(i + 0.5, j + 0.5)`.
    pub(crate) fn sampled(w: usize, h: usize, f: impl Fn(f64, f64) -> f64) -> Image {
        let mut img = Image::new(w, h, 1);
        for y in 0..h {
            for x in 0..w {
                img.pixel_mut(x, y)[0] = f(x as f64 + 0.5, y as f64 + 0.5) as f32;
            }
        }
        img
    }
}
