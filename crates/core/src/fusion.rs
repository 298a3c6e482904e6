//! Fusion of the improved A* global path with the adaptive DWA (paper
//! section 5, Figure 8), and the standard DWA baseline.
//!
//! * The key nodes of the global path are the subgoals, in order. The
//!   current subgoal advances once the vehicle is within `subgoal_radius` of
//!   it, or once it has passed it along the path (its projection on the
//!   segment into the key node lies beyond the key node). The last key node
//!   is the goal: arrival is within `goal_tolerance` and slower than
//!   `arrival_speed` (the DWA step reports it).
//! * Unknown obstacles arrive only as [`Detection`]s (sensed within the
//!   sensor range), are remembered in an [`ObstacleMemory`] (gap rule of
//!   eq. 12 applied) and reach the DWA as world-frame capsules.
//! * When a remembered unknown obstacle stands in the straight way to the
//!   current subgoal and the vehicle gets no closer to the subgoal than it
//!   has been (or the DWA finds no admissible sample) for longer than
//!   `replan_after` seconds, [`FusedPlanner::needs_replan`] turns true and
//!   [`replan`] plans again, on a copy of the map grid with the remembered
//!   obstacles rasterized in; only then is a new clearance field built.
//! * The standard DWA ([`FusedPlanner::standard`]) heads for the final goal
//!   only, with a fixed β and one distance term, and never replans.

use crate::detection::{segment_distance, Capsule, Detection, ObstacleMemory, Pose, Velocity};
use crate::dwa::{DwaPlanner, PlannerKind, StepInput, StepStatus};
use crate::map::Coord;
use crate::params::{DwaParams, VehicleParams};
use crate::plan::{plan, Algorithm, Plan, PlanError, PlanRequest, DEFAULT_SAFETY_DISTANCE};
use crate::preprocess::ProcessedMap;
use crate::Point;

/// What one fused step returns; the predicted trajectory is [`FusedPlanner::trajectory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedStep {
    pub command: Velocity,
    pub status: StepStatus,
    pub beta_r: f64,
    pub d_min: f64,
    /// Index of the current subgoal in the key nodes.
    pub subgoal_index: usize,
    /// Unknown obstacles have blocked the way to the subgoal for longer than
    /// `replan_after`: the caller should replan ([`replan`]).
    pub needs_replan: bool,
}

/// The fused planner (or the standard DWA baseline) of one vehicle: the DWA
/// with its buffers, the subgoal state and the unknown-obstacle memory.
#[derive(Debug, Clone)]
pub struct FusedPlanner {
    dwa: DwaPlanner,
    kind: PlannerKind,
    memory: ObstacleMemory,
    keys: Vec<Point>,
    sub: usize,
    time: f64,
    blocked_for: f64,
    /// Closest approach to the current subgoal so far.
    best_dist: f64,
}

impl FusedPlanner {
    /// The paper's fusion along a global path; `keys` are its key nodes
    /// (start first, goal last). `path` is accepted for symmetry with the
    /// global planner's output; the key nodes carry all the DWA uses.
    pub fn new(vehicle: VehicleParams, params: DwaParams, path: &[Coord], keys: &[Coord]) -> Self {
        let _ = path;
        let mut p = FusedPlanner {
            dwa: DwaPlanner::new(vehicle, params),
            kind: PlannerKind::Fusion,
            memory: ObstacleMemory::new(params.expansion_distance, params.memory_decay),
            keys: Vec::new(),
            sub: 0,
            time: 0.0,
            blocked_for: 0.0,
            best_dist: f64::INFINITY,
        };
        p.set_global_path(path, keys);
        p
    }

    /// The standard DWA baseline: straight for `goal`.
    pub fn standard(vehicle: VehicleParams, params: DwaParams, goal: Coord) -> Self {
        let mut p = Self::new(vehicle, params, &[], &[goal]);
        p.kind = PlannerKind::Dwa;
        p
    }

    /// Replaces the global path (after a replan); the first subgoal is the
    /// key node after the start.
    pub fn set_global_path(&mut self, path: &[Coord], keys: &[Coord]) {
        let _ = path;
        self.keys = keys.iter().map(|c| c.to_point()).collect();
        self.sub = 1.min(self.keys.len().saturating_sub(1));
        self.blocked_for = 0.0;
        self.best_dist = f64::INFINITY;
    }

    pub fn kind(&self) -> PlannerKind {
        self.kind
    }
    pub fn params(&self) -> &DwaParams {
        self.dwa.params()
    }
    pub fn vehicle(&self) -> &VehicleParams {
        self.dwa.vehicle()
    }
    pub fn memory(&self) -> &ObstacleMemory {
        &self.memory
    }
    /// The trajectory predicted by the last step.
    pub fn trajectory(&self) -> &[Pose] {
        self.dwa.trajectory()
    }
    pub fn key_nodes(&self) -> &[Point] {
        &self.keys
    }
    pub fn subgoal_index(&self) -> usize {
        self.sub
    }
    /// The final goal.
    pub fn goal(&self) -> Point {
        *self.keys.last().expect("at least one key node")
    }
    /// Simulated time: steps × Δt.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Whether the way has been blocked for longer than `replan_after`.
    pub fn needs_replan(&self) -> bool {
        self.kind == PlannerKind::Fusion && self.blocked_for >= self.params().replan_after
    }

