//! Sub-pixel outer boundary [`Contour`] of a mask component: marching squares at level ½
//! on the lightly Gaussian-smoothed mask, traced into one consistently oriented polygon.

use crate::{gaussian_blur, Connectivity, Image, Mask, RasterError, DEFAULT_TRUNCATE};

/// Options of [`Mask::outer_contour`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContourOptions {
    /// σ (pixels) of the Gaussian applied to the 0/1 mask before contouring: removes the
    /// staircase while keeping straight edges on the pixel boundaries. Default 0.7.
    pub sigma: f32,
    /// Iso-level of the contour in the smoothed mask. Default 0.5.
    pub level: f32,
}

impl Default for ContourOptions {
    fn default() -> Self {
        Self {
            sigma: 0.7,
            level: 0.5,
        }
    }
}

/// A closed polygon in image coordinates (pixel-centre convention: pixel `(i, j)` covers
/// `[i, i+1) × [j, j+1)`). The last point connects back to the first (not repeated).
///
/// Orientation: the shoelace [`Contour::signed_area`] is positive, i.e. with `y` pointing
/// down the object lies to the right of the direction of travel (clockwise as seen on
/// screen, counter-clockwise in a `y`-up frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Contour {
    /// The vertices.
    pub points: Vec<[f64; 2]>,
}

impl Contour {
    /// Shoelace area `½ Σ (x_i y_{i+1} - x_{i+1} y_i)`.
    pub fn signed_area(&self) -> f64 {
        let n = self.points.len();
        let mut a = 0.0;
        for i in 0..n {
            let (p, q) = (self.points[i], self.points[(i + 1) % n]);
            a += p[0] * q[1] - q[0] * p[1];
        }
        0.5 * a
    }

    /// Perimeter length.
    pub fn length(&self) -> f64 {
        let n = self.points.len();
        (0..n)
            .map(|i| {
                let (p, q) = (self.points[i], self.points[(i + 1) % n]);
                (q[0] - p[0]).hypot(q[1] - p[1])
            })
            .sum()
    }
}

impl Mask {
    /// The outer boundary of the largest 8-connected component (holes and other components
    /// are ignored), as a sub-pixel polygon: the component is padded, smoothed with `G_σ`
    /// and contoured at `level` by marching squares on the pixel-centre grid (saddles
    /// joined, as 8-connectivity says; Lorensen & Cline 1987 for the cell cases); of the
    /// closed curves found, the one of largest
    /// area is returned, oriented as documented on [`Contour`]. Parts thinner than about
    /// 1.5σ vanish in the smoothing; a component that vanishes entirely (a lone pixel) is
    /// contoured unsmoothed (a lone pixel gives the diamond through its edge midpoints).
    ///
    /// For another component, contour its own mask: `components.mask(label)`.
    ///
    /// # Errors
    /// [`RasterError::EmptyMask`] if no pixel is object; [`RasterError::Parameter`] for a
    /// bad σ or a level outside `(0, 1)`.
    pub fn outer_contour(&self, options: &ContourOptions) -> Result<Contour, RasterError> {
        if !(options.level > 0.0 && options.level < 1.0) {
            return Err(RasterError::Parameter(format!(
                "contour level must be in (0, 1), got {}",
                options.level
            )));
        }
        let comps = self.components(Connectivity::Eight);
        let region = *comps.largest().ok_or(RasterError::EmptyMask)?;
        let pad = (DEFAULT_TRUNCATE * options.sigma).ceil() as usize + 2;
        let b = region.bbox;
        let (pw, ph) = (b.x1 - b.x0 + 2 * pad, b.y1 - b.y0 + 2 * pad);
        let mut field = Image::new(pw, ph, 1);
        let labels = comps.labels();
        for y in b.y0..b.y1 {
            for x in b.x0..b.x1 {
                if labels[y * self.width() + x] == region.label {
                    field.pixel_mut(x - b.x0 + pad, y - b.y0 + pad)[0] = 1.0;
                }
            }
        }
        // Fill holes: the outer contour must not depend on them.
        let filled = Mask::from_channel(&field, 0, 0.5).fill_holes();
        let raw = filled.to_image();
        let mut loops = march(&gaussian_blur(&raw, options.sigma)?, options.level);
        if loops.is_empty() {
            // A component thinner than the smoothing everywhere (a lone pixel, a 1-px line)
            // vanishes below the level: contour the unsmoothed mask instead.
            loops = march(&raw, options.level);
        }
        let ox = b.x0 as f64 - pad as f64 + 0.5;
        let oy = b.y0 as f64 - pad as f64 + 0.5;
        let best = loops
            .into_iter()
            .map(|pts| Contour {
                points: pts.into_iter().map(|[x, y]| [x + ox, y + oy]).collect(),
            })
            .max_by(|a, b| a.signed_area().abs().total_cmp(&b.signed_area().abs()))
            .ok_or(RasterError::EmptyMask)?;
        Ok(if best.signed_area() < 0.0 {
            Contour {
                points: best.points.into_iter().rev().collect(),
            }
        } else {
            best
        })
    }
}

