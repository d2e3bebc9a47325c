//! Vectorization within a size budget (`pipeline::size`): the size is the caller's measure;
//! here a stand-in for a file format's bytes, a header and a fixed cost per point, so the
//! expected budgets are known.

use std::ops::ControlFlow;

use ogm_mesh::pipeline::{
    vectorize_within_size, Event, Objects, SizeRefinement, Vectorization, VectorizeOptions,
};
use ogm_mesh::raster::{Image, Mask};
use ogm_mesh::{Artwork, Guides, MeshError};

/// A 120×90 ramp with bumps in one corner: more points draw it better.
fn photo() -> Image {
    let mut image = Image::new(120, 90, 3);
    for y in 0..90 {
        for x in 0..120 {
            let (fx, fy) = (x as f32 / 120.0, y as f32 / 90.0);
            let bump = if x > 60 && y > 45 {
                0.2 * (x as f32 * 0.4).sin() * (y as f32 * 0.4).sin()
            } else {
                0.0
            };
            image.pixel_mut(x, y).copy_from_slice(&[
                0.2 + 0.6 * fx + bump,
                0.3 + 0.4 * fy,
                0.5 - bump,
            ]);
        }
    }
    image
}

/// Two objects side by side on [`photo`]'s frame.
fn two_objects() -> [Mask; 2] {
    let (w, h) = (120, 90);
    let left = Mask::from_fn(w, h, |x, y| x < 55 && (10..80).contains(&y));
    let right = Mask::from_fn(w, h, |x, y| x > 64 && (10..80).contains(&y));
    [left, right]
}

/// The stand-in size: 40 bytes of header and 13 a point.
fn bytes(art: &Artwork) -> usize {
    40 + 13 * art.point_count()
}

/// `vectorize_within_size` with no guides, the stand-in size and an observer that lets
/// every run go on.
fn budgeted(
    image: &Image,
    objects: Objects<'_>,
    options: &VectorizeOptions,
    limit: usize,
) -> Result<(Vectorization, SizeRefinement), MeshError> {
    vectorize_within_size(
        image,
        objects,
        &Guides::default(),
        options,
        limit,
        bytes,
        |_: Event<'_>| ControlFlow::Continue(()),
    )
}

fn within(objects: Objects<'_>, limit: usize) -> Result<(usize, f64, usize), MeshError> {
    let (made, r) = budgeted(&photo(), objects, &VectorizeOptions::default(), limit)?;
    let kept = r.runs[r.chosen];
    assert_eq!(
        kept.size,
        bytes(&made.artwork),
        "the run reported is the artwork returned"
    );
    assert!(r.runs.len() <= ogm_mesh::pipeline::MAX_SIZE_RUNS);
    Ok((kept.size, kept.psnr, made.artwork.point_count()))
}

#[test]
fn a_size_budget_is_kept_and_mostly_used() {
    // The default 10×10 frame mesh: 121 points, 1613 bytes.
    for limit in [700, 1200, 3000] {
        let (size, _, points) = within(Objects::Frame, limit).unwrap();
        assert!(size <= limit, "{limit}: {size} bytes");
        // At least 80 % of the limit is used (a grid cannot hit every point count).
        assert!(
            size as f64 >= 0.8 * limit as f64,
            "{limit}: {size} bytes, {points} points"
        );
    }
    // More bytes draw the photo better.
    let (_, small, _) = within(Objects::Frame, 700).unwrap();
    let (_, large, _) = within(Objects::Frame, 3000).unwrap();
    assert!(
        large > small + 1.0,
        "{small:.2} dB at 700 B, {large:.2} at 3000 B"
    );
}

#[test]
fn several_objects_keep_to_a_total() {
    // Two objects: a point budget holds for each mesh, so the runs change the grids'
    // patch extent instead; the total keeps to the limit.
    let masks = two_objects();
    for limit in [900, 2500] {
        let (size, _, points) = within(Objects::Masks(&masks), limit).unwrap();
        assert!(size <= limit, "{limit}: {size} bytes");
        assert!(
            size as f64 >= 0.7 * limit as f64,
            "{limit}: {size} bytes, {points} points"
        );
    }
}

#[test]
fn several_objects_with_a_refinement_asked_for_keep_to_a_total_too() {
    // Each mesh refined to up to 300 points: the runs give each its share of the budget.
    let masks = two_objects();
    let mut options = VectorizeOptions::default();
    options.adaptive = Some(ogm_mesh::pipeline::AdaptiveOptions {
        max_points: Some(300),
        ..ogm_mesh::pipeline::AdaptiveOptions::DEFAULT
    });
    let image = photo();
    let (made, r) = budgeted(&image, Objects::Masks(&masks), &options, 2000).unwrap();
    let size = bytes(&made.artwork);
    assert!((1400..=2000).contains(&size), "{size} bytes: {r:?}");
}

