//! Where each mesh of an artwork shows, so that the bilinear-colour formats spend their
//! sub-patches only there (`docs/formats.md`, *Only what shows*).
//!
//! Meshes paint in order, so much of an artwork lies under later meshes: in a photo cut
//! into regions the background mesh shows only between the regions, and each region's rim
//! goes under its neighbours and the spots. A sub-patch split there buys nothing a renderer
//! draws. [`Visibility::of`] locates the artwork (`ogm_mesh::locate`: ogm's paint order and
//! fold rule) and keeps, per mesh, the canvas pixels where it is the one shown, grown by
//! [`MARGIN`] canvas units: renderers anti-alias the outlines of the meshes painted over it,
//! and those edge pixels blend in the colour beneath. A mesh is tested at canvas points,
//! not per patch, so both layers of a fold inside a mesh count as shown wherever the mesh
//! shows (the fold rule within a mesh is where renderers disagree most: it is not relied on).

use glam::DVec2;
use ogm_geom::FergusonPatch;
use ogm_mesh::{locate, Artwork, RenderOptions, Seen};

use crate::subdivide::control_extent;

/// How far (canvas units) around the pixels where a mesh shows its colour must stay
/// accurate: the anti-aliased edge of a mesh painted over it is about one device pixel
/// wide, two at half zoom.
pub const MARGIN: f64 = 2.0;

/// About how many pixels the artwork is located at: its canvas scaled to about this many,
/// at most [`MAX_SCALE`] pixels a canvas unit, so that small patches get pixels and large
/// canvases cost no more.
const LOCATED_PIXELS: f64 = 2.5e5;
/// See [`LOCATED_PIXELS`].
const MAX_SCALE: f64 = 4.0;

/// `art` located ([`ogm_mesh::locate`]) at about [`LOCATED_PIXELS`] pixels: the scale (pixels
/// a canvas unit), the render options used and what each pixel centre shows. `None` for an
/// empty canvas or one the renderer cannot take. Shared with the editable SVG's colours
/// (`svg_colors`), which fit each mesh to what shows of it.
pub(crate) fn located(art: &Artwork) -> Option<(f64, RenderOptions, Vec<Option<Seen>>)> {
    let (w, h) = (f64::from(art.width), f64::from(art.height));
    let s = (LOCATED_PIXELS / (w * h)).sqrt().min(MAX_SCALE);
    if !(s.is_finite() && s > 0.0) {
        return None;
    }
    let opts = RenderOptions::at_scale(art.width as usize, art.height as usize, s);
    let seen = locate(&art.meshes, &opts).ok()?;
    Some((s, opts, seen))
}

/// Where each mesh of an artwork shows ([`Visibility::of`]).
#[derive(Clone, Debug)]
pub struct Visibility {
    meshes: Vec<ShownMap>,
}

impl Visibility {
    /// Locates `art` and keeps, for each mesh, the pixels where it shows, grown by
    /// [`MARGIN`]. `None` if the artwork cannot be located (an empty canvas or one too
    /// large for the renderer); the writers then split everything as shown.
    pub fn of(art: &Artwork) -> Option<Self> {
        let (s, opts, seen) = located(art)?;
        let (pw, ph) = (opts.width, opts.height);
        // The mesh shown at each pixel, u32::MAX where none.
        let top: Vec<u32> = seen
            .iter()
            .map(|p| p.map_or(u32::MAX, |p| p.mesh))
            .collect();
        let r = (MARGIN * s).ceil() as usize;
        let mut boxes = vec![None::<(usize, usize, usize, usize)>; art.meshes.len()];
        for (i, &m) in top.iter().enumerate() {
            if let Some(b) = boxes.get_mut(m as usize) {
                let (x, y) = (i % pw, i / pw);
                *b = Some(b.map_or((x, y, x, y), |(x0, y0, x1, y1)| {
                    (x0.min(x), y0.min(y), x1.max(x), y1.max(y))
                }));
            }
        }
        let meshes = boxes
            .iter()
            .enumerate()
            .map(|(m, b)| match *b {
                None => ShownMap::nowhere(s),
                Some((x0, y0, x1, y1)) => {
                    // The window reaches `r` beyond the canvas too: a renderer that samples
                    // a pixel at its edge (MuPDF, at the top edge) reaches a little past the
                    // last pixel centre.
                    let (bw, bh) = (x1 - x0 + 2 * r + 1, y1 - y0 + 2 * r + 1);
                    let (x0, y0) = (x0 as isize - r as isize, y0 as isize - r as isize);
                    let mut on = vec![false; bw * bh];
                    for y in 0..bh {
                        for x in 0..bw {
                            let (cx, cy) = (x0 + x as isize, y0 + y as isize);
                            on[y * bw + x] = cx >= 0
                                && cy >= 0
                                && (cx as usize) < pw
                                && (cy as usize) < ph
                                && top[cy as usize * pw + cx as usize] == m as u32;
                        }
                    }
                    ShownMap {
                        scale: s,
                        x0,
                        y0,
                        width: bw,
                        height: bh,
                        on: dilate(&on, bw, bh, r),
                    }
                }
            })
            .collect();
        Some(Self { meshes })
    }

