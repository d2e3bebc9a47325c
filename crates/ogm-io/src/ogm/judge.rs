//! How [`coarsest_within`](super::coarsest_within) measures a trial (`bound`'s module docs):
//! the decoded file rendered at one size against the unquantised artwork, as the mean
//! difference of the shown 8-bit levels and the loss of PSNR against the photo.

use std::sync::Mutex;

use ogm_mesh::{metrics, Artwork, RenderOptions, Renderer, MAX_RENDER_SIDE};
use ogm_raster::{quantize_u8, Image};

use super::bound::LossBound;
use super::{from_ogm_bytes, to_ogm, Quantization};
use crate::IoError;

/// The least share of a reduced pixel's footprint that makes it part of a reduced object
/// (`bound`'s module docs): above the area weights' rounding, far below any real overlap.
const TOUCHED: f32 = 1e-4;

/// The PSNR of 8-bit rounding noise, `10·log10(255² · 12)` ≈ 58.9 dB (uniform error of
/// ±½ level): a PSNR above it counts as it in the loss, so that a render that matches its
/// photo exactly (a uniform image: infinite PSNR) does not make every step "lose" an
/// infinite number of dB to differences smaller than the 8-bit file itself shows.
pub(crate) const PSNR_CEILING: f64 = 58.92;

/// The mean absolute difference, 8-bit levels per channel, of two straight-alpha RGBA
/// renders of one size on the pixels `on` marks, each composited over black and rounded
/// to 8 bits (`bound`'s module docs).
///
/// # Panics
/// If the images are not RGBA of one size or `on` is not one flag a pixel.
pub fn mean_level_difference(a: &Image, b: &Image, on: &[bool]) -> f64 {
    assert!(a.channels() == 4 && b.channels() == 4, "RGBA renders");
    assert_eq!(a.data().len(), b.data().len(), "renders of one size");
    assert_eq!(on.len() * 4, a.data().len(), "a flag a pixel");
    let shown = |p: &[f32], c: usize| f64::from(quantize_u8(p[c] * p[3].clamp(0.0, 1.0)));
    let (mut sum, mut n) = (0.0, 0usize);
    for ((p, q), _) in a
        .data()
        .chunks_exact(4)
        .zip(b.data().chunks_exact(4))
        .zip(on)
        .filter(|(_, &m)| m)
    {
        for c in 0..3 {
            sum += (shown(p, c) - shown(q, c)).abs();
        }
        n += 3;
    }
    sum / n.max(1) as f64
}

/// One candidate's figures: bytes, mean difference, PSNR loss.
#[derive(Clone)]
pub(super) struct Trial {
    pub(super) q: Quantization,
    pub(super) bytes: Vec<u8>,
    pub(super) mean: f64,
    pub(super) psnr_loss: Option<f64>,
}

/// What a search measures a trial by, at one render size (module docs): the unquantised
/// render, the pixels measured, the photo at that size and its error there, the bound's
/// margin.
pub(super) struct Judge<'b, 'p> {
    bound: &'b LossBound<'p>,
    size: (usize, usize),
    options: RenderOptions,
    reference: Image,
    on: Vec<bool>,
    /// The photo at the render size.
    photo: Option<Image>,
    /// The unquantised render's mean squared error against the photo on the measured
    /// pixels, at this size and at full scale, 8-bit levels².
    pub(super) base: Option<f64>,
    full_base: Option<f64>,
    /// The share of the bound a trial must keep within: 1, or `1 − REDUCED_MARGIN` when
    /// the full judge measures a reduced canvas (the quick judge then keeps the same).
    margin: f64,
    /// What this judge's mean difference and PSNR loss are taken as a multiple of, to
    /// stand for the full judge's ([`Judge::calibrate`]); 1 until calibrated.
    scale: (f64, f64),
    /// The steps measured so far and their trials: a search after a calibration tries
    /// many of the steps the one before did, and a trial's figures do not depend on the
    /// calibration (only [`Judge::within`] does).
    measured: Mutex<Vec<Trial>>,
}

