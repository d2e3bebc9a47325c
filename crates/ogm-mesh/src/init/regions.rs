//! A photo without a mask as regions to mesh (`docs/regions.md`): the photo segmented into
//! regions of coherent colour bounded by strong edges ([`ogm_raster::segment`]), and each
//! region large enough to carry a mesh made into a meshable mask, in paint order.
//!
//! Per region, in three steps ([`region_masks`]): *cores* — the region opened by a disk of
//! radius [`RegionOptions::open_radius`] (thin tendrils along an edge, which a four-sided
//! Coons patch cannot follow, are cut off and stay with the mesh underneath), each
//! 8-connected part left with at least [`RegionOptions::min_region`] of the frame a core of
//! its own; then the pixels of every region with no core (the thin bands the segmentation
//! leaves along strong edges, small regions) go to the nearest core; then each core with
//! what it took is smoothed ([`RegionOptions::smooth`]), and each large part of it, holes
//! filled, is a mask (its mesh runs under what it encloses, which is painted later).
//!
//! Paint order: by filled area, largest first, so an enclosing region comes before the
//! regions it encloses (its filled area holds theirs); ties by core (label order, then part).

use ogm_raster::{
    gaussian_blur, segment, spread_nearest, Connectivity, Image, Mask, PixelRect, SegmentOptions,
};
use rayon::prelude::*;

use super::boundary::BoundaryOptions;
use crate::MeshError;

