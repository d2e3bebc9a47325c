//! Large objects split on their halved mask (module docs of `init::split`, 6): how many
//! halvings, and the parts carried back to the object's pixels.

use ogm_raster::{Connectivity, Mask};

use super::holes::Hole;
use super::{cuts, window};

/// Most object pixels the split works on at full resolution: a larger object is split on
/// its mask halved, once up to [`HALVED_PIXELS`], else until it has at most that many
/// (module docs, 6). 2¹⁶ (a 256 × 256 square). Until session 34 objects up to 2¹⁸ px were
/// split at full resolution: halving those above 2¹⁶ took 2–9 % less CPU on the sample
/// photos, made masks and resampled photos for the same PSNR on average (`docs/init.md`);
/// halving them down to 2¹⁴ px lost up to 0.28 dB.
pub const SPLIT_PIXELS: usize = 1 << 16;

/// Most object pixels of a mask halved for the split ([`SPLIT_PIXELS`]): a larger object
/// is halved until it has at most this many. Halving objects of 2¹⁸–2²⁰ px twice, down to
/// 2¹⁶, lost 0.66 dB on the cherries' mask at 2.5× (`docs/init.md`).
pub const HALVED_PIXELS: usize = 1 << 18;

/// How many times `filled` is halved for the split: 0 up to [`SPLIT_PIXELS`] object
/// pixels, else at least once and as often as brings it to [`HALVED_PIXELS`], or fewer if
/// one of the `holes` would vanish (it would be painted over).
pub(super) fn coarse_steps(filled: &Mask, holes: &[Hole]) -> u32 {
    let count = filled.count();
    let mut steps = u32::from(count > SPLIT_PIXELS);
    while count >> (2 * steps) > HALVED_PIXELS {
        steps += 1;
    }
    let mut small: Vec<Hole> = holes.to_vec();
    for s in 0..steps {
        small = small.iter().map(Hole::downsample).collect();
        if small.iter().any(Hole::is_empty) {
            return s;
        }
    }
    steps
}

