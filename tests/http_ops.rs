//! Operations over real HTTP: health, readiness, metrics, OpenAPI, Swagger
//! UI, request ids, problem+json for unknown routes and methods,
//! compression, CORS, and persistence across a restart.

mod common;

use common::{assert_problem, small_map, TestServer};
use reqwest::{Method, StatusCode};
use serde_json::{json, Value};

#[tokio::test]
async fn health_and_readiness_answer() {
    let s = TestServer::start(|_| {}).await;
    let h: Value = s.get("/healthz").await.json().await.unwrap();
    assert_eq!(h, json!({"status": "ok"}));
    let r: Value = s.get("/readyz").await.json().await.unwrap();
    assert_eq!(r, json!({"status": "ready"}));
    s.stop().await;
}

#[tokio::test]
async fn creates_the_database_file_and_directory_on_first_start() {
    let s = TestServer::start(|_| {}).await;
    assert!(s.db_path.exists(), "{}", s.db_path.display());
    s.stop().await;
}

#[tokio::test]
async fn metrics_count_requests_per_route_plans_and_cache_hits() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&small_map(), None).await;
    s.get(&format!("/maps/{id}")).await;
    s.get("/maps/0123456789abcdef0123456789abcdef").await;
    let plan =
        json!({"map_id": id, "start": [0.5, 0.5], "goal": [19.5, 19.5], "algorithm": "standard"});
    assert_eq!(
        s.post_json("/plan/global", &plan).await.status(),
        StatusCode::OK
    );
    let res = s.get("/metrics").await;
    assert!(res.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("text/plain"));
    let text = res.text().await.unwrap();
    for line in [
        "skyplan_http_requests_total{method=\"POST\",route=\"/maps\",status=\"201\"} 1",
        "skyplan_http_requests_total{method=\"GET\",route=\"/maps/{id}\",status=\"200\"} 1",
        "skyplan_http_requests_total{method=\"GET\",route=\"/maps/{id}\",status=\"404\"} 1",
        "skyplan_http_request_duration_seconds_count{method=\"POST\",route=\"/plan/global\"} 1",
        "skyplan_plans_total{algorithm=\"standard\",outcome=\"ok\"} 1",
        "skyplan_preprocess_total{outcome=\"ok\"} 1",
        "skyplan_map_cache_maps 1",
    ] {
        assert!(text.contains(line), "missing {line:?} in\n{text}");
    }
    let hits = text
        .lines()
        .find_map(|l| l.strip_prefix("skyplan_map_cache_hits_total "))
        .unwrap();
    assert!(
        hits.parse::<u64>().unwrap() >= 2,
        "GET and plan hit the cache: {hits}"
    );
    s.stop().await;
}

#[tokio::test]
async fn serves_the_openapi_document_and_swagger_ui() {
    let s = TestServer::start(|_| {}).await;
    let res = s.get("/openapi.json").await;
    assert_eq!(res.status(), StatusCode::OK);
    let doc: Value = res.json().await.unwrap();
    assert_eq!(doc, skyplan::openapi::spec());
    assert_eq!(doc["info"]["title"], "skyplan");
    let res = s.get("/docs/").await;
    assert_eq!(res.status(), StatusCode::OK);
    assert!(
        res.text().await.unwrap().contains("swagger"),
        "Swagger UI page"
    );
    let res = s.get("/docs/swagger-ui.css").await;
    assert_eq!(res.status(), StatusCode::OK, "vendored asset");
    s.stop().await;
}

#[tokio::test]
async fn unknown_routes_and_methods_are_problems() {
    let s = TestServer::start(|_| {}).await;
    assert_problem(s.get("/nope").await, 404, "not_found").await;
    let res = s.request(Method::PUT, "/maps", None).send().await.unwrap();
    let allow = res
        .headers()
        .get("allow")
        .map(|v| v.to_str().unwrap().to_string());
    let p = assert_problem(res, 405, "method_not_allowed").await;
    assert!(allow.unwrap_or_default().contains("POST"), "{p}");
    let res = s
        .request(Method::DELETE, "/healthz", None)
        .send()
        .await
        .unwrap();
    assert_problem(res, 405, "method_not_allowed").await;
    s.stop().await;
}

#[tokio::test]
async fn every_response_carries_a_request_id_and_echoes_a_given_one() {
    let s = TestServer::start(|_| {}).await;
    for path in ["/healthz", "/nope", "/maps/x"] {
        let res = s.get(path).await;
        let id = res.headers()["x-request-id"].to_str().unwrap();
        assert!(!id.is_empty(), "{path}");
    }
    let res = s
        .request(Method::GET, "/healthz", None)
        .header("x-request-id", "trace-me-42")
        .send()
        .await
        .unwrap();
    assert_eq!(res.headers()["x-request-id"], "trace-me-42");
    s.stop().await;
}

