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
//!
//! # Least-squares colours
//!
//! Exact corner colours make the bilinear interpolant agree with `f` at the corners only,
//! and err by up to `h²/8 · max|f''|` in between, always on the same side where `f` is
//! convex. [`split_patch`] (PDF, EPS, exact SVG) instead takes, for a `k_u × k_v` split, the
//! node colours `x_ij` (nodes `(i/k_u, j/k_v)`) of the continuous piecewise-bilinear
//! function `b = Σ x_ij φ_i(u) ψ_j(v)` (`φ_i`, `ψ_j` the hat functions of the nodes) that
//! minimise `∫∫ |clamp(f) − b|² du dv` over the patch, in three steps so that what
//! neighbouring patches share stays shared:
//!
//! 1. the four patch corners keep their exact colours (the mesh's own points);
//! 2. the nodes inside each patch side minimise `∫ |f − b|²` along that side (1-D, the
//!    corners fixed), which depends on the side's colour curve alone, so the patch across
//!    it gets the same colours where it has the same split;
//! 3. the interior nodes minimise the 2-D integral with the side nodes fixed.
//!
//! With uniform nodes the normal equations separate: `M_u X M_v = B − (boundary terms)`,
//! `M` the hat functions' mass matrix (tridiagonal: `2h/3` on the diagonal, `h/6` beside it,
//! `h = 1/k`) and `B_ij = ∫∫ clamp(f) φ_i ψ_j` (3-point Gauss–Legendre per cell and axis);
//! so `X = M_u⁻¹ R M_v⁻¹` by tridiagonal solves (Thomas algorithm), `O(k_u k_v)`. The
//! result is clamped to `[0, 1]` (renderers clamp colour components). The split error is
//! then measured with these colours, and a patch keeps the exact corner colours of a split
//! when they happen to meet a smaller error ([`SplitOptions::least_squares`] off: always).
//!
//! # Only what shows
//!
//! In an artwork of several meshes much of each lies under later ones (a photo cut into
//! regions: the background between the regions only, each region's rim under its
//! neighbours and the spots). With [`SplitOptions::only_what_shows`] the writers locate the
//! artwork once ([`Visibility`]: per mesh, the canvas pixels where it is the one shown,
//! grown by [`crate::VISIBILITY_MARGIN`] for the anti-aliased edges of the meshes over it)
//! and the error `e(k_u, k_v)` above counts only the samples whose canvas point shows
//! ([`split_patch_where`]); a patch that shows nowhere is one sub-patch with its exact
//! corner colours. Every sub-patch is still written: left out, the pixels that MuPDF's
//! rasteriser leaves unpainted at the seams of the mesh on top (151 of the bundled photo's
//! 240 000) showed the page through instead of the mesh beneath (`docs/formats.md`).

use glam::{DVec2, DVec3};
use ogm_geom::{BezierPatch, FergusonPatch};
use ogm_mesh::{Artwork, GradientMesh};

use crate::paint_order::{any_overlap, patch_order};
use crate::shading::BLOCK_SPAN;
use crate::visibility::{PatchShown, ShownMap, Visibility};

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
    /// Sub-patch corner colours by least squares (module docs, *Least-squares colours*)
    /// instead of the exact colours at the corners (default true).
    pub least_squares: bool,
    /// Measure the colour error only where the artwork shows each mesh (module docs, *Only
    /// what shows*; [`Visibility`]): parts under later meshes or off the canvas are not
    /// split for colour (default true).
    pub only_what_shows: bool,
}

impl SplitOptions {
    /// The default [`SplitOptions::min_size`]: 6 px (measured in `docs/formats.md`, *Size
    /// against error*).
    pub const DEFAULT_MIN_SIZE: f64 = 6.0;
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
            least_squares: true,
            only_what_shows: true,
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

