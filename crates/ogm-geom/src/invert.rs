//! Point inversion: the `(u, v) ∈ [0, 1]²` at which a [`Surface`] reaches a given point
//! (paper Sec. 4.3: a user's click on the Coons patch is mapped to mesh parameters).
//!
//! Method: the square is cut into `grid × grid` cells sampled at 3 × 3 points; a cell whose
//! sample box, widened by its sag (a sampled midpoint's distance from its chord) plus the
//! tolerance, holds the target seeds a Newton iteration at its centre,
//!
//! ```text
//! J(u, v)·δ = −(S(u, v) − target),   J = [∂S/∂u  ∂S/∂v]   (2×2),
//! (u, v) ← clamp_{[0,1]²}((u, v) + λ·δ),
//! ```
//!
//! with backtracking on `λ ∈ {1, ½, ¼, …}` so that `|S − target|` decreases, and a
//! Levenberg–Marquardt step `(JᵀJ + μI)·δ = −Jᵀ(S − target)` where `J` is (nearly) singular
//! (Nocedal & Wright, *Numerical Optimization*, ch. 10–11). Unless Newton lands inside a
//! cell that does not fold, the cell is split into quarters, searched alike, down to three
//! levels. A run succeeds when `|S(u, v) − target| ≤ tolerance`; because iterates are
//! clamped to the square, a target just outside the border (within the tolerance) is
//! accepted at the border.
//!
//! **Folds.** Where a patch folds over itself several `(u, v)` reach the target; the one
//! returned has the largest `v`, then the largest `u` — the order in which PDF shading types
//! 6/7 paint a patch (ISO 32000-1, 8.7.4.5.7), so it is the parameter whose colour a PDF
//! viewer shows there. The search samples the surface, so on wildly folded patches it can
//! miss the last solution near the border (see `docs/geom.md`, known limitation).

use glam::DVec2;

use crate::{GeomError, Surface};

/// Options of point inversion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InvertOptions {
    /// Accept `(u, v)` when `|S(u, v) − target| ≤ tolerance`, in the surface's units (pixels
    /// for a patch in image space). The tolerance actually used is at least `64·ε` times the
    /// surface's extent, so it is always reachable in floating point. Default `1e-9`.
    pub tolerance: f64,
    /// Newton iterations allowed per seed. Default 50.
    pub max_iterations: usize,
    /// The seeding grid has `grid × grid` cells. More cells cost more set-up but find the
    /// solutions of strongly curved or folded patches more reliably. Default 8.
    pub grid: usize,
}

impl Default for InvertOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-9,
            max_iterations: 50,
            grid: 8,
        }
    }
}

/// A seeding cell `[u0, u0 + h] × [v0, v0 + h]`: its 3 × 3 samples (corners, edge
/// midpoints, centre; `s[3b + a]` at `(u0 + a·h/2, v0 + b·h/2)`) and the samples' bounding
/// box widened by the margin (largest sag plus the tolerance).
#[derive(Clone, Debug)]
struct Cell {
    u0: f64,
    v0: f64,
    h: f64,
    s: [DVec2; 9],
    lo: DVec2,
    hi: DVec2,
}

/// Deepest subdivision level below the seeding grid (cells of `1/(grid·2³)`).
const MAX_DEPTH: usize = 3;

impl Cell {
    fn new(u0: f64, v0: f64, h: f64, s: [DVec2; 9], tolerance: f64) -> Self {
        // Sag: how far a sampled midpoint lies from the midpoint of its chord (edges, the
        // two mid-lines), the size of what the box of samples may miss.
        let mut sag: f64 = 0.0;
        for (a, m, b) in [
            (0, 1, 2),
            (6, 7, 8),
            (0, 3, 6),
            (2, 5, 8),
            (3, 4, 5),
            (1, 4, 7),
        ] {
            sag = sag.max(s[m].distance(s[a].midpoint(s[b])));
        }
        let (mut lo, mut hi) = (s[0], s[0]);
        for p in &s[1..] {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let margin = DVec2::splat(sag + tolerance);
        Self {
            u0,
            v0,
            h,
            s,
            lo: lo - margin,
            hi: hi + margin,
        }
    }

    /// Distance from `p` to the widened box, 0 inside.
    fn box_distance(&self, p: DVec2) -> f64 {
        (self.lo - p).max(p - self.hi).max(DVec2::ZERO).length()
    }

    /// Whether the cell may fold: its four quarter quads (from the 3 × 3 samples) do not all
    /// have the same strict orientation (signed area by the shoelace formula).
    fn may_fold(&self) -> bool {
        let s = &self.s;
        let mut pos = false;
        let mut neg = false;
        for (a, b) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let k = 3 * b + a;
            let area = (s[k + 4] - s[k]).perp_dot(s[k + 3] - s[k + 1]);
            pos |= area > 0.0;
            neg |= area <= 0.0;
        }
        pos && neg
    }

