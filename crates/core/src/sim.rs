//! The closed-loop simulator (paper section 6): global plan → key nodes →
//! DWA steps with the vehicle integrated by the same unicycle (eq. 7), until
//! it arrives, is blocked, collides or runs out of steps.
//!
//! Unknown obstacles (polygons, circles or curves, in the map's obstacle
//! format) are invisible to the planner except through [`Detection`]s: each
//! step the simulated sensor reports, in the body frame, the obstacles within
//! the sensor range — a circle as a circle detection, a polygon as points
//! along its edges (vertices included, at most the expansion distance apart,
//! so the gap rule of eq. 12 joins them into its outline). That is exactly
//! what the WebSocket session receives.
//!
//! Collisions and the reported clearances use exact geometry: the distance
//! to the closed occupied squares of the grid (and the map edge), and to the
//! true unknown shapes, at 8 points along every flown arc.

use crate::detection::{Detection, Frame, Pose, Velocity};
use crate::dwa::{unicycle, PlannerKind, StepStatus};
use crate::fusion::{global_plan, FusedPlanner};
use crate::map::{Coord, CurveSegment, Obstacle};
use crate::params::{DwaParams, ParamError, VehicleParams};
use crate::plan::PlanError;
use crate::preprocess::ProcessedMap;
use crate::Point;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Default step limit of a mission.
pub const DEFAULT_MAX_STEPS: usize = 20_000;
/// Points checked along each flown arc.
const SUBSTEPS: usize = 8;

/// A simulation request (the body of POST /plan/simulate minus the map).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct SimRequest {
    pub start: Coord,
    pub goal: Coord,
    /// Initial heading (rad); default: toward the goal.
    #[serde(default)]
    pub start_heading: Option<f64>,
    #[serde(default)]
    pub planner: PlannerKind,
    /// Obstacles not on the map, sensed only within the sensor range.
    #[serde(default)]
    pub unknown_obstacles: Vec<Obstacle>,
    #[serde(default)]
    pub vehicle: VehicleParams,
    #[serde(default)]
    pub params: DwaParams,
    /// Step limit (default 20 000).
    #[serde(default)]
    pub max_steps: Option<usize>,
}

impl SimRequest {
    pub fn new(start: Coord, goal: Coord, planner: PlannerKind) -> Self {
        SimRequest {
            start,
            goal,
            start_heading: None,
            planner,
            unknown_obstacles: vec![],
            vehicle: VehicleParams::default(),
            params: DwaParams::default(),
            max_steps: None,
        }
    }
}

/// How a mission ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Arrived,
    /// No admissible command for too long (and, for the fusion, replanning did not help).
    Blocked,
    /// The vehicle came closer than its radius to an obstacle.
    Collision,
    /// The step limit ran out.
    StepLimit,
}

/// The result of a simulated mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct SimResult {
    pub planner: PlannerKind,
    pub success: bool,
    pub outcome: Outcome,
    /// The flown poses, one per step, start first.
    pub trajectory: Vec<Pose>,
    /// Length of the flown path (map units).
    pub flown_length: f64,
    /// Simulated flight time: steps × Δt (s).
    pub flight_time: f64,
    pub steps: usize,
    /// Planner compute time: global planning, every DWA step and replans (µs).
    pub compute_time_us: u64,
    /// Of which the initial global planning (µs).
    pub global_planning_us: u64,
    /// Global replans made.
    pub replans: usize,
    /// Smallest exact distance from the flown path to the known map (and its edge).
    pub min_clearance_known: f64,
    /// Smallest exact distance to the unknown obstacles (`null` without any).
    pub min_clearance_unknown: Option<f64>,
    /// The initial global path and its key nodes (fusion only).
    pub global_path: Vec<Coord>,
    pub key_nodes: Vec<Coord>,
    /// Length of the initial global path (fusion only).
    pub global_path_length: Option<f64>,
}

/// Why a simulation could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("{field}: {reason}")]
    InvalidInput { field: String, reason: String },
    #[error("global planning failed: {0}")]
    Plan(#[from] PlanError),
    #[error("the simulation ran past its time budget after {steps} steps")]
    DeadlineExceeded { steps: usize },
}

impl SimError {
    /// The offending request field, when there is one.
    pub fn field(&self) -> Option<String> {
        match self {
            SimError::Param(e) => Some(e.field().to_string()),
            SimError::InvalidInput { field, .. } => Some(field.clone()),
            SimError::Plan(e) => e.field(),
            SimError::DeadlineExceeded { .. } => None,
        }
    }
    /// A stable machine-readable code.
    pub fn code(&self) -> &'static str {
        match self {
            SimError::Param(e) => e.code(),
            SimError::InvalidInput { .. } => "invalid_input",
            SimError::Plan(e) => e.code(),
            SimError::DeadlineExceeded { .. } => "deadline_exceeded",
        }
    }
}

