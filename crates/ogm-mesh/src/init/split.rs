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
//!    for the most part (a background around a cup), are filled as before. All holes stay
//!    filled if no cuts open them or the cuts leave more than `max_parts` pieces (a mask of
//!    noise); an object too thin once its holes are open (an outline) is refused.
//! 2. **Where to cut.** The smoothed outline's *concave points*: local maxima of the
//!    distance to the convex hull, deeper than `max(2 px, 0.03·√area)`. A cut is a straight
//!    chord from a concave point to another outline point, lying inside the object, with
//!    the *short-cut ratio* `r = |chord| / (shorter outline arc between its ends)` at most
//!    [`MAX_CUT_RATIO`] and both sides at least [`MIN_PART_AREA`] px (Singh, Seyranian &
//!    Hoffman's short-cut rule: people part shapes along short cuts between concavities).
//!    An object that no such cut parts may take its first cut within
//!    [`MAX_FALLBACK_CUT_RATIO`] (a notch at a corner of a backdrop mask).
//! 3. **Which cut.** The [`CANDIDATES`] best ratios (with cuts whose ends lie within a few
//!    px of a better one's dropped) are ranked by the area-weighted fold fraction of the
//!    Coons patches over the two polygons the chord cuts the outline into (sides fitted
//!    coarsely: at most 4 segments, 2 px); then, `FINALISTS` at a time in rank order
//!    (after the first group, only those whose ranked fold is below the shape's), they are
//!    tried exactly — the mask is cut, both parts traced and their Coons patches built —
//!    until a group holds a cut whose parts fold less than the shape, and the cut with the
//!    least area-weighted fold fraction is taken.
//!    Parts that still fold are split again the same way (at most [`MAX_PARTS`] in all;
//!    each cut goes to the part whose fold weighs most by area, or depth first for the
//!    regions of a photo, [`InitOptions::cut_most_folded_first`]);
//!    the split is kept if its parts fold less, area-weighted, than the uncut object.
//!    Finally neighbouring parts are merged back where their union folds no more than
//!    the more folded of them, or under [`MIN_SPLIT_FOLD`] while about as convex as they
//!    are (`merge_parts`): the cuts, chosen one at a time, can leave pieces that need
//!    not have been separated.
//! 4. **Seams.** A cut removes the pixels within 0.75 px of the chord (extended 2.5 px past
//!    both ends); the larger side takes them back and reaches [`CUT_OVERLAP`] px under the
//!    smaller side, which is painted after it. So the parts' union is the object, and the
//!    later part covers the seam: no crack between the meshes.
//! 5. **Grids.** Parts take grids from their own sides' lengths with one patch extent for
//!    all, chosen so that the parts have about as many control points together as the
//!    grid asked for the whole object (`InitOptions::cols`, `rows`), or the extent asked
//!    for (`InitOptions::patch_extent`). So thin parts get thin grids.
//! 6. **Large objects.** An object of more than [`SPLIT_PIXELS`] pixels is split on its
//!    mask halved, once and then until it has at most [`HALVED_PIXELS`] (the shape's cuts
//!    do not need a 12 MP photo's pixels; traced and fitted at full size they took most of
//!    the run), and the parts are carried back to its pixels (`refine_parts`); the grids
//!    come from the halved parts' sides, scaled. Its whole mesh is made only if it is kept
//!    whole.
//!
//! Objects whose corners the guides give are never split; `InitOptions::split = false`
//! turns the rule off.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use glam::DVec2;
use ogm_raster::{Connectivity, Image, Mask, PixelRect};
use rayon::prelude::*;

use self::coarse::{coarse_steps, refine_parts};
pub use self::coarse::{HALVED_PIXELS, SPLIT_PIXELS};
use self::cuts::{apply_cut, candidate_cuts, outline};
pub(super) use self::cuts::{seam_mask, separate};
use self::holes::{cut_holes, large_holes, with_holes, Hole};
use self::merge::merge_parts;
pub use self::merge::MERGE_SOLIDITY_LOSS;
use super::boundary::{fit_boundary, signed_area, trace_boundary};
use super::guides::Guides;
use super::options::{InitOptions, InitWarning, Initial, Part};
use super::single::{
    fold_check, from_prepared, grid_for_extent, initial_object_with, inscribed_radius,
    prepare_mask, side_lengths,
};
use crate::MeshError;

