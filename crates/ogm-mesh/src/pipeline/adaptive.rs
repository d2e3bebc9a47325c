//! Adaptive meshes (`docs/fit.md`, Adaptive meshes): the refinement chooses *where* the
//! mesh lines go — their parameters on the object's initial Coons patch — and every mesh it
//! tries is the initial mesh with those lines, fitted coarse to fine like a uniform one.
//!
//! **Rounds.** Each round measures the error the last fitted mesh leaves where the PSNR
//! counts it (every pixel of the object, uncovered ones included, [`residual::profile`]),
//! binned by the pixels' Coons parameters `(u, v)`; picks the grid of the round's point
//! count whose patches are closest to square ([`knots::grid_for`]); spreads its `u` and `v`
//! lines by equidistribution of the detail density that error shows
//! ([`knots::equidistribute`]: spacing `h ∝ D^{−1/(p+1)}`, `D = e/h^p`, `p = 2`); builds the
//! mesh on the Coons patch with those lines ([`knots::rebuild`]) and fits it in full. A
//! warm start from the last round's fit is not used: it ends in a worse fit than a mesh
//! fitted from its own initial mesh (measured in `docs/fit.md`).
//!
//! **Points per round.** The points double ([`AdaptiveOptions::growth`]). With a point
//! budget and no target, the first round starts at most `PLANNED_ROUNDS` (2) doublings
//! below it and a round that would end past half the budget goes to the budget; with a
//! target PSNR, the rate of the last two rounds says how many points reach it
//! ([`next_points`]). Rounds not expected to be the last are fitted with half the LM
//! iterations: they only say where the next lines go (a best mesh from such a round that
//! does not meet a target gets its full fit at the end).
//!
//! **Stop** ([`StopReason`]): the target PSNR on the object is reached; the budget is
//! reached; two rounds in a row gained less than [`AdaptiveOptions::min_gain`] dB over the
//! best mesh so far; two rounds in a row gained at a rate at which the target needs
//! more than [`REACH_MARGIN`] times the budget asked for, and less than [`SLOW_GAIN`] dB
//! a doubling; no line can be added; or the
//! round limit. The best mesh is returned
//! (a round that did not gain is still the base of the next: a mesh too coarse for the
//! detail can gain nothing from a round where the next gains much), or, unless the target
//! is met, the uniform grid if that is better — the `n × n` grid of even lines with
//! `(n + 1)²` points at most the budget (without `--max-points`, the best mesh's grid with
//! its lines even), fitted in full, beside the last round when a budget ends the run: the
//! refinement never ends below the uniform grid of its budget. A target reached by the last
//! round is also tried at the geometric mean of the last two rounds' points (refined lines
//! and the uniform square grid, side by side), and the fewest points that reach it kept;
//! then at most twice more, between the fewest points known to reach it and the most known
//! to miss it ([`FEWER_STEPS`]).

use std::fmt;

use ogm_raster::{Image, Mask};

use crate::fit::{self, FitOptions, VectorLines};
use crate::metrics::compare_render;
use crate::{MeshError, MeshObject};