/// An unknown obstacle as the simulator keeps it: the exact shape and the
/// points its sensor model reports.
#[derive(Debug, Clone)]
enum Shape {
    Circle {
        center: Point,
        radius: f64,
    },
    Polygon {
        vertices: Vec<Point>,
        samples: Vec<Point>,
    },
}

fn invalid(field: String, reason: impl Into<String>) -> SimError {
    SimError::InvalidInput {
        field,
        reason: reason.into(),
    }
}

/// Most boundary samples the unknown obstacles of one simulation may make.
pub const MAX_UNKNOWN_SAMPLES: usize = 2_000_000;

/// The part of segment `a`–`b` inside the box `lo`..`hi` (Liang–Barsky), if any.
fn clip_segment(a: Point, b: Point, lo: Point, hi: Point) -> Option<(Point, Point)> {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, a.x - lo.x),
        (d.x, hi.x - a.x),
        (-d.y, a.y - lo.y),
        (d.y, hi.y - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then(|| (a + d * t0, a + d * t1))
}

/// Validates the unknown obstacles and turns them into exact shapes; a curve
/// becomes a polygon with arcs sampled every ≤ 1° (well under the DWA's
/// resolution). Boundary samples (what the simulated sensor reports) are
/// taken only where the vehicle can sense them — inside `lo`..`hi`, the map
/// grown by the sensor range — so an obstacle reaching far outside the map
/// costs no more than its part near it.
fn shapes(
    obstacles: &[Obstacle],
    spacing: f64,
    lo: Point,
    hi: Point,
) -> Result<Vec<Shape>, SimError> {
    let mut total_samples = 0usize;
    let mut out = Vec::with_capacity(obstacles.len());
    for (k, o) in obstacles.iter().enumerate() {
        let f = |name: &str| format!("unknown_obstacles[{k}].{name}");
        let finite = |c: &Coord, name: &str| {
            if c.is_finite() {
                Ok(c.to_point())
            } else {
                Err(invalid(f(name), "must be finite numbers"))
            }
        };
        let vertices = match o {
            Obstacle::Circle { center, radius } => {
                let center = finite(center, "center")?;
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(invalid(f("radius"), format!("must be > 0, got {radius}")));
                }
                out.push(Shape::Circle {
                    center,
                    radius: *radius,
                });
                continue;
            }
            Obstacle::Polygon { vertices } => {
                if vertices.len() < 3 {
                    return Err(invalid(
                        f("vertices"),
                        format!(
                            "a polygon needs at least 3 vertices, got {}",
                            vertices.len()
                        ),
                    ));
                }
                vertices
                    .iter()
                    .map(|c| finite(c, "vertices"))
                    .collect::<Result<Vec<_>, _>>()?
            }
            Obstacle::Curve { start, segments } => {
                if segments.is_empty() {
                    return Err(invalid(f("segments"), "a curve needs at least one segment"));
                }
                let mut cur = finite(start, "start")?;
                let mut pts = vec![cur];
                for s in segments {
                    match s {
                        CurveSegment::LineTo(c) => {
                            cur = finite(c, "segments")?;
                            pts.push(cur);
                        }
                        CurveSegment::Arc { center, sweep } => {
                            let c = finite(center, "segments")?;
                            if !sweep.is_finite() || sweep.abs() > 100.0 {
                                return Err(invalid(f("segments"), "arc sweep must be finite"));
                            }
                            let n = (sweep.abs() / 1f64.to_radians()).ceil().max(1.0) as usize;
                            let d = cur - c;
                            for i in 1..=n {
                                let a = sweep * i as f64 / n as f64;
                                let (s, co) = a.sin_cos();
                                pts.push(
                                    c + nalgebra::Vector2::new(
                                        d.x * co - d.y * s,
                                        d.x * s + d.y * co,
                                    ),
                                );
                            }
                            cur = *pts.last().unwrap();
                        }
                    }
                }
                pts
            }
        };
        let mut samples = Vec::new();
        for i in 0..vertices.len() {
            let (a, b) = (vertices[i], vertices[(i + 1) % vertices.len()]);
            let Some((a, b)) = clip_segment(a, b, lo, hi) else {
                continue;
            };
            let n = ((b - a).norm() / spacing).ceil().max(1.0);
            total_samples = total_samples.saturating_add(n as usize);
            if !(n.is_finite() && total_samples <= MAX_UNKNOWN_SAMPLES) {
                return Err(invalid(
                    "unknown_obstacles".into(),
                    format!(
                        "the unknown obstacles' boundaries near the map need more than \
                         {MAX_UNKNOWN_SAMPLES} sensor samples; use fewer or simpler obstacles"
                    ),
                ));
            }
            let n = n as usize;
            for s in 0..n {
                samples.push(a + (b - a) * (s as f64 / n as f64));
            }
        }
        out.push(Shape::Polygon { vertices, samples });
    }
    Ok(out)
}

