//! Whole-photo vectorization (`Objects::Regions`, docs/regions.md): regions cover the
//! frame, a disk on a gradient becomes two meshes, layers never make the picture worse,
//! a point budget is the whole artwork's, the result does not depend on the thread count.

use std::ops::ControlFlow;

use glam::DVec2;
use ogm_mesh::pipeline::{
    vectorize, AdaptiveOptions, Event, Objects, StopReason, Vectorization, VectorizeOptions,
};
use ogm_mesh::raster::Image;
use ogm_mesh::{metrics, Click, Guides, LineKind, MeshError, RegionOptions};

fn run(image: &Image, regions: &RegionOptions) -> Result<Vectorization, MeshError> {
    vectorize(
        image,
        Objects::Regions(regions),
        &Guides::default(),
        &VectorizeOptions::default(),
        |_| ControlFlow::Continue(()),
    )
}

/// Pixels of an RGBA render that are not fully painted.
fn unpainted(rendered: &Image) -> usize {
    let pixels = rendered.data().chunks_exact(4);
    pixels.filter(|p| p[3] < 1.0 - 1e-6).count()
}

/// The default artwork of `image` made on a pool of `threads` threads.
fn on_threads(image: &Image, threads: usize) -> ogm_mesh::Artwork {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| run(image, &RegionOptions::default()).unwrap().artwork)
}

/// Coverage of pixel `(x, y)` by a shape, 4×4 supersampled (anti-aliased edges, as a
/// camera gives them).
fn coverage(x: usize, y: usize, inside: impl Fn(f32, f32) -> bool) -> f32 {
    let mut n = 0;
    for j in 0..4 {
        for i in 0..4 {
            let (sx, sy) = (
                x as f32 + (i as f32 + 0.5) / 4.0,
                y as f32 + (j as f32 + 0.5) / 4.0,
            );
            n += inside(sx, sy) as usize;
        }
    }
    n as f32 / 16.0
}

/// Pixel `(x, y)`'s colour `out` with the anti-aliased `disks` (centre, radius, colour)
/// painted over it.
fn paint_disks(out: &mut [f32; 3], x: usize, y: usize, disks: &[(f32, f32, f32, [f32; 3])]) {
    for &(cx, cy, r, c) in disks {
        let a = coverage(x, y, |sx, sy| (sx - cx).powi(2) + (sy - cy).powi(2) < r * r);
        for k in 0..3 {
            out[k] = a * c[k] + (1.0 - a) * out[k];
        }
    }
}

/// The bounding box of a mesh's points.
fn points_box(mesh: &ogm_mesh::GradientMesh) -> (DVec2, DVec2) {
    let far = (DVec2::MAX, DVec2::MIN);
    let points = mesh.points().iter();
    points.fold(far, |(lo, hi), p| (lo.min(p.pos), hi.max(p.pos)))
}

/// A red disk on a blue-to-green horizontal gradient.
fn disk_on_gradient(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    let (cx, cy, r) = (0.6 * w as f32, 0.5 * h as f32, 0.3 * h as f32);
    for y in 0..h {
        for x in 0..w {
            let t = x as f32 / (w - 1) as f32;
            let bg = [0.15, 0.25 + 0.5 * t, 0.85 - 0.5 * t];
            let a = coverage(x, y, |sx, sy| (sx - cx).powi(2) + (sy - cy).powi(2) < r * r);
            let px = bg.map(|_| 0.0);
            let fg = [0.9, 0.2, 0.1];
            let mut out = px;
            for c in 0..3 {
                out[c] = a * fg[c] + (1.0 - a) * bg[c];
            }
            img.pixel_mut(x, y).copy_from_slice(&out);
        }
    }
    img
}

/// A small scene: a shaded backdrop, a disk, a rectangle, a triangle, and pixel noise.
fn scene(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = (x as f32 / w as f32, y as f32 / h as f32);
            let noise = (((x * 73 + y * 151) % 17) as f32 / 17.0 - 0.5) * 0.03;
            let bg = [0.7 - 0.3 * v, 0.6, 0.3 + 0.3 * u];
            let disk = coverage(x, y, |sx, sy| {
                (sx - 0.3 * w as f32).powi(2) + (sy - 0.4 * h as f32).powi(2)
                    < (0.22 * h as f32).powi(2)
            });
            let rect = coverage(x, y, |sx, sy| {
                sx > 0.55 * w as f32
                    && sx < 0.9 * w as f32
                    && sy > 0.15 * h as f32
                    && sy < 0.5 * h as f32
            });
            let tri = coverage(x, y, |sx, sy| {
                let (px, py) = (sx / w as f32, sy / h as f32);
                py > 0.6 && py < 0.95 && (px - 0.6).abs() < (py - 0.6) * 0.8
            });
            let mut c = bg;
            for (a, col) in [
                (disk, [0.9, 0.85, 0.2 + 0.5 * v]),
                (rect, [0.1 + 0.3 * u, 0.2, 0.5]),
                (tri, [0.2, 0.7, 0.3]),
            ] {
                for k in 0..3 {
                    c[k] = a * col[k] + (1.0 - a) * c[k];
                }
            }
            let out = c.map(|s| (s + noise).clamp(0.0, 1.0));
            img.pixel_mut(x, y).copy_from_slice(&out);
        }
    }
    img
}

