//! An object's boundary as four Bézier sides (paper Sec. 4.3): tracing, smoothing,
//! splitting at four corners along the principal axes, least-squares cubic B-spline fitting.
//!
//! Frame and orientation: image coordinates, `x` right, `y` down. A boundary polygon here is
//! closed (last vertex joins the first) and has positive shoelace area in that frame (the
//! object lies to the right of the direction of travel: clockwise on screen), like
//! [`ogm_raster::Contour`]. Walking it from the top-left corner one meets top-right,
//! bottom-right, bottom-left; the sides of the [`CoonsPatch`] are then `top` (TL → TR),
//! `right` (TR → BR), `bottom` (BL → BR, walked backwards) and `left` (TL → BL, backwards),
//! so the patch is not mirrored: `∂C/∂u × ∂C/∂v > 0` like the image frame's `x × y`.

use glam::DVec2;
use kurbo::CubicBez;
use ogm_geom::{to_point, BezierSpline, CoonsPatch};
use ogm_raster::{ContourOptions, Mask};

use crate::MeshError;

/// Options of [`fit_boundary`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryOptions {
    /// Tracing of a mask's outer contour (marching squares on the smoothed mask).
    pub contour: ContourOptions,
    /// The traced polygon is resampled at this arc-length spacing (pixels) before smoothing.
    /// Default 1.0.
    pub spacing: f64,
    /// σ (pixels of arc length) of the Gaussian that smooths the resampled polygon; 0 keeps
    /// it. A circle of radius `R` shrinks by about `σ²/(2R)`. Default 2.0.
    pub smooth_sigma: f64,
    /// Largest distance (pixels) from a smoothed boundary point to its side's fitted
    /// spline. Default 0.5.
    pub tolerance: f64,
    /// Most Bézier segments per side; if the tolerance is not met with this many, the
    /// best fit is kept (its error is reported). Default 48.
    pub max_segments: usize,
    /// Principal axes are used only when `(λ₁ − λ₂)/(λ₁ + λ₂)` of the boundary's second
    /// moments exceeds this; rounder objects take the image axes, so the split of a
    /// near-circle does not spin with pixel noise. Default 0.05 (axis ratio ≈ 1.05).
    pub isotropy: f64,
}

impl Default for BoundaryOptions {
    fn default() -> Self {
        Self {
            contour: ContourOptions::default(),
            spacing: 1.0,
            smooth_sigma: 2.0,
            tolerance: 0.5,
            max_segments: 48,
            isotropy: 0.05,
        }
    }
}

/// The frame the automatic corners are chosen in: centroid and two orthonormal axes with
/// the standard deviations of the shape along them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes {
    /// Centroid of the enclosed area.
    pub centre: DVec2,
    /// The `u` axis (`x ≥ 0` component): the principal axis closer to the image's `x`, or
    /// the image's `x` for a near-isotropic shape.
    pub u: DVec2,
    /// The `v` axis, `u` turned by +90° in the `y`-down frame (`(−u.y, u.x)`).
    pub v: DVec2,
    /// Standard deviation of the area along `u`.
    pub su: f64,
    /// Standard deviation of the area along `v`.
    pub sv: f64,
    /// `(λ₁ − λ₂)/(λ₁ + λ₂)` of the central second moments (0 for a disk).
    pub anisotropy: f64,
}

/// How well one side was fitted.
#[derive(Clone, Debug, PartialEq)]
pub struct SideFit {
    /// The fitted side, oriented as the Coons patch needs it.
    pub spline: BezierSpline,
    /// Largest distance (pixels) from a smoothed boundary point of this side to the spline.
    pub max_error: f64,
    /// Mean of those distances.
    pub mean_error: f64,
}

/// A boundary split into four fitted sides and the Coons patch they bound.
#[derive(Clone, Debug)]
pub struct BoundaryFit {
    /// The Coons patch of the four sides.
    pub patch: CoonsPatch,
    /// Fits of `top`, `right`, `bottom`, `left`.
    pub sides: [SideFit; 4],
    /// The corners TL, TR, BR, BL (on the smoothed boundary).
    pub corners: [DVec2; 4],
    /// The smoothed polygon that was fitted.
    pub smoothed: Vec<DVec2>,
    /// The frame the corners were chosen in.
    pub axes: Axes,
}

