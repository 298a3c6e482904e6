//! Global planner benchmarks. Run with `cargo bench -p skyplan-core --bench astar`.
//!
//! 1. Standard A* (D = 0, no turn limit, no smoothing) against
//!    `pathfinding::directed::astar::astar` on the 512 × 512 Moving AI maps,
//!    same model for both: 8-connected, straight 1 / diagonal √2 (f64), no
//!    corner cutting, octile heuristic. A fixed sample of 20 scenarios per map,
//!    evenly spaced through the file (so through the length buckets); every
//!    length is asserted equal (and equal to the listed optimum) before timing.
//!    One iteration = the 20 queries; per-query time = iteration / 20.
//!    `skyplan_plan` is the full `Planner::plan` (validation, search, path
//!    assembly, exact min clearance); `skyplan_search` the bare search.
//! 2. Improved A* + Floyd smoothing (and standard A*) on the paper map.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pathfinding::num_traits::Zero;
use skyplan_core::astar::{SearchParams, SearchSpace, Weighting};
use skyplan_core::grid::{Cell, OccupancyGrid};
use skyplan_core::map::{Coord, MapLimits, MapSpec};
use skyplan_core::movingai::{parse_map, parse_scen, Scenario};
use skyplan_core::plan::{Algorithm, PlanRequest, Planner};
use skyplan_core::preprocess::{preprocess, ProcessedMap};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

const SAMPLE: usize = 20;
const MAPS: [&str; 6] = [
    "random512-10-0",
    "random512-40-0",
    "maze512-1-0",
    "maze512-32-0",
    "8room_000",
    "Berlin_0_512",
];

fn data_dir() -> PathBuf {
    let dir = std::env::var_os("SKYPLAN_MOVINGAI_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/movingai")
        });
    assert!(dir.is_dir(), "Moving AI folder {} missing", dir.display());
    dir
}

