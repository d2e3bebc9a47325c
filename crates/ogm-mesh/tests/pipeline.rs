//! The library pipeline on ordinary and awkward inputs: uniform and nearly uniform images,
//! grey images, masks with specks, alpha channels.

use std::ops::ControlFlow;

use ogm_mesh::pipeline::{vectorize, Objects, Vectorization, VectorizeOptions};
use ogm_mesh::raster::{Image, Mask};
use ogm_mesh::{Guides, InitWarning, MeshError};

fn run(
    image: &Image,
    objects: Objects<'_>,
    options: &VectorizeOptions,
) -> Result<Vectorization, MeshError> {
    vectorize(image, objects, &Guides::default(), options, |_| {
        ControlFlow::Continue(())
    })
}

fn uniform(w: usize, h: usize, c: usize, v: f32) -> Image {
    let mut img = Image::new(w, h, c);
    img.data_mut().fill(v);
    img
}

/// PSNR of the artwork on its objects.
fn psnr(image: &Image, v: &Vectorization) -> f64 {
    let rendered = v.artwork.render_at_scale(1.0).unwrap();
    v.metrics(image, &rendered).unwrap().psnr
}

#[test]
fn uniform_images_vectorize_exactly() {
    // A flat image has a zero gradient everywhere: the fit's start must still be valid.
    for (c, v) in [(3, 0.0), (3, 1.0), (3, 0.5), (1, 0.0), (1, 0.25)] {
        let image = uniform(600, 400, c, v);
        let done = run(&image, Objects::Auto, &VectorizeOptions::default())
            .unwrap_or_else(|e| panic!("{c} channels at {v}: {e}"));
        assert_eq!(done.artwork.meshes.len(), 1);
        let p = psnr(&image, &done);
        assert!(p > 60.0, "{c} channels at {v}: {p} dB");
    }
}

#[test]
fn a_nearly_uniform_image_vectorizes() {
    let mut image = uniform(300, 200, 3, 0.0);
    image.pixel_mut(150, 100)[0] = 1.0 / 255.0;
    let done = run(&image, Objects::Auto, &VectorizeOptions::default()).unwrap();
    assert!(psnr(&image, &done) > 50.0);
}

/// A two-object scene: a diagonal ramp with two disjoint rectangles as masks.
fn two_objects() -> (Image, Vec<Mask>) {
    let (w, h) = (160, 100);
    let mut image = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let t = (x + y) as f32 / (w + h) as f32;
            image
                .pixel_mut(x, y)
                .copy_from_slice(&[t, 1.0 - t, 0.5 * t]);
        }
    }
    let rect = |x0: usize, x1: usize, y0: usize, y1: usize| {
        let mut m = Mask::filled(w, h, false);
        for y in y0..y1 {
            for x in x0..x1 {
                m.set(x, y, true);
            }
        }
        m
    };
    (image, vec![rect(8, 70, 10, 90), rect(90, 150, 20, 80)])
}

#[test]
fn several_objects_fit_the_same_whatever_the_thread_count() {
    let (image, masks) = two_objects();
    let mut options = VectorizeOptions::default();
    options.init.cols = 4;
    options.init.rows = 4;
    let run_on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run(&image, Objects::Masks(&masks), &options).unwrap())
    };
    let one = run_on(1);
    assert_eq!(one.artwork.meshes.len(), 2);
    assert_eq!(one.objects.len(), 2);
    assert!(one
        .objects
        .iter()
        .all(|o| o.iterations > 0 && o.grid == (4, 4)));
    assert_eq!(one.artwork, run_on(2).artwork, "1 and 2 threads");
    assert_eq!(one.artwork, run_on(3).artwork, "1 and 3 threads");
}

