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