impl BoundaryFit {
    /// Total Bézier segments over the four sides.
    pub fn segment_count(&self) -> usize {
        self.sides.iter().map(|s| s.spline.num_segments()).sum()
    }

    /// `(max, mean)` distance from each point of `polygon` (e.g. the traced contour) to the
    /// nearest of the four fitted sides.
    pub fn distance_to(&self, polygon: &[DVec2]) -> (f64, f64) {
        let mut max: f64 = 0.0;
        let mut sum = 0.0;
        for &p in polygon {
            let d = self
                .sides
                .iter()
                .map(|s| s.spline.nearest(p, 1e-6).1)
                .fold(f64::INFINITY, f64::min);
            max = max.max(d);
            sum += d;
        }
        (max, sum / polygon.len().max(1) as f64)
    }
}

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

/// Centroid and principal axes of the area enclosed by a closed polygon, from its exact
/// area moments by Green's theorem (with `cᵢ = pᵢ × pᵢ₊₁`: `A = ½Σcᵢ`,
/// `∫x dA = Σ(xᵢ+xᵢ₊₁)cᵢ/6`, `∫x² dA = Σ(xᵢ²+xᵢxᵢ₊₁+xᵢ₊₁²)cᵢ/12`,
/// `∫xy dA = Σ(2xᵢyᵢ + xᵢyᵢ₊₁ + xᵢ₊₁yᵢ + 2xᵢ₊₁yᵢ₊₁)cᵢ/24`); the axes are the eigenvectors
/// of the central second-moment matrix. Below `isotropy` (see [`BoundaryOptions`]) the
/// image axes are used.
pub fn principal_axes(polygon: &[DVec2], isotropy: f64) -> Result<Axes, MeshError> {
    let n = polygon.len();
    let (mut a, mut mx, mut my, mut mxx, mut myy, mut mxy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (polygon[i], polygon[(i + 1) % n]);
        let c = p.perp_dot(q);
        a += c;
        mx += (p.x + q.x) * c;
        my += (p.y + q.y) * c;
        mxx += (p.x * p.x + p.x * q.x + q.x * q.x) * c;
        myy += (p.y * p.y + p.y * q.y + q.y * q.y) * c;
        mxy += (2.0 * p.x * p.y + p.x * q.y + q.x * p.y + 2.0 * q.x * q.y) * c;
    }
    let area = 0.5 * a;
    if area.is_nan() || area <= 0.0 {
        return Err(MeshError::Object(format!(
            "the boundary encloses no area (signed area {area})"
        )));
    }
    let centre = DVec2::new(mx / (6.0 * area), my / (6.0 * area));
    let cxx = mxx / (12.0 * area) - centre.x * centre.x;
    let cyy = myy / (12.0 * area) - centre.y * centre.y;
    let cxy = mxy / (24.0 * area) - centre.x * centre.y;
    // Eigen-decomposition of [[cxx, cxy], [cxy, cyy]].
    let mean = 0.5 * (cxx + cyy);
    let diff = 0.5 * (cxx - cyy);
    let rad = diff.hypot(cxy);
    let anisotropy = if mean > 0.0 { rad / mean } else { 0.0 };
    let u = if anisotropy <= isotropy {
        DVec2::X
    } else {
        // Major axis angle θ = ½·atan2(2cxy, cxx − cyy); take the axis closer to x.
        let th = 0.5 * cxy.atan2(diff);
        let major = DVec2::new(th.cos(), th.sin());
        let minor = major.perp();
        let axis = if major.x.abs() >= minor.x.abs() {
            major
        } else {
            minor
        };
        if axis.x < 0.0 {
            -axis
        } else {
            axis
        }
    };
    let v = u.perp();
    // Variances along u and v.
    let var = |d: DVec2| cxx * d.x * d.x + 2.0 * cxy * d.x * d.y + cyy * d.y * d.y;
    Ok(Axes {
        centre,
        u,
        v,
        su: var(u).max(1e-12).sqrt(),
        sv: var(v).max(1e-12).sqrt(),
        anisotropy,
    })
}

/// A position on a closed polygon: edge `i` (from vertex `i` to `i + 1`) at fraction `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Position {
    edge: usize,
    t: f64,
}

