//! Step 6 of the whole-photo pipeline (`super`, `docs/regions.md`, *Spots*): small meshes
//! laid last over what the layered artwork still draws wrong — stars, glints, small marks
//! under [`RegionOptions::min_region`] that the segmentation gave to a neighbour.
//!
//! A pixel is a *seed* when its error under the layers, `‖c − I‖` (RGB, channels in 0–1),
//! exceeds [`RegionOptions::spot_error`]. The seeds grown by one pixel (8-neighbours, so a
//! blob's soft rim joins it) fall into 8-connected components; a component with at least
//! [`MIN_SEEDS`] seeds, a squared error `Σ ‖c − I‖²` above four points' cost (no mesh on
//! less can pay) and, once grown by [`RIM`] px with its holes filled (its mask), at most
//! [`SPOT_REGIONS`] smallest regions' pixels is a candidate. A component too large (a
//! textured area, a blurred face whose eyes and mouth the wrong pixels between them join, or
//! a ring of them, too large once filled) is seeded again within its pixels at an error threshold
//! [`SPOT_STEP`] times higher, away from the regions' outlines ([`OUTLINE`]), until its worst
//! marks fall apart into candidates ([`find_spots`]). A candidate that holds two or more
//! candidates at the next threshold ([`SPLIT_PARTS`], each with the error to pay for a
//! 2×2-patch mesh, [`PART_POINTS`]) — a cluster of stars, an eye and its brow, which one
//! mesh draws as a blob — is split: its parts are candidates too, and each split spot is
//! laid whole or as its parts, whichever lowers the error more for its points, measured
//! once all are fitted ([`choose_spots`]). The candidates are taken by squared error, worst
//! first (ties to the lower threshold, then the lower label, so the same on every run),
//! while the spots they can lay are at most [`RegionOptions::max_spots`] ([`within_spots`]);
//! a spot's mask reaches past the wrong pixels, so
//! its mesh's outline runs over pixels the layers already draw well, and its mesh reaches
//! [`BLEND`] px further, fitted there to the layers' render, so that its edge fades into what
//! it is laid on. Each spot is initialised and fitted like a region (in its own window, its
//! colours free with [`RegionOptions::free_colors`]), but with its initial colours taken
//! from its target as it is (no foreground estimate), and
//! kept, as a region's mesh is ([`layer`](super::layers::layer)), only if it lowers the
//! squared error of the pixels it paints by more than [`RegionOptions::spot_cost`] (at least
//! [`RegionOptions::point_cost`]) a point, both at the work size ([`RegionOptions::cost_on`]);
//! a spot whose mask holds too little error to pay for its points is not fitted
//! ([`most_gain`]). Spot fits send the observer no events and are not counted in
//! [`Event::Initialised`](crate::pipeline::Event::Initialised).

use ogm_raster::{Connectivity, ForegroundOptions, Image, Mask, PixelRect};
use rayon::prelude::*;

use super::layers::{most_gain, over_gain, paint_over, render_on_box, Layers, Placed};
use super::Job;
use crate::pipeline::ObjectReport;
use crate::{initial_object_with, GradientMesh, Guides, InitOptions, ObjectSource, RegionOptions};

