//! Turning the grid search result into the final path: endpoint checks and
//! joins, key nodes, exact path clearance.

use super::{Endpoint, PlanError, PlanRequest};
use crate::grid::Cell;
use crate::map::Coord;
use crate::preprocess::ProcessedMap;
use crate::smooth::{turn_angle, ANGLE_EPS};
use crate::visibility::{point_clearance, segment_clear, segment_clearance};
use crate::Point;

/// The cell of an endpoint, checked: inside the grid, not occupied, centre
/// and point both with clearance > D.
pub(super) fn endpoint_cell(
    map: &ProcessedMap,
    p: Coord,
    which: Endpoint,
    d: f64,
) -> Result<Cell, PlanError> {
    let grid = &map.grid;
    let cell = grid
        .cell_of(p.to_point())
        .ok_or(PlanError::OutOfBounds { which, point: p })?;
    if grid.is_occupied_cell(cell) {
        return Err(PlanError::Blocked { which, point: p });
    }
    let idx = grid.index(cell.i as usize, cell.j as usize);
    let too_close = |clearance: f64| PlanError::TooClose {
        which,
        point: p,
        clearance,
        safety_distance: d,
    };
    if !map.clearance.exceeds(idx, d) {
        return Err(too_close(map.clearance.at_index(idx)));
    }
    if grid.center(cell) != p.to_point() {
        let c = point_clearance(grid, &map.clearance, p.to_point());
        if c <= d {
            return Err(too_close(c));
        }
    }
    Ok(cell)
}

/// Joins the requested start and goal points to the grid path of cell
/// centres (see [`Planner::plan`]).
///
/// The start point is joined to the first node c_m, trying m = 1, 0, 2, 3, …,
/// whose segment keeps clearance > D and whose turn at c_m is within the
/// limit; the goal likewise from the last such node. If only the turn limit
/// prevents every join, no path satisfies the request: `Unreachable`.
pub(super) fn attach_endpoints(
    map: &ProcessedMap,
    centres: &[Point],
    req: &PlanRequest,
    nodes_expanded: usize,
) -> Result<Vec<Point>, PlanError> {
    let (grid, field, d) = (&map.grid, &map.clearance, req.safety_distance);
    let limit = req.max_turn_angle.map_or(f64::INFINITY, |a| a + ANGLE_EPS);
    let clear = |a: Point, b: Point| segment_clear(grid, field, a, b, d);
    let s = req.start.to_point();
    let g = req.goal.to_point();
    let n = centres.len();

    // Start side.
    let mut path: Vec<Point> = Vec::with_capacity(n + 2);
    if centres[0] == s {
        path.extend_from_slice(centres);
    } else {
        let order = (1..2.min(n)).chain(std::iter::once(0)).chain(2..n);
        let join = order.into_iter().find(|&m| {
            (m + 1 == n || turn_angle(s, centres[m], centres[m + 1]) <= limit)
                && clear(s, centres[m])
        });
        match join {
            Some(m) => {
                path.push(s);
                path.extend_from_slice(&centres[m..]);
            }
            None => {
                return Err(endpoint_failure(
                    map,
                    req,
                    Endpoint::Start,
                    centres[0],
                    nodes_expanded,
                ))
            }
        }
    }

    // Goal side: path = [p_0 = s, …, p_k].
    let k = path.len() - 1;
    if path[k] != g {
        let order = k
            .checked_sub(1)
            .into_iter()
            .chain(std::iter::once(k))
            .chain((0..k.saturating_sub(1)).rev());
        let join = order.into_iter().find(|&m| {
            (m == 0 || turn_angle(path[m - 1], path[m], g) <= limit) && clear(path[m], g)
        });
        match join {
            Some(m) => {
                path.truncate(m + 1);
                path.push(g);
            }
            None => {
                return Err(endpoint_failure(
                    map,
                    req,
                    Endpoint::Goal,
                    centres[n - 1],
                    nodes_expanded,
                ))
            }
        }
    }
    if path.len() == 2 && path[0] == path[1] {
        path.pop();
    }
    Ok(path)
}

/// Why an endpoint could not be joined: its own stub to its cell centre is
/// too close to an obstacle, or only the turn limit prevented every join.
fn endpoint_failure(
    map: &ProcessedMap,
    req: &PlanRequest,
    which: Endpoint,
    centre: Point,
    nodes_expanded: usize,
) -> PlanError {
    let point = match which {
        Endpoint::Start => req.start,
        Endpoint::Goal => req.goal,
    };
    let c = segment_clearance(&map.grid, &map.clearance, point.to_point(), centre);
    if c <= req.safety_distance {
        PlanError::TooClose {
            which,
            point,
            clearance: c,
            safety_distance: req.safety_distance,
        }
    } else {
        PlanError::Unreachable { nodes_expanded }
    }
}

/// Start, every turning point, goal.
pub(super) fn key_nodes(path: &[Point]) -> Vec<Point> {
    let mut out = Vec::new();
    if let Some(&first) = path.first() {
        out.push(first);
    }
    for w in path.windows(3) {
        if turn_angle(w[0], w[1], w[2]) > ANGLE_EPS {
            out.push(w[1]);
        }
    }
    if path.len() >= 2 {
        out.push(*path.last().unwrap());
    }
    out
}

/// Exact minimum distance from the path (nodes and edges) to an occupied cell.
pub(super) fn path_clearance(map: &ProcessedMap, path: &[Point]) -> f64 {
    let (grid, field) = (&map.grid, &map.clearance);
    if path.len() == 1 {
        return point_clearance(grid, field, path[0]);
    }
    let mut best = f64::INFINITY;
    for w in path.windows(2) {
        let c = match adjacent_centres(grid, w[0], w[1]) {
            Some((a, dir)) => crate::visibility::grid_move_clearance(grid, field, a, dir),
            None => segment_clearance(grid, field, w[0], w[1]),
        };
        best = best.min(c);
    }
    best
}

/// When `a` and `b` are centres of 8-adjacent cells: the cell of `a` and the direction.
fn adjacent_centres(grid: &crate::grid::OccupancyGrid, a: Point, b: Point) -> Option<(Cell, u8)> {
    let ca = grid.cell_of(a)?;
    let cb = grid.cell_of(b)?;
    if grid.center(ca) != a || grid.center(cb) != b {
        return None;
    }
    let di = cb.i as i32 - ca.i as i32;
    let dj = cb.j as i32 - ca.j as i32;
    let dir = crate::moves::DIRS.iter().position(|&x| x == (di, dj))?;
    Some((ca, dir as u8))
}
