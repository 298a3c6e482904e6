//! Best-first search over the 8-connected grid: standard A* (f = g + h) and
//! the paper's improved evaluation f = a·g + (π/2 − arctan K)·h (section 3.1,
//! eq. 2), on the free space eroded by the safety distance D (section 3.2).
//!
//! Nodes are cell centres. Moves cost 1 (straight) or √2 (diagonal) cells;
//! the heuristic is the octile distance, which is consistent for these costs,
//! so standard A* is optimal without reopening closed states.
//!
//! ## Which moves are allowed (exact, no sampling)
//! A node is usable iff its centre's clearance is > D
//! ([`ClearanceField::exceeds`]). The distance between a segment and a convex
//! square is attained at a vertex of one of them, so for a move between two
//! usable centres only the square corners that project strictly inside the
//! segment can come closer than its endpoints:
//! * a straight move has none closer than its endpoints: its clearance is the
//!   smaller endpoint clearance, always > D;
//! * a diagonal move from cell (a, b) by (di, dj) has the interior lattice
//!   points M ± k·(di, −dj), M = (a + (di+1)/2, b + (dj+1)/2), k ≥ 0, at
//!   distance √2·k cells. k = 0 is the shared corner of the two side cells:
//!   the no-corner-cutting rule (both side cells free). For k ≥ 1 the move is
//!   invalid when √2·k·r ≤ D and any cell having that corner is occupied.
//!
//! The claim is checked against brute-force segment-to-square distances by
//! the `diagonal_rule_matches_brute_force` proptest below.
//!
//! ## Turning-angle limit (section 6.1)
//! With a limit, the search runs over (cell, heading) states: heading h is the
//! direction of the move that reached the cell (8 headings, 45° apart), and a
//! move in direction d from heading h is allowed iff the turn between them,
//! `heading_steps(h, d)·π/4`, is within the limit. The start state has no heading.
//!
//! ## Exact costs and tie-breaking
//! g is kept as the counts of straight and diagonal moves, so a path's cost
//! s + d·√2 is rounded once, whatever the order of its moves, and so is
//! standard A*'s f = A + B·√2 (integers A, B). Equal-cost alternatives
//! therefore have bit-identical keys: ties are real ties, broken towards the
//! most recently pushed state (depth-first along f-plateaus, like the usual
//! larger-g rule), and the reported cost carries no accumulated rounding.
//!
//! ## Performance
//! [`SearchSpace`] owns preallocated arrays indexed by state, reused across
//! queries: g (8 bytes) and one byte of parent heading and closed flag, the
//! only per-state data the inner loop reads, and the list of states a query
//! touched, which the next query resets instead of clearing everything. The
//! arrays are grown as zeroed allocations (an unseen state is all-zero), so
//! the OS commits only the pages a search touches: a short query on a huge
//! map costs what it visits, not 81 bytes per cell. The
//! open list uses lazy deletion: for standard A*, whose f never decreases
//! and exceeds the expanded f by at most 2√2, a ring of fine buckets (O(1)
//! push and pop in exact order, `open::RingQueue`); for the improved search,
//! whose f is not monotone, a 4-ary heap. The legal moves out of a cell at
//! D = 0 come from one precomputed byte per cell ([`OccupancyGrid::moves`]),
//! so an expansion visits only their set bits, with no bounds or corner
//! tests, and skips those its parent already relaxed better (`PRUNE`). No
//! allocation happens per expansion.

use crate::clearance::ClearanceField;
use crate::grid::{Cell, OccupancyGrid};
use crate::moves::is_diagonal;
pub use crate::moves::{heading_steps, DIRS};
use open::{Entry, QuadHeap, RingQueue};
use std::time::Instant;

mod open;

/// √2, the cost of a diagonal move in cells.
pub const SQRT2: f64 = std::f64::consts::SQRT_2;