    fn contains_param(&self, u: f64, v: f64) -> bool {
        let slack = 1e-12;
        u >= self.u0 - slack
            && u <= self.u0 + self.h + slack
            && v >= self.v0 - slack
            && v <= self.v0 + self.h + slack
    }
}

/// Point inversion for one surface, with the seeding grid sampled once so that many points
/// can be inverted cheaply. [`invert`] is the one-shot form.
#[derive(Clone, Debug)]
pub struct Inverter<'a, S: Surface + ?Sized> {
    surface: &'a S,
    options: InvertOptions,
    tolerance: f64,
    /// Top-level cells in fold order (larger `v` first, then larger `u`).
    cells: Vec<Cell>,
}

/// How one Newton run ended.
enum Outcome {
    Converged(f64, f64),
    /// The residual cannot be decreased: a local minimum of the distance, `> tolerance`.
    Stalled(f64),
    /// `∂S/∂u = ∂S/∂v = 0`: no direction to move in.
    Singular,
    /// Still decreasing when the iteration limit was hit.
    Exhausted(f64),
}

/// What one inversion has found so far.
struct Search {
    best: Option<(f64, f64)>,
    /// Smallest residual of a stalled Newton run.
    stalled: f64,
    /// Smallest distance to a box that was not entered.
    boxed: f64,
    tried: usize,
    singular: usize,
    exhausted: Option<f64>,
}

impl<'a, S: Surface + ?Sized> Inverter<'a, S> {
    /// Samples `surface` on a `(2·grid + 1)²` lattice and prepares the seeding cells.
    /// Errors on invalid options or a non-finite surface point.
    pub fn new(surface: &'a S, options: &InvertOptions) -> Result<Self, GeomError> {
        let o = *options;
        if !o.tolerance.is_finite() || o.tolerance < 0.0 {
            return Err(GeomError::InvalidOption(
                "inversion tolerance must be finite and ≥ 0",
            ));
        }
        if o.grid == 0 || o.max_iterations == 0 {
            return Err(GeomError::InvalidOption(
                "inversion grid and max_iterations must be ≥ 1",
            ));
        }
        let m = 2 * o.grid + 1;
        let h = 1.0 / (2 * o.grid) as f64;
        let mut lattice = Vec::with_capacity(m * m);
        let (mut lo, mut hi) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
        for b in 0..m {
            for a in 0..m {
                let p = surface.point(a as f64 * h, b as f64 * h);
                if !p.is_finite() {
                    return Err(GeomError::NonFinite("surface point"));
                }
                lo = lo.min(p);
                hi = hi.max(p);
                lattice.push(p);
            }
        }
        let extent = (hi - lo).length();
        let tolerance = o.tolerance.max(64.0 * f64::EPSILON * extent);
        let mut cells = Vec::with_capacity(o.grid * o.grid);
        // Fold order: rows of larger v first, then columns of larger u.
        for j in (0..o.grid).rev() {
            for i in (0..o.grid).rev() {
                let s = std::array::from_fn(|k| lattice[(2 * j + k / 3) * m + 2 * i + k % 3]);
                cells.push(Cell::new(
                    2.0 * h * i as f64,
                    2.0 * h * j as f64,
                    2.0 * h,
                    s,
                    tolerance,
                ));
            }
        }
        Ok(Self {
            surface,
            options: o,
            tolerance,
            cells,
        })
    }

