//! Splitting Ferguson patches into Bézier sub-patches whose bilinear colour stays within a
//! tolerance of the exact bicubic Hermite colour (what PDF, EPS and SVG mesh formats need).
//!
//! Every mesh format that real renderers read (PDF shading types 6/7, PostScript `shfill`,
//! SVG 2 `<meshgradient>`) interpolates colour **bilinearly** in the patch parameters
//! `(u, v)`, while ogm's colour is the bicubic Hermite patch of paper Eq. 3. Geometry
//! converts exactly ([`FergusonPatch::to_bezier`]); colour does not. So each patch is cut
//! into `k_u × k_v` sub-patches over `[i/k_u, (i+1)/k_u] × [j/k_v, (j+1)/k_v]`
//! ([`FergusonPatch::subpatch`], exact), each carrying the exact colours at its four
//! corners. With `f` the exact colour and `b` the bilinear interpolation of the clamped
//! corner colours over one sub-patch, the error of a split is
//!
//! ```text
//! e(k_u, k_v) = max over sub-patches, samples (s, t), channels  | clamp(f(u, v)) − b(s, t) |
//! ```
//!
//! measured on an `n × n` grid of samples per sub-patch (edges included; `n` =
//! [`SplitOptions::samples`]); clamping to `[0, 1]` is what every renderer applies to
//! colour components. `k` is chosen per patch as the smallest value in
//! `1..=`[`SplitOptions::max_split`] with `e(k, k) ≤ tolerance`. Bilinear interpolation of a
//! smooth `f` has error `O(h²)` (`|f − b| ≤ h²/8 · max|f''|` on an interval of length `h`), so
//! the needed `k` grows like the square root of the colour curvature over the tolerance.
//!
//! The error above is measured in the patch's parameters, where a fitted mesh's folds and
//! thin patches (the paper's sharp edges) hide large colour changes in a few pixels. There a
//! split buys nothing a renderer can show: a sub-patch narrower than a pixel is one or two
//! samples in any rasteriser. So each side is split at most `⌈L / min_size⌉` times, `L` the
//! length of the patch's Bézier control polygon along that side (the longest of its four
//! rows, or columns; an upper bound of the side's arc length), [`SplitOptions::min_size`].

use glam::{DVec2, DVec3};
use ogm_geom::{BezierPatch, FergusonPatch};
use ogm_mesh::{Artwork, GradientMesh};

/// How finely to split patches for a bilinear-colour format.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplitOptions {
    /// Largest accepted colour error, per channel, components in `[0, 1]` (default
    /// [`SplitOptions::DEFAULT_TOLERANCE_LEVELS`] / 255).
    pub tolerance: f64,
    /// Largest split per patch side (default 32); a patch that needs more is split this
    /// much and its error is reported as it is.
    pub max_split: usize,
    /// Samples per sub-patch side used to measure the error (default 5, edges included).
    pub samples: usize,
    /// Smallest sub-patch extent worth splitting down to, in canvas units (pixels); 0 splits
    /// by colour alone (module docs; default [`SplitOptions::DEFAULT_MIN_SIZE`]).
    pub min_size: f64,
}

impl SplitOptions {
    /// The default [`SplitOptions::min_size`]: 4 px (measured in `docs/formats.md`, *Size
    /// against error*).
    pub const DEFAULT_MIN_SIZE: f64 = 4.0;
    /// The default [`SplitOptions::tolerance`], in 8-bit levels (measured in
    /// `docs/formats.md`, *Size against error*).
    pub const DEFAULT_TOLERANCE_LEVELS: f64 = 2.0;
}

impl Default for SplitOptions {
    fn default() -> Self {
        Self {
            tolerance: Self::DEFAULT_TOLERANCE_LEVELS / 255.0,
            max_split: 32,
            samples: 5,
            min_size: Self::DEFAULT_MIN_SIZE,
        }
    }
}

/// One bilinear-colour tensor-product patch as mesh formats store it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshPatch {
    /// Bézier control points, `points[row][col]`: row along `v` (downwards), column along
    /// `u`; `points[0][0]` is the `(u, v) = (0, 0)` corner.
    pub points: [[DVec2; 4]; 4],
    /// Corner colours `colors[row][col]` (`[[(0,0), (1,0)], [(0,1), (1,1)]]`), clamped to
    /// `[0, 1]`.
    pub colors: [[DVec3; 2]; 2],
}