impl Shape {
    /// Exact distance from `p` to the shape (0 inside).
    fn distance(&self, p: Point) -> f64 {
        match self {
            Shape::Circle { center, radius } => ((p - center).norm() - radius).max(0.0),
            Shape::Polygon { vertices, .. } => {
                let mut inside = false;
                let mut best = f64::INFINITY;
                let n = vertices.len();
                for i in 0..n {
                    let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                    if (a.y > p.y) != (b.y > p.y)
                        && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x)
                    {
                        inside = !inside;
                    }
                    best = best.min(crate::detection::Capsule::new(a, b, 0.0).distance(p.x, p.y));
                }
                if inside {
                    0.0
                } else {
                    best
                }
            }
        }
    }

    /// The detections a sensor at `pose` with `range` reports, in the body frame.
    fn sense(&self, pose: &Pose, range: f64, out: &mut Vec<Detection>) {
        let inv = pose.isometry().inverse();
        let body = |p: Point| inv * p;
        match self {
            Shape::Circle { center, radius } => {
                if (center - pose.position()).norm() - radius <= range {
                    let b = body(*center);
                    out.push(Detection {
                        frame: Frame::Body,
                        ..Detection::circle(b.x, b.y, *radius)
                    });
                }
            }
            Shape::Polygon { samples, .. } => {
                let r2 = range * range;
                for s in samples {
                    if (s - pose.position()).norm_squared() <= r2 {
                        let b = body(*s);
                        out.push(Detection {
                            frame: Frame::Body,
                            ..Detection::point(b.x, b.y)
                        });
                    }
                }
            }
        }
    }
}

/// Exact distance from `p` to the occupied squares of `map` and its edge,
/// computed only when it can be below `below` (otherwise some value ≥ `below`).
/// A local scan bounded by the field's upper bound: simulator-side only.
pub fn exact_known_clearance(map: &ProcessedMap, p: Point, below: f64) -> f64 {
    let b = &map.spec.bounds;
    let edge = (p.x - b.min.x())
        .min(b.max.x() - p.x)
        .min(p.y - b.min.y())
        .min(b.max.y() - p.y);
    if edge <= 0.0 {
        return 0.0;
    }
    let g = &map.grid;
    let f = &map.clearance;
    let Some(cell) = g.cell_of(p) else { return 0.0 };
    if g.is_occupied_cell(cell) {
        return 0.0;
    }
    // lower bound: exact clearance of the cell centre minus the offset from it
    let lb = f.at_cell(cell) - (g.center(cell) - p).norm();
    let bound = below.min(edge);
    if lb >= bound {
        return lb.min(edge);
    }
    let reach = f.distance_at(p).min(bound);
    if !reach.is_finite() {
        return edge;
    }
    let r = g.resolution();
    let (gx, gy) = g.to_grid(p);
    let span = reach / r;
    let i0 = ((gx - span).floor() as i64).max(0);
    let i1 = ((gx + span).floor() as i64).min(g.width() as i64 - 1);
    let j0 = ((gy - span).floor() as i64).max(0);
    let j1 = ((gy + span).floor() as i64).min(g.height() as i64 - 1);
    let mut best = f64::INFINITY;
    for j in j0..=j1 {
        for i in i0..=i1 {
            if g.cells()[g.index(i as usize, j as usize)] {
                let c = crate::grid::Cell::new(i as u32, j as u32);
                best = best.min(crate::clearance::point_square_distance_cells(gx, gy, c));
            }
        }
    }
    (best * r).min(edge)
}

/// Flies a mission on `map`.
pub fn simulate(map: &ProcessedMap, req: &SimRequest) -> Result<SimResult, SimError> {
    simulate_until(map, req, None)
}

