//! [`Mask`]: a binary object mask (one `bool` per pixel), loading and size checks.

use std::path::Path;

use crate::{Image, LoadOptions, PixelRect, RasterError};

/// A binary mask: `true` marks object pixels. Same pixel grid and centre convention as
/// [`Image`]; pixel `(x, y)` is `data[y * width + x]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mask {
    width: usize,
    height: usize,
    data: Vec<bool>,
}

impl Mask {
    /// A `width × height` mask with every pixel `value`.
    pub fn filled(width: usize, height: usize, value: bool) -> Self {
        Self {
            width,
            height,
            data: vec![value; width * height],
        }
    }

    /// A mask with pixel `(x, y)` set to `f(x, y)`.
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> bool) -> Self {
        let mut data = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                data.push(f(x, y));
            }
        }
        Self {
            width,
            height,
            data,
        }
    }

    /// Wraps row-major `data` as a mask.
    ///
    /// # Errors
    /// [`RasterError::Size`] if `data.len() != width * height`.
    pub fn try_from_vec(width: usize, height: usize, data: Vec<bool>) -> Result<Self, RasterError> {
        if data.len() != width * height {
            return Err(RasterError::Size(format!(
                "{} pixels do not make a {width}x{height} mask",
                data.len()
            )));
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// Loads a mask file: a pixel is object when its level is `>= 128` (of 255).
    ///
    /// The level is the alpha channel when the file has one that leaves some pixel out
    /// (alpha below 128: a cut-out, or a selection saved as a transparent PNG: its shape is the object,
    /// whatever the colour of its pixels — a dark object's cut-out included); otherwise the
    /// brightest of the stored channels (a grey mask's grey, so white on black; a mask
    /// painted in red or blue counts too). 16-bit files are compared at the same relative
    /// level (`>= 128/255`). A file of two levels that are both below 128, 0 and some `v`
    /// (a 0/1 array saved as it is), reads `v` as the object.
    ///
    /// # Errors
    /// As [`Image::load_with`] with the default [`LoadOptions`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self, RasterError> {
        Self::load_with(path, &LoadOptions::default())
    }

    /// [`Mask::load`] within `options` (the pixel limit is checked before decoding).
    ///
    /// # Errors
    /// As [`Image::load_with`].
    pub fn load_with(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Self, RasterError> {
        let img = crate::decode::load(path.as_ref(), options)?;
        Ok(Self::from_dynamic(&img))
    }

    /// Decodes an in-memory mask file (PNG, JPEG, WebP, TIFF, BMP or GIF bytes); rule as [`Mask::load`].
    ///
    /// # Errors
    /// As [`Image::load_with`].
    pub fn decode(bytes: &[u8]) -> Result<Self, RasterError> {
        let img = crate::decode::decode(bytes, &LoadOptions::default())?;
        Ok(Self::from_dynamic(&img))
    }

    /// Loads a mask file and checks it has the size of `image` (the pixel limit is the
    /// larger of the default and the image's size).
    ///
    /// # Errors
    /// As [`Mask::load`], and [`RasterError::MaskSize`] on a size mismatch.
    pub fn load_for(path: impl AsRef<Path>, image: &Image) -> Result<Self, RasterError> {
        let options = LoadOptions {
            max_pixels: LoadOptions::DEFAULT_MAX_PIXELS
                .max((image.width() as u64) * (image.height() as u64)),
        };
        let m = Self::load_with(path, &options)?;
        m.check_size(image)?;
        Ok(m)
    }

    /// Converts a decoded image with the rule of [`Mask::load`].
    pub fn from_dynamic(img: &image::DynamicImage) -> Self {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let on = |v: u16| f32::from(v) / 65535.0 >= THRESHOLD;
        // A grey mask, the usual kind: read as it is (its 16-bit value is `257·v`, as
        // below) instead of through a copy at 8 bytes a pixel.
        let levels: Vec<u16> = if let image::DynamicImage::ImageLuma8(grey) = img {
            grey.as_raw().iter().map(|&v| u16::from(v) * 257).collect()
        } else {
            // 16 bits a channel keep every file's levels (8 bytes a pixel, not 16 as floats).
            let rgba = img.to_rgba16();
            let translucent = img.color().has_alpha() && rgba.pixels().any(|p| !on(p.0[3]));
            rgba.pixels()
                .map(|p| {
                    let [r, g, b, a] = p.0;
                    if translucent {
                        a
                    } else {
                        r.max(g).max(b)
                    }
                })
                .collect()
        };
        let top = levels.iter().copied().max().unwrap_or(0);
        let two_low_levels = top > 0
            && !on(top)
            && levels.contains(&0)
            && levels.iter().all(|&v| v == 0 || v == top);
        let data = if two_low_levels {
            levels.iter().map(|&v| v == top).collect()
        } else {
            levels.iter().map(|&v| on(v)).collect()
        };
        Self {
            width: w,
            height: h,
            data,
        }
    }

    /// The mask of an RGBA image's alpha channel: object where `alpha >= 128/255`.
    ///
    /// # Errors
    /// [`RasterError::Channels`] if the image has no alpha channel (not 4 channels).
    pub fn from_alpha(image: &Image) -> Result<Self, RasterError> {
        if image.channels() != 4 {
            return Err(RasterError::Channels {
                expected: "an alpha channel (4 channels)",
                found: image.channels(),
            });
        }
        Ok(Self::from_channel(image, 3, THRESHOLD))
    }

    /// Object where channel `c` of `image` is `>= threshold`.
    ///
    /// # Panics
    /// If `c >= image.channels()`.
    #[track_caller]
    pub fn from_channel(image: &Image, c: usize, threshold: f32) -> Self {
        assert!(c < image.channels(), "channel {c} out of range");
        let data = image
            .data()
            .chunks_exact(image.channels())
            .map(|p| p[c] >= threshold)
            .collect();
        Self {
            width: image.width(),
            height: image.height(),
            data,
        }
    }

    /// Checks that the mask has the size of `image`.
    ///
    /// # Errors
    /// [`RasterError::MaskSize`] naming both sizes.
    pub fn check_size(&self, image: &Image) -> Result<(), RasterError> {
        if self.width != image.width() || self.height != image.height() {
            return Err(RasterError::MaskSize {
                mask_width: self.width,
                mask_height: self.height,
                image_width: image.width(),
                image_height: image.height(),
            });
        }
        Ok(())
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// All pixels, row-major.
    pub fn data(&self) -> &[bool] {
        &self.data
    }

    /// All pixels, mutable.
    pub fn data_mut(&mut self) -> &mut [bool] {
        &mut self.data
    }

    /// Pixel `(x, y)`.
    #[track_caller]
    #[inline]
    pub fn get(&self, x: usize, y: usize) -> bool {
        debug_assert!(x < self.width && y < self.height);
        self.data[y * self.width + x]
    }

    /// Pixel `(x, y)`, or `false` outside the mask.
    #[inline]
    pub fn get_or_false(&self, x: isize, y: isize) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.data[y as usize * self.width + x as usize]
    }

    /// Sets pixel `(x, y)`.
    #[track_caller]
    pub fn set(&mut self, x: usize, y: usize, value: bool) {
        assert!(x < self.width && y < self.height);
        self.data[y * self.width + x] = value;
    }

    /// Number of object pixels.
    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&b| b).count()
    }

    /// True if no pixel is object.
    pub fn is_empty(&self) -> bool {
        !self.data.iter().any(|&b| b)
    }

    /// The complement: object and background swapped.
    pub fn inverted(&self) -> Self {
        Self {
            width: self.width,
            height: self.height,
            data: self.data.iter().map(|&b| !b).collect(),
        }
    }

    /// Pixel-wise `self && other`.
    ///
    /// # Panics
    /// If the sizes differ.
    #[track_caller]
    pub fn and(&self, other: &Mask) -> Self {
        self.zip(other, |a, b| a && b)
    }

    /// Pixel-wise `self || other`.
    ///
    /// # Panics
    /// If the sizes differ.
    #[track_caller]
    pub fn or(&self, other: &Mask) -> Self {
        self.zip(other, |a, b| a || b)
    }

    /// Sets the object pixels of `other`, placed with its top-left pixel at `(x0, y0)`,
    /// in this mask (`self ||= other` there; what falls outside is dropped): the union of
    /// masks each cropped to its own window ([`Mask::crop`]), without uncropping them.
    pub fn paint(&mut self, other: &Mask, (x0, y0): (usize, usize)) {
        let w = self.width;
        for y in 0..other.height.min(self.height.saturating_sub(y0)) {
            for x in 0..other.width.min(w.saturating_sub(x0)) {
                if other.data[y * other.width + x] {
                    self.data[(y + y0) * w + x + x0] = true;
                }
            }
        }
    }

    /// Pixel-wise `self && !other`.
    ///
    /// # Panics
    /// If the sizes differ.
    #[track_caller]
    pub fn minus(&self, other: &Mask) -> Self {
        self.zip(other, |a, b| a && !b)
    }

    #[track_caller]
    fn zip(&self, other: &Mask, f: impl Fn(bool, bool) -> bool) -> Self {
        assert!(
            self.width == other.width && self.height == other.height,
            "mask sizes differ: {}x{} vs {}x{}",
            self.width,
            self.height,
            other.width,
            other.height
        );
        Self {
            width: self.width,
            height: self.height,
            data: self
                .data
                .iter()
                .zip(&other.data)
                .map(|(&a, &b)| f(a, b))
                .collect(),
        }
    }

    /// The smallest rectangle holding every object pixel; `None` for an empty mask.
    pub fn bounding_box(&self) -> Option<PixelRect> {
        let mut rect: Option<PixelRect> = None;
        for y in 0..self.height {
            let row = &self.data[y * self.width..(y + 1) * self.width];
            let (Some(first), Some(last)) =
                (row.iter().position(|&b| b), row.iter().rposition(|&b| b))
            else {
                continue;
            };
            rect = Some(PixelRect::with_run(rect, first, last + 1, y));
        }
        rect
    }

    /// The pixels of `rect` as a mask of its size (pixels outside this mask are `false`).
    pub fn crop(&self, rect: PixelRect) -> Mask {
        Mask::from_fn(rect.width(), rect.height(), |x, y| {
            x + rect.x0 < self.width
                && y + rect.y0 < self.height
                && self.get(x + rect.x0, y + rect.y0)
        })
    }

    /// This mask placed with its top-left pixel at `(x0, y0)` in a `width × height` mask,
    /// `false` elsewhere (the inverse of [`Mask::crop`] on the cropped pixels).
    pub fn uncrop(&self, x0: usize, y0: usize, width: usize, height: usize) -> Mask {
        let mut out = Mask::filled(width, height, false);
        for y in 0..self.height.min(height.saturating_sub(y0)) {
            for x in 0..self.width.min(width.saturating_sub(x0)) {
                out.data[(y + y0) * width + x + x0] = self.data[y * self.width + x];
            }
        }
        out
    }

    /// The mask at half resolution, aligned like [`crate::Pyramid`] levels: coarse pixel
    /// `(i, j)` covers fine pixels `2i..2i+2 × 2j..2j+2` and is object iff at least half of
    /// those inside the fine mask are object. Size `ceil(w/2) × ceil(h/2)`.
    pub fn downsample(&self) -> Mask {
        let (w2, h2) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let mut out = Mask::filled(w2, h2, false);
        // Coarse pixels with no object pixel under them stay `false`: only the coarse
        // pixels over the bounding box are counted (finding the box still reads the fine
        // mask once, and the coarse mask is allocated whole).
        let Some(b) = self.bounding_box() else {
            return out;
        };
        let w = self.width;
        for j in b.y0 / 2..b.y1.div_ceil(2) {
            let (y0, y1) = (2 * j, (2 * j + 2).min(self.height));
            for i in b.x0 / 2..b.x1.div_ceil(2) {
                let (x0, x1) = (2 * i, (2 * i + 2).min(w));
                let mut obj = 0;
                for y in y0..y1 {
                    obj += self.data[y * w + x0..y * w + x1]
                        .iter()
                        .filter(|&&v| v)
                        .count();
                }
                out.data[j * w2 + i] = 2 * obj >= (y1 - y0) * (x1 - x0);
            }
        }
        out
    }

    /// `levels` masks, level 0 a copy of this one, each next level [`Mask::downsample`]d,
    /// matching a [`crate::Pyramid`] built with the same number of levels (it also stops
    /// at 1×1).
    pub fn pyramid(&self, levels: usize) -> Vec<Mask> {
        let mut out = vec![self.clone()];
        while out.len() < levels {
            let last = out.last().expect("level 0 exists");
            if last.width <= 1 && last.height <= 1 {
                break;
            }
            let next = last.downsample();
            out.push(next);
        }
        out
    }

    /// The mask as a grey image, 1.0 for object and 0.0 for background.
    pub fn to_image(&self) -> Image {
        let data = self
            .data
            .iter()
            .map(|&b| if b { 1.0 } else { 0.0 })
            .collect();
        Image::try_from_vec(self.width, self.height, 1, data).expect("sizes match")
    }
}

