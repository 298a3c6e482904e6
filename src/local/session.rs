//! One `/plan/local` connection's state machine: `start` → `ready`, then
//! `tick` → `command` (one fused-planner step each), `replan` → `ready`,
//! `stop`. Refused frames become [`FrameError`]s and leave the state as it
//! was. Sessions share nothing mutable: each owns its planner, its obstacle
//! memory and its clock; the processed map is shared read-only from the
//! service's cache.

use super::protocol::{
    parse_client_frame, ClientFrame, CommandFrame, CommandStatus, FrameError, ReadyFrame,
    ServerFrame, StartFrame, TickFrame,
};
use super::registry::LocalConfig;
use crate::auth::Owner;
use crate::cache::CachedMap;
use crate::error::ApiError;
use crate::maps::is_map_id;
use crate::state::AppState;
use skyplan_core::detection::{Detection, Pose, Velocity};
use skyplan_core::fusion::FusedPlanner;
use skyplan_core::map::Coord;
use skyplan_core::plan::{plan, Algorithm, Plan, PlanRequest};
use skyplan_core::preprocess::ProcessedMap;
use std::sync::Arc;
use std::time::Instant;

/// What the socket loop does after a frame was handled.
#[derive(Debug)]
pub enum Answer {
    /// Send these frames (a `command` may be followed by a `ready` when the
    /// planner replanned on its own, or by a `replan_failed` error when that
    /// replan found no path) and go on.
    Frames(Vec<ServerFrame>),
    /// `stop`: close with 1000.
    Stop,
}

/// A planned session: the map, the fused planner and the last state seen.
struct Flight {
    map: Arc<CachedMap>,
    planner: FusedPlanner,
    /// Pose of the last accepted tick (the start pose before the first).
    pose: Pose,
    /// Trajectory points one tick evaluates (n_v × n_ω × steps).
    work: u64,
}

/// One connection's state.
pub struct Session {
    id: String,
    state: AppState,
    owner: Owner,
    config: Arc<LocalConfig>,
    flight: Option<Box<Flight>>,
    last_seq: Option<u64>,
    ticks: u64,
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> FrameError {
    let field = field.into();
    FrameError::new(
        "invalid_parameter",
        format!("{field}: {}", message.into()),
        Some(field),
    )
}

fn param_error(e: skyplan_core::params::ParamError) -> FrameError {
    let code = if e.code() == "non_finite" {
        "non_finite"
    } else {
        "invalid_parameter"
    };
    FrameError::new(code, e.to_string(), Some(e.field().to_string()))
}

fn non_finite(field: &str) -> FrameError {
    FrameError::new(
        "non_finite",
        format!("{field}: must be a finite number"),
        Some(field.to_string()),
    )
}

fn check_pose(p: &Pose, field: &str) -> Result<(), FrameError> {
    for (name, v) in [("x", p.x), ("y", p.y), ("theta", p.theta)] {
        if !v.is_finite() {
            return Err(non_finite(&format!("{field}.{name}")));
        }
    }
    Ok(())
}

/// Turning points of `path` with its ends: the subgoals of a client-given
/// global path (the same rule the global planner applies to its own).
pub fn key_nodes_of(path: &[Coord]) -> Vec<Coord> {
    let mut out = Vec::with_capacity(path.len());
    if let Some(&first) = path.first() {
        out.push(first);
    }
    for w in path.windows(3) {
        let (a, b, c) = (w[0].to_point(), w[1].to_point(), w[2].to_point());
        let (u, v) = (b - a, c - b);
        let turn = u.perp(&v).atan2(u.dot(&v)).abs();
        if turn > 1e-9 && u.norm() > 0.0 && v.norm() > 0.0 {
            out.push(w[1]);
        }
    }
    if path.len() >= 2 {
        out.push(path[path.len() - 1]);
    }
    out
}

impl Session {
    pub fn new(id: String, state: AppState, owner: Owner, config: Arc<LocalConfig>) -> Self {
        Session {
            id,
            state,
            owner,
            config,
            flight: None,
            last_seq: None,
            ticks: 0,
        }
    }

    /// Ticks answered so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Handles one text frame.
    pub async fn handle_text(&mut self, text: &str) -> Result<Answer, FrameError> {
        match parse_client_frame(text)? {
            ClientFrame::Start(s) => self.start(*s).await.map(|f| Answer::Frames(vec![f])),
            ClientFrame::Tick(t) => self.tick(t).await,
            ClientFrame::Replan => self.replan().await,
            ClientFrame::Stop => Ok(Answer::Stop),
        }
    }

    fn not_started(what: &str) -> FrameError {
        FrameError::new(
            "not_started",
            format!("{what} before start: send a start frame first"),
            None,
        )
    }