/// How a photo becomes regions ([`region_masks`]) and how they are meshed
/// (`pipeline::vectorize` with `Objects::Regions`).
#[derive(Clone, Debug, PartialEq)]
pub struct RegionOptions {
    /// The segmentation.
    pub segment: SegmentOptions,
    /// Smallest region that gets its own mesh, as a fraction of the frame's pixels; smaller
    /// regions are left to the meshes under them.
    pub min_region: f64,
    /// Most regions meshed (the largest ones).
    pub max_regions: usize,
    /// Radius of the opening that cuts tendrils off a region, pixels.
    pub open_radius: f32,
    /// Smoothing of a region's outline: its indicator blurred by a Gaussian of this σ
    /// (pixels) and cut at ½, which rounds off wiggles a Coons patch's sides cannot follow
    /// and that would otherwise split the region into many parts.
    pub smooth: f32,
    /// The background mesh's grid, `(cols, rows)`: one mesh over the whole frame, painted
    /// first, so that no pixel is left unpainted.
    pub background: (usize, usize),
    /// When the first region fills the frame (holes filled): with this, it is left to the
    /// background, which takes that region's grid (the frame's sides over
    /// [`RegionOptions::patch_extent`]) where it is finer than [`RegionOptions::background`];
    /// without, the background keeps its grid and the region is meshed like any other.
    /// On by default; the CLI turns it off when `--grid` is given.
    pub background_takes_region: bool,
    /// Tracing and fitting of a region's outline: looser than an object's by default
    /// (tolerance 1 px, at most 16 segments a side), since the regions painted over it
    /// hide its border's small errors and a ragged outline would take many segments.
    pub boundary: BoundaryOptions,
    /// The most parts a region whose Coons patch folds is split into
    /// ([`InitOptions::max_parts`](super::InitOptions::max_parts)).
    pub max_parts: usize,
    /// Pixels per patch of a region's mesh along each direction
    /// ([`InitOptions::patch_extent`](super::InitOptions::patch_extent)).
    pub patch_extent: f64,
    /// What a control point of a region's mesh must buy to be kept: a region's mesh stays
    /// only if it lowers the squared error of the pixels it paints (channels in 0–1,
    /// summed over pixels and channels) by more than this per point it costs, at the work
    /// size ([`RegionOptions::work_pixels`]; on a smaller photo in proportion to its
    /// pixels, [`RegionOptions::cost_on`]). Default 0.1: a region mesh that buys less draws
    /// too little for its bytes (`docs/regions.md`, Spots: what a region mesh must buy).
    pub point_cost: f64,
    /// Regions not fitted: a region mesh is fitted only if the background's squared error
    /// on the region's pixels (its mask grown by a pixel) exceeds this fraction of what its
    /// points cost ([`RegionOptions::point_cost`] each). A mesh cannot lower the error of
    /// the pixels it paints by more than they had, and it paints within about a pixel of
    /// its mask, so where the background alone lies under it a mesh on a region under 1
    /// would be dropped however it were fitted; the default ½ leaves room for the rims of
    /// earlier regions' meshes, which lie under it too. Only for a region kept whole, at
    /// most a tenth of it inside earlier regions' masks (not enclosed by one, whose mesh
    /// runs under it), and only without a target or budget. 0: every region is fitted
    /// (`docs/regions.md`, *Regions not fitted*).
    pub unfitted_fraction: f64,
    /// Most spots: small meshes laid last over what the layered meshes still draw wrong
    /// (stars, glints, marks smaller than [`RegionOptions::min_region`]), the worst first,
    /// each kept only as a region's mesh is (`docs/regions.md`, Spots). 0: none. With a
    /// target or budget every artwork of the refinement gets its spots, within the points
    /// its budget leaves.
    pub max_spots: usize,
    /// A pixel seeds a spot when the layers draw it more than this far from the photo
    /// (Euclidean RGB distance, channels in 0–1).
    pub spot_error: f32,
    /// What a spot's control point must buy for the spot to be kept: the squared error
    /// (channels in 0–1, summed over pixels and channels) it lowers per point, at the work
    /// size as [`RegionOptions::point_cost`] is. At least that.
    pub spot_cost: f64,
    /// Fit the point colours of the region and spot meshes as unknowns
    /// ([`FitOptions::free_colors`](crate::fit::FitOptions::free_colors)) whatever the fit
    /// options say; the background keeps the fit options' colours (with
    /// [`RegionOptions::refit_background`] off, it is the frame mesh of the fit options). Default true:
    /// on fourteen photos +0.0 to +0.4 dB for about the same bytes (`docs/regions.md`,
    /// Free colours). With false, the fit options decide for every mesh.
    pub free_colors: bool,
    /// Once the region meshes are laid, before the spots, fit the background again to what
    /// shows of it: the pixels the region meshes cover filled in from the rest, warm from
    /// its fit, on the finest level with half the iterations; kept only if the artwork then
    /// draws the photo better (`docs/regions.md`, Background refit). Default false: on
    /// fourteen photos −0.11 to +0.68 dB (mean +0.12; a logo, fruit on a plain ground, skies)
    /// and 1.8 % fewer bytes, for 20–40 % more time, a worse trade than the LM iterations'
    /// at the margin. With false, the background is the frame mesh of the fit options.
    pub refit_background: bool,
    /// Most pixels a photo is cut and fitted at: a larger photo is resampled (area
    /// average, [`Image::resampled`]) to about this many pixels, vectorized, and its meshes
    /// mapped back onto the photo's frame. A mesh is resolution-free, and the lengths
    /// above (pixels per patch, smoothing) are meant at this size, so a photo gets the same
    /// meshes at any resolution, at the cost of this size. Default 640 × 480 (VGA).
    pub work_pixels: usize,
}

/// The one detail knob: how finely a photo is cut into regions and meshed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Detail {
    /// Few, large regions on a coarse background.
    Low,
    /// The default.
    #[default]
    Medium,
    /// Many regions, finer meshes.
    High,
}

impl Detail {
    /// Every level, coarsest first.
    pub const ALL: [Detail; 3] = [Detail::Low, Detail::Medium, Detail::High];

    /// The level's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Detail::Low => "low",
            Detail::Medium => "medium",
            Detail::High => "high",
        }
    }

    /// The level named `name` (`low`, `medium`, `high`).
    pub fn from_name(name: &str) -> Option<Detail> {
        Detail::ALL.into_iter().find(|d| d.name() == name)
    }

    /// The level's options.
    pub fn options(self) -> RegionOptions {
        let (scale, min_region, max_regions, background, patch_extent, max_spots) = match self {
            Detail::Low => (800.0, 0.01, 128, (10, 10), 40.0, 128),
            Detail::Medium => (500.0, 0.004, 256, (10, 10), 22.0, 512),
            Detail::High => (300.0, 0.0015, 256, (30, 30), 14.0, 1024),
        };
        RegionOptions {
            segment: SegmentOptions {
                scale,
                ..SegmentOptions::default()
            },
            min_region,
            max_regions,
            open_radius: 2.0,
            smooth: 2.0,
            max_parts: 4,
            boundary: BoundaryOptions {
                tolerance: 1.0,
                max_segments: 16,
                all_sharp_corners: false,
                ..BoundaryOptions::default()
            },
            background,
            background_takes_region: true,
            patch_extent,
            point_cost: RegionOptions::DEFAULT_POINT_COST,
            unfitted_fraction: RegionOptions::DEFAULT_UNFITTED_FRACTION,
            max_spots,
            spot_error: RegionOptions::DEFAULT_SPOT_ERROR,
            spot_cost: RegionOptions::DEFAULT_SPOT_COST,
            free_colors: true,
            refit_background: false,
            work_pixels: RegionOptions::DEFAULT_WORK_PIXELS,
        }
    }
}

