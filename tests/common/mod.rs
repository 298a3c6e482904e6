//! Shared helpers of the HTTP integration tests: a real server on an
//! ephemeral port with its own temporary SQLite file, a reqwest client, and
//! problem+json assertions.
#![allow(dead_code)]

use reqwest::{Method, Response, StatusCode};
use serde_json::{json, Value};
use skyplan::config::Config;
use skyplan::server::{spawn, ServerHandle};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

pub struct TestServer {
    pub addr: SocketAddr,
    pub client: reqwest::Client,
    pub handle: Option<ServerHandle>,
    pub db_path: PathBuf,
    /// Keeps the temporary directory alive (None when the caller owns it).
    _dir: Option<tempfile::TempDir>,
}

/// The test configuration: port 0 and a SQLite file at `db`.
pub fn config(db: &Path) -> Config {
    let mut c = Config::defaults();
    c.addr = "127.0.0.1:0".parse().unwrap();
    c.database_url = format!("sqlite://{}", db.display());
    c
}

impl TestServer {
    /// A server with default configuration changed by `configure`.
    pub async fn start(configure: impl FnOnce(&mut Config)) -> TestServer {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("data").join("skyplan.db");
        let mut s = TestServer::start_on(&db, configure).await;
        s._dir = Some(dir);
        s
    }

    /// A server on the database file `db` (which may already exist).
    pub async fn start_on(db: &Path, configure: impl FnOnce(&mut Config)) -> TestServer {
        let mut c = config(db);
        configure(&mut c);
        let (addr, handle) = spawn(c).await.expect("server starts");
        TestServer {
            addr,
            client: reqwest::Client::new(),
            handle: Some(handle),
            db_path: db.to_path_buf(),
            _dir: None,
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://{}{}", self.addr, path)
    }

    pub fn request(
        &self,
        method: Method,
        path: &str,
        key: Option<&str>,
    ) -> reqwest::RequestBuilder {
        let mut rb = self.client.request(method, self.url(path));
        if let Some(k) = key {
            rb = rb.bearer_auth(k);
        }
        rb
    }

    pub async fn get(&self, path: &str) -> Response {
        self.request(Method::GET, path, None).send().await.unwrap()
    }

    pub async fn post_json(&self, path: &str, body: &Value) -> Response {
        self.request(Method::POST, path, None)
            .json(body)
            .send()
            .await
            .unwrap()
    }

    /// POSTs raw bytes as `application/json`.
    pub async fn post_raw(&self, path: &str, body: impl Into<reqwest::Body>) -> Response {
        self.request(Method::POST, path, None)
            .header("content-type", "application/json")
            .body(body)
            .send()
            .await
            .unwrap()
    }

    /// Uploads `map` and returns the map id (201 or 200 expected).
    pub async fn upload(&self, map: &Value, key: Option<&str>) -> String {
        let res = self
            .request(Method::POST, "/maps", key)
            .json(map)
            .send()
            .await
            .unwrap();
        let status = res.status();
        let body: Value = res.json().await.unwrap();
        assert!(
            status == StatusCode::CREATED || status == StatusCode::OK,
            "{status}: {body}"
        );
        body["id"].as_str().unwrap().to_string()
    }

    pub async fn stop(mut self) {
        if let Some(h) = self.handle.take() {
            h.shutdown().await.expect("clean shutdown");
        }
    }
}

/// Asserts `res` is an RFC 9457 problem with `status` and problem `code`;
/// returns the body.
pub async fn assert_problem(res: Response, status: u16, code: &str) -> Value {
    let got = res.status().as_u16();
    let ct = res
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    assert!(
        res.headers().contains_key("x-request-id"),
        "no x-request-id"
    );
    let text = res.text().await.unwrap();
    assert_eq!(got, status, "status; body {text}");
    assert_eq!(ct, "application/problem+json", "content type; body {text}");
    let body: Value = serde_json::from_str(&text).expect("problem body is JSON");
    assert_eq!(body["status"], json!(status), "{body}");
    assert_eq!(body["code"], json!(code), "{body}");
    assert_eq!(
        body["type"],
        json!(format!("https://skyplan.dev/problems/{code}")),
        "{body}"
    );
    assert!(
        body["title"].as_str().is_some_and(|t| !t.is_empty()),
        "{body}"
    );
    assert!(
        body["detail"].as_str().is_some_and(|t| !t.is_empty()),
        "{body}"
    );
    body
}

/// A 20 × 20 map (resolution 1) with a square block and a circle, start
/// (0.5, 0.5) and goal (19.5, 19.5) both free and reachable.
pub fn small_map() -> Value {
    json!({
        "name": "small",
        "bounds": {"min": [0.0, 0.0], "max": [20.0, 20.0]},
        "resolution": 1.0,
        "obstacles": [
            {"type": "polygon", "vertices": [[5.0, 5.0], [12.0, 5.0], [12.0, 9.0], [5.0, 9.0]]},
            {"type": "circle", "center": [15.0, 14.0], "radius": 2.0}
        ]
    })
}

/// A `side × side` map (resolution 1) whose top-right corner region is
/// walled off by a closed square ring: the goal (side − 2.5, side − 2.5) is
/// free but unreachable from the bottom-left corner.
pub fn walled_goal_map(side: f64) -> Value {
    let (a, b) = (side - 8.0, side - 0.0);
    let (c, d) = (side - 7.0, side - 1.0);
    json!({
        "name": format!("walled {side}"),
        "bounds": {"min": [0.0, 0.0], "max": [side, side]},
        "resolution": 1.0,
        "obstacles": [
            // A thick frame: four rectangles around the goal pocket.
            {"type": "polygon", "vertices": [[a, a], [b, a], [b, c], [a, c]]},
            {"type": "polygon", "vertices": [[a, d], [b, d], [b, b], [a, b]]},
            {"type": "polygon", "vertices": [[a, c], [c, c], [c, d], [a, d]]},
            {"type": "polygon", "vertices": [[d, c], [b, c], [b, d], [d, d]]}
        ]
    })
}

/// The paper scenario map (`examples/paper/map.json`).
pub fn paper_map() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/paper/map.json");
    let text = std::fs::read_to_string(path).expect("examples/paper/map.json exists");
    serde_json::from_str(&text).expect("examples/paper/map.json is JSON")
}

/// Sends raw bytes to the server and returns everything it answers (the
/// request should say `connection: close`).
pub async fn raw_http(addr: SocketAddr, request: &[u8]) -> String {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    // The server may answer (and close) before reading the whole body.
    let _ = stream.write_all(request).await;
    let mut out = Vec::new();
    let _ = stream.read_to_end(&mut out).await;
    String::from_utf8_lossy(&out).into_owned()
}
