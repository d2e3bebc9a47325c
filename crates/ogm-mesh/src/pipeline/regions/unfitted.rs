//! Regions not fitted (`super`, `docs/regions.md`, *Regions not fitted*): a region mesh is
//! kept only if it lowers the squared error of the pixels it paints by more than its points
//! cost, and it lowers it by at most what those pixels had ([`most_gain`]); so a region the
//! background alone lies under, and draws within a fraction of that cost
//! ([`RegionOptions::unfitted_fraction`](crate::RegionOptions::unfitted_fraction)), is left unfitted. Which regions the rule may
//! apply to, and which are fitted at once.

use ogm_raster::{Image, Mask};

use super::layers::most_gain;
use super::Job;

/// At most this fraction of a region's mask may lie in earlier regions' masks for it to be
/// left unfitted: a region enclosed by an earlier one (whose mesh runs under it, holes
/// filled) has that mesh's colours under it, not the background's. (Masks touch, and
/// overlap only where holes are filled.)
const UNFITTED_MAX_OVERLAP: f64 = 0.1;

/// Whether a mesh fitted to `job`'s region may pay for its points over the background's
/// render `canvas` (RGB, the photo's size): the background's squared error on the region's
/// mask grown by a pixel against `fraction` (the rule's is
/// [`RegionOptions::unfitted_fraction`](crate::RegionOptions::unfitted_fraction)) of its points' cost (`point_cost` each). A mesh
/// lowers the error of the pixels it paints by at most the error they had
/// (`layers::over_gain`), and paints within about a pixel of its mask; a fraction under 1
/// leaves room for where that bound does not hold (the rims of earlier regions' meshes
/// under it, a pixel painted past the grown mask).
pub(super) fn job_can_pay(
    job: &Job,
    canvas: &[f32],
    rgb: &Image,
    point_cost: f64,
    fraction: f64,
) -> bool {
    let (Some(mask), Some(window)) = (&job.init.mask, job.placement) else {
        return true;
    };
    let cost = point_cost * job.init.object.mesh.points().len() as f64;
    most_gain(mask, window, canvas, rgb) > fraction * cost
}

/// A region whose error under the initial background is this many times what the rule asks
/// ([`job_can_pay`]) is fitted without waiting for the background's fit (measured in
/// `docs/regions.md`, *Regions not fitted*).
pub(super) const SURE_TO_PAY: f64 = 8.0;

/// Per pixel of the frame, the first of `masks` (the frame's size, in paint order) that
/// holds it, `u32::MAX` where none does.
pub(super) fn first_masks(masks: &[Mask], w: usize, h: usize) -> Vec<u32> {
    let mut first = vec![u32::MAX; w * h];
    for (k, m) in masks.iter().enumerate() {
        let Some(b) = m.bounding_box() else {
            continue;
        };
        for y in b.y0..b.y1 {
            for x in b.x0..b.x1 {
                let f = &mut first[y * w + x];
                if *f == u32::MAX && m.get(x, y) {
                    *f = k as u32;
                }
            }
        }
    }
    first
}

/// Whether `job` is fitted whatever the background draws: a part of a region split in
/// several (`jobs` holds its other parts), or a region of which more than
/// [`UNFITTED_MAX_OVERLAP`] of its mask lies in earlier regions' masks (`first`, from
/// [`first_masks`]) — enclosed by one, whose mesh runs under it, so that what lies under
/// its mesh is not the background.
pub(super) fn always_fitted(job: &Job, jobs: &[Job], first: &[u32], w: usize) -> bool {
    let (Some(k), Some(mask), Some(win)) = (job.region, &job.init.mask, job.placement) else {
        return true;
    };
    if jobs.iter().filter(|j| j.region == Some(k)).count() != 1 {
        return true;
    }
    let lw = win.width();
    let (mut inside, mut total) = (0usize, 0usize);
    for (i, _) in mask.data().iter().enumerate().filter(|(_, &m)| m) {
        let (x, y) = (win.x0 + i % lw, win.y0 + i / lw);
        total += 1;
        if (first[y * w + x] as usize) < k {
            inside += 1;
        }
    }
    inside as f64 > UNFITTED_MAX_OVERLAP * total as f64
}
