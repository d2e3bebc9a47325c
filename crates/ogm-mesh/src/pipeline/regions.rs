//! Whole-photo vectorization ([`Objects::Regions`](super::Objects::Regions),
//! `docs/regions.md`): a background mesh over the frame, then one mesh per region of the
//! photo, layered, each kept only where it draws the photo better than what lies under it.
//! A photo of more than [`RegionOptions::work_pixels`] goes through the steps below
//! resampled to that size, and its meshes are mapped back onto its frame.
//!
//! 1. **Regions** ([`region_masks`]): the photo segmented, each large region a meshable
//!    mask (holes filled), in paint order, largest first. A first region whose filled mask
//!    is the whole frame (it encloses all the others) is left to the background, which
//!    then takes that region's grid where it is finer than its own
//!    ([`RegionOptions::background_takes_region`]; without it, such a region is meshed
//!    like any other, over the background).
//! 2. **Background.** The frame's Coons patch at [`RegionOptions::background`], fitted to
//!    the photo: the mesh [`Objects::Frame`](super::Objects::Frame) makes with that grid.
//! 3. **Region meshes.** Each region is initialised and fitted in its own window of the
//!    photo (bounding box and [`WINDOW_MARGIN`] px), so its cost follows its size: a grid
//!    from its size ([`RegionOptions::patch_extent`]), split if its Coons patch would fold
//!    (`init::split`, at most [`RegionOptions::max_parts`] parts), fitted as on the frame
//!    ([`FitOptions::frame_size`](crate::fit::FitOptions::frame_size)), its point colours
//!    free unknowns with [`RegionOptions::free_colors`] (the background's are the fit
//!    options'), to the photo's pixels as they are (the regions it encloses paint over
//!    it; filling them in smoothly was measured worse: a region that misses a pixel then
//!    shows the filled colour). A region that cannot be meshed (too thin, too small) is
//!    left to the meshes under it.
//! 4. **Fits** of all meshes in parallel (rayon; same bytes for any thread count): the
//!    background's while the regions are initialised and fitted, its observer events held
//!    until [`Event::Initialised`] has told the mesh count; the regions', largest first.
//! 5. **Layers.** From the background's render, each region's mesh in paint order is
//!    composited over what lies under it and kept if it lowers the squared error of the
//!    pixels it paints by more than [`RegionOptions::point_cost`] per control point;
//!    otherwise it is dropped. So every pixel is painted (the background covers the frame)
//!    and the artwork is never worse than the background alone — the single frame mesh.
//! 6. **Spots** (`spots`): small meshes laid last over what the layers still draw wrong
//!    (stars, glints, marks under [`RegionOptions::min_region`]), each kept, as a region's
//!    mesh is, only where it pays ([`RegionOptions::spot_cost`] a point).
//! 7. **Background refit** (`background`, [`RegionOptions::refit_background`], off by
//!    default; between steps 5 and 6): the background fitted again, warm, to the photo with
//!    the pixels the region meshes cover filled in from the rest, and kept if the artwork
//!    then draws the photo better.
//!
//! **Targets and budgets** ([`VectorizeOptions::adaptive`], `docs/regions.md`). A photo cut
//! into regions is refined as one artwork, not mesh by mesh: after the detail's artwork,
//! each further one is made anew from the initial meshes with a point budget shared among
//! them by where the last artwork left its error ([`share_weights`]), each mesh the uniform
//! grid of its share, fitted once; the budgets grow until the PSNR on the photo reaches
//! the target, then shrink while it still does ([`refine_artwork`]), within `max_points`
//! (or the fit's limit on one mesh). `max_steps` and `growth` are the per-mesh
//! refinement's and do not apply: at most six artworks (`refine::MAX_RUNS`).

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use glam::DVec2;
use ogm_raster::{Image, Mask, PixelRect};
use rayon::prelude::*;

use ogm_solve::Iteration;

mod background;
mod layers;
mod refine;
mod spots;
mod unfitted;

use self::background::refit_background;
use self::layers::{background_canvas, layer, layer_on, psnr_on, Layers};
pub use self::refine::ArtworkRefinement;
use self::refine::{refine_artwork, share_budget, share_weights, size_artwork};
use self::spots::add_spots;
use self::unfitted::{always_fitted, first_masks, job_can_pay, SURE_TO_PAY};
use super::size::SizeBudget;

