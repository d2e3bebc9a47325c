//! Initialisation from masks: boundary fit against the true curve, corners, the Coons
//! patch's sides and orientation, limits and errors.

use glam::DVec2;
use ogm_mesh::geom::Surface;
use ogm_mesh::raster::{Image, Mask};
use ogm_mesh::{
    fit_boundary, initial_object, initial_object_with, trace_boundary, BoundaryOptions, Guides,
    InitOptions, InitWarning, MeshError,
};

/// A mask of the pixels whose centres satisfy `inside`.
fn mask(w: usize, h: usize, inside: impl Fn(f64, f64) -> bool) -> Mask {
    Mask::from_fn(w, h, |x, y| inside(x as f64 + 0.5, y as f64 + 0.5))
}

/// A smooth test image (a ramp in R, constant G and B).
fn ramp(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let r = (x as f32 + 0.5) / w as f32;
            img.pixel_mut(x, y).copy_from_slice(&[r, 0.5, 0.25]);
        }
    }
    img
}

/// An ellipse with centre `c`, semi-axes `a` (along angle `th`) and `b`.
#[derive(Clone, Copy)]
struct Ellipse {
    c: DVec2,
    a: f64,
    b: f64,
    th: f64,
}

impl Ellipse {
    fn local(&self, p: DVec2) -> DVec2 {
        let d = p - self.c;
        let (s, c) = self.th.sin_cos();
        DVec2::new(d.x * c + d.y * s, -d.x * s + d.y * c)
    }
    fn inside(&self, x: f64, y: f64) -> bool {
        let q = self.local(DVec2::new(x, y));
        (q.x / self.a).powi(2) + (q.y / self.b).powi(2) < 1.0
    }
    /// Distance from `p` to the ellipse, by Newton on the parametric angle from the
    /// radial guess (exact to rounding for the sub-pixel distances tested here).
    fn distance(&self, p: DVec2) -> f64 {
        let q = self.local(p);
        let mut t = (q.y * self.a).atan2(q.x * self.b);
        for _ in 0..30 {
            let (s, c) = t.sin_cos();
            let e = DVec2::new(self.a * c, self.b * s);
            let d1 = DVec2::new(-self.a * s, self.b * c);
            let d2 = -e;
            let r = e - q;
            let g = r.dot(d1);
            let hh = d1.length_squared() + r.dot(d2);
            if hh.abs() < 1e-15 {
                break;
            }
            t -= g / hh;
        }
        let (s, c) = t.sin_cos();
        DVec2::new(self.a * c, self.b * s).distance(q)
    }
    fn point(&self, t: f64) -> DVec2 {
        let (s, c) = self.th.sin_cos();
        let l = DVec2::new(self.a * t.cos(), self.b * t.sin());
        self.c + DVec2::new(l.x * c - l.y * s, l.x * s + l.y * c)
    }
}

/// Largest distance from the fitted sides (sampled densely) to the true ellipse.
fn fit_error(fit: &ogm_mesh::BoundaryFit, e: &Ellipse) -> f64 {
    let mut worst: f64 = 0.0;
    for s in &fit.sides {
        for k in 0..=400 {
            let p = s.spline.eval(k as f64 / 400.0);
            worst = worst.max(e.distance(p));
        }
    }
    worst
}

