//! 8-bit palette-colour TIFF files (TIFF 6.0, section 5), which the `image` crate refuses
//! ("Photometric interpretation RGBPalette … is unsupported"). TIFF stores the indices of a
//! palette image exactly as it stores the samples of an 8-bit grey image (one component a
//! pixel, the same compression, predictor and strips), so a copy of the file whose
//! `PhotometricInterpretation` tag says grey (`BlackIsZero`) decodes to the indices, and the
//! `ColorMap` tag turns them into colours.

/// `PhotometricInterpretation` (TIFF tag 262).
const PHOTOMETRIC: u16 = 262;
/// `BitsPerSample` (258).
const BITS_PER_SAMPLE: u16 = 258;
/// `SamplesPerPixel` (277).
const SAMPLES_PER_PIXEL: u16 = 277;
/// `ColorMap` (320): 3 · 2^bits 16-bit values, all reds, then greens, then blues.
const COLOR_MAP: u16 = 320;
/// `PhotometricInterpretation` values: grey with black at zero, and palette colour.
const BLACK_IS_ZERO: u16 = 1;
const PALETTE: u16 = 3;
/// TIFF field type SHORT (16-bit unsigned).
const SHORT: u16 = 3;
/// Indices of an 8-bit palette.
const INDICES: usize = 256;

/// If `bytes` is a classic TIFF file whose first image is 8-bit palette colour: the copy
/// that reads as 8-bit grey (its indices) and the palette, 8 bits a channel (the high byte
/// of each `ColorMap` value). `None` for anything else, malformed files included (the
/// decoder then says what is wrong).
pub(crate) fn as_grey(bytes: &[u8]) -> Option<(Vec<u8>, Vec<[u8; 3]>)> {
    let little = match bytes.get(..4)? {
        [b'I', b'I', 42, 0] => true,
        [b'M', b'M', 0, 42] => false,
        _ => return None,
    };
    let u16_at = |at: usize| -> Option<u16> {
        let b: [u8; 2] = bytes.get(at..at + 2)?.try_into().ok()?;
        Some(if little {
            u16::from_le_bytes(b)
        } else {
            u16::from_be_bytes(b)
        })
    };
    let u32_at = |at: usize| -> Option<u32> {
        let b: [u8; 4] = bytes.get(at..at + 4)?.try_into().ok()?;
        Some(if little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    };
    let ifd = u32_at(4)? as usize;
    let entries = u16_at(ifd)? as usize;
    let (mut photometric_at, mut map_at) = (None, None);
    let (mut bits, mut samples) = (None, 1);
    for k in 0..entries {
        let e = ifd + 2 + 12 * k;
        let (tag, kind, count) = (u16_at(e)?, u16_at(e + 2)?, u32_at(e + 4)?);
        // A SHORT field of one value sits in the entry itself, at its value's offset.
        let one = || {
            (kind == SHORT && count == 1)
                .then(|| u16_at(e + 8))
                .flatten()
        };
        match tag {
            PHOTOMETRIC => {
                (one()? == PALETTE).then_some(())?;
                photometric_at = Some(e + 8);
            }
            BITS_PER_SAMPLE => bits = Some(one()?),
            SAMPLES_PER_PIXEL => samples = one()?,
            COLOR_MAP => {
                (kind == SHORT && count as usize == 3 * INDICES).then_some(())?;
                map_at = Some(u32_at(e + 8)? as usize);
            }
            _ => {}
        }
    }
    let (photometric_at, map_at) = (photometric_at?, map_at?);
    (bits? == 8 && samples == 1).then_some(())?;
    let channel =
        |c: usize, i: usize| u16_at(map_at + 2 * (c * INDICES + i)).map(|v| (v >> 8) as u8);
    let palette = (0..INDICES)
        .map(|i| Some([channel(0, i)?, channel(1, i)?, channel(2, i)?]))
        .collect::<Option<Vec<_>>>()?;
    let mut grey = bytes.to_vec();
    let value = if little {
        BLACK_IS_ZERO.to_le_bytes()
    } else {
        BLACK_IS_ZERO.to_be_bytes()
    };
    grey[photometric_at..photometric_at + 2].copy_from_slice(&value);
    Some((grey, palette))
}

/// The 8-bit grey `indices` (as decoded from [`as_grey`]'s copy) coloured by `palette`.
pub(crate) fn colour(indices: &image::DynamicImage, palette: &[[u8; 3]]) -> image::DynamicImage {
    let grey = indices.to_luma8();
    let rgb = image::RgbImage::from_fn(grey.width(), grey.height(), |x, y| {
        image::Rgb(palette[grey.get_pixel(x, y).0[0] as usize])
    });
    image::DynamicImage::ImageRgb8(rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn other_files_are_not_palette_tiffs() {
        assert!(as_grey(b"").is_none());
        assert!(as_grey(b"\x89PNG\r\n\x1a\n").is_none());
        // A grey TIFF header with an IFD beyond the end.
        assert!(as_grey(b"II*\0\xff\0\0\0").is_none());
    }
}
