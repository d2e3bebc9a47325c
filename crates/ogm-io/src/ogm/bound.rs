//! Steps chosen per file: the coarsest [`Quantization`] whose decoded artwork renders within
//! a stated distance of the unquantised one (`docs/format.md`, *Steps chosen per file*).
//!
//! The default steps keep the worst fitted sample mesh within the bound, so most files have
//! room to spare, and where the room is differs from file to file (a smooth crop's α and
//! tangents cost nothing to the render; a masked photo's colour derivatives do). From the
//! default, each round coarsens by one level (doubles the step of) the one group —
//! position, tangent, α, colour, colour derivative, and the twists where a mesh has them —
//! whose coarsening gives the smallest file still within the bound, until none does; a group
//! that once leaves the bound is not tried again (coarser steps only add error). If the
//! default itself is outside the bound, every step is first refined a level at a time (at
//! most [`MAX_REFINE`] levels) until it is inside.
//!
//! The distance is the bound the default steps were chosen by (`docs/format.md`):
//!
//! ```text
//! mean Δ = (1 / 3N) Σ_pixels Σ_c | q8(α·c) − q8(α′·c′) |   (8-bit levels)
//! ```
//!
//! over the `N` pixels of the object (given, or those the unquantised artwork paints: alpha
//! ≥ ½), both renders composited
//! over black and rounded to 8 bits as a viewer shows them ([`mean_level_difference`](super::mean_level_difference)),
//! and optionally the loss of PSNR against the photo on those pixels. Renders are made at
//! the canvas's own scale, or, on a canvas of more than [`LossBound::max_pixels`] pixels,
//! at the scale that brings it within them, the photo area-averaged to that size and the
//! object made of the pixels whose footprint it touches (so no thin object vanishes), at that
//! size: a mean difference and a PSNR are ratios of an error to an area, and an edge moved
//! by `δ` canvas pixels moves `s·δ` pixels along a perimeter `s` times shorter on an area
//! `s²` times smaller, so both are about the same at any scale `s` (measured in
//! `docs/format.md`); the bound is then kept with a margin, [`REDUCED_MARGIN`].
//!
//! The search is made first on renders of at most [`LossBound::search_pixels`] (65,536)
//! pixels — the *quick judge*, a quarter of a 600 × 400 canvas' pixels, with the same
//! bound and margin — and its choice is then measured once at the scale above (the *full
//! judge*) and kept if it is within the bound there. Where the quick judge finds even the
//! default steps outside the bound, the full judge measures them too and the quick judge is
//! calibrated by the two figures (`Judge::calibrate`) before it searches; a choice the full
//! judge refuses calibrates it again for one more search ([`QUICK_ROUNDS`]). If no choice
//! holds, the full judge makes the search alone.
//! So the file kept always holds the bound as the full judge measures it; the quick judge
//! only saves the renders of most trials, and may choose a slightly larger file than the
//! full judge would (measured in `docs/format.md`).
//!
//! An artwork whose every number already lies on a step lattice (a decoded `.ogm` file) is
//! encoded on those steps, without loss and without a search; and a chosen step is made
//! canonical (raised while the decoded numbers stay on its lattice), so that
//! `.ogm → .ogm.json → .ogm` gives the same bytes.

use ogm_mesh::{metrics, Artwork, MAX_RENDER_SIDE};
use ogm_raster::Image;
use rayon::prelude::*;

use super::judge::{reduced_size, Judge, Trial};
use super::{from_ogm_bytes, to_ogm, Quantization, MAX_EXPONENT, MIN_EXPONENT};
use crate::IoError;

/// Most levels [`coarsest_within`] refines every step by when the default steps are
/// outside the bound.
pub const MAX_REFINE: i8 = 6;

/// The fraction of the bound [`coarsest_within`] keeps in reserve when it measures at a
/// reduced scale: 5 % (module docs; measured in `docs/format.md`).
pub(crate) const REDUCED_MARGIN: f64 = 0.05;

/// Most searches [`coarsest_within`] makes with the quick judge, each calibrated by the
/// full judge's measure of the last one's choice, before the full judge searches alone.
const QUICK_ROUNDS: usize = 2;

