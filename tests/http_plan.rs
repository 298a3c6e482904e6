//! POST /plan/global over real HTTP: both algorithms, every planning failure
//! with its own problem type, bad bodies, and the 503 time-budget path.

mod common;

use common::{assert_problem, paper_map, small_map, walled_goal_map, TestServer};
use reqwest::StatusCode;
use serde_json::{json, Value};

fn plan_body(map_id: &str, start: [f64; 2], goal: [f64; 2]) -> Value {
    json!({"map_id": map_id, "start": start, "goal": goal})
}

#[tokio::test]
async fn plans_with_both_algorithms() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&small_map(), None).await;
    let mut lengths = vec![];
    for algorithm in ["standard", "improved"] {
        let mut body = plan_body(&id, [0.5, 0.5], [19.5, 19.5]);
        body["algorithm"] = json!(algorithm);
        let res = s.post_json("/plan/global", &body).await;
        assert_eq!(res.status(), StatusCode::OK);
        let plan: Value = res.json().await.unwrap();
        assert_eq!(plan["algorithm"], json!(algorithm));
        let path = plan["path"].as_array().unwrap();
        assert_eq!(path.first().unwrap(), &json!([0.5, 0.5]));
        assert_eq!(path.last().unwrap(), &json!([19.5, 19.5]));
        assert!(plan["min_clearance"].as_f64().unwrap() > 0.8, "{plan}");
        let key_nodes = plan["key_nodes"].as_array().unwrap();
        assert!(key_nodes.len() >= 2);
        lengths.push(plan["length"].as_f64().unwrap());
        if algorithm == "improved" {
            assert!(plan["heuristic_weight"].is_f64());
        }
    }
    // Straight-line distance is a lower bound on both.
    let direct = (19.0f64 * 19.0 * 2.0).sqrt();
    assert!(lengths.iter().all(|&l| l >= direct - 1e-9), "{lengths:?}");
    s.stop().await;
}

#[tokio::test]
async fn plans_on_the_paper_map_with_both_algorithms() {
    let map = paper_map();
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&map, None).await;
    let detail: Value = s.get(&format!("/maps/{id}")).await.json().await.unwrap();
    let min = detail["original"]["bounds"]["min"].clone();
    let max = detail["original"]["bounds"]["max"].clone();
    let r = detail["original"]["resolution"].as_f64().unwrap();
    let start = [
        min[0].as_f64().unwrap() + r / 2.0,
        min[1].as_f64().unwrap() + r / 2.0,
    ];
    let goal = [
        max[0].as_f64().unwrap() - r / 2.0,
        max[1].as_f64().unwrap() - r / 2.0,
    ];
    for algorithm in ["standard", "improved"] {
        let mut body = plan_body(&id, start, goal);
        body["algorithm"] = json!(algorithm);
        let res = s.post_json("/plan/global", &body).await;
        assert_eq!(
            res.status(),
            StatusCode::OK,
            "{algorithm}: {}",
            res.text().await.unwrap()
        );
    }
    s.stop().await;
}

#[tokio::test]
async fn unknown_map_is_404_naming_map_id() {
    let s = TestServer::start(|_| {}).await;
    for id in ["0123456789abcdef0123456789abcdef", "nope"] {
        let res = s
            .post_json("/plan/global", &plan_body(id, [0.5, 0.5], [1.5, 1.5]))
            .await;
        let p = assert_problem(res, 404, "map_not_found").await;
        assert_eq!(p["field"], json!("map_id"));
    }
    s.stop().await;
}

