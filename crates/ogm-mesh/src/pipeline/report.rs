//! What [`vectorize`](super::vectorize) returns: the artwork and a report per object.

use std::time::Duration;

use ogm_raster::{Image, Mask, PixelRect};

use super::{AdaptiveReport, RegionReport};
use crate::fit::LevelReport;
use crate::metrics::{self, Metrics};
use crate::{Artwork, InitWarning, MeshError, Part};

/// The result of [`vectorize`](super::vectorize).
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Vectorization {
    /// The fitted meshes on the image's canvas, in paint order.
    pub artwork: Artwork,
    /// One report per mesh of [`Vectorization::artwork`], in the same order.
    pub objects: Vec<ObjectReport>,
    /// The union of the objects' masks (holes filled), or `None` when the mesh covers the
    /// whole frame: the pixels the image-space error is measured on (`docs/metrics.md`).
    pub coverage: Option<Mask>,
    /// Wall time of the objects' initialisation (for a photo cut into regions, the
    /// background mesh is fitted meanwhile).
    pub init_time: Duration,
    /// Wall time of the whole call.
    pub total_time: Duration,
    /// What became of the photo's regions, with
    /// [`Objects::Regions`](super::Objects::Regions).
    pub regions: Option<RegionReport>,
}

impl Vectorization {
    /// The image-space error of `rendered` (the artwork rendered at scale 1) against
    /// `image` on the objects' pixels ([`Vectorization::coverage`]; [`metrics::compare`]).
    ///
    /// # Errors
    /// As [`metrics::compare`].
    pub fn metrics(&self, image: &Image, rendered: &Image) -> Result<Metrics, MeshError> {
        metrics::compare(image, rendered, self.coverage.as_ref().map(Mask::data))
    }

    /// LM iterations over all objects and levels.
    pub fn iterations(&self) -> usize {
        self.objects.iter().map(|o| o.iterations).sum()
    }
}

/// What happened to one object.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct ObjectReport {
    /// The fitted mesh's patches, `(cols, rows)` (clicks may add lines to the grid asked
    /// for).
    pub grid: (usize, usize),
    /// Its control points.
    pub points: usize,
    /// What the initialisation warns about.
    pub warnings: Vec<InitWarning>,
    /// The fit per pyramid level, coarsest first: iterations, energy before and after, why
    /// it stopped (energies of different levels are not comparable).
    pub levels: Vec<LevelReport>,
    /// LM iterations over all levels.
    pub iterations: usize,
    /// The object's mask (holes filled), `None` for the whole frame; the size of
    /// [`window`](Self::window) if there is one, else of the frame.
    pub mask: Option<Mask>,
    /// The rectangle of the frame the object was initialised and fitted in (its mask and a
    /// part's object mask are this window's pixels), `None` for the whole frame.
    pub window: Option<PixelRect>,
    /// Whether the observer stopped the fit.
    pub stopped: bool,
    /// What the adaptive refinement did, if it ran.
    pub adaptive: Option<AdaptiveReport>,
    /// Wall time of the object's fit (foreground estimate included, but for the parts of a
    /// split object, which share one made before their fits).
    pub fit_time: Duration,
    /// Set when the object is one part of a shape that was split (`docs/init.md`).
    pub part: Option<Part>,
}
