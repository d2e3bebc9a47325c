//! An artwork's refinement to a target or a point budget (`docs/regions.md`, Targets and
//! budgets): the runs of whole artworks ([`refine_artwork`]) and how a budget is shared
//! among the meshes ([`share_budget`], [`share_weights`]).

use ogm_raster::Image;

use super::layers::Layers;
use super::Job;
use crate::pipeline::adaptive::uniform_within;
use crate::pipeline::{AdaptiveOptions, StopReason};
use crate::MeshError;

/// What an artwork's refinement did (`docs/regions.md`, Targets and budgets).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ArtworkRefinement {
    /// Each artwork made, in order: its control points and its PSNR on the photo, dB.
    pub runs: Vec<(usize, f64)>,
    /// The run whose artwork is the result.
    pub chosen: usize,
    /// Why it stopped.
    pub stop: StopReason,
    /// With a size budget ([`vectorize_within_size`](crate::pipeline::vectorize_within_size)):
    /// each artwork's size in the caller's measure, in the order of `runs`; else empty.
    pub sizes: Vec<usize>,
}

/// Most artworks a target's refinement makes (the first included).
const MAX_RUNS: usize = 6;

/// Refines an artwork to an adaptive refinement's target or budget (`docs/regions.md`,
/// Targets and budgets): `first` is the detail's artwork, and `within(n, last, g)` makes
/// the artwork of a budget of `n` points shared by where `last` left its error at a gain
/// of `g` dB per doubling ([`share_weights`]). The budget `B` is the one asked for, or
/// `ceiling` (the fit's limit on one mesh,
/// [`FitOptions::max_points`](crate::fit::FitOptions::max_points)). Without a target, the
/// artwork of `B` is made (1 dB per doubling). With target `T`, budgets grow from the
/// first artwork until one reaches it: the second run doubles the points (or makes `B`
/// if the first exceeds it), later ones aim at `T` along the last two runs' rate of gain
/// per doubling `g`: `n = p·2^((T − q)/g)·1.15`, within `[1.25·p, 4·p]` of the last
/// run's points `p`, and `B`. Stops at the target, at `B`, at [`MAX_RUNS`], after two
/// runs in a row gaining less than [`AdaptiveOptions::min_gain`] over the best, or after a
/// run that adds fewer than 10 % points. An artwork past the target by more than
/// [`OVERSHOOT`] is followed by smaller budgets, `n = p·2^((T − q)/2)·1.15` within
/// `[p/4, 0.8·p]` ([`SHRINK_RATE`]), while they still reach it. Returns, of the artworks
/// within `B`, the one of fewest points that reaches the target, or else the best.
/// `on_run` sees every later run and may stop them (`false`).
pub(super) fn refine_artwork(
    first: Layers,
    options: &AdaptiveOptions,
    ceiling: usize,
    mut within: impl FnMut(usize, &Layers, f64) -> Result<Layers, MeshError>,
    mut on_run: impl FnMut(usize, &Layers) -> bool,
) -> Result<(Layers, ArtworkRefinement), MeshError> {
    let budget = options.max_points.unwrap_or(ceiling);
    let target = options.target_psnr;
    let mut runs = vec![(first.points, first.psnr)];
    // The best artwork within the budget (its PSNR, −∞ if none is), and the last made
    // when it is not the best.
    let within_budget = first.points <= budget;
    let mut best_psnr = if within_budget {
        first.psnr
    } else {
        f64::NEG_INFINITY
    };
    let (mut best, mut latest) = ((first, 0), None::<Layers>);
    let (mut last_n, mut small, mut stopped) = (None, 0, false);
    let stop = loop {
        let &(p, q) = runs.last().expect("a first run");
        let fits = p <= budget;
        let Some(t) = target else {
            if runs.len() > 1 || (fits && p >= budget) {
                break StopReason::MaxPoints;
            }
            let made = within(budget, &best.0, 1.0)?;
            runs.push((made.points, made.psnr));
            let _ = on_run(1, &made);
            if made.psnr > best_psnr || !within_budget {
                (best, best_psnr) = ((made, 1), runs[1].1);
            }
            continue;
        };
        if fits && q >= t {
            break StopReason::TargetReached;
        }
        if runs.len() >= MAX_RUNS {
            break StopReason::MaxSteps;
        }
        let rate = match runs[..] {
            [.., (p0, q0), (p1, q1)] if p1 > p0 => (q1 - q0) / (p1 as f64 / p0 as f64).log2(),
            _ => 0.0,
        };
        let p_f = p as f64;
        let aim = match rate > 0.0 {
            true => p_f * 2f64.powf((t - q) / rate) * 1.15,
            false => 2.0 * p_f,
        };
        let n = match fits {
            true => (aim.clamp(1.25 * p_f, 4.0 * p_f) as usize).min(budget),
            false => budget,
        };
        if fits && n <= p {
            break StopReason::MaxPoints;
        }
        // The same budget as the last run's makes the same artwork.
        if Some(n) == last_n {
            break match n == budget {
                true => StopReason::MaxPoints,
                false => StopReason::NothingToSplit,
            };
        }
        last_n = Some(n);
        // The shares follow the last artwork's errors, at its rate of gain (1 dB per
        // doubling before there are two artworks).
        let last = latest.as_ref().unwrap_or(&best.0);
        let made = within(n, last, if rate > 0.0 { rate } else { 1.0 })?;
        let grew = made.points as f64 >= 1.1 * p_f;
        runs.push((made.points, made.psnr));
        let go_on = on_run(runs.len() - 1, &made);
        stopped = !go_on;
        let gain = made.psnr - best_psnr;
        small = if gain < options.min_gain {
            small + 1
        } else {
            0
        };
        if gain > 0.0 {
            best_psnr = made.psnr;
            best = (made, runs.len() - 1);
            latest = None;
        } else {
            latest = Some(made);
        }
        if !go_on {
            break StopReason::Stopped;
        }
        if runs.last().is_some_and(|r| r.1 >= t) {
            break StopReason::TargetReached;
        }
        if small >= 2 {
            break StopReason::SmallGain;
        }
        if fits && !grew {
            break StopReason::NothingToSplit;
        }
    };
    // A target passed by more than `OVERSHOOT`: budgets shrink from the artwork with the
    // fewest points that reaches it while the next still does.
    if stop == StopReason::TargetReached {
        let t = target.unwrap_or(f64::INFINITY);
        while runs.len() < MAX_RUNS && runs[best.1].1 - t > OVERSHOOT && !stopped {
            let (p, q) = runs[best.1];
            let p_f = p as f64;
            let aim = p_f * 2f64.powf((t - q) / SHRINK_RATE) * 1.15;
            let n = (aim.clamp(0.25 * p_f, 0.8 * p_f) as usize).max(4);
            let made = within(n, &best.0, SHRINK_RATE)?;
            runs.push((made.points, made.psnr));
            stopped = !on_run(runs.len() - 1, &made);
            if !(made.psnr >= t && made.points < p) {
                break;
            }
            best = (made, runs.len() - 1);
        }
    }
    let chosen = best.1;
    let sizes = Vec::new();
    Ok((
        best.0,
        ArtworkRefinement {
            runs,
            chosen,
            stop,
            sizes,
        },
    ))
}

