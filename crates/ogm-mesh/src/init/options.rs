//! The initialisation's vocabulary: its options ([`InitOptions`]), what it warns about
//! ([`InitWarning`]) and what it returns ([`Initial`]).

use std::fmt;
use std::sync::Arc;

use glam::DVec2;
use ogm_raster::{ForegroundOptions, Mask};

use super::boundary::{BoundaryFit, BoundaryOptions};
use crate::{MeshError, MeshObject};

/// Options of [`initial_object_with`](super::initial_object_with); [`InitOptions::validate`]
/// checks their ranges.
#[derive(Clone, Debug, PartialEq)]
pub struct InitOptions {
    /// Evenly spaced patches along `u` (clicks add lines), 1 to [`MAX_GRID_SIDE`].
    /// Default 10 ([`InitOptions::DEFAULT_GRID`]).
    pub cols: usize,
    /// Evenly spaced patches along `v`, 1 to [`MAX_GRID_SIDE`]. Default 10.
    pub rows: usize,
    /// Take `cols × rows` as the most patches rather than the exact grid: an object (or
    /// the frame) whose sides cannot carry it gets the largest grid they carry, with an
    /// [`InitWarning::GridReduced`], and a mask whose every part is too small for the grid
    /// keeps its parts of at least [`InitOptions::min_area`] (each part of several is
    /// reduced this way even when `false`). `ogm vectorize` sets it when `--grid` is not
    /// given. Default `false`: an object too small for the grid is an error.
    pub reduce_grid: bool,
    /// Tracing, smoothing, splitting and fitting of the boundary.
    pub boundary: BoundaryOptions,
    /// Fill a mask's holes (and inpaint the image there) with a warning; `false` refuses
    /// a mask with holes. Default true.
    pub fill_holes: bool,
    /// Smallest object, in pixels. Default 16.
    pub min_area: usize,
    /// Smallest mean patch side along the boundary, in pixels: a side of length `L` carries
    /// at most `L / min_patch_size` patches. Default 2.0.
    pub min_patch_size: f64,
    /// Smallest inscribed radius of the object (largest distance of an object pixel centre
    /// to a background pixel centre), in pixels. Default 1.5: one- and two-pixel-wide
    /// objects are refused.
    pub min_thickness: f32,
    /// Foreground colour estimation near the boundary.
    pub foreground: ForegroundOptions,
    /// Choose each object's grid from its size instead of `cols × rows`: about this many
    /// pixels a patch along each direction (the sides' mean length over it, rounded, at
    /// least 1 and at most what [`InitOptions::min_patch_size`] allows). Default `None`.
    pub patch_extent: Option<f64>,
    /// With a grid from [`InitOptions::patch_extent`] (the parts of a split object, and
    /// objects of a `--target-psnr` run): the most (px) the mesh's border may stray from
    /// the object's fitted outline, or [`InitOptions::BORDER_TOLERANCE_OF_SIZE`] of its
    /// size if that is more; a side pair whose grid leaves more gets more patches, up to
    /// what its shorter side carries (`init::single::grid_carrying_outline`). Each patch
    /// edge of the border is one Hermite cubic through the outline's points and tangents
    /// at the grid lines, so a wavy outline needs several edges a wave: a split part of a
    /// ragged mask given a 1×1 grid for its share of the points left its outline's lobes
    /// unpainted (`docs/init.md`, *Grids that carry the outline*). Default `Some(4.0)`
    /// ([`InitOptions::BORDER_TOLERANCE`]); the pipeline ignores it under a point or size
    /// budget, which the grids must not outgrow, and the regions of a photo, which a
    /// background mesh runs under, take `None`.
    pub border_tolerance: Option<f64>,
    /// Split an object whose single Coons patch would fold into parts that each mesh
    /// without folding (`init::split`, `docs/init.md`). Objects given corners by the guides
    /// are never split. Default true.
    pub split: bool,
    /// The most parts a split makes of one object, 2 to
    /// [`split::MAX_PARTS`](super::split::MAX_PARTS) (the default).
    pub max_parts: usize,
    /// How far (px) each part of a split object reaches under the parts painted after it,
    /// past the cut's own overlap: where cuts meet, or a cut meets the outline, the parts'
    /// outlines round their corners and left holes (a star, a ring, a letter). Default
    /// [`split::PART_REACH`](super::split::PART_REACH) (3); the regions of a photo, over a
    /// background mesh, take 0.
    pub part_reach: usize,
    /// How a split spends its cuts (at most `max_parts − 1`): on the part that folds most
    /// by area first (default true), or depth first, each cut's first part and its parts
    /// before its second (false: the regions of a photo, whose background runs under
    /// them). The two differ only when the cuts run out (`docs/init.md`, Coverage).
    pub cut_most_folded_first: bool,
}

