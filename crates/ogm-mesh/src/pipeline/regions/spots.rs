//! Step 6 of the whole-photo pipeline (`super`, `docs/regions.md`, *Spots*): small meshes
//! laid last over what the layered artwork still draws wrong — stars, glints, small marks
//! under [`RegionOptions::min_region`] that the segmentation gave to a neighbour.
//!
//! A pixel is a *seed* when its error under the layers, `‖c − I‖` (RGB, channels in 0–1),
//! exceeds [`RegionOptions::spot_error`]. The seeds grown by one pixel (8-neighbours, so a
//! blob's soft rim joins it) fall into 8-connected components; a component with at least
//! [`MIN_SEEDS`] seeds and at most the smallest region's pixels is a candidate, scored by
//! its squared error `Σ ‖c − I‖²`. The [`RegionOptions::max_spots`] worst are kept (ties to
//! the lower label, so the same on every run); each one's mask is its component grown by
//! [`RIM`] px, holes filled, so its mesh's outline runs over pixels the layers already draw
//! well and its edge does not show. Each spot is then initialised and fitted like a region
//! (its own window) and kept, as a region is ([`layers::layer`](super::layers)), only if it
//! lowers the squared error of the pixels it paints by more than `point_cost` a point.

use glam::DVec2;
use ogm_raster::{Connectivity, Image, Mask, PixelRect};
use rayon::prelude::*;

use super::layers::Layers;
use super::Job;
use crate::init::initial_parts;
use crate::pipeline::ObjectReport;
use crate::render::{render, RenderOptions};
use crate::{GradientMesh, Guides, InitOptions, MeshError, ObjectSource, RegionOptions};

/// Finds the spots of `layers` (made on `rgb`), initialises each in its window with
/// `init` (at least two patches a side where the spot carries them), fits them with
/// `fit` (object numbers from `first`), and lays them over the layers (module docs) while
/// the artwork's points stay within `budget`. The spots found and the spot meshes kept,
/// also in [`Layers::spots`].
pub(super) fn add_spots(
    layers: &mut Layers,
    rgb: &Image,
    options: &RegionOptions,
    init: &InitOptions,
    budget: Option<usize>,
    first: usize,
    fit: &(dyn Fn(usize, Job) -> Result<(GradientMesh, ObjectReport), MeshError> + Sync),
) -> Result<(usize, usize), MeshError> {
    let pixels = rgb.width() * rgb.height();
    let cost = options.cost_on(options.spot_cost.max(options.point_cost), pixels);
    let found = find_spots(&layers.canvas, rgb, options, cost);
    let jobs: Vec<Job> = found
        .par_iter()
        .enumerate()
        .map(|(k, spot)| {
            let image = rgb.crop(spot.window);
            // A 1×1 patch cannot draw a peak inside a rim of another colour.
            let b = spot.mask.bounding_box().unwrap_or(spot.window);
            let side = b.width().min(b.height()) as f64;
            let extent = options.patch_extent.min(side / 2.0);
            let spot_init = InitOptions {
                patch_extent: Some(extent.max(init.min_patch_size)),
                ..init.clone()
            };
            // A spot that cannot be meshed is left out.
            let parts = initial_parts(&image, &spot.mask, &[], &Guides::default(), &spot_init);
            let jobs = parts.unwrap_or_default().into_iter().map(|mut init| {
                init.source = Some(ObjectSource::Spot(k));
                Job {
                    init,
                    target: Some(image.clone()),
                    region: None,
                    placement: Some(spot.window),
                }
            });
            jobs.collect::<Vec<_>>()
        })
        .flatten()
        .collect();
    // A spot whose fit fails is left out too, as one that does not pay is.
    let fitted: Vec<(GradientMesh, ObjectReport)> = jobs
        .into_par_iter()
        .enumerate()
        .filter_map(|(j, job)| fit(first + j, job).ok())
        .collect();
    let placed: Vec<(&GradientMesh, PixelRect)> = fitted
        .iter()
        .map(|(m, r)| (m, r.window.expect("a spot has its window")))
        .collect();
    let room = budget.map(|n| n.saturating_sub(layers.points));
    let kept = lay_spots(&mut layers.canvas, rgb, &placed, cost, room)?;
    let n = kept.len();
    let mut fitted: Vec<Option<(GradientMesh, ObjectReport)>> =
        fitted.into_iter().map(Some).collect();
    for j in kept {
        let (mesh, mut report) = fitted[j].take().expect("kept once");
        report.mask = None;
        report.part = None;
        layers.points += mesh.points().len();
        layers.meshes.push(mesh);
        layers.reports.push(report);
    }
    layers.spots = (found.len(), n);
    Ok(layers.spots)
}

/// Fewest seed pixels a spot has (fewer: single noisy pixels, which no mesh draws).
pub(super) const MIN_SEEDS: usize = 4;

/// Most pixels of a spot, in smallest regions ([`RegionOptions::min_region`]).
pub(super) const SPOT_REGIONS: f64 = 4.0;

/// Pixels a spot's mask reaches past its component.
pub(super) const RIM: f32 = 1.0;

/// Pixels around a spot's bounding box in its window.
pub(super) const SPOT_MARGIN: usize = 4;

