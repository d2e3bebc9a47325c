//! The order in which PDF and EPS write a mesh's patches (`docs/formats.md`, *PDF*, Paint
//! order).
//!
//! The mesh shadings paint their patches in stream order, a later one over an earlier one
//! where they overlap (ISO 32000-1, 8.7.4.5.7), which is ogm's own fold rule with the
//! patches in row-major order. Where no two patches overlap, any order paints the same
//! pixels, and the one that costs fewest bytes is the one whose runs stay within a 12-bit
//! tile ([`crate::shading`]: a shading whose box is at most 255.9 px sends 12-bit
//! coordinates, and each shading costs its dictionary, a pattern and references): row-major
//! order sends a 600 px wide mesh as three tiles per patch row. [`patch_order`] writes the
//! patches column block by column block instead, each block as narrow as a tile and
//! row-major within it, unless two patches whose order that changes overlap; then the
//! mesh keeps row-major order.

use glam::DVec2;
use ogm_geom::{BezierPatch, FergusonPatch};
use ogm_mesh::GradientMesh;

use crate::subdivide::{control_extent, MeshPatch};
use crate::svg::control_box;

/// Largest spacing, in canvas units, of the parameter samples of a patch whose positions
/// are tested against another patch's outline ([`overlap`]), and of the points that stand
/// for an outline: 1.5 px.
const SAMPLE_SPACING: f64 = 1.5;

/// Most samples per side of a patch in [`overlap`] (a patch wider than 36 px is sampled
/// more sparsely than [`SAMPLE_SPACING`]).
const MAX_SAMPLES: usize = 24;

/// Most grid cells a patch's box covers in [`patch_order`], on average, before the mesh is
/// written row-major without the test (a regular mesh's patches cover 1–4).
const MAX_CELLS_A_PATCH: usize = 64;

/// The patches of `mesh` as `(col, row)` in the order to write them: blocks of whole
/// columns, each block's control points within `span` canvas units across in `x`, row-major
/// within a block and the blocks left to right — when no two patches that this order puts
/// the other way round from row-major overlap (sampled: [`overlap`]). Otherwise, or when the
/// whole mesh is one block, row-major order.
pub(crate) fn patch_order(mesh: &GradientMesh, span: f64) -> Vec<(usize, usize)> {
    let (cols, rows) = (mesh.cols(), mesh.rows());
    let row_major: Vec<(usize, usize)> = (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (c, r)))
        .collect();
    let blocks = column_blocks(mesh, span);
    if blocks.len() < 2 {
        return row_major;
    }
    let block_of: Vec<usize> = blocks
        .iter()
        .enumerate()
        .flat_map(|(b, range)| range.clone().map(move |_| b))
        .collect();
    let geometry: Vec<FergusonPatch<DVec2>> = row_major
        .iter()
        .map(|&(c, r)| mesh.patch_geometry(c, r))
        .collect();
    let boxes: Vec<(DVec2, DVec2)> = row_major
        .iter()
        .map(|&(c, r)| control_box(&mesh.patch_geometry(c, r).to_bezier().points))
        .collect();
    if !boxes
        .iter()
        .all(|(lo, hi)| lo.is_finite() && hi.is_finite())
    {
        return row_major;
    }
    // Two patches change order exactly when they lie in different blocks and rows, the
    // block order disagreeing with the row order. Only patches whose control boxes meet can
    // overlap: the boxes are binned on a grid of cells, and a pair is looked at in the one
    // cell that holds the lowest corner of their boxes' intersection.
    let flipped = |a: usize, b: usize| {
        let ((ca, ra), (cb, rb)) = (row_major[a], row_major[b]);
        (block_of[ca] < block_of[cb] && ra > rb) || (block_of[cb] < block_of[ca] && rb > ra)
    };
    // Cells the size of the median box: a patch meets the few around it.
    let mut sizes: Vec<f64> = (boxes.iter())
        .map(|(lo, hi)| (*hi - *lo).max_element())
        .collect();
    sizes.sort_unstable_by(f64::total_cmp);
    let cell = sizes.get(sizes.len() / 2).copied().unwrap_or(1.0).max(1.0);
    let at = |v: f64| (v / cell).floor() as i64;
    // A patch far larger than the others (a wild tangent) would fill the grid: such a mesh
    // keeps row-major order.
    let covered: f64 = (boxes.iter())
        .map(|(lo, hi)| ((at(hi.x) - at(lo.x) + 1) as f64) * ((at(hi.y) - at(lo.y) + 1) as f64))
        .sum();
    if covered > (MAX_CELLS_A_PATCH * boxes.len()) as f64 {
        return row_major;
    }
    let mut bins: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (k, (lo, hi)) in boxes.iter().enumerate() {
        for cy in at(lo.y)..=at(hi.y) {
            for cx in at(lo.x)..=at(hi.x) {
                bins.entry((cx, cy)).or_default().push(k);
            }
        }
    }
    let mut keys: Vec<&(i64, i64)> = bins.keys().collect();
    keys.sort_unstable();
    for key in keys {
        let bin = &bins[key];
        for (i, &a) in bin.iter().enumerate() {
            for &b in &bin[i + 1..] {
                let (alo, blo) = (boxes[a].0, boxes[b].0);
                let first = (at(alo.x.max(blo.x)), at(alo.y.max(blo.y))) == *key;
                if first
                    && flipped(a, b)
                    && boxes_meet(boxes[a], boxes[b])
                    && overlap(&geometry[a], &geometry[b])
                {
                    return row_major;
                }
            }
        }
    }
    blocks
        .iter()
        .flat_map(|range| (0..rows).flat_map(move |r| range.clone().map(move |c| (c, r))))
        .collect()
}

