//! [`Surface`]: a parametric map `(u, v) ∈ [0, 1]² → ℝ²` with first derivatives, the
//! capability that point inversion and mesh construction need.

use glam::DVec2;

use crate::FergusonPatch;

/// A planar parametric surface over the unit square.
pub trait Surface {
    /// The point at `(u, v)`.
    fn point(&self, u: f64, v: f64) -> DVec2;
    /// `∂/∂u` at `(u, v)`.
    fn du(&self, u: f64, v: f64) -> DVec2;
    /// `∂/∂v` at `(u, v)`.
    fn dv(&self, u: f64, v: f64) -> DVec2;
}

impl Surface for FergusonPatch<DVec2> {
    fn point(&self, u: f64, v: f64) -> DVec2 {
        self.eval(u, v)
    }
    fn du(&self, u: f64, v: f64) -> DVec2 {
        self.deriv_u(u, v)
    }
    fn dv(&self, u: f64, v: f64) -> DVec2 {
        self.deriv_v(u, v)
    }
}
