//! Standard A* (D = 0, no turn limit, no smoothing) against the Moving AI Lab
//! benchmark scenarios, whose optimal octile lengths (no corner cutting) were
//! computed by others: a sample of every map here, all of them behind `--ignored`.
//! The improved planner's invariants (turn limit, clearance) on the same
//! scenarios, checked from the returned path itself.
//!
//! The data folder is `$SKYPLAN_MOVINGAI_DIR`, else `../shared/data/movingai`
//! beside the repository. A missing folder fails the test.

use skyplan_core::grid::Cell;
use skyplan_core::map::Coord;
use skyplan_core::movingai::{parse_map, parse_scen, Scenario};
use skyplan_core::plan::{Algorithm, PlanError, PlanRequest, Planner};
use skyplan_core::preprocess::ProcessedMap;
use skyplan_core::smooth::turn_angle;
use std::path::{Path, PathBuf};

fn data_dir() -> PathBuf {
    let dir = std::env::var_os("SKYPLAN_MOVINGAI_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/movingai")
        });
    assert!(
        dir.is_dir(),
        "Moving AI data folder {} is missing (set SKYPLAN_MOVINGAI_DIR)",
        dir.display()
    );
    dir
}

/// Every (map file, scenario file) pair: top-level `X.map` with `X.map.scen`
/// and `v2/X.map.scen`.
fn pairs() -> Vec<(PathBuf, PathBuf)> {
    let dir = data_dir();
    let mut out = Vec::new();
    let mut maps: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "map"))
        .collect();
    maps.sort();
    for m in maps {
        let name = m.file_name().unwrap().to_str().unwrap().to_string();
        for scen in [
            dir.join(format!("{name}.scen")),
            dir.join("v2").join(format!("{name}.scen")),
        ] {
            if scen.is_file() {
                out.push((m.clone(), scen));
            }
        }
    }
    assert!(
        out.len() >= 12,
        "expected the 12 scenario files, found {}",
        out.len()
    );
    out
}

struct Outcome {
    checked: usize,
    mismatches: Vec<String>,
}