fn check_ellipse(e: Ellipse, corner_tol: f64) {
    let m = mask(160, 140, |x, y| e.inside(x, y));
    let contour = trace_boundary(&m, &Default::default()).unwrap();
    let fit = fit_boundary(&contour, None, &BoundaryOptions::default()).unwrap();
    let err = fit_error(&fit, &e);
    assert!(err < 0.5, "fit is {err:.3} px from the true curve");
    for s in &fit.sides {
        assert!(s.max_error <= 0.5, "side error {}", s.max_error);
    }
    // Corners: at parametric angles −135°, −45°, 45°, 135° in the (u, v) frame; u is the
    // principal axis closer to the image x.
    let q = std::f64::consts::FRAC_PI_4;
    let expect = [-3.0 * q, -q, q, 3.0 * q].map(|t| e.point(t));
    for (k, (&got, &want)) in fit.corners.iter().zip(&expect).enumerate() {
        assert!(
            got.distance(want) < corner_tol,
            "corner {k} at {got:?}, expected {want:?}"
        );
    }
    // The Coons patch interpolates its four sides and is not mirrored.
    let p = &fit.patch;
    for k in 0..=20 {
        let t = k as f64 / 20.0;
        assert!(p.point(t, 0.0).distance(p.top().eval(t)) < 1e-9);
        assert!(p.point(t, 1.0).distance(p.bottom().eval(t)) < 1e-9);
        assert!(p.point(0.0, t).distance(p.left().eval(t)) < 1e-9);
        assert!(p.point(1.0, t).distance(p.right().eval(t)) < 1e-9);
        // Inside (at a corner of a smooth curve the sides are tangent: det = 0 there).
        for j in 0..20 {
            let (u, v) = ((k.min(19) as f64 + 0.5) / 20.0, (j as f64 + 0.5) / 20.0);
            let (_, du, dv) = p.eval_with_derivs(u, v);
            assert!(du.perp_dot(dv) > 0.0, "Jacobian not positive at ({u}, {v})");
        }
    }
}

#[test]
fn disk_fit_within_half_a_pixel_corners_on_the_diagonals() {
    check_ellipse(
        Ellipse {
            c: DVec2::new(80.3, 70.1),
            a: 40.0,
            b: 40.0,
            th: 0.0,
        },
        1.0,
    );
}

#[test]
fn ellipse_fit_within_half_a_pixel_corners_on_the_axes_box_diagonals() {
    check_ellipse(
        Ellipse {
            c: DVec2::new(79.6, 70.2),
            a: 60.0,
            b: 32.0,
            th: 0.0,
        },
        1.0,
    );
}

#[test]
fn rotated_ellipse_corners_turn_with_its_axes() {
    check_ellipse(
        Ellipse {
            c: DVec2::new(80.0, 70.0),
            a: 58.0,
            b: 30.0,
            th: 30f64.to_radians(),
        },
        1.0,
    );
}

fn disk(w: usize, h: usize, c: (f64, f64), r: f64) -> Mask {
    mask(w, h, |x, y| (x - c.0).hypot(y - c.1) < r)
}

#[test]
fn mesh_border_points_sit_on_the_sides_at_their_parameters() {
    let img = ramp(96, 80);
    let m = disk(96, 80, (48.0, 40.0), 30.0);
    let o = initial_object(&img, Some(&m), 5, 4).unwrap();
    let (cols, rows) = (o.mesh.cols(), o.mesh.rows());
    assert_eq!((cols, rows, o.us.len(), o.vs.len()), (5, 4, 6, 5));
    let b = &o.boundary;
    for i in 0..=cols {
        assert!(o.mesh.point(i, 0).pos.distance(b.top().eval(o.us[i])) < 1e-9);
        assert!(o.mesh.point(i, rows).pos.distance(b.bottom().eval(o.us[i])) < 1e-9);
    }
    for j in 0..=rows {
        assert!(o.mesh.point(0, j).pos.distance(b.left().eval(o.vs[j])) < 1e-9);
        assert!(o.mesh.point(cols, j).pos.distance(b.right().eval(o.vs[j])) < 1e-9);
    }
    // Every mesh point lies in or on the disk (within the fit tolerance).
    for q in o.mesh.points() {
        assert!(
            (q.pos - DVec2::new(48.0, 40.0)).length() < 30.5,
            "{:?}",
            q.pos
        );
    }
}

