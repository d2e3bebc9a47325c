//! [`OutlineField`]: the signed distance to a mesh's outline, for the fit's outline term
//! (`energy` module docs, `docs/fit.md`, *The outline term*).
//!
//! A border point slides along its side spline `S` of the object's Coons boundary (Sec. 4.1,
//! the boundary constraint), but between two border points the mesh's edge is the cubic
//! Hermite curve of their positions and tangents. Where `S` turns sharply between them (a
//! seam meeting the outline, the frame's corner in a backdrop mask) that edge cuts the turn,
//! and the pixels it cuts off are painted by no mesh: the data term does not see them (it
//! samples the mesh in parameter space). The outline term measures the edge's distance to
//! the outline, through this field.

use glam::DVec2;
use ogm_geom::{segment_distance, BezierSpline, CoonsPatch};

use crate::polygon_mask;

/// Pixels of margin the field's grid has around the boundary's bounding box.
const MARGIN: f64 = 16.0;

/// Half-width, in cells, of the band along the outline where the distance is exact (to
/// the outline's polygon), not the cell-centre distance transform's.
const BAND: f64 = 3.0;

/// Points of the outline's polygon per pixel of a segment's control polygon.
const POINTS_PER_PIXEL: f64 = 2.0;

/// Most cells of the grid: a larger box (a large photo's object) takes cells of several
/// pixels, so that the field costs about as much as on a 4 MP box.
const MAX_CELLS: f64 = 4.0e6;

/// The signed distance `d(p)` to a Coons boundary's outline (negative inside), on a grid of
/// cell centres, bilinear between them. A cell is a pixel, or `⌈√(box / 4 MP)⌉` pixels a
/// side on a larger box.
///
/// `d` is exact to the outline's polygon (2 points a pixel) within [`BAND`] cells of it;
/// farther out it is the Euclidean distance transform of the polygon's cells (Felzenszwalb &
/// Huttenlocher), `± (d_cells − ½)`, continuous with the band to about half a cell.
pub(crate) struct OutlineField {
    /// Position of the grid's cell `(0, 0)`'s top-left corner (its centre is at `+½` cell).
    origin: DVec2,
    /// The side of a cell, in pixels.
    cell: f64,
    width: usize,
    height: usize,
    d: Vec<f32>,
}

