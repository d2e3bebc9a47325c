//! The fit's energy at one pyramid level, as an `ogm_solve::NormalProblem`:
//! data term `E` (paper Eq. 4) plus smoothness `λ·E_s` (Eq. 5, erratum 2), the vector
//! lines' `E''` (Eq. 6) and the outline term (ours).
//!
//! **Data term.** For every patch, a fixed `n × n` grid of parameter samples (cell centres,
//! `n` from the patch's size in pixels at this level); residual `r = I(m(u,v)) − f(u,v)` per
//! channel, `F_data = ½·(1/N)·Σ|r|²` over all `N` samples.
//!
//! **Structure.** With `w` the 12 Hermite weights of a sample (value, `∂/∂u`, `∂/∂v` data of
//! the 4 corners, Eq. 2) and `q` the corners' data (positions and tangents `P, DU, DV`,
//! colours `C, CU, CV`), `m = Σ w·(P|DU|DV)` and `f = Σ w·(C|CU|CV)`, so
//! `∂r_c/∂q_geo = w·∇I_c(m)` and `∂r_c/∂q_col = −w`. The Gauss–Newton matrix in `q` is then
//! `Σ (wwᵀ) ⊗ [T, −Gᵀ; −G, I₃]` with the structure tensor `T = Σ_c ∇I_c∇I_cᵀ` and
//! `G = [∇I_r ∇I_g ∇I_b]ᵀ`: only the sums of `w_i w_j` times `T` (3), `G` (6) and 1 are
//! needed, accumulated separably over the tensor grid of samples (each weight is a product
//! of a `u` and a `v` Hermite basis function: 100 products per sample instead of 780), and
//! the chain rule to the unknowns (`q` as [`Lin`](super::lin::Lin) forms of the unknowns, `docs/fit.md`) is
//! applied once per patch.
//!
//! **Smoothness.** At a 4×4 grid of `(s, t)` per patch, the second differences
//! `m(s−Δs,t) − 2m(s,t) + m(s+Δs,t)` and `m(s,t−Δt) − 2m(s,t) + m(s,t+Δt)` (the paper
//! prints `t−Δt` twice; NOTES.md erratum 2), `Δ = 5×` the data sample spacing (at most half
//! a patch, so that a stencil reaches at most one neighbouring patch), continued into
//! the neighbouring patch across borders (`m_p(−Δs, t) = m_{p−1}(1 − Δs, t)`), skipped where
//! they would leave the mesh. `F_smooth = ½·λ·(1/N_s)·Σ|r_s/D|²` with `D` the image diagonal
//! in pixels (the frame's, for an image that is a window of one: `FitOptions::frame_size`),
//! so `λ` means the same at every level and image size. The model `JᵀJ` of the
//! stencils that couple points two apart is majorised onto the diagonal (`Assembly`).
//!
//! **Vector lines** (Eq. 6, with [`VectorLines`]). Per data sample inside a line's band,
//! `r = √(β/D²)·√w(m)·⟨∂m/∂u, ⊥V(m)⟩` (`∂m/∂v` for `v` lines), in the data term's `1/N`
//! mean: like the smoothness term, the tangents are measured in units of the image
//! diagonal.
//!
//! **Outline** (`docs/fit.md`, The outline term). At `n` samples of each border edge,
//! `r = √(μ/(N_o·D²))·d(m)` in the same `1/N` mean (`d` the signed distance to the
//! object's outline, `OutlineField`): the border edges held on the outline their points
//! slide on, where an edge between two far-apart border points would cut a sharp turn.
//!
//! **Folds.** A point where `det[∂m/∂u ∂m/∂v] ≤ 0` anywhere on a fixed 13×13 grid of a patch,
//! except where the level's starting mesh was already degenerate there
//! (the same at every level, so what a coarse level accepts the next accepts too), or whose border
//! parameters are out of order, is inadmissible (`None`). `limit_step` shortens the step of
//! the points of every patch a trial step would fold, so that the solver rarely has to reject
//! a whole step.

use glam::DVec2;
use ogm_geom::{CoonsPatch, PatchWeights};
use ogm_solve::{BlockPattern, BlockSymMatrix, NormalProblem};
use rayon::prelude::*;

use self::folds::{exemptions, fold_basis};
use self::outline::border_sides;
use self::smoothness::{smooth_forms, stencils, Stencil};
use super::field::Field;
use super::layout::{CornerData, Layout};
use super::lin::Terms;
use super::lines::VectorLines;
use super::outline::OutlineField;
use crate::{GradientMesh, StartProblem};

mod assembly;
mod data;
mod folds;
mod outline;
#[cfg(test)]
mod residuals;
mod smoothness;
mod vector_lines;