impl MeshPatch {
    /// The bilinear colour at `(u, v)`.
    pub fn color_at(&self, u: f64, v: f64) -> DVec3 {
        let c = &self.colors;
        (c[0][0] * (1.0 - u) + c[0][1] * u) * (1.0 - v) + (c[1][0] * (1.0 - u) + c[1][1] * u) * v
    }

    /// The point at `(u, v)`.
    pub fn point_at(&self, u: f64, v: f64) -> DVec2 {
        BezierPatch {
            points: self.points,
        }
        .eval(u, v)
    }
}

/// A mesh cut into a regular grid of [`MeshPatch`]es (row-major, `cols × rows`), as one SVG
/// mesh gradient needs; neighbours share edges exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct PatchGrid {
    /// Sub-patches along `u`.
    pub cols: usize,
    /// Sub-patches along `v`.
    pub rows: usize,
    /// The sub-patches, row-major.
    pub patches: Vec<MeshPatch>,
}

/// What a split achieved.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SplitReport {
    /// Mesh patches in.
    pub patches: usize,
    /// Sub-patches out.
    pub subpatches: usize,
    /// Largest split along one side of one patch.
    pub max_k: usize,
    /// Largest measured colour error over all sub-patches (components in `[0, 1]`).
    pub max_error: f64,
    /// Patches whose error is still above the tolerance (at [`SplitOptions::max_split`] or at
    /// the [`SplitOptions::min_size`] limit).
    pub over_tolerance: usize,
    /// Of those, the patches stopped by [`SplitOptions::min_size`] (sub-patches already
    /// about `min_size` px across), not by `max_split`.
    pub size_limited: usize,
}

impl SplitReport {
    /// Adds `other`'s counts and takes the larger maxima.
    pub(crate) fn merge(&mut self, other: &SplitReport) {
        self.patches += other.patches;
        self.subpatches += other.subpatches;
        self.max_k = self.max_k.max(other.max_k);
        self.max_error = self.max_error.max(other.max_error);
        self.over_tolerance += other.over_tolerance;
        self.size_limited += other.size_limited;
    }
}

fn clamp01(c: DVec3) -> DVec3 {
    c.clamp(DVec3::ZERO, DVec3::ONE)
}

/// The sub-patch of `(geom, color)` over `[u0, u1] × [v0, v1]` as a [`MeshPatch`].
fn sub(
    geom: &FergusonPatch<DVec2>,
    color: &FergusonPatch<DVec3>,
    (u0, u1): (f64, f64),
    (v0, v1): (f64, f64),
) -> MeshPatch {
    let points = geom.subpatch(u0, u1, v0, v1).to_bezier().points;
    let c = |u: f64, v: f64| clamp01(color.eval(u, v));
    MeshPatch {
        points,
        colors: [[c(u0, v0), c(u1, v0)], [c(u0, v1), c(u1, v1)]],
    }
}

/// The largest colour error (module docs) of splitting `color` into `ku × kv` sub-patches.
pub fn split_error(color: &FergusonPatch<DVec3>, ku: usize, kv: usize, samples: usize) -> f64 {
    let power = color.to_power();
    let n = samples.max(2);
    let (nu, nv) = (ku * (n - 1), kv * (n - 1));
    // Exact (clamped) colours on the union of all sub-patch sample grids.
    let exact: Vec<DVec3> = (0..=nv)
        .flat_map(|j| (0..=nu).map(move |i| (i, j)))
        .map(|(i, j)| clamp01(power.eval(i as f64 / nu as f64, j as f64 / nv as f64)))
        .collect();
    let at = |i: usize, j: usize| exact[j * (nu + 1) + i];
    let mut worst = 0.0f64;
    for b in 0..kv {
        for a in 0..ku {
            let (i0, j0) = (a * (n - 1), b * (n - 1));
            let (i1, j1) = (i0 + n - 1, j0 + n - 1);
            let (c00, c10, c01, c11) = (at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1));
            for t in 0..n {
                for s in 0..n {
                    let (x, y) = (s as f64 / (n - 1) as f64, t as f64 / (n - 1) as f64);
                    let bl =
                        (c00 * (1.0 - x) + c10 * x) * (1.0 - y) + (c01 * (1.0 - x) + c11 * x) * y;
                    worst = worst.max((at(i0 + s, j0 + t) - bl).abs().max_element());
                }
            }
        }
    }
    worst
}