#[test]
fn a_disk_on_a_gradient_gives_two_meshes_that_draw_it() {
    let image = disk_on_gradient(120, 80);
    let done = run(&image, &RegionOptions::default()).unwrap();
    let r = done.regions.as_ref().expect("a region report");
    assert_eq!(r.segments, 2, "the gradient and the disk");
    // The gradient encloses the disk: it is the background; the disk is painted over it.
    assert_eq!(done.artwork.meshes.len(), 2);
    assert_eq!(r.kept, 1);
    let rendered = done.artwork.render_at_scale(1.0).unwrap();
    let m = metrics::compare(&image, &rendered, None).unwrap();
    // Without its refit the background is the frame mesh; the disk's layer is kept only
    // where it helps.
    let once = RegionOptions {
        refit_background: false,
        ..RegionOptions::default()
    };
    let once = run(&image, &once).unwrap();
    let frame = vectorize(
        &image,
        Objects::Frame,
        &Guides::default(),
        &VectorizeOptions::default(),
        |_| ControlFlow::Continue(()),
    )
    .unwrap();
    assert_eq!(frame.artwork.meshes[0], once.artwork.meshes[0]);
    assert_eq!(once.artwork.meshes[1..], done.artwork.meshes[1..]);
    let alone = frame.artwork.render_at_scale(1.0).unwrap();
    let f = metrics::compare(&image, &alone, None).unwrap();
    assert!(
        m.psnr > f.psnr,
        "{:.2} dB, the frame mesh {:.2} dB",
        m.psnr,
        f.psnr
    );
    // Measured 36.78 dB, E_px 2.29 (the frame mesh alone: 34.87 dB; 36.81 dB, E_px 2.30
    // before the regions' colours were free, session 25).
    assert!(
        m.psnr > 35.0 && m.e_px < 3.0,
        "{:.2} dB, E_px {:.2}",
        m.psnr,
        m.e_px
    );
}

#[test]
fn regions_cover_the_frame_and_layers_never_make_it_worse() {
    let image = scene(128, 96);
    // A coarse background, so that the shapes are the region meshes' to draw.
    let options = RegionOptions {
        background: (2, 2),
        ..RegionOptions::default()
    };
    let done = run(&image, &options).unwrap();
    let r = done.regions.as_ref().unwrap();
    assert_eq!(r.kept, 3, "the disk, the rectangle and the triangle: {r:?}");
    // The background, the region meshes, then the spots' meshes.
    assert_eq!(done.artwork.meshes.len(), 1 + r.kept + r.spots.1);
    let rendered = done.artwork.render_at_scale(1.0).unwrap();
    assert_eq!(unpainted(&rendered), 0, "every pixel is painted");
    // The background alone against the whole artwork: each kept layer lowered the error.
    let background = ogm_mesh::Artwork {
        meshes: done.artwork.meshes[..1].to_vec(),
        ..done.artwork.clone()
    };
    let alone = background.render_at_scale(1.0).unwrap();
    let with = metrics::compare(&image, &rendered, None).unwrap().psnr;
    let without = metrics::compare(&image, &alone, None).unwrap().psnr;
    // Measured 30.31 dB with the regions and spots, 26.83 dB without (session 25).
    assert!(
        with > without + 1.0,
        "{with:.2} dB with the regions, {without:.2} without"
    );
}

/// A dark photo (the scene at 15 % of its brightness) is cut into the regions of the bright
/// one: its regions are found with its contrast stretched (`contrast_gain`), where the
/// colour distances of the bright scene's thresholds saw one region and a blur.
#[test]
fn a_dark_photo_is_cut_into_the_regions_of_the_bright_one() {
    let bright = scene(128, 96);
    let mut dark = bright.clone();
    dark.data_mut().iter_mut().for_each(|v| *v *= 0.15);
    let options = RegionOptions {
        background: (2, 2),
        ..RegionOptions::default()
    };
    let b = run(&bright, &options).unwrap();
    let d = run(&dark, &options).unwrap();
    let (rb, rd) = (b.regions.as_ref().unwrap(), d.regions.as_ref().unwrap());
    assert_eq!(rb.contrast_gain, 1.0, "the bright scene spans the range");
    assert!(
        rd.contrast_gain > 3.0,
        "the dark one is stretched: {}",
        rd.contrast_gain
    );
    assert_eq!(
        rd.kept, rb.kept,
        "the disk, the rectangle and the triangle: {rd:?}"
    );
    let rendered = d.artwork.render_at_scale(1.0).unwrap();
    assert_eq!(unpainted(&rendered), 0, "every pixel is painted");
    // The same scene drawn as well relative to its contrast: within 3 dB of the bright
    // scene's PSNR plus the 16.5 dB its 15 % brightness adds (measured: 30.31 dB bright).
    let psnr = |image: &Image, v: &Vectorization| {
        let r = v.artwork.render_at_scale(1.0).unwrap();
        metrics::compare(image, &r, None).unwrap().psnr
    };
    let (pb, pd) = (psnr(&bright, &b), psnr(&dark, &d));
    let shift = -20.0 * 0.15f64.log10();
    assert!(
        pd > pb + shift - 3.0,
        "dark {pd:.2} dB, bright {pb:.2} dB (+{shift:.1})"
    );
}

/// Twelve small bright disks (radius 2 to 3.5 px): centre, radius, colour.
fn marks(w: usize, h: usize) -> Vec<(f32, f32, f32, [f32; 3])> {
    (0..12)
        .map(|k| {
            let (i, j) = (k % 4, k / 4);
            let cx = (i as f32 + 0.5) * w as f32 / 4.0 + 3.0 * (j as f32 - 1.0);
            let cy = (j as f32 + 0.5) * h as f32 / 3.0 + 2.0 * (i as f32 - 1.5);
            let r = 2.0 + 0.5 * (k % 4) as f32;
            let c = [
                0.6 + 0.03 * k as f32,
                0.9 - 0.05 * k as f32,
                0.5 + 0.04 * (k % 5) as f32,
            ];
            (cx, cy, r, c)
        })
        .collect()
}

