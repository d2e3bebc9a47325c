//! Spreading seeded values to the cells around them: each cell takes the value of the
//! nearest seed.

use std::collections::VecDeque;

/// Gives every unseeded cell of the row-major `width × height` grid `cells` that `free`
/// allows the value of the nearest seeded cell, nearest in 4-neighbour steps through such
/// cells; cells no seed reaches keep their value.
///
/// Breadth first from the seeds in scan order (a FIFO queue), so every cell is at its
/// smallest step count from a seed, and of seeds equally near, the first in scan order
/// wins: the result depends on nothing but the grid. O(width·height).
pub fn spread_nearest<T: Copy>(
    width: usize,
    height: usize,
    cells: &mut [T],
    seeded: impl Fn(&T) -> bool,
    free: impl Fn(usize) -> bool,
) {
    assert_eq!(cells.len(), width * height, "cells must be width × height");
    let mut done: Vec<bool> = cells.iter().map(&seeded).collect();
    let mut queue: VecDeque<usize> = (0..cells.len()).filter(|&k| done[k]).collect();
    while let Some(k) = queue.pop_front() {
        let (x, y) = (k % width, k / width);
        let near = [
            (x > 0).then(|| k - 1),
            (x + 1 < width).then(|| k + 1),
            (y > 0).then(|| k - width),
            (y + 1 < height).then(|| k + width),
        ];
        for j in near.into_iter().flatten() {
            if !done[j] && free(j) {
                done[j] = true;
                cells[j] = cells[k];
                queue.push_back(j);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_take_the_nearest_seed_and_ties_the_first() {
        // Seeds 1 at (0, 0) and 2 at (4, 0) on a 5×2 grid: (2, 0) and (2, 1) are as near
        // to both and go to the first in scan order.
        let mut cells = vec![0; 10];
        cells[0] = 1;
        cells[4] = 2;
        spread_nearest(5, 2, &mut cells, |&c| c != 0, |_| true);
        assert_eq!(cells, [1, 1, 1, 2, 2, 1, 1, 1, 2, 2]);
    }

    #[test]
    fn cells_not_free_are_neither_filled_nor_crossed() {
        // A wall at x = 1 keeps the seed at (0, 0) from the right part.
        let mut cells = vec![0; 8];
        cells[0] = 7;
        spread_nearest(4, 2, &mut cells, |&c| c != 0, |k| k % 4 != 1);
        assert_eq!(cells, [7, 0, 0, 0, 7, 0, 0, 0]);
    }
}
