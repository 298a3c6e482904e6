//! /maps over real HTTP: upload, idempotent retry, show, list, grid, delete,
//! and every bad-input case answered with problem+json naming the field.

mod common;

use common::{assert_problem, small_map, TestServer};
use reqwest::{Method, StatusCode};
use serde_json::{json, Value};

#[tokio::test]
async fn upload_answers_201_with_location_and_the_processed_map() {
    let s = TestServer::start(|_| {}).await;
    let res = s.post_json("/maps", &small_map()).await;
    assert_eq!(res.status(), StatusCode::CREATED);
    let id = {
        let location = res.headers()["location"].to_str().unwrap().to_string();
        let body: Value = res.json().await.unwrap();
        let id = body["id"].as_str().unwrap().to_string();
        assert_eq!(location, format!("/maps/{id}"));
        assert_eq!(id.len(), 32);
        assert_eq!(body["name"], "small");
        assert_eq!(
            (body["width"].as_u64(), body["height"].as_u64()),
            (Some(20), Some(20))
        );
        let p = &body["processed"];
        assert_eq!(p["polygons"].as_array().unwrap().len(), 2);
        assert_eq!(
            p["polygons"][1]["from_arc"],
            json!(true),
            "the circle is an arc obstacle"
        );
        assert!(p["occupied"].as_u64().unwrap() > 0);
        assert!(p["preprocess_us"].is_u64());
        assert_eq!(body["original"], small_map());
        id
    };

    // The same map again: same id, 200, nothing duplicated.
    let res = s.post_json("/maps", &small_map()).await;
    assert_eq!(res.status(), StatusCode::OK);
    assert_eq!(res.headers()["location"], format!("/maps/{id}").as_str());
    let again: Value = res.json().await.unwrap();
    assert_eq!(again["id"], json!(id));

    // Key order and whitespace do not change the id (the body is normalized).
    let reordered = r#"{ "obstacles": [
        {"vertices": [[5,5],[12,5],[12,9],[5,9]], "type": "polygon"},
        {"radius": 2, "center": [15, 14], "type": "circle"}],
        "resolution": 1, "bounds": {"max": [20, 20], "min": [0, 0]}, "name": "small" }"#;
    let res = s.post_raw("/maps", reordered).await;
    assert_eq!(res.status(), StatusCode::OK);
    assert_eq!(res.json::<Value>().await.unwrap()["id"], json!(id));

    let list: Value = s.get("/maps").await.json().await.unwrap();
    assert_eq!(list["items"].as_array().unwrap().len(), 1);
    s.stop().await;
}

#[tokio::test]
async fn show_returns_original_and_processed_and_grid_runs_cover_the_map() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&small_map(), None).await;

    let res = s.get(&format!("/maps/{id}")).await;
    assert_eq!(res.status(), StatusCode::OK);
    let body: Value = res.json().await.unwrap();
    assert_eq!(body["id"], json!(id));
    assert_eq!(body["original"], small_map());
    let occupied = body["processed"]["occupied"].as_u64().unwrap();
    assert!(body["created"].as_str().unwrap().ends_with('Z'));

    let res = s.get(&format!("/maps/{id}/grid")).await;
    assert_eq!(res.status(), StatusCode::OK);
    let g: Value = res.json().await.unwrap();
    assert_eq!(g["map_id"], json!(id));
    assert_eq!(g["resolution"], json!(1.0));
    assert_eq!(g["grid"]["encoding"], "rle-free-first");
    let runs: Vec<u64> = serde_json::from_value(g["grid"]["runs"].clone()).unwrap();
    assert_eq!(runs.iter().sum::<u64>(), 400, "runs cover width × height");
    let occupied_runs: u64 = runs.iter().skip(1).step_by(2).sum();
    assert_eq!(occupied_runs, occupied);
    s.stop().await;
}

