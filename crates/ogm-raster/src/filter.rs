//! Separable correlation with clamp-to-edge borders: Gaussian blur and per-channel
//! derivative-of-Gaussian image derivatives (paper Sec. 4.1).

use rayon::prelude::*;

use crate::{Image, Kernel, RasterError, DEFAULT_TRUNCATE};

/// Correlates every row of `src` with `k` along `x`; samples past the left/right edge
/// repeat the edge pixel (clamp-to-edge).
pub(crate) fn correlate_rows(src: &Image, k: &Kernel) -> Image {
    let mut dst = Image::new(src.width(), src.height(), src.channels());
    let (stride, c) = (src.stride(), src.channels());
    if stride == 0 {
        return dst;
    }
    dst.data_mut()
        .par_chunks_mut(stride)
        .zip(src.data().par_chunks(stride))
        .for_each_init(Vec::new, |pad, (d, s)| {
            pad_row(s, c, k.radius(), pad);
            row_pass(pad, d, c, k);
        });
    dst
}

/// Correlates every column of `src` with `k` along `y`; rows past the top/bottom edge
/// repeat the edge row (clamp-to-edge).
pub(crate) fn correlate_cols(src: &Image, k: &Kernel) -> Image {
    let mut dst = Image::new(src.width(), src.height(), src.channels());
    let stride = src.stride();
    if stride == 0 {
        return dst;
    }
    dst.data_mut()
        .par_chunks_mut(stride)
        .enumerate()
        .for_each(|(y, d)| col_pass(src, y, d, k));
    dst
}

/// Writes `row` into `pad` with `r` copies of the first and last pixel on either side.
pub(crate) fn pad_row(row: &[f32], c: usize, r: usize, pad: &mut Vec<f32>) {
    let n = row.len();
    pad.clear();
    pad.reserve(n + 2 * r * c);
    for _ in 0..r {
        pad.extend_from_slice(&row[..c]);
    }
    pad.extend_from_slice(row);
    for _ in 0..r {
        pad.extend_from_slice(&row[n - c..]);
    }
}

/// `dst[j] = Σ_t k_t · pad[j + t·c]`: one row correlated along x, as contiguous
/// multiply-adds the compiler vectorises.
pub(crate) fn row_pass(pad: &[f32], dst: &mut [f32], c: usize, k: &Kernel) {
    let n = dst.len();
    dst.fill(0.0);
    for (t, &w) in k.taps().iter().enumerate() {
        let s = &pad[t * c..t * c + n];
        for (d, &v) in dst.iter_mut().zip(s) {
            *d += w * v;
        }
    }
}

/// Row `y` of `src` correlated along y with `k` into `dst` (clamp-to-edge).
pub(crate) fn col_pass(src: &Image, y: usize, dst: &mut [f32], k: &Kernel) {
    let r = k.radius() as isize;
    let h = src.height() as isize;
    dst.fill(0.0);
    for (t, &w) in k.taps().iter().enumerate() {
        let yy = (y as isize + t as isize - r).clamp(0, h - 1) as usize;
        for (d, &v) in dst.iter_mut().zip(src.row(yy)) {
            *d += w * v;
        }
    }
}

/// Separable Gaussian blur `G_σ * I` of every channel, taps to `ceil(4σ)`, clamp-to-edge
/// border. `σ = 0` returns a copy.
///
/// # Errors
/// [`RasterError::Parameter`] if `sigma` is negative or not finite.
pub fn gaussian_blur(image: &Image, sigma: f32) -> Result<Image, RasterError> {
    check_sigma(sigma, false)?;
    let k = Kernel::gaussian(sigma, DEFAULT_TRUNCATE);
    Ok(correlate_cols(&correlate_rows(image, &k), &k))
}

/// Per-channel image derivatives `(∂I/∂x, ∂I/∂y)` by derivative-of-Gaussian correlation at
/// scale `σ` (paper Sec. 4.1): `∂I/∂x = G'_σ(x) * G_σ(y) * I`, and likewise for `y`.
///
/// Units are sample values per pixel; `x` grows to the right, `y` downwards.
///
/// # Errors
/// [`RasterError::Parameter`] if `sigma` is not positive and finite.
pub fn derivatives(image: &Image, sigma: f32) -> Result<(Image, Image), RasterError> {
    check_sigma(sigma, true)?;
    let g = Kernel::gaussian(sigma, DEFAULT_TRUNCATE);
    let d = Kernel::gaussian_derivative(sigma, DEFAULT_TRUNCATE);
    let dx = correlate_cols(&correlate_rows(image, &d), &g);
    let dy = correlate_cols(&correlate_rows(image, &g), &d);
    Ok((dx, dy))
}

