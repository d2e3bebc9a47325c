//! [`BezierSpline`]: a chain of cubic Béziers with one parameter over the whole chain.
//!
//! A spline of `n` segments `B_0 … B_{n−1}` (kurbo [`CubicBez`]es, each joined end to start)
//! is parametrised uniformly by segment: `t ∈ [0, 1]`, segment `i` covering
//! `[i/n, (i+1)/n]`,
//!
//! ```text
//! S(t) = B_i(n·t − i),   i = min(⌊n·t⌋, n − 1),
//! S'(t) = n · B_i'(n·t − i).
//! ```
//!
//! The chain is only required to be continuous (C0) at the joins, so `S'` may jump there;
//! at a join the derivative of the segment that *starts* there is returned (at `t = 1`, the
//! last segment's). The paper (Sec. 4.1, 4.3) uses such splines for object boundaries and
//! for the sides of the Coons patch that seeds a mesh.

use kurbo::{CubicBez, ParamCurveArclen, ParamCurveNearest, Point};

use glam::DVec2;

use crate::{from_point, to_point, GeomError};

/// A continuous chain of cubic Bézier segments (at least one), parametrised over `[0, 1]`
/// with segment `i` of `n` covering `[i/n, (i+1)/n]`.
#[derive(Clone, Debug, PartialEq)]
pub struct BezierSpline {
    segments: Vec<CubicBez>,
}

/// Control points of `c` restricted to `[a, b]` and re-parametrised over `[0, 1]`, by
/// blossoming: `(β(a,a,a), β(a,a,b), β(a,b,b), β(b,b,b))`, where the blossom `β(t₁,t₂,t₃)`
/// is de Casteljau's algorithm with parameter `tₖ` at level `k` (exact up to rounding;
/// Ramshaw, "Blossoms are polar forms", 1989).
fn sub_cubic(c: &CubicBez, a: f64, b: f64) -> CubicBez {
    let blossom = |t1: f64, t2: f64, t3: f64| -> Point {
        let q0 = c.p0.lerp(c.p1, t1);
        let q1 = c.p1.lerp(c.p2, t1);
        let q2 = c.p2.lerp(c.p3, t1);
        let r0 = q0.lerp(q1, t2);
        let r1 = q1.lerp(q2, t2);
        r0.lerp(r1, t3)
    };
    let mut out = CubicBez::new(
        blossom(a, a, a),
        blossom(a, a, b),
        blossom(a, b, b),
        blossom(b, b, b),
    );
    // Keep original end points bit-exact where the sub-range reaches them.
    if a == 0.0 {
        out.p0 = c.p0;
    }
    if b == 1.0 {
        out.p3 = c.p3;
    }
    out
}

/// `c` traversed backwards: `B(1 − t)`.
fn reverse_cubic(c: &CubicBez) -> CubicBez {
    CubicBez::new(c.p3, c.p2, c.p1, c.p0)
}

impl BezierSpline {
    /// A spline from its segments. Each segment must start exactly where the previous one
    /// ends (bit-for-bit: shared end points are how chains are built); an empty list or a
    /// gap is an error, and so is a non-finite coordinate.
    pub fn try_new(segments: Vec<CubicBez>) -> Result<Self, GeomError> {
        if segments.is_empty() {
            return Err(GeomError::EmptySpline);
        }
        for c in &segments {
            if ![c.p0, c.p1, c.p2, c.p3].iter().all(|p| p.is_finite()) {
                return Err(GeomError::NonFinite("spline control point"));
            }
        }
        for (index, w) in segments.windows(2).enumerate() {
            if w[0].p3 != w[1].p0 {
                return Err(GeomError::SplineGap {
                    index: index + 1,
                    gap: w[0].p3.distance(w[1].p0),
                });
            }
        }
        Ok(Self { segments })
    }

    /// The one-segment spline of a single cubic.
    pub fn from_cubic(c: CubicBez) -> Self {
        Self { segments: vec![c] }
    }

