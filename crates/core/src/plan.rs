//! Global planning requests and results: standard A* and the paper's improved
//! A* (section 3), with safety distance, turning-angle limit and Floyd smoothing.
//!

use crate::astar::{SearchError, SearchParams, SearchSpace, Weighting};
use crate::grid::Cell;
use crate::map::Coord;
use crate::preprocess::ProcessedMap;
use crate::smooth::{floyd_smooth, path_length, turn_stats, ANGLE_EPS};
use crate::Point;
use path::{attach_endpoints, endpoint_cell, key_nodes, path_clearance};
use serde::{Deserialize, Serialize};
use std::time::Instant;

mod path;

/// Which global planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// Standard A*: f = g + h, octile heuristic, optimal.
    Standard,
    /// Improved A* (eq. 2): adaptive heuristic weight from the obstacle coefficient K.
    #[default]
    Improved,
}

/// Default safety distance D (section 6.1: 0.8 km).
pub const DEFAULT_SAFETY_DISTANCE: f64 = 0.8;
/// Default maximum turning angle (section 6.1: π/4).
pub const DEFAULT_MAX_TURN_ANGLE: f64 = std::f64::consts::FRAC_PI_4;
/// Default search budget in expanded nodes.
pub const DEFAULT_MAX_EXPANSIONS: usize = 50_000_000;

/// A global planning request in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    pub start: Coord,
    pub goal: Coord,
    pub algorithm: Algorithm,
    /// Safety distance D ≥ 0: every node and edge keeps distance > D from
    /// every occupied cell (D = 0: merely not inside an occupied cell).
    pub safety_distance: f64,
    /// Maximum turn between consecutive segments, radians in (0, π]; `None`:
    /// no limit. Defaults: π/4 for improved, none for standard.
    pub max_turn_angle: Option<f64>,
    /// Floyd smoothing (section 3.3). Defaults: on for improved, off for standard.
    pub smoothing: bool,
    /// Search budget in expanded nodes.
    pub max_expansions: usize,
    /// Wall-clock deadline: the search gives up with
    /// [`PlanError::DeadlineExceeded`] once it passes (checked every few
    /// thousand expansions). `None`: no deadline.
    pub deadline: Option<std::time::Instant>,
}

impl PlanRequest {
    /// The paper's defaults for `algorithm` (section 6.1).
    pub fn new(start: Coord, goal: Coord, algorithm: Algorithm) -> Self {
        let improved = algorithm == Algorithm::Improved;
        PlanRequest {
            start,
            goal,
            algorithm,
            safety_distance: DEFAULT_SAFETY_DISTANCE,
            max_turn_angle: improved.then_some(DEFAULT_MAX_TURN_ANGLE),
            smoothing: improved,
            max_expansions: DEFAULT_MAX_EXPANSIONS,
            deadline: None,
        }
    }
}

/// A planned global path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Plan {
    pub algorithm: Algorithm,
    /// The final path in world coordinates, start to goal.
    pub path: Vec<Coord>,
    /// The raw A* path as cell indices `[i, j]` (before smoothing).
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Vec<u32>>))]
    pub grid_path: Vec<[u32; 2]>,
    /// Turning points of the final path, with start and goal: the subgoals of
    /// the local planner (section 5).
    pub key_nodes: Vec<Coord>,
    /// Length of `path` in map units.
    pub length: f64,
    /// Number of turns (direction changes) in `path`.
    pub turns: usize,
    /// Largest turn between consecutive segments of `path`, radians.
    pub max_turn_angle: f64,
    /// Smallest distance from `path` (nodes and edges) to an occupied cell.
    pub min_clearance: f64,
    pub nodes_expanded: usize,
    /// Planning time in microseconds.
    pub planning_time_us: u64,
    /// Obstacle coefficient K (eq. 1), improved only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacle_coefficient: Option<f64>,
    /// Heuristic weight π/2 − arctan K (eq. 2), improved only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heuristic_weight: Option<f64>,
}