    /// The tolerance in use (the option, raised to `64·ε·extent` if smaller).
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// The `(u, v)` with `S(u, v) = target` (within the tolerance); on a fold, the solution
    /// with the largest `v`, then the largest `u`. Errors: [`GeomError::Outside`] when no
    /// surface point is within the tolerance, [`GeomError::Singular`] for a degenerate
    /// surface, [`GeomError::NoConvergence`] when Newton ran out of iterations.
    pub fn invert(&self, target: DVec2) -> Result<(f64, f64), GeomError> {
        if !target.is_finite() {
            return Err(GeomError::NonFinite("inversion target"));
        }
        let mut search = Search {
            best: None,
            stalled: f64::INFINITY,
            boxed: f64::INFINITY,
            tried: 0,
            singular: 0,
            exhausted: None,
        };
        for cell in &self.cells {
            self.visit(cell, target, 0, &mut search);
        }
        if let Some(b) = search.best {
            return Ok(b);
        }
        if let Some(residual) = search.exhausted {
            return Err(GeomError::NoConvergence {
                iterations: self.options.max_iterations,
                residual,
            });
        }
        if search.tried > 0 && search.singular == search.tried {
            return Err(GeomError::Singular);
        }
        let distance = if search.stalled.is_finite() {
            search.stalled
        } else {
            search.boxed
        };
        Err(GeomError::Outside { distance })
    }

    /// Searches one cell: skip it if it cannot beat the best solution in fold order or its
    /// widened box misses the target; else Newton from its centre, and unless that lands
    /// inside the cell, the same for its four quarters (larger `v`, then `u`, first).
    fn visit(&self, cell: &Cell, target: DVec2, depth: usize, search: &mut Search) {
        if let Some((_, bv)) = search.best {
            if bv > cell.v0 + cell.h {
                return;
            }
        }
        let d = cell.box_distance(target);
        if d > 0.0 {
            search.boxed = search.boxed.min(d);
            return;
        }
        let folds = cell.may_fold();
        let (c, h) = (cell.h * 0.5, cell.h * 0.25);
        let centre = [(cell.u0 + c, cell.v0 + c)];
        // A folded cell at the last level is searched from its quarters' centres as well
        // (larger v first): it may hold two solutions close together.
        let quarters = [(3.0, 3.0), (1.0, 3.0), (3.0, 1.0), (1.0, 1.0)]
            .map(|(a, b)| (cell.u0 + a * h, cell.v0 + b * h));
        let seeds: &[(f64, f64)] = if folds && depth == MAX_DEPTH {
            &quarters
        } else {
            &centre
        };
        let mut inside = false;
        for &seed in seeds {
            search.tried += 1;
            match self.newton(target, seed) {
                Outcome::Converged(u, v) => {
                    if search.best.is_none_or(|(bu, bv)| (v, u) > (bv, bu)) {
                        search.best = Some((u, v));
                    }
                    inside |= cell.contains_param(u, v);
                }
                Outcome::Stalled(r) => search.stalled = search.stalled.min(r),
                Outcome::Singular => search.singular += 1,
                Outcome::Exhausted(r) => {
                    search.exhausted = Some(search.exhausted.map_or(r, |e: f64| e.min(r)));
                }
            }
        }
        // One solution inside a cell that does not fold is the only one there.
        if depth == MAX_DEPTH || (inside && !folds) {
            return;
        }
        // The 5 × 5 samples of the quarters: the cell's 3 × 3 at even positions.
        let q = 0.25 * cell.h;
        let mut g = [DVec2::ZERO; 25];
        for b in 0..5 {
            for a in 0..5 {
                g[5 * b + a] = if a % 2 == 0 && b % 2 == 0 {
                    cell.s[3 * (b / 2) + a / 2]
                } else {
                    self.surface
                        .point(cell.u0 + q * a as f64, cell.v0 + q * b as f64)
                };
            }
        }
        for (ci, cj) in [(1, 1), (0, 1), (1, 0), (0, 0)] {
            let s = std::array::from_fn(|k| g[5 * (2 * cj + k / 3) + 2 * ci + k % 3]);
            let child = Cell::new(
                cell.u0 + 0.5 * cell.h * ci as f64,
                cell.v0 + 0.5 * cell.h * cj as f64,
                0.5 * cell.h,
                s,
                self.tolerance,
            );
            self.visit(&child, target, depth + 1, search);
        }
    }

