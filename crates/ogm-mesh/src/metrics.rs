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
///
/// # Errors
/// [`MeshError::SizeMismatch`] for images or a mask of different sizes, a rendered image
/// without RGB, or no pixel to compare.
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
    let mut c = Comparison::new(reference, mask, rendered.channels())?;
    c.add_rows(0, rendered.data());
    c.finish()
}

/// [`compare`] of `meshes` rendered at scale 1 on `reference`'s canvas, made in runs of
/// rows ([`crate::Renderer`]) so that no float copy of the whole render is held; `each`
/// sees every run (straight-alpha RGBA floats, in order), e.g. to encode it. A run is
/// compared (and given to `each`) while the next renders (`rayon::join`), since the
/// comparison is serial (a 12-megapixel artwork: 2.0 → 1.85 s for the render and compare).
/// The runs are compared in order, so the figures are the same.
///
/// # Errors
/// As [`crate::Renderer::new`] and [`Comparison`].
pub fn compare_render(
    meshes: &[crate::GradientMesh],
    reference: &Image,
    mask: Option<&[bool]>,
    mut each: impl FnMut(&[f32]) + Send,
) -> Result<Metrics, MeshError> {
    let (w, h) = (reference.width(), reference.height());
    let renderer = crate::Renderer::new(meshes, &crate::RenderOptions::at_scale(w, h, 1.0))?;
    let mut c = Comparison::new(reference, mask, 4)?;
    let step = 16 * crate::Renderer::ROW_ALIGN;
    // The run rendered last, waiting to be compared: (its first row, its pixels).
    let mut last: Option<(usize, Vec<f32>)> = None;
    let mut compare = |run: Option<(usize, Vec<f32>)>| {
        if let Some((y0, rows)) = run {
            c.add_rows(y0, &rows);
            each(&rows);
        }
    };
    for y0 in (0..h).step_by(step) {
        let run = last.take();
        let (rows, ()) = rayon::join(|| renderer.render_rows(y0, y0 + step), || compare(run));
        last = Some((y0, rows));
    }
    compare(last);
    c.finish()
}

/// [`compare`] row by row, for renders made in pieces ([`crate::Renderer::render_rows`]):
/// the same sums in the same order, so the same figures.
pub struct Comparison<'a> {
    reference: &'a Image,
    mask: Option<&'a [bool]>,
    channels: usize,
    n: usize,
    e: f64,
    sq: f64,
    abs: [f64; 3],
}

impl<'a> Comparison<'a> {
    /// Starts a comparison with `reference` on `mask`'s pixels, for rendered rows of
    /// `channels` samples a pixel (3 or 4).
    ///
    /// # Errors
    /// [`MeshError::SizeMismatch`] for a mask of another size or fewer than 3 channels.
    pub fn new(
        reference: &'a Image,
        mask: Option<&'a [bool]>,
        channels: usize,
    ) -> Result<Self, MeshError> {
        let (w, h) = (reference.width(), reference.height());
        if mask.is_some_and(|m| m.len() != w * h) {
            return Err(MeshError::SizeMismatch(format!(
                "mask does not have {w}x{h} pixels"
            )));
        }
        if channels < 3 {
            return Err(MeshError::SizeMismatch(
                "the rendered image must be RGB or RGBA".into(),
            ));
        }
        Ok(Self {
            reference,
            mask,
            channels,
            n: 0,
            e: 0.0,
            sq: 0.0,
            abs: [0.0; 3],
        })
    }

    /// Adds rendered rows starting at row `y0` (whole rows, `channels` samples a pixel);
    /// rows past the reference's end are ignored.
    pub fn add_rows(&mut self, y0: usize, rows: &[f32]) {
        let (w, h) = (self.reference.width(), self.reference.height());
        let (rc, oc) = (self.reference.channels(), self.channels);
        // Grey (and grey + alpha) references: the one channel is R, G and B.
        let channel = |c: usize| if rc < 3 { 0 } else { c };
        let first = (y0 * w).min(w * h);
        let count = (rows.len() / oc).min(w * h - first);
        let reference = &self.reference.data()[first * rc..(first + count) * rc];
        for (k, (a, b)) in reference
            .chunks_exact(rc)
            .zip(rows.chunks_exact(oc))
            .enumerate()
        {
            if self.mask.is_some_and(|m| !m[first + k]) {
                continue;
            }
            let alpha = if oc == 4 { b[3].clamp(0.0, 1.0) } else { 1.0 };
            let mut d2 = 0.0;
            for c in 0..3 {
                let d = quantize_u8(a[channel(c)]) as f64 - quantize_u8(b[c] * alpha) as f64;
                d2 += d * d;
                self.abs[c] += d.abs();
            }
            self.e += d2.sqrt();
            self.sq += d2;
            self.n += 1;
        }
    }

