//! [`FergusonPatch`]: the bicubic Hermite (Ferguson) patch of paper Eq. 2–3.
//!
//! ```text
//!  v
//!  ↓  corner 0 (u=0,v=0) ──── m_u ───→ corner 1 (u=1,v=0)
//!     │ m_v                              │
//!     ↓                                  ↓
//!     corner 2 (u=0,v=1) ──────────────→ corner 3 (u=1,v=1)
//! ```
//!
//! With `U = [1 u u² u³]`, `V = [1 v v² v³]` and the corrected Hermite matrix `C`
//! ([`crate::hermite::HERMITE_MATRIX`]):
//!
//! ```text
//! m(u, v) = U · C · Q · Cᵀ · Vᵀ,
//!       ⎡ m⁰   m²   m_v⁰  m_v² ⎤
//!   Q = ⎢ m¹   m³   m_v¹  m_v³ ⎥     (corner k = a + 2b at u = a, v = b)
//!       ⎢ m_u⁰ m_u² m_uv⁰ m_uv²⎥
//!       ⎣ m_u¹ m_u³ m_uv¹ m_uv³⎦
//! ```
//!
//! Equivalently `m(u,v) = Σ_k Σ_{i,j} H_{i,a_k}(u) H_{j,b_k}(v) Q_k`, a weighted sum of
//! the 16 corner data; [`PatchWeights`] holds those weights, which are what Jacobians of
//! anything linear in the corner data need. The same formula carries colours (Eq. 3).
//! Twists `m_uv` are usually zero (the paper's choice); they are kept so that Bézier
//! patches and split patches convert exactly.

use crate::hermite::{basis, basis_deriv, basis_deriv2};
use crate::Vector;

/// The data of one patch corner: value, `∂/∂u`, `∂/∂v` and twist `∂²/∂u∂v`, all as seen
/// from inside this patch (its own `[0, 1]²` parametrisation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Corner<T> {
    /// The value at the corner (a position, a colour).
    pub p: T,
    /// `∂/∂u` at the corner.
    pub du: T,
    /// `∂/∂v` at the corner.
    pub dv: T,
    /// `∂²/∂u∂v` at the corner.
    pub twist: T,
}

/// A bicubic Hermite (Ferguson) patch over `(u, v) ∈ [0, 1]²`.
///
/// `corners[a + 2b]` is the corner at `u = a`, `v = b`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FergusonPatch<T> {
    /// The four corners, in the order `(0,0) (1,0) (0,1) (1,1)`.
    pub corners: [Corner<T>; 4],
}

/// The weights with which the 16 corner data combine into a value (or a derivative) at one
/// `(u, v)`: `value = Σ_k p[k]·P_k + du[k]·DU_k + dv[k]·DV_k + twist[k]·T_k`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PatchWeights {
    /// Weights of the corner values.
    pub p: [f64; 4],
    /// Weights of the corner `∂/∂u`.
    pub du: [f64; 4],
    /// Weights of the corner `∂/∂v`.
    pub dv: [f64; 4],
    /// Weights of the corner twists.
    pub twist: [f64; 4],
}

impl PatchWeights {
    /// The weights for the tensor product of a `u`-basis and a `v`-basis, each given as
    /// `[h00, h01, h10, h11]` (or their derivatives).
    #[inline]
    pub fn tensor(bu: [f64; 4], bv: [f64; 4]) -> Self {
        let mut w = Self::default();
        for k in 0..4 {
            let (a, b) = (k & 1, k >> 1);
            w.p[k] = bu[a] * bv[b];
            w.du[k] = bu[2 + a] * bv[b];
            w.dv[k] = bu[a] * bv[2 + b];
            w.twist[k] = bu[2 + a] * bv[2 + b];
        }
        w
    }

    /// Weights of `m(u, v)`.
    #[inline]
    pub fn value(u: f64, v: f64) -> Self {
        Self::tensor(basis(u), basis(v))
    }

    /// Weights of `∂m/∂u (u, v)`.
    #[inline]
    pub fn deriv_u(u: f64, v: f64) -> Self {
        Self::tensor(basis_deriv(u), basis(v))
    }

    /// Weights of `∂m/∂v (u, v)`.
    #[inline]
    pub fn deriv_v(u: f64, v: f64) -> Self {
        Self::tensor(basis(u), basis_deriv(v))
    }

    /// Weights of `∂²m/∂u² (u, v)`.
    #[inline]
    pub fn deriv_uu(u: f64, v: f64) -> Self {
        Self::tensor(basis_deriv2(u), basis(v))
    }

    /// Weights of `∂²m/∂v² (u, v)`.
    #[inline]
    pub fn deriv_vv(u: f64, v: f64) -> Self {
        Self::tensor(basis(u), basis_deriv2(v))
    }

