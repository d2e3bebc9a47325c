//! Adaptive meshes (`docs/fit.md`, Adaptive meshes): after the fit, mesh lines are inserted
//! where the residual is largest and the mesh is re-fitted from where it stands, until a
//! stopping rule holds.
//!
//! **Where.** Each patch's residual is estimated on an `8 × 8` grid of parameter samples:
//! `E_p = Σ |I(m(u,v)) − f(u,v)|² · |det ∂m/∂(u,v)| / 64`, the squared colour error over the
//! patch's area in pixels, over the samples on the object's mask only. A column of patches scores `Σ_column E_p / (rows + 1)` (the error
//! it holds per point a new line through it costs), a row `Σ_row E_p / (cols + 1)`. Each
//! step inserts lines through the best-scoring columns and rows (at most
//! `max(1, (cols + rows)/4)`, each scoring at least half the best), each at the parameter
//! that splits its error in two halves (clamped to `[0.25, 0.75]`, so no sliver patches),
//! with the model's exact insertion ([`GradientMesh::insert_u_line`]). A step whose lines
//! do not raise the PSNR is tried again with its best line alone.
//!
//! **Re-fit.** A warm start at full resolution only: the inserted lines leave the surface
//! unchanged, so a few LM iterations ([`AdaptiveOptions::refit_iterations`]) let the new
//! points move.
//!
//! **Target.** With [`AdaptiveOptions::target_psnr`] a step takes at most
//! `⌈(target − PSNR) / g⌉` lines, `g` the last kept step's gain per line (no overshoot by
//! a step of many lines).
//!
//! **Stop** ([`StopReason`]): the target PSNR on the object is reached; the next step would
//! exceed the point budget; two steps in a row gained less than
//! [`AdaptiveOptions::min_gain`] dB (a step is kept only if it gained at all) and the probe
//! did not pay; or the step limit. The **probe**: a coarse mesh can gain next to nothing from
//! a line, even from a doubled grid, where a finer grid gains much, so before a small-gain
//! stop the grid is doubled (every column and row wide enough, within the budget) up to
//! `PROBE_DOUBLINGS` (3) times, each fitted in full from the last; the first doubling that
//! gained at least `min_gain` per inserted line is kept as the step.

use std::fmt;

use glam::DVec2;
use ogm_raster::{Image, Mask};

use crate::fit::{self, FitOptions, VectorLines};
use crate::metrics::compare_render;
use crate::{GradientMesh, MeshError, MeshObject};

/// Options of the adaptive refinement ([`VectorizeOptions::adaptive`]).
///
/// [`VectorizeOptions::adaptive`]: super::VectorizeOptions::adaptive
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveOptions {
    /// Stop once the PSNR on the object reaches this many dB. Default `None`.
    pub target_psnr: Option<f64>,
    /// Most control points of the mesh. Default `None` (the fit's own limit,
    /// [`FitOptions::max_points`], still holds).
    pub max_points: Option<usize>,
    /// Stop when two steps in a row gain less than this, dB. Default 0.02.
    pub min_gain: f64,
    /// Most insertion steps. Default 100.
    pub max_steps: usize,
    /// LM iterations of each warm re-fit (full resolution only). Default 4.
    pub refit_iterations: usize,
}

impl AdaptiveOptions {
    /// The patch extent, pixels, of the starting grid an adaptive run takes when no grid
    /// is asked for ([`InitOptions::patch_extent`](crate::InitOptions::patch_extent)):
    /// coarse, since the refinement adds lines where they pay (a 600×400 frame starts at
    /// 4×3).
    pub const START_PATCH_EXTENT: f64 = 150.0;

    /// The defaults (each field's doc names its own).
    pub const DEFAULT: Self = Self {
        target_psnr: None,
        max_points: None,
        min_gain: 0.02,
        max_steps: 100,
        refit_iterations: 4,
    };