#[test]
fn options_are_checked_before_any_work() {
    let image = uniform(40, 30, 3, 0.5);
    let mut options = VectorizeOptions::default();
    options.fit.lambda = f64::NAN;
    let err = run(&image, Objects::Auto, &options).unwrap_err();
    assert!(
        matches!(
            err,
            MeshError::InvalidOption {
                name: "fit.lambda",
                ..
            }
        ),
        "{err}"
    );
    let mut options = VectorizeOptions::default();
    options.init.cols = 0;
    let err = run(&image, Objects::Auto, &options).unwrap_err();
    assert!(
        matches!(
            err,
            MeshError::InvalidOption {
                name: "init.cols",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn an_opaque_alpha_channel_is_the_frame_and_a_transparent_one_an_error() {
    let opaque = uniform(40, 30, 4, 1.0);
    let mut options = VectorizeOptions::default();
    options.init.cols = 2;
    options.init.rows = 2;
    let done = run(&opaque, Objects::Auto, &options).unwrap();
    assert!(done.coverage.is_none(), "the whole frame, no traced mask");
    let mut clear = uniform(40, 30, 4, 1.0);
    for px in clear.data_mut().chunks_exact_mut(4) {
        px[3] = 0.0;
    }
    let err = run(&clear, Objects::Auto, &options).unwrap_err();
    assert!(err.to_string().contains("fully transparent"), "{err}");
}

#[test]
fn transparent_specks_do_not_cut_an_object_out_but_a_transparent_background_does() {
    use ogm_mesh::pipeline::alpha_cutout;
    let options = VectorizeOptions::default();
    // A screenshot with rounded corners: 3 px of each corner transparent.
    let (w, h) = (120, 90);
    let mut rounded = uniform(w, h, 4, 0.6);
    for (x, y) in [(0, 0), (1, 0), (0, 1)] {
        for (cx, cy) in [
            (x, y),
            (w - 1 - x, y),
            (x, h - 1 - y),
            (w - 1 - x, h - 1 - y),
        ] {
            rounded.pixel_mut(cx, cy)[3] = 0.2;
        }
    }
    assert_eq!(alpha_cutout(&rounded), None);
    let done = run(&rounded, Objects::Auto, &options).unwrap();
    assert!(done.coverage.is_none(), "the whole frame, no traced mask");
    // A cut-out: a disk on a transparent background.
    let inside = disk(w, h, (60.0, 45.0), 30.0);
    let mut cutout = uniform(w, h, 4, 0.6);
    for y in 0..h {
        for x in 0..w {
            if !inside.get_or_false(x as isize, y as isize) {
                cutout.pixel_mut(x, y)[3] = 0.0;
            }
        }
    }
    assert_eq!(alpha_cutout(&cutout), Some(inside));
    assert!(run(&cutout, Objects::Auto, &options)
        .unwrap()
        .coverage
        .is_some());
    // A 16x16 icon: its transparent corners (6 px each) are more than 1 % of it.
    let mut icon = uniform(16, 16, 4, 0.6);
    for (x, y) in [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (0, 2)] {
        for (cx, cy) in [(x, y), (15 - x, y), (x, 15 - y), (15 - x, 15 - y)] {
            icon.pixel_mut(cx, cy)[3] = 0.0;
        }
    }
    assert!(alpha_cutout(&icon).is_some());
    // The rule does not depend on the options: corners of 21 px are specks (under 1 % of
    // the image, 108 px) for a 2x2 grid too, whose own speck area is 16 px.
    let mut rounder = uniform(w, h, 4, 0.6);
    for y in 0..h {
        for x in 0..w {
            if x.min(w - 1 - x) + y.min(h - 1 - y) < 6 {
                rounder.pixel_mut(x, y)[3] = 0.0;
            }
        }
    }
    let mut coarse = VectorizeOptions::default();
    coarse.init.cols = 2;
    coarse.init.rows = 2;
    assert!(coarse.init.speck_area() < 21);
    assert_eq!(alpha_cutout(&rounder), None);
    let done = run(&rounder, Objects::Auto, &coarse).unwrap();
    assert!(done.coverage.is_none(), "the whole frame");
}

/// A disk of radius `r` at `c` on a `w × h` canvas.
fn disk(w: usize, h: usize, c: (f64, f64), r: f64) -> Mask {
    Mask::from_fn(w, h, |x, y| {
        (x as f64 + 0.5 - c.0).hypot(y as f64 + 0.5 - c.1) < r
    })
}

#[test]
fn specks_in_a_mask_are_dropped_with_a_warning() {
    // A segmentation's mask: the object and a stray part of 24 px (6×4), which no 10x10
    // grid of 2-px patches fits in.
    let (w, h) = (200, 150);
    let image = uniform(w, h, 3, 0.4);
    let speck = Mask::from_fn(w, h, |x, y| {
        (180..186).contains(&x) && (10..14).contains(&y)
    });
    let mask = disk(w, h, (90.0, 80.0), 50.0).or(&speck);
    let done = run(
        &image,
        Objects::Masks(&[mask]),
        &VectorizeOptions::default(),
    )
    .unwrap();
    assert_eq!(done.artwork.meshes.len(), 1, "the speck gets no mesh");
    let w0 = &done.objects[0].warnings;
    assert!(
        w0.iter().any(|w| matches!(
            w,
            InitWarning::SmallPartsDropped {
                parts: 1,
                largest: 24,
                threshold: 400,
                ..
            }
        )),
        "{w0:?}"
    );
    let text = w0
        .iter()
        .map(|w| w.to_string())
        .collect::<Vec<_>>()
        .join("; ");
    assert!(
        text.contains("mask 1: dropped 1 part(s)") && text.contains("24 px"),
        "{text}"
    );
}

#[test]
fn a_stray_label_pixel_is_dropped_and_named_by_its_label() {
    let (w, h) = (200, 150);
    let image = uniform(w, h, 3, 0.4);
    let mut labels = Image::new(w, h, 1);
    let body = disk(w, h, (100.0, 75.0), 60.0);
    for y in 0..h {
        for x in 0..w {
            if body.get(x, y) {
                labels.pixel_mut(x, y)[0] = 5.0 / 255.0;
            }
        }
    }
    // A flat 3x3 speck of label 3 is dropped and named; a lone pixel of label 4 is no flat
    // area (a blended edge's colour) and goes to the label around it, unsaid.
    for y in 2..5 {
        for x in 2..5 {
            labels.pixel_mut(x, y)[0] = 3.0 / 255.0;
        }
    }
    labels.pixel_mut(190, 140)[0] = 4.0 / 255.0;
    let done = run(
        &image,
        Objects::Labels(&labels),
        &VectorizeOptions::default(),
    )
    .unwrap();
    assert_eq!(done.artwork.meshes.len(), 1);
    let text: Vec<String> = done.objects[0]
        .warnings
        .iter()
        .map(|w| w.to_string())
        .collect();
    assert!(
        text.iter()
            .any(|t| t.starts_with("label 3: dropped 1 part(s)")),
        "{text:?}"
    );
    assert!(!text.iter().any(|t| t.contains("label 4")), "{text:?}");
}

#[test]
fn a_split_star_leaves_no_hole_between_its_parts() {
    // A 10-point star is split into parts, one mesh each; where cuts meet the parts'
    // outlines round their corners, and holes showed there (10 transparent pixels more than
    // 3 px inside a star cut from the bundled photo). Each part now reaches 3 px under the
    // parts painted after it.
    let (w, h) = (200, 200);
    let mut image = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let t = (x + y) as f32 / (w + h) as f32;
            image.pixel_mut(x, y).copy_from_slice(&[
                t,
                1.0 - t,
                0.5 + 0.3 * (x as f32 * 0.05).sin(),
            ]);
        }
    }
    let star: Vec<(f64, f64)> = (0..20)
        .map(|k| {
            let a = std::f64::consts::PI * k as f64 / 10.0;
            let r = if k % 2 == 0 { 90.0 } else { 38.0 };
            (100.0 + r * a.sin(), 100.0 - r * a.cos())
        })
        .collect();
    let inside = |x: f64, y: f64| {
        // Even–odd crossings of the star polygon.
        let mut c = false;
        for i in 0..star.len() {
            let (a, b) = (star[i], star[(i + 1) % star.len()]);
            if (a.1 > y) != (b.1 > y) && x < a.0 + (y - a.1) * (b.0 - a.0) / (b.1 - a.1) {
                c = !c;
            }
        }
        c
    };
    let mask = Mask::from_fn(w, h, |x, y| inside(x as f64 + 0.5, y as f64 + 0.5));
    let done = run(
        &image,
        Objects::Masks(std::slice::from_ref(&mask)),
        &VectorizeOptions::default(),
    )
    .unwrap();
    assert!(done.artwork.meshes.len() >= 2, "the star is split");
    let rendered = done.artwork.render_at_scale(1.0).unwrap();
    let deep = mask.erode(3.0);
    // (A pixel or two where three parts meet may stay a little translucent; with no reach
    // this star has one at alpha 0.25, and the star of the photo fully transparent ones.)
    let holes = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| deep.get(x, y) && rendered.pixel(x, y)[3] < 0.5)
        .count();
    assert_eq!(holes, 0, "pixels inside the star left (mostly) unpainted");
}

#[test]
fn labels_that_tile_the_frame_leave_no_seam() {
    // Ten labels tiling a 90x60 frame, borders straight and slanted, meeting in
    // T-junctions: each mesh reaches 2 px under the labels painted after it, so the render
    // is opaque inside the frame (the meshes only meeting left every border pixel partly
    // transparent, alpha 246-254, and holes where the outlines' rounded corners meet; 1 px
    // left 63 such pixels here).
    let (w, h) = (90, 60);
    let mut image = Image::new(w, h, 3);
    let mut labels = Image::new(w, h, 1);
    for y in 0..h {
        for x in 0..w {
            let band = (x + y / 3) / 24;
            let l = 1 + band + 4 * usize::from(y >= 30);
            labels.pixel_mut(x, y)[0] = (10 * l) as f32 / 255.0;
            let t = l as f32 / 8.0;
            image
                .pixel_mut(x, y)
                .copy_from_slice(&[t, 1.0 - t, 0.3 + 0.004 * x as f32]);
        }
    }
    let mut options = VectorizeOptions::default();
    (options.init.cols, options.init.rows) = (2, 2);
    let done = run(&image, Objects::Labels(&labels), &options).unwrap();
    assert_eq!(done.artwork.meshes.len(), 10);
    let rendered = done.artwork.render_at_scale(1.0).unwrap();
    // (Within 2 px of the frame's edge the outlines' smoothing rounds the labels' corners
    // where a border meets the edge; a mesh over the frame is not asked for.)
    let seams = (3..h - 3)
        .flat_map(|y| (3..w - 3).map(move |x| (x, y)))
        .filter(|&(x, y)| rendered.pixel(x, y)[3] < 1.0)
        .count();
    assert_eq!(seams, 0, "pixels inside the frame not painted opaque");
}

#[test]
fn labels_are_fitted_in_their_boxes_and_a_photo_as_labels_is_refused() {
    // Two labelled disks, colour-coded: the same meshes as the same disks given as masks.
    let (w, h) = (200, 150);
    let mut image = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let t = (x + y) as f32 / (w + h) as f32;
            image
                .pixel_mut(x, y)
                .copy_from_slice(&[t, 0.6 - 0.4 * t, 0.3]);
        }
    }
    let a = disk(w, h, (50.0, 50.0), 30.0);
    let b = disk(w, h, (140.0, 90.0), 35.0);
    let mut labels = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let p = labels.pixel_mut(x, y);
            if a.get(x, y) {
                p.copy_from_slice(&[1.0, 0.0, 0.0]);
            } else if b.get(x, y) {
                p.copy_from_slice(&[0.0, 0.0, 1.0]);
            }
        }
    }
    let mut options = VectorizeOptions::default();
    options.init.cols = 4;
    options.init.rows = 4;
    let by_labels = run(&image, Objects::Labels(&labels), &options).unwrap();
    // Label order: blue 0x0000ff before red 0xff0000.
    let by_masks = run(&image, Objects::Masks(&[b, a]), &options).unwrap();
    assert_eq!(by_labels.artwork, by_masks.artwork);
    // A photo given as a label image: 500 colours, each scattered over the frame, so their
    // boxes add up to about 500 frames.
    let mut photo = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let k = (x * 7919 + y * 104_729) % 500;
            let (r, g) = ((k % 25) as f32 / 24.0, (k / 25) as f32 / 19.0);
            photo.pixel_mut(x, y).copy_from_slice(&[r, g, 0.25]);
        }
    }
    let err = run(&image, Objects::Labels(&photo), &options).unwrap_err();
    assert!(
        matches!(err, MeshError::Object(_)) && err.to_string().contains("500 labels spread"),
        "{err}"
    );
}