/// The [`marks`] on a dark gradient: marks far under the smallest region, as stars or
/// glints are.
fn marks_on_gradient(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    let marks = marks(w, h);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = (x as f32 / w as f32, y as f32 / h as f32);
            let mut out = [0.08 + 0.1 * u, 0.06 + 0.08 * v, 0.12];
            paint_disks(&mut out, x, y, &marks);
            img.pixel_mut(x, y).copy_from_slice(&out);
        }
    }
    img
}

#[test]
fn small_marks_become_spots_that_draw_them() {
    let image = marks_on_gradient(160, 120);
    let none = RegionOptions {
        max_spots: 0,
        ..RegionOptions::default()
    };
    let without = run(&image, &none).unwrap();
    assert_eq!(without.regions.as_ref().unwrap().spots, (0, 0));
    let done = run(&image, &RegionOptions::default()).unwrap();
    let r = done.regions.as_ref().unwrap();
    // The marks are far under the smallest region: the segmentation meshes none of them.
    assert_eq!(r.kept, 0, "{r:?}");
    assert!(
        r.spots.1 >= 10,
        "most marks are drawn by a spot of their own: {r:?}"
    );
    assert_eq!(done.artwork.meshes.len(), 1 + r.spots.1);
    let rendered = done.artwork.render_at_scale(1.0).unwrap();
    assert_eq!(unpainted(&rendered), 0, "every pixel is painted");
    let with = metrics::compare(&image, &rendered, None).unwrap().psnr;
    let alone = without.artwork.render_at_scale(1.0).unwrap();
    let before = metrics::compare(&image, &alone, None).unwrap().psnr;
    // Measured 33.17 dB with the spots (13 found, 13 kept), 25.70 dB without (32.90 dB with
    // the spots' colours sampled, before session 25).
    assert!(
        with > before + 3.0,
        "{with:.2} dB with the spots, {before:.2} without"
    );
    // The marks are the spots': a spot's points' bounding box holds the mark's centre.
    let boxes: Vec<(DVec2, DVec2)> = done.artwork.meshes[1..].iter().map(points_box).collect();
    let on_a_spot = marks(160, 120)
        .iter()
        .filter(|&&(cx, cy, _, _)| {
            let c = DVec2::new(f64::from(cx), f64::from(cy));
            boxes
                .iter()
                .any(|&(lo, hi)| c.cmpge(lo).all() && c.cmple(hi).all())
        })
        .count();
    // Measured: 12.
    assert!(on_a_spot >= 10, "{on_a_spot} of 12 marks are on a spot");
    assert_eq!(on_threads(&image, 1), on_threads(&image, 3));
    // Within a point budget, the spots keep to what it leaves.
    let budget = done.artwork.point_count() / 2;
    let within = refined(
        &image,
        AdaptiveOptions {
            max_points: Some(budget),
            ..AdaptiveOptions::default()
        },
    );
    assert!(within.artwork.point_count() <= budget);
}

/// `scene` vectorized with an adaptive refinement's budget or target.
fn refined(image: &Image, adaptive: AdaptiveOptions) -> Vectorization {
    let mut options = VectorizeOptions::default();
    options.adaptive = Some(adaptive);
    vectorize(
        image,
        Objects::Regions(&RegionOptions::default()),
        &Guides::default(),
        &options,
        |_| ControlFlow::Continue(()),
    )
    .unwrap()
}

#[test]
fn regions_and_spots_take_free_colours_and_the_background_stays_the_frame_mesh() {
    let image = scene(128, 96);
    // Without the background's refit (the next test), which depends on what lies over it.
    let free = RegionOptions {
        refit_background: false,
        ..RegionOptions::default()
    };
    let sampled = RegionOptions {
        free_colors: false,
        ..free.clone()
    };
    let (free, sampled) = (run(&image, &free).unwrap(), run(&image, &sampled).unwrap());
    // The background is the frame mesh of the fit options (sampled colours) either way.
    assert_eq!(free.artwork.meshes[0], sampled.artwork.meshes[0]);
    let psnr = |v: &Vectorization| {
        let rendered = v.artwork.render_at_scale(1.0).unwrap();
        metrics::compare(&image, &rendered, None).unwrap().psnr
    };
    let (f, s) = (psnr(&free), psnr(&sampled));
    // Measured 33.08 against 32.73 dB (194 and 188 points).
    assert!(
        f > s + 0.2,
        "{f:.2} dB with free colours, {s:.2} dB sampled"
    );
}

/// A dark disk with a hard (aliased) edge on a flat grey ground.
fn disk_on_grey(w: usize, h: usize) -> (Image, Vec<bool>) {
    let mut image = Image::new(w, h, 3);
    let (cx, cy, r) = (w as f32 * 0.5, h as f32 * 0.5, h as f32 * 0.3);
    let mut far = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let d = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt();
            let c = if d < r { 0.12 } else { 0.5 };
            image.data_mut()[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&[c; 3]);
            far[y * w + x] = d > r + 3.0;
        }
    }
    (image, far)
}

