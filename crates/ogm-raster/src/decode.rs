//! Decoding image files within limits: the size is read from the header and checked
//! before any pixel is decoded, the decoder's allocations are bounded, and a JPEG cut
//! short is refused instead of decoding its missing part as flat grey. The EXIF
//! orientation is applied, so a photo is the right way up.

use std::io::Cursor;
use std::path::Path;

use image::ImageDecoder;

use crate::RasterError;

/// Limits of [`Image::load_with`](crate::Image::load_with) and
/// [`Mask::load_with`](crate::Mask::load_with).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadOptions {
    /// Most pixels (`width × height`) an image may have; larger ones are refused before
    /// decoding. Default [`LoadOptions::DEFAULT_MAX_PIXELS`].
    pub max_pixels: u64,
}

impl LoadOptions {
    /// 64 megapixels (e.g. 8000×8000): such a photo decodes to 768 MB of RGB floats and,
    /// with the fit's pyramid and the render, vectorizes within a 2 GB budget
    /// (`docs/reliability.md`).
    pub const DEFAULT_MAX_PIXELS: u64 = 64_000_000;
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            max_pixels: Self::DEFAULT_MAX_PIXELS,
        }
    }
}

/// Bytes the decoder may allocate per pixel: 32-bit float RGBA (TIFF), the widest format
/// we read.
const BYTES_PER_PIXEL: u64 = 16;

/// What to say of a file in a format that is recognised by its first bytes but not read:
/// a phone's HEIC, AVIF, JPEG XL, a Photoshop file, or an SVG (a vector image already).
/// Without it they were "The image format could not be determined".
fn unsupported_format(bytes: &[u8]) -> Option<&'static str> {
    if bytes.len() >= 12 && &bytes[4..8] == b"ftyp" {
        return match &bytes[8..12] {
            b"heic" | b"heix" | b"hevc" | b"hevx" | b"heim" | b"heis" | b"mif1" | b"msf1" => {
                Some("a HEIC/HEIF photo, which ogm does not read: convert it to PNG or JPEG")
            }
            b"avif" | b"avis" => {
                Some("an AVIF image, which ogm does not read: convert it to PNG or JPEG")
            }
            _ => None,
        };
    }
    if bytes.starts_with(&[0xFF, 0x0A]) || bytes.starts_with(b"\0\0\0\x0cJXL \r\n\x87\n") {
        return Some("a JPEG XL image, which ogm does not read: convert it to PNG or JPEG");
    }
    if bytes.starts_with(b"8BPS") {
        return Some("a Photoshop (PSD) file, which ogm does not read: export the image as PNG");
    }
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(512)]);
    let head = text.trim_start_matches('\u{feff}').trim_start();
    if head.starts_with("<svg") || (head.starts_with("<?xml") && text.contains("<svg")) {
        return Some(
            "an SVG, a vector image already: ogm vectorizes raster images (PNG, JPEG, …); \
             an SVG mesh gradient is read by `ogm export X.svg -o Y.ogm.json`",
        );
    }
    None
}

/// Reads `path` and decodes it within `options` ([`decode`]).
pub(crate) fn load(path: &Path, options: &LoadOptions) -> Result<image::DynamicImage, RasterError> {
    let bytes = std::fs::read(path).map_err(|e| RasterError::Read {
        path: path.to_path_buf(),
        source: e,
    })?;
    decode(&bytes, options).map_err(|e| e.at(path))
}

/// Decodes PNG, JPEG, WebP, TIFF, BMP or GIF (its first frame) `bytes`: the header's size
/// is checked against [`LoadOptions::max_pixels`] first, the decoder may allocate at most
/// 16 bytes a pixel (plus slack), and a JPEG without its end-of-image marker (`FF D9`) is
/// refused as truncated. Floating-point samples (32-bit TIFF) are clamped to 0…1, NaN read
/// as 0. The EXIF orientation, if the file has one, is applied: the image is the right way
/// up, as viewers show it (masks drawn on the photo then match it).
pub(crate) fn decode(
    bytes: &[u8],
    options: &LoadOptions,
) -> Result<image::DynamicImage, RasterError> {
    if let Some(what) = unsupported_format(bytes) {
        return Err(RasterError::Unsupported {
            path: "<memory>".into(),
            what,
        });
    }
    // An 8-bit palette TIFF, which the decoder refuses: its indices read as grey, then
    // coloured (`palette_tiff`).
    if let Some((grey, palette)) = crate::palette_tiff::as_grey(bytes) {
        return decode(&grey, options)
            .map(|indices| crate::palette_tiff::colour(&indices, &palette));
    }
    let reader = || {
        image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .expect("reading from memory cannot fail")
    };
    let format = reader().format();
    let (w, h) = reader()
        .into_dimensions()
        .map_err(|e| RasterError::Decode {
            path: "<memory>".into(),
            source: e,
        })?;
    let pixels = u64::from(w) * u64::from(h);
    if pixels > options.max_pixels {
        return Err(RasterError::TooLarge {
            path: "<memory>".into(),
            width: w,
            height: h,
            max_pixels: options.max_pixels,
        });
    }
    if format == Some(image::ImageFormat::Jpeg) && !has_jpeg_end(bytes) {
        return Err(RasterError::Truncated {
            path: "<memory>".into(),
        });
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(w);
    limits.max_image_height = Some(h);
    limits.max_alloc = Some(pixels * BYTES_PER_PIXEL + (64 << 20));
    let mut r = reader();
    r.limits(limits);
    let error = |e| RasterError::Decode {
        path: "<memory>".into(),
        source: e,
    };
    let mut decoder = r.into_decoder().map_err(error)?;
    // The way up the camera recorded (EXIF orientation, as viewers show the photo): a
    // portrait phone photo is stored sideways.
    let orientation = decoder
        .orientation()
        .unwrap_or(image::metadata::Orientation::NoTransforms);
    let mut img = image::DynamicImage::from_decoder(decoder).map_err(error)?;
    img.apply_orientation(orientation);
    // Floating-point samples (32-bit TIFF) may lie outside 0…1 or not be numbers: the
    // model's colours are display values, so they are clamped, and NaN reads as 0.
    let clamp = |v: &mut f32| {
        *v = if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        }
    };
    match &mut img {
        image::DynamicImage::ImageRgb32F(b) => b.iter_mut().for_each(clamp),
        image::DynamicImage::ImageRgba32F(b) => b.iter_mut().for_each(clamp),
        _ => {}
    }
    Ok(img)
}