/// [`simulate`] with a wall-clock deadline (checked every 64 steps).
pub fn simulate_until(
    map: &ProcessedMap,
    req: &SimRequest,
    deadline: Option<Instant>,
) -> Result<SimResult, SimError> {
    req.vehicle.validate("vehicle")?;
    req.params.validate("params")?;
    let b = &map.spec.bounds;
    for (name, c) in [("start", req.start), ("goal", req.goal)] {
        if !c.is_finite() {
            return Err(invalid(name.into(), "must be finite numbers"));
        }
        if c.x() < b.min.x() || c.x() > b.max.x() || c.y() < b.min.y() || c.y() > b.max.y() {
            return Err(invalid(
                name.into(),
                format!("{:?} is outside the map bounds", c.0),
            ));
        }
    }
    if let Some(h) = req.start_heading {
        if !h.is_finite() {
            return Err(invalid("start_heading".into(), "must be a finite number"));
        }
    }
    if req.max_steps == Some(0) || req.max_steps.is_some_and(|m| m > 10_000_000) {
        return Err(invalid("max_steps".into(), "must be 1..=10000000"));
    }
    let vehicle = req.vehicle;
    let params = req.params;
    let spacing = if params.expansion_distance > 0.0 {
        params.expansion_distance
    } else {
        params.sensor_range / 50.0
    };
    let margin = params.sensor_range + vehicle.radius;
    let lo = Point::new(b.min.x() - margin, b.min.y() - margin);
    let hi = Point::new(b.max.x() + margin, b.max.y() + margin);
    let unknown = shapes(&req.unknown_obstacles, spacing, lo, hi)?;
    let (start, goal) = (req.start.to_point(), req.goal.to_point());
    let unknown_at = |p: Point| {
        unknown
            .iter()
            .map(|s| s.distance(p))
            .fold(f64::INFINITY, f64::min)
    };
    if exact_known_clearance(map, start, f64::INFINITY).min(unknown_at(start)) < vehicle.radius {
        return Err(invalid(
            "start".into(),
            "closer than the vehicle radius to an obstacle",
        ));
    }

    let t0 = Instant::now();
    let (mut planner, global) = match req.planner {
        PlannerKind::Fusion => {
            let plan = global_plan(map, start, goal)?;
            (
                FusedPlanner::new(vehicle, params, &plan.path, &plan.key_nodes),
                Some(plan),
            )
        }
        PlannerKind::Dwa => (FusedPlanner::standard(vehicle, params, req.goal), None),
    };
    let global_planning_us = t0.elapsed().as_micros() as u64;
    let mut compute = t0.elapsed();

    let heading = req
        .start_heading
        .unwrap_or_else(|| (goal.y - start.y).atan2(goal.x - start.x));
    let mut pose = Pose::new(start.x, start.y, heading);
    let mut vel = Velocity::default();
    let max_steps = req.max_steps.unwrap_or(DEFAULT_MAX_STEPS);
    let mut trajectory = Vec::with_capacity(max_steps.min(100_000) + 1);
    trajectory.push(pose);
    let mut detections = Vec::new();
    let mut min_known = exact_known_clearance(map, start, f64::INFINITY);
    let mut min_unknown = unknown_at(start);
    let (mut flown, mut steps, mut replans) = (0.0, 0usize, 0usize);
    let mut blocked_for = 0.0;
    let blocked_limit = match req.planner {
        PlannerKind::Fusion => 3.0 * params.replan_after,
        PlannerKind::Dwa => params.replan_after,
    };
    let outcome = loop {
        if steps >= max_steps {
            break Outcome::StepLimit;
        }
        if steps % 64 == 0 && deadline.is_some_and(|d| Instant::now() > d) {
            return Err(SimError::DeadlineExceeded { steps });
        }
        detections.clear();
        for s in &unknown {
            s.sense(&pose, params.sensor_range, &mut detections);
        }
        let t = Instant::now();
        let out = planner.step(map, pose, vel, &detections);
        if out.needs_replan {
            replans += 1;
            let _ = planner.replan(map, pose);
        }
        compute += t.elapsed();
        if out.status == StepStatus::Arrived {
            break Outcome::Arrived;
        }
        if out.status == StepStatus::Blocked {
            blocked_for += params.dt;
            if blocked_for >= blocked_limit && out.command.v.abs() < 1e-12 {
                break Outcome::Blocked;
            }
        } else {
            blocked_for = 0.0;
        }
        vel = out.command;
        let mut collided = false;
        for s in 1..=SUBSTEPS {
            let q = unicycle(pose, vel, params.dt * s as f64 / SUBSTEPS as f64).position();
            min_known = min_known.min(exact_known_clearance(map, q, min_known));
            min_unknown = min_unknown.min(unknown_at(q));
            if min_known.min(min_unknown) < vehicle.radius {
                collided = true;
            }
        }
        pose = unicycle(pose, vel, params.dt);
        flown += vel.v.abs() * params.dt;
        steps += 1;
        trajectory.push(pose);
        if collided {
            break Outcome::Collision;
        }
    };
    Ok(SimResult {
        planner: req.planner,
        success: outcome == Outcome::Arrived,
        outcome,
        trajectory,
        flown_length: flown,
        flight_time: steps as f64 * params.dt,
        steps,
        compute_time_us: compute.as_micros() as u64,
        global_planning_us,
        replans,
        min_clearance_known: min_known,
        min_clearance_unknown: (!unknown.is_empty()).then_some(min_unknown),
        global_path_length: global.as_ref().map(|p| p.length),
        global_path: global.as_ref().map_or(vec![], |p| p.path.clone()),
        key_nodes: global.map_or(vec![], |p| p.key_nodes),
    })
}
