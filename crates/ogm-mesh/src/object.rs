//! [`MeshObject`]: a mesh together with the boundary it is fitted inside.

use ogm_geom::CoonsPatch;

use crate::GradientMesh;

/// A gradient mesh and the four boundary splines its border points slide along during the
/// fit (paper Sec. 4.1, boundary constraint).
///
/// The boundary is a [`CoonsPatch`]: its `top` side (the mesh's `v = 0` border) and `bottom`
/// side (`v = 1`) are parametrised by `u`, its `left` (`u = 0`) and `right` (`u = 1`) sides
/// by `v`. Border point `(i, 0)` sits on `top` at parameter `us[i]`, `(i, rows)` on `bottom`
/// at `us[i]`, `(0, j)` on `left` at `vs[j]`, `(cols, j)` on `right` at `vs[j]` — the mesh
/// lines' parameters when the mesh was built with [`GradientMesh::from_surface`] on this
/// Coons patch. The four corners are the sides' ends and stay there.
#[derive(Clone, Debug)]
pub struct MeshObject {
    /// The mesh.
    pub mesh: GradientMesh,
    /// The boundary splines (the Coons patch the mesh was built on).
    pub boundary: CoonsPatch,
    /// Parameters of the mesh columns on `top`/`bottom` (`cols + 1` values, 0 to 1).
    pub us: Vec<f64>,
    /// Parameters of the mesh rows on `left`/`right` (`rows + 1` values, 0 to 1).
    pub vs: Vec<f64>,
}