#[test]
fn boundary_colours_come_from_the_foreground_not_the_background() {
    // Red object on a blue background: a boundary point sampled from the raw image mixes
    // in blue; from the foreground estimate it stays red.
    let (w, h) = (80, 80);
    let m = disk(w, h, (40.0, 40.0), 25.0);
    let mut img = Image::new(w, h, 3);
    for y in 0..h {
        for x in 0..w {
            let c = if m.get(x, y) {
                [0.9, 0.1, 0.1]
            } else {
                [0.0, 0.0, 1.0]
            };
            img.pixel_mut(x, y).copy_from_slice(&c);
        }
    }
    let o = initial_object(&img, Some(&m), 4, 4).unwrap();
    let red = glam::DVec3::new(0.9, 0.1, 0.1);
    let mut raw_blue: f32 = 0.0;
    for j in [0, 4] {
        for i in 0..=4 {
            let q = o.mesh.point(i, j);
            assert!(
                q.color.distance(red) < 0.02,
                "border point ({i}, {j}) colour {:?}",
                q.color
            );
            let mut s = [0.0f32; 3];
            img.sample_bilinear(q.pos.x, q.pos.y, &mut s);
            raw_blue = raw_blue.max(s[2]);
        }
    }
    // The raw image does mix in the background there.
    assert!(raw_blue > 0.3, "raw samples are not mixed ({raw_blue})");
}

#[test]
fn holes_are_filled_with_a_warning_or_refused() {
    let img = ramp(80, 80);
    let ring = mask(80, 80, |x, y| {
        let r = (x - 40.0).hypot(y - 40.0);
        r < 30.0 && r > 8.0
    });
    let init = initial_object_with(
        &img,
        Some(&ring),
        &Guides::default(),
        &InitOptions::default(),
    )
    .unwrap();
    assert!(matches!(
        init.warnings.as_slice(),
        [InitWarning::HolesFilled { holes: 1, pixels }] if *pixels > 150
    ));
    assert_eq!(init.mask.unwrap().holes().len(), 0);
    let refuse = InitOptions {
        fill_holes: false,
        ..InitOptions::default()
    };
    let err = initial_object_with(&img, Some(&ring), &Guides::default(), &refuse).unwrap_err();
    assert!(
        matches!(err, MeshError::Object(ref m) if m.contains("hole")),
        "{err}"
    );
}

#[test]
fn a_mask_touching_the_border_warns_and_follows_the_edge() {
    let img = ramp(80, 60);
    let m = mask(80, 60, |x, y| (x - 10.0).hypot(y - 30.0) < 40.0);
    let init =
        initial_object_with(&img, Some(&m), &Guides::default(), &InitOptions::default()).unwrap();
    assert!(init.warnings.contains(&InitWarning::TouchesBorder));
    // The boundary never leaves the image by more than the fit tolerance.
    let fit = init.fit.unwrap();
    for s in &fit.sides {
        for k in 0..=100 {
            let p = s.spline.eval(k as f64 / 100.0);
            assert!(p.x > -0.5 && p.y > -0.5 && p.y < 60.5, "{p:?}");
        }
    }
}

#[test]
fn too_small_too_thin_and_several_parts_are_clear_errors() {
    let img = ramp(60, 60);
    let opts = InitOptions::default();
    let g = Guides::default();
    let tiny = disk(60, 60, (30.0, 30.0), 2.0);
    let e = initial_object_with(&img, Some(&tiny), &g, &opts).unwrap_err();
    assert!(e.to_string().contains("minimum"), "{e}");
    let thin = mask(60, 60, |x, y| {
        (10.0..50.0).contains(&x) && (29.0..31.0).contains(&y)
    });
    let e = initial_object_with(&img, Some(&thin), &g, &opts).unwrap_err();
    assert!(e.to_string().contains("too thin"), "{e}");
    // A small disk is fine for 2x2 but not for 40x40 patches.
    let small = disk(60, 60, (30.0, 30.0), 8.0);
    assert!(initial_object(&img, Some(&small), 2, 2).is_ok());
    let e = initial_object(&img, Some(&small), 40, 40).unwrap_err();
    assert!(e.to_string().contains("coarser grid"), "{e}");
    let two = mask(60, 60, |x, y| {
        (x - 15.0).hypot(y - 30.0) < 10.0 || (x - 45.0).hypot(y - 30.0) < 10.0
    });
    let e = initial_object(&img, Some(&two), 4, 4).unwrap_err();
    assert!(e.to_string().contains("2 separate parts"), "{e}");
    let empty = Mask::filled(60, 60, false);
    let e = initial_object(&img, Some(&empty), 4, 4).unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
}

