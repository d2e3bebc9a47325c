//! Connected components of a [`Mask`] and its holes (background regions enclosed by the
//! object, which a gradient mesh cannot represent).

use crate::Mask;

/// Pixel adjacency used for labelling.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Connectivity {
    /// Edge neighbours only.
    Four,
    /// Edge and corner neighbours (default for objects; their holes then use
    /// [`Connectivity::Four`], the dual adjacency, so that boundaries are Jordan curves).
    #[default]
    Eight,
}

/// An axis-aligned pixel rectangle `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    /// First column.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// One past the last column.
    pub x1: usize,
    /// One past the last row.
    pub y1: usize,
}

impl PixelRect {
    /// The whole of a `width × height` image: `[0, width) × [0, height)`.
    pub fn of_size(width: usize, height: usize) -> PixelRect {
        PixelRect {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Columns, `x1 − x0`.
    pub fn width(&self) -> usize {
        self.x1 - self.x0
    }

    /// Rows, `y1 − y0`.
    pub fn height(&self) -> usize {
        self.y1 - self.y0
    }

    /// The rectangle grown by `margin` pixels on every side, clamped to `[0, width) ×
    /// [0, height)`.
    pub fn grown(&self, margin: usize, width: usize, height: usize) -> PixelRect {
        PixelRect {
            x0: self.x0.saturating_sub(margin),
            y0: self.y0.saturating_sub(margin),
            x1: self.x1.saturating_add(margin).min(width),
            y1: self.y1.saturating_add(margin).min(height),
        }
    }

    /// The rectangle widened to the grid of `step`-pixel cells: `x0`, `y0` rounded down
    /// and `x1`, `y1` up to multiples of `step`, clamped to `width × height`. A crop at
    /// such a rectangle halves onto the same pixels as the whole image, `log2(step)`
    /// times (pyramid levels, [`crate::Mask::downsample`]).
    pub fn aligned(&self, step: usize, width: usize, height: usize) -> PixelRect {
        let step = step.max(1);
        PixelRect {
            x0: self.x0 / step * step,
            y0: self.y0 / step * step,
            x1: self.x1.div_ceil(step).saturating_mul(step).min(width),
            y1: self.y1.div_ceil(step).saturating_mul(step).min(height),
        }
    }

    /// The pixels the two rectangles share, `None` if none (an empty rectangle shares
    /// none).
    pub fn intersection(&self, other: &PixelRect) -> Option<PixelRect> {
        let (x0, x1) = (self.x0.max(other.x0), self.x1.min(other.x1));
        let (y0, y1) = (self.y0.max(other.y0), self.y1.min(other.y1));
        (x0 < x1 && y0 < y1).then_some(PixelRect { x0, y0, x1, y1 })
    }

    /// Whether the two rectangles share a pixel ([`PixelRect::intersection`]).
    pub fn intersects(&self, other: &PixelRect) -> bool {
        self.intersection(other).is_some()
    }

    /// Whether pixel `(x, y)` lies in the rectangle.
    pub fn contains(&self, x: usize, y: usize) -> bool {
        (self.x0..self.x1).contains(&x) && (self.y0..self.y1).contains(&y)
    }

    /// The smallest rectangle holding `rect` (if any) and the run of pixels `x0..x1` of row
    /// `y`: a bounding box grown run by run.
    pub fn with_run(rect: Option<PixelRect>, x0: usize, x1: usize, y: usize) -> PixelRect {
        match rect {
            None => PixelRect {
                x0,
                y0: y,
                x1,
                y1: y + 1,
            },
            Some(r) => PixelRect {
                x0: r.x0.min(x0),
                y0: r.y0.min(y),
                x1: r.x1.max(x1),
                y1: r.y1.max(y + 1),
            },
        }
    }
}

/// One connected region.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// Its label in [`Components::labels`] (1-based).
    pub label: u32,
    /// Number of pixels.
    pub area: usize,
    /// Bounding box.
    pub bbox: PixelRect,
    /// The first pixel in row-major order (a seed for flood fills).
    pub seed: (usize, usize),
    /// True if the region touches the image border.
    pub touches_border: bool,
}

/// A labelling of the object pixels of a mask.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Components {
    width: usize,
    height: usize,
    labels: Vec<u32>,
    regions: Vec<Region>,
}