/// How far quantisation may move an artwork's render ([`coarsest_within`]).
#[derive(Clone, Copy, Debug)]
pub struct LossBound<'a> {
    /// Largest mean difference, 8-bit levels per channel, between the decoded and the
    /// unquantised render (module docs). Default [`LossBound::DEFAULT_MEAN_LEVELS`].
    pub mean_levels: f64,
    /// The photo the artwork was fitted to (its canvas size) and the largest PSNR loss on
    /// the object's pixels, dB; `None`: the render difference alone.
    pub photo: Option<(&'a Image, f64)>,
    /// The object's pixels (a flag a pixel of the canvas, row-major), where both measures
    /// are taken; `None`: the pixels the unquantised artwork paints (alpha ≥ ½).
    pub object: Option<&'a [bool]>,
    /// Most pixels a render of the search takes: a larger canvas is measured at the scale
    /// that brings it within them (module docs). Default [`LossBound::DEFAULT_MAX_PIXELS`].
    pub max_pixels: usize,
    /// Most pixels the search's trials are rendered at first: its choice is then measured
    /// once at [`LossBound::max_pixels`] scale and kept if it is within the bound there;
    /// if not, the search is made again at that scale (module docs). Default
    /// [`LossBound::DEFAULT_SEARCH_PIXELS`]; at least `max_pixels`: one search.
    pub search_pixels: usize,
}

impl LossBound<'_> {
    /// The bound the default steps were chosen by: a mean of 0.25 levels.
    pub const DEFAULT_MEAN_LEVELS: f64 = 0.25;
    /// The PSNR loss the default steps were chosen by: 0.1 dB.
    pub const DEFAULT_PSNR_LOSS: f64 = 0.1;
    /// Renders of at most 262,144 pixels (e.g. 627 × 418, 512 × 512): a photo up to that
    /// size (the bundled 600 × 400 one) is measured at its own scale; a larger canvas at a
    /// reduced one. A trial's cost follows the pixels rendered (the renderer
    /// tessellates the whole canvas), so a bound in pixels bounds the search's time.
    pub const DEFAULT_MAX_PIXELS: usize = 1 << 18;
    /// Trials of at most 65,536 pixels (e.g. 313 × 209 for a 600 × 400 canvas).
    pub const DEFAULT_SEARCH_PIXELS: usize = 1 << 16;
}

impl Default for LossBound<'_> {
    fn default() -> Self {
        Self {
            mean_levels: Self::DEFAULT_MEAN_LEVELS,
            photo: None,
            object: None,
            max_pixels: Self::DEFAULT_MAX_PIXELS,
            search_pixels: Self::DEFAULT_SEARCH_PIXELS,
        }
    }
}

/// What [`coarsest_within`] chose.
#[derive(Clone, Debug, PartialEq)]
pub struct Chosen {
    /// The steps.
    pub quantization: Quantization,
    /// The `.ogm` file at those steps.
    pub bytes: Vec<u8>,
    /// Its mean render difference, 8-bit levels ([`LossBound::mean_levels`]).
    pub mean_levels: f64,
    /// Its PSNR loss on the photo, dB, if one was given and the object has a pixel to
    /// measure it on.
    pub psnr_loss: Option<f64>,
    /// Whether the bound holds (false only if even [`MAX_REFINE`] levels finer did not
    /// reach it; the finest steps tried are then kept).
    pub within: bool,
    /// Whether the artwork already lay on these steps (a decoded `.ogm` file): encoded
    /// without loss, no search made.
    pub exact: bool,
}