#[tokio::test]
async fn compresses_when_asked() {
    let s = TestServer::start(|_| {}).await;
    let res = s
        .request(Method::GET, "/openapi.json", None)
        .header("accept-encoding", "gzip")
        .send()
        .await
        .unwrap();
    assert_eq!(res.headers()["content-encoding"], "gzip");
    s.stop().await;
}

#[tokio::test]
async fn cors_allows_the_configured_origins_only() {
    let s = TestServer::start(|c| c.cors_origins = "http://app.example".into()).await;
    let preflight = |origin: &'static str| {
        s.request(Method::OPTIONS, "/maps", None)
            .header("origin", origin)
            .header("access-control-request-method", "POST")
            .send()
    };
    let res = preflight("http://app.example").await.unwrap();
    assert_eq!(
        res.headers()["access-control-allow-origin"],
        "http://app.example"
    );
    let res = preflight("http://evil.example").await.unwrap();
    assert!(res.headers().get("access-control-allow-origin").is_none());
    s.stop().await;
}

#[tokio::test]
async fn maps_survive_a_restart_on_the_same_database_file() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("skyplan.db");
    let s = TestServer::start_on(&db, |_| {}).await;
    let id = s.upload(&small_map(), None).await;
    let before: Value = s
        .get(&format!("/maps/{id}/grid"))
        .await
        .json()
        .await
        .unwrap();
    s.stop().await;

    let s = TestServer::start_on(&db, |_| {}).await;
    // Same body, same id: the retry finds the stored map.
    let res = s.post_json("/maps", &small_map()).await;
    assert_eq!(res.status(), StatusCode::OK);
    assert_eq!(res.json::<Value>().await.unwrap()["id"], json!(id));
    s.stop().await;

    let s = TestServer::start_on(&db, |_| {}).await;
    let list: Value = s.get("/maps").await.json().await.unwrap();
    assert_eq!(list["items"][0]["id"], json!(id));
    let plan = json!({"map_id": id, "start": [0.5, 0.5], "goal": [19.5, 19.5]});
    assert_eq!(
        s.post_json("/plan/global", &plan).await.status(),
        StatusCode::OK
    );
    let after: Value = s
        .get(&format!("/maps/{id}/grid"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(after, before, "the grid is rebuilt identically");
    let metrics = s.get("/metrics").await.text().await.unwrap();
    assert!(
        metrics.contains("skyplan_map_cache_misses_total 1"),
        "{metrics}"
    );
    s.stop().await;
}

#[tokio::test]
async fn a_lowered_cell_limit_does_not_hide_stored_maps() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("skyplan.db");
    let s = TestServer::start_on(&db, |_| {}).await;
    let id = s.upload(&small_map(), None).await;
    s.stop().await;

    let s = TestServer::start_on(&db, |c| c.max_cells = 100).await;
    assert_eq!(s.get(&format!("/maps/{id}")).await.status(), StatusCode::OK);
    // New uploads of that size are refused.
    let mut m = small_map();
    m["name"] = json!("another");
    assert_problem(s.post_json("/maps", &m).await, 422, "too_many_cells").await;
    s.stop().await;
}

#[tokio::test]
async fn shutdown_lets_an_in_flight_request_finish() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let s = TestServer::start(|_| {}).await;
    let body = small_map().to_string();
    let (head, tail) = body.split_at(body.len() / 2);
    let mut conn = tokio::net::TcpStream::connect(s.addr).await.unwrap();
    let request_head = format!(
        "POST /maps HTTP/1.1\r\nhost: test\r\ncontent-type: application/json\r\ncontent-length: {}\r\n\r\n{head}",
        body.len()
    );
    conn.write_all(request_head.as_bytes()).await.unwrap();
    conn.flush().await.unwrap();
    // The server is now inside the handler, waiting for the rest of the body.
    // Ask it to stop: it must finish this request before it exits.
    let addr = s.addr;
    let stopping = tokio::spawn(s.stop());
    tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    assert!(
        !stopping.is_finished(),
        "shutdown waits for the in-flight request"
    );
    // New connections are refused once shutdown has begun.
    assert!(tokio::net::TcpStream::connect(addr).await.is_err());
    conn.write_all(tail.as_bytes()).await.unwrap();
    let mut answer = vec![0u8; 256];
    let n = conn.read(&mut answer).await.unwrap();
    let answer = String::from_utf8_lossy(&answer[..n]).to_string();
    assert!(answer.starts_with("HTTP/1.1 201"), "{answer}");
    drop(conn);
    stopping.await.unwrap();
}

#[tokio::test]
async fn readiness_fails_when_the_database_is_gone() {
    let s = TestServer::start(|c| c.retry_after_secs = 3).await;
    s.handle.as_ref().unwrap().state.db.close().await;
    let res = s.get("/readyz").await;
    assert_eq!(res.headers()["retry-after"], "3");
    assert_problem(res, 503, "database_unavailable").await;
    // Liveness does not depend on the database.
    assert_eq!(s.get("/healthz").await.status(), StatusCode::OK);
    // Database-backed routes fail cleanly as problems.
    assert_problem(s.get("/maps").await, 500, "database").await;
}
