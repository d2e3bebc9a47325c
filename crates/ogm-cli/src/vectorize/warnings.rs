//! The warning lines `ogm vectorize` prints for the meshes' initialisation warnings.

use ogm_mesh::InitWarning;

/// A mesh's name in the warnings: its object's number, and for a part of a split object
/// `(part, parts)`, both from 1.
pub(super) type Name = (usize, Option<(usize, usize)>);

/// The warning lines of the meshes' warnings, in order, each named by its mesh when there
/// are several ("object N", the parts of a split object "object N, part i of p", or "part
/// i of p" when it is the only object: its parts were called objects 11, 12) — but the
/// parts of an object that still fold, when more than three, are one line where the first
/// of them was (a ragged mask's 13 parts gave 13 lines).
pub(super) fn warning_lines(
    shown: &[(Name, &InitWarning)],
    several: bool,
    objects: usize,
) -> Vec<String> {
    let name = |(n, part): Name| match (part, objects) {
        (None, _) => format!("object {n}"),
        (Some((i, p)), 1) => format!("part {i} of {p}"),
        (Some((i, p)), _) => format!("object {n}, part {i} of {p}"),
    };
    let mut folded: std::collections::BTreeMap<usize, Vec<f64>> = Default::default();
    for ((n, part), w) in shown {
        if let (InitWarning::PartFolded { fraction }, Some(_)) = (w, part) {
            folded.entry(*n).or_default().push(*fraction);
        }
    }
    folded.retain(|_, f| f.len() > 3);
    let mut said = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for &((n, part), w) in shown {
        if let (InitWarning::PartFolded { .. }, Some((_, parts)), Some(f)) =
            (w, part, folded.get(&n))
        {
            if said.insert(n) {
                let (lo, hi) = (f.iter()).fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                });
                let count = f.len();
                let lead = match objects {
                    1 => format!("{count} of the object's {parts} parts"),
                    _ => format!("object {n}: {count} of its {parts} parts"),
                };
                out.push(format!(
                    "{lead} still fold over {:.1}-{:.1} % of their parameters after the \
                     object's split (guide corners would turn the split off; --no-split keeps \
                     the object whole)",
                    100.0 * lo,
                    100.0 * hi
                ));
            }
            continue;
        }
        // Dropped specks and masks name their mask: "object 1:" before them read as if
        // they were about the first object.
        out.push(if several && !w.names_its_mask() {
            format!("{}: {w}", name((n, part)))
        } else {
            w.to_string()
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn more_than_three_folded_parts_of_an_object_are_one_line() {
        let fold = |f: f64| InitWarning::PartFolded { fraction: f };
        let (a, b, c, d) = (fold(0.05), fold(0.3), fold(0.12), fold(0.023));
        let side = InitWarning::Tolerance {
            side: "top",
            max_error: 3.61,
        };
        // One object in 5 parts, four of which fold, and one side warning between them.
        let part = |i: usize| (1, Some((i, 5)));
        let shown = [
            (part(1), &a),
            (part(2), &b),
            (part(3), &side),
            (part(4), &c),
            (part(5), &d),
        ];
        let lines = warning_lines(&shown, true, 1);
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(lines[0].starts_with("4 of the object's 5 parts still fold over 2.3-30.0 %"));
        assert_eq!(lines[1], format!("part 3 of 5: {side}"));
        // Two objects: three folded parts are said each, four as one line for their object.
        let shown = [
            ((1, Some((1, 3))), &a),
            ((1, Some((2, 3))), &b),
            ((1, Some((3, 3))), &c),
            ((2, Some((1, 4))), &a),
            ((2, Some((2, 4))), &b),
            ((2, Some((3, 4))), &c),
            ((2, Some((4, 4))), &d),
        ];
        let lines = warning_lines(&shown, true, 2);
        assert_eq!(lines.len(), 4, "{lines:?}");
        assert!(lines[..3]
            .iter()
            .zip(1..)
            .all(|(l, i)| l.starts_with(&format!("object 1, part {i} of 3: the Coons patch"))));
        assert!(lines[3].starts_with("object 2: 4 of its 4 parts still fold over 2.3-30.0 %"));
    }
}
