//! Tests of the shape split: cuts, holes, seams and the rules that keep an object whole.

use super::*;
use ogm_raster::Connectivity;

/// A plus sign: arms `t` px thick through the centre of an `n × n` image.
fn plus(n: usize, t: usize) -> Mask {
    let (lo, hi) = ((n - t) / 2, (n + t) / 2);
    let margin = n / 10;
    Mask::from_fn(n, n, |x, y| {
        let inside = |v: usize| (margin..n - margin).contains(&v);
        ((lo..hi).contains(&x) && inside(y)) || ((lo..hi).contains(&y) && inside(x))
    })
}

fn disk(n: usize, r: f64) -> Mask {
    let c = n as f64 / 2.0;
    Mask::from_fn(n, n, |x, y| {
        DVec2::new(x as f64 + 0.5 - c, y as f64 + 0.5 - c).length() < r
    })
}

fn union(parts: &[Mask]) -> Mask {
    parts[1..].iter().fold(parts[0].clone(), |u, p| u.or(p))
}

/// The parts' Coons fold fractions weighted by their areas, each part checked to be one
/// 8-connected piece.
fn parts_fold(parts: &[Mask], options: &InitOptions) -> f64 {
    let area: usize = parts.iter().map(Mask::count).sum();
    parts
        .iter()
        .map(|p| {
            assert_eq!(
                p.components(Connectivity::Eight).len(),
                1,
                "a part in pieces"
            );
            coons_fold(p, options) * p.count() as f64
        })
        .sum::<f64>()
        / area as f64
}

/// The part masks `initial_parts` makes of `mask` with the default options (on a blank
/// image of its size: the split looks at the mask only).
fn split_masks(mask: &Mask) -> Vec<Mask> {
    split_masks_with(mask, &InitOptions::default())
}

/// [`split_masks`] with `options`.
fn split_masks_with(mask: &Mask, options: &InitOptions) -> Vec<Mask> {
    let image = Image::new(mask.width(), mask.height(), 3);
    initial_parts(&image, mask, &[], &Guides::default(), options)
        .expect("meshes")
        .into_iter()
        .map(|i| i.mask.expect("a mask"))
        .collect()
}

#[test]
fn folds_are_measured_once_per_shape_and_as_coons_fold_measures_them() {
    let options = InitOptions::default();
    let mask = plus(120, 30);
    let folds = Folds::default();
    let fold = folds.of(&mask, &options);
    assert_eq!(fold, coons_fold(&mask, &options));
    assert!(fold >= MIN_SPLIT_FOLD, "the plus folds: {fold}");
    // The same shape elsewhere in a larger frame is the same mask in its window: one entry.
    let moved = Mask::from_fn(160, 150, |x, y| {
        (x >= 17 && y >= 9) && mask.get_or_false(x as isize - 17, y as isize - 9)
    });
    assert_eq!(folds.of(&moved, &options), fold);
    let entries = |f: &Folds| f.0.lock().map(|m| m.len()).unwrap_or(0);
    assert_eq!(entries(&folds), 1);
    // Another shape is measured anew, and its value is coons_fold's.
    let round = disk(120, 40.0);
    assert_eq!(folds.of(&round, &options), coons_fold(&round, &options));
    assert_eq!(entries(&folds), 2);
    // The split with the cache makes the parts it makes without one.
    let parts = decompose(&mask, fold, &options, &folds);
    assert_eq!(parts, decompose(&mask, fold, &options, &Folds::default()));
}

