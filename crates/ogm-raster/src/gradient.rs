//! [`GradientImage`]: an RGB image with its derivative-of-Gaussian gradient, packed for
//! fast, allocation-free bilinear sampling of value, `∂I/∂x`, `∂I/∂y` and the structure
//! tensor at real-valued positions (paper Sec. 4.1; the fit's Jacobian needs `∇I`).

use std::borrow::Cow;

use rayon::prelude::*;

use crate::filter::{check_sigma, pad_row};
use crate::sample::linear_axis;
use crate::{Image, Kernel, RasterError, DEFAULT_TRUNCATE};

/// Floats per packed pixel: value (3), `∂/∂x` (3), `∂/∂y` (3).
const PACK: usize = 9;

/// Options of [`GradientImage::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradientOptions {
    /// Scale σ (pixels) of the derivative-of-Gaussian filter. Default 1.0.
    pub sigma: f32,
    /// Kernel half-width in units of σ. Default [`DEFAULT_TRUNCATE`].
    pub truncate: f32,
    /// If true the value planes hold `G_σ * I`, so value and gradient describe the same
    /// smoothed image; if false (default) they hold `I` itself, as the paper samples it.
    pub smooth_value: bool,
}

impl Default for GradientOptions {
    fn default() -> Self {
        Self {
            sigma: 1.0,
            truncate: DEFAULT_TRUNCATE,
            smooth_value: false,
        }
    }
}

/// One sample of a [`GradientImage`]: RGB value and its spatial derivatives per channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// `I_c(x, y)` for c = R, G, B.
    pub value: [f32; 3],
    /// `∂I_c/∂x` (per pixel of this image's level).
    pub dx: [f32; 3],
    /// `∂I_c/∂y` (per pixel, `y` downwards).
    pub dy: [f32; 3],
}

impl Sample {
    /// The 2×2 structure tensor `Σ_c ∇I_c ∇I_cᵀ` as `[Jxx, Jxy, Jyy]`
    /// (`Jxx = Σ_c (∂_x I_c)²`, `Jxy = Σ_c ∂_x I_c ∂_y I_c`, `Jyy = Σ_c (∂_y I_c)²`).
    #[inline]
    pub fn structure_tensor(&self) -> [f32; 3] {
        let mut j = [0.0f32; 3];
        for c in 0..3 {
            j[0] += self.dx[c] * self.dx[c];
            j[1] += self.dx[c] * self.dy[c];
            j[2] += self.dy[c] * self.dy[c];
        }
        j
    }
}

/// An RGB image with per-channel derivative-of-Gaussian gradient planes, stored packed
/// (9 floats per pixel: value, `∂/∂x`, `∂/∂y`) so one bilinear sample reads four
/// contiguous 36-byte records.
///
/// Gradients are `∂I/∂x = G'_σ(x) G_σ(y) * I` and `∂I/∂y = G_σ(x) G'_σ(y) * I` at pixel
/// centres, in value units per pixel. Sampling uses the pixel-centre convention of
/// [`Image::sample_bilinear`] (pixel `(i, j)` centred at `(i + 0.5, j + 0.5)`) and
/// clamps to the edge.
#[derive(Clone, Debug, PartialEq)]
pub struct GradientImage {
    width: usize,
    height: usize,
    data: Vec<f32>,
}