    /// Newton (with backtracking and clamping) from one seed only, without the fold rule:
    /// the cheap path when a good seed is known (a neighbouring pixel's parameters).
    pub fn invert_from(&self, target: DVec2, seed: (f64, f64)) -> Result<(f64, f64), GeomError> {
        if !target.is_finite() || !seed.0.is_finite() || !seed.1.is_finite() {
            return Err(GeomError::NonFinite("inversion target or seed"));
        }
        let seed = (seed.0.clamp(0.0, 1.0), seed.1.clamp(0.0, 1.0));
        match self.newton(target, seed) {
            Outcome::Converged(u, v) => Ok((u, v)),
            Outcome::Stalled(distance) => Err(GeomError::Outside { distance }),
            Outcome::Singular => Err(GeomError::Singular),
            Outcome::Exhausted(residual) => Err(GeomError::NoConvergence {
                iterations: self.options.max_iterations,
                residual,
            }),
        }
    }

    fn newton(&self, target: DVec2, seed: (f64, f64)) -> Outcome {
        let s = self.surface;
        let (mut u, mut v) = seed;
        let mut r = s.point(u, v) - target;
        let mut rn = r.length();
        for _ in 0..self.options.max_iterations {
            if rn <= self.tolerance {
                return Outcome::Converged(u, v);
            }
            let (ju, jv) = (s.du(u, v), s.dv(u, v));
            let det = ju.perp_dot(jv);
            let scale = ju.length() * jv.length();
            let delta = if det.abs() > 1e-12 * scale && scale > 0.0 {
                // Cramer's rule for J·δ = −r.
                DVec2::new(-r.perp_dot(jv), -ju.perp_dot(r)) / det
            } else {
                // Levenberg–Marquardt: (JᵀJ + μI)·δ = −Jᵀr.
                let (a, b, c) = (ju.dot(ju), ju.dot(jv), jv.dot(jv));
                let trace = a + c;
                if trace.is_nan() || trace <= 0.0 {
                    return Outcome::Singular;
                }
                let mu = 1e-9 * trace;
                let (a, c) = (a + mu, c + mu);
                let g = DVec2::new(-ju.dot(r), -jv.dot(r));
                DVec2::new(c * g.x - b * g.y, a * g.y - b * g.x) / (a * c - b * b)
            };
            if !delta.is_finite() {
                return Outcome::Singular;
            }
            let mut lambda = 1.0;
            let mut accepted = false;
            for _ in 0..40 {
                let nu = (u + lambda * delta.x).clamp(0.0, 1.0);
                let nv = (v + lambda * delta.y).clamp(0.0, 1.0);
                if nu == u && nv == v {
                    break;
                }
                let nr = s.point(nu, nv) - target;
                let nrn = nr.length();
                if nrn < rn {
                    (u, v, r, rn) = (nu, nv, nr, nrn);
                    accepted = true;
                    break;
                }
                lambda *= 0.5;
            }
            if !accepted {
                return if rn <= self.tolerance {
                    Outcome::Converged(u, v)
                } else {
                    Outcome::Stalled(rn)
                };
            }
        }
        if rn <= self.tolerance {
            Outcome::Converged(u, v)
        } else {
            Outcome::Exhausted(rn)
        }
    }
}

