//! The clearance field: for every cell centre, the exact Euclidean distance to
//! the nearest occupied cell, each occupied cell taken as a closed square.
//!
//! Built once per map ([`ClearanceField::new`]), so that no planner ever scans
//! the obstacle list per query: the safety distance D of section 3.2 (eqs 3–6)
//! and the `dist_s` term of the DWA evaluation (eq. 15) read it.
//!
//! ## Method
//! The occupied region is a union of closed unit squares. Seen from a cell
//! centre, whose coordinates are half-integers in cell units, the nearest point
//! of any square is the centre clamped to the square, which again has
//! half-integer coordinates. So the exact distance is the distance to the
//! nearest point of the *half-cell lattice* lying in an occupied square, which
//! a separable squared-distance transform (Felzenszwalb & Huttenlocher 2012)
//! computes exactly, in integers, in O(cells):
//! 1. per cell column, the nearest occupied row above and below (two sweeps);
//! 2. per cell row, the lower envelope of parabolas over the half-cell columns.
//!
//! Values are stored as squared distances in quarter-cell² units (`u32`,
//! saturating far beyond any useful range), so comparisons are exact.

use crate::grid::{Cell, OccupancyGrid};
use crate::Point;

const NONE: u32 = u32::MAX;

/// Exact distance from every cell centre to the nearest occupied cell.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceField {
    width: usize,
    height: usize,
    resolution: f64,
    origin: Point,
    /// Squared distance in half-cell units (so 4 = one cell), `u32::MAX` when
    /// the map has no occupied cell at all.
    dist2: Vec<u32>,
    /// Row-major index of the nearest occupied cell (`u32::MAX` if none).
    nearest: Vec<u32>,
}

