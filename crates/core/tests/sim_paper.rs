//! The simulator on the paper's map (examples/paper/map.json, Figure 9) and
//! the examples/paper cases: unknown obstacles on the global path (Figure
//! 11) and a U-shaped trap across the straight line to the goal.

use skyplan_core::dwa::PlannerKind;
use skyplan_core::map::{Coord, MapLimits, MapSpec, Obstacle};
use skyplan_core::params::VehicleParams;
use skyplan_core::preprocess::{preprocess, ProcessedMap};
use skyplan_core::sim::{simulate, Outcome, SimRequest};

fn read(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/../../examples/paper/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap_or_else(|e| panic!("examples/paper/{name}: {e}"))
}

fn paper_map() -> ProcessedMap {
    let spec: MapSpec = serde_json::from_str(&read("map.json")).unwrap();
    preprocess(&spec, &MapLimits::default()).unwrap()
}

fn request(planner: PlannerKind, unknown: Option<&str>) -> SimRequest {
    let mut r = SimRequest::new(Coord::new(0.5, 0.5), Coord::new(49.5, 49.5), planner);
    if let Some(f) = unknown {
        r.unknown_obstacles = serde_json::from_str::<Vec<Obstacle>>(&read(f)).unwrap();
    }
    r
}

/// Every examples/paper file holding unknown obstacles.
fn cases() -> Vec<String> {
    let dir = format!("{}/../../examples/paper", env!("CARGO_MANIFEST_DIR"));
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".json") && (n.starts_with("unknown") || n.starts_with("trap")))
        .collect();
    v.sort();
    assert!(v.len() >= 2, "{v:?}");
    v
}

#[test]
fn fusion_arrives_without_collision_on_every_paper_case() {
    let map = paper_map();
    let radius = VehicleParams::default().radius;
    let known = simulate(&map, &request(PlannerKind::Fusion, None)).unwrap();
    assert_eq!(known.outcome, Outcome::Arrived);
    assert!(known.min_clearance_known > radius);
    for case in cases() {
        let r = simulate(&map, &request(PlannerKind::Fusion, Some(&case))).unwrap();
        assert_eq!(r.outcome, Outcome::Arrived, "{case}");
        assert!(r.min_clearance_known > radius, "{case}");
        assert!(r.min_clearance_unknown.unwrap() > radius, "{case}");
    }
}

#[test]
fn fusion_flies_shorter_than_standard_dwa_on_the_paper_map() {
    let map = paper_map();
    let fused = simulate(&map, &request(PlannerKind::Fusion, None)).unwrap();
    let dwa = simulate(&map, &request(PlannerKind::Dwa, None)).unwrap();
    assert_eq!(dwa.outcome, Outcome::Arrived);
    assert!(fused.flown_length < dwa.flown_length);
}

#[test]
fn standard_dwa_is_caught_by_the_trap_and_fusion_is_not() {
    let map = paper_map();
    for case in cases().iter().filter(|c| c.starts_with("trap")) {
        let mut dwa = request(PlannerKind::Dwa, Some(case));
        dwa.max_steps = Some(6000);
        let r = simulate(&map, &dwa).unwrap();
        assert_ne!(r.outcome, Outcome::Arrived, "{case}");
        let f = simulate(&map, &request(PlannerKind::Fusion, Some(case))).unwrap();
        assert_eq!(f.outcome, Outcome::Arrived, "{case}");
    }
}
