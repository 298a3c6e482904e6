//! `skyplan simulate`: flies the fused planner (improved A* key nodes +
//! adaptive DWA) or the standard DWA baseline closed-loop on a map, with
//! optional unknown obstacles, and prints the `SimResult` as JSON — the shape
//! POST /plan/simulate returns.
use skyplan_core::dwa::PlannerKind;
use skyplan_core::map::Coord;
use skyplan_core::params::{DwaParams, VehicleParams};
use skyplan_core::sim::{simulate, SimError, SimRequest};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlannerArg {
    /// Improved A* key nodes as subgoals, adaptive speed weight (the paper's fusion).
    Fusion,
    /// Standard DWA: final goal only, fixed speed weight, one distance term.
    Dwa,
}

#[derive(Debug, clap::Args)]
#[command(
    after_help = "Exit codes: 0 the vehicle arrived, 2 bad map file, obstacle file or \
argument, 3 the mission failed (blocked, collision or step limit; the result JSON is still \
printed on stdout) or no global path.\n\
Vehicle and DWA defaults are in map units (km) and seconds; see crates/core/src/params.rs."
)]
pub struct SimulateArgs {
    /// Map file: the JSON map model, or a Moving AI `.map` file.
    #[arg(long)]
    pub map: PathBuf,
    /// Start point X,Y in map units.
    #[arg(long, value_parser = super::parse_xy, allow_hyphen_values = true)]
    pub start: [f64; 2],
    /// Goal point X,Y in map units.
    #[arg(long, value_parser = super::parse_xy, allow_hyphen_values = true)]
    pub goal: [f64; 2],
    #[arg(long, value_enum, default_value_t = PlannerArg::Fusion)]
    pub planner: PlannerArg,
    /// JSON array of unknown obstacles in the map's obstacle format
    /// (polygon / circle / curve), sensed only within the sensor range.
    #[arg(long)]
    pub unknown: Option<PathBuf>,
    /// JSON object overriding vehicle limits (e.g. '{"v_max": 0.05}').
    #[arg(long)]
    pub vehicle: Option<String>,
    /// JSON object overriding DWA parameters (e.g. '{"n_v": 10}').
    #[arg(long)]
    pub params: Option<String>,
    /// Step limit (default 20000).
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// Leave the flown trajectory out of the output.
    #[arg(long)]
    pub no_trajectory: bool,
    /// Also draw the map, the global path with its key nodes, the flight and
    /// the unknown obstacles as SVG into this file (the picture
    /// GET /maps/{id}/render.svg draws).
    #[arg(long)]
    pub svg: Option<PathBuf>,
}

/// The picture of a flown mission: global path and key nodes, then the flight.
fn flight_picture(
    map: &skyplan_core::preprocess::ProcessedMap,
    req: &SimRequest,
    result: &skyplan_core::sim::SimResult,
) -> Result<String, String> {
    use crate::render::{flight_overlay, render_svg, Overlays, PathOverlay};
    let mut paths = vec![];
    if result.global_path.len() >= 2 {
        paths.push(PathOverlay {
            label: format!(
                "improved A* — length {:.2}",
                result.global_path_length.unwrap_or(0.0)
            ),
            points: result.global_path.clone(),
            key_nodes: result.key_nodes.clone(),
            corridor: 0.0,
            dashed: false,
        });
    }
    paths.push(flight_overlay(result));
    let overlays = Overlays {
        paths,
        unknown: req.unknown_obstacles.clone(),
        start: Some(req.start),
        goal: Some(req.goal),
        grid_lines: false,
    };
    render_svg(map, &overlays).map_err(|e| e.to_string())
}

pub fn run(args: SimulateArgs) -> ExitCode {
    let map = match super::mapfile::load(&args.map) {
        Ok(m) => m,
        Err(e) => return super::fail(super::EXIT_BAD_INPUT, e),
    };
    let unknown = match args
        .unknown
        .as_deref()
        .map(super::mapfile::load_obstacles)
        .transpose()
    {
        Ok(u) => u.unwrap_or_default(),
        Err(e) => return super::fail(super::EXIT_BAD_INPUT, e),
    };
    let vehicle: VehicleParams = match args.vehicle.as_deref().map(serde_json::from_str) {
        None => VehicleParams::default(),
        Some(Ok(v)) => v,
        Some(Err(e)) => return super::fail(super::EXIT_BAD_INPUT, format!("--vehicle: {e}")),
    };
    let params: DwaParams = match args.params.as_deref().map(serde_json::from_str) {
        None => DwaParams::default(),
        Some(Ok(p)) => p,
        Some(Err(e)) => return super::fail(super::EXIT_BAD_INPUT, format!("--params: {e}")),
    };
    let planner = match args.planner {
        PlannerArg::Fusion => PlannerKind::Fusion,
        PlannerArg::Dwa => PlannerKind::Dwa,
    };
    let req = SimRequest {
        unknown_obstacles: unknown,
        vehicle,
        params,
        max_steps: args.max_steps,
        ..SimRequest::new(Coord(args.start), Coord(args.goal), planner)
    };
    match simulate(&map, &req) {
        Ok(mut result) => {
            if let Some(path) = &args.svg {
                let written = flight_picture(&map, &req, &result)
                    .and_then(|svg| std::fs::write(path, svg).map_err(|e| e.to_string()));
                if let Err(e) = written {
                    return super::fail(
                        super::EXIT_BAD_INPUT,
                        format!("--svg {}: {e}", path.display()),
                    );
                }
            }
            if args.no_trajectory {
                result.trajectory.clear();
            }
            let code = super::print_json(&result);
            if result.success || code != ExitCode::SUCCESS {
                code
            } else {
                eprintln!("skyplan: mission failed: {:?}", result.outcome);
                ExitCode::from(super::EXIT_NO_PATH)
            }
        }
        Err(SimError::Plan(e)) if e.field().is_none() => {
            super::fail(super::EXIT_NO_PATH, format!("no global path: {e}"))
        }
        Err(e) => super::fail(super::EXIT_BAD_INPUT, e),
    }
}
