//! PNG output of float images.

use std::path::Path;

use ogm_raster::Image;

use crate::atomic::write_bytes;
use crate::IoError;

/// Encodes an image (1, 3 or 4 channels; 2 is not supported) as an 8-bit PNG, samples
/// rounded to the nearest level ([`ogm_raster::Image::encode_png`], the one PNG encoder).
pub fn encode_png(img: &Image) -> Result<Vec<u8>, IoError> {
    if img.channels() == 2 {
        return Err(IoError::Channels(2));
    }
    Ok(img.encode_png()?)
}

/// Writes an image as an 8-bit PNG, atomically.
pub fn write_png(path: impl AsRef<Path>, img: &Image) -> Result<(), IoError> {
    let path = path.as_ref();
    let bytes = encode_png(img)?;
    write_bytes(path, &bytes)
}
