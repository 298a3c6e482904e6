//! GET /maps/{id}/render.svg: a picture of a stored map with optional
//! overlays — global plans (several algorithms at once, each its own colour
//! and legend entry), key nodes, the safety corridor, a simulated flight with
//! unknown obstacles. Deterministic: the same request gives the same bytes
//! (timings are not drawn).

use crate::auth::Owner;
use crate::error::{ApiError, Problem};
use crate::maps::is_map_id;
use crate::render::{
    mission_overlays, render_svg, MissionError, MissionPicture, Overlays, RenderError,
};
use crate::state::AppState;
use axum::extract::{Path, Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use serde::Deserialize;
use skyplan_core::dwa::PlannerKind;
use skyplan_core::map::{Coord, Obstacle};
use skyplan_core::plan::Algorithm;
use utoipa::IntoParams;

pub fn routes() -> Router<AppState> {
    Router::new().route("/maps/{id}/render.svg", get(render))
}

/// Most unknown obstacles accepted in one picture request.
const MAX_UNKNOWN: usize = 100;

/// Overlays of a map picture. Plans and the flight need `start` and `goal`.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct RenderQuery {
    /// Start `x,y` (map units).
    #[param(
        example = "0.5,0.5",
        pattern = r"^\s*-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?\s*,\s*-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?\s*$"
    )]
    pub start: Option<String>,
    /// Goal `x,y` (map units).
    #[param(
        example = "19.5,19.5",
        pattern = r"^\s*-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?\s*,\s*-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?\s*$"
    )]
    pub goal: Option<String>,
    /// Global plans to draw, comma-separated: `standard`, `improved` or both.
    #[param(
        example = "standard,improved",
        pattern = "^((standard|improved)(,(standard|improved))*)?$"
    )]
    pub plan: Option<String>,
    /// Safety distance D for the plans (default 0.8).
    #[param(minimum = 0.0)]
    pub safety_distance: Option<f64>,
    /// Draw key nodes on the plans (default true).
    pub key_nodes: Option<bool>,
    /// Shade the safety corridor (width 2·D) around each plan (default false).
    pub corridor: Option<bool>,
    /// Fly a simulated mission and draw it: `fusion` or `dwa`.
    #[param(example = "fusion", pattern = "^(fusion|dwa)?$")]
    pub simulate: Option<String>,
    /// Unknown obstacles for the flight: a JSON array in the map's obstacle
    /// format (at most 100), URL-encoded.
    #[param(example = r#"[{"type":"circle","center":[10.5,11.5],"radius":0.6}]"#)]
    pub unknown: Option<String>,
    /// Draw lines between cells (default false; only when cells are ≥ 4 px).
    pub grid_lines: Option<bool>,
}

fn bad(field: &str, detail: impl Into<String>) -> ApiError {
    ApiError::InvalidQuery {
        field: field.to_string(),
        detail: detail.into(),
    }
}

fn parse_point(field: &str, v: &Option<String>) -> Result<Option<Coord>, ApiError> {
    v.as_deref()
        .map(|s| {
            crate::cli::parse_xy(s)
                .map(Coord::from)
                .map_err(|e| bad(field, format!("{field}: {e}")))
        })
        .transpose()
}

fn parse_algorithms(v: &Option<String>) -> Result<Vec<Algorithm>, ApiError> {
    let mut out = vec![];
    for name in v
        .as_deref()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let a = match name {
            "standard" => Algorithm::Standard,
            "improved" => Algorithm::Improved,
            other => {
                return Err(bad(
                    "plan",
                    format!("plan: unknown algorithm {other:?} (standard, improved)"),
                ))
            }
        };
        if !out.contains(&a) {
            out.push(a);
        }
    }
    Ok(out)
}

