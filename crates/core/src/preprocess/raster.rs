//! Exact rasterization onto the occupancy grid, in grid coordinates (cell
//! (i, j) spans [i, i+1] × [j, j+1]).
//!
//! Every routine works row band by row band over the rows the shape spans
//! (clipped to the grid), so the cost of an obstacle is proportional to its
//! own footprint: O(edges + rows + cells set), never a scan over all cells.

use crate::geometry::curve::Mono;
use crate::grid::{Cell, OccupancyGrid};
use crate::Point;

/// The map's grid frame: world ↔ grid coordinates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    origin: Point,
    resolution: f64,
    pub width: usize,
    pub height: usize,
}

/// Grid coordinates within this distance (in cells) of a grid line are taken
/// to lie on it, so that e.g. 0.3 / 0.1 = 2.9999999999999996 counts as 3.
pub(crate) const SNAP: f64 = 1e-9;

impl Frame {
    pub fn of(grid: &OccupancyGrid) -> Self {
        Frame {
            origin: grid.origin(),
            resolution: grid.resolution(),
            width: grid.width(),
            height: grid.height(),
        }
    }

    /// World point → grid coordinates, snapped onto grid lines within [`SNAP`].
    pub fn to_grid(self, p: Point) -> Point {
        let snap = |v: f64| {
            let r = v.round();
            if (v - r).abs() <= SNAP {
                r
            } else {
                v
            }
        };
        Point::new(
            snap((p.x - self.origin.x) / self.resolution),
            snap((p.y - self.origin.y) / self.resolution),
        )
    }

    /// Grid length → world length.
    pub fn scale_to_grid(self, d: f64) -> f64 {
        d / self.resolution
    }
}

/// The integers k with (k, k+1) ∩ (lo, hi) ≠ ∅, clipped to 0..n: the cells
/// whose open interval meets the open interval (lo, hi).
#[inline]
pub(crate) fn open_span(lo: f64, hi: f64, n: usize) -> Option<(usize, usize)> {
    let a = lo.floor().max(0.0);
    let b = (hi.ceil() - 1.0).min(n as f64 - 1.0);
    (a <= b).then_some((a as usize, b as usize))
}

/// Reusable buffers.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    xl: Vec<f64>,
    xr: Vec<f64>,
    crossings: Vec<(u32, f64)>,
}

/// Occupies every cell whose interior a convex polygon (grid coordinates, any
/// winding) overlaps with positive area.
///
/// For each row band j the x-extent [xl, xr] of the polygon within the closed
/// band is gathered from its edges clipped to the band (each edge visits only
/// the rows it spans). The polygon's interior meets the open band exactly in
/// x ∈ (xl, xr) when the polygon's y-range overlaps (j, j+1), so cell (i, j)
/// is occupied iff (i, i+1) meets (xl, xr). Touching a cell along an edge or
/// at a corner does not occupy it.
pub(crate) fn fill_convex(grid: &mut OccupancyGrid, poly: &[Point], s: &mut Scratch) {
    if poly.len() < 3 {
        return;
    }
    let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in poly {
        ymin = ymin.min(p.y);
        ymax = ymax.max(p.y);
    }
    let Some((j0, j1)) = open_span(ymin, ymax, grid.height()) else {
        return;
    };
    let rows = j1 - j0 + 1;
    s.xl.clear();
    s.xl.resize(rows, f64::INFINITY);
    s.xr.clear();
    s.xr.resize(rows, f64::NEG_INFINITY);
    let n = poly.len();
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let (lo, hi) = (a.y.min(b.y), a.y.max(b.y));
        // Closed bands [j, j+1] meeting [lo, hi]: j ∈ [ceil(lo) − 1, floor(hi)].
        let first = (lo.ceil() - 1.0).max(j0 as f64);
        let last = hi.floor().min(j1 as f64);
        if first > last {
            continue;
        }
        let edge = Mono::line(a, b);
        for j in first as usize..=last as usize {
            let (x1, x2) = if a.y == b.y {
                (a.x, b.x)
            } else {
                (
                    edge.x_at(lo.max(j as f64)),
                    edge.x_at(hi.min(j as f64 + 1.0)),
                )
            };
            let r = j - j0;
            s.xl[r] = s.xl[r].min(x1.min(x2));
            s.xr[r] = s.xr[r].max(x1.max(x2));
        }
    }
    for r in 0..rows {
        if s.xl[r] < s.xr[r] {
            if let Some((i0, i1)) = open_span(s.xl[r], s.xr[r], grid.width()) {
                for i in i0..=i1 {
                    grid.set(i, j0 + r, true);
                }
            }
        }
    }
}