/// Fold fraction from which an object is split: below it the fold is a sliver along the
/// outline that costs little coverage (IoU ≥ 0.985 on the sample masks), while cutting a
/// round object into parts costs the fit more than it gains (`docs/init.md`).
pub const MIN_SPLIT_FOLD: f64 = 0.02;
/// Most parts one object is cut into.
pub const MAX_PARTS: usize = 16;
/// Cuts considered at each split, best short-cut ratio first: ranked, and the best
/// `FINALISTS` of them tried exactly (module docs, 3).
pub const CANDIDATES: usize = 8;
/// Largest short-cut ratio `|chord| / shorter arc` of a cut.
pub const MAX_CUT_RATIO: f64 = 0.5;
/// Largest short-cut ratio of the first cut of an object that no cut within
/// [`MAX_CUT_RATIO`] parts (module docs, 2): a notch at a corner of a backdrop mask, where
/// every chord from the notch is long beside the arc it cuts off.
pub const MAX_FALLBACK_CUT_RATIO: f64 = 0.8;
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
    initial_parts_or_whole(image, mask, later, guides, options).map(|(parts, _)| parts)
}

/// [`initial_parts`], and with the parts of a split the whole object's mesh when it was
/// made on the way (an object under the size of module docs, 6), for the fit to choose
/// between them (`pipeline`'s `whole_draws_better`: the whole mesh also paints over the
/// holes the split opened, which counts against it there).
pub(crate) fn initial_parts_or_whole(
    image: &Image,
    mask: &Mask,
    later: &[&Mask],
    guides: &Guides,
    options: &InitOptions,
) -> Result<(Vec<Initial>, Option<Initial>), MeshError> {
    let same_size = (mask.width(), mask.height()) == (image.width(), image.height());
    if !options.split || guides.corners.is_some() || guides.boundary.is_some() || !same_size {
        return initial_object_with(image, Some(mask), guides, options).map(|w| (vec![w], None));
    }
    // The whole object as `initial_object_with` makes it, keeping the prepared mask and
    // image (holes filled, inpainted) for the parts.
    options.validate()?;
    // A hole that objects painted later cover (a background around a cup) is filled as
    // before: the later object paints over it.
    let holes: Vec<Hole> = large_holes(mask)
        .into_iter()
        .filter(|h| 2 * h.covered_by(later) < h.count())
        .collect();
    let solid = mask.fill_holes();
    // An object too thin to mesh once its holes are open (a mask drawn as an outline) is
    // refused as a thin object is: its parts would be lines a pixel wide.
    if !holes.is_empty() {
        let depth = inscribed_radius(&with_holes(&solid, &holes, false));
        if depth < options.min_thickness {
            return Err(MeshError::Object(format!(
                "the object is too thin around its hole: its inscribed radius is {depth:.1} px, \
                 less than {} px (an outline? the mask must cover the object, not draw its edge)",
                options.min_thickness
            )));
        }
    }
    // A large object is split on its mask halved `steps` times (module docs, 6), and the
    // parts are carried back to its pixels; its whole mesh is made only if it is kept.
    let steps = coarse_steps(&solid, &holes);
    // The image is inpainted in the holes that are filled (`prepare_mask`). Those cut open
    // are not painted, so for a large object, whose whole mesh is made only if the split
    // fails, they are inpainted only then (a 660,000 px hole took 20 s).
    let lazy = steps > 0 && !holes.is_empty() && options.fill_holes;
    let mut warnings = Vec::new();
    let (filled, rgb) = if lazy {
        prepare_mask(
            image,
            &with_holes(mask, &holes, true),
            options,
            &mut warnings,
        )?
    } else {
        prepare_mask(image, mask, options, &mut warnings)?
    };
    let small = |m: &Mask| (0..steps).fold(m.clone(), |m, _| m.downsample());
    let whole_warnings = warnings.clone();
    let make_whole = || {
        if lazy {
            let mut w = Vec::new();
            let (filled, rgb) = prepare_mask(image, mask, options, &mut w)?;
            from_prepared(&rgb, filled, guides, options, w)
        } else {
            from_prepared(
                &rgb,
                filled.clone(),
                guides,
                options,
                whole_warnings.clone(),
            )
        }
    };
    let folds = Folds::default();
    let (whole, fold_before) = if steps == 0 {
        let whole = make_whole()?;
        let fold = folded(&whole.warnings);
        (Some(whole), fold)
    } else {
        (None, folds.of(&small(&filled), options))
    };
    let keep_whole =
        |whole: Option<Initial>| -> Result<(Vec<Initial>, Option<Initial>), MeshError> {
            match whole {
                Some(w) => Ok((vec![w], None)),
                None => make_whole().map(|w| (vec![w], None)),
            }
        };
    if fold_before < MIN_SPLIT_FOLD && holes.is_empty() {
        return keep_whole(whole);
    }
    // The parts, and those whose sides give the grids, with their scale.
    let (pieces, sided, opened) = if steps == 0 {
        let (pieces, opened) = pieces_of(&filled, &holes, fold_before, options, &folds);
        (Some(pieces), None, opened)
    } else {
        let holes_small: Vec<Hole> = holes
            .iter()
            .map(|h| (0..steps).fold(h.clone(), |h, _| h.downsample()))
            .collect();
        let (coarse, opened) =
            pieces_of(&small(&filled), &holes_small, fold_before, options, &folds);
        // The parts are carried onto the object's pixels without its large holes, also
        // when those are left filled: they are not fitted, and a hole on a seam between
        // parts is left unpainted there.
        let open = with_holes(&filled, &holes, false);
        (refine_parts(&open, &coarse, steps), Some(coarse), opened)
    };
    if !holes.is_empty() {
        // The warning names the holes that stay filled: the small ones, or all of them if
        // the large ones were not cut open.
        let left = if opened {
            solid.minus(&with_holes(mask, &holes, true))
        } else {
            solid.minus(mask)
        };
        warnings.retain(|w| !matches!(w, InitWarning::HolesFilled { .. }));
        if !left.is_empty() {
            warnings.push(InitWarning::HolesFilled {
                holes: left.components(Connectivity::Four).len(),
                pixels: left.count(),
            });
        }
    }
    let Some(pieces) = pieces.filter(|p| p.len() >= 2) else {
        return keep_whole(whole);
    };
    let points = (options.cols + 1) * (options.rows + 1);
    let extent = match (options.patch_extent, &sided) {
        (Some(e), _) => e,
        (None, None) => matching_extent(&pieces, points, options),
        (None, Some(coarse)) => {
            // From the halved parts' sides: lengths and the smallest patch in their
            // pixels, the extent found scaled back.
            let scale = f64::from(1u32 << steps);
            let coarse_options = InitOptions {
                min_patch_size: options.min_patch_size / scale,
                ..options.clone()
            };
            matching_extent(coarse, points, &coarse_options) * scale
        }
    };
    let object_mask = Arc::new(pieces[1..].iter().fold(pieces[0].clone(), |u, p| u.or(p)));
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
    // Each part reaches `part_reach` px under the parts painted after it, past the cut's
    // own overlap (module docs, 4): where cuts meet, or a cut meets the outline, the parts'
    // outlines round their corners, and a split star, ring or letter showed holes there.
    // Each part as it was before its reach, in its own window (a large object's parts are
    // frame-sized masks; kept whole they doubled the split's peak memory), for a part that
    // its reach folds (below).
    let (fw, fh) = (object_mask.width(), object_mask.height());
    let bare: Option<Vec<Option<(PixelRect, Mask)>>> = (options.part_reach > 0).then(|| {
        pieces
            .iter()
            .map(|p| window(p, 0).map(|r| (r, p.crop(r))))
            .collect()
    });
    let pieces = reach_under_later(pieces, options.part_reach);
    let n = pieces.len();
    let mut out = Vec::with_capacity(n);
    for (k, (piece, g)) in pieces.into_iter().zip(per).enumerate() {
        let w = if k == 0 {
            std::mem::take(&mut warnings)
        } else {
            Vec::new()
        };
        let mut init = match from_prepared(&rgb, piece, &g, &part_options, w.clone()) {
            Ok(i) => i,
            Err(_) => return keep_whole(whole),
        };
        let mut fold_after = folded(&init.warnings);
        // The reach can move a part's patch corners (its band ends in a step where the
        // seam meets the outline, a new sharp corner): a part cut fold-free then folds,
        // and its mesh paints over the hole or background beside it. Such a part is
        // meshed without its reach if that folds less (`docs/init.md`, Coverage on every
        // mask).
        if fold_after >= MIN_SPLIT_FOLD {
            let own = bare
                .as_ref()
                .and_then(|b| b[k].as_ref())
                .map(|(r, m)| m.uncrop(r.x0, r.y0, fw, fh));
            if let Some(Ok(plain)) = own.map(|p| from_prepared(&rgb, p, &g, &part_options, w)) {
                let fold = folded(&plain.warnings);
                if fold < fold_after {
                    init = plain;
                    fold_after = fold;
                }
            }
        }
        // A part's fold under the split threshold is a sliver along its outline, as an
        // unsplit object's would be; it is reported in `Part::fold_after`, not warned
        // about (the warning's remedy, guide corners, turns the split off).
        // Over it, the warning is a part's (whose remedy is not corners).
        init.warnings
            .retain(|w| !matches!(w, InitWarning::Folded { .. }));
        if fold_after >= MIN_SPLIT_FOLD {
            init.warnings.push(InitWarning::PartFolded {
                fraction: fold_after,
            });
        }
        init.part = Some(Part {
            index: k,
            parts: n,
            fold_before,
            fold_after,
            object_mask: Arc::clone(&object_mask),
        });
        out.push(init);
    }
    Ok((out, whole))
}