impl Components {
    /// Label per pixel, row-major: 0 for background, `1..=len()` for regions.
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// The regions, ordered by label (label `k` is `regions()[k - 1]`).
    pub fn regions(&self) -> &[Region] {
        &self.regions
    }

    /// Number of regions.
    pub fn len(&self) -> usize {
        self.regions.len()
    }

    /// True if there is no region.
    pub fn is_empty(&self) -> bool {
        self.regions.is_empty()
    }

    /// The region with the most pixels (lowest label on ties).
    pub fn largest(&self) -> Option<&Region> {
        self.regions
            .iter()
            .reduce(|a, b| if b.area > a.area { b } else { a })
    }

    /// The mask of region `label`.
    pub fn mask(&self, label: u32) -> Mask {
        let data = self.labels.iter().map(|&l| l == label).collect();
        Mask::try_from_vec(self.width, self.height, data).expect("sizes match")
    }
}

impl Mask {
    /// Labels the connected components of the object pixels (numbered in the row-major
    /// order of their first pixels, so labels are deterministic).
    pub fn components(&self, connectivity: Connectivity) -> Components {
        label(self, true, connectivity)
    }

    /// The holes: connected background regions (4-connected, dual to the objects'
    /// 8-connectivity) that do not touch the image border, i.e. are enclosed by object.
    pub fn holes(&self) -> Vec<Region> {
        let bg = label(self, false, Connectivity::Four);
        bg.regions
            .into_iter()
            .filter(|r| !r.touches_border)
            .collect()
    }

    /// The mask with every hole filled.
    pub fn fill_holes(&self) -> Mask {
        let bg = label(self, false, Connectivity::Four);
        let enclosed: Vec<bool> = bg.regions.iter().map(|r| !r.touches_border).collect();
        let data = self
            .data()
            .iter()
            .zip(&bg.labels)
            .map(|(&m, &l)| m || (l > 0 && enclosed[l as usize - 1]))
            .collect();
        Mask::try_from_vec(self.width(), self.height(), data).expect("sizes match")
    }
}

/// Labels the pixels equal to `value`: label `k` is the `k`-th region in the row-major
/// order of its first pixel (the order a flood fill from every unlabelled pixel gives).
///
/// Runs, then union–find (Rosenfeld & Pfaltz's two-pass labelling on runs): each row's runs
/// of `value` are joined to the runs of the row above they touch (4-connected: overlapping
/// columns; 8-connected: also diagonally adjacent ones); a region is then numbered by its
/// first run in row-major order, and its labels written run by run. Every pixel is read
/// once and written once.
fn label(mask: &Mask, value: bool, connectivity: Connectivity) -> Components {
    let (w, h) = (mask.width(), mask.height());
    let data = mask.data();
    // 8-connected runs also touch the runs that end one column before they start.
    let reach = usize::from(connectivity == Connectivity::Eight);
    // Runs `(y, x0, x1)` in row-major order; `prev`: the runs of the row above not yet
    // passed.
    let mut runs: Vec<(usize, usize, usize)> = Vec::new();
    let mut parent: Vec<usize> = Vec::new();
    let mut prev = 0..0;
    for y in 0..h {
        let row = &data[y * w..(y + 1) * w];
        let first = runs.len();
        let mut x = 0;
        while x < w {
            if row[x] != value {
                x += 1;
                continue;
            }
            let x0 = x;
            while x < w && row[x] == value {
                x += 1;
            }
            let k = runs.len();
            runs.push((y, x0, x));
            parent.push(k);
            // Runs of the row above that touch `[x0, x)` (widened by `reach`). Those that
            // end before it cannot touch the later runs of this row either.
            while prev.start < prev.end && runs[prev.start].2 + reach <= x0 {
                prev.start += 1;
            }
            for j in prev.clone() {
                let (_, a0, _) = runs[j];
                if a0 >= x + reach {
                    break;
                }
                union(&mut parent, j, k);
            }
        }
        prev = first..runs.len();
    }
    // Number the regions by their first run; write labels and statistics.
    let mut labels = vec![0u32; w * h];
    let mut number = vec![0u32; runs.len()];
    let mut regions: Vec<Region> = Vec::new();
    for (k, &(y, x0, x1)) in runs.iter().enumerate() {
        let root = find(&mut parent, k);
        if number[root] == 0 {
            regions.push(Region {
                label: regions.len() as u32 + 1,
                area: 0,
                bbox: PixelRect {
                    x0,
                    y0: y,
                    x1,
                    y1: y + 1,
                },
                seed: (x0, y),
                touches_border: false,
            });
            number[root] = regions.len() as u32;
        }
        let l = number[root];
        let r = &mut regions[l as usize - 1];
        r.area += x1 - x0;
        r.bbox.x0 = r.bbox.x0.min(x0);
        r.bbox.x1 = r.bbox.x1.max(x1);
        r.bbox.y1 = y + 1;
        r.touches_border |= y == 0 || y + 1 == h || x0 == 0 || x1 == w;
        labels[y * w + x0..y * w + x1].fill(l);
    }
    Components {
        width: w,
        height: h,
        labels,
        regions,
    }
}

