//! Tests of the spots' choice: whole or split, and within `max_spots`.

use super::*;

fn spot(parent: Option<usize>) -> FoundSpot {
    let window = PixelRect {
        x0: 0,
        y0: 0,
        x1: 1,
        y1: 1,
    };
    let mask = Mask::from_fn(1, 1, |_, _| true);
    FoundSpot {
        spot: Spot { window, mask },
        parent,
    }
}

#[test]
fn a_split_spot_competes_for_the_most_spots_by_its_own_error() {
    // Worst first: 0 (split into 3 and 4), then 1 and 2 alone, then 0's parts.
    let parents = [None, None, None, Some(0), Some(0)];
    assert_eq!(within_spots(&parents, 2), [true, true, false, true, false]);
    assert_eq!(within_spots(&parents, 3), [true, true, true, true, false]);
    assert_eq!(within_spots(&parents, 4), [true; 5]);
    assert_eq!(within_spots(&parents, 0), [false; 5]);
    // A part whose parent is left out is left out too.
    assert_eq!(within_spots(&[None, Some(0)], 0), [false, false]);
}

#[test]
fn a_split_spot_is_laid_whole_or_as_its_parts_whichever_pays_more() {
    // 0 splits into 1 and 2; 2 into 3 and 4; 5 stands alone. Spot 2 has two meshes.
    let found: Vec<FoundSpot> = [None, Some(0), Some(0), Some(2), Some(2), None]
        .into_iter()
        .map(spot)
        .collect();
    let spot_of = [0, 1, 2, 2, 3, 4, 5];
    // 2 alone: 3 + 1 = 4 < its parts' 2.5 + 2.5; 0 alone: 5.5 < 1 + 5 (parts 1 and 2).
    let net = [5.5, 1.0, 3.0, 1.0, 2.5, 2.5, 0.5];
    assert_eq!(
        choose_spots(&found, &spot_of, &net),
        [false, true, false, true, true, true]
    );
    // 0 alone now pays more than its parts' best (1 + 5).
    let net = [6.5, 1.0, 3.0, 1.0, 2.5, 2.5, 0.5];
    assert_eq!(
        choose_spots(&found, &spot_of, &net),
        [true, false, false, false, false, true]
    );
    // Spot 2 whole beats its parts; 0's parts (1 + 4.5) beat 0 (5).
    let net = [5.0, 1.0, 3.0, 1.5, 2.0, 2.0, 0.0];
    assert_eq!(
        choose_spots(&found, &spot_of, &net),
        [false, true, true, false, false, true]
    );
}