/// An artwork kept within a size budget (`pipeline::size`, whose rules it follows) without
/// making the detail's artwork again for every budget: `first` is the detail's artwork,
/// `within(n)` makes the artwork of a budget of `n` points (shared by where `first` left its
/// error), `size_of` measures an artwork; budgets aim at 97 % of `limit` (lower after
/// runs over it, `size::aim_at`), within `cap` points; a larger artwork within it that draws
/// no better than the best by `min_gain` ends the growth. Returns the artwork of highest
/// PSNR within the limit, or `None` if none is (the
/// refinement then lists them all). `on_run` sees every later run and may stop them.
pub(super) fn size_artwork(
    first: Layers,
    limit: usize,
    cap: Option<usize>,
    min_gain: f64,
    size_of: impl Fn(&Layers) -> usize,
    mut within: impl FnMut(usize) -> Result<Layers, MeshError>,
    mut on_run: impl FnMut(usize, &Layers) -> bool,
) -> Result<(Option<Layers>, ArtworkRefinement), MeshError> {
    use crate::pipeline::size::{aim_at, next_budget, FILLED, MAX_SIZE_RUNS};
    let s0 = size_of(&first);
    let (mut runs, mut sizes) = (vec![(first.points, first.psnr)], vec![s0]);
    let mut budgets = vec![(first.points, s0)];
    let mut best = (s0 <= limit).then_some((first, 0));
    let mut stop = StopReason::MaxPoints;
    while runs.len() < MAX_SIZE_RUNS {
        let &s = sizes.last().expect("a run");
        if s <= limit && s as f64 >= FILLED * limit as f64 {
            break;
        }
        // A run that made what the one before made says the next would too.
        if let [.., a, b] = &runs[..] {
            if a.0 == b.0 && sizes[sizes.len() - 2] == s {
                break;
            }
        }
        let last = budgets.last().expect("a run").0;
        // At most 4× the points a run (`size` module).
        let aim = next_budget(&budgets, aim_at(&budgets, limit)).min(4 * last);
        let n = cap.map_or(aim, |c| aim.min(c)).max(4);
        if budgets.iter().any(|b| b.0 == n) || (s <= limit && n <= last) {
            break;
        }
        let made = within(n)?;
        let size = size_of(&made);
        runs.push((made.points, made.psnr));
        sizes.push(size);
        budgets.push((n, size));
        let go_on = on_run(runs.len() - 1, &made);
        // A larger artwork within the limit that draws no better ends the growth.
        let gained = best
            .as_ref()
            .is_none_or(|b| made.points <= b.0.points || made.psnr >= b.0.psnr + min_gain);
        if size <= limit && best.as_ref().is_none_or(|b| made.psnr > b.0.psnr) {
            best = Some((made, runs.len() - 1));
        }
        if size <= limit && !gained {
            break;
        }
        if !go_on {
            stop = StopReason::Stopped;
            break;
        }
    }
    let chosen = best.as_ref().map_or(0, |b| b.1);
    let refinement = ArtworkRefinement {
        runs,
        chosen,
        stop,
        sizes,
    };
    Ok((best.map(|b| b.0), refinement))
}

