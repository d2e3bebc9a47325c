//! Unit tests of the fit's unknowns and energy: analytic derivatives against finite
//! differences, and the packing round trip.

use glam::{DVec2, DVec3};
use kurbo::{CubicBez, Point};
use ogm_geom::{BezierSpline, CoonsPatch};
use ogm_solve::{BlockSymMatrix, NormalProblem};

use super::energy::Energy;
use super::field::Field;
use super::layout::Layout;
use super::lines::VectorLines;
use super::outline::OutlineField;
use crate::{GradientMesh, MeshObject};

/// A smooth analytic image with exact gradients.
struct Waves;

impl Field for Waves {
    fn sample(&self, p: DVec2) -> (DVec3, DVec3, DVec3) {
        let (a, b) = (0.05 * p.x + 0.03 * p.y, 0.04 * p.y);
        (
            DVec3::new(
                0.5 + 0.3 * a.sin(),
                0.5 + 0.2 * b.cos(),
                0.4 + 0.001 * p.x * p.y / 50.0,
            ),
            DVec3::new(0.3 * 0.05 * a.cos(), 0.0, 0.001 * p.y / 50.0),
            DVec3::new(
                0.3 * 0.03 * a.cos(),
                -0.2 * 0.04 * b.sin(),
                0.001 * p.x / 50.0,
            ),
        )
    }
}

fn cubic(p: [(f64, f64); 4]) -> BezierSpline {
    let q = p.map(|(x, y)| Point::new(x, y));
    BezierSpline::from_cubic(CubicBez::new(q[0], q[1], q[2], q[3]))
}

/// A curved object: Coons patch with bent sides, uneven mesh lines.
fn object() -> MeshObject {
    let top = cubic([(10.0, 10.0), (35.0, 4.0), (65.0, 16.0), (90.0, 12.0)]);
    let bottom = cubic([(8.0, 85.0), (40.0, 92.0), (60.0, 80.0), (92.0, 88.0)]);
    let left = cubic([(10.0, 10.0), (4.0, 35.0), (14.0, 60.0), (8.0, 85.0)]);
    let right = cubic([(90.0, 12.0), (96.0, 40.0), (86.0, 65.0), (92.0, 88.0)]);
    let coons = CoonsPatch::try_new(top, right, bottom, left, 1e-9).unwrap();
    let us = vec![0.0, 0.3, 0.55, 1.0];
    let vs = vec![0.0, 0.4, 1.0];
    let mesh = GradientMesh::from_surface(&coons, &us, &vs, |p| Waves.sample(p).0).unwrap();
    MeshObject::new(mesh, coons, us, vs)
}

fn energy<'a>(
    layout: &'a Layout,
    obj: &'a MeshObject,
    lambda: f64,
    lines: &'a VectorLines,
    outline: Option<&'a OutlineField>,
) -> Energy<'a> {
    Energy::new(
        layout,
        &obj.boundary,
        &Waves,
        &Waves,
        &obj.mesh,
        0.5,
        lambda,
        140.0,
        lines,
        20.0,
        outline.map(|f| (f, 1e4)),
    )
}

/// The outline field of the object's boundary grown by 6 % about its centre, so that the
/// border edges are 2–3 px inside it and the outline term's residuals are not zero.
fn grown_outline(obj: &MeshObject) -> OutlineField {
    let c = DVec2::new(50.0, 48.0);
    let grow = |s: &BezierSpline| s.map_points(|p| c + (p - c) * 1.06);
    let b = &obj.boundary;
    let coons = CoonsPatch::try_new(
        grow(b.top()),
        grow(b.right()),
        grow(b.bottom()),
        grow(b.left()),
        1e-9,
    )
    .unwrap();
    OutlineField::new(&coons).expect("curved")
}

/// A `u` line across the object and a `v` line down it (both bands cover many samples).
fn lines() -> VectorLines {
    VectorLines::from_polylines(
        &[vec![
            DVec2::new(5.0, 40.0),
            DVec2::new(50.0, 52.0),
            DVec2::new(95.0, 45.0),
        ]],
        &[vec![DVec2::new(60.0, 5.0), DVec2::new(55.0, 95.0)]],
    )
}

