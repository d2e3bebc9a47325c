//! Shared strategies and comparison helpers for the ogm-geom property tests.

#![allow(dead_code, unreachable_pub)]

use glam::{DVec2, DVec3};
use kurbo::CubicBez;
use ogm_geom::{to_point, BezierSpline, CoonsPatch, Corner, FergusonPatch, Surface};
use proptest::prelude::*;

/// A coordinate in `[-r, r]`.
pub fn coord(r: f64) -> impl Strategy<Value = f64> {
    -r..=r
}

/// A 2-D vector with both coordinates in `[-r, r]`.
pub fn vec2(r: f64) -> impl Strategy<Value = DVec2> {
    (coord(r), coord(r)).prop_map(|(x, y)| DVec2::new(x, y))
}

/// A 3-D vector (a colour or colour derivative) with coordinates in `[-r, r]`.
pub fn vec3(r: f64) -> impl Strategy<Value = DVec3> {
    (coord(r), coord(r), coord(r)).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// A corner with arbitrary value, tangents and twist.
pub fn corner2() -> impl Strategy<Value = Corner<DVec2>> {
    (vec2(10.0), vec2(10.0), vec2(10.0), vec2(10.0)).prop_map(|(p, du, dv, twist)| Corner {
        p,
        du,
        dv,
        twist,
    })
}

/// A colour corner.
pub fn corner3() -> impl Strategy<Value = Corner<DVec3>> {
    (vec3(1.0), vec3(2.0), vec3(2.0), vec3(2.0)).prop_map(|(p, du, dv, twist)| Corner {
        p,
        du,
        dv,
        twist,
    })
}

/// An arbitrary position patch (may fold).
pub fn ferguson() -> impl Strategy<Value = FergusonPatch<DVec2>> {
    prop::array::uniform4(corner2()).prop_map(FergusonPatch::new)
}

/// An arbitrary colour patch.
pub fn ferguson3() -> impl Strategy<Value = FergusonPatch<DVec3>> {
    prop::array::uniform4(corner3()).prop_map(FergusonPatch::new)
}

/// Side length of the base square the non-folding generators perturb.
pub const SIDE: f64 = 10.0;

/// `min det J / SIDE²` over a 21 × 21 grid of the square.
pub fn min_jacobian(s: &impl Surface) -> f64 {
    let mut m = f64::INFINITY;
    for b in 0..=20 {
        for a in 0..=20 {
            let (u, v) = (a as f64 / 20.0, b as f64 / 20.0);
            m = m.min(s.du(u, v).perp_dot(s.dv(u, v)) / (SIDE * SIDE));
        }
    }
    m
}

/// A Ferguson patch near the `SIDE × SIDE` square (corners moved by up to 1.5, tangents off
/// the edge vectors by up to 2.5 per coordinate, twists up to 10), kept only when its
/// Jacobian stays clearly positive on a fine grid: one sheet, no fold.
pub fn non_folding_ferguson() -> impl Strategy<Value = FergusonPatch<DVec2>> {
    prop::array::uniform4((vec2(1.5), vec2(2.5), vec2(2.5), vec2(10.0)))
        .prop_map(|c| {
            let base = [
                DVec2::new(0.0, 0.0),
                DVec2::new(SIDE, 0.0),
                DVec2::new(0.0, SIDE),
                DVec2::new(SIDE, SIDE),
            ];
            FergusonPatch::new(std::array::from_fn(|k| Corner {
                p: base[k] + c[k].0,
                du: DVec2::new(SIDE, 0.0) + c[k].1,
                dv: DVec2::new(0.0, SIDE) + c[k].2,
                twist: c[k].3,
            }))
        })
        .prop_filter("folds", |p| min_jacobian(p) > 0.05)
}

/// A spline through `3n + 1` control points (`n` segments, joins shared exactly).
pub fn spline_from_points(pts: &[DVec2]) -> BezierSpline {
    let segs = pts
        .windows(4)
        .step_by(3)
        .map(|w| {
            CubicBez::new(
                to_point(w[0]),
                to_point(w[1]),
                to_point(w[2]),
                to_point(w[3]),
            )
        })
        .collect();
    BezierSpline::try_new(segs).expect("shared joins")
}

/// An arbitrary spline of 1–4 segments.
pub fn spline() -> impl Strategy<Value = BezierSpline> {
    (1usize..=4)
        .prop_flat_map(|n| prop::collection::vec(vec2(10.0), 3 * n + 1))
        .prop_map(|pts| spline_from_points(&pts))
}

/// A C1 side from `a` to `b`: control points evenly along the chord, moved by `offsets`
/// (the end points stay; the handle after each join mirrors the one before it).
fn wobbly_side(a: DVec2, b: DVec2, offsets: &[DVec2]) -> BezierSpline {
    let m = offsets.len() + 1;
    let pts: Vec<DVec2> = (0..=m)
        .map(|k| {
            let p = a.lerp(b, k as f64 / m as f64);
            if k == 0 || k == m {
                p
            } else {
                p + offsets[k - 1]
            }
        })
        .collect();
    // Make the chain C1: mirror the handle after each join through the join, so that a
    // kink cannot fold the Coons patch into a thin sliver along the join's parameter line.
    let mut pts = pts;
    for j in (3..m).step_by(3) {
        pts[j + 1] = pts[j] * 2.0 - pts[j - 1];
    }
    spline_from_points(&pts)
}

/// A Coons patch on the `SIDE × SIDE` square whose four C1 sides (1–3 segments each) are
/// wobbled by up to 0.8, kept only when it does not fold.
pub fn non_folding_coons() -> impl Strategy<Value = CoonsPatch> {
    let side = || (1usize..=3).prop_flat_map(|n| prop::collection::vec(vec2(0.8), 3 * n - 1));
    (side(), side(), side(), side())
        .prop_map(|(t, r, b, l)| {
            let [p00, p10, p01, p11] = [
                DVec2::new(0.0, 0.0),
                DVec2::new(SIDE, 0.0),
                DVec2::new(0.0, SIDE),
                DVec2::new(SIDE, SIDE),
            ];
            CoonsPatch::try_new(
                wobbly_side(p00, p10, &t),
                wobbly_side(p10, p11, &r),
                wobbly_side(p01, p11, &b),
                wobbly_side(p00, p01, &l),
                0.0,
            )
            .expect("sides meet exactly")
        })
        .prop_filter("folds", |c| min_jacobian(c) > 0.05)
}

/// `|a − b| ≤ tol · max(1, |a|, |b|)`.
pub fn close2(a: DVec2, b: DVec2, tol: f64) -> bool {
    (a - b).length() <= tol * 1f64.max(a.length()).max(b.length())
}

/// `|a − b| ≤ tol · max(1, |a|, |b|)`.
pub fn close3(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).length() <= tol * 1f64.max(a.length()).max(b.length())
}

