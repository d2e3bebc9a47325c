//! [`Pyramid`] and [`GradientPyramid`]: Gaussian pyramids with factor 2 and exact
//! pixel-centre alignment between levels (paper Sec. 4.1, coarse-to-fine fitting).
//!
//! Level `k` has `ceil(w / 2^k) × ceil(h / 2^k)` pixels and a point `x` of level 0 is the
//! point `x / 2^k` of level `k`: level-`(k+1)` pixel `i` covers level-`k` pixels `2i` and
//! `2i + 1`, its centre `2i + 1` in level-`k` coordinates.

use rayon::prelude::*;

use crate::filter::check_sigma;
use crate::{GradientImage, GradientOptions, Image, RasterError, DEFAULT_TRUNCATE};

/// Options of [`Pyramid::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PyramidOptions {
    /// Number of levels including the full-resolution level 0 (at least 1). Building
    /// stops early once a level is 1×1. Default 4.
    pub levels: usize,
    /// Anti-alias σ, in pixels of the finer level, applied before each halving. Default
    /// 1.0: an image with a half-pixel blur of its own then keeps a half-pixel blur at
    /// every level (`√(0.5² + 1²) / 2 ≈ 0.56`).
    pub sigma: f32,
    /// Kernel half-width in units of σ. Default [`DEFAULT_TRUNCATE`].
    pub truncate: f32,
}

impl Default for PyramidOptions {
    fn default() -> Self {
        Self {
            levels: 4,
            sigma: 1.0,
            truncate: DEFAULT_TRUNCATE,
        }
    }
}

/// A Gaussian pyramid: level 0 is the input, level `k + 1` is level `k` blurred by
/// `G_σ` and resampled at the centres of a grid of half the resolution.
#[derive(Clone, Debug, PartialEq)]
pub struct Pyramid {
    levels: Vec<Image>,
}

impl Pyramid {
    /// Builds the pyramid of `image`.
    ///
    /// # Errors
    /// [`RasterError::Parameter`] for zero levels or a bad σ/truncate,
    /// [`RasterError::Size`] for an empty image.
    pub fn new(image: &Image, options: &PyramidOptions) -> Result<Self, RasterError> {
        check_options(options)?;
        if image.width() == 0 || image.height() == 0 {
            return Err(RasterError::Size(format!(
                "cannot build a pyramid of an empty {}x{} image",
                image.width(),
                image.height()
            )));
        }
        let taps = half_shift_taps(options.sigma, options.truncate);
        let mut levels = vec![image.clone()];
        while levels.len() < options.levels {
            let last = levels.last().expect("level 0 exists");
            if last.width() == 1 && last.height() == 1 {
                break;
            }
            let next = downsample(last, &taps);
            levels.push(next);
        }
        Ok(Self { levels })
    }

    /// All levels, finest first.
    pub fn levels(&self) -> &[Image] {
        &self.levels
    }

    /// Level `k` (0 = input).
    #[track_caller]
    pub fn level(&self, k: usize) -> &Image {
        &self.levels[k]
    }

    /// Number of levels actually built.
    pub fn len(&self) -> usize {
        self.levels.len()
    }

    /// Always false: a pyramid has at least level 0.
    pub fn is_empty(&self) -> bool {
        self.levels.is_empty()
    }

    /// The factor `2^-k` that maps level-0 coordinates to level-`k` coordinates.
    pub fn scale(k: usize) -> f64 {
        0.5f64.powi(k as i32)
    }
}

/// A [`GradientImage`] for every level of a [`Pyramid`]: what the coarse-to-fine fit
/// samples. Gradients are per pixel of their own level.
#[derive(Clone, Debug, PartialEq)]
pub struct GradientPyramid {
    /// The finest level built; the levels below it are skipped.
    first: usize,
    levels: Vec<GradientImage>,
}

impl GradientPyramid {
    /// Builds the pyramid of `image`, then the gradient planes of every level.
    ///
    /// # Errors
    /// As [`Pyramid::new`] and [`GradientImage::new`].
    pub fn new(
        image: &Image,
        pyramid: &PyramidOptions,
        gradient: &GradientOptions,
    ) -> Result<Self, RasterError> {
        Self::new_from(image, pyramid, gradient, 0)
    }

