//! Exact clearance of straight segments: the safety-distance test of section
//! 3.2 (eqs 3–6) generalised from "perpendicular distance from an obstacle
//! point O to the line KG" to the exact distance from the *segment* to every
//! occupied cell taken as a closed square.
//!
//! The distance between a segment and a convex square is attained at a vertex
//! of one of them (or is 0 when they intersect), so
//! [`segment_square_distance`] is exact. Segments are walked along their
//! length; the clearance field bounds the distance around every point (it is
//! exact at cell centres and 1-Lipschitz), which lets the walk skip stretches
//! that provably stay clear. Only near obstacles are the occupied cells within
//! the threshold of a one-cell piece of the segment examined exactly.
//!
//! All functions take world coordinates and return world units.

use crate::clearance::ClearanceField;
use crate::grid::OccupancyGrid;
use crate::Point;

/// Skip only when the proven margin is at least this many cells (keeps the
/// walk from crawling; below it an exact piece is examined instead).
const MIN_SKIP: f64 = 0.25;
/// Length of an exactly examined piece, in cells.
const PIECE: f64 = 1.0;
/// Safety margin on skips in the clear/not-clear test (cells).
const SKIP_EPS: f64 = 1e-9;

/// Distance from point (px, py) to segment (ax, ay)–(bx, by).
#[inline]
pub fn point_segment_distance(px: f64, py: f64, ax: f64, ay: f64, bx: f64, by: f64) -> f64 {
    let (dx, dy) = (bx - ax, by - ay);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((px - ax) * dx + (py - ay) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (ax + t * dx, ay + t * dy);
    ((px - qx).powi(2) + (py - qy).powi(2)).sqrt()
}

#[inline]
fn point_box_distance(px: f64, py: f64, x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    let dx = (x0 - px).max(px - x1).max(0.0);
    let dy = (y0 - py).max(py - y1).max(0.0);
    (dx * dx + dy * dy).sqrt()
}

/// Whether segment a–b meets the closed box [x0, x1] × [y0, y1] (slab clipping).
fn segment_meets_box(
    (ax, ay): (f64, f64),
    (bx, by): (f64, f64),
    (x0, y0, x1, y1): (f64, f64, f64, f64),
) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, d, lo, hi) in [(ax, bx - ax, x0, x1), (ay, by - ay, y0, y1)] {
        if d == 0.0 {
            if p < lo || p > hi {
                return false;
            }
        } else {
            let (mut u, mut v) = ((lo - p) / d, (hi - p) / d);
            if u > v {
                std::mem::swap(&mut u, &mut v);
            }
            t0 = t0.max(u);
            t1 = t1.min(v);
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Exact distance, in cell units, from segment a–b (grid coordinates, cell
/// units) to the closed unit square of cell (i, j).
pub fn segment_square_distance(ax: f64, ay: f64, bx: f64, by: f64, i: i64, j: i64) -> f64 {
    let (x0, y0, x1, y1) = (i as f64, j as f64, i as f64 + 1.0, j as f64 + 1.0);
    if segment_meets_box((ax, ay), (bx, by), (x0, y0, x1, y1)) {
        return 0.0;
    }
    let mut best =
        point_box_distance(ax, ay, x0, y0, x1, y1).min(point_box_distance(bx, by, x0, y0, x1, y1));
    for (cx, cy) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
        best = best.min(point_segment_distance(cx, cy, ax, ay, bx, by));
    }
    best
}

/// Walks segment a–b (grid coordinates). `clear_threshold = Some(d)`: returns
/// as soon as a distance ≤ d is found (that distance), else +∞. `None`:
/// returns the exact minimum distance. Cell units.
fn walk(
    grid: &OccupancyGrid,
    field: &ClearanceField,
    a: (f64, f64),
    b: (f64, f64),
    clear_threshold: Option<f64>,
) -> f64 {
    if grid.occupied_count() == 0 {
        return f64::INFINITY;
    }
    let (w, h) = (grid.width(), grid.height());
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    let at = |t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
    let cell_at = |x: f64, y: f64| {
        let i = (x.floor().max(0.0) as usize).min(w - 1);
        let j = (y.floor().max(0.0) as usize).min(h - 1);
        (i, j)
    };
    // Lower bound of the distance at (x, y) from the field at its cell centre,
    // and (min mode) an upper bound from that centre's nearest occupied cell.
    let bounds = |x: f64, y: f64| -> (f64, f64) {
        let (i, j) = cell_at(x, y);
        let c = (field.dist2_quarter_cells(i, j) as f64).sqrt() * 0.5;
        let off = ((x - (i as f64 + 0.5)).powi(2) + (y - (j as f64 + 0.5)).powi(2)).sqrt();
        let upper = field
            .nearest_occupied(grid.index(i, j))
            .map_or(f64::INFINITY, |n| {
                crate::clearance::point_square_distance_cells(x, y, n)
            });
        (c - off, upper)
    };
    let mut best = match clear_threshold {
        Some(_) => f64::INFINITY,
        None => bounds(a.0, a.1).1,
    };
    let mut t = 0.0f64;
    loop {
        let (x, y) = at(t);
        let (lower, _) = bounds(x, y);
        let thresh = clear_threshold.unwrap_or(best);
        let margin = lower
            - thresh
            - if clear_threshold.is_some() {
                SKIP_EPS
            } else {
                0.0
            };
        if margin >= MIN_SKIP && len > 0.0 {
            if t >= 1.0 {
                break;
            }
            t = (t + margin / len).min(1.0);
            if t >= 1.0 {
                // The stretch up to b is clear; b itself was covered by the skip.
                break;
            }
            continue;
        }
        // Examine the piece [t, t1] exactly.
        let t1 = if len > 0.0 {
            (t + PIECE / len).min(1.0)
        } else {
            1.0
        };
        let (qx, qy) = at(t1);
        let reach = thresh.min(1e7);
        let i0 = ((x.min(qx) - reach).floor() as i64 - 1).max(0);
        let i1 = ((x.max(qx) + reach).floor() as i64).min(w as i64 - 1);
        let j0 = ((y.min(qy) - reach).floor() as i64 - 1).max(0);
        let j1 = ((y.max(qy) + reach).floor() as i64).min(h as i64 - 1);
        let occ = grid.cells();
        for j in j0..=j1 {
            let row = j as usize * w;
            for i in i0..=i1 {
                if !occ[row + i as usize] {
                    continue;
                }
                // Against the whole segment: exact even where it merely touches a
                // corner (interpolated piece ends would round off it).
                let dd = segment_square_distance(a.0, a.1, b.0, b.1, i, j);
                if let Some(d) = clear_threshold {
                    if dd <= d {
                        return dd;
                    }
                } else if dd < best {
                    best = dd;
                }
            }
        }
        if t1 >= 1.0 {
            break;
        }
        t = t1;
    }
    match clear_threshold {
        Some(_) => f64::INFINITY,
        None => best,
    }
}

/// Whether every point of segment a–b keeps distance strictly greater than
/// `d` from every occupied cell (section 3.2: the path is kept iff d > D).
pub fn segment_clear(
    grid: &OccupancyGrid,
    field: &ClearanceField,
    a: Point,
    b: Point,
    d: f64,
) -> bool {
    let r = grid.resolution();
    let ga = grid.to_grid(a);
    let gb = grid.to_grid(b);
    walk(grid, field, ga, gb, Some(d / r)).is_infinite()
}

/// Exact distance from segment a–b to the nearest occupied cell
/// (+∞ when the map has no occupied cell).
pub fn segment_clearance(grid: &OccupancyGrid, field: &ClearanceField, a: Point, b: Point) -> f64 {
    let r = grid.resolution();
    walk(grid, field, grid.to_grid(a), grid.to_grid(b), None) * r
}

/// Exact distance from point p to the nearest occupied cell.
pub fn point_clearance(grid: &OccupancyGrid, field: &ClearanceField, p: Point) -> f64 {
    segment_clearance(grid, field, p, p)
}

/// Exact clearance (world units) of the move from the centre of `from` to the
/// centre of its neighbour in direction `dir` (see [`crate::astar`]'s edge
/// rule): the smaller endpoint clearance, or, for a diagonal, √2·k·r when a
/// cell touching the interior corner at offset k is occupied and closer.
pub fn grid_move_clearance(
    grid: &OccupancyGrid,
    field: &ClearanceField,
    from: crate::grid::Cell,
    dir: u8,
) -> f64 {
    let (di, dj) = crate::moves::DIRS[dir as usize];
    let (ci, cj) = (from.i as i64, from.j as i64);
    let (ni, nj) = (ci + di as i64, cj + dj as i64);
    let r = grid.resolution();
    let mut best = field
        .at_index(grid.index(ci as usize, cj as usize))
        .min(field.at_index(grid.index(ni as usize, nj as usize)));
    if di != 0 && dj != 0 {
        let (mx, my) = (ci + (di as i64 + 1) / 2, cj + (dj as i64 + 1) / 2);
        let (px, py) = (di as i64, -(dj as i64));
        let mut k = 0i64;
        // Beyond k = w + h every corner lies outside the grid.
        let kmax = (grid.width() + grid.height()) as i64;
        while k <= kmax && crate::astar::SQRT2 * k as f64 * r < best {
            let hit = [-1i64, 1].iter().any(|&sg| {
                let (x, y) = (mx + sg * k * px, my + sg * k * py);
                [(x - 1, y - 1), (x, y - 1), (x - 1, y), (x, y)]
                    .iter()
                    .any(|&(a, b)| grid.in_bounds(a, b) && grid.is_occupied(a, b))
            });
            if hit {
                best = crate::astar::SQRT2 * k as f64 * r;
                break;
            }
            k += 1;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(g: &OccupancyGrid, a: (f64, f64), b: (f64, f64)) -> f64 {
        let mut best = f64::INFINITY;
        for j in 0..g.height() as i64 {
            for i in 0..g.width() as i64 {
                if g.is_occupied(i, j) {
                    best = best.min(segment_square_distance(a.0, a.1, b.0, b.1, i, j));
                }
            }
        }
        best
    }

    #[test]
    fn segment_square_distance_cases() {
        // Horizontal segment above the unit square at (0,0): distance 0.5.
        assert!((segment_square_distance(-1.0, 1.5, 2.0, 1.5, 0, 0) - 0.5).abs() < 1e-12);
        // Crossing the square: 0.
        assert_eq!(segment_square_distance(-1.0, 0.5, 2.0, 0.5, 0, 0), 0.0);
        // A diagonal through the corner (1, 1) touches the square; one further out passes at √2/2.
        assert_eq!(segment_square_distance(0.0, 2.0, 2.0, 0.0, 0, 0), 0.0);
        let d = segment_square_distance(0.0, 3.0, 3.0, 0.0, 0, 0);
        assert!((d - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        // Against sampled minimisation.
        let mut s = 0.0f64;
        for k in 0..=10000 {
            let t = k as f64 / 10000.0;
            let (x, y) = (-2.0 + 5.0 * t, 3.0 - 1.3 * t);
            let v = point_box_distance(x, y, 0.0, 0.0, 1.0, 1.0);
            if k == 0 || v < s {
                s = v;
            }
        }
        let d = segment_square_distance(-2.0, 3.0, 3.0, 1.7, 0, 0);
        assert!((d - s).abs() < 1e-6 && d <= s + 1e-12);
    }

    #[test]
    fn a_segment_through_an_obstacle_corner_is_not_clear_at_zero_distance() {
        let g = OccupancyGrid::from_fn(15, 8, |i, j| (i, j) == (12, 0));
        let f = ClearanceField::new(&g);
        let (a, b) = (Point::new(13.5, 0.5), Point::new(11.5, 2.5));
        assert!(!segment_clear(&g, &f, a, b, 0.0));
        assert_eq!(segment_clearance(&g, &f, a, b), 0.0);
    }

    #[test]
    fn empty_map_is_infinitely_clear() {
        let g = OccupancyGrid::from_fn(5, 5, |_, _| false);
        let f = ClearanceField::new(&g);
        assert!(segment_clear(
            &g,
            &f,
            Point::new(0.5, 0.5),
            Point::new(4.5, 4.5),
            100.0
        ));
        assert_eq!(
            segment_clearance(&g, &f, Point::new(0.5, 0.5), Point::new(4.5, 4.5)),
            f64::INFINITY
        );
    }

    proptest! {
        #[test]
        fn segment_clearance_matches_brute_force(
            w in 1usize..40, h in 1usize..40, seed in any::<u64>(), density in 0.0f64..0.2,
            ax in 0.0f64..1.0, ay in 0.0f64..1.0, bx in 0.0f64..1.0, by in 0.0f64..1.0,
            d in 0.0f64..4.0
        ) {
            let g = OccupancyGrid::pseudo_random(w, h, seed, density);
            let f = ClearanceField::new(&g);
            let a = (ax * w as f64, ay * h as f64);
            let b = (bx * w as f64, by * h as f64);
            let truth = brute(&g, a, b);
            let got = segment_clearance(&g, &f, Point::new(a.0, a.1), Point::new(b.0, b.1));
            if truth.is_infinite() {
                prop_assert!(got.is_infinite());
            } else {
                prop_assert!((got - truth).abs() < 1e-9, "got {} truth {}", got, truth);
            }
            let clear = segment_clear(&g, &f, Point::new(a.0, a.1), Point::new(b.0, b.1), d);
            prop_assert_eq!(clear, truth > d, "truth {} d {}", truth, d);
        }

        #[test]
        fn grid_move_clearance_is_exact(
            seed in any::<u64>(), density in 0.0f64..0.3, i in 1u32..8, j in 1u32..8, dir in 0u8..8
        ) {
            let g = OccupancyGrid::pseudo_random(10, 10, seed, density);
            let f = ClearanceField::new(&g);
            let (di, dj) = crate::moves::DIRS[dir as usize];
            let a = (i as f64 + 0.5, j as f64 + 0.5);
            let b = (a.0 + di as f64, a.1 + dj as f64);
            let truth = brute(&g, a, b);
            let got = grid_move_clearance(&g, &f, crate::grid::Cell::new(i, j), dir);
            if truth.is_finite() {
                prop_assert!((got - truth).abs() < 1e-9, "got {} truth {}", got, truth);
            } else {
                prop_assert!(got.is_infinite());
            }
        }

        #[test]
        fn clearance_scales_with_resolution(seed in any::<u64>(), ax in 0.0f64..1.0, by in 0.0f64..1.0) {
            let base = OccupancyGrid::pseudo_random(20, 20, seed, 0.1);
            let mut g = OccupancyGrid::new(20, 20, Point::new(-3.0, 7.0), 0.25);
            for j in 0..20 { for i in 0..20 { if base.is_occupied(i as i64, j as i64) { g.set(i, j, true); } } }
            let f = ClearanceField::new(&g);
            let (a, b) = ((ax * 20.0, 0.3), (19.7, by * 20.0));
            let truth = brute(&g, a, b) * 0.25;
            let pa = Point::new(-3.0 + a.0 * 0.25, 7.0 + a.1 * 0.25);
            let pb = Point::new(-3.0 + b.0 * 0.25, 7.0 + b.1 * 0.25);
            let got = segment_clearance(&g, &f, pa, pb);
            if truth.is_finite() { prop_assert!((got - truth).abs() < 1e-9); }
        }
    }
}
