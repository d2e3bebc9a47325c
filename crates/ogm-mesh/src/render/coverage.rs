//! Exact area coverage of a polygon on the pixel grid, by signed-area accumulation.
//!
//! Each polygon edge adds, to every pixel row it crosses, the signed area between itself and
//! the row's right end, spread over the cells it passes (the accumulation scheme of
//! Raph Levien's font-rs); a running sum along each row then gives, per pixel, the
//! polygon's winding-weighted area inside that pixel. `|sum|` clamped to 1 is the coverage
//! of a simple polygon, whatever its orientation.

use std::ops::Range;

use glam::DVec2;

/// A coverage accumulator for rows `y0 .. y0 + height` of a `width`-pixel-wide image.
pub(crate) struct Coverage {
    width: usize,
    y0: usize,
    height: usize,
    acc: Vec<f32>,
    /// Pixels some edge passes through: only there is coverage fractional; elsewhere it is
    /// exactly 0 or 1 (up to the rounding of the running sums).
    touched: Vec<bool>,
}

impl Coverage {
    /// An empty accumulator for the band of rows `y0 .. y0 + height`.
    pub(crate) fn new(width: usize, y0: usize, height: usize) -> Self {
        Self {
            width,
            y0,
            height,
            acc: vec![0.0; (width + 2) * height],
            touched: vec![false; width * height],
        }
    }

    /// Empties the columns `span` of every row, for the next polygon: it must add nothing
    /// outside them (the rest is left as it was, and [`Self::row`] reads only `span`).
    pub(crate) fn clear(&mut self, span: Range<usize>) {
        let stride = self.width + 2;
        // An edge at `x` adds to the cells `⌊x⌋` to `⌈x⌉` (`accumulate`).
        let end = (span.end + 2).min(stride);
        for (acc, touched) in (self.acc.chunks_exact_mut(stride))
            .zip(self.touched.chunks_exact_mut(self.width.max(1)))
        {
            acc[span.start..end].fill(0.0);
            touched[span.clone()].fill(false);
        }
    }

    /// Adds the closed polygon `pts` (last point joins the first).
    pub(crate) fn add_polygon(&mut self, pts: &[DVec2]) {
        for k in 0..pts.len() {
            self.add_line(pts[k], pts[(k + 1) % pts.len()]);
        }
    }

    /// Adds one edge, clipped to the band.
    fn add_line(&mut self, p: DVec2, q: DVec2) {
        if p.y == q.y {
            // No area to add, but the pixels it runs through are partly covered.
            let y = p.y.floor();
            if y >= self.y0 as f64 && y < (self.y0 + self.height) as f64 {
                self.mark(y as usize - self.y0, p.x, q.x);
            }
            return;
        }
        let (dir, a, b) = if p.y < q.y { (1.0, p, q) } else { (-1.0, q, p) };
        let dxdy = (b.x - a.x) / (b.y - a.y);
        let band_lo = self.y0 as f64;
        let band_hi = (self.y0 + self.height) as f64;
        let ya = a.y.max(band_lo);
        let yb = b.y.min(band_hi);
        if ya >= yb {
            return;
        }
        let stride = self.width + 2;
        let wmax = self.width as f64;
        let mut y = ya.floor();
        while y < yb {
            let row = (y as usize) - self.y0;
            let top = y.max(ya);
            let bot = (y + 1.0).min(yb);
            let dy = bot - top;
            let xt = (a.x + dxdy * (top - a.y)).clamp(0.0, wmax);
            let xb = (a.x + dxdy * (bot - a.y)).clamp(0.0, wmax);
            let d = (dy * dir) as f32;
            let line = &mut self.acc[row * stride..(row + 1) * stride];
            accumulate(line, xt, xb, d);
            self.mark(row, xt, xb);
            y += 1.0;
        }
    }

    /// Marks the pixels of band row `row` between `x = a` and `x = b` as touched.
    fn mark(&mut self, row: usize, a: f64, b: f64) {
        if self.width == 0 {
            return;
        }
        let last = self.width as f64 - 1.0;
        let first = a.min(b).floor().clamp(0.0, last) as usize;
        let end = ((a.max(b).ceil() - 1.0).clamp(first as f64, last)) as usize;
        let base = row * self.width;
        self.touched[base + first..=base + end].fill(true);
    }

    /// Whether an edge passes through pixel `x` of band row `row`.
    pub(crate) fn touched(&self, row: usize, x: usize) -> bool {
        self.touched[row * self.width + x]
    }

    /// The coverage of the pixels `span` of band row `row`, after all polygons were added
    /// (none of them left of `span`): the row's running sum, `|sum|` clamped to 1, into
    /// `out[span]`.
    pub(crate) fn row(&self, row: usize, span: Range<usize>, out: &mut [f32]) {
        let stride = self.width + 2;
        let line = &self.acc[row * stride + span.start..row * stride + span.end];
        let mut sum = 0.0f32;
        for (o, &a) in out[span].iter_mut().zip(line) {
            sum += a;
            *o = sum.abs().min(1.0);
        }
    }