impl<'b, 'p> Judge<'b, 'p> {
    /// The judge of `art` at `size` (`full_mse`: the photo's error at full scale, the base
    /// of a reduced size's PSNR loss), or `None` if it has no pixel to measure on.
    pub(super) fn new(
        art: &Artwork,
        bound: &'b LossBound<'p>,
        size: (usize, usize),
        margin: f64,
        full_mse: Option<f64>,
    ) -> Result<Option<Self>, IoError> {
        let (w, h) = (art.width as usize, art.height as usize);
        let (rw, rh) = size;
        let reduced = size != (w, h);
        let options = RenderOptions::fit(w as f64, h as f64, rw, rh);
        let reference = render_with(art, &options, size)?;
        let on: Vec<bool> = match bound.object {
            Some(object) if reduced => {
                let flags = object.iter().map(|&m| f32::from(u8::from(m))).collect();
                let flags = Image::try_from_vec(w, h, 1, flags)
                    .map_err(|e| IoError::invalid("object", e.to_string()))?;
                flags
                    .resampled(rw, rh)
                    .data()
                    .iter()
                    .map(|&f| f > TOUCHED)
                    .collect()
            }
            Some(object) => object.to_vec(),
            None => reference
                .data()
                .chunks_exact(4)
                .map(|p| p[3] >= 0.5)
                .collect(),
        };
        if !on.contains(&true) {
            return Ok(None);
        }
        // The photo at the renders' size.
        let photo = bound.photo.map(|(photo, _)| {
            let rgb = photo.to_rgb();
            match reduced {
                true => rgb.resampled(rw, rh),
                false => rgb,
            }
        });
        let mut judge = Self {
            bound,
            size,
            options,
            reference,
            on,
            photo,
            base: None,
            full_base: None,
            margin,
            scale: (1.0, 1.0),
            measured: Mutex::new(Vec::new()),
        };
        judge.base = judge.mse(&judge.reference)?;
        // The error quantisation adds is measured at the renders' size, but the error it
        // adds to is the canvas's: averaging a photo down removes much of the fit's fine
        // residual and little of the smooth quantisation error, so a reduced base would
        // overstate the loss (the sky crop: 0.094 dB measured reduced, 0.056 dB at full
        // scale). The base at full scale is taken where the caller knows it (`full_mse`).
        judge.full_base = match (reduced, full_mse) {
            (true, Some(f)) => Some(f),
            _ => judge.base,
        };
        Ok(Some(judge))
    }

    /// The mean squared error against the photo on the object, levels² (floored at the
    /// 8-bit rounding noise's, [`PSNR_CEILING`]).
    fn mse(&self, r: &Image) -> Result<Option<f64>, IoError> {
        self.photo
            .as_ref()
            .map(|p| {
                metrics::compare(p, r, Some(&self.on))
                    .map(|m| m.rmse * m.rmse)
                    .map_err(|e| IoError::invalid("photo", e.to_string()))
            })
            .transpose()
    }

    /// Steps `q` tried: encoded, decoded, rendered and measured (once per judge).
    pub(super) fn trial(&self, art: &Artwork, q: Quantization) -> Result<Trial, IoError> {
        if let Some(t) = self.seen(q) {
            return Ok(t);
        }
        let bytes = to_ogm(art, &q)?;
        self.measure(q, bytes)
    }

    /// The trial of steps `q` if this judge has measured them.
    fn seen(&self, q: Quantization) -> Option<Trial> {
        let measured = self.measured.lock().unwrap_or_else(|e| e.into_inner());
        measured.iter().find(|t| t.q == q).cloned()
    }

    /// The file `bytes` (the artwork at steps `q`) decoded, rendered and measured (once per
    /// judge).
    pub(super) fn measure(&self, q: Quantization, bytes: Vec<u8>) -> Result<Trial, IoError> {
        if let Some(t) = self.seen(q) {
            return Ok(t);
        }
        let decoded = render_with(&from_ogm_bytes(&bytes)?, &self.options, self.size)?;
        let mean = mean_level_difference(&self.reference, &decoded, &self.on);
        // PSNR loss = 10·log10(MSE′ / MSE), the added error `MSE′_r − MSE_r` carried onto
        // the canvas's MSE.
        let floor = 255.0f64.powi(2) * 10f64.powf(-PSNR_CEILING / 10.0);
        let psnr_loss = match (self.base, self.full_base, self.mse(&decoded)?) {
            (Some(b), Some(f), Some(d)) => {
                Some(10.0 * ((f + d - b).max(floor) / f.max(floor)).log10())
            }
            _ => None,
        };
        let t = Trial {
            q,
            bytes,
            mean,
            psnr_loss,
        };
        let mut measured = self.measured.lock().unwrap_or_else(|e| e.into_inner());
        measured.push(t.clone());
        Ok(t)
    }

    /// Whether trial `t` keeps within the bound (with the judge's margin and scale).
    pub(super) fn within(&self, t: &Trial) -> bool {
        t.mean <= self.bound.mean_levels * self.margin * self.scale.0
            && match (self.bound.photo, t.psnr_loss) {
                (Some((_, most)), Some(loss)) => loss <= most * self.margin * self.scale.1,
                _ => true,
            }
    }

    /// Takes this judge's measures as standing for the full judge's in the ratio of their
    /// figures for the same steps, `mine` and `full`'s (each ratio within
    /// [`CALIBRATION`] and its inverse; 1 where a figure is too small to divide by):
    /// renders at a reduced size can differ from the full ones by a fifth either way on an
    /// artwork of many small meshes, whose edges the reduction blurs.
    pub(super) fn calibrate(&mut self, mine: &Trial, full: &Trial) {
        let ratio = |a: f64, b: f64| match b > 1e-9 && a > 1e-9 {
            true => (a / b).clamp(1.0 / CALIBRATION, CALIBRATION),
            false => 1.0,
        };
        let psnr = match (mine.psnr_loss, full.psnr_loss) {
            (Some(a), Some(b)) => ratio(a, b),
            _ => 1.0,
        };
        self.scale = (ratio(mine.mean, full.mean), psnr);
    }
}

