//! The initial mesh of an object: a Coons patch around it, divided evenly, coloured from the
//! image (paper Sec. 4.3).
//!
//! For now the Coons patch is the object's bounding rectangle (the whole frame when there is
//! no mask); fitting the object's own boundary with Bézier sides replaces it (issue 5).

use glam::{DVec2, DVec3};
use ogm_geom::CoonsPatch;
use ogm_raster::{Image, Mask};

use crate::{GradientMesh, MeshError, MeshObject};

/// The rectangle `(x0, y0, x1, y1)` spanned by a mask's object pixels (pixel edges, so a
/// one-pixel mask spans one unit), or `None` for an empty mask.
pub fn mask_bounds(mask: &Mask) -> Option<(f64, f64, f64, f64)> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in 0..mask.height() {
        for x in 0..mask.width() {
            if mask.get(x, y) {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
            }
        }
    }
    (x0 != usize::MAX).then_some((x0 as f64, y0 as f64, x1 as f64, y1 as f64))
}

/// An evenly divided `cols × rows` mesh over the object (`object` mask, or the whole frame),
/// with colours sampled bilinearly from `image` at the mesh points and monotone colour
/// derivatives along the mesh lines (Sec. 3.1).
pub fn initial_mesh(
    image: &Image,
    object: Option<&Mask>,
    cols: usize,
    rows: usize,
) -> Result<GradientMesh, MeshError> {
    initial_object(image, object, cols, rows).map(|o| o.mesh)
}

/// [`initial_mesh`] with its boundary, ready for the fit.
pub fn initial_object(
    image: &Image,
    object: Option<&Mask>,
    cols: usize,
    rows: usize,
) -> Result<MeshObject, MeshError> {
    let (w, h) = (image.width(), image.height());
    if w == 0 || h == 0 {
        return Err(MeshError::SizeMismatch("the image is empty".into()));
    }
    let (x0, y0, x1, y1) = match object {
        None => (0.0, 0.0, w as f64, h as f64),
        Some(m) => {
            if m.width() != w || m.height() != h {
                return Err(MeshError::SizeMismatch(format!(
                    "mask is {}x{}, image {w}x{h}",
                    m.width(),
                    m.height()
                )));
            }
            mask_bounds(m).ok_or_else(|| MeshError::SizeMismatch("the mask is empty".into()))?
        }
    };
    let rgb = image.to_rgb();
    let color_at = |p: DVec2| {
        let mut s = [0.0f32; 3];
        rgb.sample_bilinear(p.x, p.y, &mut s);
        DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64)
    };
    let boundary = CoonsPatch::rect(x0, y0, x1, y1);
    let mesh = GradientMesh::even(&boundary, cols, rows, color_at)?;
    let us = (0..=cols).map(|i| i as f64 / cols as f64).collect();
    let vs = (0..=rows).map(|j| j as f64 / rows as f64).collect();
    Ok(MeshObject::new(mesh, boundary, us, vs))
}
