//! The renderer against direct evaluation, and its invariants.

use glam::{DVec2, DVec3};
use ogm_geom::FergusonPatch;
use ogm_mesh::{locate, render, samples, ControlPoint, GradientMesh, RenderOptions};
use ogm_raster::Image;

/// `(u, v)` with `patch(u, v) = target`, by a dense search and Newton polishing — an
/// independent inversion, not the renderer's.
fn invert(patch: &FergusonPatch<DVec2>, target: DVec2) -> Option<DVec2> {
    let n = 64;
    let mut best = (f64::INFINITY, DVec2::ZERO);
    for i in 0..=n {
        for j in 0..=n {
            let uv = DVec2::new(i as f64 / n as f64, j as f64 / n as f64);
            let d = (patch.eval(uv.x, uv.y) - target).length();
            if d < best.0 {
                best = (d, uv);
            }
        }
    }
    let mut uv = best.1;
    for _ in 0..20 {
        let (mu, mv) = (patch.deriv_u(uv.x, uv.y), patch.deriv_v(uv.x, uv.y));
        let r = target - patch.eval(uv.x, uv.y);
        let det = mu.perp_dot(mv);
        uv += DVec2::new(r.perp_dot(mv), mu.perp_dot(r)) / det;
    }
    ((patch.eval(uv.x, uv.y) - target).length() < 1e-9
        && uv.cmpge(DVec2::ZERO).all()
        && uv.cmple(DVec2::ONE).all())
    .then_some(uv)
}

fn opaque_pixels(img: &Image) -> impl Iterator<Item = (usize, usize, &[f32])> {
    let w = img.width();
    img.data()
        .chunks_exact(4)
        .enumerate()
        .filter(|(_, p)| p[3] == 1.0)
        .map(move |(k, p)| (k % w, k / w, p))
}

#[test]
fn a_single_patch_matches_direct_evaluation_at_pixel_centres() {
    let mesh = samples::curved(1, 1, 64.0);
    let img = render(
        std::slice::from_ref(&mesh),
        &RenderOptions::at_scale(64, 64, 1.0),
    )
    .unwrap();
    let (g, f) = (mesh.patch_geometry(0, 0), mesh.patch_color(0, 0));
    let mut checked = 0;
    for (x, y, px) in opaque_pixels(&img) {
        let uv = invert(&g, DVec2::new(x as f64 + 0.5, y as f64 + 0.5))
            .expect("an opaque pixel lies on the patch");
        let want = f.eval(uv.x, uv.y);
        for c in 0..3 {
            assert!(
                (px[c] as f64 - want[c]).abs() < 1e-5,
                "pixel ({x}, {y}) channel {c}: {} vs {}",
                px[c],
                want[c]
            );
        }
        checked += 1;
    }
    assert!(checked > 2500, "only {checked} opaque pixels");
}

#[test]
fn one_colour_renders_exactly_on_every_interior_pixel_without_cracks() {
    let mut mesh = samples::curved(5, 4, 80.0);
    let colour = DVec3::new(0.2, 0.6, 0.8);
    for q in mesh.points_mut() {
        q.color = colour;
        q.c_u = DVec3::ZERO;
        q.c_v = DVec3::ZERO;
    }
    let img = render(&[mesh.clone()], &RenderOptions::at_scale(80, 80, 1.0)).unwrap();
    let want = [colour.x as f32, colour.y as f32, colour.z as f32];
    // Every pixel whose 3x3 neighbourhood lies inside the mesh's interior (checked on the
    // mesh's own parameter grid: centres at least 1.5 px from the outline) is opaque and
    // exactly the colour: no cracks between the 20 patches.
    let (lo, hi) = (
        DVec2::splat(80.0 * 0.04 + 4.0),
        DVec2::splat(80.0 * 0.96 - 4.0),
    );
    let mut n = 0;
    for y in 0..80 {
        for x in 0..80 {
            let c = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
            let px = img.pixel(x, y);
            if c.cmpgt(lo).all() && c.cmplt(hi).all() {
                assert_eq!(px, &[want[0], want[1], want[2], 1.0], "pixel ({x}, {y})");
                n += 1;
            }
            if px[3] > 0.0 {
                assert_eq!(&px[..3], &want, "pixel ({x}, {y}) has a foreign colour");
            }
        }
    }
    assert!(n > 3600);
}

