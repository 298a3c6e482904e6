//! Load tool for `/plan/local`: opens N WebSocket sessions against a running
//! server on loopback, each ticking at `--hz` with a client vehicle that
//! integrates the commands it receives (unicycle, eq. 7), and reports the
//! command latency (tick sent → command received) p50 / p99 / max.
//! With `--search` it looks for the largest N whose p99 stays under
//! `--p99-ms` (default 20), up to `--sessions`.
//!
//! ```text
//! cargo run --release -- serve --addr 127.0.0.1:8080 &
//! cargo run --release --example ws_load -- --sessions 500 --hz 10 --seconds 10 --search
//! ```
//!
//! Bounded: at most 4000 sessions, 120 s per run, 12 runs per search; it
//! refuses any address that is not loopback.

use futures::{SinkExt, StreamExt};
use serde_json::{json, Value};
use skyplan_core::detection::{Pose, Velocity};
use skyplan_core::dwa::unicycle;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::Mutex;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;

const MAX_SESSIONS: usize = 4000;
const MAX_SECONDS: u64 = 120;
const MAX_RUNS: usize = 12;

#[derive(Debug, Clone)]
struct Args {
    addr: SocketAddr,
    sessions: usize,
    hz: f64,
    seconds: u64,
    search: bool,
    p99_ms: f64,
    key: Option<String>,
    map: Option<String>,
}

fn usage() -> ! {
    eprintln!(
        "usage: ws_load [--addr 127.0.0.1:8080] [--sessions N] [--hz 10] [--seconds S] \
         [--search] [--p99-ms 20] [--key API_KEY] [--map FILE.json]"
    );
    std::process::exit(2)
}

fn parse_args() -> Args {
    let mut a = Args {
        addr: "127.0.0.1:8080".parse().unwrap(),
        sessions: 100,
        hz: 10.0,
        seconds: 10,
        search: false,
        p99_ms: 20.0,
        key: std::env::var("SKYPLAN_API_KEY").ok(),
        map: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut val = || it.next().unwrap_or_else(|| usage());
        match flag.as_str() {
            "--addr" => a.addr = val().parse().unwrap_or_else(|_| usage()),
            "--sessions" => a.sessions = val().parse().unwrap_or_else(|_| usage()),
            "--hz" => a.hz = val().parse().unwrap_or_else(|_| usage()),
            "--seconds" => a.seconds = val().parse().unwrap_or_else(|_| usage()),
            "--p99-ms" => a.p99_ms = val().parse().unwrap_or_else(|_| usage()),
            "--key" => a.key = Some(val()),
            "--map" => a.map = Some(val()),
            "--search" => a.search = true,
            _ => usage(),
        }
    }
    if !a.addr.ip().is_loopback() {
        eprintln!(
            "ws_load: {} is not a loopback address; this tool only loads a local server",
            a.addr
        );
        std::process::exit(2);
    }
    if a.sessions == 0 || a.sessions > MAX_SESSIONS {
        eprintln!("ws_load: --sessions must be 1..={MAX_SESSIONS}");
        std::process::exit(2);
    }
    if a.seconds == 0 || a.seconds > MAX_SECONDS {
        eprintln!("ws_load: --seconds must be 1..={MAX_SECONDS}");
        std::process::exit(2);
    }
    if !(a.hz > 0.0 && a.hz <= 100.0) {
        eprintln!("ws_load: --hz must be in (0, 100]");
        std::process::exit(2);
    }
    a
}