/// The parts of `filled` (one object, its holes filled) with `holes` cut open (module
/// docs, 1–3), in paint order, and whether the holes were cut open. They are not (the
/// parts are then those of `filled` whole, split only if it folds over `fold` ≥
/// [`MIN_SPLIT_FOLD`]) if no cuts open them, or if the cuts leave more than
/// `options.max_parts` pieces: a mask of noise, one object with hundreds of holes, was cut
/// into 399 parts that took 269 s to fit (`docs/reliability.md`). Each piece is then
/// split as an object is, so a thin ring may end in more parts than that.
fn pieces_of(
    filled: &Mask,
    holes: &[Hole],
    fold: f64,
    options: &InitOptions,
    folds: &Folds,
) -> (Vec<Mask>, bool) {
    let most = options.max_parts;
    let opened = (!holes.is_empty())
        .then(|| cut_holes(&with_holes(filled, holes, false), holes))
        .flatten()
        .filter(|cut| cut.len() <= most)
        .map(|cut| {
            let pieces = cut
                .into_iter()
                .flat_map(|p| {
                    let p = p.fill_holes();
                    let f = folds.of(&p, options);
                    decompose(&p, f, options, folds)
                })
                .collect();
            merge_parts(pieces, options, folds)
        });
    match opened {
        Some(pieces) => (pieces, true),
        None if fold < MIN_SPLIT_FOLD => (vec![filled.clone()], false),
        None => (
            merge_parts(decompose(filled, fold, options, folds), options, folds),
            false,
        ),
    }
}

