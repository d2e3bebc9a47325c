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

/// Least turn (radians) at the vertex itself, over ±3 px, of a sharp corner: a square's
/// corner turns 73° there when no vertex lies on it, a small disk's outline (fewer than 24
/// vertices, where `k` is clamped to `n/8`) only 45° while its arms turn by 135°.
const MIN_VERTEX_TURN: f64 = 60.0 * std::f64::consts::PI / 180.0;

/// The sharp corners of a closed polygon of evenly spaced vertices: indices `i` where the
/// turning angle `θᵢ(k) = ∠(pᵢ − pᵢ₋ₖ, pᵢ₊ₖ − pᵢ)` is the largest within `k` vertices
/// either side (`k·h ≈ 3 px`) and at least `MIN_VERTEX_TURN`, and both the arms' turn
/// `∠(pᵢ₋ₖ − pᵢ₋₂ₖ, pᵢ₊₂ₖ − pᵢ₊ₖ)` and `θᵢ(2k)` exceed [`SHARP_TURN`] in magnitude (a
/// star's points, a letter's corners: the outline turns there between straight arms and
/// at both scales, while a bump of segmentation noise turns at the small scale only,
/// between parallel arms). The arms' turn does not depend on where the vertices fall:
/// `θᵢ(k)` of a square's corner is only 73° when no vertex lies on the corner.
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
    let arms_turn = |i: usize| {
        let a = res[(i + n - k) % n] - res[(i + n - 2 * k) % n];
        let b = res[(i + 2 * k) % n] - res[(i + k) % n];
        a.perp_dot(b).atan2(a.dot(b)).abs()
    };
    let turn: Vec<f64> = (0..n).map(|i| turn_over(i, k)).collect();
    (0..n)
        .filter(|&i| {
            arms_turn(i) > SHARP_TURN
                && turn[i] > MIN_VERTEX_TURN
                && turn_over(i, 2 * k) > SHARP_TURN
                && (1..=k).all(|j| turn[i] >= turn[(i + j) % n] && turn[i] > turn[(i + n - j) % n])
        })
        .collect()
}

/// Arc length (px) next to a corner where a contour traced on the blurred mask cuts the
/// corner off ([`sharpen_corners`]).
const CHAMFER: f64 = 2.0;
/// Arc length (px) beyond `CHAMFER` whose vertices define a corner's side lines.
const CORNER_ARM: f64 = 3.0;
/// Largest distance (px) of an arm vertex from its line for the arm to count as straight.
const ARM_STRAIGHTNESS: f64 = 0.35;
/// Largest distance (px) a corner may move to its sides' intersection.
const MAX_CORNER_SHIFT: f64 = 2.5;

/// The sharp corners at `corners` (indices of `res`, evenly spaced by `h`) put back
/// where their sides meet: the contour is traced on the mask blurred by σ ≈ 0.7 px
/// ([`ContourOptions`]), which cuts a corner off by about a pixel (a square's corner pixel
/// came out half uncovered). For each corner, a line is fitted (total least squares: the
/// centroid and the principal direction) to the vertices at arc distance
/// `CHAMFER`…`CHAMFER` + `CORNER_ARM` on either side; where both arms are straight
/// (every vertex within `ARM_STRAIGHTNESS` of its line) and the lines cross (at more
/// than about 15°) within `MAX_CORNER_SHIFT` of the vertex, the corner moves to the
/// crossing and the vertices between it and each arm are projected onto that arm's line.
/// A rounded or noisy corner stays as traced.
pub fn sharpen_corners(res: &[DVec2], h: f64, corners: &[usize]) -> Vec<DVec2> {
    let n = res.len();
    let mut out = res.to_vec();
    if h <= 0.0 || corners.is_empty() {
        return out;
    }
    let near = (CHAMFER / h).ceil() as usize;
    let far = near + (CORNER_ARM / h).ceil() as usize;
    if 2 * far + 1 > n {
        return out;
    }
    // The arm of `c` in direction `dir` (+1 or −1): the points `near..=far` vertices away.
    let arm = |c: usize, dir: isize| -> Vec<DVec2> {
        (near..=far)
            .map(|j| res[(c as isize + dir * j as isize).rem_euclid(n as isize) as usize])
            .collect()
    };
    // Total-least-squares line: (centroid, unit direction), if every point lies within
    // `ARM_STRAIGHTNESS` of it.
    let line = |pts: &[DVec2]| -> Option<(DVec2, DVec2)> {
        let c = pts.iter().copied().sum::<DVec2>() / pts.len() as f64;
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in pts {
            let d = *p - c;
            (sxx, sxy, syy) = (sxx + d.x * d.x, sxy + d.x * d.y, syy + d.y * d.y);
        }
        let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let dir = DVec2::new(angle.cos(), angle.sin());
        pts.iter()
            .all(|p| (*p - c).perp_dot(dir).abs() <= ARM_STRAIGHTNESS)
            .then_some((c, dir))
    };
    for &c in corners {
        let (Some((c1, d1)), Some((c2, d2))) = (line(&arm(c, -1)), line(&arm(c, 1))) else {
            continue;
        };
        let den = d1.perp_dot(d2);
        // Lines within ~15° of parallel: no corner to recover.
        if den.abs() < 0.25 {
            continue;
        }
        // c1 + s·d1 = c2 + t·d2  ⇒  s = (c2 − c1) × d2 / (d1 × d2).
        let corner = c1 + d1 * ((c2 - c1).perp_dot(d2) / den);
        if corner.distance(res[c]) > MAX_CORNER_SHIFT {
            continue;
        }
        out[c] = corner;
        // Each vertex between goes onto its arm's line, no farther from the arm than the
        // crossing is (a corner index one vertex off the apex must not push a point past it).
        let onto = |p: DVec2, c0: DVec2, d: DVec2| {
            let (t, tc) = ((p - c0).dot(d), (corner - c0).dot(d));
            let t = if tc >= 0.0 { t.min(tc) } else { t.max(tc) };
            c0 + d * t
        };
        for j in 1..near {
            let before = (c + n - j) % n;
            let after = (c + j) % n;
            out[before] = onto(res[before], c1, d1);
            out[after] = onto(res[after], c2, d2);
        }
    }
    out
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
