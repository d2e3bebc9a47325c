//! Where to cut a shape and how a cut separates it (`super` module docs, 2 and 4): the
//! smoothed outline, its concave points and the short cuts between them, and the seam that
//! turns a chord into two overlapping parts.

use glam::DVec2;
use ogm_raster::{Components, Connectivity, Mask, PixelRect, Region};

use super::super::boundary::{signed_area, smooth_closed, trace_boundary};
use super::super::options::InitOptions;
use super::{
    CANDIDATES, CUT_OVERLAP, MAX_CUT_RATIO, MAX_FALLBACK_CUT_RATIO, MAX_OUTLINE_POINTS,
    MIN_PART_AREA,
};

/// The smoothed outline of `mask`, subsampled to at most [`MAX_OUTLINE_POINTS`] points
/// evenly spaced in arc length (positive orientation).
pub(super) fn outline(mask: &Mask, options: &InitOptions) -> Option<Vec<DVec2>> {
    let mut poly = trace_boundary(mask, &options.boundary.contour).ok()?;
    if signed_area(&poly) < 0.0 {
        poly.reverse();
    }
    let b = &options.boundary;
    let smooth = smooth_closed(&poly, b.spacing, b.smooth_sigma);
    let length: f64 = (0..smooth.len())
        .map(|i| smooth[i].distance(smooth[(i + 1) % smooth.len()]))
        .sum();
    let spacing = (length / MAX_OUTLINE_POINTS as f64).max(b.spacing);
    let pts = smooth_closed(&smooth, spacing, 0.0);
    (pts.len() >= 8).then_some(pts)
}

/// The area of `mask`'s smoothed outline over that of its convex hull: 1 for a convex
/// shape, less the deeper its concavities (0 if it has no outline).
pub(super) fn solidity(mask: &Mask, options: &InitOptions) -> f64 {
    let Some(pts) = outline(mask, options) else {
        return 0.0;
    };
    signed_area(&pts).abs() / signed_area(&convex_hull(&pts)).abs().max(1e-9)
}

/// Candidate cuts `(i, j)` of a closed outline, by point index (module docs, 2–3), best
/// first; with `loose`, if no cut is within [`MAX_CUT_RATIO`], those within
/// [`MAX_FALLBACK_CUT_RATIO`].
pub(super) fn candidate_cuts(pts: &[DVec2], mask: &Mask, loose: bool) -> Vec<(usize, usize)> {
    let m = pts.len();
    let h = (0..m)
        .map(|i| pts[i].distance(pts[(i + 1) % m]))
        .sum::<f64>()
        / m as f64;
    let area = signed_area(pts);
    let hull = convex_hull(pts);
    let depth: Vec<f64> = pts.iter().map(|&p| distance_to_polygon(p, &hull)).collect();
    let deep = (0.03 * area.max(0.0).sqrt()).max(2.0);
    let reach = ((4.0 / h).round() as usize).max(1);
    let concave: Vec<usize> = (0..m)
        .filter(|&i| {
            depth[i] >= deep
                && (1..=reach)
                    .all(|k| depth[i] >= depth[(i + k) % m] && depth[i] > depth[(i + m - k) % m])
        })
        .collect();
    // Prefix sums of pᵢ × pᵢ₊₁ for the area on one side of a chord.
    let mut cross = vec![0.0; m + 1];
    for i in 0..m {
        cross[i + 1] = cross[i] + pts[i].perp_dot(pts[(i + 1) % m]);
    }
    let side_area = |i: usize, j: usize| -> f64 {
        // Outline from i forward to j, closed by the chord j → i.
        let along = if i <= j {
            cross[j] - cross[i]
        } else {
            cross[m] - cross[i] + cross[j]
        };
        0.5 * (along + pts[j].perp_dot(pts[i]))
    };
    let min_area = MIN_PART_AREA as f64;
    // Cuts within the short-cut rule's ratio; if there is none, and `loose`, within the
    // looser [`MAX_FALLBACK_CUT_RATIO`] (a notch at a corner of a backdrop: every chord
    // from it is long beside the arc it cuts off).
    let mut cands: Vec<(f64, usize, usize)> = Vec::new();
    let ratios: &[f64] = match loose {
        true => &[MAX_CUT_RATIO, MAX_FALLBACK_CUT_RATIO],
        false => &[MAX_CUT_RATIO],
    };
    for &max_ratio in ratios {
        for &i in &concave {
            for j in 0..m {
                let k = (j + m - i) % m;
                let arc = k.min(m - k) as f64 * h;
                let chord = pts[i].distance(pts[j]);
                if k == 0 || chord < 1.0 || chord > max_ratio * arc {
                    continue;
                }
                let one = side_area(i, j);
                if one < min_area || area - one < min_area {
                    continue;
                }
                if !chord_inside(mask, pts[i], pts[j]) {
                    continue;
                }
                let (lo, hi) = (i.min(j), i.max(j));
                cands.push((chord / arc, lo, hi));
            }
        }
        if !cands.is_empty() {
            break;
        }
    }
    cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    // Drop cuts whose both ends lie near a better cut's ends.
    let near = ((6.0 / h).round() as usize).max(1);
    let close = |a: usize, b: usize| {
        let k = (a + m - b) % m;
        k.min(m - k) <= near
    };
    let mut chosen: Vec<(usize, usize)> = Vec::new();
    for &(_, i, j) in &cands {
        if chosen
            .iter()
            .any(|&(a, b)| (close(a, i) && close(b, j)) || (close(a, j) && close(b, i)))
        {
            continue;
        }
        chosen.push((i, j));
        if chosen.len() == CANDIDATES {
            break;
        }
    }
    chosen
}

