//! The mesh model: the α convention's continuity, construction from a surface, insertion.

use glam::{DVec2, DVec3};
use ogm_geom::{Corner, FergusonPatch, Surface};
use ogm_mesh::{render, samples, GradientMesh, RenderOptions};

/// A rectangle as a surface (bilinear).
struct Rect(DVec2, DVec2);

impl Surface for Rect {
    fn point(&self, u: f64, v: f64) -> DVec2 {
        self.0 + (self.1 - self.0) * DVec2::new(u, v)
    }
    fn du(&self, _: f64, _: f64) -> DVec2 {
        DVec2::new(self.1.x - self.0.x, 0.0)
    }
    fn dv(&self, _: f64, _: f64) -> DVec2 {
        DVec2::new(0.0, self.1.y - self.0.y)
    }
}

#[test]
fn neighbouring_patches_are_g1_and_c1_after_reparametrisation() {
    let mesh = samples::uneven(200.0);
    // Across every interior vertical mesh line: the shared edge coincides, and at each
    // point on it ∂m/∂u (and ∂f/∂u) of the left patch is α_u·(that of the right patch) at
    // the corners — exactly the α convention.
    for r in 0..mesh.rows() {
        for c in 0..mesh.cols() - 1 {
            let (gl, gr) = (mesh.patch_geometry(c, r), mesh.patch_geometry(c + 1, r));
            let (fl, fr) = (mesh.patch_color(c, r), mesh.patch_color(c + 1, r));
            for k in 0..=10 {
                let v = k as f64 / 10.0;
                assert!((gl.eval(1.0, v) - gr.eval(0.0, v)).length() < 1e-9);
                assert!((fl.eval(1.0, v) - fr.eval(0.0, v)).length() < 1e-12);
            }
            for b in 0..2 {
                let q = mesh.point(c + 1, r + b);
                let v = b as f64;
                let (dl, dr) = (gl.deriv_u(1.0, v), gr.deriv_u(0.0, v));
                assert!((dl - dr * q.alpha_u).length() < 1e-9 * dr.length().max(1.0));
                assert!(
                    dl.perp_dot(dr).abs() < 1e-9 * dl.length() * dr.length(),
                    "same direction"
                );
                let (cl, cr) = (fl.deriv_u(1.0, v), fr.deriv_u(0.0, v));
                assert!((cl - cr * q.alpha_u).length() < 1e-12);
                // Colour gradient along the line, per unit of arc: the same on both sides,
                // so the rendered image is differentiable across the line at the point.
                let (gl_rate, gr_rate) = (cl / dl.length(), cr / dr.length());
                assert!((gl_rate - gr_rate).length() < 1e-12);
            }
        }
    }
}

#[test]
fn alpha_one_gives_c1_along_the_whole_edge() {
    let mesh = samples::curved(3, 2, 100.0);
    for r in 0..mesh.rows() {
        for c in 0..mesh.cols() - 1 {
            let (gl, gr) = (mesh.patch_geometry(c, r), mesh.patch_geometry(c + 1, r));
            for k in 0..=20 {
                let v = k as f64 / 20.0;
                assert!((gl.deriv_u(1.0, v) - gr.deriv_u(0.0, v)).length() < 1e-9);
            }
        }
    }
}

#[test]
fn a_mesh_from_a_surface_interpolates_it() {
    let rect = Rect(DVec2::new(2.0, 3.0), DVec2::new(50.0, 40.0));
    let mesh =
        GradientMesh::even(&rect, 4, 3, |p| DVec3::new(p.x / 50.0, p.y / 40.0, 0.5)).unwrap();
    assert_eq!((mesh.cols(), mesh.rows(), mesh.points().len()), (4, 3, 20));
    for j in 0..=3 {
        for i in 0..=4 {
            let (u, v) = (i as f64 / 4.0, j as f64 / 3.0);
            let q = mesh.point(i, j);
            assert!((q.pos - rect.point(u, v)).length() < 1e-12);
            assert_eq!((q.alpha_u, q.alpha_v), (1.0, 1.0));
        }
    }
    // A bilinear surface and a linear colour ramp are reproduced exactly inside patches
    // (monotone slopes of linear data are the line's slope).
    let g = mesh.patch_geometry(1, 1);
    let f = mesh.patch_color(1, 1);
    let p = g.eval(0.3, 0.6);
    assert!((p - rect.point(0.25 + 0.3 / 4.0, 1.0 / 3.0 + 0.6 / 3.0)).length() < 1e-9);
    assert!((f.eval(0.3, 0.6) - DVec3::new(p.x / 50.0, p.y / 40.0, 0.5)).length() < 1e-9);
}

