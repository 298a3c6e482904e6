//! Planner invariants on random grids, checked by brute force, and every
//! `PlanError` kind.

use proptest::prelude::*;
use skyplan_core::grid::OccupancyGrid;
use skyplan_core::map::Coord;
use skyplan_core::plan::{plan, Algorithm, Plan, PlanError, PlanRequest};
use skyplan_core::preprocess::ProcessedMap;
use skyplan_core::visibility::segment_square_distance;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, SQRT_2};

/// Brute-force distance from segment a–b (grid units, r = 1) to every occupied square.
fn brute_clearance(g: &OccupancyGrid, a: [f64; 2], b: [f64; 2]) -> f64 {
    let mut best = f64::INFINITY;
    for j in 0..g.height() as i64 {
        for i in 0..g.width() as i64 {
            if g.is_occupied(i, j) {
                best = best.min(segment_square_distance(a[0], a[1], b[0], b[1], i, j));
            }
        }
    }
    best
}

fn turn(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
    let (vx, vy) = (c[0] - b[0], c[1] - b[1]);
    (ux * vy - uy * vx).abs().atan2(ux * vx + uy * vy)
}

/// Independent Dijkstra over cell centres: a move is allowed iff its whole
/// segment keeps brute-force distance > D (so no corner cutting at D = 0).
fn brute_optimum(g: &OccupancyGrid, s: (usize, usize), t: (usize, usize), d: f64) -> f64 {
    let (w, h) = (g.width(), g.height());
    let mut dist = vec![f64::INFINITY; w * h];
    let mut heap = BinaryHeap::new();
    dist[s.1 * w + s.0] = 0.0;
    heap.push((Reverse((0.0f64).to_bits()), s));
    while let Some((Reverse(db), (i, j))) = heap.pop() {
        let dc = f64::from_bits(db);
        if dc > dist[j * w + i] {
            continue;
        }
        if (i, j) == t {
            return dc;
        }
        for di in -1i64..=1 {
            for dj in -1i64..=1 {
                if di == 0 && dj == 0 {
                    continue;
                }
                let (ni, nj) = (i as i64 + di, j as i64 + dj);
                if ni < 0 || nj < 0 || ni >= w as i64 || nj >= h as i64 {
                    continue;
                }
                let a = [i as f64 + 0.5, j as f64 + 0.5];
                let b = [ni as f64 + 0.5, nj as f64 + 0.5];
                if brute_clearance(g, a, b) <= d {
                    continue;
                }
                let nd = dc + if di != 0 && dj != 0 { SQRT_2 } else { 1.0 };
                let k = nj as usize * w + ni as usize;
                if nd < dist[k] {
                    dist[k] = nd;
                    heap.push((Reverse(nd.to_bits()), (ni as usize, nj as usize)));
                }
            }
        }
    }
    f64::INFINITY
}

fn check_invariants(g: &OccupancyGrid, req: &PlanRequest, p: &Plan) -> Result<(), TestCaseError> {
    let path: Vec<[f64; 2]> = p.path.iter().map(|c| c.0).collect();
    prop_assert_eq!(path[0], req.start.0);
    prop_assert_eq!(*path.last().unwrap(), req.goal.0);
    let (w, h) = (g.width() as f64, g.height() as f64);
    for q in &path {
        prop_assert!(
            q[0] >= 0.0 && q[0] <= w && q[1] >= 0.0 && q[1] <= h,
            "{:?} out of bounds",
            q
        );
    }
    let mut min_c = f64::INFINITY;
    let mut length = 0.0;
    for s in path.windows(2) {
        let c = brute_clearance(g, s[0], s[1]);
        prop_assert!(
            c > req.safety_distance,
            "edge {:?} clearance {} ≤ D {}",
            s,
            c,
            req.safety_distance
        );
        min_c = min_c.min(c);
        length += ((s[1][0] - s[0][0]).powi(2) + (s[1][1] - s[0][1]).powi(2)).sqrt();
    }
    if path.len() == 1 {
        min_c = brute_clearance(g, path[0], path[0]);
    }
    if min_c.is_finite() {
        prop_assert!(
            (p.min_clearance - min_c).abs() < 1e-9,
            "min_clearance {} vs {}",
            p.min_clearance,
            min_c
        );
    }
    prop_assert!((p.length - length).abs() < 1e-9);
    let mut max_turn = 0.0f64;
    for s in path.windows(3) {
        max_turn = max_turn.max(turn(s[0], s[1], s[2]));
    }
    if let Some(limit) = req.max_turn_angle {
        prop_assert!(
            max_turn <= limit + 1e-9,
            "turn {} > limit {}",
            max_turn,
            limit
        );
    }
    prop_assert!((p.max_turn_angle - max_turn).abs() < 1e-9);
    prop_assert_eq!(p.key_nodes.first(), p.path.first());
    prop_assert_eq!(p.key_nodes.last(), p.path.last());
    prop_assert!(p.key_nodes.len() == p.turns + 2 || (p.path.len() == 1 && p.key_nodes.len() == 1));
    Ok(())
}

