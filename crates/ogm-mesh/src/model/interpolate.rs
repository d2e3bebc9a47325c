//! Linear interpolation of two meshes (or artworks) of the same topology, as the paper
//! animates key frames (Sun et al. 2007, Fig. 9): [`interpolate`], [`interpolate_artwork`],
//! and the typed error for meshes that cannot be matched ([`TopologyMismatch`]).
//!
//! **The formula.** For `t ∈ [0, 1]` every number of every control point is interpolated
//! on its own, `x(t) = x_a + t·(x_b − x_a)` (computed so: a number the keys share is kept
//! exactly in every frame, and `t = 0`, `t = 1` give the keys bit for bit): position,
//! tangents `m_u`, `m_v`, their scales `α_u`, `α_v`, colour, colour derivatives and twists. The tangent on a point's `−u` side
//! is `α_u(t)·m_u(t)`, the product of two interpolations: it is exact at `t = 0` and `t = 1`,
//! and since both sides use the same direction `m_u(t)` with `α_u(t) > 0` (when both keys'
//! are), every frame keeps the G1 continuity across mesh lines that the keys have.
//! Interpolating `α_u·m_u` as a number of its own would break it. Point `(i, j)` of one key
//! is matched with point `(i, j)` of the other; the topology (meshes, grids, canvas) must
//! be the same.

use crate::{Artwork, ControlPoint, GradientMesh};

/// Why two meshes or artworks cannot be interpolated.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TopologyMismatch {
    /// The artworks hold different numbers of meshes.
    #[error("the first has {a} mesh(es), the second {b}")]
    MeshCount {
        /// Meshes of the first.
        a: usize,
        /// Meshes of the second.
        b: usize,
    },
    /// A mesh's grid differs between the two.
    #[error("mesh {} is {}x{} patches in the first, {}x{} in the second", .mesh + 1, .a.0, .a.1, .b.0, .b.1)]
    Grid {
        /// The mesh, counted from 0 in paint order.
        mesh: usize,
        /// Columns × rows of the first.
        a: (usize, usize),
        /// Columns × rows of the second.
        b: (usize, usize),
    },
    /// The canvases differ in size.
    #[error("the first canvas is {}x{}, the second {}x{}", .a.0, .a.1, .b.0, .b.1)]
    Canvas {
        /// Width × height of the first.
        a: (u32, u32),
        /// Width × height of the second.
        b: (u32, u32),
    },
}

fn lerp_point(a: &ControlPoint, b: &ControlPoint, t: f64) -> ControlPoint {
    ControlPoint {
        pos: a.pos + (b.pos - a.pos) * t,
        m_u: a.m_u + (b.m_u - a.m_u) * t,
        m_v: a.m_v + (b.m_v - a.m_v) * t,
        alpha_u: a.alpha_u + (b.alpha_u - a.alpha_u) * t,
        alpha_v: a.alpha_v + (b.alpha_v - a.alpha_v) * t,
        color: a.color + (b.color - a.color) * t,
        c_u: a.c_u + (b.c_u - a.c_u) * t,
        c_v: a.c_v + (b.c_v - a.c_v) * t,
        m_uv: a.m_uv + (b.m_uv - a.m_uv) * t,
        c_uv: a.c_uv + (b.c_uv - a.c_uv) * t,
    }
}

/// The mesh `(1 − t)·a + t·b` (module docs), or why the grids do not match (reported as
/// mesh 0). `t` outside `[0, 1]` extrapolates.
pub fn interpolate(
    a: &GradientMesh,
    b: &GradientMesh,
    t: f64,
) -> Result<GradientMesh, TopologyMismatch> {
    interpolate_mesh(0, a, b, t)
}

fn interpolate_mesh(
    mesh: usize,
    a: &GradientMesh,
    b: &GradientMesh,
    t: f64,
) -> Result<GradientMesh, TopologyMismatch> {
    if (a.cols(), a.rows()) != (b.cols(), b.rows()) {
        return Err(TopologyMismatch::Grid {
            mesh,
            a: (a.cols(), a.rows()),
            b: (b.cols(), b.rows()),
        });
    }
    // Ends are the keys themselves, bit for bit.
    if t == 0.0 {
        return Ok(a.clone());
    }
    if t == 1.0 {
        return Ok(b.clone());
    }
    let points = a
        .points()
        .iter()
        .zip(b.points())
        .map(|(p, q)| lerp_point(p, q, t))
        .collect();
    Ok(GradientMesh::try_new(a.cols(), a.rows(), points).expect("the grid of a valid mesh"))
}

