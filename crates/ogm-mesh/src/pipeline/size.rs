//! Vectorization within a size budget ([`vectorize_within_size`]): the artwork's size in a
//! file format (the caller's measure, e.g. the `.ogm` bytes that `ogm-io` writes, which
//! this crate does not know) kept at most a limit, by point budgets.
//!
//! A file's size follows the control points (each point stores the same numbers), but how
//! many bytes a point takes depends on the image: 7–17 bytes a `.ogm` point on the sample
//! photos (`docs/format.md`). So the budget is found by runs: the first run is the one asked
//! for (its grid, detail, target and point budget); each later one is the same with a
//! budget of `n` points aimed at 97 % of the limit `L`: between the largest budget so far
//! under the aim and the smallest over it, along the power law `size ∝ budget^b` through
//! the two, or, before two runs bracket it, the last budget scaled to `n·0.97·L/s` (`s` its
//! size; the first run's budget is its points). The budget is the artwork's
//! [`AdaptiveOptions::max_points`] for one mesh or a photo cut into regions; for several
//! objects, whose point budget would hold for each mesh, it is the patch extent of every
//! object's grid (`Knob::Extent`; the specks dropped kept the first run's, and a refinement
//! asked for gets each mesh's share of `n`). Scaling the budget rather than the points made
//! corrects for an artwork that keeps fewer points than its budget (a region's mesh that
//! does not pay is left out). Within the point budget asked for and the fit's limit on a
//! mesh, and at most 4× the last budget. A run over the limit is followed by a smaller one
//! (while none is within it, aimed 5 % lower for each run over it after the first); a run
//! under it by a larger one
//! only while the limit is not yet 90 % used and, with a target PSNR, the target is not
//! met; it stops too when a budget repeats, when a larger one is not possible, when a run
//! makes what the one before made, when a larger run within the limit draws no better than
//! the best by [`AdaptiveOptions::min_gain`], when a run fails after one within the limit
//! (that one is kept), and after [`MAX_SIZE_RUNS`] runs.
//! Of the runs within the limit the result is, with a target, the one of fewest points
//! that reaches it, else the one of highest PSNR. Each run is a whole [`vectorize`] call
//! (its initialisation included) — but for a photo cut into regions without a target,
//! whose runs are made in one call: the detail's artwork once (the first run), then each
//! budget's shares by where it left its error, fitted (`regions::refine::size_artwork`).

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

use ogm_raster::{Image, Mask};

use super::{vectorize, AdaptiveOptions, Event, Objects, Vectorization, VectorizeOptions};
use crate::metrics::compare_render;
use crate::{Artwork, Guides, MeshError};

/// Most runs [`vectorize_within_size`] makes (the first included).
pub const MAX_SIZE_RUNS: usize = 4;

/// How much of the limit a run under it may leave unused before a larger one is tried.
pub(super) const FILLED: f64 = 0.9;

/// The margin below the limit that a run's point budget aims at (bytes a point vary a
/// little with the points).
pub(super) const AIM: f64 = 0.97;

/// A size budget handed to a photo's regions (`regions::refine::size_artwork`), which keep
/// to it without making the detail's artwork again for every budget.
#[derive(Clone, Copy)]
pub(super) struct SizeBudget<'a> {
    /// The caller's measure.
    pub(super) size: &'a dyn Fn(&Artwork) -> usize,
    /// The limit.
    pub(super) limit: usize,
}

/// One run of [`vectorize_within_size`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeRun {
    /// Its control points.
    pub points: usize,
    /// Its size in the caller's measure.
    pub size: usize,
    /// Its PSNR on the objects' pixels ([`Vectorization::coverage`]), dB.
    pub psnr: f64,
}

/// What [`vectorize_within_size`] did.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SizeRefinement {
    /// Every run, in order.
    pub runs: Vec<SizeRun>,
    /// The run whose artwork is the result.
    pub chosen: usize,
    /// The limit.
    pub limit: usize,
    /// When every run with the objects split by their shapes was over the limit, and the
    /// objects were fitted as one mesh each ([`crate::InitOptions::split`] off): the index
    /// in [`Self::runs`] of the first such run.
    pub unsplit: Option<usize>,
}