    fn advance_subgoal(&mut self, pos: Point) {
        let radius = self.params().subgoal_radius;
        while self.sub + 1 < self.keys.len() {
            let key = self.keys[self.sub];
            let prev = self.keys[self.sub - 1];
            let seg = key - prev;
            let passed = seg.norm_squared() > 0.0 && (pos - key).dot(&seg) > 0.0;
            if (key - pos).norm() <= radius || passed {
                self.sub += 1;
            } else {
                break;
            }
        }
    }

    /// Whether a remembered unknown obstacle comes within the vehicle radius
    /// of the straight segment from `pos` to `target`.
    fn way_blocked(&self, pos: Point, target: Point) -> bool {
        let r = self.vehicle().radius;
        self.memory
            .capsules()
            .iter()
            .any(|c| segment_distance(c.a, c.b, pos, target) - c.radius < r)
    }

    /// One control step: remember the detections (body-frame ones through
    /// `pose`; invalid ones are skipped — validate them with
    /// [`Detection::to_world`] first to report errors), advance the
    /// subgoal, run the DWA.
    pub fn step(
        &mut self,
        map: &ProcessedMap,
        pose: Pose,
        velocity: Velocity,
        detections: &[Detection],
    ) -> FusedStep {
        let p = *self.params();
        self.memory.expire(self.time);
        for (k, d) in detections.iter().enumerate() {
            if let Ok(disc) = d.to_world(&pose, k) {
                self.memory.insert(disc, self.time);
            }
        }
        let pos = pose.position();
        let before = self.sub;
        if self.kind == PlannerKind::Fusion {
            self.advance_subgoal(pos);
        } else {
            self.sub = self.keys.len() - 1;
        }
        if self.sub != before {
            self.best_dist = f64::INFINITY;
        }
        let target = self.keys[self.sub];
        let dist = (target - pos).norm();
        let progressing = dist < self.best_dist;
        self.best_dist = self.best_dist.min(dist);
        let out = self.dwa.step(
            map,
            &StepInput {
                pose,
                velocity,
                target,
                target_is_goal: self.sub + 1 == self.keys.len(),
                obstacles: self.memory.capsules(),
                kind: self.kind,
            },
        );
        // blocked: no admissible command, or no progress toward the subgoal
        // while a remembered unknown obstacle stands in the straight way
        if out.status == StepStatus::Blocked || (!progressing && self.way_blocked(pos, target)) {
            self.blocked_for += p.dt;
        } else {
            self.blocked_for = 0.0;
        }
        self.time += p.dt;
        FusedStep {
            command: out.command,
            status: out.status,
            beta_r: out.beta_r,
            d_min: out.d_min,
            subgoal_index: self.sub,
            needs_replan: self.needs_replan(),
        }
    }

    /// Replans globally from `pose` around the remembered unknown obstacles
    /// ([`replan`]) and follows the new path; on failure keeps the old one
    /// and waits another `replan_after` before trying again.
    pub fn replan(&mut self, map: &ProcessedMap, pose: Pose) -> Result<Plan, PlanError> {
        self.blocked_for = 0.0;
        let plan = replan(map, self.memory.capsules(), pose.position(), self.goal())?;
        self.set_global_path(&plan.path, &plan.key_nodes);
        Ok(plan)
    }
}

/// The improved-A* plan of the paper's defaults (section 6.1) from `start` to `goal`.
pub fn global_plan(map: &ProcessedMap, start: Point, goal: Point) -> Result<Plan, PlanError> {
    plan(
        map,
        &PlanRequest::new(start.into(), goal.into(), Algorithm::Improved),
    )
}

/// A global replan around unknown obstacles: the map grid with `capsules`
/// rasterized in (exact capsule–cell test), a new clearance field, and the
/// improved A*. The vehicle's own cell is kept free (it is there, clear of
/// obstacles by its radius), and the safety distance is the paper's D
/// reduced, if need be, to 90% of the clearance the start and goal have, so
/// that a vehicle already close to an obstacle can still plan away from it.
pub fn replan(
    map: &ProcessedMap,
    capsules: &[Capsule],
    start: Point,
    goal: Point,
) -> Result<Plan, PlanError> {
    let mut grid = map.grid.clone();
    crate::detection::rasterize_capsules(&mut grid, capsules);
    if let Some(c) = grid.cell_of(start) {
        grid.set(c.i as usize, c.j as usize, false);
    }
    let mut m = ProcessedMap::from_grid(&map.spec.name, grid);
    m.spec = map.spec.clone();
    let room = |p: Point| match m.grid.cell_of(p) {
        Some(c) => m.clearance.at_cell(c).min(m.clearance.distance_at(p)),
        None => 0.0,
    };
    let mut req = PlanRequest::new(start.into(), goal.into(), Algorithm::Improved);
    req.safety_distance = DEFAULT_SAFETY_DISTANCE
        .min(0.9 * room(start))
        .min(0.9 * room(goal))
        .max(0.0);
    plan(&m, &req)
}