    /// Plans a global path on the job pool under the service's plan budget.
    async fn plan_global(
        &self,
        map: Arc<CachedMap>,
        start: Coord,
        goal: Coord,
    ) -> Result<Plan, FrameError> {
        let mut req = PlanRequest::new(start, goal, Algorithm::Improved);
        let budget = self.state.config.plan_budget();
        req.max_expansions = self.state.config.plan_max_expansions;
        req.deadline = Some(Instant::now() + budget);
        let deadline = tokio::time::Instant::now() + budget;
        let planned = self
            .state
            .jobs
            .run("planning", deadline, move || plan(&map.map, &req))
            .await
            .map_err(FrameError::from)?;
        planned.map_err(|e| FrameError::from(ApiError::Plan(e)))
    }

    async fn start(&mut self, s: StartFrame) -> Result<ServerFrame, FrameError> {
        check_pose(&s.start, "start")?;
        if !s.goal.is_finite() {
            return Err(non_finite("goal"));
        }
        s.vehicle.validate("vehicle").map_err(param_error)?;
        s.params.validate("params").map_err(param_error)?;
        let work = (s.params.n_v * s.params.n_omega) as u64 * s.params.steps() as u64;
        if work > self.config.ws_max_tick_work {
            return Err(invalid(
                "params",
                format!(
                    "n_v × n_omega × horizon/dt = {work} trajectory points per tick is over the server's limit of {}",
                    self.config.ws_max_tick_work
                ),
            ));
        }
        if !is_map_id(&s.map_id) {
            return Err(ApiError::MapNotFound { id: s.map_id }.into());
        }
        let map = self
            .state
            .load_map(&self.owner, &s.map_id)
            .await
            .map_err(FrameError::from)?;
        let start_xy = Coord::new(s.start.x, s.start.y);
        let (path, key_nodes) = match s.global_path {
            Some(path) => {
                check_given_path(&map.map, &path)?;
                let keys = key_nodes_of(&path);
                (path, keys)
            }
            None => {
                let p = self.plan_global(map.clone(), start_xy, s.goal).await?;
                (p.path, p.key_nodes)
            }
        };
        let planner = FusedPlanner::new(s.vehicle, s.params, &path, &key_nodes);
        self.flight = Some(Box::new(Flight {
            map,
            planner,
            pose: s.start,
            work,
        }));
        self.last_seq = None;
        Ok(self.ready(path, key_nodes, s.params.dt))
    }

    fn ready(&self, global_path: Vec<Coord>, key_nodes: Vec<Coord>, dt: f64) -> ServerFrame {
        ServerFrame::Ready(ReadyFrame {
            session_id: self.id.clone(),
            global_path,
            key_nodes,
            dt,
        })
    }

