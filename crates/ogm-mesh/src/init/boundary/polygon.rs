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
    let (res, h) = resample_closed(polygon, spacing);
    if polygon.len() < 3 || sigma <= 0.0 || h <= 0.0 {
        return res;
    }
    gaussian_closed(&res, h, sigma)
}

/// The closed polygon resampled at `n = max(8, round(L / spacing))` points evenly spaced
/// in arc length, and the spacing `h = L/n` (polygons of fewer than 3 points, or of no
/// length, unchanged, with `h = 0`).
pub fn resample_closed(polygon: &[DVec2], spacing: f64) -> (Vec<DVec2>, f64) {
    let m = polygon.len();
    if m < 3 {
        return (polygon.to_vec(), 0.0);
    }
    let mut cum = Vec::with_capacity(m + 1);
    cum.push(0.0);
    for i in 0..m {
        let d = polygon[i].distance(polygon[(i + 1) % m]);
        cum.push(cum[i] + d);
    }
    let total = cum[m];
    if total <= 0.0 {
        return (polygon.to_vec(), 0.0);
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
    (res, h)
}

/// A closed polygon of vertices evenly spaced `h` apart in arc length smoothed by the
/// circular Gaussian of [`smooth_closed`].
pub fn gaussian_closed(res: &[DVec2], h: f64, sigma: f64) -> Vec<DVec2> {
    let n = res.len();
    if n < 3 || sigma <= 0.0 || h <= 0.0 {
        return res.to_vec();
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

/// Turning angle (radians) above which a boundary point is a sharp corner.
pub const SHARP_TURN: f64 = 75.0 * std::f64::consts::PI / 180.0;

/// The sharp corners of a closed polygon of evenly spaced vertices: indices `i` where the
/// turning angle `θᵢ(k) = ∠(pᵢ − pᵢ₋ₖ, pᵢ₊ₖ − pᵢ)` exceeds [`SHARP_TURN`] in magnitude both
/// over `k·h ≈ 3 px` and over `2k·h ≈ 6 px` of arc, and `θᵢ(k)` is the largest within `k`
/// vertices either side (a star's points, a letter's corners: the tangent turns there at
/// both scales, while a bump of segmentation noise turns at the small one only).
pub fn sharp_corners(res: &[DVec2], h: f64) -> Vec<usize> {
    let n = res.len();
    if n < 8 || h <= 0.0 {
        return Vec::new();
    }
    let k = ((3.0 / h).round() as usize).clamp(1, n / 8);
    let turn_over = |i: usize, k: usize| {
        let a = res[i] - res[(i + n - k) % n];
        let b = res[(i + k) % n] - res[i];
        a.perp_dot(b).atan2(a.dot(b)).abs()
    };
    let turn: Vec<f64> = (0..n).map(|i| turn_over(i, k)).collect();
    (0..n)
        .filter(|&i| {
            turn[i] > SHARP_TURN
                && turn_over(i, 2 * k) > SHARP_TURN
                && (1..=k).all(|j| turn[i] >= turn[(i + j) % n] && turn[i] > turn[(i + n - j) % n])
        })
        .collect()
}

/// [`gaussian_closed`] (spacing `h`) that keeps the sharp corners at `corners` (indices): each vertex is
/// pulled back towards its unsmoothed position by `wᵢ = exp(−dᵢ²/2σ²)`, `dᵢ` its arc
/// distance to the nearest corner, `p̂ᵢ = p̃ᵢ + wᵢ (pᵢ − p̃ᵢ)`: exact at a corner, the plain
/// smoothing a few σ away.
pub fn smooth_keeping_corners(res: &[DVec2], h: f64, sigma: f64, corners: &[usize]) -> Vec<DVec2> {
    let smooth = gaussian_closed(res, h, sigma);
    if corners.is_empty() || sigma <= 0.0 {
        return smooth;
    }
    let n = res.len();
    (0..n)
        .map(|i| {
            let d = corners
                .iter()
                .map(|&c| {
                    let k = (i + n - c) % n;
                    k.min(n - k) as f64 * h
                })
                .fold(f64::INFINITY, f64::min);
            let w = (-(d * d) / (2.0 * sigma * sigma)).exp();
            smooth[i] + (res[i] - smooth[i]) * w
        })
        .collect()
}
