//! The service's one error type, [`ApiError`], rendered as RFC 9457
//! `application/problem+json` ([`Problem`]) for every 4xx and 5xx response,
//! plus the JSON body extractor [`ApiJson`] that names the offending field, and
//! the [`ensure_problem`] middleware that turns any other error response (axum's
//! own 404/405, tower-http's 413/503) into a problem too.

use axum::body::{Body, Bytes};
use axum::extract::{FromRequest, Request};
use axum::http::{header, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use serde::de::DeserializeOwned;
use serde::Serialize;
use skyplan_core::map::MapError;
use skyplan_core::plan::PlanError;

/// Base of every problem `type` URI; the last segment is the problem code.
pub const PROBLEM_BASE: &str = "https://skyplan.dev/problems/";
/// The media type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// An RFC 9457 problem details object.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, utoipa::ToSchema)]
#[schema(example = json!({
    "type": "https://skyplan.dev/problems/unreachable",
    "title": "No path",
    "status": 422,
    "detail": "no path from start to goal keeps the safety distance and the turning limit",
    "code": "unreachable"
}))]
pub struct Problem {
    /// URI identifying the problem type: `https://skyplan.dev/problems/{code}`.
    #[serde(rename = "type")]
    pub type_uri: String,
    /// Short summary of the problem type.
    pub title: String,
    /// The HTTP status code.
    #[schema(minimum = 400, maximum = 599)]
    pub status: u16,
    /// What went wrong with this request.
    pub detail: String,
    /// The offending field, as a path into the request (`obstacles[2].radius`,
    /// `start`, `cursor`), when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// Stable machine-readable code (the last segment of `type`).
    pub code: String,
}