#[test]
fn a_plus_sign_is_cut_into_parts_that_fold_less_and_cover_it() {
    let options = InitOptions::default();
    let mask = plus(120, 30);
    let fold = coons_fold(&mask, &options);
    assert!(fold >= MIN_SPLIT_FOLD, "the uncut plus folds: {fold}");
    let parts = decompose(&mask, fold, &options, &Folds::default());
    assert!(parts.len() >= 2, "{} parts", parts.len());
    assert_eq!(union(&parts), mask, "the parts' union is the object");
    assert!(parts.iter().all(|p| p.count() >= MIN_PART_AREA));
    let folded = parts_fold(&parts, &options);
    assert!(folded < fold / 4.0, "parts fold {folded}, whole {fold}");
    let area: usize = parts.iter().map(Mask::count).sum();
    // Overlaps stay within the seam's reach: the parts' areas add up to the object's
    // plus at most a strip of CUT_OVERLAP + 1.5 px along each cut (a cut across an arm
    // 30 px wide is at most its diagonal, 42.4 px, extended 2.5 px at both ends: 48 px).
    let strip = (parts.len() - 1) as f64 * (CUT_OVERLAP as f64 + 1.5) * 48.0;
    assert!(
        (area - mask.count()) as f64 <= strip,
        "overlap {} px",
        area - mask.count()
    );
}

#[test]
fn a_disk_is_kept_whole() {
    let image = Image::new(80, 80, 3);
    let mask = disk(80, 30.0);
    let parts = initial_parts(
        &image,
        &mask,
        &[],
        &Guides::default(),
        &InitOptions::default(),
    )
    .expect("a disk meshes");
    assert_eq!(parts.len(), 1);
    assert!(parts[0].part.is_none());
}

#[test]
fn no_split_when_turned_off_or_with_corners() {
    let image = Image::new(120, 120, 3);
    let mask = plus(120, 30);
    let off = InitOptions {
        split: false,
        ..InitOptions::default()
    };
    let kept = initial_parts(&image, &mask, &[], &Guides::default(), &off).expect("meshes");
    assert_eq!(kept.len(), 1);
    let corners = Guides {
        corners: Some(
            [(45.0, 12.0), (75.0, 12.0), (75.0, 108.0), (45.0, 108.0)]
                .map(|(x, y)| DVec2::new(x, y)),
        ),
        ..Guides::default()
    };
    let given =
        initial_parts(&image, &mask, &[], &corners, &InitOptions::default()).expect("meshes");
    assert_eq!(given.len(), 1, "the guides' corners are kept");
    let on = initial_parts(
        &image,
        &mask,
        &[],
        &Guides::default(),
        &InitOptions::default(),
    )
    .expect("meshes");
    assert!(on.len() >= 2);
    for (k, p) in on.iter().enumerate() {
        let part = p.part.as_ref().expect("a part");
        assert_eq!((part.index, part.parts), (k, on.len()));
        assert!(part.fold_before >= MIN_SPLIT_FOLD);
    }
}

#[test]
fn a_ring_is_cut_open_into_parts_without_holes() {
    let ring = disk(100, 40.0).minus(&disk(100, 20.0));
    let holes = large_holes(&ring);
    assert_eq!(holes.len(), 1);
    let parts = cut_holes(&ring, &holes).expect("the ring is cut");
    assert!(parts.len() >= 2);
    assert_eq!(union(&parts), ring);
    for p in &parts {
        assert!(p.holes().is_empty(), "a part keeps a hole");
    }
    // The whole object through `initial_parts`: no mesh paints the hole.
    let image = Image::new(100, 100, 3);
    let inits = initial_parts(
        &image,
        &ring,
        &[],
        &Guides::default(),
        &InitOptions::default(),
    )
    .expect("meshes");
    assert!(inits.len() >= 2);
    let hole = holes[0].to_frame();
    for i in &inits {
        let m = i.mask.as_ref().expect("a mask");
        assert!(m.and(&hole).is_empty(), "a part's mask covers the hole");
        assert!(
            !i.warnings
                .iter()
                .any(|w| matches!(w, InitWarning::HolesFilled { .. })),
            "the cut-open hole is reported as filled: {:?}",
            i.warnings
        );
    }
}

