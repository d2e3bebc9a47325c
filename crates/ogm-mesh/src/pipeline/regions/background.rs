//! Step 7 of the whole-photo pipeline (`super`, `docs/regions.md`, *Background refit*; off
//! by default, [`RegionOptions::refit_background`](crate::RegionOptions::refit_background)):
//! the background fitted again to what shows of it.
//!
//! The background is fitted first, to the whole photo, so that the layers can only improve
//! on it; but where the region meshes paint over it, its fit was spent on edges it does not
//! draw: around a dark disk on grey it rings. Once the region meshes are laid (before the
//! spots, which fade into what they are laid on), the pixels the other meshes cover more than half (alpha of their render over
//! [`COVERED`]) are filled in harmonically from the others (`ogm_raster::inpaint`; under an
//! anti-aliased edge that is the colour beyond the edge, which is what should show through
//! it), and the background is fitted to that image, warm from its fit, on the finest
//! level only. The new background is kept only if the artwork over it draws the photo
//! better (a smaller squared error on the whole frame), so the artwork is never worse than
//! before, nor than the single frame mesh.

use ogm_raster::{inpaint, FillOptions, Image, Mask};

use super::layers::Layers;
use crate::pipeline::ObjectReport;
use crate::render::{render, RenderOptions};
use crate::{GradientMesh, Initial, MeshError};

/// The alpha of the other meshes' render above which a pixel of the background is covered
/// (not fitted to the photo but to the fill): the owner rule of the layers (more than half).
/// On four photos 0.1, 0.9 and 0.999 gave −0.06 … +0.06 dB against it.
pub(super) const COVERED: f32 = 0.5;

/// The least part of the frame the background shows (not [`COVERED`]) for it to be fitted
/// again: on two photos whose meshes left it 0.06 % and 0.2 % of the frame the refit
/// changed the PSNR by less than 0.01 dB, for a third of a second each.
pub(super) const MIN_SHOWN: f64 = 0.01;

/// The harmonic fill's relative residual: the fit needs no finer fill (1e-3 gave the
/// PSNR of 1e-7 to 0.01 dB on four photos, in a third to a half of the time; 1e-2 lost
/// 0.03 dB on one).
pub(super) const FILL_TOLERANCE: f64 = 1e-3;

/// Refits the background of `layers` (made on `rgb`, the background's initial object
/// `initial`: the frame's Coons patch and mesh lines) with `fit` (the warm start and its
/// target), and keeps it if the artwork draws `rgb` better over it (module docs). Nothing
/// is done for an artwork of the background alone, or if the other meshes cover no pixel or
/// leave the background less than [`MIN_SHOWN`] of the frame.
///
/// # Errors
/// As [`render`] and `ogm_raster::inpaint` (neither fails on the pipeline's meshes).
pub(super) fn refit_background(
    layers: &mut Layers,
    rgb: &Image,
    initial: &Initial,
    fit: &dyn Fn(Initial, Image) -> Option<(GradientMesh, ObjectReport)>,
) -> Result<(), MeshError> {
    if layers.meshes.len() < 2 {
        return Ok(());
    }
    let (w, h) = (rgb.width(), rgb.height());
    let opts = RenderOptions {
        width: w,
        height: h,
        ..RenderOptions::default()
    };
    // The other meshes over transparent (straight alpha): the artwork is this over the
    // background (`over` is associative).
    let top = render(&layers.meshes[1..], &opts)?;
    let covered = Mask::from_fn(w, h, |x, y| top.data()[4 * (y * w + x) + 3] > COVERED);
    let shown = w * h - covered.count();
    if covered.is_empty() || (shown as f64) < MIN_SHOWN * (w * h) as f64 {
        return Ok(());
    }
    let fill = FillOptions {
        tolerance: FILL_TOLERANCE,
        ..FillOptions::default()
    };
    let target = inpaint(rgb, &covered, &fill)?;
    let Some((mesh, mut report)) = fit(warm_start(initial, &layers.meshes[0], w, h), target) else {
        return Ok(());
    };
    let before = over(
        &top,
        &render(std::slice::from_ref(&layers.meshes[0]), &opts)?,
    );
    let after = over(&top, &render(std::slice::from_ref(&mesh), &opts)?);
    if squared_error(&after, rgb) < squared_error(&before, rgb) {
        report.mask = None;
        layers.meshes[0] = mesh;
        layers.reports[0] = report;
        layers.canvas = after;
    }
    Ok(())
}

/// The initial object `initial` (the frame's) with the fitted background `mesh` as its
/// mesh: the border points' parameters along the frame's straight sides (`t = x/w` on the
/// top and bottom, `y/h` on the left and right; the rectangle's sides are linear in their
/// parameter) from where the fit left them.
fn warm_start(initial: &Initial, mesh: &GradientMesh, w: usize, h: usize) -> Initial {
    let (cols, rows) = (mesh.cols(), mesh.rows());
    let mut start = initial.clone();
    let o = &mut start.object;
    o.us = (0..=cols)
        .map(|i| mesh.point(i, 0).pos.x / w as f64)
        .collect();
    o.us_bottom = (0..=cols)
        .map(|i| mesh.point(i, rows).pos.x / w as f64)
        .collect();
    o.vs = (0..=rows)
        .map(|j| mesh.point(0, j).pos.y / h as f64)
        .collect();
    o.vs_right = (0..=rows)
        .map(|j| mesh.point(cols, j).pos.y / h as f64)
        .collect();
    o.mesh = mesh.clone();
    start
}

/// `top` (straight-alpha RGBA) over the opaque `under` (RGBA, alpha 1 but for rounding at
/// the frame's edge, composited over black as the layers are): RGB, channels in 0–1.
fn over(top: &Image, under: &Image) -> Vec<f32> {
    top.data()
        .chunks_exact(4)
        .zip(under.data().chunks_exact(4))
        .flat_map(|(t, u)| {
            let a = t[3];
            [0, 1, 2].map(|k| a * t[k] + (1.0 - a) * u[k] * u[3])
        })
        .collect()
}

/// `Σ ‖c − I‖²` of an RGB canvas against the photo (channels in 0–1), summed in order.
fn squared_error(canvas: &[f32], rgb: &Image) -> f64 {
    canvas
        .iter()
        .zip(rgb.data())
        .map(|(&c, &i)| f64::from(c - i).powi(2))
        .sum()
}
