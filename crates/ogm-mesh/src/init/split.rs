//! Objects of any shape (issue 18, `docs/init.md`): an object whose single Coons patch
//! would fold is cut into parts that each take a Coons patch without folding, one mesh
//! per part.
//!
//! A four-sided Coons patch over a blob is fold-free, and a fold-free patch whose boundary
//! is the object's outline covers exactly the object (a map with a positive Jacobian that
//! takes the square's border once around a simple closed curve is one-to-one onto its
//! inside). Over a star, a letter or a bird it folds: the sides bend into the concavities
//! and the interior sweeps over the background between limbs. So:
//!
//! 1. **When.** The object's Coons patch is checked for folds (the initial fold warning,
//!    fraction `f` of the parameter square away from the corners); `f <`
//!    [`MIN_SPLIT_FOLD`] keeps it whole. An object with holes of at least
//!    [`MIN_PART_AREA`] px is cut open first (each hole by the shortest straight line
//!    through it to the outside, of 12 directions), since filling a hole paints the mesh
//!    over what the hole shows; smaller holes, and holes that objects painted later cover
//!    for the most part (a background around a cup), are filled as before.
//! 2. **Where to cut.** The smoothed outline's *concave points*: local maxima of the
//!    distance to the convex hull, deeper than `max(2 px, 0.03·√area)`. A cut is a straight
//!    chord from a concave point to another outline point, lying inside the object, with
//!    the *short-cut ratio* `r = |chord| / (shorter outline arc between its ends)` at most
//!    [`MAX_CUT_RATIO`] and both sides at least [`MIN_PART_AREA`] px (Singh, Seyranian &
//!    Hoffman's short-cut rule: people part shapes along short cuts between concavities).
//! 3. **Which cut.** The [`CANDIDATES`] best ratios (with cuts whose ends lie within a few
//!    px of a better one's dropped) are ranked by the area-weighted fold fraction of the
//!    Coons patches over the two polygons the chord cuts the outline into (sides fitted
//!    coarsely: at most 4 segments, 2 px); the [`FINALISTS`] best are then tried exactly —
//!    the mask is cut, both parts traced and their Coons patches built — and the cut with
//!    the least area-weighted fold fraction is taken.
//!    Parts that still fold are split again the same way (at most [`MAX_PARTS`] in all);
//!    the split is kept if its parts fold less, area-weighted, than the uncut object.
//! 4. **Seams.** A cut removes the pixels within 0.75 px of the chord (extended 2.5 px past
//!    both ends); the larger side takes them back and reaches [`CUT_OVERLAP`] px under the
//!    smaller side, which is painted after it. So the parts' union is the object, and the
//!    later part covers the seam: no crack between the meshes.
//! 5. **Grids.** Parts take grids from their own sides' lengths with one patch extent for
//!    all, chosen so that the parts have about as many control points together as the
//!    grid asked for the whole object (`InitOptions::cols`, `rows`), or the extent asked
//!    for (`InitOptions::patch_extent`). So thin parts get thin grids.
//!
//! Objects whose corners the guides give are never split; `InitOptions::split = false`
//! turns the rule off.

use std::sync::Arc;

use glam::DVec2;
use ogm_raster::{Components, Connectivity, Image, Mask, PixelRect, Region};
use rayon::prelude::*;

use self::holes::{cut_holes, large_holes};
use super::boundary::{fit_boundary, signed_area, smooth_closed, trace_boundary};
use super::guides::Guides;
use super::options::{InitOptions, InitWarning, Initial, Part};
use super::single::{
    fold_check, from_prepared, grid_for_extent, initial_object_with, prepare_mask, side_lengths,
};
use crate::MeshError;