#[test]
fn the_background_is_fitted_again_to_what_shows_of_it() {
    let (image, far) = disk_on_grey(160, 120);
    let refit = RegionOptions {
        refit_background: true,
        ..RegionOptions::default()
    };
    let (refit, once) = (
        run(&image, &refit).unwrap(),
        run(&image, &RegionOptions::default()).unwrap(),
    );
    let render = |v: &Vectorization| v.artwork.render_at_scale(1.0).unwrap();
    let (with, without) = (render(&refit), render(&once));
    assert_eq!(unpainted(&with), 0, "every pixel is painted");
    // The same meshes over it: only the background changed.
    assert_eq!(refit.artwork.meshes.len(), once.artwork.meshes.len());
    assert_eq!(refit.artwork.meshes[1..], once.artwork.meshes[1..]);
    assert_ne!(refit.artwork.meshes[0], once.artwork.meshes[0]);
    let psnr = |r: &Image| metrics::compare(&image, r, None).unwrap().psnr;
    let (a, b) = (psnr(&with), psnr(&without));
    // Measured 37.16 against 33.92 dB (session 26).
    assert!(a > b + 1.0, "{a:.2} dB refitted, {b:.2} dB fitted once");
    // The ground away from the disk: fitted once, the background rings there (it was spent
    // on the disk's edge); refitted, it is flat grey.
    let ring = |r: &Image| {
        let pixels = image.data().chunks_exact(3).zip(r.data().chunks_exact(4));
        let off: Vec<f64> = pixels
            .zip(&far)
            .filter(|(_, &f)| f)
            .map(|((p, q), _)| (0..3).map(|c| f64::from((p[c] - q[c]).abs())).sum::<f64>())
            .collect();
        off.iter().sum::<f64>() / (3 * off.len()) as f64 * 255.0
    };
    let (ra, rb) = (ring(&with), ring(&without));
    // Measured 0.31 against 1.03 levels.
    assert!(
        ra < 0.5 * rb,
        "{ra:.2} levels refitted, {rb:.2} fitted once"
    );
}

#[test]
fn a_point_budget_is_the_artworks_and_more_points_draw_it_better() {
    let image = scene(128, 96);
    let plain = run(&image, &RegionOptions::default()).unwrap();
    let p0 = plain.artwork.point_count();
    let psnr = |v: &Vectorization| {
        let rendered = v.artwork.render_at_scale(1.0).unwrap();
        metrics::compare(&image, &rendered, None).unwrap().psnr
    };
    let mut last = f64::NEG_INFINITY;
    // A patch, half the plain artwork's points, and three times them.
    for n in [4, p0 / 2, 3 * p0] {
        let done = refined(
            &image,
            AdaptiveOptions {
                max_points: Some(n),
                ..AdaptiveOptions::default()
            },
        );
        let points = done.artwork.point_count();
        assert!(points <= n, "{points} points for a budget of {n}");
        let covered = done.artwork.render_at_scale(1.0).unwrap();
        assert_eq!(unpainted(&covered), 0, "every pixel is painted");
        let now = psnr(&done);
        assert!(now > last, "{n} points: {now:.2} dB, fewer: {last:.2} dB");
        last = now;
    }
    // Measured (session 25): 19.50 dB at 4 points, 30.92 at 94 (of 97), 37.13 at 525 (of
    // 582); 33.08 dB plain (194 points).
    let plain = psnr(&plain);
    assert!(
        last > plain + 1.0,
        "{last:.2} dB against {plain:.2} dB plain"
    );
}

#[test]
fn a_target_is_met_on_the_whole_frame_or_the_budget_says_why_not() {
    let image = scene(128, 96);
    let psnr = |v: &Vectorization| {
        let rendered = v.artwork.render_at_scale(1.0).unwrap();
        metrics::compare(&image, &rendered, None).unwrap().psnr
    };
    let plain = run(&image, &RegionOptions::default()).unwrap();
    let (p0, q0) = (plain.artwork.point_count(), psnr(&plain));
    // 3 dB above the detail's artwork: met by the whole frame's PSNR, the summary's.
    let target = q0 + 3.0;
    let done = refined(
        &image,
        AdaptiveOptions {
            target_psnr: Some(target),
            ..AdaptiveOptions::default()
        },
    );
    let r = done.regions.as_ref().unwrap().refinement.clone().unwrap();
    assert_eq!(r.stop, StopReason::TargetReached, "{r:?}");
    assert_eq!(r.runs[0].0, p0, "the first artwork is the detail's");
    let q = psnr(&done);
    assert!(q >= target, "{q:.2} dB for a target of {target:.2} ({r:?})");
    assert_eq!(r.runs[r.chosen], (done.artwork.point_count(), q));
    // Out of reach within a budget: the budget holds and the report says so.
    let done = refined(
        &image,
        AdaptiveOptions {
            target_psnr: Some(99.0),
            max_points: Some(2 * p0),
            ..AdaptiveOptions::default()
        },
    );
    let r = done.regions.as_ref().unwrap().refinement.clone().unwrap();
    assert!(done.artwork.point_count() <= 2 * p0);
    assert!(
        matches!(r.stop, StopReason::MaxPoints | StopReason::SmallGain),
        "{r:?}"
    );
    assert!(psnr(&done) > q0, "{r:?}");
}

#[test]
fn the_result_is_the_same_for_any_thread_count() {
    let image = scene(96, 72);
    assert_eq!(on_threads(&image, 1), on_threads(&image, 3));
    // And a refinement's artworks, shared by the errors that the fits left.
    let refined_at = |threads: usize| {
        let adaptive = AdaptiveOptions {
            target_psnr: Some(40.0),
            max_points: Some(300),
            ..AdaptiveOptions::default()
        };
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| refined(&image, adaptive).artwork)
    };
    assert_eq!(refined_at(1), refined_at(3));
}

