//! Objects of any shape (issue 18, `docs/init.md`): a thin-limbed object is split into
//! parts whose fitted meshes cover its mask and do not paint outside it.

use std::ops::ControlFlow;
use std::path::PathBuf;

use ogm_mesh::metrics::coverage;
use ogm_mesh::pipeline::{vectorize, Objects, VectorizeOptions};
use ogm_mesh::Guides;
use ogm_raster::{Image, Mask};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/shapes")
        .join(name)
}

/// IoU of the rendered alpha (≥ 128) against the mask after the default fit, and the
/// number of meshes.
fn fitted_coverage(name: &str, split: bool) -> (f64, usize) {
    let image = Image::load(fixture(&format!("{name}.png"))).expect("fixture photo");
    let mask = Mask::load_for(fixture(&format!("{name}_mask.png")), &image).expect("mask");
    let mut options = VectorizeOptions::default();
    options.init.split = split;
    let masks = [mask.clone()];
    let done = vectorize(
        &image,
        Objects::Masks(&masks),
        &Guides::default(),
        &options,
        |_| ControlFlow::Continue(()),
    )
    .expect("vectorizes");
    let render = done.artwork.render_at_scale(1.0).expect("renders");
    let c = coverage(&render, &mask).expect("same size");
    for o in &done.objects {
        if done.objects.len() > 1 {
            let part = o.part.as_ref().expect("each mesh is a part of the split");
            assert_eq!(part.parts, done.objects.len());
        }
    }
    (c.iou, done.objects.len())
}

#[test]
fn a_stick_figure_is_split_and_covered_without_spill() {
    // Without the split one Coons patch folds over the gaps between the limbs.
    let (whole, one) = fitted_coverage("stick", false);
    assert_eq!(one, 1);
    assert!(whole < 0.9, "unsplit IoU {whole}");
    let (iou, parts) = fitted_coverage("stick", true);
    assert!(parts >= 5, "{parts} parts (head, body, arms, legs)");
    assert!(iou >= 0.97, "split IoU {iou}");
}

#[test]
fn a_star_is_split_and_covered_without_spill() {
    let (iou, parts) = fitted_coverage("star", true);
    assert!(parts >= 2, "{parts} parts");
    assert!(iou >= 0.97, "split IoU {iou}");
}
