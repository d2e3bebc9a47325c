//! Step 5 of the whole-photo pipeline (`super`, `docs/regions.md`): the fitted meshes
//! layered over the background's render, each region's mesh kept only where it lowers the
//! error of the pixels it paints.

use glam::DVec2;
use ogm_raster::{Image, Mask, PixelRect};
use rayon::prelude::*;

use super::spots::SpotCount;
use crate::metrics::compare_render;
use crate::pipeline::ObjectReport;
use crate::render::{render, RenderOptions};
use crate::{GradientMesh, MeshError};

/// An artwork's layers (module docs, step 5): its meshes in paint order with their reports,
/// points, and PSNR on the photo.
pub(super) struct Layers {
    pub(super) meshes: Vec<GradientMesh>,
    pub(super) reports: Vec<ObjectReport>,
    pub(super) points: usize,
    /// The PSNR on the photo ([`psnr_on`]), NaN where it is not measured.
    pub(super) psnr: f64,
    /// Per mesh fitted (the background first, kept or not): its points and the squared
    /// error it leaves on the pixels it draws on top (more than half covered), channels in
    /// 0–1.
    pub(super) need: Vec<(usize, f64)>,
    /// The artwork's render (RGB over black, channels in 0–1, the size of the photo the
    /// layers were made on).
    pub(super) canvas: Vec<f32>,
    /// Per pixel of the canvas, the mesh drawing on top of it (more than half covered):
    /// 0 the background, `j + 1` the `j`-th region mesh fitted.
    pub(super) owner: Vec<usize>,
    /// Spots found and kept (`spots`; their meshes are the last), none until
    /// [`add_spots`](super::spots::add_spots).
    pub(super) spots: SpotCount,
}

/// Layers the fitted meshes (background first): from the background's render, each
/// region's mesh in paint order is composited over what lies under it and kept if it lowers
/// the squared error of the pixels it paints by more than `point_cost` per control point
/// and, with a `budget`, if the artwork's points stay within it. With `measure`, each
/// mesh's error is counted (else 0). The PSNR is left NaN: it is measured once the spots
/// are laid too ([`psnr_on`]).
pub(super) fn layer(
    fitted: Vec<(GradientMesh, ObjectReport)>,
    budget: Option<usize>,
    rgb: &Image,
    measure: bool,
    point_cost: f64,
) -> Result<Layers, MeshError> {
    layer_on(fitted, budget, rgb, measure, point_cost, None)
}

/// The background mesh's render over black on a `width × height` canvas, RGB (the canvas
/// [`layer`] starts from).
pub(super) fn background_canvas(
    mesh: &GradientMesh,
    width: usize,
    height: usize,
) -> Result<Vec<f32>, MeshError> {
    let opts = RenderOptions {
        width,
        height,
        ..RenderOptions::default()
    };
    Ok(composite_opaque(&render(
        std::slice::from_ref(mesh),
        &opts,
    )?))
}