    /// Where mesh `k` shows; `None` if `k` is not a mesh of the artwork.
    pub fn mesh(&self, k: usize) -> Option<&ShownMap> {
        self.meshes.get(k)
    }
}

/// Where one mesh shows, grown by [`MARGIN`] ([`Visibility`]): pixels of the located
/// canvas within its window.
#[derive(Clone, Debug)]
pub struct ShownMap {
    scale: f64,
    x0: isize,
    y0: isize,
    width: usize,
    height: usize,
    on: Vec<bool>,
}

impl ShownMap {
    fn nowhere(scale: f64) -> Self {
        Self {
            scale,
            x0: 0,
            y0: 0,
            width: 0,
            height: 0,
            on: Vec::new(),
        }
    }

    /// Whether the mesh shows nowhere (every patch of it lies under later meshes or off
    /// the canvas).
    pub fn is_nowhere(&self) -> bool {
        // A window is made only around pixels where the mesh shows.
        self.on.is_empty()
    }

    /// Whether the mesh shows at (or within [`MARGIN`] of) canvas point `p`.
    pub fn shows(&self, p: DVec2) -> bool {
        let (x, y) = (
            p.x * self.scale - self.x0 as f64,
            p.y * self.scale - self.y0 as f64,
        );
        if !(x.is_finite() && y.is_finite()) || x < 0.0 || y < 0.0 {
            return false;
        }
        let (i, j) = (x as usize, y as usize);
        i < self.width && j < self.height && self.on[j * self.width + i]
    }
}

/// Where one patch shows ([`ShownMap`] sampled over the patch): a grid of `(u, v)` bins,
/// each about a canvas unit across (at most [`MAX_BINS`] a side), a bin on if the mesh shows
/// at its centre, then grown by one bin, so that a point of the patch counts as shown
/// when it lies within about a unit of a centre that shows.
#[derive(Clone, Debug)]
pub(crate) struct PatchShown {
    bu: usize,
    bv: usize,
    on: Vec<bool>,
}

/// Most bins a side of [`PatchShown`].
pub(crate) const MAX_BINS: usize = 64;

impl PatchShown {
    /// `geom` (a patch of the mesh `map` is of) sampled on bins of about a canvas unit.
    pub(crate) fn of(geom: &FergusonPatch<DVec2>, map: &ShownMap) -> Self {
        if map.is_nowhere() {
            return Self {
                bu: 1,
                bv: 1,
                on: vec![false],
            };
        }
        let (lu, lv) = control_extent(&geom.to_bezier().points);
        let bins = |l: f64| (l.ceil() as usize).clamp(1, MAX_BINS);
        let (bu, bv) = (bins(lu), bins(lv));
        let power = geom.to_power();
        let mut on = vec![false; bu * bv];
        for j in 0..bv {
            for i in 0..bu {
                let (u, v) = ((i as f64 + 0.5) / bu as f64, (j as f64 + 0.5) / bv as f64);
                on[j * bu + i] = map.shows(power.eval(u, v));
            }
        }
        Self {
            bu,
            bv,
            on: dilate(&on, bu, bv, 1),
        }
    }