#[test]
fn the_observer_hears_the_mesh_count_first_and_every_mesh_fitted_once() {
    // The background is fitted while the regions are initialised; its events must still
    // come after `Initialised`, under object 0. A region left unfitted (the waves') is told
    // as fitted, with no iterations.
    for (name, image) in [("scene", scene(96, 72)), ("waves", waves(240, 180))] {
        let heard = std::sync::Mutex::new(Vec::new());
        let done = vectorize(
            &image,
            Objects::Regions(&RegionOptions::default()),
            &Guides::default(),
            &VectorizeOptions::default(),
            |e| {
                let what = match e {
                    Event::Initialised { objects } => ("initialised", objects),
                    Event::Iteration { object, .. } => ("iteration", object),
                    Event::Fitted { object } => ("fitted", object),
                    _ => ("other", 0),
                };
                heard.lock().unwrap().push(what);
                ControlFlow::Continue(())
            },
        )
        .unwrap();
        let heard = heard.into_inner().unwrap();
        let r = done.regions.as_ref().unwrap();
        let objects = 1 + r.fitted + r.unfitted;
        assert_eq!(
            heard[0],
            ("initialised", objects),
            "{name}: {:?}",
            &heard[..3]
        );
        assert_eq!(heard.iter().filter(|e| e.0 == "initialised").count(), 1);
        let mut silent = 0;
        for k in 0..objects {
            let at: Vec<usize> = (0..heard.len())
                .filter(|&i| heard[i].1 == k && heard[i].0 != "initialised")
                .collect();
            let last = *at.last().unwrap();
            assert_eq!(
                heard[last],
                ("fitted", k),
                "{name}: object {k} ends with its Fitted"
            );
            assert_eq!(at.iter().filter(|&&i| heard[i].0 == "fitted").count(), 1);
            if at.len() == 1 {
                silent += 1;
            }
        }
        assert_eq!(
            silent, r.unfitted,
            "{name}: only the unfitted have no iterations"
        );
        assert!(heard[1..].iter().all(|e| e.1 < objects));
        if name == "waves" {
            assert!(r.unfitted > 0, "{name}: {r:?}");
        }
    }
}

#[test]
fn each_run_of_a_refinement_is_told_like_the_first() {
    // A point budget past the detail's artwork makes a second run: it starts with the mesh
    // count again, every mesh's fit is heard (iterations, then one Fitted), and the run
    // ends with `Refined`.
    let image = scene(96, 72);
    let mut options = VectorizeOptions::default();
    options.adaptive = Some(AdaptiveOptions {
        max_points: Some(400),
        ..AdaptiveOptions::default()
    });
    let heard = std::sync::Mutex::new(Vec::new());
    let done = vectorize(
        &image,
        Objects::Regions(&RegionOptions::default()),
        &Guides::default(),
        &options,
        |e| {
            let what = match e {
                Event::Initialised { objects } => ("initialised", objects),
                Event::Iteration { object, .. } => ("iteration", object),
                Event::Fitted { object } => ("fitted", object),
                Event::Refined { step, .. } => ("refined", step),
                _ => ("other", 0),
            };
            heard.lock().unwrap().push(what);
            ControlFlow::Continue(())
        },
    )
    .unwrap();
    let r = done.regions.as_ref().unwrap();
    let runs = r.refinement.as_ref().unwrap().runs.len();
    assert!(runs >= 2, "{:?}", r.refinement);
    let heard = heard.into_inner().unwrap();
    let starts: Vec<usize> = (0..heard.len())
        .filter(|&i| heard[i].0 == "initialised")
        .collect();
    assert_eq!(starts.len(), runs, "{heard:?}");
    let meshes = 1 + r.fitted;
    for (run, &start) in starts.iter().enumerate() {
        let end = starts.get(run + 1).copied().unwrap_or(heard.len());
        let events = &heard[start..end];
        assert_eq!(events[0], ("initialised", meshes));
        if run > 0 {
            assert_eq!(events.last(), Some(&("refined", run)), "run {run}");
        }
        for k in 0..meshes {
            let of = |what: &str| events.iter().filter(|e| **e == (what, k)).count();
            assert_eq!(of("fitted"), 1, "run {run}, mesh {k}");
            assert!(of("iteration") > 0, "run {run}, mesh {k}");
        }
    }
}

#[test]
fn a_break_answered_to_a_later_run_stops_its_fits_and_the_refinement() {
    // `Break` to the second run's `Initialised`: every fit of that run stops at its first
    // event, and no third run is made.
    let image = scene(96, 72);
    let mut options = VectorizeOptions::default();
    options.adaptive = Some(AdaptiveOptions {
        target_psnr: Some(99.0),
        ..AdaptiveOptions::default()
    });
    let (starts, late) = (
        std::sync::atomic::AtomicUsize::new(0),
        std::sync::Mutex::new(Vec::new()),
    );
    let done = vectorize(
        &image,
        Objects::Regions(&RegionOptions::default()),
        &Guides::default(),
        &options,
        |e| match e {
            Event::Initialised { .. } => {
                match starts.fetch_add(1, std::sync::atomic::Ordering::Relaxed) {
                    0 => ControlFlow::Continue(()),
                    _ => ControlFlow::Break(()),
                }
            }
            Event::Iteration { object, .. } => {
                if starts.load(std::sync::atomic::Ordering::Relaxed) > 1 {
                    late.lock().unwrap().push(object);
                }
                ControlFlow::Continue(())
            }
            _ => ControlFlow::Continue(()),
        },
    )
    .unwrap();
    let r = done.regions.unwrap().refinement.unwrap();
    assert_eq!((r.runs.len(), r.stop), (2, StopReason::Stopped), "{r:?}");
    let mut late = late.into_inner().unwrap();
    let heard = late.len();
    late.sort_unstable();
    late.dedup();
    assert_eq!(heard, late.len(), "one iteration a mesh in the stopped run");
}

