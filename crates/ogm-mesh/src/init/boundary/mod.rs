//! An object's boundary as four Bézier sides (paper Sec. 4.3): tracing, smoothing,
//! splitting at four corners along the principal axes, least-squares cubic B-spline fitting.
//!
//! Frame and orientation: image coordinates, `x` right, `y` down. A boundary polygon here is
//! closed (last vertex joins the first) and has positive shoelace area in that frame (the
//! object lies to the right of the direction of travel: clockwise on screen), like
//! [`ogm_raster::Contour`]. Walking it from the top-left corner one meets top-right,
//! bottom-right, bottom-left; the sides of the [`CoonsPatch`] are then `top` (TL → TR),
//! `right` (TR → BR), `bottom` (BL → BR, walked backwards) and `left` (TL → BL, backwards),
//! so the patch is not mirrored: `∂C/∂u × ∂C/∂v > 0` like the image frame's `x × y`.

use glam::DVec2;
use ogm_geom::{BezierSpline, CoonsPatch};
use ogm_raster::ContourOptions;

use crate::MeshError;

mod corners;
mod polygon;
mod spline_fit;

use self::corners::split_sides_snapped;
pub use self::corners::{principal_axes, split_sides};
pub use self::polygon::{
    gaussian_closed, resample_closed, sharp_corners, sharpen_corners, signed_area, smooth_closed,
    smooth_keeping_corners, trace_boundary, SHARP_TURN,
};
pub use self::spline_fit::fit_side;

/// Options of [`fit_boundary`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryOptions {
    /// Tracing of a mask's outer contour (marching squares on the smoothed mask).
    pub contour: ContourOptions,
    /// The traced polygon is resampled at this arc-length spacing (pixels) before smoothing.
    /// Default 1.0.
    pub spacing: f64,
    /// σ (pixels of arc length) of the Gaussian that smooths the resampled polygon; 0 keeps
    /// it. A circle of radius `R` shrinks by about `σ²/(2R)`. Default 2.0.
    pub smooth_sigma: f64,
    /// Largest distance (pixels) from a smoothed boundary point to its side's fitted
    /// spline. Default 0.5.
    pub tolerance: f64,
    /// Most Bézier segments per side; if the tolerance is not met with this many, the
    /// best fit is kept (its error is reported). Default 48.
    pub max_segments: usize,
    /// Principal axes are used only when `(λ₁ − λ₂)/(λ₁ + λ₂)` of the boundary's second
    /// moments exceeds this; rounder objects take the image axes, so the split of a
    /// near-circle does not spin with pixel noise. Default 0.05 (axis ratio ≈ 1.05).
    pub isotropy: f64,
    /// An outline with one to four convex sharp corners (a quarter disk cut out by the
    /// frame's corner, a triangle, a box) gets a patch corner on each, however far from the
    /// automatic corners; otherwise (and with `false`) only an automatic corner near a sharp
    /// one moves onto it (`docs/init.md`, the corner rule). Default true; false for the
    /// regions of a photo, where a background mesh runs under every outline
    /// ([`crate::RegionOptions`]), and turned off for a mask or label that meets another
    /// (their shared borders' sharp corners are T-junctions).
    pub all_sharp_corners: bool,
}

impl BoundaryOptions {
    /// Checks the fields' ranges: tolerance and spacing finite and `> 0`, σ finite and
    /// `≥ 0`, at least one segment per side, isotropy finite in `[0, 1)`.
    ///
    /// # Errors
    /// [`MeshError::InvalidOption`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), MeshError> {
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(self.tolerance) {
            return Err(MeshError::invalid_option(
                "init.boundary.tolerance",
                self.tolerance,
                "must be a finite number > 0",
            ));
        }
        if !positive(self.spacing) {
            return Err(MeshError::invalid_option(
                "init.boundary.spacing",
                self.spacing,
                "must be a finite number > 0",
            ));
        }
        if !(self.smooth_sigma.is_finite() && self.smooth_sigma >= 0.0) {
            return Err(MeshError::invalid_option(
                "init.boundary.smooth_sigma",
                self.smooth_sigma,
                "must be a finite number >= 0",
            ));
        }
        if self.max_segments == 0 {
            return Err(MeshError::invalid_option(
                "init.boundary.max_segments",
                self.max_segments,
                "must be at least 1",
            ));
        }
        if !(self.isotropy.is_finite() && (0.0..1.0).contains(&self.isotropy)) {
            return Err(MeshError::invalid_option(
                "init.boundary.isotropy",
                self.isotropy,
                "must be in [0, 1)",
            ));
        }
        Ok(())
    }
}

