//! Property tests of ogm-geom: interpolation, exact conversions, C1 continuity under the α
//! convention, point inversion, analytic derivatives against finite differences, and the
//! spline operations against brute force.

mod support;

use glam::{DVec2, DVec3};
use kurbo::ParamCurve;
use ogm_geom::{
    from_point, invert, Corner, FergusonPatch, GeomError, Hermite, InvertOptions, Inverter,
    PatchWeights, Surface, Vector,
};
use proptest::prelude::*;
use support::*;

/// A fixed seed keeps every run (and CI) deterministic; `PROPTEST_RNG_SEED` overrides it
/// for exploratory runs. Failures are not persisted into the source tree.
fn config(cases: u32) -> ProptestConfig {
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x06a5_2007);
    ProptestConfig {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A parameter in `[0, 1]`.
fn unit() -> impl Strategy<Value = f64> {
    0.0..=1.0f64
}

/// `(value, ∂u, ∂v)` of a patch at `(u, v)`.
fn edge_data<T: Vector>(p: &FergusonPatch<T>, u: f64, v: f64) -> (T, T, T) {
    (p.eval(u, v), p.deriv_u(u, v), p.deriv_v(u, v))
}

/// Two patches sharing the edge through control points `q0` (v = 0) and `q1` (v = 1): the
/// right patch (on the +u side) has the edge as its `u = 0` side and uses the points' own
/// `m_u`, twist; the left patch (−u side) has it as its `u = 1` side and uses `α·m_u`,
/// `α·twist` (the mesh convention). Returns `(left, right)`.
fn neighbours_u<T: Vector>(
    q: [Corner<T>; 2],
    alpha: f64,
    left_far: [Corner<T>; 2],
    right_far: [Corner<T>; 2],
) -> (FergusonPatch<T>, FergusonPatch<T>) {
    let scaled = |c: Corner<T>| Corner {
        du: c.du * alpha,
        twist: c.twist * alpha,
        ..c
    };
    let left = FergusonPatch::new([left_far[0], scaled(q[0]), left_far[1], scaled(q[1])]);
    let right = FergusonPatch::new([q[0], right_far[0], q[1], right_far[1]]);
    (left, right)
}

/// The same across a `v` edge: `top` patch (−v side) has the edge as its `v = 1` side with
/// `α·m_v`, `α·twist`; `bottom` (+v side) as its `v = 0` side with the points' own data.
fn neighbours_v<T: Vector>(
    q: [Corner<T>; 2],
    alpha: f64,
    top_far: [Corner<T>; 2],
    bottom_far: [Corner<T>; 2],
) -> (FergusonPatch<T>, FergusonPatch<T>) {
    let scaled = |c: Corner<T>| Corner {
        dv: c.dv * alpha,
        twist: c.twist * alpha,
        ..c
    };
    let top = FergusonPatch::new([top_far[0], top_far[1], scaled(q[0]), scaled(q[1])]);
    let bottom = FergusonPatch::new([q[0], q[1], bottom_far[0], bottom_far[1]]);
    (top, bottom)
}

/// Checks C1 continuity under the α convention across both shared edges, for any carried
/// type, at edge parameter `s`; `close` compares two values.
fn check_c1<T: Vector>(
    (left, right): (FergusonPatch<T>, FergusonPatch<T>),
    (top, bottom): (FergusonPatch<T>, FergusonPatch<T>),
    alpha: f64,
    s: f64,
    close: impl Fn(T, T) -> bool,
) {
    let (lp, lu, lv) = edge_data(&left, 1.0, s);
    let (rp, ru, rv) = edge_data(&right, 0.0, s);
    assert!(close(lp, rp), "u edge: points differ at v = {s}");
    assert!(close(lu, ru * alpha), "u edge: ∂u ≠ α·∂u at v = {s}");
    assert!(
        close(lv, rv),
        "u edge: ∂v (along the edge) differs at v = {s}"
    );
    let (tp, tu, tv) = edge_data(&top, s, 1.0);
    let (bp, bu, bv) = edge_data(&bottom, s, 0.0);
    assert!(close(tp, bp), "v edge: points differ at u = {s}");
    assert!(close(tv, bv * alpha), "v edge: ∂v ≠ α·∂v at u = {s}");
    assert!(
        close(tu, bu),
        "v edge: ∂u (along the edge) differs at u = {s}"
    );
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn ferguson_passes_through_its_corners_with_their_tangents(p in ferguson(), c in ferguson3()) {
        for (k, &(u, v)) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)].iter().enumerate() {
            let k2 = &p.corners[k];
            assert_close2(p.eval(u, v), k2.p, 1e-13, "value");
            assert_close2(p.deriv_u(u, v), k2.du, 1e-13, "∂u");
            assert_close2(p.deriv_v(u, v), k2.dv, 1e-13, "∂v");
            assert_close2(p.combine(&PatchWeights::deriv_uv(u, v)), k2.twist, 1e-13, "twist");
            let k3 = &c.corners[k];
            assert_close3(c.eval(u, v), k3.p, 1e-13, "colour");
            assert_close3(c.deriv_u(u, v), k3.du, 1e-13, "colour ∂u");
            assert_close3(c.deriv_v(u, v), k3.dv, 1e-13, "colour ∂v");
        }
    }

    #[test]
    fn hermite_bezier_hermite_is_exact(
        a in vec2(100.0), b in vec2(100.0), ta in vec2(100.0), tb in vec2(100.0), t in unit()
    ) {
        let h = Hermite::new(a, b, ta, tb);
        let back = Hermite::from_bezier(h.to_bezier());
        for (x, y) in [(back.p0, a), (back.p1, b), (back.t0, ta), (back.t1, tb)] {
            assert_close2(x, y, 1e-12, "Hermite round trip");
        }
        let k = Hermite::from_cubic_bez(h.to_cubic_bez());
        assert_close2(k.t0, ta, 1e-12, "kurbo round trip");
        // Same curve: the kurbo Bézier evaluates like the Hermite form.
        assert_close2(from_point(h.to_cubic_bez().eval(t)), h.eval(t), 1e-12, "Bézier value");
        // And a Bézier survives the other way round.
        let bz = h.to_bezier();
        let bz2 = Hermite::from_bezier(bz).to_bezier();
        for i in 0..4 {
            assert_close2(bz2[i], bz[i], 1e-12, "Bézier round trip");
        }
    }

    #[test]
    fn ferguson_bezier_ferguson_is_exact(p in ferguson(), c in ferguson3(), u in unit(), v in unit()) {
        let bp = p.to_bezier();
        let back = FergusonPatch::from_bezier(&bp);
        for k in 0..4 {
            let (x, y) = (back.corners[k], p.corners[k]);
            assert_close2(x.p, y.p, 1e-12, "p");
            assert_close2(x.du, y.du, 1e-12, "du");
            assert_close2(x.dv, y.dv, 1e-12, "dv");
            assert_close2(x.twist, y.twist, 1e-12, "twist");
        }
        assert_close2(bp.eval(u, v), p.eval(u, v), 1e-12, "Bézier patch value");
        let cb = c.to_bezier();
        assert_close3(cb.eval(u, v), c.eval(u, v), 1e-12, "colour Bézier value");
        let back3 = FergusonPatch::from_bezier(&cb);
        for k in 0..4 {
            assert_close3(back3.corners[k].du, c.corners[k].du, 1e-12, "colour du");
            assert_close3(back3.corners[k].twist, c.corners[k].twist, 1e-12, "colour twist");
        }
    }

    #[test]
    fn power_form_evaluates_the_same(p in ferguson(), c in ferguson3(), u in unit(), v in unit()) {
        let pp = p.to_power();
        let (m, mu, mv) = pp.eval_with_derivs(u, v);
        assert_close2(pp.eval(u, v), p.eval(u, v), 1e-12, "power value");
        assert_close2(m, p.eval(u, v), 1e-12, "power value (with derivs)");
        assert_close2(mu, p.deriv_u(u, v), 1e-12, "power ∂u");
        assert_close2(mv, p.deriv_v(u, v), 1e-12, "power ∂v");
        assert_close3(c.to_power().eval(u, v), c.eval(u, v), 1e-12, "colour power value");
    }

    #[test]
    fn subpatch_is_exact(
        p in ferguson(), a in unit(), b in unit(), c in unit(), d in unit(), s in unit(), t in unit()
    ) {
        let (u0, u1) = (a.min(b), a.max(b));
        let (v0, v1) = (c.min(d), c.max(d));
        let sub = p.subpatch(u0, u1, v0, v1);
        let (u, v) = (u0 + s * (u1 - u0), v0 + t * (v1 - v0));
        assert_close2(sub.eval(s, t), p.eval(u, v), 1e-11, "value");
        assert_close2(sub.deriv_u(s, t), p.deriv_u(u, v) * (u1 - u0), 1e-11, "∂u");
        assert_close2(sub.deriv_v(s, t), p.deriv_v(u, v) * (v1 - v0), 1e-11, "∂v");
    }

    #[test]
    fn neighbours_are_c1_under_the_alpha_convention(
        q in prop::array::uniform2(corner2()), fa in prop::array::uniform2(corner2()),
        fb in prop::array::uniform2(corner2()), q3 in prop::array::uniform2(corner3()),
        ga in prop::array::uniform2(corner3()), gb in prop::array::uniform2(corner3()),
        alpha in 0.2..5.0f64, s in unit(),
    ) {
        let close2 = |a, b| close2(a, b, 1e-12);
        check_c1(neighbours_u(q, alpha, fa, fb), neighbours_v(q, alpha, fa, fb), alpha, s, close2);
        let close3 = |a, b| close3(a, b, 1e-12);
        check_c1(neighbours_u(q3, alpha, ga, gb), neighbours_v(q3, alpha, ga, gb), alpha, s, close3);
    }

    #[test]
    fn ferguson_derivatives_match_finite_differences(p in ferguson(), u in 0.01..0.99f64, v in 0.01..0.99f64) {
        let h = 1e-5;
        let tol = 1e-7;
        assert_close2(p.deriv_u(u, v), central(|x| p.eval(x, v), u, h), tol, "∂u");
        assert_close2(p.deriv_v(u, v), central(|y| p.eval(u, y), v, h), tol, "∂v");
        let w = |f: fn(f64, f64) -> PatchWeights, x: f64, y: f64| p.combine(&f(x, y));
        assert_close2(
            w(PatchWeights::deriv_uu, u, v), central(|x| p.deriv_u(x, v), u, h), tol, "∂uu");
        assert_close2(
            w(PatchWeights::deriv_vv, u, v), central(|y| p.deriv_v(u, y), v, h), tol, "∂vv");
        assert_close2(
            w(PatchWeights::deriv_uv, u, v), central(|y| p.deriv_u(u, y), v, h), tol, "∂uv");
    }

    #[test]
    fn coons_derivatives_match_finite_differences(c in non_folding_coons(), u in 0.01..0.99f64, v in 0.01..0.99f64) {
        prop_assume!(!near_knot(u, 1e-3) && !near_knot(v, 1e-3));
        let h = 1e-6;
        let (_, du, dv) = c.eval_with_derivs(u, v);
        assert_close2(du, central(|x| c.point(x, v), u, h), 1e-6, "∂u");
        assert_close2(dv, central(|y| c.point(u, y), v, h), 1e-6, "∂v");
        assert_eq!(c.du(u, v), du);
        assert_eq!(c.dv(u, v), dv);
    }

    #[test]
    fn coons_interpolates_its_sides(c in non_folding_coons(), s in unit()) {
        assert_close2(c.point(s, 0.0), c.top().eval(s), 1e-13, "top");
        assert_close2(c.point(s, 1.0), c.bottom().eval(s), 1e-13, "bottom");
        assert_close2(c.point(0.0, s), c.left().eval(s), 1e-13, "left");
        assert_close2(c.point(1.0, s), c.right().eval(s), 1e-13, "right");
    }

    #[test]
    fn spline_derivatives_match_finite_differences(s in spline(), t in 0.01..0.99f64) {
        prop_assume!(!near_knot(t, 1e-3));
        let h = 1e-6;
        assert_close2(s.deriv(t), central(|x| s.eval(x), t, h), 1e-6, "S'");
        assert_close2(s.deriv2(t), central(|x| s.deriv(x), t, h), 1e-5, "S''");
    }
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn inversion_round_trips_on_ferguson_patches(p in non_folding_ferguson(), u in unit(), v in unit()) {
        let target = p.eval(u, v);
        let (iu, iv) = invert(&p, target, &InvertOptions::default()).unwrap();
        assert!((p.eval(iu, iv) - target).length() <= 1e-9);
        assert!((iu - u).abs() < 1e-8 && (iv - v).abs() < 1e-8, "({iu}, {iv}) vs ({u}, {v})");
    }

    #[test]
    fn inversion_round_trips_on_coons_patches(c in non_folding_coons(), u in unit(), v in unit()) {
        let target = c.point(u, v);
        let (iu, iv) = invert(&c, target, &InvertOptions::default()).unwrap();
        assert!((c.point(iu, iv) - target).length() <= 1e-9);
        assert!((iu - u).abs() < 1e-8 && (iv - v).abs() < 1e-8, "({iu}, {iv}) vs ({u}, {v})");
    }

    /// Random points around a patch: where a dense boundary polygon says "clearly outside"
    /// inversion must report `Outside`; where it says "clearly inside" it must succeed.
    #[test]
    fn inversion_reports_points_outside(
        p in non_folding_ferguson(), pts in prop::collection::vec(vec2(1.0), 16)
    ) {
        let poly = boundary_polygon(&p, 400);
        let inv = Inverter::new(&p, &InvertOptions::default()).unwrap();
        let centre = DVec2::splat(SIDE / 2.0);
        for q in pts {
            let target = centre + q * (0.9 * SIDE);
            let (inside, dist) = polygon_inside_distance(&poly, target);
            if dist < 1e-2 {
                continue;
            }
            let got = inv.invert(target);
            if inside {
                let (u, v) = got.unwrap();
                assert!((p.eval(u, v) - target).length() <= 1e-9);
            } else {
                match got {
                    Err(GeomError::Outside { distance }) => assert!(distance > 0.0),
                    other => panic!("{target} is {dist} outside, got {other:?}"),
                }
            }
        }
    }

    #[test]
    fn spline_nearest_matches_brute_force(s in spline(), p in vec2(12.0)) {
        let (t, d) = s.nearest(p, 1e-12);
        assert!((s.eval(t).distance(p) - d).abs() < 1e-9);
        let n = 4000;
        let (mut brute, mut speed) = (f64::INFINITY, 0.0f64);
        for k in 0..=n {
            let x = k as f64 / n as f64;
            brute = brute.min(s.eval(x).distance(p));
            speed = speed.max(s.deriv(x).length());
        }
        // The true minimum lies within half a sample step (times the speed) of the sampled one.
        assert!(d <= brute + 1e-9, "nearest {d} > brute {brute}");
        assert!(d >= brute - speed * 0.5 / n as f64 - 1e-9, "nearest {d} ≪ brute {brute}");
    }

    #[test]
    fn spline_arc_length_matches_a_fine_polyline(s in spline()) {
        let len = s.arc_length(1e-10);
        // Sample every segment on its own so the polyline passes through the joins (where
        // the chain may turn back on itself).
        let (segs, m) = (s.num_segments() as f64, 8000);
        let at = |i: usize, k: usize| s.eval((i as f64 + k as f64 / m as f64) / segs);
        let poly: f64 = (0..s.num_segments())
            .map(|i| (0..m).map(|k| at(i, k).distance(at(i, k + 1))).sum::<f64>())
            .sum();
        assert!(poly <= len + 1e-8, "polyline {poly} > arc {len}");
        assert!(len - poly <= 1e-6 * len.max(1.0), "arc {len} vs polyline {poly}");
    }

    #[test]
    fn spline_split_is_exact(s in spline(), t in unit(), x in unit()) {
        let (l, r) = s.split(t);
        assert_eq!(l.end(), r.start());
        assert_close2(l.end(), s.eval(t), 1e-12, "cut point");
        assert_eq!(l.start(), s.start());
        assert_eq!(r.end(), s.end());
        // The halves are the original curve: lengths add up ...
        let (ll, lr, ls) = (l.arc_length(1e-11), r.arc_length(1e-11), s.arc_length(1e-11));
        assert!((ll + lr - ls).abs() <= 1e-8 * ls.max(1.0), "{ll} + {lr} ≠ {ls}");
        // ... and every point of a half lies on it.
        for half in [&l, &r] {
            let q = half.eval(x);
            assert!(s.nearest(q, 1e-12).1 < 1e-6, "{q} is off the spline");
        }
        // Within one segment the cut is an affine re-parametrisation.
        if s.num_segments() == 1 {
            assert_close2(l.eval(x), s.eval(x * t), 1e-12, "left half");
            assert_close2(r.eval(x), s.eval(t + x * (1.0 - t)), 1e-12, "right half");
        }
    }

    #[test]
    fn spline_subsegment_and_reverse(s in spline(), a in unit(), b in unit(), x in unit()) {
        let sub = s.subsegment(a, b);
        assert_close2(sub.start(), s.eval(a), 1e-12, "start");
        assert_close2(sub.end(), s.eval(b), 1e-12, "end");
        let len = |lo: f64, hi: f64| s.subsegment(0.0, lo.max(hi)).arc_length(1e-11)
            - s.subsegment(0.0, lo.min(hi)).arc_length(1e-11);
        let expect = len(a, b);
        let got = sub.arc_length(1e-11);
        assert!((got - expect).abs() <= 1e-8 * s.arc_length(1e-11).max(1.0), "{got} vs {expect}");
        let rev = s.reversed();
        assert_close2(rev.eval(x), s.eval(1.0 - x), 1e-12, "reversed");
        assert_eq!(rev.reversed(), s);
    }
}

