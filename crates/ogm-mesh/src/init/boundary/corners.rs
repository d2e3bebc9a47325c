//! Four corners on a closed boundary: principal axes of the enclosed area, the automatic
//! corner rule along them (or the user's corners), and the split into four sides.

use glam::DVec2;
use ogm_geom::segment_param;

use super::Axes;
use crate::MeshError;

/// Centroid and principal axes of the area enclosed by a closed polygon, from its exact
/// area moments by Green's theorem (with `cᵢ = pᵢ × pᵢ₊₁`: `A = ½Σcᵢ`,
/// `∫x dA = Σ(xᵢ+xᵢ₊₁)cᵢ/6`, `∫x² dA = Σ(xᵢ²+xᵢxᵢ₊₁+xᵢ₊₁²)cᵢ/12`,
/// `∫xy dA = Σ(2xᵢyᵢ + xᵢyᵢ₊₁ + xᵢ₊₁yᵢ + 2xᵢ₊₁yᵢ₊₁)cᵢ/24`); the axes are the eigenvectors
/// of the central second-moment matrix. Below `isotropy` (see [`BoundaryOptions`](super::BoundaryOptions)) the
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

/// `pos` with each position moved to the nearest unused `sharp` vertex within `L/16` of
/// arc (module docs of [`split_sides_snapped`]).
fn snap(poly: &[DVec2], mut pos: [Position; 4], sharp: &[usize]) -> [Position; 4] {
    let n = poly.len();
    if sharp.is_empty() || n == 0 {
        return pos;
    }
    let reach = n as f64 / 16.0;
    let mut used = vec![false; sharp.len()];
    for p in &mut pos {
        let key = p.key();
        let best = sharp
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, &i)| {
                let d = (i as f64 - key).abs();
                (d.min(n as f64 - d), k, i)
            })
            .filter(|&(d, _, _)| d <= reach)
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        if let Some((_, k, i)) = best {
            used[k] = true;
            *p = Position { edge: i, t: 0.0 };
        }
    }
    pos
}

/// An outline with at most four convex sharp corners (a quarter disk cut out by a frame
/// corner, a half disk, a triangle, a box) has a patch corner on each: as many of the
/// corners `auto` moved onto the sharp vertices (order kept), the others left where they
/// are — or, if no such choice is `valid`, spread evenly over the arc between their moved
/// neighbours; of the valid choices, the one that moves the corners least along the
/// outline (the sum of the four arc distances). `None` if there are no sharp corners, more
/// than four, or no valid choice. A sharp corner left inside a side is rounded by the
/// side's C2 spline, and with it the mesh (a quarter disk in the frame's corner left a
/// bevel of partly transparent pixels 6–9 px across there).
fn take_all_sharp(
    poly: &[DVec2],
    auto: [Position; 4],
    sharp: &[usize],
    valid: &dyn Fn(&[Position; 4]) -> bool,
) -> Option<[Position; 4]> {
    let n = poly.len();
    if n < 8 {
        return None;
    }
    // Convex corners only: a notch (the outline turning inwards, a face mask's ear) would
    // make a patch corner wider than a half turn.
    let orientation = super::signed_area(poly).signum();
    let mut sorted: Vec<usize> = sharp
        .iter()
        .copied()
        .filter(|&i| {
            let (a, b, c) = (poly[(i + n - 2) % n], poly[i], poly[(i + 2) % n]);
            (b - a).perp_dot(c - b) * orientation > 0.0
        })
        .collect();
    sorted.sort_unstable();
    let k = sorted.len();
    if k == 0 || k > 4 {
        return None;
    }
    let nf = n as f64;
    let arc = |a: f64, b: f64| {
        let d = (a - b).abs();
        d.min(nf - d)
    };
    let at = |key: f64| {
        let key = key.rem_euclid(nf);
        let edge = (key.floor() as usize).min(n - 1);
        Position {
            edge,
            t: key - edge as f64,
        }
    };
    // Every set of `k` of the four corners, in their order, onto the sharp corners in theirs
    // from each starting one: the other corners where they are, or spread over their arc.
    let mut kept_best: Option<(f64, [Position; 4])> = None;
    let mut spread_best: Option<(f64, [Position; 4])> = None;
    let consider = |best: &mut Option<(f64, [Position; 4])>, pos: [Position; 4]| {
        let cost: f64 = (0..4).map(|j| arc(auto[j].key(), pos[j].key())).sum();
        if valid(&pos) && best.as_ref().is_none_or(|b| cost < b.0) {
            *best = Some((cost, pos));
        }
    };
    for slots in (1u8..16).filter(|m| m.count_ones() as usize == k) {
        let chosen: Vec<usize> = (0..4).filter(|&j| slots & (1 << j) != 0).collect();
        for start in 0..k {
            let mut kept = auto;
            for (r, &slot) in chosen.iter().enumerate() {
                kept[slot] = Position {
                    edge: sorted[(start + r) % k],
                    t: 0.0,
                };
            }
            consider(&mut kept_best, kept);
            if k == 1 {
                continue;
            }
            let mut spread = kept;
            for (r, &p) in chosen.iter().enumerate() {
                let q = chosen[(r + 1) % k];
                let free = (q + 3 - p) % 4;
                let (from, to) = (kept[p].key(), kept[q].key());
                let gap = (to - from).rem_euclid(nf);
                for f in 1..=free {
                    spread[(p + f) % 4] = at(from + gap * f as f64 / (free + 1) as f64);
                }
            }
            consider(&mut spread_best, spread);
        }
    }
    kept_best.or(spread_best).map(|b| b.1)
}