/// A mug seen from the side, `s` px a unit: a 160 × 220 body with a ring handle (radii
/// 32 and 55) on the right or, mirrored, on the left, anti-aliased as a photo's mask is
/// (a pixel is object where at least half its 4 × 4 subsamples are). Its hole, between
/// the handle and the body, is 2,261 px at `s = 1`.
fn mug(s: f64, left: bool) -> (Mask, Mask) {
    let n = (360.0 * s) as usize;
    let inside = |x: f64, y: f64| {
        let x = if left { 360.0 - x } else { x };
        let body = (x - 160.0).abs() < 80.0 && y > 80.0 && y < 300.0;
        let r = ((x - 250.0).powi(2) + (y - 190.0).powi(2)).sqrt();
        body || (r > 32.0 && r < 55.0 && x > 235.0)
    };
    let mask = Mask::from_fn(n, n, |x, y| {
        let hits = (0..16)
            .filter(|k| {
                let (i, j) = ((k % 4) as f64 + 0.5, (k / 4) as f64 + 0.5);
                inside((x as f64 + i / 4.0) / s, (y as f64 + j / 4.0) / s)
            })
            .count();
        hits >= 8
    });
    let body = Mask::from_fn(n, n, |x, y| {
        let (x, y) = ((x as f64 + 0.5) / s, (y as f64 + 0.5) / s);
        let x = if left { 360.0 - x } else { x };
        (x - 160.0).abs() < 79.0 && y > 81.0 && y < 299.0
    });
    (mask, body)
}

#[test]
fn a_mug_is_split_into_its_body_and_its_handle() {
    // With the handle on either side: on the left, a walk from the hole's deepest pixel
    // grazed its edge (one object pixel, then the hole again), and the hole was filled.
    for left in [false, true] {
        let (mask, body) = mug(1.0, left);
        let holes = large_holes(&mask);
        assert_eq!(holes.len(), 1);
        let masks = split_masks(&mask);
        // Cut one at a time, the handle came off the body and was cut again where the
        // hole was opened, and the body cut in two (5 parts); merged back, at most the
        // body, the handle and one stub of it.
        assert!(
            (2..=3).contains(&masks.len()),
            "left {left}: {} parts",
            masks.len()
        );
        assert!(union(&masks) == mask, "the parts' union is the object");
        for m in &masks {
            assert!(
                m.and(&holes[0].to_frame()).is_empty(),
                "a part covers the hole"
            );
            assert!(m.holes().is_empty(), "a part keeps a hole");
        }
        // The body is one mesh but for a sliver at the handle's roots.
        let (body_px, split_off) = (body.count(), body.minus(&masks[0]).count());
        assert!(
            split_off * 200 < body_px,
            "left {left}: {split_off} of the body's {body_px} px are not in the first part"
        );
    }
}

#[test]
fn a_walk_out_of_a_hole_goes_past_a_pixel_it_grazes() {
    // A 20 × 20 object (rows and columns 2..18) with a square hole (5..15) and a spur of
    // object from the hole's right wall along row 7 (columns 10..15) across the walk's way
    // up from the centre: the cut runs through the wall above the hole (rows 2..5), not
    // through the spur.
    let hole = Mask::from_fn(20, 20, |x, y| {
        (5..15).contains(&x) && (5..15).contains(&y) && !(y == 7 && x >= 10)
    });
    let object = Mask::from_fn(20, 20, |x, y| {
        (2..18).contains(&x) && (2..18).contains(&y) && !hole.get(x, y)
    });
    let found = large_holes(&object);
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].to_frame(), hole);
    let (entry, exit) = holes::ray_through(
        &object,
        &found[0],
        DVec2::new(10.5, 10.5),
        DVec2::new(0.0, -1.0),
    )
    .expect("the walk leaves the object");
    assert!(entry.y < 5.0 && entry.y > 4.0, "entry {entry}");
    assert!(exit.y < 2.0 && exit.y > 1.0, "exit {exit}");
}

