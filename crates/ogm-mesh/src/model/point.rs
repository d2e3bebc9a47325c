//! [`ControlPoint`]: the variables one mesh point carries (paper Sec. 3.1, 4.1).

use glam::{DVec2, DVec3};

/// One control point of a gradient mesh.
///
/// ```text
///                      α_v·m_v  (handle into the patch above, the −v side)
///                         ↑
///   α_u·m_u  ←──────────  q  ──────────→  m_u      (u grows to the right, v downwards)
///   (−u side)             │                (+u side)
///                         ↓
///                        m_v  (handle into the patch below, the +v side)
/// ```
///
/// **The α convention** (the paper leaves the side open; its boundary formula
/// `m_u = S'(t)(t_{q+1} − t_q)`, `α_u = (t_q − t_{q−1})/(t_{q+1} − t_q)` fixes it): the patch
/// on the `+u` side of `q` (where `q` is the patch's `u = 0` corner) uses the tangent `m_u`;
/// the patch on the `−u` side (where `q` is its `u = 1` corner) uses `α_u·m_u`. Likewise
/// `m_v`/`α_v·m_v` below/above, and the colour derivatives `c_u`, `c_v` are scaled by the
/// same `α_u`, `α_v`. Both sides' tangents thus point the same way (G1 across the mesh line
/// at `q`); with `α = 1` the two patches are C1 in the plain sense. `docs/model.md` gives
/// the continuity this buys, and the tests check it.
///
/// Twists (`m_uv`, `c_uv`) are zero in every mesh the fit makes (the paper's choice); they
/// exist so that mesh-line insertion can split patches exactly. In a quadrant of `q`, the
/// twist is `m_uv` scaled by `α_u` on the `−u` side and by `α_v` on the `−v` side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlPoint {
    /// Position `(x, y)` in image coordinates (pixels, y down).
    pub pos: DVec2,
    /// Tangent along `u`, as seen from the patch on the `+u` side.
    pub m_u: DVec2,
    /// Tangent along `v`, as seen from the patch on the `+v` side.
    pub m_v: DVec2,
    /// Scale of the `u` tangent on the `−u` side.
    pub alpha_u: f64,
    /// Scale of the `v` tangent on the `−v` side.
    pub alpha_v: f64,
    /// RGB colour, components nominally in `[0, 1]` (the image's stored values).
    pub color: DVec3,
    /// Colour derivative along `u` (`+u` side).
    pub c_u: DVec3,
    /// Colour derivative along `v` (`+v` side).
    pub c_v: DVec3,
    /// Geometric twist `∂²m/∂u∂v` in the `(+u, +v)` quadrant (zero unless split).
    pub m_uv: DVec2,
    /// Colour twist `∂²f/∂u∂v` in the `(+u, +v)` quadrant (zero unless split).
    pub c_uv: DVec3,
}

impl Default for ControlPoint {
    fn default() -> Self {
        Self {
            pos: DVec2::ZERO,
            m_u: DVec2::ZERO,
            m_v: DVec2::ZERO,
            alpha_u: 1.0,
            alpha_v: 1.0,
            color: DVec3::ZERO,
            c_u: DVec3::ZERO,
            c_v: DVec3::ZERO,
            m_uv: DVec2::ZERO,
            c_uv: DVec3::ZERO,
        }
    }
}

impl ControlPoint {
    /// This point with `u` and `v` exchanged (tangents, scales and colour derivatives
    /// swap; position, colour and twists stay).
    pub fn transposed(&self) -> Self {
        Self {
            m_u: self.m_v,
            m_v: self.m_u,
            alpha_u: self.alpha_v,
            alpha_v: self.alpha_u,
            c_u: self.c_v,
            c_v: self.c_u,
            ..*self
        }
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.pos.is_finite()
            && self.m_u.is_finite()
            && self.m_v.is_finite()
            && self.alpha_u.is_finite()
            && self.alpha_v.is_finite()
            && self.color.is_finite()
            && self.c_u.is_finite()
            && self.c_v.is_finite()
            && self.m_uv.is_finite()
            && self.c_uv.is_finite()
    }
}