/// Whether a JPEG stream has an end-of-image marker: `FF D9` at its end, or followed only
/// by the padding or trailer some writers append (searched in the last 64 KiB).
fn has_jpeg_end(bytes: &[u8]) -> bool {
    let tail = &bytes[bytes.len().saturating_sub(64 << 10)..];
    tail.windows(2).any(|w| w == [0xFF, 0xD9])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbImage::new(w, h);
        let mut out = Vec::new();
        img.write_to(&mut Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    }

    fn jpeg(w: u32, h: u32) -> Vec<u8> {
        let img = image::RgbImage::from_fn(w, h, |x, y| {
            image::Rgb([(x * 7 + y * 3) as u8, (x ^ y) as u8, (x * y) as u8])
        });
        let mut out = Vec::new();
        img.write_to(&mut Cursor::new(&mut out), image::ImageFormat::Jpeg)
            .unwrap();
        out
    }

    #[test]
    fn the_size_is_checked_before_decoding() {
        let bytes = png(300, 200);
        let small = LoadOptions { max_pixels: 59_999 };
        let err = decode(&bytes, &small).unwrap_err();
        assert!(
            matches!(
                err,
                RasterError::TooLarge {
                    width: 300,
                    height: 200,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("300x200"), "{err}");
        assert!(decode(&bytes, &LoadOptions { max_pixels: 60_000 }).is_ok());
    }

    #[test]
    fn the_exif_orientation_is_applied() {
        // A 16×8 JPEG, dark on the left, bright on the right, tagged "rotate 90° clockwise"
        // (EXIF orientation 6) in an APP1 segment after the start-of-image marker.
        let img =
            image::RgbImage::from_fn(16, 8, |x, _| image::Rgb([if x < 8 { 20 } else { 230 }; 3]));
        let mut plain = Vec::new();
        img.write_to(&mut Cursor::new(&mut plain), image::ImageFormat::Jpeg)
            .unwrap();
        let tiff: [u8; 26] = [
            b'M', b'M', 0, 42, 0, 0, 0, 8, // big-endian TIFF header, IFD at 8
            0, 1, // one entry
            0x01, 0x12, 0, 3, 0, 0, 0, 1, 0, 6, 0, 0, // Orientation, SHORT, 1 value: 6
            0, 0, 0, 0, // no next IFD
        ];
        let mut app1 = vec![0xFF, 0xE1];
        app1.extend_from_slice(&((2 + 6 + tiff.len()) as u16).to_be_bytes());
        app1.extend_from_slice(b"Exif\0\0");
        app1.extend_from_slice(&tiff);
        let bytes = [&plain[..2], &app1, &plain[2..]].concat();
        let plain_img = decode(&plain, &LoadOptions::default()).unwrap();
        assert_eq!((plain_img.width(), plain_img.height()), (16, 8));
        let turned = decode(&bytes, &LoadOptions::default()).unwrap().to_rgb8();
        // Turned a quarter clockwise: the left half is now the top half.
        assert_eq!(turned.dimensions(), (8, 16));
        assert!(turned.get_pixel(4, 2)[0] < 60 && turned.get_pixel(4, 13)[0] > 190);
    }

    #[test]
    fn a_truncated_jpeg_is_refused() {
        let bytes = jpeg(320, 240);
        assert!(decode(&bytes, &LoadOptions::default()).is_ok());
        // Cut after the header, in the scan: the decoder alone fills the rest with grey.
        let cut = &bytes[..bytes.len() * 2 / 3];
        assert!(
            image::load_from_memory(cut).is_ok(),
            "the decoder accepts it alone"
        );
        let err = decode(cut, &LoadOptions::default()).unwrap_err();
        assert!(matches!(err, RasterError::Truncated { .. }), "{err}");
    }

    #[test]
    fn formats_known_but_not_read_are_named() {
        let said = |bytes: &[u8]| match decode(bytes, &LoadOptions::default()) {
            Err(RasterError::Unsupported { what, .. }) => what,
            other => panic!("expected Unsupported, got {other:?}"),
        };
        let heic = b"\0\0\0\x18ftypheic\0\0\0\0mif1heic";
        assert!(said(heic).starts_with("a HEIC/HEIF photo"));
        assert!(said(b"\0\0\0\x1cftypavif\0\0\0\0avifmif1").starts_with("an AVIF image"));
        assert!(said(&[0xFF, 0x0A, 0, 0]).starts_with("a JPEG XL image"));
        assert!(said(b"8BPS\0\x01").starts_with("a Photoshop"));
        let svg = b"<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"/>";
        assert!(said(svg).starts_with("an SVG, a vector image already"));
        // Another ISO media file (an MP4) is not named: the decoder's own message.
        let mp4 = b"\0\0\0\x18ftypisom\0\0\0\0isomiso2";
        assert!(matches!(
            decode(mp4, &LoadOptions::default()),
            Err(RasterError::Decode { .. })
        ));
    }
}