/// f64 path cost with a total order, for `pathfinding`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cost(f64);
impl Eq for Cost {}
impl PartialOrd for Cost {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cost {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}
impl std::ops::Add for Cost {
    type Output = Cost;
    fn add(self, o: Cost) -> Cost {
        Cost(self.0 + o.0)
    }
}
impl Zero for Cost {
    fn zero() -> Self {
        Cost(0.0)
    }
    fn is_zero(&self) -> bool {
        self.0 == 0.0
    }
}

use skyplan_core::moves::DIRS;

/// The same grid model through `pathfinding::astar` (no allocation in the
/// successor function: a fixed array, filtered).
fn pathfinding_length(g: &OccupancyGrid, s: Cell, t: Cell) -> Option<f64> {
    pathfinding_search(g, s, t).map(|(c, _)| c)
}

/// Length and expansions (calls of the successor function) of
/// `pathfinding::astar`.
fn pathfinding_search(g: &OccupancyGrid, s: Cell, t: Cell) -> Option<(f64, usize)> {
    let free = |i: i32, j: i32| !g.is_occupied(i as i64, j as i64);
    let (ti, tj) = (t.i as i32, t.j as i32);
    let expanded = std::cell::Cell::new(0usize);
    pathfinding::directed::astar::astar(
        &(s.i as i32, s.j as i32),
        |&(i, j)| {
            expanded.set(expanded.get() + 1);
            DIRS.map(|(di, dj)| {
                let (ni, nj) = (i + di, j + dj);
                let ok = free(ni, nj) && (di == 0 || dj == 0 || (free(ni, j) && free(i, nj)));
                ok.then_some((
                    (ni, nj),
                    Cost(if di != 0 && dj != 0 {
                        std::f64::consts::SQRT_2
                    } else {
                        1.0
                    }),
                ))
            })
            .into_iter()
            .flatten()
        },
        |&(i, j)| {
            let (di, dj) = ((i - ti).abs() as f64, (j - tj).abs() as f64);
            Cost((di - dj).abs() + std::f64::consts::SQRT_2 * di.min(dj))
        },
        |&p| p == (ti, tj),
    )
    .map(|(_, c)| (c.0, expanded.get()))
}

fn request(s: &Scenario) -> PlanRequest {
    let c = |c: Cell| Coord::new(c.i as f64 + 0.5, c.j as f64 + 0.5);
    let mut r = PlanRequest::new(c(s.start), c(s.goal), Algorithm::Standard);
    r.safety_distance = 0.0;
    r.max_turn_angle = None;
    r.smoothing = false;
    r
}

fn search_params(s: &Scenario) -> SearchParams {
    SearchParams {
        start: s.start,
        goal: s.goal,
        safety_distance: 0.0,
        max_turn_steps: None,
        weighting: Weighting::Standard,
        max_expansions: usize::MAX,
        deadline: None,
    }
}

fn movingai(c: &mut Criterion) {
    let dir = data_dir();
    for name in MAPS {
        let text = std::fs::read_to_string(dir.join(format!("{name}.map"))).unwrap();
        let grid = parse_map(&text).unwrap();
        let all =
            parse_scen(&std::fs::read_to_string(dir.join(format!("{name}.map.scen"))).unwrap())
                .unwrap();
        let sample: Vec<Scenario> = (0..SAMPLE)
            .map(|k| all[k * all.len() / SAMPLE].clone())
            .collect();
        let map = ProcessedMap::from_grid(name, grid.clone());
        let mut planner = Planner::new();
        let mut space = SearchSpace::new();
        let (mut ours_expanded, mut theirs_expanded) = (0, 0);
        for s in &sample {
            let ours = planner.plan(&map, &request(s)).unwrap().length;
            let out = space
                .search(&map.grid, &map.clearance, &search_params(s))
                .unwrap();
            let bare = out.cost;
            let (theirs, expanded) = pathfinding_search(&grid, s.start, s.goal).unwrap();
            ours_expanded += out.nodes_expanded;
            theirs_expanded += expanded;
            assert!(
                s.length_matches(ours),
                "{name}: {ours} vs listed {}",
                s.optimal_length
            );
            assert!(
                (ours - theirs).abs() < 1e-9 && (bare - theirs).abs() < 1e-9,
                "{name}: {ours} / {bare} vs pathfinding {theirs}"
            );
        }
        // Interleaved rounds (robust to the load of a shared machine): the
        // best of 5 per side, per query.
        let (mut ours_best, mut theirs_best) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..5 {
            let t = Instant::now();
            for s in &sample {
                black_box(planner.plan(&map, &request(s)).unwrap().length);
            }
            ours_best = ours_best.min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            for s in &sample {
                black_box(pathfinding_length(&grid, s.start, s.goal).unwrap());
            }
            theirs_best = theirs_best.min(t.elapsed().as_secs_f64());
        }
        eprintln!(
            "interleaved {name}: skyplan_plan {:.1} µs/query, pathfinding {:.1} µs/query, ratio {:.2}; \
             expansions/query skyplan {} pathfinding {}",
            ours_best * 1e6 / SAMPLE as f64,
            theirs_best * 1e6 / SAMPLE as f64,
            theirs_best / ours_best,
            ours_expanded / SAMPLE,
            theirs_expanded / SAMPLE
        );
        let mut group = c.benchmark_group(format!("movingai/{name}"));
        group.sample_size(10);
        group.throughput(Throughput::Elements(SAMPLE as u64));
        group.bench_function("skyplan_plan", |b| {
            b.iter(|| {
                for s in &sample {
                    black_box(planner.plan(&map, &request(s)).unwrap().length);
                }
            })
        });
        group.bench_function("skyplan_search", |b| {
            b.iter(|| {
                for s in &sample {
                    black_box(
                        space
                            .search(&map.grid, &map.clearance, &search_params(s))
                            .unwrap()
                            .cost,
                    );
                }
            })
        });
        group.bench_function("pathfinding_astar", |b| {
            b.iter(|| {
                for s in &sample {
                    black_box(pathfinding_length(&grid, s.start, s.goal).unwrap());
                }
            })
        });
        group.finish();
    }
}

fn paper(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/paper/map.json");
    let spec: MapSpec = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let map = preprocess(&spec, &MapLimits::default()).unwrap();
    let (s, g) = (Coord::new(0.5, 0.5), Coord::new(49.5, 49.5));
    let mut planner = Planner::new();
    let mut group = c.benchmark_group("paper");
    for alg in [Algorithm::Improved, Algorithm::Standard] {
        let req = PlanRequest::new(s, g, alg);
        let p = planner.plan(&map, &req).unwrap();
        eprintln!(
            "paper {alg:?}: length {:.4}, turns {}, expanded {}",
            p.length, p.turns, p.nodes_expanded
        );
        let name = match alg {
            Algorithm::Improved => "improved_smoothed",
            Algorithm::Standard => "standard",
        };
        group.bench_function(name, |b| {
            b.iter(|| black_box(planner.plan(&map, &req).unwrap().length))
        });
    }
    group.finish();
}

criterion_group!(benches, paper, movingai);
criterion_main!(benches);
