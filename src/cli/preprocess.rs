//! `skyplan preprocess` (placeholder, being implemented).
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct PreprocessArgs {}

pub fn run(_args: PreprocessArgs) -> ExitCode {
    super::fail(1, "not implemented yet")
}
