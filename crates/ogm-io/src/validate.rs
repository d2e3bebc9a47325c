//! What every writer checks before it writes: no NaN, infinity or absurd magnitude
//! reaches a file (PostScript and PDF readers refuse reals past about 3.4·10³⁸, and
//! Ghostscript rejects far smaller ones in shadings).

use ogm_mesh::Artwork;

use crate::IoError;

/// Largest magnitude of a position, tangent or twist a written mesh may have, in canvas
/// units: 64 times the largest canvas side the native format accepts (2²⁰), far outside
/// any picture yet well inside every vector format's numbers.
pub const MAX_COORDINATE: f64 = 67_108_864.0;

/// Largest magnitude of a colour, colour derivative or colour twist.
pub const MAX_COLOR: f64 = 1.0e6;

/// Largest magnitude of an `α`. A fit may leave a large `α` on a tiny tangent where the
/// image says little; what the formats write is the product `α·m` (and `α·c`), checked
/// against [`MAX_COORDINATE`] and [`MAX_COLOR`].
pub const MAX_ALPHA: f64 = 1.0e12;

/// Checks that every number of `art` is finite and within [`MAX_COORDINATE`] (geometry),
/// [`MAX_COLOR`] (colour data) or [`MAX_ALPHA`] (`α`, which may be negative where a fitted
/// mesh folds), and that the scaled tangents `α·m` and colour derivatives `α·c` are within
/// the first two.
///
/// # Errors
/// [`IoError::Invalid`] naming the first offending field, such as
/// `meshes[0].points[3].pos`.
pub fn validate(art: &Artwork) -> Result<(), IoError> {
    for (k, mesh) in art.meshes.iter().enumerate() {
        for (i, q) in mesh.points().iter().enumerate() {
            let at = |field: &str| format!("meshes[{k}].points[{i}].{field}");
            let geometry = [
                ("pos", q.pos),
                ("m_u", q.m_u),
                ("m_v", q.m_v),
                ("m_uv", q.m_uv),
            ];
            for (name, v) in geometry {
                for c in v.to_array() {
                    if !(c.is_finite() && c.abs() <= MAX_COORDINATE) {
                        return Err(IoError::invalid(
                            at(name),
                            format!("{c:?} is not a finite coordinate within ±{MAX_COORDINATE}"),
                        ));
                    }
                }
            }
            let colors = [
                ("color", q.color),
                ("c_u", q.c_u),
                ("c_v", q.c_v),
                ("c_uv", q.c_uv),
            ];
            for (name, v) in colors {
                for c in v.to_array() {
                    if !(c.is_finite() && c.abs() <= MAX_COLOR) {
                        return Err(IoError::invalid(
                            at(name),
                            format!("{c:?} is not a finite colour value within ±{MAX_COLOR}"),
                        ));
                    }
                }
            }
            let scaled = [
                ("alpha_u", q.alpha_u, q.m_u, q.c_u),
                ("alpha_v", q.alpha_v, q.m_v, q.c_v),
            ];
            for (name, a, m, c) in scaled {
                if !(a.is_finite() && a.abs() <= MAX_ALPHA) {
                    return Err(IoError::invalid(
                        at(name),
                        format!("{a:?} is not a finite α within ±{MAX_ALPHA}"),
                    ));
                }
                let (m, c) = (m * a, c * a);
                if m.abs().max_element() > MAX_COORDINATE || c.abs().max_element() > MAX_COLOR {
                    return Err(IoError::invalid(
                        at(name),
                        format!("{a:?} scales its tangent or colour derivative past the limits"),
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use ogm_mesh::samples;

    use super::*;

    #[test]
    fn sample_meshes_pass_and_absurd_numbers_are_named() {
        let mut art = Artwork::single(64, 64, samples::curved(3, 2, 64.0));
        validate(&art).unwrap();
        art.meshes[0].points_mut()[4].pos.x = 1e300;
        let e = validate(&art).unwrap_err().to_string();
        assert!(e.starts_with("meshes[0].points[4].pos: 1e300"), "{e}");
        art.meshes[0].points_mut()[4].pos.x = 3.0;
        art.meshes[0].points_mut()[2].c_v.y = f64::NAN;
        let e = validate(&art).unwrap_err().to_string();
        assert!(e.starts_with("meshes[0].points[2].c_v: NaN"), "{e}");
        art.meshes[0].points_mut()[2].c_v.y = 0.0;
        art.meshes[0].points_mut()[1].alpha_u = f64::INFINITY;
        assert!(validate(&art).is_err());
    }
}
