//! Prediction of the binary format: every quantised number is stored as its difference from
//! a prediction made of numbers decoded before it, so the stored residuals are small
//! integers.
//!
//! A mesh's quantised numbers are held as *planes*, one per scalar field, each with a value
//! per control point in row-major order (point `(i, j)` at `j·(cols+1) + i`). The planes, in
//! file order, and their predictors (`docs/format.md`):
//!
//! | planes | field | prediction |
//! |---|---|---|
//! | 0–1 | `pos` x, y | parallelogram: `a(i−1,j) + a(i,j−1) − a(i−1,j−1)` (left in row 0, above in column 0, 0 at the origin) |
//! | 2–3 | `m_u` x, y | the chord to the next point in the row, `pos(i+1,j) − pos(i,j)` (the last point: from the previous one), at the tangent step |
//! | 4–5 | `m_v` x, y | the chord to the next point in the column, likewise |
//! | 6–7 | `alpha_u`, `alpha_v` | 1 |
//! | 8–10 | `color` r, g, b | parallelogram |
//! | 11–13 | `c_u` r, g, b | the colour chord along the row, at the derivative step |
//! | 14–16 | `c_v` r, g, b | the colour chord along the column |
//! | 17–18 | `m_uv` x, y (only with twists) | 0 |
//! | 19–21 | `c_uv` r, g, b (only with twists) | 0 |
//!
//! A chord `d` in steps of `2^p` becomes a prediction in steps of `2^t` as
//! `round(d · 2^(p − t))`. All arithmetic on residuals wraps, so a corrupt file decodes to
//! numbers (then refused by the range checks) rather than overflowing.

use super::quantize::{dequantize, quantize, Quantization};

/// Planes of a mesh without twists.
pub(crate) const PLANES: usize = 17;
/// Planes of a mesh with twists.
pub(crate) const PLANES_TWIST: usize = 22;

/// A grid's shape: `cols × rows` patches, `(cols+1)·(rows+1)` points.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shape {
    /// Points along a row, `cols + 1`.
    pub(crate) nu: usize,
    /// Points along a column, `rows + 1`.
    pub(crate) nv: usize,
}

impl Shape {
    fn at(&self, i: usize, j: usize) -> usize {
        j * self.nu + i
    }
}

/// The parallelogram prediction of point `(i, j)` of `a` (see the module table).
fn parallelogram(a: &[i64], s: Shape, i: usize, j: usize) -> i64 {
    match (i, j) {
        (0, 0) => 0,
        (_, 0) => a[s.at(i - 1, 0)],
        (0, _) => a[s.at(0, j - 1)],
        _ => a[s.at(i - 1, j)]
            .wrapping_add(a[s.at(i, j - 1)])
            .wrapping_sub(a[s.at(i - 1, j - 1)]),
    }
}

/// The chord prediction of a derivative at `(i, j)` from the value plane `a` (steps `2^p`)
/// in steps of `2^t`, along `u` (`along_u`) or `v`.
fn chord(a: &[i64], s: Shape, i: usize, j: usize, along_u: bool, p: i8, t: i8) -> i64 {
    let (here, next, prev) = if along_u {
        (
            s.at(i, j),
            (i + 1 < s.nu).then(|| s.at(i + 1, j)),
            (i > 0).then(|| s.at(i - 1, j)),
        )
    } else {
        (
            s.at(i, j),
            (j + 1 < s.nv).then(|| s.at(i, j + 1)),
            (j > 0).then(|| s.at(i, j - 1)),
        )
    };
    let d = match (next, prev) {
        (Some(n), _) => a[n].wrapping_sub(a[here]),
        (None, Some(b)) => a[here].wrapping_sub(a[b]),
        (None, None) => 0,
    };
    quantize(dequantize(d, p), t)
}

/// What predicts plane `k`: a function of the planes before it.
fn predict(planes: &[Vec<i64>], k: usize, s: Shape, q: &Quantization, i: usize, j: usize) -> i64 {
    match k {
        0 | 1 | 8..=10 => parallelogram(&planes[k], s, i, j),
        2 | 3 => chord(&planes[k - 2], s, i, j, true, q.position, q.tangent),
        4 | 5 => chord(&planes[k - 4], s, i, j, false, q.position, q.tangent),
        6 | 7 => quantize(1.0, q.alpha),
        11..=13 => chord(&planes[k - 3], s, i, j, true, q.color, q.color_derivative),
        14..=16 => chord(&planes[k - 6], s, i, j, false, q.color, q.color_derivative),
        _ => 0,
    }
}

/// The residuals of `planes`: `planes[k][p] − prediction`.
pub(crate) fn residuals(planes: &[Vec<i64>], s: Shape, q: &Quantization) -> Vec<Vec<i64>> {
    (0..planes.len())
        .map(|k| {
            let mut out = Vec::with_capacity(s.nu * s.nv);
            for j in 0..s.nv {
                for i in 0..s.nu {
                    out.push(planes[k][s.at(i, j)].wrapping_sub(predict(planes, k, s, q, i, j)));
                }
            }
            out
        })
        .collect()
}

/// The planes back from their residuals (the inverse of [`residuals`]), in place: plane
/// `k` is rebuilt in point order, so its predictions use only values rebuilt before.
pub(crate) fn reconstruct(planes: &mut [Vec<i64>], s: Shape, q: &Quantization) {
    for k in 0..planes.len() {
        for j in 0..s.nv {
            for i in 0..s.nu {
                let p = predict(planes, k, s, q, i, j);
                let at = s.at(i, j);
                planes[k][at] = planes[k][at].wrapping_add(p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reconstruct_inverts_residuals() {
        let s = Shape { nu: 4, nv: 3 };
        let q = Quantization::DEFAULT;
        let n = s.nu * s.nv;
        let planes: Vec<Vec<i64>> = (0..PLANES_TWIST)
            .map(|k| {
                (0..n)
                    .map(|p| ((p * 37 + k * 11) % 23) as i64 - 9 + (p as i64) * 8)
                    .collect()
            })
            .collect();
        let r = residuals(&planes, s, &q);
        let mut back = r.clone();
        reconstruct(&mut back, s, &q);
        assert_eq!(back, planes);
        // A regular grid predicts exactly: positions 8 steps apart, tangents = chords.
        let pos_x: Vec<i64> = (0..n).map(|p| (p % s.nu) as i64 * 80).collect();
        let r = residuals(std::slice::from_ref(&pos_x), s, &q);
        assert!(r[0].iter().all(|&d| d == 0 || d == 80));
    }
}
