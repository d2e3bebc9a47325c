//! Sampling an [`Image`] at real-valued positions, with the analytic spatial gradient of
//! the interpolant: bilinear, and Catmull-Rom bicubic (C¹) where smoothness matters.
//!
//! Pixel-centre convention (used by the whole project): pixel `(i, j)` covers
//! `[i, i+1) × [j, j+1)` and its sample sits at its centre `(i + 0.5, j + 0.5)`; `x` grows
//! to the right, `y` downwards. Border rule: clamp-to-edge, i.e. the interpolant sees the
//! edge pixels repeated forever outside the image.

use crate::Image;

/// Bilinear set-up along one axis: the two clamped sample indices and the fraction.
#[inline]
pub(crate) fn linear_axis(p: f64, n: usize) -> (usize, usize, f32) {
    let u = p - 0.5;
    let (i, t) = floor_frac(u);
    let last = n as isize - 1;
    (
        i.clamp(0, last) as usize,
        (i + 1).clamp(0, last) as usize,
        t,
    )
}

/// `(⌊u⌋, u - ⌊u⌋)` without a libm call (`f64::floor` is one on baseline x86-64); the
/// fraction is clamped to `[0, 1]` so that saturated far-away positions stay finite.
#[inline]
fn floor_frac(u: f64) -> (isize, f32) {
    // Bounded so that `i ± 2` cannot overflow; far outside any image either way.
    let u = u.clamp(-1e15, 1e15);
    let i = u as isize; // truncates toward zero, NaN -> 0
    let i = if (i as f64) > u { i - 1 } else { i };
    (i, ((u - i as f64) as f32).clamp(0.0, 1.0))
}

/// Catmull-Rom weights `w_k(t)` for samples `-1, 0, 1, 2` and their derivatives `w_k'(t)`
/// (Keys 1981 with `a = -1/2`): `w_{-1} = (-t + 2t² - t³)/2`, `w_0 = (2 - 5t² + 3t³)/2`,
/// `w_1 = (t + 4t² - 3t³)/2`, `w_2 = (t³ - t²)/2`.
#[inline]
fn catmull_rom(t: f32) -> ([f32; 4], [f32; 4]) {
    let t2 = t * t;
    let t3 = t2 * t;
    (
        [
            0.5 * (-t + 2.0 * t2 - t3),
            0.5 * (2.0 - 5.0 * t2 + 3.0 * t3),
            0.5 * (t + 4.0 * t2 - 3.0 * t3),
            0.5 * (t3 - t2),
        ],
        [
            0.5 * (-1.0 + 4.0 * t - 3.0 * t2),
            0.5 * (-10.0 * t + 9.0 * t2),
            0.5 * (1.0 + 8.0 * t - 9.0 * t2),
            0.5 * (-2.0 * t + 3.0 * t2),
        ],
    )
}

/// Cubic set-up along one axis: the four clamped indices and the fraction.
#[inline]
fn cubic_axis(p: f64, n: usize) -> ([usize; 4], f32) {
    let u = p - 0.5;
    let (i, t) = floor_frac(u);
    let last = n as isize - 1;
    let idx = [-1, 0, 1, 2].map(|k| (i + k).clamp(0, last) as usize);
    (idx, t)
}

impl Image {
    /// Bilinear interpolation of every channel at `(x, y)` (pixel-centre convention,
    /// clamp-to-edge) into `out`, which must hold `channels()` samples.
    ///
    /// # Panics
    /// If the image is empty or `out` is too short.
    #[inline]
    pub fn sample_bilinear(&self, x: f64, y: f64, out: &mut [f32]) {
        let c = self.channels();
        let (x0, x1, tx) = linear_axis(x, self.width());
        let (y0, y1, ty) = linear_axis(y, self.height());
        let (r0, r1) = (self.row(y0), self.row(y1));
        for k in 0..c {
            let a = r0[x0 * c + k] + tx * (r0[x1 * c + k] - r0[x0 * c + k]);
            let b = r1[x0 * c + k] + tx * (r1[x1 * c + k] - r1[x0 * c + k]);
            out[k] = a + ty * (b - a);
        }
    }