#[test]
fn a_large_object_is_split_on_its_halved_mask_and_covered_exactly() {
    // 72,000 object pixels: over SPLIT_PIXELS, so the cuts are found on the mask halved
    // once and carried back.
    let mask = plus(450, 120);
    assert!(mask.count() > SPLIT_PIXELS);
    assert_eq!(coarse_steps(&mask, &[]), 1);
    assert_eq!(coarse_steps(&plus(120, 30), &[]), 0);
    let masks = split_masks(&mask);
    assert!(masks.len() >= 2, "{} parts", masks.len());
    assert!(union(&masks) == mask, "the parts' union is the object");
    let options = InitOptions::default();
    let whole = coons_fold(&mask, &options);
    let folded = parts_fold(&masks, &options);
    assert!(folded < whole / 4.0, "parts fold {folded}, whole {whole}");
}

#[test]
fn parts_carried_back_follow_the_coarse_seam_smoothly() {
    // A disk cut along a diagonal at half resolution: at full resolution the seam between
    // the parts (where the later part begins, row by row) follows the line within 1.5 px
    // (the coarse cells are 2 px; their staircase is within 1 px of the line).
    let full = disk(200, 90.0);
    let coarse = full.downsample();
    let side = |x: f64, y: f64| x + 0.5 * y < 75.0;
    let first = Mask::from_fn(100, 100, |x, y| {
        coarse.get(x, y) && side(x as f64 + 0.5, y as f64 + 0.5)
    });
    let second = coarse.minus(&first);
    let parts = refine_parts(&full, &[first, second], 1).expect("parts");
    assert_eq!(parts.len(), 2);
    assert!(union(&parts) == full);
    for y in 40..160 {
        // The line x + y/2 = 150 at full resolution (pixel centres).
        let line = 150.0 - 0.5 * (y as f64 + 0.5);
        let begins = (0..200)
            .find(|&x| parts[1].get(x, y))
            .expect("the later part");
        assert!(
            (begins as f64 + 0.5 - line).abs() <= 1.5,
            "row {y}: the later part begins at {begins}, the line is at {line:.1}"
        );
        // The earlier part reaches under it by CUT_OVERLAP px, no further.
        let ends = (0..200)
            .rev()
            .find(|&x| parts[0].get(x, y))
            .expect("the earlier part");
        assert!(
            ends as f64 + 0.5 <= line + CUT_OVERLAP as f64 + 1.0,
            "row {y}: {ends}"
        );
    }
}

#[test]
fn a_large_mug_is_split_on_its_halved_mask_without_painting_its_hole() {
    let (mask, body) = mug(1.5, false);
    assert_eq!(coarse_steps(&mask.fill_holes(), &large_holes(&mask)), 1);
    let holes = large_holes(&mask);
    let masks = split_masks(&mask);
    assert!((2..=3).contains(&masks.len()), "{} parts", masks.len());
    assert!(union(&masks) == mask, "the parts' union is the object");
    for m in &masks {
        assert!(
            m.fill_holes().and(&holes[0].to_frame()).is_empty(),
            "a part covers the hole or encloses it"
        );
        assert_eq!(m.components(Connectivity::Eight).len(), 1);
    }
    let split_off = body.minus(&masks[0]).count();
    assert!(
        split_off * 200 < body.count(),
        "{split_off} px of the body elsewhere"
    );
}

#[test]
fn a_hole_halved_in_its_window_is_the_frame_mask_halved() {
    // Holes at even and odd offsets, of even and odd sizes (one with an object pixel in
    // it), in an odd-sized frame: the windowed halving is the whole frame's, bit for bit.
    let (w, h) = (41, 29);
    let object = Mask::from_fn(w, h, |x, y| {
        let in_hole = |x0: usize, y0: usize, x1: usize, y1: usize| {
            (x0..x1).contains(&x) && (y0..y1).contains(&y)
        };
        (1..w - 1).contains(&x)
            && (1..h).contains(&y)
            && !in_hole(3, 3, 12, 12)
            && !in_hole(16, 4, 27, 11)
            && !(in_hole(30, 13, 39, 27) && (x, y) != (35, 20))
    });
    let holes = large_holes(&object);
    assert_eq!(holes.len(), 3);
    for hole in &holes {
        let mut frame = hole.to_frame();
        let mut halved = hole.clone();
        for _ in 0..3 {
            frame = frame.downsample();
            halved = halved.downsample();
            assert_eq!(halved.to_frame(), frame, "hole at {:?}", hole.rect);
        }
    }
}