impl Default for RegionOptions {
    fn default() -> Self {
        Detail::default().options()
    }
}

impl RegionOptions {
    /// The default [`RegionOptions::work_pixels`]: 640 × 480 (VGA).
    pub const DEFAULT_WORK_PIXELS: usize = 640 * 480;

    /// The default [`RegionOptions::spot_error`]: 30/255, 30 levels in one channel.
    pub const DEFAULT_SPOT_ERROR: f32 = 30.0 / 255.0;

    /// The default [`RegionOptions::point_cost`].
    pub const DEFAULT_POINT_COST: f64 = 0.1;

    /// The default [`RegionOptions::unfitted_fraction`].
    pub const DEFAULT_UNFITTED_FRACTION: f64 = 0.5;

    /// A cost per point given at the work size ([`RegionOptions::point_cost`],
    /// [`RegionOptions::spot_cost`]) on a photo of `pixels` pixels: in proportion to its
    /// pixels, since the squared error a mesh lowers grows with the pixels it paints.
    pub fn cost_on(&self, cost: f64, pixels: usize) -> f64 {
        cost * pixels as f64 / self.work_pixels as f64
    }

    /// The default [`RegionOptions::spot_cost`]: 0.75 since spots are split into their
    /// marks (0.5 before, session 22: with the split it bought 0.15–0.17 dB a KB where the
    /// detail's next level buys 0.22–0.36; at 0.75 every one of fourteen photos took the
    /// same or fewer bytes than before the split, `docs/regions.md`).
    pub const DEFAULT_SPOT_COST: f64 = 0.75;

    /// These options for a photo whose contrast is stretched by `gain`
    /// ([`contrast_gain`]): the thresholds in colour units scaled so that the regions'
    /// decisions are those of the photo with its colours multiplied by `gain` — the
    /// segmentation's scale `k` (edge weights are colour distances) and
    /// [`RegionOptions::spot_error`] by `1/gain`, the costs in squared error
    /// ([`RegionOptions::point_cost`], [`RegionOptions::spot_cost`]) by `1/gain²`. A
    /// gain of 1 leaves them as they are.
    pub fn for_contrast(&self, gain: f64) -> RegionOptions {
        RegionOptions {
            segment: SegmentOptions {
                scale: (self.segment.scale as f64 / gain) as f32,
                ..self.segment
            },
            point_cost: self.point_cost / (gain * gain),
            spot_cost: self.spot_cost / (gain * gain),
            spot_error: (self.spot_error as f64 / gain) as f32,
            ..self.clone()
        }
    }