/// The smallest `k ≤ max_split` with `split_error(color, k, k) ≤ tolerance`, and its error
/// (at `max_split` when none is small enough).
pub fn choose_split(color: &FergusonPatch<DVec3>, opts: &SplitOptions) -> (usize, f64) {
    let kmax = opts.max_split.max(1);
    let (k, _, err) = choose_split_limited(color, opts, (kmax, kmax));
    (k, err)
}

/// Lengths of a Bézier patch's control polygon along `u` (the longest of its 4 rows) and
/// along `v` (the longest of its 4 columns): `L_u = max_r Σ_c |p[r][c+1] − p[r][c]|`.
pub fn control_extent(points: &[[DVec2; 4]; 4]) -> (f64, f64) {
    let mut lu = 0.0f64;
    let mut lv = 0.0f64;
    for a in 0..4 {
        let (mut su, mut sv) = (0.0, 0.0);
        for b in 0..3 {
            su += (points[a][b + 1] - points[a][b]).length();
            sv += (points[b + 1][a] - points[b][a]).length();
        }
        lu = lu.max(su);
        lv = lv.max(sv);
    }
    (lu, lv)
}

/// The largest useful split `(k_u, k_v)` of a patch: `⌈L / min_size⌉` per side (module docs),
/// within `1..=max_split`.
pub fn split_limits(geom: &FergusonPatch<DVec2>, opts: &SplitOptions) -> (usize, usize) {
    let kmax = opts.max_split.max(1);
    if opts.min_size.is_nan() || opts.min_size <= 0.0 {
        return (kmax, kmax);
    }
    let (lu, lv) = control_extent(&geom.to_bezier().points);
    let lim = |l: f64| ((l / opts.min_size).ceil() as usize).clamp(1, kmax);
    (lim(lu), lim(lv))
}

/// The smallest `k` with `split_error(color, min(k, lim_u), min(k, lim_v)) ≤ tolerance`
/// (or the limits themselves when none is small enough): `(k_u, k_v, error)`.
fn choose_split_limited(
    color: &FergusonPatch<DVec3>,
    opts: &SplitOptions,
    (lim_u, lim_v): (usize, usize),
) -> (usize, usize, f64) {
    let mut err = 0.0;
    let top = lim_u.max(lim_v).max(1);
    for k in 1..=top {
        let (ku, kv) = (k.min(lim_u).max(1), k.min(lim_v).max(1));
        err = split_error(color, ku, kv, opts.samples);
        if err <= opts.tolerance {
            return (ku, kv, err);
        }
    }
    (lim_u.max(1), lim_v.max(1), err)
}

/// Splits patch `(c, r)` of `mesh` into its own `k_u × k_v` sub-patches (chosen per patch:
/// [`choose_split`] within [`split_limits`]), as a grid in paint order (row-major, so a fold
/// inside the patch keeps PDF's "larger v wins" between sub-rows).
pub fn split_patch(
    mesh: &GradientMesh,
    c: usize,
    r: usize,
    opts: &SplitOptions,
) -> (PatchGrid, SplitReport) {
    let geom = mesh.patch_geometry(c, r);
    let color = mesh.patch_color(c, r);
    let lim = split_limits(&geom, opts);
    let (ku, kv, err) = choose_split_limited(&color, opts, lim);
    let kmax = opts.max_split.max(1);
    let over = err > opts.tolerance;
    let (fu, fv) = (ku as f64, kv as f64);
    let mut patches = Vec::with_capacity(ku * kv);
    for j in 0..kv {
        for i in 0..ku {
            let us = (i as f64 / fu, (i + 1) as f64 / fu);
            let vs = (j as f64 / fv, (j + 1) as f64 / fv);
            patches.push(sub(&geom, &color, us, vs));
        }
    }
    let rep = SplitReport {
        patches: 1,
        subpatches: ku * kv,
        max_k: ku.max(kv),
        max_error: err,
        over_tolerance: usize::from(over),
        size_limited: usize::from(over && (lim.0 < kmax || lim.1 < kmax)),
    };
    (
        PatchGrid {
            cols: ku,
            rows: kv,
            patches,
        },
        rep,
    )
}