    /// Bilinear interpolation and its exact spatial gradient: `value`, `dx = ∂/∂x`,
    /// `dy = ∂/∂y` of the bilinear interpolant (piecewise; one-sided at pixel centres,
    /// zero beyond the outer pixel centres where the border is clamped).
    ///
    /// # Panics
    /// If the image is empty or an output slice is shorter than `channels()`.
    #[inline]
    pub fn sample_bilinear_grad(
        &self,
        x: f64,
        y: f64,
        value: &mut [f32],
        dx: &mut [f32],
        dy: &mut [f32],
    ) {
        let c = self.channels();
        let (x0, x1, tx) = linear_axis(x, self.width());
        let (y0, y1, ty) = linear_axis(y, self.height());
        let (r0, r1) = (self.row(y0), self.row(y1));
        for k in 0..c {
            let (p00, p10) = (r0[x0 * c + k], r0[x1 * c + k]);
            let (p01, p11) = (r1[x0 * c + k], r1[x1 * c + k]);
            let a = p00 + tx * (p10 - p00);
            let b = p01 + tx * (p11 - p01);
            value[k] = a + ty * (b - a);
            dx[k] = (1.0 - ty) * (p10 - p00) + ty * (p11 - p01);
            dy[k] = b - a;
        }
    }

    /// Catmull-Rom bicubic interpolation of every channel at `(x, y)` into `out`.
    /// Interpolates the pixel values, is C¹, and reproduces quadratics in the interior.
    ///
    /// # Panics
    /// If the image is empty or `out` is too short.
    pub fn sample_bicubic(&self, x: f64, y: f64, out: &mut [f32]) {
        let c = self.channels();
        let (xi, tx) = cubic_axis(x, self.width());
        let (yi, ty) = cubic_axis(y, self.height());
        let (wx, _) = catmull_rom(tx);
        let (wy, _) = catmull_rom(ty);
        out[..c].fill(0.0);
        for (j, &yy) in yi.iter().enumerate() {
            let row = self.row(yy);
            for (i, &xx) in xi.iter().enumerate() {
                let w = wx[i] * wy[j];
                for k in 0..c {
                    out[k] += w * row[xx * c + k];
                }
            }
        }
    }