    /// Weights of `∂²m/∂u∂v (u, v)`.
    #[inline]
    pub fn deriv_uv(u: f64, v: f64) -> Self {
        Self::tensor(basis_deriv(u), basis_deriv(v))
    }
}

impl<T: Vector> FergusonPatch<T> {
    /// A patch from its four corners (order `(0,0) (1,0) (0,1) (1,1)`).
    pub fn new(corners: [Corner<T>; 4]) -> Self {
        Self { corners }
    }

    /// Applies weights to the corner data.
    #[inline]
    pub fn combine(&self, w: &PatchWeights) -> T {
        let mut acc = T::default();
        for (k, c) in self.corners.iter().enumerate() {
            acc = acc + c.p * w.p[k] + c.du * w.du[k] + c.dv * w.dv[k] + c.twist * w.twist[k];
        }
        acc
    }

    /// `m(u, v)`.
    pub fn eval(&self, u: f64, v: f64) -> T {
        self.combine(&PatchWeights::value(u, v))
    }

    /// `∂m/∂u (u, v)`.
    pub fn deriv_u(&self, u: f64, v: f64) -> T {
        self.combine(&PatchWeights::deriv_u(u, v))
    }

    /// `∂m/∂v (u, v)`.
    pub fn deriv_v(&self, u: f64, v: f64) -> T {
        self.combine(&PatchWeights::deriv_v(u, v))
    }

    /// The same surface as a tensor-product cubic Bézier patch (exact).
    ///
    /// Edge handles sit a third of the corner tangent from the corner (`p ± m/3`);
    /// interior points add a ninth of the twist: `b₁₁ = p + m_u/3 + m_v/3 + m_uv/9` at
    /// corner 0 and likewise, with signs flipped for tangents pointing into the patch from
    /// the far side, at the other three.
    pub fn to_bezier(&self) -> BezierPatch<T> {
        let t = 1.0 / 3.0;
        let n = 1.0 / 9.0;
        let [c0, c1, c2, c3] = self.corners;
        let mut b = [[T::default(); 4]; 4];
        b[0][0] = c0.p;
        b[0][3] = c1.p;
        b[3][0] = c2.p;
        b[3][3] = c3.p;
        b[0][1] = c0.p + c0.du * t;
        b[0][2] = c1.p - c1.du * t;
        b[3][1] = c2.p + c2.du * t;
        b[3][2] = c3.p - c3.du * t;
        b[1][0] = c0.p + c0.dv * t;
        b[2][0] = c2.p - c2.dv * t;
        b[1][3] = c1.p + c1.dv * t;
        b[2][3] = c3.p - c3.dv * t;
        b[1][1] = c0.p + c0.du * t + c0.dv * t + c0.twist * n;
        b[1][2] = c1.p - c1.du * t + c1.dv * t - c1.twist * n;
        b[2][1] = c2.p + c2.du * t - c2.dv * t - c2.twist * n;
        b[2][2] = c3.p - c3.du * t - c3.dv * t + c3.twist * n;
        BezierPatch { points: b }
    }

    /// The Ferguson form of a tensor-product cubic Bézier patch (exact; the inverse of
    /// [`FergusonPatch::to_bezier`]): `m_u = 3(b₀₁ − b₀₀)`, `m_uv = 9(b₁₁ − b₁₀ − b₀₁ + b₀₀)`,
    /// and likewise at each corner.
    pub fn from_bezier(bp: &BezierPatch<T>) -> Self {
        let b = &bp.points;
        let c0 = Corner {
            p: b[0][0],
            du: (b[0][1] - b[0][0]) * 3.0,
            dv: (b[1][0] - b[0][0]) * 3.0,
            twist: (b[1][1] - b[1][0] - b[0][1] + b[0][0]) * 9.0,
        };
        let c1 = Corner {
            p: b[0][3],
            du: (b[0][3] - b[0][2]) * 3.0,
            dv: (b[1][3] - b[0][3]) * 3.0,
            twist: (b[1][3] - b[1][2] - b[0][3] + b[0][2]) * 9.0,
        };
        let c2 = Corner {
            p: b[3][0],
            du: (b[3][1] - b[3][0]) * 3.0,
            dv: (b[3][0] - b[2][0]) * 3.0,
            twist: (b[3][1] - b[3][0] - b[2][1] + b[2][0]) * 9.0,
        };
        let c3 = Corner {
            p: b[3][3],
            du: (b[3][3] - b[3][2]) * 3.0,
            dv: (b[3][3] - b[2][3]) * 3.0,
            twist: (b[3][3] - b[3][2] - b[2][3] + b[2][2]) * 9.0,
        };
        Self::new([c0, c1, c2, c3])
    }

