//! Graph-based segmentation (Felzenszwalb & Huttenlocher, "Efficient Graph-Based Image
//! Segmentation", IJCV 2004): regions of coherent colour bounded by strong edges.
//!
//! The image, smoothed by a Gaussian of [`SegmentOptions::sigma`], is a graph of pixels;
//! each pixel is joined to its 8 neighbours by an edge of weight `w = ‖I(p) − I(q)‖`
//! (Euclidean RGB distance in 0–255 units). Edges are visited by increasing weight, and the
//! regions `C₁ ∋ p`, `C₂ ∋ q` merge when
//!
//! `w ≤ min(Int(C₁) + k/|C₁|, Int(C₂) + k/|C₂|)`
//!
//! where `Int(C)` is the largest weight inside `C`'s minimum spanning tree (the weight of the
//! last merge that built it) and `k` = [`SegmentOptions::scale`]: a region grows while its
//! neighbours differ from it by no more than it varies inside, with `k/|C|` favouring the
//! growth of small regions (FH Sec. 3–4). Then regions smaller than
//! [`SegmentOptions::min_area`] merge into a neighbour, visiting the edges again in the same
//! order (FH Sec. 4.1). Ties in weight are broken by pixel index, so the labelling is the same
//! on every run.

use crate::{gaussian_blur, Image, Mask, PixelRect, RasterError};
use rayon::prelude::*;

/// Options of [`segment`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentOptions {
    /// Smoothing before segmentation, pixels. Default 0.8 (FH's choice).
    pub sigma: f32,
    /// The scale `k` of the merge rule (module docs), in 0–255 colour units times pixels:
    /// larger gives fewer, larger regions. Default 500.
    pub scale: f32,
    /// Smallest region, pixels: smaller ones merge into a neighbour. Default 400.
    pub min_area: usize,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        Self {
            sigma: 0.8,
            scale: 500.0,
            min_area: 400,
        }
    }
}

/// A labelling of every pixel of an image into regions `0..len()`, numbered in row-major
/// order of their first pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Segmentation {
    width: usize,
    height: usize,
    labels: Vec<u32>,
    areas: Vec<usize>,
}

impl Segmentation {
    /// Width of the labelled image.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height of the labelled image.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The region of each pixel, row-major.
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// Number of regions.
    pub fn len(&self) -> usize {
        self.areas.len()
    }

    /// True if there is no region (an empty image).
    pub fn is_empty(&self) -> bool {
        self.areas.is_empty()
    }

    /// Pixels in region `label`.
    pub fn area(&self, label: u32) -> usize {
        self.areas[label as usize]
    }

    /// The pixels of region `label`.
    pub fn mask(&self, label: u32) -> Mask {
        let data = self.labels.iter().map(|&l| l == label).collect();
        Mask::try_from_vec(self.width, self.height, data).expect("sizes match")
    }

    /// The pixels of region `label` within `rect` (which must lie in the image), as a mask
    /// of the rectangle's size.
    pub fn mask_in(&self, label: u32, rect: PixelRect) -> Mask {
        Mask::from_fn(rect.width(), rect.height(), |x, y| {
            self.labels[(y + rect.y0) * self.width + x + rect.x0] == label
        })
    }

    /// The bounding box of every region, by label.
    pub fn bounding_boxes(&self) -> Vec<PixelRect> {
        let mut boxes = vec![
            PixelRect {
                x0: usize::MAX,
                y0: usize::MAX,
                x1: 0,
                y1: 0,
            };
            self.len()
        ];
        for (i, &l) in self.labels.iter().enumerate() {
            let (x, y) = (i % self.width, i / self.width);
            let b = &mut boxes[l as usize];
            (b.x0, b.y0) = (b.x0.min(x), b.y0.min(y));
            (b.x1, b.y1) = (b.x1.max(x + 1), b.y1.max(y + 1));
        }
        boxes
    }
}

