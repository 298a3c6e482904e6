//! skyplan: a UAV path-planning service (Bai et al. 2021, improved A* + adaptive DWA).
//!
//! The planner itself lives in the pure `skyplan-core` crate; this package is
//! the CLI and the HTTP service that translate to and from it.

pub mod cli;
pub mod render;
pub mod viewer;