    /// The sub-patch as a 1 × 1 gradient mesh that draws exactly what a renderer of the file
    /// draws: its Bézier geometry as Ferguson data, its bilinear colour as Hermite data
    /// (the edge differences as derivatives, `c₁₁ − c₁₀ − c₀₁ + c₀₀` as the twist, which a
    /// bicubic Hermite patch, paper Eq. 3, reproduces exactly). For rendering a file's own sub-patches
    /// with ogm's renderer (`examples/renderer_diff.rs`, the paint order's tests).
    pub fn to_mesh(&self) -> GradientMesh {
        let g = FergusonPatch::from_bezier(&BezierPatch {
            points: self.points,
        });
        let c = self.colors;
        let du = [c[0][1] - c[0][0], c[1][1] - c[1][0]];
        let dv = [c[1][0] - c[0][0], c[1][1] - c[0][1]];
        let twist = c[1][1] - c[1][0] - c[0][1] + c[0][0];
        let points = (0..4)
            .map(|k| {
                let (a, b) = (k % 2, k / 2);
                let gc = g.corners[k];
                ogm_mesh::ControlPoint {
                    pos: gc.p,
                    m_u: gc.du,
                    m_v: gc.dv,
                    alpha_u: 1.0,
                    alpha_v: 1.0,
                    color: c[b][a],
                    c_u: du[b],
                    c_v: dv[a],
                    m_uv: gc.twist,
                    c_uv: twist,
                }
            })
            .collect();
        GradientMesh::try_new(1, 1, points).expect("4 points make a 1 x 1 mesh")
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

/// The sub-patch of `geom` over `[u0, u1] × [v0, v1]` as a [`MeshPatch`] with corner
/// colours `colors` (`[[(u0, v0), (u1, v0)], [(u0, v1), (u1, v1)]]`).
fn sub(
    geom: &FergusonPatch<DVec2>,
    (u0, u1): (f64, f64),
    (v0, v1): (f64, f64),
    colors: [[DVec3; 2]; 2],
) -> MeshPatch {
    let points = geom.subpatch(u0, u1, v0, v1).to_bezier().points;
    MeshPatch { points, colors }
}

/// The sub-patch of `(geom, color)` over `[u0, u1] × [v0, v1]` with the exact (clamped)
/// colours at its corners.
fn sub_exact(
    geom: &FergusonPatch<DVec2>,
    color: &FergusonPatch<DVec3>,
    us: (f64, f64),
    vs: (f64, f64),
) -> MeshPatch {
    let c = |u: f64, v: f64| clamp01(color.eval(u, v));
    sub(
        geom,
        us,
        vs,
        [
            [c(us.0, vs.0), c(us.1, vs.0)],
            [c(us.0, vs.1), c(us.1, vs.1)],
        ],
    )
}

/// The exact (clamped) colours at the nodes `(i/ku, j/kv)` of a `ku × kv` split, row-major
/// (`j·(ku+1) + i`).
fn exact_nodes(color: &FergusonPatch<DVec3>, ku: usize, kv: usize) -> Vec<DVec3> {
    let power = color.to_power();
    (0..=kv)
        .flat_map(|j| (0..=ku).map(move |i| (i, j)))
        .map(|(i, j)| clamp01(power.eval(i as f64 / ku as f64, j as f64 / kv as f64)))
        .collect()
}

/// 3-point Gauss–Legendre rule on `[0, 1]`: `(abscissa, weight)`, exact for quintics.
const GAUSS3: [(f64, f64); 3] = [
    (0.112_701_665_379_258_3, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];

/// Solves `M x = rhs` in place for the interior block of the hat functions' mass matrix on
/// uniform nodes of spacing `h` (tridiagonal: `2h/3` on the diagonal, `h/6` off it), by the
/// Thomas algorithm (the matrix is strictly diagonally dominant, so no pivoting is needed).
fn solve_mass(h: f64, rhs: &mut [DVec3]) {
    let n = rhs.len();
    if n == 0 {
        return;
    }
    let (d, o) = (2.0 * h / 3.0, h / 6.0);
    // Forward sweep: c'[i] = o / (d − o c'[i−1]), x'[i] = (x[i] − o x'[i−1]) / (d − o c'[i−1]).
    let mut cp = vec![0.0f64; n];
    let mut den = d;
    cp[0] = o / den;
    rhs[0] /= den;
    for i in 1..n {
        den = d - o * cp[i - 1];
        cp[i] = o / den;
        rhs[i] = (rhs[i] - rhs[i - 1] * o) / den;
    }
    for i in (0..n - 1).rev() {
        let next = rhs[i + 1] * cp[i];
        rhs[i] -= next;
    }
}

/// The least-squares node colours of a `ku × kv` split (module docs, *Least-squares
/// colours*), row-major like `exact_nodes`, clamped to `[0, 1]`.
pub fn least_squares_nodes(color: &FergusonPatch<DVec3>, ku: usize, kv: usize) -> Vec<DVec3> {
    let (ku, kv) = (ku.max(1), kv.max(1));
    let power = color.to_power();
    let f = |u: f64, v: f64| clamp01(power.eval(u, v));
    let (hu, hv) = (1.0 / ku as f64, 1.0 / kv as f64);
    let w = ku + 1;
    let mut x = vec![DVec3::ZERO; w * (kv + 1)];
    // 1. Corners exact.
    for (i, j) in [(0, 0), (ku, 0), (0, kv), (ku, kv)] {
        x[j * w + i] = f(i as f64 * hu, j as f64 * hv);
    }
    // 2. Each side: min ∫ |f − b|² along it, its end nodes fixed. `g(t)` is the side's
    // colour at parameter t ∈ [0, 1]; the side has k cells; returns its k − 1 inner nodes.
    let side = |k: usize, a: DVec3, b: DVec3, g: &dyn Fn(f64) -> DVec3| -> Vec<DVec3> {
        let h = 1.0 / k as f64;
        // rhs_i = ∫ g φ_i over the two cells around node i (i = 1..k−1), minus the fixed
        // end nodes' coupling h/6 · x_0 (i = 1) and h/6 · x_k (i = k − 1).
        let mut rhs = vec![DVec3::ZERO; k.saturating_sub(1)];
        for cell in 0..k {
            for &(s, wt) in &GAUSS3 {
                let val = g((cell as f64 + s) * h) * (wt * h);
                if cell >= 1 {
                    rhs[cell - 1] += val * (1.0 - s);
                }
                if cell + 1 < k {
                    rhs[cell] += val * s;
                }
            }
        }
        if let Some(r) = rhs.first_mut() {
            *r -= a * (h / 6.0);
        }
        if let Some(r) = rhs.last_mut() {
            *r -= b * (h / 6.0);
        }
        solve_mass(h, &mut rhs);
        rhs.into_iter().map(clamp01).collect()
    };
    let (c00, c10, c01, c11) = (x[0], x[ku], x[kv * w], x[kv * w + ku]);
    for (i, c) in side(ku, c00, c10, &|t| f(t, 0.0)).into_iter().enumerate() {
        x[i + 1] = c;
    }
    for (i, c) in side(ku, c01, c11, &|t| f(t, 1.0)).into_iter().enumerate() {
        x[kv * w + i + 1] = c;
    }
    for (j, c) in side(kv, c00, c01, &|t| f(0.0, t)).into_iter().enumerate() {
        x[(j + 1) * w] = c;
    }
    for (j, c) in side(kv, c10, c11, &|t| f(1.0, t)).into_iter().enumerate() {
        x[(j + 1) * w + ku] = c;
    }
    if ku < 2 || kv < 2 {
        return x;
    }
    // 3. Interior: B_ij = ∫∫ f φ_i ψ_j over the cells around node (i, j).
    let mut b = vec![DVec3::ZERO; w * (kv + 1)];
    for cj in 0..kv {
        for ci in 0..ku {
            for &(t, wt) in &GAUSS3 {
                for &(s, ws) in &GAUSS3 {
                    let val = f((ci as f64 + s) * hu, (cj as f64 + t) * hv) * (ws * wt * hu * hv);
                    b[cj * w + ci] += val * ((1.0 - s) * (1.0 - t));
                    b[cj * w + ci + 1] += val * (s * (1.0 - t));
                    b[(cj + 1) * w + ci] += val * ((1.0 - s) * t);
                    b[(cj + 1) * w + ci + 1] += val * (s * t);
                }
            }
        }
    }
    // R = B − (M_u ⊗ M_v) X_boundary at the interior nodes (X's interior is still zero).
    let mu = |i: usize, a: usize| match i.abs_diff(a) {
        0 => 2.0 * hu / 3.0,
        1 => hu / 6.0,
        _ => 0.0,
    };
    let mv = |j: usize, c: usize| match j.abs_diff(c) {
        0 => 2.0 * hv / 3.0,
        1 => hv / 6.0,
        _ => 0.0,
    };
    let (ni, nj) = (ku - 1, kv - 1);
    let mut r = vec![DVec3::ZERO; ni * nj];
    for j in 1..kv {
        for i in 1..ku {
            let mut acc = b[j * w + i];
            for c in j - 1..=j + 1 {
                for a in i - 1..=i + 1 {
                    acc -= x[c * w + a] * (mu(i, a) * mv(j, c));
                }
            }
            r[(j - 1) * ni + (i - 1)] = acc;
        }
    }
    // X = M_u⁻¹ R M_v⁻¹: solve along u in every row, then along v in every column.
    for row in r.chunks_mut(ni) {
        solve_mass(hu, row);
    }
    let mut col = vec![DVec3::ZERO; nj];
    for i in 0..ni {
        for j in 0..nj {
            col[j] = r[j * ni + i];
        }
        solve_mass(hv, &mut col);
        for j in 0..nj {
            x[(j + 1) * w + i + 1] = clamp01(col[j]);
        }
    }
    x
}

/// The largest colour error (module docs) of splitting `color` into `ku × kv` sub-patches
/// with the exact corner colours.
pub fn split_error(color: &FergusonPatch<DVec3>, ku: usize, kv: usize, samples: usize) -> f64 {
    split_error_with(color, ku, kv, samples, &exact_nodes(color, ku, kv))
}

/// The largest colour error of a `ku × kv` split whose node colours are `nodes` (row-major,
/// `(ku+1)(kv+1)`): `max |clamp(f) − b|` over an `n × n` sample grid per sub-patch.
pub fn split_error_with(
    color: &FergusonPatch<DVec3>,
    ku: usize,
    kv: usize,
    samples: usize,
    nodes: &[DVec3],
) -> f64 {
    split_error_where(color, ku, kv, samples, nodes, None)
}

/// [`split_error_with`] over the samples whose point shows (`shown`; all if `None`); 0 if
/// none does.
fn split_error_where(
    color: &FergusonPatch<DVec3>,
    ku: usize,
    kv: usize,
    samples: usize,
    nodes: &[DVec3],
    shown: Option<&PatchShown>,
) -> f64 {
    let power = color.to_power();
    let n = samples.max(2);
    let (nu, nv) = (ku * (n - 1), kv * (n - 1));
    assert_eq!(nodes.len(), (ku + 1) * (kv + 1), "one colour per node");
    let grid = || {
        (0..=nv)
            .flat_map(|j| (0..=nu).map(move |i| (i, j)))
            .map(|(i, j)| (i as f64 / nu as f64, j as f64 / nv as f64))
    };
    // Exact (clamped) colours on the union of all sub-patch sample grids, NaN where the
    // sample does not show.
    let exact: Vec<DVec3> = match shown {
        None => grid().map(|(u, v)| clamp01(power.eval(u, v))).collect(),
        Some(s) => grid()
            .map(|(u, v)| {
                if s.at(u, v) {
                    clamp01(power.eval(u, v))
                } else {
                    DVec3::NAN
                }
            })
            .collect(),
    };
    let at = |i: usize, j: usize| exact[j * (nu + 1) + i];
    let node = |a: usize, b: usize| nodes[b * (ku + 1) + a];
    let mut worst = 0.0f64;
    for b in 0..kv {
        for a in 0..ku {
            let (i0, j0) = (a * (n - 1), b * (n - 1));
            let (c00, c10, c01, c11) = (
                node(a, b),
                node(a + 1, b),
                node(a, b + 1),
                node(a + 1, b + 1),
            );
            for t in 0..n {
                for s in 0..n {
                    let (x, y) = (s as f64 / (n - 1) as f64, t as f64 / (n - 1) as f64);
                    let f = at(i0 + s, j0 + t);
                    if f.x.is_nan() {
                        continue;
                    }
                    let bl =
                        (c00 * (1.0 - x) + c10 * x) * (1.0 - y) + (c01 * (1.0 - x) + c11 * x) * y;
                    worst = worst.max((f - bl).abs().max_element());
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
    let exact = SplitOptions {
        least_squares: false,
        ..*opts
    };
    let (k, _, err, _) = choose_split_limited(color, &exact, (kmax, kmax), None);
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
/// (or the limits themselves when none is small enough), measured with the exact corner
/// colours and, with [`SplitOptions::least_squares`], the least-squares ones (the smaller
/// error's colours are kept): `(k_u, k_v, error, node colours)`.
fn choose_split_limited(
    color: &FergusonPatch<DVec3>,
    opts: &SplitOptions,
    (lim_u, lim_v): (usize, usize),
    shown: Option<&PatchShown>,
) -> (usize, usize, f64, Vec<DVec3>) {
    let top = lim_u.max(lim_v).max(1);
    let mut last = (1, 1, f64::INFINITY, Vec::new());
    for k in 1..=top {
        let (ku, kv) = (k.min(lim_u).max(1), k.min(lim_v).max(1));
        let exact = exact_nodes(color, ku, kv);
        let mut err = split_error_where(color, ku, kv, opts.samples, &exact, shown);
        let mut nodes = exact;
        if opts.least_squares && err > 0.0 {
            let ls = least_squares_nodes(color, ku, kv);
            let e = split_error_where(color, ku, kv, opts.samples, &ls, shown);
            if e < err {
                (err, nodes) = (e, ls);
            }
        }
        last = (ku, kv, err, nodes);
        if err <= opts.tolerance {
            break;
        }
    }
    last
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
    split_patch_where(mesh, c, r, opts, None)
}

/// [`split_patch`] with the colour error measured only where the mesh shows (`shown`,
/// module docs, *Only what shows*; everywhere if `None`): a patch that shows nowhere is
/// one sub-patch with its exact corner colours.
pub fn split_patch_where(
    mesh: &GradientMesh,
    c: usize,
    r: usize,
    opts: &SplitOptions,
    shown: Option<&ShownMap>,
) -> (PatchGrid, SplitReport) {
    let geom = mesh.patch_geometry(c, r);
    let color = mesh.patch_color(c, r);
    let lim = split_limits(&geom, opts);
    let shown = shown.map(|map| PatchShown::of(&geom, map));
    let (ku, kv, err, nodes) = if shown.as_ref().is_some_and(PatchShown::is_nowhere) {
        (1, 1, 0.0, exact_nodes(&color, 1, 1))
    } else {
        choose_split_limited(&color, opts, lim, shown.as_ref())
    };
    let kmax = opts.max_split.max(1);
    let over = err > opts.tolerance;
    let (fu, fv) = (ku as f64, kv as f64);
    let mut patches = Vec::with_capacity(ku * kv);
    for j in 0..kv {
        for i in 0..ku {
            let us = (i as f64 / fu, (i + 1) as f64 / fu);
            let vs = (j as f64 / fv, (j + 1) as f64 / fv);
            let n = |a: usize, b: usize| nodes[(j + b) * (ku + 1) + i + a];
            patches.push(sub(&geom, us, vs, [[n(0, 0), n(1, 0)], [n(0, 1), n(1, 1)]]));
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
/// within a patch its sub-patches row-major — for a patch that does not fold (its Jacobian
/// keeps one strict sign on a 9 × 9 grid), whose sub-patches then do not overlap, as a
/// boustrophedon (odd sub-rows right to left), which paints the same pixels.
pub fn split_patches(mesh: &GradientMesh, opts: &SplitOptions) -> (Vec<MeshPatch>, SplitReport) {
    split_patches_where(mesh, opts, None)
}

/// [`split_patches`] with each patch split by [`split_patch_where`].
pub fn split_patches_where(
    mesh: &GradientMesh,
    opts: &SplitOptions,
    shown: Option<&ShownMap>,
) -> (Vec<MeshPatch>, SplitReport) {
    split_patches_in_order(mesh, opts, shown, &patch_order(mesh, BLOCK_SPAN))
}

/// [`split_patches_where`] with the patches in `order` (`(col, row)`).
fn split_patches_in_order(
    mesh: &GradientMesh,
    opts: &SplitOptions,
    shown: Option<&ShownMap>,
    order: &[(usize, usize)],
) -> (Vec<MeshPatch>, SplitReport) {
    let mut out = Vec::new();
    let mut rep = SplitReport::default();
    for &(c, r) in order {
        let (grid, one) = split_patch_where(mesh, c, r, opts, shown);
        // Sub-patches of a patch that does not fold do not overlap (short of a patch bent
        // round onto itself, which fitted meshes do not make), so their order within it
        // paints the same: a boustrophedon, every odd sub-row right to left, lets each
        // sub-row start on an edge of the last one (PDF edge flags). A patch that folds keeps
        // its sub-rows in order (its fold rule, larger `v` on top, becomes paint order), but
        // a sub-row none of whose sub-patches overlap another of it paints the same either
        // way, so it too may run right to left.
        let smooth = one_signed(&mesh.patch_geometry(c, r), 9);
        for (j, row) in grid.patches.chunks(grid.cols).enumerate() {
            if j % 2 == 1 && (smooth || !any_overlap(row)) {
                out.extend(row.iter().rev());
            } else {
                out.extend_from_slice(row);
            }
        }
        rep.merge(&one);
    }
    (out, rep)
}

/// Whether a patch's Jacobian `det(∂S/∂u, ∂S/∂v)` keeps one strict sign on an `n × n` grid
/// (edges included, `n ≥ 2`): the patch does not fold there.
pub(crate) fn one_signed(geom: &FergusonPatch<DVec2>, n: usize) -> bool {
    let last = (n.max(2) - 1) as f64;
    let (mut pos, mut neg) = (false, false);
    for j in 0..n.max(2) {
        for i in 0..n.max(2) {
            let (u, v) = (i as f64 / last, j as f64 / last);
            let d = geom.deriv_u(u, v).perp_dot(geom.deriv_v(u, v));
            pos |= d >= 0.0;
            neg |= d <= 0.0;
        }
    }
    pos != neg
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
                    patches.push(sub_exact(&geom, color, us, vs));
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

/// Where each mesh of `art` shows, if `opts` measures the error only there
/// ([`SplitOptions::only_what_shows`]) and the artwork can be located.
pub fn visibility(art: &Artwork, opts: &SplitOptions) -> Option<Visibility> {
    opts.only_what_shows.then(|| Visibility::of(art)).flatten()
}

/// [`split_patches_where`] over every mesh of an artwork, in paint order, each where it
/// shows ([`visibility`]).
pub fn split_artwork(art: &Artwork, opts: &SplitOptions) -> (Vec<MeshPatch>, SplitReport) {
    let vis = visibility(art, opts);
    let mut all = Vec::new();
    let mut rep = SplitReport::default();
    for (k, m) in art.meshes.iter().enumerate() {
        let (p, r) = split_patches_where(m, opts, vis.as_ref().and_then(|v| v.mesh(k)));
        all.extend(p);
        rep.merge(&r);
    }
    (all, rep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ogm_mesh::{samples, ControlPoint};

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
    fn only_what_shows_is_split_for_colour_and_it_stays_within_the_tolerance() {
        // A rainbow mesh whose top half lies under a flat, opaque later mesh.
        let back = samples::curved(4, 4, 128.0);
        let rect = ogm_geom::CoonsPatch::rect(0.0, 0.0, 128.0, 64.0);
        let top = GradientMesh::even(&rect, 2, 1, |_| DVec3::splat(0.5)).expect("a grid");
        let art = Artwork {
            width: 128,
            height: 128,
            meshes: vec![back.clone(), top],
        };
        let opts = SplitOptions::default();
        let vis = visibility(&art, &opts).expect("located");
        let map = vis.mesh(0).expect("the first mesh");
        let (mut all, mut shown_only, mut nowhere) = (0, 0, 0);
        for r in 0..back.rows() {
            for c in 0..back.cols() {
                let (full, _) = split_patch(&back, c, r, &opts);
                let (grid, rep) = split_patch_where(&back, c, r, &opts, Some(map));
                all += full.patches.len();
                shown_only += grid.patches.len();
                let geom = back.patch_geometry(c, r);
                if PatchShown::of(&geom, map).is_nowhere() {
                    nowhere += 1;
                    assert_eq!(grid.patches.len(), 1, "patch ({c}, {r}) shows nowhere");
                }
                if rep.size_limited > 0 {
                    continue;
                }
                // Where the patch shows, its sub-patches' bilinear colour is within the
                // tolerance, on a denser grid than the split measures (17 × 17 a sub-patch).
                let color = back.patch_color(c, r);
                let (ku, kv) = (grid.cols as f64, grid.rows as f64);
                for (k, sp) in grid.patches.iter().enumerate() {
                    let (i, j) = ((k % grid.cols) as f64, (k / grid.cols) as f64);
                    for t in 0..17 {
                        for s in 0..17 {
                            let (x, y) = (s as f64 / 16.0, t as f64 / 16.0);
                            let (u, v) = ((i + x) / ku, (j + y) / kv);
                            if !map.shows(geom.eval(u, v)) {
                                continue;
                            }
                            let f = clamp01(color.eval(u, v));
                            let e = (f - sp.color_at(x, y)).abs().max_element();
                            assert!(e <= 1.5 * opts.tolerance, "patch ({c}, {r}): {e}");
                        }
                    }
                }
            }
        }
        assert!(nowhere >= 4, "the top row is hidden: {nowhere} patches");
        assert!(shown_only < all, "{shown_only} sub-patches against {all}");
        // Without `only_what_shows` the writers split everything as before.
        let everywhere = SplitOptions {
            only_what_shows: false,
            ..opts
        };
        assert!(visibility(&art, &everywhere).is_none());
        assert_eq!(split_artwork(&art, &everywhere).1.subpatches, all + 2);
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
    fn the_order_written_paints_what_row_major_order_paints() {
        // Wide meshes (several column blocks) with their inner points moved at random, by up
        // to 0.8 of a patch, so that some patches fold over their neighbours: the
        // sub-patches rendered exactly (point samples, no anti-aliasing, each one a mesh
        // painted in turn) in the order PDF and EPS write them, in row-major patch order, and
        // with each patch's sub-patches row-major, give the same pixels, whether the order is
        // in blocks or kept row-major.
        use crate::paint_order::patch_order;
        let opts = SplitOptions {
            tolerance: 8.0 / 255.0,
            min_size: 12.0,
            ..SplitOptions::default()
        };
        let (cols, rows, size) = (8, 3, 600.0);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut random = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let row_major: Vec<_> = (0..rows)
            .flat_map(|r| (0..cols).map(move |c| (c, r)))
            .collect();
        // The same pixels, up to the rounding of the colour of a centre on an edge that two
        // sub-patches share (either paints it; at most 6·10⁻⁵ measured, 0.015 level).
        let same = |a: &ogm_raster::Image, b: &ogm_raster::Image| {
            let worst = (a.data().iter().zip(b.data()))
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f32, f32::max);
            assert!(worst <= 1e-4, "pixels differ by {worst}");
        };
        let (mut blocked, mut kept) = (0, 0);
        for _ in 0..8 {
            let mut mesh = samples::curved(cols, rows, size);
            let step = DVec2::new(size / cols as f64, size / rows as f64) * 0.8;
            for j in 1..rows {
                for i in 1..cols {
                    let d = DVec2::new(random(), random()) * step;
                    mesh.point_mut(i, j).pos += d;
                }
            }
            let order = patch_order(&mesh, BLOCK_SPAN);
            match order == row_major {
                true => kept += 1,
                false => blocked += 1,
            }
            let ro = ogm_mesh::RenderOptions {
                antialias: false,
                ..ogm_mesh::RenderOptions::at_scale(size as usize, size as usize, 1.0)
            };
            let draw = |order: &[(usize, usize)]| {
                let subs = split_patches_in_order(&mesh, &opts, None, order).0;
                let meshes: Vec<GradientMesh> = subs.iter().map(MeshPatch::to_mesh).collect();
                ogm_mesh::render(&meshes, &ro).unwrap()
            };
            let written = draw(&order);
            same(&written, &draw(&row_major));
            // And what each patch's sub-patches in row-major order paint: the sub-rows run
            // both ways (a boustrophedon; in a folding patch, those that do not overlap).
            let plain: Vec<GradientMesh> = (row_major.iter())
                .flat_map(|&(c, r)| split_patch(&mesh, c, r, &opts).0.patches)
                .map(|p| p.to_mesh())
                .collect();
            same(&written, &ogm_mesh::render(&plain, &ro).unwrap());
        }
        assert!(
            blocked > 0 && kept > 0,
            "{blocked} in blocks, {kept} kept row-major"
        );
    }

    #[test]
    fn a_patch_that_does_not_fold_is_split_as_a_boustrophedon() {
        // One smooth patch: its sub-rows alternate direction, each starting below the last
        // one's end; a folded patch keeps its sub-rows in order (its paint order matters),
        // and only the odd ones whose sub-patches do not overlap run right to left.
        let opts = SplitOptions {
            tolerance: 0.1 / 255.0,
            ..SplitOptions::default()
        };
        let smooth = samples::curved(1, 1, 200.0);
        let (grid, _) = split_patch(&smooth, 0, 0, &opts);
        assert!(grid.rows >= 3 && grid.cols >= 3);
        let (order, _) = split_patches(&smooth, &opts);
        for (j, row) in order.chunks(grid.cols).enumerate() {
            let want = &grid.patches[j * grid.cols..(j + 1) * grid.cols];
            if j % 2 == 1 {
                assert!(
                    row.iter().eq(want.iter().rev()),
                    "sub-row {j} right to left"
                );
            } else {
                assert_eq!(row, want, "sub-row {j} left to right");
            }
        }
        // Folded along `v` (its bottom over its middle: sub-rows over other sub-rows) and
        // along `u` (its right side back over its middle: sub-patches of one sub-row over
        // each other).
        let size = 64.0;
        let side = |x: f64, y: f64, m_u: DVec2, color: DVec3| ControlPoint {
            pos: DVec2::new(x, y),
            m_u,
            m_v: DVec2::new(0.0, 0.8 * size),
            color,
            ..ControlPoint::default()
        };
        let (red, blue) = (DVec3::new(0.9, 0.15, 0.1), DVec3::new(0.1, 0.2, 0.9));
        let (right, back) = (DVec2::new(0.9 * size, 0.0), DVec2::new(-1.6 * size, 0.0));
        let folded_u = GradientMesh::try_new(
            1,
            1,
            vec![
                side(0.1 * size, 0.1 * size, right, red),
                side(0.55 * size, 0.1 * size, back, blue),
                side(0.1 * size, 0.9 * size, right, red),
                side(0.55 * size, 0.9 * size, back, blue),
            ],
        )
        .unwrap();
        for (folded, fold_in_a_sub_row) in [(samples::folded(size), false), (folded_u, true)] {
            let (grid, _) = split_patch(&folded, 0, 0, &opts);
            assert!(grid.rows > 1 && grid.cols > 1);
            assert!(!one_signed(&folded.patch_geometry(0, 0), 9));
            let (order, _) = split_patches(&folded, &opts);
            let mut kept = 0;
            for (j, row) in order.chunks(grid.cols).enumerate() {
                let want = &grid.patches[j * grid.cols..(j + 1) * grid.cols];
                if j % 2 == 1 && !any_overlap(want) {
                    assert!(
                        row.iter().eq(want.iter().rev()),
                        "sub-row {j} right to left"
                    );
                } else {
                    assert_eq!(row, want, "sub-row {j} left to right");
                    kept += usize::from(j % 2 == 1);
                }
            }
            assert_eq!(
                kept > 0,
                fold_in_a_sub_row,
                "the fold's sub-rows keep their order"
            );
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
        let (g0, _) = split_patch(&m, 0, 0, &SplitOptions::default());
        let k = g0.cols;
        assert_eq!(g0.rows, k, "a square patch, no size limit at 100 px");
        let kf = k as f64;
        let g = m.patch_geometry(0, 0);
        let col = m.patch_color(0, 0);
        assert!((p0.point_at(0.3, 0.7) - g.eval(0.3 / kf, 0.7 / kf)).length() < 1e-9);
        let last = &g0.patches[k * k - 1];
        assert!((last.points[3][3] - g.eval(1.0, 1.0)).length() < 1e-9);
        assert!((last.colors[1][1] - clamp01(col.eval(1.0, 1.0))).length() < 1e-12);
    }

    #[test]
    fn mass_solve_matches_the_dense_system() {
        // M x = rhs with M tridiagonal (2h/3, h/6), n = 5: check M · solve(rhs) = rhs.
        let h = 0.125;
        let rhs: Vec<DVec3> = (0..5)
            .map(|i| DVec3::new(i as f64, 1.0 - i as f64 * 0.3, (i * i) as f64 * 0.1))
            .collect();
        let mut x = rhs.clone();
        solve_mass(h, &mut x);
        for i in 0..5 {
            let mut m = x[i] * (2.0 * h / 3.0);
            if i > 0 {
                m += x[i - 1] * (h / 6.0);
            }
            if i < 4 {
                m += x[i + 1] * (h / 6.0);
            }
            assert!((m - rhs[i]).length() < 1e-12, "{i}: {m} vs {}", rhs[i]);
        }
    }

    #[test]
    fn least_squares_colours_beat_exact_corners_and_keep_the_mesh_corners() {
        let m = samples::curved(2, 2, 256.0);
        let opts = SplitOptions::default();
        for (c, r) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let col = m.patch_color(c, r);
            for (ku, kv) in [(3, 3), (4, 2), (6, 5)] {
                let ls = least_squares_nodes(&col, ku, kv);
                let ex = exact_nodes(&col, ku, kv);
                // The patch corners are the mesh's own (exact) colours.
                for (i, j) in [(0, 0), (ku, 0), (0, kv), (ku, kv)] {
                    let k = j * (ku + 1) + i;
                    assert!((ls[k] - ex[k]).length() < 1e-12);
                }
                // Smaller squared error over the patch than the exact corners (dense check).
                let sq = |nodes: &[DVec3]| {
                    let n = 40;
                    let mut e = 0.0;
                    for t in 0..n {
                        for s in 0..n {
                            let (u, v) = ((s as f64 + 0.5) / n as f64, (t as f64 + 0.5) / n as f64);
                            let (a, b) = ((u * ku as f64).floor(), (v * kv as f64).floor());
                            let (x, y) = (u * ku as f64 - a, v * kv as f64 - b);
                            let (a, b) = (a as usize, b as usize);
                            let nd = |p: usize, q: usize| nodes[(b + q) * (ku + 1) + a + p];
                            let bl = (nd(0, 0) * (1.0 - x) + nd(1, 0) * x) * (1.0 - y)
                                + (nd(0, 1) * (1.0 - x) + nd(1, 1) * x) * y;
                            e += (clamp01(col.eval(u, v)) - bl).length_squared();
                        }
                    }
                    e
                };
                assert!(sq(&ls) < sq(&ex), "patch ({c}, {r}) split {ku}x{kv}");
            }
            // The chosen split with least-squares colours is never coarser-than-needed worse.
            let (ku, kv, err, nodes) = choose_split_limited(&col, &opts, (32, 32), None);
            assert!(err <= opts.tolerance);
            assert_eq!(nodes.len(), (ku + 1) * (kv + 1));
            assert!(ku <= choose_split(&col, &opts).0);
        }
    }

    #[test]
    fn least_squares_reproduce_a_bilinear_colour_and_share_sides() {
        // A bilinear colour is its own best fit at every split.
        let mut m = samples::curved(2, 1, 64.0);
        for j in 0..=1 {
            for i in 0..=2 {
                let q = m.point_mut(i, j);
                q.color = DVec3::new(0.2 + 0.3 * i as f64, 0.1 + 0.6 * j as f64, 0.5);
                q.c_u = DVec3::new(0.3, 0.0, 0.0);
                q.c_v = DVec3::new(0.0, 0.6, 0.0);
                q.c_uv = DVec3::ZERO;
                (q.alpha_u, q.alpha_v) = (1.0, 1.0);
            }
        }
        let col = m.patch_color(0, 0);
        let ls = least_squares_nodes(&col, 4, 3);
        let ex = exact_nodes(&col, 4, 3);
        for (a, b) in ls.iter().zip(&ex) {
            assert!((*a - *b).length() < 1e-9, "{a} vs {b}");
        }
        // The side shared by patches (0, 0) and (1, 0) gets the same colours from both.
        let m = samples::curved(2, 1, 64.0);
        let (left, right) = (m.patch_color(0, 0), m.patch_color(1, 0));
        let (l, r) = (
            least_squares_nodes(&left, 3, 4),
            least_squares_nodes(&right, 5, 4),
        );
        for j in 0..=4 {
            assert!((l[j * 4 + 3] - r[j * 6]).length() < 1e-9, "node {j}");
        }
    }
}