/// Marker for "no heading" (the start state) and "no parent".
const NO_HEADING: u8 = 8;
/// States per cell in heading mode: 8 headings plus the heading-less start.
const HEADING_SLOTS: usize = 9;
const CLOSED: u8 = 0x80;
/// `PRUNE[d][m]`: the moves out of a cell n reached from its parent p by
/// direction d that cannot lower a g-score, given p's legal moves m (cell
/// mode only). Moving back reaches p, which is closed. A neighbour x of n
/// that p reaches by a legal move f (x = p + f) costs c(f) ≤ √2 from p but
/// at least 2 through n, and p, expanded before n, already relaxed x: the
/// relaxation through n would fail, so it is not tried. The pruning skips
/// only failing relaxations, so expansions and results are unchanged. With
/// D ≥ √2·r a legal diagonal at D = 0 may still be refused for its corners,
/// so the search then passes m = 0 (only the move back is pruned).
static PRUNE: [[u8; 256]; 8] = prune_table();

const fn prune_table() -> [[u8; 256]; 8] {
    let mut t = [[0u8; 256]; 8];
    let mut d = 0;
    while d < 8 {
        let mut m = 0;
        while m < 256 {
            let mut bits = 1u8 << ((d + 4) % 8);
            let mut e = 0;
            while e < 8 {
                let (x, y) = (DIRS[d].0 + DIRS[e].0, DIRS[d].1 + DIRS[e].1);
                let mut f = 0;
                while f < 8 {
                    if DIRS[f].0 == x && DIRS[f].1 == y && (m >> f) & 1 == 1 {
                        bits |= 1 << e;
                    }
                    f += 1;
                }
                e += 1;
            }
            t[d][m] = bits;
            m += 1;
        }
        d += 1;
    }
    t
}

/// g of an untouched state (as move counts; never a real path's: that would
/// take 2^32 − 1 moves of each kind, more than there are states).
const UNSEEN: u64 = u64::MAX;
/// One diagonal move in the packed move counts of g.
const DIAGONAL_MOVE: u64 = 1 << 32;
const STRAIGHT_MASK: u64 = (1 << 32) - 1;

/// The length in cells of packed move counts: s + d·√2, rounded once, so
/// that paths with equal counts have bit-identical lengths whatever the
/// order of their moves.
#[inline]
fn length(g: u64) -> f64 {
    (g & STRAIGHT_MASK) as f64 + (g >> 32) as f64 * SQRT2
}

/// How often (in expansions) the deadline is checked.
const DEADLINE_STRIDE: usize = 4096;

/// Octile distance in cells between cells `a` and `b`: the exact shortest
/// 8-connected distance on an empty grid.
#[inline]
pub fn octile(a: Cell, b: Cell) -> f64 {
    let di = a.i.abs_diff(b.i) as f64;
    let dj = a.j.abs_diff(b.j) as f64;
    let (lo, hi) = if di < dj { (di, dj) } else { (dj, di) };
    (hi - lo) + SQRT2 * lo
}

/// The evaluation function of the search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Weighting {
    /// f(n) = g(n) + h(n): standard A*, optimal.
    Standard,
    /// f(n) = a·g(n) + w·h(n) with a = d(n, goal) / d(start, goal) (Euclidean)
    /// and w = π/2 − arctan K (eq. 2). a = 0 when start == goal.
    Improved { heuristic_weight: f64 },
}

/// One search query on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchParams {
    pub start: Cell,
    pub goal: Cell,
    /// Safety distance D in world units (≥ 0).
    pub safety_distance: f64,
    /// Largest allowed turn between consecutive moves, in 45° steps (0..=3);
    /// `None`: unrestricted (cell states only).
    pub max_turn_steps: Option<u8>,
    pub weighting: Weighting,
    /// Budget in expanded states.
    pub max_expansions: usize,
    pub deadline: Option<Instant>,
}

/// A found grid path.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchOutcome {
    /// Cells from start to goal.
    pub cells: Vec<Cell>,
    /// Path cost in world units (sum of r and √2·r moves).
    pub cost: f64,
    pub nodes_expanded: usize,
}

/// Why a search ended without a path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SearchError {
    #[error("the open list emptied after {nodes_expanded} expansions")]
    Unreachable { nodes_expanded: usize },
    #[error("budget of expansions exhausted after {nodes_expanded}")]
    BudgetExceeded { nodes_expanded: usize },
    #[error("deadline passed after {nodes_expanded} expansions")]
    DeadlineExceeded { nodes_expanded: usize },
}