/// Everything a request can fail with.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    /// The body is not JSON (syntax error, truncated, number out of range).
    #[error("malformed JSON: {detail}")]
    MalformedJson {
        detail: String,
        field: Option<String>,
    },
    /// The body is JSON but not the expected shape (wrong type, unknown or missing field).
    #[error("{detail}")]
    InvalidBody {
        detail: String,
        field: Option<String>,
    },
    #[error("expected a JSON body with `content-type: application/json`")]
    UnsupportedMediaType,
    #[error("the request body is larger than the limit of {limit} bytes")]
    PayloadTooLarge { limit: usize },
    #[error("{field}: {detail}")]
    InvalidQuery { field: String, detail: String },
    #[error("{0}")]
    Unauthorized(&'static str),
    #[error("no map with id {id:?}")]
    MapNotFound { id: String },
    #[error("no route {path}")]
    RouteNotFound { path: String },
    #[error(transparent)]
    InvalidMap(#[from] MapError),
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// No worker became free, or the job ran past its budget.
    #[error("{0}")]
    Overloaded(String),
    #[error("database error: {0}")]
    Database(#[from] sqlx::Error),
    /// The database does not answer (readiness).
    #[error("{0}")]
    DatabaseUnavailable(String),
    #[error("internal error: {0}")]
    Internal(String),
    /// Any other status (used when converting foreign error responses).
    #[error("{detail}")]
    Status { status: StatusCode, detail: String },
}

impl ApiError {
    pub fn status(&self) -> StatusCode {
        use ApiError::*;
        match self {
            MalformedJson { .. } => StatusCode::BAD_REQUEST,
            InvalidBody { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            UnsupportedMediaType => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            PayloadTooLarge { .. } => StatusCode::PAYLOAD_TOO_LARGE,
            InvalidQuery { .. } => StatusCode::BAD_REQUEST,
            Unauthorized(_) => StatusCode::UNAUTHORIZED,
            MapNotFound { .. } | RouteNotFound { .. } => StatusCode::NOT_FOUND,
            InvalidMap(_) => StatusCode::UNPROCESSABLE_ENTITY,
            Plan(PlanError::DeadlineExceeded { .. }) => StatusCode::SERVICE_UNAVAILABLE,
            Plan(_) => StatusCode::UNPROCESSABLE_ENTITY,
            Overloaded(_) | DatabaseUnavailable(_) => StatusCode::SERVICE_UNAVAILABLE,
            Database(_) | Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
            Status { status, .. } => *status,
        }
    }

    /// The stable problem code (last segment of the `type` URI).
    pub fn code(&self) -> &'static str {
        use ApiError::*;
        match self {
            MalformedJson { .. } => "malformed_json",
            InvalidBody { .. } => "invalid_body",
            UnsupportedMediaType => "unsupported_media_type",
            PayloadTooLarge { .. } => "payload_too_large",
            InvalidQuery { .. } => "invalid_query",
            Unauthorized(_) => "unauthorized",
            MapNotFound { .. } => "map_not_found",
            RouteNotFound { .. } => "not_found",
            InvalidMap(e) => e.code(),
            Plan(e) => e.code(),
            Overloaded(_) => "overloaded",
            Database(_) => "database",
            DatabaseUnavailable(_) => "database_unavailable",
            Internal(_) => "internal",
            Status { status, .. } => status_code_name(*status),
        }
    }

    fn title(&self) -> &'static str {
        use ApiError::*;
        match self {
            MalformedJson { .. } => "Malformed JSON",
            InvalidBody { .. } => "Invalid request body",
            InvalidMap(_) => "Invalid map",
            Plan(PlanError::OutOfBounds { .. }) => "Point outside the map",
            Plan(PlanError::Blocked { .. }) => "Point in an obstacle",
            Plan(PlanError::TooClose { .. }) => "Point within the safety distance",
            Plan(PlanError::Unreachable { .. }) => "No path",
            Plan(PlanError::BudgetExceeded { .. }) => "Search budget exceeded",
            Plan(PlanError::DeadlineExceeded { .. }) => "Planning time budget exceeded",
            Plan(PlanError::InvalidParameter { .. }) => "Invalid parameter",
            MapNotFound { .. } => "Map not found",
            Overloaded(_) => "Service busy",
            DatabaseUnavailable(_) => "Database unavailable",
            _ => self.status().canonical_reason().unwrap_or("Error"),
        }
    }

    pub fn field(&self) -> Option<String> {
        use ApiError::*;
        match self {
            MalformedJson { field, .. } | InvalidBody { field, .. } => field.clone(),
            InvalidQuery { field, .. } => Some(field.clone()),
            InvalidMap(e) => Some(e.field()),
            Plan(e) => e.field(),
            MapNotFound { .. } => Some("map_id".into()),
            _ => None,
        }
    }

    /// The problem body.
    pub fn problem(&self) -> Problem {
        let code = self.code();
        let detail = match self {
            // Do not leak internals to clients; they are logged instead.
            ApiError::Database(_) => "the database failed; try again later".to_string(),
            _ => self.to_string(),
        };
        Problem {
            type_uri: format!("{PROBLEM_BASE}{code}"),
            title: self.title().to_string(),
            status: self.status().as_u16(),
            detail,
            field: self.field(),
            code: code.to_string(),
        }
    }
}

fn status_code_name(s: StatusCode) -> &'static str {
    match s.as_u16() {
        400 => "bad_request",
        401 => "unauthorized",
        403 => "forbidden",
        404 => "not_found",
        405 => "method_not_allowed",
        406 => "not_acceptable",
        408 => "request_timeout",
        409 => "conflict",
        411 => "length_required",
        413 => "payload_too_large",
        414 => "uri_too_long",
        415 => "unsupported_media_type",
        422 => "unprocessable",
        429 => "too_many_requests",
        500 => "internal",
        501 => "not_implemented",
        503 => "overloaded",
        504 => "gateway_timeout",
        _ if s.is_client_error() => "client_error",
        _ => "server_error",
    }
}

/// Seconds clients are told to wait after a 503: the `Retry-After` that
/// [`ensure_problem`] puts on every 503 response.
#[derive(Debug, Clone, Copy)]
pub struct RetryAfter(pub u64);

fn problem_response(problem: &Problem) -> Response {
    let body = serde_json::to_vec(problem).unwrap_or_else(|_| b"{}".to_vec());
    let status = StatusCode::from_u16(problem.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    let mut res = (status, body).into_response();
    let h = res.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    if status == StatusCode::UNAUTHORIZED {
        h.insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
    }
    res
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if self.status().is_server_error() {
            tracing::error!(code = self.code(), error = %self, "request failed");
        } else {
            tracing::debug!(code = self.code(), error = %self, "request rejected");
        }
        problem_response(&self.problem())
    }
}

/// A JSON request body, parsed with the path of the offending field reported
/// on failure. Requires `content-type: application/json` (or `*/*+json`).
#[derive(Debug, Clone, Copy, Default)]
pub struct ApiJson<T>(pub T);

impl<T: Serialize> IntoResponse for ApiJson<T> {
    fn into_response(self) -> Response {
        axum::Json(self.0).into_response()
    }
}

