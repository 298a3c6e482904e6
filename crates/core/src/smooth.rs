//! Floyd path smoothing (section 3.3, Figure 4) and path geometry helpers.
//!
//! Starting from the A* node sequence (S, S1, …, G), collinear nodes are
//! dropped, then any run of nodes i+1..j−1 is replaced by the straight
//! segment i→j whenever that segment keeps clearance > D (exact, via
//! [`crate::visibility::segment_clear`]) and the turns it creates at i and at j
//! stay within the turning limit (section 6.1). For each i the farthest such
//! j is taken; passes repeat until nothing changes (a fixed point). Each
//! shortcut replaces a polyline by the straight segment between its ends, so
//! the length never grows, and a path that respected the limits still does.

use crate::clearance::ClearanceField;
use crate::grid::OccupancyGrid;
use crate::visibility::segment_clear;
use crate::Point;

/// Tolerance for "no turn" / "within the turn limit", radians.
pub const ANGLE_EPS: f64 = 1e-9;

/// The turn at `b` between segments a→b and b→c, in [0, π]
/// (0 when either segment has zero length).
#[inline]
pub fn turn_angle(a: Point, b: Point, c: Point) -> f64 {
    let u = b - a;
    let v = c - b;
    if u.norm_squared() == 0.0 || v.norm_squared() == 0.0 {
        return 0.0;
    }
    let cross = u.x * v.y - u.y * v.x;
    let dot = u.dot(&v);
    cross.abs().atan2(dot)
}

/// Drops interior nodes where the path does not turn (and duplicate points).
pub fn remove_collinear(path: &[Point]) -> Vec<Point> {
    let mut out: Vec<Point> = Vec::with_capacity(path.len());
    for &p in path {
        if out.last() == Some(&p) {
            continue;
        }
        while out.len() >= 2 && turn_angle(out[out.len() - 2], out[out.len() - 1], p) <= ANGLE_EPS {
            out.pop();
        }
        out.push(p);
    }
    out
}

/// Total polyline length.
pub fn path_length(path: &[Point]) -> f64 {
    // A fold from +0.0: `Sum` starts at −0.0, which a one-point path would
    // report (and serialize) as its length.
    path.windows(2)
        .map(|w| (w[1] - w[0]).norm())
        .fold(0.0, |a, b| a + b)
}

/// Number of turns (interior nodes with a turn above [`ANGLE_EPS`]) and the largest turn.
pub fn turn_stats(path: &[Point]) -> (usize, f64) {
    let mut turns = 0;
    let mut max = 0.0f64;
    for w in path.windows(3) {
        let a = turn_angle(w[0], w[1], w[2]);
        if a > ANGLE_EPS {
            turns += 1;
        }
        max = max.max(a);
    }
    (turns, max)
}

/// Whether nodes `i` and `j` of `p` may be joined directly: clearance > D
/// and turns within `limit` at `i` (against `prev`) and at `j` (against `next`).
#[allow(clippy::too_many_arguments)]
fn joinable(
    grid: &OccupancyGrid,
    field: &ClearanceField,
    prev: Option<Point>,
    a: Point,
    b: Point,
    next: Option<Point>,
    d: f64,
    limit: f64,
) -> bool {
    if a == b {
        // Joining a node to a later visit of the same point cuts a loop
        // (a turn-limited search may circle to turn round): the path then
        // goes prev → a → next, and that turn is what must stay in the limit.
        // (`turn_angle` of a zero-length segment is 0, so the checks below
        // would let any loop go.)
        return match (prev, next) {
            (Some(p), Some(n)) => turn_angle(p, a, n) <= limit,
            _ => true,
        };
    }
    if prev.is_some_and(|p| turn_angle(p, a, b) > limit) {
        return false;
    }
    if next.is_some_and(|n| turn_angle(a, b, n) > limit) {
        return false;
    }
    segment_clear(grid, field, a, b, d)
}

/// One string-pulling pass over the raw nodes: from each kept node, extend
/// the segment node by node while it stays joinable, keep the last node that
/// was. Linear in the number of segment checks.
fn string_pull(
    grid: &OccupancyGrid,
    field: &ClearanceField,
    p: &[Point],
    d: f64,
    limit: f64,
) -> Vec<Point> {
    if p.len() <= 2 {
        return p.to_vec();
    }
    let mut out = vec![p[0]];
    let mut i = 0;
    let mut j = 2;
    while j < p.len() {
        let prev = (out.len() >= 2).then(|| out[out.len() - 2]);
        if joinable(
            grid,
            field,
            prev,
            p[i],
            p[j],
            p.get(j + 1).copied(),
            d,
            limit,
        ) {
            j += 1;
        } else {
            i = j - 1;
            // A loop cut back to its own start point adds no node: `prev`
            // must stay the real predecessor.
            if out.last() != Some(&p[i]) {
                out.push(p[i]);
            }
            j = i + 2;
        }
    }
    if out.last() != Some(&p[p.len() - 1]) {
        out.push(p[p.len() - 1]);
    }
    out
}

