//! Property tests: analytic sampler gradients against central finite differences, the exact
//! distance transform against brute force, erosion/dilation duality.

use ogm_raster::{GradientImage, GradientOptions, Image, Mask};
use proptest::prelude::*;

/// A smooth deterministic RGB test image.
fn smooth(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f32, y as f32);
            img.pixel_mut(x, y).copy_from_slice(&[
                0.5 + 0.4 * (0.5 * fx).sin() * (0.3 * fy).cos(),
                0.5 + 0.3 * (0.2 * fx + 0.4 * fy).sin(),
                0.02 * fx,
            ]);
        }
    }
    img
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn bicubic_gradient_matches_finite_differences(x in -2.0f64..22.0, y in -2.0f64..18.0) {
        let img = smooth(20, 16);
        let h = 1e-3;
        let (mut v, mut dx, mut dy) = ([0.0f32; 3], [0.0f32; 3], [0.0f32; 3]);
        let (mut a, mut b) = ([0.0f32; 3], [0.0f32; 3]);
        img.sample_bicubic_grad(x, y, &mut v, &mut dx, &mut dy);
        img.sample_bicubic(x + h, y, &mut a);
        img.sample_bicubic(x - h, y, &mut b);
        for c in 0..3 {
            let fd = f64::from(a[c] - b[c]) / (2.0 * h);
            prop_assert!((f64::from(dx[c]) - fd).abs() < 5e-4, "dx[{}] {} vs {}", c, dx[c], fd);
        }
        img.sample_bicubic(x, y + h, &mut a);
        img.sample_bicubic(x, y - h, &mut b);
        for c in 0..3 {
            let fd = f64::from(a[c] - b[c]) / (2.0 * h);
            prop_assert!((f64::from(dy[c]) - fd).abs() < 5e-4, "dy[{}] {} vs {}", c, dy[c], fd);
        }
    }

    #[test]
    fn gradient_image_sample_tracks_the_value_of_the_smoothed_image(
        x in 6.0f64..14.0, y in 6.0f64..10.0
    ) {
        // With smooth_value, value and gradient describe the same image G_σ * I: the sampled
        // gradient must match finite differences of the sampled value to within the
        // bilinear interpolation error.
        let img = smooth(20, 16);
        let g = GradientImage::new(&img, &GradientOptions { smooth_value: true, ..Default::default() }).unwrap();
        let s = g.sample(x, y);
        let h = 0.5;
        let (a, b) = (g.sample_value(x + h, y), g.sample_value(x - h, y));
        for c in 0..3 {
            let fd = (a[c] - b[c]) / (2.0 * h as f32);
            prop_assert!((s.dx[c] - fd).abs() < 0.04, "{} vs {}", s.dx[c], fd);
        }
    }

    #[test]
    fn distance_transform_is_exact(bits in proptest::collection::vec(any::<bool>(), 12 * 9)) {
        let m = Mask::try_from_vec(12, 9, bits.clone()).unwrap();
        let d = m.distance_to_background();
        for y in 0..9 {
            for x in 0..12 {
                let mut best = f32::INFINITY;
                for qy in 0..9 {
                    for qx in 0..12 {
                        if !m.get(qx, qy) {
                            let e = ((x as f32 - qx as f32).powi(2) + (y as f32 - qy as f32).powi(2)).sqrt();
                            best = best.min(e);
                        }
                    }
                }
                prop_assert!(d[y * 12 + x] == best || (d[y * 12 + x] - best).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn erosion_is_dual_to_dilation(
        bits in proptest::collection::vec(any::<bool>(), 10 * 10),
        r in 0.5f32..3.5
    ) {
        // erode(M, r) = ¬dilate(¬M, r): both test "distance to background > r" (outside the
        // image is neither object nor background for either).
        let m = Mask::try_from_vec(10, 10, bits).unwrap();
        prop_assert_eq!(m.erode(r), m.inverted().dilate(r).inverted());
        // dilation grows, erosion shrinks
        prop_assert!(m.minus(&m.dilate(r)).is_empty());
        prop_assert!(m.erode(r).minus(&m).is_empty());
    }
}

/// Degenerate sizes must not panic anywhere in the pipeline.
#[test]
fn tiny_images_work_everywhere() {
    use ogm_raster::{
        foreground_colors, inpaint, ContourOptions, FillOptions, ForegroundOptions,
        GradientPyramid, PyramidOptions,
    };
    for &(w, h) in &[(1usize, 1usize), (1, 5), (7, 1), (2, 3)] {
        let img = smooth(w, h);
        let pyr = GradientPyramid::new(
            &img,
            &PyramidOptions {
                levels: 6,
                ..Default::default()
            },
            &GradientOptions::default(),
        )
        .unwrap();
        let last = pyr.level(pyr.len() - 1);
        assert_eq!((last.width(), last.height()), (1, 1));
        let s = pyr.level(0).sample(0.3, 0.7);
        assert!(s
            .value
            .iter()
            .chain(&s.dx)
            .chain(&s.dy)
            .all(|v| v.is_finite()));
        let m = Mask::filled(w, h, true);
        assert_eq!(m.erode(2.0), m);
        let c = m.outer_contour(&ContourOptions::default()).unwrap();
        // 1-px-wide objects thin out under the smoothing: only ask for a positive, bounded area
        let area = c.signed_area();
        assert!(
            area > 0.0 && area <= (w * h) as f64 + 0.5,
            "{w}x{h}: {area}"
        );
        let (fg, _) = foreground_colors(&img, &m, &ForegroundOptions::default()).unwrap();
        assert_eq!(fg, img, "an all-object mask trusts every pixel");
        let mut hole = Mask::filled(w, h, false);
        hole.set(0, 0, true);
        let filled = inpaint(&img, &hole, &FillOptions::default()).unwrap();
        assert!(filled.data().iter().all(|v| v.is_finite()));
    }
}
