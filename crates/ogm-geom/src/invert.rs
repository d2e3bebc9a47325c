//! Point inversion: the `(u, v) ∈ [0, 1]²` at which a [`Surface`] reaches a given point
//! (paper Sec. 4.3: a user's click on the Coons patch is mapped to mesh parameters).
//!
//! Method: the square is cut into `grid × grid` cells; each cell's image is approximated by
//! the polygon through its corners and edge midpoints, widened by the edges' sag (the
//! distance between a sampled midpoint and its chord) plus the tolerance. Every cell whose
//! widened polygon holds the target seeds a Newton iteration at its centre,
//!
//! ```text
//! J(u, v)·δ = −(S(u, v) − target),   J = [∂S/∂u  ∂S/∂v]   (2×2),
//! (u, v) ← clamp_{[0,1]²}((u, v) + λ·δ),
//! ```
//!
//! with backtracking on `λ ∈ {1, ½, ¼, …}` so that `|S − target|` decreases, and a
//! Levenberg–Marquardt step `(JᵀJ + μI)·δ = −Jᵀ(S − target)` where `J` is (nearly) singular
//! (Nocedal & Wright, *Numerical Optimization*, ch. 10–11). A seed succeeds when
//! `|S(u, v) − target| ≤ tolerance`; because iterates are clamped to the square, a target
//! just outside the border (within the tolerance) is accepted at the border.
//!
//! **Folds.** Where a patch folds over itself several `(u, v)` reach the target; the one
//! returned has the largest `v`, then the largest `u` — the order in which PDF shading types
//! 6/7 paint a patch (ISO 32000-1, 8.7.4.5.7), so it is the parameter whose colour a PDF
//! viewer shows there.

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

/// A seeding cell: its polygon (corners and edge midpoints, in order round the cell), a
/// bounding box widened by the margin, and the margin itself.
#[derive(Clone, Debug)]
struct Cell {
    /// Cell column (along `u`) and row (along `v`).
    i: usize,
    j: usize,
    ring: [DVec2; 8],
    lo: DVec2,
    hi: DVec2,
    margin: f64,
}

/// Point inversion for one surface, with the seeding grid sampled once so that many points
/// can be inverted cheaply. [`invert`] is the one-shot form.
#[derive(Clone, Debug)]
pub struct Inverter<'a, S: Surface + ?Sized> {
    surface: &'a S,
    options: InvertOptions,
    tolerance: f64,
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
        let at = |a: usize, b: usize| lattice[b * m + a];
        let mut cells = Vec::with_capacity(o.grid * o.grid);
        for j in 0..o.grid {
            for i in 0..o.grid {
                let (a, b) = (2 * i, 2 * j);
                let ring = [
                    at(a, b),
                    at(a + 1, b),
                    at(a + 2, b),
                    at(a + 2, b + 1),
                    at(a + 2, b + 2),
                    at(a + 1, b + 2),
                    at(a, b + 2),
                    at(a, b + 1),
                ];
                let mut sag: f64 = 0.0;
                for e in 0..4 {
                    let (p, q, r) = (ring[2 * e], ring[2 * e + 1], ring[(2 * e + 2) % 8]);
                    sag = sag.max(q.distance(p.midpoint(r)));
                }
                let margin = sag + tolerance;
                let (mut clo, mut chi) = (ring[0], ring[0]);
                for p in &ring[1..] {
                    clo = clo.min(*p);
                    chi = chi.max(*p);
                }
                cells.push(Cell {
                    i,
                    j,
                    ring,
                    lo: clo - DVec2::splat(margin),
                    hi: chi + DVec2::splat(margin),
                    margin,
                });
            }
        }
        // Fold order: rows of larger v first, then columns of larger u.
        cells.sort_by_key(|c| std::cmp::Reverse((c.j, c.i)));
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
        let n = self.options.grid as f64;
        let mut best: Option<(f64, f64)> = None;
        let mut closest = f64::INFINITY;
        let mut tried = 0usize;
        let (mut singular, mut exhausted) = (0usize, None::<f64>);
        for cell in &self.cells {
            if let Some((_, bv)) = best {
                // Every remaining cell lies in a row at or below this one.
                if bv > (cell.j + 1) as f64 / n {
                    break;
                }
            }
            let d = if target.cmplt(cell.lo).any() || target.cmpgt(cell.hi).any() {
                // Outside the widened box: the distance is at least the box gap.
                (cell.lo - target)
                    .max(target - cell.hi)
                    .max(DVec2::ZERO)
                    .length()
                    + cell.margin
            } else {
                ring_distance(&cell.ring, target)
            };
            if d > cell.margin {
                // A lower estimate of the distance to this cell's image.
                closest = closest.min(d - (cell.margin - self.tolerance));
                continue;
            }
            tried += 1;
            let seed = ((cell.i as f64 + 0.5) / n, (cell.j as f64 + 0.5) / n);
            match self.newton(target, seed) {
                Outcome::Converged(u, v) => {
                    if best.is_none_or(|(bu, bv)| (v, u) > (bv, bu)) {
                        best = Some((u, v));
                    }
                }
                Outcome::Stalled(r) => closest = closest.min(r),
                Outcome::Singular => singular += 1,
                Outcome::Exhausted(r) => {
                    exhausted = Some(exhausted.map_or(r, |e: f64| e.min(r)));
                }
            }
        }
        if let Some(b) = best {
            return Ok(b);
        }
        if let Some(residual) = exhausted {
            return Err(GeomError::NoConvergence {
                iterations: self.options.max_iterations,
                residual,
            });
        }
        if tried > 0 && singular == tried {
            return Err(GeomError::Singular);
        }
        Err(GeomError::Outside { distance: closest })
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

/// The distance from `p` to the closed polygon `ring`, `0` inside it (non-zero winding, so a
/// self-overlapping cell counts as covering its overlap).
fn ring_distance(ring: &[DVec2; 8], p: DVec2) -> f64 {
    let mut winding = 0i32;
    let mut d2 = f64::INFINITY;
    for k in 0..8 {
        let (a, b) = (ring[k], ring[(k + 1) % 8]);
        // Winding number by upward/downward crossings (Sunday's algorithm).
        let side = (b - a).perp_dot(p - a);
        if a.y <= p.y {
            if b.y > p.y && side > 0.0 {
                winding += 1;
            }
        } else if b.y <= p.y && side < 0.0 {
            winding -= 1;
        }
        let ab = b - a;
        let len2 = ab.length_squared();
        let t = if len2 > 0.0 {
            ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        d2 = d2.min((a + ab * t - p).length_squared());
    }
    if winding != 0 {
        0.0
    } else {
        d2.sqrt()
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
            Err(GeomError::Outside { distance }) => assert!((distance - 1e-3).abs() < 1e-12),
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
