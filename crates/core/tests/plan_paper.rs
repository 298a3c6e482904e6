//! The paper scenario (section 6.1, Figure 9): a 50 × 50 km map at 1 km
//! resolution, start (0.5, 0.5), goal (49.5, 49.5), D = 0.8, turn limit π/4.
//! Figure 5 reports improved A* + smoothing 4.1 % shorter than standard A*
//! (72.07 vs 75.15 km), with fewer turns and a safety margin.

use skyplan_core::map::{Coord, MapLimits, MapSpec};
use skyplan_core::plan::{plan, Algorithm, PlanRequest};
use skyplan_core::preprocess::preprocess;
use skyplan_core::visibility::segment_square_distance;
use std::f64::consts::FRAC_PI_4;

fn paper_map() -> skyplan_core::preprocess::ProcessedMap {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/paper/map.json");
    let text = std::fs::read_to_string(path).expect("examples/paper/map.json");
    let spec: MapSpec = serde_json::from_str(&text).expect("valid map JSON");
    preprocess(&spec, &MapLimits::default()).expect("preprocesses")
}

fn brute_min_clearance(map: &skyplan_core::preprocess::ProcessedMap, path: &[Coord]) -> f64 {
    let g = &map.grid;
    let mut best = f64::INFINITY;
    for s in path.windows(2) {
        for j in 0..g.height() as i64 {
            for i in 0..g.width() as i64 {
                if g.is_occupied(i, j) {
                    let d = segment_square_distance(s[0].x(), s[0].y(), s[1].x(), s[1].y(), i, j);
                    best = best.min(d);
                }
            }
        }
    }
    best
}

#[test]
fn paper_map_covers_a_fifth_to_a_third_of_the_area() {
    let m = paper_map();
    assert_eq!((m.width(), m.height()), (50, 50));
    let f = m.occupied() as f64 / 2500.0;
    assert!((0.2..=0.3).contains(&f), "occupied fraction {f}");
    assert!(m.polygons.iter().any(|p| p.from_arc) && m.polygons.iter().any(|p| p.was_concave));
}

#[test]
fn improved_astar_is_clearly_shorter_smoother_and_safe_on_the_paper_map() {
    let m = paper_map();
    let (s, g) = (Coord::new(0.5, 0.5), Coord::new(49.5, 49.5));
    let standard = plan(&m, &PlanRequest::new(s, g, Algorithm::Standard)).unwrap();
    let improved = plan(&m, &PlanRequest::new(s, g, Algorithm::Improved)).unwrap();
    eprintln!(
        "standard {:.4} km, {} turns; improved {:.4} km, {} turns, K {:.4}, {} µs",
        standard.length,
        standard.turns,
        improved.length,
        improved.turns,
        improved.obstacle_coefficient.unwrap(),
        improved.planning_time_us
    );
    // Clearly shorter: at least 2 % (the paper reports 4.1 %).
    assert!(
        improved.length < 0.98 * standard.length,
        "improved {} vs standard {}",
        improved.length,
        standard.length
    );
    assert!(improved.turns < standard.turns);
    assert!(improved.max_turn_angle <= FRAC_PI_4 + 1e-9);
    for p in [&standard, &improved] {
        let c = brute_min_clearance(&m, &p.path);
        assert!(c > 0.8, "{:?} clearance {c}", p.algorithm);
        assert!((c - p.min_clearance).abs() < 1e-9);
    }
    assert_eq!(improved.key_nodes.len(), improved.turns + 2);
}
