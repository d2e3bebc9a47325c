//! Ground truth (the paper's Fig. 4): fitting a known gradient mesh, rendered by poppler,
//! from an evenly divided mesh of its own topology inside its true boundary.
//!
//! `fixtures/synthetic/synth_a.png` is a 4×4-patch mesh (`synth_a.scene.json`: bicubic
//! Bézier patches, bilinear colours, PDF type-7 conventions) rendered at 512×512 on white.

#![allow(clippy::print_stderr)] // the tests print the figures they assert on

use std::ops::ControlFlow;

use glam::DVec3;
use kurbo::{CubicBez, Point};
use ogm_geom::{BezierSpline, CoonsPatch};
use ogm_mesh::fit::{fit, FitOptions};
use ogm_mesh::{metrics, Artwork, GradientMesh, MeshObject};
use ogm_raster::{foreground_colors, ForegroundOptions, Image, Mask};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/synthetic/");

/// The scene's outer boundary as four Bézier splines (top, right, bottom, left) and its grid.
fn boundary(name: &str) -> (CoonsPatch, usize, usize) {
    let text = std::fs::read_to_string(format!("{DIR}{name}.scene.json")).unwrap();
    let scene: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = scene["grid"]["rows"].as_u64().unwrap() as usize;
    let cols = scene["grid"]["cols"].as_u64().unwrap() as usize;
    let patches = scene["patches"].as_array().unwrap();
    let pt = |p: usize, r: usize, c: usize| {
        let v = &patches[p]["points"][r][c];
        Point::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap())
    };
    let curve = |p: usize, idx: [(usize, usize); 4]| {
        CubicBez::new(
            pt(p, idx[0].0, idx[0].1),
            pt(p, idx[1].0, idx[1].1),
            pt(p, idx[2].0, idx[2].1),
            pt(p, idx[3].0, idx[3].1),
        )
    };
    let top: Vec<CubicBez> = (0..cols)
        .map(|c| curve(c, [(0, 0), (0, 1), (0, 2), (0, 3)]))
        .collect();
    let bottom: Vec<CubicBez> = (0..cols)
        .map(|c| curve((rows - 1) * cols + c, [(3, 0), (3, 1), (3, 2), (3, 3)]))
        .collect();
    let left: Vec<CubicBez> = (0..rows)
        .map(|r| curve(r * cols, [(0, 0), (1, 0), (2, 0), (3, 0)]))
        .collect();
    let right: Vec<CubicBez> = (0..rows)
        .map(|r| curve(r * cols + cols - 1, [(0, 3), (1, 3), (2, 3), (3, 3)]))
        .collect();
    let s = |v: Vec<CubicBez>| BezierSpline::try_new(v).unwrap();
    (
        CoonsPatch::try_new(s(top), s(right), s(bottom), s(left), 1e-6).unwrap(),
        cols,
        rows,
    )
}

fn fit_synthetic(name: &str) -> (metrics::Metrics, metrics::Metrics) {
    let image = Image::load(format!("{DIR}{name}.png")).unwrap().to_rgb();
    let mask = Mask::load_for(format!("{DIR}{name}_mask.png"), &image).unwrap();
    let (coons, cols, rows) = boundary(name);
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
