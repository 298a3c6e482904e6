//! `skyplan movingai` (placeholder, being implemented).
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct MovingaiArgs {}

pub fn run(_args: MovingaiArgs) -> ExitCode {
    super::fail(1, "not implemented yet")
}