/// The most patches along either side of a grid that [`InitOptions::validate`] accepts.
pub const MAX_GRID_SIDE: usize = 1000;

impl InitOptions {
    /// The default grid, `(cols, rows)`.
    pub const DEFAULT_GRID: (usize, usize) = (10, 10);

    /// The default [`InitOptions::border_tolerance`], px.
    pub const BORDER_TOLERANCE: f64 = 4.0;

    /// The border tolerance of an object (or part) larger than 400 px across: this
    /// fraction of its size, `√area`. A 2000 × 2000 px ragged blob split in 12 parts took
    /// 4,999 points and 2.7× the time of its 115 at a flat 4 px; with this, 3,756 points
    /// and 1.8× (`docs/init.md`, *Grids that carry the outline*).
    pub const BORDER_TOLERANCE_OF_SIZE: f64 = 0.01;

    /// The area below which a part of a mask is a speck that [`initial_objects`] drops
    /// (with a warning): the larger of [`InitOptions::min_area`] and the area of the
    /// smallest rectangle that carries the grid, `(cols·s)·(rows·s)` with `s` =
    /// [`InitOptions::min_patch_size`] (a part any smaller cannot have sides long enough
    /// for the grid's patches; a 1×1 grid with [`InitOptions::patch_extent`]).
    ///
    /// [`initial_objects`]: super::initial_objects
    pub fn speck_area(&self) -> usize {
        let s = self.min_patch_size;
        let (cols, rows) = match self.patch_extent {
            Some(_) => (1.0, 1.0),
            None => (self.cols as f64, self.rows as f64),
        };
        let grid = (cols * s) * (rows * s);
        self.min_area.max(grid.ceil() as usize)
    }

    /// Checks every field against its range (field docs).
    ///
    /// # Errors
    /// [`MeshError::InvalidOption`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), MeshError> {
        for (name, n) in [("init.cols", self.cols), ("init.rows", self.rows)] {
            if !(1..=MAX_GRID_SIDE).contains(&n) {
                return Err(MeshError::invalid_option(
                    name,
                    n,
                    "must be 1 to 1000 patches",
                ));
            }
        }
        if self.min_area == 0 {
            return Err(MeshError::invalid_option(
                "init.min_area",
                self.min_area,
                "must be at least 1 pixel",
            ));
        }
        if !(self.min_patch_size.is_finite() && self.min_patch_size > 0.0) {
            return Err(MeshError::invalid_option(
                "init.min_patch_size",
                self.min_patch_size,
                "must be a finite number > 0",
            ));
        }
        if !(self.min_thickness.is_finite() && self.min_thickness >= 0.0) {
            return Err(MeshError::invalid_option(
                "init.min_thickness",
                self.min_thickness,
                "must be a finite number >= 0",
            ));
        }
        if let Some(e) = self.patch_extent {
            if !(e.is_finite() && e >= self.min_patch_size) {
                return Err(MeshError::invalid_option(
                    "init.patch_extent",
                    e,
                    "must be a finite number of pixels >= min_patch_size",
                ));
            }
        }
        if let Some(t) = self.border_tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(MeshError::invalid_option(
                    "init.border_tolerance",
                    t,
                    "must be a finite number of pixels > 0",
                ));
            }
        }
        if !(2..=super::split::MAX_PARTS).contains(&self.max_parts) {
            return Err(MeshError::invalid_option(
                "init.max_parts",
                self.max_parts,
                "must be 2 to 16",
            ));
        }
        self.boundary.validate()
    }
}

impl Default for InitOptions {
    fn default() -> Self {
        Self {
            cols: Self::DEFAULT_GRID.0,
            rows: Self::DEFAULT_GRID.1,
            reduce_grid: false,
            boundary: BoundaryOptions::default(),
            fill_holes: true,
            min_area: 16,
            min_patch_size: 2.0,
            min_thickness: 1.5,
            foreground: ForegroundOptions::default(),
            patch_extent: None,
            border_tolerance: Some(Self::BORDER_TOLERANCE),
            split: true,
            max_parts: super::split::MAX_PARTS,
            part_reach: super::split::PART_REACH,
            cut_most_folded_first: true,
        }
    }
}

/// Where an object's mask came from: the `k`-th mask given (counted from 0), or a label
/// of a label image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectSource {
    /// The mask at this index of the list given.
    Mask(usize),
    /// The mask of this label value.
    Label(u32),
    /// The region at this index of the photo's regions in paint order
    /// ([`region_masks`](super::region_masks)).
    Region(usize),
    /// The spot at this index of the photo's spots, worst first (`docs/regions.md`, Spots).
    Spot(usize),
    /// The image's alpha channel, cutting the object out (no mask given).
    Alpha,
}

