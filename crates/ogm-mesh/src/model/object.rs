//! [`MeshObject`]: a mesh together with the boundary it is fitted inside.

use ogm_geom::CoonsPatch;

use crate::GradientMesh;

/// A gradient mesh and the four boundary splines its border points slide along during the
/// fit (paper Sec. 4.1, boundary constraint).
///
/// The boundary is a [`CoonsPatch`]: its `top` side (the mesh's `v = 0` border) and `bottom`
/// side (`v = 1`) are parametrised by `u`, its `left` (`u = 0`) and `right` (`u = 1`) sides
/// by `v`. Border point `(i, 0)` sits on `top` at parameter `us[i]`, `(i, rows)` on `bottom`
/// at `us_bottom[i]`, `(0, j)` on `left` at `vs[j]`, `(cols, j)` on `right` at
/// `vs_right[j]`. A mesh built with [`GradientMesh::from_surface`] on this Coons patch has
/// `us_bottom = us` and `vs_right = vs` (the mesh lines' parameters, see
/// [`MeshObject::new`]); the fit moves each side's points independently. The four corners
/// are the sides' ends and stay there.
#[derive(Clone, Debug)]
pub struct MeshObject {
    /// The mesh.
    pub mesh: GradientMesh,
    /// The boundary splines (the Coons patch the mesh was built on).
    pub boundary: CoonsPatch,
    /// Parameters of the border points on `top` (`cols + 1` values, 0 to 1).
    pub us: Vec<f64>,
    /// Parameters of the border points on `left` (`rows + 1` values, 0 to 1).
    pub vs: Vec<f64>,
    /// Parameters of the border points on `bottom` (`cols + 1` values, 0 to 1).
    pub us_bottom: Vec<f64>,
    /// Parameters of the border points on `right` (`rows + 1` values, 0 to 1).
    pub vs_right: Vec<f64>,
}

impl MeshObject {
    /// A mesh built on `boundary` with mesh lines at `us` (columns) and `vs` (rows), so that
    /// opposite sides share their parameters.
    pub fn new(mesh: GradientMesh, boundary: CoonsPatch, us: Vec<f64>, vs: Vec<f64>) -> Self {
        Self {
            mesh,
            boundary,
            us_bottom: us.clone(),
            vs_right: vs.clone(),
            us,
            vs,
        }
    }
}