/// Reusable search buffers (see the module docs). One per thread or worker.
#[derive(Debug, Default)]
pub struct SearchSpace {
    /// Best known g per state as move counts: straight moves in the low 32
    /// bits, diagonal moves in the high 32 (g = s + d·√2 cells, see
    /// [`length`]), stored bitwise complemented so that `UNSEEN` is 0: a
    /// fresh array is zeroed memory the OS commits page by page, so a short
    /// search on a huge map keeps only the pages it touched resident.
    /// Read and write through [`SearchSpace::g`] / [`SearchSpace::set_g`].
    g: Vec<u64>,
    /// Per state, low bits: heading of the parent state (cell mode: the
    /// incoming move direction); `CLOSED` bit once expanded.
    info: Vec<u8>,
    /// States whose `g` or `info` the last query set.
    touched: Vec<u32>,
    heap: QuadHeap,
    ring: RingQueue,
}

impl SearchSpace {
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of states the buffers currently hold.
    pub fn capacity(&self) -> usize {
        self.g.len()
    }

    #[inline]
    fn g(&self, state: usize) -> u64 {
        !self.g[state]
    }

    #[inline]
    fn set_g(&mut self, state: usize, g: u64) {
        self.g[state] = !g;
    }

    fn prepare(&mut self, states: usize) {
        for &s in &self.touched {
            self.g[s as usize] = !UNSEEN;
            self.info[s as usize] = 0;
        }
        self.touched.clear();
        if self.g.len() < states {
            // Fresh zeroed allocations (all states UNSEEN), not `resize`,
            // which would write, and so commit, every page.
            self.g = vec![!UNSEEN; states];
            self.info = vec![0; states];
        }
        self.heap.clear();
        self.ring.clear();
    }

    /// Runs one search. `grid` and `field` must describe the same map.
    pub fn search(
        &mut self,
        grid: &OccupancyGrid,
        field: &ClearanceField,
        p: &SearchParams,
    ) -> Result<SearchOutcome, SearchError> {
        let improved = matches!(p.weighting, Weighting::Improved { .. });
        match (p.max_turn_steps, improved) {
            (Some(s), false) if s < 4 => self.run::<true, false>(grid, field, p, s),
            (Some(s), true) if s < 4 => self.run::<true, true>(grid, field, p, s),
            (_, false) => self.run::<false, false>(grid, field, p, 4),
            (_, true) => self.run::<false, true>(grid, field, p, 4),
        }
    }

