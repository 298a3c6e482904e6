//! The occupancy grid: one bit per cell, row-major, cell (i, j) at index `j·width + i`.
//!
//! Cell (i, j) covers `[origin.x + i·r, origin.x + (i+1)·r) × [origin.y + j·r, origin.y + (j+1)·r)`;
//! its centre is the search node of the planners.

use crate::Point;
use std::sync::OnceLock;

/// A cell address: `i` is the column (x), `j` the row (y).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Cell {
    pub i: u32,
    pub j: u32,
}

impl Cell {
    pub const fn new(i: u32, j: u32) -> Self {
        Cell { i, j }
    }
}

/// A rectangular occupancy grid.
#[derive(Debug, Clone)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    origin_x: u64,
    origin_y: u64,
    resolution: u64,
    occupied: Vec<bool>,
    count: usize,
    /// [`crate::moves::move_masks`], built on first use and dropped by [`Self::set`].
    moves: OnceLock<Box<[u8]>>,
}

impl PartialEq for OccupancyGrid {
    fn eq(&self, o: &Self) -> bool {
        // `moves` is derived from the other fields.
        (
            self.width,
            self.height,
            self.origin_x,
            self.origin_y,
            self.resolution,
        ) == (o.width, o.height, o.origin_x, o.origin_y, o.resolution)
            && self.occupied == o.occupied
    }
}

impl Eq for OccupancyGrid {}

impl OccupancyGrid {
    /// An all-free grid of `width × height` cells with lower-left corner `origin`
    /// and cell size `resolution`.
    pub fn new(width: usize, height: usize, origin: Point, resolution: f64) -> Self {
        OccupancyGrid {
            width,
            height,
            origin_x: origin.x.to_bits(),
            origin_y: origin.y.to_bits(),
            resolution: resolution.to_bits(),
            occupied: vec![false; width * height],
            count: 0,
            moves: OnceLock::new(),
        }
    }

    /// A grid at resolution 1 with origin (0, 0) whose cell (i, j) is occupied when `f(i, j)`.
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> bool) -> Self {
        let mut g = OccupancyGrid::new(width, height, Point::new(0.0, 0.0), 1.0);
        for j in 0..height {
            for i in 0..width {
                if f(i, j) {
                    g.set(i, j, true);
                }
            }
        }
        g
    }

    /// A reproducible pseudo-random grid at resolution 1: each cell is
    /// occupied with probability `density`, drawn from a 64-bit LCG seeded
    /// with `seed` (row by row). For tests, property tests and benchmarks.
    pub fn pseudo_random(width: usize, height: usize, seed: u64, density: f64) -> Self {
        let mut s = seed;
        OccupancyGrid::from_fn(width, height, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 33) as f64 / (1u64 << 31) as f64) < density
        })
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    pub fn len(&self) -> usize {
        self.width * self.height
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn origin(&self) -> Point {
        Point::new(f64::from_bits(self.origin_x), f64::from_bits(self.origin_y))
    }
    pub fn resolution(&self) -> f64 {
        f64::from_bits(self.resolution)
    }
    /// Number of occupied cells (the paper's N over the whole map).
    pub fn occupied_count(&self) -> usize {
        self.count
    }
    /// The legal moves out of every cell at safety distance 0, one bit per
    /// direction of [`crate::moves::DIRS`] ([`crate::moves::move_masks`]).
    /// Built on the first call after a change (O(cells)), then shared.
    pub fn moves(&self) -> &[u8] {
        self.moves
            .get_or_init(|| crate::moves::move_masks(self).into_boxed_slice())
    }

    /// Row-major occupancy, index `j·width + i`.
    pub fn cells(&self) -> &[bool] {
        &self.occupied
    }

    #[inline]
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.width + i
    }

    #[inline]
    pub fn in_bounds(&self, i: i64, j: i64) -> bool {
        i >= 0 && j >= 0 && (i as usize) < self.width && (j as usize) < self.height
    }

    /// Whether cell (i, j) is occupied. Cells outside the grid count as occupied.
    #[inline]
    pub fn is_occupied(&self, i: i64, j: i64) -> bool {
        !self.in_bounds(i, j) || self.occupied[self.index(i as usize, j as usize)]
    }

    #[inline]
    pub fn is_occupied_cell(&self, c: Cell) -> bool {
        self.is_occupied(c.i as i64, c.j as i64)
    }

    pub fn set(&mut self, i: usize, j: usize, value: bool) {
        let k = self.index(i, j);
        if self.occupied[k] != value {
            self.occupied[k] = value;
            self.moves.take();
            if value {
                self.count += 1;
            } else {
                self.count -= 1;
            }
        }
    }

    /// The centre of cell (i, j) in world coordinates.
    #[inline]
    pub fn center(&self, c: Cell) -> Point {
        let r = self.resolution();
        let o = self.origin();
        Point::new(o.x + (c.i as f64 + 0.5) * r, o.y + (c.j as f64 + 0.5) * r)
    }

    /// The cell containing world point `p` (half-open cells), or `None` outside the grid.
    /// A point exactly on the outer max edge belongs to the last cell.
    pub fn cell_of(&self, p: Point) -> Option<Cell> {
        if !p.x.is_finite() || !p.y.is_finite() {
            return None;
        }
        let r = self.resolution();
        let o = self.origin();
        let fx = (p.x - o.x) / r;
        let fy = (p.y - o.y) / r;
        let (w, h) = (self.width as f64, self.height as f64);
        if fx < 0.0 || fy < 0.0 || fx > w || fy > h {
            return None;
        }
        let i = (fx.floor() as usize).min(self.width - 1);
        let j = (fy.floor() as usize).min(self.height - 1);
        Some(Cell::new(i as u32, j as u32))
    }

    /// Fractional grid coordinates of a world point (cell (i, j) spans [i, i+1) × [j, j+1)).
    #[inline]
    pub fn to_grid(&self, p: Point) -> (f64, f64) {
        let r = self.resolution();
        let o = self.origin();
        ((p.x - o.x) / r, (p.y - o.y) / r)
    }

    /// Number of occupied cells in the inclusive cell rectangle spanned by `a` and `b`.
    pub fn occupied_in_box(&self, a: Cell, b: Cell) -> usize {
        let (i0, i1) = (a.i.min(b.i) as usize, a.i.max(b.i) as usize);
        let (j0, j1) = (a.j.min(b.j) as usize, a.j.max(b.j) as usize);
        (j0..=j1)
            .map(|j| {
                let row = &self.occupied[self.index(i0, j)..=self.index(i1, j)];
                row.iter().filter(|&&o| o).count()
            })
            .sum()
    }
}