mod knots;
mod residual;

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
    /// Stop when two rounds in a row gain less than this over the best mesh, dB.
    /// Default 0.02.
    pub min_gain: f64,
    /// Most rounds (each a full fit). Default 100.
    pub max_steps: usize,
    /// How many times one round multiplies the points, `> 1`. Default 2 (measured against
    /// 4 and 16 in `docs/fit.md`: fewer rounds place the lines from a coarser fit's error).
    pub growth: f64,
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
        growth: 2.0,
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
        if !(self.growth.is_finite() && self.growth > 1.0) {
            return Err(MeshError::invalid_option(
                "adaptive.growth",
                self.growth,
                "must be a finite number > 1",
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
#[non_exhaustive]
pub enum StopReason {
    /// The target PSNR was reached.
    TargetReached,
    /// The point budget was reached.
    MaxPoints,
    /// Two rounds in a row gained less than the minimum.
    SmallGain,
    /// Two rounds in a row measured a rate of gain at which the target needs more than
    /// [`REACH_MARGIN`] times the point budget asked for.
    OutOfReach,
    /// The round limit was reached.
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
            Self::SmallGain => "two rounds in a row gained too little",
            Self::OutOfReach => "the target is out of reach at the rate the rounds gain",
            Self::MaxSteps => "round limit reached",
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
    /// Rounds fitted.
    pub steps: usize,
    /// Lines added, along `u` (columns) and `v` (rows): the end grid less the start.
    pub lines: (usize, usize),
    /// PSNR on the object before the first insertion and at the end, dB.
    pub psnr: (f64, f64),
    /// Why it stopped.
    pub stop: StopReason,
    /// The result is a uniform grid (module docs): without a target reached, the budget's,
    /// which drew the object better than the refined lines; with one, a grid that reaches
    /// it with fewer points.
    pub uniform: bool,
    /// The start had more points than the budget and the result is brought down to it
    /// (then [`AdaptiveReport::lines`] counts no lines added).
    pub reduced: bool,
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

/// Refines a fitted `object` (module docs): `initial` is the initial object it was fitted
/// from (its mesh lines' Coons parameters `initial.us`, `initial.vs` are the first round's
/// `h(t)`); `target` is what the fit fits (the foreground estimate on masked objects),
/// `image` and `mask` what the PSNR is measured on. Returns the best mesh and what was
/// done. `on_step` sees every round and may stop the refinement.
#[allow(clippy::too_many_arguments)]
pub(crate) fn refine(
    mut object: MeshObject,
    initial: &MeshObject,
    image: &Image,
    target: &Image,
    mask: Option<&Mask>,
    lines: &VectorLines,
    fit_options: &FitOptions,
    options: &AdaptiveOptions,
    min_patch: f64,
    mut on_step: impl FnMut(usize, usize, f64) -> std::ops::ControlFlow<()>,
) -> Result<(MeshObject, AdaptiveReport), MeshError> {
    let first = object_psnr(&object, image, mask)?;
    let start = (object.mesh.cols(), object.mesh.rows());
    let (mut ku, mut kv) = (initial.us.clone(), initial.vs.clone());
    // At most the points the object carries with patches of `min_patch` px (a 64×64
    // checkerboard went to 99×99 patches of 0.65 px, 10,000 points, in 31 s).
    let (most_cols, most_rows) = knots::carried(&object.boundary, min_patch);
    let asked = options
        .max_points
        .unwrap_or(usize::MAX)
        .min(fit_options.max_points);
    let budget = asked.min((most_cols + 1) * (most_rows + 1));
    // A start over the budget (a grid asked for, or the background of a photo cut into
    // regions) is no result: the first round makes the budget's grid.
    let over = object.mesh.points().len() > budget;
    // (points, PSNR) of the meshes fitted so far: how fast PSNR grows with points.
    let mut history = vec![(object.mesh.points().len(), first)];
    // Whether each entry of `history` was fitted with the full iterations (the first fit is).
    let mut full = vec![true];
    // The best mesh so far; `object` is the last one fitted, the next round's base.
    let (mut best, mut psnr) = (object.clone(), if over { f64::NEG_INFINITY } else { first });
    // The best mesh's lines, and whether it was fitted in full.
    let (mut best_lines, mut best_full) = ((ku.clone(), kv.clone()), true);
    let (mut steps, mut small, mut far) = (0, 0, 0);
    // The uniform grid of the budget (module docs), and its fit when done beside the last
    // round.
    let square_side = |points: usize| {
        ((points as f64).sqrt().floor() as usize)
            .saturating_sub(1)
            .min(most_cols.min(most_rows))
            .max(1)
    };
    let square = options
        .max_points
        .map(|_| (square_side(budget), square_side(budget)));
    let mut even: Option<Option<MeshObject>> = None;
    let mut uniform_won = false;
    let stop = loop {
        if options.target_psnr.is_some_and(|t| psnr >= t) {
            break StopReason::TargetReached;
        }
        if steps >= options.max_steps {
            break StopReason::MaxSteps;
        }
        let n = object.mesh.points().len();
        let want = match n > budget {
            true => budget,
            false => next_points(n, budget, options.growth, options.target_psnr, &history),
        };
        if want <= n && n <= budget {
            break StopReason::MaxPoints;
        }
        let errors = residual::profile(&object.mesh, &ku, &kv, image, mask)?;
        let (cols, rows) = knots::grid_for(&object.boundary, want);
        let points = (cols + 1) * (rows + 1);
        // The largest grid within the budget: the round that reaches it is the last.
        let top = {
            let (c, r) = knots::grid_for(&object.boundary, budget);
            (c + 1) * (r + 1)
        };
        if points <= n && n <= budget {
            break match n >= top {
                true => StopReason::MaxPoints,
                false => StopReason::NothingToSplit,
            };
        }
        let p = order(&history);
        let nu = knots::equidistribute(&object.boundary, &ku, &errors, true, cols, p);
        let nv = knots::equidistribute(&object.boundary, &kv, &errors, false, rows, p);
        // A round expected to end the refinement is fitted in full; the others, whose fits
        // only say where the next lines go, with half the iterations.
        let last = points >= top
            || options
                .target_psnr
                .is_some_and(|t| predicted(&history, points).is_some_and(|p| p >= t));
        let round_fit = FitOptions {
            iterations: match last {
                true => fit_options.iterations,
                false => fit_options.iterations.div_ceil(2),
            },
            ..*fit_options
        };
        // With a budget and no target, the uniform grid (see below) is fitted beside the
        // last round.
        let fit_round = || fit_lines(&object.boundary, &nu, &nv, target, lines, &round_fit);
        let fitted = if last && options.target_psnr.is_none() {
            let (c, r) = square.unwrap_or((cols, rows));
            let (round, uniform) = rayon::join(fit_round, || {
                fit_lines(
                    &object.boundary,
                    &knots::even(c),
                    &knots::even(r),
                    target,
                    lines,
                    fit_options,
                )
            });
            even = Some(uniform.ok());
            round?
        } else {
            fit_round()?
        };
        let p = object_psnr(&fitted, image, mask)?;
        let gain = p - psnr;
        steps += 1;
        (object, ku, kv) = (fitted, nu, nv);
        history.push((object.mesh.points().len(), p));
        full.push(last);
        if gain > 0.0 {
            (best, psnr) = (object.clone(), p);
            (best_lines, best_full) = ((ku.clone(), kv.clone()), last);
        }
        if on_step(steps, best.mesh.points().len(), psnr).is_break() {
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
        if let Some(t) = options.target_psnr {
            if let Some(need) = points_for(&history, t.max(psnr), psnr) {
                // Against the budget asked for, not the patch size's cap: the first rounds
                // of an object too coarse for its detail gain little (a disk of bumps at
                // 4, 12, 20 points), and the cap of a small object is near.
                // And only while the rounds gain slowly: a target far out of reach from a
                // coarse mesh that still gains fast (80 dB from 20 points at 3 dB a
                // doubling) stopped there, far below what a lower target reached.
                let slow = rate_per_doubling(&history).is_none_or(|r| r < SLOW_GAIN);
                far = match need > REACH_MARGIN * asked as f64 && slow {
                    true => far + 1,
                    false => 0,
                };
            }
            if far >= 2 {
                break StopReason::OutOfReach;
            }
        }
    };
    // A target reached by the last round may be reached with fewer points: between the
    // round before (which missed it) and the last, at their geometric mean, the refined
    // lines and the uniform square grid are fitted in full side by side, and the one of
    // fewer points than the best that reaches the target is kept (apple: 420 points, where
    // the uniform 16×16 reaches the target at 289; `docs/fit.md`); then up to twice more
    // between the fewest points known to reach it and the most known to miss it, while those are
    // `FEWER_GAP` apart (the coffee mask at the uniform 20×20's PSNR: 441 points, then 361
    // and 324). A candidate that fails is none; the observer does not hear of them (the mesh
    // in hand meets the target).
    if let (StopReason::TargetReached, Some(t), [.., (n0, p0), _]) =
        (stop, options.target_psnr, &history[..])
    {
        let errors = (*p0 < t)
            .then(|| residual::profile(&object.mesh, &ku, &kv, image, mask).ok())
            .flatten();
        // The points known to miss the target and to reach it; the first step halves the gap
        // (in `ln points`), the next ones while it is over `FEWER_GAP`. A round before the
        // last fitted with half the iterations does not show that its points miss the target
        // (coffee's 420-point round drew 24.53 dB for a 24.55 dB target, 25.49 in full), so
        // then the gap starts at the round before it.
        let k = history.len() - 2;
        let missed = match (full[k], k.checked_sub(1)) {
            (false, Some(j)) => history[j].0,
            _ => *n0,
        };
        let (mut lo, mut hi) = (missed, best.mesh.points().len());
        for step in 0..FEWER_STEPS {
            let Some(errors) = &errors else { break };
            if step > 0 && (hi as f64) < FEWER_GAP * lo as f64 {
                break;
            }
            let m = ((lo as f64) * (hi as f64)).sqrt().floor() as usize;
            let (cols, rows) = knots::grid_for(&object.boundary, m);
            let side = square_side(m);
            if (cols + 1) * (rows + 1) >= hi {
                break;
            }
            let p = order(&history);
            let nu = knots::equidistribute(&object.boundary, &ku, errors, true, cols, p);
            let nv = knots::equidistribute(&object.boundary, &kv, errors, false, rows, p);
            let refined = || fit_lines(&object.boundary, &nu, &nv, target, lines, fit_options).ok();
            let uniform = || {
                let even = knots::even(side);
                let fits = (side + 1) * (side + 1) < hi;
                fits.then(|| {
                    fit_lines(&object.boundary, &even, &even, target, lines, fit_options).ok()
                })
                .flatten()
            };
            let (refined, uniform) = rayon::join(refined, uniform);
            // In this order, so that of equal points the refined mesh is kept.
            let mut fewest: Option<(MeshObject, f64, bool)> = None;
            for (fitted, is_uniform) in [(refined, false), (uniform, true)] {
                let Some(fitted) = fitted else { continue };
                let Ok(q) = object_psnr(&fitted, image, mask) else {
                    continue;
                };
                let n = fitted.mesh.points().len();
                if q >= t && fewest.as_ref().is_none_or(|f| n < f.0.mesh.points().len()) {
                    fewest = Some((fitted, q, is_uniform));
                }
            }
            match fewest {
                Some((fitted, q, is_uniform)) => {
                    hi = fitted.mesh.points().len();
                    (best, psnr, uniform_won) = (fitted, q, is_uniform);
                }
                None => lo = m,
            }
        }
    }
    // Unless the target is met (or the observer stopped it), the uniform grid — the mesh
    // `--grid` makes: `n × n` with `(n + 1)² ≤` the point budget with `--max-points`, else
    // the best mesh's grid (the last round's, when fitted beside it; the budget's while the
    // best is a start over it) with its lines even — is also fitted in full and the better
    // kept, so the refinement never ends below it (on the fixtures at 169 and 289 points it
    // did, by up to 0.65 dB: `docs/fit.md`). A best mesh from a round fitted with half the
    // iterations gets its full fit beside it. A uniform grid that cannot be fitted is no
    // candidate.
    if !matches!(stop, StopReason::Stopped | StopReason::TargetReached) {
        let best_over = best.mesh.points().len() > budget;
        let grid = square.unwrap_or_else(|| match best_over {
            true => knots::grid_for(&best.boundary, budget),
            false => (best.mesh.cols(), best.mesh.rows()),
        });
        let refit = || -> Result<Option<MeshObject>, MeshError> {
            if best_full {
                return Ok(None);
            }
            let (ku, kv) = &best_lines;
            fit_lines(&best.boundary, ku, kv, target, lines, fit_options).map(Some)
        };
        // The last round's, if tried beside it.
        let uniform = || -> Result<Option<MeshObject>, MeshError> {
            if let Some(tried) = even.take() {
                return Ok(tried);
            }
            let (ku, kv) = &best_lines;
            if square.is_none() && !best_over && knots::is_even(ku) && knots::is_even(kv) {
                return Ok(None);
            }
            let (eu, ev) = (knots::even(grid.0), knots::even(grid.1));
            Ok(fit_lines(&best.boundary, &eu, &ev, target, lines, fit_options).ok())
        };
        let (refit, uniform) = rayon::join(refit, uniform);
        // In this order, so that of equal PSNRs the refined mesh is kept.
        for (fitted, is_uniform) in [(refit?, false), (uniform?, true)] {
            let Some(fitted) = fitted else { continue };
            let p = object_psnr(&fitted, image, mask)?;
            if p > psnr {
                (best, psnr, uniform_won) = (fitted, p, is_uniform);
            }
        }
    }
    // No mesh within the budget could be fitted: the start is what there is.
    if psnr == f64::NEG_INFINITY {
        psnr = first;
    }
    let (cols, rows) = (best.mesh.cols(), best.mesh.rows());
    let reduced = over && best.mesh.points().len() <= budget;
    Ok((
        best,
        AdaptiveReport {
            start,
            steps,
            lines: (cols.saturating_sub(start.0), rows.saturating_sub(start.1)),
            psnr: (first, psnr),
            stop,
            uniform: uniform_won,
            reduced,
        },
    ))
}

/// The mesh with lines at `ku`, `kv` on `boundary` ([`knots::rebuild`]), fitted coarse to
/// fine with `options` (with [`knots::even`] lines: the uniform grid, as `--grid` makes it).
fn fit_lines(
    boundary: &ogm_geom::CoonsPatch,
    ku: &[f64],
    kv: &[f64],
    target: &Image,
    lines: &VectorLines,
    options: &FitOptions,
) -> Result<MeshObject, MeshError> {
    let fresh = knots::rebuild(boundary, ku, kv, target)?;
    let (fitted, _) = fit::fit_with_lines(&fresh, target, None, lines, options, |_| {
        std::ops::ControlFlow::Continue(())
    })?;
    Ok(fitted)
}

/// The uniform grid of at most `points` control points on `initial`'s Coons patch, patches
/// closest to square ([`knots::grid_for`]) and at least `min_patch` px
/// ([`knots::carried`]), coloured from `target`: the mesh a point budget gives an object
/// without a refinement (`pipeline::regions`, a budget's shares).
pub(crate) fn uniform_within(
    initial: &MeshObject,
    points: usize,
    target: &Image,
    min_patch: f64,
) -> Result<MeshObject, MeshError> {
    let (cols, rows) = knots::grid_for(&initial.boundary, points);
    let (most_cols, most_rows) = knots::carried(&initial.boundary, min_patch);
    let (cols, rows) = (cols.min(most_cols), rows.min(most_rows));
    knots::rebuild(
        &initial.boundary,
        &knots::even(cols),
        &knots::even(rows),
        target,
    )
}

/// Most in-between fits (each a refined and a uniform mesh side by side) between the last
/// round, which reached a target, and the round before, which missed it: each at the
/// geometric mean of the fewest points known to reach the target and the most known to
/// miss it (`docs/fit.md`, Fewer points for a target). Measured on the fixtures' five
/// target rows (`cargo xtask rd-report`): one step (session 14's rule) coffee 420 / 506
/// points at the uniform 20×20's / 32×32's PSNR, three 324 / 420, the other rows the same;
/// a target run takes up to 1.9× the time.
const FEWER_STEPS: usize = 3;

/// The ratio of those two point counts under which no further in-between fit is made.
const FEWER_GAP: f64 = 1.15;

/// The order `p` of the error model `e ∝ h^p` of the equidistribution
/// ([`knots::equidistribute`]). Measured on the fixtures against `p = 4` (flatter) and the
/// greedy line-by-line splits tried before it (`docs/fit.md`).
const ORDER: f64 = 2.0;

/// With a point budget, the most doublings below it that the first round starts at: the
/// rounds' fits cost about the same each at any mesh size (the data term samples the
/// object's pixels), so the ones far below the budget are skipped.
const PLANNED_ROUNDS: u32 = 2;

/// The order `p` of the error model `MSE ∝ h^p` for [`knots::equidistribute`], as the
/// rounds measured it: on a grid `h ∝ points^{−1/2}`, so a PSNR that grows by `b` dB per
/// unit of `ln points` (the last two meshes) means `p = 2·b·ln 10 / 10`; kept within
/// `[ORDER_RANGE]`; [`ORDER`] before two meshes were measured.
fn order(history: &[(usize, f64)]) -> f64 {
    let [.., (n0, p0), (n1, p1)] = history else {
        return ORDER;
    };
    let b = (p1 - p0) / (*n1 as f64 / *n0 as f64).ln();
    (2.0 * b * std::f64::consts::LN_10 / 10.0).clamp(ORDER_RANGE.0, ORDER_RANGE.1)
}

/// The range of [`order`].
const ORDER_RANGE: (f64, f64) = (0.5, 4.0);

/// The PSNR at `points` that the last two rounds' rate predicts (`PSNR` linear in
/// `ln points`), if there were two rounds and PSNR grew.
fn predicted(history: &[(usize, f64)], points: usize) -> Option<f64> {
    let [.., (n0, p0), (n1, p1)] = history else {
        return None;
    };
    let b = (p1 - p0) / (*n1 as f64 / *n0 as f64).ln();
    (history.len() > 2 && b > 0.0).then(|| p1 + b * (points as f64 / *n1 as f64).ln())
}

/// How many times the point budget asked for (`--max-points`, else the fit's limit; not the
/// patch-size cap) the target may need, at the rounds' rate, before the refinement gives
/// up on it ([`StopReason::OutOfReach`]). PSNR grows about linearly in
/// the log of the points and the rate falls as the mesh gets finer, so the rate of the
/// last two rounds is mostly optimistic; but it is noisy (a round can gain nothing and the
/// next much: the coffee frame at 30 dB went 25.46 → 25.50 → 26.84 dB from 1,120 to 4,480
/// points), hence a margin, and two rounds in a row. Measured: 30 objects of 800–20,000 px
/// on a 1200×900 photo at `--target-psnr 30` took 46,620 points and 129 s, four of them
/// to the 10,201-point limit at about 3 px a point and 0.03–0.1 dB a doubling.
pub const REACH_MARGIN: f64 = 4.0;

/// dB a doubling of the points under which the rounds gain slowly: a target out of reach
/// at the rate they gain ([`REACH_MARGIN`]) ends the refinement only then. Above it a
/// refinement towards a target out of reach goes on as towards one within it (to the
/// budget, or until the gains fall): with `--target-psnr 80` an ellipse of a photo stopped
/// at 20 points and 23.05 dB, where 35 dB gave 31.63 dB and no target 24.35 dB. The mesh
/// grows by about a doubling a round, and half a dB a doubling is a poor rate for its
/// bytes (a JPEG gains 1 dB for 15–25 % more).
pub const SLOW_GAIN: f64 = 0.5;

/// The PSNR gained per doubling of the points between the last round and the one before
/// it with other points; `None` before two rounds.
fn rate_per_doubling(history: &[(usize, f64)]) -> Option<f64> {
    let &(n1, p1) = history.last()?;
    let &(n0, p0) = history[..history.len() - 1]
        .iter()
        .rev()
        .find(|(n, _)| *n != n1)?;
    Some((p1 - p0) / (n1 as f64 / n0 as f64).log2())
}

/// The points that the rate between the last round and the one before it with other
/// points (`PSNR` linear in `ln points`) says reach `target` from `best` (the best PSNR so
/// far) at the last round's points: `n·exp((target − best)/b)`, infinite if the rate is not
/// positive; `None` before two rounds, or if no earlier mesh had other points.
fn points_for(history: &[(usize, f64)], target: f64, best: f64) -> Option<f64> {
    let &(n1, p1) = history.last()?;
    let &(n0, p0) = history[..history.len() - 1]
        .iter()
        .rev()
        .find(|(n, _)| *n != n1)?;
    if history.len() < 3 {
        return None;
    }
    let b = (p1 - p0) / (n1 as f64 / n0 as f64).ln();
    Some(match b > 0.0 {
        true => n1 as f64 * ((target - best) / b).exp(),
        false => f64::INFINITY,
    })
}

/// The points of the next round's mesh, from `n` now (module docs): `n·growth`; without a
/// target, at least `budget / growth^PLANNED_ROUNDS` and the budget itself once `n·growth`
/// would pass half of it. With a target PSNR `t` and two rounds measured, the points their rate says reach
/// it: `n·exp((t − PSNR)/b)·1.1` with `b = ΔPSNR / Δln(points)` (PSNR grows about
/// linearly in the log of the points), kept within `[1.2·n, growth·n]`. At most `budget`.
fn next_points(
    n: usize,
    budget: usize,
    growth: f64,
    target: Option<f64>,
    history: &[(usize, f64)],
) -> usize {
    let nf = n as f64;
    let mut want = nf * growth;
    if let (Some(t), [.., (n0, p0), (n1, p1)]) = (target, history) {
        let b = (p1 - p0) / (*n1 as f64 / *n0 as f64).ln();
        if b > 0.0 && history.len() > 2 {
            want = (nf * ((t - p1) / b).exp() * 1.1).clamp(1.2 * nf, growth * nf);
        }
    }
    if budget < usize::MAX && target.is_none() {
        let b = budget as f64;
        want = want.max(b / growth.powi(PLANNED_ROUNDS as i32));
        if want * 2.0 > b {
            want = b;
        }
    }
    (want.ceil() as usize).min(budget)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_points_for_a_target_follow_the_rate_of_the_last_two_rounds() {
        // 2 dB a doubling: 2 dB more is one doubling more.
        let steady = [(4, 20.0), (8, 22.0), (16, 24.0)];
        let need = points_for(&steady, 26.0, 24.0).unwrap();
        assert!((need - 32.0).abs() < 1e-9, "{need}");
        // 0.1 dB a doubling: 6 dB more is 60 doublings, far past any budget.
        let slow = [(4, 20.0), (8, 23.9), (16, 24.0)];
        assert!(points_for(&slow, 30.0, 24.0).unwrap() > 1e15);
        // A round that did not change the points is passed over for the rate...
        let repeat = [(4, 20.0), (8, 22.0), (8, 22.0)];
        let need = points_for(&repeat, 24.0, 22.0).unwrap();
        assert!((need - 16.0).abs() < 1e-9, "{need}");
        // ... and a round that lost is no rate at all.
        let lost = [(4, 20.0), (8, 22.0), (16, 21.0)];
        assert_eq!(points_for(&lost, 24.0, 22.0), Some(f64::INFINITY));
        // Before two rounds there is no rate.
        assert_eq!(points_for(&[(4, 20.0), (8, 22.0)], 24.0, 22.0), None);
        assert_eq!(points_for(&[(4, 20.0)], 24.0, 20.0), None);
    }
}