    /// Checks the fields' ranges.
    ///
    /// # Errors
    /// [`MeshError::InvalidOption`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), MeshError> {
        if let Some(t) = self.target_psnr {
            if !(t.is_finite() && t > 0.0) {
                return Err(MeshError::invalid_option(
                    "adaptive.target_psnr",
                    t,
                    "must be a finite number of dB > 0",
                ));
            }
        }
        if self.max_points.is_some_and(|n| n < 4) {
            return Err(MeshError::invalid_option(
                "adaptive.max_points",
                self.max_points.unwrap_or(0),
                "must be at least 4",
            ));
        }
        if !(self.min_gain.is_finite() && self.min_gain >= 0.0) {
            return Err(MeshError::invalid_option(
                "adaptive.min_gain",
                self.min_gain,
                "must be a finite number of dB >= 0",
            ));
        }
        if self.refit_iterations == 0 || self.refit_iterations > fit::MAX_ITERATIONS {
            return Err(MeshError::invalid_option(
                "adaptive.refit_iterations",
                self.refit_iterations,
                "must be 1 to 1000",
            ));
        }
        Ok(())
    }
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Why the refinement stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The target PSNR was reached.
    TargetReached,
    /// The next step would have exceeded the point budget.
    MaxPoints,
    /// Two steps in a row gained less than the minimum.
    SmallGain,
    /// The step limit was reached.
    MaxSteps,
    /// No patch has a residual worth a line.
    NothingToSplit,
    /// The observer stopped the fit.
    Stopped,
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::TargetReached => "target PSNR reached",
            Self::MaxPoints => "point budget reached",
            Self::SmallGain => "two insertions in a row gained too little",
            Self::MaxSteps => "step limit reached",
            Self::NothingToSplit => "nothing left to split",
            Self::Stopped => "stopped",
        })
    }
}

/// What the refinement did to one object.
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveReport {
    /// The grid before the first insertion, `(cols, rows)`.
    pub start: (usize, usize),
    /// Insertion steps kept.
    pub steps: usize,
    /// Lines inserted, along `u` (new columns) and `v` (new rows).
    pub lines: (usize, usize),
    /// PSNR on the object before the first insertion and at the end, dB.
    pub psnr: (f64, f64),
    /// Why it stopped.
    pub stop: StopReason,
}

/// The object's PSNR on its mask (`None`: the whole canvas) against `image`.
pub(crate) fn object_psnr(
    object: &MeshObject,
    image: &Image,
    mask: Option<&Mask>,
) -> Result<f64, MeshError> {
    let meshes = std::slice::from_ref(&object.mesh);
    Ok(compare_render(meshes, image, mask.map(Mask::data), |_| {})?.psnr)
}

/// Samples per patch side of the residual estimate.
const SAMPLES: usize = 8;

/// Per patch (row-major), the residual `E_p` and its split along `u` and `v` (the error
/// of each sample column and row).
fn residuals(
    mesh: &GradientMesh,
    target: &Image,
    mask: Option<&Mask>,
) -> Vec<(f64, [f64; SAMPLES], [f64; SAMPLES])> {
    let n = SAMPLES;
    let mut s = [0.0f32; 4];
    let c = target.channels().min(4);
    let mut out = Vec::with_capacity(mesh.patch_count());
    for r in 0..mesh.rows() {
        for col in 0..mesh.cols() {
            let (g, k) = (mesh.patch_geometry(col, r), mesh.patch_color(col, r));
            let (mut total, mut by_u, mut by_v) = (0.0, [0.0; SAMPLES], [0.0; SAMPLES]);
            for a in 0..n {
                for b in 0..n {
                    let (u, v) = ((a as f64 + 0.5) / n as f64, (b as f64 + 0.5) / n as f64);
                    let p: DVec2 = g.eval(u, v);
                    // Only the object's pixels count: the PSNR is measured on them.
                    if mask.is_some_and(|m| {
                        !m.get_or_false(p.x.floor() as isize, p.y.floor() as isize)
                    }) {
                        continue;
                    }
                    let area = g.deriv_u(u, v).perp_dot(g.deriv_v(u, v)).abs() / (n * n) as f64;
                    target.sample_bilinear(p.x, p.y, &mut s[..c]);
                    let f = k.eval(u, v);
                    let d = [s[0] as f64 - f.x, s[1] as f64 - f.y, s[2] as f64 - f.z];
                    let e = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) * area;
                    if e.is_finite() {
                        total += e;
                        by_u[a] += e;
                        by_v[b] += e;
                    }
                }
            }
            out.push((total, by_u, by_v));
        }
    }
    out
}

