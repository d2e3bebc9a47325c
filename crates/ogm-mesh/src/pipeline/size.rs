//! Vectorization within a size budget ([`vectorize_within_size`]): the artwork's size in a
//! file format (the caller's measure, e.g. the `.ogm` bytes that `ogm-io` writes, which
//! this crate does not know) kept at most a limit, by point budgets.
//!
//! A file's size follows the control points (each point stores the same numbers), but how
//! many bytes a point takes depends on the image: 7–17 bytes a `.ogm` point on the sample
//! photos (`docs/format.md`). So the budget is found by runs: the first run is the one asked
//! for (its grid, detail, target and point budget); each later one is the same with a
//! point budget (of the whole artwork for a photo cut into regions or one object, else of
//! each object's mesh, as [`AdaptiveOptions::max_points`] holds) aimed at 97 % of the limit
//! `L`: between the largest budget so far under the aim and the smallest over it, along the
//! power law `size ∝ budget^b` through the two, or, before two runs bracket it, the last
//! budget `n` scaled to `n·0.97·L/s` (`s` its size; the first run's budget is its points,
//! of the artwork or of its largest mesh). Scaling the budget rather than the points made
//! corrects for an artwork that keeps fewer points than its budget (a region's mesh that
//! does not pay is left out), and the bracket for objects' meshes that a per-mesh budget
//! does not shrink in proportion. Within the point budget asked for. A run over the
//! limit is followed by a smaller one; a run under it by a larger one only while the
//! limit is not yet 90 % used (and, with a target PSNR, only while the target is not met);
//! at most [`MAX_SIZE_RUNS`] runs. Of the runs within the limit the result is, with a target,
//! the one of fewest points that reaches it, else the one of highest PSNR. Each run is a
//! whole [`vectorize`] call (its initialisation included), so a budget costs 1–4 times the
//! time of one.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

use ogm_raster::{Image, Mask};

use super::{vectorize, AdaptiveOptions, Event, Objects, Vectorization, VectorizeOptions};
use crate::metrics::compare_render;
use crate::{Artwork, Guides, MeshError};

/// Most runs [`vectorize_within_size`] makes (the first included).
pub const MAX_SIZE_RUNS: usize = 4;

/// How much of the limit a run under it may leave unused before a larger one is tried.
const FILLED: f64 = 0.9;

/// The margin below the limit that a run's point budget aims at (bytes a point vary a
/// little with the points).
const AIM: f64 = 0.97;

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
}

/// [`vectorize`] with the artwork's `size` (in the caller's measure, e.g. its `.ogm` bytes)
/// at most `limit`, by point budgets (module docs): the artwork of the chosen run, and
/// every run's points, size and PSNR. `observer` hears every run's events; a `Break` stops
/// after the run it was answered in.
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
    let run = |opts: &VectorizeOptions| -> Result<(Vectorization, SizeRun), MeshError> {
        let made = vectorize(image, objects, guides, opts, heard)?;
        let mask = made.coverage.as_ref().map(Mask::data);
        let psnr = compare_render(&made.artwork.meshes, image, mask, |_| {})?.psnr;
        let points = made.artwork.point_count();
        let size = size(&made.artwork);
        Ok((made, SizeRun { points, size, psnr }))
    };
    let mut runs = Vec::new();
    let mut best: Option<(Vectorization, usize)> = None;
    let mut opts = options.clone();
    let mut tried = Vec::new();
    let (mut knob, mut asked) = (None, None);
    // Every run's point budget and size.
    let mut budgets: Vec<(usize, usize)> = Vec::new();
    loop {
        let (made, r) = run(&opts)?;
        // The budget's knob, from the first run: points for one mesh or a photo's artwork
        // (a point budget holds for them), else the patch extent of every object's grid.
        let knob = *knob.get_or_insert_with(|| {
            match made.regions.is_some() || made.artwork.meshes.len() < 2 {
                true => Knob::Points,
                false => {
                    let pixels = made
                        .coverage
                        .as_ref()
                        .map_or(image.width() * image.height(), Mask::count);
                    let patches = made.artwork.patch_count().max(1);
                    Knob::Extent {
                        extent: (pixels as f64 / patches as f64).sqrt(),
                        points: r.points,
                    }
                }
            }
        });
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
            if better {
                best = Some((made, k));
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
        // points than its budget (a region's mesh that does not pay is left out).
        let this = asked.unwrap_or(r.points);
        budgets.push((this, r.size));
        let aim = next_budget(&budgets, AIM * limit as f64);
        let n = match knob {
            Knob::Points => cap.map_or(aim, |c| aim.min(c)),
            Knob::Extent { .. } => aim,
        }
        .max(4);
        // A budget tried already (or, within the limit, no larger one) makes no new artwork.
        if tried.contains(&n) || (fits && n <= this) {
            break;
        }
        tried.push(n);
        asked = Some(n);
        match knob {
            Knob::Points => {
                opts.adaptive = Some(AdaptiveOptions {
                    max_points: Some(n),
                    ..adaptive
                });
            }
            // Points go as the inverse square of the patch extent.
            Knob::Extent { extent, points } => {
                let e = extent * (points as f64 / n as f64).sqrt();
                opts.init.patch_extent = Some(e.max(opts.init.min_patch_size));
            }
        }
    }
    let Some((made, chosen)) = best else {
        let smallest = runs.iter().map(|r| r.size).min().unwrap_or(0);
        return Err(MeshError::OverSize { smallest, limit });
    };
    Ok((
        made,
        SizeRefinement {
            runs,
            chosen,
            limit,
        },
    ))
}

/// What a size budget's runs change.
#[derive(Clone, Copy, Debug)]
enum Knob {
    /// [`AdaptiveOptions::max_points`]: of one mesh, or of a photo's whole artwork.
    Points,
    /// [`InitOptions::patch_extent`](crate::InitOptions::patch_extent) of every object's
    /// grid (a point budget holds for each mesh, which does not keep several objects'
    /// meshes to a total): `extent·√(points/n)` for a budget of `n` points, the first run's
    /// mean patch extent (`√(pixels/patches)` on its objects) and points.
    Extent { extent: f64, points: usize },
}

/// The point budget whose size the runs so far (point budget, size) put at `aim`: between
/// the largest budget under `aim` and the smallest over it, if they bracket it, along the
/// power law `s ∝ n^b` through the two (regula falsi in `ln n`, `ln s`); else in proportion
/// to the last run's (`b = 1`; several objects' meshes under a per-mesh budget do not
/// shrink in proportion, which the bracket then corrects).
fn next_budget(runs: &[(usize, usize)], aim: f64) -> usize {
    let &(n, s) = runs.last().expect("a run");
    let under = runs
        .iter()
        .filter(|r| r.1 as f64 <= aim)
        .max_by_key(|r| r.0);
    let over = runs.iter().filter(|r| r.1 as f64 > aim).min_by_key(|r| r.0);
    match (under, over) {
        (Some(&(n0, s0)), Some(&(n1, s1))) if n0 < n1 && s0 < s1 && s0 > 0 => {
            let t = (aim / s0 as f64).ln() / (s1 as f64 / s0 as f64).ln();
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
        // Bracketed: along the power law through the two (here s ∝ √n).
        assert_eq!(next_budget(&[(100, 2000), (400, 4000)], 3000.0), 225);
        // A bracket that is not monotone is not one.
        assert_eq!(next_budget(&[(400, 1000), (100, 4000)], 2000.0), 50);
    }
}