/// One spot: its window of the frame and its mask there.
pub(super) struct Spot {
    pub(super) window: PixelRect,
    pub(super) mask: Mask,
}

/// The spots of an artwork whose render is `canvas` (RGB, channels in 0–1, `rgb`'s size)
/// against the photo `rgb`, worst first (module docs); a component whose squared error is
/// not above `cost` times a 1×1 mesh's four points is left out, since no mesh on it can pay.
pub(super) fn find_spots(
    canvas: &[f32],
    rgb: &Image,
    options: &RegionOptions,
    cost: f64,
) -> Vec<Spot> {
    let (w, h) = (rgb.width(), rgb.height());
    if options.max_spots == 0 {
        return Vec::new();
    }
    let error: Vec<f32> = canvas
        .chunks_exact(3)
        .zip(rgb.data().chunks_exact(3))
        .map(|(c, i)| (0..3).map(|k| (c[k] - i[k]).powi(2)).sum())
        .collect();
    let t = options.spot_error * options.spot_error;
    let seeds =
        Mask::try_from_vec(w, h, error.iter().map(|&e| e > t).collect()).expect("sizes match");
    if seeds.is_empty() {
        return Vec::new();
    }
    let grown = seeds.dilate(1.5);
    let components = grown.components(Connectivity::Eight);
    let n = components.len();
    let mut seeds_in = vec![0usize; n];
    let mut score = vec![0.0f64; n];
    for (i, &l) in components.labels().iter().enumerate() {
        if l > 0 {
            let k = l as usize - 1;
            seeds_in[k] += usize::from(seeds.data()[i]);
            score[k] += f64::from(error[i]);
        }
    }
    // A spot is a few times the smallest region the segmentation meshes at most (what it
    // draws wrong around a small mark spreads past the mark).
    let largest = ((SPOT_REGIONS * options.min_region * (w * h) as f64) as usize).max(MIN_SEEDS);
    let mut candidates: Vec<usize> = (0..n)
        .filter(|&k| seeds_in[k] >= MIN_SEEDS && components.regions()[k].area <= largest)
        .filter(|&k| score[k] > 4.0 * cost)
        .collect();
    candidates.sort_by(|&a, &b| score[b].total_cmp(&score[a]).then(a.cmp(&b)));
    candidates.truncate(options.max_spots);
    let labels = components.labels();
    candidates
        .into_iter()
        .map(|k| {
            let region = &components.regions()[k];
            let label = region.label;
            let rim = RIM.ceil() as usize;
            let window = region.bbox.grown(SPOT_MARGIN + rim, w, h);
            let (x0, y0) = (window.x0, window.y0);
            let local = Mask::from_fn(window.width(), window.height(), |x, y| {
                labels[(y + y0) * w + x + x0] == label
            });
            Spot {
                window,
                mask: local.dilate(RIM).fill_holes(),
            }
        })
        .collect()
}

/// Lays the fitted spot meshes (on the frame, each with its window) over `canvas` in
/// order, keeping those that lower the squared error of the pixels they paint by more than
/// `point_cost` a point (as [`layer`](super::layers::layer) keeps a region's mesh), with
/// at most `room` points in all; the kept ones' indices, `canvas` painted with them.
pub(super) fn lay_spots(
    canvas: &mut [f32],
    rgb: &Image,
    fitted: &[(&GradientMesh, PixelRect)],
    point_cost: f64,
    mut room: Option<usize>,
) -> Result<Vec<usize>, MeshError> {
    let w = rgb.width();
    let img = rgb.data();
    let mut kept = Vec::new();
    for (j, &(mesh, win)) in fitted.iter().enumerate() {
        let points = mesh.points().len();
        if room.is_some_and(|r| points > r) {
            continue;
        }
        // The mesh on its window, rendered there.
        let mut local = GradientMesh::clone(mesh);
        local.map_geometry(DVec2::ONE, -DVec2::new(win.x0 as f64, win.y0 as f64));
        let opts = RenderOptions {
            width: win.width(),
            height: win.height(),
            ..RenderOptions::default()
        };
        let layer = render(std::slice::from_ref(&local), &opts)?;
        let at = |x: usize, y: usize| 3 * ((y + win.y0) * w + x + win.x0);
        let mut gain = 0.0f64;
        for (p, l) in layer.data().chunks_exact(4).enumerate() {
            let a = l[3];
            if a <= 0.0 {
                continue;
            }
            let i = at(p % win.width(), p / win.width());
            for c in 0..3 {
                let before = canvas[i + c] - img[i + c];
                let after = a * l[c] + (1.0 - a) * canvas[i + c] - img[i + c];
                gain += f64::from(before * before - after * after);
            }
        }
        if gain > point_cost * points as f64 {
            room = room.map(|r| r - points);
            for (p, l) in layer.data().chunks_exact(4).enumerate() {
                let a = l[3];
                if a > 0.0 {
                    let i = at(p % win.width(), p / win.width());
                    for c in 0..3 {
                        canvas[i + c] = a * l[c] + (1.0 - a) * canvas[i + c];
                    }
                }
            }
            kept.push(j);
        }
    }
    Ok(kept)
}
