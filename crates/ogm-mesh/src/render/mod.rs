//! The renderer: rasterises gradient meshes into an RGBA float image with the exact Hermite
//! colour of the patch point under each pixel centre (paper Eq. 3).
//!
//! How it works, per mesh:
//!
//! 1. **Tessellate.** Each patch column is cut into `n_c` steps of `u` and each patch row
//!    into `n_r` steps of `v`, so that no cell is longer than about
//!    [`RenderOptions::cell_size`] pixels; the counts are shared along whole columns/rows, so
//!    neighbouring patches cut their shared edge at the same parameters, and every grid
//!    vertex is evaluated once: the triangles of two patches share bit-identical edges and
//!    no crack or double seam can appear.
//! 2. **Cover.** Pixel centres inside a cell's two triangles (an antisymmetric tie rule on
//!    edges, edge functions evaluated in a canonical vertex order) get a first `(u, v)` by
//!    barycentric interpolation, refined by Newton's method on the true patch map
//!    `m(u, v) = centre` (2×2 Jacobian; kept only if it converges near the cell).
//! 3. **Folds.** Where a mesh covers a pixel more than once, PDF's rule for shading types
//!    6 and 7 decides (ISO 32000-1, 8.7.4.5.7): a later patch paints over an earlier one
//!    and, within a patch, the larger `v` wins, then the larger `u`. Each pixel keeps the
//!    largest key `(patch index, v, u)`, so the result does not depend on visiting order.
//! 4. **Colour** is the patch's colour Ferguson patch at the final `(u, v)`.
//! 5. **Anti-aliasing** (optional): the exact area coverage of the mesh's outer boundary
//!    polygon (the tessellation's outer ring) becomes alpha; boundary pixels whose centre
//!    lies just outside the mesh take the mean colour of covered neighbours.
//!
//! 6. **Occlusion.** Where several meshes meet a band of rows, the pixels inside each mesh's
//!    outline and away from it (nonzero winding number, no edge through the pixel) are
//!    found first, from the top mesh down: a later mesh paints them opaque, so an earlier
//!    mesh neither covers nor evaluates a pixel whose every band pixel within the fringe
//!    fill's reach is so painted. The output is the same as evaluating every mesh
//!    everywhere.
//!
//! Meshes composite with the `over` operator in the given order. Work is split in bands of
//! rows processed in parallel (rayon); each band's pixels depend only on the input, so the
//! output is the same bytes for any thread count.

mod coverage;
mod layer;
mod options;
mod overlay;

pub use self::options::RenderOptions;
pub use self::overlay::{overlay, OverlayOptions};

use std::ops::Range;

use glam::{DVec2, DVec3};
use ogm_geom::PowerPatch;
use ogm_raster::Image;
use rayon::prelude::*;

use self::coverage::Coverage;
use self::layer::{pack_key, Layer};
use crate::{GradientMesh, MeshError};

/// Rows per parallel work unit.
const BAND: usize = 16;
/// How far (in patch parameter) a pixel may be evaluated beyond its patch's border: enough
/// for the flat cells' chord error along a curved border between patches.
const OVERSHOOT: f64 = 0.02;
/// Extra rows a band's layer covers above and below it, for the fringe colour fill.
const MARGIN: usize = 2;
/// Pixels a mesh's span in a band ([`Tessellation::span`]) reaches past its cells: the
/// pixel an edge ends in, then the fringe fill's [`MARGIN`] and the interior test's
/// neighbour beyond it.
const SPAN_MARGIN: usize = MARGIN + 2;
/// Largest output side accepted, in pixels.
pub const MAX_RENDER_SIDE: usize = 1 << 15;

/// Renders `meshes` in paint order into a straight-alpha RGBA image (transparent where no
/// mesh is). For outputs too large to hold as floats, [`Renderer::render_rows`] renders
/// any run of rows with the same pixels.
///
/// # Errors
/// As [`Renderer::new`].
pub fn render(meshes: &[GradientMesh], opts: &RenderOptions) -> Result<Image, MeshError> {
    let renderer = Renderer::new(meshes, opts)?;
    let (w, h) = (opts.width, opts.height);
    let data = renderer.render_rows(0, h);
    Ok(Image::try_from_vec(w, h, 4, data)?)
}