/// The mesh's columns cut, left to right, into the longest runs whose control points span
/// at most `span` in `x`.
fn column_blocks(mesh: &GradientMesh, span: f64) -> Vec<std::ops::Range<usize>> {
    let extent = |c: usize| {
        (0..mesh.rows())
            .map(|r| control_box(&mesh.patch_geometry(c, r).to_bezier().points))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (a, b)| {
                (lo.min(a.x), hi.max(b.x))
            })
    };
    let mut out = Vec::new();
    let (mut start, mut lo, mut hi) = (0, f64::INFINITY, f64::NEG_INFINITY);
    for c in 0..mesh.cols() {
        let (a, b) = extent(c);
        let (nlo, nhi) = (lo.min(a), hi.max(b));
        if c > start && nhi - nlo > span {
            out.push(start..c);
            (start, lo, hi) = (c, a, b);
        } else {
            (lo, hi) = (nlo, nhi);
        }
    }
    if mesh.cols() > 0 {
        out.push(start..mesh.cols());
    }
    out
}

/// Whether two of `patches` overlap (sampled, [`overlap`]).
pub(crate) fn any_overlap(patches: &[MeshPatch]) -> bool {
    let geometry: Vec<FergusonPatch<DVec2>> = patches
        .iter()
        .map(|p| FergusonPatch::from_bezier(&BezierPatch { points: p.points }))
        .collect();
    let boxes: Vec<(DVec2, DVec2)> = patches.iter().map(|p| control_box(&p.points)).collect();
    (0..patches.len()).any(|a| {
        (a + 1..patches.len())
            .any(|b| boxes_meet(boxes[a], boxes[b]) && overlap(&geometry[a], &geometry[b]))
    })
}

fn boxes_meet((alo, ahi): (DVec2, DVec2), (blo, bhi): (DVec2, DVec2)) -> bool {
    alo.x <= bhi.x && blo.x <= ahi.x && alo.y <= bhi.y && blo.y <= ahi.y
}

/// Whether two patches overlap, sampled: some point of one at the parameters
/// `((i + ½)/n, (j + ½)/n)` lies inside the other's outline (nonzero winding number of its
/// four sides, `n` points each), `n` the samples per side that keep them within
/// [`SAMPLE_SPACING`] along the patch's control polygon (4 to [`MAX_SAMPLES`]). Patches
/// that only share a side or a corner do not: the samples are strictly inside their own
/// patch. A fold thinner than the samples' spacing can be missed.
fn overlap(a: &FergusonPatch<DVec2>, b: &FergusonPatch<DVec2>) -> bool {
    inside_some(a, &outline(b)) || inside_some(b, &outline(a))
}

/// Samples per side of `p` ([`overlap`]).
fn samples(p: &FergusonPatch<DVec2>) -> usize {
    let (lu, lv) = control_extent(&p.to_bezier().points);
    ((lu.max(lv) / SAMPLE_SPACING).ceil() as usize).clamp(4, MAX_SAMPLES)
}

fn inside_some(p: &FergusonPatch<DVec2>, polygon: &[DVec2]) -> bool {
    let n = samples(p);
    (0..n).any(|j| {
        (0..n).any(|i| {
            let t = |k: usize| (k as f64 + 0.5) / n as f64;
            winding(polygon, p.eval(t(i), t(j))) != 0
        })
    })
}

/// The patch's boundary `u = 0…1` at `v = 0`, `v = 0…1` at `u = 1`, then back along `v = 1`
/// and `u = 0`, as a closed polygon.
fn outline(p: &FergusonPatch<DVec2>) -> Vec<DVec2> {
    let m = samples(p);
    let t = |k: usize| k as f64 / m as f64;
    let mut out = Vec::with_capacity(4 * m);
    out.extend((0..m).map(|k| p.eval(t(k), 0.0)));
    out.extend((0..m).map(|k| p.eval(1.0, t(k))));
    out.extend((0..m).map(|k| p.eval(1.0 - t(k), 1.0)));
    out.extend((0..m).map(|k| p.eval(0.0, 1.0 - t(k))));
    out
}