/// `128 / 255` minus half a level, so that 8-bit 128 passes and 127 does not.
const THRESHOLD: f32 = 127.5 / 255.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grey_mask_reads_as_through_the_general_path() {
        // Every level, as plain grey and as grey with an opaque alpha (the general path).
        let levels: Vec<u8> = (0..=255).collect();
        let grey = image::GrayImage::from_raw(16, 16, levels.clone()).unwrap();
        let with_alpha = image::GrayAlphaImage::from_raw(
            16,
            16,
            levels.iter().flat_map(|&v| [v, 255]).collect(),
        )
        .unwrap();
        let a = Mask::from_dynamic(&image::DynamicImage::ImageLuma8(grey));
        let b = Mask::from_dynamic(&image::DynamicImage::ImageLumaA8(with_alpha));
        assert_eq!(a, b);
        assert_eq!(a.count(), 128, "128 of 255 and above are object");
        assert!(!a.data()[127] && a.data()[128]);
    }

    fn png(img: image::DynamicImage) -> Vec<u8> {
        let mut bytes = Vec::new();
        img.write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .unwrap();
        bytes
    }

    #[test]
    fn crop_and_uncrop_round_trip_through_the_bounding_box() {
        let m = Mask::from_fn(9, 7, |x, y| {
            (2..5).contains(&x) && (3..6).contains(&y) || (x, y) == (6, 4)
        });
        let b = m.bounding_box().unwrap();
        assert_eq!(
            b,
            PixelRect {
                x0: 2,
                y0: 3,
                x1: 7,
                y1: 6
            }
        );
        assert_eq!(Mask::filled(4, 4, false).bounding_box(), None);
        let r = b.grown(3, 9, 7);
        assert_eq!(
            r,
            PixelRect {
                x0: 0,
                y0: 0,
                x1: 9,
                y1: 7
            }
        );
        assert_eq!(
            b.grown(1, 9, 7),
            PixelRect {
                x0: 1,
                y0: 2,
                x1: 8,
                y1: 7
            }
        );
        let tight = m.crop(b);
        assert_eq!(
            (tight.width(), tight.height(), tight.count()),
            (5, 3, m.count())
        );
        assert_eq!(tight.uncrop(b.x0, b.y0, 9, 7), m);
        let grown = m.crop(b.grown(1, 9, 7));
        assert_eq!(grown.uncrop(1, 2, 9, 7), m);
    }

    #[test]
    fn a_mask_of_two_low_levels_reads_the_higher_as_object() {
        // A 0/1 array saved as it is, in 8 and 16 bits; and 0/100.
        let pattern = |x: u32| x % 3 == 0;
        for one in [1u8, 100] {
            let grey =
                image::GrayImage::from_fn(6, 2, |x, _| image::Luma([one * u8::from(pattern(x))]));
            let m = Mask::from_dynamic(&image::DynamicImage::ImageLuma8(grey));
            assert_eq!(m.count(), 4, "level {one}");
            assert!(m.data()[0] && !m.data()[1]);
        }
        let grey16 = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(6, 2, |x, _| {
            image::Luma([u16::from(pattern(x))])
        });
        assert_eq!(
            Mask::from_dynamic(&image::DynamicImage::ImageLuma16(grey16)).count(),
            4
        );
        // Three levels below 128 are not a mask of two: nothing is object.
        let three = image::GrayImage::from_fn(3, 1, |x, _| image::Luma([[0, 1, 2][x as usize]]));
        assert_eq!(
            Mask::from_dynamic(&image::DynamicImage::ImageLuma8(three)).count(),
            0
        );
        // Nor is a uniform level.
        let flat = image::GrayImage::from_pixel(3, 1, image::Luma([1]));
        assert_eq!(
            Mask::from_dynamic(&image::DynamicImage::ImageLuma8(flat)).count(),
            0
        );
    }

    #[test]
    fn png_threshold_is_128() {
        let grey =
            image::GrayImage::from_fn(4, 1, |x, _| image::Luma([[0, 127, 128, 255][x as usize]]));
        let m = Mask::decode(&png(grey.into())).unwrap();
        assert_eq!(m.data(), &[false, false, true, true]);
        // 16-bit at the same relative level
        let g16 = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(2, 1, |x, _| {
            image::Luma([[32_638u16, 32_896][x as usize]])
        });
        let m = Mask::decode(&png(image::DynamicImage::ImageLuma16(g16))).unwrap();
        assert_eq!(m.data(), &[false, true]);
    }

    #[test]
    fn transparent_cutout_loads_as_its_alpha() {
        // A cut-out's shape is the object whatever its colours: a dark object too.
        let rgba = image::RgbaImage::from_fn(4, 1, |x, _| {
            image::Rgba(
                [
                    [255, 255, 255, 0],
                    [255, 255, 255, 200],
                    [0, 0, 0, 255],
                    [0, 0, 0, 127],
                ][x as usize],
            )
        });
        let m = Mask::decode(&png(rgba.into())).unwrap();
        assert_eq!(m.data(), &[false, true, true, false]);
        // An alpha channel that is opaque everywhere says nothing: the colours decide.
        let opaque = image::RgbaImage::from_fn(2, 1, |x, _| {
            image::Rgba([[0, 0, 0, 255], [255, 255, 255, 255]][x as usize])
        });
        let m = Mask::decode(&png(opaque.into())).unwrap();
        assert_eq!(m.data(), &[false, true]);
    }

    #[test]
    fn a_colour_mask_counts_its_brightest_channel() {
        // Painted in pure red or blue (luma 54 and 18 of 255): object.
        let rgb = image::RgbImage::from_fn(4, 1, |x, _| {
            image::Rgb([[255, 0, 0], [0, 0, 255], [127, 127, 127], [0, 0, 0]][x as usize])
        });
        let m = Mask::decode(&png(rgb.into())).unwrap();
        assert_eq!(m.data(), &[true, true, false, false]);
    }

    #[test]
    fn from_alpha_and_size_check() {
        let mut img = Image::new(3, 2, 4);
        img.pixel_mut(1, 1)[3] = 0.6;
        img.pixel_mut(2, 0)[3] = 0.4;
        let m = Mask::from_alpha(&img).unwrap();
        assert_eq!(m.count(), 1);
        assert!(m.get(1, 1));
        assert!(m.check_size(&img).is_ok());
        let err = m.check_size(&Image::new(4, 2, 3)).unwrap_err();
        assert!(matches!(
            err,
            RasterError::MaskSize {
                mask_width: 3,
                image_width: 4,
                ..
            }
        ));
        assert!(err.to_string().contains("3x2") && err.to_string().contains("4x2"));
        assert!(matches!(
            Mask::from_alpha(&Image::new(3, 2, 3)),
            Err(RasterError::Channels { found: 3, .. })
        ));
    }

    #[test]
    fn downsample_is_the_majority_rule_on_every_coarse_pixel() {
        // The rule checked pixel by pixel over the whole coarse frame (what the bounding-box
        // shortcut must not change): sparse and dense masks, odd and even sizes, blobs at
        // the edges, and the empty mask.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for (w, h) in [(1, 1), (2, 3), (13, 5), (16, 16), (31, 7), (40, 33)] {
            for density in [0u64, 3, 50, 97] {
                let (cx, cy) = (next() as usize % w, next() as usize % h);
                let m = Mask::from_fn(w, h, |x, y| {
                    x.abs_diff(cx) + y.abs_diff(cy) <= (w + h) / 4 && next() % 100 < density
                });
                let d = m.downsample();
                assert_eq!((d.width(), d.height()), (w.div_ceil(2), h.div_ceil(2)));
                for j in 0..d.height() {
                    for i in 0..d.width() {
                        let (mut obj, mut all) = (0, 0);
                        for y in 2 * j..(2 * j + 2).min(h) {
                            for x in 2 * i..(2 * i + 2).min(w) {
                                all += 1;
                                obj += usize::from(m.get(x, y));
                            }
                        }
                        assert_eq!(d.get(i, j), 2 * obj >= all, "{w}x{h} at ({i}, {j})");
                    }
                }
            }
        }
    }

    #[test]
    fn downsample_is_aligned_with_the_pyramid() {
        // object = x < 6 on a 13-wide mask: coarse pixels 0..3 cover fine 0..6
        let m = Mask::from_fn(13, 5, |x, _| x < 6);
        let d = m.downsample();
        assert_eq!((d.width(), d.height()), (7, 3));
        assert_eq!(d.count(), 3 * 3);
        assert!(d.get(2, 2) && !d.get(3, 0));
        // half coverage counts as object; the odd last column has only itself
        let half = Mask::from_fn(2, 2, |x, _| x == 0);
        assert_eq!(half.downsample().data(), &[true]);
        let sizes: Vec<_> = m
            .pyramid(9)
            .iter()
            .map(|l| (l.width(), l.height()))
            .collect();
        let img = crate::Pyramid::new(
            &Image::new(13, 5, 1),
            &crate::PyramidOptions {
                levels: 9,
                ..Default::default()
            },
        )
        .unwrap();
        let want: Vec<_> = img
            .levels()
            .iter()
            .map(|l| (l.width(), l.height()))
            .collect();
        assert_eq!(sizes, want);
    }

    #[test]
    fn set_operations() {
        let a = Mask::from_fn(4, 1, |x, _| x < 2);
        let b = Mask::from_fn(4, 1, |x, _| x % 2 == 0);
        assert_eq!(a.and(&b).data(), &[true, false, false, false]);
        assert_eq!(a.or(&b).data(), &[true, true, true, false]);
        assert_eq!(a.minus(&b).data(), &[false, true, false, false]);
        assert_eq!(a.inverted().count(), 2);
        assert!(!a.get_or_false(-1, 0) && a.get_or_false(0, 0) && !a.get_or_false(0, 1));
        assert_eq!(a.to_image().data(), &[1.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn painting_cropped_masks_gives_their_union() {
        let ra = PixelRect {
            x0: 0,
            y0: 1,
            x1: 6,
            y1: 7,
        };
        let rb = PixelRect {
            x0: 3,
            y0: 0,
            x1: 9,
            y1: 5,
        };
        // Two overlapping masks, each with its pixels in its own rectangle.
        let a = Mask::from_fn(9, 7, |x, y| ra.contains(x, y) && (x + 2 * y) % 5 == 0);
        let b = Mask::from_fn(9, 7, |x, y| rb.contains(x, y) && x * y % 4 == 1);
        let mut u = Mask::filled(9, 7, false);
        u.paint(&a.crop(ra), (ra.x0, ra.y0));
        u.paint(&b.crop(rb), (rb.x0, rb.y0));
        assert_eq!(u, a.or(&b));
        // Pixels placed past the edge are dropped.
        let mut edge = Mask::filled(4, 4, false);
        edge.paint(&Mask::filled(3, 3, true), (2, 3));
        assert_eq!(edge.count(), 2);
    }
}
