//! Ground truth (the paper's Fig. 4): fitting a known gradient mesh, rendered by poppler,
//! from an evenly divided mesh of its own topology inside its true boundary.
//!
//! `fixtures/synthetic/synth_a.png` is a 4×4-patch mesh (`synth_a.scene.json`: bicubic
//! Bézier patches, bilinear colours, PDF type-7 conventions) rendered at 512×512 on white.

#![allow(clippy::print_stderr)] // the tests print the figures they assert on

use std::ops::ControlFlow;

use glam::DVec3;
use ogm_mesh::fit::{fit, FitOptions};
use ogm_mesh::{metrics, Artwork, GradientMesh, MeshObject};
use ogm_raster::{foreground_colors, ForegroundOptions, Image, Mask};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/synthetic/");

fn fit_synthetic(name: &str) -> (metrics::Metrics, metrics::Metrics) {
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
    let initial = MeshObject::new(mesh, coons, us, vs);
    let opts = FitOptions {
        iterations: 20,
        ..FitOptions::default()
    };
    let (fitted, _) = fit(&initial, &fg, None, &opts, |_| ControlFlow::Continue(())).unwrap();
    let eroded = mask.erode(2.0);
    let score = |m: &GradientMesh| {
        let art = Artwork::single(512, 512, m.clone());
        metrics::compare(
            &image,
            &art.render_at_scale(1.0).unwrap(),
            Some(eroded.data()),
        )
        .unwrap()
    };
    (score(&initial.mesh), score(&fitted.mesh))
}

#[test]
fn synth_a_is_recovered_to_the_issue_bound() {
    let (before, after) = fit_synthetic("synth_a");
    eprintln!(
        "synth_a: initial E_px {:.2} PSNR {:.2}; fitted E_px {:.2} PSNR {:.2}",
        before.e_px, before.psnr, after.e_px, after.psnr
    );
    assert!(after.e_px <= 1.5, "E_px {:.3}", after.e_px);
    assert!(after.psnr >= 42.0, "PSNR {:.2}", after.psnr);
}

#[test]
fn synth_b_is_recovered_to_the_issue_bound() {
    let (before, after) = fit_synthetic("synth_b");
    eprintln!(
        "synth_b: initial E_px {:.2} PSNR {:.2}; fitted E_px {:.2} PSNR {:.2}",
        before.e_px, before.psnr, after.e_px, after.psnr
    );
    assert!(after.e_px <= 1.5, "E_px {:.3}", after.e_px);
    assert!(after.psnr >= 42.0, "PSNR {:.2}", after.psnr);
}

#[test]
fn the_fit_is_the_same_whatever_the_thread_count() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let image = Image::load(format!("{DIR}synth_b.png")).unwrap().to_rgb();
                let (coons, cols, rows) =
                    ogm_io::read_scene_boundary(format!("{DIR}synth_b.scene.json")).unwrap();
                let sample = |p: glam::DVec2| {
                    let mut s = [0.0f32; 3];
                    image.sample_bilinear(p.x, p.y, &mut s);
                    DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64)
                };
                let mesh = GradientMesh::even(&coons, cols, rows, sample).unwrap();
                let us = (0..=cols).map(|i| i as f64 / cols as f64).collect();
                let vs = (0..=rows).map(|j| j as f64 / rows as f64).collect();
                let initial = MeshObject::new(mesh, coons, us, vs);
                let opts = FitOptions {
                    iterations: 4,
                    ..FitOptions::default()
                };
                fit(&initial, &image, None, &opts, |_| ControlFlow::Continue(()))
                    .unwrap()
                    .0
                    .mesh
            })
    };
    let one = run(1);
    assert_eq!(one, run(2), "same mesh, bit for bit, on 1 and 2 threads");
    assert_eq!(one, run(3));
}