/// Why no plan was produced. Each kind is distinct.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("{which}: ({}, {}) is outside the map bounds", point.x(), point.y())]
    OutOfBounds { which: Endpoint, point: Coord },
    #[error("{which}: ({}, {}) lies in an occupied cell", point.x(), point.y())]
    Blocked { which: Endpoint, point: Coord },
    #[error("{which}: ({}, {}) is within the safety distance {safety_distance} of an obstacle (clearance {clearance:.4})", point.x(), point.y())]
    TooClose {
        which: Endpoint,
        point: Coord,
        clearance: f64,
        safety_distance: f64,
    },
    #[error("no path from start to goal keeps the safety distance and the turning limit")]
    Unreachable { nodes_expanded: usize },
    #[error(
        "the search expanded {nodes_expanded} nodes without reaching the goal (budget {budget})"
    )]
    BudgetExceeded {
        nodes_expanded: usize,
        budget: usize,
    },
    #[error("the search ran past its time budget after {nodes_expanded} expanded nodes")]
    DeadlineExceeded { nodes_expanded: usize },
    #[error("{field}: {reason}")]
    InvalidParameter { field: &'static str, reason: String },
}

/// Start or goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endpoint {
    Start,
    Goal,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Endpoint::Start => "start",
            Endpoint::Goal => "goal",
        })
    }
}

impl PlanError {
    /// A stable machine-readable code for the error kind.
    pub fn code(&self) -> &'static str {
        match self {
            PlanError::OutOfBounds { .. } => "out_of_bounds",
            PlanError::Blocked { .. } => "blocked",
            PlanError::TooClose { .. } => "too_close",
            PlanError::Unreachable { .. } => "unreachable",
            PlanError::BudgetExceeded { .. } => "budget_exceeded",
            PlanError::DeadlineExceeded { .. } => "deadline_exceeded",
            PlanError::InvalidParameter { .. } => "invalid_parameter",
        }
    }
    /// The offending request field, when there is one.
    pub fn field(&self) -> Option<String> {
        match self {
            PlanError::OutOfBounds { which, .. }
            | PlanError::Blocked { which, .. }
            | PlanError::TooClose { which, .. } => Some(which.to_string()),
            PlanError::InvalidParameter { field, .. } => Some(field.to_string()),
            _ => None,
        }
    }
}

/// Plans a global path on a processed map, reusing this thread's search
/// buffers (see [`Planner`]).
pub fn plan(map: &ProcessedMap, req: &PlanRequest) -> Result<Plan, PlanError> {
    thread_local! {
        static PLANNER: std::cell::RefCell<Planner> = std::cell::RefCell::new(Planner::new());
    }
    PLANNER.with(|p| match p.try_borrow_mut() {
        Ok(mut planner) => {
            let out = planner.plan(map, req);
            // Keep at most RETAINED_STATES states (16 B each) between queries.
            if planner.space.capacity() > RETAINED_STATES {
                planner.space = SearchSpace::new();
            }
            out
        }
        Err(_) => Planner::new().plan(map, req),
    })
}

/// Search states a thread keeps allocated between [`plan`] calls (16 B each:
/// 256 MiB). Larger searches allocate for the query and release afterwards.
pub const RETAINED_STATES: usize = 1 << 24;

/// Obstacle coefficient K (eq. 1) for a start–goal pair: the occupied cells N
/// in the inclusive start–goal cell box divided by the box area
/// |Δi|·|Δj| (cells). When start and goal share a row or a column that area is
/// 0; then the inclusive area (|Δi|+1)·(|Δj|+1) is used, so a single row or
/// column is well defined. K is clamped into the open interval (0, 1) as the
/// paper requires, to [`K_MIN`, `K_MAX`].
pub fn obstacle_coefficient(grid: &crate::grid::OccupancyGrid, start: Cell, goal: Cell) -> f64 {
    let n = grid.occupied_in_box(start, goal) as f64;
    let di = start.i.abs_diff(goal.i) as f64;
    let dj = start.j.abs_diff(goal.j) as f64;
    let area = if di == 0.0 || dj == 0.0 {
        (di + 1.0) * (dj + 1.0)
    } else {
        di * dj
    };
    (n / area).clamp(K_MIN, K_MAX)
}

/// Lower clamp of K.
pub const K_MIN: f64 = 1e-6;
/// Upper clamp of K.
pub const K_MAX: f64 = 1.0 - 1e-6;

/// Heuristic weight π/2 − arctan K of eq. (2).
pub fn heuristic_weight(k: f64) -> f64 {
    std::f64::consts::FRAC_PI_2 - k.atan()
}

/// A global planner holding reusable search buffers: one per thread or
/// worker; [`plan`] keeps one per thread.
#[derive(Debug, Default)]
pub struct Planner {
    space: SearchSpace,
}

impl Planner {
    pub fn new() -> Self {
        Self::default()
    }