#[test]
fn an_observer_answering_break_stops_the_region_fits() {
    // The regions' fits hear their events as they come and stop at the first `Break`; the
    // background's are held until `Initialised` (it stops at its first event after, if it
    // is still running), so only the regions' flags are certain.
    let image = scene(96, 72);
    let done = vectorize(
        &image,
        Objects::Regions(&RegionOptions::default()),
        &Guides::default(),
        &VectorizeOptions::default(),
        |_| ControlFlow::Break(()),
    )
    .unwrap();
    assert!(done.objects.len() > 1);
    for (k, o) in done.objects.iter().enumerate().skip(1) {
        assert!(o.stopped, "region mesh {k} was not stopped");
        assert_eq!(o.iterations, 1, "region mesh {k}");
    }
}

#[test]
fn an_observer_answering_break_stops_a_refinement_after_the_first_artwork() {
    let image = scene(96, 72);
    let mut options = VectorizeOptions::default();
    options.adaptive = Some(AdaptiveOptions {
        target_psnr: Some(99.0),
        ..AdaptiveOptions::default()
    });
    let done = vectorize(
        &image,
        Objects::Regions(&RegionOptions::default()),
        &Guides::default(),
        &options,
        |_| ControlFlow::Break(()),
    )
    .unwrap();
    let r = done.regions.unwrap().refinement.unwrap();
    assert_eq!((r.runs.len(), r.stop), (1, StopReason::Stopped), "{r:?}");
}

#[test]
fn a_uniform_photo_is_one_exact_mesh() {
    let mut image = Image::new(64, 48, 3);
    image.data_mut().fill(0.4);
    let done = run(&image, &RegionOptions::default()).unwrap();
    assert_eq!(done.artwork.meshes.len(), 1);
    let rendered = done.artwork.render_at_scale(1.0).unwrap();
    assert!(metrics::compare(&image, &rendered, None).unwrap().psnr > 60.0);
}

#[test]
fn guides_need_an_object() {
    let guides = Guides {
        clicks: vec![Click {
            at: DVec2::new(10.0, 10.0),
            kind: LineKind::U,
        }],
        ..Guides::default()
    };
    let e = vectorize(
        &disk_on_gradient(40, 30),
        Objects::Regions(&RegionOptions::default()),
        &guides,
        &VectorizeOptions::default(),
        |_| ControlFlow::Continue(()),
    )
    .unwrap_err();
    assert!(e.to_string().contains("need an object"), "{e}");
}

#[test]
fn a_photo_larger_than_the_work_size_gets_the_meshes_of_that_size_mapped_onto_it() {
    // The same disk on a gradient at 120×80 and at 240×160: with a work size of 120×80 the
    // larger photo is resampled to it, so it gets the small photo's meshes, scaled by 2.
    let regions = RegionOptions {
        work_pixels: 120 * 80,
        ..RegionOptions::default()
    };
    let small = run(&disk_on_gradient(120, 80), &regions).unwrap();
    let large_image = disk_on_gradient(240, 160);
    let large = run(&large_image, &regions).unwrap();
    let r = large.regions.as_ref().unwrap();
    assert_eq!(r.work_size, Some((120, 80)));
    assert_eq!(small.regions.as_ref().unwrap().work_size, None);
    assert_eq!((large.artwork.width, large.artwork.height), (240, 160));
    assert_eq!(large.artwork.meshes.len(), small.artwork.meshes.len());
    for (a, b) in large.artwork.meshes.iter().zip(&small.artwork.meshes) {
        assert_eq!((a.cols(), a.rows()), (b.cols(), b.rows()));
    }
    // The background's corners are the large frame's.
    let bg = &large.artwork.meshes[0];
    let corner = bg.point(bg.cols(), bg.rows()).pos;
    assert!(
        (corner - DVec2::new(240.0, 160.0)).length() < 1e-9,
        "{corner}"
    );
    // It draws the large photo as the small photo's meshes scaled by 2 do (measured 33.61
    // against 33.52 dB): the detail of the work size. (Fitted at 240×160 with the lengths
    // meant for 120×80, the frame mesh alone gives 38.0 dB on these 1-px anti-aliased
    // edges: docs/regions.md, Large photos.)
    let rendered = large.artwork.render_at_scale(1.0).unwrap();
    let m = metrics::compare(&large_image, &rendered, None).unwrap();
    let scaled = small.artwork.render_at_scale(2.0).unwrap();
    let s = metrics::compare(&large_image, &scaled, None).unwrap();
    assert!(
        m.psnr > 33.0 && (m.psnr - s.psnr).abs() < 0.5,
        "{:.2} dB, the small photo's meshes {:.2} dB",
        m.psnr,
        s.psnr
    );
}

#[test]
fn a_region_filling_the_frame_gives_the_background_its_grid() {
    // The gradient under the disk fills the frame once its hole is filled: it is left to
    // the background, which takes the gradient region's grid (the frame's sides over the
    // patch extent) where that is finer than its own — unless told not to, when the
    // gradient is a region mesh of that grid over the background.
    let image = disk_on_gradient(120, 80);
    let options = RegionOptions {
        background: (4, 4),
        patch_extent: 10.0,
        ..RegionOptions::default()
    };
    let grids = |o: &RegionOptions| {
        let done = run(&image, o).unwrap();
        let meshes = &done.artwork.meshes;
        meshes
            .iter()
            .map(|m| (m.cols(), m.rows()))
            .collect::<Vec<_>>()
    };
    let taken = grids(&options);
    assert_eq!(taken[0], (12, 8), "{taken:?}");
    assert!(!taken[1..].contains(&(12, 8)), "{taken:?}");
    let fixed = RegionOptions {
        background_takes_region: false,
        ..options.clone()
    };
    let kept = grids(&fixed);
    assert_eq!(kept[0], (4, 4), "{kept:?}");
    assert_eq!(kept[1], (12, 8), "the gradient's own mesh: {kept:?}");
}

