//! `GET /plan/local`: streaming local planning over a WebSocket (paper
//! sections 4–5 run tick by tick against a client's vehicle).
//!
//! * [`protocol`]: the JSON frames (`start`, `tick`, `replan`, `stop` →
//!   `ready`, `command`, `error`), with their OpenAPI schemas.
//! * [`session`]: one connection's state machine over the core's fused
//!   planner ([`skyplan_core::fusion`]), the same code the simulator runs.
//! * [`registry`]: the settings and the concurrent-session limit.
//!
//! This module drives the socket: keepalive pings, the idle timeout, frame
//! size limits, and the close codes of the unrecoverable cases (1000 on
//! `stop`, 1001 idle / no pong, 1008 too many refused frames, 1009 frame
//! over the hard limit, 1011 internal error).

pub mod protocol;
pub mod registry;
pub mod session;

pub use registry::{LocalConfig, Registry, SessionSlot};

use crate::auth::Owner;
use crate::error::{ApiError, Problem};
use crate::state::AppState;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::response::Response;
use axum::routing::get;
use axum::Router;
use protocol::{FrameError, ServerFrame};
use session::{Answer, Session};
use std::sync::Arc;
use tokio::time::{interval_at, sleep, Instant, MissedTickBehavior};

/// Close code of a clean end (`stop`).
pub const CLOSE_NORMAL: u16 = 1000;
/// Idle timeout, missed pong, server shutting down.
pub const CLOSE_GOING_AWAY: u16 = 1001;
/// Too many refused frames in a row.
pub const CLOSE_POLICY: u16 = 1008;
/// A frame over the hard size limit.
pub const CLOSE_TOO_BIG: u16 = 1009;
/// The server failed.
pub const CLOSE_INTERNAL: u16 = 1011;

/// Read buffer of a session's socket. The WebSocket layer zeroes its whole
/// read buffer before every read (128 KiB by default, the largest single
/// cost of a tick in a profile); ticks are a few hundred bytes, and larger
/// frames are simply read in several pieces.
pub const READ_BUFFER_BYTES: usize = 8 * 1024;

/// The routes of this resource (behind access control).
pub fn routes() -> Router<AppState> {
    Router::new().route("/plan/local", get(upgrade))
}

/// Open a local-planning session (WebSocket).
///
/// Upgrades to a WebSocket that speaks JSON text frames with a `type` field.
/// Client → server: `start` (schema `StartFrame` plus `"type":"start"`),
/// `tick` (`TickFrame`), `replan`, `stop`; server → client: `ready`
/// (`ReadyFrame`), `command` (`CommandFrame`), `error` (`ErrorFrame`); see
/// the `ClientFrame` and `ServerFrame` schemas. A refused frame is answered
/// with an `error` frame and the session goes on; `stop` closes with 1000.
/// The server closes with 1001 after the idle timeout or a missed pong,
/// 1008 after too many refused frames in a row, 1009 for a frame over the
/// hard size limit. The session limit is enforced before the upgrade (503).
#[utoipa::path(
    get, path = "/plan/local", tag = "planning",
    responses(
        (status = 101, description = "Switching to the WebSocket protocol; frames: `ClientFrame` in, `ServerFrame` out"),
        (status = 400, description = "Not a WebSocket upgrade request", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or unknown API key", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The concurrent-session limit is reached (`overloaded`; see Retry-After)", body = Problem, content_type = "application/problem+json"),
    ),
    security((), ("bearer" = []))
)]
pub async fn upgrade(
    State(state): State<AppState>,
    owner: Owner,
    ws: WebSocketUpgrade,
) -> Result<Response, ApiError> {
    let slot = state.sessions.try_open().ok_or_else(|| {
        ApiError::Overloaded(format!(
            "the limit of {} concurrent local-planning sessions is reached; retry later",
            state.sessions.limit()
        ))
    })?;
    let hard = state.config.local.hard_frame_bytes();
    Ok(ws
        .read_buffer_size(READ_BUFFER_BYTES)
        .max_message_size(hard)
        .max_frame_size(hard)
        .on_upgrade(move |socket| run(socket, state, owner, slot)))
}

/// Sends one frame; a peer that stops reading (full socket buffers) for the
/// idle timeout counts as gone, so a stuck session never holds its slot.
async fn send(socket: &mut WebSocket, frame: &ServerFrame, within: std::time::Duration) -> bool {
    matches!(
        tokio::time::timeout(within, socket.send(Message::Text(frame.to_text().into()))).await,
        Ok(Ok(()))
    )
}

async fn close(socket: &mut WebSocket, code: u16, reason: &str) {
    let frame = Message::Close(Some(CloseFrame {
        code,
        reason: reason.into(),
    }));
    let _ = tokio::time::timeout(std::time::Duration::from_secs(2), socket.send(frame)).await;
}