    /// Whether no point of the patch shows.
    pub(crate) fn is_nowhere(&self) -> bool {
        !self.on.contains(&true)
    }

    /// Whether the point `(u, v)` of the patch shows.
    pub(crate) fn at(&self, u: f64, v: f64) -> bool {
        let bin = |t: f64, n: usize| ((t * n as f64).max(0.0) as usize).min(n - 1);
        self.on[bin(v, self.bv) * self.bu + bin(u, self.bu)]
    }
}

/// `on` (`w × h`, row-major) grown by `r` pixels in the Chebyshev metric (a square of side
/// `2r + 1`), separably: rows, then columns.
fn dilate(on: &[bool], w: usize, h: usize, r: usize) -> Vec<bool> {
    let grow = |get: &dyn Fn(usize) -> bool, n: usize| -> Vec<bool> {
        // Distance to the last set element on the left, then the right.
        let mut out = vec![false; n];
        let mut last: Option<usize> = None;
        for (i, o) in out.iter_mut().enumerate() {
            if get(i) {
                last = Some(i);
            }
            *o = last.is_some_and(|l| i - l <= r);
        }
        last = None;
        for i in (0..n).rev() {
            if get(i) {
                last = Some(i);
            }
            out[i] |= last.is_some_and(|l| l - i <= r);
        }
        out
    };
    let mut rows = vec![false; w * h];
    for y in 0..h {
        let line = grow(&|x| on[y * w + x], w);
        rows[y * w..(y + 1) * w].copy_from_slice(&line);
    }
    let mut out = vec![false; w * h];
    for x in 0..w {
        let col = grow(&|y| rows[y * w + x], h);
        for (y, &c) in col.iter().enumerate() {
            out[y * w + x] = c;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use ogm_geom::CoonsPatch;
    use ogm_mesh::GradientMesh;

    /// A 2×2 mesh over the square `[x0, x0 + side]²`.
    fn square(x0: f64, side: f64) -> GradientMesh {
        let rect = CoonsPatch::rect(x0, x0, x0 + side, x0 + side);
        GradientMesh::even(&rect, 2, 2, |_| DVec3::splat(0.5)).expect("a grid")
    }

    #[test]
    fn a_mesh_under_a_later_one_shows_only_around_it() {
        // A 64-unit background under a 32-unit square at (16, 16).
        let art = Artwork {
            width: 64,
            height: 64,
            meshes: vec![square(0.0, 64.0), square(16.0, 32.0)],
        };
        let vis = Visibility::of(&art).expect("located");
        let (bg, top) = (vis.mesh(0).unwrap(), vis.mesh(1).unwrap());
        assert!(bg.shows(DVec2::new(4.0, 4.0)));
        assert!(!bg.shows(DVec2::new(32.0, 32.0)), "under the later mesh");
        // Within the margin of the later mesh's edge, the colour beneath still counts.
        assert!(bg.shows(DVec2::new(17.0, 32.0)));
        assert!(!bg.shows(DVec2::new(16.0 + MARGIN + 1.0, 32.0)));
        assert!(top.shows(DVec2::new(32.0, 32.0)));
        assert!(
            top.shows(DVec2::new(15.0, 32.0)),
            "its own anti-aliased edge"
        );
        assert!(!top.shows(DVec2::new(4.0, 4.0)));
        assert!(vis.mesh(2).is_none());
    }

    #[test]
    fn a_mesh_wholly_covered_shows_nowhere() {
        let art = Artwork {
            width: 64,
            height: 64,
            meshes: vec![square(16.0, 32.0), square(0.0, 64.0)],
        };
        let vis = Visibility::of(&art).expect("located");
        assert!(vis.mesh(0).unwrap().is_nowhere());
        assert!(!vis.mesh(1).unwrap().is_nowhere());
    }

    #[test]
    fn dilation_is_a_square() {
        let (w, h) = (7, 5);
        let mut on = vec![false; w * h];
        on[2 * w + 3] = true;
        let out = dilate(&on, w, h, 1);
        for y in 0..h {
            for x in 0..w {
                let want = x.abs_diff(3) <= 1 && y.abs_diff(2) <= 1;
                assert_eq!(out[y * w + x], want, "({x}, {y})");
            }
        }
    }
}