/// The [`marks`] on a dark gradient, joined by a lattice of faint 1-px lines through them
/// (21.7 levels brighter in each channel, 37.5 levels of RGB distance, which no background
/// mesh draws): the wrong pixels join every mark into one component over the whole frame,
/// far over a spot's size, as a blurred face's texture joins its eyes and mouth.
fn marks_on_a_lattice(w: usize, h: usize) -> Image {
    let mut img = marks_on_gradient(w, h);
    for y in 0..h {
        for x in 0..w {
            if y % 40 == 20 || x % 40 == 20 {
                let p = img.pixel_mut(x, y);
                for c in p.iter_mut() {
                    *c = (*c + 0.085).min(1.0);
                }
            }
        }
    }
    img
}

/// Mean |a − b| (8-bit levels a channel) over the pixels `on` flags.
fn mean_levels(a: &Image, b: &Image, on: &[bool]) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for ((p, q), _) in a
        .data()
        .chunks_exact(4)
        .zip(b.data().chunks_exact(4))
        .zip(on)
        .filter(|(_, &m)| m)
    {
        sum += (0..3).map(|c| f64::from((p[c] - q[c]).abs())).sum::<f64>() * 255.0;
        n += 3;
    }
    sum / n.max(1) as f64
}

#[test]
fn marks_joined_by_wrong_pixels_are_seeded_again_and_spots_fade_into_the_layers() {
    let (w, h) = (160, 120);
    let image = marks_on_a_lattice(w, h);
    let none = RegionOptions {
        max_spots: 0,
        ..RegionOptions::default()
    };
    let without = run(&image, &none).unwrap();
    let done = run(&image, &RegionOptions::default()).unwrap();
    let r = done.regions.as_ref().unwrap();
    let spots = &done.artwork.meshes[done.artwork.meshes.len() - r.spots.1..];
    // The marks are the spots': a spot's points' bounding box holds the mark's centre.
    let on_a_spot = marks(w, h)
        .iter()
        .filter(|&&(cx, cy, _, _)| {
            let c = DVec2::new(f64::from(cx), f64::from(cy));
            spots
                .iter()
                .map(points_box)
                .any(|(lo, hi)| c.cmpge(lo).all() && c.cmple(hi).all())
        })
        .count();
    // Measured: 12 (11 before the spots' colours were free, session 25; 12 before spots were
    // split, session 24; 7 with the seeds taken at the
    // first threshold alone).
    assert!(
        on_a_spot >= 10,
        "{on_a_spot} of 12 marks are on a spot: {r:?}"
    );
    let rendered = done.artwork.render_at_scale(1.0).unwrap();
    let alone = without.artwork.render_at_scale(1.0).unwrap();
    let with = metrics::compare(&image, &rendered, None).unwrap().psnr;
    let before = metrics::compare(&image, &alone, None).unwrap().psnr;
    // Measured 30.19 dB with the spots, 26.21 dB without (29.99 and 25.94 with sampled
    // colours before session 25; 29.97 before they were split; 27.70 dB with the seeds taken at
    // the first threshold alone; 28.92 dB for spots fitted to the photo up to their edge).
    assert!(
        with > before + 3.0,
        "{with:.2} dB with the spots, {before:.2} without"
    );
    // A spot's edge: the pixels its mesh paints with an unpainted 4-neighbour. There the
    // artwork differs little from the layers under the spots.
    let mut edge = vec![false; w * h];
    for mesh in spots {
        let own = ogm_mesh::render(
            std::slice::from_ref(mesh),
            &ogm_mesh::RenderOptions::at_scale(w, h, 1.0),
        )
        .unwrap();
        let painted = |x: usize, y: usize| own.data()[(y * w + x) * 4 + 3] > 0.0;
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                if painted(x, y)
                    && !(painted(x - 1, y)
                        && painted(x + 1, y)
                        && painted(x, y - 1)
                        && painted(x, y + 1))
                {
                    edge[y * w + x] = true;
                }
            }
        }
    }
    let seam = mean_levels(&rendered, &alone, &edge);
    // Measured 2.49 levels (2.90 with sampled colours before session 25; 2.42 before spots
    // were split, session 24; 3.76 for spots fitted
    // to the photo up to their edge).
    assert!(
        seam < 3.0,
        "a spot's edge is {seam:.2} levels from the layers under it"
    );
    assert_eq!(on_threads(&image, 1), on_threads(&image, 3));
}

/// Six clusters of three small bright disks (radius 2 to 2.5 px, 11 to 12 px apart) on a
/// dark gradient, each cluster in a faint glow (10 levels of each channel at its centre,
/// falling off over 7 px) that joins its disks into one wrong area, as the halo of a
/// group of stars or a face's eye and brow do: centre, radius, colour of each disk.
fn clustered_marks(w: usize, h: usize) -> Vec<(f32, f32, f32, [f32; 3])> {
    let mut disks = Vec::new();
    for k in 0..6 {
        let (i, j) = (k % 3, k / 3);
        let cx = (i as f32 + 0.5) * w as f32 / 3.0;
        let cy = (j as f32 + 0.5) * h as f32 / 2.0;
        for (m, (dx, dy)) in [(-6.0, -3.0), (6.0, -3.0), (0.0, 6.0)]
            .into_iter()
            .enumerate()
        {
            let c = [
                0.9 - 0.1 * m as f32,
                0.6 + 0.05 * k as f32,
                0.4 + 0.2 * m as f32,
            ];
            disks.push((cx + dx, cy + dy, 2.0 + 0.25 * m as f32, c));
        }
    }
    disks
}