#[test]
fn near_circles_keep_their_corners_on_the_image_diagonals() {
    // A disk stretched by 2 %: its principal axes are well defined in theory but the rule
    // keeps the image axes, so the split does not spin with the stretch direction.
    for th in [0.0f64, 0.4, 1.1] {
        let e = Ellipse {
            c: DVec2::new(60.0, 60.0),
            a: 40.8,
            b: 40.0,
            th,
        };
        let m = mask(120, 120, |x, y| e.inside(x, y));
        let c = trace_boundary(&m, &Default::default()).unwrap();
        let fit = fit_boundary(&c, None, &BoundaryOptions::default()).unwrap();
        assert_eq!(fit.axes.u, DVec2::X);
        let dirs = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        for (p, d) in fit.corners.iter().zip(dirs) {
            let dir = (*p - e.c).normalize();
            let want = DVec2::new(d.0, d.1).normalize();
            assert!(
                dir.dot(want) > 0.999,
                "corner {p:?} off the diagonal (θ = {th})"
            );
        }
    }
}

#[test]
fn user_corners_and_clicks_shape_the_mesh() {
    let img = ramp(100, 100);
    let m = disk(100, 100, (50.0, 50.0), 40.0);
    // Corners at the axis ends (given out of order): the diamond split.
    let corners =
        [(50.0, 90.0), (10.0, 50.0), (50.0, 10.0), (90.0, 50.0)].map(|(x, y)| DVec2::new(x, y));
    let g = Guides {
        corners: Some(corners),
        clicks: vec![ogm_mesh::Click {
            at: DVec2::new(55.0, 45.0),
            kind: ogm_mesh::LineKind::UV,
        }],
        ..Guides::default()
    };
    let opts = InitOptions {
        cols: 3,
        rows: 3,
        ..InitOptions::default()
    };
    let init = initial_object_with(&img, Some(&m), &g, &opts).unwrap();
    let o = &init.object;
    // Smallest x + y is (10, 50) or (50, 10): tie broken by smaller y → (50, 10) is TL.
    let [p00, p10, p01, p11] = o.boundary.corners();
    assert!(p00.distance(DVec2::new(50.0, 10.0)) < 1.0, "{p00:?}");
    assert!(p10.distance(DVec2::new(90.0, 50.0)) < 1.0, "{p10:?}");
    assert!(p11.distance(DVec2::new(50.0, 90.0)) < 1.0, "{p11:?}");
    assert!(p01.distance(DVec2::new(10.0, 50.0)) < 1.0, "{p01:?}");
    // The click added one u and one v line through it.
    assert_eq!((o.us.len(), o.vs.len()), (5, 5), "{:?}", init.warnings);
    let i =
        o.us.iter()
            .position(|&u| u != 0.0 && (u * 3.0).fract().abs() > 1e-9)
            .unwrap();
    let j =
        o.vs.iter()
            .position(|&v| v != 0.0 && (v * 3.0).fract().abs() > 1e-9)
            .unwrap();
    assert!(o.mesh.point(i, j).pos.distance(DVec2::new(55.0, 45.0)) < 1e-4);
}

