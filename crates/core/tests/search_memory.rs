//! A short search on a huge map must not make the whole state space
//! resident: the (cell, heading) state arrays (81 bytes per cell) are zeroed
//! allocations the OS commits page by page, so only what the search touches
//! costs memory. Its own test binary, so no other test shares the process.
//! Linux only (reads `/proc/self/status`).

use skyplan_core::grid::OccupancyGrid;
use skyplan_core::map::Coord;
use skyplan_core::plan::{Algorithm, PlanRequest, Planner};
use skyplan_core::preprocess::ProcessedMap;
use skyplan_core::Point;

/// Peak resident set of this process, in bytes.
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
fn short_search_on_a_huge_map_keeps_the_state_arrays_mostly_unresident() {
    let Some(_) = peak_rss() else {
        eprintln!("no /proc/self/status: skipped");
        return;
    };
    // 5000 × 5000 = 25 M cells: the map itself (occupancy, move masks,
    // clearance) is about 10 bytes per cell = 250 MB; the heading-state
    // arrays of the improved search reserve 81 bytes per cell = 2 GB.
    let n = 5000;
    let map = ProcessedMap::from_grid("huge", OccupancyGrid::new(n, n, Point::new(0.0, 0.0), 1.0));
    let mut planner = Planner::new();
    let req = PlanRequest::new(
        Coord::new(10.5, 10.5),
        Coord::new(60.5, 40.5),
        Algorithm::Improved,
    );
    let plan = planner.plan(&map, &req).expect("an open map has a path");
    assert!(plan.length > 50.0);
    let peak = peak_rss().unwrap();
    let cells = (n * n) as u64;
    assert!(
        peak < 30 * cells,
        "peak RSS {} MB for a {n} × {n} map: the state arrays were committed",
        peak >> 20
    );
}