/// [`vectorize`] with the artwork's `size` (in the caller's measure, e.g. its `.ogm` bytes)
/// at most `limit`, by point budgets (module docs): the artwork of the chosen run, and
/// every run's points, size and PSNR. `observer` hears every run's events; a `Break` stops
/// after the run it was answered in.
///
/// An object split by its shape (`docs/init.md`, Objects of any shape) needs at least a
/// patch a part, which can keep every run over a small limit: then the runs are made again
/// with each object as one mesh (its folds left, as `--no-split` does), and the result says
/// so ([`SizeRefinement::unsplit`]).
///
/// # Errors
/// As [`vectorize`]; [`MeshError::OverSize`] if no run is within the limit (the smallest
/// artwork made is over it).
pub fn vectorize_within_size<O, S>(
    image: &Image,
    objects: Objects<'_>,
    guides: &Guides,
    options: &VectorizeOptions,
    limit: usize,
    size: S,
    observer: O,
) -> Result<(Vectorization, SizeRefinement), MeshError>
where
    O: Fn(Event<'_>) -> ControlFlow<()> + Sync,
    S: Fn(&Artwork) -> usize,
{
    options.validate()?;
    let adaptive = options.adaptive.unwrap_or(AdaptiveOptions::DEFAULT);
    let (cap, target) = (adaptive.max_points, adaptive.target_psnr);
    let stopped = AtomicBool::new(false);
    let heard = |e: Event<'_>| {
        let flow = observer(e);
        if flow.is_break() {
            stopped.store(true, Ordering::Relaxed);
        }
        flow
    };
    // A run's points, size and PSNR on the objects' pixels.
    let measure = |made: &Vectorization| -> Result<SizeRun, MeshError> {
        let mask = made.coverage.as_ref().map(Mask::data);
        let psnr = compare_render(&made.artwork.meshes, image, mask, |_| {})?.psnr;
        let points = made.artwork.point_count();
        let size = size(&made.artwork);
        Ok(SizeRun { points, size, psnr })
    };
    // A photo cut into regions keeps to the budget in one call: the detail's artwork once,
    // then the budgets' shares (`regions::refine::size_artwork`, these rules), not a whole
    // vectorization per budget. With a target, the runs below.
    if let (Objects::Regions(_), None) = (objects, target) {
        let budget = SizeBudget { size: &size, limit };
        let made = super::vectorize_with(image, objects, guides, options, &observer, Some(budget))?;
        let refinement = made.regions.as_ref().and_then(|r| r.refinement.as_ref());
        let (runs, chosen) = match refinement {
            Some(r) => (
                (r.runs.iter().zip(&r.sizes))
                    .map(|(&(points, psnr), &size)| SizeRun { points, size, psnr })
                    .collect(),
                r.chosen,
            ),
            // Not seen: an artwork made without the refinement is measured as it is.
            None => {
                let run = measure(&made)?;
                if run.size > limit {
                    return Err(MeshError::OverSize {
                        smallest: run.size,
                        limit,
                    });
                }
                (vec![run], 0)
            }
        };
        return Ok((
            made,
            SizeRefinement {
                runs,
                chosen,
                limit,
                unsplit: None,
            },
        ));
    }
    let run = |opts: &VectorizeOptions| -> Result<(Vectorization, SizeRun), MeshError> {
        let made = vectorize(image, objects, guides, opts, heard)?;
        let r = measure(&made)?;
        Ok((made, r))
    };
    let mut runs = Vec::new();
    let mut best: Option<(Vectorization, usize)> = None;
    let mut opts = options.clone();
    // The grids follow the budget, not the outlines.
    opts.init.border_tolerance = None;
    let (mut knob, mut asked) = (None, None);
    // The patch extent the last run was made at, for an extent's budget.
    let mut asked_extent: Option<f64> = None;
    let mut kept_specks: Option<usize> = None;
    // Whether a run split an object into parts.
    let mut split_any = false;
    // Every run's point budget and size.
    let mut budgets: Vec<(usize, usize)> = Vec::new();
    loop {
        // A later run that fails (a budget too large for the fit, say) ends the runs: what
        // is within the limit is kept.
        let (made, r) = match run(&opts) {
            Ok(made) => made,
            Err(_) if best.is_some() => break,
            Err(e) => return Err(e),
        };
        // The smallest object the first run kept: the specks dropped stay its own (an
        // extent's grid would keep parts of 16 px), and a mask whose every part is too
        // small for the default grid keeps them all, as the first run did (195 squares of
        // 31 px were all dropped at the extent's runs, and the budget failed).
        split_any |= made.objects.iter().any(|o| o.part.is_some());
        if runs.is_empty() {
            let smallest = (made.objects.iter())
                .filter_map(|o| match &o.part {
                    Some(p) => Some(p.object_mask.count()),
                    None => o.mask.as_ref().map(Mask::count),
                })
                .min();
            kept_specks =
                smallest.map(|s| s.clamp(options.init.min_area, options.init.speck_area()));
        }
        // The budget's knob, from the first run: points for one mesh or a photo's artwork
        // (a point budget holds for them), else the patch extent of every object's grid.
        let knob = knob.get_or_insert_with(|| {
            match made.regions.is_some() || made.artwork.meshes.len() < 2 {
                true => Knob::Points,
                false => {
                    let pixels = made
                        .coverage
                        .as_ref()
                        .map_or(image.width() * image.height(), Mask::count);
                    let patches = made.artwork.patch_count().max(1);
                    let largest = (made.artwork.meshes.iter())
                        .map(|m| m.points().len())
                        .max()
                        .unwrap_or(0);
                    Knob::Extent {
                        extent: mean_extent(&made.artwork)
                            .unwrap_or_else(|| (pixels as f64 / patches as f64).sqrt()),
                        points: r.points,
                        largest: largest as f64 / r.points.max(1) as f64,
                    }
                }
            }
        });
        // An extent's calibration is the last run's: the extent it was made at and the
        // points it made (a split object's parts take their extent from their shared
        // points at the first run, not its mean patch extent; and they keep at least a
        // patch each, so far from a run its points do not follow `extent·√(points/n)`).
        if let (Knob::Extent { extent, points, .. }, Some(e)) = (&mut *knob, asked_extent) {
            (*extent, *points) = (e, r.points);
        }
        let knob = *knob;
        runs.push(r);
        let k = runs.len() - 1;
        let reached = target.is_some_and(|t| r.psnr >= t);
        if r.size <= limit {
            let better = match (&best, target) {
                (None, _) => true,
                (Some((_, b)), Some(t)) => {
                    let b = &runs[*b];
                    match (reached, b.psnr >= t) {
                        (true, true) => r.points < b.points,
                        (true, false) => true,
                        (false, true) => false,
                        (false, false) => r.psnr > b.psnr,
                    }
                }
                (Some((_, b)), None) => r.psnr > runs[*b].psnr,
            };
            // A larger artwork within the limit that draws no better than the best by
            // `min_gain` ends the growth (a smooth image gains nothing from more points).
            let gained = best.as_ref().is_none_or(|(_, b)| {
                r.points <= runs[*b].points || r.psnr >= runs[*b].psnr + adaptive.min_gain
            });
            if better {
                best = Some((made, k));
            }
            if !gained {
                break;
            }
        }
        if runs.len() >= MAX_SIZE_RUNS || stopped.load(Ordering::Relaxed) {
            break;
        }
        let fits = r.size <= limit;
        // Within the limit and filling it, or at the target: no larger run is wanted.
        if fits && (reached || r.size as f64 >= FILLED * limit as f64) {
            break;
        }
        // The next budget scales this run's (the points it was asked for, or made if none
        // was asked) by how far its size is from the limit: an artwork may keep fewer
        // points than its budget (a region's mesh that does not pay is left out). An
        // extent's budget is the points made, which its size follows, so the first run
        // is in the same units as the others.
        let this = match knob {
            Knob::Points => asked.unwrap_or(r.points),
            Knob::Extent { .. } => r.points,
        };
        budgets.push((this, r.size));
        // A run that made what the one before made (an object that takes no more points)
        // says the next would too; for an extent's budget, whose grids change in steps,
        // only within the limit (a split cherries mask at 1,500 bytes made 122 points at
        // the first run's extent and at 15 % more, and stopped with no run within it).
        if let [.., a, b] = &runs[..] {
            let within = matches!(knob, Knob::Points) || fits;
            if within && (a.points, a.size) == (b.points, b.size) {
                break;
            }
        }
        let known = &budgets[..];
        // At most 4× the points a run (a smooth image's points cost almost nothing: a budget
        // from its bytes a point alone ran to the fit's limit).
        let aim = next_budget(known, aim_at(known, limit)).min(4 * this);
        let n = match knob {
            Knob::Points => cap.map_or(aim, |c| aim.min(c)),
            // No mesh past the fit's limit (its share of the points as in the first run).
            Knob::Extent { largest, .. } => {
                aim.min((options.fit.max_points as f64 / largest.max(1e-9)) as usize)
            }
        }
        .max(4);
        // A budget tried already (or, within the limit, no larger one) makes no new artwork.
        if budgets.iter().any(|b| b.0 == n) || (fits && n <= this) {
            break;
        }
        asked = Some(n);
        match knob {
            Knob::Points => {
                opts.adaptive = Some(AdaptiveOptions {
                    max_points: Some(n),
                    ..adaptive
                });
            }
            // Points go as the inverse square of the patch extent. The specks dropped stay
            // the first run's (an extent's grid would keep parts of 16 px), and a refinement
            // asked for gets each mesh's share of the budget as its own.
            Knob::Extent {
                extent,
                points,
                largest,
            } => {
                let e = (extent * (points as f64 / n as f64).sqrt()).max(opts.init.min_patch_size);
                opts.init.min_area = kept_specks.unwrap_or_else(|| options.init.speck_area());
                opts.init.patch_extent = Some(e);
                asked_extent = Some(e);
                if let Some(a) = options.adaptive {
                    let each = ((n as f64 * largest) as usize).max(4);
                    opts.adaptive = Some(AdaptiveOptions {
                        max_points: Some(cap.map_or(each, |c| each.min(c))),
                        ..a
                    });
                }
            }
        }
    }
    let Some((made, chosen)) = best else {
        let smallest = runs.iter().map(|r| r.size).min().unwrap_or(0);
        // Split objects' parts can hold every run over a small limit: each object as one
        // mesh may be within it (a run made with the split off splits nothing).
        if !split_any || stopped.load(Ordering::Relaxed) {
            return Err(MeshError::OverSize { smallest, limit });
        }
        let mut whole = options.clone();
        whole.init.split = false;
        return match vectorize_within_size(image, objects, guides, &whole, limit, size, observer) {
            Ok((made, r)) => {
                let first = runs.len();
                runs.extend(r.runs);
                Ok((
                    made,
                    SizeRefinement {
                        runs,
                        chosen: first + r.chosen,
                        limit,
                        unsplit: Some(first),
                    },
                ))
            }
            Err(MeshError::OverSize { smallest: s, .. }) => Err(MeshError::OverSize {
                smallest: smallest.min(s),
                limit,
            }),
            Err(e) => Err(e),
        };
    };
    Ok((
        made,
        SizeRefinement {
            runs,
            chosen,
            limit,
            unsplit: None,
        },
    ))
}