    /// Checks every field against its range.
    ///
    /// # Errors
    /// [`MeshError::InvalidOption`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), MeshError> {
        let s = &self.segment;
        if !(s.sigma.is_finite() && s.sigma >= 0.0) {
            return Err(MeshError::invalid_option(
                "regions.segment.sigma",
                s.sigma,
                "must be a finite number >= 0",
            ));
        }
        if !(s.scale.is_finite() && s.scale >= 0.0) {
            return Err(MeshError::invalid_option(
                "regions.segment.scale",
                s.scale,
                "must be a finite number >= 0",
            ));
        }
        if !(self.min_region.is_finite() && (0.0..=1.0).contains(&self.min_region)) {
            return Err(MeshError::invalid_option(
                "regions.min_region",
                self.min_region,
                "must be in [0, 1]",
            ));
        }
        if !(self.smooth.is_finite() && self.smooth >= 0.0) {
            return Err(MeshError::invalid_option(
                "regions.smooth",
                self.smooth,
                "must be a finite number of pixels >= 0",
            ));
        }
        if !(self.open_radius.is_finite() && self.open_radius >= 0.0) {
            return Err(MeshError::invalid_option(
                "regions.open_radius",
                self.open_radius,
                "must be a finite number of pixels >= 0",
            ));
        }
        let (c, r) = self.background;
        if c == 0 || r == 0 || c > super::MAX_GRID_SIDE || r > super::MAX_GRID_SIDE {
            return Err(MeshError::invalid_option(
                "regions.background",
                format!("{c}x{r}"),
                "must have 1 to 1000 patches a side",
            ));
        }
        if !(self.patch_extent.is_finite() && self.patch_extent >= 1.0) {
            return Err(MeshError::invalid_option(
                "regions.patch_extent",
                self.patch_extent,
                "must be a finite number of pixels >= 1",
            ));
        }
        self.boundary.validate()?;
        if self.work_pixels < 64 * 64 {
            return Err(MeshError::invalid_option(
                "regions.work_pixels",
                self.work_pixels,
                "must be at least 4096 (64 x 64)",
            ));
        }
        if !(self.spot_error.is_finite() && self.spot_error > 0.0) {
            return Err(MeshError::invalid_option(
                "regions.spot_error",
                self.spot_error,
                "must be a finite number > 0",
            ));
        }
        if !(self.spot_cost.is_finite() && self.spot_cost >= 0.0) {
            return Err(MeshError::invalid_option(
                "regions.spot_cost",
                self.spot_cost,
                "must be a finite number >= 0",
            ));
        }
        if !(self.point_cost.is_finite() && self.point_cost >= 0.0) {
            return Err(MeshError::invalid_option(
                "regions.point_cost",
                self.point_cost,
                "must be a finite number >= 0",
            ));
        }
        if !(self.unfitted_fraction.is_finite() && self.unfitted_fraction >= 0.0) {
            return Err(MeshError::invalid_option(
                "regions.unfitted_fraction",
                self.unfitted_fraction,
                "must be a finite number >= 0",
            ));
        }
        Ok(())
    }
}

/// What [`region_masks`] found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RegionMasks {
    /// The regions to mesh, in paint order (module docs), holes filled, the size of the
    /// image.
    pub masks: Vec<Mask>,
    /// Regions the segmentation found, all sizes.
    pub segments: usize,
    /// Regions large enough to mesh left out, the smallest, past
    /// [`RegionOptions::max_regions`].
    pub over_cap: usize,
}

/// The contrast a photo's colours are taken to span at least: the largest, over its
/// channels, of the range between the 0.1th and the 99.9th percentiles. Photos spanning
/// at least half the range (the sample photos span 0.78–1.0) are segmented as they are; a
/// dark or faded one is segmented as if stretched to it ([`contrast_gain`]).
pub const CONTRAST_RANGE: f64 = 0.5;

/// The most [`contrast_gain`] stretches a photo by (two stops): a nearly uniform image's
/// noise is not cut into regions.
pub const MAX_CONTRAST_GAIN: f64 = 4.0;

/// The factor the regions' decisions stretch `image`'s contrast by
/// ([`RegionOptions::for_contrast`]): `CONTRAST_RANGE / r`, with `r` the largest over its
/// (up to three) channels of the range between the 0.1th and 99.9th percentiles of its
/// values (clamped to 0–1, from a 4096-bin histogram; so dark text on a page, a tenth of a
/// percent of its pixels, counts), at least 1 and at most [`MAX_CONTRAST_GAIN`]; 1 for a
/// uniform image. An
/// underexposed photo (the chelsea photo darkened to 18 %, made for the check: `r` = 0.15)
/// was one region and one 10×10 mesh, a blur; with the gain (3.4) its eyes and nose are
/// regions (`docs/regions.md`, Dark and faded photos).
pub fn contrast_gain(image: &Image) -> f64 {
    const BINS: usize = 4096;
    let c = image.channels();
    let n = image.width() * image.height();
    if n == 0 {
        return 1.0;
    }
    let range = (0..c.min(3))
        .map(|ch| {
            let mut hist = vec![0usize; BINS];
            for v in image.data().iter().skip(ch).step_by(c) {
                // NaN casts to bin 0.
                let b = (v.clamp(0.0, 1.0) * (BINS - 1) as f32).round() as usize;
                hist[b.min(BINS - 1)] += 1;
            }
            // The first bin whose cumulative count reaches `q` of the pixels.
            let at = |q: f64| {
                let need = (q * n as f64).ceil().max(1.0) as usize;
                let mut cum = 0;
                hist.iter()
                    .position(|&h| {
                        cum += h;
                        cum >= need
                    })
                    .unwrap_or(BINS - 1)
            };
            (at(0.999) - at(0.001)) as f64 / (BINS - 1) as f64
        })
        .fold(0.0f64, f64::max);
    // A uniform image has no contrast to stretch.
    match range > 0.0 {
        true => (CONTRAST_RANGE / range).clamp(1.0, MAX_CONTRAST_GAIN),
        false => 1.0,
    }
}