    /// [`GradientPyramid::new`] without the gradient planes of the levels finer than
    /// `finest` (they are only downsampled through): for an image too large to hold nine
    /// float planes of at full resolution. Levels `finest..pyramid.levels` are built
    /// (at least `finest` itself, unless the image reaches 1×1 before it).
    ///
    /// # Errors
    /// As [`GradientPyramid::new`].
    pub fn new_from(
        image: &Image,
        pyramid: &PyramidOptions,
        gradient: &GradientOptions,
        finest: usize,
    ) -> Result<Self, RasterError> {
        check_options(pyramid)?;
        if image.width() == 0 || image.height() == 0 {
            return Err(RasterError::Size(format!(
                "cannot build a pyramid of an empty {}x{} image",
                image.width(),
                image.height()
            )));
        }
        let taps = half_shift_taps(pyramid.sigma, pyramid.truncate);
        // Level 0 is the caller's image: no copy is made of it.
        let mut current: Option<Image> = None;
        let mut first = 0;
        while first < finest {
            let src = current.as_ref().unwrap_or(image);
            if src.width() == 1 && src.height() == 1 {
                break;
            }
            current = Some(downsample(src, &taps));
            first += 1;
        }
        let top = pyramid.levels.max(first + 1);
        let mut levels = vec![GradientImage::new(
            current.as_ref().unwrap_or(image),
            gradient,
        )?];
        while first + levels.len() < top {
            let src = current.as_ref().unwrap_or(image);
            if src.width() == 1 && src.height() == 1 {
                break;
            }
            let next = downsample(src, &taps);
            levels.push(GradientImage::new(&next, gradient)?);
            current = Some(next);
        }
        Ok(Self { first, levels })
    }

    /// The finest level built (0 unless made by [`GradientPyramid::new_from`]).
    pub fn finest(&self) -> usize {
        self.first
    }

    /// The gradient planes of every level of an existing pyramid.
    ///
    /// # Errors
    /// As [`GradientImage::new`].
    pub fn from_pyramid(
        pyramid: &Pyramid,
        gradient: &GradientOptions,
    ) -> Result<Self, RasterError> {
        let levels = pyramid
            .levels()
            .iter()
            .map(|l| GradientImage::new(l, gradient))
            .collect::<Result<_, _>>()?;
        Ok(Self { first: 0, levels })
    }

    /// All levels built, finest ([`GradientPyramid::finest`]) first.
    pub fn levels(&self) -> &[GradientImage] {
        &self.levels
    }

    /// Level `k`.
    ///
    /// # Panics
    /// If `k` is below [`GradientPyramid::finest`] or not below [`GradientPyramid::len`].
    #[track_caller]
    pub fn level(&self, k: usize) -> &GradientImage {
        &self.levels[k - self.first]
    }

    /// Number of levels, the skipped ones included: levels `finest()..len()` exist.
    pub fn len(&self) -> usize {
        self.first + self.levels.len()
    }

    /// Always false: a pyramid has at least level 0.
    pub fn is_empty(&self) -> bool {
        self.levels.is_empty()
    }
}

fn check_options(o: &PyramidOptions) -> Result<(), RasterError> {
    if o.levels == 0 {
        return Err(RasterError::Parameter(
            "a pyramid needs at least 1 level".into(),
        ));
    }
    check_sigma(o.sigma, true)?;
    if !(o.truncate.is_finite() && o.truncate > 0.0) {
        return Err(RasterError::Parameter(format!(
            "truncate must be finite and > 0, got {}",
            o.truncate
        )));
    }
    Ok(())
}

/// Taps `w_k ∝ exp(-(k - ½)²/2σ²)` for `k = 1-r ..= r`, normalised to sum 1: output pixel
/// `i` of the coarse level is `Σ_k w_k f[2i + k]`, a Gaussian centred on the fine-level
/// position `2i + 1` (between fine pixels `2i` and `2i + 1`).
fn half_shift_taps(sigma: f32, truncate: f32) -> Vec<f32> {
    let r = (truncate * sigma + 0.5).ceil().max(1.0) as i64;
    let s2 = f64::from(sigma) * f64::from(sigma);
    let raw: Vec<f64> = (1 - r..=r)
        .map(|k| {
            let d = k as f64 - 0.5;
            (-d * d / (2.0 * s2)).exp()
        })
        .collect();
    let sum: f64 = raw.iter().sum();
    raw.iter().map(|w| (w / sum) as f32).collect()
}

