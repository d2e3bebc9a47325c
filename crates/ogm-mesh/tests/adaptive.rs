//! The adaptive refinement (`pipeline::adaptive`) on small synthetic masked images.

use std::ops::ControlFlow;

use ogm_mesh::pipeline::{
    vectorize, AdaptiveOptions, Objects, StopReason, Vectorization, VectorizeOptions,
};
use ogm_mesh::raster::{Image, Mask};
use ogm_mesh::Guides;

/// A disk of radius `r` in a `size`×`size` image, its colours `f(x, y)` (black outside).
fn disk(size: usize, r: f32, f: impl Fn(f32, f32) -> [f32; 3]) -> (Image, Mask) {
    let c = size as f32 / 2.0;
    let inside = |x: usize, y: usize| (x as f32 + 0.5 - c).hypot(y as f32 + 0.5 - c) < r;
    let mut image = Image::new(size, size, 3);
    for y in 0..size {
        for x in 0..size {
            if inside(x, y) {
                image
                    .pixel_mut(x, y)
                    .copy_from_slice(&f(x as f32 + 0.5, y as f32 + 0.5));
            }
        }
    }
    (image, Mask::from_fn(size, size, inside))
}

/// `image`'s object `mask` fitted on a `grid`×`grid` start and refined.
fn refined(image: &Image, mask: &Mask, grid: usize, adaptive: AdaptiveOptions) -> Vectorization {
    refined_with(image, mask, grid, adaptive, VectorizeOptions::default())
}

/// [`refined`] from other options than the defaults.
fn refined_with(
    image: &Image,
    mask: &Mask,
    grid: usize,
    adaptive: AdaptiveOptions,
    mut options: VectorizeOptions,
) -> Vectorization {
    (options.init.cols, options.init.rows) = (grid, grid);
    options.adaptive = Some(adaptive);
    vectorize(
        image,
        Objects::Masks(std::slice::from_ref(mask)),
        &Guides::default(),
        &options,
        |_| ControlFlow::Continue(()),
    )
    .unwrap()
}

/// A disk of bumps `sin(2πx/32)·sin(2πy/32)`, 88 px across: a 1×1 or 2×2 mesh cannot
/// draw them at all (uniform 1×1 16.71 dB, 2×2 16.73 dB, 4×4 20.47 dB, 6×6 28.25 dB), so the
/// first lines gain almost nothing.
fn bumps() -> (Image, Mask) {
    disk(96, 44.0, |x, y| {
        let t = std::f32::consts::TAU / 32.0;
        let s = (x * t).sin() * (y * t).sin();
        [0.5 + 0.4 * s, 0.4, 0.5 - 0.3 * s]
    })
}

#[test]
fn a_start_too_coarse_to_gain_from_single_lines_is_still_refined() {
    // The coffee cup's bug: from its 2x2 start the first insertions gained under the
    // minimum twice and the refinement stopped at once, far below the budget.
    let (image, mask) = bumps();
    let done = refined(
        &image,
        &mask,
        1,
        AdaptiveOptions {
            max_points: Some(100),
            ..AdaptiveOptions::DEFAULT
        },
    );
    let (o, a) = (&done.objects[0], done.objects[0].adaptive.clone().unwrap());
    assert_eq!(a.stop, StopReason::MaxPoints, "{a:?}");
    assert!(o.points <= 100, "{} points", o.points);
    // Above the uniform 6x6 (49 points, 28.25 dB): the budget was spent where it pays.
    assert!(a.psnr.1 > 28.5, "{a:?}");
}

#[test]
fn a_target_is_met_without_spending_the_budget() {
    let (image, mask) = bumps();
    let options = AdaptiveOptions {
        target_psnr: Some(25.0),
        max_points: Some(400),
        ..AdaptiveOptions::DEFAULT
    };
    let done = refined(&image, &mask, 1, options);
    let (o, a) = (&done.objects[0], done.objects[0].adaptive.clone().unwrap());
    assert_eq!(a.stop, StopReason::TargetReached, "{a:?}");
    assert!(a.psnr.1 >= 25.0, "{a:?}");
    // The uniform 6x6 (49 points) is at 28.25 dB: no more than twice that many points.
    assert!(o.points <= 98, "{} points, {a:?}", o.points);
    // The same bytes on a second run.
    assert_eq!(refined(&image, &mask, 1, options).artwork, done.artwork);
}

/// A 120×90 frame: a smooth colour ramp, with bumps of period 16 px and a few sharp disks
/// in its lower right quarter only.
fn ramp_with_detail_in_a_corner() -> Image {
    let (w, h) = (120, 90);
    let mut image = Image::new(w, h, 3);
    let disks = [(95.0, 62.0, 5.0), (108.0, 78.0, 4.0), (84.0, 80.0, 3.5)];
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
            let mut c = [0.2 + 0.5 * fx / w as f32, 0.3 + 0.3 * fy / h as f32, 0.6];
            if fx > 78.0 && fy > 55.0 {
                let t = std::f32::consts::TAU / 16.0;
                let s = (fx * t).sin() * (fy * t).sin();
                c[0] += 0.2 * s;
                c[2] -= 0.2 * s;
            }
            if disks
                .iter()
                .any(|&(cx, cy, r)| (fx - cx).hypot(fy - cy) < r)
            {
                c = [0.9, 0.9, 0.1];
            }
            image.pixel_mut(x, y).copy_from_slice(&c);
        }
    }
    image
}