/// The energy of one level.
pub(crate) struct Energy<'a> {
    pub(crate) layout: &'a Layout,
    pub(crate) boundary: &'a CoonsPatch,
    /// The image the data term compares with.
    pub(crate) image: &'a dyn Field,
    /// Where point colours `c = I(x, y)` are sampled (the image, or its foreground estimate).
    pub(crate) colors: &'a dyn Field,
    /// Samples per patch side, per patch.
    samples: Vec<usize>,
    /// Fold-guard points (per patch, row-major over the `(FOLD_GRID + 1)²` grid) where the
    /// starting mesh is already degenerate or folded — e.g. at a corner splitting a smooth
    /// boundary, where the two sides' tangents are parallel: the guard rejects only steps
    /// that *flip* the Jacobian sign, so these are exempt.
    exempt: Vec<Vec<bool>>,
    /// The Hermite basis and its derivative at the fold grid's parameters.
    fold_basis: Vec<[[f64; 4]; 2]>,
    /// The stencils themselves, kept for the tests' residual vector.
    #[cfg_attr(not(test), allow(dead_code))]
    stencils: Vec<Stencil>,
    /// The smoothness energy as a constant quadratic form in the corner geometry of
    /// patch pairs: `(a, b, S_ab)` with `a ≤ b`, `S_ab = Σ_stencils W_a W_bᵀ` (12×12, the
    /// same for x and y).
    smooth_pairs: Vec<(usize, usize, [[f64; 12]; 12])>,
    data_weight: f64,
    smooth_weight: f64,
    /// The vector lines of the `E''` term and its weight `β/D²` (times the data weight
    /// `1/N` where it is used).
    lines: &'a VectorLines,
    line_weight: f64,
    /// The outline's distance field of the outline term, and the term's weight per
    /// residual `μ·N/(N_o·D²)` (`outline_terms`).
    outline: Option<&'a OutlineField>,
    outline_weight: f64,
    pattern: BlockPattern,
}

/// A patch's corner points and the local unknowns (sorted; all if `None`) that the rows
/// (or columns) of a matrix given to `Energy::add_block` stand for.
type Rows<'r> = (&'r [usize; 4], Option<&'r [usize]>);

/// One patch's data-term system over its local unknowns ([`Energy::local_terms`]).
struct LocalSystem {
    vars: Vec<usize>,
    /// The local unknowns the corner geometry depends on (sorted), and the terms of each
    /// geometry scalar (`2i + d`: weight index `i`, coordinate `d`) over them, by position
    /// in `geo_rows`: what the smoothness term needs.
    geo_rows: Vec<usize>,
    geo_terms: [Terms; 24],
    /// `JᵀJ`, `vars.len()²`, row-major.
    h: Vec<f64>,
    /// `Jᵀr`.
    g: Vec<f64>,
    cost: f64,
}

impl<'a> Energy<'a> {
    /// Sets up the energy for `mesh` (its current shape fixes the sampling density):
    /// about one sample per `spacing` pixels at this level (`level_scale = 2^−k`), between
    /// 3 and `max_samples` per patch side.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        layout: &'a Layout,
        boundary: &'a CoonsPatch,
        image: &'a dyn Field,
        colors: &'a dyn Field,
        mesh: &GradientMesh,
        level_scale: f64,
        lambda: f64,
        diagonal: f64,
        lines: &'a VectorLines,
        beta: f64,
        outline: Option<(&'a OutlineField, f64)>,
    ) -> Self {
        let (cols, rows) = (layout.cols, layout.rows);
        let spacing = 1.5;
        let max_samples = 24;
        let mut samples = Vec::with_capacity(cols * rows);
        for r in 0..rows {
            for c in 0..cols {
                let n = (patch_extent(mesh, c, r) * level_scale / spacing).ceil();
                samples.push(if n.is_finite() {
                    (n as usize).clamp(3, max_samples)
                } else {
                    3
                });
            }
        }
        let n_data: usize = samples.iter().map(|n| n * n).sum();
        let stencils = stencils(cols, rows, &samples);
        let smooth_weight = if stencils.is_empty() {
            0.0
        } else {
            lambda / (stencils.len() as f64 * diagonal * diagonal)
        };
        // Block pattern: the four corners of each patch (3×3 point neighbourhoods). The
        // smoothness stencils that cross a patch border also couple points two apart; their
        // curvature is majorised onto this pattern (`Assembly`), which makes the
        // factorisation of a 20×20 mesh about 3.5× cheaper.
        let mut pairs = Vec::new();
        for p in 0..cols * rows {
            let k = layout.patch_points(p);
            for &a in &k {
                for &b in &k {
                    pairs.push((a, b));
                }
            }
        }
        let pattern = BlockPattern::new(&layout.block_sizes(), pairs).expect("valid blocks");
        // The outline term's samples: `samples[p]` along each border edge of a patch.
        let n_outline: usize = (0..cols * rows)
            .map(|p| {
                let edges = border_sides(cols, rows, p).iter().filter(|&&b| b).count();
                edges * samples[p]
            })
            .sum();
        let (outline, outline_weight) = match outline {
            Some((field, mu)) if mu > 0.0 && n_outline > 0 => (
                Some(field),
                mu * n_data as f64 / (n_outline as f64 * diagonal * diagonal),
            ),
            _ => (None, 0.0),
        };
        let smooth_pairs = smooth_forms(&stencils);
        let exempt = exemptions(mesh);
        let fold_basis = fold_basis();
        Self {
            layout,
            exempt,
            fold_basis,
            boundary,
            image,
            colors,
            samples,
            stencils,
            smooth_pairs,
            data_weight: 1.0 / n_data as f64,
            smooth_weight,
            lines,
            line_weight: beta / (diagonal * diagonal),
            outline,
            outline_weight,
            pattern,
        }
    }

