//! The `skyplan` command line: offline tools over the core, and `serve`.
//!
//! Exit codes: 0 success, 2 bad input (one clear line on stderr), 3 no path /
//! mission failed.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub mod healthcheck;
pub mod mapfile;
pub mod movingai;
pub mod plan;
pub mod preprocess;
pub mod render;
pub mod simulate;

#[derive(Debug, Parser)]
#[command(
    name = "skyplan",
    version,
    about = "UAV path planning: improved A* and adaptive DWA (Bai et al. 2021)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Preprocess a map file and print the processed map as JSON.
    Preprocess(preprocess::PreprocessArgs),
    /// Plan a global path and print it as JSON.
    Plan(plan::PlanArgs),
    /// Fly the fused (or standard DWA) planner closed-loop and print the result as JSON.
    Simulate(simulate::SimulateArgs),
    /// Check standard A* against Moving AI Lab scenarios with known optimal lengths.
    Movingai(movingai::MovingaiArgs),
    /// Draw a map with plans and a simulated flight as SVG (what GET /maps/{id}/render.svg serves).
    Render(render::RenderArgs),
    /// Probe a running server's health endpoint (used by the container HEALTHCHECK).
    Healthcheck(healthcheck::HealthcheckArgs),
    /// Run the HTTP service (configuration by flags or SKYPLAN_* environment variables).
    Serve(Box<crate::config::Config>),
    /// Print the OpenAPI document (JSON) the service serves at /openapi.json.
    Openapi,
}

/// Exit code for bad input (map file, arguments).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code when no path exists or the mission failed.
pub const EXIT_NO_PATH: u8 = 3;

/// The exit code for a planning error: 3 when there is no path (unreachable,
/// search or time budget exhausted), 2 when the request itself is bad (start
/// or goal out of bounds, blocked, too close; invalid parameter).
pub fn plan_exit_code(e: &skyplan_core::plan::PlanError) -> u8 {
    use skyplan_core::plan::PlanError;
    match e {
        PlanError::Unreachable { .. }
        | PlanError::BudgetExceeded { .. }
        | PlanError::DeadlineExceeded { .. } => EXIT_NO_PATH,
        _ => EXIT_BAD_INPUT,
    }
}

/// Prints one clear line on stderr and returns the exit code.
pub fn fail(code: u8, message: impl std::fmt::Display) -> ExitCode {
    eprintln!("skyplan: {message}");
    ExitCode::from(code)
}

/// Prints `value` as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> ExitCode {
    match serde_json::to_string_pretty(value) {
        Ok(s) => {
            println!("{s}");
            ExitCode::SUCCESS
        }
        Err(e) => fail(1, format!("cannot encode output: {e}")),
    }
}

/// Parses `X,Y` into a coordinate pair.
pub fn parse_xy(s: &str) -> Result<[f64; 2], String> {
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("expected X,Y, got {s:?}"))?;
    let x: f64 = x.trim().parse().map_err(|_| format!("bad X in {s:?}"))?;
    let y: f64 = y.trim().parse().map_err(|_| format!("bad Y in {s:?}"))?;
    if !x.is_finite() || !y.is_finite() {
        return Err(format!("coordinates must be finite, got {s:?}"));
    }
    Ok([x, y])
}

pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                print!("{e}");
                return ExitCode::SUCCESS;
            }
            let msg = e.to_string();
            let first = msg
                .lines()
                .next()
                .unwrap_or("invalid arguments")
                .trim_start_matches("error: ");
            return fail(EXIT_BAD_INPUT, first);
        }
    };
    match cli.command {
        Command::Preprocess(a) => preprocess::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Movingai(a) => movingai::run(a),
        Command::Healthcheck(a) => healthcheck::run(a),
        Command::Render(a) => render::run(a),
        Command::Serve(config) => serve(*config),
        Command::Openapi => {
            print!("{}", crate::openapi::spec_pretty());
            ExitCode::SUCCESS
        }
    }
}

/// `skyplan serve`: runs the service on a multi-threaded runtime until SIGTERM / Ctrl-C.
fn serve(config: crate::config::Config) -> ExitCode {
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => return fail(1, format!("cannot start the async runtime: {e}")),
    };
    match runtime.block_on(crate::server::serve(config)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(1, format!("serve: {e:#}")),
    }
}