/// Fold fraction from which an object is split: below it the fold is a sliver along the
/// outline that costs little coverage (IoU ≥ 0.985 on the sample masks), while cutting a
/// round object into parts costs the fit more than it gains (`docs/init.md`).
pub const MIN_SPLIT_FOLD: f64 = 0.02;
/// Most parts one object is cut into.
pub const MAX_PARTS: usize = 16;
/// Cuts tried at each split, best short-cut ratio first.
pub const CANDIDATES: usize = 8;
/// Largest short-cut ratio `|chord| / shorter arc` of a cut.
pub const MAX_CUT_RATIO: f64 = 0.5;
/// Smallest part, in pixels.
pub const MIN_PART_AREA: usize = 64;
/// How far (px) the earlier part of a cut reaches under the later one.
pub const CUT_OVERLAP: f32 = 5.0;
/// Outline points considered per shape, at most (the smoothed outline is subsampled).
const MAX_OUTLINE_POINTS: usize = 400;

/// The initial objects of one object mask: one, as [`initial_object_with`] makes it, or —
/// when its Coons patch folds, or it has holes that `later` (the objects painted after it)
/// does not cover for the most part, and `options.split` holds and the guides give no
/// corners — one per part of the split (module docs), in paint order. If a part cannot be
/// meshed the object is kept whole.
///
/// # Errors
/// As [`initial_object_with`] on the whole object.
pub(crate) fn initial_parts(
    image: &Image,
    mask: &Mask,
    later: &[&Mask],
    guides: &Guides,
    options: &InitOptions,
) -> Result<Vec<Initial>, MeshError> {
    let same_size = (mask.width(), mask.height()) == (image.width(), image.height());
    if !options.split || guides.corners.is_some() || guides.boundary.is_some() || !same_size {
        return initial_object_with(image, Some(mask), guides, options).map(|w| vec![w]);
    }
    // The whole object as `initial_object_with` makes it, keeping the prepared mask and
    // image (holes filled, inpainted) for the parts.
    options.validate()?;
    let mut warnings = Vec::new();
    let (filled, rgb) = prepare_mask(image, mask, options, &mut warnings)?;
    let whole = from_prepared(&rgb, filled.clone(), guides, options, warnings.clone())?;
    let fold_before = whole
        .warnings
        .iter()
        .find_map(|w| match w {
            InitWarning::Folded { fraction } => Some(*fraction),
            _ => None,
        })
        .unwrap_or(0.0);
    // A hole that objects painted later cover (a background around a cup) is filled as
    // before: the later object paints over it.
    let holes: Vec<Mask> = large_holes(mask)
        .into_iter()
        .filter(|h| 2 * covered(h, later) < h.count())
        .collect();
    if fold_before < MIN_SPLIT_FOLD && holes.is_empty() {
        return Ok(vec![whole]);
    }
    let pieces = if holes.is_empty() {
        decompose(&filled, fold_before, options)
    } else {
        // Small holes are filled as before; the large ones are cut open.
        let open = holes.iter().fold(filled.clone(), |m, h| m.minus(h));
        let Some(rings) = cut_holes(&open, &holes) else {
            return Ok(vec![whole]);
        };
        // The warning names only the holes that stay filled.
        let all = mask.holes();
        let filled_holes = all.len() - holes.len();
        let pixels = all.iter().map(|r| r.area).sum::<usize>()
            - holes.iter().map(Mask::count).sum::<usize>();
        warnings.retain(|w| !matches!(w, InitWarning::HolesFilled { .. }));
        if filled_holes > 0 {
            warnings.push(InitWarning::HolesFilled {
                holes: filled_holes,
                pixels,
            });
        }
        rings
            .into_iter()
            .flat_map(|p| {
                let p = p.fill_holes();
                let f = coons_fold(&p, options);
                decompose(&p, f, options)
            })
            .collect()
    };
    if pieces.len() < 2 {
        return Ok(vec![whole]);
    }
    let object_mask = Arc::new(pieces[1..].iter().fold(pieces[0].clone(), |u, p| u.or(p)));
    let extent = match options.patch_extent {
        Some(e) => e,
        None => matching_extent(&pieces, (options.cols + 1) * (options.rows + 1), options),
    };
    let part_options = InitOptions {
        patch_extent: Some(extent),
        ..options.clone()
    };
    // Each click goes to the last-painted part that holds it.
    let mut per = vec![Guides::default(); pieces.len()];
    for c in &guides.clicks {
        let (x, y) = (c.at.x.floor() as isize, c.at.y.floor() as isize);
        if let Some(k) = (0..pieces.len())
            .rev()
            .find(|&k| pieces[k].get_or_false(x, y))
        {
            per[k].clicks.push(*c);
        }
    }
    let n = pieces.len();
    let mut out = Vec::with_capacity(n);
    for (k, (piece, g)) in pieces.into_iter().zip(per).enumerate() {
        let w = if k == 0 {
            std::mem::take(&mut warnings)
        } else {
            Vec::new()
        };
        let mut init = match from_prepared(&rgb, piece, &g, &part_options, w) {
            Ok(i) => i,
            Err(_) => return Ok(vec![whole]),
        };
        let fold_after = init
            .warnings
            .iter()
            .find_map(|w| match w {
                InitWarning::Folded { fraction } => Some(*fraction),
                _ => None,
            })
            .unwrap_or(0.0);
        init.part = Some(Part {
            index: k,
            parts: n,
            fold_before,
            fold_after,
            object_mask: Arc::clone(&object_mask),
        });
        out.push(init);
    }
    Ok(out)
}