    /// The straight segment from `a` to `b`, with handles at thirds so that the
    /// parametrisation is affine: `S(t) = (1 − t)·a + t·b`.
    pub fn line(a: DVec2, b: DVec2) -> Self {
        Self::from_cubic(CubicBez::new(
            to_point(a),
            to_point(a.lerp(b, 1.0 / 3.0)),
            to_point(a.lerp(b, 2.0 / 3.0)),
            to_point(b),
        ))
    }

    /// The segments, in order.
    pub fn segments(&self) -> &[CubicBez] {
        &self.segments
    }

    /// The number of segments `n`.
    pub fn num_segments(&self) -> usize {
        self.segments.len()
    }

    /// `S(0)`.
    pub fn start(&self) -> DVec2 {
        from_point(self.segments[0].p0)
    }

    /// `S(1)`.
    pub fn end(&self) -> DVec2 {
        from_point(self.segments[self.segments.len() - 1].p3)
    }

    /// The segment holding `t` and the local parameter in it; at a join, the segment that
    /// starts there (`t` is clamped to `[0, 1]`).
    fn locate(&self, t: f64) -> (usize, f64) {
        let n = self.segments.len();
        let s = t.clamp(0.0, 1.0) * n as f64;
        // `s ≥ 0` (or NaN, which casts to 0), so truncation is the floor, without the libm
        // call `f64::floor` is on baseline x86-64 (this runs per point of every side fit).
        let i = (s as usize).min(n - 1);
        (i, (s - i as f64).clamp(0.0, 1.0))
    }

    /// The segment holding `t` and the local parameter in it; at a join, the segment that
    /// ends there (used for the end of a sub-range).
    fn locate_end(&self, t: f64) -> (usize, f64) {
        let n = self.segments.len();
        let s = t.clamp(0.0, 1.0) * n as f64;
        let i = (s.ceil() as usize).clamp(1, n) - 1;
        (i, (s - i as f64).clamp(0.0, 1.0))
    }

    /// `S(t)` (`t` clamped to `[0, 1]`).
    pub fn eval(&self, t: f64) -> DVec2 {
        let (i, s) = self.locate(t);
        from_point(kurbo::ParamCurve::eval(&self.segments[i], s))
    }

    /// `S'(t) = n·B_i'(n·t − i)`, the derivative with respect to the chain parameter.
    pub fn deriv(&self, t: f64) -> DVec2 {
        let (i, s) = self.locate(t);
        let c = &self.segments[i];
        // B'(s) = 3[(1−s)²(p1−p0) + 2s(1−s)(p2−p1) + s²(p3−p2)]
        let (d0, d1, d2) = (c.p1 - c.p0, c.p2 - c.p1, c.p3 - c.p2);
        let r = 1.0 - s;
        let d = d0 * (r * r) + d1 * (2.0 * s * r) + d2 * (s * s);
        crate::from_vec2(d) * (3.0 * self.segments.len() as f64)
    }

    /// `S''(t) = n²·B_i''(n·t − i)`, with `B''(s) = 6[(1−s)(p2 − 2p1 + p0) + s(p3 − 2p2 + p1)]`.
    pub fn deriv2(&self, t: f64) -> DVec2 {
        let (i, s) = self.locate(t);
        let c = &self.segments[i];
        let a = (c.p2 - c.p1) - (c.p1 - c.p0);
        let b = (c.p3 - c.p2) - (c.p2 - c.p1);
        let n = self.segments.len() as f64;
        crate::from_vec2(a * (1.0 - s) + b * s) * (6.0 * n * n)
    }

    /// `(S(t), S'(t), S''(t))` with one segment lookup: [`Self::eval`], [`Self::deriv`] and
    /// [`Self::deriv2`] bit for bit, for Newton steps on the parameter.
    pub fn eval_derivs(&self, t: f64) -> (DVec2, DVec2, DVec2) {
        let (i, s) = self.locate(t);
        let c = &self.segments[i];
        let n = self.segments.len() as f64;
        let p = from_point(kurbo::ParamCurve::eval(c, s));
        let (d0, d1, d2) = (c.p1 - c.p0, c.p2 - c.p1, c.p3 - c.p2);
        let r = 1.0 - s;
        let d = d0 * (r * r) + d1 * (2.0 * s * r) + d2 * (s * s);
        let a = (c.p2 - c.p1) - (c.p1 - c.p0);
        let b = (c.p3 - c.p2) - (c.p2 - c.p1);
        (
            p,
            crate::from_vec2(d) * (3.0 * n),
            crate::from_vec2(a * (1.0 - s) + b * s) * (6.0 * n * n),
        )
    }

