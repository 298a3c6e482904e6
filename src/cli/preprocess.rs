//! `skyplan preprocess --map FILE`: prints the processed map (section 2) as JSON.
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct PreprocessArgs {
    /// Map file: the JSON map model, or a Moving AI `.map` file (detected by its
    /// `type octile` header; origin (0, 0), resolution 1, cell (x, y) = column x, row y).
    #[arg(long)]
    pub map: PathBuf,
}

pub fn run(args: PreprocessArgs) -> ExitCode {
    match super::mapfile::load(&args.map) {
        Ok(map) => super::print_json(&map.view()),
        Err(e) => super::fail(super::EXIT_BAD_INPUT, e),
    }
}