/// Spots found and kept (`Layers::spots`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct SpotCount {
    /// Spots found (candidates initialised, both a split spot and its parts).
    pub(super) found: usize,
    /// Spots kept, one mesh each: the artwork's last meshes.
    pub(super) kept: usize,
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
    let found = find_spots(&layers.canvas, &layers.owner, rgb, options, cost);
    // Each spot's mesh, with the spot's index; a spot whose pixels' error cannot pay for
    // its points is not fitted (no fit could keep it: `most_gain`).
    let jobs: Vec<(usize, Job)> = found
        .par_iter()
        .enumerate()
        .filter_map(|(k, FoundSpot { spot, .. })| {
            let (mask, image) = blended(spot, &layers.canvas, rgb);
            // A 1×1 patch cannot draw a peak inside a rim of another colour.
            let b = spot.mask.bounding_box().unwrap_or(spot.window);
            let side = b.width().min(b.height()) as f64;
            let extent = options.patch_extent.min(side / 2.0);
            // Its colours from its target as it is, with no foreground estimate: the target
            // is the photo inside the spot and the layers' render on its rim, where its
            // edge should meet them (the estimate, made for a cut-out object's mixed outline
            // pixels, pushed the spot's own colour out onto the rim, and took a quarter of
            // the spots' initialisation). One mesh a spot, folds and all: no shape split
            // (`docs/regions.md`, Spots: it took a quarter of the spots' CPU for no gain).
            let spot_init = InitOptions {
                patch_extent: Some(extent.max(init.min_patch_size)),
                foreground: ForegroundOptions {
                    inner_margin: 0.0,
                    outer_band: 0.0,
                    ..init.foreground
                },
                split: false,
                ..init.clone()
            };
            // A spot that cannot be meshed is left out.
            let mut init =
                initial_object_with(&image, Some(&mask), &Guides::default(), &spot_init).ok()?;
            let own = init.mask.as_ref().unwrap_or(&mask);
            let most = most_gain(own, spot.window, &layers.canvas, rgb);
            if most <= cost * init.object.mesh.points().len() as f64 {
                return None;
            }
            init.source = Some(ObjectSource::Spot(k));
            let job = Job {
                init,
                target: Some(image),
                region: None,
                placement: Some(spot.window),
            };
            Some((k, job))
        })
        .collect();
    // A spot whose fit fails is left out too, as one that does not pay is.
    let fitted: Vec<(usize, GradientMesh, ObjectReport)> = jobs
        .into_par_iter()
        .filter_map(|(k, job)| fit(job).map(|(mesh, report)| (k, mesh, report)))
        .collect();
    let (w, h) = (rgb.width(), rgb.height());
    // Each fitted mesh rendered on its box, once (one that cannot be is left out), and what
    // it would lower the error by laid alone on the layers, less its points' cost (those
    // that do not pay count nothing: `lay_spots` would not keep them).
    let placed: Vec<Option<Placed>> = fitted
        .par_iter()
        .map(|(_, mesh, _)| render_on_box(mesh, w, h).ok().flatten())
        .collect();
    let net: Vec<f64> = fitted
        .iter()
        .zip(&placed)
        .map(|((_, mesh, _), p)| {
            p.as_ref().map_or(0.0, |(layer, at)| {
                let gain = over_gain(&layers.canvas, layer, rgb, *at);
                (gain - cost * mesh.points().len() as f64).max(0.0)
            })
        })
        .collect();
    let spot_of: Vec<usize> = fitted.iter().map(|f| f.0).collect();
    let chosen = choose_spots(&found, &spot_of, &net);
    let candidates: Vec<(usize, usize, &Placed)> = fitted
        .iter()
        .zip(&placed)
        .enumerate()
        .filter(|(_, ((k, _, _), _))| chosen[*k])
        .filter_map(|(j, ((_, mesh, _), p))| p.as_ref().map(|p| (j, mesh.points().len(), p)))
        .collect();
    let laid: Vec<(usize, &Placed)> = candidates.iter().map(|&(_, n, p)| (n, p)).collect();
    let kept: Vec<usize> = lay_spots(&mut layers.canvas, rgb, &laid, cost, room)
        .into_iter()
        .map(|i| candidates[i].0)
        .collect();
    layers.spots = SpotCount {
        found: found.len(),
        kept: kept.len(),
    };
    let mut fitted: Vec<Option<(usize, GradientMesh, ObjectReport)>> =
        fitted.into_iter().map(Some).collect();
    for j in kept {
        let (_, mesh, mut report) = fitted[j].take().expect("kept once");
        report.mask = None;
        report.part = None;
        layers.points += mesh.points().len();
        layers.meshes.push(mesh);
        layers.reports.push(report);
    }
}