/// A `w`×`h` frame of colours `f(x, y)` at pixel `(x, y)`.
fn frame(w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) -> Image {
    let mut image = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            image.pixel_mut(x, y).copy_from_slice(&f(x, y));
        }
    }
    image
}

/// `image` vectorized as one frame mesh with `options`.
fn fit_frame(image: &Image, options: &VectorizeOptions) -> Vectorization {
    vectorize(image, Objects::Frame, &Guides::default(), options, |_| {
        ControlFlow::Continue(())
    })
    .unwrap()
}

/// The PSNR of `done`'s render on the whole of `image`.
fn frame_psnr(image: &Image, done: &Vectorization) -> f64 {
    let rendered = done.artwork.render_at_scale(1.0).unwrap();
    done.metrics(image, &rendered).unwrap().psnr
}

#[test]
fn detail_in_one_corner_is_drawn_better_than_by_a_uniform_grid_of_as_many_points() {
    let image = ramp_with_detail_in_a_corner();
    let run = |options: &VectorizeOptions| fit_frame(&image, options);
    let mut uniform = VectorizeOptions::default();
    (uniform.init.cols, uniform.init.rows) = (8, 8);
    let uniform = run(&uniform);
    let mut options = VectorizeOptions::default();
    options.init.patch_extent = Some(AdaptiveOptions::START_PATCH_EXTENT);
    options.adaptive = Some(AdaptiveOptions {
        max_points: Some(81),
        ..AdaptiveOptions::DEFAULT
    });
    let adaptive = run(&options);
    // The same bytes on one thread as on the default pool.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    assert_eq!(pool.install(|| run(&options)).artwork, adaptive.artwork);
    let points = adaptive.artwork.point_count();
    assert!(points <= 81, "{points} points");
    let (u, a) = (frame_psnr(&image, &uniform), frame_psnr(&image, &adaptive));
    // The lines gather where the detail is: the corner quarter holds more than a quarter
    // of the columns' and of the rows' intervals.
    let mesh = &adaptive.artwork.meshes[0];
    let xs: Vec<f64> = (0..=mesh.cols())
        .map(|i| mesh.point(i, mesh.rows()).pos.x)
        .collect();
    let ys: Vec<f64> = (0..=mesh.rows())
        .map(|j| mesh.point(mesh.cols(), j).pos.y)
        .collect();
    let right = xs.iter().filter(|&&x| x > 78.0).count() as f64 / xs.len() as f64;
    let low = ys.iter().filter(|&&y| y > 55.0).count() as f64 / ys.len() as f64;
    assert!(
        right > 0.45 && low > 0.45,
        "columns {xs:.0?}, rows {ys:.0?}"
    );
    assert!(
        a > u + 1.0,
        "adaptive {a:.2} dB at {points} points, uniform 8x8 {u:.2} dB at 81"
    );
}

#[test]
fn the_refinement_never_ends_below_the_uniform_grid_of_its_budget() {
    // Bumps of one period over the whole frame: the error is spread evenly, so the best
    // lines are about even, and lines placed by a coarser fit's error can only lose to
    // them. The refinement also fits the uniform grid of its budget (what `--grid` makes)
    // and keeps the better.
    let image = frame(96, 72, |x, y| {
        let t = std::f32::consts::TAU / 24.0;
        let s = ((x as f32 + 0.5) * t).sin() * ((y as f32 + 0.5) * t).sin();
        [0.5 + 0.3 * s, 0.4 + 0.1 * s, 0.5 - 0.3 * s]
    });
    let run = |options: &VectorizeOptions| fit_frame(&image, options);
    for (budget, n) in [(49, 6), (81, 8)] {
        let mut options = VectorizeOptions::default();
        options.init.patch_extent = Some(AdaptiveOptions::START_PATCH_EXTENT);
        options.adaptive = Some(AdaptiveOptions {
            max_points: Some(budget),
            ..AdaptiveOptions::DEFAULT
        });
        let adaptive = run(&options);
        assert!(adaptive.artwork.point_count() <= budget);
        let mut uniform = VectorizeOptions::default();
        (uniform.init.cols, uniform.init.rows) = (n, n);
        let uniform = run(&uniform);
        let (u, a) = (frame_psnr(&image, &uniform), frame_psnr(&image, &adaptive));
        assert!(
            a >= u,
            "budget {budget}: adaptive {a:.3} dB, uniform {n}x{n} {u:.3} dB"
        );
    }
}