/// Meshes tessellated once for an output size, rendered by runs of rows: what
/// [`render`] does whole, in pieces of bounded memory (each band of rows depends only on
/// the input, so the pieces are the same pixels as the whole).
pub struct Renderer {
    tess: Vec<Tessellation>,
    width: usize,
    height: usize,
    antialias: bool,
    /// Every mesh's work over whole rows, not its span (a test's reference).
    #[cfg(test)]
    full_rows: bool,
    /// Every mesh evaluated everywhere, without occlusion (a test's reference).
    #[cfg(test)]
    every_mesh: bool,
}

impl Renderer {
    /// Tessellates `meshes` for `opts`.
    ///
    /// # Errors
    /// [`MeshError::RenderSize`] for a side of 0 or over [`MAX_RENDER_SIDE`], or a scale
    /// that is not finite and positive.
    pub fn new(meshes: &[GradientMesh], opts: &RenderOptions) -> Result<Self, MeshError> {
        let (w, h) = (opts.width, opts.height);
        if w == 0 || h == 0 || w > MAX_RENDER_SIDE || h > MAX_RENDER_SIDE {
            return Err(MeshError::RenderSize(format!(
                "{w}x{h} pixels (each side must be 1 to {MAX_RENDER_SIDE})"
            )));
        }
        if !(opts.scale.is_finite() && opts.scale.x > 0.0 && opts.scale.y > 0.0) {
            return Err(MeshError::RenderSize(format!(
                "scale {} must be positive",
                opts.scale
            )));
        }
        let cell = if opts.cell_size.is_finite() && opts.cell_size > 0.0 {
            opts.cell_size
        } else {
            8.0
        };
        // In parallel, in order (a 4000×3000 artwork of 37 meshes: 0.07 s serial).
        let tess = meshes
            .par_iter()
            .map(|m| Tessellation::new(m, opts.scale, cell, h))
            .collect();
        Ok(Self {
            tess,
            width: w,
            height: h,
            antialias: opts.antialias,
            #[cfg(test)]
            full_rows: false,
            #[cfg(test)]
            every_mesh: false,
        })
    }

    /// Rows a run given to [`Renderer::render_rows`] should start on a multiple of (any
    /// run renders correctly; aligned ones waste no work).
    pub const ROW_ALIGN: usize = BAND;

    /// The rows `y0..y1` clamped to the output, the first whole band holding them, and the
    /// rows `top..bottom` of the whole bands that cover them.
    fn bands(&self, y0: usize, y1: usize) -> (usize, usize, usize, usize, usize) {
        let y1 = y1.min(self.height);
        let y0 = y0.min(y1);
        let (b0, b1) = (y0 / BAND, y1.div_ceil(BAND));
        (y0, y1, b0, b0 * BAND, (b1 * BAND).min(self.height))
    }

    /// Rows `y0..y1` (clamped to the output) as straight-alpha RGBA floats, row-major.
    pub fn render_rows(&self, y0: usize, y1: usize) -> Vec<f32> {
        let (w, h) = (self.width, self.height);
        let (y0, y1, b0, top, bottom) = self.bands(y0, y1);
        let mut data = vec![0.0f32; w * (bottom - top) * 4];
        data.par_chunks_mut(w * 4 * BAND)
            .enumerate()
            .for_each(|(i, out)| {
                let b = b0 + i;
                let y0 = b * BAND;
                let rows = out.len() / (w * 4);
                let mut layer = Layer::new(w, h, y0, rows);
                let mut cov = self.antialias.then(|| Coverage::new(w, y0, rows));
                let mut cov_row = vec![0.0f32; w];
                // Where later meshes paint opaque, earlier ones are not evaluated (module
                // docs, step 6).
                let occluding = self.tess.iter().filter(|t| t.span(b, w).is_some()).count() > 1;
                #[cfg(test)]
                let occluding = occluding && !self.every_mesh;
                if occluding {
                    let mut inside = Coverage::new(w, y0, rows);
                    let mut top = vec![0u32; w * rows];
                    for (m, t) in self.tess.iter().enumerate().rev() {
                        let Some(span) = t.span(b, w).filter(|_| t.finite) else {
                            continue;
                        };
                        inside.clear(span.clone());
                        inside.add_polygon(&t.outline);
                        inside.mark_inside(span, &mut top, m as u32 + 1, &mut cov_row);
                    }
                    layer.occlude(&top);
                }
                for (m, t) in self.tess.iter().enumerate() {
                    // A mesh with no cell near the band paints nothing in it (its outline is
                    // made of cell edges, so its coverage is zero there too).
                    let Some(span) = t.span(b, w) else {
                        continue;
                    };
                    #[cfg(test)]
                    let span = if self.full_rows { 0..w } else { span };
                    layer.clear(span.clone());
                    t.rasterize(b, &mut layer, occluding.then_some(m as u32 + 1));
                    layer.resolve_colors(&t.color, span.clone());
                    match cov.as_mut() {
                        Some(cov) => {
                            cov.clear(span.clone());
                            cov.add_polygon(&t.outline);
                            layer.composite_over(out, Some((cov, &mut cov_row)), span);
                        }
                        None => layer.composite_over(out, None, span),
                    }
                }
            });
        if top == y0 && bottom == y1 {
            data
        } else {
            data[(y0 - top) * w * 4..(y1 - top) * w * 4].to_vec()
        }
    }
}