/// Which of the `found` spots to lay: a spot split into parts ([`find_spots`]) is laid
/// whole or as its parts, whichever lowers the error more for its points. `spot_of[j]` is
/// the spot of fitted mesh `j`, `net[j]` what that mesh lowers the squared error by, laid
/// alone on the layers, less its points' cost (zero if it does not pay). A spot's value is
/// the sum of its meshes', a split spot's the better of its own and the sum of its parts'
/// values; a part is laid only if its parent's parts are chosen (and so on up).
fn choose_spots(found: &[FoundSpot], spot_of: &[usize], net: &[f64]) -> Vec<bool> {
    let mut own = vec![0.0f64; found.len()];
    for (&k, &v) in spot_of.iter().zip(net) {
        own[k] += v;
    }
    // Parts come after their parent: their values are complete when it is reached.
    let mut parts = vec![0.0f64; found.len()];
    let mut has_parts = vec![false; found.len()];
    let mut value = vec![0.0f64; found.len()];
    for k in (0..found.len()).rev() {
        value[k] = if has_parts[k] {
            own[k].max(parts[k])
        } else {
            own[k]
        };
        if let Some(p) = found[k].parent {
            parts[p] += value[k];
            has_parts[p] = true;
        }
    }
    let by_parts: Vec<bool> = (0..found.len())
        .map(|k| has_parts[k] && parts[k] > own[k])
        .collect();
    let mut open = vec![false; found.len()];
    let mut chosen = vec![false; found.len()];
    for k in 0..found.len() {
        open[k] = found[k].parent.is_none_or(|p| open[p] && by_parts[p]);
        chosen[k] = open[k] && !by_parts[k];
    }
    chosen
}

/// Fewest seed pixels a spot has (fewer: single noisy pixels, which no mesh draws).
pub(super) const MIN_SEEDS: usize = 4;

/// Most pixels of a spot, in smallest regions ([`RegionOptions::min_region`]).
pub(super) const SPOT_REGIONS: f64 = 4.0;

/// Pixels a spot's mask reaches past its component.
pub(super) const RIM: f32 = 1.0;

/// Pixels around a spot's bounding box in its window.
pub(super) const SPOT_MARGIN: usize = 4;

/// Pixels a spot's mesh reaches past its mask ([`Spot::mask`]), over which it is fitted to
/// the layers' render instead of the photo, so that its edge takes the colour of what it is
/// laid on and shows no seam ([`blended`]).
pub(super) const BLEND: f32 = 1.0;

/// A spot's mesh mask and target, in its window: the spot's mask grown by [`BLEND`] px, and
/// the photo `rgb` on the spot's mask with the layers' render `canvas` (RGB, `rgb`'s size)
/// on the ring around it. The fit then draws the photo inside and fades into the colours
/// under the spot along its edge: a spot fitted to the photo alone ended in a hard edge
/// wherever the layers under it were wrong (the spots that are a face's eyes and mouth on
/// a blurred face, a star's true sky on a hazy background).
fn blended(spot: &Spot, canvas: &[f32], rgb: &Image) -> (Mask, Image) {
    let mask = spot.mask.dilate(BLEND);
    let mut image = rgb.crop(spot.window);
    let (w, win) = (rgb.width(), spot.window);
    let local_w = win.width();
    let data = image.data_mut();
    for (i, (&m, &core)) in mask.data().iter().zip(spot.mask.data()).enumerate() {
        if m && !core {
            let (x, y) = (win.x0 + i % local_w, win.y0 + i / local_w);
            let c = 3 * (y * w + x);
            data[3 * i..3 * i + 3].copy_from_slice(&canvas[c..c + 3]);
        }
    }
    (mask, image)
}

/// One spot: its window of the frame and its mask there.
pub(super) struct Spot {
    pub(super) window: PixelRect,
    pub(super) mask: Mask,
}

/// Each level of seeds [`find_spots`] tries after the first takes the error threshold this
/// many times higher, within the components that were too large for a spot at the level
/// before (module docs).
pub(super) const SPOT_STEP: f32 = 1.5;

/// Parts at the next error threshold for which a spot gives way to them ([`find_spots`]):
/// a spot over several marks (a cluster of stars, an eye and its brow) whose mesh would
/// draw them as one blob and lift the gaps between them.
pub(super) const SPLIT_PARTS: usize = 2;

