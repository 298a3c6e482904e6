//! End to end through the contract (issue 6): only the client generated from
//! `openapi/openapi.json` (crates/client) and a WebSocket client talk to a
//! real server on an ephemeral port. Upload the paper map → plan with both
//! algorithms → simulate → fly a local session over the socket → delete; and
//! every error path decodes as problem+json through the client's error type.

mod common;

use common::TestServer;
use futures::{SinkExt, StreamExt};
use serde_json::{json, Value};
use skyplan_client::types;
use skyplan_client::{Client, Error, ResponseValue};
use tokio_tungstenite::tungstenite::Message;

fn client(s: &TestServer) -> Client {
    Client::new(&format!("http://{}", s.addr))
}

fn keyed_client(s: &TestServer, key: &str) -> Client {
    let mut headers = skyplan_client::reqwest::header::HeaderMap::new();
    headers.insert(
        skyplan_client::reqwest::header::AUTHORIZATION,
        format!("Bearer {key}").parse().unwrap(),
    );
    let http = skyplan_client::reqwest::Client::builder()
        .default_headers(headers)
        .build()
        .unwrap();
    Client::new_with_client(&format!("http://{}", s.addr), http)
}

fn paper_spec() -> types::MapSpec {
    let v = common::paper_map();
    serde_json::from_value(v).expect("the paper map fits the generated MapSpec")
}

/// The problem document of an error response, through the client's typed error.
fn problem<T: std::fmt::Debug>(
    r: Result<ResponseValue<T>, Error<types::Problem>>,
) -> types::Problem {
    match r {
        Err(Error::ErrorResponse(rv)) => {
            let status = rv.status().as_u16();
            let p = rv.into_inner();
            assert_eq!(
                p.status as u16, status,
                "problem status matches HTTP status"
            );
            assert!(
                p.type_.ends_with(&p.code),
                "type {} names code {}",
                p.type_,
                p.code
            );
            assert!(!p.title.is_empty() && !p.detail.is_empty());
            p
        }
        other => panic!("expected a problem+json error response, got {other:?}"),
    }
}