/// What the renderer shows at a pixel centre: the topmost mesh covering it (meshes paint in
/// order) and the point of that mesh its fold rule keeps there (module docs, step 3) — the
/// point whose colour the pixel takes, before anti-aliasing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seen {
    /// Index of the mesh in the list rendered.
    pub mesh: u32,
    /// Patch index in that mesh (`row · cols + col`).
    pub patch: u32,
    /// The patch parameters `(u, v)` of the point, in `[0, 1]` up to the renderer's
    /// overshoot along a curved border.
    pub u: f32,
    /// See [`Seen::u`].
    pub v: f32,
}

/// For each pixel centre of the output, row-major, what the renderer shows there
/// ([`Seen`]), `None` where no mesh covers the centre: the same coverage, paint order and
/// fold rule as [`render`], without colours or anti-aliasing (so an outline pixel whose
/// centre is outside shows `None`). For hit tests, and for fitting other representations
/// to what is visible. For outputs too large to hold (about 20 bytes a pixel),
/// [`Renderer::locate_rows`] gives any run of rows.
///
/// # Errors
/// As [`Renderer::new`].
pub fn locate(
    meshes: &[GradientMesh],
    opts: &RenderOptions,
) -> Result<Vec<Option<Seen>>, MeshError> {
    let renderer = Renderer::new(meshes, opts)?;
    Ok(renderer.locate_rows(0, opts.height))
}

impl Renderer {
    /// Rows `y0..y1` (clamped to the output) of [`locate`], row-major.
    pub fn locate_rows(&self, y0: usize, y1: usize) -> Vec<Option<Seen>> {
        let (w, h) = (self.width, self.height);
        let (y0, y1, b0, top, bottom) = self.bands(y0, y1);
        let mut seen = vec![None; w * (bottom - top)];
        seen.par_chunks_mut(w * BAND)
            .enumerate()
            .for_each(|(i, out)| {
                let b = b0 + i;
                let rows = out.len() / w;
                let mut layer = Layer::new(w, h, b * BAND, rows);
                for (m, t) in self.tess.iter().enumerate() {
                    let Some(span) = t.span(b, w) else {
                        continue;
                    };
                    layer.clear(span.clone());
                    t.rasterize(b, &mut layer, None);
                    layer.for_each_seen(span, |row, x, patch, u, v| {
                        out[row * w + x] = Some(Seen {
                            mesh: m as u32,
                            patch: patch as u32,
                            u: u as f32,
                            v: v as f32,
                        });
                    });
                }
            });
        if top == y0 && bottom == y1 {
            seen
        } else {
            seen[(y0 - top) * w..(y1 - top) * w].to_vec()
        }
    }
}

/// A mesh cut into cells, in pixel space.
struct Tessellation {
    /// First grid index of each patch column (len `cols + 1`), likewise rows.
    starts_u: Vec<usize>,
    starts_v: Vec<usize>,
    /// Grid vertices, `(NU + 1) × (NV + 1)`, row-major.
    verts: Vec<DVec2>,
    geometry: Vec<PowerPatch<DVec2>>,
    color: Vec<PowerPatch<DVec3>>,
    cols: usize,
    /// Cell ids (`J · NU + I`) whose bounding box meets each band.
    bands: Vec<Vec<u32>>,
    /// The smallest and largest `x` of those cells' vertices, per band.
    band_x: Vec<(f64, f64)>,
    /// The outer ring of the grid, clockwise in parameter order.
    outline: Vec<DVec2>,
    /// Whether every grid vertex is finite: only then do the cells cover the outline's
    /// inside (step 6).
    finite: bool,
}