    async fn tick(&mut self, t: TickFrame) -> Result<Answer, FrameError> {
        let Some(flight) = self.flight.as_ref() else {
            return Err(Self::not_started("tick"));
        };
        if let Some(last) = self.last_seq {
            if t.seq <= last {
                return Err(FrameError::new(
                    "seq_not_increasing",
                    format!("seq {} is not greater than the last seq {last}", t.seq),
                    Some("seq".into()),
                ));
            }
        }
        check_pose(&t.pose, "pose")?;
        for (name, v) in [
            ("velocity.v", t.velocity.v),
            ("velocity.omega", t.velocity.omega),
        ] {
            if !v.is_finite() {
                return Err(non_finite(name));
            }
        }
        // Validate every detection before the planner sees any of them, so
        // a refused tick changes nothing.
        for (k, d) in t.detections.iter().enumerate() {
            d.to_world(&t.pose, k).map_err(|e| {
                let code = if e.reason == "must be a finite number" {
                    "non_finite"
                } else {
                    "invalid_parameter"
                };
                FrameError::new(code, e.to_string(), Some(e.field.clone()))
            })?;
        }
        let inline = flight.work <= self.config.ws_inline_tick_work;
        let seq = t.seq;
        let pose = t.pose;
        let (cmd, needs_replan) = if inline {
            let flight = self.flight.as_mut().expect("checked above");
            // A planner panic must not take the connection down silently:
            // it ends the session with 1011 (the state may be inconsistent).
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                step(flight, t.pose, t.velocity, &t.detections, seq)
            }));
            match r {
                Ok(v) => v,
                Err(_) => {
                    self.flight = None;
                    return Err(FrameError::new(
                        "fatal",
                        "the planner failed; start a new session",
                        None,
                    ));
                }
            }
        } else {
            // A heavy step (many samples, long horizon) goes to the blocking pool.
            self.blocking(move |f| step(f, t.pose, t.velocity, &t.detections, seq))
                .await?
        };
        self.last_seq = Some(seq);
        self.ticks += 1;
        let mut frames = vec![ServerFrame::Command(cmd)];
        if needs_replan {
            // As the simulator does: the way has been blocked for
            // `replan_after`, so replan now (the command above was computed
            // on the old path) and tell the client with a new `ready`.
            let replanned = self
                .blocking(move |f| f.planner.replan(&f.map.map, pose))
                .await?;
            let outcome = replanned.as_ref().map_or_else(|e| e.code(), |_| "ok");
            self.state.metrics.record_replan("automatic", outcome);
            match replanned {
                Ok(p) => frames.push(self.ready_for(p)),
                Err(e) => {
                    // The client must know its way stays blocked: say so
                    // (the session goes on; the planner tries again after
                    // another `replan_after`).
                    let reason = FrameError::from(ApiError::Plan(e));
                    tracing::info!(session = %self.id, error = %reason, "automatic replan failed; keeping the path");
                    frames.push(ServerFrame::error(
                        "replan_failed",
                        format!(
                            "automatic replan failed ({}): {}; still following the previous path",
                            reason.code, reason.message
                        ),
                        None,
                    ));
                }
            }
        }
        Ok(Answer::Frames(frames))
    }

    /// Runs `f` on the flight on the blocking pool (global replanning and
    /// heavy steps), then puts the flight back.
    async fn blocking<R: Send + 'static>(
        &mut self,
        f: impl FnOnce(&mut Flight) -> R + Send + 'static,
    ) -> Result<R, FrameError> {
        let mut flight = self
            .flight
            .take()
            .ok_or_else(|| Self::not_started("tick"))?;
        match tokio::task::spawn_blocking(move || {
            let r = f(&mut flight);
            (flight, r)
        })
        .await
        {
            Ok((flight, r)) => {
                self.flight = Some(flight);
                Ok(r)
            }
            // The planner state is gone with the panicked task.
            Err(_) => Err(FrameError::new(
                "fatal",
                "the planner failed; start a new session",
                None,
            )),
        }
    }

    fn ready_for(&self, p: Plan) -> ServerFrame {
        let dt = self.flight.as_ref().map_or(1.0, |f| f.planner.params().dt);
        self.ready(p.path, p.key_nodes, dt)
    }

    /// `replan`: the core's global replan ([`FusedPlanner::replan`]: the map
    /// grid with the remembered unknown obstacles rasterized in) from the
    /// last pose, answered by a new `ready`.
    async fn replan(&mut self) -> Result<Answer, FrameError> {
        if self.flight.is_none() {
            return Err(Self::not_started("replan"));
        }
        let planned = self
            .blocking(|f| {
                let pose = f.pose;
                f.planner.replan(&f.map.map, pose)
            })
            .await?;
        let outcome = planned.as_ref().map_or_else(|e| e.code(), |_| "ok");
        self.state.metrics.record_replan("requested", outcome);
        let p = planned.map_err(|e| FrameError::from(ApiError::Plan(e)))?;
        Ok(Answer::Frames(vec![self.ready_for(p)]))
    }
}

/// One tick through the fused planner.
fn step(
    flight: &mut Flight,
    pose: Pose,
    velocity: Velocity,
    detections: &[Detection],
    seq: u64,
) -> (CommandFrame, bool) {
    flight.pose = pose;
    let out = flight
        .planner
        .step(&flight.map.map, pose, velocity, detections);
    let cmd = CommandFrame {
        seq,
        v: out.command.v,
        omega: out.command.omega,
        trajectory: flight.planner.trajectory().to_vec(),
        subgoal_index: out.subgoal_index,
        beta_r: out.beta_r,
        d_min: out.d_min,
        status: match out.status {
            skyplan_core::dwa::StepStatus::Tracking => CommandStatus::Tracking,
            skyplan_core::dwa::StepStatus::Arrived => CommandStatus::Arrived,
            skyplan_core::dwa::StepStatus::Blocked => CommandStatus::Blocked,
        },
    };
    (cmd, out.needs_replan)
}

/// A client-given global path: 2 to 100 000 finite points inside the map.
fn check_given_path(map: &ProcessedMap, path: &[Coord]) -> Result<(), FrameError> {
    if path.len() < 2 || path.len() > 100_000 {
        return Err(invalid(
            "global_path",
            format!("must have 2 to 100000 points, got {}", path.len()),
        ));
    }
    let b = &map.spec.bounds;
    for (k, p) in path.iter().enumerate() {
        if !p.is_finite() {
            return Err(non_finite(&format!("global_path[{k}]")));
        }
        if p.x() < b.min.x() || p.x() > b.max.x() || p.y() < b.min.y() || p.y() > b.max.y() {
            return Err(FrameError::new(
                "out_of_bounds",
                format!("global_path[{k}]: {:?} is outside the map bounds", p.0),
                Some(format!("global_path[{k}]")),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_nodes_are_the_turning_points_with_the_ends() {
        let path: Vec<Coord> = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [3.0, 2.0]]
            .into_iter()
            .map(Coord)
            .collect();
        let k = key_nodes_of(&path);
        assert_eq!(
            k,
            [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [3.0, 2.0]]
                .map(Coord)
                .to_vec()
        );
        assert_eq!(key_nodes_of(&path[..2]).len(), 2);
    }
}
