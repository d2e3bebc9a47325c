//! The error type of ogm-raster.

use std::path::PathBuf;

/// Everything that can go wrong in ogm-raster.
#[derive(Debug, thiserror::Error)]
pub enum RasterError {
    /// A file could not be read or decoded as an image.
    #[error("cannot read image {path}: {reason}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        reason: String,
    },
    /// A file could not be written.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What the system said.
        reason: String,
    },
    /// Image dimensions do not fit what was asked (zero size, mismatched sizes, …).
    #[error("{0}")]
    Size(String),
    /// A mask and the image it belongs to have different sizes.
    #[error(
        "mask is {mask_width}x{mask_height} pixels but the image is {image_width}x{image_height}"
    )]
    MaskSize {
        /// Mask width in pixels.
        mask_width: usize,
        /// Mask height in pixels.
        mask_height: usize,
        /// Image width in pixels.
        image_width: usize,
        /// Image height in pixels.
        image_height: usize,
    },
    /// An image has a channel count the operation cannot use.
    #[error("expected {expected}, found an image with {found} channels")]
    Channels {
        /// What the operation needs, in words ("an alpha channel", "3 channels", …).
        expected: &'static str,
        /// The channel count found.
        found: usize,
    },
    /// The mask has no object pixel where one is needed (e.g. to trace a contour).
    #[error("the mask has no object pixel")]
    EmptyMask,
    /// An option is out of its valid range (negative sigma, zero levels, …).
    #[error("invalid parameter: {0}")]
    Parameter(String),
}