#[test]
fn a_seam_is_every_object_pixel_within_reach_of_a_segment() {
    // Against the rule pixel by pixel: segments inside, across the edges of and wholly
    // outside the frame, diagonal, degenerate (a point), on a ragged object.
    let (w, h) = (37, 23);
    let mask = Mask::from_fn(w, h, |x, y| (x * 7 + y * 3) % 11 != 0);
    let segments = [
        (DVec2::new(3.2, 4.7), DVec2::new(30.1, 19.4)),
        (DVec2::new(-5.0, 11.3), DVec2::new(8.0, 11.3)),
        (DVec2::new(36.6, -2.0), DVec2::new(36.6, 30.0)),
        (DVec2::new(50.0, 50.0), DVec2::new(60.0, 55.0)),
        (DVec2::new(12.5, 2.25), DVec2::new(12.5, 2.25)),
    ];
    let seam = cuts::seam_mask(&mask, &segments);
    for y in 0..h {
        for x in 0..w {
            let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            let near = segments.iter().any(|&(a, b)| {
                let t = ((c - a).dot(b - a) / (b - a).length_squared().max(1e-300)).clamp(0.0, 1.0);
                c.distance(a + (b - a) * t) <= 0.75
            });
            assert_eq!(seam.get(x, y), mask.get(x, y) && near, "({x}, {y})");
        }
    }
    assert!(seam.count() > 40);
}

#[test]
fn a_backdrop_around_a_bay_with_a_narrow_mouth_is_split_without_painting_the_bay() {
    // A backdrop: the whole 240 × 160 frame but a disk (radius 45) joined to the bottom
    // edge by a channel 1 px wide, as a thresholded photo leaves around an object that
    // touches the frame at a pixel. Its single Coons patch folds over the disk; a cut
    // across the top leaves two sides 2 px apart at the mouth, under the seam's reach.
    let (w, h) = (240, 160);
    let bay = Mask::from_fn(w, h, |x, y| {
        let d = DVec2::new(x as f64 + 0.5 - 120.0, y as f64 + 0.5 - 80.0).length();
        d < 45.0 || (x == 120 && y >= 80)
    });
    let backdrop = bay.inverted();
    assert_eq!(backdrop.components(Connectivity::Eight).len(), 1);
    assert!(large_holes(&backdrop).is_empty(), "the bay is not a hole");
    let options = InitOptions::default();
    let whole = coons_fold(&backdrop, &options);
    assert!(
        whole >= MIN_SPLIT_FOLD,
        "the backdrop's Coons patch folds: {whole}"
    );
    let masks = split_masks(&backdrop);
    assert!(masks.len() >= 2, "{} parts", masks.len());
    assert_eq!(union(&masks), backdrop, "the parts' union is the backdrop");
    for m in &masks {
        assert!(
            m.fill_holes().and(&bay).is_empty(),
            "a part encloses the bay"
        );
    }
    let folded = parts_fold(&masks, &options);
    assert!(folded < whole / 4.0, "parts fold {folded}, whole {whole}");
}

#[test]
fn a_cut_leaves_a_lobe_joined_by_a_diagonal_pixel_with_its_side() {
    // A 40 × 20 body and a 10 × 10 lobe below its right end that touches it at one corner
    // only (pixels (39, 19) and (40, 20)), cut down column 20: two sides, the lobe with the
    // right one (as 4-connected pieces the lobe was a third side and the cut was refused).
    let mask = Mask::from_fn(50, 30, |x, y| (x < 40 && y < 20) || (x >= 40 && y >= 20));
    assert_eq!(mask.components(Connectivity::Eight).len(), 1);
    let seam = seam_mask(&mask, &[(DVec2::new(20.5, -3.0), DVec2::new(20.5, 23.0))]);
    let parts = separate(&mask, &seam).expect("the cut separates the body");
    assert_eq!(parts.len(), 2, "{} sides", parts.len());
    assert_eq!(union(&parts), mask);
    assert!(
        parts.iter().any(|p| p.get(45, 25) && p.get(30, 10)),
        "the lobe left its side"
    );
}

