//! Closed boundary polygons: tracing a mask's outline, orientation (signed area) and
//! smoothing (this module's frame and orientation: see the parent module).

use glam::DVec2;
use ogm_raster::{ContourOptions, Mask};

use crate::MeshError;

/// The outer sub-pixel contour of the largest component of `mask` (see
/// [`Mask::outer_contour`]), oriented as documented in this module.
pub fn trace_boundary(mask: &Mask, options: &ContourOptions) -> Result<Vec<DVec2>, MeshError> {
    let c = mask.outer_contour(options)?;
    Ok(c.points.iter().map(|&[x, y]| DVec2::new(x, y)).collect())
}

/// Shoelace area `½ Σ pᵢ × pᵢ₊₁` of a closed polygon (positive for this module's
/// orientation).
pub fn signed_area(polygon: &[DVec2]) -> f64 {
    let n = polygon.len();
    0.5 * (0..n)
        .map(|i| polygon[i].perp_dot(polygon[(i + 1) % n]))
        .sum::<f64>()
}

/// The closed polygon resampled at `n = max(8, round(L / spacing))` points evenly spaced
/// in arc length, then smoothed by a circular Gaussian of σ = `sigma` (arc length),
/// `p̃ᵢ = Σₖ wₖ p₍ᵢ₊ₖ₎ mod n`, `wₖ ∝ exp(−(k·h)²/2σ²)` with `h = L/n`, `|k| ≤ 3σ/h`.
pub fn smooth_closed(polygon: &[DVec2], spacing: f64, sigma: f64) -> Vec<DVec2> {
    let m = polygon.len();
    if m < 3 {
        return polygon.to_vec();
    }
    let mut cum = Vec::with_capacity(m + 1);
    cum.push(0.0);
    for i in 0..m {
        let d = polygon[i].distance(polygon[(i + 1) % m]);
        cum.push(cum[i] + d);
    }
    let total = cum[m];
    if total <= 0.0 {
        return polygon.to_vec();
    }
    let n = ((total / spacing.max(1e-3)).round() as usize).max(8);
    let h = total / n as f64;
    let mut res = Vec::with_capacity(n);
    let mut seg = 0;
    for k in 0..n {
        let s = k as f64 * h;
        while seg + 1 < m && cum[seg + 1] <= s {
            seg += 1;
        }
        let len = cum[seg + 1] - cum[seg];
        let t = if len > 0.0 { (s - cum[seg]) / len } else { 0.0 };
        res.push(polygon[seg].lerp(polygon[(seg + 1) % m], t));
    }
    if sigma <= 0.0 {
        return res;
    }
    let radius = ((3.0 * sigma / h).ceil() as usize).min(n / 2);
    let w: Vec<f64> = (0..=radius)
        .map(|k| (-(k as f64 * h).powi(2) / (2.0 * sigma * sigma)).exp())
        .collect();
    let norm = w[0] + 2.0 * w[1..].iter().sum::<f64>();
    (0..n)
        .map(|i| {
            let mut acc = res[i] * w[0];
            for (k, &wk) in w.iter().enumerate().skip(1) {
                acc += (res[(i + k) % n] + res[(i + n - k % n) % n]) * wk;
            }
            acc / norm
        })
        .collect()
}