/// The map to fly: `--map`, else the paper's map if present, else a 50×50
/// map with a few circles.
fn map_body(args: &Args) -> Value {
    let path = args
        .map
        .clone()
        .unwrap_or_else(|| "examples/paper/map.json".to_string());
    if let Ok(text) = std::fs::read_to_string(&path) {
        if let Ok(v) = serde_json::from_str::<Value>(&text) {
            return v;
        }
    }
    if args.map.is_some() {
        eprintln!("ws_load: cannot read the map {path}");
        std::process::exit(2);
    }
    let circles: Vec<Value> = [
        (12.0, 30.0, 3.0),
        (25.0, 20.0, 4.0),
        (38.0, 35.0, 3.0),
        (30.0, 8.0, 2.0),
    ]
    .iter()
    .map(|&(x, y, r)| json!({"type": "circle", "center": [x, y], "radius": r}))
    .collect();
    json!({"name": "ws-load", "bounds": {"min": [0, 0], "max": [50, 50]}, "resolution": 1.0, "obstacles": circles})
}

async fn upload(args: &Args, map: &Value) -> String {
    let mut req = reqwest::Client::new()
        .post(format!("http://{}/maps", args.addr))
        .json(map);
    if let Some(k) = &args.key {
        req = req.bearer_auth(k);
    }
    let res = req.send().await.unwrap_or_else(|e| {
        eprintln!("ws_load: cannot reach the server at {}: {e}", args.addr);
        std::process::exit(1)
    });
    let status = res.status();
    let body: Value = res.json().await.unwrap_or(Value::Null);
    if !status.is_success() {
        eprintln!("ws_load: map upload failed: {status} {body}");
        std::process::exit(1);
    }
    body["id"].as_str().unwrap_or_default().to_string()
}

/// The fields of a `command` the client vehicle uses.
#[derive(serde::Deserialize)]
struct Reply {
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    v: f64,
    #[serde(default)]
    omega: f64,
    #[serde(default)]
    status: String,
    #[serde(default)]
    code: String,
}

impl Reply {
    /// What a session sends after a `command` when it replanned on its own:
    /// a new `ready`, or a `replan_failed` error. Not an answer to a tick.
    fn is_replan_notice(&self) -> bool {
        self.kind == "ready" || (self.kind == "error" && self.code == "replan_failed")
    }
}

#[derive(Default)]
struct Stats {
    latencies_us: Vec<u64>,
    errors: u64,
    failed_sessions: u64,
}

/// The radical inverse of `i` in base `b` (the Halton sequence).
fn radical(mut i: usize, b: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r
}

/// Start / goal candidates for session `k`, attempt `a`: Halton points
/// (bases 2, 3 for starts; 5, 7 for goals) 2 % in from the map edges.
/// Points too close to obstacles are refused by the server; the session
/// then tries the next candidate.
fn endpoints(k: usize, a: usize, bounds: ([f64; 2], [f64; 2])) -> (Pose, [f64; 2]) {
    let (min, max) = bounds;
    let at = |t: f64, d: usize| min[d] + (max[d] - min[d]) * (0.02 + 0.96 * t);
    let j = k * 64 + a + 1;
    (
        Pose::new(at(radical(j, 2), 0), at(radical(j, 3), 1), 0.0),
        [at(radical(j, 5), 0), at(radical(j, 7), 1)],
    )
}

/// Sends `start` frames until one is answered by `ready` (at most 64
/// candidates); returns the start pose and `dt`.
async fn open_session(
    ws: &mut tokio_tungstenite::WebSocketStream<
        tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>,
    >,
    map_id: &str,
    bounds: ([f64; 2], [f64; 2]),
    k: usize,
) -> Option<(Pose, f64)> {
    for a in 0..64 {
        let (pose, goal) = endpoints(k, a, bounds);
        let start = json!({"type": "start", "map_id": map_id,
            "start": {"x": pose.x, "y": pose.y, "theta": pose.theta}, "goal": goal});
        ws.send(Message::Text(start.to_string().into()))
            .await
            .ok()?;
        loop {
            match ws.next().await? {
                Ok(Message::Text(t)) => {
                    let v: Value = serde_json::from_str(t.as_str()).unwrap_or(Value::Null);
                    if v["type"] == "ready" {
                        return Some((pose, v["dt"].as_f64().unwrap_or(1.0)));
                    }
                    if a == 63 || std::env::var("WS_LOAD_DEBUG").is_ok() {
                        eprintln!("ws_load: session {k}: no plannable start/goal: {v}");
                    }
                    break; // an error frame: try the next candidate
                }
                Ok(_) => continue,
                Err(_) => return None,
            }
        }
    }
    None
}

