//! [`Image`]: a float image with explicit dimensions, channel count and row stride.

use std::path::Path;

use crate::{LoadOptions, RasterError};

/// A float image: `height` rows of `width` pixels, each pixel `channels` interleaved
/// `f32` samples (1 = grey, 3 = RGB, 4 = RGBA with straight, non-premultiplied alpha).
///
/// Sample `(x, y, c)` lives at `data[y * stride + x * channels + c]`; `stride` is
/// `width * channels` for every image this crate makes.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: usize,
    height: usize,
    channels: usize,
    data: Vec<f32>,
}

impl Image {
    /// A `width × height` image with `channels` channels, every sample zero.
    ///
    /// # Panics
    /// If `channels` is zero.
    #[track_caller]
    pub fn new(width: usize, height: usize, channels: usize) -> Self {
        assert!(channels > 0, "an image needs at least one channel");
        Self {
            width,
            height,
            channels,
            data: vec![0.0; width * height * channels],
        }
    }

    /// Wraps `data` (interleaved, row-major) as an image.
    pub fn try_from_vec(
        width: usize,
        height: usize,
        channels: usize,
        data: Vec<f32>,
    ) -> Result<Self, RasterError> {
        if channels == 0 || data.len() != width * height * channels {
            return Err(RasterError::Size(format!(
                "{} samples do not make a {width}x{height} image with {channels} channels",
                data.len()
            )));
        }
        Ok(Self {
            width,
            height,
            channels,
            data,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Samples per pixel.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Samples per row.
    pub fn stride(&self) -> usize {
        self.width * self.channels
    }

    /// All samples, row-major and interleaved.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// All samples, mutable.
    pub fn data_mut(&mut self) -> &mut [f32] {
        &mut self.data
    }

    /// The samples of pixel `(x, y)`.
    #[track_caller]
    pub fn pixel(&self, x: usize, y: usize) -> &[f32] {
        debug_assert!(x < self.width && y < self.height);
        let i = y * self.stride() + x * self.channels;
        &self.data[i..i + self.channels]
    }

    /// The samples of pixel `(x, y)`, mutable.
    #[track_caller]
    pub fn pixel_mut(&mut self, x: usize, y: usize) -> &mut [f32] {
        debug_assert!(x < self.width && y < self.height);
        let c = self.channels;
        let i = y * self.stride() + x * c;
        &mut self.data[i..i + c]
    }

    /// Row `y`, all its samples.
    pub fn row(&self, y: usize) -> &[f32] {
        let s = self.stride();
        &self.data[y * s..(y + 1) * s]
    }

    /// Loads an image file (PNG 8/16-bit, JPEG) through the `image` crate.
    ///
    /// Grey stays 1 channel, grey+alpha becomes RGBA, RGB stays 3, RGBA stays 4; samples are
    /// the stored (sRGB-encoded) values scaled to `[0, 1]`.
    ///
    /// # Errors
    /// As [`Image::load_with`] with the default [`LoadOptions`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self, RasterError> {
        Self::load_with(path, &LoadOptions::default())
    }

    /// [`Image::load`] within `options`: an image over the pixel limit is refused from its
    /// header, before decoding.
    ///
    /// # Errors
    /// [`RasterError::Read`], [`RasterError::Decode`], [`RasterError::TooLarge`],
    /// [`RasterError::Truncated`] (a JPEG cut short).
    pub fn load_with(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Self, RasterError> {
        let decoded = crate::decode::load(path.as_ref(), options)?;
        Ok(Self::from_dynamic(&decoded))
    }

    /// Decodes an in-memory encoded image (PNG, JPEG, WebP, TIFF, BMP or GIF bytes) within the default
    /// [`LoadOptions`].
    ///
    /// # Errors
    /// As [`Image::load_with`].
    pub fn decode(bytes: &[u8]) -> Result<Self, RasterError> {
        let decoded = crate::decode::decode(bytes, &LoadOptions::default())?;
        Ok(Self::from_dynamic(&decoded))
    }

    /// Converts a decoded `image` crate image.
    pub fn from_dynamic(img: &image::DynamicImage) -> Self {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let color = img.color();
        let (channels, data) = if !color.has_color() && !color.has_alpha() {
            (1, img.to_luma32f().into_raw())
        } else if color.has_alpha() {
            (4, img.to_rgba32f().into_raw())
        } else {
            (3, img.to_rgb32f().into_raw())
        };
        Self {
            width: w,
            height: h,
            channels,
            data,
        }
    }

    /// The alpha channel of an RGBA image, as a one-channel image.
    pub fn alpha(&self) -> Option<Image> {
        (self.channels == 4).then(|| self.extract_channel(3))
    }

    /// Channel `c` as a one-channel image.
    #[track_caller]
    pub fn extract_channel(&self, c: usize) -> Image {
        assert!(c < self.channels);
        let data = self
            .data
            .chunks_exact(self.channels)
            .map(|p| p[c])
            .collect();
        Image {
            width: self.width,
            height: self.height,
            channels: 1,
            data,
        }
    }

    /// The first three channels as RGB (grey is replicated, alpha dropped).
    pub fn to_rgb(&self) -> Image {
        let data = match self.channels {
            1 => self.data.iter().flat_map(|&g| [g, g, g]).collect(),
            3 => self.data.clone(),
            n => self
                .data
                .chunks_exact(n)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect(),
        };
        Image {
            width: self.width,
            height: self.height,
            channels: 3,
            data,
        }
    }

    /// The pixels of `rect` (which must lie in the image) as an image of its size.
    #[track_caller]
    pub fn crop(&self, rect: crate::PixelRect) -> Image {
        assert!(
            rect.x1 <= self.width && rect.y1 <= self.height,
            "the rectangle must lie in the image"
        );
        let (c, w) = (self.channels, rect.width());
        let mut out = Image::new(w, rect.height(), c);
        for y in 0..rect.height() {
            let row = &self.row(rect.y0 + y)[rect.x0 * c..rect.x1 * c];
            out.data[y * w * c..(y + 1) * w * c].copy_from_slice(row);
        }
        out
    }

    /// The image resampled to `width × height` by area averaging: output pixel `(i, j)` is
    /// the mean of the image over its footprint `[i·w/width, (i+1)·w/width) ×
    /// [j·h/height, (j+1)·h/height)`, each pixel weighted by how much of it the footprint
    /// covers (separable, columns then rows). Meant for reducing (`width ≤ w`, `height ≤
    /// h`); pixel centres map onto footprint centres, so coordinates scale exactly by
    /// `w/width` and `h/height`.
    #[track_caller]
    pub fn resampled(&self, width: usize, height: usize) -> Image {
        assert!(width >= 1 && height >= 1, "the size must be at least 1×1");
        assert!(
            self.width >= 1 && self.height >= 1,
            "an empty image cannot be resampled"
        );
        let c = self.channels;
        let xs = footprints(self.width, width);
        let ys = footprints(self.height, height);
        // Columns: width × self.height.
        let mut mid = vec![0.0f32; width * self.height * c];
        for y in 0..self.height {
            let row = self.row(y);
            for (i, taps) in xs.iter().enumerate() {
                let o = &mut mid[(y * width + i) * c..(y * width + i + 1) * c];
                for &(x, wt) in taps {
                    for (a, &v) in o.iter_mut().zip(&row[x * c..(x + 1) * c]) {
                        *a += wt * v;
                    }
                }
            }
        }
        let mut out = Image::new(width, height, c);
        for (j, taps) in ys.iter().enumerate() {
            let o = &mut out.data[j * width * c..(j + 1) * width * c];
            for &(y, wt) in taps {
                for (a, &v) in o.iter_mut().zip(&mid[y * width * c..(y + 1) * width * c]) {
                    *a += wt * v;
                }
            }
        }
        out
    }

    /// Quantises to 8 bits per sample (round to nearest, clamped to `[0, 255]`).
    pub fn to_u8(&self) -> Vec<u8> {
        self.data.iter().map(|&s| quantize_u8(s)).collect()
    }
}

impl Image {
    /// Encodes as an 8-bit PNG (grey, RGB or RGBA by channel count), samples quantised by
    /// [`quantize_u8`]: the inverse of [`Image::decode`] up to quantisation.
    ///
    /// # Errors
    /// [`RasterError::Channels`] for a channel count other than 1, 3 or 4;
    /// [`RasterError::Size`] if the image is too large for PNG.
    pub fn encode_png(&self) -> Result<Vec<u8>, RasterError> {
        crate::png::encode_png_u8(self.width, self.height, self.channels, &self.to_u8())
    }

    /// Writes [`Image::encode_png`] to `path`.
    ///
    /// # Errors
    /// As [`Image::encode_png`], and [`RasterError::Write`] if the file cannot be written.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), RasterError> {
        let path = path.as_ref();
        std::fs::write(path, self.encode_png()?).map_err(|e| RasterError::Write {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
    }
}

/// The area weights of [`Image::resampled`] along one axis: per output pixel `i` of `to`,
/// the input pixels of `0..from` its footprint `[i·from/to, (i+1)·from/to)` overlaps, with
/// the overlap's share of the footprint (the weights sum to 1).
fn footprints(from: usize, to: usize) -> Vec<Vec<(usize, f32)>> {
    let step = from as f64 / to as f64;
    (0..to)
        .map(|i| {
            let (a, b) = (i as f64 * step, ((i + 1) as f64 * step).min(from as f64));
            let first = a.floor() as usize;
            let last = (b.ceil() as usize).clamp(first + 1, from);
            let overlaps: Vec<(usize, f64)> = (first..last)
                .map(|x| (x, (b.min(x as f64 + 1.0) - a.max(x as f64)).max(0.0)))
                .collect();
            // Normalised by their sum, so that a uniform image stays exactly uniform.
            let total: f64 = overlaps.iter().map(|o| o.1).sum();
            overlaps
                .into_iter()
                .map(|(x, o)| (x, (o / total) as f32))
                .collect()
        })
        .collect()
}

/// Rounds a `[0, 1]` sample to the nearest 8-bit level, clamping out-of-range values.
pub fn quantize_u8(s: f32) -> u8 {
    (s.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_crop_holds_the_rectangle_s_pixels() {
        let mut img = Image::new(5, 4, 2);
        for (i, v) in img.data_mut().iter_mut().enumerate() {
            *v = i as f32;
        }
        let r = crate::PixelRect {
            x0: 1,
            y0: 2,
            x1: 4,
            y1: 4,
        };
        let c = img.crop(r);
        assert_eq!((c.width(), c.height(), c.channels()), (3, 2, 2));
        for y in 0..2 {
            for x in 0..3 {
                assert_eq!(c.pixel(x, y), img.pixel(x + 1, y + 2));
            }
        }
    }

    #[test]
    fn resampling_averages_footprints_and_keeps_the_mean() {
        // A ramp in x, constant in y: a footprint of whole pixels averages them, and on a
        // ramp that is the value at the footprint's centre.
        let (w, h) = (10, 7);
        let mut img = Image::new(w, h, 2);
        for y in 0..h {
            for x in 0..w {
                img.pixel_mut(x, y).copy_from_slice(&[x as f32 + 0.5, 1.0]);
            }
        }
        let r = img.resampled(5, 3);
        assert_eq!((r.width(), r.height(), r.channels()), (5, 3, 2));
        for j in 0..3 {
            for i in 0..5 {
                let centre = (i as f32 + 0.5) * 2.0;
                assert!((r.pixel(i, j)[0] - centre).abs() < 1e-5, "{i} {j}");
                assert!((r.pixel(i, j)[1] - 1.0).abs() < 1e-6);
            }
        }
        assert_eq!(img.resampled(w, h), img);
        let mean =
            |m: &Image| m.data().iter().step_by(2).sum::<f32>() / (m.width() * m.height()) as f32;
        // Fractional footprints (2.5 px) split pixels and keep the image's mean.
        let f = img.resampled(4, 2);
        assert!((f.pixel(0, 0)[0] - (0.5 + 1.5 + 0.5 * 2.5) / 2.5).abs() < 1e-5);
        assert!((mean(&f) - mean(&img)).abs() < 1e-5);
    }

    #[test]
    fn png_round_trip_keeps_stored_values() {
        let mut img = Image::new(3, 2, 4);
        for (i, v) in img.data_mut().iter_mut().enumerate() {
            *v = (i * 10) as f32 / 255.0;
        }
        let back = Image::decode(&img.encode_png().unwrap()).unwrap();
        assert_eq!((back.width(), back.height(), back.channels()), (3, 2, 4));
        for (a, b) in back.data().iter().zip(img.data()) {
            assert!(
                (a - b).abs() < 1e-6,
                "no gamma is applied on the way in or out"
            );
        }
        let grey = Image::new(2, 2, 1);
        assert_eq!(
            Image::decode(&grey.encode_png().unwrap())
                .unwrap()
                .channels(),
            1
        );
        assert!(matches!(
            Image::new(2, 2, 2).encode_png(),
            Err(RasterError::Channels { found: 2, .. })
        ));
    }

    #[test]
    fn sixteen_bit_png_scales_to_unit_range() {
        let buf = image::ImageBuffer::<image::Rgb<u16>, _>::from_fn(2, 1, |x, _| {
            image::Rgb([[0u16, 32_768, 65_535], [65_535, 1, 0]][x as usize])
        });
        let mut bytes = Vec::new();
        image::DynamicImage::ImageRgb16(buf)
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .unwrap();
        let img = Image::decode(&bytes).unwrap();
        assert_eq!(img.channels(), 3);
        assert!((img.pixel(0, 0)[1] - 32_768.0 / 65_535.0).abs() < 1e-6);
        assert_eq!(img.pixel(1, 0)[0], 1.0);
    }
}