impl OutlineField {
    /// The field of `boundary`'s outline, or `None` when every side is a straight line
    /// (the frame's rectangle: a border edge then lies on its side whatever the fit does,
    /// and the term would be zero).
    pub(crate) fn new(boundary: &CoonsPatch) -> Option<Self> {
        let sides = [
            boundary.top(),
            boundary.right(),
            boundary.bottom(),
            boundary.left(),
        ];
        if sides.iter().all(|s| straight(s)) {
            return None;
        }
        // The closed polygon: top and right forward, bottom and left backward.
        let mut poly: Vec<DVec2> = Vec::new();
        for (k, side) in sides.iter().enumerate() {
            let mut pts = polyline(side);
            if k >= 2 {
                pts.reverse();
            }
            poly.extend(pts);
        }
        let (mut lo, mut hi) = (poly[0], poly[0]);
        for &p in &poly {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        let origin = (lo - DVec2::splat(MARGIN)).floor();
        let span = ((hi + DVec2::splat(MARGIN)).ceil() - origin).max(DVec2::ONE);
        let cell = (span.x * span.y / MAX_CELLS).sqrt().ceil().max(1.0);
        let size = (span / cell).ceil().max(DVec2::ONE);
        let (width, height) = (size.x as usize, size.y as usize);
        // In cell units from here to the end of the build.
        let poly: Vec<DVec2> = poly.iter().map(|&p| (p - origin) / cell).collect();
        // The cells whose centres the polygon holds (even–odd).
        let inside = polygon_mask(width, height, &poly);
        let to_out = inside.distance_to(false);
        let to_in = inside.distance_to(true);
        let mut d: Vec<f32> = inside
            .data()
            .iter()
            .zip(to_out.iter().zip(&to_in))
            .map(|(&i, (&o, &n))| match i {
                true => -(o.min(1e6) - 0.5),
                false => n.min(1e6) - 0.5,
            })
            .collect();
        drop((to_out, to_in));
        // Within the band: the exact distance to the polygon's segments, each segment
        // visiting the cells its box (grown by the band) holds.
        let mut exact = vec![f32::INFINITY; width * height];
        for (k, &a) in poly.iter().enumerate() {
            let b = poly[(k + 1) % poly.len()];
            let (x0, y0) = (
                ((a.x.min(b.x) - BAND - 0.5).floor().max(0.0)) as usize,
                ((a.y.min(b.y) - BAND - 0.5).floor().max(0.0)) as usize,
            );
            let (x1, y1) = (
                ((a.x.max(b.x) + BAND + 0.5).ceil() as usize).min(width),
                ((a.y.max(b.y) + BAND + 0.5).ceil() as usize).min(height),
            );
            for y in y0..y1 {
                for x in x0..x1 {
                    let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    let e = &mut exact[y * width + x];
                    *e = e.min(segment_distance(c, a, b) as f32);
                }
            }
        }
        for ((dv, &e), &i) in d.iter_mut().zip(&exact).zip(inside.data()) {
            if f64::from(e) <= BAND {
                *dv = if i { -e } else { e };
            }
        }
        // Back to pixels.
        let k = cell as f32;
        d.iter_mut().for_each(|v| *v *= k);
        Some(Self {
            origin,
            cell,
            width,
            height,
            d,
        })
    }

    /// `(d(p), ∇d(p))` in pixels, bilinear between cell centres (clamped to the grid,
    /// whose margin keeps a mesh's border well inside it).
    pub(crate) fn sample(&self, p: DVec2) -> (f64, DVec2) {
        let q = (p - self.origin) / self.cell - DVec2::splat(0.5);
        let (w, h) = (self.width, self.height);
        let fx = q.x.clamp(0.0, (w - 1) as f64);
        let fy = q.y.clamp(0.0, (h - 1) as f64);
        let (x0, y0) = (
            (fx as usize).min(w.saturating_sub(2)),
            (fy as usize).min(h.saturating_sub(2)),
        );
        let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
        let (tx, ty) = (fx - x0 as f64, fy - y0 as f64);
        let at = |x: usize, y: usize| f64::from(self.d[y * w + x]);
        let (a, b, c, e) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
        let top = a + (b - a) * tx;
        let bottom = c + (e - c) * tx;
        let value = top + (bottom - top) * ty;
        // Outside the grid the clamped coordinate does not move with `p`.
        let inside_x = q.x > 0.0 && q.x < (w - 1) as f64;
        let inside_y = q.y > 0.0 && q.y < (h - 1) as f64;
        let gx = if inside_x {
            (b - a) * (1.0 - ty) + (e - c) * ty
        } else {
            0.0
        };
        let gy = if inside_y { bottom - top } else { 0.0 };
        (value, DVec2::new(gx, gy) / self.cell)
    }
}

/// Whether every segment of `s` is a straight line traversed along it (control points on
/// the chord).
fn straight(s: &BezierSpline) -> bool {
    s.segments().iter().all(|c| {
        let (p0, p3) = (DVec2::new(c.p0.x, c.p0.y), DVec2::new(c.p3.x, c.p3.y));
        let chord = p3 - p0;
        let len = chord.length();
        [c.p1, c.p2].iter().all(|q| {
            let q = DVec2::new(q.x, q.y) - p0;
            len > 0.0 && chord.perp_dot(q).abs() <= 1e-9 * len * len.max(1.0)
        })
    })
}

/// `s` as a polyline from its start to its end, [`POINTS_PER_PIXEL`] points per pixel of
/// each segment's control polygon (at least 4 a segment), the end point excluded.
fn polyline(s: &BezierSpline) -> Vec<DVec2> {
    let mut out = Vec::new();
    for c in s.segments() {
        let pts = [c.p0, c.p1, c.p2, c.p3].map(|p| DVec2::new(p.x, p.y));
        let len: f64 = (0..3).map(|i| (pts[i + 1] - pts[i]).length()).sum();
        let n = ((len * POINTS_PER_PIXEL).ceil() as usize).clamp(4, 100_000);
        for k in 0..n {
            let t = k as f64 / n as f64;
            let p = kurbo::ParamCurve::eval(c, t);
            out.push(DVec2::new(p.x, p.y));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::{CubicBez, Point};

    /// A disk-like boundary of radius 20 about (40, 30): four quarter arcs.
    fn disk() -> CoonsPatch {
        let k = 0.552_284_749_8 * 20.0;
        let (cx, cy, r) = (40.0, 30.0, 20.0);
        let arc = |a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)| {
            BezierSpline::from_cubic(CubicBez::new(
                Point::new(a.0, a.1),
                Point::new(b.0, b.1),
                Point::new(c.0, c.1),
                Point::new(d.0, d.1),
            ))
        };
        // Corners at the compass points: top W→N, right N→E, left W→S, bottom S→E.
        let (w, n, e, s) = ((cx - r, cy), (cx, cy - r), (cx + r, cy), (cx, cy + r));
        let top = arc(w, (cx - r, cy - k), (cx - k, cy - r), n);
        let right = arc(n, (cx + k, cy - r), (cx + r, cy - k), e);
        let left = arc(w, (cx - r, cy + k), (cx - k, cy + r), s);
        let bottom = arc(s, (cx + k, cy + r), (cx + r, cy + k), e);
        CoonsPatch::try_new(top, right, bottom, left, 1e-9).unwrap()
    }

    #[test]
    fn the_distance_is_signed_and_exact_near_the_outline() {
        let f = OutlineField::new(&disk()).expect("curved");
        let c = DVec2::new(40.0, 30.0);
        for k in 0..36 {
            let dir = DVec2::from_angle(k as f64 * 0.17453);
            // Bilinear between exact samples of a circle's distance (every pixel centre of
            // the cell within the band): within 0.05 px.
            for off in [-2.0, -1.0, -0.3, 0.0, 0.4, 1.5, 2.0] {
                let (d, g) = f.sample(c + dir * (20.0 + off));
                assert!((d - off).abs() < 0.05, "at {off}: {d}");
                assert!(
                    (g.dot(dir) - 1.0).abs() < 0.1,
                    "gradient {g:?} along {dir:?}"
                );
            }
            // Far inside and outside: the transform's distance, within a pixel.
            let (d, _) = f.sample(c + dir * 8.0);
            assert!((d + 12.0).abs() < 1.0, "inside {d}");
            let (d, _) = f.sample(c + dir * 31.0);
            assert!((d - 11.0).abs() < 1.0, "outside {d}");
        }
    }

    #[test]
    fn the_gradient_is_the_bilinear_field_s() {
        let f = OutlineField::new(&disk()).unwrap();
        let h = 1e-6;
        for p in [
            DVec2::new(21.3, 30.7),
            DVec2::new(55.2, 44.1),
            DVec2::new(40.4, 9.6),
        ] {
            let (_, g) = f.sample(p);
            let dx = (f.sample(p + DVec2::X * h).0 - f.sample(p - DVec2::X * h).0) / (2.0 * h);
            let dy = (f.sample(p + DVec2::Y * h).0 - f.sample(p - DVec2::Y * h).0) / (2.0 * h);
            assert!((g.x - dx).abs() < 1e-6 && (g.y - dy).abs() < 1e-6);
        }
    }

    #[test]
    fn a_large_box_takes_larger_cells_and_the_same_distances() {
        // The disk scaled by 80: a 3,200 px disk in a box of about 11 MP, cells of 2 px.
        let big = {
            let d = disk();
            let s = |b: &BezierSpline| b.map_points(|p| p * 80.0);
            CoonsPatch::try_new(s(d.top()), s(d.right()), s(d.bottom()), s(d.left()), 1e-6).unwrap()
        };
        let f = OutlineField::new(&big).unwrap();
        assert_eq!(f.cell, 2.0);
        assert!((f.width * f.height) as f64 <= MAX_CELLS);
        let c = DVec2::new(3200.0, 2400.0);
        for k in 0..36 {
            let dir = DVec2::from_angle(k as f64 * 0.17453);
            for off in [-4.0, -1.0, 0.0, 2.0, 4.0] {
                let (d, g) = f.sample(c + dir * (1600.0 + off));
                // The four cubic arcs are off the circle by up to 2.7·10⁻⁴ of its radius
                // (0.43 px here).
                assert!((d - off).abs() < 0.5, "at {off}: {d}");
                assert!((g.dot(dir) - 1.0).abs() < 0.1, "gradient {g:?}");
            }
        }
    }

    #[test]
    fn a_rectangle_has_no_field() {
        assert!(OutlineField::new(&CoonsPatch::rect(0.0, 0.0, 60.0, 40.0)).is_none());
    }
}