fn run(map_path: &Path, scen_path: &Path, stride: usize) -> Outcome {
    let map_text = std::fs::read_to_string(map_path).unwrap();
    let grid = parse_map(&map_text).unwrap_or_else(|e| panic!("{}: {e}", map_path.display()));
    let scens = parse_scen(&std::fs::read_to_string(scen_path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", scen_path.display()));
    assert!(!scens.is_empty());
    let map = ProcessedMap::from_grid("movingai", grid);
    let mut planner = Planner::new();
    let mut out = Outcome {
        checked: 0,
        mismatches: vec![],
    };
    for s in scens.iter().step_by(stride) {
        assert_eq!((s.map_width, s.map_height), (map.width(), map.height()));
        out.checked += 1;
        if let Err(msg) = check(&mut planner, &map, s) {
            out.mismatches
                .push(format!("{}: {msg}", scen_path.display()));
        }
    }
    out
}

/// The centre of a Moving AI cell in map coordinates (resolution 1, origin 0).
fn centre(c: Cell) -> Coord {
    Coord::new(c.i as f64 + 0.5, c.j as f64 + 0.5)
}

fn check(planner: &mut Planner, map: &ProcessedMap, s: &Scenario) -> Result<(), String> {
    let mut req = PlanRequest::new(centre(s.start), centre(s.goal), Algorithm::Standard);
    req.safety_distance = 0.0;
    req.max_turn_angle = None;
    req.smoothing = false;
    match planner.plan(map, &req) {
        Ok(p) if s.length_matches(p.length) => Ok(()),
        Ok(p) => Err(format!(
            "{:?}→{:?}: length {} expected {}",
            s.start, s.goal, p.length, s.optimal_length
        )),
        Err(PlanError::Unreachable { .. }) => {
            Err(format!("{:?}→{:?}: unreachable", s.start, s.goal))
        }
        Err(e) => Err(format!("{:?}→{:?}: {e}", s.start, s.goal)),
    }
}

fn run_all(stride: usize) {
    let mut total = 0;
    let mut bad = vec![];
    for (m, s) in pairs() {
        let o = run(&m, &s, stride);
        assert!(o.checked > 0);
        total += o.checked;
        bad.extend(o.mismatches);
    }
    assert!(
        bad.is_empty(),
        "{} of {total} scenarios mismatched:\n{}",
        bad.len(),
        bad.join("\n")
    );
    eprintln!("{total} Moving AI scenarios matched");
}

#[test]
fn standard_astar_matches_sampled_movingai_optima_on_every_map() {
    run_all(50);
}

#[test]
#[ignore = "runs all ~45,000 scenarios; use --release -- --ignored"]
fn standard_astar_matches_all_movingai_optima() {
    run_all(1);
}

/// The largest turn along the returned `path` (not the planner's figure).
fn max_turn(path: &[Coord]) -> f64 {
    path.windows(3)
        .map(|w| turn_angle(w[0].to_point(), w[1].to_point(), w[2].to_point()))
        .fold(0.0, f64::max)
}

/// Improved A* with smoothing at the paper's turn limit, for D = 0.8 (the
/// default) and D = 0, on every `stride`-th scenario of each map: a plan
/// keeps every turn within π/4 and clearance > D; the only refusals are a
/// start or goal too close to a wall for D.
fn improved_invariants(stride: usize) -> usize {
    let mut checked = 0;
    for (m, s) in pairs()
        .into_iter()
        .filter(|(_, s)| !s.starts_with(data_dir().join("v2")))
    {
        let grid = parse_map(&std::fs::read_to_string(&m).unwrap()).unwrap();
        let map = ProcessedMap::from_grid("movingai", grid);
        let scens = parse_scen(&std::fs::read_to_string(&s).unwrap()).unwrap();
        let mut planner = Planner::new();
        for sc in scens.iter().step_by(stride) {
            for d in [0.8, 0.0] {
                let mut req =
                    PlanRequest::new(centre(sc.start), centre(sc.goal), Algorithm::Improved);
                req.safety_distance = d;
                let what = format!("{}: {:?}→{:?} D {d}", m.display(), sc.start, sc.goal);
                match planner.plan(&map, &req) {
                    Ok(p) => {
                        checked += 1;
                        let turn = max_turn(&p.path);
                        assert!(
                            turn <= std::f64::consts::FRAC_PI_4 + 1e-9,
                            "{what}: a turn of {turn} rad along {} points",
                            p.path.len()
                        );
                        assert!(p.min_clearance > d, "{what}: clearance {}", p.min_clearance);
                        assert_eq!(p.path[0], req.start, "{what}");
                        assert_eq!(*p.path.last().unwrap(), req.goal, "{what}");
                    }
                    Err(PlanError::TooClose { .. }) if d > 0.0 => {}
                    // A corridor may be too narrow to turn round within π/4.
                    Err(PlanError::Unreachable { .. }) => {}
                    Err(e) => panic!("{what}: {e}"),
                }
            }
        }
    }
    checked
}

#[test]
fn improved_plans_keep_the_turn_limit_and_clearance_on_sampled_movingai_scenarios() {
    let checked = improved_invariants(97);
    assert!(checked > 200, "only {checked} plans checked");
}

#[test]
fn smoothing_does_not_cut_a_loop_the_turn_limit_needs() {
    // Found by the sweep above: the turn-limited search circles once to
    // turn round, and smoothing used to cut that loop (a zero-length
    // shortcut passed the turn checks), leaving a 90° turn.
    let m = data_dir().join("8room_000.map");
    let map = ProcessedMap::from_grid(
        "8room",
        parse_map(&std::fs::read_to_string(m).unwrap()).unwrap(),
    );
    let mut req = PlanRequest::new(
        Coord::new(63.5, 261.5),
        Coord::new(85.5, 294.5),
        Algorithm::Improved,
    );
    req.safety_distance = 0.0;
    let p = Planner::new().plan(&map, &req).unwrap();
    let turn = max_turn(&p.path);
    assert!(turn <= std::f64::consts::FRAC_PI_4 + 1e-9, "turn {turn}");
    assert!(p.max_turn_angle <= std::f64::consts::FRAC_PI_4 + 1e-9);
}

#[test]
fn wrong_length_would_be_caught() {
    // Guard against a vacuous tolerance: a path one straight move too long must fail.
    let (m, s) = pairs().into_iter().next().unwrap();
    let scens = parse_scen(&std::fs::read_to_string(&s).unwrap()).unwrap();
    let _ = m;
    let sc = scens.iter().find(|x| x.optimal_length > 10.0).unwrap();
    assert!(!sc.length_matches(sc.optimal_length + 1.0));
    assert!(!sc.length_matches(sc.optimal_length + 1e-3));
    assert!(sc.length_matches(sc.optimal_length));
}