/// The root of `k` in the union–find forest `parent`, halving the path on the way.
fn find(parent: &mut [usize], mut k: usize) -> usize {
    while parent[k] != k {
        parent[k] = parent[parent[k]];
        k = parent[k];
    }
    k
}

/// Joins the trees of `a` and `b` under the smaller root (the earlier run).
fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    let (lo, hi) = (ra.min(rb), ra.max(rb));
    parent[hi] = lo;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(rows: &[&str]) -> Mask {
        Mask::from_fn(rows[0].len(), rows.len(), |x, y| {
            rows[y].as_bytes()[x] == b'#'
        })
    }

    /// The flood fill the run labelling replaced: the reference it must equal.
    fn flood(mask: &Mask, value: bool, connectivity: Connectivity) -> Components {
        let (w, h) = (mask.width(), mask.height());
        let mut labels = vec![0u32; w * h];
        let mut regions = Vec::new();
        let mut stack = Vec::new();
        let data = mask.data();
        for start in 0..w * h {
            if data[start] != value || labels[start] != 0 {
                continue;
            }
            let l = regions.len() as u32 + 1;
            let (sx, sy) = (start % w, start / w);
            let mut r = Region {
                label: l,
                area: 0,
                bbox: PixelRect {
                    x0: sx,
                    y0: sy,
                    x1: sx + 1,
                    y1: sy + 1,
                },
                seed: (sx, sy),
                touches_border: false,
            };
            labels[start] = l;
            stack.push(start);
            while let Some(p) = stack.pop() {
                let (x, y) = ((p % w) as isize, (p / w) as isize);
                r.area += 1;
                r.bbox.x0 = r.bbox.x0.min(x as usize);
                r.bbox.x1 = r.bbox.x1.max(x as usize + 1);
                r.bbox.y0 = r.bbox.y0.min(y as usize);
                r.bbox.y1 = r.bbox.y1.max(y as usize + 1);
                r.touches_border |= x == 0 || y == 0 || x as usize + 1 == w || y as usize + 1 == h;
                for dy in -1..=1isize {
                    for dx in -1..=1isize {
                        let edge = dx == 0 || dy == 0;
                        if (dx, dy) == (0, 0) || (connectivity == Connectivity::Four && !edge) {
                            continue;
                        }
                        let (nx, ny) = (x + dx, y + dy);
                        if nx < 0 || ny < 0 || nx >= w as isize || ny >= h as isize {
                            continue;
                        }
                        let q = ny as usize * w + nx as usize;
                        if data[q] == value && labels[q] == 0 {
                            labels[q] = l;
                            stack.push(q);
                        }
                    }
                }
            }
            regions.push(r);
        }
        Components {
            width: w,
            height: h,
            labels,
            regions,
        }
    }

    proptest::proptest! {
        #[test]
        fn runs_label_as_a_flood_fill_does(
            w in 1usize..24,
            h in 1usize..24,
            density in 0.05f64..0.95,
            seed in 0u64..u64::MAX,
        ) {
            // A reproducible random mask (xorshift).
            let mut state = seed | 1;
            let m = Mask::from_fn(w, h, |_, _| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state % 1000) as f64 / 1000.0 < density
            });
            for value in [true, false] {
                for c in [Connectivity::Four, Connectivity::Eight] {
                    proptest::prop_assert_eq!(label(&m, value, c), flood(&m, value, c));
                }
            }
        }
    }

    #[test]
    fn eight_and_four_connectivity() {
        let m = parse(&["#....", ".#..#", "....#", "##..."]);
        let c8 = m.components(Connectivity::Eight);
        assert_eq!(c8.len(), 3);
        let c4 = m.components(Connectivity::Four);
        assert_eq!(c4.len(), 4);
        let big = c8.largest().unwrap();
        assert_eq!(big.area, 2);
        assert_eq!(big.label, 1); // the diagonal pair comes first in row-major order
        assert_eq!(
            c8.regions()[1].bbox,
            PixelRect {
                x0: 4,
                y0: 1,
                x1: 5,
                y1: 3
            }
        );
        assert_eq!(c8.mask(2).count(), 2);
        assert!(c8.regions().iter().all(|r| r.touches_border));
    }

    #[test]
    fn holes_are_found_and_filled() {
        let m = parse(&[
            ".......", ".#####.", ".#..##.", ".#####.", ".##.##.", ".#####.", ".......",
        ]);
        let holes = m.holes();
        assert_eq!(holes.len(), 2);
        assert_eq!(holes[0].area, 2);
        assert_eq!(holes[1].area, 1);
        assert_eq!(holes[1].seed, (3, 4));
        let filled = m.fill_holes();
        assert!(filled.holes().is_empty());
        assert_eq!(filled.count(), m.count() + 3);
        // a background region that reaches the border is not a hole
        let open = parse(&["#####", "#...#", "#.###"]);
        assert!(open.holes().is_empty());
        // a diagonal gap does not open a hole: background is 4-connected
        let diag = parse(&[".###.", "#...#", "#...#", ".###."]);
        assert_eq!(diag.holes().len(), 1);
    }

    #[test]
    fn aligned_rectangles_start_and_end_on_the_grid_or_the_image_edge() {
        let r = PixelRect {
            x0: 33,
            y0: 31,
            x1: 65,
            y1: 40,
        };
        let a = r.aligned(32, 100, 50);
        assert_eq!((a.x0, a.y0, a.x1, a.y1), (32, 0, 96, 50));
        assert!(a.contains(33, 31) && a.contains(64, 39) && !a.contains(96, 0));
        assert!(a.intersects(&r) && r.intersects(&a));
        assert_eq!(a.intersection(&r), Some(r));
        assert_eq!(PixelRect::of_size(100, 50).intersection(&a), Some(a));
        let beside = PixelRect {
            x0: 65,
            y0: 0,
            x1: 70,
            y1: 40,
        };
        assert!(!r.intersects(&beside), "touching is not sharing a pixel");
        let empty = PixelRect {
            x0: 40,
            y0: 35,
            x1: 40,
            y1: 38,
        };
        assert!(!empty.intersects(&r) && !r.intersects(&empty));
        let grown = PixelRect::with_run(Some(PixelRect::with_run(None, 4, 6, 2)), 1, 3, 5);
        assert_eq!((grown.x0, grown.y0, grown.x1, grown.y1), (1, 2, 6, 6));
    }
}