    fn run<const HEADINGS: bool, const IMPROVED: bool>(
        &mut self,
        grid: &OccupancyGrid,
        field: &ClearanceField,
        p: &SearchParams,
        max_steps: u8,
    ) -> Result<SearchOutcome, SearchError> {
        let w = grid.width();
        let slots = if HEADINGS { HEADING_SLOTS } else { 1 };
        self.prepare(w * grid.height() * slots);
        let moves = grid.moves();
        let d = p.safety_distance;
        let r = grid.resolution();
        // Corners k ≥ 1 beside a diagonal that lie within D (√2·k·r ≤ D).
        let mut kmax = 0i64;
        while SQRT2 * (kmax + 1) as f64 * r <= d {
            kmax += 1;
        }
        // Index offset of each move; moves[] never lets one leave the grid.
        let offsets: [isize; 8] = DIRS.map(|(di, dj)| di as isize + dj as isize * w as isize);
        // Per incoming heading, the directions within the turn limit.
        let mut turn_masks = [0xFFu8; HEADING_SLOTS];
        if HEADINGS {
            for (h, m) in turn_masks.iter_mut().enumerate().take(8) {
                *m = (0..8u8)
                    .filter(|&dir| heading_steps(h as u8, dir) <= max_steps)
                    .fold(0, |m, dir| m | 1 << dir);
            }
        }
        let goal_idx = grid.index(p.goal.i as usize, p.goal.j as usize);
        let start_idx = grid.index(p.start.i as usize, p.start.j as usize);
        let (gi, gj) = (p.goal.i as i64, p.goal.j as i64);
        let d_sg =
            (((gi - p.start.i as i64).pow(2) + (gj - p.start.j as i64).pow(2)) as f64).sqrt();
        let (inv_dsg, hw) = match p.weighting {
            Weighting::Standard => (0.0, 1.0),
            Weighting::Improved { heuristic_weight } => {
                (if d_sg > 0.0 { 1.0 / d_sg } else { 0.0 }, heuristic_weight)
            }
        };
        // f from the move counts of g: for standard A*, f = A + B·√2 with
        // integers A, B, rounded once, so equal f are bit-identical.
        let eval = |i: i64, j: i64, g: u64| -> f64 {
            let di = (i - gi).unsigned_abs();
            let dj = (j - gj).unsigned_abs();
            let (lo, hi) = if di < dj { (di, dj) } else { (dj, di) };
            if IMPROVED {
                let a = ((di * di + dj * dj) as f64).sqrt() * inv_dsg;
                a * length(g) + hw * ((hi - lo) as f64 + SQRT2 * lo as f64)
            } else {
                ((g & STRAIGHT_MASK) + hi - lo) as f64 + ((g >> 32) + lo) as f64 * SQRT2
            }
        };

        let start_state = if HEADINGS {
            start_idx * HEADING_SLOTS + NO_HEADING as usize
        } else {
            start_idx
        };
        self.set_g(start_state, 0);
        self.info[start_state] = NO_HEADING;
        self.touched.push(start_state as u32);
        let f0 = eval(p.start.i as i64, p.start.j as i64, 0);
        if IMPROVED {
            self.heap.push(Entry {
                f: f0,
                g: 0.0,
                state: start_state as u32,
            });
        } else {
            self.ring.push(f0, start_state as u32);
        }
        let mut expanded = 0usize;
        loop {
            let popped = if IMPROVED {
                self.heap.pop().map(|e| e.state)
            } else {
                self.ring.pop()
            };
            let Some(s) = popped else { break };
            let s = s as usize;
            let info0 = self.info[s];
            if info0 & CLOSED != 0 {
                continue;
            }
            self.info[s] = info0 | CLOSED;
            let g0 = self.g(s);
            if expanded >= p.max_expansions {
                return Err(SearchError::BudgetExceeded {
                    nodes_expanded: expanded,
                });
            }
            expanded += 1;
            if expanded.is_multiple_of(DEADLINE_STRIDE) {
                if let Some(dl) = p.deadline {
                    if Instant::now() > dl {
                        return Err(SearchError::DeadlineExceeded {
                            nodes_expanded: expanded,
                        });
                    }
                }
            }
            let (idx, heading) = if HEADINGS {
                (s / HEADING_SLOTS, (s % HEADING_SLOTS) as u8)
            } else {
                (s, NO_HEADING)
            };
            if idx == goal_idx {
                return Ok(self.reconstruct::<HEADINGS>(grid, s, expanded));
            }
            let (ci, cj) = ((idx % w) as i64, (idx / w) as i64);
            let mut todo = moves[idx];
            if HEADINGS {
                todo &= turn_masks[heading as usize];
            } else if info0 != NO_HEADING {
                // Skip the relaxations the parent already made better.
                let din = info0 as usize;
                let parent_moves = if kmax == 0 {
                    moves[idx.wrapping_add_signed(-offsets[din])]
                } else {
                    0
                };
                todo &= !PRUNE[din][parent_moves as usize];
            }
            while todo != 0 {
                let dir = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                let nidx = idx.wrapping_add_signed(offsets[dir]);
                let diagonal = is_diagonal(dir);
                if d > 0.0 {
                    if !field.exceeds(nidx, d) {
                        continue;
                    }
                    let (di, dj) = DIRS[dir];
                    if diagonal && kmax > 0 && !diagonal_corners_clear(grid, ci, cj, di, dj, kmax) {
                        continue;
                    }
                }
                let ns = if HEADINGS {
                    nidx * HEADING_SLOTS + dir
                } else {
                    nidx
                };
                let ng = g0 + if diagonal { DIAGONAL_MOVE } else { 1 };
                let old = self.g(ns);
                if old == UNSEEN {
                    self.touched.push(ns as u32);
                } else if self.info[ns] & CLOSED != 0 || length(ng) >= length(old) {
                    continue;
                }
                self.set_g(ns, ng);
                self.info[ns] = if HEADINGS { heading } else { dir as u8 };
                let (di, dj) = DIRS[dir];
                let f = eval(ci + di as i64, cj + dj as i64, ng);
                if IMPROVED {
                    self.heap.push(Entry {
                        f,
                        g: length(ng) as f32,
                        state: ns as u32,
                    });
                } else {
                    self.ring.push(f, ns as u32);
                }
            }
        }
        Err(SearchError::Unreachable {
            nodes_expanded: expanded,
        })
    }

