//! The entropy coding of format version 2: every residual is turned into binary decisions
//! (binarised), and each decision is coded by an adaptive binary range coder (the one of
//! LZMA: 11-bit probabilities, adapted by `p += (2¹¹ − p) >> 5` after a 0 and
//! `p −= p >> 5` after a 1).
//!
//! A residual `r` of plane `k` is binarised as (Exp-Golomb of order 0 on `|r| − 1`):
//!
//! 1. `r ≠ 0`, one decision;
//! 2. if so, its sign;
//! 3. with `m = |r|` (≥ 1), `n = ⌊log₂ m⌋` as a unary number (`n` ones, then a zero);
//! 4. the `n` bits of `m` below its leading one, highest first.
//!
//! Decisions 1–3 and the top [`MODELLED_BITS`] bits of 4 are coded with probabilities of
//! their own per plane and per *class* of the previous residual in the plane (`0`, `±1…2`,
//! larger), so a plane of small, often zero residuals costs well under a bit a number;
//! the lower bits of 4 are coded at probability ½. Planes are coded in file order, values
//! in row-major order, each plane starting from class 0 and fresh probabilities.

/// Bits of a probability: `p/2¹¹` is the chance of a 0.
const PROB_BITS: u32 = 11;
const PROB_ONE: u16 = 1 << PROB_BITS;
/// Adaptation rate: `p` moves by `1/2⁵` of the way to the outcome.
const MOVE_BITS: u32 = 5;
/// Below this the range is renormalised by a byte.
const TOP: u32 = 1 << 24;
/// Unary prefix decisions with probabilities of their own (longer ones share the last).
const PREFIX_MODELS: usize = 20;
/// Suffix bits (from the top) with probabilities of their own.
pub(crate) const MODELLED_BITS: usize = 2;
/// Classes of the previous residual: 0, `|r| ≤ 2`, larger.
const CLASSES: usize = 3;

/// The probabilities of one plane.
#[derive(Clone)]
struct PlaneModel {
    nonzero: [u16; CLASSES],
    sign: [u16; CLASSES],
    prefix: [[u16; PREFIX_MODELS]; CLASSES],
    suffix: [[u16; MODELLED_BITS]; CLASSES],
}

impl PlaneModel {
    fn new() -> Self {
        let half = PROB_ONE / 2;
        Self {
            nonzero: [half; CLASSES],
            sign: [half; CLASSES],
            prefix: [[half; PREFIX_MODELS]; CLASSES],
            suffix: [[half; MODELLED_BITS]; CLASSES],
        }
    }
}

fn class(r: i64) -> usize {
    match r.unsigned_abs() {
        0 => 0,
        1..=2 => 1,
        _ => 2,
    }
}

/// The range encoder.
struct Encoder {
    low: u64,
    range: u32,
    cache: u8,
    cache_size: u64,
    out: Vec<u8>,
}

impl Encoder {
    fn new() -> Self {
        Self {
            low: 0,
            range: u32::MAX,
            cache: 0,
            cache_size: 1,
            out: Vec::new(),
        }
    }

    fn shift_low(&mut self) {
        if (self.low as u32) < 0xFF00_0000 || (self.low >> 32) != 0 {
            let carry = (self.low >> 32) as u8;
            let mut temp = self.cache;
            loop {
                self.out.push(temp.wrapping_add(carry));
                temp = 0xFF;
                self.cache_size -= 1;
                if self.cache_size == 0 {
                    break;
                }
            }
            self.cache = ((self.low >> 24) & 0xFF) as u8;
        }
        self.cache_size += 1;
        self.low = (self.low & 0x00FF_FFFF) << 8;
    }

    fn bit(&mut self, p: &mut u16, bit: bool) {
        let bound = (self.range >> PROB_BITS) * *p as u32;
        if bit {
            self.low += bound as u64;
            self.range -= bound;
            *p -= *p >> MOVE_BITS;
        } else {
            self.range = bound;
            *p += (PROB_ONE - *p) >> MOVE_BITS;
        }
        while self.range < TOP {
            self.range <<= 8;
            self.shift_low();
        }
    }

    fn direct(&mut self, bit: bool) {
        self.range >>= 1;
        if bit {
            self.low += self.range as u64;
        }
        while self.range < TOP {
            self.range <<= 8;
            self.shift_low();
        }
    }

    fn finish(mut self) -> Vec<u8> {
        for _ in 0..5 {
            self.shift_low();
        }
        self.out
    }
}

/// The range decoder; reading past the end of its bytes yields zeros and is counted.
struct Decoder<'a> {
    bytes: &'a [u8],
    at: usize,
    past_end: usize,
    range: u32,
    code: u32,
}