/// The fold fraction of an initial mesh's `Folded` warning, 0 without one.
fn folded(warnings: &[InitWarning]) -> f64 {
    warnings
        .iter()
        .find_map(|w| match w {
            InitWarning::Folded { fraction } => Some(*fraction),
            _ => None,
        })
        .unwrap_or(0.0)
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

/// The fold fractions ([`coons_fold`]) one object's split has measured, by the mask's
/// pixels in its window (so a mask met again anywhere in the object gives the same key).
/// The merge measures the parts the cuts measured, and unions of two parts are often the
/// mask they were cut from (22 % of the fold checks on three sample photos were repeats):
/// each is traced and fitted once. A value is what [`coons_fold`] computes, so the split
/// does not depend on what was cached, nor on which thread measured it first.
#[derive(Default)]
pub(super) struct Folds(Mutex<HashMap<MaskKey, f64>>);

/// A mask in its window: width, height and its pixels, 64 to a word.
type MaskKey = (usize, usize, Vec<u64>);

impl Folds {
    /// [`coons_fold`] of `mask`, measured once.
    fn of(&self, mask: &Mask, options: &InitOptions) -> f64 {
        let Some(rect) = window(mask, 4) else {
            return 1.0;
        };
        let local = mask.crop(rect);
        let mut bits = vec![0u64; local.data().len().div_ceil(64)];
        for (i, _) in local.data().iter().enumerate().filter(|(_, &m)| m) {
            bits[i / 64] |= 1 << (i % 64);
        }
        let key = (local.width(), local.height(), bits);
        let seen = |k| {
            self.0
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .get(k)
                .copied()
        };
        if let Some(f) = seen(&key) {
            return f;
        }
        // Measured outside the lock; a mask measured twice at once gives the same value.
        let f = coons_fold(mask, options);
        self.0
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, f);
        f
    }
}

