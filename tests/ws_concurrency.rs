//! 50 sessions at once on 50 different maps, each with its own unknown
//! obstacle: all arrive, and each gets exactly the commands it gets when
//! flown alone, so no session's map, detections or state reach another.

mod ws_support;

use serde_json::json;
use skyplan_core::detection::Pose;
use std::sync::Arc;
use ws_support::*;

struct Case {
    map_id: String,
    goal: [f64; 2],
    hidden_r: f64,
}

/// The commands of one flight as comparable numbers (v, ω, status).
fn signature(f: &Flown) -> Vec<(u64, u64, String)> {
    f.commands
        .iter()
        .map(|c| {
            (
                c["v"].as_f64().unwrap().to_bits(),
                c["omega"].as_f64().unwrap().to_bits(),
                c["status"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

async fn fly_case(server: &Server, case: &Case) -> (String, Flown) {
    let mut ws = server.connect(None).await.unwrap();
    let s = Pose::new(2.5, 2.5, 0.3);
    send(
        &mut ws,
        json!({"type": "start", "map_id": case.map_id, "start": {"x": s.x, "y": s.y, "theta": s.theta}, "goal": case.goal}),
    )
    .await;
    let ready = recv(&mut ws).await;
    assert_eq!(ready["type"], "ready", "{ready}");
    let path = path_of(&ready["global_path"]);
    let [x, y] = along(&path, 0.5);
    let hidden = Hidden {
        x,
        y,
        r: case.hidden_r,
    };
    let flown = fly(
        &mut ws,
        s,
        ready["dt"].as_f64().unwrap(),
        &[hidden],
        3.0,
        4000,
    )
    .await;
    send(&mut ws, json!({"type": "stop"})).await;
    assert_eq!(recv_close(&mut ws).await.0, 1000);
    (ready["session_id"].as_str().unwrap().to_string(), flown)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_concurrent_sessions_on_different_maps_do_not_cross_talk() {
    let server = Arc::new(Server::start(|_| {}).await);
    let mut cases = Vec::new();
    for k in 0..50 {
        let side = 16.0 + (k % 5) as f64 * 2.0;
        let c = 5.0 + (k % 7) as f64;
        let map = circle_map(
            &format!("m{k}"),
            side,
            &[(c, side - c, 1.5), (side / 2.0 + 2.0, 4.0, 1.0)],
        );
        let map_id = server.upload(&map, None).await;
        cases.push(Case {
            map_id,
            goal: [side - 2.5, side - 2.5],
            hidden_r: 0.3 + 0.01 * k as f64,
        });
    }
    let cases = Arc::new(cases);
    let tasks: Vec<_> = (0..cases.len())
        .map(|k| {
            let (server, cases) = (server.clone(), cases.clone());
            tokio::spawn(async move { fly_case(&server, &cases[k]).await })
        })
        .collect();
    let mut together = Vec::new();
    for t in tasks {
        together.push(t.await.unwrap());
    }
    let mut ids: Vec<&String> = together.iter().map(|(id, _)| id).collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), 50, "session ids are unique");
    for (k, (_, f)) in together.iter().enumerate() {
        assert!(f.arrived, "case {k} did not arrive");
        assert!(
            f.min_hidden_clearance > 0.2,
            "case {k} touched its obstacle"
        );
    }
    // Each session alone gets the very same commands.
    for k in (0..50).step_by(10) {
        let (_, alone) = fly_case(&server, &cases[k]).await;
        assert_eq!(
            signature(&alone),
            signature(&together[k].1),
            "case {k} differs when flown alone"
        );
    }
    Arc::try_unwrap(server).ok().unwrap().stop().await;
}
