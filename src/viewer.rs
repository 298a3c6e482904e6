//! GET /viewer: a browser page served by the service itself. Its static files
//! are embedded in the binary (no CDN, no build step); it uses the public API only.

use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::Router;

const INDEX: &str = include_str!("../static/viewer/index.html");
const SCRIPT: &str = include_str!("../static/viewer/viewer.js");
const STYLE: &str = include_str!("../static/viewer/viewer.css");

/// Routes for the viewer page and its assets.
pub fn routes<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route("/viewer", get(index))
        .route("/viewer/", get(index))
        .route("/viewer/viewer.js", get(script))
        .route("/viewer/viewer.css", get(style))
}

async fn index() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], INDEX)
}

async fn script() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
        SCRIPT,
    )
}

async fn style() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "text/css; charset=utf-8")], STYLE)
}