impl Tessellation {
    fn new(mesh: &GradientMesh, scale: DVec2, cell: f64, height: usize) -> Self {
        let (cols, rows) = (mesh.cols(), mesh.rows());
        let mut geometry = Vec::with_capacity(cols * rows);
        let mut color = Vec::with_capacity(cols * rows);
        let mut len_u = vec![0.0f64; cols];
        let mut len_v = vec![0.0f64; rows];
        for r in 0..rows {
            for c in 0..cols {
                let mut g = mesh.patch_geometry(c, r);
                for k in &mut g.corners {
                    k.p *= scale;
                    k.du *= scale;
                    k.dv *= scale;
                    k.twist *= scale;
                }
                let b = g.to_bezier().points;
                for i in 0..4 {
                    let lu: f64 = (0..3).map(|k| (b[i][k + 1] - b[i][k]).length()).sum();
                    let lv: f64 = (0..3).map(|k| (b[k + 1][i] - b[k][i]).length()).sum();
                    len_u[c] = len_u[c].max(lu);
                    len_v[r] = len_v[r].max(lv);
                }
                geometry.push(g.to_power());
                color.push(mesh.patch_color(c, r).to_power());
            }
        }
        let steps = |len: &[f64]| -> Vec<usize> {
            let mut s = vec![0usize];
            for &l in len {
                let n = if l.is_finite() {
                    (l / cell).ceil().clamp(1.0, 1024.0) as usize
                } else {
                    1
                };
                s.push(s.last().unwrap() + n);
            }
            s
        };
        let starts_u = steps(&len_u);
        let starts_v = steps(&len_v);
        let (nu, nv) = (starts_u[cols], starts_v[rows]);
        let mut verts = Vec::with_capacity((nu + 1) * (nv + 1));
        for jj in 0..=nv {
            let (r, v) = line_param(&starts_v, jj);
            for ii in 0..=nu {
                let (c, u) = line_param(&starts_u, ii);
                verts.push(geometry[r * cols + c].eval(u, v));
            }
        }
        let nbands = height.div_ceil(BAND);
        let mut bands = vec![Vec::new(); nbands];
        let mut band_x = vec![(f64::INFINITY, f64::NEG_INFINITY); nbands];
        for jj in 0..nv {
            for ii in 0..nu {
                let k = jj * (nu + 1) + ii;
                let q = [verts[k], verts[k + 1], verts[k + nu + 1], verts[k + nu + 2]];
                let lo = q.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
                let hi = q.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
                if !(lo.is_finite() && hi.is_finite()) || hi < 0.0 || lo > height as f64 {
                    continue;
                }
                // A band's layer reaches MARGIN rows past the band (for the fringe fill).
                let reach = MARGIN as f64 + 0.5;
                let b0 = ((lo - reach).max(0.0) / BAND as f64) as usize;
                let b1 = (((hi + reach).max(0.0) / BAND as f64) as usize).min(nbands - 1);
                let left = q.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
                let right = q.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
                for (band, x) in bands[b0..=b1].iter_mut().zip(&mut band_x[b0..=b1]) {
                    band.push((jj * nu + ii) as u32);
                    *x = (x.0.min(left), x.1.max(right));
                }
            }
        }
        let at = |ii: usize, jj: usize| verts[jj * (nu + 1) + ii];
        let mut outline = Vec::with_capacity(2 * (nu + nv));
        outline.extend((0..nu).map(|ii| at(ii, 0)));
        outline.extend((0..nv).map(|jj| at(nu, jj)));
        outline.extend((1..=nu).rev().map(|ii| at(ii, nv)));
        outline.extend((1..=nv).rev().map(|jj| at(0, jj)));
        let finite = verts.iter().all(|v| v.is_finite());
        Self {
            finite,
            starts_u,
            starts_v,
            verts,
            geometry,
            color,
            cols,
            bands,
            band_x,
            outline,
        }
    }