#[test]
fn double_resolution_downsampled_matches_single() {
    let mesh = samples::curved(3, 3, 48.0);
    let a = render(
        std::slice::from_ref(&mesh),
        &RenderOptions::at_scale(48, 48, 1.0),
    )
    .unwrap();
    let b = render(
        std::slice::from_ref(&mesh),
        &RenderOptions::at_scale(48, 48, 2.0),
    )
    .unwrap();
    assert_eq!((b.width(), b.height()), (96, 96));
    let (mut sum, mut worst, mut n) = (0.0f64, 0.0f32, 0);
    for y in 0..48 {
        for x in 0..48 {
            let quad = [
                b.pixel(2 * x, 2 * y),
                b.pixel(2 * x + 1, 2 * y),
                b.pixel(2 * x, 2 * y + 1),
                b.pixel(2 * x + 1, 2 * y + 1),
            ];
            let pa = a.pixel(x, y);
            // Coverage: the 2x box average of alpha matches alpha.
            let alpha = quad.iter().map(|p| p[3]).sum::<f32>() / 4.0;
            assert!(
                (alpha - pa[3]).abs() < 0.05,
                "alpha at ({x}, {y}): {alpha} vs {}",
                pa[3]
            );
            if pa[3] == 1.0 && quad.iter().all(|p| p[3] == 1.0) {
                for c in 0..3 {
                    let m = quad.iter().map(|p| p[c]).sum::<f32>() / 4.0;
                    let d = (m - pa[c]).abs();
                    worst = worst.max(d);
                    sum += d as f64;
                    n += 1;
                }
            }
        }
    }
    assert!(n > 5000);
    // Box-averaging four samples of a smooth field differs from its centre value by a
    // second-order term: well under one 8-bit level here.
    assert!(
        sum / n as f64 * 255.0 < 0.1,
        "mean {}",
        sum / n as f64 * 255.0
    );
    assert!(worst * 255.0 < 1.0, "max {}", worst * 255.0);
}

#[test]
fn folds_follow_the_pdf_rule_larger_v_wins() {
    let mesh = samples::folded(100.0);
    let img = render(
        std::slice::from_ref(&mesh),
        &RenderOptions::at_scale(100, 100, 1.0),
    )
    .unwrap();
    let (g, f) = (mesh.patch_geometry(0, 0), mesh.patch_color(0, 0));
    // Along u = 0.5 (x = 50), y(v) rises and then falls back: find a pixel centre
    // covered twice and check that its colour is that of the larger v.
    let y_of = |v: f64| g.eval(0.5, v).y;
    let (mut vmax, mut ymax) = (0.0, f64::MIN);
    for k in 0..=10000 {
        let v = k as f64 / 10000.0;
        if y_of(v) > ymax {
            (vmax, ymax) = (v, y_of(v));
        }
    }
    assert!(
        vmax < 0.99 && ymax > y_of(1.0) + 3.0,
        "the sample patch must fold"
    );
    let py = ((y_of(1.0) + ymax) / 2.0).floor() as usize;
    let target = py as f64 + 0.5;
    // The two preimages, by bisection on either side of the maximum.
    let root = |mut lo: f64, mut hi: f64| {
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if (y_of(mid) - target) * (y_of(lo) - target) <= 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        0.5 * (lo + hi)
    };
    let (v1, v2) = (root(0.0, vmax), root(vmax, 1.0));
    assert!(v2 > v1 + 0.05);
    // x = 50.5 is u slightly above 0.5; use the exact inversion along x (x is linear in u
    // only if the m_u are equal, which they are in the sample).
    let u = (50.5 - g.eval(0.0, 0.0).x) / (g.eval(1.0, 0.0).x - g.eval(0.0, 0.0).x);
    let want_late = f.eval(u, v2);
    let want_early = f.eval(u, v1);
    let px = img.pixel(50, py);
    assert!(
        (want_late - want_early).length() > 0.1,
        "the two layers must differ in colour"
    );
    for c in 0..3 {
        assert!(
            (px[c] as f64 - want_late[c]).abs() < 2e-3,
            "channel {c}: {} vs late {} / early {}",
            px[c],
            want_late[c],
            want_early[c]
        );
    }
}

#[test]
fn later_meshes_paint_over_earlier_ones_and_outside_is_transparent() {
    let flat = |x0: f64, size: f64, rgb: DVec3| {
        let p = |x: f64, y: f64| ControlPoint {
            pos: DVec2::new(x, y),
            m_u: DVec2::new(size, 0.0),
            m_v: DVec2::new(0.0, size),
            color: rgb,
            ..ControlPoint::default()
        };
        GradientMesh::try_new(
            1,
            1,
            vec![
                p(x0, x0),
                p(x0 + size, x0),
                p(x0, x0 + size),
                p(x0 + size, x0 + size),
            ],
        )
        .unwrap()
    };
    let red = flat(4.0, 20.0, DVec3::new(1.0, 0.0, 0.0));
    let green = flat(14.0, 20.0, DVec3::new(0.0, 1.0, 0.0));
    let img = render(&[red, green], &RenderOptions::at_scale(40, 40, 1.0)).unwrap();
    assert_eq!(img.pixel(8, 8), &[1.0, 0.0, 0.0, 1.0]);
    assert_eq!(img.pixel(20, 20), &[0.0, 1.0, 0.0, 1.0]);
    assert_eq!(img.pixel(30, 30), &[0.0, 1.0, 0.0, 1.0]);
    assert_eq!(img.pixel(1, 1)[3], 0.0);
    assert_eq!(img.pixel(38, 2)[3], 0.0);
    // An edge at x = 4 exactly: pixels straddle nothing; at a half-pixel edge coverage is 1/2.
    let half = flat(4.5, 20.0, DVec3::ONE);
    let img = render(&[half], &RenderOptions::at_scale(40, 40, 1.0)).unwrap();
    assert!((img.pixel(4, 10)[3] - 0.5).abs() < 1e-6);
    assert_eq!(
        img.pixel(4, 10)[0],
        1.0,
        "fringe pixels take the neighbours' colour"
    );
}

