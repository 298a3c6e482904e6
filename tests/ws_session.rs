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

#[tokio::test]
async fn on_the_paper_map_a_client_avoids_an_unknown_obstacle_and_arrives() {
    let server = Server::start(|_| {}).await;
    let id = server.upload(&paper_map(), None).await;
    // The paper's scenario (section 6.1): (0.5, 0.5) → (49.5, 49.5).
    let s = Pose::new(0.5, 0.5, std::f64::consts::FRAC_PI_4);
    let goal = [49.5, 49.5];
    let (flown, ready, hidden) = fly_around_hidden_obstacle(&server, &id, s, goal, 0.6).await;
    assert!(
        ready["key_nodes"].as_array().unwrap().len() >= 3,
        "the paper path turns: {ready}"
    );
    assert!(
        flown.arrived,
        "did not arrive in {} ticks; last pose {:?}",
        flown.ticks,
        flown.poses.last()
    );
    assert!(
        flown.min_hidden_clearance > 0.2,
        "came within {} of the unknown obstacle at {hidden:?}",
        flown.min_hidden_clearance
    );
    // The subgoal index only moves forward, through every key node.
    let subgoals: Vec<u64> = flown
        .commands
        .iter()
        .map(|c| c["subgoal_index"].as_u64().unwrap())
        .collect();
    assert!(subgoals.windows(2).all(|w| w[0] <= w[1]) || !flown.replans.is_empty());
    assert_eq!(
        *subgoals.last().unwrap() as usize + 1,
        flown.replans.last().unwrap_or(&ready)["key_nodes"]
            .as_array()
            .unwrap()
            .len()
    );
    server.stop().await;
}

#[tokio::test]
async fn a_given_global_path_is_followed_and_replan_goes_around_what_was_seen() {
    let server = Server::start(|_| {}).await;
    let id = server.upload(&circle_map("open", 30.0, &[]), None).await;
    let mut ws = server.connect(None).await.unwrap();
    let s = Pose::new(3.0, 15.0, 0.0);
    let ready = start(
        &mut ws,
        &id,
        s,
        [27.0, 15.0],
        json!({"global_path": [[3.0, 15.0], [15.0, 15.0], [27.0, 15.0]]}),
    )
    .await;
    assert_eq!(ready["type"], "ready", "{ready}");
    // Collinear points are not key nodes.
    assert_eq!(ready["key_nodes"], json!([[3.0, 15.0], [27.0, 15.0]]));
    let hidden = Hidden {
        x: 10.0,
        y: 15.0,
        r: 1.0,
    };
    // Fly until the obstacle has been seen (within the sensor range of 3).
    let part = fly(&mut ws, s, 1.0, &[hidden], 3.0, 150).await;
    assert!(!part.arrived);
    send(&mut ws, json!({"type": "replan"})).await;
    let again = recv(&mut ws).await;
    assert_eq!(again["type"], "ready", "{again}");
    assert_eq!(again["session_id"], ready["session_id"]);
    let path = path_of(&again["global_path"]);
    // The new path starts at the last pose and keeps clear of the seen obstacle.
    let last = part.poses[part.poses.len() - 2]; // the pose of the last tick sent
    assert!(
        (path[0][0] - last.x).abs() < 1.0 && (path[0][1] - last.y).abs() < 1.0,
        "{path:?} from {last:?}"
    );
    for k in 0..=200 {
        let [x, y] = along(&path, k as f64 / 200.0);
        let d = ((x - hidden.x).powi(2) + (y - hidden.y).powi(2)).sqrt() - hidden.r;
        assert!(
            d > 0.0,
            "the replanned path crosses the obstacle at ({x}, {y})"
        );
    }
    send(&mut ws, json!({"type": "stop"})).await;
    assert_eq!(recv_close(&mut ws).await.0, 1000);
    server.stop().await;
}

#[tokio::test]
async fn a_failed_automatic_replan_is_announced_and_the_session_goes_on() {
    let server = Server::start(|_| {}).await;
    let id = server.upload(&circle_map("open", 12.0, &[]), None).await;
    let mut ws = server.connect(None).await.unwrap();
    let s = Pose::new(1.5, 6.0, 0.0);
    let goal = [10.0, 6.0];
    let ready = start(
        &mut ws,
        &id,
        s,
        goal,
        json!({"params": {"replan_after": 5.0}}),
    )
    .await;
    assert_eq!(ready["type"], "ready", "{ready}");
    let dt = ready["dt"].as_f64().unwrap();
    // An unknown obstacle covering the goal: the way stays blocked and no
    // replan can reach the goal.
    let hidden = Hidden {
        x: goal[0],
        y: goal[1],
        r: 1.5,
    };
    let flown = fly(&mut ws, s, dt, &[hidden], 3.0, 600).await;
    assert!(!flown.arrived);
    assert!(flown.replans.is_empty(), "{:?}", flown.replans);
    let failure = flown
        .replan_failures
        .first()
        .expect("the blocked session announced its failed replan");
    assert!(failure["field"].is_null(), "{failure}");
    let message = failure["message"].as_str().unwrap();
    assert!(
        message.starts_with("automatic replan failed ("),
        "{message}"
    );
    assert!(
        message.ends_with("still following the previous path"),
        "{message}"
    );
    // Operators see them in /metrics (the last tick's failure, if any, is
    // counted but was not read by the client).
    let counted = counter(
        &server,
        r#"skyplan_ws_replans_total{trigger="automatic",outcome="blocked"}"#,
    )
    .await;
    let announced = flown.replan_failures.len() as u64;
    assert!(
        counted == announced || counted == announced + 1,
        "{counted} vs {announced}"
    );
    assert_eq!(counter(&server, "skyplan_ws_sessions_open").await, 1);
    assert_eq!(
        counter(&server, "skyplan_ws_sessions_opened_total").await,
        1
    );
    // The session is alive and still answers.
    send(&mut ws, json!({"type": "stop"})).await;
    assert_eq!(recv_close(&mut ws).await.0, 1000);
    server.stop().await;
}