/// The patch extent that gives `pieces` about `points` control points in all (the grid the
/// user asked for the whole object): the extent `e` is scaled by `√(P(e)/points)`, `P(e)`
/// the parts' points at `e` ([`grid_for_extent`]), a few times, starting from the whole
/// object's mean patch side.
fn matching_extent(pieces: &[Mask], points: usize, options: &InitOptions) -> f64 {
    let s = options.min_patch_size;
    let sides: Vec<[f64; 4]> = pieces
        .iter()
        .filter_map(|p| {
            // Side lengths do not depend on where the part is: trace it in its own window.
            let local = p.crop(window(p, 4)?);
            let c = trace_boundary(&local, &options.boundary.contour).ok()?;
            fit_boundary(&c, None, &options.boundary)
                .ok()
                .map(|f| side_lengths(&f))
        })
        .collect();
    let count = |e: f64| -> usize {
        sides
            .iter()
            .map(|&l| {
                let (c, r) = grid_for_extent(l, e, s);
                (c + 1) * (r + 1)
            })
            .sum()
    };
    let perimeter: f64 = sides.iter().flatten().sum();
    let mut e = (perimeter / (2.0 * (options.cols + options.rows) as f64)).max(s);
    for _ in 0..6 {
        let p = count(e).max(1);
        e = (e * (p as f64 / points as f64).sqrt()).max(s);
    }
    e
}

/// The pixels of `hole` that any of the `later` masks covers.
fn covered(hole: &Mask, later: &[&Mask]) -> usize {
    hole.data()
        .iter()
        .enumerate()
        .filter(|&(i, &h)| h && later.iter().any(|l| l.data()[i]))
        .count()
}

/// The fraction of the parameter square where the Coons patch over `mask`'s outline folds
/// (as the initial fold warning measures it), 1 if no patch can be built.
fn coons_fold(mask: &Mask, options: &InitOptions) -> f64 {
    // The fold does not depend on where the mask is: traced in its own window.
    let Some(rect) = window(mask, 4) else {
        return 1.0;
    };
    trace_boundary(&mask.crop(rect), &options.boundary.contour)
        .and_then(|c| fit_boundary(&c, None, &options.boundary))
        .map_or(1.0, |fit| fold_check(&fit.patch).unwrap_or(0.0))
}

/// `mask` (one part, holes filled) cut into parts in paint order (module docs, 2–4); the
/// mask itself if no cut lowers the fold fraction `fold`.
pub(crate) fn decompose(mask: &Mask, fold: f64, options: &InitOptions) -> Vec<Mask> {
    let Some(rect) = window(mask, 4) else {
        return vec![mask.clone()];
    };
    let local = mask.crop(rect);
    let mut parts = Vec::new();
    let mut budget = options.max_parts.clamp(2, MAX_PARTS) - 1;
    split_into(local, fold, options, &mut budget, &mut parts);
    let total: f64 = parts.iter().map(|(m, f)| m.count() as f64 * f).sum::<f64>()
        / parts.iter().map(|(m, _)| m.count() as f64).sum::<f64>();
    if parts.len() < 2 || total >= fold {
        return vec![mask.clone()];
    }
    let (w, h) = (mask.width(), mask.height());
    parts
        .iter()
        .map(|(p, _)| p.uncrop(rect.x0, rect.y0, w, h))
        .collect()
}