fn is_json_content_type(req: &Request) -> bool {
    let Some(ct) = req.headers().get(header::CONTENT_TYPE) else {
        return false;
    };
    let Ok(ct) = ct.to_str() else { return false };
    let essence = ct
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        if !is_json_content_type(&req) {
            return Err(ApiError::UnsupportedMediaType);
        }
        let limit = req
            .extensions()
            .get::<BodyLimit>()
            .map(|l| l.0)
            .unwrap_or(usize::MAX);
        let bytes = Bytes::from_request(req, state).await.map_err(|r| {
            if r.status() == StatusCode::PAYLOAD_TOO_LARGE {
                ApiError::PayloadTooLarge { limit }
            } else {
                ApiError::Status {
                    status: StatusCode::BAD_REQUEST,
                    detail: r.body_text(),
                }
            }
        })?;
        parse_json(&bytes).map(ApiJson)
    }
}

/// The configured body limit, put in request extensions so errors can name it.
#[derive(Debug, Clone, Copy)]
pub struct BodyLimit(pub usize);

/// Parses `bytes` as JSON into `T`, naming the offending field on failure.
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = match serde_path_to_error::deserialize(&mut de) {
        Ok(v) => v,
        Err(e) => {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let base = (path != ".").then_some(path);
            return Err(json_error(inner, base));
        }
    };
    de.end().map_err(|e| json_error(e, None))?;
    Ok(value)
}

fn json_error(e: serde_json::Error, path: Option<String>) -> ApiError {
    use serde_json::error::Category;
    let msg = e.to_string();
    match e.classify() {
        Category::Syntax | Category::Eof | Category::Io => ApiError::MalformedJson {
            detail: msg,
            field: path,
        },
        Category::Data => {
            // serde names unknown and missing fields in the message; append
            // them to the path so `field` points at the field itself.
            let named = ["unknown field `", "missing field `", "duplicate field `"]
                .iter()
                .find_map(|p| msg.strip_prefix(p))
                .and_then(|rest| rest.split('`').next())
                .map(str::to_string);
            let field = match (path, named) {
                // serde_path_to_error already ends the path with an unknown
                // field's name, but not with a missing one's.
                (Some(p), Some(n)) if p == n || p.ends_with(&format!(".{n}")) => Some(p),
                (Some(p), Some(n)) => Some(format!("{p}.{n}")),
                (None, Some(n)) => Some(n),
                (p, None) => p,
            };
            let detail = match &field {
                Some(f) => format!("{f}: {msg}"),
                None => msg,
            };
            ApiError::InvalidBody { detail, field }
        }
    }
}

/// Middleware: any 4xx/5xx response that is not already problem+json (axum's
/// 404/405, tower-http's 413 and timeout 503, extractor rejections) is
/// replaced by a problem with the same status and headers. Every 503 gets
/// `Retry-After`.
pub async fn ensure_problem(
    axum::extract::State(retry): axum::extract::State<RetryAfter>,
    req: Request,
    next: Next,
) -> Response {
    let path = req.uri().path().to_string();
    let mut res = as_problem(path, next.run(req).await).await;
    if res.status() == StatusCode::SERVICE_UNAVAILABLE {
        res.headers_mut()
            .insert(header::RETRY_AFTER, HeaderValue::from(retry.0.max(1)));
    }
    res
}

async fn as_problem(path: String, res: Response) -> Response {
    let status = res.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return res;
    }
    let is_problem = res
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with(PROBLEM_JSON));
    if is_problem {
        return res;
    }
    let (parts, body) = res.into_parts();
    let text = axum::body::to_bytes(body, 4096)
        .await
        .ok()
        .and_then(|b| String::from_utf8(b.to_vec()).ok())
        .filter(|t| !t.trim().is_empty());
    let err = match status {
        StatusCode::NOT_FOUND => ApiError::RouteNotFound { path },
        StatusCode::PAYLOAD_TOO_LARGE => ApiError::Status {
            status,
            detail: "the request body is larger than the configured limit".into(),
        },
        StatusCode::METHOD_NOT_ALLOWED => ApiError::Status {
            status,
            detail: format!(
                "{path} does not support this method{}",
                parts
                    .headers
                    .get(header::ALLOW)
                    .and_then(|v| v.to_str().ok())
                    .map(|a| format!(" (allowed: {a})"))
                    .unwrap_or_default()
            ),
        },
        StatusCode::SERVICE_UNAVAILABLE => ApiError::Overloaded(
            text.unwrap_or_else(|| "the request did not finish within the request timeout".into()),
        ),
        _ => ApiError::Status {
            status,
            detail: text.unwrap_or_else(|| status.canonical_reason().unwrap_or("error").into()),
        },
    };
    let mut out = problem_response(&err.problem());
    for (name, value) in parts.headers.iter() {
        if name != header::CONTENT_TYPE && name != header::CONTENT_LENGTH {
            out.headers_mut().insert(name.clone(), value.clone());
        }
    }
    out
}

