//! Operational endpoints, open without an API key: liveness, readiness
//! (database reachable), Prometheus metrics and the OpenAPI document.

use crate::error::{ApiError, Problem};
use crate::state::AppState;
use axum::extract::State;
use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::{Json, Router};
use serde::{Deserialize, Serialize};
use std::time::Duration;
use utoipa::ToSchema;

/// The routes of this module (public).
pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/healthz", get(healthz))
        .route("/readyz", get(readyz))
        .route("/metrics", get(metrics))
        .route("/openapi.json", get(openapi_json))
}

/// Liveness / readiness answer.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct Health {
    /// `ok` (alive) or `ready` (database reachable).
    #[schema(example = "ok")]
    pub status: String,
}

/// Liveness.
///
/// 200 whenever the process serves HTTP.
#[utoipa::path(get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Alive", body = Health)))]
pub async fn healthz() -> Json<Health> {
    Json(Health {
        status: "ok".into(),
    })
}

/// Readiness.
///
/// 200 when the database answers a query within 2 s, else 503.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses(
        (status = 200, description = "Ready", body = Health),
        (status = 503, description = "The database is unreachable", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Health>, ApiError> {
    match tokio::time::timeout(Duration::from_secs(2), state.db.ping()).await {
        Ok(Ok(())) => Ok(Json(Health {
            status: "ready".into(),
        })),
        Ok(Err(e)) => {
            tracing::warn!(error = %e, "readiness: database unreachable");
            Err(ApiError::DatabaseUnavailable(
                "the database is unreachable".into(),
            ))
        }
        Err(_) => Err(ApiError::DatabaseUnavailable(
            "the database did not answer within 2 s".into(),
        )),
    }
}

/// Prometheus metrics.
///
/// Text exposition format 0.0.4: `skyplan_http_requests_total` and
/// `skyplan_http_request_duration_seconds` per method and route template,
/// `skyplan_plans_total` by algorithm and outcome, `skyplan_preprocess_total`,
/// `skyplan_map_cache_hits_total` / `_misses_total`, cache size, jobs in
/// flight, `/plan/local` sessions (`skyplan_ws_sessions_open`, `_limit`,
/// `_opened_total`) and `skyplan_ws_replans_total` by trigger and outcome.
#[utoipa::path(get, path = "/metrics", tag = "operations",
    responses((status = 200, description = "Metrics", body = String, content_type = "text/plain; version=0.0.4")))]
pub async fn metrics(State(state): State<AppState>) -> impl IntoResponse {
    (
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        state.metrics.render(state.live()),
    )
}

/// The OpenAPI 3.1 document of this API.
#[utoipa::path(get, path = "/openapi.json", tag = "operations",
    responses((status = 200, description = "This document", body = Object)))]
pub async fn openapi_json() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "application/json")],
        crate::openapi::spec_json().to_string(),
    )
}