#[tokio::test]
async fn list_is_paginated_newest_first() {
    let s = TestServer::start(|_| {}).await;
    let mut ids = vec![];
    for k in 0..5 {
        let mut m = small_map();
        m["name"] = json!(format!("map {k}"));
        ids.push(s.upload(&m, None).await);
    }
    let mut seen = vec![];
    let mut path = "/maps?limit=2".to_string();
    loop {
        let page: Value = s.get(&path).await.json().await.unwrap();
        let items = page["items"].as_array().unwrap();
        assert!(items.len() <= 2);
        for it in items {
            assert!(
                it["created"].is_string() && it["width"] == json!(20) && it["height"] == json!(20)
            );
            seen.push(it["id"].as_str().unwrap().to_string());
        }
        match page["next_cursor"].as_str() {
            Some(c) => path = format!("/maps?limit=2&cursor={c}"),
            None => break,
        }
    }
    let mut expected = ids.clone();
    expected.sort();
    let mut got = seen.clone();
    got.sort();
    assert_eq!(got, expected, "every map exactly once");
    assert_eq!(seen.first(), ids.last(), "newest first");

    for (q, field) in [
        ("limit=0", "limit"),
        ("limit=abc", "limit"),
        ("limit=100000", "limit"),
        ("cursor=nope", "cursor"),
    ] {
        let body = assert_problem(s.get(&format!("/maps?{q}")).await, 400, "invalid_query").await;
        assert_eq!(body["field"], json!(field), "{q}");
    }
    s.stop().await;
}

#[tokio::test]
async fn delete_answers_204_then_the_map_is_gone() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&small_map(), None).await;
    let res = s
        .request(Method::DELETE, &format!("/maps/{id}"), None)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::NO_CONTENT);
    for path in [format!("/maps/{id}"), format!("/maps/{id}/grid")] {
        assert_problem(s.get(&path).await, 404, "map_not_found").await;
    }
    let res = s
        .request(Method::DELETE, &format!("/maps/{id}"), None)
        .send()
        .await
        .unwrap();
    assert_problem(res, 404, "map_not_found").await;
    let list: Value = s.get("/maps").await.json().await.unwrap();
    assert_eq!(list["items"], json!([]));
    // Uploading it again works (fresh 201).
    let res = s.post_json("/maps", &small_map()).await;
    assert_eq!(res.status(), StatusCode::CREATED);
    s.stop().await;
}

#[tokio::test]
async fn unknown_map_ids_are_404_problems() {
    let s = TestServer::start(|_| {}).await;
    for path in [
        "/maps/0123456789abcdef0123456789abcdef",
        "/maps/not-an-id",
        "/maps/x/grid",
    ] {
        assert_problem(s.get(path).await, 404, "map_not_found").await;
    }
    s.stop().await;
}

#[tokio::test]
async fn malformed_json_is_400() {
    let s = TestServer::start(|_| {}).await;
    let trailing = format!("{} trailing", small_map());
    for body in [r#"{"name": "m", "#, "not json", "", trailing.as_str()] {
        assert_problem(
            s.post_raw("/maps", body.to_string()).await,
            400,
            "malformed_json",
        )
        .await;
    }
    s.stop().await;
}

#[tokio::test]
async fn non_finite_numbers_are_rejected_naming_the_field() {
    let s = TestServer::start(|_| {}).await;
    // JSON has no NaN/Infinity; an overflowing literal is the way to send one.
    let body = r#"{"name":"m","bounds":{"min":[0,0],"max":[1e999,10]},"resolution":1}"#;
    let p = assert_problem(s.post_raw("/maps", body).await, 400, "malformed_json").await;
    assert!(
        p["detail"].as_str().unwrap().contains("out of range"),
        "{p}"
    );
    assert_eq!(p["field"], json!("bounds.max[0]"));
    for body in [
        r#"{"name":"m","bounds":{"min":[0,0],"max":[10,10]},"resolution":NaN}"#,
        r#"{"name":"m","bounds":{"min":[0,0],"max":[10,10]},"resolution":Infinity}"#,
    ] {
        assert_problem(s.post_raw("/maps", body).await, 400, "malformed_json").await;
    }
    s.stop().await;
}

