//! The project's image-space error measures, defined once (`docs/metrics.md`).
//!
//! Both images are quantised to 8-bit (`round(255·clamp(x, 0, 1))`, the stored sRGB
//! values); the rendered image is composited over black first, so a mask pixel the mesh
//! fails to cover counts as an error. Over the `n` pixels of the mask, with `Δ_c` the
//! per-channel difference in levels (0–255):
//!
//! ```text
//! E_px  = (1/n) Σ_px sqrt(Δ_r² + Δ_g² + Δ_b²)       (the paper's "/pixel", read literally)
//! RMSE  = sqrt((1/3n) Σ_px Σ_c Δ_c²)
//! PSNR  = 20·log10(255 / RMSE)  dB
//! MAE_c = (1/n) Σ_px |Δ_c|
//! ```

use ogm_raster::{quantize_u8, Image};

use crate::MeshError;

/// Image-space error of a render against its source, over a set of pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    /// Pixels compared.
    pub pixels: usize,
    /// Mean per-pixel Euclidean RGB distance, 0–255 levels.
    pub e_px: f64,
    /// Root mean square error over pixels and channels, levels.
    pub rmse: f64,
    /// Peak signal-to-noise ratio, dB (infinite for identical images).
    pub psnr: f64,
    /// Mean absolute error per channel (R, G, B), levels.
    pub mae: [f64; 3],
}

/// Compares `rendered` (RGB or RGBA; alpha composited over black) with `reference` (its
/// RGB channels, or its grey channel taken as R = G = B; alpha ignored) on the pixels where
/// `mask` is true (all pixels for `None`).
pub fn compare(
    reference: &Image,
    rendered: &Image,
    mask: Option<&[bool]>,
) -> Result<Metrics, MeshError> {
    let (w, h) = (reference.width(), reference.height());
    if rendered.width() != w || rendered.height() != h {
        return Err(MeshError::SizeMismatch(format!(
            "render is {}x{}, reference {w}x{h}",
            rendered.width(),
            rendered.height()
        )));
    }
    if mask.is_some_and(|m| m.len() != w * h) {
        return Err(MeshError::SizeMismatch(format!(
            "mask does not have {w}x{h} pixels"
        )));
    }
    if rendered.channels() < 3 {
        return Err(MeshError::SizeMismatch(
            "the rendered image must be RGB or RGBA".into(),
        ));
    }
    let (rc, oc) = (reference.channels(), rendered.channels());
    // Grey (and grey + alpha) references: the one channel is R, G and B.
    let channel = |c: usize| if rc < 3 { 0 } else { c };
    let (mut n, mut e, mut sq) = (0usize, 0.0f64, 0.0f64);
    let mut abs = [0.0f64; 3];
    for (k, (a, b)) in reference
        .data()
        .chunks_exact(rc)
        .zip(rendered.data().chunks_exact(oc))
        .enumerate()
    {
        if mask.is_some_and(|m| !m[k]) {
            continue;
        }
        let alpha = if oc == 4 { b[3].clamp(0.0, 1.0) } else { 1.0 };
        let mut d2 = 0.0;
        for c in 0..3 {
            let d = quantize_u8(a[channel(c)]) as f64 - quantize_u8(b[c] * alpha) as f64;
            d2 += d * d;
            abs[c] += d.abs();
        }
        e += d2.sqrt();
        sq += d2;
        n += 1;
    }
    if n == 0 {
        return Err(MeshError::SizeMismatch(
            "no pixels to compare (empty mask)".into(),
        ));
    }
    let nf = n as f64;
    let rmse = (sq / (3.0 * nf)).sqrt();
    Ok(Metrics {
        pixels: n,
        e_px: e / nf,
        rmse,
        psnr: if rmse > 0.0 {
            20.0 * (255.0 / rmse).log10()
        } else {
            f64::INFINITY
        },
        mae: abs.map(|s| s / nf),
    })
}