#[test]
fn a_rectangles_corners_are_put_back_where_its_sides_meet() {
    // The contour is traced on the blurred mask, which cuts corners off by about a pixel;
    // the fit puts each back where its straight sides meet, whichever way the resampled
    // vertices fall (two of these four corners have no vertex on them).
    let m = mask(200, 150, |x, y| {
        (50.0..150.0).contains(&x) && (40.0..110.0).contains(&y)
    });
    let poly = trace_boundary(&m, &Default::default()).unwrap();
    let fit = fit_boundary(&poly, None, &BoundaryOptions::default()).unwrap();
    let want = [
        DVec2::new(50.0, 40.0),
        DVec2::new(150.0, 40.0),
        DVec2::new(150.0, 110.0),
        DVec2::new(50.0, 110.0),
    ];
    for (got, want) in fit.corners.iter().zip(want) {
        assert!(got.distance(want) < 0.01, "corner {got} instead of {want}");
    }
    // Every smoothed boundary point lies on the rectangle's border (within 0.1 px; the
    // traced corners were cut by 0.7 px).
    for p in &fit.smoothed {
        let d = (p.x - 50.0)
            .abs()
            .min((p.x - 150.0).abs())
            .min((p.y - 40.0).abs())
            .min((p.y - 110.0).abs());
        assert!(d < 0.1, "{p} is {d} px off the border");
    }
    // A rounded corner (a disk) has no sharp corner to put back: its fit stays on the circle.
    let round = disk(200, 150, (100.0, 75.0), 40.0);
    let poly = trace_boundary(&round, &Default::default()).unwrap();
    let fit = fit_boundary(&poly, None, &BoundaryOptions::default()).unwrap();
    for p in &fit.smoothed {
        let r = p.distance(DVec2::new(100.0, 75.0));
        assert!((r - 40.0).abs() < 0.3, "{p} at radius {r}");
    }
}

#[test]
fn a_rectangular_object_is_covered_to_its_corners() {
    // Before the corners were put back, each corner of a box lost 3–4 of its pixels to the
    // background (the render composited over black: 33.5 dB on this ramp).
    let img = ramp(200, 150);
    let m = mask(200, 150, |x, y| {
        (50.0..150.0).contains(&x) && (40.0..110.0).contains(&y)
    });
    let init =
        initial_object_with(&img, Some(&m), &Guides::default(), &InitOptions::default()).unwrap();
    let render = ogm_mesh::render(
        std::slice::from_ref(&init.object.mesh),
        &ogm_mesh::RenderOptions {
            width: 200,
            height: 150,
            ..Default::default()
        },
    )
    .unwrap();
    let uncovered = (0..150)
        .flat_map(|y| (0..200).map(move |x| (x, y)))
        .filter(|&(x, y)| m.get(x, y) && render.pixel(x, y)[3] < 0.5)
        .count();
    assert_eq!(uncovered, 0, "object pixels the mesh leaves uncovered");
}

#[test]
fn reduce_grid_meshes_what_is_too_small_for_the_grid_and_an_exact_grid_refuses_it() {
    let img = ramp(120, 80);
    let g = Guides::default();
    // Three small disks (about 80 px each): every part is under the 400 px a 10x10 grid
    // needs. The exact grid refuses them; as a most, each gets a grid its sides carry.
    let blobs = mask(120, 80, |x, y| {
        [(20.0, 20.0), (60.0, 40.0), (100.0, 60.0)]
            .iter()
            .any(|&(cx, cy)| (x - cx).hypot(y - cy) < 5.0)
    });
    let exact = InitOptions::default();
    let e = ogm_mesh::initial_objects(&img, std::slice::from_ref(&blobs), &g, &exact).unwrap_err();
    assert!(e.to_string().contains("a 10x10 grid"), "{e}");
    let most = InitOptions {
        reduce_grid: true,
        ..InitOptions::default()
    };
    let objects = ogm_mesh::initial_objects(&img, &[blobs], &g, &most).unwrap();
    assert_eq!(objects.len(), 3);
    for o in &objects {
        let (c, r) = (o.object.mesh.cols(), o.object.mesh.rows());
        assert!((1..10).contains(&c) && (1..10).contains(&r), "{c}x{r}");
        assert!(
            o.warnings
                .iter()
                .any(|w| matches!(w, InitWarning::GridReduced { from: (10, 10), .. })),
            "{:?}",
            o.warnings
        );
    }
    // The frame of a 6x4 image carries 3x2 patches of 2 px.
    let small = ramp(6, 4);
    assert!(initial_object_with(&small, None, &g, &exact).is_err());
    let frame = initial_object_with(&small, None, &g, &most).unwrap();
    assert_eq!((frame.object.mesh.cols(), frame.object.mesh.rows()), (3, 2));
    assert!(frame
        .warnings
        .iter()
        .any(|w| matches!(w, InitWarning::GridReduced { to: (3, 2), .. })));
}