/// The parameter that splits `parts` (errors of equal parameter steps) in two halves.
fn half_split(parts: &[f64]) -> f64 {
    let total: f64 = parts.iter().sum();
    if total <= 0.0 {
        return 0.5;
    }
    let mut acc = 0.0;
    for (k, &e) in parts.iter().enumerate() {
        if acc + e >= total / 2.0 {
            let inside = if e > 0.0 {
                (total / 2.0 - acc) / e
            } else {
                0.5
            };
            return ((k as f64 + inside) / parts.len() as f64).clamp(0.25, 0.75);
        }
        acc += e;
    }
    0.5
}

/// One line to insert: along `u` (a new column) through patch column `index`, or along
/// `v` (a new row), at local parameter `at`.
#[derive(Clone, Copy, Debug)]
struct Cut {
    column: bool,
    index: usize,
    at: f64,
}

/// Most doublings of the grid the small-gain probe tries (`refine`).
const PROBE_DOUBLINGS: usize = 3;

/// A column (row) is cut only if its narrowest patch spans at least this many pixels
/// across it (chord at mid-height): its pieces, at least a quarter each, keep the 2-px
/// minimum patch size, and neighbouring patches' sizes (hence `α`) stay within bounds.
const MIN_CUT_EXTENT: f64 = 8.0;

/// The narrowest patch of each column across `u` and of each row across `v`, pixels.
fn extents(mesh: &GradientMesh) -> (Vec<f64>, Vec<f64>) {
    let (cols, rows) = (mesh.cols(), mesh.rows());
    let (mut across_u, mut across_v) = (vec![f64::INFINITY; cols], vec![f64::INFINITY; rows]);
    for r in 0..rows {
        for c in 0..cols {
            let g = mesh.patch_geometry(c, r);
            let wu = (g.eval(1.0, 0.5) - g.eval(0.0, 0.5)).length();
            let wv = (g.eval(0.5, 1.0) - g.eval(0.5, 0.0)).length();
            across_u[c] = across_u[c].min(wu);
            across_v[r] = across_v[r].min(wv);
        }
    }
    (across_u, across_v)
}

/// The lines of one step (module docs), best first; with `all`, every column and row
/// wide enough to cut (the probe), best first.
fn choose(mesh: &GradientMesh, target: &Image, mask: Option<&Mask>, all: bool) -> Vec<Cut> {
    let (cols, rows) = (mesh.cols(), mesh.rows());
    let res = residuals(mesh, target, mask);
    let (across_u, across_v) = extents(mesh);
    let mut cands: Vec<(f64, Cut)> = Vec::new();
    for c in (0..cols).filter(|&c| across_u[c] >= MIN_CUT_EXTENT) {
        let (mut e, mut parts) = (0.0, [0.0; SAMPLES]);
        for r in 0..rows {
            let p = &res[r * cols + c];
            e += p.0;
            for (a, x) in parts.iter_mut().zip(p.1) {
                *a += x;
            }
        }
        let cut = Cut {
            column: true,
            index: c,
            at: half_split(&parts),
        };
        cands.push((e / (rows + 1) as f64, cut));
    }
    for r in (0..rows).filter(|&r| across_v[r] >= MIN_CUT_EXTENT) {
        let (mut e, mut parts) = (0.0, [0.0; SAMPLES]);
        for c in 0..cols {
            let p = &res[r * cols + c];
            e += p.0;
            for (a, x) in parts.iter_mut().zip(p.2) {
                *a += x;
            }
        }
        let cut = Cut {
            column: false,
            index: r,
            at: half_split(&parts),
        };
        cands.push((e / (cols + 1) as f64, cut));
    }
    // Best first; ties in a fixed order (columns, then rows, by index) for determinism.
    cands.sort_by(|a, b| b.0.total_cmp(&a.0));
    let best = cands.first().map_or(0.0, |c| c.0);
    if best.is_nan() || best <= 0.0 {
        return Vec::new();
    }
    if all {
        return cands.into_iter().map(|c| c.1).collect();
    }
    let most = ((cols + rows) / 4).max(1);
    cands
        .into_iter()
        .take_while(|c| c.0 >= 0.5 * best)
        .take(most)
        .map(|c| c.1)
        .collect()
}