fn clusters_on_gradient(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    let disks = clustered_marks(w, h);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = (x as f32 / w as f32, y as f32 / h as f32);
            let mut out = [0.08 + 0.1 * u, 0.06 + 0.08 * v, 0.12];
            for cluster in disks.chunks_exact(3) {
                let cx = cluster.iter().map(|d| d.0).sum::<f32>() / 3.0;
                let cy = cluster.iter().map(|d| d.1).sum::<f32>() / 3.0;
                let d2 = (x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2);
                let glow = 0.1 * (-d2 / (2.0 * 7.0 * 7.0)).exp();
                for c in out.iter_mut() {
                    *c += glow;
                }
            }
            paint_disks(&mut out, x, y, &disks);
            img.pixel_mut(x, y).copy_from_slice(&out);
        }
    }
    img
}

#[test]
fn a_spot_over_several_marks_is_laid_as_a_spot_for_each() {
    let (w, h) = (180, 120);
    let image = clusters_on_gradient(w, h);
    let done = run(&image, &RegionOptions::default()).unwrap();
    let r = done.regions.as_ref().unwrap();
    let spots = &done.artwork.meshes[done.artwork.meshes.len() - r.spots.1..];
    let disks = clustered_marks(w, h);
    // A disk is drawn by a spot of its own when some spot's points' bounding box holds its
    // centre and no other disk's.
    let boxes: Vec<(DVec2, DVec2)> = spots.iter().map(points_box).collect();
    let centre = |d: &(f32, f32, f32, [f32; 3])| DVec2::new(f64::from(d.0), f64::from(d.1));
    let holds = |b: &(DVec2, DVec2), c: DVec2| c.cmpge(b.0).all() && c.cmple(b.1).all();
    let own = disks
        .iter()
        .filter(|d| {
            boxes.iter().any(|b| {
                holds(b, centre(d)) && disks.iter().filter(|e| holds(b, centre(e))).count() == 1
            })
        })
        .count();
    let rendered = done.artwork.render_at_scale(1.0).unwrap();
    let psnr = metrics::compare(&image, &rendered, None).unwrap().psnr;
    // Measured 18 of 18 and 33.81 dB; 7 and 28.02 dB when each cluster's first spot was
    // final (a mesh over three disks draws them as one blob and lifts the dark between).
    assert!(
        own >= 14,
        "{own} of 18 disks have a spot of their own: {r:?}"
    );
    assert!(psnr > 31.0, "{psnr:.2} dB");
    assert_eq!(on_threads(&image, 1), on_threads(&image, 3));
}

/// A sky: a vertical gradient, a sharp sun, a dark horizon band.
fn sky(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    let (cx, cy, r) = (0.7 * w as f32, 0.3 * h as f32, 0.1 * h as f32);
    for y in 0..h {
        for x in 0..w {
            let t = y as f32 / (h - 1) as f32;
            let sky = [0.35 + 0.3 * t, 0.55 + 0.2 * t, 0.9 - 0.1 * t];
            let sun = coverage(x, y, |sx, sy| (sx - cx).powi(2) + (sy - cy).powi(2) < r * r);
            let land = coverage(x, y, |_, sy| sy > 0.8 * h as f32);
            let mut out = [0.0; 3];
            for c in 0..3 {
                let s = sun * [1.0, 0.95, 0.7][c] + (1.0 - sun) * sky[c];
                out[c] = land * [0.2, 0.25, 0.1][c] + (1.0 - land) * s;
            }
            img.pixel_mut(x, y).copy_from_slice(&out);
        }
    }
    img
}

/// A dark ring on grey around a disk of the same grey: a region inside a region.
fn ring(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    let (cx, cy) = (0.5 * w as f32, 0.5 * h as f32);
    let (r0, r1) = (0.25 * h as f32, 0.4 * h as f32);
    for y in 0..h {
        for x in 0..w {
            let d2 = |sx: f32, sy: f32| (sx - cx).powi(2) + (sy - cy).powi(2);
            let a = coverage(x, y, |sx, sy| d2(sx, sy) < r1 * r1 && d2(sx, sy) >= r0 * r0);
            let px: [f32; 3] = std::array::from_fn(|c| a * [0.1, 0.05, 0.3][c] + (1.0 - a) * 0.6);
            img.pixel_mut(x, y).copy_from_slice(&px);
        }
    }
    img
}

/// Smooth colour waves, which the segmentation cuts into regions that the background alone
/// draws (above 50 dB).
fn waves(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let (x, y) = (x as f32, y as f32);
            let px = [
                0.5 + 0.3 * (x / 30.0).sin(),
                0.4 + 0.3 * (y / 25.0).cos(),
                0.5 + 0.2 * ((x + y) / 40.0).sin(),
            ];
            img.pixel_mut(x as usize, y as usize).copy_from_slice(&px);
        }
    }
    img
}

#[test]
fn regions_left_unfitted_are_ones_no_fit_would_keep() {
    // Fitting every region (fraction 0) gives the same artwork: the regions the rule leaves
    // to the background are dropped when fitted. The waves' regions are left unfitted.
    let every = RegionOptions {
        unfitted_fraction: 0.0,
        ..RegionOptions::default()
    };
    for (name, image) in [
        ("waves", waves(240, 180)),
        ("sky", sky(240, 160)),
        ("ring", ring(160, 120)),
        ("scene", scene(160, 120)),
        ("disk", disk_on_gradient(120, 80)),
    ] {
        let rule = run(&image, &RegionOptions::default()).unwrap();
        let all = run(&image, &every).unwrap();
        assert_eq!(rule.artwork, all.artwork, "{name}");
        let (r, a) = (rule.regions.unwrap(), all.regions.unwrap());
        assert_eq!(a.unfitted, 0, "{name}");
        assert_eq!(r.fitted + r.unfitted, a.fitted, "{name}");
        if name == "waves" {
            assert!(r.unfitted > 0, "{name}: {r:?}");
        }
    }
}
