//! Holes of an object cut open (module docs of `init::split`, 1): each large hole by the
//! shortest straight line through it to the outside.

use glam::DVec2;
use ogm_raster::{Connectivity, Mask, PixelRect};

use super::{seam_mask, separate, MIN_PART_AREA};

/// One hole of an object: its pixels in a window of the object's frame (an object may
/// have hundreds of holes; a whole-frame mask each took gigabytes on a 12 MP photo).
#[derive(Clone, Debug)]
pub(super) struct Hole {
    /// The window, in the frame's pixels.
    pub(super) rect: PixelRect,
    /// The hole's pixels in `rect` (a mask of its size).
    pub(super) mask: Mask,
    /// The frame's size.
    frame: (usize, usize),
}

impl Hole {
    /// Pixels in the hole.
    pub(super) fn count(&self) -> usize {
        self.mask.count()
    }

    /// Whether the hole has no pixel (a hole can vanish when halved).
    pub(super) fn is_empty(&self) -> bool {
        self.mask.is_empty()
    }

    /// Whether frame pixel `(x, y)` is in the hole (`false` outside the frame).
    pub(super) fn get_or_false(&self, x: isize, y: isize) -> bool {
        let (x0, y0) = (self.rect.x0 as isize, self.rect.y0 as isize);
        self.mask.get_or_false(x - x0, y - y0)
    }

    /// The hole as a mask of the frame's size.
    #[cfg(test)]
    pub(super) fn to_frame(&self) -> Mask {
        let (w, h) = self.frame;
        self.mask.uncrop(self.rect.x0, self.rect.y0, w, h)
    }

    /// The hole's pixels of `rect` (frame coordinates) as a mask of its size.
    pub(super) fn crop(&self, rect: PixelRect) -> Mask {
        Mask::from_fn(rect.width(), rect.height(), |x, y| {
            self.get_or_false((x + rect.x0) as isize, (y + rect.y0) as isize)
        })
    }

    /// The hole's smallest bounding box, in the frame's pixels (`None` if it is empty).
    pub(super) fn bounding_box(&self) -> Option<PixelRect> {
        let b = self.mask.bounding_box()?;
        let (x0, y0) = (self.rect.x0, self.rect.y0);
        Some(PixelRect {
            x0: b.x0 + x0,
            y0: b.y0 + y0,
            x1: b.x1 + x0,
            y1: b.y1 + y0,
        })
    }

    /// Sets the hole's pixels of `target` (a mask of the frame's size) to `value`.
    pub(super) fn paint(&self, target: &mut Mask, value: bool) {
        let (w, _) = self.frame;
        let data = target.data_mut();
        for y in 0..self.mask.height() {
            for x in 0..self.mask.width() {
                if self.mask.get(x, y) {
                    data[(y + self.rect.y0) * w + x + self.rect.x0] = value;
                }
            }
        }
    }

    /// The hole's pixels that any of `masks` (of the frame's size) covers.
    pub(super) fn covered_by(&self, masks: &[&Mask]) -> usize {
        let (w, _) = self.frame;
        let mut n = 0;
        for y in 0..self.mask.height() {
            for x in 0..self.mask.width() {
                let i = (y + self.rect.y0) * w + x + self.rect.x0;
                if self.mask.get(x, y) && masks.iter().any(|m| m.data()[i]) {
                    n += 1;
                }
            }
        }
        n
    }

    /// The hole on the frame halved ([`Mask::downsample`] of its frame mask, worked out in
    /// its window widened to even coordinates, so that the window's 2 × 2 blocks are the
    /// frame's).
    pub(super) fn downsample(&self) -> Hole {
        let (w, h) = self.frame;
        let r = self.rect;
        let even = PixelRect {
            x0: r.x0 & !1,
            y0: r.y0 & !1,
            x1: (r.x1 + (r.x1 & 1)).min(w),
            y1: (r.y1 + (r.y1 & 1)).min(h),
        };
        let small = self.crop(even).downsample();
        Hole {
            rect: PixelRect {
                x0: even.x0 / 2,
                y0: even.y0 / 2,
                x1: even.x0 / 2 + small.width(),
                y1: even.y0 / 2 + small.height(),
            },
            mask: small,
            frame: (w.div_ceil(2), h.div_ceil(2)),
        }
    }
}

/// `mask` with the pixels of `holes` set to `value` (opened with `false`, filled with
/// `true`).
pub(super) fn with_holes(mask: &Mask, holes: &[Hole], value: bool) -> Mask {
    let mut out = mask.clone();
    for h in holes {
        h.paint(&mut out, value);
    }
    out
}

