//! Numbers as PDF, PostScript and SVG text.

/// A number for PDF/PostScript/SVG text: at most `digits` decimals, no trailing zeros, no
/// `-0`.
pub(crate) fn num(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_never_negative_zero() {
        assert_eq!(num(1.5, 4), "1.5");
        assert_eq!(num(-0.00001, 4), "0");
        assert_eq!(num(256.0, 4), "256");
        assert_eq!(num(-3.25, 4), "-3.25");
        assert_eq!(num(100.0, 0), "100");
    }
}