    /// The point of the spline nearest to `p`: `(t, distance)`. Each segment is searched by
    /// kurbo's [`ParamCurveNearest`] (roots of the quintic `(B(s) − p)·B'(s)`, to
    /// `accuracy`); on a tie the smallest `t` wins.
    pub fn nearest(&self, p: DVec2, accuracy: f64) -> (f64, f64) {
        let n = self.segments.len() as f64;
        let q = to_point(p);
        let mut best = (0.0, f64::INFINITY);
        for (i, c) in self.segments.iter().enumerate() {
            let near = c.nearest(q, accuracy);
            if near.distance_sq < best.1 {
                best = ((i as f64 + near.t) / n, near.distance_sq);
            }
        }
        (best.0, best.1.sqrt())
    }

    /// The arc length `∫₀¹ |S'(t)| dt`, the sum of the segments' lengths, each by kurbo's
    /// adaptive Gauss–Legendre quadrature to `accuracy / n`. A segment whose control polygon
    /// is shorter than that (a point, or nearly) counts as the mean of its chord and polygon
    /// lengths, which bracket its arc length (and kurbo's quadrature divides by zero there).
    pub fn arc_length(&self, accuracy: f64) -> f64 {
        let acc = accuracy / self.segments.len() as f64;
        self.segments
            .iter()
            .map(|c| {
                let poly = c.p0.distance(c.p1) + c.p1.distance(c.p2) + c.p2.distance(c.p3);
                if poly <= acc {
                    0.5 * (poly + c.p0.distance(c.p3))
                } else {
                    c.arclen(acc)
                }
            })
            .sum()
    }

    /// The part of the spline over `[t0, t1]` (clamped to `[0, 1]`), as a spline of its own:
    /// the covered segments, the two end ones cut exactly (blossoming). If `t0 > t1` the
    /// part runs backwards (`subsegment(t1, t0).reversed()`); if `t0 == t1` it is one
    /// degenerate segment at `S(t0)`.
    ///
    /// The result traces exactly the points of `S` over the range, but its own parameter is
    /// uniform per *its* segments, so it is an affine re-parametrisation of `S` only when the
    /// range lies within one segment.
    pub fn subsegment(&self, t0: f64, t1: f64) -> Self {
        if t0 > t1 {
            return self.subsegment(t1, t0).reversed();
        }
        let (i0, s0) = self.locate(t0);
        if t0.clamp(0.0, 1.0) == t1.clamp(0.0, 1.0) {
            return Self::from_cubic(sub_cubic(&self.segments[i0], s0, s0));
        }
        let (i1, s1) = self.locate_end(t1);
        let segments = (i0..=i1)
            .map(|i| {
                let a = if i == i0 { s0 } else { 0.0 };
                let b = if i == i1 { s1 } else { 1.0 };
                if a == 0.0 && b == 1.0 {
                    self.segments[i]
                } else {
                    sub_cubic(&self.segments[i], a, b)
                }
            })
            .collect::<Vec<_>>();
        let mut out = Self { segments };
        // Cuts inside a segment reproduce its join points only up to rounding; re-join so
        // the chain stays exactly continuous.
        for k in 1..out.segments.len() {
            out.segments[k].p0 = out.segments[k - 1].p3;
        }
        out
    }

    /// The spline cut at `t` into `S|[0, t]` and `S|[t, 1]` (see [`Self::subsegment`] for
    /// how the halves are parametrised). The left half ends exactly where the right one
    /// starts.
    pub fn split(&self, t: f64) -> (Self, Self) {
        let left = self.subsegment(0.0, t);
        let mut right = self.subsegment(t, 1.0);
        right.segments[0].p0 = left.segments[left.segments.len() - 1].p3;
        (left, right)
    }

    /// The same curve traversed backwards: `S_rev(t) = S(1 − t)`.
    pub fn reversed(&self) -> Self {
        Self {
            segments: self.segments.iter().rev().map(reverse_cubic).collect(),
        }
    }