/// The CatchPanic handler: a panic becomes a 500 problem (and is logged).
pub fn panic_response(err: Box<dyn std::any::Any + Send + 'static>) -> Response<Body> {
    let msg = err
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| err.downcast_ref::<&str>().copied())
        .unwrap_or("panic");
    tracing::error!(panic = msg, "handler panicked");
    ApiError::Internal("the server hit an unexpected condition".into()).into_response()
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyplan_core::map::MapSpec;

    #[test]
    fn unknown_field_is_named_with_its_path() {
        let e = parse_json::<MapSpec>(
            br#"{"name":"m","bounds":{"min":[0,0],"max":[1,1],"extra":1},"resolution":1}"#,
        )
        .unwrap_err();
        assert_eq!(e.status(), StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.field().as_deref(), Some("bounds.extra"));
    }

    #[test]
    fn missing_field_is_named_with_its_path() {
        let e = parse_json::<MapSpec>(br#"{"name":"m","bounds":{"min":[0,0]},"resolution":1}"#)
            .unwrap_err();
        assert_eq!(e.field().as_deref(), Some("bounds.max"));
        let e = parse_json::<MapSpec>(br#"{"bounds":{"min":[0,0],"max":[1,1]},"resolution":1}"#)
            .unwrap_err();
        assert_eq!(e.field().as_deref(), Some("name"));
    }

    #[test]
    fn wrong_type_names_the_field() {
        let e = parse_json::<MapSpec>(
            br#"{"name":"m","bounds":{"min":[0,0],"max":[1,1]},"resolution":"fine"}"#,
        )
        .unwrap_err();
        assert_eq!(e.field().as_deref(), Some("resolution"));
        assert_eq!(e.code(), "invalid_body");
    }

    #[test]
    fn syntax_error_is_malformed_json() {
        let e = parse_json::<MapSpec>(br#"{"name": "m", "#).unwrap_err();
        assert_eq!(e.status(), StatusCode::BAD_REQUEST);
        assert_eq!(e.code(), "malformed_json");
    }

    #[test]
    fn number_out_of_f64_range_is_rejected() {
        let e = parse_json::<MapSpec>(
            br#"{"name":"m","bounds":{"min":[0,0],"max":[1e400,1]},"resolution":1}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("out of range"), "{e}");
    }

    #[test]
    fn trailing_garbage_is_malformed_json() {
        let e = parse_json::<serde_json::Value>(b"{} x").unwrap_err();
        assert_eq!(e.code(), "malformed_json");
    }

    #[tokio::test]
    async fn a_panicking_handler_becomes_a_500_problem() {
        use tower::ServiceExt;
        async fn boom() -> &'static str {
            panic!("handler bug")
        }
        let app = axum::Router::new()
            .route("/boom", axum::routing::get(boom))
            .layer(tower_http::catch_panic::CatchPanicLayer::custom(
                panic_response,
            ));
        let res = app
            .oneshot(Request::get("/boom").body(Body::empty()).unwrap())
            .await
            .unwrap();
        assert_eq!(res.status(), StatusCode::INTERNAL_SERVER_ERROR);
        assert_eq!(res.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
        let body = axum::body::to_bytes(res.into_body(), 4096).await.unwrap();
        let p: Problem = serde_json::from_slice(&body).unwrap();
        assert_eq!(p.code, "internal");
        assert!(
            !p.detail.contains("handler bug"),
            "panic messages are not leaked"
        );
    }

    #[test]
    fn problem_type_ends_with_the_code() {
        let p = ApiError::Plan(PlanError::Unreachable { nodes_expanded: 3 }).problem();
        assert_eq!(p.type_uri, "https://skyplan.dev/problems/unreachable");
        assert_eq!(p.status, 422);
        let p = ApiError::Plan(PlanError::DeadlineExceeded { nodes_expanded: 3 }).problem();
        assert_eq!(p.status, 503);
    }
}
