//! `skyplan plan` (placeholder, being implemented).
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct PlanArgs {}

pub fn run(_args: PlanArgs) -> ExitCode {
    super::fail(1, "not implemented yet")
}