/// Inserts `cuts` into `object` (mesh and border parameters). Indices are of the mesh
/// before the step: columns are cut right to left and rows bottom to top so that earlier
/// cuts do not shift later ones.
fn insert(object: &mut MeshObject, cuts: &[Cut]) -> Result<(), MeshError> {
    let mut cols: Vec<Cut> = cuts.iter().copied().filter(|c| c.column).collect();
    let mut rows: Vec<Cut> = cuts.iter().copied().filter(|c| !c.column).collect();
    cols.sort_by_key(|c| std::cmp::Reverse(c.index));
    rows.sort_by_key(|r| std::cmp::Reverse(r.index));
    let between = |k: &mut Vec<f64>, i: usize, s: f64| {
        let t = k[i] + s * (k[i + 1] - k[i]);
        k.insert(i + 1, t);
    };
    for c in cols {
        object.mesh.insert_u_line(c.index, c.at)?;
        between(&mut object.us, c.index, c.at);
        between(&mut object.us_bottom, c.index, c.at);
    }
    for r in rows {
        object.mesh.insert_v_line(r.index, r.at)?;
        between(&mut object.vs, r.index, r.at);
        between(&mut object.vs_right, r.index, r.at);
    }
    Ok(())
}

/// Refines a fitted `object` (module docs): `target` is what the fit fits (the foreground
/// estimate on masked objects), `image` and `mask` what the PSNR is measured on. Returns
/// the refined object and what was done. `stop()` is asked before every step.
#[allow(clippy::too_many_arguments)]
pub(crate) fn refine(
    mut object: MeshObject,
    image: &Image,
    target: &Image,
    mask: Option<&Mask>,
    lines: &VectorLines,
    fit_options: &FitOptions,
    options: &AdaptiveOptions,
    mut on_step: impl FnMut(usize, usize, f64) -> std::ops::ControlFlow<()>,
) -> Result<(MeshObject, AdaptiveReport), MeshError> {
    let first = object_psnr(&object, image, mask)?;
    let start = (object.mesh.cols(), object.mesh.rows());
    let mut psnr = first;
    let (mut steps, mut added, mut small) = (0, (0, 0), 0);
    // dB per line of the last kept step: how many lines a target still needs.
    let mut rate: Option<f64> = None;
    let refit = FitOptions {
        iterations: options.refit_iterations,
        levels: Some(1),
        ..*fit_options
    };
    let budget = options
        .max_points
        .unwrap_or(usize::MAX)
        .min(fit_options.max_points);
    // Keep a step within the point budget: drop its weakest lines.
    let within_budget = |mesh: &GradientMesh, cuts: &mut Vec<Cut>| {
        let points_after = |cuts: &[Cut]| {
            let nc = cuts.iter().filter(|c| c.column).count();
            let nr = cuts.len() - nc;
            (mesh.cols() + 1 + nc) * (mesh.rows() + 1 + nr)
        };
        while !cuts.is_empty() && points_after(cuts) > budget {
            cuts.pop();
        }
    };
    let attempt = |object: &MeshObject, cuts: &[Cut]| -> Result<(MeshObject, f64), MeshError> {
        let mut next = object.clone();
        insert(&mut next, cuts)?;
        let (fitted, _) = fit::fit_with_lines(&next, target, None, lines, &refit, |_| {
            std::ops::ControlFlow::Continue(())
        })?;
        let p = object_psnr(&fitted, image, mask)?;
        Ok((fitted, p))
    };
    let stop = loop {
        if options.target_psnr.is_some_and(|t| psnr >= t) {
            break StopReason::TargetReached;
        }
        if steps >= options.max_steps {
            break StopReason::MaxSteps;
        }
        let mut cuts = choose(&object.mesh, target, mask, false);
        // Near a target, no more lines than the last step's gain per line says it needs
        // (a step of many lines would overshoot it by many points).
        if let (Some(t), Some(r)) = (options.target_psnr, rate) {
            let need = ((t - psnr) / r).ceil().max(1.0);
            if need < cuts.len() as f64 {
                cuts.truncate(need as usize);
            }
        }
        within_budget(&object.mesh, &mut cuts);
        if cuts.is_empty() {
            break if choose(&object.mesh, target, mask, false).is_empty() {
                StopReason::NothingToSplit
            } else {
                StopReason::MaxPoints
            };
        }
        let (mut fitted, mut p) = attempt(&object, &cuts)?;
        if p <= psnr && cuts.len() > 1 {
            // Several lines at once did not pay: the best one alone may.
            cuts.truncate(1);
            (fitted, p) = attempt(&object, &cuts)?;
        }
        let mut gain = p - psnr;
        // Two steps in a row that gain too little end it (one may be a bad cut) -- unless
        // the probe pays: on a coarse mesh single lines, even a doubled grid, can gain
        // little where a finer grid gains much (content the grid cannot resolve yet), so
        // before stopping the grid is doubled (every column and row that can be cut, the
        // best that fit the budget) up to `PROBE_DOUBLINGS` times, each fitted in full
        // from the last; the first whose gain is at least `min_gain` per line it added is
        // kept as this step.
        let small_now = if gain < options.min_gain {
            small + 1
        } else {
            0
        };
        if small_now >= 2 {
            let (mut base, mut total) = (object.clone(), Vec::new());
            for _ in 0..PROBE_DOUBLINGS {
                let mut probe = choose(&base.mesh, target, mask, true);
                within_budget(&base.mesh, &mut probe);
                if probe.is_empty() {
                    break;
                }
                insert(&mut base, &probe)?;
                total.extend(probe);
                let (f, _) = fit::fit_with_lines(&base, target, None, lines, fit_options, |_| {
                    std::ops::ControlFlow::Continue(())
                })?;
                base = f;
                let q = object_psnr(&base, image, mask)?;
                if q - psnr >= options.min_gain * total.len() as f64 {
                    (fitted, p, gain) = (base, q, q - psnr);
                    cuts = total;
                    break;
                }
            }
        }
        if p > psnr {
            steps += 1;
            let nc = cuts.iter().filter(|c| c.column).count();
            added = (added.0 + nc, added.1 + cuts.len() - nc);
            object = fitted;
            rate = Some(gain / cuts.len() as f64);
        }
        psnr = psnr.max(p);
        if on_step(steps, object.mesh.points().len(), psnr).is_break() {
            break StopReason::Stopped;
        }
        small = if gain < options.min_gain {
            small + 1
        } else {
            0
        };
        if small >= 2 {
            break StopReason::SmallGain;
        }
    };
    // A last fit of the refined grid, coarse to fine like the first: the warm re-fits
    // only let the new points settle locally.
    if steps > 0 && stop != StopReason::Stopped {
        let (fitted, _) = fit::fit_with_lines(&object, target, None, lines, fit_options, |_| {
            std::ops::ControlFlow::Continue(())
        })?;
        let p = object_psnr(&fitted, image, mask)?;
        if p > psnr {
            object = fitted;
            psnr = p;
        }
    }
    Ok((
        object,
        AdaptiveReport {
            start,
            steps,
            lines: added,
            psnr: (first, psnr),
            stop,
        },
    ))
}
