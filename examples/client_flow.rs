//! The README's flow as a Rust program, through the generated client
//! (crates/client): upload the paper map, plan with both algorithms, simulate
//! a fused flight with an unknown obstacle, delete the map.
//!
//! Start a server first (`cargo run --release -- serve`), then:
//!
//! ```sh
//! cargo run --example client_flow -- http://127.0.0.1:8080
//! ```
//! Set SKYPLAN_API_KEY when the server requires keys.

use serde_json::json;
use skyplan_client::{types, Client};

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let base = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "http://127.0.0.1:8080".into());
    let api = match std::env::var("SKYPLAN_API_KEY") {
        Ok(key) => {
            let mut headers = skyplan_client::reqwest::header::HeaderMap::new();
            headers.insert("authorization", format!("Bearer {key}").parse()?);
            let http = skyplan_client::reqwest::Client::builder()
                .default_headers(headers)
                .build()?;
            Client::new_with_client(&base, http)
        }
        Err(_) => Client::new(&base),
    };

    let map: types::MapSpec =
        serde_json::from_str(&std::fs::read_to_string("examples/paper/map.json")?)?;
    let created = api.create_map(&map).await?.into_inner();
    let id = created.id.to_string();
    println!(
        "map {id}: {}×{} cells, {} occupied, preprocessed in {} µs",
        created.width, created.height, created.processed.occupied, created.processed.preprocess_us
    );

    let mut improved_path = vec![];
    for algorithm in ["standard", "improved"] {
        let body: types::GlobalPlanBody = serde_json::from_value(json!({
            "map_id": id, "start": [0.5, 0.5], "goal": [49.5, 49.5], "algorithm": algorithm
        }))?;
        let plan = api.plan_global(&body).await?.into_inner();
        println!(
            "{algorithm:>8}: length {:.2}, {} turns, {} key nodes, min clearance {:.2}, {} µs",
            plan.length,
            plan.turns,
            plan.key_nodes.len(),
            plan.min_clearance,
            plan.planning_time_us
        );
        if algorithm == "improved" {
            improved_path = plan.path;
        }
    }

    // An obstacle the global planner did not know, on the improved path (Figure 11).
    let mid = serde_json::to_value(&improved_path[improved_path.len() / 2])?;
    let body: types::SimulateBody = serde_json::from_value(json!({
        "map_id": id, "start": [0.5, 0.5], "goal": [49.5, 49.5], "planner": "fusion",
        "unknown_obstacles": [{"type": "circle", "center": mid, "radius": 1.0}]
    }))?;
    let flight = api.simulate(&body).await?.into_inner();
    println!(
        "  fusion: {:?}, flown {:.2} in {:.0} s of flight, {} replans, computed in {} µs",
        flight.outcome,
        flight.flown_length,
        flight.flight_time,
        flight.replans,
        flight.compute_time_us
    );

    // Errors are typed problem documents.
    if let Err(skyplan_client::Error::ErrorResponse(p)) =
        api.get_map("0123456789abcdef0123456789abcdef").await
    {
        let p = p.into_inner();
        println!("   error: {} {} ({})", p.status, p.title, p.code);
    }

    api.delete_map(&id).await?;
    println!("deleted {id}");
    Ok(())
}
