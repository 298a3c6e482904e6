//! The `/maps` resource: upload (preprocessed server-side), list, show,
//! occupancy grid, delete.
//!
//! A map's id is a hash of its owner and its normalized JSON (the body parsed
//! into a `MapSpec` and re-serialized: fixed key order, no whitespace, numbers
//! as f64), so uploading the same map twice is harmless: the first upload
//! answers 201 Created, every identical retry 200 OK with the same id, body
//! and Location. Two owners uploading the same body get different ids.

use crate::auth::Owner;
use crate::db::{ListCursor, MapRecord};
use crate::error::{ApiError, ApiJson, Problem};
use crate::state::AppState;
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use skyplan_core::grid::RleGrid;
use skyplan_core::map::{Bounds, MapSpec};
use skyplan_core::preprocess::ProcessedMapView;
use std::collections::HashMap;
use std::sync::Arc;
use utoipa::ToSchema;

/// Default page size of GET /maps.
pub const DEFAULT_PAGE_SIZE: u32 = 20;

/// The routes of this resource (all behind access control).
pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/maps", get(list_maps).post(create_map))
        .route("/maps/{id}", get(get_map).delete(delete_map))
        .route("/maps/{id}/grid", get(get_grid))
}

/// The id of `owner`'s map with normalized JSON `normalized`: 32 hex digits
/// of SHA-256("skyplan map v1\0" ‖ owner ‖ "\0" ‖ normalized).
pub fn map_id(owner: &Owner, normalized: &str) -> String {
    let mut h = Sha256::new();
    h.update(b"skyplan map v1\0");
    h.update(owner.as_str().as_bytes());
    h.update(b"\0");
    h.update(normalized.as_bytes());
    hex::encode(&h.finalize()[..16])
}

/// Whether `id` could be a map id (anything else is a 404 without a lookup).
pub fn is_map_id(id: &str) -> bool {
    id.len() == 32
        && id
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

fn rfc3339(ms: i64) -> String {
    chrono::DateTime::from_timestamp_millis(ms)
        .unwrap_or_default()
        .to_rfc3339_opts(chrono::SecondsFormat::Millis, true)
}

/// A map with its original upload and its processed form.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct MapDetail {
    /// The map id (32 hex digits).
    #[schema(
        example = "df01b61e1a264236aa7752ef45fa8590",
        pattern = "^[0-9a-f]{32}$"
    )]
    pub id: String,
    pub name: String,
    /// Upload time (RFC 3339, UTC).
    #[schema(format = DateTime, example = "2026-12-12T13:37:00.000Z")]
    pub created: String,
    /// Grid width in cells.
    pub width: usize,
    /// Grid height in cells.
    pub height: usize,
    /// The map as uploaded (normalized).
    pub original: MapSpec,
    /// The map after preprocessing (section 2 of the paper).
    pub processed: ProcessedMapView,
}

/// A map in a listing.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct MapSummary {
    #[schema(pattern = "^[0-9a-f]{32}$")]
    pub id: String,
    pub name: String,
    /// Upload time (RFC 3339, UTC).
    #[schema(format = DateTime)]
    pub created: String,
    pub width: usize,
    pub height: usize,
}

/// One page of maps, newest first.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct MapPage {
    pub items: Vec<MapSummary>,
    /// Pass as `cursor` to get the next page; `null` on the last page.
    pub next_cursor: Option<String>,
}

/// The occupancy grid of a map with what is needed to place it in the world:
/// cell (i, j) covers `[min.x + i·r, min.x + (i+1)·r) × [min.y + j·r, min.y + (j+1)·r)`.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct MapGrid {
    #[schema(pattern = "^[0-9a-f]{32}$")]
    pub map_id: String,
    pub bounds: Bounds,
    /// Cell edge length r.
    pub resolution: f64,
    /// Row-major (row j = 0 at `bounds.min.y` first) run lengths of free and
    /// occupied cells, starting with free.
    pub grid: RleGrid,
}

/// Query of GET /maps.
#[derive(Debug, Clone, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ListParams {
    /// Page size (default 20; at most the server's `--max-page-size`, 100 by default).
    #[param(minimum = 1, maximum = 100)]
    pub limit: Option<u32>,
    /// The `next_cursor` of the previous page.
    pub cursor: Option<String>,
}

/// The borrowing twin of [`MapDetail`] that responses are written with, so
/// serving a cached map copies nothing (same fields, same order).
#[derive(Serialize)]
struct MapDetailOut<'a> {
    id: &'a str,
    name: &'a str,
    created: String,
    width: usize,
    height: usize,
    original: &'a MapSpec,
    processed: &'a ProcessedMapView,
}