impl fmt::Display for ObjectSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Mask(k) => write!(f, "mask {}", k + 1),
            Self::Label(l) => write!(f, "label {l}"),
            Self::Region(k) => write!(f, "region {}", k + 1),
            Self::Spot(k) => write!(f, "spot {}", k + 1),
            Self::Alpha => write!(f, "the alpha channel"),
        }
    }
}

/// Something the initialisation did that the user should know about.
#[derive(Clone, Debug, PartialEq)]
pub enum InitWarning {
    /// The mask had holes; they were filled and the image inpainted there.
    HolesFilled {
        /// Number of holes.
        holes: usize,
        /// Pixels filled.
        pixels: usize,
    },
    /// The object touches the image border; its boundary follows the image edge there.
    TouchesBorder,
    /// Parts of a mask too small for the grid were dropped
    /// ([`InitOptions::speck_area`]).
    SmallPartsDropped {
        /// The mask they were parts of.
        source: ObjectSource,
        /// Number of parts dropped.
        parts: usize,
        /// Their pixels, all together.
        pixels: usize,
        /// The largest one's pixels.
        largest: usize,
        /// The area below which a part is dropped, pixels.
        threshold: usize,
    },
    /// Many masks (or labels) had no part big enough for the grid: all their parts were
    /// dropped, said once instead of a [`InitWarning::SmallPartsDropped`] each (an
    /// anti-aliased label image has a label for every colour its blended edges take).
    MasksDropped {
        /// How many masks were dropped.
        masks: usize,
        /// Whether they were all labels of a label image.
        labels: bool,
        /// Their parts, all together.
        parts: usize,
        /// Their pixels, all together.
        pixels: usize,
        /// The largest part's pixels.
        largest: usize,
        /// The area below which a part is dropped, pixels.
        threshold: usize,
    },
    /// A side could not be fitted within the tolerance with the allowed segments.
    Tolerance {
        /// `"top"`, `"right"`, `"bottom"` or `"left"`.
        side: &'static str,
        /// The error reached, pixels.
        max_error: f64,
    },
    /// The Coons patch folds (its Jacobian changes sign) away from its corners (see
    /// [`CORNER_ZONE`](super::CORNER_ZONE)): the object is far from convex, consider other corners or
    /// sub-objects.
    Folded {
        /// The folded fraction of the parameter square (corner zones excluded).
        fraction: f64,
    },
    /// A part of a split object still folds as [`InitWarning::Folded`] says: the split
    /// lowered the object's fold but did not remove it here. (Guide corners, the remedy of
    /// an unsplit object's fold, turn the split off.)
    PartFolded {
        /// The folded fraction of the part's parameter square (corner zones excluded).
        fraction: f64,
    },
    /// The object was split into parts (its Coons patch folds), but the parts, fitted,
    /// drew it worse as a cut-out than its one mesh did, which was kept
    /// (`docs/init.md`, Objects of any shape, 8).
    SplitNotKept {
        /// How many parts the split made.
        parts: usize,
    },
    /// One of several objects was too small for the grid asked for and got a coarser one.
    GridReduced {
        /// The grid asked for, `(cols, rows)`.
        from: (usize, usize),
        /// The grid it got.
        to: (usize, usize),
    },
    /// A click could not be placed (outside the patch, or too close to an existing line).
    ClickIgnored {
        /// The click.
        at: DVec2,
        /// Why.
        reason: String,
    },
}

impl InitWarning {
    /// Whether the warning names the mask (or masks) it is about, so that it needs no
    /// object to say where it belongs: dropped specks, dropped masks.
    pub fn names_its_mask(&self) -> bool {
        matches!(
            self,
            Self::SmallPartsDropped { .. } | Self::MasksDropped { .. }
        )
    }

    /// Whether the warning asks nothing of the user: a side fitted to within
    /// [`MINOR_SIDE_ERROR`] px (the 0.5 px tolerance missed on a hand-made mask's ragged
    /// outline), or a fold over less than [`MINOR_FOLD`] of the parameters (a sliver along
    /// the outline). `ogm vectorize` says these with `-v` only.
    pub fn is_minor(&self) -> bool {
        match self {
            Self::Tolerance { max_error, .. } => *max_error <= MINOR_SIDE_ERROR,
            Self::Folded { fraction } | Self::PartFolded { fraction } => *fraction < MINOR_FOLD,
            _ => false,
        }
    }
}