#[test]
fn pack_then_unpack_reproduces_the_mesh() {
    let obj = object();
    for free in [false, true] {
        let layout = Layout::new(obj.mesh.cols(), obj.mesh.rows(), free);
        let x = layout.pack(&obj).unwrap();
        let back = layout.unpack(&x, &obj.boundary, &Waves);
        for (a, b) in obj.mesh.points().iter().zip(back.points()) {
            assert!((a.pos - b.pos).length() < 1e-9);
            assert!(
                (a.m_u - b.m_u).length() < 1e-9,
                "{:?} vs {:?}",
                a.m_u,
                b.m_u
            );
            assert!((a.m_v - b.m_v).length() < 1e-9);
            assert!((a.alpha_u - b.alpha_u).abs() < 1e-9 && (a.alpha_v - b.alpha_v).abs() < 1e-9);
            assert!((a.color - b.color).length() < 1e-9);
            assert!((a.c_u - b.c_u).length() < 1e-9 && (a.c_v - b.c_v).length() < 1e-9);
        }
        // And the patches the fit sees are the mesh's patches.
        for r in 0..obj.mesh.rows() {
            for c in 0..obj.mesh.cols() {
                let (g0, g1) = (obj.mesh.patch_geometry(c, r), back.patch_geometry(c, r));
                for k in 0..4 {
                    assert!((g0.corners[k].du - g1.corners[k].du).length() < 1e-9);
                    assert!((g0.corners[k].dv - g1.corners[k].dv).length() < 1e-9);
                }
            }
        }
    }
}

/// Perturbs the unknowns a little so that no derivative is accidentally zero.
fn perturbed(x: &[f64]) -> Vec<f64> {
    x.iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * ((i as f64 * 0.7).sin()) * (1.0 + v.abs()) * 0.1)
        .collect()
}

#[test]
fn jacobian_matches_finite_differences() {
    let obj = object();
    let with_lines = lines();
    assert!(!with_lines.is_empty());
    let grown = grown_outline(&obj);
    // λ = 1e6 makes the smoothness term dominate `JᵀJ`, so that the check sees it.
    for (free, lines, lambda, outline) in [
        (false, VectorLines::none(), 50.0, None),
        (true, VectorLines::none(), 50.0, None),
        (false, with_lines.clone(), 50.0, None),
        (false, VectorLines::none(), 1e6, None),
        (false, VectorLines::none(), 50.0, Some(&grown)),
        (true, with_lines.clone(), 50.0, Some(&grown)),
    ] {
        let layout = Layout::new(obj.mesh.cols(), obj.mesh.rows(), free);
        let mut e = energy(&layout, &obj, lambda, &lines, outline);
        let x = perturbed(&layout.pack(&obj).unwrap());
        let mut jtj = BlockSymMatrix::zeros(e.pattern().clone());
        let mut jtr = vec![0.0; x.len()];
        let f = e.normal_equations(&x, &mut jtj, &mut jtr).unwrap();
        let r0 = e.residuals(&x);
        if !lines.is_empty() {
            let none = VectorLines::none();
            let plain = energy(&layout, &obj, 50.0, &none, None).residuals(&x).len();
            assert!(r0.len() > plain + 20, "the vector lines reach the samples");
        }
        if outline.is_some() {
            let mut plain = energy(&layout, &obj, lambda, &lines, None);
            let (with, without) = (e.cost(&x).unwrap(), plain.cost(&x).unwrap());
            assert!(
                with > without * 1.01,
                "the outline term counts: {with} vs {without}"
            );
        }
        assert!(
            (0.5 * r0.iter().map(|r| r * r).sum::<f64>() - f).abs() < 1e-12 * f.max(1e-12),
            "cost matches residuals"
        );
        assert!((e.cost(&x).unwrap() - f).abs() < 1e-12 * f.max(1e-12));
        // Column by column: J e_i by central differences of the residuals.
        let h = 1e-6;
        let mut jcols = Vec::new();
        for i in 0..x.len() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            let step = h * (1.0 + x[i].abs());
            xp[i] += step;
            xm[i] -= step;
            let (rp, rm) = (e.residuals(&xp), e.residuals(&xm));
            jcols.push(
                rp.iter()
                    .zip(&rm)
                    .map(|(a, b)| (a - b) / (2.0 * step))
                    .collect::<Vec<f64>>(),
            );
        }
        // Jᵀr and JᵀJ from the columns against the problem's own.
        let mut worst_g = 0.0f64;
        let scale_g = jtr.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for i in 0..x.len() {
            let g: f64 = jcols[i].iter().zip(&r0).map(|(a, b)| a * b).sum();
            worst_g = worst_g.max((g - jtr[i]).abs());
        }
        assert!(
            worst_g < 1e-5 * scale_g,
            "Jᵀr off by {worst_g} (scale {scale_g}), free colours {free}"
        );
        // Inside the block pattern the model is JᵀJ itself; a pair outside it (points two
        // apart, coupled by smoothness across a patch border) is majorised onto the
        // diagonal: each `|(JᵀJ)_ij|` is added to entries `(i, i)` and `(j, j)`.
        let block = |v: usize| {
            (0..layout.points())
                .rfind(|&b| layout.offset(b) <= v)
                .unwrap()
        };
        let pattern = jtj.pattern().clone();
        let mut worst_h = 0.0f64;
        let mut scale_h = 0.0f64;
        let mut excess = vec![0.0; x.len()];
        let mut off_pattern = 0;
        for i in 0..x.len() {
            for j in i..x.len() {
                let h_fd: f64 = jcols[i].iter().zip(&jcols[j]).map(|(a, b)| a * b).sum();
                scale_h = scale_h.max(h_fd.abs());
                let (bi, bj) = (block(i), block(j));
                if pattern.block_index(bi.min(bj), bi.max(bj)).is_none() {
                    excess[i] += h_fd.abs();
                    excess[j] += h_fd.abs();
                    off_pattern += 1;
                } else if i != j {
                    worst_h = worst_h.max((h_fd - jtj.get(i, j)).abs());
                }
            }
        }
        for i in 0..x.len() {
            let h_fd: f64 = jcols[i].iter().map(|a| a * a).sum();
            worst_h = worst_h.max((h_fd + excess[i] - jtj.get(i, i)).abs());
        }
        assert!(off_pattern > 0, "the smoothness couples points two apart");
        assert!(
            worst_h < 1e-5 * scale_h,
            "JᵀJ off by {worst_h} (scale {scale_h}), free colours {free}"
        );
    }
}