#[test]
fn a_mask_of_noise_is_cut_into_no_more_than_the_most_parts() {
    // Half the pixels of a 256 × 256 frame, at random (a fixed LCG): one 8-connected
    // object with hundreds of holes, dozens of them over MIN_PART_AREA. Cutting them all
    // open gave hundreds of parts; the split keeps to MAX_PARTS (here: the object whole,
    // its holes filled, since the filled frame does not fold).
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut random = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 33) & 1 == 1
    };
    let noise = Mask::from_fn(256, 256, |_, _| random());
    let comps = noise.components(Connectivity::Eight);
    let object = comps.mask(comps.largest().expect("an object").label);
    assert!(
        large_holes(&object).len() > MAX_PARTS,
        "the noise has few large holes"
    );
    let masks = split_masks(&object);
    assert!(masks.len() <= MAX_PARTS, "{} parts", masks.len());
    assert_eq!(masks.len(), 1, "the filled frame does not fold: one mesh");
    assert_eq!(masks[0], object.fill_holes(), "its holes filled");
}

#[test]
fn an_outline_a_pixel_wide_is_refused_as_too_thin() {
    // A mask drawn as an outline: a square's edge 1 px wide round a 58 × 58 hole. Filled,
    // it is thick; cut open, its parts would be lines a pixel wide.
    let outline = Mask::from_fn(80, 80, |x, y| {
        let on = |v: usize| v == 10 || v == 69;
        let within = |v: usize| (10..70).contains(&v);
        (on(x) && within(y)) || (on(y) && within(x))
    });
    assert_eq!(large_holes(&outline).len(), 1);
    let image = Image::new(80, 80, 3);
    let Err(err) = initial_parts(
        &image,
        &outline,
        &[],
        &Guides::default(),
        &InitOptions::default(),
    ) else {
        panic!("an outline is refused");
    };
    assert!(err.to_string().contains("too thin"), "{err}");
}

#[test]
fn a_part_whose_reach_would_fold_it_is_meshed_without_its_reach() {
    // A backdrop: the whole 320 × 240 frame but an 80 × 60 rectangle turned by 0.4 rad.
    // The hole is cut open along its long axis and the top part's 3 px reach under the
    // bottom one ends in steps at the hole's corners, which became patch corners: its
    // Coons patch folded over 13.6 % and its mesh painted 44 % of the hole.
    let (w, h) = (320, 240);
    let (c, s) = (0.4f64.cos(), 0.4f64.sin());
    let hole = Mask::from_fn(w, h, |x, y| {
        let (dx, dy) = (x as f64 - 100.0, y as f64 - 120.0);
        (dx * c + dy * s).abs() < 40.0 && (dy * c - dx * s).abs() < 30.0
    });
    let backdrop = hole.inverted();
    let image = Image::new(w, h, 3);
    let options = InitOptions::default();
    let parts =
        initial_parts(&image, &backdrop, &[], &Guides::default(), &options).expect("meshes");
    assert!(parts.len() >= 2, "{} parts", parts.len());
    for p in &parts {
        let part = p.part.as_ref().expect("a part");
        assert!(
            part.fold_after < MIN_SPLIT_FOLD,
            "part {} of {} folds over {:.3}",
            part.index + 1,
            part.parts,
            part.fold_after
        );
    }
    // The parts' initial meshes leave the hole unpainted, 2 px and more inside it (with the
    // reach, the top part's mesh painted 2,078 of those 4,441 px).
    let meshes: Vec<_> = parts.iter().map(|p| p.object.mesh.clone()).collect();
    let render = crate::render::render(&meshes, &crate::RenderOptions::at_scale(w, h, 1.0))
        .expect("a render");
    let inside = hole.distance_to_background();
    let painted = (0..w * h)
        .filter(|&i| inside[i] >= 2.0 && render.data()[i * 4 + 3] > 0.5)
        .count();
    assert!(painted < 40, "the meshes paint {painted} px of the hole");
}

