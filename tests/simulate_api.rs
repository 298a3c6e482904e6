//! POST /plan/simulate over HTTP against the real server: missions with both
//! planners, the step and time budgets, and every error as problem+json.

mod ws_support;

use serde_json::{json, Value};
use ws_support::*;

async fn post(
    server: &Server,
    body: &Value,
    key: Option<&str>,
) -> (u16, Value, reqwest::header::HeaderMap) {
    let mut req = reqwest::Client::new()
        .post(server.url("/plan/simulate"))
        .json(body);
    if let Some(k) = key {
        req = req.bearer_auth(k);
    }
    let res = req.send().await.unwrap();
    let status = res.status().as_u16();
    let headers = res.headers().clone();
    if status >= 400 {
        assert_eq!(
            headers["content-type"], "application/problem+json",
            "status {status}"
        );
    }
    (status, res.json().await.unwrap(), headers)
}

fn test_map() -> Value {
    circle_map("sim", 30.0, &[(10.0, 18.0, 2.0), (20.0, 9.0, 2.5)])
}

#[tokio::test]
async fn a_fused_mission_flies_around_an_unknown_obstacle_and_arrives() {
    let server = Server::start(|_| {}).await;
    let id = server.upload(&test_map(), None).await;
    let (status, r, _) = post(
        &server,
        &json!({"map_id": id, "start": [2.5, 2.5], "goal": [27.5, 27.5], "planner": "fusion",
                "unknown_obstacles": [{"type": "circle", "center": [15.0, 15.0], "radius": 0.6}]}),
        None,
    )
    .await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["success"], true);
    assert_eq!(r["outcome"], "arrived");
    assert_eq!(r["planner"], "fusion");
    let traj = r["trajectory"].as_array().unwrap();
    assert_eq!(traj.len() as u64, r["steps"].as_u64().unwrap() + 1);
    let last = &traj[traj.len() - 1];
    let d = ((last["x"].as_f64().unwrap() - 27.5).powi(2)
        + (last["y"].as_f64().unwrap() - 27.5).powi(2))
    .sqrt();
    assert!(d <= 0.3 + 1e-9, "ended {d} from the goal");
    assert!(r["flown_length"].as_f64().unwrap() >= 25.0 * 2f64.sqrt() - 0.3);
    assert!(
        r["min_clearance_unknown"].as_f64().unwrap() > 0.2,
        "{}",
        r["min_clearance_unknown"]
    );
    assert!(r["min_clearance_known"].as_f64().unwrap() > 0.2);
    assert!(r["flight_time"].as_f64().unwrap() > 0.0);
    assert!(r["compute_time_us"].as_u64().is_some());
    assert!(r["global_path"].as_array().unwrap().len() >= 2);
    server.stop().await;
}

#[tokio::test]
async fn the_standard_dwa_baseline_runs_too() {
    let server = Server::start(|_| {}).await;
    let id = server.upload(&test_map(), None).await;
    let (status, r, _) = post(
        &server,
        &json!({"map_id": id, "start": [2.5, 2.5], "goal": [27.5, 27.5], "planner": "dwa"}),
        None,
    )
    .await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["planner"], "dwa");
    assert!(r["global_path"].as_array().unwrap().is_empty());
    assert!(r["steps"].as_u64().unwrap() > 0);
    server.stop().await;
}

#[tokio::test]
async fn a_client_step_limit_is_an_outcome_and_the_server_budget_is_a_422() {
    let server = Server::start(|c| c.local.simulate_max_steps = 500).await;
    let id = server.upload(&test_map(), None).await;
    let body = json!({"map_id": id, "start": [2.5, 2.5], "goal": [27.5, 27.5], "max_steps": 10});
    let (status, r, _) = post(&server, &body, None).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(
        (r["success"].as_bool(), r["outcome"].as_str()),
        (Some(false), Some("step_limit"))
    );
    assert_eq!(r["steps"], 10);
    let body = json!({"map_id": id, "start": [2.5, 2.5], "goal": [27.5, 27.5], "max_steps": 501});
    let (status, p, _) = post(&server, &body, None).await;
    assert_eq!(status, 422, "{p}");
    assert_eq!(p["field"], "max_steps");
    // Without max_steps the budget is the limit: this mission needs more.
    let body = json!({"map_id": id, "start": [2.5, 2.5], "goal": [27.5, 27.5]});
    let (status, r, _) = post(&server, &body, None).await;
    assert_eq!(status, 200, "{r}");
    assert_eq!(r["outcome"], "step_limit");
    assert_eq!(r["steps"], 500);
    server.stop().await;
}