#[test]
fn trial_costs_equal_the_gauss_newton_sums_costs_bit_for_bit() {
    let obj = object();
    // A pyramid level's field (its `value` is its own, not `sample`'s), of Waves rasterised.
    let mut img = ogm_raster::Image::new(100, 100, 3);
    for y in 0..100 {
        for x in 0..100 {
            let c = Waves.sample(DVec2::new(x as f64 + 0.5, y as f64 + 0.5)).0;
            img.pixel_mut(x, y)
                .copy_from_slice(&[c.x as f32, c.y as f32, c.z as f32]);
        }
    }
    let planes = ogm_raster::GradientImage::new(&img, &Default::default()).unwrap();
    let field = super::LevelField {
        image: &planes,
        scale: 1.0,
    };
    let with_lines = lines();
    let grown = grown_outline(&obj);
    for (lines, outline) in [
        (VectorLines::none(), None),
        (with_lines.clone(), None),
        (VectorLines::none(), Some(&grown)),
        (with_lines, Some(&grown)),
    ] {
        let layout = Layout::new(obj.mesh.cols(), obj.mesh.rows(), false);
        let x = perturbed(&layout.pack(&obj).unwrap());
        let e = Energy::new(
            &layout,
            &obj.boundary,
            &field,
            &field,
            &obj.mesh,
            0.5,
            50.0,
            140.0,
            &lines,
            20.0,
            outline.map(|f| (f, 1e4)),
        );
        let (direct, by_sums) = e.data_costs_both_ways(&x);
        assert!(direct.is_some_and(|c| c > 0.0));
        assert_eq!(direct, by_sums);
    }
}