/// The occupancy grid in a compact run-length encoding.
///
/// Cells are visited row by row from row j = 0 (the row at `bounds.min.y`) to
/// the top, each row from i = 0 (at `bounds.min.x`) rightwards, i.e. index
/// `j·width + i`. `runs` holds the lengths of alternating runs of free and
/// occupied cells, starting with free (so the first run may be 0); the runs
/// sum to `width · height`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RleGrid {
    pub width: usize,
    pub height: usize,
    /// Always `"rle-free-first"`.
    pub encoding: String,
    pub runs: Vec<u64>,
}

/// The only [`RleGrid::encoding`] understood.
pub const RLE_ENCODING: &str = "rle-free-first";

/// Why a run-length grid could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RleError {
    #[error("encoding: expected \"{RLE_ENCODING}\", got \"{0}\"")]
    UnknownEncoding(String),
    #[error("runs: the runs sum to {sum} cells, but width × height is {cells}")]
    LengthMismatch { sum: u128, cells: u128 },
}

impl OccupancyGrid {
    /// Run-length encodes the grid (see [`RleGrid`]).
    pub fn to_rle(&self) -> RleGrid {
        let mut runs = Vec::new();
        let mut current = false;
        let mut len = 0u64;
        for &o in &self.occupied {
            if o != current {
                runs.push(len);
                current = o;
                len = 0;
            }
            len += 1;
        }
        if len > 0 || runs.is_empty() {
            runs.push(len);
        }
        RleGrid {
            width: self.width,
            height: self.height,
            encoding: RLE_ENCODING.to_string(),
            runs,
        }
    }

    /// Decodes a run-length grid into a grid at resolution 1 with origin
    /// (0, 0) (the encoding carries no frame). Zero-length runs are accepted.
    pub fn from_rle(rle: &RleGrid) -> Result<OccupancyGrid, RleError> {
        if rle.encoding != RLE_ENCODING {
            return Err(RleError::UnknownEncoding(rle.encoding.clone()));
        }
        let cells = rle.width as u128 * rle.height as u128;
        let sum: u128 = rle.runs.iter().map(|&r| r as u128).sum();
        if sum != cells {
            return Err(RleError::LengthMismatch { sum, cells });
        }
        let mut g = OccupancyGrid::new(rle.width, rle.height, Point::new(0.0, 0.0), 1.0);
        let mut k = 0usize;
        for (n, &run) in rle.runs.iter().enumerate() {
            let run = run as usize;
            if n % 2 == 1 {
                g.occupied[k..k + run].fill(true);
                g.count += run;
            }
            k += run;
        }
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_start_is_centre_of_cell_zero() {
        let g = OccupancyGrid::new(50, 50, Point::new(0.0, 0.0), 1.0);
        assert_eq!(g.cell_of(Point::new(0.5, 0.5)), Some(Cell::new(0, 0)));
        assert_eq!(g.center(Cell::new(0, 0)), Point::new(0.5, 0.5));
        assert_eq!(g.cell_of(Point::new(50.0, 50.0)), Some(Cell::new(49, 49)));
        assert_eq!(g.cell_of(Point::new(50.01, 3.0)), None);
    }

    #[test]
    fn counts_occupied_cells_in_a_box() {
        let g = OccupancyGrid::from_fn(4, 4, |i, j| i == j);
        assert_eq!(g.occupied_count(), 4);
        assert_eq!(g.occupied_in_box(Cell::new(0, 0), Cell::new(1, 3)), 2);
        assert!(g.is_occupied(-1, 0));
    }
}
