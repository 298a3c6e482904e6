//! `skyplan render`: the picture `GET /maps/{id}/render.svg` serves, offline.
//!
//! ```sh
//! skyplan render --map examples/paper/map.json --start 0.5,0.5 --goal 49.5,49.5 \
//!     --plan standard,improved --simulate fusion --unknown examples/paper/unknown.json \
//!     --out docs/paper-scenario.svg
//! ```

use super::{fail, mapfile, parse_xy, EXIT_BAD_INPUT, EXIT_NO_PATH};
use crate::render::{mission_overlays, render_svg, MissionError, MissionPicture, Overlays};
use skyplan_core::dwa::PlannerKind;
use skyplan_core::plan::Algorithm;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Map file: the JSON map model, or a Moving AI `.map` file.
    #[arg(long)]
    pub map: PathBuf,
    /// Start `X,Y` (map units); needed with --plan or --simulate.
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true)]
    pub start: Option<[f64; 2]>,
    /// Goal `X,Y` (map units).
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true)]
    pub goal: Option<[f64; 2]>,
    /// Plans to draw, comma-separated: standard, improved.
    #[arg(long, value_delimiter = ',', value_parser = parse_algorithm)]
    pub plan: Vec<Algorithm>,
    /// Safety distance D of the plans.
    #[arg(long, default_value_t = skyplan_core::plan::DEFAULT_SAFETY_DISTANCE)]
    pub safety_distance: f64,
    /// Shade the safety corridor (width 2·D) around each plan.
    #[arg(long)]
    pub corridor: bool,
    /// Do not mark key nodes on the plans.
    #[arg(long)]
    pub no_key_nodes: bool,
    /// Fly a simulated mission and draw it: fusion or dwa.
    #[arg(long, value_parser = parse_planner)]
    pub simulate: Option<PlannerKind>,
    /// JSON array of unknown obstacles (map obstacle format) for the flight.
    #[arg(long)]
    pub unknown: Option<PathBuf>,
    /// Draw lines between cells.
    #[arg(long)]
    pub grid_lines: bool,
    /// Where to write the SVG (`-`: stdout).
    #[arg(long, default_value = "-")]
    pub out: PathBuf,
}

fn parse_algorithm(s: &str) -> Result<Algorithm, String> {
    match s.trim() {
        "standard" => Ok(Algorithm::Standard),
        "improved" => Ok(Algorithm::Improved),
        other => Err(format!("unknown algorithm {other:?} (standard, improved)")),
    }
}

fn parse_planner(s: &str) -> Result<PlannerKind, String> {
    match s {
        "fusion" => Ok(PlannerKind::Fusion),
        "dwa" => Ok(PlannerKind::Dwa),
        other => Err(format!("unknown planner {other:?} (fusion, dwa)")),
    }
}

pub fn run(args: RenderArgs) -> ExitCode {
    let map = match mapfile::load(&args.map) {
        Ok(m) => m,
        Err(e) => return fail(EXIT_BAD_INPUT, e),
    };
    if !(args.safety_distance.is_finite() && args.safety_distance >= 0.0) {
        return fail(
            EXIT_BAD_INPUT,
            "--safety-distance: must be a finite number ≥ 0",
        );
    }
    let unknown = match args
        .unknown
        .as_deref()
        .map(mapfile::load_obstacles)
        .transpose()
    {
        Ok(u) => u.unwrap_or_default(),
        Err(e) => return fail(EXIT_BAD_INPUT, e),
    };
    let wants_mission = !args.plan.is_empty() || args.simulate.is_some();
    let mut overlays = match (args.start, args.goal) {
        (Some(s), Some(g)) => {
            let mut m = MissionPicture::new(s.into(), g.into());
            m.algorithms = args.plan.clone();
            m.safety_distance = args.safety_distance;
            m.corridor = args.corridor;
            m.key_nodes = !args.no_key_nodes;
            m.flight = args.simulate;
            m.unknown = unknown;
            match mission_overlays(&map, &m) {
                Ok(o) => o,
                Err(MissionError::Plan(e)) => {
                    return fail(super::plan_exit_code(&e), format!("no plan: {e}"))
                }
                Err(e) => return fail(EXIT_NO_PATH, e),
            }
        }
        (None, None) if !wants_mission => Overlays {
            unknown,
            ..Default::default()
        },
        _ => {
            return fail(
                EXIT_BAD_INPUT,
                "--start and --goal are both needed with --plan or --simulate",
            )
        }
    };
    overlays.grid_lines = args.grid_lines;
    let svg = match render_svg(&map, &overlays) {
        Ok(s) => s,
        Err(e) => return fail(EXIT_BAD_INPUT, e),
    };
    write_svg(&args.out, &svg)
}

/// Writes `svg` to `out` (`-`: stdout).
pub fn write_svg(out: &std::path::Path, svg: &str) -> ExitCode {
    if out.as_os_str() == "-" {
        print!("{svg}");
        return ExitCode::SUCCESS;
    }
    match std::fs::write(out, svg) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(
            EXIT_BAD_INPUT,
            format!("{}: cannot write: {e}", out.display()),
        ),
    }
}