/// The points of a spot's mesh of 2×2 patches, the least one gets where it can carry them
/// ([`add_spots`]): a part counts towards [`SPLIT_PARTS`] only if its squared error could
/// pay for them (with a 1×1 patch's 4, parts too weak to be kept took the place of spots
/// that were: −0.05 to −0.13 dB on three photos).
const PART_POINTS: usize = 9;

/// Pixels past a region's outline pixels within which a large wrong area's pixels are not
/// seeded again ([`find_spots`]; a band 2 px wide on either side of the outline): a region
/// drawn a pixel off along its outline leaves a ring of wrong pixels, too large for a spot,
/// whose worst arcs would pass as spots at a higher threshold; they are the region's edge,
/// not marks. (2 px past them, a band of 3, lost 0.04–0.19 dB on four of seven photos.)
pub(super) const OUTLINE: f32 = 1.0;

/// The pixels within [`OUTLINE`] px of a region's outline: of a pixel with an 8-neighbour
/// that another mesh draws on top (`owner`, a mesh index a pixel of the `w × h` canvas), on
/// either side.
fn outline_band(owner: &[usize], w: usize, h: usize) -> Mask {
    Mask::from_fn(w, h, |x, y| {
        let o = owner[y * w + x];
        let (xs, ys) = (
            x.saturating_sub(1)..(x + 2).min(w),
            y.saturating_sub(1)..(y + 2).min(h),
        );
        ys.flat_map(|yy| xs.clone().map(move |xx| (xx, yy)))
            .any(|(xx, yy)| owner[yy * w + xx] != o)
    })
    .dilate(OUTLINE)
}

/// The largest RGB error, `√3` (channels in 0–1): no pixel is a seed above it.
const MOST_ERROR: f32 = 1.732_051;

