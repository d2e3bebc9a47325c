//! Least-squares cubic B-spline fitting of one boundary side, with parameter correction,
//! converted to a chain of Bézier segments.

use glam::DVec2;
use kurbo::CubicBez;
use ogm_geom::{to_point, BezierSpline};

use super::SideFit;

/// The knots `0,0,0,0, 1/n, …, (n−1)/n, 1,1,1,1` of the clamped uniform cubic B-spline of
/// `n` spans.
fn knots(n: usize) -> Vec<f64> {
    (0..n + 7)
        .map(|k| ((k as isize - 3).clamp(0, n as isize) as f64) / n as f64)
        .collect()
}

/// The clamped uniform cubic B-spline basis of `n` spans ([`knots`]) as polynomials: on
/// span `i` (`i/n ≤ t ≤ (i+1)/n`) the four functions non-zero there are
/// `N₍ᵢ₊ₖ₎(t) = Σₚ cᵢₖₚ uᵖ` in the local parameter `u = n·t − i`. The coefficients come
/// from the Cox–de Boor recursion ([`basis_recursive`]) carried out on polynomials in `u`
/// (`t = (i + u)/n`, so `t − κ` and `κ − t` are linear in `u` and the recursion's
/// denominators are knot differences), once per span; a point's basis is then four cubics
/// by Horner's rule, without the recursion's six divisions.
struct Basis {
    n: usize,
    spans: Vec<[[f64; 4]; 4]>,
}

impl Basis {
    fn new(n: usize) -> Self {
        let knot = knots(n);
        let nf = n as f64;
        // `p · (a + b·u)` for `p` of degree at most 2.
        let times = |p: [f64; 4], [a, b]: [f64; 2]| {
            [
                a * p[0],
                a * p[1] + b * p[0],
                a * p[2] + b * p[1],
                a * p[3] + b * p[2],
            ]
        };
        let spans = (0..n)
            .map(|i| {
                let span = 3 + i;
                let t0 = i as f64 / nf;
                let (mut left, mut right) = ([[0.0; 2]; 4], [[0.0; 2]; 4]);
                let mut nb = [[0.0; 4]; 4];
                nb[0][0] = 1.0;
                for j in 1..=3 {
                    left[j] = [t0 - knot[span + 1 - j], 1.0 / nf];
                    right[j] = [knot[span + j] - t0, -1.0 / nf];
                    let mut saved = [0.0; 4];
                    for r in 0..j {
                        let den = knot[span + r + 1] - knot[span + 1 - j + r];
                        let temp = nb[r].map(|c| c / den);
                        let next = times(temp, right[r + 1]);
                        nb[r] = std::array::from_fn(|p| saved[p] + next[p]);
                        saved = times(temp, left[j - r]);
                    }
                    nb[j] = saved;
                }
                nb
            })
            .collect();
        Self { n, spans }
    }

    /// The four basis functions non-zero at `t` and the index of the first.
    fn at(&self, t: f64) -> (usize, [f64; 4]) {
        // Truncation of the non-negative `t·n` is its floor (NaN casts to 0), without the
        // libm call of `f64::floor` on baseline x86-64.
        let x = (t * self.n as f64).max(0.0);
        let i = (x as usize).min(self.n - 1);
        let u = x - i as f64;
        let c = &self.spans[i];
        (i, c.map(|p| ((p[3] * u + p[2]) * u + p[1]) * u + p[0]))
    }
}