/// The artwork `(1 − t)·a + t·b`: each mesh interpolated with its counterpart
/// ([`interpolate`]); the canvas, the number of meshes and every grid must be the same.
pub fn interpolate_artwork(a: &Artwork, b: &Artwork, t: f64) -> Result<Artwork, TopologyMismatch> {
    check_topology(a, b)?;
    let meshes = a
        .meshes
        .iter()
        .zip(&b.meshes)
        .enumerate()
        .map(|(k, (p, q))| interpolate_mesh(k, p, q, t))
        .collect::<Result<_, _>>()?;
    Ok(Artwork {
        width: a.width,
        height: a.height,
        meshes,
    })
}

/// Whether `a` and `b` can be interpolated: the same canvas, the same number of meshes, the
/// same grid for each (the first difference found, in that order).
pub fn check_topology(a: &Artwork, b: &Artwork) -> Result<(), TopologyMismatch> {
    if a.meshes.len() != b.meshes.len() {
        return Err(TopologyMismatch::MeshCount {
            a: a.meshes.len(),
            b: b.meshes.len(),
        });
    }
    for (k, (p, q)) in a.meshes.iter().zip(&b.meshes).enumerate() {
        if (p.cols(), p.rows()) != (q.cols(), q.rows()) {
            return Err(TopologyMismatch::Grid {
                mesh: k,
                a: (p.cols(), p.rows()),
                b: (q.cols(), q.rows()),
            });
        }
    }
    if (a.width, a.height) != (b.width, b.height) {
        return Err(TopologyMismatch::Canvas {
            a: (a.width, a.height),
            b: (b.width, b.height),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples;
    use glam::DVec2;

    fn moved(mesh: &GradientMesh, by: DVec2, dc: f64) -> GradientMesh {
        let mut m = mesh.clone();
        for p in m.points_mut() {
            p.pos += by;
            p.m_u *= 1.5;
            p.alpha_u = 2.0;
            p.color += glam::DVec3::splat(dc);
        }
        m
    }

    #[test]
    fn the_ends_are_the_keys_and_the_middle_is_the_mean() {
        let a = samples::curved(3, 2, 30.0);
        let b = moved(&a, DVec2::new(4.0, -2.0), 0.2);
        assert_eq!(interpolate(&a, &b, 0.0).unwrap(), a);
        assert_eq!(interpolate(&a, &b, 1.0).unwrap(), b);
        let mid = interpolate(&a, &b, 0.5).unwrap();
        for ((p, q), m) in a.points().iter().zip(b.points()).zip(mid.points()) {
            assert!((m.pos - (p.pos + q.pos) / 2.0).length() < 1e-12);
            assert!((m.m_u - (p.m_u + q.m_u) / 2.0).length() < 1e-12);
            assert!((m.alpha_u - (p.alpha_u + q.alpha_u) / 2.0).abs() < 1e-12);
            assert!((m.color - (p.color + q.color) / 2.0).length() < 1e-12);
        }
        // The mean of a key with itself is the key.
        assert_eq!(interpolate(&a, &a, 0.3).unwrap(), a);
    }

    #[test]
    fn different_topologies_are_refused_by_what_differs() {
        let a = Artwork::single(40, 40, samples::curved(4, 3, 40.0));
        let b = Artwork::single(40, 40, samples::curved(3, 3, 40.0));
        assert_eq!(
            interpolate_artwork(&a, &b, 0.5).unwrap_err(),
            TopologyMismatch::Grid {
                mesh: 0,
                a: (4, 3),
                b: (3, 3)
            }
        );
        let two = Artwork {
            meshes: vec![a.meshes[0].clone(), a.meshes[0].clone()],
            ..a.clone()
        };
        assert_eq!(
            interpolate_artwork(&a, &two, 0.5).unwrap_err(),
            TopologyMismatch::MeshCount { a: 1, b: 2 }
        );
        let wide = Artwork {
            width: 50,
            ..a.clone()
        };
        let e = interpolate_artwork(&a, &wide, 0.5).unwrap_err();
        assert_eq!(e.to_string(), "the first canvas is 40x40, the second 50x40");
    }
}