/// The regions of `image` to mesh, in paint order (module docs).
///
/// # Errors
/// [`MeshError::InvalidOption`] for options out of range; [`MeshError::Raster`] if the
/// segmentation fails.
pub fn region_masks(image: &Image, options: &RegionOptions) -> Result<RegionMasks, MeshError> {
    options.validate()?;
    let (w, h) = (image.width(), image.height());
    let seg = segment(image, &options.segment)?;
    let min_area = ((options.min_region * (w * h) as f64).ceil() as usize).max(1);
    // Each region is opened in its bounding box grown by one pixel, and each core is
    // smoothed in the bounding box of its pixels grown by one pixel, in parallel, in label
    // order. The ring of background around it is all that any step sees beyond the
    // region, so the masks are those of the whole frame (test below): the erosion's nearest
    // background pixel is never farther than the ring's, the dilation is cut back to the
    // region, the blur repeats the ring at the window's edge (clamp-to-edge) and the ring
    // leaves no hole open to the outside.
    let margin = 1;
    let boxes = seg.bounding_boxes();
    // 1. Cores: every large region opened (tendrils cut off), each part large enough.
    let cores: Vec<Vec<(Mask, PixelRect)>> = (0..seg.len() as u32)
        .into_par_iter()
        .map(|label| {
            if seg.area(label) < min_area || seg.area(label) == w * h {
                return Vec::new();
            }
            let rect = boxes[label as usize].grown(margin, w, h);
            let opened = open(seg.mask_in(label, rect), options.open_radius);
            let comps = opened.components(Connectivity::Eight);
            comps
                .regions()
                .iter()
                .filter(|part| part.area >= min_area)
                .map(|part| (comps.mask(part.label), rect))
                .collect()
        })
        .collect();
    let cored: Vec<bool> = cores.iter().map(|c| !c.is_empty()).collect();
    let cores: Vec<(Mask, PixelRect)> = cores.into_iter().flatten().collect();
    // 2. The pixels of regions with no core — the thin bands the segmentation leaves along
    //    strong edges, small regions — go to the nearest core.
    let labels = seg.labels();
    let owner = nearest_core(&cores, w, h, |i| !cored[labels[i] as usize]);
    let owned = owned_boxes(&owner, w, cores.len());
    // 3. Each core with what it took, smoothed, every part large enough, holes filled.
    let made: Vec<Vec<(usize, usize, Mask, PixelRect)>> = owned
        .into_par_iter()
        .enumerate()
        .map(|(k, rect)| {
            let Some(rect) = rect else {
                return Ok(Vec::new());
            };
            let rect = rect.grown(margin, w, h);
            let m = Mask::from_fn(rect.width(), rect.height(), |x, y| {
                owner[(y + rect.y0) * w + x + rect.x0] == k as u32
            });
            let m = smooth(m, options.smooth)?;
            let comps = m.components(Connectivity::Eight);
            Ok(comps
                .regions()
                .iter()
                .filter(|part| part.area >= min_area)
                .map(|part| {
                    let filled = comps.mask(part.label).fill_holes();
                    (filled.count(), k, filled, rect)
                })
                .collect())
        })
        .collect::<Result<_, MeshError>>()?;
    let mut found: Vec<_> = made.into_iter().flatten().collect();
    found.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    let over_cap = found.len().saturating_sub(options.max_regions);
    found.truncate(options.max_regions);
    Ok(RegionMasks {
        over_cap,
        masks: found
            .into_iter()
            .map(|(_, _, m, r)| m.uncrop(r.x0, r.y0, w, h))
            .collect(),
        segments: seg.len(),
    })
}