    /// The pixel columns of an output `width` pixels wide where this mesh may paint in band
    /// `b`, or `None` if it has no cell near the band: its cells' extent there, widened by
    /// [`SPAN_MARGIN`]. The outline's edges in the band are edges of those cells, so the
    /// coverage is zero outside it, and the fringe fill reads within it.
    fn span(&self, b: usize, width: usize) -> Option<Range<usize>> {
        if self.bands[b].is_empty() {
            return None;
        }
        let (lo, hi) = self.band_x[b];
        // No finite `x` among the cells (a mesh of NaN coordinates) paints nothing.
        if lo > hi {
            return None;
        }
        let margin = SPAN_MARGIN as f64;
        let x0 = (lo.floor() - margin).clamp(0.0, width as f64) as usize;
        let x1 = (hi.ceil() + margin).clamp(0.0, width as f64) as usize;
        Some(x0..x1)
    }

    /// Covers the pixel centres of band `b` and records their fold keys; with `shown =
    /// Some(m + 1)`, only those mesh `m` may show ([`Layer::occlude`]).
    fn rasterize(&self, b: usize, layer: &mut Layer, shown: Option<u32>) {
        let nu = self.starts_u[self.cols];
        for &id in &self.bands[b] {
            let (ii, jj) = (id as usize % nu, id as usize / nu);
            let (c, uc) = locate_cell(&self.starts_u, ii);
            let (r, vc) = locate_cell(&self.starts_v, jj);
            let patch = r * self.cols + c;
            let k = jj * (nu + 1) + ii;
            let ids = [k, k + 1, k + nu + 1, k + nu + 2];
            let params = [
                DVec2::new(uc.0, vc.0),
                DVec2::new(uc.1, vc.0),
                DVec2::new(uc.0, vc.1),
                DVec2::new(uc.1, vc.1),
            ];
            let cell = Cell {
                patch,
                lo: DVec2::new(uc.0, vc.0),
                hi: DVec2::new(uc.1, vc.1),
            };
            for tri in [[0, 1, 3], [0, 3, 2]] {
                self.triangle(&cell, tri.map(|t| (ids[t], params[t])), layer, shown);
            }
        }
    }

    fn triangle(
        &self,
        cell: &Cell,
        tri: [(usize, DVec2); 3],
        layer: &mut Layer,
        shown: Option<u32>,
    ) {
        let p = tri.map(|(id, _)| self.verts[id]);
        let area = (p[1] - p[0]).perp_dot(p[2] - p[0]);
        if area == 0.0 || area.is_nan() {
            return;
        }
        // Orient so that the edge functions are positive inside.
        let tri = if area < 0.0 {
            [tri[0], tri[2], tri[1]]
        } else {
            tri
        };
        let p = tri.map(|(id, _)| self.verts[id]);
        let area = area.abs();
        let xmin = p.iter().map(|q| q.x).fold(f64::INFINITY, f64::min);
        let xmax = p.iter().map(|q| q.x).fold(f64::NEG_INFINITY, f64::max);
        let ymin = p.iter().map(|q| q.y).fold(f64::INFINITY, f64::min);
        let ymax = p.iter().map(|q| q.y).fold(f64::NEG_INFINITY, f64::max);
        let (w, y0, y1) = (layer.width, layer.ly0, layer.ly0 + layer.lrows);
        let px0 = ((xmin - 0.5).ceil().max(0.0)) as usize;
        let px1 = ((xmax - 0.5).floor().min(w as f64 - 1.0)) as i64;
        let py0 = ((ymin - 0.5).ceil().max(y0 as f64)) as usize;
        let py1 = ((ymax - 0.5).floor().min(y1 as f64 - 1.0)) as i64;
        if px1 < px0 as i64 || py1 < py0 as i64 {
            return;
        }
        let geom = &self.geometry[cell.patch];
        let slack = (cell.hi - cell.lo).max_element();
        for py in py0..=py1 as usize {
            let cy = py as f64 + 0.5;
            let Some((qx0, qx1)) = row_span(&p, cy, px0, px1 as usize) else {
                continue;
            };
            for px in qx0..=qx1 {
                let i = (py - y0) * w + px;
                if shown.is_some_and(|id| layer.hidden[i] > id) {
                    continue;
                }
                let centre = DVec2::new(px as f64 + 0.5, cy);
                let Some(w_) = edge_weights(tri.map(|t| t.0), &p, centre) else {
                    continue;
                };
                let guess = (tri[0].1 * w_[0] + tri[1].1 * w_[1] + tri[2].1 * w_[2]) / area;
                // Not clamped to the patch: where the flat cells of two patches meet, a
                // pixel just across the true (curved) border is evaluated on this patch's
                // smooth extension, which agrees with the neighbour to second order in the
                // tiny overshoot (the cells' chord error).
                let lo = (cell.lo - slack).max(DVec2::splat(-OVERSHOOT));
                let hi = (cell.hi + slack).min(DVec2::splat(1.0 + OVERSHOOT));
                let uv = newton(geom, centre, guess, lo, hi)
                    .unwrap_or_else(|| guess.clamp(DVec2::ZERO, DVec2::ONE));
                let key = pack_key(cell.patch, uv);
                if key >= layer.key[i] {
                    layer.key[i] = key;
                }
            }
        }
    }
}

