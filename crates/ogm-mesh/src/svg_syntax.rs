//! SVG attribute syntax shared by the guide reader ([`crate::Guides`]) and `ogm-io`'s SVG
//! import: number lists and `transform` lists (SVG 1.1 §7.6, §8.3.1 number grammar).

use glam::{DAffine2, DVec2};

/// Numbers separated by commas and/or whitespace (also `1-2` and `.5.5` run-ons).
pub fn numbers(s: &str) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b',' || c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        if c == b'+' || c == b'-' {
            i += 1;
        }
        let mut dot = false;
        while i < b.len() && (b[i].is_ascii_digit() || (b[i] == b'.' && !dot)) {
            dot |= b[i] == b'.';
            i += 1;
        }
        if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
            i += 1;
            if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
                i += 1;
            }
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
        }
        let t = &s[start..i];
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => out.push(v),
            _ => {
                return Err(format!(
                    "'{}' is not a number",
                    &s[start..(start + 1).max(i)]
                ))
            }
        }
    }
    Ok(out)
}

/// An SVG transform list (`matrix`, `translate`, `scale`, `rotate` with optional centre,
/// `skewX`, `skewY`), composed left to right as written (so applied right to left).
pub fn parse_transform(s: &str) -> Result<DAffine2, String> {
    let mut m = DAffine2::IDENTITY;
    let mut rest = s.trim();
    while !rest.is_empty() {
        let open = rest
            .find('(')
            .ok_or_else(|| format!("'{rest}' is not a transform"))?;
        let close = rest
            .find(')')
            .ok_or_else(|| format!("'{rest}' lacks ')'"))?;
        let name = rest[..open].trim().trim_start_matches(',').trim();
        let a = numbers(&rest[open + 1..close])?;
        let t = match (name, a.len()) {
            ("matrix", 6) => DAffine2::from_cols_array(&[a[0], a[1], a[2], a[3], a[4], a[5]]),
            ("translate", 1) => DAffine2::from_translation(DVec2::new(a[0], 0.0)),
            ("translate", 2) => DAffine2::from_translation(DVec2::new(a[0], a[1])),
            ("scale", 1) => DAffine2::from_scale(DVec2::splat(a[0])),
            ("scale", 2) => DAffine2::from_scale(DVec2::new(a[0], a[1])),
            ("rotate", 1) => DAffine2::from_angle(a[0].to_radians()),
            ("rotate", 3) => {
                let c = DVec2::new(a[1], a[2]);
                DAffine2::from_translation(c)
                    * DAffine2::from_angle(a[0].to_radians())
                    * DAffine2::from_translation(-c)
            }
            ("skewX", 1) => {
                DAffine2::from_cols_array(&[1.0, 0.0, a[0].to_radians().tan(), 1.0, 0.0, 0.0])
            }
            ("skewY", 1) => {
                DAffine2::from_cols_array(&[1.0, a[0].to_radians().tan(), 0.0, 1.0, 0.0, 0.0])
            }
            _ => {
                return Err(format!(
                    "'{}' is not a supported transform",
                    &rest[..=close]
                ))
            }
        };
        m *= t;
        rest = rest[close + 1..].trim();
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_transforms_parse() {
        assert_eq!(
            numbers("1,2 -3.5e1 .5.5").unwrap(),
            vec![1.0, 2.0, -35.0, 0.5, 0.5]
        );
        assert!(numbers("1 x").is_err());
        let m = parse_transform("translate(10,20) scale(2)").unwrap();
        assert_eq!(
            m.transform_point2(DVec2::new(1.0, 1.0)),
            DVec2::new(12.0, 22.0)
        );
        let r = parse_transform("rotate(90 10 0)").unwrap();
        assert!(
            (r.transform_point2(DVec2::new(11.0, 0.0)) - DVec2::new(10.0, 1.0)).length() < 1e-12
        );
        assert!(parse_transform("perspective(3)").is_err());
    }
}