    /// Plans on `map` (see [`plan`]).
    ///
    /// Start and goal snap to the centres of their cells for the search; the
    /// returned path begins at the given start point and ends at the given
    /// goal point. When a point is not its cell centre, the stub to the
    /// centre (or, if clear and within the turn limit, straight to the next
    /// node) is checked exactly for clearance; a stub that cannot keep the
    /// safety distance is reported as [`PlanError::TooClose`]. The heading
    /// search constrains turns between grid moves; a stub's own turn is
    /// reported in `max_turn_angle` like every other turn.
    pub fn plan(&mut self, map: &ProcessedMap, req: &PlanRequest) -> Result<Plan, PlanError> {
        let t0 = Instant::now();
        validate(req)?;
        let grid = &map.grid;
        let field = &map.clearance;
        let d = req.safety_distance;
        let start_cell = endpoint_cell(map, req.start, Endpoint::Start, d)?;
        let goal_cell = endpoint_cell(map, req.goal, Endpoint::Goal, d)?;

        let (weighting, k, w) = match req.algorithm {
            Algorithm::Standard => (Weighting::Standard, None, None),
            Algorithm::Improved => {
                let k = obstacle_coefficient(grid, start_cell, goal_cell);
                let w = heuristic_weight(k);
                (
                    Weighting::Improved {
                        heuristic_weight: w,
                    },
                    Some(k),
                    Some(w),
                )
            }
        };
        let max_turn_steps = req.max_turn_angle.map(|a| {
            ((a + ANGLE_EPS) / std::f64::consts::FRAC_PI_4)
                .floor()
                .min(4.0) as u8
        });
        let params = SearchParams {
            start: start_cell,
            goal: goal_cell,
            safety_distance: d,
            max_turn_steps,
            weighting,
            max_expansions: req.max_expansions,
            deadline: req.deadline,
        };
        let out = self
            .space
            .search(grid, field, &params)
            .map_err(|e| match e {
                SearchError::Unreachable { nodes_expanded } => {
                    PlanError::Unreachable { nodes_expanded }
                }
                SearchError::BudgetExceeded { nodes_expanded } => PlanError::BudgetExceeded {
                    nodes_expanded,
                    budget: req.max_expansions,
                },
                SearchError::DeadlineExceeded { nodes_expanded } => {
                    PlanError::DeadlineExceeded { nodes_expanded }
                }
            })?;

        let centres: Vec<Point> = out.cells.iter().map(|&c| grid.center(c)).collect();
        let mut path = attach_endpoints(map, &centres, req, out.nodes_expanded)?;
        if req.smoothing {
            path = floyd_smooth(grid, field, &path, d, req.max_turn_angle);
        }
        let key = key_nodes(&path);
        let (turns, max_turn) = turn_stats(&path);
        let min_clearance = path_clearance(map, &path);
        Ok(Plan {
            algorithm: req.algorithm,
            length: path_length(&path),
            path: path.iter().map(|&p| Coord::from(p)).collect(),
            grid_path: out.cells.iter().map(|c| [c.i, c.j]).collect(),
            key_nodes: key.into_iter().map(Coord::from).collect(),
            turns,
            max_turn_angle: max_turn,
            min_clearance,
            nodes_expanded: out.nodes_expanded,
            planning_time_us: t0.elapsed().as_micros() as u64,
            obstacle_coefficient: k,
            heuristic_weight: w,
        })
    }
}

fn validate(req: &PlanRequest) -> Result<(), PlanError> {
    let bad =
        |field: &'static str, reason: String| Err(PlanError::InvalidParameter { field, reason });
    if !req.start.is_finite() {
        return bad(
            "start",
            format!("coordinates must be finite, got {:?}", req.start.0),
        );
    }
    if !req.goal.is_finite() {
        return bad(
            "goal",
            format!("coordinates must be finite, got {:?}", req.goal.0),
        );
    }
    if !(req.safety_distance.is_finite() && req.safety_distance >= 0.0) {
        return bad(
            "safety_distance",
            format!("must be a finite number ≥ 0, got {}", req.safety_distance),
        );
    }
    if let Some(a) = req.max_turn_angle {
        if !(a.is_finite() && a > 0.0 && a <= std::f64::consts::PI) {
            return bad(
                "max_turn_angle",
                format!("must be in (0, π] radians, got {a}"),
            );
        }
    }
    if req.max_expansions == 0 {
        return bad("max_expansions", "must be at least 1".into());
    }
    Ok(())
}