/// The patch extent that the artwork's grids were made at, as `grid_for_extent` takes it:
/// its meshes' border lengths (chords between border points) over `2·(cols + rows)`,
/// summed over the meshes (a split object's parts take their extent from the points they
/// share, which the mean area a patch, `√(pixels/patches)`, understates on a star's arms).
fn mean_extent(art: &Artwork) -> Option<f64> {
    let (mut length, mut sides) = (0.0, 0usize);
    for m in &art.meshes {
        let (c, r) = (m.cols(), m.rows());
        let border = (0..c)
            .map(|i| ((i, 0), (i + 1, 0)))
            .chain((0..r).map(|j| ((c, j), (c, j + 1))))
            .chain((0..c).map(|i| ((i, r), (i + 1, r))))
            .chain((0..r).map(|j| ((0, j), (0, j + 1))));
        length += border
            .map(|(a, b)| m.point(a.0, a.1).pos.distance(m.point(b.0, b.1).pos))
            .sum::<f64>();
        sides += 2 * (c + r);
    }
    (sides > 0 && length > 0.0).then(|| length / sides as f64)
}

/// The size the next budget aims at: 97 % of the limit ([`AIM`]); while no run is within
/// it, 5 % lower for every run over it after the first (a size that does not fall in
/// proportion to the budget — a larger canvas's coordinates, meshes left out — is then
/// still reached within [`MAX_SIZE_RUNS`]).
pub(super) fn aim_at(runs: &[(usize, usize)], limit: usize) -> f64 {
    let over = runs.iter().filter(|r| r.1 > limit).count();
    let decay = match over == runs.len() {
        true => over.saturating_sub(1) as i32,
        false => 0,
    };
    AIM * limit as f64 * 0.95f64.powi(decay)
}

