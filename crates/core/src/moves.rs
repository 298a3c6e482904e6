//! The move model of the grid planners: 8-connected moves between cell
//! centres, straight cost 1 and diagonal cost √2 (in cells), no corner
//! cutting (a diagonal move needs both side cells free).
//!
//! [`move_masks`] precomputes, once per grid, which of the 8 moves leave each
//! cell legally at safety distance 0, one byte per cell, so that the search
//! reads one byte per expansion instead of testing bounds and up to three
//! occupancy bits per neighbour. [`OccupancyGrid::moves`] caches it.

use crate::grid::OccupancyGrid;

/// The 8 move directions, counter-clockwise from +x: heading `d` points at
/// angle `d·π/4`. Odd directions are the diagonals.
pub const DIRS: [(i32, i32); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

/// Whether direction `dir` (an index into [`DIRS`]) is diagonal.
#[inline]
pub const fn is_diagonal(dir: usize) -> bool {
    dir & 1 == 1
}

/// Number of 45° steps between headings `a` and `b`, in 0..=4.
#[inline]
pub fn heading_steps(a: u8, b: u8) -> u8 {
    let d = (a as i32 - b as i32).rem_euclid(8) as u8;
    d.min(8 - d)
}

/// Per cell (row-major), bit `d` set iff the move from the cell in direction
/// `DIRS[d]` stays in the grid, lands on a free cell and, if diagonal, passes
/// between two free side cells. The cell itself may be occupied. O(cells).
pub fn move_masks(grid: &OccupancyGrid) -> Vec<u8> {
    let (w, h) = (grid.width(), grid.height());
    // Free flags (1 = free) with a one-cell occupied border, so every
    // neighbour is an index offset away with no bounds test.
    let pw = w + 2;
    let mut free = vec![0u8; pw * (h + 2)];
    for (j, row) in grid.cells().chunks_exact(w).enumerate() {
        let out = &mut free[(j + 1) * pw + 1..][..w];
        for (f, &occupied) in out.iter_mut().zip(row) {
            *f = !occupied as u8;
        }
    }
    let mut masks = vec![0u8; grid.len()];
    for (j, out) in masks.chunks_exact_mut(w).enumerate() {
        let below = &free[j * pw..][..pw];
        let here = &free[(j + 1) * pw..][..pw];
        let above = &free[(j + 2) * pw..][..pw];
        for (i, m) in out.iter_mut().enumerate() {
            // Padded column of the cell is i + 1.
            let (west, east) = (here[i], here[i + 2]);
            let (south, north) = (below[i + 1], above[i + 1]);
            *m = east
                | (above[i + 2] & east & north) << 1
                | north << 2
                | (above[i] & west & north) << 3
                | west << 4
                | (below[i] & west & south) << 5
                | south << 6
                | (below[i + 2] & east & south) << 7;
        }
    }
    masks
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn corner_cell_of_empty_grid_has_three_moves() {
        let g = OccupancyGrid::from_fn(3, 3, |_, _| false);
        let m = move_masks(&g);
        // (0, 0): east, north-east, north.
        assert_eq!(m[0], 0b0000_0111);
        // The centre: all eight.
        assert_eq!(m[4], 0xFF);
    }

    #[test]
    fn diagonal_past_an_occupied_side_cell_is_illegal() {
        // Occupied (1, 0): from (0, 0) the diagonal to (1, 1) would cut its corner.
        let g = OccupancyGrid::from_fn(2, 2, |i, j| i == 1 && j == 0);
        let m = move_masks(&g);
        assert_eq!(m[0], 0b0000_0100);
    }

    proptest! {
        #[test]
        fn masks_match_the_move_rule(seed in any::<u64>(), w in 1usize..9, h in 1usize..9, density in 0.0f64..0.6) {
            let g = OccupancyGrid::pseudo_random(w, h, seed, density);
            let m = move_masks(&g);
            for j in 0..h as i64 {
                for i in 0..w as i64 {
                    for (d, &(di, dj)) in DIRS.iter().enumerate() {
                        let (ni, nj) = (i + di as i64, j + dj as i64);
                        let mut legal = g.in_bounds(ni, nj) && !g.is_occupied(ni, nj);
                        if di != 0 && dj != 0 {
                            legal &= !g.is_occupied(ni, j) && !g.is_occupied(i, nj);
                        }
                        prop_assert_eq!(m[g.index(i as usize, j as usize)] >> d & 1 == 1, legal);
                    }
                }
            }
        }
    }
}