/// Segments `image` (grey, grey–alpha, RGB or RGBA; alpha is ignored) into regions
/// (module docs).
///
/// # Errors
/// [`RasterError::Parameter`] for a negative or non-finite `sigma` or `scale`.
pub fn segment(image: &Image, options: &SegmentOptions) -> Result<Segmentation, RasterError> {
    if !options.scale.is_finite() || options.scale < 0.0 {
        return Err(RasterError::Parameter(format!(
            "the segmentation scale must be finite and >= 0, got {}",
            options.scale
        )));
    }
    let smooth = gaussian_blur(&image.to_rgb(), options.sigma)?;
    let (w, h) = (smooth.width(), smooth.height());
    let n = w * h;
    let px = |i: usize| {
        let p = smooth.pixel(i % w, i / w);
        [p[0] * 255.0, p[1] * 255.0, p[2] * 255.0]
    };
    let dist = |a: [f32; 3], b: [f32; 3]| {
        let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    };
    // Edges to the right, down-left, down and down-right neighbours: each pair once, made a
    // row at a time in parallel and kept in row order, so in increasing `(i, j)`.
    let row_edges = |y: usize| {
        let mut edges: Vec<(f32, u32, u32)> = Vec::with_capacity(4 * w);
        for x in 0..w {
            let i = y * w + x;
            let c = px(i);
            let mut join = |j: usize| edges.push((dist(c, px(j)), i as u32, j as u32));
            if x + 1 < w {
                join(i + 1);
            }
            if y + 1 < h {
                if x > 0 {
                    join(i + w - 1);
                }
                join(i + w);
                if x + 1 < w {
                    join(i + w + 1);
                }
            }
        }
        edges
    };
    let rows: Vec<Vec<(f32, u32, u32)>> = (0..h).into_par_iter().map(row_edges).collect();
    let mut edges = Vec::with_capacity(4 * n);
    for row in rows {
        edges.extend(row);
    }
    // By weight, then by `(i, j)`: a stable sort on the weight alone keeps that order. The
    // radix sort holds a second copy of the edges; past RADIX_EDGES they are sorted in place
    // (the same order: no two edges join the same pair).
    if edges.len() <= RADIX_EDGES {
        radix_sort_by_key(&mut edges, |e| total_order_key(e.0));
    } else {
        edges.par_sort_unstable_by(|a, b| {
            a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2))
        });
    }

    let mut sets = DisjointSets::new(n);
    let mut internal = vec![0.0f32; n];
    let k = options.scale;
    for &(wt, a, b) in &edges {
        let (ra, rb) = (sets.find(a as usize), sets.find(b as usize));
        if ra == rb {
            continue;
        }
        let ta = internal[ra] + k / sets.size[ra] as f32;
        let tb = internal[rb] + k / sets.size[rb] as f32;
        if wt <= ta.min(tb) {
            let r = sets.union(ra, rb);
            internal[r] = wt;
        }
    }
    for &(_, a, b) in &edges {
        let (ra, rb) = (sets.find(a as usize), sets.find(b as usize));
        if ra != rb && (sets.size[ra] < options.min_area || sets.size[rb] < options.min_area) {
            sets.union(ra, rb);
        }
    }

    // Relabel in row-major order of first pixels.
    let mut id = vec![u32::MAX; n];
    let mut labels = vec![0u32; n];
    let mut areas = Vec::new();
    for (i, label) in labels.iter_mut().enumerate() {
        let r = sets.find(i);
        if id[r] == u32::MAX {
            id[r] = areas.len() as u32;
            areas.push(0);
        }
        *label = id[r];
        areas[id[r] as usize] += 1;
    }
    Ok(Segmentation {
        width: w,
        height: h,
        labels,
        areas,
    })
}

/// Most edges sorted by [`radix_sort_by_key`] (its scratch copy: 12 bytes an edge, 200 MB
/// here, about a 4-megapixel image); more are sorted in place.
const RADIX_EDGES: usize = 1 << 24;

/// A key whose unsigned order is `f32::total_cmp`'s: the sign bit flipped for
/// non-negative values, every bit for negative ones.
fn total_order_key(x: f32) -> u32 {
    let bits = x.to_bits();
    match bits >> 31 {
        0 => bits | 0x8000_0000,
        _ => !bits,
    }
}

/// Sorts `items` by `key`, stably: least significant digit radix sort, four passes of one
/// byte each (a pass whose byte is the same for every item is skipped). `O(n)` where a
/// comparison sort of the million edges of a 600×400 photo took most of the segmentation.
fn radix_sort_by_key<T: Copy>(items: &mut Vec<T>, key: impl Fn(&T) -> u32) {
    let mut scratch = Vec::with_capacity(items.len());
    for shift in [0, 8, 16, 24] {
        let digit = |t: &T| ((key(t) >> shift) & 0xFF) as usize;
        let mut counts = [0usize; 256];
        for t in items.iter() {
            counts[digit(t)] += 1;
        }
        if counts.contains(&items.len()) {
            continue;
        }
        let mut start = [0usize; 256];
        for d in 1..256 {
            start[d] = start[d - 1] + counts[d - 1];
        }
        scratch.clear();
        scratch.resize(items.len(), items[0]);
        for t in items.iter() {
            let d = digit(t);
            scratch[start[d]] = *t;
            start[d] += 1;
        }
        std::mem::swap(items, &mut scratch);
    }
}

/// Union–find with union by size and path halving.
struct DisjointSets {
    parent: Vec<u32>,
    size: Vec<usize>,
}

