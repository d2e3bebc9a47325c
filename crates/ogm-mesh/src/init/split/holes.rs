//! Holes of an object cut open (module docs of `init::split`, 1): each large hole by the
//! shortest straight line through it to the outside.

use glam::DVec2;
use ogm_raster::{Connectivity, Mask};

use super::{seam_mask, separate, MIN_PART_AREA};

/// The holes of `mask` of at least [`MIN_PART_AREA`] px (smaller ones are filled, as an
/// unsplit object's are), one mask each.
pub(super) fn large_holes(mask: &Mask) -> Vec<Mask> {
    let bg = mask.inverted().components(Connectivity::Four);
    bg.regions()
        .iter()
        .filter(|r| !r.touches_border && r.area >= MIN_PART_AREA)
        .map(|r| bg.mask(r.label))
        .collect()
}

/// `mask` (with `holes` open in it) cut into parts without those holes: each hole by the
/// straight line through its deepest pixel, in the direction (of 12, every 15°) where the
/// two cuts from the hole to the outside — or to another hole — are shortest together
/// (each hole's next shortest while those do not leave parts that [`separate`] accepts).
pub(super) fn cut_holes(mask: &Mask, holes: &[Mask]) -> Option<Vec<Mask>> {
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
    hole: &Mask,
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
