//! Whole `/plan/local` sessions over a real socket: a client vehicle flies
//! the commands it receives around an unknown obstacle placed on the global
//! path, on a test map and on the paper's map.

mod ws_support;

use serde_json::{json, Value};
use skyplan_core::detection::Pose;
use ws_support::*;

const MAX_TICKS: usize = 6000;

async fn start(ws: &mut Ws, map_id: &str, start: Pose, goal: [f64; 2], extra: Value) -> Value {
    let mut frame = json!({
        "type": "start", "map_id": map_id,
        "start": {"x": start.x, "y": start.y, "theta": start.theta},
        "goal": goal,
    });
    for (k, v) in extra.as_object().unwrap() {
        frame[k] = v.clone();
    }
    send(ws, frame).await;
    recv(ws).await
}

/// Flies start → goal with one unknown obstacle of radius `r` in the middle
/// of the global path; returns the flight and the ready frame.
async fn fly_around_hidden_obstacle(
    server: &Server,
    map_id: &str,
    s: Pose,
    goal: [f64; 2],
    r: f64,
) -> (Flown, Value, Hidden) {
    let mut ws = server.connect(None).await.unwrap();
    let ready = start(&mut ws, map_id, s, goal, json!({})).await;
    assert_eq!(ready["type"], "ready", "{ready}");
    let dt = ready["dt"].as_f64().unwrap();
    let path = path_of(&ready["global_path"]);
    let [hx, hy] = along(&path, 0.5);
    let hidden = Hidden { x: hx, y: hy, r };
    let flown = fly(&mut ws, s, dt, &[hidden], 3.0, MAX_TICKS).await;
    send(&mut ws, json!({"type": "stop"})).await;
    let (code, _) = recv_close(&mut ws).await;
    assert_eq!(code, 1000);
    (flown, ready, hidden)
}

#[tokio::test]
async fn a_client_flies_around_an_unknown_obstacle_on_the_global_path_and_arrives() {
    let server = Server::start(|_| {}).await;
    let map = circle_map("ws-test", 30.0, &[(10.0, 18.0, 2.0), (20.0, 9.0, 2.5)]);
    let id = server.upload(&map, None).await;
    let s = Pose::new(2.5, 2.5, 0.0);
    let goal = [27.5, 27.5];
    let (flown, ready, hidden) = fly_around_hidden_obstacle(&server, &id, s, goal, 0.6).await;
    assert!(ready["key_nodes"].as_array().unwrap().len() >= 2);
    assert!(
        flown.arrived,
        "did not arrive in {} ticks; last pose {:?}",
        flown.ticks,
        flown.poses.last()
    );
    let last = flown.poses.last().unwrap();
    assert!(((last.x - goal[0]).powi(2) + (last.y - goal[1]).powi(2)).sqrt() <= 0.3 + 1e-9);
    // Vehicle radius 0.2 (default): the envelope never touched the obstacle.
    assert!(
        flown.min_hidden_clearance > 0.2,
        "came within {} of the unknown obstacle at {hidden:?}",
        flown.min_hidden_clearance
    );
    // Known obstacles too.
    for p in &flown.poses {
        for (cx, cy, r) in [(10.0, 18.0, 2.0), (20.0, 9.0, 2.5)] {
            let d = ((p.x - cx).powi(2) + (p.y - cy).powi(2)).sqrt() - r;
            assert!(
                d > 0.2,
                "pose {p:?} within {d} of the known obstacle at ({cx}, {cy})"
            );
        }
    }
    // Every command respects the default limits.
    for c in &flown.commands {
        let v = c["v"].as_f64().unwrap();
        let w = c["omega"].as_f64().unwrap();
        assert!((0.0..=0.04 + 1e-12).contains(&v), "{c}");
        assert!(w.abs() <= 0.35 + 1e-12, "{c}");
        assert!(!c["trajectory"].as_array().unwrap().is_empty());
    }
    server.stop().await;
}