/// Appends, in boundary order, every cell whose interior the boundary passes
/// through (section 2.2, Step 1: the marked grid elements M), clipped to the
/// grid. Consecutive repeats are not appended.
///
/// Exact: a monotone piece crosses row band j in one connected run whose
/// x-range is spanned by its x at the ends of its y-range clipped to the
/// band; the cells of that row it enters are those whose open x-interval
/// meets that range. Rows are visited in the piece's direction of travel in y,
/// cells within a row in its direction in x, which is the order the boundary
/// visits them. A piece running exactly along a grid line enters no interior.
pub(crate) fn mark_boundary(monos: &[Mono], width: usize, height: usize, out: &mut Vec<Cell>) {
    let push = |i: usize, j: usize, out: &mut Vec<Cell>| {
        let c = Cell::new(i as u32, j as u32);
        if out.last() != Some(&c) {
            out.push(c);
        }
    };
    for m in monos {
        let (a, b) = (m.a, m.b);
        let rightward = b.x >= a.x;
        let row = |j: usize, x1: f64, x2: f64, out: &mut Vec<Cell>| {
            let (xl, xr) = (x1.min(x2), x1.max(x2));
            let span = if xl == xr {
                // Vertical run: inside a column unless exactly on a grid line.
                (xl.fract() != 0.0 && xl >= 0.0 && xl < width as f64)
                    .then_some((xl as usize, xl as usize))
            } else {
                open_span(xl, xr, width)
            };
            if let Some((i0, i1)) = span {
                if rightward {
                    (i0..=i1).for_each(|i| push(i, j, out));
                } else {
                    (i0..=i1).rev().for_each(|i| push(i, j, out));
                }
            }
        };
        if a.y == b.y {
            // Horizontal: inside row floor(y) unless exactly on a grid line.
            if a.y.fract() != 0.0 && a.y >= 0.0 && a.y < height as f64 && a.x != b.x {
                row(a.y as usize, a.x, b.x, out);
            }
            continue;
        }
        let (lo, hi) = (a.y.min(b.y), a.y.max(b.y));
        let Some((j0, j1)) = open_span(lo, hi, height) else {
            continue;
        };
        let visit = |j: usize, out: &mut Vec<Cell>| {
            let x1 = m.x_at(lo.max(j as f64));
            let x2 = m.x_at(hi.min(j as f64 + 1.0));
            row(j, x1, x2, out);
        };
        if b.y > a.y {
            (j0..=j1).for_each(|j| visit(j, out));
        } else {
            (j0..=j1).rev().for_each(|j| visit(j, out));
        }
    }
}

