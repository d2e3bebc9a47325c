//! One mesh's pixels in one band of rows: the fold keys its triangles leave, their colours,
//! and their compositing over what is drawn (module docs of `render`, steps 3–6).

use std::ops::Range;

use glam::{DVec2, DVec3};
use ogm_geom::PowerPatch;

use super::coverage::Coverage;
use super::MARGIN;

/// Fold key of a covered pixel: `(patch index + 1, v + 1, u + 1)` packed so that integer
/// order is lexicographic order (positive `f32`s order like their bit patterns; `u`, `v`
/// stay above −1 as Newton's box allows at most one cell of overshoot); the largest wins,
/// and 0 means "not covered".
pub(super) type Key = u128;

#[inline]
pub(super) fn pack_key(patch: usize, uv: DVec2) -> Key {
    let (u, v) = ((uv.x + 1.0).max(0.0) as f32, (uv.y + 1.0).max(0.0) as f32);
    ((patch as u128 + 1) << 64) | (v.to_bits() as u128) << 32 | u.to_bits() as u128
}

#[inline]
fn unpack_key(k: Key) -> Option<(usize, f64, f64)> {
    (k != 0).then(|| {
        let patch = (k >> 64) as usize - 1;
        let v = f32::from_bits((k >> 32) as u32) as f64 - 1.0;
        let u = f32::from_bits(k as u32) as f64 - 1.0;
        (patch, v, u)
    })
}

/// One mesh's pixels for one band, plus [`MARGIN`] rows either side.
pub(super) struct Layer {
    pub(super) width: usize,
    /// The band's own rows.
    y0: usize,
    rows: usize,
    /// The layer's rows (band plus margins, clipped to the image).
    pub(super) ly0: usize,
    pub(super) lrows: usize,
    pub(super) key: Vec<Key>,
    rgb: Vec<[f32; 3]>,
    /// Per layer pixel, the least `m + 1` over the band pixels within [`MARGIN`] of it of
    /// the topmost mesh `m` that paints them opaque (0: none does; [`Layer::occlude`]).
    pub(super) hidden: Vec<u32>,
}

impl Layer {
    pub(super) fn new(width: usize, height: usize, y0: usize, rows: usize) -> Self {
        let ly0 = y0.saturating_sub(MARGIN);
        let lrows = (y0 + rows + MARGIN).min(height) - ly0;
        let n = width * lrows;
        Self {
            width,
            y0,
            rows,
            ly0,
            lrows,
            key: vec![0; n],
            rgb: vec![[0.0; 3]; n],
            hidden: Vec::new(),
        }
    }

    /// Whether the pixel `(x, ly)` of the layer is covered with its four neighbours: the
    /// outline passing there is a fold's inner edge, not the mesh's silhouette.
    fn interior(&self, x: usize, ly: usize) -> bool {
        let w = self.width;
        let k = |xx: usize, yy: usize| self.key[yy * w + xx] != 0;
        x > 0
            && x + 1 < w
            && ly > 0
            && ly + 1 < self.lrows
            && k(x - 1, ly)
            && k(x + 1, ly)
            && k(x, ly - 1)
            && k(x, ly + 1)
    }

    /// Sets [`Layer::hidden`] from `top` (the band's pixels, row-major: `m + 1` for the
    /// topmost mesh `m` known to paint the pixel opaque, 0 if none; [`Coverage::mark_inside`]):
    /// the least `top` over the band pixels within [`MARGIN`] of each layer pixel. Mesh `m`
    /// need not cover nor evaluate the pixels whose `hidden` is over `m + 1`: later meshes
    /// paint every band pixel within reach opaque, and what an output pixel reads of its
    /// layer — its neighbours' coverage ([`Layer::interior`]) and the colours of its fringe
    /// fill ([`Layer::neighbour_color`]) — lies within [`MARGIN`] of it.
    pub(super) fn occlude(&mut self, top: &[u32]) {
        let w = self.width;
        // The least over `x − MARGIN ..= x + MARGIN` in each band row, then over the rows.
        let mut across = vec![0u32; w * self.rows];
        for (t, a) in top.chunks_exact(w).zip(across.chunks_exact_mut(w)) {
            for (x, a) in a.iter_mut().enumerate() {
                let lo = x.saturating_sub(MARGIN);
                let hi = (x + MARGIN + 1).min(w);
                *a = t[lo..hi].iter().copied().min().unwrap_or(0);
            }
        }
        self.hidden.clear();
        self.hidden.resize(w * self.lrows, 0);
        for ly in 0..self.lrows {
            // Band rows within MARGIN of the layer row.
            let y = self.ly0 + ly;
            let r0 = y.saturating_sub(MARGIN).max(self.y0) - self.y0;
            let r1 = (y + MARGIN + 1).min(self.y0 + self.rows) - self.y0;
            let out = &mut self.hidden[ly * w..(ly + 1) * w];
            out.fill(u32::MAX);
            for r in r0..r1 {
                for (o, &a) in out.iter_mut().zip(&across[r * w..(r + 1) * w]) {
                    *o = (*o).min(a);
                }
            }
        }
    }

