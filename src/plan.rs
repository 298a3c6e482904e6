//! POST /plan/global: a global path on a stored map with standard or improved
//! A* (paper section 3), run on the job pool under the plan time budget.

// π and π/4 appear as literals in the OpenAPI schema bounds (utoipa attributes).
#![allow(clippy::approx_constant)]

use crate::auth::Owner;
use crate::error::{ApiError, ApiJson, Problem};
use crate::maps::is_map_id;
use crate::state::AppState;
use axum::extract::State;
use axum::routing::post;
use axum::{Json, Router};
use serde::{Deserialize, Deserializer, Serialize};
use skyplan_core::map::Coord;
use skyplan_core::plan::{plan, Algorithm, Plan, PlanError, PlanRequest};
use std::time::Instant;
use utoipa::ToSchema;

/// The routes of this resource (behind access control).
pub fn routes() -> Router<AppState> {
    Router::new().route("/plan/global", post(plan_global))
}

/// A global planning request. Optional fields take the paper's defaults
/// (section 6.1) for the chosen algorithm.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "map_id": "df01b61e1a264236aa7752ef45fa8590",
    "start": [0.5, 0.5],
    "goal": [19.5, 19.5],
    "algorithm": "improved",
    "safety_distance": 0.8
}))]
pub struct GlobalPlanBody {
    /// The map to plan on.
    #[schema(pattern = "^[0-9a-f]{32}$")]
    pub map_id: String,
    /// Start point `[x, y]`, inside the map bounds.
    pub start: Coord,
    /// Goal point `[x, y]`, inside the map bounds.
    pub goal: Coord,
    /// `standard` (plain A*) or `improved` (the paper's A*; default).
    #[serde(default)]
    pub algorithm: Algorithm,
    /// Safety distance D ≥ 0 in map units (default 0.8): every node and edge
    /// keeps distance > D from every occupied cell.
    #[serde(default)]
    #[schema(minimum = 0.0, example = 0.8)]
    pub safety_distance: Option<f64>,
    /// Largest turn between consecutive path segments, radians in (0, π];
    /// `null` for no limit. Default: π/4 for improved, no limit for standard.
    #[serde(default, deserialize_with = "present")]
    #[schema(value_type = Option<f64>, exclusive_minimum = 0.0, maximum = 3.141592653589793, example = 0.7853981633974483)]
    pub max_turn_angle: Option<Option<f64>>,
    /// Floyd smoothing (section 3.3). Default: on for improved, off for standard.
    #[serde(default)]
    pub smoothing: Option<bool>,
}

/// Distinguishes an explicit `null` (`Some(None)`) from an absent field (`None`).
fn present<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Option<f64>>, D::Error> {
    Option::<f64>::deserialize(d).map(Some)
}

impl GlobalPlanBody {
    /// The core request (the planner's defaults, then the fields given).
    pub fn to_request(&self) -> Result<PlanRequest, PlanError> {
        let mut req = PlanRequest::new(self.start, self.goal, self.algorithm);
        if let Some(d) = self.safety_distance {
            if !(d.is_finite() && d >= 0.0) {
                return Err(PlanError::InvalidParameter {
                    field: "safety_distance",
                    reason: format!("must be a finite number ≥ 0, got {d}"),
                });
            }
            req.safety_distance = d;
        }
        if let Some(a) = self.max_turn_angle {
            if let Some(a) = a {
                if !(a > 0.0 && a <= std::f64::consts::PI) {
                    return Err(PlanError::InvalidParameter {
                        field: "max_turn_angle",
                        reason: format!("must be in (0, π] radians or null, got {a}"),
                    });
                }
            }
            req.max_turn_angle = a;
        }
        if let Some(s) = self.smoothing {
            req.smoothing = s;
        }
        Ok(req)
    }
}

fn algorithm_label(a: Algorithm) -> &'static str {
    match a {
        Algorithm::Standard => "standard",
        Algorithm::Improved => "improved",
    }
}