#[tokio::test]
async fn wrong_types_unknown_and_missing_fields_are_422_naming_the_field() {
    let s = TestServer::start(|_| {}).await;
    let mut cases: Vec<(Value, &str)> = vec![];
    let mut m = small_map();
    m["resolution"] = json!("fine");
    cases.push((m, "resolution"));
    let mut m = small_map();
    m["colour"] = json!("red");
    cases.push((m, "colour"));
    let mut m = small_map();
    m["bounds"]["min"] = json!([0.0]);
    cases.push((m, "bounds.min"));
    let mut m = small_map();
    m.as_object_mut().unwrap().remove("name");
    cases.push((m, "name"));
    cases.push((json!([1, 2, 3]), ""));
    for (body, field) in cases {
        let p = assert_problem(s.post_json("/maps", &body).await, 422, "invalid_body").await;
        if !field.is_empty() {
            assert_eq!(p["field"], json!(field), "{body}");
            assert!(p["detail"].as_str().unwrap().contains(field), "{p}");
        }
    }
    let mut m = small_map();
    m["obstacles"][0]["type"] = json!("hexagon");
    let p = assert_problem(s.post_json("/maps", &m).await, 422, "invalid_body").await;
    assert!(
        p["field"].as_str().unwrap().starts_with("obstacles[0]"),
        "{p}"
    );
    s.stop().await;
}

#[tokio::test]
async fn every_map_validation_error_is_422_with_its_own_type_and_field() {
    let s = TestServer::start(|c| c.max_cells = 1_000_000).await;
    let base = small_map();
    let with = |f: &dyn Fn(&mut Value)| {
        let mut m = base.clone();
        f(&mut m);
        m
    };
    let cases: Vec<(Value, &str, &str)> = vec![
        (
            with(&|m| m["resolution"] = json!(0.0)),
            "non_positive_resolution",
            "resolution",
        ),
        (
            with(&|m| m["resolution"] = json!(-1.0)),
            "non_positive_resolution",
            "resolution",
        ),
        (
            with(&|m| m["bounds"]["max"] = json!([0.0, 20.0])),
            "invalid_bounds",
            "bounds",
        ),
        (
            with(&|m| m["bounds"]["max"] = json!([2000.0, 2000.0])),
            "too_many_cells",
            "bounds",
        ),
        (
            with(&|m| m["obstacles"] = json!([{"type": "polygon", "vertices": [[1, 1], [2, 2]]}])),
            "too_few_vertices",
            "obstacles[0].vertices",
        ),
        (
            with(&|m| {
                m["obstacles"] =
                    json!([{"type": "polygon", "vertices": [[1, 1], [5, 5], [5, 1], [1, 5]]}])
            }),
            "self_intersecting",
            "obstacles[0].vertices",
        ),
        (
            with(&|m| {
                m["obstacles"] = json!([{"type": "polygon", "vertices": [[1, 1], [2, 2], [3, 3]]}])
            }),
            "zero_area",
            "obstacles[0]",
        ),
        (
            with(&|m| m["obstacles"][1]["radius"] = json!(0.0)),
            "non_positive_radius",
            "obstacles[1].radius",
        ),
        (
            with(&|m| m["obstacles"] = json!([{"type": "curve", "start": [1, 1], "segments": []}])),
            "empty_curve",
            "obstacles[0].segments",
        ),
        (with(&|m| m["name"] = json!("   ")), "invalid_name", "name"),
        (
            with(&|m| m["name"] = json!("x".repeat(201))),
            "invalid_name",
            "name",
        ),
        (
            with(&|m| m["bounds"]["max"] = json!([1e13, 20.0])),
            "out_of_range",
            "bounds.max",
        ),
        (
            with(&|m| {
                m["obstacles"] =
                    json!([{"type": "polygon", "vertices": [[1, 1], [5, 1], [5, 5], [1, 1]]}])
            }),
            "repeated_vertex",
            "obstacles[0].vertices[3]",
        ),
        (
            with(&|m| {
                m["obstacles"] = json!([{"type": "curve", "start": [2, 2],
                    "segments": [{"line_to": [6, 2]}, {"arc": {"center": [6, 4], "sweep": 7.0}}]}])
            }),
            "invalid_sweep",
            "obstacles[0].segments[1].arc.sweep",
        ),
        (
            with(&|m| {
                m["obstacles"] = json!([{"type": "curve", "start": [2, 2],
                    "segments": [{"line_to": [2, 2]}, {"line_to": [6, 6]}]}])
            }),
            "degenerate_segment",
            "obstacles[0].segments[0]",
        ),
        (
            with(&|m| {
                m["obstacles"] = json!([{"type": "curve", "start": [1, 1],
                    "segments": [{"line_to": [5, 5]}, {"line_to": [5, 1]}, {"line_to": [1, 5]}]}])
            }),
            "self_intersecting",
            "obstacles[0].segments",
        ),
        (
            with(&|m| {
                let n = 10_001;
                let vertices: Vec<[f64; 2]> = (0..n)
                    .map(|k| {
                        let a = std::f64::consts::TAU * k as f64 / n as f64;
                        [10.0 + 5.0 * a.cos(), 10.0 + 5.0 * a.sin()]
                    })
                    .collect();
                m["obstacles"] = json!([{"type": "polygon", "vertices": vertices}]);
            }),
            "too_many_vertices",
            "obstacles[0].vertices",
        ),
    ];
    for (body, code, field) in cases {
        let p = assert_problem(s.post_json("/maps", &body).await, 422, code).await;
        assert_eq!(p["field"], json!(field), "{p}");
    }
    // Nothing was stored.
    let list: Value = s.get("/maps").await.json().await.unwrap();
    assert_eq!(list["items"], json!([]));
    s.stop().await;
}