/// Checks a σ option.
pub(crate) fn check_sigma(sigma: f32, positive: bool) -> Result<(), RasterError> {
    if !sigma.is_finite() || sigma < 0.0 || (positive && sigma == 0.0) {
        return Err(RasterError::Parameter(format!(
            "sigma must be finite and {} 0, got {sigma}",
            if positive { ">" } else { ">=" }
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::sampled;

    /// Largest error against `want` over pixels at least `margin` from every edge.
    fn interior_error(img: &Image, margin: usize, want: impl Fn(f64, f64) -> f64) -> f64 {
        let mut worst: f64 = 0.0;
        for y in margin..img.height() - margin {
            for x in margin..img.width() - margin {
                let got = f64::from(img.pixel(x, y)[0]);
                worst = worst.max((got - want(x as f64 + 0.5, y as f64 + 0.5)).abs());
            }
        }
        worst
    }

    #[test]
    fn blur_of_sinusoid_matches_closed_form() {
        // G_σ * sin(ax + by) = exp(-σ²(a² + b²)/2) sin(ax + by)
        let (a, b) = (0.31, -0.17);
        for &s in &[1.0f32, 2.0] {
            let img = sampled(64, 48, |x, y| 0.5 + 0.4 * (a * x + b * y).sin());
            let out = gaussian_blur(&img, s).unwrap();
            let damp = (-(f64::from(s).powi(2)) * (a * a + b * b) / 2.0).exp();
            let err = interior_error(&out, 12, |x, y| 0.5 + 0.4 * damp * (a * x + b * y).sin());
            assert!(err < 1e-3, "sigma {s}: error {err}");
            // and the damping really happened (not an identity filter)
            let raw = interior_error(&img, 12, |x, y| 0.5 + 0.4 * damp * (a * x + b * y).sin());
            assert!(raw > 1e-2);
        }
    }

    #[test]
    fn blur_of_quadratic_adds_sigma_squared() {
        // G_σ * (x²/W²) = (x² + σ²)/W² exactly; the y-direction is constant.
        let s = 1.5f32;
        let img = sampled(40, 20, |x, _| x * x / 1600.0);
        let out = gaussian_blur(&img, s).unwrap();
        let s2 = f64::from(s * s);
        let err = interior_error(&out, 7, |x, _| (x * x + s2) / 1600.0);
        assert!(err < 1e-5, "error {err}");
    }

    #[test]
    fn derivatives_of_sinusoid_match_closed_form() {
        // ∂/∂x (G_σ * sin(ax+by)) = a·exp(-σ²(a²+b²)/2)·cos(ax+by)
        let (a, b) = (0.4, 0.23);
        let s = 1.0f32;
        let img = sampled(64, 64, |x, y| 0.5 + 0.5 * (a * x + b * y).sin());
        let (dx, dy) = derivatives(&img, s).unwrap();
        let damp = (-(f64::from(s).powi(2)) * (a * a + b * b) / 2.0).exp();
        let ex = interior_error(&dx, 8, |x, y| 0.5 * a * damp * (a * x + b * y).cos());
        let ey = interior_error(&dy, 8, |x, y| 0.5 * b * damp * (a * x + b * y).cos());
        assert!(ex < 1e-3 && ey < 1e-3, "errors {ex} {ey}");
    }

    #[test]
    fn derivatives_of_polynomial_match_closed_form() {
        // f = 0.1 + 0.01x - 0.02y + 1e-4 xy + 2e-4 x²: DoG of a quadratic is exact,
        // ∂f/∂x = 0.01 + 1e-4 y + 4e-4 x, ∂f/∂y = -0.02 + 1e-4 x.
        let f = |x: f64, y: f64| 0.1 + 0.01 * x - 0.02 * y + 1e-4 * x * y + 2e-4 * x * x;
        let img = sampled(50, 40, f);
        let (dx, dy) = derivatives(&img, 1.3).unwrap();
        let ex = interior_error(&dx, 7, |x, y| 0.01 + 1e-4 * y + 4e-4 * x);
        let ey = interior_error(&dy, 7, |x, _| -0.02 + 1e-4 * x);
        assert!(ex < 1e-5 && ey < 1e-5, "errors {ex} {ey}");
    }

    #[test]
    fn blur_keeps_constant_everywhere_including_borders() {
        let img = sampled(9, 5, |_, _| 0.625);
        let out = gaussian_blur(&img, 2.0).unwrap();
        for &v in out.data() {
            assert!((v - 0.625).abs() < 1e-6);
        }
        let (dx, dy) = derivatives(&img, 2.0).unwrap();
        assert!(dx.data().iter().chain(dy.data()).all(|v| v.abs() < 1e-6));
    }

    #[test]
    fn channels_are_independent() {
        let mut img = Image::new(12, 12, 3);
        for y in 0..12 {
            for x in 0..12 {
                img.pixel_mut(x, y)
                    .copy_from_slice(&[x as f32 * 0.05, 0.3, y as f32 * 0.1]);
            }
        }
        let (dx, dy) = derivatives(&img, 1.0).unwrap();
        let p = dx.pixel(6, 6);
        assert!((p[0] - 0.05).abs() < 1e-5 && p[1].abs() < 1e-6 && p[2].abs() < 1e-6);
        let q = dy.pixel(6, 6);
        assert!(q[0].abs() < 1e-6 && q[1].abs() < 1e-6 && (q[2] - 0.1).abs() < 1e-5);
    }

    #[test]
    fn rejects_bad_sigma() {
        let img = Image::new(4, 4, 1);
        assert!(matches!(
            gaussian_blur(&img, -1.0),
            Err(RasterError::Parameter(_))
        ));
        assert!(matches!(
            derivatives(&img, 0.0),
            Err(RasterError::Parameter(_))
        ));
        assert!(gaussian_blur(&img, 0.0).unwrap() == img);
    }
}