    /// The power-basis coefficients `A = C·Q·Cᵀ`: `m(u, v) = Σᵢⱼ uⁱ vʲ A[i][j]`, for fast
    /// repeated evaluation (see [`PowerPatch`]).
    pub fn to_power(&self) -> PowerPatch<T> {
        use crate::hermite::HERMITE_MATRIX as c;
        let k = &self.corners;
        // Q in the paper's layout: rows (p at u=0, p at u=1, m_u at u=0, m_u at u=1),
        // columns (v=0, v=1, m_v at v=0, m_v at v=1).
        let q = [
            [k[0].p, k[2].p, k[0].dv, k[2].dv],
            [k[1].p, k[3].p, k[1].dv, k[3].dv],
            [k[0].du, k[2].du, k[0].twist, k[2].twist],
            [k[1].du, k[3].du, k[1].twist, k[3].twist],
        ];
        let mut cq = [[T::default(); 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                cq[i][j] = (0..4).fold(T::default(), |acc, l| acc + q[l][j] * c[i][l]);
            }
        }
        let mut a = [[T::default(); 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                a[i][j] = (0..4).fold(T::default(), |acc, l| acc + cq[i][l] * c[j][l]);
            }
        }
        PowerPatch { coeffs: a }
    }

    /// The sub-patch over `[u0, u1] × [v0, v1]`, re-parametrised over `[0, 1]²` (exact:
    /// corner derivatives scale by the interval lengths, twists by their product).
    pub fn subpatch(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> Self {
        let (su, sv) = (u1 - u0, v1 - v0);
        let corner = |u: f64, v: f64| Corner {
            p: self.eval(u, v),
            du: self.deriv_u(u, v) * su,
            dv: self.deriv_v(u, v) * sv,
            twist: self.combine(&PatchWeights::deriv_uv(u, v)) * (su * sv),
        };
        Self::new([
            corner(u0, v0),
            corner(u1, v0),
            corner(u0, v1),
            corner(u1, v1),
        ])
    }
}

/// A tensor-product cubic Bézier patch: `S(u, v) = Σ_{r,c} B_r(v)·B_c(u)·points[r][c]`,
/// row `r` along `v` (downwards in an image), column `c` along `u`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BezierPatch<T> {
    /// The 16 control points, `points[row][column]`.
    pub points: [[T; 4]; 4],
}

impl<T: Vector> BezierPatch<T> {
    /// `S(u, v)` by the Bernstein basis.
    pub fn eval(&self, u: f64, v: f64) -> T {
        let bu = bernstein(u);
        let bv = bernstein(v);
        let mut acc = T::default();
        for (r, row) in self.points.iter().enumerate() {
            for (c, &p) in row.iter().enumerate() {
                acc = acc + p * (bv[r] * bu[c]);
            }
        }
        acc
    }
}

/// The cubic Bernstein basis `[(1−t)³, 3t(1−t)², 3t²(1−t), t³]`.
#[inline]
pub fn bernstein(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t]
}

/// A bicubic polynomial in the power basis, `m(u, v) = Σᵢⱼ uⁱ vʲ coeffs[i][j]`: the
/// cheapest form for evaluating one patch many times (Horner in `u` and `v`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PowerPatch<T> {
    /// `coeffs[i][j]` multiplies `uⁱ vʲ`.
    pub coeffs: [[T; 4]; 4],
}

impl<T: Vector> PowerPatch<T> {
    /// `(m, ∂m/∂u, ∂m/∂v)` at `(u, v)`.
    #[inline]
    pub fn eval_with_derivs(&self, u: f64, v: f64) -> (T, T, T) {
        // Row polynomials in v: r_i(v) = Σ_j A_ij v^j, and their v-derivatives.
        let mut r = [T::default(); 4];
        let mut rv = [T::default(); 4];
        for i in 0..4 {
            let a = &self.coeffs[i];
            r[i] = ((a[3] * v + a[2]) * v + a[1]) * v + a[0];
            rv[i] = (a[3] * (3.0 * v) + a[2] * 2.0) * v + a[1];
        }
        let m = ((r[3] * u + r[2]) * u + r[1]) * u + r[0];
        let mu = (r[3] * (3.0 * u) + r[2] * 2.0) * u + r[1];
        let mv = ((rv[3] * u + rv[2]) * u + rv[1]) * u + rv[0];
        (m, mu, mv)
    }

    /// `m(u, v)`.
    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> T {
        let mut r = [T::default(); 4];
        for i in 0..4 {
            let a = &self.coeffs[i];
            r[i] = ((a[3] * v + a[2]) * v + a[1]) * v + a[0];
        }
        ((r[3] * u + r[2]) * u + r[1]) * u + r[0]
    }
}