/// The borrowing twin of [`MapGrid`].
#[derive(Serialize)]
struct MapGridOut<'a> {
    map_id: &'a str,
    bounds: Bounds,
    resolution: f64,
    grid: &'a RleGrid,
}

fn detail_of<'a>(
    id: &'a str,
    created_ms: i64,
    spec: &'a MapSpec,
    view: &'a ProcessedMapView,
) -> MapDetailOut<'a> {
    MapDetailOut {
        id,
        name: &spec.name,
        created: rfc3339(created_ms),
        width: view.width,
        height: view.height,
        original: spec,
        processed: view,
    }
}

fn with_location(status: StatusCode, detail: MapDetailOut<'_>) -> Response {
    let location = format!("/maps/{}", detail.id);
    let mut res = (status, Json(detail)).into_response();
    if let Ok(v) = HeaderValue::from_str(&location) {
        res.headers_mut().insert(header::LOCATION, v);
    }
    res
}

/// Upload a map.
///
/// The server validates and preprocesses the map (arc obstacles gridded into
/// polygons, concave polygons filled convex, rasterized, clearance field
/// built) and stores it. Uploading an identical map again returns the
/// existing one with 200 instead of 201.
#[utoipa::path(
    post, path = "/maps", tag = "maps",
    request_body(content = MapSpec, description = "The map model", example = json!({
        "name": "demo",
        "bounds": {"min": [0.0, 0.0], "max": [20.0, 20.0]},
        "resolution": 1.0,
        "obstacles": [
            {"type": "polygon", "vertices": [[4.0, 4.0], [8.0, 4.0], [8.0, 9.0], [4.0, 9.0]]},
            {"type": "circle", "center": [14.0, 14.0], "radius": 2.5}
        ]
    })),
    responses(
        (status = 201, description = "Map stored and preprocessed", body = MapDetail,
            headers(("Location" = String, description = "/maps/{id}")), example = json!({
            "id": "df01b61e1a264236aa7752ef45fa8590", "name": "demo", "created": "2026-12-12T14:07:31.940Z",
            "width": 20, "height": 20,
            "original": {"name": "demo", "bounds": {"min": [0.0, 0.0], "max": [20.0, 20.0]}, "resolution": 1.0,
                "obstacles": [
                    {"type": "polygon", "vertices": [[4.0, 4.0], [8.0, 4.0], [8.0, 9.0], [4.0, 9.0]]},
                    {"type": "circle", "center": [14.0, 14.0], "radius": 2.5}]},
            "processed": {"name": "demo", "bounds": {"min": [0.0, 0.0], "max": [20.0, 20.0]}, "resolution": 1.0,
                "width": 20, "height": 20, "occupied": 52, "occupied_fraction": 0.13,
                "polygons": [
                    {"source_index": 0, "from_arc": false, "was_concave": false, "concave_vertices": [],
                        "vertices": [[4.0, 4.0], [8.0, 4.0], [8.0, 9.0], [4.0, 9.0]]},
                    {"source_index": 1, "from_arc": true, "was_concave": true, "concave_vertices": [2, 7, 12, 17],
                        "vertices": [[11.5, 12.5], [12.5, 11.5], [15.5, 11.5], [16.5, 12.5], [16.5, 15.5],
                            [15.5, 16.5], [12.5, 16.5], [11.5, 15.5]]}],
                "preprocess_us": 56,
                "grid": {"width": 20, "height": 20, "encoding": "rle-free-first",
                    "runs": [84, 4, 16, 4, 16, 4, 16, 4, 16, 4, 64, 4, 15, 6, 14, 6, 14, 6, 14, 6, 15, 4, 64]}}
        })),
        (status = 200, description = "The identical map already existed (idempotent retry)", body = MapDetail,
            headers(("Location" = String, description = "/maps/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or unknown API key", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body larger than the configured limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not `application/json`", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Wrong types, unknown fields, or an invalid map (non-finite numbers, bad bounds, too many cells, self-intersecting polygon, ...); `field` names the offending field", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Preprocessing did not finish within its time budget (see Retry-After)", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn create_map(
    State(state): State<AppState>,
    owner: Owner,
    ApiJson(spec): ApiJson<MapSpec>,
) -> Result<Response, ApiError> {
    let normalized = serde_json::to_string(&spec)
        .map_err(|e| ApiError::Internal(format!("cannot encode map: {e}")))?;
    let id = map_id(&owner, &normalized);

    if let Some(existing) = state.db.get_map(owner.as_str(), &id).await? {
        let cached = state.load_map(&owner, &id).await?;
        let view = cached.view();
        let detail = detail_of(&id, existing.created_ms, &spec, &view);
        return Ok(with_location(StatusCode::OK, detail));
    }

    let map = state.preprocess(spec.clone()).await?;
    let (width, height) = (map.width(), map.height());
    let record = MapRecord {
        id: id.clone(),
        owner: owner.as_str().to_string(),
        name: spec.name.clone(),
        spec: normalized,
        width: width as i64,
        height: height as i64,
        created_ms: upload_time_ms(),
    };
    let inserted = state.db.insert_map(&record).await?;
    let cached = Arc::new(crate::cache::CachedMap::new(
        id.clone(),
        record.owner.clone(),
        map,
    ));
    state.cache.insert(cached.clone());
    let view = cached.view();
    if inserted {
        tracing::info!(map_id = %id, width, height, "map stored");
        Ok(with_location(
            StatusCode::CREATED,
            detail_of(&id, record.created_ms, &spec, &view),
        ))
    } else {
        // A concurrent identical upload won the race: answer with its record.
        let existing = state
            .db
            .get_map(owner.as_str(), &id)
            .await?
            .ok_or_else(|| ApiError::Internal("map vanished during upload".into()))?;
        Ok(with_location(
            StatusCode::OK,
            detail_of(&id, existing.created_ms, &spec, &view),
        ))
    }
}

fn parse_cursor(s: &str) -> Option<ListCursor> {
    let (ms, id) = s.split_once('-')?;
    let created_ms = ms.parse().ok()?;
    is_map_id(id).then(|| ListCursor {
        created_ms,
        id: id.to_string(),
    })
}

/// List maps.
///
/// The caller's maps, newest first, one page at a time (keyset pagination:
/// pages stay consistent while maps are added).
#[utoipa::path(
    get, path = "/maps", tag = "maps",
    params(ListParams),
    responses(
        (status = 200, description = "One page of maps", body = MapPage, example = json!({
            "items": [{"id": "df01b61e1a264236aa7752ef45fa8590", "name": "demo",
                "created": "2026-12-12T14:07:31.940Z", "width": 20, "height": 20}],
            "next_cursor": null
        })),
        (status = 400, description = "Bad `limit` or `cursor`", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or unknown API key", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn list_maps(
    State(state): State<AppState>,
    owner: Owner,
    Query(params): Query<HashMap<String, String>>,
) -> Result<Json<MapPage>, ApiError> {
    let max = state.config.max_page_size;
    let limit = match params.get("limit") {
        None => DEFAULT_PAGE_SIZE.min(max),
        Some(s) => match s.parse::<u32>() {
            Ok(n) if (1..=max).contains(&n) => n,
            _ => {
                return Err(ApiError::InvalidQuery {
                    field: "limit".into(),
                    detail: format!("must be an integer from 1 to {max}, got {s:?}"),
                })
            }
        },
    };
    let cursor = match params.get("cursor") {
        None => None,
        Some(s) => Some(parse_cursor(s).ok_or_else(|| ApiError::InvalidQuery {
            field: "cursor".into(),
            detail: "not a cursor returned by this API (pass `next_cursor` unchanged)".into(),
        })?),
    };
    let mut rows = state
        .db
        .list_maps(owner.as_str(), cursor.as_ref(), limit + 1)
        .await?;
    let more = rows.len() > limit as usize;
    rows.truncate(limit as usize);
    let next_cursor = more
        .then(|| rows.last().map(|r| format!("{}-{}", r.created_ms, r.id)))
        .flatten();
    let items = rows
        .into_iter()
        .map(|r| MapSummary {
            created: rfc3339(r.created_ms),
            id: r.id,
            name: r.name,
            width: r.width as usize,
            height: r.height as usize,
        })
        .collect();
    Ok(Json(MapPage { items, next_cursor }))
}

async fn stored_map(
    state: &AppState,
    owner: &Owner,
    id: &str,
) -> Result<(MapRecord, Arc<crate::cache::CachedMap>), ApiError> {
    let not_found = || ApiError::MapNotFound { id: id.to_string() };
    if !is_map_id(id) {
        return Err(not_found());
    }
    let record = state
        .db
        .get_map(owner.as_str(), id)
        .await?
        .ok_or_else(not_found)?;
    let cached = state.load_map(owner, id).await?;
    Ok((record, cached))
}

/// Get a map.
///
/// The map as uploaded and as processed (polygons with their arc/concave
/// flags, occupied count, preprocessing time, run-length grid).
#[utoipa::path(
    get, path = "/maps/{id}", tag = "maps",
    params(("id" = String, Path, description = "Map id")),
    responses(
        (status = 200, description = "The map", body = MapDetail),
        (status = 401, description = "Missing or unknown API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such map (or another key's map)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Rebuilding the processed map took longer than its budget", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn get_map(
    State(state): State<AppState>,
    owner: Owner,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let (record, cached) = stored_map(&state, &owner, &id).await?;
    let view = cached.view();
    let detail = detail_of(&id, record.created_ms, &cached.map.spec, &view);
    Ok(Json(detail).into_response())
}

/// Get a map's occupancy grid.
///
/// The grid in run-length encoding (`rle-free-first`): cells row by row from
/// row j = 0 (at `bounds.min.y`), each row from i = 0 (at `bounds.min.x`);
/// `runs` alternate free and occupied, starting with free, and sum to
/// `width × height`.
#[utoipa::path(
    get, path = "/maps/{id}/grid", tag = "maps",
    params(("id" = String, Path, description = "Map id")),
    responses(
        (status = 200, description = "The occupancy grid", body = MapGrid),
        (status = 401, description = "Missing or unknown API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such map (or another key's map)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Rebuilding the processed map took longer than its budget", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn get_grid(
    State(state): State<AppState>,
    owner: Owner,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    if !is_map_id(&id) {
        return Err(ApiError::MapNotFound { id });
    }
    let cached = state.load_map(&owner, &id).await?;
    let view = cached.view();
    let grid = MapGridOut {
        map_id: &id,
        bounds: view.bounds,
        resolution: view.resolution,
        grid: &view.grid,
    };
    Ok(Json(grid).into_response())
}

/// Delete a map.
#[utoipa::path(
    delete, path = "/maps/{id}", tag = "maps",
    params(("id" = String, Path, description = "Map id")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 401, description = "Missing or unknown API key", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such map (or another key's map)", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn delete_map(
    State(state): State<AppState>,
    owner: Owner,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    if !is_map_id(&id) || !state.db.delete_map(owner.as_str(), &id).await? {
        return Err(ApiError::MapNotFound { id });
    }
    state.forget_map(&id).await;
    tracing::info!(map_id = %id, "map deleted");
    Ok(StatusCode::NO_CONTENT)
}

/// The upload time in ms since the epoch, strictly increasing within the
/// process, so that "newest first" is the upload order even for uploads in
/// the same millisecond.
fn upload_time_ms() -> i64 {
    use std::sync::atomic::{AtomicI64, Ordering};
    static LAST: AtomicI64 = AtomicI64::new(i64::MIN);
    let now = chrono::Utc::now().timestamp_millis();
    let prev = LAST
        .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |last| {
            Some(now.max(last + 1))
        })
        .unwrap_or(now);
    now.max(prev + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_ids_depend_on_owner_and_body() {
        let a = map_id(&Owner::anonymous(), "{}");
        assert!(is_map_id(&a));
        assert_eq!(a, map_id(&Owner::anonymous(), "{}"));
        assert_ne!(a, map_id(&Owner("k".into()), "{}"));
        assert_ne!(a, map_id(&Owner::anonymous(), "{ }"));
    }

    #[test]
    fn borrowing_responses_serialize_exactly_like_the_documented_types() {
        let grid = skyplan_core::grid::OccupancyGrid::from_fn(3, 2, |i, j| i == j);
        let map = skyplan_core::preprocess::ProcessedMap::from_grid("g", grid);
        let view = map.view();
        let out =
            serde_json::to_value(detail_of("ab", 1_700_000_000_000, &map.spec, &view)).unwrap();
        let back: MapDetail = serde_json::from_value(out.clone()).unwrap();
        assert_eq!(serde_json::to_value(&back).unwrap(), out);
        assert_eq!(back.created, "2023-11-14T22:13:20.000Z");
        let out = serde_json::to_value(MapGridOut {
            map_id: "ab",
            bounds: view.bounds,
            resolution: view.resolution,
            grid: &view.grid,
        })
        .unwrap();
        let back: MapGrid = serde_json::from_value(out.clone()).unwrap();
        assert_eq!(serde_json::to_value(&back).unwrap(), out);
    }

    #[test]
    fn cursor_round_trips_and_rejects_garbage() {
        let id = "0123456789abcdef0123456789abcdef";
        let c = parse_cursor(&format!("1700000000000-{id}")).unwrap();
        assert_eq!(c.created_ms, 1_700_000_000_000);
        assert_eq!(c.id, id);
        assert!(parse_cursor("x-y").is_none());
        assert!(parse_cursor("12-ZZ").is_none());
        assert!(parse_cursor("").is_none());
    }
}