/// The coarsest steps within `bound` (module docs) and the file they make.
///
/// # Errors
/// As [`to_ogm`] (an artwork it cannot encode), and [`IoError::Invalid`] if it cannot be
/// rendered or the photo is not of the canvas size.
pub fn coarsest_within(art: &Artwork, bound: &LossBound<'_>) -> Result<Chosen, IoError> {
    let (w, h) = (art.width as usize, art.height as usize);
    if let Some(object) = bound.object {
        if object.len() != w * h {
            return Err(IoError::invalid(
                "object",
                format!("{} flags for a {w}x{h} canvas", object.len()),
            ));
        }
    }
    if let Some((photo, _)) = bound.photo {
        if (photo.width(), photo.height()) != (w, h) {
            return Err(IoError::invalid(
                "photo",
                format!(
                    "{}x{} is not the canvas's {w}x{h}",
                    photo.width(),
                    photo.height()
                ),
            ));
        }
    }
    // A decoded file is re-encoded exactly, on its own steps: no loss a second time. Only
    // steps the search could have chosen count (no finer than `MAX_REFINE` levels below
    // the default): an artwork of f32 samples on a binary grid lies on some very fine
    // lattice, and is searched like any other.
    let finest = Quantization::DEFAULT.shifted(-MAX_REFINE).to_array();
    if let Some(q) = lattice(art, Quantization::DEFAULT)
        .filter(|q| q.to_array().iter().zip(finest).all(|(&e, f)| e >= f))
    {
        return Ok(Chosen {
            quantization: q,
            bytes: to_ogm(art, &q)?,
            mean_levels: 0.0,
            psnr_loss: Some(0.0).filter(|_| bound.photo.is_some()),
            within: true,
            exact: true,
        });
    }
    let full = reduced_size(w, h, bound.max_pixels);
    let quick = reduced_size(w, h, bound.search_pixels.min(bound.max_pixels));
    let at_full = full == (w, h);
    let margin = if at_full { 1.0 } else { 1.0 - REDUCED_MARGIN };
    // The photo's error at full scale, which a judge at a reduced size takes as its base
    // (`Judge::new`): at the canvas's own size, the full judge's; on a larger canvas, on
    // the given object, measured once (rendered in runs of rows).
    let (judge, full_mse) = if at_full {
        let judge = Judge::new(art, bound, full, margin, None)?;
        let base = judge.as_ref().and_then(|j| j.base);
        (judge, base)
    } else {
        let full_mse = match (bound.photo, bound.object) {
            (Some((photo, _)), Some(object)) if w.max(h) <= MAX_RENDER_SIDE => Some(
                metrics::compare_render(&art.meshes, photo, Some(object), |_| {})
                    .map(|m| m.rmse * m.rmse)
                    .map_err(|e| IoError::invalid("photo", e.to_string()))?,
            ),
            _ => None,
        };
        (Judge::new(art, bound, full, margin, full_mse)?, full_mse)
    };
    // No pixel to measure on (an artwork that paints nothing opaque, an empty object): no
    // measure can hold the steps, so they stay the default ones.
    let Some(judge) = judge else {
        return Ok(Chosen {
            quantization: Quantization::DEFAULT,
            bytes: to_ogm(art, &Quantization::DEFAULT)?,
            mean_levels: 0.0,
            psnr_loss: None,
            within: true,
            exact: false,
        });
    };
    // The quick search, its choice then measured once by the full judge: kept if within.
    // If the quick judge finds even the default steps outside the bound, they are measured
    // by the full judge too and the quick judge is calibrated by the two figures
    // ([`Judge::calibrate`]) before it searches, from finer steps if need be; a choice
    // the full judge finds outside calibrates it again for a second search
    // ([`QUICK_ROUNDS`]). If no choice holds, the full judge searches alone.
    let mut first = None;
    if quick != full {
        if let Some(mut fast) = Judge::new(art, bound, quick, margin, full_mse)? {
            let quick_default = fast.trial(art, Quantization::DEFAULT)?;
            // Finer steps than the default only where the full judge finds it outside: a
            // file finer than one within is no gain.
            let mut refine = false;
            if !fast.within(&quick_default) {
                let default = judge.trial(art, Quantization::DEFAULT)?;
                fast.calibrate(&quick_default, &default);
                refine = !judge.within(&default);
                first = Some(default);
            }
            for _ in 0..QUICK_ROUNDS {
                let found = search(&fast, art, refine, Some(quick_default.clone()))?;
                if !found.within {
                    break;
                }
                // (The default steps measured at full scale already are not rendered again.)
                let t = match first.as_ref().filter(|d| d.q == found.trial.q) {
                    Some(d) => d.clone(),
                    None => judge.measure(found.trial.q, found.trial.bytes.clone())?,
                };
                if judge.within(&t) {
                    return chosen(t, true);
                }
                fast.calibrate(&found.trial, &t);
            }
        }
    }
    let found = search(&judge, art, true, first)?;
    chosen(found.trial, found.within)
}