/// Render a map as SVG.
///
/// The grid, occupied cells, the obstacles as uploaded (outlined) and as
/// processed (filled), axes in map units, and the overlays chosen by the
/// query. Deterministic output; maps over 4 M cells are refused (422).
#[utoipa::path(
    get, path = "/maps/{id}/render.svg", tag = "maps",
    params(("id" = String, Path, description = "Map id", pattern = "^[0-9a-f]{32}$"), RenderQuery),
    responses(
        (status = 200, description = "The picture", content_type = "image/svg+xml", body = String),
        (status = 400, description = "Malformed query (`field` names the parameter)", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or unknown API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such map", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "No plan for the overlays (`out_of_bounds`, `blocked`, `too_close`, `unreachable`, ...), or the map is too large to draw", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Planning or simulation ran past the time budget (see Retry-After)", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn render(
    State(state): State<AppState>,
    owner: Owner,
    Path(id): Path<String>,
    query: Result<Query<RenderQuery>, axum::extract::rejection::QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(q) = query.map_err(|e| bad("query", e.body_text()))?;
    if !is_map_id(&id) {
        return Err(ApiError::MapNotFound { id });
    }
    let start = parse_point("start", &q.start)?;
    let goal = parse_point("goal", &q.goal)?;
    let algorithms = parse_algorithms(&q.plan)?;
    let planner = match q.simulate.as_deref() {
        None | Some("") => None,
        Some("fusion") => Some(PlannerKind::Fusion),
        Some("dwa") => Some(PlannerKind::Dwa),
        Some(other) => {
            return Err(bad(
                "simulate",
                format!("simulate: unknown planner {other:?} (fusion, dwa)"),
            ))
        }
    };
    let unknown: Vec<Obstacle> = match q.unknown.as_deref() {
        None | Some("") => vec![],
        Some(s) => serde_json::from_str(s).map_err(|e| bad("unknown", format!("unknown: {e}")))?,
    };
    if unknown.len() > MAX_UNKNOWN {
        return Err(bad(
            "unknown",
            format!("unknown: at most {MAX_UNKNOWN} obstacles"),
        ));
    }
    let d = q
        .safety_distance
        .unwrap_or(skyplan_core::plan::DEFAULT_SAFETY_DISTANCE);
    if !(d.is_finite() && d >= 0.0) {
        return Err(bad(
            "safety_distance",
            "safety_distance: must be a finite number ≥ 0",
        ));
    }
    let needs_mission = !algorithms.is_empty() || planner.is_some();
    let (start, goal) = match (start, goal) {
        (Some(s), Some(g)) => (Some(s), Some(g)),
        (None, None) if !needs_mission => (None, None),
        (None, _) => {
            return Err(bad(
                "start",
                "start: required for plan or simulate overlays",
            ))
        }
        (_, None) => return Err(bad("goal", "goal: required for plan or simulate overlays")),
    };

    let map = state.load_map(&owner, &id).await?;
    let grid_lines = q.grid_lines.unwrap_or(false);
    let mission = match (start, goal) {
        (Some(s), Some(g)) => {
            let mut m = MissionPicture::new(s, g);
            m.algorithms = algorithms;
            m.safety_distance = d;
            m.key_nodes = q.key_nodes.unwrap_or(true);
            m.corridor = q.corridor.unwrap_or(false);
            m.flight = planner;
            m.unknown = unknown;
            m.max_expansions = state.config.plan_max_expansions;
            m.max_steps =
                usize::try_from(state.config.local.simulate_max_steps).unwrap_or(usize::MAX);
            m.plan_budget = state.config.plan_budget();
            m.flight_budget = state.config.local.simulate_budget();
            Some(m)
        }
        _ => None,
    };
    let budget = state.config.plan_budget() * 2 + state.config.local.simulate_budget();
    let flight_budget_ms = state.config.local.simulate_budget_ms;
    let svg = state
        .jobs
        .run(
            "rendering",
            tokio::time::Instant::now() + budget,
            move || -> Result<String, ApiError> {
                let m = &map.map;
                let mut ov = match &mission {
                    Some(mission) => mission_overlays(m, mission).map_err(|e| match e {
                        MissionError::Plan(p) => ApiError::Plan(p),
                        MissionError::Flight(f) => crate::simulate::sim_error(f, flight_budget_ms),
                    })?,
                    None => Overlays::default(),
                };
                ov.grid_lines = grid_lines;
                render_svg(m, &ov).map_err(|e: RenderError| ApiError::Status {
                    status: axum::http::StatusCode::UNPROCESSABLE_ENTITY,
                    detail: e.to_string(),
                })
            },
        )
        .await??;
    Ok(([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response())
}