#[tokio::test]
async fn too_many_cells_uses_the_configured_limit() {
    let s = TestServer::start(|c| c.max_cells = 399).await;
    let p = assert_problem(
        s.post_json("/maps", &small_map()).await,
        422,
        "too_many_cells",
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("399"), "{p}");
    s.stop().await;
}

#[tokio::test]
async fn bodies_over_the_limit_are_413_and_wrong_media_types_415() {
    let s = TestServer::start(|c| c.body_limit = 1024).await;
    let mut m = small_map();
    m["name"] = json!("x".repeat(4096));
    assert_problem(s.post_json("/maps", &m).await, 413, "payload_too_large").await;
    // Chunked (no content-length) is cut off at the limit too.
    let mut raw = String::from(
        "POST /maps HTTP/1.1\r\nhost: test\r\ncontent-type: application/json\r\ntransfer-encoding: chunked\r\nconnection: close\r\n\r\n",
    );
    for _ in 0..8 {
        raw.push_str(&format!("200\r\n{}\r\n", " ".repeat(512)));
    }
    raw.push_str("0\r\n\r\n");
    let answer = common::raw_http(s.addr, raw.as_bytes()).await;
    assert!(answer.starts_with("HTTP/1.1 413"), "{answer}");
    assert!(answer.contains("application/problem+json"), "{answer}");

    let res = s
        .request(Method::POST, "/maps", None)
        .header("content-type", "text/plain")
        .body(small_map().to_string())
        .send()
        .await
        .unwrap();
    assert_problem(res, 415, "unsupported_media_type").await;
    let res = s
        .request(Method::POST, "/maps", None)
        .body(small_map().to_string())
        .send()
        .await
        .unwrap();
    assert_problem(res, 415, "unsupported_media_type").await;
    // And the server still serves.
    assert_eq!(s.get("/healthz").await.status(), StatusCode::OK);
    s.stop().await;
}