/// The `(u, v) ∈ [0, 1]²` with `surface(u, v) = target`; the one-shot form of
/// [`Inverter::invert`] (see the module docs for the method and the fold rule).
pub fn invert<S: Surface + ?Sized>(
    surface: &S,
    target: DVec2,
    options: &InvertOptions,
) -> Result<(f64, f64), GeomError> {
    Inverter::new(surface, options)?.invert(target)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CoonsPatch, Corner, FergusonPatch};

    /// x = u, y(v) = Hermite(0, 1, 1, −5) = v + 6v² − 6v³, which rises to ≈1.595 at
    /// v ≈ 0.741 and falls back to 1: the rows fold over themselves.
    fn folded() -> FergusonPatch<DVec2> {
        let c = |x: f64, y: f64, dvy: f64| Corner {
            p: DVec2::new(x, y),
            du: DVec2::new(1.0, 0.0),
            dv: DVec2::new(0.0, dvy),
            twist: DVec2::ZERO,
        };
        FergusonPatch::new([
            c(0.0, 0.0, 1.0),
            c(1.0, 0.0, 1.0),
            c(0.0, 1.0, -5.0),
            c(1.0, 1.0, -5.0),
        ])
    }

    #[test]
    fn fold_returns_the_largest_v() {
        let p = folded();
        let target = DVec2::new(0.3, 1.2);
        let (u, v) = invert(&p, target, &InvertOptions::default()).unwrap();
        assert!((p.eval(u, v) - target).length() <= 1e-9);
        // The other root of v + 6v² − 6v³ = 1.2 lies below the turning point.
        assert!(v > 0.75, "v = {v}");
        let other = Inverter::new(&p, &InvertOptions::default())
            .unwrap()
            .invert_from(target, (0.3, 0.5))
            .unwrap();
        assert!(other.1 < 0.74 && (p.eval(other.0, other.1) - target).length() <= 1e-9);
    }

    #[test]
    fn outside_and_border() {
        let c = CoonsPatch::rect(0.0, 0.0, 10.0, 5.0);
        let o = InvertOptions::default();
        assert!(matches!(
            invert(&c, DVec2::new(11.0, 2.0), &o),
            Err(GeomError::Outside { .. })
        ));
        assert!(matches!(
            invert(&c, DVec2::new(10.0 + 1e-6, 2.0), &o),
            Err(GeomError::Outside { .. })
        ));
        let (u, v) = invert(&c, DVec2::new(10.0 + 1e-10, 2.0), &o).unwrap();
        assert_eq!(u, 1.0);
        assert!((v - 0.4).abs() < 1e-12);
        assert_eq!(invert(&c, DVec2::new(0.0, 0.0), &o), Ok((0.0, 0.0)));
    }

    /// Regression: a target inside a seeding cell's polygon but outside the curved border
    /// was reported as `Outside { distance: 0 }`.
    #[test]
    fn outside_between_cell_polygon_and_curved_border_has_a_distance() {
        let c = |x: f64, y: f64, dvx: f64| Corner {
            p: DVec2::new(x, y),
            du: DVec2::new(10.0, 0.0),
            dv: DVec2::new(dvx, 10.0),
            twist: DVec2::ZERO,
        };
        // Right side x(v) = 10 − 6v(1 − v): bowed in to x = 8.5 at v = ½.
        let p = FergusonPatch::new([
            c(0.0, 0.0, 0.0),
            c(10.0, 0.0, -6.0),
            c(0.0, 10.0, 0.0),
            c(10.0, 10.0, 6.0),
        ]);
        let v = 0.46875;
        let border = 10.0 - 6.0 * v * (1.0 - v);
        let target = DVec2::new(border + 0.003, p.eval(1.0, v).y);
        match invert(&p, target, &InvertOptions::default()) {
            Err(GeomError::Outside { distance }) => {
                assert!(distance > 1e-3 && distance <= 0.003 + 1e-12, "{distance}")
            }
            other => panic!("expected Outside, got {other:?}"),
        }
        let inside = DVec2::new(border - 0.003, target.y);
        let (u, v) = invert(&p, inside, &InvertOptions::default()).unwrap();
        assert!((p.eval(u, v) - inside).length() <= 1e-9);
    }

    #[test]
    fn degenerate_surface_and_bad_input() {
        let c = CoonsPatch::from_corners([DVec2::ONE; 4]);
        let o = InvertOptions::default();
        match invert(&c, DVec2::new(1.0, 1.0 + 1e-3), &o) {
            Err(GeomError::Outside { distance }) => assert!((distance - 1e-3).abs() < 1e-8),
            other => panic!("expected Outside, got {other:?}"),
        }
        // Every parameter reaches the point; any one of them is a valid answer.
        let (u, v) = invert(&c, DVec2::ONE, &o).unwrap();
        assert!((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v));
        assert!(matches!(
            invert(&c, DVec2::new(f64::NAN, 0.0), &o),
            Err(GeomError::NonFinite(_))
        ));
        let bad = InvertOptions { grid: 0, ..o };
        assert!(matches!(
            invert(&c, DVec2::ONE, &bad),
            Err(GeomError::InvalidOption(_))
        ));
    }
}