/// The holes of `mask` of at least [`MIN_PART_AREA`] px (smaller ones are filled, as an
/// unsplit object's are), one each.
pub(super) fn large_holes(mask: &Mask) -> Vec<Hole> {
    let bg = mask.inverted().components(Connectivity::Four);
    let (w, labels) = (mask.width(), bg.labels());
    bg.regions()
        .iter()
        .filter(|r| !r.touches_border && r.area >= MIN_PART_AREA)
        .map(|r| {
            let b = r.bbox;
            Hole {
                rect: b,
                mask: Mask::from_fn(b.width(), b.height(), |x, y| {
                    labels[(y + b.y0) * w + x + b.x0] == r.label
                }),
                frame: (w, mask.height()),
            }
        })
        .collect()
}

/// `mask` (with `holes` open in it) cut into parts without those holes: each hole by the
/// straight line through its deepest pixel, in the direction (of 12, every 15°) where the
/// two cuts from the hole to the outside — or to another hole — are shortest together
/// (each hole's next shortest while those do not leave parts that [`separate`] accepts).
pub(super) fn cut_holes(mask: &Mask, holes: &[Hole]) -> Option<Vec<Mask>> {
    // Per hole, its cuts by total length, shortest first.
    let mut ranked: Vec<Vec<[(DVec2, DVec2); 2]>> = Vec::new();
    for hole in holes {
        // The depth in the hole's bounding box grown by a pixel: the ring around it is
        // outside the hole, so the distances are those of the whole mask.
        let b = hole.bounding_box()?.grown(1, mask.width(), mask.height());
        let depth = hole.crop(b).distance_to_background();
        let (i, _) = depth
            .iter()
            .enumerate()
            .fold((0, f32::MIN), |b, (i, &d)| if d > b.1 { (i, d) } else { b });
        let bw = b.width();
        let origin = DVec2::new((i % bw + b.x0) as f64 + 0.5, (i / bw + b.y0) as f64 + 0.5);
        let mut cuts: Vec<(f64, [(DVec2, DVec2); 2])> = (0..12)
            .filter_map(|k| {
                let t = k as f64 * std::f64::consts::PI / 12.0;
                let d = DVec2::new(t.cos(), t.sin());
                let one = ray_through(mask, hole, origin, d)?;
                let two = ray_through(mask, hole, origin, -d)?;
                let len = one.0.distance(one.1) + two.0.distance(two.1);
                Some((len, [one, two]))
            })
            .collect();
        if cuts.is_empty() {
            return None;
        }
        cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
        ranked.push(cuts.into_iter().map(|c| c.1).collect());
    }
    // The shortest cuts, or each hole's next shortest while the cuts do not leave parts
    // that `separate` accepts.
    let most = ranked.iter().map(Vec::len).max()?;
    (0..most).find_map(|r| {
        let segments: Vec<(DVec2, DVec2)> = ranked
            .iter()
            .flat_map(|cuts| cuts[r.min(cuts.len() - 1)])
            .map(|(a, b)| {
                let d = (b - a).normalize_or_zero();
                (a - d * 2.5, b + d * 2.5)
            })
            .collect();
        separate(mask, &seam_mask(mask, &segments))
    })
}

/// Walking from `origin` (in `hole`) along `d`: the stretch `(entry, exit)` of object
/// pixels between the hole and the first non-object pixel after it (background, another
/// hole or the image's edge); a stretch that ends back in the same hole (the walk grazed
/// its ragged edge) is passed over. `None` if the walk meets no object.
pub(super) fn ray_through(
    mask: &Mask,
    hole: &Hole,
    origin: DVec2,
    d: DVec2,
) -> Option<(DVec2, DVec2)> {
    let at = |p: DVec2| (p.x.floor() as isize, p.y.floor() as isize);
    let limit = (mask.width() + mask.height()) * 4;
    let mut entry = None;
    for s in 0..limit {
        let p = origin + d * (s as f64 * 0.5);
        let (x, y) = at(p);
        let inside = mask.get_or_false(x, y);
        match entry {
            None if inside => entry = Some(p),
            None if hole.get_or_false(x, y) => {}
            None => return None,
            // Back in the hole: the walk only grazed its edge.
            Some(_) if hole.get_or_false(x, y) => entry = None,
            Some(e) if !inside => return Some((e, p)),
            Some(_) => {}
        }
    }
    None
}