#[test]
fn folding_steps_are_inadmissible() {
    let obj = object();
    let layout = Layout::new(obj.mesh.cols(), obj.mesh.rows(), false);
    let none = VectorLines::none();
    let mut e = energy(&layout, &obj, 0.0, &none, None);
    let mut x = layout.pack(&obj).unwrap();
    assert!(e.cost(&x).is_some());
    // Drag interior point (1, 1) across its right neighbour: the patch flips.
    let o = layout.offset(layout.index(1, 1));
    x[o] += 60.0;
    assert!(e.cost(&x).is_none());
    // Border parameters out of order are refused too.
    let mut y = layout.pack(&obj).unwrap();
    let t = layout.offset(layout.index(1, 0));
    y[t] = 0.9;
    assert!(e.cost(&y).is_none());
}

#[test]
fn limit_step_shortens_only_the_points_of_folding_patches() {
    let obj = object();
    let layout = Layout::new(obj.mesh.cols(), obj.mesh.rows(), false);
    let none = VectorLines::none();
    let mut e = energy(&layout, &obj, 50.0, &none, None);
    let x = layout.pack(&obj).unwrap();
    // A small step of border point (3, 1), on the right side, that folds nothing …
    let far = layout.offset(layout.index(3, 1));
    let mut h = vec![0.0; x.len()];
    h[far] = 0.01;
    let small = h.clone();
    assert!(!e.limit_step(&x, &mut h), "an admissible step stays whole");
    assert_eq!(h, small);
    // … and interior point (1, 1) dragged across its right neighbour, which folds the four
    // patches around it.
    let near = layout.offset(layout.index(1, 1));
    h[near] = 60.0;
    h[near + 1] = 5.0;
    let whole = h.clone();
    let trial = |h: &[f64]| x.iter().zip(h).map(|(a, b)| a + b).collect::<Vec<_>>();
    assert!(e.cost(&trial(&whole)).is_none());
    assert!(e.limit_step(&x, &mut h));
    assert!(
        e.cost(&trial(&h)).is_some(),
        "the shortened step is admissible"
    );
    // Point (3, 1) is no corner of a folding patch: its step is whole; (1, 1)'s is halved
    // some number of times, in both coordinates alike.
    assert_eq!(h[far], whole[far]);
    let k = whole[near] / h[near];
    assert!(k >= 2.0 && k.log2().fract() == 0.0, "shortened by {k}");
    assert_eq!(whole[near + 1] / h[near + 1], k);
}

/// The `w × h` rectangle as a Coons patch of straight, evenly parametrised sides.
fn rectangle(w: f64, h: f64) -> CoonsPatch {
    let side = |a: (f64, f64), b: (f64, f64)| {
        let (p, q) = (DVec2::from(a), DVec2::from(b));
        let at = |t: f64| {
            let m = p + (q - p) * t;
            (m.x, m.y)
        };
        cubic([at(0.0), at(1.0 / 3.0), at(2.0 / 3.0), at(1.0)])
    };
    CoonsPatch::try_new(
        side((0.0, 0.0), (w, 0.0)),
        side((w, 0.0), (w, h)),
        side((0.0, h), (w, h)),
        side((0.0, 0.0), (0.0, h)),
        1e-9,
    )
    .unwrap()
}

#[test]
fn default_levels_keep_patches_at_least_min_patch_pixels() {
    use crate::fit::{default_levels, MIN_PATCH_PIXELS};
    let (w, h) = (512.0, 384.0);
    let coons = rectangle(w, h);
    for (n, expected) in [(4, 3), (10, 3), (20, 2), (64, 1)] {
        let mesh = GradientMesh::even(&coons, n, n, |_| DVec3::splat(0.5)).unwrap();
        let levels = default_levels(512, 384, &mesh);
        assert_eq!(levels, expected, "{n}×{n}");
        // The rule: at the coarsest level the image is ≥ 64 px across and the median patch
        // (here every patch: w/n across) ≥ MIN_PATCH_PIXELS; one level more would break it.
        let coarsest = |k: usize| {
            (384 >> k) >= 64 && (w / n as f64) / f64::from(1u32 << k) >= MIN_PATCH_PIXELS
        };
        assert!(coarsest(levels - 1));
        assert!(levels == 5 || !coarsest(levels));
    }
}

/// A `w × h` image of [`Waves`], pixel `(x, y)` its value at `(x, y)`.
fn waves_image(w: usize, h: usize) -> ogm_raster::Image {
    let mut image = ogm_raster::Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let c = Waves.sample(DVec2::new(x as f64, y as f64)).0;
            image
                .pixel_mut(x, y)
                .copy_from_slice(&[c.x as f32, c.y as f32, c.z as f32]);
        }
    }
    image
}