/// Splits every patch of `mesh` by [`split_patch`], in paint order: patches row-major, and
/// within a patch its sub-patches row-major.
pub fn split_patches(mesh: &GradientMesh, opts: &SplitOptions) -> (Vec<MeshPatch>, SplitReport) {
    let mut out = Vec::new();
    let mut rep = SplitReport::default();
    for r in 0..mesh.rows() {
        for c in 0..mesh.cols() {
            let (grid, one) = split_patch(mesh, c, r, opts);
            out.extend(grid.patches);
            rep.merge(&one);
        }
    }
    (out, rep)
}

/// Splits `mesh` into one regular grid: column `c` of the mesh is cut `k_u[c]` times and row
/// `r` `k_v[r]` times, where `k_u[c]` (`k_v[r]`) is the largest per-patch `k` in that column
/// (row), then raised further where the measured `e(k_u, k_v)` is still above the tolerance.
/// Every sub-patch edge is shared whole by its neighbour (no T-junctions), as one SVG mesh
/// gradient requires.
pub fn split_grid(mesh: &GradientMesh, opts: &SplitOptions) -> (PatchGrid, SplitReport) {
    let (cols, rows) = (mesh.cols(), mesh.rows());
    let kmax = opts.max_split.max(1);
    let colors: Vec<FergusonPatch<DVec3>> = (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (c, r)))
        .map(|(c, r)| mesh.patch_color(c, r))
        .collect();
    let mut ku = vec![1usize; cols];
    let mut kv = vec![1usize; rows];
    for r in 0..rows {
        for c in 0..cols {
            let (k, _) = choose_split(&colors[r * cols + c], opts);
            ku[c] = ku[c].max(k);
            kv[r] = kv[r].max(k);
        }
    }
    // A patch whose column and row splits differ can in principle still miss: raise both.
    let mut errors = vec![0.0f64; cols * rows];
    loop {
        let mut raised = false;
        for r in 0..rows {
            for c in 0..cols {
                let e = split_error(&colors[r * cols + c], ku[c], kv[r], opts.samples);
                errors[r * cols + c] = e;
                if e > opts.tolerance && (ku[c] < kmax || kv[r] < kmax) {
                    ku[c] = (ku[c] + 1).min(kmax);
                    kv[r] = (kv[r] + 1).min(kmax);
                    raised = true;
                }
            }
        }
        if !raised {
            break;
        }
    }
    let (gc, gr): (usize, usize) = (ku.iter().sum(), kv.iter().sum());
    let mut patches = Vec::with_capacity(gc * gr);
    for r in 0..rows {
        for j in 0..kv[r] {
            for c in 0..cols {
                let geom = mesh.patch_geometry(c, r);
                let color = &colors[r * cols + c];
                let (fu, fv) = (ku[c] as f64, kv[r] as f64);
                for i in 0..ku[c] {
                    let us = (i as f64 / fu, (i + 1) as f64 / fu);
                    let vs = (j as f64 / fv, (j + 1) as f64 / fv);
                    patches.push(sub(&geom, color, us, vs));
                }
            }
        }
    }
    let rep = SplitReport {
        patches: cols * rows,
        subpatches: gc * gr,
        max_k: ku.iter().chain(kv.iter()).copied().max().unwrap_or(1),
        max_error: errors.iter().copied().fold(0.0, f64::max),
        over_tolerance: errors.iter().filter(|&&e| e > opts.tolerance).count(),
        size_limited: 0,
    };
    (
        PatchGrid {
            cols: gc,
            rows: gr,
            patches,
        },
        rep,
    )
}