/// The four cubic B-spline basis functions non-zero at `t` on the clamped uniform knot
/// vector `knot` of `n` spans, and the index of the first, by the Cox–de Boor recursion
/// (Piegl & Tiller, *The NURBS Book*, algorithm A2.2): the reference [`Basis`] is made
/// and tested by.
#[cfg(test)]
fn basis_recursive(knot: &[f64], n: usize, t: f64) -> (usize, [f64; 4]) {
    let span = 3 + ((t * n as f64).max(0.0) as usize).min(n - 1);
    let (mut left, mut right) = ([0.0; 4], [0.0; 4]);
    let mut nb = [0.0; 4];
    nb[0] = 1.0;
    for j in 1..=3 {
        left[j] = t - knot[span + 1 - j];
        right[j] = knot[span + j] - t;
        let mut saved = 0.0;
        for r in 0..j {
            let temp = nb[r] / (right[r + 1] + left[j - r]);
            nb[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        nb[j] = saved;
    }
    (span - 3, nb)
}

/// Solves the symmetric positive definite system `A x = b` (dense Cholesky `A = LLᵀ`), two
/// right-hand sides at once. `a` is row-major `m × m`.
fn solve_spd(a: &mut [f64], m: usize, b: &mut [DVec2]) -> bool {
    for j in 0..m {
        let mut d = a[j * m + j];
        for k in 0..j {
            d -= a[j * m + k] * a[j * m + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j * m + j] = d;
        for i in j + 1..m {
            let mut s = a[i * m + j];
            for k in 0..j {
                s -= a[i * m + k] * a[j * m + k];
            }
            a[i * m + j] = s / d;
        }
    }
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= b[k] * a[i * m + k];
        }
        b[i] = s / a[i * m + i];
    }
    for i in (0..m).rev() {
        let mut s = b[i];
        for k in i + 1..m {
            s -= b[k] * a[k * m + i];
        }
        b[i] = s / a[i * m + i];
    }
    true
}

/// Least-squares clamped uniform cubic B-spline with `n` spans through the end points of
/// `pts` at parameters `ts`: control points `D₀ = p₀`, `D₍ₙ₊₂₎ = pₘ` fixed, the others
/// minimising `Σₖ |Σⱼ Nⱼ(tₖ) Dⱼ − pₖ|² + ε Σⱼ |Δ²Dⱼ|²` (ε tiny, only to keep spans without
/// points determined). Returned as `n` Bézier segments, one per span, each recovered
/// exactly from four samples of its polynomial (`b₁ = (−5v₀ + 18v₁ − 9v₂ + 2v₃)/6`,
/// `b₂ = (2v₀ − 9v₁ + 18v₂ − 5v₃)/6` for `vᵢ` at `i/3`), sharing end points bit-for-bit,
/// so the side is C2 and its parameter is the spline's own.
fn lsq_spline(pts: &[DVec2], ts: &[f64], n: usize) -> Option<BezierSpline> {
    let ncp = n + 3;
    let m = ncp - 2; // unknowns D_1 .. D_{n+1}
    let (p0, pm) = (pts[0], pts[pts.len() - 1]);
    let basis = Basis::new(n);
    let mut a = vec![0.0; m * m];
    let mut rhs = vec![DVec2::ZERO; m];
    for (&p, &t) in pts.iter().zip(ts) {
        let (first, nb) = basis.at(t);
        let mut target = p;
        for (k, &w) in nb.iter().enumerate() {
            let j = first + k;
            if j == 0 {
                target -= p0 * w;
            } else if j == ncp - 1 {
                target -= pm * w;
            }
        }
        for (k1, &w1) in nb.iter().enumerate() {
            let j1 = first + k1;
            if j1 == 0 || j1 == ncp - 1 {
                continue;
            }
            rhs[j1 - 1] += target * w1;
            for (k2, &w2) in nb.iter().enumerate() {
                let j2 = first + k2;
                if j2 == 0 || j2 == ncp - 1 {
                    continue;
                }
                a[(j1 - 1) * m + (j2 - 1)] += w1 * w2;
            }
        }
    }
    // Second-difference regulariser over all control points, fixed ones moved to the rhs.
    let eps = 1e-6;
    for j in 1..ncp - 1 {
        let idx = [j - 1, j, j + 1];
        let c = [1.0, -2.0, 1.0];
        for (k1, &j1) in idx.iter().enumerate() {
            if j1 == 0 || j1 == ncp - 1 {
                continue;
            }
            for (k2, &j2) in idx.iter().enumerate() {
                let w = eps * c[k1] * c[k2];
                if j2 == 0 {
                    rhs[j1 - 1] -= p0 * w;
                } else if j2 == ncp - 1 {
                    rhs[j1 - 1] -= pm * w;
                } else {
                    a[(j1 - 1) * m + (j2 - 1)] += w;
                }
            }
        }
    }
    if !solve_spd(&mut a, m, &mut rhs) {
        return None;
    }
    let mut d = Vec::with_capacity(ncp);
    d.push(p0);
    d.extend_from_slice(&rhs);
    d.push(pm);
    let eval = |t: f64| {
        let (first, nb) = basis.at(t);
        (0..4).map(|k| d[first + k] * nb[k]).sum::<DVec2>()
    };
    let mut joins: Vec<DVec2> = (0..=n).map(|i| eval(i as f64 / n as f64)).collect();
    joins[0] = p0;
    joins[n] = pm;
    let segs = (0..n)
        .map(|i| {
            let (v0, v3) = (joins[i], joins[i + 1]);
            let v1 = eval((i as f64 + 1.0 / 3.0) / n as f64);
            let v2 = eval((i as f64 + 2.0 / 3.0) / n as f64);
            let b1 = (v0 * -5.0 + v1 * 18.0 - v2 * 9.0 + v3 * 2.0) / 6.0;
            let b2 = (v0 * 2.0 - v1 * 9.0 + v2 * 18.0 - v3 * 5.0) / 6.0;
            CubicBez::new(to_point(v0), to_point(b1), to_point(b2), to_point(v3))
        })
        .collect();
    BezierSpline::try_new(segs).ok()
}

/// Newton steps on `|S(t) − p|²` for every interior point (ends stay at 0 and 1), then
/// the residual distances `|S(tₖ) − pₖ|`.
fn reparametrise(spline: &BezierSpline, pts: &[DVec2], ts: &mut [f64]) -> Vec<f64> {
    let last = pts.len() - 1;
    for k in 1..last {
        let mut t = ts[k];
        for _ in 0..2 {
            let (at, d1, d2) = spline.eval_derivs(t);
            let r = at - pts[k];
            let den = d1.length_squared() + r.dot(d2);
            if den > 0.0 {
                t = (t - r.dot(d1) / den).clamp(0.0, 1.0);
            }
        }
        ts[k] = t;
    }
    pts.iter()
        .zip(ts.iter())
        .map(|(&p, &t)| spline.eval(t).distance(p))
        .collect()
}

/// A first fit–reparametrise round whose largest error exceeds this many tolerances ends
/// the rounds of its `n` (see [`fit_side`]).
const HOPELESS: f64 = 3.0;

/// When no segment count meets the tolerance, a count given up is fitted in full only if
/// its first round's largest error is at most this many times the best full fit's (the
/// 99th percentile of the rounds' gain, [`fit_side`]).
const REFIT_GAIN: f64 = 2.2;

/// Fits one side (an open polyline, at least two points) with the fewest segments
/// `n = 1, 2, …, max_segments` whose least-squares C2 cubic spline (`lsq_spline`) keeps
/// every point within `tolerance`, parameters starting from normalised chord length and
/// refined by projection (three fit–reparametrise rounds per `n`, one if the first leaves
/// an error over `HOPELESS` tolerances). Errors are the final point-to-curve residuals.
pub fn fit_side(points: &[DVec2], tolerance: f64, max_segments: usize) -> SideFit {
    let m = points.len();
    if m < 2 || points[0] == points[m - 1] && m < 3 {
        let p = points[0];
        return SideFit {
            spline: BezierSpline::line(p, *points.last().unwrap_or(&p)),
            max_error: 0.0,
            mean_error: 0.0,
        };
    }
    let mut chord = vec![0.0];
    for k in 1..m {
        let d = chord[k - 1] + points[k].distance(points[k - 1]);
        chord.push(d);
    }
    let total = chord[m - 1].max(f64::MIN_POSITIVE);
    let base: Vec<f64> = chord.iter().map(|c| c / total).collect();
    // At least ~3 points per span keep the least-squares problem well posed.
    let cap = max_segments.max(1).min(((m - 1) / 3).max(1));
    // Rounds `from..3` of the fit with `n` segments, continuing from `fit` and the
    // parameters `ts` it left (updated in place); after round 0, none more if it leaves an
    // error over `give_up`.
    let fit_n = |n: usize, ts: &mut [f64], from: usize, give_up: f64, mut fit: Option<SideFit>| {
        for round in from..3 {
            let Some(s) = lsq_spline(points, ts, n) else {
                break;
            };
            let errs = reparametrise(&s, points, ts);
            let max_error = errs.iter().copied().fold(0.0, f64::max);
            let mean_error = errs.iter().sum::<f64>() / m as f64;
            fit = Some(SideFit {
                spline: s,
                max_error,
                mean_error,
            });
            if round == 0 && max_error > give_up {
                break;
            }
        }
        fit
    };
    // A first round over `HOPELESS` tolerances does not come within the tolerance in two
    // more (they lower the largest error by 1.1× in the median and 2.2× at the 99th
    // percentile, measured on the sample photos' sides): the next `n` is tried at a third
    // of the cost. This is a measurement, not a bound: a count given up that two more
    // rounds would have brought within the tolerance is passed over for a larger one. If
    // no `n` meets the tolerance, the counts given up are fitted in full in the order of
    // their first round's error, while that error is at most [`REFIT_GAIN`] times the best
    // full fit's: the best of all is the answer, and the others would have to improve by
    // more than the rounds' 99th percentile to beat it.
    // A count given up keeps its first round and the parameters it left: fitted in full,
    // it goes on from there (the same rounds as from the start, one fewer).
    let mut fits: Vec<Option<SideFit>> = Vec::with_capacity(cap);
    let mut given_up = Vec::new();
    for n in 1..=cap {
        let mut ts = base.clone();
        let fit = fit_n(n, &mut ts, 0, HOPELESS * tolerance, None);
        if let Some(f) = &fit {
            if f.max_error <= tolerance {
                return fit.expect("just matched");
            }
            if f.max_error > HOPELESS * tolerance {
                given_up.push((f.max_error, n - 1, ts));
            }
        }
        fits.push(fit);
    }
    given_up.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut best_full = fits
        .iter()
        .flatten()
        .map(|f| f.max_error)
        .filter(|&e| e <= HOPELESS * tolerance)
        .fold(f64::INFINITY, f64::min);
    let mut met: Option<usize> = None;
    for (first_round, k, mut ts) in given_up {
        if first_round > REFIT_GAIN * best_full {
            break;
        }
        fits[k] = fit_n(k + 1, &mut ts, 1, f64::INFINITY, fits[k].take());
        if let Some(f) = &fits[k] {
            best_full = best_full.min(f.max_error);
            // Never seen, but then the fewest segments within the tolerance win.
            if f.max_error <= tolerance && met.is_none_or(|j| k < j) {
                met = Some(k);
            }
        }
    }
    if let Some(k) = met {
        return fits[k].take().expect("just matched");
    }
    let mut best: Option<SideFit> = None;
    for cand in fits.into_iter().flatten() {
        if best.as_ref().is_none_or(|b| cand.max_error < b.max_error) {
            best = Some(cand);
        }
    }
    best.unwrap_or_else(|| SideFit {
        spline: BezierSpline::line(points[0], points[m - 1]),
        max_error: f64::INFINITY,
        mean_error: f64::INFINITY,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The basis polynomials give the recursion's basis (to rounding) on every span,
    /// and every basis is a partition of unity.
    #[test]
    fn the_basis_polynomials_are_the_recursions_basis() {
        for n in 1..=20 {
            let knot = knots(n);
            let basis = Basis::new(n);
            for k in 0..=997 {
                let t = k as f64 / 997.0;
                let (i, fast) = basis.at(t);
                let (j, slow) = basis_recursive(&knot, n, t);
                assert_eq!(i, j, "n {n} t {t}");
                for (a, b) in fast.iter().zip(&slow) {
                    assert!(
                        (a - b).abs() < 1e-14,
                        "n {n} t {t}: {fast:?} against {slow:?}"
                    );
                }
                assert!((fast.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            }
        }
    }
}
