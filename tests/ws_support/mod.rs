//! Shared by the `/plan/local` and `/plan/simulate` integration tests: the
//! HTTP tests' server (`common`) with a WebSocket client, and a client
//! vehicle that integrates the commands it receives (unicycle, eq. 7).
#![allow(dead_code)]

use futures::{SinkExt, StreamExt};
use serde_json::{json, Value};
use skyplan_core::detection::{Pose, Velocity};
use skyplan_core::dwa::unicycle;
use std::time::Duration;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

pub type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;

#[path = "../common/mod.rs"]
mod common;
pub use common::*;

/// The HTTP tests' server (127.0.0.1:0, its own SQLite file), which these
/// tests also open WebSockets on.
pub type Server = TestServer;

impl TestServer {
    /// Opens `/plan/local` (with the optional Bearer `key`).
    pub async fn connect(
        &self,
        key: Option<&str>,
    ) -> Result<Ws, tokio_tungstenite::tungstenite::Error> {
        let mut req = format!("ws://{}/plan/local", self.addr)
            .into_client_request()
            .unwrap();
        if let Some(k) = key {
            req.headers_mut()
                .insert("authorization", format!("Bearer {k}").parse().unwrap());
        }
        tokio_tungstenite::connect_async(req)
            .await
            .map(|(ws, _)| ws)
    }
}

/// A square open map `side × side` at resolution 1 with circular obstacles
/// `(x, y, r)`.
pub fn circle_map(name: &str, side: f64, circles: &[(f64, f64, f64)]) -> Value {
    let obstacles: Vec<Value> = circles
        .iter()
        .map(|&(x, y, r)| json!({"type": "circle", "center": [x, y], "radius": r}))
        .collect();
    json!({
        "name": name,
        "bounds": {"min": [0, 0], "max": [side, side]},
        "resolution": 1.0,
        "obstacles": obstacles,
    })
}

pub async fn send(ws: &mut Ws, v: Value) {
    ws.send(Message::Text(v.to_string().into())).await.unwrap();
}

pub async fn send_text(ws: &mut Ws, t: &str) {
    ws.send(Message::Text(t.to_string().into())).await.unwrap();
}

/// The next text frame as JSON (pings are skipped; the client answers
/// them). Panics on close or after 30 s.
pub async fn recv(ws: &mut Ws) -> Value {
    loop {
        let m = tokio::time::timeout(Duration::from_secs(30), ws.next())
            .await
            .expect("a frame within 30 s")
            .expect("socket open")
            .expect("no socket error");
        match m {
            Message::Text(t) => return serde_json::from_str(t.as_str()).unwrap(),
            Message::Ping(_) | Message::Pong(_) => continue,
            other => panic!("expected a text frame, got {other:?}"),
        }
    }
}

/// Waits for the close frame; returns its code and reason.
pub async fn recv_close(ws: &mut Ws) -> (u16, String) {
    loop {
        let m = tokio::time::timeout(Duration::from_secs(30), ws.next())
            .await
            .expect("a frame within 30 s");
        match m {
            Some(Ok(Message::Close(Some(f)))) => return (u16::from(f.code), f.reason.to_string()),
            Some(Ok(Message::Close(None))) => return (u16::from(CloseCode::Status), String::new()),
            Some(Ok(Message::Text(t))) => panic!("expected close, got {t}"),
            Some(Ok(_)) => continue,
            Some(Err(e)) => panic!("socket error before close: {e}"),
            None => panic!("socket ended without a close frame"),
        }
    }
}

/// An unknown obstacle the client's simulated sensor reports.
#[derive(Debug, Clone, Copy)]
pub struct Hidden {
    pub x: f64,
    pub y: f64,
    pub r: f64,
}

