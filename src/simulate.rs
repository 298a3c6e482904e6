//! POST /plan/simulate: the core's closed-loop simulator (paper section 6)
//! on a stored map — global plan, key nodes, fused DWA (or the standard DWA
//! baseline) flown with the unicycle of eq. 7 around unknown obstacles the
//! planner only learns of through its sensor — run on the job pool under a
//! step budget and a time budget.

use crate::auth::Owner;
use crate::error::{ApiError, ApiJson, Problem};
use crate::maps::is_map_id;
use crate::state::AppState;
use axum::extract::State;
use axum::routing::post;
use axum::{Json, Router};
use serde::{Deserialize, Serialize};
use skyplan_core::dwa::PlannerKind;
use skyplan_core::map::{Coord, Obstacle};
use skyplan_core::params::{DwaParams, VehicleParams};
use skyplan_core::plan::PlanError;
use skyplan_core::sim::{simulate_until, SimError, SimRequest, SimResult};
use utoipa::ToSchema;

/// The routes of this resource (behind access control).
pub fn routes() -> Router<AppState> {
    Router::new().route("/plan/simulate", post(simulate))
}

/// A simulation request. Absent fields take the documented defaults.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "map_id": "df01b61e1a264236aa7752ef45fa8590",
    "start": [0.5, 0.5],
    "goal": [19.5, 19.5],
    "planner": "fusion",
    "unknown_obstacles": [{"type": "circle", "center": [10.5, 11.5], "radius": 0.6}]
}))]
pub struct SimulateBody {
    /// The stored map to fly on.
    #[schema(pattern = "^[0-9a-f]{32}$")]
    pub map_id: String,
    /// Start `[x, y]`, inside the map and clear of obstacles by the vehicle radius.
    pub start: Coord,
    /// Goal `[x, y]`, inside the map.
    pub goal: Coord,
    /// Initial heading (rad); default: toward the goal.
    #[serde(default)]
    pub start_heading: Option<f64>,
    /// `fusion` (improved A* + adaptive DWA, the paper's method; default) or
    /// `dwa` (the standard DWA baseline).
    #[serde(default)]
    pub planner: PlannerKind,
    /// Obstacles not on the map (map obstacle format), sensed only within
    /// `params.sensor_range`.
    #[serde(default)]
    #[schema(max_items = 10000)]
    pub unknown_obstacles: Vec<Obstacle>,
    #[serde(default)]
    pub vehicle: VehicleParams,
    #[serde(default)]
    pub params: DwaParams,
    /// Step limit of the mission (outcome `step_limit` when reached); at
    /// most the server's step budget, which is also the default.
    #[serde(default)]
    #[schema(minimum = 1)]
    pub max_steps: Option<usize>,
}

/// Most unknown obstacles one simulation accepts.
pub const MAX_UNKNOWN_OBSTACLES: usize = 10_000;

impl SimulateBody {
    /// The core request, the step budget applied.
    pub fn to_request(&self, step_budget: usize) -> Result<SimRequest, ApiError> {
        let max_steps = match self.max_steps {
            None => step_budget,
            Some(0) => {
                return Err(ApiError::Plan(PlanError::InvalidParameter {
                    field: "max_steps",
                    reason: "must be at least 1".into(),
                }))
            }
            Some(n) if n > step_budget => {
                return Err(ApiError::Plan(PlanError::InvalidParameter {
                    field: "max_steps",
                    reason: format!("{n} is over the server's step budget of {step_budget}"),
                }))
            }
            Some(n) => n,
        };
        if self.unknown_obstacles.len() > MAX_UNKNOWN_OBSTACLES {
            return Err(ApiError::InvalidBody {
                detail: format!(
                    "unknown_obstacles: at most {MAX_UNKNOWN_OBSTACLES} obstacles, got {}",
                    self.unknown_obstacles.len()
                ),
                field: Some("unknown_obstacles".into()),
            });
        }
        Ok(SimRequest {
            start: self.start,
            goal: self.goal,
            start_heading: self.start_heading,
            planner: self.planner,
            unknown_obstacles: self.unknown_obstacles.clone(),
            vehicle: self.vehicle,
            params: self.params,
            max_steps: Some(max_steps),
        })
    }
}

/// The problem for a simulator error (shared with the flight overlay of
/// GET /maps/{id}/render.svg).
pub(crate) fn sim_error(e: SimError, budget_ms: u64) -> ApiError {
    match e {
        SimError::Plan(p) => ApiError::Plan(p),
        SimError::DeadlineExceeded { steps } => ApiError::Overloaded(format!(
            "the simulation ran past the time budget of {budget_ms} ms after {steps} steps; \
             retry later or with a smaller max_steps"
        )),
        e => ApiError::InvalidBody {
            field: e.field(),
            detail: e.to_string(),
        },
    }
}