#[test]
fn an_object_too_small_for_the_grid_says_so() {
    let image = uniform(200, 150, 3, 0.4);
    let tiny = disk(200, 150, (50.0, 50.0), 6.0);
    let err = run(
        &image,
        Objects::Masks(&[tiny]),
        &VectorizeOptions::default(),
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("a 10x10 grid") && text.contains("coarser grid"),
        "{text}"
    );
    let mut coarse = VectorizeOptions::default();
    coarse.init.cols = 2;
    coarse.init.rows = 2;
    let tiny = disk(200, 150, (50.0, 50.0), 6.0);
    assert!(run(&image, Objects::Masks(&[tiny]), &coarse).is_ok());
}

#[test]
fn an_empty_mask_is_named() {
    let image = uniform(60, 40, 3, 0.4);
    let masks = [
        disk(60, 40, (20.0, 20.0), 15.0),
        Mask::filled(60, 40, false),
    ];
    let err = run(&image, Objects::Masks(&masks), &VectorizeOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            MeshError::EmptyMask {
                mask: ogm_mesh::ObjectSource::Mask(1)
            }
        ),
        "{err}"
    );
    assert_eq!(err.to_string(), "mask 2 is empty");
}

#[test]
fn adaptive_refinement_spends_points_where_the_image_needs_them() {
    use ogm_mesh::pipeline::{AdaptiveOptions, StopReason};
    // A smooth ramp with a sharp-edged disk in the left third: the detail is there.
    let (w, h) = (180, 90);
    let mut image = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let t = x as f32 / w as f32;
            let inside = (x as f32 - 30.0).hypot(y as f32 - 45.0) < 18.0;
            let v = if inside {
                [0.9, 0.2, 0.1]
            } else {
                [0.2 + 0.5 * t, 0.4, 0.6 - 0.3 * t]
            };
            image.pixel_mut(x, y).copy_from_slice(&v);
        }
    }
    let mut options = VectorizeOptions::default();
    (options.init.cols, options.init.rows) = (3, 3);
    let plain = run(&image, Objects::Auto, &options).unwrap();
    options.adaptive = Some(AdaptiveOptions {
        max_points: Some(60),
        ..AdaptiveOptions::DEFAULT
    });
    let done = run(&image, Objects::Auto, &options).unwrap();
    let report = done.objects[0].adaptive.clone().unwrap();
    let mesh = &done.artwork.meshes[0];
    assert!(mesh.points().len() <= 60, "{} points", mesh.points().len());
    assert_eq!(report.stop, StopReason::MaxPoints, "{report:?}");
    assert!(
        report.steps > 0 && report.psnr.1 > report.psnr.0 + 1.0,
        "{report:?}"
    );
    assert!(psnr(&image, &done) > psnr(&image, &plain) + 1.0);
    // The disk's third of the width holds more of the columns than the other two thirds
    // (an even grid gives it half as many).
    let xs: Vec<f64> = (0..=mesh.cols())
        .map(|i| mesh.point(i, mesh.rows() / 2).pos.x)
        .collect();
    let left = xs.iter().filter(|&&x| x < 60.0).count();
    let right = xs.iter().filter(|&&x| x >= 60.0).count();
    assert!(left > right, "columns at {xs:?}");
    // The same bytes on a second run.
    assert_eq!(
        run(&image, Objects::Auto, &options).unwrap().artwork,
        done.artwork
    );
}

