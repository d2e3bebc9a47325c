//! [`VectorLines`]: the user's vector lines as direction fields (paper Sec. 4.2, Eq. 6).
//!
//! Each line (a polyline, or a Bézier spline flattened to one) marks the direction mesh
//! lines of one family (`u` or `v`) should follow near it. Around a line of length `L` the
//! paper's band has width `L/5` and its weight is the Gaussian falloff `w = exp(−d²/2σ²)` of
//! the distance `d` to the line with `σ = (L/5)/3`; the direction is the nearest segment's.
//! ogm keeps the band (`d ≤ R = L/10 = 1.5σ`) and tapers the Gaussian to zero at its edge,
//! `√w = exp(−d²/4σ²)·(1 − d²/R²)`, so that the energy does not jump where a sample
//! leaves a band. Where the bands of several lines of one family overlap, the nearest line
//! counts (the field switches from one line to the other there, and its direction turns
//! at polyline vertices).

use glam::DVec2;
use ogm_geom::BezierSpline;

/// One line: its polyline, band half-width and σ.
#[derive(Clone, Debug, PartialEq)]
struct Line {
    points: Vec<DVec2>,
    /// The band's half-width `R = L/10`: how far from the line the field reaches.
    reach: f64,
    sigma: f64,
}

/// What the field says at a point: `√w`, its gradient `∇√w`, and the unit normal `⊥V` of
/// the line direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FieldSample {
    pub(crate) sqrt_w: f64,
    pub(crate) grad_sqrt_w: DVec2,
    pub(crate) normal: DVec2,
}

/// The vector lines of both families.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VectorLines {
    u: Vec<Line>,
    v: Vec<Line>,
}

impl VectorLines {
    /// No lines (the `E''` term vanishes).
    pub fn none() -> Self {
        Self::default()
    }

    /// Lines from Bézier splines (flattened to 32 points per segment), for the `u` and `v`
    /// families.
    pub fn from_splines(u: &[BezierSpline], v: &[BezierSpline]) -> Self {
        let flat = |s: &BezierSpline| {
            let n = 32 * s.num_segments();
            (0..=n)
                .map(|k| s.eval(k as f64 / n as f64))
                .collect::<Vec<_>>()
        };
        Self::from_polylines(
            &u.iter().map(flat).collect::<Vec<_>>(),
            &v.iter().map(flat).collect::<Vec<_>>(),
        )
    }

    /// Lines from polylines (image coordinates); polylines shorter than 1 px are ignored.
    pub fn from_polylines(u: &[Vec<DVec2>], v: &[Vec<DVec2>]) -> Self {
        let make = |ls: &[Vec<DVec2>]| {
            ls.iter()
                .filter_map(|p| {
                    let len: f64 = p.windows(2).map(|w| (w[1] - w[0]).length()).sum();
                    (len >= 1.0).then(|| Line {
                        points: p.clone(),
                        reach: len / 10.0,
                        sigma: len / 15.0,
                    })
                })
                .collect()
        };
        Self {
            u: make(u),
            v: make(v),
        }
    }

    /// Whether there are no lines at all.
    pub fn is_empty(&self) -> bool {
        self.u.is_empty() && self.v.is_empty()
    }

    /// The `u` (`family = 0`) or `v` (`1`) field at `p`, or `None` outside every band.
    pub(crate) fn sample(&self, family: usize, p: DVec2) -> Option<FieldSample> {
        let lines = if family == 0 { &self.u } else { &self.v };
        let mut best: Option<(f64, DVec2, DVec2, &Line)> = None;
        for line in lines {
            for seg in line.points.windows(2) {
                let (a, b) = (seg[0], seg[1]);
                let ab = b - a;
                let l2 = ab.length_squared();
                if l2 == 0.0 {
                    continue;
                }
                let t = ((p - a).dot(ab) / l2).clamp(0.0, 1.0);
                let c = a + ab * t;
                let d = (p - c).length();
                if d <= line.reach && best.is_none_or(|bst| d < bst.0) {
                    best = Some((d, c, ab / l2.sqrt(), line));
                }
            }
        }
        let (d, c, dir, line) = best?;
        let s2 = line.sigma * line.sigma;
        let r2 = line.reach * line.reach;
        // √w = g·k with g = exp(−d²/4σ²) and the taper k = 1 − d²/R² (0 at the band's
        // edge R); ∇√w = (g'k + gk')·∇d = −g·(d·k/2σ² + 2d/R²)·(p − c)/d.
        let g = (-d * d / (4.0 * s2)).exp();
        let k = 1.0 - d * d / r2;
        let sqrt_w = g * k;
        let grad_sqrt_w = (p - c) * (-g * (k / (2.0 * s2) + 2.0 / r2));
        Some(FieldSample {
            sqrt_w,
            grad_sqrt_w,
            normal: dir.perp(),
        })
    }
}