/// Marching squares on a one-channel field whose samples sit on integer grid nodes
/// `(i, j)`; returns every closed iso-line at `level` in node coordinates. The outermost
/// ring of nodes must be below `level` so that every line closes.
fn march(field: &Image, level: f32) -> Vec<Vec<[f64; 2]>> {
    let (w, h) = (field.width(), field.height());
    let v = |x: usize, y: usize| field.pixel(x, y)[0];
    let inside = |x: usize, y: usize| v(x, y) >= level;
    // Edge ids: horizontal edge (x,y)-(x+1,y) is 2(yw+x), vertical (x,y)-(x,y+1) is 2(yw+x)+1.
    let hid = |x: usize, y: usize| 2 * (y * w + x);
    let vid = |x: usize, y: usize| 2 * (y * w + x) + 1;
    let mut next = vec![usize::MAX; 2 * w * h];
    for y in 0..h - 1 {
        for x in 0..w - 1 {
            // corners in cyclic order TL, TR, BR, BL; edge k joins corner k and k+1
            let c = [(x, y), (x + 1, y), (x + 1, y + 1), (x, y + 1)];
            let ins = c.map(|(a, b)| inside(a, b));
            let edges = [hid(x, y), vid(x + 1, y), hid(x, y + 1), vid(x, y)];
            // leaving crossings (in → out) and entering crossings (out → in) around the cycle
            let mut leaving = [0usize; 2];
            let mut entering = [0usize; 2];
            let (mut nl, mut ne) = (0, 0);
            for k in 0..4 {
                let (a, b) = (ins[k], ins[(k + 1) % 4]);
                if a && !b {
                    leaving[nl] = k;
                    nl += 1;
                } else if !a && b {
                    entering[ne] = k;
                    ne += 1;
                }
            }
            if nl == 0 {
                continue;
            }
            if nl == 1 {
                next[edges[leaving[0]]] = edges[entering[0]];
                continue;
            }
            // Saddle: two inside corners on a diagonal. The field is one 8-connected
            // component, so the two are connected: each leaving crossing joins the next
            // entering one around the cycle (the inside passes through the cell).
            for &l in &leaving[..2] {
                let e = (1..4)
                    .map(|d| (l + d) % 4)
                    .find(|k| entering[..2].contains(k))
                    .expect("a saddle has two entering crossings");
                next[edges[l]] = edges[e];
            }
        }
    }
    let point = |e: usize| -> [f64; 2] {
        let node = e / 2;
        let (x, y) = (node % w, node / w);
        let (x2, y2) = if e % 2 == 0 { (x + 1, y) } else { (x, y + 1) };
        let (a, b) = (f64::from(v(x, y)), f64::from(v(x2, y2)));
        let t = (f64::from(level) - a) / (b - a);
        [
            x as f64 + t * (x2 - x) as f64,
            y as f64 + t * (y2 - y) as f64,
        ]
    };
    let mut seen = vec![false; next.len()];
    let mut loops = Vec::new();
    for start in 0..next.len() {
        if next[start] == usize::MAX || seen[start] {
            continue;
        }
        let mut pts = Vec::new();
        let mut e = start;
        while !seen[e] {
            seen[e] = true;
            pts.push(point(e));
            e = next[e];
            if e == usize::MAX {
                break; // an open line: cannot happen with a padded field
            }
        }
        if e == start {
            loops.push(pts);
        }
    }
    loops
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disk(w: usize, h: usize, cx: f64, cy: f64, r: f64) -> Mask {
        Mask::from_fn(w, h, |x, y| {
            (x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy) <= r
        })
    }

    #[test]
    fn disk_contour_is_round_and_positive() {
        let (cx, cy, r) = (20.3, 17.8, 9.6);
        let m = disk(40, 36, cx, cy, r);
        let c = m.outer_contour(&ContourOptions::default()).unwrap();
        assert!(c.signed_area() > 0.0);
        // area and radius close to the true disk (the pixelisation is within a pixel)
        let area = std::f64::consts::PI * r * r;
        assert!(
            (c.signed_area() - area).abs() < 0.03 * area,
            "{} vs {area}",
            c.signed_area()
        );
        for p in &c.points {
            let d = (p[0] - cx).hypot(p[1] - cy);
            assert!((d - r).abs() < 0.6, "point {p:?} at radius {d}");
        }
        // consistent orientation: the object is on the right of travel in a y-down frame
        let n = c.points.len();
        for i in 0..n {
            let (p, q) = (c.points[i], c.points[(i + 1) % n]);
            let (mx, my) = (0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]));
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            // right-hand normal in y-down coordinates is (-dy, dx)
            let (nx, ny) = (-dy, dx);
            assert!(nx * (cx - mx) + ny * (cy - my) > 0.0);
        }
    }

    #[test]
    fn straight_edges_sit_on_pixel_boundaries() {
        // pixels 5..15 x 4..12: the boundary of the covered area is x = 5 and x = 15
        let m = Mask::from_fn(20, 16, |x, y| (5..15).contains(&x) && (4..12).contains(&y));
        let c = m.outer_contour(&ContourOptions::default()).unwrap();
        let mid: Vec<_> = c
            .points
            .iter()
            .filter(|p| (p[1] - 8.0).abs() < 1.0)
            .collect();
        assert!(!mid.is_empty());
        for p in mid {
            let dx = (p[0] - 5.0).abs().min((p[0] - 15.0).abs());
            assert!(dx < 1e-3, "{p:?}");
        }
        assert!((c.signed_area() - 80.0).abs() < 2.0, "{}", c.signed_area());
    }

    #[test]
    fn holes_and_small_components_are_ignored() {
        let mut m = disk(40, 40, 20.0, 20.0, 12.0);
        for y in 17..23 {
            for x in 17..23 {
                m.set(x, y, false);
            }
        }
        m.set(1, 1, true);
        let c = m.outer_contour(&ContourOptions::default()).unwrap();
        let area = std::f64::consts::PI * 144.0;
        assert!((c.signed_area() - area).abs() < 0.03 * area);
        assert!(matches!(
            Mask::filled(3, 3, false).outer_contour(&ContourOptions::default()),
            Err(RasterError::EmptyMask)
        ));
    }

    #[test]
    fn component_touching_the_image_border_is_closed_along_it() {
        // the left 6 columns are object: the contour runs along x = 6 and closes outside
        // the image on the left (outside counts as background for contouring)
        let m = Mask::from_fn(16, 10, |x, _| x < 6);
        let c = m.outer_contour(&ContourOptions::default()).unwrap();
        assert!(c.signed_area() > 0.0);
        assert!((c.signed_area() - 60.0).abs() < 2.0, "{}", c.signed_area());
        let xs = c.points.iter().map(|p| p[0]);
        let (lo, hi) = xs.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
        assert!(lo.abs() < 1e-3 && (hi - 6.0).abs() < 1e-3, "{lo}..{hi}");
    }

    #[test]
    fn lone_pixel_falls_back_to_the_unsmoothed_mask() {
        let mut m = Mask::filled(5, 5, false);
        m.set(2, 3, true);
        let c = m.outer_contour(&ContourOptions::default()).unwrap();
        assert_eq!(c.points.len(), 4);
        assert!((c.signed_area() - 0.5).abs() < 1e-9);
        let (cx, cy) = c
            .points
            .iter()
            .fold((0.0, 0.0), |(a, b), p| (a + p[0] / 4.0, b + p[1] / 4.0));
        assert!((cx - 2.5).abs() < 1e-9 && (cy - 3.5).abs() < 1e-9);
    }

    #[test]
    fn saddle_joins_diagonal_pixels_into_one_curve() {
        // Two 3×3 blocks touching at a corner are one 8-connected component; the smoothed
        // field has a saddle at the shared corner, which the default options must join,
        // so one curve encloses both.
        let mut m = Mask::filled(12, 12, false);
        for y in 2..5 {
            for x in 2..5 {
                m.set(x, y, true);
                m.set(x + 3, y + 3, true);
            }
        }
        let c = m.outer_contour(&ContourOptions::default()).unwrap();
        let xs: Vec<f64> = c.points.iter().map(|p| p[0]).collect();
        let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(lo < 2.5 && hi > 7.5, "curve spans both blocks: {lo}..{hi}");
    }
}
