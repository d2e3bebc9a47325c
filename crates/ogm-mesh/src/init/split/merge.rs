//! Neighbouring parts of a split merged back (module docs of `init::split`, 3).

use ogm_raster::Mask;
use rayon::prelude::*;

use super::super::options::InitOptions;
use super::cuts::solidity;
use super::{window, Folds, MIN_SPLIT_FOLD};

/// `parts` (in paint order, each reaching under the later ones it touches) with
/// neighbouring parts merged back (module docs, 3): cuts are chosen one at a time, and a
/// later cut (or the cut opening a hole) can leave pieces that need not have been
/// separated — a cup's handle cut off the body and cut again where its hole was opened.
/// Two neighbours merge if their union's Coons patch folds no more than the more folded
/// of the two, or folds below [`MIN_SPLIT_FOLD`] (where an object is not split) while the
/// union is about as convex as its parts (its [`solidity`] at least the lesser part's
/// − [`MERGE_SOLIDITY_LOSS`]: a seam along a concavity stays). Each step merges the
/// qualifying pair whose union folds least (the earlier indices first among equals) into
/// the earlier one's place in the paint order, so the overlaps still cover every seam; a
/// union with a hole is never formed (its mesh would paint over the hole).
pub(super) fn merge_parts(parts: Vec<Mask>, options: &InitOptions, folds: &Folds) -> Vec<Mask> {
    if parts.len() < 2 {
        return parts;
    }
    let (w, h) = (parts[0].width(), parts[0].height());
    let all = parts[1..].iter().fold(parts[0].clone(), |u, p| u.or(p));
    let Some(rect) = window(&all, 4) else {
        return parts;
    };
    let shape = |m: &Mask| (folds.of(m, options), solidity(m, options));
    let mut local: Vec<Mask> = parts.iter().map(|p| p.crop(rect)).collect();
    let mut shapes: Vec<(f64, f64)> = local.par_iter().map(shape).collect();
    // The union of two neighbours (they overlap: the earlier reaches under the later) and
    // its shape; `None` if they are not neighbours or their union has a hole.
    let union = |a: &Mask, b: &Mask| -> Option<(f64, f64)> {
        if a.and(b).is_empty() {
            return None;
        }
        let u = a.or(b);
        u.holes().is_empty().then(|| shape(&u))
    };
    let n = local.len();
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .collect();
    let mut merged = vec![vec![None; n]; n];
    let computed: Vec<Option<(f64, f64)>> = pairs
        .par_iter()
        .map(|&(i, j)| union(&local[i], &local[j]))
        .collect();
    for (&(i, j), u) in pairs.iter().zip(computed) {
        merged[i][j] = u;
    }
    loop {
        let n = local.len();
        let qualifies = |i: usize, j: usize, (fold, solid): (f64, f64)| {
            let ((fi, si), (fj, sj)) = (shapes[i], shapes[j]);
            fold <= fi.max(fj)
                || (fold < MIN_SPLIT_FOLD && solid >= si.min(sj) - MERGE_SOLIDITY_LOSS)
        };
        let best = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .filter_map(|(i, j)| {
                merged[i][j]
                    .filter(|&u| qualifies(i, j, u))
                    .map(|u| (u, i, j))
            })
            .min_by(|a, b| {
                a.0 .0
                    .total_cmp(&b.0 .0)
                    .then(a.1.cmp(&b.1))
                    .then(a.2.cmp(&b.2))
            });
        let Some((u, i, j)) = best else {
            break;
        };
        local[i] = local[i].or(&local[j]);
        shapes[i] = u;
        local.remove(j);
        shapes.remove(j);
        merged.remove(j);
        for row in &mut merged {
            row.remove(j);
        }
        let others: Vec<usize> = (0..local.len()).filter(|&k| k != i).collect();
        let again: Vec<Option<(f64, f64)>> = others
            .par_iter()
            .map(|&k| union(&local[i.min(k)], &local[i.max(k)]))
            .collect();
        for (&k, u) in others.iter().zip(again) {
            merged[i.min(k)][i.max(k)] = u;
        }
    }
    local
        .iter()
        .map(|p| p.uncrop(rect.x0, rect.y0, w, h))
        .collect()
}

/// How much less convex than the lesser of two parts their union may be and still merge
/// when it folds more than both (`merge_parts`).
pub const MERGE_SOLIDITY_LOSS: f64 = 0.02;