#[tokio::test]
async fn a_simulation_over_the_time_budget_gets_503_with_retry_after() {
    let server = Server::start(|c| c.local.simulate_budget_ms = 1).await;
    // A long mission: thousands of DWA steps cannot fit in 1 ms.
    let id = server
        .upload(&circle_map("long", 200.0, &[(100.0, 100.0, 10.0)]), None)
        .await;
    let (status, p, headers) = post(
        &server,
        &json!({"map_id": id, "start": [2.5, 2.5], "goal": [197.5, 197.5]}),
        None,
    )
    .await;
    assert_eq!(status, 503, "{p}");
    assert!(headers.contains_key("retry-after"));
    assert_eq!(p["code"], "overloaded");
    // The server keeps serving.
    let res = reqwest::get(server.url("/healthz")).await.unwrap();
    assert_eq!(res.status(), 200);
    server.stop().await;
}

#[tokio::test]
async fn bad_requests_are_problems_naming_the_field() {
    let server = Server::start(|c| c.api_keys = Some("key-a,key-b".into())).await;
    let id = server.upload(&test_map(), Some("key-a")).await;
    let base = json!({"map_id": id, "start": [2.5, 2.5], "goal": [27.5, 27.5]});
    let with = |k: &str, v: Value| {
        let mut b = base.clone();
        b[k] = v;
        b
    };
    let cases: Vec<(Value, u16, Option<&str>)> = vec![
        (
            with("map_id", json!("0123456789abcdef0123456789abcdef")),
            404,
            Some("map_id"),
        ),
        (with("map_id", json!("nope")), 404, Some("map_id")),
        (with("params", json!({"dt": 0})), 422, Some("params.dt")),
        (
            with("vehicle", json!({"radius": -1})),
            422,
            Some("vehicle.radius"),
        ),
        (with("planner", json!("rrt")), 422, Some("planner")),
        (with("speed", json!(3)), 422, Some("speed")),
        (with("start", json!([10.0, 18.0])), 422, Some("start")),
        (with("goal", json!([40.0, 5.0])), 422, Some("goal")),
        (
            with(
                "unknown_obstacles",
                json!([{"type": "circle", "center": [5, 5], "radius": -2}]),
            ),
            422,
            Some("unknown_obstacles[0].radius"),
        ),
        (
            with(
                "unknown_obstacles",
                json!([{"type": "polygon", "vertices": [[1, 1], [2, 2]]}]),
            ),
            422,
            Some("unknown_obstacles[0].vertices"),
        ),
        (with("max_steps", json!(0)), 422, Some("max_steps")),
    ];
    for (body, status, field) in cases {
        let (s, p, _) = post(&server, &body, Some("key-a")).await;
        assert_eq!(s, status, "{body} → {p}");
        assert_eq!(p["field"].as_str(), field, "{body} → {p}");
        assert!(p["type"]
            .as_str()
            .unwrap()
            .starts_with("https://skyplan.dev/problems/"));
    }
    // Another key's map is not found; no key is 401.
    let (s, p, _) = post(&server, &base, Some("key-b")).await;
    assert_eq!((s, p["field"].as_str()), (404, Some("map_id")));
    let (s, _, _) = post(&server, &base, None).await;
    assert_eq!(s, 401);
    // Malformed JSON.
    let res = reqwest::Client::new()
        .post(server.url("/plan/simulate"))
        .bearer_auth("key-a")
        .header("content-type", "application/json")
        .body("{\"map_id\": ")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 400);
    server.stop().await;
}
