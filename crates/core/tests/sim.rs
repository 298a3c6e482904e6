//! The closed-loop simulator and the fused planner on synthetic maps.

use skyplan_core::dwa::PlannerKind;
use skyplan_core::grid::OccupancyGrid;
use skyplan_core::map::{Coord, Obstacle};
use skyplan_core::params::VehicleParams;
use skyplan_core::preprocess::ProcessedMap;
use skyplan_core::sim::{simulate, Outcome, SimError, SimRequest};

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Obstacle {
    Obstacle::Polygon {
        vertices: vec![
            Coord::new(x0, y0),
            Coord::new(x1, y0),
            Coord::new(x1, y1),
            Coord::new(x0, y1),
        ],
    }
}

/// 30 × 30 km with two known blocks off the straight line.
fn blocks_map() -> ProcessedMap {
    ProcessedMap::from_grid(
        "blocks",
        OccupancyGrid::from_fn(30, 30, |i, j| {
            ((8..12).contains(&i) && (16..24).contains(&j))
                || ((18..22).contains(&i) && (4..12).contains(&j))
        }),
    )
}

/// A U open toward the start, across the straight line y = 15.
fn u_trap() -> Vec<Obstacle> {
    vec![
        rect(18.0, 10.0, 19.0, 20.0),
        rect(12.0, 10.0, 19.0, 11.0),
        rect(12.0, 19.0, 19.0, 20.0),
    ]
}

fn open_map() -> ProcessedMap {
    ProcessedMap::from_grid("open", OccupancyGrid::from_fn(30, 30, |_, _| false))
}

#[test]
fn fusion_and_dwa_arrive_on_a_known_map_without_collision() {
    let map = blocks_map();
    for planner in [PlannerKind::Fusion, PlannerKind::Dwa] {
        let r = simulate(
            &map,
            &SimRequest::new(Coord::new(2.0, 2.0), Coord::new(28.0, 28.0), planner),
        )
        .unwrap();
        assert_eq!(r.outcome, Outcome::Arrived, "{planner:?}");
        assert!(r.min_clearance_known > VehicleParams::default().radius);
        assert!(r.flown_length >= (26.0f64 * 26.0 * 2.0).sqrt() - req_tol());
        assert_eq!(r.trajectory.len(), r.steps + 1);
    }
}

#[test]
fn unknown_obstacle_on_the_global_path_is_avoided_with_clearance_above_the_radius() {
    let map = blocks_map();
    let req = SimRequest::new(
        Coord::new(2.0, 2.0),
        Coord::new(28.0, 28.0),
        PlannerKind::Fusion,
    );
    let known = simulate(&map, &req).unwrap();
    // a disc centred on the middle of the longest segment of the global path
    let path = &known.global_path;
    let (a, b) = path
        .windows(2)
        .map(|w| (w[0].to_point(), w[1].to_point()))
        .max_by(|x, y| (x.1 - x.0).norm().total_cmp(&(y.1 - y.0).norm()))
        .unwrap();
    let mid = a + (b - a) * 0.5;
    let mut req = req.clone();
    req.unknown_obstacles = vec![Obstacle::Circle {
        center: Coord::new(mid.x, mid.y),
        radius: 1.0,
    }];
    let r = simulate(&map, &req).unwrap();
    assert_eq!(r.outcome, Outcome::Arrived);
    let radius = VehicleParams::default().radius;
    assert!(
        r.min_clearance_unknown.unwrap() > radius,
        "{:?}",
        r.min_clearance_unknown
    );
    assert!(r.min_clearance_known > radius);
}

#[test]
fn u_trap_catches_standard_dwa_and_fusion_replans_out_of_it() {
    let map = open_map();
    let mut req = SimRequest::new(
        Coord::new(2.0, 15.0),
        Coord::new(28.0, 15.0),
        PlannerKind::Dwa,
    );
    req.unknown_obstacles = u_trap();
    req.max_steps = Some(6000);
    let dwa = simulate(&map, &req).unwrap();
    assert_ne!(dwa.outcome, Outcome::Arrived);
    assert_ne!(dwa.outcome, Outcome::Collision);
    req.planner = PlannerKind::Fusion;
    let fused = simulate(&map, &req).unwrap();
    assert_eq!(fused.outcome, Outcome::Arrived, "{:?}", fused.outcome);
    assert!(fused.replans >= 1);
    assert!(fused.min_clearance_unknown.unwrap() > VehicleParams::default().radius);
}

