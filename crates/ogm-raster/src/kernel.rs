//! [`Kernel`]: sampled Gaussian and derivative-of-Gaussian correlation kernels.

/// Default half-width of a kernel in standard deviations: taps cover `|i| <= ceil(4σ)`.
///
/// The Gaussian mass beyond 4σ is 6.3e-5, so truncation changes a blurred value by less
/// than that times the signal's range.
pub const DEFAULT_TRUNCATE: f32 = 4.0;

/// A symmetric or antisymmetric 1-D correlation kernel with taps at offsets `-r..=r`.
///
/// Applying it at sample `n` gives `Σ_{i=-r}^{r} w_i · f[n + i]` (correlation, not flipped
/// convolution: the sign of the derivative kernel is chosen so that the result is `+f'`).
#[derive(Clone, Debug, PartialEq)]
pub struct Kernel {
    radius: usize,
    taps: Vec<f32>,
}

impl Kernel {
    /// The normalised sampled Gaussian `w_i = exp(-i²/2σ²) / Σ_j exp(-j²/2σ²)`,
    /// `r = ceil(truncate · σ)`; `σ = 0` gives the identity `[1]`.
    ///
    /// Sum of taps is exactly 1 (up to rounding), so constants are preserved; the sampled
    /// second moment `Σ i² w_i` equals `σ²` to within `~exp(-2π²σ²)` for `σ ≥ 0.8`
    /// (Poisson summation), which is what makes the closed-form tests hold.
    ///
    /// # Panics
    /// If `sigma` or `truncate` is negative or not finite.
    #[track_caller]
    pub fn gaussian(sigma: f32, truncate: f32) -> Self {
        check(sigma, truncate);
        if sigma == 0.0 {
            return Self {
                radius: 0,
                taps: vec![1.0],
            };
        }
        let r = (truncate * sigma).ceil().max(1.0) as usize;
        let s2 = f64::from(sigma) * f64::from(sigma);
        let raw: Vec<f64> = (-(r as i64)..=r as i64)
            .map(|i| (-(i * i) as f64 / (2.0 * s2)).exp())
            .collect();
        let sum: f64 = raw.iter().sum();
        Self {
            radius: r,
            taps: raw.iter().map(|w| (w / sum) as f32).collect(),
        }
    }

    /// The derivative-of-Gaussian kernel `w_i = i·G_σ(i) / Σ_j j²·G_σ(j)` (correlation form),
    /// so that `Σ w_i f[n+i] ≈ d/dx (G_σ * f)(n)`.
    ///
    /// From `d/dx (G*f)(x) = ∫ G(s) f'(x+s) ds = ∫ (s/σ²) G(s) f(x+s) ds`; the taps are
    /// normalised by their first moment `Σ i·w_i = 1`, so the derivative of a linear (and,
    /// by antisymmetry, a quadratic) function is exact. `r = ceil(truncate · σ)`.
    ///
    /// # Panics
    /// If `sigma` is not positive, or `truncate` negative or not finite.
    #[track_caller]
    pub fn gaussian_derivative(sigma: f32, truncate: f32) -> Self {
        check(sigma, truncate);
        assert!(sigma > 0.0, "a derivative-of-Gaussian needs sigma > 0");
        let r = (truncate * sigma).ceil().max(1.0) as usize;
        let s2 = f64::from(sigma) * f64::from(sigma);
        let raw: Vec<f64> = (-(r as i64)..=r as i64)
            .map(|i| i as f64 * (-(i * i) as f64 / (2.0 * s2)).exp())
            .collect();
        let moment: f64 = (-(r as i64)..=r as i64)
            .zip(&raw)
            .map(|(i, w)| i as f64 * w)
            .sum();
        Self {
            radius: r,
            taps: raw.iter().map(|w| (w / moment) as f32).collect(),
        }
    }

    /// Half-width `r`: taps run over offsets `-r..=r`.
    pub fn radius(&self) -> usize {
        self.radius
    }

    /// The `2r + 1` taps, offset `-r` first.
    pub fn taps(&self) -> &[f32] {
        &self.taps
    }

    /// The tap at `offset` (zero outside `-r..=r`).
    pub fn tap(&self, offset: isize) -> f32 {
        let i = offset + self.radius as isize;
        if i < 0 || i as usize >= self.taps.len() {
            0.0
        } else {
            self.taps[i as usize]
        }
    }
}

#[track_caller]
fn check(sigma: f32, truncate: f32) {
    assert!(
        sigma.is_finite() && sigma >= 0.0,
        "sigma must be finite and >= 0, got {sigma}"
    );
    assert!(
        truncate.is_finite() && truncate > 0.0,
        "truncate must be finite and > 0, got {truncate}"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_preserves_energy_and_variance() {
        for &s in &[0.8f32, 1.0, 1.5, 2.0, 3.7] {
            let k = Kernel::gaussian(s, DEFAULT_TRUNCATE);
            let sum: f64 = k.taps().iter().map(|&w| f64::from(w)).sum();
            assert!((sum - 1.0).abs() < 1e-6, "sigma {s}: sum {sum}");
            let var: f64 = (-(k.radius() as isize)..=k.radius() as isize)
                .map(|i| (i * i) as f64 * f64::from(k.tap(i)))
                .sum();
            let want = f64::from(s) * f64::from(s);
            assert!((var - want).abs() < 2e-3 * want, "sigma {s}: var {var}");
            // symmetric
            for i in 0..=k.radius() as isize {
                assert_eq!(k.tap(i), k.tap(-i));
            }
        }
    }

    #[test]
    fn derivative_kernel_moments() {
        for &s in &[0.8f32, 1.0, 2.5] {
            let k = Kernel::gaussian_derivative(s, DEFAULT_TRUNCATE);
            let r = k.radius() as isize;
            let m0: f64 = (-r..=r).map(|i| f64::from(k.tap(i))).sum();
            let m1: f64 = (-r..=r).map(|i| i as f64 * f64::from(k.tap(i))).sum();
            assert!(m0.abs() < 1e-7, "zero DC response, got {m0}");
            assert!((m1 - 1.0).abs() < 1e-6, "unit slope response, got {m1}");
            for i in 1..=r {
                assert_eq!(k.tap(i), -k.tap(-i));
                assert!(k.tap(i) > 0.0, "positive taps on the positive side");
            }
        }
    }

    #[test]
    fn radius_follows_sigma() {
        assert_eq!(Kernel::gaussian(1.0, 4.0).radius(), 4);
        assert_eq!(Kernel::gaussian(1.2, 3.0).radius(), 4);
        assert_eq!(Kernel::gaussian(0.0, 4.0).taps(), &[1.0]);
        assert_eq!(Kernel::gaussian(2.0, 4.0).tap(9), 0.0);
    }
}