/// The parts of the object `full` (its large holes open) from the parts `coarse` (in
/// paint order) of its mask halved `steps` times: each object pixel goes to the part seen
/// there — the last in paint order whose coarse mask holds it — interpolated bilinearly
/// between the four coarse pixels around it (the larger weight wins, the later part among
/// equals), so the seams are smooth lines, not staircases of `2^steps` px. Object pixels
/// that no part reaches, and pieces of a part cut off from its largest piece, go to a
/// neighbouring part (the first in paint order), and the parts are completed as a cut's
/// are ([`cuts::complete`]: each reaches under the later ones). `None` if that fails.
pub(super) fn refine_parts(full: &Mask, coarse: &[Mask], steps: u32) -> Option<Vec<Mask>> {
    const NONE: u8 = u8::MAX;
    if coarse.is_empty() || coarse.len() >= NONE as usize {
        return None;
    }
    let (cw, ch) = (coarse[0].width(), coarse[0].height());
    let mut seen = vec![NONE; cw * ch];
    for (k, p) in coarse.iter().enumerate() {
        for (s, &b) in seen.iter_mut().zip(p.data()) {
            if b {
                *s = k as u8;
            }
        }
    }
    let rect = window(full, 2)?;
    let local = full.crop(rect);
    let (w, h) = (local.width(), local.height());
    let scale = f64::from(1u32 << steps);
    let mut label = vec![NONE; w * h];
    for y in 0..h {
        let gy = ((y + rect.y0) as f64 + 0.5) / scale - 0.5;
        let (y0, ty) = (gy.floor(), gy - gy.floor());
        let rows = [y0, y0 + 1.0].map(|v| (v.max(0.0) as usize).min(ch - 1));
        for x in 0..w {
            if !local.get(x, y) {
                continue;
            }
            let gx = ((x + rect.x0) as f64 + 0.5) / scale - 0.5;
            let (x0, tx) = (gx.floor(), gx - gx.floor());
            let cols = [x0, x0 + 1.0].map(|v| (v.max(0.0) as usize).min(cw - 1));
            let around = [
                (seen[rows[0] * cw + cols[0]], (1.0 - tx) * (1.0 - ty)),
                (seen[rows[0] * cw + cols[1]], tx * (1.0 - ty)),
                (seen[rows[1] * cw + cols[0]], (1.0 - tx) * ty),
                (seen[rows[1] * cw + cols[1]], tx * ty),
            ];
            label[y * w + x] = if around.iter().all(|a| a.0 == around[0].0) {
                around[0].0
            } else {
                // The part of the largest weight (an object pixel takes a part if any is
                // around it); the later part among equals.
                let weight =
                    |l: u8| -> f64 { around.iter().filter(|a| a.0 == l).map(|a| a.1).sum() };
                around
                    .iter()
                    .map(|a| a.0)
                    .filter(|&l| l != NONE)
                    .map(|l| (weight(l), l))
                    .max_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                    .map_or(NONE, |b| b.1)
            };
        }
    }
    // Unreached pixels, then the cut-off pieces of parts, go to a neighbouring part.
    let n = coarse.len();
    let mut barred = vec![NONE; w * h];
    for round in 0..4 {
        spread(&local, &mut label, &barred);
        if round == 3 {
            break;
        }
        // Each part's bounding box, then its pieces there.
        let mut boxes = vec![(usize::MAX, usize::MAX, 0, 0); n];
        for (i, &l) in label.iter().enumerate() {
            if l != NONE {
                let b = &mut boxes[usize::from(l)];
                let (x, y) = (i % w, i / w);
                *b = (b.0.min(x), b.1.min(y), b.2.max(x + 1), b.3.max(y + 1));
            }
        }
        let mut moved = false;
        for (k, &(x0, y0, x1, y1)) in boxes.iter().enumerate() {
            if x0 >= x1 {
                continue;
            }
            let bw = x1 - x0;
            let part = Mask::from_fn(bw, y1 - y0, |x, y| label[(y + y0) * w + x + x0] == k as u8);
            let comps = part.components(Connectivity::Eight);
            if comps.len() < 2 {
                continue;
            }
            let keep = comps.largest()?.label;
            for (i, &c) in comps.labels().iter().enumerate() {
                if c != 0 && c != keep {
                    let g = (i / bw + y0) * w + i % bw + x0;
                    label[g] = NONE;
                    barred[g] = k as u8;
                    moved = true;
                }
            }
        }
        if !moved {
            break;
        }
    }
    if local
        .data()
        .iter()
        .zip(&label)
        .any(|(&m, &l)| m && l == NONE)
    {
        return None;
    }
    let parts: Vec<Mask> = (0..n)
        .map(|k| Mask::from_fn(w, h, |x, y| label[y * w + x] == k as u8))
        .filter(|p| !p.is_empty())
        .collect();
    // A part may still enclose a hole that its cut did not open (a small hole's cut whose
    // two sides one part took back): its mesh paints over that hole, as a part split at full
    // resolution does (its holes filled), rather than the whole object's mesh painting
    // over every hole.
    let parts = cuts::complete(&local, parts)?;
    let (fw, fh) = (full.width(), full.height());
    Some(
        parts
            .iter()
            .map(|p| p.uncrop(rect.x0, rect.y0, fw, fh))
            .collect(),
    )
}

/// Object pixels of `mask` without a label take the smallest label among their
/// 8-neighbours other than the one `barred` for them, front after front (every pixel of a
/// front from the labels before it), until no front is left: one pass over the mask and
/// the pixels labelled.
fn spread(mask: &Mask, label: &mut [u8], barred: &[u8]) {
    const NONE: u8 = u8::MAX;
    let (w, h) = (mask.width(), mask.height());
    let around = |i: usize| {
        let (x, y) = ((i % w) as isize, (i / w) as isize);
        (-1..=1isize)
            .flat_map(move |dy| (-1..=1isize).map(move |dx| (x + dx, y + dy)))
            .filter(move |&(nx, ny)| {
                (nx, ny) != (x, y) && nx >= 0 && ny >= 0 && nx < w as isize && ny < h as isize
            })
            .map(move |(nx, ny)| ny as usize * w + nx as usize)
    };
    let open = |i: usize, label: &[u8]| mask.data()[i] && label[i] == NONE;
    let mut front: Vec<usize> = (0..w * h)
        .filter(|&i| open(i, label) && around(i).any(|n| label[n] != NONE))
        .collect();
    while !front.is_empty() {
        let taken: Vec<(usize, u8)> = front
            .iter()
            .filter_map(|&i| {
                around(i)
                    .map(|n| label[n])
                    .filter(|&l| l != NONE && l != barred[i])
                    .min()
                    .map(|l| (i, l))
            })
            .collect();
        for &(i, l) in &taken {
            label[i] = l;
        }
        let mut next: Vec<usize> = taken
            .iter()
            .flat_map(|&(i, _)| around(i))
            .filter(|&n| open(n, label))
            .collect();
        next.sort_unstable();
        next.dedup();
        front = next;
    }
}