/// [`split_patches`] over every mesh of an artwork, in paint order.
pub fn split_artwork(art: &Artwork, opts: &SplitOptions) -> (Vec<MeshPatch>, SplitReport) {
    let mut all = Vec::new();
    let mut rep = SplitReport::default();
    for m in &art.meshes {
        let (p, r) = split_patches(m, opts);
        all.extend(p);
        rep.merge(&r);
    }
    (all, rep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ogm_mesh::samples;

    #[test]
    fn bilinear_colour_needs_no_split() {
        // Colour derivatives equal to the edge differences and a constant twist make the
        // Hermite colour exactly bilinear: k = 1, error ~ 0.
        let mut m = samples::curved(1, 1, 64.0);
        let cs = [
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(0.9, 0.2, 0.1),
            DVec3::new(0.2, 0.8, 0.4),
            DVec3::new(0.5, 0.5, 0.9),
        ];
        let twist = cs[3] - cs[2] - cs[1] + cs[0];
        for (k, (i, j)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
            let q = m.point_mut(i, j);
            q.color = cs[k];
            q.c_u = if i == 0 {
                cs[k + 1] - cs[k]
            } else {
                cs[k] - cs[k - 1]
            };
            q.c_v = if j == 0 {
                cs[k + 2] - cs[k]
            } else {
                cs[k] - cs[k - 2]
            };
            q.c_uv = twist;
            (q.alpha_u, q.alpha_v) = (1.0, 1.0);
        }
        let (k, err) = choose_split(&m.patch_color(0, 0), &SplitOptions::default());
        assert_eq!(k, 1);
        assert!(err < 1e-12, "{err}");
    }

    #[test]
    fn error_is_met_and_the_split_is_minimal() {
        let m = samples::curved(2, 2, 256.0);
        let opts = SplitOptions::default();
        for r in 0..2 {
            for c in 0..2 {
                let col = m.patch_color(c, r);
                let (k, err) = choose_split(&col, &opts);
                assert!(err <= opts.tolerance);
                assert!(k > 1, "rainbow patches are not bilinear");
                assert!(split_error(&col, k - 1, k - 1, opts.samples) > opts.tolerance);
                // A denser independent check of the chosen split.
                assert!(split_error(&col, k, k, 17) <= 1.5 * opts.tolerance);
            }
        }
    }

    #[test]
    fn subpatches_reproduce_geometry_and_corner_colours() {
        let m = samples::uneven(100.0);
        let (patches, rep) = split_patches(&m, &SplitOptions::default());
        assert_eq!(rep.patches, m.patch_count());
        assert_eq!(patches.len(), rep.subpatches);
        // The first patch's first sub-patch starts at the mesh corner with its colour.
        let p0 = &patches[0];
        assert!((p0.points[0][0] - m.point(0, 0).pos).length() < 1e-12);
        assert!((p0.colors[0][0] - clamp01(m.point(0, 0).color)).length() < 1e-12);
        let (grid, grep) = split_grid(&m, &SplitOptions::default());
        assert_eq!(grid.patches.len(), grid.cols * grid.rows);
        assert!(grep.max_error <= SplitOptions::default().tolerance);
        // Neighbours share their edges exactly (bottom row of one = top row of the next).
        for r in 1..grid.rows {
            for c in 0..grid.cols {
                let up = &grid.patches[(r - 1) * grid.cols + c];
                let dn = &grid.patches[r * grid.cols + c];
                for i in 0..4 {
                    assert!((up.points[3][i] - dn.points[0][i]).length() < 1e-9);
                }
                assert!((up.colors[1][0] - dn.colors[0][0]).length() < 1e-12);
            }
        }
        // Sub-patch points and colours lie on the exact patch at the mapped parameters.
        let (k, _) = choose_split(&m.patch_color(0, 0), &SplitOptions::default());
        let kf = k as f64;
        let g = m.patch_geometry(0, 0);
        let col = m.patch_color(0, 0);
        assert!((p0.point_at(0.3, 0.7) - g.eval(0.3 / kf, 0.7 / kf)).length() < 1e-9);
        let last = &patches[k * k - 1];
        assert!((last.points[3][3] - g.eval(1.0, 1.0)).length() < 1e-9);
        assert!((last.colors[1][1] - clamp01(col.eval(1.0, 1.0))).length() < 1e-12);
    }
}
