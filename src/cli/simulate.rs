//! `skyplan simulate`: flies the fused planner (improved A* key nodes +
//! adaptive DWA) or the standard DWA baseline closed-loop on a map, with
//! optional unknown obstacles, and prints the `SimResult` as JSON — the shape
//! POST /plan/simulate returns.
use skyplan_core::dwa::PlannerKind;
use skyplan_core::map::{Coord, Obstacle};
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
}

fn read_unknown(path: &PathBuf) -> Result<Vec<Obstacle>, String> {
    let shown = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("unknown obstacles {shown}: cannot read: {e}"))?;
    serde_json::from_str(&text)
        .map_err(|e| format!("unknown obstacles {shown}: expected a JSON array of obstacles: {e}"))
}

pub fn run(args: SimulateArgs) -> ExitCode {
    let map = match super::mapfile::load(&args.map) {
        Ok(m) => m,
        Err(e) => return super::fail(super::EXIT_BAD_INPUT, e),
    };
    let unknown = match args.unknown.as_ref().map(read_unknown).transpose() {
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
