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
    let mut options = VectorizeOptions::default();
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