#[test]
fn bad_grids_and_knots_are_errors() {
    let rect = Rect(DVec2::ZERO, DVec2::ONE);
    assert!(GradientMesh::even(&rect, 0, 3, |_| DVec3::ZERO).is_err());
    assert!(
        GradientMesh::from_surface(&rect, &[0.0, 0.5, 0.5, 1.0], &[0.0, 1.0], |_| DVec3::ZERO)
            .is_err()
    );
    assert!(GradientMesh::from_surface(&rect, &[0.1, 1.0], &[0.0, 1.0], |_| DVec3::ZERO).is_err());
    assert!(GradientMesh::try_new(2, 2, vec![Default::default(); 8]).is_err());
    let mut m = samples::curved(2, 2, 10.0);
    assert!(m.insert_u_line(2, 0.5).is_err());
    assert!(m.insert_u_line(0, 1.0).is_err());
    assert!(m.insert_v_line(0, 0.0).is_err());
}

fn max_patch_difference(
    a: &FergusonPatch<DVec2>,
    b: &FergusonPatch<DVec2>,
    ab: (f64, f64),
    n: usize,
) -> f64 {
    // a restricted to [ab.0, ab.1] in u versus b over [0, 1].
    let mut worst = 0.0f64;
    for i in 0..=n {
        for j in 0..=n {
            let (s, v) = (i as f64 / n as f64, j as f64 / n as f64);
            let u = ab.0 + (ab.1 - ab.0) * s;
            worst = worst.max((a.eval(u, v) - b.eval(s, v)).length());
        }
    }
    worst
}

#[test]
fn inserting_a_u_line_splits_patches_exactly() {
    let base = samples::uneven(240.0);
    let mut split = base.clone();
    split.insert_u_line(1, 0.37).unwrap();
    assert_eq!(split.cols(), base.cols() + 1);
    for r in 0..base.rows() {
        let whole = base.patch_geometry(1, r);
        let left = split.patch_geometry(1, r);
        let right = split.patch_geometry(2, r);
        assert!(max_patch_difference(&whole, &left, (0.0, 0.37), 12) < 1e-9);
        assert!(max_patch_difference(&whole, &right, (0.37, 1.0), 12) < 1e-9);
        // The other columns' patches are unchanged (to rounding of α·m_u products).
        assert!(
            max_patch_difference(
                &base.patch_geometry(0, r),
                &split.patch_geometry(0, r),
                (0.0, 1.0),
                8
            ) < 1e-9
        );
        assert!(
            max_patch_difference(
                &base.patch_geometry(3, r),
                &split.patch_geometry(4, r),
                (0.0, 1.0),
                8
            ) < 1e-9
        );
    }
}

#[test]
fn inserting_lines_leaves_the_render_unchanged() {
    let base = samples::uneven(96.0);
    let mut split = base.clone();
    split.insert_u_line(2, 0.5).unwrap();
    split.insert_v_line(0, 0.3).unwrap();
    split.insert_v_line(3, 0.8).unwrap();
    assert_eq!(
        (split.cols(), split.rows()),
        (base.cols() + 1, base.rows() + 2)
    );
    let opts = RenderOptions::at_scale(96, 96, 1.0);
    let a = render(&[base], &opts).unwrap();
    let b = render(&[split], &opts).unwrap();
    let worst = a
        .data()
        .iter()
        .zip(b.data())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    // Up to float rounding: the same surface, tessellated differently, so the edge
    // coverage of boundary pixels may differ by the outline's chord error, but colours
    // of interior pixels agree to rounding.
    let mut interior = 0.0f32;
    for (pa, pb) in a.data().chunks_exact(4).zip(b.data().chunks_exact(4)) {
        if pa[3] == 1.0 && pb[3] == 1.0 {
            for c in 0..3 {
                interior = interior.max((pa[c] - pb[c]).abs());
            }
        }
    }
    assert!(interior < 1e-5, "interior colours changed by {interior}");
    assert!(worst < 0.02, "boundary coverage changed by {worst}");
}

#[test]
fn twists_survive_a_bezier_round_trip_of_a_split_patch() {
    let mut mesh = samples::curved(2, 2, 50.0);
    mesh.insert_u_line(0, 0.4).unwrap();
    let g = mesh.patch_geometry(0, 0);
    assert!(
        g.corners
            .iter()
            .any(|c: &Corner<DVec2>| c.twist.length() > 1e-6),
        "a split makes twists"
    );
    let back = FergusonPatch::from_bezier(&g.to_bezier());
    assert!(max_patch_difference(&g, &back, (0.0, 1.0), 8) < 1e-9);
}

#[test]
fn mapping_the_geometry_maps_every_patch_exactly() {
    let base = samples::uneven(240.0);
    let (s, t) = (DVec2::new(2.5, 0.75), DVec2::new(-3.0, 7.0));
    let mut mapped = base.clone();
    mapped.map_geometry(s, t);
    for r in 0..base.rows() {
        for c in 0..base.cols() {
            let (a, b) = (base.patch_geometry(c, r), mapped.patch_geometry(c, r));
            for i in 0..=8 {
                for j in 0..=8 {
                    let (u, v) = (i as f64 / 8.0, j as f64 / 8.0);
                    assert!((a.eval(u, v) * s + t - b.eval(u, v)).length() < 1e-9);
                }
            }
        }
    }
    assert!(base
        .points()
        .iter()
        .zip(mapped.points())
        .all(|(p, q)| p.color == q.color && p.c_u == q.c_u && p.alpha_v == q.alpha_v));
}
