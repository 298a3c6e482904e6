//! Every refused-frame case of `/plan/local` gets an error frame and the
//! session goes on; only the unrecoverable ones close it, with a code.
//! Also: idle timeout, keepalive, the session limit, and access control.

mod ws_support;

use futures::SinkExt;
use serde_json::{json, Value};
use tokio_tungstenite::tungstenite::Message;
use ws_support::*;

fn start_frame(map_id: &str) -> Value {
    json!({"type": "start", "map_id": map_id, "start": {"x": 2.5, "y": 2.5}, "goal": [17.5, 17.5]})
}

fn tick(seq: u64) -> Value {
    json!({"type": "tick", "seq": seq, "pose": {"x": 2.5, "y": 2.5, "theta": 0.0}, "velocity": {"v": 0, "omega": 0}})
}

async fn expect_error(ws: &mut Ws, code: &str) -> Value {
    let f = recv(ws).await;
    assert_eq!(f["type"], "error", "{f}");
    assert_eq!(f["code"], code, "{f}");
    assert!(!f["message"].as_str().unwrap().is_empty());
    f
}

async fn open_map(server: &Server) -> String {
    server
        .upload(&circle_map("errors", 20.0, &[(10.0, 10.0, 2.0)]), None)
        .await
}

#[tokio::test]
async fn every_bad_frame_gets_an_error_frame_and_the_session_goes_on() {
    let server = Server::start(|c| c.local.ws_max_frame_bytes = 4096).await;
    let id = open_map(&server).await;
    let mut ws = server.connect(None).await.unwrap();

    // Before start.
    send(&mut ws, tick(1)).await;
    expect_error(&mut ws, "not_started").await;
    send(&mut ws, json!({"type": "replan"})).await;
    expect_error(&mut ws, "not_started").await;
    // Not JSON, not an object, no type, unknown type, binary.
    send_text(&mut ws, r#"{"type": "tick", "seq": "#).await;
    expect_error(&mut ws, "malformed_json").await;
    send_text(&mut ws, "[1, 2, 3]").await;
    expect_error(&mut ws, "invalid_frame").await;
    send(&mut ws, json!({"seq": 1})).await;
    let f = expect_error(&mut ws, "invalid_frame").await;
    assert_eq!(f["field"], "type");
    send(&mut ws, json!({"type": "land"})).await;
    expect_error(&mut ws, "unknown_type").await;
    ws.send(Message::Binary(vec![1u8, 2, 3].into()))
        .await
        .unwrap();
    expect_error(&mut ws, "binary_frame").await;
    // Over the soft size limit: refused, session alive.
    let big = format!(r#"{{"type":"stop","pad":"{}"}}"#, "x".repeat(5000));
    send_text(&mut ws, &big).await;
    expect_error(&mut ws, "frame_too_large").await;
    // Start errors: unknown map, bad parameters, unplannable endpoints.
    send(&mut ws, start_frame("0123456789abcdef0123456789abcdef")).await;
    let f = expect_error(&mut ws, "map_not_found").await;
    assert_eq!(f["field"], "map_id");
    send(&mut ws, start_frame("../etc/passwd")).await;
    expect_error(&mut ws, "map_not_found").await;
    let mut bad = start_frame(&id);
    bad["params"] = json!({"dt": -1});
    let f = expect_error_after(&mut ws, bad, "invalid_parameter").await;
    assert_eq!(f["field"], "params.dt");
    let mut bad = start_frame(&id);
    bad["vehicle"] = json!({"v_max": 0});
    let f = expect_error_after(&mut ws, bad, "invalid_parameter").await;
    assert_eq!(f["field"], "vehicle.v_max");
    let mut bad = start_frame(&id);
    bad["goal"] = json!([10.0, 10.0]); // inside the known obstacle
    let f = expect_error_after(&mut ws, bad, "blocked").await;
    assert_eq!(f["field"], "goal");
    let mut bad = start_frame(&id);
    bad["start"] = json!({"x": -5.0, "y": 2.5});
    let f = expect_error_after(&mut ws, bad, "out_of_bounds").await;
    assert_eq!(f["field"], "start");
    let mut bad = start_frame(&id);
    bad["global_path"] = json!([[2.5, 2.5]]);
    let f = expect_error_after(&mut ws, bad, "invalid_parameter").await;
    assert_eq!(f["field"], "global_path");
    send_text(
        &mut ws,
        r#"{"type":"start","map_id":"x","start":{"x":1e999,"y":0},"goal":[1,1]}"#,
    )
    .await;
    expect_error(&mut ws, "non_finite").await;

    // A good start after all that.
    send(&mut ws, start_frame(&id)).await;
    let ready = recv(&mut ws).await;
    assert_eq!(ready["type"], "ready", "{ready}");
    assert_eq!(ready["dt"], 1.0);

    send(&mut ws, tick(5)).await;
    assert_eq!(recv(&mut ws).await["type"], "command");
    // Non-increasing seq.
    for seq in [5, 4] {
        send(&mut ws, tick(seq)).await;
        let f = expect_error(&mut ws, "seq_not_increasing").await;
        assert_eq!(f["field"], "seq");
    }
    // Non-finite and invalid numbers inside a tick.
    send_text(
        &mut ws,
        r#"{"type":"tick","seq":6,"pose":{"x":2.5,"y":2.5},"velocity":{"v":-1e500,"omega":0}}"#,
    )
    .await;
    expect_error(&mut ws, "non_finite").await;
    let mut t = tick(6);
    t["detections"] = json!([{"kind": "circle", "x": 3, "y": 3}]);
    let f = expect_error_after(&mut ws, t, "invalid_parameter").await;
    assert_eq!(f["field"], "detections[0].radius");
    let mut t = tick(6);
    t["detections"] = json!([{"kind": "point", "x": 3, "y": 3, "frame": "sensor"}]);
    let f = expect_error_after(&mut ws, t, "invalid_frame").await;
    assert_eq!(f["field"], "detections[0].frame");
    let mut t = tick(6);
    t["pose"]["z"] = json!(1.0);
    let f = expect_error_after(&mut ws, t, "invalid_frame").await;
    assert_eq!(f["field"], "pose.z");
    // The refused ticks did not consume seq 6.
    send(&mut ws, tick(6)).await;
    let c = recv(&mut ws).await;
    assert_eq!(
        (c["type"].as_str(), c["seq"].as_u64()),
        (Some("command"), Some(6))
    );

    // Over the hard limit (16× the soft one): unrecoverable, closed with 1009.
    let huge = "x".repeat(16 * 4096 + 10);
    send_text(&mut ws, &huge).await;
    let (code, reason) = recv_close(&mut ws).await;
    assert_eq!(code, 1009, "{reason}");
    server.stop().await;
}

async fn expect_error_after(ws: &mut Ws, frame: Value, code: &str) -> Value {
    send(ws, frame).await;
    expect_error(ws, code).await
}

#[tokio::test]
async fn too_many_refused_frames_in_a_row_close_the_session_with_1008() {
    let server = Server::start(|c| c.local.ws_max_consecutive_errors = 3).await;
    let id = open_map(&server).await;
    let mut ws = server.connect(None).await.unwrap();
    for _ in 0..2 {
        send_text(&mut ws, "nope").await;
        expect_error(&mut ws, "malformed_json").await;
    }
    // An accepted frame resets the count.
    send(&mut ws, start_frame(&id)).await;
    assert_eq!(recv(&mut ws).await["type"], "ready");
    for _ in 0..2 {
        send_text(&mut ws, "nope").await;
        expect_error(&mut ws, "malformed_json").await;
    }
    send(&mut ws, tick(1)).await;
    assert_eq!(recv(&mut ws).await["type"], "command");
    for _ in 0..3 {
        send(&mut ws, tick(1)).await; // seq not increasing
        expect_error(&mut ws, "seq_not_increasing").await;
    }
    let (code, reason) = recv_close(&mut ws).await;
    assert_eq!(code, 1008, "{reason}");
    server.stop().await;
}

#[tokio::test]
async fn stop_closes_cleanly_with_1000() {
    let server = Server::start(|_| {}).await;
    let id = open_map(&server).await;
    let mut ws = server.connect(None).await.unwrap();
    send(&mut ws, start_frame(&id)).await;
    assert_eq!(recv(&mut ws).await["type"], "ready");
    send(&mut ws, json!({"type": "stop"})).await;
    assert_eq!(recv_close(&mut ws).await.0, 1000);
    // Stop before start is fine too.
    let mut ws = server.connect(None).await.unwrap();
    send(&mut ws, json!({"type": "stop"})).await;
    assert_eq!(recv_close(&mut ws).await.0, 1000);
    server.stop().await;
}

#[tokio::test]
async fn an_idle_session_is_closed_with_1001_after_the_configured_timeout() {
    let server = Server::start(|c| c.local.ws_idle_timeout_ms = 300).await;
    let id = open_map(&server).await;
    let mut ws = server.connect(None).await.unwrap();
    send(&mut ws, start_frame(&id)).await;
    assert_eq!(recv(&mut ws).await["type"], "ready");
    let (code, reason) = recv_close(&mut ws).await;
    assert_eq!(code, 1001);
    assert_eq!(reason, "idle timeout");
    server.stop().await;
}

#[tokio::test]
async fn keepalive_pings_keep_an_answering_client_and_drop_a_silent_one() {
    let server = Server::start(|c| {
        c.local.ws_ping_interval_ms = 50;
        c.local.ws_idle_timeout_ms = 60_000;
    })
    .await;
    let id = open_map(&server).await;
    // A client that keeps reading answers the pings (tungstenite replies).
    let mut ws = server.connect(None).await.unwrap();
    send(&mut ws, start_frame(&id)).await;
    assert_eq!(recv(&mut ws).await["type"], "ready");
    let mut pings = 0;
    let until = tokio::time::Instant::now() + std::time::Duration::from_millis(400);
    while let Ok(Some(Ok(m))) =
        tokio::time::timeout_at(until, futures::StreamExt::next(&mut ws)).await
    {
        if matches!(m, Message::Ping(_)) {
            pings += 1;
        }
    }
    assert!(pings >= 2, "saw {pings} pings");
    send(&mut ws, tick(1)).await;
    assert_eq!(recv(&mut ws).await["type"], "command");
    // A client that never reads never answers: closed for the missing pong.
    let mut silent = server.connect(None).await.unwrap();
    tokio::time::sleep(std::time::Duration::from_millis(400)).await;
    let (code, reason) = recv_close(&mut silent).await;
    assert_eq!(code, 1001);
    assert!(reason.contains("pong"), "{reason}");
    server.stop().await;
}

#[tokio::test]
async fn sessions_past_the_limit_get_503_before_the_upgrade() {
    let server = Server::start(|c| c.local.ws_max_sessions = 2).await;
    let a = server.connect(None).await.unwrap();
    let _b = server.connect(None).await.unwrap();
    match server.connect(None).await {
        Err(tokio_tungstenite::tungstenite::Error::Http(res)) => {
            assert_eq!(res.status(), 503);
            assert!(res.headers().contains_key("retry-after"));
            assert_eq!(res.headers()["content-type"], "application/problem+json");
        }
        other => panic!("expected 503, got {:?}", other.map(|_| ())),
    }
    // Closing one frees its slot.
    drop(a);
    let mut ok = false;
    for _ in 0..50 {
        if server.connect(None).await.is_ok() {
            ok = true;
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    assert!(ok, "the slot of a closed session was not freed");
    server.stop().await;
}

#[tokio::test]
async fn access_control_applies_and_other_keys_maps_are_not_found() {
    let server = Server::start(|c| c.api_keys = Some("key-a,key-b".into())).await;
    let id = server
        .upload(
            &circle_map("mine", 20.0, &[(10.0, 10.0, 2.0)]),
            Some("key-a"),
        )
        .await;
    match server.connect(None).await {
        Err(tokio_tungstenite::tungstenite::Error::Http(res)) => assert_eq!(res.status(), 401),
        other => panic!("expected 401, got {:?}", other.map(|_| ())),
    }
    match server.connect(Some("wrong")).await {
        Err(tokio_tungstenite::tungstenite::Error::Http(res)) => assert_eq!(res.status(), 401),
        other => panic!("expected 401, got {:?}", other.map(|_| ())),
    }
    let mut b = server.connect(Some("key-b")).await.unwrap();
    send(&mut b, start_frame(&id)).await;
    expect_error(&mut b, "map_not_found").await;
    let mut a = server.connect(Some("key-a")).await.unwrap();
    send(&mut a, start_frame(&id)).await;
    assert_eq!(recv(&mut a).await["type"], "ready");
    server.stop().await;
}