/// What [`search`] found.
struct Found {
    /// The last trial within the bound (or the finest tried).
    trial: Trial,
    /// Whether it is within (false only if even the finest steps tried were not).
    within: bool,
}

/// The module docs' search with `judge`: the default steps (their trial `default` if made
/// already; with `refine`, refined until within, at most [`MAX_REFINE`] levels), then
/// rounds of one group coarsened.
fn search(
    judge: &Judge<'_, '_>,
    art: &Artwork,
    refine: bool,
    default: Option<Trial>,
) -> Result<Found, IoError> {
    let trial = |q: Quantization| judge.trial(art, q);
    let mut best = match default {
        Some(t) => t,
        None => trial(Quantization::DEFAULT)?,
    };
    let mut finer = 0;
    while refine && !judge.within(&best) && finer < MAX_REFINE {
        finer += 1;
        best = trial(Quantization::DEFAULT.shifted(-finer))?;
    }
    if !judge.within(&best) {
        return Ok(Found {
            trial: best,
            within: false,
        });
    }
    let twists = art
        .meshes
        .iter()
        .flat_map(|m| m.points())
        .any(|p| p.m_uv != glam::DVec2::ZERO || p.c_uv != glam::DVec3::ZERO);
    let mut groups: Vec<usize> = (0..if twists { 7 } else { 5 }).collect();
    loop {
        // The round's candidates are tried in parallel, then taken in group order, so the
        // choice does not depend on the thread count.
        let trials: Vec<Option<Trial>> = groups
            .par_iter()
            .map(|&g| coarser(best.q, g).map(trial).transpose())
            .collect::<Result<_, _>>()?;
        let mut round: Option<Trial> = None;
        let mut failed = Vec::new();
        for (&g, t) in groups.iter().zip(trials) {
            match t {
                Some(t) if judge.within(&t) => {
                    if t.bytes.len() < best.bytes.len()
                        && round.as_ref().is_none_or(|r| t.bytes.len() < r.bytes.len())
                    {
                        round = Some(t);
                    }
                }
                _ => failed.push(g),
            }
        }
        groups.retain(|g| !failed.contains(g));
        match round {
            Some(t) => best = t,
            None => {
                return Ok(Found {
                    trial: best,
                    within: true,
                })
            }
        }
    }
}

/// `q` with group `g` (file order: position, tangent, α, colour, colour derivative,
/// geometric twist, colour twist) one level coarser, or `None` at [`MAX_EXPONENT`].
fn coarser(q: Quantization, g: usize) -> Option<Quantization> {
    let mut e = q.to_array();
    if e[g] >= MAX_EXPONENT {
        return None;
    }
    e[g] += 1;
    Quantization::from_array(e).ok()
}

/// The choice made of trial `t`, its steps made canonical: each group's exponent raised to
/// the coarsest whose lattice still holds every decoded value (the same numbers, so the
/// same render), so that the decoded file, encoded again ([`lattice`]), gives these bytes.
fn chosen(t: Trial, within: bool) -> Result<Chosen, IoError> {
    let decoded = from_ogm_bytes(&t.bytes)?;
    let q = lattice(&decoded, Quantization::DEFAULT).unwrap_or(t.q);
    let bytes = match q == t.q {
        true => t.bytes,
        false => to_ogm(&decoded, &q)?,
    };
    Ok(Chosen {
        quantization: q,
        bytes,
        mean_levels: t.mean,
        psnr_loss: t.psnr_loss,
        within,
        exact: false,
    })
}