/// What a size budget's runs change.
#[derive(Clone, Copy, Debug)]
enum Knob {
    /// [`AdaptiveOptions::max_points`]: of one mesh, or of a photo's whole artwork.
    Points,
    /// [`InitOptions::patch_extent`](crate::InitOptions::patch_extent) of every object's
    /// grid (a point budget holds for each mesh, which does not keep several objects'
    /// meshes to a total): `extent·√(points/n)` for a budget of `n` points, the first run's
    /// mean patch extent (`√(pixels/patches)` on its objects) and points; `largest` is the
    /// share of them its largest mesh had (with a refinement asked for, each mesh's point
    /// budget is that share of `n`).
    Extent {
        extent: f64,
        points: usize,
        largest: f64,
    },
}

/// The point budget whose size the runs so far (point budget, size) put at `aim`: between
/// the largest budget under `aim` and the smallest over it, if they bracket it, along the
/// power law `s ∝ n^b` through the two (regula falsi in `ln n`, `ln s`); else in proportion
/// to the last run's (`b = 1`). (Unbracketed, the last two runs' power law was tried: on
/// the masked cherries at 1,500 bytes it jumped from 1,703 to 1,152 bytes where the
/// proportion gives 1,411.)
pub(super) fn next_budget(runs: &[(usize, usize)], aim: f64) -> usize {
    let &(n, s) = runs.last().expect("a run");
    let under = runs
        .iter()
        .filter(|r| r.1 as f64 <= aim)
        .max_by_key(|r| r.0);
    let over = runs.iter().filter(|r| r.1 as f64 > aim).min_by_key(|r| r.0);
    match (under, over) {
        (Some(&(n0, s0)), Some(&(n1, s1))) if n0 < n1 && s0 < s1 && s0 > 0 => {
            let (mut f0, mut f1) = ((aim / s0 as f64).ln(), (s1 as f64 / aim).ln());
            if let [.., a, b] = runs {
                match (a.1 as f64 > aim, b.1 as f64 > aim) {
                    (true, true) => f0 /= 2.0,
                    (false, false) => f1 /= 2.0,
                    _ => {}
                }
            }
            let t = f0 / (f0 + f1);
            let (l0, l1) = ((n0 as f64).ln(), (n1 as f64).ln());
            ((l0 + t * (l1 - l0)).exp().floor() as usize).clamp(n0, n1)
        }
        _ => (n as f64 * aim / s.max(1) as f64).floor() as usize,
    }
}

#[cfg(test)]
mod tests {
    use super::next_budget;

    #[test]
    fn a_budget_is_scaled_then_bracketed() {
        // One run, or runs on one side: in proportion to the last.
        assert_eq!(next_budget(&[(100, 2000)], 1000.0), 50);
        assert_eq!(next_budget(&[(100, 2000), (50, 1500)], 1000.0), 33);
        // Bracketed: along the power law through the two (here s ∝ √n: 225 exactly, but
        // for rounding).
        let n = next_budget(&[(100, 2000), (400, 4000)], 3000.0);
        assert!((224..=225).contains(&n), "{n}");
        // Two runs in a row over the aim: the run under it counts half (Illinois), so the
        // next budget moves off the step the last two sat on: along the plain power law
        // through (100, 1000) and (200, 2200) the aim of 2000 is at 183, and with the
        // under-run's distance halved at 172.
        let plain = next_budget(&[(100, 1000), (200, 2200)], 2000.0);
        let halved = next_budget(&[(100, 1000), (300, 3000), (200, 2200)], 2000.0);
        assert_eq!((plain, halved), (183, 172));
        // A bracket that is not monotone is not one.
        assert_eq!(next_budget(&[(400, 1000), (100, 4000)], 2000.0), 50);
    }
}