/// A side's largest distance to the outline, px, up to which its
/// [`InitWarning::Tolerance`] is minor: 4× the default tolerance; the five sample photos'
/// masks leave 0.51–0.88 px.
pub const MINOR_SIDE_ERROR: f64 = 2.0;

/// The fold fraction under which [`InitWarning::Folded`] is minor: 0.1 % of the
/// parameters (the apple's mask: 0.03 %, some 50 px along its 1,400 px outline).
pub const MINOR_FOLD: f64 = 0.001;

impl fmt::Display for InitWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::HolesFilled { holes, pixels } => write!(
                f,
                "the mask has {holes} hole(s) ({pixels} px): filled, image inpainted there"
            ),
            Self::TouchesBorder => write!(
                f,
                "the object touches the image border: its boundary follows the image edge"
            ),
            Self::SmallPartsDropped {
                source,
                parts,
                pixels,
                largest,
                threshold,
            } => {
                write!(
                    f,
                    "{source}: dropped {parts} part(s) of under {threshold} px (the largest \
                     {largest} px, {pixels} px in all)"
                )
            }
            Self::MasksDropped {
                masks,
                labels,
                parts,
                pixels,
                largest,
                threshold,
            } => {
                let what = if *labels { "labels" } else { "masks" };
                write!(
                    f,
                    "{masks} {what} had no part of {threshold} px or more and were dropped \
                     ({parts} parts of at most {largest} px, {pixels} px in all)"
                )?;
                if *labels {
                    write!(
                        f,
                        "; an anti-aliased label image has a label for each colour of its \
                         blended edges: paint each object in one flat colour"
                    )?;
                }
                Ok(())
            }
            Self::Tolerance { side, max_error } => write!(
                f,
                "{side} side fitted to {max_error:.2} px only (tolerance not met)"
            ),
            // Under the split's threshold a fold is a sliver along the outline (`docs/init.md`):
            // said as one (it read "0.0 %"), with two digits that show its size.
            Self::Folded { fraction } if *fraction < super::split::MIN_SPLIT_FOLD => write!(
                f,
                "the Coons patch folds over {:.2} % of its parameters (a sliver along the \
                 outline); give corners to remove the fold",
                fraction * 100.0
            ),
            Self::Folded { fraction } => write!(
                f,
                "the Coons patch folds over {:.1} % of its parameters; give corners to remove \
                 the fold",
                fraction * 100.0
            ),
            Self::PartFolded { fraction } => write!(
                f,
                "the Coons patch of this part still folds over {:.1} % of its parameters after \
                 the object's split (guide corners would turn the split off; --no-split keeps \
                 the object whole)",
                fraction * 100.0
            ),
            Self::SplitNotKept { parts } => write!(
                f,
                "its split into {parts} parts (which fold less) drew it worse than one mesh: \
                 kept as one mesh"
            ),
            Self::GridReduced { from, to } => write!(
                f,
                "too small for a {}x{} grid: meshed with {}x{}",
                from.0, from.1, to.0, to.1
            ),
            Self::ClickIgnored { at, reason } => {
                write!(f, "click at ({:.1}, {:.1}) ignored: {reason}", at.x, at.y)
            }
        }
    }
}

/// An initialised object: the mesh with its boundary, the boundary fit, and warnings.
#[derive(Clone, Debug)]
pub struct Initial {
    /// The mesh and its boundary.
    pub object: MeshObject,
    /// The boundary fit (`None` for the whole-frame rectangle).
    pub fit: Option<BoundaryFit>,
    /// The object's mask (holes filled) the colours were estimated on.
    pub mask: Option<Mask>,
    /// The mask (or label) the object is a part of, when it came from one of several.
    pub source: Option<ObjectSource>,
    /// What the user should know.
    pub warnings: Vec<InitWarning>,
    /// Set when the object is one part of a shape split because one Coons patch over it
    /// would fold (`init::split`).
    pub part: Option<Part>,
}

/// One part of an object that was split into parts which each mesh without folding
/// (`docs/init.md`, "Objects of any shape").
#[derive(Clone, Debug)]
pub struct Part {
    /// This part's number, from 0, in paint order.
    pub index: usize,
    /// How many parts the object was split into.
    pub parts: usize,
    /// The fraction of the parameter square where the single Coons patch over the whole
    /// object folded (what made it split); for an object split on its halved mask
    /// (`init::split` module docs, 6), that of the halved mask's patch.
    pub fold_before: f64,
    /// The fraction where this part's Coons patch folds (0 when it does not).
    pub fold_after: f64,
    /// The whole object's mask (holes filled): the foreground estimate that the part is
    /// fitted to is made on it, so the cuts between parts are not treated as object
    /// borders.
    pub object_mask: Arc<Mask>,
}