/// Occupies every cell whose centre lies inside the closed boundary (even–odd
/// rule over the crossings of each row's centre line y = j + ½, with the
/// usual half-open rule at vertices). Together with the marked boundary cells
/// this is the exact positive-area rasterization of the enclosed region: a
/// cell the boundary does not enter lies wholly inside or wholly outside, and
/// its centre says which.
pub(crate) fn fill_enclosed(grid: &mut OccupancyGrid, monos: &[Mono], s: &mut Scratch) {
    let (w, h) = (grid.width(), grid.height());
    s.crossings.clear();
    for m in monos {
        let (lo, hi) = (m.a.y.min(m.b.y), m.a.y.max(m.b.y));
        if lo == hi {
            continue;
        }
        // Rows whose centre y = j + ½ satisfies lo ≤ y < hi.
        let first = (lo - 0.5).ceil().max(0.0);
        let last = ((hi - 0.5).ceil() - 1.0).min(h as f64 - 1.0);
        if first > last {
            continue;
        }
        for j in first as usize..=last as usize {
            s.crossings.push((j as u32, m.x_at(j as f64 + 0.5)));
        }
    }
    s.crossings
        .sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    for run in s.crossings.chunk_by(|a, b| a.0 == b.0) {
        let j = run[0].0 as usize;
        for pair in run.chunks_exact(2) {
            // Centres i + ½ within [x0, x1].
            let a = (pair[0].1 - 0.5).ceil().max(0.0);
            let b = (pair[1].1 - 0.5).floor().min(w as f64 - 1.0);
            if a <= b {
                for i in a as usize..=b as usize {
                    grid.set(i, j, true);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    fn occupied(g: &OccupancyGrid) -> Vec<(usize, usize)> {
        let mut v = vec![];
        for j in 0..g.height() {
            for i in 0..g.width() {
                if g.cells()[g.index(i, j)] {
                    v.push((i, j));
                }
            }
        }
        v
    }

    #[test]
    fn aligned_square_fills_exactly_its_cells() {
        let mut g = OccupancyGrid::new(6, 6, p(0.0, 0.0), 1.0);
        let sq = [p(1., 2.), p(3., 2.), p(3., 4.), p(1., 4.)];
        fill_convex(&mut g, &sq, &mut Scratch::default());
        assert_eq!(occupied(&g), vec![(1, 2), (2, 2), (1, 3), (2, 3)]);
    }

    #[test]
    fn triangle_touching_a_corner_does_not_occupy_it() {
        let mut g = OccupancyGrid::new(4, 4, p(0.0, 0.0), 1.0);
        // Hypotenuse from (2,0) to (0,2) passes through the corner (1,1).
        fill_convex(
            &mut g,
            &[p(0., 0.), p(2., 0.), p(0., 2.)],
            &mut Scratch::default(),
        );
        assert_eq!(occupied(&g), vec![(0, 0), (1, 0), (0, 1)]);
    }

    #[test]
    fn open_span_excludes_touching_cells() {
        assert_eq!(open_span(1.0, 3.0, 10), Some((1, 2)));
        assert_eq!(open_span(1.5, 3.2, 10), Some((1, 3)));
        assert_eq!(open_span(-4.0, 0.0, 10), None);
        assert_eq!(open_span(9.5, 20.0, 10), Some((9, 9)));
    }

    #[test]
    fn boundary_along_grid_lines_marks_nothing() {
        let sq = [
            Mono::line(p(1., 1.), p(3., 1.)),
            Mono::line(p(3., 1.), p(3., 3.)),
            Mono::line(p(3., 3.), p(1., 3.)),
            Mono::line(p(1., 3.), p(1., 1.)),
        ];
        let mut out = vec![];
        mark_boundary(&sq, 5, 5, &mut out);
        assert!(out.is_empty());
        let mut g = OccupancyGrid::new(5, 5, p(0.0, 0.0), 1.0);
        fill_enclosed(&mut g, &sq, &mut Scratch::default());
        assert_eq!(occupied(&g), vec![(1, 1), (2, 1), (1, 2), (2, 2)]);
    }

    #[test]
    fn diagonal_line_marks_cells_in_order() {
        let mut out = vec![];
        mark_boundary(&[Mono::line(p(0.5, 0.5), p(2.5, 1.5))], 4, 4, &mut out);
        assert_eq!(
            out,
            vec![
                Cell::new(0, 0),
                Cell::new(1, 0),
                Cell::new(1, 1),
                Cell::new(2, 1)
            ]
        );
    }
}