/// Asserts `close2`, with both values in the message.
#[track_caller]
pub fn assert_close2(a: DVec2, b: DVec2, tol: f64, what: &str) {
    assert!(close2(a, b, tol), "{what}: {a} vs {b} (tol {tol})");
}

/// Asserts `close3`, with both values in the message.
#[track_caller]
pub fn assert_close3(a: DVec3, b: DVec3, tol: f64, what: &str) {
    assert!(close3(a, b, tol), "{what}: {a} vs {b} (tol {tol})");
}

/// Central difference `(f(x + h) − f(x − h)) / 2h`.
pub fn central<T>(f: impl Fn(f64) -> T, x: f64, h: f64) -> T
where
    T: std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    (f(x + h) - f(x - h)) * (0.5 / h)
}

/// Whether `t` is within `eps` of a segment join of a spline with 1–4 segments, where the
/// derivative may jump (`k/n` for `n ≤ 4`).
pub fn near_knot(t: f64, eps: f64) -> bool {
    (1..=4).any(|n| (0..=n).any(|k| (t - k as f64 / n as f64).abs() < eps))
}

/// The boundary of `s` as a closed polygon of `4·per_side` points (`v = 0` side, `u = 1`,
/// `v = 1` backwards, `u = 0` backwards).
pub fn boundary_polygon(s: &impl Surface, per_side: usize) -> Vec<DVec2> {
    let n = per_side as f64;
    let mut out = Vec::with_capacity(4 * per_side);
    out.extend((0..per_side).map(|k| s.point(k as f64 / n, 0.0)));
    out.extend((0..per_side).map(|k| s.point(1.0, k as f64 / n)));
    out.extend((0..per_side).map(|k| s.point(1.0 - k as f64 / n, 1.0)));
    out.extend((0..per_side).map(|k| s.point(0.0, 1.0 - k as f64 / n)));
    out
}

/// `(inside, distance to the boundary)` of `p` for a closed polygon (non-zero winding).
pub fn polygon_inside_distance(poly: &[DVec2], p: DVec2) -> (bool, f64) {
    let mut winding = 0i32;
    let mut d2 = f64::INFINITY;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let side = (b - a).perp_dot(p - a);
        if a.y <= p.y {
            if b.y > p.y && side > 0.0 {
                winding += 1;
            }
        } else if b.y <= p.y && side < 0.0 {
            winding -= 1;
        }
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
        d2 = d2.min((a + ab * t - p).length_squared());
    }
    (winding != 0, d2.sqrt())
}