fn centre(c: (u32, u32)) -> Coord {
    Coord::new(c.0 as f64 + 0.5, c.1 as f64 + 0.5)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn every_plan_is_in_bounds_clear_and_within_the_turn_limit(
        w in 3usize..18, h in 3usize..18, seed in any::<u64>(), density in 0.0f64..0.3,
        improved in any::<bool>(), d in prop_oneof![Just(0.0), Just(0.8), 0.0f64..1.6],
        limit in prop_oneof![Just(None), Just(Some(FRAC_PI_4)), (0.3f64..PI).prop_map(Some)],
        smoothing in any::<bool>(),
        s in (0u32..18, 0u32..18), t in (0u32..18, 0u32..18),
        offset in prop_oneof![Just((0.0, 0.0)), (-0.49f64..0.49, -0.49f64..0.49)],
    ) {
        let g = OccupancyGrid::pseudo_random(w, h, seed, density);
        let map = ProcessedMap::from_grid("t", g.clone());
        let s = (s.0 % w as u32, s.1 % h as u32);
        let t = (t.0 % w as u32, t.1 % h as u32);
        let algorithm = if improved { Algorithm::Improved } else { Algorithm::Standard };
        let start = centre(s);
        let goal = Coord::new(centre(t).x() + offset.0, centre(t).y() + offset.1);
        let mut req = PlanRequest::new(start, goal, algorithm);
        req.safety_distance = d;
        req.max_turn_angle = limit;
        req.smoothing = smoothing;
        match plan(&map, &req) {
            Ok(p) => check_invariants(&g, &req, &p)?,
            Err(PlanError::Unreachable { .. } | PlanError::Blocked { .. } | PlanError::TooClose { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    #[test]
    fn standard_length_equals_brute_force_optimum(
        w in 2usize..14, h in 2usize..14, seed in any::<u64>(), density in 0.0f64..0.35,
        d in prop_oneof![Just(0.0), Just(0.8), 0.0f64..2.0],
        s in (0u32..14, 0u32..14), t in (0u32..14, 0u32..14),
    ) {
        let g = OccupancyGrid::pseudo_random(w, h, seed, density);
        let map = ProcessedMap::from_grid("t", g.clone());
        let s = (s.0 % w as u32, s.1 % h as u32);
        let t = (t.0 % w as u32, t.1 % h as u32);
        let mut req = PlanRequest::new(centre(s), centre(t), Algorithm::Standard);
        req.safety_distance = d;
        match plan(&map, &req) {
            Ok(p) => {
                let truth = brute_optimum(&g, (s.0 as usize, s.1 as usize), (t.0 as usize, t.1 as usize), d);
                prop_assert!((p.length - truth).abs() < 1e-9, "length {} optimum {}", p.length, truth);
            }
            Err(PlanError::Unreachable { .. }) => {
                let truth = brute_optimum(&g, (s.0 as usize, s.1 as usize), (t.0 as usize, t.1 as usize), d);
                prop_assert!(truth.is_infinite(), "unreachable but optimum {}", truth);
            }
            Err(PlanError::Blocked { .. } | PlanError::TooClose { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    #[test]
    fn improved_never_beats_the_standard_optimum(
        w in 2usize..24, h in 2usize..24, seed in any::<u64>(), density in 0.0f64..0.35,
        s in (0u32..24, 0u32..24), t in (0u32..24, 0u32..24),
    ) {
        let g = OccupancyGrid::pseudo_random(w, h, seed, density);
        let map = ProcessedMap::from_grid("t", g);
        let s = (s.0 % w as u32, s.1 % h as u32);
        let t = (t.0 % w as u32, t.1 % h as u32);
        let mut std_req = PlanRequest::new(centre(s), centre(t), Algorithm::Standard);
        std_req.safety_distance = 0.0;
        let mut imp_req = PlanRequest::new(centre(s), centre(t), Algorithm::Improved);
        imp_req.safety_distance = 0.0;
        imp_req.smoothing = false;
        imp_req.max_turn_angle = None;
        match (plan(&map, &std_req), plan(&map, &imp_req)) {
            (Ok(a), Ok(b)) => {
                prop_assert!(b.length >= a.length - 1e-9, "improved {} < optimum {}", b.length, a.length);
                let k = b.obstacle_coefficient.unwrap();
                prop_assert!(k > 0.0 && k < 1.0);
                prop_assert!((b.heuristic_weight.unwrap() - (std::f64::consts::FRAC_PI_2 - k.atan())).abs() < 1e-12);
            }
            (Err(a), Err(b)) => prop_assert_eq!(a.code(), b.code()),
            (a, b) => prop_assert!(false, "standard {:?} vs improved {:?}", a.map(|p| p.length), b.map(|p| p.length)),
        }
    }
}

fn open_map() -> ProcessedMap {
    // A wall with a gap at the top, and a closed box around (15, 5).
    let g = OccupancyGrid::from_fn(20, 10, |i, j| {
        (i == 5 && j < 8)
            || ((13..=17).contains(&i) && (3..=7).contains(&j) && !(i == 15 && j == 5))
    });
    ProcessedMap::from_grid("errors", g)
}

fn req(start: [f64; 2], goal: [f64; 2]) -> PlanRequest {
    PlanRequest::new(Coord(start), Coord(goal), Algorithm::Improved)
}

#[test]
fn rejects_start_outside_the_bounds() {
    let e = plan(&open_map(), &req([-0.5, 0.5], [2.5, 2.5])).unwrap_err();
    assert!(
        matches!(
            e,
            PlanError::OutOfBounds {
                which: skyplan_core::plan::Endpoint::Start,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.field().as_deref(), Some("start"));
    let e = plan(&open_map(), &req([0.5, 0.5], [20.5, 2.5])).unwrap_err();
    assert_eq!(
        (e.code(), e.field().as_deref()),
        ("out_of_bounds", Some("goal"))
    );
}

#[test]
fn rejects_goal_in_an_occupied_cell() {
    let e = plan(&open_map(), &req([0.5, 0.5], [5.5, 2.5])).unwrap_err();
    assert_eq!((e.code(), e.field().as_deref()), ("blocked", Some("goal")));
    assert_eq!(e.to_string(), "goal: (5.5, 2.5) lies in an occupied cell");
}

#[test]
fn rejects_start_within_the_safety_distance() {
    // (4.5, 2.5) is 0.5 from the wall at column 5: fine for D = 0.4, too close for D = 0.8.
    let mut r = req([4.5, 2.5], [0.5, 0.5]);
    r.safety_distance = 0.4;
    assert!(plan(&open_map(), &r).is_ok());
    r.safety_distance = 0.8;
    match plan(&open_map(), &r).unwrap_err() {
        PlanError::TooClose {
            clearance,
            safety_distance,
            ..
        } => {
            assert_eq!((clearance, safety_distance), (0.5, 0.8));
        }
        e => panic!("{e}"),
    }
}

#[test]
fn reports_an_unreachable_goal() {
    // (15, 5) is free but enclosed.
    let mut r = req([0.5, 0.5], [15.5, 5.5]);
    r.safety_distance = 0.0;
    let e = plan(&open_map(), &r).unwrap_err();
    assert!(
        matches!(e, PlanError::Unreachable { nodes_expanded } if nodes_expanded > 10),
        "{e}"
    );
}

#[test]
fn stops_at_the_expansion_budget() {
    let mut r = req([0.5, 0.5], [9.5, 0.5]);
    r.max_expansions = 5;
    let e = plan(&open_map(), &r).unwrap_err();
    assert_eq!(
        e,
        PlanError::BudgetExceeded {
            nodes_expanded: 5,
            budget: 5
        }
    );
}

#[test]
fn stops_at_a_passed_deadline() {
    // A large open map with an unreachable goal would expand every cell; the
    // deadline (already passed) ends it at the first check.
    let g = OccupancyGrid::from_fn(300, 300, |i, j| {
        (i, j) != (299, 299) && (i >= 298 && j >= 298)
    });
    let map = ProcessedMap::from_grid("big", g);
    let mut r = req([0.5, 0.5], [299.5, 299.5]);
    r.safety_distance = 0.0;
    r.deadline = Some(std::time::Instant::now());
    let e = plan(&map, &r).unwrap_err();
    assert!(
        matches!(e, PlanError::DeadlineExceeded { nodes_expanded } if nodes_expanded < 90_000),
        "{e}"
    );
}

#[test]
fn rejects_invalid_parameters_naming_the_field() {
    let m = open_map();
    type Mutation = Box<dyn Fn(&mut PlanRequest)>;
    let cases: Vec<(&str, Mutation)> = vec![
        ("safety_distance", Box::new(|r| r.safety_distance = -0.1)),
        (
            "safety_distance",
            Box::new(|r| r.safety_distance = f64::NAN),
        ),
        ("max_turn_angle", Box::new(|r| r.max_turn_angle = Some(0.0))),
        ("max_turn_angle", Box::new(|r| r.max_turn_angle = Some(3.5))),
        (
            "max_turn_angle",
            Box::new(|r| r.max_turn_angle = Some(f64::INFINITY)),
        ),
        ("start", Box::new(|r| r.start = Coord::new(f64::NAN, 1.0))),
        (
            "goal",
            Box::new(|r| r.goal = Coord::new(1.0, f64::INFINITY)),
        ),
        ("max_expansions", Box::new(|r| r.max_expansions = 0)),
    ];
    for (field, mutate) in cases {
        let mut r = req([0.5, 0.5], [2.5, 2.5]);
        mutate(&mut r);
        let e = plan(&m, &r).unwrap_err();
        assert_eq!(
            (e.code(), e.field().as_deref()),
            ("invalid_parameter", Some(field)),
            "{e}"
        );
    }
}

#[test]
fn start_equal_to_goal_is_a_single_point_path() {
    let p = plan(&open_map(), &req([0.5, 0.5], [0.5, 0.5])).unwrap();
    assert_eq!(p.path, vec![Coord::new(0.5, 0.5)]);
    assert_eq!((p.length, p.turns), (0.0, 0));
}

#[test]
fn off_centre_endpoints_are_the_path_ends() {
    let mut r = req([0.2, 0.9], [19.7, 0.1]);
    r.safety_distance = 0.3;
    let p = plan(&open_map(), &r).unwrap();
    assert_eq!(p.path.first(), Some(&Coord::new(0.2, 0.9)));
    assert_eq!(p.path.last(), Some(&Coord::new(19.7, 0.1)));
    assert!(p.min_clearance > 0.3);
}

#[test]
fn standard_with_an_explicit_turn_limit_respects_it() {
    let mut r = PlanRequest::new(
        Coord::new(0.5, 0.5),
        Coord::new(9.5, 0.5),
        Algorithm::Standard,
    );
    r.safety_distance = 0.0;
    r.max_turn_angle = Some(FRAC_PI_4);
    let p = plan(&open_map(), &r).unwrap();
    assert!(p.max_turn_angle <= FRAC_PI_4 + 1e-9, "{}", p.max_turn_angle);
    r.max_turn_angle = None;
    let q = plan(&open_map(), &r).unwrap();
    assert!(p.length >= q.length - 1e-9);
}

#[test]
fn turn_limit_rules_out_a_corridor_that_needs_a_right_angle() {
    // The only way from (0, 0) to (6, 6): up the one-cell column 0, then
    // along the one-cell row 6, a 90° turn no diagonal can soften.
    let g = OccupancyGrid::from_fn(8, 8, |i, j| !(i == 0 && j <= 6 || j == 6 && i <= 6));
    let map = ProcessedMap::from_grid("corridor", g);
    let mut r = PlanRequest::new(
        Coord::new(0.5, 0.5),
        Coord::new(6.5, 6.5),
        Algorithm::Standard,
    );
    r.safety_distance = 0.0;
    r.smoothing = false;
    r.max_turn_angle = None;
    let free = plan(&map, &r).unwrap();
    assert!((free.max_turn_angle - FRAC_PI_2).abs() < 1e-9);
    assert!((free.length - 12.0).abs() < 1e-9);
    r.max_turn_angle = Some(FRAC_PI_4);
    assert!(matches!(plan(&map, &r), Err(PlanError::Unreachable { .. })));
}