/// [`layer`], with the background's render ([`background_canvas`] of the first mesh) if it
/// is at hand.
pub(super) fn layer_on(
    mut fitted: Vec<(GradientMesh, ObjectReport)>,
    budget: Option<usize>,
    rgb: &Image,
    measure: bool,
    point_cost: f64,
    background: Option<Vec<f32>>,
) -> Result<Layers, MeshError> {
    let mut need: Vec<(usize, f64)> = fitted.iter().map(|f| (f.0.points().len(), 0.0)).collect();
    let (bg_mesh, mut bg_report) = fitted.remove(0);
    bg_report.mask = None;
    let mut canvas = match background {
        Some(canvas) => canvas,
        None => background_canvas(&bg_mesh, rgb.width(), rgb.height())?,
    };
    let mut owner = vec![0; rgb.width() * rgb.height()];
    let mut points = bg_mesh.points().len();
    let mut meshes = vec![bg_mesh];
    let mut reports = vec![bg_report];
    for (j, (mesh, mut report)) in fitted.into_iter().enumerate() {
        // A budget's shares round up to a patch's four points: the artwork keeps to it.
        if budget.is_some_and(|n| points + mesh.points().len() > n) {
            continue;
        }
        // A mesh that draws nothing on the canvas buys nothing.
        let Some((layer, at)) = render_on_box(&mesh, rgb.width(), rgb.height())? else {
            continue;
        };
        let gain = over_gain(&canvas, &layer, rgb, at);
        if gain > point_cost * mesh.points().len() as f64 {
            points += mesh.points().len();
            paint_over(
                &mut canvas,
                rgb.width(),
                &layer,
                at,
                Some((&mut owner, j + 1)),
            );
            // The mask and a split's object mask are in the region's window.
            report.mask = None;
            report.part = None;
            meshes.push(mesh);
            reports.push(report);
        }
    }
    if measure {
        let pixels = canvas.chunks_exact(3).zip(rgb.data().chunks_exact(3));
        for ((c, i), &o) in pixels.zip(&owner) {
            need[o].1 += (0..3).map(|k| f64::from(c[k] - i[k]).powi(2)).sum::<f64>();
        }
    }
    Ok(Layers {
        meshes,
        reports,
        points,
        psnr: f64::NAN,
        need,
        canvas,
        owner,
        spots: SpotCount::default(),
    })
}

/// The PSNR the summary gives (`docs/metrics.md`) of `meshes` (made on `rgb`): on the
/// photo `rgb` was resampled from, if it was (the meshes scaled onto its frame), else on
/// `rgb`.
pub(super) fn psnr_on(
    meshes: &[GradientMesh],
    rgb: &Image,
    photo: Option<(&Image, DVec2)>,
) -> Result<f64, MeshError> {
    Ok(match photo {
        None => compare_render(meshes, rgb, None, |_| {})?.psnr,
        Some((photo, scale)) => {
            let mut on_photo = meshes.to_vec();
            for m in &mut on_photo {
                m.map_geometry(scale, DVec2::ZERO);
            }
            compare_render(&on_photo, photo, None, |_| {})?.psnr
        }
    })
}

/// A render of part of a canvas and the canvas pixel of its top-left pixel.
pub(super) type Placed = (Image, (usize, usize));

/// `mesh` rendered (straight-alpha RGBA) on the box of its control polygons, grown by a
/// pixel for the anti-aliased edge, within a `width × height` canvas, and the box's top-left
/// pixel; `None` if the box misses the canvas or the mesh is not finite. The pixels of a
/// render of the whole canvas (up to the rounding of the shift), at the cost of the mesh's
/// size (each region's and
/// spot's mesh is rendered so to be layered).
pub(super) fn render_on_box(
    mesh: &GradientMesh,
    width: usize,
    height: usize,
) -> Result<Option<Placed>, MeshError> {
    let (lo, hi) = mesh.bounds();
    if !(lo.is_finite() && hi.is_finite()) {
        return Ok(None);
    }
    let clamp = |v: f64, n: usize| v.clamp(0.0, n as f64) as usize;
    let (x0, y0) = (
        clamp(lo.x.floor() - 1.0, width),
        clamp(lo.y.floor() - 1.0, height),
    );
    let (x1, y1) = (
        clamp(hi.x.ceil() + 1.0, width),
        clamp(hi.y.ceil() + 1.0, height),
    );
    if x1 <= x0 || y1 <= y0 {
        return Ok(None);
    }
    let mut local = mesh.clone();
    local.map_geometry(DVec2::ONE, -DVec2::new(x0 as f64, y0 as f64));
    let opts = RenderOptions {
        width: x1 - x0,
        height: y1 - y0,
        ..RenderOptions::default()
    };
    Ok(Some((
        render(std::slice::from_ref(&local), &opts)?,
        (x0, y0),
    )))
}

