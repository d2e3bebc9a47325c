//! Quantisation of the binary format: every number of a field group is stored as an integer
//! multiple of a power-of-two step, `x ≈ q · 2^e`, `q = round(x / 2^e)`.

use crate::IoError;

/// The step exponents of the `.ogm` format: a value `x` of a group is stored as the integer
/// `q = round(x · 2^(−e))` and read back as `q · 2^e` (exact in `f64`), so a decoded file
/// re-encodes to the same integers.
///
/// The steps are in the model's units: pixels for positions, tangents and geometric twists,
/// colour units (`[0, 1]` = the 8-bit range) for colours, colour derivatives and colour
/// twists, and plain numbers for α. [`Quantization::DEFAULT`] was chosen by measuring the
/// render error the steps cause on the fixture photos (`docs/format.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quantization {
    /// Exponent of the position step (pixels).
    pub position: i8,
    /// Exponent of the tangent step, `m_u`, `m_v` (pixels per unit of patch parameter).
    pub tangent: i8,
    /// Exponent of the α step, `alpha_u`, `alpha_v`.
    pub alpha: i8,
    /// Exponent of the colour step (colour units; `−8` is 8 bits, `−10` is 10 bits).
    pub color: i8,
    /// Exponent of the colour-derivative step, `c_u`, `c_v`.
    pub color_derivative: i8,
    /// Exponent of the geometric-twist step, `m_uv`.
    pub twist: i8,
    /// Exponent of the colour-twist step, `c_uv`.
    pub color_twist: i8,
}

/// Smallest step exponent a file may state (steps below `2^−30` are finer than any image).
pub const MIN_EXPONENT: i8 = -30;
/// Largest step exponent a file may state.
pub const MAX_EXPONENT: i8 = 8;

impl Quantization {
    /// The default steps: positions `2^−3` px, tangents `2^−1` px, α `2^−6`, colours
    /// `2^−9` (9 bits), colour derivatives `2^−7`, twists `2^−2` px and `2^−8`.
    /// Chosen by measurement (`cargo xtask size-report`, table in `docs/format.md`): each
    /// step was coarsened while the decoded mesh of every fitted fixture and sample photo at
    /// 10×10 and 20×20 stayed within a mean of 0.25 levels of the unquantised render and
    /// lost at most 0.1 dB of PSNR on the object (worst measured: 0.231 levels, 0.078 dB).
    pub const DEFAULT: Quantization = Quantization {
        position: -3,
        tangent: -1,
        alpha: -6,
        color: -9,
        color_derivative: -7,
        twist: -2,
        color_twist: -8,
    };

    /// The quality level of [`Quantization::DEFAULT`].
    pub const DEFAULT_QUALITY: u8 = 6;

    /// The highest quality level: every step `2^(MAX_QUALITY − DEFAULT_QUALITY)` = 64 times
    /// finer than the default.
    pub const MAX_QUALITY: u8 = 12;

    /// The steps of quality level `q` (1 … [`Self::MAX_QUALITY`]): each level up halves every
    /// step, each level down doubles it, from [`Quantization::DEFAULT`] at
    /// [`Self::DEFAULT_QUALITY`]. Each level down costs about one bit per number less and
    /// roughly doubles the render error.
    ///
    /// # Errors
    /// [`IoError::Invalid`] on the field `quality` for a level outside `1 … MAX_QUALITY`.
    pub fn at_quality(q: u8) -> Result<Self, IoError> {
        if !(1..=Self::MAX_QUALITY).contains(&q) {
            return Err(IoError::invalid(
                "quality",
                format!("{q} is not a level within 1 … {}", Self::MAX_QUALITY),
            ));
        }
        Ok(Self::DEFAULT.shifted(Self::DEFAULT_QUALITY as i8 - q as i8))
    }

    /// These steps with every exponent moved by `d` (clamped to the stated range).
    pub fn shifted(&self, d: i8) -> Self {
        let s = |e: i8| e.saturating_add(d).clamp(MIN_EXPONENT, MAX_EXPONENT);
        Self {
            position: s(self.position),
            tangent: s(self.tangent),
            alpha: s(self.alpha),
            color: s(self.color),
            color_derivative: s(self.color_derivative),
            twist: s(self.twist),
            color_twist: s(self.color_twist),
        }
    }

    /// The exponents in file order (`docs/format.md`).
    pub(crate) fn to_array(self) -> [i8; 7] {
        [
            self.position,
            self.tangent,
            self.alpha,
            self.color,
            self.color_derivative,
            self.twist,
            self.color_twist,
        ]
    }

    /// Exponents in file order back into steps, each checked to lie in
    /// [`MIN_EXPONENT`] … [`MAX_EXPONENT`].
    pub(crate) fn from_array(e: [i8; 7]) -> Result<Self, IoError> {
        const NAMES: [&str; 7] = [
            "position",
            "tangent",
            "alpha",
            "color",
            "color_derivative",
            "twist",
            "color_twist",
        ];
        for (x, name) in e.iter().zip(NAMES) {
            if !(MIN_EXPONENT..=MAX_EXPONENT).contains(x) {
                return Err(IoError::invalid(
                    format!("quantization.{name}"),
                    format!("step exponent {x} is not within {MIN_EXPONENT} … {MAX_EXPONENT}"),
                ));
            }
        }
        Ok(Self {
            position: e[0],
            tangent: e[1],
            alpha: e[2],
            color: e[3],
            color_derivative: e[4],
            twist: e[5],
            color_twist: e[6],
        })
    }
}

impl Default for Quantization {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `round(x · 2^(−e))` as an integer (saturating; `validate` keeps writers' inputs far
/// inside the range: `2^26 · 2^30 = 2^56`).
pub(crate) fn quantize(x: f64, e: i8) -> i64 {
    (x * pow2(-e)).round() as i64
}

/// `q · 2^e`, exact for `|q| < 2^53`.
pub(crate) fn dequantize(q: i64, e: i8) -> f64 {
    q as f64 * pow2(e)
}

/// `2^e` exactly.
pub(crate) fn pow2(e: i8) -> f64 {
    f64::powi(2.0, e as i32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantize_round_trips_its_own_grid() {
        for e in [-12i8, -3, 0, 4] {
            for q in [-1000i64, -1, 0, 1, 7, 123_456] {
                assert_eq!(quantize(dequantize(q, e), e), q);
            }
        }
        assert_eq!(quantize(0.3, -2), 1);
        assert_eq!(quantize(-0.4, -2), -2);
    }

    #[test]
    fn quality_levels_shift_every_step() {
        let d = Quantization::at_quality(Quantization::DEFAULT_QUALITY).unwrap();
        assert_eq!(d, Quantization::DEFAULT);
        let coarse = Quantization::at_quality(Quantization::DEFAULT_QUALITY - 1).unwrap();
        assert_eq!(coarse.position, Quantization::DEFAULT.position + 1);
        assert!(Quantization::at_quality(0).is_err());
        assert!(Quantization::at_quality(Quantization::MAX_QUALITY + 1).is_err());
        assert!(Quantization::from_array([0, 0, 0, 0, 0, 0, 9]).is_err());
    }
}