#[test]
fn a_grid_from_the_object_size() {
    let mut options = VectorizeOptions::default();
    options.init.patch_extent = Some(150.0);
    options.fit.iterations = 0;
    // The frame: 600/150 = 4 columns, 400/150 ≈ 2.7 rows.
    let frame = run(&uniform(600, 400, 3, 0.5), Objects::Auto, &options).unwrap();
    assert_eq!(frame.objects[0].grid, (4, 3));
    // A small object gets a small grid, a thin one stays within 2-px patches.
    let image = uniform(200, 150, 3, 0.4);
    let small = run(
        &image,
        Objects::Masks(&[disk(200, 150, (50.0, 50.0), 12.0)]),
        &options,
    );
    assert_eq!(small.unwrap().objects[0].grid, (1, 1));
    options.init.patch_extent = Some(10.0);
    let big = run(
        &image,
        Objects::Masks(&[disk(200, 150, (100.0, 75.0), 60.0)]),
        &options,
    );
    let (c, r) = big.unwrap().objects[0].grid;
    assert!((6..=12).contains(&c) && (6..=12).contains(&r), "{c}x{r}");
}

#[test]
fn one_of_several_objects_too_small_for_the_grid_gets_a_coarser_one() {
    // A disk, and a bar of 120 × 8 px: above the speck size, but its short sides cannot
    // carry 10 rows of 2-px patches.
    let (w, h) = (200, 150);
    let image = uniform(w, h, 3, 0.4);
    let bar = Mask::from_fn(w, h, |x, y| {
        (40..160).contains(&x) && (130..138).contains(&y)
    });
    let mask = disk(w, h, (100.0, 60.0), 50.0).or(&bar);
    let done = run(
        &image,
        Objects::Masks(&[mask]),
        &VectorizeOptions::default(),
    )
    .unwrap();
    assert_eq!(done.objects.len(), 2);
    assert_eq!(done.objects[0].grid, (10, 10));
    let (c, r) = done.objects[1].grid;
    assert!(r < 10 && c <= 10, "{c}x{r}");
    assert!(
        done.objects[1]
            .warnings
            .iter()
            .any(|w| matches!(w, InitWarning::GridReduced { from: (10, 10), .. })),
        "{:?}",
        done.objects[1].warnings
    );
}