/// The spots of an artwork whose render is `canvas` (RGB, channels in 0–1, `rgb`'s size)
/// against the photo `rgb`, worst first (module docs); a component whose squared error is
/// not above `cost` times a 1×1 mesh's four points is left out, since no mesh on it can pay.
///
/// The seeds are taken at a rising error threshold `t_k = spot_error · SPOT_STEP^k`: a
/// component too large for a spot by its area or once its holes are filled (a textured
/// area, a face whose eyes and mouth the region blurs, all joined by the wrong pixels
/// between them, or a ring of wrong pixels) is seeded again at the next threshold within its
/// own pixels but those of the regions' outlines ([`outline_band`]), where its worst marks
/// fall apart into components that fit. The spots are thus the largest components of the
/// error's upper level sets within the size bound (a component tree cut at that bound).
/// A spot with [`SPLIT_PARTS`] or more such components at the next threshold, each with
/// more error than [`PART_POINTS`] points cost, is split: seeded again the same way, its
/// parts follow it in the list as the alternative to it ([`FoundSpot::parent`], chosen by
/// [`choose_spots`]), and the tree goes on below them. A part's squared error is within
/// its parent's, so a parent comes before its parts.
/// The levels end at the largest error, `√3`: at most `log_1.5(√3 / spot_error)` of them.
pub(super) fn find_spots(
    canvas: &[f32],
    owner: &[usize],
    rgb: &Image,
    options: &RegionOptions,
    cost: f64,
) -> Vec<FoundSpot> {
    let (w, h) = (rgb.width(), rgb.height());
    if options.max_spots == 0 {
        return Vec::new();
    }
    let error: Vec<f32> = canvas
        .chunks_exact(3)
        .zip(rgb.data().chunks_exact(3))
        .map(|(c, i)| (0..3).map(|k| (c[k] - i[k]).powi(2)).sum())
        .collect();
    // A spot is a few times the smallest region the segmentation meshes at most (what it
    // draws wrong around a small mark spreads past the mark), its holes filled: a ring of
    // wrong pixels around a large area is no spot.
    let largest = (SPOT_REGIONS * options.min_region * (w * h) as f64) as usize;
    let rim = RIM.ceil() as usize;
    // Every candidate, with the split candidate it is a part of.
    let mut nodes: Vec<Node> = Vec::new();
    // The last level's candidates (indices into `nodes`), by increasing label: each is also
    // tried as its parts at the next level if it holds `SPLIT_PARTS` or more of them.
    let mut provisional: Vec<usize> = Vec::new();
    // The last level's too-large components' labels, increasing.
    let mut too_large: Vec<u32> = Vec::new();
    // The last level's component labels: a part's parent at each of its pixels (each
    // level's seeds lie within the last level's, so a part lies within one parent).
    let mut parents: Vec<u32> = Vec::new();
    // The pixels open to seeds: everywhere, then those of the last level's too-large
    // components and candidates, but the regions' outlines ([`outline_band`]).
    let mut open: Option<Mask> = None;
    let mut outline: Option<Mask> = None;
    let mut t = options.spot_error;
    let mut level = 0;
    while t < MOST_ERROR {
        let t2 = t * t;
        let seeds = Mask::from_fn(w, h, |x, y| {
            error[y * w + x] > t2 && open.as_ref().is_none_or(|o| o.get(x, y))
        });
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
        let labels = components.labels();
        let is_large = |parent: u32| level == 0 || too_large.binary_search(&parent).is_ok();
        let mut larger = Vec::new();
        // This level's candidates, each with its parent's label (0 at the first level).
        let mut candidates: Vec<(u32, Node)> = Vec::new();
        for (k, region) in components.regions().iter().enumerate() {
            // Fewer seeds, or too little error to pay for a mesh: nor will any part of it.
            if seeds_in[k] < MIN_SEEDS || score[k] <= FEWEST_POINTS as f64 * cost {
                continue;
            }
            let parent = parents
                .get(region.seed.1 * w + region.seed.0)
                .copied()
                .unwrap_or(0);
            if region.area > largest {
                // (A candidate's part is never larger than the candidate.)
                if is_large(parent) {
                    larger.push(region.label);
                }
                continue;
            }
            let window = region.bbox.grown(SPOT_MARGIN + rim, w, h);
            let (x0, y0) = (window.x0, window.y0);
            let local = Mask::from_fn(window.width(), window.height(), |x, y| {
                labels[(y + y0) * w + x + x0] == region.label
            });
            let mask = local.dilate(RIM).fill_holes();
            if mask.count() > largest {
                if is_large(parent) {
                    larger.push(region.label);
                }
                continue;
            }
            let node = Node {
                score: score[k],
                level,
                label: region.label,
                spot: Spot { window, mask },
                parent: None,
            };
            candidates.push((parent, node));
        }
        // A candidate of the level before with `SPLIT_PARTS` or more parts here that could
        // pay for a mesh is split: its parts are candidates too, the alternative to it
        // (`choose_spots` takes the better). The parts of a too-large component are candidates.
        let mut parts = vec![0usize; provisional.len()];
        for (parent, c) in &candidates {
            let at = provisional.binary_search_by(|&j| nodes[j].label.cmp(parent));
            if let Ok(j) = at {
                parts[j] += usize::from(c.score > PART_POINTS as f64 * cost);
            }
        }
        let mut split = Vec::new();
        for (&j, &p) in provisional.iter().zip(&parts) {
            if p >= SPLIT_PARTS {
                split.push((nodes[j].label, j));
            }
        }
        provisional.clear();
        for (parent, mut node) in candidates {
            let of_split = split.binary_search_by(|s| s.0.cmp(&parent));
            if let Ok(i) = of_split {
                node.parent = Some(split[i].1);
            } else if !is_large(parent) {
                continue;
            }
            provisional.push(nodes.len());
            nodes.push(node);
        }
        too_large = larger;
        if too_large.is_empty() && provisional.is_empty() {
            break;
        }
        let outline = outline.get_or_insert_with(|| outline_band(owner, w, h));
        let mut live: Vec<u32> = too_large.clone();
        live.extend(provisional.iter().map(|&j| nodes[j].label));
        live.sort_unstable();
        open = Some(Mask::from_fn(w, h, |x, y| {
            live.binary_search(&labels[y * w + x]).is_ok() && !outline.get(x, y)
        }));
        parents = labels.to_vec();
        t *= SPOT_STEP;
        level += 1;
    }
    // Worst first, ties to the lower level, then the lower label (the same on every run).
    // A part's error is within its parent's, so a parent comes before its parts.
    let order = |a: &Node, b: &Node| {
        b.score
            .total_cmp(&a.score)
            .then(a.level.cmp(&b.level))
            .then(a.label.cmp(&b.label))
    };
    let mut all: Vec<usize> = (0..nodes.len()).collect();
    all.sort_by(|&a, &b| order(&nodes[a], &nodes[b]));
    let mut position = vec![usize::MAX; nodes.len()];
    for (i, &j) in all.iter().enumerate() {
        position[j] = i;
    }
    let parent_of: Vec<Option<usize>> = all
        .iter()
        .map(|&j| nodes[j].parent.map(|p| position[p]))
        .collect();
    let keep = within_spots(&parent_of, options.max_spots);
    // The kept ones' indices among themselves.
    let mut index = vec![usize::MAX; all.len()];
    let mut n = 0;
    for (i, &k) in keep.iter().enumerate() {
        if k {
            index[i] = n;
            n += 1;
        }
    }
    let mut nodes: Vec<Option<Node>> = nodes.into_iter().map(Some).collect();
    all.iter()
        .zip(&parent_of)
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|((&j, parent), _)| FoundSpot {
            spot: nodes[j].take().expect("each once").spot,
            parent: parent.map(|p| index[p]),
        })
        .collect()
}