impl<'a> Decoder<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        let mut d = Self {
            bytes,
            at: 0,
            past_end: 0,
            range: u32::MAX,
            code: 0,
        };
        for _ in 0..5 {
            d.code = (d.code << 8) | d.byte() as u32;
        }
        d
    }

    fn byte(&mut self) -> u8 {
        match self.bytes.get(self.at) {
            Some(&b) => {
                self.at += 1;
                b
            }
            None => {
                self.past_end += 1;
                0
            }
        }
    }

    fn normalize(&mut self) {
        while self.range < TOP {
            self.range <<= 8;
            self.code = (self.code << 8) | self.byte() as u32;
        }
    }

    fn bit(&mut self, p: &mut u16) -> bool {
        let bound = (self.range >> PROB_BITS) * *p as u32;
        let bit = if self.code < bound {
            self.range = bound;
            *p += (PROB_ONE - *p) >> MOVE_BITS;
            false
        } else {
            self.code -= bound;
            self.range -= bound;
            *p -= *p >> MOVE_BITS;
            true
        };
        self.normalize();
        bit
    }

    fn direct(&mut self) -> bool {
        self.range >>= 1;
        let bit = self.code >= self.range;
        if bit {
            self.code -= self.range;
        }
        self.normalize();
        bit
    }
}

/// Codes `planes` (residuals, module docs); plane `k` uses the probabilities of model
/// `models[k]` (planes of one kind share theirs, and they carry over from plane to plane).
pub(crate) fn encode(planes: &[Vec<i64>], models: &[usize]) -> Vec<u8> {
    let mut e = Encoder::new();
    let mut all = vec![PlaneModel::new(); models.iter().max().map_or(0, |m| m + 1)];
    for (plane, &mk) in planes.iter().zip(models) {
        let model = &mut all[mk];
        let mut c = 0;
        for &r in plane {
            e.bit(&mut model.nonzero[c], r != 0);
            if r != 0 {
                e.bit(&mut model.sign[c], r < 0);
                let m = r.unsigned_abs();
                let n = 63 - m.leading_zeros() as usize;
                for k in 0..=n {
                    e.bit(&mut model.prefix[c][k.min(PREFIX_MODELS - 1)], k < n);
                }
                for k in (0..n).rev() {
                    let b = (m >> k) & 1 == 1;
                    let top = n - 1 - k;
                    if top < MODELLED_BITS {
                        e.bit(&mut model.suffix[c][top], b);
                    } else {
                        e.direct(b);
                    }
                }
            }
            c = class(r);
        }
    }
    e.finish()
}

/// Decodes planes of `counts[k]` values each from `bytes`; `None` if the bytes run out
/// (more than the coder's 4 bytes of slack) or a value does not fit 64 bits.
pub(crate) fn decode(bytes: &[u8], counts: &[usize], models: &[usize]) -> Option<Vec<Vec<i64>>> {
    let mut d = Decoder::new(bytes);
    let mut planes = Vec::with_capacity(counts.len());
    let mut all = vec![PlaneModel::new(); models.iter().max().map_or(0, |m| m + 1)];
    for (&count, &mk) in counts.iter().zip(models) {
        let model = &mut all[mk];
        let mut c = 0;
        let mut plane = Vec::with_capacity(count);
        for _ in 0..count {
            let mut r = 0i64;
            if d.bit(&mut model.nonzero[c]) {
                let negative = d.bit(&mut model.sign[c]);
                let mut n = 0usize;
                while d.bit(&mut model.prefix[c][n.min(PREFIX_MODELS - 1)]) {
                    n += 1;
                    if n > 63 || d.past_end > 4 {
                        return None;
                    }
                }
                let mut m = 1u64;
                for top in 0..n {
                    let b = if top < MODELLED_BITS {
                        d.bit(&mut model.suffix[c][top])
                    } else {
                        d.direct()
                    };
                    m = (m << 1) | b as u64;
                }
                // m < 2⁶⁴; as a residual it wraps like the encoder's |r| of i64::MIN.
                r = if negative {
                    (m as i64).wrapping_neg()
                } else {
                    m as i64
                };
            }
            if d.past_end > 4 {
                return None;
            }
            plane.push(r);
            c = class(r);
        }
        planes.push(plane);
    }
    Some(planes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn residuals_round_trip() {
        let mut seed = 1u64;
        let mut planes = vec![
            vec![0, 0, 1, -1, 2, -2, 3, 0, 0, 0, 5, -7, 100, -1000, 0],
            vec![i64::MIN, i64::MAX, -1, 1, 0],
            Vec::new(),
        ];
        let mut noisy = Vec::new();
        for _ in 0..2000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let v = ((seed >> 33) % 9) as i64 - 4;
            noisy.push(if seed >> 63 == 1 { v * 37 } else { v });
        }
        planes.push(noisy);
        let counts: Vec<usize> = planes.iter().map(Vec::len).collect();
        let models = [0, 1, 0, 2];
        let bytes = encode(&planes, &models);
        assert_eq!(decode(&bytes, &counts, &models), Some(planes.clone()));
        // Cut short, it does not decode to the same numbers (or at all).
        let cut = &bytes[..bytes.len() / 2];
        assert_ne!(decode(cut, &counts, &models), Some(planes));
    }

    #[test]
    fn small_residuals_cost_little() {
        // 1000 zeros and a few ±1: far under a byte each.
        let mut plane = vec![0i64; 1000];
        for k in (0..1000).step_by(50) {
            plane[k] = if k % 100 == 0 { 1 } else { -1 };
        }
        let bytes = encode(&[plane], &[0]);
        assert!(bytes.len() < 40, "{} bytes", bytes.len());
    }

    #[test]
    fn garbage_never_panics() {
        let mut seed = 7u64;
        for len in 0..64 {
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                    (seed >> 56) as u8
                })
                .collect();
            let _ = decode(&bytes, &[50, 50], &[0, 1]);
        }
    }
}