/// Simulate a mission.
///
/// Flies the core's closed-loop simulator on a stored map: the improved A*
/// global path and its key nodes, then DWA steps (the paper's fusion, or the
/// standard DWA baseline) with the vehicle integrated by the unicycle model,
/// until it arrives, is blocked, collides or reaches `max_steps`. Unknown
/// obstacles reach the planner only as sensor detections within the sensor
/// range — the same detections a `/plan/local` session receives. The
/// processed map comes from the cache; the run is on the worker pool under
/// the server's step budget (`max_steps` above it: 422) and time budget (503).
#[utoipa::path(
    post, path = "/plan/simulate", tag = "planning",
    request_body = SimulateBody,
    responses(
        (status = 200, description = "The flown mission (also when it did not arrive: see `success` and `outcome`)", body = SimResult),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or unknown API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such map (`field`: `map_id`)", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body larger than the configured limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not `application/json`", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid body or no global plan: `invalid_body` (wrong type, unknown field, \
            a vehicle/params value out of range, a bad unknown obstacle, start too close to an obstacle; `field` names it), \
            `invalid_parameter` (`max_steps` over the step budget), `out_of_bounds`, `blocked`, `too_close`, `unreachable`, \
            `budget_exceeded`", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The simulation ran past the time budget or no worker was free (`overloaded`; see Retry-After)", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn simulate(
    State(state): State<AppState>,
    owner: Owner,
    ApiJson(body): ApiJson<SimulateBody>,
) -> Result<Json<SimResult>, ApiError> {
    let cfg = &state.config.local;
    let req = body.to_request(usize::try_from(cfg.simulate_max_steps).unwrap_or(usize::MAX))?;
    if !is_map_id(&body.map_id) {
        return Err(ApiError::MapNotFound { id: body.map_id });
    }
    let map = state.load_map(&owner, &body.map_id).await?;
    let budget = cfg.simulate_budget();
    let budget_ms = cfg.simulate_budget_ms;
    let deadline = std::time::Instant::now() + budget;
    let result = state
        .jobs
        .run(
            "simulation",
            tokio::time::Instant::now() + budget,
            move || simulate_until(&map.map, &req, Some(deadline)),
        )
        .await?;
    result.map(Json).map_err(|e| sim_error(e, budget_ms))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(json: &str) -> Result<SimulateBody, ApiError> {
        crate::error::parse_json(json.as_bytes())
    }

    #[test]
    fn defaults_fill_in_and_the_step_budget_is_the_default_limit() {
        let b = body(r#"{"map_id":"x","start":[1,1],"goal":[5,5]}"#).unwrap();
        let r = b.to_request(500).unwrap();
        assert_eq!(r.planner, PlannerKind::Fusion);
        assert_eq!(r.max_steps, Some(500));
        assert_eq!(r.params, DwaParams::default());
    }

    #[test]
    fn rejects_max_steps_over_the_budget_naming_the_field() {
        let b = body(r#"{"map_id":"x","start":[1,1],"goal":[5,5],"max_steps":501}"#).unwrap();
        let e = b.to_request(500).unwrap_err();
        assert_eq!(e.field().as_deref(), Some("max_steps"));
        assert_eq!(e.status(), axum::http::StatusCode::UNPROCESSABLE_ENTITY);
    }

    #[test]
    fn rejects_unknown_fields_and_planners() {
        let e = body(r#"{"map_id":"x","start":[1,1],"goal":[5,5],"speed":1}"#).unwrap_err();
        assert_eq!(e.field().as_deref(), Some("speed"));
        let e = body(r#"{"map_id":"x","start":[1,1],"goal":[5,5],"planner":"rrt"}"#).unwrap_err();
        assert_eq!(e.field().as_deref(), Some("planner"));
        let e = body(r#"{"map_id":"x","start":[1,1],"goal":[5,5],"params":{"dt":"fast"}}"#)
            .unwrap_err();
        assert_eq!(e.field().as_deref(), Some("params.dt"));
    }

    #[test]
    fn a_deadline_is_a_503_and_a_bad_parameter_names_its_field() {
        let e = sim_error(SimError::DeadlineExceeded { steps: 64 }, 10);
        assert_eq!(e.status(), axum::http::StatusCode::SERVICE_UNAVAILABLE);
        let p = skyplan_core::params::VehicleParams {
            v_max: -1.0,
            ..Default::default()
        };
        let e = sim_error(SimError::Param(p.validate("vehicle").unwrap_err()), 10);
        assert_eq!(e.field().as_deref(), Some("vehicle.v_max"));
        assert_eq!(e.status(), axum::http::StatusCode::UNPROCESSABLE_ENTITY);
    }
}
