//! [`overlay`]: mesh lines and points drawn over an image (anti-aliased), to look at an
//! initial or fitted mesh.

use glam::DVec2;
use ogm_geom::segment_distance;
use ogm_raster::Image;

use crate::GradientMesh;

/// Options of [`overlay`].
#[derive(Clone, Debug, PartialEq)]
pub struct OverlayOptions {
    /// Stroke width of the mesh lines, pixels. Default 1.0.
    pub line_width: f64,
    /// Straight pieces per patch edge. Default 16.
    pub samples_per_edge: usize,
    /// Radius of the dots on the mesh points, pixels (0: none). Default 1.5.
    pub point_radius: f64,
    /// Line colours (RGB in `[0, 1]`), one per mesh, cycled. Default yellow, cyan, magenta,
    /// green.
    pub colors: Vec<[f32; 3]>,
    /// Colour of the mesh-point dots. Default white.
    pub point_color: [f32; 3],
}

impl Default for OverlayOptions {
    fn default() -> Self {
        Self {
            line_width: 1.0,
            samples_per_edge: 16,
            point_radius: 1.5,
            colors: vec![
                [1.0, 0.9, 0.1],
                [0.1, 0.9, 1.0],
                [1.0, 0.2, 0.9],
                [0.2, 1.0, 0.3],
            ],
            point_color: [1.0, 1.0, 1.0],
        }
    }
}

/// Coverage layer: per pixel the largest coverage of any stroke drawn on it.
struct Layer {
    w: usize,
    h: usize,
    cov: Vec<f32>,
}

impl Layer {
    fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            cov: vec![0.0; w * h],
        }
    }

    /// A round-capped segment of half-width `r`: pixel coverage
    /// `clamp(r + ½ − d, 0, 1)` with `d` the distance from the pixel centre to the
    /// segment (a one-pixel box filter's approximation).
    fn segment(&mut self, a: DVec2, b: DVec2, r: f64) {
        if !(a.is_finite() && b.is_finite()) {
            return;
        }
        let pad = r + 1.0;
        let lo = a.min(b) - DVec2::splat(pad);
        let hi = a.max(b) + DVec2::splat(pad);
        let x0 = lo.x.floor().max(0.0) as usize;
        let y0 = lo.y.floor().max(0.0) as usize;
        let x1 = (hi.x.ceil().max(0.0) as usize).min(self.w);
        let y1 = (hi.y.ceil().max(0.0) as usize).min(self.h);
        for y in y0..y1 {
            for x in x0..x1 {
                let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let d = segment_distance(c, a, b);
                let k = ((r + 0.5 - d).clamp(0.0, 1.0)) as f32;
                let p = &mut self.cov[y * self.w + x];
                *p = p.max(k);
            }
        }
    }

    fn composite(&self, out: &mut Image, color: [f32; 3]) {
        for (i, &k) in self.cov.iter().enumerate() {
            if k > 0.0 {
                let (x, y) = (i % self.w, i / self.w);
                let px = out.pixel_mut(x, y);
                for c in 0..3 {
                    px[c] += (color[c] - px[c]) * k;
                }
            }
        }
    }
}

/// The image (as RGB) with every mesh's patch edges drawn as anti-aliased polylines
/// (each edge is the patch's own cubic curve, sampled) and dots on the mesh points, meshes
/// in paint order, each in its colour.
pub fn overlay(image: &Image, meshes: &[GradientMesh], options: &OverlayOptions) -> Image {
    let mut out = image.to_rgb();
    let (w, h) = (out.width(), out.height());
    let n = options.samples_per_edge.max(1);
    let r = 0.5 * options.line_width.max(0.0);
    for (k, mesh) in meshes.iter().enumerate() {
        let mut lines = Layer::new(w, h);
        let (cols, rows) = (mesh.cols(), mesh.rows());
        for row in 0..rows {
            for col in 0..cols {
                let p = mesh.patch_geometry(col, row);
                let mut edge = |f: &dyn Fn(f64) -> DVec2| {
                    let mut prev = f(0.0);
                    for s in 1..=n {
                        let q = f(s as f64 / n as f64);
                        lines.segment(prev, q, r);
                        prev = q;
                    }
                };
                edge(&|t| p.eval(t, 0.0));
                edge(&|t| p.eval(0.0, t));
                if row + 1 == rows {
                    edge(&|t| p.eval(t, 1.0));
                }
                if col + 1 == cols {
                    edge(&|t| p.eval(1.0, t));
                }
            }
        }
        let color = if options.colors.is_empty() {
            [1.0, 1.0, 0.0]
        } else {
            options.colors[k % options.colors.len()]
        };
        lines.composite(&mut out, color);
        if options.point_radius > 0.0 {
            let mut dots = Layer::new(w, h);
            for q in mesh.points() {
                dots.segment(q.pos, q.pos, options.point_radius);
            }
            dots.composite(&mut out, options.point_color);
        }
    }
    out
}