#[test]
fn a_limit_below_the_smallest_artwork_is_an_error() {
    // A mesh has at least 4 points: 92 bytes.
    match within(Objects::Frame, 60) {
        Err(MeshError::OverSize { smallest, limit }) => {
            assert_eq!(limit, 60);
            assert!(smallest > 60, "{smallest}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_break_stops_after_the_run_it_was_answered_in() {
    let image = photo();
    let (_, r) = vectorize_within_size(
        &image,
        Objects::Frame,
        &Guides::default(),
        &VectorizeOptions::default(),
        3000,
        bytes,
        |_: Event<'_>| ControlFlow::Break(()),
    )
    .unwrap();
    // Without the break a 3000-byte limit takes a second, larger run (above).
    assert_eq!(r.runs.len(), 1);
}

#[test]
fn a_photo_cut_into_regions_keeps_to_a_budget_in_one_call() {
    // The detail's artwork is the first run, then the budgets' shares: the sizes are those
    // of the artworks made, and the one returned is within the limit.
    let regions = ogm_mesh::RegionOptions::default();
    let mut detail = None;
    for limit in [1000, 4000] {
        let image = photo();
        let (made, r) = budgeted(
            &image,
            Objects::Regions(&regions),
            &VectorizeOptions::default(),
            limit,
        )
        .unwrap();
        let kept = r.runs[r.chosen];
        assert_eq!(kept.size, bytes(&made.artwork));
        assert!(
            kept.size <= limit && kept.size * 10 >= limit * 7,
            "{limit}: {r:?}"
        );
        // Every run's size is its points' stand-in bytes.
        assert!(r.runs.iter().all(|x| x.size == 40 + 13 * x.points), "{r:?}");
        let first = r.runs[0];
        assert_eq!(
            *detail.get_or_insert(first),
            first,
            "the same detail's artwork first"
        );
    }
}

#[test]
fn a_split_object_keeps_to_a_budget_and_mostly_uses_it() {
    // A star cut into parts: the runs change the parts' patch extent, and their grids
    // change in steps. Calibrated on the first run's mean area a patch (which understates
    // the extent the parts shared its points at), the budget's runs made more points than
    // the first, or the same, and at 1,500 bytes none was within the limit (an error), at
    // 5,000 only the first run's 1,652 bytes were (33 %). Measured since: 1,119 and 4,278.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/shapes");
    let image = Image::load(format!("{root}/star.png")).unwrap();
    let masks = [Mask::load(format!("{root}/star_mask.png")).unwrap()];
    for limit in [1500, 5000] {
        let (made, r) = budgeted(&image, Objects::Masks(&masks), &Default::default(), limit)
            .unwrap_or_else(|e| panic!("{limit} bytes: {e}"));
        assert!(made.artwork.meshes.len() > 1, "the star is split");
        let size = bytes(&made.artwork);
        assert!(size <= limit, "{limit}: {size} bytes");
        assert!(
            size as f64 >= 0.7 * limit as f64,
            "{limit}: {size} bytes, {r:?}"
        );
    }
}

#[test]
fn objects_too_small_for_the_grid_stay_in_the_budget_runs() {
    // 36 squares of 5 × 5 px: each too small for the default 10×10 grid, so the first run
    // keeps them all at 1×1 (the grid a most, as `ogm vectorize` without `--grid` asks).
    // The later runs dropped every one as a speck (the grid's 20 × 20 px), and a limit
    // under the artwork's smallest size was answered with "the object is 36 separate
    // specks" rather than with that size.
    let mask = Mask::from_fn(120, 90, |x, y| x % 20 < 5 && y % 15 < 5);
    let masks = [mask];
    let mut options = VectorizeOptions::default();
    options.init.reduce_grid = true;
    let image = photo();
    let go = |limit: usize| budgeted(&image, Objects::Masks(&masks), &options, limit);
    // The first run's size by the stand-in measure: 4 points a square; it fills that
    // limit, so it is the run kept.
    let first = 40 + 13 * 36 * 4;
    let (made, _) = go(first).unwrap();
    assert_eq!(bytes(&made.artwork), first);
    match go(first - 100) {
        Err(MeshError::OverSize { smallest, limit }) => {
            assert_eq!((smallest, limit), (first, first - 100));
        }
        Err(e) => panic!("{e}"),
        Ok((m, _)) => panic!("{} bytes", bytes(&m.artwork)),
    }
}

#[test]
fn a_split_object_over_a_small_limit_is_kept_within_it_as_one_mesh() {
    // The star's parts need a patch each, so no run with it split comes under 130 bytes
    // (the smallest made, 157 bytes, is 9 points); it was an error ("the smallest artwork
    // made is …"). As one mesh it can.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/shapes");
    let image = Image::load(format!("{root}/star.png")).unwrap();
    let masks = [Mask::load(format!("{root}/star_mask.png")).unwrap()];
    let limit = 130;
    let (made, r) = budgeted(&image, Objects::Masks(&masks), &Default::default(), limit)
        .unwrap_or_else(|e| panic!("{e}"));
    let first = r.unsplit.unwrap_or_else(|| panic!("made unsplit: {r:?}"));
    assert!(first > 0 && r.chosen >= first, "{r:?}");
    assert!(r.runs[..first].iter().all(|x| x.size > limit), "{r:?}");
    assert_eq!(made.artwork.meshes.len(), 1, "one mesh");
    assert!(bytes(&made.artwork) <= limit, "{r:?}");
    assert_eq!(r.runs[r.chosen].size, bytes(&made.artwork));
    // Under even one mesh's smallest (4 points, 92 bytes): the error gives the smallest
    // size made over all the runs.
    match budgeted(&image, Objects::Masks(&masks), &Default::default(), 80) {
        Err(MeshError::OverSize { smallest, limit }) => {
            assert_eq!(limit, 80);
            assert!((92..=157).contains(&smallest), "{smallest}");
        }
        other => panic!("{:?}", other.map(|(_, r)| r)),
    }
    // With the split asked off, no fallback is reported.
    let mut whole = VectorizeOptions::default();
    whole.init.split = false;
    let (_, r) = budgeted(&image, Objects::Masks(&masks), &whole, limit).unwrap();
    assert_eq!(r.unsplit, None);
}