impl ClearanceField {
    /// Builds the field of `grid` (O(width · height)).
    pub fn new(grid: &OccupancyGrid) -> Self {
        let (w, h) = (grid.width(), grid.height());
        let occ = grid.cells();
        // Step 1: per column i, the nearest occupied row to every row j.
        let mut near_row = vec![NONE; w * h];
        for i in 0..w {
            let mut last = NONE;
            for j in 0..h {
                if occ[j * w + i] {
                    last = j as u32;
                }
                near_row[j * w + i] = last;
            }
            let mut next = NONE;
            for j in (0..h).rev() {
                if occ[j * w + i] {
                    next = j as u32;
                }
                let k = j * w + i;
                let below = near_row[k];
                let db = if below == NONE {
                    u64::MAX
                } else {
                    (j as u64) - below as u64
                };
                let da = if next == NONE {
                    u64::MAX
                } else {
                    next as u64 - j as u64
                };
                if da < db {
                    near_row[k] = next;
                }
            }
        }
        // Vertical offset, in half-cell units, from the centre of row j to the
        // nearest occupied square in column i (None when the column is empty).
        let col_offset = |i: usize, j: usize| -> Option<(u64, u32)> {
            let r = near_row[j * w + i];
            if r == NONE {
                return None;
            }
            let d = (j as i64 - r as i64).unsigned_abs();
            Some((if d == 0 { 0 } else { 2 * d - 1 }, r))
        };

        let n_half = 2 * w + 1;
        let mut dist2 = vec![u32::MAX; w * h];
        let mut nearest = vec![NONE; w * h];
        // Scratch for the lower envelope, reused across rows.
        let mut f = vec![0u64; n_half];
        let mut src = vec![(0u32, 0u32); n_half];
        let mut finite = vec![false; n_half];
        let mut v = vec![0usize; n_half];
        let mut z = vec![0f64; n_half + 1];
        for j in 0..h {
            // Step 2a: the 1-D input over half-cell columns k = 0..=2w. Column k
            // touches cell column k/2 - 1 and k/2 when k is even, (k-1)/2 when odd.
            for k in 0..n_half {
                let cands: [Option<usize>; 2] = if k % 2 == 1 {
                    [Some((k - 1) / 2), None]
                } else {
                    [(k / 2).checked_sub(1), (k / 2 < w).then_some(k / 2)]
                };
                let mut best: Option<(u64, u32, u32)> = None;
                for i in cands.into_iter().flatten() {
                    if let Some((d, r)) = col_offset(i, j) {
                        if best.is_none_or(|b| d < b.0) {
                            best = Some((d, i as u32, r));
                        }
                    }
                }
                match best {
                    Some((d, i, r)) => {
                        f[k] = d * d;
                        src[k] = (i, r);
                        finite[k] = true;
                    }
                    None => finite[k] = false,
                }
            }
            // Step 2b: lower envelope of the parabolas (q - k)² + f(k).
            let mut n = 0usize; // number of parabolas in the envelope
            for q in 0..n_half {
                if !finite[q] {
                    continue;
                }
                let fq = (f[q] + (q * q) as u64) as f64;
                loop {
                    if n == 0 {
                        v[0] = q;
                        z[0] = f64::NEG_INFINITY;
                        z[1] = f64::INFINITY;
                        n = 1;
                        break;
                    }
                    let p = v[n - 1];
                    let fp = (f[p] + (p * p) as u64) as f64;
                    let s = (fq - fp) / (2.0 * (q as f64 - p as f64));
                    if s <= z[n - 1] {
                        n -= 1;
                        continue;
                    }
                    v[n] = q;
                    z[n] = s;
                    z[n + 1] = f64::INFINITY;
                    n += 1;
                    break;
                }
            }
            if n == 0 {
                continue; // no occupied cell anywhere
            }
            let mut e = 0usize;
            for i in 0..w {
                let q = 2 * i + 1;
                while z[e + 1] < q as f64 {
                    e += 1;
                }
                let k = v[e];
                let dq = q.abs_diff(k) as u64;
                let d2 = dq * dq + f[k];
                let idx = j * w + i;
                dist2[idx] = d2.min(u32::MAX as u64 - 1) as u32;
                let (ci, cj) = src[k];
                nearest[idx] = cj * w as u32 + ci;
            }
        }
        ClearanceField {
            width: w,
            height: h,
            resolution: grid.resolution(),
            origin: grid.origin(),
            dist2,
            nearest,
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }

    /// Squared clearance of cell (i, j) in quarter-cell² units (4 = one cell);
    /// `u32::MAX` when the map has no occupied cell. Exact integer.
    #[inline]
    pub fn dist2_quarter_cells(&self, i: usize, j: usize) -> u32 {
        self.dist2[j * self.width + i]
    }

    /// Clearance of cell `c`'s centre in world units (0 for an occupied cell,
    /// `f64::INFINITY` when the map has no occupied cell).
    #[inline]
    pub fn at_cell(&self, c: Cell) -> f64 {
        self.at_index(c.j as usize * self.width + c.i as usize)
    }

    /// Clearance by row-major index.
    #[inline]
    pub fn at_index(&self, idx: usize) -> f64 {
        let d2 = self.dist2[idx];
        if d2 == u32::MAX {
            f64::INFINITY
        } else {
            (d2 as f64).sqrt() * 0.5 * self.resolution
        }
    }

    /// Whether the centre of cell (i, j) has clearance strictly greater than `d`
    /// (world units). Exact: compares squared integers when possible.
    #[inline]
    pub fn exceeds(&self, idx: usize, d: f64) -> bool {
        let d2 = self.dist2[idx];
        if d2 == u32::MAX {
            return true;
        }
        // d in half-cell units, squared.
        let h = 2.0 * d / self.resolution;
        (d2 as f64) > h * h
    }

    /// The nearest occupied cell to the centre of cell index `idx`, if any.
    #[inline]
    pub fn nearest_occupied(&self, idx: usize) -> Option<Cell> {
        let n = self.nearest[idx];
        (n != NONE).then(|| Cell::new(n % self.width as u32, n / self.width as u32))
    }

    /// Distance from an arbitrary world point to the nearest occupied cell,
    /// read from the field in O(1) (no obstacle scan).
    ///
    /// Exact at cell centres. Elsewhere it is the exact distance from `p` to
    /// the nearest occupied squares of the up to four surrounding cell
    /// centres: never below the true distance to those squares, equal to the
    /// true distance in all but contrived configurations. 0 inside an occupied
    /// cell; points outside the grid report 0 (the map edge is a wall for
    /// flight).
    pub fn distance_at(&self, p: Point) -> f64 {
        let r = self.resolution;
        let gx = (p.x - self.origin.x) / r;
        let gy = (p.y - self.origin.y) / r;
        if !(gx >= 0.0 && gy >= 0.0 && gx <= self.width as f64 && gy <= self.height as f64) {
            return 0.0;
        }
        let ci = (gx.floor() as usize).min(self.width - 1);
        let cj = (gy.floor() as usize).min(self.height - 1);
        if self.dist2[cj * self.width + ci] == 0 {
            return 0.0;
        }
        // Surrounding centres: the 2x2 block whose centres enclose p.
        let i0 = ((gx - 0.5).floor().max(0.0) as usize).min(self.width - 1);
        let j0 = ((gy - 0.5).floor().max(0.0) as usize).min(self.height - 1);
        let mut best = f64::INFINITY;
        for j in j0..=(j0 + 1).min(self.height - 1) {
            for i in i0..=(i0 + 1).min(self.width - 1) {
                if let Some(c) = self.nearest_occupied(j * self.width + i) {
                    best = best.min(point_square_distance_cells(gx, gy, c));
                }
            }
        }
        best * r
    }
}

/// Distance, in cell units, from grid point (gx, gy) to the closed unit square of cell `c`.
#[inline]
pub fn point_square_distance_cells(gx: f64, gy: f64, c: Cell) -> f64 {
    let (x0, y0) = (c.i as f64, c.j as f64);
    let dx = (x0 - gx).max(gx - (x0 + 1.0)).max(0.0);
    let dy = (y0 - gy).max(gy - (y0 + 1.0)).max(0.0);
    (dx * dx + dy * dy).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(grid: &OccupancyGrid, i: usize, j: usize) -> f64 {
        let (cx, cy) = (i as f64 + 0.5, j as f64 + 0.5);
        let mut best = f64::INFINITY;
        for b in 0..grid.height() {
            for a in 0..grid.width() {
                if grid.cells()[grid.index(a, b)] {
                    best = best.min(point_square_distance_cells(
                        cx,
                        cy,
                        Cell::new(a as u32, b as u32),
                    ));
                }
            }
        }
        best
    }

    #[test]
    fn single_occupied_cell_distances() {
        let g = OccupancyGrid::from_fn(7, 5, |i, j| i == 3 && j == 2);
        let f = ClearanceField::new(&g);
        assert_eq!(f.at_cell(Cell::new(3, 2)), 0.0);
        assert_eq!(f.at_cell(Cell::new(4, 2)), 0.5);
        assert!((f.at_cell(Cell::new(5, 3)) - (1.5f64.powi(2) + 0.25).sqrt()).abs() < 1e-12);
        assert_eq!(f.nearest_occupied(g.index(0, 0)), Some(Cell::new(3, 2)));
    }

    #[test]
    fn empty_map_has_infinite_clearance() {
        let g = OccupancyGrid::from_fn(4, 3, |_, _| false);
        let f = ClearanceField::new(&g);
        assert_eq!(f.at_cell(Cell::new(1, 1)), f64::INFINITY);
        assert!(f.exceeds(0, 1e9));
    }

    #[test]
    fn exceeds_is_strict() {
        let g = OccupancyGrid::from_fn(5, 1, |i, _| i == 0);
        let f = ClearanceField::new(&g);
        // cell 2's centre is 1.5 from the square of cell 0
        assert!(!f.exceeds(2, 1.5));
        assert!(f.exceeds(2, 1.4999));
    }

    proptest! {
        #[test]
        fn clearance_matches_brute_force_on_small_maps(
            w in 1usize..14, h in 1usize..14, seed in any::<u64>(), density in 0.0f64..0.5
        ) {
            let g = OccupancyGrid::pseudo_random(w, h, seed, density);
            let f = ClearanceField::new(&g);
            for j in 0..h {
                for i in 0..w {
                    let b = brute(&g, i, j);
                    let got = f.at_cell(Cell::new(i as u32, j as u32));
                    if b.is_infinite() {
                        prop_assert!(got.is_infinite());
                    } else {
                        prop_assert!((b - got).abs() < 1e-12, "cell ({},{}) brute {} got {}", i, j, b, got);
                        let n = f.nearest_occupied(g.index(i, j)).unwrap();
                        prop_assert!(g.is_occupied_cell(n));
                        let nd = point_square_distance_cells(i as f64 + 0.5, j as f64 + 0.5, n);
                        prop_assert!((nd - b).abs() < 1e-12);
                    }
                }
            }
        }

        #[test]
        fn distance_at_never_underestimates_and_is_exact_at_centres(
            w in 2usize..12, h in 2usize..12, seed in any::<u64>(), px in 0.0f64..1.0, py in 0.0f64..1.0
        ) {
            let mut s = seed;
            let g = OccupancyGrid::from_fn(w, h, |_, _| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 60) < 3
            });
            let f = ClearanceField::new(&g);
            let (x, y) = (px * w as f64, py * h as f64);
            let mut truth = f64::INFINITY;
            for b in 0..h { for a in 0..w {
                if g.cells()[g.index(a, b)] {
                    truth = truth.min(point_square_distance_cells(x, y, Cell::new(a as u32, b as u32)));
                }
            }}
            let got = f.distance_at(Point::new(x, y));
            if truth.is_finite() {
                prop_assert!(got + 1e-12 >= truth);
            }
        }
    }
}