/// Plan a global path.
///
/// Standard A* (octile heuristic) or the paper's improved A* (adaptive
/// heuristic weight from the obstacle coefficient K, eq. 1–2; safety
/// distance; turning-angle limit; Floyd smoothing) on a stored map. The
/// processed map comes from the in-memory cache; planning runs on a worker
/// pool under the server's time budget.
#[utoipa::path(
    post, path = "/plan/global", tag = "planning",
    request_body = GlobalPlanBody,
    responses(
        (status = 200, description = "The planned path", body = Plan, example = json!({
            "algorithm": "improved",
            "path": [[0.5, 0.5], [9.5, 3.5], [18.5, 11.5], [19.5, 19.5]],
            "grid_path": [[0, 0], [1, 1], [2, 2], [3, 2], [4, 2], [5, 2], [6, 2], [7, 2], [8, 2], [9, 3],
                [10, 4], [11, 5], [12, 6], [13, 7], [14, 8], [15, 9], [16, 9], [17, 10], [18, 11], [19, 12],
                [19, 13], [19, 14], [19, 15], [19, 16], [19, 17], [19, 18], [19, 19]],
            "key_nodes": [[0.5, 0.5], [9.5, 3.5], [18.5, 11.5], [19.5, 19.5]],
            "length": 29.590685307595983,
            "turns": 2,
            "max_turn_angle": 0.7197989915664096,
            "min_clearance": 0.9486832980505139,
            "nodes_expanded": 31,
            "planning_time_us": 62,
            "obstacle_coefficient": 0.1440443213296399,
            "heuristic_weight": 1.4277360311489062
        })),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or unknown API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such map (`field`: `map_id`)", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body larger than the configured limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not `application/json`", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid body or no plan. Problem types (last segment of `type`): \
            `invalid_body` (wrong type, unknown or missing field), `invalid_parameter`, \
            `out_of_bounds`, `blocked`, `too_close` (start or goal; `field` says which), \
            `unreachable`, `budget_exceeded` (node-expansion budget)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Planning ran past the time budget or no worker was free (`deadline_exceeded` / `overloaded`; see Retry-After)", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn plan_global(
    State(state): State<AppState>,
    owner: Owner,
    ApiJson(body): ApiJson<GlobalPlanBody>,
) -> Result<Json<Plan>, ApiError> {
    let algorithm = algorithm_label(body.algorithm);
    let result = run_plan(&state, &owner, &body).await;
    let outcome = match &result {
        Ok(_) => "ok",
        Err(e) => e.code(),
    };
    state.metrics.record_plan(algorithm, outcome);
    result.map(Json)
}

async fn run_plan(
    state: &AppState,
    owner: &Owner,
    body: &GlobalPlanBody,
) -> Result<Plan, ApiError> {
    let mut req = body.to_request()?;
    if !is_map_id(&body.map_id) {
        return Err(ApiError::MapNotFound {
            id: body.map_id.clone(),
        });
    }
    let map = state.load_map(owner, &body.map_id).await?;
    let budget = state.config.plan_budget();
    req.max_expansions = state.config.plan_max_expansions;
    req.deadline = Some(Instant::now() + budget);
    let deadline = tokio::time::Instant::now() + budget;
    let planned = state
        .jobs
        .run("planning", deadline, move || plan(&map.map, &req))
        .await?;
    Ok(planned?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(json: &str) -> Result<GlobalPlanBody, ApiError> {
        crate::error::parse_json(json.as_bytes())
    }

    #[test]
    fn absent_fields_take_the_paper_defaults() {
        let b = body(r#"{"map_id":"x","start":[0.5,0.5],"goal":[9.5,9.5]}"#).unwrap();
        let r = b.to_request().unwrap();
        assert_eq!(
            r,
            PlanRequest::new(
                Coord::new(0.5, 0.5),
                Coord::new(9.5, 9.5),
                Algorithm::Improved
            )
        );
    }

    #[test]
    fn null_turn_angle_means_no_limit() {
        let b = body(r#"{"map_id":"x","start":[0,0],"goal":[1,1],"max_turn_angle":null}"#).unwrap();
        assert_eq!(b.to_request().unwrap().max_turn_angle, None);
        let b = body(r#"{"map_id":"x","start":[0,0],"goal":[1,1],"algorithm":"standard","max_turn_angle":1.0,"smoothing":true}"#).unwrap();
        let r = b.to_request().unwrap();
        assert_eq!(r.max_turn_angle, Some(1.0));
        assert!(r.smoothing);
    }

    #[test]
    fn rejects_out_of_range_parameters_naming_the_field() {
        for (json, field) in [
            (
                r#"{"map_id":"x","start":[0,0],"goal":[1,1],"safety_distance":-1}"#,
                "safety_distance",
            ),
            (
                r#"{"map_id":"x","start":[0,0],"goal":[1,1],"max_turn_angle":0}"#,
                "max_turn_angle",
            ),
            (
                r#"{"map_id":"x","start":[0,0],"goal":[1,1],"max_turn_angle":4}"#,
                "max_turn_angle",
            ),
        ] {
            let e = body(json).unwrap().to_request().unwrap_err();
            assert_eq!(e.field().as_deref(), Some(field), "{json}");
        }
    }

    #[test]
    fn rejects_unknown_fields_and_bad_algorithms() {
        let e = body(r#"{"map_id":"x","start":[0,0],"goal":[1,1],"speed":3}"#).unwrap_err();
        assert_eq!(e.field().as_deref(), Some("speed"));
        let e = body(r#"{"map_id":"x","start":[0,0],"goal":[1,1],"algorithm":"dijkstra"}"#)
            .unwrap_err();
        assert_eq!(e.field().as_deref(), Some("algorithm"));
        let e = body(r#"{"map_id":"x","start":[0],"goal":[1,1]}"#).unwrap_err();
        assert_eq!(e.field().as_deref(), Some("start"));
    }
}