async fn session(
    args: Arc<Args>,
    map_id: String,
    bounds: ([f64; 2], [f64; 2]),
    k: usize,
    all_open: Arc<tokio::sync::Barrier>,
    stats: Arc<Mutex<Stats>>,
) {
    let mut req = format!("ws://{}/plan/local", args.addr)
        .into_client_request()
        .unwrap();
    if let Some(key) = &args.key {
        req.headers_mut()
            .insert("authorization", format!("Bearer {key}").parse().unwrap());
    }
    let conn = tokio_tungstenite::connect_async_with_config(
        req,
        // small read buffer: tungstenite zeroes all of it before every read
        Some(
            tokio_tungstenite::tungstenite::protocol::WebSocketConfig::default()
                .read_buffer_size(8 * 1024),
        ),
        true,
    )
    .await;
    let opened = match conn {
        Ok((mut ws, _)) => open_session(&mut ws, &map_id, bounds, k)
            .await
            .map(|o| (ws, o)),
        Err(e) => {
            eprintln!("ws_load: session {k}: cannot connect: {e}");
            None
        }
    };
    // Measure only once every session is open and planned, after a 1 s warm-up.
    all_open.wait().await;
    let Some((mut ws, (mut pose, dt))) = opened else {
        stats.lock().await.failed_sessions += 1;
        return;
    };
    let measure_from = Instant::now() + Duration::from_secs(1);
    let end = measure_from + Duration::from_secs(args.seconds);
    let period = Duration::from_secs_f64(1.0 / args.hz);
    // Spread the sessions' ticks over the period.
    let offset = period.mul_f64((k as f64 * 0.618_033_988_75).fract());
    let mut ticker = tokio::time::interval_at(tokio::time::Instant::now() + offset, period);
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut vel = Velocity::default();
    let mut local = Vec::with_capacity((args.seconds as f64 * args.hz) as usize + 8);
    let mut errors = 0;
    let mut seq = 0u64;
    while Instant::now() < end {
        ticker.tick().await;
        seq += 1;
        let tick = format!(
            r#"{{"type":"tick","seq":{seq},"pose":{{"x":{},"y":{},"theta":{}}},"velocity":{{"v":{},"omega":{}}},"detections":[]}}"#,
            pose.x, pose.y, pose.theta, vel.v, vel.omega
        );
        let sent = Instant::now();
        if ws.send(Message::Text(tick.into())).await.is_err() {
            errors += 1;
            break;
        }
        // The answer to this tick; replan notices left over from the last
        // one are skipped. Only the fields the vehicle needs are parsed (the
        // trajectory is skipped).
        let reply = loop {
            match ws.next().await {
                Some(Ok(Message::Text(t))) => match serde_json::from_str::<Reply>(t.as_str()) {
                    Ok(r) if r.is_replan_notice() => continue,
                    parsed => break Some(parsed),
                },
                Some(Ok(_)) => continue,
                _ => break None,
            }
        };
        let Some(parsed) = reply else {
            errors += 1;
            break;
        };
        let took = sent.elapsed();
        let Ok(v) = parsed else {
            errors += 1;
            continue;
        };
        if v.kind != "command" {
            errors += 1;
            continue;
        }
        if sent >= measure_from {
            local.push(took.as_micros() as u64);
        }
        vel = Velocity::new(v.v, v.omega);
        pose = unicycle(pose, vel, dt);
        if v.status == "arrived" {
            // Fly on: a new mission (its planning is not a measured tick).
            match open_session(&mut ws, &map_id, bounds, k + 7919).await {
                Some((p, _)) => pose = p,
                None => {
                    errors += 1;
                    break;
                }
            }
            vel = Velocity::default();
            seq = 0;
        }
    }
    let _ = ws.send(Message::Text(r#"{"type":"stop"}"#.into())).await;
    let _ = tokio::time::timeout(Duration::from_secs(2), ws.next()).await;
    let mut s = stats.lock().await;
    s.latencies_us.extend(local);
    s.errors += errors;
}

struct RunResult {
    n: usize,
    commands: usize,
    p50_ms: f64,
    p99_ms: f64,
    max_ms: f64,
    errors: u64,
    failed: u64,
}

fn quantile(sorted: &[u64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i] as f64 / 1000.0
}

async fn run(args: Arc<Args>, map_id: &str, bounds: ([f64; 2], [f64; 2]), n: usize) -> RunResult {
    let stats = Arc::new(Mutex::new(Stats::default()));
    // Open the sessions (ramp); they measure together once all are open.
    let all_open = Arc::new(tokio::sync::Barrier::new(n));
    let mut tasks = Vec::with_capacity(n);
    for k in 0..n {
        tasks.push(tokio::spawn(session(
            args.clone(),
            map_id.to_string(),
            bounds,
            k,
            all_open.clone(),
            stats.clone(),
        )));
        if k % 25 == 24 {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
    for t in tasks {
        let _ = t.await;
    }
    let mut s = stats.lock().await;
    s.latencies_us.sort_unstable();
    RunResult {
        n,
        commands: s.latencies_us.len(),
        p50_ms: quantile(&s.latencies_us, 0.5),
        p99_ms: quantile(&s.latencies_us, 0.99),
        max_ms: s
            .latencies_us
            .last()
            .map_or(f64::NAN, |&m| m as f64 / 1000.0),
        errors: s.errors,
        failed: s.failed_sessions,
    }
}

fn report(r: &RunResult) {
    println!(
        "sessions {:>5}  commands {:>7}  p50 {:>7.2} ms  p99 {:>7.2} ms  max {:>8.2} ms  errors {}  failed sessions {}",
        r.n, r.commands, r.p50_ms, r.p99_ms, r.max_ms, r.errors, r.failed
    );
}

fn ok(r: &RunResult, p99: f64) -> bool {
    r.p99_ms < p99 && r.errors == 0 && r.failed == 0 && r.commands > 0
}

#[tokio::main]
async fn main() {
    let args = Arc::new(parse_args());
    let map = map_body(&args);
    let b = &map["bounds"];
    let bounds = (
        [
            b["min"][0].as_f64().unwrap_or(0.0),
            b["min"][1].as_f64().unwrap_or(0.0),
        ],
        [
            b["max"][0].as_f64().unwrap_or(50.0),
            b["max"][1].as_f64().unwrap_or(50.0),
        ],
    );
    let map_id = upload(&args, &map).await;
    println!(
        "ws_load: {} at {} Hz for {} s per run, map {} ({:?}..{:?})",
        args.addr, args.hz, args.seconds, map_id, bounds.0, bounds.1
    );
    if !args.search {
        report(&run(args.clone(), &map_id, bounds, args.sessions).await);
        return;
    }
    // Double up to the limit, then bisect between the last good and first bad.
    let mut good = 0usize;
    let mut bad = args.sessions + 1;
    let mut n = 50.min(args.sessions);
    let mut runs = 0;
    while runs < MAX_RUNS && good + 1 < bad && n > good && n < bad {
        let r = run(args.clone(), &map_id, bounds, n).await;
        report(&r);
        runs += 1;
        if ok(&r, args.p99_ms) {
            good = n;
        } else {
            bad = n;
        }
        n = if bad > args.sessions {
            (good * 2).min(args.sessions)
        } else {
            (good + bad) / 2
        };
        if bad <= args.sessions && bad - good <= (good / 20).max(10) {
            break;
        }
        if good == args.sessions {
            break;
        }
    }
    println!(
        "largest N with p99 < {} ms: {}{}",
        args.p99_ms,
        good,
        if good == args.sessions {
            " (the --sessions cap)"
        } else {
            ""
        }
    );
}