    /// The spline as a kurbo path (a move-to and one curve-to per segment).
    pub fn to_path(&self) -> kurbo::BezPath {
        let mut path = kurbo::BezPath::new();
        path.move_to(self.segments[0].p0);
        for c in &self.segments {
            path.curve_to(c.p1, c.p2, c.p3);
        }
        path
    }

    /// The same spline with every control point moved by `f` (joins stay joined because a
    /// shared point maps to one image).
    pub fn map_points(&self, mut f: impl FnMut(DVec2) -> DVec2) -> Self {
        let mut g = |p: Point| to_point(f(from_point(p)));
        Self {
            segments: self
                .segments
                .iter()
                .map(|c| CubicBez::new(g(c.p0), g(c.p1), g(c.p2), g(c.p3)))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_segments() -> BezierSpline {
        BezierSpline::try_new(vec![
            CubicBez::new((0.0, 0.0), (1.0, 2.0), (2.0, 2.0), (3.0, 0.0)),
            CubicBez::new((3.0, 0.0), (4.0, -1.0), (5.0, 1.0), (6.0, 0.5)),
        ])
        .unwrap()
    }

    #[test]
    fn rejects_empty_gaps_and_nan() {
        assert_eq!(BezierSpline::try_new(vec![]), Err(GeomError::EmptySpline));
        let a = CubicBez::new((0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0));
        let b = CubicBez::new((3.0, 1.0), (4.0, 0.0), (5.0, 0.0), (6.0, 0.0));
        assert_eq!(
            BezierSpline::try_new(vec![a, b]),
            Err(GeomError::SplineGap { index: 1, gap: 1.0 })
        );
        let nan = CubicBez::new((0.0, 0.0), (f64::NAN, 0.0), (2.0, 0.0), (3.0, 0.0));
        assert!(matches!(
            BezierSpline::try_new(vec![nan]),
            Err(GeomError::NonFinite(_))
        ));
    }

    #[test]
    fn eval_derivs_is_eval_deriv_and_deriv2_bit_for_bit() {
        let s = two_segments();
        for k in 0..=40 {
            // Joins, ends and beyond them (clamped) included.
            let t = -0.1 + 0.03 * k as f64;
            assert_eq!(
                s.eval_derivs(t),
                (s.eval(t), s.deriv(t), s.deriv2(t)),
                "t = {t}"
            );
        }
    }

    #[test]
    fn chain_parameter_maps_segments_uniformly() {
        let s = two_segments();
        assert_eq!(s.eval(0.0), DVec2::new(0.0, 0.0));
        assert_eq!(s.eval(0.5), DVec2::new(3.0, 0.0));
        assert_eq!(s.eval(1.0), DVec2::new(6.0, 0.5));
        // At t = 1/4 we are in the middle of segment 0.
        let mid = from_point(kurbo::ParamCurve::eval(&s.segments()[0], 0.5));
        assert!((s.eval(0.25) - mid).length() < 1e-15);
        // The derivative at the join is the second segment's start tangent, times n = 2.
        assert_eq!(s.deriv(0.5), DVec2::new(3.0, -3.0) * 2.0);
    }

    #[test]
    fn split_at_a_join_keeps_segments() {
        let s = two_segments();
        let (l, r) = s.split(0.5);
        assert_eq!(l.segments(), &s.segments()[..1]);
        assert_eq!(r.segments(), &s.segments()[1..]);
        let (l0, r0) = s.split(0.0);
        assert_eq!(l0.num_segments(), 1);
        assert_eq!(l0.start(), l0.end());
        assert_eq!(&r0, &s);
    }

    #[test]
    fn line_is_affine() {
        let l = BezierSpline::line(DVec2::new(1.0, 2.0), DVec2::new(4.0, -1.0));
        for &t in &[0.1, 0.5, 0.8] {
            let expect = DVec2::new(1.0 + 3.0 * t, 2.0 - 3.0 * t);
            assert!((l.eval(t) - expect).length() < 1e-14);
            assert!((l.deriv(t) - DVec2::new(3.0, -3.0)).length() < 1e-13);
            assert!(l.deriv2(t).length() < 1e-12);
        }
    }
}
