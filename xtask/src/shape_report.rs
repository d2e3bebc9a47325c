//! `cargo xtask shape-report [IMAGES_DIR]`: how the meshes of masked objects cover their
//! masks (issue 18, `docs/init.md`): per object mask, the parts it was split into and their
//! grids, the fold fraction of the initial meshes and of the fitted ones, the pixels
//! painted outside the mask and missed (alpha ≥ 128), the IoU, and the fit's PSNR on the
//! mask, with and without the automatic split. `--pictures DIR` also writes each fitted
//! artwork (over dark grey, so that spill and gaps show) with its meshes drawn on it, as
//! `DIR/shape-NAME-{whole,split}.png`.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use ogm_mesh::metrics::{self, fold_fraction};
use ogm_mesh::pipeline::{vectorize, Objects, Vectorization, VectorizeOptions};
use ogm_mesh::{Guides, InitWarning};
use ogm_raster::{Image, Mask};

/// `(name, photo, mask)` of every masked photo under `dir`: `photos/X.png` with
/// `masks/X_mask.png` (the shared layout), and in the fixtures' layout `X.png` with
/// `masks/X_mask.png`, `guides/X.png`, `synthetic/X.png` and `shapes/X.png` with their
/// `X_mask.png` beside them.
fn cases(dir: &Path) -> Vec<(String, PathBuf, PathBuf)> {
    let mut cases = Vec::new();
    for (sub, masks) in [
        ("photos", "masks"),
        ("", "masks"),
        ("guides", "guides"),
        ("synthetic", "synthetic"),
        ("shapes", "shapes"),
    ] {
        for photo in crate::report::pngs(&dir.join(sub)) {
            let stem = photo.file_stem().unwrap().to_string_lossy().into_owned();
            let mask = dir.join(masks).join(format!("{stem}_mask.png"));
            if mask.exists() {
                cases.push((stem, photo, mask));
            }
        }
    }
    cases
}

/// One run's figures: parts, their grids, fold fractions (largest initial Coons-patch
/// warning, fitted meshes), coverage before and after the fit, PSNR on the mask.
struct Run {
    /// The fitted render over a dark grey ground with the meshes drawn on it.
    picture: Image,
    parts: usize,
    grids: String,
    coons_fold: f64,
    fitted_fold: f64,
    initial: metrics::Coverage,
    fitted: metrics::Coverage,
    psnr: f64,
    seconds: f64,
}

fn run(image: &Image, mask: &Mask, split: bool) -> Result<Run, String> {
    let masks = [mask.clone()];
    let mut options = VectorizeOptions::default();
    options.init.split = split;
    let go = |o: &VectorizeOptions| -> Result<Vectorization, String> {
        vectorize(image, Objects::Masks(&masks), &Guides::default(), o, |_| {
            ControlFlow::Continue(())
        })
        .map_err(|e| e.to_string())
    };
    let start = Instant::now();
    let fitted = go(&options)?;
    let seconds = start.elapsed().as_secs_f64();
    let mut o0 = options.clone();
    o0.fit.iterations = 0;
    let initial = go(&o0)?;
    let render = |v: &Vectorization| v.artwork.render_at_scale(1.0).map_err(|e| e.to_string());
    let (ri, rf) = (render(&initial)?, render(&fitted)?);
    // A part's fold is in its `Part` (parts under the split threshold do not warn).
    let coons_fold = fitted
        .objects
        .iter()
        .filter_map(|o| match &o.part {
            Some(p) => Some(p.fold_after),
            None => o.warnings.iter().find_map(|w| match w {
                InitWarning::Folded { fraction } => Some(*fraction),
                _ => None,
            }),
        })
        .fold(0.0, f64::max);
    let points: usize = fitted.artwork.point_count();
    let fitted_fold = fitted
        .artwork
        .meshes
        .iter()
        .map(|m| fold_fraction(m, 8) * m.points().len() as f64)
        .sum::<f64>()
        / points as f64;
    let grids = fitted
        .objects
        .iter()
        .map(|o| format!("{}x{}", o.grid.0, o.grid.1))
        .collect::<Vec<_>>()
        .join(" ");
    let mut ground = rf.clone();
    for px in ground.data_mut().chunks_exact_mut(4) {
        let a = px[3];
        for c in &mut px[..3] {
            *c = *c * a + 0.2 * (1.0 - a);
        }
        px[3] = 1.0;
    }
    let picture = ogm_mesh::overlay(
        &ground,
        &fitted.artwork.meshes,
        &ogm_mesh::OverlayOptions::default(),
    );
    Ok(Run {
        picture,
        parts: fitted.objects.len(),
        grids,
        coons_fold,
        fitted_fold,
        initial: metrics::coverage(&ri, mask).map_err(|e| e.to_string())?,
        fitted: metrics::coverage(&rf, mask).map_err(|e| e.to_string())?,
        psnr: metrics::compare(image, &rf, Some(mask.data()))
            .map_err(|e| e.to_string())?
            .psnr,
        seconds,
    })
}

#[allow(clippy::print_stdout)]
pub(crate) fn run_all(dir: &Path, pictures: Option<&Path>) -> Result<(), String> {
    println!(
        "| object | split | parts | grids | Coons fold % | fitted fold % | initial outside / missed / IoU | fitted outside / missed / IoU | PSNR dB | time s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (name, photo, mask) in cases(dir) {
        let e = |x: &dyn std::fmt::Display| format!("{name}: {x}");
        let image = Image::load(&photo).map_err(|x| e(&x))?;
        let mask = Mask::load_for(&mask, &image).map_err(|x| e(&x))?;
        for split in [false, true] {
            let r = run(&image, &mask, split).map_err(|x| e(&x))?;
            if let Some(out) = pictures {
                let kind = if split { "split" } else { "whole" };
                let path = out.join(format!("shape-{name}-{kind}.png"));
                ogm_io::write_png(&path, &r.picture).map_err(|x| e(&x))?;
            }
            println!(
                "| {name} | {} | {} | {} | {:.1} | {:.2} | {} / {} / {:.3} | {} / {} / {:.3} | {:.2} | {:.2} |",
                if split { "yes" } else { "no" },
                r.parts,
                r.grids,
                r.coons_fold * 100.0,
                r.fitted_fold * 100.0,
                r.initial.outside,
                r.initial.missed,
                r.initial.iou,
                r.fitted.outside,
                r.fitted.missed,
                r.fitted.iou,
                r.psnr,
                r.seconds
            );
        }
    }
    Ok(())
}
