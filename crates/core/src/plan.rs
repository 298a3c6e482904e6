//! Global planning requests and results: standard A* and the paper's improved
//! A* (section 3), with safety distance, turning-angle limit and Floyd smoothing.
//!
//! OWNER: astar helper — implement [`plan`].

use crate::map::Coord;
use crate::preprocess::ProcessedMap;
use serde::{Deserialize, Serialize};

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
    #[error("{which}: {point:?} is outside the map bounds")]
    OutOfBounds { which: Endpoint, point: Coord },
    #[error("{which}: {point:?} lies in an occupied cell")]
    Blocked { which: Endpoint, point: Coord },
    #[error("{which}: {point:?} is within the safety distance {safety_distance} of an obstacle (clearance {clearance})")]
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

/// Plans a global path on a processed map.
pub fn plan(map: &ProcessedMap, req: &PlanRequest) -> Result<Plan, PlanError> {
    let _ = (map, req);
    unimplemented!("astar helper")
}