#[test]
fn the_budget_holds_from_a_start_over_it_and_patches_keep_their_least_size() {
    // A 10×10 frame mesh (121 points) asked for at most 50 points: the refinement makes the
    // budget's grid (it kept the start, over the budget). And a budget larger than the
    // frame carries: patches stay at least `min_patch_size` (2 px) across (a 64×64 frame
    // went to 99×99 patches).
    let (w, h) = (48, 24);
    let image = frame(w, h, |x, y| {
        [
            x as f32 / w as f32,
            y as f32 / h as f32,
            ((x + y) % 5) as f32 / 5.0,
        ]
    });
    let run_to = |grid: Option<usize>, max_points: usize, target_psnr: Option<f64>| {
        let mut options = VectorizeOptions::default();
        match grid {
            Some(n) => (options.init.cols, options.init.rows) = (n, n),
            None => options.init.patch_extent = Some(AdaptiveOptions::START_PATCH_EXTENT),
        }
        options.adaptive = Some(AdaptiveOptions {
            max_points: Some(max_points),
            target_psnr,
            ..AdaptiveOptions::DEFAULT
        });
        fit_frame(&image, &options)
    };
    let run = |grid, max_points| run_to(grid, max_points, None);
    let coarse = run(Some(10), 50);
    assert!(
        coarse.artwork.point_count() <= 50,
        "{}",
        coarse.artwork.point_count()
    );
    assert!(coarse.objects[0].adaptive.as_ref().unwrap().reduced);
    // Also with a target out of reach.
    let aiming = run_to(Some(10), 50, Some(90.0));
    assert!(
        aiming.artwork.point_count() <= 50,
        "{}",
        aiming.artwork.point_count()
    );
    let fine = run(None, 10_000);
    let mesh = &fine.artwork.meshes[0];
    let min = VectorizeOptions::default().init.min_patch_size;
    assert!(
        mesh.cols() as f64 <= w as f64 / min && mesh.rows() as f64 <= h as f64 / min,
        "{}x{} patches on {w}x{h} px",
        mesh.cols(),
        mesh.rows()
    );
}

#[test]
fn a_target_within_reach_is_not_given_up_after_the_coarse_rounds() {
    // The bumps gain little in the first rounds (16.71, 17.21, 18.27 dB at 4, 12, 20
    // points): measured against the patch-size cap (2,025 points for this disk) instead of
    // the budget asked for, that rate put 30.5 dB out of reach at 20 points.
    // The rates were measured without the fit's outline term (`docs/fit.md`), and the case
    // keeps them: with the term the refinement stops at 30.23 dB after 7 rounds, the next
    // line's gain below the stopping fraction (`StopReason::SmallGain`).
    let (image, mask) = bumps();
    let options = AdaptiveOptions {
        target_psnr: Some(30.5),
        ..AdaptiveOptions::DEFAULT
    };
    let mut without = VectorizeOptions::default();
    without.fit.outline = 0.0;
    let done = refined_with(&image, &mask, 1, options, without);
    let a = done.objects[0].adaptive.clone().unwrap();
    assert_eq!(a.stop, StopReason::TargetReached, "{a:?}");
    assert!(a.psnr.1 >= 30.5, "{a:?}");
}

#[test]
fn a_target_out_of_reach_is_not_given_up_while_the_rounds_gain_fast() {
    // 80 dB is out of reach of any mesh of the bumps; from the 1x1 start the rounds gain
    // fast once past the first lines, and the refinement stopped at 20 points and 18 dB,
    // below the uniform 6x6 (49 points, 28.25 dB) and below what a lower target reached.
    let (image, mask) = bumps();
    let run = |target: f64| {
        let options = AdaptiveOptions {
            target_psnr: Some(target),
            max_points: Some(200),
            ..AdaptiveOptions::DEFAULT
        };
        let done = refined(&image, &mask, 1, options);
        done.objects[0].adaptive.clone().unwrap()
    };
    let far = run(80.0);
    assert!(far.psnr.1 > 28.5, "{far:?}");
    let near = run(28.0);
    assert_eq!(near.stop, StopReason::TargetReached, "{near:?}");
    assert!(far.psnr.1 >= near.psnr.1, "{far:?} against {near:?}");
}

#[test]
fn a_split_object_keeps_its_point_budget_in_all() {
    // A thick ring is cut open into parts, one mesh each: the budget is the object's, shared
    // by its parts (each took the whole of it).
    let size = 96;
    let c = size as f32 / 2.0;
    let ring = |x: usize, y: usize| {
        let r = (x as f32 + 0.5 - c).hypot(y as f32 + 0.5 - c);
        (18.0..44.0).contains(&r)
    };
    let mut image = Image::new(size, size, 3);
    for y in 0..size {
        for x in 0..size {
            let t = (x + 2 * y) as f32 / (3 * size) as f32;
            image.pixel_mut(x, y).copy_from_slice(&[t, 0.5, 1.0 - t]);
        }
    }
    let mask = Mask::from_fn(size, size, ring);
    let done = refined(
        &image,
        &mask,
        4,
        AdaptiveOptions {
            max_points: Some(60),
            ..AdaptiveOptions::DEFAULT
        },
    );
    assert!(done.objects.len() >= 2, "the ring is cut into parts");
    let points: usize = done.objects.iter().map(|o| o.points).sum();
    assert!(points <= 60, "{points} points for a budget of 60");
}
