//! Standard A* (D = 0, no turn limit, no smoothing) against the Moving AI Lab
//! benchmark scenarios, whose optimal octile lengths (no corner cutting) were
//! computed by others: a sample of every map here, all of them behind `--ignored`.
//!
//! The data folder is `$SKYPLAN_MOVINGAI_DIR`, else `../shared/data/movingai`
//! beside the repository. A missing folder fails the test.

use skyplan_core::map::Coord;
use skyplan_core::movingai::{parse_map, parse_scen, Scenario};
use skyplan_core::plan::{Algorithm, PlanError, PlanRequest, Planner};
use skyplan_core::preprocess::ProcessedMap;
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

fn check(planner: &mut Planner, map: &ProcessedMap, s: &Scenario) -> Result<(), String> {
    let centre = |c: skyplan_core::grid::Cell| Coord::new(c.i as f64 + 0.5, c.j as f64 + 0.5);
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
