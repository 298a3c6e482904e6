//! The HTTP server: router, middleware stack, start-up and graceful shutdown.
//!
//! [`spawn`] starts a server on a background task and returns its bound
//! address (tests use port 0); [`serve`] is `skyplan serve`: it also installs
//! logging and stops on SIGTERM or Ctrl-C, letting in-flight requests finish.

use crate::auth::{self, ApiKeys};
use crate::config::{Config, LogFormat};
use crate::db::Db;
use crate::error::{self, ApiError, BodyLimit};
use crate::state::AppState;
use axum::body::Body;
use axum::extract::{DefaultBodyLimit, Request};
use axum::http::{header, HeaderName, HeaderValue, Method, StatusCode};
use axum::middleware::from_fn_with_state;
use axum::{Extension, Router};
use std::net::SocketAddr;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::compression::CompressionLayer;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use tracing::Level;

const X_REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

/// Routes that require an API key when keys are configured. Later resources
/// (local planning, simulation) are merged here.
pub fn protected_routes() -> Router<AppState> {
    Router::new()
        .merge(crate::maps::routes())
        .merge(crate::plan::routes())
        .merge(crate::local::routes())
        .merge(crate::simulate::routes())
        .merge(crate::pictures::routes())
}

/// Routes open to everyone: health, readiness, metrics, the OpenAPI document,
/// Swagger UI (`/docs`, vendored assets) and the browser viewer.
pub fn public_routes() -> Router<AppState> {
    let swagger = utoipa_swagger_ui::SwaggerUi::new("/docs")
        .config(utoipa_swagger_ui::Config::from("/openapi.json"));
    Router::new()
        .merge(crate::ops::routes())
        .merge(Router::from(swagger))
        .merge(crate::viewer::routes())
}

fn cors_layer(origins: &[String]) -> anyhow::Result<Option<CorsLayer>> {
    if origins.is_empty() {
        return Ok(None);
    }
    let allow = if origins.iter().any(|o| o == "*") {
        AllowOrigin::any()
    } else {
        let values = origins
            .iter()
            .map(|o| {
                HeaderValue::from_str(o)
                    .map_err(|_| anyhow::anyhow!("--cors-origins: invalid origin {o:?}"))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        AllowOrigin::list(values)
    };
    Ok(Some(
        CorsLayer::new()
            .allow_origin(allow)
            .allow_methods([Method::GET, Method::POST, Method::DELETE, Method::OPTIONS])
            .allow_headers([header::AUTHORIZATION, header::CONTENT_TYPE])
            .expose_headers([header::LOCATION, header::RETRY_AFTER, X_REQUEST_ID]),
    ))
}

async fn route_not_found(req: Request) -> ApiError {
    ApiError::RouteNotFound {
        path: req.uri().path().to_string(),
    }
}

/// The complete application: routes plus the middleware stack.
pub fn router(state: AppState) -> anyhow::Result<Router> {
    let config = state.config.clone();
    let protected =
        protected_routes().route_layer(from_fn_with_state(state.clone(), auth::require_key));
    let app = Router::new()
        .merge(public_routes())
        .merge(protected)
        .fallback(route_not_found)
        .with_state(state.clone());

    let trace = TraceLayer::new_for_http()
        .make_span_with(|req: &Request<Body>| {
            let request_id = req
                .headers()
                .get(&X_REQUEST_ID)
                .and_then(|v| v.to_str().ok())
                .unwrap_or("-");
            tracing::info_span!(
                "request",
                request_id = %request_id,
                method = %req.method(),
                path = %req.uri().path(),
            )
        })
        .on_response(DefaultOnResponse::new().level(Level::INFO));

    // Innermost first (each `Router::layer` wraps the previous ones). Every
    // layer runs after routing (so metrics see the route template);
    // `ensure_problem` sits outside the timeout, body limit and panic layers
    // so their error responses become problem+json too.
    let mut app = app
        .layer(Extension(BodyLimit(config.body_limit)))
        .layer(DefaultBodyLimit::max(config.body_limit))
        .layer(RequestBodyLimitLayer::new(config.body_limit))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::SERVICE_UNAVAILABLE,
            config.request_timeout(),
        ))
        .layer(CatchPanicLayer::custom(error::panic_response))
        .layer(from_fn_with_state(
            error::RetryAfter(config.retry_after_secs),
            error::ensure_problem,
        ));
    if let Some(cors) = cors_layer(&config.cors_origin_list())? {
        app = app.layer(cors);
    }
    Ok(app
        .layer(CompressionLayer::new())
        .layer(from_fn_with_state(
            state.metrics.clone(),
            crate::metrics::track,
        ))
        .layer(PropagateRequestIdLayer::new(X_REQUEST_ID))
        .layer(trace)
        .layer(SetRequestIdLayer::new(X_REQUEST_ID, MakeRequestUuid)))
}

