//! Step 6 of the whole-photo pipeline (`super`, `docs/regions.md`, *Spots*): small meshes
//! laid last over what the layered artwork still draws wrong — stars, glints, small marks
//! under [`RegionOptions::min_region`] that the segmentation gave to a neighbour.
//!
//! A pixel is a *seed* when its error under the layers, `‖c − I‖` (RGB, channels in 0–1),
//! exceeds [`RegionOptions::spot_error`]. The seeds grown by one pixel (8-neighbours, so a
//! blob's soft rim joins it) fall into 8-connected components; a component with at least
//! [`MIN_SEEDS`] seeds, a squared error `Σ ‖c − I‖²` above four points' cost (no mesh on
//! less can pay) and, once grown by [`RIM`] px with its holes filled (its mask), at most
//! [`SPOT_REGIONS`] smallest regions' pixels is a candidate. The
//! [`RegionOptions::max_spots`] candidates of most squared error are the spots (ties to the
//! lower label, so the same on every run); a spot's mask reaches past the wrong pixels, so
//! its mesh's outline runs over pixels the layers already draw well. Each spot is
//! initialised and fitted like a region (in its own window) and kept, as a region's mesh
//! is ([`layer`](super::layers::layer)), only if it lowers the squared error of the pixels
//! it paints by more than [`RegionOptions::spot_cost`] (at least
//! [`RegionOptions::point_cost`]) a point, both at the work size
//! ([`RegionOptions::cost_on`]). Spot fits send the observer no events and are not counted
//! in [`Event::Initialised`](crate::pipeline::Event::Initialised).

use ogm_raster::{Connectivity, Image, Mask, PixelRect};
use rayon::prelude::*;

use super::layers::{over_gain, paint_over, render_on_box, Layers};
use super::Job;
use crate::init::initial_parts;
use crate::pipeline::ObjectReport;
use crate::{GradientMesh, Guides, InitOptions, ObjectSource, RegionOptions};

/// Spots found and kept (`Layers::spots`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct SpotCount {
    /// Spots found (candidates initialised).
    pub(super) found: usize,
    /// Spots with a mesh kept.
    pub(super) kept: usize,
    /// Spot meshes kept (a split spot may have several): the artwork's last meshes.
    pub(super) meshes: usize,
}

/// The fewest points a mesh has (a 1×1 patch).
const FEWEST_POINTS: usize = 4;

/// Finds the spots of `layers` (made on `rgb`), initialises each in its window with
/// `init` (at least two patches a side where the spot carries them), fits them with `fit`,
/// and lays them over the layers (module docs) while the artwork's points stay within
/// `budget`; what was found and kept goes to [`Layers::spots`].
pub(super) fn add_spots(
    layers: &mut Layers,
    rgb: &Image,
    options: &RegionOptions,
    init: &InitOptions,
    budget: Option<usize>,
    fit: &(dyn Fn(Job) -> Option<(GradientMesh, ObjectReport)> + Sync),
) {
    let room = budget.map(|n| n.saturating_sub(layers.points));
    if room.is_some_and(|r| r < FEWEST_POINTS) {
        return;
    }
    let pixels = rgb.width() * rgb.height();
    let cost = options.cost_on(options.spot_cost.max(options.point_cost), pixels);
    let found = find_spots(&layers.canvas, rgb, options, cost);
    // Each spot's parts (`init::split`), with the spot's index.
    let jobs: Vec<(usize, Job)> = found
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
                let job = Job {
                    init,
                    target: Some(image.clone()),
                    region: None,
                    placement: Some(spot.window),
                };
                (k, job)
            });
            jobs.collect::<Vec<_>>()
        })
        .flatten()
        .collect();
    // A spot whose fit fails is left out too, as one that does not pay is.
    let fitted: Vec<(usize, GradientMesh, ObjectReport)> = jobs
        .into_par_iter()
        .filter_map(|(k, job)| fit(job).map(|(mesh, report)| (k, mesh, report)))
        .collect();
    let meshes: Vec<&GradientMesh> = fitted.iter().map(|(_, m, _)| m).collect();
    let kept = lay_spots(&mut layers.canvas, rgb, &meshes, cost, room);
    let mut spots = SpotCount {
        found: found.len(),
        kept: 0,
        meshes: kept.len(),
    };
    let mut fitted: Vec<Option<(usize, GradientMesh, ObjectReport)>> =
        fitted.into_iter().map(Some).collect();
    let mut last = None;
    for j in kept {
        let (k, mesh, mut report) = fitted[j].take().expect("kept once");
        spots.kept += usize::from(last != Some(k));
        last = Some(k);
        report.mask = None;
        report.part = None;
        layers.points += mesh.points().len();
        layers.meshes.push(mesh);
        layers.reports.push(report);
    }
    layers.spots = spots;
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
    // draws wrong around a small mark spreads past the mark), its holes filled: a ring of
    // wrong pixels around a large area is no spot.
    let largest = (SPOT_REGIONS * options.min_region * (w * h) as f64) as usize;
    let mut candidates: Vec<usize> = (0..n)
        .filter(|&k| seeds_in[k] >= MIN_SEEDS && components.regions()[k].area <= largest)
        .filter(|&k| score[k] > FEWEST_POINTS as f64 * cost)
        .collect();
    candidates.sort_by(|&a, &b| score[b].total_cmp(&score[a]).then(a.cmp(&b)));
    let labels = components.labels();
    let rim = RIM.ceil() as usize;
    let spot = |k: usize| {
        let region = &components.regions()[k];
        let window = region.bbox.grown(SPOT_MARGIN + rim, w, h);
        let (x0, y0) = (window.x0, window.y0);
        let local = Mask::from_fn(window.width(), window.height(), |x, y| {
            labels[(y + y0) * w + x + x0] == region.label
        });
        let mask = local.dilate(RIM).fill_holes();
        (mask.count() <= largest).then_some(Spot { window, mask })
    };
    candidates
        .into_iter()
        .filter_map(spot)
        .take(options.max_spots)
        .collect()
}

/// Lays the fitted spot meshes (on the frame) over `canvas` in order, keeping those that
/// lower the squared error of the pixels they paint by more than `cost` a point (as
/// [`layer`](super::layers::layer) keeps a region's mesh), with at most `room` points in
/// all; the kept ones' indices, `canvas` painted with them. Each is rendered on the box of
/// its control polygons (grown by a pixel for the anti-aliased edge) within the frame; one
/// that cannot be rendered is left out.
pub(super) fn lay_spots(
    canvas: &mut [f32],
    rgb: &Image,
    fitted: &[&GradientMesh],
    cost: f64,
    mut room: Option<usize>,
) -> Vec<usize> {
    let (w, h) = (rgb.width(), rgb.height());
    let mut kept = Vec::new();
    for (j, &mesh) in fitted.iter().enumerate() {
        let points = mesh.points().len();
        if room.is_some_and(|r| points > r) {
            continue;
        }
        let Ok(Some((layer, at))) = render_on_box(mesh, w, h) else {
            continue;
        };
        let gain = over_gain(canvas, &layer, rgb, at);
        if gain > cost * points as f64 {
            room = room.map(|r| r - points);
            paint_over(canvas, w, &layer, at, None);
            kept.push(j);
        }
    }
    kept
}