    fn reconstruct<const HEADINGS: bool>(
        &self,
        grid: &OccupancyGrid,
        goal_state: usize,
        expanded: usize,
    ) -> SearchOutcome {
        let w = grid.width() as i64;
        let mut cells = Vec::new();
        let mut s = goal_state;
        loop {
            let (idx, heading) = if HEADINGS {
                (s / HEADING_SLOTS, (s % HEADING_SLOTS) as u8)
            } else {
                (s, self.info[s] & !CLOSED)
            };
            let (i, j) = ((idx as i64) % w, (idx as i64) / w);
            cells.push(Cell::new(i as u32, j as u32));
            if heading == NO_HEADING {
                break;
            }
            let (di, dj) = DIRS[heading as usize];
            let pidx = ((j - dj as i64) * w + (i - di as i64)) as usize;
            s = if HEADINGS {
                pidx * HEADING_SLOTS + (self.info[s] & !CLOSED) as usize
            } else {
                pidx
            };
        }
        cells.reverse();
        SearchOutcome {
            cells,
            cost: length(self.g(goal_state)) * grid.resolution(),
            nodes_expanded: expanded,
        }
    }
}

/// Whether the corners M ± k·(di, −dj), k = 1..=kmax, beside the diagonal move
/// from cell (ci, cj) by (di, dj) touch no occupied cell (see module docs).
/// Cells outside the grid are not obstacles here, as in the clearance field.
fn diagonal_corners_clear(
    grid: &OccupancyGrid,
    ci: i64,
    cj: i64,
    di: i32,
    dj: i32,
    kmax: i64,
) -> bool {
    let mx = ci + (di as i64 + 1) / 2;
    let my = cj + (dj as i64 + 1) / 2;
    let (px, py) = (di as i64, -(dj as i64));
    for k in 1..=kmax {
        for sign in [-1i64, 1] {
            let (x, y) = (mx + sign * k * px, my + sign * k * py);
            for (a, b) in [(x - 1, y - 1), (x, y - 1), (x - 1, y), (x, y)] {
                if grid.in_bounds(a, b) && grid.is_occupied(a, b) {
                    return false;
                }
            }
        }
    }
    true
}

