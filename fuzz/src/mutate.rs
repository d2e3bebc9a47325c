//! The structured mutator: a seed document and a few edits chosen by the fuzz bytes.

use arbitrary::{Result, Unstructured};

use crate::seeds::NUMBERS;

/// Inputs are cut to this many bytes (the readers' own limits are far larger; this keeps
/// one execution fast enough for millions of them).
pub const MAX_LEN: usize = 2 << 20;

/// An input: one of `seeds` (or nothing), then up to 12 edits (module docs).
pub fn mutate(u: &mut Unstructured<'_>, seeds: &[Vec<u8>], dict: &[&str]) -> Result<Vec<u8>> {
    let mut data = if u.ratio(1, 40)? {
        Vec::new()
    } else {
        u.choose(seeds)?.clone()
    };
    let edits = u.int_in_range(0..=12u8)?;
    for _ in 0..edits {
        edit(u, &mut data, seeds, dict)?;
        data.truncate(MAX_LEN);
    }
    Ok(data)
}

/// A position in `0..=len`.
fn pos(u: &mut Unstructured<'_>, len: usize) -> Result<usize> {
    u.int_in_range(0..=len)
}

/// A span `a..b` of `data`, usually short.
fn span(u: &mut Unstructured<'_>, len: usize) -> Result<(usize, usize)> {
    let a = pos(u, len)?;
    let max = if u.ratio(1, 8)? {
        len - a
    } else {
        (len - a).min(64)
    };
    let n = u.int_in_range(0..=max)?;
    Ok((a, a + n))
}

/// The line around byte `at`: `(start, end including the newline)`.
fn line_at(data: &[u8], at: usize) -> (usize, usize) {
    let at = at.min(data.len());
    let start = data[..at]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let end = data[at..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(data.len(), |p| at + p + 1);
    (start, end)
}

/// The number token at or after `at`: `[-+]digits[.digits][e[-+]digits]`.
fn number_at(data: &[u8], at: usize) -> Option<(usize, usize)> {
    let first = data[at.min(data.len())..]
        .iter()
        .position(|b| b.is_ascii_digit())?
        + at;
    let is_num = |b: u8| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'-' | b'+');
    let mut start = first;
    while start > 0 && is_num(data[start - 1]) {
        start -= 1;
    }
    let mut end = first;
    while end < data.len() && is_num(data[end]) {
        end += 1;
    }
    Some((start, end))
}

const INTERESTING: &[u8] = b"\"'<>{}[],:;=&#/\\ \n\t0-.e9";

/// One edit.
fn edit(
    u: &mut Unstructured<'_>,
    data: &mut Vec<u8>,
    seeds: &[Vec<u8>],
    dict: &[&str],
) -> Result<()> {
    let len = data.len();
    match u.int_in_range(0..=13u8)? {
        // Flip a bit.
        0 if len > 0 => {
            let at = u.int_in_range(0..=len - 1)?;
            data[at] ^= 1 << u.int_in_range(0..=7u8)?;
        }
        // Overwrite a byte with a syntax character.
        1 if len > 0 => {
            let at = u.int_in_range(0..=len - 1)?;
            data[at] = *u.choose(INTERESTING)?;
        }
        // Delete a span.
        2 => {
            let (a, b) = span(u, len)?;
            data.drain(a..b);
        }
        // Truncate.
        3 => {
            let at = pos(u, len)?;
            data.truncate(at);
        }
        // Insert a dictionary token.
        4 | 5 => {
            let at = pos(u, len)?;
            let tok = u.choose(dict)?.as_bytes();
            data.splice(at..at, tok.iter().copied());
        }
        // Replace a number by an extreme one (twice as likely: numbers are most of a mesh).
        6..=8 => {
            let at = pos(u, len)?;
            if let Some((a, b)) = number_at(data, at) {
                let n = u.choose(NUMBERS)?.as_bytes();
                data.splice(a..b, n.iter().copied());
            }
        }
        // Repeat a line many times (a control point, a stop, a patch, a circle, …).
        9 => {
            let at = pos(u, len)?;
            let (a, b) = line_at(data, at);
            let times = if u.ratio(1, 4)? {
                u.int_in_range(1..=20_000usize)?
            } else {
                u.int_in_range(1..=16usize)?
            };
            let times = times.min(MAX_LEN / (b - a).max(1));
            let line = data[a..b].to_vec();
            let rep: Vec<u8> = line
                .iter()
                .copied()
                .cycle()
                .take(line.len() * times)
                .collect();
            data.splice(b..b, rep);
        }
        // Wrap a span in deep nesting.
        10 => {
            let (a, b) = span(u, len)?;
            let (open, close) = *u.choose(&[
                ("[", "]"),
                ("{\"a\":", "}"),
                ("<g>", "</g>"),
                ("<g transform=\"scale(10)\">", "</g>"),
                ("<meshrow>", "</meshrow>"),
                ("<svg>", "</svg>"),
            ])?;
            let depth = u.int_in_range(1..=3000usize)?;
            let mut out = data[..a].to_vec();
            out.extend(open.as_bytes().repeat(depth));
            out.extend_from_slice(&data[a..b]);
            out.extend(close.as_bytes().repeat(depth));
            out.extend_from_slice(&data[b..]);
            *data = out;
        }
        // Splice in a span of another seed.
        11 => {
            let other = u.choose(seeds)?;
            let (a, b) = span(u, other.len())?;
            let (c, d) = span(u, len)?;
            data.splice(c..d, other[a..b].iter().copied());
        }
        // Duplicate a span in place.
        12 => {
            let (a, b) = span(u, len)?;
            let copy = data[a..b].to_vec();
            data.splice(b..b, copy);
        }
        // Swap two lines.
        _ => {
            let (a, b) = line_at(data, pos(u, len)?);
            let (c, d) = line_at(data, pos(u, len)?);
            if b <= c {
                let first = data[a..b].to_vec();
                let second = data[c..d].to_vec();
                data.splice(c..d, first);
                data.splice(a..b, second);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_lines_are_found() {
        let d = b"{\"a\":[1.5e-3,-2]}\nx\n";
        assert_eq!(number_at(d, 0), Some((6, 12)));
        assert_eq!(number_at(d, 12), Some((13, 15)));
        assert_eq!(number_at(d, 16), None);
        assert_eq!(line_at(d, 3), (0, 18));
        assert_eq!(line_at(d, 18), (18, 20));
    }

    #[test]
    fn mutations_change_seeds() {
        let seeds = vec![b"{\"pos\":[1,2]}\n{\"pos\":[3,4]}\n".to_vec()];
        let mut changed = 0;
        for k in 0..200u8 {
            let bytes: Vec<u8> = (0..64u8)
                .map(|i| i.wrapping_mul(31).wrapping_add(k.wrapping_mul(17)))
                .collect();
            let out = mutate(&mut Unstructured::new(&bytes), &seeds, &["[", "null"]).unwrap();
            assert!(out.len() <= MAX_LEN);
            changed += usize::from(out != seeds[0]);
        }
        assert!(changed > 100, "only {changed} of 200 inputs were mutated");
    }
}