/// The most [`Judge::calibrate`] scales a bound by, either way.
pub(super) const CALIBRATION: f64 = 2.0;

/// The render of `art` at `size` with `options`, RGBA.
fn render_with(
    art: &Artwork,
    options: &RenderOptions,
    (rw, rh): (usize, usize),
) -> Result<Image, IoError> {
    let renderer = Renderer::new(&art.meshes, options)
        .map_err(|e| IoError::invalid("artwork", e.to_string()))?;
    Image::try_from_vec(rw, rh, 4, renderer.render_rows(0, rh))
        .map_err(|e| IoError::invalid("artwork", e.to_string()))
}

/// The size a search renders a `w × h` canvas at: itself if it has at most `max_pixels`
/// pixels, else scaled by `s = √(max_pixels / (w·h))` (each side rounded down, at least 1;
/// a side held at 1 leaves the other the whole of `max_pixels`), and no side over the
/// renderer's [`MAX_RENDER_SIDE`].
pub(super) fn reduced_size(w: usize, h: usize, max_pixels: usize) -> (usize, usize) {
    let most = max_pixels.max(1);
    if w * h <= most && w.max(h) <= MAX_RENDER_SIDE {
        return (w, h);
    }
    let s = (most as f64 / (w as f64 * h as f64))
        .sqrt()
        .min(MAX_RENDER_SIDE as f64 / w.max(h) as f64);
    let side = |n: usize| ((n as f64 * s).floor() as usize).clamp(1, n);
    let (rw, rh) = (side(w), side(h));
    let rw = rw.min(most / rh).max(1);
    (rw, rh.min(most / rw).max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_large_canvas_is_measured_reduced_within_the_pixels() {
        assert_eq!(reduced_size(600, 400, 1 << 18), (600, 400));
        let (w, h) = reduced_size(4000, 3000, 1 << 18);
        assert!(w * h <= 1 << 18 && w * h > (1 << 18) * 99 / 100, "{w}x{h}");
        assert!((w as f64 / h as f64 - 4.0 / 3.0).abs() < 0.01, "{w}x{h}");
        assert_eq!(reduced_size(100_000, 2, 1000), (1000, 1));
        assert_eq!(reduced_size(40_000, 4, 1 << 18), (32_768, 3));
    }

    #[test]
    fn a_calibrated_judge_takes_its_figures_in_the_ratio_of_the_full_ones() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/meshes/export-coffee-10x10.ogm.json"
        );
        let art = crate::read_json(path).unwrap();
        let bound = LossBound::default();
        let mut judge = Judge::new(&art, &bound, (60, 40), 1.0, None)
            .unwrap()
            .unwrap();
        let t = |mean: f64| Trial {
            q: Quantization::DEFAULT,
            bytes: Vec::new(),
            mean,
            psnr_loss: None,
        };
        let edge = bound.mean_levels;
        assert!(judge.within(&t(edge)) && !judge.within(&t(edge * 1.01)));
        // This judge measured 0.3 where the full one measured 0.25: it overstates by 1.2.
        judge.calibrate(&t(0.3), &t(0.25));
        assert!(judge.within(&t(edge * 1.19)) && !judge.within(&t(edge * 1.21)));
        // At most `CALIBRATION` either way.
        judge.calibrate(&t(10.0), &t(1.0));
        assert!(judge.within(&t(edge * 1.99)) && !judge.within(&t(edge * 2.01)));
        judge.calibrate(&t(0.1), &t(1.0));
        assert!(judge.within(&t(edge * 0.49)) && !judge.within(&t(edge * 0.51)));
        // A figure too small to divide by leaves the bound as it is.
        judge.calibrate(&t(0.0), &t(1.0));
        assert!(judge.within(&t(edge)) && !judge.within(&t(edge * 1.01)));
    }

    #[test]
    fn mean_level_difference_counts_the_shown_levels_on_the_flagged_pixels() {
        let a = Image::try_from_vec(2, 1, 4, vec![0.5, 0.5, 0.5, 1.0, 0.2, 0.2, 0.2, 1.0]).unwrap();
        let b = Image::try_from_vec(2, 1, 4, vec![0.5, 0.5, 0.5, 1.0, 0.4, 0.2, 0.2, 1.0]).unwrap();
        assert_eq!(mean_level_difference(&a, &b, &[true, false]), 0.0);
        let d = mean_level_difference(&a, &b, &[false, true]);
        assert!((d - (102.0 - 51.0) / 3.0).abs() < 1e-9, "{d}");
    }
}