fn split_into(
    mask: Mask,
    fold: f64,
    options: &InitOptions,
    budget: &mut usize,
    out: &mut Vec<(Mask, f64)>,
) {
    if fold <= 0.0 || *budget == 0 {
        out.push((mask, fold));
        return;
    }
    match best_cut(&mask, options) {
        None => out.push((mask, fold)),
        Some(cut) => {
            *budget -= 1;
            split_into(cut.first, cut.first_fold, options, budget, out);
            split_into(cut.second, cut.second_fold, options, budget, out);
        }
    }
}

/// A mask cut in two: the part painted first (the larger, reaching under the other) and
/// the part painted over it, with their Coons patches' fold fractions.
struct Cut {
    first: Mask,
    first_fold: f64,
    second: Mask,
    second_fold: f64,
}

/// The best cut of `mask` (module docs, 2–3): the candidate whose parts fold least.
///
/// The candidates are ranked on the two polygons the chord cuts the smoothed outline into,
/// with a coarse outline fit ([`rank_fold`]); the [`FINALISTS`] best are then cut exactly
/// ([`apply_cut`]) and their parts traced and fitted, and the least exact cost wins. Doing
/// that for every candidate took about a third of a whole-photo vectorization
/// (`docs/regions.md`).
fn best_cut(mask: &Mask, options: &InitOptions) -> Option<Cut> {
    let outline = outline(mask, options)?;
    let candidates = candidate_cuts(&outline, mask);
    // Ranked in parallel; among equal costs the first candidate wins, as in order.
    let costs: Vec<f64> = candidates
        .par_iter()
        .map(|&(i, j)| {
            let sides = [arc(&outline, i, j), arc(&outline, j, i)];
            let [(f1, n1), (f2, n2)] =
                sides.map(|p| (rank_fold(&p, options), signed_area(&p).abs()));
            (f1 * n1 + f2 * n2) / (n1 + n2)
        })
        .collect();
    let mut order: Vec<(f64, usize)> = costs.iter().enumerate().map(|(k, &c)| (c, k)).collect();
    order.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
    // The best-ranked candidates are cut exactly, [`FINALISTS`] at a time, in parallel; the
    // least exact cost wins (the first among equals, in rank order).
    for finalists in order.chunks(FINALISTS) {
        let exact: Vec<Option<(f64, Cut)>> = finalists
            .par_iter()
            .map(|&(_, k)| {
                let (i, j) = candidates[k];
                let (first, second) = apply_cut(mask, outline[i], outline[j])?;
                let (f1, f2) = (coons_fold(&first, options), coons_fold(&second, options));
                let (n1, n2) = (first.count() as f64, second.count() as f64);
                let cut = Cut {
                    first_fold: f1,
                    second_fold: f2,
                    first,
                    second,
                };
                Some(((f1 * n1 + f2 * n2) / (n1 + n2), cut))
            })
            .collect();
        let mut best: Option<(f64, Cut)> = None;
        for (cost, cut) in exact.into_iter().flatten() {
            if cost < best.as_ref().map_or(f64::INFINITY, |b| b.0) {
                best = Some((cost, cut));
            }
        }
        if let Some((_, cut)) = best {
            return Some(cut);
        }
    }
    None
}

/// Candidates of the best rank that [`best_cut`] cuts exactly.
const FINALISTS: usize = 3;

/// The closed polygon of `outline` from point `i` forward to point `j` (wrapping), closed
/// by the chord back to `i`: one side of the cut `i — j`.
fn arc(outline: &[DVec2], i: usize, j: usize) -> Vec<DVec2> {
    let m = outline.len();
    let k = (j + m - i) % m;
    (0..=k).map(|s| outline[(i + s) % m]).collect()
}

/// Outline fit used to rank cuts: at most [`RANK_SEGMENTS`] segments a side, within
/// [`RANK_TOLERANCE`] px. The fold of a Coons patch comes from the sides' large bends
/// (into a concavity), which a coarse fit keeps.
const RANK_SEGMENTS: usize = 4;
/// See [`RANK_SEGMENTS`].
const RANK_TOLERANCE: f64 = 2.0;