#[test]
fn rejects_bad_requests_naming_the_field() {
    let map = open_map();
    let mut req = SimRequest::new(
        Coord::new(2.0, 15.0),
        Coord::new(40.0, 15.0),
        PlannerKind::Dwa,
    );
    assert_eq!(
        simulate(&map, &req).unwrap_err().field().as_deref(),
        Some("goal")
    );
    req.goal = Coord::new(20.0, 15.0);
    req.unknown_obstacles = vec![Obstacle::Circle {
        center: Coord::new(5.0, 5.0),
        radius: -1.0,
    }];
    assert_eq!(
        simulate(&map, &req).unwrap_err().field().as_deref(),
        Some("unknown_obstacles[0].radius")
    );
    req.unknown_obstacles.clear();
    req.vehicle.v_max = f64::INFINITY;
    let e = simulate(&map, &req).unwrap_err();
    assert!(matches!(e, SimError::Param(_)));
    assert_eq!(e.field().as_deref(), Some("vehicle.v_max"));
}

#[test]
fn sim_request_json_fills_defaults_and_rejects_unknown_fields() {
    let r: SimRequest = serde_json::from_str(
        r#"{"start":[1,1],"goal":[5,5],"planner":"dwa","vehicle":{"v_max":0.05}}"#,
    )
    .unwrap();
    assert_eq!(r.planner, PlannerKind::Dwa);
    assert_eq!(r.vehicle.v_max, 0.05);
    assert!(
        serde_json::from_str::<SimRequest>(r#"{"start":[1,1],"goal":[5,5],"speed":1}"#).is_err()
    );
}

fn req_tol() -> f64 {
    skyplan_core::params::DwaParams::default().goal_tolerance
}

/// Found by schemathesis: an unknown obstacle reaching 1e12 km beyond the map
/// used to be sampled along its whole boundary (trillions of sensor samples,
/// a hung worker). Only the part the vehicle can sense is sampled now.
#[test]
fn unknown_obstacles_far_beyond_the_map_cost_only_their_part_near_it() {
    let map = open_map();
    let (w, h) = (map.spec.bounds.max.x(), map.spec.bounds.max.y());
    // A thin bar crossing the whole map from -1e12 to +1e12, away from start and goal.
    let bar = Obstacle::Polygon {
        vertices: vec![
            Coord::new(-1e12, h / 2.0),
            Coord::new(1e12, h / 2.0),
            Coord::new(1e12, h / 2.0 + 0.5),
            Coord::new(-1e12, h / 2.0 + 0.5),
        ],
    };
    let req = SimRequest {
        unknown_obstacles: vec![bar],
        max_steps: Some(5),
        ..SimRequest::new(
            Coord::new(1.5, 1.5),
            Coord::new(w - 1.5, 1.5),
            PlannerKind::Fusion,
        )
    };
    let r = simulate(&map, &req).expect("a bounded simulation");
    assert_eq!(r.steps, 5);

    // A disc of radius 1e12 drawn as a full arc contains the whole map: the
    // start is inside it, which is an input error, reported at once.
    let huge = Obstacle::Curve {
        start: Coord::new(-1e12, 0.0),
        segments: vec![skyplan_core::map::CurveSegment::Arc {
            center: Coord::new(0.0, 0.0),
            sweep: -std::f64::consts::TAU,
        }],
    };
    let req = SimRequest {
        unknown_obstacles: vec![huge],
        max_steps: Some(1),
        ..SimRequest::new(
            Coord::new(1.5, 1.5),
            Coord::new(w - 1.5, 1.5),
            PlannerKind::Fusion,
        )
    };
    assert!(matches!(
        simulate(&map, &req),
        Err(SimError::InvalidInput { .. })
    ));
}