#[test]
fn a_shared_pyramid_with_more_levels_fits_as_one_of_its_own() {
    use crate::fit::{fit_levels, fit_pyramid, fit_sharing, fit_with_lines, FitOptions};
    let (w, h) = (256usize, 192usize);
    let image = waves_image(w, h);
    let coons = rectangle(w as f64, h as f64);
    let even = |n: usize| (0..=n).map(|i| i as f64 / n as f64).collect::<Vec<_>>();
    let object = |n: usize| {
        let mesh =
            GradientMesh::from_surface(&coons, &even(n), &even(n), |p| Waves.sample(p).0).unwrap();
        MeshObject::new(mesh, coons.clone(), even(n), even(n))
    };
    let opts = FitOptions {
        iterations: 3,
        ..FitOptions::default()
    };
    let (fine, coarse) = (object(24), object(2));
    let wanted = fit_levels(w, h, &fine.mesh, &opts);
    let most = fit_levels(w, h, &coarse.mesh, &opts);
    assert!(most > wanted, "{most} levels against {wanted}");
    let shared = fit_pyramid(&image, most, &opts).unwrap();
    let none = VectorLines::none();
    let on_shared = fit_sharing(&fine, &image, None, Some(&shared), &none, &opts, |_| {
        std::ops::ControlFlow::Continue(())
    })
    .unwrap();
    let alone = fit_with_lines(&fine, &image, None, &none, &opts, |_| {
        std::ops::ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(on_shared.1.len(), wanted);
    assert_eq!(on_shared.1, alone.1);
    assert_eq!(on_shared.0.mesh, alone.0.mesh);
    assert_eq!(
        (&on_shared.0.us, &on_shared.0.vs),
        (&alone.0.us, &alone.0.vs)
    );
}

#[test]
fn a_free_colour_fit_takes_fewer_steps_at_every_level_and_still_descends() {
    use crate::fit::{
        fit_with_lines, level_damping, level_iterations, FitOptions, FREE_COLOR_DAMPING,
        FREE_COLOR_SHARE,
    };
    let (w, h) = (256usize, 192usize);
    let image = waves_image(w, h);
    let coons = rectangle(w as f64, h as f64);
    let even = (0..=6).map(|i| i as f64 / 6.0).collect::<Vec<_>>();
    // Grey colours: far from the image's, so every level has work to do.
    let mesh = GradientMesh::from_surface(&coons, &even, &even, |_| DVec3::splat(0.5)).unwrap();
    let object = MeshObject::new(mesh, coons, even.clone(), even);
    let fit = |free_colors: bool| {
        let opts = FitOptions {
            iterations: 10,
            levels: Some(3),
            free_colors,
            ..FitOptions::default()
        };
        let none = VectorLines::none();
        let (_, levels) = fit_with_lines(&object, &image, None, &none, &opts, |_| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        (opts, levels)
    };
    let (opts, levels) = fit(true);
    assert_eq!(levels.len(), 3);
    let most = (opts.iterations as f64 * FREE_COLOR_SHARE).ceil() as usize;
    assert_eq!(level_iterations(&opts), most);
    assert_eq!(level_damping(&opts), FREE_COLOR_DAMPING);
    assert!(most < opts.iterations);
    for l in &levels {
        assert!(
            l.iterations <= most,
            "level {}: {} steps",
            l.level,
            l.iterations
        );
        assert!(
            l.iterations == most || l.termination.converged(),
            "level {} stopped early: {:?}",
            l.level,
            l.termination
        );
        assert!(l.final_cost < l.initial_cost, "level {}: {l:?}", l.level);
    }
    // The finest level's energy is down by more than half from where it started.
    let last = levels.last().unwrap();
    assert!(last.final_cost < 0.5 * levels[0].initial_cost, "{levels:?}");
    // Sampled colours keep every level's iterations, from damping 1.
    let (opts, levels) = fit(false);
    assert_eq!(level_iterations(&opts), opts.iterations);
    assert_eq!(level_damping(&opts), 1.0);
    assert!(levels.iter().any(|l| l.iterations > most), "{levels:?}");
}