/// Whether the chord `a → b` between two outline points runs inside `mask` (every half
/// pixel along it, away from its ends by 1.5 px, falls on an object pixel).
fn chord_inside(mask: &Mask, a: DVec2, b: DVec2) -> bool {
    let len = a.distance(b);
    let steps = (len * 2.0).ceil() as usize;
    (0..=steps).all(|s| {
        let t = s as f64 / steps.max(1) as f64;
        let along = t * len;
        if along < 1.5 || len - along < 1.5 {
            return true;
        }
        let p = a.lerp(b, t);
        mask.get_or_false(p.x.floor() as isize, p.y.floor() as isize)
    })
}

/// `mask` cut along the chord `a → b` (module docs, 4): `(first, second)`, the larger part
/// with the seam and the overlap, and the smaller; `None` unless the cut leaves exactly two
/// parts of at least [`MIN_PART_AREA`] px.
pub(super) fn apply_cut(mask: &Mask, a: DVec2, b: DVec2) -> Option<(Mask, Mask)> {
    let d = (b - a).normalize_or_zero();
    let seam = seam_mask(mask, &[(a - d * 2.5, b + d * 2.5)]);
    let mut parts = separate(mask, &seam)?;
    if parts.len() != 2 {
        return None;
    }
    let second = parts.pop()?;
    Some((parts.pop()?, second))
}

/// The object pixels of `mask` within 0.75 px of any of the segments.
pub(crate) fn seam_mask(mask: &Mask, segments: &[(DVec2, DVec2)]) -> Mask {
    const REACH: f64 = 0.75;
    let (w, h) = (mask.width(), mask.height());
    let mut seam = Mask::filled(w, h, false);
    // Each segment over the pixels whose centres `(x + ½, y + ½)` can lie within `REACH`
    // of it: its bounding box grown by `REACH` (a cut costs its own length, not the
    // frame's area, however many holes are cut).
    let span = |lo: f64, hi: f64, n: usize| {
        let first = (lo - REACH - 0.5).ceil().max(0.0);
        let last = (hi + REACH - 0.5).floor().min(n as f64 - 1.0);
        (first <= last).then_some((first as usize, last as usize))
    };
    for &(a, b) in segments {
        let (Some((x0, x1)), Some((y0, y1))) = (
            span(a.x.min(b.x), a.x.max(b.x), w),
            span(a.y.min(b.y), a.y.max(b.y), h),
        ) else {
            continue;
        };
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                if mask.get(x, y) && distance_to_segment(c, a, b) <= REACH {
                    seam.set(x, y, true);
                }
            }
        }
    }
    seam
}

/// The parts of `mask` that removing `seam` leaves (module docs, 4), largest first, each
/// of at least [`MIN_PART_AREA`] px; `None` if fewer than two. Every connected piece of
/// the seam and of the crumbs goes to the first part it touches, and every part reaches
/// [`CUT_OVERLAP`] px under the parts after it, so that the parts' union is `mask` and no
/// crack opens between them.
pub(crate) fn separate(mask: &Mask, seam: &Mask) -> Option<Vec<Mask>> {
    let comps = mask.minus(seam).components(Connectivity::Eight);
    let mut regions: Vec<_> = comps.regions().to_vec();
    regions.sort_by(|p, q| q.area.cmp(&p.area).then(p.label.cmp(&q.label)));
    let big = regions
        .iter()
        .take_while(|r| r.area >= MIN_PART_AREA)
        .count();
    if big < 2 {
        return None;
    }
    let parts: Vec<Mask> = regions[..big].iter().map(|r| comps.mask(r.label)).collect();
    complete(mask, parts)
}

