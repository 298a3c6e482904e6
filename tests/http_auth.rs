//! Access control over real HTTP: Bearer keys, maps private to the key that
//! uploaded them, open operational routes.

mod common;

use common::{assert_problem, small_map, TestServer};
use reqwest::{Method, StatusCode};
use serde_json::{json, Value};

const A: &str = "key-alpha-0001";
const B: &str = "key-bravo-0002";

async fn keyed() -> TestServer {
    TestServer::start(|c| c.api_keys = Some(format!("{A},{B}"))).await
}

#[tokio::test]
async fn protected_routes_require_a_known_bearer_key() {
    let s = keyed().await;
    for (method, path) in [
        (Method::GET, "/maps"),
        (Method::POST, "/maps"),
        (Method::GET, "/maps/0123456789abcdef0123456789abcdef"),
        (Method::GET, "/maps/0123456789abcdef0123456789abcdef/grid"),
        (Method::DELETE, "/maps/0123456789abcdef0123456789abcdef"),
        (Method::POST, "/plan/global"),
    ] {
        for key in [None, Some("wrong-key")] {
            let res = s
                .request(method.clone(), path, key)
                .json(&small_map())
                .send()
                .await
                .unwrap();
            assert_eq!(
                res.headers()["www-authenticate"],
                "Bearer",
                "{method} {path}"
            );
            assert_problem(res, 401, "unauthorized").await;
        }
    }
    let res = s
        .request(Method::GET, "/maps", None)
        .header("authorization", format!("Basic {A}"))
        .send()
        .await
        .unwrap();
    assert_problem(res, 401, "unauthorized").await;
    s.stop().await;
}

#[tokio::test]
async fn operational_routes_are_open_without_a_key() {
    let s = keyed().await;
    for path in ["/healthz", "/readyz", "/metrics", "/openapi.json", "/docs/"] {
        assert_eq!(s.get(path).await.status(), StatusCode::OK, "{path}");
    }
    s.stop().await;
}

#[tokio::test]
async fn a_map_is_invisible_to_other_keys() {
    let s = keyed().await;
    let id = s.upload(&small_map(), Some(A)).await;

    // Owner sees it everywhere.
    let res = s
        .request(Method::GET, &format!("/maps/{id}"), Some(A))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::OK);
    let list: Value = s
        .request(Method::GET, "/maps", Some(A))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list["items"].as_array().unwrap().len(), 1);

    // The other key: 404 everywhere, empty list, cannot delete or plan.
    for path in [format!("/maps/{id}"), format!("/maps/{id}/grid")] {
        let res = s.request(Method::GET, &path, Some(B)).send().await.unwrap();
        assert_problem(res, 404, "map_not_found").await;
    }
    let list: Value = s
        .request(Method::GET, "/maps", Some(B))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list["items"], json!([]));
    let plan = json!({"map_id": id, "start": [0.5, 0.5], "goal": [19.5, 19.5]});
    let res = s
        .request(Method::POST, "/plan/global", Some(B))
        .json(&plan)
        .send()
        .await
        .unwrap();
    assert_problem(res, 404, "map_not_found").await;
    let res = s
        .request(Method::DELETE, &format!("/maps/{id}"), Some(B))
        .send()
        .await
        .unwrap();
    assert_problem(res, 404, "map_not_found").await;

    // B uploading the same body gets its own map with a different id.
    let id_b = s.upload(&small_map(), Some(B)).await;
    assert_ne!(id_b, id);
    let res = s
        .request(Method::POST, "/maps", Some(B))
        .json(&small_map())
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::OK, "B's retry finds B's map");

    // A's map survived B's delete attempt, and A can plan on it.
    let res = s
        .request(Method::POST, "/plan/global", Some(A))
        .json(&plan)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::OK);
    s.stop().await;
}

#[tokio::test]
async fn keys_can_come_from_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("keys.txt");
    std::fs::write(&file, format!("# team keys\n{A}\n")).unwrap();
    let s = TestServer::start(|c| c.api_keys_file = Some(file.clone())).await;
    let res = s
        .request(Method::GET, "/maps", Some(A))
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::OK);
    let res = s
        .request(Method::GET, "/maps", Some(B))
        .send()
        .await
        .unwrap();
    assert_problem(res, 401, "unauthorized").await;
    s.stop().await;
}