    /// The figures over the rows added.
    ///
    /// # Errors
    /// [`MeshError::Object`] if no pixel was compared (an empty mask).
    pub fn finish(self) -> Result<Metrics, MeshError> {
        let n = self.n;
        if n == 0 {
            return Err(MeshError::Object(
                "no pixels to compare: the mask is empty".into(),
            ));
        }
        let nf = n as f64;
        let rmse = (self.sq / (3.0 * nf)).sqrt();
        Ok(Metrics {
            pixels: n,
            e_px: self.e / nf,
            rmse,
            psnr: if rmse > 0.0 {
                20.0 * (255.0 / rmse).log10()
            } else {
                f64::INFINITY
            },
            mae: self.abs.map(|s| s / nf),
        })
    }
}

/// How a rendered mesh's alpha covers an object mask (issue 18's measure): pixels painted
/// outside the mask, mask pixels missed, and their intersection over union.
///
/// A pixel is painted when its 8-bit alpha is at least 128 (`α ≥ 127.5/255`):
/// `outside = |A \ M|`, `missed = |M \ A|`, `IoU = |A ∩ M| / |A ∪ M|` (1 when both are
/// empty).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coverage {
    /// Painted pixels outside the mask.
    pub outside: usize,
    /// Mask pixels left unpainted.
    pub missed: usize,
    /// Pixels of the mask.
    pub mask: usize,
    /// Intersection over union of the painted pixels and the mask.
    pub iou: f64,
}

/// [`Coverage`] of `mask` by the alpha channel of `rendered` (RGBA, the mask's size).
///
/// # Errors
/// [`MeshError::SizeMismatch`] if `rendered` has no alpha channel or another size.
pub fn coverage(rendered: &Image, mask: &ogm_raster::Mask) -> Result<Coverage, MeshError> {
    if rendered.channels() != 4
        || rendered.width() != mask.width()
        || rendered.height() != mask.height()
    {
        return Err(MeshError::SizeMismatch(format!(
            "coverage needs an RGBA render of the mask's size ({}x{}), got {}x{} with {} \
             channels",
            mask.width(),
            mask.height(),
            rendered.width(),
            rendered.height(),
            rendered.channels()
        )));
    }
    let (mut both, mut outside, mut missed) = (0usize, 0usize, 0usize);
    for (px, &m) in rendered.data().chunks_exact(4).zip(mask.data()) {
        let painted = quantize_u8(px[3]) >= 128;
        match (painted, m) {
            (true, true) => both += 1,
            (true, false) => outside += 1,
            (false, true) => missed += 1,
            (false, false) => {}
        }
    }
    let union = both + outside + missed;
    Ok(Coverage {
        outside,
        missed,
        mask: both + missed,
        iou: if union == 0 {
            1.0
        } else {
            both as f64 / union as f64
        },
    })
}

/// The fraction of a mesh's parameter domain where it folds: over `n × n` cell centres
/// `(u, v)` of every patch, those with `det(∂P/∂u, ∂P/∂v) ≤ 0` (paper Sec. 4.2: a folded
/// patch paints a region twice), the patches weighted equally.
pub fn fold_fraction(mesh: &crate::GradientMesh, n: usize) -> f64 {
    let n = n.max(1);
    let mut folded = 0usize;
    for r in 0..mesh.rows() {
        for c in 0..mesh.cols() {
            let p = mesh.patch_geometry(c, r);
            for j in 0..n {
                for i in 0..n {
                    let (u, v) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
                    if p.deriv_u(u, v).perp_dot(p.deriv_v(u, v)) <= 0.0 {
                        folded += 1;
                    }
                }
            }
        }
    }
    folded as f64 / (mesh.patch_count() * n * n) as f64
}