#[test]
fn colour_patches_carry_dvec3() {
    // A patch of constant colour stays constant everywhere (zero tangents, zero twist).
    let grey = Corner {
        p: DVec3::splat(0.5),
        du: DVec3::ZERO,
        dv: DVec3::ZERO,
        twist: DVec3::ZERO,
    };
    let c = FergusonPatch::new([grey; 4]);
    for &(u, v) in &[(0.1, 0.9), (0.5, 0.5), (0.77, 0.2)] {
        assert_close3(c.eval(u, v), DVec3::splat(0.5), 1e-15, "constant colour");
    }
}

proptest! {
    #![proptest_config(config(200))]

    /// On any patch, folded or not, `S(u, v)` has `(u, v)` among its preimages, so the
    /// returned preimage must come at or after it in the fold order (larger `v`, then `u`).
    #[test]
    fn inversion_follows_the_fold_rule(p in ferguson(), u in unit(), v in unit()) {
        let target = p.eval(u, v);
        let got = invert(&p, target, &InvertOptions::default());
        let (iu, iv) = got.unwrap_or_else(|e| panic!("{e} for ({u}, {v})"));
        assert!((p.eval(iu, iv) - target).length() <= 1e-9);
        assert!(iv > v - 1e-7 || ((iv - v).abs() <= 1e-7 && iu > u - 1e-7),
            "returned ({iu}, {iv}) comes before ({u}, {v})");
    }
}
