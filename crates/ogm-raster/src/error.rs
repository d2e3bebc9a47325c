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
    /// Image dimensions do not fit what was asked (zero size, mismatched sizes, …).
    #[error("{0}")]
    Size(String),
}