impl Default for BoundaryOptions {
    fn default() -> Self {
        Self {
            contour: ContourOptions::default(),
            spacing: 1.0,
            smooth_sigma: 2.0,
            tolerance: 0.5,
            max_segments: 48,
            isotropy: 0.05,
            all_sharp_corners: true,
        }
    }
}

/// The frame the automatic corners are chosen in: centroid and two orthonormal axes with
/// the standard deviations of the shape along them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes {
    /// Centroid of the enclosed area.
    pub centre: DVec2,
    /// The `u` axis (`x ≥ 0` component): the principal axis closer to the image's `x`, or
    /// the image's `x` for a near-isotropic shape.
    pub u: DVec2,
    /// The `v` axis, `u` turned by +90° in the `y`-down frame (`(−u.y, u.x)`).
    pub v: DVec2,
    /// Standard deviation of the area along `u`.
    pub su: f64,
    /// Standard deviation of the area along `v`.
    pub sv: f64,
    /// `(λ₁ − λ₂)/(λ₁ + λ₂)` of the central second moments (0 for a disk).
    pub anisotropy: f64,
}

/// How well one side was fitted.
#[derive(Clone, Debug, PartialEq)]
pub struct SideFit {
    /// The fitted side, oriented as the Coons patch needs it.
    pub spline: BezierSpline,
    /// Largest distance (pixels) from a smoothed boundary point of this side to the spline.
    pub max_error: f64,
    /// Mean of those distances.
    pub mean_error: f64,
}

/// A boundary split into four fitted sides and the Coons patch they bound.
#[derive(Clone, Debug)]
pub struct BoundaryFit {
    /// The Coons patch of the four sides.
    pub patch: CoonsPatch,
    /// Fits of `top`, `right`, `bottom`, `left`.
    pub sides: [SideFit; 4],
    /// The corners TL, TR, BR, BL (on the smoothed boundary).
    pub corners: [DVec2; 4],
    /// The smoothed polygon that was fitted.
    pub smoothed: Vec<DVec2>,
    /// The frame the corners were chosen in.
    pub axes: Axes,
}

impl BoundaryFit {
    /// Total Bézier segments over the four sides.
    pub fn segment_count(&self) -> usize {
        self.sides.iter().map(|s| s.spline.num_segments()).sum()
    }

    /// `(max, mean)` distance from each point of `polygon` (e.g. the traced contour) to the
    /// nearest of the four fitted sides.
    pub fn distance_to(&self, polygon: &[DVec2]) -> (f64, f64) {
        let mut max: f64 = 0.0;
        let mut sum = 0.0;
        for &p in polygon {
            let d = self
                .sides
                .iter()
                .map(|s| s.spline.nearest(p, 1e-6).1)
                .fold(f64::INFINITY, f64::min);
            max = max.max(d);
            sum += d;
        }
        (max, sum / polygon.len().max(1) as f64)
    }
}

/// The whole automatic (or corner-guided) boundary pipeline on a closed polygon (e.g. a
/// traced contour): smoothing that keeps sharp corners ([`resample_closed`],
/// [`sharp_corners`], [`smooth_keeping_corners`]; without sharp corners it is
/// [`smooth_closed`]), axes ([`principal_axes`]), four sides ([`split_sides`], automatic
/// corners moved to nearby sharp ones), a fit per side ([`fit_side`]) and their Coons
/// patch.
pub fn fit_boundary(
    polygon: &[DVec2],
    corners: Option<[DVec2; 4]>,
    options: &BoundaryOptions,
) -> Result<BoundaryFit, MeshError> {
    options.validate()?;
    let mut poly = polygon.to_vec();
    if signed_area(&poly) < 0.0 {
        poly.reverse();
    }
    // Sharp corners of the outline (a star's points, a box's corners) are put back where
    // their sides meet (the traced contour cuts them off), kept through the smoothing, and
    // become patch corners where one is near an automatic corner.
    let (resampled, h) = resample_closed(&poly, options.spacing);
    let sharp = sharp_corners(&resampled, h);
    let resampled = sharpen_corners(&resampled, h, &sharp);
    let smoothed = smooth_keeping_corners(&resampled, h, options.smooth_sigma, &sharp);
    let axes = principal_axes(&smoothed, options.isotropy)?;
    let (sides, corners) =
        split_sides_snapped(&smoothed, corners, &axes, &sharp, options.all_sharp_corners)?;
    let fits = sides.map(|s| fit_side(&s, options.tolerance, options.max_segments));
    let [t, r, b, l] = fits.clone().map(|f| f.spline);
    let patch = CoonsPatch::try_new(t, r, b, l, 1e-9)?;
    Ok(BoundaryFit {
        patch,
        sides: fits,
        corners,
        smoothed,
        axes,
    })
}
