//! Criterion benchmarks of the local planner on the paper map
//! (examples/paper/map.json): one DWA step with 20 × 40 samples, a 3 s
//! horizon at Δt = 0.1 and 50 detections; and a whole fused mission.
//!
//! `cargo bench -p skyplan-core --bench dwa`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use skyplan_core::detection::{Detection, ObstacleMemory, Pose, Velocity};
use skyplan_core::dwa::{DwaPlanner, PlannerKind, StepInput};
use skyplan_core::fusion::FusedPlanner;
use skyplan_core::map::{Coord, MapLimits, MapSpec};
use skyplan_core::params::{DwaParams, VehicleParams};
use skyplan_core::preprocess::{preprocess, ProcessedMap};
use skyplan_core::sim::{simulate, SimRequest};
use skyplan_core::Point;

fn paper_map() -> ProcessedMap {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/paper/map.json"
    ))
    .expect("examples/paper/map.json");
    let spec: MapSpec = serde_json::from_str(&text).expect("map JSON");
    preprocess(&spec, &MapLimits::default()).expect("paper map")
}

/// 50 point detections within 3 km of (12, 16): an arc of 25 points 1.5 km
/// ahead and a scatter of 25 around.
fn detections(pose: &Pose) -> Vec<Detection> {
    let mut out = Vec::new();
    for k in 0..25 {
        let a = pose.theta - 0.6 + 1.2 * k as f64 / 24.0;
        out.push(Detection::point(
            pose.x + 1.5 * a.cos(),
            pose.y + 1.5 * a.sin(),
        ));
    }
    let mut s = 0x9e3779b97f4a7c15u64;
    while out.len() < 50 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let a = (s >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU;
        let r = 0.8 + 2.2 * ((s >> 3) & 0xff) as f64 / 255.0;
        out.push(Detection::point(pose.x + r * a.cos(), pose.y + r * a.sin()));
    }
    out
}

fn bench(c: &mut Criterion) {
    let map = paper_map();
    let vehicle = VehicleParams::default();
    let params = DwaParams {
        dt: 0.1,
        horizon: 3.0,
        n_v: 20,
        n_omega: 40,
        ..DwaParams::default()
    };
    // between the obstacles of the paper map, heading north-east at 30 m/s
    let pose = Pose::new(14.0, 14.5, 0.8);
    let velocity = Velocity::new(0.03, 0.02);
    let dets = detections(&pose);
    let mut memory = ObstacleMemory::new(params.expansion_distance, None);
    for (k, d) in dets.iter().enumerate() {
        memory.insert(d.to_world(&pose, k).unwrap(), 0.0);
    }
    let mut dwa = DwaPlanner::new(vehicle, params);
    let input = StepInput {
        pose,
        velocity,
        target: Point::new(22.5, 29.5),
        target_is_goal: false,
        obstacles: memory.capsules(),
        kind: PlannerKind::Fusion,
    };
    c.bench_function("dwa_step_20x40_3s_50_detections", |b| {
        b.iter(|| black_box(dwa.step(&map, black_box(&input))))
    });
    let input_std = StepInput {
        kind: PlannerKind::Dwa,
        ..input
    };
    c.bench_function("dwa_step_standard_20x40_3s_50_detections", |b| {
        b.iter(|| black_box(dwa.step(&map, black_box(&input_std))))
    });
    // the same through the fused planner: 50 raw detections per tick
    // (transform, memory de-duplication, gap rule) + subgoal logic + step
    let keys = [
        Coord::new(0.5, 0.5),
        Coord::new(22.5, 29.5),
        Coord::new(49.5, 49.5),
    ];
    let mut fused = FusedPlanner::new(vehicle, params, &keys, &keys);
    c.bench_function("fused_tick_20x40_3s_50_detections", |b| {
        b.iter(|| black_box(fused.step(&map, pose, velocity, black_box(&dets))))
    });

    let mut g = c.benchmark_group("mission");
    g.sample_size(10);
    let req = SimRequest::new(
        Coord::new(0.5, 0.5),
        Coord::new(49.5, 49.5),
        PlannerKind::Fusion,
    );
    g.bench_function("fused_mission_paper_map_default_params", |b| {
        b.iter(|| black_box(simulate(&map, black_box(&req)).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