/// `mask` (one part, holes filled) cut into parts in paint order (module docs, 2–4); the
/// mask itself if no cut lowers the fold fraction `fold`.
fn decompose(mask: &Mask, fold: f64, options: &InitOptions, folds: &Folds) -> Vec<Mask> {
    let Some(rect) = window(mask, 4) else {
        return vec![mask.clone()];
    };
    let local = mask.crop(rect);
    let budget = options.max_parts.clamp(2, MAX_PARTS) - 1;
    let parts = split_into(local, fold, options, folds, budget);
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

/// `mask`, whose Coons patch folds over the fraction `fold`, cut by at most `budget` cuts
/// ([`best_cut`]) into parts in paint order, with their fold fractions; a part that no cut
/// improves is kept as it is. With [`InitOptions::cut_most_folded_first`] each cut goes to
/// the part that folds most by area, `f · |part|` (the earliest in paint order among
/// equals), and its two parts take its place; otherwise depth first, a cut's first part
/// and all its parts before its second. With cuts enough for every part that folds, both
/// give the same parts; when the cuts run out, depth first can spend them all on the first
/// part's limbs and leave its second part folding (`docs/init.md`, Coverage: a mask of
/// many limbs kept a part folding over 20 %, and its mesh painted 1,612 px outside it).
fn split_into(
    mask: Mask,
    fold: f64,
    options: &InitOptions,
    folds: &Folds,
    mut budget: usize,
) -> Vec<(Mask, f64)> {
    // Each part with its fold and whether no cut improves it.
    let mut parts = vec![(mask, fold, false)];
    while budget > 0 {
        let open = |p: &(Mask, f64, bool)| !p.2 && p.1 > 0.0;
        let weight = |(m, f, _): &(Mask, f64, bool)| *f * m.count() as f64;
        let next = if options.cut_most_folded_first {
            parts
                .iter()
                .enumerate()
                .filter(|(_, p)| open(p))
                .max_by(|a, b| weight(a.1).total_cmp(&weight(b.1)).then(b.0.cmp(&a.0)))
                .map(|(k, _)| k)
        } else {
            parts.iter().position(open)
        };
        let Some(k) = next else {
            break;
        };
        // The whole object may take a looser cut than its parts (`MAX_FALLBACK_CUT_RATIO`).
        let loose = parts.len() == 1;
        match best_cut(&parts[k].0, parts[k].1, loose, options, folds) {
            None => parts[k].2 = true,
            Some(cut) => {
                budget -= 1;
                let pair = [
                    (cut.first, cut.first_fold, false),
                    (cut.second, cut.second_fold, false),
                ];
                parts.splice(k..=k, pair);
            }
        }
    }
    parts.into_iter().map(|(m, f, _)| (m, f)).collect()
}

/// A mask cut in two: the part painted first (the larger, reaching under the other) and
/// the part painted over it, with their Coons patches' fold fractions.
struct Cut {
    first: Mask,
    first_fold: f64,
    second: Mask,
    second_fold: f64,
}

/// The best cut of `mask`, whose Coons patch folds over the fraction `fold` (module docs,
/// 2–3): the candidate whose parts fold least.
///
/// The candidates are ranked on the two polygons the chord cuts the smoothed outline into,
/// with a coarse outline fit ([`rank_fold`]); then, in rank order, `FINALISTS` at a time,
/// they are cut exactly ([`apply_cut`]) and their parts traced and fitted: the best-ranked
/// group, then groups of those whose ranked cost is below `fold`. The first group whose
/// best cut folds less than `fold` gives the cut (the least exact cost in it, the first
/// among equals); if none does, the least exact cost of all. Doing that for every
/// candidate took about a third of a whole-photo vectorization (`docs/regions.md`).
fn best_cut(
    mask: &Mask,
    fold: f64,
    loose: bool,
    options: &InitOptions,
    folds: &Folds,
) -> Option<Cut> {
    let outline = outline(mask, options)?;
    let candidates = candidate_cuts(&outline, mask, loose);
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
    // After the first group, only candidates whose ranked cost promises a lower fold.
    let (first, rest) = order.split_at(order.len().min(FINALISTS));
    let promising: Vec<(f64, usize)> = rest.iter().copied().filter(|c| c.0 < fold).collect();
    let mut best: Option<(f64, Cut)> = None;
    for finalists in std::iter::once(first).chain(promising.chunks(FINALISTS)) {
        let exact: Vec<Option<(f64, Cut)>> = finalists
            .par_iter()
            .map(|&(_, k)| {
                let (i, j) = candidates[k];
                let (first, second) = apply_cut(mask, outline[i], outline[j])?;
                let (f1, f2) = (folds.of(&first, options), folds.of(&second, options));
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
        for (cost, cut) in exact.into_iter().flatten() {
            if cost < best.as_ref().map_or(f64::INFINITY, |b| b.0) {
                best = Some((cost, cut));
            }
        }
        if best.as_ref().is_some_and(|b| b.0 < fold) {
            break;
        }
    }
    best.map(|b| b.1)
}

/// How far (px) a part reaches under the parts painted after it (`initial_parts`,
/// [`InitOptions::part_reach`]): the masked coffee photo's star (10 points), ring and thick
/// letter G, masks made with PIL: 10, 17 and 94 transparent pixels more than 3 px inside
/// the mask before, 0, 0 and 82 at 3 px (the G's are at its sharp outer corners, which
/// the outline rounds: no seam).
pub const PART_REACH: usize = 3;

/// `pieces` (masks of one size, in paint order), each grown `reach` px into the pixels
/// of the pieces after it ([`super::several::reach_under`]).
fn reach_under_later(pieces: Vec<Mask>, reach: usize) -> Vec<Mask> {
    if reach == 0 || pieces.len() < 2 {
        return pieces;
    }
    let w = pieces[0].width();
    let mut owner = vec![0u32; pieces[0].data().len()];
    for (k, p) in pieces.iter().enumerate() {
        for (o, _) in owner.iter_mut().zip(p.data()).filter(|(_, &on)| on) {
            *o = k as u32 + 1;
        }
    }
    pieces
        .into_iter()
        .enumerate()
        .map(|(k, p)| {
            let later = |x: usize, y: usize| owner[y * w + x] > k as u32 + 1;
            super::several::reach_under(p, later, reach)
        })
        .collect()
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

/// The bounding box of `mask`'s pixels grown by `margin` (clamped to the mask), to work on
/// small objects of large images without whole-image work; `None` for an empty mask.
fn window(mask: &Mask, margin: usize) -> Option<PixelRect> {
    Some(
        mask.bounding_box()?
            .grown(margin, mask.width(), mask.height()),
    )
}

mod coarse;
mod cuts;
mod holes;
mod merge;
#[cfg(test)]
mod tests;