/// Drives one session until it ends.
async fn run(mut socket: WebSocket, state: AppState, owner: Owner, slot: SessionSlot) {
    let cfg = Arc::new(state.config.local.clone());
    let id = slot.id.clone();
    tracing::info!(session = %id, "local-planning session opened");
    let mut session = Session::new(id.clone(), state, owner, cfg.clone());
    let idle = sleep(cfg.idle_timeout());
    tokio::pin!(idle);
    let period = cfg.ping_interval();
    let mut ping = interval_at(Instant::now() + period, period);
    ping.set_missed_tick_behavior(MissedTickBehavior::Delay);
    let mut awaiting_pong = false;
    let mut refused_in_a_row: u32 = 0;
    let (code, reason) = loop {
        let msg = tokio::select! {
            m = socket.recv() => m,
            _ = &mut idle => break (CLOSE_GOING_AWAY, "idle timeout".to_string()),
            _ = ping.tick() => {
                if awaiting_pong {
                    break (CLOSE_GOING_AWAY, "no pong to the last ping".to_string());
                }
                awaiting_pong = true;
                let ping = socket.send(Message::Ping(Default::default()));
                if !matches!(tokio::time::timeout(period, ping).await, Ok(Ok(()))) {
                    break (0, String::new());
                }
                continue;
            }
        };
        let answer: Result<Answer, FrameError> = match msg {
            // The peer went away without a close frame.
            None => break (0, String::new()),
            Some(Err(e)) => {
                let text = e.to_string();
                tracing::debug!(session = %id, error = %text, "websocket read failed");
                if text.contains("too long")
                    || text.contains("too big")
                    || text.contains("Space limit")
                {
                    break (
                        CLOSE_TOO_BIG,
                        format!(
                            "frame over the hard limit of {} bytes",
                            cfg.hard_frame_bytes()
                        ),
                    );
                }
                break (0, String::new());
            }
            Some(Ok(Message::Pong(_))) => {
                awaiting_pong = false;
                continue;
            }
            // Pings are answered by the WebSocket layer itself.
            Some(Ok(Message::Ping(_))) => continue,
            // The WebSocket layer answers the close handshake.
            Some(Ok(Message::Close(_))) => break (0, String::new()),
            Some(Ok(Message::Binary(b))) => {
                idle.as_mut().reset(Instant::now() + cfg.idle_timeout());
                Err(FrameError::new(
                    "binary_frame",
                    format!("binary frames are not part of the protocol ({} bytes ignored); send JSON text frames", b.len()),
                    None,
                ))
            }
            Some(Ok(Message::Text(t))) => {
                idle.as_mut().reset(Instant::now() + cfg.idle_timeout());
                if t.len() > cfg.max_frame_bytes() {
                    Err(FrameError::new(
                        "frame_too_large",
                        format!(
                            "frame of {} bytes is over the limit of {} bytes",
                            t.len(),
                            cfg.max_frame_bytes()
                        ),
                        None,
                    ))
                } else {
                    session.handle_text(t.as_str()).await
                }
            }
        };
        // Handling may have taken a while (global planning): the idle time
        // counts from its end.
        idle.as_mut().reset(Instant::now() + cfg.idle_timeout());
        match answer {
            Ok(Answer::Frames(frames)) => {
                refused_in_a_row = 0;
                let mut sent = true;
                for f in &frames {
                    sent = sent && send(&mut socket, f, cfg.idle_timeout()).await;
                }
                if !sent {
                    break (0, String::new());
                }
            }
            Ok(Answer::Stop) => break (CLOSE_NORMAL, "stopped".to_string()),
            Err(e) if e.code == "fatal" => {
                let _ = send(&mut socket, &e.to_frame(), cfg.idle_timeout()).await;
                break (CLOSE_INTERNAL, e.message.clone());
            }
            Err(e) => {
                refused_in_a_row += 1;
                if !send(&mut socket, &e.to_frame(), cfg.idle_timeout()).await {
                    break (0, String::new());
                }
                if refused_in_a_row >= cfg.ws_max_consecutive_errors {
                    break (
                        CLOSE_POLICY,
                        format!("{refused_in_a_row} refused frames in a row"),
                    );
                }
            }
        }
    };
    if code != 0 {
        close(&mut socket, code, &reason).await;
        // Let the peer complete the handshake (bounded).
        let _ = tokio::time::timeout(std::time::Duration::from_secs(2), async {
            while let Some(Ok(m)) = socket.recv().await {
                if matches!(m, Message::Close(_)) {
                    break;
                }
            }
        })
        .await;
    }
    tracing::info!(session = %id, code, reason = %reason, ticks = session.ticks(), "local-planning session closed");
    drop(slot);
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_openapi_document_has_the_upgrade_and_the_frame_schemas() {
        let doc = crate::openapi::spec();
        let get = &doc["paths"]["/plan/local"]["get"];
        assert!(get["responses"]["101"].is_object(), "{get}");
        assert!(get["responses"]["503"]["content"]["application/problem+json"].is_object());
        for name in [
            "ClientFrame",
            "StartFrame",
            "TickFrame",
            "ServerFrame",
            "ReadyFrame",
            "CommandFrame",
            "ErrorFrame",
            "Detection",
            "SimulateBody",
            "SimResult",
        ] {
            assert!(
                doc["components"]["schemas"][name].is_object(),
                "no schema {name}"
            );
        }
        let sim = &doc["paths"]["/plan/simulate"]["post"];
        assert!(sim["responses"]["200"].is_object() && sim["responses"]["503"].is_object());
    }
}
