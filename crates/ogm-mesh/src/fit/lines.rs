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
use ogm_geom::{segment_distance, BezierSpline};

/// One line: its polyline, band half-width and σ.
#[derive(Clone, Debug, PartialEq)]
struct Line {
    points: Vec<DVec2>,
    /// The band's half-width `R = L/10`: how far from the line the field reaches.
    reach: f64,
    sigma: f64,
    /// Bounding boxes of runs of [`CHUNK`] segments (points `k·CHUNK ..= (k+1)·CHUNK`),
    /// grown by `reach`: a point outside one is in no band of those segments.
    chunks: Vec<(DVec2, DVec2)>,
}

/// Segments per bounding box of a line.
const CHUNK: usize = 16;

/// Most points a flattened spline keeps; longer ones are simplified (Douglas–Peucker
/// within [`SIMPLIFY_TOLERANCE`]), so a guide path of thousands of segments costs the fit
/// no more than a few hundred.
const MAX_FLAT_POINTS: usize = 1024;

/// Largest distance, in pixels, of a simplified polyline from the flattened spline.
const SIMPLIFY_TOLERANCE: f64 = 0.1;

impl Line {
    fn new(points: Vec<DVec2>, len: f64) -> Self {
        let reach = len / 10.0;
        let chunks = (0..points.len().saturating_sub(1).div_ceil(CHUNK))
            .map(|k| {
                let run = &points[k * CHUNK..((k + 1) * CHUNK + 1).min(points.len())];
                let lo = run.iter().copied().fold(DVec2::INFINITY, DVec2::min);
                let hi = run.iter().copied().fold(DVec2::NEG_INFINITY, DVec2::max);
                (lo - DVec2::splat(reach), hi + DVec2::splat(reach))
            })
            .collect();
        Self {
            points,
            reach,
            sigma: len / 15.0,
            chunks,
        }
    }
}

/// Douglas–Peucker: the points of `p` (kept in order, ends kept) such that every dropped
/// point is within `tol` of the segment that replaces it.
fn simplify(p: &[DVec2], tol: f64) -> Vec<DVec2> {
    if p.len() < 3 {
        return p.to_vec();
    }
    let mut keep = vec![false; p.len()];
    keep[0] = true;
    keep[p.len() - 1] = true;
    let mut stack = vec![(0, p.len() - 1)];
    while let Some((i, j)) = stack.pop() {
        let (mut far, mut at) = (0.0, i);
        for k in i + 1..j {
            let d = segment_distance(p[k], p[i], p[j]);
            if d > far {
                (far, at) = (d, k);
            }
        }
        if far > tol {
            keep[at] = true;
            stack.push((i, at));
            stack.push((at, j));
        }
    }
    p.iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|(q, _)| *q)
        .collect()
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

    /// Lines from Bézier splines (flattened to 32 points per segment; a spline of more
    /// than 1024 such points is simplified to within 0.1 px), for the `u` and `v`
    /// families.
    pub fn from_splines(u: &[BezierSpline], v: &[BezierSpline]) -> Self {
        let flat = |s: &BezierSpline| {
            let n = 32 * s.num_segments();
            let points: Vec<DVec2> = (0..=n).map(|k| s.eval(k as f64 / n as f64)).collect();
            if points.len() > MAX_FLAT_POINTS {
                simplify(&points, SIMPLIFY_TOLERANCE)
            } else {
                points
            }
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
                    (len >= 1.0).then(|| Line::new(p.clone(), len))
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
            let near = |&(lo, hi): &(DVec2, DVec2)| p.cmpge(lo).all() && p.cmple(hi).all();
            let segments = line
                .chunks
                .iter()
                .enumerate()
                .filter(|(_, c)| near(c))
                .flat_map(|(k, _)| {
                    let end = ((k + 1) * CHUNK + 1).min(line.points.len());
                    line.points[k * CHUNK..end].windows(2)
                });
            for seg in segments {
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

#[cfg(test)]
mod tests {
    use kurbo::{CubicBez, Point};

    use super::*;

    /// The field by a scan of every segment, as [`VectorLines::sample`] was before its
    /// bounding boxes.
    fn brute(lines: &VectorLines, p: DVec2) -> Option<(f64, DVec2)> {
        let mut best: Option<(f64, DVec2)> = None;
        for line in &lines.u {
            for seg in line.points.windows(2) {
                let ab = seg[1] - seg[0];
                let l2 = ab.length_squared();
                if l2 == 0.0 {
                    continue;
                }
                let t = ((p - seg[0]).dot(ab) / l2).clamp(0.0, 1.0);
                let d = (p - (seg[0] + ab * t)).length();
                if d <= line.reach && best.is_none_or(|b| d < b.0) {
                    best = Some((d, (ab / l2.sqrt()).perp()));
                }
            }
        }
        best
    }

    #[test]
    fn bounding_boxes_change_no_sample() {
        let wave: Vec<DVec2> = (0..200)
            .map(|k| DVec2::new(k as f64, 40.0 + 25.0 * (k as f64 / 9.0).sin()))
            .collect();
        let ring: Vec<DVec2> = (0..=90)
            .map(|k| {
                let a = k as f64 / 90.0 * std::f64::consts::TAU;
                DVec2::new(100.0 + 30.0 * a.cos(), 50.0 + 30.0 * a.sin())
            })
            .collect();
        let lines = VectorLines::from_polylines(&[wave, ring], &[]);
        let mut checked = 0;
        for j in 0..60 {
            for i in 0..110 {
                let p = DVec2::new(i as f64 * 1.9 - 3.0, j as f64 * 1.7 - 3.0);
                let got = lines.sample(0, p);
                let want = brute(&lines, p);
                assert_eq!(got.is_some(), want.is_some(), "at {p}");
                if let (Some(g), Some(w)) = (got, want) {
                    assert_eq!(g.normal, w.1, "at {p}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 1000, "{checked} points in bands");
    }

    #[test]
    fn long_guide_paths_are_simplified_within_the_tolerance() {
        // A hand-drawn path of 1000 short cubic segments along a gentle arc.
        let pt = |t: f64| Point::new(10.0 + 500.0 * t, 200.0 + 80.0 * (3.0 * t).sin());
        let segments: Vec<CubicBez> = (0..1000)
            .map(|k| {
                let (a, b) = (k as f64 / 1000.0, (k + 1) as f64 / 1000.0);
                CubicBez::new(
                    pt(a),
                    pt((2.0 * a + b) / 3.0),
                    pt((a + 2.0 * b) / 3.0),
                    pt(b),
                )
            })
            .collect();
        let spline = BezierSpline::try_new(segments).unwrap();
        let lines = VectorLines::from_splines(std::slice::from_ref(&spline), &[]);
        let kept = &lines.u[0].points;
        assert!(kept.len() < 400, "{} points kept of 32001", kept.len());
        // Every point of the flattened spline is within the tolerance of the simplified
        // polyline.
        for k in 0..=4000 {
            let q = spline.eval(k as f64 / 4000.0);
            let d = kept
                .windows(2)
                .map(|s| {
                    let ab = s[1] - s[0];
                    let t = ((q - s[0]).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                    (q - (s[0] + ab * t)).length()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(d <= SIMPLIFY_TOLERANCE + 1e-3, "{d} px at {q}");
        }
    }
}