/// The steps on whose lattice every number of `art` lies exactly, each group's the
/// coarsest (up to [`MAX_EXPONENT`]; a group of zeros only keeps its exponent in `keep`),
/// or `None` if some number needs a step finer than [`MIN_EXPONENT`] (a fitted mesh's
/// numbers do: they are not multiples of any such power of two).
pub(crate) fn lattice(art: &Artwork, keep: Quantization) -> Option<Quantization> {
    // Per group (file order), the largest `e` with every value a multiple of `2^e`.
    let mut e: [Option<i32>; 7] = [None; 7];
    let mut take = |g: usize, x: f64| {
        if x != 0.0 {
            let k = lowest_bit(x);
            e[g] = Some(e[g].map_or(k, |m: i32| m.min(k)));
        }
    };
    for p in art.meshes.iter().flat_map(|m| m.points()) {
        for x in p.pos.to_array() {
            take(0, x);
        }
        for x in p.m_u.to_array().into_iter().chain(p.m_v.to_array()) {
            take(1, x);
        }
        take(2, p.alpha_u);
        take(2, p.alpha_v);
        for x in p.color.to_array() {
            take(3, x);
        }
        for x in p.c_u.to_array().into_iter().chain(p.c_v.to_array()) {
            take(4, x);
        }
        for x in p.m_uv.to_array() {
            take(5, x);
        }
        for x in p.c_uv.to_array() {
            take(6, x);
        }
    }
    let mut out = keep.to_array();
    for (o, k) in out.iter_mut().zip(e) {
        if let Some(k) = k {
            if k < i32::from(MIN_EXPONENT) {
                return None;
            }
            *o = k.min(i32::from(MAX_EXPONENT)) as i8;
        }
    }
    Quantization::from_array(out).ok()
}

/// The exponent of the lowest set bit of finite, non-zero `x`: the largest `k` with
/// `x / 2^k` an integer (`x = m · 2^k`, `m` odd); very small for a number with a full
/// mantissa. Not finite: `i32::MIN` (on no lattice).
fn lowest_bit(x: f64) -> i32 {
    if !x.is_finite() {
        return i32::MIN;
    }
    let bits = x.abs().to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i32;
    let mantissa = bits & ((1u64 << 52) - 1);
    match exponent {
        // Subnormal: `mantissa · 2^−1074`.
        0 => mantissa.trailing_zeros() as i32 - 1074,
        _ => (mantissa | (1u64 << 52)).trailing_zeros() as i32 + exponent - 1075,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lowest_bit_is_the_step_a_number_is_a_multiple_of() {
        assert_eq!(lowest_bit(1.0), 0);
        assert_eq!(lowest_bit(-3.0), 0);
        assert_eq!(lowest_bit(12.0), 2);
        assert_eq!(lowest_bit(0.75), -2);
        assert_eq!(lowest_bit(2f64.powi(-30)), -30);
        assert_eq!(lowest_bit(f64::from_bits(1)), -1074);
        assert_eq!(lowest_bit(f64::NAN), i32::MIN);
        // A decimal is no dyadic number: its lowest bit is far below any step.
        assert!(lowest_bit(0.1) < -50);
    }

    #[test]
    fn a_mesh_on_a_lattice_gives_its_steps_and_a_fitted_one_none() {
        let mut mesh = ogm_mesh::samples::curved(2, 2, 32.0);
        let art = Artwork::single(64, 64, mesh.clone());
        let q = Quantization::DEFAULT.shifted(-2);
        let decoded = from_ogm_bytes(&to_ogm(&art, &q).unwrap()).unwrap();
        let l = lattice(&decoded, Quantization::DEFAULT).unwrap();
        // Each group at least as coarse as the steps it was written at, and exact.
        for (a, b) in l.to_array().iter().zip(q.to_array()) {
            assert!(*a >= b);
        }
        assert_eq!(
            from_ogm_bytes(&to_ogm(&decoded, &l).unwrap()).unwrap(),
            decoded
        );
        mesh.point_mut(1, 1).color.x = 0.1;
        assert_eq!(
            lattice(&Artwork::single(64, 64, mesh), Quantization::DEFAULT),
            None
        );
    }
}
