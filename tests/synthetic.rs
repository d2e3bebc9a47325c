//! Ground truth (the paper's Fig. 4): fitting a known gradient mesh, rendered by poppler,
//! from an evenly divided mesh of its own topology inside its true boundary.
//!
//! `fixtures/synthetic/synth_a.png` is a 4×4-patch mesh (`synth_a.scene.json`: bicubic
//! Bézier patches, bilinear colours, PDF type-7 conventions) rendered at 512×512 on white.

#![allow(clippy::print_stderr)] // the tests print the figures they assert on

use std::ops::ControlFlow;

use glam::DVec3;
use ogm_mesh::fit::VectorLines;
use ogm_mesh::pipeline::{fit_initial, VectorizeOptions};
use ogm_mesh::{metrics, Artwork, GradientMesh, Initial, MeshObject};
use ogm_raster::{foreground_colors, ForegroundOptions, Image, Mask};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/synthetic/");

/// The scene's image, mask, and the evenly divided mesh of its own
/// topology inside its true boundary, coloured from the foreground estimate.
fn scene(name: &str) -> (Image, Mask, MeshObject) {
    let image = Image::load(format!("{DIR}{name}.png")).unwrap().to_rgb();
    let mask = Mask::load_for(format!("{DIR}{name}_mask.png"), &image).unwrap();
    let (coons, cols, rows) =
        ogm_io::read_scene_boundary(format!("{DIR}{name}.scene.json")).unwrap();
    let (fg, _) = foreground_colors(&image, &mask, &ForegroundOptions::default()).unwrap();
    let sample = |p: glam::DVec2| {
        let mut s = [0.0f32; 3];
        fg.sample_bilinear(p.x, p.y, &mut s);
        DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64)
    };
    let mesh = GradientMesh::even(&coons, cols, rows, sample).unwrap();
    let us = (0..=cols).map(|i| i as f64 / cols as f64).collect();
    let vs = (0..=rows).map(|j| j as f64 / rows as f64).collect();
    (image, mask, MeshObject::new(mesh, coons, us, vs))
}

/// Fits `object` to `image` through the library pipeline's per-object step (the fit
/// targets the foreground estimate on `mask`, as `ogm vectorize` does).
fn fit_mesh(object: &MeshObject, mask: &Mask, image: &Image, iterations: usize) -> GradientMesh {
    let init = Initial {
        object: object.clone(),
        fit: None,
        mask: Some(mask.clone()),
        source: None,
        warnings: Vec::new(),
        part: None,
    };
    let mut options = VectorizeOptions::default();
    options.fit.iterations = iterations;
    fit_initial(image, init, &VectorLines::none(), &options, |_| {
        ControlFlow::Continue(())
    })
    .unwrap()
    .0
    .mesh
}

/// Fits scene `name` (20 LM iterations per level) and checks the issue's bound on the mask
/// eroded by 2 px: `E_px ≤ 1.5` and PSNR ≥ 42 dB.
fn assert_recovered(name: &str) {
    let (image, mask, initial) = scene(name);
    let fitted = fit_mesh(&initial, &mask, &image, 20);
    let eroded = mask.erode(2.0);
    let score = |m: &GradientMesh| {
        let render = Artwork::single(512, 512, m.clone())
            .render_at_scale(1.0)
            .unwrap();
        metrics::compare(&image, &render, Some(eroded.data())).unwrap()
    };
    let (before, after) = (score(&initial.mesh), score(&fitted));
    eprintln!(
        "{name}: initial E_px {:.2} PSNR {:.2}; fitted E_px {:.2} PSNR {:.2}",
        before.e_px, before.psnr, after.e_px, after.psnr
    );
    assert!(after.e_px <= 1.5, "E_px {:.3}", after.e_px);
    assert!(after.psnr >= 42.0, "PSNR {:.2}", after.psnr);
}

#[test]
fn synth_a_is_recovered_to_the_issue_bound() {
    assert_recovered("synth_a");
}

#[test]
fn synth_b_is_recovered_to_the_issue_bound() {
    assert_recovered("synth_b");
}

#[test]
fn the_fit_is_the_same_whatever_the_thread_count() {
    let (image, mask, initial) = scene("synth_b");
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| fit_mesh(&initial, &mask, &image, 4))
    };
    let one = run(1);
    assert_eq!(one, run(2), "same mesh, bit for bit, on 1 and 2 threads");
    assert_eq!(one, run(3));
}