/// Whether the move from `from` in direction `dir` is allowed by the edge rule
/// of the module docs at safety distance `d` (endpoints usable, no corner
/// cutting, corners within D free). Exposed for tests and diagnostics.
pub fn move_allowed(
    grid: &OccupancyGrid,
    field: &ClearanceField,
    from: Cell,
    dir: u8,
    d: f64,
) -> bool {
    let (di, dj) = DIRS[dir as usize];
    let (ci, cj) = (from.i as i64, from.j as i64);
    let (ni, nj) = (ci + di as i64, cj + dj as i64);
    if !grid.in_bounds(ci, cj) || !grid.in_bounds(ni, nj) {
        return false;
    }
    if !field.exceeds(grid.index(ci as usize, cj as usize), d)
        || !field.exceeds(grid.index(ni as usize, nj as usize), d)
    {
        return false;
    }
    if di != 0 && dj != 0 {
        if grid.is_occupied(ni, cj) || grid.is_occupied(ci, nj) {
            return false;
        }
        let r = grid.resolution();
        let mut kmax = 0i64;
        while SQRT2 * (kmax + 1) as f64 * r <= d {
            kmax += 1;
        }
        if kmax > 0 && !diagonal_corners_clear(grid, ci, cj, di, dj, kmax) {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clearance::point_square_distance_cells;
    use proptest::prelude::*;

    /// Brute force: distance from segment (cell units) to the closed unit square of cell (a, b),
    /// by dense parametric minimisation refined with the vertex rule's independent formula.
    fn seg_square_brute(ax: f64, ay: f64, bx: f64, by: f64, a: u32, b: u32) -> f64 {
        let n = 2000;
        let mut best = f64::INFINITY;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (ax + t * (bx - ax), ay + t * (by - ay));
            best = best.min(point_square_distance_cells(x, y, Cell::new(a, b)));
        }
        best
    }

    fn params(start: Cell, goal: Cell, d: f64) -> SearchParams {
        SearchParams {
            start,
            goal,
            safety_distance: d,
            max_turn_steps: None,
            weighting: Weighting::Standard,
            max_expansions: usize::MAX,
            deadline: None,
        }
    }

    /// Dijkstra over the same move rule, by brute-force relaxation.
    fn bellman_ford(grid: &OccupancyGrid, field: &ClearanceField, s: Cell, d: f64) -> Vec<f64> {
        let (w, h) = (grid.width(), grid.height());
        let mut dist = vec![f64::INFINITY; w * h];
        dist[grid.index(s.i as usize, s.j as usize)] = 0.0;
        loop {
            let mut changed = false;
            for j in 0..h {
                for i in 0..w {
                    let k = grid.index(i, j);
                    if dist[k].is_infinite() {
                        continue;
                    }
                    for dir in 0..8u8 {
                        if move_allowed(grid, field, Cell::new(i as u32, j as u32), dir, d) {
                            let (di, dj) = DIRS[dir as usize];
                            let nk = grid.index(
                                (i as i64 + di as i64) as usize,
                                (j as i64 + dj as i64) as usize,
                            );
                            let c = dist[k] + if di != 0 && dj != 0 { SQRT2 } else { 1.0 };
                            if c + 1e-12 < dist[nk] {
                                dist[nk] = c;
                                changed = true;
                            }
                        }
                    }
                }
            }
            if !changed {
                return dist;
            }
        }
    }

    #[test]
    fn straight_line_on_empty_grid() {
        let g = OccupancyGrid::from_fn(10, 3, |_, _| false);
        let f = ClearanceField::new(&g);
        let mut sp = SearchSpace::new();
        let out = sp
            .search(&g, &f, &params(Cell::new(0, 1), Cell::new(9, 1), 0.0))
            .unwrap();
        assert_eq!(out.cells.len(), 10);
        assert!((out.cost - 9.0).abs() < 1e-12);
    }

    #[test]
    fn diagonal_may_not_cut_a_corner() {
        // . #
        // . .   start (0,0) → goal (1,1): the diagonal would cut cell (1,1)? no: occupied (1,0)
        let g = OccupancyGrid::from_fn(2, 2, |i, j| i == 1 && j == 0);
        let f = ClearanceField::new(&g);
        let mut sp = SearchSpace::new();
        let out = sp
            .search(&g, &f, &params(Cell::new(0, 0), Cell::new(1, 1), 0.0))
            .unwrap();
        assert_eq!(
            out.cells,
            vec![Cell::new(0, 0), Cell::new(0, 1), Cell::new(1, 1)]
        );
        assert!((out.cost - 2.0).abs() < 1e-12);
    }

    #[test]
    fn turn_limit_forbids_sharp_turns() {
        // Empty 5x5 grid, 0 steps allowed: only a straight line works.
        let g = OccupancyGrid::from_fn(5, 5, |_, _| false);
        let f = ClearanceField::new(&g);
        let mut sp = SearchSpace::new();
        let mut p = params(Cell::new(0, 0), Cell::new(4, 1), 0.0);
        p.max_turn_steps = Some(0);
        assert!(matches!(
            sp.search(&g, &f, &p),
            Err(SearchError::Unreachable { .. })
        ));
        p.max_turn_steps = Some(1);
        let out = sp.search(&g, &f, &p).unwrap();
        assert!((out.cost - (3.0 + SQRT2)).abs() < 1e-12);
    }

    #[test]
    fn budget_and_buffer_reuse() {
        let g = OccupancyGrid::from_fn(30, 30, |i, j| i == 15 && j < 29);
        let f = ClearanceField::new(&g);
        let mut sp = SearchSpace::new();
        let mut p = params(Cell::new(0, 0), Cell::new(29, 0), 0.0);
        p.max_expansions = 10;
        assert_eq!(
            sp.search(&g, &f, &p),
            Err(SearchError::BudgetExceeded { nodes_expanded: 10 })
        );
        p.max_expansions = usize::MAX;
        let a = sp.search(&g, &f, &p).unwrap();
        let b = sp.search(&g, &f, &p).unwrap();
        assert_eq!(a, b);
    }

    proptest! {
        #[test]
        fn diagonal_rule_matches_brute_force(
            seed in any::<u64>(), density in 0.0f64..0.5, d in 0.0f64..3.0, a in 3u32..6, b in 3u32..6, dir in 0u8..4
        ) {
            let dir = [1u8, 3, 5, 7][dir as usize];
            let g = OccupancyGrid::pseudo_random(9, 9, seed, density);
            let f = ClearanceField::new(&g);
            let (di, dj) = DIRS[dir as usize];
            let from = Cell::new(a, b);
            let to = Cell::new((a as i32 + di) as u32, (b as i32 + dj) as u32);
            let (ax, ay) = (a as f64 + 0.5, b as f64 + 0.5);
            let (bx, by) = (to.i as f64 + 0.5, to.j as f64 + 0.5);
            let mut truth = f64::INFINITY;
            for y in 0..9 { for x in 0..9 {
                if g.is_occupied(x, y) {
                    truth = truth.min(seg_square_brute(ax, ay, bx, by, x as u32, y as u32));
                }
            }}
            let allowed = move_allowed(&g, &f, from, dir, d);
            // Brute force sampling only approximates the minimum from above (error < 1e-3).
            if (truth - d).abs() > 2e-3 {
                prop_assert_eq!(allowed, truth > d, "truth {} d {}", truth, d);
            }
        }

        #[test]
        fn standard_equals_brute_force_optimum(
            w in 2usize..12, h in 2usize..12, seed in any::<u64>(), density in 0.0f64..0.4,
            d in prop_oneof![Just(0.0), 0.0f64..1.6],
            sx in 0u32..12, sy in 0u32..12, gx in 0u32..12, gy in 0u32..12
        ) {
            let g = OccupancyGrid::pseudo_random(w, h, seed, density);
            let f = ClearanceField::new(&g);
            let s = Cell::new(sx % w as u32, sy % h as u32);
            let t = Cell::new(gx % w as u32, gy % h as u32);
            let si = g.index(s.i as usize, s.j as usize);
            let ti = g.index(t.i as usize, t.j as usize);
            prop_assume!(f.exceeds(si, d) && f.exceeds(ti, d));
            let truth = bellman_ford(&g, &f, s, d)[ti];
            let mut sp = SearchSpace::new();
            match sp.search(&g, &f, &params(s, t, d)) {
                Ok(out) => {
                    prop_assert!((out.cost - truth).abs() < 1e-9, "got {} truth {}", out.cost, truth);
                    prop_assert_eq!(out.cells[0], s);
                    prop_assert_eq!(*out.cells.last().unwrap(), t);
                    for win in out.cells.windows(2) {
                        let di = win[1].i as i32 - win[0].i as i32;
                        let dj = win[1].j as i32 - win[0].j as i32;
                        let dir = DIRS.iter().position(|&x| x == (di, dj)).unwrap() as u8;
                        prop_assert!(move_allowed(&g, &f, win[0], dir, d));
                    }
                }
                Err(SearchError::Unreachable { .. }) => prop_assert!(truth.is_infinite()),
                Err(e) => prop_assert!(false, "unexpected {:?}", e),
            }
        }
    }
}