/// The fold fraction of the Coons patch over the closed polygon `outline` (as
/// [`coons_fold`] measures it, 1 if no patch can be built), with the coarse outline fit of
/// [`RANK_SEGMENTS`].
fn rank_fold(outline: &[DVec2], options: &InitOptions) -> f64 {
    let mut coarse = options.boundary;
    coarse.max_segments = coarse.max_segments.min(RANK_SEGMENTS);
    coarse.tolerance = coarse.tolerance.max(RANK_TOLERANCE);
    fit_boundary(outline, None, &coarse).map_or(1.0, |fit| fold_check(&fit.patch).unwrap_or(0.0))
}

/// The smoothed outline of `mask`, subsampled to at most [`MAX_OUTLINE_POINTS`] points
/// evenly spaced in arc length (positive orientation).
fn outline(mask: &Mask, options: &InitOptions) -> Option<Vec<DVec2>> {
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

/// Candidate cuts `(i, j)` of a closed outline, by point index (module docs, 2–3), best
/// first.
fn candidate_cuts(pts: &[DVec2], mask: &Mask) -> Vec<(usize, usize)> {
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
    let mut cands: Vec<(f64, usize, usize)> = Vec::new();
    for &i in &concave {
        for j in 0..m {
            let k = (j + m - i) % m;
            let arc = k.min(m - k) as f64 * h;
            let chord = pts[i].distance(pts[j]);
            if k == 0 || chord < 1.0 || chord > MAX_CUT_RATIO * arc {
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
fn apply_cut(mask: &Mask, a: DVec2, b: DVec2) -> Option<(Mask, Mask)> {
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
pub(super) fn seam_mask(mask: &Mask, segments: &[(DVec2, DVec2)]) -> Mask {
    Mask::from_fn(mask.width(), mask.height(), |x, y| {
        mask.get(x, y) && {
            let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            segments
                .iter()
                .any(|&(a, b)| distance_to_segment(c, a, b) <= 0.75)
        }
    })
}

/// The parts of `mask` that removing `seam` leaves (module docs, 4), largest first, each
/// of at least [`MIN_PART_AREA`] px; `None` if fewer than two. Every connected piece of
/// the seam and of the crumbs goes to the first part it touches, and every part reaches
/// [`CUT_OVERLAP`] px under the parts after it, so that the parts' union is `mask` and no
/// crack opens between them.
pub(super) fn separate(mask: &Mask, seam: &Mask) -> Option<Vec<Mask>> {
    let comps = mask.minus(seam).components(Connectivity::Four);
    let mut regions: Vec<_> = comps.regions().to_vec();
    regions.sort_by(|p, q| q.area.cmp(&p.area).then(p.label.cmp(&q.label)));
    let big = regions
        .iter()
        .take_while(|r| r.area >= MIN_PART_AREA)
        .count();
    if big < 2 {
        return None;
    }
    let mut parts: Vec<Mask> = regions[..big].iter().map(|r| comps.mask(r.label)).collect();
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
    let w = mask.width();
    let own = parts.clone();
    for k in 0..big {
        let reach = own[k].distance_to_object();
        let later = own[k + 1..]
            .iter()
            .fold(Mask::filled(w, mask.height(), false), |u, p| u.or(p));
        let under = Mask::from_fn(w, mask.height(), |x, y| {
            later.get(x, y) && reach[y * w + x] <= CUT_OVERLAP
        });
        parts[k] = parts[k].or(&under);
    }
    parts
        .iter()
        .all(|m| m.components(Connectivity::Eight).len() == 1)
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

/// The bounding box of `mask`'s pixels grown by `margin` (clamped to the mask), to work on
/// small objects of large images without whole-image work; `None` for an empty mask.
fn window(mask: &Mask, margin: usize) -> Option<PixelRect> {
    Some(
        mask.bounding_box()?
            .grown(margin, mask.width(), mask.height()),
    )
}

mod holes;
#[cfg(test)]
mod tests;