use super::{
    fit_to_target, to_frame, Event, ObjectEvent, ObjectReport, StopReason, Vectorization,
    VectorizeOptions,
};
use crate::fit::{Progress, VectorLines};
use crate::init::{
    contrast_gain, grid_for_extent, initial_object_with, initial_parts, region_masks,
};
use crate::{
    Artwork, GradientMesh, Guides, InitOptions, InitWarning, Initial, MeshError, ObjectSource,
    RegionOptions,
};

/// What the whole-photo vectorization did with the photo's regions.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct RegionReport {
    /// Regions the segmentation found, all sizes.
    pub segments: usize,
    /// Regions large enough to mesh.
    pub candidates: usize,
    /// Regions large enough to mesh left out, the smallest, past
    /// [`RegionOptions::max_regions`] (the detail's cap).
    pub over_cap: usize,
    /// Of those, regions that could not be meshed (too thin or too small for a patch).
    pub unmeshable: usize,
    /// Region meshes fitted (a split region has several).
    pub fitted: usize,
    /// Region meshes not fitted: the background already draws their region so well that a
    /// mesh there would not pay for its points ([`RegionOptions::unfitted_fraction`]).
    pub unfitted: usize,
    /// Region meshes kept (they draw the photo better than what lies under them).
    pub kept: usize,
    /// Spots found (split spots and their parts both counted, so more than
    /// [`RegionOptions::max_spots`] may be found, but at most that many laid) and spots kept
    /// (`docs/regions.md`, Spots), one mesh each: the artwork's last meshes, counted apart
    /// from [`RegionReport::kept`].
    pub spots: (usize, usize),
    /// The size the photo was vectorized at, if it was resampled
    /// ([`RegionOptions::work_pixels`]); the meshes are mapped back onto its frame.
    pub work_size: Option<(usize, usize)>,
    /// What a target or budget did (`VectorizeOptions::adaptive`): the artworks made.
    pub refinement: Option<ArtworkRefinement>,
    /// The factor the regions' decisions stretched the photo's contrast by
    /// ([`contrast_gain`](crate::init::contrast_gain)), the meshes' smoothness weight
    /// divided by its square: 1 for a photo spanning at least
    /// [`CONTRAST_RANGE`](crate::init::CONTRAST_RANGE).
    pub contrast_gain: f64,
}

/// One mesh to fit: its initial object, what it is fitted to (`None`: the photo), its region
/// and the region's window (`None` for the background).
#[derive(Clone)]
struct Job {
    init: Initial,
    target: Option<Image>,
    region: Option<usize>,
    placement: Option<PixelRect>,
}

/// Pixels around a region's bounding box in its window.
const WINDOW_MARGIN: usize = 8;