fn coord(x: f64, y: f64) -> types::Coord {
    serde_json::from_value(json!([x, y])).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn paper_flow_upload_plan_simulate_fly_delete() {
    let s = TestServer::start(|_| {}).await;
    let api = client(&s);

    // Upload; a retried upload of the same body is harmless (same id).
    let created = api
        .create_map(&paper_spec())
        .await
        .expect("upload")
        .into_inner();
    let id = created.id.to_string();
    assert_eq!((created.width, created.height), (50, 50));
    assert!(created.processed.occupied > 0);
    let again = api.create_map(&paper_spec()).await.unwrap().into_inner();
    assert_eq!(again.id.to_string(), id);

    let page = api.list_maps(None, None).await.unwrap().into_inner();
    assert!(page.items.iter().any(|m| m.id.to_string() == id));
    let grid = api.get_grid(&id).await.unwrap().into_inner();
    assert_eq!(grid.grid.runs.iter().sum::<i64>(), 50 * 50);

    // Plan with both algorithms.
    let body = |algorithm| types::GlobalPlanBody {
        algorithm: Some(algorithm),
        goal: coord(49.5, 49.5),
        map_id: id.parse().unwrap(),
        max_turn_angle: None,
        safety_distance: None,
        smoothing: None,
        start: coord(0.5, 0.5),
    };
    let standard = api
        .plan_global(&body(types::Algorithm::Standard))
        .await
        .unwrap()
        .into_inner();
    let improved = api
        .plan_global(&body(types::Algorithm::Improved))
        .await
        .unwrap()
        .into_inner();
    assert!(
        improved.length < standard.length,
        "improved {} shorter than standard {}",
        improved.length,
        standard.length
    );
    assert!(improved.min_clearance > 0.8);
    assert!(improved.turns < standard.turns);

    // Simulate the fused planner with an unknown obstacle on the improved path.
    let mid = &improved.path[improved.path.len() / 2];
    let mid: Value = serde_json::to_value(mid).unwrap();
    let sim_body: types::SimulateBody = serde_json::from_value(json!({
        "map_id": id,
        "start": [0.5, 0.5],
        "goal": [49.5, 49.5],
        "planner": "fusion",
        "unknown_obstacles": [{"type": "circle", "center": mid, "radius": 1.0}]
    }))
    .unwrap();
    let flown = api.simulate(&sim_body).await.unwrap().into_inner();
    assert!(flown.success, "fused flight arrives: {:?}", flown.outcome);
    assert!(flown.min_clearance_unknown.unwrap() > 0.0);
    assert!(flown.flown_length >= improved.length * 0.99);

    // A local session over the socket: fly it with the commands received.
    fly_local_session(&s, &id).await;

    // Delete; then the map is gone for every operation.
    api.delete_map(&id).await.expect("delete");
    let p = problem(api.get_map(&id).await);
    assert_eq!((p.status, p.code.as_str()), (404, "map_not_found"));
    let p = problem(api.plan_global(&body(types::Algorithm::Improved)).await);
    assert_eq!(p.status, 404);
}

/// Starts a /plan/local session on map `id` and integrates the unicycle with
/// each command until the server says the vehicle arrived.
async fn fly_local_session(s: &TestServer, id: &str) {
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{}/plan/local", s.addr))
        .await
        .expect("websocket upgrade");
    let start = json!({"type": "start", "map_id": id, "start": {"x": 0.5, "y": 0.5, "theta": 0.785},
        "goal": [49.5, 49.5]});
    ws.send(Message::text(start.to_string())).await.unwrap();
    let ready = next_json(&mut ws).await;
    assert_eq!(ready["type"], "ready", "{ready}");
    let dt = ready["dt"].as_f64().unwrap();
    assert!(ready["key_nodes"].as_array().unwrap().len() >= 2);
    let (mut x, mut y, mut th, mut v, mut w) = (0.5f64, 0.5f64, 0.785f64, 0.0f64, 0.0f64);
    let mut arrived = false;
    for seq in 1..=20_000u64 {
        let tick = json!({"type": "tick", "seq": seq, "pose": {"x": x, "y": y, "theta": th},
            "velocity": {"v": v, "omega": w}, "detections": []});
        ws.send(Message::text(tick.to_string())).await.unwrap();
        let cmd = next_json(&mut ws).await;
        assert_eq!(cmd["type"], "command", "{cmd}");
        assert_eq!(cmd["seq"], seq);
        if cmd["status"] == "arrived" {
            arrived = true;
            break;
        }
        v = cmd["v"].as_f64().unwrap();
        w = cmd["omega"].as_f64().unwrap();
        x += v * th.cos() * dt;
        y += v * th.sin() * dt;
        th += w * dt;
    }
    assert!(
        arrived,
        "the session brought the vehicle to the goal; at ({x}, {y})"
    );
    assert!((x - 49.5).hypot(y - 49.5) < 1.0);
    ws.send(Message::text(r#"{"type":"stop"}"#)).await.unwrap();
    loop {
        match ws.next().await {
            Some(Ok(Message::Close(_))) | None => break,
            Some(Ok(_)) => continue,
            Some(Err(_)) => break,
        }
    }
}

async fn next_json(
    ws: &mut tokio_tungstenite::WebSocketStream<
        tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>,
    >,
) -> Value {
    loop {
        match ws.next().await.expect("socket open").expect("frame") {
            Message::Text(t) => return serde_json::from_str(&t).unwrap(),
            Message::Ping(_) | Message::Pong(_) => continue,
            other => panic!("unexpected frame {other:?}"),
        }
    }
}

#[tokio::test]
async fn every_error_path_decodes_as_problem_json_through_the_client() {
    let s = TestServer::start(|_| {}).await;
    let api = client(&s);

    // Invalid map: the field is named.
    let bad: types::MapSpec = serde_json::from_value(json!({
        "name": "two vertices", "bounds": {"min": [0, 0], "max": [10, 10]}, "resolution": 1.0,
        "obstacles": [{"type": "polygon", "vertices": [[1, 1], [2, 2]]}]
    }))
    .unwrap();
    let p = problem(api.create_map(&bad).await);
    assert_eq!((p.status, p.code.as_str()), (422, "too_few_vertices"));
    assert_eq!(p.field.as_deref(), Some("obstacles[0].vertices"));

    // Unknown map.
    let p = problem(api.get_map("0123456789abcdef0123456789abcdef").await);
    assert_eq!(p.status, 404);
    let p = problem(api.get_grid("0123456789abcdef0123456789abcdef").await);
    assert_eq!(p.status, 404);

    // Planning errors, each its own problem type.
    let id = api
        .create_map(&paper_spec())
        .await
        .unwrap()
        .into_inner()
        .id
        .to_string();
    let plan = |start: [f64; 2], goal: [f64; 2]| types::GlobalPlanBody {
        algorithm: None,
        goal: coord(goal[0], goal[1]),
        map_id: id.parse().unwrap(),
        max_turn_angle: None,
        safety_distance: None,
        smoothing: None,
        start: coord(start[0], start[1]),
    };
    let p = problem(api.plan_global(&plan([-5.0, 0.5], [49.5, 49.5])).await);
    assert_eq!(
        (p.status, p.code.as_str(), p.field.as_deref()),
        (422, "out_of_bounds", Some("start"))
    );
    let grid = api.get_grid(&id).await.unwrap().into_inner();
    let blocked = first_occupied_centre(&grid.grid);
    let p = problem(api.plan_global(&plan([0.5, 0.5], blocked)).await);
    assert_eq!(
        (p.code.as_str(), p.field.as_deref()),
        ("blocked", Some("goal"))
    );
    let mut bad_d = plan([0.5, 0.5], [49.5, 49.5]);
    bad_d.safety_distance = Some(-1.0);
    let p = problem(api.plan_global(&bad_d).await);
    assert_eq!(p.field.as_deref(), Some("safety_distance"));

    // Simulation with a bad vehicle parameter names it.
    let sim: types::SimulateBody = serde_json::from_value(json!({
        "map_id": id, "start": [0.5, 0.5], "goal": [49.5, 49.5],
        "vehicle": {"v_max": -1.0}
    }))
    .unwrap();
    let p = problem(api.simulate(&sim).await);
    assert_eq!(p.status, 422);
    assert!(
        p.field.as_deref().is_some_and(|f| f.contains("v_max")),
        "{p:?}"
    );
}

fn first_occupied_centre(grid: &types::RleGrid) -> [f64; 2] {
    let mut idx = 0i64;
    let width = grid.width as i64;
    for (k, run) in grid.runs.iter().enumerate() {
        if k % 2 == 1 && *run > 0 {
            let (i, j) = (idx % width, idx / width);
            return [i as f64 + 0.5, j as f64 + 0.5];
        }
        idx += run;
    }
    panic!("no occupied cell");
}

#[tokio::test]
async fn access_control_errors_decode_through_the_client() {
    let s = TestServer::start(|c| c.api_keys = Some("alpha,beta".into())).await;
    let anonymous = client(&s);
    let p = problem(anonymous.list_maps(None, None).await);
    assert_eq!(p.status, 401);

    let alpha = keyed_client(&s, "alpha");
    let beta = keyed_client(&s, "beta");
    let id = alpha
        .create_map(&paper_spec())
        .await
        .unwrap()
        .into_inner()
        .id
        .to_string();
    let p = problem(beta.get_map(&id).await);
    assert_eq!(p.status, 404, "another key's map does not exist for beta");
    assert!(beta
        .list_maps(None, None)
        .await
        .unwrap()
        .into_inner()
        .items
        .is_empty());
    alpha.get_map(&id).await.expect("the owner sees it");
}