    /// Whether patch `p` has a border edge that the outline term holds.
    pub(super) fn has_outline(&self, p: usize) -> bool {
        self.outline.is_some()
            && border_sides(self.layout.cols, self.layout.rows, p)
                .iter()
                .any(|&b| b)
    }

    /// The corner data of patch `p` (order `(0,0) (1,0) (0,1) (1,1)`) and its 4 point ids.
    fn patch_corners(&self, x: &[f64], p: usize) -> ([CornerData; 4], [usize; 4]) {
        let cols = self.layout.cols;
        let (c, r) = (p % cols, p / cols);
        let q = |a: usize, b: usize| {
            self.layout
                .corner(x, self.boundary, self.colors, c + a, r + b, a, b)
        };
        let ids = self.layout.patch_points(p);
        ([q(0, 0), q(1, 0), q(0, 1), q(1, 1)], ids)
    }

    /// The corner geometry of patch `p` at `x`, grouped per weight index `3k + g`.
    pub(super) fn patch_geometry(&self, x: &[f64], p: usize) -> [DVec2; 12] {
        let (q, _) = self.patch_corners(x, p);
        let mut geo = [DVec2::ZERO; 12];
        for k in 0..4 {
            for g in 0..3 {
                geo[3 * k + g] = DVec2::new(q[k][2 * g].value, q[k][2 * g + 1].value);
            }
        }
        geo
    }

    /// Why `x` is not admissible, if it is not: for a clear error on a bad starting mesh.
    pub(crate) fn diagnose(&self, x: &[f64]) -> Result<(), StartProblem> {
        if let Some(unknown) = x.iter().position(|v| !v.is_finite()) {
            return Err(StartProblem::NonFinite { unknown });
        }
        if !self.layout.border_ordered(x) {
            return Err(StartProblem::BorderOrder);
        }
        let corners = self.all_corners(x);
        for (p, (q, _)) in corners.iter().enumerate() {
            match self.patch_sums(q, p, false) {
                None => {
                    let cols = self.layout.cols;
                    return Err(StartProblem::Fold {
                        col: p % cols,
                        row: p / cols,
                    });
                }
                Some(s) if !s.cost.is_finite() => {
                    let cols = self.layout.cols;
                    return Err(StartProblem::NonFiniteError {
                        col: p % cols,
                        row: p / cols,
                    });
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// The corner data of every patch, computed once per evaluation.
    pub(super) fn all_corners(&self, x: &[f64]) -> Vec<([CornerData; 4], [usize; 4])> {
        let n = self.layout.cols * self.layout.rows;
        (0..n)
            .into_par_iter()
            .map(|p| self.patch_corners(x, p))
            .collect()
    }
}

/// The extent of patch `(c, r)` in pixels: the longest of its eight Bézier control
/// polygons (four along `u`, four along `v`), an upper bound of its curves' lengths.
pub(crate) fn patch_extent(mesh: &GradientMesh, c: usize, r: usize) -> f64 {
    let b = mesh.patch_geometry(c, r).to_bezier().points;
    let mut ext = 0.0f64;
    for k in 0..4 {
        let lu: f64 = (0..3).map(|i| (b[k][i + 1] - b[k][i]).length()).sum();
        let lv: f64 = (0..3).map(|i| (b[i + 1][k] - b[i][k]).length()).sum();
        ext = ext.max(lu).max(lv);
    }
    ext
}

/// The 12 Hermite weights of one `(u, v)` (Eq. 2) for the corners' value, `∂/∂u` and
/// `∂/∂v` data, in the order `3k + g` (corner `k`; `g` = 0: `P`, 1: `DU`, 2: `DV`) that the
/// energy's corner data use; twists are zero in the fit.
#[inline]
fn flat_weights(pw: &PatchWeights) -> [f64; 12] {
    let mut w = [0.0; 12];
    for k in 0..4 {
        w[3 * k] = pw.p[k];
        w[3 * k + 1] = pw.du[k];
        w[3 * k + 2] = pw.dv[k];
    }
    w
}

impl NormalProblem for Energy<'_> {
    fn pattern(&self) -> &BlockPattern {
        &self.pattern
    }

    fn cost(&mut self, x: &[f64]) -> Option<f64> {
        if !self.layout.border_ordered(x) || x.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let corners = self.all_corners(x);
        Some(self.data_cost(&corners)? + self.smooth_cost(&corners))
    }

    /// Shortens the step of the points of every patch the step would fold
    /// ([`Energy::shorten_step`], `docs/fit.md`, Folds).
    fn limit_step(&mut self, x: &[f64], h: &mut [f64]) -> bool {
        self.shorten_step(x, h)
    }

    fn normal_equations(
        &mut self,
        x: &[f64],
        jtj: &mut BlockSymMatrix,
        jtr: &mut [f64],
    ) -> Option<f64> {
        self.assemble(x, jtj, jtr)
    }
}