/// Which candidates to keep, given worst first with their parents (`parents[i]` before
/// `i`): each in turn, if its parent is kept, while the kept tree's leaves — the most
/// spots it can lay — are at most `max_spots`. A root adds a leaf, a split spot's first
/// part none (it takes its parent's place as a leaf), any further part one. So a split spot
/// comes in as early as its score says, and one none of whose parts fits is laid whole.
fn within_spots(parents: &[Option<usize>], max_spots: usize) -> Vec<bool> {
    let mut keep = vec![false; parents.len()];
    let mut has_part = vec![false; parents.len()];
    let mut leaves = 0;
    for (i, &parent) in parents.iter().enumerate() {
        let adds = match parent {
            None => 1,
            Some(p) if !keep[p] => continue,
            Some(p) => usize::from(has_part[p]),
        };
        if leaves + adds > max_spots {
            continue;
        }
        leaves += adds;
        keep[i] = true;
        if let Some(p) = parent {
            has_part[p] = true;
        }
    }
    keep
}

/// A candidate of [`find_spots`].
struct Node {
    score: f64,
    level: usize,
    label: u32,
    spot: Spot,
    /// The split candidate this is a part of.
    parent: Option<usize>,
}

/// A spot of [`find_spots`]: its window and mask, and the spot (earlier in the list) of
/// which it is a part, the alternative to it.
pub(super) struct FoundSpot {
    pub(super) spot: Spot,
    pub(super) parent: Option<usize>,
}

/// Lays the fitted spot meshes over `canvas` in order, each given by its points and its
/// render on the box of its control polygons ([`render_on_box`]), keeping those that lower
/// the squared error of the pixels they paint by more than `cost` a point (as
/// [`layer`](super::layers::layer) keeps a region's mesh), with at most `room` points in
/// all; the kept ones' indices, `canvas` painted with them.
pub(super) fn lay_spots(
    canvas: &mut [f32],
    rgb: &Image,
    fitted: &[(usize, &Placed)],
    cost: f64,
    mut room: Option<usize>,
) -> Vec<usize> {
    let w = rgb.width();
    let mut kept = Vec::new();
    for (j, &(points, (layer, at))) in fitted.iter().enumerate() {
        if room.is_some_and(|r| points > r) {
            continue;
        }
        let gain = over_gain(canvas, layer, rgb, *at);
        if gain > cost * points as f64 {
            room = room.map(|r| r - points);
            paint_over(canvas, w, layer, *at, None);
            kept.push(j);
        }
    }
    kept
}

#[cfg(test)]
mod tests;