/// The result of flying a session to its end.
#[derive(Debug)]
pub struct Flown {
    pub arrived: bool,
    pub ticks: usize,
    pub poses: Vec<Pose>,
    /// Smallest distance from the vehicle centre to a hidden obstacle's surface.
    pub min_hidden_clearance: f64,
    pub commands: Vec<Value>,
    /// `ready` frames received after commands (automatic replans).
    pub replans: Vec<Value>,
    /// `replan_failed` error frames received after commands (automatic
    /// replans that found no path).
    pub replan_failures: Vec<Value>,
}

/// Flies a started session: integrates each command with the unicycle for
/// `dt`, reports the hidden obstacles within `sensor_range` as circle
/// detections (alternating world and body frame), until `arrived` or
/// `max_ticks`.
pub async fn fly(
    ws: &mut Ws,
    start: Pose,
    dt: f64,
    hidden: &[Hidden],
    sensor_range: f64,
    max_ticks: usize,
) -> Flown {
    let mut pose = start;
    let mut vel = Velocity::new(0.0, 0.0);
    let mut poses = vec![pose];
    let mut commands = Vec::new();
    let mut replans = Vec::new();
    let mut replan_failures = Vec::new();
    let mut min_hidden = f64::INFINITY;
    for seq in 1..=max_ticks {
        let mut detections = Vec::new();
        for (k, h) in hidden.iter().enumerate() {
            let d = ((h.x - pose.x).powi(2) + (h.y - pose.y).powi(2)).sqrt();
            min_hidden = min_hidden.min(d - h.r);
            if d - h.r <= sensor_range {
                if (seq + k) % 2 == 0 {
                    detections.push(json!({"kind": "circle", "x": h.x, "y": h.y, "radius": h.r}));
                } else {
                    // The same obstacle in the body frame (x ahead, y left).
                    let (dx, dy) = (h.x - pose.x, h.y - pose.y);
                    let (c, s) = (pose.theta.cos(), pose.theta.sin());
                    detections.push(json!({
                        "kind": "circle", "frame": "body",
                        "x": c * dx + s * dy, "y": -s * dx + c * dy, "radius": h.r
                    }));
                }
            }
        }
        send(
            ws,
            json!({
                "type": "tick", "seq": seq,
                "pose": {"x": pose.x, "y": pose.y, "theta": pose.theta},
                "velocity": {"v": vel.v, "omega": vel.omega},
                "detections": detections,
            }),
        )
        .await;
        let mut c = recv(ws).await;
        // A `ready` after a command: the planner replanned on its own; a
        // `replan_failed` error: it tried and found no path.
        loop {
            if c["type"] == "ready" {
                replans.push(c);
            } else if c["type"] == "error" && c["code"] == "replan_failed" {
                replan_failures.push(c);
            } else {
                break;
            }
            c = recv(ws).await;
        }
        assert_eq!(c["type"], "command", "{c}");
        assert_eq!(c["seq"], seq as u64);
        let status = c["status"].as_str().unwrap().to_string();
        vel = Velocity::new(c["v"].as_f64().unwrap(), c["omega"].as_f64().unwrap());
        commands.push(c);
        if status == "arrived" {
            return Flown {
                arrived: true,
                ticks: seq,
                poses,
                min_hidden_clearance: min_hidden,
                commands,
                replans,
                replan_failures,
            };
        }
        pose = unicycle(pose, vel, dt);
        poses.push(pose);
    }
    Flown {
        arrived: false,
        ticks: max_ticks,
        poses,
        min_hidden_clearance: min_hidden,
        commands,
        replans,
        replan_failures,
    }
}

/// A point at `fraction` of the arc length of a polyline.
pub fn along(path: &[[f64; 2]], fraction: f64) -> [f64; 2] {
    let seg = |a: [f64; 2], b: [f64; 2]| ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    let total: f64 = path.windows(2).map(|w| seg(w[0], w[1])).sum();
    let mut left = total * fraction;
    for w in path.windows(2) {
        let l = seg(w[0], w[1]);
        if left <= l && l > 0.0 {
            let t = left / l;
            return [
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ];
        }
        left -= l;
    }
    *path.last().unwrap()
}

pub fn path_of(v: &Value) -> Vec<[f64; 2]> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect()
}