/// One pyramid step: per output row, the vertical half-shifted Gaussian combines rows
/// `2j + 1 - r ..= 2j + r` of the finer level (clamp-to-edge) into one row buffer, then the
/// horizontal one decimates it. With the taps' symmetry `w_k = w_{1-k}`,
/// `out_j = Σ_{k=1}^{r} w_k (f[2j + k] + f[2j + 1 - k])` along each axis.
///
/// The horizontal pass splits the padded row into even and odd pixels so that every tap
/// is a contiguous multiply-add over the output row.
fn downsample(src: &Image, taps: &[f32]) -> Image {
    let (w, h, c) = (src.width(), src.height(), src.channels());
    let (w2, h2) = (w.div_ceil(2), h.div_ceil(2));
    let r = taps.len() / 2; // offsets k run 1-r ..= r; taps[k - 1 + r]
    let half: Vec<f32> = (1..=r).map(|k| taps[k - 1 + r]).collect(); // w_1 ..= w_r
    let stride = w * c;
    let mut dst = Image::new(w2, h2, c);
    dst.data_mut()
        .par_chunks_mut(w2 * c)
        .enumerate()
        .for_each_init(
            || (vec![0.0f32; stride], Vec::new(), Vec::new()),
            |(buf, even, odd), (j, out)| {
                let row = |yy: isize| src.row(yy.clamp(0, h as isize - 1) as usize);
                buf.fill(0.0);
                for (k, &wk) in (1..=r as isize).zip(&half) {
                    let (a, b) = (row(2 * j as isize + k), row(2 * j as isize + 1 - k));
                    for ((o, &p), &q) in buf.iter_mut().zip(a).zip(b) {
                        *o += wk * (p + q);
                    }
                }
                // Padded pixel P = fine pixel (P - r), clamped; split by parity of P.
                let npad = w + 2 * r + 2;
                even.clear();
                odd.clear();
                for pp in 0..npad {
                    let x = (pp as isize - r as isize).clamp(0, w as isize - 1) as usize;
                    let px = &buf[x * c..x * c + c];
                    if pp % 2 == 0 {
                        even.extend_from_slice(px);
                    } else {
                        odd.extend_from_slice(px);
                    }
                }
                // fine pixel 2i + k sits at padded 2i + k + r.
                let n = out.len();
                out.fill(0.0);
                for (k, &wk) in (1..=r).zip(&half) {
                    let (pa, pb) = (k + r, 1 + r - k); // padded offsets of 2i+k and 2i+1-k
                    let sa = if pa % 2 == 0 { &even[..] } else { &odd[..] };
                    let sb = if pb % 2 == 0 { &even[..] } else { &odd[..] };
                    let (sa, sb) = (
                        &sa[pa / 2 * c..pa / 2 * c + n],
                        &sb[pb / 2 * c..pb / 2 * c + n],
                    );
                    for ((o, &p), &q) in out.iter_mut().zip(sa).zip(sb) {
                        *o += wk * (p + q);
                    }
                }
            },
        );
    dst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::sampled;

    #[test]
    fn sizes_round_up_and_stop_at_one_pixel() {
        let p = Pyramid::new(
            &Image::new(13, 6, 3),
            &PyramidOptions {
                levels: 10,
                ..Default::default()
            },
        )
        .unwrap();
        let sizes: Vec<_> = p.levels().iter().map(|l| (l.width(), l.height())).collect();
        assert_eq!(sizes, vec![(13, 6), (7, 3), (4, 2), (2, 1), (1, 1)]);
        assert_eq!(p.level(2).channels(), 3);
    }

    #[test]
    fn levels_are_aligned_at_pixel_centres() {
        // A linear ramp is preserved by a symmetric kernel, so level-k pixel (i, j) must
        // hold f at level-0 position ((i + 0.5)·2^k, (j + 0.5)·2^k) -- i.e. x_k = x_0 / 2^k.
        let f = |x: f64, y: f64| 0.05 + 0.004 * x + 0.003 * y;
        let img = sampled(128, 96, f);
        let p = Pyramid::new(&img, &PyramidOptions::default()).unwrap();
        for k in 1..p.len() {
            let l = p.level(k);
            let s = 2f64.powi(k as i32);
            let m = 8 >> (k - 1); // stay clear of the clamped border
            for j in m..l.height() - m {
                for i in m..l.width() - m {
                    let want = f((i as f64 + 0.5) * s, (j as f64 + 0.5) * s);
                    let got = f64::from(l.pixel(i, j)[0]);
                    assert!(
                        (got - want).abs() < 1e-5,
                        "level {k} ({i},{j}): {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn level_one_of_sinusoid_matches_closed_form() {
        // level 1 = (G_σ * f) at fine positions 2i + 1: damping exp(-σ²a²/2).
        let a = 0.2;
        let img = sampled(96, 8, |x, _| 0.5 + 0.4 * (a * x).sin());
        let p = Pyramid::new(&img, &PyramidOptions::default()).unwrap();
        let l = p.level(1);
        let damp = (-a * a / 2.0f64).exp();
        for i in 6..l.width() - 6 {
            let x0 = 2.0 * i as f64 + 1.0;
            let want = 0.5 + 0.4 * damp * (a * x0).sin();
            assert!((f64::from(l.pixel(i, 2)[0]) - want).abs() < 1e-3);
        }
    }

    #[test]
    fn mean_is_preserved_on_constant_and_taps_sum_to_one() {
        let taps = half_shift_taps(1.0, 4.0);
        let sum: f32 = taps.iter().sum();
        assert!((sum - 1.0).abs() < 1e-6);
        // symmetric around the half-pixel
        for t in 0..taps.len() {
            assert_eq!(taps[t], taps[taps.len() - 1 - t]);
        }
        let img = sampled(9, 7, |_, _| 0.3);
        let p = Pyramid::new(&img, &PyramidOptions::default()).unwrap();
        for l in p.levels() {
            assert!(l.data().iter().all(|v| (v - 0.3).abs() < 1e-6));
        }
    }

    #[test]
    fn gradient_pyramid_scales_gradients_per_level() {
        // f = 0.004 x at level 0 is 0.008 x_1 at level 1: gradients double per level.
        let mut img = Image::new(128, 128, 3);
        for y in 0..128 {
            for x in 0..128 {
                let v = 0.004 * (x as f32 + 0.5);
                img.pixel_mut(x, y).copy_from_slice(&[v, v, v]);
            }
        }
        let gp = GradientPyramid::new(
            &img,
            &PyramidOptions::default(),
            &GradientOptions::default(),
        )
        .unwrap();
        assert_eq!(gp.len(), 4);
        let via = GradientPyramid::from_pyramid(
            &Pyramid::new(&img, &PyramidOptions::default()).unwrap(),
            &GradientOptions::default(),
        )
        .unwrap();
        assert_eq!(gp, via);
        for k in 0..gp.len() {
            let l = gp.level(k);
            let s = l.sample(l.width() as f64 / 2.0, l.height() as f64 / 2.0);
            let want = 0.004 * 2f32.powi(k as i32);
            assert!((s.dx[0] - want).abs() < 1e-5, "level {k}: {}", s.dx[0]);
            assert!(s.dy[0].abs() < 1e-6);
        }
    }

    #[test]
    fn a_pyramid_from_a_finer_level_has_the_same_coarse_levels() {
        let img = sampled(97, 64, |x, y| {
            ((x * 0.3).sin() + (y * 0.2).cos()) * 0.25 + 0.5
        });
        let opts = PyramidOptions {
            levels: 4,
            ..PyramidOptions::default()
        };
        let grad = GradientOptions::default();
        let whole = GradientPyramid::new(&img, &opts, &grad).unwrap();
        let part = GradientPyramid::new_from(&img, &opts, &grad, 2).unwrap();
        assert_eq!((part.finest(), part.len()), (2, 4));
        for k in 2..4 {
            assert_eq!(part.level(k), whole.level(k), "level {k}");
        }
        // Asking for more than the levels wanted still builds the finest one asked for.
        let deep = GradientPyramid::new_from(&img, &opts, &grad, 5).unwrap();
        assert_eq!((deep.finest(), deep.len()), (5, 6));
        assert_eq!((deep.level(5).width(), deep.level(5).height()), (4, 2));
    }

    #[test]
    fn rejects_bad_options() {
        let img = Image::new(4, 4, 1);
        let zero = PyramidOptions {
            levels: 0,
            ..Default::default()
        };
        assert!(matches!(
            Pyramid::new(&img, &zero),
            Err(RasterError::Parameter(_))
        ));
        assert!(Pyramid::new(&Image::new(0, 0, 1), &PyramidOptions::default()).is_err());
    }
}