/// The position on the polygon nearest to `p`.
fn project(poly: &[DVec2], p: DVec2) -> Position {
    let n = poly.len();
    let mut best = (f64::INFINITY, Position { edge: 0, t: 0.0 });
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let t = segment_param(p, a, b);
        let d = p.distance_squared(a + (b - a) * t);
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
    split_sides_snapped(polygon, corners, axes, &[], false)
}

/// [`split_sides`], with each automatic corner moved to the nearest of the polygon's
/// `sharp` corners (vertex indices) within `L/16` of arc (`L` the perimeter), one sharp
/// corner per patch corner: where the outline has a real corner (a star's point) the
/// patch has its corner there, so the two sides meet at the outline's angle instead of
/// one side rounding it. With `all_sharp`, an outline of one to four convex sharp corners
/// has a patch corner on each wherever they are ([`take_all_sharp`]).
pub(crate) fn split_sides_snapped(
    polygon: &[DVec2],
    corners: Option<[DVec2; 4]>,
    axes: &Axes,
    sharp: &[usize],
    all_sharp: bool,
) -> Result<([Vec<DVec2>; 4], [DVec2; 4]), MeshError> {
    if polygon.len() < 4 {
        return Err(MeshError::Object(format!(
            "a boundary of {} points cannot be split into four sides",
            polygon.len()
        )));
    }
    let pos: [Position; 4] = match corners {
        None => {
            let auto = auto_corners(polygon, axes);
            // Moving corners must keep their order and not shorten the shortest side much
            // (on a thin bar the middle of a short side turns as sharply as its corners).
            let n = polygon.len() as f64;
            let shortest = |keys: [f64; 4]| {
                (0..4)
                    .map(|k| (keys[(k + 1) % 4] - keys[k]).rem_euclid(n))
                    .fold(f64::INFINITY, f64::min)
            };
            let least = 0.75 * shortest(auto.map(Position::key));
            let valid = |pos: &[Position; 4]| {
                let keys = pos.map(Position::key);
                let distinct = (0..4).all(|k| (keys[k] - keys[(k + 1) % 4]).abs() > 1e-9);
                distinct && cyclic_order(keys) && shortest(keys) >= least
            };
            let snapped = snap(polygon, auto, sharp);
            let all = all_sharp
                .then(|| take_all_sharp(polygon, auto, sharp, &valid))
                .flatten();
            if let Some(all) = all {
                all
            } else if valid(&snapped) {
                snapped
            } else {
                auto
            }
        }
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
        // Given corners that fall on the same boundary point (the same click twice, or all
        // off to one side of the object) cannot be helped by giving corners.
        let advice = match corners {
            None => "give the corners explicitly",
            Some(_) => "give four corners spread around the object's outline",
        };
        return Err(MeshError::Object(format!(
            "the corners are not four distinct points in order around the boundary; {advice}"
        )));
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