impl Position {
    fn key(self) -> f64 {
        self.edge as f64 + self.t
    }
    fn point(self, poly: &[DVec2]) -> DVec2 {
        poly[self.edge].lerp(poly[(self.edge + 1) % poly.len()], self.t)
    }
}

/// The automatic corners (rule of `docs/init.md`): in the whitened frame
/// `w(p) = ((p − c)·u / σᵤ, (p − c)·v / σᵥ)` the corners are where the boundary crosses the
/// four diagonal rays from the centroid, `w ∥ (∓1, ∓1)` (TL, TR, BR, BL), the farthest
/// crossing on each ray; a ray the boundary does not cross takes the boundary point
/// extreme along it. An axis-aligned ellipse gets its corners at parametric angle 45°
/// (`(±a, ±b)/√2`), a rectangle at its corners, a disk on the image diagonals.
fn auto_corners(poly: &[DVec2], axes: &Axes) -> [Position; 4] {
    let n = poly.len();
    let w: Vec<DVec2> = poly
        .iter()
        .map(|&p| {
            let d = p - axes.centre;
            DVec2::new(d.dot(axes.u) / axes.su, d.dot(axes.v) / axes.sv)
        })
        .collect();
    let dirs = [
        DVec2::new(-1.0, -1.0),
        DVec2::new(1.0, -1.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(-1.0, 1.0),
    ];
    dirs.map(|d| {
        let mut best: Option<(f64, Position)> = None;
        for i in 0..n {
            let (a, b) = (w[i], w[(i + 1) % n]);
            let (ca, cb) = (d.perp_dot(a), d.perp_dot(b));
            if (ca > 0.0 && cb > 0.0) || (ca < 0.0 && cb < 0.0) || ca == cb {
                continue;
            }
            let t = (ca / (ca - cb)).clamp(0.0, 1.0);
            let reach = a.lerp(b, t).dot(d);
            if reach > 0.0 && best.is_none_or(|(r, _)| reach > r) {
                best = Some((reach, Position { edge: i, t }));
            }
        }
        best.map(|(_, p)| p).unwrap_or_else(|| {
            let i = (0..n)
                .max_by(|&i, &j| w[i].dot(d).total_cmp(&w[j].dot(d)))
                .unwrap_or(0);
            Position { edge: i, t: 0.0 }
        })
    })
}

/// The position on the polygon nearest to `p`.
fn project(poly: &[DVec2], p: DVec2) -> Position {
    let n = poly.len();
    let mut best = (f64::INFINITY, Position { edge: 0, t: 0.0 });
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let ab = b - a;
        let l2 = ab.length_squared();
        let t = if l2 > 0.0 {
            ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = p.distance_squared(a + ab * t);
        if d < best.0 {
            best = (d, Position { edge: i, t });
        }
    }
    best.1
}

/// The polygon's vertices walked forward from `a` to `b` (wrapping), both ends included.
fn walk(poly: &[DVec2], a: Position, b: Position) -> Vec<DVec2> {
    let n = poly.len();
    let mut out = vec![a.point(poly)];
    let mut i = (a.edge + 1) % n;
    // Number of whole vertices strictly between a and b going forward.
    let steps = if b.key() > a.key() {
        b.edge - a.edge
    } else {
        b.edge + n - a.edge
    };
    for _ in 0..steps {
        out.push(poly[i]);
        i = (i + 1) % n;
    }
    out.push(b.point(poly));
    out.dedup_by(|x, y| x.distance_squared(*y) < 1e-18);
    out
}

/// Whether `keys` (positions on a loop) are in strictly increasing cyclic order.
fn cyclic_order(keys: [f64; 4]) -> bool {
    let descents = (0..4).filter(|&k| keys[(k + 1) % 4] <= keys[k]).count();
    descents == 1
}

/// Splits a closed polygon at four corners into `top` (TL → TR), `right` (TR → BR),
/// `bottom` (BL → BR) and `left` (TL → BL) polylines.
///
/// `corners` given by the user are projected onto the polygon, put in the polygon's
/// (clockwise) order, and the one with the smallest `x + y` (then smallest `y`) becomes TL;
/// without them the automatic rule of `auto_corners` applies.
pub fn split_sides(
    polygon: &[DVec2],
    corners: Option<[DVec2; 4]>,
    axes: &Axes,
) -> Result<([Vec<DVec2>; 4], [DVec2; 4]), MeshError> {
    if polygon.len() < 4 {
        return Err(MeshError::Object(format!(
            "a boundary of {} points cannot be split into four sides",
            polygon.len()
        )));
    }
    let pos: [Position; 4] = match corners {
        None => auto_corners(polygon, axes),
        Some(c) => {
            let mut p = c.map(|q| project(polygon, q));
            p.sort_by(|a, b| a.key().total_cmp(&b.key()));
            let tl = (0..4)
                .min_by(|&i, &j| {
                    let (a, b) = (p[i].point(polygon), p[j].point(polygon));
                    (a.x + a.y)
                        .total_cmp(&(b.x + b.y))
                        .then(a.y.total_cmp(&b.y))
                })
                .unwrap_or(0);
            [p[tl], p[(tl + 1) % 4], p[(tl + 2) % 4], p[(tl + 3) % 4]]
        }
    };
    let keys = pos.map(Position::key);
    let distinct = (0..4).all(|k| (keys[k] - keys[(k + 1) % 4]).abs() > 1e-9);
    if !distinct || !cyclic_order(keys) {
        return Err(MeshError::Object(
            "the corners are not four distinct points in order around the boundary; give the \
             corners explicitly"
                .into(),
        ));
    }
    let [tl, tr, br, bl] = pos;
    let top = walk(polygon, tl, tr);
    let right = walk(polygon, tr, br);
    let mut bottom = walk(polygon, br, bl);
    bottom.reverse();
    let mut left = walk(polygon, bl, tl);
    left.reverse();
    Ok(([top, right, bottom, left], pos.map(|p| p.point(polygon))))
}

/// The four cubic B-spline basis functions non-zero at `t` on the clamped uniform knot
/// vector of `n` spans (`0,0,0,0, 1/n, …, (n−1)/n, 1,1,1,1`), and the index of the first
/// (Cox–de Boor recursion; Piegl & Tiller, *The NURBS Book*, algorithm A2.2).
fn basis(n: usize, t: f64) -> (usize, [f64; 4]) {
    let knot = |k: isize| -> f64 { ((k - 3).clamp(0, n as isize) as f64) / n as f64 };
    let span = 3 + ((t * n as f64).floor().max(0.0) as usize).min(n - 1);
    let (mut left, mut right) = ([0.0; 4], [0.0; 4]);
    let mut nb = [0.0; 4];
    nb[0] = 1.0;
    for j in 1..=3 {
        left[j] = t - knot(span as isize + 1 - j as isize);
        right[j] = knot((span + j) as isize) - t;
        let mut saved = 0.0;
        for r in 0..j {
            let temp = nb[r] / (right[r + 1] + left[j - r]);
            nb[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        nb[j] = saved;
    }
    (span - 3, nb)
}

/// Solves the symmetric positive definite system `A x = b` (dense Cholesky `A = LLᵀ`), two
/// right-hand sides at once. `a` is row-major `m × m`.
fn solve_spd(a: &mut [f64], m: usize, b: &mut [DVec2]) -> bool {
    for j in 0..m {
        let mut d = a[j * m + j];
        for k in 0..j {
            d -= a[j * m + k] * a[j * m + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j * m + j] = d;
        for i in j + 1..m {
            let mut s = a[i * m + j];
            for k in 0..j {
                s -= a[i * m + k] * a[j * m + k];
            }
            a[i * m + j] = s / d;
        }
    }
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= b[k] * a[i * m + k];
        }
        b[i] = s / a[i * m + i];
    }
    for i in (0..m).rev() {
        let mut s = b[i];
        for k in i + 1..m {
            s -= b[k] * a[k * m + i];
        }
        b[i] = s / a[i * m + i];
    }
    true
}

/// Least-squares clamped uniform cubic B-spline with `n` spans through the end points of
/// `pts` at parameters `ts`: control points `D₀ = p₀`, `D₍ₙ₊₂₎ = pₘ` fixed, the others
/// minimising `Σₖ |Σⱼ Nⱼ(tₖ) Dⱼ − pₖ|² + ε Σⱼ |Δ²Dⱼ|²` (ε tiny, only to keep spans without
/// points determined). Returned as `n` Bézier segments, one per span, each recovered
/// exactly from four samples of its polynomial (`b₁ = (−5v₀ + 18v₁ − 9v₂ + 2v₃)/6`,
/// `b₂ = (2v₀ − 9v₁ + 18v₂ − 5v₃)/6` for `vᵢ` at `i/3`), sharing end points bit-for-bit,
/// so the side is C2 and its parameter is the spline's own.
fn lsq_spline(pts: &[DVec2], ts: &[f64], n: usize) -> Option<BezierSpline> {
    let ncp = n + 3;
    let m = ncp - 2; // unknowns D_1 .. D_{n+1}
    let (p0, pm) = (pts[0], pts[pts.len() - 1]);
    let mut a = vec![0.0; m * m];
    let mut rhs = vec![DVec2::ZERO; m];
    for (&p, &t) in pts.iter().zip(ts) {
        let (first, nb) = basis(n, t);
        let mut target = p;
        for (k, &w) in nb.iter().enumerate() {
            let j = first + k;
            if j == 0 {
                target -= p0 * w;
            } else if j == ncp - 1 {
                target -= pm * w;
            }
        }
        for (k1, &w1) in nb.iter().enumerate() {
            let j1 = first + k1;
            if j1 == 0 || j1 == ncp - 1 {
                continue;
            }
            rhs[j1 - 1] += target * w1;
            for (k2, &w2) in nb.iter().enumerate() {
                let j2 = first + k2;
                if j2 == 0 || j2 == ncp - 1 {
                    continue;
                }
                a[(j1 - 1) * m + (j2 - 1)] += w1 * w2;
            }
        }
    }
    // Second-difference regulariser over all control points, fixed ones moved to the rhs.
    let eps = 1e-6;
    for j in 1..ncp - 1 {
        let idx = [j - 1, j, j + 1];
        let c = [1.0, -2.0, 1.0];
        for (k1, &j1) in idx.iter().enumerate() {
            if j1 == 0 || j1 == ncp - 1 {
                continue;
            }
            for (k2, &j2) in idx.iter().enumerate() {
                let w = eps * c[k1] * c[k2];
                if j2 == 0 {
                    rhs[j1 - 1] -= p0 * w;
                } else if j2 == ncp - 1 {
                    rhs[j1 - 1] -= pm * w;
                } else {
                    a[(j1 - 1) * m + (j2 - 1)] += w;
                }
            }
        }
    }
    if !solve_spd(&mut a, m, &mut rhs) {
        return None;
    }
    let mut d = Vec::with_capacity(ncp);
    d.push(p0);
    d.extend_from_slice(&rhs);
    d.push(pm);
    let eval = |t: f64| {
        let (first, nb) = basis(n, t);
        (0..4).map(|k| d[first + k] * nb[k]).sum::<DVec2>()
    };
    let mut joins: Vec<DVec2> = (0..=n).map(|i| eval(i as f64 / n as f64)).collect();
    joins[0] = p0;
    joins[n] = pm;
    let segs = (0..n)
        .map(|i| {
            let (v0, v3) = (joins[i], joins[i + 1]);
            let v1 = eval((i as f64 + 1.0 / 3.0) / n as f64);
            let v2 = eval((i as f64 + 2.0 / 3.0) / n as f64);
            let b1 = (v0 * -5.0 + v1 * 18.0 - v2 * 9.0 + v3 * 2.0) / 6.0;
            let b2 = (v0 * 2.0 - v1 * 9.0 + v2 * 18.0 - v3 * 5.0) / 6.0;
            CubicBez::new(to_point(v0), to_point(b1), to_point(b2), to_point(v3))
        })
        .collect();
    BezierSpline::try_new(segs).ok()
}

/// Newton steps on `|S(t) − p|²` for every interior point (ends stay at 0 and 1), then
/// the residual distances `|S(tₖ) − pₖ|`.
fn reparametrise(spline: &BezierSpline, pts: &[DVec2], ts: &mut [f64]) -> Vec<f64> {
    let last = pts.len() - 1;
    for k in 1..last {
        let mut t = ts[k];
        for _ in 0..2 {
            let r = spline.eval(t) - pts[k];
            let d1 = spline.deriv(t);
            let d2 = spline.deriv2(t);
            let den = d1.length_squared() + r.dot(d2);
            if den > 0.0 {
                t = (t - r.dot(d1) / den).clamp(0.0, 1.0);
            }
        }
        ts[k] = t;
    }
    pts.iter()
        .zip(ts.iter())
        .map(|(&p, &t)| spline.eval(t).distance(p))
        .collect()
}

/// Fits one side (an open polyline, at least two points) with the fewest segments
/// `n = 1, 2, …, max_segments` whose least-squares C2 cubic spline (`lsq_spline`) keeps
/// every point within `tolerance`, parameters starting from normalised chord length and
/// refined by projection (three fit–reparametrise rounds per `n`). Errors are the final
/// point-to-curve residuals.
pub fn fit_side(points: &[DVec2], tolerance: f64, max_segments: usize) -> SideFit {
    let m = points.len();
    if m < 2 || points[0] == points[m - 1] && m < 3 {
        let p = points[0];
        return SideFit {
            spline: BezierSpline::line(p, *points.last().unwrap_or(&p)),
            max_error: 0.0,
            mean_error: 0.0,
        };
    }
    let mut chord = vec![0.0];
    for k in 1..m {
        let d = chord[k - 1] + points[k].distance(points[k - 1]);
        chord.push(d);
    }
    let total = chord[m - 1].max(f64::MIN_POSITIVE);
    let base: Vec<f64> = chord.iter().map(|c| c / total).collect();
    // At least ~3 points per span keep the least-squares problem well posed.
    let cap = max_segments.max(1).min(((m - 1) / 3).max(1));
    let mut best: Option<SideFit> = None;
    for n in 1..=cap {
        let mut ts = base.clone();
        let mut fit = None;
        for _ in 0..3 {
            let Some(s) = lsq_spline(points, &ts, n) else {
                break;
            };
            let errs = reparametrise(&s, points, &mut ts);
            fit = Some((s, errs));
        }
        let Some((spline, errs)) = fit else {
            continue;
        };
        let max_error = errs.iter().copied().fold(0.0, f64::max);
        let mean_error = errs.iter().sum::<f64>() / m as f64;
        let cand = SideFit {
            spline,
            max_error,
            mean_error,
        };
        if max_error <= tolerance {
            return cand;
        }
        if best.as_ref().is_none_or(|b| max_error < b.max_error) {
            best = Some(cand);
        }
    }
    best.unwrap_or_else(|| SideFit {
        spline: BezierSpline::line(points[0], points[m - 1]),
        max_error: f64::INFINITY,
        mean_error: f64::INFINITY,
    })
}

/// The whole automatic (or corner-guided) boundary pipeline on a closed polygon (e.g. a
/// traced contour): smoothing ([`smooth_closed`]), axes ([`principal_axes`]), four sides
/// ([`split_sides`]), a fit per side ([`fit_side`]) and their Coons patch.
pub fn fit_boundary(
    polygon: &[DVec2],
    corners: Option<[DVec2; 4]>,
    options: &BoundaryOptions,
) -> Result<BoundaryFit, MeshError> {
    let positive = |x: f64| x.is_finite() && x > 0.0;
    let valid = positive(options.tolerance)
        && positive(options.spacing)
        && options.smooth_sigma.is_finite()
        && options.smooth_sigma >= 0.0;
    if !valid {
        return Err(MeshError::Parameter(format!(
            "boundary tolerance and spacing must be > 0 and σ ≥ 0 (got {}, {}, {})",
            options.tolerance, options.spacing, options.smooth_sigma
        )));
    }
    let mut poly = polygon.to_vec();
    if signed_area(&poly) < 0.0 {
        poly.reverse();
    }
    let smoothed = smooth_closed(&poly, options.spacing, options.smooth_sigma);
    let axes = principal_axes(&smoothed, options.isotropy)?;
    let (sides, corners) = split_sides(&smoothed, corners, &axes)?;
    let fits = sides.map(|s| fit_side(&s, options.tolerance, options.max_segments));
    let [t, r, b, l] = fits.clone().map(|f| f.spline);
    let patch = CoonsPatch::try_new(t, r, b, l, 1e-9)?;
    Ok(BoundaryFit {
        patch,
        sides: fits,
        corners,
        smoothed,
        axes,
    })
}
