//! The same service code on PostgreSQL (sqlx `Any` driver, portable SQL).
//! Needs a server, so it is ignored by default:
//!
//! ```sh
//! SKYPLAN_TEST_POSTGRES_URL=postgres://postgres@127.0.0.1:5432/skyplan \
//!   cargo test --features postgres --test http_postgres -- --ignored
//! ```
#![cfg(feature = "postgres")]

mod common;

use common::{assert_problem, small_map, TestServer};
use reqwest::{Method, StatusCode};
use serde_json::{json, Value};

#[tokio::test]
#[ignore = "needs PostgreSQL: set SKYPLAN_TEST_POSTGRES_URL"]
async fn the_same_code_serves_postgresql() {
    let url = std::env::var("SKYPLAN_TEST_POSTGRES_URL").expect("SKYPLAN_TEST_POSTGRES_URL");
    let unused = std::path::Path::new("/nonexistent");
    let start = || TestServer::start_on(unused, |c| c.database_url = url.clone());

    let s = start().await;
    // A fresh map per run (the database outlives the test).
    let mut map = small_map();
    map["name"] = json!(format!("pg {}", uuid::Uuid::new_v4()));
    let res = s.post_json("/maps", &map).await;
    assert_eq!(res.status(), StatusCode::CREATED);
    let id = res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    assert_eq!(
        s.post_json("/maps", &map).await.status(),
        StatusCode::OK,
        "idempotent retry"
    );
    let r: Value = s.get("/readyz").await.json().await.unwrap();
    assert_eq!(r["status"], "ready");
    s.stop().await;

    // After a restart: listed, rebuilt, plannable, deletable.
    let s = start().await;
    let mut found = false;
    let mut path = "/maps?limit=2".to_string();
    loop {
        let page: Value = s.get(&path).await.json().await.unwrap();
        found |= page["items"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m["id"] == json!(id));
        match page["next_cursor"].as_str() {
            Some(c) => path = format!("/maps?limit=2&cursor={c}"),
            None => break,
        }
    }
    assert!(found, "the map is listed after a restart");
    let plan = json!({"map_id": id, "start": [0.5, 0.5], "goal": [19.5, 19.5]});
    assert_eq!(
        s.post_json("/plan/global", &plan).await.status(),
        StatusCode::OK
    );
    let res = s
        .request(Method::DELETE, &format!("/maps/{id}"), None)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::NO_CONTENT);
    assert_problem(s.get(&format!("/maps/{id}")).await, 404, "map_not_found").await;
    s.stop().await;
}
