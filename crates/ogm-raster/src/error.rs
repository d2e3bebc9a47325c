//! The error type of ogm-raster.

use std::path::PathBuf;

/// Everything that can go wrong in ogm-raster.
#[derive(Debug, thiserror::Error)]
pub enum RasterError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A file could not be decoded as an image.
    #[error("cannot read image {path}: {source}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        source: image::ImageError,
    },
    /// An image is larger than the pixel limit of [`LoadOptions`](crate::LoadOptions);
    /// refused before decoding.
    #[error("{path}: the image is {width}x{height} ({}), more than the limit of {}", pixels(u64::from(*.width) * u64::from(*.height)), pixels(*.max_pixels))]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its width in pixels.
        width: u32,
        /// Its height in pixels.
        height: u32,
        /// The limit.
        max_pixels: u64,
    },
    /// A file in a format that is recognised but not read (HEIC, AVIF, JPEG XL, PSD, SVG).
    #[error("cannot read image {path}: {what}")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// The format and what to do instead.
        what: &'static str,
    },
    /// A JPEG file ends before its end-of-image marker: it was cut short.
    #[error("{path}: the JPEG is truncated (it ends before its end-of-image marker)")]
    Truncated {
        /// The file.
        path: PathBuf,
    },
    /// A PNG could not be encoded.
    #[error("cannot encode PNG: {source}")]
    Encode {
        /// What the encoder said.
        source: png::EncodingError,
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
        "mask is {mask_width}x{mask_height} pixels but the image is {image_width}x{image_height}{}",
        mask_size_hint((*mask_width, *mask_height), (*image_width, *image_height))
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

impl RasterError {
    /// The error with its file named `path` (for errors of in-memory decoding).
    pub(crate) fn at(self, path: &std::path::Path) -> Self {
        let path = path.to_path_buf();
        match self {
            Self::Decode { source, .. } => Self::Decode { path, source },
            Self::TooLarge {
                width,
                height,
                max_pixels,
                ..
            } => Self::TooLarge {
                path,
                width,
                height,
                max_pixels,
            },
            Self::Truncated { .. } => Self::Truncated { path },
            Self::Unsupported { what, .. } => Self::Unsupported { path, what },
            e => e,
        }
    }
}

/// What a mask of size `mask` against an image of size `image` suggests: turned by 90°
/// (one of them rotated, e.g. by its EXIF orientation), or the same shape at another scale.
/// A pixel count as people say it: megapixels from a tenth of one, else pixels (a limit of
/// 100 pixels read "0.0 megapixels").
fn pixels(n: u64) -> String {
    match n >= 100_000 {
        true => format!("{:.1} megapixels", n as f64 / 1e6),
        false => format!("{n} pixels"),
    }
}

fn mask_size_hint(mask: (usize, usize), image: (usize, usize)) -> String {
    if mask == (image.1, image.0) {
        return " (turned by 90°: was one of them rotated?)".into();
    }
    let (sx, sy) = (
        mask.0 as f64 / image.0.max(1) as f64,
        mask.1 as f64 / image.1.max(1) as f64,
    );
    if mask.0 > 0 && (sx - sy).abs() <= 2.0 / image.0.min(image.1).max(1) as f64 {
        return format!(" (the same shape at {sx:.3}x: resize the mask to the image)");
    }
    String::new()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn said(mask: (usize, usize), image: (usize, usize)) -> String {
        RasterError::MaskSize {
            mask_width: mask.0,
            mask_height: mask.1,
            image_width: image.0,
            image_height: image.1,
        }
        .to_string()
    }

    #[test]
    fn a_mask_of_the_wrong_size_says_if_it_is_turned_or_scaled() {
        assert!(said((180, 240), (240, 180)).ends_with("(turned by 90°: was one of them rotated?)"));
        assert!(said((120, 90), (240, 180))
            .ends_with("(the same shape at 0.500x: resize the mask to the image)"));
        // Neither: said as it is.
        assert_eq!(
            said((240, 100), (240, 180)),
            "mask is 240x100 pixels but the image is 240x180"
        );
    }
}