#[test]
fn the_parts_of_a_split_object_share_their_target_and_fit_as_alone() {
    // A plus sign with a long bar and a thin one, shaded, on a dark ground: its one Coons
    // patch folds, so it is split. The parts share one foreground estimate and one pyramid
    // in `vectorize`, and must come out as `fit_initial` makes each of them alone, with its
    // own estimate and pyramid (a pyramid of more levels than a mesh wants: the unit test
    // `a_shared_pyramid_with_more_levels_fits_as_one_of_its_own`).
    let (w, h) = (320, 256);
    let inside = |x: usize, y: usize| {
        (150..172).contains(&x) && (10..246).contains(&y)
            || (10..310).contains(&x) && (90..170).contains(&y)
    };
    let mask = Mask::from_fn(w, h, inside);
    let mut image = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let p = image.pixel_mut(x, y);
            if inside(x, y) {
                p.copy_from_slice(&[0.8 - 0.002 * x as f32, 0.3 + 0.002 * y as f32, 0.2]);
            } else {
                p.copy_from_slice(&[0.05, 0.1, 0.15]);
            }
        }
    }
    let mut options = VectorizeOptions::default();
    options.init.cols = 6;
    options.init.rows = 6;
    options.fit.iterations = 4;
    let masks = [mask.clone()];
    let v = run(&image, Objects::Masks(&masks), &options).unwrap();
    assert!(v.artwork.meshes.len() >= 2, "the plus sign is split");
    let levels: Vec<usize> = v.objects.iter().map(|o| o.levels.len()).collect();
    let parts =
        ogm_mesh::initial_objects(&image, &masks, &Guides::default(), &options.init).unwrap();
    assert_eq!(parts.len(), v.artwork.meshes.len());
    for (k, init) in parts.into_iter().enumerate() {
        assert!(init.part.is_some());
        let (alone, report) = ogm_mesh::pipeline::fit_initial(
            &image,
            init,
            &ogm_mesh::fit::VectorLines::none(),
            &options,
            |_| ControlFlow::Continue(()),
        )
        .unwrap();
        assert_eq!(report.levels.len(), levels[k]);
        assert_eq!(alone.mesh, v.artwork.meshes[k], "part {k}");
    }
}