/// The RGB of a straight-alpha RGBA render over black (the background covers the frame, so
/// alpha is 1 but for anti-aliased edges' rounding).
fn composite_opaque(rgba: &Image) -> Vec<f32> {
    rgba.data()
        .chunks_exact(4)
        .flat_map(|p| [p[0] * p[3], p[1] * p[3], p[2] * p[3]])
        .collect()
}

/// How much compositing `layer` (straight-alpha RGBA, placed with its top-left pixel at
/// `at` of the canvas) over `canvas` (RGB, `image`'s size) lowers the squared error against
/// `image` (RGB): `Σ ‖c − I‖² − ‖α·l + (1 − α)·c − I‖²` over the pixels the layer paints,
/// channels in 0–1. Rows are summed in order (the same sum for any thread count).
pub(super) fn over_gain(canvas: &[f32], layer: &Image, image: &Image, at: (usize, usize)) -> f64 {
    let (img, w) = (image.data(), image.width());
    layer
        .data()
        .par_chunks(4 * layer.width())
        .enumerate()
        .map(|(y, row)| {
            let mut gain = 0.0f64;
            for (x, l) in row.chunks_exact(4).enumerate() {
                let a = l[3];
                if a <= 0.0 {
                    continue;
                }
                let i = 3 * ((y + at.1) * w + x + at.0);
                for c in 0..3 {
                    let before = canvas[i + c] - img[i + c];
                    let after = a * l[c] + (1.0 - a) * canvas[i + c] - img[i + c];
                    gain += (before * before - after * after) as f64;
                }
            }
            gain
        })
        .collect::<Vec<_>>()
        .into_iter()
        .sum()
}

/// Composites `layer` (straight-alpha RGBA, its top-left pixel at `at`) over `canvas` (RGB,
/// `width` pixels a row) in place; with an `owner` map (the canvas's size) and a mesh index
/// `j`, marks the pixels it covers more than half as drawn by mesh `j`.
pub(super) fn paint_over(
    canvas: &mut [f32],
    width: usize,
    layer: &Image,
    at: (usize, usize),
    mut owner: Option<(&mut [usize], usize)>,
) {
    for (p, l) in layer.data().chunks_exact(4).enumerate() {
        let a = l[3];
        let (x, y) = (p % layer.width() + at.0, p / layer.width() + at.1);
        let i = y * width + x;
        if a > 0.0 {
            for k in 0..3 {
                let c = &mut canvas[3 * i + k];
                *c = a * l[k] + (1.0 - a) * *c;
            }
        }
        if let Some((owner, j)) = owner.as_mut() {
            if a > 0.5 {
                owner[i] = *j;
            }
        }
    }
}

/// The squared error (channels in 0–1) the layers' render `canvas` leaves on the pixels of
/// `mask` (in `window`) grown by a pixel: the most a mesh fitted to the mask can lower the
/// error by ([`over_gain`]), since its outline runs along the mask's and it paints no pixel
/// beyond the anti-aliased one. A spot's part that cannot pay its points with it is not
/// fitted (`spots`: 8–31 % of the spot fits on seven photos, the same artworks; measured on
/// the part's own mask rather than its spot's since session 25, 6 % fewer fits on eight
/// photos, none of which paid), nor a region that the background alone leaves too little
/// to gain (`unfitted`).
pub(super) fn most_gain(mask: &Mask, window: PixelRect, canvas: &[f32], rgb: &Image) -> f64 {
    let grown = mask.dilate(1.0);
    let (w, lw) = (rgb.width(), window.width());
    let img = rgb.data();
    let mut sum = 0.0f64;
    for (i, _) in grown.data().iter().enumerate().filter(|(_, &m)| m) {
        let (x, y) = (window.x0 + i % lw, window.y0 + i / lw);
        let c = 3 * (y * w + x);
        for k in 0..3 {
            sum += f64::from(canvas[c + k] - img[c + k]).powi(2);
        }
    }
    sum
}