/// Disjoint `parts` of `mask` (in paint order) completed as [`separate`] completes its
/// parts: every connected piece of `mask` in no part goes to the first part it touches,
/// and every part reaches [`CUT_OVERLAP`] px under the parts after it (where that reach
/// joins the part); `None` if a piece touches no part or a part is not one 8-connected
/// piece.
pub(super) fn complete(mask: &Mask, mut parts: Vec<Mask>) -> Option<Vec<Mask>> {
    let big = parts.len();
    let placed = parts
        .iter()
        .fold(Mask::filled(mask.width(), mask.height(), false), |u, p| {
            u.or(p)
        });
    let rest = mask.minus(&placed).components(Connectivity::Eight);
    for r in rest.regions() {
        // The first part within 1.5 px of the piece: with a pixel among its 8-neighbours.
        let owner = (0..big).find(|&k| touches(&parts[k], &rest, r))?;
        let piece = rest.mask(r.label);
        parts[owner] = parts[owner].or(&piece);
    }
    // The parts are disjoint now: the later parts at a pixel are those whose index is
    // above its owner's. Each part's work is in its bounding box (grown by more than
    // `CUT_OVERLAP`: the distances there are those of the whole mask).
    let (w, h) = (mask.width(), mask.height());
    let boxes: Vec<PixelRect> = parts
        .iter()
        .map(|p| p.bounding_box())
        .collect::<Option<_>>()?;
    let mut owner = vec![u16::MAX; w * h];
    for (k, (p, b)) in parts.iter().zip(&boxes).enumerate() {
        for y in b.y0..b.y1 {
            for x in b.x0..b.x1 {
                if p.get(x, y) {
                    owner[y * w + x] = k as u16;
                }
            }
        }
    }
    let margin = CUT_OVERLAP.ceil() as usize + 2;
    for k in 0..big {
        let rect = boxes[k].grown(margin, w, h);
        let reach = parts[k].crop(rect).distance_to_object();
        let rw = rect.width();
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                let o = owner[y * w + x];
                let d = reach[(y - rect.y0) * rw + (x - rect.x0)];
                if o != u16::MAX && usize::from(o) > k && d <= CUT_OVERLAP {
                    parts[k].set(x, y, true);
                }
            }
        }
        // Only the reach that joins the part: across a gap narrower than the overlap (a
        // bay's mouth) it would be a piece of its own. Every piece holding pixels of the
        // part's own stays (a part in several pieces is refused below, as before).
        let pieces = parts[k].crop(rect).components(Connectivity::Eight);
        if pieces.len() > 1 {
            let labels = pieces.labels();
            let mut own = vec![false; pieces.len() + 1];
            for y in rect.y0..rect.y1 {
                for x in rect.x0..rect.x1 {
                    if usize::from(owner[y * w + x]) == k {
                        own[labels[(y - rect.y0) * rw + (x - rect.x0)] as usize] = true;
                    }
                }
            }
            let kept = Mask::from_fn(rw, rect.height(), |x, y| own[labels[y * rw + x] as usize]);
            parts[k] = kept.uncrop(rect.x0, rect.y0, w, h);
        }
    }
    parts
        .iter()
        .zip(&boxes)
        .all(|(m, b)| {
            let rect = b.grown(margin + 1, w, h);
            m.crop(rect).components(Connectivity::Eight).len() == 1
        })
        .then_some(parts)
}

/// Whether `part` has a pixel within 1.5 px of region `r` of `pieces` (the region's
/// pixels or their 8-neighbours).
fn touches(part: &Mask, pieces: &Components, r: &Region) -> bool {
    let w = part.width();
    let labels = pieces.labels();
    (r.bbox.y0..r.bbox.y1).any(|y| {
        (r.bbox.x0..r.bbox.x1).any(|x| {
            labels[y * w + x] == r.label
                && (-1..=1).any(|dy| {
                    (-1..=1).any(|dx| part.get_or_false(x as isize + dx, y as isize + dy))
                })
        })
    })
}

/// Distance from `p` to the segment `a → b`.
fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

/// Distance from `p` to the nearest edge of the closed polygon `poly`.
fn distance_to_polygon(p: DVec2, poly: &[DVec2]) -> f64 {
    (0..poly.len())
        .map(|i| distance_to_segment(p, poly[i], poly[(i + 1) % poly.len()]))
        .fold(f64::INFINITY, f64::min)
}

/// The convex hull of `pts` (Andrew's monotone chain), counter-clockwise in a y-up frame.
fn convex_hull(pts: &[DVec2]) -> Vec<DVec2> {
    let mut p = pts.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let turn = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}