#[test]
fn small_objects_are_fitted_in_their_windows_as_on_the_frame() {
    // Three shaded disks, one of them with a click guide, on a frame far larger than they
    // are. `vectorize` initialises and fits each in its own window of the photo; the meshes
    // must land on the disks in frame coordinates, cover what the masks cover, and fit as
    // well as the same objects initialised and fitted on the whole frame.
    let (w, h) = (640, 480);
    let disks = [
        (100.0, 90.0, 30.0),
        (421.0, 333.0, 26.0),
        (560.0, 77.0, 20.0),
    ];
    let in_disk = |x: usize, y: usize, (cx, cy, r): (f64, f64, f64)| {
        let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
        dx * dx + dy * dy <= r * r
    };
    let mask = Mask::from_fn(w, h, |x, y| disks.iter().any(|&d| in_disk(x, y, d)));
    let mut image = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let p = image.pixel_mut(x, y);
            let (fx, fy) = (x as f32 / w as f32, y as f32 / h as f32);
            if mask.get(x, y) {
                p.copy_from_slice(&[0.9 - 0.5 * fx, 0.2 + 0.6 * fy, 0.5 + 0.3 * (fx - fy)]);
            } else {
                p.copy_from_slice(&[0.1, 0.15 + 0.1 * fx, 0.2]);
            }
        }
    }
    let mut options = VectorizeOptions::default();
    options.init.cols = 4;
    options.init.rows = 4;
    let mut guides = Guides::default();
    guides.clicks.push(ogm_mesh::Click {
        at: glam::DVec2::new(431.5, 341.5),
        kind: ogm_mesh::LineKind::UV,
    });
    // A click on the middle lines of the first disk's 4×4 grid adds nothing: its warning
    // names the click where it was made, in the frame.
    let on_lines = glam::DVec2::new(100.0, 90.0);
    guides.clicks.push(ogm_mesh::Click {
        at: on_lines,
        kind: ogm_mesh::LineKind::UV,
    });
    let masks = [mask.clone()];
    let v = vectorize(&image, Objects::Masks(&masks), &guides, &options, |_| {
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(v.artwork.meshes.len(), 3);
    let ignored: Vec<glam::DVec2> = v
        .objects
        .iter()
        .flat_map(|o| &o.warnings)
        .filter_map(|w| match w {
            InitWarning::ClickIgnored { at, .. } => Some(*at),
            _ => None,
        })
        .collect();
    assert!(
        !ignored.is_empty() && ignored.iter().all(|p| p.distance(on_lines) < 1e-9),
        "{ignored:?}"
    );
    for (mesh, report) in v.artwork.meshes.iter().zip(&v.objects) {
        let window = report.window.expect("a small object has a window");
        assert!(
            window.width() < w / 4 && window.height() < h / 3,
            "{window:?}"
        );
        // The mesh lies on its disk, in frame coordinates.
        let p = mesh.points()[0].pos;
        let k = (0..3)
            .min_by(|&a, &b| {
                let d = |k: usize| (p.x - disks[k].0).hypot(p.y - disks[k].1);
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        // The clicked disk got its two lines, clicked in its window's coordinates.
        let grid = if k == 1 { (5, 5) } else { (4, 4) };
        assert_eq!(report.grid, grid, "disk {k}");
        let (cx, cy, r) = disks[k];
        for p in mesh.points().iter().filter(|p| p.pos.is_finite()) {
            let d = ((p.pos.x - cx).powi(2) + (p.pos.y - cy).powi(2)).sqrt();
            assert!(d <= r + 1.5, "disk {k}: a point {d:.2} px from the centre");
        }
    }
    let coverage = v.coverage.as_ref().expect("masked objects have a coverage");
    assert_eq!(
        coverage, &mask,
        "the coverage is the union of the windows' masks"
    );
    // The same objects initialised and fitted on the frame.
    let frame = ogm_mesh::initial_objects(&image, &masks, &guides, &options.init).unwrap();
    let lines = ogm_mesh::fit::VectorLines::none();
    let fitted: Vec<_> = frame
        .into_iter()
        .map(|init| {
            let f = ogm_mesh::pipeline::fit_initial(&image, init, &lines, &options, |_| {
                ControlFlow::Continue(())
            });
            f.unwrap().0.mesh
        })
        .collect();
    let on_frame = ogm_mesh::Artwork {
        width: w as u32,
        height: h as u32,
        meshes: fitted,
    };
    let windowed = psnr(&image, &v);
    let framed = v
        .metrics(&image, &on_frame.render_at_scale(1.0).unwrap())
        .unwrap()
        .psnr;
    // The disks' aliased outlines (hard 0/1 pixels) are most of the error.
    assert!(windowed > 25.0, "{windowed:.2} dB");
    assert!(
        windowed > framed - 0.1,
        "in windows {windowed:.2} dB, on the frame {framed:.2} dB"
    );
}

#[test]
fn a_split_that_draws_worse_than_the_whole_object_is_not_kept() {
    // A blob with a ragged outline over the coffee photo: its Coons patch folds along the
    // rag. With its cuts spent depth first the split cuts it into 10 parts that share the
    // object's points; on this photo their small grids draw it worse than the whole
    // object's mesh (18.91 against 19.18 dB when the split was always kept). Both are
    // fitted and the better kept, so the artwork is never worse than the object unsplit.
    // With the cuts spent on the parts that fold most (the default) the split makes 12
    // parts. Their grids are those of the object's share of points here: with grids that
    // carry the parts' outlines (`InitOptions::border_tolerance`, the default) the split
    // has 434 points and draws the blob best (test below).
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");
    let image = Image::load(format!("{root}/coffee.png")).unwrap();
    let mask = Mask::load(format!("{root}/masks/coffee_ragged.png")).unwrap();
    let masks = [mask];
    let mut shared = VectorizeOptions::default();
    shared.init.border_tolerance = None;
    let mut depth_first = shared.clone();
    depth_first.init.cut_most_folded_first = false;
    let split_worse = run(&image, Objects::Masks(&masks), &depth_first).unwrap();
    let default = run(&image, Objects::Masks(&masks), &shared).unwrap();
    let mut whole_only = VectorizeOptions::default();
    whole_only.init.split = false;
    let whole = run(&image, Objects::Masks(&masks), &whole_only).unwrap();
    let unsplit = psnr(&image, &whole);
    for v in [&split_worse, &default] {
        let kept = psnr(&image, v);
        assert!(
            kept >= unsplit - 1e-9,
            "kept {kept:.3} dB ({} meshes) below the whole object's {unsplit:.3} dB",
            v.artwork.meshes.len()
        );
    }
    // The whole mesh is the one kept, and the user is told why there is no split.
    // With the outline term (`docs/fit.md`) the whole mesh follows the rag closely enough
    // to draw the object best in both orders (20.19 dB; the 12 parts of the default order
    // drew it at 19.88 dB without the term, the whole mesh at 19.18).
    for v in [&split_worse, &default] {
        assert_eq!(v.artwork.meshes.len(), 1);
        assert!(v.objects[0]
            .warnings
            .iter()
            .any(|w| matches!(w, InitWarning::SplitNotKept { parts } if *parts > 1)));
    }
}

/// Mask pixels 2 px or more inside `mask` that the artwork leaves unpainted (alpha < ½).
fn holes(v: &Vectorization, mask: &Mask) -> usize {
    let rendered = v.artwork.render_at_scale(1.0).unwrap();
    let inner = mask.erode(2.0);
    (0..mask.height())
        .flat_map(|y| (0..mask.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| inner.get(x, y) && rendered.pixel(x, y)[3] < 0.5)
        .count()
}

#[test]
fn a_split_backdrop_leaves_no_hole_where_its_seam_meets_the_outline() {
    // The frame but a disk: the split cuts it through the disk, and where each cut meets
    // the disk the parts' outlines turn by 90° between two border points. Without the
    // outline term the fit slid those points apart and the edges between them cut the
    // corners off: a hole above and below the disk, painted by neither part.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");
    let image = Image::load(format!("{root}/coffee.png")).unwrap();
    let mask = Mask::from_fn(600, 400, |x, y| {
        let (dx, dy) = (x as f64 + 0.5 - 250.0, y as f64 + 0.5 - 180.0);
        dx * dx + dy * dy > 90.0 * 90.0
    });
    // The parts' grids are their share of the object's points, as before the grids that
    // carry their outlines (those alone took the holes to 128 px).
    let masks = [mask.clone()];
    let mut shared = VectorizeOptions::default();
    shared.init.border_tolerance = None;
    let with = run(&image, Objects::Masks(&masks), &shared).unwrap();
    let mut off = shared.clone();
    off.fit.outline = 0.0;
    let without = run(&image, Objects::Masks(&masks), &off).unwrap();
    assert!(with.artwork.meshes.len() > 1, "the backdrop is split");
    let (h_with, h_without) = (holes(&with, &mask), holes(&without, &mask));
    // Measured: 0 and 605 px; 21.74 and 21.29 dB.
    assert!(h_without > 300, "the case shows the holes: {h_without}");
    assert!(h_with <= 5, "{h_with} px unpainted");
    assert!(psnr(&image, &with) > psnr(&image, &without));
    let default = run(&image, Objects::Masks(&masks), &VectorizeOptions::default()).unwrap();
    let h = holes(&default, &mask);
    assert!(h <= 5, "{h} px unpainted at the defaults");
}

#[test]
fn the_parts_of_a_ragged_object_get_grids_that_carry_their_outlines() {
    // A blob with a ragged outline over the coffee photo, cut into parts. Sharing the
    // object's 121 points, most parts were 1×1, whose four Hermite sides cannot follow
    // their outlines' lobes: unpainted pixels inside, paint outside. With grids that keep
    // each part's border within 4 px of its outline (the default) the split is kept and
    // covers the blob. Measured: 89 → 13 px unpainted 2 px inside (the whole mesh, kept
    // before, against the split), 20.19 → 23.16 dB, 121 → 434 points.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");
    let image = Image::load(format!("{root}/coffee.png")).unwrap();
    let mask = Mask::load(format!("{root}/masks/coffee_ragged.png")).unwrap();
    let masks = [mask.clone()];
    let mut shared = VectorizeOptions::default();
    shared.init.border_tolerance = None;
    let before = run(&image, Objects::Masks(&masks), &shared).unwrap();
    let after = run(&image, Objects::Masks(&masks), &VectorizeOptions::default()).unwrap();
    assert!(after.artwork.meshes.len() > 1, "the split is kept");
    let (h_before, h_after) = (holes(&before, &mask), holes(&after, &mask));
    assert!(h_before > 50, "the case shows the holes: {h_before}");
    assert!(
        h_after * 4 < h_before,
        "{h_before} -> {h_after} px unpainted"
    );
    let (p_before, p_after) = (psnr(&image, &before), psnr(&image, &after));
    assert!(p_after > p_before + 2.0, "{p_before:.2} -> {p_after:.2} dB");
}
