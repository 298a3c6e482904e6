//! `skyplan simulate` (placeholder, being implemented).
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct SimulateArgs {}

pub fn run(_args: SimulateArgs) -> ExitCode {
    super::fail(1, "not implemented yet")
}