/// The edge functions of the centre `c` for the triangle `p` (vertex ids `ids`,
/// counter-clockwise in pixel space), opposite each vertex, if `c` is inside: all positive,
/// or zero on an edge that the tie rule gives this side (one pointing down, or right).
#[inline]
fn edge_weights(ids: [usize; 3], p: &[DVec2; 3], c: DVec2) -> Option<[f64; 3]> {
    let mut w = [0.0; 3];
    for (e, (a, b)) in [(1, 2), (2, 0), (0, 1)].into_iter().enumerate() {
        let v = edge_function(ids[a], p[a], ids[b], p[b], c);
        let d = p[b] - p[a];
        if v < 0.0 || (v == 0.0 && !(d.y > 0.0 || (d.y == 0.0 && d.x > 0.0))) {
            return None;
        }
        w[e] = v;
    }
    Some(w)
}

/// The pixel columns `px0 ..= px1` of the row of centres at `y = cy` that may lie in the
/// triangle `p` (counter-clockwise in pixel space: its edge functions are positive inside),
/// or `None` if none can: each edge `a → b` bounds the row on one side at its crossing
/// `x* = a.x + (b.x − a.x)(cy − a.y)/(b.y − a.y)`. The span is widened by [`SPAN_SLACK`]
/// either side, far more than the rounding of `x*` or of the edge functions, so it only
/// skips centres the exact test (`Tessellation::triangle`) would refuse.
#[inline]
fn row_span(p: &[DVec2; 3], cy: f64, px0: usize, px1: usize) -> Option<(usize, usize)> {
    let (mut lo, mut hi) = (px0 as f64 + 0.5, px1 as f64 + 0.5);
    for (a, b) in [(p[1], p[2]), (p[2], p[0]), (p[0], p[1])] {
        let d = b - a;
        if d.y == 0.0 {
            // Parallel to the row: all of it on one side.
            if d.x * (cy - a.y) < -SPAN_SLACK {
                return None;
            }
            continue;
        }
        let x = a.x + d.x * (cy - a.y) / d.y;
        // `(b − a) × (c − a) = d.x·(cy − a.y) − d.y·(c.x − a.x)` grows with `c.x` when
        // `d.y < 0`.
        if d.y < 0.0 {
            lo = lo.max(x - SPAN_SLACK);
        } else {
            hi = hi.min(x + SPAN_SLACK);
        }
    }
    // `f64::max` and `min` pass over a NaN crossing: like the exact test, which takes a NaN
    // edge function, it bounds nothing.
    if lo > hi {
        return None;
    }
    let q0 = ((lo - 0.5).ceil().max(px0 as f64)) as usize;
    let q1 = ((hi - 0.5).floor().min(px1 as f64)) as usize;
    (q0 <= q1).then_some((q0, q1))
}

/// Pixels [`row_span`] widens a row's span by: coordinates up to 2¹⁷ px round to 2⁻³⁶ px,
/// so a crossing is far within it of where the edge function changes sign.
const SPAN_SLACK: f64 = 1e-3;

/// One tessellation cell: its patch and its parameter box.
struct Cell {
    patch: usize,
    lo: DVec2,
    hi: DVec2,
}