#[test]
fn the_last_cuts_go_to_the_part_that_folds_most() {
    // A 160 × 120 block with a shallow bay in its top (its Coons patch folds a little) and,
    // through a 16 px neck, a 72 × 72 U whose slot folds its patch: with two cuts, the
    // first (the neck) leaves the block painted first and the U second. Depth first, the
    // second cut goes to the block and the U keeps its fold; most folded first, to the U.
    let (w, h) = (330, 160);
    let mask = Mask::from_fn(w, h, |x, y| {
        let (x, y) = (x as f64 + 0.5, y as f64 + 0.5);
        let bay = DVec2::new(x - 90.0, y - 10.0).length() < 28.0;
        let block = (10.0..170.0).contains(&x) && (20.0..140.0).contains(&y) && !bay;
        let neck = (170.0..200.0).contains(&x) && (72.0..88.0).contains(&y);
        let u = (200.0..272.0).contains(&x) && (44.0..116.0).contains(&y);
        let slot = (224.0..248.0).contains(&x) && y < 100.0;
        block || neck || (u && !slot)
    });
    let options = |most_folded: bool| InitOptions {
        max_parts: 3,
        cut_most_folded_first: most_folded,
        ..InitOptions::default()
    };
    let folds_of = |o: &InitOptions| {
        let parts = split_masks_with(&mask, o);
        let worst = parts
            .iter()
            .map(|p| coons_fold(p, o))
            .fold(0.0f64, f64::max);
        (parts.len(), worst, parts_fold(&parts, o))
    };
    let (n_depth, worst_depth, mean_depth) = folds_of(&options(false));
    let (n_most, worst_most, mean_most) = folds_of(&options(true));
    assert!(
        worst_depth >= MIN_SPLIT_FOLD,
        "depth first leaves a fold: {worst_depth}"
    );
    assert!(
        worst_most < worst_depth,
        "{n_most} parts folding up to {worst_most}, depth first {n_depth} up to {worst_depth}"
    );
    assert!(mean_most < mean_depth, "{mean_most} against {mean_depth}");
}

#[test]
fn a_notch_at_a_corner_is_cut_by_the_looser_ratio() {
    // The frame but a quarter disk at its corner (a backdrop behind an object in the
    // photo's corner): its Coons patch folds over the notch, and every chord from the
    // notch is long beside the arc it cuts off (the best about 0.7 of it), so no cut is
    // within the short-cut rule's ratio; the whole object's first cut may take one within
    // `MAX_FALLBACK_CUT_RATIO`. (Measured on the bundled photo with the frame but a disk
    // of 150 px at the corner: one mesh folding over 4.2 % that painted 2,694 px of the
    // notch, now two that paint none of it.)
    let (w, h) = (300, 200);
    let mask = Mask::from_fn(w, h, |x, y| {
        DVec2::new(x as f64 + 0.5 - w as f64, y as f64 + 0.5 - h as f64).length() > 75.0
    });
    let options = InitOptions::default();
    let pts = outline(&mask, &options).expect("an outline");
    assert!(candidate_cuts(&pts, &mask, false).is_empty());
    assert!(!candidate_cuts(&pts, &mask, true).is_empty());
    let whole = coons_fold(&mask, &options);
    assert!(whole >= MIN_SPLIT_FOLD, "the whole folds {whole}");
    let parts = split_masks(&mask);
    assert!(parts.len() >= 2, "{} parts", parts.len());
    assert!(union(&parts) == mask);
    let folded = parts_fold(&parts, &options);
    assert!(folded < whole / 4.0, "parts fold {folded}, whole {whole}");
}