#[test]
fn the_same_bytes_whatever_the_thread_count() {
    let mesh = samples::curved(6, 5, 120.0);
    let opts = RenderOptions::at_scale(120, 120, 1.0);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(std::slice::from_ref(&mesh), &opts).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn any_output_size_and_bad_sizes() {
    let mesh = samples::curved(2, 2, 30.0);
    let img = render(
        std::slice::from_ref(&mesh),
        &RenderOptions::fit(30.0, 30.0, 77, 41),
    )
    .unwrap();
    assert_eq!((img.width(), img.height(), img.channels()), (77, 41, 4));
    assert!(render(
        std::slice::from_ref(&mesh),
        &RenderOptions::fit(30.0, 30.0, 0, 41)
    )
    .is_err());
    let mut bad = RenderOptions::at_scale(30, 30, 1.0);
    bad.scale = DVec2::new(f64::NAN, 1.0);
    assert!(render(&[mesh], &bad).is_err());
}

#[test]
fn rows_rendered_in_pieces_are_the_whole_render() {
    // A folded mesh over a curved one: fold keys, anti-aliased outlines and the fringe
    // fill all meet band borders somewhere.
    let meshes = [samples::curved(4, 3, 90.0), samples::folded(100.0)];
    let opts = RenderOptions::at_scale(100, 100, 1.3);
    let whole = render(&meshes, &opts).unwrap();
    let r = ogm_mesh::Renderer::new(&meshes, &opts).unwrap();
    let w4 = opts.width * 4;
    for (y0, y1) in [(0, 16), (16, 48), (5, 37), (47, 49), (120, 130), (0, 130)] {
        let rows = r.render_rows(y0, y1);
        let y1 = y1.min(opts.height);
        assert_eq!(rows.len(), (y1 - y0) * w4, "rows {y0}..{y1}");
        assert!(
            rows == whole.data()[y0 * w4..y1 * w4],
            "rows {y0}..{y1} differ from the whole render"
        );
    }
}

#[test]
fn locate_names_the_mesh_patch_and_point_whose_colour_each_pixel_shows() {
    // A curved mesh, a folded one over part of it (two layers where it folds: the colour
    // check holds only for the layer the fold rule keeps), and uncovered canvas.
    let mut folded = samples::folded(60.0);
    folded.map_geometry(DVec2::ONE, DVec2::new(30.0, 20.0));
    let meshes = [samples::curved(4, 3, 100.0), folded];
    let opts = RenderOptions {
        antialias: false,
        ..RenderOptions::at_scale(120, 110, 1.0)
    };
    let img = render(&meshes, &opts).unwrap();
    let seen = locate(&meshes, &opts).unwrap();
    assert_eq!(seen.len(), 120 * 110);
    let mut shown = [0usize; 2];
    for (k, (s, px)) in seen.iter().zip(img.data().chunks_exact(4)).enumerate() {
        let Some(s) = s else {
            assert_eq!(px[3], 0.0, "pixel {k}: uncovered but painted");
            continue;
        };
        assert_eq!(px[3], 1.0, "pixel {k}: located but not painted");
        let mesh = &meshes[s.mesh as usize];
        let (c, r) = (
            s.patch as usize % mesh.cols(),
            s.patch as usize / mesh.cols(),
        );
        let want = mesh.patch_color(c, r).eval(f64::from(s.u), f64::from(s.v));
        for ch in 0..3 {
            assert!(
                (f64::from(px[ch]) - want[ch]).abs() < 1e-5,
                "pixel {k}: channel {ch} {} against the located point's {}",
                px[ch],
                want[ch]
            );
        }
        // The located point lies under the pixel centre.
        let at = mesh
            .patch_geometry(c, r)
            .eval(f64::from(s.u), f64::from(s.v));
        let centre = DVec2::new((k % 120) as f64 + 0.5, (k / 120) as f64 + 0.5);
        assert!((at - centre).length() < 1e-3, "pixel {k}: point at {at}");
        shown[s.mesh as usize] += 1;
    }
    assert!(shown[0] > 1000 && shown[1] > 1000, "{shown:?}");
}
