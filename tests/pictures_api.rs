//! GET /maps/{id}/render.svg over HTTP: overlays, determinism, errors.

mod common;

use common::{assert_problem, small_map, TestServer};

fn paper() -> serde_json::Value {
    common::paper_map()
}

#[tokio::test]
async fn renders_plans_corridor_and_a_fused_flight_on_the_paper_map() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&paper(), None).await;
    let unknown = r#"[{"type":"circle","center":[24,24],"radius":1}]"#;
    let path = format!(
        "/maps/{id}/render.svg?start=0.5,0.5&goal=49.5,49.5&plan=standard,improved&corridor=true&simulate=fusion&unknown={}",
        unknown.replace('"', "%22").replace('[', "%5B").replace(']', "%5D").replace('{', "%7B").replace('}', "%7D").replace(',', "%2C").replace(':', "%3A")
    );
    let res = s.get(&path).await;
    assert_eq!(res.status(), 200);
    assert_eq!(res.headers()["content-type"], "image/svg+xml");
    let svg = res.text().await.unwrap();
    assert!(svg.starts_with("<svg "));
    // Two plans and the flight, each with its own legend entry.
    assert_eq!(svg.matches(r#"class="path""#).count(), 3, "{svg}");
    assert_eq!(svg.matches(r#"class="legend-entry""#).count(), 3);
    assert!(
        svg.contains("standard A*") && svg.contains("improved A*") && svg.contains("fused flight")
    );
    assert!(svg.contains(r#"id="unknown""#), "unknown obstacles drawn");
    assert!(
        svg.contains(r#"stroke-opacity="0.15""#),
        "safety corridor shaded"
    );

    // Same request, same bytes.
    let again = s.get(&path).await.text().await.unwrap();
    assert_eq!(svg, again);
}

#[tokio::test]
async fn renders_the_bare_map_without_a_mission() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&small_map(), None).await;
    let res = s.get(&format!("/maps/{id}/render.svg")).await;
    assert_eq!(res.status(), 200);
    let svg = res.text().await.unwrap();
    assert!(svg.contains(r#"<g id="occupied""#) && svg.contains(r#"<g id="uploaded""#));
    assert_eq!(svg.matches(r#"class="path""#).count(), 0);
}

#[tokio::test]
async fn rejects_bad_overlay_parameters_naming_them() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&small_map(), None).await;
    for (query, field) in [
        ("plan=astar&start=0.5,0.5&goal=19.5,19.5", "plan"),
        ("plan=standard&goal=19.5,19.5", "start"),
        ("plan=standard&start=0.5,0.5", "goal"),
        ("plan=standard&start=a,b&goal=19.5,19.5", "start"),
        ("simulate=rrt&start=0.5,0.5&goal=19.5,19.5", "simulate"),
        (
            "simulate=fusion&start=0.5,0.5&goal=19.5,19.5&unknown=nope",
            "unknown",
        ),
        (
            "plan=standard&start=0.5,0.5&goal=19.5,19.5&safety_distance=-1",
            "safety_distance",
        ),
    ] {
        let res = s.get(&format!("/maps/{id}/render.svg?{query}")).await;
        let body = assert_problem(res, 400, "invalid_query").await;
        assert_eq!(body["field"], field, "{query}: {body}");
    }
    let res = s.get(&format!("/maps/{id}/render.svg?colour=red")).await;
    assert_problem(res, 400, "invalid_query").await;
}

#[tokio::test]
async fn unknown_map_and_blocked_start_are_problems() {
    let s = TestServer::start(|_| {}).await;
    let res = s
        .get("/maps/0123456789abcdef0123456789abcdef/render.svg")
        .await;
    assert_problem(res, 404, "map_not_found").await;
    let id = s.upload(&small_map(), None).await;
    let res = s
        .get(&format!(
            "/maps/{id}/render.svg?plan=improved&start=6.5,6.5&goal=19.5,19.5"
        ))
        .await;
    assert_problem(res, 422, "blocked").await;
}

/// Found by schemathesis: a flight whose start is outside the map was a 503
/// "busy"; it is an input error.
#[tokio::test]
async fn a_flight_from_outside_the_map_is_a_client_error_not_a_busy_server() {
    let s = TestServer::start(|_| {}).await;
    let id = s.upload(&small_map(), None).await;
    let res = s
        .get(&format!(
            "/maps/{id}/render.svg?simulate=fusion&start=-5,0.5&goal=19.5,19.5"
        ))
        .await;
    let body = assert_problem(res, 422, "invalid_body").await;
    assert_eq!(body["field"], "start", "{body}");
}