    /// Uncovers the columns `span` of every row (the rest is not read until cleared).
    pub(super) fn clear(&mut self, span: Range<usize>) {
        for row in self.key.chunks_exact_mut(self.width) {
            row[span.clone()].fill(0);
        }
    }

    /// Evaluates the colour patch of every covered pixel of the columns `span` at its
    /// winning `(u, v)`.
    pub(super) fn resolve_colors(&mut self, color: &[PowerPatch<DVec3>], span: Range<usize>) {
        let rows = self.key.chunks_exact(self.width);
        for (keys, rgbs) in rows.zip(self.rgb.chunks_exact_mut(self.width)) {
            for (k, rgb) in keys[span.clone()].iter().zip(&mut rgbs[span.clone()]) {
                if let Some((patch, v, u)) = unpack_key(*k) {
                    let c = color[patch].eval(u, v);
                    *rgb = [c.x as f32, c.y as f32, c.z as f32];
                }
            }
        }
    }

    /// Calls `f(row, x, patch, u, v)` for every covered pixel of the columns `span` in the
    /// band's own rows (`row` counted from the band's first): the patch point the fold rule
    /// keeps there.
    pub(super) fn for_each_seen(
        &self,
        span: Range<usize>,
        mut f: impl FnMut(usize, usize, usize, f64, f64),
    ) {
        for row in 0..self.rows {
            let ly = self.y0 + row - self.ly0;
            let keys = &self.key[ly * self.width..(ly + 1) * self.width];
            for x in span.clone() {
                if let Some((patch, v, u)) = unpack_key(keys[x]) {
                    f(row, x, patch, u, v);
                }
            }
        }
    }

    /// The mean colour of covered pixels within `radius` of layer pixel `(x, ly)`.
    fn neighbour_color(&self, x: usize, ly: usize, radius: usize) -> Option<[f32; 3]> {
        // f64 sums: the mean of equal colours is that colour exactly.
        let (mut sum, mut n) = ([0.0f64; 3], 0u32);
        for yy in ly.saturating_sub(radius)..(ly + radius + 1).min(self.lrows) {
            for xx in x.saturating_sub(radius)..(x + radius + 1).min(self.width) {
                let i = yy * self.width + xx;
                if self.key[i] != 0 {
                    for c in 0..3 {
                        sum[c] += self.rgb[i][c] as f64;
                    }
                    n += 1;
                }
            }
        }
        (n > 0).then(|| sum.map(|s| (s / n as f64) as f32))
    }

    /// Composites the columns `span` of this layer over the band's output pixels
    /// (straight-alpha RGBA), with alpha from `coverage` (anti-aliased; with a row's buffer
    /// the width of the image) or from centre coverage alone.
    pub(super) fn composite_over(
        &self,
        out: &mut [f32],
        mut coverage: Option<(&Coverage, &mut Vec<f32>)>,
        span: Range<usize>,
    ) {
        let w = self.width;
        for row in 0..self.rows {
            let ly = self.y0 + row - self.ly0;
            let (coverage, cov_row): (Option<&Coverage>, &[f32]) = match coverage.as_mut() {
                Some((cov, buf)) => {
                    cov.row(row, span.clone(), buf);
                    (Some(*cov), &buf[..])
                }
                None => (None, &[]),
            };
            for x in span.clone() {
                let i = ly * w + x;
                let covered = self.key[i] != 0;
                let (rgb, a) = match coverage {
                    None if covered => (self.rgb[i], 1.0),
                    None => continue,
                    Some(cov) => {
                        // Away from the outline coverage is exactly 0 or 1: trust the centre
                        // sample there (folds can paint outside the outline polygon, whose
                        // winding there is 0). On the outline, the area coverage is alpha.
                        let a = if cov.touched(row, x) && !(covered && self.interior(x, ly)) {
                            cov_row[x]
                        } else if covered {
                            1.0
                        } else {
                            0.0
                        };
                        if covered {
                            (self.rgb[i], if a > 0.0 { a } else { 1.0 })
                        } else if a > 0.0 {
                            match self
                                .neighbour_color(x, ly, 1)
                                .or_else(|| self.neighbour_color(x, ly, MARGIN))
                            {
                                Some(rgb) => (rgb, a),
                                None => continue,
                            }
                        } else {
                            continue;
                        }
                    }
                };
                let o = &mut out[(row * w + x) * 4..(row * w + x) * 4 + 4];
                if o[3] == 0.0 || a == 1.0 {
                    o.copy_from_slice(&[rgb[0], rgb[1], rgb[2], a]);
                    continue;
                }
                // Straight-alpha `over`: α = a + α_o(1 − a), C = (a·c + α_o(1 − a)·C_o)/α.
                let ob = o[3] * (1.0 - a);
                let oa = a + ob;
                for c in 0..3 {
                    o[c] = (rgb[c] * a + o[c] * ob) / oa;
                }
                o[3] = oa;
            }
        }
    }
}