/// The whole-photo pipeline (module docs) on the RGB image `rgb`; a photo of more than
/// [`RegionOptions::work_pixels`] runs on the photo resampled to that size, and its meshes
/// are mapped back onto the frame.
pub(super) fn vectorize_regions<O>(
    rgb: &Image,
    regions: &RegionOptions,
    options: &VectorizeOptions,
    observer: &O,
    start: Instant,
    sized: Option<SizeBudget<'_>>,
) -> Result<Vectorization, MeshError>
where
    O: Fn(Event<'_>) -> ControlFlow<()> + Sync,
{
    regions.validate()?;
    let (w, h) = (rgb.width(), rgb.height());
    let Some((wr, hr)) = work_size(w, h, regions.work_pixels) else {
        return vectorize_at(rgb, None, regions, options, observer, start, sized);
    };
    // Pixel centres map onto footprint centres: x by w/wr, y by h/hr.
    let scale = DVec2::new(w as f64 / wr as f64, h as f64 / hr as f64);
    let work = rgb.resampled(wr, hr);
    let mut v = vectorize_at(
        &work,
        Some((rgb, scale)),
        regions,
        options,
        observer,
        start,
        sized,
    )?;
    for mesh in &mut v.artwork.meshes {
        mesh.map_geometry(scale, DVec2::ZERO);
    }
    // The windows, from the resampled photo's pixels to the frame's (grown to whole pixels).
    for report in &mut v.objects {
        report.window = report.window.map(|r| PixelRect {
            x0: (r.x0 as f64 * scale.x).floor() as usize,
            y0: (r.y0 as f64 * scale.y).floor() as usize,
            x1: ((r.x1 as f64 * scale.x).ceil() as usize).min(w),
            y1: ((r.y1 as f64 * scale.y).ceil() as usize).min(h),
        });
    }
    (v.artwork.width, v.artwork.height) = (w as u32, h as u32);
    if let Some(r) = &mut v.regions {
        r.work_size = Some((wr, hr));
    }
    v.total_time = start.elapsed();
    Ok(v)
}

/// `m` locked, whether or not a thread panicked holding it.
fn locked<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// The size a `w × h` photo is vectorized at: `None` if it has at most `work_pixels`
/// pixels, else the same aspect at about `work_pixels` (each side at least 1).
fn work_size(w: usize, h: usize, work_pixels: usize) -> Option<(usize, usize)> {
    let pixels = w as f64 * h as f64;
    if pixels <= work_pixels as f64 {
        return None;
    }
    let s = (work_pixels as f64 / pixels).sqrt();
    let side = |n: usize| ((n as f64 * s).round() as usize).clamp(1, n);
    let (wr, hr) = (side(w), side(h));
    // A side cut to one pixel leaves the other all of the work pixels.
    Some(match (wr, hr) {
        (1, _) => (1, h.min(work_pixels)),
        (_, 1) => (w.min(work_pixels), 1),
        size => size,
    })
}

/// The whole-photo pipeline (module docs) on `rgb` at its own size; `photo` is the photo
/// `rgb` was resampled from and the scale from `rgb`'s pixels to its, if it was: a target
/// is met on it.
fn vectorize_at<O>(
    rgb: &Image,
    photo: Option<(&Image, DVec2)>,
    regions: &RegionOptions,
    options: &VectorizeOptions,
    observer: &O,
    start: Instant,
    sized: Option<SizeBudget<'_>>,
) -> Result<Vectorization, MeshError>
where
    O: Fn(Event<'_>) -> ControlFlow<()> + Sync,
{
    let (w, h) = (rgb.width(), rgb.height());
    // A dark or faded photo's regions are decided, and its meshes' smoothness weighed, as
    // if its contrast were stretched (`contrast_gain`); the meshes are fitted to the photo
    // as it is.
    let gain = contrast_gain(rgb);
    let stretched;
    let regions = match gain > 1.0 {
        true => {
            stretched = regions.for_contrast(gain);
            &stretched
        }
        false => regions,
    };
    let mut found = region_masks(rgb, regions)?;
    // A first region that encloses all others (its mask, holes filled, is the frame) is
    // the background's business, at that region's grid where it is finer — or, with the
    // background's grid fixed, a region like any other.
    let mut grid = regions.background;
    let fills = found.masks.first().is_some_and(|m| m.count() == w * h);
    if fills && regions.background_takes_region {
        found.masks.remove(0);
        let s = options.init.min_patch_size;
        let side = [w as f64, h as f64, w as f64, h as f64];
        let (c, r) = grid_for_extent(side, regions.patch_extent, s);
        grid = (grid.0.max(c), grid.1.max(r));
    }
    // The background: the frame at the background grid, fitted to the whole photo — the
    // mesh `Objects::Frame` makes with that grid (on a photo whose contrast is stretched,
    // with its smoothness weight divided by the gain's square, below), so that the layers can
    // only improve on it.
    // A grid the photo cannot carry is reduced, with a warning.
    let s = options.init.min_patch_size;
    let fits = |n: usize, side: usize| n.min(((side as f64 / s).floor() as usize).max(1));
    let background = InitOptions {
        cols: fits(grid.0, w),
        rows: fits(grid.1, h),
        patch_extent: None,
        ..options.init.clone()
    };
    let mut first = initial_object_with(rgb, None, &Guides::default(), &background)?;
    if (background.cols, background.rows) != grid {
        first.warnings.push(InitWarning::GridReduced {
            from: grid,
            to: (background.cols, background.rows),
        });
    }
    let background_job = Job {
        init: first,
        target: None,
        region: None,
        placement: None,
    };
    let region_init = InitOptions {
        patch_extent: Some(regions.patch_extent),
        max_parts: regions.max_parts.min(options.init.max_parts),
        boundary: regions.boundary,
        // The background runs under every region.
        part_reach: 0,
        border_tolerance: None,
        cut_most_folded_first: false,
        ..options.init.clone()
    };
    type Fitted = Result<(GradientMesh, ObjectReport), MeshError>;
    type Seen<'s> = &'s (dyn Fn(ObjectEvent<'_>) -> ControlFlow<()> + Sync);
    // Every mesh is fitted once at its grid: an artwork's target or budget is met by the
    // meshes' grids (`refine_artwork`), not by refining each mesh on its own.
    let mut fit_options = VectorizeOptions {
        adaptive: None,
        ..options.clone()
    };
    // On a photo whose contrast is stretched by `gain`, the smoothness weighs against the
    // data term as on the stretched photo: `λ/gain²` (the data term's squared errors are
    // `gain²` times smaller).
    fit_options.fit.lambda /= gain * gain;
    // The background runs under every region, so a region's border edges that cut inside
    // its outline leave no hole: no outline term (`docs/fit.md`, The outline term; with it
    // the seven sample photos moved by −0.21 … +0.01 dB).
    fit_options.fit.outline = 0.0;
    let fit_job = |k: usize, job: Job, seen: Seen<'_>| -> Fitted {
        let target = job.target.as_ref().unwrap_or(rgb);
        // A region's window is fitted as on the frame (`FitOptions::frame_size`): with the
        // window's own diagonal its smoothness weighed more the smaller it was (the frame's
        // gave +0.03 … +0.18 dB on the sample photos, session 12).
        let mut windowed = fit_options.clone();
        if job.placement.is_some() {
            windowed.fit.frame_size = Some((w, h));
            // A region's or spot's colours free (`RegionOptions::free_colors`); the
            // background stays the frame mesh.
            windowed.fit.free_colors |= regions.free_colors;
        }
        let fitted = fit_to_target(
            target,
            target,
            None,
            job.init,
            &VectorLines::none(),
            &windowed,
            Instant::now(),
            seen,
        );
        let source = job.region.map(ObjectSource::Region);
        fitted
            .map(|(object, report)| match job.placement {
                Some(window) => {
                    let report = ObjectReport {
                        window: Some(window),
                        ..report
                    };
                    (to_frame(window, object.mesh), report)
                }
                None => (object.mesh, report),
            })
            .map_err(|e| MeshError::in_object(k, source, e))
    };
    // The fits' events go to the observer: in the first run the background's are held until
    // it has heard how many meshes there are; a refinement's later runs tell it the count
    // first (`Event::Initialised` again), then each ends with `Event::Refined`. A `Break`
    // answered to any event stops the fits and the refinement.
    let relay = Relay::new(observer);
    let stopped = AtomicBool::new(false);
    let noted = |flow: ControlFlow<()>| {
        if flow.is_break() {
            stopped.store(true, Ordering::Relaxed);
        }
        flow
    };
    // A `Break` answered to any event (a later run's `Initialised` too) stops every fit.
    let halt = |flow: ControlFlow<()>| match stopped.load(Ordering::Relaxed)
        || relay.stopped.load(Ordering::Relaxed)
    {
        true => ControlFlow::Break(()),
        false => flow,
    };
    let fit_background = |job: Job| {
        let fitted = fit_job(0, job, &|e| halt(noted(relay.tell(e))));
        relay.fitted();
        fitted
    };
    // Each region is initialised in its own window of the photo (its bounding box and a
    // margin), so that the work is in proportion to the region.
    let init_regions = || {
        let prepared: Vec<Option<(Vec<Initial>, Image, PixelRect)>> = (0..found.masks.len())
            .into_par_iter()
            .map(|k| {
                let win = found.masks[k].bounding_box()?.grown(WINDOW_MARGIN, w, h);
                let local = found.masks[k].crop(win);
                let later: Vec<Mask> = found.masks[k + 1..].iter().map(|m| m.crop(win)).collect();
                let later: Vec<&Mask> = later.iter().collect();
                let image = rgb.crop(win);
                let parts =
                    initial_parts(&image, &local, &later, &Guides::default(), &region_init).ok()?;
                Some((parts, image, win))
            })
            .collect();
        let mut unmeshable = 0;
        let mut jobs = Vec::new();
        for (k, p) in prepared.into_iter().enumerate() {
            let Some((parts, target, window)) = p else {
                unmeshable += 1;
                continue;
            };
            for mut init in parts {
                init.source = Some(ObjectSource::Region(k));
                jobs.push(Job {
                    init,
                    target: Some(target.clone()),
                    region: Some(k),
                    placement: Some(window),
                });
            }
        }
        (jobs, unmeshable, start.elapsed())
    };
    // Fits `jobs`, each with its index in paint order (object `index + 1`); the results in
    // that order.
    let fit_regions = |jobs: Vec<(usize, Job)>| -> Vec<(usize, Fitted)> {
        // Largest first (a fit's cost follows its pixels), one job at a time per thread, so
        // that no large fit is left to run alone at the end.
        let size = |job: &Job| job.init.mask.as_ref().map_or(usize::MAX, Mask::count);
        let mut order = jobs;
        order.sort_by_key(|(j, job)| (std::cmp::Reverse(size(job)), *j));
        let results: Vec<Mutex<Option<(usize, Fitted)>>> =
            order.iter().map(|_| Mutex::new(None)).collect();
        rayon::scope_fifo(|scope| {
            for (slot, (j, job)) in order.into_iter().enumerate() {
                let (fit_job, results, noted, halt) = (&fit_job, &results, &noted, &halt);
                scope.spawn_fifo(move |_| {
                    let k = j + 1;
                    let fitted = fit_job(k, job, &|e| halt(noted(observer(e.of_object(k)))));
                    let _ = noted(observer(Event::Fitted { object: k }));
                    *results[slot].lock().unwrap_or_else(|e| e.into_inner()) = Some((j, fitted));
                });
            }
        });
        let mut done: Vec<(usize, Fitted)> = results
            .into_iter()
            .map(|r| {
                r.into_inner()
                    .unwrap_or_else(|e| e.into_inner())
                    .expect("every job ran")
            })
            .collect();
        done.sort_by_key(|(j, _)| *j);
        done
    };
    let fit_all = |jobs: Vec<Job>| -> Vec<Fitted> {
        let done = fit_regions(jobs.into_iter().enumerate().collect());
        done.into_iter().map(|(_, f)| f).collect()
    };
    let collect = |background: Fitted, regions: Vec<Fitted>| {
        std::iter::once(background)
            .chain(regions)
            .collect::<Result<Vec<_>, _>>()
    };
    // What a region mesh's point must buy, on this photo's pixels.
    let point_cost = regions.cost_on(regions.point_cost, w * h);
    // Spots over what an artwork's layers still draw wrong (`spots`), within a point
    // `budget`; with `measure`, the artwork's PSNR, measured once its spots are laid.
    let spotted = |mut l: Layers,
                   budget: Option<usize>,
                   measure: Option<Option<(&Image, DVec2)>>|
     -> Result<Layers, MeshError> {
        let halted = stopped.load(Ordering::Relaxed) || relay.stopped.load(Ordering::Relaxed);
        // The background fitted again to what shows of it under the region meshes
        // (`background`): warm, on the finest level, half the iterations; no events, as for
        // spots. Before the spots, which fade into what they are laid on.
        if !halted && regions.refit_background && fit_options.fit.iterations > 0 {
            let refit = |init: Initial, target: Image| {
                let mut o = fit_options.clone();
                o.fit.levels = Some(1);
                o.fit.iterations = o.fit.iterations.div_ceil(2);
                let seen = |_: ObjectEvent<'_>| halt(ControlFlow::Continue(()));
                let f = fit_to_target(
                    &target,
                    &target,
                    None,
                    init,
                    &VectorLines::none(),
                    &o,
                    Instant::now(),
                    &seen,
                );
                f.ok().map(|(object, report)| (object.mesh, report))
            };
            refit_background(&mut l, rgb, &background_job.init, &refit)?;
        }
        if !halted {
            // Spot fits tell the observer nothing (their errors are dropped with them).
            let fit_spot = |job: Job| fit_job(0, job, &|_| halt(ControlFlow::Continue(()))).ok();
            add_spots(&mut l, rgb, regions, &region_init, budget, &fit_spot);
        }
        if let Some(photo) = measure {
            l.psnr = psnr_on(&l.meshes, rgb, photo)?;
        }
        Ok(l)
    };
    // The meshes of a budget's shares, fitted (`share_budget`), and their spots.
    let within = |n: usize, jobs: &[Job], weights: &[f64]| {
        let (background, jobs) = share_budget(
            n,
            weights,
            &background_job,
            jobs,
            rgb,
            options.init.min_patch_size,
            options.fit.max_points,
        )?;
        // Each run is told as the first: the mesh count, then every fit's events.
        let _ = noted(observer(Event::Initialised {
            objects: 1 + jobs.len(),
        }));
        let (b, f) = rayon::join(|| fit_background(background), || fit_all(jobs));
        let l = layer(collect(b, f)?, Some(n), rgb, true, point_cost)?;
        spotted(l, Some(n), Some(photo))
    };
    let initial_points = |jobs: &[Job]| -> Vec<usize> {
        let points = |job: &Job| job.init.object.mesh.points().len();
        std::iter::once(points(&background_job))
            .chain(jobs.iter().map(points))
            .collect()
    };
    let adaptive = options.adaptive;
    let refines = adaptive.is_some() || sized.is_some();
    // A region mesh that cannot pay for its points over the background is not fitted
    // (`unfitted`): the regions the rule cannot apply to are fitted while the background
    // is; the others once it is, if they can pay. A refinement shares its budgets among
    // all the jobs, and fits every one.
    let rule = !refines && regions.unfitted_fraction > 0.0;
    // The background's side (its fit and render) and the regions' side (initialised, the
    // waiting regions set apart) meet here: the second to arrive decides which waiting
    // regions can pay (`decide`); the background's side fits them, the regions' side fits
    // them with its own.
    type Canvas = Result<Option<Vec<f32>>, MeshError>;
    let background: Mutex<Option<Fitted>> = Mutex::new(None);
    let canvas: Mutex<Option<Canvas>> = Mutex::new(None);
    let waiting: Mutex<Option<Vec<(usize, Job)>>> = Mutex::new(None);
    // The late fits in paint order, and the regions left unfitted.
    let late: Mutex<Vec<(usize, Fitted)>> = Mutex::new(Vec::new());
    let unfitted = AtomicUsize::new(0);
    let arrived = AtomicUsize::new(0);
    // The waiting regions that can pay; the others are counted and told as done.
    let decide = || -> Vec<(usize, Job)> {
        let jobs = locked(&waiting).take().unwrap_or_default();
        let pay: Vec<bool> = match locked(&canvas).as_ref() {
            Some(Ok(Some(canvas))) => {
                let fraction = regions.unfitted_fraction;
                jobs.par_iter()
                    .map(|(_, job)| job_can_pay(job, canvas, rgb, point_cost, fraction))
                    .collect()
            }
            // Without the background's fit or render the artwork fails anyway.
            _ if locked(&background).as_ref().is_none_or(|b| b.is_err()) => {
                return Vec::new();
            }
            Some(Err(_)) => return Vec::new(),
            // No rule: every region is fitted (none waits then).
            _ => vec![true; jobs.len()],
        };
        let mut fit = Vec::new();
        for ((j, job), pays) in jobs.into_iter().zip(pay) {
            if pays {
                fit.push((j, job));
            } else {
                // Told as done: a fit would have been dropped.
                let _ = noted(observer(Event::Fitted { object: j + 1 }));
                unfitted.fetch_add(1, Ordering::Relaxed);
            }
        }
        fit
    };
    // Whether this side arrived second (and must `decide`).
    let arrive = || arrived.fetch_add(1, Ordering::AcqRel) == 1;
    let (jobs, unmeshable, init_time, early) = rayon::scope(|scope| {
        scope.spawn(|_| {
            let b = fit_background(background_job.clone());
            if b.is_err() {
                // The artwork fails: the regions' fits need not run on.
                stopped.store(true, Ordering::Relaxed);
            }
            let c = match &b {
                Ok((mesh, _)) if rule => background_canvas(mesh, w, h).map(Some),
                _ => Ok(None),
            };
            *locked(&background) = Some(b);
            *locked(&canvas) = Some(c);
            if arrive() {
                let fitted = fit_regions(decide());
                *locked(&late) = fitted;
            }
        });
        let (jobs, unmeshable, init_time) = init_regions();
        let _ = noted(relay.initialised(1 + jobs.len()));
        let first = if rule {
            first_masks(&found.masks, w, h)
        } else {
            Vec::new()
        };
        let mut now: Vec<bool> = jobs
            .par_iter()
            .map(|job| !rule || always_fitted(job, &jobs, &first, w))
            .collect();
        // A region that the initial background draws `SURE_TO_PAY` times worse than the
        // rule asks is fitted at once too, rather than wait: a bet that the fitted
        // background will not draw it that much better. Lost, it is fitted where the rule
        // would have left it, and the layers judge it as they did before the rule. (The
        // initial background is rendered only if some region may wait.)
        if now.iter().any(|&n| !n) {
            if let Ok(start) = background_canvas(&background_job.init.object.mesh, w, h) {
                let sure = SURE_TO_PAY * regions.unfitted_fraction;
                let pays: Vec<bool> = jobs
                    .par_iter()
                    .zip(&now)
                    .map(|(job, &n)| n || job_can_pay(job, &start, rgb, point_cost, sure))
                    .collect();
                now = pays;
            }
        }
        // A refinement makes the meshes anew from their initial ones.
        let kept = if refines { jobs.clone() } else { Vec::new() };
        let (now, wait): (Vec<_>, Vec<_>) = jobs
            .into_iter()
            .enumerate()
            .zip(now)
            .partition(|(_, now)| *now);
        let strip = |v: Vec<((usize, Job), bool)>| -> Vec<(usize, Job)> {
            v.into_iter().map(|(job, _)| job).collect()
        };
        // Arrived before the early fits: if the background is still being fitted, its side
        // fits the waiting regions when it ends, beside these; if it is done, the waiting
        // regions that can pay join these.
        *locked(&waiting) = Some(strip(wait));
        let mut now = strip(now);
        if arrive() {
            now.extend(decide());
        }
        let early = fit_regions(now);
        (kept, unmeshable, init_time, early)
    });
    let b = locked(&background).take().expect("the background job ran");
    let bg_canvas = locked(&canvas).take().expect("the background job ran")?;
    let late = std::mem::take(&mut *locked(&late));
    let unfitted = unfitted.into_inner();
    let region_meshes = early.len() + late.len();
    let mut f: Vec<(usize, Fitted)> = early.into_iter().chain(late).collect();
    f.sort_by_key(|(j, _)| *j);
    let f: Vec<Fitted> = f.into_iter().map(|(_, fitted)| fitted).collect();
    // The artwork on the photo's frame, as written (a size budget measures it so).
    let on_frame = |l: &Layers| -> Artwork {
        let mut meshes = l.meshes.clone();
        let (fw, fh) = match photo {
            Some((p, scale)) => {
                for m in &mut meshes {
                    m.map_geometry(scale, DVec2::ZERO);
                }
                (p.width(), p.height())
            }
            None => (w, h),
        };
        Artwork {
            width: fw as u32,
            height: fh as u32,
            meshes,
        }
    };
    // Measured only for a refinement.
    let photo = (adaptive.is_some() || sized.is_some()).then_some(photo);
    let first = layer_on(
        collect(b, f)?,
        None,
        rgb,
        photo.is_some(),
        point_cost,
        bg_canvas,
    )?;
    let first = spotted(first, None, photo)?;
    let halted = stopped.load(Ordering::Relaxed) || relay.stopped.load(Ordering::Relaxed);
    // Every later artwork of a target, budget or size budget is told; a `Break` stops them.
    let on_run = |run: usize, l: &Layers| {
        let e = Event::Refined {
            object: 0,
            step: run,
            points: l.points,
            psnr: l.psnr,
        };
        let _ = noted(observer(e));
        !stopped.load(Ordering::Relaxed)
    };
    let (layers, refinement) = match (adaptive, sized) {
        // Stopped during the detail's artwork: no refinement (a size budget measures it).
        (Some(_), _) | (_, Some(_)) if halted => {
            let sizes = sized.map(|b| vec![(b.size)(&on_frame(&first))]);
            if let (Some(b), Some(&[s])) = (sized, sizes.as_deref()) {
                if s > b.limit {
                    return Err(MeshError::OverSize {
                        smallest: s,
                        limit: b.limit,
                    });
                }
            }
            let refinement = ArtworkRefinement {
                runs: vec![(first.points, first.psnr)],
                chosen: 0,
                stop: StopReason::Stopped,
                sizes: sizes.unwrap_or_default(),
            };
            (first, Some(refinement))
        }
        // A size budget: the detail's artwork made once, then the budgets' shares.
        (_, Some(b)) => {
            let weights = share_weights(&first, &initial_points(&jobs), 1.0);
            let cap = adaptive.and_then(|a| a.max_points);
            let size_of = |l: &Layers| (b.size)(&on_frame(l));
            let made = |n| within(n, &jobs, &weights);
            let min_gain =
                adaptive.map_or(super::AdaptiveOptions::DEFAULT.min_gain, |a| a.min_gain);
            let (kept, r) = size_artwork(first, b.limit, cap, min_gain, size_of, made, on_run)?;
            let Some(kept) = kept else {
                let smallest = r.sizes.iter().copied().min().unwrap_or(0);
                return Err(MeshError::OverSize {
                    smallest,
                    limit: b.limit,
                });
            };
            (kept, Some(r))
        }
        (Some(a), None) => {
            let initial = initial_points(&jobs);
            let more =
                |n, last: &Layers, rate| within(n, &jobs, &share_weights(last, &initial, rate));
            let ceiling = options.fit.max_points;
            let (layers, r) = refine_artwork(first, &a, ceiling, more, on_run)?;
            (layers, Some(r))
        }
        (None, None) => (first, None),
    };
    let regions = RegionReport {
        segments: found.segments,
        candidates: found.masks.len(),
        over_cap: found.over_cap,
        unmeshable,
        fitted: region_meshes,
        unfitted,
        kept: layers.meshes.len() - 1 - layers.spots.kept,
        spots: (layers.spots.found, layers.spots.kept),
        work_size: None,
        refinement,
        contrast_gain: gain,
    };
    let vectorization = Vectorization {
        artwork: Artwork {
            width: w as u32,
            height: h as u32,
            meshes: layers.meshes,
        },
        objects: layers.reports,
        coverage: None,
        init_time,
        total_time: start.elapsed(),
        regions: Some(regions),
    };
    Ok(vectorization)
}

/// The background's events while the regions are initialised: held until the observer has
/// been told how many meshes there are ([`Event::Initialised`]), then passed on as they
/// come. A `Break` the observer answers to a held event, when they are passed on, stops
/// the background's fit at its next event.
struct Relay<'o, O> {
    observer: &'o O,
    /// `Some(held)` until [`Relay::initialised`], `None` after.
    held: Mutex<Option<Vec<Held>>>,
    /// The observer answered `Break` to a held event.
    stopped: AtomicBool,
}

/// An event of the background (object 0) held by [`Relay`].
enum Held {
    Iteration(usize, Iteration),
    Refined {
        step: usize,
        points: usize,
        psnr: f64,
    },
    Fitted,
}

impl<'o, O> Relay<'o, O>
where
    O: Fn(Event<'_>) -> ControlFlow<()> + Sync,
{
    fn new(observer: &'o O) -> Self {
        Self {
            observer,
            held: Mutex::new(Some(Vec::new())),
            stopped: AtomicBool::new(false),
        }
    }

    fn pass(&self, held: &Held) -> ControlFlow<()> {
        let event = match held {
            Held::Iteration(level, it) => Event::Iteration {
                object: 0,
                progress: Progress {
                    level: *level,
                    iteration: it,
                },
            },
            &Held::Refined { step, points, psnr } => Event::Refined {
                object: 0,
                step,
                points,
                psnr,
            },
            Held::Fitted => Event::Fitted { object: 0 },
        };
        (self.observer)(event)
    }

    fn hold_or_pass(&self, held: Held) -> ControlFlow<()> {
        let mut guard = self.held.lock().unwrap_or_else(|e| e.into_inner());
        let flow = match guard.as_mut() {
            Some(list) => {
                list.push(held);
                ControlFlow::Continue(())
            }
            None => self.pass(&held),
        };
        if flow.is_break() || self.stopped.load(Ordering::Relaxed) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    fn tell(&self, e: ObjectEvent<'_>) -> ControlFlow<()> {
        self.hold_or_pass(match e {
            ObjectEvent::Iteration(p) => Held::Iteration(p.level, *p.iteration),
            ObjectEvent::Refined { step, points, psnr } => Held::Refined { step, points, psnr },
        })
    }

    fn fitted(&self) {
        let _ = self.hold_or_pass(Held::Fitted);
    }

    /// Tells the observer the mesh count, then what was held, in order; the observer's
    /// answer to the count.
    fn initialised(&self, objects: usize) -> ControlFlow<()> {
        let mut guard = self.held.lock().unwrap_or_else(|e| e.into_inner());
        let flow = (self.observer)(Event::Initialised { objects });
        for h in guard.take().unwrap_or_default() {
            if self.pass(&h).is_break() {
                self.stopped.store(true, Ordering::Relaxed);
            }
        }
        flow
    }
}