impl DisjointSets {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] as usize != i {
            let p = self.parent[i] as usize;
            self.parent[i] = self.parent[p];
            i = self.parent[i] as usize;
        }
        i
    }

    /// Joins two roots; returns the new root (the larger set's, the lower index on ties).
    fn union(&mut self, a: usize, b: usize) -> usize {
        let (big, small) = match self.size[a].cmp(&self.size[b]) {
            std::cmp::Ordering::Less => (b, a),
            std::cmp::Ordering::Greater => (a, b),
            std::cmp::Ordering::Equal => (a.min(b), a.max(b)),
        };
        self.parent[small] = big as u32;
        self.size[big] += self.size[small];
        big
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two flat halves with a sharp edge between them, plus mild noise.
    fn halves(w: usize, h: usize) -> Image {
        let mut img = Image::new(w, h, 3);
        for y in 0..h {
            for x in 0..w {
                let noise = ((x * 7 + y * 13) % 5) as f32 * 0.004;
                let v = if x < w / 2 { 0.2 } else { 0.8 };
                img.pixel_mut(x, y)
                    .copy_from_slice(&[v + noise, 0.5, 1.0 - v]);
            }
        }
        img
    }

    #[test]
    fn two_flat_halves_are_two_regions_split_at_the_edge() {
        let s = segment(&halves(40, 30), &SegmentOptions::default()).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s.area(0), 20 * 30);
        assert_eq!(s.area(1), 20 * 30);
        assert!(s.mask(0).get(19, 15) && !s.mask(0).get(20, 15));
    }

    #[test]
    fn bounding_boxes_and_windowed_masks_match_the_labels() {
        let s = segment(&halves(40, 30), &SegmentOptions::default()).unwrap();
        let boxes = s.bounding_boxes();
        assert_eq!(
            boxes[0],
            PixelRect {
                x0: 0,
                y0: 0,
                x1: 20,
                y1: 30
            }
        );
        assert_eq!(
            boxes[1],
            PixelRect {
                x0: 20,
                y0: 0,
                x1: 40,
                y1: 30
            }
        );
        let r = boxes[1].grown(2, 40, 30);
        assert_eq!(s.mask_in(1, r).uncrop(r.x0, r.y0, 40, 30), s.mask(1));
    }

    #[test]
    fn a_smooth_ramp_is_one_region() {
        let mut img = Image::new(64, 16, 3);
        for y in 0..16 {
            for x in 0..64 {
                let t = x as f32 / 63.0;
                img.pixel_mut(x, y).copy_from_slice(&[t, t, 0.5]);
            }
        }
        let s = segment(&img, &SegmentOptions::default()).unwrap();
        assert_eq!(s.len(), 1);
    }

    #[test]
    fn small_regions_merge_into_a_neighbour() {
        // A 4×4 dark square on a light field: its own region without the area rule.
        let mut img = Image::new(32, 32, 1);
        for y in 0..32 {
            for x in 0..32 {
                let v = if (10..14).contains(&x) && (10..14).contains(&y) {
                    0.0
                } else {
                    1.0
                };
                img.pixel_mut(x, y)[0] = v;
            }
        }
        let fine = SegmentOptions {
            min_area: 1,
            ..SegmentOptions::default()
        };
        let s = segment(&img, &fine).unwrap();
        assert_ne!(
            s.labels()[11 * 32 + 11],
            s.labels()[0],
            "the square is its own region"
        );
        let coarse = SegmentOptions {
            min_area: 64,
            ..SegmentOptions::default()
        };
        let s = segment(&img, &coarse).unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(s.area(0), 32 * 32);
    }

    #[test]
    fn the_labelling_is_deterministic_and_numbered_in_scan_order() {
        let img = halves(33, 21);
        let a = segment(&img, &SegmentOptions::default()).unwrap();
        let b = segment(&img, &SegmentOptions::default()).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.labels()[0], 0);
    }

    #[test]
    fn a_bad_scale_is_an_error() {
        let o = SegmentOptions {
            scale: f32::NAN,
            ..SegmentOptions::default()
        };
        assert!(segment(&halves(8, 8), &o).is_err());
    }

    #[test]
    fn the_key_orders_floats_as_total_cmp() {
        let values = [
            f32::NEG_INFINITY,
            -3.5,
            -f32::MIN_POSITIVE,
            -0.0,
            0.0,
            f32::MIN_POSITIVE,
            1.0,
            441.7,
            f32::INFINITY,
            f32::NAN,
            -f32::NAN,
        ];
        for a in values {
            for b in values {
                assert_eq!(
                    total_order_key(a).cmp(&total_order_key(b)),
                    a.total_cmp(&b),
                    "{a} against {b}"
                );
            }
        }
    }

    proptest::proptest! {
        /// The radix sort gives the comparison sort's order of (weight, index): sorted by
        /// the key, equal keys in their input order.
        #[test]
        fn the_radix_sort_is_a_stable_sort(keys in proptest::collection::vec(0u32..2000, 0..600), big in 0u32..4) {
            let items: Vec<(u32, usize)> = keys
                .iter()
                .enumerate()
                .map(|(i, &k)| (k.wrapping_mul(1 + big * 0x0101_0101), i))
                .collect();
            let mut radix = items.clone();
            radix_sort_by_key(&mut radix, |t| t.0);
            let mut expected = items;
            expected.sort_by_key(|t| t.0);
            proptest::prop_assert_eq!(radix, expected);
        }
    }
}
