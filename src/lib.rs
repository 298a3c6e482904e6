//! skyplan: a UAV path-planning service (Bai et al. 2021, improved A* + adaptive DWA).
//!
//! The planner itself lives in the pure `skyplan-core` crate; this package is
//! the CLI and the HTTP service that translate to and from it.

pub mod auth;
pub mod cache;
pub mod cli;
pub mod config;
pub mod db;
pub mod error;
pub mod jobs;
pub mod local;
pub mod maps;
pub mod metrics;
pub mod openapi;
pub mod ops;
pub mod pictures;
pub mod plan;
pub mod render;
pub mod server;
pub mod simulate;
pub mod state;
pub mod viewer;