#[tokio::test]
async fn each_planning_failure_has_its_own_problem_type() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&small_map(), None).await;
    let walled = s.upload(&walled_goal_map(40.0), None).await;
    let cases = [
        (
            plan_body(&id, [-3.0, 0.5], [19.5, 19.5]),
            "out_of_bounds",
            Some("start"),
        ),
        (
            plan_body(&id, [0.5, 0.5], [25.0, 19.5]),
            "out_of_bounds",
            Some("goal"),
        ),
        (
            plan_body(&id, [8.5, 7.5], [19.5, 19.5]),
            "blocked",
            Some("start"),
        ),
        (
            plan_body(&id, [0.5, 0.5], [15.0, 14.0]),
            "blocked",
            Some("goal"),
        ),
        (
            {
                // 1.5 from the block (0.5 if the boundary cell counts as occupied).
                let mut b = plan_body(&id, [3.5, 7.5], [19.5, 19.5]);
                b["safety_distance"] = json!(2.0);
                b
            },
            "too_close",
            Some("start"),
        ),
        (
            plan_body(&walled, [0.5, 0.5], [36.5, 36.5]),
            "unreachable",
            None,
        ),
    ];
    for (body, code, field) in cases {
        let p = assert_problem(s.post_json("/plan/global", &body).await, 422, code).await;
        assert_eq!(p["field"].as_str(), field, "{p}");
    }
    let mut body = plan_body(&id, [0.5, 0.5], [19.5, 19.5]);
    body["safety_distance"] = json!(-1.0);
    let p = assert_problem(
        s.post_json("/plan/global", &body).await,
        422,
        "invalid_parameter",
    )
    .await;
    assert_eq!(p["field"], json!("safety_distance"));
    let mut body = plan_body(&id, [0.5, 0.5], [19.5, 19.5]);
    body["max_turn_angle"] = json!(7.0);
    let p = assert_problem(
        s.post_json("/plan/global", &body).await,
        422,
        "invalid_parameter",
    )
    .await;
    assert_eq!(p["field"], json!("max_turn_angle"));

    let metrics = s.get("/metrics").await.text().await.unwrap();
    assert!(
        metrics.contains("skyplan_plans_total{algorithm=\"improved\",outcome=\"unreachable\"} 1"),
        "{metrics}"
    );
    assert!(
        metrics.contains("skyplan_plans_total{algorithm=\"improved\",outcome=\"blocked\"} 2"),
        "{metrics}"
    );
    s.stop().await;
}

#[tokio::test]
async fn node_budget_exceeded_is_422() {
    let s = TestServer::start(|c| c.plan_max_expansions = 10).await;
    let id = s.upload(&walled_goal_map(40.0), None).await;
    let res = s
        .post_json("/plan/global", &plan_body(&id, [0.5, 0.5], [36.5, 36.5]))
        .await;
    assert_problem(res, 422, "budget_exceeded").await;
    s.stop().await;
}

#[tokio::test]
async fn bad_plan_bodies_name_the_field() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&small_map(), None).await;
    let base = plan_body(&id, [0.5, 0.5], [19.5, 19.5]);
    let with = |k: &str, v: Value| {
        let mut b = base.clone();
        b[k] = v;
        b
    };
    let without = |k: &str| {
        let mut b = base.clone();
        b.as_object_mut().unwrap().remove(k);
        b
    };
    for (body, field) in [
        (with("algorithm", json!("dijkstra")), "algorithm"),
        (with("speed", json!(3)), "speed"),
        (with("start", json!([1.0])), "start"),
        (with("goal", json!("north")), "goal"),
        (with("smoothing", json!("yes")), "smoothing"),
        (with("safety_distance", json!(null)), ""),
        (without("map_id"), "map_id"),
        (without("goal"), "goal"),
    ] {
        let res = s.post_json("/plan/global", &body).await;
        if field.is_empty() {
            // null optional fields mean "the default".
            assert_eq!(res.status(), StatusCode::OK, "{body}");
            continue;
        }
        let p = assert_problem(res, 422, "invalid_body").await;
        assert_eq!(p["field"], json!(field), "{body}: {p}");
    }
    let p = assert_problem(
        s.post_raw(
            "/plan/global",
            r#"{"map_id":"x","start":[1e400,0],"goal":[1,1]}"#,
        )
        .await,
        400,
        "malformed_json",
    )
    .await;
    assert_eq!(p["field"], json!("start[0]"));
    s.stop().await;
}

#[tokio::test]
async fn over_budget_plans_get_503_with_retry_after_and_the_server_keeps_serving() {
    // 1 ms for a search that must exhaust a million cells before it can
    // answer "unreachable".
    let s = TestServer::start(|c| {
        c.plan_budget_ms = 1;
        c.retry_after_secs = 2;
    })
    .await;
    let id = s.upload(&walled_goal_map(1000.0), None).await;
    let body = plan_body(&id, [0.5, 0.5], [996.5, 996.5]);
    let res = s.post_json("/plan/global", &body).await;
    assert_eq!(
        res.headers()
            .get("retry-after")
            .map(|v| v.to_str().unwrap()),
        Some("2")
    );
    let p = assert_problem(res, 503, "deadline_exceeded").await;
    assert!(p["detail"].as_str().unwrap().contains("time budget"), "{p}");
    assert_eq!(s.get("/healthz").await.status(), StatusCode::OK);
    let res = s.get(&format!("/maps/{id}")).await;
    assert_eq!(res.status(), StatusCode::OK);
    s.stop().await;
}