/// How far past a target an artwork may be before fewer points are tried, dB.
const OVERSHOOT: f64 = 0.25;

/// The gain per doubling of the points a shrinking budget assumes, dB: the first doubling
/// from the detail's artwork gained 0.7–2.2 dB on the seven sample photos (1.9–2.2 on five).
const SHRINK_RATE: f64 = 2.0;

/// The meshes of an artwork's point budget `n` (`docs/regions.md`, Targets and budgets):
/// each job's initial mesh (the background's first) made the uniform grid of its share
/// `⌊n·w/Σw⌋` of `n` by its weight `w` ([`uniform_within`], at least a patch's 4 points,
/// at most `most`, the fit's limit). The 4-point floor can take the shares past `n`: the
/// layers keep to it (`layer`).
pub(super) fn share_budget(
    n: usize,
    weights: &[f64],
    background: &Job,
    regions: &[Job],
    rgb: &Image,
    min_patch: f64,
    most: usize,
) -> Result<(Job, Vec<Job>), MeshError> {
    debug_assert_eq!(weights.len(), 1 + regions.len());
    let total: f64 = weights.iter().sum();
    let share = |job: &Job, w: f64| -> Result<Job, MeshError> {
        let of = match total > 0.0 {
            true => (n as f64 * w / total).floor() as usize,
            false => n / weights.len(),
        };
        let mut job = job.clone();
        let colors = job.target.as_ref().unwrap_or(rgb);
        let of = of.clamp(4, most);
        job.init.object = uniform_within(&job.init.object, of, colors, min_patch)?;
        Ok(job)
    };
    let regions = (regions.iter().zip(&weights[1..]))
        .map(|(job, &w)| share(job, w))
        .collect::<Result<_, _>>()?;
    Ok((share(background, weights[0])?, regions))
}

/// The weights of a budget's shares (`share_budget`), from where an artwork `made` leaves
/// its error: if mesh `j` with `p_j` points leaves the squared error `D_j` on the pixels it
/// draws on top, and `D_j ∝ p_j^(−β)`, the shares `p_j ∝ (D_j·p_j^β)^(1/(1+β))` give the
/// least `Σ D_j` for the budget (Lagrange: `β·D_j/p_j` equal for all `j`). `β` follows from
/// the PSNR's gain per doubling of the points, `g` dB: `D ∝ 10^(−PSNR/10)` gives
/// `β = g / (10·log₁₀ 2)`, within `[0.1, 1]`. An artwork without error anywhere shares by
/// the `initial` meshes' points.
pub(super) fn share_weights(made: &Layers, initial: &[usize], gain_per_doubling: f64) -> Vec<f64> {
    let beta = (gain_per_doubling / (10.0 * 2f64.log10())).clamp(0.1, 1.0);
    let weights: Vec<f64> = made
        .need
        .iter()
        .map(|&(p, d)| (d * (p as f64).powf(beta)).powf(1.0 / (1.0 + beta)))
        .collect();
    match weights.iter().sum::<f64>() > 0.0 {
        true => weights,
        false => initial.iter().map(|&p| p as f64).collect(),
    }
}
