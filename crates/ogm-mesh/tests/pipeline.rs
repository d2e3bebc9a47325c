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