impl GradientImage {
    /// Builds value and gradient planes of `image` (grey is replicated to RGB, alpha
    /// dropped, as [`Image::to_rgb`]).
    ///
    /// Separable passes over bands of rows in parallel (`build_packed`): per row the
    /// horizontal `G_σ * I` and `G'_σ * I`, then the vertical pass gives the three
    /// outputs, written packed.
    ///
    /// # Errors
    /// [`RasterError::Size`] for an empty image, [`RasterError::Parameter`] for a
    /// non-positive σ or truncate.
    pub fn new(image: &Image, options: &GradientOptions) -> Result<Self, RasterError> {
        let (w, h) = (image.width(), image.height());
        if w == 0 || h == 0 {
            return Err(RasterError::Size(format!(
                "cannot take the gradient of an empty {w}x{h} image"
            )));
        }
        check_sigma(options.sigma, true)?;
        if !(options.truncate.is_finite() && options.truncate > 0.0) {
            return Err(RasterError::Parameter(format!(
                "truncate must be finite and > 0, got {}",
                options.truncate
            )));
        }
        let rgb: Cow<'_, Image> = if image.channels() == 3 {
            Cow::Borrowed(image)
        } else {
            Cow::Owned(image.to_rgb())
        };
        let g = Kernel::gaussian(options.sigma, options.truncate);
        let d = Kernel::gaussian_derivative(options.sigma, options.truncate);
        let data = build_packed(&rgb, &g, &d, options.smooth_value);
        Ok(Self {
            width: w,
            height: h,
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

    /// The stored sample of pixel `(x, y)` (at its centre).
    #[track_caller]
    pub fn pixel(&self, x: usize, y: usize) -> Sample {
        assert!(x < self.width && y < self.height);
        unpack(&self.data[(y * self.width + x) * PACK..][..PACK])
    }

    /// Value and gradient at `(x, y)`, bilinearly interpolated from the pixel-centre
    /// planes (clamp-to-edge). Allocation-free, a few dozen flops.
    #[inline]
    pub fn sample(&self, x: f64, y: f64) -> Sample {
        let (x0, x1, tx) = linear_axis(x, self.width);
        let (y0, y1, ty) = linear_axis(y, self.height);
        let w = self.width;
        let p00 = self.record(y0 * w + x0);
        let p10 = self.record(y0 * w + x1);
        let p01 = self.record(y1 * w + x0);
        let p11 = self.record(y1 * w + x1);
        let (w00, w10) = ((1.0 - tx) * (1.0 - ty), tx * (1.0 - ty));
        let (w01, w11) = ((1.0 - tx) * ty, tx * ty);
        let mut o = [0.0f32; PACK];
        for k in 0..PACK {
            o[k] = w00 * p00[k] + w10 * p10[k] + w01 * p01[k] + w11 * p11[k];
        }
        unpack(&o)
    }

    /// The packed record of pixel index `i` (a fixed-size array, so the sampler's loops
    /// unroll without bounds checks).
    #[inline]
    fn record(&self, i: usize) -> &[f32; PACK] {
        self.data[i * PACK..i * PACK + PACK]
            .try_into()
            .expect("PACK floats per pixel")
    }

    /// Only the RGB value at `(x, y)`: the `value` of [`Self::sample`], bit for bit, at a
    /// third of the reads.
    #[inline]
    pub fn sample_value(&self, x: f64, y: f64) -> [f32; 3] {
        let (x0, x1, tx) = linear_axis(x, self.width);
        let (y0, y1, ty) = linear_axis(y, self.height);
        let w = self.width;
        let at = |i: usize| -> &[f32; 3] {
            self.data[i * PACK..i * PACK + 3]
                .try_into()
                .expect("3 values per pixel")
        };
        let (p00, p10) = (at(y0 * w + x0), at(y0 * w + x1));
        let (p01, p11) = (at(y1 * w + x0), at(y1 * w + x1));
        let (w00, w10) = ((1.0 - tx) * (1.0 - ty), tx * (1.0 - ty));
        let (w01, w11) = ((1.0 - tx) * ty, tx * ty);
        let mut o = [0.0f32; 3];
        for k in 0..3 {
            o[k] = w00 * p00[k] + w10 * p10[k] + w01 * p01[k] + w11 * p11[k];
        }
        o
    }

    /// The per-pixel structure tensor `Σ_c ∇I_c ∇I_cᵀ` as a 3-channel image
    /// `[Jxx, Jxy, Jyy]`.
    pub fn structure_tensor(&self) -> Image {
        let data = self
            .data
            .chunks_exact(PACK)
            .flat_map(|p| unpack(p).structure_tensor())
            .collect();
        Image::try_from_vec(self.width, self.height, 3, data)
            .expect("one tensor per pixel by construction")
    }

    /// The value planes as an RGB image.
    pub fn value_image(&self) -> Image {
        self.plane(0)
    }

    /// The `∂I/∂x` planes as a 3-channel image.
    pub fn dx_image(&self) -> Image {
        self.plane(3)
    }

    /// The `∂I/∂y` planes as a 3-channel image.
    pub fn dy_image(&self) -> Image {
        self.plane(6)
    }

    fn plane(&self, first: usize) -> Image {
        let data = self
            .data
            .chunks_exact(PACK)
            .flat_map(|p| [p[first], p[first + 1], p[first + 2]])
            .collect();
        Image::try_from_vec(self.width, self.height, 3, data).expect("sizes match")
    }
}

/// Output rows per parallel task (each task streams its rows through a ring buffer).
const BAND: usize = 32;

/// The packed value/∂x/∂y planes of an RGB image, in one streaming pass.
///
/// Output rows are split into bands processed in parallel; inside a band the rows of
/// `G(x) * I` and `G'(x) * I` live in a ring buffer of `2r + 1` rows, so every
/// horizontal row is computed once per band (plus a `2r` halo) and no full-size
/// intermediate image is allocated. Both kernels use their (anti)symmetry:
/// `Σ_t g_t f[j+t] = g_0 f[j] + Σ_{t>0} g_t (f[j+t] + f[j-t])`,
/// `Σ_t d_t f[j+t] = Σ_{t>0} d_t (f[j+t] - f[j-t])`.
fn build_packed(rgb: &Image, g: &Kernel, d: &Kernel, smooth_value: bool) -> Vec<f32> {
    let (w, h) = (rgb.width(), rgb.height());
    let r = g.radius();
    debug_assert_eq!(
        r,
        d.radius(),
        "same sigma and truncate give the same radius"
    );
    let stride = 3 * w;
    let ring = 2 * r + 1;
    let gt: Vec<f32> = (0..=r as isize).map(|t| g.tap(t)).collect();
    let dt: Vec<f32> = (0..=r as isize).map(|t| d.tap(t)).collect();
    let mut data = vec![0.0f32; w * h * PACK];
    let scratch = || {
        (
            vec![0.0f32; ring * stride],
            vec![0.0f32; ring * stride],
            Vec::new(),
            [
                vec![0.0f32; stride],
                vec![0.0f32; stride],
                vec![0.0f32; stride],
            ],
        )
    };
    data.par_chunks_mut(BAND * w * PACK)
        .enumerate()
        .for_each_init(scratch, |(hg, hd, pad, [bv, bx, by]), (band, out)| {
            let y0 = (band * BAND) as isize;
            let slot = |yy: isize| yy.rem_euclid(ring as isize) as usize * stride;
            let mut fill = |yy: isize, hg: &mut [f32], hd: &mut [f32]| {
                let src = rgb.row(yy.clamp(0, h as isize - 1) as usize);
                pad_row(src, 3, r, pad);
                let s = slot(yy);
                hpass_pair(
                    pad,
                    &mut hg[s..s + stride],
                    &mut hd[s..s + stride],
                    r,
                    &gt,
                    &dt,
                );
            };
            for yy in y0 - r as isize..y0 + r as isize {
                fill(yy, hg, hd);
            }
            for (k, orow) in out.chunks_exact_mut(w * PACK).enumerate() {
                let y = y0 + k as isize;
                fill(y + r as isize, hg, hd);
                // Vertical: bx = G(y) * hd, by = G'(y) * hg, bv = G(y) * hg.
                let c0 = slot(y);
                let (g0, d0) = (&hg[c0..c0 + stride], &hd[c0..c0 + stride]);
                let w0 = gt[0]; // a local, so the loop need not reload it
                for (o, &a) in bx.iter_mut().zip(d0) {
                    *o = w0 * a;
                }
                by.fill(0.0);
                if smooth_value {
                    for (o, &a) in bv.iter_mut().zip(g0) {
                        *o = w0 * a;
                    }
                }
                for t in 1..=r {
                    let (p, m) = (slot(y + t as isize), slot(y - t as isize));
                    let (wg, wd) = (gt[t], dt[t]);
                    let (gp, gm) = (&hg[p..p + stride], &hg[m..m + stride]);
                    let (dp, dm) = (&hd[p..p + stride], &hd[m..m + stride]);
                    if smooth_value {
                        for (vv, (&a, &b)) in bv.iter_mut().zip(gp.iter().zip(gm)) {
                            *vv += wg * (a + b);
                        }
                    }
                    for ((vx, vy), ((&a, &b), (&c, &e))) in bx
                        .iter_mut()
                        .zip(by.iter_mut())
                        .zip(dp.iter().zip(dm).zip(gp.iter().zip(gm)))
                    {
                        *vx += wg * (a + b);
                        *vy += wd * (c - e);
                    }
                }
                let value: &[f32] = if smooth_value {
                    bv
                } else {
                    rgb.row(y as usize)
                };
                for (((o, v), a), b) in orow
                    .chunks_exact_mut(PACK)
                    .zip(value.chunks_exact(3))
                    .zip(bx.chunks_exact(3))
                    .zip(by.chunks_exact(3))
                {
                    o[0..3].copy_from_slice(v);
                    o[3..6].copy_from_slice(a);
                    o[6..9].copy_from_slice(b);
                }
            }
        });
    data
}

/// One padded row (`r` edge copies each side, 3 channels) correlated along x with the
/// Gaussian (half-taps `gt`) into `og` and with its derivative (half-taps `dt`) into `od`.
fn hpass_pair(pad: &[f32], og: &mut [f32], od: &mut [f32], r: usize, gt: &[f32], dt: &[f32]) {
    let n = og.len();
    let centre = &pad[3 * r..3 * r + n];
    let w0 = gt[0];
    for (a, &v) in og.iter_mut().zip(centre) {
        *a = w0 * v;
    }
    od.fill(0.0);
    for t in 1..=r {
        let plus = &pad[3 * (r + t)..3 * (r + t) + n];
        let minus = &pad[3 * (r - t)..3 * (r - t) + n];
        let (wg, wd) = (gt[t], dt[t]);
        for (((a, b), &p), &m) in og.iter_mut().zip(od.iter_mut()).zip(plus).zip(minus) {
            *a += wg * (p + m);
            *b += wd * (p - m);
        }
    }
}

#[inline]
fn unpack(p: &[f32]) -> Sample {
    Sample {
        value: [p[0], p[1], p[2]],
        dx: [p[3], p[4], p[5]],
        dy: [p[6], p[7], p[8]],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::derivatives;

    fn test_image(w: usize, h: usize) -> Image {
        let mut img = Image::new(w, h, 3);
        for y in 0..h {
            for x in 0..w {
                let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
                img.pixel_mut(x, y).copy_from_slice(&[
                    0.5 + 0.4 * (0.3 * cx + 0.1 * cy).sin(),
                    0.2 + 0.01 * cx,
                    0.5 + 0.3 * (0.2 * cy).cos(),
                ]);
            }
        }
        img
    }

    #[test]
    fn planes_match_the_separate_filters() {
        let img = test_image(23, 17);
        let opts = GradientOptions {
            sigma: 1.4,
            ..Default::default()
        };
        let g = GradientImage::new(&img, &opts).unwrap();
        let (dx, dy) = derivatives(&img, 1.4).unwrap();
        assert_eq!(g.value_image(), img);
        for (a, b) in g.dx_image().data().iter().zip(dx.data()) {
            assert!((a - b).abs() < 1e-6);
        }
        for (a, b) in g.dy_image().data().iter().zip(dy.data()) {
            assert!((a - b).abs() < 1e-6);
        }
        let smooth = GradientImage::new(
            &img,
            &GradientOptions {
                smooth_value: true,
                ..opts
            },
        )
        .unwrap();
        let blurred = crate::gaussian_blur(&img, 1.4).unwrap();
        for (a, b) in smooth.value_image().data().iter().zip(blurred.data()) {
            assert!((a - b).abs() < 1e-6);
        }
    }

    #[test]
    fn sample_is_bilinear_of_planes() {
        let img = test_image(16, 12);
        let g = GradientImage::new(&img, &GradientOptions::default()).unwrap();
        let (dxi, dyi) = (g.dx_image(), g.dy_image());
        let (mut a, mut b, mut c) = ([0.0f32; 3], [0.0f32; 3], [0.0f32; 3]);
        for &(x, y) in &[(3.3, 4.9), (0.1, 0.1), (15.7, 2.2), (8.0, 6.0)] {
            let s = g.sample(x, y);
            img.sample_bilinear(x, y, &mut a);
            dxi.sample_bilinear(x, y, &mut b);
            dyi.sample_bilinear(x, y, &mut c);
            for k in 0..3 {
                assert!((s.value[k] - a[k]).abs() < 1e-6);
                assert!((s.dx[k] - b[k]).abs() < 1e-6);
                assert!((s.dy[k] - c[k]).abs() < 1e-6);
            }
            let v = g.sample_value(x, y);
            for k in 0..3 {
                assert!((v[k] - s.value[k]).abs() < 1e-6);
            }
        }
        // at a pixel centre the sample is the stored pixel
        assert_eq!(g.sample(5.5, 7.5), g.pixel(5, 7));
    }

    #[test]
    fn sample_value_is_the_value_of_sample_bit_for_bit() {
        let img = test_image(16, 12);
        let g = GradientImage::new(&img, &GradientOptions::default()).unwrap();
        for k in 0..200 {
            // Inside, on pixel centres and edges, and outside (clamped).
            let (x, y) = (-2.0 + 0.103 * k as f64, 14.0 - 0.077 * k as f64);
            assert_eq!(g.sample_value(x, y), g.sample(x, y).value, "at ({x}, {y})");
        }
    }

    #[test]
    fn gradient_of_ramp_and_structure_tensor() {
        // I = (0.01x, 0.02y, 0.01x + 0.01y): ∇R = (0.01, 0), ∇G = (0, 0.02), ∇B = (0.01, 0.01)
        let mut img = Image::new(20, 20, 3);
        for y in 0..20 {
            for x in 0..20 {
                let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
                img.pixel_mut(x, y)
                    .copy_from_slice(&[0.01 * cx, 0.02 * cy, 0.01 * (cx + cy)]);
            }
        }
        let g = GradientImage::new(&img, &GradientOptions::default()).unwrap();
        let s = g.sample(9.3, 10.8);
        let want_dx = [0.01, 0.0, 0.01];
        let want_dy = [0.0, 0.02, 0.01];
        for k in 0..3 {
            assert!((s.dx[k] - want_dx[k]).abs() < 1e-6);
            assert!((s.dy[k] - want_dy[k]).abs() < 1e-6);
        }
        let j = s.structure_tensor();
        let want = [2e-4, 1e-4, 5e-4];
        for k in 0..3 {
            assert!((j[k] - want[k]).abs() < 1e-8, "{j:?}");
        }
        let t = g.structure_tensor();
        assert_eq!(t.pixel(9, 10), &g.pixel(9, 10).structure_tensor());
    }

    #[test]
    fn can_be_shared_across_threads() {
        fn shared<T: Send + Sync>() {}
        shared::<GradientImage>();
        shared::<crate::GradientPyramid>();
        let img = test_image(9, 9);
        let g = GradientImage::new(&img, &GradientOptions::default()).unwrap();
        let total: f32 = rayon::iter::ParallelIterator::sum(
            rayon::iter::IntoParallelIterator::into_par_iter(0..8)
                .map(|k| g.sample(1.0 + f64::from(k), 4.5).value[1]),
        );
        let serial: f32 = (0..8)
            .map(|k| g.sample(1.0 + f64::from(k), 4.5).value[1])
            .sum();
        assert!((total - serial).abs() < 1e-6);
    }

    #[test]
    fn grey_is_replicated_and_errors_are_reported() {
        let mut grey = Image::new(5, 5, 1);
        grey.pixel_mut(2, 2)[0] = 1.0;
        let g = GradientImage::new(&grey, &GradientOptions::default()).unwrap();
        let p = g.pixel(3, 2);
        assert!(p.dx[0] < 0.0 && p.dx[0] == p.dx[1] && p.dx[1] == p.dx[2]);
        assert!(GradientImage::new(&Image::new(0, 3, 3), &GradientOptions::default()).is_err());
        let bad = GradientOptions {
            sigma: -1.0,
            ..Default::default()
        };
        assert!(matches!(
            GradientImage::new(&grey, &bad),
            Err(RasterError::Parameter(_))
        ));
    }
}