#[test]
fn minor_warnings_are_told_apart_and_a_sliver_is_said_as_one() {
    use ogm_mesh::InitWarning;
    let side = |max_error| InitWarning::Tolerance {
        side: "top",
        max_error,
    };
    assert!(side(0.9).is_minor() && !side(3.0).is_minor());
    let fold = |fraction| InitWarning::Folded { fraction };
    assert!(fold(0.0003).is_minor() && !fold(0.03).is_minor() && !fold(0.005).is_minor());
    // It read "0.0 %" for the apple's mask.
    let said = fold(0.0003).to_string();
    assert!(
        said.contains("0.03 % of its parameters (a sliver along the outline)"),
        "{said}"
    );
    assert!(fold(0.03)
        .to_string()
        .contains("3.0 % of its parameters; give corners"));
    // A split object's part: corners are no remedy (they turn the split off).
    let part = InitWarning::PartFolded { fraction: 0.035 }.to_string();
    assert!(
        part.contains("3.5 % of its parameters after the object's split"),
        "{part}"
    );
    assert!(!part.contains("give corners"), "{part}");
    assert!(!InitWarning::HolesFilled {
        holes: 1,
        pixels: 9
    }
    .is_minor());
}

#[test]
fn convex_sharp_corners_become_patch_corners() {
    // A quarter disk cut out by the frame's bottom-left corner has three sharp corners: the
    // frame corner and the two points where the arc meets the frame. Each becomes a patch
    // corner, so no side's spline has to round one off (before, the automatic corners left
    // the frame corner and the arc's ends inside sides: `[0, 91] [41, 37] [113, 109]
    // [59, 150]`).
    let (w, h) = (200, 150);
    let m = mask(w, h, |x, y| {
        x * x + (y - 150.0) * (y - 150.0) < 120.0 * 120.0
    });
    let poly = trace_boundary(&m, &Default::default()).unwrap();
    let fit = fit_boundary(&poly, None, &BoundaryOptions::default()).unwrap();
    has_corners_at(
        &fit,
        &[
            DVec2::new(0.0, 30.0),
            DVec2::new(120.0, 150.0),
            DVec2::new(0.0, 150.0),
        ],
    );

    // A triangle has its three vertices as patch corners (the fourth on a side).
    let (a, b, c) = (
        DVec2::new(30.0, 130.0),
        DVec2::new(180.0, 120.0),
        DVec2::new(90.0, 20.0),
    );
    let inside = |x: f64, y: f64| {
        let p = DVec2::new(x, y);
        let s = |u: DVec2, v: DVec2| (v - u).perp_dot(p - u);
        let (d1, d2, d3) = (s(a, b), s(b, c), s(c, a));
        (d1 >= 0.0 && d2 >= 0.0 && d3 >= 0.0) || (d1 <= 0.0 && d2 <= 0.0 && d3 <= 0.0)
    };
    let poly = trace_boundary(&mask(w, h, inside), &Default::default()).unwrap();
    let fit = fit_boundary(&poly, None, &BoundaryOptions::default()).unwrap();
    has_corners_at(&fit, &[a, b, c]);
}

/// Asserts that a patch corner of `fit` lies within 1.5 px of each point of `want`.
fn has_corners_at(fit: &ogm_mesh::BoundaryFit, want: &[DVec2]) {
    for &p in want {
        let d = fit
            .corners
            .iter()
            .map(|c| c.distance(p))
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1.5, "no corner at {p}: {:?}", fit.corners);
    }
}