    /// Catmull-Rom bicubic interpolation with its analytic gradient
    /// `∂/∂x = Σ w_i'(tx) w_j(ty) p_ij`, `∂/∂y = Σ w_i(tx) w_j'(ty) p_ij`.
    ///
    /// # Panics
    /// If the image is empty or an output slice is shorter than `channels()`.
    pub fn sample_bicubic_grad(
        &self,
        x: f64,
        y: f64,
        value: &mut [f32],
        dx: &mut [f32],
        dy: &mut [f32],
    ) {
        let c = self.channels();
        let (xi, tx) = cubic_axis(x, self.width());
        let (yi, ty) = cubic_axis(y, self.height());
        let (wx, dwx) = catmull_rom(tx);
        let (wy, dwy) = catmull_rom(ty);
        value[..c].fill(0.0);
        dx[..c].fill(0.0);
        dy[..c].fill(0.0);
        for (j, &yy) in yi.iter().enumerate() {
            let row = self.row(yy);
            for (i, &xx) in xi.iter().enumerate() {
                let (w, wdx, wdy) = (wx[i] * wy[j], dwx[i] * wy[j], wx[i] * dwy[j]);
                for k in 0..c {
                    let p = row[xx * c + k];
                    value[k] += w * p;
                    dx[k] += wdx * p;
                    dy[k] += wdy * p;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::Image;

    fn ramp(w: usize, h: usize) -> Image {
        let mut img = Image::new(w, h, 2);
        for y in 0..h {
            for x in 0..w {
                let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
                img.pixel_mut(x, y)
                    .copy_from_slice(&[0.1 + 0.03 * cx - 0.02 * cy, 0.002 * cx * cy]);
            }
        }
        img
    }

    /// A smooth-but-irregular test image.
    fn wavy(w: usize, h: usize) -> Image {
        let mut img = Image::new(w, h, 1);
        for y in 0..h {
            for x in 0..w {
                let v = (0.7 * x as f32).sin() * (0.45 * y as f32 + 0.3).cos();
                img.pixel_mut(x, y)[0] = 0.5 + 0.4 * v;
            }
        }
        img
    }

    #[test]
    fn pixel_centres_are_interpolated_exactly() {
        let img = wavy(7, 5);
        let mut out = [0.0f32];
        for y in 0..5 {
            for x in 0..7 {
                let want = img.pixel(x, y)[0];
                img.sample_bilinear(x as f64 + 0.5, y as f64 + 0.5, &mut out);
                assert!((out[0] - want).abs() < 1e-6);
                img.sample_bicubic(x as f64 + 0.5, y as f64 + 0.5, &mut out);
                assert!((out[0] - want).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn linear_functions_are_reproduced_in_the_interior() {
        let img = ramp(10, 9);
        let (mut v, mut dx, mut dy) = ([0.0f32; 2], [0.0f32; 2], [0.0f32; 2]);
        for &(x, y) in &[(2.3, 3.7), (5.01, 1.6), (7.9, 6.2)] {
            let want = 0.1 + 0.03 * x - 0.02 * y;
            img.sample_bilinear_grad(x, y, &mut v, &mut dx, &mut dy);
            assert!((f64::from(v[0]) - want).abs() < 1e-5);
            assert!((dx[0] - 0.03).abs() < 1e-5 && (dy[0] + 0.02).abs() < 1e-5);
            img.sample_bicubic_grad(x, y, &mut v, &mut dx, &mut dy);
            assert!((f64::from(v[0]) - want).abs() < 1e-5);
            assert!((dx[0] - 0.03).abs() < 1e-5 && (dy[0] + 0.02).abs() < 1e-5);
            // bilinear is exact on the bilinear channel x·y too
            img.sample_bilinear_grad(x, y, &mut v, &mut dx, &mut dy);
            assert!((f64::from(v[1]) - 0.002 * x * y).abs() < 1e-5);
            assert!((f64::from(dx[1]) - 0.002 * y).abs() < 1e-5);
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let img = wavy(12, 10);
        let h = 1e-3;
        let (mut v, mut dx, mut dy) = ([0.0f32], [0.0f32], [0.0f32]);
        let (mut a, mut b) = ([0.0f32], [0.0f32]);
        // positions away from pixel centres (bilinear kinks) and including the clamped border
        for &(x, y) in &[
            (3.27, 4.81),
            (0.2, 2.4),
            (11.9, 9.7),
            (6.61, 0.33),
            (8.4, 5.1),
        ] {
            img.sample_bicubic_grad(x, y, &mut v, &mut dx, &mut dy);
            img.sample_bicubic(x + h, y, &mut a);
            img.sample_bicubic(x - h, y, &mut b);
            let fdx = (a[0] - b[0]) as f64 / (2.0 * h);
            img.sample_bicubic(x, y + h, &mut a);
            img.sample_bicubic(x, y - h, &mut b);
            let fdy = (a[0] - b[0]) as f64 / (2.0 * h);
            assert!(
                (f64::from(dx[0]) - fdx).abs() < 5e-4,
                "{x},{y}: {} vs {fdx}",
                dx[0]
            );
            assert!(
                (f64::from(dy[0]) - fdy).abs() < 5e-4,
                "{x},{y}: {} vs {fdy}",
                dy[0]
            );

            img.sample_bilinear_grad(x, y, &mut v, &mut dx, &mut dy);
            img.sample_bilinear(x + h, y, &mut a);
            img.sample_bilinear(x - h, y, &mut b);
            let fdx = (a[0] - b[0]) as f64 / (2.0 * h);
            img.sample_bilinear(x, y + h, &mut a);
            img.sample_bilinear(x, y - h, &mut b);
            let fdy = (a[0] - b[0]) as f64 / (2.0 * h);
            assert!((f64::from(dx[0]) - fdx).abs() < 5e-4);
            assert!((f64::from(dy[0]) - fdy).abs() < 5e-4);
        }
    }

    #[test]
    fn border_is_clamp_to_edge() {
        let img = wavy(6, 4);
        let (mut v, mut dx, mut dy) = ([0.0f32], [0.0f32], [0.0f32]);
        img.sample_bilinear_grad(-3.0, -7.5, &mut v, &mut dx, &mut dy);
        assert_eq!(v[0], img.pixel(0, 0)[0]);
        assert_eq!((dx[0], dy[0]), (0.0, 0.0));
        img.sample_bilinear_grad(100.0, 2.5, &mut v, &mut dx, &mut dy);
        assert!((v[0] - img.pixel(5, 2)[0]).abs() < 1e-7);
        assert_eq!(dx[0], 0.0);
        let mut c = [0.0f32];
        img.sample_bicubic(-50.0, 1e6, &mut c);
        assert!((c[0] - img.pixel(0, 3)[0]).abs() < 1e-6);
        // positions beyond isize range stay finite
        img.sample_bilinear_grad(1e300, -1e300, &mut v, &mut dx, &mut dy);
        assert_eq!(v[0], img.pixel(5, 0)[0]);
        assert_eq!((dx[0], dy[0]), (0.0, 0.0));
    }
}