/// The edge function `(b − a) × (x − a)`, always computed from the endpoint with the
/// smaller id so that two triangles sharing an edge get exactly opposite values.
#[inline]
fn edge_function(ia: usize, a: DVec2, ib: usize, b: DVec2, x: DVec2) -> f64 {
    if ia < ib {
        (b - a).perp_dot(x - a)
    } else {
        -(a - b).perp_dot(x - b)
    }
}

/// Newton's method for `m(u, v) = target`, started at `guess`: `(u, v) ← (u, v) + J⁻¹(target −
/// m(u, v))` with `J = [∂m/∂u ∂m/∂v]`; `None` unless it converges inside the box `[lo, hi]`.
#[inline]
fn newton(
    g: &PowerPatch<DVec2>,
    target: DVec2,
    guess: DVec2,
    lo: DVec2,
    hi: DVec2,
) -> Option<DVec2> {
    let mut uv = guess;
    for _ in 0..4 {
        let (m, mu, mv) = g.eval_with_derivs(uv.x, uv.y);
        let r = target - m;
        let det = mu.perp_dot(mv);
        if det.is_nan() || det.abs() <= 1e-12 {
            return None;
        }
        let step = DVec2::new(r.perp_dot(mv), mu.perp_dot(r)) / det;
        uv += step;
        if !(uv.cmpge(lo).all() && uv.cmple(hi).all()) {
            return None;
        }
        // Newton converges quadratically: after a step of size s the error left is about
        // K·s², K ~ |m''|/|m'| = O(1..10) on a patch; s < 1e-4 leaves < 1e-7 in (u, v),
        // far below what changes an 8-bit colour (or a 16-bit one).
        if step.abs().max_element() < 1e-4 {
            return Some(uv);
        }
    }
    None
}

/// The patch containing grid line `k` and the local parameter there (the last line of a
/// patch belongs to that patch, at parameter 1).
fn line_param(starts: &[usize], k: usize) -> (usize, f64) {
    let n = starts.len() - 1;
    let p = match starts.binary_search(&k) {
        Ok(i) => i.min(n - 1),
        Err(i) => i - 1,
    };
    let (s, e) = (starts[p], starts[p + 1]);
    (
        p,
        if k == e {
            1.0
        } else {
            (k - s) as f64 / (e - s) as f64
        },
    )
}

