//! A session runs the same core code as the simulator: the ticks the core
//! simulator's vehicle saw (its poses, its previous command, the body-frame
//! detections its sensor model makes), fed to a `/plan/local` session, get
//! exactly the commands the simulator flew — bit for bit, automatic global
//! replans included.

mod ws_support;

use serde_json::{json, Value};
use skyplan_core::detection::{Pose, Velocity};
use skyplan_core::dwa::{unicycle, PlannerKind};
use skyplan_core::map::{Coord, MapLimits, MapSpec, Obstacle};
use skyplan_core::preprocess::preprocess;
use skyplan_core::sim::{simulate, Outcome, SimRequest};
use skyplan_core::Point;
use ws_support::*;

/// The simulator's sensor model for circles: body-frame circle detections
/// of the unknown circles within the sensor range.
fn sense(circles: &[(Point, f64)], pose: &Pose, range: f64) -> Vec<Value> {
    let inv = pose.isometry().inverse();
    circles
        .iter()
        .filter(|(c, r)| (c - pose.position()).norm() - r <= range)
        .map(|(c, r)| {
            let b = inv * c;
            json!({"kind": "circle", "x": b.x, "y": b.y, "radius": r, "frame": "body"})
        })
        .collect()
}

/// A frame a session sends after a `command` when the planner replanned on
/// its own: the new `ready`, or the `replan_failed` error.
fn is_replan_answer(v: &Value) -> bool {
    v["type"] == "ready" || (v["type"] == "error" && v["code"] == "replan_failed")
}

async fn replay(map: Value, start: [f64; 2], goal: [f64; 2], unknown: &[(f64, f64, f64)]) -> usize {
    let spec: MapSpec = serde_json::from_value(map.clone()).unwrap();
    let processed = preprocess(&spec, &MapLimits::default()).unwrap();
    let mut req = SimRequest::new(Coord(start), Coord(goal), PlannerKind::Fusion);
    req.unknown_obstacles = unknown
        .iter()
        .map(|&(x, y, r)| Obstacle::Circle {
            center: Coord::new(x, y),
            radius: r,
        })
        .collect();
    let sim = simulate(&processed, &req).unwrap();
    assert_eq!(
        sim.outcome,
        Outcome::Arrived,
        "the simulator itself arrives"
    );
    let circles: Vec<(Point, f64)> = unknown
        .iter()
        .map(|&(x, y, r)| (Point::new(x, y), r))
        .collect();

    let server = Server::start(|_| {}).await;
    let id = server.upload(&map, None).await;
    let mut ws = server.connect(None).await.unwrap();
    let p0 = sim.trajectory[0];
    send(
        &mut ws,
        json!({"type": "start", "map_id": id, "start": {"x": p0.x, "y": p0.y, "theta": p0.theta}, "goal": goal}),
    )
    .await;
    let ready = recv(&mut ws).await;
    assert_eq!(ready["type"], "ready", "{ready}");
    let path: Vec<Coord> = serde_json::from_value(ready["global_path"].clone()).unwrap();
    assert_eq!(path, sim.global_path, "same global path");
    let dt = ready["dt"].as_f64().unwrap();
    let range = req.params.sensor_range;

    let mut vel = Velocity::default();
    let mut replans = 0;
    for k in 0..=sim.steps {
        let pose = sim.trajectory[k];
        send(
            &mut ws,
            json!({"type": "tick", "seq": k + 1,
                "pose": {"x": pose.x, "y": pose.y, "theta": pose.theta},
                "velocity": {"v": vel.v, "omega": vel.omega},
                "detections": sense(&circles, &pose, range)}),
        )
        .await;
        let mut c = recv(&mut ws).await;
        while is_replan_answer(&c) {
            replans += 1;
            c = recv(&mut ws).await;
        }
        assert_eq!(c["type"], "command", "{c}");
        vel = Velocity::new(c["v"].as_f64().unwrap(), c["omega"].as_f64().unwrap());
        if k < sim.steps {
            let next = unicycle(pose, vel, dt);
            assert_eq!(
                next,
                sim.trajectory[k + 1],
                "step {k}: the session's command differs from the simulator's"
            );
        } else {
            assert_eq!(c["status"], "arrived", "the simulator arrived at this step");
        }
    }
    // A replan answered after the last command arrives before the close.
    send(&mut ws, json!({"type": "stop"})).await;
    loop {
        match futures::StreamExt::next(&mut ws).await {
            Some(Ok(tokio_tungstenite::tungstenite::Message::Text(t))) => {
                let v: Value = serde_json::from_str(t.as_str()).unwrap();
                assert!(is_replan_answer(&v), "{v}");
                replans += 1;
            }
            Some(Ok(tokio_tungstenite::tungstenite::Message::Close(_))) | None => break,
            _ => {}
        }
    }
    // The simulator counts replan attempts; the session answers each one,
    // with a `ready` or, when it found no path, a `replan_failed` error.
    assert_eq!(
        replans, sim.replans,
        "the session replanned when the simulator did"
    );
    server.stop().await;
    sim.replans
}

#[tokio::test]
async fn the_session_gives_the_simulators_commands_around_a_small_unknown_obstacle() {
    let map = circle_map("equiv", 30.0, &[(10.0, 18.0, 2.0), (20.0, 9.0, 2.5)]);
    replay(map, [2.5, 2.5], [27.5, 27.5], &[(15.0, 15.0, 0.6)]).await;
}

#[tokio::test]
async fn the_session_replans_when_the_simulator_does() {
    // A wide unknown wall of discs across the straight way: the fused
    // planner is blocked long enough to replan globally.
    let map = circle_map("equiv-replan", 30.0, &[]);
    let wall: Vec<(f64, f64, f64)> = (0..9)
        .map(|k| (9.0 + k as f64, 21.0 - k as f64, 0.7))
        .collect();
    let replans = replay(map, [3.5, 3.5], [26.5, 26.5], &wall).await;
    assert!(replans >= 1, "the scenario should make the planner replan");
}