/// A running server started by [`spawn`].
pub struct ServerHandle {
    shutdown: Option<oneshot::Sender<()>>,
    task: JoinHandle<std::io::Result<()>>,
    /// The server's state (database, cache, metrics), e.g. for tests.
    pub state: AppState,
}

impl ServerHandle {
    /// Stops accepting connections, waits for in-flight requests to finish,
    /// then closes the database.
    pub async fn shutdown(mut self) -> anyhow::Result<()> {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        (&mut self.task).await??;
        self.state.db.close().await;
        Ok(())
    }
}

/// Opens the database, binds `config.addr` and serves on a background task.
/// Returns the bound address (useful with port 0) and a handle to stop it.
pub async fn spawn(config: Config) -> anyhow::Result<(SocketAddr, ServerHandle)> {
    let keys = ApiKeys::new(config.load_api_keys()?);
    let db = Db::connect(&config.database_url).await?;
    let addr = config.addr;
    let state = AppState::new(config, db, keys);
    let app = router(state.clone())?;
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|e| anyhow::anyhow!("cannot listen on {addr}: {e}"))?;
    let local = listener.local_addr()?;
    if state.keys.is_open() {
        tracing::warn!(
            addr = %local,
            "no API keys configured (SKYPLAN_API_KEYS / --api-keys-file): the service is OPEN to anyone who can reach it"
        );
    } else {
        tracing::info!(
            keys = state.keys.len(),
            "API keys configured: Bearer auth required"
        );
    }
    tracing::info!(
        addr = %local,
        database = %redact_url(&state.config.database_url),
        job_slots = state.config.job_slots(),
        "skyplan listening"
    );
    let (tx, rx) = oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        // TCP_NODELAY: WebSocket commands are small writes answered at once;
        // with Nagle they can wait for a delayed ACK (tens of ms).
        let listener = axum::serve::ListenerExt::tap_io(listener, |tcp| {
            let _ = tcp.set_nodelay(true);
        });
        axum::serve(listener, app)
            .with_graceful_shutdown(async move {
                let _ = rx.await;
            })
            .await
    });
    Ok((
        local,
        ServerHandle {
            shutdown: Some(tx),
            task,
            state,
        },
    ))
}

/// The URL without its password, for logs.
fn redact_url(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(s), Some(at)) if at > s => {
            let userinfo = &url[s + 3..at];
            let user = userinfo.split(':').next().unwrap_or("");
            format!("{}{user}:***{}", &url[..s + 3], &url[at..])
        }
        _ => url.to_string(),
    }
}

/// Installs the global tracing subscriber (text or JSON lines on stderr).
pub fn init_tracing(format: LogFormat, filter: &str) -> anyhow::Result<()> {
    let filter = tracing_subscriber::EnvFilter::try_new(filter)
        .map_err(|e| anyhow::anyhow!("--log-filter {filter:?}: {e}"))?;
    // Colours only for a person at a terminal, never in files or pipes.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(ansi)
        .with_writer(std::io::stderr);
    let result = match format {
        LogFormat::Text => builder.try_init(),
        LogFormat::Json => builder
            .json()
            .with_current_span(true)
            .with_span_list(false)
            .try_init(),
    };
    result.map_err(|e| anyhow::anyhow!("cannot install the log subscriber: {e}"))
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => tracing::info!("Ctrl-C: shutting down"),
        _ = term => tracing::info!("SIGTERM: shutting down"),
    }
}

/// `skyplan serve`: logging, start, serve until SIGTERM / Ctrl-C, drain.
pub async fn serve(config: Config) -> anyhow::Result<()> {
    init_tracing(config.log_format, &config.log_filter)?;
    let (_, handle) = spawn(config).await?;
    shutdown_signal().await;
    handle.shutdown().await?;
    tracing::info!("stopped");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn redacts_database_passwords() {
        assert_eq!(
            redact_url("postgres://sky:secret@db:5432/skyplan"),
            "postgres://sky:***@db:5432/skyplan"
        );
        assert_eq!(
            redact_url("sqlite://./data/skyplan.db"),
            "sqlite://./data/skyplan.db"
        );
    }

    #[test]
    fn rejects_invalid_cors_origins() {
        assert!(cors_layer(&["http://ok.example".into()]).unwrap().is_some());
        assert!(cors_layer(&[]).unwrap().is_none());
        assert!(cors_layer(&["bad\norigin".into()]).is_err());
    }
}