/// Reports one obstacle at tick 1, then hovers unseeing for `quiet` ticks,
/// then asks for a replan; returns the replanned path.
async fn replan_after_losing_sight(
    server: &Server,
    id: &str,
    memory_decay: Option<f64>,
    quiet: u64,
) -> Vec<[f64; 2]> {
    let mut ws = server.connect(None).await.unwrap();
    let s = Pose::new(3.0, 15.0, 0.0);
    let ready = start(
        &mut ws,
        id,
        s,
        [27.0, 15.0],
        json!({"global_path": [[3.0, 15.0], [27.0, 15.0]], "params": {"memory_decay": memory_decay}}),
    )
    .await;
    assert_eq!(ready["type"], "ready", "{ready}");
    for seq in 1..=1 + quiet {
        let detections = if seq == 1 {
            json!([{"kind": "circle", "x": 10.0, "y": 15.0, "radius": 1.0}])
        } else {
            json!([])
        };
        send(&mut ws, json!({"type": "tick", "seq": seq, "pose": {"x": 3.0, "y": 15.0, "theta": 0.0}, "detections": detections})).await;
        assert_eq!(recv(&mut ws).await["type"], "command");
    }
    send(&mut ws, json!({"type": "replan"})).await;
    let again = recv(&mut ws).await;
    assert_eq!(again["type"], "ready", "{again}");
    send(&mut ws, json!({"type": "stop"})).await;
    path_of(&again["global_path"])
}

#[tokio::test]
async fn an_obstacle_out_of_sight_is_remembered_until_the_configured_decay() {
    let server = Server::start(|_| {}).await;
    let id = server.upload(&circle_map("open", 30.0, &[]), None).await;
    let crosses = |path: &[[f64; 2]]| {
        (0..=400).any(|k| {
            let [x, y] = along(path, k as f64 / 400.0);
            ((x - 10.0).powi(2) + (y - 15.0).powi(2)).sqrt() < 1.0
        })
    };
    // Remembered forever (default) and within the decay: avoided.
    assert!(!crosses(
        &replan_after_losing_sight(&server, &id, None, 10).await
    ));
    assert!(!crosses(
        &replan_after_losing_sight(&server, &id, Some(20.0), 10).await
    ));
    // Unseen for longer than the decay: forgotten, the straight way is back.
    let forgot = replan_after_losing_sight(&server, &id, Some(3.0), 10).await;
    assert!(crosses(&forgot), "{forgot:?}");
    server.stop().await;
}

async fn counter(server: &Server, name: &str) -> u64 {
    let text = reqwest::get(server.url("/metrics"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{name} ")))
        .unwrap_or_else(|| panic!("no {name} in /metrics"))
        .trim()
        .parse()
        .unwrap()
}

#[tokio::test]
async fn sessions_take_the_processed_map_from_the_cache() {
    let server = Server::start(|_| {}).await;
    let id = server
        .upload(&circle_map("cached", 20.0, &[(10.0, 10.0, 2.0)]), None)
        .await;
    let (hits, misses) = (
        counter(&server, "skyplan_map_cache_hits_total").await,
        counter(&server, "skyplan_map_cache_misses_total").await,
    );
    for _ in 0..5 {
        let mut ws = server.connect(None).await.unwrap();
        let ready = start(
            &mut ws,
            &id,
            Pose::new(2.5, 2.5, 0.0),
            [17.5, 17.5],
            json!({}),
        )
        .await;
        assert_eq!(ready["type"], "ready", "{ready}");
        send(&mut ws, json!({"type": "stop"})).await;
    }
    assert_eq!(
        counter(&server, "skyplan_map_cache_hits_total").await,
        hits + 5
    );
    assert_eq!(
        counter(&server, "skyplan_map_cache_misses_total").await,
        misses,
        "no session rebuilt the map"
    );
    server.stop().await;
}