/// Winding number of a closed polygon around `q` (crossings of the ray `y = q.y` to the
/// right, signed by direction).
fn winding(polygon: &[DVec2], q: DVec2) -> i32 {
    let mut w = 0;
    for (k, &a) in polygon.iter().enumerate() {
        let b = polygon[(k + 1) % polygon.len()];
        let side = (b - a).perp_dot(q - a);
        if a.y <= q.y && b.y > q.y && side > 0.0 {
            w += 1;
        } else if a.y > q.y && b.y <= q.y && side < 0.0 {
            w -= 1;
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::BLOCK_SPAN;
    use ogm_mesh::samples;

    fn x_extent(mesh: &GradientMesh, cols: &[usize]) -> f64 {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &c in cols {
            for r in 0..mesh.rows() {
                let (a, b) = control_box(&mesh.patch_geometry(c, r).to_bezier().points);
                (lo, hi) = (lo.min(a.x), hi.max(b.x));
            }
        }
        hi - lo
    }

    #[test]
    fn a_wide_mesh_is_written_in_column_blocks_row_major_within_each() {
        let mesh = samples::curved(12, 4, 900.0);
        let order = patch_order(&mesh, BLOCK_SPAN);
        let mut sorted = order.clone();
        sorted.sort_by_key(|&(c, r)| (r, c));
        let row_major: Vec<_> = (0..4).flat_map(|r| (0..12).map(move |c| (c, r))).collect();
        assert_eq!(sorted, row_major, "every patch once");
        assert_ne!(order, row_major);
        // Cut the order where it goes back to row 0: each piece is a block of whole columns,
        // row-major, within the span; the blocks run left to right.
        let mut blocks: Vec<Vec<(usize, usize)>> = Vec::new();
        for &(c, r) in &order {
            match blocks.last_mut() {
                Some(b) if !(r == 0 && b.last().is_some_and(|&(_, lr)| lr != 0)) => b.push((c, r)),
                _ => blocks.push(vec![(c, r)]),
            }
        }
        assert!(blocks.len() >= 4, "{} blocks", blocks.len());
        let mut next = 0;
        for b in &blocks {
            let cols: Vec<usize> = b.iter().filter(|p| p.1 == 0).map(|p| p.0).collect();
            assert_eq!(cols, (next..next + cols.len()).collect::<Vec<_>>());
            next += cols.len();
            let want: Vec<_> = (0..4)
                .flat_map(|r| cols.iter().map(move |&c| (c, r)))
                .collect();
            assert_eq!(b, &want);
            assert!(x_extent(&mesh, &cols) <= BLOCK_SPAN);
        }
        assert_eq!(next, 12);
    }

    #[test]
    fn patches_that_would_change_order_over_each_other_keep_row_major_order() {
        // A point on a block seam pushed down and left: the patch above-right of it (second
        // block, row 1) now overlaps the one below-left (first block, row 2), which the
        // block order would paint before it instead of after. (The first block keeps its
        // columns: theirs only narrow.)
        let mut mesh = samples::curved(12, 4, 900.0);
        let blocked = patch_order(&mesh, BLOCK_SPAN);
        let seam = blocked
            .iter()
            .find(|&&(c, _)| {
                c > 0
                    && blocked.iter().position(|&p| p == (c, 0))
                        > blocked.iter().position(|&p| p == (c - 1, 3))
            })
            .expect("a second block")
            .0;
        let a = mesh.point(seam - 1, 1).pos;
        let b = mesh.point(seam + 1, 3).pos;
        let p = mesh.point_mut(seam, 2);
        p.pos += 0.4 * DVec2::new(a.x - b.x, b.y - a.y);
        let a_patch = mesh.patch_geometry(seam - 1, 2);
        let b_patch = mesh.patch_geometry(seam, 1);
        assert!(overlap(&a_patch, &b_patch));
        let row_major: Vec<_> = (0..4).flat_map(|r| (0..12).map(move |c| (c, r))).collect();
        assert_eq!(patch_order(&mesh, BLOCK_SPAN), row_major);
    }

    #[test]
    fn a_patch_far_larger_than_the_others_keeps_row_major_order() {
        // One tangent of 10⁷ px: its patches' boxes would cover some 10¹⁰ cells of the
        // median patch's size (binning them did not end).
        let mut mesh = samples::curved(12, 4, 900.0);
        mesh.point_mut(5, 2).m_u = DVec2::new(1e7, 1e7);
        let row_major: Vec<_> = (0..4).flat_map(|r| (0..12).map(move |c| (c, r))).collect();
        assert_eq!(patch_order(&mesh, BLOCK_SPAN), row_major);
    }

    #[test]
    fn neighbours_do_not_overlap_and_a_fold_does() {
        let mesh = samples::curved(3, 3, 300.0);
        for (a, b) in [((0, 0), (1, 0)), ((0, 0), (1, 1)), ((1, 1), (1, 2))] {
            assert!(!overlap(
                &mesh.patch_geometry(a.0, a.1),
                &mesh.patch_geometry(b.0, b.1)
            ));
        }
        let folded = crate::subdivide::split_patch(
            &samples::folded(64.0),
            0,
            0,
            &crate::SplitOptions {
                tolerance: 0.1 / 255.0,
                ..crate::SplitOptions::default()
            },
        )
        .0;
        // The folded patch's sub-patches overlap somewhere (its bottom over its middle).
        assert!(any_overlap(&folded.patches));
    }
}