/// `m` opened by a disk of `radius` px, cut back to `m`.
fn open(m: Mask, radius: f32) -> Mask {
    if radius > 0.0 {
        m.erode(radius).dilate(radius).and(&m)
    } else {
        m
    }
}

/// `m` blurred by a Gaussian of σ = `sigma` px and cut at ½.
fn smooth(m: Mask, sigma: f32) -> Result<Mask, MeshError> {
    if sigma > 0.0 {
        let blurred = gaussian_blur(&m.to_image(), sigma)?;
        Ok(Mask::from_channel(&blurred, 0, 0.5))
    } else {
        Ok(m)
    }
}

/// Which core owns each pixel of the `w × h` frame (`u32::MAX`: none): a core's own
/// pixels, and every pixel that `free` allows to the nearest core in 4-neighbour steps
/// through such pixels ([`spread_nearest`]: a tie goes to the core seen first in scan
/// order, the same on every run).
fn nearest_core(
    cores: &[(Mask, PixelRect)],
    w: usize,
    h: usize,
    free: impl Fn(usize) -> bool,
) -> Vec<u32> {
    let mut owner = vec![u32::MAX; w * h];
    for (k, (core, rect)) in cores.iter().enumerate() {
        for (y, row) in core.data().chunks(rect.width()).enumerate() {
            let at = (y + rect.y0) * w + rect.x0;
            for (o, &inside) in owner[at..at + rect.width()].iter_mut().zip(row) {
                if inside {
                    *o = k as u32;
                }
            }
        }
    }
    spread_nearest(w, h, &mut owner, |&o| o != u32::MAX, free);
    owner
}

