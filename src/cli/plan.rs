//! `skyplan plan`: plans a global path (standard or improved A*, section 3)
//! and prints the `Plan` as JSON — the shape the HTTP API returns.
use skyplan_core::map::Coord;
use skyplan_core::plan::{plan, Algorithm, PlanRequest};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AlgorithmArg {
    /// f = g + h, optimal 8-connected path.
    Standard,
    /// f = a·g + (π/2 − arctan K)·h (eq. 2), turn limit, Floyd smoothing.
    Improved,
}

#[derive(Debug, clap::Args)]
#[command(
    after_help = "Exit codes: 0 plan printed, 2 bad map file or argument, 3 no path.\n\
Moving AI maps: the cell in column x, row y has centre (x + 0.5, y + 0.5)."
)]
pub struct PlanArgs {
    /// Map file: the JSON map model, or a Moving AI `.map` file (detected by its
    /// `type octile` header; origin (0, 0), resolution 1, cell (x, y) = column x, row y).
    #[arg(long)]
    pub map: PathBuf,
    /// Start point X,Y in map units.
    #[arg(long, value_parser = super::parse_xy, allow_hyphen_values = true)]
    pub start: [f64; 2],
    /// Goal point X,Y in map units.
    #[arg(long, value_parser = super::parse_xy, allow_hyphen_values = true)]
    pub goal: [f64; 2],
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Improved)]
    pub algorithm: AlgorithmArg,
    /// Safety distance D (map units, ≥ 0); default 0.8 (section 6.1).
    #[arg(long, allow_hyphen_values = true)]
    pub safety_distance: Option<f64>,
    /// Maximum turn between consecutive segments, radians in (0, π]; default
    /// π/4 for improved (section 6.1), no limit for standard.
    #[arg(long, allow_hyphen_values = true)]
    pub max_turn_angle: Option<f64>,
    /// Skip Floyd smoothing (on by default for improved, off for standard).
    #[arg(long)]
    pub no_smoothing: bool,
    /// Search budget in expanded nodes.
    #[arg(long)]
    pub max_expansions: Option<usize>,
    /// Also draw the map with the plan (key nodes, safety corridor) as SVG
    /// into this file (the picture GET /maps/{id}/render.svg draws).
    #[arg(long)]
    pub svg: Option<PathBuf>,
}

/// The picture of a plan: the path with its key nodes and safety corridor.
fn plan_picture(
    map: &skyplan_core::preprocess::ProcessedMap,
    req: &PlanRequest,
    p: &skyplan_core::plan::Plan,
) -> Result<String, String> {
    use crate::render::{plan_overlay, render_svg, Overlays};
    let overlays = Overlays {
        paths: vec![plan_overlay(p, true, req.safety_distance)],
        start: Some(req.start),
        goal: Some(req.goal),
        ..Default::default()
    };
    render_svg(map, &overlays).map_err(|e| e.to_string())
}

pub fn run(args: PlanArgs) -> ExitCode {
    let map = match super::mapfile::load(&args.map) {
        Ok(m) => m,
        Err(e) => return super::fail(super::EXIT_BAD_INPUT, e),
    };
    let algorithm = match args.algorithm {
        AlgorithmArg::Standard => Algorithm::Standard,
        AlgorithmArg::Improved => Algorithm::Improved,
    };
    let mut req = PlanRequest::new(Coord(args.start), Coord(args.goal), algorithm);
    if let Some(d) = args.safety_distance {
        req.safety_distance = d;
    }
    if let Some(a) = args.max_turn_angle {
        req.max_turn_angle = Some(a);
    }
    if args.no_smoothing {
        req.smoothing = false;
    }
    if let Some(n) = args.max_expansions {
        req.max_expansions = n;
    }
    match plan(&map, &req) {
        Ok(p) => {
            if let Some(path) = &args.svg {
                let written = plan_picture(&map, &req, &p)
                    .and_then(|svg| std::fs::write(path, svg).map_err(|e| e.to_string()));
                if let Err(e) = written {
                    return super::fail(
                        super::EXIT_BAD_INPUT,
                        format!("--svg {}: {e}", path.display()),
                    );
                }
            }
            super::print_json(&p)
        }
        Err(e) => super::fail(super::plan_exit_code(&e), format!("no plan: {e}")),
    }
}