/// The patch containing cell `k` and the cell's local parameter interval.
fn locate_cell(starts: &[usize], k: usize) -> (usize, (f64, f64)) {
    let p = match starts.binary_search(&k) {
        Ok(i) => i,
        Err(i) => i - 1,
    };
    let (s, e) = (starts[p], starts[p + 1]);
    let n = (e - s) as f64;
    let hi = if k + 1 == e {
        1.0
    } else {
        (k + 1 - s) as f64 / n
    };
    (p, ((k - s) as f64 / n, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mesh's work limited to its span in each band draws the same pixels as over whole
    /// rows: overlapping meshes, meshes past the left and right edges, a fold, a width
    /// that is no multiple of anything, with and without anti-aliasing.
    #[test]
    fn spans_draw_what_whole_rows_draw() {
        let mut meshes = vec![crate::samples::curved(5, 4, 120.0)];
        for (k, (scale, shift)) in [
            (0.3, (-20.0, 10.0)),
            (0.25, (150.0, 40.0)),
            (0.2, (60.0, 70.0)),
        ]
        .into_iter()
        .enumerate()
        {
            let mut m = crate::samples::curved(2 + k, 3, 120.0);
            m.map_geometry(DVec2::splat(scale), DVec2::new(shift.0, shift.1));
            meshes.push(m);
        }
        let mut fold = crate::samples::folded(60.0);
        fold.map_geometry(DVec2::ONE, DVec2::new(100.0, 5.0));
        meshes.push(fold);
        for antialias in [true, false] {
            let opts = RenderOptions {
                width: 173,
                height: 131,
                antialias,
                ..RenderOptions::default()
            };
            let spans = Renderer::new(&meshes, &opts).unwrap();
            let mut rows = Renderer::new(&meshes, &opts).unwrap();
            rows.full_rows = true;
            let (a, b) = (spans.render_rows(0, 131), rows.render_rows(0, 131));
            assert!(a.iter().any(|&x| x > 0.0));
            let same = a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same, "antialias {antialias}: the spans changed pixels");
        }
    }

    /// Occlusion (module docs, step 6) draws the same pixels as evaluating every mesh
    /// everywhere: many meshes over each other at random places and sizes, folded ones
    /// (which paint outside their outline and inside it twice), meshes meeting the image's
    /// edges, one with non-finite points, with and without anti-aliasing.
    #[test]
    fn occlusion_draws_what_every_mesh_draws() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut meshes = vec![crate::samples::curved(4, 3, 150.0)];
        for k in 0..40 {
            let mut m = match k % 5 {
                0 => crate::samples::folded(40.0),
                _ => crate::samples::curved(1 + k % 3, 1 + k % 4, 120.0),
            };
            let scale = 0.05 + 0.4 * next();
            m.map_geometry(
                DVec2::splat(scale),
                DVec2::new(200.0 * next() - 30.0, 150.0 * next() - 20.0),
            );
            meshes.push(m);
        }
        // A point inside: a hole in the cells within a finite outline.
        let mut broken = crate::samples::curved(4, 4, 90.0);
        broken.map_geometry(DVec2::ONE, DVec2::new(30.0, 20.0));
        broken.point_mut(2, 2).pos = DVec2::new(f64::NAN, 50.0);
        meshes.push(broken);
        let mut covering = 0;
        for antialias in [true, false] {
            let opts = RenderOptions {
                width: 181,
                height: 139,
                antialias,
                ..RenderOptions::default()
            };
            let occluded = Renderer::new(&meshes, &opts).unwrap();
            let mut all = Renderer::new(&meshes, &opts).unwrap();
            all.every_mesh = true;
            let (a, b) = (occluded.render_rows(0, 139), all.render_rows(0, 139));
            covering += a.chunks_exact(4).filter(|p| p[3] > 0.0).count();
            let differ = a
                .iter()
                .zip(&b)
                .filter(|(x, y)| x.to_bits() != y.to_bits())
                .count();
            assert_eq!(differ, 0, "antialias {antialias}: occlusion changed pixels");
        }
        assert!(covering > 181 * 139, "the meshes cover the image");
    }

    /// `row_span` keeps every centre the exact test takes, on random triangles of every
    /// shape and size (slivers, rows through vertices, edges parallel to the rows, far
    /// from the origin).
    #[test]
    fn row_spans_keep_every_centre_inside() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut inside, mut outside_span) = (0, 0);
        for case in 0..4000 {
            let (origin, size) = match case % 4 {
                0 => (DVec2::new(3.0, 3.0), 6.0),
                1 => (DVec2::new(40_000.5, 17.25), 30.0),
                2 => (DVec2::new(10.0, 10.0), 0.8),
                _ => (DVec2::new(5.0, 5.0), 12.0),
            };
            let mut p = [0; 3].map(|_| origin + DVec2::new(next(), next()) * size);
            if case % 7 == 0 {
                // Rows and columns through vertices and edges.
                p = p.map(|q| (q * 2.0).round() / 2.0);
            }
            if (p[1] - p[0]).perp_dot(p[2] - p[0]) < 0.0 {
                p.swap(1, 2);
            }
            let ids = [3 * case, 3 * case + 2, 3 * case + 1];
            let (x0, x1) = ((origin.x - 2.0) as usize, (origin.x + size + 2.0) as usize);
            for py in (origin.y - 2.0) as usize..(origin.y + size + 2.0) as usize {
                let cy = py as f64 + 0.5;
                let span = row_span(&p, cy, x0, x1);
                for px in x0..=x1 {
                    let c = DVec2::new(px as f64 + 0.5, cy);
                    if edge_weights(ids, &p, c).is_some() {
                        inside += 1;
                        assert!(
                            span.is_some_and(|(a, b)| (a..=b).contains(&px)),
                            "case {case}: ({px}, {py}) is inside {p:?} but not in {span:?}"
                        );
                    } else if span.is_none_or(|(a, b)| !(a..=b).contains(&px)) {
                        outside_span += 1;
                    }
                }
            }
        }
        // The spans do skip what is outside: most of the boxes' centres.
        assert!(
            inside > 10_000 && outside_span > inside,
            "{inside} {outside_span}"
        );
    }
}
