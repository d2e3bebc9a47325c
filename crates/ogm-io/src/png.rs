//! PNG output of float images.

use std::path::Path;

use image::ImageEncoder;
use ogm_raster::Image;

use crate::atomic::write_bytes;
use crate::IoError;

/// Encodes an image (1, 3 or 4 channels; 2 is not supported) as an 8-bit PNG, samples
/// rounded to the nearest level.
pub fn encode_png(img: &Image) -> Result<Vec<u8>, IoError> {
    let color = match img.channels() {
        1 => image::ExtendedColorType::L8,
        3 => image::ExtendedColorType::Rgb8,
        4 => image::ExtendedColorType::Rgba8,
        n => return Err(IoError::Channels(n)),
    };
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out).write_image(
        &img.to_u8(),
        img.width() as u32,
        img.height() as u32,
        color,
    )?;
    Ok(out)
}

/// Writes an image as an 8-bit PNG, atomically.
pub fn write_png(path: impl AsRef<Path>, img: &Image) -> Result<(), IoError> {
    let path = path.as_ref();
    let bytes = encode_png(img)?;
    write_bytes(path, &bytes)
}
