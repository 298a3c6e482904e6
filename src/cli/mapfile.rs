//! Loading a map file for the CLI.
//!
//! Two formats, told apart by content: a Moving AI Lab `.map` file (first line
//! `type octile`) becomes a grid with origin (0, 0) and resolution 1, cell
//! (x, y) = column x, row y, centre (x + 0.5, y + 0.5); anything else is read
//! as the JSON map model (`MapSpec`) and preprocessed (section 2).

use skyplan_core::map::{MapLimits, MapSpec};
use skyplan_core::movingai;
use skyplan_core::preprocess::{preprocess, ProcessedMap};
use std::path::Path;

/// Reads and preprocesses `path`; the error is one line naming the file and
/// the problem (the offending field for a JSON map).
pub fn load(path: &Path) -> Result<ProcessedMap, String> {
    let shown = path.display();
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("map {shown}: cannot read: {e}"))?;
    if movingai::is_map_text(&text) {
        let grid = movingai::parse_map(&text).map_err(|e| format!("map {shown}: {e}"))?;
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("movingai")
            .to_string();
        return Ok(ProcessedMap::from_grid(&name, grid));
    }
    let spec: MapSpec =
        serde_json::from_str(&text).map_err(|e| format!("map {shown}: invalid map JSON: {e}"))?;
    preprocess(&spec, &MapLimits::default()).map_err(|e| format!("map {shown}: {e}"))
}

/// Reads a JSON array of obstacles in the map's obstacle format (the CLI's
/// `--unknown FILE`).
pub fn load_obstacles(path: &Path) -> Result<Vec<skyplan_core::map::Obstacle>, String> {
    let shown = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("unknown obstacles {shown}: cannot read: {e}"))?;
    serde_json::from_str(&text)
        .map_err(|e| format!("unknown obstacles {shown}: expected a JSON array of obstacles: {e}"))
}