    /// Records `id` in `top` (the band's pixels, row-major) at the pixels of the columns
    /// `span` inside the polygon added and away from its edges — its winding number there
    /// is a nonzero integer, `|sum| ≥ ½` — where `top` holds 0. Such a pixel's centre lies
    /// in a triangle of a tessellation whose outer ring the polygon is (the triangles'
    /// signed coverage adds up to the winding number), so the mesh paints it opaque, with
    /// or without anti-aliasing. Called for the meshes in reverse paint order, `top` ends
    /// with the topmost mesh that does so at each pixel. `buf` is a row's buffer, `width`
    /// long.
    pub(crate) fn mark_inside(
        &self,
        span: Range<usize>,
        top: &mut [u32],
        id: u32,
        buf: &mut [f32],
    ) {
        for row in 0..self.height {
            self.row(row, span.clone(), buf);
            let base = row * self.width;
            for x in span.clone() {
                if top[base + x] == 0 && !self.touched[base + x] && buf[x] >= 0.5 {
                    top[base + x] = id;
                }
            }
        }
    }
}

/// One row's share of an edge running from `x = x0` at the row's top to `x = x1` at its
/// bottom, carrying signed height `d`: the cell areas right of the edge.
fn accumulate(line: &mut [f32], xt: f64, xb: f64, d: f32) {
    let (x0, x1) = if xt < xb { (xt, xb) } else { (xb, xt) };
    let x0f = x0.floor();
    let x0i = x0f as usize;
    let x1c = x1.ceil();
    let x1i = x1c as usize;
    if x1i <= x0i + 1 {
        // The edge stays within one cell: split d by the edge's mean x in that cell.
        let xm = (0.5 * (xt + xb) - x0f) as f32;
        line[x0i] += d - d * xm;
        line[x0i + 1] += d * xm;
    } else {
        let s = (1.0 / (x1 - x0)) as f32;
        let x0frac = (x0 - x0f) as f32;
        let a0 = 0.5 * s * (1.0 - x0frac) * (1.0 - x0frac);
        let x1frac = (x1 - x1c + 1.0) as f32;
        let am = 0.5 * s * x1frac * x1frac;
        line[x0i] += d * a0;
        if x1i == x0i + 2 {
            line[x0i + 1] += d * (1.0 - a0 - am);
        } else {
            let a1 = s * (1.5 - x0frac);
            line[x0i + 1] += d * (a1 - a0);
            for cell in &mut line[x0i + 2..x1i - 1] {
                *cell += d * s;
            }
            let a2 = a1 + (x1i - x0i - 3) as f32 * s;
            line[x1i - 1] += d * (1.0 - a2 - am);
        }
        line[x1i] += d * am;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coverage_of(pts: &[DVec2], w: usize, h: usize) -> Vec<f32> {
        let mut c = Coverage::new(w, 0, h);
        c.add_polygon(pts);
        let mut out = vec![0.0; w * h];
        for r in 0..h {
            c.row(r, 0..w, &mut out[r * w..(r + 1) * w]);
        }
        out
    }

    #[test]
    fn axis_aligned_square_is_exact() {
        let sq = [
            DVec2::new(1.25, 1.5),
            DVec2::new(3.75, 1.5),
            DVec2::new(3.75, 3.0),
            DVec2::new(1.25, 3.0),
        ];
        let c = coverage_of(&sq, 5, 4);
        let at = |x: usize, y: usize| c[y * 5 + x];
        assert!((at(1, 1) - 0.75 * 0.5).abs() < 1e-6);
        assert!((at(2, 1) - 0.5).abs() < 1e-6);
        assert!((at(2, 2) - 1.0).abs() < 1e-6);
        assert!((at(3, 2) - 0.75).abs() < 1e-6);
        assert_eq!(at(0, 2), 0.0);
        assert_eq!(at(4, 2), 0.0);
        // Total area is the polygon's area, whichever way it winds.
        let total: f32 = c.iter().sum();
        assert!((total - 2.5 * 1.5).abs() < 1e-5);
        let rev: Vec<DVec2> = sq.iter().rev().copied().collect();
        assert_eq!(coverage_of(&rev, 5, 4), c);
    }

    #[test]
    fn slanted_triangle_area_is_preserved() {
        let tri = [
            DVec2::new(0.3, 0.2),
            DVec2::new(7.9, 2.1),
            DVec2::new(2.2, 6.7),
        ];
        let c = coverage_of(&tri, 9, 8);
        let area = 0.5 * ((tri[1] - tri[0]).perp_dot(tri[2] - tri[0])).abs();
        let total: f32 = c.iter().sum();
        assert!((total as f64 - area).abs() < 1e-4, "{total} vs {area}");
        assert!(c.iter().all(|&v| (0.0..=1.0).contains(&v)));
    }
}