/// The bounding box of the pixels `owner` gives to each of `n` cores (`None`: no pixel).
fn owned_boxes(owner: &[u32], w: usize, n: usize) -> Vec<Option<PixelRect>> {
    let mut boxes = vec![None; n];
    for (y, row) in owner.chunks(w).enumerate() {
        for (x, &k) in row.iter().enumerate() {
            if let Some(b) = boxes.get_mut(k as usize) {
                *b = Some(PixelRect::with_run(*b, x, x + 1, y));
            }
        }
    }
    boxes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grey ramp from `lo` to `hi` along x, one row a value.
    fn ramp(lo: f32, hi: f32) -> Image {
        let (w, h) = (200, 4);
        let mut img = Image::new(w, h, 3);
        for y in 0..h {
            for x in 0..w {
                let v = lo + (hi - lo) * x as f32 / (w - 1) as f32;
                img.pixel_mut(x, y).copy_from_slice(&[v, v, v]);
            }
        }
        img
    }

    /// The gain is `CONTRAST_RANGE` over the 0.1th–99.9th percentile range, from 1 (a photo
    /// spanning half the range or more, or none at all) to `MAX_CONTRAST_GAIN` (a nearly
    /// uniform one), and the options at gain 1 are the options.
    #[test]
    fn the_contrast_gain_stretches_a_narrow_range_to_half_the_range() {
        assert_eq!(contrast_gain(&ramp(0.1, 0.9)), 1.0);
        assert_eq!(contrast_gain(&ramp(0.0, 0.55)), 1.0);
        // 0.3–0.5: the percentiles lie 0.2 % of the range inside, 0.1996 apart.
        let g = contrast_gain(&ramp(0.3, 0.5));
        assert!((g - 0.5 / 0.1996).abs() < 0.02, "{g}");
        assert_eq!(contrast_gain(&ramp(0.4, 0.41)), MAX_CONTRAST_GAIN);
        assert_eq!(contrast_gain(&Image::new(8, 8, 3)), 1.0);
        let o = RegionOptions::default();
        assert_eq!(o.for_contrast(1.0), o);
        let s = o.for_contrast(2.0);
        assert_eq!(s.segment.scale, o.segment.scale / 2.0);
        assert_eq!(s.spot_error, o.spot_error / 2.0);
        assert_eq!(s.point_cost, o.point_cost / 4.0);
        assert_eq!(s.spot_cost, o.spot_cost / 4.0);
    }

    /// A disk of one colour on a horizontal ramp of another.
    fn disk_on_ramp(w: usize, h: usize) -> Image {
        let mut img = Image::new(w, h, 3);
        let (cx, cy, r) = (w as f32 * 0.6, h as f32 * 0.5, h as f32 * 0.3);
        for y in 0..h {
            for x in 0..w {
                let t = x as f32 / (w - 1) as f32;
                let (dx, dy) = (x as f32 + 0.5 - cx, y as f32 + 0.5 - cy);
                let px = if dx * dx + dy * dy < r * r {
                    [0.9, 0.2, 0.1]
                } else {
                    [0.1 + 0.3 * t, 0.4, 0.8 - 0.3 * t]
                };
                img.pixel_mut(x, y).copy_from_slice(&px);
            }
        }
        img
    }

    #[test]
    fn a_disk_on_a_ramp_gives_the_ramp_then_the_disk() {
        let img = disk_on_ramp(120, 80);
        let r = region_masks(&img, &RegionOptions::default()).unwrap();
        assert_eq!(r.segments, 2);
        assert_eq!(r.masks.len(), 2, "both regions are large enough");
        // The ramp, holes filled, covers the frame; the disk comes after it.
        assert_eq!(r.masks[0].count(), 120 * 80);
        let disk = r.masks[1].count() as f32;
        let expect = std::f32::consts::PI * 24.0 * 24.0;
        assert!((disk - expect).abs() < 0.05 * expect, "{disk} vs {expect}");
    }

    #[test]
    fn windowed_masks_equal_masks_made_on_the_whole_frame() {
        // Regions touching the frame's edges and lying inside it, with holes and tendrils.
        let (w, h) = (90, 70);
        let mut img = disk_on_ramp(w, h);
        for y in 0..h {
            for x in 0..w {
                if (x < 12 && y > 20) || (x + y) % 23 == 0 && x > 60 || (40..44).contains(&x) {
                    img.pixel_mut(x, y).copy_from_slice(&[0.9, 0.9, 0.1]);
                }
            }
        }
        let options = RegionOptions {
            min_region: 0.001,
            ..RegionOptions::default()
        };
        let found = region_masks(&img, &options).unwrap();
        assert!(found.masks.len() >= 2);
        let seg = segment(&img, &options.segment).unwrap();
        let min_area = ((options.min_region * (w * h) as f64).ceil() as usize).max(1);
        let frame = PixelRect::of_size(w, h);
        let mut cored = vec![false; seg.len()];
        let mut cores: Vec<(Mask, PixelRect)> = Vec::new();
        for l in (0..seg.len() as u32).filter(|&l| seg.area(l) >= min_area && seg.area(l) < w * h) {
            let comps = open(seg.mask(l), options.open_radius).components(Connectivity::Eight);
            for part in comps.regions().iter().filter(|part| part.area >= min_area) {
                cores.push((comps.mask(part.label), frame));
                cored[l as usize] = true;
            }
        }
        let owner = nearest_core(&cores, w, h, |i| !cored[seg.labels()[i] as usize]);
        let mut whole: Vec<(usize, usize, Mask)> = (0..cores.len())
            .flat_map(|k| {
                let m = Mask::from_fn(w, h, |x, y| owner[y * w + x] == k as u32);
                let comps = smooth(m, options.smooth)
                    .unwrap()
                    .components(Connectivity::Eight);
                comps
                    .regions()
                    .iter()
                    .filter(|part| part.area >= min_area)
                    .map(|part| {
                        let f = comps.mask(part.label).fill_holes();
                        (f.count(), k, f)
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        whole.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        let whole: Vec<Mask> = whole.into_iter().map(|(_, _, m)| m).collect();
        assert_eq!(found.masks, whole);
    }

    /// Four flat blocks parted by a 1 px cross of a fifth colour at `x = 160`, `y = 120`:
    /// the segmentation makes the cross, widened by its blur, a region of its own.
    fn blocks_and_a_cross() -> Image {
        let (w, h) = (320, 240);
        let mut img = Image::new(w, h, 3);
        for y in 0..h {
            for x in 0..w {
                let px = if x == 160 || y == 120 {
                    [0.5, 0.5, 0.5]
                } else {
                    match (x < 160, y < 120) {
                        (true, true) => [0.9, 0.1, 0.1],
                        (false, true) => [0.1, 0.8, 0.1],
                        (true, false) => [0.1, 0.2, 0.9],
                        (false, false) => [0.9, 0.9, 0.2],
                    }
                };
                img.pixel_mut(x, y).copy_from_slice(&px);
            }
        }
        img
    }

    #[test]
    fn a_thin_region_between_regions_goes_to_the_nearest() {
        let img = blocks_and_a_cross();
        // An opening wide enough that no core of the cross survives it.
        let options = RegionOptions {
            open_radius: 4.0,
            ..RegionOptions::default()
        };
        let seg = segment(&img, &options.segment).unwrap();
        assert_eq!(seg.len(), 5, "four blocks and the cross");
        let r = region_masks(&img, &options).unwrap();
        assert_eq!(r.masks.len(), 4, "the cross has no mask of its own");
        // Every pixel of the cross farther than 8 px from its centre (where the blocks'
        // corners are rounded) is in the mask of one block it touches, and of no other.
        for (x, y) in (0..320).flat_map(|x| (0..240).map(move |y| (x, y))) {
            let centre = (x as i32 - 160).abs().max((y as i32 - 120).abs()) < 8;
            if !(x == 160 || y == 120) || centre {
                continue;
            }
            let owners: Vec<usize> = (0..4).filter(|&k| r.masks[k].get(x, y)).collect();
            assert_eq!(owners.len(), 1, "({x}, {y}) is in masks {owners:?}");
            let m = &r.masks[owners[0]];
            let touches = if x == 160 {
                m.get(x - 1, y) || m.get(x + 1, y)
            } else {
                m.get(x, y - 1) || m.get(x, y + 1)
            };
            assert!(touches, "({x}, {y}) went to a block it does not touch");
        }
    }

    #[test]
    fn parts_of_a_region_are_regions_of_their_own() {
        // Two red squares joined by a bridge 2 px wide: one region of the segmentation
        // (unblurred, so that the bridge keeps its colour), which the opening parts. Each
        // part gets a mask.
        let (w, h) = (160, 100);
        let mut img = Image::new(w, h, 3);
        for y in 0..h {
            for x in 0..w {
                let red = ((20..60).contains(&x) || (100..140).contains(&x))
                    && (30..70).contains(&y)
                    || (60..100).contains(&x) && (49..51).contains(&y);
                let px = if red {
                    [0.9, 0.1, 0.1]
                } else {
                    [0.1, 0.3, 0.8]
                };
                img.pixel_mut(x, y).copy_from_slice(&px);
            }
        }
        let mut options = RegionOptions::default();
        options.segment.sigma = 0.0;
        assert_eq!(segment(&img, &options.segment).unwrap().len(), 2);
        let r = region_masks(&img, &options).unwrap();
        let holding = |x, y| (1..r.masks.len()).find(|&k| r.masks[k].get(x, y));
        let (a, b) = (holding(40, 50), holding(120, 50));
        assert!(a.is_some() && b.is_some() && a != b, "{a:?} {b:?}");
    }

    #[test]
    fn a_uniform_image_has_no_region_to_mesh_over_the_background() {
        let mut img = Image::new(50, 40, 3);
        img.data_mut().fill(0.5);
        let r = region_masks(&img, &RegionOptions::default()).unwrap();
        assert_eq!(r.segments, 1);
        assert!(r.masks.is_empty());
    }

    #[test]
    fn small_regions_are_left_to_the_background() {
        let img = disk_on_ramp(120, 80);
        let options = RegionOptions {
            min_region: 0.5,
            ..RegionOptions::default()
        };
        let r = region_masks(&img, &options).unwrap();
        assert_eq!(r.masks.len(), 1);
    }

    #[test]
    fn options_out_of_range_are_named() {
        let options = RegionOptions {
            background: (0, 3),
            ..RegionOptions::default()
        };
        let e = region_masks(&disk_on_ramp(20, 20), &options).unwrap_err();
        assert!(e.to_string().contains("regions.background"), "{e}");
    }

    #[test]
    fn detail_names_round_trip() {
        for d in Detail::ALL {
            assert_eq!(Detail::from_name(d.name()), Some(d));
        }
        assert_eq!(Detail::from_name("ultra"), None);
    }
}
