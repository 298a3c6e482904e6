//! `skyplan movingai --map FILE.map --scen FILE.scen [--limit N]`: runs standard
//! A* (D = 0, no turn limit, no smoothing) on Moving AI Lab scenarios and
//! compares each length with the listed optimum. Prints JSON with the count
//! matched / total and the worst error; exit 3 when any scenario mismatches.
use serde::Serialize;
use skyplan_core::map::Coord;
use skyplan_core::movingai::{parse_map, parse_scen};
use skyplan_core::plan::{Algorithm, PlanRequest, Planner};
use skyplan_core::preprocess::ProcessedMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct MovingaiArgs {
    /// Moving AI `.map` file.
    #[arg(long)]
    pub map: PathBuf,
    /// Matching `.scen` file (version 1 or the current 8-decimal format).
    #[arg(long)]
    pub scen: PathBuf,
    /// Check only the first N scenarios.
    #[arg(long)]
    pub limit: Option<usize>,
}

#[derive(Debug, Serialize)]
struct Mismatch {
    index: usize,
    start: [u32; 2],
    goal: [u32; 2],
    expected: f64,
    /// `null` when no path was found.
    got: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Report {
    map: String,
    scen: String,
    total: usize,
    matched: usize,
    /// Largest |L − L_ref| over the scenarios with a path.
    worst_abs_error: f64,
    /// Largest |L − L_ref| / L_ref.
    worst_rel_error: f64,
    /// Mean planning time per scenario, microseconds.
    mean_plan_us: f64,
    /// The first mismatches (at most 20).
    mismatches: Vec<Mismatch>,
}

fn read(path: &PathBuf, what: &str) -> Result<String, String> {
    std::fs::read_to_string(path)
        .map_err(|e| format!("{what} {}: cannot read: {e}", path.display()))
}

pub fn run(args: MovingaiArgs) -> ExitCode {
    let loaded = read(&args.map, "map").and_then(|m| {
        let grid = parse_map(&m).map_err(|e| format!("map {}: {e}", args.map.display()))?;
        let scens = parse_scen(&read(&args.scen, "scen")?)
            .map_err(|e| format!("scen {}: {e}", args.scen.display()))?;
        Ok((grid, scens))
    });
    let (grid, scens) = match loaded {
        Ok(x) => x,
        Err(e) => return super::fail(super::EXIT_BAD_INPUT, e),
    };
    if let Some(s) = scens
        .iter()
        .find(|s| (s.map_width, s.map_height) != (grid.width(), grid.height()))
    {
        return super::fail(
            super::EXIT_BAD_INPUT,
            format!(
                "scen {}: scenario map size {}x{} differs from the map's {}x{}",
                args.scen.display(),
                s.map_width,
                s.map_height,
                grid.width(),
                grid.height()
            ),
        );
    }
    let map = ProcessedMap::from_grid("movingai", grid);
    let mut planner = Planner::new();
    let n = args.limit.unwrap_or(usize::MAX).min(scens.len());
    let mut report = Report {
        map: args.map.display().to_string(),
        scen: args.scen.display().to_string(),
        total: n,
        matched: 0,
        worst_abs_error: 0.0,
        worst_rel_error: 0.0,
        mean_plan_us: 0.0,
        mismatches: vec![],
    };
    let t0 = Instant::now();
    for (index, s) in scens.iter().take(n).enumerate() {
        let c = |c: skyplan_core::grid::Cell| Coord::new(c.i as f64 + 0.5, c.j as f64 + 0.5);
        let mut req = PlanRequest::new(c(s.start), c(s.goal), Algorithm::Standard);
        req.safety_distance = 0.0;
        req.max_turn_angle = None;
        req.smoothing = false;
        let got = planner.plan(&map, &req).ok().map(|p| p.length);
        if let Some(l) = got {
            let err = (l - s.optimal_length).abs();
            report.worst_abs_error = report.worst_abs_error.max(err);
            if s.optimal_length > 0.0 {
                report.worst_rel_error = report.worst_rel_error.max(err / s.optimal_length);
            }
        }
        if got.is_some_and(|l| s.length_matches(l)) {
            report.matched += 1;
        } else if report.mismatches.len() < 20 {
            report.mismatches.push(Mismatch {
                index,
                start: [s.start.i, s.start.j],
                goal: [s.goal.i, s.goal.j],
                expected: s.optimal_length,
                got,
            });
        }
    }
    if n > 0 {
        report.mean_plan_us = t0.elapsed().as_secs_f64() * 1e6 / n as f64;
    }
    let code = super::print_json(&report);
    if report.matched != report.total {
        return super::fail(
            super::EXIT_NO_PATH,
            format!(
                "{} of {} scenarios did not match",
                report.total - report.matched,
                report.total
            ),
        );
    }
    code
}