/// Floyd smoothing to a fixed point (see the module docs). `max_turn`:
/// largest allowed turn in radians, `None` for no limit.
///
/// A linear string-pulling pass over the raw nodes first lets shortcuts start
/// in the middle of straight runs; then collinear nodes are dropped and, for
/// each remaining node i, the farthest joinable node j replaces the run
/// between them, repeated until nothing changes.
pub fn floyd_smooth(
    grid: &OccupancyGrid,
    field: &ClearanceField,
    path: &[Point],
    safety_distance: f64,
    max_turn: Option<f64>,
) -> Vec<Point> {
    let d = safety_distance;
    let limit = max_turn.map_or(f64::INFINITY, |a| a + ANGLE_EPS);
    let mut dedup = path.to_vec();
    dedup.dedup();
    let mut p = remove_collinear(&string_pull(grid, field, &dedup, d, limit));
    loop {
        let mut changed = false;
        let mut i = 0;
        while i + 2 < p.len() {
            let n = p.len();
            let prev = i.checked_sub(1).map(|k| p[k]);
            if let Some(j) = (i + 2..n).rev().find(|&j| {
                joinable(
                    grid,
                    field,
                    prev,
                    p[i],
                    p[j],
                    p.get(j + 1).copied(),
                    d,
                    limit,
                )
            }) {
                p.drain(i + 1..j);
                changed = true;
            }
            i += 1;
        }
        let q = remove_collinear(&p);
        changed |= q.len() != p.len();
        p = q;
        if !changed {
            return p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_4;

    fn pts(v: &[(f64, f64)]) -> Vec<Point> {
        v.iter().map(|&(x, y)| Point::new(x, y)).collect()
    }

    #[test]
    fn cutting_a_loop_must_keep_the_turn_it_leaves_within_the_limit() {
        // Joining B to a later visit of B removes the loop between: the path
        // then turns at B from A→B to B→next.
        let g = OccupancyGrid::new(20, 20, Point::new(0.0, 0.0), 1.0);
        let f = ClearanceField::new(&g);
        let (a, b) = (Point::new(10.5, 10.5), Point::new(14.5, 10.5));
        let north = Point::new(14.5, 14.5);
        let north_east = Point::new(18.5, 14.5);
        let join = |next: Point| {
            joinable(
                &g,
                &f,
                Some(a),
                b,
                b,
                Some(next),
                0.0,
                FRAC_PI_4 + ANGLE_EPS,
            )
        };
        assert!(!join(north), "a 90° turn is left where the loop was");
        assert!(join(north_east));
        // With no neighbour on one side there is no turn to keep.
        assert!(joinable(&g, &f, None, b, b, Some(north), 0.0, FRAC_PI_4));
    }

    #[test]
    fn a_one_point_path_has_positive_zero_length() {
        let l = path_length(&pts(&[(0.5, 0.5)]));
        assert_eq!(l, 0.0);
        assert!(l.is_sign_positive(), "{l}");
        assert_eq!(path_length(&pts(&[(0.0, 0.0), (3.0, 4.0)])), 5.0);
    }

    #[test]
    fn drops_collinear_nodes() {
        let p = pts(&[(0.5, 0.5), (1.5, 0.5), (2.5, 0.5), (3.5, 1.5), (4.5, 2.5)]);
        assert_eq!(
            remove_collinear(&p),
            pts(&[(0.5, 0.5), (2.5, 0.5), (4.5, 2.5)])
        );
    }

    #[test]
    fn staircase_on_empty_map_becomes_one_segment() {
        let g = OccupancyGrid::from_fn(10, 10, |_, _| false);
        let f = ClearanceField::new(&g);
        let p = pts(&[
            (0.5, 0.5),
            (1.5, 1.5),
            (2.5, 1.5),
            (3.5, 2.5),
            (4.5, 2.5),
            (9.5, 2.5),
        ]);
        let s = floyd_smooth(&g, &f, &p, 0.8, None);
        assert_eq!(s, pts(&[(0.5, 0.5), (9.5, 2.5)]));
    }

    #[test]
    fn shortcut_respects_the_obstacle() {
        // Wall at column 3, rows 0..=5; path goes around its top.
        let g = OccupancyGrid::from_fn(8, 9, |i, j| i == 3 && j <= 5);
        let f = ClearanceField::new(&g);
        let mut p = vec![];
        p.extend((0..8).map(|y| Point::new(0.5, y as f64 + 0.5)));
        p.extend((1..7).map(|x| Point::new(x as f64 + 0.5, 7.5)));
        p.extend((0..7).rev().map(|y| Point::new(6.5, y as f64 + 0.5)));
        let s = floyd_smooth(&g, &f, &p, 0.8, None);
        assert!(s.len() >= 3, "must still go around the wall: {s:?}");
        assert!(path_length(&s) < path_length(&p));
        for w in s.windows(2) {
            assert!(segment_clear(&g, &f, w[0], w[1], 0.8));
        }
    }

    #[test]
    fn turn_limit_blocks_a_sharp_shortcut() {
        // Obstacle on the main diagonal blocks A→D; A→C would turn 66° at C,
        // B→D 66° at B: with a π/4 limit nothing may be shortcut.
        let g = OccupancyGrid::from_fn(10, 10, |i, j| (i, j) == (4, 4) || (i, j) == (5, 5));
        let f = ClearanceField::new(&g);
        let p = pts(&[(0.5, 0.5), (5.5, 0.5), (9.5, 4.5), (9.5, 9.5)]);
        assert_eq!(floyd_smooth(&g, &f, &p, 0.0, Some(FRAC_PI_4)), p);
        let free = floyd_smooth(&g, &f, &p, 0.0, None);
        assert_eq!(free, pts(&[(0.5, 0.5), (9.5, 4.5), (9.5, 9.5)]));
    }
}
