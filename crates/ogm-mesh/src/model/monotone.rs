//! Monotone cubic interpolation: derivatives that keep a piecewise cubic Hermite
//! interpolant monotone between data points (paper Sec. 3.1's colour derivatives).
//!
//! The scheme is Fritsch–Carlson's, in the Fritsch–Butland weighted-harmonic-mean form used
//! by PCHIP (F. N. Fritsch and J. Butland, "A method for constructing local monotone
//! piecewise cubic interpolants", SIAM J. Sci. Stat. Comput. 5(2), 1984): with knot spacing
//! `h_k = t_{k+1} − t_k` and secants `δ_k = (y_{k+1} − y_k)/h_k`,
//!
//! ```text
//! d_i = 0                                        if δ_{i−1}·δ_i ≤ 0   (local extremum)
//! d_i = (w₁ + w₂) / (w₁/δ_{i−1} + w₂/δ_i)         otherwise,
//!       w₁ = 2h_i + h_{i−1},  w₂ = h_i + 2h_{i−1}
//! ```
//!
//! and at the ends the shape-preserving three-point formula
//! `d_0 = ((2h_0 + h_1)δ_0 − h_0δ_1)/(h_0 + h_1)`, set to 0 if its sign differs from `δ_0`
//! and limited to `3δ_0` if `δ_0`, `δ_1` differ in sign (likewise at the far end). Two
//! points give the straight line. The paper cites Wolberg & Alfy (1999) for the same goal.

/// The derivatives `dy/dt` at the knots `t` (strictly increasing) of the monotone
/// interpolant of `y`. Returns zeros for fewer than two points.
///
/// # Panics
/// If `t` and `y` differ in length.
pub fn monotone_slopes(t: &[f64], y: &[f64]) -> Vec<f64> {
    assert_eq!(t.len(), y.len(), "knots and values differ in length");
    let n = t.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    if n == 2 {
        return vec![delta[0]; 2];
    }
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let (a, b) = (delta[i - 1], delta[i]);
        if a * b > 0.0 {
            let w1 = 2.0 * h[i] + h[i - 1];
            let w2 = h[i] + 2.0 * h[i - 1];
            d[i] = (w1 + w2) / (w1 / a + w2 / b);
        }
    }
    d[0] = end_slope(h[0], h[1], delta[0], delta[1]);
    d[n - 1] = end_slope(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    d
}

/// PCHIP's shape-preserving one-sided end slope from the two nearest intervals.
fn end_slope(h0: f64, h1: f64, d0: f64, d1: f64) -> f64 {
    let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if s * d0 <= 0.0 {
        0.0
    } else if d0 * d1 < 0.0 && s.abs() > 3.0 * d0.abs() {
        3.0 * d0
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ogm_geom::Hermite;

    #[test]
    fn reproduces_a_straight_line() {
        let t = [0.0, 0.3, 0.5, 1.0];
        let y: Vec<f64> = t.iter().map(|&x| 2.0 * x - 1.0).collect();
        for d in monotone_slopes(&t, &y) {
            assert!((d - 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn flat_at_extrema_and_monotone_between() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.0, 0.1, 1.0, 1.0, 0.2];
        let d = monotone_slopes(&t, &y);
        assert_eq!(d[2], 0.0, "y[1..3] peaks at index 2 (δ = 0.9 then 0)");
        // Every interval's Hermite cubic stays within its end values (monotone).
        for k in 0..4 {
            let seg = Hermite::new(y[k], y[k + 1], d[k], d[k + 1]);
            let (lo, hi) = (y[k].min(y[k + 1]), y[k].max(y[k + 1]));
            for s in 0..=100 {
                let v = seg.eval(s as f64 / 100.0);
                assert!(
                    v >= lo - 1e-12 && v <= hi + 1e-12,
                    "interval {k} overshoots: {v}"
                );
            }
        }
    }
}
